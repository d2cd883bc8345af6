//! The files that one stage writes and another reads, each with one Rust type shared by its writer
//! and its readers, so that a renamed column or key breaks the build, not a run.
//!
//! | file (under a batch's output folder) | type | written by | read by |
//! |---|---|---|---|
//! | `trials/<id>/track.csv`, `.parquet` | [`TrackRow`] (with [`Quality`]) | [`crate::track`] | segment, onboard alignment, report |
//! | `trials/<id>/segment.json` | [`SegmentResult`] ([`PhaseSegment`], [`Steady`], [`Est`], [`Alignment`]) | [`crate::segment`] | report |
//! | `segments.csv` | [`SegmentRow`] (with [`Phase`]) | [`crate::pipeline`] | identify, report |
//! | `summary.csv` | [`SummaryRow`] | [`crate::pipeline`] | identify, report |
//! | `status.json` | `Vec<`[`TrialStatus`]`>` (with [`Status`]) | [`crate::pipeline`] | report |
//! | `calibration.json` | [`CalibrationReport`] | [`crate::pipeline`] | a rerun (reuse), report |
//! | `identified/<wing>.json` | [`Identification`] | [`crate::pipeline`], `glidelab identify` | report, `glidelab plan` |
//! | `plan/<wing>.json`, `plan/<wing>.csv` | [`Plan`] ([`PlannedTrial`], [`SePrediction`], [`CandidateRow`] with [`Feasibility`]) | [`crate::plan`] (`glidelab plan`, `run`) | report |
//!
//! [`OutputDir`] names every one of these paths, so the layout is written down once. The camera
//! file (`camera.yaml`, OpenCV FileStorage) is [`crate::camera`]'s, and glider files (`.toml`) are
//! [`crate::model::GliderFile`].

mod identification;
mod plan;
mod segment;
mod status;
mod tables;
mod track;

use std::path::{Path, PathBuf};

pub use identification::{
    ChannelRms, Coefficient, Identification, LeaveOneOut, SkippedTrial, TrajectoryReport, TrialFit, TrialResidual,
};
pub use plan::{CandidateRow, Feasibility, Plan, PlannedTrial, SePrediction};
pub use segment::{Alignment, Est, PhaseSegment, SegmentResult, Steady};
pub use status::{CalibrationReport, Status, TrialStatus};
pub use tables::{Phase, SegmentRow, SummaryRow};
pub use track::{read_track, write_track, Quality, TrackRow};

/// The output folder of `glidelab batch` and `glidelab run`, and the name of everything in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDir {
    pub root: PathBuf,
}

impl OutputDir {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        OutputDir { root: root.into() }
    }
    pub fn path(&self) -> &Path {
        &self.root
    }
    pub fn camera(&self) -> PathBuf {
        self.root.join("camera.yaml")
    }
    pub fn calibration_report(&self) -> PathBuf {
        self.root.join("calibration.json")
    }
    /// Folder of the calibration's diagnostic figures.
    pub fn calibration_figures(&self) -> PathBuf {
        self.root.join("calibration")
    }
    pub fn trial(&self, trial_id: &str) -> PathBuf {
        self.root.join("trials").join(trial_id)
    }
    pub fn track(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("track.csv")
    }
    pub fn snapshots(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("snapshots.png")
    }
    pub fn segment(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("segment.json")
    }
    pub fn segments(&self) -> PathBuf {
        self.root.join("segments.csv")
    }
    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.csv")
    }
    pub fn status(&self) -> PathBuf {
        self.root.join("status.json")
    }
    pub fn identified(&self) -> PathBuf {
        self.root.join("identified")
    }
    /// The glider file with wing set `wing` identified.
    pub fn identified_glider(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}.toml"))
    }
    /// The identification report of wing set `wing`.
    pub fn identification(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}.json"))
    }
    /// The glider file with wing set `wing` identified by the trajectory method.
    pub fn identified_trajectory_glider(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}-trajectory.toml"))
    }
    /// The trajectory method's identification report of wing set `wing`.
    pub fn trajectory_identification(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}-trajectory.json"))
    }
    /// The glider file with every identified wing set.
    pub fn identified_all(&self) -> PathBuf {
        self.identified().join("glider.toml")
    }
    /// The plan for the next trials of wing set `wing` (JSON; its trials also as CSV beside it).
    pub fn plan(&self, wing: &str) -> PathBuf {
        self.root.join("plan").join(format!("{wing}.json"))
    }
    pub fn figures(&self) -> PathBuf {
        self.root.join("figures")
    }
    pub fn report(&self) -> PathBuf {
        self.root.join("index.html")
    }
}
