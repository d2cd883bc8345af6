//! The model against the reference vectors of docs/model.md and independent checks.

use glidelab::model::dynamics::{dissipation_power, energy, rk4_step};
use glidelab::model::{
    design, scale_glider, scaling_table, simulate, solve_full_newton, solve_steady, Controls, Glider, GliderFile,
    SimOptions, State,
};

fn glider(file: &str, wing: &str) -> Glider {
    GliderFile::load(format!("datasets/gliders/{file}.toml").as_ref())
        .unwrap()
        .glider(wing)
        .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn slocum_design_vector() {
    let g = glider("slocum-leonard-graver", "default");
    let d = design(&g, (-25f64).to_radians(), 0.3).unwrap();
    assert!(
        rel(d.alpha_rad.to_degrees(), 2.0227) < 1e-4,
        "alpha {}",
        d.alpha_rad.to_degrees()
    );
    assert!(
        rel(d.pitch_rad.to_degrees(), -22.9773) < 1e-4,
        "theta {}",
        d.pitch_rad.to_degrees()
    );
    assert!(rel(d.controls.m0_kg, 0.047320) < 1e-4, "m0 {}", d.controls.m0_kg);
    assert!(rel(d.controls.rp1_m, 0.019831) < 1e-4, "rp1 {}", d.controls.rp1_m);
    // Forward from the published (rounded) controls.
    let sol = solve_steady(
        &g,
        Controls {
            m0_kg: 0.047320,
            rp1_m: 0.019831,
        },
    );
    let s = sol.preferred().unwrap();
    assert!(rel(s.speed_m_s, 0.3) < 1e-4, "V {}", s.speed_m_s);
    assert!(
        rel(s.glide_angle_rad.to_degrees(), -25.0) < 1e-4,
        "xi {}",
        s.glide_angle_rad.to_degrees()
    );
}

#[test]
fn slocum_shallowest_glide_is_6_31_deg() {
    let g = glider("slocum-leonard-graver", "default");
    for sign in [-1.0, 1.0] {
        assert!(design(&g, sign * 6.30f64.to_radians(), 0.3).is_err());
        let d = design(&g, sign * 6.32f64.to_radians(), 0.3).unwrap();
        assert_eq!(d.controls.m0_kg > 0.0, sign < 0.0, "descending needs positive m0");
        assert!(rel(d.check.glide_angle_rad.to_degrees(), sign * 6.32) < 1e-6);
    }
    let msg = design(&g, (-5f64).to_radians(), 0.3).unwrap_err().to_string();
    assert!(msg.contains("-6.31"), "{msg}");
}

#[test]
fn reference_glider_vectors() {
    // (wing, V, alpha, theta, theta_g) at m0 = 0.02, r_p1 = 0.006
    let cases = [
        ("large", 0.20023, 3.2397, -26.6934, -29.9331),
        ("small", 0.24431, 3.5837, -33.3675, -36.9512),
    ];
    for (wing, v, alpha, theta, theta_g) in cases {
        let g = glider("reference-miniature", wing);
        let sol = solve_steady(
            &g,
            Controls {
                m0_kg: 0.02,
                rp1_m: 0.006,
            },
        );
        assert_eq!(sol.glides.len(), 1, "{wing}: {sol:?}");
        let s = sol.glides[0];
        assert!(rel(s.speed_m_s, v) < 1e-4, "{wing} V {}", s.speed_m_s);
        assert!(
            rel(s.alpha_rad.to_degrees(), alpha) < 1e-4,
            "{wing} alpha {}",
            s.alpha_rad.to_degrees()
        );
        assert!(
            rel(s.pitch_rad.to_degrees(), theta) < 1e-4,
            "{wing} theta {}",
            s.pitch_rad.to_degrees()
        );
        assert!(rel(s.glide_angle_rad.to_degrees(), theta_g) < 1e-4, "{wing}");
        assert!(s.stable);
    }
}

fn control_grid() -> Vec<Controls> {
    let mut out = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            let m0 = -0.04 + 0.01 * i as f64;
            if m0.abs() < 1e-12 {
                continue;
            }
            out.push(Controls {
                m0_kg: m0,
                rp1_m: -0.012 + 0.003 * j as f64,
            });
        }
    }
    out
}

#[test]
fn every_solution_satisfies_all_three_equations() {
    let mut count = 0;
    for file_wing in [
        ("reference-miniature", "large"),
        ("reference-miniature", "small"),
        ("slocum-leonard-graver", "default"),
    ] {
        let g = glider(file_wing.0, file_wing.1);
        for c in control_grid() {
            let c = if file_wing.0 == "slocum-leonard-graver" {
                Controls {
                    m0_kg: c.m0_kg * 10.0,
                    rp1_m: c.rp1_m * 3.0,
                }
            } else {
                c
            };
            let sol = solve_steady(&g, c);
            assert_eq!(sol.glides.is_empty(), sol.reason.is_some());
            for s in &sol.glides {
                let (v1, v3) = s.body_velocity();
                let r = g.steady_residuals(v1, v3, s.pitch_rad, c);
                assert!(r.iter().all(|x| x.abs() < 1e-9), "{file_wing:?} {c:?}: residuals {r:?}");
                assert!(s.residual < 1e-9);
                assert!(
                    (s.glide_angle_rad < 0.0) == (c.m0_kg > 0.0),
                    "{c:?}: descends iff m0 > 0"
                );
                count += 1;
            }
        }
    }
    assert!(count > 150, "only {count} solutions on the grid");
}

#[test]
fn reduced_solver_agrees_with_full_newton() {
    for wing in ["large", "small"] {
        let g = glider("reference-miniature", wing);
        let mut newton_found = 0;
        for c in control_grid() {
            let reduced = solve_steady(&g, c);
            // Newton from generic starts, knowing nothing of the reduced solution.
            let s = c.m0_kg.signum();
            for guess in [
                (0.2, s * 0.05, -s * 0.5),
                (0.1, s * 0.02, -s * 0.2),
                (0.3, s * 0.1, -s * 0.8),
            ] {
                if let Some(n) = solve_full_newton(&g, c, guess) {
                    // The model's steady glides run towards +X, upright: |theta_g| < 90 deg. Newton
                    // can also land on inverted glides flying backwards (theta_g beyond 90 deg).
                    let wrapped = (n.glide_angle_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI;
                    if n.alpha_rad.abs() >= glidelab::model::steady::ALPHA_MAX_RAD
                        || wrapped.abs() >= std::f64::consts::FRAC_PI_2
                    {
                        continue;
                    }
                    newton_found += 1;
                    let m = reduced.glides.iter().find(|r| (r.alpha_rad - n.alpha_rad).abs() < 1e-7);
                    let m = m.unwrap_or_else(|| panic!("{wing} {c:?}: Newton found {n:?}, reduced solver {reduced:?}"));
                    assert!(rel(m.speed_m_s, n.speed_m_s) < 1e-8);
                    let dtheta = (m.pitch_rad - n.pitch_rad).rem_euclid(std::f64::consts::TAU);
                    assert!(dtheta.min(std::f64::consts::TAU - dtheta) < 1e-8);
                }
            }
            // And every reduced solution is a fixed point of Newton on the full system.
            for r in &reduced.glides {
                let n = solve_full_newton(&g, c, (r.speed_m_s * 1.05, r.alpha_rad * 1.05, r.pitch_rad + 0.01))
                    .unwrap_or_else(|| panic!("{wing} {c:?}: Newton does not converge near {r:?}"));
                assert!((n.alpha_rad - r.alpha_rad).abs() < 1e-8);
            }
        }
        assert!(newton_found > 100, "{wing}: Newton converged only {newton_found} times");
    }
}

#[test]
fn glide_up_for_negative_buoyancy() {
    let g = glider("reference-miniature", "large");
    let sol = solve_steady(
        &g,
        Controls {
            m0_kg: -0.02,
            rp1_m: -0.006,
        },
    );
    let s = sol.preferred().unwrap();
    assert!(
        s.glide_angle_rad > 0.0 && s.vertical_speed_m_s() < 0.0 && s.alpha_rad < 0.0,
        "{s:?}"
    );
    let slocum = glider("slocum-leonard-graver", "default");
    let up = design(&slocum, 25f64.to_radians(), 0.3).unwrap();
    assert!(up.controls.m0_kg < 0.0 && up.controls.rp1_m < 0.0);
    // Symmetric wings, r_p3 only: the glide up mirrors the glide down.
    let down = design(&slocum, (-25f64).to_radians(), 0.3).unwrap();
    assert!(rel(up.controls.m0_kg, -down.controls.m0_kg) < 1e-12);
    assert!(rel(up.alpha_rad, -down.alpha_rad) < 1e-12);
}

#[test]
fn neutral_buoyancy_has_no_glide() {
    let g = glider("reference-miniature", "large");
    let sol = solve_steady(
        &g,
        Controls {
            m0_kg: 0.0,
            rp1_m: 0.006,
        },
    );
    assert!(sol.glides.is_empty());
    assert!(sol.reason.unwrap().contains("m0 = 0"));
}

#[test]
fn trends_of_the_paper() {
    for wing in ["large", "small"] {
        let g = glider("reference-miniature", wing);
        let pref = |m0: f64, rp1: f64| {
            *solve_steady(&g, Controls { m0_kg: m0, rp1_m: rp1 })
                .preferred()
                .unwrap()
        };
        for rp1 in [0.004, 0.006, 0.008] {
            let (a, b) = (pref(0.015, rp1), pref(0.030, rp1));
            assert!(b.speed_m_s > a.speed_m_s, "{wing}: speed rises with m0");
            assert!(
                b.glide_angle_rad > a.glide_angle_rad,
                "{wing}: the glide flattens as m0 grows (steepens as m0 falls)"
            );
        }
        for m0 in [0.015, 0.02, 0.03] {
            let (a, b) = (pref(m0, 0.004), pref(m0, 0.008));
            assert!(b.speed_m_s > a.speed_m_s, "{wing}: speed rises with r_p1");
            assert!(
                b.glide_angle_rad < a.glide_angle_rad,
                "{wing}: the glide steepens as r_p1 grows"
            );
        }
    }
    let (large, small) = (
        glider("reference-miniature", "large"),
        glider("reference-miniature", "small"),
    );
    for c in [
        Controls {
            m0_kg: 0.015,
            rp1_m: 0.004,
        },
        Controls {
            m0_kg: 0.03,
            rp1_m: 0.008,
        },
    ] {
        let l = *solve_steady(&large, c).preferred().unwrap();
        let s = *solve_steady(&small, c).preferred().unwrap();
        assert!(
            s.speed_m_s > l.speed_m_s && s.glide_angle_rad < l.glide_angle_rad,
            "small wings glide deeper and faster"
        );
    }
}

#[test]
fn long_simulation_ends_at_the_steady_glide() {
    for wing in ["large", "small"] {
        let g = glider("reference-miniature", wing);
        let c = Controls {
            m0_kg: 0.02,
            rp1_m: 0.006,
        };
        let steady = *solve_steady(&g, c).preferred().unwrap();
        let opts = SimOptions {
            duration_s: 200.0,
            output_interval_s: 1.0,
            ..Default::default()
        };
        let (samples, _) = simulate(&g, c, &opts);
        let last = samples.last().unwrap().state;
        assert!(
            rel(last.speed(), steady.speed_m_s) < 1e-6,
            "{wing}: V {} vs {}",
            last.speed(),
            steady.speed_m_s
        );
        assert!((last.glide_angle() - steady.glide_angle_rad).abs() < 1e-6);
        assert!((last.theta - steady.pitch_rad).abs() < 1e-6);
        assert!(last.q.abs() < 1e-6);
        // Geometry: the tank-frame path runs at the glide angle with speed V.
        let (dx, dz) = last.tank_velocity();
        assert!(((-dz).atan2(dx) - steady.glide_angle_rad).abs() < 1e-6);
        assert!(rel(dx.hypot(dz), steady.speed_m_s) < 1e-6);
        assert!(rel(dx, steady.horizontal_speed_m_s()) < 1e-6 && rel(dz, steady.vertical_speed_m_s()) < 1e-6);
    }
}

#[test]
fn release_transient_matches_the_reference() {
    // docs/model.md: "settles within 2 % of V and 0.5 deg of theta_g after about 16 s and 1.2 m of depth".
    let g = glider("reference-miniature", "large");
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.006,
    };
    let steady = *solve_steady(&g, c).preferred().unwrap();
    let opts = SimOptions {
        duration_s: 60.0,
        output_interval_s: 0.01,
        ..Default::default()
    };
    let (samples, _) = simulate(&g, c, &opts);
    let settled = |s: &State| {
        rel(s.speed(), steady.speed_m_s) < 0.02
            && (s.glide_angle() - steady.glide_angle_rad).abs() < 0.5f64.to_radians()
    };
    let last_unsettled = samples.iter().rposition(|s| !settled(&s.state)).unwrap();
    let at = samples[last_unsettled + 1];
    assert!((13.0..19.0).contains(&at.t_s), "settles at {} s", at.t_s);
    assert!(
        (1.0..1.4).contains(&at.state.z_m),
        "settles at depth {} m",
        at.state.z_m
    );
}

#[test]
fn energy_is_conserved_without_hydrodynamics() {
    let mut g = glider("reference-miniature", "large");
    g.wing = glidelab::model::Wing::from_array([0.0; 6]);
    g.body.pitch_damping_n_m_s = 0.0;
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.006,
    };
    let mut s = State {
        x_m: 0.0,
        z_m: 0.0,
        theta: 0.3,
        v1: 0.1,
        v3: 0.02,
        q: 0.1,
    };
    let e0 = energy(&g, c, &s);
    let mut drift: f64 = 0.0;
    for _ in 0..5000 {
        s = rk4_step(&g, c, &s, (0.0, 0.0), 0.002);
        drift = drift.max((energy(&g, c, &s) - e0).abs());
    }
    assert!(drift < 1e-9, "energy drift {drift} J");
}

#[test]
fn energy_falls_by_the_work_of_drag_and_damping() {
    let g = glider("reference-miniature", "large");
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.006,
    };
    let dt = 0.001;
    let mut s = State::at_rest(0.0, 0.0, g.rest_pitch(c));
    let e0 = energy(&g, c, &s);
    let mut work = 0.0;
    let mut p_prev = dissipation_power(&g, &s);
    for _ in 0..20000 {
        s = rk4_step(&g, c, &s, (0.0, 0.0), dt);
        let p = dissipation_power(&g, &s);
        work += 0.5 * (p + p_prev) * dt;
        p_prev = p;
    }
    let de = energy(&g, c, &s) - e0;
    assert!(de < 0.0 && work < 0.0);
    assert!(rel(de, work) < 1e-5, "energy change {de} J, dissipated work {work} J");
}

#[test]
fn integrator_is_fourth_order() {
    let g = glider("reference-miniature", "small");
    let c = Controls {
        m0_kg: 0.03,
        rp1_m: 0.008,
    };
    let run = |dt: f64| {
        let mut s = State::at_rest(0.0, 0.0, g.rest_pitch(c));
        for _ in 0..(4.0 / dt).round() as usize {
            s = rk4_step(&g, c, &s, (0.0, 0.0), dt);
        }
        s
    };
    let (a, b, c4) = (run(0.04), run(0.02), run(0.01));
    let ratio = (a.z_m - b.z_m).abs() / (b.z_m - c4.z_m).abs();
    assert!((12.0..20.0).contains(&ratio), "error ratio {ratio}, expected about 16");
}

#[test]
fn simulation_stops_at_the_floor() {
    let g = glider("reference-miniature", "large");
    let opts = SimOptions {
        duration_s: 100.0,
        max_depth_m: Some(1.5),
        ..Default::default()
    };
    let (samples, stop) = simulate(
        &g,
        Controls {
            m0_kg: 0.02,
            rp1_m: 0.006,
        },
        &opts,
    );
    assert_eq!(stop, glidelab::model::dynamics::StopReason::MaxDepth);
    assert!((samples.last().unwrap().state.z_m - 1.5).abs() < 1e-9);
    assert!(samples.windows(2).all(|w| w[1].t_s > w[0].t_s));
}

#[test]
fn scaling_follows_the_rules() {
    let g = glider("reference-miniature", "large");
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.006,
    };
    let rows = scaling_table(&g, c, &[0.5, 1.0, 2.0, 4.0], 10.0).unwrap();
    let base = rows[1];
    let solo = *solve_steady(&g, c).preferred().unwrap();
    assert_eq!(base.speed_m_s, solo.speed_m_s);
    assert_eq!(base.horizontal_speed_m_s, solo.horizontal_speed_m_s());
    assert_eq!(base.vertical_speed_m_s, solo.vertical_speed_m_s());
    for r in &rows {
        let l: f64 = r.scale;
        assert!(rel(r.mass_kg, 3.0 * l.powi(3)) < 1e-12);
        assert!(rel(r.m0_kg, 0.02 * l.powi(3)) < 1e-12);
        assert!(rel(r.speed_m_s, base.speed_m_s * l.sqrt()) < 1e-9, "speed at scale {l}");
        assert!(
            (r.glide_angle_deg - base.glide_angle_deg).abs() < 1e-8,
            "angle at scale {l}"
        );
        assert!(rel(r.cost_index_per_kg, base.cost_index_per_kg / l.powi(3)) < 1e-9);
        assert!(rel(r.glide_ratio, base.glide_ratio) < 1e-9);
        assert!(rel(r.energy_per_dive_j, 0.02 * l.powi(3) * 9.81 * 20.3) < 1e-12);
    }
    let s2 = scale_glider(&g, 2.0);
    assert_eq!(s2.body.pitch_inertia_kg_m2, 0.08 * 32.0);
    assert_eq!(s2.body.excess_mass_x_m_per_kg, -1.0);
    assert_eq!(s2.wing.cm_alpha, -1.6);
    assert_eq!(s2.wing.cl_alpha, g.wing.cl_alpha);
}
