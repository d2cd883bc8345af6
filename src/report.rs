//! The whole pipeline in one call (`glidelab run`): batch, identification per wing set, figures
//! and a self-contained HTML report (figures beside it, relative links, no server needed).
//!
//! Everything written depends only on the inputs, never on the clock, so a rerun with nothing
//! changed rewrites identical files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::batch::{read_status, run_batch, BatchOptions, BatchSummary, TrialStatus};
use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::identify::{identified_glider_toml, identify, load_measurements, Identification, IdentifyOptions, PitchSource};
use crate::model::{scaling_table, solve_steady, Controls, Glider, GliderFile, COEFFICIENT_NAMES};
use crate::onboard::read_log;
use crate::plot::{palette, panels, Panel, Series, Style};
use crate::segment::SegmentResult;
use crate::table::{self, write_atomic};
use crate::track::{read_track, Quality};

#[derive(Debug, Clone, Serialize)]
pub struct WingResult {
    pub wing: String,
    pub identification: Option<Identification>,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub batch: BatchSummary,
    pub wings: Vec<WingResult>,
    pub report: PathBuf,
    /// True coefficients, when the campaign carries them (synthetic campaigns: truth/glider.toml).
    pub truth: Option<GliderFile>,
}

/// Runs batch, identification and the report for a campaign.
pub fn run(c: &Campaign, opts: &BatchOptions) -> Result<RunSummary> {
    let batch = run_batch(c, opts)?;
    let out = &opts.out;
    let prior = GliderFile::load(&c.glider_path())?;
    let truth_path = c.dir.join("truth/glider.toml");
    let truth = truth_path.is_file().then(|| GliderFile::load(&truth_path)).transpose()?;
    let seg_path = out.join("segments.csv");
    let id_dir = out.join("identified");
    std::fs::create_dir_all(&id_dir).map_err(|e| Error::io(&id_dir, e.to_string()))?;
    let mut wings = Vec::new();
    let mut all = prior.clone();
    for w in &c.file.wings {
        let res = load_measurements(&seg_path, w, PitchSource::Any).and_then(|d| identify(&prior, w, &d, &IdentifyOptions::default()));
        match res {
            Ok(id) => {
                write_atomic(&id_dir.join(format!("{w}.toml")), identified_glider_toml(&prior, &id, "segments.csv").as_bytes())?;
                let mut j = serde_json::to_value(&id).unwrap_or_default();
                // The fit's duration is left out so that a rerun writes the same file.
                if let Some(o) = j.as_object_mut() {
                    o.remove("seconds");
                }
                write_atomic(&id_dir.join(format!("{w}.json")), serde_json::to_string_pretty(&j).unwrap_or_default().as_bytes())?;
                all.wings.insert(w.clone(), id.wing_set());
                wings.push(WingResult { wing: w.clone(), identification: Some(id), error: None });
            }
            Err(e) => wings.push(WingResult { wing: w.clone(), identification: None, error: Some(e.to_string()) }),
        }
    }
    write_atomic(&id_dir.join("glider.toml"), all.to_toml().as_bytes())?;
    let figs = write_figures(c, out, &prior, &wings)?;
    let report = out.join("index.html");
    let status = read_status(out)?;
    let html = html_report(c, out, &batch, &status, &wings, truth.as_ref(), &figs)?;
    write_atomic(&report, html.as_bytes())?;
    Ok(RunSummary { batch, wings, report, truth })
}

/// Figures written, by section, as paths relative to the output folder.
#[derive(Debug, Default)]
pub struct Figures {
    pub model: Vec<(String, String)>,
    pub comparison: Option<String>,
    pub scaling: Option<String>,
    pub trials: Vec<(String, String, Option<String>)>,
    pub calibration: Vec<(String, String)>,
}

struct SummaryRow {
    wing: String,
    m0: f64,
    rp1: f64,
    v: f64,
    v_sd: f64,
    g: f64,
    g_sd: f64,
}

fn summary_rows(out: &Path) -> Result<Vec<SummaryRow>> {
    let df = table::read_frame(&out.join("summary.csv"))?;
    let e = |x: Error| Error::file(&out.join("summary.csv"), x.to_string());
    let w = table::column_str(&df, "wing").map_err(e)?;
    let ph = table::column_str(&df, "phase").map_err(e)?;
    let f = |n: &str| table::column_f64(&df, n).map_err(|x| Error::file(&out.join("summary.csv"), x.to_string()));
    let (m0, rp1, v, vs, g, gs) = (f("m0_kg")?, f("rp1_m")?, f("speed_m_s_mean")?, f("speed_m_s_sd")?, f("glide_angle_deg_mean")?, f("glide_angle_deg_sd")?);
    Ok((0..w.len())
        .filter(|&i| ph[i].as_deref() == Some("descent"))
        .map(|i| SummaryRow {
            wing: w[i].clone().unwrap_or_default(),
            m0: m0[i].unwrap_or(f64::NAN),
            rp1: rp1[i].unwrap_or(f64::NAN),
            v: v[i].unwrap_or(f64::NAN),
            v_sd: vs[i].filter(|x| x.is_finite()).unwrap_or(0.0),
            g: g[i].unwrap_or(f64::NAN),
            g_sd: gs[i].filter(|x| x.is_finite()).unwrap_or(0.0),
        })
        .collect())
}

/// The value shared by most rows (rounded to 0.1 g or 0.1 mm).
fn most_common(vals: impl Iterator<Item = f64>) -> Option<f64> {
    let mut counts: Vec<(i64, usize, f64)> = Vec::new();
    for v in vals {
        let k = (v * 1e4).round() as i64;
        match counts.iter_mut().find(|c| c.0 == k) {
            Some(c) => c.1 += 1,
            None => counts.push((k, 1, v)),
        }
    }
    counts.into_iter().max_by_key(|c| (c.1, -c.0)).map(|c| c.2)
}

fn model_curve(g: &Glider, xs: &[f64], controls: impl Fn(f64) -> Controls, scale_x: f64) -> (Vec<(f64, f64, f64)>, Vec<(f64, f64, f64)>) {
    let mut gl = Vec::new();
    let mut sp = Vec::new();
    for &x in xs {
        if let Some(s) = solve_steady(g, controls(x)).preferred() {
            gl.push((x * scale_x, s.glide_angle_rad.to_degrees(), 0.0));
            sp.push((x * scale_x, s.speed_m_s, 0.0));
        }
    }
    (gl, sp)
}

fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64).collect()
}

fn span(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = 0.2 * (hi - lo).max(0.2 * hi.abs());
    (lo - pad, hi + pad)
}

fn write_figures(c: &Campaign, out: &Path, prior: &GliderFile, wings: &[WingResult]) -> Result<Figures> {
    let mut figs = Figures::default();
    let rows = summary_rows(out)?;
    let ident = |w: &str| wings.iter().find(|r| r.wing == w).and_then(|r| r.identification.as_ref());
    // Model against experiment, per wing set.
    for w in &c.file.wings {
        let data: Vec<&SummaryRow> = rows.iter().filter(|r| &r.wing == w).collect();
        let Ok(pg) = prior.glider(w) else { continue };
        let idg = ident(w).map(|id| Glider { wing: id.wing_set(), ..pg });
        let m0_fix = most_common(data.iter().map(|r| r.m0)).unwrap_or(0.02);
        let rp1_fix = most_common(data.iter().map(|r| r.rp1)).unwrap_or(0.006);
        let at_m0: Vec<&&SummaryRow> = data.iter().filter(|r| (r.m0 - m0_fix).abs() < 1e-6).collect();
        let at_rp1: Vec<&&SummaryRow> = data.iter().filter(|r| (r.rp1 - rp1_fix).abs() < 1e-6).collect();
        let (r0, r1) = span(&at_m0.iter().map(|r| r.rp1).chain([rp1_fix]).collect::<Vec<_>>());
        let (m0a, m0b) = span(&at_rp1.iter().map(|r| r.m0).chain([m0_fix]).collect::<Vec<_>>());
        let rp1s = grid(r0.max(-0.02), r1, 60);
        let m0s = grid(m0a.max(0.002), m0b, 60);
        let mut ps: Vec<Panel> = Vec::new();
        for (by_rp1, angle) in [(true, true), (true, false), (false, true), (false, false)] {
            let mut series = Vec::new();
            let pts: Vec<(f64, f64, f64)> = if by_rp1 { &at_m0 } else { &at_rp1 }
                .iter()
                .map(|r| {
                    let x = if by_rp1 { r.rp1 * 1e3 } else { r.m0 * 1e3 };
                    if angle { (x, r.g, r.g_sd) } else { (x, r.v, r.v_sd) }
                })
                .collect();
            for (name, g, style, col) in [("identified", idg, Style::Line, palette(0)), ("prior (file)", Some(pg), Style::Dashed, palette(7))] {
                let Some(g) = g else { continue };
                let (gl, sp) = if by_rp1 {
                    model_curve(&g, &rp1s, |x| Controls { m0_kg: m0_fix, rp1_m: x }, 1e3)
                } else {
                    model_curve(&g, &m0s, |x| Controls { m0_kg: x, rp1_m: rp1_fix }, 1e3)
                };
                series.push(Series { label: format!("model, {name}"), colour: col, style, points: if angle { gl } else { sp } });
            }
            series.push(Series { label: "experiment (mean ± sd)".into(), colour: palette(3), style: Style::Points, points: pts });
            ps.push(Panel {
                title: if by_rp1 { format!("m0 = {:.0} g", m0_fix * 1e3) } else { format!("r_p1 = {:.0} mm", rp1_fix * 1e3) },
                x_label: if by_rp1 { "movable-mass displacement r_p1 (mm)".into() } else { "net buoyancy m0 (g)".into() },
                y_label: if angle { "glide angle θg (deg)".into() } else { "speed V (m/s)".into() },
                series,
                y_down: false,
            });
        }
        let name = format!("figures/model_{w}");
        panels(&out.join(&name), &format!("Wing set {w}: steady descents, model against experiment"), &ps, 2, (620, 430))?;
        figs.model.push((w.clone(), format!("{name}.png")));
    }
    // Both wing sets at the same controls.
    let m0_fix = most_common(rows.iter().map(|r| r.m0)).unwrap_or(0.02);
    let mut pa = Panel { title: format!("glide angle at m0 = {:.0} g", m0_fix * 1e3), x_label: "r_p1 (mm)".into(), y_label: "glide angle θg (deg)".into(), ..Default::default() };
    let mut pv = Panel { title: format!("speed at m0 = {:.0} g", m0_fix * 1e3), x_label: "r_p1 (mm)".into(), y_label: "speed V (m/s)".into(), ..Default::default() };
    for (k, w) in c.file.wings.iter().enumerate() {
        let Ok(pg) = prior.glider(w) else { continue };
        let g = ident(w).map(|id| Glider { wing: id.wing_set(), ..pg }).unwrap_or(pg);
        let (gl, sp) = model_curve(&g, &grid(0.0, 0.012, 60), |x| Controls { m0_kg: m0_fix, rp1_m: x }, 1e3);
        let col = palette(2 * k);
        let lab = if ident(w).is_some() { "identified" } else { "prior" };
        pa.series.push(Series { label: format!("{w}, model ({lab})"), colour: col, style: Style::Line, points: gl });
        pv.series.push(Series { label: format!("{w}, model ({lab})"), colour: col, style: Style::Line, points: sp });
        let d: Vec<&SummaryRow> = rows.iter().filter(|r| &r.wing == w && (r.m0 - m0_fix).abs() < 1e-6).collect();
        pa.series.push(Series { label: format!("{w}, experiment"), colour: col, style: Style::Points, points: d.iter().map(|r| (r.rp1 * 1e3, r.g, r.g_sd)).collect() });
        pv.series.push(Series { label: format!("{w}, experiment"), colour: col, style: Style::Points, points: d.iter().map(|r| (r.rp1 * 1e3, r.v, r.v_sd)).collect() });
    }
    panels(&out.join("figures/wings"), "Both wing sets at the same controls", &[pa, pv], 2, (620, 450))?;
    figs.comparison = Some("figures/wings.png".into());
    // Scaling analysis of the first wing set.
    if let Some(w) = c.file.wings.first() {
        if let Ok(pg) = prior.glider(w) {
            let g = ident(w).map(|id| Glider { wing: id.wing_set(), ..pg }).unwrap_or(pg);
            let scales = grid(0.5, 4.0, 36);
            let mut pt = Panel { title: "cost performance index τ = V_h / (V_v m0)".into(), x_label: "scale λ".into(), y_label: "log10 of τ (τ in 1/kg)".into(), ..Default::default() };
            let mut ph = Panel { title: "horizontal speed".into(), x_label: "scale λ".into(), y_label: "V_h (m/s)".into(), ..Default::default() };
            for (k, rp1) in [0.005, 0.007, 0.009].iter().enumerate() {
                if let Ok(t) = scaling_table(&g, Controls { m0_kg: m0_fix, rp1_m: *rp1 }, &scales, 10.0) {
                    let col = palette(k);
                    let lab = format!("r_p1 = {:.0} mm at λ = 1", rp1 * 1e3);
                    pt.series.push(Series { label: lab.clone(), colour: col, style: Style::Line, points: t.iter().map(|r| (r.scale, r.cost_index_per_kg.log10(), 0.0)).collect() });
                    ph.series.push(Series { label: lab, colour: col, style: Style::Line, points: t.iter().map(|r| (r.scale, r.horizontal_speed_m_s, 0.0)).collect() });
                }
            }
            panels(&out.join("figures/scaling"), &format!("Scaling of wing set {w} (m0 = {:.0} g at λ = 1, masses ∝ λ³)", m0_fix * 1e3), &[pt, ph], 2, (620, 450))?;
            figs.scaling = Some("figures/scaling.png".into());
        }
    }
    // Per trial: trajectory with the steady segment, and depth from video and log after alignment.
    let rho_g = prior.environment.rho_g();
    let mapping = c.log_mapping();
    for t in &c.trials {
        let dir = out.join("trials").join(&t.trial_id);
        let (Ok(rows), Ok(seg_text)) = (read_track(&dir.join("track.csv")), std::fs::read_to_string(dir.join("segment.json"))) else { continue };
        let Ok(seg) = serde_json::from_str::<SegmentResult>(&seg_text) else { continue };
        let good: Vec<(f64, f64, f64)> = rows
            .iter()
            .filter(|r| r.quality == Quality::Ok)
            .filter_map(|r| Some((r.t_s, r.x_m?, r.z_m?)))
            .collect();
        let mut traj = Panel { title: "path in the glide plane".into(), x_label: "X (m)".into(), y_label: "depth Z (m)".into(), y_down: true, ..Default::default() };
        traj.series.push(Series { label: "tracked".into(), colour: palette(0), style: Style::Line, points: good.iter().map(|p| (p.1, p.2, 0.0)).collect() });
        let mut depth = Panel { title: "depth against video time".into(), x_label: "t (s)".into(), y_label: "depth (m)".into(), y_down: true, ..Default::default() };
        depth.series.push(Series { label: "video".into(), colour: palette(0), style: Style::Line, points: good.iter().map(|p| (p.0, p.2, 0.0)).collect() });
        for (k, ph) in [&seg.descent, &seg.ascent].iter().enumerate() {
            if let Some(s) = &ph.steady {
                let pts: Vec<(f64, f64, f64)> = good.iter().filter(|p| p.0 >= s.t_from_s && p.0 <= s.t_to_s).map(|p| (p.1, p.2, 0.0)).collect();
                traj.series.push(Series { label: format!("steady {}", ph.phase), colour: palette(3 + k), style: Style::Thick, points: pts });
            }
        }
        if let (Some(al), Some(lp)) = (seg.alignment, &t.log) {
            if let Ok(log) = read_log(lp, &mapping, rho_g) {
                let pts: Vec<(f64, f64, f64)> = log.samples.iter().filter_map(|s| Some((al.to_video(s.t_s), s.depth_m? - al.depth_bias_m, 0.0))).collect();
                depth.series.push(Series { label: format!("log, aligned (offset {:.3} s)", al.offset_s), colour: palette(1), style: Style::Dashed, points: pts });
            }
        }
        let name = format!("figures/trials/{}", t.trial_id);
        panels(&out.join(&name), &format!("Trial {}", t.trial_id), &[traj, depth], 2, (560, 380))?;
        let snap = dir.join("snapshots.png");
        figs.trials.push((t.trial_id.clone(), format!("{name}.png"), snap.is_file().then(|| format!("trials/{}/snapshots.png", t.trial_id))));
    }
    for (f, title) in [("calibration/reprojection.png", "reprojection errors"), ("calibration/plane_undistorted.png", "undistorted glide-plane view with the detected grid")] {
        if out.join(f).is_file() {
            figs.calibration.push((f.to_string(), title.to_string()));
        }
    }
    Ok(figs)
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn num(v: Option<f64>, d: usize) -> String {
    v.filter(|x| x.is_finite()).map(|x| format!("{x:.d$}")).unwrap_or_else(|| "–".into())
}

fn html_report(
    c: &Campaign,
    out: &Path,
    batch: &BatchSummary,
    status: &[TrialStatus],
    wings: &[WingResult],
    truth: Option<&GliderFile>,
    figs: &Figures,
) -> Result<String> {
    let mut h = String::new();
    let name = esc(&c.file.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>glidelab: {name}</title>\n<style>\
         body{{font-family:sans-serif;max-width:1250px;margin:2em auto;color:#222;line-height:1.4}}\
         table{{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}}td,th{{border:1px solid #ccc;padding:3px 7px;text-align:right}}\
         th{{background:#f0f0f0}}td.l,th.l{{text-align:left}}.bad{{color:#b00}}.ok{{color:#070}}img{{max-width:100%;border:1px solid #ddd;margin:0.4em 0}}\
         .note{{color:#555;font-size:0.9em}}</style></head><body>\n<h1>Glide campaign {name}</h1>\n"
    );
    let _ = write!(
        h,
        "<p>{} trials ({} wing sets: {}); {} ok, {} failed; {} steady descents and {} steady ascents found.</p>\n",
        batch.trials,
        c.file.wings.len(),
        esc(&c.file.wings.join(", ")),
        batch.ok,
        batch.failed.len(),
        batch.steady_descents,
        batch.steady_ascents
    );
    // Coefficients.
    h.push_str("<h2>Identified coefficients</h2>\n");
    for w in wings {
        let _ = write!(h, "<h3>Wing set {}</h3>\n", esc(&w.wing));
        let Some(id) = &w.identification else {
            let _ = write!(h, "<p class=\"bad\">Not identified: {}</p>\n", esc(w.error.as_deref().unwrap_or("")));
            continue;
        };
        let _ = write!(
            h,
            "<p>{} steady glides at {} settings; χ²/dof = {:.3} ({} dof){}; start from {}; leave-one-setting-out prediction error {} % in speed, {} deg in glide angle (RMS).</p>\n",
            id.measurements,
            id.settings,
            id.chi2_per_dof,
            id.dof,
            if id.covariance_scaled { ", so the standard errors are scaled by its root" } else { "" },
            esc(&id.start_method),
            num(id.loo_rms_speed_pct, 2),
            num(id.loo_rms_glide_angle_deg, 3)
        );
        h.push_str("<table><tr><th class=\"l\">coefficient</th><th>value</th><th>se</th><th>95 % interval</th><th>prior (file)</th>");
        let tw = truth.and_then(|t| t.wings.get(&w.wing)).map(|x| x.to_array());
        if tw.is_some() {
            h.push_str("<th>truth</th><th>error</th><th>truth in interval</th>");
        }
        h.push_str("</tr>\n");
        for (i, co) in id.coefficients.iter().enumerate() {
            let _ = write!(h, "<tr><td class=\"l\">{}</td><td>{:.5}</td>", COEFFICIENT_NAMES[i], co.value);
            if co.fitted {
                let _ = write!(h, "<td>{:.5}</td><td>[{:.5}, {:.5}]</td>", co.se, co.ci_low, co.ci_high);
            } else {
                h.push_str("<td colspan=\"2\">held at the file's value</td>");
            }
            let _ = write!(h, "<td>{:.5}</td>", co.prior);
            if let Some(t) = tw {
                let inside = co.ci_low <= t[i] && t[i] <= co.ci_high;
                let rel = if t[i].abs() > 1e-9 { format!("{:+.1} %", 100.0 * (co.value / t[i] - 1.0)) } else { format!("{:+.4}", co.value - t[i]) };
                let _ = write!(h, "<td>{:.5}</td><td>{rel}</td><td class=\"{}\">{}</td>", t[i], if inside { "ok" } else { "bad" }, if !co.fitted { "–" } else if inside { "yes" } else { "no" });
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
        for u in &id.undetermined {
            let _ = write!(h, "<p class=\"note\">{}</p>\n", esc(u));
        }
        let _ = write!(h, "<p class=\"note\">Glider file with this wing set: <a href=\"identified/{0}.toml\">identified/{0}.toml</a> (use it with <code>glidelab solve</code>); full report <a href=\"identified/{0}.json\">identified/{0}.json</a>.</p>\n", esc(&w.wing));
    }
    h.push_str("<h2>Model against experiment</h2>\n<p class=\"note\">Experiment: mean and standard deviation over the repeats of each setting (steady descents). Model: the steady solution for the identified coefficients (solid) and the glider file's prior (dashed).</p>\n");
    for (w, f) in &figs.model {
        let _ = write!(h, "<img src=\"{}\" alt=\"model against experiment, wing set {}\">\n", esc(f), esc(w));
    }
    if let Some(f) = &figs.comparison {
        let _ = write!(h, "<img src=\"{}\" alt=\"both wing sets\">\n", esc(f));
    }
    if let Some(f) = &figs.scaling {
        let _ = write!(h, "<h2>Scaling analysis</h2>\n<img src=\"{}\" alt=\"scaling\">\n", esc(f));
    }
    // Calibration.
    let k = &batch.calibration;
    let _ = write!(
        h,
        "<h2>Calibration</h2>\n<p>RMS reprojection error {:.3} px over {} views; glide plane {} px RMS. fx = {:.2} px, fy = {:.2} px, cx = {:.2} px, cy = {:.2} px; distortion ({}) = {}. Camera file: <a href=\"camera.yaml\">camera.yaml</a>.</p>\n",
        k.rms_px,
        k.views_used,
        num(k.plane_rms_px, 3),
        k.fx_px,
        k.fy_px,
        k.cx_px,
        k.cy_px,
        crate::camera::coefficient_names(k.distortion.len()),
        k.distortion.iter().map(|d| format!("{d:.5}")).collect::<Vec<_>>().join(" ")
    );
    for (v, why) in &k.views_rejected {
        let _ = write!(h, "<p class=\"note\">View rejected: {}: {}</p>\n", esc(v), esc(why));
    }
    for (f, title) in &figs.calibration {
        let _ = write!(h, "<figure><img src=\"{}\" alt=\"{}\"><figcaption class=\"note\">{}</figcaption></figure>\n", esc(f), esc(title), esc(title));
    }
    // Trials.
    let seg = table::read_frame(&out.join("segments.csv"))?;
    let ids = table::column_str(&seg, "trial_id")?;
    let phases = table::column_str(&seg, "phase")?;
    let st = table::column_bool(&seg, "steady")?;
    let fcol = |n: &str| table::column_f64(&seg, n);
    let (v, vse, g, gse, p, a, off) = (fcol("speed_m_s")?, fcol("speed_se_m_s")?, fcol("glide_angle_deg")?, fcol("glide_angle_se_deg")?, fcol("pitch_deg")?, fcol("alpha_deg")?, fcol("log_offset_s")?);
    let reason = table::column_str(&seg, "reason")?;
    h.push_str("<h2>Trials</h2>\n<table><tr><th class=\"l\">trial</th><th class=\"l\">wing</th><th>m0 (g)</th><th>r_p1 (mm)</th><th class=\"l\">status</th><th class=\"l\">descent</th><th>V (m/s)</th><th>θg (deg)</th><th>pitch (deg)</th><th>α (deg)</th><th>log offset (s)</th><th class=\"l\">notes</th></tr>\n");
    for t in &c.trials {
        let s = status.iter().find(|s| s.trial_id == t.trial_id);
        let ok = s.is_some_and(|s| s.status == "ok");
        let i = (0..ids.len()).find(|&i| ids[i].as_deref() == Some(&t.trial_id) && phases[i].as_deref() == Some("descent"));
        let mut notes: Vec<String> = s.map(|s| s.warnings.clone()).unwrap_or_default();
        if let Some(e) = s.and_then(|s| s.error.clone()) {
            notes.push(e);
        }
        let (steady_txt, vals) = match i {
            Some(i) if st[i] == Some(true) => (
                "steady".to_string(),
                format!(
                    "<td>{} ± {}</td><td>{} ± {}</td><td>{}</td><td>{}</td><td>{}</td>",
                    num(v[i], 4),
                    num(vse[i], 4),
                    num(g[i], 2),
                    num(gse[i], 2),
                    num(p[i], 2),
                    num(a[i], 2),
                    num(off[i], 3)
                ),
            ),
            Some(i) => {
                notes.push(reason[i].clone().unwrap_or_default());
                ("not steady".to_string(), format!("<td></td><td></td><td></td><td></td><td>{}</td>", num(off[i], 3)))
            }
            None => ("–".to_string(), "<td></td><td></td><td></td><td></td><td></td>".to_string()),
        };
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{:.1}</td><td>{:.1}</td><td class=\"l {}\">{}</td><td class=\"l\">{}</td>{}<td class=\"l note\">{}</td></tr>\n",
            esc(&t.trial_id),
            esc(&t.wing),
            t.m0_kg * 1e3,
            t.rp1_m * 1e3,
            if ok { "ok" } else { "bad" },
            if ok { "ok" } else { "failed" },
            steady_txt,
            vals,
            esc(&notes.join("; "))
        );
    }
    h.push_str("</table>\n<p class=\"note\">Tables: <a href=\"segments.csv\">segments.csv</a> (every trial and phase), <a href=\"summary.csv\">summary.csv</a> (per setting), <a href=\"status.json\">status.json</a>.</p>\n");
    h.push_str("<h2>Trial figures</h2>\n");
    for (id, f, snap) in &figs.trials {
        let _ = write!(h, "<h3>{}</h3>\n<img src=\"{}\" alt=\"trial {}\">\n", esc(id), esc(f), esc(id));
        if let Some(s) = snap {
            let _ = write!(h, "<img src=\"{}\" alt=\"superimposed snapshots of trial {}\">\n", esc(s), esc(id));
        }
    }
    let _ = write!(h, "<p class=\"note\">Prior coefficients from {}. Written by glidelab {}.</p>\n</body></html>\n", esc(&c.file.glider.display().to_string()), env!("CARGO_PKG_VERSION"));
    Ok(h)
}
