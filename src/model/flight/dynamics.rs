//! The dynamics with the pitch as a measured input (docs/model.md, "Flight from logs"): the
//! horizontal and vertical velocity (u, w) of a glider whose pitch the log gives, under buoyancy,
//! lift and drag, with the added masses k1 m_g along the body axis and k2 m_g across it.
//!
//! Principal type: the [`Driving`] inputs at the points of a fixed step, which [`integrate`]
//! steps through with the classical Runge-Kutta scheme, the inputs at a step's middle the mean of
//! its ends; where the glider is at the surface the velocity is held at zero. This is
//! gliderflight's dynamic model, in the project's conventions, with the one term it leaves out:
//! the momentum of the added masses turns with the pitch, so d(M v)/dt = F gives
//! M dv/dt = F - (dM/dt) v, with dM/dt = q dM/dtheta and q the pitch rate (the earth-frame form
//! of Kirchhoff's equations that the project's own dynamics integrate in the body frame). It is
//! what a tank's release needs, where the pitch turns by tens of degrees in seconds (Cd0 -2.2 %
//! without it on tests/flight.rs's tank campaign, -0.3 % with); on the Slocum comet it moves Cd0
//! by 0.01 %.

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
    /// The pitch rate (rad/s).
    rate: f64,
    inverse_mass: [f64; 4],
}

impl Point {
    fn mid(a: &Point, b: &Point) -> Point {
        let m = |i: usize| 0.5 * (a.inverse_mass[i] + b.inverse_mass[i]);
        Point {
            b: 0.5 * (a.b + b.b),
            pitch: 0.5 * (a.pitch + b.pitch),
            rho: 0.5 * (a.rho + b.rho),
            rate: 0.5 * (a.rate + b.rate),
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

    /// The rate of change of the earth-frame mass matrix, (dM/dtheta) q: its symmetric entries
    /// [d11, d12, d22].
    fn mass_rate(&self, pitch: f64, rate: f64) -> [f64; 3] {
        let m = self.hull.mass_kg;
        let k = (self.added_mass.axial_fraction - self.added_mass.normal_fraction) * m * rate;
        let (s, c) = pitch.sin_cos();
        [-2.0 * k * c * s, k * (c * c - s * s), 2.0 * k * c * s]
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
        let d = self.mass_rate(p.pitch, p.rate);
        let fx = -drag * cg - lift * sg - (d[0] * u + d[1] * w);
        let fz = lift * cg - drag * sg + p.b - (d[1] * u + d[2] * w);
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
            rate: pitch_rate(d.pitch_rad, i, h_s),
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

/// The pitch rate at point i by central differences (one-sided at the ends).
fn pitch_rate(pitch: &[f64], i: usize, h_s: f64) -> f64 {
    let (a, b) = (i.saturating_sub(1), (i + 1).min(pitch.len() - 1));
    if b > a {
        (pitch[b] - pitch[a]) / ((b - a) as f64 * h_s)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::{AddedMass, DynamicPressure, FlightEnvironment, FlightWing, Hull};
    use super::*;

    /// gliderflight's example Slocum.
    fn slocum_like() -> FlightGlider {
        FlightGlider {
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
        }
    }

    #[test]
    fn a_held_pitch_settles_into_the_steady_glide() {
        let g = slocum_like();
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

    /// Without lift, drag or buoyancy, the impulse of glider and added masses, M(theta) v, is
    /// conserved while the pitch turns (Kirchhoff): the velocity itself is not, which the
    /// equations without the momentum's turning would keep.
    #[test]
    fn the_impulse_is_conserved_while_the_pitch_turns() {
        let mut g = slocum_like();
        (g.wing.cd0, g.wing.cd_alpha2, g.wing.cl_alpha) = (0.0, 0.0, 0.0);
        let (h, n) = (0.01, 3000);
        // Pushed down for 10 s at a held pitch, then free while the pitch turns from -26 to +40 deg.
        let b: Vec<f64> = (0..n).map(|i| if i < 1000 { -5.0 } else { 0.0 }).collect();
        let pitch: Vec<f64> = (0..n)
            .map(|i| {
                f64::to_radians(if i < 1000 {
                    -26.0
                } else {
                    -26.0 + 66.0 * (i - 1000) as f64 / 2000.0
                })
            })
            .collect();
        let (rho, surface) = (vec![1005.0; n], vec![false; n]);
        let d = Driving {
            net_buoyancy_n: &b,
            pitch_rad: &pitch,
            rho_q: &rho,
            at_surface: &surface,
        };
        let uw = integrate(&g, d, h);
        let impulse = |i: usize| {
            let m = g.hull.mass_kg;
            let (m11, m22) = (g.added_mass.axial_fraction * m, g.added_mass.normal_fraction * m);
            let (s, c) = pitch[i].sin_cos();
            let (u, w) = uw[i];
            let mxx = m + m11 * c * c + m22 * s * s;
            let mxz = (m11 - m22) * c * s;
            let mzz = m + m11 * s * s + m22 * c * c;
            (mxx * u + mxz * w, mxz * u + mzz * w)
        };
        let (p0, p1) = (impulse(1001), impulse(n - 1));
        assert!((p0.0 - p1.0).abs() < 1e-6 * p0.0.hypot(p0.1), "{p0:?} {p1:?}");
        assert!((p0.1 - p1.1).abs() < 1e-6 * p0.0.hypot(p0.1), "{p0:?} {p1:?}");
        assert!(
            (uw[1001].0 - uw[n - 1].0).abs() > 0.01,
            "the velocity changes: {:?} {:?}",
            uw[1001],
            uw[n - 1]
        );
    }
}
