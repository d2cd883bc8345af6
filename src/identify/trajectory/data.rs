//! What the trajectory method fits, per trial: a [`TrialRecord`] holds the measurements ([`Obs`],
//! one value of one [`Channel`] at one video time) and the controls through time ([`Schedule`]),
//! built from a track and an aligned onboard log by [`TrialRecord::from_track`] (for a campaign's
//! trial, [`record_of`]), or read for a whole wing set from a batch output folder by
//! [`load_trials`].

use serde::Serialize;

use crate::artifact::{
    read_track, Alignment, OutputDir, Quality, SegmentResult, SkippedTrial, Status, TrackRow, TrialStatus,
};
use crate::campaign::{Campaign, TrialEntry};
use crate::error::{Error, Result};
use crate::files;
use crate::model::{Controls, GliderFile};
use crate::onboard::{read_log, LogSample, OnboardLog};

/// What a measurement measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Horizontal position from video (m).
    X,
    /// Depth from video (m).
    Z,
    /// Pitch from video (rad).
    Pitch,
    /// Depth from the onboard pressure sensor (m).
    LogDepth,
    /// Pitch from the onboard attitude sensor (rad).
    LogPitch,
}

impl Channel {
    pub(crate) const ALL: [Channel; 5] = [
        Channel::X,
        Channel::Z,
        Channel::Pitch,
        Channel::LogDepth,
        Channel::LogPitch,
    ];
    /// The channel's index among the channels (their order in reports).
    pub fn index(self) -> usize {
        self as usize
    }
    /// The channel's name in reports (`x`, `z`, `pitch`, `log_depth`, `log_pitch`).
    pub fn name(self) -> &'static str {
        ["x", "z", "pitch", "log depth", "log pitch"][self.index()]
    }
    /// Unit of the channel as people read it, and the factor from SI to it.
    pub(crate) fn display_unit(self) -> (&'static str, f64) {
        match self {
            Channel::Pitch | Channel::LogPitch => ("deg", 180.0 / std::f64::consts::PI),
            _ => ("mm", 1e3),
        }
    }
    /// A first guess of the measurement noise (SI), replaced by the residuals' own scatter.
    pub(crate) fn sigma_guess(self) -> f64 {
        match self {
            Channel::Pitch | Channel::LogPitch => 0.5f64.to_radians(),
            _ => 0.005,
        }
    }
}

/// One measured value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Obs {
    /// Video time (s).
    pub t_s: f64,
    /// What the measurement is of.
    pub channel: Channel,
    /// The measured value (SI: m or rad).
    pub value: f64,
}

/// The controls through a trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Schedule {
    /// Piecewise linear between knots (video time, controls), constant outside them.
    Knots(Vec<(f64, Controls)>),
    /// From an onboard log: r_p1 piecewise linear between the logged positions (and the ramps'
    /// corners); m0 the descent's until the pump starts, then linear to -m0 at the pump's end,
    /// which the fit estimates (the log brackets it between two samples) starting from
    /// `pump_end_s`.
    Logged {
        /// The movable-mass position through time: (time s, r_p1 m) corners.
        rp1: Vec<(f64, f64)>,
        /// The descent's net buoyancy (kg).
        m0_kg: f64,
        /// When the pump starts (s, video clock).
        pump_start_s: f64,
        /// When the log says the pump ends (s), the fit's start for it.
        pump_end_s: f64,
    },
    /// The descent's controls, then the ascent's from a turn time that the fit estimates (a log
    /// without pump or actuator columns).
    Step {
        /// The descent's controls.
        descent: Controls,
        /// The ascent's controls.
        ascent: Controls,
    },
}

/// Linear interpolation in (t, y) knots, constant outside them. `hint` is where the last
/// search ended: an integration stepping forward in time finds its knots there or one further on
/// rather than by a binary search (which cost an eighth of a trajectory fit over a 10 Hz log's
/// knots), the same knots either way.
fn interpolate<T: Copy>(k: &[(f64, T)], t: f64, hint: &mut usize, lerp: impl Fn(T, T, f64) -> T) -> T {
    // The partition point i: knots before it at or before t, those from it after t.
    let is_partition = |i: usize| i <= k.len() && (i == 0 || k[i - 1].0 <= t) && (i == k.len() || k[i].0 > t);
    let i = [*hint, *hint + 1]
        .into_iter()
        .find(|&i| is_partition(i))
        .unwrap_or_else(|| k.partition_point(|(tk, _)| *tk <= t));
    *hint = i;
    if i == 0 {
        return k[0].1;
    }
    if i == k.len() {
        return k[k.len() - 1].1;
    }
    let ((t0, a), (t1, b)) = (k[i - 1], k[i]);
    lerp(a, b, if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 })
}

impl Schedule {
    /// The controls at time `t`; `extra` is the fitted turn time of a [`Schedule::Step`] or the
    /// fitted pump end of a [`Schedule::Logged`].
    pub fn at(&self, t: f64, extra: f64) -> Controls {
        self.at_from(t, extra, &mut 0)
    }
    /// [`Schedule::at`] for a caller stepping forward in time: `hint` (0 at first) keeps where
    /// the last call found its knots.
    pub(crate) fn at_from(&self, t: f64, extra: f64, hint: &mut usize) -> Controls {
        match self {
            Schedule::Step { descent, ascent } => {
                if t < extra {
                    *descent
                } else {
                    *ascent
                }
            }
            Schedule::Knots(k) => interpolate(k, t, hint, |a, b, f| Controls {
                m0_kg: a.m0_kg + f * (b.m0_kg - a.m0_kg),
                rp1_m: a.rp1_m + f * (b.rp1_m - a.rp1_m),
            }),
            Schedule::Logged {
                rp1,
                m0_kg,
                pump_start_s,
                ..
            } => {
                let m0 = if t <= *pump_start_s {
                    *m0_kg
                } else if t >= extra {
                    -*m0_kg
                } else {
                    m0_kg - 2.0 * m0_kg * (t - pump_start_s) / (extra - pump_start_s).max(1e-6)
                };
                Controls {
                    m0_kg: m0,
                    rp1_m: interpolate(rp1, t, hint, |a, b, f| a + f * (b - a)),
                }
            }
        }
    }
    /// The first guess of the fitted time (turn or pump end), if the schedule has one.
    pub(crate) fn extra_guess(&self, turn_guess_s: f64) -> Option<f64> {
        match self {
            Schedule::Step { .. } => Some(turn_guess_s),
            Schedule::Logged { pump_end_s, .. } => Some(*pump_end_s),
            Schedule::Knots(_) => None,
        }
    }
    /// Whether the controls are a step at a fitted turn time.
    pub fn is_step(&self) -> bool {
        matches!(self, Schedule::Step { .. })
    }

    /// The controls from the log's pump and actuator columns (log times mapped to video time by
    /// `to_video`): see [`Schedule::Logged`]. None when the log lacks either column or the pump
    /// never runs.
    pub(crate) fn from_log(log: &OnboardLog, m0_kg: f64, to_video: impl Fn(f64) -> f64) -> Option<Schedule> {
        let act: Vec<(f64, f64)> = log
            .samples
            .iter()
            .filter_map(|s| Some((to_video(s.t_s), s.actuator_m?)))
            .filter(|(_, a)| a.is_finite())
            .collect();
        let pump: Vec<(f64, bool)> = log
            .samples
            .iter()
            .filter_map(|s| Some((to_video(s.t_s), s.pump?)))
            .filter(|(_, p)| p.is_finite())
            .map(|(t, p)| (t, p > 0.5))
            .collect();
        if act.len() < 2 || pump.len() < 2 {
            return None;
        }
        let mut act = act;
        let corners = ramp_corners(&act);
        act.extend(corners.iter().copied());
        act.sort_by(|a, b| a.0.total_cmp(&b.0));
        // The first run of the pump: from midway between the last off and first on sample to
        // midway between the last on and the first off sample; its start is the actuator's,
        // where the mass starts moving within that bracket (the turn starts both).
        let on = pump.iter().position(|p| p.1)?;
        let mut start = if on == 0 {
            pump[0].0
        } else {
            0.5 * (pump[on - 1].0 + pump[on].0)
        };
        if on > 0 {
            if let Some(c) = corners.iter().find(|c| c.0 > pump[on - 1].0 && c.0 <= pump[on].0) {
                start = c.0;
            }
        }
        let off = pump[on..].iter().position(|p| !p.1).map(|k| k + on);
        let end = match off {
            Some(k) => 0.5 * (pump[k - 1].0 + pump[k].0),
            None => pump[pump.len() - 1].0,
        };
        Some(Schedule::Logged {
            rp1: act,
            m0_kg,
            pump_start_s: start,
            pump_end_s: end,
        })
    }
}

/// Where a logged actuator ramp leaves and meets its plateaus, between samples: a plateau's value
/// met by the line through the ramp's neighbouring full interval. Logging at 10 Hz would
/// otherwise round every corner by up to a tenth of a second.
fn ramp_corners(act: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let moving = |i: usize| (act[i + 1].1 - act[i].1).abs() > 1e-9;
    let slope = |i: usize| (act[i + 1].1 - act[i].1) / (act[i + 1].0 - act[i].0).max(1e-12);
    let mut out = Vec::new();
    for i in 1..act.len().saturating_sub(2) {
        // A ramp starts inside interval i: still before it, moving in it and after it.
        if !moving(i - 1) && moving(i) && moving(i + 1) {
            let s = slope(i + 1);
            let t = act[i + 1].0 - (act[i + 1].1 - act[i].1) / s;
            if t > act[i].0 && t < act[i + 1].0 {
                out.push((t, act[i].1));
            }
        }
        // A ramp ends inside interval i: moving before it and in it, still after it.
        if moving(i - 1) && moving(i) && !moving(i + 1) {
            let s = slope(i - 1);
            let t = act[i].0 + (act[i + 1].1 - act[i].1) / s;
            if t > act[i].0 && t < act[i + 1].0 {
                out.push((t, act[i + 1].1));
            }
        }
    }
    out
}

/// Everything the fit needs of one trial.
#[derive(Debug, Clone, Serialize)]
pub struct TrialRecord {
    /// The trial's identifier.
    pub id: String,
    /// The descent's controls (trials.csv).
    pub controls: Controls,
    /// The controls through time.
    pub schedule: Schedule,
    /// Measurements in time order.
    pub obs: Vec<Obs>,
    /// First guesses of the release: time (s), x, z (m), pitch (rad).
    pub release_guess: [f64; 4],
    /// First guess of the turn time (s), for a [`Schedule::Step`].
    pub turn_guess_s: f64,
    /// Things the fit should be told (a missing log column, no held part before release).
    pub warnings: Vec<String>,
}

/// Frames closer than this to the start depth on the way up end the trial (m).
const SURFACE_MARGIN_M: f64 = 0.02;
/// Movement from the held position that marks the release (m).
const RELEASE_MOVE_M: f64 = 0.004;

/// Where the measured glide ends: at the first frame after the deepest one that is back at the
/// release depth (the surface), or, with a tank, at its floor or walls.
fn end_of_glide(rows: &[&TrackRow], z_start: f64, tank: Option<(f64, f64)>, half_length: f64) -> usize {
    let deepest = (0..rows.len())
        .max_by(|&a, &b| rows[a].z_m.unwrap_or(0.0).total_cmp(&rows[b].z_m.unwrap_or(0.0)))
        .unwrap_or(0);
    for (i, r) in rows.iter().enumerate() {
        let (x, z) = (r.x_m.unwrap_or(f64::NAN), r.z_m.unwrap_or(f64::NAN));
        if let Some((length, depth)) = tank {
            if z >= depth - 0.05 || x >= length - half_length || x <= half_length {
                return i;
            }
        }
        if i > deepest && z <= z_start + SURFACE_MARGIN_M {
            return i;
        }
    }
    rows.len()
}

/// Fewer frames of quality ok than this (or than half the frames) are too few to fit a trajectory.
const MIN_OK_FRAMES: usize = 30;
/// The release is guessed this long (s) before the glider is first seen to move.
const RELEASE_LEAD_S: f64 = 0.25;
/// Fewer held frames than this: the video starts after the release, which is then extrapolated.
const MIN_HELD_FRAMES: usize = 3;
/// The turn is guessed this long (s) before the deepest tracked point.
const TURN_LEAD_S: f64 = 1.0;
/// Frames whose centre is nearer the surface than this fraction of the body length are no
/// measurement: the hull can reach the surface there (half the length times sin 30 deg, the
/// steepest pitch a glide holds), and the glider's mirror image in the underside of the surface
/// then touches its silhouette and pulls the tracked position and pitch. Measured on a held-out
/// campaign against the truth (docs/validation.md): 2.5 mm and 0.17 deg while held at 0.04 m, 0.9
/// mm at 0.09 m, under 0.15 mm from 0.17 m down; kept, those frames moved cl0 by 0.0019 (7
/// standard errors), because every trial starts there. The log's pressure and pitch do not see
/// the reflection and are kept.
const NEAR_SURFACE_LENGTHS: f64 = 0.25;

/// The held glider at the start of a track's ok frames `ok`: its median position and pitch
/// (x m, z m, pitch rad) over the frames before it first moves [`RELEASE_MOVE_M`], and the index of
/// the first frame that has moved.
fn held_release(ok: &[&TrackRow]) -> ([f64; 3], usize) {
    let first = ok[0];
    let (x_first, z_first) = (first.x_m.unwrap_or(0.0), first.z_m.unwrap_or(0.0));
    let moved = ok
        .iter()
        .position(|r| (r.x_m.unwrap_or(0.0) - x_first).hypot(r.z_m.unwrap_or(0.0) - z_first) > RELEASE_MOVE_M)
        .unwrap_or(0);
    let held = &ok[..moved.max(1)];
    let med = |f: &dyn Fn(&TrackRow) -> Option<f64>| {
        let mut v: Vec<f64> = held.iter().filter_map(|r| f(r)).filter(|x| x.is_finite()).collect();
        crate::stats::upper_median(&mut v, f64::total_cmp)
    };
    let x0 = med(&|r| r.x_m).unwrap_or(x_first);
    let z0 = med(&|r| r.z_m).unwrap_or(z_first);
    let theta0 = med(&|r| r.pitch_deg).map(f64::to_radians).unwrap_or(0.0);
    ([x0, z0, theta0], moved)
}

/// The video's measurements of the frames `ok`: x, z and, where tracked, pitch.
fn video_obs(ok: &[&TrackRow]) -> Vec<Obs> {
    let mut obs = Vec::with_capacity(3 * ok.len());
    for r in ok {
        obs.push(Obs {
            t_s: r.t_s,
            channel: Channel::X,
            value: r.x_m.unwrap_or(0.0),
        });
        obs.push(Obs {
            t_s: r.t_s,
            channel: Channel::Z,
            value: r.z_m.unwrap_or(0.0),
        });
        if let Some(p) = r.pitch_deg.filter(|p| p.is_finite()) {
            obs.push(Obs {
                t_s: r.t_s,
                channel: Channel::Pitch,
                value: p.to_radians(),
            });
        }
    }
    obs
}

/// The log's depth and pitch between `t_first` and `t_last` (video clock, through `to_video`).
fn log_obs(log: &OnboardLog, to_video: &dyn Fn(f64) -> f64, t_first: f64, t_last: f64) -> Vec<Obs> {
    let mut obs = Vec::new();
    for s in &log.samples {
        let t = to_video(s.t_s);
        if t < t_first || t > t_last {
            continue;
        }
        if let Some(d) = s.depth_m.filter(|d| d.is_finite()) {
            obs.push(Obs {
                t_s: t,
                channel: Channel::LogDepth,
                value: d,
            });
        }
        if let Some(p) = s.pitch_deg.filter(|p| p.is_finite()) {
            obs.push(Obs {
                t_s: t,
                channel: Channel::LogPitch,
                value: p.to_radians(),
            });
        }
    }
    obs
}

impl TrialRecord {
    /// A trial from its track, its descent controls, and (optionally) its log with the log-to-video
    /// clock map. Only frames of quality ok count, from the first to where the glide ends.
    pub fn from_track(
        id: &str,
        controls: Controls,
        rows: &[TrackRow],
        log: Option<(&OnboardLog, &dyn Fn(f64) -> f64)>,
        tank: Option<(f64, f64)>,
        half_length_m: f64,
    ) -> Result<TrialRecord> {
        let ok: Vec<&TrackRow> = rows
            .iter()
            .filter(|r| r.quality == Quality::Ok && r.x_m.is_some() && r.z_m.is_some())
            .collect();
        if ok.len() < MIN_OK_FRAMES || ok.len() * 2 < rows.len() {
            return Err(Error::input(format!(
                "{} of {} frames are tracked with quality ok: too few to fit a trajectory",
                ok.len(),
                rows.len()
            ))
            .in_trial(id));
        }
        let mut warnings = Vec::new();
        let ([x0, z0, theta0], moved) = held_release(&ok);
        if moved < MIN_HELD_FRAMES {
            warnings.push(
                "the video starts after the release (fewer than 3 frames of the glider held still): the \
                 release is extrapolated"
                    .into(),
            );
        }
        let t0 = ok[moved].t_s - RELEASE_LEAD_S;
        let end = end_of_glide(&ok, z0, tank, half_length_m);
        let ok = &ok[..end];
        let below = 2.0 * NEAR_SURFACE_LENGTHS * half_length_m;
        let measured: Vec<&TrackRow> = ok
            .iter()
            .copied()
            .filter(|r| r.z_m.is_some_and(|z| z >= below))
            .collect();
        if measured.len() < MIN_OK_FRAMES {
            return Err(Error::input(format!(
                "{} frames of quality ok are deeper than {below:.3} m (a quarter of the body length; nearer the \
                 surface the glider's reflection pulls the track): too few to fit a trajectory",
                measured.len()
            ))
            .in_trial(id));
        }
        let mut obs = video_obs(&measured);
        let (t_first, t_last) = (ok[0].t_s, ok[ok.len() - 1].t_s);
        let deepest = ok
            .iter()
            .max_by(|a, b| a.z_m.unwrap_or(0.0).total_cmp(&b.z_m.unwrap_or(0.0)))
            .map(|r| r.t_s)
            .unwrap_or(t_last);
        let ascent = Controls {
            m0_kg: -controls.m0_kg,
            rp1_m: -controls.rp1_m,
        };
        let mut schedule = Schedule::Step {
            descent: controls,
            ascent,
        };
        match log {
            Some((log, to_video)) => {
                obs.extend(log_obs(log, to_video, t_first, t_last));
                match Schedule::from_log(log, controls.m0_kg, to_video) {
                    Some(s) => schedule = s,
                    None => warnings.push(
                        "the log has no pump and actuator columns (or the pump never runs): the \
                         controls change as a step at a fitted turn time"
                            .into(),
                    ),
                }
            }
            None => warnings.push("no onboard log: the controls change as a step at a fitted turn time".into()),
        }
        obs.sort_by(|a, b| a.t_s.total_cmp(&b.t_s).then(a.channel.cmp(&b.channel)));
        Ok(TrialRecord {
            id: id.to_string(),
            controls,
            schedule,
            obs,
            release_guess: [t0, x0, z0, theta0],
            turn_guess_s: deepest - TURN_LEAD_S,
            warnings,
        })
    }
}

/// One trial's record from its track and, where the batch aligned one, its log (the
/// alignment's clock map and depth bias applied here).
pub fn record_of(
    c: &Campaign,
    t: &TrialEntry,
    rows: &[TrackRow],
    log: Option<(&OnboardLog, &Alignment)>,
    half_length_m: f64,
) -> Result<TrialRecord> {
    let controls = Controls {
        m0_kg: t.m0_kg,
        rp1_m: t.rp1_m,
    };
    let tank = c.file.tank.map(|k| (k.length_m, k.depth_m));
    match log {
        Some((l, al)) => {
            let to_video = |tl: f64| al.to_video(tl);
            let shifted = OnboardLog {
                samples: l
                    .samples
                    .iter()
                    .map(|s| LogSample {
                        depth_m: s.depth_m.map(|d| d - al.depth_bias_m),
                        ..*s
                    })
                    .collect(),
                warnings: vec![],
            };
            TrialRecord::from_track(
                &t.trial_id,
                controls,
                rows,
                Some((&shifted, &to_video)),
                tank,
                half_length_m,
            )
        }
        None => TrialRecord::from_track(&t.trial_id, controls, rows, None, tank, half_length_m),
    }
}

/// Why a trial that failed in the batch has no record.
pub(crate) fn failed_in_batch(s: &TrialStatus) -> SkippedTrial {
    SkippedTrial {
        trial_id: s.trial_id.clone(),
        reason: format!("failed in the batch: {}", s.error.clone().unwrap_or_default()),
    }
}

/// One trial's record, read from the batch output folder `out` (track.csv, segment.json's log
/// alignment) and the campaign's log, read with `rho_g` (water density times gravity).
fn load_trial(c: &Campaign, out: &OutputDir, t: &TrialEntry, rho_g: f64, half_length_m: f64) -> Result<TrialRecord> {
    let rows = read_track(&out.track(&t.trial_id))?;
    let seg_path = out.segment(&t.trial_id);
    let alignment = if seg_path.exists() {
        files::read_json::<SegmentResult>(&seg_path)?.alignment
    } else {
        None
    };
    let log = match (&t.log, alignment) {
        (Some(p), Some(al)) => Some((read_log(p, &c.log_mapping(), rho_g)?, al)),
        _ => None,
    };
    record_of(c, t, &rows, log.as_ref().map(|(l, al)| (l, al)), half_length_m)
}

/// Every trial of wing set `wing` that the batch in `out` tracked, as records; the trials that
/// failed in the batch or cannot be read come back with the reason, to be reported.
pub fn load_trials(
    c: &Campaign,
    out: &OutputDir,
    wing: &str,
    half_length_m: f64,
) -> Result<(Vec<TrialRecord>, Vec<SkippedTrial>)> {
    let status_path = out.status();
    let status: Vec<TrialStatus> = if status_path.exists() {
        files::read_json(&status_path)?
    } else {
        vec![]
    };
    let rho_g = GliderFile::load(&c.glider_path())?.environment.rho_g();
    let mut records = Vec::new();
    let mut skipped = Vec::new();
    for t in c.trials.iter().filter(|t| t.wing == wing) {
        if let Some(s) = status
            .iter()
            .find(|s| s.trial_id == t.trial_id && s.status == Status::Failed)
        {
            skipped.push(failed_in_batch(s));
            continue;
        }
        if !out.track(&t.trial_id).exists() {
            skipped.push(SkippedTrial {
                trial_id: t.trial_id.clone(),
                reason: format!(
                    "no track {} (run `glidelab batch` first)",
                    out.track(&t.trial_id).display()
                ),
            });
            continue;
        }
        match load_trial(c, out, t, rho_g, half_length_m) {
            Ok(r) => records.push(r),
            Err(e) => skipped.push(SkippedTrial {
                trial_id: t.trial_id.clone(),
                reason: e.chain(),
            }),
        }
    }
    Ok((records, skipped))
}

/// A trial of measurements `obs` with step controls at a fixed setting, for the trajectory
/// modules' unit tests.
#[cfg(test)]
pub(super) fn test_record(obs: Vec<Obs>) -> TrialRecord {
    let controls = Controls {
        m0_kg: 0.02,
        rp1_m: 0.005,
    };
    TrialRecord {
        id: "t".into(),
        controls,
        schedule: Schedule::Step {
            descent: controls,
            ascent: controls,
        },
        obs,
        release_guess: [0.0; 4],
        turn_guess_s: 1.0,
        warnings: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hinted_search_finds_the_binary_searchs_knots() {
        // Knots at uneven times, one repeated (a step), and times before, between, on and after
        // them, forward in small and large steps and back again.
        let knots: Vec<(f64, f64)> = [0.0, 0.1, 0.25, 0.25, 0.4, 1.0, 1.05, 2.0]
            .iter()
            .enumerate()
            .map(|(k, t)| (*t, (k as f64).powi(2)))
            .collect();
        let lerp = |a: f64, b: f64, f: f64| a + f * (b - a);
        let mut times: Vec<f64> = (-5..250).map(|k| 0.01 * k as f64).collect();
        times.extend([0.25, 1.0, 0.05, 1.9, 0.0, 3.0, 0.3]);
        let mut hint = 0;
        for t in times {
            let i = knots.partition_point(|(tk, _)| *tk <= t);
            let expected = if i == 0 {
                knots[0].1
            } else if i == knots.len() {
                knots[i - 1].1
            } else {
                let ((t0, a), (t1, b)) = (knots[i - 1], knots[i]);
                lerp(a, b, (t - t0) / (t1 - t0))
            };
            assert_eq!(interpolate(&knots, t, &mut hint, lerp), expected, "t = {t}");
            assert_eq!(hint, i, "t = {t}");
        }
    }
}
