use rubberdem::study::incompressible::{calibrate, VolumetricForm};
use rubberdem::specimen::{Packing, Specimen, SpecimenParams};
use rubberdem::experiment::{uniaxial, TestParams, GripMode};
use rubberdem::solver::SolverOptions;
use rubberdem::law;
fn main() {
    for form in [VolumetricForm::Energy, VolumetricForm::VolumeFactor] {
        for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            match calibrate(packing, form, 20e6, 0.49) {
                Ok(c) => println!("{form:?} {packing} min_nu {:.5} E100 {:.4e} zener {:.6} K/G {:.2} law E* {:.4e} kn/ks {:.4} params {:?}", c.min_poisson_ratio, c.directional.along_100.young_modulus_pa, c.directional.zener_ratio, c.directional.bulk_over_shear, c.law.estar_pa, c.law.kn_over_ks, c.law.parameters),
                Err(e) => println!("{form:?} {packing} err {e}"),
            }
        }
    }
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.49).unwrap();
    let l = law::build(&c.law).unwrap();
    for grips in [GripMode::Sliding, GripMode::Clamped] {
    let s = Specimen::build(&SpecimenParams::default()).unwrap();
    let t = TestParams { strain: 0.001, steps: 1, unload: false, grips, measurement_sphere_diameter_m: 6e-3, breakpoints: vec![], strain_rate_per_s: 0.0 };
    let t0 = std::time::Instant::now();
    match uniaxial::run(&s, l.as_ref(), &t, &SolverOptions::default()) {
        Ok(r) => println!("{grips:?} finite: E {:.4e} nu {:.4} {:?} {:.1}s", r.result.summary.young_modulus_pa, r.result.summary.poisson_ratio, r.result.summary, t0.elapsed().as_secs_f64()),
        Err(e) => println!("finite err {e}"),
    }
    }
}
