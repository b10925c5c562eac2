//! The periodic cell (the bond law's own tangent, condensed numerically) and
//! the generic lattice theory against the hand-derived closed forms.

use rubberdem::experiment::periodic;
use rubberdem::law::{self, LawParams};
use rubberdem::specimen::{Packing, SpecimenParams};
use rubberdem::theory;
use rubberdem::Error;

fn params(packing: Packing) -> SpecimenParams {
    SpecimenParams {
        packing,
        ..SpecimenParams::default()
    }
}

fn law_for(kn_over_ks: f64) -> Box<dyn law::BondLaw> {
    law::build(&LawParams {
        kn_over_ks,
        ..LawParams::default()
    })
    .unwrap()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn periodic_cell_equals_closed_forms_for_bravais_lattices() {
    for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc] {
        for ratio in [1.0, 2.0, 4.5, 10.0, 100.0] {
            let sp = params(packing);
            let law = law_for(ratio);
            let res = periodic::run(&sp, law.as_ref(), 2).unwrap();
            let kn = std::f64::consts::PI * sp.radius_m * 20e6 / 2.0;
            let ks = kn / ratio;
            let a = packing.lattice_constant(sp.radius_m);
            let (c11, c12, c44) = theory::cubic_closed_form(packing, kn, ks, a).unwrap();
            let c = res.stiffness.voigt;
            let scale = c11;
            for i in 0..3 {
                assert!(
                    rel(c[(i, i)], c11, scale) < 1e-9,
                    "{packing} {ratio} C11 {} vs {c11}",
                    c[(i, i)]
                );
                assert!(
                    rel(c[(i + 3, i + 3)], c44, scale) < 1e-9,
                    "{packing} {ratio} C44 {} vs {c44}",
                    c[(i + 3, i + 3)]
                );
                for j in 0..3 {
                    if i != j {
                        assert!(rel(c[(i, j)], c12, scale) < 1e-9, "{packing} {ratio} C12");
                    }
                }
            }
            // The generic condensation of the theory module agrees too.
            let (t, coord) = theory::lattice_stiffness(packing, sp.radius_m, sp.cutoff(), kn, ks);
            assert_eq!(coord, packing.coordination() as f64);
            assert!(
                rel(t.voigt[(0, 0)], c11, scale) < 1e-9 && rel(t.voigt[(0, 1)], c12, scale) < 1e-9
            );
            // ν along [100] from the stated formulas.
            let nu = match packing {
                Packing::Sc => 0.0,
                Packing::Bcc => (kn - ks) / (2.0 * kn + ks),
                Packing::Fcc => (kn - ks) / (3.0 * kn + ks),
                Packing::Hcp => unreachable!(),
            };
            assert!(
                (res.poisson_ratio_y - nu).abs() < 1e-9 && (res.poisson_ratio_z - nu).abs() < 1e-9
            );
        }
    }
}

#[test]
fn paper_bcc_values_are_the_exact_ones() {
    let res = periodic::run(&params(Packing::Bcc), law_for(4.5).as_ref(), 2).unwrap();
    // E = 6 kn ks / (a (2kn + ks)), ν = (kn − ks)/(2kn + ks) = 3.5/10 at kn/ks = 4.5.
    assert!((res.poisson_ratio - 0.35).abs() < 1e-12);
    let kn = std::f64::consts::PI * 3e-4 * 20e6 / 2.0;
    let ks = kn / 4.5;
    let a = 4.0 * 3e-4 / 3f64.sqrt();
    let e = 6.0 * kn * ks / (a * (2.0 * kn + ks));
    assert!((res.young_modulus_pa - e).abs() / e < 1e-10);
    assert!((res.young_modulus_pa / 1e6 - 8.162).abs() < 1e-3);
}

#[test]
fn hcp_periodic_cell_equals_condensed_theory_and_is_transversely_isotropic() {
    for ratio in [1.0, 2.0, 4.5, 10.0, 100.0] {
        let sp = params(Packing::Hcp);
        let law = law_for(ratio);
        let res = periodic::run(&sp, law.as_ref(), 2).unwrap();
        let kn = std::f64::consts::PI * sp.radius_m * 20e6 / 2.0;
        let (t, _) =
            theory::lattice_stiffness(Packing::Hcp, sp.radius_m, sp.cutoff(), kn, kn / ratio);
        let c = res.stiffness.voigt;
        let scale = c[(0, 0)];
        for i in 0..6 {
            for j in 0..6 {
                assert!(
                    rel(c[(i, j)], t.voigt[(i, j)], scale) < 1e-9,
                    "HCP {ratio} C{i}{j}"
                );
            }
        }
        // Hexagonal symmetry about c (z): C11 = C22, C13 = C23, C44 = C55,
        // C66 = (C11 − C12)/2 — a property of the lattice, not of our code.
        assert!(rel(c[(0, 0)], c[(1, 1)], scale) < 1e-9);
        assert!(rel(c[(0, 2)], c[(1, 2)], scale) < 1e-9);
        assert!(rel(c[(3, 3)], c[(4, 4)], scale) < 1e-9);
        assert!(rel(c[(5, 5)], 0.5 * (c[(0, 0)] - c[(0, 1)]), scale) < 1e-9);
    }
}

#[test]
fn central_bonds_make_bcc_and_sc_unstable_but_not_fcc_or_hcp() {
    let law = law_for(f64::INFINITY);
    for packing in [Packing::Bcc, Packing::Sc] {
        match periodic::run(&params(packing), law.as_ref(), 2) {
            Err(Error::UnstableLattice(msg)) => {
                assert!(msg.contains("costs no energy"), "{msg}");
            }
            other => panic!("{packing} with ks = 0 should be unstable, got {other:?}"),
        }
        assert!(matches!(
            periodic::check_lattice_stable(&params(packing), law.as_ref()),
            Err(Error::UnstableLattice(_))
        ));
    }
    let bcc = periodic::check_lattice_stable(&params(Packing::Bcc), law.as_ref())
        .unwrap_err()
        .to_string();
    assert!(bcc.contains("C11 = C12"), "{bcc}");
    let sc = periodic::check_lattice_stable(&params(Packing::Sc), law.as_ref())
        .unwrap_err()
        .to_string();
    assert!(sc.contains("shear"), "{sc}");
    for packing in [Packing::Fcc, Packing::Hcp] {
        let r = periodic::run(&params(packing), law.as_ref(), 2).unwrap();
        assert!(r.young_modulus_pa > 0.0);
    }
}
