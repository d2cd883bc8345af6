//! The filter-error method's water ([`Water`]): the tank's current as a first-order Gauss-Markov
//! (Ornstein-Uhlenbeck) process per axis on top of each trial's fitted constant current, and the
//! Kalman filter that turns a trial's position residuals into its innovations ([`whiten`]).
//!
//! A uniform current does not change the forces on the glider (they depend on its velocity
//! through the water), only where the water carries it: the measured X and depth are the
//! simulation's plus the current's integral D(t) since the release. So the filter needs no
//! linearisation of the dynamics: per axis it is the exact linear filter of the state (D, u) with
//! the integrated Ornstein-Uhlenbeck process's exact discretisation, measuring D through the
//! residuals of the video's X (the X axis) and of the video's and the log's depth (the Z axis).
//! The video's positions carry a third state per axis, the tracker's error that persists from
//! frame to frame (another first-order Gauss-Markov process, which the log's depth does not see):
//! without it the likelihood takes that error, 0.1 to 0.4 mm over a few frames, for a current
//! of several mm/s changing within 0.2 s. Pitch is not moved by a current and keeps its weighted
//! residuals. The innovations divided by their standard deviations are white when the model is
//! right, so least squares on them is the maximum-likelihood fit (Maine & Iliff's filter-error
//! method, Jategaonkar ch. 5) and their information matrix gives honest bounds; the constant
//! current alone is the special case of a current with no variance. The process's variance and
//! correlation time, the tracker's error's and the channels' noise are estimated by maximising
//! the innovations' likelihood with the trajectory held ([`estimate_water`], Nelder-Mead in
//! argmin), alternating with the coefficients' fit.

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::data::{Channel, TrialRecord};

/// The random part of the tank's water, and the noise of the channels it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Water {
    /// Standard deviation of the random current per axis (m/s).
    pub sigma_m_s: f64,
    /// Its correlation time (s).
    pub time_s: f64,
    /// Measurement noise (m) of the video's X, the video's depth and the log's depth.
    pub noise_m: [f64; 3],
    /// Standard deviation (m) of the tracker's persistent error in the video's X and depth: a
    /// first-order Gauss-Markov process per axis that the log's depth does not see.
    pub tracker_m: [f64; 2],
    /// Its correlation time (s).
    pub tracker_time_s: f64,
}

/// The channel's slot in [`Water::noise_m`], the axis it measures (0: X, 1: depth) and whether
/// the tracker's error is in it (the video's channels), for the channels a current moves.
fn slot(c: Channel) -> Option<(usize, usize, bool)> {
    match c {
        Channel::X => Some((0, 0, true)),
        Channel::Z => Some((1, 1, true)),
        Channel::LogDepth => Some((2, 1, false)),
        Channel::Pitch | Channel::LogPitch => None,
    }
}

/// Below this ratio of step to correlation time the integrated process's variance is taken from
/// its series (the closed form loses its digits to cancellation there).
const SERIES_BELOW: f64 = 1e-3;

/// The exact transition of (D, u) over `dt` for a process of `sigma` and `tau`: the factor a =
/// exp(-dt/tau), the gain of u into D, and the process noise covariance [DD, Du, uu].
fn transition(sigma: f64, tau: f64, dt: f64) -> (f64, f64, [f64; 3]) {
    let x = dt / tau;
    let a = (-x).exp();
    let one_minus_a = -(-x).exp_m1();
    let s2 = sigma * sigma;
    // Var of the integral of the process's noise over dt, over (sigma tau)^2: 2x - 3 + 4a - a^2.
    let dd = if x < SERIES_BELOW {
        x * x * x * (2.0 / 3.0 - 0.5 * x)
    } else {
        2.0 * x - 3.0 + 4.0 * a - a * a
    };
    (
        a,
        tau * one_minus_a,
        [
            s2 * tau * tau * dd,
            s2 * tau * one_minus_a * one_minus_a,
            s2 * (1.0 - a * a),
        ],
    )
}

/// The Kalman filter of one axis: the mean and covariance of (D, u, e) at time `t`, where D is
/// how far the current has carried the glider, u the current's deviation and e the tracker's
/// persistent error in the video's position on this axis.
struct AxisFilter {
    t: f64,
    x: Vector3<f64>,
    p: Matrix3<f64>,
}

impl AxisFilter {
    /// At the release `t0`: nothing carried yet, the current's deviation from its trial mean and
    /// the tracker's error drawn from their stationary processes.
    fn at_release(t0: f64, w: &Water, axis: usize) -> Self {
        AxisFilter {
            t: t0,
            x: Vector3::zeros(),
            p: Matrix3::from_diagonal(&Vector3::new(0.0, w.sigma_m_s.powi(2), w.tracker_m[axis].powi(2))),
        }
    }
    fn advance(&mut self, t: f64, w: &Water, axis: usize) {
        if t <= self.t {
            return;
        }
        let dt = t - self.t;
        let (a, g, q) = transition(w.sigma_m_s, w.time_s, dt);
        let b = (-dt / w.tracker_time_s).exp();
        let f = Matrix3::new(1.0, g, 0.0, 0.0, a, 0.0, 0.0, 0.0, b);
        let qe = w.tracker_m[axis].powi(2) * (1.0 - b * b);
        let q = Matrix3::new(q[0], q[1], 0.0, q[1], q[2], 0.0, 0.0, 0.0, qe);
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + q;
        self.t = t;
    }
    /// Measures D (+ e where `tracked`) + noise of variance `r` as `s`: the innovation and its
    /// variance.
    fn update(&mut self, s: f64, r: f64, tracked: bool) -> (f64, f64) {
        let h = Vector3::new(1.0, 0.0, if tracked { 1.0 } else { 0.0 });
        let ph = self.p * h;
        let var = h.dot(&ph) + r;
        let nu = s - h.dot(&self.x);
        let k = ph / var;
        self.x += k * nu;
        self.p -= k * ph.transpose();
        (nu, var)
    }
}

/// The innovations of trial `rec`'s measurements: `misfit` is simulated minus measured (SI) with
/// the trial's constant current, `weights` 1/sigma per measurement (0: left out), `release_s` its
/// release. The channels a current moves come back as innovation over its standard deviation,
/// the others as their weighted misfit; left-out ones as 0. Also returns the innovations' negative
/// log-likelihood (without the constant), over the channels a current moves.
pub(super) fn whiten(rec: &TrialRecord, misfit: &[f64], weights: &[f64], release_s: f64, w: &Water) -> (Vec<f64>, f64) {
    let mut axes = [
        AxisFilter::at_release(release_s, w, 0),
        AxisFilter::at_release(release_s, w, 1),
    ];
    let mut out = Vec::with_capacity(misfit.len());
    let mut nll = 0.0;
    for ((o, r), wt) in rec.obs.iter().zip(misfit).zip(weights) {
        if *wt <= 0.0 {
            out.push(0.0);
            continue;
        }
        match slot(o.channel) {
            None => out.push(r * wt),
            Some((k, axis, tracked)) => {
                let f = &mut axes[axis];
                f.advance(o.t_s, w, axis);
                let noise = w.noise_m[k];
                let (nu, var) = f.update(-r, noise * noise, tracked);
                out.push(nu / var.sqrt());
                nll += 0.5 * (nu * nu / var + var.ln());
            }
        }
    }
    (out, nll)
}

/// One trial's part of the water's likelihood: its record, misfit, weights and release.
pub(super) struct TrialMisfit<'a> {
    pub(super) rec: &'a TrialRecord,
    pub(super) misfit: Vec<f64>,
    pub(super) weights: &'a [f64],
    pub(super) release_s: f64,
}

/// The water's parameters on a log scale, for the search: sigma, tau and the three noises.
fn water_of(p: &[f64]) -> Water {
    Water {
        sigma_m_s: p[0].exp(),
        time_s: p[1].exp(),
        noise_m: [p[2].exp(), p[3].exp(), p[4].exp()],
        tracker_m: [p[5].exp(), p[6].exp()],
        tracker_time_s: p[7].exp(),
    }
}

/// The innovations' negative log-likelihood over every trial, as a function of the water.
struct WaterLikelihood<'a> {
    trials: &'a [TrialMisfit<'a>],
}

impl CostFunction for WaterLikelihood<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, ArgminError> {
        let w = water_of(p);
        // In parallel over the trials, summed in their order (the same sum whatever the threads).
        let each: Vec<f64> = self
            .trials
            .par_iter()
            .map(|t| whiten(t.rec, &t.misfit, t.weights, t.release_s, &w).1)
            .collect();
        Ok(each.iter().sum())
    }
}

/// Correlation times (s) the search keeps to: a current steadier than a trial is the constant one
/// the trial already fits, and one faster than a frame is noise.
const TIME_RANGE_S: (f64, f64) = (0.2, 300.0);

/// Correlation times (s) of the tracker's persistent error the search keeps to: from a hundredth
/// of a second (no persistence at video rates) to 30 s (a bias as long as a glide).
const TRACKER_TIME_RANGE_S: (f64, f64) = (0.01, 30.0);

/// The water that makes the trials' innovations most likely, the trajectories held: starting
/// from `start`, Nelder-Mead on the logarithms of its eight parameters.
pub(super) fn estimate_water(trials: &[TrialMisfit], start: Water) -> Water {
    let p0 = vec![
        start.sigma_m_s.ln(),
        start.time_s.ln(),
        start.noise_m[0].ln(),
        start.noise_m[1].ln(),
        start.noise_m[2].ln(),
        start.tracker_m[0].ln(),
        start.tracker_m[1].ln(),
        start.tracker_time_s.ln(),
    ];
    let mut simplex = vec![p0.clone()];
    for k in 0..p0.len() {
        let mut v = p0.clone();
        v[k] += 0.7;
        simplex.push(v);
    }
    let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-6) else {
        return start;
    };
    let best = Executor::new(WaterLikelihood { trials }, solver)
        .configure(|s| s.max_iters(400))
        .run()
        .ok()
        .and_then(|r| r.state().get_best_param().cloned());
    match best {
        Some(p) => {
            let mut w = water_of(&p);
            w.time_s = w.time_s.clamp(TIME_RANGE_S.0, TIME_RANGE_S.1);
            w.tracker_time_s = w.tracker_time_s.clamp(TRACKER_TIME_RANGE_S.0, TRACKER_TIME_RANGE_S.1);
            w
        }
        None => start,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::trajectory::{Obs, Schedule};
    use crate::model::Controls;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// A glider carried for 120 s by an Ornstein-Uhlenbeck current simulated finely (a 1 ms Euler
    /// step, not the filter's exact discretisation), its X measured at 30 Hz with `w`'s noise
    /// and, where `w.tracker_m[0]` is not zero, a tracker's error that persists from frame to
    /// frame (another such process, simulated the same way): the record and its misfits.
    fn carried(w: &Water, seed: u64) -> (TrialRecord, Vec<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
        let (dt, frame) = (0.001, 1.0 / 30.0);
        let mut u = w.sigma_m_s * n();
        let mut e = w.tracker_m[0] * n();
        let (mut d, mut t, mut next) = (0.0, 0.0, 0.0);
        let mut obs = Vec::new();
        let mut misfit = Vec::new();
        while t < 120.0 {
            if t >= next {
                obs.push(Obs {
                    t_s: t,
                    channel: Channel::X,
                    value: 0.0,
                });
                // Simulated (no current) minus measured.
                misfit.push(-(d + e + w.noise_m[0] * n()));
                next += frame;
            }
            d += u * dt;
            u += -u / w.time_s * dt + w.sigma_m_s * (2.0 * dt / w.time_s).sqrt() * n();
            e += -e / w.tracker_time_s * dt + w.tracker_m[0] * (2.0 * dt / w.tracker_time_s).sqrt() * n();
            t += dt;
        }
        let rec = TrialRecord {
            id: "t".into(),
            controls: Controls { m0_kg: 0.0, rp1_m: 0.0 },
            schedule: Schedule::Knots(vec![(0.0, Controls { m0_kg: 0.0, rp1_m: 0.0 })]),
            obs,
            release_guess: [0.0; 4],
            turn_guess_s: 0.0,
            warnings: vec![],
        };
        (rec, misfit)
    }

    /// Mean, variance and lag-one correlation of `nu`.
    fn moments(nu: &[f64]) -> (f64, f64, f64) {
        let m = nu.len() as f64;
        let mean = nu.iter().sum::<f64>() / m;
        let var = nu.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / m;
        let lag1 = nu.windows(2).map(|p| (p[0] - mean) * (p[1] - mean)).sum::<f64>() / (m * var);
        (mean, var, lag1)
    }

    /// The glider [`carried`] by `w` (from `seed`), whitened by the filter of the same water:
    /// asserts that the innovations have mean 0, variance 1 and no lag-one correlation, and
    /// returns the record, its misfits and weights. 3600 values: the sample mean's standard error
    /// is 0.017, the variance's 0.024, the correlation's 0.017; bounds at about four of them.
    fn whitened_by_its_own_water(w: &Water, seed: u64) -> (TrialRecord, Vec<f64>, Vec<f64>) {
        let (rec, misfit) = carried(w, seed);
        let weights = vec![1.0; misfit.len()];
        let (mean, var, lag1) = moments(&whiten(&rec, &misfit, &weights, 0.0, w).0);
        assert!(mean.abs() < 0.07, "mean {mean}");
        assert!((var - 1.0).abs() < 0.1, "variance {var}");
        assert!(lag1.abs() < 0.07, "lag-one correlation {lag1}");
        (rec, misfit, weights)
    }

    /// Positions carried by a current and measured with 1 mm of noise: the innovations over their
    /// standard deviations have mean 0, variance 1 and no correlation from one to the next, as a
    /// right model's must.
    #[test]
    fn innovations_of_a_carried_glider_are_white() {
        let w = Water {
            sigma_m_s: 0.001,
            time_s: 4.0,
            noise_m: [0.001, 0.001, 0.003],
            tracker_m: [0.0, 0.0],
            tracker_time_s: 0.1,
        };
        let (rec, misfit, weights) = whitened_by_its_own_water(&w, 3);
        // Without the filter's current (a process of no variance) the same misfits are far from
        // white: the carried distance dominates them.
        let still = Water { sigma_m_s: 1e-9, ..w };
        let (raw, _) = whiten(&rec, &misfit, &weights, 0.0, &still);
        let raw_var = raw.iter().map(|v| v * v).sum::<f64>() / raw.len() as f64;
        assert!(raw_var > 10.0, "variance without the current {raw_var}");
    }

    /// The same with a tracker's error of 0.3 mm that persists over 0.3 s (what the filter finds
    /// on the demo's tracks) on 0.1 mm of noise: with the tracker's state the innovations are
    /// white; without it (the error taken as white noise of the same total variance) they are
    /// correlated from frame to frame, which the likelihood can only explain by a faster current.
    #[test]
    fn the_tracker_state_whitens_a_persistent_error() {
        let w = Water {
            sigma_m_s: 0.0005,
            time_s: 4.0,
            noise_m: [0.0001, 0.0001, 0.003],
            tracker_m: [0.0003, 0.0003],
            tracker_time_s: 0.3,
        };
        let (rec, misfit, weights) = whitened_by_its_own_water(&w, 5);
        let white = Water {
            noise_m: [(1e-8f64 + 9e-8).sqrt(), 0.0001, 0.003],
            tracker_m: [0.0, 0.0],
            ..w
        };
        let (_, _, lag1_white) = moments(&whiten(&rec, &misfit, &weights, 0.0, &white).0);
        assert!(
            lag1_white > 0.3,
            "lag-one correlation without the tracker's state {lag1_white}"
        );
    }

    /// The closed form and the series of the integrated process's variance agree where both
    /// hold, and the covariance matches a direct double integral of the correlation.
    #[test]
    fn transition_matches_the_integrals() {
        let (sigma, tau) = (0.001, 4.0);
        let near = transition(sigma, tau, 0.999 * SERIES_BELOW * tau).2[0];
        let x: f64 = 0.999 * SERIES_BELOW;
        let closed = sigma * sigma * tau * tau * (2.0 * x - 3.0 + 4.0 * (-x).exp() - (-2.0 * x).exp());
        assert!((near / closed - 1.0).abs() < 1e-3, "{near} against {closed}");
        // Var of the integral of the conditional noise, by a midpoint double sum over [0, dt].
        let dt = 2.5;
        let n = 800;
        let h = dt / n as f64;
        let mut v = 0.0;
        let mut first = 0.0;
        for i in 0..n {
            let s = (i as f64 + 0.5) * h;
            first += (-s / tau).exp() * h;
            for j in 0..n {
                let r = (j as f64 + 0.5) * h;
                v += (-(s - r).abs() / tau).exp() * h * h;
            }
        }
        let want = sigma * sigma * (v - first * first);
        let got = transition(sigma, tau, dt).2[0];
        assert!((got / want - 1.0).abs() < 1e-3, "{got} against {want}");
    }
}
