//! The flight fit's least-squares problem ([`FlightProblem`]): its parameter vector (the global
//! [`Parameter`]s, then one volume bias per dive that has one), its residuals (the modelled minus
//! the measured vertical speed, and the modelled minus the measured speed through the water where
//! one is measured and used, each times its weight) and their normal equations for
//! the crate's Levenberg-Marquardt solver (`lm`).
//!
//! The residuals come in units that the parameters touch separately: a dive for the steady model,
//! a record for the dynamics (whose state carries from dive to dive). A global parameter touches
//! every unit, a dive's volume bias only its own, so the Jacobian is formed unit by unit, in
//! parallel, by forward differences.

use argmin::core::Error as ArgminError;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use crate::flight::fit::Parameter;
use crate::flight::fly::{dynamic_record, steady_sample, BuoyancySource, ModelKind, Prediction};
use crate::flight::log::{FlightLog, Sample};
use crate::flight::mask::Mask;
use crate::lm::{Linearised, NormalEquations};
use crate::model::flight::FlightGlider;

/// Relative step of the forward differences.
const FD_STEP: f64 = 1e-6;

/// How the measurements are weighted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// The vertical speed's weight (1/m/s).
    pub vertical: f64,
    /// The speed's weight (1/m/s); zero where no measured speed is used.
    pub speed: f64,
    /// Use only samples with both measurements (gliderflight's combined cost leaves out the
    /// samples without an ADCP value).
    pub both_only: bool,
}

/// A flight fit's least-squares problem.
#[derive(Clone)]
pub struct FlightProblem<'a> {
    /// The log.
    pub log: &'a FlightLog,
    /// Every sample's mask, by dive.
    pub masks: &'a [Vec<Mask>],
    /// The glider whose unfitted values hold.
    pub base: FlightGlider,
    /// The global parameters, in the vector's order.
    pub globals: Vec<Parameter>,
    /// The dives whose volume bias is fitted, in the vector's order after the globals.
    pub biased: Vec<usize>,
    /// Every dive's volume bias where it is not fitted (m^3).
    pub held_bias: Vec<f64>,
    /// Which dives are in the cost (the jackknife leaves one out).
    pub include: Vec<bool>,
    /// Steady or dynamic.
    pub kind: ModelKind,
    /// Where the buoyancy comes from.
    pub source: BuoyancySource,
    /// The weights.
    pub weights: Weights,
}

/// The dives one block of residuals holds, and (for the dynamics) the record they are in.
struct Unit {
    dives: Vec<usize>,
    record: usize,
}

impl FlightProblem<'_> {
    /// The glider at parameter vector `p`.
    pub fn glider(&self, p: &[f64]) -> FlightGlider {
        let mut g = self.base;
        for (k, par) in self.globals.iter().enumerate() {
            par.set(&mut g, p[k]);
        }
        g
    }

    /// Every dive's volume bias at `p` (m^3).
    pub fn biases(&self, p: &[f64]) -> Vec<f64> {
        let mut b = self.held_bias.clone();
        for (k, &d) in self.biased.iter().enumerate() {
            b[d] = p[self.globals.len() + k];
        }
        b
    }

    /// The number of parameters.
    pub fn parameters(&self) -> usize {
        self.globals.len() + self.biased.len()
    }

    fn units(&self) -> Vec<Unit> {
        let dives = (0..self.log.dives.len()).filter(|&d| self.include[d]);
        match self.kind {
            ModelKind::Steady => dives
                .map(|d| Unit {
                    dives: vec![d],
                    record: self.log.dives[d].record,
                })
                .collect(),
            ModelKind::Dynamic { .. } => {
                let mut out: Vec<Unit> = Vec::new();
                for d in dives {
                    let record = self.log.dives[d].record;
                    match out.iter_mut().find(|u| u.record == record) {
                        Some(u) => u.dives.push(d),
                        None => out.push(Unit { dives: vec![d], record }),
                    }
                }
                out
            }
        }
    }

    /// The parameters that touch `unit`: every global, and the biases of the dives it holds (or,
    /// for the dynamics, of every dive of its record).
    fn touching(&self, unit: &Unit) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.globals.len()).collect();
        for (k, &d) in self.biased.iter().enumerate() {
            let touches = match self.kind {
                ModelKind::Steady => unit.dives.contains(&d),
                ModelKind::Dynamic { .. } => self.log.dives[d].record == unit.record,
            };
            if touches {
                idx.push(self.globals.len() + k);
            }
        }
        idx
    }

    /// The model's predictions for every sample of dive `d` at `p` (the dynamics fly the dive's
    /// whole record).
    pub fn predict_dive(&self, p: &[f64], d: usize) -> Vec<Prediction> {
        let (g, biases) = (self.glider(p), self.biases(p));
        let dive = &self.log.dives[d];
        match self.kind {
            ModelKind::Steady => self
                .log
                .samples(dive)
                .iter()
                .map(|s| steady_sample(&g, s, biases[d], self.source))
                .collect(),
            ModelKind::Dynamic { step_s } => {
                let all = self.record_predictions(&g, &biases, dive.record, step_s);
                all[dive.range.clone()].to_vec()
            }
        }
    }

    fn record_predictions(&self, g: &FlightGlider, biases: &[f64], record: usize, step_s: f64) -> Vec<Prediction> {
        let r = &self.log.records[record];
        let mut per_sample = vec![0.0; r.samples.len()];
        for (d, dive) in self.log.dives.iter().enumerate().filter(|(_, x)| x.record == record) {
            per_sample[dive.range.clone()].fill(biases[d]);
        }
        dynamic_record(g, r, &per_sample, self.source, step_s)
    }

    /// The weighted residuals of one sample with its prediction, appended to `out`.
    fn push_residuals(&self, s: &Sample, pred: &Prediction, out: &mut Vec<f64>) {
        let w = &self.weights;
        let has_speed = s.measured_speed_m_s.is_finite() && w.speed > 0.0;
        if w.both_only && w.speed > 0.0 && !has_speed {
            return;
        }
        out.push((pred.vertical_up_m_s - s.depth_rate_up_m_s) * w.vertical);
        if has_speed {
            out.push((pred.speed_m_s - s.measured_speed_m_s) * w.speed);
        }
    }

    fn unit_residuals(&self, p: &[f64], unit: &Unit) -> Vec<f64> {
        let (g, biases) = (self.glider(p), self.biases(p));
        let mut out = Vec::new();
        let dynamic = match self.kind {
            ModelKind::Dynamic { step_s } => Some(self.record_predictions(&g, &biases, unit.record, step_s)),
            ModelKind::Steady => None,
        };
        for &d in &unit.dives {
            let dive = &self.log.dives[d];
            let samples = self.log.samples(dive);
            for (i, (s, m)) in samples.iter().zip(&self.masks[d]).enumerate() {
                if *m != Mask::Used {
                    continue;
                }
                let pred = match &dynamic {
                    Some(all) => all[dive.range.start + i],
                    None => steady_sample(&g, s, biases[d], self.source),
                };
                self.push_residuals(s, &pred, &mut out);
            }
        }
        out
    }

    /// The weighted residuals of every unit at `p`, and how many there are.
    pub fn residuals(&self, p: &[f64]) -> Vec<f64> {
        let units = self.units();
        let parts: Vec<Vec<f64>> = units.par_iter().map(|u| self.unit_residuals(p, u)).collect();
        parts.concat()
    }

    /// The unweighted residuals of the vertical speed and of the speed, by dive (for the noise
    /// estimates and the report).
    pub fn raw_residuals(&self, p: &[f64], d: usize) -> (Vec<f64>, Vec<f64>) {
        let preds = self.predict_dive(p, d);
        let samples = self.log.samples(&self.log.dives[d]);
        let (mut rw, mut ru) = (Vec::new(), Vec::new());
        for ((s, pred), m) in samples.iter().zip(&preds).zip(&self.masks[d]) {
            if *m != Mask::Used {
                continue;
            }
            rw.push(pred.vertical_up_m_s - s.depth_rate_up_m_s);
            if s.measured_speed_m_s.is_finite() {
                ru.push(pred.speed_m_s - s.measured_speed_m_s);
            }
        }
        (rw, ru)
    }

    /// The step of the forward difference for parameter k at `p`.
    fn step(&self, p: &[f64], k: usize) -> f64 {
        let scale = if k < self.globals.len() {
            self.globals[k].scale()
        } else {
            Parameter::VolumeBias.scale()
        };
        FD_STEP * p[k].abs().max(scale)
    }

    /// The Jacobian block of `unit` (its residuals by the parameters touching it) and its residuals.
    fn unit_jacobian(&self, p: &[f64], unit: &Unit) -> (Vec<usize>, DMatrix<f64>, Vec<f64>) {
        let idx = self.touching(unit);
        let r0 = self.unit_residuals(p, unit);
        let mut j = DMatrix::zeros(r0.len(), idx.len());
        for (c, &k) in idx.iter().enumerate() {
            let h = self.step(p, k);
            let mut q = p.to_vec();
            q[k] += h;
            let r1 = self.unit_residuals(&q, unit);
            for (row, (a, b)) in r1.iter().zip(&r0).enumerate() {
                j[(row, c)] = (a - b) / h;
            }
        }
        (idx, j, r0)
    }

    /// J^T J and J^T r over every unit, and the cost.
    pub fn normal_equations(&self, p: &[f64]) -> Linearised {
        let n = self.parameters();
        let blocks: Vec<(Vec<usize>, DMatrix<f64>, Vec<f64>)> =
            self.units().par_iter().map(|u| self.unit_jacobian(p, u)).collect();
        let mut jtj = DMatrix::zeros(n, n);
        let mut jtr = DVector::zeros(n);
        let mut cost = 0.0;
        for (idx, j, r) in &blocks {
            let r = DVector::from_column_slice(r);
            let a = j.transpose() * j;
            let b = j.transpose() * &r;
            for (x, &kx) in idx.iter().enumerate() {
                jtr[kx] += b[x];
                for (y, &ky) in idx.iter().enumerate() {
                    jtj[(kx, ky)] += a[(x, y)];
                }
            }
            cost += r.norm_squared();
        }
        Linearised { jtj, jtr, cost }
    }
}

impl NormalEquations for FlightProblem<'_> {
    fn cost(&self, p: &[f64]) -> Option<f64> {
        let c: f64 = self.residuals(p).iter().map(|r| r * r).sum();
        c.is_finite().then_some(c)
    }

    fn linearise(&self, p: &[f64]) -> Result<Linearised, ArgminError> {
        let lin = self.normal_equations(p);
        if lin.cost.is_finite() {
            Ok(lin)
        } else {
            Err(ArgminError::msg("the flight model cannot be evaluated here"))
        }
    }
}
