//! The files that one stage writes and another reads, each with one Rust type shared by its writer
//! and its readers, so that a renamed column or key breaks the build, not a run.
//!
//! | file (under a batch's output folder) | type | written by | read by |
//! |---|---|---|---|
//! | `trials/<id>/track.csv`, `.parquet` | [`TrackRow`] (with [`Quality`]) | [`crate::track`] | segment, log, report |
//! | `trials/<id>/segment.json` | [`SegmentResult`] ([`PhaseSegment`], [`Steady`]) | [`crate::segment`] | report |
//! | `segments.csv` | [`SegmentRow`] (with [`Phase`]) | [`crate::pipeline`] | identify, report |
//! | `summary.csv` | [`SummaryRow`] | [`crate::pipeline`] | identify, report |
//! | `status.json` | `Vec<`[`TrialStatus`]`>` (with [`Status`]) | [`crate::pipeline`] | report |
//! | `calibration.json` | [`CalibrationReport`] | [`crate::pipeline`] | a rerun, report, trajectory method |
//! | `identified/<wing>.json` | [`Identification`] | [`crate::pipeline`], `identify` | report, `plan` |
//! | `plan/<wing>.json`, `.csv` | [`Plan`] ([`PlannedTrial`], [`SePrediction`]) | [`crate::plan`] | report |
//! | `flight.json`, `samples.csv` (`flight`) | [`FlightReport`], [`FlightRow`] | [`crate::flight`] | its page |
//!
//! A segment's estimates are [`Est`]s, a trial's log alignment an [`Alignment`]; a plan's
//! candidates are [`CandidateRow`]s, each with its [`Feasibility`].
//!
//! [`OutputDir`] names every one of these paths, so the layout is written down once. The camera
//! file (`camera.yaml`, OpenCV FileStorage) is [`crate::camera`]'s, and glider files (`.toml`) are
//! [`crate::model::GliderFile`].

mod flight;
mod identification;
mod plan;
mod segment;
mod status;
mod tables;
mod track;

use std::path::{Path, PathBuf};

pub use flight::{
    BuoyancySource, DepthLimit, DiveBias, DiveSummary, FlightEstimate, FlightReport, FlightRow, FlightStatistics,
    LeftOut, MaskOptions, ModelKind, Weighting,
};
pub use identification::ChannelRms;
pub use identification::{
    Coefficient, Identification, LeaveOneOut, ModelResult, RandomCurrent, SkippedTrial, TrajectoryReport, TrialFit,
    TrialResidual,
};
pub use plan::{CandidateRow, Feasibility, Plan, PlannedTrial, SePrediction};
pub use segment::{Alignment, Est, PhaseSegment, SegmentResult, Steady};
pub use status::{CalibrationReport, Status, TrialStatus};
pub use tables::{Phase, SegmentRow, SummaryRow};
pub use track::{read_track, write_track, Quality, TrackRow};

/// The output folder of `glidelab batch` and `glidelab run`, and the name of everything in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDir {
    /// The folder's path.
    pub root: PathBuf,
}

impl OutputDir {
    /// The output folder at `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        OutputDir { root: root.into() }
    }
    /// The folder's path.
    pub fn path(&self) -> &Path {
        &self.root
    }
    /// camera.yaml: the calibrated camera with the glide plane.
    pub fn camera(&self) -> PathBuf {
        self.root.join("camera.yaml")
    }
    pub(crate) fn calibration_report(&self) -> PathBuf {
        self.root.join("calibration.json")
    }
    /// Folder of the calibration's diagnostic figures.
    pub(crate) fn calibration_figures(&self) -> PathBuf {
        self.root.join("calibration")
    }
    /// The trial's folder, `trials/<id>/`.
    pub fn trial(&self, trial_id: &str) -> PathBuf {
        self.root.join("trials").join(trial_id)
    }
    /// `trials/<id>/track.csv`.
    pub fn track(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("track.csv")
    }
    /// `trials/<id>/snapshots.png`.
    pub fn snapshots(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("snapshots.png")
    }
    /// `trials/<id>/segment.json`.
    pub fn segment(&self, trial_id: &str) -> PathBuf {
        self.trial(trial_id).join("segment.json")
    }
    /// segments.csv: every trial's segments.
    pub fn segments(&self) -> PathBuf {
        self.root.join("segments.csv")
    }
    /// summary.csv: the means over repeats.
    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.csv")
    }
    /// status.json: every trial's status.
    pub fn status(&self) -> PathBuf {
        self.root.join("status.json")
    }
    /// identified/: the identifications.
    pub fn identified(&self) -> PathBuf {
        self.root.join("identified")
    }
    /// The glider file with wing set `wing` identified.
    pub(crate) fn identified_glider(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}.toml"))
    }
    /// The identification report of wing set `wing`.
    pub fn identification(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}.json"))
    }
    /// The glider file with wing set `wing` identified by the trajectory method.
    pub(crate) fn identified_trajectory_glider(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}-trajectory.toml"))
    }
    /// The trajectory method's identification report of wing set `wing`.
    pub(crate) fn trajectory_identification(&self, wing: &str) -> PathBuf {
        self.identified().join(format!("{wing}-trajectory.json"))
    }
    /// The glider file with every identified wing set.
    pub(crate) fn identified_all(&self) -> PathBuf {
        self.identified().join("glider.toml")
    }
    /// The plan for the next trials of wing set `wing` (JSON; its trials also as CSV beside it).
    pub fn plan(&self, wing: &str) -> PathBuf {
        self.root.join("plan").join(format!("{wing}.json"))
    }
    /// figures/: the report's figures.
    pub fn figures(&self) -> PathBuf {
        self.root.join("figures")
    }
    /// index.html: the report.
    pub fn report(&self) -> PathBuf {
        self.root.join("index.html")
    }
}
