//! Identification against measurements made from the model itself (no video): exact recovery
//! without noise, coverage of the 95 % intervals with noise, and clear failures.

use glidelab::identify::{identify, IdentifyOptions, Measurement};
use glidelab::model::{solve_steady, Controls, GliderFile, Wing};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const GLIDER: &str = "datasets/gliders/reference-miniature.toml";

/// The reference glider with the large wing set's coefficients moved off their true values, as
/// the prior a lab would start from.
fn prior_file() -> (GliderFile, Wing) {
    let mut f = GliderFile::load(std::path::Path::new(GLIDER)).unwrap();
    let truth = f.wings["large"];
    let a = truth.to_array();
    f.wings.insert(
        "large".into(),
        Wing::from_array([a[0] * 1.3, a[1] * 0.7, 0.05, a[3] * 1.2, 0.01, a[5] * 0.8]),
    );
    (f, truth)
}

/// Settings of a campaign: m0 in {15, 20, 25, 30} g, r_p1 in {5, 7, 9} mm, descents and ascents.
fn settings() -> Vec<Controls> {
    let mut c = Vec::new();
    for m0 in [0.015, 0.020, 0.025, 0.030] {
        for rp1 in [0.005, 0.007, 0.009] {
            c.push(Controls { m0_kg: m0, rp1_m: rp1 });
            c.push(Controls {
                m0_kg: -m0,
                rp1_m: -rp1,
            });
        }
    }
    c
}

/// Measurements from the true model; `noise` draws N(0, se) errors, with se of 0.5 % in speed and
/// 0.15 deg in the angles.
fn measure(truth: &Wing, controls: &[Controls], pitch: bool, rng: Option<&mut ChaCha8Rng>) -> Vec<Measurement> {
    let f = GliderFile::load(std::path::Path::new(GLIDER)).unwrap();
    let mut g = f.glider("large").unwrap();
    g.wing = *truth;
    let n = Normal::new(0.0, 1.0).unwrap();
    let mut rng = rng;
    controls
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let s = *solve_steady(&g, *c).preferred().expect("a glide at every setting");
            let (sv, sa) = (0.005 * s.speed_m_s, 0.15);
            let mut e = [0.0; 3];
            if let Some(r) = rng.as_deref_mut() {
                e = [n.sample(r), n.sample(r), n.sample(r)];
            }
            Measurement {
                id: format!("t{i}"),
                controls: *c,
                speed_m_s: s.speed_m_s + sv * e[0],
                speed_se_m_s: sv,
                glide_angle_deg: s.glide_angle_rad.to_degrees() + sa * e[1],
                glide_angle_se_deg: sa,
                pitch: pitch.then(|| (s.pitch_rad.to_degrees() + sa * e[2], sa)),
            }
        })
        .collect()
}

#[test]
fn noise_free_measurements_give_back_the_true_coefficients() {
    let (prior, truth) = prior_file();
    for pitch in [true, false] {
        let data = measure(&truth, &settings(), pitch, None);
        let id = identify(&prior, "large", &data, &IdentifyOptions::default()).unwrap();
        eprintln!(
            "pitch {pitch}: start {}, {} iterations, {:.3} s",
            id.start_method, id.iterations, id.seconds
        );
        for (c, t) in id.coefficients.iter().zip(truth.to_array()) {
            let err = (c.value - t).abs() / t.abs().max(1e-3);
            eprintln!("  {} {:.9} (truth {t}) rel {err:.1e}", c.name, c.value);
            assert!(err < 1e-6, "pitch {pitch}: {} = {} against {t}", c.name, c.value);
        }
        assert!(id.chi2_per_dof < 1e-8);
        assert_eq!(id.start_method, if pitch { "equation error" } else { "glider file" });
    }
}

#[test]
fn equation_error_alone_is_exact_without_noise() {
    let (prior, truth) = prior_file();
    let data = measure(&truth, &settings(), true, None);
    let base = prior.glider("large").unwrap();
    let a = glidelab::identify::equation_error(&base, &[0, 1, 2, 3, 4, 5], &data).unwrap();
    for (x, t) in a.iter().zip(truth.to_array()) {
        assert!((x - t).abs() < 1e-9 * t.abs().max(1.0), "{x} against {t}");
    }
}

/// Over 60 seeded campaigns with noise, how often each 95 % interval holds the truth.
#[test]
fn the_95_percent_intervals_cover_the_truth_about_95_percent_of_the_time() {
    let (prior, truth) = prior_file();
    let t = truth.to_array();
    let reps = 60;
    let (mut hits, mut total) = (0usize, 0usize);
    let mut per = [0usize; 6];
    for seed in 0..reps {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let data = measure(&truth, &settings(), seed % 2 == 0, Some(&mut rng));
        let id = identify(
            &prior,
            "large",
            &data,
            &IdentifyOptions {
                leave_one_out: false,
                ..Default::default()
            },
        )
        .unwrap();
        for (i, c) in id.coefficients.iter().enumerate() {
            let inside = c.ci_low <= t[i] && t[i] <= c.ci_high;
            hits += usize::from(inside);
            per[i] += usize::from(inside);
            total += 1;
        }
    }
    let cov = hits as f64 / total as f64;
    eprintln!(
        "coverage {:.1} % over {total} intervals; per coefficient {per:?} of {reps}",
        100.0 * cov
    );
    assert!((0.90..=0.99).contains(&cov), "coverage {:.1} %", 100.0 * cov);
}

#[test]
fn thirty_trials_and_six_coefficients_fit_in_well_under_a_second() {
    let (prior, truth) = prior_file();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let c: Vec<Controls> = settings().into_iter().cycle().take(30).collect();
    let data = measure(&truth, &c, true, Some(&mut rng));
    let id = identify(
        &prior,
        "large",
        &data,
        &IdentifyOptions {
            leave_one_out: false,
            ..Default::default()
        },
    )
    .unwrap();
    // Timing is reported here and measured properly in `cargo bench --bench scan`; no assertion on it.
    eprintln!(
        "30 trials, 6 coefficients: {:.3} s, {} iterations",
        id.seconds, id.iterations
    );
    assert_eq!(id.measurements, 30);
}

#[test]
fn the_report_names_what_the_data_cannot_support() {
    let (prior, truth) = prior_file();
    // One setting only.
    let one = measure(
        &truth,
        &[Controls {
            m0_kg: 0.02,
            rp1_m: 0.006,
        }; 3],
        true,
        None,
    );
    let e = identify(&prior, "large", &one, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("too few settings"), "{e}");
    // A single m0.
    let c: Vec<Controls> = [0.005, 0.007, 0.009]
        .iter()
        .map(|&r| Controls { m0_kg: 0.02, rp1_m: r })
        .collect();
    let same = measure(&truth, &c, true, None);
    let e = identify(&prior, "large", &same, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("same net buoyancy"), "{e}");
    // ... but the moment coefficients alone can be fitted from it.
    let id = identify(
        &prior,
        "large",
        &same,
        &IdentifyOptions {
            fit: vec![4, 5],
            ..Default::default()
        },
    )
    .unwrap();
    assert!(id.coefficients[5].fitted && !id.coefficients[0].fitted);
    // Controls where no glide exists for any candidate coefficients: the trial is named.
    let mut bad = measure(&truth, &settings(), false, None);
    bad[3].controls.rp1_m = 0.5;
    bad[3].id = "far-forward".into();
    let e = identify(&prior, "large", &bad, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("far-forward") && e.contains("no glide"), "{e}");
}

#[test]
fn without_pitch_strongly_correlated_coefficients_are_named() {
    // Without pitch, and with glides that all go one way, combinations of coefficients are far
    // better determined than the coefficients; the report says which, in words.
    let (prior, truth) = prior_file();
    let c: Vec<Controls> = settings().into_iter().filter(|c| c.m0_kg > 0.0).collect();
    let data = measure(&truth, &c, false, None);
    match identify(&prior, "large", &data, &IdentifyOptions::default()) {
        Ok(id) => {
            eprintln!("{}", glidelab::identify::describe(&id));
            assert!(
                id.undetermined.iter().any(|u| u.contains("correlated")),
                "{:?}",
                id.undetermined
            );
        }
        Err(e) => assert!(e.to_string().contains("cannot"), "{e}"),
    }
}
