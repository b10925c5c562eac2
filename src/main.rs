//! The rubberdem command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use rubberdem::experiment::periodic;
use rubberdem::io::{self, Experiment, Outputs};
use rubberdem::law::{self, LawParams};
use rubberdem::specimen::{Packing, SpecimenParams};
use rubberdem::{summary, Error, Result};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "rubberdem",
    version,
    about = "Bonded-particle DEM of rubber-like specimens (regular sphere packings with contact bonds), with exact lattice theory"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Uniaxial test of an experiment file (TOML; every field defaults to the
    /// paper's 10 mm BCC cube, Table 1, 1 % tension). Prints E and ν of the
    /// finite specimen beside the infinite lattice's exact values.
    #[command(allow_negative_numbers = true)]
    Run {
        /// Experiment file; omitted = the embedded defaults (the paper's test).
        file: Option<PathBuf>,
        /// Write the JSON summary here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the load path as CSV here (atomically).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Worker threads (0 = all cores); results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Solver: static (Newton, default) or explicit (damped dynamics).
        #[arg(long)]
        solver: Option<String>,
        /// Write a VTK time series (one .vtp per load step and steps.pvd)
        /// into this folder, for ParaView.
        #[arg(long)]
        vtk: Option<PathBuf>,
    },
    /// Time and peak memory of E and ν of BCC cubes at 1 % strain (the
    /// paper's cube is 14 cells); each size runs in its own child process.
    #[command(allow_negative_numbers = true)]
    Bench {
        /// Cells per cube edge, comma separated.
        #[arg(long, value_delimiter = ',', default_value = "14,20,27")]
        cells: Vec<usize>,
        /// Run one size in this process and print its row as JSON (used by
        /// the parent run).
        #[arg(long, hide = true)]
        single: bool,
        /// Measure explicit-dynamics throughput instead: this many steps on
        /// each cube, on 1 and on 2 threads.
        #[arg(long)]
        dynamics_steps: Option<usize>,
        /// With --dynamics-steps: also time LAMMPS (bpm/rotational) and YADE
        /// (CohFrictMat) on the same specimen, from generated inputs.
        #[arg(long)]
        peers: bool,
        /// Time `diagnose` on a 200-point dataset (every candidate fitted).
        #[arg(long)]
        diagnose: bool,
        /// Static solver with the volumetric law instead (`volumetric_bond`
        /// calibrated to E = 20 MPa, nu = 0.49 on BCC, 0.1 % tension,
        /// sliding grips).
        #[arg(long)]
        volumetric: bool,
    },
    /// Run the validation suite on a registered bond law (balance,
    /// objectivity, energy, tangent, patch test, two-particle dynamics,
    /// static vs explicit, peers). Exits 1 if any check fails.
    #[command(allow_negative_numbers = true)]
    ValidateLaw {
        /// Registered law name (see --list).
        name: Option<String>,
        /// List the registered laws.
        #[arg(long)]
        list: bool,
        /// Write the report as JSON here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Take the law's parameters from this experiment file's [law]
        /// section (its name must match NAME).
        #[arg(long)]
        experiment: Option<PathBuf>,
    },
    /// Run the experiment's gripped test (clamped) in rubberdem, LAMMPS
    /// (bpm/rotational) and YADE (CohFrictMat), measure all three with
    /// rubberdem's definitions and print the table. Exits 1 on disagreement.
    #[command(allow_negative_numbers = true)]
    Crosscheck {
        /// Experiment file; omitted = the embedded defaults.
        file: Option<PathBuf>,
        /// Relative tolerance on E and ν.
        #[arg(long, default_value_t = 0.01)]
        tolerance: f64,
        /// Time limit for each peer run [s].
        #[arg(long, default_value_t = 1800)]
        timeout_s: u64,
        /// Write the table as JSON here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Write the LAMMPS input and the YADE script of an experiment's gripped
    /// test (the committed ones: `rubberdem generate examples/paper_bcc.toml`).
    #[command(allow_negative_numbers = true)]
    Generate {
        /// Experiment file; omitted = the embedded defaults.
        file: Option<PathBuf>,
        /// Folder for the LAMMPS input.
        #[arg(long, default_value = "lammps_inputs")]
        lammps_dir: PathBuf,
        /// Folder for the YADE script.
        #[arg(long, default_value = "yade_scripts")]
        yade_dir: PathBuf,
    },
    /// Reproduce the paper's whole study (Figs. 2-11, Table 2) and write the
    /// code-verification report: index.html (self-contained), report.md,
    /// report.json and the SVG plots. Exits 1 if a verification check fails.
    #[command(allow_negative_numbers = true)]
    Report {
        /// Output folder.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Full size: R = 0.3 mm in every sweep, more points, more peer
        /// cases (about 10 minutes on 2 cores); default is the quick study.
        #[arg(long)]
        full: bool,
        /// Do not run LAMMPS or YADE even if installed.
        #[arg(long)]
        no_peers: bool,
        /// Time limit for each peer run [s].
        #[arg(long, default_value_t = 600)]
        timeout_s: u64,
        /// Worker threads (0 = all cores); results do not depend on it.
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Diagnose measured data (CSV: strain, stress_pa [, lateral_strain,
    /// strain_rate_per_s, test]): fit the paper's model, analyse what it
    /// misses, fit each bond-law extension and name the cause with the
    /// largest held-out gain (or none).
    #[command(allow_negative_numbers = true)]
    Diagnose {
        /// Measured data, CSV with a header row; `#` lines are comments.
        data: PathBuf,
        /// Experiment file for the packing and starting kn/ks (default: the
        /// paper's 10 mm BCC cube).
        #[arg(long)]
        experiment: Option<PathBuf>,
        /// Write the diagnosis as JSON here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write a readable summary with plots into this folder.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Elastic constants of the infinite (periodic) lattice.
    /// Calibrate a volumetric bond law to a target E and ν on the periodic
    /// cell (isotropic: the same ν along [100], [110] and [111]) and print
    /// the law's parameters, ready for an experiment file's [law] section.
    #[command(allow_negative_numbers = true)]
    Calibrate {
        /// Packing: sc, bcc, fcc or hcp.
        #[arg(long, default_value = "bcc")]
        packing: String,
        /// "energy" (volumetric_bond, hyperelastic) or "volume-factor"
        /// (volume_factor_bond, LAMMPS's bpm/spring volume/factor form).
        #[arg(long, default_value = "energy")]
        form: String,
        /// Target Young's modulus [Pa].
        #[arg(long, default_value_t = 20e6)]
        young_modulus_pa: f64,
        /// Target Poisson's ratio, in [0, 0.5).
        #[arg(long, default_value_t = 0.49)]
        poisson_ratio: f64,
        /// Particle radius [m] (the volume-factor form's a_v scales with R²).
        #[arg(long, default_value_t = 3e-4)]
        radius_m: f64,
        /// Write the calibration as JSON here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
    },
    #[command(allow_negative_numbers = true)]
    Periodic {
        /// Packing: sc, bcc, fcc or hcp.
        #[arg(long, default_value = "bcc")]
        packing: String,
        /// Normal-to-shear stiffness ratio kn/ks [-] (`inf`: ks = 0).
        #[arg(long, default_value_t = 4.5)]
        kn_over_ks: f64,
        /// Particle effective modulus E* [Pa].
        #[arg(long, default_value_t = 20e6)]
        estar_pa: f64,
        /// Particle radius before growth [m].
        #[arg(long, default_value_t = 3e-4)]
        radius_m: f64,
        /// Overlap by eq. 3, as a fraction in [0, 0.3).
        #[arg(long, default_value_t = 0.0)]
        overlap: f64,
        /// Conventional cells per edge of the periodic box, 1 to 8. The
        /// infinite lattice's stiffness under a homogeneous strain does not
        /// depend on it (translation symmetry); more cells only cost time
        /// (8 HCP cells: 2,048 particles, 3 s).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..=8))]
        cells: u16,
        /// Write the JSON result here (atomically).
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// The CLI's picture of the library's progress: an indicatif spinner on
/// standard error (drawn only on a terminal, and for explicit runs only
/// after the first second).
struct Spinner {
    bar: indicatif::ProgressBar,
    start: std::time::Instant,
    at_once: bool,
}

impl Spinner {
    fn new(template: &str, at_once: bool) -> Self {
        let bar = indicatif::ProgressBar::new_spinner()
            .with_style(indicatif::ProgressStyle::with_template(template).expect("valid template"));
        if at_once {
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
        } else {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        Spinner {
            bar,
            start: std::time::Instant::now(),
            at_once,
        }
    }
}

impl rubberdem::progress::Progress for Spinner {
    fn advance(&self, n: u64) {
        self.bar.inc(n);
    }
    fn status(&self, line: &str) {
        if !self.at_once && self.bar.is_hidden() && self.start.elapsed().as_secs_f64() > 1.0 {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        self.bar.set_message(line.to_string());
        self.bar.tick();
    }
    fn part_done(&self, part: &str, seconds: f64) {
        self.bar
            .suspend(|| eprintln!("report: {part} finished in {seconds:.1} s"));
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Declares the optional file output `path` of flag `field`.
fn plan_file(out: &mut Outputs, field: &str, path: Option<&PathBuf>) -> Result<()> {
    match path {
        Some(p) => out.file(field, p),
        None => Ok(()),
    }
}

/// Stages `value` as JSON at `path`, if given.
fn stage_json<T: serde::Serialize>(
    out: &mut Outputs,
    path: Option<&PathBuf>,
    value: &T,
) -> Result<()> {
    match path {
        Some(p) => out.stage_json(p, value),
        None => Ok(()),
    }
}

fn mpa(pa: f64) -> String {
    format!("{:.4} MPa", pa / 1e6)
}

fn execute(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Diagnose {
            data,
            experiment,
            json,
            report,
        } => {
            let mut out = Outputs::new();
            plan_file(&mut out, "--json", json.as_ref())?;
            if let Some(dir) = &report {
                out.dir("--report", dir)?;
            }
            let exp = match &experiment {
                Some(f) => Experiment::load(f)?,
                None => Experiment::default(),
            };
            let dataset = rubberdem::diagnose::data::Dataset::load(&data)?;
            let d = rubberdem::diagnose::diagnose(&dataset, &exp.specimen, &exp.law)?;
            io::check_finite(&d)?;
            println!("cause: {} (gain {:.3})", d.cause.name(), d.gain);
            println!("{}", d.summary);
            println!("ranking: {}", d.confidence);
            stage_json(&mut out, json.as_ref(), &d)?;
            if let Some(dir) = &report {
                for (name, text) in rubberdem::diagnose::report::files(&d) {
                    out.stage(&dir.join(name), text.as_bytes())?;
                }
            }
            out.commit()
        }
        Command::Report {
            out,
            full,
            no_peers,
            timeout_s,
            threads,
        } => {
            use rubberdem::report::{self, ReportOptions};
            let mut outputs = Outputs::new();
            outputs.dir("--out", &out)?;
            check_timeout("--timeout-s", timeout_s)?;
            if !no_peers {
                // The main job sets up what it needs on a fresh machine.
                if let Err(e) = rubberdem::peers::provision::provision(&mut |m| eprintln!("{m}")) {
                    eprintln!("the peers are not installed ({e}); the report runs without them");
                }
            }
            let opts = ReportOptions {
                fidelity: if full {
                    rubberdem::study::Fidelity::Full
                } else {
                    rubberdem::study::Fidelity::Quick
                },
                peers: !no_peers,
                peer_timeout: std::time::Duration::from_secs(timeout_s),
            };
            let bar = Spinner::new("{spinner} report: {pos} runs, {elapsed} {msg}", true);
            let r = rubberdem::solver::with_threads(threads, || report::build(&opts, &bar))?;
            drop(bar);
            for (name, text) in report::files(&r)? {
                outputs.stage(&out.join(name), text.as_bytes())?;
            }
            outputs.commit()?;
            let failed: Vec<_> = r.checks.iter().filter(|c| !c.passed).collect();
            println!(
                "report written to {}/index.html ({} checks, {} failed; {:.1} s)",
                out.display(),
                r.checks.len(),
                failed.len(),
                r.wall_time_s
            );
            for c in &failed {
                println!(
                    "  FAILED: {}: value {:.6e}, reference {:.6e}, tolerance {:.0e}",
                    c.name, c.value, c.reference, c.tolerance
                );
            }
            if failed.is_empty() {
                Ok(())
            } else {
                Err(Error::Solver(format!(
                    "{} verification checks failed",
                    failed.len()
                )))
            }
        }
        Command::Run {
            file,
            json,
            csv,
            threads,
            solver,
            vtk,
        } => {
            let mut exp = match &file {
                Some(f) => Experiment::load(f)?,
                None => Experiment::default(),
            };
            if let Some(t) = threads {
                exp.solver.threads = t;
            }
            let spinner = std::sync::Arc::new(Spinner::new("{spinner} {elapsed} {msg}", false));
            exp.solver.dynamics.progress =
                rubberdem::progress::ProgressHandle::new(spinner.clone());
            if let Some(m) = solver {
                exp.solver.method = match m.as_str() {
                    "static" => rubberdem::solver::SolverMethod::Static,
                    "explicit" => rubberdem::solver::SolverMethod::Explicit,
                    other => return Err(Error::invalid("--solver", other, "static or explicit")),
                };
            }
            let mut out = Outputs::new();
            let json_field = if json.is_some() {
                "--json"
            } else {
                "output.json"
            };
            let csv_field = if csv.is_some() { "--csv" } else { "output.csv" };
            let json = json.or(exp.output.json.clone().map(PathBuf::from));
            let csv = csv.or(exp.output.csv.clone().map(PathBuf::from));
            plan_file(&mut out, json_field, json.as_ref())?;
            plan_file(&mut out, csv_field, csv.as_ref())?;
            if let Some(dir) = &vtk {
                out.dir("--vtk", dir)?;
            }
            let mut frames: Vec<(f64, String, String)> = Vec::new();
            let s = if vtk.is_some() {
                summary::run_observed(&exp, &mut |v| {
                    let responses = v.system.bond_loads(v.state);
                    let name = format!("step_{:04}.vtp", v.point.step);
                    frames.push((
                        v.point.measurement.strain,
                        name,
                        rubberdem::io::vtk::polydata(v.system, v.state, &responses),
                    ));
                })?
            } else {
                summary::run(&exp)?
            };
            io::check_finite(&s)?;
            let sp = &exp.specimen;
            println!(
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
            );
            println!(
                "law: {}, E* = {}, kn/ks = {} -> kn = {:.4e} N/m, ks = {:.4e} N/m",
                exp.law.name,
                mpa(exp.law.estar_pa),
                exp.law.kn_over_ks,
                s.kn_n_per_m,
                s.ks_n_per_m
            );
            println!(
                "infinite lattice (periodic): E = {}, nu = {:.4} (y {:.4}, z {:.4})",
                mpa(s.periodic.young_modulus_pa),
                s.periodic.poisson_ratio,
                s.periodic.poisson_ratio_y,
                s.periodic.poisson_ratio_z
            );
            if let Some(c) = &s.closed_form {
                println!(
                    "closed form [100]:           E = {}, nu = {:.4}",
                    mpa(c.young_modulus_pa),
                    c.poisson_ratio
                );
            }
            let m = &s.measurements;
            println!(
                "finite specimen, {:?} grips, strain {:+.3} %: E = {}, nu (eq. 2) = {:.4} (y {:.4}, z {:.4})",
                exp.test.grips,
                100.0 * exp.test.strain,
                mpa(m.young_modulus_pa),
                m.poisson_ratio,
                m.poisson_ratio_y,
                m.poisson_ratio_z
            );
            println!(
                "  other conventions: E from grip force / D0^2 = {}, / occupied area = {}, E from sphere strain = {}, nu from sphere strain = {:.4}",
                mpa(m.young_modulus_grip_pa),
                mpa(m.young_modulus_grip_occupied_pa),
                mpa(m.young_modulus_sphere_strain_pa),
                0.5 * (m.poisson_ratio_sphere_y + m.poisson_ratio_sphere_z)
            );
            let last = s.specimen.path.last().expect("path");
            match (s.specimen.time_step_s, s.specimen.critical_time_step_s, s.specimen.explicit_steps) {
                (Some(dt), Some(dc), Some(n)) => println!(
                    "solver: explicit, dt = {dt:.4e} s (critical {dc:.4e} s), {n} steps, final unbalanced-force ratio {:.2e}; {:.3} s",
                    last.unbalanced_ratio, s.metadata.wall_time_s
                ),
                _ => println!(
                    "solver: {} Newton iterations, {} factorisations, final unbalanced-force ratio {:.2e}; {:.3} s",
                    s.specimen.newton_iterations, s.specimen.factorizations, last.unbalanced_ratio, s.metadata.wall_time_s
                ),
            }
            stage_json(&mut out, json.as_ref(), &s)?;
            if let Some(p) = &csv {
                out.stage(p, io::path_csv(&s.specimen.path).as_bytes())?;
            }
            if let Some(dir) = &vtk {
                for (_, name, text) in &frames {
                    out.stage(&dir.join(name), text.as_bytes())?;
                }
                // The "time" of each frame is its axial strain.
                let entries: Vec<(f64, String)> =
                    frames.iter().map(|(t, n, _)| (*t, n.clone())).collect();
                out.stage(
                    &dir.join("steps.pvd"),
                    io::vtk::collection(&entries).as_bytes(),
                )?;
            }
            out.commit()
        }
        Command::Bench {
            cells,
            single,
            dynamics_steps,
            peers,
            diagnose,
            volumetric,
        } => {
            if diagnose {
                let r = rubberdem::bench::run_diagnose()?;
                println!(
                    "diagnose: {} points, {} candidates fitted, {:.2} s, cause {} (gain {:.2})",
                    r.points, r.candidates_fitted, r.seconds, r.cause, r.gain
                );
                return Ok(());
            }
            if let (Some(steps), true) = (dynamics_steps, peers) {
                println!("| code | threads | bonds | ms/step | rubberdem (1 thread) speed-up | note |\n|---|---|---|---|---|---|");
                for n in cells {
                    for r in rubberdem::bench::run_peers(n, steps)? {
                        println!(
                            "| {} | {} | {} | {:.3} | {:.2} | {} |",
                            r.code, r.threads, r.bonds, r.ms_per_step, r.rubberdem_speedup, r.note
                        );
                    }
                }
                return Ok(());
            }
            if let Some(steps) = dynamics_steps {
                println!("| cells | particles | bonds | threads | steps | ms/step | bond updates/s | dt s |\n|---|---|---|---|---|---|---|---|");
                for n in cells {
                    for threads in [1, 2] {
                        let r = rubberdem::solver::with_threads(threads, || {
                            rubberdem::bench::run_dynamics(n, steps)
                        })?;
                        println!(
                            "| {} | {} | {} | {} | {} | {:.3} | {:.3e} | {:.3e} |",
                            r.cells,
                            r.particles,
                            r.bonds,
                            r.threads,
                            r.steps,
                            r.ms_per_step,
                            r.bond_updates_per_s,
                            r.time_step_s
                        );
                    }
                }
                return Ok(());
            }
            if single {
                for n in cells {
                    println!(
                        "{}",
                        serde_json::to_string(&rubberdem::bench::run_one(n, volumetric)?)
                            .expect("serialisable")
                    );
                }
                return Ok(());
            }
            let exe = std::env::current_exe().map_err(|source| Error::Io {
                path: "current executable".into(),
                source,
            })?;
            let mut rows = Vec::new();
            for n in cells {
                let out = std::process::Command::new(&exe)
                    .args(["bench", "--single", "--cells", &n.to_string()])
                    .args(volumetric.then_some("--volumetric"))
                    .output()
                    .map_err(|source| Error::Io {
                        path: exe.display().to_string(),
                        source,
                    })?;
                let text = String::from_utf8_lossy(&out.stdout);
                match serde_json::from_str::<rubberdem::bench::BenchRow>(text.trim()) {
                    Ok(row) => {
                        eprintln!(
                            "{} cells: {} particles in {:.3} s",
                            n, row.particles, row.total_s
                        );
                        rows.push(row)
                    }
                    Err(_) => eprintln!(
                        "{n} cells: failed: {}",
                        String::from_utf8_lossy(&out.stderr).trim()
                    ),
                }
            }
            print!("{}", rubberdem::bench::table(&rows));
            Ok(())
        }
        Command::Generate {
            file,
            lammps_dir,
            yade_dir,
        } => {
            let exp = match &file {
                Some(f) => Experiment::load(f)?,
                None => Experiment::default(),
            };
            let stem = file
                .as_ref()
                .and_then(|f| f.file_stem())
                .map_or("paper_bcc".to_string(), |s| {
                    s.to_string_lossy().into_owned()
                });
            let mut out = Outputs::new();
            out.dir("--lammps-dir", &lammps_dir)?;
            out.dir("--yade-dir", &yade_dir)?;
            let g = rubberdem::crosscheck::generate(&exp, &stem)?;
            let files: Vec<PathBuf> = g
                .lammps
                .iter()
                .map(|(name, text)| (lammps_dir.join(name), text))
                .chain(
                    g.yade
                        .iter()
                        .map(|(name, text)| (yade_dir.join(name), text)),
                )
                .map(|(path, text)| out.stage(&path, text.as_bytes()).map(|()| path))
                .collect::<Result<_>>()?;
            out.commit()?;
            for f in files {
                println!("wrote {}", f.display());
            }
            Ok(())
        }
        Command::Crosscheck {
            file,
            tolerance,
            timeout_s,
            json,
        } => {
            let exp = match &file {
                Some(f) => Experiment::load(f)?,
                None => Experiment::default(),
            };
            let mut out = Outputs::new();
            plan_file(&mut out, "--json", json.as_ref())?;
            rubberdem::error::check_range("--tolerance", tolerance, 1e-9, 1.0, "relative")?;
            check_timeout("--timeout-s", timeout_s)?;
            let table = rubberdem::crosscheck::run(
                &exp,
                tolerance,
                std::time::Duration::from_secs(timeout_s),
            )?;
            io::check_finite(&table)?;
            println!("| code | version | case | E MPa | nu | rel. diff E | rel. diff nu | final unbalanced | result |\n|---|---|---|---|---|---|---|---|---|");
            let f = |v: Option<f64>, k: f64, d: usize| {
                v.map_or("-".to_string(), |x| format!("{:.*}", d, x * k))
            };
            for r in &table.rows {
                println!(
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.code,
                    r.version,
                    r.case,
                    f(r.young_modulus_pa, 1e-6, 4),
                    f(r.poisson_ratio, 1.0, 4),
                    f(r.rel_diff_e, 100.0, 3) + " %",
                    f(r.rel_diff_nu, 100.0, 3) + " %",
                    r.unbalanced_ratio
                        .map_or("-".to_string(), |u| format!("{u:.1e}")),
                    if r.status == "ok" {
                        if r.passed {
                            "pass".to_string()
                        } else {
                            "FAIL".to_string()
                        }
                    } else {
                        r.status.clone()
                    }
                );
            }
            stage_json(&mut out, json.as_ref(), &table)?;
            out.commit()?;
            if !table.passed {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::ValidateLaw {
            name,
            list,
            json,
            experiment,
        } => {
            if list {
                for e in law::REGISTRY {
                    println!("{}\t{}", e.name, e.summary);
                }
                return Ok(());
            }
            let mut out = Outputs::new();
            plan_file(&mut out, "--json", json.as_ref())?;
            let name = name.ok_or_else(|| {
                Error::invalid(
                    "NAME",
                    "(none)",
                    "a registered law name (validate-law --list)",
                )
            })?;
            let lp = match &experiment {
                Some(f) => {
                    let exp = Experiment::load(f)?;
                    if exp.law.name != name {
                        return Err(Error::invalid(
                            "law.name",
                            &exp.law.name,
                            &format!("{name} (the NAME given)"),
                        ));
                    }
                    exp.law
                }
                None => LawParams {
                    name: name.clone(),
                    ..LawParams::default()
                },
            };
            let law = law::build(&lp)?;
            let report = rubberdem::validate::validate_law_observed(
                law.as_ref(),
                &rubberdem::validate::ValidateOptions::default(),
                &mut |c| {
                    println!(
                        "{:<28} {:<6} value {:>10}  tolerance {:>8.1e}  {}",
                        c.name,
                        if c.passed { "pass" } else { "FAIL" },
                        if c.value.is_finite() {
                            format!("{:.3e}", c.value)
                        } else {
                            "not finite".to_string()
                        },
                        c.tolerance,
                        c.note
                    )
                },
            );
            println!(
                "law {}: {}",
                report.law,
                if report.passed { "passed" } else { "FAILED" }
            );
            stage_json(&mut out, json.as_ref(), &report)?;
            out.commit()?;
            if !report.passed {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Calibrate {
            packing,
            form,
            young_modulus_pa,
            poisson_ratio,
            radius_m,
            json,
        } => {
            use rubberdem::study::incompressible::{calibrate_specimen, VolumetricForm};
            let mut out = Outputs::new();
            plan_file(&mut out, "--json", json.as_ref())?;
            let packing = Packing::parse(&packing)
                .ok_or_else(|| Error::invalid("--packing", &packing, "sc, bcc, fcc or hcp"))?;
            let form = match form.as_str() {
                "energy" => VolumetricForm::Energy,
                "volume-factor" => VolumetricForm::VolumeFactor,
                other => {
                    return Err(Error::invalid("--form", other, "energy or volume-factor"));
                }
            };
            let spec = SpecimenParams {
                packing,
                radius_m,
                ..SpecimenParams::default()
            };
            spec.validate_lattice()
                .and_then(|()| spec.check_si())
                .map_err(|e| e.with_field_alias(&[("specimen.radius_m", "--radius-m")]))?;
            rubberdem::error::check_range("--young-modulus-pa", young_modulus_pa, 1e3, 1e12, "Pa")?;
            let c = calibrate_specimen(&spec, form, young_modulus_pa, poisson_ratio)?;
            io::check_finite(&c)?;
            let d = &c.directional;
            println!(
                "[law]\nname = \"{}\"\nestar_pa = {:e}\nkn_over_ks = {}\n[law.parameters]",
                c.law.name, c.law.estar_pa, c.law.kn_over_ks
            );
            for (k, v) in &c.law.parameters {
                println!("{k} = {v:e}");
            }
            println!(
                "# {packing} periodic cell, R = {radius_m:e} m: E [100] {}, [110] {}, [111] {}; nu [100] {:.4}, [110] {:.4} / {:.4}, [111] {:.4}; Zener {:.6}, K/G {:.3}",
                mpa(d.along_100.young_modulus_pa),
                mpa(d.along_110.young_modulus_pa),
                mpa(d.along_111.young_modulus_pa),
                d.along_100.poisson_ratio_1,
                d.along_110.poisson_ratio_1,
                d.along_110.poisson_ratio_2,
                d.along_111.poisson_ratio_1,
                d.zener_ratio,
                d.bulk_over_shear
            );
            stage_json(&mut out, json.as_ref(), &c)?;
            out.commit()
        }
        Command::Periodic {
            packing,
            kn_over_ks,
            estar_pa,
            radius_m,
            overlap,
            cells,
            json,
        } => {
            let mut out = Outputs::new();
            plan_file(&mut out, "--json", json.as_ref())?;
            let packing = Packing::parse(&packing)
                .ok_or_else(|| Error::invalid("--packing", &packing, "sc, bcc, fcc or hcp"))?;
            let sp = SpecimenParams {
                packing,
                radius_m,
                overlap,
                ..SpecimenParams::default()
            };
            let lp = LawParams {
                estar_pa,
                kn_over_ks,
                ..LawParams::default()
            };
            let law = law::build(&lp).map_err(|e| {
                e.with_field_alias(&[
                    ("law.estar_pa", "--estar-pa"),
                    ("law.kn_over_ks", "--kn-over-ks"),
                ])
            })?;
            sp.validate_lattice()
                .and_then(|()| sp.check_si())
                .map_err(|e| {
                    e.with_field_alias(&[
                        ("specimen.radius_m", "--radius-m"),
                        ("specimen.overlap", "--overlap"),
                    ])
                })?;
            let r = periodic::run(&sp, law.as_ref(), cells as usize)?;
            io::check_finite(&r)?;
            println!(
                "{packing} periodic cell ({} particles, {} bonds, coordination {:.3}): E = {}, nu = {:.4} (y {:.4}, z {:.4})",
                r.particles,
                r.bonds,
                r.coordination,
                mpa(r.young_modulus_pa),
                r.poisson_ratio,
                r.poisson_ratio_y,
                r.poisson_ratio_z
            );
            #[derive(serde::Serialize)]
            struct Out<'a> {
                #[serde(flatten)]
                result: &'a periodic::PeriodicResult,
                specimen: SpecimenParams,
                law: LawParams,
            }
            stage_json(
                &mut out,
                json.as_ref(),
                &Out {
                    result: &r,
                    specimen: sp,
                    law: lp,
                },
            )?;
            out.commit()
        }
    }
}

/// A peer time limit: 1 s to one day.
fn check_timeout(field: &str, seconds: u64) -> Result<()> {
    if (1..=86_400).contains(&seconds) {
        Ok(())
    } else {
        Err(Error::invalid(field, seconds, "1 to 86400 [s]"))
    }
}

fn main() {
    // An interrupt removes every staged output before the process ends:
    // nothing half-written, no temporary file left behind.
    let _ = ctrlc::set_handler(|| {
        io::outputs::remove_pending();
        eprintln!("interrupted: no output written");
        std::process::exit(130);
    });
    let cli = Cli::parse();
    if let Err(e) = execute(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}
