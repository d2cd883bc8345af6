//! `glidelab flight` on real dives, against the peers' own results (tests/data/*/REFERENCE.md):
//! gliderflight's steady and dynamic fits of the Slocum "comet", its ADCP's speed through the
//! water, and the Seaglider basestation's flight model of sg542. Then bad input: each must give an
//! error naming the file and what is wrong, or leave the bad dive out and fit the rest.

mod common;

use std::path::{Path, PathBuf};

use glidelab::flight::fit::{FitOptions, Weighting};
use glidelab::flight::fly::ModelKind;
use glidelab::flight::mask::{DepthLimit, MaskOptions};
use glidelab::flight::{flight, parse_parameters, FlightOutcome, FlightRequest};
use glidelab::model::FlightGlider;

const SLOCUM: &str = "tests/data/slocum-comet";
const SLOCUM_GLIDER: &str = "datasets/flight/slocum-comet.toml";
const SEAGLIDER: &str = "tests/data/seaglider-sg542";
/// gliderflight's lift slope from the wing's planform (aspect ratio 7, sweep 43 deg), to which its
/// fitted hull lift `ah` adds (REFERENCE.md).
const AW: f64 = 3.73426983728473;

fn request(inputs: &[&str], glider: Option<&str>, fit: &str) -> FlightRequest {
    let parameters = parse_parameters(fit).unwrap();
    FlightRequest {
        inputs: inputs.iter().map(PathBuf::from).collect(),
        glider: glider.map(PathBuf::from),
        columns: None,
        wing: None,
        reference_density: None,
        buoyancy: None,
        fit: FitOptions {
            parameters,
            kind: ModelKind::Steady,
            weighting: Weighting::Noise,
            use_speed: false,
        },
        masks: MaskOptions::default(),
    }
}

/// gliderflight's example settings on the comet: 10 to 35 dbar, no bottom mask (REFERENCE.md).
fn slocum(fit: &str) -> FlightRequest {
    let mut r = request(&[SLOCUM], Some(SLOCUM_GLIDER), fit);
    r.masks.min_depth = DepthLimit::parse("10dbar").unwrap();
    r.masks.max_depth = Some(DepthLimit::parse("35dbar").unwrap());
    r.masks.above_bottom = DepthLimit::parse("0").unwrap();
    r
}

fn value(out: &FlightOutcome, name: &str) -> f64 {
    let e = out.report.parameters.iter().find(|e| e.name == name).unwrap();
    if e.fitted {
        assert!(e.se.is_finite() && e.se > 0.0, "{name}: se {}", e.se);
        assert!(e.ci_low < e.value && e.value < e.ci_high, "{name}: {e:?}");
    }
    e.value
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn slocum_steady_matches_gliderflight_and_the_adcp() {
    let out = flight(&slocum("cd0,mass")).unwrap();
    let (cd0, mass) = (value(&out, "cd0"), value(&out, "mass"));
    println!("cd0 {cd0} mass {mass} {:?}", out.report.fit);
    // gliderflight 1.2.0's steady fit: Cd0 0.149623, mg 70.102804 kg.
    assert!(relative(cd0, 0.149623) < 1e-3, "cd0 {cd0}");
    assert!((mass - 70.102804).abs() < 0.005, "mass {mass}");
    // The speed through the water against the ADCP, on the samples that have it: gliderflight's
    // own RMS is 0.0283 m/s.
    let f = &out.report.fit;
    assert!(f.speed_samples > 3000, "{} ADCP samples", f.speed_samples);
    assert!(f.speed_rms_m_s.unwrap() <= 0.0284, "{:?}", f.speed_rms_m_s);
    assert_eq!(f.jackknife_dives, 18);
    assert!(out.report.left_out.is_empty(), "{:?}", out.report.left_out);
}

/// gliderflight's combined cost (its weights 0.5 and 0.5 on the squared errors of the depth rate
/// and of the ADCP speed, over the samples that have both) at a glider, fitting nothing.
fn combined_cost(g: &FlightGlider) -> f64 {
    let dir = common::tmp().join("flight-combined-cost");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("glider.toml");
    std::fs::write(&file, toml::to_string(g).unwrap()).unwrap();
    let mut r = slocum("none");
    r.glider = Some(file);
    let out = flight(&r).unwrap();
    let both: Vec<(f64, f64)> = out
        .rows
        .iter()
        .filter(|s| s.mask == "used")
        .filter_map(|s| {
            let dw = s.vertical_model_m_s - s.vertical_measured_m_s;
            s.speed_measured_m_s.map(|m| (dw, s.speed_m_s - m))
        })
        .collect();
    both.iter().map(|(a, b)| 0.5 * a * a + 0.5 * b * b).sum::<f64>() / both.len() as f64
}

#[test]
fn slocum_with_lift_reaches_the_combined_costs_minimum() {
    let mut r = slocum("cd0,mass,cl_alpha");
    r.fit.use_speed = true;
    r.fit.weighting = Weighting::Equal;
    let out = flight(&r).unwrap();
    let (cd0, mass, ah) = (value(&out, "cd0"), value(&out, "mass"), value(&out, "cl_alpha") - AW);
    println!("cd0 {cd0} mass {mass} ah {ah}");
    // gliderflight 1.2.0's own minimiser, run to convergence (Nelder-Mead, xtol 1e-9, ftol 1e-14:
    // benches/flight_vs_gliderflight.sh): Cd0 0.170970, mg 70.126752 kg, ah 3.292313.
    assert!(relative(cd0, 0.170970) < 2e-3, "cd0 {cd0}");
    assert!((mass - 70.126752).abs() < 0.005, "mass {mass}");
    assert!(relative(ah, 3.292313) < 2e-3, "ah {ah}");
    // REFERENCE.md's combined result (0.14955, 70.0934, 3.971) is where scipy's fmin stops at its
    // default tolerances: the same cost is higher there than at the minimum found here.
    let mut g = out.report.glider;
    let here = combined_cost(&g);
    (g.wing.cd0, g.hull.mass_kg, g.wing.cl_alpha) = (0.14955, 70.0934, AW + 3.971);
    let reference = combined_cost(&g);
    println!("combined cost here {here:.8}, at REFERENCE.md's {reference:.8}");
    assert!(reference > 1.01 * here, "{reference} vs {here}");
}

#[test]
fn slocum_with_lift_on_glidelabs_own_weights_gives_intervals() {
    let mut r = slocum("cd0,mass,cl_alpha");
    r.fit.use_speed = true;
    let out = flight(&r).unwrap();
    let (cd0, mass, cl) = (value(&out, "cd0"), value(&out, "mass"), value(&out, "cl_alpha"));
    println!("cd0 {cd0} mass {mass} cl_alpha {cl}: {:?}", out.report.parameters);
    // Each measurement over its own noise: between the depth-rate-only fit and the equal weights'.
    assert!((0.149..0.172).contains(&cd0), "cd0 {cd0}");
    assert!((70.09..70.13).contains(&mass), "mass {mass}");
    assert!((6.0..7.6).contains(&cl), "cl_alpha {cl}");
    assert!(out.report.fit.speed_rms_m_s.unwrap() <= 0.0283);
    assert!(out.report.undetermined.is_empty(), "{:?}", out.report.undetermined);
}

#[test]
fn slocum_dynamic_matches_gliderflight() {
    let mut r = slocum("cd0,mass");
    r.fit.kind = ModelKind::Dynamic { step_s: 1.0 };
    let out = flight(&r).unwrap();
    let (cd0, mass) = (value(&out, "cd0"), value(&out, "mass"));
    println!("dynamic cd0 {cd0} mass {mass} {:?}", out.report.fit);
    // gliderflight 1.2.0's dynamic fit with k1 0.2, k2 0.98: Cd0 0.15559, mg 70.1008 kg.
    assert!(relative(cd0, 0.15559) < 0.01, "cd0 {cd0}");
    assert!((mass - 70.1008).abs() < 0.01, "mass {mass}");
    assert!(out.report.fit.speed_rms_m_s.unwrap() <= 0.0290);
}

/// REFERENCE.md's samples: deeper than 20 m, 20 m above each dive's bottom, turns kept.
fn seaglider(fit: &str) -> FlightRequest {
    let mut r = request(&[SEAGLIDER], None, fit);
    r.masks.min_depth = DepthLimit::parse("20").unwrap();
    r.masks.above_bottom = DepthLimit::parse("20").unwrap();
    r.masks.min_pitch_rad = 0.0;
    r.masks.turns = false;
    r
}

#[test]
fn seaglider_constants_reproduce_the_basestations_speed() {
    let mut r = seaglider("none");
    r.buoyancy = Some(glidelab::flight::fly::BuoyancySource::Logged);
    let out = flight(&r).unwrap();
    let f = &out.report.fit;
    println!("{f:?}");
    // The peer's own model of the file's `speed`: median |difference| 0.043 cm/s.
    assert!(
        f.peer_speed_median_abs_m_s.unwrap() <= 0.001,
        "{:?}",
        f.peer_speed_median_abs_m_s
    );
    // The onboard constants' RMS on REFERENCE.md's samples: 0.0336 m/s, bias +0.0219.
    assert!(
        (f.vertical_rms_m_s - 0.0336).abs() < 0.0005,
        "rms {}",
        f.vertical_rms_m_s
    );
    assert!(
        (f.vertical_bias_m_s - 0.0219).abs() < 0.0005,
        "bias {}",
        f.vertical_bias_m_s
    );
    assert_eq!(out.report.dives.len(), 14);
}

#[test]
fn seaglider_fitted_halves_the_vertical_error_with_intervals() {
    let out = flight(&seaglider("cd0,cl_alpha,volume_bias,compressibility")).unwrap();
    let f = &out.report.fit;
    println!("{f:?} {:?}", out.report.seaglider);
    assert!(f.vertical_rms_m_s < 0.02, "rms {}", f.vertical_rms_m_s);
    assert!(f.vertical_bias_m_s.abs() < 0.002, "bias {}", f.vertical_bias_m_s);
    let c = value(&out, "compressibility");
    // The basestation's own hull compressibility is 4.18e-10 /Pa.
    assert!((3.5e-10..4.8e-10).contains(&c), "compressibility {c}");
    assert_eq!(out.report.volume_biases.len(), 14);
    for b in &out.report.volume_biases {
        assert!(b.ci_low_m3 < b.value_m3 && b.value_m3 < b.ci_high_m3, "{b:?}");
    }
    let hd = out
        .report
        .seaglider
        .as_ref()
        .expect("the fitted wing as Seaglider constants");
    println!("{hd:?}");
    // Without a measured speed, lift is said to be undetermined.
    assert!(
        out.report.undetermined.iter().any(|u| u.contains("cl_alpha")),
        "{:?}",
        out.report.undetermined
    );
}

// ----- Bad input ----------------------------------------------------------------------------

fn scratch(name: &str) -> PathBuf {
    let d = common::tmp().join("flight-bad").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The Seaglider's dive files, in name order.
fn seaglider_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(SEAGLIDER)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "nc"))
        .collect();
    files.sort();
    files
}

fn error_of(r: &FlightRequest) -> String {
    match flight(r) {
        Ok(_) => panic!("{:?} was read without an error", r.inputs),
        Err(e) => {
            let text = format!("{e}");
            println!("{text}");
            text
        }
    }
}

/// A .npy of another layout (three rows), and one that is not NumPy at all.
#[test]
fn npy_of_another_layout_is_named() {
    let d = scratch("npy");
    let bad = d.join("three_rows.npy");
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }";
    let pad = 64 - (10 + header.len() + 1) % 64;
    let header = format!("{header}{}\n", " ".repeat(pad));
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for k in 0..12 {
        bytes.extend_from_slice(&(k as f64).to_le_bytes());
    }
    std::fs::write(&bad, bytes).unwrap();
    let e = error_of(&request(&[bad.to_str().unwrap()], Some(SLOCUM_GLIDER), "cd0"));
    assert!(e.contains("three_rows.npy") && e.contains("shape [3, 4]"), "{e}");
    let text = d.join("text.npy");
    std::fs::write(&text, "time,pressure\n1,2\n").unwrap();
    let e = error_of(&request(&[text.to_str().unwrap()], Some(SLOCUM_GLIDER), "cd0"));
    assert!(e.contains("text.npy") && e.contains("not a NumPy"), "{e}");
}

/// A Seaglider file without its pitch: copied with every variable but `eng_pitchAng`.
#[test]
fn netcdf_without_a_variable_is_named() {
    let d = scratch("netcdf");
    let source = seaglider_files()[0].clone();
    let bad = d.join("no_pitch.nc");
    copy_without(&source, &bad, "eng_pitchAng");
    let e = error_of(&request(&[bad.to_str().unwrap()], None, "cd0"));
    assert!(e.contains("no_pitch.nc") && e.contains("eng_pitchAng"), "{e}");
}

/// The same dive as netCDF-4 (HDF5) reads as the basestation's netCDF-3 does.
#[test]
fn netcdf_4_reads_as_netcdf_3() {
    let d = scratch("netcdf4");
    let source = seaglider_files()[0].clone();
    let copy = d.join("dive.nc");
    copy_without(&source, &copy, "");
    let fly = |p: &Path| {
        let mut r = request(&[p.to_str().unwrap()], None, "none");
        r.buoyancy = Some(glidelab::flight::fly::BuoyancySource::Logged);
        flight(&r).unwrap().report.fit
    };
    let (three, four) = (fly(&source), fly(&copy));
    assert!(three.samples_used > 500);
    assert_eq!(three.samples_used, four.samples_used);
    assert!((three.vertical_rms_m_s - four.vertical_rms_m_s).abs() < 1e-9);
}

/// Copies the netCDF file `from` to `to` without the variable `skip` (dimensions, every other
/// numeric variable with its values).
fn copy_without(from: &Path, to: &Path, skip: &str) {
    let src = netcdf::open(from).unwrap();
    let mut dst = netcdf::create(to).unwrap();
    for dim in src.dimensions() {
        dst.add_dimension(&dim.name(), dim.len()).unwrap();
    }
    for var in src.variables() {
        let name = var.name();
        if name == skip || !matches!(var.vartype(), netcdf::types::NcVariableType::Float(_)) {
            continue;
        }
        let dims: Vec<String> = var.dimensions().iter().map(|d| d.name()).collect();
        let dims: Vec<&str> = dims.iter().map(String::as_str).collect();
        let values: Vec<f64> = var.get_values(..).unwrap();
        let mut v = dst.add_variable::<f64>(&name, &dims).unwrap();
        if dims.is_empty() {
            v.put_value(values[0], ..).unwrap();
        } else {
            v.put_values(&values, ..).unwrap();
        }
    }
}

/// CSV logs through a column mapping: `rows` gives each sample's (time s, pressure, pitch deg).
fn csv_log(name: &str, unit: &str, rows: impl Iterator<Item = (f64, f64, f64)>) -> (PathBuf, PathBuf) {
    let d = scratch(name);
    let log = d.join(format!("{name}.csv"));
    let mut text = String::from("time,pressure,pitch\n");
    for (t, p, pitch) in rows {
        text += &format!("{t},{p},{pitch}\n");
    }
    std::fs::write(&log, text).unwrap();
    let columns = d.join("columns.toml");
    std::fs::write(
        &columns,
        format!("time = \"time\"\npressure = \"pressure\"\npressure_unit = \"{unit}\"\npitch = \"pitch\"\n"),
    )
    .unwrap();
    (log, columns)
}

fn csv_request(log: &Path, columns: &Path) -> FlightRequest {
    let mut r = request(&[log.to_str().unwrap()], Some(SLOCUM_GLIDER), "cd0");
    r.columns = Some(columns.to_path_buf());
    r
}

/// One 30 m yo of a glider at 0.1 m/s: (time, depth m, pitch deg), a sample a second.
fn yo() -> impl Iterator<Item = (f64, f64, f64)> {
    (0..600).map(|i| {
        let t = i as f64;
        let depth = if t < 300.0 { 0.1 * t } else { 0.1 * (600.0 - t) };
        (t, depth, if t < 300.0 { -25.0 } else { 25.0 })
    })
}

#[test]
fn csv_pressure_that_never_dives_is_named() {
    let (log, columns) = csv_log("flat", "dbar", yo().map(|(t, _, pitch)| (t, 0.01, pitch)));
    let e = error_of(&csv_request(&log, &columns));
    assert!(e.contains("flat.csv") && e.contains("pressure"), "{e}");
}

#[test]
fn csv_pitch_all_missing_is_named() {
    let (log, columns) = csv_log("no_pitch", "dbar", yo().map(|(t, z, _)| (t, z, f64::NAN)));
    let e = error_of(&csv_request(&log, &columns));
    assert!(e.contains("no_pitch.csv") && e.contains("pitch"), "{e}");
}

#[test]
fn csv_pressure_in_pa_read_as_bar_is_named() {
    // 1 dbar is 10 000 Pa: a 30 m dive logged in Pa and mapped as bar reads as 3,000 km deep.
    let (log, columns) = csv_log("pascal", "bar", yo().map(|(t, z, pitch)| (t, z * 1e4, pitch)));
    let e = error_of(&csv_request(&log, &columns));
    assert!(
        e.contains("pascal.csv") && e.contains("pressure") && e.contains("read as bar"),
        "{e}"
    );
}

/// A folder of Seaglider dives where one file is broken: that dive is named and left out, and the
/// other thirteen are fitted.
#[test]
fn a_broken_dive_is_left_out_and_the_rest_fitted() {
    let d = scratch("folder");
    let files = seaglider_files();
    for f in &files {
        std::fs::copy(f, d.join(f.file_name().unwrap())).unwrap();
    }
    let broken = d.join(files[3].file_name().unwrap());
    let bytes = std::fs::read(&broken).unwrap();
    std::fs::write(&broken, &bytes[..bytes.len() / 3]).unwrap();
    let out = flight(&request(&[d.to_str().unwrap()], None, "cd0")).unwrap();
    let name = broken.file_name().unwrap().to_str().unwrap();
    let said: Vec<String> = out
        .report
        .left_out
        .iter()
        .map(|l| format!("{}: {}", l.dive, l.reason))
        .chain(out.report.warnings.iter().cloned())
        .collect();
    println!("{said:?}");
    assert!(said.iter().any(|s| s.contains(name)), "{said:?}");
    assert_eq!(out.report.dives.len(), 13);
    assert!(value(&out, "cd0").is_finite());
}

// ----- The command ----------------------------------------------------------------------------

#[test]
fn the_command_writes_the_report_the_glider_and_every_sample() {
    let out = common::tmp().join("flight-cli");
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args([
            "flight",
            SLOCUM,
            "--glider",
            SLOCUM_GLIDER,
            "--min-depth",
            "10dbar",
            "--max-depth",
            "35dbar",
        ])
        .args(["--above-bottom", "0", "-q", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&status.stderr));
    assert!(status.status.success());
    assert!(stdout.contains("cd0") && stdout.contains("mass"), "{stdout}");
    let report: glidelab::artifact::FlightReport =
        serde_json::from_str(&std::fs::read_to_string(out.join("flight.json")).unwrap()).unwrap();
    let glider: FlightGlider = toml::from_str(&std::fs::read_to_string(out.join("glider.toml")).unwrap()).unwrap();
    assert_eq!(glider, report.glider);
    let rows = std::fs::read_to_string(out.join("samples.csv")).unwrap();
    let header = rows.lines().next().unwrap();
    for column in [
        "t_s",
        "depth_m",
        "pitch_deg",
        "buoyancy_n",
        "alpha_deg",
        "speed_m_s",
        "water_vertical_m_s",
    ] {
        assert!(header.contains(column), "{header}");
    }
    assert_eq!(rows.lines().count(), 1 + 13_140);
    for f in ["index.html", "vertical_speed.png", "speed.png", "water_velocity.png"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

// ----- A tank campaign's own logs ---------------------------------------------------------------

/// A simulated tank campaign's logs (eight trials of the large wing), fitted from the campaign's
/// glider file, against the simulator's truth (Cd0 0.15, Cd_alpha2 4.0): the dynamics with the
/// pitch as input come close (on this seed Cd0 -0.3 %, Cd_alpha2 +1.9 %; on seed 777 -1.1 % and
/// +10.7 %), the steady model cannot (the glides are mostly transient: Cd0 +24 %), and the
/// report says so.
#[test]
fn tank_logs_fit_near_the_truth_with_the_dynamics() {
    let dir = common::tmp().join("flight-tank-logs");
    if !dir.join("trials.csv").exists() {
        common::make(Path::new("tests/specs/tank-logs.toml"), &dir);
    }
    let mut r = request(&[dir.to_str().unwrap()], None, "cd0,cd_alpha2");
    let steady = flight(&r).unwrap();
    r.fit.kind = ModelKind::Dynamic { step_s: 1.0 };
    let e = flight(&r).unwrap_err().to_string();
    assert!(e.contains("--step 0.100s"), "{e}");
    r.fit.kind = ModelKind::Dynamic { step_s: 0.1 };
    let dynamic = flight(&r).unwrap();
    let (cd0, cd2) = (value(&dynamic, "cd0"), value(&dynamic, "cd_alpha2"));
    println!(
        "steady cd0 {}, dynamic cd0 {cd0} cd_alpha2 {cd2}",
        value(&steady, "cd0")
    );
    assert!(relative(cd0, 0.15) < 0.015, "cd0 {cd0}");
    assert!(relative(cd2, 4.0) < 0.12, "cd_alpha2 {cd2}");
    assert!(value(&steady, "cd0") > 0.165, "the steady model on transients");
    assert!(
        dynamic.report.notes.iter().any(|n| n.contains("tank")),
        "{:?}",
        dynamic.report.notes
    );
    assert_eq!(dynamic.report.dives.len(), 8);
}
