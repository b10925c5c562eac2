//! A command's outputs, all or nothing. Every target (file or folder) is
//! checked before the work starts, so that a bad path fails in a
//! millisecond naming its flag, not after a minute of computing; the
//! contents are staged as temporary files beside their targets and renamed
//! into place together at the end. A failure, a panic or an interrupt
//! (SIGINT, SIGTERM) before the commit removes every staged file and every
//! folder this transaction created.

use crate::error::{Error, Result};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Staged temporary files and created folders of every live transaction,
/// for the interrupt handler (it runs on its own thread and cannot reach
/// the transactions' destructors).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes everything still staged (files first, then the folders made
/// for them). Called on SIGINT/SIGTERM by the CLI's handler.
pub fn remove_pending() {
    let mut p = pending();
    for path in p.iter().rev() {
        if path.is_dir() {
            let _ = std::fs::remove_dir(path);
        } else {
            let _ = std::fs::remove_file(path);
        }
    }
    p.clear();
}

fn forget(path: &Path) {
    pending().retain(|p| p != path);
}

/// The last gate of text outputs (documents, tables, inputs): no `NaN`
/// anywhere (it is never a value), and in CSV tables no `inf` either (in
/// prose `kn/ks = inf` is an input's name for central bonds). JSON is
/// checked before it is made ([`super::to_json`]).
fn check_text(target: &Path, bytes: &[u8]) -> Result<()> {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Ok(());
    };
    let csv = target.extension().is_some_and(|e| e == "csv");
    let bad = text
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '.'))
        .find(|t| *t == "NaN" || (csv && (*t == "inf" || *t == "infinity")));
    match bad {
        None => Ok(()),
        Some(t) => Err(Error::Solver(format!(
            "`{}` would contain the non-finite value `{t}`: a result did not converge or had nothing to measure; nothing was written",
            target.display()
        ))),
    }
}

/// One file a command will write.
struct Staged {
    tmp: tempfile::TempPath,
    target: PathBuf,
}

/// The outputs of one command. Declare every target first ([`file`],
/// [`dir`]), then do the work, then [`stage`] the contents and [`commit`].
///
/// [`file`]: Outputs::file
/// [`dir`]: Outputs::dir
/// [`stage`]: Outputs::stage
/// [`commit`]: Outputs::commit
#[derive(Default)]
pub struct Outputs {
    files: Vec<(String, PathBuf)>,
    dirs: Vec<(String, PathBuf)>,
    staged: Vec<Staged>,
    /// Folders this transaction created, outermost first.
    created: Vec<PathBuf>,
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Whether a temporary file can be made in `dir` (the one sure test of
/// writability, permissions and read-only mounts included).
fn writable(dir: &Path) -> bool {
    tempfile::NamedTempFile::new_in(dir).is_ok()
}

impl Outputs {
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares the file `path`, given by `field` (a flag or an experiment
    /// field): its folder must exist and be writable (or be a declared
    /// output folder), and it must not be a folder itself.
    pub fn file(&mut self, field: &str, path: &Path) -> Result<()> {
        if path.is_dir() {
            return Err(Error::invalid(
                field,
                path.display(),
                "a file path (this is a folder)",
            ));
        }
        if self.files.iter().any(|(_, p)| p == path) {
            return Err(Error::invalid(
                field,
                path.display(),
                "a path no other output of this command uses",
            ));
        }
        let dir = folder_of(path);
        let planned = self.dirs.iter().any(|(_, d)| d == dir);
        if !planned {
            if !dir.is_dir() {
                return Err(Error::invalid(
                    field,
                    path.display(),
                    &format!(
                        "a file in an existing folder (`{}` does not exist)",
                        dir.display()
                    ),
                ));
            }
            if !writable(dir) {
                return Err(Error::invalid(
                    field,
                    path.display(),
                    &format!("a file in a writable folder (`{}` is not)", dir.display()),
                ));
            }
        }
        self.files.push((field.to_string(), path.to_path_buf()));
        Ok(())
    }

    /// Declares the folder `path` (created if missing): it must not be a
    /// file, and it or its nearest existing ancestor must be writable.
    pub fn dir(&mut self, field: &str, path: &Path) -> Result<()> {
        if path.exists() && !path.is_dir() {
            return Err(Error::invalid(
                field,
                path.display(),
                "a folder (this is a file)",
            ));
        }
        let mut probe = path;
        while !probe.exists() {
            probe = folder_of(probe);
        }
        if !probe.is_dir() || !writable(probe) {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a folder that can be created and written (`{}` is not writable)",
                    probe.display()
                ),
            ));
        }
        self.dirs.push((field.to_string(), path.to_path_buf()));
        Ok(())
    }

    fn declared(&self, target: &Path) -> bool {
        self.files.iter().any(|(_, p)| p == target)
            || self.dirs.iter().any(|(_, d)| d == folder_of(target))
    }

    /// Creates `dir` and its missing ancestors, remembering each for removal.
    fn make_dir(&mut self, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut d = dir;
        while !d.exists() {
            missing.push(d.to_path_buf());
            d = folder_of(d);
        }
        for m in missing.into_iter().rev() {
            std::fs::create_dir(&m).map_err(|source| Error::Io {
                path: m.display().to_string(),
                source,
            })?;
            pending().push(m.clone());
            self.created.push(m);
        }
        Ok(())
    }

    /// Stages `bytes` for `target` (a declared file, or a file in a
    /// declared folder) as a temporary file beside it.
    pub fn stage(&mut self, target: &Path, bytes: &[u8]) -> Result<()> {
        debug_assert!(self.declared(target), "undeclared output {target:?}");
        check_text(target, bytes)?;
        let io_err = |source| Error::Io {
            path: target.display().to_string(),
            source,
        };
        let dir = folder_of(target).to_path_buf();
        self.make_dir(&dir)?;
        let mut tmp = tempfile::Builder::new()
            .prefix(".rubberdem-")
            .tempfile_in(&dir)
            .map_err(io_err)?;
        pending().push(tmp.path().to_path_buf());
        tmp.write_all(bytes).map_err(io_err)?;
        tmp.as_file().sync_all().map_err(io_err)?;
        // Outputs are ordinary files (tempfile makes them private).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            tmp.as_file()
                .set_permissions(std::fs::Permissions::from_mode(0o644))
                .map_err(io_err)?;
        }
        self.staged.push(Staged {
            tmp: tmp.into_temp_path(),
            target: target.to_path_buf(),
        });
        Ok(())
    }

    /// Stages `value` as pretty JSON; refuses a non-finite number in it.
    pub fn stage_json<T: Serialize>(&mut self, target: &Path, value: &T) -> Result<()> {
        let text = super::to_json(value)?;
        self.stage(target, text.as_bytes())
    }

    /// Renames every staged file into place. If one rename fails, the ones
    /// already renamed that created a new file are removed again.
    pub fn commit(mut self) -> Result<()> {
        let staged = std::mem::take(&mut self.staged);
        let mut placed: Vec<PathBuf> = Vec::new();
        let mut rest = staged.into_iter();
        for s in rest.by_ref() {
            let existed = s.target.exists();
            let tmp_path = s.tmp.to_path_buf();
            if let Err(e) = s.tmp.persist(&s.target) {
                for p in &placed {
                    let _ = std::fs::remove_file(p);
                }
                forget(&tmp_path);
                return Err(Error::Io {
                    path: s.target.display().to_string(),
                    source: e.error,
                });
            }
            forget(&tmp_path);
            if !existed {
                placed.push(s.target);
            }
        }
        // Committed: the folders now hold results and stay.
        for d in std::mem::take(&mut self.created) {
            forget(&d);
        }
        Ok(())
    }
}

impl Drop for Outputs {
    /// Not committed: the staged files go (TempPath's own drop), then the
    /// folders this transaction made, innermost first, if empty.
    fn drop(&mut self) {
        for s in self.staged.drain(..) {
            let p = s.tmp.to_path_buf();
            drop(s.tmp);
            forget(&p);
        }
        for d in self.created.drain(..).rev() {
            let _ = std::fs::remove_dir(&d);
            forget(&d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn nothing_lands_unless_everything_is_committed() {
        let d = tempfile::tempdir().unwrap();
        let (a, sub) = (d.path().join("a.json"), d.path().join("sub/deeper"));
        let mut out = Outputs::new();
        out.file("--json", &a).unwrap();
        out.dir("--vtk", &sub).unwrap();
        out.stage(&a, b"{}").unwrap();
        out.stage(&sub.join("f.vtp"), b"x").unwrap();
        assert_eq!(
            names(d.path()).len(),
            2,
            "staged: a temporary file and the made folder"
        );
        drop(out);
        assert!(names(d.path()).is_empty(), "{:?}", names(d.path()));
        let mut out = Outputs::new();
        out.file("--json", &a).unwrap();
        out.dir("--vtk", &sub).unwrap();
        out.stage(&a, b"{}").unwrap();
        out.stage(&sub.join("f.vtp"), b"x").unwrap();
        out.commit().unwrap();
        assert_eq!(names(d.path()), ["a.json", "sub"]);
        assert_eq!(names(&sub), ["f.vtp"]);
        // In the same test: `remove_pending` is process-wide.
        interrupt_removes_what_is_staged();
    }

    fn interrupt_removes_what_is_staged() {
        let d = tempfile::tempdir().unwrap();
        let target = d.path().join("new/report.json");
        let mut out = Outputs::new();
        out.dir("--out", &d.path().join("new")).unwrap();
        out.stage(&target, b"{}").unwrap();
        // What the SIGINT handler runs, before the process exits.
        remove_pending();
        assert!(names(d.path()).is_empty(), "{:?}", names(d.path()));
        std::mem::forget(out);
    }

    #[test]
    fn bad_targets_are_refused_before_any_work_and_non_finite_text_is_not_staged() {
        let d = tempfile::tempdir().unwrap();
        let mut out = Outputs::new();
        let e = out
            .file("--csv", Path::new("/proc/none/x.csv"))
            .unwrap_err();
        assert!(e.to_string().contains("--csv"), "{e}");
        assert!(out.file("--json", d.path()).is_err());
        std::fs::write(d.path().join("f"), b"").unwrap();
        assert!(out.dir("--out", &d.path().join("f")).is_err());
        let mut text = Outputs::new();
        let t = d.path().join("t.csv");
        text.file("--csv", &t).unwrap();
        assert!(text.stage(&t, b"strain\ninf\n").is_err());
    }
}
