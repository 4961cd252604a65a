//! Every fuzz target's committed corpus (`fuzz/corpus/TARGET/`: seeds from the test
//! fixtures, and each input that once crashed, kept as a regression) replayed through
//! the target's body, as plain tests: no fuzz engine needed.

use std::path::{Path, PathBuf};

fn corpus(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target)
}

/// Replays `target`'s corpus; panics (naming the file) where the body does.
fn replay(target: &str) {
    let (_, body) = odocab_fuzz::TARGETS
        .iter()
        .find(|(name, _)| *name == target)
        .expect("a target of that name");
    let dir = corpus(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a readable folder").path())
        .collect();
    files.sort();
    assert!(files.len() >= 2, "{}: no corpus to replay", dir.display());
    for file in files {
        let data = std::fs::read(&file).expect("a readable corpus file");
        let replayed = std::panic::catch_unwind(|| body(&data));
        assert!(replayed.is_ok(), "{target}: {} fails", file.display());
    }
}

#[test]
fn every_target_has_a_corpus_test() {
    let source = include_str!("corpus.rs");
    for (name, _) in odocab_fuzz::TARGETS {
        assert!(
            source.contains(&format!("fn {name}() {{")),
            "no test for {name}"
        );
        assert!(corpus(name).is_dir(), "no corpus for {name}");
    }
}

#[test]
fn csv_mapping() {
    replay("csv_mapping");
}

#[test]
fn mcap() {
    replay("mcap");
}

#[test]
fn vehicle_toml() {
    replay("vehicle_toml");
}

#[test]
fn sim_toml() {
    replay("sim_toml");
}

#[test]
fn calibration_toml() {
    replay("calibration_toml");
}

#[test]
fn mapping_toml() {
    replay("mapping_toml");
}

#[test]
fn procedure_toml() {
    replay("procedure_toml");
}

#[test]
fn client_message() {
    replay("client_message");
}

#[test]
fn candump() {
    replay("candump");
}

#[test]
fn dbc_decode() {
    replay("dbc_decode");
}
