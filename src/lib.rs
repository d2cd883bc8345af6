//! glidelab: from tank trials of a miniature underwater glider to hydrodynamic coefficients.
//!
//! A campaign is a folder: campaign.toml, a glider file, trials.csv, calibration images, one video
//! and one onboard log per trial. [`calib`] calibrates the camera and the glide plane once; for
//! every trial [`track`] follows the glider through its video, [`onboard`] reads its log and
//! aligns the log's clock with the video, and [`segment`] finds the steady descent and ascent and
//! measures them with standard errors; [`identify`] fits the drag, lift and moment coefficients of
//! each wing set through the [`model`], to the steady glides or to the whole trajectories; [`report`] draws the figures and the
//! HTML page. [`pipeline`] runs these stages in order (`glidelab batch`, `glidelab run`), hands
//! each stage's results to the next in memory and writes every result as an [`artifact`] on the
//! way, so that any stage can also be run alone on the files (`glidelab track`, `segment`,
//! `identify`, `report`). [`plan`] chooses the settings of the next trials that shrink the
//! coefficients' uncertainty most in the given tank. [`synth`] makes whole campaigns with known
//! truth, for the tests.
//!
//! | stage | module | principal types | reads | writes |
//! |---|---|---|---|---|
//! | model | [`model`] | [`GliderFile`](model::GliderFile), [`Glider`](model::Glider), [`Controls`](model::Controls), [`SteadySolution`](model::SteadySolution) | glider TOML | scans, simulations ([`ScanRow`](model::ScanRow), [`SimRow`](model::SimRow)) |
//! | synthesise | [`synth`] | [`spec::CampaignSpec`](synth::spec::CampaignSpec), [`SynthSummary`](synth::SynthSummary) | campaign spec TOML | a campaign folder, with truth/ |
//! | campaign | [`campaign`] | [`Campaign`](campaign::Campaign), [`TrialsRow`](campaign::TrialsRow) | campaign.toml, trials.csv | (configuration only) |
//! | calibrate | [`calib`], [`camera`] | [`BoardSpec`](calib::BoardSpec), [`Calibration`](calib::Calibration), [`PlaneCamera`](camera::PlaneCamera) | board TOML, images, videos | camera.yaml, calibration.json, calibration/ |
//! | track | [`track`], [`track::drift`] | [`TrackOptions`](track::TrackOptions), [`Polarity`](track::Polarity), [`TrackRow`](artifact::TrackRow), [`TrackSummary`](track::TrackSummary), [`Drift`](track::drift::Drift) | video, camera.yaml | trials/&lt;id&gt;/track.csv (+ .parquet), snapshots.png, the annotated video (`--annotate`) |
//! | log | [`onboard`] | [`LogMapping`](onboard::LogMapping), [`OnboardLog`](onboard::OnboardLog), [`Alignment`](artifact::Alignment) | log CSV, track | (in memory) |
//! | segment | [`segment`] | [`SegmentOptions`](segment::SegmentOptions), [`SegmentResult`](artifact::SegmentResult) | track, aligned log | trials/&lt;id&gt;/segment.json |
//! | batch | [`pipeline`] | [`BatchOptions`](pipeline::BatchOptions), [`TrialOutput`](pipeline::TrialOutput), [`BatchResult`](pipeline::BatchResult) | campaign folder | segments.csv ([`SegmentRow`](artifact::SegmentRow)), summary.csv ([`SummaryRow`](artifact::SummaryRow)), status.json ([`TrialStatus`](artifact::TrialStatus)) |
//! | identify (steady) | [`identify`], [`identify::approach`] | [`IdentifyFiles`](identify::IdentifyFiles) (either method), [`SteadyInput`](identify::SteadyInput), [`Measurement`](identify::Measurement), [`IdentifyOptions`](identify::IdentifyOptions), [`Identification`](artifact::Identification) | segments.csv or summary.csv, glider TOML; tracks and logs for the approach correction | identified/&lt;wing&gt;.toml and .json |
//! | identify (trajectory) | [`identify::trajectory`] | [`TrialRecord`](identify::trajectory::TrialRecord), [`TrajectoryOptions`](identify::TrajectoryOptions), [`TrajectoryReport`](artifact::TrajectoryReport) | tracks, segment.json's alignment, logs, trials.csv | identified/&lt;wing&gt;-trajectory.toml and .json |
//! | plan | [`plan`] | [`PlanFiles`](plan::PlanFiles), [`PlanRequest`](plan::PlanRequest), [`Criterion`](plan::Criterion), [`Plan`](artifact::Plan) | glider TOML, a synth spec or campaign.toml's `[tank]`, camera.yaml, segments.csv, identified/&lt;wing&gt;.json | plan/&lt;wing&gt;.json and .csv, its figure, a synth spec with the plan (`--spec-out`) |
//! | report | [`report`] | [`ReportData`](report::ReportData), [`Figures`](report::Figures) | all of the above | figures/ (PNG and SVG), index.html |
//! | run | [`pipeline`] | [`RunSummary`](pipeline::RunSummary) | campaign folder | everything above, under reports/&lt;campaign&gt;/ |
//!
//! Beside the stages: [`artifact`] holds the one Rust type of every file a stage writes and another
//! reads (and [`OutputDir`](artifact::OutputDir), the output folder's layout); [`table`] writes
//! typed rows as CSV or Parquet and reads them back; [`files`] reads and writes atomically;
//! [`plot`] draws figures; [`units`] parses quantities with unit suffixes at the command line;
//! `stats` has the small in-place statistics of the hot paths. Every error is an
//! [`error::Error`], which names the file, line, trial or frame it concerns and keeps its cause.
//!
//! ```no_run
//! use glidelab::campaign::Campaign;
//! use glidelab::pipeline::{run, BatchOptions};
//! let c = Campaign::load("datasets/demo".as_ref())?;
//! let s = run(&c, &BatchOptions { out: "reports/demo".into(), threads: None, progress: false, force: false })?;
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
pub mod identify;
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
