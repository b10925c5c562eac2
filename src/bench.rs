//! `rubberdem bench`: time and peak memory of E and ν of BCC cubes at 1 %
//! strain (one load step, clamped grips), each size in a fresh child process
//! so that its peak resident memory is its own.

use crate::error::Result;
use crate::experiment::{uniaxial, TestParams};
use crate::law::{self, LawParams, PeerModel};
use crate::solver::{LinearSolver, SolverOptions};
use crate::specimen::{Packing, Specimen, SpecimenParams};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One benchmark row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchRow {
    pub cells: usize,
    pub particles: usize,
    pub bonds: usize,
    pub free_dofs: usize,
    pub factor_nonzeros: usize,
    pub build_s: f64,
    /// Of `solve_s`, the linear path's setup: the tangents and their
    /// factorisations or multigrid hierarchies (`StaticSolver::setup_s`).
    pub setup_s: f64,
    pub solve_s: f64,
    pub total_s: f64,
    pub newton_iterations: usize,
    pub factorizations: usize,
    pub tangents: usize,
    pub cg_iterations: usize,
    /// The linear solver the run used ("direct" or "cg") and, for "cg",
    /// the levels of its multigrid hierarchy.
    pub linear: String,
    pub multigrid_levels: usize,
    pub peak_rss_mib: f64,
    pub young_modulus_pa: f64,
    pub poisson_ratio: f64,
}

/// Specimen parameters of a BCC cube of `cells` cells per edge (R = 0.3 mm):
/// 14 cells is the paper's 10 mm cube.
pub fn bcc_cube(cells: usize) -> SpecimenParams {
    let r = 3e-4;
    let a = Packing::Bcc.lattice_constant(r);
    let side = 2.0 * r + (cells as f64 - 0.25) * a;
    SpecimenParams {
        length_m: side,
        width_m: side,
        ..SpecimenParams::default()
    }
}

/// Peak resident set size of this process \[MiB\] (Linux; 0 elsewhere).
pub fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map(|kib| kib / 1024.0)
        .unwrap_or(0.0)
}

/// Runs one size in this process: Table 1 at 1 % (clamped), or with
/// `volumetric` the rubber-like law calibrated to E = 20 MPa, ν = 0.49 at
/// 0.1 % (sliding grips), whose star coupling fills the factor more.
pub fn run_one(cells: usize, volumetric: bool, linear: LinearSolver) -> Result<BenchRow> {
    let start = Instant::now();
    let sp = bcc_cube(cells);
    let specimen = Specimen::build(&sp)?;
    let (law, test) = if volumetric {
        let c = crate::study::incompressible::calibrate(
            Packing::Bcc,
            crate::study::incompressible::VolumetricForm::Energy,
            20e6,
            0.49,
        )?;
        let test = TestParams {
            strain: 0.001,
            steps: 1,
            grips: crate::experiment::GripMode::Sliding,
            measurement_sphere_diameter_m: 0.6 * sp.width_m,
            ..TestParams::default()
        };
        (law::build(&c.law)?, test)
    } else {
        let test = TestParams {
            strain: 0.01,
            steps: 1,
            measurement_sphere_diameter_m: 0.6 * sp.width_m,
            ..TestParams::default()
        };
        (law::build(&LawParams::default())?, test)
    };
    let build_s = start.elapsed().as_secs_f64();
    let t = Instant::now();
    let options = SolverOptions {
        linear,
        ..SolverOptions::default()
    };
    let run = uniaxial::run(&specimen, law.as_ref(), &test, &options)?;
    let solve_s = t.elapsed().as_secs_f64();
    let r = run.result;
    Ok(BenchRow {
        cells,
        particles: r.particles,
        bonds: r.bonds,
        free_dofs: r.free_dofs,
        factor_nonzeros: r.factor_nonzeros,
        build_s,
        setup_s: r.setup_s,
        solve_s,
        total_s: start.elapsed().as_secs_f64(),
        newton_iterations: r.newton_iterations,
        factorizations: r.factorizations,
        tangents: r.tangents,
        cg_iterations: r.cg_iterations,
        linear: r.linear.unwrap_or("-").to_string(),
        multigrid_levels: r.multigrid_levels,
        peak_rss_mib: peak_rss_mib(),
        young_modulus_pa: r.summary.young_modulus_pa,
        poisson_ratio: r.summary.poisson_ratio,
    })
}

/// Markdown table of rows (`setup s` is the part of `solve s` spent on the
/// linear path's setup), with the fitted growth of time and memory.
pub fn table(rows: &[BenchRow]) -> String {
    let mut s = String::from(
        "| cells | particles | bonds | free DOF | linear | levels | nnz(L) | build s | setup s | solve s | total s | Newton it. | factorisations | tangents | CG it. | peak RSS MiB | E MPa | nu |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {} | {} | {:.0} | {:.4} | {:.4} |\n",
            r.cells,
            r.particles,
            r.bonds,
            r.free_dofs,
            r.linear,
            r.multigrid_levels,
            r.factor_nonzeros,
            r.build_s,
            r.setup_s,
            r.solve_s,
            r.total_s,
            r.newton_iterations,
            r.factorizations,
            r.tangents,
            r.cg_iterations,
            r.peak_rss_mib,
            r.young_modulus_pa / 1e6,
            r.poisson_ratio
        );
    }
    s += "\n`setup s` is part of `solve s`: the tangents and their factorisations (direct) or multigrid hierarchies (cg), the stability check's included.\n";
    let points = |f: fn(&BenchRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.particles as f64, f(r))).collect()
    };
    if let (Some(time), Some(memory)) = (
        growth_exponent(&points(|r| r.total_s)),
        growth_exponent(&points(|r| r.peak_rss_mib)),
    ) {
        s += &format!(
            "\nGrowth over these rows (least squares in log-log): time ~ N^{time:.2}, peak memory ~ N^{memory:.2}.\n"
        );
    }
    s
}

/// The exponent a of y ~ x^a fitted by least squares to (ln x, ln y); None
/// for fewer than two distinct sizes or a non-positive value.
pub fn growth_exponent(points: &[(f64, f64)]) -> Option<f64> {
    if points.iter().any(|&(x, y)| !(x > 0.0 && y > 0.0)) {
        return None;
    }
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxx: f64 = logs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 1e-12).then(|| sxy / sxx).filter(|a| a.is_finite())
}

/// Explicit-dynamics throughput on a BCC cube: wall time per step over
/// `steps` steps with the grips moving (clamped, 1 mm/s), on the current
/// rayon pool.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DynamicsRow {
    pub cells: usize,
    pub particles: usize,
    pub bonds: usize,
    pub threads: usize,
    pub steps: usize,
    pub ms_per_step: f64,
    pub bond_updates_per_s: f64,
    pub time_step_s: f64,
    /// Wall time per step in each phase \[ms\]: integration (kick, drift,
    /// rotation), bond loop, particle pass (gather, ratio, kick, FIRE).
    pub integrate_ms: f64,
    pub bonds_ms: f64,
    pub particles_ms: f64,
}

pub fn run_dynamics(cells: usize, steps: usize) -> Result<DynamicsRow> {
    use crate::experiment::measure::Probes;
    use crate::solver::dynamics::{DynamicsOptions, Explicit};
    use crate::solver::{State, System};
    let sp = bcc_cube(cells);
    let specimen = Specimen::build(&sp)?;
    let law = law::build(&LawParams::default())?;
    let mut system = System::new(&specimen, law.as_ref());
    let probes = Probes::new(&specimen, 0.6 * sp.width_m);
    let mut fixed = vec![false; 6 * specimen.len()];
    for &p in probes.left_grip.iter().chain(&probes.right_grip) {
        fixed[6 * p..6 * p + 6].iter_mut().for_each(|f| *f = true);
    }
    let mut ex = Explicit::new(&system, fixed, &DynamicsOptions::default())?;
    for &p in &probes.right_grip {
        ex.prescribed_v[p].x = 1e-3;
    }
    for &p in &probes.left_grip {
        ex.prescribed_v[p].x = -1e-3;
    }
    let mut state = State::reference(specimen.len());
    ex.step(&mut system, &mut state);
    ex.phases = Default::default();
    let t = Instant::now();
    for _ in 0..steps {
        ex.step(&mut system, &mut state);
    }
    let secs = t.elapsed().as_secs_f64();
    let per_step = |s: f64| 1e3 * s / steps as f64;
    Ok(DynamicsRow {
        cells,
        particles: specimen.len(),
        bonds: specimen.bonds.len(),
        threads: rayon::current_num_threads(),
        steps,
        ms_per_step: 1e3 * secs / steps as f64,
        bond_updates_per_s: specimen.bonds.len() as f64 * steps as f64 / secs,
        time_step_s: ex.dt,
        integrate_ms: per_step(ex.phases.integrate_s),
        bonds_ms: per_step(ex.phases.bonds_s),
        particles_ms: per_step(ex.phases.particles_s),
    })
}

/// One row of the peer comparison: CPU time per explicit step on the same
/// specimen, and the bonds each code found.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PeerRow {
    pub code: String,
    pub threads: usize,
    pub bonds: usize,
    pub ms_per_step: f64,
    /// rubberdem's per-core speed over this code's (> 1: rubberdem faster).
    pub rubberdem_speedup: f64,
    pub note: String,
}

/// Times `steps` explicit steps of the BCC cube of `cells` cells in
/// rubberdem (1 and 2 threads), LAMMPS bpm/rotational and YADE CohFrictMat
/// (one core each), in this one run, from inputs generated for the same
/// specimen. A missing or failing peer is a row that says so.
pub fn run_peers(cells: usize, steps: usize) -> Result<Vec<PeerRow>> {
    use crate::peers;
    let sp = bcc_cube(cells);
    let specimen = Specimen::build(&sp)?;
    let law = law::build(&LawParams::default())?;
    let ours1 = crate::solver::with_threads(1, || run_dynamics(cells, steps))?;
    let ours2 = crate::solver::with_threads(2, || run_dynamics(cells, steps))?;
    let dt = ours1.time_step_s;
    let base = ours1.ms_per_step;
    let mut rows = vec![
        PeerRow {
            code: "rubberdem".into(),
            threads: 1,
            bonds: ours1.bonds,
            ms_per_step: base,
            rubberdem_speedup: 1.0,
            note: String::new(),
        },
        PeerRow {
            code: "rubberdem".into(),
            threads: 2,
            bonds: ours2.bonds,
            ms_per_step: ours2.ms_per_step,
            rubberdem_speedup: 1.0,
            note: "wall time".into(),
        },
    ];
    let timeout = std::time::Duration::from_secs(900);
    let missing = |code: &str, note: String| PeerRow {
        code: code.into(),
        threads: 1,
        bonds: 0,
        ms_per_step: f64::NAN,
        rubberdem_speedup: f64::NAN,
        note,
    };
    match peers::lammps_bpm() {
        None => rows.push(missing(
            PeerModel::LammpsBpmRotational.label(),
            format!(
                "not installed: {}",
                peers::install_hint(PeerModel::LammpsBpmRotational)
            ),
        )),
        Some(peer) => {
            let input = peers::lammps::bpm_timing_input(
                &specimen,
                law.as_ref(),
                steps,
                dt,
                peers::lammps::DATA_FILE,
            );
            match peers::run_lammps(&peer, &input, "in.bench", timeout).map(|(out, _)| out) {
                Ok(out) => match (
                    peers::lammps::loop_time_per_step(&out),
                    peers::lammps::bonds_added(&out),
                ) {
                    (Some(t), Some(b)) => rows.push(PeerRow {
                        code: PeerModel::LammpsBpmRotational.label().into(),
                        threads: 1,
                        bonds: b,
                        ms_per_step: 1e3 * t,
                        rubberdem_speedup: 1e3 * t / base,
                        note: format!("{}", peer.program.display()),
                    }),
                    _ => rows.push(missing(
                        PeerModel::LammpsBpmRotational.label(),
                        "could not parse its log".into(),
                    )),
                },
                Err(e) => rows.push(missing(
                    PeerModel::LammpsBpmRotational.label(),
                    e.to_string(),
                )),
            }
        }
    }
    match peers::yade() {
        None => rows.push(missing(
            PeerModel::YadeCohFrictMat.label(),
            format!(
                "not installed: {}",
                peers::install_hint(PeerModel::YadeCohFrictMat)
            ),
        )),
        Some(peer) => {
            let script = peers::yade::timing_script(&specimen, law.as_ref(), steps, dt);
            match peers::run_files(
                &peer,
                &[("bench.py", script.as_str())],
                &["-n", "-x", "-j1", "bench.py"],
                timeout,
            )
            .map(|(out, _)| out)
            {
                Ok(out) => match peers::yade::parse_timing(&out) {
                    Some(t) => rows.push(PeerRow {
                        code: PeerModel::YadeCohFrictMat.label().into(),
                        threads: 1,
                        bonds: t.bonds,
                        ms_per_step: 1e3 * t.cpu_s_per_step,
                        rubberdem_speedup: 1e3 * t.cpu_s_per_step / base,
                        note: "CPU time".into(),
                    }),
                    None => rows.push(missing(
                        PeerModel::YadeCohFrictMat.label(),
                        "could not parse its output".into(),
                    )),
                },
                Err(e) => rows.push(missing(PeerModel::YadeCohFrictMat.label(), e.to_string())),
            }
        }
    }
    Ok(rows)
}

/// The diagnosis benchmark: its data, its time and what it found.
#[derive(Debug, Clone, Serialize)]
pub struct DiagnoseBench {
    pub points: usize,
    pub candidates_fitted: usize,
    pub seconds: f64,
    pub cause: String,
    pub gain: f64,
}

/// Diagnoses a 200-point dataset that lets every candidate be fitted: a
/// tension and a compression cycle to 5 % at two strain rates, from a
/// Maxwell bond (m = 0.5, τ = 1 s) with a deterministic ±1 % ripple as noise.
pub fn run_diagnose() -> Result<DiagnoseBench> {
    use crate::diagnose::{self, data::Dataset};
    use crate::experiment::periodic::uniaxial_path;
    let mut p = LawParams {
        name: "maxwell_bond".into(),
        ..LawParams::default()
    };
    p.parameters.insert("maxwell_ratio".into(), 0.5);
    p.parameters.insert("relaxation_time_s".into(), 1.0);
    let law = law::build(&p)?;
    let spec = SpecimenParams::default();
    let mut csv = String::from("strain,stress_pa,strain_rate_per_s,test\n");
    let mut k = 0usize;
    for (name, rate) in [("slow", 0.01), ("fast", 1.0)] {
        for peak in [0.05, -0.05] {
            // 25 stations up, 25 down.
            let strains: Vec<f64> = (1..=25)
                .map(|i| peak * i as f64 / 25.0)
                .chain((0..25).rev().map(|i| peak * i as f64 / 25.0))
                .collect();
            let mut last = 0.0;
            let stations: Vec<(f64, f64)> = strains
                .iter()
                .map(|&e| {
                    let dt = (e - last).abs() / rate;
                    last = e;
                    (e, dt)
                })
                .collect();
            for s in uniaxial_path(&spec, law.as_ref(), &stations)? {
                k += 1;
                let ripple = 1.0 + 0.01 * (k as f64 * 2.399).sin();
                csv += &format!(
                    "{},{},{rate},{name}-{peak}\n",
                    s.strain,
                    s.nominal_stress_pa * ripple
                );
            }
        }
    }
    let data = Dataset::parse(&csv)?;
    let t = Instant::now();
    let d = diagnose::diagnose(&data, &spec, &LawParams::default())?;
    Ok(DiagnoseBench {
        points: data.len(),
        candidates_fitted: d.fits.len(),
        seconds: t.elapsed().as_secs_f64(),
        cause: d.cause.name().into(),
        gain: d.gain,
    })
}

/// One row of `bench --time-to-result`: a code and protocol from start to
/// a quasi-static E and ν of the same gripped cube, measured alike (grip
/// reaction over the occupied cross-section, eq. 2 for ν).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimeToResultRow {
    pub code: String,
    pub protocol: String,
    pub steps: Option<usize>,
    pub wall_s: f64,
    pub young_modulus_pa: Option<f64>,
    pub poisson_ratio: Option<f64>,
    /// Relative differences from rubberdem static.
    pub rel_diff_e: Option<f64>,
    pub rel_diff_nu: Option<f64>,
    pub note: String,
}

/// Steps the paper's literal protocol may take in its one load step here
/// before the bench gives up (it needs hundreds of thousands on the
/// paper's cube: BENCHMARKS.md).
const PAPER_PROTOCOL_CAP: usize = 50_000;

/// Time to result on the BCC cube of `cells` cells (14: the paper's),
/// 1 % clamped tension in one load step: rubberdem static, rubberdem
/// explicit with the default protocol (FIRE) and with the paper's literal
/// one (local damping 0.7, grips at 1 mm/s, ratio 1e-6; capped), then, with
/// `peers`, the generated LAMMPS bpm/rotational and YADE inputs, each on
/// one core, in this one run. Every E and ν is measured with the same
/// definitions and compared with the static solver's.
pub fn run_time_to_result(cells: usize, peers: bool) -> Result<Vec<TimeToResultRow>> {
    use crate::solver::dynamics::{DampingKind, DynamicsOptions};
    use crate::solver::SolverMethod;
    let sp = bcc_cube(cells);
    let specimen = Specimen::build(&sp)?;
    let law = law::build(&LawParams::default())?;
    let strain = 0.01;
    let test = TestParams {
        strain,
        steps: 1,
        measurement_sphere_diameter_m: 0.6 * sp.width_m,
        ..TestParams::default()
    };
    let measure = |r: &uniaxial::UniaxialResult| {
        (
            r.summary.young_modulus_grip_occupied_pa,
            r.summary.poisson_ratio,
        )
    };
    let t = Instant::now();
    let stat = uniaxial::run(&specimen, law.as_ref(), &test, &SolverOptions::default())?;
    let static_s = t.elapsed().as_secs_f64();
    let (e0, nu0) = measure(&stat.result);
    let row = |code: &str, protocol: &str, steps, wall_s, found: Option<(f64, f64)>, note| {
        TimeToResultRow {
            code: code.into(),
            protocol: protocol.into(),
            steps,
            wall_s,
            young_modulus_pa: found.map(|f| f.0),
            poisson_ratio: found.map(|f| f.1),
            rel_diff_e: found.map(|f| (f.0 - e0) / e0),
            rel_diff_nu: found.map(|f| (f.1 - nu0) / nu0),
            note,
        }
    };
    let threads = rayon::current_num_threads();
    let mut rows = vec![row(
        "rubberdem static",
        "Newton, sparse Cholesky",
        None,
        static_s,
        Some((e0, nu0)),
        format!("{threads} threads; the reference"),
    )];
    for (protocol, dynamics) in [
        ("explicit, default (FIRE)", DynamicsOptions::default()),
        (
            "explicit, the paper's (local damping 0.7, 1 mm/s, ratio 1e-6)",
            DynamicsOptions {
                damping: DampingKind::Local,
                max_steps: PAPER_PROTOCOL_CAP,
                ..DynamicsOptions::default()
            },
        ),
    ] {
        let options = SolverOptions {
            method: SolverMethod::Explicit,
            dynamics,
            ..SolverOptions::default()
        };
        let t = Instant::now();
        let run = uniaxial::run(&specimen, law.as_ref(), &test, &options);
        let wall = t.elapsed().as_secs_f64();
        rows.push(match run {
            Ok(run) => row(
                "rubberdem",
                protocol,
                run.result.explicit_steps,
                wall,
                Some(measure(&run.result)),
                format!("{threads} threads"),
            ),
            Err(e) => row(
                "rubberdem",
                protocol,
                None,
                wall,
                None,
                format!("no result within {PAPER_PROTOCOL_CAP} steps of its load step: {e}"),
            ),
        });
    }
    if !peers {
        return Ok(rows);
    }
    let cap = crate::crosscheck::relax_steps(specimen.len());
    let timeout = std::time::Duration::from_secs(1800);
    let probes = &stat.probes;
    let halt = format!(
        "viscous damping, halted at max free force {:.0e} kn eps L0 (cap {cap} steps), 1 core",
        crate::peers::lammps::HALT_RATIO
    );
    let t = Instant::now();
    let lammps = crate::crosscheck::lammps_gripped(
        &specimen,
        law.as_ref(),
        &test,
        PeerModel::LammpsBpmRotational,
        cap,
        1,
        timeout,
    );
    let lammps_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let yade =
        crate::crosscheck::yade_gripped(&specimen, law.as_ref(), probes, &[strain], cap, timeout);
    let yade_s = t.elapsed().as_secs_f64();
    for (code, protocol, run, wall) in [
        (
            PeerModel::LammpsBpmRotational.label(),
            halt.clone(),
            lammps,
            lammps_s,
        ),
        (
            PeerModel::YadeCohFrictMat.label(),
            halt.replace("viscous damping", "affine ramp, local damping 0.7"),
            yade,
            yade_s,
        ),
    ] {
        rows.push(match run {
            Ok(r) => row(
                code,
                &protocol,
                r.steps,
                wall,
                Some((r.young_modulus_pa, r.poisson_ratio)),
                match r.unbalanced_ratio {
                    Some(ratio) => format!("{}; final ratio {ratio:.1e}", r.version),
                    None => r.version.clone(),
                },
            ),
            Err(e) => row(code, &protocol, None, wall, None, e.to_string()),
        });
    }
    Ok(rows)
}

/// Markdown table of the time-to-result rows (a missing number is "-").
pub fn time_to_result_table(rows: &[TimeToResultRow]) -> String {
    let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".into(), f);
    let mut s = String::from("| code | protocol | steps | wall s | E MPa | ν | ΔE vs static | Δν vs static | note |\n|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {:.2} | {} | {} | {} | {} | {} |\n",
            r.code,
            r.protocol,
            r.steps.map_or("-".into(), |n| n.to_string()),
            r.wall_s,
            opt(r.young_modulus_pa, &|v| format!("{:.4}", v / 1e6)),
            opt(r.poisson_ratio, &|v| format!("{v:.4}")),
            opt(r.rel_diff_e, &|v| format!("{:.3} %", 100.0 * v)),
            opt(r.rel_diff_nu, &|v| format!("{:.3} %", 100.0 * v)),
            r.note.replace('\n', " ").replace('|', "/")
        );
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_growth_exponent_of_a_power_law_is_its_power() {
        let points: Vec<(f64, f64)> = [1e3, 1e4, 3e5]
            .iter()
            .map(|&x: &f64| (x, 3.0 * x.powf(1.5)))
            .collect();
        let a = super::growth_exponent(&points).unwrap();
        assert!((a - 1.5).abs() < 1e-12, "{a}");
        assert_eq!(super::growth_exponent(&points[..1]), None);
        assert_eq!(super::growth_exponent(&[(1.0, 0.0), (2.0, 1.0)]), None);
    }

    /// The setup is timed inside the solve on both paths, so it is a
    /// positive part of it; and a time never reaches a run's outputs,
    /// which must be the same bits on every run.
    #[test]
    fn the_setup_is_a_part_of_the_solve_and_no_output() {
        use crate::solver::LinearSolver;
        for linear in [LinearSolver::Direct, LinearSolver::Cg] {
            let row = super::run_one(4, false, linear).unwrap();
            assert!(
                row.setup_s > 0.0 && row.setup_s <= row.solve_s,
                "{linear:?}: setup {} s of a {} s solve",
                row.setup_s,
                row.solve_s
            );
        }
        let sp = super::bcc_cube(4);
        let specimen = crate::specimen::Specimen::build(&sp).unwrap();
        let law = crate::law::build(&crate::law::LawParams::default()).unwrap();
        let test = crate::experiment::TestParams {
            strain: 0.01,
            steps: 1,
            measurement_sphere_diameter_m: 0.6 * sp.width_m,
            ..crate::experiment::TestParams::default()
        };
        let run = crate::experiment::uniaxial::run(
            &specimen,
            law.as_ref(),
            &test,
            &crate::solver::SolverOptions::default(),
        )
        .unwrap();
        assert!(run.result.setup_s > 0.0);
        let json = serde_json::to_string(&run.result).unwrap();
        assert!(!json.contains("\"setup_s\""), "{json}");
    }
}
