//! The established codes rubberdem is checked against: finding their
//! binaries, writing their inputs from a rubberdem specimen, running them
//! with a time limit. (The full crosscheck of E and ν is the crosscheck
//! issue; this module starts with what the benchmark needs.)

pub mod engine;
pub mod lammps;
pub mod provision;
pub mod yade;

use crate::error::{Error, Result};
use crate::law::PeerModel;
use crate::physics::LatticeBond;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A peer binary and the environment it needs.
#[derive(Debug, Clone)]
pub struct Peer {
    pub name: &'static str,
    pub program: PathBuf,
    /// Arguments before the run's own (e.g. `-n 2 lmp` after mpiexec).
    pub prefix: Vec<String>,
    pub env: Vec<(String, String)>,
}

fn which(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| Path::new(d).join(name))
        .find(|p| p.is_file())
}

/// The environment variables that name a peer's binary in place of the
/// installed one.
pub const OVERRIDES: [&str; 5] = [
    "RUBBERDEM_LMP_BPM",
    "RUBBERDEM_LMP",
    "RUBBERDEM_YADE",
    "RUBBERDEM_MPIEXEC",
    "RUBBERDEM_CHROMIUM",
];

/// Refuses an override in [`OVERRIDES`] that names no executable file,
/// naming the variable (an input of the run, exit 2), rather than letting
/// the run fail later with the operating system's "Permission denied".
pub fn check_overrides() -> Result<()> {
    for name in OVERRIDES {
        let Some(value) = std::env::var_os(name) else {
            continue;
        };
        // A bare name is looked up on PATH, as the run would.
        let given = PathBuf::from(&value);
        let path = match value.to_str() {
            Some(name) if !name.contains('/') => which(name).unwrap_or(given),
            _ => given,
        };
        let problem = match std::fs::metadata(&path) {
            Err(_) => Some("it does not exist"),
            Ok(m) if m.is_dir() => Some("it is a folder"),
            Ok(m) => {
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    (m.permissions().mode() & 0o111 == 0).then_some("it is not executable")
                }
                #[cfg(not(unix))]
                {
                    let _ = m;
                    None
                }
            }
        };
        if let Some(problem) = problem {
            return Err(Error::invalid(
                &format!("environment variable {name}"),
                path.display(),
                &format!("the path of an executable file ({problem}), or unset to use the installed code"),
            ));
        }
    }
    Ok(())
}

/// LAMMPS with the BPM package: `RUBBERDEM_LMP_BPM`, else the `lmp` of the
/// virtual environment `.ci/run` makes (`RUBBERDEM_VENV` or
/// ~/.cache/rubberdem-venv), which needs `LD_LIBRARY_PATH=<venv>/lib`.
pub fn lammps_bpm() -> Option<Peer> {
    if let Some(p) = std::env::var_os("RUBBERDEM_LMP_BPM") {
        return Some(Peer {
            name: "LAMMPS (BPM)",
            program: PathBuf::from(p),
            prefix: Vec::new(),
            env: Vec::new(),
        });
    }
    let venv = std::env::var_os("RUBBERDEM_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/rubberdem-venv"))
        })?;
    let lmp = venv.join("bin/lmp");
    lmp.is_file().then(|| Peer {
        name: "LAMMPS (BPM)",
        program: lmp,
        prefix: Vec::new(),
        env: vec![(
            "LD_LIBRARY_PATH".into(),
            venv.join("lib").display().to_string(),
        )],
    })
}

/// The LAMMPS that runs `model` on `ranks` MPI processes: serial for one
/// rank; else `launcher` (e.g. `srun`, with its own arguments), or
/// `RUBBERDEM_MPIEXEC`, or the `mpiexec` beside the BPM wheel's `lmp` (its
/// MPICH), followed by `-n ranks` and the LAMMPS binary.
pub fn lammps_launched(
    model: PeerModel,
    ranks: usize,
    launcher: Option<&[String]>,
) -> Result<Peer> {
    check_overrides()?;
    let serial = installed(model).ok_or_else(|| {
        Error::Solver(format!(
            "{} is not installed: {}",
            model.label(),
            install_hint(model)
        ))
    })?;
    // One rank runs lmp itself, unless a launcher is asked for (`srun -n 1`
    // on a cluster's compute node).
    if ranks <= 1 && launcher.is_none() {
        return Ok(serial);
    }
    let (program, mut prefix) = match launcher {
        Some([program, args @ ..]) => (PathBuf::from(program), args.to_vec()),
        _ => {
            let mpiexec = std::env::var_os("RUBBERDEM_MPIEXEC")
                .map(PathBuf::from)
                .or_else(|| {
                    serial
                        .program
                        .parent()
                        .map(|d| d.join("mpiexec"))
                        .filter(|p| p.is_file())
                })
                .ok_or_else(|| {
                    Error::invalid(
                        "--launcher",
                        "none found",
                        "an MPI launcher (e.g. \"srun\" or \"mpiexec\"): no mpiexec beside the LAMMPS binary and RUBBERDEM_MPIEXEC unset",
                    )
                })?;
            (mpiexec, Vec::new())
        }
    };
    prefix.extend(["-n".to_string(), ranks.to_string()]);
    prefix.extend(serial.prefix);
    prefix.push(serial.program.display().to_string());
    Ok(Peer {
        name: "LAMMPS (MPI)",
        program,
        prefix,
        env: serial.env,
    })
}

/// LAMMPS without the BPM package (central bonds only): `RUBBERDEM_LMP`,
/// else Debian's `lmp` on PATH (29Sep2021).
pub fn lammps_central() -> Option<Peer> {
    std::env::var_os("RUBBERDEM_LMP")
        .map(PathBuf::from)
        .or_else(|| which("lmp"))
        .map(|program| Peer {
            name: "LAMMPS (central)",
            program,
            prefix: Vec::new(),
            env: Vec::new(),
        })
}

/// YADE: `RUBBERDEM_YADE`, else `yade` on PATH.
pub fn yade() -> Option<Peer> {
    std::env::var_os("RUBBERDEM_YADE")
        .map(PathBuf::from)
        .or_else(|| which("yade"))
        .map(|program| Peer {
            name: "YADE",
            program,
            prefix: Vec::new(),
            env: Vec::new(),
        })
}

/// Headless Chromium, which checks the report as a reader's browser shows
/// it: `RUBBERDEM_CHROMIUM`, else `chromium` on PATH. Not a peer, but
/// provisioned with them (Debian's `chromium`).
pub fn chromium() -> Option<PathBuf> {
    std::env::var_os("RUBBERDEM_CHROMIUM")
        .map(PathBuf::from)
        .or_else(|| which("chromium"))
}

/// The installed code that runs `model`, if any.
pub fn installed(model: PeerModel) -> Option<Peer> {
    match model {
        PeerModel::LammpsBpmRotational | PeerModel::LammpsBpmSpringVolume => lammps_bpm(),
        PeerModel::LammpsHarmonic => lammps_central(),
        PeerModel::YadeCohFrictMat => yade(),
    }
}

/// How to install the code that runs `model` (a report's "not installed:
/// …" row says it).
pub fn install_hint(model: PeerModel) -> &'static str {
    match model {
        PeerModel::LammpsBpmRotational | PeerModel::LammpsBpmSpringVolume => LAMMPS_BPM_INSTALL,
        PeerModel::LammpsHarmonic => "apt-get install -y lammps",
        PeerModel::YadeCohFrictMat => "apt-get install -y yade",
    }
}

/// Installing the LAMMPS with BPM the tests use.
pub const LAMMPS_BPM_INSTALL: &str = "python3 -m venv ~/.cache/rubberdem-venv && ~/.cache/rubberdem-venv/bin/pip install lammps==2025.7.22.4.0 mpich (or run `cargo test --release --features crosscheck`, which installs it)";

/// Runs `peer` with `args` in `dir`, killing it after `timeout`. Returns its
/// standard output; a failure carries the tail of its output.
pub fn run(peer: &Peer, args: &[&str], dir: &Path, timeout: Duration) -> Result<String> {
    let mut cmd = Command::new(&peer.program);
    cmd.args(&peer.prefix)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null());
    for (k, v) in &peer.env {
        cmd.env(k, v);
    }
    let out_path = dir.join("peer.stdout");
    let err_path = dir.join("peer.stderr");
    let io = |path: &Path, source| Error::Io {
        path: path.display().to_string(),
        source,
    };
    cmd.stdout(std::fs::File::create(&out_path).map_err(|e| io(&out_path, e))?);
    cmd.stderr(std::fs::File::create(&err_path).map_err(|e| io(&err_path, e))?);
    let mut child = cmd.spawn().map_err(|e| io(&peer.program, e))?;
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(|e| io(&peer.program, e))? {
            break s;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            return Err(Error::Solver(format!(
                "{} timed out after {:?}",
                peer.name, timeout
            )));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let stdout = std::fs::read_to_string(&out_path).unwrap_or_default();
    if !status.success() {
        let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
        let tail: String = format!("{stdout}{stderr}")
            .lines()
            .rev()
            .take(15)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n");
        return Err(Error::Solver(format!(
            "{} failed ({status}):\n{tail}",
            peer.name
        )));
    }
    Ok(stdout)
}

/// Runs the equivalent `model` of `law` on `specimen` for a few steps and
/// compares what the peer built with ours: the bond count (LAMMPS
/// bpm/rotational, YADE) and the realised kn, ks of a bond (YADE). None if
/// the peer is not installed or the model has no such check (harmonic and
/// bpm/spring are compared through E and ν only); Ok((largest relative
/// difference, note)) otherwise.
pub fn check_equivalent(
    model: PeerModel,
    specimen: &crate::specimen::Specimen,
    law: &dyn crate::law::BondLaw,
) -> Option<Result<(f64, String)>> {
    let timeout = Duration::from_secs(300);
    let LatticeBond { kn, ks, .. } = LatticeBond::of(law, &specimen.params);
    let bonds = specimen.bonds.len() as f64;
    match model {
        PeerModel::LammpsBpmRotational => {
            let peer = lammps_bpm()?;
            let input = lammps::bpm_timing_input(specimen, law, 10, 1e-7, "specimen.data");
            Some(
                run_lammps(&peer, &input, "in.check", timeout).and_then(|(out, _)| {
                    let b = lammps::bonds_added(&out)
                        .ok_or_else(|| Error::Solver("LAMMPS log has no bond count".into()))?
                        as f64;
                    Ok((
                        (b - bonds).abs() / bonds,
                        format!("LAMMPS bpm/rotational built {b} bonds, rubberdem {bonds}"),
                    ))
                }),
            )
        }
        PeerModel::YadeCohFrictMat => {
            let peer = yade()?;
            let script = yade::timing_script(specimen, law, 10, 1e-7);
            Some(run_files(&peer, &[("check.py", script.as_str())], &["-n", "-x", "-j1", "check.py"], timeout).and_then(|(out, _)| {
                let t = yade::parse_timing(&out).ok_or_else(|| Error::Solver("YADE output has no bond line".into()))?;
                let (b, ykn, yks) = (t.bonds as f64, t.kn_n_per_m, t.ks_n_per_m);
                let d = ((b - bonds).abs() / bonds).max((ykn - kn).abs() / kn).max((yks - ks).abs() / ks);
                Ok((d, format!("YADE CohFrictMat built {b} bonds (rubberdem {bonds}), kn {ykn:.12e} (ours {kn:.12e}), ks {yks:.12e} (ours {ks:.12e})")))
            }))
        }
        PeerModel::LammpsHarmonic | PeerModel::LammpsBpmSpringVolume => None,
    }
}

/// The file every generated peer input writes in its working folder:
/// one CSV, one format, for the gripped test (one row per output step: the
/// load path) and the periodic cell (one row per strain state).
pub const RESULT_FILE: &str = "rubberdem_result.csv";

/// Its header. `kind` is `gripped` or `periodic`; unused fields are `nan`
/// (`state` `-`). Stresses tension positive \[Pa\]; grip forces are the
/// bonds' x-force on each grip \[N\]; `max_free_force_n` is the largest force
/// on a particle that is free to move: the final unbalanced force.
pub const RESULT_HEADER: &str =
    "kind,step,state,strain,sxx_pa,syy_pa,szz_pa,sxy_pa,grip_left_n,grip_right_n,max_free_force_n";

/// One row of [`RESULT_FILE`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    pub kind: String,
    pub step: f64,
    pub state: String,
    pub strain: f64,
    pub stress_pa: [f64; 4],
    pub grip_n: (f64, f64),
    pub max_free_force_n: f64,
}

/// The rows of a peer's result file (rows that do not parse are skipped;
/// the caller checks that what it needs is there).
pub fn parse_result(text: &str) -> Vec<ResultRow> {
    text.lines()
        .filter(|l| !l.starts_with("kind,") && !l.trim().is_empty())
        .filter_map(|l| {
            let w: Vec<&str> = l.split(',').map(str::trim).collect();
            if w.len() != 11 {
                return None;
            }
            let v: Vec<f64> = w
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != 0 && *k != 2)
                .map(|(_, x)| x.parse::<f64>().ok())
                .collect::<Option<_>>()?;
            Some(ResultRow {
                kind: w[0].to_string(),
                step: v[0],
                state: w[2].to_string(),
                strain: v[1],
                stress_pa: [v[2], v[3], v[4], v[5]],
                grip_n: (v[6], v[7]),
                max_free_force_n: v[8],
            })
        })
        .collect()
}

/// The result file a peer left in `dir` (empty if none).
pub fn read_result(dir: &Path) -> Vec<ResultRow> {
    std::fs::read_to_string(dir.join(RESULT_FILE))
        .map(|t| parse_result(&t))
        .unwrap_or_default()
}

/// Writes `files` (name, text) in a fresh temporary folder and runs `peer`
/// there (`args` name the files), with the time limit: the peer's output
/// and the folder (for the files it wrote, removed when dropped).
pub fn run_files(
    peer: &Peer,
    files: &[(&str, &str)],
    args: &[&str],
    timeout: Duration,
) -> Result<(String, tempfile::TempDir)> {
    let dir = tempfile::tempdir().map_err(|source| Error::Io {
        path: "temporary folder".into(),
        source,
    })?;
    for (file, text) in files {
        std::fs::write(dir.path().join(file), text).map_err(|source| Error::Io {
            path: file.to_string(),
            source,
        })?;
    }
    let out = run(peer, args, dir.path(), timeout)?;
    Ok((out, dir))
}

/// Runs a generated LAMMPS input (its script as `script_file`, beside its
/// data file) with `peer`, as [`run_files`].
pub fn run_lammps(
    peer: &Peer,
    input: &lammps::Input,
    script_file: &str,
    timeout: Duration,
) -> Result<(String, tempfile::TempDir)> {
    run_files(
        peer,
        &[
            (script_file, input.script.as_str()),
            (input.data_file.as_str(), input.data.as_str()),
        ],
        &["-in", script_file, "-log", "none"],
        timeout,
    )
}
