//! An identification report (`identified/<wing>.json`): the [`Identification`] of one wing set,
//! with each [`Coefficient`], every measurement's [`TrialResidual`] and the leave-one-setting-out
//! predictions ([`LeaveOneOut`]).

use serde::{Deserialize, Serialize};

use crate::model::Wing;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coefficient {
    pub name: String,
    pub value: f64,
    pub se: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    /// Starting value (equation error, or the file's).
    pub start: f64,
    /// The glider file's value.
    pub prior: f64,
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResidual {
    pub id: String,
    pub m0_kg: f64,
    pub rp1_m: f64,
    pub speed_m_s: f64,
    pub speed_pred_m_s: f64,
    pub glide_angle_deg: f64,
    pub glide_angle_pred_deg: f64,
    pub pitch_deg: Option<f64>,
    pub pitch_pred_deg: f64,
    /// Weighted residuals (measured - predicted) / se.
    pub speed_z: f64,
    pub glide_angle_z: f64,
    pub pitch_z: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeaveOneOut {
    pub setting: String,
    pub speed_error_pct: f64,
    pub glide_angle_error_deg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identification {
    pub wing: String,
    pub coefficients: Vec<Coefficient>,
    /// Correlations between the fitted coefficients, in the order of `fitted`.
    pub fitted: Vec<String>,
    pub correlation: Vec<Vec<f64>>,
    pub measurements: usize,
    pub settings: usize,
    pub residual_count: usize,
    pub dof: usize,
    pub chi2: f64,
    pub chi2_per_dof: f64,
    /// The covariance was multiplied by chi^2 per degree of freedom.
    pub covariance_scaled: bool,
    pub start_method: String,
    pub iterations: u64,
    /// Singular values of the Jacobian with columns scaled to unit length, largest first.
    pub singular_values: Vec<f64>,
    /// Plain-words statements of what the data cannot determine.
    pub undetermined: Vec<String>,
    /// Other notes on the fit: how its intervals had to be found, what was corrected.
    #[serde(default)]
    pub notes: Vec<String>,
    pub residuals: Vec<TrialResidual>,
    pub leave_one_out: Vec<LeaveOneOut>,
    pub loo_rms_speed_pct: Option<f64>,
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
    pub trials: Vec<TrialFit>,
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedTrial {
    pub trial_id: String,
    pub reason: String,
}

/// One trial of a trajectory fit: its nuisance parameters, the scatter of its residuals per
/// channel, the leave-this-trial-out prediction, and the simulated trajectory (about 5 Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialFit {
    pub trial_id: String,
    pub m0_kg: f64,
    pub rp1_m: f64,
    pub release_s: f64,
    pub release_x_m: f64,
    pub release_z_m: f64,
    pub release_pitch_deg: f64,
    pub current_u_mm_s: f64,
    pub current_u_se_mm_s: f64,
    pub current_w_mm_s: f64,
    pub current_w_se_mm_s: f64,
    /// Fitted turn time, where the controls are a step (no pump or actuator in the log).
    pub turn_s: Option<f64>,
    /// Fitted end of the pump's run, where the controls come from the log.
    pub pump_end_s: Option<f64>,
    pub measurements: usize,
    pub outliers: usize,
    /// RMS residual per channel (mm for positions and depths, deg for pitch).
    pub rms: Vec<ChannelRms>,
    /// RMS of the residuals when this trial is predicted by the coefficients identified without
    /// it (only its release and current fitted), per channel.
    pub loo_rms: Vec<ChannelRms>,
    pub warnings: Vec<String>,
    /// Simulated (t s, x m, z m, pitch deg) with the identified parameters.
    pub simulated: Vec<[f64; 4]>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelRms {
    pub channel: String,
    pub unit: String,
    /// Mean of the residuals (simulated - measured): a bias shows here.
    pub mean: f64,
    pub rms: f64,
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
