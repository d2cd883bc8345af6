//! Which way the object differs from the scene: darker ([`Polarity::Dark`], a glider against a
//! lit tank wall) or lighter ([`Polarity::Light`], a white glider against a dark wall). Chosen
//! from the data ([`polarity_of`]) unless the campaign or the command line says. The tracker
//! itself looks for dark objects; a light one is tracked on the inverted frames ([`invert`]).

use opencv::core::{self as cvcore, Mat};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Whether the glider is darker or lighter than the scene behind it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Polarity {
    /// From the first frame that shows an object: the polarity of its largest candidate wholly
    /// inside the view.
    #[default]
    Auto,
    /// Darker than the scene behind it.
    Dark,
    /// Lighter than the scene behind it.
    Light,
}

/// Difference from the background (grey levels) that counts when choosing the polarity.
const CONTRAST: f64 = 30.0;

/// The area of the largest connected component of `mask` that does not touch the image border.
fn largest_whole(mask: &Mat) -> Result<f64> {
    let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(mask, &mut labels, &mut stats, &mut cents, 8, cvcore::CV_32S)?;
    let (w, h) = (mask.cols(), mask.rows());
    let mut best = 0.0f64;
    for k in 1..n {
        let s = |c| stats.at_2d::<i32>(k, c).copied().unwrap_or(0);
        let (x, y, bw, bh) = (
            s(imgproc::CC_STAT_LEFT),
            s(imgproc::CC_STAT_TOP),
            s(imgproc::CC_STAT_WIDTH),
            s(imgproc::CC_STAT_HEIGHT),
        );
        if x > 0 && y > 0 && x + bw < w && y + bh < h {
            best = best.max(s(imgproc::CC_STAT_AREA) as f64);
        }
    }
    Ok(best)
}

/// How much larger than the smallest glider silhouette a light object must be to make the
/// polarity light: bubbles are light too, and smaller than a glider.
const LIGHT_AREA_FACTOR: f64 = 4.0;

/// The polarity that frame `grey` shows against background `bg`, from its largest objects wholly
/// inside the view on either side (darker or lighter by more than 30 grey levels): light where the
/// light one is the larger and at least four times `min_area` (a bubble is not a glider), dark where
/// a dark one has at least `min_area` pixels; None when the frame shows neither yet.
pub fn polarity_of(grey: &Mat, bg: &Mat, min_area: f64) -> Result<Option<Polarity>> {
    let mut area = [0.0; 2];
    for (k, (a, b)) in [(bg, grey), (grey, bg)].into_iter().enumerate() {
        let (mut diff, mut mask) = (Mat::default(), Mat::default());
        cvcore::subtract_def(a, b, &mut diff)?;
        imgproc::threshold(&diff, &mut mask, CONTRAST, 255.0, imgproc::THRESH_BINARY)?;
        area[k] = largest_whole(&mask)?;
    }
    Ok(if area[1] > area[0] && area[1] >= LIGHT_AREA_FACTOR * min_area {
        Some(Polarity::Light)
    } else if area[0] >= min_area {
        Some(Polarity::Dark)
    } else {
        None
    })
}

/// `dst` = 255 - `src`, into a buffer kept between frames.
pub fn invert(src: &[u8], dst: &mut Vec<u8>) {
    dst.clear();
    dst.extend(src.iter().map(|v| 255 - v));
}
