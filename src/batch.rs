//! A whole campaign: `glidelab batch`. Calibration once, then every trial (in parallel) tracked,
//! aligned with its log and segmented; a failed trial is recorded with its reason and the others go
//! on. Outputs whose inputs have not changed since are reused.
//!
//! Layout under the output folder:
//! - camera.yaml, calibration.json, calibration/ (diagnostic figures);
//! - trials/<id>/track.csv (+ .parquet), snapshots.png, segment.json;
//! - segments.csv (one row per trial and phase), summary.csv (per wing, phase and controls),
//!   status.json (per trial: ok or the error, and warnings).

use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

use indicatif::{ProgressBar, ProgressStyle};
use polars::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::calib::{self, CalibOptions};
use crate::camera::PlaneCamera;
use crate::campaign::{Campaign, LogMapping, TrialEntry};
use crate::error::{Error, Result};
use crate::model::GliderFile;
use crate::onboard::{align, read_log};
use crate::segment::{segment, PhaseSegment, SegmentResult};
use crate::table::{self, write_atomic, Table};
use crate::track::{read_track, track_video, write_track, TrackSummary};

#[derive(Debug, Clone)]
pub struct BatchOptions {
    pub out: PathBuf,
    /// Worker threads (trials in parallel); None for one per core.
    pub threads: Option<usize>,
    pub progress: bool,
    /// Redo every step even when its outputs are newer than its inputs.
    pub force: bool,
}

/// What happened to one trial.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrialStatus {
    pub trial_id: String,
    /// "ok" or "failed".
    pub status: String,
    pub error: Option<String>,
    pub warnings: Vec<String>,
    /// The track was reused from an earlier run.
    pub track_reused: bool,
    pub descent_steady: bool,
    pub ascent_steady: bool,
    pub frames: Option<usize>,
    pub track_seconds: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CalibrationReport {
    pub rms_px: f64,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    /// k1 k2 p1 p2 k3 (and k4 k5 k6 with the rational model).
    pub distortion: Vec<f64>,
    pub views_used: usize,
    pub views_rejected: Vec<(String, String)>,
    pub plane_rms_px: Option<f64>,
    pub reused: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    pub campaign: String,
    pub out: PathBuf,
    pub trials: usize,
    pub ok: usize,
    pub failed: Vec<(String, String)>,
    pub tracks_reused: usize,
    pub steady_descents: usize,
    pub steady_ascents: usize,
    pub threads: usize,
    pub seconds: f64,
    pub calibration: CalibrationReport,
}

fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// True when `out` exists and is newer than every input (inputs that do not exist are ignored).
fn fresh(out: &Path, inputs: &[&Path]) -> bool {
    let Some(t) = mtime(out) else { return false };
    inputs.iter().all(|i| mtime(i).is_none_or(|ti| ti <= t))
}

fn newest_in(dir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd.flatten().map(|e| e.path()).collect(),
        Err(_) => vec![dir.to_path_buf()],
    }
}

fn calibrate_once(c: &Campaign, out: &Path, force: bool) -> Result<(PlaneCamera, CalibrationReport)> {
    let cam_path = out.join("camera.yaml");
    let rep_path = out.join("calibration.json");
    let mut inputs: Vec<PathBuf> = newest_in(&c.path(&c.file.calibration.images));
    inputs.push(c.path(&c.file.calibration.board));
    inputs.push(c.path(&c.file.calibration.plane_image));
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    if !force && fresh(&cam_path, &refs) && fresh(&rep_path, &refs) {
        let text = std::fs::read_to_string(&rep_path).map_err(|e| Error::io(&rep_path, e.to_string()))?;
        let mut rep: CalibrationReport = serde_json::from_str(&text).map_err(|e| Error::file(&rep_path, e.to_string()))?;
        rep.reused = true;
        return Ok((PlaneCamera::read(&cam_path)?, rep));
    }
    let board = c.board()?;
    let cal = c.calibrate(&CalibOptions::default())?;
    calib::write_calibration(&cam_path, &cal, &board)?;
    calib::write_diagnostics(&out.join("calibration"), &cal, &board, Some(&c.path(&c.file.calibration.plane_image)))?;
    let k = cal.intrinsics;
    let rep = CalibrationReport {
        rms_px: cal.rms_px,
        fx_px: k.fx_px,
        fy_px: k.fy_px,
        cx_px: k.cx_px,
        cy_px: k.cy_px,
        distortion: k.coefficients(),
        views_used: cal.views_used(),
        views_rejected: cal.views.iter().filter(|v| !v.used).map(|v| (v.image.clone(), v.reason.clone().unwrap_or_default())).collect(),
        plane_rms_px: cal.plane.as_ref().map(|p| p.rms_px),
        reused: false,
    };
    write_atomic(&rep_path, serde_json::to_string_pretty(&rep).unwrap_or_default().as_bytes())?;
    Ok((PlaneCamera::read(&cam_path)?, rep))
}

/// Everything one trial produced.
struct TrialOutput {
    status: TrialStatus,
    segment: Option<SegmentResult>,
}

fn run_trial(
    c: &Campaign,
    t: &TrialEntry,
    cam: &PlaneCamera,
    cam_path: &Path,
    rho_g: f64,
    mapping: &LogMapping,
    out: &Path,
    force: bool,
) -> TrialOutput {
    let mut status = TrialStatus {
        trial_id: t.trial_id.clone(),
        status: "ok".into(),
        error: None,
        warnings: vec![],
        track_reused: false,
        descent_steady: false,
        ascent_steady: false,
        frames: None,
        track_seconds: None,
    };
    let res = (|| -> Result<SegmentResult> {
        let dir = out.join("trials").join(&t.trial_id);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, format!("cannot create: {e}")))?;
        let track_path = dir.join("track.csv");
        let campaign_toml = c.dir.join("campaign.toml");
        let rows = if !force && fresh(&track_path, &[&t.video, cam_path, &campaign_toml]) {
            status.track_reused = true;
            read_track(&track_path)?
        } else {
            let mut opts = c.track_options();
            opts.snapshots = Some(dir.join("snapshots.png"));
            let (rows, summary): (_, TrackSummary) = track_video(&t.video, cam, &opts)
                .map_err(|e| Error::input(format!("trial {}: {e}", t.trial_id)))?;
            if let Some(tr) = &summary.truncated {
                status.warnings.push(format!("{}: {tr}", t.video.display()));
            }
            status.track_seconds = Some(summary.seconds);
            write_track(&rows, &track_path)?;
            rows
        };
        status.frames = Some(rows.len());
        let log = match &t.log {
            Some(p) => {
                let log = read_log(p, mapping, rho_g).map_err(|e| Error::input(format!("trial {}: {e}", t.trial_id)))?;
                status.warnings.extend(log.warnings.iter().cloned());
                let al = align(&log, &rows).map_err(|e| Error::input(format!("trial {}: log {}: {e}", t.trial_id, p.display())))?;
                Some((log, al))
            }
            None => None,
        };
        let seg = segment(&rows, log.as_ref().map(|(l, a)| (l, a)), &c.segment_options());
        write_atomic(&dir.join("segment.json"), serde_json::to_string_pretty(&seg).unwrap_or_default().as_bytes())?;
        Ok(seg)
    })();
    match res {
        Ok(seg) => {
            status.descent_steady = seg.descent.steady.is_some();
            status.ascent_steady = seg.ascent.steady.is_some();
            TrialOutput { status, segment: Some(seg) }
        }
        Err(e) => {
            status.status = "failed".into();
            status.error = Some(e.to_string());
            TrialOutput { status, segment: None }
        }
    }
}

/// The controls of a phase: the ascent runs with the buoyancy and the mass moved the other way.
fn phase_controls(t: &TrialEntry, phase: &str) -> (f64, f64) {
    if phase == "ascent" { (-t.m0_kg, -t.rp1_m) } else { (t.m0_kg, t.rp1_m) }
}

fn st(p: &PhaseSegment) -> Option<&crate::segment::Steady> {
    p.steady.as_ref()
}

fn segments_table(c: &Campaign, outs: &[(usize, TrialOutput)]) -> Table {
    let mut rows: Vec<(&TrialEntry, &PhaseSegment, &SegmentResult)> = Vec::new();
    for (i, o) in outs {
        if let Some(s) = &o.segment {
            rows.push((&c.trials[*i], &s.descent, s));
            rows.push((&c.trials[*i], &s.ascent, s));
        }
    }
    let f = |g: &dyn Fn(&PhaseSegment, &SegmentResult) -> Option<f64>| rows.iter().map(|(_, p, s)| g(p, s)).collect::<Vec<_>>();
    Table::new()
        .str("trial_id", rows.iter().map(|r| Some(r.0.trial_id.clone())).collect())
        .str("wing", rows.iter().map(|r| Some(r.0.wing.clone())).collect())
        .str("phase", rows.iter().map(|r| Some(r.1.phase.clone())).collect())
        .f64("m0_kg", rows.iter().map(|r| Some(phase_controls(r.0, &r.1.phase).0)).collect())
        .f64("rp1_m", rows.iter().map(|r| Some(phase_controls(r.0, &r.1.phase).1)).collect())
        .i64("repeat", rows.iter().map(|r| Some(r.0.repeat)).collect())
        .bool("steady", rows.iter().map(|r| Some(r.1.steady.is_some())).collect())
        .f64("speed_m_s", f(&|p, _| st(p).map(|s| s.speed_m_s.value)))
        .f64("speed_se_m_s", f(&|p, _| st(p).map(|s| s.speed_m_s.se)))
        .f64("glide_angle_deg", f(&|p, _| st(p).map(|s| s.glide_angle_deg.value)))
        .f64("glide_angle_se_deg", f(&|p, _| st(p).map(|s| s.glide_angle_deg.se)))
        .f64("horizontal_speed_m_s", f(&|p, _| st(p).map(|s| s.horizontal_speed_m_s.value)))
        .f64("horizontal_speed_se_m_s", f(&|p, _| st(p).map(|s| s.horizontal_speed_m_s.se)))
        .f64("vertical_speed_m_s", f(&|p, _| st(p).map(|s| s.vertical_speed_m_s.value)))
        .f64("vertical_speed_se_m_s", f(&|p, _| st(p).map(|s| s.vertical_speed_m_s.se)))
        .f64("pitch_deg", f(&|p, _| st(p).and_then(|s| s.pitch_deg).map(|e| e.value)))
        .f64("pitch_se_deg", f(&|p, _| st(p).and_then(|s| s.pitch_deg).map(|e| e.se)))
        .f64("log_pitch_deg", f(&|p, _| st(p).and_then(|s| s.log_pitch_deg).map(|e| e.value)))
        .f64("log_pitch_se_deg", f(&|p, _| st(p).and_then(|s| s.log_pitch_deg).map(|e| e.se)))
        .f64("alpha_deg", f(&|p, _| st(p).and_then(|s| s.alpha_deg).map(|e| e.value)))
        .f64("alpha_se_deg", f(&|p, _| st(p).and_then(|s| s.alpha_deg).map(|e| e.se)))
        .f64("depth_from_m", f(&|p, _| st(p).map(|s| s.depth_from_m)))
        .f64("depth_to_m", f(&|p, _| st(p).map(|s| s.depth_to_m)))
        .f64("distance_m", f(&|p, _| st(p).map(|s| s.distance_m)))
        .f64("duration_s", f(&|p, _| st(p).map(|s| s.duration_s)))
        .f64("t_from_s", f(&|p, _| st(p).map(|s| s.t_from_s)))
        .f64("t_to_s", f(&|p, _| st(p).map(|s| s.t_to_s)))
        .f64("log_offset_s", f(&|_, s| s.alignment.map(|a| a.offset_s)))
        .f64("log_drift_ppm", f(&|_, s| s.alignment.map(|a| a.drift_ppm)))
        .f64("log_depth_rms_m", f(&|_, s| s.alignment.map(|a| a.rms_m)))
        .str("reason", rows.iter().map(|r| r.1.reason.clone()).collect())
}

/// summary.csv: per wing, phase and control setting, the mean and standard deviation over the
/// steady repeats.
pub fn summarise(segments: &DataFrame) -> Result<DataFrame> {
    let pe = |e: PolarsError| Error::input(format!("summary table: {e}"));
    let mut aggs = vec![len().alias("n")];
    for c in ["speed_m_s", "glide_angle_deg", "pitch_deg", "log_pitch_deg", "alpha_deg"] {
        aggs.push(col(c).mean().alias(format!("{c}_mean")));
        aggs.push(col(c).std(1).alias(format!("{c}_sd")));
    }
    segments
        .clone()
        .lazy()
        .filter(col("steady"))
        .group_by_stable([col("wing"), col("phase"), col("m0_kg"), col("rp1_m")])
        .agg(aggs)
        .sort(["wing", "phase", "m0_kg", "rp1_m"], SortMultipleOptions::default())
        .collect()
        .map_err(pe)
}

/// Runs the whole campaign.
pub fn run_batch(c: &Campaign, opts: &BatchOptions) -> Result<BatchSummary> {
    let started = Instant::now();
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, format!("cannot create: {e}")))?;
    let (cam, calibration) = calibrate_once(c, out, opts.force)?;
    let cam_path = out.join("camera.yaml");
    let glider = GliderFile::load(&c.glider_path())?;
    let rho_g = glider.environment.rho_g();
    let mapping = c.log_mapping();
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Error::input(e.to_string()))?;
    // Trials run in parallel; OpenCV's own threads would only compete with them.
    let _ = opencv::core::set_num_threads(1);
    let bar = if opts.progress { ProgressBar::new(c.trials.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} trials, {elapsed} elapsed, eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(c.file.name.clone());
    let mut outs: Vec<(usize, TrialOutput)> = pool.install(|| {
        c.trials
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                let o = run_trial(c, t, &cam, &cam_path, rho_g, &mapping, out, opts.force);
                bar.set_message(t.trial_id.clone());
                bar.inc(1);
                (i, o)
            })
            .collect()
    });
    bar.finish_and_clear();
    outs.sort_by_key(|o| o.0);
    let mut seg = segments_table(c, &outs).into_frame()?;
    table::write_frame(&mut seg, &out.join("segments.csv"))?;
    let mut summary = summarise(&seg)?;
    table::write_frame(&mut summary, &out.join("summary.csv"))?;
    let statuses: Vec<&TrialStatus> = outs.iter().map(|o| &o.1.status).collect();
    write_atomic(&out.join("status.json"), serde_json::to_string_pretty(&statuses).unwrap_or_default().as_bytes())?;
    let failed: Vec<(String, String)> =
        statuses.iter().filter(|s| s.status != "ok").map(|s| (s.trial_id.clone(), s.error.clone().unwrap_or_default())).collect();
    Ok(BatchSummary {
        campaign: c.file.name.clone(),
        out: out.clone(),
        trials: c.trials.len(),
        ok: statuses.len() - failed.len(),
        failed,
        tracks_reused: statuses.iter().filter(|s| s.track_reused).count(),
        steady_descents: statuses.iter().filter(|s| s.descent_steady).count(),
        steady_ascents: statuses.iter().filter(|s| s.ascent_steady).count(),
        threads,
        seconds: started.elapsed().as_secs_f64(),
        calibration,
    })
}

/// Reads status.json of an earlier batch.
pub fn read_status(out: &Path) -> Result<Vec<TrialStatus>> {
    let p = out.join("status.json");
    let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| Error::file(&p, e.to_string()))
}
