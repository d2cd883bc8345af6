//! What the commands print as text: glide tables, steady segments, the run's coefficients, one
//! function per command's output.

use std::path::{Path, PathBuf};

use glidelab::artifact::{Est, Feasibility, FlightReport, Plan, SegmentResult};
use glidelab::calib::Calibration;
use glidelab::model::{Controls, Design, GlideRecord, ScaleRow, Scan, SimRow, StopReason};
use glidelab::pipeline::{BatchSummary, RunSummary};
use glidelab::plan::reported::AGREEMENT;
use glidelab::synth::SynthSummary;
use glidelab::track::TrackSummary;
use glidelab::units::{significant, trimmed};

pub const GLIDE_HEADER: &str = "speed m/s  alpha deg  pitch deg  glide deg  V_h m/s  V_v m/s  stable  residual";

pub fn glide_line(r: &GlideRecord) -> String {
    format!(
        "{:9.5}  {:9.4}  {:9.4}  {:9.4}  {:7.4}  {:7.4}  {:>6}  {:8.1e}",
        r.speed_m_s,
        r.alpha_deg,
        r.pitch_deg,
        r.glide_angle_deg,
        r.horizontal_speed_m_s,
        r.vertical_speed_m_s,
        if r.stable { "yes" } else { "no" },
        r.residual
    )
}

/// `solve`: the steady glides at controls `c` of `what` (the glider file and wing), or why none.
pub fn solutions(what: &str, c: Controls, records: &[GlideRecord], reason: Option<&str>, notes: &[String]) {
    println!("{what}, m0 = {:.4} kg, r_p1 = {:.2} mm", c.m0_kg, c.rp1_m * 1e3);
    match reason {
        Some(r) => println!("no steady glide: {r}"),
        None => {
            println!("  #  {GLIDE_HEADER}");
            for (i, r) in records.iter().enumerate() {
                println!("{:3}  {}", i + 1, glide_line(r));
            }
        }
    }
    notes.iter().for_each(|n| println!("note: {n}"));
}

/// `design`: the controls for the glide asked for, and the forward check.
pub fn design(glide_angle: f64, speed: f64, d: &Design, check: &GlideRecord, notes: &[String]) {
    let (m0, rp1) = (d.controls.m0_kg, d.controls.rp1_m);
    println!(
        "glide {:.3} deg at {:.4} m/s needs m0 = {m0:.6} kg ({:.2} g), r_p1 = {rp1:.6} m ({:.3} mm)",
        glide_angle.to_degrees(),
        speed,
        m0 * 1e3,
        rp1 * 1e3
    );
    println!(
        "angle of attack {:.4} deg, pitch {:.4} deg",
        d.alpha_rad.to_degrees(),
        d.pitch_rad.to_degrees()
    );
    let stable = if check.stable { "stable" } else { "unstable" };
    println!(
        "forward check: V = {:.6} m/s, glide angle {:.6} deg, {stable}",
        check.speed_m_s, check.glide_angle_deg
    );
    notes.iter().for_each(|n| println!("note: {n}"));
}

/// `scan`: what was written, or the whole table.
pub fn scan(what: &str, s: &Scan, output: Option<&Path>) {
    if let Some(p) = output {
        println!(
            "{} control pairs, {} with a steady glide, {} rows written to {}",
            s.controls,
            s.with_glide,
            s.rows.len(),
            p.display()
        );
        return;
    }
    println!("{what}");
    println!("  m0 g  r_p1 mm  {GLIDE_HEADER}");
    for r in &s.rows {
        let (m, p) = (r.m0_kg * 1e3, r.rp1_m * 1e3);
        match r.glide() {
            Some(g) => println!("{m:6.1}  {p:7.2}  {}", glide_line(&g)),
            None => println!("{m:6.1}  {p:7.2}  no glide: {}", r.reason.clone().unwrap_or_default()),
        }
    }
}

/// `scale`: the design at every scale.
pub fn scale(what: &str, c: Controls, dive_depth: f64, rows: &[ScaleRow]) {
    println!(
        "{what}, at scale 1: m0 = {:.1} g, r_p1 = {:.2} mm; dives of {} m",
        c.m0_kg * 1e3,
        c.rp1_m * 1e3,
        dive_depth
    );
    println!(
        "scale  length m   mass kg     m0 kg  V_h m/s  V_v m/s  cost 1/kg  glide ratio  dist/dive m  energy/dive J"
    );
    for r in rows {
        println!(
            "{:5.2}  {:8.3}  {:8.3}  {:8.4}  {:7.4}  {:7.4}  {:9.3}  {:11.3}  {:11.2}  {:13.2}",
            r.scale,
            r.length_m,
            r.mass_kg,
            r.m0_kg,
            r.horizontal_speed_m_s,
            r.vertical_speed_m_s,
            r.cost_index_per_kg,
            r.glide_ratio,
            r.distance_per_dive_m,
            r.energy_per_dive_j
        );
    }
}

/// `simulate`: where the simulation stopped.
pub fn simulation(rows: usize, output: &Path, stop: StopReason, last: &SimRow) {
    println!(
        "{} rows to {}; stopped by {stop:?} at t = {:.2} s, depth {:.3} m, V = {:.4} m/s, glide angle {:.2} deg",
        rows,
        output.display(),
        last.t_s,
        last.z_m,
        last.speed_m_s,
        last.glide_angle_deg.unwrap_or(0.0)
    );
}

/// `synth`: what the campaign holds.
pub fn synthesis(s: &SynthSummary) {
    println!(
        "{}: {} trials ({} reached steady glide on the way down), {} frames, {} calibration views in {:.1} s ({:.1} \
            frames/s)",
        s.output.display(),
        s.trials,
        s.reached_steady,
        s.frames,
        s.calibration_views,
        s.seconds,
        s.frames_per_second
    );
}

/// `calibrate`: the camera and how well it fits.
pub fn calibration(output: &Path, c: &Calibration) {
    let k = &c.intrinsics;
    let rejected: Vec<_> = c.views.iter().filter(|v| !v.used).collect();
    println!(
        "{}: RMS {:.4} px over {} views ({} rejected)",
        output.display(),
        c.rms_px,
        c.views_used(),
        rejected.len()
    );
    println!(
        "fx {:.3} fy {:.3} cx {:.3} cy {:.3} px",
        k.fx_px, k.fy_px, k.cx_px, k.cy_px
    );
    println!(
        "distortion {} = [{}]",
        k.coefficient_names(),
        k.coefficients()
            .iter()
            .map(|d| format!("{d:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for v in rejected {
        println!("rejected {}: {}", v.image, v.reason.clone().unwrap_or_default());
    }
    if let Some(p) = &c.plane {
        println!(
            "glide plane from {}: {} intersections, RMS {:.4} px",
            p.image, p.points, p.rms_px
        );
    }
    println!(
        "detection {:.3} s per view, calibration {:.3} s",
        c.detect_seconds_per_view, c.calibrate_seconds
    );
}

/// `track`: the frames tracked and their qualities.
pub fn track(video: &Path, s: &TrackSummary, output: &Path) {
    println!(
        "{}: {} frames at {} fps tracked in {:.1} s ({:.0} frames/s){}",
        video.display(),
        s.frames_read,
        s.fps,
        s.seconds,
        s.frames_per_second,
        s.peak_rss_mb
            .map(|mb| format!(", peak memory {mb:.0} MB"))
            .unwrap_or_default()
    );
    println!(
        "  ok {}, partial {}, occluded {}, predicted {}, lost {}, out of view {}; the object {}",
        s.ok, s.partial, s.occluded, s.predicted, s.lost, s.out_of_view, s.polarity
    );
    if let Some(d) = &s.drift {
        println!("  {}", d.describe());
    }
    for t in s.truncated.iter().chain(&s.timing) {
        println!("  warning: {t}");
    }
    println!("  track written to {}", output.display());
}

/// `batch`: the trials, the calibration and where the results are.
pub fn batch(s: &BatchSummary) {
    println!(
        "{}: {} trials in {:.1} s on {} threads ({} ok, {} failed, {} tracks reused); {} steady descents, {} steady \
            ascents",
        s.campaign,
        s.trials,
        s.seconds,
        s.threads,
        s.ok,
        s.failed.len(),
        s.tracks_reused,
        s.steady_descents,
        s.steady_ascents
    );
    println!(
        "calibration: RMS {:.3} px over {} views{}",
        s.calibration.rms_px,
        s.calibration.views_used,
        if s.calibration.reused { " (reused)" } else { "" }
    );
    for (id, e) in &s.failed {
        println!("  FAILED {id}: {e}");
    }
    println!("results in {}: segments.csv, summary.csv, status.json", s.out.display());
}

fn fmt_est(e: &Est, digits: usize) -> String {
    format!("{:.*} ± {:.*}", digits, e.value, digits, e.se)
}

pub fn segments(seg: &SegmentResult) {
    if let Some(a) = &seg.alignment {
        println!(
            "log clock: offset {:.4} s, drift {:.0} ppm, depth bias {:.4} m; log and video depths agree to {:.4} m RMS \
                over {} samples",
            a.offset_s, a.drift_ppm, a.depth_bias_m, a.rms_m, a.samples
        );
    }
    for p in [&seg.descent, &seg.ascent] {
        let Some(s) = &p.steady else {
            println!("{}: not steady ({})", p.phase, p.reason.as_deref().unwrap_or(""));
            continue;
        };
        println!(
            "{}: steady from {:.2} s to {:.2} s ({} frames, depth {:.3} to {:.3} m, {:.3} m forward)",
            p.phase, s.t_from_s, s.t_to_s, s.frames, s.depth_from_m, s.depth_to_m, s.distance_m
        );
        println!(
            "  speed {} m/s, glide angle {} deg",
            fmt_est(&s.speed_m_s, 4),
            fmt_est(&s.glide_angle_deg, 3)
        );
        println!(
            "  horizontal {} m/s, vertical (down) {} m/s",
            fmt_est(&s.horizontal_speed_m_s, 4),
            fmt_est(&s.vertical_speed_m_s, 4)
        );
        for (what, e) in [
            ("pitch (video)", &s.pitch_deg),
            ("pitch (log)", &s.log_pitch_deg),
            ("angle of attack", &s.alpha_deg),
        ] {
            if let Some(e) = e {
                println!("  {what} {} deg", fmt_est(e, 3));
            }
        }
    }
}

pub fn run(s: &RunSummary) {
    let b = &s.batch;
    println!(
        "{}: {} trials ({} ok, {} failed, {} tracks reused) in {:.1} s; {} steady descents, {} steady ascents",
        b.campaign,
        b.trials,
        b.ok,
        b.failed.len(),
        b.tracks_reused,
        b.seconds,
        b.steady_descents,
        b.steady_ascents
    );
    for (id, e) in &b.failed {
        println!("  FAILED {id}: {e}");
    }
    for w in &s.wings {
        let truth = s
            .truth
            .as_ref()
            .and_then(|t| t.wings.get(&w.wing))
            .map(|x| x.to_array());
        match (&w.identification, &w.error) {
            (Some(id), _) => println!(
                "wing {}, steady method: {} steady glides at {} settings, chi^2/dof {:.2}",
                w.wing, id.measurements, id.settings, id.chi2_per_dof
            ),
            (None, e) => println!(
                "wing {}, steady method: not identified: {}",
                w.wing,
                e.as_deref().unwrap_or("")
            ),
        }
        match (&w.trajectory, &w.trajectory_error) {
            (Some(id), _) => println!(
                "wing {}, trajectory method: {} trajectories ({} left out) at {} settings",
                w.wing,
                id.measurements,
                id.trajectory.as_ref().map_or(0, |t| t.skipped.len()),
                id.settings
            ),
            (None, e) => println!(
                "wing {}, trajectory method: not identified: {}",
                w.wing,
                e.as_deref().unwrap_or("")
            ),
        }
        match (&w.plan, &w.plan_error) {
            (Some(p), _) => {
                let settings: Vec<String> = p
                    .settings()
                    .iter()
                    .map(|(t, _)| format!("{:.1} g / {:.2} mm", t.m0_kg * 1e3, t.rp1_m * 1e3))
                    .collect();
                let before = p
                    .coefficients
                    .iter()
                    .filter_map(|c| c.se_before.map(|b| b / c.se_after))
                    .fold(f64::NAN, f64::min);
                let gain = if before.is_finite() {
                    format!("standard errors {before:.1} times smaller at least")
                } else {
                    "every coefficient determined".into()
                };
                println!(
                    "wing {}, next trials: {} at {} ({gain}; plan/{}.csv)",
                    w.wing,
                    p.trials.len(),
                    settings.join(", "),
                    w.wing
                );
            }
            (None, e) => println!("wing {}, next trials: no plan: {}", w.wing, e.as_deref().unwrap_or("")),
        }
        if let Some(r) = &w.recommended {
            println!(
                "wing {}, recommended: the {} method: {}",
                w.wing,
                r.method.name(),
                r.reason
            );
        }
        if w.identification.is_none() && w.trajectory.is_none() {
            continue;
        }
        let cell = |id: &Option<glidelab::artifact::Identification>, i: usize| match id {
            Some(id) => {
                let c = &id.coefficients[i];
                format!("{:>10.5} [{:>9.5}, {:>9.5}]", c.value, c.ci_low, c.ci_high)
            }
            None => format!("{:>33}", "-"),
        };
        println!(
            "  coefficient  {:<33}  {:<33}      prior{}",
            "steady [95 % interval]",
            "trajectory [95 % interval]",
            if truth.is_some() { "       truth" } else { "" }
        );
        for (i, name) in glidelab::model::COEFFICIENT_NAMES.iter().enumerate() {
            let prior = w
                .identification
                .as_ref()
                .or(w.trajectory.as_ref())
                .map(|id| id.coefficients[i].prior)
                .unwrap_or(f64::NAN);
            let t = truth.map(|t| format!("  {:>10.5}", t[i])).unwrap_or_default();
            println!(
                "  {:<10}   {}  {}  {:>9.5}{t}",
                name,
                cell(&w.identification, i),
                cell(&w.trajectory, i),
                prior
            );
        }
    }
    println!("report: {}", s.report.display());
}

/// `plan`: the plan's inputs, trials, standard errors, correlations and notes.
pub fn plan(p: &Plan, seconds: f64) {
    let usable = p
        .candidates
        .iter()
        .filter(|c| c.feasibility == Feasibility::Usable)
        .count();
    let others = Feasibility::not_usable(p.candidates.iter().map(|c| c.feasibility));
    println!(
        "wing {}: {} trials, {}-optimal for the {} method, at the coefficients {}; {} existing {} ({:.1} s)",
        p.wing,
        p.trials.len(),
        p.criterion.to_uppercase(),
        p.method,
        p.model,
        p.existing,
        if p.method == "steady" {
            "steady glides"
        } else {
            "trials"
        },
        seconds
    );
    println!(
        "  tank {} m x {} m, release at x = {} m, turn at {} m{}; {} of {} candidate settings usable{}{}",
        trimmed(p.tank_length_m),
        trimmed(p.tank_depth_m),
        trimmed(p.release_x_m),
        trimmed(p.programmed_depth_m),
        p.view
            .map(|v| format!(
                ", camera view x {:.2} to {:.2} m, z {:.2} to {:.2} m",
                v[0], v[1], v[2], v[3]
            ))
            .unwrap_or_default(),
        usable,
        p.candidates.len(),
        if others.is_empty() { "" } else { "; " },
        others.join(", ")
    );
    println!("  noise: {}", p.noise);
    plan_trials(p);
    plan_errors(p);
    let names: Vec<&str> = p.coefficients.iter().map(|c| c.name.as_str()).collect();
    println!(
        "  correlations after: {}",
        correlation_pairs(&names, &p.correlation_after)
    );
    for n in &p.notes {
        println!("  note: {n}");
    }
}

/// The plan's trials, in the order to run them.
fn plan_trials(p: &Plan) {
    println!("  trial   m0 g  r_p1 mm  speed m/s  glide deg  pitch deg  steady depth m  se / final");
    for t in &p.trials {
        let depth = match (t.steady_from_m, t.steady_to_m) {
            (Some(a), Some(b)) => format!("{a:.2} to {b:.2}"),
            _ => "(not steady)".into(),
        };
        println!(
            "  {:5}  {:5.1}  {:7.2}  {:9.4}  {:9.2}  {:9.2}  {:>14}  {:>10}",
            t.trial,
            t.m0_kg * 1e3,
            t.rp1_m * 1e3,
            t.speed_m_s,
            t.glide_angle_deg,
            t.pitch_deg,
            depth,
            t.se_over_final
                .map_or("undetermined".to_string(), |r| format!("{r:.3}"))
        );
    }
}

/// The standard errors before and after the plan, and what the columns mean.
fn plan_errors(p: &Plan) {
    let identified = p.coefficients.iter().any(|c| c.se_identified.is_some());
    // The steady method's prediction simulates campaigns: the range they report and how often
    // they agree with it; the trajectory method's is the information's own.
    let simulated = p.coefficients.iter().any(|c| c.se_after_low.is_some());
    println!(
        "  coefficient      value{}    se before     se after{}  random plan (median of 20)",
        if identified { "  se identified" } else { "" },
        if simulated {
            format!("   80 % of campaigns  within {AGREEMENT}")
        } else {
            String::new()
        }
    );
    for c in &p.coefficients {
        let before = c.se_before.map_or("undetermined".to_string(), |s| format!("{s:.6}"));
        let now = if identified {
            format!(
                " {:>14}",
                c.se_identified.map_or("held".to_string(), |s| format!("{s:.6}"))
            )
        } else {
            String::new()
        };
        let range = c
            .se_after_low
            .zip(c.se_after_high)
            .map_or(String::new(), |(l, h)| format!("{l:.6} to {h:.6}"));
        let within = c.within_1_5.map_or(String::new(), |w| format!("{:.0} %", 100.0 * w));
        let campaigns = if simulated {
            format!(" {range:>19} {within:>11}")
        } else {
            String::new()
        };
        println!(
            "  {:<10} {:10.5}{now} {:>12} {:12.6}{campaigns} {:12.6}",
            c.name, c.value, before, c.se_after, c.se_random_median
        );
    }
    if identified {
        println!(
            "  (se identified: what the identification planned at reports; se before: what the prediction gives \
            for the same trials)"
        );
    }
    if simulated {
        println!(
            "  (se after: the median of what the steady method reports over simulated campaigns; one campaign's \
             reported error falls in the range 80 % of the time, and within a factor {AGREEMENT} of se after \
             as often as \"within {AGREEMENT}\" says)"
        );
    }
    if let Some(all) = p.all_within_1_5() {
        println!(
            "  (every coefficient's reported error within a factor {AGREEMENT} of its se after at once: {:.0} % \
            of campaigns)",
            100.0 * all
        );
    }
}

fn correlation_pairs(names: &[&str], r: &[Vec<f64>]) -> String {
    let mut out = Vec::new();
    for a in 0..names.len() {
        for b in a + 1..names.len() {
            out.push(format!("{}/{} {:+.2}", names[a], names[b], r[a][b]));
        }
    }
    out.join(", ")
}

/// A flight fit: its parameters with their intervals, how well it fits, and the files written.
pub fn flight(r: &FlightReport, files: &[PathBuf]) {
    let f = &r.fit;
    println!(
        "{}: {} dives, {} samples used ({} left out by the masks)",
        r.format,
        r.dives.len(),
        f.samples_used,
        r.masked
            .iter()
            .filter(|(k, _)| *k != "used")
            .map(|(_, n)| n)
            .sum::<usize>()
    );
    println!(
        "  {:<16} {:>13} {:>29} {:>10} {:>10}",
        "parameter", "value", "95 % interval", "se", "se (LS)"
    );
    for e in r.parameters.iter().filter(|e| e.fitted) {
        let line = format!(
            "  {:<16} {:>13} [{:>13}, {:>13}] {:>10.2e} {:>10.2e} {}",
            e.name,
            significant(e.value),
            significant(e.ci_low),
            significant(e.ci_high),
            e.se,
            e.se_white,
            e.unit
        );
        println!("{}", line.trim_end());
    }
    if !r.volume_biases.is_empty() {
        let v: Vec<f64> = r.volume_biases.iter().map(|b| b.value_m3 * 1e6).collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        println!("  volume bias per dive: {lo:.1} to {hi:.1} cm^3 (flight.json has each with its interval)");
    }
    println!(
        "  vertical speed: RMS {:.4} m/s, bias {:+.4} m/s",
        f.vertical_rms_m_s, f.vertical_bias_m_s
    );
    if let (Some(rms), Some(bias)) = (f.speed_rms_m_s, f.speed_bias_m_s) {
        println!(
            "  speed against the measured: RMS {rms:.4} m/s, bias {bias:+.4} m/s ({} samples{})",
            f.speed_samples,
            if r.speed_fitted { ", fitted" } else { ", not fitted" }
        );
    }
    if let Some(m) = f.peer_speed_median_abs_m_s {
        println!(
            "  speed against the file's own model: median |difference| {:.3} cm/s",
            m * 100.0
        );
    }
    for u in &r.undetermined {
        println!("  undetermined: {u}");
    }
    for n in &r.notes {
        println!("  note: {n}");
    }
    for l in &r.left_out {
        println!("  left out: {}: {}", l.dive, l.reason);
    }
    println!(
        "  fitted in {:.3} s ({} iterations), with the jackknife over {} dives in {:.2} s",
        f.fit_seconds, f.iterations, f.jackknife_dives, f.seconds
    );
    for p in files {
        println!("  wrote {}", p.display());
    }
}
