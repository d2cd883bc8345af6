//! The `glidelab` command line: each subcommand parses its arguments, calls the library and prints.
//! [`run`] dispatches to one function per command; what they print as text is in `print`.

use std::path::Path;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches};
use serde::Serialize;
use serde_json::json;

use glidelab::artifact::OutputDir;
use glidelab::calib;
use glidelab::campaign::Campaign;
use glidelab::error::{Error, Result};
use glidelab::model::{self, GlideRecord, Glider, SimOptions, SimRow};
use glidelab::pipeline::{self, BatchOptions};
use glidelab::table::write_rows;
use glidelab::units::{parse_list, parse_range, Dim};

mod args;
mod print;

use args::*;

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    let command = matches.subcommand_name().unwrap_or_default();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("glidelab: error: {}", e.chain_naming(|name| flag(command, name)));
            ExitCode::FAILURE
        }
    }
}

/// The flag of subcommand `command` that sets the library's parameter `name` (clap's argument
/// ids are the fields' names), for errors that name their parameters.
fn flag(command: &str, name: &str) -> Option<String> {
    let cli = Cli::command();
    let arg = cli
        .find_subcommand(command)?
        .get_arguments()
        .find(|a| a.get_id() == name)?;
    arg.get_long().map(|long| format!("--{long}"))
}

/// Runs the command `cli` names.
fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Solve(a) => solve(cli, a),
        Command::Design(a) => design(cli, a),
        Command::Scan(a) => scan(cli, a),
        Command::Scale(a) => scale(cli, a),
        Command::Simulate(a) => simulate(cli, a),
        Command::Plan(a) => plan(cli, a),
        Command::Synth(a) => synth(cli, a),
        Command::Calibrate(a) => calibrate(cli, a),
        Command::Map(a) => map(cli, a),
        Command::Track(a) => track(cli, a),
        Command::Segment(a) => segment(cli, a),
        Command::Batch(a) => batch(cli, a),
        Command::Identify(a) => identify(cli, a),
        Command::Run(a) => run_campaign(cli, a),
        Command::Report(a) => report(cli, a),
        Command::Flight(a) => flight(cli, a),
    }
}

/// Prints `v` as one JSON document.
fn print_json(v: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::input(format!("cannot print JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// With `--json`, prints `json`; else runs `text`, which prints the text output.
fn emit(cli: &Cli, json: &impl Serialize, text: impl FnOnce()) -> Result<()> {
    if cli.json {
        return print_json(json);
    }
    text();
    Ok(())
}

fn progress(cli: &Cli) -> bool {
    !cli.quiet && !cli.json
}

fn glider(g: &GliderArgs) -> Result<Glider> {
    model::load_glider(&g.glider, &g.wing)
}

/// "FILE [WING]", what the model commands' errors and headers name.
fn configuration(g: &GliderArgs) -> String {
    format!("{} [{}]", g.glider.display(), g.wing)
}

fn solve(cli: &Cli, a: &SolveArgs) -> Result<()> {
    let c = a.controls.controls();
    let g = glider(&a.glider)?;
    let sol = model::solve_steady(&g, c);
    let records: Vec<GlideRecord> = sol.glides.iter().map(GlideRecord::from).collect();
    let notes = g.outside_body(c);
    let ga = &a.glider;
    let doc = json!({
        "glider": ga.glider, "wing": ga.wing, "m0_kg": c.m0_kg, "rp1_m": c.rp1_m,
        "solutions": records, "reason": sol.reason, "notes": notes,
    });
    emit(cli, &doc, || {
        print::solutions(&configuration(ga), c, &records, sol.reason.as_deref(), &notes)
    })
}

fn design(cli: &Cli, a: &DesignArgs) -> Result<()> {
    let g = glider(&a.glider)?;
    let d = model::design(&g, a.glide_angle, a.speed).map_err(|e| e.context(configuration(&a.glider)))?;
    let check = GlideRecord::from(&d.check);
    let notes = g.outside_body(d.controls);
    let doc = json!({
        "glide_angle_deg": a.glide_angle.to_degrees(), "speed_m_s": a.speed,
        "m0_kg": d.controls.m0_kg, "rp1_m": d.controls.rp1_m,
        "alpha_deg": d.alpha_rad.to_degrees(), "pitch_deg": d.pitch_rad.to_degrees(), "check": check, "notes": notes,
    });
    emit(cli, &doc, || print::design(a.glide_angle, a.speed, &d, &check, &notes))
}

fn scan(cli: &Cli, a: &ScanArgs) -> Result<()> {
    let m0s = parse_range(&a.m0, Dim::Mass).map_err(|e| e.context("--m0"))?;
    let rp1s = parse_range(&a.rp1, Dim::Length).map_err(|e| e.context("--rp1"))?;
    let s = model::scan(&glider(&a.glider)?, &m0s, &rp1s);
    if let Some(path) = &a.output {
        write_rows(&s.rows, path)?;
    }
    let doc = json!({"controls": s.controls, "with_glide": s.with_glide, "rows": s.rows.len(), "output": a.output});
    emit(cli, &doc, || {
        print::scan(&configuration(&a.glider), &s, a.output.as_deref())
    })
}

fn scale(cli: &Cli, a: &ScaleArgs) -> Result<()> {
    let c = a.controls.controls();
    let scales = parse_list(&a.scales, Dim::Dimensionless).map_err(|e| e.context("--scales"))?;
    let rows = model::scaling_table(&glider(&a.glider)?, c, &scales, a.dive_depth)
        .map_err(|e| e.context(configuration(&a.glider)))?;
    emit(cli, &json!({ "dive_depth_m": a.dive_depth, "rows": rows }), || {
        print::scale(&configuration(&a.glider), c, a.dive_depth, &rows)
    })
}

fn simulate(cli: &Cli, a: &SimulateArgs) -> Result<()> {
    if !(a.duration > 0.0 && a.interval > 0.0) {
        return Err(Error::input("--duration and --interval must be positive"));
    }
    let opts = SimOptions {
        duration_s: a.duration,
        max_depth_m: a.max_depth,
        output_interval_s: a.interval,
        ..Default::default()
    };
    let (samples, stop) = model::simulate(&glider(&a.glider)?, a.controls.controls(), &opts);
    let rows: Vec<SimRow> = samples.iter().map(SimRow::from).collect();
    write_rows(&rows, &a.output)?;
    let last = rows
        .last()
        .ok_or_else(|| Error::input("the simulation returned no sample"))?;
    let doc = json!({
        "output": a.output, "samples": rows.len(), "stop_reason": stop,
        "final": {
            "t_s": last.t_s, "x_m": last.x_m, "z_m": last.z_m, "speed_m_s": last.speed_m_s,
            "pitch_deg": last.pitch_deg, "glide_angle_deg": last.glide_angle_deg.unwrap_or(0.0),
        },
    });
    emit(cli, &doc, || print::simulation(rows.len(), &a.output, stop, last))
}

fn plan(cli: &Cli, a: &PlanArgs) -> Result<()> {
    use glidelab::plan as planning;
    if let Some(csv) = &a.output {
        glidelab::table::Format::of(csv)?; // before the planning's seconds, not after
    }
    let started = std::time::Instant::now();
    let (req, base_spec) = a.files.request()?;
    let plan = planning::plan(&req)?;
    let seconds = started.elapsed().as_secs_f64();
    let written = a
        .output
        .as_deref()
        .map(|csv| planning::write_plan_files(&plan, csv))
        .transpose()?;
    if let (Some(path), Some(base)) = (&a.spec_out, &base_spec) {
        planning::write_spec_with_plan(base, &plan, path)?;
    }
    emit(cli, &plan, || {
        print::plan(&plan, seconds);
        if let (Some(csv), Some((json, figure))) = (&a.output, written) {
            println!(
                "wrote {} (trials), {} and {} (figure)",
                csv.display(),
                json.display(),
                figure.display()
            );
        }
        if let Some(path) = &a.spec_out {
            println!(
                "wrote {}: `glidelab synth {}` makes the campaign with the planned trials",
                path.display(),
                path.display()
            );
        }
    })
}

fn synth(cli: &Cli, a: &SynthArgs) -> Result<()> {
    let campaign = glidelab::synth::spec::load_campaign(&a.spec)?;
    let out = a
        .output
        .clone()
        .unwrap_or_else(|| Path::new("datasets").join(&campaign.spec.name));
    if progress(cli) {
        eprintln!(
            "synth: {} trials of '{}' into {}",
            campaign.spec.plan().len(),
            campaign.spec.name,
            out.display()
        );
    }
    let s = glidelab::synth::synthesize(&campaign, &out, !progress(cli))?;
    emit(cli, &s, || print::synthesis(&s))
}

fn calibrate(cli: &Cli, a: &CalibrateArgs) -> Result<()> {
    let board = calib::load_board(&a.board)?;
    let files = calib::collect_inputs(&a.inputs, a.plane.as_deref())?;
    let opts = calib::CalibOptions {
        chess: a.detector,
        rational: a.rational,
        ..Default::default()
    };
    let c = calib::calibrate(&board, &files, a.plane.as_deref(), &opts)?;
    calib::write_calibration(&a.output, &c, &board)?;
    if let Some(r) = &a.ros {
        glidelab::files::write_atomic(r, calib::ros_camera_info(&c.intrinsics, "glidelab").as_bytes())?;
    }
    if let Some(dir) = &a.diagnostics {
        calib::write_diagnostics(dir, &c, &board, a.plane.as_deref())?;
    }
    let k = &c.intrinsics;
    let rejected: Vec<_> = c
        .views
        .iter()
        .filter(|v| !v.used)
        .map(|v| json!({"image": v.image, "reason": v.reason}))
        .collect();
    let doc = json!({
        "output": a.output, "rms_px": c.rms_px,
        "fx_px": k.fx_px, "fy_px": k.fy_px, "cx_px": k.cx_px, "cy_px": k.cy_px, "distortion": k.coefficients(),
        "views_used": c.views_used(), "views_rejected": rejected, "per_view": c.views, "plane": c.plane,
        "detect_seconds_per_view": c.detect_seconds_per_view, "calibrate_seconds": c.calibrate_seconds,
    });
    emit(cli, &doc, || print::calibration(&a.output, &c))
}

fn map(cli: &Cli, a: &MapArgs) -> Result<()> {
    let cam = glidelab::camera::PlaneCamera::read(&a.calib)?;
    let (x, y) = (a.a, a.b);
    if a.to_pixel {
        let p = cam.project(&[(x, y)])?[0];
        return emit(cli, &json!({"u_px": p.x, "v_px": p.y}), || {
            println!("tank ({x}, {y}) m -> pixel ({:.3}, {:.3})", p.x, p.y)
        });
    }
    let q = cam.pixel_to_plane(&glidelab::camera::points(&[(x, y)]))?[0]
        .ok_or_else(|| Error::input(format!("pixel ({x}, {y}): its ray does not meet the glide plane")))?;
    emit(cli, &json!({"x_m": q.0, "z_m": q.1}), || {
        println!("pixel ({x}, {y}) -> tank X = {:.5} m, Z = {:.5} m", q.0, q.1)
    })
}

fn track(cli: &Cli, a: &TrackArgs) -> Result<()> {
    let glider_length_m = a
        .glider
        .as_deref()
        .map(model::GliderFile::load)
        .transpose()?
        .map(|g| g.body.length_m);
    let opts = glidelab::track::TrackOptions {
        fps: a.fps,
        pitch_offset_deg: a.pitch_offset,
        min_area_px: a.min_area,
        snapshots: a.snapshots.clone(),
        progress: progress(cli),
        polarity: a.polarity,
        annotate: a.annotate.clone(),
        glider_length_m,
        ..Default::default()
    };
    let cam = glidelab::camera::PlaneCamera::read(&a.calib)?;
    let (rows, s) = glidelab::track::track_video(&a.video, &cam, &opts)?;
    glidelab::artifact::write_track(&rows, &a.output)?;
    emit(cli, &s, || print::track(&a.video, &s, &a.output))
}

fn segment(cli: &Cli, a: &SegmentArgs) -> Result<()> {
    let (seg, warnings) = pipeline::segment_track(&a.track, a.log.as_deref(), a.campaign.as_deref())?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    emit(cli, &seg, || print::segments(&seg))
}

fn batch(cli: &Cli, a: &JobArgs) -> Result<()> {
    let (c, opts) = campaign_job(cli, a)?;
    let s = pipeline::run_batch(&c, &opts)?;
    emit(cli, &s, || print::batch(&s))
}

fn flight(cli: &Cli, a: &FlightArgs) -> Result<()> {
    use glidelab::flight::fit::{FitOptions, Parameter};
    use glidelab::flight::mask::{DepthLimit, MaskOptions};
    use glidelab::flight::{self as fl, FlightRequest};
    let parameters = fl::parse_parameters(&a.fit)?;
    let use_speed = match a.speed {
        SpeedUse::Yes => true,
        SpeedUse::No => false,
        SpeedUse::Auto => parameters.contains(&Parameter::ClAlpha),
    };
    let limit = |text: &str, name: &str| DepthLimit::parse(text).map_err(|e| Error::parameter(name, e.to_string()));
    let req = FlightRequest {
        inputs: a.logs.clone(),
        glider: a.glider.clone(),
        columns: a.columns.clone(),
        wing: a.wing.clone(),
        reference_density: a.rho0,
        buoyancy: a.buoyancy,
        fit: FitOptions {
            parameters,
            kind: fl::model_kind(&a.model, a.step)?,
            weighting: a.weights,
            use_speed,
        },
        masks: MaskOptions {
            min_depth: limit(&a.min_depth, "min_depth")?,
            max_depth: a.max_depth.as_deref().map(|m| limit(m, "max_depth")).transpose()?,
            above_bottom: limit(&a.above_bottom, "above_bottom")?,
            min_pitch_rad: a.min_pitch,
            turns: !a.keep_turns,
        },
    };
    let outcome = fl::flight(&req)?;
    let files = fl::write(&outcome, &a.output)?;
    emit(cli, &outcome.report, || print::flight(&outcome.report, &files))
}

fn identify(cli: &Cli, a: &IdentifyArgs) -> Result<()> {
    use glidelab::identify::{describe, write_identification, IdentifyFiles};
    let file = model::GliderFile::load(&a.glider.glider)?;
    let files = IdentifyFiles {
        method: a.method,
        segments: a.segments.clone(),
        campaign: a.campaign.clone(),
        tracks: a.tracks.clone(),
        fit: a.fit.clone(),
        pitch: a.pitch,
        current: a.current,
        chain: a.chain,
    };
    let (id, source) = files.identify(&file, &a.glider.wing)?;
    write_identification(&a.output, &file, &id, &source)?;
    emit(cli, &id, || {
        print!("{}", describe(&id));
        println!(
            "glider file with the identified wing set: {} (report {})",
            a.output.display(),
            a.output.with_extension("json").display()
        );
    })
}

fn run_campaign(cli: &Cli, a: &JobArgs) -> Result<()> {
    let (c, opts) = campaign_job(cli, a)?;
    let s = pipeline::run(&c, &opts)?;
    emit(cli, &s, || print::run(&s))
}

fn report(cli: &Cli, a: &ReportArgs) -> Result<()> {
    let c = Campaign::load(&a.campaign)?;
    let out = OutputDir::new(c.output_dir(a.output.as_deref()));
    let page = glidelab::report::write(&glidelab::report::ReportData::load(&c, out)?)?;
    emit(cli, &json!({"report": page}), || println!("report: {}", page.display()))
}

/// The campaign of `batch` and `run`, and their options (output under reports/<name> by default).
fn campaign_job(cli: &Cli, a: &JobArgs) -> Result<(Campaign, BatchOptions)> {
    let c = Campaign::load(&a.campaign)?;
    let out = c.output_dir(a.output.as_deref());
    Ok((
        c,
        BatchOptions {
            out,
            threads: a.threads,
            progress: progress(cli),
            force: a.force,
        },
    ))
}
