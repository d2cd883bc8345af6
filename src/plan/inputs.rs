//! Where `glidelab plan` takes its inputs from: [`PlanFiles`], the command line's files and values
//! (a synth spec, a campaign and its batch output, or the tank and view given outright), turned
//! into a [`PlanRequest`] by [`PlanFiles::request`], each missing piece with its documented default.

use std::path::{Path, PathBuf};

use super::candidates::{spread_of, Simulation};
use super::{default_simulation, Criterion, Existing, PlanMethod, PlanRequest, View, DEFAULT_FLOW_M_S};
use crate::artifact::{Alignment, Identification, OutputDir, Phase, Quality, SegmentRow, TrackRow};
use crate::camera::PlaneCamera;
use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::identify::{measurements_from_segments, PitchSource};
use crate::model::{Controls, Glider, GliderFile, COEFFICIENT_NAMES};
use crate::onboard::OnboardLog;
use crate::synth::spec::{load_campaign, Campaign as SynthCampaign, TankSpec};
use crate::synth::trial::Flow;
use crate::units::{self, parse_range, Dim};

/// Release point's distance from the near wall when neither the spec nor the command line gives it (m).
pub(crate) const DEFAULT_RELEASE_X_M: f64 = 0.4;
/// How far above the floor the glider turns when neither the spec nor the command line says (m).
pub(crate) const DEFAULT_TURN_CLEARANCE_M: f64 = 0.5;

/// The inputs of `glidelab plan` as the command line gives them (clap derives the options from
/// these fields and their docs); [`PlanFiles::request`] reads the files and checks the values.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanFiles {
    /// Glider description file (TOML).
    #[arg(long)]
    pub glider: PathBuf,
    /// Wing set (a [wings.NAME] table of the glider file).
    #[arg(long)]
    pub wing: String,
    /// Identification report (`identified/<wing>.json` or `-trajectory.json`) whose coefficients to
    /// plan at; default the batch output's (--tracks), else the glider file's.
    #[arg(long, conflicts_with = "prior")]
    pub identified: Option<PathBuf>,
    /// Plan at the glider file's coefficients even where an identification exists.
    #[arg(long)]
    pub prior: bool,
    /// A synth spec: its tank and camera (the view), and with --spec-out the campaign to append the plan to.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Campaign folder: its `[tank]`; with --tracks its batch output's camera, segments and identification.
    #[arg(long)]
    pub campaign: Option<PathBuf>,
    /// The batch output folder (camera.yaml, segments.csv, identified/) of the trials already run.
    #[arg(long)]
    pub tracks: Option<PathBuf>,
    /// Tank length (overrides the spec's or the campaign's).
    #[arg(long = "tank-length", value_name = "TANK_LENGTH", value_parser = units::length)]
    pub tank_length_m: Option<f64>,
    /// Tank depth (overrides the spec's or the campaign's).
    #[arg(long = "tank-depth", value_name = "TANK_DEPTH", value_parser = units::length)]
    pub tank_depth_m: Option<f64>,
    /// Release point's distance from the near wall (default the spec's, else 0.4 m).
    #[arg(long = "release-x", value_name = "RELEASE_X", value_parser = units::length)]
    pub release_x_m: Option<f64>,
    /// Depth at which the glider turns (default the spec's, else 0.5 m above the floor).
    #[arg(long = "turn-depth", value_name = "TURN_DEPTH", value_parser = units::length)]
    pub turn_depth_m: Option<f64>,
    /// The glide plane's rectangle the camera sees, X0:X1,Z0:Z1 in metres (default from the camera).
    #[arg(long)]
    pub camera_view: Option<String>,
    /// Camera file with the glide plane (camera.yaml from calibrate or run), for the view.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// segments.csv of the trials already run (default the batch output's).
    #[arg(long)]
    pub existing: Option<PathBuf>,
    /// Candidate net buoyancies START:STOP:COUNT, for example 10g:40g:30.
    #[arg(long)]
    pub m0: String,
    /// Candidate movable-mass positions START:STOP:COUNT, for example 2mm:12mm:30.
    #[arg(long, allow_hyphen_values = true)]
    pub rp1: String,
    /// Number of trials to plan (repeats of a setting count one each).
    #[arg(long)]
    pub trials: usize,
    /// a: the sum of the squared relative standard errors (the default); d: the determinant of
    /// the information; e: its smallest eigenvalue (the worst-determined combination).
    #[arg(long, value_enum, default_value_t = Criterion::A)]
    pub criterion: Criterion,
    /// The identification the trials serve: steady (only trials that settle in view count) or trajectory.
    #[arg(long, value_enum, default_value_t = PlanMethod::Steady)]
    pub method: PlanMethod,
    /// Coefficients the plan is for (the others held).
    #[arg(long, default_value_t = COEFFICIENT_NAMES.join(","))]
    pub fit: String,
    /// Largest steady angle of attack a planned glide may have (the polars do not hold towards the stall).
    #[arg(long = "max-alpha", value_name = "MAX_ALPHA", default_value = "10deg", value_parser = units::angle)]
    pub max_alpha_rad: f64,
}

/// The coefficients a plan is made at and what the identification they come from says of its
/// errors (see [`PlanRequest`]).
struct PlannedAt {
    glider: Glider,
    model: String,
    crb_ratio: Option<Vec<f64>>,
    scatter: Option<[f64; 3]>,
    se_identified: Vec<Option<f64>>,
    /// The identification's covariance, for the candidates' draws.
    spread: Option<[[f64; 6]; 6]>,
}

impl PlanFiles {
    /// The request, and the synth spec it was read from (for `--spec-out`): each piece from the
    /// command line, else the spec, else the campaign and its batch output, else its default.
    pub fn request(&self) -> Result<(PlanRequest, Option<SynthCampaign>)> {
        let m0s = parse_range(&self.m0, Dim::Mass).map_err(|e| Error::parameter("m0", e.chain()))?;
        let rp1s = parse_range(&self.rp1, Dim::Length).map_err(|e| Error::parameter("rp1", e.chain()))?;
        let fit = crate::identify::parse_fit(&self.fit)?;
        let file = GliderFile::load(&self.glider)?;
        let base = file.glider(&self.wing)?;
        let spec = self.spec.as_deref().map(load_campaign).transpose()?;
        let campaign = self.campaign.as_deref().map(Campaign::load).transpose()?;
        if let Some(c) = &campaign {
            c.check_wing(&self.wing)?;
        }
        let out = self.tracks.as_ref().map(OutputDir::new);
        let tank = self.tank(spec.as_ref(), campaign.as_ref())?;
        let view = self.view(&base, spec.as_ref(), out.as_ref())?;
        // What was run already: segments.csv's rows of this wing set.
        let segments = self
            .existing
            .clone()
            .or(out.as_ref().map(OutputDir::segments).filter(|p| p.exists()));
        let existing = match &segments {
            Some(path) => existing_of(path, &crate::table::read_rows(path)?, &self.wing)?,
            None => Existing::default(),
        };
        let at = self.planned_at(base, out.as_ref(), &fit)?;
        let mut simulation = default_simulation(
            spec.as_ref().map_or(30.0, |s| s.spec.camera.fps),
            spec.as_ref()
                .map_or(Flow::wandering(DEFAULT_FLOW_M_S), |s| s.spec.noise.flow()),
        );
        simulation.max_alpha_rad = self.max_alpha_rad;
        if let Some(spread) = at.spread {
            simulation.spread = spread;
        }
        let req = PlanRequest {
            glider: at.glider,
            model: at.model,
            wing: self.wing.clone(),
            fit,
            tank,
            view,
            m0s,
            rp1s,
            trials: self.trials,
            criterion: self.criterion,
            method: self.method,
            existing,
            simulation,
            scatter: at.scatter,
            crb_ratio: at.crb_ratio,
            se_identified: at.se_identified,
        };
        Ok((req, spec))
    }

    /// The tank: the command line, else the spec's, else the campaign's [tank].
    fn tank(&self, spec: Option<&SynthCampaign>, campaign: Option<&Campaign>) -> Result<TankSpec> {
        let spec_tank = spec.map(|s| s.spec.tank);
        let campaign_tank = campaign.and_then(|c| c.file.tank);
        let length = self
            .tank_length_m
            .or(spec_tank.map(|t| t.length_m))
            .or(campaign_tank.map(|t| t.length_m));
        let depth = self
            .tank_depth_m
            .or(spec_tank.map(|t| t.depth_m))
            .or(campaign_tank.map(|t| t.depth_m));
        let (Some(length_m), Some(depth_m)) = (length, depth) else {
            return Err(Error::input(
                "the tank is unknown: give its length and depth (`tank_length_m`, `tank_depth_m`), \
                 a synth spec (`spec`), or a campaign whose campaign.toml has a [tank] section",
            ));
        };
        Ok(TankSpec {
            length_m,
            depth_m,
            release_x_m: self
                .release_x_m
                .or(spec_tank.map(|t| t.release_x_m))
                .unwrap_or(DEFAULT_RELEASE_X_M),
            programmed_depth_m: self
                .turn_depth_m
                .or(spec_tank.map(|t| t.programmed_depth_m))
                .unwrap_or(depth_m - DEFAULT_TURN_CLEARANCE_M),
        })
    }

    /// The view: given, else from a camera file, the spec's camera, or the batch output's camera.yaml.
    fn view(&self, base: &Glider, spec: Option<&SynthCampaign>, out: Option<&OutputDir>) -> Result<Option<View>> {
        let margin = 0.5 * base.body.length_m;
        let camera_file = self
            .camera
            .clone()
            .or(out.map(OutputDir::camera).filter(|p| p.exists()));
        Ok(match (&self.camera_view, &camera_file, spec) {
            (Some(text), _, _) => Some(View::parse(text)?),
            (None, Some(path), _) => {
                Some(View::from_camera(&PlaneCamera::read(path)?, margin).map_err(|e| e.in_file(path))?)
            }
            (None, None, Some(s)) => Some(
                View::from_camera(
                    &PlaneCamera {
                        intrinsics: s.spec.intrinsics(),
                        pose: s.spec.plane_pose(),
                    },
                    margin,
                )
                .map_err(|e| e.in_file(&s.spec_path))?,
            ),
            _ => None,
        })
    }

    /// The coefficients to plan at (the identification given, else the batch output's of the
    /// plan's method, else the glider file's) and the trajectory method's interval widening.
    fn planned_at(&self, base: Glider, out: Option<&OutputDir>, fit: &[usize]) -> Result<PlannedAt> {
        let steady_report = out.map(|o| o.identification(&self.wing)).filter(|p| p.exists());
        let trajectory_report = out
            .map(|o| o.trajectory_identification(&self.wing))
            .filter(|p| p.exists());
        let chosen = match (self.prior, &self.identified, self.method) {
            (true, _, _) => None,
            (false, Some(p), _) => Some(p.clone()),
            (false, None, PlanMethod::Steady) => steady_report.clone(),
            (false, None, PlanMethod::Trajectory) => trajectory_report.clone().or(steady_report.clone()),
        };
        let mut at = PlannedAt {
            glider: base,
            model: format!("of the glider file ({})", self.glider.display()),
            crb_ratio: None,
            scatter: None,
            se_identified: Vec::new(),
            spread: None,
        };
        if let Some(path) = &chosen {
            let id: Identification = crate::files::read_json(path)?;
            if id.wing != self.wing {
                return Err(Error::file(
                    path,
                    format!("this identification is of wing set '{}', not '{}'", id.wing, self.wing),
                ));
            }
            at.scatter = id.extra_scatter;
            at.spread = Some(spread_of(&id));
            at.glider.wing = id.wing_set();
            at.model = format!("identified ({})", path.display());
            at.crb_ratio = crb_ratios(&id, fit);
            at.se_identified = reported_se(&id, fit);
        }
        if self.method == PlanMethod::Trajectory && at.crb_ratio.is_none() {
            if let Some(path) = &trajectory_report {
                at.crb_ratio = crb_ratios(&crate::files::read_json(path)?, fit);
            }
        }
        Ok(at)
    }
}

/// Trials `glidelab run` plans for each wing set.
pub const RUN_PLAN_TRIALS: usize = 10;
/// Candidates per control in the plan of `glidelab run` (20 x 20 settings).
pub(crate) const RUN_PLAN_GRID: usize = 20;

/// One trial as the run's plan reads it: its track, and its log with the log's alignment.
pub(crate) type TrialView<'t> = (&'t [TrackRow], Option<(&'t OnboardLog, &'t Alignment)>);

/// The plan `glidelab run` makes for wing set `wing` of campaign `c`: the tank of campaign.toml's
/// `[tank]`, the release point and the turn depth the trials show (medians over the trials: the
/// first tracked x, and the depth where the log's pump first runs, in the video's depth; without
/// logs 0.5 m above the floor), the calibrated camera's view, the batch's segments and the steady
/// identification `id` (or the glider file's coefficients where there is none), over settings
/// from half the smallest to 1.5 times the largest m0 and r_p1 run so far, [`RUN_PLAN_TRIALS`] trials.
pub fn campaign_request<'t>(
    c: &Campaign,
    out: &OutputDir,
    wing: &str,
    id: Option<&Identification>,
    segments: &[SegmentRow],
    trials: impl Iterator<Item = TrialView<'t>>,
) -> Result<PlanRequest> {
    let file = GliderFile::load(&c.glider_path())?;
    let mut glider = file.glider(wing)?;
    let tank = c.file.tank.ok_or_else(|| {
        Error::input(
            "campaign.toml has no [tank] section (length_m, depth_m), so the tank the trials must fit is unknown",
        )
    })?;
    let (mut xs, mut zs) = (Vec::new(), Vec::new());
    for (rows, log) in trials {
        if let Some(x) = rows.iter().filter(|r| r.quality == Quality::Ok).find_map(|r| r.x_m) {
            xs.push(x);
        }
        if let Some((log, al)) = log {
            let first = log.samples.iter().find_map(|s| s.pump);
            let turn = log
                .samples
                .iter()
                .find(|s| s.pump.is_some() && s.pump != first)
                .and_then(|s| s.depth_m);
            zs.extend(turn.map(|d| d - al.depth_bias_m));
        }
    }
    let median = |mut v: Vec<f64>| crate::stats::upper_median(&mut v, f64::total_cmp);
    let tank = TankSpec {
        length_m: tank.length_m,
        depth_m: tank.depth_m,
        release_x_m: median(xs).unwrap_or(DEFAULT_RELEASE_X_M),
        programmed_depth_m: median(zs)
            .unwrap_or(tank.depth_m - DEFAULT_TURN_CLEARANCE_M)
            .min(tank.depth_m - 0.05),
    };
    let view = View::from_camera(&PlaneCamera::read(&out.camera())?, 0.5 * glider.body.length_m)
        .map_err(|e| e.in_file(&out.camera()))?;
    let existing = existing_of(&out.segments(), segments, wing)?;
    if existing.settings.is_empty() {
        return Err(Error::input(format!(
            "wing {wing}: no trial was run, so there are no ranges to plan over"
        )));
    }
    let range = |v: Vec<f64>| -> Vec<f64> {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (a, b) = if lo > 0.0 {
            (0.5 * lo, 1.5 * hi)
        } else {
            (lo - 0.5 * (hi - lo).max(1e-3), hi + 0.5 * (hi - lo).max(1e-3))
        };
        (0..RUN_PLAN_GRID)
            .map(|i| a + (b - a) * i as f64 / (RUN_PLAN_GRID - 1) as f64)
            .collect()
    };
    let m0s = range(existing.settings.iter().map(|s| s.m0_kg).collect());
    let rp1s = range(existing.settings.iter().map(|s| s.rp1_m).collect());
    let mut model = format!("of the glider file ({})", c.glider_path().display());
    if let Some(id) = id {
        glider.wing = id.wing_set();
        model = "identified by the steady method".into();
    }
    Ok(PlanRequest {
        glider,
        model,
        wing: wing.into(),
        fit: (0..6).collect(),
        tank,
        view: Some(view),
        m0s,
        rp1s,
        trials: RUN_PLAN_TRIALS,
        criterion: Criterion::A,
        method: PlanMethod::Steady,
        existing,
        simulation: Simulation {
            spread: id.map_or([[0.0; 6]; 6], spread_of),
            ..default_simulation(c.file.fps.unwrap_or(30.0), Flow::wandering(DEFAULT_FLOW_M_S))
        },
        scatter: id.and_then(|i| i.extra_scatter),
        crb_ratio: None,
        se_identified: id.map_or(Vec::new(), |id| reported_se(id, &(0..6).collect::<Vec<_>>())),
    })
}

/// The standard errors identification `id` reports for the coefficients `fit` (None for one it
/// held).
fn reported_se(id: &Identification, fit: &[usize]) -> Vec<Option<f64>> {
    fit.iter()
        .map(|&i| {
            id.coefficients
                .iter()
                .find(|c| c.fitted && c.name == COEFFICIENT_NAMES[i])
                .map(|c| c.se)
        })
        .collect()
}

/// A trajectory identification's standard errors over its Cramer-Rao bound for the coefficients
/// `fit`; None for a steady identification or where one is missing.
fn crb_ratios(id: &Identification, fit: &[usize]) -> Option<Vec<f64>> {
    let t = id.trajectory.as_ref()?;
    fit.iter()
        .map(|&i| {
            let name = COEFFICIENT_NAMES[i];
            let se = id.coefficients.iter().find(|c| c.name == name && c.fitted)?.se;
            let crb = t.crb_names.iter().position(|n| n == name).map(|k| t.crb_se[k])?;
            (crb > 0.0 && se > 0.0).then(|| se / crb)
        })
        .collect()
}

/// What segments.csv's rows `rows` (read from `path`) say was run of wing set `wing`: its steady
/// glides and each trial's descent controls.
fn existing_of(path: &Path, rows: &[SegmentRow], wing: &str) -> Result<Existing> {
    let mut existing = Existing {
        glides: measurements_from_segments(path, rows, wing, PitchSource::Any)?,
        settings: Vec::new(),
    };
    let mut seen: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.wing == wing && r.phase == Phase::Descent) {
        if !seen.contains(&r.trial_id.as_str()) {
            seen.push(&r.trial_id);
            existing.settings.push(Controls {
                m0_kg: r.m0_kg,
                rp1_m: r.rp1_m,
            });
        }
    }
    Ok(existing)
}
