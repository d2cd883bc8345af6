//! gliderflight's data layout: a NumPy .npy file of float64, shape (5 or 6, N), rows time (s),
//! pressure (bar), pitch (rad), pumped volume (cm^3), in-situ density (kg/m^3) and, in a sixth
//! row, a speed through the water measured by an ADCP (m/s; NaN where there is none). One file is
//! one [`Record`], cut into dives at its top turning points.

use std::path::Path;

use npyz::{NpyFile, Order};

use crate::error::{Error, Result};
use crate::flight::log::{DiveCut, Record, Sample};
use crate::units::{factor, Dim};

/// The rows of the layout, in order.
pub const ROWS: [&str; 6] = [
    "time (s)",
    "pressure (bar)",
    "pitch (rad)",
    "pumped volume (cm^3)",
    "in-situ density (kg/m^3)",
    "ADCP speed (m/s)",
];

/// Reads one gliderflight .npy file; samples with a missing time or pressure are left out (counted
/// in the second value), those with a missing pitch kept (and masked).
pub fn read(path: &Path) -> Result<(Record, usize)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read", e))?;
    let npy = NpyFile::new(&bytes[..]).map_err(|e| Error::file(path, format!("not a NumPy .npy file: {e}")))?;
    let shape = npy.shape().to_vec();
    let layout = || {
        format!(
            "not gliderflight's layout: shape {shape:?}, where 5 or 6 rows ({}) of N samples were expected",
            ROWS.join(", ")
        )
    };
    if shape.len() != 2 || !(5..=6).contains(&shape[0]) || shape[1] < 3 {
        return Err(Error::file(path, layout()));
    }
    let order = npy.order();
    let values: Vec<f64> = npy
        .into_vec::<f64>()
        .map_err(|e| Error::file(path, format!("{}: the values are not float64: {e}", layout())))?;
    let (rows, n) = (shape[0] as usize, shape[1] as usize);
    let at = |row: usize, i: usize| match order {
        Order::C => values[row * n + i],
        Order::Fortran => values[i * rows + row],
    };
    for (row, what) in ROWS.iter().enumerate().take(3) {
        if (0..n).all(|i| !at(row, i).is_finite()) {
            return Err(Error::file(
                path,
                format!("row {row} ({what}): every value is missing (NaN)"),
            ));
        }
    }
    let bar = factor(Dim::Pressure, "bar").expect("bar is a pressure unit");
    let cc = factor(Dim::Volume, "cc").expect("cc is a volume unit");
    let mut samples = Vec::with_capacity(n);
    let mut dropped = 0;
    for i in 0..n {
        let mut s = Sample::new(at(0, i), at(1, i) * bar, at(2, i));
        s.pumped_m3 = at(3, i) * cc;
        s.density_kg_m3 = at(4, i);
        if rows == 6 {
            s.measured_speed_m_s = at(5, i);
        }
        if !(s.t_s.is_finite() && s.pressure_pa.is_finite()) {
            dropped += 1;
            continue;
        }
        if !s.pumped_m3.is_finite() {
            s.pumped_m3 = 0.0;
        }
        if let Some(prev) = samples.last().map(|p: &Sample| p.t_s) {
            if s.t_s <= prev {
                return Err(Error::file(
                    path,
                    format!(
                        "row 0 (time): sample {i} at {} s is not after the one before ({prev} s)",
                        s.t_s
                    ),
                ));
            }
        }
        samples.push(s);
    }
    if samples.len() < 3 {
        return Err(Error::file(path, "fewer than 3 samples have a time and a pressure"));
    }
    Ok((Record::from_file(path, samples, DiveCut::AtTurns), dropped))
}
