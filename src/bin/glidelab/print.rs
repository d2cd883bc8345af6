//! What the commands print as text: glide tables, steady segments, the run's coefficients.

use glidelab::artifact::{Est, SegmentResult};
use glidelab::model::GlideRecord;
use glidelab::pipeline::RunSummary;

pub const GLIDE_HEADER: &str = "speed m/s  alpha deg  pitch deg  glide deg  V_h m/s  V_v m/s  stable  residual";

pub fn glide_line(r: &GlideRecord) -> String {
    format!(
        "{:9.5}  {:9.4}  {:9.4}  {:9.4}  {:7.4}  {:7.4}  {:>6}  {:8.1e}",
        r.speed_m_s, r.alpha_deg, r.pitch_deg, r.glide_angle_deg, r.horizontal_speed_m_s, r.vertical_speed_m_s, if r.stable { "yes" } else { "no" }, r.residual
    )
}

fn fmt_est(e: &Est, digits: usize) -> String {
    format!("{:.*} ± {:.*}", digits, e.value, digits, e.se)
}

pub fn segments(seg: &SegmentResult) {
    if let Some(a) = &seg.alignment {
        println!(
            "log clock: offset {:.4} s, drift {:.0} ppm, depth bias {:.4} m; log and video depths agree to {:.4} m RMS over {} samples",
            a.offset_s, a.drift_ppm, a.depth_bias_m, a.rms_m, a.samples
        );
    }
    for p in [&seg.descent, &seg.ascent] {
        let Some(s) = &p.steady else {
            println!("{}: not steady ({})", p.phase, p.reason.as_deref().unwrap_or(""));
            continue;
        };
        println!("{}: steady from {:.2} s to {:.2} s ({} frames, depth {:.3} to {:.3} m, {:.3} m forward)", p.phase, s.t_from_s, s.t_to_s, s.frames, s.depth_from_m, s.depth_to_m, s.distance_m);
        println!("  speed {} m/s, glide angle {} deg", fmt_est(&s.speed_m_s, 4), fmt_est(&s.glide_angle_deg, 3));
        println!("  horizontal {} m/s, vertical (down) {} m/s", fmt_est(&s.horizontal_speed_m_s, 4), fmt_est(&s.vertical_speed_m_s, 4));
        for (what, e) in [("pitch (video)", &s.pitch_deg), ("pitch (log)", &s.log_pitch_deg), ("angle of attack", &s.alpha_deg)] {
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
        b.campaign, b.trials, b.ok, b.failed.len(), b.tracks_reused, b.seconds, b.steady_descents, b.steady_ascents
    );
    for (id, e) in &b.failed {
        println!("  FAILED {id}: {e}");
    }
    for w in &s.wings {
        let truth = s.truth.as_ref().and_then(|t| t.wings.get(&w.wing)).map(|x| x.to_array());
        match (&w.identification, &w.error) {
            (Some(id), _) => println!("wing {}, steady method: {} steady glides at {} settings, chi^2/dof {:.2}", w.wing, id.measurements, id.settings, id.chi2_per_dof),
            (None, e) => println!("wing {}, steady method: not identified: {}", w.wing, e.as_deref().unwrap_or("")),
        }
        match (&w.trajectory, &w.trajectory_error) {
            (Some(id), _) => println!(
                "wing {}, trajectory method: {} trajectories ({} left out) at {} settings",
                w.wing,
                id.measurements,
                id.trajectory.as_ref().map_or(0, |t| t.skipped.len()),
                id.settings
            ),
            (None, e) => println!("wing {}, trajectory method: not identified: {}", w.wing, e.as_deref().unwrap_or("")),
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
            let prior = w.identification.as_ref().or(w.trajectory.as_ref()).map(|id| id.coefficients[i].prior).unwrap_or(f64::NAN);
            let t = truth.map(|t| format!("  {:>10.5}", t[i])).unwrap_or_default();
            println!("  {:<10}   {}  {}  {:>9.5}{t}", name, cell(&w.identification, i), cell(&w.trajectory, i), prior);
        }
    }
    println!("report: {}", s.report.display());
}

