//! What a trajectory fit reports: the [`Identification`] with its [`TrajectoryReport`] (the body
//! parameters, per trial a [`TrialFit`]: release, current, schedule, residuals per channel, the
//! simulated path), assembled from the fit, its statistics and its intervals.

use std::collections::BTreeSet;

use super::chain::{Chain, CHAIN_PARAMETERS};
use super::fit::{Fitted, Start};
use super::predict::{
    glider_with, integrate, predict_seen, Nuisance, BODY_PARAMETERS, COEFFICIENT_PARAMETERS, PARAMETER_NAMES, STEP_S,
};
use super::uncertainty::{Intervals, Statistics};
use super::{nuisance, Channel, Obs, Schedule, TrialRecord};
use crate::artifact::{
    ChannelRms, Coefficient, Identification, RandomCurrent, SkippedTrial, TrajectoryReport, TrialFit,
};
use crate::error::Result;
use crate::identify::identifiability::estimate_notes;
use crate::model::{Glider, COEFFICIENT_NAMES};

/// Rate of the simulated path kept per trial for the report's figures (Hz).
const SAMPLED_RATE_HZ: f64 = 5.0;

/// RMS of the residuals (prediction - measurement) per channel, over the measurements kept.
pub(super) fn channel_rms(rec: &TrialRecord, pred: &[f64], weights: &[f64]) -> Vec<ChannelRms> {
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

/// The simulated trajectory at about [`SAMPLED_RATE_HZ`] (t, x, z, pitch deg), from the record's
/// first to last time.
fn sampled(g: &Glider, rec: &TrialRecord, local: &[f64]) -> Vec<[f64; 4]> {
    let (Some(first), Some(last)) = (rec.obs.first(), rec.obs.last()) else {
        return vec![];
    };
    let n = ((last.t_s - first.t_s) * SAMPLED_RATE_HZ).ceil().max(1.0) as usize;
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

/// Each trial's report: its nuisance parameters with the current's standard errors, residuals per
/// channel (and left out, `loo`), the simulated path at the fitted glider `g`.
fn trial_fits(
    g: &Glider,
    chain: Chain,
    f: &Fitted,
    st: &Statistics,
    loo: &[Option<Vec<ChannelRms>>],
) -> Result<Vec<TrialFit>> {
    let mut out = Vec::with_capacity(f.trials.len());
    for (i, t) in f.trials.iter().enumerate() {
        let l = f.local(i);
        let n = Nuisance::of(l);
        let pred = predict_seen(g, chain, t, l).map_err(|e| e.in_trial(&t.id))?;
        out.push(TrialFit {
            trial_id: t.id.clone(),
            m0_kg: t.controls.m0_kg,
            rp1_m: t.controls.rp1_m,
            release_s: n.release_s,
            release_x_m: n.release_x_m,
            release_z_m: n.release_z_m,
            release_pitch_deg: n.release_pitch_rad.to_degrees(),
            current_u_mm_s: n.current_m_s.0 * 1e3,
            current_u_se_mm_s: st.local_se(f, i, nuisance::CURRENT_U) * 1e3,
            current_w_mm_s: n.current_m_s.1 * 1e3,
            current_w_se_mm_s: st.local_se(f, i, nuisance::CURRENT_W) * 1e3,
            turn_s: n.schedule_s.filter(|_| t.schedule.is_step()),
            pump_end_s: n.schedule_s.filter(|_| matches!(t.schedule, Schedule::Logged { .. })),
            measurements: t.obs.len(),
            outliers: f.weights[i].iter().filter(|w| **w == 0.0).count(),
            rms: channel_rms(t, &pred, &f.weights[i]),
            loo_rms: loo[i].clone().unwrap_or_default(),
            warnings: t.warnings.clone(),
            simulated: sampled(g, t, l),
        });
    }
    Ok(out)
}

/// The mean Cramer-Rao standard error of the trials' constant currents, in words.
fn current_note(trials: &[TrialFit]) -> Option<String> {
    if trials.is_empty() {
        return None;
    }
    let n = trials.len() as f64;
    let mu = trials.iter().map(|t| t.current_u_se_mm_s).sum::<f64>() / n;
    let mw = trials.iter().map(|t| t.current_w_se_mm_s).sum::<f64>() / n;
    Some(format!(
        "the constant current of a trial is determined to about {mu:.2} mm/s horizontally and {mw:.2} mm/s \
         vertically (mean standard error, Cramer-Rao)"
    ))
}

/// The displacement (mm) that the filter's random current makes over its correlation time
/// (sigma tau) below which the water counts as still: 0.007 to 0.013 mm on the still-water
/// campaign (heldout-3m, three seeds), 0.23 mm and more on the campaigns with 0.3 to 0.5 mm/s of
/// current (the demo, shallow, shallow-heldout); without video 0.003 mm in still water and 1.2 mm
/// in the demo's wandering 0.5 mm/s (tests/trajectory.rs, `still_water_is_noted`).
const STILL_WATER_MM: f64 = 0.05;

/// Where the filter finds the water still (see [`STILL_WATER_MM`]), the note that the intervals
/// lack the errors the tracker makes alike in every trial (the glide plane's calibration aside, which
/// they hold where the batch kept its covariance), which are then a large part.
pub(super) fn still_water_note(rc: &RandomCurrent) -> Option<String> {
    let moved_mm = rc.sigma_mm_s * rc.time_s;
    (moved_mm < STILL_WATER_MM).then(|| {
        format!(
            "still water: the filter finds a random current of {:.2} mm/s over {:.1} s (it moves the glider \
             {moved_mm:.3} mm), so the trials agree closely and the intervals are narrow; the errors that the \
             tracker makes alike in every trial, other than the glide plane's calibration, are not in them and \
             can be a large part (on glidelab's still-water campaign, three seeds, with the plane's calibration \
             in the intervals, cd_alpha2 came out 0.32 to 0.37 % high, 1.8 to 2.3 standard errors: \
             docs/validation.md)",
            rc.sigma_mm_s, rc.time_s
        )
    })
}

/// Everything a trajectory fit found, as the identification report.
pub(super) struct Found<'a> {
    pub(super) base: &'a Glider,
    pub(super) wing: &'a str,
    pub(super) fit: &'a [usize],
    pub(super) prior: [f64; 12],
    pub(super) start: &'a Start,
    pub(super) fitted: &'a Fitted,
    pub(super) statistics: &'a Statistics,
    pub(super) intervals: &'a Intervals,
    pub(super) loo: &'a [Option<Vec<ChannelRms>>],
    pub(super) skipped: Vec<SkippedTrial>,
    pub(super) seconds: f64,
}

/// What share of each coefficient's variance the glide plane's calibration is (`plane` of the
/// standard errors `se`, both in `names`' order); none where it was not carried in.
pub(super) fn plane_note(names: &[&str], se: &[f64], plane: &[f64]) -> Option<String> {
    let shares: Vec<(&str, f64)> = names
        .iter()
        .zip(se.iter().zip(plane))
        .filter(|(n, _)| COEFFICIENT_NAMES.contains(n))
        .map(|(n, (s, p))| (*n, 100.0 * (p / s.max(f64::MIN_POSITIVE)).powi(2)))
        .collect();
    let what = "the glide plane's calibration (its pose as the board fixes it, shared by every trial, so no \
                jackknife sees it) is";
    if shares.is_empty() {
        None
    } else if shares.iter().all(|(_, pct)| *pct < 1.0) {
        Some(format!("{what} under 1 % of every coefficient's variance"))
    } else {
        let cells: Vec<String> = shares.iter().map(|(n, pct)| format!("{n} {pct:.0} %")).collect();
        Some(format!(
            "{what} this share of each coefficient's variance: {}",
            cells.join(", ")
        ))
    }
}

/// The identification report of a trajectory fit.
pub(super) fn identification(found: Found) -> Result<Identification> {
    let Found {
        base,
        wing,
        fit,
        prior,
        start,
        fitted: f,
        statistics: st,
        intervals: iv,
        loo,
        skipped,
        seconds,
    } = found;
    let names: Vec<&str> = fit.iter().map(|&i| PARAMETER_NAMES[i]).collect();
    let se = crate::stats::standard_errors(&iv.cov);
    let correlation = crate::stats::rows(&crate::stats::correlations(&iv.cov, &se));
    let coefficient = |i: usize| {
        let k = fit.iter().position(|&x| x == i);
        Coefficient::new(
            PARAMETER_NAMES[i],
            k.map(|k| (f.p[k], se[k])),
            iv.quantile,
            start.values[i],
            prior[i],
        )
    };
    let coefficients: Vec<Coefficient> = COEFFICIENT_PARAMETERS.map(coefficient).collect();
    let body: Vec<Coefficient> = BODY_PARAMETERS.map(coefficient).collect();
    let chain: Vec<Coefficient> = CHAIN_PARAMETERS.map(coefficient).collect();
    let intervals: Vec<(f64, f64)> = fit
        .iter()
        .map(|&i| {
            if COEFFICIENT_PARAMETERS.contains(&i) {
                &coefficients[i]
            } else if BODY_PARAMETERS.contains(&i) {
                &body[i - BODY_PARAMETERS.start]
            } else {
                &chain[i - CHAIN_PARAMETERS.start]
            }
        })
        .map(|c| (c.ci_low, c.ci_high))
        .collect();
    let mut undetermined = st.identifiability.notes.clone();
    undetermined.extend(estimate_notes(&names, &correlation, &intervals));
    let mut notes: Vec<String> = iv.note.iter().cloned().collect();
    let plane_se = iv.plane_se.clone().unwrap_or_default();
    notes.extend(plane_note(&names, &se, &plane_se));
    let g_hat = glider_with(base, fit, f.shared());
    let trials = trial_fits(&g_hat, Chain::of(fit, f.shared()), f, st, loo)?;
    notes.extend(current_note(&trials));
    let random_current = f.water.map(|w| RandomCurrent {
        sigma_mm_s: 1e3 * w.sigma_m_s,
        time_s: w.time_s,
        noise_mm: w.noise_m.map(|n| 1e3 * n),
        tracker_mm: w.tracker_m.map(|n| 1e3 * n),
        tracker_time_s: w.tracker_time_s,
    });
    notes.extend(random_current.as_ref().and_then(still_water_note));
    let settings: BTreeSet<String> = f
        .trials
        .iter()
        .map(|t| format!("{:.2}/{:.2}", t.controls.m0_kg * 1e3, t.controls.rp1_m * 1e3))
        .collect();
    Ok(Identification {
        wing: wing.into(),
        coefficients,
        fitted: names.iter().map(|s| s.to_string()).collect(),
        correlation,
        measurements: f.trials.len(),
        settings: settings.len(),
        residual_count: st.used,
        dof: st.dof,
        chi2: st.chi2,
        chi2_per_dof: st.chi2_dof,
        covariance_scaled: false,
        start_method: start.method.into(),
        iterations: f.iterations,
        singular_values: st.identifiability.singular_values.clone(),
        undetermined,
        notes,
        residuals: vec![],
        leave_one_out: vec![],
        loo_rms_speed_pct: None,
        loo_rms_glide_angle_deg: None,
        seconds,
        method: "trajectory".into(),
        interval_method: iv.method.clone(),
        extra_scatter: None,
        trajectory: Some(TrajectoryReport {
            body,
            chain,
            trials,
            skipped,
            outliers: st.outliers,
            crb_se: crate::stats::standard_errors(&st.crb),
            crb_names: names.iter().map(|s| s.to_string()).collect(),
            integration_step_s: STEP_S,
            plane_se,
            random_current,
            averaged_from: vec![],
        }),
    })
}
