//! The measurement chain's systematic errors, fitted with the coefficients: the video's plane
//! scale and roll (the calibrated plane's size and its "down" against gravity), and the tracked
//! pitch's offset from the body axis. Principal type: [`Chain`], and what the video shows of a
//! state through it about a trial's centre ([`TrialChain::observe`]).
//!
//! Every trial shares them (one camera, one calibration, one tracker), so a delete-one-trial
//! jackknife cannot see them when they are held: a roll of 0.05 deg moves the filter-error
//! method's cl0 by 33 of its standard errors on the demo's small wing set (docs/validation.md).
//! Each is fitted only against an independent reference that the records carry: the scale and
//! the roll against the log's pressure depth (gravity's direction and a length), the pitch
//! offset against the log's pitch (the attitude sensor, calibrated to the body axis). Without
//! the reference they stay at zero and the report says so ([`available`]).

use super::data::{Channel, TrialRecord};
use crate::model::dynamics::State;

/// The indices into [`PARAMETER_NAMES`](super::PARAMETER_NAMES) of the chain's parameters: the plane's scale error (a
/// fraction: the video's lengths are 1 + scale times the true ones), its roll (rad: the video's
/// axes turned by it, so the video's pitch too) and the tracked pitch's offset (rad).
pub const CHAIN_PARAMETERS: std::ops::Range<usize> = 9..12;
const SCALE: usize = 9;
const ROLL: usize = 10;
const PITCH_OFFSET: usize = 11;

/// The chain's systematic errors (zero: the video measures the truth).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Chain {
    /// The video's lengths over the true ones, minus one.
    pub scale: f64,
    /// The video's axes turned against the tank's (rad, positive where the video's pitch reads high).
    pub roll_rad: f64,
    /// The tracked pitch's offset from the body axis (rad).
    pub pitch_offset_rad: f64,
}

impl Chain {
    /// The chain of the fitted parameters `fit` at values `shared` (zero for those not fitted).
    pub fn of(fit: &[usize], shared: &[f64]) -> Chain {
        Chain::default().with(fit, shared)
    }

    /// This chain with those of the parameters `fit` that are the chain's set to `shared`.
    pub fn with(self, fit: &[usize], shared: &[f64]) -> Chain {
        let mut c = self;
        for (&i, &v) in fit.iter().zip(shared) {
            match i {
                SCALE => c.scale = v,
                ROLL => c.roll_rad = v,
                PITCH_OFFSET => c.pitch_offset_rad = v,
                _ => {}
            }
        }
        c
    }

    /// The chain as trial `rec` sees it: turned and scaled about the trial's mean video position
    /// at the log's depth samples (the nearest frame to each). The batch's clock alignment made
    /// the log's depth agree with the video's on average over those samples, so a chain about
    /// that point leaves the log and the video agreeing there too, and only what varies through
    /// the trial is the chain's. (About another point, a scale of 0.3 % came back as 0.35 %.)
    pub(crate) fn for_trial(self, rec: &TrialRecord) -> TrialChain {
        TrialChain {
            chain: self,
            centre: centre(rec),
            sin_cos: self.roll_rad.sin_cos(),
        }
    }
}

/// The mean video position (X, depth) at the log's depth samples, each taken at the frame nearest
/// it (the frames' mean where the trial has no log depth).
fn centre(rec: &TrialRecord) -> (f64, f64) {
    let frames: Vec<(f64, f64, f64)> = rec
        .obs
        .iter()
        .zip(rec.obs.iter().skip(1))
        .filter(|(a, b)| a.channel == Channel::X && b.channel == Channel::Z && a.t_s == b.t_s)
        .map(|(a, b)| (a.t_s, a.value, b.value))
        .collect();
    let mean = |points: &mut dyn Iterator<Item = (f64, f64)>| {
        let (n, sx, sz) = points.fold((0usize, 0.0, 0.0), |(n, sx, sz), (x, z)| (n + 1, sx + x, sz + z));
        (n > 0).then(|| (sx / n as f64, sz / n as f64))
    };
    let nearest = |t: f64| {
        let k = frames.partition_point(|f| f.0 < t);
        [k.checked_sub(1), (k < frames.len()).then_some(k)]
            .into_iter()
            .flatten()
            .min_by(|&a, &b| (frames[a].0 - t).abs().total_cmp(&(frames[b].0 - t).abs()))
            .map(|i| (frames[i].1, frames[i].2))
    };
    let at_log = mean(
        &mut rec
            .obs
            .iter()
            .filter(|o| o.channel == Channel::LogDepth)
            .filter_map(|o| nearest(o.t_s)),
    );
    at_log
        .or_else(|| mean(&mut frames.iter().map(|f| (f.1, f.2))))
        .unwrap_or((0.0, 0.0))
}

/// A [`Chain`] about one trial's centre.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TrialChain {
    chain: Chain,
    centre: (f64, f64),
    sin_cos: (f64, f64),
}

impl TrialChain {
    /// What channel `c` shows of state `s`.
    pub(crate) fn observe(&self, s: &State, c: Channel) -> f64 {
        let (sin, cos) = self.sin_cos;
        let (dx, dz) = (s.x_m - self.centre.0, s.z_m - self.centre.1);
        let k = 1.0 + self.chain.scale;
        match c {
            Channel::X => self.centre.0 + k * (dx * cos + dz * sin),
            Channel::Z => self.centre.1 + k * (dz * cos - dx * sin),
            Channel::Pitch => s.theta + self.chain.roll_rad + self.chain.pitch_offset_rad,
            Channel::LogDepth => s.z_m,
            Channel::LogPitch => s.theta,
        }
    }
}

/// The chain's parameters that every record has the reference for: the scale and the roll where
/// every trial has the log's depth and the video's, the pitch offset where every trial has the
/// log's pitch and the video's.
pub fn available(trials: &[TrialRecord]) -> Vec<usize> {
    let every = |c: Channel| !trials.is_empty() && trials.iter().all(|t| t.obs.iter().any(|o| o.channel == c));
    let mut out = Vec::new();
    if every(Channel::LogDepth) && every(Channel::Z) {
        out.extend([SCALE, ROLL]);
    }
    if every(Channel::LogPitch) && every(Channel::Pitch) {
        out.push(PITCH_OFFSET);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::trajectory::data::test_record;
    use crate::identify::trajectory::Obs;

    fn record(points: &[(f64, f64)]) -> TrialRecord {
        let obs = points
            .iter()
            .enumerate()
            .flat_map(|(k, &(x, z))| {
                let t_s = k as f64;
                [
                    Obs {
                        t_s,
                        channel: Channel::X,
                        value: x,
                    },
                    Obs {
                        t_s,
                        channel: Channel::Z,
                        value: z,
                    },
                    Obs {
                        t_s,
                        channel: Channel::LogDepth,
                        value: z,
                    },
                ]
            })
            .collect();
        test_record(obs)
    }

    #[test]
    fn the_chain_turns_scales_and_offsets_only_what_the_video_shows() {
        let rec = record(&[(1.0, 0.5), (3.0, 1.5)]);
        let state = State::at_rest(3.0, 1.5, 0.3);
        let zero = Chain::default().for_trial(&rec);
        for c in Channel::ALL {
            let want = if matches!(c, Channel::Pitch | Channel::LogPitch) {
                0.3
            } else {
                [3.0, 1.5][usize::from(c != Channel::X)]
            };
            assert_eq!(zero.observe(&state, c), want, "{c:?}");
        }
        // Turned by 0.01 rad and 1 % larger about the trial's centre (2, 1): the point 1 m along
        // and 0.5 m below it is seen at 1.01 (cos, sin) of the turned vector, its pitch 0.01 up.
        let chain = Chain {
            scale: 0.01,
            roll_rad: 0.01,
            pitch_offset_rad: 0.002,
        };
        let seen = chain.for_trial(&rec);
        let (s, c) = 0.01f64.sin_cos();
        assert!((seen.observe(&state, Channel::X) - (2.0 + 1.01 * (c + 0.5 * s))).abs() < 1e-12);
        assert!((seen.observe(&state, Channel::Z) - (1.0 + 1.01 * (0.5 * c - s))).abs() < 1e-12);
        assert!((seen.observe(&state, Channel::Pitch) - 0.312).abs() < 1e-12);
        // The log is the reference: untouched.
        assert_eq!(seen.observe(&state, Channel::LogDepth), 1.5);
        assert_eq!(seen.observe(&state, Channel::LogPitch), 0.3);
        // A body along the turned axis reads the turned pitch: the chain turns directions as the
        // pitch is turned (nose up positive, depth down).
        let tip = State::at_rest(3.0 + 0.3f64.cos(), 1.5 - 0.3f64.sin(), 0.3);
        let (dx, dz) = (
            seen.observe(&tip, Channel::X) - seen.observe(&state, Channel::X),
            seen.observe(&tip, Channel::Z) - seen.observe(&state, Channel::Z),
        );
        assert!(((-dz).atan2(dx) - 0.31).abs() < 1e-12);
    }

    #[test]
    fn only_the_parts_with_a_reference_in_every_trial_are_available() {
        let rec = record(&[(1.0, 0.5), (3.0, 1.5)]);
        assert_eq!(available(std::slice::from_ref(&rec)), vec![SCALE, ROLL]);
        let mut pitched = rec.clone();
        pitched.obs.push(Obs {
            t_s: 0.0,
            channel: Channel::Pitch,
            value: 0.1,
        });
        pitched.obs.push(Obs {
            t_s: 0.0,
            channel: Channel::LogPitch,
            value: 0.1,
        });
        assert_eq!(
            available(std::slice::from_ref(&pitched)),
            vec![SCALE, ROLL, PITCH_OFFSET]
        );
        assert_eq!(available(&[pitched, rec.clone()]), vec![SCALE, ROLL]);
        let mut no_log = rec;
        no_log.obs.retain(|o| o.channel != Channel::LogDepth);
        assert!(available(&[no_log]).is_empty());
        assert!(available(&[]).is_empty());
    }
}
