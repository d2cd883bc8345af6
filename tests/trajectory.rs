//! The trajectory method against trajectories simulated without video: exact recovery from the
//! fit's own model, recovery from the campaign simulator's independent integration, the
//! integration step, bad trials, and the coverage of its intervals over seeded campaigns.

use glidelab::artifact::{Identification, SkippedTrial};
use glidelab::identify::trajectory::identify_current;
use glidelab::identify::trajectory::{glider_with, nuisance_guess, simulated, TrialRecord, STEP_S};
use glidelab::identify::{identify_trajectory, CurrentModel, TrajectoryOptions};
use glidelab::model::{Controls, Glider};
use glidelab::synth::records::{trial_record, RecordNoise};
use glidelab::synth::spec::TankSpec;
use glidelab::synth::trial::{simulate_trial, Flow};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

mod common;
use common::simulated::{demo_tank, env_count, prior, sweep, tally, tracker_noise, truth_file, Kind};

/// A 1.5 m deep tank like the paper's, where no glide settles.
fn shallow_tank() -> TankSpec {
    TankSpec {
        length_m: 6.0,
        depth_m: 1.5,
        release_x_m: 0.4,
        programmed_depth_m: 1.2,
    }
}

fn settings() -> Vec<Controls> {
    let mut c = Vec::new();
    for m0 in [0.015, 0.025] {
        for rp1 in [0.005, 0.008] {
            c.push(Controls { m0_kg: m0, rp1_m: rp1 });
        }
    }
    c
}

/// Simulated records of `settings` in `tank`'s water `flow` with the given noise.
fn records(
    g: &Glider,
    tank: &TankSpec,
    controls: &[Controls],
    flow: &Flow,
    noise: &RecordNoise,
    seed: u64,
) -> Vec<TrialRecord> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    controls
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let run = simulate_trial(g, *c, tank, flow, &mut rng);
            trial_record(
                g,
                &format!("t{i}"),
                *c,
                &run,
                noise,
                (tank.length_m, tank.depth_m),
                &mut rng,
            )
            .unwrap()
        })
        .collect()
}

fn value(id: &Identification, name: &str) -> f64 {
    let t = id.trajectory.as_ref().unwrap();
    id.coefficients
        .iter()
        .chain(&t.body)
        .chain(&t.chain)
        .find(|c| c.name == name)
        .unwrap()
        .value
}

/// The fit's own model, no noise: all nine parameters come back to 1e-6 relative from a prior
/// 15-30 % off.
#[test]
fn noise_free_trajectories_give_back_every_parameter() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let like = records(
        &g,
        &shallow_tank(),
        &settings(),
        &Flow::still(),
        &RecordNoise::none(30.0),
        1,
    );
    // Measurements from the fit's own forward model, with release and a current the fit must find.
    let data: Vec<TrialRecord> = like
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut local = nuisance_guess(r);
            local[0] += 0.2;
            local[4] = 0.002 * (i as f64 - 1.5);
            local[5] = -0.001 * (i as f64 - 1.0);
            simulated(&g, r, &local).unwrap()
        })
        .collect();
    let opts = TrajectoryOptions {
        fit: (0..9).collect(),
        leave_one_out: false,
        ..Default::default()
    };
    let id = identify_trajectory(&prior(&truth, "large", true), "large", &data, vec![], &opts).unwrap();
    let want = glidelab::identify::trajectory::parameters_of(&g);
    for (k, name) in glidelab::identify::trajectory::PARAMETER_NAMES.iter().enumerate() {
        let got = value(&id, name);
        let rel = (got - want[k]).abs() / want[k].abs().max(1e-3);
        assert!(rel < 1e-6, "{name}: {got} against {} ({rel:.1e})", want[k]);
    }
}

/// The campaign simulator's own integration (its 2 ms steps, its turn logic, the log's pump and
/// actuator at 10 Hz), no currents, no noise: cd0 and the slopes within 0.1 %, cl0 within 1e-4
/// and cm0 within 1e-5 m (a hundredth of what a video campaign must reach).
#[test]
fn simulator_trajectories_give_back_the_coefficients() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let noise = RecordNoise {
        exact_controls: false,
        ..RecordNoise::none(30.0)
    };
    let data = records(&g, &shallow_tank(), &settings(), &Flow::still(), &noise, 2);
    let id = identify_trajectory(
        &prior(&truth, "large", false),
        "large",
        &data,
        vec![],
        &TrajectoryOptions {
            leave_one_out: false,
            ..Default::default()
        },
    )
    .unwrap();
    let want = truth.wings["large"].to_array();
    for (k, c) in id.coefficients.iter().enumerate() {
        let (err, bound) = match c.name.as_str() {
            "cl0" => ((c.value - want[k]).abs(), 1e-4),
            "cm0" => ((c.value - want[k]).abs(), 1e-5),
            _ => ((c.value / want[k] - 1.0).abs(), 1e-3),
        };
        assert!(err < bound, "{}: {} against {} ({err:.1e})", c.name, c.value, want[k]);
    }
}

/// The fit's integration step against one five times finer: positions and pitch agree within
/// 1e-5 (m, rad), a hundred times below a tracker's noise (1 mm, 0.05 deg).
#[test]
fn integration_step_is_fine_enough() {
    let truth = truth_file();
    let g = truth.glider("small").unwrap();
    let rec = &records(
        &g,
        &shallow_tank(),
        &[Controls {
            m0_kg: 0.03,
            rp1_m: 0.004,
        }],
        &Flow::still(),
        &RecordNoise::none(30.0),
        3,
    )[0];
    let local = nuisance_guess(rec);
    let coarse = glidelab::identify::trajectory::predict(&g, rec, &local).unwrap();
    // The same record with four extra times between frames forces steps of at most a fifth.
    let mut fine_rec = rec.clone();
    let extra: Vec<_> = rec
        .obs
        .windows(2)
        .flat_map(|w| {
            (1..5).map(move |k| glidelab::identify::trajectory::Obs {
                t_s: w[0].t_s + (w[1].t_s - w[0].t_s) * k as f64 / 5.0,
                ..w[0]
            })
        })
        .collect();
    fine_rec.obs.extend(extra);
    fine_rec.obs.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let fine = glidelab::identify::trajectory::predict(&g, &fine_rec, &local).unwrap();
    let mut worst: f64 = 0.0;
    for (o, y) in rec.obs.iter().zip(&coarse) {
        let k = fine_rec
            .obs
            .iter()
            .position(|f| f.t_s == o.t_s && f.channel == o.channel)
            .unwrap();
        worst = worst.max((y - fine[k]).abs());
    }
    assert!(
        worst < 1e-5,
        "step {STEP_S} s against a fifth of it: {worst:.2e} (m or rad)"
    );
    let _ = glider_with;
}

/// A trial whose simulation cannot follow its data is reported by name; the others are fitted,
/// by output error and by the filter-error method.
#[test]
fn a_trial_that_cannot_be_fitted_is_named_and_the_rest_fitted() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let mut data = records(
        &g,
        &shallow_tank(),
        &settings(),
        &Flow::still(),
        &RecordNoise {
            exact_controls: false,
            position_sigma_m: 0.002,
            ..RecordNoise::none(30.0)
        },
        4,
    );
    // A trial whose recorded controls make the glider rise instead of sink: nothing fits it.
    let mut bad = data[0].clone();
    bad.id = "broken".into();
    bad.controls = Controls {
        m0_kg: -0.2,
        rp1_m: 0.0,
    };
    bad.schedule = glidelab::identify::trajectory::Schedule::Knots(vec![(0.0, bad.controls)]);
    data.push(bad);
    // Output error, and the filter-error method, whose filter cannot follow it either.
    for filter in [false, true] {
        let id = identify_trajectory(
            &prior(&truth, "large", false),
            "large",
            &data,
            vec![SkippedTrial {
                trial_id: "lost".into(),
                reason: "no track".into(),
            }],
            &TrajectoryOptions {
                leave_one_out: false,
                filter,
                ..Default::default()
            },
        )
        .unwrap();
        let t = id.trajectory.as_ref().unwrap();
        assert_eq!(t.trials.len(), 4, "filter {filter}");
        let names: Vec<&str> = t.skipped.iter().map(|s| s.trial_id.as_str()).collect();
        assert_eq!(names, ["lost", "broken"], "filter {filter}: {:?}", t.skipped);
        assert!(t.skipped[1].reason.contains("cannot follow"), "{}", t.skipped[1].reason);
        assert!((id.coefficients[0].value / truth.wings["large"].cd0 - 1.0).abs() < 0.01);
        assert_eq!(t.random_current.is_some(), filter);
    }
}

/// Per coefficient: (name, intervals holding the truth, campaigns, RMS of (estimate - truth) / se),
/// over the campaigns of `kind` with the given seeds.
fn coverage(
    kind: &Kind,
    noise: &RecordNoise,
    seeds: std::ops::Range<u64>,
    body: bool,
) -> Vec<(String, usize, usize, f64)> {
    let g = kind.truth.glider(kind.wing).unwrap();
    let mut want = kind.truth.wings[kind.wing].to_array().to_vec();
    let b = &kind.truth.body;
    let count = if body { 9 } else { 6 };
    if body {
        want.extend([b.added_mass_axial_kg, b.added_mass_normal_kg, b.pitch_damping_n_m_s]);
    }
    let mut hits = vec![(0usize, 0usize, 0.0f64); count];
    for seed in seeds {
        let data = records(&g, &kind.tank, &kind.controls, &Flow::wandering(0.0005), noise, seed);
        let opts = TrajectoryOptions {
            leave_one_out: false,
            fit: (0..count).collect(),
            // FILTER=1: the filter-error method (for coverage_study).
            filter: std::env::var("FILTER").is_ok_and(|v| !v.is_empty()),
            ..Default::default()
        };
        let id = identify_trajectory(&prior(&kind.truth, kind.wing, body), kind.wing, &data, vec![], &opts).unwrap();
        let body_fits = id
            .trajectory
            .as_ref()
            .map(|t| t.body.iter().filter(|c| c.fitted).cloned().collect::<Vec<_>>())
            .unwrap_or_default();
        tally(&mut hits, id.coefficients.iter().chain(&body_fits), &want);
    }
    hits.iter()
        .enumerate()
        .map(|(k, h)| {
            (
                glidelab::identify::trajectory::PARAMETER_NAMES[k].to_string(),
                h.0,
                h.1,
                (h.2 / h.1 as f64).sqrt(),
            )
        })
        .collect()
}

/// Campaigns none of whose glides settle fully, unlike the demo's: the small wing set in a 1.5 m
/// tank (nothing steady), the large in a 2.2 m tank, and the reference glider scaled up by a
/// quarter (masses by its cube) in a 2 m tank, each with its own seeds.
fn kinds() -> Vec<Kind> {
    let reference = truth_file();
    let mut scaled = reference.clone();
    let g = glidelab::model::scale_glider(&reference.glider("large").unwrap(), 1.25);
    scaled.body = g.body;
    let l3 = 1.25f64.powi(3);
    let scaled_controls: Vec<Controls> = sweep(2)
        .iter()
        .map(|c| Controls {
            m0_kg: c.m0_kg * l3,
            rp1_m: c.rp1_m * 1.25,
        })
        .collect();
    vec![
        Kind {
            truth: reference.clone(),
            wing: "small",
            tank: shallow_tank(),
            controls: sweep(2),
        },
        Kind {
            truth: reference,
            wing: "large",
            tank: TankSpec {
                length_m: 7.0,
                depth_m: 2.2,
                release_x_m: 0.4,
                programmed_depth_m: 1.9,
            },
            controls: sweep(2),
        },
        Kind {
            truth: scaled,
            wing: "large",
            tank: TankSpec {
                length_m: 8.0,
                depth_m: 2.0,
                release_x_m: 0.5,
                programmed_depth_m: 1.7,
            },
            controls: scaled_controls,
        },
    ]
}

/// The trajectory method's 95 % intervals over 12 seeded campaigns of three kinds that settle
/// only partly: pooled coverage within 85-100 % (binomially, 95 % coverage gives 68 or more of
/// 72 with probability 0.9), none of the coefficients below 9 of 12, and the errors in units of
/// their standard errors of RMS below 1.5. `coverage_study` runs the same over many more.
#[test]
fn trajectory_intervals_cover_the_truth_on_campaigns_that_do_not_settle() {
    // Per coefficient over all campaigns: intervals holding the truth, campaigns, sum of z^2.
    let mut per = [(0usize, 0usize, 0.0f64); 6];
    for (i, kind) in kinds().iter().enumerate() {
        let seeds = 500 + 10 * i as u64..504 + 10 * i as u64;
        for (k, (name, hits, n, rms_z)) in coverage(kind, &tracker_noise(), seeds, false).into_iter().enumerate() {
            eprintln!("kind {i} {name}: {hits}/{n}, RMS z {rms_z:.2}");
            per[k].0 += hits;
            per[k].1 += n;
            per[k].2 += rms_z * rms_z * n as f64;
        }
    }
    let (covered, total): (usize, usize) = per.iter().fold((0, 0), |a, p| (a.0 + p.0, a.1 + p.1));
    for (k, (hits, n, z2)) in per.iter().enumerate() {
        let name = glidelab::model::COEFFICIENT_NAMES[k];
        let rms_z = (z2 / *n as f64).sqrt();
        assert!(*hits >= 9, "{name}: {hits} of {n} intervals hold the truth");
        assert!(rms_z < 1.5, "{name}: errors of RMS {rms_z:.2} standard errors");
    }
    assert!(
        covered as f64 >= 0.85 * total as f64,
        "{covered} of {total} intervals hold the truth"
    );
}

#[test]
#[ignore]
fn coverage_study() {
    let n = env_count("COVERAGE_CAMPAIGNS", 10);
    // BODY=1 fits the added masses and the pitch damping too.
    let body = std::env::var("BODY").is_ok_and(|v| !v.is_empty());
    for (i, kind) in kinds().iter().enumerate() {
        for (name, hits, total, rms_z) in coverage(
            kind,
            &tracker_noise(),
            1000 + 100 * i as u64..1000 + 100 * i as u64 + n,
            body,
        ) {
            eprintln!(
                "kind {i} ({} wing, {} m tank) {name}: {hits}/{total} covered, RMS z {rms_z:.2}",
                kind.wing, kind.tank.depth_m
            );
        }
    }
}

/// A track mostly lost is refused with the trial named; a trial without a log (no pump or
/// actuator) is fitted with step controls at a fitted turn time, and says so.
#[test]
fn a_lost_track_is_refused_and_a_missing_log_gives_step_controls() {
    use glidelab::artifact::{Quality, TrackRow};
    let rows: Vec<TrackRow> = (0..300)
        .map(|k| TrackRow {
            frame: k,
            t_s: k as f64 / 30.0,
            x_m: Some(0.4),
            z_m: Some(0.04),
            pitch_deg: Some(-12.0),
            quality: if k % 3 == 0 { Quality::Ok } else { Quality::Lost },
            ..Default::default()
        })
        .collect();
    let e = TrialRecord::from_track(
        "half-lost",
        Controls {
            m0_kg: 0.02,
            rp1_m: 0.005,
        },
        &rows,
        None,
        None,
        0.25,
    )
    .unwrap_err()
    .chain();
    assert!(e.contains("half-lost") && e.contains("100 of 300 frames"), "{e}");

    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let no_log = RecordNoise {
        log_rate_hz: 0.0,
        exact_controls: false,
        position_sigma_m: 0.001,
        pitch_sigma_deg: 0.05,
        ..RecordNoise::none(30.0)
    };
    let data = records(&g, &shallow_tank(), &settings(), &Flow::still(), &no_log, 7);
    assert!(data
        .iter()
        .all(|r| r.schedule.is_step() && r.warnings.iter().any(|w| w.contains("step"))));
    let id = identify_trajectory(
        &prior(&truth, "large", false),
        "large",
        &data,
        vec![],
        &TrajectoryOptions {
            leave_one_out: false,
            ..Default::default()
        },
    )
    .unwrap();
    let t = id.trajectory.as_ref().unwrap();
    assert_eq!(t.trials.len(), 4, "{:?}", t.skipped);
    for tr in &t.trials {
        let turn = tr.turn_s.expect("a fitted turn time");
        assert!(tr.warnings.iter().any(|w| w.contains("step")), "{:?}", tr.warnings);
        assert!(
            turn > 5.0 && turn < tr.simulated.last().unwrap()[0],
            "{}: turn at {turn} s",
            tr.trial_id
        );
    }
}

/// One configuration of [`bias_study`]: the water, whether the fit gets the exact controls, and
/// the measurement noise.
struct BiasCase {
    name: &'static str,
    flow: Flow,
    exact_controls: bool,
    noisy: bool,
}

/// Where the trajectory method's errors come from: the demo's tank and sweep (large wing set,
/// 15 trials) simulated without video, one cause at a time (the water, the controls read from
/// the log, the measurement noise), `BIAS_SEEDS` campaigns each (default 3). Prints, per case and
/// coefficient, the mean error (relative for the four slopes and cd0, absolute for cl0 and cm0),
/// the mean error in standard errors, how many intervals held the truth, and the values dropped
/// as outliers. `BIAS_HELDOUT` set: the held-out 3 m campaign's glider and tank instead
/// (datasets/heldout-3m.toml: datasets/gliders/heldout-large.toml, 3 m deep, turning at 2.5 m, 25
/// frames/s).
#[test]
#[ignore]
fn bias_study() {
    let seeds = env_count("BIAS_SEEDS", 3);
    let only = std::env::var("BIAS_CASES").unwrap_or_default();
    let heldout = std::env::var("BIAS_HELDOUT").is_ok_and(|v| !v.is_empty());
    let truth = if heldout {
        glidelab::model::GliderFile::load(std::path::Path::new("datasets/gliders/heldout-large.toml")).unwrap()
    } else {
        truth_file()
    };
    let wing = std::env::var("BIAS_WING").unwrap_or("large".into());
    let wing: &'static str = if wing == "small" { "small" } else { "large" };
    let g = truth.glider(wing).unwrap();
    let want = truth.wings[wing].to_array();
    let (tank, fps) = if heldout {
        let tank = TankSpec {
            depth_m: 3.0,
            programmed_depth_m: 2.5,
            ..demo_tank()
        };
        (tank, 25.0)
    } else {
        (demo_tank(), 30.0)
    };
    let constant = Flow {
        mean_m_s: [0.002, -0.001],
        ..Flow::still()
    };
    let cases = [
        ("still", Flow::still()),
        ("constant", constant),
        ("wander4", Flow::wandering(0.0005)),
        (
            "wander20",
            Flow {
                time_s: 20.0,
                ..Flow::wandering(0.0005)
            },
        ),
        (
            "slowmean",
            Flow {
                mean_period_s: 60.0,
                ..constant
            },
        ),
    ];
    let mut all = Vec::new();
    for (name, flow) in cases {
        for exact_controls in [true, false] {
            for noisy in [false, true] {
                all.push(BiasCase {
                    name,
                    flow,
                    exact_controls,
                    noisy,
                });
            }
        }
    }
    for case in all
        .iter()
        .filter(|c| only.is_empty() || only.split(',').any(|o| o == c.name))
    {
        let noise = if case.noisy {
            RecordNoise {
                exact_controls: case.exact_controls,
                ..RecordNoise::tracker_like(fps)
            }
        } else {
            RecordNoise {
                exact_controls: case.exact_controls,
                ..RecordNoise::none(fps)
            }
        };
        let mut err = [0.0f64; 6];
        let mut z = [0.0f64; 6];
        let mut held = [0usize; 6];
        let mut zc = [0.0f64; 6];
        let mut outliers = 0;
        for seed in 0..seeds {
            let data = records(&g, &tank, &sweep(3), &case.flow, &noise, 7000 + seed);
            let opts = TrajectoryOptions {
                leave_one_out: false,
                filter: std::env::var("BIAS_FILTER").is_ok(),
                ..Default::default()
            };
            let id = identify_trajectory(&prior(&truth, wing, false), wing, &data, vec![], &opts).unwrap();
            let report = id.trajectory.as_ref().unwrap();
            outliers += report.outliers;
            for (k, c) in id.coefficients.iter().enumerate() {
                let e = c.value - want[k];
                err[k] += if want[k] == 0.0 { e } else { e / want[k] };
                z[k] += e / c.se;
                zc[k] += (e / report.crb_se[k]).powi(2);
                held[k] += usize::from(c.ci_low <= want[k] && want[k] <= c.ci_high);
            }
        }
        let n = seeds as f64;
        let cells: Vec<String> = (0..6)
            .map(|k| {
                let e = err[k] / n;
                let shown = if want[k] == 0.0 {
                    format!("{e:+.5}")
                } else {
                    format!("{:+.2}%", 100.0 * e)
                };
                format!(
                    "{} {shown} z{:+.1} crb-rms-z {:.1} {}/{seeds}",
                    glidelab::model::COEFFICIENT_NAMES[k],
                    z[k] / n,
                    (zc[k] / n).sqrt(),
                    held[k]
                )
            })
            .collect();
        eprintln!(
            "{:<9} {:<5} {:<5} | {} | outliers {:.0}",
            case.name,
            if case.exact_controls { "exact" } else { "log" },
            if case.noisy { "noisy" } else { "clean" },
            cells.join(" | "),
            outliers as f64 / n
        );
    }
}

/// One campaign of [`coverage_grid`]: a glider and wing set, a tank, the water and the log's rate,
/// drawn from the ranges.
struct GridCampaign {
    kind: Kind,
    flow: Flow,
    noise: RecordNoise,
    label: String,
}

/// The campaign of `seed`, drawn across the ranges the method was not tuned on: one of four
/// gliders (the reference's large and small wing sets, the held-out glider, the reference scaled
/// by 1.25 with its masses by the cube), a tank 1.5 to 3.2 m deep (6 to 8 m long), a random
/// current of 0.2 to 2 mm/s per axis with a correlation time of 1 to 20 s (both log-uniform) on a
/// constant one of up to 2 mm/s along and 1 mm/s down, a log at 5, 10 or 20 Hz; the demo's sweep,
/// twice (scaled with the glider).
fn grid_campaign(seed: u64) -> GridCampaign {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let reference = truth_file();
    let (truth, wing, scale, name): (_, _, f64, _) = match rng.gen_range(0..4) {
        0 => (reference, "large", 1.0, "reference large"),
        1 => (reference, "small", 1.0, "reference small"),
        2 => (
            glidelab::model::GliderFile::load(std::path::Path::new("datasets/gliders/heldout-large.toml")).unwrap(),
            "large",
            1.0,
            "held-out large",
        ),
        _ => {
            let mut scaled = reference.clone();
            scaled.body = glidelab::model::scale_glider(&reference.glider("large").unwrap(), 1.25).body;
            (scaled, "large", 1.25, "scaled 1.25 large")
        }
    };
    let depth = rng.gen_range(1.5..=3.2);
    let tank = TankSpec {
        length_m: rng.gen_range(6.0..=8.0),
        depth_m: depth,
        release_x_m: 0.4,
        programmed_depth_m: depth - 0.3,
    };
    let log_uniform = |rng: &mut ChaCha8Rng, a: f64, b: f64| (rng.gen_range(a.ln()..=b.ln())).exp();
    let flow = Flow {
        sigma_m_s: log_uniform(&mut rng, 0.0002, 0.002),
        time_s: log_uniform(&mut rng, 1.0, 20.0),
        mean_m_s: [rng.gen_range(-0.002..=0.002), rng.gen_range(-0.001..=0.001)],
        mean_period_s: 0.0,
    };
    let log_rate_hz = [5.0, 10.0, 20.0][rng.gen_range(0..3)];
    let controls = sweep(2)
        .iter()
        .map(|c| Controls {
            m0_kg: c.m0_kg * scale.powi(3),
            rp1_m: c.rp1_m * scale,
        })
        .collect();
    let label = format!(
        "{name}, {depth:.2} m tank, current {:.2} mm/s over {:.1} s on ({:+.1}, {:+.1}) mm/s, log {log_rate_hz} Hz",
        1e3 * flow.sigma_m_s,
        flow.time_s,
        1e3 * flow.mean_m_s[0],
        1e3 * flow.mean_m_s[1]
    );
    GridCampaign {
        kind: Kind {
            truth,
            wing,
            tank,
            controls,
        },
        flow,
        noise: RecordNoise {
            log_rate_hz,
            ..tracker_noise()
        },
        label,
    }
}

/// Per class of the random current's strength (below 0.6 mm/s, 0.6 to 1.2, above) and
/// coefficient: intervals holding the truth, intervals, sum of squared errors in standard errors.
type GridTally = Vec<[(usize, usize, f64); 6]>;

/// The trajectory method with the current model `current` on campaigns `seeds` of the grid
/// ([`grid_campaign`]), without video: tracker-like noise on the simulator's trajectories, the
/// log's controls. Prints each campaign's errors in standard errors; a campaign that cannot be
/// identified is printed and counted in the second value.
fn grid_coverage(seeds: impl IntoIterator<Item = u64>, current: CurrentModel) -> (GridTally, usize) {
    let mut per = vec![[(0usize, 0usize, 0.0f64); 6]; 3];
    let mut failed = 0;
    for seed in seeds {
        let c = grid_campaign(seed);
        let g = c.kind.truth.glider(c.kind.wing).unwrap();
        let want = c.kind.truth.wings[c.kind.wing].to_array();
        let data = records(&g, &c.kind.tank, &c.kind.controls, &c.flow, &c.noise, seed);
        let opts = TrajectoryOptions {
            leave_one_out: false,
            ..Default::default()
        };
        let prior = prior(&c.kind.truth, c.kind.wing, false);
        let id = match identify_current(&prior, c.kind.wing, &data, vec![], &opts, current) {
            Ok(id) => id,
            Err(e) => {
                eprintln!("campaign {seed} ({}): not identified: {}", c.label, e.chain());
                failed += 1;
                continue;
            }
        };
        let class = match c.flow.sigma_m_s {
            s if s < 0.0006 => 0,
            s if s <= 0.0012 => 1,
            _ => 2,
        };
        tally(&mut per[class], id.coefficients.iter(), &want);
        let z: Vec<String> = id
            .coefficients
            .iter()
            .zip(want)
            .map(|(co, w)| format!("{} {:+.1}", co.name, (co.value - w) / co.se))
            .collect();
        eprintln!("campaign {seed} ({}): z {}", c.label, z.join(", "));
    }
    (per, failed)
}

/// Per coefficient over the current classes `rows`: intervals holding the truth, intervals, RMS
/// error in standard errors.
fn grid_totals(rows: &[[(usize, usize, f64); 6]]) -> Vec<(usize, usize, f64)> {
    (0..6)
        .map(|k| {
            let (hits, total, z2) = rows
                .iter()
                .fold((0, 0, 0.0), |a, r| (a.0 + r[k].0, a.1 + r[k].1, a.2 + r[k].2));
            (hits, total, (z2 / total.max(1) as f64).sqrt())
        })
        .collect()
}

/// Prints [`grid_totals`] of `rows` as `what`.
fn show_grid(what: &str, rows: &[[(usize, usize, f64); 6]]) {
    let cells: Vec<String> = grid_totals(rows)
        .iter()
        .zip(glidelab::model::COEFFICIENT_NAMES)
        .map(|((hits, total, rms), name)| format!("{name} {hits}/{total} RMS z {rms:.2}"))
        .collect();
    eprintln!("{what}: {}", cells.join(", "));
}

/// The study behind [`the_filter_error_method_covers_the_grid`]: GRID_CAMPAIGNS (default 24)
/// campaigns of the grid from seed GRID_SEED (default 3000), output error or, with
/// CURRENT=random or averaged, the filter-error method or the two averaged; pooled and split by
/// the current's strength. Clock offsets are not drawn:
/// the records are on the video's clock already (the alignment is tested with the video, in
/// tests/batch.rs and on the held-out campaign).
#[test]
#[ignore]
fn coverage_grid() {
    let n = env_count("GRID_CAMPAIGNS", 24);
    let first = env_count("GRID_SEED", 3000);
    let current = match std::env::var("CURRENT").as_deref() {
        Ok("random") => CurrentModel::Random,
        Ok("averaged") => CurrentModel::Averaged,
        _ => CurrentModel::Constant,
    };
    let (per, failed) = grid_coverage(first..first + n, current);
    show_grid(&format!("all campaigns ({failed} not identified)"), &per);
    for (k, name) in [
        "current below 0.6 mm/s",
        "current 0.6 to 1.2 mm/s",
        "current above 1.2 mm/s",
    ]
    .iter()
    .enumerate()
    {
        show_grid(name, &per[k..=k]);
    }
}

/// The coverage over campaigns the method was not tuned on, without video: 48 campaigns
/// of the grid ([`grid_campaign`]: four gliders, tanks 1.5 to 3.2 m, random currents 0.2 to 2 mm/s
/// with correlation times 1 to 20 s on constant ones, logs at 5 to 20 Hz), fitted by the
/// filter-error method. Every campaign is identified; pooled, 266 to 286 of the 288 intervals
/// hold the truth (fewer has a chance of 1.9 % under 95 % coverage, binomially; more, 5e-5); every
/// coefficient at least 42 of 48 (fewer: 0.9 %), with an RMS error below 1.3 standard errors (a
/// 10-trial jackknife's t with 9 dof alone gives 1.13). Measured: 285 of 288; per coefficient 47
/// to 48 of 48, RMS 0.89 to 1.11 (with the delete-one-trial jackknife alone, before the one over
/// settings: 277, 45 to 48, RMS 1.00 to 1.21; seeds 3000 on: 141 of 144, RMS 0.89 to 1.03; 4000
/// on: 136 of 144, RMS 0.97 to 1.44, so 24 campaigns are too few for the RMS). Output error on the first 24
/// holds 128 of 144, cl0 19 of 24, with RMS errors up to 1.60 (`coverage_grid`). About 7 minutes.
#[test]
fn the_filter_error_method_covers_the_grid() {
    let (per, failed) = grid_coverage((3000..3024).chain(4000..4024), CurrentModel::Random);
    show_grid("filter-error method, 48 campaigns", &per);
    assert_eq!(failed, 0, "every campaign is identified");
    let totals = grid_totals(&per);
    let (covered, total) = totals.iter().fold((0, 0), |a, t| (a.0 + t.0, a.1 + t.1));
    for ((hits, n, rms), name) in totals.iter().zip(glidelab::model::COEFFICIENT_NAMES) {
        assert!(*hits >= 42, "{name}: {hits} of {n} intervals hold the truth");
        assert!(*rms < 1.3, "{name}: errors of RMS {rms:.2} standard errors");
    }
    assert!(
        (266..=286).contains(&covered),
        "{covered} of {total} intervals hold the truth"
    );
}

/// The default result, the two current models averaged, over 12 campaigns of the grid that no
/// part of the method was tuned or looked at on (seeds 5000 on): every campaign identified, at
/// least 65 of the 72 intervals holding the truth (fewer has a chance of 2.7 % under 95 %
/// coverage, binomially, as if the 72 were independent) and every coefficient's RMS error below
/// 1.3 standard errors (the bar). Without video the average is conservative (seeds 3000
/// on: 144 of 144, RMS 0.57 to 0.70, where the filter-error method alone holds 141 of 144), so
/// only too narrow intervals fail it. Measured: 72 of 72, RMS 0.45 to 0.63 (0.50 to 0.66 with the
/// delete-one-trial jackknife alone). About 4 minutes.
#[test]
fn the_averaged_current_models_cover_the_grid() {
    let (per, failed) = grid_coverage(5000..5012, CurrentModel::Averaged);
    show_grid("the two current models averaged, 12 campaigns", &per);
    assert_eq!(failed, 0, "every campaign is identified");
    let totals = grid_totals(&per);
    let covered: usize = totals.iter().map(|t| t.0).sum();
    for ((hits, n, rms), name) in totals.iter().zip(glidelab::model::COEFFICIENT_NAMES) {
        assert!(
            *rms < 1.3,
            "{name}: errors of RMS {rms:.2} standard errors ({hits} of {n} held)"
        );
    }
    assert!(covered >= 65, "{covered} of 72 intervals hold the truth");
}

/// Frames nearer the surface than a quarter of the body length are no measurement (the glider's
/// reflection touches its silhouette there): no video value of a record comes from them, the
/// log's depth and pitch from the held glider on are kept, and a track that never leaves the
/// surface is refused with the trial named.
#[test]
fn frames_near_the_surface_are_left_out_and_the_log_kept() {
    use glidelab::identify::trajectory::Channel;
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let quarter = 0.25 * g.body.length_m;
    let data = records(
        &g,
        &shallow_tank(),
        &settings()[..1],
        &Flow::still(),
        &tracker_noise(),
        3,
    );
    let rec = &data[0];
    let video = |o: &&glidelab::identify::trajectory::Obs| matches!(o.channel, Channel::X | Channel::Z);
    let shallowest = rec
        .obs
        .iter()
        .filter(|o| o.channel == Channel::Z)
        .map(|o| o.value)
        .fold(f64::INFINITY, f64::min);
    assert!(shallowest >= quarter, "a video depth of {shallowest} m is kept");
    let first_video = rec.obs.iter().find(video).unwrap().t_s;
    let first_log = rec.obs.iter().find(|o| o.channel == Channel::LogDepth).unwrap().t_s;
    assert!(
        first_log < 1.0 && first_video > first_log + 1.0,
        "log from {first_log} s, video from {first_video} s"
    );

    use glidelab::artifact::{Quality, TrackRow};
    let rows: Vec<TrackRow> = (0..300)
        .map(|k| TrackRow {
            frame: k,
            t_s: k as f64 / 30.0,
            x_m: Some(0.4 + 0.001 * k as f64),
            z_m: Some(0.04 + 0.0002 * k as f64),
            pitch_deg: Some(-15.0),
            quality: Quality::Ok,
            ..Default::default()
        })
        .collect();
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.005,
    };
    let err = TrialRecord::from_track("skimmer", c, &rows, None, None, 0.5 * g.body.length_m).unwrap_err();
    let text = err.chain();
    assert!(text.contains("skimmer") && text.contains("deeper than"), "{text}");
}

/// The filter-error method (`filter`) on trials carried by a wandering current (0.5 mm/s, 4 s,
/// the demo's) with the exact controls and no measurement noise: the current is a random
/// process, the constant current per trial of output error only its mean, so output error is off
/// (0.08 to 0.15 %, cl0 by 0.0003) where the filter comes back to the truth within 0.006 % (the
/// test asks 0.05 %, cl0 within 0.0001), its process's intensity and correlation time estimated. (With the
/// log's controls both are off through the turn: the simulated log stamps the actuator 2 to 4 ms
/// late, docs/validation.md.)
#[test]
fn the_filter_follows_a_wandering_current() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let tank = demo_tank();
    let data = records(
        &g,
        &tank,
        &sweep(2),
        &Flow::wandering(0.0005),
        &RecordNoise::none(30.0),
        7000,
    );
    let want = truth.wings["large"].to_array();
    let fit = |filter: bool| {
        let opts = TrajectoryOptions {
            leave_one_out: false,
            filter,
            ..Default::default()
        };
        identify_trajectory(&prior(&truth, "large", false), "large", &data, vec![], &opts).unwrap()
    };
    let error = |id: &Identification, k: usize| {
        let e = id.coefficients[k].value - want[k];
        if want[k] == 0.0 {
            e
        } else {
            e / want[k]
        }
    };
    let (filtered, output) = (fit(true), fit(false));
    for k in 0..6 {
        let bound = match k {
            2 => 1e-4,
            4 => 2e-5,
            _ => 5e-4,
        };
        let (ef, eo) = (error(&filtered, k), error(&output, k));
        eprintln!(
            "{}: filter {ef:+.2e}, output error {eo:+.2e}",
            filtered.coefficients[k].name
        );
        assert!(ef.abs() < bound, "{}: {ef:+.2e}", filtered.coefficients[k].name);
    }
    assert!(error(&output, 2).abs() > 3.0 * error(&filtered, 2).abs());
}

/// `rec` as a camera whose calibrated plane is turned by `roll` (rad) and `scale` too large
/// about the tank's origin, and a tracker whose pitch reads `offset` (rad) high, would record it;
/// the log's depth then shifted to the video's on average, as the batch's clock alignment does.
fn through_chain(rec: &TrialRecord, roll: f64, scale: f64, offset: f64) -> TrialRecord {
    use glidelab::identify::trajectory::{Channel, Obs};
    let mut out = rec.clone();
    let (sin, cos) = roll.sin_cos();
    let at = |t: f64, c: Channel| rec.obs.iter().find(|o| o.t_s == t && o.channel == c).map(|o| o.value);
    for o in out.obs.iter_mut() {
        let (x, z) = (at(o.t_s, Channel::X), at(o.t_s, Channel::Z));
        o.value = match (o.channel, x, z) {
            (Channel::X, Some(x), Some(z)) => (1.0 + scale) * (x * cos + z * sin),
            (Channel::Z, Some(x), Some(z)) => (1.0 + scale) * (z * cos - x * sin),
            (Channel::Pitch, ..) => o.value + roll + offset,
            _ => o.value,
        };
    }
    // The alignment's depth bias: the mean of the log's depth less the video's nearest frame's.
    let video: Vec<&Obs> = out.obs.iter().filter(|o| o.channel == Channel::Z).collect();
    let nearest = |t: f64| {
        video
            .iter()
            .min_by(|a, b| (a.t_s - t).abs().total_cmp(&(b.t_s - t).abs()))
            .map(|o| o.value)
            .unwrap()
    };
    let diffs: Vec<f64> = out
        .obs
        .iter()
        .filter(|o| o.channel == Channel::LogDepth)
        .map(|o| o.value - nearest(o.t_s))
        .collect();
    let bias = diffs.iter().sum::<f64>() / diffs.len() as f64;
    for o in out.obs.iter_mut().filter(|o| o.channel == Channel::LogDepth) {
        o.value -= bias;
    }
    out
}

/// The reference glider's large wing set in still water, as the tests of the measurement's
/// systematic errors take it: its true coefficients, a lab's prior, and the records of `seed`'s
/// campaign (the demo's tank, the demo's sweep twice, tracker-like noise).
fn still_demo_sweep(seed: u64) -> ([f64; 6], glidelab::model::GliderFile, Vec<TrialRecord>) {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let data = records(&g, &demo_tank(), &sweep(2), &Flow::still(), &tracker_noise(), seed);
    (truth.wings["large"].to_array(), prior(&truth, "large", false), data)
}

/// A camera turned by 0.2 deg with its plane 0.3 % too large and a tracker reading pitch 0.2 deg
/// high, in still water with tracker-like noise: with the measurement chain fitted against the
/// log (the default) its three errors come back within 3 standard errors and the coefficients
/// stay within 3 of theirs; held at zero, the same records put a coefficient more than 5 off.
#[test]
fn the_measurement_chain_is_found_against_the_log() {
    let (want, prior, made) = still_demo_sweep(8100);
    let (roll, scale, offset) = (0.2f64.to_radians(), 0.003, 0.2f64.to_radians());
    let data: Vec<TrialRecord> = made.iter().map(|r| through_chain(r, roll, scale, offset)).collect();
    let fit = |chain: bool| {
        let opts = TrajectoryOptions {
            leave_one_out: false,
            chain,
            ..Default::default()
        };
        identify_trajectory(&prior, "large", &data, vec![], &opts).unwrap()
    };
    let worst = |id: &Identification| {
        id.coefficients
            .iter()
            .zip(want)
            .map(|(c, w)| ((c.value - w) / c.se).abs())
            .fold(0.0, f64::max)
    };
    let with = fit(true);
    let chain = &with.trajectory.as_ref().unwrap().chain;
    for (c, w) in chain.iter().zip([scale, roll, offset]) {
        eprintln!("{}: {:.3e} +- {:.1e} (made {w:.3e})", c.name, c.value, c.se);
        assert!(
            c.fitted && ((c.value - w) / c.se).abs() < 3.0,
            "{}: {} against {w}",
            c.name,
            c.value
        );
    }
    let without = fit(false);
    eprintln!(
        "worst coefficient error: {:.1} se with the chain, {:.1} se without",
        worst(&with),
        worst(&without)
    );
    assert!(worst(&with) < 3.0);
    assert!(worst(&without) > 5.0);
}

/// The averaged result says where the water is still: without a current (the trials then agree so
/// closely that the errors the tracker makes alike in every trial can be the larger part) its
/// notes say so, and with the demo's wandering 0.5 mm/s they do not. The same tracker-like noise
/// and log in both, the settings of the demo's sweep.
#[test]
fn still_water_is_noted() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let opts = TrajectoryOptions {
        leave_one_out: false,
        ..Default::default()
    };
    let notes = |flow: &Flow| {
        let data = records(&g, &demo_tank(), &sweep(1), flow, &tracker_noise(), 7100);
        let prior = prior(&truth, "large", false);
        let id = identify_current(&prior, "large", &data, vec![], &opts, CurrentModel::Averaged).unwrap();
        let water = id.trajectory.as_ref().unwrap().random_current.unwrap();
        (id.notes, water.sigma_mm_s * water.time_s)
    };
    let (still, moved) = notes(&Flow::still());
    assert!(
        still.iter().any(|n| n.starts_with("still water")),
        "moved {moved} mm: {still:?}"
    );
    let (wandering, moved) = notes(&Flow::wandering(0.0005));
    assert!(
        !wandering.iter().any(|n| n.starts_with("still water")),
        "moved {moved} mm: {wandering:?}"
    );
    assert!(
        moved > 0.2,
        "the demo's current moves the glider {moved} mm over its correlation time"
    );
}

/// The glide plane's calibration in the intervals (the trajectory module's `plane`), against a
/// miscalibrated plane: still-water campaigns (the reference glider's large wing set in the
/// demo's tank, the demo's sweep twice, tracker-like noise) seen through a plane pose drawn at
/// random from a covariance twice heldout-3m's in standard deviation, so that the plane's error
/// is the larger part, then fitted through the drawn pose with that covariance (output error).
/// The truth is the simulator's; the miscalibration is `remapped`'s geometry, whose unit tests
/// check it against known answers. At least 85 % of the intervals hold the truth (fewer has a
/// chance under 0.5 % at 95 % coverage, binomially), with an RMS error below 1.3 standard
/// errors, and the jackknife's intervals alone (the plane's variance taken out) hold a quarter
/// fewer. Measured on the 8 campaigns: 48 of 48, RMS 0.83 (the jackknife's t on 4 dof errs wide
/// where the plane is most of the variance), the jackknife alone 33 (RMS 0.88 and 28 with the
/// delete-one-trial jackknife alone, before the one over settings). About a minute.
#[test]
fn the_plane_in_the_intervals_covers_a_miscalibrated_plane() {
    use glidelab::camera::PlanePose;
    use glidelab::identify::trajectory::{remapped, PlaneUncertainty};
    use rand_distr::{Distribution, Normal};
    let plane = PlanePose {
        rvec: [-0.0175664, 0.0261030, 0.0084975],
        tvec: [-2.886692, -1.423707, 2.700335],
    };
    let sd = [4.0e-4, 2.4e-4, 4.0e-5, 6.0e-5, 1.1e-4, 9.0e-4];
    let mut covariance = [[0.0; 6]; 6];
    for (i, s) in sd.iter().enumerate() {
        covariance[i][i] = s * s;
    }
    let (mut with, mut without, mut n, mut z2) = (0, 0, 0, 0.0);
    let campaigns = env_count("PLANE_CAMPAIGNS", 8);
    for seed in 0..campaigns {
        let (want, prior, data) = still_demo_sweep(7000 + seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).unwrap();
        let mut drawn = plane;
        for (i, s) in sd.iter().enumerate() {
            let d = s * unit.sample(&mut rng);
            if i < 3 {
                drawn.rvec[i] += d;
            } else {
                drawn.tvec[i - 3] += d;
            }
        }
        let seen: Vec<TrialRecord> = data.iter().map(|r| remapped(r, &plane, &drawn)).collect();
        let opts = TrajectoryOptions {
            leave_one_out: false,
            plane: Some(PlaneUncertainty {
                pose: drawn,
                covariance,
            }),
            ..Default::default()
        };
        let id = identify_current(&prior, "large", &seen, vec![], &opts, CurrentModel::Constant).unwrap();
        let plane_se = &id.trajectory.as_ref().unwrap().plane_se;
        let mut z = Vec::new();
        for (k, c) in id.coefficients.iter().enumerate() {
            let p = plane_se[id.fitted.iter().position(|f| *f == c.name).unwrap()];
            let q = (c.ci_high - c.value) / c.se;
            let jackknife = (c.se * c.se - p * p).max(0.0).sqrt();
            let e = (c.value - want[k]).abs();
            with += usize::from(e <= q * c.se);
            z2 += (e / c.se).powi(2);
            without += usize::from(e <= q * jackknife);
            n += 1;
            z.push(format!("{} {:.1} ({:.1} without)", c.name, e / c.se, e / jackknife));
        }
        eprintln!("campaign {seed}: errors in standard errors {}", z.join(", "));
    }
    let rms = (z2 / n as f64).sqrt();
    eprintln!(
        "with the plane {with} of {n} intervals hold the truth (RMS error {rms:.2}), the jackknife alone {without}"
    );
    assert!(
        with * 100 >= 85 * n,
        "{with} of {n} intervals with the plane hold the truth"
    );
    assert!(rms < 1.3, "errors of RMS {rms:.2} standard errors");
    assert!(
        without + n / 4 <= with,
        "the jackknife alone holds {without} of {n}, with the plane {with}"
    );
}

/// Repeats of a setting share the tracker's errors (they fly the same path past the same pixels),
/// here where the truth is known: 8 still-water campaigns without video (the reference glider's
/// large wing set in the demo's tank, the demo's sweep twice, tracker-like noise), each setting's
/// tracked pitch off by its own error drawn with a standard deviation of 0.1 deg, the same for
/// both repeats, fitted by output error. The jackknife over settings (the default) is compared with
/// the one over trials alone (`over_settings: false`): over settings at least 85 % of the
/// intervals must hold the truth and the errors' RMS be below 1.3 standard errors, and over trials
/// the RMS must be at least 1.4 times that (the error is then large enough to matter). Measured:
/// 48 of 48 (RMS 0.67) over settings, 43 of 48 (RMS 1.30) over trials; on seeds 7300 on
/// (`SHARED_SEED`), 48 of 48 (1.22) and 34 (2.13). About 35 s.
#[test]
fn the_jackknife_over_settings_covers_an_error_the_repeats_share() {
    use glidelab::identify::trajectory::Channel;
    use rand_distr::{Distribution, Normal};
    let shared = Normal::new(0.0, 0.1f64.to_radians()).unwrap();
    let (mut by_setting, mut by_trial, mut n, mut z2, mut z2_trial) = (0, 0, 0, 0.0, 0.0);
    let (campaigns, first) = (env_count("SHARED_CAMPAIGNS", 8), env_count("SHARED_SEED", 7100));
    for seed in 0..campaigns {
        let (want, prior, mut data) = still_demo_sweep(first + seed);
        let mut rng = ChaCha8Rng::seed_from_u64(first + seed);
        let errors: Vec<f64> = (0..sweep(1).len()).map(|_| shared.sample(&mut rng)).collect();
        for (i, rec) in data.iter_mut().enumerate() {
            // sweep(2) lists each setting's two repeats together.
            let e = errors[i / 2];
            rec.obs
                .iter_mut()
                .filter(|o| o.channel == Channel::Pitch)
                .for_each(|o| o.value += e);
        }
        let fit = |over_settings: bool| {
            let opts = TrajectoryOptions {
                leave_one_out: false,
                over_settings,
                ..Default::default()
            };
            identify_current(&prior, "large", &data, vec![], &opts, CurrentModel::Constant).unwrap()
        };
        let (a, b) = (fit(true), fit(false));
        assert!(
            a.interval_method.contains("delete-one-setting"),
            "{}",
            a.interval_method
        );
        assert!(
            b.interval_method.starts_with("delete-one-trial"),
            "{}",
            b.interval_method
        );
        let mut z = Vec::new();
        for (k, (c, d)) in a.coefficients.iter().zip(&b.coefficients).enumerate() {
            by_setting += usize::from(c.ci_low <= want[k] && want[k] <= c.ci_high);
            by_trial += usize::from(d.ci_low <= want[k] && want[k] <= d.ci_high);
            z2 += ((c.value - want[k]) / c.se).powi(2);
            z2_trial += ((d.value - want[k]) / d.se).powi(2);
            n += 1;
            z.push(format!(
                "{} {:.1} ({:.1} over trials)",
                c.name,
                (c.value - want[k]) / c.se,
                (d.value - want[k]) / d.se
            ));
        }
        eprintln!("campaign {seed}: errors in standard errors {}", z.join(", "));
    }
    let (rms, rms_trial) = ((z2 / n as f64).sqrt(), (z2_trial / n as f64).sqrt());
    eprintln!(
        "over settings {by_setting} of {n} intervals hold the truth (RMS error {rms:.2}), over trials \
         {by_trial} ({rms_trial:.2})"
    );
    assert!(
        by_setting * 100 >= 85 * n,
        "{by_setting} of {n} intervals over settings hold the truth"
    );
    assert!(rms < 1.3, "errors of RMS {rms:.2} standard errors over settings");
    assert!(
        rms_trial > 1.4 * rms,
        "errors of RMS {rms_trial:.2} standard errors over trials, {rms:.2} over settings"
    );
}

/// Two settings repeated three times each: too few settings for the jackknife over them, so the
/// intervals are the trial jackknife's and the result says what they leave out.
#[test]
fn too_few_settings_leave_the_trial_jackknife_and_say_so() {
    let truth = truth_file();
    let g = truth.glider("large").unwrap();
    let two: Vec<Controls> = sweep(3).into_iter().take(6).collect();
    assert_eq!(
        two.iter().filter(|c| **c == two[0]).count(),
        3,
        "three repeats of the first setting"
    );
    let data = records(&g, &demo_tank(), &two, &Flow::wandering(0.0005), &tracker_noise(), 7400);
    let opts = TrajectoryOptions {
        leave_one_out: false,
        ..Default::default()
    };
    let id = identify_current(
        &prior(&truth, "large", false),
        "large",
        &data,
        vec![],
        &opts,
        CurrentModel::Constant,
    )
    .unwrap();
    assert!(
        id.interval_method
            .starts_with("delete-one-trial jackknife over 6 trials"),
        "{}",
        id.interval_method
    );
    assert!(
        id.notes.iter().any(|n| n.starts_with("2 settings, fewer than the 3")),
        "{:?}",
        id.notes
    );
}
