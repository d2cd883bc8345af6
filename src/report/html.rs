//! The report page, `index.html`: a maud template (compile-checked, text escaped by maud) over a
//! [`ReportData`] and the [`Figures`] drawn from it. Self-contained: figures beside it, relative
//! links, no server needed. Each block ends its line, so the page reads well as source too.

use maud::{html, Markup, PreEscaped, DOCTYPE};

use super::figures::Figures;
use super::{ReportData, WingResult};
use crate::artifact::{Feasibility, Identification, Phase, Plan, SegmentRow, TrialStatus};
use crate::identify::Method;
use crate::model::COEFFICIENT_NAMES;
use crate::plan::reported::AGREEMENT;
use crate::units::trimmed;

pub(crate) const STYLE: &str = concat!(
    "body{font-family:sans-serif;max-width:1250px;margin:2em auto;color:#222;line-height:1.4}",
    "table{border-collapse:collapse;margin:0.6em 0;font-size:0.9em}",
    "td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}",
    "th{background:#f0f0f0}td.l,th.l{text-align:left}.bad{color:#b00}.ok{color:#070}",
    "img{max-width:100%;border:1px solid #ddd;margin:0.4em 0}",
    ".note{color:#555;font-size:0.9em}"
);

/// A line break in the page's source.
pub(crate) const NL: PreEscaped<&str> = PreEscaped("\n");

/// The RMS residual of channel `ch` among `v` (2 decimals), or a dash where there is none.
fn channel_rms(v: &[crate::artifact::ChannelRms], ch: &str) -> String {
    v.iter()
        .find(|c| c.channel == ch)
        .map(|c| format!("{:.2}", c.rms))
        .unwrap_or_else(|| "–".into())
}

/// A number with `d` decimals, or a dash where there is none.
pub(crate) fn num(v: Option<f64>, d: usize) -> String {
    v.filter(|x| x.is_finite())
        .map(|x| format!("{x:.d$}"))
        .unwrap_or_else(|| "–".into())
}

/// The page.
pub fn page(d: &ReportData, figs: &Figures) -> String {
    let c = d.campaign;
    let name = &c.file.name;
    let counts = d.counts();
    let markup = html! {
        (DOCTYPE) (NL)
        html lang="en" {
            head { meta charset="utf-8"; title { "glidelab: " (name) } (NL) style { (PreEscaped(STYLE)) } }
            body {
                (NL)
                h1 { "Glide campaign " (name) } (NL)
                p {
                    (c.trials.len()) " trials (" (c.file.wings.len()) " wing sets: " (c.file.wings.join(", ")) "); "
                    (counts.ok) " ok, " (counts.failed) " failed; " (counts.steady_descents) " steady descents and "
                    (counts.steady_ascents) " steady ascents found."
                } (NL)
                h2 { "Identified coefficients" } (NL)
                p.note {
                    "Two methods. Steady: the steady segments' speed, glide angle and pitch against the steady "
                    "solution, each segment corrected for the approach to the steady glide it still carries, with "
                    "an extra scatter per channel (currents) estimated from the residuals and the delete-one-trial "
                    "jackknife as a floor of the errors. Trajectory: the dynamics integrated from each release "
                    "with the logged controls and fitted to every tracked frame and log sample, the release "
                    "transient included, with each trial's release and current fitted beside the coefficients "
                    "(a constant current, and a random one by the filter-error method, the two averaged); its "
                    "intervals come from the jackknife over settings where trials repeat them (repeats share the "
                    "tracker's errors), each standard error at least the jackknife over trials', with the glide "
                    "plane's calibration "
                    "added. Recommended: the "
                    "trajectory method unless the steady glides contradict it (a coefficient fitted by both "
                    "differing by more than the Bonferroni limit for the compared coefficients at 5 %, in "
                    "standard errors of the difference, 2.64 for six); then the steady method, whose "
                    "intervals do not rest on the whole trajectory's model. Either alone where the other did "
                    "not identify the wing set."
                } (NL)
                @for w in &d.wings {
                    h3 { "Wing set " (w.wing) } (NL)
                    (side_by_side(d, w))
                    h4 { "Steady method" } (NL)
                    @match &w.identification {
                        None => { p.bad { "Not identified: " (w.error.as_deref().unwrap_or("")) } (NL) }
                        Some(id) => { (coefficients(d, &w.wing, id, &format!("identified/{}", w.wing))) }
                    }
                    h4 { "Trajectory method" } (NL)
                    @match &w.trajectory {
                        None => { p.bad { "Not identified: " (w.trajectory_error.as_deref().unwrap_or("")) } (NL) }
                        Some(id) => { (coefficients(d, &w.wing, id, &format!("identified/{}-trajectory", w.wing))) }
                    }
                    h4 { "Next trials" } (NL)
                    @match &w.plan {
                        None => { p.bad { "No plan: " (w.plan_error.as_deref().unwrap_or("")) } (NL) }
                        Some(p) => { (next_trials(p, figs.plans.iter().find(|f| f.0 == w.wing).map(|f| f.1.as_str()))) }
                    }
                }
                h2 { "Model against experiment" } (NL)
                p.note {
                    "Experiment: mean and standard deviation over the repeats of each setting (steady descents). "
                    "Model: the steady solution for the identified coefficients (solid) and the glider file's "
                    "prior (dashed)."
                } (NL)
                @for (w, f) in &figs.model {
                    img src=(f) alt={ "model against experiment, wing set " (w) }; (NL)
                }
                @if let Some(f) = &figs.comparison {
                    img src=(f) alt="both wing sets"; (NL)
                }
                @if let Some(f) = &figs.scaling {
                    h2 { "Scaling analysis" } (NL) img src=(f) alt="scaling"; (NL)
                }
                (calibration(d, figs))
                (trials(d))
                h2 { "Trial figures" } (NL)
                @for (id, f, snap) in &figs.trials {
                    h3 { (id) } (NL)
                    img src=(f) alt={ "trial " (id) }; (NL)
                    @if let Some(s) = snap {
                        img src=(s) alt={ "superimposed snapshots of trial " (id) }; (NL)
                    }
                }
                p.note {
                    "Prior coefficients from " (c.file.glider.display()) ". Written by glidelab "
                    (env!("CARGO_PKG_VERSION")) "."
                } (NL)
            }
        }
        (NL)
    };
    markup.into_string()
}

/// The plan for a wing set's next trials: the settings grouped with their repeats, the standard
/// errors before and after, what the plan fixes, and the feasible-region figure `fig`.
fn next_trials(p: &Plan, fig: Option<&str>) -> Markup {
    let usable = p
        .candidates
        .iter()
        .filter(|c| c.feasibility == Feasibility::Usable)
        .count();
    html! {
        p.note {
            (p.trials.len()) " more trials chosen " (p.criterion.to_uppercase()) "-optimal for the " (p.method)
            " method at the coefficients " (p.model) ", among " (usable) " of " (p.candidates.len())
            " candidate settings that settle in view in this tank (" (trimmed(p.tank_length_m)) " m by "
            (trimmed(p.tank_depth_m)) " m, turn at " (trimmed(p.programmed_depth_m)) " m), given the "
            (p.existing) " steady glides run so far. Noise: " (p.noise) ". The standard errors predicted, now "
            "and after the plan, are the median of what the steady method reports over simulated campaigns; "
            "beside those identified, the predicted ones for the trials run so far show how far to trust the "
            "prediction. The plan file: plan/" (p.wing) ".json (its trials plan/" (p.wing) ".csv)."
        } (NL)
        table {
            tr {
                th { "m0 (g)" } th { "r_p1 (mm)" } th { "trials" } th { "speed (m/s)" } th { "glide angle (deg)" }
                th { "steady from (m)" } th { "to (m)" }
            } (NL)
            @for (t, n) in p.settings() {
                tr {
                    td { (format!("{:.1}", t.m0_kg * 1e3)) } td { (format!("{:.2}", t.rp1_m * 1e3)) } td { (n) }
                    td { (num(Some(t.speed_m_s), 4)) } td { (num(Some(t.glide_angle_deg), 2)) }
                    td { (num(t.steady_from_m, 2)) } td { (num(t.steady_to_m, 2)) }
                } (NL)
            }
        } (NL)
        table {
            tr {
                th.l { "coefficient" } th { "value" } th { "se now, identified" } th { "se now, predicted" }
                th { "se after the plan" } th { "80 % of campaigns report" }
                th { "campaigns within a factor " (AGREEMENT) " of se after" }
                th { "se after a random plan (median of 20)" }
            } (NL)
            @for c in &p.coefficients {
                @let range = c
                    .se_after_low
                    .zip(c.se_after_high)
                    .map_or(String::new(), |(l, h)| format!("{l:.6} to {h:.6}"));
                tr {
                    td.l { (c.name) } td { (format!("{:.5}", c.value)) } td { (num(c.se_identified, 6)) }
                    td { (num(c.se_before, 6)) } td { (format!("{:.6}", c.se_after)) } td { (range) }
                    td { (c.within_1_5.map_or(String::new(), |w| format!("{:.0} %", 100.0 * w))) }
                    td { (format!("{:.6}", c.se_random_median)) }
                } (NL)
            }
        } (NL)
        @if let Some(all) = p.all_within_1_5() {
            p.note {
                "One campaign's reported errors all lie within a factor " (AGREEMENT)
                " of those predicted after the plan in " (format!("{:.0} %", 100.0 * all)) " of simulated campaigns."
            } (NL)
        }
        ul { @for n in &p.notes { li.note { (n) } (NL) } } (NL)
        @if let Some(f) = fig { img src=(f) alt={ "feasible settings and the plan, wing set " (p.wing) }; (NL) }
    }
}

/// Both methods' estimates of a wing set in one table, with the truth where known.
fn side_by_side(d: &ReportData, w: &WingResult) -> Markup {
    let truth = d
        .truth
        .as_ref()
        .and_then(|t| t.wings.get(&w.wing))
        .map(|x| x.to_array());
    let cell = |id: &Option<Identification>, i: usize| -> Markup {
        match id.as_ref().map(|id| &id.coefficients[i]) {
            Some(c) if c.fitted => {
                let inside = truth.map(|t| c.ci_low <= t[i] && t[i] <= c.ci_high);
                let class = match inside {
                    Some(true) => "ok",
                    Some(false) => "bad",
                    None => "",
                };
                html! { td class=(class) { (interval_text(c)) } }
            }
            Some(c) => html! { td { (interval_text(c)) } },
            None => html! { td { "–" } },
        }
    };
    let mark = |m: Method| match &w.recommended {
        Some(r) if r.method == m => " (recommended)",
        _ => "",
    };
    html! {
        @if let Some(r) = &w.recommended {
            p { strong { "Recommended: the " (r.method.name()) " method" } ": " (r.reason) "." } (NL)
        }
        table {
            tr {
                th.l { "coefficient" }
                th { "steady method" (mark(Method::Steady)) " [95 % interval]" }
                th { "trajectory method" (mark(Method::Trajectory)) " [95 % interval]" }
                @if truth.is_some() { th { "truth" } }
            } (NL)
            @for (i, name) in COEFFICIENT_NAMES.iter().enumerate() {
                tr {
                    td.l { (name) } (cell(&w.identification, i)) (cell(&w.trajectory, i))
                    @if let Some(t) = truth { td { (format!("{:.5}", t[i])) } }
                } (NL)
            }
        } (NL)
    }
}

/// A coefficient as a table cell says it: its value and 95 % interval, or that it was held.
fn interval_text(c: &crate::artifact::Coefficient) -> String {
    if c.fitted {
        format!("{:.5} [{:.5}, {:.5}]", c.value, c.ci_low, c.ci_high)
    } else {
        format!("{:.5} (held)", c.value)
    }
}

/// The two current models' own results beside their average (the trajectory method's `averaged`).
fn current_models(id: &Identification, t: &crate::artifact::TrajectoryReport) -> Markup {
    html! {
        p.note { "The result above averages the trajectory method's two models of the water, each here:" } (NL)
        table {
            tr {
                th.l { "coefficient" } th { "average [95 % interval]" }
                @for m in &t.averaged_from { th { (m.model_words()) } }
            } (NL)
            @for (i, co) in id.coefficients.iter().enumerate() {
                tr {
                    td.l { (co.name) } td { (interval_text(co)) }
                    @for m in &t.averaged_from { td { (m.coefficients.get(i).map(interval_text).unwrap_or_default()) } }
                } (NL)
            }
        } (NL)
    }
}

/// One method's identification of a wing set, with the truth beside it where the campaign
/// carries it; `stem` is the path of its files without extension.
fn coefficients(d: &ReportData, wing: &str, id: &Identification, stem: &str) -> Markup {
    let truth = d.truth.as_ref().and_then(|t| t.wings.get(wing)).map(|x| x.to_array());
    html! {
        @if let Some(t) = &id.trajectory {
            p {
                (t.trials.len()) " whole trajectories at " (id.settings) " settings (" (id.residual_count)
                " measured values); " (t.skipped.len()) " trials left out; start from " (id.start_method)
                "; intervals: " (id.interval_method) "."
            } (NL)
        } @else {
            p {
                (id.measurements) " steady glides at " (id.settings) " settings; χ²/dof = "
                (format!("{:.3}", id.chi2_per_dof)) " (" (id.dof) " dof)"
                @if id.covariance_scaled { ", so the standard errors are scaled by its root" }
                "; start from " (id.start_method) "; leave-one-setting-out prediction error "
                (num(id.loo_rms_speed_pct, 2)) " % in speed, " (num(id.loo_rms_glide_angle_deg, 3))
                " deg in glide angle (RMS)."
            } (NL)
        }
        table {
            tr {
                th.l { "coefficient" } th { "value" } th { "se" } th { "95 % interval" } th { "prior (file)" }
                @if truth.is_some() { th { "truth" } th { "error" } th { "truth in interval" } }
            } (NL)
            @for (i, co) in id.coefficients.iter().enumerate() {
                tr {
                    td.l { (COEFFICIENT_NAMES[i]) } td { (format!("{:.5}", co.value)) }
                    @if co.fitted {
                        td { (format!("{:.5}", co.se)) } td { (format!("[{:.5}, {:.5}]", co.ci_low, co.ci_high)) }
                    } @else {
                        td colspan="2" { "held at the file's value" }
                    }
                    td { (format!("{:.5}", co.prior)) }
                    @if let Some(t) = truth {
                        @let inside = co.ci_low <= t[i] && t[i] <= co.ci_high;
                        td { (format!("{:.5}", t[i])) }
                        td {
                            @if t[i].abs() > 1e-9 { (format!("{:+.1} %", 100.0 * (co.value / t[i] - 1.0))) }
                            @else { (format!("{:+.4}", co.value - t[i])) }
                        }
                        td class=(if inside { "ok" } else { "bad" }) {
                            (if !co.fitted { "–" } else if inside { "yes" } else { "no" })
                        }
                    }
                } (NL)
            }
        } (NL)
        @for u in id.undetermined.iter().chain(&id.notes) {
            p.note { (u) } (NL)
        }
        @if let Some(t) = &id.trajectory {
            p.note { (crate::identify::chain_words(t)) } (NL)
            @if !t.averaged_from.is_empty() { (current_models(id, t)) }
            @for k in &t.skipped {
                p.bad { "Left out: " (k.trial_id) ": " (k.reason) } (NL)
            }
            table {
                tr {
                    th.l { "trial" } th { "release (s)" } th { "current u, w (mm/s)" } th { "RMS x, z (mm)" }
                    th { "RMS pitch (deg)" } th { "left out, predicted: RMS z (mm)" }
                } (NL)
                @for tr in &t.trials {
                    @let current = format!(
                        "{:+.2} ± {:.2}, {:+.2} ± {:.2}",
                        tr.current_u_mm_s, tr.current_u_se_mm_s, tr.current_w_mm_s, tr.current_w_se_mm_s
                    );
                    tr {
                        td.l { (tr.trial_id) } td { (format!("{:.3}", tr.release_s)) } td { (current) }
                        td { (channel_rms(&tr.rms, "x")) ", " (channel_rms(&tr.rms, "z")) }
                        td { (channel_rms(&tr.rms, "pitch")) } td { (channel_rms(&tr.loo_rms, "z")) }
                    } (NL)
                }
            } (NL)
        }
        p.note {
            "Glider file with this wing set: " a href={ (stem) ".toml" } { (stem) ".toml" }
            " (use it with " code { "glidelab solve" } "); full report "
            a href={ (stem) ".json" } { (stem) ".json" } "."
        } (NL)
    }
}

/// The calibration: numbers, rejected views and its diagnostic figures.
fn calibration(d: &ReportData, figs: &Figures) -> Markup {
    let k = &d.calibration;
    html! {
        h2 { "Calibration" } (NL)
        p {
            "RMS reprojection error " (format!("{:.3}", k.rms_px)) " px over " (k.views_used) " views; glide plane "
            (num(k.plane_rms_px, 3)) " px RMS. fx = " (format!("{:.2}", k.fx_px)) " px, fy = "
            (format!("{:.2}", k.fy_px))
            " px, cx = " (format!("{:.2}", k.cx_px)) " px, cy = " (format!("{:.2}", k.cy_px)) " px; distortion ("
            (crate::camera::coefficient_names(k.distortion.len())) ") = "
            (k.distortion.iter().map(|v| format!("{v:.5}")).collect::<Vec<_>>().join(" "))
            ". Camera file: " a href="camera.yaml" { "camera.yaml" } "."
        } (NL)
        @for (v, why) in &k.views_rejected {
            p.note { "View rejected: " (v) ": " (why) } (NL)
        }
        @for (f, title) in &figs.calibration {
            figure { img src=(f) alt=(title); figcaption.note { (title) } } (NL)
        }
    }
}

/// A trial's notes: its warnings, its error, and why its descent never became steady.
fn notes(s: Option<&TrialStatus>, row: Option<&SegmentRow>) -> String {
    let mut notes: Vec<String> = s.map(|s| s.warnings.clone()).unwrap_or_default();
    notes.extend(s.and_then(|s| s.error.clone()));
    if let Some(r) = row.filter(|r| !r.steady) {
        notes.push(r.reason.clone().unwrap_or_default());
    }
    notes.join("; ")
}

/// The table of trials: status, the steady descent's numbers, and notes (warnings, errors, why a
/// descent never became steady).
fn trials(d: &ReportData) -> Markup {
    html! {
        h2 { "Trials" } (NL)
        table {
            tr {
                th.l { "trial" } th.l { "wing" } th { "m0 (g)" } th { "r_p1 (mm)" } th.l { "status" } th.l { "descent" }
                th { "V (m/s)" } th { "θg (deg)" } th { "pitch (deg)" } th { "α (deg)" } th { "log offset (s)" }
                th.l { "notes" }
            } (NL)
            @for t in &d.campaign.trials {
                @let s = d.statuses.iter().find(|s| s.trial_id == t.trial_id);
                @let ok = s.is_some_and(|s| s.ok());
                @let row = d.segments.iter().find(|r| r.trial_id == t.trial_id && r.phase == Phase::Descent);
                tr {
                    td.l { (t.trial_id) } td.l { (t.wing) } td { (format!("{:.1}", t.m0_kg * 1e3)) }
                    td { (format!("{:.1}", t.rp1_m * 1e3)) }
                    td class={ "l " (if ok { "ok" } else { "bad" }) } { (if ok { "ok" } else { "failed" }) }
                    @match row {
                        Some(r) if r.steady => {
                            td.l { "steady" }
                            td { (num(r.speed_m_s, 4)) " ± " (num(r.speed_se_m_s, 4)) }
                            td { (num(r.glide_angle_deg, 2)) " ± " (num(r.glide_angle_se_deg, 2)) }
                            td { (num(r.pitch_deg, 2)) } td { (num(r.alpha_deg, 2)) } td { (num(r.log_offset_s, 3)) }
                        }
                        Some(r) => { td.l { "not steady" } td {} td {} td {} td {} td { (num(r.log_offset_s, 3)) } }
                        None => { td.l { "–" } td {} td {} td {} td {} td {} }
                    }
                    td class="l note" { (notes(s, row)) }
                } (NL)
            }
        } (NL)
        p.note {
            "Tables: " a href="segments.csv" { "segments.csv" } " (every trial and phase), "
            a href="summary.csv" { "summary.csv" }
            " (per setting), " a href="status.json" { "status.json" } "."
        } (NL)
    }
}
