//! `rubberdem report`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Full size: R = 0.3 mm in every sweep, more points, more peer
    /// cases (about 10 minutes on 2 cores); default is the quick study.
    #[arg(long)]
    pub full: bool,
    /// Do not run LAMMPS or YADE even if installed.
    #[arg(long)]
    pub no_peers: bool,
    /// Time limit for each peer run [s], 1 to 86400.
    #[arg(long, default_value_t = 600)]
    pub timeout_s: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        out,
        full,
        no_peers,
        timeout_s,
        threads,
    } = args;

    use rubberdem::report::{self, ReportOptions};
    let mut outputs = Outputs::new();
    outputs.dir("--out", &out)?;
    check_timeout("--timeout-s", timeout_s)?;
    check_threads(threads)?;
    if !no_peers {
        rubberdem::peers::check_overrides()?;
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
            "  FAILED: {}: value {:.6e}, reference {}, deviation {:.2e}, tolerance {:.0e}",
            c.name,
            c.value,
            c.reference.map_or("-".to_string(), |r| format!("{r:.6e}")),
            c.deviation,
            c.tolerance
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
