//! Rubber-like incompressibility (volumetric star terms): closed forms, the
//! calibration to ν ≥ 0.49 in every direction at E = 20 MPa, the validation
//! suite, the finite cube and the explicit solver.

use approx::assert_relative_eq;
use rubberdem::experiment::{periodic, uniaxial, GripMode, TestParams};
use rubberdem::law::{self, LawParams};
use rubberdem::physics::LatticeBond;
use rubberdem::solver::dynamics::DynamicsOptions;
use rubberdem::solver::{SolverMethod, SolverOptions};
use rubberdem::specimen::{Packing, Specimen, SpecimenParams};
use rubberdem::study::incompressible::{calibrate, VolumetricForm};
use rubberdem::validate::{validate_law, ValidateOptions};

mod common;

fn law_with(name: &str, kn_over_ks: f64, key: &str, value: f64) -> LawParams {
    LawParams {
        kn_over_ks,
        ..common::law_params(name, &[(key, value)])
    }
}

/// Isotropic elasticity from λ and μ (the independent value).
fn isotropic(lambda: f64, mu: f64) -> (f64, f64) {
    (
        mu * (3.0 * lambda + 2.0 * mu) / (lambda + mu),
        lambda / (2.0 * (lambda + mu)),
    )
}

#[test]
fn the_energy_form_adds_exactly_k_to_the_bulk_modulus_on_every_packing() {
    let k = 250e6;
    for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
        let sp = SpecimenParams {
            packing,
            ..SpecimenParams::default()
        };
        let base = law::build(&LawParams {
            kn_over_ks: 2.0,
            ..LawParams::default()
        })
        .unwrap();
        let vol = law::build(&law_with("volumetric_bond", 2.0, "bulk_modulus_pa", k)).unwrap();
        let (a, b) = (
            periodic::run(&sp, base.as_ref(), 2)
                .unwrap()
                .stiffness
                .voigt,
            periodic::run(&sp, vol.as_ref(), 2).unwrap().stiffness.voigt,
        );
        // C(vol) − C(base) = K δ_ij δ_kl: normal block up by K, shear unchanged.
        for r in 0..6 {
            for c in 0..6 {
                let expect = if r < 3 && c < 3 { k } else { 0.0 };
                assert!(
                    (b[(r, c)] - a[(r, c)] - expect).abs() < 1e-9 * k,
                    "{packing} ({r},{c}): {} vs {expect}",
                    b[(r, c)] - a[(r, c)]
                );
            }
        }
    }
}

#[test]
fn the_lammps_form_matches_its_lattice_sum_on_fcc() {
    // Central FCC (ks = 0): T_b = kn δL + a_v (e_b − tr ε/3); with
    // b = kn L0²/Ω and α = a_v/(kn L0): C11 = b(1 + α)·1 − (2/3) b α,
    // C12 = b(1 + α)/2 − (2/3) b α, C44 = b(1 + α)/2 (lattice sums over
    // FCC's 6 bonds per site: Σn⁴ = 1, Σn_x²n_y² = 1/2).
    let sp = SpecimenParams {
        packing: Packing::Fcc,
        ..SpecimenParams::default()
    };
    let l0 = 2.0 * sp.radius_m;
    let probe = law::build(&LawParams {
        kn_over_ks: f64::INFINITY,
        ..LawParams::default()
    })
    .unwrap();
    let kn = probe.physics(sp.grown_radius(), l0).kn;
    let omega = Packing::Fcc.volume_per_site(sp.radius_m);
    let b = kn * l0 * l0 / omega;
    for alpha in [-0.6, -0.3, 0.4] {
        let l = law::build(&law_with(
            "volume_factor_bond",
            f64::INFINITY,
            "volume_factor_n",
            alpha * kn * l0,
        ))
        .unwrap();
        let c = periodic::run(&sp, l.as_ref(), 2).unwrap().stiffness.voigt;
        let (c11, c12, c44) = (
            b * (1.0 + alpha) - 2.0 / 3.0 * b * alpha,
            b * (1.0 + alpha) / 2.0 - 2.0 / 3.0 * b * alpha,
            b * (1.0 + alpha) / 2.0,
        );
        assert_relative_eq!(c[(0, 0)], c11, max_relative = 1e-9);
        assert_relative_eq!(c[(0, 1)], c12, max_relative = 1e-9);
        assert_relative_eq!(c[(3, 3)], c44, max_relative = 1e-9);
        // The bulk modulus is the springs' alone: K = (C11 + 2 C12)/3 = 2b/3.
        assert_relative_eq!(
            (c[(0, 0)] + 2.0 * c[(0, 1)]) / 3.0,
            2.0 * b / 3.0,
            max_relative = 1e-9
        );
    }
}

#[test]
fn calibration_reaches_nu_049_to_0499_in_every_direction_at_20_mpa() {
    for form in [VolumetricForm::Energy, VolumetricForm::VolumeFactor] {
        for packing in [Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            for nu in [0.49, 0.495, 0.499] {
                let c = calibrate(packing, form, 20e6, nu).unwrap();
                let d = &c.directional;
                assert!(
                    c.min_poisson_ratio >= nu - 1e-9,
                    "{form:?} {packing} {nu}: min ν {}",
                    c.min_poisson_ratio
                );
                assert!(
                    (d.zener_ratio - 1.0).abs() < 1e-6,
                    "{form:?} {packing}: Zener {}",
                    d.zener_ratio
                );
                for u in [&d.along_100, &d.along_110, &d.along_111] {
                    assert_relative_eq!(u.young_modulus_pa, 20e6, max_relative = 1e-8);
                }
                // K/G of an isotropic solid: 2(1 + ν)/(3(1 − 2ν)).
                assert_relative_eq!(
                    d.bulk_over_shear,
                    2.0 * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu)),
                    max_relative = 1e-6
                );
                // The closed form, independently of the periodic cell.
                let sp = SpecimenParams {
                    packing,
                    ..SpecimenParams::default()
                };
                let l = law::build(&c.law).unwrap();
                let (stiff, _) = LatticeBond::of(l.as_ref(), &sp).lattice(&sp);
                let u = stiff.uniaxial_x().unwrap();
                assert_relative_eq!(u.young_modulus_pa, 20e6, max_relative = 1e-8);
                assert_relative_eq!(u.poisson_ratio_1, nu, max_relative = 1e-8);
            }
        }
    }
    // The energy form is kn = ks with K = λ of the target.
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.49).unwrap();
    let mu = 20e6 / 2.98;
    assert_eq!(c.law.kn_over_ks, 1.0);
    assert_relative_eq!(
        c.law.parameters["bulk_modulus_pa"],
        49.0 * mu,
        max_relative = 1e-8
    );
    let (e, nu) = isotropic(49.0 * mu, mu);
    assert_relative_eq!(e, 20e6, max_relative = 1e-12);
    assert_relative_eq!(nu, 0.49, max_relative = 1e-12);
}

#[test]
fn calibration_refuses_nu_one_half_naming_the_field() {
    let e = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.5).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("target.poisson_ratio") && m.contains("[0, 0.5)"),
        "{m}"
    );
}

#[test]
fn the_energy_form_passes_the_validation_suite_at_working_parameters() {
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.49).unwrap();
    let l = law::build(&c.law).unwrap();
    let mut o = ValidateOptions::default();
    o.peers = false;
    let r = validate_law(l.as_ref(), &o);
    for name in [
        "network_balance",
        "network_objectivity",
        "network_gradient",
        "network_tangent",
        "network_loop",
        "patch",
        "solver_agreement",
    ] {
        let c = r.check(name).unwrap();
        assert!(c.passed && !c.note.starts_with("skipped"), "{name}: {c:?}");
    }
    assert!(r.passed, "{r:?}");
}

#[test]
fn the_lammps_form_is_not_conservative_and_the_suite_says_so() {
    // Forces on a bond depend on its neighbours' lengths, not through one
    // energy: around a closed loop of a cluster with surfaces the internal
    // forces do work. Balance, objectivity and the tangent still hold.
    let l = law::build(&law_with(
        "volume_factor_bond",
        1.0,
        "volume_factor_n",
        -2.0,
    ))
    .unwrap();
    let mut o = ValidateOptions::default();
    o.peers = false;
    o.solver_agreement = false;
    let r = validate_law(l.as_ref(), &o);
    for name in [
        "network_balance",
        "network_objectivity",
        "network_tangent",
        "patch",
    ] {
        assert!(r.check(name).unwrap().passed, "{name}: {:?}", r.check(name));
    }
    let lp = r.check("network_loop").unwrap();
    assert!(!lp.passed && lp.value > 1e-6, "{lp:?}");
}

fn cube_test(grips: GripMode, strain: f64) -> TestParams {
    TestParams {
        strain,
        steps: 1,
        unload: false,
        grips,
        measurement_sphere_diameter_m: 6e-3,
        breakpoints: Vec::new(),
        strain_rate_per_s: 0.0,
    }
}

#[test]
fn the_finite_10_mm_cube_gives_the_calibrated_nu_within_001() {
    // Sliding grips: a uniform stress state, which the lattice's ν describes.
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.49).unwrap();
    let l = law::build(&c.law).unwrap();
    let s = Specimen::build(&SpecimenParams::default()).unwrap();
    let r = uniaxial::run(
        &s,
        l.as_ref(),
        &cube_test(GripMode::Sliding, 1e-3),
        &SolverOptions::default(),
    )
    .unwrap()
    .result
    .summary;
    assert!(
        (r.poisson_ratio - 0.49).abs() < 0.01,
        "ν {}",
        r.poisson_ratio
    );
    assert!(
        (r.young_modulus_pa / 20e6 - 1.0).abs() < 0.02,
        "E {}",
        r.young_modulus_pa
    );
}

#[test]
fn explicit_dynamics_equals_statics_with_the_volumetric_term() {
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.45).unwrap();
    let l = law::build(&c.law).unwrap();
    let s = Specimen::build(&SpecimenParams {
        length_m: 3e-3,
        width_m: 3e-3,
        ..SpecimenParams::default()
    })
    .unwrap();
    let mut t = cube_test(GripMode::Sliding, 5e-3);
    t.measurement_sphere_diameter_m = 2e-3;
    let mut ex = SolverOptions::default();
    ex.method = SolverMethod::Explicit;
    ex.dynamics = DynamicsOptions {
        grip_velocity_m_per_s: 0.05,
        ..DynamicsOptions::default()
    };
    let a = uniaxial::run(&s, l.as_ref(), &t, &SolverOptions::default())
        .unwrap()
        .result
        .summary;
    let b = uniaxial::run(&s, l.as_ref(), &t, &ex)
        .unwrap()
        .result
        .summary;
    assert_relative_eq!(a.young_modulus_pa, b.young_modulus_pa, max_relative = 1e-4);
    assert!(
        (a.poisson_ratio - b.poisson_ratio).abs() < 1e-4,
        "{} vs {}",
        a.poisson_ratio,
        b.poisson_ratio
    );
}

#[test]
fn the_calibrated_lattice_is_isotropic_where_pair_springs_are_not() {
    // The same E and ν[100] = 0.49 from pair springs alone (BCC, kn/ks
    // 74.5) is a near-mechanism; with the volumetric term every direction
    // keeps ν ≥ 0.49.
    let pair = law::build(&LawParams {
        kn_over_ks: 74.5,
        ..LawParams::default()
    })
    .unwrap();
    let sp = SpecimenParams::default();
    let d = periodic::run(&sp, pair.as_ref(), 2)
        .unwrap()
        .stiffness
        .directional()
        .unwrap();
    assert!(d.along_111.poisson_ratio_1 < 0.2 && d.zener_ratio > 10.0);
    let c = calibrate(Packing::Bcc, VolumetricForm::Energy, 20e6, 0.49).unwrap();
    assert!(c.directional.along_111.poisson_ratio_1 >= 0.49 - 1e-9);
}
