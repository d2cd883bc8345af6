//! Glider description files (TOML, SI units) and the typed parameters they hold: a [`GliderFile`]
//! has an [`Environment`], a [`Body`] and named [`Wing`] sets; one wing set picked gives a
//! [`Glider`].

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Water and gravity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Water density rho (kg/m^3).
    pub water_density_kg_m3: f64,
    /// Gravity g (m/s^2).
    pub gravity_m_s2: f64,
}

impl Environment {
    /// Fresh water at standard gravity: what a log's pressure means when no glider file says.
    pub(crate) const FRESH_WATER: Environment = Environment {
        water_density_kg_m3: 1000.0,
        gravity_m_s2: 9.81,
    };

    /// Water density times gravity (Pa per metre of depth).
    pub fn rho_g(&self) -> f64 {
        self.water_density_kg_m3 * self.gravity_m_s2
    }
}

/// Masses, geometry and inertia of the hull (docs/model.md, "Masses and geometry").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// The hull's length (m).
    pub length_m: f64,
    /// m: mass of the displaced water.
    pub displaced_mass_kg: f64,
    /// m_bar: the internal movable mass.
    pub movable_mass_kg: f64,
    /// m_f1: added mass along the body axis.
    pub added_mass_axial_kg: f64,
    /// m_f3: added mass normal to the body axis.
    pub added_mass_normal_kg: f64,
    /// r_cg: offset of the stationary mass's centre of gravity below the centre of buoyancy.
    pub cg_offset_m: f64,
    /// r_p3: offset of the movable mass along z_b.
    pub movable_mass_z_m: f64,
    /// k1: the excess mass sits at x = k1 m0.
    pub excess_mass_x_m_per_kg: f64,
    /// k3: the excess mass sits at z = k3.
    pub excess_mass_z_m: f64,
    /// S: characteristic area of the hydrodynamic coefficients.
    pub reference_area_m2: f64,
    /// J2: pitch inertia including added inertia (dynamics only).
    pub pitch_inertia_kg_m2: f64,
    /// K_q: pitch damping (dynamics only; negative).
    pub pitch_damping_n_m_s: f64,
}

impl Body {
    /// m_s = m - m_bar, the stationary mass.
    pub(crate) fn stationary_mass_kg(&self) -> f64 {
        self.displaced_mass_kg - self.movable_mass_kg
    }
}

/// The six hydrodynamic coefficients of one wing set (alpha in radians; C_M in metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wing {
    /// C_D0: drag at zero angle of attack.
    pub cd0: f64,
    /// C_D^alpha: drag growth with the square of the angle of attack (1/rad^2).
    pub cd_alpha2: f64,
    /// C_L0: lift at zero angle of attack.
    pub cl0: f64,
    /// C_L^alpha: lift slope (1/rad).
    pub cl_alpha: f64,
    /// C_M0: pitch moment at zero angle of attack (m).
    pub cm0: f64,
    /// C_M^alpha: pitch-moment slope (m/rad).
    pub cm_alpha: f64,
}

/// Names of the coefficients, in the order of [`Wing::to_array`].
pub const COEFFICIENT_NAMES: [&str; 6] = ["cd0", "cd_alpha2", "cl0", "cl_alpha", "cm0", "cm_alpha"];

impl Wing {
    /// C_D at angle of attack `alpha` (rad).
    pub fn cd(&self, alpha: f64) -> f64 {
        self.cd0 + self.cd_alpha2 * alpha * alpha
    }
    /// C_L at angle of attack `alpha` (rad).
    pub fn cl(&self, alpha: f64) -> f64 {
        self.cl0 + self.cl_alpha * alpha
    }
    /// C_M at angle of attack `alpha` (rad).
    pub fn cm(&self, alpha: f64) -> f64 {
        self.cm0 + self.cm_alpha * alpha
    }
    /// The coefficients in the order of [`COEFFICIENT_NAMES`].
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.cd0,
            self.cd_alpha2,
            self.cl0,
            self.cl_alpha,
            self.cm0,
            self.cm_alpha,
        ]
    }
    /// The coefficients from an array in the order of [`COEFFICIENT_NAMES`].
    pub fn from_array(a: [f64; 6]) -> Self {
        Wing {
            cd0: a[0],
            cd_alpha2: a[1],
            cl0: a[2],
            cl_alpha: a[3],
            cm0: a[4],
            cm_alpha: a[5],
        }
    }
}

/// A glider description file: environment, body and any number of named wing sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GliderFile {
    /// Water and gravity.
    pub environment: Environment,
    /// The hull.
    pub body: Body,
    /// The wing sets by name.
    pub wings: BTreeMap<String, Wing>,
}

/// Everything the model needs for one wing set: the physics of one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Glider {
    /// Water and gravity.
    pub env: Environment,
    /// The hull.
    pub body: Body,
    /// The wing set's coefficients.
    pub wing: Wing,
}

impl GliderFile {
    /// Reads and validates a glider TOML file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path)?;
        let file: GliderFile = toml::from_str(&text).map_err(|e| Error::toml(path, e))?;
        file.validate().map_err(|e| e.in_file(path))?;
        Ok(file)
    }

    /// Parses and validates glider TOML text.
    pub fn parse(text: &str) -> Result<Self> {
        let file: GliderFile = toml::from_str(text).map_err(|e| Error::input(e.to_string().trim_end()))?;
        file.validate()?;
        Ok(file)
    }

    /// Checks that every value is physical; the message names the offending key.
    pub(crate) fn validate(&self) -> Result<()> {
        let e = &self.environment;
        let b = &self.body;
        let problems = std::cell::RefCell::new(Vec::new());
        let check = |key: &str, value: f64, ok: bool, what: &str| {
            if !value.is_finite() {
                problems
                    .borrow_mut()
                    .push(format!("{key} = {value} is not a finite number"));
            } else if !ok {
                problems.borrow_mut().push(format!("{key} = {value}: {what}"));
            }
        };
        check(
            "environment.water_density_kg_m3",
            e.water_density_kg_m3,
            e.water_density_kg_m3 > 0.0,
            "must be positive",
        );
        check(
            "environment.gravity_m_s2",
            e.gravity_m_s2,
            e.gravity_m_s2 > 0.0,
            "must be positive",
        );
        check("body.length_m", b.length_m, b.length_m > 0.0, "must be positive");
        check(
            "body.displaced_mass_kg",
            b.displaced_mass_kg,
            b.displaced_mass_kg > 0.0,
            "must be positive",
        );
        check(
            "body.movable_mass_kg",
            b.movable_mass_kg,
            b.movable_mass_kg > 0.0,
            "must be positive",
        );
        check(
            "body.movable_mass_kg",
            b.movable_mass_kg,
            b.movable_mass_kg < b.displaced_mass_kg,
            "must be smaller than body.displaced_mass_kg",
        );
        check(
            "body.added_mass_axial_kg",
            b.added_mass_axial_kg,
            b.added_mass_axial_kg >= 0.0,
            "must not be negative",
        );
        check(
            "body.added_mass_normal_kg",
            b.added_mass_normal_kg,
            b.added_mass_normal_kg >= 0.0,
            "must not be negative",
        );
        check("body.cg_offset_m", b.cg_offset_m, true, "");
        check("body.movable_mass_z_m", b.movable_mass_z_m, true, "");
        check("body.excess_mass_x_m_per_kg", b.excess_mass_x_m_per_kg, true, "");
        check("body.excess_mass_z_m", b.excess_mass_z_m, true, "");
        check(
            "body.reference_area_m2",
            b.reference_area_m2,
            b.reference_area_m2 > 0.0,
            "must be positive",
        );
        check(
            "body.pitch_inertia_kg_m2",
            b.pitch_inertia_kg_m2,
            b.pitch_inertia_kg_m2 > 0.0,
            "must be positive",
        );
        check(
            "body.pitch_damping_n_m_s",
            b.pitch_damping_n_m_s,
            b.pitch_damping_n_m_s <= 0.0,
            "must be zero or negative (a damping moment K_q q opposes the pitch rate)",
        );
        if self.wings.is_empty() {
            problems
                .borrow_mut()
                .push("no wing set: add at least one [wings.NAME] table".to_string());
        }
        for (name, w) in &self.wings {
            for (key, v) in COEFFICIENT_NAMES.iter().zip(w.to_array()) {
                check(&format!("wings.{name}.{key}"), v, true, "");
            }
            check(
                &format!("wings.{name}.cd0"),
                w.cd0,
                w.cd0 >= 0.0,
                "drag cannot be negative",
            );
            check(
                &format!("wings.{name}.cd_alpha2"),
                w.cd_alpha2,
                w.cd_alpha2 >= 0.0,
                "drag cannot be negative",
            );
        }
        let problems = problems.into_inner();
        if problems.is_empty() {
            Ok(())
        } else {
            Err(Error::input(problems.join("; ")))
        }
    }

    /// The configuration with wing set `name`; the error lists the wing sets there are.
    pub fn glider(&self, name: &str) -> Result<Glider> {
        let wing = self.wings.get(name).ok_or_else(|| {
            Error::input(format!(
                "no wing set '{name}' (this file has: {})",
                self.wings.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })?;
        Ok(Glider {
            env: self.environment,
            body: self.body,
            wing: *wing,
        })
    }

    /// Serialises back to TOML (round-trips through [`GliderFile::parse`]).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a glider file always serialises")
    }
}

/// Loads `path` and picks wing set `wing`, with errors naming the file.
pub fn load_glider(path: &Path, wing: &str) -> Result<Glider> {
    GliderFile::load(path)?.glider(wing).map_err(|e| e.in_file(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../datasets/gliders/reference-miniature.toml");

    #[test]
    fn shipped_files_parse() {
        let f = GliderFile::parse(GOOD).unwrap();
        assert_eq!(f.wings.len(), 2);
        let g = f.glider("large").unwrap();
        assert_eq!(g.body.displaced_mass_kg, 3.0);
        assert_eq!(g.wing.cl_alpha, 5.0);
        let s = GliderFile::parse(include_str!("../../datasets/gliders/slocum-leonard-graver.toml")).unwrap();
        assert_eq!(s.glider("default").unwrap().body.added_mass_normal_kg, 70.0);
        assert_eq!(GliderFile::parse(&f.to_toml()).unwrap(), f);
    }

    #[test]
    fn unknown_and_missing_keys_are_named() {
        let unknown = GOOD.replace("cg_offset_m", "cg_offset_m = 0.0\ncg_ofset_m");
        let e = GliderFile::parse(&unknown).unwrap_err().to_string();
        assert!(e.contains("cg_ofset_m"), "{e}");
        let missing: String = GOOD
            .lines()
            .filter(|l| !l.starts_with("reference_area_m2"))
            .collect::<Vec<_>>()
            .join("\n");
        let e = GliderFile::parse(&missing).unwrap_err().to_string();
        assert!(e.contains("reference_area_m2"), "{e}");
    }

    #[test]
    fn non_physical_values_are_named() {
        let neg = GOOD.replace("displaced_mass_kg = 3.0", "displaced_mass_kg = -3.0");
        let e = GliderFile::parse(&neg).unwrap_err().to_string();
        assert!(e.contains("body.displaced_mass_kg = -3"), "{e}");
        let zero = GOOD.replace("reference_area_m2 = 0.03", "reference_area_m2 = 0.0");
        let e = GliderFile::parse(&zero).unwrap_err().to_string();
        assert!(e.contains("body.reference_area_m2 = 0: must be positive"), "{e}");
        let f = GliderFile::parse(GOOD).unwrap();
        assert!(f.glider("medium").unwrap_err().to_string().contains("large, small"));
    }
}
