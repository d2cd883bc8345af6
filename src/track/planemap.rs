//! Tank coordinates of every pixel, precomputed once per camera on a coarse grid.
//!
//! Undistorting every pixel of every frame would cost more than decoding the frame, so the mapping
//! pixel -> (X, Z) is sampled every [`STEP`] pixels through the exact camera model and interpolated
//! bilinearly in between. The mapping is smooth (lens distortion and a homography), so the
//! interpolation error is far below a pixel's footprint (see the unit test).

use opencv::core::Point2d;

use crate::camera::PlaneCamera;
use crate::error::{Error, Result};

/// Grid spacing of the samples, in pixels.
pub const STEP: usize = 4;

/// Pixels to the glide plane: each pixel's tank point and its area there, interpolated on a grid.
pub struct PlaneMap {
    nu: usize,
    nv: usize,
    x: Vec<f64>,
    z: Vec<f64>,
    /// Tank area of one pixel at each sample (m^2).
    area: Vec<f64>,
}

impl PlaneMap {
    /// The map of camera `cam`.
    pub fn new(cam: &PlaneCamera) -> Result<Self> {
        let (w, h) = (cam.intrinsics.width_px as usize, cam.intrinsics.height_px as usize);
        let nu = w / STEP + 2;
        let nv = h / STEP + 2;
        let mut px = Vec::with_capacity(nu * nv);
        for j in 0..nv {
            for i in 0..nu {
                px.push(Point2d::new((i * STEP) as f64, (j * STEP) as f64));
            }
        }
        let plane = cam.pixel_to_plane(&px)?;
        let mut x = Vec::with_capacity(plane.len());
        let mut z = Vec::with_capacity(plane.len());
        for (p, q) in px.iter().zip(&plane) {
            let Some((a, b)) = q else {
                return Err(Error::input(format!(
                    "pixel ({:.0}, {:.0}) looks past the glide plane; the camera file's plane pose cannot be right",
                    p.x, p.y
                )));
            };
            x.push(*a);
            z.push(*b);
        }
        let mut map = PlaneMap {
            nu,
            nv,
            x,
            z,
            area: vec![],
        };
        let area = px.iter().map(|p| map.pixel_area(p.x, p.y)).collect();
        map.area = area;
        Ok(map)
    }

    fn weights(&self, u: f64, v: f64) -> (usize, f64, f64) {
        let fu = (u / STEP as f64).clamp(0.0, (self.nu - 1) as f64 - 1e-9);
        let fv = (v / STEP as f64).clamp(0.0, (self.nv - 1) as f64 - 1e-9);
        let (i, j) = (fu as usize, fv as usize);
        (j * self.nu + i, fu - i as f64, fv - j as f64)
    }

    fn lerp(&self, m: &[f64], k: usize, a: f64, b: f64) -> f64 {
        (1.0 - b) * ((1.0 - a) * m[k] + a * m[k + 1]) + b * ((1.0 - a) * m[k + self.nu] + a * m[k + self.nu + 1])
    }

    /// Tank point and pixel area at once (one set of interpolation weights).
    pub(crate) fn at_with_area(&self, u: f64, v: f64) -> (f64, f64, f64) {
        let (k, a, b) = self.weights(u, v);
        (
            self.lerp(&self.x, k, a, b),
            self.lerp(&self.z, k, a, b),
            self.lerp(&self.area, k, a, b),
        )
    }

    /// Tank point (X, Z) of a pixel position (sub-pixel, pixel centres at integers).
    pub fn at(&self, u: f64, v: f64) -> (f64, f64) {
        let (k, a, b) = self.weights(u, v);
        (self.lerp(&self.x, k, a, b), self.lerp(&self.z, k, a, b))
    }

    /// Tank area (m^2) of the pixel at (u, v): the Jacobian determinant of the mapping.
    pub(crate) fn pixel_area(&self, u: f64, v: f64) -> f64 {
        let (x0, z0) = self.at(u - 0.5, v);
        let (x1, z1) = self.at(u + 0.5, v);
        let (x2, z2) = self.at(u, v - 0.5);
        let (x3, z3) = self.at(u, v + 0.5);
        ((x1 - x0) * (z3 - z2) - (z1 - z0) * (x3 - x2)).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Intrinsics, PlanePose};

    #[test]
    fn interpolation_matches_the_exact_mapping_to_a_small_fraction_of_a_pixel() {
        let cam = PlaneCamera {
            intrinsics: Intrinsics {
                width_px: 640,
                height_px: 360,
                fx_px: 360.0,
                fy_px: 360.0,
                cx_px: 321.0,
                cy_px: 178.5,
                distortion: [-0.12, 0.06, 0.0006, -0.0004, -0.01],
                rational: [0.0; 3],
            },
            pose: PlanePose::from_view(2.6, 0.03, -0.02, 0.01, 2.5, 1.25),
        };
        let map = PlaneMap::new(&cam).unwrap();
        let px: Vec<Point2d> = (0..400)
            .map(|i| Point2d::new((i * 37 % 639) as f64 + 0.3, (i * 53 % 359) as f64 + 0.7))
            .collect();
        let exact = cam.pixel_to_plane(&px).unwrap();
        let worst = px
            .iter()
            .zip(&exact)
            .map(|(p, e)| {
                let (x, z) = map.at(p.x, p.y);
                let (ex, ez) = e.unwrap();
                (x - ex).hypot(z - ez)
            })
            .fold(0.0, f64::max);
        // A pixel covers about 7.2 mm of the plane here; the interpolation must be far finer
        // (measured: 17 micrometres at worst, 0.0023 px).
        let footprint = 2.6 / 360.0;
        assert!(worst < 0.005 * footprint, "worst interpolation error {worst} m");
        let a = map.at_with_area(320.0, 180.0).2;
        let expected = (2.6f64 / 360.0).powi(2);
        assert!((a / expected - 1.0).abs() < 0.01, "pixel area {a} against {expected}");
    }
}
