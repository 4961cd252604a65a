//! The binary run as a user runs it, for every command's end-to-end tests.
#![allow(dead_code)]

use serde_json::Value;
use std::process::{Command, Output};

/// Runs `odocab ARGS` to its end.
pub fn odocab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_odocab"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs `odocab ARGS`, which must succeed, and parses its stdout as one JSON document.
pub fn json(args: &[&str]) -> Value {
    let out = odocab(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

/// Runs `odocab ARGS`, which must end with exit status 2, one line on stderr that
/// contains `needle`, and nothing on stdout.
pub fn fails_with_one_line(args: &[&str], needle: &str) {
    let out = odocab(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty());
}
