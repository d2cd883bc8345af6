//! `glidelab flight` on the Slocum comet's 13,140 samples (tests/data/slocum-comet), with
//! gliderflight's example settings: the steady fit and the dynamic one (k1 0.2, k2 0.98, a 1 s
//! step), each alone (the time `flight` measures around its main fit, which is what gliderflight's
//! own figure times) and whole (reading the .npy, the fit, its delete-one-dive jackknife over the
//! 18 dives and every sample's row).
//! gliderflight 1.2.0 on the same 2 cores: 1.4 s for the steady fit alone, 399 s for the dynamic
//! (REFERENCE.md; benches/flight_vs_gliderflight.sh runs it beside this).
//!
//! `cargo bench --bench flight` (about a minute after the build).

use std::path::PathBuf;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use glidelab::flight::fit::{FitOptions, Weighting};
use glidelab::flight::fly::ModelKind;
use glidelab::flight::mask::{DepthLimit, MaskOptions};
use glidelab::flight::{flight, parse_parameters, FlightRequest};

fn comet(kind: ModelKind) -> FlightRequest {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    FlightRequest {
        inputs: vec![root.join("tests/data/slocum-comet")],
        glider: Some(root.join("datasets/flight/slocum-comet.toml")),
        columns: None,
        wing: None,
        reference_density: None,
        buoyancy: None,
        fit: FitOptions {
            parameters: parse_parameters("cd0,mass").unwrap(),
            kind,
            weighting: Weighting::Noise,
            use_speed: false,
        },
        masks: MaskOptions {
            min_depth: DepthLimit::parse("10dbar").unwrap(),
            max_depth: Some(DepthLimit::parse("35dbar").unwrap()),
            above_bottom: DepthLimit::parse("0").unwrap(),
            ..MaskOptions::default()
        },
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("flight_slocum_comet");
    group.sample_size(10);
    for (name, kind) in [
        ("steady", ModelKind::Steady),
        ("dynamic", ModelKind::Dynamic { step_s: 1.0 }),
    ] {
        let req = comet(kind);
        group.bench_function(format!("{name}_fit"), |b| {
            b.iter_custom(|runs| {
                (0..runs)
                    .map(|_| Duration::from_secs_f64(flight(&req).unwrap().report.fit.fit_seconds))
                    .sum()
            })
        });
        group.bench_function(format!("{name}_whole"), |b| b.iter(|| flight(&req).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
