//! Helpers shared by the identification tests that simulate campaigns without video
//! (tests/trajectory.rs, tests/steady.rs): the reference glider, a lab's prior, the demo's
//! sweep of settings, tracker-like noise, and a campaign kind.

use glidelab::artifact::Coefficient;
use glidelab::model::{Controls, GliderFile, Wing};
use glidelab::synth::records::RecordNoise;
use glidelab::synth::spec::TankSpec;

pub const GLIDER: &str = "datasets/gliders/reference-miniature.toml";

/// The reference glider, whose coefficients are the truth.
pub fn truth_file() -> GliderFile {
    GliderFile::load(std::path::Path::new(GLIDER)).unwrap()
}

/// The file with wing set `wing` moved off the truth, as a lab's prior; with `body`, the added
/// masses and the pitch damping too.
pub fn prior(truth: &GliderFile, wing: &str, body: bool) -> GliderFile {
    let mut f = truth.clone();
    let a = truth.wings[wing].to_array();
    f.wings.insert(wing.into(), Wing::from_array([a[0] * 1.25, a[1] * 0.8, 0.02, a[3] * 1.15, 0.005, a[5] * 0.85]));
    if body {
        f.body.added_mass_axial_kg *= 1.2;
        f.body.added_mass_normal_kg *= 0.8;
        f.body.pitch_damping_n_m_s *= 1.3;
    }
    f
}

/// The demo's sweep: r_p1 at fixed m0, m0 at fixed r_p1, `repeats` each.
pub fn sweep(repeats: usize) -> Vec<Controls> {
    let mut c = Vec::new();
    for (m0, rp1) in [(0.020, 0.005), (0.020, 0.007), (0.020, 0.009), (0.015, 0.007), (0.030, 0.007)] {
        for _ in 0..repeats {
            c.push(Controls { m0_kg: m0, rp1_m: rp1 });
        }
    }
    c
}

/// Noise like the tracker's and the synthetic logs'.
pub fn tracker_noise() -> RecordNoise {
    RecordNoise { fps: 30.0, position_sigma_m: 0.001, pitch_sigma_deg: 0.05, log_rate_hz: 10.0, log_depth_sigma_m: 0.003, log_pitch_sigma_deg: 0.3, exact_controls: false }
}

/// Adds one campaign's intervals to a coverage tally: per parameter (intervals holding the truth
/// `want`, intervals, sum of squared errors in standard errors).
pub fn tally<'a>(per: &mut [(usize, usize, f64)], fitted: impl Iterator<Item = &'a Coefficient>, want: &[f64]) {
    for (k, c) in fitted.enumerate() {
        per[k].1 += 1;
        per[k].0 += usize::from(c.ci_low <= want[k] && want[k] <= c.ci_high);
        per[k].2 += ((c.value - want[k]) / c.se).powi(2);
    }
}

/// One kind of campaign for a coverage test: glider, wing set, tank, descent settings.
pub struct Kind {
    pub truth: GliderFile,
    pub wing: &'static str,
    pub tank: TankSpec,
    pub controls: Vec<Controls>,
}
