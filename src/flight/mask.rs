//! Which samples a flight fit uses: the [`MaskOptions`] (every threshold a user can override, with
//! defaults that hold from a tank to the deep sea) and, per sample, the [`Mask`] that leaves it out
//! or lets it in ([`masks`]). Depth limits are [`DepthLimit`]s: metres, a pressure, or a share of
//! each dive's depth.
//!
//! The steady model describes a glider flying straight at constant speed: not near the surface
//! (the dive starts from rest, the climb ends in the surface's waves), not at the bottom turn,
//! not while the buoyancy engine moves or the pitch points against the buoyancy (a turn), and not
//! where the pitch is too shallow for any steady glide (a stall).

use serde::{Deserialize, Serialize};

pub use crate::artifact::{DepthLimit, MaskOptions};

use crate::error::{Error, Result};
use crate::flight::log::{Dive, FlightLog, Sample};
use crate::units::{parse_quantity, Dim};

impl DepthLimit {
    /// Parses `10` or `10m` (metres), `10dbar` or `1bar` (a pressure), `10%` (of each dive's depth).
    pub fn parse(text: &str) -> Result<Self> {
        let t = text.trim();
        if let Some(p) = t.strip_suffix('%') {
            let v: f64 = p
                .trim()
                .parse()
                .map_err(|_| Error::input(format!("'{text}' is not a percentage")))?;
            return Ok(DepthLimit::Share(v / 100.0));
        }
        parse_quantity(t, Dim::Length)
            .map(DepthLimit::Depth)
            .or_else(|_| parse_quantity(t, Dim::Pressure).map(DepthLimit::Pressure))
            .map_err(|_| {
                Error::input(format!(
                    "'{text}': a depth limit is a depth (10, 10m), a pressure (10dbar) or a share of each \
                     dive's depth (10%)"
                ))
            })
    }

    /// Sample `s`'s depth (or pressure) and this limit's, in the limit's own quantity.
    fn against(&self, s: &Sample, d: &Dive) -> (f64, f64) {
        match *self {
            DepthLimit::Depth(m) => (s.depth_m, m),
            DepthLimit::Pressure(p) => (s.pressure_pa, p),
            DepthLimit::Share(f) => (s.depth_m, f * d.max_depth_m),
        }
    }

    /// Whether sample `s` of dive `d` is shallower than this limit (one at the limit is not).
    fn shallower(&self, s: &Sample, d: &Dive) -> bool {
        let (v, limit) = self.against(s, d);
        v < limit
    }

    /// Whether sample `s` of dive `d` is deeper than this limit (one at the limit is not).
    fn deeper(&self, s: &Sample, d: &Dive) -> bool {
        let (v, limit) = self.against(s, d);
        v > limit
    }

    /// Whether sample `s` is within this distance of dive `d`'s deepest point.
    fn near_bottom(&self, s: &Sample, d: &Dive, bottom_pa: f64) -> bool {
        match *self {
            DepthLimit::Depth(m) => s.depth_m > d.max_depth_m - m,
            DepthLimit::Pressure(p) => s.pressure_pa > bottom_pa - p,
            DepthLimit::Share(f) => s.depth_m > (1.0 - f) * d.max_depth_m,
        }
    }
}

/// By default the top and bottom tenth of each dive are left out (gliderflight's example leaves
/// out the top quarter and the bottom sixth of its 41 m dives; the Seaglider REFERENCE check the
/// top and bottom 2 % of 1000 m dives).
pub const DEFAULT_SURFACE_SHARE: f64 = 0.1;
/// See [`DEFAULT_SURFACE_SHARE`].
pub const DEFAULT_BOTTOM_SHARE: f64 = 0.1;
/// Below 5 degrees of pitch no glider of these polars glides steadily.
pub const DEFAULT_MIN_PITCH_DEG: f64 = 5.0;
/// The buoyancy engine is moving where its volume (or the logged buoyancy) changes by more than this
/// share of its range per second: a Slocum pumps its 460 cm^3 in about 30 s (7 % per second); its
/// logged volume drifts by a hundredth of that.
pub const ENGINE_MOVING_SHARE_PER_S: f64 = 0.005;

impl Default for MaskOptions {
    fn default() -> Self {
        MaskOptions {
            min_depth: DepthLimit::Share(DEFAULT_SURFACE_SHARE),
            max_depth: None,
            above_bottom: DepthLimit::Share(DEFAULT_BOTTOM_SHARE),
            min_pitch_rad: DEFAULT_MIN_PITCH_DEG.to_radians(),
            turns: true,
        }
    }
}

/// Why a sample is left out, or that it is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mask {
    /// Used by the fit.
    Used,
    /// Shallower than the surface limit.
    Surface,
    /// Near the dive's deepest point.
    Bottom,
    /// Deeper than the maximum depth.
    Deep,
    /// The buoyancy engine moving, or the pitch against the buoyancy.
    Turn,
    /// Too shallow a pitch for a steady glide.
    Stall,
    /// No pitch, or no measured depth rate.
    Unmeasured,
    /// Part of a dive left out of the fit.
    LeftOut,
}

impl Mask {
    /// The mask as its table word (`used`, `surface`, ...).
    pub fn word(self) -> &'static str {
        match self {
            Mask::Used => "used",
            Mask::Surface => "surface",
            Mask::Bottom => "bottom",
            Mask::Deep => "deep",
            Mask::Turn => "turn",
            Mask::Stall => "stall",
            Mask::Unmeasured => "unmeasured",
            Mask::LeftOut => "left_out",
        }
    }
}

/// The mask of every sample of every dive (in the log's dive order); `buoyancy(dive, sample)` is
/// the starting model's net buoyancy, `flies(dive, sample)` whether it has a steady glide there.
pub fn masks(
    log: &FlightLog,
    o: &MaskOptions,
    buoyancy: impl Fn(usize, &Sample) -> f64,
    flies: impl Fn(usize, &Sample) -> bool,
) -> Vec<Vec<Mask>> {
    log.dives
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let samples = log.samples(d);
            let moving = engine_moving(samples, |s| buoyancy(k, s));
            let bottom_pa = samples.iter().map(|s| s.pressure_pa).fold(f64::NEG_INFINITY, f64::max);
            samples
                .iter()
                .zip(moving)
                .map(|(s, moving)| {
                    if !(s.depth_rate_up_m_s.is_finite() && s.pitch_rad.is_finite()) {
                        Mask::Unmeasured
                    } else if o.min_depth.shallower(s, d) || !s.depth_m.is_finite() {
                        Mask::Surface
                    } else if o.above_bottom.near_bottom(s, d, bottom_pa) {
                        Mask::Bottom
                    } else if o.max_depth.is_some_and(|m| m.deeper(s, d)) {
                        Mask::Deep
                    } else if o.turns && (moving || buoyancy(k, s) * s.pitch_rad < 0.0) {
                        Mask::Turn
                    } else if s.pitch_rad.abs() < o.min_pitch_rad || (o.min_pitch_rad > 0.0 && !flies(k, s)) {
                        Mask::Stall
                    } else {
                        Mask::Used
                    }
                })
                .collect()
        })
        .collect()
}

/// Whether the buoyancy engine moves at each sample: its pumped volume (or, without one, the net
/// buoyancy) changing faster than [`ENGINE_MOVING_SHARE_PER_S`] of its range per second.
fn engine_moving(samples: &[Sample], buoyancy: impl Fn(&Sample) -> f64) -> Vec<bool> {
    let pumped = samples.iter().any(|s| s.pumped_m3 != 0.0);
    let value: Vec<f64> = samples
        .iter()
        .map(|s| if pumped { s.pumped_m3 } else { buoyancy(s) })
        .collect();
    let (lo, hi) = value
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let range = hi - lo;
    let n = samples.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = samples[b].t_s - samples[a].t_s;
            range > 0.0 && dt > 0.0 && (value[b] - value[a]).abs() / dt > ENGINE_MOVING_SHARE_PER_S * range
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_limits_read_their_units() {
        assert_eq!(DepthLimit::parse("10").unwrap(), DepthLimit::Depth(10.0));
        assert_eq!(DepthLimit::parse("35m").unwrap(), DepthLimit::Depth(35.0));
        assert_eq!(DepthLimit::parse("10dbar").unwrap(), DepthLimit::Pressure(1e5));
        assert_eq!(DepthLimit::parse("10%").unwrap(), DepthLimit::Share(0.1));
        assert!(DepthLimit::parse("ten").is_err());
    }
}
