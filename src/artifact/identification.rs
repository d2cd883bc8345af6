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
    pub residuals: Vec<TrialResidual>,
    pub leave_one_out: Vec<LeaveOneOut>,
    pub loo_rms_speed_pct: Option<f64>,
    pub loo_rms_glide_angle_deg: Option<f64>,
    /// How long the fit took (left out of the report file, so that reruns write the same bytes).
    #[serde(default)]
    pub seconds: f64,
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
