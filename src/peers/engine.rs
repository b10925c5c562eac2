//! The gripped test run by LAMMPS instead of rubberdem's solvers: for
//! specimens beyond one machine, and the crosscheck's gripped cases. The
//! generated input (one data file, no per-atom command) runs serially or
//! under MPI; rubberdem measures every relaxed state of the load path with
//! its own definitions ([`Probes::assemble`]): the probed particles'
//! positions from LAMMPS's dumps, the grip reactions and the measurement
//! sphere's bond virial from LAMMPS's forces. So E and ν come out in the
//! same [`UniaxialResult`] as a native run, and only the mechanics differ.

use super::lammps;
use crate::error::{Error, Result};
use crate::experiment::measure::Probes;
use crate::experiment::uniaxial::{self, PathPoint, UniaxialResult};
use crate::experiment::{GripMode, TestParams};
use crate::law::{BondLaw, PeerModel};
use crate::peers;
use crate::physics::LatticeBond;
use crate::solver::SolverMethod;
use crate::specimen::Specimen;
use nalgebra::Vector3;
use std::time::Duration;

/// How LAMMPS runs the test.
#[derive(Debug, Clone)]
pub struct LammpsEngine {
    /// MPI ranks; 1 = serial LAMMPS, without a launcher unless one is given.
    pub ranks: usize,
    /// The MPI launcher and its own arguments (e.g. `["srun"]`); `-n
    /// ranks` and the LAMMPS binary follow. None = `RUBBERDEM_MPIEXEC` or
    /// the `mpiexec` beside the BPM wheel's `lmp`.
    pub launcher: Option<Vec<String>>,
    /// The LAMMPS model; None = the law's first LAMMPS model.
    pub model: Option<PeerModel>,
    /// Cap on the relaxation steps of each state; None = [`relax_steps`].
    pub steps: Option<usize>,
    pub timeout: Duration,
}

impl Default for LammpsEngine {
    fn default() -> Self {
        LammpsEngine {
            ranks: 1,
            launcher: None,
            model: None,
            steps: None,
            timeout: Duration::from_secs(7 * 24 * 3600),
        }
    }
}

/// The cap on a peer's relaxation steps for a specimen of `n` particles
/// (damped waves must cross it many times); the runs stop earlier, at the
/// halt ratio.
pub fn relax_steps(n: usize) -> usize {
    (40_000.0 * (n as f64 / 91.0).cbrt()) as usize
}

/// A state whose largest free force is above this fraction of the bond
/// force of the peak strain did not relax within the cap: its E and ν
/// would be a transient. (Not the halt ratio itself: on the crosscheck's
/// small cubes LAMMPS stops relaxing between 1e-7 and a few 1e-5 of the
/// bond force at a strain of 1e-3 — slow, overdamped near-floppy modes —
/// where E and ν agree with the static solution to 2e-4; a transient
/// leaves ratios of order one.)
const UNRELAXED_RATIO: f64 = 1e-3;

/// A test LAMMPS ran, measured by rubberdem.
#[derive(Debug, Clone)]
pub struct LammpsRun {
    pub result: UniaxialResult,
    pub probes: Probes,
    /// LAMMPS's version line.
    pub version: String,
}

/// Runs `test` on `specimen` with `law` in LAMMPS.
pub fn run(
    specimen: &Specimen,
    law: &dyn BondLaw,
    test: &TestParams,
    engine: &LammpsEngine,
) -> Result<LammpsRun> {
    let probes = uniaxial::probes(specimen, law, test)?;
    if test.grips != GripMode::Clamped {
        return Err(Error::invalid(
            "test.grips",
            "sliding",
            "clamped with the LAMMPS engine (its input holds the end layers fixed)",
        ));
    }
    let grips: Vec<usize> = probes
        .left_grip
        .iter()
        .chain(&probes.right_grip)
        .copied()
        .collect();
    if probes.sphere.iter().any(|p| grips.contains(p)) {
        return Err(Error::invalid(
            "test.measurement_sphere_diameter_m",
            test.measurement_sphere_diameter_m,
            "small enough that the sphere holds no grip particle (the LAMMPS engine sums the sphere's stress over free particles)",
        ));
    }
    let model = match engine.model {
        Some(m) => m,
        None => PeerModel::of(law)
            .into_iter()
            .find(|m| *m != PeerModel::YadeCohFrictMat)
            .ok_or_else(|| {
                Error::invalid(
                    "law.name",
                    law.name(),
                    "a law with a LAMMPS model for the LAMMPS engine (linear_contact, any kn/ks; volume_factor_bond)",
                )
            })?,
    };
    let peer = peers::lammps_launched(model, engine.ranks, engine.launcher.as_deref())?;
    let path = test.load_path();
    let strains: Vec<f64> = path.iter().map(|s| s.0).collect();
    let steps = engine.steps.unwrap_or_else(|| relax_steps(specimen.len()));
    let input = lammps::input(
        model,
        specimen,
        law,
        lammps::Protocol::Gripped {
            probes: &probes,
            strains: &strains,
            steps,
        },
        lammps::DATA_FILE,
    )
    .ok_or_else(|| Error::Solver(format!("{} is not a LAMMPS model", model.label())))?;
    let (out, dir) = peers::run_lammps(&peer, &input, "in.grip", engine.timeout)?;
    let version = lammps::version(&out);
    let rows = peers::read_result(dir.path());

    let bond = LatticeBond::of(law, &specimen.params);
    let peak = lammps::peak_strain(&strains);
    let bond_force = bond.kn * peak * bond.length0_m();
    let n = specimen.len();
    let mut points = Vec::with_capacity(path.len());
    let (mut last_step, mut last_strain, mut last_force, mut work) = (0.0, 0.0, 0.0, 0.0);
    for (k, &(_, unloading)) in path.iter().enumerate() {
        let state = (k + 1).to_string();
        let row = rows
            .iter()
            .rev()
            .find(|r| r.kind == "gripped" && r.state == state)
            .ok_or_else(|| {
                Error::Solver(format!(
                    "{}'s result file ({}) has no row of state {state}",
                    peer.name,
                    peers::RESULT_FILE
                ))
            })?;
        let dump_name = lammps::state_dump(k + 1);
        let dump = std::fs::read_to_string(dir.path().join(&dump_name)).unwrap_or_default();
        let particles = lammps::read_dump(&dump, n)
            .ok_or_else(|| Error::Solver(format!("could not read {}'s {dump_name}", peer.name)))?;
        let mut u = vec![Vector3::zeros(); n];
        let mut seen = vec![false; n];
        for &(p, x) in &particles {
            u[p] = x - specimen.positions[p];
            seen[p] = true;
        }
        if let Some(p) = probes
            .slab
            .iter()
            .chain(&probes.sphere)
            .chain(&grips)
            .find(|&&p| !seen[p])
        {
            return Err(Error::Solver(format!(
                "{}'s {dump_name} lacks probed particle {}",
                peer.name,
                p + 1
            )));
        }
        let force = 0.5 * (row.grip_n.0 - row.grip_n.1);
        let measurement = probes.assemble(
            specimen,
            &|p| u[p],
            row.stress_pa[0] * probes.sphere_lattice_volume,
            force,
        );
        let ratio = row.max_free_force_n / bond_force;
        if !(ratio.is_finite() && ratio <= UNRELAXED_RATIO) {
            return Err(Error::Solver(format!(
                "{} did not relax state {state} (strain {:+.4e}) within {steps} steps: largest free force {:.3e} of the bond force kn |eps| L0 (at most {UNRELAXED_RATIO:e}; the run halts at {:.0e}); raise the cap or check the time step",
                peer.name, measurement.strain, ratio, lammps::HALT_RATIO
            )));
        }
        // bpm bonds tally no energy: the grips' work along the path
        // (trapezoidal), which is the stored energy of an elastic specimen
        // at equilibrium.
        work +=
            0.5 * (force + last_force) * (measurement.strain - last_strain) * probes.grip_length0;
        points.push(PathPoint {
            step: k + 1,
            unloading,
            measurement,
            energy_j: work,
            iterations: (row.step - last_step) as usize,
            unbalanced_ratio: ratio,
            pinned_ratio: 0.0,
        });
        (last_step, last_strain, last_force) = (row.step, measurement.strain, force);
    }
    let peak_point = points[test.loading_strains().len() - 1];
    let result = UniaxialResult {
        summary: uniaxial::summary(&peak_point.measurement),
        path: points,
        particles: n,
        bonds: specimen.bonds.len(),
        coordination: specimen.coordination(),
        particles_in_sphere: probes.sphere.len(),
        grip_particles: grips.len(),
        free_dofs: 6 * (n - grips.len()),
        factor_nonzeros: 0,
        factorizations: 0,
        tangents: 0,
        newton_iterations: 0,
        cg_iterations: 0,
        linear: None,
        linear_reason: None,
        multigrid_levels: 0,
        setup_s: 0.0,
        method: SolverMethod::Explicit,
        engine: Some(format!(
            "{version}, {}, {} MPI rank{}",
            model.label(),
            engine.ranks,
            if engine.ranks == 1 { "" } else { "s" }
        )),
        time_step_s: Some(input.time_step_s),
        critical_time_step_s: None,
        explicit_steps: Some(last_step as usize),
        // LAMMPS's equilibria are measured, not checked for stability.
        stability_checked: false,
    };
    Ok(LammpsRun {
        result,
        probes,
        version,
    })
}
