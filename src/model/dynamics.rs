//! Sagittal-plane dynamics of a glide (docs/model.md, "Sagittal-plane dynamics"), integrated with a
//! fixed-step classical Runge-Kutta scheme.
//!
//! The body velocity (v1, v3) is the velocity relative to the water; a slowly varying tank current
//! `flow` (tank frame, m/s) moves the glider with the water but exerts no force of its own.
//!
//! Principal types: the [`State`] (position, pitch, body velocities, pitch rate), [`SimOptions`],
//! and what [`simulate`] returns: [`Sample`]s and the [`StopReason`].

use serde::Serialize;

use super::glider::Glider;
use super::physics::{angle_of_attack, Controls, ALPHA_SPEED_FLOOR_M_S};

/// The state of the glider in the glide plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct State {
    /// Horizontal position X (m).
    pub x_m: f64,
    /// Depth Z (m, down positive).
    pub z_m: f64,
    /// Pitch theta (rad, nose up positive).
    pub theta: f64,
    /// Body-frame velocity relative to the water (m/s).
    pub v1: f64,
    /// Body-frame velocity across the body axis (m/s).
    pub v3: f64,
    /// Pitch rate q (rad/s).
    pub q: f64,
}

impl State {
    /// At rest at (x, z) with pitch theta.
    pub fn at_rest(x_m: f64, z_m: f64, theta: f64) -> Self {
        State {
            x_m,
            z_m,
            theta,
            v1: 0.0,
            v3: 0.0,
            q: 0.0,
        }
    }
    /// Speed through the water (m/s).
    pub fn speed(&self) -> f64 {
        self.v1.hypot(self.v3)
    }
    /// Angle of attack (rad; zero near rest).
    pub fn alpha(&self) -> f64 {
        angle_of_attack(self.v1, self.v3)
    }
    /// Glide-path angle relative to the water, theta - alpha.
    pub fn glide_angle(&self) -> f64 {
        self.theta - self.alpha()
    }
    /// Velocity over ground in the tank frame (dX/dt, dZ/dt) without current.
    pub fn tank_velocity(&self) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        self.tank_velocity_at(s, c)
    }
    /// [`State::tank_velocity`] from sin(theta) and cos(theta), where the caller has them.
    fn tank_velocity_at(&self, sin_theta: f64, cos_theta: f64) -> (f64, f64) {
        (
            self.v1 * cos_theta + self.v3 * sin_theta,
            -self.v1 * sin_theta + self.v3 * cos_theta,
        )
    }
    /// The state a fraction `f` of the way from `self` to `other`.
    pub(crate) fn lerp(&self, other: &State, f: f64) -> State {
        let d = State {
            x_m: other.x_m - self.x_m,
            z_m: other.z_m - self.z_m,
            theta: other.theta - self.theta,
            v1: other.v1 - self.v1,
            v3: other.v3 - self.v3,
            q: other.q - self.q,
        };
        self.axpy(&d, f)
    }
    fn axpy(&self, k: &State, h: f64) -> State {
        State {
            x_m: self.x_m + h * k.x_m,
            z_m: self.z_m + h * k.z_m,
            theta: self.theta + h * k.theta,
            v1: self.v1 + h * k.v1,
            v3: self.v3 + h * k.v3,
            q: self.q + h * k.q,
        }
    }
}

/// The masses (m1, m3) that resist acceleration along and across the body axis: the displaced
/// water, the excess mass m0 and the added mass in that direction.
pub(crate) fn body_masses(g: &Glider, c: Controls) -> (f64, f64) {
    let b = &g.body;
    (
        b.displaced_mass_kg + c.m0_kg + b.added_mass_axial_kg,
        b.displaced_mass_kg + c.m0_kg + b.added_mass_normal_kg,
    )
}

/// (dv1/dt, dv3/dt, dq/dt) at body velocity (v1, v3), pitch rate q and pitch theta.
pub fn body_derivatives(g: &Glider, c: Controls, v1: f64, v3: f64, q: f64, theta: f64) -> [f64; 3] {
    let (st, ct) = theta.sin_cos();
    body_derivatives_at(g, c, v1, v3, q, st, ct)
}

/// [`body_derivatives`] with sin and cos of theta given. This is the integrator's hot loop (most
/// of the trajectory method's time), so the angle of attack's sine and cosine are v3 / V and
/// v1 / V rather than trigonometry of alpha, and V is one square root.
#[allow(clippy::too_many_arguments)]
fn body_derivatives_at(g: &Glider, c: Controls, v1: f64, v3: f64, q: f64, st: f64, ct: f64) -> [f64; 3] {
    let b = &g.body;
    let grav = g.env.gravity_m_s2;
    let (m1, m3) = body_masses(g, c);
    let speed = (v1 * v1 + v3 * v3).sqrt();
    // As angle_of_attack: zero near rest, where it is undefined.
    let (alpha, sa, ca) = if speed < ALPHA_SPEED_FLOOR_M_S {
        (0.0, 0.0, 1.0)
    } else {
        (v3.atan2(v1), v3 / speed, v1 / speed)
    };
    let h = g.hydro(speed, alpha);
    [
        (-m3 * v3 * q - c.m0_kg * grav * st + h.lift * sa - h.drag * ca) / m1,
        (m1 * v1 * q + c.m0_kg * grav * ct - h.lift * ca - h.drag * sa) / m3,
        (g.munk_moment(v1, v3) + h.moment + b.pitch_damping_n_m_s * q - grav * g.gravity_moment_arm_at(st, ct, c))
            / b.pitch_inertia_kg_m2,
    ]
}

/// Time derivative of the whole state, with a tank current `flow` = (u_x, u_z).
pub(crate) fn derivatives(g: &Glider, c: Controls, s: &State, flow: (f64, f64)) -> State {
    let (st, ct) = s.theta.sin_cos();
    let [dv1, dv3, dq] = body_derivatives_at(g, c, s.v1, s.v3, s.q, st, ct);
    let (dx, dz) = s.tank_velocity_at(st, ct);
    State {
        x_m: dx + flow.0,
        z_m: dz + flow.1,
        theta: s.q,
        v1: dv1,
        v3: dv3,
        q: dq,
    }
}

/// One classical fourth-order Runge-Kutta step of length `dt` with fixed controls and current.
pub fn rk4_step(g: &Glider, c: Controls, s: &State, flow: (f64, f64), dt: f64) -> State {
    let k1 = derivatives(g, c, s, flow);
    let k2 = derivatives(g, c, &s.axpy(&k1, 0.5 * dt), flow);
    let k3 = derivatives(g, c, &s.axpy(&k2, 0.5 * dt), flow);
    let k4 = derivatives(g, c, &s.axpy(&k3, dt), flow);
    State {
        x_m: s.x_m + dt / 6.0 * (k1.x_m + 2.0 * k2.x_m + 2.0 * k3.x_m + k4.x_m),
        z_m: s.z_m + dt / 6.0 * (k1.z_m + 2.0 * k2.z_m + 2.0 * k3.z_m + k4.z_m),
        theta: s.theta + dt / 6.0 * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta),
        v1: s.v1 + dt / 6.0 * (k1.v1 + 2.0 * k2.v1 + 2.0 * k3.v1 + k4.v1),
        v3: s.v3 + dt / 6.0 * (k1.v3 + 2.0 * k2.v3 + 2.0 * k3.v3 + k4.v3),
        q: s.q + dt / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q),
    }
}

/// Mechanical energy (J) of the glider and the water it carries along: kinetic energy with added
/// masses, minus the work of the net weight (-m0 g Z), plus the potential of the gravity moment.
/// Without hydrodynamic forces and damping it is conserved; otherwise it falls by the work of drag,
/// the hydrodynamic moment and damping.
pub fn energy(g: &Glider, c: Controls, s: &State) -> f64 {
    let b = &g.body;
    let grav = g.env.gravity_m_s2;
    let (m1, m3) = body_masses(g, c);
    let kinetic = 0.5 * (m1 * s.v1 * s.v1 + m3 * s.v3 * s.v3 + b.pitch_inertia_kg_m2 * s.q * s.q);
    // The gravity moment -g (A sin + B cos) derives from the potential g (B sin - A cos).
    let (st, ct) = s.theta.sin_cos();
    let (a, bc) = g.gravity_moment_coefficients(c);
    let pitch_potential = grav * (bc * st - a * ct);
    kinetic - c.m0_kg * grav * s.z_m + pitch_potential
}

/// Rate (W) at which hydrodynamic forces and damping do work: -D V + (M + K_q q) q.
pub fn dissipation_power(g: &Glider, s: &State) -> f64 {
    let h = g.hydro(s.speed(), s.alpha());
    -h.drag * s.speed() + (h.moment + g.body.pitch_damping_n_m_s * s.q) * s.q
}

/// Options of [`simulate`].
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Simulated time (s).
    pub duration_s: f64,
    /// Integration step (s).
    pub step_s: f64,
    /// Interval between output samples (s); a multiple of the step is best.
    pub output_interval_s: f64,
    /// Stop when the depth reaches this value (a tank floor), if set.
    pub max_depth_m: Option<f64>,
    /// Initial state; None releases at rest at the surface at the rest pitch.
    pub initial: Option<State>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            duration_s: 30.0,
            step_s: 0.002,
            output_interval_s: 0.05,
            max_depth_m: None,
            initial: None,
        }
    }
}

/// One output sample of a simulation.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Sample {
    /// Time from the start (s).
    pub t_s: f64,
    /// The state then.
    pub state: State,
}

/// Why a simulation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The simulated time ran out.
    Duration,
    /// The glider reached the floor (the given depth).
    MaxDepth,
    /// The glider came back to the surface.
    Surface,
}

/// Integrates from release (at rest at the surface unless `opts.initial`) with fixed controls.
pub fn simulate(g: &Glider, c: Controls, opts: &SimOptions) -> (Vec<Sample>, StopReason) {
    let mut s = opts
        .initial
        .unwrap_or_else(|| State::at_rest(0.0, 0.0, g.rest_pitch(c)));
    let steps_per_output = (opts.output_interval_s / opts.step_s).round().max(1.0) as u64;
    let total_steps = (opts.duration_s / opts.step_s).round() as u64;
    let mut out = vec![Sample { t_s: 0.0, state: s }];
    let start_depth = s.z_m;
    for i in 1..=total_steps {
        let prev = s;
        s = rk4_step(g, c, &s, (0.0, 0.0), opts.step_s);
        let t = i as f64 * opts.step_s;
        if let Some(floor) = opts.max_depth_m {
            if s.z_m >= floor {
                // End exactly on the floor, interpolating linearly within the last step.
                let f = (floor - prev.z_m) / (s.z_m - prev.z_m);
                out.push(Sample {
                    t_s: t - opts.step_s * (1.0 - f),
                    state: prev.lerp(&s, f),
                });
                return (out, StopReason::MaxDepth);
            }
        }
        if s.z_m < 0.0 && start_depth >= 0.0 && t > opts.step_s {
            out.push(Sample { t_s: t, state: s });
            return (out, StopReason::Surface);
        }
        if i % steps_per_output == 0 {
            out.push(Sample { t_s: t, state: s });
        }
    }
    (out, StopReason::Duration)
}
