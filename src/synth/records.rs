//! A simulated trial as the trajectory method sees it, without rendering video: the track and
//! the onboard log sampled from a [`TrialRun`] with white noise ([`RecordNoise`]), turned into a
//! [`TrialRecord`] by the same code that reads real tracks and logs ([`trial_record`]). For
//! noise-free tests and coverage studies over many seeded campaigns, which video would make slow.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::trial::{Phase, TrialRun};
use crate::artifact::{Quality, TrackRow};
use crate::error::Result;
use crate::identify::trajectory::{Schedule, TrialRecord};
use crate::model::{Controls, Glider};
use crate::onboard::{LogSample, OnboardLog};

/// Sampling and noise of the simulated measurements.
#[derive(Debug, Clone, Copy)]
pub struct RecordNoise {
    /// Frame rate of the simulated track (Hz).
    pub fps: f64,
    /// Tracker noise in position (m).
    pub position_sigma_m: f64,
    /// Tracker noise in pitch (deg).
    pub pitch_sigma_deg: f64,
    /// Onboard log rate (Hz); 0 for no log.
    pub log_rate_hz: f64,
    /// Noise of the log's depth (m).
    pub log_depth_sigma_m: f64,
    /// Noise of the log's pitch (deg).
    pub log_pitch_sigma_deg: f64,
    /// Give the fit the simulation's exact controls instead of those read from the log's pump
    /// and actuator columns.
    pub exact_controls: bool,
}

impl RecordNoise {
    /// No noise at all, the exact controls.
    pub fn none(fps: f64) -> Self {
        RecordNoise {
            fps,
            position_sigma_m: 0.0,
            pitch_sigma_deg: 0.0,
            log_rate_hz: 10.0,
            log_depth_sigma_m: 0.0,
            log_pitch_sigma_deg: 0.0,
            exact_controls: true,
        }
    }
    /// The demo's tracker and log at `fps`: 1 mm in position and 0.05 deg in pitch per frame, a
    /// 10 Hz log with 3 mm in depth and 0.3 deg in pitch, the controls rebuilt from the log.
    pub fn tracker_like(fps: f64) -> Self {
        RecordNoise {
            fps,
            position_sigma_m: 0.001,
            pitch_sigma_deg: 0.05,
            log_rate_hz: 10.0,
            log_depth_sigma_m: 0.003,
            log_pitch_sigma_deg: 0.3,
            exact_controls: false,
        }
    }
}

/// The controls of a run as knots of a piecewise-linear schedule: the control of each step sits
/// at the step's midpoint, where the fit's integrator reads it.
pub(crate) fn exact_schedule(run: &TrialRun) -> Schedule {
    let c = &run.controls;
    let mut knots = vec![(run.t[0], c[0])];
    for i in 1..c.len() {
        let changes = c[i] != c[i - 1] || c.get(i + 1).is_some_and(|n| *n != c[i]);
        if changes {
            knots.push((run.t[i] - 0.5 * run.step_s, c[i]));
        }
    }
    knots.push((run.duration(), c[c.len() - 1]));
    Schedule::Knots(knots)
}

/// The trial `run` (descent controls `controls`) as the trajectory method's record, sampled and
/// perturbed by `noise`; `tank` = (length, depth) ends the glide at the floor and walls.
pub fn trial_record<R: Rng>(
    g: &Glider,
    id: &str,
    controls: Controls,
    run: &TrialRun,
    noise: &RecordNoise,
    tank: (f64, f64),
    rng: &mut R,
) -> Result<TrialRecord> {
    let (rows, log) = sampled(controls, run, noise, rng);
    let same = |t: f64| t;
    let with_log = (noise.log_rate_hz > 0.0).then_some((&log, &same as &dyn Fn(f64) -> f64));
    let mut rec = TrialRecord::from_track(id, controls, &rows, with_log, Some(tank), 0.5 * g.body.length_m)?;
    if noise.exact_controls {
        rec.schedule = exact_schedule(run);
    }
    Ok(rec)
}

/// The track and the onboard log (on the video's clock) of the trial `run` (descent controls
/// `controls`), sampled and perturbed by `noise`: what the tracker and the glider would record.
pub fn sampled<R: Rng>(
    controls: Controls,
    run: &TrialRun,
    noise: &RecordNoise,
    rng: &mut R,
) -> (Vec<TrackRow>, OnboardLog) {
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let frames = (run.duration() * noise.fps).floor() as usize;
    let mut rows = Vec::with_capacity(frames + 1);
    for k in 0..=frames {
        let t = k as f64 / noise.fps;
        let s = run.state_at(t);
        rows.push(TrackRow {
            frame: k,
            t_s: t,
            x_m: Some(s.x_m + noise.position_sigma_m * n()),
            z_m: Some(s.z_m + noise.position_sigma_m * n()),
            pitch_deg: Some(s.theta.to_degrees() + noise.pitch_sigma_deg * n()),
            quality: Quality::Ok,
            ..Default::default()
        });
    }
    let mut samples = Vec::new();
    if noise.log_rate_hz > 0.0 {
        let count = (run.duration() * noise.log_rate_hz).floor() as usize;
        for k in 0..=count {
            let t = k as f64 / noise.log_rate_hz;
            let s = run.state_at(t);
            let c = run.logged_controls_at(t);
            let pump = run.phase_at(t) == Phase::Turn && c.m0_kg != -controls.m0_kg;
            samples.push(LogSample {
                line: k + 2,
                t_s: t,
                depth_m: Some(s.z_m + noise.log_depth_sigma_m * n()),
                actuator_m: Some((c.rp1_m * 1e6).round() * 1e-6),
                pump: Some(f64::from(u8::from(pump))),
                pitch_deg: Some(s.theta.to_degrees() + noise.log_pitch_sigma_deg * n()),
            });
        }
    }
    (
        rows,
        OnboardLog {
            samples,
            warnings: vec![],
        },
    )
}
