//! One simulated tank trial: release at rest just under the surface, the glide down, the turn at the
//! programmed depth (the pump reverses m0 and the actuator moves the mass at finite rates), the glide
//! up, until the glider meets the surface, the floor or a wall. Random tank currents perturb it.
//!
//! Principal types: the dense [`TrialRun`] of [`simulate_trial`], its [`Phase`]s, the [`Flow`]
//! of the tank's water, and the [`SteadyTruth`] of each phase.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use crate::model::dynamics::{rk4_step, State};
use crate::model::{solve_steady, Controls, Glider, SteadyGlide};

use super::spec::TankSpec;

/// Integration step of the trial simulation (s).
pub const STEP_S: f64 = 0.002;
/// Depth of the centre of buoyancy at release: the hull just under the surface (m).
pub(crate) const RELEASE_DEPTH_M: f64 = 0.04;
/// Time the glider is held still at the release point before it is let go (s).
pub(crate) const PRE_ROLL_S: f64 = 1.0;
/// Pump rate of the buoyancy engine (kg/s) and speed of the mass actuator (m/s).
pub(crate) const PUMP_RATE_KG_S: f64 = 0.025;
pub(crate) const ACTUATOR_RATE_M_S: f64 = 0.008;
/// Correlation time of the random currents (s) where a spec does not give one.
pub const FLOW_TIME_S: f64 = 4.0;
/// Longest trial simulated (s).
pub(crate) const MAX_TRIAL_S: f64 = 120.0;

/// Phase of a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Held still before the release.
    Held,
    /// Gliding down.
    Descent,
    /// Turning: the pump reverses m0 and the actuator moves the mass.
    Turn,
    /// Gliding up.
    Ascent,
}

/// The dense record of a trial, at the integration step, in video time (0 = first frame).
#[derive(Debug, Clone)]
pub struct TrialRun {
    /// Integration step (s): the spacing of the samples.
    pub step_s: f64,
    /// Times of the states (s, from the start of the trial).
    pub t: Vec<f64>,
    /// The glider's state at each time.
    pub states: Vec<State>,
    /// The controls at each time.
    pub controls: Vec<Controls>,
    /// The trial's phase at each time.
    pub phase: Vec<Phase>,
    /// The tank current at each time (m/s, along and down).
    pub flow: Vec<(f64, f64)>,
    /// Why the trial ended (the surface, the floor, a wall).
    pub end_reason: &'static str,
}

impl TrialRun {
    /// How long the trial lasts (s).
    pub fn duration(&self) -> f64 {
        *self.t.last().unwrap()
    }
    /// Index of the last sample at or before time `t`.
    fn index(&self, t: f64) -> usize {
        (((t / self.step_s).floor() as isize).clamp(0, self.t.len() as isize - 1)) as usize
    }
    /// State at time `t`, linearly interpolated.
    pub fn state_at(&self, t: f64) -> State {
        let i = self.index(t);
        if i + 1 >= self.t.len() {
            return self.states[i];
        }
        let f = ((t - self.t[i]) / self.step_s).clamp(0.0, 1.0);
        self.states[i].lerp(&self.states[i + 1], f)
    }
    /// The controls at time `t` as a logger would read them: the integrator applies `controls[i]`
    /// over the step that ends at `t[i]`, so they are linear between those steps' midpoints. (The
    /// value of the sample at or before `t` lags by one or two steps, 2 to 4 ms: on the mass's
    /// ramps 16 to 32 um, which moved the trajectory method's slopes by half a percent through
    /// the turn.)
    pub fn logged_controls_at(&self, t: f64) -> Controls {
        let u = (t / self.step_s + 0.5).max(0.0);
        let i = (u.floor() as usize).min(self.controls.len() - 1);
        let j = (i + 1).min(self.controls.len() - 1);
        let f = (u - i as f64).clamp(0.0, 1.0);
        let (a, b) = (self.controls[i], self.controls[j]);
        Controls {
            m0_kg: a.m0_kg + f * (b.m0_kg - a.m0_kg),
            rp1_m: a.rp1_m + f * (b.rp1_m - a.rp1_m),
        }
    }
    pub(crate) fn phase_at(&self, t: f64) -> Phase {
        self.phase[self.index(t)]
    }
}

/// The water of the tank: a mean current, constant or varying slowly as a sinusoid, plus a random
/// one (an Ornstein-Uhlenbeck process per axis, along and down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flow {
    /// Standard deviation of the random current per axis (m/s).
    pub sigma_m_s: f64,
    /// Its correlation time (s).
    pub time_s: f64,
    /// The mean current's amplitude (m/s, along the tank and down).
    pub mean_m_s: [f64; 2],
    /// The mean current's period (s): it is `mean_m_s` times cos(2 pi t / period + phase), the
    /// phase drawn per trial; 0 keeps it constant.
    pub mean_period_s: f64,
}

impl Flow {
    /// Still water.
    pub fn still() -> Flow {
        Flow::wandering(0.0)
    }
    /// No mean current, a random one of `sigma_m_s` per axis with the default correlation time.
    pub fn wandering(sigma_m_s: f64) -> Flow {
        Flow {
            sigma_m_s,
            time_s: FLOW_TIME_S,
            mean_m_s: [0.0, 0.0],
            mean_period_s: 0.0,
        }
    }
}

/// The current of a [`Flow`] through one trial, advanced by steps of `dt`: the random part exactly
/// discretised (`a` = exp(-dt / T) and `b` = sigma sqrt(1 - a^2) are the same every step).
struct Current {
    random: (f64, f64),
    a: f64,
    b: f64,
    mean: [f64; 2],
    /// Angular frequency (rad/s) and phase (rad) of the mean; a frequency of 0 keeps it constant.
    omega: f64,
    phase: f64,
}

impl Current {
    /// The current of `flow` at t = 0; draws the mean's phase only when it varies, so that a
    /// flow without one draws the same random currents as before the mean existed.
    fn new<R: Rng>(flow: &Flow, dt: f64, rng: &mut R) -> Current {
        let a = if flow.time_s > 0.0 {
            (-dt / flow.time_s).exp()
        } else {
            0.0
        };
        let omega = if flow.mean_period_s > 0.0 {
            std::f64::consts::TAU / flow.mean_period_s
        } else {
            0.0
        };
        let phase = if omega > 0.0 {
            rng.gen_range(0.0..std::f64::consts::TAU)
        } else {
            0.0
        };
        Current {
            random: (0.0, 0.0),
            a,
            b: flow.sigma_m_s * (1.0 - a * a).sqrt(),
            mean: flow.mean_m_s,
            omega,
            phase,
        }
    }
    fn step<R: Rng>(&mut self, rng: &mut R) {
        let n1: f64 = StandardNormal.sample(rng);
        let n2: f64 = StandardNormal.sample(rng);
        self.random = (
            self.a * self.random.0 + self.b * n1,
            self.a * self.random.1 + self.b * n2,
        );
    }
    /// The current at time `t` (m/s, along and down).
    fn at(&self, t: f64) -> (f64, f64) {
        let f = if self.omega > 0.0 {
            (self.omega * t + self.phase).cos()
        } else {
            1.0
        };
        (self.random.0 + f * self.mean[0], self.random.1 + f * self.mean[1])
    }
}

fn approach(value: f64, target: f64, max_step: f64) -> f64 {
    if (target - value).abs() <= max_step {
        target
    } else {
        value + max_step * (target - value).signum()
    }
}

/// Simulates one trial of a glider with controls `c` (descent) in `tank`'s water `flow`, at the
/// campaign simulator's step [`STEP_S`].
pub fn simulate_trial<R: Rng>(g: &Glider, c: Controls, tank: &TankSpec, flow: &Flow, rng: &mut R) -> TrialRun {
    simulate_trial_with_step(g, c, tank, flow, STEP_S, rng)
}

/// [`simulate_trial`] with an integration step of `step` s (the currents are drawn once per
/// step, so another step draws other currents from the same process).
pub fn simulate_trial_with_step<R: Rng>(
    g: &Glider,
    c: Controls,
    tank: &TankSpec,
    flow: &Flow,
    step: f64,
    rng: &mut R,
) -> TrialRun {
    let up = Controls {
        m0_kg: -c.m0_kg,
        rp1_m: -c.rp1_m,
    };
    let mut s = State::at_rest(tank.release_x_m, RELEASE_DEPTH_M, g.rest_pitch(c));
    let mut ctl = c;
    let mut phase = Phase::Held;
    let mut current = Current::new(flow, step, rng);
    let half_length = 0.5 * g.body.length_m;
    let steps = ((PRE_ROLL_S + MAX_TRIAL_S) / step) as usize;
    // A trial rarely runs to the time limit; a minute's samples are reserved.
    let reserve = steps.min((60.0 / step) as usize);
    let mut run = TrialRun {
        step_s: step,
        t: Vec::with_capacity(reserve),
        states: Vec::with_capacity(reserve),
        controls: Vec::with_capacity(reserve),
        phase: Vec::with_capacity(reserve),
        flow: Vec::with_capacity(reserve),
        end_reason: "time limit",
    };
    for i in 0..=steps {
        let t = i as f64 * step;
        run.t.push(t);
        run.states.push(s);
        run.controls.push(ctl);
        run.phase.push(phase);
        run.flow.push(current.at(t));
        if phase != Phase::Held {
            if s.z_m <= RELEASE_DEPTH_M * 0.5 && phase == Phase::Ascent {
                run.end_reason = "surface";
                break;
            }
            if s.z_m >= tank.depth_m - 0.05 {
                run.end_reason = "floor";
                break;
            }
            if s.x_m >= tank.length_m - half_length {
                run.end_reason = "far wall";
                break;
            }
            if s.x_m <= half_length {
                run.end_reason = "near wall";
                break;
            }
        }
        // Controls and phase for the next step.
        match phase {
            Phase::Held if t + step > PRE_ROLL_S => phase = Phase::Descent,
            Phase::Held => {}
            Phase::Descent if s.z_m >= tank.programmed_depth_m => phase = Phase::Turn,
            Phase::Descent => {}
            Phase::Turn | Phase::Ascent => {
                ctl = Controls {
                    m0_kg: approach(ctl.m0_kg, up.m0_kg, PUMP_RATE_KG_S * step),
                    rp1_m: approach(ctl.rp1_m, up.rp1_m, ACTUATOR_RATE_M_S * step),
                };
                if ctl == up {
                    phase = Phase::Ascent;
                }
            }
        }
        if phase != Phase::Held {
            current.step(rng);
            s = rk4_step(g, ctl, &s, current.at(t), step);
        }
    }
    run
}

/// What the truth says about one phase (descent or ascent) of a trial.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyTruth {
    /// "descent" or "ascent".
    pub phase: &'static str,
    /// The phase's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// The phase's movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// The model's steady speed (m/s).
    pub speed_m_s: f64,
    /// The model's steady glide angle (deg).
    pub glide_angle_deg: f64,
    /// The model's steady pitch (deg).
    pub pitch_deg: f64,
    /// The model's steady angle of attack (deg).
    pub alpha_deg: f64,
    /// Time (video clock) from which the glide stays within 1 % of V and 0.3 deg of theta_g until
    /// the phase ends; empty if it never does.
    pub settled_from_s: Option<f64>,
    /// How long the glide stayed that steady before the phase ended (s).
    pub steady_duration_s: f64,
    /// Whether the phase reached the steady glide for at least 3 s.
    pub reached: bool,
    /// Depth range of the steady part (m).
    pub steady_depth_from_m: Option<f64>,
    /// Where the steady part ends (m).
    pub steady_depth_to_m: Option<f64>,
}

/// Steady solution for the phase's controls and whether (and when) the trial reached it.
pub fn steady_truth(g: &Glider, run: &TrialRun, phase: Phase) -> Option<SteadyTruth> {
    let idx: Vec<usize> = (0..run.t.len()).filter(|&i| run.phase[i] == phase).collect();
    let (&first, &last) = (idx.first()?, idx.last()?);
    let c = run.controls[last];
    let sol = solve_steady(g, c);
    let s: SteadyGlide = *sol.preferred()?;
    let steady = |st: &State| {
        ((st.speed() - s.speed_m_s) / s.speed_m_s).abs() < 0.01
            && (st.glide_angle() - s.glide_angle_rad).abs() < 0.3f64.to_radians()
    };
    let mut from = None;
    for i in (first..=last).rev() {
        if steady(&run.states[i]) {
            from = Some(i);
        } else {
            break;
        }
    }
    let duration = from.map(|i| run.t[last] - run.t[i]).unwrap_or(0.0);
    Some(SteadyTruth {
        phase: if phase == Phase::Descent { "descent" } else { "ascent" },
        m0_kg: c.m0_kg,
        rp1_m: c.rp1_m,
        speed_m_s: s.speed_m_s,
        glide_angle_deg: s.glide_angle_rad.to_degrees(),
        pitch_deg: s.pitch_rad.to_degrees(),
        alpha_deg: s.alpha_rad.to_degrees(),
        settled_from_s: from.map(|i| run.t[i]),
        steady_duration_s: duration,
        reached: duration >= 3.0,
        steady_depth_from_m: from.map(|i| run.states[i].z_m),
        steady_depth_to_m: from.map(|_| run.states[last].z_m),
    })
}
