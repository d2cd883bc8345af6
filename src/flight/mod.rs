//! `glidelab flight`: flight models fitted to a glider's own logs, in the tank, in a lake or at
//! sea (docs/methods.md and docs/model.md, "Flight from logs").
//!
//! | step | module | principal types |
//! |---|---|---|
//! | read the files | [`read`] | [`read::Format`], [`read::FlightColumns`], [`log::RawLog`] |
//! | depth rate, dives | [`log`] | [`log::FlightLog`], [`log::Record`], [`log::Dive`], [`log::Sample`] |
//! | masks | [`mask`] | [`mask::MaskOptions`], [`mask::Mask`], [`mask::DepthLimit`] |
//! | fly the model | [`fly`] | [`fly::ModelKind`], [`fly::BuoyancySource`], [`fly::Prediction`] |
//! | fit | [`fit`], [`problem`] | [`fit::FitOptions`], [`fit::Parameter`], [`fit::Fitted`] |
//! | intervals | [`uncertainty`] | [`uncertainty::Intervals`] |
//! | report | [`output`] | [`FlightReport`], [`FlightRow`] |
//!
//! [`flight`] runs the steps for a [`FlightRequest`] and returns a [`FlightOutcome`]; [`write()`]
//! puts its files in a folder: `flight.json`, `glider.toml` (the fitted flight model),
//! `samples.csv` and the figures with an `index.html`. The physics is [`crate::model::flight`]'s.

pub mod fit;
pub mod fly;
pub mod log;
pub mod mask;
pub mod output;
pub mod problem;
pub mod read;
pub mod simulate;
pub mod uncertainty;

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::artifact::{FlightReport, FlightRow};
use crate::error::{Error, Result};
use crate::model::flight::FlightGlider;

use fit::{FitOptions, Parameter};
use fly::{BuoyancySource, ModelKind};
use log::{FlightLog, LeftOut, RawLog};
use mask::{Mask, MaskOptions};
use problem::FlightProblem;

/// What `glidelab flight` is asked to do.
#[derive(Debug, Clone)]
pub struct FlightRequest {
    /// The logs: files, folders of them, or a tank campaign folder.
    pub inputs: Vec<PathBuf>,
    /// The flight model to start from (TOML); without it, the one the files describe.
    pub glider: Option<PathBuf>,
    /// The column mapping of CSV logs (TOML).
    pub columns: Option<PathBuf>,
    /// A tank campaign's wing set.
    pub wing: Option<String>,
    /// The reference density rho0, overriding the glider's (kg/m^3).
    pub reference_density: Option<f64>,
    /// Where the buoyancy comes from; None: the volume model where hull parameters are fitted or
    /// the log has no buoyancy of its own, else the log's.
    pub buoyancy: Option<BuoyancySource>,
    /// What to fit (no parameters: fly the model as it is).
    pub fit: FitOptions,
    /// Which samples to use.
    pub masks: MaskOptions,
}

/// What `glidelab flight` found.
#[derive(Debug, Clone)]
pub struct FlightOutcome {
    /// The report.
    pub report: FlightReport,
    /// Every sample with the fitted model's glide.
    pub rows: Vec<FlightRow>,
}

/// Reads the logs, fits the model with its intervals and tabulates every sample.
pub fn flight(req: &FlightRequest) -> Result<FlightOutcome> {
    let raw = read::read(&req.inputs, &read_options(req)?)?;
    let start = starting_glider(req, &raw)?;
    fly_log(req, raw, start)
}

/// [`flight`] on a log already read (`req.inputs` only names it in the report), from the glider
/// `start`.
pub fn fly_log(req: &FlightRequest, raw: RawLog, start: FlightGlider) -> Result<FlightOutcome> {
    let t0 = Instant::now();
    let log = log::finish(raw, &start)?;
    let source = buoyancy_source(req, &log)?;
    let mut problem = problem_for(req, &log, &start, source, &[])?;
    let masks = starting_masks(&log, &req.masks, &start, source, &problem.held_bias);
    let unusable = unusable_dives(&log, &masks);
    problem = problem_for(req, &log, &start, source, &unusable)?;
    problem.masks = &masks;
    problem.weights = fit::start_weights(&req.fit, &log, &masks);
    let p0 = starting_vector(&problem);
    check_dynamics_start(&problem, &p0, &log)?;
    let t_fit = Instant::now();
    let fitted = if problem.parameters() == 0 {
        fit::fitted_at(&problem, p0, 0)
    } else {
        fit::fit(problem.clone(), p0, req.fit.weighting)?
    };
    let fit_seconds = t_fit.elapsed().as_secs_f64();
    let intervals = uncertainty::intervals(&problem, &fitted)?;
    let left: Vec<LeftOut> = unusable
        .iter()
        .map(|&(d, ref reason)| LeftOut {
            dive: log.dives[d].name.clone(),
            reason: reason.clone(),
        })
        .collect();
    let seconds = t0.elapsed().as_secs_f64();
    let rows = output::rows(&problem, &fitted);
    let report = output::report(output::Parts {
        req,
        log: &log,
        problem: &problem,
        start: &start,
        fitted: &fitted,
        intervals: &intervals,
        rows: &rows,
        left_out: left,
        seconds: (fit_seconds, seconds),
    });
    Ok(FlightOutcome { report, rows })
}

/// The dynamics must be finite at the starting glider: an integration step long against the
/// glider's time constant (a tank glider logged at 10 Hz, integrated at gliderflight's 1 s)
/// diverges, and the error says which step to try.
fn check_dynamics_start(problem: &FlightProblem, p0: &[f64], log: &FlightLog) -> Result<()> {
    let ModelKind::Dynamic { step_s } = problem.kind else {
        return Ok(());
    };
    if problem.residuals(p0).iter().all(|r| r.is_finite()) {
        return Ok(());
    }
    let intervals: Vec<f64> = log
        .records
        .iter()
        .flat_map(|r| r.samples.windows(2).map(|w| w[1].t_s - w[0].t_s))
        .filter(|dt| *dt > 0.0)
        .collect();
    let sampled = crate::stats::median(&intervals);
    Err(Error::parameter(
        "step",
        format!(
            "the dynamics diverge at the starting glider with a {step_s} s step; the log is sampled every \
             {sampled:.3} s: try --step {sampled:.3}s or shorter"
        ),
    ))
}

fn read_options(req: &FlightRequest) -> Result<read::ReadOptions> {
    let columns = req.columns.as_deref().map(read::FlightColumns::load).transpose()?;
    let gravity = match &req.glider {
        Some(p) => FlightGlider::load(p)?.environment.gravity_m_s2,
        None => crate::model::Environment::FRESH_WATER.gravity_m_s2,
    };
    Ok(read::ReadOptions {
        columns,
        gravity_m_s2: gravity,
        wing: req.wing.clone(),
    })
}

/// The glider the fit starts from: the given file, else the one the logs describe.
fn starting_glider(req: &FlightRequest, raw: &RawLog) -> Result<FlightGlider> {
    let mut g = match (&req.glider, &raw.glider) {
        (Some(p), _) => FlightGlider::load(p)?,
        (None, Some(g)) => *g,
        (None, None) => {
            return Err(Error::parameter(
                "glider",
                format!(
                    "{} logs do not describe the glider: give a flight-model TOML (datasets/flight/ has \
                     examples)",
                    raw.format
                ),
            ))
        }
    };
    if let Some(rho) = req.reference_density {
        g.environment.reference_density_kg_m3 = rho;
        g.validate().map_err(|e| e.context("the reference density given"))?;
    }
    Ok(g)
}

/// Where the buoyancy comes from, checked against the log and the parameters fitted.
fn buoyancy_source(req: &FlightRequest, log: &FlightLog) -> Result<BuoyancySource> {
    let logged = log
        .records
        .iter()
        .all(|r| r.samples.iter().any(|s| s.logged_buoyancy_n.is_finite()));
    let hull = req.fit.parameters.iter().any(|p| p.is_hull());
    match req.buoyancy {
        Some(BuoyancySource::Logged) if !logged => Err(Error::parameter(
            "buoyancy",
            format!("the {} logs give no buoyancy of their own", log.format),
        )),
        Some(BuoyancySource::Logged) if hull => Err(Error::parameter(
            "buoyancy",
            "the log's own buoyancy leaves nothing for mass, volume, compressibility or a volume bias to \
             change: fit them with the volume model",
        )),
        Some(s) => Ok(s),
        None if logged && !hull => Ok(BuoyancySource::Logged),
        None => Ok(BuoyancySource::Volume),
    }
}

/// The fit's problem over `log`, leaving out the dives `unusable` names.
fn problem_for<'a>(
    req: &FlightRequest,
    log: &'a FlightLog,
    start: &FlightGlider,
    source: BuoyancySource,
    unusable: &[(usize, String)],
) -> Result<FlightProblem<'a>> {
    let params = &req.fit.parameters;
    let overlap: Vec<&str> = [Parameter::Mass, Parameter::Volume, Parameter::VolumeBias]
        .iter()
        .filter(|p| params.contains(p))
        .map(|p| p.name())
        .collect();
    if overlap.len() > 1 {
        return Err(Error::parameter(
            "fit",
            format!(
                "{} all move the buoyancy by a constant: the data cannot tell them apart; fit one",
                overlap.join(" and ")
            ),
        ));
    }
    let include: Vec<bool> = (0..log.dives.len())
        .map(|d| !unusable.iter().any(|u| u.0 == d))
        .collect();
    let biased = if params.contains(&Parameter::VolumeBias) {
        (0..log.dives.len()).filter(|&d| include[d]).collect()
    } else {
        Vec::new()
    };
    Ok(FlightProblem {
        log,
        masks: &[],
        base: *start,
        globals: params.iter().copied().filter(|p| *p != Parameter::VolumeBias).collect(),
        biased,
        held_bias: starting_biases(start, log, source),
        include,
        kind: req.fit.kind,
        source,
        weights: problem::Weights {
            vertical: 1.0,
            speed: 0.0,
            both_only: false,
        },
    })
}

/// Each dive's starting volume bias: where the log has its own buoyancy and the volume model is
/// used, the median volume that makes the two agree; else zero.
fn starting_biases(g: &FlightGlider, log: &FlightLog, source: BuoyancySource) -> Vec<f64> {
    log.dives
        .iter()
        .map(|d| {
            let offsets: Vec<f64> = log
                .samples(d)
                .iter()
                .filter(|s| s.logged_buoyancy_n.is_finite())
                .map(|s| {
                    let c = s.conditions();
                    let per_m3 = g.environment.gravity_m_s2 * g.density_kg_m3(&c) * g.volume_m3(&c, 1.0)
                        / (g.hull.volume_m3 + c.pumped_m3 + 1.0);
                    (s.logged_buoyancy_n - g.net_buoyancy_n(&c, 0.0)) / per_m3
                })
                .filter(|v| v.is_finite())
                .collect();
            if source == BuoyancySource::Volume && !offsets.is_empty() {
                crate::stats::median(&offsets)
            } else {
                0.0
            }
        })
        .collect()
}

/// The masks at the starting model.
fn starting_masks(
    log: &FlightLog,
    o: &MaskOptions,
    g: &FlightGlider,
    source: BuoyancySource,
    biases: &[f64],
) -> Vec<Vec<Mask>> {
    mask::masks(
        log,
        o,
        |d, s| fly::buoyancy(g, s, biases[d], source),
        |d, s| fly::steady_sample(g, s, biases[d], source).flies,
    )
}

/// The dives no sample of which passes the masks, with the masks' counts as the reason.
fn unusable_dives(log: &FlightLog, masks: &[Vec<Mask>]) -> Vec<(usize, String)> {
    (0..log.dives.len())
        .filter(|&d| !masks[d].contains(&Mask::Used))
        .map(|d| {
            let mut counts: Vec<(Mask, usize)> = Vec::new();
            for m in &masks[d] {
                match counts.iter_mut().find(|c| c.0 == *m) {
                    Some(c) => c.1 += 1,
                    None => counts.push((*m, 1)),
                }
            }
            let words: Vec<String> = counts.iter().map(|(m, n)| format!("{n} {}", m.word())).collect();
            (d, format!("no sample passes the masks ({})", words.join(", ")))
        })
        .collect()
}

/// The parameter vector the glider and biases start at.
fn starting_vector(problem: &FlightProblem) -> Vec<f64> {
    let mut p: Vec<f64> = problem.globals.iter().map(|g| g.get(&problem.base)).collect();
    p.extend(problem.biased.iter().map(|&d| problem.held_bias[d]));
    p
}

/// Writes the outcome into `dir`: flight.json, glider.toml, samples.csv, the figures and
/// index.html (each atomically); returns the files written.
pub fn write(outcome: &FlightOutcome, dir: &Path) -> Result<Vec<PathBuf>> {
    output::write(outcome, dir)
}

/// `--fit` as parameters: a comma-separated list, or `none`.
pub fn parse_parameters(text: &str) -> Result<Vec<Parameter>> {
    if text.trim() == "none" {
        return Ok(Vec::new());
    }
    let mut out: Vec<Parameter> = Vec::new();
    for name in text.split(',') {
        let p = Parameter::parse(name)?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

/// The model's word on the command line, with the dynamics' step.
pub fn model_kind(text: &str, step_s: f64) -> Result<ModelKind> {
    match text {
        "steady" => Ok(ModelKind::Steady),
        "dynamic" if step_s > 0.0 => Ok(ModelKind::Dynamic { step_s }),
        "dynamic" => Err(Error::parameter("step", "the dynamics' step must be positive")),
        _ => Err(Error::parameter("model", format!("{text:?}: give steady or dynamic"))),
    }
}
