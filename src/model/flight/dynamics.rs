//! The dynamics with the pitch as a measured input (docs/model.md, "Flight from logs"): the
//! horizontal and vertical velocity (u, w) of a glider whose pitch the log gives, under buoyancy,
//! lift and drag, with the added masses k1 m_g along the body axis and k2 m_g across it.
//!
//! Principal type: the [`Driving`] inputs at the points of a fixed step, which [`integrate`]
//! steps through with the classical Runge-Kutta scheme, the inputs at a step's middle the mean of
//! its ends; where the glider is at the surface the velocity is held at zero. This is
//! gliderflight's dynamic model, in the project's conventions.

use super::FlightGlider;

/// The inputs of the dynamics at the points t0 + i h of the step h.
#[derive(Debug, Clone, Copy)]
pub struct Driving<'a> {
    /// Buoyancy less weight, positive up (N).
    pub net_buoyancy_n: &'a [f64],
    /// Pitch, nose up positive (rad).
    pub pitch_rad: &'a [f64],
    /// The dynamic pressure's density (kg/m^3).
    pub rho_q: &'a [f64],
    /// Whether the glider is at the surface (its velocity held at zero).
    pub at_surface: &'a [bool],
}

/// One point's inputs: the net buoyancy, the dynamic pressure's density and the inverse of the
/// earth-frame mass matrix [m11, m12, m21, m22] at the point's pitch (stored whole, so a step's
/// middle can average them as gliderflight does).
#[derive(Debug, Clone, Copy)]
struct Point {
    b: f64,
    pitch: f64,
    rho: f64,
    inverse_mass: [f64; 4],
}

impl Point {
    fn mid(a: &Point, b: &Point) -> Point {
        let m = |i: usize| 0.5 * (a.inverse_mass[i] + b.inverse_mass[i]);
        Point {
            b: 0.5 * (a.b + b.b),
            pitch: 0.5 * (a.pitch + b.pitch),
            rho: 0.5 * (a.rho + b.rho),
            inverse_mass: [m(0), m(1), m(2), m(3)],
        }
    }
}

impl FlightGlider {
    /// The inverse of the earth-frame mass matrix m_g I + R(pitch) diag(k1 m_g, k2 m_g) R(pitch)^T.
    fn inverse_mass(&self, pitch: f64) -> [f64; 4] {
        let m = self.hull.mass_kg;
        let (m11, m22) = (self.added_mass.axial_fraction * m, self.added_mass.normal_fraction * m);
        let (s, c) = pitch.sin_cos();
        let det = (m + m11) * (m + m22);
        let off = (m22 - m11) * c * s / det;
        [
            (m + m11 + (m22 - m11) * c * c) / det,
            off,
            off,
            (m + m22 - (m22 - m11) * c * c) / det,
        ]
    }

    /// Velocity increments over a step h at velocity (u, w) and inputs `p`.
    fn increment(&self, u: f64, w: f64, p: &Point, h: f64) -> (f64, f64) {
        let wing = &self.wing;
        let speed = u.hypot(w);
        let gamma = w.atan2(u);
        let alpha = p.pitch - gamma;
        let q = 0.5 * p.rho * speed * speed;
        let area_q = q * wing.reference_area_m2;
        let drag = area_q * (wing.cd0_at(q) + wing.cd_alpha2 * alpha * alpha);
        let lift = area_q * (wing.cl0 + wing.cl_alpha * alpha);
        let (sg, cg) = gamma.sin_cos();
        let fx = -drag * cg - lift * sg;
        let fz = lift * cg - drag * sg + p.b;
        let m = &p.inverse_mass;
        (h * (m[0] * fx + m[1] * fz), h * (m[2] * fx + m[3] * fz))
    }
}

/// Integrates the dynamics from rest over the points of `d`, step `h_s`; returns (u, w) at every
/// point (m/s; w positive up).
pub fn integrate(g: &FlightGlider, d: Driving, h_s: f64) -> Vec<(f64, f64)> {
    let n = d.pitch_rad.len();
    let points: Vec<Point> = (0..n)
        .map(|i| Point {
            b: d.net_buoyancy_n[i],
            pitch: d.pitch_rad[i],
            rho: d.rho_q[i],
            inverse_mass: g.inverse_mass(d.pitch_rad[i]),
        })
        .collect();
    let mut out = vec![(0.0, 0.0); n];
    for i in 0..n.saturating_sub(1) {
        if d.at_surface[i] {
            out[i + 1] = (0.0, 0.0);
            continue;
        }
        let (u, w) = out[i];
        let (p0, p1) = (&points[i], &points[i + 1]);
        let pm = Point::mid(p0, p1);
        let k1 = g.increment(u, w, p0, h_s);
        let k2 = g.increment(u + 0.5 * k1.0, w + 0.5 * k1.1, &pm, h_s);
        let k3 = g.increment(u + 0.5 * k2.0, w + 0.5 * k2.1, &pm, h_s);
        let k4 = g.increment(u + k3.0, w + k3.1, p1, h_s);
        out[i + 1] = (
            u + (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) / 6.0,
            w + (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) / 6.0,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{AddedMass, DynamicPressure, FlightEnvironment, FlightWing, Hull};
    use super::*;

    #[test]
    fn a_held_pitch_settles_into_the_steady_glide() {
        let g = FlightGlider {
            environment: FlightEnvironment {
                gravity_m_s2: 9.81,
                reference_density_kg_m3: 1004.0,
                dynamic_pressure: DynamicPressure::InSitu,
            },
            hull: Hull {
                mass_kg: 70.0,
                volume_m3: 0.07,
                compressibility_per_pa: 0.0,
                thermal_expansion_per_k: 0.0,
                reference_temperature_c: 15.0,
            },
            wing: FlightWing {
                reference_area_m2: 0.1,
                cd0: 0.15,
                cd_alpha2: 10.5,
                cl0: 0.0,
                cl_alpha: 7.5343,
                drag_q_exponent: 0.0,
                drag_reference_pa: 1.0,
            },
            added_mass: AddedMass {
                axial_fraction: 0.2,
                normal_fraction: 0.98,
            },
        };
        let n = 600;
        let (b, pitch, rho) = (vec![-1.5; n], vec![f64::to_radians(-26.0); n], vec![1005.0; n]);
        let surface = vec![false; n];
        let d = Driving {
            net_buoyancy_n: &b,
            pitch_rad: &pitch,
            rho_q: &rho,
            at_surface: &surface,
        };
        let (u, w) = *integrate(&g, d, 1.0).last().unwrap();
        let steady = g.steady(pitch[0], b[0], rho[0]).unwrap();
        assert!(
            (u - steady.horizontal_m_s()).abs() < 1e-9,
            "{u} {}",
            steady.horizontal_m_s()
        );
        assert!(
            (w - steady.vertical_up_m_s()).abs() < 1e-9,
            "{w} {}",
            steady.vertical_up_m_s()
        );
        // Held at the surface, it does not move.
        let d = Driving {
            at_surface: &vec![true; n],
            ..d
        };
        assert_eq!(*integrate(&g, d, 1.0).last().unwrap(), (0.0, 0.0));
    }
}
