//! What a flight fit hands to its user: the per-sample table ([`rows`]), the report ([`report`],
//! from its [`Parts`]) with the notes on what the data cannot determine, and the files ([`write()`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::artifact::{DiveBias, DiveSummary, FlightEstimate, FlightReport, FlightRow, FlightStatistics};
use crate::error::Result;
use crate::flight::fit::{Fitted, Parameter};
use crate::flight::log::{FlightLog, LeftOut};
use crate::flight::mask::Mask;
use crate::flight::problem::FlightProblem;
use crate::flight::uncertainty::Intervals;
use crate::flight::{FlightOutcome, FlightRequest};
use crate::model::flight::FlightGlider;

mod figures;
mod page;

/// Every sample of every dive with the fitted model's glide.
pub fn rows(problem: &FlightProblem, fitted: &Fitted) -> Vec<FlightRow> {
    let log = problem.log;
    let mut out = Vec::new();
    for (d, dive) in log.dives.iter().enumerate() {
        let preds = problem.predict_dive(&fitted.p, d);
        for ((s, pred), m) in log.samples(dive).iter().zip(&preds).zip(&problem.masks[d]) {
            let mask = if problem.include[d] { *m } else { Mask::LeftOut };
            let finite = |v: f64| v.is_finite().then_some(v);
            out.push(FlightRow {
                t_s: s.t_s,
                dive: dive.name.clone(),
                depth_m: s.depth_m,
                pitch_deg: s.pitch_rad.to_degrees(),
                buoyancy_n: pred.buoyancy_n,
                alpha_deg: finite(pred.alpha_rad.to_degrees()),
                speed_m_s: pred.speed_m_s,
                horizontal_m_s: pred.horizontal_m_s,
                vertical_model_m_s: pred.vertical_up_m_s,
                vertical_measured_m_s: s.depth_rate_up_m_s,
                water_vertical_m_s: s.depth_rate_up_m_s - pred.vertical_up_m_s,
                speed_measured_m_s: finite(s.measured_speed_m_s),
                speed_peer_m_s: finite(s.peer_speed_m_s),
                mask: mask.word().to_string(),
            });
        }
    }
    out
}

/// What [`report`] is made of.
pub struct Parts<'a> {
    /// The request.
    pub req: &'a FlightRequest,
    /// The log.
    pub log: &'a FlightLog,
    /// The fit's problem.
    pub problem: &'a FlightProblem<'a>,
    /// The glider it started from.
    pub start: &'a FlightGlider,
    /// The fit.
    pub fitted: &'a Fitted,
    /// Its intervals.
    pub intervals: &'a Intervals,
    /// Every sample with the fitted model's glide ([`rows`]).
    pub rows: &'a [FlightRow],
    /// Dives left out of the fit.
    pub left_out: Vec<LeftOut>,
    /// Wall time of the main fit alone, and of everything so far (s).
    pub seconds: (f64, f64),
}

/// The report of a fit.
pub fn report(parts: Parts) -> FlightReport {
    let Parts {
        req,
        log,
        problem,
        start,
        fitted,
        intervals,
        rows,
        seconds,
        ..
    } = parts;
    let parameters = estimates(problem, start, fitted, intervals);
    let volume_biases = problem
        .biased
        .iter()
        .enumerate()
        .map(|(k, &d)| {
            let i = problem.globals.len() + k;
            let (v, se, q) = (fitted.p[i], intervals.se[i], intervals.quantile[i]);
            DiveBias {
                dive: log.dives[d].name.clone(),
                value_m3: v,
                se_m3: se,
                ci_low_m3: v - q * se,
                ci_high_m3: v + q * se,
            }
        })
        .collect();
    let mut masked: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows {
        *masked.entry(r.mask.clone()).or_default() += 1;
    }
    let mut left_out = log.left_out.clone();
    left_out.extend(parts.left_out);
    let (undetermined, notes) = words(problem, intervals, &parameters);
    FlightReport {
        format: log.format.clone(),
        inputs: req.inputs.iter().map(|p| p.display().to_string()).collect(),
        model: problem.kind,
        buoyancy: problem.source,
        weighting: req.fit.weighting,
        speed_fitted: problem.weights.speed > 0.0,
        masks: req.masks,
        masked,
        start: *start,
        glider: fitted.glider,
        seaglider: fitted.glider.wing.to_seaglider(),
        correlations: crate::stats::rows(&intervals.correlations),
        parameters,
        volume_biases,
        fit: statistics(fitted, intervals, rows, seconds),
        dives: dive_summaries(log, rows),
        left_out,
        undetermined,
        notes,
        warnings: log.warnings.clone(),
    }
}

/// Every parameter but the volume bias, fitted or held.
fn estimates(problem: &FlightProblem, start: &FlightGlider, fitted: &Fitted, iv: &Intervals) -> Vec<FlightEstimate> {
    Parameter::ALL
        .iter()
        .filter(|p| **p != Parameter::VolumeBias)
        .map(|&par| {
            let value = par.get(&fitted.glider);
            let k = problem.globals.iter().position(|g| *g == par);
            let (se, se_white, q) = match k {
                Some(k) => (iv.se[k], iv.se_white[k], iv.quantile[k]),
                None => (0.0, 0.0, 0.0),
            };
            FlightEstimate {
                name: par.name().into(),
                unit: par.unit().into(),
                value,
                start: par.get(start),
                se,
                ci_low: value - q * se,
                ci_high: value + q * se,
                se_white,
                fitted: k.is_some(),
            }
        })
        .collect()
}

/// RMS and mean of a list (NaN for none).
fn rms_mean(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    (
        (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        v.iter().sum::<f64>() / n,
    )
}

fn statistics(fitted: &Fitted, iv: &Intervals, rows: &[FlightRow], seconds: (f64, f64)) -> FlightStatistics {
    let used: Vec<&FlightRow> = rows.iter().filter(|r| r.mask == Mask::Used.word()).collect();
    let rw: Vec<f64> = used.iter().map(|r| -r.water_vertical_m_s).collect();
    let ru: Vec<f64> = used
        .iter()
        .filter_map(|r| Some(r.speed_m_s - r.speed_measured_m_s?))
        .collect();
    let peer: Vec<f64> = rows
        .iter()
        .filter(|r| r.alpha_deg.is_some())
        .filter_map(|r| Some((r.speed_m_s - r.speed_peer_m_s?).abs()))
        .collect();
    let (vertical_rms, vertical_bias) = rms_mean(&rw);
    let (speed_rms, speed_bias) = rms_mean(&ru);
    FlightStatistics {
        samples_used: used.len(),
        vertical_rms_m_s: vertical_rms,
        vertical_bias_m_s: vertical_bias,
        speed_samples: ru.len(),
        speed_rms_m_s: (!ru.is_empty()).then_some(speed_rms),
        speed_bias_m_s: (!ru.is_empty()).then_some(speed_bias),
        peer_speed_median_abs_m_s: (!peer.is_empty()).then(|| crate::stats::median(&peer)),
        jackknife_dives: iv.dives,
        iterations: fitted.iterations,
        fit_seconds: seconds.0,
        seconds: seconds.1,
    }
}

fn dive_summaries(log: &FlightLog, rows: &[FlightRow]) -> Vec<DiveSummary> {
    log.dives
        .iter()
        .map(|d| {
            let mine: Vec<&FlightRow> = rows.iter().filter(|r| r.dive == d.name).collect();
            let used: Vec<&&FlightRow> = mine.iter().filter(|r| r.mask == Mask::Used.word()).collect();
            let rw: Vec<f64> = used.iter().map(|r| -r.water_vertical_m_s).collect();
            let ru: Vec<f64> = used
                .iter()
                .filter_map(|r| Some(r.speed_m_s - r.speed_measured_m_s?))
                .collect();
            let (rms, bias) = rms_mean(&rw);
            DiveSummary {
                dive: d.name.clone(),
                samples: mine.len(),
                used: used.len(),
                max_depth_m: d.max_depth_m,
                vertical_rms_m_s: rms,
                vertical_bias_m_s: bias,
                speed_rms_m_s: (!ru.is_empty()).then(|| rms_mean(&ru).0),
            }
        })
        .collect()
}

/// Correlations above this between two fitted parameters mean the data determine a combination
/// of them, not each.
const STRONG_CORRELATION: f64 = 0.95;

/// What a fit to a tank's logs should be read with (docs/validation.md, "Flight from logs").
const TANK_NOTE: &str = "a tank's glides are short and mostly transient: the steady model biases the drag \
    high there (Cd0 +24 % on a simulated campaign); the dynamics come close (Cd0 -0.3 and -1.1 %, Cd_alpha2 +2 \
    and +11 % on two), but integrate the second the glider is held before its release as flight, and their \
    intervals are not proven on tanks: glidelab identify, on the video, is the method for tank trials, and \
    this fit a check of it where a video is missing";

/// What the data cannot determine, and notes on the fit, in words.
fn words(problem: &FlightProblem, iv: &Intervals, est: &[FlightEstimate]) -> (Vec<String>, Vec<String>) {
    let mut undetermined = Vec::new();
    let mut notes = Vec::new();
    let globals = &problem.globals;
    if globals.contains(&Parameter::ClAlpha) && problem.weights.speed == 0.0 {
        undetermined.push(
            "cl_alpha: the lift enters the depth rate only through the angle of attack, so without a measured \
             speed through the water it is told apart from the drag only by how the glide changes with pitch \
             (give a speed column, such as an ADCP's, to fit it)"
                .to_string(),
        );
    }
    for a in 0..globals.len() {
        for b in a + 1..globals.len() {
            let r = iv.correlations[(a, b)];
            if r.abs() > STRONG_CORRELATION {
                undetermined.push(format!(
                    "{} and {} are strongly correlated (r = {r:.3}): the dives determine a combination of them \
                     much better than each",
                    globals[a].name(),
                    globals[b].name()
                ));
            }
        }
    }
    if !globals.is_empty() && iv.dives < crate::flight::uncertainty::MIN_JACKKNIFE_DIVES {
        let usable = (0..problem.log.dives.len())
            .filter(|&d| problem.include[d] && problem.masks[d].contains(&crate::flight::mask::Mask::Used))
            .count();
        undetermined.push(format!(
            "no interval: the jackknife needs at least {} dives with samples to use, and there {}",
            crate::flight::uncertainty::MIN_JACKKNIFE_DIVES,
            if usable == 1 {
                "is 1".to_string()
            } else {
                format!("are {usable}")
            }
        ));
    }
    if problem.log.format == crate::flight::read::TANK_FORMAT {
        notes.push(TANK_NOTE.to_string());
    }
    let ratios: Vec<f64> = est
        .iter()
        .filter(|e| e.fitted && e.se.is_finite() && e.se_white > 0.0)
        .map(|e| e.se / e.se_white)
        .collect();
    if let (Some(lo), Some(hi)) = (
        ratios.iter().copied().reduce(f64::min),
        ratios.iter().copied().reduce(f64::max),
    ) {
        let why = if hi < 1.0 {
            "the measured depth rate's noise, differenced from the pressure, cancels between neighbouring \
             samples, which least squares, counting every sample as independent, does not know"
        } else if lo > 1.0 {
            "the residuals are correlated over minutes (the water moves), so the least-squares intervals \
             would be too narrow"
        } else {
            "the depth rate's differencing noise cancels between neighbouring samples while the water's motion \
             is correlated over minutes; only the dives tell how the two add up"
        };
        let times = if format!("{lo:.1}") == format!("{hi:.1}") {
            format!("{lo:.1}")
        } else {
            format!("{lo:.1} to {hi:.1}")
        };
        notes.push(format!(
            "the dives' jackknife gives standard errors {times} times the least-squares ones: {why}"
        ));
    }
    (undetermined, notes)
}

/// Writes flight.json, glider.toml, samples.csv, the figures and index.html into `dir`.
pub fn write(outcome: &FlightOutcome, dir: &Path) -> Result<Vec<PathBuf>> {
    crate::files::create_dir_all(dir)?;
    let json = dir.join("flight.json");
    crate::files::write_json(&json, &outcome.report)?;
    let toml = dir.join("glider.toml");
    crate::files::write_atomic(&toml, outcome.report.glider.to_toml().as_bytes())?;
    let csv = dir.join("samples.csv");
    crate::table::write_rows(&outcome.rows, &csv)?;
    let mut files = vec![json, toml, csv];
    files.extend(figures::draw(outcome, dir)?);
    files.push(page::write(outcome, dir)?);
    Ok(files)
}
