//! The forward model of the trajectory method: the project's dynamics (model::dynamics, the same
//! RK4 step as `simulate`) integrated from a trial's release through its measured times, with the
//! trial's controls and a constant water current ([`predict`]). Principal items: the physical
//! [`PARAMETER_NAMES`] a fit may estimate ([`glider_with`] puts them in a glider) and the per-trial
//! nuisance parameters ([`NUISANCE_NAMES`]).

use super::chain::Chain;
use super::data::{Obs, TrialRecord};
use crate::error::{Error, Result};
use crate::model::dynamics::{rk4_step, State};
use crate::model::{Glider, Wing};

/// What a trajectory fit may estimate: the six coefficients, then the added masses and the pitch
/// damping, which only the transient shows, then the measurement chain's systematic errors
/// (the `chain` module).
pub const PARAMETER_NAMES: [&str; 12] = [
    "cd0",
    "cd_alpha2",
    "cl0",
    "cl_alpha",
    "cm0",
    "cm_alpha",
    "added_mass_axial_kg",
    "added_mass_normal_kg",
    "pitch_damping_n_m_s",
    "plane_scale",
    "plane_roll_rad",
    "video_pitch_offset_rad",
];

/// A typical size of each parameter, for finite-difference steps and scaling.
pub(crate) const PARAMETER_SCALES: [f64; 12] = [0.1, 1.0, 0.01, 1.0, 1e-3, 0.1, 0.1, 0.1, 0.01, 1e-3, 1e-3, 1e-3];

/// Per-trial nuisance parameters: the release (time, position, pitch), the current, and the turn
/// time where the controls are a step, or the pump's end where they come from a log.
pub const NUISANCE_NAMES: [&str; 7] = [
    "release_s",
    "release_x_m",
    "release_z_m",
    "release_pitch_rad",
    "current_u_m_s",
    "current_w_m_s",
    "turn_or_pump_end_s",
];
/// A typical size of each nuisance parameter, for finite-difference steps and scaling.
pub(crate) const NUISANCE_SCALES: [f64; 7] = [1.0, 1.0, 1.0, 1.0, 0.01, 0.01, 1.0];

/// Where each nuisance parameter sits in a trial's slice of the parameter vector (the order of
/// [`NUISANCE_NAMES`]).
pub mod nuisance {
    /// The release time (s).
    pub(crate) const RELEASE_S: usize = 0;
    /// The release point (m) and pitch (rad).
    pub(crate) const RELEASE_X: usize = 1;
    pub(crate) const RELEASE_Z: usize = 2;
    pub(crate) const RELEASE_PITCH: usize = 3;
    /// The constant current (m/s), horizontal and vertical.
    pub(crate) const CURRENT_U: usize = 4;
    pub(crate) const CURRENT_W: usize = 5;
    pub(crate) const CURRENT: [usize; 2] = [CURRENT_U, CURRENT_W];
    /// The turn time of step controls, or the pump's end of logged ones (s); only where the
    /// trial's schedule has one.
    pub(crate) const SCHEDULE: usize = 6;
}

/// The range of [`PARAMETER_NAMES`] that are hydrodynamic coefficients (a wing set's), and the
/// range that are body parameters (added masses and pitch damping).
pub(crate) const COEFFICIENT_PARAMETERS: std::ops::Range<usize> = 0..6;
pub(crate) const BODY_PARAMETERS: std::ops::Range<usize> = 6..9;

/// A trial's nuisance parameters by name: a view of its slice of the parameter vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nuisance {
    /// The release time (s, video clock).
    pub release_s: f64,
    /// The release point's X (m).
    pub release_x_m: f64,
    /// The release point's depth (m).
    pub release_z_m: f64,
    /// The pitch at release (rad).
    pub release_pitch_rad: f64,
    /// The constant current (u, w) in the tank frame (m/s).
    pub current_m_s: (f64, f64),
    /// The turn time or the pump's end (s), where the schedule has one.
    pub schedule_s: Option<f64>,
}

impl Nuisance {
    /// The named view of a trial's slice `local` (in [`NUISANCE_NAMES`]' order).
    pub fn of(local: &[f64]) -> Self {
        use nuisance::*;
        Nuisance {
            release_s: local[RELEASE_S],
            release_x_m: local[RELEASE_X],
            release_z_m: local[RELEASE_Z],
            release_pitch_rad: local[RELEASE_PITCH],
            current_m_s: (local[CURRENT_U], local[CURRENT_W]),
            schedule_s: local.get(SCHEDULE).copied(),
        }
    }
}

/// Longest integration step (s). The release transient's fastest mode (the pitch oscillation)
/// has a period of about a second; a test checks that this step matches a five times finer one
/// within 1e-5 m and rad, a hundred times below the tracking noise.
pub const STEP_S: f64 = 0.02;

/// The parameter values of a glider, in the order of [`PARAMETER_NAMES`] (the measurement
/// chain's at zero: no systematic error).
pub fn parameters_of(g: &Glider) -> [f64; 12] {
    let w = g.wing.to_array();
    let b = &g.body;
    [
        w[0],
        w[1],
        w[2],
        w[3],
        w[4],
        w[5],
        b.added_mass_axial_kg,
        b.added_mass_normal_kg,
        b.pitch_damping_n_m_s,
        0.0,
        0.0,
        0.0,
    ]
}

/// `base` with the parameters `fit` (indices into [`PARAMETER_NAMES`]) set to `p` (the
/// measurement chain's are not the glider's: [`Chain::of`] takes them).
pub fn glider_with(base: &Glider, fit: &[usize], p: &[f64]) -> Glider {
    let mut a = parameters_of(base);
    for (k, &i) in fit.iter().enumerate() {
        a[i] = p[k];
    }
    let mut g = *base;
    g.wing = Wing::from_array([a[0], a[1], a[2], a[3], a[4], a[5]]);
    g.body.added_mass_axial_kg = a[6];
    g.body.added_mass_normal_kg = a[7];
    g.body.pitch_damping_n_m_s = a[8];
    g
}

/// How many nuisance parameters a trial has.
pub(crate) fn nuisance_count(rec: &TrialRecord) -> usize {
    nuisance::SCHEDULE + usize::from(rec.schedule.extra_guess(0.0).is_some())
}

/// The first guess of a trial's nuisance parameters.
pub fn nuisance_guess(rec: &TrialRecord) -> Vec<f64> {
    let [t0, x0, z0, th0] = rec.release_guess;
    let mut v = vec![t0, x0, z0, th0, 0.0, 0.0];
    v.extend(rec.schedule.extra_guess(rec.turn_guess_s));
    v
}

/// The simulated state at every distinct measurement time of `rec` (held still before the
/// release), calling `visit(obs index, state)` for each measurement. Err names where the glide
/// leaves the model's valid range.
pub fn integrate(g: &Glider, rec: &TrialRecord, local: &[f64], visit: impl FnMut(usize, &State)) -> Result<()> {
    integrate_until(g, rec, local, rec.obs.len(), visit)
}

/// [`integrate`] through the first `count` measurements only.
pub(crate) fn integrate_until(
    g: &Glider,
    rec: &TrialRecord,
    local: &[f64],
    count: usize,
    mut visit: impl FnMut(usize, &State),
) -> Result<()> {
    let n = Nuisance::of(local);
    let (t0, flow) = (n.release_s, n.current_m_s);
    let extra = n.schedule_s.unwrap_or(f64::INFINITY);
    let held = State::at_rest(n.release_x_m, n.release_z_m, n.release_pitch_rad);
    let mut s = held;
    let mut t = t0;
    let mut knot = 0;
    for (k, o) in rec.obs.iter().enumerate().take(count) {
        if o.t_s <= t0 {
            visit(k, &held);
            continue;
        }
        if o.t_s > t {
            let n = ((o.t_s - t) / STEP_S).ceil().max(1.0);
            let h = (o.t_s - t) / n;
            for i in 0..n as usize {
                let mid = t + (i as f64 + 0.5) * h;
                s = rk4_step(g, rec.schedule.at_from(mid, extra, &mut knot), &s, flow, h);
            }
            t = o.t_s;
            let v = s.speed();
            if !(v.is_finite() && v < 5.0 && s.theta.abs() < 3.0 * std::f64::consts::PI) {
                return Err(Error::input(format!(
                    "the simulated glide leaves the model's valid range at t = {t:.2} s (speed {v:.2} m/s, pitch {:.0} \
                        deg)",
                    s.theta.to_degrees()
                )));
            }
        }
        visit(k, &s);
    }
    Ok(())
}

/// Predicted value of every measurement of `rec` for glider `g` and nuisance parameters `local`,
/// measured without systematic error.
pub fn predict(g: &Glider, rec: &TrialRecord, local: &[f64]) -> Result<Vec<f64>> {
    predict_seen(g, Chain::default(), rec, local)
}

/// [`predict`] as measurement chain `chain` sees the glide.
pub fn predict_seen(g: &Glider, chain: Chain, rec: &TrialRecord, local: &[f64]) -> Result<Vec<f64>> {
    let seen = chain.for_trial(rec);
    let mut out = vec![0.0; rec.obs.len()];
    integrate(g, rec, local, |k, s| out[k] = seen.observe(s, rec.obs[k].channel))?;
    Ok(out)
}

/// Simulated measurements of a trial: the predictions of `g` and `local` at the times and
/// channels of `like` (a record whose values are replaced), for tests and coverage studies.
pub fn simulated(g: &Glider, like: &TrialRecord, local: &[f64]) -> Result<TrialRecord> {
    let values = predict(g, like, local)?;
    let mut rec = like.clone();
    for (o, v) in rec.obs.iter_mut().zip(values) {
        *o = Obs { value: v, ..*o };
    }
    Ok(rec)
}
