//! The model's tables for users: a scan over a grid of controls ([`scan`], one [`ScanRow`] per
//! control pair and steady glide, the paper's Table I) and a simulated trajectory as rows
//! ([`SimRow`], what `glidelab simulate` writes).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::dynamics::Sample;
use super::glider::Glider;
use super::physics::Controls;
use super::steady::{solve_steady, GlideRecord};

/// One row of a scan: a control pair and one of its steady glides, or the reason it has none.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScanRow {
    pub m0_kg: f64,
    pub rp1_m: f64,
    /// Which of the pair's glides (1, 2, ...); empty where there is none.
    pub solution: Option<usize>,
    pub speed_m_s: Option<f64>,
    pub alpha_deg: Option<f64>,
    pub pitch_deg: Option<f64>,
    pub glide_angle_deg: Option<f64>,
    pub horizontal_speed_m_s: Option<f64>,
    pub vertical_speed_m_s: Option<f64>,
    pub residual: Option<f64>,
    pub stable: Option<bool>,
    pub reason: Option<String>,
}

impl ScanRow {
    /// The steady glide of this row, where it has one.
    pub fn glide(&self) -> Option<GlideRecord> {
        Some(GlideRecord {
            speed_m_s: self.speed_m_s?,
            alpha_deg: self.alpha_deg?,
            pitch_deg: self.pitch_deg?,
            glide_angle_deg: self.glide_angle_deg?,
            horizontal_speed_m_s: self.horizontal_speed_m_s?,
            vertical_speed_m_s: self.vertical_speed_m_s?,
            residual: self.residual?,
            stable: self.stable?,
        })
    }
}

/// A scan's rows, and how many control pairs it covered and how many of them glide.
pub struct Scan {
    pub rows: Vec<ScanRow>,
    pub controls: usize,
    pub with_glide: usize,
}

/// Every steady glide over the grid m0s x rp1s (in parallel over control pairs), row by row in
/// the grid's order.
pub fn scan(g: &Glider, m0s: &[f64], rp1s: &[f64]) -> Scan {
    let grid: Vec<Controls> = m0s.iter().flat_map(|&m| rp1s.iter().map(move |&r| Controls { m0_kg: m, rp1_m: r })).collect();
    let solutions: Vec<_> = grid.par_iter().map(|c| solve_steady(g, *c)).collect();
    let mut rows = Vec::new();
    for (c, sol) in grid.iter().zip(&solutions) {
        let base = ScanRow { m0_kg: c.m0_kg, rp1_m: c.rp1_m, ..Default::default() };
        if sol.glides.is_empty() {
            rows.push(ScanRow { reason: sol.reason.clone(), ..base.clone() });
        }
        for (i, gl) in sol.glides.iter().enumerate() {
            let r = GlideRecord::from(gl);
            rows.push(ScanRow {
                solution: Some(i + 1),
                speed_m_s: Some(r.speed_m_s),
                alpha_deg: Some(r.alpha_deg),
                pitch_deg: Some(r.pitch_deg),
                glide_angle_deg: Some(r.glide_angle_deg),
                horizontal_speed_m_s: Some(r.horizontal_speed_m_s),
                vertical_speed_m_s: Some(r.vertical_speed_m_s),
                residual: Some(r.residual),
                stable: Some(r.stable),
                ..base.clone()
            });
        }
    }
    let with_glide = solutions.iter().filter(|s| !s.glides.is_empty()).count();
    Scan { rows, controls: grid.len(), with_glide }
}

/// One output sample of a simulated trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimRow {
    pub t_s: f64,
    pub x_m: f64,
    pub z_m: f64,
    pub pitch_deg: f64,
    pub alpha_deg: f64,
    pub speed_m_s: f64,
    /// Empty while the glider is at rest.
    pub glide_angle_deg: Option<f64>,
}

impl From<&Sample> for SimRow {
    fn from(s: &Sample) -> Self {
        let st = &s.state;
        SimRow {
            t_s: s.t_s,
            x_m: st.x_m,
            z_m: st.z_m,
            pitch_deg: st.theta.to_degrees(),
            alpha_deg: st.alpha().to_degrees(),
            speed_m_s: st.speed(),
            glide_angle_deg: (st.speed() > 0.0).then(|| st.glide_angle().to_degrees()),
        }
    }
}
