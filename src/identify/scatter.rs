//! Variance components of the steady method: per channel (speed, glide angle, pitch) the scatter
//! that every segment carries beyond its own standard error ([`channel_scatter`], the Paule-Mandel
//! random effect), added to the standard errors by [`with_scatter`]. A slow current moves a
//! segment's speed and glide angle by about as much in a long segment as in a short one, which the
//! segment's own standard errors cannot see.

use nalgebra::DVector;

use super::Measurement;

/// Degrees of freedom of channel `c`'s scatter: its residuals less its share of the `p` fitted
/// coefficients.
pub(super) fn channel_dof(data: &[Measurement], c: usize, p: usize) -> usize {
    let n: usize = data.iter().filter(|m| channel(m, c).is_some()).count();
    let all: usize = data.iter().map(Measurement::values).sum();
    let share = (p * n).div_ceil(all.max(1));
    n.saturating_sub(share).max(1)
}

/// A measurement's value and standard error in channel `c` (0 speed, 1 glide angle, 2 pitch),
/// if it has one.
fn channel(m: &Measurement, c: usize) -> Option<(f64, f64)> {
    match c {
        0 => Some((m.speed_m_s, m.speed_se_m_s)),
        1 => Some((m.glide_angle_deg, m.glide_angle_se_deg)),
        _ => m.pitch,
    }
}

/// Per channel, from the weighted residuals `z` of `data` at a fit of `fitted` coefficients, the
/// scatter (in the channel's unit) that every measurement carries beyond its
/// own standard error, a random effect like a slow current's: the sigma with
/// sum r^2 / (se^2 + sigma^2) equal to the channel's degrees of freedom (the Paule-Mandel
/// estimate), 0 where the standard errors alone explain the residuals.
pub(super) fn channel_scatter(data: &[Measurement], z: &DVector<f64>, fitted: usize) -> [f64; 3] {
    let mut per: [Vec<(f64, f64)>; 3] = Default::default();
    let mut k = 0;
    for m in data {
        for (c, v) in per.iter_mut().enumerate() {
            if let Some((_, se)) = channel(m, c) {
                v.push((z[k] * se, se));
                k += 1;
            }
        }
    }
    let mut out = [0.0; 3];
    for (c, v) in per.iter().enumerate() {
        if v.is_empty() {
            continue;
        }
        out[c] = paule_mandel(v, channel_dof(data, c, fitted) as f64);
    }
    out
}

/// The Paule-Mandel scatter of values whose residuals and standard errors are `v` (r, se): the
/// sigma with sum r^2 / (se^2 + sigma^2) equal to `dof`, 0 where the standard errors alone
/// explain the residuals.
pub(crate) fn paule_mandel(v: &[(f64, f64)], dof: f64) -> f64 {
    let q = |s2: f64| v.iter().map(|(r, se)| r * r / (se * se + s2)).sum::<f64>();
    if v.is_empty() || q(0.0) <= dof {
        return 0.0;
    }
    // q falls with sigma^2: bisect on it between 0 and the largest squared residual.
    let (mut lo, mut hi) = (0.0, v.iter().map(|(r, _)| r * r).fold(0.0, f64::max) * v.len() as f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if q(mid) > dof {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).sqrt()
}

/// The measurements with each channel's extra scatter added to its standard error.
pub fn with_scatter(data: &[Measurement], s: &[f64; 3]) -> Vec<Measurement> {
    let add = |se: f64, extra: f64| se.hypot(extra);
    data.iter()
        .map(|m| Measurement {
            speed_se_m_s: add(m.speed_se_m_s, s[0]),
            glide_angle_se_deg: add(m.glide_angle_se_deg, s[1]),
            pitch: m.pitch.map(|(v, e)| (v, add(e, s[2]))),
            ..m.clone()
        })
        .collect()
}
