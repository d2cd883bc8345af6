//! An identification report (`identified/<wing>.json`): the [`Identification`] of one wing set,
//! with each [`Coefficient`], every measurement's [`TrialResidual`] and the leave-one-setting-out
//! predictions ([`LeaveOneOut`]).

use serde::{Deserialize, Serialize};

use crate::model::Wing;

/// One coefficient (or body parameter) of an identification: its value, standard error and 95 % interval, where the
/// fit started and the glider file's value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coefficient {
    /// The coefficient's name (`cd0`, ..., `cm_alpha`, or a body parameter's key).
    pub name: String,
    /// The identified value (the file's where it was not fitted).
    pub value: f64,
    /// Its standard error (zero where not fitted).
    pub se: f64,
    /// The 95 % interval's lower end.
    pub ci_low: f64,
    /// The 95 % interval's upper end.
    pub ci_high: f64,
    /// Starting value (equation error, or the file's).
    pub start: f64,
    /// The glider file's value.
    pub prior: f64,
    /// Whether it was fitted (the others stay at the glider file's value).
    pub fitted: bool,
}

impl Coefficient {
    /// A coefficient fitted to (value, se) with the interval value -+ q se, or held at `prior`
    /// when `estimate` is None.
    pub fn new(name: &str, estimate: Option<(f64, f64)>, q: f64, start: f64, prior: f64) -> Self {
        let (value, se) = estimate.unwrap_or((prior, 0.0));
        Coefficient {
            name: name.into(),
            value,
            se,
            ci_low: value - q * se,
            ci_high: value + q * se,
            start,
            prior,
            fitted: estimate.is_some(),
        }
    }
}

/// One steady glide's measured and predicted speed, glide angle and pitch, and their residuals over their standard
/// errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResidual {
    /// The glide's identifier (trial and phase).
    pub id: String,
    /// Its net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Its movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Measured speed (m/s).
    pub speed_m_s: f64,
    /// Speed of the identified model's steady glide (m/s).
    pub speed_pred_m_s: f64,
    /// Measured glide angle (deg).
    pub glide_angle_deg: f64,
    /// Glide angle of the identified model's steady glide (deg).
    pub glide_angle_pred_deg: f64,
    /// Measured pitch (deg), where pitch was used.
    pub pitch_deg: Option<f64>,
    /// Pitch of the identified model's steady glide (deg).
    pub pitch_pred_deg: f64,
    /// Weighted residuals (measured - predicted) / se.
    pub speed_z: f64,
    /// (measured - predicted) / standard error of the glide angle.
    pub glide_angle_z: f64,
    /// (measured - predicted) / standard error of the pitch, where pitch was used.
    pub pitch_z: Option<f64>,
}

/// One setting left out of the fit and predicted by the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeaveOneOut {
    /// The wing set and setting left out ("large 20.0 g / 7.00 mm").
    pub setting: String,
    /// Predicted minus measured speed, in percent of the measured.
    pub speed_error_pct: f64,
    /// Predicted minus measured glide angle (deg).
    pub glide_angle_error_deg: f64,
}

/// What an identification found (`identified/<wing>.json`): the coefficients with their intervals and correlations,
/// the fit's statistics, what the data cannot determine, per-glide residuals (steady method) or per-trial fits
/// (trajectory method).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    /// The wing set identified.
    pub wing: String,
    /// The six coefficients, fitted or held, in the order of [`crate::model::COEFFICIENT_NAMES`].
    pub coefficients: Vec<Coefficient>,
    /// Correlations between the fitted coefficients, in the order of `fitted`.
    pub fitted: Vec<String>,
    /// Correlations of the fitted parameters (rows and columns in the order of `fitted`).
    pub correlation: Vec<Vec<f64>>,
    /// Steady glides (steady method) or trials (trajectory method) fitted.
    pub measurements: usize,
    /// Distinct (m0, r_p1) settings among them.
    pub settings: usize,
    /// Measured values the fit used.
    pub residual_count: usize,
    /// Degrees of freedom: the values used less the parameters fitted.
    pub dof: usize,
    /// The weighted sum of squared residuals.
    pub chi2: f64,
    /// chi^2 per degree of freedom.
    pub chi2_per_dof: f64,
    /// The covariance was multiplied by chi^2 per degree of freedom.
    pub covariance_scaled: bool,
    /// How the fit was started (equation error, or the glider file's values).
    pub start_method: String,
    /// Iterations of the least-squares solver.
    pub iterations: u64,
    /// Singular values of the Jacobian with columns scaled to unit length, largest first.
    pub singular_values: Vec<f64>,
    /// Plain-words statements of what the data cannot determine.
    pub undetermined: Vec<String>,
    /// Other notes on the fit: how its intervals had to be found, what was corrected.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Per steady glide, measured against predicted (steady method).
    pub residuals: Vec<TrialResidual>,
    /// Each setting left out and predicted by the others (steady method).
    pub leave_one_out: Vec<LeaveOneOut>,
    /// RMS of the left-out settings' speed errors (percent).
    pub loo_rms_speed_pct: Option<f64>,
    /// RMS of the left-out settings' glide angle errors (deg).
    pub loo_rms_glide_angle_deg: Option<f64>,
    /// How long the fit took (left out of the report file, so that reruns write the same bytes).
    #[serde(default)]
    pub seconds: f64,
    /// "steady" or "trajectory".
    #[serde(default = "steady_method")]
    pub method: String,
    /// How the standard errors and intervals were computed, in plain words.
    #[serde(default)]
    pub interval_method: String,
    /// Steady method: the scatter per channel (speed m/s, glide angle deg, pitch deg) added to
    /// every segment's standard errors, estimated from the residuals (zeros where none was needed).
    #[serde(default)]
    pub extra_scatter: Option<[f64; 3]>,
    /// What the trajectory method adds.
    #[serde(default)]
    pub trajectory: Option<TrajectoryReport>,
}

fn steady_method() -> String {
    "steady".into()
}

/// What the trajectory method adds to an [`Identification`]: the body parameters only the
/// transient shows, each trial's nuisance parameters and fit ([`TrialFit`]), and the trials it
/// could not use ([`SkippedTrial`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryReport {
    /// Added masses and pitch damping, fitted or held at the file's values.
    pub body: Vec<Coefficient>,
    /// The measurement chain's systematic errors (the video plane's scale and roll, the tracked
    /// pitch's offset), fitted where the log gives their reference, else held at zero (older
    /// reports have none).
    #[serde(default)]
    pub chain: Vec<Coefficient>,
    /// Per trial: its release, current, residuals and simulated path.
    pub trials: Vec<TrialFit>,
    /// The trials left out, with why.
    pub skipped: Vec<SkippedTrial>,
    /// Measurements left out as outliers (more than 5 sigma from the simulation).
    pub outliers: usize,
    /// Standard errors of the fitted parameters (order of `fitted`, then the fitted body
    /// parameters) from the Cramer-Rao bound, which takes the residuals as white: for comparison
    /// with the intervals given.
    pub crb_se: Vec<f64>,
    /// The names of `crb_se`, in order.
    pub crb_names: Vec<String>,
    /// Longest integration step of the simulation (s).
    pub integration_step_s: f64,
    /// The standard error each fitted parameter (order of `fitted`) has from the glide plane's
    /// calibration alone, included in its `se`: the fit repeated through the plane's pose moved
    /// within its covariance (empty where the batch kept no covariance, or without video).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plane_se: Vec<f64>,
    /// The random current the filter-error method estimated (absent for output error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_current: Option<RandomCurrent>,
    /// Where this result is the two current models' average (`--current averaged`): each
    /// model's own result, output error's first (empty for a single model's result).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub averaged_from: Vec<ModelResult>,
}

/// One current model's own result, where the trajectory method reports their average.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelResult {
    /// The current model: "constant" (output error) or "random" (the filter-error method).
    pub current: String,
    /// Its six coefficients.
    pub coefficients: Vec<Coefficient>,
    /// Its body parameters.
    pub body: Vec<Coefficient>,
    /// Its measurement chain.
    pub chain: Vec<Coefficient>,
    /// Its chi^2 per degree of freedom.
    pub chi2_per_dof: f64,
    /// How its intervals were made.
    pub interval_method: String,
}

impl ModelResult {
    /// The model in words, as the printout and the report name it.
    pub fn model_words(&self) -> &'static str {
        match self.current.as_str() {
            "constant" => "output error (constant current)",
            _ => "filter-error method (random current)",
        }
    }
}

/// The filter-error method's estimate of the tank's random current and of the noise of the
/// channels it moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RandomCurrent {
    /// Standard deviation per axis (mm/s).
    pub sigma_mm_s: f64,
    /// Correlation time (s).
    pub time_s: f64,
    /// Measurement noise of the video's X, the video's depth and the log's depth (mm).
    pub noise_mm: [f64; 3],
    /// The tracker's persistent error in the video's X and depth (mm, standard deviation).
    #[serde(default)]
    pub tracker_mm: [f64; 2],
    /// Its correlation time (s).
    #[serde(default)]
    pub tracker_time_s: f64,
}

/// A trial left out of a fit, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedTrial {
    /// The trial's identifier.
    pub trial_id: String,
    /// Why it was left out.
    pub reason: String,
}

/// One trial of a trajectory fit: its nuisance parameters, the scatter of its residuals per
/// channel, the leave-this-trial-out prediction, and the simulated trajectory (about 5 Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialFit {
    /// The trial's identifier.
    pub trial_id: String,
    /// Its descent's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Its descent's movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Fitted release time (s, video clock).
    pub release_s: f64,
    /// Fitted release point's X (m).
    pub release_x_m: f64,
    /// Fitted release point's depth (m).
    pub release_z_m: f64,
    /// Fitted pitch at release (deg).
    pub release_pitch_deg: f64,
    /// The trial's fitted constant current along the tank (mm/s).
    pub current_u_mm_s: f64,
    /// Its standard error (mm/s, Cramer-Rao).
    pub current_u_se_mm_s: f64,
    /// The trial's fitted constant current, vertical (down positive, mm/s).
    pub current_w_mm_s: f64,
    /// Its standard error (mm/s, Cramer-Rao).
    pub current_w_se_mm_s: f64,
    /// Fitted turn time, where the controls are a step (no pump or actuator in the log).
    pub turn_s: Option<f64>,
    /// Fitted end of the pump's run, where the controls come from the log.
    pub pump_end_s: Option<f64>,
    /// Measurements of the trial.
    pub measurements: usize,
    /// Of them, dropped as outliers.
    pub outliers: usize,
    /// RMS residual per channel (mm for positions and depths, deg for pitch).
    pub rms: Vec<ChannelRms>,
    /// RMS of the residuals when this trial is predicted by the coefficients identified without
    /// it (only its release and current fitted), per channel.
    pub loo_rms: Vec<ChannelRms>,
    /// What the trial's data lacked (a video starting after the release, a log without controls).
    pub warnings: Vec<String>,
    /// Simulated (t s, x m, z m, pitch deg) with the identified parameters.
    pub simulated: Vec<[f64; 4]>,
}

/// The RMS residual of one measurement channel of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelRms {
    /// The channel (`x`, `z`, `pitch`, `log_depth`, `log_pitch`).
    pub channel: String,
    /// Its unit as displayed (mm or deg).
    pub unit: String,
    /// Mean of the residuals (simulated - measured): a bias shows here.
    pub mean: f64,
    /// RMS of the residuals.
    pub rms: f64,
    /// Measurements of the channel.
    pub count: usize,
}

impl Identification {
    /// The identified wing set.
    pub fn wing_set(&self) -> Wing {
        let mut a = [0.0; 6];
        for (i, c) in self.coefficients.iter().enumerate() {
            a[i] = c.value;
        }
        Wing::from_array(a)
    }
}
