//! The code's shape, held by tests: the library's top-level modules import each other without a
//! cycle, files stay small, functions short and lines narrow, the command line does not grow back
//! into a second library, and the files users' scripts read keep their documented columns.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use glidelab::artifact::{SegmentRow, SummaryRow, TrackRow};
use glidelab::table::column_names;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The library's top-level module of a file under src/ (None for the command line).
fn module_of(p: &Path) -> Option<String> {
    let rel = p.strip_prefix("src").unwrap();
    let first = rel.components().next()?.as_os_str().to_string_lossy().to_string();
    if first == "bin" || first == "lib.rs" {
        return None;
    }
    Some(first.trim_end_matches(".rs").to_string())
}

/// Which top-level modules each module uses (`crate::x` anywhere in its files, `super::` aside).
fn dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let Some(m) = module_of(&f) else { continue };
        // Code only: doc comments may name any module.
        let text: String = std::fs::read_to_string(&f)
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let entry = deps.entry(m.clone()).or_default();
        for (i, _) in text.match_indices("crate::") {
            let rest = &text[i + "crate::".len()..];
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !name.is_empty() && name != m {
                entry.insert(name);
            }
        }
        // `use crate::{a, b}` groups.
        for (i, _) in text.match_indices("use crate::{") {
            let rest = &text[i + "use crate::{".len()..];
            let group = &rest[..rest.find('}').unwrap_or(0)];
            for name in group
                .split(',')
                .map(|s| s.trim().split("::").next().unwrap_or("").to_string())
            {
                if !name.is_empty() && name != m {
                    entry.insert(name);
                }
            }
        }
    }
    deps
}

#[test]
fn the_modules_import_each_other_without_a_cycle() {
    let deps = dependencies();
    for (m, d) in &deps {
        eprintln!("{m:>10} -> {}", d.iter().cloned().collect::<Vec<_>>().join(", "));
    }
    // Depth-first search for a back edge.
    fn visit(m: &str, deps: &BTreeMap<String, BTreeSet<String>>, path: &mut Vec<String>, done: &mut BTreeSet<String>) {
        if done.contains(m) {
            return;
        }
        if let Some(i) = path.iter().position(|p| p == m) {
            panic!("import cycle: {} -> {m}", path[i..].join(" -> "));
        }
        path.push(m.to_string());
        for d in deps.get(m).into_iter().flatten() {
            visit(d, deps, path, done);
        }
        path.pop();
        done.insert(m.to_string());
    }
    let mut done = BTreeSet::new();
    for m in deps.keys() {
        visit(m, &deps, &mut Vec::new(), &mut done);
    }
    // The layering the overview in src/lib.rs describes.
    let uses = |a: &str, b: &str| deps.get(a).is_some_and(|d| d.contains(b));
    assert!(
        !uses("campaign", "pipeline") && !uses("campaign", "segment") && !uses("campaign", "calib"),
        "campaign.rs is configuration only"
    );
    assert!(!uses("onboard", "campaign"), "the log reader does not know campaigns");
    assert!(!uses("model", "artifact") && !uses("artifact", "pipeline") && !uses("report", "pipeline"));
}

#[test]
fn files_are_small_and_the_command_line_is_thin() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    for f in &files {
        let n = std::fs::read_to_string(f).unwrap().lines().count();
        assert!(n <= 800, "{} has {n} lines", f.display());
    }
    let main = std::fs::read_to_string("src/bin/glidelab/main.rs")
        .unwrap()
        .lines()
        .count();
    assert!(main < 450, "main.rs has {main} lines");
}

/// The longest function body allowed in src/ (lines from `fn` to its closing brace): longer ones
/// are split into named steps, as `plan::plan` is.
const MAX_FUNCTION_LINES: usize = 120;
/// The widest line allowed in the code (rustfmt.toml's max_width; comments and strings too).
const MAX_LINE_COLUMNS: usize = 120;

/// Every function and method of a file, with its first line and its length in lines.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    use syn::visit::Visit;
    struct Lengths(Vec<(String, usize, usize)>);
    impl Lengths {
        fn add(&mut self, name: &syn::Ident, sig: &syn::Signature, block: &syn::Block) {
            let first = sig.fn_token.span.start().line;
            let last = block.brace_token.span.close().end().line;
            self.0.push((name.to_string(), first, last + 1 - first));
        }
    }
    impl<'a> Visit<'a> for Lengths {
        fn visit_item_fn(&mut self, f: &'a syn::ItemFn) {
            self.add(&f.sig.ident, &f.sig, &f.block);
            syn::visit::visit_item_fn(self, f);
        }
        fn visit_impl_item_fn(&mut self, f: &'a syn::ImplItemFn) {
            self.add(&f.sig.ident, &f.sig, &f.block);
            syn::visit::visit_impl_item_fn(self, f);
        }
    }
    let file = syn::parse_file(text).unwrap();
    let mut v = Lengths(Vec::new());
    v.visit_file(&file);
    v.0
}

#[test]
fn functions_are_short_and_lines_narrow() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut measured = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (name, line, n) in functions(&text) {
            assert!(
                n <= MAX_FUNCTION_LINES,
                "{}:{line}: fn {name} has {n} lines",
                f.display()
            );
            measured += 1;
        }
    }
    assert!(
        measured > 500,
        "only {measured} functions found: the parser missed most of them"
    );
    for dir in ["src", "tests", "benches", "examples"] {
        rust_files(Path::new(dir), &mut files);
    }
    for f in &files {
        for (i, l) in std::fs::read_to_string(f).unwrap().lines().enumerate() {
            let w = l.chars().count();
            assert!(w <= MAX_LINE_COLUMNS, "{}:{}: {w} columns", f.display(), i + 1);
        }
    }
}

/// The measure itself: a function of known length, methods included.
#[test]
fn the_function_measure_counts_lines_from_fn_to_the_closing_brace() {
    let text = "fn a() {\n    let x = 1;\n}\n\nimpl S {\n    fn b(&self) -> u8 {\n        0\n    }\n}\n";
    assert_eq!(functions(text), [("a".to_string(), 1, 3), ("b".to_string(), 6, 3)]);
}

#[test]
fn no_string_errors_lost_paths_or_second_opencv_converters() {
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for bad in ["fn cv(", "to_str().unwrap_or_default()"] {
            assert!(!text.contains(bad), "{} has {bad:?}", f.display());
        }
        for (i, l) in text.lines().enumerate() {
            assert!(
                !(l.contains("Result<") && l.contains(", String>")),
                "{}:{}: a Result with a String error: {l}",
                f.display(),
                i + 1
            );
        }
    }
}

/// Users' scripts read these columns by name (README, "Outputs of batch and run"); a field renamed
/// in the row type renames the column, and this test says so.
#[test]
fn the_tables_keep_their_documented_columns() {
    assert_eq!(
        column_names::<SegmentRow>(),
        [
            "trial_id",
            "wing",
            "phase",
            "m0_kg",
            "rp1_m",
            "repeat",
            "steady",
            "speed_m_s",
            "speed_se_m_s",
            "glide_angle_deg",
            "glide_angle_se_deg",
            "horizontal_speed_m_s",
            "horizontal_speed_se_m_s",
            "vertical_speed_m_s",
            "vertical_speed_se_m_s",
            "pitch_deg",
            "pitch_se_deg",
            "log_pitch_deg",
            "log_pitch_se_deg",
            "alpha_deg",
            "alpha_se_deg",
            "depth_from_m",
            "depth_to_m",
            "distance_m",
            "duration_s",
            "t_from_s",
            "t_to_s",
            "log_offset_s",
            "log_drift_ppm",
            "log_depth_rms_m",
            "reason"
        ]
    );
    assert_eq!(
        column_names::<SummaryRow>(),
        [
            "wing",
            "phase",
            "m0_kg",
            "rp1_m",
            "n",
            "speed_m_s_mean",
            "speed_m_s_sd",
            "glide_angle_deg_mean",
            "glide_angle_deg_sd",
            "pitch_deg_mean",
            "pitch_deg_sd",
            "log_pitch_deg_mean",
            "log_pitch_deg_sd",
            "alpha_deg_mean",
            "alpha_deg_sd"
        ]
    );
    assert_eq!(
        column_names::<TrackRow>(),
        [
            "frame",
            "t_s",
            "u_px",
            "v_px",
            "x_m",
            "z_m",
            "pitch_deg",
            "area_px",
            "area_m2",
            "length_m",
            "quality",
            "offset_m",
            "sigma_m"
        ]
    );
}
