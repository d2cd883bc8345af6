//! The Fisher information a trial adds about the fitted coefficients, for each method:
//! [`steady_information`] from the steady solver's whitened Jacobian at the trial's steady glides
//! (the standard errors widened by the scatter the steady method estimates), and
//! [`trajectory_information`] from the sensitivity of the simulated trial's positions and pitch to
//! each coefficient (central differences of the campaign simulator), with white measurement noise.
//! Information adds over trials; its inverse is the covariance the fit would report.

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::identify::{whitened_jacobian, with_scatter, Measurement};
use crate::model::{Controls, Glider, Wing};
use crate::synth::records::RecordNoise;
use crate::synth::spec::TankSpec;
use crate::synth::trial::{simulate_trial, Flow, PRE_ROLL_S};

/// The steady method's information from the glides `glides` of one trial, each standard error
/// widened by the per-channel `scatter` (speed m/s, glide angle deg, pitch deg).
pub fn steady_information(
    g: &Glider,
    fit: &[usize],
    glides: &[Measurement],
    scatter: &[f64; 3],
) -> Option<DMatrix<f64>> {
    if glides.is_empty() {
        return Some(DMatrix::zeros(fit.len(), fit.len()));
    }
    let j = whitened_jacobian(g, fit, &with_scatter(glides, scatter))?;
    Some(j.tr_mul(&j))
}

/// Interval between the samples the trajectory information sums over (s). Tracker errors and
/// the tank's currents are correlated over about this long, so denser samples would only
/// pretend to more information.
pub const TRAJECTORY_SAMPLE_S: f64 = 0.5;

/// Nuisance parameters the trajectory method fits for every trial beside the coefficients:
/// release time, release x and z, and a constant current (u, w).
const NUISANCE: usize = 5;

/// The trajectory method's information from one trial at `c` about the coefficients of `fit`,
/// the trial's own nuisance parameters (release time and position, a constant current) fitted
/// beside them and marginalised out (the Schur complement): the simulated x, z and pitch at the
/// in-view times `seen` (thinned to [`TRAJECTORY_SAMPLE_S`], and ending before the earliest end
/// of the perturbed runs), differentiated with respect to each coefficient by central differences
/// of 1 % (the turn's timing makes smaller steps noisy), over the noise's position and pitch
/// standard deviations. The nuisance columns are analytic: a later release shifts the whole
/// trajectory in time, a release point moves it, a current carries it with the water.
pub fn trajectory_information(
    g: &Glider,
    fit: &[usize],
    c: Controls,
    tank: &TankSpec,
    seen: &[f64],
    noise: &RecordNoise,
) -> DMatrix<f64> {
    let k = fit.len();
    let run_of = |wing: Wing| {
        simulate_trial(
            &Glider { wing, ..*g },
            c,
            tank,
            &Flow::still(),
            &mut ChaCha8Rng::seed_from_u64(0),
        )
    };
    let base = g.wing.to_array();
    let nominal = run_of(g.wing);
    let mut pairs = Vec::with_capacity(k);
    let mut end = nominal.duration();
    for &i in fit {
        let h = 0.01 * base[i].abs().max(0.01);
        let (mut a, mut b) = (base, base);
        a[i] += h;
        b[i] -= h;
        let (ra, rb) = (run_of(Wing::from_array(a)), run_of(Wing::from_array(b)));
        end = end.min(ra.duration()).min(rb.duration());
        pairs.push((ra, rb, h));
    }
    // A run that has ended holds its last state, which is no sensitivity.
    let mut times: Vec<f64> = Vec::new();
    for &t in seen.iter().filter(|&&t| t < end - 0.5) {
        if times.last().is_none_or(|&l| t - l >= TRAJECTORY_SAMPLE_S - 1e-9) {
            times.push(t);
        }
    }
    if times.is_empty() {
        return DMatrix::zeros(k, k);
    }
    let y = |run: &crate::synth::trial::TrialRun, t: f64| {
        let s = run.state_at(t);
        [s.x_m, s.z_m, s.theta.to_degrees()]
    };
    let sigma = [noise.position_sigma_m, noise.position_sigma_m, noise.pitch_sigma_deg];
    let release = PRE_ROLL_S;
    let n = k + NUISANCE;
    let mut j = DMatrix::zeros(3 * times.len(), n);
    for (r, &t) in times.iter().enumerate() {
        let (before, after) = (y(&nominal, t - 0.05), y(&nominal, t + 0.05));
        for (col, (ra, rb, h)) in pairs.iter().enumerate() {
            let (pa, pb) = (y(ra, t), y(rb, t));
            for ch in 0..3 {
                j[(3 * r + ch, col)] = (pa[ch] - pb[ch]) / (2.0 * h) / sigma[ch];
            }
        }
        for ch in 0..3 {
            let rate = (after[ch] - before[ch]) / 0.1;
            let row = 3 * r + ch;
            j[(row, k)] = -rate / sigma[ch];
            if ch < 2 {
                j[(row, k + 1 + ch)] = 1.0 / sigma[ch];
                j[(row, k + 3 + ch)] = (t - release) / sigma[ch];
            }
        }
    }
    let full = j.tr_mul(&j);
    let (icc, icn, inn) = (
        full.view((0, 0), (k, k)).into_owned(),
        full.view((0, k), (k, NUISANCE)).into_owned(),
        full.view((k, k), (NUISANCE, NUISANCE)).into_owned(),
    );
    match inn.try_inverse() {
        Some(inv) => &icc - &icn * inv * icn.transpose(),
        None => icc,
    }
}
