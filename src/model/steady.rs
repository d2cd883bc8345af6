//! Steady glides: every solution of the three steady equations for given controls.
//!
//! The two force equations say that the hydrodynamic force balances the net weight, which fixes
//! glide angle and speed as functions of the angle of attack alone (docs/model.md). What remains is one
//! scalar equation, the pitch-moment balance f(alpha) = 0. [`solve_steady`] samples f over the
//! admissible angles, brackets every sign change and polishes each root with argmin's Brent solver.
//! Only two coefficients of f depend on the controls beyond the sign of m0, so the samples' other
//! terms are a [`MomentSamples`] that a scan computes once ([`solve_steady_sampled`]).
//! [`solve_full_newton`] is an independent check: Newton on all three equations at once.
//!
//! The glides found are the upright ones that run towards +X (|theta_g| < 90 deg, lift on the side
//! that the sign of m0 asks for), with |alpha| < 45 deg. The full equations also admit inverted
//! glides flying backwards; those are neither searched nor reported.

use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentRoot;
use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::Serialize;

use super::glider::Glider;
use super::physics::Controls;

/// The largest angle of attack searched: the quadratic drag polar means nothing beyond it.
pub const ALPHA_MAX_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Sampling step of the bracketing search.
const ALPHA_STEP_RAD: f64 = std::f64::consts::PI / 180.0;

/// One steady glide.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyGlide {
    /// Total speed V (m/s).
    pub speed_m_s: f64,
    /// Angle of attack alpha (rad).
    pub alpha_rad: f64,
    /// Pitch theta, nose up positive (rad).
    pub pitch_rad: f64,
    /// Glide-path angle theta_g = theta - alpha, negative when descending (rad).
    pub glide_angle_rad: f64,
    /// Largest absolute residual of the three steady equations (N and N m).
    pub residual: f64,
    /// Whether small disturbances die out (all eigenvalues of the linearised dynamics in the left half-plane).
    pub stable: bool,
}

impl SteadyGlide {
    /// The horizontal speed V cos(theta_g) (m/s).
    pub fn horizontal_speed_m_s(&self) -> f64 {
        self.speed_m_s * self.glide_angle_rad.cos()
    }
    /// Positive when descending.
    pub fn vertical_speed_m_s(&self) -> f64 {
        -self.speed_m_s * self.glide_angle_rad.sin()
    }
    /// Body-frame velocity (v1, v3).
    pub fn body_velocity(&self) -> (f64, f64) {
        let (s, c) = self.alpha_rad.sin_cos();
        (self.speed_m_s * c, self.speed_m_s * s)
    }
}

/// All steady glides for one pair of controls, or the reason there is none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadySolution {
    /// Every steady glide found, in order of angle of attack.
    pub glides: Vec<SteadyGlide>,
    /// Why there is none, where there is none.
    pub reason: Option<String>,
}

impl SteadySolution {
    /// The glide a real vehicle would settle into: the stable one with the smallest angle of attack,
    /// else the one with the smallest angle of attack.
    pub fn preferred(&self) -> Option<&SteadyGlide> {
        let key = |g: &&SteadyGlide| (!g.stable, g.alpha_rad.abs().to_bits());
        self.glides.iter().min_by_key(key)
    }
}

/// Glide angle and speed implied by the force balance at angle of attack `alpha`, or None where
/// the lift points the wrong way for the sign of m0.
fn force_balance(g: &Glider, m0: f64, alpha: f64) -> Option<(f64, f64)> {
    let s = m0.signum();
    let (cd, cl) = (g.wing.cd(alpha), g.wing.cl(alpha));
    if s * cl <= 0.0 {
        return None;
    }
    let glide_angle = (-s * cd).atan2(s * cl);
    let q = m0.abs() * g.env.gravity_m_s2 / cd.hypot(cl);
    Some((glide_angle, (q / g.half_rho_s()).sqrt()))
}

/// The parts of the reduced pitch-moment equation at a force-balanced glide that do not depend on
/// the controls beyond the sign s of m0: with the force balance, the moment is
/// f(alpha) = |m0| P(alpha) - g (A sin(theta) + B cos(theta)), where P = g (C_M + (m_f3 - m_f1)
/// cos(alpha) sin(alpha) / (0.5 rho S)) / H, sin(theta) and cos(theta) follow from theta = theta_g +
/// alpha with sin and cos of theta_g equal to -s C_D / H and s C_L / H (H = hypot(C_D, C_L)), and
/// only A and B (the gravity-moment coefficients) depend on the controls. Returns [P, sin(theta),
/// cos(theta)], or None where the lift points the wrong way for s.
fn moment_terms(g: &Glider, s: f64, alpha: f64) -> Option<[f64; 3]> {
    let (cd, cl) = (g.wing.cd(alpha), g.wing.cl(alpha));
    if s * cl <= 0.0 {
        return None;
    }
    let h = cd.hypot(cl);
    let (sa, ca) = alpha.sin_cos();
    let (sg, cg) = (-s * cd / h, s * cl / h);
    let p = g.env.gravity_m_s2 * (g.wing.cm(alpha) + g.munk_moment(ca, sa) / g.half_rho_s()) / h;
    Some([p, sg * ca + cg * sa, cg * ca - sg * sa])
}

/// The moment equation f(alpha) for controls `c` from its [`moment_terms`].
fn moment_from_terms(g: &Glider, c: Controls, [p, st, ct]: [f64; 3]) -> f64 {
    c.m0_kg.abs() * p - g.env.gravity_m_s2 * g.gravity_moment_arm_at(st, ct, c)
}

/// The reduced pitch-moment equation f(alpha) at a force-balanced glide, or None where the lift
/// points the wrong way for the sign of m0.
fn moment_balance(g: &Glider, c: Controls, alpha: f64) -> Option<f64> {
    moment_terms(g, c.m0_kg.signum(), alpha).map(|t| moment_from_terms(g, c, t))
}

/// The moment equation's `moment_terms` on the bracketing search's angles, for one glider and
/// one sign of m0: every control pair of that sign shares them, so a scan computes them once and
/// each pair's samples cost a multiply-add each ([`solve_steady_sampled`]).
#[derive(Debug, Clone)]
pub struct MomentSamples {
    sign: f64,
    alphas: Vec<f64>,
    terms: Vec<Option<[f64; 3]>>,
}

impl MomentSamples {
    /// The samples over [-ALPHA_MAX, ALPHA_MAX] for controls whose m0 has the sign of `sign`,
    /// plus the two sides of the lift's zero, where the admissible interval begins.
    pub fn new(g: &Glider, sign: f64) -> MomentSamples {
        let n = (2.0 * ALPHA_MAX_RAD / ALPHA_STEP_RAD).round() as usize;
        let mut alphas: Vec<f64> = (0..=n).map(|i| -ALPHA_MAX_RAD + i as f64 * ALPHA_STEP_RAD).collect();
        if g.wing.cl_alpha != 0.0 {
            let zero_lift = -g.wing.cl0 / g.wing.cl_alpha;
            if zero_lift.abs() < ALPHA_MAX_RAD {
                let eps = 1e-9 * (1.0 + zero_lift.abs());
                alphas.extend([zero_lift - eps, zero_lift + eps]);
                alphas.sort_by(f64::total_cmp);
            }
        }
        let sign = sign.signum();
        let terms = alphas.iter().map(|&a| moment_terms(g, sign, a)).collect();
        MomentSamples { sign, alphas, terms }
    }
}

struct MomentEquation<'a> {
    glider: &'a Glider,
    controls: Controls,
}

impl CostFunction for MomentEquation<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, alpha: &f64) -> Result<f64, argmin::core::Error> {
        moment_balance(self.glider, self.controls, *alpha)
            .ok_or_else(|| argmin::core::Error::msg("angle of attack outside the admissible range"))
    }
}

fn polish_root(g: &Glider, c: Controls, lo: f64, hi: f64) -> Option<f64> {
    let problem = MomentEquation { glider: g, controls: c };
    let solver = BrentRoot::new(lo, hi, 1e-14);
    let res = Executor::new(problem, solver)
        .configure(|s| s.max_iters(200))
        .timer(false)
        .run()
        .ok()?;
    res.state.best_param.or(res.state.param)
}

/// Builds the glide at a root alpha of the moment equation, with residuals and stability.
pub(crate) fn glide_at(g: &Glider, c: Controls, alpha: f64) -> Option<SteadyGlide> {
    let (glide_angle, speed) = force_balance(g, c.m0_kg, alpha)?;
    let pitch = glide_angle + alpha;
    let (v1, v3) = (speed * alpha.cos(), speed * alpha.sin());
    let r = g.steady_residuals(v1, v3, pitch, c);
    let residual = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let stable = is_stable(g, c, v1, v3, pitch);
    Some(SteadyGlide {
        speed_m_s: speed,
        alpha_rad: alpha,
        pitch_rad: pitch,
        glide_angle_rad: glide_angle,
        residual,
        stable,
    })
}

/// Every steady glide for controls `c`, sorted by angle of attack.
///
/// ```
/// use glidelab::model::{GliderFile, Controls, solve_steady};
/// let file = GliderFile::load("datasets/gliders/reference-miniature.toml".as_ref()).unwrap();
/// let g = file.glider("large").unwrap();
/// let sol = solve_steady(&g, Controls { m0_kg: 0.02, rp1_m: 0.006 });
/// let glide = sol.preferred().unwrap();
/// assert!((glide.speed_m_s - 0.20023).abs() < 1e-4);
/// ```
pub fn solve_steady(g: &Glider, c: Controls) -> SteadySolution {
    solve_steady_sampled(g, c, &MomentSamples::new(g, c.m0_kg))
}

/// [`solve_steady`] with the moment equation's samples given: `samples` must be this glider's for
/// the sign of `c.m0_kg` (a scan makes them once per sign).
pub fn solve_steady_sampled(g: &Glider, c: Controls, samples: &MomentSamples) -> SteadySolution {
    let none = |reason: String| SteadySolution {
        glides: vec![],
        reason: Some(reason),
    };
    if !(c.m0_kg.is_finite() && c.rp1_m.is_finite()) {
        return none(format!(
            "controls must be finite numbers (m0 = {}, r_p1 = {})",
            c.m0_kg, c.rp1_m
        ));
    }
    if c.m0_kg == 0.0 {
        return none("m0 = 0: a neutrally buoyant glider has no steady glide (V = 0)".into());
    }
    debug_assert_eq!(samples.sign, c.m0_kg.signum(), "moment samples of the other sign of m0");
    let mut values: Vec<Option<f64>> = samples
        .terms
        .iter()
        .map(|t| t.map(|t| moment_from_terms(g, c, t)))
        .collect();
    let mut samples = std::borrow::Cow::Borrowed(&samples.alphas);
    // Two roots closer than the step show as an extremum of f that stays near zero without a sign
    // change: sample such places eight times finer.
    let mut extra = Vec::new();
    for i in 1..samples.len() - 1 {
        if let (Some(a), Some(b), Some(d)) = (values[i - 1], values[i], values[i + 1]) {
            let extremum = (b - a) * (d - b) < 0.0;
            if extremum && a * b > 0.0 && b * d > 0.0 && b.abs() < (b - a).abs() + (d - b).abs() {
                extra.extend(
                    (1..16)
                        .filter(|k| k % 8 != 0)
                        .map(|k| samples[i - 1] + k as f64 * ALPHA_STEP_RAD / 8.0),
                );
            }
        }
    }
    if !extra.is_empty() {
        let alphas = samples.to_mut();
        alphas.extend(extra);
        alphas.sort_by(f64::total_cmp);
        values = alphas.iter().map(|&a| moment_balance(g, c, a)).collect();
    }
    if values.iter().all(Option::is_none) {
        let dir = if c.m0_kg > 0.0 { "positive" } else { "negative" };
        return none(format!(
            "the wing gives no {dir} lift for |alpha| < {:.0} deg, so it cannot glide {} with m0 = {} kg",
            ALPHA_MAX_RAD.to_degrees(),
            if c.m0_kg > 0.0 { "down" } else { "up" },
            c.m0_kg
        ));
    }
    let mut roots = Vec::new();
    for i in 0..samples.len() - 1 {
        let (Some(fa), Some(fb)) = (values[i], values[i + 1]) else {
            continue;
        };
        if fa == 0.0 {
            roots.push(samples[i]);
        } else if fa * fb < 0.0 {
            if let Some(r) = polish_root(g, c, samples[i], samples[i + 1]) {
                roots.push(r);
            }
        }
    }
    if let (Some(Some(f)), Some(&a)) = (values.last(), samples.last()) {
        if *f == 0.0 {
            roots.push(a);
        }
    }
    let glides: Vec<SteadyGlide> = roots.into_iter().filter_map(|a| glide_at(g, c, a)).collect();
    if glides.is_empty() {
        let admissible: Vec<f64> = samples
            .iter()
            .zip(&values)
            .filter(|(_, v)| v.is_some())
            .map(|(a, _)| *a)
            .collect();
        let positive = values.iter().flatten().all(|&v| v > 0.0);
        return none(format!(
            "the pitch moment never balances for alpha in [{:.1}, {:.1}] deg: it stays {} there \
             (move the mass {} or change m0)",
            admissible[0].to_degrees(),
            admissible[admissible.len() - 1].to_degrees(),
            if positive { "nose-up" } else { "nose-down" },
            if positive { "forward" } else { "aft" },
        ));
    }
    SteadySolution { glides, reason: None }
}

/// Right-hand side of the body dynamics (v1, v3, q, theta) for the stability analysis.
fn body_rates(g: &Glider, c: Controls, x: &[f64; 4]) -> [f64; 4] {
    let d = super::dynamics::body_derivatives(g, c, x[0], x[1], x[2], x[3]);
    [d[0], d[1], d[2], x[2]]
}

/// Linear stability of the steady glide at (v1, v3, theta): eigenvalues of the finite-difference
/// Jacobian of the dynamics with respect to (v1, v3, q, theta).
pub fn is_stable(g: &Glider, c: Controls, v1: f64, v3: f64, theta: f64) -> bool {
    let x0 = [v1, v3, 0.0, theta];
    let mut jac = Matrix4::<f64>::zeros();
    for j in 0..4 {
        let h = 1e-6 * (1.0 + x0[j].abs());
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (body_rates(g, c, &xp), body_rates(g, c, &xm));
        for i in 0..4 {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    hurwitz_stable(&jac)
}

/// Whether every eigenvalue of `a` has a negative real part, by the Routh-Hurwitz conditions on its
/// characteristic polynomial s^4 + c3 s^3 + c2 s^2 + c1 s + c0 (coefficients from the traces of the
/// powers of `a`, Newton's identities); cheaper than an eigen-decomposition in the solver's loop.
pub(crate) fn hurwitz_stable(a: &Matrix4<f64>) -> bool {
    let a2 = a * a;
    let a3 = a2 * a;
    let (t1, t2, t3) = (a.trace(), a2.trace(), a3.trace());
    let c3 = -t1;
    let c2 = 0.5 * (t1 * t1 - t2);
    let c1 = -(t1 * t1 * t1 - 3.0 * t1 * t2 + 2.0 * t3) / 6.0;
    let c0 = a.determinant();
    c3 > 0.0 && c0 > 0.0 && c3 * c2 - c1 > 0.0 && (c3 * c2 - c1) * c1 - c3 * c3 * c0 > 0.0
}

/// Newton's method on all three steady equations in (V, alpha, theta) from `guess`; an independent
/// check of [`solve_steady`]. Returns the glide if it converges to residuals below 1e-10.
pub fn solve_full_newton(g: &Glider, c: Controls, guess: (f64, f64, f64)) -> Option<SteadyGlide> {
    let res = |x: &Vector3<f64>| {
        let (v1, v3) = (x[0] * x[1].cos(), x[0] * x[1].sin());
        Vector3::from(g.steady_residuals(v1, v3, x[2], c))
    };
    let mut x = Vector3::new(guess.0, guess.1, guess.2);
    for _ in 0..100 {
        let r = res(&x);
        if r.amax() < 1e-11 {
            break;
        }
        let mut jac = Matrix3::zeros();
        for j in 0..3 {
            let h = 1e-7 * (1.0 + x[j].abs());
            let mut xp = x;
            let mut xm = x;
            xp[j] += h;
            xm[j] -= h;
            jac.set_column(j, &((res(&xp) - res(&xm)) / (2.0 * h)));
        }
        let step = jac.lu().solve(&(-r))?;
        // Backtracking keeps the speed positive and the residual falling.
        let mut t = 1.0;
        let accepted = loop {
            let trial = x + step * t;
            if trial[0] > 0.0 && res(&trial).norm() < r.norm() {
                break Some(trial);
            }
            t *= 0.5;
            if t < 1e-8 {
                break None;
            }
        };
        match accepted {
            Some(next) => x = next,
            None => break, // no further progress: the final check below decides
        }
    }
    let (v1, v3) = (x[0] * x[1].cos(), x[0] * x[1].sin());
    let r = g.steady_residuals(v1, v3, x[2], c);
    let residual = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if residual > 1e-10 || x[1].abs() > std::f64::consts::PI {
        return None;
    }
    Some(SteadyGlide {
        speed_m_s: x[0],
        alpha_rad: x[1],
        pitch_rad: x[2],
        glide_angle_rad: x[2] - x[1],
        residual,
        stable: is_stable(g, c, v1, v3, x[2]),
    })
}

/// A steady glide as users see it (degrees), the record of `solve --json` and of `scan` tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GlideRecord {
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// Angle of attack (deg).
    pub alpha_deg: f64,
    /// Pitch (deg).
    pub pitch_deg: f64,
    /// Glide angle (deg; negative descending).
    pub glide_angle_deg: f64,
    /// Horizontal speed (m/s).
    pub horizontal_speed_m_s: f64,
    /// Vertical speed (m/s, down positive).
    pub vertical_speed_m_s: f64,
    /// The largest residual of the three steady equations (N, N m).
    pub residual: f64,
    /// Whether small disturbances die out.
    pub stable: bool,
}

impl From<&SteadyGlide> for GlideRecord {
    fn from(g: &SteadyGlide) -> Self {
        GlideRecord {
            speed_m_s: g.speed_m_s,
            alpha_deg: g.alpha_rad.to_degrees(),
            pitch_deg: g.pitch_rad.to_degrees(),
            glide_angle_deg: g.glide_angle_rad.to_degrees(),
            horizontal_speed_m_s: g.horizontal_speed_m_s(),
            vertical_speed_m_s: g.vertical_speed_m_s(),
            residual: g.residual,
            stable: g.stable,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hurwitz_agrees_with_eigenvalues() {
        // Random matrices: the Routh-Hurwitz verdict must equal the eigenvalues' (nalgebra's Schur).
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.5
        };
        let (mut stable, mut unstable) = (0, 0);
        for _ in 0..2000 {
            let m = Matrix4::from_fn(|_, _| next());
            let by_eig = m.complex_eigenvalues().iter().all(|e| e.re < 0.0);
            assert_eq!(hurwitz_stable(&m), by_eig, "{m}");
            if by_eig {
                stable += 1
            } else {
                unstable += 1
            }
        }
        assert!(stable > 50 && unstable > 50, "{stable} stable, {unstable} unstable");
    }
}
