//! The steady part of a glide: `glidelab segment`.
//!
//! A trial's track is split into the descent (release to the deepest point, or to the pump's
//! reversal in the log) and the ascent (after it). In each, the velocity is estimated in a sliding
//! one-second window; the steady segment is the longest stretch where speed and glide angle stay
//! within a tolerance of a common value (four times the window estimate's noise, and at least 1 %
//! in speed and 0.3 deg in angle, the definition of "steady" of the synthetic truth), with no
//! trend larger than three quarters of that tolerance from one end to the other, away from the walls, the
//! floor and the surface, and
//! lasting at least `min_duration_s`. A trial without such a stretch is reported as never steady,
//! with the reason, instead of with a biased number.
//!
//! On the segment, straight-line fits of X(t) and Z(t) give the velocity; standard errors come from
//! batch means over five blocks (currents make the residuals correlated, so the white-noise formula
//! alone would be too optimistic), and never less than the white-noise value.
//!
//! Principal types: [`SegmentOptions`] in; [`SegmentResult`] out (the artifact
//! `trials/<id>/segment.json`, see [`crate::artifact`]), by [`segment`].

use crate::artifact::{Alignment, Est, Phase, PhaseSegment, Quality, SegmentResult, Steady, TrackRow};
use crate::onboard::OnboardLog;
use crate::stats::median;

/// Options of the segment stage: the tank's margins, the velocity window, the steadiness tolerances and the
/// shortest steady segment.
#[derive(Debug, Clone, Copy)]
pub struct SegmentOptions {
    /// Tank length and depth (m), for the wall, floor and surface margins.
    pub tank: Option<(f64, f64)>,
    /// How far a steady segment keeps off the walls, floor and surface (m).
    pub wall_margin_m: f64,
    /// Length of the sliding velocity window (s).
    pub window_s: f64,
    /// The shortest steady segment (s).
    pub min_duration_s: f64,
    /// Floors of the steadiness tolerance: relative speed, and glide angle (deg).
    pub speed_tolerance: f64,
    /// The glide angle's steadiness tolerance floor (deg).
    pub angle_tolerance_deg: f64,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            tank: None,
            wall_margin_m: 0.25,
            window_s: 1.0,
            min_duration_s: 3.0,
            speed_tolerance: 0.01,
            angle_tolerance_deg: 0.3,
        }
    }
}

/// Least-squares line y = a + b t: (a, b, se of b, residual sd).
fn line_fit(t: &[f64], y: &[f64]) -> Option<(f64, f64, f64, f64)> {
    let n = t.len();
    if n < 3 {
        return None;
    }
    let tm = t.iter().sum::<f64>() / n as f64;
    let ym = y.iter().sum::<f64>() / n as f64;
    let stt: f64 = t.iter().map(|v| (v - tm).powi(2)).sum();
    if stt <= 0.0 {
        return None;
    }
    let b = t.iter().zip(y).map(|(a, c)| (a - tm) * (c - ym)).sum::<f64>() / stt;
    let a = ym - b * tm;
    let rss: f64 = t.iter().zip(y).map(|(ti, yi)| (yi - a - b * ti).powi(2)).sum();
    let sd = (rss / (n - 2) as f64).sqrt();
    Some((a, b, sd / stt.sqrt(), sd))
}

fn mean_se(v: &[f64]) -> Option<Est> {
    let n = v.len();
    if n < 2 {
        return None;
    }
    let m = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    Some(Est {
        value: m,
        se: batch_se(v, sd / (n as f64).sqrt()),
    })
}

/// Standard error of the mean by batch means over five blocks of `v`, at least `white`.
fn batch_se(v: &[f64], white: f64) -> f64 {
    let k = 5;
    if v.len() < 5 * k {
        return white;
    }
    let size = v.len() / k;
    let b: Vec<f64> = (0..k)
        .map(|i| v[i * size..(i + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    let m = b.iter().sum::<f64>() / k as f64;
    let sd = (b.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1) as f64).sqrt();
    (sd / (k as f64).sqrt()).max(white)
}

/// Standard error of a fitted velocity with correlated errors: the scatter of the slopes of five
/// blocks holds the white position noise (k^3 times the whole fit's variance, for k blocks) and the
/// slow velocity fluctuations (currents), whose variance of the mean falls as 1/k.
fn slope_se(t: &[f64], y: &[f64], white: f64) -> f64 {
    let k = 5usize;
    let size = t.len() / k;
    if size < 5 {
        return white;
    }
    let b: Vec<f64> = (0..k)
        .filter_map(|i| line_fit(&t[i * size..(i + 1) * size], &y[i * size..(i + 1) * size]).map(|f| f.1))
        .collect();
    if b.len() < k {
        return white;
    }
    let m = b.iter().sum::<f64>() / k as f64;
    let var_b = b.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1) as f64;
    let slow = (var_b - (k as f64).powi(3) * white * white).max(0.0);
    (white * white + slow / k as f64).sqrt()
}

/// A velocity estimate in a window around one frame.
#[derive(Clone, Copy)]
struct WinVel {
    t: f64,
    speed: f64,
    angle: f64,
    speed_sd: f64,
    angle_sd: f64,
}

struct Good {
    t: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    pitch: Vec<Option<f64>>,
}

fn windowed(g: &Good, idx: &[usize], half: f64, frame_s: f64) -> Vec<(usize, WinVel)> {
    let mut out = Vec::new();
    let expected = (2.0 * half / frame_s).round();
    let (mut lo, mut hi) = (0usize, 0usize);
    for (k, &i) in idx.iter().enumerate() {
        let t = g.t[i];
        while g.t[idx[lo]] < t - half {
            lo += 1;
        }
        while hi + 1 < idx.len() && g.t[idx[hi + 1]] <= t + half {
            hi += 1;
        }
        let sel = &idx[lo..=hi];
        if (sel.len() as f64) < 0.6 * expected {
            continue;
        }
        let ts: Vec<f64> = sel.iter().map(|&j| g.t[j]).collect();
        let xs: Vec<f64> = sel.iter().map(|&j| g.x[j]).collect();
        let zs: Vec<f64> = sel.iter().map(|&j| g.z[j]).collect();
        let (Some((_, vx, sx, _)), Some((_, vz, sz, _))) = (line_fit(&ts, &xs), line_fit(&ts, &zs)) else {
            continue;
        };
        let speed = vx.hypot(vz);
        if speed <= 0.0 {
            continue;
        }
        let angle = (-vz).atan2(vx).to_degrees();
        let speed_sd = ((vx * sx).powi(2) + (vz * sz).powi(2)).sqrt() / speed;
        let angle_sd = ((vz * sx).powi(2) + (vx * sz).powi(2)).sqrt() / (speed * speed) * 180.0 / std::f64::consts::PI;
        out.push((
            k,
            WinVel {
                t,
                speed,
                angle,
                speed_sd,
                angle_sd,
            },
        ));
    }
    out
}

/// The lowest and the highest of one value of the windows over a stretch that only ever gains
/// windows at its end and loses them at its start: each queue holds, in order, the windows that
/// may yet be its extreme (a later window at least as extreme drops the earlier ones), its front
/// the extreme now.
struct Extremes {
    value: fn(&WinVel) -> f64,
    low: std::collections::VecDeque<usize>,
    high: std::collections::VecDeque<usize>,
}

impl Extremes {
    fn new(value: fn(&WinVel) -> f64) -> Extremes {
        Extremes {
            value,
            low: Default::default(),
            high: Default::default(),
        }
    }
    /// The stretch of window `a` alone.
    fn start(&mut self, w: &[(usize, WinVel)], a: usize) {
        self.low.clear();
        self.high.clear();
        self.push(w, a);
    }
    /// Window `j` added at the stretch's end.
    fn push(&mut self, w: &[(usize, WinVel)], j: usize) {
        let x = (self.value)(&w[j].1);
        while self.low.back().is_some_and(|&i| (self.value)(&w[i].1) >= x) {
            self.low.pop_back();
        }
        while self.high.back().is_some_and(|&i| (self.value)(&w[i].1) <= x) {
            self.high.pop_back();
        }
        self.low.push_back(j);
        self.high.push_back(j);
    }
    /// The windows before `a` dropped from the stretch's start.
    fn drop_before(&mut self, a: usize) {
        for q in [&mut self.low, &mut self.high] {
            while q.front().is_some_and(|&i| i < a) {
                q.pop_front();
            }
        }
    }
    /// The value's range over the stretch with a value `x` added.
    fn range_with(&self, w: &[(usize, WinVel)], x: f64) -> f64 {
        let at = |i: usize| (self.value)(&w[i].1);
        at(self.high[0]).max(x) - at(self.low[0]).min(x)
    }
}

/// The longest stretch of window estimates (no time gap above `max_gap`) over which speed and glide
/// angle each stay within +-tolerance of a common value (their range at most twice the tolerance).
/// The furthest end b(a) a stretch from `a` reaches never decreases with `a` (the stretch [a + 1, b]
/// is as constant as [a, b]), so one pass finds every b(a), the running [`Extremes`] kept as the
/// stretch moves: linear in the windows, where extending every start afresh was quadratic in a
/// long steady glide. The extremes are the windows' own values, so the stretch found is the same.
fn longest_constant(w: &[(usize, WinVel)], tol_v: f64, tol_a: f64, max_gap: f64) -> Option<(usize, usize)> {
    let (mut speed, mut angle) = (Extremes::new(|v| v.speed), Extremes::new(|v| v.angle));
    let mut best: Option<(usize, usize)> = None;
    let mut b = 0;
    for a in 0..w.len() {
        if a == 0 || a > b {
            b = a;
            speed.start(w, a);
            angle.start(w, a);
        } else {
            speed.drop_before(a);
            angle.drop_before(a);
        }
        while b + 1 < w.len() && w[b + 1].1.t - w[b].1.t <= max_gap {
            let n = &w[b + 1].1;
            if speed.range_with(w, n.speed) > 2.0 * tol_v || angle.range_with(w, n.angle) > 2.0 * tol_a {
                break;
            }
            b += 1;
            speed.push(w, b);
            angle.push(w, b);
        }
        if best.is_none_or(|(p, q)| w[b].1.t - w[a].1.t > w[q].1.t - w[p].1.t) {
            best = Some((a, b));
        }
    }
    best
}

/// The steady segment of one phase (the frames `idx` of the good ones `g`): the longest stretch of
/// constant velocity, its trend trimmed, at least the minimum duration, measured by line fits;
/// else the reason there is none.
fn find_steady(
    g: &Good,
    idx: &[usize],
    phase: Phase,
    opts: &SegmentOptions,
    frame_s: f64,
    log: Option<(&OnboardLog, &Alignment)>,
) -> PhaseSegment {
    let none = |reason: String| PhaseSegment {
        phase,
        steady: None,
        reason: Some(reason),
    };
    if idx.len() < 10 {
        return none(format!("the {phase} has only {} well-tracked frames", idx.len()));
    }
    let w = windowed(g, idx, 0.5 * opts.window_s, frame_s);
    if w.len() < 5 {
        return none(format!(
            "the {phase} is too short or too broken for a velocity estimate"
        ));
    }
    let noise_v = median(&w.iter().map(|v| v.1.speed_sd).collect::<Vec<_>>());
    let noise_a = median(&w.iter().map(|v| v.1.angle_sd).collect::<Vec<_>>());
    let ref_speed = median(&w.iter().map(|v| v.1.speed).collect::<Vec<_>>());
    let tol_v = (4.0 * noise_v).max(opts.speed_tolerance * ref_speed);
    let tol_a = (4.0 * noise_a).max(opts.angle_tolerance_deg);
    let Some((a, b)) = longest_constant(&w, tol_v, tol_a, 0.5) else {
        return none(format!("the {phase}'s velocity never stays constant"));
    };
    let (t0, t1) = (w[a].1.t, w[b].1.t);
    if t1 - t0 < opts.min_duration_s {
        return none(format!(
            "never steady: the longest stretch of constant velocity in the {phase} lasts {:.1} s ({:.1} s needed)",
            t1 - t0,
            opts.min_duration_s
        ));
    }
    let a = match trim_trend(&w, a, b, (tol_v, tol_a), opts.min_duration_s) {
        Trimmed::From(a) => a,
        Trimmed::Drifting {
            speed_pct,
            angle_deg,
            over_s,
        } => {
            return none(format!(
                "never steady: the {phase}'s speed and angle still drift across its most constant stretch \
                 (by {speed_pct:.1} % and {angle_deg:.2} deg over the last {over_s:.1} s)"
            ))
        }
    };
    let (t0, t1) = (w[a].1.t, w[b].1.t);
    if t1 - t0 < opts.min_duration_s {
        return none(format!(
            "never steady: the {phase}'s steady stretch lasts only {:.1} s",
            t1 - t0
        ));
    }
    match measure_stretch(g, &idx[w[a].0..=w[b].0], log) {
        Some(steady) => PhaseSegment {
            phase,
            steady: Some(steady),
            reason: None,
        },
        None => none(format!("the {phase}'s steady stretch cannot be fitted")),
    }
}

/// Where a stretch of constant velocity begins once its trend is trimmed, or how it still drifts.
enum Trimmed {
    From(usize),
    Drifting {
        speed_pct: f64,
        angle_deg: f64,
        over_s: f64,
    },
}

/// A trend across the stretch `a..=b` of the windowed velocities `w` trimmed away: while the speed
/// or angle still drifts by more than three quarters of the tolerances `tol` (speed, angle) from
/// one end to the other (a glider still closing in on its steady glide; a stricter test than the
/// tolerance itself, so that a nearly steady glide is not reported as steady with a biased
/// speed), the earliest part (the approach from the release or the turn) is trimmed, until the
/// stretch would be shorter than `min_duration_s`.
fn trim_trend(w: &[(usize, WinVel)], mut a: usize, b: usize, tol: (f64, f64), min_duration_s: f64) -> Trimmed {
    loop {
        let (t0, t1) = (w[a].1.t, w[b].1.t);
        let wt: Vec<f64> = w[a..=b].iter().map(|v| v.1.t).collect();
        let ws: Vec<f64> = w[a..=b].iter().map(|v| v.1.speed).collect();
        let wa: Vec<f64> = w[a..=b].iter().map(|v| v.1.angle).collect();
        let (Some((_, sv, _, _)), Some((_, sa, _, _))) = (line_fit(&wt, &ws), line_fit(&wt, &wa)) else {
            return Trimmed::From(a);
        };
        let (dv, da) = (sv * (t1 - t0), sa * (t1 - t0));
        if dv.abs() <= TREND_FRACTION * tol.0 && da.abs() <= TREND_FRACTION * tol.1 {
            return Trimmed::From(a);
        }
        if t1 - t0 < min_duration_s {
            return Trimmed::Drifting {
                speed_pct: 100.0 * dv / median(&ws),
                angle_deg: da,
                over_s: t1 - t0,
            };
        }
        a += ((b - a) / TRIM_PARTS).max(1);
    }
}

/// A stretch drifting by more than this fraction of the tolerance end to end is trimmed ...
const TREND_FRACTION: f64 = 0.75;
/// ... by this fraction of it (one part in twenty) at a time.
const TRIM_PARTS: usize = 20;

/// The steady glide over the good frames `sel` of `g`: speed and glide angle from straight-line
/// fits of x and z against time, pitch from the video and the aligned log, and the angle of
/// attack; None where the fits fail.
fn measure_stretch(g: &Good, sel: &[usize], log: Option<(&OnboardLog, &Alignment)>) -> Option<Steady> {
    let ts: Vec<f64> = sel.iter().map(|&i| g.t[i]).collect();
    let xs: Vec<f64> = sel.iter().map(|&i| g.x[i]).collect();
    let zs: Vec<f64> = sel.iter().map(|&i| g.z[i]).collect();
    let (Some((_, vx, sx, _)), Some((_, vz, sz, _))) = (line_fit(&ts, &xs), line_fit(&ts, &zs)) else {
        return None;
    };
    let (sx, sz) = (slope_se(&ts, &xs, sx), slope_se(&ts, &zs, sz));
    let speed = vx.hypot(vz);
    let speed_se = ((vx * sx).powi(2) + (vz * sz).powi(2)).sqrt() / speed;
    let angle = (-vz).atan2(vx).to_degrees();
    let angle_se = ((vz * sx).powi(2) + (vx * sz).powi(2)).sqrt() / (speed * speed) * 180.0 / std::f64::consts::PI;
    let pitches: Vec<f64> = sel.iter().filter_map(|&i| g.pitch[i]).collect();
    let pitch = mean_se(&pitches);
    let log_pitch = log.and_then(|(l, al)| {
        let v: Vec<f64> = l
            .samples
            .iter()
            .filter(|s| {
                let tv = al.to_video(s.t_s);
                tv >= ts[0] && tv <= ts[ts.len() - 1]
            })
            .filter_map(|s| s.pitch_deg)
            .collect();
        mean_se(&v)
    });
    let alpha = pitch.or(log_pitch).map(|p| Est {
        value: p.value - angle,
        se: p.se.hypot(angle_se),
    });
    let steady = Steady {
        t_from_s: ts[0],
        t_to_s: ts[ts.len() - 1],
        frames: sel.len(),
        speed_m_s: Est {
            value: speed,
            se: speed_se,
        },
        glide_angle_deg: Est {
            value: angle,
            se: angle_se,
        },
        horizontal_speed_m_s: Est { value: vx, se: sx },
        vertical_speed_m_s: Est { value: vz, se: sz },
        pitch_deg: pitch,
        log_pitch_deg: log_pitch,
        alpha_deg: alpha,
        depth_from_m: zs[0],
        depth_to_m: zs[zs.len() - 1],
        distance_m: xs[xs.len() - 1] - xs[0],
        duration_s: ts[ts.len() - 1] - ts[0],
    };
    Some(steady)
}

/// Finds the steady descent and ascent of one trial's track (and uses the aligned log's pitch and
/// pump state where given).
pub fn segment(rows: &[TrackRow], log: Option<(&OnboardLog, &Alignment)>, opts: &SegmentOptions) -> SegmentResult {
    let frame_s = if rows.len() > 1 {
        (rows[rows.len() - 1].t_s - rows[0].t_s) / (rows.len() - 1) as f64
    } else {
        1.0
    };
    let mut g = Good {
        t: vec![],
        x: vec![],
        z: vec![],
        pitch: vec![],
    };
    for r in rows.iter().filter(|r| r.quality == Quality::Ok) {
        let (Some(x), Some(z)) = (r.x_m, r.z_m) else { continue };
        if let Some((len, depth)) = opts.tank {
            let m = opts.wall_margin_m;
            if x < m || x > len - m || z < m || z > depth - m {
                continue;
            }
        }
        g.t.push(r.t_s);
        g.x.push(x);
        g.z.push(z);
        g.pitch.push(r.pitch_deg);
    }
    let alignment = log.map(|l| *l.1);
    if g.t.is_empty() {
        let r = "no well-tracked frame away from the walls".to_string();
        return SegmentResult {
            descent: PhaseSegment {
                phase: Phase::Descent,
                steady: None,
                reason: Some(r.clone()),
            },
            ascent: PhaseSegment {
                phase: Phase::Ascent,
                steady: None,
                reason: Some(r),
            },
            alignment,
        };
    }
    // The turn: from the log's pump where there is one, else the deepest tracked point.
    let deepest = g.t[(0..g.z.len()).max_by(|&a, &b| g.z[a].total_cmp(&g.z[b])).unwrap_or(0)];
    let (turn_start, turn_end) = match log {
        Some((l, al)) => {
            let on: Vec<f64> = l
                .samples
                .iter()
                .filter(|s| s.pump.is_some_and(|p| p != 0.0))
                .map(|s| al.to_video(s.t_s))
                .collect();
            match (on.first(), on.last()) {
                (Some(&a), Some(&b)) => (a, b + opts.window_s),
                _ => (deepest, deepest),
            }
        }
        None => (deepest, deepest),
    };
    let desc: Vec<usize> = (0..g.t.len())
        .filter(|&i| g.t[i] < turn_start.min(deepest + 1e-9))
        .collect();
    let asc: Vec<usize> = (0..g.t.len()).filter(|&i| g.t[i] > turn_end.max(deepest)).collect();
    SegmentResult {
        descent: find_steady(&g, &desc, Phase::Descent, opts, frame_s, log),
        ascent: find_steady(&g, &asc, Phase::Ascent, opts, frame_s, log),
        alignment,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The stretch [`longest_constant`] finds, found by extending every start afresh: the
    /// definition, quadratic in the windows.
    fn every_start(w: &[(usize, WinVel)], tol_v: f64, tol_a: f64, max_gap: f64) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize)> = None;
        for a in 0..w.len() {
            let mut b = a;
            while b + 1 < w.len() && w[b + 1].1.t - w[b].1.t <= max_gap {
                let s = &w[a..=b + 1];
                let range = |f: fn(&WinVel) -> f64| {
                    let v: Vec<f64> = s.iter().map(|x| f(&x.1)).collect();
                    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                        - v.iter().cloned().fold(f64::INFINITY, f64::min)
                };
                if range(|v| v.speed) > 2.0 * tol_v || range(|v| v.angle) > 2.0 * tol_a {
                    break;
                }
                b += 1;
            }
            if best.is_none_or(|(p, q)| w[b].1.t - w[a].1.t > w[q].1.t - w[p].1.t) {
                best = Some((a, b));
            }
        }
        best
    }

    /// Random walks of speed and angle with steady stretches, jumps and time gaps: the one-pass
    /// search finds the same stretch as the definition, ties included.
    #[test]
    fn one_pass_finds_the_stretch_every_start_finds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut lengths = Vec::new();
        for case in 0..400 {
            let n = rng.gen_range(1..400);
            let (mut t, mut v, mut a) = (0.0, 0.2, -30.0);
            let w: Vec<(usize, WinVel)> = (0..n)
                .map(|k| {
                    t += if rng.gen_bool(0.004) {
                        rng.gen_range(0.5..2.0)
                    } else {
                        1.0 / 30.0
                    };
                    let calm = (k / 120) % 2 == 0;
                    let step = if calm { 0.0005 } else { 0.01 };
                    v += rng.gen_range(-step..step);
                    a += rng.gen_range(-50.0 * step..50.0 * step);
                    if rng.gen_bool(0.01) {
                        v += 0.05;
                    }
                    // Repeated values make ties between the queues' candidates.
                    let (v, a) = if case % 3 == 0 {
                        ((v * 200.0_f64).round() / 200.0, a.round())
                    } else {
                        (v, a)
                    };
                    (
                        k,
                        WinVel {
                            t,
                            speed: v,
                            angle: a,
                            speed_sd: 0.0,
                            angle_sd: 0.0,
                        },
                    )
                })
                .collect();
            let (tol_v, tol_a) = (rng.gen_range(0.001..0.02), rng.gen_range(0.05..1.0));
            let found = longest_constant(&w, tol_v, tol_a, 0.5);
            assert_eq!(
                found,
                every_start(&w, tol_v, tol_a, 0.5),
                "case {case}: {n} windows, tolerances {tol_v} and {tol_a}"
            );
            lengths.extend(found.map(|(a, b)| b - a));
        }
        // The cases must hold long stretches and short ones, not only the trivial.
        assert!(
            lengths.iter().any(|&l| l > 100) && lengths.iter().any(|&l| l < 10),
            "{lengths:?}"
        );
    }
}
