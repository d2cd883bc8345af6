//! Small statistics shared by the stages, one function each: the upper median of a buffer in
//! place (for the hot paths, [`upper_median`]), the median of a sample ([`median`], statrs's), and
//! the standard errors and correlations of a covariance ([`standard_errors`], [`correlations`]).

use std::cmp::Ordering;

use nalgebra::DMatrix;
use statrs::statistics::{Data, Median};

/// The upper median (the element at `len / 2` in sorted order) of `v`, found in place by
/// selection (`v` is reordered); None for an empty slice.
pub fn upper_median<T: Copy>(v: &mut [T], cmp: impl FnMut(&T, &T) -> Ordering) -> Option<T> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    Some(*v.select_nth_unstable_by(mid, cmp).1)
}

/// The median of `v`: the middle value, the mean of the middle two for an even count, NaN for
/// none (statrs's).
pub fn median(v: &[f64]) -> f64 {
    Data::new(v.to_vec()).median()
}

/// The standard errors of a covariance: the square roots of its diagonal (zero where round-off
/// left a diagonal element below zero).
pub fn standard_errors(cov: &DMatrix<f64>) -> Vec<f64> {
    (0..cov.nrows()).map(|k| cov[(k, k)].max(0.0).sqrt()).collect()
}

/// The correlations of a covariance `cov` whose standard errors are `se`: cov_ab / (se_a se_b).
pub fn correlations(cov: &DMatrix<f64>, se: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(cov.nrows(), cov.ncols(), |a, b| cov[(a, b)] / (se[a] * se[b]))
}

/// The rows of a matrix, as the reports write them.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|a| (0..m.ncols()).map(|b| m[(a, b)]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_upper_median_is_the_middle_of_the_sorted_values() {
        assert_eq!(upper_median(&mut [5u8, 1, 9, 3], Ord::cmp), Some(5));
        assert_eq!(upper_median(&mut [2.0, -1.0, 7.0], f64::total_cmp), Some(2.0));
        assert_eq!(upper_median::<u8>(&mut [], Ord::cmp), None);
        assert_eq!(median(&[5.0, 1.0, 9.0, 3.0]), 4.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn a_covariance_gives_its_standard_errors_and_correlations() {
        // Two errors of 2 and 3 with correlation -0.5: covariance -3.
        let cov = DMatrix::from_row_slice(2, 2, &[4.0, -3.0, -3.0, 9.0]);
        let se = standard_errors(&cov);
        assert_eq!(se, [2.0, 3.0]);
        assert_eq!(rows(&correlations(&cov, &se)), [[1.0, -0.5], [-0.5, 1.0]]);
    }
}
