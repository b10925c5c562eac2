//! `rubberdem run`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Experiment file; omitted = the embedded defaults (the paper's test).
    pub file: Option<PathBuf>,
    /// Write the JSON summary here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the load path as CSV here (all outputs or none).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Solver: static (Newton, default) or explicit (damped dynamics).
    #[arg(long)]
    pub solver: Option<String>,
    /// Write a VTK time series (one .vtp per load step and steps.pvd)
    /// into this folder, for ParaView.
    #[arg(long)]
    pub vtk: Option<PathBuf>,
    /// Who runs the gripped test: rubberdem (default) or lammps (the
    /// generated LAMMPS input, measured by rubberdem).
    #[arg(long, default_value = "rubberdem")]
    pub engine: String,
    /// MPI ranks of the LAMMPS engine, 1 to 100000.
    #[arg(long, default_value_t = 1)]
    pub ranks: usize,
    /// MPI launcher of the LAMMPS engine with its own arguments, e.g.
    /// "srun" or "mpiexec -f hosts" (`-n RANKS lmp` follow); default the
    /// mpiexec beside the BPM wheel's lmp.
    #[arg(long)]
    pub launcher: Option<String>,
    /// Time limit of the LAMMPS engine's run [s], 1 to 86400 (default
    /// 3600); a run past it is stopped and nothing is written.
    #[arg(long)]
    pub timeout_s: Option<u64>,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        file,
        json,
        csv,
        threads,
        solver,
        vtk,
        engine,
        ranks,
        launcher,
        timeout_s,
    } = args;

    let mut exp = match &file {
        Some(f) => Experiment::load(f)?,
        None => Experiment::default(),
    };
    if let Some(t) = threads {
        check_threads(t)?;
        exp.solver.threads = t;
    }
    let spinner = std::sync::Arc::new(Spinner::new("{spinner} {elapsed} {msg}", false));
    exp.solver.dynamics.progress = rubberdem::progress::ProgressHandle::new(spinner.clone());
    if let Some(m) = &solver {
        exp.solver.method = match m.as_str() {
            "static" => rubberdem::solver::SolverMethod::Static,
            "explicit" => rubberdem::solver::SolverMethod::Explicit,
            other => return Err(Error::invalid("--solver", other, "static or explicit")),
        };
    }
    let lammps = match engine.as_str() {
        "rubberdem" => {
            if ranks != 1 || launcher.is_some() || timeout_s.is_some() {
                return Err(Error::invalid(
                    "--ranks/--launcher/--timeout-s",
                    "given",
                    "only with --engine lammps (rubberdem runs on threads: --threads)",
                ));
            }
            None
        }
        "lammps" => {
            if !(1..=100_000).contains(&ranks) {
                return Err(Error::invalid("--ranks", ranks, "1 to 100000"));
            }
            if let Some(m) = &solver {
                return Err(Error::invalid(
                    "--solver",
                    m,
                    "none with --engine lammps (LAMMPS runs its own damped dynamics)",
                ));
            }
            if exp.solver.method != rubberdem::solver::SolverMethod::Static {
                return Err(Error::invalid(
                    "solver.method",
                    "explicit",
                    "static (the default) with --engine lammps: LAMMPS runs its own damped dynamics",
                ));
            }
            if vtk.is_some() {
                return Err(Error::invalid(
                    "--vtk",
                    "given",
                    "none with --engine lammps (only the measured particles come back)",
                ));
            }
            let launcher = match launcher.as_deref().map(str::split_whitespace) {
                Some(words) => {
                    let words: Vec<String> = words.map(String::from).collect();
                    if words.is_empty() {
                        return Err(Error::invalid("--launcher", "\"\"", "a command, e.g. srun"));
                    }
                    Some(words)
                }
                None => None,
            };
            let timeout_s = timeout_s.unwrap_or(3600);
            check_timeout("--timeout-s", timeout_s)?;
            Some(rubberdem::peers::engine::LammpsEngine {
                ranks,
                launcher,
                timeout: std::time::Duration::from_secs(timeout_s),
                ..Default::default()
            })
        }
        other => return Err(Error::invalid("--engine", other, "rubberdem or lammps")),
    };
    let mut out = Outputs::new();
    plan_input(&mut out, "experiment", file.as_ref())?;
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
        summary::run_on(&exp, lammps.as_ref(), &mut |_| {})?
    };
    spinner.finish();
    io::check_finite(&s)?;
    print!("{s}");
    stage_json(&mut out, json.as_ref(), &s)?;
    if let Some(p) = &csv {
        out.stage(p, io::path_csv(&s.specimen.path).as_bytes())?;
    }
    if let Some(dir) = &vtk {
        for (_, name, text) in &frames {
            out.stage(&dir.join(name), text.as_bytes())?;
        }
        // The "time" of each frame is its axial strain.
        let entries: Vec<(f64, String)> = frames.iter().map(|(t, n, _)| (*t, n.clone())).collect();
        out.stage(
            &dir.join("steps.pvd"),
            io::vtk::collection(&entries).as_bytes(),
        )?;
    }
    out.commit()
}
