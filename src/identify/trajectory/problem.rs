//! The output-error problem of the trajectory method ([`Problem`]): weighted residuals
//! (simulated - measured) / sigma of every measurement of every trial, the parameters being the
//! fitted physical ones (shared) followed by each trial's nuisance parameters ([`Layout`]). The
//! Jacobian is block-sparse (a trial's residuals depend on the shared parameters and its own), so
//! each trial's block ([`TrialBlock`], by forward differences of its simulation) is formed in
//! parallel and only the normal equations are assembled.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::chain::{Chain, CHAIN_PARAMETERS};
use super::data::TrialRecord;
use super::filter::{whiten, Water};
use super::predict::{glider_with, integrate_until, nuisance_count, Nuisance, NUISANCE_SCALES, PARAMETER_SCALES};
use crate::error::Result;
use crate::lm::{Linearised, NormalEquations};
use crate::model::dynamics::State;
use crate::model::Glider;

/// Where each trial's nuisance parameters sit in the parameter vector.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Number of shared (physical) parameters, first in the vector.
    pub shared: usize,
    /// Start of each trial's nuisance parameters.
    pub offsets: Vec<usize>,
    /// How many nuisance parameters each trial has.
    pub counts: Vec<usize>,
}

impl Layout {
    /// The layout of `shared` parameters followed by each of `trials`' nuisance parameters.
    pub fn new(shared: usize, trials: &[TrialRecord]) -> Self {
        let mut offsets = Vec::with_capacity(trials.len());
        let mut at = shared;
        let counts: Vec<usize> = trials.iter().map(nuisance_count).collect();
        for n in &counts {
            offsets.push(at);
            at += n;
        }
        Layout {
            shared,
            offsets,
            counts,
        }
    }
    /// The length of the whole parameter vector.
    pub fn len(&self) -> usize {
        self.offsets
            .last()
            .map(|o| o + self.counts[self.counts.len() - 1])
            .unwrap_or(self.shared)
    }
    /// Whether the vector is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Trial `trial`'s nuisance parameters in `p`.
    pub fn local<'p>(&self, p: &'p [f64], trial: usize) -> &'p [f64] {
        &p[self.offsets[trial]..self.offsets[trial] + self.counts[trial]]
    }
}

/// The fit of one wing set's trials.
pub struct Problem<'a> {
    /// The glider whose parameters are not fitted.
    pub base: Glider,
    /// The measurement chain's errors where they are not fitted.
    pub chain: Chain,
    /// Indices (into PARAMETER_NAMES) of the shared parameters.
    pub fit: &'a [usize],
    /// The trials.
    pub trials: &'a [TrialRecord],
    /// 1/sigma of every measurement of every trial (0: left out as an outlier).
    pub weights: &'a [Vec<f64>],
    /// Where each trial's nuisance parameters are.
    pub layout: Layout,
    /// Nuisance parameters (indices into NUISANCE_NAMES) held where they are: their Jacobian
    /// columns are zero, so the solver leaves them alone.
    pub frozen: &'a [usize],
    /// The random current of the filter-error method: the residuals of the channels it moves are
    /// then the trials' innovations (the `filter` module); None for output error (the constant
    /// current per trial alone).
    pub water: Option<Water>,
}

/// One trial's share of the normal equations and of the cost.
#[derive(Clone)]
pub struct TrialBlock {
    pub cost: f64,
    /// Shared-shared, shared-nuisance and nuisance-nuisance blocks of J^T J.
    pub ss: DMatrix<f64>,
    pub sn: DMatrix<f64>,
    pub nn: DMatrix<f64>,
    /// J^T r, shared and nuisance parts.
    pub gs: DVector<f64>,
    pub gn: DVector<f64>,
}

impl Problem<'_> {
    /// Weighted residuals of trial `i` at `p`.
    pub fn residuals(&self, p: &[f64], i: usize) -> Result<Vec<f64>> {
        let (g, chain) = self.seen_with(p);
        self.residuals_with(&g, chain, p, i)
    }

    /// The glider and the measurement chain at `p`: the base's, with the fitted parameters set.
    fn seen_with(&self, p: &[f64]) -> (Glider, Chain) {
        let shared = &p[..self.layout.shared];
        (
            glider_with(&self.base, self.fit, shared),
            self.chain.with(self.fit, shared),
        )
    }

    fn residuals_with(&self, g: &Glider, chain: Chain, p: &[f64], i: usize) -> Result<Vec<f64>> {
        let states = self.states(g, p, i)?;
        Ok(self.residuals_of(&states, chain, p, i))
    }

    /// The simulated state at each of trial `i`'s measurements up to its last one that counts
    /// (measurements left out at the end need no simulation).
    fn states(&self, g: &Glider, p: &[f64], i: usize) -> Result<Vec<State>> {
        let count = self.weights[i].iter().rposition(|w| *w > 0.0).map_or(0, |k| k + 1);
        let mut states = Vec::with_capacity(count);
        integrate_until(g, &self.trials[i], self.layout.local(p, i), count, |_, s| {
            states.push(*s)
        })?;
        Ok(states)
    }

    /// Trial `i`'s weighted residuals (or innovations) from its simulated `states`, as `chain`
    /// measures them.
    fn residuals_of(&self, states: &[State], chain: Chain, p: &[f64], i: usize) -> Vec<f64> {
        let rec = &self.trials[i];
        let seen = chain.for_trial(rec);
        let misfit = rec
            .obs
            .iter()
            .enumerate()
            .map(|(k, o)| states.get(k).map_or(0.0, |s| seen.observe(s, o.channel)) - o.value);
        match &self.water {
            None => misfit.zip(&self.weights[i]).map(|(r, w)| r * w).collect(),
            Some(water) => {
                let misfit: Vec<f64> = misfit.collect();
                let release_s = Nuisance::of(self.layout.local(p, i)).release_s;
                whiten(rec, &misfit, &self.weights[i], release_s, water).0
            }
        }
    }

    /// Trial `i`'s block at `p`: the Jacobian by forward differences of its simulation.
    pub fn block(&self, p: &[f64], i: usize) -> Result<TrialBlock> {
        let ns = self.layout.shared;
        let nl = self.layout.counts[i];
        let (g, chain) = self.seen_with(p);
        let states = self.states(&g, p, i)?;
        let r0 = self.residuals_of(&states, chain, p, i);
        let mut cols: Vec<Vec<f64>> = Vec::with_capacity(ns + nl);
        let mut q = p.to_vec();
        for k in 0..ns + nl {
            if k >= ns && self.frozen.contains(&(k - ns)) {
                cols.push(vec![0.0; r0.len()]);
                continue;
            }
            let at = if k < ns { k } else { self.layout.offsets[i] + k - ns };
            let scale = if k < ns {
                PARAMETER_SCALES[self.fit[k]]
            } else {
                NUISANCE_SCALES[k - ns]
            };
            let h = 1e-6 * p[at].abs().max(scale);
            q[at] = p[at] + h;
            // The chain's parameters change what is seen, not the glide: its states serve.
            let r = if k < ns && CHAIN_PARAMETERS.contains(&self.fit[k]) {
                Ok(self.residuals_of(&states, self.chain.with(self.fit, &q[..ns]), &q, i))
            } else {
                self.residuals(&q, i)
            };
            q[at] = p[at];
            // A step that leaves the model's range (the base point is inside it) says nothing
            // about the slope: the column is left out of this linearisation.
            cols.push(match r {
                Ok(r) => r.iter().zip(&r0).map(|(a, b)| (a - b) / h).collect(),
                Err(_) => vec![0.0; r0.len()],
            });
        }
        let m = ns + nl;
        let mut jtj = DMatrix::<f64>::zeros(m, m);
        let mut jtr = DVector::<f64>::zeros(m);
        let mut row = vec![0.0; m];
        for (k, &rk) in r0.iter().enumerate() {
            if self.weights[i][k] == 0.0 {
                continue;
            }
            for (c, col) in cols.iter().enumerate() {
                row[c] = col[k];
            }
            for a in 0..m {
                let ra = row[a];
                if ra == 0.0 {
                    continue;
                }
                jtr[a] += ra * rk;
                for b in a..m {
                    jtj[(a, b)] += ra * row[b];
                }
            }
        }
        for a in 0..m {
            for b in 0..a {
                jtj[(a, b)] = jtj[(b, a)];
            }
        }
        Ok(TrialBlock {
            cost: r0.iter().map(|r| r * r).sum(),
            ss: jtj.view((0, 0), (ns, ns)).into_owned(),
            sn: jtj.view((0, ns), (ns, nl)).into_owned(),
            nn: jtj.view((ns, ns), (nl, nl)).into_owned(),
            gs: jtr.rows(0, ns).into_owned(),
            gn: jtr.rows(ns, nl).into_owned(),
        })
    }

    /// Every trial's block at `p`, in parallel; the error is the first failing trial's, in that trial.
    pub fn blocks(&self, p: &[f64]) -> Result<Vec<TrialBlock>> {
        (0..self.trials.len())
            .into_par_iter()
            .map(|i| self.block(p, i).map_err(|e| e.in_trial(&self.trials[i].id)))
            .collect()
    }

    /// The full normal equations from the blocks (one per trial, in order).
    pub(crate) fn assemble<'b>(&self, blocks: impl IntoIterator<Item = &'b TrialBlock>) -> Linearised {
        let n = self.layout.len();
        let ns = self.layout.shared;
        let mut jtj = DMatrix::zeros(n, n);
        let mut jtr = DVector::zeros(n);
        let mut cost = 0.0;
        for (i, b) in blocks.into_iter().enumerate() {
            let (o, nl) = (self.layout.offsets[i], self.layout.counts[i]);
            cost += b.cost;
            if ns > 0 {
                let mut v = jtj.view_mut((0, 0), (ns, ns));
                v += &b.ss;
                jtj.view_mut((0, o), (ns, nl)).copy_from(&b.sn);
                jtj.view_mut((o, 0), (nl, ns)).copy_from(&b.sn.transpose());
                let mut g = jtr.rows_mut(0, ns);
                g += &b.gs;
            }
            jtj.view_mut((o, o), (nl, nl)).copy_from(&b.nn);
            jtr.rows_mut(o, nl).copy_from(&b.gn);
        }
        Linearised { jtj, jtr, cost }
    }
}

impl NormalEquations for Problem<'_> {
    fn cost(&self, p: &[f64]) -> Option<f64> {
        let (g, chain) = self.seen_with(p);
        let costs: Option<Vec<f64>> = (0..self.trials.len())
            .into_par_iter()
            .map(|i| {
                self.residuals_with(&g, chain, p, i)
                    .ok()
                    .map(|r| r.iter().map(|x| x * x).sum())
            })
            .collect();
        costs.map(|c| c.iter().sum())
    }

    fn linearise(&self, p: &[f64]) -> std::result::Result<Linearised, argmin::core::Error> {
        let blocks = self.blocks(p).map_err(|e| argmin::core::Error::msg(e.chain()))?;
        Ok(self.assemble(&blocks))
    }
}
