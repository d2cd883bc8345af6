//! The flight stage's readers: [`read`] takes the files (or folders) a user names and returns a
//! [`RawLog`], whatever their [`Format`]: gliderflight's .npy layout ([`npy`]), the Seaglider
//! basestation's netCDF ([`seaglider`]), CSV through a column mapping ([`csv`], [`FlightColumns`]),
//! or a tank campaign's onboard logs ([`tank`]).
//!
//! A file that cannot be read stops the reading when it is the only one; among several, it is
//! named in the log's left-out list and the others are read.

pub mod csv;
pub mod npy;
pub mod seaglider;
pub mod tank;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::flight::log::{LeftOut, RawLog, Record};

pub use self::csv::FlightColumns;

/// The format name of a tank campaign's logs (the reports read it to add their note on tanks).
pub const TANK_FORMAT: &str = "tank campaign logs";

/// The formats [`read`] knows, by file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// gliderflight's .npy layout.
    Npy,
    /// Seaglider basestation netCDF (.nc).
    Seaglider,
    /// CSV through a column mapping.
    Csv,
    /// A tank campaign folder (campaign.toml).
    Tank,
}

impl Format {
    /// The format of `path` by its name, or None.
    pub fn of(path: &Path) -> Option<Format> {
        if path.is_dir() && path.join("campaign.toml").is_file() {
            return Some(Format::Tank);
        }
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "npy" => Some(Format::Npy),
            "nc" | "nc4" | "cdf" => Some(Format::Seaglider),
            "csv" => Some(Format::Csv),
            _ => None,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Format::Npy => "gliderflight .npy",
            Format::Seaglider => "Seaglider basestation netCDF",
            Format::Csv => "CSV",
            Format::Tank => "tank campaign logs",
        }
    }
}

/// How to read what the files do not say.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// The column mapping of CSV logs.
    pub columns: Option<FlightColumns>,
    /// Gravity, for a buoyancy logged in grams (m/s^2).
    pub gravity_m_s2: f64,
    /// The tank campaign's wing set (a campaign of several).
    pub wing: Option<String>,
}

/// The files `paths` name: folders (other than a tank campaign's) stand for the files in them
/// that [`Format::of`] knows, in name order.
fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() && Format::of(p) != Some(Format::Tank) {
            let mut inside: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| Error::io(p, "cannot list", e))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| f.is_file() && Format::of(f).is_some())
                .collect();
            inside.sort();
            if inside.is_empty() {
                return Err(Error::file(p, "no .npy, .nc or .csv file in this folder"));
            }
            out.extend(inside);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Reads every file of `paths` (all of one format) into records.
pub fn read(paths: &[PathBuf], opts: &ReadOptions) -> Result<RawLog> {
    let files = expand(paths)?;
    let first = files.first().ok_or_else(|| Error::input("no log file given"))?;
    let format = Format::of(first).ok_or_else(|| {
        Error::file(
            first,
            "unknown kind of log: give a .npy (gliderflight), .nc (Seaglider), .csv (with a column \
             mapping) or a tank campaign folder",
        )
    })?;
    if let Some(other) = files.iter().find(|f| Format::of(f) != Some(format)) {
        return Err(Error::file(
            other,
            format!(
                "not of the first file's kind ({}): give logs of one kind",
                format.describe()
            ),
        ));
    }
    if format == Format::Tank {
        return tank::read(&files, opts);
    }
    if format == Format::Csv && opts.columns.is_none() {
        return Err(Error::parameter(
            "columns",
            "a CSV log needs a column mapping (a TOML file naming its columns and units)",
        ));
    }
    let mut log = RawLog {
        format: format.describe().to_string(),
        ..RawLog::default()
    };
    for f in &files {
        match read_one(f, format, opts) {
            Ok((record, dropped)) => {
                if dropped > 0 {
                    log.warnings.push(format!(
                        "{}: {dropped} samples without a time or a pressure left out",
                        f.display()
                    ));
                }
                if log.glider.is_none() && format == Format::Seaglider {
                    log.glider = Some(seaglider::glider(f)?);
                }
                log.records.push(record);
            }
            Err(e) if files.len() > 1 => log.left_out.push(LeftOut {
                dive: f.display().to_string(),
                reason: e.chain(),
            }),
            Err(e) => return Err(e),
        }
    }
    if log.records.is_empty() {
        let reasons: Vec<String> = log.left_out.iter().map(|l| l.reason.clone()).collect();
        return Err(Error::input(format!("no file could be read: {}", reasons.join("; "))));
    }
    Ok(log)
}

fn read_one(f: &Path, format: Format, opts: &ReadOptions) -> Result<(Record, usize)> {
    match format {
        Format::Npy => npy::read(f),
        Format::Seaglider => seaglider::read(f),
        Format::Csv => {
            let columns = opts.columns.as_ref().expect("checked by read");
            self::csv::read(f, columns, opts.gravity_m_s2).map_err(|e| e.in_file(f))
        }
        Format::Tank => unreachable!("tank campaigns are read whole"),
    }
}
