//! The gripped uniaxial test against independent values: energy
//! conservation, reversibility, objectivity, finite-strain theory, the
//! periodic limit, unit invariance and thread-count invariance.

use nalgebra::{UnitQuaternion, Vector3};
use rubberdem::experiment::uniaxial::UniaxialSummary;
use rubberdem::experiment::{periodic, uniaxial, GripMode, TestParams};
use rubberdem::law::{self, BondLaw, LawParams};
use rubberdem::solver::{with_threads, SolverOptions};
use rubberdem::specimen::{Packing, Specimen, SpecimenParams};
use rubberdem::theory;

mod common;
use common::cube;

fn law() -> Box<dyn BondLaw> {
    law::build(&LawParams::default()).unwrap()
}

fn test(strain: f64, steps: usize, grips: GripMode, sphere: f64) -> TestParams {
    TestParams {
        strain,
        steps,
        grips,
        unload: false,
        measurement_sphere_diameter_m: sphere,
        breakpoints: Vec::new(),
        strain_rate_per_s: 0.0,
    }
}

#[test]
fn grip_work_equals_stored_energy_and_unloading_returns_to_start() {
    for (packing, grips) in [
        (Packing::Bcc, GripMode::Clamped),
        (Packing::Fcc, GripMode::Clamped),
        (Packing::Fcc, GripMode::Sliding),
    ] {
        {
            let s = cube(packing, 3.5e-3);
            let law = law();
            let mut t = test(0.02, 8, grips, 2e-3);
            t.unload = true;
            let run = uniaxial::run(&s, law.as_ref(), &t, &SolverOptions::default())
                .unwrap_or_else(|e| panic!("{packing} {grips:?}: {e}"));
            let path = &run.result.path;
            // Work of the grips ∫ F dΔ, Δ = ε L0, by Simpson's rule over the
            // loading branch (F is smooth in Δ, and the law stores all work).
            let l0 = run.probes.grip_length0;
            let mut pts = vec![(0.0, 0.0)];
            pts.extend(
                path.iter()
                    .filter(|p| !p.unloading)
                    .map(|p| (p.measurement.strain * l0, p.measurement.grip_force_n)),
            );
            let h = pts[1].0 - pts[0].0;
            let mut work = pts[0].1 + pts[pts.len() - 1].1;
            for (k, p) in pts.iter().enumerate().take(pts.len() - 1).skip(1) {
                work += if k % 2 == 1 { 4.0 } else { 2.0 } * p.1;
            }
            work *= h / 3.0;
            let peak = path.iter().rfind(|p| !p.unloading).unwrap();
            let err = (work - peak.energy_j).abs() / peak.energy_j;
            assert!(
                err < 1e-8,
                "{packing} {grips:?}: work {work:e} vs energy {:e} ({err:e})",
                peak.energy_j
            );
            // Unloaded: back at the reference, no energy left.
            let last = path.last().unwrap();
            assert!(last.unloading && last.measurement.strain.abs() < 1e-15);
            assert!(last.energy_j < 1e-16 * peak.energy_j.max(1.0) + 1e-12 * peak.energy_j);
            let max_u = run.state.u.iter().map(|u| u.norm()).fold(0.0, f64::max);
            assert!(
                max_u < 1e-9 * s.params.radius_m,
                "residual displacement {max_u:e}"
            );
        }
    }
}

#[test]
fn rotating_the_deformed_specimen_changes_no_bond_force() {
    let s = cube(Packing::Bcc, 3.5e-3);
    let law = law();
    let run = uniaxial::run(
        &s,
        law.as_ref(),
        &test(0.03, 2, GripMode::Clamped, 2e-3),
        &SolverOptions::default(),
    )
    .unwrap();
    let before = run.system.responses(&run.state, false);
    let rot = UnitQuaternion::from_scaled_axis(
        Vector3::new(1.0, -2.0, 0.7).normalize() * 30f64.to_radians(),
    );
    let mut turned = run.state.clone();
    for (p, x0) in s.positions.iter().enumerate() {
        let x = x0 + run.state.u[p];
        turned.u[p] = rot * x - x0;
        turned.q[p] = rot * run.state.q[p];
    }
    let after = run.system.responses(&turned, false);
    let fmax = before
        .iter()
        .map(|r| r.force_j().norm())
        .fold(0.0, f64::max);
    for (a, b) in before.iter().zip(&after) {
        assert!((a.force_j().norm() - b.force_j().norm()).abs() < 1e-10 * fmax);
        assert!((rot * a.force_j() - b.force_j()).norm() < 1e-10 * fmax);
    }
    // A rigid rotation of the reference state carries no force at all.
    let mut rigid = run.state.clone();
    for (p, x0) in s.positions.iter().enumerate() {
        rigid.u[p] = rot * x0 - x0;
        rigid.q[p] = rot;
    }
    let r = run.system.responses(&rigid, false);
    assert!(r.iter().all(|b| b.force_j().norm() < 1e-10 * fmax));
}

#[test]
fn tension_and_compression_straddle_the_small_strain_modulus_as_finite_strain_theory_says() {
    let sp = SpecimenParams::default();
    let law = law();
    let phys = law.physics(sp.radius_m, 2.0 * sp.radius_m);
    let (kn, ks) = (phys.kn, phys.ks);
    // Finite-strain Cauchy–Born secant moduli of the infinite lattice.
    let secant = |e: f64| {
        theory::uniaxial_finite(Packing::Bcc, sp.radius_m, sp.cutoff(), kn, ks, e)
            .unwrap()
            .kirchhoff_stress_pa
            / e
    };
    let e0 = periodic::run(&sp, law.as_ref(), 2)
        .unwrap()
        .young_modulus_pa;
    let (t_theory, c_theory) = (secant(0.01), secant(-0.01));
    assert!((secant(1e-6) - e0).abs() / e0 < 1e-5);
    // Finite specimen with sliding grips (uniaxial stress in the middle).
    let s = cube(Packing::Bcc, 5e-3);
    let e_of = |strain: f64| {
        uniaxial::run(
            &s,
            law.as_ref(),
            &test(strain, 2, GripMode::Sliding, 3e-3),
            &SolverOptions::default(),
        )
        .unwrap()
        .result
        .summary
        .young_modulus_pa
    };
    let (t, c) = (e_of(0.01), e_of(-0.01));
    let small = e_of(1e-4);
    // Both within the geometric nonlinearity of the small-strain value, and
    // the difference with the sign and (within 30 %) size theory predicts.
    let nonlin = (t_theory - c_theory).abs() / e0;
    assert!(
        nonlin > 1e-4 && nonlin < 0.2,
        "theory nonlinearity {nonlin}"
    );
    assert!((t - small).abs() / small < 2.0 * nonlin && (c - small).abs() / small < 2.0 * nonlin);
    assert_eq!(
        (t - c).signum(),
        (t_theory - c_theory).signum(),
        "tension {t:e}, compression {c:e}"
    );
    let ratio = ((t - c) / small) / ((t_theory - c_theory) / e0);
    assert!(
        (ratio - 1.0).abs() < 0.3,
        "finite specimen vs theory asymmetry ratio {ratio}"
    );
}

#[test]
fn finite_specimen_approaches_the_infinite_lattice() {
    let law = law();
    let sp = SpecimenParams::default();
    let phys = law.physics(sp.radius_m, 2.0 * sp.radius_m);
    let strain = 1e-3;
    let exact = theory::uniaxial_finite(
        Packing::Bcc,
        sp.radius_m,
        sp.cutoff(),
        phys.kn,
        phys.ks,
        strain,
    )
    .unwrap();
    let (e_exact, nu_exact) = (
        exact.kirchhoff_stress_pa / strain,
        -exact.lateral_strain / strain,
    );
    let mut clamped = Vec::new();
    for size in [3e-3, 5e-3, 7e-3, 9e-3] {
        let s = cube(Packing::Bcc, size);
        // Laterally free grips: the affine field of uniaxial stress is an
        // exact equilibrium of the traction-free BCC specimen (every free
        // surface carries σ·n = 0), so any size gives the infinite lattice's
        // finite-strain values.
        let r = uniaxial::run(
            &s,
            law.as_ref(),
            &test(strain, 1, GripMode::Sliding, 0.6 * size),
            &SolverOptions::default(),
        )
        .unwrap();
        let m = r.result.summary;
        assert!(
            (m.young_modulus_pa - e_exact).abs() / e_exact < 1e-6,
            "{size}: E {} vs {e_exact}",
            m.young_modulus_pa
        );
        assert!(
            (m.poisson_ratio - nu_exact).abs() < 1e-6,
            "{size}: nu {} vs {nu_exact}",
            m.poisson_ratio
        );
        // Clamped grips restrain the ends: E differs, and converges with size.
        let c = uniaxial::run(
            &s,
            law.as_ref(),
            &test(strain, 1, GripMode::Clamped, 0.6 * size),
            &SolverOptions::default(),
        )
        .unwrap();
        clamped.push(c.result.summary.young_modulus_grip_occupied_pa);
    }
    let steps: Vec<f64> = clamped
        .windows(2)
        .map(|w| (w[1] - w[0]).abs() / w[1])
        .collect();
    assert!(
        steps[0] > steps[1] && steps[1] > steps[2],
        "clamped E {clamped:?}"
    );
}

#[test]
fn results_do_not_depend_on_the_unit_system() {
    // The same test in SI and in mm–N–MPa: every length ×1e3, E* ×1e-6.
    let law_si = law();
    let law_mm = law::build(&LawParams {
        estar_pa: 20.0,
        ..LawParams::default()
    })
    .unwrap();
    let si = SpecimenParams {
        length_m: 3.5e-3,
        width_m: 3.5e-3,
        ..SpecimenParams::default()
    };
    let mm = SpecimenParams {
        radius_m: 0.3,
        length_m: 3.5,
        width_m: 3.5,
        ..SpecimenParams::default()
    };
    let (s_si, s_mm) = (Specimen::build(&si).unwrap(), Specimen::build(&mm).unwrap());
    let t_si = test(0.01, 2, GripMode::Clamped, 2e-3);
    let t_mm = test(0.01, 2, GripMode::Clamped, 2.0);
    let a = uniaxial::run(&s_si, law_si.as_ref(), &t_si, &SolverOptions::default())
        .unwrap()
        .result
        .summary;
    let b = uniaxial::run(&s_mm, law_mm.as_ref(), &t_mm, &SolverOptions::default())
        .unwrap()
        .result
        .summary;
    assert!((a.young_modulus_pa / 1e6 - b.young_modulus_pa).abs() / b.young_modulus_pa < 1e-9);
    assert!((a.poisson_ratio - b.poisson_ratio).abs() < 1e-9);
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let s = cube(Packing::Bcc, 4e-3);
    let law = law();
    let t = test(0.01, 2, GripMode::Clamped, 2e-3);
    // Both linear paths: the factorisation and multigrid CG.
    for linear in [
        rubberdem::solver::LinearSolver::Direct,
        rubberdem::solver::LinearSolver::Cg,
    ] {
        let mut o = SolverOptions::default();
        o.linear = linear;
        let run = |threads: usize| {
            with_threads(threads, || {
                let r = uniaxial::run(&s, law.as_ref(), &t, &o).unwrap();
                (r.state.u.clone(), r.result.summary.young_modulus_pa)
            })
        };
        let (u1, e1) = run(1);
        let (u2, e2) = run(2);
        assert_eq!(e1.to_bits(), e2.to_bits(), "{linear:?}");
        assert!(
            u1.iter().zip(&u2).all(|(a, b)| a
                .iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())),
            "{linear:?}"
        );
    }
}

#[test]
fn floppy_modes_stay_unexcited() {
    // A BCC specimen's edge particles have two bonds and a hinge mode of
    // zero energy; sliding grips leave an FCC specimen free to translate
    // sideways. The solution must not drift along such modes: displacements
    // and rotations stay of the order of the strain, and the same point is
    // reached from two different load paths (1 step vs 4 steps).
    let law = law();
    for (packing, grips, size) in [
        (Packing::Bcc, GripMode::Clamped, 4e-3),
        (Packing::Fcc, GripMode::Sliding, 3.5e-3),
    ] {
        let s = cube(packing, size);
        let one = uniaxial::run(
            &s,
            law.as_ref(),
            &test(0.01, 1, grips, 2e-3),
            &SolverOptions::default(),
        )
        .unwrap();
        let four = uniaxial::run(
            &s,
            law.as_ref(),
            &test(0.01, 4, grips, 2e-3),
            &SolverOptions::default(),
        )
        .unwrap();
        let max_rot = one.state.q.iter().map(|q| q.angle()).fold(0.0, f64::max);
        assert!(
            max_rot < 0.05,
            "{packing}: max rotation {max_rot} rad at 1 % strain"
        );
        let max_u = one.state.u.iter().map(|u| u.norm()).fold(0.0, f64::max);
        assert!(max_u < 0.02 * size, "{packing}: max displacement {max_u:e}");
        let diff = one
            .state
            .u
            .iter()
            .zip(&four.state.u)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(diff < 1e-6 * max_u, "{packing}: path dependence {diff:e}");
    }
}

#[test]
fn central_bond_bcc_specimen_is_refused_as_unstable() {
    let s = cube(Packing::Bcc, 3e-3);
    let central = law::build(&LawParams {
        kn_over_ks: f64::INFINITY,
        ..LawParams::default()
    })
    .unwrap();
    let err = uniaxial::run(
        &s,
        central.as_ref(),
        &test(0.01, 1, GripMode::Clamped, 2e-3),
        &SolverOptions::default(),
    )
    .err()
    .expect("refused");
    assert!(err.to_string().starts_with("unstable lattice"), "{err}");
}

/// The volumetric law (a star term: two-hop couplings in the tangent).
fn volumetric_law() -> Box<dyn BondLaw> {
    let mut p = LawParams {
        name: "volumetric_bond".into(),
        kn_over_ks: 2.0,
        ..LawParams::default()
    };
    p.parameters.insert("bulk_modulus_pa".into(), 50e6);
    law::build(&p).unwrap()
}

/// The direct (`a`) and iterative (`b`) paths' E to 1e-8 relative and ν to
/// 1e-8.
fn assert_same_equilibrium(what: &str, a: &UniaxialSummary, b: &UniaxialSummary) {
    assert!(
        (a.young_modulus_pa - b.young_modulus_pa).abs() / a.young_modulus_pa < 1e-8,
        "{what}: E {} vs {}",
        a.young_modulus_pa,
        b.young_modulus_pa
    );
    assert!(
        (a.poisson_ratio - b.poisson_ratio).abs() < 1e-8,
        "{what}: nu {} vs {}",
        a.poisson_ratio,
        b.poisson_ratio
    );
}

#[test]
fn iterative_and_direct_linear_solvers_reach_the_same_equilibrium() {
    // Every packing, both grips, with and without a star term: the
    // multigrid-preconditioned path must give the factorisation's E and ν
    // (an independent linear algebra on the same equations) to 1e-8.
    for volumetric in [false, true] {
        let law = if volumetric { volumetric_law() } else { law() };
        for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            // The direct path itself finds no equilibrium for simple cubic
            // with this star term within the iteration limit (ratio 3.4e-3
            // after 15 Newton iterations): there is nothing to compare.
            if volumetric && packing == Packing::Sc {
                continue;
            }
            for grips in [GripMode::Clamped, GripMode::Sliding] {
                let s = cube(packing, 3.5e-3);
                let t = test(0.01, 2, grips, 2e-3);
                let mut o = SolverOptions::default();
                o.linear = rubberdem::solver::LinearSolver::Direct;
                let direct = uniaxial::run(&s, law.as_ref(), &t, &o).unwrap_or_else(|e| {
                    panic!("direct {packing} {grips:?} star {volumetric}: {e}")
                });
                o.linear = rubberdem::solver::LinearSolver::Cg;
                let cg = uniaxial::run(&s, law.as_ref(), &t, &o)
                    .unwrap_or_else(|e| panic!("{packing} {grips:?} star {volumetric}: {e}"));
                // (A simple cubic lattice has ν = 0: its affine start is
                // already the equilibrium, and no correction is needed.)
                assert!(
                    cg.result.factor_nonzeros == 0
                        && (cg.result.cg_iterations > 0 || packing == Packing::Sc),
                    "{packing} {grips:?}: {} CG iterations",
                    cg.result.cg_iterations
                );
                assert_eq!(cg.result.linear, Some("cg"));
                assert_eq!(direct.result.linear, Some("direct"));
                let what = format!("{packing} {grips:?} star {volumetric}");
                assert_same_equilibrium(&what, &direct.result.summary, &cg.result.summary);
            }
        }
    }
}

#[test]
fn multigrid_iterations_do_not_grow_with_the_specimen() {
    // Conjugate gradients per Newton correction on BCC cubes of 6 and 20
    // cells (432 and 16,000 spheres, 37× the unknowns): with block Jacobi
    // alone they grew 50 → 83 from 14 to 27 cells; multigrid with the gear
    // modes in its near-null space must keep them within 1.5×.
    let per_correction = |cells: usize| {
        let sp = rubberdem::bench::bcc_cube(cells);
        let s = Specimen::build(&sp).unwrap();
        let mut o = SolverOptions::default();
        o.linear = rubberdem::solver::LinearSolver::Cg;
        let law = law();
        let t = test(0.01, 1, GripMode::Clamped, 0.6 * sp.width_m);
        let r = uniaxial::run(&s, law.as_ref(), &t, &o).unwrap().result;
        assert!(
            r.multigrid_levels >= 2,
            "{cells} cells: {} levels",
            r.multigrid_levels
        );
        r.cg_iterations as f64 / r.newton_iterations as f64
    };
    let (small, large) = (per_correction(6), per_correction(20));
    assert!(
        large <= 1.5 * small,
        "{small:.1} -> {large:.1} iterations per correction"
    );
}

#[test]
fn the_iterative_path_refuses_the_unstable_central_bond_bcc_specimen_too() {
    let s = cube(Packing::Bcc, 3e-3);
    let central = law::build(&LawParams {
        kn_over_ks: f64::INFINITY,
        ..LawParams::default()
    })
    .unwrap();
    let mut o = SolverOptions::default();
    o.linear = rubberdem::solver::LinearSolver::Cg;
    let err = uniaxial::run(
        &s,
        central.as_ref(),
        &test(0.01, 1, GripMode::Clamped, 2e-3),
        &o,
    )
    .err()
    .expect("refused");
    assert!(err.to_string().starts_with("unstable lattice"), "{err}");
}

#[test]
fn the_iterative_path_reaches_the_direct_equilibrium_at_large_strains_too() {
    // A 6-cell BCC cube (two multigrid levels) at strains of 5–10 % in one
    // to five steps: the iterative path must reach the
    // factorisation's E and ν (1e-8), as on the small-strain cubes above.
    // These cases stalled (+5 %: ratio 1.016e-10 against 1e-10, a hinge of
    // an edge particle loaded by the first correction's error) or, with
    // sliding grips in compression, did not converge, before the first
    // correction of a step was solved to 1e-5. Some of them go stale and
    // refresh the tangent under the kept hierarchy (a lagged
    // preconditioner), which must not change the equilibrium either.
    // Clamped −10 % in 2 and 5 steps stalled on the iterative path (ratio
    // 2.6e-9 and 4.0e-10 after 60 Newton iterations) with the residual on
    // the pinned hinges of the edge particles, loaded at second order by
    // the inexact corrections, until the convergence test left the pins'
    // reactions out (`SolveStats::pinned_ratio`).
    let sp = rubberdem::bench::bcc_cube(6);
    let s = Specimen::build(&sp).unwrap();
    let law = law();
    let mut lagged = 0;
    for (strain, steps, grips) in [
        (0.05, 1, GripMode::Clamped),
        (0.05, 2, GripMode::Clamped),
        (0.10, 2, GripMode::Sliding),
        (-0.05, 2, GripMode::Sliding),
        (-0.10, 2, GripMode::Clamped),
        (-0.10, 5, GripMode::Clamped),
    ] {
        let what = format!("{strain} in {steps} steps, {grips:?}");
        let t = test(strain, steps, grips, 0.6 * sp.width_m);
        let mut o = SolverOptions::default();
        o.linear = rubberdem::solver::LinearSolver::Direct;
        let direct = uniaxial::run(&s, law.as_ref(), &t, &o)
            .unwrap_or_else(|e| panic!("direct {what}: {e}"))
            .result;
        o.linear = rubberdem::solver::LinearSolver::Cg;
        let cg = uniaxial::run(&s, law.as_ref(), &t, &o)
            .unwrap_or_else(|e| panic!("iterative {what}: {e}"))
            .result;
        assert!(
            cg.multigrid_levels >= 2,
            "{what}: {} levels",
            cg.multigrid_levels
        );
        lagged += cg.tangents - cg.factorizations;
        assert_same_equilibrium(&what, &direct.summary, &cg.summary);
        let pinned = cg.path.iter().map(|p| p.pinned_ratio).fold(0.0, f64::max);
        assert!(
            pinned.is_finite() && pinned <= rubberdem::solver::statics::MAX_PINNED_RATIO,
            "{what}: pinned reaction ratio {pinned:e}"
        );
    }
    assert!(
        lagged > 0,
        "no tangent was refreshed under a kept hierarchy"
    );
    // Clamped +10 % is not a stable equilibrium (the lowest eigenvalue of
    // the converged tangent is −3.0e-5 of the largest diagonal): both paths
    // must refuse it, in one load step and in two. Before every converged
    // state was checked, the direct path returned numbers in one step.
    for steps in [1, 2] {
        for linear in [
            rubberdem::solver::LinearSolver::Direct,
            rubberdem::solver::LinearSolver::Cg,
        ] {
            let mut o = SolverOptions::default();
            o.linear = linear;
            let t = test(0.10, steps, GripMode::Clamped, 0.6 * sp.width_m);
            let err = uniaxial::run(&s, law.as_ref(), &t, &o)
                .err()
                .unwrap_or_else(|| panic!("+10 % clamped in {steps} steps, {linear:?}: numbers"));
            assert!(
                err.to_string().starts_with("unstable lattice"),
                "+10 % clamped in {steps} steps, {linear:?}: {err}"
            );
        }
    }
}

#[test]
fn the_iterative_path_keeps_a_symmetric_cube_symmetric_at_large_strains() {
    // A BCC cube 6 lattice constants wide (341 spheres; `bench`'s cubes
    // are a quarter cell wider) at +10 % in one step with sliding grips:
    // symmetric under y <-> z, so nu_y = nu_z (the direct path: to 5e-14),
    // and the iterative path must give the direct path's E and nu. With
    // corrections as loose as at 1 % (10^-2) the iterative path's tangent
    // was refreshed late, pinned edge hinges with their loads and ended
    // with nu_y and nu_z 1.6e-8 apart and nu 1.2e-8 from the direct path.
    let side = 6.0 * Packing::Bcc.lattice_constant(SpecimenParams::default().radius_m);
    let s = cube(Packing::Bcc, side);
    assert_eq!(s.len(), 341);
    let law = law();
    let t = test(0.10, 1, GripMode::Sliding, 0.6 * side);
    let mut results = Vec::new();
    for linear in [
        rubberdem::solver::LinearSolver::Direct,
        rubberdem::solver::LinearSolver::Cg,
    ] {
        let mut o = SolverOptions::default();
        o.linear = linear;
        let summary = uniaxial::run(&s, law.as_ref(), &t, &o)
            .unwrap_or_else(|e| panic!("{linear:?}: {e}"))
            .result
            .summary;
        let asymmetry = (summary.poisson_ratio_y - summary.poisson_ratio_z).abs();
        assert!(
            asymmetry < 1e-9 * summary.poisson_ratio,
            "{linear:?}: nu_y {} nu_z {}",
            summary.poisson_ratio_y,
            summary.poisson_ratio_z
        );
        results.push(summary);
    }
    assert_same_equilibrium("+10 % sliding, 341 spheres", &results[0], &results[1]);
}

#[test]
fn the_stability_verdict_depends_on_the_state_not_on_the_path_to_it() {
    // A slender strip (40 × 3 × 3 mm, BCC, R = 0.3 mm, clamped) in
    // compression. Every converged state is checked, on both linear paths,
    // with the same criterion (the tangent plus the stability shift
    // positive): so the same strain gets the same verdict in one load step
    // or in four, on either path. Before, a state was checked only when
    // the iteration had met an indefinite tangent on its way: at −1.5 %
    // the direct path refused it in one step and returned numbers in four.
    // At −1 % the strip is stable: every run must give the same E and ν
    // (1e-8). At −1.5 % it is not (the lowest eigenvalue of its tangent is
    // −1.7e-6 of the largest diagonal, below the shift of 1e-6): every run
    // must refuse it as unstable, none return numbers.
    let s = Specimen::build(&SpecimenParams {
        length_m: 0.04,
        width_m: 0.003,
        ..SpecimenParams::default()
    })
    .unwrap();
    let law = law();
    let run = |strain: f64, steps: usize, linear| {
        let mut o = SolverOptions::default();
        o.linear = linear;
        uniaxial::run(
            &s,
            law.as_ref(),
            &test(strain, steps, GripMode::Clamped, 2e-3),
            &o,
        )
    };
    use rubberdem::solver::LinearSolver::{Cg, Direct};
    let reference = run(-0.01, 1, Direct).expect("stable at -1 %").result;
    for (steps, linear) in [(4, Direct), (1, Cg), (4, Cg)] {
        let r = run(-0.01, steps, linear)
            .unwrap_or_else(|e| panic!("-1 % in {steps} steps, {linear:?}: {e}"))
            .result;
        assert_same_equilibrium(
            &format!("-1 % in {steps} steps, {linear:?}"),
            &reference.summary,
            &r.summary,
        );
    }
    for (steps, linear) in [(1, Direct), (4, Direct), (1, Cg)] {
        let err = run(-0.015, steps, linear)
            .err()
            .unwrap_or_else(|| panic!("-1.5 % in {steps} steps, {linear:?}: numbers"));
        assert!(
            err.to_string().starts_with("unstable lattice"),
            "-1.5 % in {steps} steps, {linear:?}: {err}"
        );
    }
    // In four steps the iterative path stops before: its MINRES does not
    // converge at the third (-1.125 %). An error too, not numbers.
    assert!(
        run(-0.015, 4, Cg).is_err(),
        "-1.5 % in 4 steps, Cg: numbers"
    );
}
