//! Planning the next trials: `glidelab plan`, and the plan of each wing set in `glidelab run`'s report.
//!
//! Tank time is what a glider lab runs short of, so the trials to run next should be those that
//! shrink the coefficients' uncertainty most. Over a grid of candidate (m0, r_p1) settings:
//! 1. **Feasibility** ([`candidates`]): each candidate's trial is simulated in the given tank
//!    from release, sampled as the tracker and the log would record it, cut to the camera's view,
//!    and segmented by the segment stage, the test `batch` applies: once without currents or
//!    noise, then three times with them, the first at the coefficients planned at and the others
//!    at coefficients drawn from their uncertainty (the identification's covariance). For the
//!    steady method a candidate is usable when the first settles into a steady segment in view
//!    and most of the others do too, and it counts with the fraction that does; for the
//!    trajectory method when the glider is seen for at least 5 s (settled or not).
//! 2. **Information** ([`information`]): the Fisher information of the fitted coefficients each
//!    trial adds, at the current coefficients (identified, or the glider file's): for the steady
//!    method from the steady solver's Jacobian, the standard errors those of the simulated segment
//!    widened by a scatter, the larger of what the steady method estimates from the existing
//!    segments and what the simulated currents add ([`current_scatter`]); for the trajectory method from the simulation's
//!    sensitivities with white noise, its standard errors multiplied by the ratio of the
//!    identified intervals to the Cramer-Rao bound (from the trajectory identification, or 15).
//! 3. **Design** ([`optimal`]): the N trials (repeats allowed) that maximise the D, A or E
//!    criterion of the existing information plus theirs, by a greedy choice and Fedorov exchange.
//!    A candidate's steady information rests on three draws, and the exchange favours the
//!    candidates whose draws were kind (the optimiser's curse: over 10 campaigns the reported
//!    errors of cl0, cl_alpha, cm0 and cm_alpha came out a median 2 times the prediction). So each
//!    chosen setting is simulated again with 12 new draws, its information replaced (or dropped
//!    where fewer than 10 settle), and the exchange run again until it keeps to settings so
//!    checked.
//! 4. **Prediction** ([`reported`], [`evaluate`]): what the steady method will report, simulated
//!    on draws the choice never saw: 48 sets of coefficients (those planned with, and draws from
//!    their uncertainty), at each the planned trials simulated afresh and every trial's
//!    information at those coefficients; then 400 campaigns over these outcomes, each with its
//!    own noise (a planned trial's scattering as much as the currents make it at its own setting,
//!    over all its draws), the scatter estimated again and the delete-one-trial jackknife worked out, as
//!    `identify` bounds its errors with it. The median is the predicted error, the 10th to 90th
//!    percentiles the range one campaign's reported error falls in (tests/plan.rs holds the
//!    range's coverage: one campaign's error scatters by up to a factor 2 about the median,
//!    most of it the jackknife's, which rests on the few trials that carry a slope).
//! 5. **Report**: the settings in the order to run them, the standard error of every coefficient
//!    before and after (and after a random plan of the same size, the median of 20), the predicted
//!    correlations, and in words what the plan fixes ([`words`]; the files by [`output`]).
//!
//! Principal types: [`PlanFiles`] (the command line's inputs) make a [`PlanRequest`] (with [`View`], [`Existing`], [`Criterion`],
//! [`PlanMethod`]); the artifact [`Plan`] out, by [`plan`]; [`write_plan`] writes it and its
//! trials, [`spec_with_plan`] appends them to a synth spec, [`figure::plan_figure`] draws the
//! feasible region.

pub mod candidates;
pub mod figure;
pub mod information;
pub mod inputs;
pub mod optimal;
pub mod output;
pub mod reported;
pub mod words;

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

pub use candidates::View;
pub use inputs::PlanFiles;
pub use optimal::Criterion;
pub use output::{spec_with_plan, write_plan, write_spec_with_plan};

use crate::artifact::{CandidateRow, Feasibility, Plan, PlannedTrial, SePrediction};
use crate::error::{Error, Result};
use crate::identify::{residual_scatter, Measurement};
use crate::model::{solve_steady, Controls, Glider, COEFFICIENT_NAMES};
use crate::synth::records::RecordNoise;
use crate::synth::spec::TankSpec;
use candidates::{assess, trajectory_feasibility, Assessed, Simulation, StillTrial};
use information::{steady_information, trajectory_information};
use reported::{expected_reported, Outcome, Reported, TrialInfo};
use optimal::{coefficient_scales, exchange, scale_information, Design};
use words::plain_words;

/// Which identification the plan serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum PlanMethod {
    /// Steady segments: only trials that settle in view count.
    #[default]
    Steady,
    /// Whole trajectories: every trial seen long enough counts, settled or not.
    Trajectory,
}

/// Interval width over the Cramer-Rao bound assumed for the trajectory method without a
/// trajectory identification to take it from (8 to 23 on the demo, see the README).
pub const DEFAULT_CRB_RATIO: f64 = 15.0;

/// Largest steady angle of attack a candidate may glide at by default (deg): small gliders'
/// wings are identified at a few degrees, and the polars do not hold towards the stall.
pub const DEFAULT_MAX_ALPHA_DEG: f64 = 10.0;

/// Draws of currents and tracker noise each candidate is simulated with.
pub const DRAWS: usize = 3;
/// Draws a chosen setting is simulated with again before the plan's errors are predicted.
pub const CHECK_DRAWS: usize = 12;
/// Of the [`CHECK_DRAWS`], how many must settle for a chosen setting to be kept.
const RELIABLE_DRAWS: usize = 10;
/// Simulated campaigns the steady method's predicted errors are the median of.
const CAMPAIGNS: usize = 400;
/// Simulated campaigns per random plan, and the ways each may turn out.
const RANDOM_CAMPAIGNS: usize = 100;
const RANDOM_OUTCOMES: usize = 12;
/// Rounds of checking the chosen settings and choosing again.
const MAX_CHECK_ROUNDS: usize = 6;
/// Mixed into a candidate's seed for its check, so that its draws are new.
const CHECK_SEED: u64 = 0x5DEE_CE66_D1CE_4E5B;
/// Draws each planned setting is simulated with afresh for the plan's predicted errors: draws
/// the choice never saw, so that the settings it favoured for kind draws are not predicted by them.
pub const PREDICT_DRAWS: usize = 48;
/// Mixed into a setting's seed for the prediction's draws.
const PREDICT_SEED: u64 = 0x2545_F491_4F6C_DD1D;
/// The tank's currents where the spec does not give them (m/s per axis): the demo's.
pub const DEFAULT_FLOW_M_S: f64 = 0.0005;

/// How candidates are simulated by default: the tracker's noise on the demo (1 mm in position,
/// 0.05 deg in pitch, at `fps`), the synthetic logs', currents of `flow_sigma_m_s`, [`DRAWS`]
/// draws, the coefficients taken as known (set `spread` from an identification with
/// [`candidates::spread_of`]).
pub fn default_simulation(fps: f64, flow_sigma_m_s: f64) -> Simulation {
    let noise = RecordNoise { fps, position_sigma_m: 0.001, pitch_sigma_deg: 0.05, log_rate_hz: 10.0, log_depth_sigma_m: 0.003, log_pitch_sigma_deg: 0.3, exact_controls: false };
    Simulation { noise, flow_sigma_m_s, draws: DRAWS, spread: [[0.0; 6]; 6], max_alpha_rad: DEFAULT_MAX_ALPHA_DEG.to_radians() }
}

/// What has been run already.
#[derive(Debug, Clone, Default)]
pub struct Existing {
    /// Its steady glides (segments.csv's steady rows of the wing set).
    pub glides: Vec<Measurement>,
    /// Its trials' settings (descent controls), steady or not.
    pub settings: Vec<Controls>,
}

pub struct PlanRequest {
    /// The glider at the coefficients the plan is computed at.
    pub glider: Glider,
    /// Where those coefficients came from, in words.
    pub model: String,
    pub wing: String,
    pub fit: Vec<usize>,
    pub tank: TankSpec,
    pub view: Option<View>,
    pub m0s: Vec<f64>,
    pub rp1s: Vec<f64>,
    pub trials: usize,
    pub criterion: Criterion,
    pub method: PlanMethod,
    pub existing: Existing,
    /// How candidates are simulated.
    pub simulation: Simulation,
    /// The scatter to widen the standard errors with (the steady identification's
    /// `extra_scatter`); None: estimated from the existing segments' residuals.
    pub scatter: Option<[f64; 3]>,
    /// Trajectory method: interval width over the Cramer-Rao bound per fitted coefficient.
    pub crb_ratio: Option<Vec<f64>>,
    /// The standard errors the identification planned at reports, per fitted coefficient (None
    /// where it did not fit one, or the plan is made at the glider file's coefficients).
    pub se_identified: Vec<Option<f64>>,
}

/// The most trials one plan may hold.
pub const MAX_TRIALS: usize = 1000;
/// Random plans the plan is compared with.
pub const RANDOM_PLANS: u64 = 20;

fn check(req: &PlanRequest) -> Result<()> {
    let t = &req.tank;
    if !(t.length_m > 0.0 && t.depth_m > 0.0) {
        return Err(Error::input(format!("the tank must have a positive length and depth (got {} m by {} m)", t.length_m, t.depth_m)));
    }
    if !(t.release_x_m > 0.0 && t.release_x_m < t.length_m) {
        return Err(Error::input(format!("the release point x = {} m is not inside the {} m tank", t.release_x_m, t.length_m)));
    }
    if !(t.programmed_depth_m > 0.0 && t.programmed_depth_m < t.depth_m) {
        return Err(Error::input(format!("the programmed turn depth {} m must lie between the surface and the {} m floor", t.programmed_depth_m, t.depth_m)));
    }
    if req.trials == 0 || req.trials > MAX_TRIALS {
        return Err(Error::input(format!("--trials {}: plan between 1 and {MAX_TRIALS} trials", req.trials)));
    }
    if req.m0s.iter().any(|m| *m <= 0.0) {
        return Err(Error::input("--m0: a descent needs positive net buoyancy (m0 > 0); the ascent reverses it"));
    }
    if req.fit.is_empty() {
        return Err(Error::input("--fit: name at least one coefficient"));
    }
    Ok(())
}

/// A seed per candidate, so that a plan is the same every time.
fn candidate_seed(i: usize) -> u64 {
    0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1)
}

/// The covariance of an information matrix, with the trajectory method's widening; None where
/// it is singular (relative to the coefficients' scales).
fn covariance(info: &DMatrix<f64>, scales: &[f64], widen: &[f64]) -> Option<DMatrix<f64>> {
    let inv = reported::inverse(&scale_information(info, scales))?;
    Some(DMatrix::from_fn(info.nrows(), info.ncols(), |a, b| inv[(a, b)] * scales[a] * scales[b] * widen[a] * widen[b]))
}

fn standard_errors(cov: &DMatrix<f64>) -> Vec<f64> {
    (0..cov.nrows()).map(|k| cov[(k, k)].sqrt()).collect()
}

/// Per channel (speed m/s, glide angle deg, pitch deg), the scatter the currents and the noise
/// add to the candidates' steady glides beyond their segments' standard errors: the first draw's
/// glides against the same trial's without currents or noise over the same windows (what is
/// left once the approach is taken off, as `identify` takes it off), by moments (mean squared
/// difference less mean squared standard error), pooled over the candidates.
pub fn current_scatter<'a>(candidates: impl Iterator<Item = &'a Assessed>) -> [f64; 3] {
    let mut sums = [(0.0, 0.0, 0usize); 3];
    for a in candidates {
        // The first draw only: the others have other coefficients than the ideal trial.
        for m in a.glides.iter().take(1).flatten() {
            let Some(ideal) = a.still_water.iter().find(|i| i.id == m.id) else { continue };
            let pairs = [
                Some((m.speed_m_s - ideal.speed_m_s, m.speed_se_m_s)),
                Some((m.glide_angle_deg - ideal.glide_angle_deg, m.glide_angle_se_deg)),
                m.pitch.zip(ideal.pitch).map(|((v, se), (vi, _))| (v - vi, se)),
            ];
            for (acc, p) in sums.iter_mut().zip(pairs) {
                if let Some((r, se)) = p {
                    acc.0 += r * r;
                    acc.1 += se * se;
                    acc.2 += 1;
                }
            }
        }
    }
    sums.map(|(r2, se2, n)| if n == 0 { 0.0 } else { ((r2 - se2) / n as f64).max(0.0).sqrt() })
}

/// The scatter (speed m/s, glide angle deg, pitch deg) a new steady glide carries beyond its
/// segment's standard errors: per channel the larger of what the existing segments show (the
/// request's, or their residuals': `found`, [`found_scatter`]) and what the simulated currents add
/// to `simulated`; and where it came from, in words.
fn glide_scatter<'a>(req: &PlanRequest, found: Option<[f64; 3]>, simulated: impl Iterator<Item = &'a Assessed>) -> ([f64; 3], String) {
    let simulated = current_scatter(simulated);
    let (found, found_note) = match found {
        Some(s) if req.scatter.is_some() => (s, "the steady identification's estimate from the existing segments"),
        Some(s) => (s, "the estimate from the existing segments' residuals"),
        None => ([0.0; 3], "too few existing segments to estimate it from"),
    };
    let scatter: [f64; 3] = std::array::from_fn(|c| found[c].max(simulated[c]));
    let note = format!(
        "the larger per channel of {found_note} ({:.2} mm/s, {:.3} deg, {:.3} deg) and of what the simulated currents add ({:.2} mm/s, {:.3} deg, {:.3} deg)",
        1e3 * found[0],
        found[1],
        found[2],
        1e3 * simulated[0],
        simulated[1],
        simulated[2]
    );
    (scatter, note)
}

/// The scatter the existing segments show: the steady identification's (the request's), or
/// estimated from their residuals; None with too few of them.
fn found_scatter(req: &PlanRequest) -> Option<[f64; 3]> {
    match (req.scatter, req.existing.glides.len()) {
        (Some(s), _) => Some(s),
        (None, n) if n > req.fit.len() => Some(residual_scatter(&req.glider, &req.fit, &req.existing.glides)),
        _ => None,
    }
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
            let glides: Vec<Measurement> = req.existing.glides.iter().filter(|m| m.trial() == *id).cloned().collect();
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
    Reported { median: back(r.median), low: back(r.low), high: back(r.high), model: back(r.model), settled: r.settled }
}

/// Plans the next `req.trials` trials.
pub fn plan(req: &PlanRequest) -> Result<Plan> {
    check(req)?;
    let g = &req.glider;
    let fit = &req.fit;
    let k = fit.len();
    let values = g.wing.to_array();
    let grid: Vec<Controls> = req.m0s.iter().flat_map(|&m0| req.rp1s.iter().map(move |&rp1| Controls { m0_kg: m0, rp1_m: rp1 })).collect();
    let mut assessed: Vec<Assessed> =
        grid.par_iter().enumerate().map(|(i, &c)| assess(g, &req.wing, c, &req.tank, req.view.as_ref(), &req.simulation, candidate_seed(i))).collect();
    if req.method == PlanMethod::Trajectory {
        for a in &mut assessed {
            a.feasibility = trajectory_feasibility(a, req.simulation.noise.fps);
        }
    }
    let ranges = format!(
        "m0 {:.1} to {:.1} g, r_p1 {:.2} to {:.2} mm",
        1e3 * req.m0s.iter().cloned().fold(f64::INFINITY, f64::min),
        1e3 * req.m0s.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        1e3 * req.rp1s.iter().cloned().fold(f64::INFINITY, f64::min),
        1e3 * req.rp1s.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    );
    let count = |f: Feasibility| assessed.iter().filter(|a| a.feasibility == f).count();
    if count(Feasibility::NoGlide) == assessed.len() {
        return Err(Error::input(format!(
            "wing {}: no setting of the grid ({ranges}) has a stable steady glide in the model: widen or move the ranges (`glidelab scan` shows where glides exist)",
            req.wing
        )));
    }
    let usable: Vec<usize> = (0..assessed.len()).filter(|&i| assessed[i].feasibility == Feasibility::Usable).collect();
    if usable.is_empty() {
        let why: Vec<String> = Feasibility::ALL[1..].iter().filter(|f| count(**f) > 0).map(|f| format!("{} {}", count(*f), f.describe())).collect();
        return Err(Error::input(format!(
            "wing {}: no setting of the grid ({ranges}) gives a usable {} trial in this tank ({} m long, {} m deep, turn at {} m): of {} settings, {}",
            req.wing,
            if req.method == PlanMethod::Steady { "steady" } else { "trajectory" },
            req.tank.length_m,
            req.tank.depth_m,
            req.tank.programmed_depth_m,
            assessed.len(),
            why.join(", ")
        )));
    }

    // The noise a new steady glide carries beyond its segment's standard errors: the larger of
    // what the existing segments show and what the simulated currents give.
    let found = found_scatter(req);
    let (scatter, noise_note) = glide_scatter(req, found, usable.iter().map(|&i| &assessed[i]));
    let noise = match req.method {
        PlanMethod::Steady => format!(
            "each new steady glide: the standard errors of its segment in {} simulated trials ({CHECK_DRAWS} more for each chosen setting; currents {:.1} mm/s, tracker noise {:.1} mm and {:.2} deg at {} frames/s; a setting is usable when most settle, and counts with the fraction that does) widened by a scatter of {:.2} mm/s in speed, {:.3} deg in glide angle and {:.3} deg in pitch, {noise_note}",
            req.simulation.draws,
            1e3 * req.simulation.flow_sigma_m_s,
            1e3 * req.simulation.noise.position_sigma_m,
            req.simulation.noise.pitch_sigma_deg,
            req.simulation.noise.fps,
            1e3 * scatter[0],
            scatter[1],
            scatter[2]
        ),
        PlanMethod::Trajectory => format!(
            "white noise of {:.1} mm in position and {:.2} deg in pitch every {} s of the glide in view, the standard errors widened by the identified intervals' ratio to the Cramer-Rao bound ({})",
            1e3 * req.simulation.noise.position_sigma_m,
            req.simulation.noise.pitch_sigma_deg,
            information::TRAJECTORY_SAMPLE_S,
            match &req.crb_ratio {
                Some(r) => format!("{} from the trajectory identification", r.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(", ")),
                None => format!("{DEFAULT_CRB_RATIO}, the default"),
            }
        ),
    };
    let widen: Vec<f64> = match req.method {
        PlanMethod::Steady => vec![1.0; k],
        PlanMethod::Trajectory => req.crb_ratio.clone().filter(|r| r.len() == k).unwrap_or(vec![DEFAULT_CRB_RATIO; k]),
    };

    // Information in hand, and per usable candidate.
    // Per draw, the information of one trial at a candidate (none where that draw did not settle).
    let draws_of = |a: &Assessed| -> Option<Vec<DMatrix<f64>>> {
        match req.method {
            PlanMethod::Steady => a.glides.iter().map(|gl| steady_information(g, fit, gl, &scatter)).collect(),
            PlanMethod::Trajectory => Some(vec![trajectory_information(g, fit, a.controls, &req.tank, &a.seen_times, &req.simulation.noise)]),
        }
    };
    // The expected information: the mean over the draws.
    let mean = |m: &[DMatrix<f64>]| m.iter().fold(DMatrix::zeros(k, k), |s, x| s + x) / m.len().max(1) as f64;
    let info_of = |a: &Assessed| draws_of(a).map(|m| mean(&m));
    let base = match req.method {
        PlanMethod::Steady => steady_information(g, fit, &req.existing.glides, &scatter).ok_or_else(|| {
            Error::input(format!("wing {}: the steady solver finds no glide at some existing setting for the coefficients planned with ({})", req.wing, req.model))
        })?,
        PlanMethod::Trajectory => req
            .existing
            .settings
            .par_iter()
            .enumerate()
            .map(|(i, &c)| {
                let a = assess(g, &req.wing, c, &req.tank, req.view.as_ref(), &req.simulation, candidate_seed(usize::MAX / 2 + i));
                trajectory_information(g, fit, c, &req.tank, &a.seen_times, &req.simulation.noise)
            })
            .reduce(|| DMatrix::zeros(k, k), |a, b| a + b),
    };
    let infos: Vec<Option<DMatrix<f64>>> = usable.par_iter().map(|&i| info_of(&assessed[i])).collect();
    let (pool, screened): (Vec<usize>, Vec<DMatrix<f64>>) = usable.iter().zip(infos).filter_map(|(&i, m)| Some((i, m?))).unzip();
    let scales = coefficient_scales(fit, &values);
    // The steady method's information of a candidate rests on a few simulated draws, and the
    // exchange picks the candidates whose draws happened to be kind (the optimiser's curse: the
    // plan's errors came out twice too optimistic). Every chosen setting is therefore simulated
    // again with fresh, more numerous draws, its information replaced by that, and the exchange
    // run again until it chooses only settings so checked. (The predicted errors are simulated
    // on draws of their own, `expected_errors`.)
    let mut infos = screened.clone();
    let mut checked = std::collections::HashSet::new();
    let mut chosen;
    let mut rounds = 0;
    loop {
        let design = Design::new(req.criterion, scale_information(&base, &scales), infos.iter().map(|m| scale_information(m, &scales)).collect());
        chosen = exchange(&design, req.trials);
        let mut todo: Vec<usize> = chosen.iter().copied().filter(|&c| req.method == PlanMethod::Steady && !checked.contains(&c)).collect();
        todo.sort_unstable();
        todo.dedup();
        if todo.is_empty() {
            break;
        }
        let check = Simulation { draws: CHECK_DRAWS, ..req.simulation };
        let again: Vec<Vec<DMatrix<f64>>> = todo
            .par_iter()
            .map(|&c| draws_of(&assess(g, &req.wing, assessed[pool[c]].controls, &req.tank, req.view.as_ref(), &check, candidate_seed(pool[c]) ^ CHECK_SEED)).unwrap_or_default())
            .collect();
        for (&c, m) in todo.iter().zip(again) {
            // A setting that does not settle reliably is left out: a trial there is tank time
            // that may give nothing, and it makes the campaign's outcome a gamble.
            let settled = m.iter().filter(|i| i.trace() > 0.0).count();
            infos[c] = if settled < RELIABLE_DRAWS { DMatrix::zeros(k, k) } else { mean(&m) };
            checked.insert(c);
        }
        rounds += 1;
        // The last round's choice keeps its settings, now all checked.
        if rounds == MAX_CHECK_ROUNDS {
            break;
        }
    }

    // The information in hand plus that of the trials `idx` of a pool.
    let with = |pool: &[DMatrix<f64>], idx: &[usize]| -> DMatrix<f64> { idx.iter().fold(base.clone(), |m, &c| m + &pool[c]) };
    let sum = |idx: &[usize]| with(&infos, idx);
    let cov_before = covariance(&base, &scales, &widen);
    let cov_after = covariance(&sum(&chosen), &scales, &widen)
        .ok_or_else(|| Error::input(format!("wing {}: even with the planned trials the coefficients {ranges} cannot all be determined: fit fewer (--fit)", req.wing)))?;
    let se_expected = standard_errors(&cov_after);
    // What the steady method will report: the larger of the model's error and its jackknife's,
    // over simulated campaigns in which each planned trial turns out as one of its draws
    // (settled or not), drawn afresh for the prediction so that the settings the exchange
    // favoured for kind draws are not predicted by those draws.
    let (se_before, after, random, like_plan) = match req.method {
        PlanMethod::Steady => {
            let existing = existing_trials(req, g, &scales, found).ok_or_else(|| no_glide(req, "existing"))?;
            let settings: Vec<Controls> = chosen.iter().map(|&c| assessed[pool[c]].controls).collect();
            let after = expected_errors(req, &settings, &scatter, found, &scales)?;
            let before = expected_errors(req, &[], &scatter, found, &scales).ok().map(|r| r.median);
            // Random plans at the coefficients planned with, from each usable candidate's
            // screening draws (simulating them as the plan is would take 20 times as long).
            let draws: Vec<Vec<TrialInfo>> =
                pool.iter().map(|&i| assessed[i].glides.iter().filter_map(|gl| TrialInfo::from_glides(g, fit, gl, &scales)).collect()).collect();
            let like_random = |pick: &[usize], n: usize| -> Vec<f64> {
                let mut rng = ChaCha8Rng::seed_from_u64(CHECK_SEED ^ n as u64);
                let outcomes: Vec<Outcome> = (0..RANDOM_OUTCOMES)
                    .map(|_| Outcome {
                        existing: existing.clone(),
                        planned: pick.iter().filter(|&&c| !draws[c].is_empty()).map(|&c| draws[c][rng.gen_range(0..draws[c].len())].clone()).collect(),
                    })
                    .collect();
                expected_reported(&outcomes, Some(&scatter), RANDOM_CAMPAIGNS, CHECK_SEED).map_or(vec![f64::INFINITY; k], |r| unscaled(r, &scales).median)
            };
            let random: Vec<Vec<f64>> = random_plans(screened.len(), req.trials).par_iter().enumerate().map(|(n, pick)| like_random(pick, n)).collect();
            (before, Some(after), random, Some(like_random(&chosen, usize::MAX)))
        }
        PlanMethod::Trajectory => {
            let random = random_plans(screened.len(), req.trials)
                .iter()
                .map(|pick| covariance(&with(&screened, pick), &scales, &widen).map_or(vec![f64::INFINITY; k], |c| standard_errors(&c)))
                .collect();
            (cov_before.as_ref().map(standard_errors), None, random, None)
        }
    };
    let se_after = after.as_ref().map_or(se_expected.clone(), |r| r.median.clone());
    let mut random: Vec<Vec<f64>> = (0..k).map(|j| random.iter().map(|r| r[j]).collect()).collect();
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        0.5 * (v[(v.len() - 1) / 2] + v[v.len() / 2])
    };
    let coefficients: Vec<SePrediction> = fit
        .iter()
        .enumerate()
        .map(|(j, &i)| SePrediction {
            name: COEFFICIENT_NAMES[i].into(),
            value: values[i],
            se_identified: req.se_identified.get(j).copied().flatten(),
            se_before: se_before.as_ref().map(|s| s[j]),
            se_after: se_after[j],
            se_after_low: after.as_ref().map(|r| r.low[j]),
            se_after_high: after.as_ref().map(|r| r.high[j]),
            se_random_median: median(&mut random[j]),
            se_after_as_random: like_plan.as_ref().map(|v| v[j]),
        })
        .collect();
    let corr = |c: &DMatrix<f64>| DMatrix::from_fn(k, k, |a, b| c[(a, b)] / (c[(a, a)] * c[(b, b)]).sqrt());
    let corr_after = corr(&cov_after);
    let notes = plain_words(&coefficients, fit, cov_before.as_ref().map(corr).as_ref(), &corr_after);

    let trials: Vec<PlannedTrial> = chosen
        .iter()
        .enumerate()
        .map(|(n, &c)| {
            let a = &assessed[pool[c]];
            let s = solve_steady(g, a.controls).preferred().copied();
            let so_far = covariance(&sum(&chosen[..=n]), &scales, &widen).map(|c| standard_errors(&c));
            let se_over_final = so_far.map(|now| (now.iter().zip(&se_expected).map(|(a, b)| (a / b).ln()).sum::<f64>() / k as f64).exp());
            PlannedTrial {
                trial: n + 1,
                wing: req.wing.clone(),
                m0_kg: a.controls.m0_kg,
                rp1_m: a.controls.rp1_m,
                speed_m_s: s.map_or(f64::NAN, |s| s.speed_m_s),
                glide_angle_deg: s.map_or(f64::NAN, |s| s.glide_angle_rad.to_degrees()),
                pitch_deg: s.map_or(f64::NAN, |s| s.pitch_rad.to_degrees()),
                steady_from_m: a.steady_depth.map(|d| d.0),
                steady_to_m: a.steady_depth.map(|d| d.1),
                se_over_final,
            }
        })
        .collect();
    let mut existing_settings: Vec<(f64, f64)> = req.existing.settings.iter().map(|c| (c.m0_kg, c.rp1_m)).collect();
    existing_settings.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    existing_settings.dedup();
    Ok(Plan {
        wing: req.wing.clone(),
        method: match req.method {
            PlanMethod::Steady => "steady",
            PlanMethod::Trajectory => "trajectory",
        }
        .into(),
        criterion: req.criterion.name().into(),
        model: req.model.clone(),
        tank_length_m: req.tank.length_m,
        tank_depth_m: req.tank.depth_m,
        release_x_m: req.tank.release_x_m,
        programmed_depth_m: req.tank.programmed_depth_m,
        view: req.view.map(View::to_array),
        existing: match req.method {
            PlanMethod::Steady => req.existing.glides.len(),
            PlanMethod::Trajectory => req.existing.settings.len(),
        },
        existing_settings,
        noise,
        scatter: if req.method == PlanMethod::Steady { scatter } else { [0.0; 3] },
        trials,
        coefficients,
        correlation_after: (0..k).map(|a| (0..k).map(|b| corr_after[(a, b)]).collect()).collect(),
        notes,
        candidates: assessed
            .iter()
            .map(|a| CandidateRow { m0_kg: a.controls.m0_kg, rp1_m: a.controls.rp1_m, feasibility: a.feasibility, settle_fraction: a.settle_fraction() })
            .collect(),
    })
}

/// The standard errors the steady method is expected to report after the existing trials and
/// one trial at each of `settings` (repeats as often as they appear), planned or not: each
/// distinct setting simulated with [`PREDICT_DRAWS`] draws of its own, its glides' noise
/// scattering beyond their standard errors as much as the currents make it there (at least as
/// much as the existing segments show), the existing trials' as their segments show (`scatter`, a
/// plan's [`Plan::scatter`], where there are too few of them to tell), and the reported errors
/// simulated over campaigns as [`plan`] simulates them. In the order of `req.fit`.
pub fn evaluate(req: &PlanRequest, settings: &[Controls], scatter: &[f64; 3]) -> Result<Reported> {
    check(req)?;
    if req.method != PlanMethod::Steady {
        return Err(Error::input("evaluating a given plan is done for the steady method only"));
    }
    let scales = coefficient_scales(&req.fit, &req.glider.wing.to_array());
    expected_errors(req, settings, scatter, found_scatter(req), &scales)
}

fn no_glide(req: &PlanRequest, what: &str) -> Error {
    Error::input(format!("wing {}: the steady solver finds no glide at some {what} setting for the coefficients planned with ({})", req.wing, req.model))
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

/// [`evaluate`]'s work: [`PREDICT_DRAWS`] sets of coefficients (the first those planned with, the
/// others drawn from their uncertainty, the request's `spread`), and at each the existing trials'
/// information and one simulated trial per entry of `settings` (seeded by the setting, the draw
/// and [`PREDICT_SEED`]), the information of both at those coefficients: what the campaign would give if
/// they were the truth; `found` the scatter the existing segments show ([`found_scatter`]). The
/// reported errors are then simulated over these outcomes.
fn expected_errors(req: &PlanRequest, settings: &[Controls], scatter: &[f64; 3], found: Option<[f64; 3]>, scales: &[f64]) -> Result<Reported> {
    let g = &req.glider;
    let (draws, mix) = (PREDICT_DRAWS, PREDICT_SEED);
    let mut rng = ChaCha8Rng::seed_from_u64(mix);
    let gliders: Vec<Glider> = (0..draws.max(1)).map(|d| if d == 0 { *g } else { req.simulation.drawn(g, &mut rng) }).collect();
    let one = Simulation { draws: 1, spread: [[0.0; 6]; 6], ..req.simulation };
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
            let planned = assessed.iter().map(|a| a.glides.first().and_then(|gl| TrialInfo::from_glides(gd, &req.fit, gl, scales)).unwrap_or_default()).collect();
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
        .map(|(o, _)| Outcome { planned: o.planned.into_iter().zip(&own).map(|(t, s)| t.scattering(*s)).collect(), ..o })
        .collect();
    expected_reported(&outcomes, Some(scatter), CAMPAIGNS, mix)
        .map(|r| unscaled(r, scales))
        .ok_or_else(|| Error::input(format!("wing {}: even with the given trials the coefficients cannot all be determined", req.wing)))
}
