//! What a fit's data can and cannot determine, in plain words, for every method: the singular
//! values of the Jacobian with equilibrated columns ([`Identifiability`], from an SVD or from the
//! normal matrix) and the notes on strongly correlated or indistinguishable-from-zero estimates
//! ([`estimate_notes`]).

use nalgebra::{DMatrix, SymmetricEigen};

/// The singular values (largest first) and what they say.
pub struct Identifiability {
    pub singular_values: Vec<f64>,
    pub notes: Vec<String>,
    /// The smallest singular value is zero as far as the arithmetic can tell.
    pub singular: bool,
}

impl Identifiability {
    /// From the singular values and V^T of the Jacobian whose columns were scaled to unit length;
    /// `names` names the columns.
    pub(crate) fn from_svd(names: &[&str], values: &[f64], vt: &DMatrix<f64>) -> Self {
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
        let sv: Vec<f64> = order.iter().map(|&k| values[k]).collect();
        let mut notes = Vec::new();
        for (rank, &k) in order.iter().enumerate() {
            let ratio = values[k] / sv[0];
            if ratio >= 1e-3 || rank == 0 {
                continue;
            }
            let mut parts: Vec<(f64, usize)> = (0..names.len())
                .map(|c| (vt[(k, c)], c))
                .filter(|(w, _)| w.abs() > 0.1)
                .collect();
            parts.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
            let combo: Vec<String> = parts.iter().map(|(w, c)| format!("{w:+.2} {}", names[*c])).collect();
            notes.push(format!(
                "the campaign cannot separate {}: the combination {} (each scaled by its sensitivity) is {:.0} times \
                    less determined than the best",
                parts.iter().map(|(_, c)| names[*c]).collect::<Vec<_>>().join(" and "),
                combo.join(" "),
                1.0 / ratio
            ));
        }
        let singular = sv.last().copied().unwrap_or(0.0) < 1e-10 * sv.first().copied().unwrap_or(0.0);
        Identifiability {
            singular_values: sv,
            notes,
            singular,
        }
    }

    /// From a normal matrix J^T J (or a Schur complement of one): the singular values of the
    /// equilibrated Jacobian are the roots of the eigenvalues of the matrix scaled to a unit
    /// diagonal.
    pub(crate) fn from_normal_matrix(names: &[&str], a: &DMatrix<f64>) -> Self {
        let n = a.nrows();
        let d: Vec<f64> = (0..n).map(|i| a[(i, i)].max(1e-300).sqrt()).collect();
        let scaled = DMatrix::from_fn(n, n, |r, c| a[(r, c)] / (d[r] * d[c]));
        let eig = SymmetricEigen::new(scaled);
        let values: Vec<f64> = eig.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
        Self::from_svd(names, &values, &eig.eigenvectors.transpose())
    }
}

/// Notes on the estimates: pairs correlated beyond |r| = 0.99, and estimates whose 95 % interval
/// (`intervals`, in the order of `names`) holds zero.
pub fn estimate_notes(names: &[&str], correlation: &[Vec<f64>], intervals: &[(f64, f64)]) -> Vec<String> {
    let mut notes = Vec::new();
    let mut pairs = Vec::new();
    for a in 0..names.len() {
        for b in a + 1..names.len() {
            if correlation[a][b].abs() > 0.99 {
                pairs.push(format!("{} and {} ({:+.3})", names[a], names[b], correlation[a][b]));
            }
        }
    }
    if !pairs.is_empty() {
        notes.push(format!(
            "strongly correlated (|r| > 0.99), so the campaign determines combinations of them much better than each: \
                {}",
            pairs.join(", ")
        ));
    }
    for (name, (lo, hi)) in names.iter().zip(intervals) {
        if *lo < 0.0 && *hi > 0.0 {
            notes.push(format!(
                "{name} cannot be told from zero (95 % interval {lo:.4} to {hi:.4})"
            ));
        }
    }
    notes
}
