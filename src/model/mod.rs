//! The glider model: steady glides, the design inverse, dynamics and scaling (docs/model.md).
//!
//! A [`GliderFile`] (TOML) holds an environment, a body and named wing sets; picking one wing set
//! gives a [`Glider`], the physics of one configuration. With [`Controls`] (net buoyancy m0 and
//! movable-mass position r_p1):
//! - [`solve_steady`] returns every steady glide ([`SteadySolution`]), each checked against all three
//!   equations and classified stable or not;
//! - [`design()`] goes the other way, from a desired glide angle and speed to the controls;
//! - [`simulate`] integrates the sagittal-plane dynamics from release;
//! - [`scaling_table`] answers what the same design does at another size;
//! - [`flight`] flies a glider through its own log: the steady glide at the measured pitch and the
//!   dynamics with the pitch as an input, for the hull and drag forms sea gliders need
//!   ([`FlightGlider`]);
//! - [`scan`] solves over a grid of controls ([`ScanRow`]), sharing the moment equation's
//!   control-free samples ([`MomentSamples`], one per sign of m0) between all its pairs, and
//!   [`SimRow`] is a simulated sample as a table row.
//!
//! ```
//! use glidelab::model::{GliderFile, Controls, solve_steady, design};
//! let g = GliderFile::load("datasets/gliders/slocum-leonard-graver.toml".as_ref())?.glider("default")?;
//! let d = design(&g, (-25f64).to_radians(), 0.3)?;
//! let glide = *solve_steady(&g, d.controls).preferred().unwrap();
//! assert!((glide.speed_m_s - 0.3).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod design;
pub mod dynamics;
pub mod flight;
pub(crate) mod glider;
pub(crate) mod physics;
pub(crate) mod scaling;
pub mod steady;
pub(crate) mod tables;

pub use design::{design, Design};
pub use dynamics::{simulate, SimOptions, State, StopReason};
pub use flight::{Conditions, Flight, FlightGlider};
pub use glider::{load_glider, Body, Environment, Glider, GliderFile, Wing, COEFFICIENT_NAMES};
pub use physics::Controls;
pub use scaling::{scale_controls, scale_glider, scaling_table, ScaleRow};
pub use steady::SteadyGlide;
pub use steady::{solve_full_newton, solve_steady, solve_steady_sampled, GlideRecord, MomentSamples, SteadySolution};
pub use tables::{scan, Scan, ScanRow, SimRow};
