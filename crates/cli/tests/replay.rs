//! `sim --record` and `scenario --record` → `odocab replay`: the live run's estimates
//! reproduced bit for bit and its table given again; a re-recorded replay reproduces
//! too; damaged recordings refused in one line or salvaged; CSV runs replayed.

mod common;

use common::{fails_with_one_line, json, odocab};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("odocab-replay-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).to_string_lossy().into_owned()
}

/// Records `procedure` headless in lockstep into `file`; the live report.
fn record(file: &str, procedure: &str) -> Value {
    json(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        procedure,
        "--record",
        file,
        "--calibration",
        "nominal",
        "--json",
    ])
}

/// A replay's table without `ekf-smoother` (offline: replayed by default, never live),
/// checking that it is there.
fn onboard(replay: &Value) -> Value {
    let mut table = replay["estimators"].clone();
    let map = table.as_object_mut().expect("a table");
    let smoother = map
        .remove("ekf-smoother")
        .expect("the smoother replayed too");
    assert!(smoother["ate_m"]["median"].as_f64().is_some(), "{smoother}");
    table
}

fn reproduced(replay: &Value) -> u64 {
    let r = &replay["reproduction"];
    let compared = r["compared"].as_u64().expect("compared");
    assert_eq!(r["identical"].as_u64(), Some(compared), "{r}");
    assert_eq!(r["max_abs_difference"].as_f64(), Some(0.0), "{r}");
    compared
}

#[test]
fn a_sim_recording_replays_to_the_live_estimates_and_table() {
    let dir = temp_dir("sim");
    let file = path(&dir, "run.mcap");
    let live = record(&file, "figure8");
    assert_eq!(
        live["recording"]["dropped"].as_u64(),
        Some(0),
        "{}",
        live["recording"]
    );
    let replay = json(&["replay", &file, "--json"]);
    // 10 Hz of five estimators over the run.
    assert!(
        reproduced(&replay) > 5 * 10 * 20,
        "{}",
        replay["reproduction"]
    );
    assert_eq!(onboard(&replay), live["estimators"], "the live table again");
    assert!(replay["damage"].is_null());
    // A replay recorded, then replayed: the same estimates once more.
    let again = path(&dir, "again.mcap");
    let replay2 = json(&["replay", &file, "--record", &again, "--json"]);
    assert_eq!(onboard(&replay2), live["estimators"]);
    let replay3 = json(&["replay", &again, "--json"]);
    assert!(reproduced(&replay3) > 0);
    assert_eq!(onboard(&replay3), live["estimators"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_estimate_can_be_recorded_and_is_reproduced() {
    let dir = temp_dir("every");
    let file = path(&dir, "run.mcap");
    let live = json(&[
        "sim",
        "--headless",
        "--lockstep",
        "--procedure",
        "straight50",
        "--record",
        &file,
        "--record-estimates-hz",
        "500",
        "--calibration",
        "nominal",
        "--json",
    ]);
    let replay = json(&["replay", &file, "--json"]);
    let cycles = live["cycles"].as_u64().expect("cycles");
    // Every estimator after every tick.
    assert_eq!(reproduced(&replay), 5 * cycles);
    assert_eq!(onboard(&replay), live["estimators"]);
    fails_with_one_line(
        &[
            "sim",
            "--headless",
            "--lockstep",
            "--record",
            &file,
            "--record-estimates-hz",
            "30",
        ],
        "expected 10, 25",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_scenario_run_recorded_replays_to_its_row() {
    let dir = temp_dir("scenario");
    let rec = path(&dir, "runs");
    let campaign = json(&[
        "scenario",
        "straight50",
        "--runs",
        "1",
        "--seed",
        "5",
        "--record",
        &rec,
        "--calibration",
        "nominal",
        "--json",
    ]);
    let replay = json(&[
        "replay",
        &path(Path::new(&rec), "straight50-5.mcap"),
        "--json",
    ]);
    assert!(reproduced(&replay) > 0);
    assert_eq!(replay["estimators"], campaign["estimators"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn one_estimator_or_another_calibration_can_be_replayed() {
    let dir = temp_dir("choose");
    let file = path(&dir, "run.mcap");
    record(&file, "straight50");
    let one = json(&["replay", &file, "--estimator", "ekf", "--json"]);
    assert!(reproduced(&one) > 0);
    let names: Vec<&String> = one["estimators"]
        .as_object()
        .expect("table")
        .keys()
        .collect();
    assert_eq!(names, ["ekf"]);
    // Told another vehicle: nothing to compare with, and the odometry's end moves.
    let cal = path(&dir, "cal.toml");
    std::fs::write(&cal, "[odometry.wheel_radius_m]\nrl = 0.201\nrr = 0.201\n").expect("written");
    let base = json(&["replay", &file, "--estimator", "odometry", "--json"]);
    let other = json(&[
        "replay",
        &file,
        "--estimator",
        "odometry",
        "--calibration",
        &cal,
        "--json",
    ]);
    assert!(other["reproduction"].is_null());
    let end = |v: &Value| v["end_poses"][0]["x_m"].as_f64().expect("x");
    assert!(
        (end(&other) - end(&base) * 1.005).abs() < 0.05,
        "{} {}",
        end(&other),
        end(&base)
    );
    fails_with_one_line(&["replay", &file, "--estimator", "nosuch"], "unknown");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn damaged_recordings_are_refused_in_one_line_or_salvaged() {
    let dir = temp_dir("damaged");
    let file = path(&dir, "run.mcap");
    record(&file, "circles50");
    let bytes = std::fs::read(&file).expect("read");
    let cut = path(&dir, "cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("written");
    fails_with_one_line(&["replay", &cut], "byte ");
    fails_with_one_line(&["replay", &cut], "--salvage");
    let salvaged = json(&["replay", &cut, "--salvage", "--json"]);
    assert!(salvaged["damage"]
        .as_str()
        .is_some_and(|d| d.contains("truncated")));
    let frames = salvaged["frames"].as_u64().expect("frames");
    assert!(frames > 5000, "{frames}");
    assert!(reproduced(&salvaged) > 0);
    let empty = path(&dir, "empty.mcap");
    std::fs::write(&empty, b"").expect("written");
    fails_with_one_line(&["replay", &empty], "empty file");
    fails_with_one_line(&["replay", &path(&dir, "missing.mcap")], "missing.mcap");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_csv_run_replays_against_its_truth() {
    let dir = temp_dir("csv");
    let run = path(&dir, "run.csv");
    let out = odocab(&["bench-data", "run", "--scenario", "figure8", "--out", &run]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The tracker is 0.5 m ahead of R (bench-data's default), without a heading: the
    // estimates are compared there; told it is at R, they are 0.5 m off more.
    let ate = |extra: &[&str], name: &str| {
        let mut a = vec!["replay", run.as_str(), "--json"];
        a.extend_from_slice(extra);
        let replay = json(&a);
        let table = replay["estimators"]
            .as_object()
            .expect("a truth to compare with")
            .clone();
        assert!(!table.contains_key("ekf-oracle") && !table.contains_key("model-ekf"));
        table[name]["ate_m"]["median"].as_f64().expect("ate")
    };
    let at_tracker = ate(&["--tracker", "0.5,0"], "ekf");
    assert!(at_tracker < 0.6, "{at_tracker}");
    assert!(ate(&["--tracker", "0.5,0"], "odometry") < 0.6);
    // The smoother is replayed on a CSV run too, at the tracker like the others.
    let smoothed = ate(&["--tracker", "0.5,0"], "ekf-smoother");
    assert!(smoothed < 0.6, "{smoothed}");
    assert!(ate(&[], "ekf") > at_tracker + 0.2);
    fails_with_one_line(&["replay", &run, "--estimator", "ekf-oracle"], "no oracle");
    // A bad row: the file and its line.
    let text = std::fs::read_to_string(&run).expect("read");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[40] = "0.078,1,2,nan_here,4,0.1,2.5,";
    let bad = path(&dir, "bad.csv");
    std::fs::write(&bad, lines.join("\n")).expect("written");
    fails_with_one_line(&["replay", &bad], "bad.csv:41");
    fails_with_one_line(
        &["replay", &run, "--salvage", "--mapping", "nosuch.toml"],
        "nosuch.toml",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn recording_to_a_full_disk_ends_in_one_line() {
    fails_with_one_line(
        &[
            "sim",
            "--headless",
            "--lockstep",
            "--duration",
            "1",
            "--record",
            "/dev/full",
        ],
        "/dev/full",
    );
    fails_with_one_line(
        &["sim", "--headless", "--foxglove", "127.0.0.1:0"],
        "drop --headless",
    );
}

#[test]
fn a_run_with_the_dashboard_recorded_in_real_time_replays_bit_for_bit() {
    let dir = temp_dir("dashboard");
    let file = path(&dir, "live.mcap");
    // Three seconds on the wall clock, the recorder's writer polling beside the loop.
    let out = odocab(&[
        "sim",
        "--record",
        &file,
        "--duration",
        "3",
        "--bind",
        "127.0.0.1:0",
        "--calibration",
        "nominal",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("recorded: ") && !stderr.contains("DROPPED"),
        "{stderr}"
    );
    let replay = json(&["replay", &file, "--json"]);
    // 3 s at 500 Hz, estimates at 10 Hz: about 30 samples of five estimators.
    assert!(reproduced(&replay) >= 5 * 25, "{}", replay["reproduction"]);
    assert!(
        replay["frames"].as_u64().is_some_and(|n| n > 1200),
        "{}",
        replay["frames"]
    );
    std::fs::remove_dir_all(&dir).ok();
}
