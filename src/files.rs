//! Files on disk: reading text, making folders, renaming, and writing atomically (a temporary file
//! beside the target, then a rename, so that a crash never leaves a half-written result where a
//! reader would take it for a complete one). Every error names the path and keeps the io cause.
//!
//! Principal types and functions: [`write_atomic`] (and [`write_json`]), [`read_text`] and
//! [`read_json`], and the [`DirLock`] of [`lock_dir`], which keeps one batch per output folder.

use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The whole of a text file.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, "cannot read", e))
}

/// Creates a folder and its parents.
pub fn create_dir_all(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create the folder", e))
}

/// Renames `from` to `to`; the error names the target.
pub fn rename(from: &Path, to: &Path) -> Result<()> {
    std::fs::rename(from, to).map_err(|e| Error::io(to, "cannot move into place", e))
}

/// Reads a JSON document of type `T`.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    serde_json::from_str(&read_text(path)?).map_err(|e| Error::json(path, e))
}

/// Writes `value` as pretty-printed JSON, atomically.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::json(path, e))?;
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |f| {
        f.write_all(bytes).map_err(|e| Error::io(path, "cannot write", e))
    })
}

/// Creates `path` atomically with a writer callback; on any error nothing is left at `path`.
pub(crate) fn write_atomic_with(path: &Path, write: impl FnOnce(&mut std::fs::File) -> Result<()>) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    create_dir_all(dir)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(TEMP_PREFIX)
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(|e| Error::io(dir, "cannot create a temporary file", e))?;
    write(tmp.as_file_mut())?;
    tmp.as_file_mut()
        .sync_all()
        .map_err(|e| Error::io(path, "cannot write", e))?;
    set_readable(tmp.path(), 0o644);
    tmp.persist(path)
        .map_err(|e| Error::io(path, "cannot move the result into place", e.error))?;
    Ok(())
}

/// How every temporary file glidelab writes begins: hidden, and never a name a reader looks for.
pub const TEMP_PREFIX: &str = ".glidelab-";

/// Removes the temporary files that writers killed mid-write left under `dir` (what a crash can
/// leave: never a file at its final name, only these). Call it only while holding the folder's
/// [`DirLock`], when no other writer is at work. Returns how many were removed.
pub(crate) fn remove_stale_temporaries(dir: &Path) -> usize {
    let mut n = 0;
    let Ok(rd) = std::fs::read_dir(dir) else { return 0 };
    for e in rd.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            n += remove_stale_temporaries(&p);
        } else if name.starts_with(TEMP_PREFIX) && name.contains(".part") && std::fs::remove_file(&p).is_ok() {
            n += 1;
        }
    }
    n
}

/// An output folder held by one glidelab process: an advisory lock on `.glidelab.lock` in it,
/// released when this value is dropped or the process ends (killed or not).
#[derive(Debug)]
pub struct DirLock {
    _file: std::fs::File,
    /// The lock file.
    pub path: PathBuf,
}

/// Takes the folder `dir` (creating it) for this process, or fails at once, naming the lock file
/// and the process that holds it, when another glidelab is writing there.
pub fn lock_dir(dir: &Path) -> Result<DirLock> {
    create_dir_all(dir)?;
    let path = dir.join(".glidelab.lock");
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, "cannot open the lock file", e))?;
    match f.try_lock() {
        Ok(()) => {
            let pid = std::process::id().to_string();
            f.set_len(0)
                .and_then(|_| f.rewind())
                .and_then(|_| f.write_all(pid.as_bytes()))
                .map_err(|e| Error::io(&path, "cannot write the lock file", e))?;
            Ok(DirLock { _file: f, path })
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = f.read_to_string(&mut holder);
            let who = if holder.trim().is_empty() {
                "another process".to_string()
            } else {
                format!("process {}", holder.trim())
            };
            Err(Error::file(
                &path,
                format!(
                    "{who} is writing to {}; wait until it has finished (glidelab runs one batch per output folder \
                    at a time)",
                    dir.display()
                ),
            ))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, "cannot lock", e)),
    }
}

/// Gives a file or folder made by tempfile (private by default) the usual permissions.
pub(crate) fn set_readable(path: &Path, mode: u32) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode));
    }
    #[cfg(not(unix))]
    let _ = (path, mode);
}
