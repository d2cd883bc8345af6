//! What real tanks bring into a trial's video beyond the glider, bubbles and sensor noise, each
//! switched on by the spec's `[disturbances]` ([`DisturbanceSpec`]): the camera's auto-exposure
//! and white balance drifting, turbid water, a light glider on a dark wall, people passing beyond the window, the
//! pole that holds the glider until release, and a tether cable. Principal type: [`Disturbances`],
//! one trial's, drawn into each frame by `video::render_video`.

use opencv::core::{self as cvcore, Mat, Point, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::spec::{CampaignSpec, DisturbanceSpec};
use super::trial::{PRE_ROLL_S, RELEASE_DEPTH_M};
use super::{seed_for, GLIDER_GREY};
use crate::camera::PlaneCamera;
use crate::error::Result;
use crate::model::State;

/// Grey level of a light glider, and the factor that darkens the wall behind it.
const LIGHT_GLIDER_GREY: f32 = 215.0;
const DARK_WALL: f64 = 0.4;
/// The (blue, green, red) gains of the water's tint in a colour video.
const WATER_TINT: (f64, f64, f64) = (1.0, 0.95, 0.8);
/// Grey of the pole and the tether.
const DARK_GREY: f64 = 45.0;
/// The pole's width and where its top is (tank coordinates, m; above the surface).
const POLE_WIDTH_M: f64 = 0.025;
const POLE_TOP_M: f64 = -0.8;
/// The tether's diameter (m) and its anchor above the surface, behind the release point (m).
const TETHER_M: f64 = 0.004;
const TETHER_ANCHOR: (f64, f64) = (-0.3, -0.4);
/// Bits of OpenCV's fixed-point drawing coordinates, and the factor they make.
const SHIFT: i32 = 4;
const SUBPIXEL: f64 = (1 << SHIFT) as f64;
/// The grey level the veil of scattered light in turbid water tends to, and how much farther
/// than the glider the wall is.
const VEIL_GREY: f32 = 140.0;
const WALL_DISTANCE_RATIO: f64 = 1.5;

/// One person or thing passing beyond the window: enters at `t0`, crosses the image at `speed`
/// px/s (signed), an out-of-focus ellipse of half-axes `rx`, `ry` px centred at height `v`.
#[derive(Debug, Clone, Copy)]
struct Passer {
    t0: f64,
    u0: f64,
    speed: f64,
    v: f64,
    rx: f64,
    ry: f64,
    darkening: f64,
}

/// One trial's disturbances.
pub(super) struct Disturbances<'a> {
    spec: DisturbanceSpec,
    cam: &'a PlaneCamera,
    release_x: f64,
    passers: Vec<Passer>,
    exposure_phase: (f64, f64),
    /// Grey level the glider is drawn with.
    pub(super) glider_grey: f32,
}

impl<'a> Disturbances<'a> {
    pub(super) fn new(spec: &CampaignSpec, cam: &'a PlaneCamera, trial: usize, duration_s: f64, px_per_m: f64) -> Self {
        let d = spec.disturbances;
        let mut rng = ChaCha8Rng::seed_from_u64(seed_for(spec.seed, 9000 + trial as u64));
        let (w, h) = (spec.camera.width_px as f64, spec.camera.height_px as f64);
        let count = (d.passers_by_per_min * duration_s / 60.0).round() as usize;
        let passers = (0..count)
            .map(|_| {
                // Beyond the window, a person walking at about 1 m/s is seen at about half the scale.
                let scale = 0.5 * px_per_m;
                let speed = rng.gen_range(0.6..1.3) * scale * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                let (rx, ry) = (rng.gen_range(0.15..0.25) * scale, rng.gen_range(0.5..0.8) * scale);
                Passer {
                    t0: rng.gen_range(0.0..duration_s.max(1.0)),
                    u0: if speed > 0.0 { -rx } else { w + rx },
                    speed,
                    v: rng.gen_range(0.3..0.7) * h,
                    rx,
                    ry,
                    darkening: rng.gen_range(0.10..0.20),
                }
            })
            .collect();
        let exposure_phase = (
            rng.gen_range(0.0..std::f64::consts::TAU),
            rng.gen_range(0.0..std::f64::consts::TAU),
        );
        Disturbances {
            spec: d,
            cam,
            release_x: spec.tank.release_x_m,
            passers,
            exposure_phase,
            glider_grey: veiled_glider_grey(
                if d.light_glider { LIGHT_GLIDER_GREY } else { GLIDER_GREY },
                d.turbidity,
            ),
        }
    }

    /// The wall behind the glide plane: darkened behind a light glider.
    pub(super) fn wall(&self, wall: &Mat) -> Result<Mat> {
        let mut out = Mat::default();
        wall.convert_to(&mut out, -1, if self.spec.light_glider { DARK_WALL } else { 1.0 }, 0.0)?;
        Ok(out)
    }

    /// The exposure's factor at time `t`: two slow waves, within the spec's drift either way.
    pub(super) fn exposure(&self, t: f64) -> f32 {
        let a = self.spec.exposure_drift;
        let tau = std::f64::consts::TAU;
        (1.0 + a
            * (0.6 * (tau * t / 23.0 + self.exposure_phase.0).sin()
                + 0.4 * (tau * t / 9.7 + self.exposure_phase.1).sin())) as f32
    }

    /// The white balance at time `t`: the (blue, green, red) gains of a grey level, the water's
    /// blue-green tint times two slow waves of the red and blue gains against green, within the
    /// spec's drift either way. None for a grey video.
    pub(super) fn white_balance(&self, t: f64) -> Option<(f64, f64, f64)> {
        let a = self.spec.white_balance_drift;
        if a <= 0.0 {
            return None;
        }
        let tau = std::f64::consts::TAU;
        // (The exposure's phases, shifted: a spec without this drift draws what it drew before.)
        let (p, q) = (self.exposure_phase.1 + 1.9, self.exposure_phase.0 + 4.1);
        let blue = 1.0 + a * (tau * t / 17.0 + p).sin();
        let red = 1.0 + a * (tau * t / 13.0 + q).sin();
        Some((WATER_TINT.0 * blue, WATER_TINT.1, WATER_TINT.2 * red))
    }

    /// Turbid water's veil over the wall: each pixel becomes `keep` of itself plus `veil` grey
    /// levels (the glider's grey is set so that it ends up veiled as much as its nearer distance
    /// gives, [`veiled_glider_grey`]).
    pub(super) fn veil(&self) -> (f32, f32) {
        let t = wall_transmission(self.spec.turbidity);
        (t, (1.0 - t) * VEIL_GREY)
    }

    /// Where the pole's lower end is at time `t` (tank z, m), or None where there is no pole in
    /// the water.
    fn pole_tip(&self, t: f64) -> Option<f64> {
        let withdraw = self.spec.pole_withdraw_s;
        if withdraw <= 0.0 {
            return None;
        }
        // It grips the glider's top at release, then rises at a steady pace to above the surface.
        let grip = RELEASE_DEPTH_M - 0.015;
        let tip = if t <= PRE_ROLL_S {
            grip
        } else {
            grip - (t - PRE_ROLL_S) / withdraw * (grip - POLE_TOP_M)
        };
        (tip > POLE_TOP_M + 0.05).then_some(tip)
    }

    /// Whether the pole's end is within 10 cm above the glider's centre (depth `z`) at time `t`:
    /// touching it, or about to.
    pub(super) fn pole_touches(&self, t: f64, z: f64) -> bool {
        self.pole_tip(t).is_some_and(|tip| tip > z - 0.1)
    }

    /// Draws what is behind the glider at time `t` (glider state `s`, length `length` m, `offset`
    /// m nearer the camera than the calibrated plane, `release_offset` where it was released):
    /// people beyond the window, the pole (at the release's distance), the tether (from the
    /// glider's tail to its anchor above the release, its distance from the plane going from one
    /// to the other). Where they are off the plane they are drawn where the camera sees them.
    pub(super) fn draw_behind(
        &self,
        frame: &mut Mat,
        t: f64,
        s: &State,
        length: f64,
        offset: f64,
        release_offset: f64,
    ) -> Result<()> {
        let eye = self.cam.pose.eye();
        for p in &self.passers {
            let u = p.u0 + p.speed * (t - p.t0);
            if t < p.t0 || u < -2.0 * p.rx || u > frame.cols() as f64 + 2.0 * p.rx {
                continue;
            }
            self.darken_ellipse(frame, u, p.v, p.rx, p.ry, p.darkening)?;
        }
        if let Some(tip) = self.pole_tip(t) {
            let half = 0.5 * POLE_WIDTH_M;
            let x = self.release_x;
            let outline: Vec<(f64, f64)> = [
                (x - half, POLE_TOP_M),
                (x - half, tip),
                (x + half, tip),
                (x + half, POLE_TOP_M),
            ]
            .to_vec();
            let seen: Vec<(f64, f64)> = densify(&outline, 8)
                .into_iter()
                .map(|p| super::render::seen_at(eye, release_offset, p))
                .collect();
            self.fill_polygon(frame, &seen)?;
        }
        if self.spec.tether {
            let (sn, c) = s.theta.sin_cos();
            let bx = -0.5 * length;
            let tail = (s.x_m + bx * c, s.z_m - bx * sn);
            let anchor = (self.release_x + TETHER_ANCHOR.0, TETHER_ANCHOR.1);
            let sag = 0.15 * ((anchor.0 - tail.0).hypot(anchor.1 - tail.1));
            let ctrl = (0.5 * (tail.0 + anchor.0), 0.5 * (tail.1 + anchor.1) + sag);
            let pts: Vec<(f64, f64)> = (0..=32)
                .map(|i| {
                    let q = i as f64 / 32.0;
                    let (a, b, cc) = ((1.0 - q) * (1.0 - q), 2.0 * q * (1.0 - q), q * q);
                    let p = (
                        a * tail.0 + b * ctrl.0 + cc * anchor.0,
                        a * tail.1 + b * ctrl.1 + cc * anchor.1,
                    );
                    super::render::seen_at(eye, (1.0 - q) * offset + q * release_offset, p)
                })
                .collect();
            let v = self.fixed_point(&pts)?;
            let px_per_m = self.cam.intrinsics.fx_px / self.cam.pose.eye().2;
            let thick = (TETHER_M * px_per_m).round().max(1.0) as i32;
            imgproc::polylines(frame, &v, false, Scalar::all(DARK_GREY), thick, imgproc::LINE_AA, SHIFT)?;
        }
        Ok(())
    }

    /// The pixels of tank points `tank` as one polyline in OpenCV's fixed point ([`SHIFT`] bits).
    fn fixed_point(&self, tank: &[(f64, f64)]) -> Result<Vector<Vector<Point>>> {
        let px = self.cam.project(tank)?;
        let pts: Vector<Point> = px
            .iter()
            .map(|p| Point::new((p.x * SUBPIXEL) as i32, (p.y * SUBPIXEL) as i32))
            .collect();
        let mut v = Vector::<Vector<Point>>::new();
        v.push(pts);
        Ok(v)
    }

    fn fill_polygon(&self, frame: &mut Mat, tank: &[(f64, f64)]) -> Result<()> {
        imgproc::fill_poly(
            frame,
            &self.fixed_point(tank)?,
            Scalar::all(DARK_GREY),
            imgproc::LINE_AA,
            SHIFT,
            Point::new(0, 0),
        )?;
        Ok(())
    }

    /// Darkens an out-of-focus ellipse of the frame (centre u, v; half-axes rx, ry px) by `by`.
    fn darken_ellipse(&self, frame: &mut Mat, u: f64, v: f64, rx: f64, ry: f64, by: f64) -> Result<()> {
        let (w, h) = (frame.cols(), frame.rows());
        let pad = 0.5 * rx;
        let x0 = ((u - rx - pad).floor() as i32).clamp(0, w);
        let x1 = ((u + rx + pad).ceil() as i32).clamp(0, w);
        let y0 = ((v - ry - pad).floor() as i32).clamp(0, h);
        let y1 = ((v + ry + pad).ceil() as i32).clamp(0, h);
        if x1 - x0 < 2 || y1 - y0 < 2 {
            return Ok(());
        }
        let mut mask = Mat::new_rows_cols_with_default(y1 - y0, x1 - x0, cvcore::CV_32F, Scalar::all(0.0))?;
        let centre = Point::new(((u - x0 as f64) * SUBPIXEL) as i32, ((v - y0 as f64) * SUBPIXEL) as i32);
        let axes = Size::new((rx * SUBPIXEL) as i32, (ry * SUBPIXEL) as i32);
        imgproc::ellipse(
            &mut mask,
            centre,
            axes,
            0.0,
            0.0,
            360.0,
            Scalar::all(1.0),
            -1,
            imgproc::LINE_AA,
            SHIFT,
        )?;
        let mut soft = Mat::default();
        let k = ((pad as i32) | 1).max(3);
        imgproc::gaussian_blur_def(&mask, &mut soft, Size::new(k, k), 0.0)?;
        let wi = frame.cols() as usize;
        let data = frame.data_typed_mut::<f32>()?;
        let m = soft.data_typed::<f32>()?;
        let mw = (x1 - x0) as usize;
        for j in 0..(y1 - y0) as usize {
            for i in 0..mw {
                let idx = (y0 as usize + j) * wi + x0 as usize + i;
                data[idx] *= 1.0 - (by as f32) * m[j * mw + i];
            }
        }
        Ok(())
    }
}

/// The fraction of the wall's light that reaches the camera through turbid water that lets
/// through 1 - `turbidity` of the glider's: the wall is half as far again.
fn wall_transmission(turbidity: f64) -> f32 {
    (1.0 - turbidity).max(0.0).powf(WALL_DISTANCE_RATIO) as f32
}

/// The grey to draw a glider of grey `g` with, before the wall's veil is laid over the whole
/// frame, so that it comes out veiled by its own transmission 1 - `turbidity`: light scattered in
/// front of it, not the wall showing through.
fn veiled_glider_grey(g: f32, turbidity: f64) -> f32 {
    let (tg, tw) = ((1.0 - turbidity) as f32, wall_transmission(turbidity));
    ((g * tg + VEIL_GREY * (tw - tg)) / tw).clamp(0.0, 255.0)
}

/// `n` points along each edge of the closed polygon `p` (its straight edges bend through the lens).
fn densify(p: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(p.len() * n);
    for (i, a) in p.iter().enumerate() {
        let b = p[(i + 1) % p.len()];
        for k in 0..n {
            let q = k as f64 / n as f64;
            out.push((a.0 + (b.0 - a.0) * q, a.1 + (b.1 - a.1) * q));
        }
    }
    out
}
