//! `odocab sim --headless` and `odocab procedure` end to end: the JSON contract, the
//! checker's exit status, bad input in one line with exit status 2.

use std::process::{Command, Output};

fn odocab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_odocab"))
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn a_headless_scenario_in_lockstep_reports_the_runtime_and_the_estimators() {
    let out = odocab(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        "umbmark-ccw",
        "--calibration",
        "nominal",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(doc["outcome"], "done");
    assert!(doc["cycles"].as_u64().expect("cycles") > 10_000);
    assert_eq!(doc["deadline_misses"], 0);
    for k in ["p50", "p99", "max"] {
        assert!(doc["jitter_us"][k].is_number(), "{k}");
    }
    assert_eq!(doc["exceptions"]["type3"], 0);
    let ekf = &doc["estimators"]["ekf"];
    assert!(ekf["end_error"]["x_m"].is_number() && ekf["ate_m"]["median"].is_number());
    assert!(doc["estimators"]["odometry"]["nees"].is_null());
}

#[test]
fn an_injected_fatal_fault_ends_the_run_failed() {
    let out = odocab(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        "straight50",
        "--calibration",
        "nominal",
        "--fault",
        "encoder_dropout:rr@5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(doc["outcome"], "failed");
    assert!(doc["exceptions"]["by_event"]["sensor_fault"].as_u64() > Some(0));
}

#[test]
fn procedure_check_passes_the_shipped_and_fails_an_unsafe_file() {
    let out = odocab(&["procedure", "check"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("holds").count(), 4 * 9, "{text}");
    let dir = std::env::temp_dir().join(format!("odocab-proc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("unsafe.toml");
    std::fs::write(
        &file,
        "name = \"unsafe\"\n[[step]]\nlabel = \"wait\"\nawait = \"driver_live\"\n[[step]]\ntasks = [\"drive\"]\n[[rule]]\non = \"driver_lost\"\ndo = \"report\"\n",
    )
    .expect("write");
    let path = file.to_str().expect("path");
    let out = odocab(&["procedure", "check", path]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("live_source   FAILS"), "{text}");
    // And the runtime refuses to run it.
    let out = odocab(&["sim", "--headless", "--lockstep", "--procedure", path]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("live_source"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_one_line_and_status_2() {
    for (args, needle) in [
        (
            &["sim", "--headless", "--procedure", "nowhere"][..],
            "no procedure",
        ),
        (&["sim", "--headless", "--fault", "melt@3"][..], "melt"),
        (&["sim", "--headless", "--duration", "0"][..], "--duration"),
        (
            &["sim", "--headless", "--faults", "/no/such.toml"][..],
            "/no/such.toml",
        ),
        (&["procedure", "show", "nowhere"][..], "no procedure"),
    ] {
        let out = odocab(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}
