//! Finding the board's intersections in an image, to sub-pixel accuracy.
//!
//! - Chessboards: OpenCV's `findChessboardCorners` and `cornerSubPix` (with the settings of OpenCV's
//!   own calibration test), or the sector-based `findChessboardCornersSB`.
//! - Line grids (dark lines on a light board, which OpenCV has no detector for): `line_grid`.
//!
//! Principal types: a [`Detection`] (pixels and board indices of the intersections found) from
//! [`detect`], with the chessboard detector chosen by [`ChessMethod`].

use opencv::core::{self as cvcore, Mat, Point2f, Size, TermCriteria, Vector};
use opencv::imgproc;
use opencv::prelude::*;

use super::board::{BoardKind, BoardSpec};
use super::line_grid::detect_line_grid;
use crate::error::{Error, Result};

/// The intersections found in one image: pixels and the matching grid indices (column, row), where
/// (0, 0) is the board's top-left intersection.
#[derive(Debug, Clone)]
pub struct Detection {
    /// The detected points (px).
    pub pixels: Vec<Point2f>,
    /// Each point's grid indices (column, row), absolute where `complete`.
    pub ids: Vec<(i32, i32)>,
    /// Whether the indices are absolute: always for a chessboard (found whole) and a ChArUco board
    /// (its markers name its corners); for a line grid, when the intersections found span the
    /// whole board (some may still be missing inside).
    pub complete: bool,
}

impl Detection {
    /// Board coordinates (m) of the detected intersections.
    pub(crate) fn object_points(&self, board: &BoardSpec) -> Vec<(f64, f64)> {
        self.ids
            .iter()
            .map(|&(i, j)| (i as f64 * board.cell_m, j as f64 * board.cell_m))
            .collect()
    }
}

/// Chessboard detector choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChessMethod {
    /// findChessboardCorners (adaptive threshold, normalise) + cornerSubPix (5 x 5, 30 iterations, 0.1).
    Classic,
    /// findChessboardCornersSB with CALIB_CB_ACCURACY.
    Sectors,
}

/// Detects `board` in a grey 8-bit image.
pub fn detect(gray: &Mat, board: &BoardSpec, method: ChessMethod) -> Result<Detection> {
    match board.kind {
        BoardKind::Chessboard => detect_chessboard(gray, board, method),
        BoardKind::LineGrid => detect_line_grid(gray, board),
        BoardKind::Charuco => detect_charuco(gray, board),
    }
}

/// OpenCV's predefined ArUco dictionary of a ChArUco board file.
fn aruco_dictionary(board: &BoardSpec) -> Result<cvcore::Ptr<opencv::aruco::Dictionary>> {
    opencv::aruco::get_predefined_dictionary_i32(board.aruco_dictionary().opencv_code()).map_err(Error::from)
}

/// OpenCV's ChArUco board for a board file.
pub(crate) fn charuco_board(board: &BoardSpec) -> Result<cvcore::Ptr<opencv::aruco::CharucoBoard>> {
    opencv::aruco::CharucoBoard::create(
        board.cols as i32,
        board.rows as i32,
        board.cell_m as f32,
        board.marker_m as f32,
        &aruco_dictionary(board)?,
    )
    .map_err(Error::from)
}

/// Grid indices (column, row from the top-left inner corner, as the board is drawn by
/// `CharucoBoard::draw`) of every ChArUco corner id. OpenCV 4.6 keeps the board's y axis upwards
/// in the drawn image (later versions downwards): which one is read from the first marker's corners,
/// listed clockwise from its top-left one in the drawn image.
fn charuco_indices(cb: &cvcore::Ptr<opencv::aruco::CharucoBoard>, board: &BoardSpec) -> Vec<(i32, i32)> {
    use opencv::aruco::{BoardTraitConst, CharucoBoardTraitConst};
    let marker = cb.obj_points().get(0).map(|m| m.to_vec()).unwrap_or_default();
    let y_up = marker.len() == 4 && marker[3].y < marker[0].y;
    let sq = board.cell_m as f32;
    cb.chessboard_corners()
        .iter()
        .map(|c| {
            let i = (c.x / sq).round() as i32 - 1;
            let j = if y_up {
                board.rows as i32 - 1 - (c.y / sq).round() as i32
            } else {
                (c.y / sq).round() as i32 - 1
            };
            (i, j)
        })
        .collect()
}

fn detect_charuco(gray: &Mat, board: &BoardSpec) -> Result<Detection> {
    let cb = charuco_board(board)?;
    let dict = aruco_dictionary(board)?;
    let mut marker_corners = Vector::<Vector<Point2f>>::new();
    let mut marker_ids = Vector::<i32>::new();
    let mut rejected = Vector::<Vector<Point2f>>::new();
    let params = opencv::aruco::DetectorParameters::create()?;
    opencv::aruco::detect_markers(
        gray,
        &dict,
        &mut marker_corners,
        &mut marker_ids,
        &params,
        &mut rejected,
    )?;
    if marker_ids.len() < 2 {
        return Err(Error::input(format!(
            "{} ArUco markers of the board found, at least 2 are needed",
            marker_ids.len()
        )));
    }
    let mut corners = Vector::<Point2f>::new();
    let mut ids = Vector::<i32>::new();
    opencv::aruco::interpolate_corners_charuco(
        &marker_corners,
        &marker_ids,
        gray,
        &cb,
        &mut corners,
        &mut ids,
        &cvcore::no_array(),
        &cvcore::no_array(),
        2,
    )?;
    if corners.len() < 6 {
        return Err(Error::input(format!(
            "only {} ChArUco corners found ({} markers)",
            corners.len(),
            marker_ids.len()
        )));
    }
    if opencv::aruco::test_charuco_corners_collinear(&cb, &ids)? {
        return Err(Error::input(format!(
            "the {} ChArUco corners found lie on one line",
            corners.len()
        )));
    }
    // interpolateCornersCharuco leaves the corners half a pixel off on these images; a cornerSubPix
    // over a window short of the markers' edges (a margin of (square - marker) / 2 inside each
    // white square) takes them onto the saddle points.
    let mut side = Vec::new();
    for (a, b) in ids.iter().zip(corners.iter()) {
        for (c, d) in ids.iter().zip(corners.iter()) {
            if c == a + 1 && (a + 1) % (board.cols as i32 - 1) != 0 {
                side.push((d.x - b.x).hypot(d.y - b.y));
            }
        }
    }
    side.sort_by(f32::total_cmp);
    let square_px = side.get(side.len() / 2).copied().unwrap_or(12.0);
    let gap = 0.5 * (1.0 - board.marker_m / board.cell_m) as f32;
    let win = ((0.8 * gap * square_px).floor() as i32).clamp(2, 15);
    let crit = TermCriteria::new(cvcore::TermCriteria_EPS + cvcore::TermCriteria_COUNT, 50, 0.001)?;
    imgproc::corner_sub_pix(gray, &mut corners, Size::new(win, win), Size::new(-1, -1), crit)?;
    let index = charuco_indices(&cb, board);
    let mut found: Vec<((i32, i32), Point2f)> = ids
        .iter()
        .zip(corners.iter())
        .map(|(id, p)| (index[id as usize], p))
        .collect();
    found.sort_by_key(|(l, _)| (l.1, l.0));
    Ok(Detection {
        pixels: found.iter().map(|f| f.1).collect(),
        ids: found.iter().map(|f| f.0).collect(),
        complete: true,
    })
}

fn detect_chessboard(gray: &Mat, board: &BoardSpec, method: ChessMethod) -> Result<Detection> {
    let (nx, nz) = board.corner_grid();
    let size = Size::new(nx as i32, nz as i32);
    let mut corners = Vector::<Point2f>::new();
    let found = match method {
        ChessMethod::Classic => {
            let f = opencv::calib3d::find_chessboard_corners(
                gray,
                size,
                &mut corners,
                opencv::calib3d::CALIB_CB_ADAPTIVE_THRESH | opencv::calib3d::CALIB_CB_NORMALIZE_IMAGE,
            )?;
            if f {
                let crit = TermCriteria::new(cvcore::TermCriteria_EPS + cvcore::TermCriteria_COUNT, 30, 0.1)?;
                imgproc::corner_sub_pix(gray, &mut corners, Size::new(5, 5), Size::new(-1, -1), crit)?;
            }
            f
        }
        ChessMethod::Sectors => opencv::calib3d::find_chessboard_corners_sb(
            gray,
            size,
            &mut corners,
            opencv::calib3d::CALIB_CB_ACCURACY | opencv::calib3d::CALIB_CB_NORMALIZE_IMAGE,
        )?,
    };
    if !found {
        return Err(Error::input(format!("no {} x {} chessboard corners found", nx, nz)));
    }
    let mut pixels: Vec<Point2f> = corners.to_vec();
    // OpenCV lists the corners row by row from any corner of the board, possibly as if the board
    // were seen from behind. Put them in the board's own order: not mirrored (the grid keeps its
    // handedness in the image), and with +i along the image's +x.
    let (nxu, nzu) = (nx as usize, nz as usize);
    let axes = |p: &[Point2f]| {
        let di = (p[nxu - 1].x - p[0].x, p[nxu - 1].y - p[0].y);
        let dj = (p[(nzu - 1) * nxu].x - p[0].x, p[(nzu - 1) * nxu].y - p[0].y);
        (di, dj)
    };
    let (di, dj) = axes(&pixels);
    if di.0 * dj.1 - di.1 * dj.0 < 0.0 {
        for row in pixels.chunks_mut(nxu) {
            row.reverse();
        }
    }
    if axes(&pixels).0 .0 < 0.0 {
        pixels.reverse();
    }
    let ids = (0..nz as i32)
        .flat_map(|j| (0..nx as i32).map(move |i| (i, j)))
        .collect();
    Ok(Detection {
        pixels,
        ids,
        complete: true,
    })
}
