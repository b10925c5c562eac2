//! A command's outputs, all or nothing. Every target (file or folder) is
//! checked before the work starts, so that a bad path fails in a
//! millisecond naming its flag, not after a minute of computing; the
//! contents are staged as temporary files beside their targets and renamed
//! into place together at the end. A failure, a panic or an interrupt
//! (SIGINT, SIGTERM) before the commit removes every staged file and every
//! folder this transaction created.
//!
//! What a target path is decides how it is written (`targets`: links
//! followed, devices and FIFOs streamed, block devices and sockets refused).
//!
//! A target that is one of the command's inputs ([`Outputs::input`]: the
//! same canonical path or the same file) is refused, so is a file target
//! that is a folder target, and a folder's own file that another flag
//! names (when it is staged, before anything lands). The commit holds an exclusive
//! lock on every folder it renames into, so that two processes writing the
//! same targets leave one process's whole set, never a mix.

use super::targets::{canonical, folder_of, identity, sink, writable, Sink};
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

/// One file a command will write by rename.
struct Staged {
    tmp: tempfile::TempPath,
    target: PathBuf,
}

/// A declared file target: the flag or field that named it, the path as
/// given, how it is written and its canonical path (for comparisons).
struct Target {
    field: String,
    given: PathBuf,
    sink: Sink,
    canonical: PathBuf,
}

/// A declared input: its field, canonical path and file identity.
struct Input {
    field: String,
    canonical: PathBuf,
    identity: Option<(u64, u64)>,
}

/// The outputs of one command. Declare the inputs ([`input`]) and every
/// target ([`file`], [`dir`]) first, then do the work, then [`stage`] the
/// contents and [`commit`].
///
/// [`input`]: Outputs::input
/// [`file`]: Outputs::file
/// [`dir`]: Outputs::dir
/// [`stage`]: Outputs::stage
/// [`commit`]: Outputs::commit
#[derive(Default)]
pub struct Outputs {
    inputs: Vec<Input>,
    files: Vec<Target>,
    /// Declared folders: field, path as given, canonical path.
    dirs: Vec<(String, PathBuf, PathBuf)>,
    staged: Vec<Staged>,
    /// Bytes for stream targets, written first at the commit.
    streams: Vec<(PathBuf, Vec<u8>)>,
    /// Folders this transaction created, outermost first.
    created: Vec<PathBuf>,
}

impl Outputs {
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares an input file of the command, named by `field`: no output
    /// may be it (the same canonical path or the same file).
    pub fn input(&mut self, field: &str, path: &Path) -> Result<()> {
        let input = Input {
            field: field.to_string(),
            canonical: canonical(path),
            identity: identity(path),
        };
        if let Some(t) = self.files.iter().find(|t| is_input(t, &input)) {
            return Err(Error::invalid(
                &t.field,
                t.given.display(),
                &format!("a path that is not one of the command's inputs (it is the {field} file)"),
            ));
        }
        self.inputs.push(input);
        Ok(())
    }

    /// Declares the file `path`, given by `field` (a flag or an experiment
    /// field): its folder must exist and be writable; it must not be a
    /// folder, an input, another output or a declared output folder (a name
    /// that one of a folder's own files takes is refused when staged).
    pub fn file(&mut self, field: &str, path: &Path) -> Result<()> {
        let sink = sink(field, path)?;
        let real = match &sink {
            Sink::Replace(p) | Sink::Stream(p) => p.clone(),
        };
        let target = Target {
            field: field.to_string(),
            given: path.to_path_buf(),
            canonical: canonical(&real),
            sink,
        };
        if let Some(i) = self.inputs.iter().find(|i| is_input(&target, i)) {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a path that is not one of the command's inputs (it is the {} file)",
                    i.field
                ),
            ));
        }
        if let Sink::Stream(_) = target.sink {
            // Streams may be shared (`--json /dev/null --csv /dev/null`).
            self.files.push(target);
            return Ok(());
        }
        if let Some(other) = self
            .files
            .iter()
            .find(|t| matches!(t.sink, Sink::Replace(_)) && t.canonical == target.canonical)
        {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a path no other output of this command uses ({} names it too)",
                    other.field
                ),
            ));
        }
        if let Some((f, d, _)) = self.dirs.iter().find(|(_, _, c)| target.canonical == *c) {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a file path, not the folder `{}` that {f} writes",
                    d.display()
                ),
            ));
        }
        let dir = folder_of(&real);
        // A file in a declared output folder: that folder is made at the
        // commit and was checked when declared.
        let planned = self.dirs.iter().any(|(_, _, c)| canonical(dir) == *c);
        if !planned && !dir.is_dir() {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a file in an existing folder (`{}` does not exist)",
                    dir.display()
                ),
            ));
        }
        if !planned && !writable(dir) {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!("a file in a writable folder (`{}` is not)", dir.display()),
            ));
        }
        self.files.push(target);
        Ok(())
    }

    /// Declares the folder `path` (created if missing): it must not be a
    /// file or hold a declared file output, and it or its nearest existing
    /// ancestor must be writable.
    pub fn dir(&mut self, field: &str, path: &Path) -> Result<()> {
        if path.exists() && !path.is_dir() {
            return Err(Error::invalid(
                field,
                path.display(),
                "a folder (this is a file)",
            ));
        }
        let canon = canonical(path);
        if let Some(t) = self
            .files
            .iter()
            .find(|t| matches!(t.sink, Sink::Replace(_)) && t.canonical == canon)
        {
            return Err(Error::invalid(
                field,
                path.display(),
                &format!(
                    "a folder path, not the file {} writes (`{}`)",
                    t.field,
                    t.given.display()
                ),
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
        self.dirs
            .push((field.to_string(), path.to_path_buf(), canon));
        Ok(())
    }

    /// How `target` is written: a declared file's sink, or for a file in a
    /// declared folder its own (which must not be an input).
    fn sink_of(&self, target: &Path) -> Result<Sink> {
        if let Some(t) = self.files.iter().find(|t| t.given == target) {
            return Ok(t.sink.clone());
        }
        let Some((field, _, _)) = self.dirs.iter().find(|(_, d, _)| d == folder_of(target)) else {
            panic!("undeclared output {target:?}");
        };
        let sink = sink(field, target)?;
        let probe = Target {
            field: field.clone(),
            given: target.to_path_buf(),
            canonical: canonical(target),
            sink: sink.clone(),
        };
        if let Some(i) = self.inputs.iter().find(|i| is_input(&probe, i)) {
            return Err(Error::invalid(
                field,
                target.display(),
                &format!("a folder that does not hold the {} file", i.field),
            ));
        }
        Ok(sink)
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
    /// declared folder): as a temporary file beside it, or held for a
    /// stream.
    pub fn stage(&mut self, target: &Path, bytes: &[u8]) -> Result<()> {
        check_text(target, bytes)?;
        let real = match self.sink_of(target)? {
            Sink::Stream(p) => {
                self.streams.push((p, bytes.to_vec()));
                return Ok(());
            }
            Sink::Replace(p) => p,
        };
        // A file another flag names inside a declared folder, with a name
        // that folder's output takes: one of the two would be lost.
        if self.staged.iter().any(|st| st.target == real) {
            let file = self.files.iter().find(|t| t.canonical == canonical(&real));
            let dir = self
                .dirs
                .iter()
                .find(|(_, _, c)| real.starts_with(c) || canonical(&real).starts_with(c));
            return Err(match (file, dir) {
                (Some(t), Some((f, d, _))) => Error::invalid(
                    &t.field,
                    t.given.display(),
                    &format!(
                        "a name the folder `{}` of {f} does not write (it writes this one)",
                        d.display()
                    ),
                ),
                _ => Error::invalid("output", target.display(), "a file staged once"),
            });
        }
        let io_err = |source| Error::Io {
            path: target.display().to_string(),
            source,
        };
        let dir = folder_of(&real).to_path_buf();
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
            target: real,
        });
        Ok(())
    }

    /// Stages `value` as pretty JSON; refuses a non-finite number in it.
    pub fn stage_json<T: Serialize>(&mut self, target: &Path, value: &T) -> Result<()> {
        let text = super::to_json(value)?;
        self.stage(target, text.as_bytes())
    }

    /// Writes the streams, then, holding an exclusive lock on every folder
    /// it renames into (taken in one order, so two commits cannot
    /// deadlock), renames every staged file into place. A stream that
    /// fails (`/dev/full`) stops the commit before any rename; if one
    /// rename fails, the ones already renamed that created a new file are
    /// removed again.
    pub fn commit(mut self) -> Result<()> {
        // What the command printed comes before what it streams.
        let _ = std::io::stdout().flush();
        for (path, bytes) in std::mem::take(&mut self.streams) {
            let io_err = |source| Error::Io {
                path: path.display().to_string(),
                source,
            };
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(&path)
                .map_err(io_err)?;
            f.write_all(&bytes)
                .and_then(|()| f.flush())
                .map_err(io_err)?;
        }
        let mut folders: Vec<PathBuf> = self
            .staged
            .iter()
            .map(|s| canonical(folder_of(&s.target)))
            .collect();
        folders.sort();
        folders.dedup();
        let mut locks = Vec::with_capacity(folders.len());
        for d in &folders {
            let lock = std::fs::File::open(d).and_then(|f| f.lock().map(|()| f));
            locks.push(lock.map_err(|source| Error::Io {
                path: d.display().to_string(),
                source,
            })?);
        }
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
        drop(locks);
        // Committed: the folders now hold results and stay.
        for d in std::mem::take(&mut self.created) {
            forget(&d);
        }
        Ok(())
    }
}

/// Whether writing `target` would write the input `input`.
fn is_input(target: &Target, input: &Input) -> bool {
    let id = match &target.sink {
        Sink::Replace(p) | Sink::Stream(p) => identity(p),
    };
    target.canonical == input.canonical || (id.is_some() && id == input.identity)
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

    /// `remove_pending` is process-wide: the tests that stage take turns.
    static SERIAL: Mutex<()> = Mutex::new(());

    fn serial() -> std::sync::MutexGuard<'static, ()> {
        SERIAL.lock().unwrap_or_else(|e| e.into_inner())
    }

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
        let _serial = serial();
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
        let _serial = serial();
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

    /// A node made in `dir` with mknod(2) (root only): `None` elsewhere.
    #[cfg(unix)]
    fn node(dir: &Path, name: &str, mode: libc::mode_t, major: u32, minor: u32) -> Option<PathBuf> {
        use std::os::unix::ffi::OsStrExt;
        let path = dir.join(name);
        let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
        // SAFETY: a valid C string; mknod only creates a directory entry.
        let r = unsafe { libc::mknod(c.as_ptr(), mode | 0o666, libc::makedev(major, minor)) };
        (r == 0).then_some(path)
    }

    #[cfg(unix)]
    fn kind(path: &Path) -> &'static str {
        use std::os::unix::fs::FileTypeExt;
        let t = std::fs::symlink_metadata(path).unwrap().file_type();
        match () {
            _ if t.is_symlink() => "link",
            _ if t.is_char_device() => "char",
            _ if t.is_fifo() => "fifo",
            _ if t.is_file() => "file",
            _ => "other",
        }
    }

    /// A link is followed: the file it names gets the output, the link stays.
    #[cfg(unix)]
    #[test]
    fn a_symlink_target_is_written_through_and_the_link_stays() {
        let _serial = serial();
        let d = tempfile::tempdir().unwrap();
        let (real, link) = (d.path().join("real.json"), d.path().join("link.json"));
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        let dangling = d.path().join("dangling.csv");
        std::os::unix::fs::symlink("new.csv", &dangling).unwrap();
        let mut out = Outputs::new();
        out.file("--json", &link).unwrap();
        out.file("--csv", &dangling).unwrap();
        out.stage(&link, b"{}").unwrap();
        out.stage(&dangling, b"a\n").unwrap();
        out.commit().unwrap();
        assert_eq!(kind(&link), "link");
        assert_eq!(kind(&dangling), "link");
        assert_eq!(std::fs::read(&real).unwrap(), b"{}");
        assert_eq!(std::fs::read(d.path().join("new.csv")).unwrap(), b"a\n");
        // Two names of one file are one target.
        let mut out = Outputs::new();
        out.file("--json", &real).unwrap();
        let e = out.file("--csv", &link).unwrap_err().to_string();
        assert!(e.contains("--csv") && e.contains("--json"), "{e}");
    }

    /// No output may be an input: by its path, through a link, as a hard
    /// link, in either order of declaration, or as a file of an output
    /// folder.
    #[cfg(unix)]
    #[test]
    fn an_output_that_is_an_input_is_refused_however_it_is_named() {
        let _serial = serial();
        let d = tempfile::tempdir().unwrap();
        let data = d.path().join("data.csv");
        std::fs::write(&data, b"strain").unwrap();
        let (soft, hard) = (d.path().join("soft"), d.path().join("hard"));
        std::os::unix::fs::symlink(&data, &soft).unwrap();
        std::fs::hard_link(&data, &hard).unwrap();
        let dotted = d.path().join(".").join("data.csv");
        for target in [&data, &soft, &hard, &dotted] {
            let mut out = Outputs::new();
            out.input("data", &data).unwrap();
            let e = out.file("--json", target).unwrap_err().to_string();
            assert!(
                e.contains("--json") && e.contains("data file"),
                "{target:?}: {e}"
            );
            let mut out = Outputs::new();
            out.file("--json", target).unwrap();
            let e = out.input("data", &data).unwrap_err().to_string();
            assert!(
                e.contains("--json") && e.contains("data file"),
                "{target:?}: {e}"
            );
        }
        let mut out = Outputs::new();
        out.input("data", &data).unwrap();
        out.dir("--report", d.path()).unwrap();
        let e = out.stage(&data, b"x").unwrap_err().to_string();
        assert!(e.contains("--report") && e.contains("data file"), "{e}");
        assert_eq!(std::fs::read(&data).unwrap(), b"strain");
    }

    /// A file target and a folder target that meet are refused when the
    /// second is declared, whichever it is.
    #[test]
    fn a_file_and_a_folder_target_that_meet_are_refused_before_the_work() {
        let _serial = serial();
        let d = tempfile::tempdir().unwrap();
        let x = d.path().join("x");
        let mut out = Outputs::new();
        out.file("--json", &x).unwrap();
        let e = out.dir("--report", &x).unwrap_err().to_string();
        assert!(e.contains("--report") && e.contains("--json"), "{e}");
        let mut out = Outputs::new();
        out.dir("--report", &x).unwrap();
        let e = out.file("--json", &x).unwrap_err().to_string();
        assert!(e.contains("--json") && e.contains("--report"), "{e}");
        // Inside the folder is fine, unless the folder writes that name.
        out.file("--json", &x.join("in.json")).unwrap();
        let clash = x.join("index.html");
        out.file("--csv", &clash).unwrap();
        out.stage(&x.join("f.svg"), b"<svg/>").unwrap();
        // --csv's own file, then the folder's index.html: the same file.
        out.stage(&clash, b"a,b\n").unwrap();
        let e = out.stage(&clash, b"<html/>").unwrap_err().to_string();
        assert!(e.contains("--csv") && e.contains("--report"), "{e}");
    }

    /// Devices and FIFOs are streams: written through, never replaced. The
    /// devices are private nodes in a temporary folder (null 1:3, full 1:7),
    /// never the system's.
    #[cfg(unix)]
    #[test]
    fn devices_and_fifos_are_written_through_and_a_full_device_commits_nothing() {
        let _serial = serial();
        let d = tempfile::tempdir().unwrap();
        let fifo =
            node(d.path(), "fifo", libc::S_IFIFO, 0, 0).expect("mkfifo in a temporary folder");
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        let mut out = Outputs::new();
        out.file("--json", &fifo).unwrap();
        out.stage(&fifo, b"{\"e\": 1}").unwrap();
        out.commit().unwrap();
        assert_eq!(reader.join().unwrap(), b"{\"e\": 1}");
        assert_eq!(kind(&fifo), "fifo");
        let (Some(null), Some(full)) = (
            node(d.path(), "null", libc::S_IFCHR, 1, 3),
            node(d.path(), "full", libc::S_IFCHR, 1, 7),
        ) else {
            eprintln!("not root: device nodes not made, the device cases are not run");
            return;
        };
        let csv = d.path().join("o.csv");
        let mut out = Outputs::new();
        out.file("--json", &null).unwrap();
        out.file("--csv", &null).unwrap();
        out.stage(&null, b"{}").unwrap();
        out.commit().unwrap();
        assert_eq!(kind(&null), "char");
        let mut out = Outputs::new();
        out.file("--json", &full).unwrap();
        out.file("--csv", &csv).unwrap();
        out.stage(&full, b"{}").unwrap();
        out.stage(&csv, b"a\n").unwrap();
        let e = out.commit().unwrap_err().to_string();
        assert!(e.contains("full"), "{e}");
        assert_eq!(kind(&full), "char");
        assert_eq!(names(d.path()), ["fifo", "full", "null"]);
        let block = node(d.path(), "block", libc::S_IFBLK, 7, 0).unwrap();
        let e = Outputs::new()
            .file("--json", &block)
            .unwrap_err()
            .to_string();
        assert!(e.contains("block device"), "{e}");
    }

    /// The commit takes the folder's lock: while another holds it, nothing
    /// is renamed; once it is released, the whole set is.
    #[test]
    fn the_commit_waits_for_a_concurrent_writers_lock() {
        let _serial = serial();
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("a.json"), d.path().join("b.csv"));
        let lock = std::fs::File::open(d.path()).unwrap();
        lock.lock().unwrap();
        let mut out = Outputs::new();
        out.file("--json", &a).unwrap();
        out.file("--csv", &b).unwrap();
        out.stage(&a, b"{}").unwrap();
        out.stage(&b, b"x\n").unwrap();
        let writer = std::thread::spawn(move || out.commit());
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert!(!a.exists() && !b.exists(), "renamed under another's lock");
        lock.unlock().unwrap();
        writer.join().unwrap().unwrap();
        assert!(a.exists() && b.exists());
    }
}
