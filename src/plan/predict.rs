//! What the identification will report after a plan's trials: `Prediction` (before, after with
//! its range, and random plans of as many trials for comparison), made by `steady_prediction`
//! or `trajectory_prediction`; [`evaluate`] predicts any given plan. The steady method's
//! prediction simulates campaigns ([`super::reported`]) over trials simulated afresh at drawn
//! coefficients (`expected_errors`), so that the draws the exchange chose on do not predict it.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::candidates::{Assessed, Simulation, StillTrial};
use super::optimal::coefficient_scales;
use super::reported::{expected_reported, Outcome, Reported, TrialInfo};
use super::scatter::{current_scatter, found_scatter};
use super::{check, covariance, standard_errors, with_trials, PlanMethod, PlanRequest, MAX_TRIALS, RANDOM_PLANS};
use super::{CAMPAIGNS, CHECK_SEED, PREDICT_DRAWS, PREDICT_SEED, RANDOM_CAMPAIGNS, RANDOM_OUTCOMES};
use crate::error::{Error, Result};
use crate::identify::Measurement;
use crate::model::{Controls, Glider};

/// The standard errors the identification is predicted to report, per fitted coefficient in the
/// order of `req.fit`.
pub(super) struct Prediction {
    /// With the existing trials only (None where they cannot tell).
    pub before: Option<Vec<f64>>,
    /// With the planned trials too, the median and the range 80 % of campaigns report within
    /// (the steady method; the trajectory method's is the information's own).
    pub after: Option<Reported>,
    /// Each of [`RANDOM_PLANS`] random plans of as many trials from the usable settings.
    pub random: Vec<Vec<f64>>,
    /// The plan's own, worked out as the random plans' are (the steady method).
    pub as_random: Option<Vec<f64>>,
}

/// The steady method's prediction for the trials `chosen` (indices into `pool`, itself indices
/// into `assessed`): what it will report before and after ([`expected_errors`]), and the random
/// plans at the coefficients planned with, from each usable candidate's screening draws
/// (simulating them as the plan is would take 20 times as long), as the plan's own.
pub(super) fn steady_prediction(
    req: &PlanRequest,
    assessed: &[Assessed],
    pool: &[usize],
    chosen: &[usize],
    scatter: &[f64; 3],
    found: Option<[f64; 3]>,
    scales: &[f64],
) -> Result<Prediction> {
    let (g, fit, k) = (&req.glider, &req.fit, req.fit.len());
    let existing = existing_trials(req, g, scales, found).ok_or_else(|| no_glide(req, "existing"))?;
    let settings: Vec<Controls> = chosen.iter().map(|&c| assessed[pool[c]].controls).collect();
    let after = expected_errors(req, &settings, scatter, found, scales)?;
    let before = expected_errors(req, &[], scatter, found, scales).ok().map(|r| r.median);
    let draws: Vec<Vec<TrialInfo>> = pool
        .iter()
        .map(|&i| {
            assessed[i]
                .glides
                .iter()
                .filter_map(|gl| TrialInfo::from_glides(g, fit, gl, scales))
                .collect()
        })
        .collect();
    let like_random = |pick: &[usize], n: usize| -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(CHECK_SEED ^ n as u64);
        let outcomes: Vec<Outcome> = (0..RANDOM_OUTCOMES)
            .map(|_| Outcome {
                existing: existing.clone(),
                planned: pick
                    .iter()
                    .filter(|&&c| !draws[c].is_empty())
                    .map(|&c| draws[c][rng.gen_range(0..draws[c].len())].clone())
                    .collect(),
            })
            .collect();
        expected_reported(&outcomes, Some(scatter), RANDOM_CAMPAIGNS, CHECK_SEED)
            .map_or(vec![f64::INFINITY; k], |r| unscaled(r, scales).median)
    };
    let random = random_plans(pool.len(), req.trials)
        .par_iter()
        .enumerate()
        .map(|(n, pick)| like_random(pick, n))
        .collect();
    Ok(Prediction {
        before,
        after: Some(after),
        random,
        as_random: Some(like_random(chosen, usize::MAX)),
    })
}

/// The trajectory method's prediction: the information's own standard errors, `before` (those
/// of `base`, the trials in hand) and for random plans from the `pool`'s information, widened by
/// `widen`.
pub(super) fn trajectory_prediction(
    before: Option<Vec<f64>>,
    base: &DMatrix<f64>,
    pool: &[DMatrix<f64>],
    trials: usize,
    scales: &[f64],
    widen: &[f64],
) -> Prediction {
    let errors = |info: &DMatrix<f64>| covariance(info, scales, widen).map(|c| standard_errors(&c));
    let random = random_plans(pool.len(), trials)
        .iter()
        .map(|pick| errors(&with_trials(base, pool, pick)).unwrap_or(vec![f64::INFINITY; scales.len()]))
        .collect();
    Prediction {
        before,
        after: None,
        random,
        as_random: None,
    }
}

/// The standard errors the steady method is expected to report after the existing trials and
/// one trial at each of `settings` (repeats as often as they appear), planned or not: each
/// distinct setting simulated with [`PREDICT_DRAWS`] draws of its own, its glides' noise
/// scattering beyond their standard errors as much as the currents make it there (at least as
/// much as the existing segments show), the existing trials' as their segments show (`scatter`, a
/// plan's [`crate::artifact::Plan::scatter`], where there are too few of them to tell), and the
/// reported errors simulated over campaigns as [`super::plan`] simulates them. In the order of
/// `req.fit`.
pub fn evaluate(req: &PlanRequest, settings: &[Controls], scatter: &[f64; 3]) -> Result<Reported> {
    check(req)?;
    if req.method != PlanMethod::Steady {
        return Err(Error::input(
            "evaluating a given plan is done for the steady method only",
        ));
    }
    let scales = coefficient_scales(&req.fit, &req.glider.wing.to_array());
    expected_errors(req, settings, scatter, found_scatter(req), &scales)
}

/// [`evaluate`]'s work: [`PREDICT_DRAWS`] sets of coefficients (the first those planned with, the
/// others drawn from their uncertainty, the request's `spread`), and at each the existing trials'
/// information and one simulated trial per entry of `settings` (seeded by the setting, the draw
/// and [`PREDICT_SEED`]), the information of both at those coefficients: what the campaign would give if
/// they were the truth; `found` the scatter the existing segments show ([`found_scatter`]). The
/// reported errors are then simulated over these outcomes.
fn expected_errors(
    req: &PlanRequest,
    settings: &[Controls],
    scatter: &[f64; 3],
    found: Option<[f64; 3]>,
    scales: &[f64],
) -> Result<Reported> {
    let g = &req.glider;
    let (draws, mix) = (PREDICT_DRAWS, PREDICT_SEED);
    let mut rng = ChaCha8Rng::seed_from_u64(mix);
    let gliders: Vec<Glider> = (0..draws.max(1))
        .map(|d| if d == 0 { *g } else { req.simulation.drawn(g, &mut rng) })
        .collect();
    let one = Simulation {
        draws: 1,
        spread: [[0.0; 6]; 6],
        ..req.simulation
    };
    let simulated: Vec<(Outcome, Vec<Assessed>)> = gliders
        .par_iter()
        .enumerate()
        .filter_map(|(d, gd)| {
            // Drawn coefficients with no glide at an existing setting are not what the data allow.
            let existing = existing_trials(req, gd, scales, found)?;
            // A repeated setting's still trial is the same for every repeat: simulated once.
            let mut still: Vec<StillTrial> = Vec::new();
            let mut assessed: Vec<Assessed> = Vec::with_capacity(settings.len());
            for (i, &c) in settings.iter().enumerate() {
                let j = still.iter().position(|t| t.controls() == c).unwrap_or_else(|| {
                    still.push(StillTrial::new(gd, &req.wing, c, &req.tank, req.view.as_ref(), &one));
                    still.len() - 1
                });
                assessed.push(still[j].assess(setting_seed(c, mix.wrapping_add((d * MAX_TRIALS + i) as u64))));
            }
            let planned = assessed
                .iter()
                .map(|a| {
                    a.glides
                        .first()
                        .and_then(|gl| TrialInfo::from_glides(gd, &req.fit, gl, scales))
                        .unwrap_or_default()
                })
                .collect();
            Some((Outcome { existing, planned }, assessed))
        })
        .collect();
    if simulated.is_empty() {
        return Err(no_glide(req, "existing"));
    }
    // A planned trial's noise scatters as much as the currents make it scatter at its own setting
    // (over all its draws; a slow glide's angle more than a fast one's), or as much as the
    // existing segments show where that is more.
    let floor = found.unwrap_or([0.0; 3]);
    let own: Vec<[f64; 3]> = settings
        .iter()
        .map(|&c| {
            let s = current_scatter(simulated.iter().flat_map(|(_, a)| a.iter().filter(|x| x.controls == c)));
            std::array::from_fn(|k| s[k].max(floor[k]))
        })
        .collect();
    let outcomes: Vec<Outcome> = simulated
        .into_iter()
        .map(|(o, _)| Outcome {
            planned: o.planned.into_iter().zip(&own).map(|(t, s)| t.scattering(*s)).collect(),
            ..o
        })
        .collect();
    expected_reported(&outcomes, Some(scatter), CAMPAIGNS, mix)
        .map(|r| unscaled(r, scales))
        .ok_or_else(|| {
            Error::input(format!(
                "wing {}: even with the given trials the coefficients cannot all be determined",
                req.wing
            ))
        })
}

/// The existing trials' measured values, one [`TrialInfo`] per trial (a trial's descent and
/// ascent together, as the jackknife deletes them), in the scaled units, at the coefficients of
/// `g`; None where `g` has no glide at one of them. Their noise is known to scatter as much as the
/// existing segments show (`found`, [`found_scatter`]), not as much as a new trial's may: it has
/// happened.
fn existing_trials(req: &PlanRequest, g: &Glider, scales: &[f64], found: Option<[f64; 3]>) -> Option<Vec<TrialInfo>> {
    let ids: std::collections::BTreeSet<&str> = req.existing.glides.iter().map(Measurement::trial).collect();
    ids.iter()
        .map(|id| {
            let glides: Vec<Measurement> = req
                .existing
                .glides
                .iter()
                .filter(|m| m.trial() == *id)
                .cloned()
                .collect();
            let t = TrialInfo::from_glides(g, &req.fit, &glides, scales)?;
            Some(match found {
                Some(s) => t.scattering(s),
                None => t,
            })
        })
        .collect()
}

/// [`Reported`] in scaled units back in the coefficients' own.
fn unscaled(r: Reported, scales: &[f64]) -> Reported {
    let back = |v: Vec<f64>| v.iter().zip(scales).map(|(x, s)| x * s).collect();
    Reported {
        median: back(r.median),
        low: back(r.low),
        high: back(r.high),
        within: r.within,
        agreeing: r.agreeing,
        inside: r.inside,
        model: back(r.model),
        settled: r.settled,
    }
}

pub(super) fn no_glide(req: &PlanRequest, what: &str) -> Error {
    Error::input(format!(
        "wing {}: the steady solver finds no glide at some {what} setting for the coefficients planned with ({})",
        req.wing, req.model
    ))
}

/// A seed of its own for every setting, whatever list it is in.
fn setting_seed(c: Controls, mix: u64) -> u64 {
    c.m0_kg.to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ c.rp1_m.to_bits().wrapping_mul(0xC2B2_AE3D_27D4_EB4F) ^ mix
}

/// The trials of [`RANDOM_PLANS`] random plans of `trials` trials from a pool of `pool`.
fn random_plans(pool: usize, trials: usize) -> Vec<Vec<usize>> {
    (0..RANDOM_PLANS)
        .map(|seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            (0..trials).map(|_| rng.gen_range(0..pool)).collect()
        })
        .collect()
}
