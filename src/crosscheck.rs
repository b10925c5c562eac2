//! `rubberdem crosscheck`: the same specimen and test run by rubberdem and
//! by the established codes, measured with one set of definitions. The
//! peers' final positions and grip reactions are read back and measured by
//! rubberdem's own code (E = grip reaction / occupied cross-section / ε,
//! ν by eq. 2 from the mid-length slab), so only the mechanics differ.

use crate::error::{Error, Result};
use crate::experiment::measure::Probes;
use crate::experiment::{periodic, uniaxial, GripMode, TestParams};
use crate::io::Experiment;
use crate::law::{self, BondLaw, PeerModel};
use crate::peers;
use crate::peers::engine::{self as lammps_engine, LammpsEngine};
use crate::physics::LatticeBond;
use crate::solver::SolverOptions;
use crate::specimen::Specimen;
use nalgebra::Vector3;
use serde::Serialize;
use std::time::Duration;

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub code: String,
    pub version: String,
    pub case: String,
    pub young_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub rel_diff_e: Option<f64>,
    pub rel_diff_nu: Option<f64>,
    pub passed: bool,
    /// "ok", "reference", "theory", "not installed" or the failure.
    pub status: String,
    /// The peer's final residual: largest force over the bond force of the
    /// applied strain, kn ε L0 (periodic cells; None where not measured).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unbalanced_ratio: Option<f64>,
    /// The gripped test's load path: (strain, grip reaction / occupied
    /// cross-section \[Pa\]) per relaxed state, one per load step.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 2]>,
}

/// The whole crosscheck.
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    pub rows: Vec<Row>,
    pub passed: bool,
    pub tolerance: f64,
}

/// What a peer's gripped run gives, measured by rubberdem.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerRun {
    pub young_modulus_pa: f64,
    pub poisson_ratio: f64,
    /// The peer's version line.
    pub version: String,
    /// The final unbalanced ratio: largest force on a free particle over
    /// the bond force of the applied strain, kn ε L0.
    pub unbalanced_ratio: Option<f64>,
    /// The step the peer stopped at (its last result row).
    pub steps: Option<usize>,
    /// (strain, grip stress on the occupied cross-section \[Pa\]) per
    /// relaxed state, as [`Row::path`].
    pub path: Vec<[f64; 2]>,
}

pub use crate::peers::engine::relax_steps;

fn measured(probes: &Probes, positions: &[Vector3<f64>], force: f64, strain: f64) -> (f64, f64) {
    let [ly, lz] = probes.lateral_strains(&|p| positions[p]);
    (
        force / probes.occupied_area / strain,
        -0.5 * (ly + lz) / strain,
    )
}

fn compare(
    code: &str,
    version: String,
    case: &str,
    e: f64,
    nu: f64,
    reference: (f64, f64),
    tol: f64,
) -> Row {
    let de = (e - reference.0) / reference.0;
    let dn = (nu - reference.1) / reference.1.abs().max(1e-12);
    Row {
        code: code.into(),
        version,
        case: case.into(),
        young_modulus_pa: Some(e),
        poisson_ratio: Some(nu),
        rel_diff_e: Some(de),
        rel_diff_nu: Some(dn),
        passed: de.abs() <= tol && dn.abs() <= tol,
        status: "ok".into(),
        unbalanced_ratio: None,
        path: Vec::new(),
    }
}

fn missing(code: &str, case: &str, status: String) -> Row {
    Row {
        code: code.into(),
        version: String::new(),
        case: case.into(),
        young_modulus_pa: None,
        poisson_ratio: None,
        rel_diff_e: None,
        rel_diff_nu: None,
        passed: false,
        status,
        unbalanced_ratio: None,
        path: Vec::new(),
    }
}

/// Runs the gripped test of `exp` (clamped grips) in rubberdem and in every
/// installed peer; `tolerance` is relative, on E and ν.
pub fn run(exp: &Experiment, tolerance: f64, timeout: Duration) -> Result<Table> {
    exp.validate()?;
    let law = law::build(&exp.law)?;
    run_with_law(exp, law.as_ref(), tolerance, timeout)
}

/// [`run`] with a law object (e.g. one being validated, not registered).
pub fn run_with_law(
    exp: &Experiment,
    law: &dyn BondLaw,
    tolerance: f64,
    timeout: Duration,
) -> Result<Table> {
    exp.validate()?;
    if exp.test.grips != GripMode::Clamped {
        return Err(Error::invalid(
            "test.grips",
            "sliding",
            "clamped (the peers' inputs hold the end layers fixed)",
        ));
    }
    crate::solver::memory::check(
        &exp.specimen,
        &exp.solver,
        law.star_term().is_some(),
        exp.test.largest_strain(),
    )?;
    let specimen = Specimen::build(&exp.specimen)?;
    let case = format!(
        "{}{} {:.1}x{:.1}x{:.1} mm, {}, strain {:+.2} %, clamped",
        exp.specimen.packing,
        if law.name() == crate::law::linear_contact::NAME {
            String::new()
        } else {
            format!(" {}", law.name())
        },
        1e3 * exp.specimen.length_m,
        1e3 * exp.specimen.width_m,
        1e3 * exp.specimen.width_m,
        crate::law::params::kn_over_ks_label(exp.law.kn_over_ks),
        100.0 * exp.test.strain
    );
    // The experiment's load steps, loading only: E and ν are compared at
    // the target strain, the states before it draw the load path.
    let mut test = exp.test.clone();
    test.unload = false;
    let ours = uniaxial::run(&specimen, law, &test, &SolverOptions::default())?;
    let s = ours.result.summary;
    let reference = (s.young_modulus_grip_occupied_pa, s.poisson_ratio);
    let mut rows = vec![Row {
        code: "rubberdem static".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        case: case.clone(),
        young_modulus_pa: Some(reference.0),
        poisson_ratio: Some(reference.1),
        rel_diff_e: Some(0.0),
        rel_diff_nu: Some(0.0),
        passed: true,
        status: "reference".into(),
        unbalanced_ratio: None,
        path: grip_path(&ours.result),
    }];
    let ours_periodic = periodic::run(&exp.specimen, law, 2);
    if let Ok(p) = &ours_periodic {
        rows.push(Row {
            code: "exact theory (infinite lattice)".into(),
            version: String::new(),
            case: format!("{} periodic, small strain", exp.specimen.packing),
            young_modulus_pa: Some(p.young_modulus_pa),
            poisson_ratio: Some(p.poisson_ratio),
            rel_diff_e: Some((p.young_modulus_pa - reference.0) / reference.0),
            rel_diff_nu: Some((p.poisson_ratio - reference.1) / reference.1),
            passed: true,
            status: "theory: an infinite lattice, not the gripped specimen (not compared)".into(),
            unbalanced_ratio: None,
            path: Vec::new(),
        });
    }
    rows.extend(periodic_rows(exp, law, &ours_periodic, tolerance, timeout));
    let probes = &ours.probes;
    let steps = relax_steps(specimen.len());
    let job = Job {
        specimen: &specimen,
        law,
        test: &test,
        probes,
        steps,
        timeout,
        case: &case,
        reference,
        tolerance,
    };
    for model in PeerModel::of(law) {
        let absent = format!("not installed: {}", peers::install_hint(model));
        let installed = peers::installed(model).is_some();
        rows.push(match model {
            PeerModel::YadeCohFrictMat => job.row(model.label(), installed, &absent, || job.yade()),
            _ => job.row(model.label(), installed, &absent, || job.lammps(model)),
        });
    }
    let passed = rows.iter().all(|r| r.passed);
    Ok(Table {
        rows,
        passed,
        tolerance,
    })
}

/// The error of a run whose peer is absent.
fn not_installed(model: PeerModel) -> Error {
    Error::Solver(format!(
        "{} is not installed: {}",
        model.label(),
        peers::install_hint(model)
    ))
}

/// A peer's largest free-particle force over the bond force of `strain`,
/// kn |ε| L0: its final unbalanced ratio.
fn unbalanced(
    params: &crate::specimen::SpecimenParams,
    law: &dyn BondLaw,
    strain: f64,
    force: f64,
) -> f64 {
    let bond = LatticeBond::of(law, params);
    force / (bond.phys.kn * strain.abs() * bond.length0_m())
}

/// E and ν (grip reaction / occupied cross-section, eq. 2) at the target
/// strain of the gripped `test` (its load steps, no unloading) run by
/// LAMMPS `model` on `ranks` MPI processes (1 = serial), measured with
/// rubberdem's definitions, with at most `steps` relaxation steps per
/// state; also the LAMMPS version line and the load path.
pub fn lammps_gripped(
    specimen: &Specimen,
    law: &dyn BondLaw,
    test: &TestParams,
    model: PeerModel,
    steps: usize,
    ranks: usize,
    timeout: Duration,
) -> Result<PeerRun> {
    let mut test = test.clone();
    test.unload = false;
    let engine = LammpsEngine {
        ranks,
        model: Some(model),
        steps: Some(steps),
        timeout,
        ..LammpsEngine::default()
    };
    let run = lammps_engine::run(specimen, law, &test, &engine)?;
    let r = &run.result;
    let last = r.path.last().expect("one state");
    Ok(PeerRun {
        young_modulus_pa: r.summary.young_modulus_grip_occupied_pa,
        poisson_ratio: r.summary.poisson_ratio,
        version: run.version,
        unbalanced_ratio: Some(last.unbalanced_ratio),
        steps: r.explicit_steps,
        path: grip_path(r),
    })
}

/// (strain, grip reaction / occupied cross-section) of every state of a
/// gripped run.
fn grip_path(r: &uniaxial::UniaxialResult) -> Vec<[f64; 2]> {
    r.path
        .iter()
        .map(|p| [p.measurement.strain, p.measurement.stress_grip_occupied_pa])
        .collect()
}

/// One gripped case as every peer runs it.
struct Job<'a> {
    specimen: &'a Specimen,
    law: &'a dyn BondLaw,
    test: &'a TestParams,
    probes: &'a Probes,
    steps: usize,
    timeout: Duration,
    case: &'a str,
    reference: (f64, f64),
    tolerance: f64,
}

impl Job<'_> {
    /// The table row of one peer: "not installed", its failure, or its E
    /// and ν compared with the reference.
    fn row(
        &self,
        code: &str,
        installed: bool,
        install: &str,
        run: impl FnOnce() -> Result<PeerRun>,
    ) -> Row {
        if !installed {
            return missing(code, self.case, install.to_string());
        }
        match run() {
            Ok(run) => Row {
                unbalanced_ratio: run.unbalanced_ratio,
                path: run.path,
                ..compare(
                    code,
                    run.version,
                    self.case,
                    run.young_modulus_pa,
                    run.poisson_ratio,
                    self.reference,
                    self.tolerance,
                )
            },
            Err(e) => missing(code, self.case, e.to_string()),
        }
    }

    /// The generated gripped input of the LAMMPS `model`, run.
    fn lammps(&self, model: PeerModel) -> Result<PeerRun> {
        lammps_gripped(
            self.specimen,
            self.law,
            self.test,
            model,
            self.steps,
            1,
            self.timeout,
        )
    }

    /// YADE with CohFrictMat.
    fn yade(&self) -> Result<PeerRun> {
        yade_gripped(
            self.specimen,
            self.law,
            self.probes,
            &self.test.loading_strains(),
            self.steps,
            self.timeout,
        )
    }
}

/// E and ν of the gripped test run by YADE with CohFrictMat (one core) on
/// the load path `strains` (each state ramped and relaxed), measured with
/// rubberdem's definitions at the last state; also the path of grip stress.
pub fn yade_gripped(
    specimen: &Specimen,
    law: &dyn BondLaw,
    probes: &Probes,
    strains: &[f64],
    steps: usize,
    timeout: Duration,
) -> Result<PeerRun> {
    let peer = peers::yade().ok_or_else(|| not_installed(PeerModel::YadeCohFrictMat))?;
    let script = peers::yade::gripped_script(
        specimen,
        law,
        &probes.left_grip,
        &probes.right_grip,
        strains,
        steps,
    );
    let (out, dir) = peers::run_files(
        &peer,
        &[("grip.py", script.as_str())],
        &["-n", "-x", "-j1", "grip.py"],
        timeout,
    )?;
    // YADE's O.forces on a blocked body is the force the bonds exert on
    // it: + on the left grip in tension, − on the right. Each state's
    // last row is its relaxed state.
    let rows = peers::read_result(dir.path());
    let states: Option<Vec<&peers::ResultRow>> = (1..=strains.len())
        .map(|k| {
            rows.iter()
                .rev()
                .find(|r| r.kind == "gripped" && r.state == k.to_string())
        })
        .collect();
    let (Some(states), Some(pos)) = (states, peers::yade::parse_positions(&out, specimen.len()))
    else {
        return Err(Error::Solver(format!(
            "could not read YADE's result file ({}) for every state, or its final positions",
            peers::RESULT_FILE
        )));
    };
    let force = |r: &peers::ResultRow| 0.5 * (r.grip_n.0 - r.grip_n.1);
    let (r, strain) = (states[states.len() - 1], strains[strains.len() - 1]);
    let (e, nu) = measured(probes, &pos, force(r), strain);
    Ok(PeerRun {
        young_modulus_pa: e,
        poisson_ratio: nu,
        version: "YADE 2023.02a".into(),
        unbalanced_ratio: Some(unbalanced(
            &specimen.params,
            law,
            strain,
            r.max_free_force_n,
        )),
        steps: Some(r.step as usize),
        path: states
            .iter()
            .zip(strains)
            .map(|(r, &eps)| [eps, force(r) / probes.occupied_area])
            .collect(),
    })
}

/// What a peer's periodic cell gives: E and ν along x from its normal
/// stiffness block, or the zero-energy strain it found; and its largest
/// residual force component.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicPeer {
    pub young_modulus_pa: f64,
    pub poisson_ratio: f64,
    /// A strain that costs no energy (C11 = C12, or C66 = 0), if any.
    pub zero_mode: Option<String>,
    pub fmax_n: f64,
}

/// The periodic rows of a peer's result file.
fn periodic_states(dir: &std::path::Path) -> Vec<peers::ResultRow> {
    peers::read_result(dir)
        .into_iter()
        .filter(|r| r.kind == "periodic")
        .collect()
}

/// E, ν along x from the four states of the periodic protocol: the 3×3
/// normal block C (column k = σ/ε_k, symmetrised) and C66, inverted for
/// uniaxial stress (E = 1/S11, ν = −(S12 + S13)/(2 S11)).
pub fn periodic_from_states(states: &[peers::ResultRow]) -> Result<PeriodicPeer> {
    let get = |name: &str| {
        states
            .iter()
            .find(|s| s.state == name)
            .ok_or_else(|| Error::Solver(format!("the peer printed no '{name}' state")))
    };
    let mut c = nalgebra::Matrix3::zeros();
    let mut fmax = 0.0f64;
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let s = get(axis)?;
        fmax = fmax.max(s.max_free_force_n);
        for r in 0..3 {
            c[(r, k)] = s.stress_pa[r] / s.strain;
        }
    }
    let c = 0.5 * (c + c.transpose());
    let shear = get("xy")?;
    fmax = fmax.max(shear.max_free_force_n);
    let c66 = shear.stress_pa[3] / shear.strain;
    let eig = c.symmetric_eigen().eigenvalues;
    let (lo, hi) = (eig.min(), eig.max().max(c66));
    // A zero mode measured at finite strain keeps an O(strain) stiffness
    // (the prestressed geometry): the threshold scales with it.
    let emax = states.iter().map(|s| s.strain.abs()).fold(0.0, f64::max);
    let tiny = (10.0 * emax).max(1e-6) * hi;
    let zero_mode = if lo < tiny {
        Some(format!(
            "a volume-preserving normal strain costs no energy (normal-block eigenvalue {lo:.3e} Pa vs {hi:.3e} Pa)"
        ))
    } else if c66 < tiny {
        Some(format!(
            "a shear strain costs no energy (C66 = {c66:.3e} Pa vs {hi:.3e} Pa)"
        ))
    } else {
        None
    };
    let (e, nu) = match (zero_mode.is_none(), c.try_inverse()) {
        (true, Some(s)) => (1.0 / s[(0, 0)], -0.5 * (s[(0, 1)] + s[(0, 2)]) / s[(0, 0)]),
        _ => (f64::NAN, f64::NAN),
    };
    Ok(PeriodicPeer {
        young_modulus_pa: e,
        poisson_ratio: nu,
        zero_mode,
        fmax_n: fmax,
    })
}

/// Conventional cells per edge of the peers' periodic boxes: at least 3,
/// and every edge at least four grown diameters (YADE's collider refuses a
/// body larger than half the cell; LAMMPS's bonds then never meet two
/// images of one atom).
pub fn peer_cells(params: &crate::specimen::SpecimenParams) -> usize {
    let c = params.packing.cell(params.radius_m);
    let edge = c.x.min(c.y).min(c.z);
    let need = 4.0 * 2.0 * params.grown_radius() * 1.05;
    ((need / edge).ceil() as usize).max(3)
}

/// Damped steps per strain state of the peers' periodic cells (LAMMPS:
/// viscous damping; YADE: local damping 0.7, which relaxes faster).
pub const LAMMPS_PERIODIC_STEPS: usize = 4000;
pub const YADE_PERIODIC_STEPS: usize = 2000;

/// Box strain of the peers' periodic cells: small, so that their Cauchy
/// stress at finite strain differs from the small-strain theory by
/// O(strain) (2.4e-4 for FCC here), far inside the tolerance.
pub const PERIODIC_STRAIN: f64 = 1e-4;

/// The periodic cell in each LAMMPS the law has an equivalent in, against
/// rubberdem's periodic cell; where ours finds the lattice unstable, the
/// peer must find a zero-energy strain too.
fn periodic_rows(
    exp: &Experiment,
    law: &dyn BondLaw,
    ours: &Result<periodic::PeriodicResult>,
    tolerance: f64,
    timeout: Duration,
) -> Vec<Row> {
    let cells = peer_cells(&exp.specimen);
    // The box strain takes the test's sign: a compression case checks the
    // periodic cell in compression.
    let strain = PERIODIC_STRAIN.copysign(exp.test.strain);
    let case = format!(
        "{} periodic, {cells} cells, {}, box strain {strain:.0e}",
        exp.specimen.packing,
        crate::law::params::kn_over_ks_label(exp.law.kn_over_ks)
    );
    let ratio = |p: &PeriodicPeer| Some(unbalanced(&exp.specimen, law, strain, p.fmax_n));
    let mut rows = Vec::new();
    for model in PeerModel::of(law) {
        let name = model.periodic_label();
        let Some(peer) = peers::installed(model) else {
            rows.push(missing(
                name,
                &case,
                format!("not installed: {}", peers::install_hint(model)),
            ));
            continue;
        };
        let peer = match model {
            PeerModel::YadeCohFrictMat => yade_periodic(&exp.specimen, law, cells, strain, timeout),
            _ => lammps_periodic(&exp.specimen, law, cells, strain, &peer, model, timeout),
        };
        rows.push(match (peer, ours) {
            (Err(e), _) => missing(name, &case, e.to_string()),
            (Ok((p, version)), Ok(o)) => match &p.zero_mode {
                None => Row {
                    unbalanced_ratio: ratio(&p),
                    ..compare(
                        name,
                        version,
                        &case,
                        p.young_modulus_pa,
                        p.poisson_ratio,
                        (o.young_modulus_pa, o.poisson_ratio),
                        tolerance,
                    )
                },
                Some(m) => Row {
                    status: format!("peer finds {m}, rubberdem a stable lattice"),
                    ..missing(name, &case, String::new())
                },
            },
            (Ok((p, version)), Err(e)) => Row {
                code: name.into(),
                version,
                case: case.clone(),
                young_modulus_pa: None,
                poisson_ratio: None,
                rel_diff_e: None,
                rel_diff_nu: None,
                passed: p.zero_mode.is_some(),
                status: match &p.zero_mode {
                    Some(m) => format!("unstable in both: peer finds {m}; rubberdem: {e}"),
                    None => format!("peer finds a stable lattice, rubberdem: {e}"),
                },
                unbalanced_ratio: ratio(&p),
                path: Vec::new(),
            },
        });
    }
    rows
}

/// The periodic cell of `cells`³ conventional cells in YADE (`O.periodic`,
/// strained through the cell's velocity gradient).
pub fn yade_periodic(
    params: &crate::specimen::SpecimenParams,
    law: &dyn BondLaw,
    cells: usize,
    strain: f64,
    timeout: Duration,
) -> Result<(PeriodicPeer, String)> {
    let cell = Specimen::build_periodic(params, cells)?;
    let peer = peers::yade()
        .ok_or_else(|| Error::Solver("YADE is not installed: apt-get install -y yade".into()))?;
    let script = peers::yade::periodic_script(&cell, law, strain, YADE_PERIODIC_STEPS);
    let (_, dir) = peers::run_files(
        &peer,
        &[("periodic.py", script.as_str())],
        &["-n", "-x", "-j1", "periodic.py"],
        timeout,
    )?;
    let states = periodic_states(dir.path());
    Ok((periodic_from_states(&states)?, "YADE 2023.02a".into()))
}

/// The periodic cell of `cells`³ conventional cells in one LAMMPS (`peer`)
/// from the input writer `input`, at box strain `strain`.
pub fn lammps_periodic(
    params: &crate::specimen::SpecimenParams,
    law: &dyn BondLaw,
    cells: usize,
    strain: f64,
    peer: &peers::Peer,
    model: PeerModel,
    timeout: Duration,
) -> Result<(PeriodicPeer, String)> {
    let cell = Specimen::build_periodic(params, cells)?;
    let protocol = peers::lammps::Protocol::Periodic {
        strain,
        steps: LAMMPS_PERIODIC_STEPS,
    };
    let input = peers::lammps::input(model, &cell, law, protocol, peers::lammps::DATA_FILE)
        .ok_or_else(|| Error::Solver(format!("{} is not a LAMMPS model", model.label())))?;
    let (out, dir) = peers::run_lammps(peer, &input, "in.periodic", timeout)?;
    let states = periodic_states(dir.path());
    Ok((periodic_from_states(&states)?, peers::lammps::version(&out)))
}

/// The peer inputs `rubberdem generate` writes, as (file name, text) per
/// folder: `lammps_inputs/` and `yade_scripts/`.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    pub lammps: Vec<(String, String)>,
    pub yade: Vec<(String, String)>,
}

/// The peer inputs of `exp`: its gripped test (`{stem}_gripped.in`, `.py`)
/// and the periodic cell of its lattice (`{stem}_periodic.in`, `.py`).
/// Deterministic: the same experiment gives the same bytes.
pub fn generate(exp: &Experiment, stem: &str) -> Result<Generated> {
    exp.validate()?;
    let law = law::build(&exp.law)?;
    let specimen = Specimen::build(&exp.specimen)?;
    let probes = Probes::new(&specimen, exp.test.measurement_sphere_diameter_m);
    let steps = relax_steps(specimen.len());
    let bpm = PeerModel::LammpsBpmRotational;
    // The whole load path of the test, as `run --engine lammps` runs it.
    let strains: Vec<f64> = exp.test.load_path().iter().map(|s| s.0).collect();
    let gripped = peers::lammps::input(
        bpm,
        &specimen,
        law.as_ref(),
        peers::lammps::Protocol::Gripped {
            probes: &probes,
            strains: &strains,
            steps,
        },
        &format!("{stem}_gripped.data"),
    )
    .expect("a LAMMPS model");
    let yade = peers::yade::gripped_script(
        &specimen,
        law.as_ref(),
        &probes.left_grip,
        &probes.right_grip,
        &strains,
        steps,
    );
    let cell = Specimen::build_periodic(&exp.specimen, peer_cells(&exp.specimen))?;
    let periodic = peers::lammps::input(
        bpm,
        &cell,
        law.as_ref(),
        peers::lammps::Protocol::Periodic {
            strain: PERIODIC_STRAIN,
            steps: LAMMPS_PERIODIC_STEPS,
        },
        &format!("{stem}_periodic.data"),
    )
    .expect("a LAMMPS model");
    let mut lammps = Vec::new();
    for (name, input) in [("gripped", gripped), ("periodic", periodic)] {
        lammps.push((format!("{stem}_{name}.in"), input.script));
        lammps.push((input.data_file, input.data));
    }
    Ok(Generated {
        lammps,
        yade: vec![
            (format!("{stem}_gripped.py"), yade),
            (
                format!("{stem}_periodic.py"),
                peers::yade::periodic_script(
                    &cell,
                    law.as_ref(),
                    PERIODIC_STRAIN,
                    YADE_PERIODIC_STEPS,
                ),
            ),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four periodic states of an isotropic solid (σ = λ tr ε I + 2 μ ε,
    /// written as a peer's result rows) give back its E and ν, the closed
    /// form μ(3λ + 2μ)/(λ + μ) and λ/(2(λ + μ)); C66 = 0 is the shear zero mode.
    #[test]
    fn periodic_states_of_an_isotropic_solid_give_its_e_and_nu() {
        let (lambda, mu, strain) = (3.0e6, 2.0e6, 1e-4);
        let row = |state: &str, stress_pa: [f64; 4]| peers::ResultRow {
            kind: "periodic".into(),
            step: 0.0,
            state: state.into(),
            strain,
            stress_pa,
            grip_n: (0.0, 0.0),
            max_free_force_n: 1e-12,
        };
        let normal = |k: usize| {
            let mut s = [lambda * strain; 4];
            s[k] += 2.0 * mu * strain;
            s[3] = 0.0;
            s
        };
        let states = |c66: f64| {
            vec![
                row("x", normal(0)),
                row("y", normal(1)),
                row("z", normal(2)),
                row("xy", [0.0, 0.0, 0.0, c66 * strain]),
            ]
        };
        let p = periodic_from_states(&states(mu)).unwrap();
        let e = mu * (3.0 * lambda + 2.0 * mu) / (lambda + mu);
        let nu = lambda / (2.0 * (lambda + mu));
        assert!(
            (p.young_modulus_pa - e).abs() < 1e-9 * e,
            "{} vs {e}",
            p.young_modulus_pa
        );
        assert!(
            (p.poisson_ratio - nu).abs() < 1e-12,
            "{} vs {nu}",
            p.poisson_ratio
        );
        assert!(p.zero_mode.is_none());
        let p = periodic_from_states(&states(0.0)).unwrap();
        assert!(p.zero_mode.unwrap().contains("shear"));
    }
}
