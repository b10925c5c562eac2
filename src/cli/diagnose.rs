//! `rubberdem diagnose`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Measured data, CSV with a header row; `#` lines are comments.
    pub data: PathBuf,
    /// Experiment file for the packing and starting kn/ks (default: the
    /// paper's 10 mm BCC cube).
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Write the diagnosis as JSON here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a readable summary with plots into this folder.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// The file's own headers mapped to the columns diagnose reads, with
    /// their units: `known=header,…`, e.g. "strain [%]=Dehnung,stress
    /// [MPa]=Spannung" (headers matched without regard to case).
    #[arg(long)]
    pub columns: Option<String>,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        data,
        experiment,
        json,
        report,
        columns,
    } = args;

    let mut out = Outputs::new();
    plan_input(&mut out, "data", Some(&data))?;
    plan_input(&mut out, "experiment", experiment.as_ref())?;
    plan_file(&mut out, "--json", json.as_ref())?;
    if let Some(dir) = &report {
        out.dir("--report", dir)?;
    }
    let exp = match &experiment {
        Some(f) => Experiment::load(f)?,
        None => Experiment::default(),
    };
    use rubberdem::diagnose::data::{Columns, Dataset};
    let columns = match &columns {
        Some(text) => Columns::parse("--columns", text)?,
        None => Columns::default(),
    };
    let (dataset, notes) = Dataset::load(&data, &columns)?;
    for n in &notes {
        println!("data: {n}");
    }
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
