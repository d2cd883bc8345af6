//! The steady method on campaigns whose glides settle only partly, without video: each trial
//! simulated by the campaign simulator, sampled as the tracker and the log would record it,
//! segmented by the segment stage and identified from its steady segments, as `glidelab run`
//! does. Its 95 % intervals must hold the truth as often as they claim.

use std::path::Path;

use glidelab::artifact::SegmentRow;
use glidelab::identify::trajectory::TrialRecord;
use glidelab::identify::{identify_from_segments, IdentifyOptions, PitchSource, SteadyInput};
use glidelab::model::{Controls, COEFFICIENT_NAMES};
use glidelab::synth::spec::TankSpec;

mod common;
use common::simulated::{env_count, prior, steady_campaign, sweep, tally, truth_file, Kind};

/// Campaigns where some glides settle and some do not: both wing sets in the demo's 3.2 m tank,
/// the large set in a 2.6 m tank, and the reference glider scaled up by a quarter in a 3 m tank.
fn kinds() -> Vec<Kind> {
    let reference = truth_file();
    let mut scaled = reference.clone();
    scaled.body = glidelab::model::scale_glider(&reference.glider("large").unwrap(), 1.25).body;
    let l3 = 1.25f64.powi(3);
    let demo = TankSpec {
        length_m: 6.0,
        depth_m: 3.2,
        release_x_m: 0.4,
        programmed_depth_m: 2.7,
    };
    vec![
        Kind {
            truth: reference.clone(),
            wing: "small",
            tank: demo,
            controls: sweep(3),
        },
        Kind {
            truth: reference.clone(),
            wing: "large",
            tank: demo,
            controls: sweep(3),
        },
        Kind {
            truth: reference,
            wing: "large",
            tank: TankSpec {
                length_m: 7.0,
                depth_m: 2.6,
                release_x_m: 0.4,
                programmed_depth_m: 2.2,
            },
            controls: sweep(3),
        },
        Kind {
            truth: scaled,
            wing: "large",
            tank: TankSpec {
                length_m: 9.0,
                depth_m: 3.0,
                release_x_m: 0.5,
                programmed_depth_m: 2.6,
            },
            controls: sweep(3)
                .iter()
                .map(|c| Controls {
                    m0_kg: c.m0_kg * l3,
                    rp1_m: c.rp1_m * 1.25,
                })
                .collect(),
        },
    ]
}

/// One simulated campaign of `kind` as the steady method sees it (currents FLOW, default the demo's).
fn campaign(kind: &Kind, seed: u64) -> (Vec<SegmentRow>, Vec<TrialRecord>) {
    let flow: f64 = std::env::var("FLOW")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0005);
    steady_campaign(kind, &kind.controls, flow, seed, "t")
}

/// Per coefficient over campaigns of `kind` with `seeds`: (intervals holding the truth,
/// campaigns, sum of squared errors in standard errors); `corrected` for the approach correction
/// (as `glidelab run` does), else the segments as they are.
fn coverage(kind: &Kind, seeds: std::ops::Range<u64>, corrected: bool) -> Vec<(usize, usize, f64)> {
    let want = kind.truth.wings[kind.wing].to_array();
    let mut per = vec![(0, 0, 0.0); 6];
    let opts = IdentifyOptions {
        leave_one_out: false,
        ..Default::default()
    };
    for seed in seeds {
        let (rows, records) = campaign(kind, seed);
        let input = SteadyInput {
            path: Path::new("segments.csv"),
            rows: &rows,
            pitch: PitchSource::Any,
            records: if corrected { &records } else { &[] },
        };
        let steady = rows.iter().filter(|r| r.steady).count();
        let Ok(id) = identify_from_segments(&input, &prior(&kind.truth, kind.wing, false), kind.wing, &opts) else {
            eprintln!("seed {seed}: {steady} steady segments, not identifiable");
            continue;
        };
        eprintln!(
            "seed {seed}: {steady} steady segments: {}",
            id.coefficients
                .iter()
                .zip(want)
                .map(|(c, w)| format!(
                    "{} {:+.1}%/{:.1}se",
                    c.name,
                    100.0 * (c.value / w - 1.0),
                    (c.value - w) / c.se
                ))
                .collect::<Vec<_>>()
                .join(", ")
        );
        tally(&mut per, id.coefficients.iter(), &want);
    }
    per
}

/// The steady method's 95 % intervals over 20 seeded campaigns of four kinds whose glides settle
/// only partly, segments corrected for the approach as `glidelab run` does: pooled coverage of at
/// least 88 % (95 % coverage gives fewer than 106 of 120 with probability 2e-4), none of the
/// coefficients below 16 of 20, errors of RMS below 1.6 standard errors. Without the correction
/// cd0's intervals hold the truth in 18 of 80 such campaigns (steady_coverage_study, PLAIN=1).
#[test]
fn steady_intervals_cover_the_truth_on_campaigns_that_settle_partly() {
    let mut pooled = [(0, 0, 0.0); 6];
    for (i, kind) in kinds().iter().enumerate() {
        let seeds = 7000 + 10 * i as u64..7005 + 10 * i as u64;
        for (k, (hits, n, z2)) in coverage(kind, seeds, true).into_iter().enumerate() {
            eprintln!(
                "kind {i} {}: {hits}/{n}, RMS z {:.2}",
                COEFFICIENT_NAMES[k],
                (z2 / n as f64).sqrt()
            );
            pooled[k].0 += hits;
            pooled[k].1 += n;
            pooled[k].2 += z2;
        }
    }
    let (covered, total) = pooled.iter().fold((0, 0), |a, p| (a.0 + p.0, a.1 + p.1));
    assert_eq!(total, 120, "every campaign identified");
    for (k, (hits, n, z2)) in pooled.iter().enumerate() {
        let rms_z = (z2 / *n as f64).sqrt();
        assert!(
            *hits >= 16,
            "{}: {hits} of {n} intervals hold the truth",
            COEFFICIENT_NAMES[k]
        );
        assert!(
            rms_z < 1.6,
            "{}: errors of RMS {rms_z:.2} standard errors",
            COEFFICIENT_NAMES[k]
        );
    }
    assert!(
        covered * 100 >= 88 * total,
        "{covered} of {total} intervals hold the truth"
    );
}

/// The study behind the test, over more campaigns: COVERAGE_CAMPAIGNS per kind (default 20),
/// FLOW the currents' sigma (m/s, default the demo's 0.0005), PLAIN=1 for the segments as they are.
#[test]
#[ignore]
fn steady_coverage_study() {
    let n = env_count("COVERAGE_CAMPAIGNS", 20);
    let corrected = !std::env::var("PLAIN").is_ok_and(|v| !v.is_empty());
    for (i, kind) in kinds().iter().enumerate() {
        let per = coverage(kind, 2000 + 100 * i as u64..2000 + 100 * i as u64 + n, corrected);
        for (k, (hits, total, z2)) in per.iter().enumerate() {
            eprintln!(
                "kind {i} ({} wing, {} m tank) {}: {hits}/{total} covered, RMS z {:.2}",
                kind.wing,
                kind.tank.depth_m,
                COEFFICIENT_NAMES[k],
                (z2 / *total as f64).sqrt()
            );
        }
    }
}
