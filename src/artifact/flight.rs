//! What `glidelab flight` writes: the report (`flight.json`, a [`FlightReport`] with the fit's
//! settings ([`ModelKind`], [`BuoyancySource`], [`Weighting`], [`MaskOptions`] with its
//! [`DepthLimit`]s, the dives [`LeftOut`]), each
//! [`FlightEstimate`], each fitted [`DiveBias`], a [`DiveSummary`] per dive and the fit's
//! [`FlightStatistics`]) and the per-sample table (`samples.csv`, [`FlightRow`]s). The fitted
//! glider itself is a flight-model TOML ([`crate::model::FlightGlider`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::model::flight::{FlightGlider, SeagliderHydro};

// The settings a flight fit records in its report: the flight stage uses these types, and the
// report keeps them as they were.

/// Where the net buoyancy comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum BuoyancySource {
    /// The log's own (a Seaglider's `buoyancy`, a tank trial's m0).
    Logged,
    /// The hull: mass, volume, compressibility, thermal expansion, pumped volume and density.
    Volume,
}

/// Which model flies the log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The steady glide at each sample's pitch.
    Steady,
    /// The dynamics with the pitch as an input, integrated on a fixed step (s).
    Dynamic {
        /// The integration step (s).
        step_s: f64,
    },
}

/// How the two measurements (vertical speed, and a measured speed through the water) are weighed
/// against each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Weighting {
    /// Each measurement over its own noise, estimated from the residuals (glidelab's).
    Noise,
    /// Equal weights on the squared errors, and with a measured speed only the samples that have
    /// both (gliderflight's weights 0.5, 0.5).
    Equal,
}

/// A depth limit: in metres, as a pressure (gliderflight's example masks by pressure in dbar), or as
/// a share of each dive's deepest depth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthLimit {
    /// Metres.
    Depth(f64),
    /// A sea pressure (Pa).
    Pressure(f64),
    /// A share (0 to 1) of the dive's deepest depth.
    Share(f64),
}

/// The masks' thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MaskOptions {
    /// Samples shallower than this are near the surface.
    pub min_depth: DepthLimit,
    /// Samples deeper than this are left out (none by default).
    pub max_depth: Option<DepthLimit>,
    /// Samples within this of their dive's deepest point are at the bottom turn.
    pub above_bottom: DepthLimit,
    /// Samples whose |pitch| is below this (rad) are stalled.
    pub min_pitch_rad: f64,
    /// Leave out turns: the buoyancy engine moving, or the pitch against the buoyancy.
    pub turns: bool,
}

/// A dive that could not be used, and why.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct LeftOut {
    /// The dive (or file).
    pub dive: String,
    /// Why it was left out.
    pub reason: String,
}

/// One parameter of a flight fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightEstimate {
    /// Its name (`cd0`, `mass`, ...).
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// The fitted value (the glider file's where not fitted).
    pub value: f64,
    /// Where the fit started (the glider file's value).
    pub start: f64,
    /// Its standard error: the delete-one-dive jackknife's (NaN with too few dives; zero where
    /// not fitted).
    pub se: f64,
    /// The 95 % interval's lower end (Student's t with one less degree of freedom than dives).
    pub ci_low: f64,
    /// The 95 % interval's upper end.
    pub ci_high: f64,
    /// The least-squares standard error, as if every sample's error were independent: shown to
    /// say how much the water's motion widens the honest one.
    pub se_white: f64,
    /// Whether it was fitted.
    pub fitted: bool,
}

/// One dive's fitted volume bias.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiveBias {
    /// The dive.
    pub dive: String,
    /// The bias added to the buoyancy engine's volume (m^3).
    pub value_m3: f64,
    /// Its standard error (the dive's residuals' long-run variance, with the globals').
    pub se_m3: f64,
    /// The 95 % interval's lower end.
    pub ci_low_m3: f64,
    /// The 95 % interval's upper end.
    pub ci_high_m3: f64,
}

/// One dive's fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiveSummary {
    /// The dive.
    pub dive: String,
    /// Its samples.
    pub samples: usize,
    /// Those the fit used.
    pub used: usize,
    /// Its deepest depth (m).
    pub max_depth_m: f64,
    /// RMS of modelled minus measured vertical speed over the samples used (m/s).
    pub vertical_rms_m_s: f64,
    /// Mean of modelled minus measured vertical speed (m/s).
    pub vertical_bias_m_s: f64,
    /// RMS of modelled minus measured speed, where measured (m/s).
    pub speed_rms_m_s: Option<f64>,
}

/// The fit as a whole.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightStatistics {
    /// Samples the fit used.
    pub samples_used: usize,
    /// RMS of modelled minus measured vertical speed over them (m/s).
    pub vertical_rms_m_s: f64,
    /// Mean of modelled minus measured vertical speed (m/s).
    pub vertical_bias_m_s: f64,
    /// Samples used that have a measured speed.
    pub speed_samples: usize,
    /// RMS of modelled minus measured speed over them (m/s).
    pub speed_rms_m_s: Option<f64>,
    /// Mean of modelled minus measured speed (m/s).
    pub speed_bias_m_s: Option<f64>,
    /// Median |modelled minus the file's own modelled speed| over the samples with both (m/s).
    pub peer_speed_median_abs_m_s: Option<f64>,
    /// Dives in the jackknife.
    pub jackknife_dives: usize,
    /// Levenberg-Marquardt iterations of the main fit.
    pub iterations: u64,
    /// Wall time of the main fit alone (s).
    pub fit_seconds: f64,
    /// Wall time of reading's last steps, the fit and its intervals (s).
    pub seconds: f64,
}

/// The report of `glidelab flight` (`flight.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightReport {
    /// The kind of log read.
    pub format: String,
    /// The files read.
    pub inputs: Vec<String>,
    /// Steady or dynamic.
    pub model: ModelKind,
    /// Where the buoyancy came from.
    pub buoyancy: BuoyancySource,
    /// How the measurements were weighted.
    pub weighting: Weighting,
    /// Whether a measured speed was fitted.
    pub speed_fitted: bool,
    /// The masks' thresholds.
    pub masks: MaskOptions,
    /// How many samples each mask left out (and `used`).
    pub masked: BTreeMap<String, usize>,
    /// The glider the fit started from.
    pub start: FlightGlider,
    /// The fitted glider.
    pub glider: FlightGlider,
    /// The fitted glider's wing as a Seaglider's constants, where it has that form.
    pub seaglider: Option<SeagliderHydro>,
    /// Every parameter, fitted or held.
    pub parameters: Vec<FlightEstimate>,
    /// The fitted volume biases, one per dive.
    pub volume_biases: Vec<DiveBias>,
    /// Correlations of the fitted global parameters (the jackknife's), in `parameters`' order of
    /// the fitted ones.
    pub correlations: Vec<Vec<f64>>,
    /// The fit as a whole.
    pub fit: FlightStatistics,
    /// Each dive's fit.
    pub dives: Vec<DiveSummary>,
    /// Dives and files left out, with why.
    pub left_out: Vec<LeftOut>,
    /// What the data cannot determine, in words.
    pub undetermined: Vec<String>,
    /// Notes on the fit.
    pub notes: Vec<String>,
    /// Problems in reading that did not stop it.
    pub warnings: Vec<String>,
}

/// One sample of the per-sample table (`samples.csv`). Vertical speeds are positive up.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FlightRow {
    /// Time (s, the log's clock).
    pub t_s: f64,
    /// The dive.
    pub dive: String,
    /// Depth (m).
    pub depth_m: f64,
    /// Pitch (deg).
    pub pitch_deg: f64,
    /// Net buoyancy force, positive up (N).
    pub buoyancy_n: f64,
    /// Angle of attack (deg; empty where the steady model has no glide).
    pub alpha_deg: Option<f64>,
    /// Speed through the water (m/s).
    pub speed_m_s: f64,
    /// Horizontal speed through the water (m/s).
    pub horizontal_m_s: f64,
    /// Modelled vertical speed (m/s).
    pub vertical_model_m_s: f64,
    /// Measured vertical speed, minus the depth rate (m/s).
    pub vertical_measured_m_s: f64,
    /// Vertical water velocity: measured minus modelled (m/s).
    pub water_vertical_m_s: f64,
    /// Measured speed through the water, where there is one (m/s).
    pub speed_measured_m_s: Option<f64>,
    /// The file's own modelled speed, where it has one (m/s).
    pub speed_peer_m_s: Option<f64>,
    /// Used, or why not (`surface`, `bottom`, `turn`, `stall`, ...).
    pub mask: String,
}
