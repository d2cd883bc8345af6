//! A trial's steady segments (`trials/<id>/segment.json`): a [`SegmentResult`] holds the descent's
//! and the ascent's [`PhaseSegment`], each with its [`Steady`] measurements ([`Est`]: value and
//! standard error) or the reason there are none, and the log's clock [`Alignment`].

use serde::{Deserialize, Serialize};

/// The two halves of a glide: down to the turn, and back up after it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The glide down, from the release to the turn.
    #[default]
    Descent,
    /// The glide up, from the turn to the surface.
    Ascent,
}

impl Phase {
    pub(crate) const BOTH: [Phase; 2] = [Phase::Descent, Phase::Ascent];

    /// "descent" or "ascent".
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
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub se: f64,
}

/// What the steady segment of one phase measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Start of the steady segment (s, video clock).
    pub t_from_s: f64,
    /// Its end (s, video clock).
    pub t_to_s: f64,
    /// Frames in it.
    pub frames: usize,
    /// Speed (m/s).
    pub speed_m_s: Est,
    /// Glide angle (deg, negative descending).
    pub glide_angle_deg: Est,
    /// Horizontal speed (m/s).
    pub horizontal_speed_m_s: Est,
    /// Downward positive.
    pub vertical_speed_m_s: Est,
    /// Pitch from the video (deg), where the track has it.
    pub pitch_deg: Option<Est>,
    /// Pitch from the aligned onboard log (deg), where the log has it.
    pub log_pitch_deg: Option<Est>,
    /// Pitch (video where measured, else log) minus glide angle.
    pub alpha_deg: Option<Est>,
    /// Depth where the segment starts (m).
    pub depth_from_m: f64,
    /// Depth where it ends (m).
    pub depth_to_m: f64,
    /// Horizontal distance it covers (m).
    pub distance_m: f64,
    /// Its duration (s).
    pub duration_s: f64,
}

/// One phase of a trial: its steady segment, or why it has none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSegment {
    /// Descent or ascent.
    pub phase: Phase,
    /// None when the phase never became steady; `reason` says why.
    pub steady: Option<Steady>,
    /// Why there is no steady segment.
    pub reason: Option<String>,
}

/// The steady segments of one trial (`trials/<id>/segment.json`) and how its log was aligned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentResult {
    /// The glide down.
    pub descent: PhaseSegment,
    /// The glide up.
    pub ascent: PhaseSegment,
    /// The log clock's alignment with the video, where the trial has a log.
    pub alignment: Option<Alignment>,
}

impl SegmentResult {
    /// The segment of phase `p`.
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
    /// The log clock's offset: log time = video time x (1 + drift) + offset (s).
    pub offset_s: f64,
    /// The log clock's drift (ppm).
    pub drift_ppm: f64,
    /// The log's depth minus the video's (m).
    pub depth_bias_m: f64,
    /// RMS of log depth minus video depth after alignment (m).
    pub rms_m: f64,
    /// Log samples that fell inside the tracked part of the video.
    pub samples: usize,
}

impl Alignment {
    /// A log time (s) on the video's clock.
    pub fn to_video(&self, t_log: f64) -> f64 {
        (t_log - self.offset_s) / (1.0 + self.drift_ppm * 1e-6)
    }
}
