//! The trajectory method: the coefficients of a wing set from whole glides, release transient,
//! turn and all, by output error (the flight-test method: integrate the model with the measured
//! controls, minimise the weighted residuals of every tracked frame and log sample).
//!
//! 1. **Data** ([`TrialRecord`], [`load_trials`]): every frame of quality ok (x, z, pitch) deeper
//!    than a quarter of the body length (nearer the surface the glider's reflection pulls the
//!    track), until it meets the surface, floor or a wall, and the aligned log's depth and pitch
//!    from the held glider on; the controls through time from the log's pump and actuator columns.
//! 2. **Model** ([`predict`]): the project's dynamics from release at rest, with per-trial
//!    nuisance parameters: release time, position and pitch, a constant current (u, w), and the
//!    turn time where the log gives no controls. The video sees the glide through the measurement
//!    chain ([`Chain`]: the plane's scale and roll, the tracked pitch's offset), fitted against
//!    the log with the coefficients ([`TrajectoryOptions::chain`]).
//! 3. **Fit** (`fit`): coefficients started by equation error on the trajectories (`start`),
//!    each trial's nuisance parameters first with them (a trial that cannot be fitted is reported
//!    and left out), then everything jointly by Levenberg-Marquardt in argmin (`lm`), the
//!    Jacobian by forward differences trial by trial in parallel ([`Problem`]). The measurement
//!    noise of each channel is re-estimated from the residuals, pooled over the trials, between
//!    rounds, and values beyond 5 sigma are dropped. With [`TrajectoryOptions::filter`] (the
//!    filter-error method, `filter`) the current is also a random process ([`Water`]), estimated
//!    between the rounds, and the position residuals are the Kalman filter's innovations.
//! 4. **Uncertainty** (`uncertainty`): the residuals are not white (the tank's currents wander,
//!    the tracker's errors persist), so the Cramer-Rao bound is too optimistic (by about ten
//!    times on the demo). The intervals come from the jackknife, each deletion refitted from the
//!    full fit: deleting one setting at a time where the trials repeat settings (repeats share the
//!    tracker's errors), each standard error at least the delete-one-trial jackknife's, with
//!    Student's t on settings - 1 degrees of freedom; deleting one trial at a time otherwise, t on
//!    trials - 1. The bound is reported beside it. The glide plane's calibration, which every
//!    trial shares, is added to the jackknife's covariance by repeating the fit through the
//!    plane's pose moved within its covariance (`plane`: calibration.json's, through
//!    [`TrajectoryOptions::plane`]). A coverage test over seeded campaigns checks the intervals.
//! 5. **Leave one trial out**: each trial predicted by the coefficients fitted without it, only its
//!    release and current fitted.
//! 6. **Report** (`report`): the identification with each trial's release, current and residuals.
//! 7. **The two current models averaged** (`average`, [`CurrentModel::Averaged`], the default of
//!    `identify` and `run`): output error and the filter-error method, sharing 1 and 2 and the
//!    first joint fit of 3 (output error in both), each run through the rest of 3 to 6 side by
//!    side; the result their equal-weight average, the spread between them in its intervals.
//!
//! Principal types: [`TrialRecord`] in, [`TrajectoryOptions`] and [`CurrentModel`], and the
//! [`Identification`] with its [`TrajectoryReport`](crate::artifact::TrajectoryReport) out; a
//! trial's nuisance parameters by name are a [`Nuisance`]. [`identify_trajectory`] runs the steps
//! of one model, one function each; [`identify_current`] runs one model or both.

mod average;
mod chain;
mod data;
mod filter;
mod fit;
mod plane;
mod predict;
mod problem;
mod report;
mod start;
mod uncertainty;

pub use average::{average, identify_current, CurrentModel};
pub use chain::{Chain, CHAIN_PARAMETERS};
pub(crate) use data::failed_in_batch;
pub use data::{load_trials, record_of, Channel, Obs, Schedule, TrialRecord};
pub use filter::Water;
pub use plane::{remapped, PlaneUncertainty};
pub(crate) use predict::COEFFICIENT_PARAMETERS;
pub use predict::{
    glider_with, integrate, nuisance, nuisance_guess, parameters_of, predict, simulated, Nuisance, NUISANCE_NAMES,
    PARAMETER_NAMES, STEP_S,
};
pub use problem::{Layout, Problem};

use std::time::Instant;

use crate::artifact::{Identification, SkippedTrial};
use crate::error::{Error, Result};
use crate::model::GliderFile;

/// Options of [`identify_trajectory`].
#[derive(Debug, Clone)]
pub struct TrajectoryOptions {
    /// Indices into [`PARAMETER_NAMES`] of the parameters to fit.
    pub fit: Vec<usize>,
    /// Most Levenberg-Marquardt iterations of each joint fit.
    pub max_iterations: u64,
    /// Rounds of re-estimating the noise from the residuals (and dropping outliers) after the first fit.
    pub reweight_rounds: usize,
    /// Predict each trial from a fit without it.
    pub leave_one_out: bool,
    /// The filter-error method: the current a random process on top of each trial's constant
    /// one, its intensity and correlation time estimated with the coefficients (`filter`);
    /// false: output error with the constant current alone.
    pub filter: bool,
    /// Fit the measurement chain's systematic errors too (the `chain` module), those that every
    /// trial has the log's reference for, beside the parameters of `fit`.
    pub chain: bool,
    /// The calibrated glide plane the tracks were mapped through, with its pose's covariance:
    /// carried into the intervals (the `plane` module); none leaves them the jackknife's.
    pub plane: Option<PlaneUncertainty>,
    /// Where trials repeat settings, also delete one setting at a time in the jackknife, each
    /// standard error at least the trial jackknife's (`uncertainty::jackknife`); false: the
    /// delete-one-trial jackknife alone, which misses the errors that repeats share.
    pub over_settings: bool,
}

impl Default for TrajectoryOptions {
    fn default() -> Self {
        TrajectoryOptions {
            fit: COEFFICIENT_PARAMETERS.collect(),
            max_iterations: 60,
            reweight_rounds: 2,
            leave_one_out: true,
            filter: false,
            chain: true,
            plane: None,
            over_settings: true,
        }
    }
}

/// Parses a --fit list for the trajectory method (the coefficients and the body parameters).
pub(crate) fn parse_trajectory_fit(list: &str) -> Result<Vec<usize>> {
    super::measurements::parse_names(list, &PARAMETER_NAMES, "the trajectory method fits")
}

/// A trial's nuisance parameters (release, current, pump end) fitted to its measurements with
/// glider `g` as it is: where the trial's glide starts and how it runs, for the steady method's
/// approach correction.
pub(crate) fn fit_release(g: &crate::model::Glider, rec: &TrialRecord) -> Result<Vec<f64>> {
    let w = fit::guessed_weights(std::slice::from_ref(rec));
    fit::fit_nuisance(g, &[], &[], rec, &w[0], nuisance_guess(rec), &[])
}

/// Identifies the chosen parameters of `wing` from the trials' whole trajectories: the steps of
/// the module's comment, one function each. `skipped` lists trials already left out (with why);
/// more join it when their own fit fails.
pub fn identify_trajectory(
    file: &GliderFile,
    wing: &str,
    trials: &[TrialRecord],
    skipped: Vec<SkippedTrial>,
    opts: &TrajectoryOptions,
) -> Result<Identification> {
    let started = Instant::now();
    let first = first_round(file, wing, trials, skipped, opts)?;
    identify_from(&first, opts.filter, started)
}

/// What both current models start from: the glider, the options (with the measurement chain's
/// parameters), the starting point, the first joint fit (output error, from the guessed weights)
/// and the trials left out so far.
struct FirstRound<'w> {
    base: crate::model::Glider,
    wing: &'w str,
    opts: TrajectoryOptions,
    start: fit::Start,
    fitted: fit::Fitted,
    skipped: Vec<SkippedTrial>,
}

/// Steps 1 to 3 as far as the first joint fit, which does not depend on the current model.
fn first_round<'w>(
    file: &GliderFile,
    wing: &'w str,
    trials: &[TrialRecord],
    mut skipped: Vec<SkippedTrial>,
    opts: &TrajectoryOptions,
) -> Result<FirstRound<'w>> {
    let base = file.glider(wing)?;
    let opts = with_chain(opts, trials);
    let (start, first) = fit::start(&base, &opts.fit, trials, &mut skipped, wing)?;
    let fitted = fit::first_round(&base, &opts, first, &mut skipped, wing)?;
    Ok(FirstRound {
        base,
        wing,
        opts,
        start,
        fitted,
        skipped,
    })
}

/// The rest of the steps from `first`, with the random current of the filter-error method where
/// `filter` says (its `seconds` counted from `started`).
fn identify_from(first: &FirstRound, filter: bool, started: Instant) -> Result<Identification> {
    let (base, wing) = (first.base, first.wing);
    let opts = &TrajectoryOptions {
        filter,
        ..first.opts.clone()
    };
    let fitted = fit::later_rounds(&base, opts, first.fitted.clone(), wing)?;
    let statistics = uncertainty::statistics(base, &opts.fit, &fitted, wing)?;
    let (intervals, deletes) = uncertainty::jackknife(base, opts, &fitted, &statistics);
    let intervals = match &opts.plane {
        Some(plane) => uncertainty::with_plane(intervals, base, opts, &fitted, plane),
        None => intervals,
    };
    let loo = uncertainty::leave_one_out(&base, opts, &fitted, &deletes);
    report::identification(report::Found {
        base: &base,
        wing,
        fit: &opts.fit,
        prior: parameters_of(&base),
        start: &first.start,
        fitted: &fitted,
        statistics: &statistics,
        intervals: &intervals,
        loo: &loo,
        skipped: first.skipped.clone(),
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// `opts` with the measurement chain's parameters that the trials have the reference for added
/// to those fitted, where [`TrajectoryOptions::chain`] asks for them.
fn with_chain(opts: &TrajectoryOptions, trials: &[TrialRecord]) -> TrajectoryOptions {
    let mut o = opts.clone();
    if o.chain {
        for i in chain::available(trials) {
            if !o.fit.contains(&i) {
                o.fit.push(i);
            }
        }
    }
    o
}

/// `glidelab identify --method trajectory`: every tracked trial of wing set `wing` in the batch
/// output folder `out` of campaign `c`, fitted with the parameters named in `fit_list`. Trials that
/// failed in the batch or cannot be read or fitted are reported in the result; the others are fitted.
pub(crate) fn identify_campaign(
    c: &crate::campaign::Campaign,
    out: &crate::artifact::OutputDir,
    prior: &GliderFile,
    wing: &str,
    fit_list: &str,
    current: CurrentModel,
    chain: bool,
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
    let opts = TrajectoryOptions {
        fit,
        chain,
        plane: plane_uncertainty(out)?,
        ..Default::default()
    };
    identify_tracked(prior, wing, &records, skipped, &opts, current)
}

/// [`identify_current`] on a batch output's tracks, through its glide plane `opts.plane`; where
/// the output gave none, the result says that the plane is not in its intervals.
pub(crate) fn identify_tracked(
    prior: &GliderFile,
    wing: &str,
    records: &[TrialRecord],
    skipped: Vec<SkippedTrial>,
    opts: &TrajectoryOptions,
    current: CurrentModel,
) -> Result<Identification> {
    let mut id = identify_current(prior, wing, records, skipped, opts, current)?;
    if opts.plane.is_none() {
        id.notes.push(NO_PLANE_NOTE.into());
    }
    Ok(id)
}

/// What a result says where the batch output gave no glide plane's covariance to carry in.
const NO_PLANE_NOTE: &str = "the glide plane's calibration is not in the intervals: the batch \
    output holds no covariance of the plane's pose (a calibration.json from before it was kept, or none); \
    `glidelab batch` or `run` on it calibrates again and keeps it";

/// The glide plane the batch in `out` mapped its tracks through, with its pose's covariance
/// (camera.yaml and calibration.json); none where there is no calibration.json or it predates
/// the covariance.
pub(crate) fn plane_uncertainty(out: &crate::artifact::OutputDir) -> Result<Option<PlaneUncertainty>> {
    let path = out.calibration_report();
    if !path.is_file() {
        return Ok(None);
    }
    let report: crate::artifact::CalibrationReport = crate::files::read_json(&path)?;
    let Some(covariance) = report.plane_pose_covariance else {
        return Ok(None);
    };
    let camera = crate::camera::PlaneCamera::read(&out.camera())?;
    Ok(Some(PlaneUncertainty {
        pose: camera.pose,
        covariance,
    }))
}
