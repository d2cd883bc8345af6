//! A glider log as CSV, through a column mapping ([`FlightColumns`], a TOML file like
//! campaign.toml's `[log]` table): names and units of time, pressure or depth, pitch and, where
//! logged, density, temperature, pumped volume, buoyancy, a measured speed and dive numbers.
//!
//! ```toml
//! time = "time"            # s (time_unit: s, ms, min)
//! pressure = "pressure"    # pressure_unit: Pa, kPa, mbar, dbar (default), bar
//! pitch = "pitch"          # pitch_unit: deg (default), rad
//! density = "rho"          # kg/m^3
//! pumped = "vbd"           # pumped_unit: cc (default), l, m^3
//! speed = "adcp_speed"     # speed_unit: m/s (default), cm/s
//! dive = "dive"            # a new dive where the number changes; without it, dives are cut at their top turns
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::flight::log::{DiveCut, Record, Sample};
use crate::units::{factor, Dim};

/// Which CSV column holds what, and in which unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightColumns {
    /// The time column.
    pub time: String,
    /// s, ms or min.
    #[serde(default = "unit_s")]
    pub time_unit: String,
    /// Sea pressure (give it, or `depth`, or both).
    pub pressure: Option<String>,
    /// Pa, kPa, mbar, dbar or bar.
    #[serde(default = "unit_dbar")]
    pub pressure_unit: String,
    /// Depth (m, cm, mm).
    pub depth: Option<String>,
    /// The depth's unit.
    #[serde(default = "unit_m")]
    pub depth_unit: String,
    /// Pitch, nose up positive.
    pub pitch: String,
    /// deg or rad.
    #[serde(default = "unit_deg")]
    pub pitch_unit: String,
    /// In-situ density (kg/m^3).
    pub density: Option<String>,
    /// Temperature (deg C).
    pub temperature: Option<String>,
    /// The buoyancy engine's volume.
    pub pumped: Option<String>,
    /// cc, cm3, ml, l or m^3.
    #[serde(default = "unit_cc")]
    pub pumped_unit: String,
    /// Net buoyancy, positive up, where the log gives it.
    pub buoyancy: Option<String>,
    /// g or kg (a mass, times g) or N.
    #[serde(default = "unit_g")]
    pub buoyancy_unit: String,
    /// A speed through the water measured by another instrument (an ADCP).
    pub speed: Option<String>,
    /// m/s, cm/s or mm/s.
    #[serde(default = "unit_m_s")]
    pub speed_unit: String,
    /// Dive numbers: a new dive starts where the number changes.
    pub dive: Option<String>,
}

fn unit_s() -> String {
    "s".into()
}
fn unit_dbar() -> String {
    "dbar".into()
}
fn unit_m() -> String {
    "m".into()
}
fn unit_deg() -> String {
    "deg".into()
}
fn unit_cc() -> String {
    "cc".into()
}
fn unit_g() -> String {
    "g".into()
}
fn unit_m_s() -> String {
    "m/s".into()
}

impl FlightColumns {
    /// Reads a mapping file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path)?;
        toml::from_str(&text).map_err(|e| Error::toml(path, e))
    }
}

/// The unit factors of a mapping, checked; the error names the mapping's key.
struct Factors {
    time: f64,
    pressure: f64,
    depth: f64,
    pitch: f64,
    pumped: f64,
    buoyancy: f64,
    speed: f64,
}

fn factors(c: &FlightColumns, gravity: f64) -> Result<Factors> {
    let get = |dim: Dim, key: &str, unit: &str| {
        factor(dim, unit).ok_or_else(|| Error::input(format!("{key} = {unit:?} is not a {dim} unit")))
    };
    let buoyancy = match c.buoyancy_unit.as_str() {
        "N" => 1.0,
        u => get(Dim::Mass, "buoyancy_unit", u)? * gravity,
    };
    Ok(Factors {
        time: get(Dim::Time, "time_unit", &c.time_unit)?,
        pressure: get(Dim::Pressure, "pressure_unit", &c.pressure_unit)?,
        depth: get(Dim::Length, "depth_unit", &c.depth_unit)?,
        pitch: get(Dim::Angle, "pitch_unit", &c.pitch_unit)?,
        pumped: get(Dim::Volume, "pumped_unit", &c.pumped_unit)?,
        buoyancy,
        speed: get(Dim::Speed, "speed_unit", &c.speed_unit)?,
    })
}

/// Reads one CSV log through `columns` (`gravity` turns a buoyancy in grams into newtons); the
/// second value counts rows left out for a missing time or pressure (a missing pitch is kept, and
/// masked).
pub fn read(path: &Path, columns: &FlightColumns, gravity: f64) -> Result<(Record, usize)> {
    if columns.pressure.is_none() && columns.depth.is_none() {
        return Err(Error::input("the column mapping names neither `pressure` nor `depth`"));
    }
    let f = factors(columns, gravity)?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| Error::csv(path, e))?;
    let headers = rdr.headers().map_err(|e| Error::csv(path, e))?.clone();
    let find = |name: &Option<String>, key: &str| -> Result<Option<usize>> {
        let Some(n) = name else { return Ok(None) };
        headers.iter().position(|h| h == n).map(Some).ok_or_else(|| {
            Error::line(
                path,
                1,
                format!(
                    "no column {n:?} (the mapping's {key}); the columns are {:?}",
                    headers.iter().collect::<Vec<_>>()
                ),
            )
        })
    };
    let col = Columns {
        time: find(&Some(columns.time.clone()), "time")?.expect("named"),
        pressure: find(&columns.pressure, "pressure")?,
        depth: find(&columns.depth, "depth")?,
        pitch: find(&Some(columns.pitch.clone()), "pitch")?.expect("named"),
        density: find(&columns.density, "density")?,
        temperature: find(&columns.temperature, "temperature")?,
        pumped: find(&columns.pumped, "pumped")?,
        buoyancy: find(&columns.buoyancy, "buoyancy")?,
        speed: find(&columns.speed, "speed")?,
        dive: find(&columns.dive, "dive")?,
    };
    let mut samples: Vec<Sample> = Vec::new();
    let mut dives: Vec<String> = Vec::new();
    let mut dropped = 0;
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::csv(path, e))?;
        let cell = |c: Option<usize>, k: f64| -> Result<f64> {
            let Some(c) = c else { return Ok(f64::NAN) };
            let text = rec.get(c).unwrap_or("");
            if text.is_empty() || text.eq_ignore_ascii_case("nan") {
                return Ok(f64::NAN);
            }
            text.parse::<f64>().map(|v| v * k).map_err(|_| {
                Error::line(
                    path,
                    line,
                    format!("{:?} is not a number (column {:?})", text, &headers[c]),
                )
            })
        };
        let mut s = Sample::new(
            cell(Some(col.time), f.time)?,
            cell(col.pressure, f.pressure)?,
            cell(Some(col.pitch), f.pitch)?,
        );
        s.depth_m = cell(col.depth, f.depth)?;
        s.density_kg_m3 = cell(col.density, 1.0)?;
        s.temperature_c = cell(col.temperature, 1.0)?;
        s.pumped_m3 = if col.pumped.is_some() {
            cell(col.pumped, f.pumped)?
        } else {
            0.0
        };
        s.logged_buoyancy_n = cell(col.buoyancy, f.buoyancy)?;
        s.measured_speed_m_s = cell(col.speed, f.speed)?;
        let has_depth = s.pressure_pa.is_finite() || s.depth_m.is_finite();
        if !(s.t_s.is_finite() && has_depth && s.pumped_m3.is_finite()) {
            dropped += 1;
            continue;
        }
        if let Some(prev) = samples.last() {
            if s.t_s <= prev.t_s {
                return Err(Error::line(
                    path,
                    line,
                    format!("time goes backwards ({} s after {} s)", s.t_s, prev.t_s),
                ));
            }
        }
        if let Some(c) = col.dive {
            dives.push(rec.get(c).unwrap_or("").to_string());
        }
        samples.push(s);
    }
    if samples.len() < 3 {
        return Err(Error::file(
            path,
            "fewer than 3 rows have a time and a pressure or depth",
        ));
    }
    let cut = if col.dive.is_some() {
        let starts = (0..dives.len())
            .filter(|&i| i == 0 || dives[i] != dives[i - 1])
            .collect();
        DiveCut::Starts(starts)
    } else {
        DiveCut::AtTurns
    };
    Ok((Record::from_file(path, samples, cut), dropped))
}

/// The column indices a mapping names.
struct Columns {
    time: usize,
    pressure: Option<usize>,
    depth: Option<usize>,
    pitch: usize,
    density: Option<usize>,
    temperature: Option<usize>,
    pumped: Option<usize>,
    buoyancy: Option<usize>,
    speed: Option<usize>,
    dive: Option<usize>,
}
