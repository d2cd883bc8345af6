//! The `glidelab` command line: each subcommand parses its arguments, calls the library and prints.

use std::path::Path;
use std::process::ExitCode;

use clap::Parser;
use serde::Serialize;
use serde_json::json;

use glidelab::artifact::OutputDir;
use glidelab::calib;
use glidelab::campaign::Campaign;
use glidelab::error::{Error, Result};
use glidelab::model::{self, GlideRecord, SimOptions, SimRow};
use glidelab::pipeline::{self, BatchOptions};
use glidelab::table::write_rows;
use glidelab::units::{parse_list, parse_range, Dim};

mod args;
mod print;

use args::{Cli, Command, GliderArgs};
use print::{glide_line, GLIDE_HEADER};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glidelab: error: {}", e.chain());
            ExitCode::FAILURE
        }
    }
}

/// Prints `v` as one JSON document.
fn print_json(v: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::input(format!("cannot print JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

fn progress(cli: &Cli) -> bool {
    !cli.quiet && !cli.json
}

fn run(cli: &Cli) -> Result<()> {
    let glider = |g: &GliderArgs| model::load_glider(&g.glider, &g.wing);
    match &cli.command {
        Command::Solve { glider: ga, controls } => {
            let c = controls.controls();
            let g = glider(ga)?;
            let sol = model::solve_steady(&g, c);
            let records: Vec<GlideRecord> = sol.glides.iter().map(GlideRecord::from).collect();
            let notes = g.outside_body(c);
            if cli.json {
                return print_json(&json!({"glider": ga.glider, "wing": ga.wing, "m0_kg": c.m0_kg, "rp1_m": c.rp1_m, "solutions": records, "reason": sol.reason, "notes": notes}));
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
            notes.iter().for_each(|n| println!("note: {n}"));
        }
        Command::Design { glider: ga, glide_angle, speed } => {
            let g = glider(ga)?;
            let d = model::design(&g, *glide_angle, *speed).map_err(|e| e.context(format!("{} [{}]", ga.glider.display(), ga.wing)))?;
            let check = GlideRecord::from(&d.check);
            let (m0, rp1) = (d.controls.m0_kg, d.controls.rp1_m);
            let notes = g.outside_body(d.controls);
            if cli.json {
                return print_json(&json!({"glide_angle_deg": glide_angle.to_degrees(), "speed_m_s": speed, "m0_kg": m0, "rp1_m": rp1,
                    "alpha_deg": d.alpha_rad.to_degrees(), "pitch_deg": d.pitch_rad.to_degrees(), "check": check, "notes": notes}));
            }
            println!("glide {:.3} deg at {:.4} m/s needs m0 = {m0:.6} kg ({:.2} g), r_p1 = {rp1:.6} m ({:.3} mm)", glide_angle.to_degrees(), speed, m0 * 1e3, rp1 * 1e3);
            println!("angle of attack {:.4} deg, pitch {:.4} deg", d.alpha_rad.to_degrees(), d.pitch_rad.to_degrees());
            let stable = if check.stable { "stable" } else { "unstable" };
            println!("forward check: V = {:.6} m/s, glide angle {:.6} deg, {stable}", check.speed_m_s, check.glide_angle_deg);
            notes.iter().for_each(|n| println!("note: {n}"));
        }
        Command::Scan { glider: ga, m0, rp1, output } => {
            let m0s = parse_range(m0, Dim::Mass).map_err(|e| e.context("--m0"))?;
            let rp1s = parse_range(rp1, Dim::Length).map_err(|e| e.context("--rp1"))?;
            let s = model::scan(&glider(ga)?, &m0s, &rp1s);
            if let Some(path) = output {
                write_rows(&s.rows, path)?;
            }
            if cli.json {
                return print_json(&json!({"controls": s.controls, "with_glide": s.with_glide, "rows": s.rows.len(), "output": output}));
            }
            match output {
                Some(p) => println!("{} control pairs, {} with a steady glide, {} rows written to {}", s.controls, s.with_glide, s.rows.len(), p.display()),
                None => {
                    println!("{} [{}]", ga.glider.display(), ga.wing);
                    println!("  m0 g  r_p1 mm  {GLIDE_HEADER}");
                    for r in &s.rows {
                        let (m, p) = (r.m0_kg * 1e3, r.rp1_m * 1e3);
                        match r.glide() {
                            Some(g) => println!("{m:6.1}  {p:7.2}  {}", glide_line(&g)),
                            None => println!("{m:6.1}  {p:7.2}  no glide: {}", r.reason.clone().unwrap_or_default()),
                        }
                    }
                }
            }
        }
        Command::Scale { glider: ga, controls, scales, dive_depth } => {
            let c = controls.controls();
            let scales = parse_list(scales, Dim::Dimensionless).map_err(|e| e.context("--scales"))?;
            let rows = model::scaling_table(&glider(ga)?, c, &scales, *dive_depth).map_err(|e| e.context(format!("{} [{}]", ga.glider.display(), ga.wing)))?;
            if cli.json {
                return print_json(&json!({ "dive_depth_m": dive_depth, "rows": rows }));
            }
            println!("{} [{}], at scale 1: m0 = {:.1} g, r_p1 = {:.2} mm; dives of {} m", ga.glider.display(), ga.wing, c.m0_kg * 1e3, c.rp1_m * 1e3, dive_depth);
            println!("scale  length m   mass kg     m0 kg  V_h m/s  V_v m/s  cost 1/kg  glide ratio  dist/dive m  energy/dive J");
            for r in &rows {
                println!(
                    "{:5.2}  {:8.3}  {:8.3}  {:8.4}  {:7.4}  {:7.4}  {:9.3}  {:11.3}  {:11.2}  {:13.2}",
                    r.scale, r.length_m, r.mass_kg, r.m0_kg, r.horizontal_speed_m_s, r.vertical_speed_m_s, r.cost_index_per_kg, r.glide_ratio, r.distance_per_dive_m, r.energy_per_dive_j
                );
            }
        }
        Command::Simulate { glider: ga, controls, duration, max_depth, interval, output } => {
            if !(*duration > 0.0 && *interval > 0.0) {
                return Err(Error::input("--duration and --interval must be positive"));
            }
            let opts = SimOptions { duration_s: *duration, max_depth_m: *max_depth, output_interval_s: *interval, ..Default::default() };
            let (samples, stop) = model::simulate(&glider(ga)?, controls.controls(), &opts);
            let rows: Vec<SimRow> = samples.iter().map(SimRow::from).collect();
            write_rows(&rows, output)?;
            let last = rows.last().ok_or_else(|| Error::input("the simulation returned no sample"))?;
            if cli.json {
                return print_json(&json!({"output": output, "samples": rows.len(), "stop_reason": stop, "final": {"t_s": last.t_s, "x_m": last.x_m, "z_m": last.z_m,
                    "speed_m_s": last.speed_m_s, "pitch_deg": last.pitch_deg, "glide_angle_deg": last.glide_angle_deg.unwrap_or(0.0)}}));
            }
            println!(
                "{} rows to {}; stopped by {stop:?} at t = {:.2} s, depth {:.3} m, V = {:.4} m/s, glide angle {:.2} deg",
                rows.len(), output.display(), last.t_s, last.z_m, last.speed_m_s, last.glide_angle_deg.unwrap_or(0.0)
            );
        }
        Command::Plan {
            glider: ga,
            identified,
            prior,
            spec,
            campaign,
            tracks,
            tank_length,
            tank_depth,
            release_x,
            turn_depth,
            camera_view,
            camera,
            existing,
            m0,
            rp1,
            trials,
            criterion,
            method,
            fit,
            max_alpha,
            output,
            spec_out,
        } => {
            use glidelab::plan::{self as planning, PlanFiles};
            let files = PlanFiles {
                glider: ga.glider.clone(),
                wing: ga.wing.clone(),
                identified: identified.clone(),
                prior: *prior,
                spec: spec.clone(),
                campaign: campaign.clone(),
                tracks: tracks.clone(),
                tank_length_m: *tank_length,
                tank_depth_m: *tank_depth,
                release_x_m: *release_x,
                turn_depth_m: *turn_depth,
                camera_view: camera_view.clone(),
                camera: camera.clone(),
                existing: existing.clone(),
                m0s: parse_range(m0, Dim::Mass).map_err(|e| e.context("--m0"))?,
                rp1s: parse_range(rp1, Dim::Length).map_err(|e| e.context("--rp1"))?,
                trials: *trials,
                criterion: *criterion,
                method: *method,
                fit: glidelab::identify::parse_fit(fit)?,
                max_alpha_rad: *max_alpha,
            };
            if let Some(csv) = output {
                glidelab::table::Format::of(csv)?; // before the planning's seconds, not after
            }
            let started = std::time::Instant::now();
            let (req, base_spec) = files.request()?;
            let plan = planning::plan(&req)?;
            let seconds = started.elapsed().as_secs_f64();
            let written = output.as_deref().map(|csv| planning::write_plan_files(&plan, csv)).transpose()?;
            if let (Some(path), Some(base)) = (spec_out, &base_spec) {
                planning::write_spec_with_plan(base, &plan, path)?;
            }
            if cli.json {
                return print_json(&plan);
            }
            print::plan(&plan, seconds);
            if let (Some(csv), Some((json, figure))) = (output, written) {
                println!("wrote {} (trials), {} and {} (figure)", csv.display(), json.display(), figure.display());
            }
            if let Some(path) = spec_out {
                println!("wrote {}: `glidelab synth {}` makes the campaign with the planned trials", path.display(), path.display());
            }
        }
        Command::Synth { spec, output } => {
            let campaign = glidelab::synth::spec::load_campaign(spec)?;
            let out = output.clone().unwrap_or_else(|| Path::new("datasets").join(&campaign.spec.name));
            if progress(cli) {
                eprintln!("synth: {} trials of '{}' into {}", campaign.spec.plan().len(), campaign.spec.name, out.display());
            }
            let s = glidelab::synth::synthesize(&campaign, &out, !progress(cli))?;
            if cli.json {
                return print_json(&s);
            }
            println!(
                "{}: {} trials ({} reached steady glide on the way down), {} frames, {} calibration views in {:.1} s ({:.1} frames/s)",
                s.output.display(), s.trials, s.reached_steady, s.frames, s.calibration_views, s.seconds, s.frames_per_second
            );
        }
        Command::Calibrate { board, plane, inputs, output, ros, diagnostics, detector, rational } => {
            let board = calib::load_board(board)?;
            let files = calib::collect_inputs(inputs, plane.as_deref())?;
            let c = calib::calibrate(&board, &files, plane.as_deref(), &calib::CalibOptions { chess: *detector, rational: *rational, ..Default::default() })?;
            calib::write_calibration(output, &c, &board)?;
            if let Some(r) = ros {
                glidelab::files::write_atomic(r, calib::ros_camera_info(&c.intrinsics, "glidelab").as_bytes())?;
            }
            if let Some(dir) = diagnostics {
                calib::write_diagnostics(dir, &c, &board, plane.as_deref())?;
            }
            let k = &c.intrinsics;
            if cli.json {
                let rejected: Vec<_> = c.views.iter().filter(|v| !v.used).map(|v| json!({"image": v.image, "reason": v.reason})).collect();
                return print_json(&json!({"output": output, "rms_px": c.rms_px, "fx_px": k.fx_px, "fy_px": k.fy_px, "cx_px": k.cx_px, "cy_px": k.cy_px,
                    "distortion": k.coefficients(), "views_used": c.views_used(), "views_rejected": rejected, "per_view": c.views, "plane": c.plane,
                    "detect_seconds_per_view": c.detect_seconds_per_view, "calibrate_seconds": c.calibrate_seconds}));
            }
            let rejected: Vec<_> = c.views.iter().filter(|v| !v.used).collect();
            println!("{}: RMS {:.4} px over {} views ({} rejected)", output.display(), c.rms_px, c.views_used(), rejected.len());
            println!("fx {:.3} fy {:.3} cx {:.3} cy {:.3} px", k.fx_px, k.fy_px, k.cx_px, k.cy_px);
            println!("distortion {} = [{}]", k.coefficient_names(), k.coefficients().iter().map(|d| format!("{d:.6}")).collect::<Vec<_>>().join(", "));
            for v in rejected {
                println!("rejected {}: {}", v.image, v.reason.clone().unwrap_or_default());
            }
            if let Some(p) = &c.plane {
                println!("glide plane from {}: {} intersections, RMS {:.4} px", p.image, p.points, p.rms_px);
            }
            println!("detection {:.3} s per view, calibration {:.3} s", c.detect_seconds_per_view, c.calibrate_seconds);
        }
        Command::Map { calib, to_pixel, a, b } => {
            let cam = glidelab::camera::PlaneCamera::read(calib)?;
            if *to_pixel {
                let p = cam.project(&[(*a, *b)])?[0];
                return if cli.json { print_json(&json!({"u_px": p.x, "v_px": p.y})) } else {
                    println!("tank ({a}, {b}) m -> pixel ({:.3}, {:.3})", p.x, p.y);
                    Ok(())
                };
            }
            let q = cam.pixel_to_plane(&glidelab::camera::points(&[(*a, *b)]))?[0]
                .ok_or_else(|| Error::input(format!("pixel ({a}, {b}): its ray does not meet the glide plane")))?;
            return if cli.json { print_json(&json!({"x_m": q.0, "z_m": q.1})) } else {
                    println!("pixel ({a}, {b}) -> tank X = {:.5} m, Z = {:.5} m", q.0, q.1);
                    Ok(())
                };
        }
        Command::Track { video, calib, output, fps, pitch_offset, min_area, snapshots, polarity, annotate, glider } => {
            let glider_length_m = glider.as_deref().map(glidelab::model::GliderFile::load).transpose()?.map(|g| g.body.length_m);
            let opts = glidelab::track::TrackOptions {
                fps: *fps, pitch_offset_deg: *pitch_offset, min_area_px: *min_area, snapshots: snapshots.clone(), progress: progress(cli), polarity: *polarity, annotate: annotate.clone(), glider_length_m, ..Default::default()
            };
            let cam = glidelab::camera::PlaneCamera::read(calib)?;
            let (rows, s) = glidelab::track::track_video(video, &cam, &opts)?;
            glidelab::artifact::write_track(&rows, output)?;
            if cli.json {
                return print_json(&s);
            }
            println!("{}: {} frames at {} fps tracked in {:.1} s ({:.0} frames/s)", video.display(), s.frames_read, s.fps, s.seconds, s.frames_per_second);
            println!("  ok {}, partial {}, occluded {}, lost {}, out of view {}; the object {}", s.ok, s.partial, s.occluded, s.lost, s.out_of_view, s.polarity);
            if let Some(d) = &s.drift {
                println!("  {}", d.describe());
            }
            for t in s.truncated.iter().chain(&s.timing) {
                println!("  warning: {t}");
            }
            println!("  track written to {}", output.display());
        }
        Command::Segment { track, log, campaign } => {
            let (seg, warnings) = pipeline::segment_track(track, log.as_deref(), campaign.as_deref())?;
            for w in &warnings {
                eprintln!("warning: {w}");
            }
            if cli.json {
                return print_json(&seg);
            }
            print::segments(&seg);
        }
        Command::Batch(job) => {
            let (c, opts) = campaign_job(cli, &job.campaign, job.output.as_deref(), job.threads, job.force)?;
            let s = pipeline::run_batch(&c, &opts)?;
            if cli.json {
                return print_json(&s);
            }
            println!(
                "{}: {} trials in {:.1} s on {} threads ({} ok, {} failed, {} tracks reused); {} steady descents, {} steady ascents",
                s.campaign, s.trials, s.seconds, s.threads, s.ok, s.failed.len(), s.tracks_reused, s.steady_descents, s.steady_ascents
            );
            println!("calibration: RMS {:.3} px over {} views{}", s.calibration.rms_px, s.calibration.views_used, if s.calibration.reused { " (reused)" } else { "" });
            for (id, e) in &s.failed {
                println!("  FAILED {id}: {e}");
            }
            println!("results in {}: segments.csv, summary.csv, status.json", s.out.display());
        }
        Command::Identify { method, segments, campaign, tracks, glider: ga, fit, pitch, output } => {
            use glidelab::identify::{describe, write_identification, IdentifyFiles};
            let file = model::GliderFile::load(&ga.glider)?;
            let files = IdentifyFiles { method: *method, segments: segments.clone(), campaign: campaign.clone(), tracks: tracks.clone(), fit: fit.clone(), pitch: *pitch };
            let (id, source) = files.identify(&file, &ga.wing)?;
            write_identification(output, &file, &id, &source)?;
            if cli.json {
                return print_json(&id);
            }
            print!("{}", describe(&id));
            println!("glider file with the identified wing set: {} (report {})", output.display(), output.with_extension("json").display());
        }
        Command::Run(job) => {
            let (c, opts) = campaign_job(cli, &job.campaign, job.output.as_deref(), job.threads, job.force)?;
            let s = pipeline::run(&c, &opts)?;
            if cli.json {
                return print_json(&s);
            }
            print::run(&s);
        }
        Command::Report { campaign, output } => {
            let c = Campaign::load(campaign)?;
            let out = OutputDir::new(c.output_dir(output.as_deref()));
            let page = glidelab::report::write(&glidelab::report::ReportData::load(&c, out)?)?;
            return if cli.json { print_json(&json!({"report": page})) } else {
                    println!("report: {}", page.display());
                    Ok(())
                };
        }
    }
    Ok(())
}

/// The campaign of `batch` and `run`, and their options (output under reports/<name> by default).
fn campaign_job(cli: &Cli, campaign: &Path, output: Option<&Path>, threads: Option<usize>, force: bool) -> Result<(Campaign, BatchOptions)> {
    let c = Campaign::load(campaign)?;
    let out = c.output_dir(output);
    Ok((c, BatchOptions { out, threads, progress: progress(cli), force }))
}
