//! Steady-glide scans of one wing set on one core: `cargo bench --bench scan`.
//! Reports the time of an n x n grid for n = 10, 30, 100 (criterion prints the throughput in solves/s).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glidelab::model::{solve_steady, Controls, GliderFile};

fn scan(c: &mut Criterion) {
    let g = GliderFile::load("datasets/gliders/reference-miniature.toml".as_ref()).unwrap().glider("large").unwrap();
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
}

criterion_group!(benches, scan);
criterion_main!(benches);
