//! Installing the peers where they are missing, so that the README's two
//! commands work on a fresh Debian machine: Debian's `lammps` and `yade`
//! (apt-get, as root), and LAMMPS 22Jul2025 with the BPM package (the PyPI
//! wheel, in a virtual environment). Idempotent and safe to call from
//! several processes at once (a lock file serialises them); what each
//! installer printed goes to a log file that a failure names.

use super::{lammps_bpm, lammps_central, yade};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The wheel that carries LAMMPS's BPM package, and its MPI.
pub const LAMMPS_WHEEL: [&str; 2] = ["lammps==2025.7.22.4.0", "mpich"];

/// The virtual environment of the wheel: `RUBBERDEM_VENV`, else
/// ~/.cache/rubberdem-venv (where [`lammps_bpm`] looks).
pub fn venv_dir() -> PathBuf {
    std::env::var_os("RUBBERDEM_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let home = std::env::var_os("HOME").unwrap_or_else(|| "/root".into());
            Path::new(&home).join(".cache/rubberdem-venv")
        })
}

/// What is installed after [`provision`], one line per peer.
#[derive(Debug, Clone, Default)]
pub struct Provisioned {
    pub lines: Vec<String>,
}

fn run_logged(cmd: &mut Command, log: &Path, what: &str) -> Result<()> {
    let io = |source| Error::Io {
        path: log.display().to_string(),
        source,
    };
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .map_err(io)?;
    let status = cmd
        .stdin(Stdio::null())
        .stdout(file.try_clone().map_err(io)?)
        .stderr(file)
        .status()
        .map_err(|source| Error::Io {
            path: what.to_string(),
            source,
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(Error::Solver(format!(
            "installing the peers failed at `{what}` ({status}); its output is in {}",
            log.display()
        )))
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
}

/// Installs every missing peer: apt-get `lammps yade` and `chromium` (the
/// report's browser check; as root, where apt-get exists), then the LAMMPS
/// wheel in [`venv_dir`]. `say` hears what
/// is being installed (it takes minutes). Peers given by environment
/// variables (`RUBBERDEM_LMP_BPM`, `RUBBERDEM_LMP`, `RUBBERDEM_YADE`) are
/// never installed over.
pub fn provision(say: &mut dyn FnMut(&str)) -> Result<Provisioned> {
    let cache = venv_dir()
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(std::env::temp_dir);
    std::fs::create_dir_all(&cache).map_err(|source| Error::Io {
        path: cache.display().to_string(),
        source,
    })?;
    let lock_path = cache.join("rubberdem-provision.lock");
    let lock = std::fs::File::create(&lock_path).map_err(|source| Error::Io {
        path: lock_path.display().to_string(),
        source,
    })?;
    // Another process may be installing: wait for it, then look again.
    lock.lock().map_err(|source| Error::Io {
        path: lock_path.display().to_string(),
        source,
    })?;
    let log = cache.join("rubberdem-provision.log");
    // Each part is tried even if the other fails; the failures are
    // reported together at the end.
    let mut failures: Vec<String> = Vec::new();
    if (lammps_central().is_none() || yade().is_none() || super::chromium().is_none())
        && on_path("apt-get")
    {
        if is_root() {
            say("installing Debian's lammps, yade and chromium (apt-get; a few minutes, once)");
            let apt = run_logged(
                Command::new("apt-get").args(["update", "-qq"]),
                &log,
                "apt-get update",
            )
            .and_then(|()| {
                run_logged(
                    Command::new("apt-get")
                        .args(["install", "-y", "-qq", "lammps", "yade", "chromium"])
                        .env("DEBIAN_FRONTEND", "noninteractive"),
                    &log,
                    "apt-get install -y lammps yade chromium",
                )
            });
            if let Err(e) = apt {
                failures.push(e.to_string());
            }
        } else {
            failures.push(
                "LAMMPS (Debian), YADE or Chromium is missing and installing them needs root: apt-get install -y lammps yade chromium".into(),
            );
        }
    }
    if lammps_bpm().is_none() {
        let venv = venv_dir();
        say(&format!(
            "installing LAMMPS with BPM (pip install {} in {})",
            LAMMPS_WHEEL.join(" "),
            venv.display()
        ));
        let made = if venv.join("bin/pip").is_file() {
            Ok(())
        } else {
            run_logged(
                Command::new("python3").arg("-m").arg("venv").arg(&venv),
                &log,
                "python3 -m venv",
            )
        };
        let pip = made.and_then(|()| {
            run_logged(
                Command::new(venv.join("bin/pip"))
                    .args(["install", "-q"])
                    .args(LAMMPS_WHEEL),
                &log,
                "pip install lammps mpich",
            )
        });
        if let Err(e) = pip {
            failures.push(e.to_string());
        }
    }
    drop(lock);
    if !failures.is_empty() {
        return Err(Error::Solver(failures.join("; ")));
    }
    let mut p = Provisioned::default();
    for (name, found) in [
        ("LAMMPS (BPM)", lammps_bpm().map(|p| p.program)),
        ("LAMMPS (Debian)", lammps_central().map(|p| p.program)),
        ("YADE", yade().map(|p| p.program)),
        ("Chromium", super::chromium()),
    ] {
        p.lines.push(match found {
            Some(path) => format!("{name}: {}", path.display()),
            None => format!("{name}: missing"),
        });
    }
    Ok(p)
}
