//! Out-of-plane drift. A glider that leaves the calibrated plane towards the camera by y looks
//! larger, and the positions the tracker measures on the plane are magnified about the foot of the
//! camera by D / (D - y) (D the camera's distance from the plane): at 2.6 m, 5 cm of drift makes
//! every speed 2 % fast. [`estimate`] fits the heading out of the plane to the silhouette's area on
//! the plane, which grows as (D / (D - y))^2, with the glider in the calibrated plane where it is
//! released (where a lab sets its board); [`correct`] puts each position back, p' = foot + (p -
//! foot)(D - y) / D, and records y in the row's `offset_m`.
//!
//! The area, not the length, for the drift along the path: it is the sum of a thousand pixels'
//! coverage, unmoved by motion blur (blur spreads coverage, it does not add any), where the
//! silhouette's length depends on how its blurred, tapering ends are cut. But the area says
//! nothing of where the glider was at release, and the length does: with the glider file's length
//! L, [`release_offset`] takes the apparent length the glider would have at release in every frame
//! (its length times the area's magnification back to release), L D / (D - y0). A frame's length
//! is cut to the pixel at either end, and the median over hundreds of frames is not: but the
//! ends' shape biases it, so a release nearer the plane than [`RELEASE_TOLERANCE`] of D is not
//! told from one in it; beyond, y0 is added to the drift.
//!
//! Principal types: [`Drift`], what one track's estimate says.

use serde::{Deserialize, Serialize};

use crate::artifact::{Quality, TrackRow};
use crate::camera::PlaneCamera;
use crate::stats::median;

/// Frames nearer the surface than this (m) are not used: the surface's reflection and glitter
/// change the silhouette within about a glider's length of it.
pub const NEAR_SURFACE_M: f64 = 0.4;
/// Fewest fully seen frames, and the least travel along the tank between them (m), for an estimate.
const MIN_FRAMES: usize = 30;
const MIN_TRAVEL_M: f64 = 0.5;
/// Drift beyond this fraction of the camera's distance somewhere in the track changes speeds by
/// more than the 1 % the analysis promises: the trial is flagged and its positions corrected.
/// Within it they are left alone, so that a glider in the plane is: the estimate on gliders that
/// stay in it was at most 0.10 % on the demo's 30 trials (the calibration's own residual scale
/// error across the image), 0.05 % on the tests' tiny campaign, 0.31 % with people passing beyond
/// the window (they darken the wall behind the glider), 0.64 % for a light glider on a dark wall
/// under exposure drift, turbidity and passers-by together.
pub const TOLERANCE: f64 = 0.01;

/// The release's distance from the plane, from the glider's apparent length, is taken into the
/// drift beyond this fraction of the camera's distance. Nearer, it is reported only: on synth's
/// glider (60 to 100 pixels long) in the plane the length reads 0.36 to 0.50 % long (as if
/// released that fraction of D nearer), and a real glider's nose and tail are shaped otherwise.
pub const RELEASE_TOLERANCE: f64 = 0.02;

/// The value of largest magnitude, with its sign (None for none): the drift a track reaches.
pub fn largest(values: impl Iterator<Item = f64>) -> Option<f64> {
    values.fold(None, |m, y| {
        Some(m.map_or(y, |m: f64| if y.abs() > m.abs() { y } else { m }))
    })
}

/// What one track's drift estimate says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Drift {
    /// The camera's distance from the calibrated plane (m).
    pub camera_distance_m: f64,
    /// The silhouette's area on the plane at release, in the calibrated plane (m^2).
    pub reference_area_m2: f64,
    /// The largest estimated distance from the plane, towards the camera positive (m).
    pub max_offset_m: f64,
    /// The estimate at the last frame that has one (m).
    pub last_offset_m: f64,
    /// Whether the positions were corrected for it (the drift exceeds [`TOLERANCE`]).
    pub corrected: bool,
    /// The release's distance from the plane from the glider's apparent length (m, towards the
    /// camera; None without the glider's length or enough fully seen frames), and
    /// whether it is in the drift above (beyond [`RELEASE_TOLERANCE`]).
    #[serde(default)]
    pub release_offset_m: Option<f64>,
    /// Whether the release's distance from the plane was taken into the correction.
    #[serde(default)]
    pub release_offset_applied: bool,
}

impl Drift {
    /// Whether the glider left the plane by more than [`TOLERANCE`] of the camera's distance.
    pub fn beyond_tolerance(&self) -> bool {
        self.max_offset_m.abs() > TOLERANCE * self.camera_distance_m
    }
    /// A one-line account for the trial's status.
    pub fn describe(&self) -> String {
        let release = match self.release_offset_m {
            Some(y0) => format!(
                "released {:+.1} cm from it by its apparent length ({})",
                100.0 * y0,
                if self.release_offset_applied {
                    "taken in"
                } else {
                    "too near to tell from the plane, taken as in it"
                }
            ),
            None => "released in it (no glider length to tell otherwise)".to_string(),
        };
        format!(
            "the glider was up to {:+.1} cm off the calibrated plane (towards the camera positive; {:+.2} % of the \
             camera's distance, {} the {:.0} % tolerance): {release}, drifting along its path by its apparent \
             size; {}",
            100.0 * self.max_offset_m,
            100.0 * self.max_offset_m / self.camera_distance_m,
            if self.beyond_tolerance() { "beyond" } else { "within" },
            100.0 * TOLERANCE,
            if self.corrected {
                "its positions are corrected for it"
            } else {
                "too little to correct for"
            }
        )
    }
}

/// The frames both estimates use: fully seen (`ok`) and deeper than [`NEAR_SURFACE_M`].
fn seen_whole_and_deep(r: &TrackRow) -> bool {
    r.quality == Quality::Ok && r.z_m.is_some_and(|z| z >= NEAR_SURFACE_M)
}

/// The heading out of the plane that best explains the areas of the fully seen frames deeper
/// than [`NEAR_SURFACE_M`], and the drift it gives every frame (m towards the camera); None where
/// the track has fewer than `MIN_FRAMES` such frames or they do not span `MIN_TRAVEL_M`.
///
/// A path heading out of the plane by k metres per metre along the tank is at y = k (x - x0)
/// from the release point x0, and the camera sees an area A0 (D / (D - y))^2, so that 1/sqrt(A)
/// is exactly linear in x: 1/sqrt(A) = (1 - k (x - x0) / D) / sqrt(A0). The least-squares line
/// (refitted once without the frames beyond 4 robust standard deviations: a bubble's edge, a
/// partly hidden outline) gives k and A0. The glider is released in the calibrated plane, unless
/// `glider_length_m` is given and [`release_offset`] finds it beyond [`RELEASE_TOLERANCE`] from
/// it: then y = y0 + k (x - x0), and the fit's slope is k / (D - y0).
pub fn estimate(
    rows: &[TrackRow],
    cam: &PlaneCamera,
    glider_length_m: Option<f64>,
) -> Option<(Vec<Option<f64>>, Drift)> {
    let (_, _, d) = cam.pose.eye();
    let x0 = rows.iter().find(|r| r.quality == Quality::Ok).and_then(|r| r.x_m)?;
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| seen_whole_and_deep(r))
        .filter_map(|r| Some(((r.x_m? - x0) / d, 1.0 / r.area_m2.filter(|a| *a > 0.0)?.sqrt())))
        .collect();
    let span = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max)
        - pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    if pts.len() < MIN_FRAMES || !(span * d >= MIN_TRAVEL_M) {
        return None;
    }
    let (mut a, mut b) = line(&pts)?;
    let resid: Vec<f64> = pts.iter().map(|&(u, w)| (w - a - b * u).abs()).collect();
    let mad = median(&resid) * 1.4826;
    let kept: Vec<(f64, f64)> = pts
        .iter()
        .zip(&resid)
        .filter(|(_, r)| **r <= 4.0 * mad)
        .map(|(p, _)| *p)
        .collect();
    if kept.len() >= MIN_FRAMES {
        (a, b) = line(&kept)?;
    }
    let a0 = 1.0 / (a * a);
    let y0_seen = glider_length_m.and_then(|l| release_offset(rows, d, l, a0));
    let y0 = y0_seen.filter(|y| y.abs() > RELEASE_TOLERANCE * d).unwrap_or(0.0);
    let k = -b / a * (d - y0) / d;
    let per: Vec<Option<f64>> = rows.iter().map(|r| r.x_m.map(|x| y0 + k * (x - x0))).collect();
    let max = largest(per.iter().flatten().copied()).unwrap_or(0.0);
    let last = per.iter().rev().flatten().next().copied().unwrap_or(0.0);
    let drift = Drift {
        camera_distance_m: d,
        reference_area_m2: a0,
        max_offset_m: max,
        last_offset_m: last,
        corrected: max.abs() > TOLERANCE * d,
        release_offset_m: y0_seen,
        release_offset_applied: y0 != 0.0,
    };
    Some((per, drift))
}

/// How far from the calibrated plane the glider was released (m towards the camera), from its
/// apparent length: over the fully seen frames deeper than [`NEAR_SURFACE_M`], the median of the
/// length on the plane brought back to the release's magnification (times sqrt(`area_at_release`
/// / area)), which is `length_m` D / (D - y0). None for fewer than `MIN_FRAMES` such frames.
pub fn release_offset(rows: &[TrackRow], d: f64, length_m: f64, area_at_release: f64) -> Option<f64> {
    let seen: Vec<f64> = rows
        .iter()
        .filter(|r| seen_whole_and_deep(r))
        .filter_map(|r| Some(r.length_m? * (area_at_release / r.area_m2.filter(|a| *a > 0.0)?).sqrt()))
        .collect();
    (seen.len() >= MIN_FRAMES).then(|| d * (1.0 - length_m / median(&seen)))
}

/// Least-squares line w = a + b u through `pts` (u, w); None when all u are the same.
fn line(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    let (mu, mw) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let suu: f64 = pts.iter().map(|p| (p.0 - mu).powi(2)).sum();
    let suw: f64 = pts.iter().map(|p| (p.0 - mu) * (p.1 - mw)).sum();
    (suu > 0.0).then(|| {
        let b = suw / suu;
        (mw - b * mu, b)
    })
}

/// Records in each row the offset `per[i]` (metres nearer the camera than the calibrated plane;
/// rows without an estimate take the nearest one's) and, with `move_positions`, moves every
/// measured position back into the glider's own plane.
pub fn correct(rows: &mut [TrackRow], cam: &PlaneCamera, per: &[Option<f64>], move_positions: bool) {
    let (fx, fz, d) = cam.pose.eye();
    let known: Vec<(usize, f64)> = per.iter().enumerate().filter_map(|(i, y)| Some((i, (*y)?))).collect();
    if known.is_empty() {
        return;
    }
    let mut k = 0;
    for (i, r) in rows.iter_mut().enumerate() {
        while k + 1 < known.len() && (known[k + 1].0 as i64 - i as i64).abs() <= (known[k].0 as i64 - i as i64).abs() {
            k += 1;
        }
        let y = known[k].1;
        let s = (d - y) / d;
        if let (true, Some(x), Some(z)) = (move_positions, r.x_m, r.z_m) {
            r.x_m = Some(fx + (x - fx) * s);
            r.z_m = Some(fz + (z - fz) * s);
            r.sigma_m = r.sigma_m.map(|v| v * s);
        }
        r.offset_m = Some(y);
    }
}

/// [`estimate`] then [`correct`]: the track in the glider's own plane where it drifts beyond
/// [`TOLERANCE`], and what was found.
pub(crate) fn correct_track(rows: &mut [TrackRow], cam: &PlaneCamera, glider_length_m: Option<f64>) -> Option<Drift> {
    let (per, drift) = estimate(rows, cam, glider_length_m)?;
    correct(rows, cam, &per, drift.corrected);
    Some(drift)
}
