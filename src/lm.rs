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

/// The damping to start from where the start may be far from the minimum (Madsen, Nielsen and
/// Tingleff, "Methods for non-linear least squares problems", 2004: 1e-3 or more for a start of
/// unknown quality).
pub const COLD_DAMPING: f64 = 1e-3;
/// ... and where the start is believed near it (ibid.: 1e-6), such as the converged fit of the
/// same trials with other weights or of all but one of them. From 1e-3 the damping is divided by
/// 3 an accepted step at a time, so that a start already at the minimum's doorstep still takes six
/// or seven steps shortened by it: the demo's jackknife refits took 8 iterations each from 1e-3
/// and 3 from 1e-6, to the same coefficients within 1e-4 of their standard errors.
pub const WARM_DAMPING: f64 = 1e-6;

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
    /// The normal equations at the start, where the caller has them already.
    first: Option<Linearised>,
}

impl LevenbergMarquardt {
    pub fn new(tolerance: f64) -> Self {
        LevenbergMarquardt {
            lambda: COLD_DAMPING,
            tolerance,
            floor: 1e-24,
            converged: false,
            first: None,
        }
    }

    /// Starts with the damping `lambda` instead of [`COLD_DAMPING`]: [`WARM_DAMPING`] where the
    /// start is a converged fit of a nearby problem.
    pub fn with_damping(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }

    /// Takes `lin` for the normal equations at the start instead of forming them: a refit of
    /// part of a problem whose own normal equations at that point are known (a jackknife's
    /// deletion from the full fit) saves one linearisation of the rest.
    pub fn with_first(mut self, lin: Linearised) -> Self {
        self.first = Some(lin);
        self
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
        let lin = match self.first.take() {
            Some(lin) => lin,
            None => problem.problem("jacobian_count", |o| o.linearise(&p))?,
        };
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

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::Executor;

    /// y = a exp(b t) + c exp(1.1 b t) through noisy points: a small nonlinear least-squares
    /// problem with an analytic Jacobian whose two exponentials are nearly collinear, so that its
    /// normal matrix is as ill-conditioned as a trajectory fit's.
    struct TwoExponentials {
        t: Vec<f64>,
        y: Vec<f64>,
    }

    impl TwoExponentials {
        fn new() -> Self {
            let t: Vec<f64> = (0..40).map(|k| 0.05 * k as f64).collect();
            // Deterministic "noise" of 1 %, so that the minimum has a nonzero residual.
            let y = t
                .iter()
                .enumerate()
                .map(|(k, t)| 2.0 * (-1.3 * t).exp() + 0.5 * (-1.43 * t).exp() + 0.01 * ((k * 7) as f64).sin())
                .collect();
            TwoExponentials { t, y }
        }
        fn terms(&self, p: &[f64], t: f64) -> (f64, f64) {
            ((p[1] * t).exp(), (1.1 * p[1] * t).exp())
        }
        fn residuals(&self, p: &[f64]) -> Vec<f64> {
            self.t
                .iter()
                .zip(&self.y)
                .map(|(t, y)| {
                    let (e1, e2) = self.terms(p, *t);
                    p[0] * e1 + p[2] * e2 - y
                })
                .collect()
        }
    }

    impl NormalEquations for TwoExponentials {
        fn cost(&self, p: &[f64]) -> Option<f64> {
            Some(self.residuals(p).iter().map(|r| r * r).sum())
        }
        fn linearise(&self, p: &[f64]) -> Result<Linearised, ArgminError> {
            let r = self.residuals(p);
            let j: Vec<[f64; 3]> = self
                .t
                .iter()
                .map(|t| {
                    let (e1, e2) = self.terms(p, *t);
                    [e1, t * (p[0] * e1 + 1.1 * p[2] * e2), e2]
                })
                .collect();
            let jtj = DMatrix::from_fn(3, 3, |a, b| j.iter().map(|row| row[a] * row[b]).sum());
            let jtr = DVector::from_fn(3, |a, _| j.iter().zip(&r).map(|(row, r)| row[a] * r).sum());
            Ok(Linearised {
                jtj,
                jtr,
                cost: r.iter().map(|r| r * r).sum(),
            })
        }
    }

    /// The minimum and the iterations from `start` with `solver`.
    fn solve(solver: LevenbergMarquardt, start: &[f64]) -> (Vec<f64>, u64) {
        let res = Executor::new(TwoExponentials::new(), solver.with_floor(1e-14))
            .configure(|s| s.param(start.to_vec()).max_iters(500))
            .run()
            .unwrap();
        let st = res.state();
        (st.get_best_param().unwrap().clone(), st.get_iter())
    }

    #[test]
    fn warm_damping_and_given_normal_equations_reach_the_same_minimum_sooner() {
        let (min, _) = solve(LevenbergMarquardt::new(1e-15), &[1.0, -1.0, 1.0]);
        let cost = |p: &[f64]| TwoExponentials::new().cost(p).unwrap();
        // A minimum: no nearby point is lower.
        for k in 0..3 {
            for s in [-1e-4, 1e-4] {
                let mut q = min.clone();
                q[k] += s;
                assert!(cost(&q) >= cost(&min), "parameter {k} moved by {s} lowers the cost");
            }
        }
        // Restarted near it: warm damping takes fewer iterations to the same point.
        let near: Vec<f64> = min.iter().map(|v| v * 1.002).collect();
        let (from_cold, iters_cold) = solve(LevenbergMarquardt::new(1e-15), &near);
        let (from_warm, iters_warm) = solve(LevenbergMarquardt::new(1e-15).with_damping(WARM_DAMPING), &near);
        assert!(
            iters_warm < iters_cold,
            "warm {iters_warm} against cold {iters_cold} iterations"
        );
        // The same minimum, as far as the cost can tell (the ill-conditioned direction moves a
        // and c by 1e-5 for 1e-14 of cost).
        for p in [&from_cold, &from_warm] {
            assert!((cost(p) - cost(&min)).abs() < 1e-12, "{p:?} against {min:?}");
        }
        // The normal equations handed over at the start give the same path as those formed there.
        let lin = TwoExponentials::new().linearise(&near).unwrap();
        let given = solve(
            LevenbergMarquardt::new(1e-15)
                .with_damping(WARM_DAMPING)
                .with_first(lin),
            &near,
        );
        assert_eq!(given, (from_warm, iters_warm));
    }
}
