//! The fit of the trajectory method, step by step: the starting point ([`start`]: equation error
//! on the trajectories, then each trial's nuisance parameters alone), and the joint fit in rounds:
//! the first ([`first_round`]: Levenberg-Marquardt over everything, a trial the model cannot
//! follow left out), the same for both current models, and the later ones ([`later_rounds`]: the
//! noise, and the random current where there is one, re-estimated from the residuals, then the
//! joint fit again). Principal type: the
//! [`Fitted`] state the rounds hand on (the trials kept, the parameter vector, its [`Layout`] and
//! the weights).

use argmin::core::{Executor, State};
use rayon::prelude::*;

use super::chain::Chain;
use super::filter::{estimate_water, TrialMisfit, Water};
use super::predict::{
    glider_with, nuisance, nuisance_guess, parameters_of, predict_seen, Nuisance, COEFFICIENT_PARAMETERS,
};
use super::problem::{Layout, Problem};
use super::{start, Channel, TrajectoryOptions, TrialRecord};
use crate::artifact::SkippedTrial;
use crate::error::{Error, Result};
use crate::lm::{LevenbergMarquardt, COLD_DAMPING, WARM_DAMPING};
use crate::model::Glider;

/// Noise floor of every channel (SI units: m or rad): a noise-free record is weighted as if
/// this noisy.
const SIGMA_FLOOR: f64 = 1e-6;
/// Residuals beyond this many sigma are dropped as outliers.
const OUTLIER_SIGMA: f64 = 5.0;
/// A trial whose RMS position residual is this many times the median over the trials is one the
/// model cannot follow ...
const UNFOLLOWABLE_FACTOR: f64 = 10.0;
/// ... provided it is at least this large (m): below it every trial is followed well enough.
const UNFOLLOWABLE_FLOOR_M: f64 = 0.02;
/// Below this many trials no trial is told unfollowable: there is no "the others" to compare with.
const UNFOLLOWABLE_MIN_TRIALS: usize = 3;
/// Iterations of a single trial's nuisance fit.
const NUISANCE_ITERATIONS: u64 = 40;
/// Levenberg-Marquardt's stopping tolerance on the relative cost decrease.
const LM_TOLERANCE: f64 = 1e-12;
/// ... and on the decrease itself (the cost is chi^2, in units of the noise), predicted by the
/// Gauss-Newton step or taken by an accepted one: less than this moves the parameters by under
/// 0.0015 of their Cramer-Rao standard errors (the step's length in them is the root of twice the
/// decrease), and the intervals given are wider still. An accepted step that took nothing off the
/// cost is what ended the demo's small wing set with the measurement chain, which had run to its
/// 60 iterations on such steps while the predicted decrease stayed at 8e-3, the noise of the
/// Jacobian's forward differences.
const LM_DECREMENT_FLOOR: f64 = 1e-6;

/// What one Levenberg-Marquardt run gives: its parameters and how many iterations it took.
pub(super) struct Solution {
    pub(super) p: Vec<f64>,
    pub(super) iterations: u64,
}

/// The trajectory fits' Levenberg-Marquardt: their tolerances, and the damping `damping` at
/// first ([`COLD_DAMPING`] or, from a converged fit of a nearby problem, [`WARM_DAMPING`]).
pub(super) fn solver(damping: f64) -> LevenbergMarquardt {
    LevenbergMarquardt::new(LM_TOLERANCE)
        .with_floor(LM_DECREMENT_FLOOR)
        .with_damping(damping)
}

/// Runs `solver` on `problem` from `start`.
pub(super) fn run_lm(
    problem: Problem,
    start: Vec<f64>,
    max_iters: u64,
    solver: LevenbergMarquardt,
) -> Result<Solution> {
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(start).max_iters(max_iters))
        .run()
        .map_err(|e| Error::numerical(format!("the trajectory fit failed: {e}")))?;
    let st = res.state();
    let p = st
        .get_best_param()
        .or(st.get_param())
        .cloned()
        .ok_or_else(|| Error::numerical("the trajectory fit returned no parameters"))?;
    Ok(Solution {
        p,
        iterations: st.get_iter(),
    })
}

/// Initial weights: the channels' guessed noise.
pub(super) fn guessed_weights(trials: &[TrialRecord]) -> Vec<Vec<f64>> {
    trials
        .iter()
        .map(|t| t.obs.iter().map(|o| 1.0 / o.channel.sigma_guess()).collect())
        .collect()
}

/// Weights from the residuals' scatter per channel, pooled over the trials (`resid` unweighted,
/// `old` the weights so far), dropping outliers. Pooled rather than per trial: a trial whose
/// current happened to stay steady would otherwise weigh several times more than the others, and
/// its own errors, small but not white, would then decide the estimate.
fn reweight(trials: &[TrialRecord], resid: &[Vec<f64>], old: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let channels = Channel::ALL.len();
    let mut sums = vec![0.0; channels];
    let mut counts = vec![0usize; channels];
    for ((rec, res), w) in trials.iter().zip(resid).zip(old) {
        for ((o, r), w) in rec.obs.iter().zip(res).zip(w) {
            if *w > 0.0 {
                sums[o.channel.index()] += r * r;
                counts[o.channel.index()] += 1;
            }
        }
    }
    let sigma: Vec<f64> = (0..channels)
        .map(|c| {
            if counts[c] > 0 {
                (sums[c] / counts[c] as f64).sqrt().max(SIGMA_FLOOR)
            } else {
                1.0
            }
        })
        .collect();
    trials
        .iter()
        .zip(resid)
        .map(|(rec, res)| {
            rec.obs
                .iter()
                .zip(res)
                .map(|(o, r)| {
                    let s = sigma[o.channel.index()];
                    if r.abs() > OUTLIER_SIGMA * s {
                        0.0
                    } else {
                        1.0 / s
                    }
                })
                .collect()
        })
        .collect()
}

/// The RMS position residual beyond which a trial is one the model cannot follow (see
/// [`UNFOLLOWABLE_FACTOR`]), and the median over the trials.
fn outlier_limit(rms: &[f64]) -> (f64, f64) {
    let mut sorted = rms.to_vec();
    let median = crate::stats::upper_median(&mut sorted, f64::total_cmp).unwrap_or(0.0);
    if rms.len() < UNFOLLOWABLE_MIN_TRIALS {
        return (f64::INFINITY, median);
    }
    ((UNFOLLOWABLE_FACTOR * median).max(UNFOLLOWABLE_FLOOR_M), median)
}

fn unfollowable(rms: f64, median: f64, when: &str) -> String {
    format!(
        "the model cannot follow its trajectory: RMS position residual {:.0} mm {when}, \
         against a median of {:.1} mm over the trials",
        rms * 1e3,
        median * 1e3
    )
}

/// Simulated (as `chain` measures it) minus measured, per measurement of `rec`, unweighted (SI).
pub(super) fn misfit(g: &Glider, chain: Chain, rec: &TrialRecord, local: &[f64]) -> Result<Vec<f64>> {
    Ok(predict_seen(g, chain, rec, local)?
        .iter()
        .zip(&rec.obs)
        .map(|(y, o)| y - o.value)
        .collect())
}

/// RMS of the video position residuals of a trial (m).
fn position_rms(rec: &TrialRecord, resid: &[f64]) -> f64 {
    let v: Vec<f64> = rec
        .obs
        .iter()
        .zip(resid)
        .filter(|(o, _)| matches!(o.channel, Channel::X | Channel::Z))
        .map(|(_, r)| r * r)
        .collect();
    if v.is_empty() {
        0.0
    } else {
        (v.iter().sum::<f64>() / v.len() as f64).sqrt()
    }
}

/// Fits one trial's nuisance parameters with the physical parameters held at `shared`.
pub(super) fn fit_nuisance(
    base: &Glider,
    fit: &[usize],
    shared: &[f64],
    rec: &TrialRecord,
    weights: &[f64],
    start: Vec<f64>,
    frozen: &[usize],
) -> Result<Vec<f64>> {
    let g = glider_with(base, fit, shared);
    let trials = std::slice::from_ref(rec);
    let w = [weights.to_vec()];
    let problem = Problem {
        base: g,
        chain: Chain::of(fit, shared),
        fit: &[],
        trials,
        weights: &w,
        layout: Layout::new(0, trials),
        frozen,
        water: None,
    };
    Ok(run_lm(problem, start, NUISANCE_ITERATIONS, solver(COLD_DAMPING))?.p)
}

/// The state of the fit that the rounds hand on: the trials kept, the parameter vector (the
/// shared parameters first, then each trial's nuisance parameters, as `layout` says), the weights
/// (1/sigma of every measurement, 0 for an outlier) and the iterations so far.
#[derive(Clone)]
pub(super) struct Fitted {
    pub(super) trials: Vec<TrialRecord>,
    pub(super) p: Vec<f64>,
    pub(super) layout: Layout,
    pub(super) weights: Vec<Vec<f64>>,
    pub(super) iterations: u64,
    /// The random current of the filter-error method, once estimated.
    pub(super) water: Option<Water>,
}

impl Fitted {
    fn new(shared: usize, trials: Vec<TrialRecord>, p: Vec<f64>) -> Self {
        Fitted {
            layout: Layout::new(shared, &trials),
            weights: guessed_weights(&trials),
            trials,
            p,
            iterations: 0,
            water: None,
        }
    }
    /// The problem of fitting everything at once.
    pub(super) fn problem<'a>(&'a self, base: Glider, fit: &'a [usize]) -> Problem<'a> {
        Problem {
            base,
            chain: Chain::default(),
            fit,
            trials: &self.trials,
            weights: &self.weights,
            layout: self.layout.clone(),
            frozen: &[],
            water: self.water,
        }
    }
    /// The fitted physical parameters.
    pub(super) fn shared(&self) -> &[f64] {
        &self.p[..self.layout.shared]
    }
    /// Trial `i`'s nuisance parameters.
    pub(super) fn local(&self, i: usize) -> &[f64] {
        self.layout.local(&self.p, i)
    }
    pub(super) fn measurements(&self) -> usize {
        self.trials.iter().map(|t| t.obs.len()).sum()
    }
}

/// Where the fit starts: the parameter values (all of them, fitted or not) and how they were found.
pub(super) struct Start {
    pub(super) values: [f64; 12],
    pub(super) method: &'static str,
}

/// The starting point: the coefficients by equation error on the measured trajectories where it
/// gives a glider (else the file's), then each trial's nuisance parameters with them (the current
/// held at zero): the trials kept, with those nuisance parameters. A trial that fails, or that the
/// model cannot follow, joins `skipped`.
pub(super) fn start(
    base: &Glider,
    fit: &[usize],
    trials: &[TrialRecord],
    skipped: &mut Vec<SkippedTrial>,
    wing: &str,
) -> Result<(Start, Fitted)> {
    let ee = start::equation_error_start(base, trials);
    let mut values = parameters_of(base);
    if let Some(c) = ee {
        values[COEFFICIENT_PARAMETERS].copy_from_slice(&c);
    }
    let method = if ee.is_some() {
        "equation error on the trajectories"
    } else {
        "glider file (equation error on the trajectories gave no glider)"
    };
    let shared0: Vec<f64> = fit.iter().map(|&i| values[i]).collect();
    let all_weights = guessed_weights(trials);
    let g0 = glider_with(base, fit, &shared0);
    let starts: Vec<Result<(Vec<f64>, f64)>> = trials
        .par_iter()
        .zip(&all_weights)
        .map(|(t, w)| {
            let v = fit_nuisance(base, fit, &shared0, t, w, nuisance_guess(t), &nuisance::CURRENT)?;
            let resid = misfit(&g0, Chain::default(), t, &v)?;
            Ok((v, position_rms(t, &resid)))
        })
        .collect();
    let rms: Vec<f64> = starts.iter().flatten().map(|s| s.1).collect();
    let (limit, median) = outlier_limit(&rms);
    let mut kept: Vec<TrialRecord> = Vec::new();
    let mut p = shared0;
    for (t, s) in trials.iter().zip(starts) {
        match s {
            Ok((_, r)) if r > limit => skipped.push(SkippedTrial {
                trial_id: t.id.clone(),
                reason: unfollowable(r, median, "with the starting coefficients"),
            }),
            Ok((v, _)) => {
                kept.push(t.clone());
                p.extend(v);
            }
            Err(e) => skipped.push(SkippedTrial {
                trial_id: t.id.clone(),
                reason: format!("its trajectory cannot be fitted: {}", e.chain()),
            }),
        }
    }
    if kept.is_empty() {
        let why: Vec<String> = skipped
            .iter()
            .map(|s| format!("{}: {}", s.trial_id, s.reason))
            .collect();
        return Err(Error::input(format!(
            "wing {wing}: no trial to fit ({})",
            why.join("; ")
        )));
    }
    Ok((Start { values, method }, Fitted::new(fit.len(), kept, p)))
}

/// The first joint fit, from `f` and the guessed weights: Levenberg-Marquardt over everything,
/// output error whichever the current model (the random current is estimated from its
/// residuals). A trial the model cannot follow is then left out (it joins `skipped`) and the rest
/// fitted again.
pub(super) fn first_round(
    base: &Glider,
    opts: &TrajectoryOptions,
    mut f: Fitted,
    skipped: &mut Vec<SkippedTrial>,
    wing: &str,
) -> Result<Fitted> {
    loop {
        fit_round(base, opts, &mut f, COLD_DAMPING, wing)?;
        if opts.reweight_rounds == 0 {
            return Ok(f);
        }
        let resid = misfits(base, &opts.fit, &f)?;
        match without_unfollowable(&f, &resid, skipped) {
            Some(rest) => f = rest,
            None => return Ok(f),
        }
    }
}

/// The rounds after the first, `opts.reweight_rounds` of them: the channels' noise re-estimated
/// from the residuals (outliers dropped), with [`TrajectoryOptions::filter`] the random current
/// too, and the joint fit repeated from the last round's minimum.
pub(super) fn later_rounds(base: &Glider, opts: &TrajectoryOptions, mut f: Fitted, wing: &str) -> Result<Fitted> {
    for _ in 0..opts.reweight_rounds {
        let resid = misfits(base, &opts.fit, &f)?;
        f.weights = reweight(&f.trials, &resid, &f.weights);
        if opts.filter {
            f.water = Some(water_of_fit(&f, resid));
        }
        fit_round(base, opts, &mut f, WARM_DAMPING, wing)?;
    }
    Ok(f)
}

/// One joint fit of `f` in place, Levenberg-Marquardt starting with the damping `damping`.
fn fit_round(base: &Glider, opts: &TrajectoryOptions, f: &mut Fitted, damping: f64, wing: &str) -> Result<()> {
    let n_obs = f.measurements();
    if n_obs <= f.layout.len() {
        return Err(Error::input(format!(
            "wing {wing}: {n_obs} measurements for {} parameters",
            f.layout.len()
        )));
    }
    let s = run_lm(
        f.problem(*base, &opts.fit),
        f.p.clone(),
        opts.max_iterations,
        solver(damping),
    )
    .map_err(|e| e.context(format!("wing {wing}")))?;
    f.iterations += s.iterations;
    f.p = s.p;
    Ok(())
}

/// Every trial's misfit (simulated minus measured, unweighted) at the fit `f`.
fn misfits(base: &Glider, fit: &[usize], f: &Fitted) -> Result<Vec<Vec<f64>>> {
    let (g, chain) = (glider_with(base, fit, f.shared()), Chain::of(fit, f.shared()));
    (0..f.trials.len())
        .map(|i| misfit(&g, chain, &f.trials[i], f.local(i)).map_err(|e| e.in_trial(&f.trials[i].id)))
        .collect()
}

/// The water most likely for the fit `f` with its misfits `resid` (simulated minus measured), from
/// the last estimate or, the first time, a current of a fifth of the position residuals' scatter
/// per second over 4 s and the channels' noise as the weights say (the guess where a channel has
/// no measurement).
fn water_of_fit(f: &Fitted, resid: Vec<Vec<f64>>) -> Water {
    let trials: Vec<TrialMisfit> = resid
        .into_iter()
        .enumerate()
        .map(|(i, misfit)| TrialMisfit {
            rec: &f.trials[i],
            misfit,
            weights: &f.weights[i],
            release_s: Nuisance::of(f.local(i)).release_s,
        })
        .collect();
    let start = f.water.unwrap_or_else(|| {
        let sigma = |c: Channel| {
            f.trials
                .iter()
                .zip(&f.weights)
                .flat_map(|(t, w)| t.obs.iter().zip(w))
                .find(|(o, w)| o.channel == c && **w > 0.0)
                .map_or(c.sigma_guess(), |(_, w)| 1.0 / w)
        };
        let (x, z, d) = (sigma(Channel::X), sigma(Channel::Z), sigma(Channel::LogDepth));
        Water {
            sigma_m_s: 0.2 * x.max(z) / WATER_START_TIME_S,
            time_s: WATER_START_TIME_S,
            noise_m: [0.5 * x, 0.5 * z, d],
            tracker_m: [0.5 * x, 0.5 * z],
            tracker_time_s: TRACKER_START_TIME_S,
        }
    });
    estimate_water(&trials, start)
}

/// Where the search for the current's correlation time starts (s).
const WATER_START_TIME_S: f64 = 4.0;

/// Where the search for the tracker's error's correlation time starts (s): a few frames.
const TRACKER_START_TIME_S: f64 = 0.1;

/// After the first joint fit: the fit without the trials the model cannot follow at all (a
/// position residual ten times the others'), each named in `skipped` with its residual; None when
/// every trial is followed.
fn without_unfollowable(f: &Fitted, resid: &[Vec<f64>], skipped: &mut Vec<SkippedTrial>) -> Option<Fitted> {
    let rms: Vec<f64> = f.trials.iter().zip(resid).map(|(t, r)| position_rms(t, r)).collect();
    let (limit, median) = outlier_limit(&rms);
    if !rms.iter().any(|r| *r > limit) {
        return None;
    }
    let mut p = f.shared().to_vec();
    let mut keep = Vec::new();
    for (i, t) in f.trials.iter().enumerate() {
        if rms[i] > limit {
            skipped.push(SkippedTrial {
                trial_id: t.id.clone(),
                reason: unfollowable(rms[i], median, "after the joint fit"),
            });
        } else {
            p.extend_from_slice(f.local(i));
            keep.push(t.clone());
        }
    }
    let mut rest = Fitted::new(f.layout.shared, keep, p);
    rest.iterations = f.iterations;
    Some(rest)
}
