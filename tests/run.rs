//! End to end: synthesise a small campaign, `glidelab run` it, and check the report, the figures and
//! the identified coefficients against the truth; a second run redoes nothing and writes the same.

mod common;

use std::path::Path;
use std::process::Command;

use glidelab::campaign::Campaign;
use glidelab::identify::Method;
use glidelab::model::GliderFile;
use glidelab::pipeline::run;
use glidelab::pipeline::BatchOptions;

fn glidelab(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "glidelab {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn non_empty(p: &Path) {
    let n = std::fs::metadata(p)
        .unwrap_or_else(|_| panic!("{} is missing", p.display()))
        .len();
    assert!(n > 1000, "{} has only {n} bytes", p.display());
}

#[test]
fn a_whole_campaign_from_videos_to_coefficients_and_report() {
    let glider = std::fs::canonicalize("datasets/gliders/reference-miniature.toml").unwrap();
    let spec = common::tmp().join("e2e.toml");
    std::fs::write(
        &spec,
        std::fs::read_to_string("tests/specs/e2e.toml").unwrap().replace(
            "../../datasets/gliders/reference-miniature.toml",
            glider.to_str().unwrap(),
        ),
    )
    .unwrap();
    let dir = common::tmp().join("e2e");
    let _ = std::fs::remove_dir_all(&dir);
    common::make(&spec, &dir);
    let out = dir.join("report");
    let c = Campaign::load(&dir).unwrap();
    let opts = BatchOptions {
        out: out.clone(),
        threads: Some(2),
        progress: false,
        force: false,
    };
    let s = run(&c, &opts).unwrap();
    assert_eq!(s.batch.ok, 7);

    // Coefficients: within 5 % of the truth where the data determine them (relative standard
    // error under 10 %), and the truth inside every fitted coefficient's interval.
    let truth = GliderFile::load(&dir.join("truth/glider.toml")).unwrap();
    let large = s.wings.iter().find(|w| w.wing == "large").unwrap();
    let id = large.identification.as_ref().expect("the large wing set is identified");
    let t = truth.wings["large"].to_array();
    let mut determined = 0;
    for (i, co) in id.coefficients.iter().enumerate() {
        eprintln!(
            "{}: {:.5} [{:.5}, {:.5}], truth {}",
            co.name, co.value, co.ci_low, co.ci_high, t[i]
        );
        assert!(co.fitted);
        assert!(
            co.ci_low <= t[i] && t[i] <= co.ci_high,
            "{}: truth {} outside [{}, {}]",
            co.name,
            t[i],
            co.ci_low,
            co.ci_high
        );
        if co.se < 0.1 * co.value.abs() {
            determined += 1;
            assert!(
                (co.value / t[i] - 1.0).abs() < 0.05,
                "{} = {} against the truth {}",
                co.name,
                co.value,
                t[i]
            );
        }
    }
    assert!(
        determined >= 4,
        "the drag polar and the lift and moment slopes are determined ({determined})"
    );
    // Its plan for the next trials shows, beside its prediction, the errors the identification
    // it was made at reports.
    let plan = large
        .plan
        .as_ref()
        .unwrap_or_else(|| panic!("no plan: {:?}", large.plan_error));
    for (p, co) in plan.coefficients.iter().zip(&id.coefficients) {
        assert_eq!((p.name.as_str(), p.se_identified), (co.name.as_str(), Some(co.se)));
    }
    // The small wing set has no steady glide here: said so, not fitted.
    let small = s.wings.iter().find(|w| w.wing == "small").unwrap();
    assert!(small.identification.is_none() && small.error.as_deref().unwrap().contains("no steady glides"));

    // One recommended result per wing set: the small's is the trajectory method's alone, said so;
    // the large's comes from comparing the two; identified/glider.toml holds both recommended.
    let pick = small
        .recommended
        .as_ref()
        .expect("a recommendation for the small wing set");
    assert_eq!(pick.method, Method::Trajectory);
    assert!(
        pick.reason.contains("steady method did not identify"),
        "{}",
        pick.reason
    );
    let pick = large
        .recommended
        .as_ref()
        .expect("a recommendation for the large wing set");
    let (name, z) = pick.largest_difference.clone().expect("both methods compared");
    let limit = pick.limit.unwrap();
    eprintln!(
        "large: recommended {:?}, largest difference {name} {z:.2} (limit {limit:.2})",
        pick.method
    );
    assert_eq!(pick.method == Method::Trajectory, z <= limit);
    let all = GliderFile::load(&out.join("identified/glider.toml")).unwrap();
    for w in [large, small] {
        let recommended = w.recommended_identification().unwrap();
        let written = all.wings[&w.wing].to_array();
        for (k, co) in recommended.coefficients.iter().enumerate() {
            assert!(
                (written[k] - co.value).abs() <= 1e-9 * co.value.abs().max(1e-6),
                "{} {}",
                w.wing,
                co.name
            );
        }
    }

    // The report and every figure it shows.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let srcs: Vec<&str> = html
        .split("src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert!(srcs.len() >= 2 + 1 + 1 + 7 + 2, "{} images in the report", srcs.len());
    for s in &srcs {
        non_empty(&out.join(s));
        if s.starts_with("figures/") {
            non_empty(&out.join(s).with_extension("svg"));
        }
    }
    for f in [
        "figures/model_large.png",
        "figures/wings.png",
        "figures/scaling.png",
        "calibration/reprojection.png",
        "calibration/plane_undistorted.png",
    ] {
        assert!(srcs.contains(&f), "{f} is not in the report");
    }
    for tr in &c.trials {
        assert!(html.contains(&tr.trial_id));
        assert!(srcs.contains(&format!("trials/{}/snapshots.png", tr.trial_id).as_str()));
    }
    assert!(
        html.contains("no steady glides"),
        "the report says why the small wing set is not identified"
    );

    // The identified glider file is one that `solve` reads.
    let solved = glidelab(&[
        "--json",
        "solve",
        "--glider",
        out.join("identified/large.toml").to_str().unwrap(),
        "--wing",
        "large",
        "--m0",
        "20g",
        "--rp1",
        "6mm",
    ]);
    let v: serde_json::Value = serde_json::from_str(&solved).unwrap();
    assert!(v.to_string().contains("speed_m_s"), "{v}");

    // Again, with nothing changed: no tracking, the same report and coefficients.
    let before: Vec<Vec<u8>> = [
        "index.html",
        "identified/large.json",
        "identified/large.toml",
        "segments.csv",
        "figures/model_large.png",
    ]
    .iter()
    .map(|f| std::fs::read(out.join(f)).unwrap())
    .collect();
    let again = run(&c, &opts).unwrap();
    assert_eq!(again.batch.tracks_reused, 7);
    assert!(again.batch.calibration.reused);
    for (f, b) in [
        "index.html",
        "identified/large.json",
        "identified/large.toml",
        "segments.csv",
        "figures/model_large.png",
    ]
    .iter()
    .zip(before)
    {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            b,
            "{f} changed on a rerun with nothing changed"
        );
    }

    // `identify --method steady --campaign` reads the same tracks, logs and segments back from
    // disk and corrects the segments as `run` does: the same coefficients.
    let cli_out = common::tmp().join("e2e-identify-large.toml");
    let printed = glidelab(&[
        "--json",
        "identify",
        "--campaign",
        dir.to_str().unwrap(),
        "--tracks",
        out.to_str().unwrap(),
        "--glider",
        c.glider_path().to_str().unwrap(),
        "--wing",
        "large",
        "-o",
        cli_out.to_str().unwrap(),
    ]);
    let cli: serde_json::Value = serde_json::from_str(&printed).unwrap();
    assert!(
        cli["interval_method"]
            .as_str()
            .unwrap()
            .contains("corrected for the remaining approach"),
        "{}",
        cli["interval_method"]
    );
    for (co, c2) in id.coefficients.iter().zip(cli["coefficients"].as_array().unwrap()) {
        let v = c2["value"].as_f64().unwrap();
        assert!(
            (v - co.value).abs() <= 1e-3 * co.se,
            "{}: run {} against identify {}",
            co.name,
            co.value,
            v
        );
    }
}
