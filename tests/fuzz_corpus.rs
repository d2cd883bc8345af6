//! Replays every input of the fuzz corpora through the fuzz targets' bodies: the seed corpora
//! (the shipped files) and every input a fuzzing run ever found wrong (fuzz/regressions/), so that
//! CI checks in seconds what `make fuzz` checks for hours. Each body may return errors; none may
//! panic.

#[path = "../fuzz/fuzz_targets/bodies.rs"]
mod bodies;

use std::path::Path;

#[test]
fn every_corpus_input_parses_or_fails_cleanly() {
    let mut replayed = 0;
    for (name, body) in bodies::TARGETS {
        for set in ["seeds", "regressions", "corpus"] {
            let dir = Path::new("fuzz").join(set).join(name);
            let Ok(rd) = std::fs::read_dir(&dir) else { continue };
            for e in rd.flatten() {
                // (A running fuzzer may remove an input of its corpus meanwhile.)
                let Ok(data) = std::fs::read(e.path()) else { continue };
                let ok = std::panic::catch_unwind(|| body(&data)).is_ok();
                assert!(ok, "{name}: {} panicked", e.path().display());
                replayed += 1;
            }
        }
        assert!(Path::new("fuzz/seeds").join(name).is_dir(), "{name} has no seed corpus");
    }
    assert!(replayed >= 25, "only {replayed} inputs replayed");
}
