//! The commands, one file each: a clap `Args` struct and an `execute`
//! that plans the outputs, calls the library and prints. Helpers they
//! share live here.

pub mod bench;
pub mod calibrate;
pub mod crosscheck;
pub mod diagnose;
pub mod generate;
pub mod periodic;
pub mod report;
pub mod run;
pub mod validate_law;

pub use rubberdem::io::{self, Experiment, Outputs};
pub use rubberdem::law::{self, LawParams};
pub use rubberdem::specimen::{Packing, SpecimenParams};
pub use rubberdem::{summary, Error, Result};
pub use std::path::PathBuf;

/// The CLI's picture of the library's progress: an indicatif spinner on
/// standard error (drawn only on a terminal, and for explicit runs only
/// after the first second).
pub struct Spinner {
    bar: indicatif::ProgressBar,
    start: std::time::Instant,
    at_once: bool,
}

impl Spinner {
    pub fn new(template: &str, at_once: bool) -> Self {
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

impl Spinner {
    /// Clears the spinner (before the results are printed).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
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
pub fn plan_file(out: &mut Outputs, field: &str, path: Option<&PathBuf>) -> Result<()> {
    match path {
        Some(p) => out.file(field, p),
        None => Ok(()),
    }
}

/// Declares the optional input `path` (what it is: "experiment", "data")
/// so that no output may replace it.
pub fn plan_input(out: &mut Outputs, what: &str, path: Option<&PathBuf>) -> Result<()> {
    match path {
        Some(p) => out.input(what, p),
        None => Ok(()),
    }
}

/// Stages `value` as JSON at `path`, if given.
pub fn stage_json<T: serde::Serialize>(
    out: &mut Outputs,
    path: Option<&PathBuf>,
    value: &T,
) -> Result<()> {
    match path {
        Some(p) => out.stage_json(p, value),
        None => Ok(()),
    }
}

pub fn mpa(pa: f64) -> String {
    format!("{:.4} MPa", pa / 1e6)
}

/// A `--threads` value: 0 (all cores) to `solver::max_threads()`.
pub fn check_threads(threads: usize) -> Result<()> {
    let most = rubberdem::solver::max_threads();
    if threads <= most {
        Ok(())
    } else {
        Err(Error::invalid(
            "--threads",
            threads,
            &format!("0 (all cores) to {most} (4 per core of this machine, at least 8)"),
        ))
    }
}

/// A peer time limit: 1 s to one day.
pub fn check_timeout(field: &str, seconds: u64) -> Result<()> {
    if (1..=86_400).contains(&seconds) {
        Ok(())
    } else {
        Err(Error::invalid(field, seconds, "1 to 86400 [s]"))
    }
}
