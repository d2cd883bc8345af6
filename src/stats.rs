//! Small statistics shared by the stages, one function each: the upper median of a buffer in
//! place (for the hot paths, [`upper_median`]), the median of a sample ([`median`], statrs's), and
//! the standard errors and correlations of a covariance ([`standard_errors`], [`correlations`]),
//! linear interpolation in a table ([`interpolate`]), and the two-sided 95 % quantiles of Student's
//! t and of the normal distribution ([`t975`], [`Z975`]).

use std::cmp::Ordering;

use nalgebra::DMatrix;
use statrs::distribution::{ContinuousCDF, StudentsT};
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

/// The two-sided 95 % quantile of Student's t for `dof` degrees of freedom (statrs).
pub fn t975(dof: usize) -> f64 {
    StudentsT::new(0.0, 1.0, dof.max(1) as f64)
        .map(|t| t.inverse_cdf(0.975))
        .unwrap_or(f64::NAN)
}
/// The two-sided 95 % quantile of the normal distribution, for a covariance that is not scaled by
/// a fit's scatter.
pub const Z975: f64 = 1.959_963_984_540_054;

/// The two-sided 95 % quantile of a t statistic whose variance is a Bartlett-kernel long-run
/// variance with bandwidth `b` as a share of the series (the weights 1 - j / (b n)), by the
/// fixed-b asymptotics of Kiefer and Vogelsang (2005, Econometric Theory 21, Table 1, the cubic
/// fit at 97.5 %). A bandwidth that is a sizable share of the series leaves the variance with
/// few degrees of freedom and biased low; the normal quantile (b = 0) then gives intervals that
/// miss, and this one widens them as the theory says.
pub fn fixed_b_bartlett_975(b: f64) -> f64 {
    let b = b.clamp(0.0, 1.0);
    Z975 + b * (2.9694 + b * (0.4160 - 0.5324 * b))
}

/// Linear interpolation of the table (xs, ys) at `x` (xs increasing), held at the end values
/// outside it, as numpy's interp; NaN for an empty table.
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return f64::NAN;
    }
    let i = xs[..n].partition_point(|&v| v <= x);
    if i == 0 {
        return ys[0];
    }
    if i >= n {
        return ys[n - 1];
    }
    let (x0, x1) = (xs[i - 1], xs[i]);
    let a = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
    ys[i - 1] * (1.0 - a) + ys[i] * a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-b quantile against a simulation it did not come from: intervals for the mean of
    /// white noise whose variance is a Bartlett long-run variance with bandwidth b n hold the
    /// truth 95 % of the time, where the normal quantile's do not.
    #[test]
    fn fixed_b_intervals_hold_their_level() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (n, runs) = (200, 4000);
        for b in [0.1, 0.3, 0.6] {
            let m = b * n as f64;
            let (mut fixed, mut normal) = (0, 0);
            for _ in 0..runs {
                let x: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
                let mean = x.iter().sum::<f64>() / n as f64;
                let e: Vec<f64> = x.iter().map(|v| v - mean).collect();
                let gamma = |j: usize| (0..n - j).map(|i| e[i] * e[i + j]).sum::<f64>() / n as f64;
                let lags = (1..n).take_while(|&j| (j as f64) < m);
                let lrv = gamma(0) + lags.map(|j| 2.0 * (1.0 - j as f64 / m) * gamma(j)).sum::<f64>();
                let t = mean.abs() / (lrv / n as f64).sqrt();
                fixed += (t <= fixed_b_bartlett_975(b)) as usize;
                normal += (t <= Z975) as usize;
            }
            let share = fixed as f64 / runs as f64;
            assert!((0.94..=0.96).contains(&share), "b {b}: {share}");
            assert!(
                (normal as f64 / runs as f64) < 0.92,
                "b {b}: the normal quantile held {normal}"
            );
        }
        assert_eq!(fixed_b_bartlett_975(0.0), Z975);
    }

    /// Student's t quantiles at 0.975 from the standard tables (Abramowitz & Stegun, table 26.10).
    #[test]
    fn t_quantiles_match_the_tables() {
        for (dof, t) in [
            (1, 12.706),
            (2, 4.303),
            (5, 2.571),
            (12, 2.179),
            (30, 2.042),
            (120, 1.980),
        ] {
            assert!((t975(dof) - t).abs() < 6e-4, "dof {dof}: {} against {t}", t975(dof));
        }
        assert!((Z975 - 1.959964).abs() < 1e-6);
    }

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
