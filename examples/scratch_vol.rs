use rubberdem::experiment::periodic;
use rubberdem::law::{self, LawParams};
use rubberdem::specimen::{Packing, SpecimenParams};
use rubberdem::theory::LawConstants;
fn main() {
    for (name, key, val, ratio) in [("volumetric_bond", "bulk_modulus_pa", 300e6, 1.0), ("volume_factor_bond", "volume_factor_n", -0.5, f64::INFINITY), ("volume_factor_bond", "volume_factor_n", -0.5, 1.0)] {
        for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            let mut lp = LawParams { name: name.into(), kn_over_ks: ratio, ..LawParams::default() };
            let sp = SpecimenParams { packing, ..SpecimenParams::default() };
            let l0 = law::build(&lp).unwrap();
            let kn = l0.physics(sp.grown_radius(), 2.0*sp.radius_m).kn;
            let v = if key == "volume_factor_n" { val * kn * 2.0 * sp.radius_m } else { val };
            lp.parameters.insert(key.into(), v);
            let l = law::build(&lp).unwrap();
            let lc = LawConstants::of(l.as_ref(), &sp);
            let (c, _) = lc.lattice(&sp);
            match periodic::run(&sp, l.as_ref(), 2) {
                Ok(r) => {
                    let d = (r.stiffness.voigt - c.voigt).abs().max() / c.voigt.abs().max();
                    let dir = r.stiffness.directional();
                    println!("{name} {packing} E {:.4e} nu {:.4} diff {:.2e} dir {:?}", r.young_modulus_pa, r.poisson_ratio, d, dir.map(|d| (d.zener_ratio, d.bulk_over_shear)).ok());
                }
                Err(e) => println!("{name} {packing} err {e}"),
            }
        }
    }
}
