//! The whole pipeline in one call (`glidelab run`): the batch, the identification of every wing
//! set by both methods (steady glides, whole trajectories), and the report, each handing its results on in
//! memory and writing
//! its artifacts on the way.

use std::path::PathBuf;

use serde::Serialize;

use super::batch::{batch_held, hold, BatchOptions, BatchResult, BatchSummary};
use super::trial::TrialOutput;
use crate::artifact::{OutputDir, SegmentRow, SkippedTrial};
use crate::campaign::Campaign;
use crate::error::Result;
use crate::files;
use crate::identify::trajectory::{failed_in_batch, identify_tracked, plane_uncertainty, record_of, TrialRecord};
use crate::identify::{
    identify_from_segments, recommend, write_identification, CurrentModel, IdentifyOptions, PitchSource, SteadyInput,
    TrajectoryOptions,
};
use crate::model::GliderFile;
use crate::report::{self, ReportData, TrialData, WingResult};

/// What `glidelab run` did: the batch, each wing set's identifications and plan, and the report's path.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The batch.
    pub batch: BatchSummary,
    /// Each wing set's results.
    pub wings: Vec<WingResult>,
    /// The report (index.html).
    pub report: PathBuf,
    /// True coefficients, when the campaign carries them (synthetic campaigns: truth/glider.toml).
    pub truth: Option<GliderFile>,
}

/// Identifies every wing set of the campaign by both methods: from segments.csv's rows (the
/// steady method, `identified/<wing>.toml` and `.json`) and from the whole trajectories the batch
/// tracked (`trials`, in the campaign's order: the trajectory method,
/// `identified/<wing>-trajectory.toml` and `.json`), and recommends one of them
/// ([`crate::identify::recommend`]); identified/glider.toml has every wing set's recommended
/// result. A wing set that a method cannot identify is reported with the reason; the rest go on.
pub(crate) fn identify_wings(
    c: &Campaign,
    out: &OutputDir,
    prior: &GliderFile,
    segments: &[SegmentRow],
    trials: &[TrialOutput],
) -> Result<Vec<WingResult>> {
    files::create_dir_all(&out.identified())?;
    let mut wings = Vec::new();
    let mut all = prior.clone();
    let plane = plane_uncertainty(out)?;
    for w in &c.file.wings {
        let mut r = WingResult {
            wing: w.clone(),
            identification: None,
            error: None,
            trajectory: None,
            trajectory_error: None,
            recommended: None,
            plan: None,
            plan_error: None,
        };
        let (records, skipped) = records_of(c, prior, w, trials);
        let input = SteadyInput {
            path: &out.segments(),
            rows: segments,
            pitch: PitchSource::Any,
            records: &records,
        };
        match identify_from_segments(&input, prior, w, &IdentifyOptions::default()) {
            Ok(id) => {
                write_identification(&out.identified_glider(w), prior, &id, "segments.csv")?;
                r.identification = Some(id);
            }
            Err(e) => r.error = Some(e.chain()),
        }
        let opts = TrajectoryOptions {
            plane,
            ..Default::default()
        };
        match identify_tracked(prior, w, &records, skipped, &opts, CurrentModel::default()) {
            Ok(id) => {
                write_identification(
                    &out.identified_trajectory_glider(w),
                    prior,
                    &id,
                    "the tracked trajectories",
                )?;
                r.trajectory = Some(id);
            }
            Err(e) => r.trajectory_error = Some(e.chain()),
        }
        r.recommended = recommend(r.identification.as_ref(), r.trajectory.as_ref());
        if let Some(id) = r.recommended_identification() {
            all.wings.insert(w.clone(), id.wing_set());
        }
        wings.push(r);
    }
    files::write_atomic(&out.identified_all(), all.to_toml().as_bytes())?;
    Ok(wings)
}

/// Plans the next trials of every wing set ([`crate::plan::inputs::campaign_request`]) and writes
/// plan/<wing>.json and .csv; a wing set that cannot be planned is reported with the reason (and
/// an earlier plan of it removed), and the rest go on.
pub(crate) fn plan_wings(
    c: &Campaign,
    out: &OutputDir,
    segments: &[SegmentRow],
    trials: &[TrialOutput],
    wings: &mut [WingResult],
) -> Result<()> {
    for r in wings.iter_mut() {
        let seen = c
            .trials
            .iter()
            .zip(trials)
            .filter(|(t, o)| t.wing == r.wing && o.status.ok())
            .filter_map(|(_, o)| {
                let alignment = o.segment.as_ref().and_then(|s| s.alignment.as_ref());
                Some((o.track.as_deref()?, o.log.as_ref().zip(alignment)))
            });
        let planned = crate::plan::inputs::campaign_request(c, out, &r.wing, r.identification.as_ref(), segments, seen)
            .and_then(|req| crate::plan::plan(&req));
        let path = out.plan(&r.wing);
        match planned {
            Ok(p) => {
                crate::plan::write_plan(&p, &path)?;
                r.plan = Some(p);
            }
            Err(e) => {
                let _ = std::fs::remove_file(&path);
                let _ = std::fs::remove_file(path.with_extension("csv"));
                r.plan_error = Some(e.chain());
            }
        }
    }
    Ok(())
}

/// The records of wing set `wing`'s trials (for the trajectory method, and the steady method's
/// approach correction), from the tracks and aligned logs the batch handed on in memory; and the
/// trials that failed or cannot be made records, with why.
fn records_of(
    c: &Campaign,
    prior: &GliderFile,
    wing: &str,
    trials: &[TrialOutput],
) -> (Vec<TrialRecord>, Vec<SkippedTrial>) {
    let (mut records, mut skipped) = (Vec::new(), Vec::new());
    for (t, o) in c.trials.iter().zip(trials).filter(|(t, _)| t.wing == wing) {
        let (Some(rows), true) = (&o.track, o.status.ok()) else {
            skipped.push(failed_in_batch(&o.status));
            continue;
        };
        let alignment = o.segment.as_ref().and_then(|s| s.alignment.as_ref());
        match record_of(c, t, rows, o.log.as_ref().zip(alignment), 0.5 * prior.body.length_m) {
            Ok(r) => records.push(r),
            Err(e) => skipped.push(SkippedTrial {
                trial_id: t.trial_id.clone(),
                reason: e.chain(),
            }),
        }
    }
    (records, skipped)
}

/// Runs batch, identification and the report for a campaign.
pub fn run(c: &Campaign, opts: &BatchOptions) -> Result<RunSummary> {
    let out = OutputDir::new(&opts.out);
    let _lock = hold(&out)?;
    let BatchResult {
        summary,
        trials,
        segments,
        summary_rows,
    } = batch_held(c, opts)?;
    let prior = GliderFile::load(&c.glider_path())?;
    let truth = c.truth_glider().map(|p| GliderFile::load(&p)).transpose()?;
    let mut wings = identify_wings(c, &out, &prior, &segments, &trials)?;
    plan_wings(c, &out, &segments, &trials, &mut wings)?;
    let data = ReportData {
        campaign: c,
        out,
        calibration: summary.calibration.clone(),
        statuses: trials.iter().map(|t| t.status.clone()).collect(),
        segments,
        summary: summary_rows,
        trials: trials
            .into_iter()
            .map(|t| TrialData {
                track: t.track,
                segment: t.segment,
                log: t.log,
            })
            .collect(),
        wings,
        prior,
        truth,
    };
    let report = report::write(&data)?;
    Ok(RunSummary {
        batch: summary,
        wings: data.wings,
        report,
        truth: data.truth,
    })
}
