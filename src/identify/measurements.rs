//! The measurements an identification fits: [`Measurement`], one steady glide, read from
//! segments.csv ([`SegmentRow`]) or summary.csv ([`SummaryRow`]) by [`load_measurements`]; which
//! pitch to use ([`PitchSource`]) and which coefficients to fit ([`parse_fit`]).

use std::path::Path;

use serde::Serialize;

use crate::artifact::{SegmentRow, SummaryRow};
use crate::error::{Error, Result};
use crate::model::{Controls, COEFFICIENT_NAMES};
use crate::table::{self, read_rows};

/// One steady glide as measured.
#[derive(Debug, Clone, Serialize)]
pub struct Measurement {
    /// Its identifier (trial and phase).
    pub id: String,
    /// The phase's controls.
    pub controls: Controls,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// Its standard error (m/s).
    pub speed_se_m_s: f64,
    /// Glide angle (deg).
    pub glide_angle_deg: f64,
    /// Its standard error (deg).
    pub glide_angle_se_deg: f64,
    /// Pitch and its standard error (deg), where measured.
    pub pitch: Option<(f64, f64)>,
}

impl Measurement {
    /// How many measured values it holds: speed, glide angle and, where measured, pitch.
    pub fn values(&self) -> usize {
        2 + usize::from(self.pitch.is_some())
    }
    /// The trial it comes from (its id is trial/phase, see [`segment_id`]).
    pub fn trial(&self) -> &str {
        self.id.rsplit_once('/').map_or(&self.id, |(t, _)| t)
    }
}

/// The id of the measurement of segments.csv row `r`: trial/phase.
pub fn segment_id(r: &SegmentRow) -> String {
    format!("{}/{}", r.trial_id, r.phase)
}

/// Where the pitch comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum PitchSource {
    /// The video's, else the log's.
    #[default]
    Any,
    /// The video's only.
    Video,
    /// The onboard log's only.
    Log,
    /// No pitch: speed and glide angle only.
    None,
}

/// Reads the steady glides of one wing set from segments.csv (rows with steady = true) or from
/// summary.csv (means over repeats; the standard error is the standard deviation over the root of
/// the count, pooled over settings where a setting has a single repeat). Which of the two a file
/// is, its header says.
pub fn load_measurements(path: &Path, wing: &str, pitch: PitchSource) -> Result<Vec<Measurement>> {
    if table::has_columns::<SummaryRow>(path)? {
        from_summary(path, &read_rows(path)?, wing, pitch)
    } else {
        measurements_from_segments(path, &read_rows(path)?, wing, pitch)
    }
}

/// One measured quantity of a summary row: its mean and standard deviation over the repeats.
type Column = fn(&SummaryRow) -> (Option<f64>, Option<f64>);

fn from_summary(path: &Path, rows: &[SummaryRow], wing: &str, pitch: PitchSource) -> Result<Vec<Measurement>> {
    // Pooled relative spreads for settings with one repeat.
    let pool = |f: Column, rel: bool| -> Option<f64> {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.n >= 2 && r.wing == wing)
            .filter_map(|r| {
                let (m, sd) = f(r);
                Some(if rel { sd? / m?.abs() } else { sd? })
            })
            .filter(|x| x.is_finite())
            .collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    };
    let speed: Column = |r| (r.speed_m_s_mean, r.speed_m_s_sd);
    let angle: Column = |r| (r.glide_angle_deg_mean, r.glide_angle_deg_sd);
    let video_pitch: Column = |r| (r.pitch_deg_mean, r.pitch_deg_sd);
    let log_pitch: Column = |r| (r.log_pitch_deg_mean, r.log_pitch_deg_sd);
    let (pv, pg, pp, plp) = (
        pool(speed, true),
        pool(angle, false),
        pool(video_pitch, false),
        pool(log_pitch, false),
    );
    let mut out = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if r.wing != wing {
            continue;
        }
        let k = r.n.max(1) as f64;
        let line = i + 2;
        let (Some(vi), Some(gi)) = (r.speed_m_s_mean, r.glide_angle_deg_mean) else {
            return Err(Error::line(
                path,
                line,
                "speed_m_s_mean and glide_angle_deg_mean are needed",
            ));
        };
        let sd = |s: Option<f64>, pooled: Option<f64>, scale: f64| {
            s.filter(|x| k >= 2.0 && x.is_finite()).or(pooled.map(|p| p * scale))
        };
        let (Some(sv), Some(sg)) = (sd(r.speed_m_s_sd, pv, vi.abs()), sd(r.glide_angle_deg_sd, pg, 1.0)) else {
            return Err(Error::line(
                path,
                line,
                "a single repeat and no other setting to pool a standard deviation from",
            ));
        };
        let video = r.pitch_deg_mean.zip(sd(r.pitch_deg_sd, pp, 1.0));
        let logp = r.log_pitch_deg_mean.zip(sd(r.log_pitch_deg_sd, plp, 1.0));
        out.push(Measurement {
            id: format!("{wing} m0={:.1}g rp1={:.1}mm", r.m0_kg * 1e3, r.rp1_m * 1e3),
            controls: Controls {
                m0_kg: r.m0_kg,
                rp1_m: r.rp1_m,
            },
            speed_m_s: vi,
            speed_se_m_s: sv / k.sqrt(),
            glide_angle_deg: gi,
            glide_angle_se_deg: sg / k.sqrt(),
            pitch: pick_pitch(pitch, video, logp).map(|(a, s)| (a, s / k.sqrt())),
        });
    }
    Ok(out)
}

/// The steady glides of one wing set among segments.csv's rows (`path` is the file they are, or
/// will be, in: errors name its lines).
pub fn measurements_from_segments(
    path: &Path,
    rows: &[SegmentRow],
    wing: &str,
    pitch: PitchSource,
) -> Result<Vec<Measurement>> {
    let mut out = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if r.wing != wing || !r.steady {
            continue;
        }
        let line = i + 2;
        let (Some(vi), Some(svi), Some(gi), Some(sgi)) =
            (r.speed_m_s, r.speed_se_m_s, r.glide_angle_deg, r.glide_angle_se_deg)
        else {
            return Err(Error::line(
                path,
                line,
                "a steady row needs m0_kg, rp1_m, speed and glide angle with their standard errors",
            ));
        };
        if !(svi > 0.0 && sgi > 0.0) {
            return Err(Error::line(path, line, "standard errors must be positive"));
        }
        out.push(Measurement {
            id: segment_id(r),
            controls: Controls {
                m0_kg: r.m0_kg,
                rp1_m: r.rp1_m,
            },
            speed_m_s: vi,
            speed_se_m_s: svi,
            glide_angle_deg: gi,
            glide_angle_se_deg: sgi,
            pitch: pick_pitch(
                pitch,
                r.pitch_deg.zip(r.pitch_se_deg),
                r.log_pitch_deg.zip(r.log_pitch_se_deg),
            ),
        });
    }
    Ok(out)
}

fn pick_pitch(src: PitchSource, video: Option<(f64, f64)>, log: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let ok = |p: Option<(f64, f64)>| p.filter(|(a, s)| a.is_finite() && s.is_finite() && *s > 0.0);
    match src {
        PitchSource::Any => ok(video).or(ok(log)),
        PitchSource::Video => ok(video),
        PitchSource::Log => ok(log),
        PitchSource::None => None,
    }
}

/// Parses a list like "cd0,cl_alpha,cm_alpha" into coefficient indices (in the file's order).
pub fn parse_fit(list: &str) -> Result<Vec<usize>> {
    parse_names(list, &COEFFICIENT_NAMES, "the coefficients are")
}

/// Parses a list of parameters to fit (the `fit` parameter) into indices of `names` (sorted, without
/// repeats); `listing` introduces
/// the names in the error for an unknown one.
pub(crate) fn parse_names(list: &str, names: &[&str], listing: &str) -> Result<Vec<usize>> {
    let mut idx = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let i = names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| Error::parameter("fit", format!("unknown name {name:?}; {listing} {}", names.join(", "))))?;
        if !idx.contains(&i) {
            idx.push(i);
        }
    }
    if idx.is_empty() {
        return Err(Error::parameter("fit", "name at least one"));
    }
    idx.sort();
    Ok(idx)
}
