//! Identifying the hydrodynamic coefficients of a wing set from steady glides: `glidelab identify`.
//!
//! 1. **Start** (model.md, equation error): where pitch was measured, alpha = theta - theta_g gives
//!    per trial C_D = -m0 g sin(theta_g) / Q, C_L = m0 g cos(theta_g) / Q and, from the moment
//!    balance, C_M; the polars follow by linear least squares. Without pitch the file's values start.
//! 2. **Output error**: Gauss-Newton with a backtracking line search (argmin) on the residuals
//!    (measured - predicted) / standard error of V, theta_g and, where measured, theta; predictions
//!    from the steady solver, the Jacobian by central finite differences of the solver (whose roots
//!    are polished to machine precision, so a relative step of 1e-6 gives about nine digits).
//! 3. **Uncertainty**: covariance (J^T J)^-1, scaled by chi^2 per degree of freedom when that exceeds
//!    one (the scatter then says the standard errors were too small: currents, model error);
//!    95 % intervals with Student's t; correlations; the singular values of the Jacobian with
//!    equilibrated columns say which combinations the data cannot determine.
//! 4. **Leave one setting out**: refit without each control setting and predict it.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use argmin::core::{Executor, Jacobian, Operator, State};
use argmin::solver::gaussnewton::GaussNewtonLS;
use argmin::solver::linesearch::{condition::ArmijoCondition, BacktrackingLineSearch};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::model::{solve_steady, Controls, Glider, GliderFile, Wing, COEFFICIENT_NAMES};
use crate::table;

/// One steady glide as measured.
#[derive(Debug, Clone, Serialize)]
pub struct Measurement {
    pub id: String,
    pub controls: Controls,
    pub speed_m_s: f64,
    pub speed_se_m_s: f64,
    pub glide_angle_deg: f64,
    pub glide_angle_se_deg: f64,
    /// Pitch and its standard error (deg), where measured.
    pub pitch: Option<(f64, f64)>,
}

/// Where the pitch comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PitchSource {
    /// The video's, else the log's.
    Any,
    Video,
    Log,
    None,
}

/// Reads the steady glides of one wing set from segments.csv (rows with steady = true) or from
/// summary.csv (means over repeats; the standard error is the standard deviation over the root of
/// the count, pooled over settings where a setting has a single repeat).
pub fn load_measurements(path: &Path, wing: &str, pitch: PitchSource) -> Result<Vec<Measurement>> {
    let df = table::read_frame(path)?;
    let e = |err: Error| Error::file(path, err.to_string());
    let wings = table::column_str(&df, "wing").map_err(e)?;
    let phase = if df.column("phase").is_ok() { table::column_str(&df, "phase").map_err(e)? } else { vec![None; wings.len()] };
    let m0 = table::column_f64(&df, "m0_kg").map_err(e)?;
    let rp1 = table::column_f64(&df, "rp1_m").map_err(e)?;
    let f = |n: &str| -> Result<Vec<Option<f64>>> {
        if df.column(n).is_ok() { table::column_f64(&df, n).map_err(|er| Error::file(path, er.to_string())) } else { Ok(vec![None; wings.len()]) }
    };
    let mut out = Vec::new();
    if df.column("speed_m_s_mean").is_ok() {
        let n = table::column_i64(&df, "n").map_err(e)?;
        let (v, vsd, g, gsd) = (f("speed_m_s_mean")?, f("speed_m_s_sd")?, f("glide_angle_deg_mean")?, f("glide_angle_deg_sd")?);
        let (p, psd, lp, lpsd) = (f("pitch_deg_mean")?, f("pitch_deg_sd")?, f("log_pitch_deg_mean")?, f("log_pitch_deg_sd")?);
        // Pooled relative spreads for settings with one repeat.
        let pool = |m: &[Option<f64>], sd: &[Option<f64>], rel: bool| -> Option<f64> {
            let v: Vec<f64> = (0..m.len())
                .filter(|&i| n[i].unwrap_or(0) >= 2 && wings[i].as_deref() == Some(wing))
                .filter_map(|i| Some(if rel { sd[i]? / m[i]?.abs() } else { sd[i]? }))
                .filter(|x| x.is_finite())
                .collect();
            (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
        };
        let (pv, pg, pp, plp) = (pool(&v, &vsd, true), pool(&g, &gsd, false), pool(&p, &psd, false), pool(&lp, &lpsd, false));
        for i in 0..wings.len() {
            if wings[i].as_deref() != Some(wing) {
                continue;
            }
            let k = n[i].unwrap_or(0).max(1) as f64;
            let line = i + 2;
            let (Some(m0i), Some(r), Some(vi), Some(gi)) = (m0[i], rp1[i], v[i], g[i]) else {
                return Err(Error::file(path, format!("line {line}: m0_kg, rp1_m, speed_m_s_mean and glide_angle_deg_mean are needed")));
            };
            let sd = |s: Option<f64>, pooled: Option<f64>, scale: f64| s.filter(|x| k >= 2.0 && x.is_finite()).or(pooled.map(|p| p * scale));
            let (Some(sv), Some(sg)) = (sd(vsd[i], pv, vi.abs()), sd(gsd[i], pg, 1.0)) else {
                return Err(Error::file(path, format!("line {line}: a single repeat and no other setting to pool a standard deviation from")));
            };
            let video = p[i].zip(sd(psd[i], pp, 1.0));
            let logp = lp[i].zip(sd(lpsd[i], plp, 1.0));
            out.push(Measurement {
                id: format!("{wing} m0={:.1}g rp1={:.1}mm", m0i * 1e3, r * 1e3),
                controls: Controls { m0_kg: m0i, rp1_m: r },
                speed_m_s: vi,
                speed_se_m_s: sv / k.sqrt(),
                glide_angle_deg: gi,
                glide_angle_se_deg: sg / k.sqrt(),
                pitch: pick_pitch(pitch, video, logp).map(|(a, s)| (a, s / k.sqrt())),
            });
        }
    } else {
        let ids = table::column_str(&df, "trial_id").map_err(e)?;
        let steady = table::column_bool(&df, "steady").map_err(e)?;
        let (v, sv, g, sg) = (f("speed_m_s")?, f("speed_se_m_s")?, f("glide_angle_deg")?, f("glide_angle_se_deg")?);
        let (p, sp, lp, slp) = (f("pitch_deg")?, f("pitch_se_deg")?, f("log_pitch_deg")?, f("log_pitch_se_deg")?);
        for i in 0..wings.len() {
            if wings[i].as_deref() != Some(wing) || steady[i] != Some(true) {
                continue;
            }
            let line = i + 2;
            let (Some(m0i), Some(r), Some(vi), Some(svi), Some(gi), Some(sgi)) = (m0[i], rp1[i], v[i], sv[i], g[i], sg[i]) else {
                return Err(Error::file(path, format!("line {line}: a steady row needs m0_kg, rp1_m, speed and glide angle with their standard errors")));
            };
            if !(svi > 0.0 && sgi > 0.0) {
                return Err(Error::file(path, format!("line {line}: standard errors must be positive")));
            }
            let name = ids[i].clone().unwrap_or_else(|| format!("line {line}"));
            out.push(Measurement {
                id: match phase[i].as_deref() {
                    Some(ph) => format!("{name}/{ph}"),
                    None => name,
                },
                controls: Controls { m0_kg: m0i, rp1_m: r },
                speed_m_s: vi,
                speed_se_m_s: svi,
                glide_angle_deg: gi,
                glide_angle_se_deg: sgi,
                pitch: pick_pitch(pitch, p[i].zip(sp[i]), lp[i].zip(slp[i])),
            });
        }
    }
    Ok(out)
}

fn pick_pitch(src: PitchSource, video: Option<(f64, f64)>, log: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let ok = |p: Option<(f64, f64)>| p.filter(|(a, s)| a.is_finite() && s.is_finite() && *s > 0.0);
    match src {
        PitchSource::Any => ok(video).or(ok(log)),
        PitchSource::Video => ok(video),
        PitchSource::Log => ok(log),
        PitchSource::None => None,
    }
}

/// Parses a list like "cd0,cl_alpha,cm_alpha" into coefficient indices (in the file's order).
pub fn parse_fit(list: &str) -> Result<Vec<usize>> {
    let mut idx = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let i = COEFFICIENT_NAMES
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| Error::input(format!("--fit: unknown coefficient {name:?}; the coefficients are {}", COEFFICIENT_NAMES.join(", "))))?;
        if !idx.contains(&i) {
            idx.push(i);
        }
    }
    if idx.is_empty() {
        return Err(Error::input("--fit: name at least one coefficient"));
    }
    idx.sort();
    Ok(idx)
}

#[derive(Debug, Clone, Serialize)]
pub struct Coefficient {
    pub name: String,
    pub value: f64,
    pub se: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    /// Starting value (equation error, or the file's).
    pub start: f64,
    /// The glider file's value.
    pub prior: f64,
    pub fitted: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrialResidual {
    pub id: String,
    pub m0_kg: f64,
    pub rp1_m: f64,
    pub speed_m_s: f64,
    pub speed_pred_m_s: f64,
    pub glide_angle_deg: f64,
    pub glide_angle_pred_deg: f64,
    pub pitch_deg: Option<f64>,
    pub pitch_pred_deg: f64,
    /// Weighted residuals (measured - predicted) / se.
    pub speed_z: f64,
    pub glide_angle_z: f64,
    pub pitch_z: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LeaveOneOut {
    pub setting: String,
    pub speed_error_pct: f64,
    pub glide_angle_error_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Identification {
    pub wing: String,
    pub coefficients: Vec<Coefficient>,
    /// Correlations between the fitted coefficients, in the order of `fitted`.
    pub fitted: Vec<String>,
    pub correlation: Vec<Vec<f64>>,
    pub measurements: usize,
    pub settings: usize,
    pub residual_count: usize,
    pub dof: usize,
    pub chi2: f64,
    pub chi2_per_dof: f64,
    /// The covariance was multiplied by chi^2 per degree of freedom.
    pub covariance_scaled: bool,
    pub start_method: String,
    pub iterations: u64,
    /// Singular values of the Jacobian with columns scaled to unit length, largest first.
    pub singular_values: Vec<f64>,
    /// Plain-words statements of what the data cannot determine.
    pub undetermined: Vec<String>,
    pub residuals: Vec<TrialResidual>,
    pub leave_one_out: Vec<LeaveOneOut>,
    pub loo_rms_speed_pct: Option<f64>,
    pub loo_rms_glide_angle_deg: Option<f64>,
    pub seconds: f64,
}

impl Identification {
    /// The identified wing set.
    pub fn wing_set(&self) -> Wing {
        let mut a = [0.0; 6];
        for (i, c) in self.coefficients.iter().enumerate() {
            a[i] = c.value;
        }
        Wing::from_array(a)
    }
}

#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    pub fit: Vec<usize>,
    pub leave_one_out: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions { fit: (0..6).collect(), leave_one_out: true }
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
        Glider { wing: Wing::from_array(a), ..self.base }
    }
    fn count(&self) -> usize {
        self.data.iter().map(|m| 2 + usize::from(m.pitch.is_some())).sum()
    }
    /// Predicted (V, theta_g deg, theta deg) per measurement; None where no glide exists.
    fn predict(&self, p: &[f64]) -> Vec<Option<(f64, f64, f64)>> {
        let g = self.glider(p);
        self.data
            .iter()
            .map(|m| solve_steady(&g, m.controls).preferred().map(|s| (s.speed_m_s, s.glide_angle_rad.to_degrees(), s.pitch_rad.to_degrees())))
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

/// Equation-error estimate of the fitted coefficients (model.md), from the measurements with pitch.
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
    let rows: Vec<(f64, f64, f64, f64)> = with
        .iter()
        .map(|m| {
            let theta = m.pitch.unwrap().0.to_radians();
            let tg = m.glide_angle_deg.to_radians();
            let alpha = theta - tg;
            let q = hrs * m.speed_m_s * m.speed_m_s;
            let m0 = m.controls.m0_kg;
            let cd = -m0 * g * tg.sin() / q;
            let cl = m0 * g * tg.cos() / q;
            let (v1, v3) = (m.speed_m_s * alpha.cos(), m.speed_m_s * alpha.sin());
            let moment = g * base.gravity_moment_arm(theta, m.controls) - base.munk_moment(v1, v3);
            (alpha, cd, cl, moment / q)
        })
        .collect();
    // Each polar y = c0 + c1 x(alpha), fitted for its coefficients in `fit`, the others held.
    let groups: [(usize, usize, fn(&(f64, f64, f64, f64)) -> (f64, f64)); 3] =
        [(0, 1, |r| (r.0 * r.0, r.1)), (2, 3, |r| (r.0, r.2)), (4, 5, |r| (r.0, r.3))];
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

/// Student's t quantile at 0.975 for `dof` degrees of freedom (Cornish-Fisher expansion; within
/// 0.1 % for dof >= 3, exact in the limit).
pub fn t975(dof: usize) -> f64 {
    let z: f64 = 1.959_963_984_540_054;
    let n = dof.max(1) as f64;
    z + (z.powi(3) + z) / (4.0 * n) + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * n * n)
        + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / (384.0 * n.powi(3))
}

struct Fit {
    p: Vec<f64>,
    iterations: u64,
}

fn fit_once(base: &Glider, fit: &[usize], data: &[Measurement], start: &[f64]) -> Result<Fit> {
    let problem = Problem { base: *base, fit, data };
    let ls = BacktrackingLineSearch::new(ArmijoCondition::new(1e-4).map_err(|e| Error::input(e.to_string()))?);
    let solver = GaussNewtonLS::new(ls).with_tolerance(1e-13).map_err(|e| Error::input(e.to_string()))?;
    let res = Executor::new(problem, solver)
        .configure(|s| s.param(DVector::from_column_slice(start)).max_iters(60))
        .run()
        .map_err(|e| Error::input(format!("the least-squares fit failed: {e}")))?;
    let state = res.state();
    let p = state.get_best_param().or(state.get_param()).cloned().ok_or_else(|| Error::input("the fit returned no parameters"))?;
    Ok(Fit { p: p.as_slice().to_vec(), iterations: state.get_iter() })
}

fn setting_key(c: &Controls) -> String {
    format!("m0={:.2}g rp1={:.2}mm", c.m0_kg * 1e3, c.rp1_m * 1e3)
}

/// Identifies the chosen coefficients of `wing` from the measurements.
pub fn identify(file: &GliderFile, wing: &str, data: &[Measurement], opts: &IdentifyOptions) -> Result<Identification> {
    let started = Instant::now();
    let base = file.glider(wing).map_err(Error::input)?;
    let fit = &opts.fit;
    let prior = base.wing.to_array();
    let settings: BTreeMap<String, usize> = data.iter().fold(BTreeMap::new(), |mut m, d| {
        *m.entry(setting_key(&d.controls)).or_insert(0) += 1;
        m
    });
    let n_res: usize = data.iter().map(|m| 2 + usize::from(m.pitch.is_some())).sum();
    if data.is_empty() {
        return Err(Error::input(format!("wing {wing}: no steady glides to fit")));
    }
    if settings.len() < 2 || n_res <= fit.len() {
        return Err(Error::input(format!(
            "wing {wing}: too few settings: {} steady glides at {} control setting(s) give {n_res} measured values for {} coefficients",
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
            "wing {wing}: every glide has the same net buoyancy m0 = {:.1} g; with one m0 the drag and lift polars cannot be \
             told apart from the moment, so the campaign needs a second m0 (or fit only cm0 and cm_alpha)",
            m0s[0] * 1e3
        )));
    }
    // Start: equation error where pitch was measured, else the file's values; keep the one the
    // solver can predict every glide from.
    let problem = Problem { base, fit, data };
    let pick = |a: &[f64; 6]| fit.iter().map(|&i| a[i]).collect::<Vec<f64>>();
    let ee = equation_error(&base, fit, data);
    let mut candidates: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(a) = ee {
        candidates.push(("equation error".into(), pick(&a)));
    }
    candidates.push(("glider file".into(), pick(&prior)));
    let mut start = None;
    for (name, p) in &candidates {
        if problem.predict(p).iter().all(Option::is_some) {
            start = Some((name.clone(), p.clone()));
            break;
        }
    }
    let Some((start_method, p0)) = start else {
        let bad: Vec<String> = problem
            .predict(&candidates.last().expect("the file's values").1)
            .iter()
            .zip(data)
            .filter(|(p, _)| p.is_none())
            .map(|(_, d)| format!("{} ({})", d.id, setting_key(&d.controls)))
            .collect();
        return Err(Error::input(format!(
            "wing {wing}: the steady solver finds no glide at the controls of {} for the starting coefficients (equation error or the file's)",
            bad.join(", ")
        )));
    };
    let f = fit_once(&base, fit, data, &p0)?;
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
    // Identifiability: singular values with unit-length columns.
    let norms: Vec<f64> = (0..fit.len()).map(|k| j.column(k).norm()).collect();
    if let Some(k) = norms.iter().position(|n| !(*n > 0.0)) {
        return Err(Error::input(format!("wing {wing}: the measurements do not depend on {} at all", COEFFICIENT_NAMES[fit[k]])));
    }
    let js = DMatrix::from_fn(j.nrows(), j.ncols(), |r, c| j[(r, c)] / norms[c]);
    let svd = js.clone().svd(false, true);
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let sv: Vec<f64> = order.iter().map(|&k| svd.singular_values[k]).collect();
    let vt = svd.v_t.as_ref().expect("V^T was asked for");
    let mut undetermined = Vec::new();
    for (rank, &k) in order.iter().enumerate() {
        let ratio = svd.singular_values[k] / sv[0];
        if ratio >= 1e-3 || rank == 0 {
            continue;
        }
        let mut parts: Vec<(f64, usize)> = (0..fit.len()).map(|c| (vt[(k, c)], c)).filter(|(w, _)| w.abs() > 0.1).collect();
        parts.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
        let combo: Vec<String> = parts.iter().map(|(w, c)| format!("{w:+.2} {}", COEFFICIENT_NAMES[fit[*c]])).collect();
        undetermined.push(format!(
            "the campaign cannot separate {}: the combination {} (each scaled by its sensitivity) is {:.0} times less determined than the best",
            parts.iter().map(|(_, c)| COEFFICIENT_NAMES[fit[*c]]).collect::<Vec<_>>().join(" and "),
            combo.join(" "),
            1.0 / ratio
        ));
    }
    if sv.last().copied().unwrap_or(0.0) < 1e-10 * sv[0] {
        return Err(Error::input(format!("wing {wing}: the data cannot support this fit: {}", undetermined.join("; "))));
    }
    let jtj = j.transpose() * &j;
    let cov0 = jtj.try_inverse().ok_or_else(|| Error::input(format!("wing {wing}: the normal matrix is singular")))?;
    let scaled = chi2_dof > 1.0;
    let cov = if scaled { cov0 * chi2_dof } else { cov0 };
    let q = if scaled { t975(dof) } else { 1.959_963_984_540_054 };
    let se: Vec<f64> = (0..fit.len()).map(|k| cov[(k, k)].sqrt()).collect();
    let correlation: Vec<Vec<f64>> = (0..fit.len()).map(|a| (0..fit.len()).map(|b| cov[(a, b)] / (se[a] * se[b])).collect()).collect();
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
            let value = k.map(|k| f.p[k]).unwrap_or(prior[i]);
            let s = k.map(|k| se[k]).unwrap_or(0.0);
            Coefficient {
                name: COEFFICIENT_NAMES[i].into(),
                value,
                se: s,
                ci_low: value - q * s,
                ci_high: value + q * s,
                start: start_full[i],
                prior: prior[i],
                fitted: k.is_some(),
            }
        })
        .collect();
    let mut pairs = Vec::new();
    for a in 0..fit.len() {
        for b in a + 1..fit.len() {
            if correlation[a][b].abs() > 0.99 {
                pairs.push(format!("{} and {} ({:+.3})", COEFFICIENT_NAMES[fit[a]], COEFFICIENT_NAMES[fit[b]], correlation[a][b]));
            }
        }
    }
    if !pairs.is_empty() {
        undetermined.push(format!(
            "strongly correlated (|r| > 0.99), so the campaign determines combinations of them much better than each: {}",
            pairs.join(", ")
        ));
    }
    for c in coefficients.iter().filter(|c| c.fitted && c.ci_low < 0.0 && c.ci_high > 0.0) {
        undetermined.push(format!("{} cannot be told from zero (95 % interval {:.4} to {:.4})", c.name, c.ci_low, c.ci_high));
    }
    let residuals: Vec<TrialResidual> = data
        .iter()
        .zip(&pred)
        .map(|(m, p)| {
            let (v, g, th) = p.expect("checked above");
            TrialResidual {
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
            }
        })
        .collect();
    // Leave one setting out.
    let mut loo = Vec::new();
    if opts.leave_one_out && settings.len() >= 3 {
        for key in settings.keys() {
            let rest: Vec<Measurement> = data.iter().filter(|d| &setting_key(&d.controls) != key).cloned().collect();
            let held: Vec<&Measurement> = data.iter().filter(|d| &setting_key(&d.controls) == key).collect();
            let n_rest: usize = rest.iter().map(|m| 2 + usize::from(m.pitch.is_some())).sum();
            if n_rest <= fit.len() {
                continue;
            }
            let Ok(fr) = fit_once(&base, fit, &rest, &f.p) else { continue };
            let pr = Problem { base, fit, data: &rest };
            let g = pr.glider(&fr.p);
            let Some(s) = solve_steady(&g, held[0].controls).preferred().copied() else { continue };
            let mv = held.iter().map(|h| h.speed_m_s).sum::<f64>() / held.len() as f64;
            let mg = held.iter().map(|h| h.glide_angle_deg).sum::<f64>() / held.len() as f64;
            loo.push(LeaveOneOut {
                setting: format!("{wing} {key}"),
                speed_error_pct: 100.0 * (s.speed_m_s / mv - 1.0),
                glide_angle_error_deg: s.glide_angle_rad.to_degrees() - mg,
            });
        }
    }
    let rms = |v: Vec<f64>| (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt());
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
        loo_rms_speed_pct: rms(loo.iter().map(|l| l.speed_error_pct).collect()),
        loo_rms_glide_angle_deg: rms(loo.iter().map(|l| l.glide_angle_error_deg).collect()),
        leave_one_out: loo,
        residuals,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The glider file with the identified wing set in place of the original, as TOML that `solve`
/// reads, headed by comments on where it came from.
pub fn identified_glider_toml(file: &GliderFile, id: &Identification, source: &str) -> String {
    let mut f = file.clone();
    f.wings.insert(id.wing.clone(), id.wing_set());
    let mut head = format!(
        "# Wing set {:?} identified by glidelab from {source}\n# {} steady glides at {} settings; chi^2/dof = {:.3}{}\n",
        id.wing,
        id.measurements,
        id.settings,
        id.chi2_per_dof,
        if id.covariance_scaled { " (standard errors scaled by its root)" } else { "" }
    );
    for c in id.coefficients.iter().filter(|c| c.fitted) {
        head.push_str(&format!("# {:<10} {:>12.6} +- {:.6}  (95 % CI {:.6} to {:.6})\n", c.name, c.value, c.se, c.ci_low, c.ci_high));
    }
    head.push('\n');
    head + &f.to_toml()
}

/// A plain-text account of an identification, for the terminal and the report.
pub fn describe(id: &Identification) -> String {
    let mut s = format!(
        "wing {}: {} steady glides at {} settings, {} values, {} coefficients fitted (start: {}, {} iterations, {:.3} s)\n",
        id.wing,
        id.measurements,
        id.settings,
        id.residual_count,
        id.fitted.len(),
        id.start_method,
        id.iterations,
        id.seconds
    );
    s.push_str(&format!(
        "  chi^2/dof = {:.3} ({} dof){}\n",
        id.chi2_per_dof,
        id.dof,
        if id.covariance_scaled { ": the scatter exceeds the standard errors, which are scaled up by its root" } else { "" }
    ));
    s.push_str("  coefficient        value           se      95 % interval              file\n");
    for c in &id.coefficients {
        if c.fitted {
            s.push_str(&format!(
                "  {:<10} {:>13.6} {:>12.6}   [{:>10.6}, {:>10.6}]   {:>10.6}\n",
                c.name, c.value, c.se, c.ci_low, c.ci_high, c.prior
            ));
        } else {
            s.push_str(&format!("  {:<10} {:>13.6}   (held at the file's value)\n", c.name, c.value));
        }
    }
    if id.fitted.len() > 1 {
        s.push_str("  correlations:\n");
        for (a, row) in id.correlation.iter().enumerate() {
            s.push_str(&format!("    {:<10}", id.fitted[a]));
            for v in row {
                s.push_str(&format!(" {v:>6.2}"));
            }
            s.push('\n');
        }
    }
    for u in &id.undetermined {
        s.push_str(&format!("  note: {u}\n"));
    }
    if let (Some(v), Some(g)) = (id.loo_rms_speed_pct, id.loo_rms_glide_angle_deg) {
        s.push_str(&format!(
            "  leave one setting out: predicted speed within {v:.2} % and glide angle within {g:.3} deg RMS ({} settings)\n",
            id.leave_one_out.len()
        ));
    }
    s
}
