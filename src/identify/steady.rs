//! The steady method: the coefficients of a wing set from steady glides, by output error on the
//! steady solver's predictions ([`identify`]), started from the equation-error estimate
//! ([`equation_error`]), with per-channel extra scatter (`super::scatter`) and a delete-one-trial
//! jackknife (`jackknife`) for honest intervals. Principal types: [`IdentifyOptions`] in,
//! [`Identification`] out; the residual model is the argmin problem `Problem`, solved by
//! Gauss-Newton with a line search.

use std::collections::BTreeMap;
use std::time::Instant;

use argmin::core::{Executor, Jacobian, Operator, State};
use argmin::solver::gaussnewton::GaussNewtonLS;
use argmin::solver::linesearch::{condition::ArmijoCondition, BacktrackingLineSearch};
use nalgebra::{DMatrix, DVector};

use super::identifiability::{estimate_notes, Identifiability};
use super::scatter::{channel_dof, channel_scatter, with_scatter};
use super::Measurement;
use crate::artifact::{Coefficient, Identification, LeaveOneOut, TrialResidual};
use crate::error::{Error, Result};
use crate::model::{solve_steady, Controls, Glider, GliderFile, Wing, COEFFICIENT_NAMES};
use crate::stats::{t975, Z975};

/// Options of the steady method's fit.
#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    /// Indices into [`crate::model::COEFFICIENT_NAMES`] of the coefficients to fit.
    pub fit: Vec<usize>,
    /// Predict each setting from a fit without it.
    pub leave_one_out: bool,
    /// Bound the standard errors from below by a delete-one-trial jackknife.
    pub jackknife: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            fit: (0..6).collect(),
            leave_one_out: true,
            jackknife: true,
        }
    }
}

/// The residual model: the steady solver at each measurement's controls.
struct Problem<'a> {
    base: Glider,
    fit: &'a [usize],
    data: &'a [Measurement],
}

/// What a failed prediction contributes to each residual (a wall the line search backs off from).
const NO_GLIDE: f64 = 1e4;

impl Problem<'_> {
    fn glider(&self, p: &[f64]) -> Glider {
        let mut a = self.base.wing.to_array();
        for (k, &i) in self.fit.iter().enumerate() {
            a[i] = p[k];
        }
        Glider {
            wing: Wing::from_array(a),
            ..self.base
        }
    }
    fn count(&self) -> usize {
        self.data.iter().map(Measurement::values).sum()
    }
    /// Predicted (V, theta_g deg, theta deg) per measurement; None where no glide exists.
    fn predict(&self, p: &[f64]) -> Vec<Option<(f64, f64, f64)>> {
        let g = self.glider(p);
        self.data
            .iter()
            .map(|m| {
                solve_steady(&g, m.controls)
                    .preferred()
                    .map(|s| (s.speed_m_s, s.glide_angle_rad.to_degrees(), s.pitch_rad.to_degrees()))
            })
            .collect()
    }
    fn residuals(&self, p: &[f64]) -> DVector<f64> {
        let mut r = Vec::with_capacity(self.count());
        for (m, pr) in self.data.iter().zip(self.predict(p)) {
            match pr {
                Some((v, g, th)) => {
                    r.push((v - m.speed_m_s) / m.speed_se_m_s);
                    r.push((g - m.glide_angle_deg) / m.glide_angle_se_deg);
                    if let Some((pm, ps)) = m.pitch {
                        r.push((th - pm) / ps);
                    }
                }
                None => {
                    r.push(NO_GLIDE);
                    r.push(NO_GLIDE);
                    if m.pitch.is_some() {
                        r.push(NO_GLIDE);
                    }
                }
            }
        }
        DVector::from_vec(r)
    }
    fn jacobian(&self, p: &[f64]) -> DMatrix<f64> {
        let n = self.count();
        let mut j = DMatrix::zeros(n, p.len());
        for k in 0..p.len() {
            let h = 1e-6 * p[k].abs().max(1e-2);
            let (mut a, mut b) = (p.to_vec(), p.to_vec());
            a[k] += h;
            b[k] -= h;
            let d = (self.residuals(&a) - self.residuals(&b)) / (2.0 * h);
            j.set_column(k, &d);
        }
        j
    }
}

impl Operator for Problem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &Self::Param) -> std::result::Result<Self::Output, argmin::core::Error> {
        Ok(self.residuals(p.as_slice()))
    }
}

impl Jacobian for Problem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &Self::Param) -> std::result::Result<Self::Jacobian, argmin::core::Error> {
        Ok(Problem::jacobian(self, p.as_slice()))
    }
}

/// The steady method's Jacobian at the glider `g` itself, whitened: one row per measured value of
/// `data` (speed, glide angle and, where measured, pitch), d(predicted value)/d(coefficient) over
/// the value's standard error, one column per coefficient of `fit`. Its J^T J is the Fisher
/// information the fit would have from these measurements, which `glidelab plan` adds up over
/// candidate trials. None where the steady solver finds no glide for some measurement.
pub(crate) fn whitened_jacobian(g: &Glider, fit: &[usize], data: &[Measurement]) -> Option<DMatrix<f64>> {
    let (problem, p) = at_glider(g, fit, data)?;
    Some(problem.jacobian(&p))
}

/// The residual model of `data` and the parameters of `g` itself, where `g` predicts every glide.
fn at_glider<'a>(g: &Glider, fit: &'a [usize], data: &'a [Measurement]) -> Option<(Problem<'a>, Vec<f64>)> {
    let problem = Problem { base: *g, fit, data };
    let p: Vec<f64> = fit.iter().map(|&i| g.wing.to_array()[i]).collect();
    problem.predict(&p).iter().all(Option::is_some).then_some((problem, p))
}

/// The extra scatter per channel (speed m/s, glide angle deg, pitch deg) that `identify` would
/// add to the standard errors of `data` with the coefficients of `g` (the Paule-Mandel random
/// effect of `super::scatter`, from the residuals against `g`'s predictions); zeros where `g`
/// cannot predict every measurement.
pub fn residual_scatter(g: &Glider, fit: &[usize], data: &[Measurement]) -> [f64; 3] {
    at_glider(g, fit, data).map_or([0.0; 3], |(problem, p)| {
        channel_scatter(data, &problem.residuals(&p), fit.len())
    })
}

/// One glide with pitch as the equation-error estimate sees it: its angle of attack (rad) and the
/// drag, lift and moment coefficients the force and moment balances imply.
struct PolarPoint {
    alpha: f64,
    cd: f64,
    cl: f64,
    cm: f64,
}

/// Equation-error estimate of the fitted coefficients (docs/model.md), from the measurements with pitch.
/// Returns None when too few measurements have pitch or a design is singular.
pub fn equation_error(base: &Glider, fit: &[usize], data: &[Measurement]) -> Option<[f64; 6]> {
    let with: Vec<&Measurement> = data.iter().filter(|m| m.pitch.is_some()).collect();
    if with.len() < 2 {
        return None;
    }
    let g = base.env.gravity_m_s2;
    let hrs = base.half_rho_s();
    let mut coef = base.wing.to_array();
    // Per measurement: alpha and the three coefficients it implies.
    let rows: Vec<PolarPoint> = with
        .iter()
        .filter_map(|m| Some((m, m.pitch?.0)))
        .map(|(m, pitch_deg)| {
            let theta = pitch_deg.to_radians();
            let tg = m.glide_angle_deg.to_radians();
            let alpha = theta - tg;
            let q = hrs * m.speed_m_s * m.speed_m_s;
            let m0 = m.controls.m0_kg;
            let cd = -m0 * g * tg.sin() / q;
            let cl = m0 * g * tg.cos() / q;
            let (v1, v3) = (m.speed_m_s * alpha.cos(), m.speed_m_s * alpha.sin());
            let moment = g * base.gravity_moment_arm(theta, m.controls) - base.munk_moment(v1, v3);
            PolarPoint {
                alpha,
                cd,
                cl,
                cm: moment / q,
            }
        })
        .collect();
    // Each polar y = c0 + c1 x(alpha), fitted for its coefficients in `fit`, the others held.
    type Regressor = fn(&PolarPoint) -> (f64, f64);
    let groups: [(usize, usize, Regressor); 3] = [
        (0, 1, |r| (r.alpha * r.alpha, r.cd)),
        (2, 3, |r| (r.alpha, r.cl)),
        (4, 5, |r| (r.alpha, r.cm)),
    ];
    for (i0, i1, xy) in groups {
        let (f0, f1) = (fit.contains(&i0), fit.contains(&i1));
        if !f0 && !f1 {
            continue;
        }
        let pts: Vec<(f64, f64)> = rows.iter().map(xy).collect();
        match (f0, f1) {
            (true, true) => {
                let x = DMatrix::from_fn(pts.len(), 2, |r, c| if c == 0 { 1.0 } else { pts[r].0 });
                let y = DVector::from_iterator(pts.len(), pts.iter().map(|p| p.1));
                let sol = x.clone().svd(true, true).solve(&y, 1e-12).ok()?;
                let sv = x.svd(false, false).singular_values;
                if sv.min() < 1e-9 * sv.max() {
                    return None;
                }
                coef[i0] = sol[0];
                coef[i1] = sol[1];
            }
            (true, false) => coef[i0] = pts.iter().map(|p| p.1 - coef[i1] * p.0).sum::<f64>() / pts.len() as f64,
            (false, true) => {
                let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
                if sxx <= 0.0 {
                    return None;
                }
                coef[i1] = pts.iter().map(|p| p.0 * (p.1 - coef[i0])).sum::<f64>() / sxx;
            }
            (false, false) => {}
        }
    }
    Some(coef)
}

/// Rounds of re-estimating each channel's extra scatter and refitting (it settles in two or three).
const SCATTER_ROUNDS: usize = 6;

struct Fit {
    p: Vec<f64>,
    iterations: u64,
}

fn fit_once(base: &Glider, fit: &[usize], data: &[Measurement], start: &[f64]) -> Result<Fit> {
    let problem = Problem { base: *base, fit, data };
    let ls = BacktrackingLineSearch::new(ArmijoCondition::new(1e-4).map_err(|e| Error::input(e.to_string()))?);
    let solver = GaussNewtonLS::new(ls)
        .with_tolerance(1e-13)
        .map_err(|e| Error::input(e.to_string()))?;
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(DVector::from_column_slice(start)).max_iters(60))
        .run()
        .map_err(|e| Error::numerical(format!("the least-squares fit failed: {e}")))?;
    let state = res.state();
    let p = state
        .get_best_param()
        .or(state.get_param())
        .cloned()
        .ok_or_else(|| Error::numerical("the fit returned no parameters"))?;
    Ok(Fit {
        p: p.as_slice().to_vec(),
        iterations: state.get_iter(),
    })
}

fn setting_key(c: &Controls) -> String {
    format!("m0={:.2}g rp1={:.2}mm", c.m0_kg * 1e3, c.rp1_m * 1e3)
}

/// Delete-one-trial jackknife standard errors of the fit `p` (each deletion refitted from `p`)
/// and the number of trials; None with fewer than 4 trials or where a deletion cannot be fitted.
fn jackknife(base: &Glider, fit: &[usize], data: &[Measurement], p: &[f64]) -> Option<(Vec<f64>, usize)> {
    let trials: std::collections::BTreeSet<&str> = data.iter().map(Measurement::trial).collect();
    let n = trials.len();
    if n < 4 {
        return None;
    }
    let mut fits = Vec::with_capacity(n);
    for t in &trials {
        let rest: Vec<Measurement> = data.iter().filter(|m| m.trial() != *t).cloned().collect();
        let f = fit_once(base, fit, &rest, p).ok()?;
        let problem = Problem {
            base: *base,
            fit,
            data: &rest,
        };
        if problem.predict(&f.p).iter().any(Option::is_none) {
            return None;
        }
        fits.push(f.p);
    }
    let se = (0..fit.len())
        .map(|k| {
            let mean = fits.iter().map(|f| f[k]).sum::<f64>() / n as f64;
            ((n - 1) as f64 / n as f64 * fits.iter().map(|f| (f[k] - mean).powi(2)).sum::<f64>()).sqrt()
        })
        .collect();
    Some((se, n))
}

/// Identifies the chosen coefficients of `wing` from the measurements: the data checked, the
/// starting point, the fit with each channel's extra scatter, what the data determine, the
/// standard errors (bounded below by the jackknife), and the report, one function each.
pub fn identify(file: &GliderFile, wing: &str, data: &[Measurement], opts: &IdentifyOptions) -> Result<Identification> {
    let started = Instant::now();
    let base = file.glider(wing)?;
    let fit = &opts.fit;
    let prior = base.wing.to_array();
    let (settings, n_res) = check_data(wing, data, fit)?;
    let (start_method, p0) = starting_point(&base, fit, data, wing)?;
    let raw = data;
    let (f, scatter) = fit_with_scatter(&base, fit, raw, &p0)?;
    let data = &with_scatter(raw, &scatter);
    let problem = Problem { base, fit, data };
    let pred = problem.predict(&f.p);
    if let Some(i) = pred.iter().position(Option::is_none) {
        return Err(Error::input(format!(
            "wing {wing}: the fit ended where {} has no steady glide; the data cannot support this fit",
            data[i].id
        )));
    }
    let r = problem.residuals(&f.p);
    let chi2 = r.norm_squared();
    let dof = n_res - fit.len();
    let chi2_dof = chi2 / dof as f64;
    let j = problem.jacobian(&f.p);
    let names: Vec<&str> = fit.iter().map(|&i| COEFFICIENT_NAMES[i]).collect();
    let ident = identifiability(&j, fit, &names, wing)?;
    let (sv, mut undetermined) = (ident.singular_values, ident.notes);
    let jtj = j.transpose() * &j;
    let cov0 = jtj
        .try_inverse()
        .ok_or_else(|| Error::numerical(format!("wing {wing}: the normal matrix is singular")))?;
    let scaled = chi2_dof > 1.0;
    let cov = if scaled { cov0 * chi2_dof } else { cov0 };
    // Where a channel's scatter was estimated from the residuals, the quantile carries its
    // degrees of freedom (the fewest of the channels estimated so).
    let rescaled_dof = (0..3)
        .filter(|&c| scatter[c] > 0.0)
        .map(|c| channel_dof(raw, c, fit.len()))
        .min();
    let q = match rescaled_dof {
        Some(d) => t975(d.min(dof)),
        None if scaled => t975(dof),
        None => Z975,
    };
    let errors = bounded_errors(&base, fit, data, &f.p, &cov, q, opts.jackknife);
    let correlation = crate::stats::rows(&crate::stats::correlations(&errors.cov, &errors.se));
    let start_full: [f64; 6] = {
        let mut a = prior;
        for (k, &i) in fit.iter().enumerate() {
            a[i] = p0[k];
        }
        a
    };
    let coefficients: Vec<Coefficient> = (0..6)
        .map(|i| {
            let k = fit.iter().position(|&x| x == i);
            Coefficient::new(
                COEFFICIENT_NAMES[i],
                k.map(|k| (f.p[k], errors.se[k])),
                k.map_or(q, |k| errors.quantiles[k]),
                start_full[i],
                prior[i],
            )
        })
        .collect();
    let intervals: Vec<(f64, f64)> = coefficients
        .iter()
        .filter(|c| c.fitted)
        .map(|c| (c.ci_low, c.ci_high))
        .collect();
    undetermined.extend(estimate_notes(&names, &correlation, &intervals));
    let residuals = trial_residuals(data, &pred);
    let loo = if opts.leave_one_out && settings.len() >= 3 {
        leave_one_setting_out(&base, fit, data, &f.p, &settings, wing)
    } else {
        Vec::new()
    };
    let rms = |v: Vec<f64>| (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt());
    let method = Intervals {
        scatter,
        rescaled_dof,
        scaled,
        chi2_dof,
        dof,
    };
    Ok(Identification {
        wing: wing.into(),
        coefficients,
        fitted: fit.iter().map(|&i| COEFFICIENT_NAMES[i].to_string()).collect(),
        correlation,
        measurements: data.len(),
        settings: settings.len(),
        residual_count: n_res,
        dof,
        chi2,
        chi2_per_dof: chi2_dof,
        covariance_scaled: scaled,
        start_method,
        iterations: f.iterations,
        singular_values: sv,
        undetermined,
        notes: Vec::new(),
        loo_rms_speed_pct: rms(loo.iter().map(|l| l.speed_error_pct).collect()),
        loo_rms_glide_angle_deg: rms(loo.iter().map(|l| l.glide_angle_error_deg).collect()),
        leave_one_out: loo,
        residuals,
        seconds: started.elapsed().as_secs_f64(),
        method: "steady".into(),
        interval_method: method.describe() + &errors.note,
        extra_scatter: Some(scatter),
        trajectory: None,
    })
}

/// The settings of `data` (with their glides' counts) and the number of measured values; an
/// error where they are too few for the coefficients `fit`, or where one m0 leaves the force
/// coefficients inseparable from the moment.
fn check_data(wing: &str, data: &[Measurement], fit: &[usize]) -> Result<(BTreeMap<String, usize>, usize)> {
    let settings: BTreeMap<String, usize> = data.iter().fold(BTreeMap::new(), |mut m, d| {
        *m.entry(setting_key(&d.controls)).or_insert(0) += 1;
        m
    });
    let n_res: usize = data.iter().map(Measurement::values).sum();
    if data.is_empty() {
        return Err(Error::input(format!("wing {wing}: no steady glides to fit")));
    }
    if settings.len() < 2 || n_res <= fit.len() {
        return Err(Error::input(format!(
            "wing {wing}: too few settings: {} steady glides at {} control setting(s) give {n_res} measured values \
             for {} coefficients",
            data.len(),
            settings.len(),
            fit.len()
        )));
    }
    let m0s: Vec<f64> = data.iter().map(|d| d.controls.m0_kg).collect();
    let single_m0 = m0s.iter().all(|m| (m - m0s[0]).abs() < 1e-6);
    let forces = fit.iter().any(|&i| i < 4);
    if single_m0 && forces {
        return Err(Error::input(format!(
            "wing {wing}: every glide has the same net buoyancy m0 = {:.1} g; with one m0 the drag and lift polars \
                cannot be \
             told apart from the moment, so the campaign needs a second m0 (or fit only cm0 and cm_alpha)",
            m0s[0] * 1e3
        )));
    }
    Ok((settings, n_res))
}

/// The start: equation error where pitch was measured, else the file's values; the first the
/// solver can predict every glide from, with its name.
fn starting_point(base: &Glider, fit: &[usize], data: &[Measurement], wing: &str) -> Result<(String, Vec<f64>)> {
    let prior = base.wing.to_array();
    let problem = Problem { base: *base, fit, data };
    let pick = |a: &[f64; 6]| fit.iter().map(|&i| a[i]).collect::<Vec<f64>>();
    let mut candidates: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(a) = equation_error(base, fit, data) {
        candidates.push(("equation error".into(), pick(&a)));
    }
    candidates.push(("glider file".into(), pick(&prior)));
    for (name, p) in candidates {
        if problem.predict(&p).iter().all(Option::is_some) {
            return Ok((name, p));
        }
    }
    let bad: Vec<String> = problem
        .predict(&pick(&prior))
        .iter()
        .zip(data)
        .filter(|(p, _)| p.is_none())
        .map(|(_, d)| format!("{} ({})", d.id, setting_key(&d.controls)))
        .collect();
    Err(Error::input(format!(
        "wing {wing}: the steady solver finds no glide at the controls of {} for the starting coefficients \
         (equation error or the file's)",
        bad.join(", ")
    )))
}

/// The fit from `p0` with variance components: speed, glide angle and pitch each get their own
/// extra scatter. A slow current moves a segment's speed and glide angle by more than the
/// segment's own standard errors say, by about as much in a long segment as in a short one, and
/// not its pitch; one common chi^2 scale would be right for none of them. Returns the fit and the
/// scatter (speed m/s, glide angle and pitch deg).
fn fit_with_scatter(base: &Glider, fit: &[usize], raw: &[Measurement], p0: &[f64]) -> Result<(Fit, [f64; 3])> {
    let mut f = fit_once(base, fit, raw, p0)?;
    let mut scatter = [0.0; 3];
    for _ in 0..SCATTER_ROUNDS {
        let z = Problem {
            base: *base,
            fit,
            data: raw,
        }
        .residuals(&f.p);
        let new = channel_scatter(raw, &z, fit.len());
        let done = new.iter().zip(&scatter).all(|(a, b)| (a - b).abs() <= 1e-3 * a.max(*b));
        scatter = new;
        if done {
            break;
        }
        f = fit_once(base, fit, &with_scatter(raw, &scatter), &f.p)?;
    }
    Ok((f, scatter))
}

/// Identifiability: the singular values of the Jacobian `j` with unit-length columns, in words;
/// an error where a coefficient does not matter at all or the data cannot support the fit.
fn identifiability(j: &DMatrix<f64>, fit: &[usize], names: &[&str], wing: &str) -> Result<Identifiability> {
    let norms: Vec<f64> = (0..fit.len()).map(|k| j.column(k).norm()).collect();
    if let Some(k) = norms.iter().position(|n| !(*n > 0.0)) {
        return Err(Error::input(format!(
            "wing {wing}: the measurements do not depend on {} at all",
            COEFFICIENT_NAMES[fit[k]]
        )));
    }
    let js = DMatrix::from_fn(j.nrows(), j.ncols(), |r, c| j[(r, c)] / norms[c]);
    let svd = js.svd(false, true);
    let vt = svd
        .v_t
        .as_ref()
        .ok_or_else(|| Error::numerical(format!("wing {wing}: the singular value decomposition gave no V^T")))?;
    let ident = Identifiability::from_svd(names, svd.singular_values.as_slice(), vt);
    if ident.singular {
        return Err(Error::input(format!(
            "wing {wing}: the data cannot support this fit: {}",
            ident.notes.join("; ")
        )));
    }
    Ok(ident)
}

/// The standard errors reported: the model's, bounded from below by the jackknife's.
struct Errors {
    se: Vec<f64>,
    /// Each coefficient's quantile (the jackknife's t where it is larger).
    quantiles: Vec<f64>,
    /// The covariance with those standard errors and the model's correlations.
    cov: DMatrix<f64>,
    /// Where the jackknife is larger, in words ("" where nowhere).
    note: String,
}

/// The segments of one trial share its current, and a handful of segments estimate their extra
/// scatter poorly: a delete-one-trial jackknife bounds the model's standard errors (from `cov`,
/// quantile `q`) from below.
fn bounded_errors(
    base: &Glider,
    fit: &[usize],
    data: &[Measurement],
    p: &[f64],
    cov: &DMatrix<f64>,
    q: f64,
    with_jackknife: bool,
) -> Errors {
    let se_model = crate::stats::standard_errors(cov);
    let jack = if with_jackknife {
        jackknife(base, fit, data, p)
    } else {
        None
    };
    let mut se = se_model.clone();
    let mut quantiles = vec![q; fit.len()];
    let mut note = String::new();
    if let Some((jse, trials)) = &jack {
        let mut larger = Vec::new();
        for k in 0..fit.len() {
            if jse[k] > se[k] {
                se[k] = jse[k];
                quantiles[k] = t975(trials - 1);
                larger.push(COEFFICIENT_NAMES[fit[k]]);
            }
        }
        if !larger.is_empty() {
            note = format!(
                "; the delete-one-trial jackknife over {trials} trials (t with {} dof) where larger: {}",
                trials - 1,
                larger.join(", ")
            );
        }
    }
    let cov = DMatrix::from_fn(fit.len(), fit.len(), |a, b| {
        cov[(a, b)] / (se_model[a] * se_model[b]) * se[a] * se[b]
    });
    Errors {
        se,
        quantiles,
        cov,
        note,
    }
}

/// Each glide's measured and predicted speed, glide angle and pitch, and their z-scores.
fn trial_residuals(data: &[Measurement], pred: &[Option<(f64, f64, f64)>]) -> Vec<TrialResidual> {
    data.iter()
        .zip(pred)
        .filter_map(|(m, p)| Some((m, (*p)?)))
        .map(|(m, (v, g, th))| TrialResidual {
            id: m.id.clone(),
            m0_kg: m.controls.m0_kg,
            rp1_m: m.controls.rp1_m,
            speed_m_s: m.speed_m_s,
            speed_pred_m_s: v,
            glide_angle_deg: m.glide_angle_deg,
            glide_angle_pred_deg: g,
            pitch_deg: m.pitch.map(|p| p.0),
            pitch_pred_deg: th,
            speed_z: (m.speed_m_s - v) / m.speed_se_m_s,
            glide_angle_z: (m.glide_angle_deg - g) / m.glide_angle_se_deg,
            pitch_z: m.pitch.map(|(pm, ps)| (pm - th) / ps),
        })
        .collect()
}

/// Each setting left out in turn, refitted from `p` without it, and its mean speed and glide
/// angle predicted.
fn leave_one_setting_out(
    base: &Glider,
    fit: &[usize],
    data: &[Measurement],
    p: &[f64],
    settings: &BTreeMap<String, usize>,
    wing: &str,
) -> Vec<LeaveOneOut> {
    let mut loo = Vec::new();
    for key in settings.keys() {
        let rest: Vec<Measurement> = data
            .iter()
            .filter(|d| &setting_key(&d.controls) != key)
            .cloned()
            .collect();
        let held: Vec<&Measurement> = data.iter().filter(|d| &setting_key(&d.controls) == key).collect();
        let n_rest: usize = rest.iter().map(Measurement::values).sum();
        if n_rest <= fit.len() {
            continue;
        }
        let Ok(fr) = fit_once(base, fit, &rest, p) else {
            continue;
        };
        let pr = Problem {
            base: *base,
            fit,
            data: &rest,
        };
        let g = pr.glider(&fr.p);
        let Some(s) = solve_steady(&g, held[0].controls).preferred().copied() else {
            continue;
        };
        let mv = held.iter().map(|h| h.speed_m_s).sum::<f64>() / held.len() as f64;
        let mg = held.iter().map(|h| h.glide_angle_deg).sum::<f64>() / held.len() as f64;
        loo.push(LeaveOneOut {
            setting: format!("{wing} {key}"),
            speed_error_pct: 100.0 * (s.speed_m_s / mv - 1.0),
            glide_angle_error_deg: s.glide_angle_rad.to_degrees() - mg,
        });
    }
    loo
}

/// How the intervals were found, for the report's `interval_method`.
struct Intervals {
    scatter: [f64; 3],
    rescaled_dof: Option<usize>,
    scaled: bool,
    chi2_dof: f64,
    dof: usize,
}

impl Intervals {
    fn describe(&self) -> String {
        let Intervals {
            scatter,
            rescaled_dof,
            scaled,
            chi2_dof,
            dof,
        } = *self;
        match (rescaled_dof, scaled) {
            (Some(d), _) => format!(
                "(J^T J)^-1 with a scatter estimated from the residuals added to the segments' standard errors \
                 (speed {:.2} mm/s, glide angle {:.3} deg, pitch {:.3} deg){}, Student's t with {} dof",
                1e3 * scatter[0],
                scatter[1],
                scatter[2],
                if scaled {
                    format!(" and by chi^2/dof = {chi2_dof:.2}")
                } else {
                    String::new()
                },
                d.min(dof)
            ),
            (None, true) => format!("(J^T J)^-1 scaled by chi^2/dof = {chi2_dof:.2}, Student's t with {dof} dof"),
            (None, false) => "(J^T J)^-1 from the segments' standard errors, normal quantile".into(),
        }
    }
}
