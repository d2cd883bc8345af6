//! An [`Identification`] for people: the identified glider file with comments on where it came
//! from ([`identified_glider_toml`]) and a plain-text account ([`describe`]).

use crate::artifact::Identification;
use crate::model::GliderFile;

/// The glider file with the identified wing set in place of the original, as TOML that `solve`
/// reads, headed by comments on where it came from.
pub fn identified_glider_toml(file: &GliderFile, id: &Identification, source: &str) -> String {
    let mut f = file.clone();
    f.wings.insert(id.wing.clone(), id.wing_set());
    let body: Vec<_> = id
        .trajectory
        .iter()
        .flat_map(|t| t.body.iter().filter(|c| c.fitted))
        .collect();
    for c in &body {
        match c.name.as_str() {
            "added_mass_axial_kg" => f.body.added_mass_axial_kg = c.value,
            "added_mass_normal_kg" => f.body.added_mass_normal_kg = c.value,
            "pitch_damping_n_m_s" => f.body.pitch_damping_n_m_s = c.value,
            _ => {}
        }
    }
    let what = match &id.trajectory {
        Some(t) => format!("{} whole trajectories (trajectory method)", t.trials.len()),
        None => format!("{} steady glides", id.measurements),
    };
    let mut head = format!(
        "# Wing set {:?} identified by glidelab from {source}\n# {what} at {} settings; chi^2/dof = {:.3}{}\n",
        id.wing,
        id.settings,
        id.chi2_per_dof,
        if id.covariance_scaled {
            " (standard errors scaled by its root)"
        } else {
            ""
        }
    );
    if !body.is_empty() {
        head.push_str(
            "# the body's added masses and pitch damping were identified too (they apply to every wing set)\n",
        );
    }
    for c in id.coefficients.iter().filter(|c| c.fitted).chain(body.iter().copied()) {
        head.push_str(&format!(
            "# {:<10} {:>12.6} +- {:.6}  (95 % CI {:.6} to {:.6})\n",
            c.name, c.value, c.se, c.ci_low, c.ci_high
        ));
    }
    head.push('\n');
    head + &f.to_toml()
}

/// A plain-text account of an identification, for the terminal and the report.
pub fn describe(id: &Identification) -> String {
    let what = match &id.trajectory {
        Some(t) => format!("{} whole trajectories ({} left out)", t.trials.len(), t.skipped.len()),
        None => format!("{} steady glides", id.measurements),
    };
    let mut s = format!(
        "wing {} ({} method): {what} at {} settings, {} values, {} parameters fitted (start: {}, {} iterations, {:.3} \
            s)\n",
        id.wing,
        id.method,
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
        if id.covariance_scaled {
            ": the scatter exceeds the standard errors, which are scaled up by its root"
        } else {
            ""
        }
    ));
    if !id.interval_method.is_empty() {
        s.push_str(&format!("  intervals: {}\n", id.interval_method));
    }
    let body = id.trajectory.iter().flat_map(|t| t.body.iter().filter(|c| c.fitted));
    let rows: Vec<_> = id.coefficients.iter().chain(body).collect();
    // Names as wide as the widest (the body's are longer than the coefficients').
    let w = rows.iter().map(|c| c.name.len()).max().unwrap_or(0).max(10);
    s.push_str(&format!(
        "  {:<w$}         value           se      95 % interval              file\n",
        "parameter"
    ));
    for c in rows {
        if c.fitted {
            s.push_str(&format!(
                "  {:<w$} {:>13.6} {:>12.6}   [{:>10.6}, {:>10.6}]   {:>10.6}\n",
                c.name, c.value, c.se, c.ci_low, c.ci_high, c.prior
            ));
        } else {
            s.push_str(&format!(
                "  {:<w$} {:>13.6}   (held at the file's value)\n",
                c.name, c.value
            ));
        }
    }
    if id.fitted.len() > 1 {
        s.push_str("  correlations:\n");
        for (a, row) in id.correlation.iter().enumerate() {
            s.push_str(&format!("    {:<w$}", id.fitted[a]));
            for v in row {
                s.push_str(&format!(" {v:>6.2}"));
            }
            s.push('\n');
        }
    }
    for u in id.undetermined.iter().chain(&id.notes) {
        s.push_str(&format!("  note: {u}\n"));
    }
    if let Some(t) = &id.trajectory {
        describe_trajectory(&mut s, id, t);
    }
    if let (Some(v), Some(g)) = (id.loo_rms_speed_pct, id.loo_rms_glide_angle_deg) {
        s.push_str(&format!(
            "  leave one setting out: predicted speed within {v:.2} % and glide angle within {g:.3} deg RMS ({} \
                settings)\n",
            id.leave_one_out.len()
        ));
    }
    s
}

/// Writes an identification: the glider file with the identified wing set (TOML that `solve`
/// reads) at `glider_path`, and the report beside it (`.json`). The fit's duration is left out of
/// the file, so that a rerun with the same data writes the same bytes.
pub fn write_identification(
    glider_path: &std::path::Path,
    prior: &GliderFile,
    id: &Identification,
    source: &str,
) -> crate::error::Result<()> {
    crate::files::write_atomic(glider_path, identified_glider_toml(prior, id, source).as_bytes())?;
    let json_path = glider_path.with_extension("json");
    let mut j = serde_json::to_value(id).map_err(|e| crate::error::Error::json(&json_path, e))?;
    if let Some(o) = j.as_object_mut() {
        o.remove("seconds");
    }
    crate::files::write_json(&json_path, &j)
}

/// What the trajectory method found of the measurement chain, in the units people read (%, deg),
/// as the printout and the report say it.
pub(crate) fn chain_words(t: &crate::artifact::TrajectoryReport) -> String {
    let fitted: Vec<String> = t
        .chain
        .iter()
        .filter(|c| c.fitted)
        .map(|c| match c.name.as_str() {
            "plane_scale" => format!("plane scale {:+.3} +- {:.3} %", 100.0 * c.value, 100.0 * c.se),
            "plane_roll_rad" => format!(
                "plane roll {:+.4} +- {:.4} deg",
                c.value.to_degrees(),
                c.se.to_degrees()
            ),
            _ => format!(
                "tracked pitch offset {:+.4} +- {:.4} deg",
                c.value.to_degrees(),
                c.se.to_degrees()
            ),
        })
        .collect();
    if fitted.is_empty() {
        "measurement chain: held at zero (`--chain held`, or the log's depth and pitch not in every trial)".to_string()
    } else {
        format!("measurement chain (fitted against the log): {}", fitted.join(", "))
    }
}

/// One current model's coefficients, where the trajectory method reports their average, as the
/// printout and the report say them.
fn model_line(m: &crate::artifact::ModelResult) -> String {
    let what = m.model_words();
    let values: Vec<String> = m
        .coefficients
        .iter()
        .filter(|c| c.fitted)
        .map(|c| format!("{} {:.6} +- {:.6}", c.name, c.value, c.se))
        .collect();
    format!("{what}, averaged above: {}", values.join(", "))
}

/// The trajectory method's part of [`describe`]: the bound's ratios, the random current, the
/// trials left out or warned about, the leave-one-out prediction and the outliers.
fn describe_trajectory(s: &mut String, id: &Identification, t: &crate::artifact::TrajectoryReport) {
    if !t.crb_se.is_empty() {
        let ratios: Vec<String> = t
            .crb_names
            .iter()
            .zip(&t.crb_se)
            .filter_map(|(n, crb)| {
                let c = id.coefficients.iter().chain(&t.body).find(|c| &c.name == n)?;
                Some(format!("{n} {:.1}", c.se / crb))
            })
            .collect();
        s.push_str(&format!(
            "  standard error over the Cramer-Rao bound (white residuals): {}\n",
            ratios.join(", ")
        ));
    }
    s.push_str(&format!("  {}\n", chain_words(t)));
    for m in &t.averaged_from {
        s.push_str(&format!("  {}\n", model_line(m)));
    }
    if let Some(w) = &t.random_current {
        s.push_str(&format!(
            "  random current (filter-error method): {:.3} mm/s per axis, correlation time {:.1} s; noise of the \
             video's X {:.2} mm, depth {:.2} mm, the log's depth {:.2} mm; the tracker's persistent error \
             {:.2} mm in X, {:.2} mm in depth over {:.2} s\n",
            w.sigma_mm_s,
            w.time_s,
            w.noise_mm[0],
            w.noise_mm[1],
            w.noise_mm[2],
            w.tracker_mm[0],
            w.tracker_mm[1],
            w.tracker_time_s
        ));
    }
    for k in &t.skipped {
        s.push_str(&format!("  left out: {}: {}\n", k.trial_id, k.reason));
    }
    for tr in t.trials.iter().filter(|tr| !tr.warnings.is_empty()) {
        s.push_str(&format!("  warning: {}: {}\n", tr.trial_id, tr.warnings.join("; ")));
    }
    let loo: Vec<f64> = t
        .trials
        .iter()
        .flat_map(|tr| tr.loo_rms.iter().filter(|c| c.channel == "z").map(|c| c.rms))
        .collect();
    let fit: Vec<f64> = t
        .trials
        .iter()
        .flat_map(|tr| tr.rms.iter().filter(|c| c.channel == "z").map(|c| c.rms))
        .collect();
    if !loo.is_empty() {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        s.push_str(&format!(
            "  leave one trial out: depth predicted within {:.2} mm RMS (fitted: {:.2} mm), over {} trials\n",
            mean(&loo),
            mean(&fit),
            loo.len()
        ));
    }
    if t.outliers > 0 {
        s.push_str(&format!("  {} measurements beyond 5 sigma were left out\n", t.outliers));
    }
}
