//! Choosing the trials: the design problem ([`Design`]: the information already in hand, each
//! candidate's information, the [`Criterion`] on their sum) and the solver ([`exchange`]: greedy
//! choice of N trials, repeats allowed, then Fedorov's exchange until no single swap improves
//! the criterion), the split argmin uses for every fit.
//!
//! The criteria act on the information of the coefficients in units of their own size
//! ([`coefficient_scales`]), so that A and E do not depend on whether a coefficient is per radian
//! or per degree: D maximises log det (the volume of the confidence ellipsoid shrinks most), A
//! minimises the sum of the squared relative standard errors, E maximises the smallest eigenvalue
//! (the worst-determined combination).

use nalgebra::{DMatrix, SymmetricEigen};

/// An optimality criterion on the Fisher information.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Criterion {
    /// D-optimal: the determinant of the information.
    D,
    /// A-optimal: the sum of the coefficients' squared relative standard errors.
    #[default]
    A,
    /// E-optimal: the smallest eigenvalue of the information.
    E,
}

impl Criterion {
    /// The criterion's letter ("A", "D", "E").
    pub fn name(self) -> &'static str {
        match self {
            Criterion::D => "d",
            Criterion::A => "a",
            Criterion::E => "e",
        }
    }
}

/// The size each coefficient is measured against: its magnitude, and for cl0 and cm0, which are
/// often near zero, what their slopes give at 3 degrees of angle of attack.
pub fn coefficient_scales(fit: &[usize], values: &[f64; 6]) -> Vec<f64> {
    let at3 = 3f64.to_radians();
    fit.iter()
        .map(|&i| match i {
            2 => values[2].abs().max(at3 * values[3].abs()),
            4 => values[4].abs().max(at3 * values[5].abs()),
            _ => values[i].abs(),
        })
        .map(|s| if s > 0.0 && s.is_finite() { s } else { 1.0 })
        .collect()
}

/// The design problem: information in hand and per candidate, already in scaled units.
pub struct Design {
    /// The criterion.
    pub criterion: Criterion,
    /// The information in hand.
    pub base: DMatrix<f64>,
    /// Each candidate's information.
    pub candidates: Vec<DMatrix<f64>>,
    /// A ridge that keeps a singular sum comparable (1e-9 of the pool's mean information).
    ridge: f64,
}

impl Design {
    /// `base` and `candidates` are informations about coefficients scaled by `scales`' inverse
    /// (see [`scale_information`]).
    pub fn new(criterion: Criterion, base: DMatrix<f64>, candidates: Vec<DMatrix<f64>>) -> Design {
        let k = base.nrows().max(1) as f64;
        let mean_trace = candidates.iter().map(|m| m.trace()).sum::<f64>() / candidates.len().max(1) as f64 / k;
        Design {
            criterion,
            base,
            candidates,
            ridge: 1e-9 * mean_trace.max(f64::MIN_POSITIVE),
        }
    }
    /// The information with the trials `chosen` (candidate indices, repeats allowed) added.
    pub fn information(&self, chosen: &[usize]) -> DMatrix<f64> {
        let mut m = self.base.clone();
        for &c in chosen {
            m += &self.candidates[c];
        }
        m
    }
    /// The criterion of an information matrix; larger is better.
    pub fn score(&self, info: &DMatrix<f64>) -> f64 {
        let k = info.nrows();
        let m = info + DMatrix::identity(k, k) * self.ridge;
        match self.criterion {
            Criterion::D => match m.clone().cholesky() {
                Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
                None => f64::NEG_INFINITY,
            },
            Criterion::A => match m.try_inverse() {
                Some(inv) => -inv.trace(),
                None => f64::NEG_INFINITY,
            },
            Criterion::E => SymmetricEigen::new(m).eigenvalues.min(),
        }
    }
}

/// Scales an information about coefficients p into one about p / scale.
pub fn scale_information(info: &DMatrix<f64>, scales: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(info.nrows(), info.ncols(), |a, b| info[(a, b)] * scales[a] * scales[b])
}

/// The greedy choice of `n` trials, then exchanges (each chosen trial against every candidate)
/// while one improves the criterion; returns candidate indices in the order of their greedy gain.
pub fn exchange(d: &Design, n: usize) -> Vec<usize> {
    let mut chosen: Vec<usize> = Vec::with_capacity(n);
    for _ in 0..n {
        let best = (0..d.candidates.len())
            .map(|c| {
                let mut trial = chosen.clone();
                trial.push(c);
                (c, d.score(&d.information(&trial)))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            Some((c, _)) => chosen.push(c),
            None => break,
        }
    }
    let mut score = d.score(&d.information(&chosen));
    for _ in 0..50 {
        let mut improved = false;
        for j in 0..chosen.len() {
            for c in 0..d.candidates.len() {
                if c == chosen[j] {
                    continue;
                }
                let mut trial = chosen.clone();
                trial[j] = c;
                let s = d.score(&d.information(&trial));
                if s > score + 1e-10 * score.abs().max(1.0) {
                    score = s;
                    chosen = trial;
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
    // Run order: each next trial the one that gains most given those before it.
    let mut ordered = Vec::with_capacity(chosen.len());
    let mut left = chosen;
    while !left.is_empty() {
        let (pos, _) = left
            .iter()
            .enumerate()
            .map(|(p, &c)| {
                let mut trial = ordered.clone();
                trial.push(c);
                (p, d.score(&d.information(&trial)))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("left is not empty");
        ordered.push(left.swap_remove(pos));
    }
    ordered
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two candidates that each see one coefficient: D-, A- and E-optimal designs of two trials
    /// take one of each; a third candidate that sees both at half strength loses to them.
    #[test]
    fn exchange_balances_what_one_candidate_cannot_see() {
        let one = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let two = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let both = DMatrix::from_row_slice(2, 2, &[0.25, 0.25, 0.25, 0.25]);
        for c in [Criterion::D, Criterion::A, Criterion::E] {
            let d = Design::new(c, DMatrix::zeros(2, 2), vec![one.clone(), both.clone(), two.clone()]);
            let mut plan = exchange(&d, 2);
            plan.sort();
            assert_eq!(plan, vec![0, 2], "{c:?}");
        }
    }

    /// With the first coefficient already well known, every trial goes to the second.
    #[test]
    fn exchange_builds_on_the_information_in_hand() {
        let one = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let two = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let d = Design::new(
            Criterion::A,
            DMatrix::from_row_slice(2, 2, &[100.0, 0.0, 0.0, 0.01]),
            vec![one, two],
        );
        assert_eq!(exchange(&d, 3), vec![1, 1, 1]);
    }

    /// log det by Cholesky against the product of the eigenvalues.
    #[test]
    fn d_criterion_is_the_log_determinant() {
        let m = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
        let d = Design::new(Criterion::D, m.clone(), vec![m.clone()]);
        assert!((d.score(&m) - (11.0f64).ln()).abs() < 1e-6);
    }
}
