//! The campaign spec (TOML) of `glidelab synth`: camera, plane, tank, board, noise and trials.
//! Everything is checked before any rendering starts.
//!
//! Principal types: the [`CampaignSpec`] (with its [`CameraSpec`], [`PlaneSpec`], [`TankSpec`],
//! [`CalibrationSpec`], [`NoiseSpec`] and [`TrialSpec`]s), checked into a [`Campaign`] by
//! [`load_campaign`], and each trial to make as a [`TrialPlan`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use crate::calib::board::{BoardKind, BoardSpec};
use crate::camera::{Intrinsics, PlanePose};
use crate::error::{Error, Result};
use crate::model::{Controls, GliderFile};
use crate::units::trimmed;

/// The simulated camera (`[camera]`): its image size, frame rate, pinhole and distortion, and the video codec.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Frames per second.
    pub fps: f64,
    /// Focal length along x (px).
    pub fx_px: f64,
    /// Focal length along y (px).
    pub fy_px: f64,
    /// Principal point's x (px).
    pub cx_px: f64,
    /// Principal point's y (px).
    pub cy_px: f64,
    /// k1, k2, p1, p2, k3 in OpenCV's order and meaning, or eight values: then k4, k5, k6 of
    /// OpenCV's rational model follow.
    pub distortion: Vec<f64>,
    /// MJPG, FFV1, avc1 or mp4v.
    pub codec: String,
}

/// Where the glide plane is seen from (`[plane]`): the camera's distance along its optical axis and its
/// misalignment.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Distance from the camera to the glide plane along the optical axis (m).
    pub distance_m: f64,
    /// The camera's yaw against the plane's normal (deg).
    pub yaw_deg: f64,
    /// Its pitch (deg).
    pub pitch_deg: f64,
    /// Its roll about the optical axis (deg).
    pub roll_deg: f64,
    /// The tank point on the optical axis: its X (m).
    pub center_x_m: f64,
    /// Its depth (m).
    pub center_z_m: f64,
}

/// The tank (`[tank]`): its size, the release point and the programmed turn depth.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSpec {
    /// Length (m).
    pub length_m: f64,
    /// Depth (m).
    pub depth_m: f64,
    /// Where the glider is released (m from the near wall).
    pub release_x_m: f64,
    /// The depth at which the glider turns (m).
    pub programmed_depth_m: f64,
}

impl TankSpec {
    /// How far the steady glide `s` runs from release to the programmed depth (m).
    pub(crate) fn descent_run_m(&self, s: &crate::model::SteadyGlide) -> f64 {
        self.programmed_depth_m * s.horizontal_speed_m_s() / s.vertical_speed_m_s().max(1e-9)
    }
    /// Whether a descent at `s` turns before it reaches the far wall (estimated from the steady glide).
    pub(crate) fn turns_inside(&self, s: &crate::model::SteadyGlide) -> bool {
        self.release_x_m + self.descent_run_m(s) <= self.length_m
    }
}

/// The calibration views to render (`[calibration]`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// Images of the board held in other poses, for the intrinsics.
    pub views: u32,
}

/// The noise of the camera, the water and the onboard log (`[noise]`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Sensor noise (grey levels, standard deviation).
    pub pixel_sigma: f64,
    /// Mean number of bubbles in view per frame.
    pub bubbles: f64,
    /// Random tank currents (m/s, standard deviation per axis).
    pub flow_sigma_m_s: f64,
    /// Their correlation time (s); 4 s where not given.
    #[serde(default = "default_flow_time_s")]
    pub flow_time_s: f64,
    /// A mean current (m/s, along the tank and down); none where not given.
    #[serde(default)]
    pub flow_mean_m_s: [f64; 2],
    /// The mean current's period (s): it swings as cos(2 pi t / period) from a phase drawn per
    /// trial; 0 (where not given) keeps it constant.
    #[serde(default)]
    pub flow_mean_period_s: f64,
    /// Noise of the log's depth (m).
    pub log_depth_sigma_m: f64,
    /// Noise of the log's pitch (deg).
    pub log_pitch_sigma_deg: f64,
    /// The log's sample rate (Hz).
    pub log_rate_hz: f64,
    /// The log clock's offset from the video's (s).
    pub log_clock_offset_s: f64,
    /// The log clock's drift (ppm).
    pub log_clock_drift_ppm: f64,
}

fn default_flow_time_s() -> f64 {
    crate::synth::trial::FLOW_TIME_S
}

impl NoiseSpec {
    /// The tank's water as the simulator moves it.
    pub fn flow(&self) -> crate::synth::trial::Flow {
        crate::synth::trial::Flow {
            sigma_m_s: self.flow_sigma_m_s,
            time_s: self.flow_time_s,
            mean_m_s: self.flow_mean_m_s,
            mean_period_s: self.flow_mean_period_s,
        }
    }
}

/// What real tanks bring beyond the noise, each off unless the spec's `[disturbances]` turns it on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceSpec {
    /// The glider's path heads out of the calibrated plane by this angle (deg, positive towards
    /// the camera): it comes closer by tan(angle) for every metre it travels along the tank, and
    /// its body is yawed by as much. 0: it stays in the plane.
    pub lateral_drift_deg: f64,
    /// The glider is released this far from the calibrated plane (m, positive towards the
    /// camera), and its path keeps to that distance (plus any lateral drift): a lab that hangs it
    /// a little off the plane its board was in.
    pub release_offset_m: f64,
    /// The camera's auto-exposure wanders slowly: every frame's brightness by up to this
    /// fraction either way (0.15: 15 %).
    pub exposure_drift: f64,
    /// The camera's white balance wanders slowly: the red and the blue channel's gains against
    /// the green one by up to this fraction either way (0.1: 10 %). The video is then written in
    /// colour, the water tinting the scene blue-green (0: grey video).
    pub white_balance_drift: f64,
    /// Turbid water: a veil of scattered light between the camera and the scene; the glider's
    /// own light is let through by 1 - turbidity, the wall's (half as far again) by less
    /// (0: clear; 0.4: the glider's contrast against the wall down to about 57 %).
    pub turbidity: f64,
    /// A light glider in front of a dark wall (instead of a dark glider on a light one).
    pub light_glider: bool,
    /// People and things moving beyond the tank's window, faint and out of focus: how many cross
    /// the view per minute.
    pub passers_by_per_min: f64,
    /// A pole holds the glider from above until release, then withdraws up through the surface
    /// in this many seconds (0: no pole).
    pub pole_withdraw_s: f64,
    /// A thin tether cable trails from the glider's tail up through the surface.
    pub tether: bool,
}

impl DisturbanceSpec {
    /// Whether no disturbance is on.
    pub fn is_none(&self) -> bool {
        *self == DisturbanceSpec::default()
    }
}

/// One setting of the campaign (`[[trials]]`), run `repeats` times.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialSpec {
    /// The wing set.
    pub wing: String,
    /// Net buoyancy m0 of the descent (kg).
    pub m0_kg: f64,
    /// Movable-mass position r_p1 of the descent (m).
    pub rp1_m: f64,
    /// How many trials at this setting.
    pub repeats: u32,
}

/// A whole campaign spec.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// The campaign's name (it names its folder).
    pub name: String,
    /// Seed of every random draw (same spec and seed, same files).
    pub seed: u64,
    /// Path of the glider TOML, relative to the spec.
    pub glider: PathBuf,
    /// The camera.
    pub camera: CameraSpec,
    /// The glide plane's pose.
    pub plane: PlaneSpec,
    /// The tank.
    pub tank: TankSpec,
    /// The calibration board.
    pub board: BoardSpec,
    /// The calibration views.
    pub calibration: CalibrationSpec,
    /// The noise.
    pub noise: NoiseSpec,
    /// What a real tank brings (off unless given).
    #[serde(default, skip_serializing_if = "DisturbanceSpec::is_none")]
    pub disturbances: DisturbanceSpec,
    /// The trials.
    pub trials: Vec<TrialSpec>,
}

/// The most trials one spec may make (repeats included): a night of tank time is tens.
pub(crate) const MAX_TRIALS: u64 = 10_000;

/// A spec that passed every check, with its glider loaded.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The spec.
    pub spec: CampaignSpec,
    /// Where it was read from.
    pub spec_path: PathBuf,
    /// The glider file it names.
    pub glider_path: PathBuf,
    /// The glider file (the truth of the campaign).
    pub glider: GliderFile,
}

/// The four-character code of a codec name, or an error listing the ones glidelab writes.
pub fn fourcc(codec: &str) -> Result<[char; 4]> {
    match codec {
        "MJPG" | "FFV1" | "avc1" | "mp4v" | "XVID" => {
            let c: Vec<char> = codec.chars().collect();
            Ok([c[0], c[1], c[2], c[3]])
        }
        other => Err(Error::input(format!(
            "camera.codec = '{other}': use one of MJPG, FFV1, avc1, mp4v, XVID"
        ))),
    }
}

/// The container extension that suits a codec.
pub(crate) fn video_extension(codec: &str) -> &'static str {
    match codec {
        "avc1" | "mp4v" => "mp4",
        "FFV1" => "mkv",
        _ => "avi",
    }
}

impl CampaignSpec {
    pub(crate) fn plane_pose(&self) -> PlanePose {
        let p = &self.plane;
        PlanePose::from_view(
            p.distance_m,
            p.yaw_deg.to_radians(),
            p.pitch_deg.to_radians(),
            p.roll_deg.to_radians(),
            p.center_x_m,
            p.center_z_m,
        )
    }
    /// The camera's intrinsics.
    pub fn intrinsics(&self) -> Intrinsics {
        let c = &self.camera;
        let mut k = Intrinsics {
            width_px: c.width_px,
            height_px: c.height_px,
            fx_px: c.fx_px,
            fy_px: c.fy_px,
            cx_px: c.cx_px,
            cy_px: c.cy_px,
            distortion: [0.0; 5],
            rational: [0.0; 3],
        };
        k.set_coefficients(&c.distortion);
        k
    }
}

/// Reads and checks a campaign spec: every error names the spec file and the key or trial.
pub fn load_campaign(path: &Path) -> Result<Campaign> {
    let text = crate::files::read_text(path)?;
    let spec: CampaignSpec =
        toml::from_str(&text).map_err(|e| Error::file(path, e.to_string().trim_end().to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let glider_path = base.join(&spec.glider);
    let glider = GliderFile::load(&glider_path)?;
    let problems = check(&spec, &glider);
    if !problems.is_empty() {
        return Err(Error::file(path, problems.join("; ")));
    }
    Ok(Campaign {
        spec,
        spec_path: path.to_path_buf(),
        glider_path,
        glider,
    })
}

/// Every problem of the spec, each naming its key: the camera, the disturbances, the scene (name,
/// plane, tank, board, calibration), the noise and the trials.
fn check(spec: &CampaignSpec, glider: &GliderFile) -> Vec<String> {
    let mut p = Vec::new();
    check_camera(spec, &mut p);
    check_disturbances(spec, &mut p);
    check_scene(spec, &mut p);
    check_noise(spec, &mut p);
    check_trials(spec, glider, &mut p);
    p
}

fn check_camera(spec: &CampaignSpec, p: &mut Vec<String>) {
    let c = &spec.camera;
    if c.width_px < 64 || c.height_px < 64 {
        p.push("camera.width_px and camera.height_px must be at least 64".into());
    }
    if c.width_px % 2 == 1 || c.height_px % 2 == 1 {
        p.push("camera.width_px and camera.height_px must be even (video codecs need it)".into());
    }
    if !(c.fps > 0.0 && c.fps <= 240.0) {
        p.push(format!("camera.fps = {}: must be in (0, 240]", c.fps));
    }
    if !(c.fx_px > 0.0 && c.fy_px > 0.0) {
        p.push("camera.fx_px and camera.fy_px must be positive".into());
    }
    if let Err(e) = fourcc(&c.codec) {
        p.push(e.chain());
    }
    if c.distortion.len() != 5 && c.distortion.len() != 8 {
        p.push(format!(
            "camera.distortion has {} values: give 5 (k1 k2 p1 p2 k3) or 8 (k1 k2 p1 p2 k3 k4 k5 k6, the rational \
                model)",
            c.distortion.len()
        ));
    }
}

fn check_disturbances(spec: &CampaignSpec, p: &mut Vec<String>) {
    let d = &spec.disturbances;
    if !(d.release_offset_m.abs() <= 0.5) {
        p.push(format!(
            "disturbances.release_offset_m = {}: give at most 0.5 m either way",
            d.release_offset_m
        ));
    }
    if !(d.lateral_drift_deg.abs() <= 20.0) {
        p.push(format!(
            "disturbances.lateral_drift_deg = {}: give at most 20 deg either way",
            d.lateral_drift_deg
        ));
    }
    for (name, v, hi) in [
        ("exposure_drift", d.exposure_drift, 0.5),
        ("white_balance_drift", d.white_balance_drift, 0.5),
        ("turbidity", d.turbidity, 0.9),
        ("passers_by_per_min", d.passers_by_per_min, 60.0),
        ("pole_withdraw_s", d.pole_withdraw_s, 10.0),
    ] {
        if !(0.0..=hi).contains(&v) {
            p.push(format!("disturbances.{name} = {v}: give a value from 0 to {hi}"));
        }
    }
}

fn check_scene(spec: &CampaignSpec, p: &mut Vec<String>) {
    if !spec
        .name
        .chars()
        .all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_')
        || spec.name.is_empty()
    {
        p.push(format!(
            "name = '{}': use letters, digits, '-' and '_' only (it names a folder)",
            spec.name
        ));
    }
    let pl = &spec.plane;
    if !(pl.distance_m > 0.0) {
        p.push("plane.distance_m must be positive".into());
    }
    for (k, v) in [
        ("plane.yaw_deg", pl.yaw_deg),
        ("plane.pitch_deg", pl.pitch_deg),
        ("plane.roll_deg", pl.roll_deg),
    ] {
        if v.abs() > 30.0 {
            p.push(format!(
                "{k} = {v}: a misalignment of more than 30 deg is not a glide-plane view"
            ));
        }
    }
    let t = &spec.tank;
    if !(t.length_m > 0.0 && t.depth_m > 0.0) {
        p.push("tank.length_m and tank.depth_m must be positive".into());
    }
    if !(t.release_x_m >= 0.0 && t.release_x_m < t.length_m) {
        p.push(format!(
            "tank.release_x_m = {} is outside the tank (0 to {} m)",
            t.release_x_m, t.length_m
        ));
    }
    if !(t.programmed_depth_m > 0.0 && t.programmed_depth_m < t.depth_m) {
        p.push(format!(
            "tank.programmed_depth_m = {} must lie between 0 and tank.depth_m = {}",
            t.programmed_depth_m, t.depth_m
        ));
    }
    if let Err(e) = spec.board.validate() {
        p.push(e.chain());
    }
    if spec.calibration.views < 4 {
        p.push("calibration.views must be at least 4".into());
    }
}

/// A mean current at least this fast (m/s) is a typo: a glider in a tank moves at 0.1 m/s.
const MAX_MEAN_FLOW_M_S: f64 = 0.05;

fn check_noise(spec: &CampaignSpec, p: &mut Vec<String>) {
    let n = &spec.noise;
    for (k, v) in [
        ("noise.pixel_sigma", n.pixel_sigma),
        ("noise.bubbles", n.bubbles),
        ("noise.flow_sigma_m_s", n.flow_sigma_m_s),
        ("noise.flow_mean_period_s", n.flow_mean_period_s),
        ("noise.log_depth_sigma_m", n.log_depth_sigma_m),
        ("noise.log_pitch_sigma_deg", n.log_pitch_sigma_deg),
    ] {
        if !(v >= 0.0 && v.is_finite()) {
            p.push(format!("{k} = {v}: must be zero or positive"));
        }
    }
    if !(n.log_rate_hz > 0.0) {
        p.push("noise.log_rate_hz must be positive".into());
    }
    if !(n.flow_time_s > 0.0 && n.flow_time_s.is_finite()) {
        p.push(format!("noise.flow_time_s = {}: must be positive", n.flow_time_s));
    }
    if !n
        .flow_mean_m_s
        .iter()
        .all(|v| v.is_finite() && v.abs() < MAX_MEAN_FLOW_M_S)
    {
        p.push(format!(
            "noise.flow_mean_m_s = {:?}: each must be below {MAX_MEAN_FLOW_M_S} m/s in size (a tank's \
             currents are mm/s)",
            n.flow_mean_m_s
        ));
    }
}

/// Each trial: a known wing set, repeats, a descent, a steady glide at its controls that turns
/// before the far wall.
fn check_trials(spec: &CampaignSpec, glider: &GliderFile, p: &mut Vec<String>) {
    let t = &spec.tank;
    if spec.trials.is_empty() {
        p.push("no [[trials]]".into());
    }
    let planned: u64 = spec.trials.iter().map(|t| u64::from(t.repeats)).sum();
    if planned > MAX_TRIALS {
        p.push(format!(
            "{planned} trials (repeats included): a campaign spec makes at most {MAX_TRIALS}"
        ));
    }
    for (i, tr) in spec.trials.iter().enumerate() {
        let at = format!(
            "trials[{i}] (wing {}, m0 {} kg, r_p1 {} m)",
            tr.wing, tr.m0_kg, tr.rp1_m
        );
        let Ok(g) = glider.glider(&tr.wing) else {
            p.push(format!(
                "{at}: unknown wing set '{}' (the glider has: {})",
                tr.wing,
                glider.wings.keys().cloned().collect::<Vec<_>>().join(", ")
            ));
            continue;
        };
        if tr.repeats == 0 {
            p.push(format!("{at}: repeats must be at least 1"));
        }
        if !(tr.m0_kg > 0.0) {
            p.push(format!(
                "{at}: m0_kg must be positive (a trial starts with a glide down)"
            ));
            continue;
        }
        let sol = crate::model::solve_steady(
            &g,
            Controls {
                m0_kg: tr.m0_kg,
                rp1_m: tr.rp1_m,
            },
        );
        match sol.preferred() {
            None => p.push(format!(
                "{at}: no steady glide at these controls: {}",
                sol.reason.unwrap_or_default()
            )),
            Some(s) => {
                let run = t.descent_run_m(s);
                if !t.turns_inside(s) {
                    p.push(format!(
                        "{at}: the glide down would reach the far wall (about {:.2} m from release to the programmed \
                            depth, {:.2} m left)",
                        run,
                        t.length_m - t.release_x_m
                    ));
                }
            }
        }
    }
}

/// One trial of the campaign as expanded from the spec: one line of trials.csv.
#[derive(Debug, Clone, Serialize)]
pub struct TrialPlan {
    /// The trial's identifier (wing, m0, r_p1 and repeat).
    pub trial_id: String,
    /// The wing set.
    pub wing: String,
    /// Net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Which repeat of the setting.
    pub repeat: u32,
    /// Index in the campaign, for seeding.
    pub index: usize,
}

impl CampaignSpec {
    /// Every trial, repeats expanded, with readable ids like `large_20g_6mm_r1`. Repeats are
    /// numbered on across entries of the same setting, so that trials appended to a spec (as
    /// `glidelab plan --spec-out` does) keep the ids of those before them and get fresh ones.
    pub fn plan(&self) -> Vec<TrialPlan> {
        let mut out: Vec<TrialPlan> = Vec::new();
        for t in &self.trials {
            let (m0, rp1) = (trimmed(t.m0_kg * 1e3), trimmed(t.rp1_m * 1e3));
            let before = out
                .iter()
                .filter(|p| p.wing == t.wing && trimmed(p.m0_kg * 1e3) == m0 && trimmed(p.rp1_m * 1e3) == rp1)
                .count() as u32;
            for r in before + 1..=before + t.repeats {
                let trial_id = format!("{}_{m0}g_{rp1}mm_r{r}", t.wing);
                out.push(TrialPlan {
                    trial_id,
                    wing: t.wing.clone(),
                    m0_kg: t.m0_kg,
                    rp1_m: t.rp1_m,
                    repeat: r,
                    index: out.len(),
                });
            }
        }
        out
    }
}
