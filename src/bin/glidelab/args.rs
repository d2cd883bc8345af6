//! The command line's arguments (clap derive): [`Cli`], one [`Command`] per subcommand, and the
//! argument groups they share.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use glidelab::calib::ChessMethod;
use glidelab::flight::fit::Weighting;
use glidelab::flight::fly::BuoyancySource;
use glidelab::identify::{ChainModel, CurrentModel, Method, PitchSource};
use glidelab::model::Controls;
use glidelab::model::COEFFICIENT_NAMES;
use glidelab::plan::PlanFiles;
use glidelab::track::TrackOptions;
use glidelab::units::{angle, length, mass, speed, time};

#[derive(Parser)]
#[command(
    name = "glidelab",
    version,
    about = "Tank trials of miniature underwater gliders: from video and logs to hydrodynamic coefficients"
)]
pub struct Cli {
    /// Print one JSON document on stdout instead of text.
    #[arg(long, global = true)]
    pub json: bool,
    /// No progress output on stderr.
    #[arg(short, long, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

/// The glider file and wing set a command works on.
#[derive(Args)]
pub struct GliderArgs {
    /// Glider description file (TOML).
    #[arg(long)]
    pub glider: PathBuf,
    /// Wing set (a [wings.NAME] table of the glider file).
    #[arg(long)]
    pub wing: String,
}

#[derive(Args)]
pub struct ControlArgs {
    /// Net buoyancy (excess mass) m0: kg, or with a unit (20g); negative rises.
    #[arg(long, allow_hyphen_values = true, value_parser = mass)]
    pub m0: f64,
    /// Movable-mass displacement r_p1: m, or with a unit (6mm, 0.6cm); forward positive.
    #[arg(long, allow_hyphen_values = true, value_parser = length)]
    pub rp1: f64,
}

/// A campaign to process and where the results go.
#[derive(Args)]
pub struct JobArgs {
    /// Campaign folder (with campaign.toml).
    pub campaign: PathBuf,
    /// Output folder (default reports/<campaign name>).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Trials processed at once (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Redo every step, even those whose outputs are newer than their inputs.
    #[arg(long)]
    pub force: bool,
}

impl ControlArgs {
    pub fn controls(&self) -> Controls {
        Controls {
            m0_kg: self.m0,
            rp1_m: self.rp1,
        }
    }
}

// One Command is parsed per run, so the size of its largest variant costs nothing worth boxing for.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub enum Command {
    /// Every steady glide for given controls.
    Solve(SolveArgs),
    /// The controls that give a desired glide angle and speed (Leonard & Graver's inverse).
    Design(DesignArgs),
    /// Steady glides over a grid of controls (the paper's Table I), to CSV or Parquet.
    Scan(ScanArgs),
    /// The same design at other sizes (the paper's Table II).
    Scale(ScaleArgs),
    /// Calibrate the camera (intrinsics, distortion) and the glide plane from board images.
    Calibrate(CalibrateArgs),
    /// Tank coordinates of a pixel (or, with --to-pixel, the pixel of a tank point).
    Map(MapArgs),
    /// Track the glider through a tank video: position, pitch and quality per frame.
    Track(TrackArgs),
    /// The steady descent and ascent of a tracked trial: speed, glide angle, pitch, with errors.
    Segment(SegmentArgs),
    /// A whole campaign: calibrate once, then track and segment every trial in parallel.
    Batch(JobArgs),
    /// Identify drag, lift and moment coefficients of a wing set: from steady glides (segments.csv)
    /// or from whole trajectories (a batch output folder's tracks and the campaign's logs).
    Identify(IdentifyArgs),
    /// The whole pipeline: calibrate, track, segment, identify and write the report.
    Run(JobArgs),
    /// The figures and HTML report of a finished `run` (or `batch`) output folder, redrawn from its files.
    Report(ReportArgs),
    /// Plan the next trials: the (m0, r_p1) settings that shrink the coefficients' uncertainty most
    /// in a given tank (D-, A- or E-optimal), given the trials already run.
    Plan(PlanArgs),
    /// Simulate a whole tank campaign with known truth (videos, logs, calibration images).
    Synth(SynthArgs),
    /// Sagittal-plane dynamics from release at rest at the surface.
    Simulate(SimulateArgs),
    /// Fit a flight model to a glider's own logs (gliderflight .npy, Seaglider netCDF, CSV, or a
    /// tank campaign's logs): speed through the water and vertical water velocity, with intervals.
    Flight(FlightArgs),
}

/// The arguments of `glidelab flight`.
#[derive(Args)]
pub struct FlightArgs {
    /// The logs: gliderflight .npy files, Seaglider .nc files (or a folder of them), CSV logs (with
    /// --columns), or a tank campaign folder.
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// Output folder: flight.json, glider.toml (the fitted model), samples.csv, figures, index.html.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The flight model to start from (TOML; datasets/flight/ has examples). Default: the one the
    /// logs describe (a Seaglider file's constants, a tank campaign's glider file).
    #[arg(long)]
    pub glider: Option<PathBuf>,
    /// The column mapping of CSV logs (TOML).
    #[arg(long)]
    pub columns: Option<PathBuf>,
    /// A tank campaign's wing set.
    #[arg(long)]
    pub wing: Option<String>,
    /// Parameters to fit (cd0, cd_alpha2, cl_alpha, mass, volume, compressibility,
    /// thermal_expansion, volume_bias), or none to fly the model as it is.
    #[arg(long, default_value = "cd0,mass")]
    pub fit: String,
    /// steady (the steady glide at the measured pitch) or dynamic (added masses, the pitch as input).
    #[arg(long, default_value = "steady")]
    pub model: String,
    /// The dynamics' integration step.
    #[arg(long, default_value = "1s", value_parser = time)]
    pub step: f64,
    /// noise: each measurement over its own noise; equal: gliderflight's equal weights.
    #[arg(long, value_enum, default_value_t = Weighting::Noise)]
    pub weights: Weighting,
    /// Fit a measured speed through the water (an ADCP column) too: auto fits it when cl_alpha is
    /// fitted (the depth rate alone cannot separate lift from drag) and only compares otherwise.
    #[arg(long, value_enum, default_value_t = SpeedUse::Auto)]
    pub speed: SpeedUse,
    /// Where the buoyancy comes from (default: the hull's volume where hull parameters are fitted
    /// or the log gives none, else the log's own).
    #[arg(long, value_enum)]
    pub buoyancy: Option<BuoyancySource>,
    /// The reference density rho0 (kg/m^3), overriding the glider file's.
    #[arg(long)]
    pub rho0: Option<f64>,
    /// Leave out samples shallower than this: a depth (10, 10m), a pressure (10dbar) or a share of
    /// each dive's depth (10%).
    #[arg(long, default_value = "10%")]
    pub min_depth: String,
    /// Leave out samples deeper than this (a depth, a pressure or a share of each dive's depth).
    #[arg(long)]
    pub max_depth: Option<String>,
    /// Leave out samples this close to their dive's deepest point (a depth, a pressure or a share).
    #[arg(long, default_value = "10%")]
    pub above_bottom: String,
    /// Leave out samples pitched less than this (stalls); 0 keeps them.
    #[arg(long, default_value = "5deg", value_parser = angle)]
    pub min_pitch: f64,
    /// Keep turns (the buoyancy engine moving, the pitch against the buoyancy).
    #[arg(long)]
    pub keep_turns: bool,
}

/// Whether `glidelab flight` fits a measured speed.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SpeedUse {
    /// Fit it when cl_alpha is fitted; compare only otherwise.
    Auto,
    /// Fit it.
    Yes,
    /// Compare only.
    No,
}

/// The arguments of `glidelab solve`.
#[derive(Args)]
pub struct SolveArgs {
    #[command(flatten)]
    pub glider: GliderArgs,
    #[command(flatten)]
    pub controls: ControlArgs,
}

/// The arguments of `glidelab design`.
#[derive(Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub glider: GliderArgs,
    /// Glide-path angle: degrees (-25, -25deg) or radians (-0.44rad); negative descends.
    #[arg(long, allow_hyphen_values = true, value_parser = angle)]
    pub glide_angle: f64,
    /// Total speed: m/s, or with a unit (30cm/s).
    #[arg(long, value_parser = speed)]
    pub speed: f64,
}

/// The arguments of `glidelab scan`.
#[derive(Args)]
pub struct ScanArgs {
    #[command(flatten)]
    pub glider: GliderArgs,
    /// Net buoyancy range START:STOP:COUNT, for example 10g:40g:4.
    #[arg(long, allow_hyphen_values = true)]
    pub m0: String,
    /// Movable-mass range START:STOP:COUNT, for example 2mm:10mm:5.
    #[arg(long, allow_hyphen_values = true)]
    pub rp1: String,
    /// Output table (.csv or .parquet); without it the table is printed.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// The arguments of `glidelab scale`.
#[derive(Args)]
pub struct ScaleArgs {
    #[command(flatten)]
    pub glider: GliderArgs,
    #[command(flatten)]
    pub controls: ControlArgs,
    /// Length scale factors, comma separated.
    #[arg(long, default_value = "0.5,1,2,4")]
    pub scales: String,
    /// Dive depth h for the distance and energy per dive.
    #[arg(long, default_value = "10m", value_parser = length)]
    pub dive_depth: f64,
}

/// The arguments of `glidelab calibrate`.
#[derive(Args)]
pub struct CalibrateArgs {
    /// Board file (TOML: kind line-grid/chessboard/charuco, cols, rows, cell_m, line_width_m, marker_m,
    /// dictionary, origin_x_m, origin_z_m).
    #[arg(long)]
    pub board: PathBuf,
    /// Image of the board standing in the glide plane (fixes the tank coordinates).
    #[arg(long)]
    pub plane: Option<PathBuf>,
    /// Calibration images, folders of them, or calibration videos.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output camera file (OpenCV FileStorage YAML).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write a ROS camera_info YAML file.
    #[arg(long)]
    pub ros: Option<PathBuf>,
    /// Also write diagnostics into this folder: reprojection.png/.svg (residuals of every point)
    /// and plane_undistorted.png (the undistorted glide-plane view with the detected grid).
    #[arg(long)]
    pub diagnostics: Option<PathBuf>,
    /// Chessboard detector.
    #[arg(long, value_enum, default_value_t = ChessMethod::Classic)]
    pub detector: ChessMethod,
    /// Fit OpenCV's rational distortion model (k1 ... k6, p1, p2: eight coefficients) instead of
    /// k1 k2 p1 p2 k3, for strongly distorting (wide-angle or dome-port) lenses.
    #[arg(long)]
    pub rational: bool,
}

/// The arguments of `glidelab map`.
#[derive(Args)]
pub struct MapArgs {
    /// Camera file with the glide plane (from `calibrate --plane`).
    #[arg(long)]
    pub calib: PathBuf,
    /// Map a tank point (X Z, metres) to its pixel instead.
    #[arg(long)]
    pub to_pixel: bool,
    #[arg(allow_hyphen_values = true)]
    pub a: f64,
    #[arg(allow_hyphen_values = true)]
    pub b: f64,
}

/// The arguments of `glidelab track`.
#[derive(Args)]
pub struct TrackArgs {
    /// The video (anything OpenCV's FFmpeg backend reads).
    pub video: PathBuf,
    /// Camera file with the glide plane (from `calibrate --plane`).
    #[arg(long)]
    pub calib: PathBuf,
    /// Output track (CSV or Parquet; the other format is written beside it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Frame rate, when the container's is wrong or missing (frames per second); the container's
    /// timestamps are then not used either.
    #[arg(long)]
    pub fps: Option<f64>,
    /// Body pitch minus the pitch of the silhouette's principal axis (deg).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    pub pitch_offset: f64,
    /// Smallest silhouette that counts as the glider (pixels).
    #[arg(long, default_value_t = TrackOptions::default().min_area_px)]
    pub min_area: f64,
    /// Also write a superimposed-snapshots image (PNG), one snapshot per second.
    #[arg(long)]
    pub snapshots: Option<PathBuf>,
    /// The glider darker (dark) or lighter (light) than the scene behind it; auto chooses from
    /// the first frame that shows an object.
    #[arg(long, value_enum, default_value_t = glidelab::track::Polarity::Auto)]
    pub polarity: glidelab::track::Polarity,
    /// Also write an annotated video (.mp4, .avi or .mkv): per frame the outline, centroid,
    /// heading and quality flag.
    #[arg(long)]
    pub annotate: Option<PathBuf>,
    /// The glider file (glider.toml): with its length, the glider's apparent length tells how
    /// far from the calibrated plane it was released.
    #[arg(long)]
    pub glider: Option<PathBuf>,
}

/// The arguments of `glidelab segment`.
#[derive(Args)]
pub struct SegmentArgs {
    /// Track file from `glidelab track` (CSV or Parquet).
    pub track: PathBuf,
    /// The trial's onboard log (aligned with the video by matching depths).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Campaign folder or campaign.toml: the log's columns, the glider's water density, the tank.
    #[arg(long)]
    pub campaign: Option<PathBuf>,
}

/// The arguments of `glidelab identify`.
#[derive(Args)]
pub struct IdentifyArgs {
    /// steady: the steady segments; trajectory: every tracked frame and log sample, transient included.
    #[arg(long, value_enum, default_value_t = Method::Steady)]
    pub method: Method,
    /// segments.csv (or summary.csv) from `glidelab batch` (steady method, segments fitted as they
    /// are; with --campaign instead, they are corrected for the approach they still carry).
    #[arg(long, required_unless_present("campaign"))]
    pub segments: Option<PathBuf>,
    /// Campaign folder: trials.csv, the logs and campaign.toml (trajectory method; steady method
    /// with the segments.csv and tracks of the batch output folder).
    #[arg(long, required_if_eq("method", "trajectory"))]
    pub campaign: Option<PathBuf>,
    /// The batch output folder with the tracks and segments.csv (with --campaign; default reports/<campaign name>).
    #[arg(long)]
    pub tracks: Option<PathBuf>,
    #[command(flatten)]
    pub glider: GliderArgs,
    /// Parameters to fit (the others stay at the file's values). The trajectory method can also
    /// fit added_mass_axial_kg, added_mass_normal_kg and pitch_damping_n_m_s.
    #[arg(long, default_value_t = COEFFICIENT_NAMES.join(","))]
    pub fit: String,
    /// Pitch measurements to use (steady method).
    #[arg(long, value_enum, default_value_t = PitchSource::Any)]
    pub pitch: PitchSource,
    /// The tank's current (trajectory method): constant per trial (output error), random on top
    /// of that (the filter-error method: a Kalman filter in the fit, the current's intensity and
    /// correlation time estimated), or both fitted and averaged, their difference in the intervals.
    #[arg(long, value_enum, default_value_t = CurrentModel::Averaged)]
    pub current: CurrentModel,
    /// The measurement chain's systematic errors (trajectory method): fitted against the log
    /// (its depth: the video plane's scale and roll; its pitch: the tracked pitch's offset), or
    /// held at zero (the calibration and the tracker taken as exact).
    #[arg(long, value_enum, default_value_t = ChainModel::Fitted)]
    pub chain: ChainModel,
    /// Output glider file with the identified wing set (TOML); a JSON report is written beside it.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// The arguments of `glidelab report`.
#[derive(Args)]
pub struct ReportArgs {
    /// Campaign folder (with campaign.toml).
    pub campaign: PathBuf,
    /// The output folder (default reports/<campaign name>).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// The arguments of `glidelab plan`.
#[derive(Args)]
pub struct PlanArgs {
    #[command(flatten)]
    pub files: PlanFiles,
    /// The planned trials (CSV); the whole plan as JSON and its figure (.png, .svg) beside it.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write the synth spec (--spec) with the planned trials appended, to try the plan end to end.
    #[arg(long, requires = "spec")]
    pub spec_out: Option<PathBuf>,
}

/// The arguments of `glidelab synth`.
#[derive(Args)]
pub struct SynthArgs {
    /// Campaign spec (TOML).
    pub spec: PathBuf,
    /// Output folder; default datasets/<name>/.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// The arguments of `glidelab simulate`.
#[derive(Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub glider: GliderArgs,
    #[command(flatten)]
    pub controls: ControlArgs,
    /// Simulated time.
    #[arg(long, default_value = "30s", value_parser = time)]
    pub duration: f64,
    /// Stop at this depth, as a tank floor would.
    #[arg(long, value_parser = length)]
    pub max_depth: Option<f64>,
    /// Interval between output rows.
    #[arg(long, default_value = "0.05s", value_parser = time)]
    pub interval: f64,
    /// Output table (.csv or .parquet).
    #[arg(short, long)]
    pub output: PathBuf,
}
