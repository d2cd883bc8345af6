//! The `glidelab` command line: each subcommand parses its arguments, calls the library and prints.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use serde_json::json;

use glidelab::model::{self, Controls, GlideRecord, SimOptions};
use glidelab::table::Table;
use glidelab::units::{parse_list, parse_quantity, parse_range, Dim};

#[derive(Parser)]
#[command(name = "glidelab", version, about = "Tank trials of miniature underwater gliders: from video and logs to hydrodynamic coefficients")]
struct Cli {
    /// Print one JSON document on stdout instead of text.
    #[arg(long, global = true)]
    json: bool,
    /// No progress output on stderr.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// The glider file and wing set a command works on.
#[derive(Args)]
struct GliderArgs {
    /// Glider description file (TOML).
    #[arg(long)]
    glider: PathBuf,
    /// Wing set (a [wings.NAME] table of the glider file).
    #[arg(long)]
    wing: String,
}

#[derive(Args)]
struct ControlArgs {
    /// Net buoyancy (excess mass) m0: kg, or with a unit (20g); negative rises.
    #[arg(long, allow_hyphen_values = true, value_parser = mass)]
    m0: f64,
    /// Movable-mass displacement r_p1: m, or with a unit (6mm, 0.6cm); forward positive.
    #[arg(long, allow_hyphen_values = true, value_parser = length)]
    rp1: f64,
}

impl ControlArgs {
    fn controls(&self) -> Controls {
        Controls { m0_kg: self.m0, rp1_m: self.rp1 }
    }
}

fn mass(s: &str) -> Result<f64, String> {
    parse_quantity(s, Dim::Mass)
}
fn length(s: &str) -> Result<f64, String> {
    parse_quantity(s, Dim::Length)
}
fn angle(s: &str) -> Result<f64, String> {
    parse_quantity(s, Dim::Angle)
}
fn speed(s: &str) -> Result<f64, String> {
    parse_quantity(s, Dim::Speed)
}
fn time(s: &str) -> Result<f64, String> {
    parse_quantity(s, Dim::Time)
}

#[derive(Subcommand)]
enum Command {
    /// Every steady glide for given controls.
    Solve {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
    },
    /// The controls that give a desired glide angle and speed (Leonard & Graver's inverse).
    Design {
        #[command(flatten)]
        glider: GliderArgs,
        /// Glide-path angle: degrees (-25, -25deg) or radians (-0.44rad); negative descends.
        #[arg(long, allow_hyphen_values = true, value_parser = angle)]
        glide_angle: f64,
        /// Total speed: m/s, or with a unit (30cm/s).
        #[arg(long, value_parser = speed)]
        speed: f64,
    },
    /// Steady glides over a grid of controls (the paper's Table I), to CSV or Parquet.
    Scan {
        #[command(flatten)]
        glider: GliderArgs,
        /// Net buoyancy range START:STOP:COUNT, for example 10g:40g:4.
        #[arg(long, allow_hyphen_values = true)]
        m0: String,
        /// Movable-mass range START:STOP:COUNT, for example 2mm:10mm:5.
        #[arg(long, allow_hyphen_values = true)]
        rp1: String,
        /// Output table (.csv or .parquet); without it the table is printed.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// The same design at other sizes (the paper's Table II).
    Scale {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
        /// Length scale factors, comma separated.
        #[arg(long, default_value = "0.5,1,2,4")]
        scales: String,
        /// Dive depth h for the distance and energy per dive.
        #[arg(long, default_value = "10m", value_parser = length)]
        dive_depth: f64,
    },
    /// Calibrate the camera (intrinsics, distortion) and the glide plane from board images.
    Calibrate {
        /// Board file (TOML: kind line-grid/chessboard/charuco, cols, rows, cell_m, line_width_m, marker_m, dictionary, origin_x_m, origin_z_m).
        #[arg(long)]
        board: PathBuf,
        /// Image of the board standing in the glide plane (fixes the tank coordinates).
        #[arg(long)]
        plane: Option<PathBuf>,
        /// Calibration images, folders of them, or calibration videos.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output camera file (OpenCV FileStorage YAML).
        #[arg(short, long)]
        output: PathBuf,
        /// Also write a ROS camera_info YAML file.
        #[arg(long)]
        ros: Option<PathBuf>,
        /// Also write diagnostics into this folder: reprojection.png/.svg (residuals of every point)
        /// and plane_undistorted.png (the undistorted glide-plane view with the detected grid).
        #[arg(long)]
        diagnostics: Option<PathBuf>,
        /// Chessboard detector: classic (findChessboardCorners + cornerSubPix) or sectors (findChessboardCornersSB).
        #[arg(long, default_value = "classic")]
        detector: String,
        /// Fit OpenCV's rational distortion model (k1 ... k6, p1, p2: eight coefficients) instead of
        /// k1 k2 p1 p2 k3, for strongly distorting (wide-angle or dome-port) lenses.
        #[arg(long)]
        rational: bool,
    },
    /// Tank coordinates of a pixel (or, with --to-pixel, the pixel of a tank point).
    Map {
        /// Camera file with the glide plane (from `calibrate --plane`).
        #[arg(long)]
        calib: PathBuf,
        /// Map a tank point (X Z, metres) to its pixel instead.
        #[arg(long)]
        to_pixel: bool,
        #[arg(allow_hyphen_values = true)]
        a: f64,
        #[arg(allow_hyphen_values = true)]
        b: f64,
    },
    /// Track the glider through a tank video: position, pitch and quality per frame.
    Track {
        /// The video (anything OpenCV's FFmpeg backend reads).
        video: PathBuf,
        /// Camera file with the glide plane (from `calibrate --plane`).
        #[arg(long)]
        calib: PathBuf,
        /// Output track (CSV or Parquet; the other format is written beside it).
        #[arg(short, long)]
        output: PathBuf,
        /// Frame rate, when the container's is wrong or missing (frames per second).
        #[arg(long)]
        fps: Option<f64>,
        /// Body pitch minus the pitch of the silhouette's principal axis (deg).
        #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
        pitch_offset: f64,
        /// Smallest silhouette that counts as the glider (pixels).
        #[arg(long, default_value_t = 40.0)]
        min_area: f64,
        /// Also write a superimposed-snapshots image (PNG), one snapshot per second.
        #[arg(long)]
        snapshots: Option<PathBuf>,
    },
    /// The steady descent and ascent of a tracked trial: speed, glide angle, pitch, with errors.
    Segment {
        /// Track file from `glidelab track` (CSV or Parquet).
        track: PathBuf,
        /// The trial's onboard log (aligned with the video by matching depths).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Campaign folder or campaign.toml: the log's columns, the glider's water density, the tank.
        #[arg(long)]
        campaign: Option<PathBuf>,
    },
    /// A whole campaign: calibrate once, then track and segment every trial in parallel.
    Batch {
        /// Campaign folder (with campaign.toml).
        campaign: PathBuf,
        /// Output folder (default reports/<campaign name>).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Trials processed at once (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Redo every step, even those whose outputs are newer than their inputs.
        #[arg(long)]
        force: bool,
    },
    /// Identify drag, lift and moment coefficients of a wing set from steady glides.
    Identify {
        /// segments.csv (or summary.csv) from `glidelab batch`.
        #[arg(long)]
        segments: PathBuf,
        #[command(flatten)]
        glider: GliderArgs,
        /// Coefficients to fit (the others stay at the file's values).
        #[arg(long, default_value = "cd0,cd_alpha2,cl0,cl_alpha,cm0,cm_alpha")]
        fit: String,
        /// Pitch measurements to use: any (video, else log), video, log or none.
        #[arg(long, default_value = "any")]
        pitch: String,
        /// Output glider file with the identified wing set (TOML); a JSON report is written beside it.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// The whole pipeline: calibrate, track, segment, identify and write the report.
    Run {
        /// Campaign folder (with campaign.toml).
        campaign: PathBuf,
        /// Output folder (default reports/<campaign name>).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Trials processed at once (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Redo every step, even those whose outputs are newer than their inputs.
        #[arg(long)]
        force: bool,
    },
    /// Simulate a whole tank campaign with known truth (videos, logs, calibration images).
    Synth {
        /// Campaign spec (TOML).
        spec: PathBuf,
        /// Output folder; default datasets/<name>/.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Sagittal-plane dynamics from release at rest at the surface.
    Simulate {
        #[command(flatten)]
        glider: GliderArgs,
        #[command(flatten)]
        controls: ControlArgs,
        /// Simulated time.
        #[arg(long, default_value = "30s", value_parser = time)]
        duration: f64,
        /// Stop at this depth, as a tank floor would.
        #[arg(long, value_parser = length)]
        max_depth: Option<f64>,
        /// Interval between output rows.
        #[arg(long, default_value = "0.05s", value_parser = time)]
        interval: f64,
        /// Output table (.csv or .parquet).
        #[arg(short, long)]
        output: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glidelab: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn load(g: &GliderArgs) -> anyhow::Result<model::Glider> {
    Ok(model::load_glider(&g.glider, &g.wing)?)
}

fn print_json(v: &serde_json::Value) {
    println!("{}", serde_json::to_string_pretty(v).expect("JSON values always serialise"));
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Solve { glider, controls } => cmd_solve(cli, glider, controls.controls()),
        Command::Design { glider, glide_angle, speed } => cmd_design(cli, glider, *glide_angle, *speed),
        Command::Scan { glider, m0, rp1, output } => cmd_scan(cli, glider, m0, rp1, output.as_deref()),
        Command::Scale { glider, controls, scales, dive_depth } => {
            cmd_scale(cli, glider, controls.controls(), scales, *dive_depth)
        }
        Command::Synth { spec, output } => cmd_synth(cli, spec, output.as_deref()),
        Command::Calibrate { board, plane, inputs, output, ros, diagnostics, detector, rational } => {
            cmd_calibrate(cli, board, plane.as_deref(), inputs, output, ros.as_deref(), diagnostics.as_deref(), detector, *rational)
        }
        Command::Map { calib, to_pixel, a, b } => cmd_map(cli, calib, *to_pixel, *a, *b),
        Command::Run { campaign, output, threads, force } => cmd_run(cli, campaign, output.as_deref(), *threads, *force),
        Command::Identify { segments, glider, fit, pitch, output } => cmd_identify(cli, segments, glider, fit, pitch, output),
        Command::Segment { track, log, campaign } => cmd_segment(cli, track, log.as_deref(), campaign.as_deref()),
        Command::Batch { campaign, output, threads, force } => cmd_batch(cli, campaign, output.as_deref(), *threads, *force),
        Command::Track { video, calib, output, fps, pitch_offset, min_area, snapshots } => {
            let opts = glidelab::track::TrackOptions {
                fps: *fps,
                pitch_offset_deg: *pitch_offset,
                min_area_px: *min_area,
                snapshots: snapshots.clone(),
                progress: !cli.quiet && !cli.json,
                ..Default::default()
            };
            cmd_track(cli, video, calib, output, &opts)
        }
        Command::Simulate { glider, controls, duration, max_depth, interval, output } => {
            let opts = SimOptions { duration_s: *duration, max_depth_m: *max_depth, output_interval_s: *interval, ..Default::default() };
            cmd_simulate(cli, glider, controls.controls(), &opts, output)
        }
    }
}

const GLIDE_HEADER: &str = "speed m/s  alpha deg  pitch deg  glide deg  V_h m/s  V_v m/s  stable  residual";

fn glide_line(r: &GlideRecord) -> String {
    format!(
        "{:9.5}  {:9.4}  {:9.4}  {:9.4}  {:7.4}  {:7.4}  {:>6}  {:8.1e}",
        r.speed_m_s,
        r.alpha_deg,
        r.pitch_deg,
        r.glide_angle_deg,
        r.horizontal_speed_m_s,
        r.vertical_speed_m_s,
        if r.stable { "yes" } else { "no" },
        r.residual
    )
}

fn cmd_solve(cli: &Cli, ga: &GliderArgs, c: Controls) -> anyhow::Result<()> {
    let g = load(ga)?;
    let sol = model::solve_steady(&g, c);
    let records: Vec<GlideRecord> = sol.glides.iter().map(GlideRecord::from).collect();
    if cli.json {
        print_json(&json!({
            "glider": ga.glider, "wing": ga.wing, "m0_kg": c.m0_kg, "rp1_m": c.rp1_m,
            "solutions": records, "reason": sol.reason,
        }));
        return Ok(());
    }
    println!("{} [{}], m0 = {:.4} kg, r_p1 = {:.2} mm", ga.glider.display(), ga.wing, c.m0_kg, c.rp1_m * 1e3);
    match &sol.reason {
        Some(r) => println!("no steady glide: {r}"),
        None => {
            println!("  #  {GLIDE_HEADER}");
            for (i, r) in records.iter().enumerate() {
                println!("{:3}  {}", i + 1, glide_line(r));
            }
        }
    }
    Ok(())
}

fn cmd_design(cli: &Cli, ga: &GliderArgs, glide_angle: f64, speed: f64) -> anyhow::Result<()> {
    let g = load(ga)?;
    let d = model::design(&g, glide_angle, speed)
        .map_err(|e| anyhow::anyhow!("{} [{}]: {e}", ga.glider.display(), ga.wing))?;
    let check = GlideRecord::from(&d.check);
    if cli.json {
        print_json(&json!({
            "glide_angle_deg": glide_angle.to_degrees(), "speed_m_s": speed,
            "m0_kg": d.controls.m0_kg, "rp1_m": d.controls.rp1_m,
            "alpha_deg": d.alpha_rad.to_degrees(), "pitch_deg": d.pitch_rad.to_degrees(),
            "check": check,
        }));
        return Ok(());
    }
    println!(
        "glide {:.3} deg at {:.4} m/s needs m0 = {:.6} kg ({:.2} g), r_p1 = {:.6} m ({:.3} mm)",
        glide_angle.to_degrees(),
        speed,
        d.controls.m0_kg,
        d.controls.m0_kg * 1e3,
        d.controls.rp1_m,
        d.controls.rp1_m * 1e3
    );
    println!("angle of attack {:.4} deg, pitch {:.4} deg", d.alpha_rad.to_degrees(), d.pitch_rad.to_degrees());
    println!(
        "forward check: V = {:.6} m/s, glide angle {:.6} deg, {}",
        check.speed_m_s,
        check.glide_angle_deg,
        if check.stable { "stable" } else { "unstable" }
    );
    Ok(())
}

fn cmd_scan(cli: &Cli, ga: &GliderArgs, m0: &str, rp1: &str, output: Option<&Path>) -> anyhow::Result<()> {
    use rayon::prelude::*;
    let g = load(ga)?;
    let m0s = parse_range(m0, Dim::Mass).map_err(|e| anyhow::anyhow!("--m0: {e}"))?;
    let rp1s = parse_range(rp1, Dim::Length).map_err(|e| anyhow::anyhow!("--rp1: {e}"))?;
    let grid: Vec<Controls> =
        m0s.iter().flat_map(|&m| rp1s.iter().map(move |&r| Controls { m0_kg: m, rp1_m: r })).collect();
    let solutions: Vec<_> = grid.par_iter().map(|c| model::solve_steady(&g, *c)).collect();
    // One row per control pair and solution; a pair without a glide is one row with its reason.
    let mut rows: Vec<(Controls, Option<(usize, GlideRecord)>, Option<String>)> = Vec::new();
    for (c, sol) in grid.iter().zip(&solutions) {
        if sol.glides.is_empty() {
            rows.push((*c, None, sol.reason.clone()));
        }
        for (i, gl) in sol.glides.iter().enumerate() {
            rows.push((*c, Some((i + 1, GlideRecord::from(gl))), None));
        }
    }
    let with_glide = solutions.iter().filter(|s| !s.glides.is_empty()).count();
    let col = |f: &dyn Fn(&GlideRecord) -> f64| rows.iter().map(|r| r.1.map(|(_, g)| f(&g))).collect::<Vec<_>>();
    let table = Table::new()
        .f64("m0_kg", rows.iter().map(|r| Some(r.0.m0_kg)).collect())
        .f64("rp1_m", rows.iter().map(|r| Some(r.0.rp1_m)).collect())
        .i64("solution", rows.iter().map(|r| r.1.map(|(i, _)| i as i64)).collect())
        .f64("speed_m_s", col(&|g| g.speed_m_s))
        .f64("alpha_deg", col(&|g| g.alpha_deg))
        .f64("pitch_deg", col(&|g| g.pitch_deg))
        .f64("glide_angle_deg", col(&|g| g.glide_angle_deg))
        .f64("horizontal_speed_m_s", col(&|g| g.horizontal_speed_m_s))
        .f64("vertical_speed_m_s", col(&|g| g.vertical_speed_m_s))
        .f64("residual", col(&|g| g.residual))
        .bool("stable", rows.iter().map(|r| r.1.map(|(_, g)| g.stable)).collect())
        .str("reason", rows.iter().map(|r| r.2.clone()).collect());
    if let Some(path) = output {
        table.write(path)?;
    }
    if cli.json {
        print_json(&json!({
            "controls": grid.len(), "with_glide": with_glide, "rows": rows.len(),
            "output": output,
        }));
    } else if output.is_some() {
        println!(
            "{} control pairs, {} with a steady glide, {} rows written to {}",
            grid.len(),
            with_glide,
            rows.len(),
            output.unwrap().display()
        );
    } else {
        println!("{} [{}]", ga.glider.display(), ga.wing);
        println!("  m0 g  r_p1 mm  {GLIDE_HEADER}");
        for (c, rec, reason) in &rows {
            match (rec, reason) {
                (Some((_, r)), _) => println!("{:6.1}  {:7.2}  {}", c.m0_kg * 1e3, c.rp1_m * 1e3, glide_line(r)),
                (None, r) => println!("{:6.1}  {:7.2}  no glide: {}", c.m0_kg * 1e3, c.rp1_m * 1e3, r.clone().unwrap_or_default()),
            }
        }
    }
    Ok(())
}

fn cmd_scale(cli: &Cli, ga: &GliderArgs, c: Controls, scales: &str, dive_depth: f64) -> anyhow::Result<()> {
    let g = load(ga)?;
    let scales = parse_list(scales, Dim::Dimensionless).map_err(|e| anyhow::anyhow!("--scales: {e}"))?;
    let rows = model::scaling_table(&g, c, &scales, dive_depth)
        .map_err(|e| anyhow::anyhow!("{} [{}]: {e}", ga.glider.display(), ga.wing))?;
    if cli.json {
        print_json(&json!({ "dive_depth_m": dive_depth, "rows": rows }));
        return Ok(());
    }
    println!(
        "{} [{}], at scale 1: m0 = {:.1} g, r_p1 = {:.2} mm; dives of {} m",
        ga.glider.display(),
        ga.wing,
        c.m0_kg * 1e3,
        c.rp1_m * 1e3,
        dive_depth
    );
    println!("scale  length m   mass kg     m0 kg  V_h m/s  V_v m/s  cost 1/kg  glide ratio  dist/dive m  energy/dive J");
    for r in &rows {
        println!(
            "{:5.2}  {:8.3}  {:8.3}  {:8.4}  {:7.4}  {:7.4}  {:9.3}  {:11.3}  {:11.2}  {:13.2}",
            r.scale,
            r.length_m,
            r.mass_kg,
            r.m0_kg,
            r.horizontal_speed_m_s,
            r.vertical_speed_m_s,
            r.cost_index_per_kg,
            r.glide_ratio,
            r.distance_per_dive_m,
            r.energy_per_dive_j
        );
    }
    Ok(())
}

fn cmd_simulate(cli: &Cli, ga: &GliderArgs, c: Controls, opts: &SimOptions, output: &Path) -> anyhow::Result<()> {
    let g = load(ga)?;
    if !(opts.duration_s > 0.0 && opts.output_interval_s > 0.0) {
        anyhow::bail!("--duration and --interval must be positive");
    }
    let (samples, stop) = model::simulate(&g, c, opts);
    let col = |f: &dyn Fn(&model::State) -> f64| samples.iter().map(|s| Some(f(&s.state))).collect::<Vec<_>>();
    Table::new()
        .f64("t_s", samples.iter().map(|s| Some(s.t_s)).collect())
        .f64("x_m", col(&|s| s.x_m))
        .f64("z_m", col(&|s| s.z_m))
        .f64("pitch_deg", col(&|s| s.theta.to_degrees()))
        .f64("alpha_deg", col(&|s| s.alpha().to_degrees()))
        .f64("speed_m_s", col(&|s| s.speed()))
        .f64(
            "glide_angle_deg",
            samples.iter().map(|s| (s.state.speed() > 0.0).then(|| s.state.glide_angle().to_degrees())).collect(),
        )
        .write(output)?;
    let last = samples.last().expect("a simulation has at least its initial sample");
    let summary = json!({
        "output": output, "samples": samples.len(), "stop_reason": stop,
        "final": {
            "t_s": last.t_s, "x_m": last.state.x_m, "z_m": last.state.z_m,
            "speed_m_s": last.state.speed(), "pitch_deg": last.state.theta.to_degrees(),
            "glide_angle_deg": last.state.glide_angle().to_degrees(),
        },
    });
    if cli.json {
        print_json(&summary);
    } else {
        println!(
            "{} rows to {}; stopped by {:?} at t = {:.2} s, depth {:.3} m, V = {:.4} m/s, glide angle {:.2} deg",
            samples.len(),
            output.display(),
            stop,
            last.t_s,
            last.state.z_m,
            last.state.speed(),
            last.state.glide_angle().to_degrees()
        );
    }
    Ok(())
}

fn cmd_synth(cli: &Cli, spec: &Path, output: Option<&Path>) -> anyhow::Result<()> {
    let campaign = glidelab::synth::spec::load_campaign(spec)?;
    let out = output.map(Path::to_path_buf).unwrap_or_else(|| Path::new("datasets").join(&campaign.spec.name));
    if !cli.quiet && !cli.json {
        eprintln!("synth: {} trials of '{}' into {}", campaign.spec.plan().len(), campaign.spec.name, out.display());
    }
    let summary = glidelab::synth::synthesize(&campaign, &out, cli.quiet || cli.json)?;
    if cli.json {
        print_json(&serde_json::to_value(&summary)?);
    } else {
        println!(
            "{}: {} trials ({} reached steady glide on the way down), {} frames, {} calibration views in {:.1} s ({:.1} frames/s)",
            summary.output.display(),
            summary.trials,
            summary.reached_steady,
            summary.frames,
            summary.calibration_views,
            summary.seconds,
            summary.frames_per_second
        );
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn cmd_calibrate(
    cli: &Cli,
    board_path: &Path,
    plane: Option<&Path>,
    inputs: &[PathBuf],
    output: &Path,
    ros: Option<&Path>,
    diagnostics: Option<&Path>,
    detector: &str,
    rational: bool,
) -> anyhow::Result<()> {
    use glidelab::calib;
    let board = calib::load_board(board_path)?;
    let chess = match detector {
        "classic" => calib::ChessMethod::Classic,
        "sectors" => calib::ChessMethod::Sectors,
        other => anyhow::bail!("--detector {other}: use classic or sectors"),
    };
    let files = calib::collect_inputs(inputs, plane)?;
    let opts = calib::CalibOptions { chess, rational, ..Default::default() };
    let c = calib::calibrate(&board, &files, plane, &opts)?;
    calib::write_calibration(output, &c, &board)?;
    if let Some(r) = ros {
        glidelab::table::write_atomic(r, calib::ros_camera_info(&c.intrinsics, "glidelab").as_bytes())?;
    }
    if let Some(dir) = diagnostics {
        calib::write_diagnostics(dir, &c, &board, plane)?;
    }
    let k = &c.intrinsics;
    let rejected: Vec<_> = c.views.iter().filter(|v| !v.used).map(|v| json!({"image": v.image, "reason": v.reason})).collect();
    if cli.json {
        print_json(&json!({
            "output": output, "rms_px": c.rms_px, "fx_px": k.fx_px, "fy_px": k.fy_px, "cx_px": k.cx_px, "cy_px": k.cy_px,
            "distortion": k.coefficients(), "views_used": c.views_used(), "views_rejected": rejected,
            "per_view": c.views, "plane": c.plane,
            "detect_seconds_per_view": c.detect_seconds_per_view, "calibrate_seconds": c.calibrate_seconds,
        }));
        return Ok(());
    }
    println!("{}: RMS {:.4} px over {} views ({} rejected)", output.display(), c.rms_px, c.views_used(), rejected.len());
    println!("fx {:.3} fy {:.3} cx {:.3} cy {:.3} px", k.fx_px, k.fy_px, k.cx_px, k.cy_px);
    println!("distortion {} = [{}]", k.coefficient_names(), k.coefficients().iter().map(|d| format!("{d:.6}")).collect::<Vec<_>>().join(", "));
    for v in c.views.iter().filter(|v| !v.used) {
        println!("rejected {}: {}", v.image, v.reason.clone().unwrap_or_default());
    }
    if let Some(p) = &c.plane {
        println!("glide plane from {}: {} intersections, RMS {:.4} px", p.image, p.points, p.rms_px);
    }
    println!("detection {:.3} s per view, calibration {:.3} s", c.detect_seconds_per_view, c.calibrate_seconds);
    Ok(())
}

fn cmd_map(cli: &Cli, calib: &Path, to_pixel: bool, a: f64, b: f64) -> anyhow::Result<()> {
    let cam = glidelab::camera::PlaneCamera::read(calib)?;
    if to_pixel {
        let p = cam.project(&[(a, b)])?[0];
        if cli.json {
            print_json(&json!({"u_px": p.x, "v_px": p.y}));
        } else {
            println!("tank ({a}, {b}) m -> pixel ({:.3}, {:.3})", p.x, p.y);
        }
        return Ok(());
    }
    let q = cam.pixel_to_plane(&glidelab::camera::points(&[(a, b)]))?[0]
        .ok_or_else(|| anyhow::anyhow!("pixel ({a}, {b}): its ray does not meet the glide plane"))?;
    if cli.json {
        print_json(&json!({"x_m": q.0, "z_m": q.1}));
    } else {
        println!("pixel ({a}, {b}) -> tank X = {:.5} m, Z = {:.5} m", q.0, q.1);
    }
    Ok(())
}

fn cmd_track(cli: &Cli, video: &Path, calib: &Path, output: &Path, opts: &glidelab::track::TrackOptions) -> anyhow::Result<()> {
    let cam = glidelab::camera::PlaneCamera::read(calib)?;
    let (rows, summary) = glidelab::track::track_video(video, &cam, opts)?;
    glidelab::track::write_track(&rows, output)?;
    if cli.json {
        print_json(&serde_json::to_value(&summary)?);
        return Ok(());
    }
    println!(
        "{}: {} frames at {} fps tracked in {:.1} s ({:.0} frames/s)",
        video.display(),
        summary.frames_read,
        summary.fps,
        summary.seconds,
        summary.frames_per_second
    );
    println!(
        "  ok {}, partial {}, occluded {}, lost {}, out of view {}",
        summary.ok, summary.partial, summary.occluded, summary.lost, summary.out_of_view
    );
    if let Some(t) = &summary.truncated {
        println!("  warning: {t}");
    }
    println!("  track written to {}", output.display());
    Ok(())
}

fn fmt_est(e: &glidelab::segment::Est, digits: usize) -> String {
    format!("{:.*} ± {:.*}", digits, e.value, digits, e.se)
}

fn cmd_segment(cli: &Cli, track: &Path, log: Option<&Path>, campaign: Option<&Path>) -> anyhow::Result<()> {
    use glidelab::campaign::{Campaign, LogMapping};
    use glidelab::segment::SegmentOptions;
    let rows = glidelab::track::read_track(track)?;
    let (mapping, rho_g, opts) = match campaign {
        Some(p) => {
            let c = Campaign::load(p)?;
            let g = glidelab::model::GliderFile::load(&c.glider_path())?;
            (c.log_mapping(), g.environment.rho_g(), c.segment_options())
        }
        None => (LogMapping::standard(), 1000.0 * 9.81, SegmentOptions::default()),
    };
    let log = match log {
        Some(p) => {
            let l = glidelab::onboard::read_log(p, &mapping, rho_g)?;
            for w in &l.warnings {
                eprintln!("warning: {w}");
            }
            let a = glidelab::onboard::align(&l, &rows)?;
            Some((l, a))
        }
        None => None,
    };
    let seg = glidelab::segment::segment(&rows, log.as_ref().map(|(l, a)| (l, a)), &opts);
    if cli.json {
        print_json(&serde_json::to_value(&seg)?);
        return Ok(());
    }
    if let Some(a) = &seg.alignment {
        println!(
            "log clock: offset {:.4} s, drift {:.0} ppm, depth bias {:.4} m; log and video depths agree to {:.4} m RMS over {} samples",
            a.offset_s, a.drift_ppm, a.depth_bias_m, a.rms_m, a.samples
        );
    }
    for p in [&seg.descent, &seg.ascent] {
        match &p.steady {
            None => println!("{}: not steady ({})", p.phase, p.reason.as_deref().unwrap_or("")),
            Some(s) => {
                println!(
                    "{}: steady from {:.2} s to {:.2} s ({} frames, depth {:.3} to {:.3} m, {:.3} m forward)",
                    p.phase, s.t_from_s, s.t_to_s, s.frames, s.depth_from_m, s.depth_to_m, s.distance_m
                );
                println!("  speed {} m/s, glide angle {} deg", fmt_est(&s.speed_m_s, 4), fmt_est(&s.glide_angle_deg, 3));
                println!(
                    "  horizontal {} m/s, vertical (down) {} m/s",
                    fmt_est(&s.horizontal_speed_m_s, 4),
                    fmt_est(&s.vertical_speed_m_s, 4)
                );
                if let Some(e) = &s.pitch_deg {
                    println!("  pitch (video) {} deg", fmt_est(e, 3));
                }
                if let Some(e) = &s.log_pitch_deg {
                    println!("  pitch (log) {} deg", fmt_est(e, 3));
                }
                if let Some(e) = &s.alpha_deg {
                    println!("  angle of attack {} deg", fmt_est(e, 3));
                }
            }
        }
    }
    Ok(())
}

/// The campaign of `batch` and `run`, and their options (output under reports/<name> by default).
fn campaign_job(
    cli: &Cli,
    campaign: &Path,
    output: Option<&Path>,
    threads: Option<usize>,
    force: bool,
) -> anyhow::Result<(glidelab::campaign::Campaign, glidelab::batch::BatchOptions)> {
    let c = glidelab::campaign::Campaign::load(campaign)?;
    let out = output.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("reports").join(&c.file.name));
    let opts = glidelab::batch::BatchOptions { out, threads, progress: !cli.quiet && !cli.json, force };
    Ok((c, opts))
}

fn cmd_batch(cli: &Cli, campaign: &Path, output: Option<&Path>, threads: Option<usize>, force: bool) -> anyhow::Result<()> {
    let (c, opts) = campaign_job(cli, campaign, output, threads, force)?;
    let s = glidelab::batch::run_batch(&c, &opts)?;
    if cli.json {
        print_json(&serde_json::to_value(&s)?);
        return Ok(());
    }
    println!(
        "{}: {} trials in {:.1} s on {} threads ({} ok, {} failed, {} tracks reused); {} steady descents, {} steady ascents",
        s.campaign,
        s.trials,
        s.seconds,
        s.threads,
        s.ok,
        s.failed.len(),
        s.tracks_reused,
        s.steady_descents,
        s.steady_ascents
    );
    println!(
        "calibration: RMS {:.3} px over {} views{}",
        s.calibration.rms_px,
        s.calibration.views_used,
        if s.calibration.reused { " (reused)" } else { "" }
    );
    for (id, e) in &s.failed {
        println!("  FAILED {id}: {e}");
    }
    println!("results in {}: segments.csv, summary.csv, status.json", s.out.display());
    Ok(())
}

fn cmd_identify(cli: &Cli, segments: &Path, ga: &GliderArgs, fit: &str, pitch: &str, output: &Path) -> anyhow::Result<()> {
    use glidelab::identify::{identified_glider_toml, identify, load_measurements, parse_fit, IdentifyOptions, PitchSource};
    let source = match pitch {
        "any" => PitchSource::Any,
        "video" => PitchSource::Video,
        "log" => PitchSource::Log,
        "none" => PitchSource::None,
        other => anyhow::bail!("--pitch {other}: use any, video, log or none"),
    };
    let file = model::GliderFile::load(&ga.glider)?;
    let data = load_measurements(segments, &ga.wing, source)?;
    let opts = IdentifyOptions { fit: parse_fit(fit)?, ..Default::default() };
    let id = identify(&file, &ga.wing, &data, &opts)?;
    glidelab::table::write_atomic(output, identified_glider_toml(&file, &id, &segments.display().to_string()).as_bytes())?;
    let report = serde_json::to_value(&id)?;
    glidelab::table::write_atomic(&output.with_extension("json"), serde_json::to_string_pretty(&report)?.as_bytes())?;
    if cli.json {
        print_json(&report);
        return Ok(());
    }
    print!("{}", glidelab::identify::describe(&id));
    println!("glider file with the identified wing set: {} (report {})", output.display(), output.with_extension("json").display());
    Ok(())
}

fn cmd_run(cli: &Cli, campaign: &Path, output: Option<&Path>, threads: Option<usize>, force: bool) -> anyhow::Result<()> {
    let (c, opts) = campaign_job(cli, campaign, output, threads, force)?;
    let s = glidelab::report::run(&c, &opts)?;
    if cli.json {
        print_json(&serde_json::to_value(&s)?);
        return Ok(());
    }
    let b = &s.batch;
    println!(
        "{}: {} trials ({} ok, {} failed, {} tracks reused) in {:.1} s; {} steady descents, {} steady ascents",
        b.campaign, b.trials, b.ok, b.failed.len(), b.tracks_reused, b.seconds, b.steady_descents, b.steady_ascents
    );
    for (id, e) in &b.failed {
        println!("  FAILED {id}: {e}");
    }
    for w in &s.wings {
        match &w.identification {
            None => println!("wing {}: not identified: {}", w.wing, w.error.as_deref().unwrap_or("")),
            Some(id) => {
                println!("wing {}: {} steady glides at {} settings, chi^2/dof {:.2}", w.wing, id.measurements, id.settings, id.chi2_per_dof);
                let truth = s.truth.as_ref().and_then(|t| t.wings.get(&w.wing)).map(|x| x.to_array());
                println!("  coefficient   identified     95 % interval             prior{}", if truth.is_some() { "       truth" } else { "" });
                for (i, c) in id.coefficients.iter().enumerate() {
                    let t = truth.map(|t| format!("  {:>10.5}", t[i])).unwrap_or_default();
                    println!("  {:<10} {:>12.5}   [{:>9.5}, {:>9.5}]   {:>9.5}{t}", c.name, c.value, c.ci_low, c.ci_high, c.prior);
                }
            }
        }
    }
    println!("report: {}", s.report.display());
    Ok(())
}
