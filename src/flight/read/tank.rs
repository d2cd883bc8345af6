//! A tank campaign's onboard logs as flight logs: one record (and one dive) per trial of the chosen
//! wing set that has a log, read through campaign.toml's `[log]` mapping ([`crate::onboard`]). The
//! net buoyancy is the trial's own: -m0 g while descending, turning linearly to +m0 g over the
//! pump's first run (the log's pump column); without a pump column only the descent (to the
//! deepest sample) is kept. The glider is the campaign's glider file with that wing set
//! ([`from_tank_glider`]).

use std::path::PathBuf;

use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::flight::log::{DiveCut, LeftOut, RawLog, Record, Sample};
use crate::flight::read::TANK_FORMAT;
use crate::model::flight::{AddedMass, DynamicPressure, FlightEnvironment, FlightGlider, FlightWing, Hull};
use crate::model::Glider;
use crate::onboard::{read_log, LogSample, OnboardLog};

use super::ReadOptions;

/// The flight model of a tank glider: its environment, the displaced water's mass and volume, its
/// wing set's lift and drag on the body's reference area, and its added masses as fractions.
pub fn from_tank_glider(g: &Glider) -> FlightGlider {
    let b = &g.body;
    let rho = g.env.water_density_kg_m3;
    FlightGlider {
        environment: FlightEnvironment {
            gravity_m_s2: g.env.gravity_m_s2,
            reference_density_kg_m3: rho,
            dynamic_pressure: DynamicPressure::Reference,
        },
        hull: Hull {
            mass_kg: b.displaced_mass_kg,
            volume_m3: b.displaced_mass_kg / rho,
            compressibility_per_pa: 0.0,
            thermal_expansion_per_k: 0.0,
            reference_temperature_c: 15.0,
        },
        wing: FlightWing {
            reference_area_m2: b.reference_area_m2,
            cd0: g.wing.cd0,
            cd_alpha2: g.wing.cd_alpha2,
            cl0: g.wing.cl0,
            cl_alpha: g.wing.cl_alpha,
            drag_q_exponent: 0.0,
            drag_reference_pa: 1.0,
        },
        added_mass: AddedMass {
            axial_fraction: b.added_mass_axial_kg / b.displaced_mass_kg,
            normal_fraction: b.added_mass_normal_kg / b.displaced_mass_kg,
        },
    }
}

/// Reads the logs of the campaign `paths[0]` names.
pub fn read(paths: &[PathBuf], opts: &ReadOptions) -> Result<RawLog> {
    let [dir] = paths else {
        return Err(Error::input("give one tank campaign folder"));
    };
    let campaign = Campaign::load(dir)?;
    let wing = match (&opts.wing, campaign.file.wings.as_slice()) {
        (Some(w), _) => {
            campaign
                .check_wing(w)
                .map_err(|e| e.in_file(&dir.join("campaign.toml")))?;
            w.clone()
        }
        (None, [only]) => only.clone(),
        (None, wings) => {
            return Err(Error::parameter(
                "wing",
                format!("the campaign has wing sets {wings:?}: name the one to fly"),
            ))
        }
    };
    let glider = crate::model::load_glider(&campaign.glider_path(), &wing)?;
    let mapping = campaign.log_mapping();
    if mapping.pitch.is_none() {
        return Err(Error::file(
            &dir.join("campaign.toml"),
            "[log] names no pitch column: flying the logs needs the pitch measured",
        ));
    }
    let mut log = RawLog {
        format: TANK_FORMAT.into(),
        glider: Some(from_tank_glider(&glider)),
        ..RawLog::default()
    };
    for t in campaign.trials.iter().filter(|t| t.wing == wing) {
        let Some(path) = &t.log else {
            log.left_out.push(LeftOut {
                dive: t.trial_id.clone(),
                reason: "no log".into(),
            });
            continue;
        };
        match read_log(path, &mapping, glider.env.rho_g()) {
            Ok(onboard) => {
                log.warnings.extend(onboard.warnings.iter().cloned());
                log.records.push(trial_record(&t.trial_id, &onboard, t.m0_kg, &glider));
            }
            Err(e) => log.left_out.push(LeftOut {
                dive: t.trial_id.clone(),
                reason: e.chain(),
            }),
        }
    }
    if log.records.is_empty() {
        return Err(Error::input(format!(
            "no trial of wing set {wing:?} has a log that can be read"
        )));
    }
    Ok(log)
}

/// One trial's log as a record, with its net buoyancy from m0 and the pump.
fn trial_record(id: &str, onboard: &OnboardLog, m0_kg: f64, g: &Glider) -> Record {
    let s = &onboard.samples;
    let pump_on = s.iter().position(|x| x.pump.is_some_and(|p| p > 0.5));
    let pump_off = pump_on.and_then(|on| {
        s[on..]
            .iter()
            .position(|x| x.pump.is_some_and(|p| p <= 0.5))
            .map(|k| on + k)
    });
    let deepest = s
        .iter()
        .enumerate()
        .max_by(|a, b| {
            a.1.depth_m
                .unwrap_or(f64::NAN)
                .total_cmp(&b.1.depth_m.unwrap_or(f64::NAN))
        })
        .map_or(s.len(), |(i, _)| i + 1);
    let has_pump = s.iter().any(|x| x.pump.is_some());
    let (start, end) = match (pump_on, pump_off) {
        (Some(on), Some(off)) => (s[on].t_s, s[off].t_s),
        (Some(on), None) => (s[on].t_s, s[s.len() - 1].t_s),
        _ => (f64::INFINITY, f64::INFINITY),
    };
    let keep = if has_pump { s.len() } else { deepest };
    let gravity = g.env.gravity_m_s2;
    let samples = s[..keep]
        .iter()
        .filter_map(|x: &LogSample| {
            let depth = x.depth_m?;
            let mut out = Sample::new(x.t_s, depth * g.env.rho_g(), x.pitch_deg?.to_radians());
            out.depth_m = depth;
            out.density_kg_m3 = g.env.water_density_kg_m3;
            let m0 = if x.t_s <= start {
                m0_kg
            } else if x.t_s >= end {
                -m0_kg
            } else {
                m0_kg - 2.0 * m0_kg * (x.t_s - start) / (end - start)
            };
            out.logged_buoyancy_n = -m0 * gravity;
            Some(out)
        })
        .collect();
    Record {
        name: id.to_string(),
        samples,
        cut: DiveCut::Whole,
        surface_hold: false,
    }
}
