//! Identifying the hydrodynamic coefficients of a wing set from steady glides: `glidelab identify`.
//!
//! 1. **Start** (model.md, equation error): where pitch was measured, alpha = theta - theta_g gives
//!    per trial C_D = -m0 g sin(theta_g) / Q, C_L = m0 g cos(theta_g) / Q and, from the moment
//!    balance, C_M; the polars follow by linear least squares. Without pitch the file's values start.
//! 2. **Output error**: Gauss-Newton with a backtracking line search (argmin) on the residuals
//!    (measured - predicted) / standard error of V, theta_g and, where measured, theta; predictions
//!    from the steady solver, the Jacobian by central finite differences of the solver (whose roots
//!    are polished to machine precision, so a relative step of 1e-6 gives about nine digits).
//! 3. **Uncertainty**: covariance (J^T J)^-1, scaled by chi^2 per degree of freedom when that exceeds
//!    one (the scatter then says the standard errors were too small: currents, model error);
//!    95 % intervals with Student's t; correlations; the singular values of the Jacobian with
//!    equilibrated columns say which combinations the data cannot determine.
//! 4. **Leave one setting out**: refit without each control setting and predict it.
//!
//! Principal types: [`Measurement`] (one steady glide as measured, read from segments.csv or
//! summary.csv by [`load_measurements`]), [`IdentifyOptions`], and the report
//! [`Identification`](crate::artifact::Identification) that every method returns.

mod identifiability;
mod measurements;
mod report;
mod steady;
pub mod trajectory;

pub use measurements::{load_measurements, measurements_from_segments, parse_fit, Measurement, PitchSource};
pub use report::{describe, identified_glider_toml, write_identification};
pub use steady::{equation_error, identify, t975, IdentifyOptions};
pub use trajectory::{identify_campaign, identify_trajectory, load_trials, parse_trajectory_fit, TrajectoryOptions};

use std::path::Path;

use crate::artifact::{Identification, SegmentRow};
use crate::error::Result;
use crate::model::GliderFile;

/// What `glidelab run` identifies for wing set `wing`: every coefficient, from the steady rows of
/// segments.csv (`path`, for errors naming its lines), with the pitch from video, else log.
pub fn identify_from_segments(path: &Path, rows: &[SegmentRow], prior: &GliderFile, wing: &str) -> Result<Identification> {
    let data = measurements_from_segments(path, rows, wing, PitchSource::Any)?;
    identify(prior, wing, &data, &IdentifyOptions::default())
}
