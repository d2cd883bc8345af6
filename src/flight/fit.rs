//! The flight fit: which [`Parameter`]s, how the measurements are weighted ([`Weighting`]), and
//! [`fit`], which runs the crate's Levenberg-Marquardt solver on a [`FlightProblem`] through argmin's
//! executor, re-estimating each measurement's noise between rounds under [`Weighting::Noise`].
//! Principal types: the [`FitOptions`] and the [`Fitted`] result.

use argmin::core::{Executor, State};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::flight::fly::ModelKind;
use crate::flight::log::FlightLog;
use crate::flight::mask::Mask;
use crate::flight::problem::{FlightProblem, Weights};
use crate::lm::LevenbergMarquardt;

pub use crate::artifact::Weighting;
use crate::model::flight::FlightGlider;

/// A parameter `glidelab flight --fit` can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parameter {
    /// C_D0.
    Cd0,
    /// C_D^alpha (1/rad^2).
    CdAlpha2,
    /// C_L^alpha (1/rad).
    ClAlpha,
    /// The glider's mass (kg).
    Mass,
    /// The hull's volume (m^3).
    Volume,
    /// The hull's compressibility (1/Pa).
    Compressibility,
    /// The hull's thermal expansion (1/K).
    ThermalExpansion,
    /// A volume bias per dive (m^3): the buoyancy engine's offset, which the Seaglider basestation
    /// fits dive by dive.
    VolumeBias,
}

impl Parameter {
    /// Every parameter, in the order reports list them.
    pub const ALL: [Parameter; 8] = [
        Parameter::Cd0,
        Parameter::CdAlpha2,
        Parameter::ClAlpha,
        Parameter::Mass,
        Parameter::Volume,
        Parameter::Compressibility,
        Parameter::ThermalExpansion,
        Parameter::VolumeBias,
    ];

    /// Its name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Parameter::Cd0 => "cd0",
            Parameter::CdAlpha2 => "cd_alpha2",
            Parameter::ClAlpha => "cl_alpha",
            Parameter::Mass => "mass",
            Parameter::Volume => "volume",
            Parameter::Compressibility => "compressibility",
            Parameter::ThermalExpansion => "thermal_expansion",
            Parameter::VolumeBias => "volume_bias",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Parameter::Cd0 => "",
            Parameter::CdAlpha2 => "1/rad^2",
            Parameter::ClAlpha => "1/rad",
            Parameter::Mass => "kg",
            Parameter::Volume | Parameter::VolumeBias => "m^3",
            Parameter::Compressibility => "1/Pa",
            Parameter::ThermalExpansion => "1/K",
        }
    }

    /// The parameter a name stands for; the error lists the names.
    pub fn parse(name: &str) -> Result<Self> {
        Parameter::ALL
            .into_iter()
            .find(|p| p.name() == name.trim())
            .ok_or_else(|| {
                let names: Vec<&str> = Parameter::ALL.iter().map(|p| p.name()).collect();
                Error::parameter(
                    "fit",
                    format!("unknown parameter {name:?} (known: {})", names.join(", ")),
                )
            })
    }

    /// A typical size, below which the forward differences' step does not shrink.
    pub fn scale(self) -> f64 {
        match self {
            Parameter::Cd0 => 0.01,
            Parameter::CdAlpha2 | Parameter::ClAlpha => 1.0,
            Parameter::Mass => 1.0,
            Parameter::Volume => 1e-3,
            Parameter::Compressibility => 1e-10,
            Parameter::ThermalExpansion => 1e-5,
            Parameter::VolumeBias => 1e-6,
        }
    }

    /// Its value in `g` (a dive's volume bias is not the glider's: zero).
    pub fn get(self, g: &FlightGlider) -> f64 {
        match self {
            Parameter::Cd0 => g.wing.cd0,
            Parameter::CdAlpha2 => g.wing.cd_alpha2,
            Parameter::ClAlpha => g.wing.cl_alpha,
            Parameter::Mass => g.hull.mass_kg,
            Parameter::Volume => g.hull.volume_m3,
            Parameter::Compressibility => g.hull.compressibility_per_pa,
            Parameter::ThermalExpansion => g.hull.thermal_expansion_per_k,
            Parameter::VolumeBias => 0.0,
        }
    }

    /// Sets its value in `g` (a no-op for the volume bias).
    pub fn set(self, g: &mut FlightGlider, v: f64) {
        match self {
            Parameter::Cd0 => g.wing.cd0 = v,
            Parameter::CdAlpha2 => g.wing.cd_alpha2 = v,
            Parameter::ClAlpha => g.wing.cl_alpha = v,
            Parameter::Mass => g.hull.mass_kg = v,
            Parameter::Volume => g.hull.volume_m3 = v,
            Parameter::Compressibility => g.hull.compressibility_per_pa = v,
            Parameter::ThermalExpansion => g.hull.thermal_expansion_per_k = v,
            Parameter::VolumeBias => {}
        }
    }

    /// Whether it changes the buoyancy through the hull (and so needs the volume model).
    pub fn is_hull(self) -> bool {
        matches!(
            self,
            Parameter::Mass
                | Parameter::Volume
                | Parameter::Compressibility
                | Parameter::ThermalExpansion
                | Parameter::VolumeBias
        )
    }
}

/// What a flight fit fits, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// The parameters fitted (the others hold the glider file's values).
    pub parameters: Vec<Parameter>,
    /// Steady or dynamic.
    pub kind: ModelKind,
    /// How the measurements are weighted.
    pub weighting: Weighting,
    /// Whether a measured speed through the water (where the log has one) is fitted too.
    pub use_speed: bool,
}

/// A fitted flight model.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The fitted glider.
    pub glider: FlightGlider,
    /// Every dive's volume bias (m^3; the held value where not fitted).
    pub biases: Vec<f64>,
    /// The parameter vector (the globals, then the fitted biases).
    pub p: Vec<f64>,
    /// The weights of the last round.
    pub weights: Weights,
    /// J^T J at the solution (weighted).
    pub jtj: DMatrix<f64>,
    /// The weighted cost at the solution.
    pub cost: f64,
    /// How many weighted residuals.
    pub residuals: usize,
    /// Levenberg-Marquardt iterations, over all rounds.
    pub iterations: u64,
}

/// Levenberg-Marquardt's stopping tolerance on the relative cost decrease.
const LM_TOLERANCE: f64 = 1e-12;
/// Iterations allowed to one round.
const MAX_ITERATIONS: u64 = 100;
/// Rounds of noise re-estimation at most (they settle in two or three).
const NOISE_ROUNDS: usize = 5;
/// The noise estimates have settled when they change by less than this share.
const NOISE_SETTLED: f64 = 0.01;
/// The smallest noise a measurement is credited with (m/s).
const NOISE_FLOOR_M_S: f64 = 1e-4;

/// Fits `problem` from its parameter vector `start`, re-weighting by the residuals' noise under
/// [`Weighting::Noise`].
pub fn fit(mut problem: FlightProblem, start: Vec<f64>, weighting: Weighting) -> Result<Fitted> {
    let mut p = start;
    let mut iterations = 0;
    let rounds = if weighting == Weighting::Noise && problem.weights.speed > 0.0 {
        NOISE_ROUNDS
    } else {
        1
    };
    for _ in 0..rounds {
        let (q, it) = run_lm(&problem, p)?;
        p = q;
        iterations += it;
        if rounds == 1 {
            break;
        }
        let old = problem.weights;
        let (sw, su) = noise(&problem, &p);
        problem.weights = Weights {
            vertical: 1.0 / sw,
            speed: 1.0 / su,
            both_only: false,
        };
        let change = |a: f64, b: f64| (a / b - 1.0).abs();
        if change(problem.weights.vertical, old.vertical) < NOISE_SETTLED
            && change(problem.weights.speed, old.speed) < NOISE_SETTLED
        {
            break;
        }
    }
    Ok(fitted_at(&problem, p, iterations))
}

/// The fit's result at the parameter vector `p`, reached in `iterations` (none: the model as it
/// is): the glider and biases it stands for, and its normal equations for the intervals.
pub fn fitted_at(problem: &FlightProblem, p: Vec<f64>, iterations: u64) -> Fitted {
    let lin = problem.normal_equations(&p);
    Fitted {
        glider: problem.glider(&p),
        biases: problem.biases(&p),
        residuals: problem.residuals(&p).len(),
        p,
        weights: problem.weights,
        jtj: lin.jtj,
        cost: lin.cost,
        iterations,
    }
}

/// The RMS of the vertical-speed and the speed residuals over the dives in the cost (m/s).
pub fn noise(problem: &FlightProblem, p: &[f64]) -> (f64, f64) {
    let (mut sw, mut nw, mut su, mut nu) = (0.0, 0usize, 0.0, 0usize);
    for d in (0..problem.log.dives.len()).filter(|&d| problem.include[d]) {
        let (rw, ru) = problem.raw_residuals(p, d);
        sw += rw.iter().map(|r| r * r).sum::<f64>();
        nw += rw.len();
        su += ru.iter().map(|r| r * r).sum::<f64>();
        nu += ru.len();
    }
    let rms = |s: f64, n: usize| {
        if n > 0 {
            (s / n as f64).sqrt().max(NOISE_FLOOR_M_S)
        } else {
            1.0
        }
    };
    (rms(sw, nw), rms(su, nu))
}

fn run_lm(problem: &FlightProblem, start: Vec<f64>) -> Result<(Vec<f64>, u64)> {
    let res = Executor::new(problem.clone(), LevenbergMarquardt::new(LM_TOLERANCE))
        .configure(|s| s.param(start).max_iters(MAX_ITERATIONS))
        .run()
        .map_err(|e| Error::numerical(format!("the flight fit failed: {e}")))?;
    let st = res.state();
    let p = st
        .get_best_param()
        .or(st.get_param())
        .cloned()
        .ok_or_else(|| Error::numerical("the flight fit returned no parameters"))?;
    Ok((p, st.get_iter()))
}

/// The starting weights: equal, or for [`Weighting::Noise`] a first guess the rounds refine.
pub fn start_weights(o: &FitOptions, log: &FlightLog, masks: &[Vec<Mask>]) -> Weights {
    let has_speed = o.use_speed
        && log.dives.iter().zip(masks).any(|(d, m)| {
            log.samples(d)
                .iter()
                .zip(m)
                .any(|(s, m)| *m == Mask::Used && s.measured_speed_m_s.is_finite())
        });
    Weights {
        vertical: 1.0,
        speed: if has_speed { 1.0 } else { 0.0 },
        both_only: o.weighting == Weighting::Equal,
    }
}
