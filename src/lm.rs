//! Levenberg-Marquardt as an argmin solver ([`LevenbergMarquardt`]) for problems that hand over
//! their normal equations ([`NormalEquations`], [`Linearised`]) rather than a dense Jacobian: a
//! trajectory fit has tens of thousands of residuals but a block-sparse Jacobian, whose products
//! the problem forms trial by trial, and a flight fit's per-dive parameters touch one dive each
//! (argmin's own Gauss-Newton multiplies the dense Jacobian). Shared by
//! [`crate::identify::trajectory`] and [`crate::flight`].

use argmin::core::{Error as ArgminError, IterState, Problem, Solver, State, TerminationReason, TerminationStatus, KV};
use nalgebra::{DMatrix, DVector};

/// A weighted least-squares problem, cost = the sum of the squared residuals.
pub trait NormalEquations {
    /// The cost at `p`, or None where the model cannot be evaluated there.
    fn cost(&self, p: &[f64]) -> Option<f64>;
    /// J^T J, J^T r and the cost at `p`.
    fn linearise(&self, p: &[f64]) -> Result<Linearised, ArgminError>;
}

/// The normal equations at a point.
pub struct Linearised {
    pub jtj: DMatrix<f64>,
    pub jtr: DVector<f64>,
    pub cost: f64,
}

/// Levenberg-Marquardt with Marquardt's diagonal scaling: each iteration solves
/// (J^T J + lambda diag(J^T J)) d = -J^T r, accepting the step if the cost falls (and lowering
/// lambda), else raising lambda and trying again.
pub struct LevenbergMarquardt {
    lambda: f64,
    /// Relative fall of the cost below which the fit has converged.
    tolerance: f64,
    /// Fall of the cost below which the fit has converged, whatever the cost.
    floor: f64,
    converged: bool,
}

impl LevenbergMarquardt {
    pub fn new(tolerance: f64) -> Self {
        LevenbergMarquardt {
            lambda: 1e-3,
            tolerance,
            floor: 1e-24,
            converged: false,
        }
    }

    /// Converged also where the Gauss-Newton step would take less than `floor` off the cost (for
    /// a cost in units of the noise, chi^2: a step that no parameter's uncertainty would notice).
    pub fn with_floor(mut self, floor: f64) -> Self {
        self.floor = floor;
        self
    }
}

type St = IterState<Vec<f64>, (), (), (), (), f64>;

impl<O: NormalEquations> Solver<O, St> for LevenbergMarquardt {
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(&mut self, problem: &mut Problem<O>, state: St) -> Result<(St, Option<KV>), ArgminError> {
        let p = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt needs a starting point"))?;
        let cost = problem
            .problem("cost_count", |o| Ok(o.cost(&p)))?
            .ok_or_else(|| ArgminError::msg("the model cannot be evaluated at the starting point"))?;
        Ok((state.param(p).cost(cost), None))
    }

    fn next_iter(&mut self, problem: &mut Problem<O>, state: St) -> Result<(St, Option<KV>), ArgminError> {
        let p = state
            .get_param()
            .cloned()
            .ok_or_else(|| ArgminError::msg("no parameters"))?;
        let lin = problem.problem("jacobian_count", |o| o.linearise(&p))?;
        let n = p.len();
        let free = |i: usize| lin.jtj[(i, i)] > 0.0;
        // The Newton decrement: what the full Gauss-Newton step would take off the cost. When it
        // is tiny against the cost, the point is the minimum.
        let mut a0 = lin.jtj.clone();
        for i in 0..n {
            a0[(i, i)] = if free(i) { a0[(i, i)] * (1.0 + 1e-12) } else { 1.0 };
        }
        if let Some(ch) = a0.cholesky() {
            let d = ch.solve(&lin.jtr);
            let decrement = 0.5 * d.dot(&lin.jtr);
            if decrement <= self.tolerance * lin.cost || decrement < self.floor {
                self.converged = true;
                return Ok((state.param(p).cost(lin.cost), None));
            }
        }
        for _ in 0..16 {
            let mut a = lin.jtj.clone();
            for i in 0..n {
                // A parameter nothing depends on (a frozen one) keeps its value.
                a[(i, i)] += if free(i) { self.lambda * lin.jtj[(i, i)] } else { 1.0 };
            }
            let Some(ch) = a.cholesky() else {
                self.lambda *= 10.0;
                continue;
            };
            let d = ch.solve(&(-&lin.jtr));
            let q: Vec<f64> = p.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
            match problem.problem("cost_count", |o| Ok(o.cost(&q)))? {
                Some(c) if c <= lin.cost => {
                    self.lambda = (self.lambda / 3.0).max(1e-9);
                    // A step that takes next to nothing off the cost ends the fit: where the
                    // Gauss-Newton decrement stays above the tolerances only through the noise of
                    // a Jacobian by finite differences, such steps would go on to the last
                    // iteration without moving anything.
                    let fall = lin.cost - c;
                    self.converged = fall <= self.tolerance * lin.cost || fall < self.floor;
                    return Ok((state.param(q).cost(c), None));
                }
                _ => self.lambda *= 4.0,
            }
        }
        // No step lowers the cost: the point is a minimum as far as the arithmetic can tell.
        self.converged = true;
        Ok((state.param(p).cost(lin.cost), None))
    }

    fn terminate(&mut self, _state: &St) -> TerminationStatus {
        if self.converged {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}
