//! The trajectory method: the coefficients of a wing set from whole glides, release transient,
//! turn and all, by output error (the flight-test method: integrate the model with the measured
//! controls, minimise the weighted residuals of every tracked frame and log sample).
//!
//! 1. **Data** ([`TrialRecord`], [`load_trials`]): every frame of quality ok (x, z, pitch), from the
//!    held glider before release until it meets the surface, floor or a wall, and the aligned
//!    log's depth and pitch; the controls through time from the log's pump and actuator columns.
//! 2. **Model** ([`predict`]): the project's dynamics from release at rest, with per-trial
//!    nuisance parameters: release time, position and pitch, a constant current (u, w), and the
//!    turn time where the log gives no controls.
//! 3. **Fit** ([`identify_trajectory`]): coefficients started by equation error on the
//!    trajectories (`start`), each trial's nuisance parameters first with them (a trial that
//!    cannot be fitted is reported and left out), then everything jointly by Levenberg-Marquardt
//!    in argmin ([`lm`]), the Jacobian by forward differences trial by trial in parallel
//!    (`problem`). The measurement noise of each channel is re-estimated from the residuals,
//!    pooled over the trials, between rounds, and values beyond 5 sigma are dropped.
//! 4. **Uncertainty**: the residuals are not white (the tank's currents wander, the tracker's
//!    errors persist), so the Cramer-Rao bound is too optimistic (by about ten times on the
//!    demo). The intervals come from the delete-one-trial jackknife, each deletion refitted from
//!    the full fit, with Student's t on trials - 1 degrees of freedom; the bound is reported
//!    beside it. A coverage test over seeded campaigns checks the intervals.
//! 5. **Leave one trial out**: each trial predicted by the coefficients fitted without it, only its
//!    release and current fitted.
//!
//! Principal types: [`TrialRecord`] in, [`TrajectoryOptions`], and the
//! [`Identification`] with its
//! [`TrajectoryReport`] out.

mod data;
pub mod lm;
mod predict;
mod problem;
mod start;

pub use data::{failed_in_batch, load_trials, record_of, Channel, Obs, Schedule, TrialRecord};
pub use predict::{
    glider_with, integrate, nuisance_count, nuisance_guess, parameters_of, predict, simulated, NUISANCE_NAMES,
    PARAMETER_NAMES, STEP_S,
};
pub use problem::{Layout, Problem};

use std::collections::BTreeSet;
use std::time::Instant;

use argmin::core::{Executor, State};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use self::lm::LevenbergMarquardt;
use super::identifiability::{estimate_notes, Identifiability};
use super::t975;
use crate::artifact::{ChannelRms, Coefficient, Identification, SkippedTrial, TrajectoryReport, TrialFit};
use crate::error::{Error, Result};
use crate::model::GliderFile;

/// Options of [`identify_trajectory`].
#[derive(Debug, Clone)]
pub struct TrajectoryOptions {
    /// Indices into [`PARAMETER_NAMES`] of the parameters to fit.
    pub fit: Vec<usize>,
    pub max_iterations: u64,
    /// Rounds of re-estimating the noise from the residuals (and dropping outliers) after the first fit.
    pub reweight_rounds: usize,
    /// Predict each trial from a fit without it.
    pub leave_one_out: bool,
}

impl Default for TrajectoryOptions {
    fn default() -> Self {
        TrajectoryOptions {
            fit: (0..6).collect(),
            max_iterations: 60,
            reweight_rounds: 2,
            leave_one_out: true,
        }
    }
}

/// Parses a --fit list for the trajectory method (the coefficients and the body parameters).
pub fn parse_trajectory_fit(list: &str) -> Result<Vec<usize>> {
    super::measurements::parse_names(list, &PARAMETER_NAMES, "the trajectory method fits")
}

/// Noise floor of every channel (SI units: m or rad): a noise-free record is weighted as if
/// this noisy.
const SIGMA_FLOOR: f64 = 1e-6;
/// The current's nuisance parameters.
const CURRENT: [usize; 2] = [4, 5];
/// Residuals beyond this many sigma are dropped as outliers.
const OUTLIER_SIGMA: f64 = 5.0;

struct Fitted {
    p: Vec<f64>,
    iterations: u64,
}

fn run_lm(problem: Problem, start: Vec<f64>, max_iters: u64) -> Result<Fitted> {
    let res = Executor::new(problem, LevenbergMarquardt::new(1e-12))
        .configure(|s| s.param(start).max_iters(max_iters))
        .run()
        .map_err(|e| Error::input(format!("the trajectory fit failed: {e}")))?;
    let st = res.state();
    let p = st
        .get_best_param()
        .or(st.get_param())
        .cloned()
        .ok_or_else(|| Error::input("the trajectory fit returned no parameters"))?;
    Ok(Fitted {
        p,
        iterations: st.get_iter(),
    })
}

/// Initial weights: the channels' guessed noise.
fn guessed_weights(trials: &[TrialRecord]) -> Vec<Vec<f64>> {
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
    let mut sums = [0.0; 5];
    let mut counts = [0usize; 5];
    for ((rec, res), w) in trials.iter().zip(resid).zip(old) {
        for ((o, r), w) in rec.obs.iter().zip(res).zip(w) {
            if *w > 0.0 {
                sums[o.channel.index()] += r * r;
                counts[o.channel.index()] += 1;
            }
        }
    }
    let mut sigma = [0.0; 5];
    for c in 0..5 {
        sigma[c] = if counts[c] > 0 {
            (sums[c] / counts[c] as f64).sqrt().max(SIGMA_FLOOR)
        } else {
            1.0
        };
    }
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

/// The RMS position residual beyond which a trial is one the model cannot follow (ten times the
/// median over the trials, and at least 2 cm; no limit below three trials), and the median.
fn outlier_limit(rms: &[f64]) -> (f64, f64) {
    let mut sorted = rms.to_vec();
    let median = crate::stats::upper_median(&mut sorted, f64::total_cmp).unwrap_or(0.0);
    if rms.len() < 3 {
        return (f64::INFINITY, median);
    }
    ((10.0 * median).max(0.02), median)
}

fn unfollowable(rms: f64, median: f64, when: &str) -> String {
    format!(
        "the model cannot follow its trajectory: RMS position residual {:.0} mm {when}, against a median of {:.1} mm over the trials",
        rms * 1e3,
        median * 1e3
    )
}

/// Simulated minus measured, per measurement of `rec`, unweighted (SI).
fn misfit(g: &crate::model::Glider, rec: &TrialRecord, local: &[f64]) -> Result<Vec<f64>> {
    Ok(predict(g, rec, local)?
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
fn fit_nuisance(
    base: &crate::model::Glider,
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
        fit: &[],
        trials,
        weights: &w,
        layout: Layout::new(0, trials),
        frozen,
    };
    Ok(run_lm(problem, start, 40)?.p)
}

/// A normal matrix with the parameters nothing depends on (a pump end after the track ends, a
/// frozen one) held fixed: unit diagonal, no coupling, so that its inverse gives them no variance
/// beyond the unit (their value is the start's) and the others theirs.
fn held_fixed(mut a: DMatrix<f64>) -> DMatrix<f64> {
    for i in 0..a.nrows() {
        if !(a[(i, i)] > 0.0) {
            a.row_mut(i).fill(0.0);
            a.column_mut(i).fill(0.0);
            a[(i, i)] = 1.0;
        }
    }
    a
}

/// A trial's nuisance parameters (release, current, pump end) fitted to its measurements with
/// glider `g` as it is: where the trial's glide starts and how it runs, for the steady method's
/// approach correction.
pub fn fit_release(g: &crate::model::Glider, rec: &TrialRecord) -> Result<Vec<f64>> {
    let w = guessed_weights(std::slice::from_ref(rec));
    fit_nuisance(g, &[], &[], rec, &w[0], nuisance_guess(rec), &[])
}

/// Schur complement of the nuisance block of one trial: ss - sn nn^-1 sn^T, and the shared
/// gradient with the nuisance part eliminated.
fn schur(b: &problem::TrialBlock) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let inv = held_fixed(b.nn.clone()).try_inverse()?;
    let s = &b.ss - &b.sn * &inv * b.sn.transpose();
    let g = &b.gs - &b.sn * &inv * &b.gn;
    Some((s, g))
}

/// Identifies the chosen parameters of `wing` from the trials' whole trajectories. `skipped`
/// lists trials already left out (with why); more join it when their own fit fails.
pub fn identify_trajectory(
    file: &GliderFile,
    wing: &str,
    trials: &[TrialRecord],
    mut skipped: Vec<SkippedTrial>,
    opts: &TrajectoryOptions,
) -> Result<Identification> {
    let started = Instant::now();
    let base = file.glider(wing)?;
    let fit = &opts.fit;
    let prior = parameters_of(&base);
    let ns = fit.len();
    // Start: equation error on the measured trajectories where it gives a glider, else the file.
    let ee = start::equation_error_start(&base, trials);
    let mut start_values = prior;
    if let Some(c) = ee {
        start_values[..6].copy_from_slice(&c);
    }
    let start_method = if ee.is_some() {
        "equation error on the trajectories"
    } else {
        "glider file (equation error on the trajectories gave no glider)"
    };
    let shared0: Vec<f64> = fit.iter().map(|&i| start_values[i]).collect();
    // Each trial's nuisance parameters with the starting coefficients; a trial that fails is left out.
    let all_weights = guessed_weights(trials);
    let g0 = glider_with(&base, fit, &shared0);
    let starts: Vec<Result<(Vec<f64>, f64)>> = trials
        .par_iter()
        .zip(&all_weights)
        .map(|(t, w)| {
            let v = fit_nuisance(&base, fit, &shared0, t, w, nuisance_guess(t), &CURRENT)?;
            let resid = misfit(&g0, t, &v)?;
            Ok((v, position_rms(t, &resid)))
        })
        .collect();
    let rms: Vec<f64> = starts.iter().flatten().map(|s| s.1).collect();
    let (limit, median) = outlier_limit(&rms);
    let mut kept: Vec<TrialRecord> = Vec::new();
    let mut p = shared0.clone();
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
    let mut trials = kept;
    if trials.is_empty() {
        return Err(Error::input(format!(
            "wing {wing}: no trial to fit ({})",
            skipped
                .iter()
                .map(|s| format!("{}: {}", s.trial_id, s.reason))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    let mut layout = Layout::new(ns, &trials);
    let mut weights = guessed_weights(&trials);
    let mut iterations = 0;
    let mut round = 0;
    loop {
        let n_obs: usize = trials.iter().map(|t| t.obs.len()).sum();
        if n_obs <= layout.len() {
            return Err(Error::input(format!(
                "wing {wing}: {n_obs} measurements for {} parameters",
                layout.len()
            )));
        }
        let problem = Problem {
            base,
            fit,
            trials: &trials,
            weights: &weights,
            layout: layout.clone(),
            frozen: &[],
        };
        let f = run_lm(problem, p.clone(), opts.max_iterations).map_err(|e| e.context(format!("wing {wing}")))?;
        iterations += f.iterations;
        p = f.p;
        if round == opts.reweight_rounds {
            break;
        }
        let g = glider_with(&base, fit, &p[..ns]);
        let mut resid = Vec::with_capacity(trials.len());
        for (i, t) in trials.iter().enumerate() {
            resid.push(misfit(&g, t, layout.local(&p, i)).map_err(|e| e.in_trial(&t.id))?);
        }
        // After the first fit, a trial the model cannot follow at all (a position residual ten
        // times the others') is left out with its residual named, and the rest refitted.
        if round == 0 {
            let rms: Vec<f64> = trials.iter().zip(&resid).map(|(t, r)| position_rms(t, r)).collect();
            let (limit, median) = outlier_limit(&rms);
            if rms.iter().any(|r| *r > limit) {
                let mut q = p[..ns].to_vec();
                let mut keep = Vec::new();
                for (i, t) in trials.iter().enumerate() {
                    if rms[i] > limit {
                        skipped.push(SkippedTrial {
                            trial_id: t.id.clone(),
                            reason: unfollowable(rms[i], median, "after the joint fit"),
                        });
                    } else {
                        q.extend_from_slice(layout.local(&p, i));
                        keep.push(t.clone());
                    }
                }
                trials = keep;
                p = q;
                layout = Layout::new(ns, &trials);
                weights = guessed_weights(&trials);
                continue;
            }
        }
        weights = reweight(&trials, &resid, &weights);
        round += 1;
    }
    let n_obs: usize = trials.iter().map(|t| t.obs.len()).sum();
    let problem = Problem {
        base,
        fit,
        trials: &trials,
        weights: &weights,
        layout: layout.clone(),
        frozen: &[],
    };
    let blocks = problem.blocks(&p)?;
    let lin = problem.assemble(&blocks);
    let n_used: usize = weights.iter().flatten().filter(|w| **w > 0.0).count();
    let outliers = n_obs - n_used;
    let dof = n_used.saturating_sub(layout.len()).max(1);
    let chi2 = lin.cost;
    let chi2_dof = chi2 / dof as f64;
    let full_inv = held_fixed(lin.jtj.clone()).try_inverse().ok_or_else(|| {
        Error::input(format!(
            "wing {wing}: the normal matrix is singular: the data cannot determine every parameter"
        ))
    })?;
    // Shared parameters: Schur complement, identifiability, Cramer-Rao bound, jackknife.
    let names: Vec<&str> = fit.iter().map(|&i| PARAMETER_NAMES[i]).collect();
    let pieces: Vec<(DMatrix<f64>, DVector<f64>)> = blocks
        .iter()
        .zip(&trials)
        .map(|(b, t)| {
            schur(b).ok_or_else(|| {
                Error::input("its release and current cannot be determined (singular nuisance block)").in_trial(&t.id)
            })
        })
        .collect::<Result<_>>()?;
    let s_total = pieces.iter().fold(DMatrix::zeros(ns, ns), |a, (s, _)| a + s);
    let ident = Identifiability::from_normal_matrix(&names, &s_total);
    let mut undetermined = ident.notes.clone();
    if ident.singular {
        return Err(Error::input(format!(
            "wing {wing}: the data cannot support this fit: {}",
            undetermined.join("; ")
        )));
    }
    let crb = s_total
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::input(format!("wing {wing}: the shared normal matrix is singular")))?
        * chi2_dof.max(1.0);
    let crb_se: Vec<f64> = (0..ns).map(|k| crb[(k, k)].sqrt()).collect();
    let n_trials = trials.len();
    // Delete each trial in turn and refit the rest from the full fit (with its weights); the
    // shift of the shared parameters is the jackknife's deletion. A one-step (linearised)
    // deletion underestimates the spread of the slopes by a quarter to a half (measured against
    // refits), so it only stands in where a refit fails.
    let deletes: Vec<Option<DVector<f64>>> = (0..n_trials)
        .map(|i| {
            if n_trials < 3 {
                return None;
            }
            let rest: Vec<TrialRecord> = trials
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, t)| t.clone())
                .collect();
            let w: Vec<Vec<f64>> = weights
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, w)| w.clone())
                .collect();
            let lay = Layout::new(ns, &rest);
            let mut start = p[..ns].to_vec();
            for j in (0..n_trials).filter(|j| *j != i) {
                start.extend_from_slice(layout.local(&p, j));
            }
            let problem = Problem {
                base,
                fit,
                trials: &rest,
                weights: &w,
                layout: lay,
                frozen: &[],
            };
            match run_lm(problem, start, opts.max_iterations) {
                Ok(f) => Some(DVector::from_iterator(ns, (0..ns).map(|k| f.p[k] - p[k]))),
                Err(_) => {
                    let (s_i, g_i) = &pieces[i];
                    (&s_total - s_i).try_inverse().map(|inv| inv * g_i)
                }
            }
        })
        .collect();
    let jackknife = n_trials >= 3 && deletes.iter().all(Option::is_some);
    let (cov, q, interval_method) = if jackknife {
        let d: Vec<DVector<f64>> = deletes.iter().flatten().cloned().collect();
        let mean = d.iter().fold(DVector::zeros(ns), |a, x| a + x) / n_trials as f64;
        let mut v = DMatrix::zeros(ns, ns);
        for x in &d {
            let e = x - &mean;
            v += &e * e.transpose();
        }
        v *= (n_trials as f64 - 1.0) / n_trials as f64;
        (
            v,
            t975(n_trials - 1),
            format!(
                "delete-one-trial jackknife over {n_trials} trials (each deletion refitted), Student's t with {} dof; the Cramer-Rao bound, which takes the residuals as white, is in crb_se",
                n_trials - 1
            ),
        )
    } else {
        undetermined.push(format!(
            "with {n_trials} trial(s) the jackknife over trials is not possible: the intervals are the Cramer-Rao bound, which takes the residuals as white and is too narrow when currents wander"
        ));
        (
            crb.clone(),
            t975(dof),
            "Cramer-Rao bound scaled by chi^2/dof (too few trials for the jackknife)".into(),
        )
    };
    let se: Vec<f64> = (0..ns).map(|k| cov[(k, k)].max(0.0).sqrt()).collect();
    let correlation: Vec<Vec<f64>> = (0..ns)
        .map(|a| (0..ns).map(|b| cov[(a, b)] / (se[a] * se[b])).collect())
        .collect();
    let coefficient = |i: usize| {
        let k = fit.iter().position(|&x| x == i);
        Coefficient::new(
            PARAMETER_NAMES[i],
            k.map(|k| (p[k], se[k])),
            q,
            start_values[i],
            prior[i],
        )
    };
    let coefficients: Vec<Coefficient> = (0..6).map(coefficient).collect();
    let body: Vec<Coefficient> = (6..9).map(coefficient).collect();
    let intervals: Vec<(f64, f64)> = fit
        .iter()
        .map(|&i| if i < 6 { &coefficients[i] } else { &body[i - 6] })
        .map(|c| (c.ci_low, c.ci_high))
        .collect();
    undetermined.extend(estimate_notes(&names, &correlation, &intervals));
    // Leave each trial out: its shared parameters from the jackknife's refit, then its own
    // release and current refitted.
    let g_hat = glider_with(&base, fit, &p[..ns]);
    let loo: Vec<Option<Vec<ChannelRms>>> = if opts.leave_one_out && n_trials >= 2 {
        (0..n_trials)
            .into_par_iter()
            .map(|i| {
                let d = deletes[i].as_ref()?;
                let shared: Vec<f64> = (0..ns).map(|k| p[k] + d[k]).collect();
                let local = fit_nuisance(
                    &base,
                    fit,
                    &shared,
                    &trials[i],
                    &weights[i],
                    layout.local(&p, i).to_vec(),
                    &[],
                )
                .ok()?;
                let g = glider_with(&base, fit, &shared);
                let pred = predict(&g, &trials[i], &local).ok()?;
                Some(channel_rms(&trials[i], &pred, &weights[i]))
            })
            .collect()
    } else {
        vec![None; n_trials]
    };
    let mut trial_fits = Vec::with_capacity(n_trials);
    let mut current_notes = Vec::new();
    for (i, t) in trials.iter().enumerate() {
        let l = layout.local(&p, i);
        let o = layout.offsets[i];
        let se_local = |k: usize| (full_inv[(o + k, o + k)] * chi2_dof.max(1.0)).max(0.0).sqrt();
        let pred = predict(&g_hat, t, l).map_err(|e| e.in_trial(&t.id))?;
        let (cu, cw) = (l[4] * 1e3, l[5] * 1e3);
        let (su, sw) = (se_local(4) * 1e3, se_local(5) * 1e3);
        current_notes.push((su, sw));
        trial_fits.push(TrialFit {
            trial_id: t.id.clone(),
            m0_kg: t.controls.m0_kg,
            rp1_m: t.controls.rp1_m,
            release_s: l[0],
            release_x_m: l[1],
            release_z_m: l[2],
            release_pitch_deg: l[3].to_degrees(),
            current_u_mm_s: cu,
            current_u_se_mm_s: su,
            current_w_mm_s: cw,
            current_w_se_mm_s: sw,
            turn_s: l.get(6).copied().filter(|_| t.schedule.is_step()),
            pump_end_s: l
                .get(6)
                .copied()
                .filter(|_| matches!(t.schedule, Schedule::Logged { .. })),
            measurements: t.obs.len(),
            outliers: weights[i].iter().filter(|w| **w == 0.0).count(),
            rms: channel_rms(t, &pred, &weights[i]),
            loo_rms: loo[i].clone().unwrap_or_default(),
            warnings: t.warnings.clone(),
            simulated: sampled(&g_hat, t, l),
        });
    }
    if !current_notes.is_empty() {
        let mu = current_notes.iter().map(|c| c.0).sum::<f64>() / current_notes.len() as f64;
        let mw = current_notes.iter().map(|c| c.1).sum::<f64>() / current_notes.len() as f64;
        undetermined.push(format!(
            "the constant current of a trial is determined to about {mu:.2} mm/s horizontally and {mw:.2} mm/s vertically (mean standard error, Cramer-Rao)"
        ));
    }
    let settings: BTreeSet<String> = trials
        .iter()
        .map(|t| format!("{:.2}/{:.2}", t.controls.m0_kg * 1e3, t.controls.rp1_m * 1e3))
        .collect();
    Ok(Identification {
        wing: wing.into(),
        coefficients,
        fitted: names.iter().map(|s| s.to_string()).collect(),
        correlation,
        measurements: n_trials,
        settings: settings.len(),
        residual_count: n_used,
        dof,
        chi2,
        chi2_per_dof: chi2_dof,
        covariance_scaled: false,
        start_method: start_method.into(),
        iterations,
        singular_values: ident.singular_values,
        undetermined,
        residuals: vec![],
        leave_one_out: vec![],
        loo_rms_speed_pct: None,
        loo_rms_glide_angle_deg: None,
        seconds: started.elapsed().as_secs_f64(),
        method: "trajectory".into(),
        interval_method,
        extra_scatter: None,
        trajectory: Some(TrajectoryReport {
            body,
            trials: trial_fits,
            skipped,
            outliers,
            crb_se,
            crb_names: names.iter().map(|s| s.to_string()).collect(),
            integration_step_s: STEP_S,
        }),
    })
}

/// RMS of the residuals (prediction - measurement) per channel, over the measurements kept.
fn channel_rms(rec: &TrialRecord, pred: &[f64], weights: &[f64]) -> Vec<ChannelRms> {
    let mut out = Vec::new();
    for c in Channel::ALL {
        let (unit, f) = c.display_unit();
        let v: Vec<f64> = rec
            .obs
            .iter()
            .zip(pred)
            .zip(weights)
            .filter(|((o, _), w)| o.channel == c && **w > 0.0)
            .map(|((o, y), _)| (y - o.value) * f)
            .collect();
        if !v.is_empty() {
            let n = v.len() as f64;
            out.push(ChannelRms {
                channel: c.name().into(),
                unit: unit.into(),
                mean: v.iter().sum::<f64>() / n,
                rms: (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
                count: v.len(),
            });
        }
    }
    out
}

/// The simulated trajectory at about 5 Hz (t, x, z, pitch deg), from the record's first to last time.
fn sampled(g: &crate::model::Glider, rec: &TrialRecord, local: &[f64]) -> Vec<[f64; 4]> {
    let (Some(first), Some(last)) = (rec.obs.first(), rec.obs.last()) else {
        return vec![];
    };
    let n = ((last.t_s - first.t_s) * 5.0).ceil().max(1.0) as usize;
    let times = TrialRecord {
        obs: (0..=n)
            .map(|k| Obs {
                t_s: first.t_s + (last.t_s - first.t_s) * k as f64 / n as f64,
                channel: Channel::X,
                value: 0.0,
            })
            .collect(),
        ..rec.clone()
    };
    let mut out = Vec::with_capacity(n + 1);
    let _ = integrate(g, &times, local, |k, s| {
        out.push([times.obs[k].t_s, s.x_m, s.z_m, s.theta.to_degrees()])
    });
    out
}

/// `glidelab identify --method trajectory`: every tracked trial of wing set `wing` in the batch
/// output folder `out` of campaign `c`, fitted with the parameters named in `fit_list`. Trials that
/// failed in the batch or cannot be read or fitted are reported in the result; the others are fitted.
pub fn identify_campaign(
    c: &crate::campaign::Campaign,
    out: &crate::artifact::OutputDir,
    prior: &GliderFile,
    wing: &str,
    fit_list: &str,
) -> Result<Identification> {
    let fit = parse_trajectory_fit(fit_list)?;
    c.check_wing(wing)?;
    if !out.path().is_dir() {
        return Err(Error::file(
            out.path(),
            "no such batch output folder: `glidelab batch` (or `run`) writes the tracks there first",
        ));
    }
    let (records, skipped) = load_trials(c, out, wing, 0.5 * prior.body.length_m)?;
    identify_trajectory(
        prior,
        wing,
        &records,
        skipped,
        &TrajectoryOptions {
            fit,
            ..Default::default()
        },
    )
}
