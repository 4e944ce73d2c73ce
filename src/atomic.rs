//! The one way files are written atomically: the bytes go to a temporary file in the same
//! directory (`NAME.tmp`, where `NAME` is the file's whole name, extension included), which
//! is flushed, `fsync`ed and renamed over the file; the directory is then synced (best
//! effort). A reader therefore sees the previous file or the complete new one, never a part,
//! and on any failure the temporary file is removed so that nothing half-written is left.
//!
//! Each writer keeps its own public error type and maps [`AtomicWriteError`] into it.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The step of an atomic write that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// `path` names no file (it ends in `..` or is a root): nothing was done.
    Name,
    /// Creating the temporary file.
    Create,
    /// Writing the bytes into it (and flushing them).
    Write,
    /// Syncing it to the storage.
    Sync,
    /// Renaming it over the file.
    Rename,
}

/// A failed atomic write: the file, its temporary file, the step that failed and the I/O
/// error. The temporary file has been removed.
#[derive(Debug, thiserror::Error)]
#[error("{}: {}: {source}", path.display(), self.action())]
pub(crate) struct AtomicWriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// Its temporary file.
    pub tmp: PathBuf,
    /// What failed.
    pub step: Step,
    /// The underlying error.
    #[source]
    pub source: io::Error,
}

impl AtomicWriteError {
    /// What failed, naming the temporary file: "cannot create the temporary file
    /// out/x.vtp.tmp", "cannot write …", "cannot sync …", "cannot rename … to it" (or "not a
    /// file name").
    pub fn action(&self) -> String {
        let tmp = self.tmp.display();
        match self.step {
            Step::Name => "not a file name".to_string(),
            Step::Create => format!("cannot create the temporary file {tmp}"),
            Step::Write => format!("cannot write {tmp}"),
            Step::Sync => format!("cannot sync {tmp}"),
            Step::Rename => format!("cannot rename {tmp} to it"),
        }
    }

    /// The file the failed step was acting on: the temporary file, or `path` for the rename
    /// (and for a path that names no file).
    pub fn file(&self) -> &Path {
        if matches!(self.step, Step::Rename | Step::Name) {
            &self.path
        } else {
            &self.tmp
        }
    }
}

/// The temporary file of `path`: `NAME.tmp` beside it (`out/x.vtp` → `out/x.vtp.tmp`).
fn temporary(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Writes `path` atomically (module docs) with `write`, through [`temporary`]`(path)`.
pub(crate) fn write_atomic<F>(path: &Path, write: F) -> Result<(), AtomicWriteError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    write_atomic_via(path, &temporary(path), write)
}

/// [`write_atomic`] through the temporary file `tmp` (which must be in `path`'s directory).
pub(crate) fn write_atomic_via<F>(path: &Path, tmp: &Path, write: F) -> Result<(), AtomicWriteError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let fail = |step: Step, source: io::Error| AtomicWriteError { path: path.to_path_buf(), tmp: tmp.to_path_buf(), step, source };
    if path.file_name().is_none() {
        return Err(fail(Step::Name, io::Error::from(io::ErrorKind::InvalidInput)));
    }
    let file = File::create(tmp).map_err(|e| fail(Step::Create, e))?;
    let mut out = BufWriter::new(file);
    let written = write(&mut out)
        .and_then(|()| out.flush())
        .map_err(|e| fail(Step::Write, e))
        .and_then(|()| out.get_ref().sync_all().map_err(|e| fail(Step::Sync, e)));
    drop(out);
    let renamed = written.and_then(|()| fs::rename(tmp, path).map_err(|e| fail(Step::Rename, e)));
    if renamed.is_err() {
        // Best effort: the error that matters is the one already in `renamed`.
        let _ = fs::remove_file(tmp);
        return renamed;
    }
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        // Makes the rename durable; not every file system allows syncing a directory.
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("granula-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).expect("dir");
        d
    }

    #[test]
    fn writes_the_file_and_leaves_no_temporary() {
        let d = dir("ok");
        let path = d.join("a.csv");
        write_atomic(&path, |w| w.write_all(b"one")).expect("first");
        write_atomic(&path, |w| w.write_all(b"two")).expect("second");
        assert_eq!(fs::read(&path).expect("read"), b"two");
        assert_eq!(temporary(&path), d.join("a.csv.tmp"));
        assert!(!d.join("a.csv.tmp").exists());
        fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_failure_names_the_step_removes_the_temporary_and_keeps_the_file() {
        let d = dir("fail");
        let path = d.join("a.csv");
        write_atomic(&path, |w| w.write_all(b"old")).expect("first");
        // The writer fails half-way.
        let e = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .expect_err("write fails");
        assert_eq!(e.step, Step::Write);
        assert_eq!(e.file(), d.join("a.csv.tmp"));
        assert!(e.to_string().contains("a.csv: cannot write") && e.to_string().contains("disk full"), "{e}");
        assert!(!d.join("a.csv.tmp").exists());
        assert_eq!(fs::read(&path).expect("read"), b"old");
        // The rename fails: a non-empty directory stands where the file goes.
        let blocked = d.join("b.csv");
        fs::create_dir_all(blocked.join("inside")).expect("blocking dir");
        let e = write_atomic(&blocked, |w| w.write_all(b"new")).expect_err("rename fails");
        assert_eq!(e.step, Step::Rename);
        assert_eq!(e.file(), blocked);
        assert!(e.to_string().contains("cannot rename"), "{e}");
        assert!(!d.join("b.csv.tmp").exists());
        // The temporary file cannot be created: no such directory.
        let e = write_atomic(&d.join("missing/c.csv"), |w| w.write_all(b"new")).expect_err("create fails");
        assert_eq!(e.step, Step::Create);
        assert!(e.to_string().contains("cannot create the temporary file") && e.to_string().contains("c.csv.tmp"), "{e}");
        // No file name at all.
        let e = write_atomic(Path::new("/"), |w| w.write_all(b"new")).expect_err("no file name");
        assert_eq!(e.step, Step::Name);
        fs::remove_dir_all(&d).ok();
    }
}
