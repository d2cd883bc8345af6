//! The flight fit's page, `index.html`: a maud template over the [`FlightOutcome`] (the fitted
//! parameters with their intervals, the fit's statistics, the dives, the notes and the figures
//! beside it), in the campaign report's style.

use std::path::{Path, PathBuf};

use maud::{html, Markup, PreEscaped, DOCTYPE};

use crate::artifact::FlightReport;
use crate::error::Result;
use crate::flight::FlightOutcome;
use crate::report::html::{num, NL, STYLE};
use crate::units::significant;

/// Writes `index.html` into `dir`.
pub fn write(outcome: &FlightOutcome, dir: &Path) -> Result<PathBuf> {
    let path = dir.join("index.html");
    let speed = dir.join("speed.png").is_file();
    crate::files::write_atomic(&path, page(&outcome.report, speed).as_bytes())?;
    Ok(path)
}

fn page(r: &FlightReport, speed_figure: bool) -> String {
    let f = &r.fit;
    let markup = html! {
        (DOCTYPE) (NL)
        html lang="en" {
            head { meta charset="utf-8"; title { "glidelab flight" } (NL) style { (PreEscaped(STYLE)) } }
            body {
                (NL)
                h1 { "Flight model from " (r.format) } (NL)
                p {
                    (r.dives.len()) " dives from " (r.inputs.join(", ")) "; " (f.samples_used) " samples used; "
                    (model_words(r)) "."
                } (NL)
                h2 { "Parameters" } (NL)
                p.note {
                    "Intervals: 95 %, from the delete-one-dive jackknife (the residuals are correlated in time, so "
                    "dives, not samples, are the independent pieces). The least-squares standard error is shown for "
                    "comparison."
                } (NL)
                (parameters(r))
                @if !r.volume_biases.is_empty() { (biases(r)) }
                h2 { "Fit" } (NL)
                (statistics(r))
                @for u in &r.undetermined { p.bad { (u) } (NL) }
                @for n in &r.notes { p.note { (n) } (NL) }
                h2 { "Figures" } (NL)
                img src="vertical_speed.png" alt="vertical speed per dive"; (NL)
                @if speed_figure { img src="speed.png" alt="speed"; (NL) }
                img src="water_velocity.png" alt="vertical water velocity with depth"; (NL)
                h2 { "Dives" } (NL)
                (dives(r))
                @if !r.left_out.is_empty() {
                    h3 { "Left out" } (NL)
                    ul { @for l in &r.left_out { li { (l.dive) ": " (l.reason) } (NL) } }
                }
                @for w in &r.warnings { p.note { (w) } (NL) }
                p.note {
                    "Files: flight.json (this report), glider.toml (the fitted model), samples.csv (every sample)."
                } (NL)
            }
        }
    };
    markup.into_string()
}

/// The fit's statistics as a table of label and values.
fn statistics(r: &FlightReport) -> Markup {
    let f = &r.fit;
    let row = |label: &str, a: String, b: String| {
        html! { tr { th.l { (label) } td { (a) } td { (b) } } (NL) }
    };
    html! {
        table {
            (row("vertical speed: RMS, bias (m/s)", num(Some(f.vertical_rms_m_s), 4),
                num(Some(f.vertical_bias_m_s), 4)))
            @if let Some(rms) = f.speed_rms_m_s {
                (row("speed against the measured: RMS, bias (m/s)", num(Some(rms), 4), num(f.speed_bias_m_s, 4)))
            }
            @if let Some(m) = f.peer_speed_median_abs_m_s {
                (row("speed against the file's own model: median |difference| (m/s)", num(Some(m), 5), String::new()))
            }
            (row(
                "jackknife dives, iterations; seconds",
                format!("{}, {}", f.jackknife_dives, f.iterations),
                num(Some(f.seconds), 2)
            ))
        } (NL)
    }
}

fn model_words(r: &FlightReport) -> String {
    let model = match r.model {
        crate::flight::fly::ModelKind::Steady => "steady model at the measured pitch".to_string(),
        crate::flight::fly::ModelKind::Dynamic { step_s } => format!("dynamic model, step {step_s} s"),
    };
    let b = match r.buoyancy {
        crate::flight::fly::BuoyancySource::Logged => "the log's own buoyancy",
        crate::flight::fly::BuoyancySource::Volume => "buoyancy from the hull's volume",
    };
    format!("{model}, {b}")
}

fn parameters(r: &FlightReport) -> Markup {
    html! {
        table {
            tr {
                th.l { "parameter" } th { "value" } th { "95 % interval" } th { "se" } th { "least-squares se" }
                th { "start" } th.l { "unit" }
            } (NL)
            @for e in r.parameters.iter().filter(|e| e.fitted) {
                tr {
                    td.l { (e.name) } td { (significant(e.value)) }
                    td { (format!("{} to {}", significant(e.ci_low), significant(e.ci_high))) }
                    td { (format!("{:.2e}", e.se)) } td { (format!("{:.2e}", e.se_white)) }
                    td { (significant(e.start)) } td.l { (e.unit) }
                } (NL)
            }
        } (NL)
    }
}

fn biases(r: &FlightReport) -> Markup {
    html! {
        h3 { "Volume bias per dive" } (NL)
        table {
            tr { th.l { "dive" } th { "bias (cm^3)" } th { "95 % interval (cm^3)" } } (NL)
            @for b in &r.volume_biases {
                tr {
                    td.l { (b.dive) } td { (format!("{:.1}", b.value_m3 * 1e6)) }
                    td { (format!("{:.1} to {:.1}", b.ci_low_m3 * 1e6, b.ci_high_m3 * 1e6)) }
                } (NL)
            }
        } (NL)
    }
}

fn dives(r: &FlightReport) -> Markup {
    html! {
        table {
            tr {
                th.l { "dive" } th { "samples" } th { "used" } th { "deepest (m)" } th { "vertical RMS (m/s)" }
                th { "vertical bias (m/s)" } th { "speed RMS (m/s)" }
            } (NL)
            @for d in &r.dives {
                tr {
                    td.l { (d.dive) } td { (d.samples) } td { (d.used) } td { (num(Some(d.max_depth_m), 1)) }
                    td { (num(Some(d.vertical_rms_m_s), 4)) } td { (num(Some(d.vertical_bias_m_s), 4)) }
                    td { (num(d.speed_rms_m_s, 4)) }
                } (NL)
            }
        } (NL)
    }
}
