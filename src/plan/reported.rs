//! What the steady method will report after a campaign, simulated: [`expected_reported`] turns
//! the ways a campaign may turn out ([`Outcome`]: the existing and planned trials' measured
//! values, [`TrialInfo`]) into the [`Reported`] standard errors, their median and the range one
//! campaign's fall in.
//!
//! `identify` reports per coefficient the larger of the model's error, (J^T J)^-1, and a
//! delete-one-trial jackknife. With trials of very unequal weight, which an optimal design makes
//! (a few trials at the extreme settings carry most of what is known about a slope), the
//! jackknife rests on those few: it is larger than the model's error on average (deleting a
//! trial of high leverage moves the fit by more than its share) and it scatters from campaign to
//! campaign as a chi-square of few degrees of freedom. Both are simulated here in the linearised
//! fit, exactly: per trial i a score u_i = J_i^T W_i e_i of the raw noise, normal with covariance
//! its information I_i and independent between trials; the full fit moves by C U (C the inverse of
//! the total information T, U the sum of the scores), trial i's residual score is then
//! g_i = u_i - I_i C U, and deleting it moves the fit by d_i = -(T - I_i)^-1 g_i. The jackknife's
//! error is sqrt((n - 1)/n sum (d_i - mean d)^2), as `identify` computes it from its refits.
//! The scatter the steady method adds to the segments' standard errors is estimated again in
//! every simulated campaign from its noise (the Paule-Mandel estimate `identify` makes), so that
//! its own scatter from campaign to campaign, with a few tens of glides, is in the range too.
//! The existing trials' noise scatters as much as their segments showed, the planned trials' as
//! much as the plan assumes for a new glide: the estimate pools them as `identify` will.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::identify::{paule_mandel, whitened_jacobian, Measurement};
use crate::model::Glider;

/// The jackknife needs this many trials (as in `identify`).
const JACKKNIFE_TRIALS: usize = 4;

/// The factor within which the planning issue asks the predicted and the reported errors to
/// agree: [`Reported::within`] is how often one campaign's reported error does.
pub const AGREEMENT: f64 = 1.5;

/// One measured value of a trial: its channel (0 speed, 1 glide angle, 2 pitch), the derivative
/// of the prediction with respect to the coefficients (scaled units) and its segment's standard
/// error.
#[derive(Debug, Clone)]
struct Row {
    channel: usize,
    j: DVector<f64>,
    se: f64,
}

/// One trial's measured values as the fit sees them (its glides' Jacobian rows and standard
/// errors, in the coefficients' scaled units of [`super::optimal::scale_information`]).
#[derive(Debug, Clone, Default)]
pub struct TrialInfo {
    rows: Vec<Row>,
    /// The scatter its values' noise carries beyond their standard errors, where it is known
    /// apart from the campaign's (an existing trial's, as its segments showed it).
    scatter: Option<[f64; 3]>,
}

impl TrialInfo {
    /// The trial whose steady glides are `glides` (none: a trial that did not settle), at the
    /// coefficients of `g`; None where `g` predicts no glide at one of them.
    pub(crate) fn from_glides(g: &Glider, fit: &[usize], glides: &[Measurement], scales: &[f64]) -> Option<TrialInfo> {
        if glides.is_empty() {
            return Some(TrialInfo::default());
        }
        let w = whitened_jacobian(g, fit, glides)?;
        let ses = glides.iter().flat_map(|m| {
            [
                Some((0, m.speed_se_m_s)),
                Some((1, m.glide_angle_se_deg)),
                m.pitch.map(|p| (2, p.1)),
            ]
            .into_iter()
            .flatten()
        });
        let rows = ses
            .enumerate()
            .map(|(r, (channel, se))| Row {
                channel,
                j: DVector::from_fn(fit.len(), |k, _| w[(r, k)] * se * scales[k]),
                se,
            })
            .collect();
        Some(TrialInfo { rows, scatter: None })
    }

    /// The trial with its noise scattering by `scatter` beyond the standard errors, whatever the
    /// campaign's.
    pub fn scattering(self, scatter: [f64; 3]) -> TrialInfo {
        TrialInfo {
            scatter: Some(scatter),
            ..self
        }
    }

    /// Whether the trial gave a steady glide at all.
    pub fn settled(&self) -> bool {
        !self.rows.is_empty()
    }

    fn weight(r: &Row, scatter: &[f64; 3]) -> f64 {
        1.0 / (r.se * r.se + scatter[r.channel] * scatter[r.channel])
    }

    /// The information with each standard error widened by the channel's `scatter`.
    pub fn information(&self, k: usize, scatter: &[f64; 3]) -> DMatrix<f64> {
        self.rows.iter().fold(DMatrix::zeros(k, k), |m, r| {
            m + &r.j * r.j.transpose() * Self::weight(r, scatter)
        })
    }
}

/// The standard errors the steady method is expected to report, per coefficient (scaled units).
#[derive(Debug, Clone, PartialEq)]
pub struct Reported {
    /// The median over the simulated campaigns.
    pub median: Vec<f64>,
    /// The 10th and 90th percentiles: the range 80 % of campaigns report within.
    pub low: Vec<f64>,
    /// The 90th percentiles.
    pub high: Vec<f64>,
    /// The fraction of campaigns whose reported error lies within a factor [`AGREEMENT`] of the
    /// median.
    pub within: Vec<f64>,
    /// Element n: the fraction of campaigns in which exactly n of the coefficients' reported
    /// errors lie within a factor [`AGREEMENT`] of their medians (the last: all of them); not
    /// what the `within` fractions would give for independent errors, as the coefficients'
    /// errors move together.
    pub agreeing: Vec<f64>,
    /// Element n: the fraction of campaigns in which exactly n of the coefficients' reported
    /// errors lie inside their 80 % ranges (`low` to `high`); as for `agreeing`, the coefficients
    /// move together, so the count over coefficients is not binomial.
    pub inside: Vec<f64>,
    /// The median of the model's errors alone, (J^T J)^-1, without the jackknife.
    pub model: Vec<f64>,
    /// The mean number of planned trials that settle.
    pub settled: f64,
}

/// The inverse of a symmetric information, None where it is singular (its smallest eigenvalue
/// below 1e-12 of its largest).
pub(super) fn inverse(info: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let eig = info.clone().symmetric_eigen().eigenvalues;
    if !(eig.min() > 1e-12 * eig.max().max(f64::MIN_POSITIVE)) {
        return None;
    }
    info.clone().try_inverse()
}

/// One campaign's reported errors and the model's alone from the trials `trials`, with noise
/// drawn from `rng`: each value's noise normal with its standard error widened by the true
/// `scatter`, which the campaign estimates again (`None`: the standard errors are taken as
/// known and no scatter is estimated). None where the information is singular.
fn one_campaign(
    trials: &[&TrialInfo],
    scatter: Option<&[f64; 3]>,
    rng: &mut ChaCha8Rng,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let k = trials.iter().find_map(|t| t.rows.first())?.j.len();
    let truth = scatter.copied().unwrap_or([0.0; 3]);
    let noise: Vec<Vec<f64>> = trials
        .iter()
        .map(|t| {
            let s = match (scatter, t.scatter) {
                (Some(_), Some(own)) => own,
                _ => truth,
            };
            t.rows
                .iter()
                .map(|r| (r.se * r.se + s[r.channel] * s[r.channel]).sqrt() * rng.sample::<f64, _>(StandardNormal))
                .collect()
        })
        .collect();
    let estimated: [f64; 3] = match scatter {
        None => [0.0; 3],
        Some(_) => std::array::from_fn(|c| {
            let v: Vec<(f64, f64)> = trials
                .iter()
                .zip(&noise)
                .flat_map(|(t, e)| {
                    t.rows
                        .iter()
                        .zip(e)
                        .filter(|(r, _)| r.channel == c)
                        .map(|(r, e)| (*e, r.se))
                })
                .collect();
            // Raw noise, not a fit's residuals: all its values are degrees of freedom.
            paule_mandel(&v, v.len() as f64)
        }),
    };
    let infos: Vec<DMatrix<f64>> = trials.iter().map(|t| t.information(k, &estimated)).collect();
    let total = infos.iter().fold(DMatrix::zeros(k, k), |s, m| s + m);
    let c = inverse(&total)?;
    let model: Vec<f64> = (0..k).map(|j| c[(j, j)].sqrt()).collect();
    let n = trials.len();
    if n < JACKKNIFE_TRIALS {
        return Some((model.clone(), model));
    }
    // Each trial's score of its noise, with the weights the fit gives it.
    let u: Vec<DVector<f64>> = trials
        .iter()
        .zip(&noise)
        .map(|(t, e)| {
            t.rows.iter().zip(e).fold(DVector::zeros(k), |s, (r, e)| {
                s + &r.j * (e * TrialInfo::weight(r, &estimated))
            })
        })
        .collect();
    let shift = &c * u.iter().fold(DVector::zeros(k), |s, x| s + x);
    let mut d = Vec::with_capacity(n);
    for (info, ui) in infos.iter().zip(&u) {
        // A trial without which the rest cannot be fitted: `identify` then makes no jackknife.
        let Some(rest) = inverse(&(&total - info)) else {
            return Some((model.clone(), model));
        };
        d.push(rest * (ui - info * &shift));
    }
    let mean = d.iter().fold(DVector::zeros(k), |s, x| s + x) / n as f64;
    let reported = (0..k)
        .map(|j| {
            let jack = ((n - 1) as f64 / n as f64 * d.iter().map(|x| (x[j] - mean[j]).powi(2)).sum::<f64>()).sqrt();
            model[j].max(jack)
        })
        .collect();
    Some((reported, model))
}

/// One way a campaign may turn out: the existing trials and the planned ones (a planned trial
/// that did not settle has no rows), all at one set of coefficients the data still allow.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// The existing trials' information.
    pub existing: Vec<TrialInfo>,
    /// The planned trials' information.
    pub planned: Vec<TrialInfo>,
}

/// The errors the steady method is expected to report: over `campaigns` simulated campaigns,
/// each one of the `outcomes` in turn with its own noise, widened by the true `scatter` and the
/// scatter estimated again in every campaign (None: the standard errors taken as known), the
/// median and the 10th and 90th percentiles. None where no campaign's information is regular.
pub fn expected_reported(
    outcomes: &[Outcome],
    scatter: Option<&[f64; 3]>,
    campaigns: usize,
    seed: u64,
) -> Option<Reported> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut runs: Vec<Vec<f64>> = Vec::with_capacity(campaigns);
    let mut models: Vec<Vec<f64>> = Vec::with_capacity(campaigns);
    let mut settled = 0;
    for o in outcomes.iter().cycle().take(campaigns) {
        let trials: Vec<&TrialInfo> = o.existing.iter().chain(&o.planned).filter(|t| t.settled()).collect();
        settled += o.planned.iter().filter(|t| t.settled()).count();
        if let Some((se, model)) = one_campaign(&trials, scatter, &mut rng) {
            runs.push(se);
            models.push(model);
        }
    }
    let k = runs.first()?.len();
    let quantile = |v: &[Vec<f64>], j: usize, q: f64| {
        let mut v: Vec<f64> = v.iter().map(|r| r[j]).collect();
        v.sort_by(f64::total_cmp);
        let x = q * (v.len() - 1) as f64;
        let (a, b) = (x.floor() as usize, x.ceil() as usize);
        v[a] + (x - a as f64) * (v[b] - v[a])
    };
    let median: Vec<f64> = (0..k).map(|j| quantile(&runs, j, 0.5)).collect();
    let agrees = |r: &[f64], j: usize| (median[j] / AGREEMENT..=median[j] * AGREEMENT).contains(&r[j]);
    let within = (0..k)
        .map(|j| runs.iter().filter(|r| agrees(r, j)).count() as f64 / runs.len() as f64)
        .collect();
    let mut agreeing = vec![0.0; k + 1];
    for r in &runs {
        agreeing[(0..k).filter(|&j| agrees(r, j)).count()] += 1.0 / runs.len() as f64;
    }
    let low: Vec<f64> = (0..k).map(|j| quantile(&runs, j, 0.1)).collect();
    let high: Vec<f64> = (0..k).map(|j| quantile(&runs, j, 0.9)).collect();
    let mut inside = vec![0.0; k + 1];
    for r in &runs {
        inside[(0..k).filter(|&j| (low[j]..=high[j]).contains(&r[j])).count()] += 1.0 / runs.len() as f64;
    }
    Some(Reported {
        within,
        agreeing,
        inside,
        median,
        low,
        high,
        model: (0..k).map(|j| quantile(&models, j, 0.5)).collect(),
        settled: settled as f64 / campaigns as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against an independent computation: a straight line fitted to n points by least squares,
    /// the delete-one jackknife of its slope computed by refitting (nalgebra's solver) over
    /// simulated noise; its mean and percentiles match the linearised simulation's.
    #[test]
    fn the_simulated_jackknife_matches_refits_of_a_line() {
        // Points at x = 0..8 and one far out at 30: the far point carries the slope.
        let xs: Vec<f64> = (0..8).map(f64::from).chain([30.0]).collect();
        let trials: Vec<TrialInfo> = xs
            .iter()
            .map(|&x| TrialInfo {
                rows: vec![Row {
                    channel: 0,
                    j: DVector::from_vec(vec![1.0, x]),
                    se: 1.0,
                }],
                scatter: None,
            })
            .collect();
        let sim = expected_reported(
            &[Outcome {
                existing: trials.clone(),
                planned: vec![],
            }],
            None,
            20_000,
            3,
        )
        .unwrap();
        let fit = |pts: &[(f64, f64)]| {
            let a = DMatrix::from_fn(pts.len(), 2, |r, c| if c == 0 { 1.0 } else { pts[r].0 });
            let y = DVector::from_iterator(pts.len(), pts.iter().map(|p| p.1));
            (a.transpose() * &a).try_inverse().unwrap() * a.transpose() * y
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let total = trials
            .iter()
            .fold(DMatrix::zeros(2, 2), |s, t| s + t.information(2, &[0.0; 3]));
        let model = total.try_inverse().unwrap()[(1, 1)].sqrt();
        let mut slope: Vec<f64> = (0..20_000)
            .map(|_| {
                let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, rng.sample::<f64, _>(StandardNormal))).collect();
                let n = pts.len();
                let del: Vec<f64> = (0..n).map(|i| fit(&[&pts[..i], &pts[i + 1..]].concat())[1]).collect();
                let m = del.iter().sum::<f64>() / n as f64;
                ((n - 1) as f64 / n as f64 * del.iter().map(|d| (d - m).powi(2)).sum::<f64>())
                    .sqrt()
                    .max(model)
            })
            .collect();
        slope.sort_by(f64::total_cmp);
        let (p10, median, p90) = (slope[2_000], slope[10_000], slope[18_000]);
        let within = slope
            .iter()
            .filter(|s| (median / AGREEMENT..=median * AGREEMENT).contains(*s))
            .count() as f64
            / slope.len() as f64;
        eprintln!(
            "within a factor {AGREEMENT} of the median: refits {within:.3}, simulated {:.3}",
            sim.within[1]
        );
        // Both fractions from 20,000 campaigns, a binomial standard error of 0.3 % each: the bar
        // is over three standard errors of their difference.
        assert!(
            (sim.within[1] - within).abs() < 0.015,
            "within a factor {AGREEMENT}: simulated {}, refits {within}",
            sim.within[1]
        );
        // The count of coefficients that agree, campaign by campaign, adds up to the fractions.
        let mean_count: f64 = sim.agreeing.iter().enumerate().map(|(n, f)| n as f64 * f).sum();
        assert!(
            (sim.agreeing.iter().sum::<f64>() - 1.0).abs() < 1e-9
                && (mean_count - sim.within.iter().sum::<f64>()).abs() < 1e-9,
            "{:?} against {:?}",
            sim.agreeing,
            sim.within
        );
        eprintln!(
            "model {model:.4}; refits median {median:.4}, 10 % {p10:.4}, 90 % {p90:.4}; simulated {:.4}, {:.4}, {:.4}",
            sim.median[1], sim.low[1], sim.high[1]
        );
        // The far point's leverage makes the jackknife larger than the model's error in most campaigns.
        assert!(
            median > 1.2 * model,
            "refits: median {median} against the model's {model}"
        );
        for (name, a, b) in [
            ("median", sim.median[1], median),
            ("10th percentile", sim.low[1], p10),
            ("90th percentile", sim.high[1], p90),
        ] {
            assert!((a / b - 1.0).abs() < 0.03, "{name}: simulated {a}, refits {b}");
        }
    }
}
