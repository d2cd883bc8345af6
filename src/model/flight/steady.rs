//! The steady glide at a measured pitch: the angle of attack at which lift and drag balance the
//! net buoyancy along the direction the pitch and the angle of attack give (docs/model.md, "Flight
//! from logs").
//!
//! With s = +1 on a dive (heavy) and -1 on a climb, phi = -s pitch the pitch towards the motion and
//! a = s alpha, force balance across the path says tan(phi + a) = C_D / (s C_L): the root of
//! G(a) = s C_L sin(phi + a) - C_D cos(phi + a) with the smallest a for which s C_L > 0 (the usual
//! low-drag glide; the polar's second root, at high drag, is not flown). Along the path the
//! hydrodynamic force balances the buoyancy: q S hypot(C_D, C_L) = |B|. A drag that depends on
//! q (the Seaglider's Reynolds-number exponent) makes this a fixed point in the speed, solved by
//! the secant method on ln U.
//!
//! The root is polished by a safeguarded Newton iteration written here, not argmin's Brent
//! solver: a flight fit solves it for every one of some ten thousand samples at every evaluation,
//! where the solver's set-up would cost more than the arithmetic.

use super::{Flight, FlightWing};

/// Largest |alpha| searched (rad): the quadratic polar means nothing beyond it.
const ALPHA_MAX_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// The angle of attack is converged when a Newton step is below this (rad).
const ALPHA_TOLERANCE_RAD: f64 = 1e-13;
/// The speed's fixed point is converged when ln U moves less than this.
const LN_SPEED_TOLERANCE: f64 = 1e-12;
/// Iterations allowed to either solve before the sample is called unsolvable.
const MAX_ITERATIONS: usize = 60;

/// The steady glide at `pitch` with net buoyancy `b_n` (N, positive up) and dynamic-pressure
/// density `rho_q`, or None (a turn or a stall).
pub(super) fn steady(w: &FlightWing, pitch: f64, b_n: f64, rho_q: f64) -> Option<Flight> {
    if !(b_n != 0.0 && b_n.is_finite() && pitch.is_finite() && rho_q > 0.0) {
        return None;
    }
    let s = if b_n < 0.0 { 1.0 } else { -1.0 };
    let phi = -s * pitch;
    if !(phi > 0.0) {
        return None;
    }
    let at = |cd0: f64| -> Option<(f64, f64)> {
        let a = angle_of_attack(w, cd0, phi, s)?;
        let alpha = s * a;
        let lift = w.cl0 + w.cl_alpha * alpha;
        let drag = cd0 + w.cd_alpha2 * alpha * alpha;
        let speed = (2.0 * b_n.abs() / (rho_q * w.reference_area_m2 * drag.hypot(lift))).sqrt();
        Some((alpha, speed))
    };
    let (alpha, speed) = if w.drag_q_exponent == 0.0 {
        at(w.cd0)?
    } else {
        speed_fixed_point(w, rho_q, at)?
    };
    Some(Flight {
        speed_m_s: speed,
        alpha_rad: alpha,
        glide_angle_rad: pitch - alpha,
    })
}

/// Solves U = U(C_D0(q(U))) by the secant method on x = ln U: the root of
/// F(x) = ln U(C_D0(q(e^x))) - x (the plain map contracts by about |n|; the secant is faster).
fn speed_fixed_point(w: &FlightWing, rho_q: f64, at: impl Fn(f64) -> Option<(f64, f64)>) -> Option<(f64, f64)> {
    let f = |x: f64| -> Option<(f64, f64, f64)> {
        let u = x.exp();
        let (alpha, speed) = at(w.cd0_at(0.5 * rho_q * u * u))?;
        Some((speed.ln() - x, alpha, speed))
    };
    // Start at the speed the reference drag gives; one plain step, then the secant.
    let (_, u0) = at(w.cd0)?;
    let mut x0 = u0.ln();
    let (mut f0, _, _) = f(x0)?;
    let mut x1 = x0 + f0;
    for _ in 0..MAX_ITERATIONS {
        let (f1, alpha, speed) = f(x1)?;
        if f1.abs() < LN_SPEED_TOLERANCE {
            return Some((alpha, speed));
        }
        let x2 = if f1 != f0 {
            x1 - f1 * (x1 - x0) / (f1 - f0)
        } else {
            x1 + f1
        };
        (x0, f0, x1) = (x1, f1, x2);
    }
    None
}

/// The smallest root a of G(a) = s C_L(s a) sin(phi + a) - C_D(s a) cos(phi + a) with s C_L > 0,
/// or None where G stays negative (the pitch is shallower than the best glide).
fn angle_of_attack(w: &FlightWing, cd0: f64, phi: f64, s: f64) -> Option<f64> {
    let g = |a: f64| -> (f64, f64) {
        let lift = s * w.cl0 + w.cl_alpha * a;
        let drag = cd0 + w.cd_alpha2 * a * a;
        let (sn, cs) = (phi + a).sin_cos();
        let value = lift * sn - drag * cs;
        let slope = w.cl_alpha * sn + lift * cs - 2.0 * w.cd_alpha2 * a * cs + drag * sn;
        (value, slope)
    };
    // Where the lift changes sign G = -C_D cos(phi + a) < 0; march up from there in doubling
    // steps from the small-angle estimate a = C_D0 / (C_L^alpha tan phi) to bracket the root.
    let a_min = -s * w.cl0 / w.cl_alpha;
    let a_max = (std::f64::consts::FRAC_PI_2 - phi).min(ALPHA_MAX_RAD);
    if !(a_max > a_min) {
        return None;
    }
    let mut lo = a_min;
    let mut step = (cd0 / (w.cl_alpha * phi.tan())).clamp(1e-4, 0.2);
    let hi = loop {
        let b = (lo + step).min(a_max);
        if g(b).0 > 0.0 {
            break b;
        }
        if b >= a_max {
            return None;
        }
        lo = b;
        step *= 2.0;
    };
    newton_in_bracket(g, lo, hi)
}

/// Newton's method kept inside [lo, hi] (G(lo) < 0 < G(hi)), bisecting where a step would leave it.
fn newton_in_bracket(g: impl Fn(f64) -> (f64, f64), mut lo: f64, mut hi: f64) -> Option<f64> {
    let mut a = 0.5 * (lo + hi);
    for _ in 0..MAX_ITERATIONS {
        let (v, d) = g(a);
        if v > 0.0 {
            hi = a;
        } else {
            lo = a;
        }
        let newton = a - v / d;
        let next = if d > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - a).abs() < ALPHA_TOLERANCE_RAD {
            return Some(next);
        }
        a = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slocum() -> FlightWing {
        FlightWing {
            reference_area_m2: 0.1,
            cd0: 0.15,
            cd_alpha2: 10.5,
            cl0: 0.0,
            cl_alpha: 7.5343,
            drag_q_exponent: 0.0,
            drag_reference_pa: 1.0,
        }
    }

    #[test]
    fn the_glide_balances_the_forces() {
        let w = slocum();
        for (pitch_deg, b) in [(-26.0, -1.5), (24.0, 1.2), (-40.0, -0.3), (15.0, 2.0)] {
            let f = steady(&w, f64::to_radians(pitch_deg), b, 1005.0).unwrap();
            let (alpha, gamma) = (f.alpha_rad, f.glide_angle_rad);
            assert!(alpha * b < 0.0, "alpha {alpha} against buoyancy {b}");
            let q = 0.5 * 1005.0 * 0.1 * f.speed_m_s.powi(2);
            let (lift, drag) = (q * w.cl_alpha * alpha, q * (w.cd0 + w.cd_alpha2 * alpha * alpha));
            // Drag against the velocity, lift across it, buoyancy up: the sum is zero.
            let fx = -drag * gamma.cos() - lift * gamma.sin();
            let fz = lift * gamma.cos() - drag * gamma.sin() + b;
            assert!(fx.abs() < 1e-10 && fz.abs() < 1e-10, "{pitch_deg}: {fx} {fz}");
            // gliderflight's form of the same root: alpha' = -alpha solves
            // alpha' = (Cd0 + Cd1 alpha'^2) / ((aw + ah) tan(alpha' + pitch)).
            let a = -alpha;
            let pitch = f64::to_radians(pitch_deg);
            let rhs = (w.cd0 + w.cd_alpha2 * a * a) / (w.cl_alpha * (a + pitch).tan());
            assert!((rhs - a).abs() < 1e-12, "{rhs} {a}");
        }
    }

    #[test]
    fn turns_and_stalls_have_no_steady_glide() {
        let w = slocum();
        assert!(
            steady(&w, f64::to_radians(20.0), -1.0, 1005.0).is_none(),
            "nose up while heavy"
        );
        assert!(
            steady(&w, f64::to_radians(-2.0), -1.0, 1005.0).is_none(),
            "shallower than the best glide"
        );
        assert!(steady(&w, f64::to_radians(-20.0), 0.0, 1005.0).is_none(), "neutral");
        assert!(steady(&w, f64::NAN, -1.0, 1005.0).is_none());
    }

    #[test]
    fn a_drag_exponent_is_a_fixed_point_in_the_speed() {
        let w = FlightWing {
            drag_q_exponent: -0.25,
            cd0: 0.010078,
            cd_alpha2: 9.85e-6 * (180.0 / std::f64::consts::PI).powi(2),
            cl_alpha: 0.003836 * 180.0 / std::f64::consts::PI,
            reference_area_m2: 3.24,
            ..slocum()
        };
        let f = steady(&w, f64::to_radians(-20.0), -1.2, 1027.5).unwrap();
        let q = 0.5 * 1027.5 * f.speed_m_s.powi(2);
        let cd = w.cd0_at(q) + w.cd_alpha2 * f.alpha_rad.powi(2);
        let cl = w.cl_alpha * f.alpha_rad;
        assert!((q * 3.24 * cd.hypot(cl) - 1.2).abs() < 1e-9);
        assert!(((f.glide_angle_rad).tan() + cd / cl).abs() < 1e-9);
    }
}
