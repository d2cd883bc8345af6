//! What a campaign's configuration means for each stage: the calibration inputs, the tracking and
//! steady-segment options campaign.toml sets. ([`Campaign`] itself is only configuration.)

use crate::calib::{self, load_board, BoardSpec, CalibOptions, Calibration};
use crate::campaign::Campaign;
use crate::error::Result;
use crate::segment::SegmentOptions;
use crate::track::TrackOptions;

/// The campaign's board.
pub fn board(c: &Campaign) -> Result<BoardSpec> {
    load_board(&c.board_path())
}

/// Calibrates the camera and the glide plane from the campaign's calibration inputs.
pub fn calibrate(c: &Campaign, opts: &CalibOptions) -> Result<Calibration> {
    let board = board(c)?;
    let plane = c.plane_image();
    let inputs = calib::collect_inputs(&[c.calibration_images()], Some(&plane))?;
    let opts = CalibOptions {
        rational: opts.rational || c.file.calibration.rational,
        ..*opts
    };
    calib::calibrate(&board, &inputs, Some(&plane), &opts)
}

/// The steady-segment options campaign.toml's `[tank]` sets.
pub fn segment_options(c: &Campaign) -> SegmentOptions {
    let mut o = SegmentOptions::default();
    if let Some(k) = c.file.tank {
        o.tank = Some((k.length_m, k.depth_m));
        o.wall_margin_m = k.wall_margin_m;
    }
    o
}

/// The tracking options campaign.toml sets, for the campaign's glider `glider` (its length).
pub fn track_options(c: &Campaign, glider: &crate::model::GliderFile) -> TrackOptions {
    let mut o = TrackOptions {
        fps: c.file.fps,
        pitch_offset_deg: c.file.track.pitch_offset_deg,
        polarity: c.file.track.polarity,
        glider_length_m: Some(glider.body.length_m),
        ..Default::default()
    };
    if let Some(a) = c.file.track.min_area_px {
        o.min_area_px = a;
    }
    o
}
