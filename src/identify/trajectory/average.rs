//! The trajectory method's two models of the tank's water, and their average as one result:
//! [`CurrentModel`] (which to fit), [`identify_current`] (fits it), [`average`] (combines the
//! two into one [`Identification`], each model's own result kept in
//! [`ModelResult`]s beside it).
//!
//! Output error takes each trial's current as constant; the filter-error method takes it as a
//! random process on top. Neither is the whole truth of a real tank, and on tracked video each
//! missed where the other held: over six wing sets of four campaigns output error's intervals
//! held 26 of 36, the filter's 25, on different wing sets (docs/validation.md; measured with the
//! delete-one-trial jackknife, before the jackknife over settings). When two defensible models give
//! different answers, the difference is part of the uncertainty. The average is an equal-weight
//! model average with Burnham and Anderson's revised unconditional variance (2004, "Multimodel
//! inference: understanding AIC and BIC in model selection", eq. 4; the default of R's MuMIn):
//! each parameter the mean of the two estimates, the covariance the mean of the two covariances
//! plus that of the two estimates about their mean. Equal weights, because the
//! likelihoods cannot weigh them: the filter's is always far higher on thousands of correlated
//! residuals, whichever is the nearer the truth. Where the two agree the average is as narrow as
//! they are; where they differ by d, each standard error grows to cover about d / 2.

use std::time::Instant;

use super::report::{plane_note, still_water_note};
use super::{first_round, identify_from, TrajectoryOptions, TrialRecord};
use crate::artifact::{Coefficient, Identification, ModelResult, SkippedTrial};
use crate::error::Result;
use crate::identify::identifiability::estimate_notes;
use crate::model::GliderFile;

/// The tank's current in the trajectory method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum CurrentModel {
    /// A constant current per trial (output error).
    Constant,
    /// A random current (a Gauss-Markov process per axis, its intensity and correlation time
    /// estimated) on top of the constant one: the filter-error method.
    Random,
    /// Both fitted, and the result their equal-weight average, their difference in its
    /// intervals (the module's comment).
    #[default]
    Averaged,
}

impl CurrentModel {
    /// The name the command line and the reports use.
    pub fn name(self) -> &'static str {
        match self {
            CurrentModel::Constant => "constant",
            CurrentModel::Random => "random",
            CurrentModel::Averaged => "averaged",
        }
    }
}

/// Identifies `wing` from `trials` (as [`identify_trajectory`](super::identify_trajectory)) with
/// the current model `current`; `opts.filter` is set by it. The two models of
/// [`CurrentModel::Averaged`] share the start and the first joint fit (output error in both) and
/// are then fitted side by side: each is parallel over its trials, but not throughout (the
/// water's estimate, the normal equations' solution), and the other fills the gaps.
pub fn identify_current(
    file: &GliderFile,
    wing: &str,
    trials: &[TrialRecord],
    skipped: Vec<SkippedTrial>,
    opts: &TrajectoryOptions,
    current: CurrentModel,
) -> Result<Identification> {
    let started = Instant::now();
    let first = first_round(file, wing, trials, skipped, opts)?;
    match current {
        CurrentModel::Constant => identify_from(&first, false, started),
        CurrentModel::Random => identify_from(&first, true, started),
        CurrentModel::Averaged => {
            let both = rayon::join(
                || identify_from(&first, false, started),
                || identify_from(&first, true, started),
            );
            let mut out = match both {
                (Ok(constant), Ok(random)) => average(constant, random),
                (Ok(one), Err(e)) | (Err(e), Ok(one)) => alone(one, &e),
                (Err(e), Err(_)) => return Err(e),
            };
            out.seconds = started.elapsed().as_secs_f64();
            Ok(out)
        }
    }
}

/// The one current model's result `one` where the other failed with `e`, said so.
fn alone(mut one: Identification, e: &crate::error::Error) -> Identification {
    let model = match one.trajectory.as_ref().and_then(|t| t.random_current) {
        Some(_) => "the filter-error method's",
        None => "output error's",
    };
    one.notes.push(format!(
        "{model} result alone: the other current model could not be fitted, so none was averaged ({})",
        e.chain()
    ));
    one
}

/// The fitted parameters of `id` (coefficients, body, chain) by name, in the order of
/// `id.fitted`.
fn fitted(id: &Identification) -> Vec<&Coefficient> {
    let all: Vec<&Coefficient> = id
        .coefficients
        .iter()
        .chain(id.trajectory.iter().flat_map(|t| t.body.iter().chain(&t.chain)))
        .collect();
    id.fitted
        .iter()
        .filter_map(|n| all.iter().copied().find(|c| &c.name == n))
        .collect()
}

/// The covariance of `id`'s fitted parameters, from their standard errors and correlations.
fn covariance(id: &Identification) -> Vec<Vec<f64>> {
    let se: Vec<f64> = fitted(id).iter().map(|c| c.se).collect();
    (0..se.len())
        .map(|a| (0..se.len()).map(|b| id.correlation[a][b] * se[a] * se[b]).collect())
        .collect()
}

/// The interval's quantile of `id` (the wider of its parameters', where a result mixes them).
fn quantile(id: &Identification) -> f64 {
    fitted(id)
        .iter()
        .filter(|c| c.se > 0.0)
        .map(|c| (c.ci_high - c.value) / c.se)
        .fold(0.0, f64::max)
}

/// One model's result, as the average keeps it.
fn model_result(id: &Identification, current: CurrentModel) -> ModelResult {
    let t = id.trajectory.as_ref();
    ModelResult {
        current: current.name().into(),
        coefficients: id.coefficients.clone(),
        body: t.map(|t| t.body.clone()).unwrap_or_default(),
        chain: t.map(|t| t.chain.clone()).unwrap_or_default(),
        chi2_per_dof: id.chi2_per_dof,
        interval_method: id.interval_method.clone(),
    }
}

/// The equal-weight average of output error's result `constant` and the filter-error method's
/// `random` (the module's comment). The fit's account (trials, residuals, chi^2) is output
/// error's, the random current the filter's; both results are kept in
/// [`TrajectoryReport::averaged_from`](crate::artifact::TrajectoryReport). Where the two fitted
/// different parameters (a trial one of them could not fit changes which the log gives the
/// reference for), output error's result is returned with a note saying so.
pub fn average(constant: Identification, random: Identification) -> Identification {
    let mut out = constant.clone();
    if constant.fitted != random.fitted {
        out.notes.push(format!(
            "output error's result alone: the filter-error method fitted other parameters ({}), so the two \
             current models could not be averaged",
            random.fitted.join(", ")
        ));
        return out;
    }
    let (a, b) = (fitted(&constant), fitted(&random));
    let half: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.5 * (x.value - y.value)).collect();
    let (ca, cb) = (covariance(&constant), covariance(&random));
    let n = half.len();
    let cov: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| 0.5 * (ca[i][j] + cb[i][j]) + half[i] * half[j])
                .collect()
        })
        .collect();
    let se: Vec<f64> = (0..n).map(|i| cov[i][i].sqrt()).collect();
    let q = quantile(&constant).max(quantile(&random));
    let mean: Vec<(String, f64)> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.name.clone(), 0.5 * (x.value + y.value)))
        .collect();
    let set = |c: &mut Coefficient| {
        if let Some(k) = mean.iter().position(|(name, _)| *name == c.name) {
            *c = Coefficient::new(&c.name, Some((mean[k].1, se[k])), q, c.start, c.prior);
        }
    };
    out.coefficients.iter_mut().for_each(set);
    let names: Vec<&str> = a.iter().map(|c| c.name.as_str()).collect();
    let own_note = plane_note(&names, &a.iter().map(|c| c.se).collect::<Vec<_>>(), plane_se(&constant));
    out.notes.retain(|n| Some(n) != own_note.as_ref());
    let plane = averaged_plane(plane_se(&constant), plane_se(&random));
    out.notes.extend(plane_note(&names, &se, &plane));
    if let Some(t) = out.trajectory.as_mut() {
        t.plane_se = plane;
        t.body.iter_mut().chain(t.chain.iter_mut()).for_each(set);
        t.random_current = random.trajectory.as_ref().and_then(|r| r.random_current);
        t.averaged_from = vec![
            model_result(&constant, CurrentModel::Constant),
            model_result(&random, CurrentModel::Random),
        ];
    }
    out.correlation = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| cov[i][j] / (se[i] * se[j]).max(f64::MIN_POSITIVE))
                .collect()
        })
        .collect();
    out.undetermined = undetermined(&constant, &out);
    out.notes.push(difference_note(&a, &b));
    let water = out.trajectory.as_ref().and_then(|t| t.random_current.as_ref());
    out.notes.extend(water.and_then(still_water_note));
    out.notes.extend(skipped_by_one(&constant, &random));
    out.interval_method = format!(
        "the equal-weight average of output error (constant current) and the filter-error method (random \
         current), each with its jackknife (over settings where the trials repeat them, each standard error at \
         least the jackknife over trials'): each parameter the mean of the two, its variance the \
         mean of theirs plus the square of half their difference (Burnham and Anderson 2004); \
         Student's t as the wider of the two ({q:.3}){}",
        if plane_se(&out).is_empty() {
            ""
        } else {
            "; each model's variance includes the glide plane's calibration (its pose moved within its covariance)"
        }
    );
    out
}

/// `id`'s standard errors from the glide plane's calibration (empty where not carried in).
fn plane_se(id: &Identification) -> &[f64] {
    id.trajectory.as_ref().map_or(&[], |t| &t.plane_se)
}

/// The average's standard errors from the glide plane: the root mean square of the two models'
/// (the average's variance holds the mean of theirs); empty unless both carry it.
fn averaged_plane(a: &[f64], b: &[f64]) -> Vec<f64> {
    if a.len() != b.len() {
        return vec![];
    }
    a.iter().zip(b).map(|(x, y)| (0.5 * (x * x + y * y)).sqrt()).collect()
}

/// `averaged`'s statements of what the data cannot determine: `constant`'s about the fit's
/// structure, and those about the estimates made again from the averaged ones.
fn undetermined(constant: &Identification, averaged: &Identification) -> Vec<String> {
    let notes_of = |id: &Identification| {
        let names: Vec<&str> = id.fitted.iter().map(String::as_str).collect();
        let intervals: Vec<(f64, f64)> = fitted(id).iter().map(|c| (c.ci_low, c.ci_high)).collect();
        estimate_notes(&names, &id.correlation, &intervals)
    };
    let own = notes_of(constant);
    let mut out: Vec<String> = constant
        .undetermined
        .iter()
        .filter(|u| !own.contains(u))
        .cloned()
        .collect();
    out.extend(notes_of(averaged));
    out
}

/// The trials that one model left out and the other fitted, named (the average then mixes the
/// two sets of trials).
fn skipped_by_one(constant: &Identification, random: &Identification) -> Vec<String> {
    let skipped = |id: &Identification| -> Vec<SkippedTrial> {
        id.trajectory.iter().flat_map(|t| t.skipped.iter().cloned()).collect()
    };
    let (a, b) = (skipped(constant), skipped(random));
    let only = |these: &[SkippedTrial], those: &[SkippedTrial], who: &str| {
        these
            .iter()
            .filter(|s| !those.iter().any(|o| o.trial_id == s.trial_id))
            .map(|s| format!("only {who} left out {}: {}", s.trial_id, s.reason))
            .collect::<Vec<_>>()
    };
    let mut out = only(&a, &b, "output error");
    out.extend(only(&b, &a, "the filter-error method"));
    out
}

/// Where the two models differ most, in their combined standard errors.
fn difference_note(constant: &[&Coefficient], random: &[&Coefficient]) -> String {
    let (name, z) = constant
        .iter()
        .zip(random)
        .filter(|(x, y)| x.se.hypot(y.se) > 0.0)
        .map(|(x, y)| (x.name.as_str(), (x.value - y.value).abs() / x.se.hypot(y.se)))
        .max_by(|p, q| p.1.total_cmp(&q.1))
        .unwrap_or(("none", 0.0));
    format!(
        "the two current models differ most in {name}, by {z:.2} of their combined standard errors (output error \
         and the filter-error method, each beside the average in the report)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::artifact::TrajectoryReport;

    /// A trajectory result with the first two coefficients fitted at `values` +- `se`, correlated
    /// by `r`.
    fn result(values: [f64; 2], se: [f64; 2], r: f64) -> Identification {
        let names = ["cd0", "cd_alpha2"];
        let coefficients = names
            .iter()
            .zip(values.iter().zip(se))
            .map(|(n, (v, s))| Coefficient::new(n, Some((*v, s)), 2.145, 0.1, 0.1))
            .collect();
        Identification {
            wing: "w".into(),
            coefficients,
            fitted: names.iter().map(|s| s.to_string()).collect(),
            correlation: vec![vec![1.0, r], vec![r, 1.0]],
            trajectory: Some(TrajectoryReport {
                body: vec![],
                chain: vec![],
                trials: vec![],
                skipped: vec![],
                outliers: 0,
                crb_se: vec![],
                crb_names: vec![],
                integration_step_s: 0.002,
                plane_se: vec![],
                random_current: None,
                averaged_from: vec![],
            }),
            ..Default::default()
        }
    }

    #[test]
    fn the_average_is_the_mean_and_its_variance_holds_the_spread() {
        let a = result([0.120, 3.00], [0.001, 0.02], 0.5);
        let b = result([0.124, 3.00], [0.002, 0.02], -0.5);
        let m = average(a, b);
        let cd0 = &m.coefficients[0];
        // sqrt((1e-6 + 4e-6) / 2 + 0.002^2) = sqrt(6.5e-6).
        assert!((cd0.value - 0.122).abs() < 1e-12 && (cd0.se - 6.5e-6f64.sqrt()).abs() < 1e-12);
        assert!((cd0.ci_high - cd0.value - 2.145 * cd0.se).abs() < 1e-12);
        // Equal estimates: the mean of the variances, and of the covariances, (0.5 * 0.001 * 0.02
        // - 0.5 * 0.002 * 0.02) / 2 = -5e-6 (the spread adds nothing where one estimate agrees).
        let cda2 = &m.coefficients[1];
        assert!((cda2.value - 3.0).abs() < 1e-12 && (cda2.se - 0.02).abs() < 1e-12);
        let r = -5e-6 / (cd0.se * cda2.se);
        assert!((m.correlation[0][1] - r).abs() < 1e-12 && (m.correlation[1][1] - 1.0).abs() < 1e-12);
        let members = &m.trajectory.as_ref().unwrap().averaged_from;
        assert_eq!(members.len(), 2);
        assert_eq!(
            (members[0].current.as_str(), members[1].coefficients[0].value),
            ("constant", 0.124)
        );
        assert!(m.notes.iter().any(|n| n.contains("cd0, by 1.79")), "{:?}", m.notes);
    }

    #[test]
    fn one_model_alone_says_why_and_trials_one_left_out_are_named() {
        let a = result([0.120, 3.00], [0.001, 0.02], 0.0);
        let e = crate::error::Error::parameter("water", "the filter diverged");
        let one = alone(a.clone(), &e);
        assert_eq!(one.coefficients, a.coefficients);
        assert!(one.notes[0].starts_with("output error's result alone") && one.notes[0].contains("diverged"));
        let mut b = a.clone();
        b.trajectory.as_mut().unwrap().skipped.push(SkippedTrial {
            trial_id: "t3".into(),
            reason: "innovations diverge".into(),
        });
        let m = average(a, b);
        assert!(m
            .notes
            .contains(&"only the filter-error method left out t3: innovations diverge".to_string()));
    }

    #[test]
    fn results_of_other_parameters_are_not_averaged() {
        let a = result([0.120, 3.00], [0.001, 0.02], 0.0);
        let mut b = result([0.124, 3.00], [0.002, 0.02], 0.0);
        b.fitted.push("plane_scale".into());
        let m = average(a.clone(), b);
        assert_eq!(m.coefficients, a.coefficients);
        assert!(m.notes.iter().any(|n| n.contains("could not be averaged")));
    }
}
