//! glidelab: from tank trials of a miniature underwater glider to hydrodynamic coefficients.
//!
//! The library is a pipeline of stages, each a module with typed inputs and outputs and a plain file
//! artifact on disk:
//! - [`model`]: the physics (steady glides, design inverse, dynamics, scaling) that everything else
//!   measures against;
//! - [`units`]: quantities with unit suffixes at the command line;
//! - [`table`]: writing tables as CSV or Parquet, atomically.
//!
//! Errors ([`error::Error`]) always name the file, trial, frame or line they concern.

pub mod batch;
pub mod calib;
pub mod camera;
pub mod campaign;
pub mod error;
pub mod identify;
pub mod model;
pub mod onboard;
pub mod plot;
pub mod report;
pub mod segment;
pub mod synth;
pub mod track;
pub mod table;
pub mod units;
