//! Calibration boards: a board TOML (calib/*.toml) has the keys of the synth spec's `[board]`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The calibration board; the same keys form a board file (calib/board.toml).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    pub kind: BoardKind,
    /// Cells across (a chessboard of 10 x 7 squares has 9 x 6 inner corners).
    pub cols: u32,
    /// Cells down.
    pub rows: u32,
    pub cell_m: f64,
    /// Width of the dark lines of a line grid.
    #[serde(default)]
    pub line_width_m: f64,
    /// Tank position of the top-left intersection when the board stands in the glide plane.
    #[serde(default)]
    pub origin_x_m: f64,
    #[serde(default)]
    pub origin_z_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoardKind {
    LineGrid,
    Chessboard,
}

impl BoardSpec {
    /// Intersections (line grid) or inner corners (chessboard), along and across.
    pub fn corner_grid(&self) -> (u32, u32) {
        match self.kind {
            BoardKind::LineGrid => (self.cols + 1, self.rows + 1),
            BoardKind::Chessboard => (self.cols - 1, self.rows - 1),
        }
    }
    /// Board coordinates (m, from the top-left intersection) of every intersection, row by row.
    pub fn corner_points(&self) -> Vec<(f64, f64)> {
        let (nx, nz) = self.corner_grid();
        (0..nz).flat_map(|j| (0..nx).map(move |i| (i as f64 * self.cell_m, j as f64 * self.cell_m))).collect()
    }
    pub fn validate(&self) -> std::result::Result<(), String> {
        let min = match self.kind {
            BoardKind::LineGrid => 2,
            BoardKind::Chessboard => 3,
        };
        if self.cols < min || self.rows < min {
            return Err(format!("board.cols and board.rows must be at least {min}"));
        }
        if !(self.cell_m > 0.0) {
            return Err("board.cell_m must be positive".into());
        }
        if self.kind == BoardKind::LineGrid && !(self.line_width_m > 0.0 && self.line_width_m < 0.5 * self.cell_m) {
            return Err("board.line_width_m must be positive and below half of board.cell_m".into());
        }
        Ok(())
    }
}


/// Reads and checks a board file.
pub fn load_board(path: &Path) -> Result<BoardSpec> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, format!("cannot read the board file: {e}")))?;
    let b: BoardSpec = toml::from_str(&text).map_err(|e| Error::file(path, e.to_string().trim_end().to_string()))?;
    b.validate().map_err(|e| Error::file(path, e))?;
    Ok(b)
}
