//! The command line's arguments (clap derive): [`Cli`], one [`Command`] per subcommand, and the
//! argument groups they share.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use glidelab::calib::ChessMethod;
use glidelab::error::Result;
use glidelab::identify::{Method, PitchSource};
use glidelab::model::Controls;
use glidelab::units::{parse_quantity, Dim};

#[derive(Parser)]
#[command(name = "glidelab", version, about = "Tank trials of miniature underwater gliders: from video and logs to hydrodynamic coefficients")]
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
        Controls { m0_kg: self.m0, rp1_m: self.rp1 }
    }
}

fn mass(s: &str) -> Result<f64> {
    parse_quantity(s, Dim::Mass)
}
fn length(s: &str) -> Result<f64> {
    parse_quantity(s, Dim::Length)
}
fn angle(s: &str) -> Result<f64> {
    parse_quantity(s, Dim::Angle)
}
fn speed(s: &str) -> Result<f64> {
    parse_quantity(s, Dim::Speed)
}
fn time(s: &str) -> Result<f64> {
    parse_quantity(s, Dim::Time)
}

// One Command is parsed per run, so the size of its largest variant costs nothing worth boxing for.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub enum Command {
    /// Every steady glide for given controls.
    Solve {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
    },
    /// The controls that give a desired glide angle and speed (Leonard & Graver's inverse).
    Design {
        #[command(flatten)]
        glider: GliderArgs,
        /// Glide-path angle: degrees (-25, -25deg) or radians (-0.44rad); negative descends.
        #[arg(long, allow_hyphen_values = true, value_parser = angle)]
        glide_angle: f64,
        /// Total speed: m/s, or with a unit (30cm/s).
        #[arg(long, value_parser = speed)]
        speed: f64,
    },
    /// Steady glides over a grid of controls (the paper's Table I), to CSV or Parquet.
    Scan {
        #[command(flatten)]
        glider: GliderArgs,
        /// Net buoyancy range START:STOP:COUNT, for example 10g:40g:4.
        #[arg(long, allow_hyphen_values = true)]
        m0: String,
        /// Movable-mass range START:STOP:COUNT, for example 2mm:10mm:5.
        #[arg(long, allow_hyphen_values = true)]
        rp1: String,
        /// Output table (.csv or .parquet); without it the table is printed.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// The same design at other sizes (the paper's Table II).
    Scale {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
        /// Length scale factors, comma separated.
        #[arg(long, default_value = "0.5,1,2,4")]
        scales: String,
        /// Dive depth h for the distance and energy per dive.
        #[arg(long, default_value = "10m", value_parser = length)]
        dive_depth: f64,
    },
    /// Calibrate the camera (intrinsics, distortion) and the glide plane from board images.
    Calibrate {
        /// Board file (TOML: kind line-grid/chessboard/charuco, cols, rows, cell_m, line_width_m, marker_m, dictionary, origin_x_m, origin_z_m).
        #[arg(long)]
        board: PathBuf,
        /// Image of the board standing in the glide plane (fixes the tank coordinates).
        #[arg(long)]
        plane: Option<PathBuf>,
        /// Calibration images, folders of them, or calibration videos.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output camera file (OpenCV FileStorage YAML).
        #[arg(short, long)]
        output: PathBuf,
        /// Also write a ROS camera_info YAML file.
        #[arg(long)]
        ros: Option<PathBuf>,
        /// Also write diagnostics into this folder: reprojection.png/.svg (residuals of every point)
        /// and plane_undistorted.png (the undistorted glide-plane view with the detected grid).
        #[arg(long)]
        diagnostics: Option<PathBuf>,
        /// Chessboard detector.
        #[arg(long, value_enum, default_value_t = ChessMethod::Classic)]
        detector: ChessMethod,
        /// Fit OpenCV's rational distortion model (k1 ... k6, p1, p2: eight coefficients) instead of
        /// k1 k2 p1 p2 k3, for strongly distorting (wide-angle or dome-port) lenses.
        #[arg(long)]
        rational: bool,
    },
    /// Tank coordinates of a pixel (or, with --to-pixel, the pixel of a tank point).
    Map {
        /// Camera file with the glide plane (from `calibrate --plane`).
        #[arg(long)]
        calib: PathBuf,
        /// Map a tank point (X Z, metres) to its pixel instead.
        #[arg(long)]
        to_pixel: bool,
        #[arg(allow_hyphen_values = true)]
        a: f64,
        #[arg(allow_hyphen_values = true)]
        b: f64,
    },
    /// Track the glider through a tank video: position, pitch and quality per frame.
    Track {
        /// The video (anything OpenCV's FFmpeg backend reads).
        video: PathBuf,
        /// Camera file with the glide plane (from `calibrate --plane`).
        #[arg(long)]
        calib: PathBuf,
        /// Output track (CSV or Parquet; the other format is written beside it).
        #[arg(short, long)]
        output: PathBuf,
        /// Frame rate, when the container's is wrong or missing (frames per second); the container's
        /// timestamps are then not used either.
        #[arg(long)]
        fps: Option<f64>,
        /// Body pitch minus the pitch of the silhouette's principal axis (deg).
        #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
        pitch_offset: f64,
        /// Smallest silhouette that counts as the glider (pixels).
        #[arg(long, default_value_t = 40.0)]
        min_area: f64,
        /// Also write a superimposed-snapshots image (PNG), one snapshot per second.
        #[arg(long)]
        snapshots: Option<PathBuf>,
        /// The glider darker (dark) or lighter (light) than the scene behind it; auto chooses from
        /// the first frame that shows an object.
        #[arg(long, value_enum, default_value_t = glidelab::track::Polarity::Auto)]
        polarity: glidelab::track::Polarity,
        /// Also write an annotated video (.mp4, .avi or .mkv): per frame the outline, centroid,
        /// heading and quality flag.
        #[arg(long)]
        annotate: Option<PathBuf>,
        /// The glider file (glider.toml): with its length, the glider's apparent length tells how
        /// far from the calibrated plane it was released.
        #[arg(long)]
        glider: Option<PathBuf>,
    },
    /// The steady descent and ascent of a tracked trial: speed, glide angle, pitch, with errors.
    Segment {
        /// Track file from `glidelab track` (CSV or Parquet).
        track: PathBuf,
        /// The trial's onboard log (aligned with the video by matching depths).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Campaign folder or campaign.toml: the log's columns, the glider's water density, the tank.
        #[arg(long)]
        campaign: Option<PathBuf>,
    },
    /// A whole campaign: calibrate once, then track and segment every trial in parallel.
    Batch(JobArgs),
    /// Identify drag, lift and moment coefficients of a wing set: from steady glides (segments.csv)
    /// or from whole trajectories (a batch output folder's tracks and the campaign's logs).
    Identify {
        /// steady: the steady segments; trajectory: every tracked frame and log sample, transient included.
        #[arg(long, value_enum, default_value_t = Method::Steady)]
        method: Method,
        /// segments.csv (or summary.csv) from `glidelab batch` (steady method, segments fitted as they
        /// are; with --campaign instead, they are corrected for the approach they still carry).
        #[arg(long, required_unless_present("campaign"))]
        segments: Option<PathBuf>,
        /// Campaign folder: trials.csv, the logs and campaign.toml (trajectory method; steady method
        /// with the segments.csv and tracks of the batch output folder).
        #[arg(long, required_if_eq("method", "trajectory"))]
        campaign: Option<PathBuf>,
        /// The batch output folder with the tracks and segments.csv (with --campaign; default reports/<campaign name>).
        #[arg(long)]
        tracks: Option<PathBuf>,
        #[command(flatten)]
        glider: GliderArgs,
        /// Parameters to fit (the others stay at the file's values). The trajectory method can also
        /// fit added_mass_axial_kg, added_mass_normal_kg and pitch_damping_n_m_s.
        #[arg(long, default_value = "cd0,cd_alpha2,cl0,cl_alpha,cm0,cm_alpha")]
        fit: String,
        /// Pitch measurements to use (steady method).
        #[arg(long, value_enum, default_value_t = PitchSource::Any)]
        pitch: PitchSource,
        /// Output glider file with the identified wing set (TOML); a JSON report is written beside it.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// The whole pipeline: calibrate, track, segment, identify and write the report.
    Run(JobArgs),
    /// The figures and HTML report of a finished `run` (or `batch`) output folder, redrawn from its files.
    Report {
        /// Campaign folder (with campaign.toml).
        campaign: PathBuf,
        /// The output folder (default reports/<campaign name>).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Plan the next trials: the (m0, r_p1) settings that shrink the coefficients' uncertainty most
    /// in a given tank (D-, A- or E-optimal), given the trials already run.
    Plan {
        #[command(flatten)]
        glider: GliderArgs,
        /// Identification report (identified/<wing>.json or -trajectory.json) whose coefficients to
        /// plan at; default the batch output's (--tracks), else the glider file's.
        #[arg(long, conflicts_with = "prior")]
        identified: Option<PathBuf>,
        /// Plan at the glider file's coefficients even where an identification exists.
        #[arg(long)]
        prior: bool,
        /// A synth spec: its tank and camera (the view), and with --spec-out the campaign to append the plan to.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// Campaign folder: its [tank]; with --tracks its batch output's camera, segments and identification.
        #[arg(long)]
        campaign: Option<PathBuf>,
        /// The batch output folder (camera.yaml, segments.csv, identified/) of the trials already run.
        #[arg(long)]
        tracks: Option<PathBuf>,
        /// Tank length (overrides the spec's or the campaign's).
        #[arg(long, value_parser = length)]
        tank_length: Option<f64>,
        /// Tank depth (overrides the spec's or the campaign's).
        #[arg(long, value_parser = length)]
        tank_depth: Option<f64>,
        /// Release point's distance from the near wall (default the spec's, else 0.4 m).
        #[arg(long, value_parser = length)]
        release_x: Option<f64>,
        /// Depth at which the glider turns (default the spec's, else 0.5 m above the floor).
        #[arg(long, value_parser = length)]
        turn_depth: Option<f64>,
        /// The glide plane's rectangle the camera sees, X0:X1,Z0:Z1 in metres (default from the camera).
        #[arg(long)]
        camera_view: Option<String>,
        /// Camera file with the glide plane (camera.yaml from calibrate or run), for the view.
        #[arg(long)]
        camera: Option<PathBuf>,
        /// segments.csv of the trials already run (default the batch output's).
        #[arg(long)]
        existing: Option<PathBuf>,
        /// Candidate net buoyancies START:STOP:COUNT, for example 10g:40g:30.
        #[arg(long)]
        m0: String,
        /// Candidate movable-mass positions START:STOP:COUNT, for example 2mm:12mm:30.
        #[arg(long, allow_hyphen_values = true)]
        rp1: String,
        /// Number of trials to plan (repeats of a setting count one each).
        #[arg(long)]
        trials: usize,
        /// a: the sum of the squared relative standard errors (the default); d: the determinant of
        /// the information; e: its smallest eigenvalue (the worst-determined combination).
        #[arg(long, value_enum, default_value_t = glidelab::plan::Criterion::A)]
        criterion: glidelab::plan::Criterion,
        /// The identification the trials serve: steady (only trials that settle in view count) or trajectory.
        #[arg(long, value_enum, default_value_t = glidelab::plan::PlanMethod::Steady)]
        method: glidelab::plan::PlanMethod,
        /// Coefficients the plan is for (the others held).
        #[arg(long, default_value = "cd0,cd_alpha2,cl0,cl_alpha,cm0,cm_alpha")]
        fit: String,
        /// Largest steady angle of attack a planned glide may have (the polars do not hold towards the stall).
        #[arg(long, default_value = "10deg", value_parser = angle)]
        max_alpha: f64,
        /// The planned trials (CSV); the whole plan as JSON and its figure (.png, .svg) beside it.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Write the synth spec (--spec) with the planned trials appended, to try the plan end to end.
        #[arg(long, requires = "spec")]
        spec_out: Option<PathBuf>,
    },
    /// Simulate a whole tank campaign with known truth (videos, logs, calibration images).
    Synth {
        /// Campaign spec (TOML).
        spec: PathBuf,
        /// Output folder; default datasets/<name>/.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Sagittal-plane dynamics from release at rest at the surface.
    Simulate {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
        /// Simulated time.
        #[arg(long, default_value = "30s", value_parser = time)]
        duration: f64,
        /// Stop at this depth, as a tank floor would.
        #[arg(long, value_parser = length)]
        max_depth: Option<f64>,
        /// Interval between output rows.
        #[arg(long, default_value = "0.05s", value_parser = time)]
        interval: f64,
        /// Output table (.csv or .parquet).
        #[arg(short, long)]
        output: PathBuf,
    },
}

