//! The report of a campaign: figures and a self-contained HTML page, drawn from a [`ReportData`]
//! (what the pipeline hands on in memory, or [`ReportData::load`] reads back from a finished
//! output folder through the same artifact types). [`write()`] writes `figures/` and `index.html`.
//!
//! Everything written depends only on the inputs, never on the clock, so a rerun with nothing
//! changed rewrites identical files.

mod figures;
pub(crate) mod html;

use std::path::PathBuf;

use serde::Serialize;

pub use figures::Figures;

use crate::artifact::{
    CalibrationReport, Identification, OutputDir, Plan, SegmentResult, SegmentRow, SummaryRow, TrackRow, TrialStatus,
};
use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::files;
use crate::identify::{
    identify_from_segments, recommend, IdentifyOptions, Method, PitchSource, Recommendation, SteadyInput,
};
use crate::model::GliderFile;
use crate::onboard::{read_log, OnboardLog};
use crate::table::read_rows;

/// A wing set's identifications by both methods, or why there is none.
#[derive(Debug, Clone, Serialize)]
pub struct WingResult {
    /// The wing set.
    pub wing: String,
    /// The steady method's.
    pub identification: Option<Identification>,
    /// Why the steady method could not identify it.
    pub error: Option<String>,
    /// The trajectory method's.
    pub trajectory: Option<Identification>,
    /// Why the trajectory method could not.
    pub trajectory_error: Option<String>,
    /// Which of the two results is recommended, and why (None where neither identified it).
    pub recommended: Option<Recommendation>,
    /// The plan for its next trials (`glidelab run` makes one per wing set), or why there is none.
    pub plan: Option<Plan>,
    /// Why no next trials could be planned.
    pub plan_error: Option<String>,
}

impl WingResult {
    /// The recommended method's identification.
    pub fn recommended_identification(&self) -> Option<&Identification> {
        match self.recommended.as_ref()?.method {
            Method::Steady => self.identification.as_ref(),
            Method::Trajectory => self.trajectory.as_ref(),
        }
    }
}

/// One trial's results, as the figures draw them (None for a trial that failed).
#[derive(Debug, Clone, Default)]
pub struct TrialData {
    /// The trial's track, where it has one.
    pub track: Option<Vec<TrackRow>>,
    /// Its segments, where it has them.
    pub segment: Option<SegmentResult>,
    /// Its aligned log, where it has one.
    pub log: Option<OnboardLog>,
}

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct ReportData<'a> {
    /// The campaign.
    pub campaign: &'a Campaign,
    /// Its output folder.
    pub out: OutputDir,
    /// The calibration's quality.
    pub calibration: CalibrationReport,
    /// Every trial's status.
    pub statuses: Vec<TrialStatus>,
    /// Every trial's segments.
    pub segments: Vec<SegmentRow>,
    /// The means over repeats.
    pub summary: Vec<SummaryRow>,
    /// One per trial of the campaign, in its order.
    pub trials: Vec<TrialData>,
    /// Each wing set's identifications and plan.
    pub wings: Vec<WingResult>,
    /// The glider file's coefficients (the prior).
    pub prior: GliderFile,
    /// The true coefficients, when the campaign carries them (synthetic campaigns).
    pub truth: Option<GliderFile>,
}

/// How the trials went.
pub struct Counts {
    /// Trials that succeeded.
    pub ok: usize,
    /// Trials that failed.
    pub failed: usize,
    /// Steady descents found.
    pub steady_descents: usize,
    /// Steady ascents found.
    pub steady_ascents: usize,
}

impl ReportData<'_> {
    /// How many trials succeeded and failed, and the steady phases found.
    pub fn counts(&self) -> Counts {
        let s = &self.statuses;
        Counts {
            ok: s.iter().filter(|s| s.ok()).count(),
            failed: s.iter().filter(|s| !s.ok()).count(),
            steady_descents: s.iter().filter(|s| s.descent_steady).count(),
            steady_ascents: s.iter().filter(|s| s.ascent_steady).count(),
        }
    }
}

impl<'a> ReportData<'a> {
    /// Reads a finished output folder of `glidelab run` (or of `batch`, whose wing sets then show
    /// as not identified) through the artifact types. An unreadable file is an error naming it;
    /// a failed trial's missing files are not (status.json says why it failed).
    pub fn load(campaign: &'a Campaign, out: OutputDir) -> Result<Self> {
        let calibration: CalibrationReport = files::read_json(&out.calibration_report())?;
        let statuses: Vec<TrialStatus> = files::read_json(&out.status())?;
        let segments: Vec<SegmentRow> = read_rows(&out.segments())?;
        let summary: Vec<SummaryRow> = read_rows(&out.summary())?;
        let prior = GliderFile::load(&campaign.glider_path())?;
        let rho_g = prior.environment.rho_g();
        let mapping = campaign.log_mapping();
        let mut trials = Vec::with_capacity(campaign.trials.len());
        for t in &campaign.trials {
            let status = statuses
                .iter()
                .find(|s| s.trial_id == t.trial_id)
                .ok_or_else(|| Error::file(&out.status(), format!("trial {} is missing", t.trial_id)))?;
            if !status.ok() {
                trials.push(TrialData::default());
                continue;
            }
            let track = crate::artifact::read_track(&out.track(&t.trial_id))?;
            let segment: SegmentResult = files::read_json(&out.segment(&t.trial_id))?;
            let log = t.log.as_ref().map(|p| read_log(p, &mapping, rho_g)).transpose()?;
            trials.push(TrialData {
                track: Some(track),
                segment: Some(segment),
                log,
            });
        }
        let mut wings = Vec::new();
        for w in &campaign.file.wings {
            let p = out.identification(w);
            let (identification, error) = if p.is_file() {
                (Some(files::read_json(&p)?), None)
            } else {
                // No report: say why the wing set cannot be identified, as `run` did (only whether
                // the fit fails matters here, so neither jackknife nor leave-one-out).
                let input = SteadyInput {
                    path: &out.segments(),
                    rows: &segments,
                    pitch: PitchSource::Any,
                    records: &[],
                };
                let quick = IdentifyOptions {
                    leave_one_out: false,
                    jackknife: false,
                    ..Default::default()
                };
                let error = match identify_from_segments(&input, &prior, w, &quick) {
                    Err(e) => e.chain(),
                    Ok(_) => format!(
                        "no identification report {} (glidelab run or glidelab identify writes it)",
                        p.display()
                    ),
                };
                (None, Some(error))
            };
            let tp = out.trajectory_identification(w);
            let (trajectory, trajectory_error) = if tp.is_file() {
                (Some(files::read_json(&tp)?), None)
            } else {
                (
                    None,
                    Some(format!(
                        "no trajectory identification report {} (`glidelab run`, or the trajectory method \
                    of `glidelab identify`, writes it)",
                        tp.display()
                    )),
                )
            };
            let pp = out.plan(w);
            let (plan, plan_error) = if pp.is_file() {
                (Some(files::read_json(&pp)?), None)
            } else {
                (None, Some(format!("no plan {} (glidelab run writes it)", pp.display())))
            };
            wings.push(WingResult {
                wing: w.clone(),
                recommended: recommend(identification.as_ref(), trajectory.as_ref()),
                identification,
                error,
                trajectory,
                trajectory_error,
                plan,
                plan_error,
            });
        }
        let truth = campaign.truth_glider().map(|p| GliderFile::load(&p)).transpose()?;
        Ok(ReportData {
            campaign,
            out,
            calibration,
            statuses,
            segments,
            summary,
            trials,
            wings,
            prior,
            truth,
        })
    }
}

/// Writes the figures and the page; returns the page's path.
pub fn write(d: &ReportData) -> Result<PathBuf> {
    let figs = figures::write_figures(d)?;
    let page = d.out.report();
    files::write_atomic(&page, html::page(d, &figs).as_bytes())?;
    Ok(page)
}
