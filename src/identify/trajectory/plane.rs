//! The glide plane's calibration carried into the trajectory method's intervals. Principal type:
//! [`PlaneUncertainty`], the calibrated plane's pose and its covariance from the board's points
//! (`calib::plane::pose_covariance`), and what the video would have measured through another pose
//! ([`remapped`]).
//!
//! Every track is mapped to the tank through the one plane, so an error in its pose is shared by
//! every trial and no jackknife over trials can see it. The board covers a small part of the
//! plane, so its tilt is known least (2.0e-4 and 1.2e-4 rad on heldout-3m), and a tilt moves the
//! tracks far from the board: there the calibrated pose's actual error (2.7e-4 and 1.2e-4 rad,
//! 1.4 and 1.0 standard deviations) moves the tracks by up to 0.6 mm, which put that
//! still-water campaign's cd_alpha2 0.2 % high, several of its jackknife standard errors
//! (docs/validation.md). The fit is repeated through the pose moved by one standard deviation
//! along each principal direction of its covariance, and the spread of the coefficients joins
//! the jackknife's covariance (`uncertainty::with_plane`).

use nalgebra::{Matrix6, SymmetricEigen};
use opencv::core::Point2d;

use super::data::{Channel, TrialRecord};
use crate::camera::PlanePose;

/// A principal direction of the pose's covariance whose variance is below this fraction of the
/// largest (a standard deviation a millionth of the largest's: nanometres at the tracks) moves
/// nothing the fit can see: it is left out.
const NEGLIGIBLE_VARIANCE: f64 = 1e-12;

/// The calibrated glide plane: its pose and the pose's covariance (rvec then tvec).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneUncertainty {
    /// The pose the tracks were mapped through.
    pub pose: PlanePose,
    /// Its covariance (rad, m; rvec then tvec).
    pub covariance: [[f64; 6]; 6],
}

impl PlaneUncertainty {
    /// The pose moved by one standard deviation along each principal direction of its covariance
    /// (those not negligible, largest first).
    pub(super) fn moved_poses(&self) -> Vec<PlanePose> {
        let c = Matrix6::from_fn(|r, k| self.covariance[r][k]);
        let eig = SymmetricEigen::new(c);
        let largest = eig.eigenvalues.max().max(0.0);
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        order
            .into_iter()
            .filter(|&k| eig.eigenvalues[k] > NEGLIGIBLE_VARIANCE * largest)
            .map(|k| {
                let step = eig.eigenvectors.column(k) * eig.eigenvalues[k].sqrt();
                let mut p = self.pose;
                for i in 0..3 {
                    p.rvec[i] += step[i];
                    p.tvec[i] += step[i + 3];
                }
                p
            })
            .collect()
    }
}

/// Trial `rec` as the video would have measured it had the plane been calibrated at `to` rather
/// than `from`: each tracked point's ray (through `from`) meets `to` elsewhere, and the tracked
/// pitch is the direction between the moved ends of a short stretch of the body axis. The log's
/// channels are unchanged. A ray that misses `to` keeps its value (it cannot: `to` is within
/// milliradians of `from`).
pub fn remapped(rec: &TrialRecord, from: &PlanePose, to: &PlanePose) -> TrialRecord {
    let (r, t) = (from.rotation(), from.translation());
    let map = |x: f64, z: f64| {
        let c = r * nalgebra::Vector3::new(x, z, 0.0) + t;
        to.intersect_normalized(&[Point2d::new(c.x / c.z, c.y / c.z)])[0].unwrap_or((x, z))
    };
    let mut out = rec.clone();
    let mut at = (f64::NAN, 0.0, 0.0);
    let mut moved = (0.0, 0.0);
    for (k, o) in rec.obs.iter().enumerate() {
        match o.channel {
            Channel::X => at = (o.t_s, o.value, at.2),
            Channel::Z if at.0 == o.t_s => {
                at.2 = o.value;
                moved = map(at.1, at.2);
                out.obs[k - 1].value = moved.0;
                out.obs[k].value = moved.1;
            }
            Channel::Pitch if at.0 == o.t_s => {
                // The nose points along (cos, -sin) of the pitch: depth grows downwards.
                let (s, c) = o.value.sin_cos();
                let tip = map(at.1 + AXIS_M * c, at.2 - AXIS_M * s);
                out.obs[k].value = (-(tip.1 - moved.1)).atan2(tip.0 - moved.0);
            }
            _ => {}
        }
    }
    out
}

/// The stretch of the body axis (m) whose moved ends give the moved pitch: short enough that the
/// plane's perspective is linear over it, long enough that rounding does not show (1e-16 m in
/// 0.1 m).
const AXIS_M: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::trajectory::data::test_record;
    use crate::identify::trajectory::Obs;

    fn record(frames: &[(f64, f64, f64)]) -> TrialRecord {
        let obs = frames
            .iter()
            .enumerate()
            .flat_map(|(k, &(x, z, pitch))| {
                let t_s = k as f64;
                [
                    (Channel::X, x),
                    (Channel::Z, z),
                    (Channel::Pitch, pitch),
                    (Channel::LogDepth, z),
                ]
                .map(|(channel, value)| Obs { t_s, channel, value })
            })
            .collect();
        test_record(obs)
    }

    /// heldout-3m's plane (truth/plane.toml).
    fn pose() -> PlanePose {
        PlanePose {
            rvec: [-0.0175664, 0.0261030, 0.0084975],
            tvec: [-2.886692, -1.423707, 2.700335],
        }
    }

    #[test]
    fn the_same_pose_changes_nothing() {
        let rec = record(&[(0.5, 0.2, -0.4), (2.9, 1.4, 0.1), (5.4, 2.6, 0.6)]);
        let same = remapped(&rec, &pose(), &pose());
        for (a, b) in rec.obs.iter().zip(&same.obs) {
            assert!((a.value - b.value).abs() < 1e-12, "{a:?} became {b:?}");
        }
    }

    /// A plane that is only moved within itself (along its own X by 1 mm) moves every tracked
    /// point back by 1 mm along X and leaves depth, pitch and the log as they were; one moved
    /// 1 % further from the camera along the line to its origin scales the tracks about that
    /// origin by 1 %, pitch unchanged.
    #[test]
    fn a_plane_moved_within_itself_or_away_moves_the_tracks_as_geometry_says() {
        let rec = record(&[(0.5, 0.2, -0.4), (2.9, 1.4, 0.1), (5.4, 2.6, 0.6)]);
        let from = pose();
        let along = from.rotation().column(0) * 0.001;
        let mut to = from;
        for i in 0..3 {
            to.tvec[i] += along[i];
        }
        let moved = remapped(&rec, &from, &to);
        for (a, b) in rec.obs.iter().zip(&moved.obs) {
            let want = if a.channel == Channel::X {
                a.value - 0.001
            } else {
                a.value
            };
            assert!((b.value - want).abs() < 1e-9, "{a:?} became {b:?}, not {want}");
        }
        let mut far = from;
        far.tvec = from.tvec.map(|t| t * 1.01);
        let scaled = remapped(&rec, &from, &far);
        for (a, b) in rec.obs.iter().zip(&scaled.obs) {
            let want = match a.channel {
                Channel::X | Channel::Z => 1.01 * a.value,
                _ => a.value,
            };
            assert!((b.value - want).abs() < 1e-9, "{a:?} became {b:?}, not {want}");
        }
    }

    /// A plane turned by 1 mrad about its own normal turns the tracks the other way about the
    /// tank origin and reads every pitch 1 mrad higher: the nose's direction turns with the
    /// points, and pitch is measured up from +X with depth down.
    #[test]
    fn a_plane_turned_in_itself_turns_tracks_and_pitch() {
        let rec = record(&[(0.5, 0.2, -0.4), (2.9, 1.4, 0.1), (5.4, 2.6, 0.6)]);
        let from = pose();
        let e = 1e-3;
        let turned = nalgebra::Rotation3::new(nalgebra::Vector3::from(from.rvec))
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), e);
        let to = PlanePose {
            rvec: turned.scaled_axis().into(),
            tvec: from.tvec,
        };
        let moved = remapped(&rec, &from, &to);
        let (s, c) = e.sin_cos();
        for (k, (a, b)) in rec.obs.iter().zip(&moved.obs).enumerate() {
            let (x, z) = match a.channel {
                Channel::X => (a.value, rec.obs[k + 1].value),
                Channel::Z => (rec.obs[k - 1].value, a.value),
                _ => (0.0, 0.0),
            };
            let want = match a.channel {
                Channel::X => c * x + s * z,
                Channel::Z => -s * x + c * z,
                Channel::Pitch => a.value + e,
                _ => a.value,
            };
            assert!((b.value - want).abs() < 1e-9, "{a:?} became {b:?}, not {want}");
        }
    }

    /// The moved poses are one standard deviation along the principal directions: their
    /// outer products sum to the covariance, and a direction of no variance gives none.
    #[test]
    fn the_moved_poses_make_up_the_covariance() {
        let mut covariance = [[0.0; 6]; 6];
        let sd = [3e-4, 2e-4, 3e-5, 5e-5, 9e-5, 0.0];
        for i in 0..6 {
            covariance[i][i] = sd[i] * sd[i];
        }
        covariance[0][4] = 0.5 * sd[0] * sd[4];
        covariance[4][0] = covariance[0][4];
        let u = PlaneUncertainty {
            pose: pose(),
            covariance,
        };
        let moves = u.moved_poses();
        assert_eq!(moves.len(), 5, "the direction of no variance is left out");
        let mut sum = [[0.0; 6]; 6];
        for m in &moves {
            let d: Vec<f64> = (0..6)
                .map(|i| {
                    if i < 3 {
                        m.rvec[i] - u.pose.rvec[i]
                    } else {
                        m.tvec[i - 3] - u.pose.tvec[i - 3]
                    }
                })
                .collect();
            for r in 0..6 {
                for c in 0..6 {
                    sum[r][c] += d[r] * d[c];
                }
            }
        }
        for r in 0..6 {
            for c in 0..6 {
                assert!(
                    (sum[r][c] - covariance[r][c]).abs() < 1e-15,
                    "{r} {c}: {} {}",
                    sum[r][c],
                    covariance[r][c]
                );
            }
        }
    }
}
