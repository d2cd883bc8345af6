//! Starting values for the trajectory fit by equation error on the trajectories themselves
//! ([`equation_error_start`]): output error from coefficients far from the truth can settle in a
//! local minimum (the simulated pitch oscillation out of step with the measured one), so the
//! flight-test practice is followed: differentiate the measured motion, take the hydrodynamic
//! forces and moment as what the model's other terms leave unexplained, and regress the
//! coefficients on the angle of attack.
//!
//! Velocities and accelerations come from a local quadratic fit over +-[`HALF_WINDOW_S`] around
//! each frame; the forces from the model's own body equations (model::dynamics) with the
//! hydrodynamic terms switched off, so no physics is written here.

use super::data::{Channel, TrialRecord};
use crate::model::dynamics::{body_derivatives, body_masses};
use crate::model::{Glider, Wing};

/// Half the width of the local quadratic fit (s).
pub const HALF_WINDOW_S: f64 = 0.4;
/// Frames slower than this (m/s) carry too little dynamic pressure to weigh the forces.
const MIN_SPEED_M_S: f64 = 0.05;

/// Value, first and second derivative at `tc` of the quadratic that best fits (t, y) near it.
fn local_quadratic(t: &[f64], y: &[f64], tc: f64) -> Option<[f64; 3]> {
    let (mut s, mut b) = ([0.0; 5], [0.0; 3]);
    for (ti, yi) in t.iter().zip(y) {
        let d = ti - tc;
        let mut p = 1.0;
        for k in 0..5 {
            s[k] += p;
            if k < 3 {
                b[k] += p * yi;
            }
            p *= d;
        }
    }
    let m = nalgebra::Matrix3::new(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
    let c = m.try_inverse()? * nalgebra::Vector3::new(b[0], b[1], b[2]);
    Some([c[0], c[1], 2.0 * c[2]])
}

/// Per frame of a trial: (alpha, C_D, C_L, C_M) where the glider moves, with glider `g`'s body
/// (added masses, inertia) and the release guessed from the record.
fn samples(g: &Glider, rec: &TrialRecord) -> Vec<[f64; 4]> {
    let mut frames: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut k = 0;
    while k + 2 < rec.obs.len() {
        let (a, b, c) = (rec.obs[k], rec.obs[k + 1], rec.obs[k + 2]);
        if a.channel == Channel::X
            && b.channel == Channel::Z
            && c.channel == Channel::Pitch
            && a.t_s == b.t_s
            && b.t_s == c.t_s
        {
            frames.push((a.t_s, a.value, b.value, c.value));
            k += 3;
        } else {
            k += 1;
        }
    }
    let release = rec.release_guess[0];
    let mut hydro_free = *g;
    hydro_free.wing = Wing::from_array([0.0; 6]);
    let q_area = g.half_rho_s();
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0, 0);
    for i in 0..frames.len() {
        let tc = frames[i].0;
        if tc < release + 2.0 * HALF_WINDOW_S || tc > frames[frames.len() - 1].0 - HALF_WINDOW_S {
            continue;
        }
        while frames[lo].0 < tc - HALF_WINDOW_S {
            lo += 1;
        }
        while hi < frames.len() && frames[hi].0 <= tc + HALF_WINDOW_S {
            hi += 1;
        }
        let w = &frames[lo..hi];
        if w.len() < 7 {
            continue;
        }
        let t: Vec<f64> = w.iter().map(|f| f.0).collect();
        let fit =
            |sel: fn(&(f64, f64, f64, f64)) -> f64| local_quadratic(&t, &w.iter().map(sel).collect::<Vec<f64>>(), tc);
        let (Some(x), Some(z), Some(th)) = (fit(|f| f.1), fit(|f| f.2), fit(|f| f.3)) else {
            continue;
        };
        let (s, c) = th[0].sin_cos();
        let q = th[1];
        let v1 = x[1] * c - z[1] * s;
        let v3 = x[1] * s + z[1] * c;
        let dv1 = x[2] * c - x[1] * s * q - z[2] * s - z[1] * c * q;
        let dv3 = x[2] * s + x[1] * c * q + z[2] * c - z[1] * s * q;
        let speed = v1.hypot(v3);
        if speed < MIN_SPEED_M_S {
            continue;
        }
        let controls = rec
            .schedule
            .at(tc, rec.schedule.extra_guess(rec.turn_guess_s).unwrap_or(f64::INFINITY));
        let free = body_derivatives(&hydro_free, controls, v1, v3, q, th[0]);
        let (m1, m3) = body_masses(g, controls);
        let (h1, h3) = ((dv1 - free[0]) * m1, (dv3 - free[1]) * m3);
        let alpha = crate::model::physics::angle_of_attack(v1, v3);
        let (sa, ca) = alpha.sin_cos();
        let lift = h1 * sa - h3 * ca;
        let drag = -h1 * ca - h3 * sa;
        let moment = (th[2] - free[2]) * g.body.pitch_inertia_kg_m2;
        let dyn_q = q_area * speed * speed;
        out.push([alpha, drag / dyn_q, lift / dyn_q, moment / dyn_q]);
    }
    out
}

/// Linear least squares of y on the given regressor columns.
fn regress(rows: &[(Vec<f64>, f64)]) -> Option<Vec<f64>> {
    let n = rows.first()?.0.len();
    let a = nalgebra::DMatrix::from_fn(rows.len(), n, |r, c| rows[r].0[c]);
    let b = nalgebra::DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let x = a.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(x.iter().copied().collect())
}

/// The six coefficients by equation error over every trial's moving frames, or None when the
/// frames are too few or the result is not a glider's (drag not positive, lift slope not
/// positive, or the pitch moment not restoring).
pub fn equation_error_start(g: &Glider, trials: &[TrialRecord]) -> Option<[f64; 6]> {
    let all: Vec<[f64; 4]> = trials
        .iter()
        .flat_map(|t| samples(g, t))
        .filter(|s| s.iter().all(|v| v.is_finite()))
        .collect();
    if all.len() < 30 {
        return None;
    }
    let drag: Vec<(Vec<f64>, f64)> = all.iter().map(|s| (vec![1.0, s[0] * s[0]], s[1])).collect();
    let lift: Vec<(Vec<f64>, f64)> = all.iter().map(|s| (vec![1.0, s[0]], s[2])).collect();
    let moment: Vec<(Vec<f64>, f64)> = all.iter().map(|s| (vec![1.0, s[0]], s[3])).collect();
    let (d, l, m) = (regress(&drag)?, regress(&lift)?, regress(&moment)?);
    let c = [d[0], d[1], l[0], l[1], m[0], m[1]];
    (c[0] > 0.0 && c[3] > 0.0 && c[5] < 0.0).then_some(c)
}
