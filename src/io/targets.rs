//! What an output path is, and so how it is written: the resolution of
//! links, the identity of files, and the kinds of special files.
//!
//! A target path is written as a shell's `>` would write it:
//! - an ordinary file (or a new name) is replaced by rename;
//! - a symbolic link is followed: the file it names is replaced and the
//!   link stays;
//! - a character device or a FIFO (`/dev/null`, a named pipe) and anything
//!   reached through `/proc` or `/dev/fd` (`/dev/stdout`) is a stream: it is
//!   opened for appending, never created or replaced, and written at the
//!   commit;
//! - a block device or a socket is refused.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// How a target is written (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Sink {
    /// Staged beside this path (links followed) and renamed onto it.
    Replace(PathBuf),
    /// Opened for appending at the commit and written through.
    Stream(PathBuf),
}

pub(super) fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Whether a temporary file can be made in `dir` (the one sure test of
/// writability, permissions and read-only mounts included).
pub(super) fn writable(dir: &Path) -> bool {
    tempfile::NamedTempFile::new_in(dir).is_ok()
}

/// The (device, inode) pair of what `path` leads to, if it exists.
pub(super) fn identity(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// `path` made absolute with every existing part resolved (links, `..`):
/// the canonical path of its longest existing ancestor, then the rest.
pub(super) fn canonical(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut head = abs.as_path();
    let mut tail: Vec<&std::ffi::OsStr> = Vec::new();
    loop {
        if let Ok(c) = std::fs::canonicalize(head) {
            return tail.iter().rev().fold(c, |p, t| p.join(t));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                tail.push(name);
                head = parent;
            }
            _ => return abs,
        }
    }
}

/// Where writing `path` leads (see the module doc), or the refusal naming
/// `field`. Links are followed up to 40 deep, as the kernel does.
pub(super) fn sink(field: &str, path: &Path) -> Result<Sink> {
    let refuse = |what: &str| Err(Error::invalid(field, path.display(), what));
    let through_proc = |p: &Path| p.starts_with("/proc") || p.starts_with("/dev/fd");
    let mut p = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut via_proc = through_proc(&p);
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() && !via_proc => {
                let Ok(next) = std::fs::read_link(&p) else {
                    return refuse("a file path whose link can be read");
                };
                p = folder_of(&p).join(next);
                via_proc |= through_proc(&p);
            }
            _ => break,
        }
    }
    if via_proc {
        // /dev/stdout and its kin: the process's own descriptors.
        return match std::fs::metadata(path) {
            Ok(m) if !m.is_dir() => Ok(Sink::Stream(path.to_path_buf())),
            _ => refuse("an open descriptor of this process (e.g. /dev/stdout) or a file path"),
        };
    }
    let meta = match std::fs::metadata(&p) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return match std::fs::symlink_metadata(&p) {
                Ok(_) => refuse("a file path (this is a link in a loop)"),
                Err(_) => Ok(Sink::Replace(p)),
            };
        }
        Err(_) => return refuse("a file path that can be inspected"),
    };
    let kind = meta.file_type();
    if kind.is_dir() {
        return refuse("a file path (this is a folder)");
    }
    if kind.is_file() {
        return Ok(Sink::Replace(p));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() || kind.is_fifo() {
            return Ok(Sink::Stream(p));
        }
        if kind.is_block_device() {
            return refuse("a file, a character device or a FIFO (this is a block device: refused, it would overwrite a disk)");
        }
    }
    refuse("a file, a character device or a FIFO (this is a socket or another special file)")
}
