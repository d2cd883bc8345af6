//! A glider's log as the flight stage holds it: a [`FlightLog`] of [`Record`]s (continuous
//! stretches of [`Sample`]s, one per file or trial) cut into [`Dive`]s, with the depth rate
//! measured from the pressure or depth ([`finish`]).
//!
//! The readers ([`super::read`]) fill the samples in SI units; [`finish`] checks that the numbers
//! can be what they claim (units), computes depth and the measured depth rate, and cuts dives at
//! the top turning points.

use std::ops::Range;

use serde::Serialize;

pub use crate::artifact::LeftOut;
use crate::error::{Error, Result};
use crate::model::flight::{Conditions, FlightGlider};

/// One log sample, in SI units. Missing measurements are NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time (s, the log's clock).
    pub t_s: f64,
    /// Sea pressure (gauge, Pa).
    pub pressure_pa: f64,
    /// Depth (m): the log's own where it has one, else pressure / (rho0 g).
    pub depth_m: f64,
    /// Pitch, nose up positive (rad).
    pub pitch_rad: f64,
    /// In-situ density (kg/m^3).
    pub density_kg_m3: f64,
    /// Temperature (deg C).
    pub temperature_c: f64,
    /// Volume the buoyancy engine has added (m^3; zero where the log has no engine).
    pub pumped_m3: f64,
    /// Net buoyancy the log itself gives (N, positive up).
    pub logged_buoyancy_n: f64,
    /// Speed through the water measured by another instrument (an ADCP; m/s).
    pub measured_speed_m_s: f64,
    /// A peer tool's modelled speed in the file, for comparison (the basestation's `speed`; m/s).
    pub peer_speed_m_s: f64,
    /// Measured vertical speed of the glider, positive up: minus the depth rate (m/s).
    pub depth_rate_up_m_s: f64,
}

impl Sample {
    /// A sample at time `t_s`, pressure `pressure_pa` and pitch `pitch_rad`, every other
    /// measurement missing.
    pub fn new(t_s: f64, pressure_pa: f64, pitch_rad: f64) -> Self {
        Sample {
            t_s,
            pressure_pa,
            depth_m: f64::NAN,
            pitch_rad,
            density_kg_m3: f64::NAN,
            temperature_c: f64::NAN,
            pumped_m3: 0.0,
            logged_buoyancy_n: f64::NAN,
            measured_speed_m_s: f64::NAN,
            peer_speed_m_s: f64::NAN,
            depth_rate_up_m_s: f64::NAN,
        }
    }

    /// What the model needs of this sample.
    pub fn conditions(&self) -> Conditions {
        Conditions {
            pressure_pa: self.pressure_pa,
            pitch_rad: self.pitch_rad,
            density_kg_m3: self.density_kg_m3,
            temperature_c: self.temperature_c,
            pumped_m3: self.pumped_m3,
        }
    }
}

/// A continuous stretch of a log (one file, or one trial of a tank campaign).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// Where it came from (a file name, or a trial).
    pub name: String,
    /// Its samples, in time order.
    pub samples: Vec<Sample>,
    /// How the record is cut into dives.
    pub cut: DiveCut,
    /// Whether the dynamics hold the glider still near the surface (a sea glider between dives;
    /// a tank trial starts below the surface and is not held).
    pub surface_hold: bool,
}

impl Record {
    /// A record read from the file `path`, named by its file name, held at the surface as a sea
    /// glider's.
    pub fn from_file(path: &std::path::Path, samples: Vec<Sample>, cut: DiveCut) -> Self {
        let name = path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        Record {
            name,
            samples,
            cut,
            surface_hold: true,
        }
    }
}

/// How a record is cut into dives.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum DiveCut {
    /// The record is one dive (a Seaglider file, a tank trial).
    Whole,
    /// At the top turning points (a log of many dives without dive numbers).
    AtTurns,
    /// Where the log's dive numbers change: the first sample of each dive.
    Starts(Vec<usize>),
}

/// One dive: a descent and the climb after it, between two top turning points of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dive {
    /// Its name in reports (`dive 3`, a file name, a trial).
    pub name: String,
    /// The record it is part of.
    pub record: usize,
    /// Its samples in the record.
    pub range: Range<usize>,
    /// Its deepest depth (m).
    pub max_depth_m: f64,
}

/// A log ready to fly: records cut into dives, every sample with its depth and depth rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightLog {
    /// What was read, in words (`gliderflight .npy`, `Seaglider netCDF`, ...).
    pub format: String,
    /// The records.
    pub records: Vec<Record>,
    /// The dives, in time order.
    pub dives: Vec<Dive>,
    /// Dives and files left out, with why.
    pub left_out: Vec<LeftOut>,
    /// What did not stop the reading (rows dropped), each naming its file.
    pub warnings: Vec<String>,
}

impl FlightLog {
    /// The samples of dive `d`.
    pub fn samples(&self, d: &Dive) -> &[Sample] {
        &self.records[d.record].samples[d.range.clone()]
    }
}

/// What a reader hands over: records whose samples lack depth rates, the glider its files
/// describe (a Seaglider's constants), and warnings.
#[derive(Debug, Clone, Default)]
pub struct RawLog {
    /// What was read, in words.
    pub format: String,
    /// The records as read.
    pub records: Vec<Record>,
    /// The glider the files describe, where they do.
    pub glider: Option<FlightGlider>,
    /// Problems that did not stop the reading.
    pub warnings: Vec<String>,
    /// Files or dives the reader could not use.
    pub left_out: Vec<LeftOut>,
}

/// The deepest a glider goes (m): deeper than the deepest ocean means a unit is wrong.
pub const DEEPEST_M: f64 = 11_000.0;
/// A record whose depth spans less than this (m) never dives.
pub const MIN_DIVE_M: f64 = 0.05;
/// Plausible in-situ densities of water (kg/m^3).
pub const DENSITY_RANGE_KG_M3: (f64, f64) = (950.0, 1100.0);
/// A dive's top turning points are where the depth has risen and then fallen again by this share of
/// the record's depth range (hysteresis: small wiggles are not turns).
pub const TURN_SHARE: f64 = 0.2;
/// The most of the hull's volume the buoyancy engine can move: more means a unit is wrong.
pub const MAX_PUMPED_SHARE: f64 = 0.1;

/// Checks the units, computes depth and depth rate, and cuts the records into dives.
pub fn finish(raw: RawLog, glider: &FlightGlider) -> Result<FlightLog> {
    let several = raw.records.len() > 1;
    let mut left_out = raw.left_out;
    let mut records = Vec::with_capacity(raw.records.len());
    for mut r in raw.records {
        match check_units(&r, glider) {
            Ok(()) => {}
            Err(e) if several => {
                left_out.push(LeftOut {
                    dive: r.name.clone(),
                    reason: e.chain(),
                });
                continue;
            }
            Err(e) => return Err(e),
        }
        fill_depth(&mut r, glider);
        fill_depth_rate(&mut r);
        records.push(r);
    }
    if records.is_empty() {
        let reasons: Vec<String> = left_out.iter().map(|l| l.reason.clone()).collect();
        return Err(Error::input(format!("no record can be flown: {}", reasons.join("; "))));
    }
    let mut dives = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let n = r.samples.len();
        let ranges = match &r.cut {
            DiveCut::Whole => std::iter::once(0..n).collect(),
            DiveCut::AtTurns => cut_dives(&r.samples),
            DiveCut::Starts(starts) => starts
                .iter()
                .zip(starts.iter().skip(1).chain([&n]))
                .map(|(&a, &b)| a..b)
                .collect(),
        };
        let whole = r.cut == DiveCut::Whole;
        for (k, range) in ranges.into_iter().enumerate() {
            let name = match (whole, records.len()) {
                (true, _) => r.name.clone(),
                (false, 1) => format!("dive {}", k + 1),
                (false, _) => format!("{} dive {}", r.name, k + 1),
            };
            if range.len() < 3 {
                let reason = format!("only {} samples", range.len());
                left_out.push(LeftOut { dive: name, reason });
                continue;
            }
            let max_depth_m = r.samples[range.clone()]
                .iter()
                .map(|s| s.depth_m)
                .fold(f64::NEG_INFINITY, f64::max);
            dives.push(Dive {
                name,
                record: i,
                range,
                max_depth_m,
            });
        }
    }
    Ok(FlightLog {
        format: raw.format,
        records,
        dives,
        left_out,
        warnings: raw.warnings,
    })
}

/// The checks that catch a wrong unit or an unusable series, naming the record and the quantity.
fn check_units(r: &Record, g: &FlightGlider) -> Result<()> {
    let bad = |what: &str, msg: String| Error::input(format!("{}: {what}: {msg}", r.name));
    let finite = |f: fn(&Sample) -> f64| r.samples.iter().map(f).filter(|v| v.is_finite());
    if finite(|s| s.pitch_rad).next().is_none() {
        return Err(bad("pitch", "every value is missing".into()));
    }
    let max_pitch = finite(|s| s.pitch_rad.abs()).fold(0.0, f64::max);
    if max_pitch > std::f64::consts::FRAC_PI_2 + 1e-6 {
        return Err(bad(
            "pitch",
            format!("reaches {max_pitch:.3} rad, more than vertical: degrees read as radians?"),
        ));
    }
    let depth = |s: &Sample| {
        if s.depth_m.is_finite() {
            s.depth_m
        } else {
            g.depth_m(s.pressure_pa)
        }
    };
    let (lo, hi) = r
        .samples
        .iter()
        .map(depth)
        .filter(|d| d.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| (a.min(d), b.max(d)));
    if !(hi > lo) {
        return Err(bad("pressure", "every value is missing".into()));
    }
    if hi > DEEPEST_M {
        return Err(bad(
            "pressure",
            format!("reaches {hi:.0} m, deeper than the deepest ocean: a pressure in Pa or dbar read as bar?"),
        ));
    }
    if hi - lo < MIN_DIVE_M {
        return Err(bad(
            "pressure",
            format!("never dives: the depth stays between {lo:.3} and {hi:.3} m (a pressure in bar read as Pa?)"),
        ));
    }
    let (dlo, dhi) = DENSITY_RANGE_KG_M3;
    if let Some(d) = finite(|s| s.density_kg_m3).find(|d| !(dlo..=dhi).contains(d)) {
        return Err(bad(
            "density",
            format!("{d} kg/m^3 is not water's density (expected {dlo} to {dhi}: g/cm^3 or sigma read as kg/m^3?)"),
        ));
    }
    let pumped = finite(|s| s.pumped_m3.abs()).fold(0.0, f64::max);
    if pumped > MAX_PUMPED_SHARE * g.hull.volume_m3 {
        return Err(bad(
            "pumped volume",
            format!(
                "reaches {pumped:.3e} m^3, over {:.0} % of the hull's {:.3e} m^3: cc read as m^3?",
                100.0 * MAX_PUMPED_SHARE,
                g.hull.volume_m3
            ),
        ));
    }
    Ok(())
}

/// Depth from pressure where the log gives none, and pressure from depth where it gives only
/// depth.
fn fill_depth(r: &mut Record, g: &FlightGlider) {
    let rho_g = g.environment.reference_density_kg_m3 * g.environment.gravity_m_s2;
    for s in &mut r.samples {
        if !s.depth_m.is_finite() {
            s.depth_m = g.depth_m(s.pressure_pa);
        } else if !s.pressure_pa.is_finite() {
            s.pressure_pa = s.depth_m * rho_g;
        }
    }
}

/// The measured vertical speed, positive up: minus the time derivative of depth by central
/// differences (one-sided at the ends), as numpy's gradient takes it.
fn fill_depth_rate(r: &mut Record) {
    let n = r.samples.len();
    let (t, z): (Vec<f64>, Vec<f64>) = r.samples.iter().map(|s| (s.t_s, s.depth_m)).unzip();
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        r.samples[i].depth_rate_up_m_s = if b > a {
            -(z[b] - z[a]) / (t[b] - t[a])
        } else {
            f64::NAN
        };
    }
}

/// The dives of a record: from one top turning point to the next, a turn being where the depth
/// has gone down and come back up by [`TURN_SHARE`] of the record's depth range.
fn cut_dives(samples: &[Sample]) -> Vec<Range<usize>> {
    let z: Vec<f64> = samples.iter().map(|s| s.depth_m).collect();
    let (lo, hi) = z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let h = TURN_SHARE * (hi - lo);
    let mut tops = vec![0];
    let (mut descending, mut extreme) = (true, 0usize);
    for (i, &d) in z.iter().enumerate() {
        if !d.is_finite() {
            continue;
        }
        if descending {
            if d > z[extreme] {
                extreme = i;
            } else if z[extreme] - d > h {
                descending = false;
                extreme = i;
            }
        } else if d < z[extreme] {
            extreme = i;
        } else if d - z[extreme] > h {
            tops.push(extreme);
            descending = true;
            extreme = i;
        }
    }
    tops.push(samples.len());
    tops.dedup();
    tops.windows(2).map(|w| w[0]..w[1]).filter(|r| !r.is_empty()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yos_are_cut_at_their_top_turns() {
        // Three dives to 40 m, 1 s apart, each 100 s down and 100 s up, with a small wiggle.
        let samples: Vec<Sample> = (0..600)
            .map(|i| {
                let k = i % 200;
                let z = if k < 100 {
                    0.4 * k as f64
                } else {
                    0.4 * (200 - k) as f64
                };
                let mut s = Sample::new(i as f64, 0.0, -0.4);
                s.depth_m = z + if k == 50 { -1.0 } else { 0.0 };
                s
            })
            .collect();
        let cuts = cut_dives(&samples);
        assert_eq!(cuts, vec![0..200, 200..400, 400..600]);
    }
}
