//! When a rerun may reuse an output: it exists and is newer than every one of its inputs.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// True when `out` exists and is newer than every input (inputs that do not exist are ignored).
pub fn fresh(out: &Path, inputs: &[&Path]) -> bool {
    let Some(t) = mtime(out) else { return false };
    inputs.iter().all(|i| mtime(i).is_none_or(|ti| ti <= t))
}

/// The entries of a folder (or the path itself when it is not a folder), as inputs to [`fresh`].
pub fn entries(dir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd.flatten().map(|e| e.path()).collect(),
        Err(_) => vec![dir.to_path_buf()],
    }
}
