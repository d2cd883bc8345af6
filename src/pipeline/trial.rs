//! The per-trial sequence: track the video (or reuse the track), read the onboard log and align its
//! clock with the video, find the steady segments. [`run_trial`] never fails: a trial that goes
//! wrong comes back with its [`TrialStatus`] failed and the error's whole chain, and the batch
//! goes on. [`segment_track`] is the same sequence from a track file (`glidelab segment`).

use std::path::Path;

use super::reuse::fresh;
use crate::artifact::{read_track, write_track, Alignment, OutputDir, SegmentResult, Status, TrackRow, TrialStatus};
use crate::camera::PlaneCamera;
use crate::campaign::{Campaign, TrialEntry};
use crate::error::Result;
use crate::files;
use crate::model::{Environment, GliderFile};
use crate::onboard::{align, read_log, LogMapping, OnboardLog};
use crate::segment::{segment, SegmentOptions};
use crate::track::{track_video, TrackOptions};

/// What every trial of a batch shares.
pub struct TrialContext<'a> {
    /// The campaign.
    pub campaign: &'a Campaign,
    /// The calibrated camera.
    pub camera: &'a PlaneCamera,
    /// The output folder.
    pub out: &'a OutputDir,
    /// Water density times gravity, for the logs' pressure.
    pub rho_g: f64,
    /// The logs' columns and units.
    pub mapping: LogMapping,
    /// How to track.
    pub track: TrackOptions,
    /// How to find the steady segments.
    pub segment: SegmentOptions,
    /// Redo every step, even those whose outputs are newer than their inputs.
    pub force: bool,
}

/// Everything one trial produced, handed on in memory (and written on the way).
#[derive(Debug, Clone)]
pub struct TrialOutput {
    /// What happened.
    pub status: TrialStatus,
    /// The track, where there is one.
    pub track: Option<Vec<TrackRow>>,
    /// The aligned log, where there is one.
    pub log: Option<OnboardLog>,
    /// The segments, where there are.
    pub segment: Option<SegmentResult>,
}

/// Reads a log and aligns its clock with the track's.
pub(crate) fn read_aligned_log(
    path: &Path,
    mapping: &LogMapping,
    rho_g: f64,
    rows: &[TrackRow],
) -> Result<(OnboardLog, Alignment)> {
    let log = read_log(path, mapping, rho_g)?;
    let al = align(&log, rows).map_err(|e| e.context(format!("log {}", path.display())))?;
    Ok((log, al))
}

/// Tracks, aligns and segments one trial of a batch.
pub fn run_trial(ctx: &TrialContext, t: &TrialEntry) -> TrialOutput {
    let mut out = TrialOutput {
        status: TrialStatus::new(&t.trial_id),
        track: None,
        log: None,
        segment: None,
    };
    if let Err(e) = trial_steps(ctx, t, &mut out) {
        out.status.status = Status::Failed;
        out.status.error = Some(e.in_trial(&t.trial_id).chain());
    }
    out
}

fn trial_steps(ctx: &TrialContext, t: &TrialEntry, out: &mut TrialOutput) -> Result<()> {
    let dir = ctx.out.trial(&t.trial_id);
    files::create_dir_all(&dir)?;
    let track_path = ctx.out.track(&t.trial_id);
    let campaign_toml = ctx.campaign.dir.join("campaign.toml");
    let status = &mut out.status;
    let rows = if !ctx.force && fresh(&track_path, &[&t.video, &ctx.out.camera(), &campaign_toml]) {
        status.track_reused = true;
        read_track(&track_path)?
    } else {
        let opts = TrackOptions {
            snapshots: Some(ctx.out.snapshots(&t.trial_id)),
            ..ctx.track.clone()
        };
        let (rows, summary) = track_video(&t.video, ctx.camera, &opts)?;
        for note in summary.truncated.iter().chain(&summary.timing) {
            status.warnings.push(format!("{}: {note}", t.video.display()));
        }
        status.track_seconds = Some(summary.seconds);
        if let Some(d) = summary.drift.filter(|d| d.beyond_tolerance()) {
            status.warnings.push(format!("{}: {}", t.video.display(), d.describe()));
        }
        write_track(&rows, &track_path)?;
        rows
    };
    // The track holds the drift it was corrected for (a reused one too).
    status.lateral_drift_m = crate::track::drift::largest(rows.iter().filter_map(|r| r.offset_m));
    status.frames = Some(rows.len());
    let log = match &t.log {
        Some(p) => {
            let (log, al) = read_aligned_log(p, &ctx.mapping, ctx.rho_g, &rows)?;
            status.warnings.extend(log.warnings.iter().cloned());
            Some((log, al))
        }
        None => None,
    };
    let seg = segment(&rows, log.as_ref().map(|(l, a)| (l, a)), &ctx.segment);
    files::write_json(&ctx.out.segment(&t.trial_id), &seg)?;
    status.descent_steady = seg.descent.steady.is_some();
    status.ascent_steady = seg.ascent.steady.is_some();
    out.track = Some(rows);
    out.log = log.map(|(l, _)| l);
    out.segment = Some(seg);
    Ok(())
}

/// `glidelab segment`: a track file's steady segments, with its log aligned where given, and the
/// campaign (folder or campaign.toml) for the log's columns, the water and the tank. Returns the
/// segments and the log reader's warnings.
pub fn segment_track(
    track: &Path,
    log: Option<&Path>,
    campaign: Option<&Path>,
) -> Result<(SegmentResult, Vec<String>)> {
    let rows = read_track(track)?;
    let (mapping, rho_g, opts) = match campaign {
        Some(p) => {
            let c = Campaign::load(p)?;
            let g = GliderFile::load(&c.glider_path())?;
            (
                c.log_mapping(),
                g.environment.rho_g(),
                super::config::segment_options(&c),
            )
        }
        None => (
            LogMapping::standard(),
            Environment::FRESH_WATER.rho_g(),
            SegmentOptions::default(),
        ),
    };
    let log = log.map(|p| read_aligned_log(p, &mapping, rho_g, &rows)).transpose()?;
    let warnings = log.as_ref().map(|(l, _)| l.warnings.clone()).unwrap_or_default();
    let seg = segment(&rows, log.as_ref().map(|(l, a)| (l, a)), &opts);
    Ok((seg, warnings))
}
