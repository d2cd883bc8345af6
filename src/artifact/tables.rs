//! The campaign's tables: `segments.csv`, one [`SegmentRow`] per trial and [`Phase`], and
//! `summary.csv`, one [`SummaryRow`] per wing set, phase and control setting (the steady repeats'
//! mean and standard deviation).

use polars::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::table::{frame_rows, to_table};

pub use super::segment::Phase;
use super::segment::{Alignment, Est, PhaseSegment};

/// One row of segments.csv: a trial's phase, its controls, and what its steady segment measured
/// (empty where it never became steady; `reason` says why).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SegmentRow {
    /// The trial's identifier.
    pub trial_id: String,
    /// Its wing set.
    pub wing: String,
    /// Descent or ascent.
    pub phase: Phase,
    /// The phase's controls: the ascent's are the trial's with the signs turned.
    pub m0_kg: f64,
    /// The phase's movable-mass position r_p1 (m; the ascent's is -r_p1).
    pub rp1_m: f64,
    /// Which repeat of the setting (1, 2, ...).
    pub repeat: i64,
    /// Whether the phase has a steady segment (the values below are empty where not).
    pub steady: bool,
    /// Steady speed (m/s).
    #[serde(default)]
    pub speed_m_s: Option<f64>,
    /// Its standard error (m/s).
    #[serde(default)]
    pub speed_se_m_s: Option<f64>,
    /// Steady glide angle (deg; negative descending).
    #[serde(default)]
    pub glide_angle_deg: Option<f64>,
    /// Its standard error (deg).
    #[serde(default)]
    pub glide_angle_se_deg: Option<f64>,
    /// Horizontal speed (m/s).
    #[serde(default)]
    pub horizontal_speed_m_s: Option<f64>,
    /// Its standard error (m/s).
    #[serde(default)]
    pub horizontal_speed_se_m_s: Option<f64>,
    /// Vertical speed (m/s, down positive).
    #[serde(default)]
    pub vertical_speed_m_s: Option<f64>,
    /// Its standard error (m/s).
    #[serde(default)]
    pub vertical_speed_se_m_s: Option<f64>,
    /// Pitch from the video (deg).
    #[serde(default)]
    pub pitch_deg: Option<f64>,
    /// Its standard error (deg).
    #[serde(default)]
    pub pitch_se_deg: Option<f64>,
    /// Pitch from the onboard log (deg).
    #[serde(default)]
    pub log_pitch_deg: Option<f64>,
    /// Its standard error (deg).
    #[serde(default)]
    pub log_pitch_se_deg: Option<f64>,
    /// Angle of attack, pitch minus glide angle (deg).
    #[serde(default)]
    pub alpha_deg: Option<f64>,
    /// Its standard error (deg).
    #[serde(default)]
    pub alpha_se_deg: Option<f64>,
    /// Depth where the steady segment starts (m).
    #[serde(default)]
    pub depth_from_m: Option<f64>,
    /// Depth where it ends (m).
    #[serde(default)]
    pub depth_to_m: Option<f64>,
    /// Horizontal distance it covers (m).
    #[serde(default)]
    pub distance_m: Option<f64>,
    /// Its duration (s).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Its start (s, video clock).
    #[serde(default)]
    pub t_from_s: Option<f64>,
    /// Its end (s, video clock).
    #[serde(default)]
    pub t_to_s: Option<f64>,
    /// The log clock's offset from the video's (s).
    #[serde(default)]
    pub log_offset_s: Option<f64>,
    /// The log clock's drift (ppm).
    #[serde(default)]
    pub log_drift_ppm: Option<f64>,
    /// RMS of the aligned log depths against the video's (m).
    #[serde(default)]
    pub log_depth_rms_m: Option<f64>,
    /// Why the phase has no steady segment.
    #[serde(default)]
    pub reason: Option<String>,
}

fn value(e: Option<Est>) -> Option<f64> {
    e.map(|e| e.value)
}
fn se(e: Option<Est>) -> Option<f64> {
    e.map(|e| e.se)
}

impl SegmentRow {
    /// The row of one phase of a trial flown at (`m0_kg`, `rp1_m`) on the way down.
    pub fn new(
        trial_id: &str,
        wing: &str,
        m0_kg: f64,
        rp1_m: f64,
        repeat: i64,
        p: &PhaseSegment,
        alignment: Option<&Alignment>,
    ) -> Self {
        let (m0_kg, rp1_m) = p.phase.controls(m0_kg, rp1_m);
        let s = p.steady.as_ref();
        SegmentRow {
            trial_id: trial_id.to_string(),
            wing: wing.to_string(),
            phase: p.phase,
            m0_kg,
            rp1_m,
            repeat,
            steady: s.is_some(),
            speed_m_s: s.map(|s| s.speed_m_s.value),
            speed_se_m_s: s.map(|s| s.speed_m_s.se),
            glide_angle_deg: s.map(|s| s.glide_angle_deg.value),
            glide_angle_se_deg: s.map(|s| s.glide_angle_deg.se),
            horizontal_speed_m_s: s.map(|s| s.horizontal_speed_m_s.value),
            horizontal_speed_se_m_s: s.map(|s| s.horizontal_speed_m_s.se),
            vertical_speed_m_s: s.map(|s| s.vertical_speed_m_s.value),
            vertical_speed_se_m_s: s.map(|s| s.vertical_speed_m_s.se),
            pitch_deg: value(s.and_then(|s| s.pitch_deg)),
            pitch_se_deg: se(s.and_then(|s| s.pitch_deg)),
            log_pitch_deg: value(s.and_then(|s| s.log_pitch_deg)),
            log_pitch_se_deg: se(s.and_then(|s| s.log_pitch_deg)),
            alpha_deg: value(s.and_then(|s| s.alpha_deg)),
            alpha_se_deg: se(s.and_then(|s| s.alpha_deg)),
            depth_from_m: s.map(|s| s.depth_from_m),
            depth_to_m: s.map(|s| s.depth_to_m),
            distance_m: s.map(|s| s.distance_m),
            duration_s: s.map(|s| s.duration_s),
            t_from_s: s.map(|s| s.t_from_s),
            t_to_s: s.map(|s| s.t_to_s),
            log_offset_s: alignment.map(|a| a.offset_s),
            log_drift_ppm: alignment.map(|a| a.drift_ppm),
            log_depth_rms_m: alignment.map(|a| a.rms_m),
            reason: p.reason.clone(),
        }
    }
}

/// One row of summary.csv: the steady repeats of one wing set, phase and control setting.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// The wing set.
    pub wing: String,
    /// Descent or ascent.
    pub phase: Phase,
    /// The setting's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// The setting's movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Steady repeats at this setting.
    pub n: usize,
    /// Mean speed over the steady repeats (m/s).
    pub speed_m_s_mean: Option<f64>,
    /// Standard deviation over the repeats (empty for a single repeat).
    pub speed_m_s_sd: Option<f64>,
    /// Mean glide angle (deg).
    pub glide_angle_deg_mean: Option<f64>,
    /// Standard deviation of the glide angle over the repeats (deg).
    pub glide_angle_deg_sd: Option<f64>,
    /// Mean pitch from the video (deg).
    pub pitch_deg_mean: Option<f64>,
    /// Its standard deviation (deg).
    pub pitch_deg_sd: Option<f64>,
    /// Mean pitch from the log (deg).
    pub log_pitch_deg_mean: Option<f64>,
    /// Its standard deviation (deg).
    pub log_pitch_deg_sd: Option<f64>,
    /// Mean angle of attack (deg).
    pub alpha_deg_mean: Option<f64>,
    /// Its standard deviation (deg).
    pub alpha_deg_sd: Option<f64>,
}

impl SummaryRow {
    /// summary.csv from segments.csv: the steady rows grouped by wing set, phase and controls, with
    /// the count, mean and sample standard deviation (polars' group-by), sorted by wing set, phase
    /// name, m0 and r_p1.
    pub(crate) fn summarise(segments: &[SegmentRow]) -> Result<Vec<SummaryRow>> {
        if !segments.iter().any(|r| r.steady) {
            return Ok(Vec::new());
        }
        let pe = |e: PolarsError| Error::polars("summary table", e);
        let mut aggs = vec![len().alias("n")];
        for c in SUMMARISED {
            aggs.push(col(c).mean().alias(format!("{c}_mean")));
            aggs.push(col(c).std(1).alias(format!("{c}_sd")));
        }
        let df = to_table(segments)?
            .into_frame()?
            .lazy()
            .filter(col("steady"))
            .group_by_stable([col("wing"), col("phase"), col("m0_kg"), col("rp1_m")])
            .agg(aggs)
            .sort(["wing", "phase", "m0_kg", "rp1_m"], SortMultipleOptions::default())
            .collect()
            .map_err(pe)?;
        frame_rows(&df).map_err(|(i, e)| Error::input(format!("summary table, row {}: {e}", i + 1)))
    }
}

/// The columns of segments.csv that summary.csv averages: each gives `<name>_mean` and `<name>_sd`
/// in [`SummaryRow`] (the test below holds the two types to that).
const SUMMARISED: [&str; 5] = [
    "speed_m_s",
    "glide_angle_deg",
    "pitch_deg",
    "log_pitch_deg",
    "alpha_deg",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::column_names;

    #[test]
    fn every_summarised_column_is_a_segment_column_with_a_mean_and_sd() {
        let seg = column_names::<SegmentRow>();
        let sum = column_names::<SummaryRow>();
        for c in SUMMARISED {
            assert!(seg.contains(&c), "{c} is not a column of segments.csv");
            assert!(
                sum.contains(&format!("{c}_mean").as_str()) && sum.contains(&format!("{c}_sd").as_str()),
                "{c}"
            );
        }
        assert_eq!(sum.len(), 5 + 2 * SUMMARISED.len());
    }

    #[test]
    fn repeats_are_averaged_per_setting() {
        let row = |id: &str, v: f64, steady: bool| SegmentRow {
            trial_id: id.into(),
            wing: "large".into(),
            m0_kg: 0.02,
            rp1_m: 0.006,
            steady,
            speed_m_s: steady.then_some(v),
            glide_angle_deg: steady.then_some(-30.0),
            ..Default::default()
        };
        let s = SummaryRow::summarise(&[row("a", 0.2, true), row("b", 0.3, true), row("c", 9.0, false)]).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!((s[0].n, s[0].phase), (2, Phase::Descent));
        assert!((s[0].speed_m_s_mean.unwrap() - 0.25).abs() < 1e-12);
        assert!((s[0].speed_m_s_sd.unwrap() - 0.5f64.sqrt() / 10.0).abs() < 1e-12);
        assert_eq!(s[0].pitch_deg_mean, None);
        // No steady row (every trial failed, or none settled): an empty summary, not an error.
        assert_eq!(SummaryRow::summarise(&[row("c", 9.0, false)]).unwrap(), vec![]);
        assert_eq!(SummaryRow::summarise(&[]).unwrap(), vec![]);
    }
}
