//! The command line as a user runs it.

use std::process::Command;

const G: &str = "datasets/gliders/reference-miniature.toml";

fn glidelab(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = glidelab(args);
    assert!(ok, "glidelab {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

#[test]
fn solve_json_with_units() {
    let v = json(&[
        "solve", "--glider", G, "--wing", "small", "--m0", "20g", "--rp1", "0.6cm", "--json",
    ]);
    let s = &v["solutions"][0];
    assert!((s["speed_m_s"].as_f64().unwrap() - 0.24431).abs() < 1e-5);
    assert!((s["glide_angle_deg"].as_f64().unwrap() + 36.9512).abs() < 1e-3);
    for key in [
        "alpha_deg",
        "pitch_deg",
        "horizontal_speed_m_s",
        "vertical_speed_m_s",
        "residual",
    ] {
        assert!(s[key].is_number(), "{key} missing");
    }
    assert!(v["reason"].is_null());
    let none = json(&[
        "solve", "--glider", G, "--wing", "large", "--m0", "0", "--rp1", "6mm", "--json",
    ]);
    assert_eq!(none["solutions"].as_array().unwrap().len(), 0);
    assert!(none["reason"].as_str().unwrap().contains("m0 = 0"));
}

#[test]
fn design_json_keys() {
    let v = json(&[
        "design",
        "--glider",
        "datasets/gliders/slocum-leonard-graver.toml",
        "--wing",
        "default",
        "--glide-angle",
        "-25deg",
        "--speed",
        "30cm/s",
        "--json",
    ]);
    assert!((v["m0_kg"].as_f64().unwrap() - 0.047320).abs() < 1e-5);
    assert!((v["rp1_m"].as_f64().unwrap() - 0.019831).abs() < 1e-5);
    assert!((v["alpha_deg"].as_f64().unwrap() - 2.0227).abs() < 1e-3);
    assert!((v["pitch_deg"].as_f64().unwrap() + 22.9773).abs() < 1e-3);
    let (ok, _, err) = glidelab(&[
        "design",
        "--glider",
        "datasets/gliders/slocum-leonard-graver.toml",
        "--wing",
        "default",
        "--glide-angle",
        "-5",
        "--speed",
        "0.3",
    ]);
    assert!(!ok && err.contains("no steady glide at -5.00 deg"), "{err}");
}

/// Controls the model accepts but no glider of this body could have are answered with a note.
#[test]
fn controls_outside_the_body_are_noted() {
    let notes = |v: &serde_json::Value| {
        v["notes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    // A steep fast climb needs the movable mass 174 m forward and m0 of -4.6 kg: a 0.5 m hull of
    // 3 kg with a 0.5 kg movable mass can have neither.
    let steep = json(&[
        "design",
        "--glider",
        G,
        "--wing",
        "small",
        "--glide-angle",
        "89deg",
        "--speed",
        "5",
        "--json",
    ]);
    let n = notes(&steep);
    assert_eq!(n.len(), 2, "{n:?}");
    let (rp1, m0) = (steep["rp1_m"].as_f64().unwrap(), steep["m0_kg"].as_f64().unwrap());
    assert!(
        rp1 > 0.25 && m0 < -2.5,
        "the design is beyond this body: r_p1 {rp1} m, m0 {m0} kg"
    );
    let trimmed = glidelab::units::trimmed;
    assert_eq!(
        n[0],
        format!(
            "r_p1 = {} m puts the movable mass outside the hull (half its length is 0.25 m)",
            trimmed(rp1)
        )
    );
    assert_eq!(
        n[1],
        format!(
            "m0 = {} kg would leave the glider lighter than its movable mass alone: m0 must stay \
        above -2.5 kg (its stationary mass)",
            trimmed(m0)
        )
    );
    let (ok, text, _) = glidelab(&[
        "design",
        "--glider",
        G,
        "--wing",
        "small",
        "--glide-angle",
        "89deg",
        "--speed",
        "5",
    ]);
    assert!(
        ok && text.contains(&format!("\nnote: {}\nnote: {}\n", n[0], n[1])),
        "{text}"
    );
    // The paper's design and an ordinary setting: nothing to say.
    let paper = json(&[
        "design",
        "--glider",
        "datasets/gliders/slocum-leonard-graver.toml",
        "--wing",
        "default",
        "--glide-angle",
        "-25deg",
        "--speed",
        "0.3",
        "--json",
    ]);
    assert!(notes(&paper).is_empty(), "{:?}", notes(&paper));
    assert!(notes(&json(&[
        "solve", "--glider", G, "--wing", "small", "--m0", "20g", "--rp1", "6mm", "--json"
    ]))
    .is_empty());
    // A unit typed wrong (1 m for 1 mm) is still solved, and said to be outside the hull.
    let typo = json(&[
        "solve", "--glider", G, "--wing", "small", "--m0", "20g", "--rp1", "1m", "--json",
    ]);
    assert_eq!(
        notes(&typo),
        ["r_p1 = 1 m puts the movable mass outside the hull (half its length is 0.25 m)"]
    );
}

#[test]
fn scan_keeps_controls_without_glide() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["t.csv", "t.parquet"] {
        let out = dir.path().join(name);
        let v = json(&[
            "scan",
            "--glider",
            G,
            "--wing",
            "large",
            "--m0",
            "-10g:30g:5",
            "--rp1",
            "2mm:8mm:4",
            "-o",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(v["controls"], 20);
        let df = glidelab::table::read_frame(&out).unwrap();
        assert_eq!(df.height() as u64, v["rows"].as_u64().unwrap());
        let reason = df.column("reason").unwrap().str().unwrap();
        let m0 = df.column("m0_kg").unwrap().f64().unwrap();
        let speed = df.column("speed_m_s").unwrap().f64().unwrap();
        // m0 = 0 is a row with its reason and no numbers, not dropped.
        let zero: Vec<usize> = (0..df.height()).filter(|&i| m0.get(i).unwrap().abs() < 1e-12).collect();
        assert_eq!(zero.len(), 4, "{name}");
        for i in zero {
            assert!(reason.get(i).unwrap().contains("m0 = 0"));
            assert_eq!(speed.get(i), None);
        }
        for col in [
            "rp1_m",
            "alpha_deg",
            "pitch_deg",
            "glide_angle_deg",
            "horizontal_speed_m_s",
            "vertical_speed_m_s",
            "residual",
        ] {
            assert!(df.column(col).is_ok(), "{col}");
        }
    }
}

#[test]
fn scale_table_at_scale_one_equals_solve() {
    let v = json(&[
        "scale",
        "--glider",
        G,
        "--wing",
        "large",
        "--m0",
        "20g",
        "--rp1",
        "6mm",
        "--scales",
        "0.5,1,2,4",
        "--json",
    ]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let s = json(&[
        "solve", "--glider", G, "--wing", "large", "--m0", "20g", "--rp1", "6mm", "--json",
    ]);
    assert_eq!(
        rows[1]["horizontal_speed_m_s"],
        s["solutions"][0]["horizontal_speed_m_s"]
    );
    for key in [
        "mass_kg",
        "m0_kg",
        "horizontal_speed_m_s",
        "vertical_speed_m_s",
        "cost_index_per_kg",
        "glide_ratio",
    ] {
        assert!(rows[0][key].is_number(), "{key}");
    }
}

#[test]
fn simulate_writes_the_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim.csv");
    let v = json(&[
        "simulate",
        "--glider",
        G,
        "--wing",
        "large",
        "--m0",
        "20g",
        "--rp1",
        "6mm",
        "--duration",
        "60s",
        "--max-depth",
        "1.5m",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["stop_reason"], "max_depth");
    let df = glidelab::table::read_frame(&out).unwrap();
    let names: Vec<String> = df.get_column_names().iter().map(|s| s.to_string()).collect();
    assert_eq!(
        names,
        [
            "t_s",
            "x_m",
            "z_m",
            "pitch_deg",
            "alpha_deg",
            "speed_m_s",
            "glide_angle_deg"
        ]
    );
    let z = df.column("z_m").unwrap().f64().unwrap();
    assert!((z.get(df.height() - 1).unwrap() - 1.5).abs() < 1e-9);
}

#[test]
fn bad_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(G)
        .unwrap()
        .replace("movable_mass_kg = 0.5", "movable_mass_kg = -0.5");
    std::fs::write(&bad, text).unwrap();
    let (ok, _, err) = glidelab(&[
        "solve",
        "--glider",
        bad.to_str().unwrap(),
        "--wing",
        "large",
        "--m0",
        "20g",
        "--rp1",
        "6mm",
    ]);
    assert!(!ok);
    assert!(
        err.contains("bad.toml") && err.contains("body.movable_mass_kg"),
        "{err}"
    );
    let (ok, _, err) = glidelab(&["solve", "--glider", G, "--wing", "tiny", "--m0", "20g", "--rp1", "6mm"]);
    assert!(!ok && err.contains("no wing set 'tiny'"), "{err}");
    let (ok, _, err) = glidelab(&[
        "solve", "--glider", G, "--wing", "large", "--m0", "20mm", "--rp1", "6mm",
    ]);
    assert!(!ok && err.contains("unknown unit 'mm'"), "{err}");
    let (ok, _, err) = glidelab(&[
        "solve",
        "--glider",
        "nowhere.toml",
        "--wing",
        "large",
        "--m0",
        "20g",
        "--rp1",
        "6mm",
    ]);
    assert!(!ok && err.contains("nowhere.toml"), "{err}");
    let (ok, _, err) = glidelab(&[
        "identify",
        "--method",
        "trajectory",
        "--glider",
        G,
        "--wing",
        "large",
        "-o",
        "x.toml",
    ]);
    assert!(!ok && err.contains("--campaign"), "{err}");
    let (ok, _, err) = glidelab(&["identify", "--glider", G, "--wing", "large", "-o", "x.toml"]);
    assert!(!ok && err.contains("--segments"), "{err}");
    let out = dir.path().join("x.xlsx");
    let (ok, _, err) = glidelab(&[
        "scan",
        "--glider",
        G,
        "--wing",
        "large",
        "--m0",
        "10g:20g:2",
        "--rp1",
        "5mm:6mm:2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains(".csv or .parquet") && !out.exists(), "{err}");
}

/// `glidelab plan` as a user runs it on the demo's spec: the plan's trials as CSV, the whole plan
/// as JSON and its figure beside it, a synth spec with the plan appended that `synth` accepts
/// (checked, not rendered), and clear errors for an unknown wing set, no usable setting, no
/// tank and an output path of no table format.
#[test]
fn plan_writes_its_files_and_names_bad_input() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli-plan");
    let _ = std::fs::remove_dir_all(&dir);
    let csv = dir.join("plan.csv");
    let spec_out = dir.join("demo-plan.toml");
    let base = [
        "plan",
        "--glider",
        G,
        "--wing",
        "small",
        "--spec",
        "datasets/demo.toml",
        "--m0",
        "10g:40g:8",
        "--rp1",
        "2mm:12mm:8",
        "--trials",
        "6",
    ];
    let mut args = base.to_vec();
    args.extend([
        "-o",
        csv.to_str().unwrap(),
        "--spec-out",
        spec_out.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&args);
    assert_eq!(v["trials"].as_array().unwrap().len(), 6);
    assert_eq!(v["criterion"], "a");
    for c in v["coefficients"].as_array().unwrap() {
        assert!(
            c["se_before"].is_null(),
            "no existing trials: nothing is determined before"
        );
        assert!(
            c["se_identified"].is_null(),
            "planned at the glider file's coefficients: nothing identified"
        );
        assert!(c["se_after"].as_f64().unwrap() > 0.0);
    }
    // How often one campaign agrees with the prediction within a factor 1.5: each coefficient
    // alone at least as often as all of them at once.
    let agreeing: Vec<f64> = v["agreeing_1_5"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    assert!(
        (agreeing.iter().sum::<f64>() - 1.0).abs() < 1e-9 && agreeing.len() == 7,
        "a distribution over 0 to 6 coefficients: {agreeing:?}"
    );
    let all = agreeing[6];
    let each: Vec<f64> = v["coefficients"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["within_1_5"].as_f64().unwrap())
        .collect();
    assert!(
        (0.0..=1.0).contains(&all) && each.iter().all(|w| (all..=1.0).contains(w)),
        "all {all}, each {each:?}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(rows.lines().count(), 7, "a header and 6 trials: {rows}");
    for f in ["plan.json", "plan.png", "plan.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let spec = glidelab::synth::spec::load_campaign(&spec_out).expect("synth accepts the spec with the plan");
    let added: u32 = spec.spec.trials.iter().skip(10).map(|t| t.repeats).sum();
    assert_eq!(added, 6, "the demo's 10 entries, then the plan's");
    let ids: std::collections::BTreeSet<String> = spec.spec.plan().into_iter().map(|t| t.trial_id).collect();
    assert_eq!(ids.len(), 36, "every trial id distinct");

    let mut unknown = base.to_vec();
    unknown[4] = "medium";
    let (ok, _, err) = glidelab(&unknown);
    assert!(!ok && err.contains("medium"), "{err}");
    let mut shallow = base.to_vec();
    shallow.extend(["--tank-depth", "0.8", "--turn-depth", "0.5"]);
    let (ok, _, err) = glidelab(&shallow);
    assert!(
        !ok && err.contains("no setting of the grid") && err.contains("0.8 m deep"),
        "{err}"
    );
    let (ok, _, err) = glidelab(&[
        "plan",
        "--glider",
        G,
        "--wing",
        "small",
        "--m0",
        "10g:40g:8",
        "--rp1",
        "2mm:12mm:8",
        "--trials",
        "6",
    ]);
    // The library names its parameters; the command line shows them as its flags.
    assert!(
        !ok && err.contains("the tank is unknown")
            && err.contains("(--tank-length, --tank-depth)")
            && err.contains("a synth spec (--spec)"),
        "{err}"
    );
    // An -o no table can be written at is refused before anything is written.
    let txt = dir.join("txt").join("plan.txt");
    let mut args = base.to_vec();
    args.extend(["-o", txt.to_str().unwrap()]);
    let (ok, _, err) = glidelab(&args);
    assert!(
        !ok && err.contains("plan.txt") && err.contains(".csv or .parquet"),
        "{err}"
    );
    assert!(!dir.join("txt").exists(), "nothing written");
}
