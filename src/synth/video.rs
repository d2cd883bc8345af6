//! A trial's video: the static wall behind the glide plane ([`wall_background`]), then frame by
//! frame the glider's sprite through the exact camera model, bubbles, lamp flicker, the surface's
//! reflection, motion blur and sensor noise ([`render_video`], with its [`VideoContext`]), and the
//! per-frame truth beside it ([`FrameTruth`]).

use std::path::Path;

use indicatif::ProgressBar;
use opencv::core::{self as cvcore, Mat, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;
use opencv::videoio::{VideoWriter, VideoWriterTrait};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};

use super::render::{PlaneCoords, Pose2, Sprite};
use super::scene::Disturbances;
use super::seed_for;
use super::spec::{CampaignSpec, TrialPlan};
use super::trial::TrialRun;
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};
use crate::table::Table;

/// The tank wall behind the glide plane: uneven light, soft tile joints, the bright underside of
/// the water surface above Z = 0.
pub(super) fn wall_background(pc: &PlaneCoords) -> Result<Mat> {
    let mut img = Mat::new_rows_cols_with_default(pc.h as i32, pc.w as i32, cvcore::CV_32F, Scalar::all(0.0))?;
    {
        let data = img.data_typed_mut::<f32>()?;
        for (i, v) in data.iter_mut().enumerate() {
            let (x, z) = (pc.x[i] as f64, pc.z[i] as f64);
            *v = if x.is_nan() {
                100.0
            } else if z < 0.0 {
                205.0 + 10.0 * (x * 3.0).sin() as f32
            } else {
                let tile = 0.15;
                let jx = (x / tile - (x / tile).round()).abs() * tile;
                let jz = (z / tile - (z / tile).round()).abs() * tile;
                let joint = (-(jx / 0.003).powi(2)).exp().max((-(jz / 0.003).powi(2)).exp());
                let shade = 0.08 * (1.7 * x + 0.4).sin() * (2.3 * z + 1.0).cos() + 0.05 * (5.0 * x * z).sin();
                (165.0 * (1.0 + shade) - 18.0 * joint) as f32
            };
        }
    }
    let mut img = super::render::downsample(&img, pc.k)?;
    super::render::apply_illumination(&mut img, 0.3)?;
    Ok(img)
}

pub(super) struct VideoContext<'a> {
    pub(super) spec: &'a CampaignSpec,
    pub(super) cam: &'a PlaneCamera,
    pub(super) pc1: &'a PlaneCoords,
    pub(super) pc2: &'a PlaneCoords,
    pub(super) background: &'a Mat,
    pub(super) sprite: &'a Sprite,
    pub(super) fourcc: i32,
    pub(super) bar: &'a ProgressBar,
}

#[derive(Clone, Copy)]
struct Bubble {
    u: f64,
    v: f64,
    r: f64,
    rise: f64,
    phase: f64,
    front: bool,
}

/// Final-resolution window around a glider centred at (x, z), or None if out of view.
fn glider_window(cam: &PlaneCamera, x: f64, z: f64, radius: f64) -> Result<Option<Rect>> {
    let ring: Vec<(f64, f64)> = (0..24)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 24.0;
            (x + radius * a.cos(), z + radius * a.sin())
        })
        .collect();
    let px = cam.project(&ring)?;
    let (w, h) = (cam.intrinsics.width_px as f64, cam.intrinsics.height_px as f64);
    let u0 = px.iter().map(|p| p.x).fold(f64::INFINITY, f64::min).floor().max(0.0);
    let v0 = px.iter().map(|p| p.y).fold(f64::INFINITY, f64::min).floor().max(0.0);
    let u1 = px.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max).ceil().min(w);
    let v1 = px.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max).ceil().min(h);
    if u1 - u0 < 2.0 || v1 - v0 < 2.0 {
        return Ok(None);
    }
    Ok(Some(Rect::new(
        u0 as i32,
        v0 as i32,
        (u1 - u0) as i32,
        (v1 - v0) as i32,
    )))
}

fn composite(frame: &mut Mat, cov: &Mat, roi: Rect, grey: f32, alpha: f32) -> Result<()> {
    let w = frame.cols() as usize;
    let data = frame.data_typed_mut::<f32>()?;
    let c = cov.data_typed::<f32>()?;
    for j in 0..roi.height as usize {
        for i in 0..roi.width as usize {
            let a = alpha * c[j * roi.width as usize + i].clamp(0.0, 1.0);
            let idx = (roi.y as usize + j) * w + roi.x as usize + i;
            data[idx] = data[idx] * (1.0 - a) + grey * a;
        }
    }
    Ok(())
}

fn draw_bubble(frame: &mut Mat, b: &Bubble, t: f64) -> Result<()> {
    let shift = 4;
    let s = (1 << shift) as f64;
    let u = b.u + 0.35 * b.r * (2.0 * t + b.phase).sin();
    let c = cvcore::Point::new((u * s) as i32, (b.v * s) as i32);
    let r = (b.r * s) as i32;
    imgproc::circle(frame, c, r, Scalar::all(190.0), -1, imgproc::LINE_AA, shift)?;
    imgproc::circle(frame, c, r, Scalar::all(245.0), 1, imgproc::LINE_AA, shift)?;
    Ok(())
}

/// Bubbles rise at about this speed (m/s).
const BUBBLE_RISE_M_S: f64 = 0.22;

/// The rising bubbles of a video: those in view, and how many new ones enter from below per frame.
struct Bubbles {
    list: Vec<Bubble>,
    spawn: Option<Poisson<f64>>,
    width: f64,
    height: f64,
    scale: f64,
    rise_px_s: f64,
}

impl Bubbles {
    /// The spec's bubbles in view at the start (drawn from `rng`), for frames of `width` x
    /// `height` px at `fps` with `px_per_m` on the glide plane.
    fn new(spec: &CampaignSpec, width: f64, height: f64, px_per_m: f64, rng: &mut ChaCha8Rng) -> Self {
        let rise_px_s = BUBBLE_RISE_M_S * px_per_m;
        let lifetime = height / rise_px_s;
        let mut b = Bubbles {
            list: Vec::new(),
            spawn: Poisson::new((spec.noise.bubbles / lifetime / spec.camera.fps).max(1e-12)).ok(),
            width,
            height,
            scale: width / 1280.0,
            rise_px_s,
        };
        if spec.noise.bubbles > 0.0 {
            let n0 = Poisson::new(spec.noise.bubbles)
                .map(|p| p.sample(rng) as usize)
                .unwrap_or(0);
            for _ in 0..n0 {
                let v = rng.gen_range(0.0..height);
                let bubble = b.fresh(rng, v);
                b.list.push(bubble);
            }
        }
        b
    }

    /// A new bubble at height `v` (px).
    fn fresh(&self, rng: &mut ChaCha8Rng, v: f64) -> Bubble {
        Bubble {
            u: rng.gen_range(0.0..self.width),
            v,
            r: rng.gen_range(1.5..6.5) * self.scale.max(0.5),
            rise: self.rise_px_s * rng.gen_range(0.7..1.3),
            phase: rng.gen_range(0.0..6.3),
            front: rng.gen_bool(0.5),
        }
    }

    /// One frame on (`dt` s): every bubble rises, those above the view leave, new ones enter below.
    fn advance(&mut self, dt: f64, rng: &mut ChaCha8Rng) {
        for b in self.list.iter_mut() {
            b.v -= b.rise * dt;
        }
        self.list.retain(|b| b.v > -10.0);
        if let Some(sp) = &self.spawn {
            for _ in 0..sp.sample(rng) as usize {
                let b = self.fresh(rng, self.height + 8.0);
                self.list.push(b);
            }
        }
    }

    /// Draws the bubbles in front of the glider (`front`) or behind it.
    fn draw(&self, frame: &mut Mat, t: f64, front: bool) -> Result<()> {
        for b in self.list.iter().filter(|b| b.front == front) {
            draw_bubble(frame, b, t)?;
        }
        Ok(())
    }

    /// How many bubbles in front of the glider overlap `roi`.
    fn in_front_of(&self, roi: Rect) -> usize {
        self.list
            .iter()
            .filter(|b| {
                b.front
                    && b.u + b.r >= roi.x as f64
                    && b.u - b.r <= (roi.x + roi.width) as f64
                    && b.v + b.r >= roi.y as f64
                    && b.v - b.r <= (roi.y + roi.height) as f64
            })
            .count()
    }
}

/// Motion blur: each frame averages the glider at these fractions of a frame's time around it.
const EXPOSURE_FRACTIONS: [f64; 3] = [-0.25, 0.0, 0.25];

/// Renders one trial's video and its per-frame truth.
pub(super) fn render_video(
    ctx: &VideoContext,
    plan: &TrialPlan,
    run: &TrialRun,
    tdir: &Path,
    truth_dir: &Path,
) -> Result<()> {
    let spec = ctx.spec;
    let (w, h) = (spec.camera.width_px as f64, spec.camera.height_px as f64);
    let fps = spec.camera.fps;
    let ext = super::spec::video_extension(&spec.camera.codec);
    let final_path = tdir.join(format!("video.{ext}"));
    let tmp_path = tdir.join(format!(".video.partial.{ext}"));
    let size = Size::new(w as i32, h as i32);
    // Grey frames go to the encoder as they are (no BGR conversion on either side), unless the
    // white balance drifts.
    let colour = spec.disturbances.white_balance_drift > 0.0;
    let mut writer = VideoWriter::new(crate::error::utf8(&tmp_path)?, ctx.fourcc, fps, size, colour)?;
    if !writer.is_opened()? {
        return Err(Error::file(&final_path, "cannot open the video writer"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed_for(spec.seed, 5000 + plan.index as u64));
    let px_per_m = spec.camera.fx_px / spec.plane.distance_m;
    let mut bubbles = Bubbles::new(spec, w, h, px_per_m, &mut rng);
    let n_frames = (run.duration() * fps).floor() as usize + 1;
    let mut rows: Vec<FrameTruth> = Vec::with_capacity(n_frames);
    let noise = NoisePool::new(w as usize, h as usize, spec.noise.pixel_sigma, &mut rng);
    // The tank's disturbances draw from their own generator, so that a spec without them makes
    // the same videos as before they existed.
    let scene = Disturbances::new(spec, ctx.cam, plan.index, run.duration(), px_per_m);
    let background = scene.wall(ctx.background)?;
    let glider = GliderView::new(ctx, spec);
    let surface: Vec<usize> = (0..ctx.pc1.x.len()).filter(|&i| ctx.pc1.z[i] < 0.0).collect();
    // One frame buffer and one 8-bit buffer for the whole video (a fresh 1280 x 720 float frame
    // each time cost its page faults).
    let mut frame = Mat::default();
    let mut grey = Mat::new_rows_cols_with_default(h as i32, w as i32, cvcore::CV_8U, Scalar::all(0.0))?;
    for n in 0..n_frames {
        let t = n as f64 / fps;
        background.copy_to(&mut frame)?;
        bubbles.advance(1.0 / fps, &mut rng);
        bubbles.draw(&mut frame, t, false)?;
        let st = run.state_at(t);
        let offset = glider.drift(st.x_m);
        scene.draw_behind(&mut frame, t, &st, glider.length, offset, glider.release_offset)?;
        let mut truth = glider.draw(&mut frame, run, n, t, &bubbles, scene.glider_grey)?;
        truth.pole_touches = scene.pole_touches(t, st.z_m);
        bubbles.draw(&mut frame, t, true)?;
        to_8_bits(ctx, &scene, &noise, &surface, &mut frame, &mut grey, t, &mut rng)?;
        match scene.white_balance(t) {
            Some((b, g, r)) => {
                let mut bgr = Mat::default();
                imgproc::cvt_color_def(&grey, &mut bgr, imgproc::COLOR_GRAY2BGR)?;
                let mut balanced = Mat::default();
                cvcore::multiply(&bgr, &Scalar::new(b, g, r, 1.0), &mut balanced, 1.0, -1)?;
                writer.write(&balanced)?;
            }
            None => writer.write(&grey)?,
        }
        rows.push(truth);
        ctx.bar.inc(1);
    }
    writer.release()?;
    crate::files::rename(&tmp_path, &final_path)?;
    crate::files::create_dir_all(truth_dir)?;
    write_frame_truth(&rows, &truth_dir.join("frames.csv"))
}

/// How the camera sees the glider: its sprite's length, and where its path runs off the glide
/// plane (lateral drift: the path heads out of the plane, towards the camera for a positive angle,
/// from the release's distance to it).
struct GliderView<'a> {
    ctx: &'a VideoContext<'a>,
    length: f64,
    eye: (f64, f64, f64),
    release_x: f64,
    release_offset: f64,
    yaw_cos: f64,
    drift_tan: f64,
    width: f64,
    height: f64,
    fps: f64,
}

impl<'a> GliderView<'a> {
    fn new(ctx: &'a VideoContext<'a>, spec: &CampaignSpec) -> Self {
        let psi = spec.disturbances.lateral_drift_deg.to_radians();
        GliderView {
            ctx,
            length: ctx.sprite.outline.iter().map(|p| p.0.abs()).fold(0.0, f64::max) * 2.0,
            eye: ctx.cam.pose.eye(),
            release_x: spec.tank.release_x_m,
            release_offset: spec.disturbances.release_offset_m,
            yaw_cos: psi.cos(),
            drift_tan: psi.tan(),
            width: spec.camera.width_px as f64,
            height: spec.camera.height_px as f64,
            fps: spec.camera.fps,
        }
    }

    /// How far off the glide plane the glider is at `x` (m, towards the camera positive).
    fn drift(&self, x: f64) -> f64 {
        self.release_offset + (x - self.release_x) * self.drift_tan
    }

    /// Frame `n` at `t`: the glider (motion-blurred over the exposure) and its mirror image in the
    /// surface composited into `frame`; its truth (where the camera sees it, how much is in view,
    /// its silhouette, the bubbles in front of it).
    fn draw(
        &self,
        frame: &mut Mat,
        run: &TrialRun,
        n: usize,
        t: f64,
        bubbles: &Bubbles,
        glider_grey: f32,
    ) -> Result<FrameTruth> {
        let ctx = self.ctx;
        let st = run.state_at(t);
        let offset = self.drift(st.x_m);
        let poses: Vec<Pose2> = EXPOSURE_FRACTIONS
            .iter()
            .map(|&f| {
                let s = run.state_at((t + f / self.fps).max(0.0));
                Pose2 {
                    x: s.x_m,
                    z: s.z_m,
                    theta: s.theta,
                    offset_m: self.drift(s.x_m),
                    yaw_cos: self.yaw_cos,
                }
            })
            .collect();
        let mut truth = FrameTruth::new(n, t, &st);
        truth.offset_m = offset;
        // Where the camera sees a point of the glider (on the glide plane, unless it drifts off it).
        let eye = self.eye;
        let seen = |p: (f64, f64)| super::render::seen_at(eye, offset, p);
        let (sx, sz) = seen((st.x_m, st.z_m));
        let magnified = eye.2 / (eye.2 - offset);
        let centre = ctx.cam.project(&[(sx, sz)])?[0];
        truth.u_px = centre.x;
        truth.v_px = centre.y;
        truth.visibility = self.visibility(&st, &seen)?;
        let reach = 0.6 * self.length * magnified;
        if let Some(roi) = glider_window(ctx.cam, sx, sz, reach)? {
            let cov = super::render::glider_coverage(ctx.pc2, roi, ctx.sprite, &poses, false, eye)?;
            if let Some((u, v, a)) = super::render::coverage_centroid(&cov, roi)? {
                truth.silhouette_u_px = Some(u);
                truth.silhouette_v_px = Some(v);
                truth.area_px = a;
            }
            composite(frame, &cov, roi, glider_grey, 1.0)?;
            truth.front_bubbles = bubbles.in_front_of(roi);
        }
        if st.z_m < 0.8 * self.length {
            let (mx, mz) = seen((st.x_m, -st.z_m));
            if let Some(roi) = glider_window(ctx.cam, mx, mz, reach)? {
                let cov = super::render::glider_coverage(ctx.pc2, roi, ctx.sprite, &poses, true, eye)?;
                composite(frame, &cov, roi, 120.0, 0.45)?;
            }
        }
        Ok(truth)
    }

    /// Which part of the outline is in the image at state `st`.
    fn visibility(&self, st: &crate::model::State, seen: &dyn Fn((f64, f64)) -> (f64, f64)) -> Result<&'static str> {
        let (w, h) = (self.width, self.height);
        let outline_tank: Vec<(f64, f64)> = self
            .ctx
            .sprite
            .outline
            .iter()
            .map(|&(bx, bz)| {
                let (s, c) = st.theta.sin_cos();
                seen((
                    st.x_m + bx * self.yaw_cos * c + bz * s,
                    st.z_m - bx * self.yaw_cos * s + bz * c,
                ))
            })
            .collect();
        let outline_px = self.ctx.cam.project(&outline_tank)?;
        let inside = outline_px
            .iter()
            .filter(|p| p.x >= 0.0 && p.y >= 0.0 && p.x <= w - 1.0 && p.y <= h - 1.0)
            .count();
        Ok(if inside == outline_px.len() {
            "full"
        } else if inside > 0 {
            "partial"
        } else {
            "out"
        })
    }
}

/// The frame in 8 bits: the lights' flicker and the camera's exposure, the moving glitter of the
/// surface (the pixels `surface` that see above the water), the water's veil and sensor noise, in
/// one pass.
#[allow(clippy::too_many_arguments)]
fn to_8_bits(
    ctx: &VideoContext,
    scene: &Disturbances,
    noise: &NoisePool,
    surface: &[usize],
    frame: &mut Mat,
    grey: &mut Mat,
    t: f64,
    rng: &mut ChaCha8Rng,
) -> Result<()> {
    let gain = (1.0 + 0.02 * (std::f64::consts::TAU * 1.3 * t).sin() + 0.006 * rng.gen_range(-1.0..1.0)) as f32
        * scene.exposure(t);
    let (keep, veil) = scene.veil();
    {
        let data = frame.data_typed_mut::<f32>()?;
        for &i in surface {
            let x = ctx.pc1.x[i] as f64;
            data[i] += (14.0 * (37.0 * x + 3.1 * t).sin() * (11.0 * x - 1.7 * t).sin()) as f32;
        }
    }
    let noise_field = &noise.fields[rng.gen_range(0..noise.fields.len())];
    let (ox, oy) = (rng.gen_range(0..noise.pad), rng.gen_range(0..noise.pad));
    let (w, h) = (frame.cols() as usize, frame.rows() as usize);
    let src = frame.data_typed::<f32>()?;
    let dst = grey.data_typed_mut::<u8>()?;
    let nw = noise.width;
    for y in 0..h {
        let nrow = &noise_field[(y + oy) * nw + ox..(y + oy) * nw + ox + w];
        for ((d, s), z) in dst[y * w..(y + 1) * w]
            .iter_mut()
            .zip(&src[y * w..(y + 1) * w])
            .zip(nrow)
        {
            *d = round_to_u8((s * keep + veil) * gain + z);
        }
    }
    Ok(())
}

/// `v.round().clamp(0.0, 255.0) as u8`, exactly, without the call to libm's roundf that
/// `f32::round` becomes on baseline x86-64 (it was a twentieth of the synthesis time).
fn round_to_u8(v: f32) -> u8 {
    if !(v > 0.0) {
        0
    } else if v >= 255.0 {
        255
    } else {
        // v - trunc(v) is exact for |v| < 2^23.
        let t = v as u32;
        (t + (v - t as f32 >= 0.5) as u32) as u8
    }
}

/// Gaussian sensor noise for video frames: a few fields larger than the frame, each frame taking
/// one at a random offset, added in the same pass as the flicker gain and the conversion to 8 bits.
struct NoisePool {
    fields: Vec<Vec<f32>>,
    width: usize,
    pad: usize,
}

impl NoisePool {
    fn new<R: Rng>(w: usize, h: usize, sigma: f64, rng: &mut R) -> Self {
        let pad = 61;
        let (nw, nh) = (w + pad, h + pad);
        let normal = rand_distr::Normal::new(0.0, sigma.max(0.0) as f32).expect("a valid sigma");
        let fields = (0..6)
            .map(|_| {
                (0..nw * nh)
                    .map(|_| if sigma > 0.0 { normal.sample(rng) } else { 0.0 })
                    .collect()
            })
            .collect();
        NoisePool { fields, width: nw, pad }
    }
}

struct FrameTruth {
    frame: usize,
    t_s: f64,
    x_m: f64,
    z_m: f64,
    pitch_deg: f64,
    /// How far the glider has left the glide plane towards the camera (m).
    offset_m: f64,
    /// The holding pole touches the glider (or is within a few centimetres of it).
    pole_touches: bool,
    u_px: f64,
    v_px: f64,
    silhouette_u_px: Option<f64>,
    silhouette_v_px: Option<f64>,
    area_px: f64,
    visibility: &'static str,
    front_bubbles: usize,
}

impl FrameTruth {
    fn new(frame: usize, t_s: f64, s: &crate::model::State) -> Self {
        FrameTruth {
            frame,
            t_s,
            x_m: s.x_m,
            z_m: s.z_m,
            pitch_deg: s.theta.to_degrees(),
            offset_m: 0.0,
            pole_touches: false,
            u_px: f64::NAN,
            v_px: f64::NAN,
            silhouette_u_px: None,
            silhouette_v_px: None,
            area_px: 0.0,
            visibility: "out",
            front_bubbles: 0,
        }
    }
}

fn write_frame_truth(rows: &[FrameTruth], path: &Path) -> Result<()> {
    Table::new()
        .i64("frame", rows.iter().map(|r| Some(r.frame as i64)).collect())
        .f64("t_s", rows.iter().map(|r| Some(r.t_s)).collect())
        .f64("x_m", rows.iter().map(|r| Some(r.x_m)).collect())
        .f64("z_m", rows.iter().map(|r| Some(r.z_m)).collect())
        .f64("pitch_deg", rows.iter().map(|r| Some(r.pitch_deg)).collect())
        .f64("offset_m", rows.iter().map(|r| Some(r.offset_m)).collect())
        .f64("u_px", rows.iter().map(|r| Some(r.u_px)).collect())
        .f64("v_px", rows.iter().map(|r| Some(r.v_px)).collect())
        .f64("silhouette_u_px", rows.iter().map(|r| r.silhouette_u_px).collect())
        .f64("silhouette_v_px", rows.iter().map(|r| r.silhouette_v_px).collect())
        .f64("area_px", rows.iter().map(|r| Some(r.area_px)).collect())
        .str(
            "visibility",
            rows.iter().map(|r| Some(r.visibility.to_string())).collect(),
        )
        .i64(
            "front_bubbles",
            rows.iter().map(|r| Some(r.front_bubbles as i64)).collect(),
        )
        .i64(
            "pole_touches",
            rows.iter().map(|r| Some(r.pole_touches as i64)).collect(),
        )
        .write(path)
}

#[cfg(test)]
mod tests {
    use super::round_to_u8;

    #[test]
    fn round_to_u8_is_round_then_clamp() {
        let mut values: Vec<f32> = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            0.0,
            0.5,
            1.5,
            2.5,
            254.5,
            254.49998,
            255.0,
            255.5,
            1e9,
            -1e9,
        ];
        values.extend((-2000..300_000).map(|i| i as f32 * 0.001 - 0.5));
        values
            .extend((0..=255).flat_map(|k| [k as f32 + 0.5, (k as f32 + 0.5).next_down(), (k as f32 + 0.5).next_up()]));
        for v in values {
            assert_eq!(round_to_u8(v), v.round().clamp(0.0, 255.0) as u8, "{v}");
        }
    }
}
