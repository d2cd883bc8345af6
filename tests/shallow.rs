//! A tank like the source paper's, too shallow for any glide to settle (datasets/shallow.toml,
//! made small here: 640 x 360 at 15 frames/s, five settings of the large wing set), through
//! video: synthesis, calibration, tracking, and both identifications by `glidelab run`.

mod common;

use glidelab::campaign::Campaign;
use glidelab::model::GliderFile;
use glidelab::pipeline::{run, BatchOptions};

#[test]
fn a_shallow_tank_gives_the_coefficients_from_the_trajectories() {
    let spec = common::variant("shallow", |t| {
        let trials = "\n[[trials]]\nwing = \"large\"\nm0_kg = 0.020\nrp1_m = 0.005\nrepeats = 1\n\n[[trials]]\nwing = \
            \"large\"\nm0_kg = 0.020\nrp1_m = 0.007\nrepeats = 1\n\n[[trials]]\nwing = \"large\"\nm0_kg = 0.020\nrp1_m \
                = 0.009\nrepeats = 1\n\n[[trials]]\nwing = \"large\"\nm0_kg = 0.015\nrp1_m = 0.007\nrepeats = \
                    1\n\n[[trials]]\nwing = \"large\"\nm0_kg = 0.030\nrp1_m = 0.007\nrepeats = 1\n";
        let head = &t[..t.find("[[trials]]").unwrap()];
        head.replace("depth_m = 2.6", "depth_m = 1.5")
            .replace("programmed_depth_m = 2.0", "programmed_depth_m = 1.2")
            .replace("center_z_m = 1.25", "center_z_m = 0.75")
            .replace("origin_z_m = 0.8", "origin_z_m = 0.31")
            + trials
    });
    let dir = common::tmp().join("shallow");
    let _ = std::fs::remove_dir_all(&dir);
    let made = common::make(&spec, &dir);
    assert_eq!(made.reached_steady, 0, "no glide may settle in this tank");
    let c = Campaign::load(&dir).unwrap();
    let s = run(
        &c,
        &BatchOptions {
            out: dir.join("report"),
            threads: Some(2),
            progress: false,
            force: false,
        },
    )
    .unwrap();
    assert_eq!(s.batch.ok, 5, "{:?}", s.batch.failed);
    let w = s.wings.iter().find(|w| w.wing == "large").unwrap();
    assert!(
        w.identification.is_none(),
        "the steady method should have too few steady glides: {:?}",
        w.identification.as_ref().map(|i| i.measurements)
    );
    let id = w
        .trajectory
        .as_ref()
        .unwrap_or_else(|| panic!("trajectory method: {:?}", w.trajectory_error));
    let truth = GliderFile::load(&dir.join("truth/glider.toml")).unwrap().wings["large"].to_array();
    for (k, co) in id.coefficients.iter().enumerate() {
        let ok = match co.name.as_str() {
            "cl0" => (co.value - truth[k]).abs() < 0.01,
            "cm0" => (co.value - truth[k]).abs() < 0.001,
            _ => (co.value / truth[k] - 1.0).abs() < 0.03,
        };
        assert!(ok, "{}: {} against the truth {}", co.name, co.value, truth[k]);
        assert!(
            co.ci_low <= truth[k] && truth[k] <= co.ci_high,
            "{}: truth {} outside [{}, {}]",
            co.name,
            truth[k],
            co.ci_low,
            co.ci_high
        );
    }
    // The result is the two current models' average, each model's own beside it.
    let models = &id.trajectory.as_ref().unwrap().averaged_from;
    let currents: Vec<&str> = models.iter().map(|m| m.current.as_str()).collect();
    assert_eq!(currents, ["constant", "random"]);
    for (k, co) in id.coefficients.iter().enumerate() {
        let (a, b) = (&models[0].coefficients[k], &models[1].coefficients[k]);
        assert!((co.value - 0.5 * (a.value + b.value)).abs() <= 1e-12 * co.value.abs().max(1.0));
        assert!(
            co.se >= 0.5 * (a.value - b.value).abs() && co.se >= a.se.min(b.se),
            "{}",
            co.name
        );
    }
    // Each of the five settings is flown once, so there is nothing to delete a setting at a time:
    // each model's jackknife deletes trials.
    for m in models {
        assert!(
            m.interval_method
                .starts_with("delete-one-trial jackknife over 5 trials"),
            "{}: {}",
            m.current,
            m.interval_method
        );
    }
    // The glide plane's calibration is carried into the intervals: the batch kept the pose's
    // covariance, the result names the plane's share, and no coefficient's standard error is
    // below the plane's part of it.
    let t = id.trajectory.as_ref().unwrap();
    assert_eq!(t.plane_se.len(), id.fitted.len(), "{:?}", t.plane_se);
    for co in &id.coefficients {
        let k = id.fitted.iter().position(|n| *n == co.name).unwrap();
        assert!(
            t.plane_se[k] > 0.0 && t.plane_se[k] <= co.se,
            "{}: {} of {}",
            co.name,
            t.plane_se[k],
            co.se
        );
    }
    assert!(
        id.notes.iter().any(|n| n.starts_with("the glide plane's calibration")),
        "{:?}",
        id.notes
    );
    // The report shows both methods, the trajectory method's recommended (the only result here),
    // the two current models beside their average, and each trial against its simulation.
    let page = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(page.contains("averages the trajectory method's two models of the water"));
    assert!(page.contains("Trajectory method") && page.contains("trajectory method (recommended) [95 % interval]"));
    assert!(page.contains("Recommended: the trajectory method</strong>: the only result"));
    assert!(dir.join("report/identified/large-trajectory.toml").is_file());
}
