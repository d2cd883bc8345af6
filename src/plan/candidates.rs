//! What a trial at one candidate setting would give in a given tank: [`assess`] simulates it (the
//! campaign simulator's trial, release to surface, at the plan's [`STEP_S`]), samples it as the tracker
//! and the log would, hides what the camera's [`View`] does not see and applies the segment stage,
//! the same steadiness test `batch` applies. The result is an [`Assessed`] candidate: its
//! [`Feasibility`] and the steady glides (with standard errors) or trajectory samples it yields.
//! Its first step, the trial without currents or noise, is a [`StillTrial`]: it does not depend on
//! the seed, so the plan's prediction simulates it once per glider and setting, however many
//! repeats of the setting it draws.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::artifact::Identification;
use crate::artifact::{Alignment, Feasibility, Quality, SegmentResult, SegmentRow, TrackRow};
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};
use crate::identify::{measurements_from_segments, segment_id, Measurement, PitchSource};
use crate::model::{solve_steady, Controls, Glider, Wing, COEFFICIENT_NAMES};
use crate::onboard::OnboardLog;
use crate::segment::{segment, SegmentOptions};
use crate::synth::records::{sampled, RecordNoise};
use crate::synth::spec::TankSpec;
use crate::synth::trial::{simulate_trial_with_step, Flow, Phase, TrialRun};
use crate::units::{parse_quantity, Dim};
use rand_distr::{Distribution, StandardNormal};

/// The rectangle of the glide plane the camera sees (tank coordinates, m; z down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Left end of the view (m).
    pub x0: f64,
    /// Right end (m).
    pub x1: f64,
    /// Top (m, depth).
    pub z0: f64,
    /// Bottom (m, depth).
    pub z1: f64,
}

impl View {
    /// Whether the tank point (x, z) is in view.
    pub fn contains(&self, x: f64, z: f64) -> bool {
        (self.x0..=self.x1).contains(&x) && (self.z0..=self.z1).contains(&z)
    }
    /// [x0, x1, z0, z1].
    pub fn to_array(self) -> [f64; 4] {
        [self.x0, self.x1, self.z0, self.z1]
    }
    /// Parses `X0:X1,Z0:Z1` (metres, or with units: `0.5m:5.5m,0:3m`).
    pub fn parse(text: &str) -> Result<View> {
        let bad = || {
            Error::parameter(
                "camera_view",
                format!("'{text}': give X0:X1,Z0:Z1 in metres, for example 0.6:5.2,0.1:2.9"),
            )
        };
        let (x, z) = text.split_once(',').ok_or_else(bad)?;
        let pair = |s: &str| -> Result<(f64, f64)> {
            let (a, b) = s.split_once(':').ok_or_else(bad)?;
            Ok((
                parse_quantity(a.trim(), Dim::Length)?,
                parse_quantity(b.trim(), Dim::Length)?,
            ))
        };
        let ((x0, x1), (z0, z1)) = (pair(x)?, pair(z)?);
        if !(x0 < x1 && z0 < z1) {
            return Err(Error::parameter(
                "camera_view",
                format!("'{text}': each range must run from the smaller value to the larger"),
            ));
        }
        Ok(View { x0, x1, z0, z1 })
    }
    /// The largest axis-aligned rectangle of the glide plane inside the image of `cam`, shrunk by
    /// `margin_m` (half a glider, so that the whole glider is in view).
    pub(crate) fn from_camera(cam: &PlaneCamera, margin_m: f64) -> Result<View> {
        let (w, h) = (cam.intrinsics.width_px as f64, cam.intrinsics.height_px as f64);
        let n = 40;
        let edge = |f: &dyn Fn(f64) -> (f64, f64)| -> Result<Vec<(f64, f64)>> {
            let px: Vec<(f64, f64)> = (0..=n).map(|i| f(i as f64 / n as f64)).collect();
            cam.pixel_to_plane(&crate::camera::points(&px))?
                .into_iter()
                .collect::<Option<Vec<_>>>()
                .ok_or_else(|| {
                    Error::parameter(
                        "camera_view",
                        "the camera's image border does not all meet the glide plane: give the view outright",
                    )
                })
        };
        let left = edge(&|s| (0.5, s * (h - 1.0)))?;
        let right = edge(&|s| (w - 1.5, s * (h - 1.0)))?;
        let top = edge(&|s| (s * (w - 1.0), 0.5))?;
        let bottom = edge(&|s| (s * (w - 1.0), h - 1.5))?;
        let max = |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let min = |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).fold(f64::INFINITY, f64::min);
        let (xl, xr) = (max(&left, |p| p.0), min(&right, |p| p.0));
        let (zt, zb) = (max(&top, |p| p.1), min(&bottom, |p| p.1));
        // The image may be mirrored in either axis relative to the tank's.
        let (x0, x1) = if xl < xr {
            (xl, xr)
        } else {
            (max(&right, |p| p.0), min(&left, |p| p.0))
        };
        let (z0, z1) = if zt < zb {
            (zt, zb)
        } else {
            (max(&bottom, |p| p.1), min(&top, |p| p.1))
        };
        let v = View {
            x0: x0 + margin_m,
            x1: x1 - margin_m,
            z0: z0 + margin_m,
            z1: z1 - margin_m,
        };
        if !(v.x0 < v.x1 && v.z0 < v.z1) {
            return Err(Error::input(
                "the camera sees too little of the glide plane for a whole glider",
            ));
        }
        Ok(v)
    }
}

/// A candidate setting as a trial there would turn out.
#[derive(Debug, Clone)]
pub struct Assessed {
    /// The setting.
    pub controls: Controls,
    /// Whether a trial there is usable, or why not.
    pub feasibility: Feasibility,
    /// Per simulated draw (currents and tracker noise; the first at the coefficients planned at,
    /// the others at coefficients drawn from their uncertainty), the steady glides it gives
    /// (descent, and the ascent where that settles too): the values and the segment stage's
    /// standard errors on the simulated, noisy track. Empty where that draw did not settle.
    pub glides: Vec<Vec<Measurement>>,
    /// Depth range of the descent's steady segment in the first draw that has one (m).
    pub steady_depth: Option<(f64, f64)>,
    /// Times (s) of the in-view samples the trajectory method would fit, release to end (first draw).
    pub seen_times: Vec<f64>,
    /// The first draw's steady glides as the same trial without currents or noise flies them
    /// over the same windows (the approach it still carries there included): what that draw's
    /// glides scatter about once the approach is taken off, as `identify` takes it off.
    pub still_water: Vec<Measurement>,
}

impl Assessed {
    /// A candidate ruled out (or not yet assessed) for `why`, nothing simulated kept.
    fn ruled_out(controls: Controls, why: Feasibility) -> Assessed {
        Assessed {
            controls,
            feasibility: why,
            glides: vec![],
            steady_depth: None,
            seen_times: vec![],
            still_water: vec![],
        }
    }

    /// The fraction of the draws that settled in view.
    pub fn settle_fraction(&self) -> f64 {
        if self.glides.is_empty() {
            return 0.0;
        }
        self.glides.iter().filter(|g| !g.is_empty()).count() as f64 / self.glides.len() as f64
    }
}

/// Integration step of a candidate's simulated trials (s): 2.5 times the campaign simulator's
/// ([`crate::synth::trial::STEP_S`]), which makes planning about 2.2 times faster (nearly all of
/// its time is integrating trials). The same trial at both steps (tests/plan.rs,
/// `the_plans_step_flies_the_campaign_simulators_trials`): the descent's track within 0.0002 mm,
/// a steady glide's mean speed and angle within 1e-6 mm/s and 1e-7 deg; the turn begins at the
/// first step past the turn depth, so up to 4 ms apart, which shifts the turn and what follows
/// (up to 2.5 mm and 0.17 deg while it pitches over). The currents are drawn once per step, so
/// the plan's simulated trials draw other currents than they would at synth's step. (The
/// trajectory method's information keeps synth's step: its differences of 1 % in the
/// coefficients move the turn by a few milliseconds.)
pub const STEP_S: f64 = 0.005;

/// Shortest stretch in view (s) for a trial to count for the trajectory method.
pub const MIN_TRAJECTORY_S: f64 = 5.0;

/// How a candidate is simulated: the tracker-like noise, the tank's currents (m/s, standard
/// deviation per axis, as in a synth spec), how many draws of both, and how uncertain the
/// coefficients are (a square root F of their covariance, F F^T = covariance, over all six;
/// zeros where they are known or held).
#[derive(Debug, Clone, Copy)]
pub struct Simulation {
    /// The tracker's and log's noise.
    pub noise: RecordNoise,
    /// The tank's water (its random currents as in a synth spec).
    pub flow: Flow,
    /// Draws of currents and noise.
    pub draws: usize,
    /// A square root of the coefficients' covariance (zeros where known or held).
    pub spread: [[f64; 6]; 6],
    /// Largest steady angle of attack (rad) a candidate may glide at: the quadratic drag and
    /// linear lift and moment polars are not to be extrapolated towards the stall.
    pub max_alpha_rad: f64,
}

impl Simulation {
    /// The glider of draw `draw`: the first is `g` itself, the others have coefficients drawn
    /// from their uncertainty (normal, with `spread`), so that a setting counts as usable only
    /// where it settles for the coefficients the data still allow, not only for the estimate.
    fn glider(&self, g: &Glider, draw: usize, rng: &mut ChaCha8Rng) -> Glider {
        if draw <= 1 {
            return *g;
        }
        self.drawn(g, rng)
    }

    /// `g` with coefficients drawn from their uncertainty (normal, with `spread`; `g` itself
    /// where the spread is zero).
    pub fn drawn(&self, g: &Glider, rng: &mut ChaCha8Rng) -> Glider {
        if self.spread.iter().flatten().all(|v| *v == 0.0) {
            return *g;
        }
        let z: [f64; 6] = std::array::from_fn(|_| StandardNormal.sample(rng));
        let mut a = g.wing.to_array();
        for (i, row) in self.spread.iter().enumerate() {
            a[i] += row.iter().zip(&z).map(|(f, z)| f * z).sum::<f64>();
        }
        Glider {
            wing: Wing::from_array(a),
            ..*g
        }
    }
}

/// A square root of the covariance of an identification's fitted coefficients (the eigen
/// decomposition, so that the correlations near -1 of the steady method's cl0/cm0 and
/// cl_alpha/cm_alpha pairs are kept), for [`Simulation::spread`].
pub fn spread_of(id: &Identification) -> [[f64; 6]; 6] {
    let k = id.fitted.len();
    let se: Vec<f64> = id
        .fitted
        .iter()
        .map(|n| id.coefficients.iter().find(|c| &c.name == n).map_or(0.0, |c| c.se))
        .collect();
    let cov = nalgebra::DMatrix::from_fn(k, k, |a, b| {
        id.correlation.get(a).and_then(|r| r.get(b)).copied().unwrap_or(0.0) * se[a] * se[b]
    });
    let eig = cov.symmetric_eigen();
    let mut out = [[0.0; 6]; 6];
    let index = |n: &str| COEFFICIENT_NAMES.iter().position(|c| *c == n);
    for (a, na) in id.fitted.iter().enumerate() {
        let Some(i) = index(na) else { continue };
        // Column b of F is the b-th eigenvector scaled by the root of its eigenvalue.
        for (b, cell) in out[i].iter_mut().enumerate().take(k) {
            *cell = eig.eigenvectors[(a, b)] * eig.eigenvalues[b].max(0.0).sqrt();
        }
    }
    out
}

/// Simulates `sim.draws` trials at `c` in `tank` (currents and noise seeded by `seed`, so that
/// a plan is the same every time), and one without either, and applies the segment stage to what
/// the camera in `view` would record. The candidate is usable when the trial without them
/// settles in view and most draws do too. ([`StillTrial::assess`] where several seeds are
/// assessed at one setting and glider.)
pub fn assess(
    g: &Glider,
    wing: &str,
    c: Controls,
    tank: &TankSpec,
    view: Option<&View>,
    sim: &Simulation,
    seed: u64,
) -> Assessed {
    StillTrial::new(g, wing, c, tank, view, sim).assess(seed)
}

/// A candidate's trial without currents or noise, the first step of [`assess`]: it depends on
/// the glider and the setting, not on the seed, so one serves every set of seeded draws there.
pub struct StillTrial<'a> {
    g: &'a Glider,
    wing: &'a str,
    c: Controls,
    tank: &'a TankSpec,
    view: Option<&'a View>,
    sim: &'a Simulation,
    /// The run and the times of its samples in view; or the candidate as assessed already, where
    /// the steady solution or the still trial rules the setting out.
    outcome: std::result::Result<(TrialRun, Vec<f64>), Assessed>,
}

/// What the camera and the segment stage make of one simulated trial.
struct Observed {
    /// The whole track, kept where the view hides part of it, to tell why a glide gave nothing.
    full: Option<Vec<TrackRow>>,
    log: OnboardLog,
    /// The segment stage's result on what the camera saw.
    segmented: SegmentResult,
    segment_rows: Vec<SegmentRow>,
    glides: Vec<Measurement>,
}

impl<'a> StillTrial<'a> {
    /// The trial at controls `c` of wing set `wing` in still water, simulated at the plan's step.
    pub fn new(
        g: &'a Glider,
        wing: &'a str,
        c: Controls,
        tank: &'a TankSpec,
        view: Option<&'a View>,
        sim: &'a Simulation,
    ) -> Self {
        let mut trial = StillTrial {
            g,
            wing,
            c,
            tank,
            view,
            sim,
            outcome: Err(Assessed::ruled_out(c, Feasibility::NoGlide)),
        };
        let Some(steady) = solve_steady(g, c).preferred().copied() else {
            return trial;
        };
        let ruled_out = |f| Err(Assessed::ruled_out(c, f));
        if steady.alpha_rad.abs() > sim.max_alpha_rad {
            trial.outcome = ruled_out(Feasibility::BeyondAlpha);
            return trial;
        }
        // A descent that meets the far wall before it turns is not a trial a lab runs (nor one `synth` makes).
        if !tank.turns_inside(&steady) {
            trial.outcome = ruled_out(Feasibility::LeavesTank);
            return trial;
        }
        // Without currents or noise the seed draws nothing that matters.
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let run = simulate_trial_with_step(g, c, tank, &Flow::still(), STEP_S, &mut rng);
        let quiet = RecordNoise {
            fps: sim.noise.fps,
            log_rate_hz: sim.noise.log_rate_hz,
            ..RecordNoise::none(sim.noise.fps)
        };
        let (rows, obs) = trial.observe(&run, &quiet, &mut rng);
        let seen_times = rows
            .iter()
            .filter(|r| r.quality == Quality::Ok && run.phase_at(r.t_s) != Phase::Held)
            .map(|r| r.t_s)
            .collect();
        // A trial that meets the floor or a wall on the way down, or does not settle even
        // without currents or noise, is not run again.
        trial.outcome = if left_tank_descending(&run) {
            Err(Assessed {
                seen_times,
                ..Assessed::ruled_out(c, Feasibility::LeavesTank)
            })
        } else if obs.glides.is_empty() {
            Err(Assessed {
                seen_times,
                ..Assessed::ruled_out(c, why_not(trial.settles_unseen(&obs), &run))
            })
        } else {
            Ok((run, seen_times))
        };
        trial
    }

    /// The trial's controls.
    pub fn controls(&self) -> Controls {
        self.c
    }

    /// The candidate with `sim.draws` draws of currents and noise seeded by `seed`.
    pub fn assess(&self, seed: u64) -> Assessed {
        let (still, seen_times) = match &self.outcome {
            Ok(o) => o,
            Err(verdict) => return verdict.clone(),
        };
        let (g, c, tank, sim) = (self.g, self.c, self.tank, self.sim);
        let mut out = Assessed {
            seen_times: seen_times.clone(),
            ..Assessed::ruled_out(c, Feasibility::NoGlide)
        };
        let mut first_failure = None;
        // Draw 0 is the still trial; the others carry currents and noise.
        for draw in 1..=sim.draws.max(1) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(draw as u64));
            let gd = sim.glider(g, draw, &mut rng);
            // Drawn coefficients may have no glide here, or one that meets the far wall.
            if gd != *g && solve_steady(&gd, c).preferred().is_none_or(|s| !tank.turns_inside(s)) {
                out.glides.push(Vec::new());
                continue;
            }
            let run = simulate_trial_with_step(&gd, c, tank, &sim.flow, STEP_S, &mut rng);
            let (_, obs) = self.observe(&run, &sim.noise, &mut rng);
            if draw == 1 {
                // The first draw has the coefficients of the still trial.
                out.still_water = obs
                    .glides
                    .iter()
                    .filter_map(|m| {
                        let r = obs.segment_rows.iter().find(|r| segment_id(r) == m.id)?;
                        Some(over_window(still, m, r.t_from_s?, r.t_to_s?))
                    })
                    .collect();
            }
            if out.steady_depth.is_none() {
                out.steady_depth = obs
                    .segmented
                    .descent
                    .steady
                    .as_ref()
                    .map(|s| (s.depth_from_m, s.depth_to_m));
            }
            if obs.glides.is_empty() && first_failure.is_none() {
                first_failure = Some(why_not(self.settles_unseen(&obs), &run));
            }
            out.glides.push(obs.glides);
        }
        out.feasibility = if out.settle_fraction() > 0.5 {
            Feasibility::Usable
        } else {
            first_failure.unwrap_or(Feasibility::RunsOutOfDepth)
        };
        out
    }

    /// Trial `run` sampled with `noise` as the tracker and the log would record it, the samples
    /// the view hides marked so, and the segment stage applied: the rows and what it found.
    fn observe(&self, run: &TrialRun, noise: &RecordNoise, rng: &mut ChaCha8Rng) -> (Vec<TrackRow>, Observed) {
        let (mut rows, log) = sampled(self.c, run, noise, rng);
        let full = self.view.map(|_| rows.clone());
        if let Some(v) = self.view {
            for r in rows
                .iter_mut()
                .filter(|r| !v.contains(r.x_m.unwrap_or(f64::NAN), r.z_m.unwrap_or(f64::NAN)))
            {
                *r = TrackRow {
                    frame: r.frame,
                    t_s: r.t_s,
                    quality: Quality::OutOfView,
                    ..Default::default()
                };
            }
        }
        let same = self.alignment();
        let seen = segment(&rows, Some((&log, &same)), &self.segment_options());
        let segment_rows: Vec<SegmentRow> = [&seen.descent, &seen.ascent]
            .iter()
            .map(|p| SegmentRow::new("candidate", self.wing, self.c.m0_kg, self.c.rp1_m, 1, p, Some(&same)))
            .collect();
        let glides = measurements_from_segments(
            std::path::Path::new("candidate"),
            &segment_rows,
            self.wing,
            PitchSource::Any,
        )
        .unwrap_or_default();
        (
            rows,
            Observed {
                full,
                log,
                segmented: seen,
                segment_rows,
                glides,
            },
        )
    }

    /// Whether the whole track of `o`, the camera's view aside, settles (false: no view hid any of it).
    fn settles_unseen(&self, o: &Observed) -> bool {
        o.full.as_deref().is_some_and(|rows| {
            let free = segment(rows, Some((&o.log, &self.alignment())), &self.segment_options());
            free.descent.steady.is_some() || free.ascent.steady.is_some()
        })
    }

    /// The log as aligned with the video: the same clock, its depth noise the log's.
    fn alignment(&self) -> Alignment {
        Alignment {
            offset_s: 0.0,
            drift_ppm: 0.0,
            depth_bias_m: 0.0,
            rms_m: self.sim.noise.log_depth_sigma_m,
            samples: 0,
        }
    }

    fn segment_options(&self) -> SegmentOptions {
        SegmentOptions {
            tank: Some((self.tank.length_m, self.tank.depth_m)),
            ..Default::default()
        }
    }
}

/// Measurement `m` as trial `run` flies it over the window [from, to] (s): its mean speed,
/// glide angle and pitch there (sampled as `identify`'s approach correction samples its
/// window), the standard errors kept.
fn over_window(run: &TrialRun, m: &Measurement, from: f64, to: f64) -> Measurement {
    let n = ((to - from) * crate::identify::approach::RATE_HZ).ceil().max(1.0) as usize;
    let states: Vec<_> = (0..=n)
        .map(|k| run.state_at(from + (to - from) * k as f64 / n as f64))
        .collect();
    let mean = |f: &dyn Fn(&crate::model::State) -> f64| states.iter().map(f).sum::<f64>() / states.len() as f64;
    Measurement {
        speed_m_s: mean(&|s| s.speed()),
        glide_angle_deg: mean(&|s| s.glide_angle()).to_degrees(),
        pitch: m.pitch.map(|(_, se)| (mean(&|s| s.theta).to_degrees(), se)),
        ..m.clone()
    }
}

/// Why a trial gave no steady glide: it settled where the camera does not see it, met the floor
/// or a wall, or the tank was too shallow for it to settle.
fn why_not(settled_unseen: bool, run: &TrialRun) -> Feasibility {
    if settled_unseen {
        Feasibility::LeavesView
    } else if left_tank_descending(run) {
        Feasibility::LeavesTank
    } else {
        Feasibility::RunsOutOfDepth
    }
}

/// Whether the trial ended at the floor or a wall before it turned.
fn left_tank_descending(run: &TrialRun) -> bool {
    run.end_reason != "surface" && run.end_reason != "time limit" && run.phase.last() == Some(&Phase::Descent)
}

/// The trajectory method's feasibility of an assessed candidate: a stable glide within the
/// model's range of angle of attack that turns inside the tank, seen for at least
/// [`MIN_TRAJECTORY_S`] after release, whether or not it settles.
pub(crate) fn trajectory_feasibility(a: &Assessed, fps: f64) -> Feasibility {
    match a.feasibility {
        f @ (Feasibility::NoGlide | Feasibility::BeyondAlpha | Feasibility::LeavesTank) => f,
        _ if a.seen_times.len() as f64 >= MIN_TRAJECTORY_S * fps => Feasibility::Usable,
        _ => Feasibility::LeavesView,
    }
}
