//! A trial's steady segments (`trials/<id>/segment.json`): a [`SegmentResult`] holds the descent's
//! and the ascent's [`PhaseSegment`], each with its [`Steady`] measurements ([`Est`]: value and
//! standard error) or the reason there are none, and the log's clock [`Alignment`].

use serde::{Deserialize, Serialize};

/// The two halves of a glide: down to the turn, and back up after it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    #[default]
    Descent,
    Ascent,
}

impl Phase {
    pub const BOTH: [Phase; 2] = [Phase::Descent, Phase::Ascent];

    pub fn name(self) -> &'static str {
        match self {
            Phase::Descent => "descent",
            Phase::Ascent => "ascent",
        }
    }
    /// The controls of this phase from a trial's (descent) controls: the ascent runs with the
    /// buoyancy and the movable mass moved the other way.
    pub fn controls(self, m0_kg: f64, rp1_m: f64) -> (f64, f64) {
        match self {
            Phase::Descent => (m0_kg, rp1_m),
            Phase::Ascent => (-m0_kg, -rp1_m),
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A value and its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Est {
    pub value: f64,
    pub se: f64,
}

/// What the steady segment of one phase measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    pub t_from_s: f64,
    pub t_to_s: f64,
    pub frames: usize,
    pub speed_m_s: Est,
    pub glide_angle_deg: Est,
    pub horizontal_speed_m_s: Est,
    /// Downward positive.
    pub vertical_speed_m_s: Est,
    pub pitch_deg: Option<Est>,
    pub log_pitch_deg: Option<Est>,
    /// Pitch (video where measured, else log) minus glide angle.
    pub alpha_deg: Option<Est>,
    pub depth_from_m: f64,
    pub depth_to_m: f64,
    pub distance_m: f64,
    pub duration_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSegment {
    pub phase: Phase,
    /// None when the phase never became steady; `reason` says why.
    pub steady: Option<Steady>,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentResult {
    pub descent: PhaseSegment,
    pub ascent: PhaseSegment,
    pub alignment: Option<Alignment>,
}

impl SegmentResult {
    pub fn phase(&self, p: Phase) -> &PhaseSegment {
        match p {
            Phase::Descent => &self.descent,
            Phase::Ascent => &self.ascent,
        }
    }
}

/// The log clock against the video clock: t_log = offset + t_video (1 + drift), and the log's
/// depth against the video's: depth_log = z_video + bias.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Alignment {
    pub offset_s: f64,
    pub drift_ppm: f64,
    pub depth_bias_m: f64,
    /// RMS of log depth minus video depth after alignment (m).
    pub rms_m: f64,
    /// Log samples that fell inside the tracked part of the video.
    pub samples: usize,
}

impl Alignment {
    pub fn to_video(&self, t_log: f64) -> f64 {
        (t_log - self.offset_s) / (1.0 + self.drift_ppm * 1e-6)
    }
}
