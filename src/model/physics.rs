//! The force and moment terms of the sagittal-plane model, shared by the steady solver, the design
//! inverse and the dynamics (docs/model.md, "Hydrodynamics" and "Steady glide").
//!
//! Principal types: the [`Controls`] (net buoyancy and movable-mass position) and the [`Hydro`]
//! forces and moment at a speed and angle of attack.

use super::glider::Glider;
use crate::units::trimmed;

/// The two control inputs of a glide.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Controls {
    /// Excess (net) mass m0: positive sinks, negative rises.
    pub m0_kg: f64,
    /// Movable-mass displacement r_p1 along the body axis (forward positive).
    pub rp1_m: f64,
}

/// Below this speed the angle of attack is taken as zero (it is undefined at rest).
pub(crate) const ALPHA_SPEED_FLOOR_M_S: f64 = 1e-9;

/// Angle of attack of body velocity (v1, v3); zero near rest.
pub(crate) fn angle_of_attack(v1: f64, v3: f64) -> f64 {
    if v1.hypot(v3) < ALPHA_SPEED_FLOOR_M_S {
        0.0
    } else {
        v3.atan2(v1)
    }
}

/// Drag, lift and hydrodynamic pitch moment at speed `speed` and angle of attack `alpha`.
#[derive(Debug, Clone, Copy)]
pub struct Hydro {
    pub drag: f64,
    pub lift: f64,
    pub moment: f64,
}

impl Glider {
    /// Q / V^2 = 0.5 rho S.
    pub(crate) fn half_rho_s(&self) -> f64 {
        0.5 * self.env.water_density_kg_m3 * self.body.reference_area_m2
    }

    pub(crate) fn hydro(&self, speed: f64, alpha: f64) -> Hydro {
        let q = self.half_rho_s() * speed * speed;
        Hydro {
            drag: q * self.wing.cd(alpha),
            lift: q * self.wing.cl(alpha),
            moment: q * self.wing.cm(alpha),
        }
    }

    /// The gravity-moment bracket of docs/model.md, without the factor -g, as A sin(theta) + B cos(theta):
    /// A = m_s r_cg + m_bar r_p3 + m0 k3 and B = m_bar r_p1 + k1 m0^2. Returns (A, B).
    pub(crate) fn gravity_moment_coefficients(&self, c: Controls) -> (f64, f64) {
        let b = &self.body;
        (
            b.stationary_mass_kg() * b.cg_offset_m
                + b.movable_mass_kg * b.movable_mass_z_m
                + c.m0_kg * b.excess_mass_z_m,
            b.movable_mass_kg * c.rp1_m + b.excess_mass_x_m_per_kg * c.m0_kg * c.m0_kg,
        )
    }

    /// The gravity-moment bracket of docs/model.md, without the factor -g:
    /// m_s r_cg sin(theta) + m_bar (r_p1 cos(theta) + r_p3 sin(theta)) + m0 (k1 m0 cos(theta) + k3 sin(theta)).
    pub fn gravity_moment_arm(&self, theta: f64, c: Controls) -> f64 {
        let (s, co) = theta.sin_cos();
        self.gravity_moment_arm_at(s, co, c)
    }

    /// [`Glider::gravity_moment_arm`] from sin(theta) and cos(theta), where the caller has them.
    pub(crate) fn gravity_moment_arm_at(&self, sin_theta: f64, cos_theta: f64, c: Controls) -> f64 {
        let (a, b) = self.gravity_moment_coefficients(c);
        a * sin_theta + b * cos_theta
    }

    /// What this body cannot do at controls `c`, in words (empty where it can): the movable mass
    /// beyond the hull's ends (|r_p1| over half the length), or an m0 so negative that the glider
    /// would weigh less than its movable mass alone (m0 at or below minus the stationary mass).
    /// The model's equations hold for any controls; these say where its answer is not a glider's.
    pub fn outside_body(&self, c: Controls) -> Vec<String> {
        let b = &self.body;
        let mut notes = Vec::new();
        let half = 0.5 * b.length_m;
        if c.rp1_m.abs() > half {
            notes.push(format!(
                "r_p1 = {} m puts the movable mass outside the hull (half its length is {} m)",
                trimmed(c.rp1_m),
                trimmed(half)
            ));
        }
        let stationary = b.stationary_mass_kg();
        if c.m0_kg <= -stationary {
            notes.push(format!(
                "m0 = {} kg would leave the glider lighter than its movable mass alone: m0 must stay above -{} kg (its \
                    stationary mass)",
                trimmed(c.m0_kg),
                trimmed(stationary)
            ));
        }
        notes
    }

    /// Munk moment (m_f3 - m_f1) v1 v3.
    pub(crate) fn munk_moment(&self, v1: f64, v3: f64) -> f64 {
        (self.body.added_mass_normal_kg - self.body.added_mass_axial_kg) * v1 * v3
    }

    /// The three steady-glide residuals [x-force N, z-force N, pitch moment N m] at body velocity
    /// (v1, v3) and pitch theta. All three vanish at a steady glide.
    pub fn steady_residuals(&self, v1: f64, v3: f64, theta: f64, c: Controls) -> [f64; 3] {
        let speed = v1.hypot(v3);
        let alpha = angle_of_attack(v1, v3);
        let h = self.hydro(speed, alpha);
        let g = self.env.gravity_m_s2;
        let (sa, ca) = alpha.sin_cos();
        let (st, ct) = theta.sin_cos();
        [
            -c.m0_kg * g * st + h.lift * sa - h.drag * ca,
            c.m0_kg * g * ct - h.lift * ca - h.drag * sa,
            h.moment + self.munk_moment(v1, v3) - g * self.gravity_moment_arm(theta, c),
        ]
    }

    /// The pitch at rest, where the gravity moment vanishes (the attitude at release), in (-pi/2, pi/2).
    pub fn rest_pitch(&self, c: Controls) -> f64 {
        let (sin_coef, cos_coef) = self.gravity_moment_coefficients(c);
        // sin_coef sin(theta) + cos_coef cos(theta) = 0; choose the root with the mass below (stable).
        (-cos_coef)
            .atan2(sin_coef)
            .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2)
    }
}
