//! The glider's onboard log: reading it through campaign.toml's column mapping ([`LogMapping`],
//! the `[log]` table) into an [`OnboardLog`] of [`LogSample`]s ([`read_log`]), and aligning its
//! clock with the video's by matching depths ([`align`], giving an
//! [`Alignment`]).

use std::path::Path;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};

use crate::artifact::{Alignment, Quality, TrackRow};
use crate::error::{Error, Result};
use crate::units::{self, Dim};

/// Which column of an onboard log holds what, and in which unit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogMapping {
    /// The time column.
    pub time: String,
    /// s or ms.
    #[serde(default = "unit_s")]
    pub time_unit: String,
    /// Pressure column (or give `depth`).
    pub pressure: Option<String>,
    /// Pa, kPa, mbar, bar or dbar.
    #[serde(default = "unit_pa")]
    pub pressure_unit: String,
    /// Gauge pressure (zero at the surface); otherwise absolute, and one standard atmosphere is taken off.
    #[serde(default = "yes")]
    pub pressure_is_gauge: bool,
    /// Depth column, when the log holds depth rather than pressure.
    pub depth: Option<String>,
    /// m, cm or mm.
    #[serde(default = "unit_m")]
    pub depth_unit: String,
    /// The movable-mass actuator's column, if logged.
    pub actuator: Option<String>,
    /// mm, cm or m.
    #[serde(default = "unit_mm")]
    pub actuator_unit: String,
    /// The pump's column, if logged: non-zero while the pump runs.
    pub pump: Option<String>,
    /// The pitch column, if logged.
    pub pitch: Option<String>,
    /// deg or rad.
    #[serde(default = "unit_deg")]
    pub pitch_unit: String,
}

fn unit_s() -> String {
    "s".into()
}
fn unit_pa() -> String {
    "Pa".into()
}
fn unit_m() -> String {
    "m".into()
}
fn unit_mm() -> String {
    "mm".into()
}
fn unit_deg() -> String {
    "deg".into()
}
fn yes() -> bool {
    true
}

/// One standard atmosphere (Pa), taken off absolute pressures.
pub(crate) const ATMOSPHERE_PA: f64 = 101_325.0;

/// One log sample, in SI units and the log's own clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LogSample {
    /// CSV line the sample came from.
    pub line: usize,
    /// Time (s, the log's clock).
    pub t_s: f64,
    /// Depth (m), from pressure or a depth column.
    pub depth_m: Option<f64>,
    /// Movable-mass position (m).
    pub actuator_m: Option<f64>,
    /// The pump's state (non-zero while it runs).
    pub pump: Option<f64>,
    /// Pitch (deg).
    pub pitch_deg: Option<f64>,
}

/// An onboard log read through a [`LogMapping`]: its samples, with the lines they came from.
#[derive(Debug, Clone, Serialize)]
pub struct OnboardLog {
    /// The samples, in time order.
    pub samples: Vec<LogSample>,
    /// Problems that did not stop the reading (rows dropped, gaps), each naming its line.
    pub warnings: Vec<String>,
}

impl LogMapping {
    /// The mapping that `glidelab synth` writes (time_s, pressure_pa gauge, actuator_mm, pump_state, pitch_deg).
    pub fn standard() -> Self {
        LogMapping {
            time: "time_s".into(),
            time_unit: "s".into(),
            pressure: Some("pressure_pa".into()),
            pressure_unit: "Pa".into(),
            pressure_is_gauge: true,
            depth: None,
            depth_unit: "m".into(),
            actuator: Some("actuator_mm".into()),
            actuator_unit: "mm".into(),
            pump: Some("pump_state".into()),
            pitch: Some("pitch_deg".into()),
            pitch_unit: "deg".into(),
        }
    }
}

/// The factor of `unit` for a quantity of kind `dim`, from the one unit table ([`units::factor`]);
/// pitch stays in degrees here.
fn unit_factor(dim: Dim, unit: &str) -> Option<f64> {
    match dim {
        Dim::Angle => Some(units::factor(dim, unit)? / units::factor(dim, "deg")?),
        _ => units::factor(dim, unit),
    }
}

/// Reads an onboard log. `rho_g` is water density times gravity (from the glider file), for pressure
/// to depth. Missing columns, non-numeric cells and time going backwards are errors naming the
/// line; rows with NaN are dropped with a warning; gaps longer than three typical steps are warned
/// about and left as gaps (nothing is interpolated across them).
pub fn read_log(path: &Path, map: &LogMapping, rho_g: f64) -> Result<OnboardLog> {
    let bad_unit = |what: &str, u: &str| Error::file(path, format!("campaign.toml [log]: unknown {what} unit {u:?}"));
    let ft = unit_factor(Dim::Time, &map.time_unit).ok_or_else(|| bad_unit("time", &map.time_unit))?;
    let fp = unit_factor(Dim::Pressure, &map.pressure_unit).ok_or_else(|| bad_unit("pressure", &map.pressure_unit))?;
    let fd = unit_factor(Dim::Length, &map.depth_unit).ok_or_else(|| bad_unit("depth", &map.depth_unit))?;
    let fa = unit_factor(Dim::Length, &map.actuator_unit).ok_or_else(|| bad_unit("actuator", &map.actuator_unit))?;
    let fpitch = unit_factor(Dim::Angle, &map.pitch_unit).ok_or_else(|| bad_unit("pitch", &map.pitch_unit))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| Error::file(path, format!("cannot read the log: {e}")))?;
    let headers = rdr
        .headers()
        .map_err(|e| Error::file(path, format!("line 1: {e}")))?
        .clone();
    let find = |name: &Option<String>, role: &str| -> Result<Option<usize>> {
        match name {
            None => Ok(None),
            Some(n) => headers.iter().position(|h| h == n).map(Some).ok_or_else(|| {
                Error::file(
                    path,
                    format!(
                        "line 1: no column {n:?} (the {role} column campaign.toml names); the columns are {:?}",
                        headers.iter().collect::<Vec<_>>()
                    ),
                )
            }),
        }
    };
    let c_time = find(&Some(map.time.clone()), "time")?
        .ok_or_else(|| Error::file(path, "campaign.toml [log] names no time column"))?;
    let c_p = find(&map.pressure, "pressure")?;
    let c_d = find(&map.depth, "depth")?;
    if c_p.is_none() && c_d.is_none() {
        return Err(Error::file(
            path,
            "campaign.toml [log] names neither a pressure nor a depth column",
        ));
    }
    let c_a = find(&map.actuator, "actuator")?;
    let c_pump = find(&map.pump, "pump")?;
    let c_pitch = find(&map.pitch, "pitch")?;
    let mut samples: Vec<LogSample> = Vec::new();
    let mut warnings = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::file(path, format!("line {line}: {e}")))?;
        let cell = |c: Option<usize>, name: &str| -> Result<Option<f64>> {
            let Some(c) = c else { return Ok(None) };
            let s = rec.get(c).unwrap_or("");
            if s.is_empty() {
                return Ok(Some(f64::NAN));
            }
            s.parse::<f64>()
                .map(Some)
                .map_err(|_| Error::file(path, format!("line {line}: {name} {s:?} is not a number")))
        };
        let t = cell(Some(c_time), &map.time)?.unwrap_or(f64::NAN) * ft;
        let depth = match (c_d, c_p) {
            (Some(_), _) => cell(c_d, "depth")?.map(|d| d * fd),
            (None, Some(_)) => cell(c_p, "pressure")?.map(|p| {
                let p = p * fp;
                (if map.pressure_is_gauge { p } else { p - ATMOSPHERE_PA }) / rho_g
            }),
            (None, None) => None,
        };
        let s = LogSample {
            line,
            t_s: t,
            depth_m: depth,
            actuator_m: cell(c_a, "actuator")?.map(|v| v * fa),
            pump: cell(c_pump, "pump")?,
            pitch_deg: cell(c_pitch, "pitch")?.map(|v| v * fpitch),
        };
        let nan = [Some(s.t_s), s.depth_m, s.actuator_m, s.pump, s.pitch_deg]
            .iter()
            .flatten()
            .any(|v| !v.is_finite());
        if nan {
            warnings.push(format!(
                "{}: line {line}: a value is missing or NaN; the row is left out",
                path.display()
            ));
            continue;
        }
        if let Some(prev) = samples.last() {
            if s.t_s <= prev.t_s {
                return Err(Error::file(
                    path,
                    format!(
                        "line {line}: time goes backwards ({} s after {} s on line {})",
                        s.t_s, prev.t_s, prev.line
                    ),
                ));
            }
        }
        samples.push(s);
    }
    if samples.len() < 2 {
        return Err(Error::file(path, "fewer than two usable rows"));
    }
    let mut dts: Vec<f64> = samples.windows(2).map(|w| w[1].t_s - w[0].t_s).collect();
    let step = crate::stats::upper_median(&mut dts, f64::total_cmp).unwrap_or(f64::NAN);
    for w in samples.windows(2) {
        let dt = w[1].t_s - w[0].t_s;
        if dt > 3.0 * step {
            warnings.push(format!(
                "{}: lines {} to {}: a gap of {:.3} s ({:.0} times the usual step); not interpolated",
                path.display(),
                w[0].line,
                w[1].line,
                dt,
                dt / step
            ));
        }
    }
    Ok(OnboardLog { samples, warnings })
}

/// Video depth as a function of time, from the frames with a good position; None in gaps.
pub(crate) struct DepthTrack {
    t: Vec<f64>,
    z: Vec<f64>,
    max_gap: f64,
}

impl DepthTrack {
    pub fn new(rows: &[TrackRow]) -> Self {
        let good: Vec<&TrackRow> = rows.iter().filter(|r| r.quality == Quality::Ok).collect();
        let dt = if rows.len() > 1 {
            (rows[rows.len() - 1].t_s - rows[0].t_s) / (rows.len() - 1) as f64
        } else {
            1.0
        };
        DepthTrack {
            t: good.iter().map(|r| r.t_s).collect(),
            z: good.iter().map(|r| r.z_m.unwrap_or(f64::NAN)).collect(),
            max_gap: 3.5 * dt,
        }
    }
    pub fn at(&self, t: f64) -> Option<f64> {
        let i = self.t.partition_point(|&x| x <= t);
        if i == 0 || i >= self.t.len() {
            return None;
        }
        let (t0, t1) = (self.t[i - 1], self.t[i]);
        if t1 - t0 > self.max_gap {
            return None;
        }
        let a = (t - t0) / (t1 - t0);
        Some(self.z[i - 1] * (1.0 - a) + self.z[i] * a)
    }
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((*self.t.first()?, *self.t.last()?))
    }
}

/// Mean squared depth misfit for a clock model, with the best depth bias; None with too few overlaps.
fn misfit(log: &[(f64, f64)], video: &DepthTrack, offset: f64, drift_ppm: f64) -> Option<(f64, f64, usize)> {
    let scale = 1.0 + drift_ppm * 1e-6;
    let pairs: Vec<(f64, f64)> = log
        .iter()
        .filter_map(|&(t, d)| video.at((t - offset) / scale).map(|z| (d, z)))
        .collect();
    if pairs.len() < 10 {
        return None;
    }
    let n = pairs.len() as f64;
    let bias = pairs.iter().map(|(d, z)| d - z).sum::<f64>() / n;
    let ms = pairs.iter().map(|(d, z)| (d - z - bias).powi(2)).sum::<f64>() / n;
    Some((ms, bias, pairs.len()))
}

struct ClockFit<'a> {
    log: &'a [(f64, f64)],
    video: &'a DepthTrack,
    fit_drift: bool,
}

impl CostFunction for ClockFit<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        let drift = if self.fit_drift { p[1] * 100.0 } else { 0.0 };
        Ok(misfit(self.log, self.video, p[0], drift).map(|m| m.0).unwrap_or(1e6))
    }
}

/// Tracked stretches longer than this (s) also fit the log clock's drift.
pub const DRIFT_AFTER_S: f64 = 60.0;

/// Finds the log's clock offset (and drift, for tracks longer than [`DRIFT_AFTER_S`]) by matching
/// its depths with the video's: a scan over offsets one video frame apart, then Nelder-Mead.
pub fn align(log: &OnboardLog, rows: &[TrackRow]) -> Result<Alignment> {
    let frame_s = if rows.len() > 1 {
        rows[1].t_s - rows[0].t_s
    } else {
        1.0 / 30.0
    };
    let video = DepthTrack::new(rows);
    let (v0, v1) = video
        .span()
        .ok_or_else(|| Error::input("no tracked frames to align the log with"))?;
    let pts: Vec<(f64, f64)> = log
        .samples
        .iter()
        .filter_map(|s| s.depth_m.map(|d| (s.t_s, d)))
        .collect();
    if pts.len() < 10 {
        return Err(Error::input("the log has fewer than 10 depth samples"));
    }
    let (l0, l1) = (pts[0].0, pts[pts.len() - 1].0);
    // Offsets for which at least a third of the shorter record overlaps.
    let need = ((v1 - v0).min(l1 - l0)) / 3.0;
    let (lo, hi) = (l0 - v1 + need, l1 - v0 - need);
    let step = frame_s.max(1e-3);
    let mut best: Option<(f64, f64)> = None;
    let mut off = lo;
    while off <= hi {
        if let Some((ms, _, _)) = misfit(&pts, &video, off, 0.0) {
            if best.is_none_or(|b| ms < b.1) {
                best = Some((off, ms));
            }
        }
        off += step;
    }
    let (start, _) =
        best.ok_or_else(|| Error::input("the log and the video do not overlap in time for any clock offset"))?;
    let fit_drift = (v1 - v0) > DRIFT_AFTER_S;
    let simplex = if fit_drift {
        vec![vec![start, 0.0], vec![start + step, 0.0], vec![start, 1.0]]
    } else {
        vec![vec![start], vec![start + step]]
    };
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| Error::input(e.to_string()))?;
    let res = Executor::new(
        ClockFit {
            log: &pts,
            video: &video,
            fit_drift,
        },
        solver,
    )
    .configure(|s| s.max_iters(400))
    .run()
    .map_err(|e| Error::input(format!("clock alignment: {e}")))?;
    let p = res
        .state()
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| vec![start, 0.0]);
    let drift = if fit_drift { p[1] * 100.0 } else { 0.0 };
    let (ms, bias, n) =
        misfit(&pts, &video, p[0], drift).ok_or_else(|| Error::input("clock alignment lost the overlap"))?;
    Ok(Alignment {
        offset_s: p[0],
        drift_ppm: drift,
        depth_bias_m: bias,
        rms_m: ms.sqrt(),
        samples: n,
    })
}
