//! The pipeline layer: the per-trial sequence ([`run_trial`]: track, read log, align, segment), a
//! whole campaign ([`batch`]) and everything at once ([`run`]: batch, identification per wing set,
//! report). Results are handed on in memory and written as artifacts on the way; any stage can
//! also be rerun on its own from the files (the commands `track`, `segment`, `identify`).
//!
//! Principal types: [`BatchOptions`] in; [`TrialOutput`] per trial, [`BatchResult`] (with the
//! [`BatchSummary`]) per campaign, [`RunSummary`] for the whole run.

mod batch;
mod config;
mod reuse;
mod run;
mod trial;

pub use batch::{batch, read_status, run_batch, BatchOptions, BatchResult, BatchSummary};
pub use config::{board, calibrate, segment_options, track_options};
pub use run::{run, RunSummary};
pub use trial::TrialContext;
pub use trial::{run_trial, segment_track, TrialOutput};
