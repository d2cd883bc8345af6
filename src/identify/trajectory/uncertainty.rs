//! The uncertainty of a trajectory fit: the normal equations at the fit ([`Statistics`]: the
//! shared parameters' information with each trial's nuisance parameters eliminated, the
//! Cramer-Rao bound, what the data cannot determine), the delete-one-trial jackknife
//! ([`deletions`], each deletion refitted) and the intervals it gives ([`Intervals`]), and each
//! trial predicted by the fit without it ([`leave_one_out`]).

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::chain::Chain;
use super::fit::{fit_nuisance, run_lm, solver, Fitted};
use super::plane::{remapped, PlaneUncertainty};
use super::predict::{glider_with, predict_seen, PARAMETER_NAMES};
use super::problem::{Layout, Problem, TrialBlock};
use super::report::channel_rms;
use super::{TrajectoryOptions, TrialRecord};
use crate::artifact::ChannelRms;
use crate::error::{Error, Result};
use crate::identify::identifiability::Identifiability;
use crate::lm::WARM_DAMPING;
use crate::model::Glider;
use crate::stats::t975;

/// Fewer trials than this leave no jackknife: the intervals are then the Cramer-Rao bound's.
const JACKKNIFE_MIN_TRIALS: usize = 3;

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

/// Schur complement of the nuisance block of one trial: ss - sn nn^-1 sn^T, and the shared
/// gradient with the nuisance part eliminated.
fn schur(b: &TrialBlock) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let inv = held_fixed(b.nn.clone()).try_inverse()?;
    let s = &b.ss - &b.sn * &inv * b.sn.transpose();
    let g = &b.gs - &b.sn * &inv * &b.gn;
    Some((s, g))
}

/// The normal equations at the fit and what follows from them.
pub(super) struct Statistics {
    /// Measurements used (not dropped as outliers), and those dropped.
    pub(super) used: usize,
    pub(super) outliers: usize,
    pub(super) dof: usize,
    pub(super) chi2: f64,
    pub(super) chi2_dof: f64,
    /// The inverse of the whole normal matrix (shared and nuisance parameters).
    pub(super) full_inv: DMatrix<f64>,
    /// Each trial's block of the normal equations at the fit.
    pub(super) blocks: Vec<TrialBlock>,
    /// Each trial's share of the shared parameters' normal matrix and gradient, its nuisance
    /// parameters eliminated; and their sum.
    pub(super) pieces: Vec<(DMatrix<f64>, DVector<f64>)>,
    pub(super) s_total: DMatrix<f64>,
    pub(super) identifiability: Identifiability,
    /// The Cramer-Rao bound of the shared parameters, scaled by chi^2/dof where that exceeds one.
    pub(super) crb: DMatrix<f64>,
}

impl Statistics {
    /// The standard error of trial `i`'s nuisance parameter `k` (Cramer-Rao, scaled as the bound is).
    pub(super) fn local_se(&self, f: &Fitted, i: usize, k: usize) -> f64 {
        let o = f.layout.offsets[i] + k;
        (self.full_inv[(o, o)] * self.chi2_dof.max(1.0)).max(0.0).sqrt()
    }
}

/// The normal equations at the fit `f`: chi^2 and its degrees of freedom, the shared parameters'
/// information (each trial's nuisance parameters eliminated by its Schur complement), what the
/// data cannot determine (an error where it cannot support the fit at all), and the Cramer-Rao bound.
pub(super) fn statistics(base: Glider, fit: &[usize], f: &Fitted, wing: &str) -> Result<Statistics> {
    let problem = f.problem(base, fit);
    let blocks = problem.blocks(&f.p)?;
    let lin = problem.assemble(&blocks);
    let used: usize = f.weights.iter().flatten().filter(|w| **w > 0.0).count();
    let outliers = f.measurements() - used;
    let dof = used.saturating_sub(f.layout.len()).max(1);
    let chi2 = lin.cost;
    let chi2_dof = chi2 / dof as f64;
    let full_inv = held_fixed(lin.jtj.clone()).try_inverse().ok_or_else(|| {
        Error::numerical(format!(
            "wing {wing}: the normal matrix is singular: the data cannot determine every parameter"
        ))
    })?;
    let names: Vec<&str> = fit.iter().map(|&i| PARAMETER_NAMES[i]).collect();
    let pieces: Vec<(DMatrix<f64>, DVector<f64>)> = blocks
        .iter()
        .zip(&f.trials)
        .map(|(b, t)| {
            schur(b).ok_or_else(|| {
                Error::numerical("its release and current cannot be determined (singular nuisance block)")
                    .in_trial(&t.id)
            })
        })
        .collect::<Result<_>>()?;
    let ns = fit.len();
    let s_total = pieces.iter().fold(DMatrix::zeros(ns, ns), |a, (s, _)| a + s);
    let identifiability = Identifiability::from_normal_matrix(&names, &s_total);
    if identifiability.singular {
        return Err(Error::input(format!(
            "wing {wing}: the data cannot support this fit: {}",
            identifiability.notes.join("; ")
        )));
    }
    let crb = s_total
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::numerical(format!("wing {wing}: the shared normal matrix is singular")))?
        * chi2_dof.max(1.0);
    Ok(Statistics {
        used,
        outliers,
        dof,
        chi2,
        chi2_dof,
        full_inv,
        blocks,
        pieces,
        s_total,
        identifiability,
        crb,
    })
}

/// The delete-one-trial jackknife's deletions: each trial deleted in turn and the rest refitted
/// from the full fit (with its weights, the damping [`WARM_DAMPING`], and the full fit's normal
/// equations without the trial's block as the first linearisation); the shift of the shared
/// parameters is the deletion. A
/// one-step (linearised) deletion underestimates the spread of the slopes by a quarter to a half
/// (measured against refits), so it only stands in where a refit fails. None for every trial
/// below [`JACKKNIFE_MIN_TRIALS`] trials.
pub(super) fn deletions(
    base: Glider,
    opts: &TrajectoryOptions,
    f: &Fitted,
    st: &Statistics,
) -> Vec<Option<DVector<f64>>> {
    let n_trials = f.trials.len();
    let ns = f.layout.shared;
    (0..n_trials)
        .map(|i| {
            if n_trials < JACKKNIFE_MIN_TRIALS {
                return None;
            }
            let others = || (0..n_trials).filter(move |j| *j != i);
            let rest: Vec<TrialRecord> = others().map(|j| f.trials[j].clone()).collect();
            let w: Vec<Vec<f64>> = others().map(|j| f.weights[j].clone()).collect();
            let mut start = f.shared().to_vec();
            for j in others() {
                start.extend_from_slice(f.local(j));
            }
            let problem = Problem {
                base,
                chain: Chain::default(),
                fit: &opts.fit,
                trials: &rest,
                weights: &w,
                layout: Layout::new(ns, &rest),
                frozen: &[],
                water: f.water,
            };
            // The rest's normal equations at the start are the full fit's without trial i.
            let first = problem.assemble(others().map(|j| &st.blocks[j]));
            match run_lm(
                problem,
                start,
                opts.max_iterations,
                solver(WARM_DAMPING).with_first(first),
            ) {
                Ok(s) => Some(DVector::from_iterator(ns, (0..ns).map(|k| s.p[k] - f.p[k]))),
                Err(_) => {
                    let (s_i, g_i) = &st.pieces[i];
                    (&st.s_total - s_i).try_inverse().map(|inv| inv * g_i)
                }
            }
        })
        .collect()
}

/// The intervals of the shared parameters: their covariance, the quantile, how they were found,
/// and a note where they could only be the Cramer-Rao bound's.
pub(super) struct Intervals {
    pub(super) cov: DMatrix<f64>,
    pub(super) quantile: f64,
    pub(super) method: String,
    pub(super) note: Option<String>,
    /// Each shared parameter's standard error from the glide plane's calibration alone, where it
    /// is carried in ([`with_plane`]).
    pub(super) plane_se: Option<Vec<f64>>,
}

/// The jackknife's covariance from the deletions, with Student's t on trials - 1 dof; where a
/// deletion is missing (too few trials), the Cramer-Rao bound with t on the fit's dof.
pub(super) fn intervals(deletes: &[Option<DVector<f64>>], st: &Statistics) -> Intervals {
    let n_trials = deletes.len();
    let ns = st.crb.nrows();
    let jackknife = n_trials >= JACKKNIFE_MIN_TRIALS && deletes.iter().all(Option::is_some);
    if !jackknife {
        return Intervals {
            cov: st.crb.clone(),
            quantile: t975(st.dof),
            method: "Cramer-Rao bound scaled by chi^2/dof (too few trials for the jackknife)".into(),
            note: Some(format!(
                "with {n_trials} trial(s) the jackknife over trials is not possible: the intervals are the \
                 Cramer-Rao bound, which takes the residuals as white and is too narrow when currents wander"
            )),
            plane_se: None,
        };
    }
    let d: Vec<DVector<f64>> = deletes.iter().flatten().cloned().collect();
    let mean = d.iter().fold(DVector::zeros(ns), |a, x| a + x) / n_trials as f64;
    let mut v = DMatrix::zeros(ns, ns);
    for x in &d {
        let e = x - &mean;
        v += &e * e.transpose();
    }
    v *= (n_trials as f64 - 1.0) / n_trials as f64;
    Intervals {
        cov: v,
        quantile: t975(n_trials - 1),
        method: format!(
            "delete-one-trial jackknife over {n_trials} trials (each deletion refitted), Student's t with {} dof; \
             the Cramer-Rao bound, which takes the residuals as white, is in crb_se",
            n_trials - 1
        ),
        note: None,
        plane_se: None,
    }
}

/// `iv` with the glide plane's calibration `plane` carried in: the fit repeated through each of
/// its moved poses ([`PlaneUncertainty::moved_poses`]: the tracks remapped, the weights and the
/// current model kept, warm-started from `f`), the outer products of the shared parameters'
/// shifts added to the covariance. The quantile stays the jackknife's (Student's t on trials - 1
/// dof; the Welch-Satterthwaite dof of the sum are more, so it errs wide). A repeat that fails
/// leaves its direction out, and the note says so.
pub(super) fn with_plane(
    mut iv: Intervals,
    base: Glider,
    opts: &TrajectoryOptions,
    f: &Fitted,
    plane: &PlaneUncertainty,
) -> Intervals {
    let ns = f.layout.shared;
    let moves = plane.moved_poses();
    let shifts: Vec<Option<DVector<f64>>> = moves
        .par_iter()
        .map(|to| {
            let trials: Vec<TrialRecord> = f.trials.iter().map(|r| remapped(r, &plane.pose, to)).collect();
            let problem = Problem {
                base,
                chain: Chain::default(),
                fit: &opts.fit,
                trials: &trials,
                weights: &f.weights,
                layout: f.layout.clone(),
                frozen: &[],
                water: f.water,
            };
            let s = run_lm(problem, f.p.clone(), opts.max_iterations, solver(WARM_DAMPING)).ok()?;
            Some(DVector::from_iterator(ns, (0..ns).map(|k| s.p[k] - f.p[k])))
        })
        .collect();
    let mut cov = DMatrix::zeros(ns, ns);
    for d in shifts.iter().flatten() {
        cov += d * d.transpose();
    }
    let failed = shifts.iter().filter(|d| d.is_none()).count();
    iv.cov += &cov;
    iv.method = format!(
        "{}; plus the glide plane's calibration (the fit repeated through its pose moved by one standard \
         deviation along each of {} principal directions of the pose's covariance from the board)",
        iv.method,
        moves.len() - failed
    );
    if failed > 0 {
        let left = format!(
            "{failed} of the plane's {} directions could not be refitted and are left out",
            moves.len()
        );
        iv.note = Some(iv.note.map_or(left.clone(), |n| format!("{n}; {left}")));
    }
    iv.plane_se = Some(crate::stats::standard_errors(&cov));
    iv
}

/// Each trial predicted by the fit without it: its shared parameters from the jackknife's refit,
/// its own release and current refitted; the RMS residual per channel (None where there is no
/// deletion or the refit fails).
pub(super) fn leave_one_out(
    base: &Glider,
    opts: &TrajectoryOptions,
    f: &Fitted,
    deletes: &[Option<DVector<f64>>],
) -> Vec<Option<Vec<ChannelRms>>> {
    let n_trials = f.trials.len();
    if !(opts.leave_one_out && n_trials >= 2) {
        return vec![None; n_trials];
    }
    let fit = &opts.fit[..];
    (0..n_trials)
        .into_par_iter()
        .map(|i| {
            let d = deletes[i].as_ref()?;
            let shared: Vec<f64> = (0..fit.len()).map(|k| f.p[k] + d[k]).collect();
            let (rec, w) = (&f.trials[i], &f.weights[i]);
            let local = fit_nuisance(base, fit, &shared, rec, w, f.local(i).to_vec(), &[]).ok()?;
            let pred = predict_seen(&glider_with(base, fit, &shared), Chain::of(fit, &shared), rec, &local).ok()?;
            Some(channel_rms(rec, &pred, w))
        })
        .collect()
}
