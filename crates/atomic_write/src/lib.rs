//! The one atomic file writer of deepmimic-rs: every run-folder file, checkpoint, clip and
//! figure goes through it, so that a reader (or a run resumed after a hard kill) sees either
//! the previous contents or the new ones, never a torn mix.
//!
//! The contents go to a hidden temporary file beside the target (same folder, so the rename
//! stays on one file system), are flushed to the disk (`fsync`), and the temporary file is
//! renamed over the target; then the folder itself is synced, so that the rename survives a
//! crash of the machine too. On any failure the temporary file is removed and the target is
//! left as it was, and the [`Error`] names the file.
//!
//! This is the project's one API for writing a file: the crates' own error types wrap
//! [`Error`] (`From`), and binaries pass it on as it is. [`append`] adds one record to an
//! append-only file (a run's metrics.jsonl) in one write.
//!
//! With the `fault-injection` feature (the tests' only), [`fault::fill_the_disk`] makes every
//! later write of the calling thread fail as a full disk does (`ENOSPC`), so that the
//! full-disk checks run on any machine, without mounting a small file system.

use std::fs::File;
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};

/// A failed write: the file it was for, and why.
#[derive(Debug)]
pub struct Error {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What failed.
    pub source: io::Error,
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.source)
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Writes `bytes` to `path` atomically (see the crate documentation).
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    write_with(path, |tmp| {
        fault::check()?;
        let mut f = File::create(tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })
}

/// Lets `fill` write the new contents to a temporary path (for writers that want a path,
/// such as libtorch's), then syncs it and renames it over `path` as [`write()`] does.
pub fn write_with(path: &Path, fill: impl FnOnce(&Path) -> io::Result<()>) -> Result<(), Error> {
    let tmp = temporary_path(path);
    let result = fault::check()
        .and_then(|()| fill(&tmp))
        .and_then(|()| File::open(&tmp)?.sync_all())
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(source) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error {
            path: path.to_path_buf(),
            source,
        });
    }
    // The rename is in the folder's entries: sync them too (best effort: not every file
    // system lets a folder be opened for it).
    if let Ok(dir) = File::open(folder(path)) {
        let _ = dir.sync_all();
    }
    Ok(())
}

/// Appends `bytes` to `file` (opened for appending; `path` names it in the error) in one
/// write and flushes it, so that a hard kill leaves the record whole or absent.
pub fn append(file: &mut File, path: &Path, bytes: &[u8]) -> Result<(), Error> {
    fault::check()
        .and_then(|()| file.write_all(bytes))
        .and_then(|()| file.flush())
        .map_err(|source| Error {
            path: path.to_path_buf(),
            source,
        })
}

/// The injected full disk of the tests (feature `fault-injection`); without the feature,
/// nothing is ever injected.
pub mod fault {
    use std::io;

    #[cfg(feature = "fault-injection")]
    std::thread_local! {
        static DISK_FULL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }

    /// From now on, every write of the calling thread fails as on a full disk (`ENOSPC`,
    /// "No space left on device"). The trainer writes its run folder from its main thread;
    /// a thread's own flag keeps the tests that run beside it in one process unaffected.
    #[cfg(feature = "fault-injection")]
    pub fn fill_the_disk() {
        DISK_FULL.with(|f| f.set(true));
    }

    /// The injected error, if the disk was filled.
    pub(crate) fn check() -> io::Result<()> {
        #[cfg(feature = "fault-injection")]
        if DISK_FULL.with(std::cell::Cell::get) {
            return Err(io::Error::from_raw_os_error(28));
        }
        Ok(())
    }
}

/// The folder `path` is in (`.` for a bare file name).
fn folder(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// `.<name>.tmp<pid>` beside `path`: hidden, and distinct per process.
fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    folder(path).join(format!(".{name}.tmp{}", std::process::id()))
}

#[cfg(test)]
#[allow(
    clippy::unwrap_used,
    reason = "test code: a failed unwrap is a failed test"
)]
mod tests {
    use super::*;

    fn temp_dir(test: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("atomic-write-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{e}"));
        d
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{e}"))
            .map(|e| {
                e.map_or(String::new(), |e| {
                    e.file_name().to_string_lossy().into_owned()
                })
            })
            .collect();
        v.sort();
        v
    }

    #[cfg(feature = "fault-injection")]
    #[test]
    fn an_injected_full_disk_fails_every_later_write_and_keeps_the_old_contents() {
        let d = temp_dir("full");
        let (p, log) = (d.join("state.pt"), d.join("metrics.jsonl"));
        write(&p, b"good").unwrap();
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log)
            .unwrap();
        append(&mut f, &log, b"line 1\n").unwrap();
        fault::fill_the_disk();
        for err in [
            write(&p, b"new").unwrap_err(),
            write_with(&p, |tmp| std::fs::write(tmp, b"new")).unwrap_err(),
            append(&mut f, &log, b"line 2\n").unwrap_err(),
        ] {
            assert_eq!(err.source.raw_os_error(), Some(28), "{err}");
            assert!(err.to_string().contains("No space left on device"), "{err}");
        }
        assert_eq!(std::fs::read(&p).unwrap(), b"good");
        assert_eq!(std::fs::read(&log).unwrap(), b"line 1\n");
        assert_eq!(entries(&d), ["metrics.jsonl", "state.pt"]);
    }

    #[test]
    fn writes_and_replaces_leaving_no_temporary_file() {
        let d = temp_dir("replace");
        let p = d.join("a.json");
        write(&p, b"old").unwrap_or_else(|e| panic!("{e}"));
        write(&p, b"new").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(std::fs::read(&p).unwrap_or_default(), b"new");
        assert_eq!(entries(&d), ["a.json"]);
    }

    #[test]
    fn a_failed_fill_leaves_the_old_contents_and_no_temporary_file() {
        let d = temp_dir("fail");
        let p = d.join("state.pt");
        write(&p, b"good").unwrap_or_else(|e| panic!("{e}"));
        let err = write_with(&p, |tmp| {
            std::fs::write(tmp, b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.source.to_string(), "disk full");
        assert_eq!(
            err.to_string(),
            format!("cannot write {}: disk full", p.display())
        );
        assert_eq!(std::fs::read(&p).unwrap_or_default(), b"good");
        assert_eq!(entries(&d), ["state.pt"]);
    }

    #[test]
    fn a_missing_folder_is_an_error_not_a_panic() {
        let d = temp_dir("missing");
        let err = write(&d.join("no/such/folder/x"), b"x").unwrap_err();
        assert_eq!(err.source.kind(), io::ErrorKind::NotFound);
    }
}
