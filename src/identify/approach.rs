//! The steady method made honest when glides are still settling: a steady segment in a tank
//! still carries some of the approach to the steady glide, which the steady solver does not. The
//! dynamics predict it ([`remaining_approach`]): simulate the trial from its release (fitted to
//! its own track) with its controls, average speed, glide angle and pitch over the segment's
//! window, and take the steady solution off. [`correct_for_approach`] removes that [`Approach`]
//! from the measurements ([`Corrected`]), with the coefficients identified so far (the correction
//! depends on them only weakly, so two rounds settle it).

use std::collections::HashMap;

use rayon::prelude::*;

use super::trajectory::{fit_release, integrate, Channel, Obs, TrialRecord};
use super::Measurement;
use crate::model::{solve_steady, Controls, Glider};

/// What the dynamics say is left of the approach in one segment: segment mean minus steady glide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Speed left of the approach (m/s).
    pub speed_m_s: f64,
    /// Glide angle left of it (deg).
    pub glide_angle_deg: f64,
    /// Pitch left of it (deg).
    pub pitch_deg: f64,
}

/// Samples per second of the simulated window (also the plan's still-water averages).
pub(crate) const RATE_HZ: f64 = 20.0;

/// The trial's release and pump end fitted to its record, in still water: the current moves the
/// glider over ground, not its approach to the steady glide.
fn still_release(g: &Glider, rec: &TrialRecord) -> Option<Vec<f64>> {
    let mut local = fit_release(g, rec).ok()?;
    local[4] = 0.0;
    local[5] = 0.0;
    Some(local)
}

/// The approach left in the window [t_from, t_to] (video time) of trial `rec` whose phase has
/// controls `c`, for glider `g` released as the trial's still-water nuisance parameters `local`
/// say (`still_release`). None when the phase has no steady glide or the simulation fails.
pub fn remaining_approach(
    g: &Glider,
    rec: &TrialRecord,
    local: &[f64],
    c: Controls,
    t_from: f64,
    t_to: f64,
) -> Option<Approach> {
    let steady = *solve_steady(g, c).preferred()?;
    let n = ((t_to - t_from) * RATE_HZ).ceil().max(1.0) as usize;
    let window = TrialRecord {
        obs: (0..=n)
            .map(|k| Obs {
                t_s: t_from + (t_to - t_from) * k as f64 / n as f64,
                channel: Channel::X,
                value: 0.0,
            })
            .collect(),
        ..rec.clone()
    };
    let (mut v, mut gam, mut th) = (0.0, 0.0, 0.0);
    integrate(g, &window, local, |_, s| {
        v += s.speed();
        gam += s.glide_angle();
        th += s.theta;
    })
    .ok()?;
    let m = (n + 1) as f64;
    Some(Approach {
        speed_m_s: v / m - steady.speed_m_s,
        glide_angle_deg: (gam / m - steady.glide_angle_rad).to_degrees(),
        pitch_deg: (th / m - steady.pitch_rad).to_degrees(),
    })
}

/// One steady measurement's window: (measurement id, trial record, the phase's controls, from, to).
pub struct Window<'a> {
    /// The measurement's identifier.
    pub id: String,
    /// The trial's record.
    pub record: &'a TrialRecord,
    /// The phase's controls.
    pub controls: Controls,
    /// Where the segment starts (s, video clock).
    pub t_from_s: f64,
    /// Where it ends (s, video clock).
    pub t_to_s: f64,
}

/// What [`correct_for_approach`] made of the measurements.
#[derive(Debug, Clone, Default)]
pub struct Corrected {
    /// The measurements, corrected where they could be.
    pub measurements: Vec<Measurement>,
    /// How many were corrected (the others had no window, or their fit or simulation failed).
    pub count: usize,
    /// The largest correction in speed (relative) and in glide angle (deg).
    pub worst_speed: f64,
    /// The largest correction in glide angle (deg).
    pub worst_glide_angle_deg: f64,
}

/// The measurements `raw` with the approach that glider `g` predicts in each one's window taken
/// off; measurements without a window (or whose fit or simulation fails) are left as they are.
pub fn correct_for_approach(g: &Glider, raw: &[Measurement], windows: &[Window]) -> Corrected {
    let (mut worst_v, mut worst_g, mut count) = (0.0f64, 0.0f64, 0);
    // One release fit per trial, in parallel: a trial's descent and ascent share it.
    let mut trials: Vec<&TrialRecord> = windows.iter().map(|w| w.record).collect();
    trials.sort_by(|a, b| a.id.cmp(&b.id));
    trials.dedup_by(|a, b| a.id == b.id);
    let releases: HashMap<&str, Option<Vec<f64>>> = trials
        .par_iter()
        .map(|r| (r.id.as_str(), still_release(g, r)))
        .collect();
    let out = raw
        .iter()
        .map(|m| {
            let mut m = m.clone();
            let Some(w) = windows.iter().find(|w| w.id == m.id) else {
                return m;
            };
            let Some(Some(local)) = releases.get(w.record.id.as_str()) else {
                return m;
            };
            let Some(a) = remaining_approach(g, w.record, local, w.controls, w.t_from_s, w.t_to_s) else {
                return m;
            };
            count += 1;
            m.speed_m_s -= a.speed_m_s;
            m.glide_angle_deg -= a.glide_angle_deg;
            if let Some((p, s)) = m.pitch {
                m.pitch = Some((p - a.pitch_deg, s));
            }
            worst_v = worst_v.max((a.speed_m_s / m.speed_m_s).abs());
            worst_g = worst_g.max(a.glide_angle_deg.abs());
            m
        })
        .collect();
    Corrected {
        measurements: out,
        count,
        worst_speed: worst_v,
        worst_glide_angle_deg: worst_g,
    }
}
