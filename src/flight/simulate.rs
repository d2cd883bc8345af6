//! Simulated dives with known truth, for the coverage tests and the benchmarks ([`simulate`] from a
//! [`DiveSpec`]): a glider yo-ing between the surface and a depth on the steady glide of a known
//! [`FlightGlider`], through water that moves up and down (a Gauss-Markov vertical velocity with a
//! correlation time, as internal waves do) and whose density grows with depth, logged with a noisy
//! pressure sensor and pitch sensor.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::error::{Error, Result};
use crate::flight::log::{DiveCut, RawLog, Record, Sample};
use crate::model::flight::{Conditions, FlightGlider};

/// A glide leg longer than this many samples means the glider does not reach its turn (its
/// buoyancy points the wrong way, or it cannot fly at the pitch): the simulation stops there.
const MAX_LEG_SAMPLES: usize = 100_000;

/// What to simulate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiveSpec {
    /// How many dives.
    pub dives: usize,
    /// How deep each dives (m).
    pub depth_m: f64,
    /// The log's sampling interval (s).
    pub sample_s: f64,
    /// |pitch| on the straight glides (deg).
    pub pitch_deg: f64,
    /// The buoyancy engine's volume on the climb, minus that on the dive (m^3), in equal halves.
    pub pumped_m3: f64,
    /// Standard deviation of the water's vertical velocity (m/s).
    pub current_sd_m_s: f64,
    /// Its correlation time (s).
    pub current_time_s: f64,
    /// The pressure sensor's noise (Pa).
    pub pressure_noise_pa: f64,
    /// The pitch sensor's noise (deg).
    pub pitch_noise_deg: f64,
    /// Spread of each dive's true volume bias about zero (m^3).
    pub bias_sd_m3: f64,
    /// Surface density and its growth with depth (kg/m^3, kg/m^3 per m).
    pub density: (f64, f64),
}

impl DiveSpec {
    /// Ten 100 m dives sampled every 4 s, pitch 25 deg, 400 cm^3 of buoyancy engine, water moving
    /// 1 cm/s up and down with a two-minute correlation time, a 20 Pa pressure noise (2 mm) and
    /// 0.2 deg of pitch noise.
    pub fn sea() -> Self {
        DiveSpec {
            dives: 10,
            depth_m: 100.0,
            sample_s: 4.0,
            pitch_deg: 25.0,
            pumped_m3: 400e-6,
            current_sd_m_s: 0.01,
            current_time_s: 120.0,
            pressure_noise_pa: 20.0,
            pitch_noise_deg: 0.2,
            bias_sd_m3: 0.0,
            density: (1004.0, 0.002),
        }
    }
}

/// Simulates `spec.dives` dives of `g` (one record, cut at its dive starts) with the random
/// numbers of `seed`; returns the log and each dive's true volume bias, or an error where the
/// glider cannot reach a turn (it is not ballasted for the water of `spec.density`).
pub fn simulate(g: &FlightGlider, spec: &DiveSpec, seed: u64) -> Result<(RawLog, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let unit = Normal::new(0.0, 1.0).expect("a unit normal");
    let rho_g = g.environment.reference_density_kg_m3 * g.environment.gravity_m_s2;
    // Euler steps of the depth, several per sample; the current is an Ornstein-Uhlenbeck process.
    let sub = 4;
    let h = spec.sample_s / sub as f64;
    let decay = (-h / spec.current_time_s).exp();
    let kick = spec.current_sd_m_s * (1.0 - decay * decay).sqrt();
    let mut current = spec.current_sd_m_s * unit.sample(&mut rng);
    let (mut t, mut z) = (0.0, 0.0_f64);
    let mut samples = Vec::new();
    let mut starts = Vec::new();
    let mut biases = Vec::new();
    for _ in 0..spec.dives {
        starts.push(samples.len());
        let bias = spec.bias_sd_m3 * unit.sample(&mut rng);
        biases.push(bias);
        for descending in [true, false] {
            let sign = if descending { -1.0 } else { 1.0 };
            let pitch = sign * spec.pitch_deg.to_radians();
            let pumped = sign * 0.5 * spec.pumped_m3;
            for leg_sample in 0.. {
                if leg_sample == MAX_LEG_SAMPLES {
                    let leg = if descending { "dive" } else { "climb" };
                    return Err(Error::parameter(
                        "density",
                        format!("the simulated glider does not {leg}: its net buoyancy or pitch points the wrong way"),
                    ));
                }
                let c = Conditions {
                    pressure_pa: z.max(0.0) * rho_g,
                    pitch_rad: pitch,
                    density_kg_m3: spec.density.0 + spec.density.1 * z.max(0.0),
                    temperature_c: f64::NAN,
                    pumped_m3: pumped,
                };
                let b = g.net_buoyancy_n(&c, bias);
                let rho_q = g.dynamic_pressure_density(&c);
                let up = g.steady(pitch, b, rho_q).map_or(0.0, |f| f.vertical_up_m_s());
                let mut s = Sample::new(t, c.pressure_pa + spec.pressure_noise_pa * unit.sample(&mut rng), pitch);
                s.pitch_rad += spec.pitch_noise_deg.to_radians() * unit.sample(&mut rng);
                s.density_kg_m3 = c.density_kg_m3;
                s.pumped_m3 = pumped;
                samples.push(s);
                for _ in 0..sub {
                    z -= (up + current) * h;
                    current = decay * current + kick * unit.sample(&mut rng);
                }
                t += spec.sample_s;
                if (descending && z >= spec.depth_m) || (!descending && z <= 0.0) {
                    break;
                }
            }
        }
    }
    let record = Record {
        name: "simulated".into(),
        samples,
        cut: DiveCut::Starts(starts),
        surface_hold: true,
    };
    let log = RawLog {
        format: "simulated dives".into(),
        records: vec![record],
        ..RawLog::default()
    };
    Ok((log, biases))
}
