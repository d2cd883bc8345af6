//! The uncertainty of a trajectory fit: the normal equations at the fit ([`Statistics`]: the
//! shared parameters' information with each trial's nuisance parameters eliminated, the
//! Cramer-Rao bound, what the data cannot determine), the jackknife over trials and over settings
//! ([`jackknife`]: its [`Groups`], each deletion refitted) and the intervals it gives
//! ([`Intervals`]), and each trial predicted by the fit without it ([`leave_one_out`]).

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

/// Fewer trials (or settings) than this leave no jackknife over them: a variance on fewer than
/// two degrees of freedom. Below it in trials the intervals are the Cramer-Rao bound's; below it
/// in settings the jackknife deletes trials one by one.
const JACKKNIFE_MIN_TRIALS: usize = 3;

/// What a jackknife deletes together: the trials (indices into the fit's) of each group, one
/// trial each ([`Groups::trials`]) or one setting each ([`Groups::settings`]).
pub(super) struct Groups {
    members: Vec<Vec<usize>>,
}

impl Groups {
    /// Each trial alone: the delete-one-trial jackknife's groups.
    fn trials(n: usize) -> Groups {
        Groups {
            members: (0..n).map(|i| vec![i]).collect(),
        }
    }

    /// The trials of each setting (the same controls) together, in the order of their first trial.
    fn settings(trials: &[TrialRecord]) -> Groups {
        let mut settings: Vec<(crate::model::Controls, Vec<usize>)> = Vec::new();
        for (i, t) in trials.iter().enumerate() {
            match settings.iter_mut().find(|(c, _)| *c == t.controls) {
                Some((_, members)) => members.push(i),
                None => settings.push((t.controls, vec![i])),
            }
        }
        Groups {
            members: settings.into_iter().map(|(_, m)| m).collect(),
        }
    }

    /// Whether some group holds more than one trial.
    fn repeated(&self) -> bool {
        self.members.iter().any(|m| m.len() > 1)
    }
}

/// The intervals of the fit `f` from the jackknife, and its delete-one-trial deletions (for
/// [`leave_one_out`]).
///
/// Repeats of a setting fly the same path past the same parts of the picture, so they share the
/// tracker's errors, and deleting one repeat leaves its twins to carry the same error: the
/// delete-one-trial jackknife counts them as independent and is too narrow. On heldout-3m the
/// tracked pitch's mean error per trial differs between settings by 0.0013 deg (standard
/// deviation) and between a setting's repeats by 0.0005 deg, and with the trial jackknife alone
/// cd_alpha2's interval missed the truth on two of three seeds (docs/validation.md). So where the
/// trials repeat settings, the jackknife also deletes one whole setting at a time (the cluster
/// jackknife, for errors shared within a cluster), and the intervals are its, each standard error
/// bounded from below by the trial jackknife's ([`bounded`]). Where there are fewer than
/// [`JACKKNIFE_MIN_TRIALS`] settings the trial jackknife is all there is, and a note says so.
pub(super) fn jackknife(
    base: Glider,
    opts: &TrajectoryOptions,
    f: &Fitted,
    st: &Statistics,
) -> (Intervals, Vec<Option<DVector<f64>>>) {
    let one_by_one = Groups::trials(f.trials.len());
    let deletes = deletions(base, opts, f, st, &one_by_one);
    let by_trial = intervals(&deletes, &one_by_one, st);
    if by_trial.note.is_some() {
        // Too few trials: the Cramer-Rao bound, which says so.
        return (by_trial, deletes);
    }
    let settings = Groups::settings(&f.trials);
    let iv = if !opts.over_settings || !settings.repeated() {
        by_trial
    } else if settings.members.len() < JACKKNIFE_MIN_TRIALS {
        let why = format!(
            "{} settings, fewer than the {JACKKNIFE_MIN_TRIALS} a jackknife over settings needs",
            settings.members.len()
        );
        trials_only(by_trial, &why)
    } else {
        let by_setting = deletions(base, opts, f, st, &settings);
        if by_setting.iter().all(Option::is_some) {
            bounded(intervals(&by_setting, &settings, st), &by_trial)
        } else {
            let why =
                "a setting's deletion could be neither refitted nor linearised (the rest cannot determine the fit)";
            trials_only(by_trial, why)
        }
    };
    let method = format!(
        "{}; the Cramer-Rao bound, which takes the residuals as white, is in crb_se",
        iv.method
    );
    (Intervals { method, ..iv }, deletes)
}

/// The trial jackknife's intervals `by_trial`, where the jackknife over settings cannot be had
/// (`why`), noted as leaving out the errors that repeats share.
fn trials_only(by_trial: Intervals, why: &str) -> Intervals {
    let note = format!(
        "{why}: the jackknife deletes trials, so the errors that repeats of a setting share (the tracker's, \
         along the same path) are not in the intervals"
    );
    Intervals {
        note: Some(note),
        ..by_trial
    }
}

/// `by_setting`'s intervals with each standard error bounded from below by `by_trial`'s: the
/// setting jackknife sees the errors that repeats share but rests on few settings (4 dof on the
/// demo), so by chance it can come out narrower than the trial jackknife, which counts every
/// trial (alone, it held cl0 in 2 of the 4 campaigns in a 1.5 m tank of tests/trajectory.rs's
/// coverage test, RMS error 5.2 standard errors). The covariance keeps the setting jackknife's
/// correlations and the quantile its Student's t, the wider.
fn bounded(by_setting: Intervals, by_trial: &Intervals) -> Intervals {
    let s = crate::stats::standard_errors(&by_setting.cov);
    let t = crate::stats::standard_errors(&by_trial.cov);
    let scale: Vec<f64> = s
        .iter()
        .zip(&t)
        .map(|(s, t)| if *s > 0.0 { (t / s).max(1.0) } else { 1.0 })
        .collect();
    let n = s.len();
    let cov = DMatrix::from_fn(n, n, |i, j| by_setting.cov[(i, j)] * scale[i] * scale[j]);
    let raised = scale.iter().filter(|x| **x > 1.0).count();
    Intervals {
        cov,
        method: format!(
            "{}, each standard error at least that of the delete-one-trial jackknife ({raised} of {n} raised to it)",
            by_setting.method
        ),
        ..by_setting
    }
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

/// A jackknife's deletions: each group of `groups` deleted in turn and the rest refitted from
/// the full fit (with its weights, the damping [`WARM_DAMPING`], and the full fit's normal
/// equations without the group's blocks as the first linearisation); the shift of the shared
/// parameters is the deletion. A one-step (linearised) deletion underestimates the spread of the
/// slopes by a quarter to a half (measured against refits), so it only stands in where a refit
/// fails. None for every group below [`JACKKNIFE_MIN_TRIALS`] groups.
fn deletions(
    base: Glider,
    opts: &TrajectoryOptions,
    f: &Fitted,
    st: &Statistics,
    groups: &Groups,
) -> Vec<Option<DVector<f64>>> {
    let n_trials = f.trials.len();
    let ns = f.layout.shared;
    let count = groups.members.len();
    groups
        .members
        .iter()
        .map(|g| {
            if count < JACKKNIFE_MIN_TRIALS {
                return None;
            }
            let others = || (0..n_trials).filter(move |j| !g.contains(j));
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
                    let s_g = g.iter().fold(DMatrix::zeros(ns, ns), |a, &i| a + &st.pieces[i].0);
                    let g_g = g.iter().fold(DVector::zeros(ns), |a, &i| a + &st.pieces[i].1);
                    (&st.s_total - s_g).try_inverse().map(|inv| inv * g_g)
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

/// The jackknife's covariance from the deletions of `groups`, with Student's t on groups - 1 dof;
/// where a deletion is missing (too few trials), the Cramer-Rao bound with t on the fit's dof.
fn intervals(deletes: &[Option<DVector<f64>>], groups: &Groups, st: &Statistics) -> Intervals {
    let n_trials: usize = groups.members.iter().map(Vec::len).sum();
    let count = deletes.len();
    let jackknife = count >= JACKKNIFE_MIN_TRIALS && deletes.iter().all(Option::is_some);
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
    let sizes: Vec<usize> = groups.members.iter().map(Vec::len).collect();
    let unit = if groups.repeated() {
        format!("delete-one-setting jackknife over {count} settings of {n_trials} trials")
    } else {
        format!("delete-one-trial jackknife over {n_trials} trials")
    };
    Intervals {
        cov: grouped_jackknife(&d, &sizes),
        quantile: t975(count - 1),
        method: format!("{unit} (each deletion refitted), Student's t with {} dof", count - 1),
        note: None,
        plane_se: None,
    }
}

/// The delete-a-group jackknife's covariance from the shifts `d` of the groups deleted in turn,
/// of `sizes` trials each: Busing, Meijer and van der Leeden's estimator for groups of unequal
/// size (1999, "Delete-m jackknife for unequal m", Statistics and Computing 9), with h = n / m
/// for a group of m of the n trials. For equal groups it is the usual (g - 1) / g times the sum
/// of the squared shifts about their mean.
fn grouped_jackknife(d: &[DVector<f64>], sizes: &[usize]) -> DMatrix<f64> {
    let ns = d.first().map_or(0, |x| x.len());
    let n: usize = sizes.iter().sum();
    let h: Vec<f64> = sizes.iter().map(|&m| n as f64 / m as f64).collect();
    // The jackknife's estimate less the fit's: minus the sum of (1 - 1/h) times each shift.
    let centre = d
        .iter()
        .zip(&h)
        .fold(DVector::zeros(ns), |a, (x, h)| a - x * (1.0 - 1.0 / h));
    let mut v = DMatrix::zeros(ns, ns);
    for (x, h) in d.iter().zip(&h) {
        // A group's pseudo-value less the fit's is -(h - 1) times its shift.
        let e = -x * (h - 1.0) - &centre;
        v += &e * e.transpose() / (h - 1.0);
    }
    v / d.len() as f64
}

/// `iv` with the glide plane's calibration `plane` carried in: the fit repeated through each of
/// its moved poses ([`PlaneUncertainty::moved_poses`]: the tracks remapped, the weights and the
/// current model kept, warm-started from `f`), the outer products of the shared parameters'
/// shifts added to the covariance. The quantile stays the jackknife's (Student's t on settings or
/// trials - 1 dof; the Welch-Satterthwaite dof of the sum are more, so it errs wide). A repeat
/// that fails leaves its direction out, and the note says so.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::trajectory::data::test_record;

    #[test]
    fn the_settings_group_the_trials_that_share_controls() {
        let at = |m0_kg: f64, rp1_m: f64| TrialRecord {
            controls: crate::model::Controls { m0_kg, rp1_m },
            ..test_record(vec![])
        };
        let trials = [
            at(0.02, 0.005),
            at(0.03, 0.005),
            at(0.02, 0.005),
            at(0.02, 0.007),
            at(0.03, 0.005),
        ];
        let settings = Groups::settings(&trials);
        assert_eq!(settings.members, vec![vec![0, 2], vec![1, 4], vec![3]]);
        assert!(settings.repeated());
        assert!(!Groups::trials(5).repeated());
    }

    /// The jackknife of a mean over groups of unequal size, against its closed form: deleting
    /// group j of m_j of the n values shifts the mean by m_j (mean - mean_j) / (n - m_j), and
    /// Busing et al.'s variance is then the sum over the g groups of
    /// (mean_j - mean)^2 m_j / (n - m_j), over g.
    #[test]
    fn the_grouped_jackknife_of_a_mean_is_its_closed_form() {
        let groups: [&[f64]; 4] = [&[1.0, 2.5], &[4.0], &[0.5, 3.0, 2.0], &[6.0, 1.5]];
        let n = groups.iter().map(|g| g.len()).sum::<usize>() as f64;
        let mean = groups.iter().flat_map(|g| g.iter()).sum::<f64>() / n;
        let mut shifts = Vec::new();
        let mut closed = 0.0;
        for g in groups {
            let m = g.len() as f64;
            let own = g.iter().sum::<f64>() / m;
            shifts.push(DVector::from_element(1, m * (mean - own) / (n - m)));
            closed += (own - mean).powi(2) * m / (n - m);
        }
        closed /= groups.len() as f64;
        let sizes: Vec<usize> = groups.iter().map(|g| g.len()).collect();
        let v = grouped_jackknife(&shifts, &sizes);
        assert!(
            (v[(0, 0)] - closed).abs() < 1e-12 * closed,
            "{} against {closed}",
            v[(0, 0)]
        );
    }

    #[test]
    fn the_bound_raises_a_narrower_standard_error_and_keeps_the_correlation() {
        let iv = |cov: DMatrix<f64>, quantile: f64| Intervals {
            cov,
            quantile,
            method: "m".into(),
            note: None,
            plane_se: None,
        };
        let by_setting = iv(DMatrix::from_row_slice(2, 2, &[4.0, 1.2, 1.2, 1.0]), 2.776);
        let by_trial = iv(DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.25]), 2.145);
        let b = bounded(by_setting, &by_trial);
        let se = crate::stats::standard_errors(&b.cov);
        assert!((se[0] - 2.0).abs() < 1e-12 && (se[1] - 1.5).abs() < 1e-12, "{se:?}");
        assert!((b.cov[(0, 1)] / (se[0] * se[1]) - 0.6).abs() < 1e-12);
        assert_eq!(b.quantile, 2.776);
        assert!(b.method.contains("1 of 2 raised"), "{}", b.method);
    }

    /// With one trial a group it is the usual delete-one jackknife, (n - 1) / n times the sum of
    /// the squared shifts about their mean.
    #[test]
    fn the_grouped_jackknife_of_single_trials_is_the_usual_one() {
        let d: Vec<DVector<f64>> = [0.3, -0.1, 0.4, 0.0, -0.2]
            .iter()
            .map(|x| DVector::from_element(1, *x))
            .collect();
        let mean = d.iter().map(|x| x[0]).sum::<f64>() / 5.0;
        let usual = 0.8 * d.iter().map(|x| (x[0] - mean).powi(2)).sum::<f64>();
        let v = grouped_jackknife(&d, &[1; 5]);
        assert!((v[(0, 0)] - usual).abs() < 1e-12, "{} against {usual}", v[(0, 0)]);
    }
}
