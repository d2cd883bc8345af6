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
//! 2. **Information** (`information`): the Fisher information of the fitted coefficients each
//!    trial adds, at the current coefficients (identified, or the glider file's): for the steady
//!    method from the steady solver's Jacobian, the standard errors those of the simulated segment
//!    widened by a scatter, the larger of what the steady method estimates from the existing
//!    segments and what the simulated currents add ([`scatter`]); for the trajectory method from the simulation's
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
//! 4. **Prediction** ([`predict`], over the campaigns of [`reported`]; [`evaluate`] for any given
//!    plan): what the steady method will report, simulated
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
//!    correlations, and in words what the plan fixes (`words`; the files by `output`).
//!
//! Principal types: [`PlanFiles`] (the command line's inputs) make a [`PlanRequest`] (with [`View`],
//! [`Existing`], [`Criterion`],
//! [`PlanMethod`]); the artifact [`Plan`] out, by [`plan`], one function per step; [`write_plan`] writes it and its
//! trials, [`spec_with_plan`] appends them to a synth spec, [`figure::plan_figure`] draws the
//! feasible region.

pub mod candidates;
pub mod figure;
pub(crate) mod information;
pub mod inputs;
pub mod optimal;
pub(crate) mod output;
pub mod predict;
pub mod reported;
pub mod scatter;
pub(crate) mod words;

use nalgebra::DMatrix;
use rayon::prelude::*;

pub use candidates::View;
pub use inputs::PlanFiles;
pub use optimal::Criterion;
pub use output::{spec_with_plan, write_plan, write_plan_files, write_spec_with_plan};
pub use predict::evaluate;
pub use scatter::current_scatter;

use crate::artifact::{CandidateRow, Feasibility, Plan, PlannedTrial, SePrediction};
use crate::error::{Error, Result};
use crate::identify::Measurement;
use crate::model::{solve_steady, Controls, Glider, COEFFICIENT_NAMES};
use crate::stats::{correlations, median, standard_errors};
use crate::synth::records::RecordNoise;
use crate::synth::spec::TankSpec;
use crate::units::trimmed;
use candidates::{assess, trajectory_feasibility, Assessed, Simulation};
use information::{steady_information, trajectory_information};
use optimal::{coefficient_scales, exchange, scale_information, Design};
use scatter::{found_scatter, glide_scatter};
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
/// trajectory identification to take it from (the demo's two wing sets give 7.8 to 23.0 over the
/// six coefficients: docs/validation.md).
pub(crate) const DEFAULT_CRB_RATIO: f64 = 15.0;

/// Largest steady angle of attack a candidate may glide at by default (deg): small gliders'
/// wings are identified at a few degrees, and the polars do not hold towards the stall.
pub(crate) const DEFAULT_MAX_ALPHA_DEG: f64 = 10.0;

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
pub(crate) const DEFAULT_FLOW_M_S: f64 = 0.0005;

/// How candidates are simulated by default: the tracker's noise on the demo (1 mm in position,
/// 0.05 deg in pitch, at `fps`), the synthetic logs', the water `flow`, [`DRAWS`]
/// draws, the coefficients taken as known (set `spread` from an identification with
/// [`candidates::spread_of`]).
pub fn default_simulation(fps: f64, flow: crate::synth::trial::Flow) -> Simulation {
    Simulation {
        noise: RecordNoise::tracker_like(fps),
        flow,
        draws: DRAWS,
        spread: [[0.0; 6]; 6],
        max_alpha_rad: DEFAULT_MAX_ALPHA_DEG.to_radians(),
    }
}

/// What has been run already.
#[derive(Debug, Clone, Default)]
pub struct Existing {
    /// Its steady glides (segments.csv's steady rows of the wing set).
    pub glides: Vec<Measurement>,
    /// Its trials' settings (descent controls), steady or not.
    pub settings: Vec<Controls>,
}

/// What to plan: the glider at the coefficients planned at, the tank and camera view, the
/// candidate grid, how many trials by which criterion and method, and the trials already run.
#[derive(Clone)]
pub struct PlanRequest {
    /// The glider at the coefficients the plan is computed at.
    pub glider: Glider,
    /// Where those coefficients came from, in words.
    pub model: String,
    /// The wing set.
    pub wing: String,
    /// Indices into [`crate::model::COEFFICIENT_NAMES`] of the coefficients planned for.
    pub fit: Vec<usize>,
    /// The tank.
    pub tank: TankSpec,
    /// The camera's view of the glide plane (None: the whole tank).
    pub view: Option<View>,
    /// Candidate net buoyancies (kg).
    pub m0s: Vec<f64>,
    /// Candidate movable-mass positions (m).
    pub rp1s: Vec<f64>,
    /// Trials to plan.
    pub trials: usize,
    /// The design criterion.
    pub criterion: Criterion,
    /// The identification the trials serve.
    pub method: PlanMethod,
    /// The trials already run.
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
pub(crate) const MAX_TRIALS: usize = 1000;
/// Random plans the plan is compared with.
pub const RANDOM_PLANS: u64 = 20;

fn check(req: &PlanRequest) -> Result<()> {
    let t = &req.tank;
    if !(t.length_m > 0.0 && t.depth_m > 0.0) {
        return Err(Error::input(format!(
            "the tank must have a positive length and depth (got {} m by {} m)",
            t.length_m, t.depth_m
        )));
    }
    if !(t.release_x_m > 0.0 && t.release_x_m < t.length_m) {
        return Err(Error::input(format!(
            "the release point x = {} m is not inside the {} m tank",
            t.release_x_m, t.length_m
        )));
    }
    if !(t.programmed_depth_m > 0.0 && t.programmed_depth_m < t.depth_m) {
        return Err(Error::input(format!(
            "the programmed turn depth {} m must lie between the surface and the {} m floor",
            t.programmed_depth_m, t.depth_m
        )));
    }
    if req.trials == 0 || req.trials > MAX_TRIALS {
        return Err(Error::parameter(
            "trials",
            format!("{}: plan between 1 and {MAX_TRIALS} trials", req.trials),
        ));
    }
    if req.m0s.iter().any(|m| *m <= 0.0) {
        return Err(Error::parameter(
            "m0",
            "a descent needs positive net buoyancy (m0 > 0); the ascent reverses it",
        ));
    }
    if req.fit.is_empty() {
        return Err(Error::parameter("fit", "name at least one coefficient"));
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
    Some(DMatrix::from_fn(info.nrows(), info.ncols(), |a, b| {
        inv[(a, b)] * scales[a] * scales[b] * widen[a] * widen[b]
    }))
}

/// The correlation matrix of a covariance.
fn correlation(c: &DMatrix<f64>) -> DMatrix<f64> {
    correlations(c, &standard_errors(c))
}

/// The information in hand `base` plus that of the trials `idx` of a `pool`.
fn with_trials(base: &DMatrix<f64>, pool: &[DMatrix<f64>], idx: &[usize]) -> DMatrix<f64> {
    idx.iter().fold(base.clone(), |m, &c| m + &pool[c])
}

/// The mean of a candidate's per-draw information: what one trial there is expected to give.
fn mean_information(m: &[DMatrix<f64>], k: usize) -> DMatrix<f64> {
    m.iter().fold(DMatrix::zeros(k, k), |s, x| s + x) / m.len().max(1) as f64
}

/// The candidate grid, every setting simulated in the tank ([`assess`]).
struct Screened {
    /// Every candidate, m0 by m0 as the grid's ranges give them.
    assessed: Vec<Assessed>,
    /// The usable ones, as indices into `assessed`.
    usable: Vec<usize>,
}

/// The grid's ranges in words, for messages.
fn grid_ranges(req: &PlanRequest) -> String {
    let lo = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = |v: &[f64]| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    // In g and mm, to a ten-thousandth: a milligram range reads as such, not as "0.0 to 0.0 g".
    let milli = |x: f64| (x * 1e7).round() / 1e4;
    format!(
        "m0 {} to {} g, r_p1 {} to {} mm",
        milli(lo(&req.m0s)),
        milli(hi(&req.m0s)),
        milli(lo(&req.rp1s)),
        milli(hi(&req.rp1s))
    )
}

/// Step 1: every candidate simulated in the tank and classified; an error that says why where
/// none is usable.
fn screen(req: &PlanRequest) -> Result<Screened> {
    let grid: Vec<Controls> = req
        .m0s
        .iter()
        .flat_map(|&m0| req.rp1s.iter().map(move |&rp1| Controls { m0_kg: m0, rp1_m: rp1 }))
        .collect();
    let mut assessed: Vec<Assessed> = grid
        .par_iter()
        .enumerate()
        .map(|(i, &c)| {
            assess(
                &req.glider,
                &req.wing,
                c,
                &req.tank,
                req.view.as_ref(),
                &req.simulation,
                candidate_seed(i),
            )
        })
        .collect();
    if req.method == PlanMethod::Trajectory {
        for a in &mut assessed {
            a.feasibility = trajectory_feasibility(a, req.simulation.noise.fps);
        }
    }
    let count = |f: Feasibility| assessed.iter().filter(|a| a.feasibility == f).count();
    if count(Feasibility::NoGlide) == assessed.len() {
        return Err(Error::input(format!(
            "wing {}: no setting of the grid ({}) has a stable steady glide in the model: widen or move the ranges \
                (`glidelab scan` shows where glides exist)",
            req.wing,
            grid_ranges(req)
        )));
    }
    let usable: Vec<usize> = (0..assessed.len())
        .filter(|&i| assessed[i].feasibility == Feasibility::Usable)
        .collect();
    if usable.is_empty() {
        let why = Feasibility::not_usable(assessed.iter().map(|a| a.feasibility));
        return Err(Error::input(format!(
            "wing {}: no setting of the grid ({}) gives a usable {} trial in this tank ({} m long, {} m deep, turn at \
                {} m): of {} settings, {}",
            req.wing,
            grid_ranges(req),
            if req.method == PlanMethod::Steady {
                "steady"
            } else {
                "trajectory"
            },
            trimmed(req.tank.length_m),
            trimmed(req.tank.depth_m),
            trimmed(req.tank.programmed_depth_m),
            assessed.len(),
            why.join(", ")
        )));
    }
    Ok(Screened { assessed, usable })
}

/// The noise the plan assumes for a new trial, in words ([`Plan::noise`]); `scatter` and
/// `scatter_note` from [`scatter::glide_scatter`].
fn noise_description(req: &PlanRequest, scatter: &[f64; 3], scatter_note: &str) -> String {
    match req.method {
        PlanMethod::Steady => format!(
            "each new steady glide: the standard errors of its segment in {} simulated trials ({CHECK_DRAWS} more for \
             each chosen setting; currents {:.1} mm/s, tracker noise {:.1} mm and {:.2} deg at {} frames/s; \
             a setting is usable when most settle, and counts with the fraction that does) widened by a scatter \
             of {:.2} mm/s in speed, {:.3} deg in glide angle and {:.3} deg in pitch, {scatter_note}",
            req.simulation.draws,
            1e3 * req.simulation.flow.sigma_m_s,
            1e3 * req.simulation.noise.position_sigma_m,
            req.simulation.noise.pitch_sigma_deg,
            req.simulation.noise.fps,
            1e3 * scatter[0],
            scatter[1],
            scatter[2]
        ),
        PlanMethod::Trajectory => format!(
            "white noise of {:.1} mm in position and {:.2} deg in pitch every {} s of the glide in view, the standard \
                errors widened by the identified intervals' ratio to the Cramer-Rao bound ({})",
            1e3 * req.simulation.noise.position_sigma_m,
            req.simulation.noise.pitch_sigma_deg,
            information::TRAJECTORY_SAMPLE_S,
            match &req.crb_ratio {
                Some(r) => {
                    let ratios: Vec<String> = r.iter().map(|x| format!("{x:.1}")).collect();
                    format!("{} from the trajectory identification", ratios.join(", "))
                }
                None => format!("{DEFAULT_CRB_RATIO}, the default"),
            }
        ),
    }
}

/// Per fitted coefficient, what its standard error from the information is multiplied by: one
/// for the steady method, the intervals' ratio to the Cramer-Rao bound for the trajectory method.
fn widening(req: &PlanRequest) -> Vec<f64> {
    let k = req.fit.len();
    match req.method {
        PlanMethod::Steady => vec![1.0; k],
        PlanMethod::Trajectory => req
            .crb_ratio
            .clone()
            .filter(|r| r.len() == k)
            .unwrap_or(vec![DEFAULT_CRB_RATIO; k]),
    }
}

/// Step 2: the Fisher information of trials as the request's method works it out, at the
/// coefficients planned with: the steady method's from each simulated glide's Jacobian, its
/// standard errors widened by `scatter`; the trajectory method's from the simulation's
/// sensitivities.
struct Information<'a> {
    req: &'a PlanRequest,
    scatter: [f64; 3],
}

impl Information<'_> {
    /// One trial's information at a candidate, per draw (zero where that draw did not settle);
    /// None where the steady solver finds no glide for one.
    fn per_draw(&self, a: &Assessed) -> Option<Vec<DMatrix<f64>>> {
        let (req, g) = (self.req, &self.req.glider);
        match req.method {
            PlanMethod::Steady => a
                .glides
                .iter()
                .map(|gl| steady_information(g, &req.fit, gl, &self.scatter))
                .collect(),
            PlanMethod::Trajectory => Some(vec![trajectory_information(
                g,
                &req.fit,
                a.controls,
                &req.tank,
                &a.seen_times,
                &req.simulation.noise,
            )]),
        }
    }

    /// What one trial at a candidate is expected to give: the mean over its draws.
    fn expected(&self, a: &Assessed) -> Option<DMatrix<f64>> {
        self.per_draw(a).map(|m| mean_information(&m, self.req.fit.len()))
    }

    /// The information of the trials already run.
    fn in_hand(&self) -> Result<DMatrix<f64>> {
        let (req, g, k) = (self.req, &self.req.glider, self.req.fit.len());
        match req.method {
            PlanMethod::Steady => steady_information(g, &req.fit, &req.existing.glides, &self.scatter)
                .ok_or_else(|| predict::no_glide(req, "existing")),
            PlanMethod::Trajectory => Ok(req
                .existing
                .settings
                .par_iter()
                .enumerate()
                .map(|(i, &c)| {
                    let a = assess(
                        g,
                        &req.wing,
                        c,
                        &req.tank,
                        req.view.as_ref(),
                        &req.simulation,
                        candidate_seed(usize::MAX / 2 + i),
                    );
                    trajectory_information(g, &req.fit, c, &req.tank, &a.seen_times, &req.simulation.noise)
                })
                .reduce(|| DMatrix::zeros(k, k), |a, b| a + b)),
        }
    }
}

/// The usable candidates whose information could be worked out, and that information from
/// their screening draws.
struct Pool {
    /// Indices into [`Screened::assessed`].
    at: Vec<usize>,
    /// One trial's expected information at each.
    screened: Vec<DMatrix<f64>>,
}

impl Pool {
    fn new(grid: &Screened, info: &Information) -> Pool {
        let infos: Vec<Option<DMatrix<f64>>> = grid
            .usable
            .par_iter()
            .map(|&i| info.expected(&grid.assessed[i]))
            .collect();
        let (at, screened) = grid
            .usable
            .iter()
            .zip(infos)
            .filter_map(|(&i, m)| Some((i, m?)))
            .unzip();
        Pool { at, screened }
    }
}

/// Step 3: the `req.trials` trials (indices into the pool, repeats allowed) the exchange
/// chooses, and the pool's information as checked. The steady method's information of a
/// candidate rests on a few simulated draws, and the exchange picks the candidates whose draws
/// happened to be kind (the optimiser's curse: the plan's errors came out twice too
/// optimistic). Every chosen setting is therefore simulated again with fresh, more numerous
/// draws, its information replaced by that, and the exchange run again until it chooses only
/// settings so checked. (The predicted errors are simulated on draws of their own, step 4.)
fn choose(
    req: &PlanRequest,
    info: &Information,
    grid: &Screened,
    pool: &Pool,
    base: &DMatrix<f64>,
    scales: &[f64],
) -> (Vec<usize>, Vec<DMatrix<f64>>) {
    let k = req.fit.len();
    let mut infos = pool.screened.clone();
    let mut checked = std::collections::HashSet::new();
    let mut rounds = 0;
    loop {
        let design = Design::new(
            req.criterion,
            scale_information(base, scales),
            infos.iter().map(|m| scale_information(m, scales)).collect(),
        );
        let chosen = exchange(&design, req.trials);
        let mut todo: Vec<usize> = chosen
            .iter()
            .copied()
            .filter(|&c| req.method == PlanMethod::Steady && !checked.contains(&c))
            .collect();
        todo.sort_unstable();
        todo.dedup();
        if todo.is_empty() {
            return (chosen, infos);
        }
        let check = Simulation {
            draws: CHECK_DRAWS,
            ..req.simulation
        };
        let again: Vec<Vec<DMatrix<f64>>> = todo
            .par_iter()
            .map(|&c| {
                let at = pool.at[c];
                let a = assess(
                    &req.glider,
                    &req.wing,
                    grid.assessed[at].controls,
                    &req.tank,
                    req.view.as_ref(),
                    &check,
                    candidate_seed(at) ^ CHECK_SEED,
                );
                info.per_draw(&a).unwrap_or_default()
            })
            .collect();
        for (&c, m) in todo.iter().zip(again) {
            // A setting that does not settle reliably is left out: a trial there is tank time
            // that may give nothing, and it makes the campaign's outcome a gamble.
            let settled = m.iter().filter(|i| i.trace() > 0.0).count();
            infos[c] = if settled < RELIABLE_DRAWS {
                DMatrix::zeros(k, k)
            } else {
                mean_information(&m, k)
            };
            checked.insert(c);
        }
        rounds += 1;
        // The last round's choice keeps its settings, now all checked.
        if rounds == MAX_CHECK_ROUNDS {
            return (chosen, infos);
        }
    }
}

/// Step 5: the chosen trials in the order to run them, each with its steady solution and how far
/// the information's standard errors (`errors` of the trials run so far) are from `expected`,
/// theirs after every trial, once it has run (the geometric mean of the ratios).
fn planned_trials(
    req: &PlanRequest,
    grid: &Screened,
    pool: &Pool,
    chosen: &[usize],
    expected: &[f64],
    errors: impl Fn(&[usize]) -> Option<Vec<f64>>,
) -> Vec<PlannedTrial> {
    let k = req.fit.len();
    chosen
        .iter()
        .enumerate()
        .map(|(n, &c)| {
            let a = &grid.assessed[pool.at[c]];
            let s = solve_steady(&req.glider, a.controls).preferred().copied();
            let se_over_final = errors(&chosen[..=n])
                .map(|now| (now.iter().zip(expected).map(|(a, b)| (a / b).ln()).sum::<f64>() / k as f64).exp());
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
        .collect()
}

/// Plans the next `req.trials` trials: the steps of the module's comment, one function each.
pub fn plan(req: &PlanRequest) -> Result<Plan> {
    check(req)?;
    let fit = &req.fit;
    let values = req.glider.wing.to_array();
    let scales = coefficient_scales(fit, &values);
    let widen = widening(req);
    let grid = screen(req)?;

    // The noise a new steady glide carries beyond its segment's standard errors: the larger of
    // what the existing segments show and what the simulated currents give.
    let found = found_scatter(req);
    let (scatter, scatter_note) = glide_scatter(req, found, grid.usable.iter().map(|&i| &grid.assessed[i]));
    let info = Information { req, scatter };
    let base = info.in_hand()?;
    let pool = Pool::new(&grid, &info);
    let (chosen, infos) = choose(req, &info, &grid, &pool, &base, &scales);

    let cov_before = covariance(&base, &scales, &widen);
    let cov_after = covariance(&with_trials(&base, &infos, &chosen), &scales, &widen).ok_or_else(|| {
        Error::numerical(format!(
            "wing {}: even with the planned trials (grid {}) the coefficients cannot all be determined: \
             fit fewer (`fit`)",
            req.wing,
            grid_ranges(req)
        ))
    })?;
    let prediction = match req.method {
        PlanMethod::Steady => {
            predict::steady_prediction(req, &grid.assessed, &pool.at, &chosen, &scatter, found, &scales)?
        }
        PlanMethod::Trajectory => predict::trajectory_prediction(
            cov_before.as_ref().map(standard_errors),
            &base,
            &pool.screened,
            req.trials,
            &scales,
            &widen,
        ),
    };
    let se_information = standard_errors(&cov_after);
    let se_after = prediction
        .after
        .as_ref()
        .map_or_else(|| se_information.clone(), |r| r.median.clone());
    let coefficients: Vec<SePrediction> = fit
        .iter()
        .enumerate()
        .map(|(j, &i)| SePrediction {
            name: COEFFICIENT_NAMES[i].into(),
            value: values[i],
            se_identified: req.se_identified.get(j).copied().flatten(),
            se_before: prediction.before.as_ref().map(|s| s[j]),
            se_after: se_after[j],
            se_after_low: prediction.after.as_ref().map(|r| r.low[j]),
            se_after_high: prediction.after.as_ref().map(|r| r.high[j]),
            within_1_5: prediction.after.as_ref().map(|r| r.within[j]),
            se_random_median: median(&prediction.random.iter().map(|r| r[j]).collect::<Vec<_>>()),
            se_after_as_random: prediction.as_random.as_ref().map(|v| v[j]),
        })
        .collect();
    let corr_after = correlation(&cov_after);
    let notes = plain_words(
        &coefficients,
        fit,
        cov_before.as_ref().map(correlation).as_ref(),
        &corr_after,
    );

    let so_far =
        |idx: &[usize]| covariance(&with_trials(&base, &infos, idx), &scales, &widen).map(|c| standard_errors(&c));
    let trials = planned_trials(req, &grid, &pool, &chosen, &se_information, so_far);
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
        noise: noise_description(req, &scatter, &scatter_note),
        scatter: if req.method == PlanMethod::Steady {
            scatter
        } else {
            [0.0; 3]
        },
        trials,
        agreeing_1_5: prediction.after.as_ref().map(|r| r.agreeing.clone()),
        inside_80: prediction.after.as_ref().map(|r| r.inside.clone()),
        coefficients,
        correlation_after: crate::stats::rows(&corr_after),
        notes,
        candidates: grid
            .assessed
            .iter()
            .map(|a| CandidateRow {
                m0_kg: a.controls.m0_kg,
                rp1_m: a.controls.rp1_m,
                feasibility: a.feasibility,
                settle_fraction: a.settle_fraction(),
            })
            .collect(),
    })
}
