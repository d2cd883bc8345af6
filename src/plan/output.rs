//! The plan's files: [`write_plan`] writes a [`Plan`] as JSON and its trials as CSV,
//! [`write_plan_files`] those and the figure of `glidelab plan -o`, and
//! [`spec_with_plan`] / [`write_spec_with_plan`] append its trials to a synth spec
//! ([`CampaignSpec`]) so that the plan can be tried end to end.

use std::path::{Path, PathBuf};

use crate::artifact::Plan;
use crate::error::{Error, Result};
use crate::synth::spec::{Campaign as SynthCampaign, CampaignSpec, TrialSpec};

/// Writes the plan as JSON at `path` and its trials as CSV beside it (same stem), atomically.
pub fn write_plan(plan: &Plan, path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        crate::files::create_dir_all(dir)?;
    }
    crate::table::write_rows(&plan.trials, &path.with_extension("csv"))?;
    crate::files::write_json(path, plan)
}

/// The files of `glidelab plan -o CSV`: the trials at `csv`, the plan as JSON beside it (same
/// stem) and its figure ([`super::figure::plan_figure`], same stem, .png), each atomically.
/// Returns the JSON's and the figure's paths.
pub fn write_plan_files(plan: &Plan, csv: &Path) -> Result<(PathBuf, PathBuf)> {
    // A path no table can be written at is refused before anything is written.
    crate::table::Format::of(csv)?;
    let json = csv.with_extension("json");
    write_plan(plan, &json)?;
    if json.with_extension("csv") != csv {
        crate::table::write_rows(&plan.trials, csv)?;
    }
    super::figure::plan_figure(plan, &csv.with_extension(""))?;
    Ok((json, csv.with_extension("png")))
}

/// Writes the synth spec `base` with the plan's trials appended ([`spec_with_plan`]) to `path`
/// (atomically), its glider path rewritten to be found from there.
pub fn write_spec_with_plan(base: &SynthCampaign, plan: &Plan, path: &Path) -> Result<()> {
    let mut spec = spec_with_plan(&base.spec, plan);
    let here = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let there = base
        .spec_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let same = |a: &Path, b: &Path| {
        a.canonicalize()
            .ok()
            .zip(b.canonicalize().ok())
            .is_some_and(|(a, b)| a == b)
    };
    if !same(here, there) {
        spec.glider = base
            .glider_path
            .canonicalize()
            .map_err(|e| Error::io(&base.glider_path, "cannot resolve the glider file", e))?;
    }
    let text = toml::to_string(&spec).map_err(|e| Error::input(format!("cannot write the spec: {e}")))?;
    let head = format!(
        "# {} with the {} trials `glidelab plan` chose for wing set {} appended ({}-optimal, {} method).\n",
        base.spec_path.display(),
        plan.trials.len(),
        plan.wing,
        plan.criterion.to_uppercase(),
        plan.method
    );
    crate::files::write_atomic(path, (head + &text).as_bytes())
}

/// The synth spec `base` with the plan's trials appended (one `[[trials]]` entry per setting, in
/// the plan's order of first appearance): its existing trials keep their ids and their noise.
pub fn spec_with_plan(base: &CampaignSpec, plan: &Plan) -> CampaignSpec {
    let mut spec = base.clone();
    spec.trials
        .extend(plan.settings().into_iter().map(|(t, repeats)| TrialSpec {
            wing: t.wing.clone(),
            m0_kg: t.m0_kg,
            rp1_m: t.rp1_m,
            repeats,
        }));
    spec
}
