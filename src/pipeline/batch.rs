//! A whole campaign (`glidelab batch`): calibration once, then every trial in parallel through
//! [`run_trial`]; segments.csv, summary.csv and status.json from the results. A failed trial is
//! recorded with its reason and the others go on; outputs whose inputs have not changed are
//! reused.

use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use super::config;
use super::reuse::{entries, fresh};
use super::trial::{run_trial, TrialContext, TrialOutput};
use crate::artifact::{CalibrationReport, OutputDir, Phase, SegmentRow, SummaryRow, TrialStatus};
use crate::calib::{self, CalibOptions};
use crate::camera::PlaneCamera;
use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::files::{self, DirLock};
use crate::model::GliderFile;
use crate::table::write_rows;

/// Options of a batch: where the results go, how many trials at once, progress, and whether to redo what is up to
/// date.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// The output folder.
    pub out: std::path::PathBuf,
    /// Worker threads (trials in parallel); None for one per core.
    pub threads: Option<usize>,
    /// Show a progress bar.
    pub progress: bool,
    /// Redo every step even when its outputs are newer than its inputs.
    pub force: bool,
}

/// What a batch did, in brief (what `glidelab batch --json` prints).
#[derive(Debug, Clone, Serialize)]
pub struct BatchSummary {
    /// The campaign's name.
    pub campaign: String,
    /// The output folder.
    pub out: std::path::PathBuf,
    /// Trials in the campaign.
    pub trials: usize,
    /// Trials that succeeded.
    pub ok: usize,
    /// Trials that failed, with why.
    pub failed: Vec<(String, String)>,
    /// Tracks reused from an earlier batch.
    pub tracks_reused: usize,
    /// Steady descents found.
    pub steady_descents: usize,
    /// Steady ascents found.
    pub steady_ascents: usize,
    /// Threads used.
    pub threads: usize,
    /// Seconds taken.
    pub seconds: f64,
    /// The calibration's quality.
    pub calibration: CalibrationReport,
}

/// Everything a batch produced, in memory: what the report draws from.
#[derive(Debug, Clone)]
pub struct BatchResult {
    /// What the batch did.
    pub summary: BatchSummary,
    /// One per trial, in the campaign's order.
    pub trials: Vec<TrialOutput>,
    /// Every trial's segments (segments.csv).
    pub segments: Vec<SegmentRow>,
    /// The means over repeats (summary.csv).
    pub summary_rows: Vec<SummaryRow>,
}

/// Calibrates once (or reuses camera.yaml and calibration.json when newer than their inputs, and
/// the report holds the glide plane's pose covariance: one written before it was kept is redone).
fn calibrate_once(c: &Campaign, out: &OutputDir, force: bool) -> Result<(PlaneCamera, CalibrationReport)> {
    let (cam_path, rep_path) = (out.camera(), out.calibration_report());
    let mut inputs = entries(&c.calibration_images());
    inputs.push(c.board_path());
    inputs.push(c.plane_image());
    let refs: Vec<&std::path::Path> = inputs.iter().map(|p| p.as_path()).collect();
    if !force && fresh(&cam_path, &refs) && fresh(&rep_path, &refs) {
        let mut rep: CalibrationReport = files::read_json(&rep_path)?;
        if rep.plane_rms_px.is_none() || rep.plane_pose_covariance.is_some() {
            rep.reused = true;
            return Ok((PlaneCamera::read(&cam_path)?, rep));
        }
    }
    let board = config::board(c)?;
    let cal = config::calibrate(c, &CalibOptions::default())?;
    calib::write_calibration(&cam_path, &cal, &board)?;
    calib::write_diagnostics(&out.calibration_figures(), &cal, &board, Some(&c.plane_image()))?;
    let k = cal.intrinsics;
    let rep = CalibrationReport {
        rms_px: cal.rms_px,
        fx_px: k.fx_px,
        fy_px: k.fy_px,
        cx_px: k.cx_px,
        cy_px: k.cy_px,
        distortion: k.coefficients(),
        views_used: cal.views_used(),
        views_rejected: cal
            .views
            .iter()
            .filter(|v| !v.used)
            .map(|v| (v.image.clone(), v.reason.clone().unwrap_or_default()))
            .collect(),
        plane_rms_px: cal.plane.as_ref().map(|p| p.rms_px),
        plane_pose_covariance: cal.plane.as_ref().and_then(|p| p.pose_covariance),
        reused: false,
    };
    files::write_json(&rep_path, &rep)?;
    Ok((PlaneCamera::read(&cam_path)?, rep))
}

/// segments.csv's rows: both phases of every trial that went through.
pub(crate) fn segment_rows(c: &Campaign, trials: &[TrialOutput]) -> Vec<SegmentRow> {
    let mut rows = Vec::new();
    for (t, o) in c.trials.iter().zip(trials) {
        if let Some(s) = &o.segment {
            for p in Phase::BOTH {
                rows.push(SegmentRow::new(
                    &t.trial_id,
                    &t.wing,
                    t.m0_kg,
                    t.rp1_m,
                    t.repeat,
                    s.phase(p),
                    s.alignment.as_ref(),
                ));
            }
        }
    }
    rows
}

/// Takes the output folder for this process (one batch per folder at a time) and removes what
/// writers killed mid-write left there.
pub(super) fn hold(out: &OutputDir) -> Result<DirLock> {
    let lock = files::lock_dir(out.path())?;
    files::remove_stale_temporaries(out.path());
    Ok(lock)
}

/// Runs the whole campaign and hands on every result.
pub fn batch(c: &Campaign, opts: &BatchOptions) -> Result<BatchResult> {
    let _lock = hold(&OutputDir::new(&opts.out))?;
    batch_held(c, opts)
}

/// [`batch`], for a caller that holds the output folder.
pub(super) fn batch_held(c: &Campaign, opts: &BatchOptions) -> Result<BatchResult> {
    let started = Instant::now();
    let out = OutputDir::new(&opts.out);
    let (cam, calibration) = calibrate_once(c, &out, opts.force)?;
    let glider = GliderFile::load(&c.glider_path())?;
    let ctx = TrialContext {
        campaign: c,
        camera: &cam,
        out: &out,
        rho_g: glider.environment.rho_g(),
        mapping: c.log_mapping(),
        track: config::track_options(c, &glider),
        segment: config::segment_options(c),
        force: opts.force,
    };
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::input(format!("cannot start {threads} worker threads: {e}")))?;
    // Trials run in parallel; OpenCV's own threads would only compete with them.
    let _ = opencv::core::set_num_threads(1);
    let bar = if opts.progress {
        ProgressBar::new(c.trials.len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} trials, {elapsed} elapsed, eta {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(c.file.name.clone());
    // par_iter().map().collect() keeps the campaign's order.
    let trials: Vec<TrialOutput> = pool.install(|| {
        c.trials
            .par_iter()
            .map(|t| {
                let o = run_trial(&ctx, t);
                bar.set_message(t.trial_id.clone());
                bar.inc(1);
                o
            })
            .collect()
    });
    bar.finish_and_clear();
    let segments = segment_rows(c, &trials);
    write_rows(&segments, &out.segments())?;
    let summary_rows = SummaryRow::summarise(&segments)?;
    write_rows(&summary_rows, &out.summary())?;
    let statuses: Vec<&TrialStatus> = trials.iter().map(|o| &o.status).collect();
    files::write_json(&out.status(), &statuses)?;
    let failed: Vec<(String, String)> = statuses
        .iter()
        .filter(|s| !s.ok())
        .map(|s| (s.trial_id.clone(), s.error.clone().unwrap_or_default()))
        .collect();
    let summary = BatchSummary {
        campaign: c.file.name.clone(),
        out: opts.out.clone(),
        trials: c.trials.len(),
        ok: statuses.len() - failed.len(),
        failed,
        tracks_reused: statuses.iter().filter(|s| s.track_reused).count(),
        steady_descents: statuses.iter().filter(|s| s.descent_steady).count(),
        steady_ascents: statuses.iter().filter(|s| s.ascent_steady).count(),
        threads,
        seconds: started.elapsed().as_secs_f64(),
        calibration,
    };
    Ok(BatchResult {
        summary,
        trials,
        segments,
        summary_rows,
    })
}

/// Runs the whole campaign; the summary of [`batch`].
pub fn run_batch(c: &Campaign, opts: &BatchOptions) -> Result<BatchSummary> {
    Ok(batch(c, opts)?.summary)
}

/// Reads status.json of an earlier batch.
pub fn read_status(out: &std::path::Path) -> Result<Vec<TrialStatus>> {
    files::read_json(&OutputDir::new(out).status())
}
