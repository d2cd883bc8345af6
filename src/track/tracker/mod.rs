//! One frame's detection, gating and measurement: the [`Tracker`] keeps an OpenCV Kalman filter
//! (constant velocity, pixels), finds the dark candidates near its prediction
//! ([`Candidate`](candidates::Candidate), in `candidates`), and measures the silhouette's
//! centroid and axis in tank coordinates ([`Measurement`], in `measure`). [`Tracker::search`] says where
//! the next frame is searched ([`Search`]) and [`Tracker::step`] runs one frame's steps, one
//! function each.

mod candidates;
mod measure;
mod template;

use opencv::core::{Mat, Rect, CV_64F};
use opencv::prelude::*;
use opencv::video;

use super::{PlaneMap, TrackOptions};
use crate::artifact::Quality;
use crate::camera::PlaneCamera;
use crate::error::Result;
use candidates::Candidate;
pub(super) use measure::Measurement;
use template::{Template, PLAIN_VIEW};

/// What one frame's search looks at: the frame's grey levels and the background's (row-major, the
/// tracker's width), the exposure gain between them, and the search window.
#[derive(Clone, Copy)]
struct Frame<'a> {
    grey: &'a [u8],
    bg: &'a [u8],
    gain: f32,
    win: Rect,
}

/// One frame's result: the silhouette measured (if any), the glider's position (measured,
/// matched or predicted), the frame's quality and the body pitch (deg, only where measured).
pub(super) struct Step {
    pub(super) m: Option<Measurement>,
    pub(super) position: Option<Position>,
    pub(super) quality: Quality,
    pub(super) pitch: Option<f64>,
}

/// The glider's position in pixels and on the glide plane (m), with the standard deviation per
/// axis of a predicted one (m).
#[derive(Debug, Clone, Copy)]
pub(super) struct Position {
    pub(super) u: f64,
    pub(super) v: f64,
    pub(super) x: f64,
    pub(super) z: f64,
    pub(super) sigma_m: Option<f64>,
}

impl Position {
    fn measured(m: &Measurement) -> Self {
        Position {
            u: m.u,
            v: m.v,
            x: m.x,
            z: m.z,
            sigma_m: None,
        }
    }
}

/// Where a frame's step looks, decided before the frame is read ([`Tracker::search`]): the search
/// window, the filter's prediction, and every pixel the step may read (the window and the shifts
/// the template may be matched over), so that only that region of a colour frame need be grey.
#[derive(Clone, Copy)]
pub(super) struct Search {
    win: Rect,
    predicted: Option<Predicted>,
    pub(super) reads: Rect,
}

/// The Kalman filter's prediction of where the glider is: the pixel, the position's standard
/// deviation (px) and the glider's last size (the larger side of its box, px).
#[derive(Clone, Copy)]
struct Predicted {
    u: f64,
    v: f64,
    sigma: f64,
    size: f64,
}

/// A silhouette's area outside these fractions of the glider's (the running median of recent ok
/// frames) is not the glider's whole and alone: the frame is occluded.
const OFF_AREA: (f64, f64) = (0.85, 1.15);

/// Where the glider crosses a feature of the background nearly as dark as itself (a dark line of
/// the wall), too little contrast is left for the noise guard and it is cut. When a frame's
/// silhouette comes out smaller than the glider's, the frame is segmented again with a pixel
/// taken as the glider's where it covers more than this fraction of the contrast left there, by
/// at least CONTRAST_FLOOR grey levels (above the noise); that silhouette is kept when its area is
/// nearer the glider's. (Not in every frame: in Tracktor's mouse video the mouse's dark
/// reflection in the arena's dark glossy wall would then join it.)
const DARK_FEATURE_COVERAGE: f32 = 0.75;
const CONTRAST_FLOOR: f32 = 6.0;

/// At a track's start, a candidate cut by the image border is taken over the largest one wholly in
/// view when it is this many times larger.
const SPECK_RATIO: f64 = 4.0;

/// Frames in a row whose area alone is off the reference, all alike, after which their area
/// becomes the reference (half a second at 30 frames/s) ...
const STALE_AREA_FRAMES: usize = 15;
/// ... all within this fraction of their median (the [`OFF_AREA`] band's half width).
const STALE_AREA_SPREAD: f64 = OFF_AREA.1 - 1.0;

/// The reference area is the median of the last this many ok frames' areas (one second at 30
/// frames/s), and needs at least REF_AREA_MIN of them.
const REF_AREA_FRAMES: usize = 31;
const REF_AREA_MIN: usize = 3;

/// The running glider grey follows each ok frame's by this weight (a time constant of ten frames).
const GREY_FOLLOW: f64 = 0.1;

/// The detection threshold: this fraction of the glider's contrast once it is known, within
/// THRESHOLD_RANGE grey levels; before, THRESHOLD_FIRST.
const THRESHOLD_FRACTION: f64 = 0.25;
const THRESHOLD_RANGE: (f64, f64) = (12.0, 120.0);
const THRESHOLD_FIRST: f32 = 30.0;

/// The search window reaches this fraction of the glider's size beyond its last box, plus
/// WINDOW_SIGMAS standard deviations of the prediction and WINDOW_PAD_PX.
const WINDOW_SIZE_FRACTION: f64 = 0.4;
const WINDOW_SIGMAS: f64 = 3.0;
const WINDOW_PAD_PX: f64 = 6.0;
/// A window this narrow (px) or narrower holds nothing to search.
const WINDOW_MIN_PX: i32 = 2;

/// Parts whose centroids are within half the glider's size of the prediction, plus GATE_SIGMAS
/// standard deviations and GATE_PAD_PX, are the glider's (a bubble in front can cut it in two).
const GATE_SIGMAS: f64 = 3.0;
const GATE_PAD_PX: f64 = 5.0;

/// What reaches the image border from nearby is left out when the parts wholly in view make
/// between these fractions of the glider's area (a pole or a cable held from outside the view).
const INNER_AREA: (f64, f64) = (0.6, 1.6);
/// A glider away from the border is between these fractions of the area it had.
const PLAUSIBLE_AREA: (f64, f64) = (0.25, 4.0);

/// After this many frames in a row without the glider the track ends, and a new one must start.
const MAX_MISSES: usize = 15;

/// A frame without a measurement gets the Kalman filter's prediction while its standard deviation
/// (px, radial) is below this: a confident prediction, a few frames after the last measurement.
const PREDICT_MAX_SIGMA_PX: f64 = 4.0;

/// A frame is occluded when bright pixels (a bubble in front) cover more than this fraction of the
/// silhouette, or bright pixels at its edge more than NOTCH_FRACTION.
const OCCLUDED_FRACTION: f64 = 0.1;
const NOTCH_FRACTION: f64 = 0.02;

/// The nose is told by the motion once the glider moves this fast (px per frame); before that
/// (hanging still before release) the pitch keeps its last orientation.
const MOVING_PX_PER_FRAME: f64 = 0.5;

/// The Kalman filter's white acceleration (px/frame^2) and measurement variance (px^2, 0.5 px);
/// a new track's position variance (px^2) and velocity variance ((px/frame)^2).
const KF_ACCELERATION: f64 = 0.3;
const KF_MEASUREMENT_VARIANCE: f64 = 0.25;
const KF_START_POSITION_VARIANCE: f64 = 1.0;
const KF_START_VELOCITY_VARIANCE: f64 = 4.0;

pub(super) struct Tracker<'a> {
    map: &'a PlaneMap,
    cam: &'a PlaneCamera,
    width: i32,
    height: i32,
    kf: video::KalmanFilter,
    tracking: bool,
    misses: usize,
    /// The glider's grey level (running), at the background's exposure (the frame's gain taken out).
    glider_grey: Option<f64>,
    /// Reference silhouette area (running median of recent ok frames).
    areas: Vec<f64>,
    /// Areas of the latest run of frames flagged for their area alone (see [`STALE_AREA_FRAMES`]).
    off_areas: Vec<f64>,
    last_bbox: Rect,
    last_pitch: Option<f64>,
    last_touched_border: bool,
    /// The glider's coverage in its last ok frame, matched where a dark feature cuts it.
    template: Option<Template>,
    opts: &'a TrackOptions,
    /// The background model's [`super::background::Background::stays`].
    stays: &'a [bool],
}

fn mat_at(m: &Mat, r: i32, c: i32) -> f64 {
    *m.at_2d::<f64>(r, c).unwrap_or(&0.0)
}

impl<'a> Tracker<'a> {
    pub(super) fn new(
        map: &'a PlaneMap,
        cam: &'a PlaneCamera,
        opts: &'a TrackOptions,
        stays: &'a [bool],
    ) -> Result<Self> {
        let mut kf = video::KalmanFilter::new(4, 2, 0, CV_64F)?;
        let f = Mat::from_slice_2d(&[
            [1.0, 0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])?;
        kf.set_transition_matrix(f);
        kf.set_measurement_matrix(Mat::from_slice_2d(&[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])?);
        let q = KF_ACCELERATION.powi(2);
        kf.set_process_noise_cov(Mat::from_slice_2d(&[
            [q / 4.0, 0.0, q / 2.0, 0.0],
            [0.0, q / 4.0, 0.0, q / 2.0],
            [q / 2.0, 0.0, q, 0.0],
            [0.0, q / 2.0, 0.0, q],
        ])?);
        let r = KF_MEASUREMENT_VARIANCE;
        kf.set_measurement_noise_cov(Mat::from_slice_2d(&[[r, 0.0], [0.0, r]])?);
        Ok(Tracker {
            map,
            cam,
            width: cam.intrinsics.width_px as i32,
            height: cam.intrinsics.height_px as i32,
            kf,
            tracking: false,
            misses: 0,
            glider_grey: None,
            areas: Vec::new(),
            off_areas: Vec::new(),
            last_bbox: Rect::default(),
            last_pitch: None,
            last_touched_border: false,
            template: None,
            opts,
            stays,
        })
    }

    fn ref_area(&self) -> Option<f64> {
        if self.areas.len() < REF_AREA_MIN {
            return None;
        }
        let mut a = self.areas.clone();
        crate::stats::upper_median(&mut a, |x, y| x.total_cmp(y))
    }

    fn start(&mut self, u: f64, v: f64) -> Result<()> {
        let state = Mat::from_slice(&[u, v, 0.0, 0.0])?.t()?.to_mat()?;
        self.kf.set_state_post(state);
        let (p, v) = (KF_START_POSITION_VARIANCE, KF_START_VELOCITY_VARIANCE);
        self.kf.set_error_cov_post(Mat::from_slice_2d(&[
            [p, 0.0, 0.0, 0.0],
            [0.0, p, 0.0, 0.0],
            [0.0, 0.0, v, 0.0],
            [0.0, 0.0, 0.0, v],
        ])?);
        self.tracking = true;
        self.misses = 0;
        Ok(())
    }

    fn threshold(&self, bg_level: f64) -> f32 {
        match self.glider_grey {
            Some(g) => (THRESHOLD_FRACTION * (bg_level - g)).clamp(THRESHOLD_RANGE.0, THRESHOLD_RANGE.1) as f32,
            None => THRESHOLD_FIRST,
        }
    }

    /// Body pitch from the silhouette axis and the direction of motion in the tank.
    fn pitch(&mut self, axis_deg: f64, vel: (f64, f64), moving: bool) -> f64 {
        let base = axis_deg + self.opts.pitch_offset_deg;
        let cands = [base, base + 180.0, base - 180.0];
        let wrap = |a: f64| (a + 180.0).rem_euclid(360.0) - 180.0;
        let pick = if moving {
            // The nose points along the motion: body forward is (cos th, -sin th) in (X, Z).
            cands
                .iter()
                .copied()
                .max_by(|a, b| {
                    let da = a.to_radians().cos() * vel.0 - a.to_radians().sin() * vel.1;
                    let db = b.to_radians().cos() * vel.0 - b.to_radians().sin() * vel.1;
                    da.total_cmp(&db)
                })
                .unwrap_or(base)
        } else if let Some(prev) = self.last_pitch {
            cands
                .iter()
                .copied()
                .min_by(|a, b| wrap(a - prev).abs().total_cmp(&wrap(b - prev).abs()))
                .unwrap_or(base)
        } else {
            cands
                .iter()
                .copied()
                .find(|a| a.to_radians().cos() >= 0.0)
                .unwrap_or(base)
        };
        let p = wrap(pick);
        self.last_pitch = Some(p);
        p
    }

    /// The parts of `cands` that make the glider: every dark part near the prediction when
    /// tracking, else the candidate a new track starts on. `ref_area` is [`Self::ref_area`].
    fn choose(&self, cands: Vec<Candidate>, predicted: Option<Predicted>, ref_area: Option<f64>) -> Vec<Candidate> {
        match predicted {
            Some(p) => self.near(cands, p, ref_area),
            None => self.new_track(cands),
        }
    }

    /// Every dark part near the prediction `p`: a bubble in front can cut the silhouette in two.
    fn near(&self, cands: Vec<Candidate>, p: Predicted, ref_area: Option<f64>) -> Vec<Candidate> {
        let gate = 0.5 * p.size + GATE_SIGMAS * p.sigma + GATE_PAD_PX;
        let mut near: Vec<Candidate> = cands
            .into_iter()
            .filter(|c| (c.centroid.0 - p.u).hypot(c.centroid.1 - p.v) < gate)
            .collect();
        let at_border = |c: &Candidate| {
            c.bbox.x <= 0
                || c.bbox.y <= 0
                || c.bbox.x + c.bbox.width >= self.width
                || c.bbox.y + c.bbox.height >= self.height
        };
        // What reaches the image border from nearby is not the glider when the parts wholly in
        // view make a glider of the size it had: it is a pole or a cable held from outside the view.
        let inner: f64 = near.iter().filter(|c| !at_border(c)).map(|c| c.area).sum();
        if ref_area.is_some_and(|a| inner > INNER_AREA.0 * a && inner < INNER_AREA.1 * a) {
            near.retain(|c| !at_border(c));
        }
        let total: f64 = near.iter().map(|c| c.area).sum();
        // A glider entering or leaving the view may be any size; otherwise it must be of about
        // the size it had.
        let plausible = ref_area.is_none_or(|a| total > PLAUSIBLE_AREA.0 * a && total < PLAUSIBLE_AREA.1 * a)
            || near.iter().any(at_border);
        if !plausible {
            near.clear();
        }
        near.sort_by(|a, b| b.area.total_cmp(&a.area));
        near
    }

    /// A new track starts on the largest candidate wholly inside the view that is not a static
    /// difference (where the background's samples differ too: an object in view for part of the
    /// video). Else on the largest wholly inside: one cut by the image border is more often a
    /// fixed feature at the edge of the scene than the object, unless the whole ones are specks
    /// beside it (the glitter of the surface beside a glider held on a pole from above the view).
    fn new_track(&self, cands: Vec<Candidate>) -> Vec<Candidate> {
        let inside = |c: &Candidate| {
            c.bbox.x > 0
                && c.bbox.y > 0
                && c.bbox.x + c.bbox.width < self.width
                && c.bbox.y + c.bbox.height < self.height
        };
        let best = |v: Vec<Candidate>| v.into_iter().max_by(|a, b| a.area.total_cmp(&b.area));
        let (whole, cut): (Vec<Candidate>, Vec<Candidate>) = cands.into_iter().partition(inside);
        let (moving, still): (Vec<Candidate>, Vec<Candidate>) = whole.into_iter().partition(|c| !c.stays_put);
        if let Some(m) = best(moving) {
            return vec![m];
        }
        match (best(still), best(cut)) {
            (Some(w), Some(c)) if c.area > SPECK_RATIO * w.area => vec![c],
            (w, c) => w.or(c).into_iter().collect(),
        }
    }

    /// One frame: the search window from the prediction, the glider's silhouette there
    /// ([`Self::silhouette`]); where a dark feature of the scene hides part of it, its position
    /// from its template ([`Self::assemble`]); else the silhouette's measurement, the filter's
    /// update and the pitch, the frame's quality, and what the tracker learns from it; with no
    /// silhouette, the prediction where it is confident ([`Self::miss_or_predict`]).
    pub(super) fn step(&mut self, search: Search, grey: &[u8], bg: &[u8], gain: f32, bg_level: f64) -> Result<Step> {
        let thresh = self.threshold(bg_level);
        // (Learnt from earlier frames: it changes only at the end of this one.)
        let ref_area = self.ref_area();
        let Search { win, predicted, .. } = search;
        let frame = Frame { grey, bg, gain, win };
        let m = self.silhouette(frame, thresh, predicted, ref_area, bg_level)?;
        if let Some(position) = self.assemble(frame, m.as_ref(), predicted)? {
            return Ok(Step {
                m,
                position: Some(position),
                quality: Quality::Occluded,
                pitch: None,
            });
        }
        let Some(m) = m else {
            return Ok(self.miss_or_predict(predicted));
        };
        let pitch = self.follow(&m)?;
        let covered = m.occluded_px > OCCLUDED_FRACTION * m.area_px || m.notch_px > NOTCH_FRACTION * m.area_px;
        let off_area = ref_area.is_some_and(|a| m.area_px < OFF_AREA.0 * a || m.area_px > OFF_AREA.1 * a);
        let quality = if m.touches_border {
            Quality::Partial
        } else if covered || off_area {
            Quality::Occluded
        } else {
            Quality::Ok
        };
        self.learn(&m, quality, !m.touches_border && !covered && off_area, gain);
        Ok(Step {
            position: Some(Position::measured(&m)),
            m: Some(m),
            quality,
            pitch: Some(pitch),
        })
    }

    /// The silhouette in the frame's window: the parts that make the glider, measured (again with
    /// the glider's own contrast at first sight, and again where it comes out cut); None where
    /// there are none.
    fn silhouette(
        &mut self,
        frame: Frame,
        thresh: f32,
        predicted: Option<Predicted>,
        ref_area: Option<f64>,
        bg_level: f64,
    ) -> Result<Option<Measurement>> {
        let Some((parts, labels)) = self.detect(frame, thresh, predicted, ref_area)? else {
            return Ok(None);
        };
        let mut m = self.measure(frame, &labels, &parts, thresh)?;
        if self.glider_grey.is_none() {
            m = self.first_sight(frame, m, bg_level)?;
        }
        if let Some(r) = self.resegment_if_cut(frame, &m, thresh, predicted, ref_area)? {
            m = r;
        }
        Ok(Some(m))
    }

    /// Where a dark feature of the scene (as dark as the glider, so that no threshold sees the
    /// glider there) hides a noticeable part of the glider at its prediction: the glider's template
    /// matched to what is left places it ([`template`]; the frame is `occluded`, its pitch not
    /// measured), and corrects the filter. None where the glider is in plain view, touches the
    /// border, or the match fails.
    fn assemble(
        &mut self,
        frame: Frame,
        m: Option<&Measurement>,
        predicted: Option<Predicted>,
    ) -> Result<Option<Position>> {
        let (Some(p), Some(t)) = (predicted, self.template.as_ref()) else {
            return Ok(None);
        };
        if m.is_some_and(|m| m.touches_border) || self.observable_at(frame, t, p).is_none_or(|o| o >= PLAIN_VIEW) {
            return Ok(None);
        }
        let Some(hit) = self.match_template(frame, t, p)? else {
            return Ok(None);
        };
        self.correct(hit.u, hit.v)?;
        self.last_touched_border = false;
        self.off_areas.clear();
        let (x, z) = self.map.at(hit.u, hit.v);
        Ok(Some(Position {
            u: hit.u,
            v: hit.v,
            x,
            z,
            sigma_m: None,
        }))
    }

    /// No silhouette: [`Self::miss`]'s quality, or `predicted` at the filter's prediction where
    /// the glider is expected in view and the prediction's standard deviation is below
    /// [`PREDICT_MAX_SIGMA_PX`].
    fn miss_or_predict(&mut self, predicted: Option<Predicted>) -> Step {
        let quality = self.miss(predicted);
        let position = match predicted {
            Some(p) if quality == Quality::Lost && self.tracking && p.sigma < PREDICT_MAX_SIGMA_PX => {
                let (x, z, area) = self.map.at_with_area(p.u, p.v);
                // The radial standard deviation over the square root of two, per axis.
                Some(Position {
                    u: p.u,
                    v: p.v,
                    x,
                    z,
                    sigma_m: Some(p.sigma / std::f64::consts::SQRT_2 * area.sqrt()),
                })
            }
            _ => None,
        };
        Step {
            m: None,
            quality: if position.is_some() {
                Quality::Predicted
            } else {
                quality
            },
            position,
            pitch: None,
        }
    }

    /// The next frame's [`Search`]: the window, the prediction, and what the step reads (the
    /// window, and where the template is matched, the region it is matched over).
    pub(super) fn search(&mut self) -> Result<Search> {
        let (win, predicted) = self.search_window()?;
        let reads = match (predicted, self.template.as_ref()) {
            (Some(p), Some(t)) => (win | t.search_region(p)) & Rect::new(0, 0, self.width, self.height),
            _ => win,
        };
        Ok(Search { win, predicted, reads })
    }

    /// Where to search: a window around the Kalman filter's prediction while tracking (and the
    /// prediction), else the whole frame.
    fn search_window(&mut self) -> Result<(Rect, Option<Predicted>)> {
        let full = Rect::new(0, 0, self.width, self.height);
        if !self.tracking {
            return Ok((full, None));
        }
        let p = self.kf.predict_def()?;
        let (pu, pv) = (mat_at(&p, 0, 0), mat_at(&p, 1, 0));
        let pc = self.kf.error_cov_pre();
        let sigma = (mat_at(&pc, 0, 0) + mat_at(&pc, 1, 1)).max(0.0).sqrt();
        let size = self.last_bbox.width.max(self.last_bbox.height) as f64;
        let reach = |side: i32| 0.5 * side as f64 + WINDOW_SIZE_FRACTION * size + WINDOW_SIGMAS * sigma + WINDOW_PAD_PX;
        let (mx, my) = (reach(self.last_bbox.width), reach(self.last_bbox.height));
        let r = Rect::new(
            (pu - mx).floor() as i32,
            (pv - my).floor() as i32,
            (2.0 * mx).ceil() as i32,
            (2.0 * my).ceil() as i32,
        );
        Ok((
            r & full,
            Some(Predicted {
                u: pu,
                v: pv,
                sigma,
                size,
            }),
        ))
    }

    /// The parts that make the glider in the frame's window, with the window's labels; None when
    /// there are none (or the window is empty).
    fn detect(
        &self,
        frame: Frame,
        thresh: f32,
        predicted: Option<Predicted>,
        ref_area: Option<f64>,
    ) -> Result<Option<(Vec<Candidate>, Mat)>> {
        if frame.win.width <= WINDOW_MIN_PX || frame.win.height <= WINDOW_MIN_PX {
            return Ok(None);
        }
        let (cands, labels) = self.candidates(frame, thresh, false)?;
        let parts = self.choose(cands, predicted, ref_area);
        Ok((!parts.is_empty()).then_some((parts, labels)))
    }

    /// A frame without the glider: lost where the prediction is inside the view (and the glider
    /// was not leaving it over the border), else out of view; the track ends after
    /// [`MAX_MISSES`] such frames, or at once when out of view.
    fn miss(&mut self, predicted: Option<Predicted>) -> Quality {
        let inside = |p: &Predicted| p.u >= 0.0 && p.v >= 0.0 && p.u < self.width as f64 && p.v < self.height as f64;
        let quality = match predicted {
            Some(p) if !self.last_touched_border && inside(&p) => Quality::Lost,
            _ => Quality::OutOfView,
        };
        if self.tracking {
            self.misses += 1;
            if self.misses > MAX_MISSES || quality == Quality::OutOfView {
                self.tracking = false;
            }
        }
        quality
    }

    /// First sight: measured again with the threshold that the glider's own contrast sets, which
    /// keeps the faint reflection in the surface out of the silhouette; the same object again is
    /// the candidate nearest the first measurement `m`.
    fn first_sight(&mut self, frame: Frame, m: Measurement, bg_level: f64) -> Result<Measurement> {
        self.glider_grey = Some(m.glider_grey / frame.gain as f64);
        let t2 = self.threshold(bg_level);
        let (cands, labels) = self.candidates(frame, t2, false)?;
        let gap = |c: &Candidate| (c.centroid.0 - m.u).hypot(c.centroid.1 - m.v);
        match cands.into_iter().min_by(|a, b| gap(a).total_cmp(&gap(b))) {
            Some(c) => self.measure(frame, &labels, &[c], t2),
            None => Ok(m),
        }
    }

    /// Smaller than the glider (cut by a dark feature of the background?): the frame segmented
    /// again with the contrast left there, that measurement where its area is nearer the glider's.
    fn resegment_if_cut(
        &self,
        frame: Frame,
        m: &Measurement,
        thresh: f32,
        predicted: Option<Predicted>,
        ref_area: Option<f64>,
    ) -> Result<Option<Measurement>> {
        let (Some(a), Some(_)) = (ref_area, self.glider_grey) else {
            return Ok(None);
        };
        if m.area_px >= a || m.touches_border {
            return Ok(None);
        }
        let (cands, labels) = self.candidates(frame, thresh, true)?;
        let parts = self.choose(cands, predicted, ref_area);
        if parts.is_empty() {
            return Ok(None);
        }
        let r = self.measure(frame, &labels, &parts, thresh)?;
        Ok(((r.area_px - a).abs() < (m.area_px - a).abs()).then_some(r))
    }

    /// The Kalman filter started at, or corrected by, the measurement `m`; the body pitch from its
    /// axis, the nose told by the filter's velocity.
    fn follow(&mut self, m: &Measurement) -> Result<f64> {
        self.last_touched_border = m.touches_border;
        if !self.tracking {
            self.start(m.u, m.v)?;
        } else {
            self.correct(m.u, m.v)?;
        }
        self.last_bbox = m.bbox;
        let st = self.kf.state_post();
        let (du, dv) = (mat_at(&st, 2, 0), mat_at(&st, 3, 0));
        let (xa, za) = self.map.at(m.u, m.v);
        let (xb, zb) = self.map.at(m.u + du, m.v + dv);
        Ok(self.pitch(m.axis_deg, (xb - xa, zb - za), du.hypot(dv) > MOVING_PX_PER_FRAME))
    }

    /// The Kalman filter corrected by a measured position (px).
    fn correct(&mut self, u: f64, v: f64) -> Result<()> {
        let z = Mat::from_slice(&[u, v])?.t()?.to_mat()?;
        self.kf.correct(&z)?;
        self.misses = 0;
        Ok(())
    }

    /// What the frame teaches: its area, grey and coverage (the template) where it is ok. A
    /// reference area learnt from a wrong silhouette (the pole that held the glider merged with it)
    /// would flag every later frame: a long, steady run of frames off it for their area alone
    /// (`off_area_only`) replaces it.
    fn learn(&mut self, m: &Measurement, quality: Quality, off_area_only: bool, gain: f32) {
        if off_area_only {
            self.off_areas.push(m.area_px);
            if self.off_areas.len() >= STALE_AREA_FRAMES {
                let mut v = self.off_areas.clone();
                let mid = crate::stats::upper_median(&mut v, |x, y| x.total_cmp(y)).unwrap_or(m.area_px);
                if self.off_areas.iter().all(|a| (a / mid - 1.0).abs() < STALE_AREA_SPREAD) {
                    self.areas = std::mem::take(&mut self.off_areas);
                } else {
                    self.off_areas.remove(0);
                }
            }
        } else {
            self.off_areas.clear();
        }
        if quality == Quality::Ok {
            if let Some(t) = Template::new(m.coverage.clone(), m.contrast.clone(), m.work, (m.u, m.v)) {
                self.template = Some(t);
            }
            self.areas.push(m.area_px);
            if self.areas.len() > REF_AREA_FRAMES {
                self.areas.remove(0);
            }
            // Kept at the background's exposure, so that it follows the camera's gain.
            let g_now = m.glider_grey / gain as f64;
            self.glider_grey = Some(match self.glider_grey {
                Some(g) => (1.0 - GREY_FOLLOW) * g + GREY_FOLLOW * g_now,
                None => g_now,
            });
        }
    }
}
