//! Identifying the hydrodynamic coefficients of a wing set from steady glides: `glidelab identify`.
//!
//! 1. **Start** (docs/model.md, equation error): where pitch was measured, alpha = theta - theta_g gives
//!    per trial C_D = -m0 g sin(theta_g) / Q, C_L = m0 g cos(theta_g) / Q and, from the moment
//!    balance, C_M; the polars follow by linear least squares. Without pitch the file's values start.
//! 2. **Output error**: Gauss-Newton with a backtracking line search (argmin) on the residuals
//!    (measured - predicted) / standard error of V, theta_g and, where measured, theta; predictions
//!    from the steady solver, the Jacobian by central finite differences of the solver (whose roots
//!    are polished to machine precision, so a relative step of 1e-6 gives about nine digits).
//! 3. **Honest segments**: a steady segment in a tank still carries some of the approach to the
//!    steady glide, and over the segment a slow current moves it by more than its own standard
//!    errors say. Each segment is corrected for the approach the dynamics predict it still carries
//!    ([`approach`], where the tracks and logs are given: `run`, or `identify --campaign`), and
//!    speed, glide angle and pitch each get an extra scatter, estimated from the residuals, added to
//!    the segments' standard errors (the Paule-Mandel random effect), the fit repeated with it.
//! 4. **Uncertainty**: covariance (J^T J)^-1 with those standard errors (scaled by chi^2 per degree
//!    of freedom when that still exceeds one), bounded from below by a delete-one-trial jackknife
//!    (a trial's descent and ascent share its current); 95 % intervals with Student's t;
//!    correlations; the singular values of the Jacobian with equilibrated columns say which
//!    combinations the data cannot determine. Coverage is tested over seeded campaigns that settle
//!    only partly (tests/steady.rs).
//! 5. **Leave one setting out**: refit without each control setting and predict it.
//!
//! Principal types: [`Measurement`] (one steady glide as measured, read from segments.csv or
//! summary.csv by [`load_measurements`]), [`SteadyInput`] (segments.csv's rows with the trials'
//! records, for [`identify_from_segments`]), [`IdentifyOptions`], and the report
//! [`Identification`] that every method returns; [`IdentifyFiles`] is `glidelab identify`'s job
//! (the [`Method`] and where its data are); [`Recommendation`] is which of a wing set's two
//! results `glidelab run` recommends ([`recommend`], the rule stated in its module).

pub mod approach;
mod files;
mod identifiability;
mod measurements;
mod recommend;
mod report;
mod scatter;
mod steady;
pub mod trajectory;

pub use files::{ChainModel, IdentifyFiles, Method};
pub use measurements::{
    load_measurements, measurements_from_segments, parse_fit, segment_id, Measurement, PitchSource,
};
pub use recommend::{recommend, Recommendation};
pub(crate) use report::chain_words;
pub use report::{describe, identified_glider_toml, write_identification};
pub(crate) use scatter::paule_mandel;
pub use scatter::with_scatter;
pub(crate) use steady::whitened_jacobian;
pub use steady::{equation_error, identify, residual_scatter, IdentifyOptions};
pub(crate) use trajectory::identify_campaign;
pub use trajectory::CurrentModel;
pub use trajectory::{identify_trajectory, load_trials, TrajectoryOptions};

use std::path::Path;

use crate::artifact::{Identification, OutputDir, SegmentRow};
use crate::campaign::Campaign;
use crate::error::Result;
use crate::model::{Controls, GliderFile};
use approach::{correct_for_approach, Corrected, Window};
use trajectory::TrialRecord;

/// The steady segments of one wing set as the steady method reads them: segments.csv's rows
/// (`path`, for errors naming its lines), which pitch to use, and the trials' records (from the
/// tracks and logs) for the approach correction; without records the segments are fitted as
/// they are, and the report says so.
pub struct SteadyInput<'a> {
    /// segments.csv, for errors naming its lines.
    pub path: &'a Path,
    /// Its rows.
    pub rows: &'a [SegmentRow],
    /// Which pitch measurements to use.
    pub pitch: PitchSource,
    /// The trials' records, for the approach correction (empty: none).
    pub records: &'a [TrialRecord],
}

/// The steady method on wing set `wing` from segments.csv's rows, each steady segment corrected
/// for the approach the dynamics predict it still carries where its trial's record is given
/// ([`identify_corrected`]).
pub fn identify_from_segments(
    input: &SteadyInput,
    prior: &GliderFile,
    wing: &str,
    opts: &IdentifyOptions,
) -> Result<Identification> {
    let data = measurements_from_segments(input.path, input.rows, wing, input.pitch)?;
    let windows: Vec<Window> = input
        .rows
        .iter()
        .filter(|r| r.wing == wing && r.steady)
        .filter_map(|r| {
            Some(Window {
                id: segment_id(r),
                record: input.records.iter().find(|t| t.id == r.trial_id)?,
                controls: Controls {
                    m0_kg: r.m0_kg,
                    rp1_m: r.rp1_m,
                },
                t_from_s: r.t_from_s?,
                t_to_s: r.t_to_s?,
            })
        })
        .collect();
    identify_corrected(prior, wing, &data, &windows, opts)
}

/// `glidelab identify --method steady --campaign DIR`: segments.csv and the tracks of the batch
/// output folder `out`, the campaign's logs, corrected for the remaining approach.
pub(crate) fn identify_steady_campaign(
    c: &Campaign,
    out: &OutputDir,
    prior: &GliderFile,
    wing: &str,
    pitch: PitchSource,
    opts: &IdentifyOptions,
) -> Result<Identification> {
    c.check_wing(wing)?;
    let path = out.segments();
    let rows: Vec<SegmentRow> = crate::table::read_rows(&path)?;
    let (records, _) = load_trials(c, out, wing, 0.5 * prior.body.length_m)?;
    identify_from_segments(
        &SteadyInput {
            path: &path,
            rows: &rows,
            pitch,
            records: &records,
        },
        prior,
        wing,
        opts,
    )
}

/// The steady method with each measurement corrected for the approach left in its window (see
/// [`approach`]): identify, correct with the identified coefficients, identify again, twice.
/// Without windows, the plain steady method, with a note that nothing was corrected.
pub fn identify_corrected(
    file: &GliderFile,
    wing: &str,
    raw: &[Measurement],
    windows: &[Window],
    opts: &IdentifyOptions,
) -> Result<Identification> {
    if windows.is_empty() {
        let mut id = identify(file, wing, raw, opts)?;
        id.notes.push(
            "the steady segments are not corrected for the approach to the steady glide they may still carry (the \
                tracks and logs were not given: \
             the steady method of `glidelab identify` on the campaign folder corrects them)"
                .into(),
        );
        return Ok(id);
    }
    // The rounds before the last need only the coefficients.
    let quick = IdentifyOptions {
        leave_one_out: false,
        jackknife: false,
        ..opts.clone()
    };
    let mut id = identify(file, wing, raw, &quick)?;
    let base = file.glider(wing)?;
    let mut corrected = Corrected::default();
    for round in 0..2 {
        let g = crate::model::Glider {
            wing: id.wing_set(),
            ..base
        };
        let c = correct_for_approach(&g, raw, windows);
        id = identify(file, wing, &c.measurements, if round == 1 { opts } else { &quick })?;
        corrected = c;
    }
    id.notes.push(format!(
        "{} of {} steady segments are corrected for the approach to the steady glide the dynamics predict they still \
            carry (at most {:.2} % in speed and {:.3} deg in glide angle)",
        corrected.count,
        raw.len(),
        100.0 * corrected.worst_speed,
        corrected.worst_glide_angle_deg
    ));
    id.interval_method
        .push_str("; segments corrected for the remaining approach");
    Ok(id)
}
