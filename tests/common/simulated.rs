//! Helpers shared by the identification tests that simulate campaigns without video
//! (tests/trajectory.rs, tests/steady.rs): the reference glider, a lab's prior, the demo's
//! sweep of settings, tracker-like noise, and a campaign kind.

use glidelab::artifact::{Alignment, Coefficient, SegmentRow};
use glidelab::identify::trajectory::TrialRecord;
use glidelab::model::{Controls, GliderFile, Wing};
use glidelab::segment::{segment, SegmentOptions};
use glidelab::synth::records::{sampled, RecordNoise};
use glidelab::synth::spec::TankSpec;
use glidelab::synth::trial::{simulate_trial, Flow};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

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
    f.wings.insert(
        wing.into(),
        Wing::from_array([a[0] * 1.25, a[1] * 0.8, 0.02, a[3] * 1.15, 0.005, a[5] * 0.85]),
    );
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
    for (m0, rp1) in [
        (0.020, 0.005),
        (0.020, 0.007),
        (0.020, 0.009),
        (0.015, 0.007),
        (0.030, 0.007),
    ] {
        for _ in 0..repeats {
            c.push(Controls { m0_kg: m0, rp1_m: rp1 });
        }
    }
    c
}

/// Noise like the tracker's and the synthetic logs'.
pub fn tracker_noise() -> RecordNoise {
    RecordNoise::tracker_like(30.0)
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

/// The trials at `controls` of a campaign of `kind`'s glider and tank, with currents of `flow`
/// (m/s), as the steady method sees them without video: each simulated by the campaign simulator,
/// sampled as the tracker and the log would record it, segmented by the segment stage; returns
/// segments.csv's rows and, per trial (ids `prefix`0, `prefix`1, ...), the record the approach
/// correction reads.
pub fn steady_campaign(
    kind: &Kind,
    controls: &[Controls],
    flow: f64,
    seed: u64,
    prefix: &str,
) -> (Vec<SegmentRow>, Vec<TrialRecord>) {
    let g = kind.truth.glider(kind.wing).unwrap();
    let tank = (kind.tank.length_m, kind.tank.depth_m);
    let noise = tracker_noise();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let same = Alignment {
        offset_s: 0.0,
        drift_ppm: 0.0,
        depth_bias_m: 0.0,
        rms_m: noise.log_depth_sigma_m,
        samples: 0,
    };
    let opts = SegmentOptions {
        tank: Some(tank),
        ..Default::default()
    };
    let (mut rows, mut records) = (Vec::new(), Vec::new());
    for (i, c) in controls.iter().enumerate() {
        let id = format!("{prefix}{i}");
        let run = simulate_trial(&g, *c, &kind.tank, &Flow::wandering(flow), &mut rng);
        let (track, log) = sampled(*c, &run, &noise, &mut rng);
        let s = segment(&track, Some((&log, &same)), &opts);
        for p in [&s.descent, &s.ascent] {
            rows.push(SegmentRow::new(
                &id,
                kind.wing,
                c.m0_kg,
                c.rp1_m,
                i as i64,
                p,
                Some(&same),
            ));
        }
        let to_video = |t: f64| t;
        records.push(
            TrialRecord::from_track(
                &id,
                *c,
                &track,
                Some((&log, &to_video)),
                Some(tank),
                0.5 * g.body.length_m,
            )
            .unwrap(),
        );
    }
    (rows, records)
}

/// A study's count from the environment variable `name` (campaigns, seeds), `default` where it is
/// unset or not a number.
pub fn env_count(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The demo's tank (datasets/demo.toml): 6 m long, 3.2 m deep, turning at 2.7 m.
pub fn demo_tank() -> TankSpec {
    TankSpec {
        length_m: 6.0,
        depth_m: 3.2,
        release_x_m: 0.4,
        programmed_depth_m: 2.7,
    }
}
