//! The plan's figure: the candidate settings (r_p1 across, m0 up) coloured by what a trial there
//! would give in this tank (usable, runs out of depth, leaves the tank or the view, no glide),
//! with the existing settings and the planned ones ringed.

use std::path::Path;

use plotters::style::RGBColor;

use crate::artifact::{Feasibility, Plan};
use crate::error::Result;
use crate::plot::{palette, panels, Panel, Point, Series, Style};

/// Draws `plan`'s figure into `stem.png` and `stem.svg`.
pub fn plan_figure(plan: &Plan, stem: &Path) -> Result<()> {
    let colour = |f: Feasibility| match f {
        Feasibility::Usable => palette(2),
        Feasibility::RunsOutOfDepth => palette(1),
        Feasibility::LeavesTank => palette(5),
        Feasibility::LeavesView => palette(4),
        Feasibility::BeyondAlpha => palette(9),
        Feasibility::NoGlide => RGBColor(200, 200, 200),
    };
    let mut series: Vec<Series> = Feasibility::ALL
        .iter()
        .filter_map(|&f| {
            let points: Vec<Point> = plan
                .candidates
                .iter()
                .filter(|c| c.feasibility == f)
                .map(|c| (c.rp1_m * 1e3, c.m0_kg * 1e3, 0.0))
                .collect();
            let n = points.len();
            (n > 0).then(|| Series {
                label: format!("{} ({n})", f.describe()),
                colour: colour(f),
                style: Style::Markers,
                points,
            })
        })
        .collect();
    if !plan.existing_settings.is_empty() {
        series.push(Series {
            label: "existing trials".into(),
            colour: RGBColor(0, 0, 0),
            style: Style::Rings,
            points: plan
                .existing_settings
                .iter()
                .map(|&(m0, rp1)| (rp1 * 1e3, m0 * 1e3, 0.0))
                .collect(),
        });
    }
    series.push(Series {
        label: format!(
            "planned ({} trials at {} settings)",
            plan.trials.len(),
            plan.settings().len()
        ),
        colour: palette(3),
        style: Style::Rings,
        points: plan
            .trials
            .iter()
            .map(|t| (t.rp1_m * 1e3, t.m0_kg * 1e3, 0.0))
            .collect(),
    });
    let panel = Panel {
        title: format!(
            "wing {}: {} trials in a {} m x {} m tank (turn at {:.2} m), {}-optimal for the {} method",
            plan.wing,
            plan.trials.len(),
            plan.tank_length_m,
            plan.tank_depth_m,
            plan.programmed_depth_m,
            plan.criterion.to_uppercase(),
            plan.method
        ),
        x_label: "movable mass r_p1 (mm)".into(),
        y_label: "net buoyancy m0 (g)".into(),
        series,
        y_down: false,
        legend_above: true,
    };
    panels(stem, "", &[panel], 1, (1000, 640))
}
