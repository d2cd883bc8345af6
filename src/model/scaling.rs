//! Scaling analysis (the paper's section III-B): the same glider and controls at another size.
//!
//! For a length factor lambda, masses scale as lambda^3, lengths as lambda, k1 as lambda^-2, S as
//! lambda^2 and J2 as lambda^5; C_D and C_L stay, C_M scales as lambda. Steady angles are then the same
//! at every scale and speeds grow as sqrt(lambda). The pitch damping K_q, which the steady glide does
//! not see, is scaled as lambda^4.5 (a moment rho V L^4 q with V ~ sqrt(lambda)).
//!
//! Principal types: one [`ScaleRow`] per scale from [`scaling_table`], over [`scale_glider`] and
//! [`scale_controls`].

use crate::error::{Error, Result};
use serde::Serialize;

use super::glider::Glider;
use super::physics::Controls;
use super::steady::solve_steady;

/// The glider at length scale `lambda`.
pub fn scale_glider(g: &Glider, lambda: f64) -> Glider {
    let l3 = lambda.powi(3);
    let mut s = *g;
    let b = &mut s.body;
    b.length_m *= lambda;
    b.displaced_mass_kg *= l3;
    b.movable_mass_kg *= l3;
    b.added_mass_axial_kg *= l3;
    b.added_mass_normal_kg *= l3;
    b.cg_offset_m *= lambda;
    b.movable_mass_z_m *= lambda;
    b.excess_mass_x_m_per_kg /= lambda * lambda;
    b.excess_mass_z_m *= lambda;
    b.reference_area_m2 *= lambda * lambda;
    b.pitch_inertia_kg_m2 *= lambda.powi(5);
    b.pitch_damping_n_m_s *= lambda.powf(4.5);
    s.wing.cm0 *= lambda;
    s.wing.cm_alpha *= lambda;
    s
}

/// The controls at length scale `lambda`: m0 as lambda^3, r_p1 as lambda.
pub fn scale_controls(c: Controls, lambda: f64) -> Controls {
    Controls {
        m0_kg: c.m0_kg * lambda.powi(3),
        rp1_m: c.rp1_m * lambda,
    }
}

/// Depth equivalent of atmospheric pressure, h0 in E_d = m0 g (h0 + h).
pub(crate) const ATMOSPHERE_WATER_DEPTH_M: f64 = 10.3;

/// One row of the scaling table (the paper's Table II).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ScaleRow {
    /// The length scale factor lambda.
    pub scale: f64,
    /// The hull's length at this scale (m).
    pub length_m: f64,
    /// The displaced mass at this scale (kg).
    pub mass_kg: f64,
    /// Net buoyancy m0 at this scale (kg).
    pub m0_kg: f64,
    /// Movable-mass position r_p1 at this scale (m).
    pub rp1_m: f64,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// Glide angle (deg).
    pub glide_angle_deg: f64,
    /// Horizontal speed (m/s).
    pub horizontal_speed_m_s: f64,
    /// Vertical speed (m/s, down positive).
    pub vertical_speed_m_s: f64,
    /// tau = V_h / (V_v m0).
    pub cost_index_per_kg: f64,
    /// V_h / V_v.
    pub glide_ratio: f64,
    /// D_d = V_h h / V_v for a dive of depth h.
    pub distance_per_dive_m: f64,
    /// E_d = m0 g (h0 + h).
    pub energy_per_dive_j: f64,
}

/// The scaling table for controls `c` (given at scale 1) over `scales`, for dives of `dive_depth_m`.
pub fn scaling_table(g: &Glider, c: Controls, scales: &[f64], dive_depth_m: f64) -> Result<Vec<ScaleRow>> {
    scales
        .iter()
        .map(|&lambda| {
            if !(lambda.is_finite() && lambda > 0.0) {
                return Err(Error::input(format!("scale {lambda}: scales must be positive")));
            }
            let gs = scale_glider(g, lambda);
            let cs = scale_controls(c, lambda);
            let sol = solve_steady(&gs, cs);
            let glide = sol.preferred().ok_or_else(|| {
                Error::input(format!(
                    "no steady glide at scale {lambda}: {}",
                    sol.reason.clone().unwrap_or_default()
                ))
            })?;
            let (vh, vv) = (glide.horizontal_speed_m_s(), glide.vertical_speed_m_s());
            Ok(ScaleRow {
                scale: lambda,
                length_m: gs.body.length_m,
                mass_kg: gs.body.displaced_mass_kg,
                m0_kg: cs.m0_kg,
                rp1_m: cs.rp1_m,
                speed_m_s: glide.speed_m_s,
                glide_angle_deg: glide.glide_angle_rad.to_degrees(),
                horizontal_speed_m_s: vh,
                vertical_speed_m_s: vv,
                cost_index_per_kg: vh / (vv * cs.m0_kg),
                glide_ratio: vh / vv,
                distance_per_dive_m: vh * dive_depth_m / vv,
                energy_per_dive_j: cs.m0_kg.abs() * gs.env.gravity_m_s2 * (ATMOSPHERE_WATER_DEPTH_M + dive_depth_m),
            })
        })
        .collect()
}
