//! The `run` job: the gripped test of an experiment file, beside the
//! periodic cell and the closed-form theory of the same lattice, as one
//! JSON-serialisable summary with every measurement convention stated.

use crate::error::Result;
use crate::experiment::periodic::{self, PeriodicResult};
use crate::experiment::uniaxial::{self, UniaxialResult, UniaxialSummary};
use crate::io::Experiment;
use crate::law;
use crate::peers::engine::{self as lammps_engine, LammpsEngine};
use crate::solver::with_threads;
use crate::specimen::Specimen;
use crate::theory;
use serde::Serialize;
use std::time::Instant;

/// Closed-form \[100\] values of the nearest-neighbour lattice, if it has them.
#[derive(Debug, Clone, Serialize)]
pub struct ClosedForm {
    pub c11_pa: f64,
    pub c12_pa: f64,
    pub c44_pa: f64,
    pub young_modulus_pa: f64,
    pub poisson_ratio: f64,
}

/// Everything `rubberdem run` reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Finite specimen: σ_sphere/ε_grip \[Pa\] (the paper's E).
    pub young_modulus_pa: f64,
    /// Finite specimen: eq. 2, mean of y and z.
    pub poisson_ratio: f64,
    pub poisson_ratio_y: f64,
    pub poisson_ratio_z: f64,
    pub particles: usize,
    pub bonds: usize,
    pub coordination: f64,
    /// kn and ks of a bond [N/m] (eq. 1 with the grown radius).
    pub kn_n_per_m: f64,
    pub ks_n_per_m: f64,
    /// Every measurement of the finite specimen at the target strain.
    pub measurements: UniaxialSummary,
    /// The infinite lattice (periodic cell, the law's own tangent).
    pub periodic: PeriodicResult,
    /// The closed form (SC, BCC, FCC nearest-neighbour lattices).
    pub closed_form: Option<ClosedForm>,
    pub specimen: UniaxialResult,
    pub conventions: Conventions,
    pub inputs: Experiment,
    /// How this run was made (threads, wall time, version, machine): the
    /// one part that differs between runs of the same input. Everything
    /// else is the physics, bit-identical for any thread count (tested).
    pub metadata: RunMetadata,
}

/// The run's circumstances, kept apart from its results.
#[derive(Debug, Clone, Serialize)]
pub struct RunMetadata {
    /// Worker threads the run used (`solver.threads`, 0 = all cores).
    pub threads: usize,
    pub wall_time_s: f64,
    pub version: &'static str,
    /// Operating system, architecture and logical cores of the machine.
    pub machine: String,
}

impl RunMetadata {
    /// The metadata of a run that started at `start`, measured now.
    pub fn now(start: Instant) -> Self {
        RunMetadata {
            threads: rayon::current_num_threads(),
            wall_time_s: start.elapsed().as_secs_f64(),
            version: env!("CARGO_PKG_VERSION"),
            machine: format!(
                "{} {}, {} logical cores",
                std::env::consts::OS,
                std::env::consts::ARCH,
                std::thread::available_parallelism().map_or(0, |n| n.get())
            ),
        }
    }
}

/// The measurement conventions, stated in every summary (they move E by
/// 5–50 % at small D0/R, so comparisons need identical definitions).
#[derive(Debug, Clone, Serialize)]
pub struct Conventions {
    pub axial_strain: &'static str,
    pub young_modulus: &'static str,
    pub sphere_stress: &'static str,
    pub poisson_ratio: &'static str,
    pub grip_stress: &'static str,
    pub sphere_strain: &'static str,
    pub periodic: &'static str,
}

pub const CONVENTIONS: Conventions = Conventions {
    axial_strain: "(L - L0)/L0, L = distance between the centres of the two grip layers",
    young_modulus: "sphere stress sigma_xx / axial strain (the paper's E)",
    sphere_stress: "(1/V) sum over particles with centre in the sphere of sum over their bonds of (contact point - centre) (x) bond force on the particle, tension positive; contact point = midpoint of the centres; V = N_in x lattice volume per site (porosity correction with the exact solid fraction); *_uncorrected uses the sphere volume",
    poisson_ratio: "eq. 2: -((D - D0)/D0)/strain, D = centre-to-centre width of the mid-length slab (one conventional cell thick, particles with <= 2 bonds ignored), along y and z; poisson_ratio = their mean",
    grip_stress: "mean grip reaction / nominal cross-section D0^2 (box width squared); *_occupied: / (centre width + layer spacing)^2, the area the particle layers occupy",
    sphere_strain: "least-squares affine fit of the displacements of the particles in the sphere",
    periodic: "infinite lattice: 6x6 stiffness with internal relaxation; E = 1/S11, nu_y = -S12/S11, nu_z = -S13/S11",
};

/// Runs the experiment: finite specimen, periodic cell and closed form.
pub fn run(exp: &Experiment) -> Result<RunSummary> {
    run_observed(exp, &mut |_| {})
}

/// [`run`], calling `observer` after every converged load step.
pub fn run_observed(
    exp: &Experiment,
    observer: &mut (dyn FnMut(&uniaxial::StepView) + Send),
) -> Result<RunSummary> {
    run_on(exp, None, observer)
}

/// [`run`] with the gripped test run by LAMMPS (`lammps`; `rubberdem run
/// --engine lammps`) or by rubberdem's own solver (None, calling
/// `observer` after every converged load step). The periodic cell and the
/// closed form are rubberdem's either way.
pub fn run_on(
    exp: &Experiment,
    lammps: Option<&LammpsEngine>,
    observer: &mut (dyn FnMut(&uniaxial::StepView) + Send),
) -> Result<RunSummary> {
    exp.validate()?;
    let start = Instant::now();
    let law = law::build(&exp.law)?;
    // With LAMMPS as the engine rubberdem holds the specimen and reads
    // states back, as an explicit run does.
    let mut solver = exp.solver.clone();
    if lammps.is_some() {
        solver.method = crate::solver::SolverMethod::Explicit;
    }
    crate::solver::memory::check(
        &exp.specimen,
        &solver,
        law.star_term().is_some(),
        exp.test.largest_strain(),
    )?;
    with_threads(exp.solver.threads, || {
        let specimen = Specimen::build(&exp.specimen)?;
        let periodic = periodic::run(&exp.specimen, law.as_ref(), 2)?;
        let result = match lammps {
            Some(engine) => lammps_engine::run(&specimen, law.as_ref(), &exp.test, engine)?.result,
            None => {
                uniaxial::run_observed(&specimen, law.as_ref(), &exp.test, &exp.solver, observer)?
                    .result
            }
        };
        let constants = crate::physics::LatticeBond::of(law.as_ref(), &exp.specimen);
        let a = exp.specimen.packing.lattice_constant(exp.specimen.radius_m);
        // The closed forms hold while only nearest neighbours are bonded.
        let nn_only = (specimen.coordination() - exp.specimen.packing.coordination() as f64).abs()
            < 1e-12
            || periodic.coordination == exp.specimen.packing.coordination() as f64;
        let closed_form = constants
            .cubic(exp.specimen.packing, a)
            .filter(|_| nn_only)
            .and_then(|(c11, c12, c44)| {
                let u = theory::cubic_matrix(c11, c12, c44).uniaxial_x().ok()?;
                Some(ClosedForm {
                    c11_pa: c11,
                    c12_pa: c12,
                    c44_pa: c44,
                    young_modulus_pa: u.young_modulus_pa,
                    poisson_ratio: u.poisson_ratio_1,
                })
            });
        let s = result.summary;
        Ok(RunSummary {
            young_modulus_pa: s.young_modulus_pa,
            poisson_ratio: s.poisson_ratio,
            poisson_ratio_y: s.poisson_ratio_y,
            poisson_ratio_z: s.poisson_ratio_z,
            particles: specimen.len(),
            bonds: specimen.bonds.len(),
            coordination: specimen.coordination(),
            kn_n_per_m: constants.kn,
            ks_n_per_m: constants.ks,
            measurements: s,
            periodic,
            closed_form,
            specimen: result,
            conventions: CONVENTIONS,
            inputs: exp.clone(),
            metadata: RunMetadata::now(start),
        })
    })
}

/// The run's summary as `rubberdem run` prints it: specimen, law, the
/// infinite lattice, the closed form, the finite specimen and the solver.
impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mpa = |v: f64| format!("{:.4} MPa", 1e-6 * v);
        let (exp, s) = (&self.inputs, self);
        let sp = &exp.specimen;
        writeln!(
                f,
            "specimen: {} {:.4} x {:.4} x {:.4} m, R = {:.3e} m, overlap {:.2} %: {} particles, {} bonds, coordination {:.3}",
            sp.packing,
            sp.length_m,
            sp.width_m,
            sp.width_m,
            sp.radius_m,
            100.0 * sp.overlap,
            s.particles,
            s.bonds,
            s.coordination
        )?;
        writeln!(
            f,
            "law: {}, E* = {}, {} -> kn = {:.4e} N/m, ks = {:.4e} N/m",
            exp.law.name,
            mpa(exp.law.estar_pa),
            crate::law::params::kn_over_ks_label(exp.law.kn_over_ks),
            s.kn_n_per_m,
            s.ks_n_per_m
        )?;
        writeln!(
            f,
            "infinite lattice (periodic): E = {}, nu = {:.4} (y {:.4}, z {:.4})",
            mpa(s.periodic.young_modulus_pa),
            s.periodic.poisson_ratio,
            s.periodic.poisson_ratio_y,
            s.periodic.poisson_ratio_z
        )?;
        if let Some(c) = &s.closed_form {
            writeln!(
                f,
                "closed form [100]:           E = {}, nu = {:.4}",
                mpa(c.young_modulus_pa),
                c.poisson_ratio
            )?;
        }
        let m = &s.measurements;
        writeln!(
                f,
            "finite specimen, {:?} grips, strain {:+.3} %: E = {}, nu (eq. 2) = {:.4} (y {:.4}, z {:.4})",
            exp.test.grips,
            100.0 * exp.test.strain,
            mpa(m.young_modulus_pa),
            m.poisson_ratio,
            m.poisson_ratio_y,
            m.poisson_ratio_z
        )?;
        writeln!(
                f,
            "  other conventions: E from grip force / D0^2 = {}, / occupied area = {}, E from sphere strain = {}, nu from sphere strain = {:.4}",
            mpa(m.young_modulus_grip_pa),
            mpa(m.young_modulus_grip_occupied_pa),
            mpa(m.young_modulus_sphere_strain_pa),
            0.5 * (m.poisson_ratio_sphere_y + m.poisson_ratio_sphere_z)
        )?;
        // A run always has its target point (the path is never empty).
        let Some(last) = s.specimen.path.last() else {
            return Ok(());
        };
        if let (Some(engine), Some(dt), Some(n)) = (
            &s.specimen.engine,
            s.specimen.time_step_s,
            s.specimen.explicit_steps,
        ) {
            return writeln!(
                f,
                "solver: {engine}, damped dynamics, dt = {dt:.4e} s, {n} steps, final unbalanced-force ratio {:.2e} (largest free force / kn |eps| L0); {:.3} s",
                last.unbalanced_ratio, s.metadata.wall_time_s
            );
        }
        match (s.specimen.time_step_s, s.specimen.critical_time_step_s, s.specimen.explicit_steps) {
            (Some(dt), Some(dc), Some(n)) => writeln!(
                f,
                "solver: explicit, dt = {dt:.4e} s (critical {dc:.4e} s), {n} steps, final unbalanced-force ratio {:.2e}, {}; {:.3} s",
                last.unbalanced_ratio,
                if s.specimen.stability_checked {
                    "every converged step checked stable"
                } else {
                    "stability not checked (the static check would not fit in memory beside the run)"
                },
                s.metadata.wall_time_s
            ),
            _ => {
                // A tangent refreshed under a kept multigrid hierarchy is
                // no factorisation; said only when there was one.
                let lagged = s.specimen.tangents.saturating_sub(s.specimen.factorizations);
                let refreshed = if lagged > 0 {
                    let noun = if lagged == 1 { "tangent" } else { "tangents" };
                    format!(" (and {lagged} {noun} refreshed under a kept hierarchy)")
                } else {
                    String::new()
                };
                // The pins' reaction is said where it exceeds the ratio
                // the solve converged to, i.e. where leaving it out of the
                // convergence test mattered.
                let pinned = s.specimen.path.iter().map(|p| p.pinned_ratio).fold(0.0, f64::max);
                let pinned = if pinned > last.unbalanced_ratio {
                    format!(" (the pinned local mechanisms carry a reaction of ratio up to {pinned:.2e}, left out of it)")
                } else {
                    String::new()
                };
                writeln!(
                    f,
                    "solver: {} Newton iterations, {} factorisations{refreshed}, final unbalanced-force ratio {:.2e}{pinned}, every converged step checked stable; {:.3} s",
                    s.specimen.newton_iterations, s.specimen.factorizations, last.unbalanced_ratio, s.metadata.wall_time_s
                )?;
                match (s.specimen.linear, &s.specimen.linear_reason) {
                    (Some("cg"), Some(why)) => writeln!(
                        f,
                        "solver.linear: cg (multigrid-preconditioned conjugate gradients, {} levels, {} iterations): {why}",
                        s.specimen.multigrid_levels, s.specimen.cg_iterations
                    ),
                    (Some(path), Some(why)) => writeln!(f, "solver.linear: {path}: {why}"),
                    _ => Ok(()),
                }
            }
        }
    }
}
