//! Onboard logs, steady segments and whole-campaign batches against the synthetic truth.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glidelab::campaign::Campaign;
use glidelab::onboard::read_log;
use glidelab::onboard::LogMapping;
use glidelab::pipeline::{read_status, run_batch, BatchOptions};
use glidelab::table::{column_bool, column_f64, column_str, read_frame};

/// The tiny spec with the large-wing setting repeated (three trials), turning 30 cm deeper so that
/// the steady glides last longer.
fn three() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let spec = common::variant("batch-three", |t| {
            t.replacen("repeats = 1", "repeats = 2", 1)
                .replace("programmed_depth_m = 2.0", "programmed_depth_m = 2.3")
        });
        let dir = common::tmp().join("batch-three");
        common::make(&spec, &dir);
        dir
    })
}

fn batch(campaign: &Path, out: &Path, threads: usize) -> glidelab::pipeline::BatchSummary {
    let c = Campaign::load(campaign).unwrap();
    run_batch(
        &c,
        &BatchOptions {
            out: out.to_path_buf(),
            threads: Some(threads),
            progress: false,
            force: false,
        },
    )
    .unwrap()
}

/// A finished batch of the three-trial campaign, shared by the tests that only read it.
fn three_out() -> &'static PathBuf {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| {
        let out = common::tmp().join("batch-three-out");
        let _ = std::fs::remove_dir_all(&out);
        let s = batch(three(), &out, 2);
        assert_eq!(s.ok, 3, "{:?}", s.failed);
        out
    })
}

#[test]
fn steady_segments_agree_with_the_model_and_unsteady_ones_are_flagged() {
    let out = three_out();
    let seg = read_frame(&out.join("segments.csv")).unwrap();
    let truth = read_frame(&three().join("truth/steady.csv")).unwrap();
    let key = |df: &polars::prelude::DataFrame| -> Vec<String> {
        let id = column_str(df, "trial_id").unwrap();
        let ph = column_str(df, "phase").unwrap();
        id.into_iter()
            .zip(ph)
            .map(|(a, b)| format!("{}/{}", a.unwrap(), b.unwrap()))
            .collect()
    };
    let (sk, tk) = (key(&seg), key(&truth));
    let steady = column_bool(&seg, "steady").unwrap();
    let v = column_f64(&seg, "speed_m_s").unwrap();
    let g = column_f64(&seg, "glide_angle_deg").unwrap();
    let reached = column_bool(&truth, "reached").unwrap();
    let tv = column_f64(&truth, "speed_m_s").unwrap();
    let tg = column_f64(&truth, "glide_angle_deg").unwrap();
    let mut checked = 0;
    for (i, k) in tk.iter().enumerate() {
        let j = sk
            .iter()
            .position(|s| s == k)
            .unwrap_or_else(|| panic!("{k} missing from segments.csv"));
        if steady[j].unwrap() {
            assert!(
                reached[i].unwrap(),
                "{k} never reached a steady glide but was measured as steady"
            );
            let (dv, dg) = (v[j].unwrap() / tv[i].unwrap() - 1.0, g[j].unwrap() - tg[i].unwrap());
            eprintln!(
                "{k}: speed {:+.2} %, glide angle {:+.3} deg against the model",
                100.0 * dv,
                dg
            );
            assert!(dv.abs() < 0.01, "{k}: speed off by {:.2} %", 100.0 * dv);
            assert!(dg.abs() < 0.3, "{k}: glide angle off by {dg:.3} deg");
            checked += 1;
        } else if reached[i].unwrap() {
            // The detector is conservative: a glide that only just settles may be missed.
            eprintln!("{k}: reached a steady glide in the truth, not found steady");
        }
    }
    assert!(checked >= 2, "steady glides found and checked: {checked}");
}

#[test]
fn the_log_clock_offset_is_recovered_within_a_frame() {
    let out = three_out();
    let seg = read_frame(&out.join("segments.csv")).unwrap();
    let off = column_f64(&seg, "log_offset_s").unwrap();
    let rms = column_f64(&seg, "log_depth_rms_m").unwrap();
    for (o, r) in off.iter().zip(&rms) {
        let (o, r) = (o.unwrap(), r.unwrap());
        eprintln!("log offset {o:.4} s (truth 3.7 s), depth agreement {r:.4} m RMS");
        assert!((o - 3.7).abs() < 1.0 / 15.0, "offset {o} s, the truth is 3.7 s");
        assert!(
            (o - 3.7).abs() < 0.01,
            "offset {o} s: far better than a frame is expected"
        );
        assert!(
            r < 0.006,
            "log and video depths differ by {r} m RMS (log noise is 3 mm)"
        );
    }
    let summary = read_frame(&out.join("summary.csv")).unwrap();
    let n = glidelab::table::column_i64(&summary, "n").unwrap();
    assert!(n.iter().all(|v| v.unwrap() >= 1), "summary rows count their repeats");
}

#[test]
fn a_rerun_reuses_every_track_and_a_touched_video_is_tracked_again() {
    let src = three();
    let out = common::tmp().join("batch-rerun-out");
    let _ = std::fs::remove_dir_all(&out);
    let first = batch(src, &out, 2);
    assert_eq!(first.tracks_reused, 0);
    let before = std::fs::read(out.join("segments.csv")).unwrap();
    let second = batch(src, &out, 2);
    assert_eq!(second.tracks_reused, 3, "nothing changed, nothing is tracked again");
    assert!(second.calibration.reused);
    assert_eq!(
        before,
        std::fs::read(out.join("segments.csv")).unwrap(),
        "the same results"
    );
    // A newer video is tracked again.
    let c = Campaign::load(src).unwrap();
    let f = std::fs::File::options().append(true).open(&c.trials[1].video).unwrap();
    f.set_modified(std::time::SystemTime::now()).unwrap();
    let third = batch(src, &out, 1);
    assert_eq!(third.tracks_reused, 2);
    // A calibration written before the glide plane's pose covariance was kept is done again (and
    // so is every track, through the new camera file), and the covariance is then there.
    assert!(third.calibration.plane_pose_covariance.is_some());
    let path = out.join("calibration.json");
    let mut old: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    old.as_object_mut().unwrap().remove("plane_pose_covariance");
    std::fs::write(&path, serde_json::to_vec(&old).unwrap()).unwrap();
    let fourth = batch(src, &out, 1);
    assert!(
        !fourth.calibration.reused,
        "a calibration without the plane's covariance is redone"
    );
    assert!(fourth.calibration.plane_pose_covariance.is_some());
    assert_eq!(fourth.tracks_reused, 0);
}

#[test]
fn a_corrupted_video_and_a_broken_log_fail_alone() {
    let dir = common::tmp().join("batch-broken");
    let _ = std::fs::remove_dir_all(&dir);
    common::copy_dir(three(), &dir);
    let c = Campaign::load(&dir).unwrap();
    // Trial 0: the whole video overwritten (with only its first 4 KB gone, the AVI header, the
    // frames are still read from the stream: the track comes out within 0.07 px of the intact
    // video's). Trial 2: a non-numeric pressure in its log.
    let mut bytes = std::fs::read(&c.trials[0].video).unwrap();
    bytes.iter_mut().for_each(|b| *b = 0x5a);
    std::fs::write(&c.trials[0].video, bytes).unwrap();
    let log = c.trials[2].log.clone().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[40].split(',').map(String::from).collect();
    fields[1] = "12O3.5x".into();
    lines[40] = fields.join(",");
    std::fs::write(&log, lines.join("\n")).unwrap();
    let out = dir.join("out");
    let s = batch(&dir, &out, 2);
    assert_eq!(s.ok, 1);
    let failed: Vec<&str> = s.failed.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        failed,
        vec![c.trials[0].trial_id.as_str(), c.trials[2].trial_id.as_str()]
    );
    eprintln!("{:#?}", s.failed);
    assert!(s.failed[0].1.contains("video.avi"), "{}", s.failed[0].1);
    assert!(
        s.failed[1].1.contains("log.csv") && s.failed[1].1.contains("line 41"),
        "{}",
        s.failed[1].1
    );
    let status = read_status(&out).unwrap();
    assert_eq!(status.iter().filter(|s| s.ok()).count(), 1);
    // The good trial's results are all there.
    let seg = read_frame(&out.join("segments.csv")).unwrap();
    let ids = column_str(&seg, "trial_id").unwrap();
    assert!(ids.iter().all(|i| i.as_deref() == Some(c.trials[1].trial_id.as_str())));
    assert!(out
        .join("trials")
        .join(&c.trials[1].trial_id)
        .join("track.csv")
        .exists());
}

fn write(name: &str, text: &str) -> PathBuf {
    let p = common::tmp().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn logs_are_read_in_their_units_and_bad_lines_are_named() {
    let rho_g = 1000.0 * 9.81;
    let mut m = LogMapping::standard();
    m.time_unit = "ms".into();
    m.pressure_unit = "kPa".into();
    m.pressure_is_gauge = false;
    m.actuator_unit = "cm".into();
    m.pitch_unit = "rad".into();
    let p = write(
        "log-units.csv",
        "time_s,pressure_pa,actuator_mm,pump_state,pitch_deg\n1000,111.135,0.5,0,-0.5\n1100,111.135,0.5,0,-0.5\n",
    );
    let l = read_log(&p, &m, rho_g).unwrap();
    let s = l.samples[1];
    assert!((s.t_s - 1.1).abs() < 1e-12);
    assert!((s.depth_m.unwrap() - (111_135.0 - 101_325.0) / rho_g).abs() < 1e-9);
    assert!((s.actuator_m.unwrap() - 0.005).abs() < 1e-12);
    assert!((s.pitch_deg.unwrap() + 0.5f64.to_degrees()).abs() < 1e-9);

    let std = LogMapping::standard();
    let header = "time_s,pressure_pa,actuator_mm,pump_state,pitch_deg\n";
    let e = read_log(
        &write("log-missing.csv", "time_s,pressure_pa,pump_state\n0,1,0\n"),
        &std,
        rho_g,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("log-missing.csv") && e.contains("actuator_mm"), "{e}");
    let e = read_log(
        &write("log-text.csv", &format!("{header}0,1,2,0,0\n0.1,abc,2,0,0\n")),
        &std,
        rho_g,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("line 3") && e.contains("abc"), "{e}");
    let e = read_log(
        &write(
            "log-back.csv",
            &format!("{header}0,1,2,0,0\n0.1,1,2,0,0\n0.05,1,2,0,0\n"),
        ),
        &std,
        rho_g,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("line 4") && e.contains("backwards"), "{e}");
    let mut rows = String::from(header);
    for k in 0..20 {
        let t = if k < 10 { k as f64 * 0.1 } else { k as f64 * 0.1 + 2.0 };
        let p = if k == 5 { "NaN".to_string() } else { "100".to_string() };
        rows.push_str(&format!("{t},{p},2,0,0\n"));
    }
    let l = read_log(&write("log-gap.csv", &rows), &std, rho_g).unwrap();
    assert_eq!(l.samples.len(), 19, "the NaN row is left out");
    assert!(l.samples.iter().all(|s| s.line != 7));
    assert!(
        l.warnings.iter().any(|w| w.contains("line 7") && w.contains("NaN")),
        "{:?}",
        l.warnings
    );
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("lines 11 to 12") && w.contains("gap")),
        "{:?}",
        l.warnings
    );
}
