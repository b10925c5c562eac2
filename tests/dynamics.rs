//! The explicit solver against independent values: analytic vibration
//! periods of a bonded pair, energy conservation, the stability limit,
//! agreement with the static solver, insensitivity to rate and damping,
//! and thread-count invariance.

use nalgebra::Vector3;
use rubberdem::experiment::{uniaxial, GripMode, TestParams};
use rubberdem::law::{self, BondLaw, LawParams};
use rubberdem::solver::dynamics::{DampingKind, DynamicsOptions, Explicit};
use rubberdem::solver::{with_threads, SolverMethod, SolverOptions, State, System};
use rubberdem::specimen::{Bond, Packing, ParticleId, Specimen, SpecimenParams};

mod common;

fn pair() -> Specimen {
    let r = 3e-4;
    let r0 = Vector3::new(2.0 * r, 0.0, 0.0);
    Specimen {
        params: SpecimenParams::default(),
        positions: vec![Vector3::zeros(), r0],
        bonds: vec![Bond::new(ParticleId(0), ParticleId(1), r0)],
        periodic: None,
    }
}

/// A BCC cube of side `side_m` (the paper's spheres and packing).
fn cube(side_m: f64) -> Specimen {
    common::cube(Packing::Bcc, side_m)
}

fn law() -> Box<dyn BondLaw> {
    law::build(&LawParams::default()).unwrap()
}

fn undamped() -> DynamicsOptions {
    DynamicsOptions {
        damping: DampingKind::None,
        ..DynamicsOptions::default()
    }
}

/// Period of the oscillation of `signal` from its upward zero crossings
/// (linear interpolation), averaged over all full periods.
fn period(signal: &[f64], dt: f64) -> f64 {
    let crossings: Vec<f64> = signal
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < 0.0 && w[1] >= 0.0)
        .map(|(k, w)| (k as f64 + w[0] / (w[0] - w[1])) * dt)
        .collect();
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn bonded_pair_vibrates_at_the_analytic_periods_and_conserves_energy() {
    let s = pair();
    let law = law();
    let mut sys = System::new(&s, law.as_ref());
    let (kn, ks) = (sys.physics[0].kn, sys.physics[0].ks);
    let mut ex = Explicit::new(&sys, vec![false; 12], &undamped()).unwrap();
    let m = ex.mass;
    // Normal mode: reduced mass m/2. Shear mode: the relative transverse
    // displacement u (mass m/2) and the mean rotation θ (inertia 2I) share
    // the spring ks (u − L θ)², L = 2R, I = 2/5 m R²: ω² = ks (2/m + L²/(2I)) = 7 ks/m.
    let omega_n = (2.0 * kn / m).sqrt();
    let omega_s = (7.0 * ks / m).sqrt();
    let dt = 2.0 * std::f64::consts::PI / omega_n / 4000.0;
    ex.set_time_step_unchecked(dt);
    let mut state = State::reference(2);
    let a = 1e-3 * 6e-4;
    state.u[1] = Vector3::new(a, 0.0, 0.0);
    state.u[0] = Vector3::new(-a, 0.0, 0.0);
    let e0 = sys.energy(&state).unwrap();
    let (mut stretch, mut max_drift) = (Vec::new(), 0.0f64);
    for k in 0..100_000 {
        ex.step(&mut sys, &mut state);
        stretch.push(state.u[1].x - state.u[0].x);
        if k % 100 == 0 {
            let e = sys.energy(&state).unwrap() + ex.kinetic_energy();
            max_drift = max_drift.max((e - e0).abs() / e0);
        }
    }
    let tn = period(&stretch, dt);
    assert!(
        (tn * omega_n / (2.0 * std::f64::consts::PI) - 1.0).abs() < 1e-4,
        "normal period {tn:e}"
    );
    assert!(max_drift < 1e-6, "energy drift {max_drift:e}");
    // Shear mode: opposite transverse offsets (no rotation yet).
    let mut ex = Explicit::new(&sys, vec![false; 12], &undamped()).unwrap();
    ex.set_time_step_unchecked(dt);
    let mut state = State::reference(2);
    state.u[1] = Vector3::new(0.0, a, 0.0);
    state.u[0] = Vector3::new(0.0, -a, 0.0);
    let mut shear = Vec::new();
    for _ in 0..100_000 {
        ex.step(&mut sys, &mut state);
        // The oscillating part: transverse stretch minus the rigid rotation.
        let rot = state.q[0].scaled_axis().z + state.q[1].scaled_axis().z;
        shear.push(state.u[1].y - state.u[0].y - 0.5 * rot * 6e-4);
    }
    let mean = shear.iter().sum::<f64>() / shear.len() as f64;
    let centred: Vec<f64> = shear.iter().map(|v| v - mean).collect();
    let ts = period(&centred, dt);
    assert!(
        (ts * omega_s / (2.0 * std::f64::consts::PI) - 1.0).abs() < 1e-4,
        "shear period {ts:e}"
    );
}

#[test]
fn bond_dashpots_only_dissipate_and_spare_rigid_motion() {
    let s = pair();
    let law = law();
    let mut sys = System::new(&s, law.as_ref());
    let opts = DynamicsOptions {
        damping: DampingKind::Bond,
        bond_damping: 0.2,
        ..DynamicsOptions::default()
    };
    let mut ex = Explicit::new(&sys, vec![false; 12], &opts).unwrap();
    ex.set_time_step_unchecked(0.05 * ex.dt_critical);
    let mut state = State::reference(2);
    state.u[1] = Vector3::new(1e-7, 3e-8, -2e-8);
    let mut last = sys.energy(&state).unwrap();
    for _ in 0..40_000 {
        ex.step(&mut sys, &mut state);
        let e = sys.energy(&state).unwrap() + ex.kinetic_energy();
        // Passive: the total energy never grows (beyond the integrator's
        // O((ω dt)²) oscillation, bounded here by 1 %).
        assert!(e <= last * 1.01 + 1e-30, "energy grew: {e:e} > {last:e}");
        last = last.min(e);
    }
    assert!(
        last < 0.05
            * sys
                .energy(&{
                    let mut s0 = State::reference(2);
                    s0.u[1] = Vector3::new(1e-7, 3e-8, -2e-8);
                    s0
                })
                .unwrap()
    );
    // A rigid translation plus rotation of the pair is not damped.
    let mut ex = Explicit::new(&sys, vec![false; 12], &opts).unwrap();
    let w = Vector3::new(0.0, 0.0, 50.0);
    let c = 0.5 * s.positions[1];
    for p in 0..2 {
        ex.v[p] = Vector3::new(0.01, 0.0, 0.0) + w.cross(&(s.positions[p] - c));
        ex.w[p] = w;
    }
    let mut state = State::reference(2);
    let k0 = ex.kinetic_energy();
    for _ in 0..20 {
        ex.step(&mut sys, &mut state);
    }
    assert!(
        (ex.kinetic_energy() - k0).abs() / k0 < 1e-4,
        "{} vs {k0}",
        ex.kinetic_energy()
    );
}

#[test]
fn time_step_above_critical_is_refused_and_diverges_when_forced() {
    let s = pair();
    let law = law();
    let mut sys = System::new(&s, law.as_ref());
    let ex = Explicit::new(&sys, vec![false; 12], &undamped()).unwrap();
    // For the pair the bound is sharp: dt_crit = 2/ω_n.
    let omega_n = (2.0 * sys.physics[0].kn / ex.mass).sqrt();
    assert!((ex.dt_critical * omega_n / 2.0 - 1.0).abs() < 1e-9);
    let over = DynamicsOptions {
        time_step_s: 1.01 * ex.dt_critical,
        ..undamped()
    };
    let err = Explicit::new(&sys, vec![false; 12], &over)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("dynamics.time_step_s") && err.contains("critical"),
        "{err}"
    );
    let mut run = |factor: f64| {
        let mut ex = Explicit::new(&sys, vec![false; 12], &undamped()).unwrap();
        ex.set_time_step_unchecked(factor * ex.dt_critical);
        let mut state = State::reference(2);
        state.u[1].x = 1e-9;
        for _ in 0..2000 {
            ex.step(&mut sys, &mut state);
        }
        (state.u[1].x - state.u[0].x).abs()
    };
    let (above, below) = (run(1.02), run(0.98));
    assert!(
        above.is_nan() || above > 1e-6,
        "forced above critical must diverge: {above:e} (below {below:e})"
    );
    assert!(below < 2e-9, "below critical must stay bounded: {below:e}");
    // A free lattice vibrates stably at the default step.
    let lattice = cube(3e-3);
    let mut sys = System::new(&lattice, law.as_ref());
    let mut ex = Explicit::new(&sys, vec![false; 6 * lattice.len()], &undamped()).unwrap();
    let mut state = State::reference(lattice.len());
    for (k, u) in state.u.iter_mut().enumerate() {
        u.x = 1e-8 * ((k * 7919) % 13) as f64;
    }
    let e0 = sys.energy(&state).unwrap();
    for _ in 0..5000 {
        ex.step(&mut sys, &mut state);
    }
    // Stable: bounded, with the energy oscillating by O((ω dt)²) about its
    // start (velocity Verlet conserves a shadow energy, not E itself).
    let e = sys.energy(&state).unwrap() + ex.kinetic_energy();
    assert!((e - e0).abs() / e0 < 0.2, "lattice energy {e:e} vs {e0:e}");
    assert!(state.u.iter().all(|u| u.norm() < 1e-6));
}

fn small_test(strain: f64, grips: GripMode) -> TestParams {
    TestParams {
        strain,
        steps: 1,
        unload: false,
        grips,
        measurement_sphere_diameter_m: 2e-3,
        breakpoints: Vec::new(),
        strain_rate_per_s: 0.0,
    }
}

fn explicit(dynamics: DynamicsOptions) -> SolverOptions {
    let mut o = SolverOptions::default();
    o.method = SolverMethod::Explicit;
    o.dynamics = dynamics;
    o
}

fn fast() -> DynamicsOptions {
    DynamicsOptions {
        grip_velocity_m_per_s: 0.05,
        ..DynamicsOptions::default()
    }
}

#[test]
fn explicit_and_static_agree() {
    for packing in [Packing::Bcc, Packing::Fcc] {
        let s = common::cube(packing, 3e-3);
        for ratio in [2.0, 4.5] {
            let law = law::build(&LawParams {
                kn_over_ks: ratio,
                ..LawParams::default()
            })
            .unwrap();
            for strain in [0.005, -0.005] {
                for grips in [GripMode::Clamped, GripMode::Sliding] {
                    let t = small_test(strain, grips);
                    let a = uniaxial::run(&s, law.as_ref(), &t, &SolverOptions::default())
                        .unwrap()
                        .result
                        .summary;
                    // The default (FIRE) and the paper's local damping.
                    let local = DynamicsOptions {
                        damping: DampingKind::Local,
                        ..fast()
                    };
                    for dynamics in [fast(), local] {
                        let b = uniaxial::run(&s, law.as_ref(), &t, &explicit(dynamics.clone()))
                            .unwrap()
                            .result
                            .summary;
                        let de =
                            (a.young_modulus_pa - b.young_modulus_pa).abs() / a.young_modulus_pa;
                        let dn = (a.poisson_ratio - b.poisson_ratio).abs()
                            / a.poisson_ratio.abs().max(1e-3);
                        assert!(
                            de < 5e-3 && dn < 5e-3,
                            "{packing} {ratio} {strain} {grips:?} {:?}: dE {de:e}, dnu {dn:e}",
                            dynamics.damping
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn rate_and_damping_do_not_change_the_quasi_static_answer() {
    let s = cube(3e-3);
    let law = law();
    let t = small_test(0.005, GripMode::Clamped);
    let base = uniaxial::run(&s, law.as_ref(), &t, &explicit(fast()))
        .unwrap()
        .result
        .summary;
    let slower = DynamicsOptions {
        grip_velocity_m_per_s: 0.025,
        ..fast()
    };
    let less_damped = DynamicsOptions {
        damping: DampingKind::Local,
        local_damping: 0.5,
        ..fast()
    };
    let paper = DynamicsOptions {
        damping: DampingKind::Local,
        ..fast()
    };
    let viscous = DynamicsOptions {
        damping: DampingKind::Viscous,
        viscous_damping: 0.05,
        ..fast()
    };
    let dashpots = DynamicsOptions {
        damping: DampingKind::Bond,
        bond_damping: 0.5,
        ..fast()
    };
    for opts in [slower, less_damped, paper, viscous, dashpots] {
        let r = uniaxial::run(&s, law.as_ref(), &t, &explicit(opts.clone()))
            .unwrap()
            .result
            .summary;
        let de = (r.young_modulus_pa - base.young_modulus_pa).abs() / base.young_modulus_pa;
        let dn = (r.poisson_ratio - base.poisson_ratio).abs();
        // Tolerance: the unbalanced-force ratio 1e-6 leaves ~1e-5 in E and ν.
        assert!(de < 1e-3 && dn < 1e-3, "{opts:?}: dE {de:e} dnu {dn:e}");
    }
}

#[test]
fn explicit_runs_are_bit_identical_on_one_and_two_threads() {
    let s = cube(3e-3);
    let law = law();
    let t = small_test(0.005, GripMode::Sliding);
    let run = |threads| {
        with_threads(threads, || {
            uniaxial::run(&s, law.as_ref(), &t, &explicit(fast()))
                .unwrap()
                .state
                .u
                .iter()
                .flat_map(|u| u.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
                .collect::<Vec<u64>>()
        })
    };
    assert_eq!(run(1), run(2));
}

/// A law with history runs in the explicit solver step by step: a Maxwell
/// bond held at a fixed stretch relaxes its branch force exactly as
/// exp(−t/τ) (closed form of dq/dt = −q/τ at constant stretch).
#[test]
fn explicit_steps_integrate_a_maxwell_bond_in_time() {
    let s = pair();
    let mut p = LawParams {
        name: "maxwell_bond".into(),
        ..LawParams::default()
    };
    p.parameters.insert("maxwell_ratio".into(), 1.0);
    p.parameters.insert("relaxation_time_s".into(), 1e-4);
    let law = law::build(&p).unwrap();
    let mut sys = System::new(&s, law.as_ref());
    let mut ex = Explicit::new(&sys, vec![true; 12], &undamped()).unwrap();
    let dt = 1e-6;
    ex.set_time_step_unchecked(dt);
    let mut state = State::reference(2);
    state.u[1].x = 1e-6; // held stretch: every degree of freedom fixed
    ex.step(&mut sys, &mut state);
    let q1 = sys.history[0];
    assert!(q1.abs() > 0.0);
    for _ in 0..199 {
        ex.step(&mut sys, &mut state);
    }
    let expected = q1 * (-199.0 * dt / 1e-4f64).exp();
    assert!(
        (sys.history[0] / expected - 1.0).abs() < 1e-9,
        "{} vs {expected}",
        sys.history[0]
    );
    // The first step ramps the stretch over dt: q1 = m kn δ (τ/dt)(1 − e^(−dt/τ)).
    let kn = sys.physics[0].kn;
    let q1_closed = kn * 1e-6 * (1e-4 / dt) * (1.0 - (-dt / 1e-4f64).exp());
    assert!(
        (q1.abs() / q1_closed - 1.0).abs() < 1e-9,
        "{q1} vs {q1_closed}"
    );
}

/// The static solver's clock: a Maxwell-bond specimen loaded fast is
/// stiffer than loaded slowly, and the ratio matches the infinite lattice
/// driven along the same stations (sliding grips: the BCC cube deforms
/// affinely).
#[test]
fn static_clock_gives_the_rate_effect_of_the_lattice() {
    use rubberdem::experiment::periodic::uniaxial_path;
    let mut p = LawParams {
        name: "maxwell_bond".into(),
        ..LawParams::default()
    };
    p.parameters.insert("maxwell_ratio".into(), 1.0);
    p.parameters.insert("relaxation_time_s".into(), 1.0);
    let law = law::build(&p).unwrap();
    let spec = SpecimenParams {
        radius_m: 1e-3,
        ..SpecimenParams::default()
    };
    let s = Specimen::build(&spec).unwrap();
    let stress = |rate: f64| {
        let t = TestParams {
            strain: 0.01,
            steps: 4,
            grips: GripMode::Sliding,
            strain_rate_per_s: rate,
            measurement_sphere_diameter_m: 4e-3,
            ..TestParams::default()
        };
        let r = uniaxial::run(&s, law.as_ref(), &t, &SolverOptions::default()).unwrap();
        r.result.summary.young_modulus_grip_occupied_pa
    };
    let lattice = |rate: f64| {
        let stations: Vec<(f64, f64)> = (1..=4)
            .map(|k| (0.0025 * k as f64, 0.0025 / rate))
            .collect();
        uniaxial_path(&spec, law.as_ref(), &stations)
            .unwrap()
            .last()
            .unwrap()
            .nominal_stress_pa
    };
    let (fast, slow) = (stress(1.0), stress(0.001));
    assert!(fast > 1.2 * slow, "{fast} vs {slow}");
    let want = lattice(1.0) / lattice(0.001);
    assert!(
        (fast / slow / want - 1.0).abs() < 0.01,
        "{} vs {want}",
        fast / slow
    );
}

/// The default explicit protocol on the paper's own 10 mm cube (5,488 BCC
/// spheres; FCC and HCP at R = 0.3 mm too): the static solver's E and ν
/// to 0.5 %, in tension with clamped grips and compression with sliding
/// ones, and in a few thousand steps (the paper's protocol, local damping
/// with grips at 1 mm/s, did not finish in 47 minutes).
#[test]
fn the_default_explicit_protocol_reaches_the_static_equilibrium_of_the_papers_cube() {
    let law = law();
    for packing in [Packing::Bcc, Packing::Fcc, Packing::Hcp] {
        let s = Specimen::build(&SpecimenParams {
            packing,
            ..SpecimenParams::default()
        })
        .unwrap();
        for (strain, grips) in [(0.01, GripMode::Clamped), (-0.01, GripMode::Sliding)] {
            let t = TestParams {
                measurement_sphere_diameter_m: 6e-3,
                ..small_test(strain, grips)
            };
            let a = uniaxial::run(&s, law.as_ref(), &t, &SolverOptions::default()).unwrap();
            let b =
                uniaxial::run(&s, law.as_ref(), &t, &explicit(DynamicsOptions::default())).unwrap();
            let (a, steps) = (a.result.summary, b.result.explicit_steps.unwrap());
            let b = b.result.summary;
            let de = (a.young_modulus_pa - b.young_modulus_pa).abs() / a.young_modulus_pa;
            let dn = (a.poisson_ratio - b.poisson_ratio).abs() / a.poisson_ratio.abs();
            assert!(
                de < 5e-3 && dn < 5e-3,
                "{packing} {strain}: dE {de:e}, dnu {dn:e}"
            );
            assert!(steps < 20_000, "{packing} {strain}: {steps} steps");
        }
    }
}

/// FIRE is a minimiser: a law with history is refused it by name, and the
/// default then uses the paper's local damping (its load path matters).
#[test]
fn fire_is_refused_for_a_law_with_history_and_auto_falls_back_to_local_damping() {
    let s = cube(3e-3);
    let mut lp = LawParams {
        name: "mullins_bond".into(),
        ..LawParams::default()
    };
    lp.parameters.insert("damage".into(), 0.3);
    let law = law::build(&lp).unwrap();
    let sys = System::new(&s, law.as_ref());
    let fire = DynamicsOptions {
        damping: DampingKind::Fire,
        ..DynamicsOptions::default()
    };
    let Err(e) = Explicit::new(&sys, vec![false; 6 * s.len()], &fire) else {
        panic!("FIRE accepted for a law with history");
    };
    assert!(e.to_string().contains("solver.dynamics.damping"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let t = small_test(0.005, GripMode::Clamped);
    let a = uniaxial::run(&s, law.as_ref(), &t, &SolverOptions::default())
        .unwrap()
        .result
        .summary;
    let slow = DynamicsOptions {
        grip_velocity_m_per_s: 0.01,
        ..DynamicsOptions::default()
    };
    let b = uniaxial::run(&s, law.as_ref(), &t, &explicit(slow))
        .unwrap()
        .result
        .summary;
    let de = (a.young_modulus_pa - b.young_modulus_pa).abs() / a.young_modulus_pa;
    assert!(de < 5e-3, "dE {de:e}");
}

/// A small free BCC cube (every particle free, rotations included), set
/// vibrating from random displacements and rotations, keeps its total
/// energy without damping: velocity Verlet is symplectic, so the energy
/// oscillates by O((ω dt)²) and does not drift. Over 10⁵ steps at 1/500 of
/// the critical step the largest relative change must stay below 1e-6.
#[test]
fn a_free_specimen_conserves_its_energy_over_a_hundred_thousand_steps() {
    let s = cube(2.0e-3);
    let n = s.len();
    assert!(n >= 16 && s.bonds.len() >= 40, "{n} particles");
    let law = law();
    let mut sys = System::new(&s, law.as_ref());
    let mut ex = Explicit::new(&sys, vec![false; 6 * n], &undamped()).unwrap();
    ex.set_time_step_unchecked(2e-3 * ex.dt_critical);
    let mut state = State::reference(n);
    // A deterministic spread of displacements (1e-3 of R) and rotations.
    let mut seed = 12345u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for p in 0..n {
        state.u[p] = Vector3::new(next(), next(), next()) * 3e-7;
        state.q[p] =
            nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(next(), next(), next()) * 1e-3);
    }
    let e0 = sys.energy(&state).unwrap();
    assert!(e0 > 0.0);
    let mut worst = 0.0f64;
    for k in 0..100_000 {
        ex.advance(&mut sys, &mut state).unwrap();
        if k % 97 == 0 {
            let e = sys.energy(&state).unwrap() + ex.kinetic_energy();
            worst = worst.max((e - e0).abs() / e0);
        }
    }
    eprintln!("{n} particles, E0 {e0:e} J, largest relative energy change {worst:e}");
    assert!(worst < 1e-6, "largest relative energy change {worst:e}");
}

/// The explicit step's bond loop (the linear contact bond in SIMD lanes,
/// runs of 64 bonds) gives the same bits as the law's loads bond by bond,
/// and the forces of the full response the statics use, on a displaced and
/// rotated cube.
#[test]
fn the_bond_loop_in_lanes_equals_the_bond_by_bond_loads() {
    let s = cube(3e-3);
    assert!(s.bonds.len() > 200, "several runs and a partial one");
    let law = law();
    let sys = System::new(&s, law.as_ref());
    let mut state = State::reference(s.len());
    for p in 0..s.len() {
        let x = p as f64;
        state.u[p] = Vector3::new((0.7 * x).sin(), (1.3 * x).cos(), (0.3 * x).sin()) * 1e-6;
        state.q[p] = nalgebra::UnitQuaternion::from_scaled_axis(
            Vector3::new((1.1 * x).cos(), (0.5 * x).sin(), (2.3 * x).cos()) * 0.02,
        );
    }
    let lanes = sys.bond_loads(&state);
    let full = sys.responses(&state, false);
    for (b, load) in lanes.iter().enumerate() {
        let kin = sys.kinematics(&state, b);
        let single = law.loads(&sys.physics[b], &kin, &[]);
        let bits = |v: &Vector3<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&load.force_i), bits(&single.force_i), "bond {b}");
        assert_eq!(bits(&load.torque_i), bits(&single.torque_i), "bond {b}");
        assert_eq!(bits(&load.torque_j), bits(&single.torque_j), "bond {b}");
        let f = full[b].force_i().norm().max(1e-300);
        assert!(
            (load.force_i - full[b].force_i()).norm() / f < 1e-12,
            "bond {b}"
        );
        assert!(
            (load.torque_j - full[b].torque_j()).norm() / (f * 3e-4) < 1e-12,
            "bond {b}"
        );
    }
}

/// The explicit step's team (`solver::team`) deals each pass's pieces to
/// the threads and lets them take each other's: on a cube big enough for
/// several pieces per thread in the passes (1,024 spheres: 4 particle
/// chunks, 3,375 bonds: 14 bond runs), the bits after 150 steps are the same on 1, 2
/// and 3 threads, for FIRE (its mixing and sums) and for bond dashpots
/// with the volumetric star term (the dashpot and star passes). (The test
/// above, on 128 spheres, is one particle chunk: it cannot see how chunks
/// are dealt; a chunk size that depended on the thread count fails here
/// and passes there.)
#[test]
fn explicit_steps_are_bit_identical_on_one_two_and_three_threads() {
    let s = cube(6e-3);
    assert!(
        s.len() > 3 * 256 && s.bonds.len() > 12 * 256,
        "{} spheres, {} bonds: too few pieces for the test",
        s.len(),
        s.bonds.len()
    );
    let calibrated = rubberdem::study::incompressible::calibrate(
        Packing::Bcc,
        rubberdem::study::incompressible::VolumetricForm::Energy,
        20e6,
        0.45,
    )
    .unwrap();
    let cases = [
        (LawParams::default(), DampingKind::Fire),
        (calibrated.law, DampingKind::Bond),
    ];
    for (params, damping) in cases {
        let law = law::build(&params).unwrap();
        let run = |threads| {
            with_threads(threads, || {
                let mut sys = System::new(&s, law.as_ref());
                let options = DynamicsOptions {
                    damping,
                    ..DynamicsOptions::default()
                };
                let mut ex = Explicit::new(&sys, vec![false; 6 * s.len()], &options).unwrap();
                let mut state = State::reference(s.len());
                // A smooth, non-symmetric start, so that every bond pushes.
                for (p, u) in state.u.iter_mut().enumerate() {
                    let x = s.positions[p] / 3e-3;
                    *u = 1e-6 * Vector3::new((3.0 * x.y).sin(), (2.0 * x.z).cos(), x.x * x.y);
                }
                for _ in 0..150 {
                    ex.step(&mut sys, &mut state);
                }
                let bits = |v: &[Vector3<f64>]| -> Vec<u64> {
                    v.iter()
                        .flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                        .collect()
                };
                let q: Vec<u64> = state
                    .q
                    .iter()
                    .flat_map(|q| q.coords.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                    .collect();
                assert!(ex.ratio.is_finite() && ex.ratio > 0.0, "ratio {}", ex.ratio);
                (
                    bits(&state.u),
                    q,
                    bits(&ex.v),
                    bits(&ex.w),
                    ex.ratio.to_bits(),
                )
            })
        };
        let one = run(1);
        assert_eq!(one, run(2), "{damping:?}: 1 and 2 threads");
        assert_eq!(one, run(3), "{damping:?}: 1 and 3 threads");
    }
}
