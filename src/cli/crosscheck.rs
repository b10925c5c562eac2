//! `rubberdem crosscheck`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Experiment file; omitted = the embedded defaults.
    pub file: Option<PathBuf>,
    /// Relative tolerance on E and ν, 1e-9 to 1.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Time limit for each peer run [s], 1 to 86400.
    #[arg(long, default_value_t = 1800)]
    pub timeout_s: u64,
    /// Write the table as JSON here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        file,
        tolerance,
        timeout_s,
        json,
    } = args;

    let exp = match &file {
        Some(f) => Experiment::load(f)?,
        None => Experiment::default(),
    };
    let mut out = Outputs::new();
    plan_input(&mut out, "experiment", file.as_ref())?;
    plan_file(&mut out, "--json", json.as_ref())?;
    rubberdem::error::check_range("--tolerance", tolerance, 1e-9, 1.0, "relative")?;
    check_timeout("--timeout-s", timeout_s)?;
    rubberdem::peers::check_overrides()?;
    let table =
        rubberdem::crosscheck::run(&exp, tolerance, std::time::Duration::from_secs(timeout_s))?;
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
