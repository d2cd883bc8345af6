//! The one error type of the library: every error says where (file, trial, frame or line) and what.

use std::path::{Path, PathBuf};

/// An error that names what it is about.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Something wrong with a file: it cannot be read, parsed, or holds a bad value.
    #[error("{}: {msg}", path.display())]
    File { path: PathBuf, msg: String },
    /// Bad input that is not tied to one file (command-line values, impossible requests).
    #[error("{0}")]
    Input(String),
}

impl Error {
    pub fn file(path: &Path, msg: impl Into<String>) -> Self {
        Error::File { path: path.to_path_buf(), msg: msg.into() }
    }
    /// Same as [`Error::file`]; used where the cause is the file system rather than the content.
    pub fn io(path: &Path, msg: impl Into<String>) -> Self {
        Self::file(path, msg)
    }
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }
}

pub type Result<T> = std::result::Result<T, Error>;
