//! Nothing lost, nothing half-written: `glidelab batch` killed at many points and rerun gives the
//! outputs of an uninterrupted run; a second batch on a folder in use fails at once, naming the
//! lock; a full disk fails by name and leaves no incomplete file where a reader would take it for a
//! complete one.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_glidelab");

/// The tests' campaign, made once per test process (the tests run in parallel and must not write
/// its spec or folder at the same time).
fn campaign() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = common::tmp().join("robust-campaign");
        let _ = std::fs::remove_dir_all(&dir);
        common::make(&common::variant("robust", |t| t), &dir);
        dir
    })
    .clone()
}

fn batch(campaign: &Path, out: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(["-q", "batch"])
        .arg(campaign)
        .arg("-o")
        .arg(out)
        .args(["--threads", "2"])
        .output()
        .unwrap()
}

/// Every file under `dir` (relative path to bytes), without the lock file; status.json without the
/// fields that say how this run went rather than what it found (its clock and what it reused).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if rel == ".glidelab.lock" {
                continue;
            }
            let mut bytes = std::fs::read(&p).unwrap();
            if rel == "status.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                for s in v.as_array_mut().unwrap() {
                    let o = s.as_object_mut().unwrap();
                    o.remove("track_seconds");
                    o.remove("track_reused");
                }
                bytes = serde_json::to_vec(&v).unwrap();
            }
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// What a crash may leave: files at their final names that are complete (the same bytes as the
/// uninterrupted run's, since glidelab is deterministic), and hidden temporary files.
fn only_complete_files(left: &BTreeMap<String, Vec<u8>>, reference: &BTreeMap<String, Vec<u8>>, what: &str) {
    for (name, bytes) in left {
        let base = Path::new(name).file_name().unwrap().to_string_lossy().into_owned();
        if base.starts_with(glidelab::files::TEMP_PREFIX) {
            continue;
        }
        let Some(r) = reference.get(name) else {
            panic!("{what}: {name} is not an output of an uninterrupted run")
        };
        assert!(
            name == "status.json" || bytes == r,
            "{what}: {name} is left incomplete or different"
        );
    }
}

#[test]
fn a_batch_killed_anywhere_and_rerun_gives_the_uninterrupted_outputs() {
    let c = campaign();
    let root = common::tmp().join("robust-kill");
    let _ = std::fs::remove_dir_all(&root);
    let reference_dir = root.join("reference");
    let started = std::time::Instant::now();
    assert!(batch(&c, &reference_dir).status.success());
    let whole = started.elapsed();
    let reference = files(&reference_dir);
    assert!(reference.len() > 10 && reference.contains_key("segments.csv"));
    // Kill points spread over the whole run, from start-up to the last tables.
    let mut killed_mid_run = 0;
    for k in 0..10 {
        let out = root.join(format!("killed-{k}"));
        let mut child = Command::new(BIN)
            .args(["-q", "batch"])
            .arg(&c)
            .arg("-o")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(whole.mul_f64(0.05 + 0.1 * k as f64));
        let finished = child.try_wait().unwrap().is_some();
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        if out.is_dir() {
            only_complete_files(&files(&out), &reference, &format!("after a kill at point {k}"));
        }
        killed_mid_run += usize::from(!finished);
        let rerun = batch(&c, &out);
        assert!(
            rerun.status.success(),
            "rerun {k}: {}",
            String::from_utf8_lossy(&rerun.stderr)
        );
        let after = files(&out);
        assert_eq!(
            after.keys().collect::<Vec<_>>(),
            reference.keys().collect::<Vec<_>>(),
            "rerun {k}: the files"
        );
        for (name, bytes) in &after {
            assert!(
                bytes == &reference[name],
                "rerun {k}: {name} differs from the uninterrupted run's"
            );
        }
    }
    assert!(
        killed_mid_run >= 5,
        "only {killed_mid_run} of the kills hit a running batch"
    );
}

#[test]
fn a_second_batch_on_a_folder_in_use_fails_naming_the_lock() {
    let c = campaign();
    let out = common::tmp().join("robust-lock");
    let _ = std::fs::remove_dir_all(&out);
    let lock = glidelab::files::lock_dir(&out).unwrap();
    let o = batch(&c, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains(".glidelab.lock") && err.contains(&format!("process {}", std::process::id())),
        "{err}"
    );
    assert!(
        !out.join("segments.csv").exists() && !out.join("camera.yaml").exists(),
        "the second batch wrote nothing"
    );
    drop(lock);
    assert!(
        batch(&c, &out).status.success(),
        "the folder is free again once its holder is gone"
    );
}

/// A full disk: a small tmpfs where this machine lets us mount one (as root), else a file-size
/// limit (RLIMIT_FSIZE, with SIGXFSZ ignored so that writes fail instead of killing the process).
#[test]
fn a_full_disk_fails_by_name_and_leaves_nothing_incomplete() {
    let c = campaign();
    let root = common::tmp().join("robust-full");
    let _ = std::fs::remove_dir_all(&root);
    let reference_dir = root.join("reference");
    assert!(batch(&c, &reference_dir).status.success());
    let reference = files(&reference_dir);
    let mut failures = 0;
    for kb in [64, 400, 900] {
        let mount = root.join(format!("disk-{kb}k"));
        std::fs::create_dir_all(&mount).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kb}k"), "tmpfs"])
            .arg(&mount)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        let out = mount.join("out");
        let o = if mounted {
            batch(&c, &out)
        } else {
            let script = format!(
                "trap '' XFSZ; ulimit -f {}; exec \"$0\" -q batch \"$1\" -o \"$2\" --threads 2",
                kb / 4
            );
            Command::new("sh")
                .args(["-c", &script, BIN])
                .arg(&c)
                .arg(&out)
                .output()
                .unwrap()
        };
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let status_text = std::fs::read_to_string(out.join("status.json")).unwrap_or_default();
        if !o.status.success() || status_text.contains("\"failed\"") {
            failures += 1;
            let said = format!("{err}{status_text}");
            assert!(
                said.contains(&out.display().to_string()),
                "{kb} kB: the error names the file: {said}"
            );
            assert!(
                said.contains("No space left") || said.contains("too large"),
                "{kb} kB: the error says why: {said}"
            );
        }
        if out.is_dir() {
            let left = files(&out);
            // A failed trial's row says it failed; every other file is complete.
            let left: BTreeMap<String, Vec<u8>> = left
                .into_iter()
                .filter(|(n, _)| {
                    !matches!(n.as_str(), "segments.csv" | "summary.csv")
                        || o.status.success() && !status_text.contains("\"failed\"")
                })
                .collect();
            only_complete_files(&left, &reference, &format!("{kb} kB disk"));
        }
        if mounted {
            let _ = Command::new("umount").arg(&mount).status();
        }
    }
    assert!(failures >= 1, "no disk size made the batch fail");
}

/// An empty file and a text file where videos should be: both trials fail, each naming its file,
/// in a campaign folder whose name has spaces (and, on Unix, a byte that is not UTF-8, which
/// OpenCV cannot open: the error shows the path).
#[test]
fn bad_videos_and_awkward_paths_fail_by_name() {
    let c = campaign();
    let root = common::tmp().join("robust-paths");
    let _ = std::fs::remove_dir_all(&root);
    let spaced = root.join("tank day 3");
    common::copy_dir(&c, &spaced);
    let campaign = glidelab::campaign::Campaign::load(&spaced).unwrap();
    std::fs::write(&campaign.trials[0].video, b"").unwrap();
    std::fs::write(&campaign.trials[1].video, b"this is not a video\n").unwrap();
    let out = spaced.join("out put");
    let o = batch(&spaced, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let status: Vec<glidelab::artifact::TrialStatus> = glidelab::files::read_json(&out.join("status.json")).unwrap();
    for (s, t) in status.iter().zip(&campaign.trials) {
        let e = s.error.clone().unwrap_or_default();
        assert!(
            !s.ok() && e.contains(&t.video.display().to_string()) && e.contains("cannot open this file as a video"),
            "{e}"
        );
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let odd = root.join(std::ffi::OsStr::from_bytes(b"tank \xff"));
        common::copy_dir(&c, &odd);
        let o = batch(&odd, &root.join("odd-out"));
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        let status = std::fs::read_to_string(root.join("odd-out/status.json")).unwrap_or_default();
        let said = format!("{err}{status}");
        assert!(
            said.contains("not valid UTF-8") && said.contains("tank \u{fffd}"),
            "{said}"
        );
    }
}
