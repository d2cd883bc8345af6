//! Flying a log: the model's glide at every sample, steady ([`steady_sample`]) or dynamic over a
//! whole record ([`dynamic_record`]), as [`Prediction`]s. The fit's residuals and the per-sample
//! table both come from here.

use serde::Serialize;

pub use crate::artifact::{BuoyancySource, ModelKind};

use crate::flight::log::{Record, Sample};
use crate::model::flight::{integrate, Conditions, Driving, FlightGlider};
use crate::stats::interpolate;

/// The model's glide at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prediction {
    /// Net buoyancy, positive up (N).
    pub buoyancy_n: f64,
    /// Speed through the water (m/s; zero where the steady model has no glide).
    pub speed_m_s: f64,
    /// Angle of attack (rad; NaN where there is no glide).
    pub alpha_rad: f64,
    /// Horizontal speed (m/s).
    pub horizontal_m_s: f64,
    /// Vertical speed, positive up (m/s).
    pub vertical_up_m_s: f64,
    /// Whether the steady model has a glide here (always true for the dynamics).
    pub flies: bool,
}

/// The net buoyancy of sample `s` with volume bias `bias_m3` (N).
pub fn buoyancy(g: &FlightGlider, s: &Sample, bias_m3: f64, source: BuoyancySource) -> f64 {
    match source {
        BuoyancySource::Logged => s.logged_buoyancy_n,
        BuoyancySource::Volume => g.net_buoyancy_n(&s.conditions(), bias_m3),
    }
}

/// The steady glide at sample `s`; where there is none the glider is taken as still (speed
/// zero), as gliderflight does.
pub fn steady_sample(g: &FlightGlider, s: &Sample, bias_m3: f64, source: BuoyancySource) -> Prediction {
    let b = buoyancy(g, s, bias_m3, source);
    let rho_q = g.dynamic_pressure_density(&s.conditions());
    match g.steady(s.pitch_rad, b, rho_q) {
        Some(f) => Prediction {
            buoyancy_n: b,
            speed_m_s: f.speed_m_s,
            alpha_rad: f.alpha_rad,
            horizontal_m_s: f.horizontal_m_s(),
            vertical_up_m_s: f.vertical_up_m_s(),
            flies: true,
        },
        None => Prediction {
            buoyancy_n: b,
            speed_m_s: 0.0,
            alpha_rad: f64::NAN,
            horizontal_m_s: 0.0,
            vertical_up_m_s: 0.0,
            flies: false,
        },
    }
}

/// Below this sea pressure (Pa) the dynamics hold a sea glider still at the surface (gliderflight's
/// 0.5 m); tank records start below it and are not held.
pub const SURFACE_HOLD_PA: f64 = 5_000.0;

/// The dynamics over a whole record, `bias_m3[i]` the volume bias of sample i: integrated on a
/// grid of `step_s` from the first sample's time with the inputs interpolated to it, and the
/// velocities interpolated back to the samples' times.
pub fn dynamic_record(
    g: &FlightGlider,
    r: &Record,
    bias_m3: &[f64],
    source: BuoyancySource,
    step_s: f64,
) -> Vec<Prediction> {
    let s = &r.samples;
    let t: Vec<f64> = s.iter().map(|x| x.t_s).collect();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let n = ((t1 - t0) / step_s).floor() as usize + 2;
    let grid: Vec<f64> = (0..n).map(|i| t0 + i as f64 * step_s).collect();
    // Each input interpolated over its measured values (a missing pitch is bridged).
    let column = |f: &dyn Fn(&Sample) -> f64| -> Vec<f64> {
        let (tk, y): (Vec<f64>, Vec<f64>) = s.iter().map(|x| (x.t_s, f(x))).filter(|p| p.1.is_finite()).unzip();
        grid.iter().map(|&x| interpolate(&tk, &y, x)).collect()
    };
    let pitch = column(&|x| x.pitch_rad);
    let pressure = column(&|x| x.pressure_pa);
    // The buoyancy on the grid from the interpolated inputs (pressure, density, pumped volume and
    // temperature), as gliderflight computes it; a logged buoyancy is interpolated itself.
    let b = match source {
        BuoyancySource::Logged => column(&|x| x.logged_buoyancy_n),
        BuoyancySource::Volume => {
            let (rho, pumped, temp) = (
                column(&|x| x.density_kg_m3),
                column(&|x| x.pumped_m3),
                column(&|x| x.temperature_c),
            );
            // The bias of the dive a grid point falls in: the next sample's.
            let bias_at = |x: f64| bias_m3[t.partition_point(|&v| v < x).min(t.len() - 1)];
            (0..n)
                .map(|i| {
                    let c = Conditions {
                        pressure_pa: pressure[i],
                        pitch_rad: pitch[i],
                        density_kg_m3: rho[i],
                        temperature_c: temp[i],
                        pumped_m3: pumped[i],
                    };
                    g.net_buoyancy_n(&c, bias_at(grid[i]))
                })
                .collect()
        }
    };
    let rho_q = column(&|x| g.dynamic_pressure_density(&x.conditions()));
    let at_surface: Vec<bool> = pressure
        .iter()
        .map(|&p| r.surface_hold && p < SURFACE_HOLD_PA)
        .collect();
    let uw = integrate(
        g,
        Driving {
            net_buoyancy_n: &b,
            pitch_rad: &pitch,
            rho_q: &rho_q,
            at_surface: &at_surface,
        },
        step_s,
    );
    let (u, w): (Vec<f64>, Vec<f64>) = uw.into_iter().unzip();
    s.iter()
        .enumerate()
        .map(|(i, x)| {
            let (ui, wi) = (interpolate(&grid, &u, x.t_s), interpolate(&grid, &w, x.t_s));
            let speed = ui.hypot(wi);
            Prediction {
                buoyancy_n: buoyancy(g, x, bias_m3[i], source),
                speed_m_s: speed,
                alpha_rad: if speed > 0.0 {
                    x.pitch_rad - wi.atan2(ui)
                } else {
                    f64::NAN
                },
                horizontal_m_s: ui,
                vertical_up_m_s: wi,
                flies: true,
            }
        })
        .collect()
}
