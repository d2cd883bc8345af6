//! The glide plane's pose as the board standing in it fixes it, and how well: its covariance
//! ([`pose_covariance`]), which the trajectory method carries into its intervals.

use opencv::core::{Mat, Vector};
use opencv::prelude::*;

use super::{BoardSpec, Detection};
use crate::camera::{Intrinsics, PlanePose};
use crate::error::{Error, Result};

/// The covariance of the glide plane's pose `pose` (rvec then tvec) found from detection `d` of
/// the board standing in it: the Gauss-Newton covariance s^2 (J^T J)^-1 of `solvePnP`'s fit, J
/// from `projectPoints` at the board's points in tank-plane coordinates and s^2 the residuals'
/// variance on 2 n - 6 degrees of freedom. The trajectory method carries it into its intervals:
/// the board covers a small part of the plane, so its tilt is the least known (on heldout-3m to
/// 2.0e-4 and 1.2e-4 rad, off by 2.7e-4 and 1.2e-4), and the tracks far from it take its error.
pub(crate) fn pose_covariance(
    k: &Intrinsics,
    pose: &PlanePose,
    board: &BoardSpec,
    d: &Detection,
) -> Result<[[f64; 6]; 6]> {
    let obj: Vector<opencv::core::Point3d> = d
        .object_points(board)
        .into_iter()
        .map(|(x, z)| opencv::core::Point3d::new(x + board.origin_x_m, z + board.origin_z_m, 0.0))
        .collect();
    let (rvec, tvec) = (Mat::from_slice(&pose.rvec)?, Mat::from_slice(&pose.tvec)?);
    let (mut px, mut jac) = (Mat::default(), Mat::default());
    opencv::calib3d::project_points(
        &obj,
        &rvec,
        &tvec,
        &k.camera_matrix(),
        &k.dist_coeffs(),
        &mut px,
        &mut jac,
        0.0,
    )?;
    let px = px.data_typed::<opencv::core::Point2d>()?;
    let n = px.len();
    // projectPoints' Jacobian: a row per image coordinate, the rotation vector's then the
    // translation's columns first (the focal lengths, centre and distortion after them).
    let mut j = nalgebra::DMatrix::<f64>::zeros(2 * n, 6);
    for r in 0..2 * n {
        for c in 0..6 {
            j[(r, c)] = *jac.at_2d::<f64>(r as i32, c as i32)?;
        }
    }
    let ss: f64 = px
        .iter()
        .zip(&d.pixels)
        .map(|(p, q)| (q.x as f64 - p.x).powi(2) + (q.y as f64 - p.y).powi(2))
        .sum();
    let s2 = ss / (2 * n).saturating_sub(6).max(1) as f64;
    let inv = (j.transpose() * &j)
        .try_inverse()
        .ok_or_else(|| Error::numerical("the glide plane's pose is not determined by the board's points"))?;
    let mut out = [[0.0; 6]; 6];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = s2 * inv[(r, c)];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::{board_pose, plane_from_board, BoardKind};
    use crate::camera::project_points;
    use opencv::core::Point2f;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// heldout-3m's camera, plane (truth/plane.toml) and board (datasets/heldout-3m.toml).
    fn setup() -> (Intrinsics, PlanePose, BoardSpec) {
        let k = Intrinsics {
            width_px: 960,
            height_px: 540,
            fx_px: 470.0,
            fy_px: 470.0,
            cx_px: 481.0,
            cy_px: 268.5,
            distortion: [-0.12, 0.06, 0.0006, -0.0004, -0.01],
            rational: [0.0; 3],
        };
        let pose = PlanePose {
            rvec: [-0.0175664, 0.0261030, 0.0084975],
            tvec: [-2.886692, -1.423707, 2.700335],
        };
        let board = BoardSpec {
            kind: BoardKind::LineGrid,
            cols: 18,
            rows: 11,
            cell_m: 0.08,
            line_width_m: 0.01,
            marker_m: 0.0,
            dictionary: None,
            origin_x_m: 2.18,
            origin_z_m: 1.06,
        };
        (k, pose, board)
    }

    /// The pose's covariance is what solvePnP's estimates scatter by: over 300 images of the
    /// board with independent pixel noise of 0.05 px (heldout-3m's board view has 0.03), the
    /// squared Mahalanobis distance of the estimate from the true pose, each under its own
    /// covariance, averages 6 (its six degrees of freedom; 5.4 to 6.6 is three standard errors of
    /// the mean either side) and stays within chi-square's 95 % point in 95 % of them (273 to 297
    /// of 300: 3.2 binomial standard deviations either side).
    #[test]
    fn the_plane_pose_covariance_covers_the_pose() {
        let (k, truth, board) = setup();
        let plane_points: Vec<opencv::core::Point3d> = board
            .corner_points()
            .iter()
            .map(|&(x, z)| opencv::core::Point3d::new(x + board.origin_x_m, z + board.origin_z_m, 0.0))
            .collect();
        let clean = project_points(&k, &truth, &plane_points).unwrap();
        let (nx, _) = board.corner_grid();
        let ids: Vec<(i32, i32)> = (0..clean.len() as u32)
            .map(|n| ((n % nx) as i32, (n / nx) as i32))
            .collect();
        let noise = Normal::new(0.0, 0.05).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
        let chi2_95_6dof = 12.592;
        let (mut sum, mut inside) = (0.0, 0);
        let n = 300;
        for _ in 0..n {
            let d = Detection {
                pixels: clean
                    .iter()
                    .map(|p| {
                        Point2f::new(
                            (p.x + noise.sample(&mut rng)) as f32,
                            (p.y + noise.sample(&mut rng)) as f32,
                        )
                    })
                    .collect(),
                ids: ids.clone(),
                complete: true,
            };
            let (bp, _) = board_pose(&k, &board, &d).unwrap();
            let pose = plane_from_board(&bp, &board);
            let c = pose_covariance(&k, &pose, &board, &d).unwrap();
            let cov = nalgebra::Matrix6::from_fn(|r, j| c[r][j]);
            let e = nalgebra::Vector6::from_iterator((0..6).map(|i| {
                if i < 3 {
                    pose.rvec[i] - truth.rvec[i]
                } else {
                    pose.tvec[i - 3] - truth.tvec[i - 3]
                }
            }));
            let m = (e.transpose() * cov.try_inverse().unwrap() * e)[(0, 0)];
            sum += m;
            inside += usize::from(m <= chi2_95_6dof);
        }
        let mean = sum / n as f64;
        eprintln!("squared Mahalanobis distance {mean:.2} on average, {inside} of {n} within the 95 % ellipsoid");
        assert!(
            (5.4..=6.6).contains(&mean),
            "mean squared Mahalanobis distance {mean:.2}, not 6"
        );
        assert!(
            (273..=297).contains(&inside),
            "{inside} of {n} poses within the 95 % ellipsoid"
        );
    }
}
