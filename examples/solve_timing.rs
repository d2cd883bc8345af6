//! Times the parts of a steady solve: `cargo run --release --example solve_timing`.
use glidelab::model::{solve_steady, steady, Controls, GliderFile};
use std::time::Instant;
fn main() {
    let g = GliderFile::load("datasets/gliders/reference-miniature.toml".as_ref())
        .unwrap()
        .glider("large")
        .unwrap();
    let grid: Vec<Controls> = (0..100)
        .flat_map(|i| {
            (0..100).map(move |j| Controls {
                m0_kg: 0.005 + 0.035 * i as f64 / 99.0,
                rp1_m: -0.002 + 0.012 * j as f64 / 99.0,
            })
        })
        .collect();
    let t = Instant::now();
    let n: usize = grid.iter().map(|c| solve_steady(&g, *c).glides.len()).sum();
    println!(
        "full solve: {:.2} ms for {} controls ({} glides)",
        t.elapsed().as_secs_f64() * 1e3,
        grid.len(),
        n
    );
    let sols: Vec<_> = grid.iter().map(|c| solve_steady(&g, *c)).collect();
    let t = Instant::now();
    let mut k = 0;
    for (c, s) in grid.iter().zip(&sols) {
        for gl in &s.glides {
            let (v1, v3) = gl.body_velocity();
            k += steady::is_stable(&g, *c, v1, v3, gl.pitch_rad) as usize;
        }
    }
    println!(
        "stability alone: {:.2} ms ({k} stable)",
        t.elapsed().as_secs_f64() * 1e3
    );
}
