//! Calibration boards: a board TOML (calib/*.toml) has the keys of the synth spec's `[board]`.
//! Principal types: [`BoardSpec`] (read by [`load_board`]), its [`BoardKind`] and, for ChArUco
//! boards, its [`ArucoDictionary`].

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The calibration board; the same keys form a board file (calib/board.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    /// The kind of board.
    pub kind: BoardKind,
    /// Cells across (a chessboard of 10 x 7 squares has 9 x 6 inner corners).
    pub cols: u32,
    /// Cells down.
    pub rows: u32,
    /// Side of a cell (m).
    pub cell_m: f64,
    /// Width of the dark lines of a line grid.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub line_width_m: f64,
    /// Side of the ArUco markers in the white squares of a ChArUco board.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub marker_m: f64,
    /// ArUco dictionary of a ChArUco board (OpenCV's predefined ones: 4x4_50 ... 7x7_1000; the
    /// default is 6x6_250).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dictionary: Option<ArucoDictionary>,
    /// Tank position of the top-left intersection when the board stands in the glide plane.
    #[serde(default)]
    pub origin_x_m: f64,
    /// Tank depth of the top-left intersection when the board stands in the glide plane (m).
    #[serde(default)]
    pub origin_z_m: f64,
}

/// The kinds of calibration board.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoardKind {
    /// A plain grid of dark lines on a light board (the paper's kind), detected by glidelab.
    LineGrid,
    /// A chessboard, detected by OpenCV.
    Chessboard,
    /// A chessboard with ArUco markers in its white squares: every corner is identified, so a board
    /// only partly in view still gives corners with their absolute indices.
    Charuco,
}

/// OpenCV's predefined ArUco dictionaries (bits x bits, number of markers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ArucoDictionary {
    /// OpenCV's 4x4_50 dictionary.
    #[serde(rename = "4x4_50")]
    D4x4_50,
    /// OpenCV's 4x4_100 dictionary.
    #[serde(rename = "4x4_100")]
    D4x4_100,
    /// OpenCV's 4x4_250 dictionary.
    #[serde(rename = "4x4_250")]
    D4x4_250,
    /// OpenCV's 4x4_1000 dictionary.
    #[serde(rename = "4x4_1000")]
    D4x4_1000,
    /// OpenCV's 5x5_50 dictionary.
    #[serde(rename = "5x5_50")]
    D5x5_50,
    /// OpenCV's 5x5_100 dictionary.
    #[serde(rename = "5x5_100")]
    D5x5_100,
    /// OpenCV's 5x5_250 dictionary.
    #[serde(rename = "5x5_250")]
    D5x5_250,
    /// OpenCV's 5x5_1000 dictionary.
    #[serde(rename = "5x5_1000")]
    D5x5_1000,
    /// OpenCV's 6x6_50 dictionary.
    #[serde(rename = "6x6_50")]
    D6x6_50,
    /// OpenCV's 6x6_100 dictionary.
    #[serde(rename = "6x6_100")]
    D6x6_100,
    /// OpenCV's 6x6_250 dictionary (the default).
    #[default]
    #[serde(rename = "6x6_250")]
    D6x6_250,
    /// OpenCV's 6x6_1000 dictionary.
    #[serde(rename = "6x6_1000")]
    D6x6_1000,
    /// OpenCV's 7x7_50 dictionary.
    #[serde(rename = "7x7_50")]
    D7x7_50,
    /// OpenCV's 7x7_100 dictionary.
    #[serde(rename = "7x7_100")]
    D7x7_100,
    /// OpenCV's 7x7_250 dictionary.
    #[serde(rename = "7x7_250")]
    D7x7_250,
    /// OpenCV's 7x7_1000 dictionary.
    #[serde(rename = "7x7_1000")]
    D7x7_1000,
}

impl ArucoDictionary {
    /// OpenCV's PREDEFINED_DICTIONARY_NAME value (DICT_4X4_50 = 0 ... DICT_7X7_1000 = 15).
    pub(crate) fn opencv_code(self) -> i32 {
        self as i32
    }
    /// How many markers the dictionary holds.
    pub fn size(self) -> u32 {
        [50, 100, 250, 1000][self as usize % 4]
    }
}

impl BoardSpec {
    /// Intersections (line grid) or inner corners (chessboard), along and across.
    pub fn corner_grid(&self) -> (u32, u32) {
        match self.kind {
            BoardKind::LineGrid => (self.cols + 1, self.rows + 1),
            BoardKind::Chessboard | BoardKind::Charuco => (self.cols - 1, self.rows - 1),
        }
    }
    /// Board coordinates (m, from the top-left intersection) of every intersection, row by row.
    pub fn corner_points(&self) -> Vec<(f64, f64)> {
        let (nx, nz) = self.corner_grid();
        (0..nz)
            .flat_map(|j| (0..nx).map(move |i| (i as f64 * self.cell_m, j as f64 * self.cell_m)))
            .collect()
    }
    pub(crate) fn aruco_dictionary(&self) -> ArucoDictionary {
        self.dictionary.unwrap_or_default()
    }
    pub(crate) fn validate(&self) -> Result<()> {
        let min = match self.kind {
            BoardKind::LineGrid => 2,
            BoardKind::Chessboard | BoardKind::Charuco => 3,
        };
        if self.cols < min || self.rows < min {
            return Err(Error::input(format!(
                "board.cols and board.rows must be at least {min}"
            )));
        }
        if !(self.cell_m > 0.0) {
            return Err(Error::input("board.cell_m must be positive"));
        }
        if self.kind == BoardKind::LineGrid && !(self.line_width_m > 0.0 && self.line_width_m < 0.5 * self.cell_m) {
            return Err(Error::input(
                "board.line_width_m must be positive and below half of board.cell_m",
            ));
        }
        if self.kind == BoardKind::Charuco {
            if !(self.marker_m > 0.0 && self.marker_m < self.cell_m) {
                return Err(Error::input(
                    "board.marker_m (the ArUco markers' side) must be positive and below board.cell_m",
                ));
            }
            let markers = self.cols * self.rows / 2;
            if markers > self.aruco_dictionary().size() {
                return Err(Error::input(format!(
                    "board.dictionary holds {} markers, but a {} x {} ChArUco board needs {markers}",
                    self.aruco_dictionary().size(),
                    self.cols,
                    self.rows
                )));
            }
        }
        Ok(())
    }
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Reads and checks a board file.
pub fn load_board(path: &Path) -> Result<BoardSpec> {
    let text = crate::files::read_text(path)?;
    let b: BoardSpec = toml::from_str(&text).map_err(|e| Error::toml(path, e))?;
    b.validate().map_err(|e| e.in_file(path))?;
    Ok(b)
}
