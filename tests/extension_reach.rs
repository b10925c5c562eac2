//! Each diagnosis extension, driven through the engine on the periodic BCC
//! cell, must reach the effect it stands for over the range real rubbers
//! show; measured with the diagnosis's own model-free features (which the
//! continuum-model tests check against closed forms), not with the law's
//! parameters: compression/tension modulus 0.5 and 2, Mullins softening of
//! the reloading by 60 %, a rate effect and a loop, softening and
//! stiffening curvature, a permanent set of the order of the peak.

use rubberdem::diagnose::data::{Dataset, Row};
use rubberdem::diagnose::features::{self, Features};
use rubberdem::experiment::periodic::uniaxial_path;
use rubberdem::law;
use rubberdem::specimen::SpecimenParams;

mod common;
use common::{law_with, ramp};

/// The features of `law`'s response along the tests (name, strains, rate).
fn features_of(law: &dyn law::BondLaw, tests: &[(&str, Vec<f64>, Option<f64>)]) -> Features {
    let spec = SpecimenParams::default();
    let mut data = Dataset::default();
    for (name, strains, rate) in tests {
        let mut last = 0.0;
        let stations: Vec<(f64, f64)> = strains
            .iter()
            .map(|&e| {
                let dt = rate.map_or(0.0, |r| (e - last).abs() / r);
                last = e;
                (e, dt)
            })
            .collect();
        let path = uniaxial_path(&spec, law, &stations).unwrap();
        let rows = path
            .iter()
            .enumerate()
            .map(|(k, s)| Row {
                strain: s.strain,
                stress_pa: s.nominal_stress_pa,
                lateral_strain: None,
                strain_rate_per_s: *rate,
                test: name.to_string(),
                line: k + 2,
            })
            .collect();
        data.tests.push((name.to_string(), rows));
    }
    // Noise-free data: σ from a nominal 1e-6 of the stress scale, so the
    // features are the curve's own.
    features::measure(&data, 1.0, 1e-9)
}

#[test]
fn asymmetric_bond_reaches_compression_over_tension_from_half_to_double() {
    for rc in [0.5, 2.0] {
        let law = law_with("asymmetric_bond", &[("compression_ratio", rc)]);
        let f = features_of(
            law.as_ref(),
            &[
                ("t", ramp(0.0, 0.05, 20), None),
                ("c", ramp(0.0, -0.05, 20), None),
            ],
        );
        let r = f.compression_over_tension.unwrap().value;
        assert!((r / rc - 1.0).abs() < 0.1, "r_c {rc}: specimen ratio {r}");
    }
}

#[test]
fn mullins_bond_softens_the_reloading_by_up_to_sixty_percent() {
    let law = law_with("mullins_bond", &[("damage", 0.6)]);
    // Virgin loading to 5 %, unloading, reloading to 2.5 %: the reloading's
    // secant at small strain against the virgin one.
    let mut strains = ramp(0.0, 0.05, 20);
    strains.extend(ramp(0.05, 0.0, 20));
    strains.extend(ramp(0.0, 0.005, 4));
    let spec = SpecimenParams::default();
    let stations: Vec<(f64, f64)> = strains.iter().map(|&e| (e, 0.0)).collect();
    let path = uniaxial_path(&spec, law.as_ref(), &stations).unwrap();
    let virgin = path[0].nominal_stress_pa / path[0].strain;
    let last = path.last().unwrap();
    let reload = last.nominal_stress_pa / last.strain;
    let softening = 1.0 - reload / virgin;
    assert!(softening > 0.55, "softening {softening}");
}

#[test]
fn maxwell_bond_reaches_a_rate_effect_and_a_loop() {
    let law = law_with(
        "maxwell_bond",
        &[("maxwell_ratio", 1.0), ("relaxation_time_s", 1.0)],
    );
    let f = features_of(
        law.as_ref(),
        &[
            ("slow", ramp(0.0, 0.05, 20), Some(5e-4)),
            ("fast", ramp(0.0, 0.05, 20), Some(5.0)),
        ],
    );
    let r = f.fast_over_slow.unwrap().value;
    assert!(r > 1.5, "fast/slow modulus {r}");
    let mut cycle = ramp(0.0, 0.05, 20);
    cycle.extend(ramp(0.05, 0.0, 20));
    let f = features_of(law.as_ref(), &[("cycle", cycle, Some(0.05))]);
    let loop_area = f.loop_area_ratio.unwrap().value;
    // Loss in the range rubbers show (loss factors 0.02–0.5).
    assert!(
        loop_area > 0.05,
        "loop area / (peak stress x peak strain) {loop_area}"
    );
}

#[test]
fn softening_bond_and_cubic_normal_bend_the_curve_both_ways() {
    let soft = law_with("softening_bond", &[("saturation_stretch", 0.02)]);
    let f = features_of(soft.as_ref(), &[("t", ramp(0.0, 0.1, 25), None)]);
    let c = f.loading_curvature.unwrap().value;
    assert!(c < -0.2, "softening curvature {c}");
    let stiff = law_with("cubic_normal", &[("alpha", 20.0)]);
    let f = features_of(stiff.as_ref(), &[("t", ramp(0.0, 0.1, 25), None)]);
    let c = f.loading_curvature.unwrap().value;
    assert!(c > 0.02, "stiffening curvature {c}");
}

/// plastic_bond (yield at a bond stretch of 1e-3, no hardening) loaded to
/// 8 % and unloaded to zero strain: the stress left there is of the order
/// of the peak, the set of a strongly plastic rubber (the continuum test
/// unloads to zero force instead; both are the same signature).
#[test]
fn plastic_bond_reaches_a_large_permanent_set() {
    let law = law_with(
        "plastic_bond",
        &[("yield_stretch", 1e-3), ("hardening", 0.0)],
    );
    let mut strains = ramp(0.0, 0.08, 30);
    strains.extend(ramp(0.08, 0.0, 30));
    let f = features_of(law.as_ref(), &[("cycle", strains, None)]);
    let left = f.residual_stress_ratio.unwrap().value;
    assert!(left < -0.5, "stress left at zero strain / peak {left}");
}
