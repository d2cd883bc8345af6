//! The report's figures (PNG and SVG, with plotters through [`crate::plot`]): model against
//! experiment per wing set, both wing sets at the same controls, the scaling analysis, and each
//! trial's path and depths. [`write_figures`] returns the [`Figures`] written, by section.

use super::{ReportData, TrialData};
use crate::artifact::{Phase, Quality, SegmentResult, SummaryRow, TrackRow};
use crate::campaign::TrialEntry;
use crate::error::Result;
use crate::model::{scaling_table, solve_steady, Controls, Glider};
use crate::onboard::OnboardLog;
use crate::plot::{palette, panels, Panel, Point, Series, Style};

/// The report's figures (paths relative to the output folder).
#[derive(Debug, Default)]
pub struct Figures {
    /// Per wing set, its model-against-experiment figure.
    pub model: Vec<(String, String)>,
    /// Both wing sets at the same controls.
    pub comparison: Option<String>,
    /// The scaling analysis.
    pub scaling: Option<String>,
    /// Per trial, its figure and its snapshots.
    pub trials: Vec<(String, String, Option<String>)>,
    /// The calibration's figures, with their titles.
    pub calibration: Vec<(String, String)>,
    /// Per wing set with a plan, its figure.
    pub plans: Vec<(String, String)>,
}

/// One control setting's steady descents, as the figures draw them.
struct Setting {
    wing: String,
    m0: f64,
    rp1: f64,
    v: f64,
    v_sd: f64,
    g: f64,
    g_sd: f64,
}

fn descent_settings(summary: &[SummaryRow]) -> Vec<Setting> {
    summary
        .iter()
        .filter(|r| r.phase == Phase::Descent)
        .map(|r| Setting {
            wing: r.wing.clone(),
            m0: r.m0_kg,
            rp1: r.rp1_m,
            v: r.speed_m_s_mean.unwrap_or(f64::NAN),
            v_sd: r.speed_m_s_sd.filter(|x| x.is_finite()).unwrap_or(0.0),
            g: r.glide_angle_deg_mean.unwrap_or(f64::NAN),
            g_sd: r.glide_angle_deg_sd.filter(|x| x.is_finite()).unwrap_or(0.0),
        })
        .collect()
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

fn model_curve(g: &Glider, xs: &[f64], controls: impl Fn(f64) -> Controls, scale_x: f64) -> (Vec<Point>, Vec<Point>) {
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

/// Speed (t, |dX/dt|) by central differences `k` samples either side, from (t, x, z) samples.
fn differenced(p: &[(f64, f64, f64)], k: usize) -> Vec<Point> {
    (k..p.len().saturating_sub(k))
        .filter_map(|i| {
            let (a, b) = (p[i - k], p[i + k]);
            let dt = b.0 - a.0;
            (dt > 0.0).then(|| (p[i].0, (b.1 - a.1).hypot(b.2 - a.2) / dt, 0.0))
        })
        .collect()
}

/// Every figure of the report, each drawn by a function of its own.
pub fn write_figures(d: &ReportData) -> Result<Figures> {
    let mut figs = Figures::default();
    let rows = descent_settings(&d.summary);
    model_figures(d, &rows, &mut figs)?;
    let m0_fix = most_common(rows.iter().map(|r| r.m0)).unwrap_or(0.02);
    comparison_figure(d, &rows, m0_fix, &mut figs)?;
    plan_figures(d, &mut figs)?;
    scaling_figure(d, m0_fix, &mut figs)?;
    for (t, data) in d.campaign.trials.iter().zip(&d.trials) {
        if let Some(f) = trial_figure(d, t, data)? {
            figs.trials.push(f);
        }
    }
    calibration_figures(d, &mut figs);
    Ok(figs)
}

/// The identified glider of wing set `w` (the prior's body with the identified coefficients).
fn identified(d: &ReportData, w: &str) -> Option<crate::artifact::Identification> {
    d.wings
        .iter()
        .find(|r| r.wing == w)
        .and_then(|r| r.identification.clone())
}

/// Model against experiment, per wing set: glide angle and speed against r_p1 at the most common
/// m0 and against m0 at the most common r_p1.
fn model_figures(d: &ReportData, rows: &[Setting], figs: &mut Figures) -> Result<()> {
    let (c, out, prior) = (d.campaign, d.out.path(), &d.prior);
    let ident = |w: &str| identified(d, w);
    // Model against experiment, per wing set.
    for w in &c.file.wings {
        let data: Vec<&Setting> = rows.iter().filter(|r| &r.wing == w).collect();
        let Ok(pg) = prior.glider(w) else { continue };
        let idg = ident(w).map(|id| Glider {
            wing: id.wing_set(),
            ..pg
        });
        let m0_fix = most_common(data.iter().map(|r| r.m0)).unwrap_or(0.02);
        let rp1_fix = most_common(data.iter().map(|r| r.rp1)).unwrap_or(0.006);
        let at_m0: Vec<&&Setting> = data.iter().filter(|r| (r.m0 - m0_fix).abs() < 1e-6).collect();
        let at_rp1: Vec<&&Setting> = data.iter().filter(|r| (r.rp1 - rp1_fix).abs() < 1e-6).collect();
        let (r0, r1) = span(&at_m0.iter().map(|r| r.rp1).chain([rp1_fix]).collect::<Vec<_>>());
        let (m0a, m0b) = span(&at_rp1.iter().map(|r| r.m0).chain([m0_fix]).collect::<Vec<_>>());
        let rp1s = grid(r0.max(-0.02), r1, 60);
        let m0s = grid(m0a.max(0.002), m0b, 60);
        let mut ps: Vec<Panel> = Vec::new();
        for (by_rp1, angle) in [(true, true), (true, false), (false, true), (false, false)] {
            let mut series = Vec::new();
            let pts: Vec<Point> = if by_rp1 { &at_m0 } else { &at_rp1 }
                .iter()
                .map(|r| {
                    let x = if by_rp1 { r.rp1 * 1e3 } else { r.m0 * 1e3 };
                    if angle {
                        (x, r.g, r.g_sd)
                    } else {
                        (x, r.v, r.v_sd)
                    }
                })
                .collect();
            for (name, g, style, col) in [
                ("identified", idg, Style::Line, palette(0)),
                ("prior (file)", Some(pg), Style::Dashed, palette(7)),
            ] {
                let Some(g) = g else { continue };
                let (gl, sp) = if by_rp1 {
                    model_curve(
                        &g,
                        &rp1s,
                        |x| Controls {
                            m0_kg: m0_fix,
                            rp1_m: x,
                        },
                        1e3,
                    )
                } else {
                    model_curve(
                        &g,
                        &m0s,
                        |x| Controls {
                            m0_kg: x,
                            rp1_m: rp1_fix,
                        },
                        1e3,
                    )
                };
                series.push(Series {
                    label: format!("model, {name}"),
                    colour: col,
                    style,
                    points: if angle { gl } else { sp },
                });
            }
            series.push(Series {
                label: "experiment (mean ± sd)".into(),
                colour: palette(3),
                style: Style::Points,
                points: pts,
            });
            ps.push(Panel {
                title: if by_rp1 {
                    format!("m0 = {:.0} g", m0_fix * 1e3)
                } else {
                    format!("r_p1 = {:.0} mm", rp1_fix * 1e3)
                },
                x_label: if by_rp1 {
                    "movable-mass displacement r_p1 (mm)".into()
                } else {
                    "net buoyancy m0 (g)".into()
                },
                y_label: if angle {
                    "glide angle θg (deg)".into()
                } else {
                    "speed V (m/s)".into()
                },
                series,
                y_down: false,
                legend_above: false,
            });
        }
        let name = format!("figures/model_{w}");
        panels(
            &out.join(&name),
            &format!("Wing set {w}: steady descents, model against experiment"),
            &ps,
            2,
            (620, 430),
        )?;
        figs.model.push((w.clone(), format!("{name}.png")));
    }
    Ok(())
}

/// Both wing sets at the same controls (m0 = `m0_fix`, r_p1 from 0 to 12 mm).
fn comparison_figure(d: &ReportData, rows: &[Setting], m0_fix: f64, figs: &mut Figures) -> Result<()> {
    let (c, out, prior) = (d.campaign, d.out.path(), &d.prior);
    let ident = |w: &str| identified(d, w);
    let mut pa = Panel {
        title: format!("glide angle at m0 = {:.0} g", m0_fix * 1e3),
        x_label: "r_p1 (mm)".into(),
        y_label: "glide angle θg (deg)".into(),
        ..Default::default()
    };
    let mut pv = Panel {
        title: format!("speed at m0 = {:.0} g", m0_fix * 1e3),
        x_label: "r_p1 (mm)".into(),
        y_label: "speed V (m/s)".into(),
        ..Default::default()
    };
    for (k, w) in c.file.wings.iter().enumerate() {
        let Ok(pg) = prior.glider(w) else { continue };
        let g = ident(w)
            .map(|id| Glider {
                wing: id.wing_set(),
                ..pg
            })
            .unwrap_or(pg);
        let (gl, sp) = model_curve(
            &g,
            &grid(0.0, 0.012, 60),
            |x| Controls {
                m0_kg: m0_fix,
                rp1_m: x,
            },
            1e3,
        );
        let col = palette(2 * k);
        let lab = if ident(w).is_some() { "identified" } else { "prior" };
        pa.series.push(Series {
            label: format!("{w}, model ({lab})"),
            colour: col,
            style: Style::Line,
            points: gl,
        });
        pv.series.push(Series {
            label: format!("{w}, model ({lab})"),
            colour: col,
            style: Style::Line,
            points: sp,
        });
        let d: Vec<&Setting> = rows
            .iter()
            .filter(|r| &r.wing == w && (r.m0 - m0_fix).abs() < 1e-6)
            .collect();
        pa.series.push(Series {
            label: format!("{w}, experiment"),
            colour: col,
            style: Style::Points,
            points: d.iter().map(|r| (r.rp1 * 1e3, r.g, r.g_sd)).collect(),
        });
        pv.series.push(Series {
            label: format!("{w}, experiment"),
            colour: col,
            style: Style::Points,
            points: d.iter().map(|r| (r.rp1 * 1e3, r.v, r.v_sd)).collect(),
        });
    }
    panels(
        &out.join("figures/wings"),
        "Both wing sets at the same controls",
        &[pa, pv],
        2,
        (620, 450),
    )?;
    figs.comparison = Some("figures/wings.png".into());
    Ok(())
}

/// The next trials' plan of each wing set.
fn plan_figures(d: &ReportData, figs: &mut Figures) -> Result<()> {
    let out = d.out.path();
    for w in &d.wings {
        if let Some(p) = &w.plan {
            let name = format!("figures/plan_{}", w.wing);
            crate::plan::figure::plan_figure(p, &out.join(&name))?;
            figs.plans.push((w.wing.clone(), format!("{name}.png")));
        }
    }
    Ok(())
}

/// The scaling analysis of the first wing set: cost index and horizontal speed against scale,
/// one line per r_p1.
fn scaling_figure(d: &ReportData, m0_fix: f64, figs: &mut Figures) -> Result<()> {
    let (c, out, prior) = (d.campaign, d.out.path(), &d.prior);
    let ident = |w: &str| identified(d, w);
    if let Some(w) = c.file.wings.first() {
        if let Ok(pg) = prior.glider(w) {
            let g = ident(w)
                .map(|id| Glider {
                    wing: id.wing_set(),
                    ..pg
                })
                .unwrap_or(pg);
            let scales = grid(0.5, 4.0, 36);
            let mut pt = Panel {
                title: "cost performance index τ = V_h / (V_v m0)".into(),
                x_label: "scale λ".into(),
                y_label: "log10 of τ (τ in 1/kg)".into(),
                ..Default::default()
            };
            let mut ph = Panel {
                title: "horizontal speed".into(),
                x_label: "scale λ".into(),
                y_label: "V_h (m/s)".into(),
                ..Default::default()
            };
            for (k, rp1) in [0.005, 0.007, 0.009].iter().enumerate() {
                if let Ok(t) = scaling_table(
                    &g,
                    Controls {
                        m0_kg: m0_fix,
                        rp1_m: *rp1,
                    },
                    &scales,
                    10.0,
                ) {
                    let col = palette(k);
                    let lab = format!("r_p1 = {:.0} mm at λ = 1", rp1 * 1e3);
                    pt.series.push(Series {
                        label: lab.clone(),
                        colour: col,
                        style: Style::Line,
                        points: t.iter().map(|r| (r.scale, r.cost_index_per_kg.log10(), 0.0)).collect(),
                    });
                    ph.series.push(Series {
                        label: lab,
                        colour: col,
                        style: Style::Line,
                        points: t.iter().map(|r| (r.scale, r.horizontal_speed_m_s, 0.0)).collect(),
                    });
                }
            }
            panels(
                &out.join("figures/scaling"),
                &format!(
                    "Scaling of wing set {w} (m0 = {:.0} g at λ = 1, masses ∝ λ³)",
                    m0_fix * 1e3
                ),
                &[pt, ph],
                2,
                (620, 450),
            )?;
            figs.scaling = Some("figures/scaling.png".into());
        }
    }
    Ok(())
}

/// One trial's figure: the path with the steady segments, depth from video and aligned log, and
/// (with the trajectory method's fit) pitch and speed against its simulation. None for a trial
/// without a track or segments.
fn trial_figure(d: &ReportData, t: &TrialEntry, data: &TrialData) -> Result<Option<(String, String, Option<String>)>> {
    let (Some(rows), Some(seg)) = (&data.track, &data.segment) else {
        return Ok(None);
    };
    let good: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|r| r.quality == Quality::Ok)
        .filter_map(|r| Some((r.t_s, r.x_m?, r.z_m?)))
        .collect();
    let mut ps = path_and_depth(&good, seg, data.log.as_ref());
    let fit = d
        .wings
        .iter()
        .filter_map(|w| w.trajectory.as_ref()?.trajectory.as_ref())
        .flat_map(|tr| tr.trials.iter())
        .find(|f| f.trial_id == t.trial_id);
    if let Some(f) = fit {
        with_simulation(&mut ps, &f.simulated, rows, &good);
    }
    let name = format!("figures/trials/{}", t.trial_id);
    panels(
        &d.out.path().join(&name),
        &format!("Trial {}", t.trial_id),
        &ps,
        2,
        (560, 380),
    )?;
    let snap = d.out.snapshots(&t.trial_id);
    Ok(Some((
        t.trial_id.clone(),
        format!("{name}.png"),
        snap.is_file().then(|| format!("trials/{}/snapshots.png", t.trial_id)),
    )))
}

/// The path in the glide plane with its steady segments, and the depth against time from the
/// video (`good`: the ok frames' (t, x, z)) and from the aligned log.
fn path_and_depth(good: &[(f64, f64, f64)], seg: &SegmentResult, log: Option<&OnboardLog>) -> Vec<Panel> {
    let mut traj = Panel {
        title: "path in the glide plane".into(),
        x_label: "X (m)".into(),
        y_label: "depth Z (m)".into(),
        y_down: true,
        ..Default::default()
    };
    let tracked = good.iter().map(|p| (p.1, p.2, 0.0)).collect();
    traj.series
        .push(Series::new("tracked", palette(0), Style::Line, tracked));
    let mut depth = Panel {
        title: "depth against video time".into(),
        x_label: "t (s)".into(),
        y_label: "depth (m)".into(),
        y_down: true,
        ..Default::default()
    };
    let video = good.iter().map(|p| (p.0, p.2, 0.0)).collect();
    depth.series.push(Series::new("video", palette(0), Style::Line, video));
    for (k, ph) in [&seg.descent, &seg.ascent].iter().enumerate() {
        if let Some(s) = &ph.steady {
            let pts: Vec<Point> = good
                .iter()
                .filter(|p| p.0 >= s.t_from_s && p.0 <= s.t_to_s)
                .map(|p| (p.1, p.2, 0.0))
                .collect();
            traj.series.push(Series::new(
                format!("steady {}", ph.phase),
                palette(3 + k),
                Style::Thick,
                pts,
            ));
        }
    }
    if let (Some(al), Some(log)) = (seg.alignment, log) {
        let pts: Vec<Point> = log
            .samples
            .iter()
            .filter_map(|s| Some((al.to_video(s.t_s), s.depth_m? - al.depth_bias_m, 0.0)))
            .collect();
        let label = format!("log, aligned (offset {:.3} s)", al.offset_s);
        depth.series.push(Series::new(label, palette(1), Style::Dashed, pts));
    }
    vec![traj, depth]
}

/// The trajectory method's simulation `sim` (t, x, z, pitch deg) on the path and depth panels
/// `ps`, and two panels more: pitch and speed against time, from the video (`rows`, and `good`
/// its ok frames' (t, x, z)) and simulated.
fn with_simulation(ps: &mut Vec<Panel>, sim: &[[f64; 4]], rows: &[TrackRow], good: &[(f64, f64, f64)]) {
    let colour = palette(2);
    let path = sim.iter().map(|p| (p[1], p[2], 0.0)).collect();
    ps[0].series.push(Series::new(
        "simulated, identified (trajectory method)",
        colour,
        Style::Dashed,
        path,
    ));
    let depth = sim.iter().map(|p| (p[0], p[2], 0.0)).collect();
    ps[1]
        .series
        .push(Series::new("simulated", colour, Style::Dashed, depth));
    let mut pitch = Panel {
        title: "pitch against video time".into(),
        x_label: "t (s)".into(),
        y_label: "pitch θ (deg)".into(),
        ..Default::default()
    };
    let video_pitch: Vec<Point> = rows
        .iter()
        .filter(|r| r.quality == Quality::Ok)
        .filter_map(|r| Some((r.t_s, r.pitch_deg?, 0.0)))
        .collect();
    pitch
        .series
        .push(Series::new("video", palette(0), Style::Line, video_pitch));
    let sim_pitch = sim.iter().map(|p| (p[0], p[3], 0.0)).collect();
    pitch
        .series
        .push(Series::new("simulated", colour, Style::Dashed, sim_pitch));
    let mut speed = Panel {
        title: "speed over ground against video time".into(),
        x_label: "t (s)".into(),
        y_label: "speed (m/s)".into(),
        ..Default::default()
    };
    // Differences 5 frames either side: 10 frame intervals, whatever the frame rate.
    let span_s = if good.len() > 1 {
        10.0 * (good[good.len() - 1].0 - good[0].0) / (good.len() - 1) as f64
    } else {
        0.0
    };
    let label = format!("video (differences over {span_s:.2} s)");
    speed
        .series
        .push(Series::new(label, palette(0), Style::Line, differenced(good, 5)));
    let sim_pts: Vec<(f64, f64, f64)> = sim.iter().map(|p| (p[0], p[1], p[2])).collect();
    speed.series.push(Series::new(
        "simulated",
        colour,
        Style::Dashed,
        differenced(&sim_pts, 1),
    ));
    ps.push(pitch);
    ps.push(speed);
}

/// The calibration's figures, where the batch wrote them.
fn calibration_figures(d: &ReportData, figs: &mut Figures) {
    let out = d.out.path();
    for (f, title) in [
        ("calibration/reprojection.png", "reprojection errors"),
        (
            "calibration/plane_undistorted.png",
            "undistorted glide-plane view with the detected grid",
        ),
    ] {
        if out.join(f).is_file() {
            figs.calibration.push((f.to_string(), title.to_string()));
        }
    }
}
