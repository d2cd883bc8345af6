//! glidelab: from tank trials of a miniature underwater glider to hydrodynamic coefficients.
//!
//! A campaign is a folder: campaign.toml, a glider file, trials.csv, calibration images, one video
//! and one onboard log per trial. [`calib`] calibrates the camera and the glide plane once; for
//! every trial [`track`] follows the glider through its video, [`onboard`] reads its log and
//! aligns the log's clock with the video, and [`segment`] finds the steady descent and ascent and
//! measures them with standard errors; [`identify`] fits the drag, lift and moment coefficients of
//! each wing set through the [`model`], to the steady glides or to the whole trajectories;
//! [`report`] draws the figures and the HTML page. [`pipeline`] runs these stages in order
//! (`glidelab batch`, `glidelab run`), hands each stage's results to the next in memory and
//! writes every result as an [`artifact`] on the way, so that any stage can also be run alone on
//! the files (`glidelab track`, `segment`, `identify`, `report`). [`plan`] chooses the settings of
//! the next trials that shrink the coefficients' uncertainty most in the given tank. [`flight`]
//! fits flight models to a glider's own logs alone (a tank campaign's, or a Slocum's or a
//! Seaglider's at sea), with intervals from the dives. [`synth`] makes whole campaigns with known
//! truth, for the tests.
//!
//! | stage | module | principal types | reads | writes |
//! |---|---|---|---|---|
//! | model | [`model`] | [`GliderFile`], [`Glider`], [`Controls`], [`SteadySolution`] | glider TOML | scans |
//! | synthesise | [`synth`] | [`CampaignSpec`], [`SynthSummary`] | campaign spec TOML | a campaign folder, truth/ |
//! | campaign | [`campaign`] | [`Campaign`], [`TrialsRow`] | campaign.toml, trials.csv | (configuration only) |
//! | calibrate | [`calib`], [`camera`] | [`BoardSpec`], [`Calibration`], [`PlaneCamera`] | images | camera.yaml |
//! | track | [`track`] | [`TrackOptions`], [`TrackRow`], [`TrackSummary`], [`Drift`] | video, camera.yaml | track.csv |
//! | log | [`onboard`] | [`LogMapping`], [`OnboardLog`], [`Alignment`] | log CSV, track | (in memory) |
//! | segment | [`segment`] | [`SegmentOptions`], [`SegmentResult`] | track, aligned log | segment.json |
//! | batch | [`pipeline`] | [`BatchOptions`], [`TrialOutput`], [`BatchResult`] | campaign folder | segments.csv |
//! | identify (steady) | [`identify`] | [`Measurement`], [`Identification`] | segments | identified/ |
//! | identify (trajectory) | [`identify::trajectory`] | [`TrialRecord`], [`TrajectoryOptions`] | tracks | identified/ |
//! | plan | [`plan`] | [`PlanFiles`], [`PlanRequest`], [`Plan`] | glider, tank, segments | plan/ |
//! | report | [`report`] | [`ReportData`], [`Figures`] | all of the above | figures/, index.html |
//! | run | [`pipeline`] | [`RunSummary`], [`Recommendation`] | campaign folder | all of the above, reports/ |
//! | flight | [`flight`] | [`FlightRequest`], [`FlightLog`], [`FlightReport`] | glider logs | flight.json, samples |
//!
//! The files in full: [`artifact`]'s table (every file one stage writes and another reads, with
//! its one type) and the README's file formats. The steady method also reads the tracks and logs
//! for its approach correction ([`identify::approach`]), and [`IdentifyFiles`] runs either method
//! from the command line's files; segments.csv's rows are [`SegmentRow`]s,
//! summary.csv's [`SummaryRow`]s, status.json's [`TrialStatus`]es.
//!
//! Beside the stages: [`artifact`] holds the one Rust type of every file a stage writes and another
//! reads (and [`OutputDir`], the output folder's layout); [`table`] writes typed rows as CSV or
//! Parquet and reads them back; [`files`] reads and writes atomically; [`plot`] draws figures;
//! [`units`] parses quantities with unit suffixes at the command line; `stats` has the small
//! shared statistics. Every error is an [`error::Error`], which names the file, line, trial or
//! parameter it concerns and keeps its cause.
//!
//! [`GliderFile`]: model::GliderFile
//! [`Glider`]: model::Glider
//! [`Controls`]: model::Controls
//! [`SteadySolution`]: model::SteadySolution
//! [`CampaignSpec`]: synth::spec::CampaignSpec
//! [`SynthSummary`]: synth::SynthSummary
//! [`Campaign`]: campaign::Campaign
//! [`TrialsRow`]: campaign::TrialsRow
//! [`BoardSpec`]: calib::BoardSpec
//! [`Calibration`]: calib::Calibration
//! [`PlaneCamera`]: camera::PlaneCamera
//! [`TrackOptions`]: track::TrackOptions
//! [`TrackRow`]: artifact::TrackRow
//! [`TrackSummary`]: track::TrackSummary
//! [`Drift`]: track::drift::Drift
//! [`LogMapping`]: onboard::LogMapping
//! [`OnboardLog`]: onboard::OnboardLog
//! [`Alignment`]: artifact::Alignment
//! [`SegmentOptions`]: segment::SegmentOptions
//! [`SegmentResult`]: artifact::SegmentResult
//! [`BatchOptions`]: pipeline::BatchOptions
//! [`TrialOutput`]: pipeline::TrialOutput
//! [`BatchResult`]: pipeline::BatchResult
//! [`IdentifyFiles`]: identify::IdentifyFiles
//! [`Measurement`]: identify::Measurement
//! [`Identification`]: artifact::Identification
//! [`Recommendation`]: identify::Recommendation
//! [`TrialRecord`]: identify::trajectory::TrialRecord
//! [`TrajectoryOptions`]: identify::TrajectoryOptions
//! [`PlanFiles`]: plan::PlanFiles
//! [`PlanRequest`]: plan::PlanRequest
//! [`Plan`]: artifact::Plan
//! [`ReportData`]: report::ReportData
//! [`Figures`]: report::Figures
//! [`RunSummary`]: pipeline::RunSummary
//! [`FlightRequest`]: flight::FlightRequest
//! [`FlightLog`]: flight::log::FlightLog
//! [`FlightReport`]: artifact::FlightReport
//! [`SegmentRow`]: artifact::SegmentRow
//! [`SummaryRow`]: artifact::SummaryRow
//! [`TrialStatus`]: artifact::TrialStatus
//! [`OutputDir`]: artifact::OutputDir
//!
//! ```no_run
//! use glidelab::campaign::Campaign;
//! use glidelab::pipeline::{run, BatchOptions};
//! let c = Campaign::load("datasets/demo".as_ref())?;
//! let opts = BatchOptions { out: "reports/demo".into(), threads: None, progress: false, force: false };
//! let s = run(&c, &opts)?;
//! println!("{} steady descents; report {}", s.batch.steady_descents, s.report.display());
//! # Ok::<(), glidelab::error::Error>(())
//! ```
// `!(x > 0.0)` is how input checks here reject NaN with the bad values: `x <= 0.0` would let it through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod artifact;
pub mod calib;
pub mod camera;
pub mod campaign;
pub mod error;
pub mod files;
pub mod flight;
pub mod identify;
pub(crate) mod lm;
pub mod model;
pub mod onboard;
pub mod pipeline;
pub mod plan;
pub mod plot;
pub mod report;
pub mod segment;
pub(crate) mod stats;
pub mod synth;
pub mod table;
pub mod track;
pub mod units;
