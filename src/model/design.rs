//! The inverse (design) problem of Leonard & Graver: the controls that give a desired glide
//! ([`design`], returning a [`Design`]: controls, trim and the forward check).

use crate::error::{Error, Result};
use serde::Serialize;

use super::glider::Glider;
use super::physics::Controls;
use super::steady::{solve_steady, SteadyGlide};

/// Controls for a desired glide, with the forward solution they produce.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Design {
    /// The controls (m0, r_p1) that give the glide.
    pub controls: Controls,
    /// Its angle of attack (rad).
    pub alpha_rad: f64,
    /// Its pitch (rad).
    pub pitch_rad: f64,
    /// The forward steady solution at the designed controls that matches the request.
    pub check: SteadyGlide,
}

/// Range of tan(glide angle) with no steady glide: glides need tan(xi) <= lo or tan(xi) >= hi.
fn forbidden_tan_range(g: &Glider) -> (f64, f64) {
    let k = g.half_rho_s();
    let (kd0, kd, kl0, kl) = (
        k * g.wing.cd0,
        k * g.wing.cd_alpha2,
        k * g.wing.cl0,
        k * g.wing.cl_alpha,
    );
    // Discriminant of the alpha quadratic, as a quadratic in t = tan(xi): kl^2 t^2 - 4 kd kl0 t - 4 kd kd0.
    let root = (16.0 * kd * kd * kl0 * kl0 + 16.0 * kl * kl * kd * kd0).sqrt();
    (
        (4.0 * kd * kl0 - root) / (2.0 * kl * kl),
        (4.0 * kd * kl0 + root) / (2.0 * kl * kl),
    )
}

/// The controls (m0, r_p1) that give glide angle `glide_angle` (rad, negative descending) at speed
/// `speed` (m/s), or the reason no control can.
///
/// ```
/// use glidelab::model::{GliderFile, design};
/// let file = GliderFile::load("datasets/gliders/slocum-leonard-graver.toml".as_ref()).unwrap();
/// let g = file.glider("default").unwrap();
/// let d = design(&g, (-25f64).to_radians(), 0.3).unwrap();
/// assert!((d.controls.m0_kg - 0.047320).abs() < 1e-5);
/// assert!(design(&g, (-5f64).to_radians(), 0.3).is_err()); // too shallow for these wings
/// ```
pub fn design(g: &Glider, glide_angle: f64, speed: f64) -> Result<Design> {
    let half_pi = std::f64::consts::FRAC_PI_2;
    if !(glide_angle.is_finite() && glide_angle.abs() < half_pi && glide_angle != 0.0) {
        return Err(Error::input(format!(
            "glide angle {:.3} deg: it must lie strictly between -90 and 90 deg and not be 0 (a level glide needs \
                thrust)",
            glide_angle.to_degrees()
        )));
    }
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::input(format!("speed {speed} m/s: it must be positive")));
    }
    if g.wing.cl_alpha == 0.0 {
        return Err(Error::input(
            "the wing set has cl_alpha = 0: its lift cannot be trimmed",
        ));
    }
    let t = glide_angle.tan();
    let k = g.half_rho_s();
    let (a, b, c) = (
        k * g.wing.cd_alpha2,
        k * g.wing.cl_alpha * t,
        k * (g.wing.cd0 + g.wing.cl0 * t),
    );
    let disc = 1.0 - 4.0 * a * c / (b * b);
    if disc < 0.0 {
        let (lo, hi) = forbidden_tan_range(g);
        return Err(Error::input(format!(
            "no steady glide at {:.2} deg with these coefficients: the drag is too large for a glide that \
             shallow; glides exist only below {:.2} deg (down) or above {:.2} deg (up)",
            glide_angle.to_degrees(),
            lo.atan().to_degrees(),
            hi.atan().to_degrees()
        )));
    }
    // The small-alpha root of K_D a^2 + K_L tan(xi) a + (K_D0 + K_L0 tan(xi)) = 0, in a form that
    // stays accurate when K_D is small.
    let alpha = -2.0 * c / (b * (1.0 + disc.sqrt()));
    let descending = glide_angle < 0.0;
    if (g.wing.cl(alpha) > 0.0) != descending {
        return Err(Error::input(format!(
            "the trim angle of attack {:.2} deg gives lift of the wrong sign for a glide {}",
            alpha.to_degrees(),
            if descending { "down" } else { "up" }
        )));
    }
    let pitch = glide_angle + alpha;
    let grav = g.env.gravity_m_s2;
    let h = g.hydro(speed, alpha);
    let m0 = (h.lift * alpha.cos() + h.drag * alpha.sin()) / (grav * pitch.cos());
    let (v1, v3) = (speed * alpha.cos(), speed * alpha.sin());
    // Moment equation, solved for r_p1 (the bracket is linear in it).
    let rest = g.gravity_moment_arm(pitch, Controls { m0_kg: m0, rp1_m: 0.0 });
    let rp1 = (h.moment + g.munk_moment(v1, v3) - grav * rest) / (grav * g.body.movable_mass_kg * pitch.cos());
    let controls = Controls { m0_kg: m0, rp1_m: rp1 };
    let forward = solve_steady(g, controls);
    let check = forward
        .glides
        .iter()
        .find(|s| (s.alpha_rad - alpha).abs() < 1e-6)
        .copied()
        .ok_or_else(|| {
            Error::input(format!(
                "internal check failed: solving forward from m0 = {m0} kg, r_p1 = {rp1} m did not return the design \
                    glide ({})",
                forward.reason.unwrap_or_default()
            ))
        })?;
    Ok(Design {
        controls,
        alpha_rad: alpha,
        pitch_rad: pitch,
        check,
    })
}
