//! Flight from a glider's own log: the steady glide at the measured pitch and the dynamics with the
//! pitch as a measured input, the way sea and lake gliders are flown (docs/model.md, "Flight from
//! logs").
//!
//! Principal types: a [`FlightGlider`] (TOML: [`FlightEnvironment`], [`Hull`], [`FlightWing`] and
//! [`AddedMass`]; the file `glidelab flight` starts from and writes), the [`Conditions`] of one log
//! sample, and the [`Flight`] they give. [`FlightGlider::net_buoyancy_n`] is the buoyancy force less
//! the weight, [`FlightGlider::steady`] the steady glide at a sample's pitch
//! (module `steady`), and [`integrate`] the dynamics over a stretch of samples
//! ([`Driving`], on a fixed step). The Seaglider's own flight-model constants map onto the wing both
//! ways ([`SeagliderHydro`]).
//!
//! Conventions are the project's: pitch nose up positive, the glide angle gamma = pitch - alpha
//! (negative descending), so the angle of attack is positive on a dive and negative on a climb;
//! vertical speeds here are positive up, as oceanographers give them (the depth rate's sign
//! reversed).

mod dynamics;
mod steady;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub use dynamics::{integrate, Driving};

/// Water and gravity for a flight model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightEnvironment {
    /// g (m/s^2).
    pub gravity_m_s2: f64,
    /// rho0 (kg/m^3): turns pressure into depth, and is the dynamic pressure's density where
    /// `dynamic_pressure` is "reference" or a sample has no in-situ density.
    pub reference_density_kg_m3: f64,
    /// Which density the dynamic pressure q = rho U^2 / 2 uses.
    #[serde(default)]
    pub dynamic_pressure: DynamicPressure,
}

/// The density of the dynamic pressure: the sample's own (gliderflight's choice) or rho0 (the
/// Seaglider basestation's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DynamicPressure {
    /// The in-situ density of each sample.
    #[default]
    InSitu,
    /// The reference density rho0.
    Reference,
}

/// The hull's mass and volume, with how the volume changes with pressure and temperature.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hull {
    /// m_g: the glider's mass (kg).
    pub mass_kg: f64,
    /// V_g: its volume at the surface and the reference temperature, the buoyancy engine at zero (m^3).
    pub volume_m3: f64,
    /// epsilon: relative volume lost per pascal of pressure (1/Pa).
    #[serde(default)]
    pub compressibility_per_pa: f64,
    /// Relative volume gained per kelvin (1/K).
    #[serde(default)]
    pub thermal_expansion_per_k: f64,
    /// The temperature at which `volume_m3` holds (deg C).
    #[serde(default = "fifteen")]
    pub reference_temperature_c: f64,
}

fn fifteen() -> f64 {
    15.0
}

/// Lift and drag of the whole glider, on a reference area (alpha in radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightWing {
    /// S: the area the coefficients refer to (m^2).
    pub reference_area_m2: f64,
    /// C_D0: drag at zero angle of attack, at the dynamic pressure `drag_reference_pa`.
    pub cd0: f64,
    /// C_D^alpha: drag growth with the square of the angle of attack (1/rad^2).
    pub cd_alpha2: f64,
    /// C_L0: lift at zero angle of attack (zero for a symmetric glider).
    #[serde(default)]
    pub cl0: f64,
    /// C_L^alpha: lift slope (1/rad); gliderflight's aw + ah.
    pub cl_alpha: f64,
    /// n: C_D0 scales as (q / q_ref)^n, the drag's Reynolds-number dependence (the Seaglider's
    /// hd_s, -0.25); zero for none.
    #[serde(default)]
    pub drag_q_exponent: f64,
    /// q_ref: the dynamic pressure at which `cd0` holds (Pa).
    #[serde(default = "one")]
    pub drag_reference_pa: f64,
}

fn one() -> f64 {
    1.0
}

/// Added masses of the dynamics, as fractions of the glider's mass (gliderflight's k1 and k2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddedMass {
    /// k1: added mass along the body axis over m_g.
    pub axial_fraction: f64,
    /// k2: added mass normal to the body axis over m_g.
    pub normal_fraction: f64,
}

impl Default for AddedMass {
    /// gliderflight's defaults (k1 0.2, k2 0.92).
    fn default() -> Self {
        AddedMass {
            axial_fraction: 0.2,
            normal_fraction: 0.92,
        }
    }
}

/// A flight model: what a glider's log needs beside its measurements.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightGlider {
    /// Water and gravity.
    pub environment: FlightEnvironment,
    /// Mass and volume.
    pub hull: Hull,
    /// Lift and drag.
    pub wing: FlightWing,
    /// Added masses (the dynamic model only).
    #[serde(default)]
    pub added_mass: AddedMass,
}

/// What one log sample says about the water and the glider.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Sea pressure (gauge, Pa).
    pub pressure_pa: f64,
    /// Pitch, nose up positive (rad).
    pub pitch_rad: f64,
    /// In-situ density (kg/m^3); NaN where not measured (the reference density is used).
    pub density_kg_m3: f64,
    /// Temperature (deg C); NaN where not measured (no thermal expansion).
    pub temperature_c: f64,
    /// Volume the buoyancy engine has added (m^3).
    pub pumped_m3: f64,
}

/// The glide at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Flight {
    /// Speed through the water U (m/s).
    pub speed_m_s: f64,
    /// Angle of attack alpha = pitch - gamma (rad).
    pub alpha_rad: f64,
    /// Glide angle gamma (rad), negative descending.
    pub glide_angle_rad: f64,
}

impl Flight {
    /// Horizontal speed U cos(gamma) (m/s).
    pub fn horizontal_m_s(&self) -> f64 {
        self.speed_m_s * self.glide_angle_rad.cos()
    }
    /// Vertical speed U sin(gamma), positive up (m/s).
    pub fn vertical_up_m_s(&self) -> f64 {
        self.speed_m_s * self.glide_angle_rad.sin()
    }
}

impl FlightWing {
    /// C_D0 at dynamic pressure `q_pa`: `cd0` times (q / q_ref)^n. Below [`DRAG_Q_FLOOR_PA`] the
    /// power is taken at the floor (it diverges at rest for a negative exponent, where the drag
    /// itself vanishes).
    pub fn cd0_at(&self, q_pa: f64) -> f64 {
        if self.drag_q_exponent == 0.0 {
            self.cd0
        } else {
            self.cd0 * (q_pa.max(DRAG_Q_FLOOR_PA) / self.drag_reference_pa).powf(self.drag_q_exponent)
        }
    }

    /// The Seaglider's constants on this wing: S = l^2, C_L^alpha = hd_a (180/pi), C_D0 = hd_b at
    /// q_ref = 1 Pa with n = hd_s, C_D^alpha = hd_c (180/pi)^2 (hd_a and hd_c are per degree).
    pub fn from_seaglider(hd: SeagliderHydro) -> Self {
        let per_rad = 180.0 / std::f64::consts::PI;
        FlightWing {
            reference_area_m2: hd.length_m * hd.length_m,
            cd0: hd.hd_b,
            cd_alpha2: hd.hd_c * per_rad * per_rad,
            cl0: 0.0,
            cl_alpha: hd.hd_a * per_rad,
            drag_q_exponent: hd.hd_s,
            drag_reference_pa: 1.0,
        }
    }

    /// The inverse of [`FlightWing::from_seaglider`]: the Seaglider's constants of this wing, with
    /// hd_b at q_ref = 1 Pa whatever this wing's q_ref, and l = sqrt(S). None where the wing has
    /// lift at zero angle of attack (the Seaglider's form has none).
    pub fn to_seaglider(&self) -> Option<SeagliderHydro> {
        if self.cl0 != 0.0 {
            return None;
        }
        let per_deg = std::f64::consts::PI / 180.0;
        Some(SeagliderHydro {
            hd_a: self.cl_alpha * per_deg,
            hd_b: self.cd0 * self.drag_reference_pa.powf(-self.drag_q_exponent),
            hd_c: self.cd_alpha2 * per_deg * per_deg,
            hd_s: self.drag_q_exponent,
            length_m: self.reference_area_m2.sqrt(),
        })
    }
}

/// Below this dynamic pressure (Pa) the drag's q power is taken at it: a glider at rest has no
/// drag, and (q / q_ref)^n with n < 0 would be infinite there.
pub const DRAG_Q_FLOOR_PA: f64 = 1e-3;

/// The Seaglider's onboard flight model (basestation `log_HD_A`, `log_HD_B`, `log_HD_C`, with
/// hd_s and the hull length l): lift hd_a q l^2 alpha_deg, drag (hd_b q^hd_s + hd_c alpha_deg^2) q l^2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeagliderHydro {
    /// Lift per degree of angle of attack.
    pub hd_a: f64,
    /// Drag at q = 1 Pa.
    pub hd_b: f64,
    /// Induced drag per degree squared.
    pub hd_c: f64,
    /// The drag's q exponent (-0.25 on Seagliders).
    pub hd_s: f64,
    /// The hull length l (m; 1.8 on Seagliders).
    pub length_m: f64,
}

impl FlightGlider {
    /// Reads and validates a flight-model TOML file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path)?;
        let g: FlightGlider = toml::from_str(&text).map_err(|e| Error::toml(path, e))?;
        g.validate().map_err(|e| e.in_file(path))?;
        Ok(g)
    }

    /// Serialises to TOML (reads back through [`FlightGlider::load`]).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a flight model always serialises")
    }

    /// Checks that every value is physical; the message names the key.
    pub fn validate(&self) -> Result<()> {
        let (e, h, w, a) = (&self.environment, &self.hull, &self.wing, &self.added_mass);
        let checks = [
            (
                "environment.gravity_m_s2",
                e.gravity_m_s2,
                e.gravity_m_s2 > 0.0,
                "must be positive",
            ),
            (
                "environment.reference_density_kg_m3",
                e.reference_density_kg_m3,
                e.reference_density_kg_m3 > 0.0,
                "must be positive",
            ),
            ("hull.mass_kg", h.mass_kg, h.mass_kg > 0.0, "must be positive"),
            ("hull.volume_m3", h.volume_m3, h.volume_m3 > 0.0, "must be positive"),
            ("hull.compressibility_per_pa", h.compressibility_per_pa, true, ""),
            ("hull.thermal_expansion_per_k", h.thermal_expansion_per_k, true, ""),
            ("hull.reference_temperature_c", h.reference_temperature_c, true, ""),
            (
                "wing.reference_area_m2",
                w.reference_area_m2,
                w.reference_area_m2 > 0.0,
                "must be positive",
            ),
            (
                "wing.cd0",
                w.cd0,
                w.cd0 > 0.0,
                "must be positive (a glider without drag has no steady glide)",
            ),
            (
                "wing.cd_alpha2",
                w.cd_alpha2,
                w.cd_alpha2 >= 0.0,
                "drag cannot be negative",
            ),
            ("wing.cl0", w.cl0, true, ""),
            ("wing.cl_alpha", w.cl_alpha, w.cl_alpha > 0.0, "must be positive"),
            (
                "wing.drag_q_exponent",
                w.drag_q_exponent,
                w.drag_q_exponent.abs() < 1.0,
                "must be between -1 and 1",
            ),
            (
                "wing.drag_reference_pa",
                w.drag_reference_pa,
                w.drag_reference_pa > 0.0,
                "must be positive",
            ),
            (
                "added_mass.axial_fraction",
                a.axial_fraction,
                a.axial_fraction >= 0.0,
                "must not be negative",
            ),
            (
                "added_mass.normal_fraction",
                a.normal_fraction,
                a.normal_fraction >= 0.0,
                "must not be negative",
            ),
        ];
        let problems: Vec<String> = checks
            .iter()
            .filter_map(|&(key, v, ok, what)| {
                if !v.is_finite() {
                    Some(format!("{key} = {v} is not a finite number"))
                } else if !ok {
                    Some(format!("{key} = {v}: {what}"))
                } else {
                    None
                }
            })
            .collect();
        if problems.is_empty() {
            Ok(())
        } else {
            Err(Error::input(problems.join("; ")))
        }
    }

    /// The hull's volume at the sample's pressure and temperature, with `bias_m3` added to the
    /// buoyancy engine's volume: (V_g + V_pumped + bias) exp(-epsilon p + a (T - T_ref)) (m^3).
    pub fn volume_m3(&self, c: &Conditions, bias_m3: f64) -> f64 {
        let h = &self.hull;
        let thermal = if c.temperature_c.is_finite() {
            h.thermal_expansion_per_k * (c.temperature_c - h.reference_temperature_c)
        } else {
            0.0
        };
        (h.volume_m3 + c.pumped_m3 + bias_m3) * (-h.compressibility_per_pa * c.pressure_pa + thermal).exp()
    }

    /// The in-situ density, or rho0 where the sample has none (kg/m^3).
    pub fn density_kg_m3(&self, c: &Conditions) -> f64 {
        if c.density_kg_m3.is_finite() {
            c.density_kg_m3
        } else {
            self.environment.reference_density_kg_m3
        }
    }

    /// Buoyancy less weight, g (rho V - m_g), positive up (N).
    pub fn net_buoyancy_n(&self, c: &Conditions, bias_m3: f64) -> f64 {
        self.environment.gravity_m_s2 * (self.density_kg_m3(c) * self.volume_m3(c, bias_m3) - self.hull.mass_kg)
    }

    /// The density of the dynamic pressure at a sample (kg/m^3).
    pub fn dynamic_pressure_density(&self, c: &Conditions) -> f64 {
        match self.environment.dynamic_pressure {
            DynamicPressure::InSitu => self.density_kg_m3(c),
            DynamicPressure::Reference => self.environment.reference_density_kg_m3,
        }
    }

    /// Depth (m) of a sea pressure (Pa): p / (rho0 g).
    pub fn depth_m(&self, pressure_pa: f64) -> f64 {
        pressure_pa / (self.environment.reference_density_kg_m3 * self.environment.gravity_m_s2)
    }

    /// The steady glide at pitch `pitch_rad` with net buoyancy `net_buoyancy_n` (positive up) and
    /// dynamic-pressure density `rho_q`, or None where there is none: the pitch points against the
    /// buoyancy (a turn), or is shallower than the best glide the polar allows (a stall).
    pub fn steady(&self, pitch_rad: f64, net_buoyancy_n: f64, rho_q: f64) -> Option<Flight> {
        steady::steady(&self.wing, pitch_rad, net_buoyancy_n, rho_q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seaglider_constants_map_both_ways() {
        let hd = SeagliderHydro {
            hd_a: 0.003836,
            hd_b: 0.010078,
            hd_c: 9.85e-6,
            hd_s: -0.25,
            length_m: 1.8,
        };
        let w = FlightWing::from_seaglider(hd);
        assert!((w.reference_area_m2 - 3.24).abs() < 1e-12);
        assert!((w.cl_alpha - 0.219787).abs() < 1e-6, "{}", w.cl_alpha);
        let back = w.to_seaglider().unwrap();
        for (a, b) in [
            (back.hd_a, hd.hd_a),
            (back.hd_b, hd.hd_b),
            (back.hd_c, hd.hd_c),
            (back.length_m, 1.8),
        ] {
            assert!((a - b).abs() < 1e-12 * b.abs().max(1.0), "{a} {b}");
        }
        // The same drag at another reference pressure: cd0 (q/q_ref)^n is unchanged.
        let moved = FlightWing {
            cd0: w.cd0_at(30.0),
            drag_reference_pa: 30.0,
            ..w
        };
        assert!((moved.cd0_at(55.0) - w.cd0_at(55.0)).abs() < 1e-15);
        assert!((moved.to_seaglider().unwrap().hd_b - hd.hd_b).abs() < 1e-12);
    }
}
