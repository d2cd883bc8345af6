//! The Seaglider basestation's per-dive netCDF files (netCDF-3 classic or netCDF-4), read through
//! the system's libnetcdf: one file is one dive ([`Record`]), and the file's constants describe the
//! glider ([`glider`]).
//!
//! Variables read: `ctd_time` (s), `ctd_pressure` (dbar), `ctd_depth` (m), `eng_pitchAng` (deg) and
//! `eng_vbdCC` (cm^3) on the engineering grid `time` (interpolated to `ctd_time` where the grids
//! differ), `density_insitu` (kg/m^3, whatever its units attribute says), `temperature` (deg C), and
//! the basestation's own `buoyancy` (g) and modelled `speed` (cm/s) where present. Constants:
//! `log_HD_A`, `log_HD_B`, `log_HD_C`, `sg_cal_mass` (kg), `sg_cal_volmax` (cm^3), `sg_cal_rho0`,
//! `sg_cal_abs_compress` (1/dbar), and `sg_cal_therm_expan`, `sg_cal_temp_ref`, `sg_cal_hd_s` where
//! present (else the basestation's defaults).

use std::path::Path;

use crate::error::{Error, Result};
use crate::flight::log::{DiveCut, Record, Sample};
use crate::model::flight::{
    AddedMass, DynamicPressure, FlightEnvironment, FlightGlider, FlightWing, Hull, SeagliderHydro,
};
use crate::units::{factor, Dim};

/// The basestation's gravity (m/s^2).
pub const GRAVITY_M_S2: f64 = 9.82;
/// The Seaglider's hull length, the l of its drag and lift (m).
pub const HULL_LENGTH_M: f64 = 1.8;
/// The basestation's defaults where a file does not give them: the drag's q exponent, the hull's
/// thermal expansion (1/K) and its reference temperature (deg C).
pub const DEFAULT_HD_S: f64 = -0.25;
/// See [`DEFAULT_HD_S`].
pub const DEFAULT_THERMAL_EXPANSION_PER_K: f64 = 70.5e-6;
/// See [`DEFAULT_HD_S`].
pub const DEFAULT_TEMPERATURE_REF_C: f64 = 15.0;
/// Values beyond this are netCDF's default fill value, not data.
const FILL_ABOVE: f64 = 1e30;

/// An open Seaglider file, for reading variables with errors that name the file and the variable.
struct Nc<'a> {
    path: &'a Path,
    file: netcdf::File,
}

impl Nc<'_> {
    fn values(&self, name: &str) -> Result<Option<Vec<f64>>> {
        let Some(var) = self.file.variable(name) else {
            return Ok(None);
        };
        let what = || format!("variable \"{name}\"");
        let mut v: Vec<f64> = var
            .get_values::<f64, _>(..)
            .map_err(|e| Error::netcdf(self.path, what(), e))?;
        let fill = var.fill_value::<f64>().ok().flatten();
        for x in &mut v {
            if Some(*x) == fill || x.abs() > FILL_ABOVE {
                *x = f64::NAN;
            }
        }
        Ok(Some(v))
    }

    fn required(&self, name: &str, what: &str) -> Result<Vec<f64>> {
        self.values(name)?.ok_or_else(|| {
            Error::file(
                self.path,
                format!("no variable \"{name}\" ({what}): not a Seaglider basestation file, or one without it"),
            )
        })
    }

    fn constant(&self, name: &str) -> Result<Option<f64>> {
        Ok(self
            .values(name)?
            .and_then(|v| v.first().copied())
            .filter(|v| v.is_finite()))
    }

    fn required_constant(&self, name: &str, what: &str) -> Result<f64> {
        self.constant(name)?
            .ok_or_else(|| Error::file(self.path, format!("no constant \"{name}\" ({what})")))
    }

    fn dimension(&self, name: &str) -> Option<String> {
        self.file.variable(name)?.dimensions().first().map(|d| d.name())
    }
}

fn open(path: &Path) -> Result<Nc<'_>> {
    let file = netcdf::open(path).map_err(|e| Error::netcdf(path, "cannot open as netCDF", e))?;
    Ok(Nc { path, file })
}

/// Reads one dive file; the second value counts the samples left out for a missing time or
/// pressure (a missing pitch is kept, and masked).
pub fn read(path: &Path) -> Result<(Record, usize)> {
    let nc = open(path)?;
    let t = nc.required("ctd_time", "the CTD's time, s")?;
    let p = nc.required("ctd_pressure", "sea pressure, dbar")?;
    let depth = nc.values("ctd_depth")?;
    let eng_t = nc.required("time", "the engineering samples' time, s")?;
    let on_ctd = |name: &str, what: &str, required: bool| -> Result<Option<Vec<f64>>> {
        let v = if required {
            Some(nc.required(name, what)?)
        } else {
            nc.values(name)?
        };
        Ok(v.map(|v| {
            if nc.dimension(name) == nc.dimension("ctd_time") && v.len() == t.len() {
                v
            } else {
                t.iter().map(|&x| crate::stats::interpolate(&eng_t, &v, x)).collect()
            }
        }))
    };
    let pitch = on_ctd("eng_pitchAng", "pitch, deg", true)?.expect("required");
    if pitch.iter().all(|v| !v.is_finite()) {
        return Err(Error::file(
            path,
            "variable \"eng_pitchAng\" (pitch): every value is missing",
        ));
    }
    if p.iter().all(|v| !v.is_finite()) {
        return Err(Error::file(path, "variable \"ctd_pressure\": every value is missing"));
    }
    let vbd = on_ctd("eng_vbdCC", "buoyancy engine, cm^3", false)?;
    let rho = nc.values("density_insitu")?;
    let temperature = nc.values("temperature")?;
    let buoyancy = nc.values("buoyancy")?;
    let speed = nc.values("speed")?;
    let same = |v: &Option<Vec<f64>>, name: &str| -> Result<()> {
        match v {
            Some(v) if v.len() != t.len() => Err(Error::file(
                path,
                format!("variable \"{name}\" has {} values, \"ctd_time\" {}", v.len(), t.len()),
            )),
            _ => Ok(()),
        }
    };
    for (v, name) in [
        (&depth, "ctd_depth"),
        (&rho, "density_insitu"),
        (&temperature, "temperature"),
    ] {
        same(v, name)?;
    }
    same(&Some(p.clone()), "ctd_pressure")?;
    same(&buoyancy, "buoyancy")?;
    same(&speed, "speed")?;
    let (dbar, cc, gram, cm_s) = (
        factor(Dim::Pressure, "dbar").expect("a unit"),
        factor(Dim::Volume, "cc").expect("a unit"),
        factor(Dim::Mass, "g").expect("a unit"),
        factor(Dim::Speed, "cm/s").expect("a unit"),
    );
    let at = |v: &Option<Vec<f64>>, i: usize| v.as_ref().map_or(f64::NAN, |v| v[i]);
    let mut samples: Vec<Sample> = Vec::with_capacity(t.len());
    let mut dropped = 0;
    for i in 0..t.len() {
        let mut s = Sample::new(t[i], p[i] * dbar, pitch[i].to_radians());
        s.depth_m = at(&depth, i);
        s.density_kg_m3 = at(&rho, i);
        s.temperature_c = at(&temperature, i);
        s.pumped_m3 = at(&vbd, i) * cc;
        s.logged_buoyancy_n = at(&buoyancy, i) * gram * GRAVITY_M_S2;
        s.peer_speed_m_s = at(&speed, i) * cm_s;
        let after = samples.last().is_none_or(|q| s.t_s > q.t_s);
        if !(s.t_s.is_finite() && s.pressure_pa.is_finite() && after) {
            dropped += 1;
            continue;
        }
        if vbd.is_some() && !s.pumped_m3.is_finite() {
            dropped += 1;
            continue;
        }
        if vbd.is_none() {
            s.pumped_m3 = 0.0;
        }
        samples.push(s);
    }
    Ok((Record::from_file(path, samples, DiveCut::Whole), dropped))
}

/// The glider a dive file describes: its onboard flight model and hull constants, with the
/// basestation's conventions (the dynamic pressure on rho0, g = 9.82 m/s^2).
pub fn glider(path: &Path) -> Result<FlightGlider> {
    let nc = open(path)?;
    let hd = SeagliderHydro {
        hd_a: nc.required_constant("log_HD_A", "lift per degree")?,
        hd_b: nc.required_constant("log_HD_B", "drag")?,
        hd_c: nc.required_constant("log_HD_C", "induced drag per degree squared")?,
        hd_s: nc.constant("sg_cal_hd_s")?.unwrap_or(DEFAULT_HD_S),
        length_m: HULL_LENGTH_M,
    };
    let cc = factor(Dim::Volume, "cc").expect("a unit");
    let per_dbar_to_per_pa = 1.0 / factor(Dim::Pressure, "dbar").expect("a unit");
    Ok(FlightGlider {
        environment: FlightEnvironment {
            gravity_m_s2: GRAVITY_M_S2,
            reference_density_kg_m3: nc.required_constant("sg_cal_rho0", "reference density, kg/m^3")?,
            dynamic_pressure: DynamicPressure::Reference,
        },
        hull: Hull {
            mass_kg: nc.required_constant("sg_cal_mass", "mass, kg")?,
            volume_m3: nc.required_constant("sg_cal_volmax", "volume, cm^3")? * cc,
            compressibility_per_pa: nc.required_constant("sg_cal_abs_compress", "compressibility, 1/dbar")?
                * per_dbar_to_per_pa,
            thermal_expansion_per_k: nc
                .constant("sg_cal_therm_expan")?
                .unwrap_or(DEFAULT_THERMAL_EXPANSION_PER_K),
            reference_temperature_c: nc.constant("sg_cal_temp_ref")?.unwrap_or(DEFAULT_TEMPERATURE_REF_C),
        },
        wing: FlightWing::from_seaglider(hd),
        added_mass: AddedMass::default(),
    })
}
