//! `rubberdem generate`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Experiment file; omitted = the embedded defaults.
    pub file: Option<PathBuf>,
    /// Folder for the LAMMPS input.
    #[arg(long, default_value = "lammps_inputs")]
    pub lammps_dir: PathBuf,
    /// Folder for the YADE script.
    #[arg(long, default_value = "yade_scripts")]
    pub yade_dir: PathBuf,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        file,
        lammps_dir,
        yade_dir,
    } = args;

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
    plan_input(&mut out, "experiment", file.as_ref())?;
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
