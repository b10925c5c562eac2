//! The paper's test: uniaxial tension or compression of the gripped
//! specimen along x in load steps, optionally unloaded, solved statically.

use super::measure::{Measurement, Probes};
use super::{GripMode, TestParams};
use crate::error::{Error, Result};
use crate::law::BondLaw;
use crate::solver::dynamics::{DampingKind, Explicit};
use crate::solver::statics::{SolveStats, StaticSolver};
use crate::solver::{SolverMethod, SolverOptions, State, System};
use crate::specimen::Specimen;
use nalgebra::UnitQuaternion;
use serde::Serialize;

/// One converged point of the load path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathPoint {
    pub step: usize,
    /// Whether this point is on the unloading branch.
    pub unloading: bool,
    #[serde(flatten)]
    pub measurement: Measurement,
    /// Stored bond energy \[J\].
    pub energy_j: f64,
    pub iterations: usize,
    pub unbalanced_ratio: f64,
    /// The static solver's reaction on the local mechanisms it pins (see
    /// `SolveStats::pinned_ratio`), as a ratio of the same kind; 0 for
    /// explicit runs and the peers.
    pub pinned_ratio: f64,
}

/// E and ν at the target strain, by each convention.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UniaxialSummary {
    /// σ_sphere / ε_grip: the paper's E \[Pa\].
    pub young_modulus_pa: f64,
    /// Eq. 2, mean of the y and z widths: the paper's ν.
    pub poisson_ratio: f64,
    pub poisson_ratio_y: f64,
    pub poisson_ratio_z: f64,
    /// (grip reaction / D0²) / ε_grip \[Pa\].
    pub young_modulus_grip_pa: f64,
    /// (grip reaction / occupied cross-section) / ε_grip \[Pa\].
    pub young_modulus_grip_occupied_pa: f64,
    /// σ_sphere / ε_xx fitted in the sphere \[Pa\].
    pub young_modulus_sphere_strain_pa: f64,
    /// −ε_yy/ε_xx and −ε_zz/ε_xx fitted in the sphere.
    pub poisson_ratio_sphere_y: f64,
    pub poisson_ratio_sphere_z: f64,
}

/// The outcome of a uniaxial test.
#[derive(Debug, Clone, Serialize)]
pub struct UniaxialResult {
    pub summary: UniaxialSummary,
    pub path: Vec<PathPoint>,
    pub particles: usize,
    pub bonds: usize,
    pub coordination: f64,
    pub particles_in_sphere: usize,
    pub grip_particles: usize,
    pub free_dofs: usize,
    pub factor_nonzeros: usize,
    /// Tangent factorisations (direct) or multigrid hierarchies built
    /// (iterative).
    pub factorizations: usize,
    /// Tangent stiffness evaluations: one per factorisation, and on the
    /// iterative path also those refreshed under a kept hierarchy.
    pub tangents: usize,
    pub newton_iterations: usize,
    /// Conjugate-gradient iterations in all (iterative linear solver).
    pub cg_iterations: usize,
    /// The static solver's linear path ("direct" or "cg"; none for an
    /// explicit run) and why it was taken.
    pub linear: Option<&'static str>,
    pub linear_reason: Option<String>,
    /// Levels of the multigrid hierarchy ("cg" path; 0 otherwise).
    pub multigrid_levels: usize,
    /// Wall time of the static solver's setup \[s\]
    /// (`StaticSolver::setup_s`; 0 for an explicit run). Not serialised:
    /// a run's outputs are the same bits on every run, a time is not.
    #[serde(skip)]
    pub setup_s: f64,
    /// "static" or "explicit" (another engine's damped dynamics too).
    pub method: SolverMethod,
    /// The code that ran the test when it was not rubberdem (e.g. "LAMMPS
    /// (22 Jul 2025 - Update 4), bpm/rotational, 2 MPI ranks"); the
    /// measurements are still rubberdem's.
    pub engine: Option<String>,
    /// Explicit solver: time step used, critical time step, steps taken [s, s, -].
    pub time_step_s: Option<f64>,
    pub critical_time_step_s: Option<f64>,
    pub explicit_steps: Option<usize>,
    /// Whether every converged load step passed the static solver's
    /// stability check (always on the static path; on the explicit path
    /// where that check fits in memory beside it).
    pub stability_checked: bool,
}

/// Final state of the specimen after the test, for checks and exports.
pub struct UniaxialRun<'a> {
    pub result: UniaxialResult,
    pub system: System<'a>,
    pub state: State,
    pub probes: Probes,
}

pub(crate) fn summary(m: &Measurement) -> UniaxialSummary {
    let e = m.strain;
    let [sxx, syy, szz] = m.sphere_strain;
    UniaxialSummary {
        young_modulus_pa: m.stress_sphere_pa / e,
        poisson_ratio: -0.5 * (m.lateral_strain_y + m.lateral_strain_z) / e,
        poisson_ratio_y: -m.lateral_strain_y / e,
        poisson_ratio_z: -m.lateral_strain_z / e,
        young_modulus_grip_pa: m.stress_grip_pa / e,
        young_modulus_grip_occupied_pa: m.stress_grip_occupied_pa / e,
        young_modulus_sphere_strain_pa: m.stress_sphere_pa / sxx,
        poisson_ratio_sphere_y: -syy / sxx,
        poisson_ratio_sphere_z: -szz / sxx,
    }
}

/// Sliding grips leave the specimen free to translate sideways and to spin
/// about the loading axis. Those rigid motions are fixed by statically
/// determinate supports, whose reactions are zero by global equilibrium (no
/// lateral force or moment about x acts on the specimen), so they change no
/// strain: u_y, u_z of the particle nearest the centre, and u_z of the
/// particle of the same layer farthest from it along y.
fn fix_lateral_gauge(specimen: &Specimen, probes: &Probes, fixed: &mut [bool]) {
    let c = probes.sphere_centre;
    let dist = |p: usize| (specimen.positions[p] - c).norm();
    let p0 = (0..specimen.len())
        .min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
        .expect("non-empty specimen");
    let x0 = specimen.positions[p0];
    let p1 = (0..specimen.len())
        .filter(|&p| {
            (specimen.positions[p].x - x0.x).abs() < 1e-9 * specimen.params.radius_m
                && (specimen.positions[p].z - x0.z).abs() < specimen.params.radius_m
        })
        .max_by(|&a, &b| specimen.positions[a].y.total_cmp(&specimen.positions[b].y))
        .unwrap_or(p0);
    fixed[6 * p0 + 1] = true;
    fixed[6 * p0 + 2] = true;
    fixed[6 * p1 + 2] = true;
}

/// Explicit path of one load step: each grip moves by half of `dstrain` ×
/// L0 at the grip velocity, pausing while the unbalanced-force ratio exceeds
/// 100× the tolerance; then the specimen relaxes with the grips at rest
/// until the tolerance is met. Returns the steps taken.
fn move_grips(
    dynamic: &mut Explicit,
    system: &mut System,
    state: &mut State,
    probes: &Probes,
    dstrain: f64,
) -> Result<usize> {
    let start = dynamic.steps;
    if dynamic.options().damping == DampingKind::Fire {
        // A minimiser needs no load path: the grips jump to the load step
        // and every free particle moves with the affine field, the best
        // first guess of a nearly homogeneous specimen; FIRE relaxes the
        // rest. (Only for laws without history: `Explicit::new` refuses
        // FIRE otherwise.)
        let x = |p: usize| system.specimen.positions[p].x;
        let mid = 0.5
            * (probes.left_grip.iter().map(|&p| x(p)).sum::<f64>() / probes.left_grip.len() as f64
                + probes.right_grip.iter().map(|&p| x(p)).sum::<f64>()
                    / probes.right_grip.len() as f64);
        let mut grip = vec![0i8; state.u.len()];
        probes.left_grip.iter().for_each(|&p| grip[p] = -1);
        probes.right_grip.iter().for_each(|&p| grip[p] = 1);
        let half = 0.5 * dstrain * probes.grip_length0;
        for (p, u) in state.u.iter_mut().enumerate() {
            u.x += match grip[p] {
                0 => dstrain * (x(p) - mid),
                s => f64::from(s) * half,
            };
        }
        dynamic.relax(system, state)?;
        return Ok(dynamic.steps - start);
    }
    let dt = dynamic.dt;
    let speed = dynamic.options().grip_velocity_m_per_s;
    let pause = 100.0 * dynamic.tolerance();
    // Each grip moves by half the change of the grip distance.
    let mut remaining = 0.5 * dstrain.abs() * probes.grip_length0;
    let sign = dstrain.signum();
    let max_steps = dynamic.options().max_steps;
    // The loading's own steps are known before it starts (the grips at
    // full speed; pauses for the ratio add to them), the relaxation's only
    // as it goes (`report_progress` extrapolates its rate).
    let loading_steps = (remaining / (speed * dt)).ceil();
    dynamic.announce(&format!(
        "explicit: load step to strain change {dstrain:+.3e}: at least {loading_steps:.0} steps of loading (grips at {speed:e} m/s, dt {dt:.3e} s), then relaxation to the ratio {:.1e}",
        dynamic.tolerance()
    ));
    let total = remaining;
    while remaining > 0.0 {
        let v = if dynamic.ratio > pause && dynamic.steps > start {
            0.0
        } else {
            speed.min(remaining / dt)
        };
        remaining -= v * dt;
        if remaining < 1e-15 * probes.grip_length0 {
            remaining = 0.0;
        }
        for (&p, s) in probes
            .left_grip
            .iter()
            .map(|p| (p, -1.0))
            .chain(probes.right_grip.iter().map(|p| (p, 1.0)))
        {
            dynamic.prescribed_v[p].x = s * sign * v;
        }
        dynamic.advance(system, state)?;
        dynamic.report_loading(1.0 - remaining / total, start);
        if dynamic.steps - start > max_steps {
            return Err(Error::Solver(format!(
                "explicit loading did not finish in {max_steps} steps"
            )));
        }
    }
    dynamic.relax(system, state)?;
    Ok(dynamic.steps - start)
}

/// One converged load step, as seen by an observer (e.g. a VTK writer).
pub struct StepView<'s> {
    pub point: &'s PathPoint,
    pub system: &'s System<'s>,
    pub state: &'s State,
    /// Degrees of freedom the grips prescribe (6 per particle).
    pub fixed: &'s [bool],
}

/// The probes of the test on `specimen`, after the checks every engine
/// makes: a valid test, a lattice whose infinite version is stable (its E
/// or ν would be meaningless otherwise) and a sphere that holds particles.
pub fn probes(specimen: &Specimen, law: &dyn BondLaw, test: &TestParams) -> Result<Probes> {
    test.validate()?;
    super::periodic::check_lattice_stable(&specimen.params, law)?;
    let probes = Probes::new(specimen, test.measurement_sphere_diameter_m);
    if probes.sphere.len() < 2 {
        return Err(Error::invalid(
            "test.measurement_sphere_diameter_m",
            test.measurement_sphere_diameter_m,
            "large enough to hold at least 2 particle centres",
        ));
    }
    Ok(probes)
}

/// Runs the test on `specimen` with `law`. Refuses a lattice whose infinite
/// version has a zero-energy strain mode: its E or ν would be meaningless.
pub fn run<'a>(
    specimen: &'a Specimen,
    law: &'a dyn BondLaw,
    test: &TestParams,
    options: &SolverOptions,
) -> Result<UniaxialRun<'a>> {
    run_observed(specimen, law, test, options, &mut |_| {})
}

/// [`run`], calling `observer` after every converged load step.
pub fn run_observed<'a>(
    specimen: &'a Specimen,
    law: &'a dyn BondLaw,
    test: &TestParams,
    options: &SolverOptions,
    observer: &mut dyn FnMut(&StepView),
) -> Result<UniaxialRun<'a>> {
    let probes = probes(specimen, law, test)?;
    let mut system = System::new(specimen, law);
    let n = specimen.len();
    let mut fixed = vec![false; 6 * n];
    for &p in probes.left_grip.iter().chain(&probes.right_grip) {
        match test.grips {
            GripMode::Clamped => fixed[6 * p..6 * p + 6].iter_mut().for_each(|f| *f = true),
            GripMode::Sliding => {
                fixed[6 * p] = true;
                fixed[6 * p + 3..6 * p + 6]
                    .iter_mut()
                    .for_each(|f| *f = true);
            }
        }
    }
    if test.grips == GripMode::Sliding {
        fix_lateral_gauge(specimen, &probes, &mut fixed);
    }
    let fixed_mask = fixed.clone();
    let explicit = options.method == SolverMethod::Explicit;
    let mut dynamic = if explicit {
        Some(Explicit::new(&system, fixed.clone(), &options.dynamics)?)
    } else {
        None
    };
    // The static solver also gives the explicit path its stability
    // verdict: both refuse the same unstable equilibria.
    let stability_checked = !explicit
        || crate::solver::memory::stability_check_fits(
            &specimen.params,
            options,
            system.law.star_term().is_some(),
        );
    let mut solver = if stability_checked {
        Some(StaticSolver::new(
            &system,
            fixed,
            options,
            test.largest_strain(),
        )?)
    } else {
        None
    };
    let mut state = State::reference(n);
    let peak_step = test.loading_strains().len();
    let strains = test.load_path();
    let mut path = Vec::with_capacity(strains.len());
    let mut totals = SolveStats::default();
    let mut peak: Option<UniaxialSummary> = None;
    let x_mid = 0.5
        * (specimen.positions[probes.left_grip[0]].x + specimen.positions[probes.right_grip[0]].x);
    let mut last_strain = 0.0;
    for (step, &(strain, unloading)) in strains.iter().enumerate() {
        let (iterations, unbalanced_ratio, pinned_ratio) = if let Some(dynamic) = dynamic.as_mut() {
            let steps = move_grips(
                dynamic,
                &mut system,
                &mut state,
                &probes,
                strain - last_strain,
            )?;
            if let Some(solver) = solver.as_mut() {
                solver.check_stable(&system, &state)?;
            }
            (steps, dynamic.ratio, 0.0)
        } else {
            // Predictor: the previous solution scaled to the new strain (the
            // response is nearly linear), or an affine axial field at the
            // start, so that Newton starts near the answer instead of from a
            // jump at the grips.
            if last_strain == 0.0 {
                for (u, x) in state.u.iter_mut().zip(&specimen.positions) {
                    u.x = strain * (x.x - x_mid);
                }
            } else {
                let k = strain / last_strain;
                state.u.iter_mut().for_each(|u| *u *= k);
                for q in state.q.iter_mut() {
                    *q = UnitQuaternion::from_scaled_axis(q.scaled_axis() * k);
                }
            }
            let half = 0.5 * strain * probes.grip_length0;
            for (&p, sign) in probes
                .left_grip
                .iter()
                .map(|p| (p, -1.0))
                .chain(probes.right_grip.iter().map(|p| (p, 1.0)))
            {
                state.u[p].x = sign * half;
                state.q[p] = UnitQuaternion::identity();
                if test.grips == GripMode::Clamped {
                    state.u[p].y = 0.0;
                    state.u[p].z = 0.0;
                }
            }
            if test.strain_rate_per_s > 0.0 {
                system.step_duration_s = (strain - last_strain).abs() / test.strain_rate_per_s;
            }
            let stats = solver
                .as_mut()
                .expect("the static path's solver")
                .solve(&system, &mut state)?;
            totals.iterations += stats.iterations;
            totals.factorizations += stats.factorizations;
            totals.tangents += stats.tangents;
            (stats.iterations, stats.unbalanced_ratio, stats.pinned_ratio)
        };
        last_strain = strain;
        system.commit(&state);
        let responses = system.bond_loads(&state);
        let measurement = probes.measure(&system, &state, &responses);
        let energy_j = responses.iter().filter_map(|r| r.energy).sum::<f64>();
        if step + 1 == peak_step {
            peak = Some(summary(&measurement));
        }
        path.push(PathPoint {
            step: step + 1,
            unloading,
            measurement,
            energy_j,
            iterations,
            unbalanced_ratio,
            pinned_ratio,
        });
        observer(&StepView {
            point: path.last().expect("pushed"),
            system: &system,
            state: &state,
            fixed: &fixed_mask,
        });
    }
    // The solver's own statistics, of a static run only.
    let statics = solver.as_ref().filter(|_| !explicit);
    let result = UniaxialResult {
        summary: peak.expect("at least one loading step"),
        path,
        particles: n,
        bonds: specimen.bonds.len(),
        coordination: specimen.coordination(),
        particles_in_sphere: probes.sphere.len(),
        grip_particles: probes.left_grip.len() + probes.right_grip.len(),
        free_dofs: statics.map_or(6 * n, |s| s.free_dofs()),
        factor_nonzeros: statics.map_or(0, |s| s.factor_nnz()),
        factorizations: totals.factorizations,
        tangents: totals.tangents,
        newton_iterations: totals.iterations,
        cg_iterations: statics.map_or(0, |s| s.cg_iterations),
        linear: statics.map(|s| s.linear_path()),
        linear_reason: statics.map(|s| s.linear_reason().to_string()),
        multigrid_levels: statics.map_or(0, |s| s.multigrid_levels),
        setup_s: statics.map_or(0.0, |s| s.setup_s),
        method: options.method,
        engine: None,
        time_step_s: dynamic.as_ref().map(|d| d.dt),
        critical_time_step_s: dynamic.as_ref().map(|d| d.dt_critical),
        explicit_steps: dynamic.as_ref().map(|d| d.steps),
        stability_checked,
    };
    Ok(UniaxialRun {
        result,
        system,
        state,
        probes,
    })
}
