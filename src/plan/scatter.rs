//! The scatter a steady glide carries beyond its segment's standard errors, per channel (speed
//! m/s, glide angle deg, pitch deg): what the simulated currents add ([`current_scatter`]), what
//! the existing segments show (`found_scatter`), and the larger of the two that a plan widens
//! its new glides' errors with (`glide_scatter`).

use super::candidates::Assessed;
use super::PlanRequest;
use crate::identify::residual_scatter;

/// Per channel (speed m/s, glide angle deg, pitch deg), the scatter the currents and the noise
/// add to the candidates' steady glides beyond their segments' standard errors: the first draw's
/// glides against the same trial's without currents or noise over the same windows (what is
/// left once the approach is taken off, as `identify` takes it off), by moments (mean squared
/// difference less mean squared standard error), pooled over the candidates.
pub fn current_scatter<'a>(candidates: impl Iterator<Item = &'a Assessed>) -> [f64; 3] {
    let mut sums = [(0.0, 0.0, 0usize); 3];
    for a in candidates {
        // The first draw only: the others have other coefficients than the ideal trial.
        for m in a.glides.iter().take(1).flatten() {
            let Some(ideal) = a.still_water.iter().find(|i| i.id == m.id) else {
                continue;
            };
            let pairs = [
                Some((m.speed_m_s - ideal.speed_m_s, m.speed_se_m_s)),
                Some((m.glide_angle_deg - ideal.glide_angle_deg, m.glide_angle_se_deg)),
                m.pitch.zip(ideal.pitch).map(|((v, se), (vi, _))| (v - vi, se)),
            ];
            for (acc, p) in sums.iter_mut().zip(pairs) {
                if let Some((r, se)) = p {
                    acc.0 += r * r;
                    acc.1 += se * se;
                    acc.2 += 1;
                }
            }
        }
    }
    sums.map(|(r2, se2, n)| {
        if n == 0 {
            0.0
        } else {
            ((r2 - se2) / n as f64).max(0.0).sqrt()
        }
    })
}

/// The scatter (speed m/s, glide angle deg, pitch deg) a new steady glide carries beyond its
/// segment's standard errors: per channel the larger of what the existing segments show (the
/// request's, or their residuals': `found`, [`found_scatter`]) and what the simulated currents add
/// to `simulated`; and where it came from, in words.
pub(super) fn glide_scatter<'a>(
    req: &PlanRequest,
    found: Option<[f64; 3]>,
    simulated: impl Iterator<Item = &'a Assessed>,
) -> ([f64; 3], String) {
    let simulated = current_scatter(simulated);
    let (found, found_note) = match found {
        Some(s) if req.scatter.is_some() => (s, "the steady identification's estimate from the existing segments"),
        Some(s) => (s, "the estimate from the existing segments' residuals"),
        None => ([0.0; 3], "too few existing segments to estimate it from"),
    };
    let scatter: [f64; 3] = std::array::from_fn(|c| found[c].max(simulated[c]));
    let note = format!(
        "the larger per channel of {found_note} ({:.2} mm/s, {:.3} deg, {:.3} deg) and of what the simulated currents \
            add ({:.2} mm/s, {:.3} deg, {:.3} deg)",
        1e3 * found[0],
        found[1],
        found[2],
        1e3 * simulated[0],
        simulated[1],
        simulated[2]
    );
    (scatter, note)
}

/// The scatter the existing segments show: the steady identification's (the request's), or
/// estimated from their residuals; None with too few of them.
pub(super) fn found_scatter(req: &PlanRequest) -> Option<[f64; 3]> {
    match (req.scatter, req.existing.glides.len()) {
        (Some(s), _) => Some(s),
        (None, n) if n > req.fit.len() => Some(residual_scatter(&req.glider, &req.fit, &req.existing.glides)),
        _ => None,
    }
}
