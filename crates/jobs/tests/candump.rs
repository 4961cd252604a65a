//! A simulated run written twice by `bench-data run`, as CSV and as a candump log of
//! the vehicle's bus (with its DBC and CAN mapping), reads back to the same run and
//! replays to the same estimates, within what the candump form quantizes: times to
//! the nanosecond (read back as ns / 10⁹, where the CSV holds the simulator's
//! ns · 10⁻⁹: at most one ulp apart), the steering to 1 nrad, the gyro and the compass
//! to 2 nV and 2 nrad (config/can/sim.dbc); the counters are exact.

use odocab_jobs::bench_data::run::{can_mapping_beside, run, RunFormat, RunSettings};
use odocab_jobs::files::read_run_beside;
use odocab_jobs::progress::Quiet;
use odocab_log::run_csv::Mapping;
use odocab_model::{Vehicle, WheelLaw};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn settings(out: PathBuf, format: RunFormat) -> RunSettings {
    RunSettings {
        scenario: "figure8".into(),
        config: None,
        sim_config: None,
        wheel_law: WheelLaw::Separate,
        seed: 7,
        out,
        truth: None,
        tracker_offset: [0.5, 0.0],
        tracker_hz: 10.0,
        tracker_sigma: 0.005,
        truth_heading: false,
        format,
    }
}

fn replay(file: &Path, mapping: Option<PathBuf>) -> Value {
    let s = odocab_jobs::replay::Settings {
        file: file.to_path_buf(),
        estimators: Vec::new(),
        calibration: None,
        mapping,
        config: None,
        tracker: None,
        export_tum: None,
        plot: None,
        record: None,
        salvage: false,
        command_line: "candump test".to_string(),
    };
    serde_json::to_value(odocab_jobs::replay::run(&s).expect("replay")).expect("json")
}

/// Every number of `a` within `tol` of `b`'s, the same structure otherwise (strings
/// naming the files aside); the largest difference.
fn compare(a: &Value, b: &Value, tol: f64, at: &str) -> f64 {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("a number"), y.as_f64().expect("a number"));
            let d = (x - y).abs();
            assert!(d <= tol, "{at}: {x} against {y}");
            d
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            x.iter()
                .zip(y)
                .enumerate()
                .map(|(i, (x, y))| compare(x, y, tol, &format!("{at}[{i}]")))
                .fold(0.0, f64::max)
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            x.iter()
                .filter(|(k, _)| !matches!(k.as_str(), "file" | "source"))
                .map(|(k, v)| compare(v, &y[k], tol, &format!("{at}.{k}")))
                .fold(0.0, f64::max)
        }
        _ => {
            assert_eq!(a, b, "{at}");
            0.0
        }
    }
}

#[test]
fn a_candump_log_replays_to_the_estimates_of_the_csv_of_the_same_run() {
    let dir = std::env::temp_dir().join(format!("odocab-jobs-candump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("fig8.csv");
    let log = dir.join("fig8.log");
    run(&settings(csv.clone(), RunFormat::Csv), &Quiet).unwrap();
    run(&settings(log.clone(), RunFormat::Candump), &Quiet).unwrap();
    let mapping_path = can_mapping_beside(&log);
    let mapping = Mapping::from_file(&mapping_path).unwrap();
    let vehicle = Vehicle::cycab();
    let a = read_run_beside(&csv, None, &vehicle).unwrap();
    let b = read_run_beside(&log, Some(&mapping), &vehicle).unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    assert_eq!(a.signals, b.signals);
    // The same truth file's samples (NaN headings: compared bit for bit).
    let bits = |t: &[odocab_model::run::TruthSample]| -> Vec<[u64; 4]> {
        t.iter()
            .map(|t| [t.time_s, t.x_m, t.y_m, t.theta_rad].map(f64::to_bits))
            .collect()
    };
    assert!(!a.truth.is_empty() && bits(&a.truth) == bits(&b.truth));
    let same = |x: f64, y: f64, tol: f64| (x.is_nan() && y.is_nan()) || (x - y).abs() <= tol;
    for (s, t) in a.samples.iter().zip(&b.samples) {
        assert!(
            same(s.time_s, t.time_s, s.time_s * f64::EPSILON),
            "{} {}",
            s.time_s,
            t.time_s
        );
        assert_eq!(
            s.wheels.map(f64::to_bits),
            t.wheels.map(f64::to_bits),
            "counts at {}",
            s.time_s
        );
        assert!(
            same(s.steer, t.steer, 0.5e-9 + 1e-15),
            "steer {} {}",
            s.steer,
            t.steer
        );
        assert!(
            same(s.gyro, t.gyro, 1e-9 + 1e-15),
            "gyro {} {}",
            s.gyro,
            t.gyro
        );
        assert!(
            same(s.compass_rad, t.compass_rad, 1e-9 + 1e-15),
            "compass {} {}",
            s.compass_rad,
            t.compass_rad
        );
    }
    let from_csv = replay(&csv, None);
    let from_log = replay(&log, Some(mapping_path));
    // Every figure of the two reports (end poses, ATE, RPE, NEES) within 10⁻⁷, metres
    // and degrees alike: the quantization's effect (measured 7.4·10⁻⁹).
    let largest = compare(&from_csv, &from_log, 1e-7, "report");
    eprintln!("largest difference between the CSV's and the candump's replay: {largest:e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
