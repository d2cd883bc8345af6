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
//! Pitch is not moved by a current and keeps its weighted residuals. The innovations divided by
//! their standard deviations are white when the model is right, so least squares on them is the
//! maximum-likelihood fit (Maine & Iliff's filter-error method, Jategaonkar ch. 5) and their
//! information matrix gives honest bounds; the constant current alone is the special case of a
//! current with no variance. The process's variance and correlation time and the channels'
//! noise are estimated by maximising the innovations' likelihood with the trajectory held
//! ([`estimate_water`], Nelder-Mead in argmin), alternating with the coefficients' fit.

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;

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
}

/// The channel's slot in [`Water::noise_m`] and the axis it measures (0: X, 1: depth), for the
/// channels a current moves.
fn slot(c: Channel) -> Option<(usize, usize)> {
    match c {
        Channel::X => Some((0, 0)),
        Channel::Z => Some((1, 1)),
        Channel::LogDepth => Some((2, 1)),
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

/// The Kalman filter of one axis: the mean and covariance of (D, u) at time `t`.
struct AxisFilter {
    t: f64,
    d: f64,
    u: f64,
    /// [DD, Du, uu].
    p: [f64; 3],
}

impl AxisFilter {
    /// At the release `t0`: nothing carried yet, the current's deviation from its trial mean
    /// drawn from the stationary process.
    fn at_release(t0: f64, w: &Water) -> Self {
        AxisFilter {
            t: t0,
            d: 0.0,
            u: 0.0,
            p: [0.0, 0.0, w.sigma_m_s * w.sigma_m_s],
        }
    }
    fn advance(&mut self, t: f64, w: &Water) {
        if t <= self.t {
            return;
        }
        let (a, g, q) = transition(w.sigma_m_s, w.time_s, t - self.t);
        let [pdd, pdu, puu] = self.p;
        self.d += g * self.u;
        self.u *= a;
        self.p = [
            pdd + 2.0 * g * pdu + g * g * puu + q[0],
            a * (pdu + g * puu) + q[1],
            a * a * puu + q[2],
        ];
        self.t = t;
    }
    /// Measures D + noise of variance `r` as `s`: the innovation and its variance.
    fn update(&mut self, s: f64, r: f64) -> (f64, f64) {
        let [pdd, pdu, puu] = self.p;
        let var = pdd + r;
        let nu = s - self.d;
        let (kd, ku) = (pdd / var, pdu / var);
        self.d += kd * nu;
        self.u += ku * nu;
        self.p = [pdd - kd * pdd, pdu - kd * pdu, puu - ku * pdu];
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
        AxisFilter::at_release(release_s, w),
        AxisFilter::at_release(release_s, w),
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
            Some((k, axis)) => {
                let f = &mut axes[axis];
                f.advance(o.t_s, w);
                let noise = w.noise_m[k];
                let (nu, var) = f.update(-r, noise * noise);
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
        Ok(self
            .trials
            .iter()
            .map(|t| whiten(t.rec, &t.misfit, t.weights, t.release_s, &w).1)
            .sum())
    }
}

/// Correlation times (s) the search keeps to: a current steadier than a trial is the constant one
/// the trial already fits, and one faster than a frame is noise.
const TIME_RANGE_S: (f64, f64) = (0.2, 300.0);

/// The water that makes the trials' innovations most likely, the trajectories held: starting
/// from `start`, Nelder-Mead on the logarithms of its five parameters.
pub(super) fn estimate_water(trials: &[TrialMisfit], start: Water) -> Water {
    let p0 = vec![
        start.sigma_m_s.ln(),
        start.time_s.ln(),
        start.noise_m[0].ln(),
        start.noise_m[1].ln(),
        start.noise_m[2].ln(),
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

    /// Positions carried by an Ornstein-Uhlenbeck current simulated finely (a 1 ms Euler step,
    /// not the filter's exact discretisation), measured at 30 Hz with 1 mm of noise: the
    /// innovations over their standard deviations have mean 0, variance 1 and no correlation
    /// from one to the next, as a right model's must.
    #[test]
    fn innovations_of_a_carried_glider_are_white() {
        let w = Water {
            sigma_m_s: 0.001,
            time_s: 4.0,
            noise_m: [0.001, 0.001, 0.003],
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
        let (dt, frame) = (0.001, 1.0 / 30.0);
        let mut u = w.sigma_m_s * n();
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
                misfit.push(-(d + w.noise_m[0] * n()));
                next += frame;
            }
            d += u * dt;
            u += -u / w.time_s * dt + w.sigma_m_s * (2.0 * dt / w.time_s).sqrt() * n();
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
        let weights = vec![1.0; misfit.len()];
        let (nu, _) = whiten(&rec, &misfit, &weights, 0.0, &w);
        let m = nu.len() as f64;
        let mean = nu.iter().sum::<f64>() / m;
        let var = nu.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / m;
        let lag1 = nu.windows(2).map(|p| (p[0] - mean) * (p[1] - mean)).sum::<f64>() / (m * var);
        // 3600 values: the sample mean's standard error is 0.017, the variance's 0.024, the
        // correlation's 0.017; bounds at about four of them.
        assert!(mean.abs() < 0.07, "mean {mean}");
        assert!((var - 1.0).abs() < 0.1, "variance {var}");
        assert!(lag1.abs() < 0.07, "lag-one correlation {lag1}");
        // Without the filter's current (a process of no variance) the same misfits are far from
        // white: the carried distance dominates them.
        let still = Water { sigma_m_s: 1e-9, ..w };
        let (raw, _) = whiten(&rec, &misfit, &weights, 0.0, &still);
        let raw_var = raw.iter().map(|v| v * v).sum::<f64>() / m;
        assert!(raw_var > 10.0, "variance without the current {raw_var}");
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
