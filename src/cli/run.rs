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
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        file,
        json,
        csv,
        threads,
        solver,
        vtk,
    } = args;

    let mut exp = match &file {
        Some(f) => Experiment::load(f)?,
        None => Experiment::default(),
    };
    if let Some(t) = threads {
        exp.solver.threads = t;
    }
    let spinner = std::sync::Arc::new(Spinner::new("{spinner} {elapsed} {msg}", false));
    exp.solver.dynamics.progress = rubberdem::progress::ProgressHandle::new(spinner.clone());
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
    spinner.finish();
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
        let entries: Vec<(f64, String)> = frames.iter().map(|(t, n, _)| (*t, n.clone())).collect();
        out.stage(
            &dir.join("steps.pvd"),
            io::vtk::collection(&entries).as_bytes(),
        )?;
    }
    out.commit()
}
