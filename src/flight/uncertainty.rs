//! Honest intervals for a flight fit on real dives ([`Intervals`], from [`intervals`]).
//!
//! A glider's residuals are not white: internal waves and currents move the water up and down for
//! minutes to hours, so the least-squares covariance (which counts every second as independent)
//! is far too narrow. The global parameters' standard errors come from the dives instead: the
//! delete-one-dive jackknife refits without each dive in turn, and its spread (times (n - 1) / n)
//! is the variance; the interval takes Student's t with n - 1 degrees of freedom. A dive's own
//! volume bias cannot be jackknifed over dives; its variance is the long-run variance of the
//! dive's scores (the Bartlett kernel with a bandwidth of half the dive), plus what the global
//! parameters' jackknife variance carries into it, and its interval takes the fixed-b quantile of
//! that bandwidth (Kiefer and Vogelsang 2005), which holds its level whatever the bandwidth's share
//! of the series, where the normal quantile needs the bandwidth to be long against the water's
//! correlation and short against the dive.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::error::Result;
use crate::flight::fit::{fit, Fitted, Weighting};
use crate::flight::mask::Mask;
use crate::flight::problem::FlightProblem;
use crate::stats::{fixed_b_bartlett_975, t975, Z975};

/// The intervals of a fit: per parameter (in the fit's vector order) its standard error, the
/// least-squares one for comparison, and the 95 % quantile its interval takes.
#[derive(Debug, Clone)]
pub struct Intervals {
    /// Standard errors.
    pub se: Vec<f64>,
    /// The least-squares standard errors (white residuals assumed), for comparison.
    pub se_white: Vec<f64>,
    /// The 95 % quantile of each interval.
    pub quantile: Vec<f64>,
    /// The global parameters' correlations (from the jackknife), in the fit's order.
    pub correlations: DMatrix<f64>,
    /// The global parameters refitted without each dive: (dive, values).
    pub replicates: Vec<(usize, Vec<f64>)>,
    /// Dives in the jackknife.
    pub dives: usize,
}

/// Fewer dives than this give no jackknife: the spread of two refits says little.
pub const MIN_JACKKNIFE_DIVES: usize = 3;
/// The Bartlett bandwidth of a dive's long-run variance, as a share of its samples. Fixed-b
/// intervals hold their level at any share; a large one keeps them honest when the water's
/// correlation time is a good part of the dive (tests/flight_coverage.rs: with the bandwidth where
/// the residuals' autocorrelation died out, 94 % of the intervals held with two-minute waves but
/// 86 % with seven-minute ones on half-hour dives; at one half, 98 and 91 %).
const BIAS_BANDWIDTH_SHARE: f64 = 0.5;

/// The intervals of `fitted`, the solution of `problem`.
pub fn intervals(problem: &FlightProblem, fitted: &Fitted) -> Result<Intervals> {
    let ng = problem.globals.len();
    let n = fitted.p.len();
    let se_white = white_errors(fitted);
    let dives: Vec<usize> = (0..problem.log.dives.len())
        .filter(|&d| problem.include[d] && problem.masks[d].contains(&Mask::Used))
        .collect();
    let replicates: Vec<(usize, Vec<f64>)> = if dives.len() >= MIN_JACKKNIFE_DIVES && ng > 0 {
        dives
            .par_iter()
            .map(|&d| refit_without(problem, fitted, d).map(|v| (d, v)))
            .collect::<Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    let (cov, k) = jackknife_covariance(&replicates, ng);
    let mut se = vec![f64::NAN; n];
    let mut quantile = vec![Z975; n];
    for i in 0..ng {
        se[i] = if k >= MIN_JACKKNIFE_DIVES {
            cov[(i, i)].sqrt()
        } else {
            f64::NAN
        };
        quantile[i] = t975(k.saturating_sub(1));
    }
    for (b, &d) in problem.biased.iter().enumerate() {
        let idx = ng + b;
        (se[idx], quantile[idx]) = bias_error(problem, fitted, d, idx, &cov);
    }
    let correlations = DMatrix::from_fn(ng, ng, |a, b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt());
    Ok(Intervals {
        se,
        se_white,
        quantile,
        correlations,
        replicates,
        dives: k,
    })
}

/// The least-squares standard errors: the inverse of J^T J, scaled by the residuals' variance.
fn white_errors(f: &Fitted) -> Vec<f64> {
    let n = f.p.len();
    let dof = f.residuals.saturating_sub(n).max(1) as f64;
    let s2 = f.cost / dof;
    match f.jtj.clone().try_inverse() {
        Some(inv) => (0..n).map(|i| (inv[(i, i)] * s2).sqrt()).collect(),
        None => vec![f64::NAN; n],
    }
}

/// The global parameters fitted without dive `d` (from the full fit, with its weights held).
fn refit_without(problem: &FlightProblem, fitted: &Fitted, d: usize) -> Result<Vec<f64>> {
    let ng = problem.globals.len();
    let mut sub = problem.clone();
    sub.include[d] = false;
    sub.weights = fitted.weights;
    let mut start = fitted.p[..ng].to_vec();
    sub.biased = Vec::new();
    for (k, &b) in problem.biased.iter().enumerate() {
        if b == d {
            sub.held_bias[b] = fitted.p[ng + k];
        } else {
            sub.biased.push(b);
        }
    }
    for (k, &b) in problem.biased.iter().enumerate() {
        if b != d {
            start.push(fitted.p[ng + k]);
        }
    }
    let refit = fit(sub, start, Weighting::Equal)?;
    Ok(refit.p[..ng].to_vec())
}

/// The jackknife covariance of the global parameters, (n - 1) / n times the replicates' scatter
/// about their mean, and how many replicates there were.
fn jackknife_covariance(replicates: &[(usize, Vec<f64>)], ng: usize) -> (DMatrix<f64>, usize) {
    let k = replicates.len();
    if k < MIN_JACKKNIFE_DIVES {
        return (DMatrix::from_element(ng, ng, f64::NAN), k);
    }
    let mean: Vec<f64> = (0..ng)
        .map(|i| replicates.iter().map(|r| r.1[i]).sum::<f64>() / k as f64)
        .collect();
    let factor = (k - 1) as f64 / k as f64;
    let cov = DMatrix::from_fn(ng, ng, |a, b| {
        factor
            * replicates
                .iter()
                .map(|r| (r.1[a] - mean[a]) * (r.1[b] - mean[b]))
                .sum::<f64>()
    });
    (cov, k)
}

/// A dive's volume-bias standard error: the long-run variance of its scores (Bartlett kernel),
/// plus the global parameters' jackknife variance carried through the normal equations; and the
/// 95 % quantile of its interval, by the kernel's bandwidth.
fn bias_error(problem: &FlightProblem, fitted: &Fitted, d: usize, idx: usize, global_cov: &DMatrix<f64>) -> (f64, f64) {
    // The bias's column of the Jacobian over its dive's residuals, by a forward difference.
    let mut sub = problem.clone();
    sub.include = (0..problem.include.len()).map(|k| k == d).collect();
    let r0 = sub.residuals(&fitted.p);
    let h = 1e-6 * fitted.p[idx].abs().max(1e-6);
    let mut q = fitted.p.clone();
    q[idx] += h;
    let r1 = sub.residuals(&q);
    let j: Vec<f64> = r1.iter().zip(&r0).map(|(a, b)| (a - b) / h).collect();
    let scores: Vec<f64> = j.iter().zip(&r0).map(|(a, b)| a * b).collect();
    let jj: f64 = j.iter().map(|a| a * a).sum();
    let bandwidth = (BIAS_BANDWIDTH_SHARE * scores.len() as f64).round() as usize;
    let own = long_run_variance(&scores, bandwidth) / (jj * jj);
    // How the bias moves with the globals: d b / d theta = -(J_b^T J_theta) / (J_b^T J_b).
    let ng = problem.globals.len();
    let g: Vec<f64> = (0..ng)
        .map(|k| -fitted.jtj[(idx, k)] / fitted.jtj[(idx, idx)])
        .collect();
    let carried: f64 = (0..ng)
        .flat_map(|a| (0..ng).map(move |b| (a, b)))
        .map(|(a, b)| g[a] * g[b] * global_cov[(a, b)])
        .filter(|v| v.is_finite())
        .sum();
    let quantile = fixed_b_bartlett_975((bandwidth + 1) as f64 / scores.len().max(1) as f64);
    ((own + carried).sqrt(), quantile)
}

/// Sum over lags of the scores' autocovariance, Bartlett-weighted (1 - lag / (bandwidth + 1)) out
/// to `bandwidth`, and never below the lag-zero term.
fn long_run_variance(scores: &[f64], bandwidth: usize) -> f64 {
    let n = scores.len();
    let bandwidth = bandwidth.min(n.saturating_sub(1));
    let gamma = |lag: usize| -> f64 { (0..n - lag).map(|i| scores[i] * scores[i + lag]).sum() };
    let mut v = gamma(0);
    for lag in 1..=bandwidth {
        v += 2.0 * (1.0 - lag as f64 / (bandwidth + 1) as f64) * gamma(lag);
    }
    v.max(gamma(0))
}
