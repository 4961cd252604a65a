//! `odocab scenario` end to end: the JSON contract, and every bad input ending in one
//! line on stderr with exit status 2.

mod common;

use common::{fails_with_one_line, json, odocab};

#[test]
fn json_document_has_the_issue_fields() {
    let out = odocab(&[
        "scenario",
        "straight50",
        "--runs",
        "2",
        "--seed",
        "5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(doc["scenario"], "straight50");
    assert_eq!(doc["runs"], 2);
    assert_eq!(doc["wheel_law"], "separate");
    let distance = doc["distance_m"].as_f64().expect("distance");
    assert!((distance - 50.0).abs() < 1.0, "{distance}");
    let odo = &doc["estimators"]["odometry"];
    for key in ["x_m", "y_m", "theta_deg"] {
        assert!(odo["end_error"][key].is_f64(), "{key}");
    }
    for group in [
        "end_position_error_m",
        "end_heading_error_deg",
        "ate_m",
        "ate_aligned_m",
        "rpe_pct",
        "rpe_deg",
    ] {
        for key in ["median", "p95"] {
            assert!(odo[group][key].is_f64(), "{group}.{key}");
        }
    }
    // The best rigid alignment can only lower the error.
    let (ate, aligned) = (
        odo["ate_m"]["median"].as_f64(),
        odo["ate_aligned_m"]["median"].as_f64(),
    );
    assert!(aligned <= ate, "{aligned:?} > {ate:?}");
    // Every estimator side by side; `nees` null where there is no covariance.
    assert!(odo["nees"].is_null());
    for name in ["seed-ekf", "model-ekf", "ekf", "ekf-oracle"] {
        let e = &doc["estimators"][name];
        for key in ["mean", "lower", "upper"] {
            assert!(e["nees"][key].is_f64(), "{name}.nees.{key}");
        }
        assert!(
            e["ate_m"]["median"].is_f64() && e["rpe_pct"]["median"].is_f64(),
            "{name}"
        );
    }
    // The radii were fitted first; what the fit found is in the document.
    let cal = &doc["calibration"];
    assert_eq!(cal["method"], "drive");
    assert_eq!(cal["scenario"], "straight50");
    let (scale, sigma) = (
        cal["scale"].as_f64().expect("scale"),
        cal["scale_sigma"].as_f64().expect("σ"),
    );
    assert!((-0.003..-0.001).contains(&scale) && sigma < 2e-4, "{cal}");
    // Same seed, same document.
    let again = odocab(&[
        "scenario",
        "straight50",
        "--runs",
        "2",
        "--seed",
        "5",
        "--json",
    ]);
    assert_eq!(out.stdout, again.stdout);
}

#[test]
fn nominal_calibration_is_the_seed_setting_and_says_so() {
    let doc = json(&[
        "scenario",
        "straight50",
        "--runs",
        "3",
        "--calibration",
        "nominal",
        "--json",
    ]);
    assert_eq!(
        doc["calibration"],
        serde_json::json!({ "method": "nominal" })
    );
    // The uncalibrated radii over-count: the seed's 8 cm along 50 m (digest §8).
    let x = doc["estimators"]["odometry"]["end_error"]["x_m"]
        .as_f64()
        .expect("x");
    assert!((0.04..0.12).contains(&x), "{x}");
    let table = odocab(&["scenario", "straight50", "--runs", "1"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.starts_with("calibration: radii fitted to 5 surveyed straight50 runs"),
        "{text}"
    );
    fails_with_one_line(
        &["scenario", "straight50", "--calibration", "guess"],
        "guess",
    );
}

#[test]
fn uniform_law_and_table_output() {
    let out = odocab(&[
        "scenario",
        "circles50",
        "--runs",
        "1",
        "--wheel-law",
        "uniform",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("wheel law uniform"), "{text}");
    assert!(text.contains("odometry"), "{text}");
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    fails_with_one_line(&["scenario", "square"], "unknown scenario");
    fails_with_one_line(&["scenario", "straight50", "--runs", "0"], "--runs");
    fails_with_one_line(
        &[
            "scenario",
            "straight50",
            "--config",
            "/nonexistent/cycab.toml",
        ],
        "cannot read",
    );
    fails_with_one_line(&["scenario", "straight50", "--wheel-law", "fast"], "fast");
    let dir = std::env::temp_dir().join(format!("odocab-scenario-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad_sim = dir.join("sim.toml");
    std::fs::write(&bad_sim, "[tyre]\nfriction = -0.5\n").expect("write");
    let path = bad_sim.to_string_lossy().to_string();
    fails_with_one_line(
        &["scenario", "straight50", "--sim-config", &path],
        "tyre.friction",
    );
    let bad_vehicle = dir.join("vehicle.toml");
    std::fs::write(&bad_vehicle, "name = \"x\"\nwheels = 4\n").expect("write");
    let path = bad_vehicle.to_string_lossy().to_string();
    fails_with_one_line(
        &["scenario", "straight50", "--config", &path],
        "vehicle.toml",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mismatch_campaign_reports_each_cell_and_flags_the_overconfident() {
    let dir = std::env::temp_dir().join(format!("odocab-mismatch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let grid = dir.join("grid.toml");
    std::fs::write(
        &grid,
        "[[cell]]\nname = \"as calibrated\"\n\n[[cell]]\nname = \"tyre radii +3 %\"\nsim.wheels.radius_bias = 0.03\n",
    )
    .expect("written");
    let grid = grid.to_string_lossy().into_owned();
    let doc = json(&[
        "scenario",
        "straight50",
        "--runs",
        "4",
        "--surveyed-start",
        "--mismatch",
        &grid,
        "--json",
    ]);
    let cells = doc["cells"].as_array().expect("cells");
    assert_eq!(cells.len(), 2);
    let ekf_end = |c: &serde_json::Value| {
        c["scenarios"][0]["estimators"]["ekf"]["end_position_error_m"]["median"]
            .as_f64()
            .expect("end error")
    };
    // The lab calibrated the shipped tyres: 3 % larger in the runs (ten times what
    // `ekf` allows for), it runs 1.5 m long and its NEES test says so, overconfident.
    assert!(
        ekf_end(&cells[1]) > 3.0 * ekf_end(&cells[0]),
        "{} {}",
        ekf_end(&cells[1]),
        ekf_end(&cells[0])
    );
    let flagged: Vec<&str> = doc["overconfident"]
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert!(
        flagged.contains(&"tyre radii +3 % / straight50 / ekf"),
        "{flagged:?}"
    );
    // Pooled over the cell's one scenario, the same verdict, in the list and the JSON.
    assert!(
        flagged.contains(&"tyre radii +3 % / pooled / ekf"),
        "{flagged:?}"
    );
    assert_eq!(cells[1]["pooled_nees"]["ekf"]["verdict"], "overconfident");
    assert!(cells[0]["pooled_nees"]["ekf"]["lower"].is_f64());
    assert!(cells[0]["pooled_log_nees"]["ekf"]["lower"].is_f64());
    // The oracle is told the true radii: not overconfident in either.
    assert!(
        !flagged.iter().any(|f| f.ends_with("ekf-oracle")),
        "{flagged:?}"
    );
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[[cell]]\nname = \"x\"\nsim.gyro.noize = 1\n").expect("written");
    fails_with_one_line(
        &[
            "scenario",
            "circles50",
            "--runs",
            "1",
            "--mismatch",
            &bad.to_string_lossy(),
        ],
        "noize",
    );
    fails_with_one_line(
        &["scenario", "circles50", "--mismatch", "nosuch.toml"],
        "nosuch.toml",
    );
    std::fs::remove_dir_all(&dir).ok();
}
