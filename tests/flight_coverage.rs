//! The flight fit's intervals on simulated dives with known truth, through water that moves up and
//! down (a Gauss-Markov vertical velocity with a correlation time, as internal waves do): the
//! delete-one-dive jackknife's 95 % intervals must hold the truth in 90 to 99 % of the campaigns
//! for every fitted parameter, and the least-squares intervals, which count every sample as
//! independent, are shown to be the ones that do not.
//!
//! The simulator (`flight::simulate`) flies the steady glide by Euler steps of the depth, through
//! its own current process, and logs with its own noise; the fit knows neither the current nor its
//! correlation time, and starts 20 % off in Cd0 (50 g off in mass, half the compressibility).

use glidelab::flight::fit::{FitOptions, Parameter, Weighting};
use glidelab::flight::fly::ModelKind;
use glidelab::flight::mask::MaskOptions;
use glidelab::flight::simulate::{simulate, DiveSpec};
use glidelab::flight::{fly_log, FlightRequest};
use glidelab::model::FlightGlider;

/// Campaigns per case: 200 puts the 90 and 99 % bounds 2.9 binomial standard errors below and 1.3
/// above a true 95 %.
const CAMPAIGNS: u64 = 200;

/// A Slocum-like glider (gliderflight's example), ballasted near neutral in the simulator's water.
fn truth() -> FlightGlider {
    let text = std::fs::read_to_string("datasets/flight/slocum-comet.toml").unwrap();
    let mut g: FlightGlider = toml::from_str(&text).unwrap();
    g.wing.cd0 = 0.15;
    g.hull.mass_kg = 70.02;
    g
}

fn request(parameters: Vec<Parameter>) -> FlightRequest {
    FlightRequest {
        inputs: Vec::new(),
        glider: None,
        columns: None,
        wing: None,
        reference_density: None,
        buoyancy: None,
        fit: FitOptions {
            parameters,
            kind: ModelKind::Steady,
            weighting: Weighting::Noise,
            use_speed: false,
        },
        masks: MaskOptions::default(),
    }
}

/// How often one parameter's intervals held the truth.
#[derive(Debug, Default)]
struct Held {
    name: String,
    /// The jackknife's 95 % interval.
    jackknife: usize,
    /// The least-squares one (1.96 of its standard error); not counted for the dive biases.
    white: usize,
    /// Intervals counted.
    count: usize,
}

/// For each fitted parameter and for the dives' volume biases, how often the intervals of
/// `CAMPAIGNS` simulated campaigns held the truth.
fn coverage(spec: &DiveSpec, parameters: Vec<Parameter>) -> Vec<Held> {
    let g = truth();
    // The fit starts off in what it fits, and knows the rest.
    let mut start = g;
    start.wing.cd0 *= 1.2;
    if parameters.contains(&Parameter::Mass) {
        start.hull.mass_kg -= 0.05;
    }
    if parameters.contains(&Parameter::Compressibility) {
        start.hull.compressibility_per_pa *= 0.5;
    }
    let req = request(parameters);
    let mut held: Vec<Held> = Vec::new();
    let mut count = |name: &str, inside: bool, white: bool| {
        let k = held.iter().position(|h| h.name == name).unwrap_or_else(|| {
            held.push(Held {
                name: name.to_string(),
                ..Held::default()
            });
            held.len() - 1
        });
        held[k].jackknife += inside as usize;
        held[k].white += white as usize;
        held[k].count += 1;
    };
    for seed in 0..CAMPAIGNS {
        let (raw, biases) = simulate(&g, spec, seed).unwrap();
        let out = fly_log(&req, raw, start).unwrap();
        let r = &out.report;
        for e in r.parameters.iter().filter(|e| e.fitted) {
            let t = match e.name.as_str() {
                "cd0" => g.wing.cd0,
                "mass" => g.hull.mass_kg,
                "compressibility" => g.hull.compressibility_per_pa,
                other => panic!("no truth for {other}"),
            };
            assert!(e.se.is_finite() && e.se > 0.0, "{}: se {}", e.name, e.se);
            count(
                &e.name,
                e.ci_low <= t && t <= e.ci_high,
                (e.value - t).abs() <= 1.96 * e.se_white,
            );
        }
        assert_eq!(r.volume_biases.len(), biases.len().min(r.volume_biases.len()));
        for (b, t) in r.volume_biases.iter().zip(&biases) {
            count("volume_bias", b.ci_low_m3 <= *t && *t <= b.ci_high_m3, false);
        }
    }
    for h in &held {
        println!(
            "{}: jackknife {} / {}, least squares {}",
            h.name, h.jackknife, h.count, h.white
        );
    }
    held
}

/// Every interval's coverage within 90 to 99 %.
fn assert_honest(held: &[Held], expected: &[&str]) {
    let names: Vec<&str> = held.iter().map(|h| h.name.as_str()).collect();
    assert_eq!(names, expected);
    for h in held {
        let share = h.jackknife as f64 / h.count as f64;
        assert!(
            (0.90..=0.99).contains(&share),
            "{}: {:.1} % of intervals hold the truth",
            h.name,
            100.0 * share
        );
    }
}

#[test]
fn jackknife_intervals_hold_through_slow_and_fast_internal_waves() {
    for tau in [60.0, 300.0] {
        let spec = DiveSpec {
            current_time_s: tau,
            ..DiveSpec::sea()
        };
        let held = coverage(&spec, vec![Parameter::Cd0, Parameter::Mass]);
        assert_honest(&held, &["cd0", "mass"]);
        // Least squares takes a minute-long wave's thousands of samples as independent: its
        // intervals miss most of the time.
        for h in &held {
            assert!(
                h.white < h.count / 2,
                "{}: least squares held {} / {}",
                h.name,
                h.white,
                h.count
            );
        }
    }
}

#[test]
fn dive_volume_biases_and_compressibility_hold_on_deeper_dives() {
    // Seaglider-like: each dive's buoyancy engine off by its own tens of cm^3, 300 m deep, and the
    // hull's compressibility fitted with the drag.
    let spec = DiveSpec {
        depth_m: 300.0,
        sample_s: 5.0,
        bias_sd_m3: 30e-6,
        current_time_s: 120.0,
        ..DiveSpec::sea()
    };
    let held = coverage(
        &spec,
        vec![Parameter::Cd0, Parameter::Compressibility, Parameter::VolumeBias],
    );
    assert_honest(&held, &["cd0", "compressibility", "volume_bias"]);
}

#[test]
fn dive_volume_biases_hold_when_the_waves_are_long_against_the_dive() {
    // Seven-minute waves of 2 cm/s on dives of about half an hour (four correlation times a
    // dive), sampled every 2 s: the hardest case for a dive's own interval.
    let spec = DiveSpec {
        depth_m: 200.0,
        sample_s: 2.0,
        bias_sd_m3: 40e-6,
        pumped_m3: 600e-6,
        current_time_s: 400.0,
        current_sd_m_s: 0.02,
        ..DiveSpec::sea()
    };
    let held = coverage(
        &spec,
        vec![Parameter::Cd0, Parameter::Compressibility, Parameter::VolumeBias],
    );
    assert_honest(&held, &["cd0", "compressibility", "volume_bias"]);
}
