//! Steady-glide scans of one wing set: `cargo bench --bench scan`.
//! `scan/NxN`: an n x n grid for n = 10, 30, 100, one `solve_steady` after another on one core
//! (criterion prints the throughput in solves/s). `scan_parallel/NxN`: `model::scan`, what
//! `glidelab scan` runs, on every core, with the moment equation's samples shared by the grid.
//! benches/scan_vs_scipy.sh times the whole command against SciPy.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glidelab::model::{scan as scan_grid, solve_steady, Controls, GliderFile};

fn scan(c: &mut Criterion) {
    let g = GliderFile::load("datasets/gliders/reference-miniature.toml".as_ref())
        .unwrap()
        .glider("large")
        .unwrap();
    let mut group = c.benchmark_group("scan");
    group.sample_size(10);
    for n in [10usize, 30, 100] {
        let grid: Vec<Controls> = (0..n)
            .flat_map(|i| {
                (0..n).map(move |j| Controls {
                    m0_kg: 0.005 + 0.035 * i as f64 / (n - 1) as f64,
                    rp1_m: -0.002 + 0.012 * j as f64 / (n - 1) as f64,
                })
            })
            .collect();
        group.throughput(Throughput::Elements(grid.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(format!("{n}x{n}")), &grid, |b, grid| {
            b.iter(|| grid.iter().map(|c| solve_steady(&g, *c).glides.len()).sum::<usize>())
        });
    }
    group.finish();
    let mut group = c.benchmark_group("scan_parallel");
    group.sample_size(10);
    for n in [100usize, 300] {
        let m0s: Vec<f64> = (0..n).map(|i| 0.005 + 0.035 * i as f64 / (n - 1) as f64).collect();
        let rp1s: Vec<f64> = (0..n).map(|j| -0.002 + 0.012 * j as f64 / (n - 1) as f64).collect();
        group.throughput(Throughput::Elements((n * n) as u64));
        group.bench_function(BenchmarkId::from_parameter(format!("{n}x{n}")), |b| {
            b.iter(|| scan_grid(&g, &m0s, &rp1s).with_glide)
        });
    }
    group.finish();
}

criterion_group!(benches, scan);
criterion_main!(benches);
