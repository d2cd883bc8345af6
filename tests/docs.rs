//! The manual's links and commands, held: every relative link of README.md, CHANGELOG.md and
//! docs/*.md resolves (its file, and its heading where it names one); every command they show
//! names what exists (a glidelab command line glidelab parses, a test, an example, a bench, a
//! script, a make target); and the commands whose inputs ship with the repository print what the
//! README shows.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The documents a user reads, with their text.
fn documents() -> Vec<(PathBuf, String)> {
    let mut paths = vec![PathBuf::from("README.md"), PathBuf::from("CHANGELOG.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir("docs")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    paths.extend(docs);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, text)
        })
        .collect()
}

/// A heading's anchor as GitHub makes it: lower case, spaces to dashes, other punctuation dropped.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a markdown text's headings (outside code blocks).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut in_code = false;
    for l in text.lines() {
        if l.starts_with("```") {
            in_code = !in_code;
        } else if !in_code && l.starts_with('#') {
            out.insert(anchor(l.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of the markdown links `[text](target)` of a text, outside code.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    for l in text.lines() {
        if l.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        let mut rest = l;
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            out.push(after[..end].to_string());
            rest = &after[end..];
        }
    }
    out
}

#[test]
fn every_link_resolves() {
    let docs = documents();
    let mut checked = 0;
    for (path, text) in &docs {
        let dir = path.parent().unwrap_or(Path::new(""));
        for target in links(text) {
            if target.starts_with("http://") || target.starts_with("https://") || target.starts_with("mailto:") {
                continue;
            }
            let (file, section) = match target.split_once('#') {
                Some((f, s)) => (f, Some(s)),
                None => (target.as_str(), None),
            };
            let resolved = if file.is_empty() { path.clone() } else { dir.join(file) };
            assert!(resolved.exists(), "{}: link to {target}: no such file", path.display());
            if let Some(s) = section {
                let text = std::fs::read_to_string(&resolved).unwrap();
                assert!(
                    anchors(&text).contains(s),
                    "{}: link to {target}: no heading '{s}' in {}",
                    path.display(),
                    resolved.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} links found");
}

/// One command as a document shows it: the words of its line (with `\` continuations joined) and
/// the output lines shown after it (in a fenced block, lines up to the next `$` line).
struct Shown {
    words: Vec<String>,
    output: Vec<String>,
}

/// Splits a shell line into words (plain, no quotes or variables are used in the documents);
/// a `#` word starts a comment.
fn words(line: &str) -> Vec<String> {
    line.split_whitespace()
        .take_while(|w| !w.starts_with('#'))
        .map(str::to_string)
        .collect()
}

/// Every command shown in a fenced block of a document: `$ command` lines (with the output after
/// them), and in ```sh blocks every line.
fn commands(text: &str) -> Vec<Shown> {
    let mut out: Vec<Shown> = Vec::new();
    let (mut in_code, mut sh, mut pending) = (false, false, String::new());
    // The `$` command of this block whose output the following lines show.
    let mut showing: Option<usize> = None;
    for l in text.lines() {
        if l.starts_with("```") {
            in_code = !in_code;
            sh = in_code && l.trim() == "```sh";
            showing = None;
            continue;
        }
        if !in_code {
            continue;
        }
        let line = if !pending.is_empty() {
            l.trim().to_string()
        } else if let Some(c) = l.strip_prefix("$ ") {
            showing = (!sh).then_some(out.len());
            c.to_string()
        } else if sh && !l.trim().is_empty() {
            l.to_string()
        } else {
            if let Some(i) = showing.filter(|_| !l.trim().is_empty()) {
                out[i].output.push(l.to_string());
            }
            continue;
        };
        if let Some(first) = line.strip_suffix('\\') {
            pending.push_str(first);
            pending.push(' ');
            continue;
        }
        pending.push_str(&line);
        out.push(Shown {
            words: words(&pending),
            output: Vec::new(),
        });
        pending.clear();
    }
    out
}

/// Inline commands too: `` `cargo ...` `` and `` `make ...` `` spans outside code blocks.
fn inline_commands(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut in_code = false;
    for l in text.lines() {
        if l.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        for (k, span) in l.split('`').enumerate() {
            if k % 2 == 1 && (span.starts_with("cargo ") || span.starts_with("make ")) {
                out.push(words(span));
            }
        }
    }
    out
}

fn glidelab(args: &[String], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Checks that a non-glidelab command names what exists: a test target (and its test), an
/// example, a bench, a script, a make target.
fn check_tool_command(doc: &Path, w: &[String]) {
    let at = |i: usize| w.get(i).map(String::as_str).unwrap_or("");
    let arg_after = |flag: &str| w.iter().position(|x| x == flag).map(|i| at(i + 1).to_string());
    let makefile = std::fs::read_to_string("Makefile").unwrap();
    match at(0) {
        "cargo" => {
            if let Some(t) = arg_after("--test") {
                let file = format!("tests/{t}.rs");
                let text = std::fs::read_to_string(&file).unwrap_or_else(|_| panic!("{}: no {file}", doc.display()));
                let i = w.iter().position(|x| x == "--test").unwrap();
                if let Some(filter) = w.get(i + 2).filter(|f| !f.starts_with('-')) {
                    assert!(
                        text.contains(&format!("fn {filter}")),
                        "{}: no test {filter} in {file}",
                        doc.display()
                    );
                }
            }
            if let Some(e) = arg_after("--example") {
                assert!(
                    Path::new(&format!("examples/{e}.rs")).exists(),
                    "{}: no example {e}",
                    doc.display()
                );
            }
            if let Some(b) = arg_after("--bench") {
                assert!(
                    Path::new(&format!("benches/{b}.rs")).exists(),
                    "{}: no bench {b}",
                    doc.display()
                );
            }
        }
        "make" => {
            for target in w[1..].iter().filter(|t| !t.contains('=')) {
                assert!(
                    makefile.lines().any(|l| l.starts_with(&format!("{target}:"))),
                    "{}: no make target {target}",
                    doc.display()
                );
            }
        }
        s if s.starts_with("benches/") => {
            assert!(Path::new(s).exists(), "{}: no script {s}", doc.display());
        }
        _ => {}
    }
}

/// Every glidelab command line shown parses: its subcommand, flags and values exist (clap checks
/// them before it prints the help that `--help` at the end asks for).
#[test]
fn every_command_shown_names_what_exists() {
    let mut glidelab_lines = 0;
    for (doc, text) in documents() {
        for shown in commands(&text) {
            let w = &shown.words;
            let tool = w.first().map(String::as_str).unwrap_or("");
            if tool == "glidelab" {
                let mut args = w[1..].to_vec();
                args.push("--help".into());
                let out = glidelab(&args, Path::new("."));
                assert!(
                    out.status.success(),
                    "{}: glidelab {}: {}",
                    doc.display(),
                    w[1..].join(" "),
                    String::from_utf8_lossy(&out.stderr)
                );
                glidelab_lines += 1;
            } else {
                check_tool_command(&doc, w);
            }
        }
        for w in inline_commands(&text) {
            check_tool_command(&doc, &w);
        }
    }
    assert!(
        glidelab_lines >= 15,
        "only {glidelab_lines} glidelab command lines found"
    );
}

/// Options whose value is a file or folder the command writes.
const OUTPUT_OPTIONS: [&str; 7] = [
    "-o",
    "--output",
    "--ros",
    "--diagnostics",
    "--spec-out",
    "--snapshots",
    "--annotate",
];

/// A line with its timings masked ("0.009 s" as "? s"), which vary from run to run.
fn untimed(line: &str) -> String {
    let w: Vec<&str> = line.split(' ').collect();
    let seconds = |n: &str| {
        n.strip_prefix('s')
            .is_some_and(|rest| !rest.starts_with(char::is_alphabetic))
    };
    let mut out = Vec::with_capacity(w.len());
    for (i, word) in w.iter().enumerate() {
        let timed = w.get(i + 1).is_some_and(|n| seconds(n)) && word.parse::<f64>().is_ok();
        out.push(if timed { "?" } else { word });
    }
    out.join(" ")
}

/// The files the repository ships (git's index); None where git cannot tell.
fn shipped() -> Option<BTreeSet<String>> {
    let out = Command::new("git").args(["ls-files"]).output().ok()?;
    out.status.success().then(|| {
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_string)
            .collect()
    })
}

/// Whether `path` is a file the repository ships, or a folder of them (where git cannot tell,
/// whether it exists).
fn ships(path: &str, files: &Option<BTreeSet<String>>) -> bool {
    match files {
        Some(f) => {
            f.contains(path)
                || f.iter()
                    .any(|x| x.starts_with(&format!("{}/", path.trim_end_matches('/'))))
        }
        None => Path::new(path).exists(),
    }
}

/// The commands whose inputs ship with the repository run, and print what the document shows.
#[test]
fn shown_outputs_are_what_glidelab_prints() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("docs-commands");
    std::fs::create_dir_all(&tmp).unwrap();
    let files = shipped();
    let mut compared = 0;
    for (doc, text) in documents() {
        for shown in commands(&text) {
            let w = &shown.words;
            if w.first().map(String::as_str) != Some("glidelab") || shown.output.is_empty() {
                continue;
            }
            // Inputs: every word that names a path; outputs go to the temporary folder.
            let mut args = Vec::new();
            let mut runnable = true;
            let mut outputs = Vec::new();
            for (i, a) in w[1..].iter().enumerate() {
                let is_output = i > 0 && OUTPUT_OPTIONS.contains(&w[i].as_str());
                if is_output {
                    let to = tmp.join(a).display().to_string();
                    outputs.push((to.clone(), a.clone()));
                    args.push(to);
                } else if a.contains('*') {
                    let (dir, pattern) = a.rsplit_once('/').unwrap();
                    let (pre, post) = pattern.split_once('*').unwrap();
                    let mut found: Vec<String> = std::fs::read_dir(dir)
                        .map(|d| {
                            d.flatten()
                                .map(|e| e.file_name().to_string_lossy().into_owned())
                                .collect()
                        })
                        .unwrap_or_default();
                    found.retain(|f| f.starts_with(pre) && f.ends_with(post));
                    found.sort();
                    runnable &= !found.is_empty() && ships(dir, &files);
                    args.extend(found.into_iter().map(|f| format!("{dir}/{f}")));
                } else {
                    runnable &= !a.contains('/') || a.starts_with('-') || ships(a, &files);
                    args.push(a.clone());
                }
            }
            if !runnable {
                continue;
            }
            let out = glidelab(&args, Path::new("."));
            let mut printed = String::from_utf8_lossy(&out.stdout).into_owned();
            for (to, from) in &outputs {
                printed = printed.replace(to, from);
            }
            assert!(
                out.status.success(),
                "{}: {}",
                doc.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            let got: Vec<String> = printed.lines().map(untimed).collect();
            let want: Vec<String> = shown.output.iter().map(|l| untimed(l)).collect();
            assert_eq!(got, want, "{}: glidelab {}", doc.display(), w[1..].join(" "));
            compared += 1;
        }
    }
    assert!(compared >= 6, "only {compared} outputs compared");
}

#[test]
fn the_checks_find_what_they_look_for() {
    assert_eq!(anchor("The demo campaign"), "the-demo-campaign");
    assert_eq!(
        anchor("track: the glider in every frame"),
        "track-the-glider-in-every-frame"
    );
    assert_eq!(links("see [a](b.md#c) and [d](e)"), ["b.md#c", "e"]);
    let shown = commands("```\n$ glidelab solve \\\n  --m0 20g\nout 1\n```\n```toml\nk = 1\n```\n");
    assert_eq!(shown[0].words, ["glidelab", "solve", "--m0", "20g"]);
    assert_eq!(shown[0].output, ["out 1"], "the output ends with its block");
    assert_eq!(
        untimed("detection 0.009 s per view, t = 19.00 s,"),
        "detection ? s per view, t = ? s,"
    );
    assert_eq!(untimed("in 69.4 s; 21 steady descents"), "in ? s; 21 steady descents");
}
