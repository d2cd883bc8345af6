//! The model's tables for users: a scan over a grid of controls ([`scan`], one [`ScanRow`] per
//! control pair and steady glide, the paper's Table I) and a simulated trajectory as rows
//! ([`SimRow`], what `glidelab simulate` writes).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::dynamics::Sample;
use super::glider::Glider;
use super::physics::Controls;
use super::steady::{solve_steady_sampled, GlideRecord, MomentSamples};

/// One row of a scan: a control pair and one of its steady glides, or the reason it has none.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScanRow {
    /// Net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Which of the pair's glides (1, 2, ...); empty where there is none.
    pub solution: Option<usize>,
    /// Speed (m/s).
    pub speed_m_s: Option<f64>,
    /// Angle of attack (deg).
    pub alpha_deg: Option<f64>,
    /// Pitch (deg).
    pub pitch_deg: Option<f64>,
    /// Glide angle (deg; negative descending).
    pub glide_angle_deg: Option<f64>,
    /// Horizontal speed (m/s).
    pub horizontal_speed_m_s: Option<f64>,
    /// Vertical speed (m/s, down positive).
    pub vertical_speed_m_s: Option<f64>,
    /// The largest residual of the three steady equations (N, N m).
    pub residual: Option<f64>,
    /// Whether small disturbances die out.
    pub stable: Option<bool>,
    /// Why there is no glide at this pair.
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
    /// One row per control pair and solution (a pair without a glide is one row with its reason).
    pub rows: Vec<ScanRow>,
    /// Control pairs solved.
    pub controls: usize,
    /// Pairs with at least one steady glide.
    pub with_glide: usize,
}

/// Every steady glide over the grid m0s x rp1s (in parallel over control pairs), row by row in
/// the grid's order. The moment equation's control-free part is sampled once per sign of m0
/// ([`MomentSamples`]) and shared by every pair.
pub fn scan(g: &Glider, m0s: &[f64], rp1s: &[f64]) -> Scan {
    let grid: Vec<Controls> = m0s
        .iter()
        .flat_map(|&m| rp1s.iter().map(move |&r| Controls { m0_kg: m, rp1_m: r }))
        .collect();
    let (rising, sinking) = (MomentSamples::new(g, -1.0), MomentSamples::new(g, 1.0));
    let rows: Vec<ScanRow> = grid
        .par_iter()
        .flat_map_iter(|c| {
            let sol = solve_steady_sampled(g, *c, if c.m0_kg < 0.0 { &rising } else { &sinking });
            let base = ScanRow {
                m0_kg: c.m0_kg,
                rp1_m: c.rp1_m,
                ..Default::default()
            };
            let none = sol.glides.is_empty().then(|| ScanRow {
                reason: sol.reason.clone(),
                ..base.clone()
            });
            let glides: Vec<ScanRow> = sol
                .glides
                .iter()
                .enumerate()
                .map(|(i, gl)| {
                    let r = GlideRecord::from(gl);
                    ScanRow {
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
                    }
                })
                .collect();
            none.into_iter().chain(glides)
        })
        .collect();
    let with_glide = rows.iter().filter(|r| r.solution == Some(1)).count();
    Scan {
        rows,
        controls: grid.len(),
        with_glide,
    }
}

/// One output sample of a simulated trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SimRow {
    /// Time from release (s).
    pub t_s: f64,
    /// Position along the tank (m).
    pub x_m: f64,
    /// Depth (m).
    pub z_m: f64,
    /// Pitch (deg).
    pub pitch_deg: f64,
    /// Angle of attack (deg).
    pub alpha_deg: f64,
    /// Speed through the water (m/s).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{solve_steady, GliderFile};

    /// The scan shares the moment equation's samples between control pairs of one sign of m0: each
    /// row must still be what solving that pair alone gives (rising, sinking and m0 = 0 alike).
    #[test]
    fn scan_rows_are_the_single_solves() {
        let file = GliderFile::load("datasets/gliders/reference-miniature.toml".as_ref()).unwrap();
        for wing in ["large", "small"] {
            let g = file.glider(wing).unwrap();
            let m0s = [-0.03, -0.004, -0.0, 0.0, 0.001, 0.02];
            let rp1s = [-0.01, -0.002, 0.0, 0.004, 0.012];
            let s = scan(&g, &m0s, &rp1s);
            let mut expected = Vec::new();
            for &m in &m0s {
                for &r in &rp1s {
                    let sol = solve_steady(&g, Controls { m0_kg: m, rp1_m: r });
                    if sol.glides.is_empty() {
                        expected.push((m, r, None, sol.reason.clone()));
                    }
                    expected.extend(sol.glides.iter().map(|gl| (m, r, Some(GlideRecord::from(gl)), None)));
                }
            }
            let got: Vec<_> = s
                .rows
                .iter()
                .map(|row| (row.m0_kg, row.rp1_m, row.glide(), row.reason.clone()))
                .collect();
            assert_eq!(got, expected, "{wing}");
            assert_eq!(s.controls, 30);
            assert!(
                s.with_glide >= 12 && s.with_glide < 30,
                "{wing}: {} pairs glide",
                s.with_glide
            );
        }
    }
}
