//! The one error type of the library, [`Error`]: every error says where (file, line, trial or frame)
//! and what, and keeps the error it came from as its [`source`](std::error::Error::source), so
//! that io, OpenCV, polars, csv, netCDF, TOML and JSON causes are never flattened into text too early.
//!
//! The variants that wrap another library's error (io, TOML, JSON, CSV, polars, netCDF, OpenCV) say it in
//! their message and keep it as their source; the variants that add context to one of glidelab's
//! own errors (trial, frame, context) say only the context. [`Error::chain`] gives the whole
//! story in one line, for places that keep an error as text (status.json, the report), and
//! `glidelab` prints the same.

use std::path::{Path, PathBuf};

/// An error that names what it is about.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Something wrong with a file's content: a bad value, a missing key, too few rows.
    #[error("{}: {msg}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        msg: String,
    },
    /// A problem on one line (or row) of a file.
    #[error("{}: line {line}: {msg}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// What is wrong there.
        msg: String,
    },
    /// The file system refused: a file that cannot be read, created, written or moved into place.
    #[error("{}: {what}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What could not be done ("cannot read", "cannot create").
        what: &'static str,
        /// The file system's error.
        #[source]
        source: std::io::Error,
    },
    /// A TOML file that does not parse or does not fit its schema.
    #[error("{}: {}", path.display(), source.to_string().trim_end())]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's error (it names the key and line).
        #[source]
        source: toml::de::Error,
    },
    /// A netCDF file the netCDF library could not read (or a variable it could not read in it).
    #[error("{}: {what}: {source}", path.display())]
    NetCdf {
        /// The file.
        path: PathBuf,
        /// What could not be read ("cannot open", "variable \"ctd_pressure\"").
        what: String,
        /// The library's error.
        #[source]
        source: netcdf::Error,
    },
    /// A JSON document that does not parse or does not fit its type.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A CSV file that cannot be read or does not fit its row type.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The reader's error (it names the line).
        #[source]
        source: csv::Error,
    },
    /// A table operation of polars (reading, writing, grouping) with what it was doing.
    #[error("{context}: {source}")]
    Polars {
        /// What was being done, with the file.
        context: String,
        /// Polars' error.
        #[source]
        source: polars::prelude::PolarsError,
    },
    /// A figure that plotters could not draw.
    #[error("{}: cannot draw the figure: {source}", path.display())]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// The drawing backend's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An OpenCV call failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// Something that went wrong in one trial of a campaign.
    #[error("trial {trial}")]
    Trial {
        /// The trial's identifier.
        trial: String,
        /// What went wrong in it.
        #[source]
        source: Box<Error>,
    },
    /// An error with more context in front of it ("log data/t01.csv", "the least-squares fit").
    #[error("{context}")]
    Context {
        /// What was being done.
        context: String,
        /// What went wrong.
        #[source]
        source: Box<Error>,
    },
    /// A value of a named parameter that cannot be used: a field of an options or request type
    /// (`fps`, `trials`, `camera_view`), or a key of a file. The message may name other
    /// parameters in backticks; a front end can show them under its own names (the command line
    /// shows its flags, see [`Error::chain_naming`]).
    #[error("`{name}`: {msg}")]
    Parameter {
        /// The parameter's name (the field's or the key's).
        name: String,
        /// What is wrong with its value.
        msg: String,
    },
    /// A numerical failure: a singular matrix, a fit that does not converge, a decomposition
    /// that fails.
    #[error("{0}")]
    Numerical(String),
    /// Bad input that is not tied to one file or parameter (impossible requests).
    #[error("{0}")]
    Input(String),
}

impl Error {
    /// Something wrong with the content of the file `path`.
    pub fn file(path: &Path, msg: impl Into<String>) -> Self {
        Error::File {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }
    /// Something wrong on line `line` of the file `path`.
    pub fn line(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Error::Line {
            path: path.to_path_buf(),
            line,
            msg: msg.into(),
        }
    }
    /// A file-system error on `path` while doing `what` ("cannot read", "cannot create").
    pub fn io(path: &Path, what: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            what,
            source,
        }
    }
    /// The netCDF library could not do `what` with the file `path`.
    pub fn netcdf(path: &Path, what: impl Into<String>, source: netcdf::Error) -> Self {
        Error::NetCdf {
            path: path.to_path_buf(),
            what: what.into(),
            source,
        }
    }
    /// The TOML file `path` does not parse or fit its schema.
    pub fn toml(path: &Path, source: toml::de::Error) -> Self {
        Error::Toml {
            path: path.to_path_buf(),
            source,
        }
    }
    /// The JSON file `path` does not parse or fit its type.
    pub fn json(path: &Path, source: serde_json::Error) -> Self {
        Error::Json {
            path: path.to_path_buf(),
            source,
        }
    }
    /// The CSV file `path` cannot be read or does not fit its row type.
    pub fn csv(path: &Path, source: csv::Error) -> Self {
        Error::Csv {
            path: path.to_path_buf(),
            source,
        }
    }
    /// A polars operation failed while doing `context`.
    pub fn polars(context: impl Into<String>, source: polars::prelude::PolarsError) -> Self {
        Error::Polars {
            context: context.into(),
            source,
        }
    }
    /// Bad input not tied to one file or parameter.
    pub fn input(msg: impl Into<String>) -> Self {
        Error::Input(msg.into())
    }
    /// A bad value of the parameter `name` (see [`Error::Parameter`]).
    pub fn parameter(name: &str, msg: impl Into<String>) -> Self {
        Error::Parameter {
            name: name.to_string(),
            msg: msg.into(),
        }
    }
    /// A numerical failure (see [`Error::Numerical`]).
    pub fn numerical(msg: impl Into<String>) -> Self {
        Error::Numerical(msg.into())
    }
    /// This error as the cause of something that went wrong in trial `trial`.
    pub(crate) fn in_trial(self, trial: &str) -> Self {
        Error::Trial {
            trial: trial.to_string(),
            source: Box::new(self),
        }
    }
    /// This error with `context` in front of it.
    pub fn context(self, context: impl Into<String>) -> Self {
        Error::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }

    /// This error as one about the file `path`: a bare message gets the path in front; an error
    /// that names its file already is kept; anything else gets the path as context.
    pub(crate) fn in_file(self, path: &Path) -> Self {
        match self {
            Error::Input(msg) => Error::file(path, msg),
            e @ (Error::File { .. }
            | Error::Line { .. }
            | Error::Io { .. }
            | Error::NetCdf { .. }
            | Error::Toml { .. }
            | Error::Json { .. }
            | Error::Csv { .. }) => e,
            other => other.context(path.display().to_string()),
        }
    }

    /// [`Error::chain`] with every parameter named in backticks (`` `fps` ``) shown as `rename`
    /// gives it (a command line shows its flag, `--fps`); names it returns None for stay as they are.
    pub fn chain_naming(&self, rename: impl Fn(&str) -> Option<String>) -> String {
        let text = self.chain();
        let mut out = String::with_capacity(text.len());
        let mut rest = text.as_str();
        while let Some(open) = rest.find('`') {
            let Some(len) = rest[open + 1..].find('`') else { break };
            let name = &rest[open + 1..open + 1 + len];
            out.push_str(&rest[..open]);
            match rename(name) {
                Some(shown) => out.push_str(&shown),
                None => out.push_str(&rest[open..open + len + 2]),
            }
            rest = &rest[open + len + 2..];
        }
        out.push_str(rest);
        out
    }

    /// The error and its causes in one line, "what: why: why", for errors kept as text.
    pub fn chain(&self) -> String {
        let mut s = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            let text = c.to_string();
            let text = text.trim_end();
            // A wrapped library error is already part of its wrapper's message.
            if !text.is_empty() && !s.ends_with(text) {
                s.push_str(": ");
                s.push_str(text);
            }
            cause = c.source();
        }
        s
    }
}

/// A path as OpenCV takes it (UTF-8 text); a path that is not UTF-8 is an error naming it,
/// never an empty string.
pub(crate) fn utf8(path: &Path) -> Result<&str> {
    path.to_str().ok_or_else(|| {
        Error::file(
            path,
            "the path is not valid UTF-8, which OpenCV needs; rename the file or folder",
        )
    })
}

/// glidelab's result: a value, or an [`Error`] that names what it is about.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_names_every_cause() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory");
        let e = Error::io(Path::new("logs/t01.csv"), "cannot read", io)
            .context("log of the descent")
            .in_trial("t01");
        assert_eq!(
            e.chain(),
            "trial t01: log of the descent: logs/t01.csv: cannot read: No such file or directory"
        );
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn a_front_end_shows_parameters_under_its_own_names() {
        let e = Error::parameter("fps", "-3: the frame rate must be positive").in_trial("t01");
        assert_eq!(e.chain(), "trial t01: `fps`: -3: the frame rate must be positive");
        let flags = |n: &str| (n == "fps").then(|| "--fps".to_string());
        assert_eq!(
            e.chain_naming(flags),
            "trial t01: --fps: -3: the frame rate must be positive"
        );
        let other = Error::input("`glidelab batch` writes the tracks; give `tank_depth_m`");
        assert_eq!(
            other.chain_naming(flags),
            "`glidelab batch` writes the tracks; give `tank_depth_m`"
        );
    }

    #[cfg(unix)]
    #[test]
    fn a_path_that_is_not_utf8_is_named_not_emptied() {
        use std::os::unix::ffi::OsStrExt;
        let p = Path::new(std::ffi::OsStr::from_bytes(b"videos/tri\xffal.avi"));
        let e = utf8(p).unwrap_err().to_string();
        assert!(e.contains("tri") && e.contains("not valid UTF-8"), "{e}");
    }
}
