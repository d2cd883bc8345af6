//! The trajectory method's cost (`glidelab identify --method trajectory`, as `glidelab run` calls
//! it: both current models' fits averaged, each with the jackknife's refits (over trials, and over
//! settings where trials repeat them), the glide plane's repeats and the leave-one-trial-out
//! predictions; and output error alone, `--current constant`), and how it grows with the trials
//! of a wing set and the frames of a trial.
//!
//! The trials are the demo's (datasets/demo.toml: its tank, glider, sweep of settings and
//! wandering 0.5 mm/s currents), simulated by the campaign simulator and sampled as the tracker
//! and the 10 Hz log record them, without video: the fit sees what it sees after `glidelab run`'s
//! tracking, through the demo's plane (its pose, and the standard deviations its calibration
//! gives that pose; the correlations are left out, as the cost does not depend on them). Rows:
//! the large wing set at 5, 10 and 15 trials (30 frames/s); 15 trials at 15 and
//! 60 frames/s; the demo's 30 trials (both wing sets, 15 each, fitted one after the other as `run`
//! does). Each row is the shortest of [`ROUNDS`] runs; the fits take seconds, so criterion's ten
//! samples a row would take a quarter of an hour, and this harness prints one table instead.
//!
//! The "trials only" column is the averaged default with the delete-one-trial jackknife alone
//! (`over_settings: false`), for the cost of the jackknife over settings. (Before that jackknife,
//! a "no plane" column timed the default without the plane's repeats: docs/performance.md.)
//!
//! `cargo bench --bench trajectory` (about 8 minutes after the build).

use std::time::{Duration, Instant};

use glidelab::camera::PlanePose;
use glidelab::identify::trajectory::{identify_current, Channel, CurrentModel, PlaneUncertainty, TrialRecord};
use glidelab::identify::TrajectoryOptions;
use glidelab::model::{Controls, GliderFile, Wing};
use glidelab::synth::records::{trial_record, RecordNoise};
use glidelab::synth::spec::TankSpec;
use glidelab::synth::trial::{simulate_trial, Flow};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Runs per row; the shortest is printed.
const ROUNDS: usize = 3;

/// The demo's tank (datasets/demo.toml).
fn tank() -> TankSpec {
    TankSpec {
        length_m: 6.0,
        depth_m: 3.2,
        release_x_m: 0.4,
        programmed_depth_m: 2.7,
    }
}

/// The demo's five settings, `repeats` each, the first `n` of them.
fn controls(n: usize) -> Vec<Controls> {
    let settings = [
        (0.020, 0.005),
        (0.020, 0.007),
        (0.020, 0.009),
        (0.015, 0.007),
        (0.030, 0.007),
    ];
    (0..n)
        .map(|i| {
            let (m0_kg, rp1_m) = settings[i % settings.len()];
            Controls { m0_kg, rp1_m }
        })
        .collect()
}

/// `n` trials of wing set `wing` at `fps`, recorded as the tracker and the log would.
fn records(truth: &GliderFile, wing: &str, n: usize, fps: f64) -> Vec<TrialRecord> {
    let g = truth.glider(wing).unwrap();
    let tank = tank();
    let noise = RecordNoise::tracker_like(fps);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    controls(n)
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let run = simulate_trial(&g, *c, &tank, &Flow::wandering(0.0005), &mut rng);
            let id = format!("{wing}{i}");
            trial_record(&g, &id, *c, &run, &noise, (tank.length_m, tank.depth_m), &mut rng).unwrap()
        })
        .collect()
}

/// A lab's prior: the coefficients 15 to 25 % off the truth.
fn prior(truth: &GliderFile) -> GliderFile {
    let mut f = truth.clone();
    for w in f.wings.values_mut() {
        let a = w.to_array();
        *w = Wing::from_array([a[0] * 1.25, a[1] * 0.8, 0.02, a[3] * 1.15, 0.005, a[5] * 0.85]);
    }
    f
}

/// The demo's glide plane (truth/plane.toml of datasets/demo) with the standard deviations of
/// its calibrated pose (reports/demo/calibration.json): 6 directions to repeat the fit along.
fn plane() -> PlaneUncertainty {
    let sd = [3.4e-5, 2.3e-5, 3.5e-6, 5.7e-6, 1.0e-5, 8.2e-5];
    let mut covariance = [[0.0; 6]; 6];
    for (i, s) in sd.iter().enumerate() {
        covariance[i][i] = s * s;
    }
    PlaneUncertainty {
        pose: PlanePose {
            rvec: [-0.017566, 0.026103, 0.008497],
            tvec: [-2.885820, -1.523688, 2.702080],
        },
        covariance,
    }
}

/// A wing set and its trials' records.
type WingRecords = (&'static str, Vec<TrialRecord>);

/// The shortest of [`ROUNDS`] fits with current model `current` through the demo's plane (with
/// the jackknife over settings where `over_settings`) of every (wing set, records) pair one after
/// the other, and the Levenberg-Marquardt iterations of each pair's fit by output error (the same
/// in every round).
fn time(prior: &GliderFile, sets: &[WingRecords], current: CurrentModel, over_settings: bool) -> (Duration, Vec<u64>) {
    let mut iterations = Vec::new();
    let shortest = (0..ROUNDS)
        .map(|_| {
            let start = Instant::now();
            iterations = sets
                .iter()
                .map(|(wing, records)| {
                    let opts = TrajectoryOptions {
                        plane: Some(plane()),
                        over_settings,
                        ..Default::default()
                    };
                    identify_current(prior, wing, records, vec![], &opts, current)
                        .unwrap()
                        .iterations
                })
                .collect();
            start.elapsed()
        })
        .min()
        .unwrap();
    (shortest, iterations)
}

fn main() {
    let truth = GliderFile::load(std::path::Path::new("datasets/gliders/reference-miniature.toml")).unwrap();
    let prior = prior(&truth);
    println!("trajectory method (fit, jackknife, leave-one-out), shortest of {ROUNDS} runs:");
    println!(
        "{:<28} {:>8} {:>8} {:>10} {:>14} {:>13} {:>12} {:>12}",
        "case", "trials", "frames", "averaged s", "ms per frame", "trials only s", "constant s", "iterations"
    );
    let one = |n: usize, fps: f64| vec![("large", records(&truth, "large", n, fps))];
    let rows: Vec<(&str, Vec<WingRecords>)> = vec![
        ("large, 30 frames/s", one(5, 30.0)),
        ("large, 30 frames/s", one(10, 30.0)),
        ("large, 30 frames/s", one(15, 30.0)),
        ("large, 15 frames/s", one(15, 15.0)),
        ("large, 60 frames/s", one(15, 60.0)),
        (
            "the demo: both wing sets",
            vec![
                ("large", records(&truth, "large", 15, 30.0)),
                ("small", records(&truth, "small", 15, 30.0)),
            ],
        ),
    ];
    for (name, sets) in &rows {
        let trials: usize = sets.iter().map(|s| s.1.len()).sum();
        let frames: usize = sets
            .iter()
            .flat_map(|s| &s.1)
            .map(|r| r.obs.iter().filter(|o| o.channel == Channel::Z).count())
            .sum();
        let (t, _) = time(&prior, sets, CurrentModel::Averaged, true);
        let (t_trials, _) = time(&prior, sets, CurrentModel::Averaged, false);
        let (t_constant, iterations) = time(&prior, sets, CurrentModel::Constant, true);
        let (t, t_trials, t_constant) = (t.as_secs_f64(), t_trials.as_secs_f64(), t_constant.as_secs_f64());
        let iterations: Vec<String> = iterations.iter().map(u64::to_string).collect();
        println!(
            "{name:<28} {trials:>8} {frames:>8} {t:>10.2} {:>14.3} {t_trials:>13.2} {t_constant:>12.2} {:>12}",
            1e3 * t / frames as f64,
            iterations.join(" + ")
        );
    }
}
