//! The two public real recordings of `../shared/data/real/` calibrated as a user would:
//! `calibrate odometry` through the mappings and vehicle files kept in `data/real/`,
//! calibrated on some recording folders and held out on the others.

mod common;

use common::json;
use std::path::PathBuf;

/// The repository's root (the mappings) and the shared real data beside it.
fn roots() -> (PathBuf, PathBuf) {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = repo.join("../shared/data/real");
    assert!(
        data.is_dir(),
        "the real recordings are read from {} (shared/ beside the repository)",
        data.display()
    );
    (repo, data)
}

/// The `NN` runs of OptiOdom's `kind` folders (`circular` or `square`), sorted.
fn tricycle_runs(data: &std::path::Path, kind: &str) -> Vec<String> {
    let mut runs: Vec<String> = std::fs::read_dir(data.join("optiodom-tricycle").join(kind))
        .expect("the folder reads")
        .flat_map(|folder| {
            std::fs::read_dir(folder.expect("an entry").path())
                .expect("a recording folder reads")
                .map(|f| f.expect("an entry").path())
                .filter(|p| p.to_string_lossy().contains("_run-"))
                .map(|p| p.to_string_lossy().into_owned())
                .collect::<Vec<_>>()
        })
        .collect();
    runs.sort();
    runs
}

/// Calibrates on the first four folders' runs (8) and holds out the other three's (6):
/// returns the hold-out ATE before and after, m.
fn tricycle_hold_out(kind: &str) -> (f64, f64) {
    let (repo, data) = roots();
    let runs = tricycle_runs(&data, kind);
    assert_eq!(runs.len(), 14, "7 folders of 2 runs");
    let mapping = repo.join("data/real/optiodom-tricycle/mapping.toml");
    let vehicle = repo.join("data/real/optiodom-tricycle/vehicle.toml");
    let mut args = vec![
        "calibrate".to_string(),
        "odometry".into(),
        "--mapping".into(),
        mapping.to_string_lossy().into_owned(),
        "--config".into(),
        vehicle.to_string_lossy().into_owned(),
        "--json".into(),
    ];
    args.extend(runs[..8].iter().cloned());
    for held in &runs[8..] {
        args.push("--hold-out".into());
        args.push(held.clone());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let report = json(&args);
    let h = &report["hold_out"];
    let before = h["ate_before_m"].as_f64().expect("hold-out ATE before");
    let after = h["ate_after_m"].as_f64().expect("hold-out ATE after");
    eprintln!("{kind}: hold-out ATE {before:.3} → {after:.3} m");
    (before, after)
}

#[test]
fn the_real_tricycles_circles_calibrate_three_times_better_on_folders_held_out() {
    let (before, after) = tricycle_hold_out("circular");
    // Measured: 0.347 → 0.028 m.
    assert!(after * 3.0 < before, "{before} → {after}");
    assert!(after < 0.06, "{after}");
}

#[test]
fn the_real_tricycle_turning_on_the_spot_calibrates_three_times_better_too() {
    let (before, after) = tricycle_hold_out("square");
    // Measured: 0.239 → 0.044 m.
    assert!(after * 3.0 < before, "{before} → {after}");
    assert!(after < 0.08, "{after}");
}

#[test]
fn the_real_model_car_calibrates_and_replays_with_its_imu_to_the_right_end_heading() {
    let (repo, data) = roots();
    let run = data.join("cpm-lab-car/vehicleState.csv");
    let mapping = repo.join("data/real/cpm-lab-car/mapping.toml");
    let vehicle = repo.join("data/real/cpm-lab-car/vehicle.toml");
    let calibration = std::env::temp_dir().join(format!("odocab-cpm-{}.toml", std::process::id()));
    let _ = std::fs::remove_file(&calibration);
    let (run, mapping, vehicle) = (
        run.to_string_lossy(),
        mapping.to_string_lossy(),
        vehicle.to_string_lossy(),
    );
    let calibration_path = calibration.to_string_lossy();
    let report = json(&[
        "calibrate",
        "odometry",
        &run,
        "--mapping",
        &mapping,
        "--config",
        &vehicle,
        "--write-calibration",
        &calibration_path,
        "--json",
    ]);
    let before = report["ate_before_m"].as_f64().expect("ATE before");
    let after = report["ate_after_m"].as_f64().expect("ATE after");
    eprintln!("cpm-lab-car: odometry ATE {before:.3} → {after:.3} m on its only run");
    // Measured: 2.75 → 1.23 m: the steering's dead reckoning alone (docs/real-data.md).
    assert!(after < 0.6 * before, "{before} → {after}");
    let gain = report["parameters"]["steer_gain"]["value"]
        .as_f64()
        .expect("the servo command's gain is determined");
    assert!(gain > 0.0, "{gain}");
    // The same calibration replayed with the IMU's yaw as the gyro, the truth moved to
    // R with the calibrated tracked point.
    let replay = json(&[
        "replay",
        &run,
        "--mapping",
        &mapping,
        "--config",
        &vehicle,
        "--calibration",
        &calibration_path,
        "--json",
    ]);
    let _ = std::fs::remove_file(&calibration);
    for (name, limit) in [("ekf", 0.5), ("ekf-smoother", 0.2)] {
        let e = &replay["estimators"][name];
        let ate = e["ate_m"]["median"].as_f64().expect("ATE");
        let heading = e["end_error"]["theta_deg"]
            .as_f64()
            .expect("end heading error");
        eprintln!("cpm-lab-car: {name} ATE {ate:.3} m, end heading error {heading:.2}°");
        // Measured: ekf 0.280 m, ekf-smoother 0.107 m, both −3.5° at the end (with the
        // seed datasheet's linearity read against the logged rate's notional range,
        // 1.496 m and −158.6°: docs/real-data.md).
        assert!(ate < limit, "{name}: ATE {ate} m");
        assert!(heading.abs() < 10.0, "{name}: end heading error {heading}°");
    }
}
