//! The flight fit's figures (PNG and SVG through [`crate::plot`]): modelled against measured
//! vertical speed per dive, speed against a measured (or the file's own modelled) speed, and the
//! vertical water velocity with depth. [`draw`] writes those the data allow.

use std::path::{Path, PathBuf};

use crate::artifact::FlightRow;
use crate::error::Result;
use crate::flight::mask::Mask;
use crate::flight::FlightOutcome;
use crate::plot::{palette, panels, Panel, Point, Series, Style};

/// The most dives the per-dive figure shows (the first ones; the table has them all).
pub const MAX_DIVE_PANELS: usize = 24;
/// Panels per row of the per-dive figure.
const DIVE_COLUMNS: usize = 4;
/// Depth bins of the water-velocity profile.
const PROFILE_BINS: usize = 40;
/// Every n-th sample drawn as a point where there are more than this many (the figures stay light).
const MAX_POINTS: usize = 6000;
/// Markers of the samples used per dive panel: more hide the measured line beneath them.
const MAX_DIVE_MARKERS: usize = 120;

/// Draws the figures into `dir`; returns the PNGs written.
pub fn draw(outcome: &FlightOutcome, dir: &Path) -> Result<Vec<PathBuf>> {
    let rows = &outcome.rows;
    let mut out = Vec::new();
    let stem = dir.join("vertical_speed");
    panels(
        &stem,
        "Vertical speed, modelled and measured (positive up)",
        &dive_panels(rows),
        DIVE_COLUMNS,
        (420, 300),
    )?;
    out.push(stem.with_extension("png"));
    if let Some(p) = speed_panels(rows) {
        let stem = dir.join("speed");
        panels(&stem, "Speed through the water", &p, p.len(), (520, 460))?;
        out.push(stem.with_extension("png"));
    }
    let stem = dir.join("water_velocity");
    let profiles = profile_panels(rows);
    panels(
        &stem,
        "Vertical water velocity (measured minus modelled) with depth",
        &profiles,
        profiles.len(),
        (520, 560),
    )?;
    out.push(stem.with_extension("png"));
    Ok(out)
}

fn used(r: &FlightRow) -> bool {
    r.mask == Mask::Used.word()
}

/// The dives in table order.
fn dives(rows: &[FlightRow]) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for r in rows {
        if names.last() != Some(&r.dive.as_str()) && !names.contains(&r.dive.as_str()) {
            names.push(&r.dive);
        }
    }
    names
}

/// One panel per dive: measured (grey), modelled over the samples used (blue) and elsewhere
/// (dashed), against minutes since the dive's start.
fn dive_panels(rows: &[FlightRow]) -> Vec<Panel> {
    dives(rows)
        .into_iter()
        .take(MAX_DIVE_PANELS)
        .map(|name| {
            let mine: Vec<&FlightRow> = rows.iter().filter(|r| r.dive == name).collect();
            let t0 = mine.first().map_or(0.0, |r| r.t_s);
            let at = |r: &FlightRow, v: f64| -> Point { ((r.t_s - t0) / 60.0, 100.0 * v, 0.0) };
            let measured: Vec<Point> = mine
                .iter()
                .filter(|r| r.vertical_measured_m_s.is_finite())
                .map(|r| at(r, r.vertical_measured_m_s))
                .collect();
            let model: Vec<Point> = mine.iter().map(|r| at(r, r.vertical_model_m_s)).collect();
            let model_used: Vec<Point> = mine
                .iter()
                .filter(|r| used(r))
                .map(|r| at(r, r.vertical_model_m_s))
                .collect();
            Panel {
                title: name.to_string(),
                x_label: "min".into(),
                y_label: "cm/s".into(),
                series: vec![
                    Series::new("measured", palette(7), Style::Line, measured),
                    Series::new("model", palette(0), Style::Dashed, model),
                    Series::new(
                        "model, samples used",
                        palette(0),
                        Style::Markers,
                        thin(model_used, MAX_DIVE_MARKERS),
                    ),
                ],
                ..Panel::default()
            }
        })
        .collect()
}

/// Every n-th point, so that at most `most` are drawn.
fn thin(points: Vec<Point>, most: usize) -> Vec<Point> {
    let step = points.len().div_ceil(most).max(1);
    points.into_iter().step_by(step).collect()
}

/// Modelled speed against a measured speed and against the file's own model, where there are any.
fn speed_panels(rows: &[FlightRow]) -> Option<Vec<Panel>> {
    let mut out = Vec::new();
    for (title, label, get) in [
        (
            "against the measured speed",
            "measured (ADCP), m/s",
            (|r: &FlightRow| r.speed_measured_m_s) as fn(&FlightRow) -> Option<f64>,
        ),
        (
            "against the file's own model",
            "the file's modelled speed, m/s",
            |r: &FlightRow| r.speed_peer_m_s,
        ),
    ] {
        let pts: Vec<Point> = rows
            .iter()
            .filter(|r| used(r))
            .filter_map(|r| Some((get(r)?, r.speed_m_s, 0.0)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let hi = pts.iter().map(|p| p.0.max(p.1)).fold(0.0, f64::max);
        out.push(Panel {
            title: format!("Modelled speed {title}"),
            x_label: label.into(),
            y_label: "modelled, m/s".into(),
            series: vec![
                Series::new("samples used", palette(0), Style::Markers, thin(pts, MAX_POINTS)),
                Series::new("equal", palette(7), Style::Dashed, vec![(0.0, 0.0, 0.0), (hi, hi, 0.0)]),
            ],
            ..Panel::default()
        });
    }
    (!out.is_empty()).then_some(out)
}

/// The vertical water velocity against depth (samples used, with the mean in depth bins), and
/// the speed residual against depth where a speed was measured.
fn profile_panels(rows: &[FlightRow]) -> Vec<Panel> {
    let water: Vec<Point> = rows
        .iter()
        .filter(|r| used(r) && r.water_vertical_m_s.is_finite())
        .map(|r| (100.0 * r.water_vertical_m_s, r.depth_m, 0.0))
        .collect();
    let mut out = vec![profile("Vertical water velocity", "cm/s (up positive)", &water)];
    let speed: Vec<Point> = rows
        .iter()
        .filter(|r| used(r))
        .filter_map(|r| Some((100.0 * (r.speed_m_s - r.speed_measured_m_s?), r.depth_m, 0.0)))
        .collect();
    if !speed.is_empty() {
        out.push(profile("Speed: modelled minus measured", "cm/s", &speed));
    }
    out
}

/// One profile panel: the points (value, depth) and their mean in depth bins, depth downwards.
fn profile(title: &str, x_label: &str, pts: &[Point]) -> Panel {
    Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "depth, m".into(),
        series: vec![
            Series::new(
                "samples used",
                palette(7),
                Style::Markers,
                thin(pts.to_vec(), MAX_POINTS),
            ),
            Series::new("mean in depth bins", palette(3), Style::Line, binned(pts)),
        ],
        y_down: true,
        ..Panel::default()
    }
}

/// The mean of x in [`PROFILE_BINS`] bins of y (points (x, y)), as (mean, bin centre).
fn binned(pts: &[Point]) -> Vec<Point> {
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !(hi > lo) {
        return Vec::new();
    }
    let width = (hi - lo) / PROFILE_BINS as f64;
    let mut sums = vec![(0.0, 0usize); PROFILE_BINS];
    for p in pts {
        let k = (((p.1 - lo) / width) as usize).min(PROFILE_BINS - 1);
        sums[k].0 += p.0;
        sums[k].1 += 1;
    }
    sums.iter()
        .enumerate()
        .filter(|(_, s)| s.1 > 0)
        .map(|(k, s)| (s.0 / s.1 as f64, lo + (k as f64 + 0.5) * width, 0.0))
        .collect()
}
