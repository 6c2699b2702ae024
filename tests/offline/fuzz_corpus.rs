//! Replays the checked-in fuzz corpora (`fuzz/corpus/<target>/`) through the
//! fuzz targets' bodies (`fuzz/bodies.rs`), on stable Rust: every input the
//! fuzzer kept, and every crash it found (checked in as a regression), runs
//! here on every `cargo test`. The fuzzing itself is `cargo +nightly fuzz
//! run <target>` in `fuzz/` (fuzz/README.md).

#[path = "../../fuzz/bodies.rs"]
mod bodies;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} holds no inputs", dir.display());
    files
}

/// Runs every input of `target`'s corpus through `body`; fails naming every
/// input that panicked.
fn replay(target: &str, body: fn(&[u8])) {
    let files = corpus(target);
    let failed: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let data = std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            catch_unwind(AssertUnwindSafe(|| body(&data)))
                .is_err()
                .then(|| f.display().to_string())
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} of {} inputs of fuzz/corpus/{target} panic:\n{}",
        failed.len(),
        files.len(),
        failed.join("\n")
    );
}

#[test]
fn scenario_corpus() {
    replay("scenario", bodies::scenario);
}

#[test]
fn table_corpus() {
    replay("table", bodies::table);
}

#[test]
fn table_mutated_corpus() {
    replay("table_mutated", bodies::table_mutated);
}

#[test]
fn movingai_corpus() {
    replay("movingai", bodies::movingai);
}

#[test]
fn messages_corpus() {
    replay("messages", bodies::messages);
}

#[test]
fn the_fixtures_are_fresh_builds_that_hold_together() {
    // The tables the mutating targets start from, probed strictly once.
    for f in bodies::fixtures() {
        bodies::table(&f.bytes);
    }
    bodies::table_mutated(&[]);
    bodies::table_mutated(&[1]);
    bodies::messages(&[]);
}
