//! `odocab scenario`: test runs on the simulator, every estimator against the truth.

use crate::vehicle_arg::SimulatedVehicle;
use anyhow::{bail, Result};
use odocab_eval::calib::OdometryFit;
use odocab_eval::sim::{scenario, Scenario, SCENARIOS};
use odocab_eval::{summarize, CalibrationDrive, Experiment, RunResult, Summary};
use odocab_model::Vehicle;
use serde_json::{json, Map, Value};

/// Arguments of `odocab scenario`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario (straight50, circles50, umbmark-cw, umbmark-ccw, figure8, slalom,
    /// mixed), or `all`.
    name: String,
    /// Number of runs, each with its own seed.
    #[arg(long, default_value_t = 20)]
    runs: usize,
    /// Seed of the first run; run i uses seed + i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    vehicle: SimulatedVehicle,
    /// Print one JSON document instead of the tables.
    #[arg(long)]
    json: bool,
}

fn calibration_document(drive: &CalibrationDrive, fit: Option<&OdometryFit>) -> Value {
    match fit {
        None => json!({ "method": "nominal" }),
        Some(f) => json!({
            "method": "drive",
            "scenario": drive.scenario.name,
            "runs": f.runs,
            "survey_sigma_m": drive.survey_sigma_m,
            "scale": f.scale,
            "scale_sigma": f.scale_sigma(),
            "differential": f.differential,
            "differential_sigma": f.differential_sigma(),
            "along_sigma_m": f.along_sigma_m,
            "cross_sigma_m": f.cross_sigma_m,
        }),
    }
}

fn calibration_line(drive: &CalibrationDrive, fit: Option<&OdometryFit>) -> String {
    match fit {
        None => "calibration: nominal wheel radii (uncalibrated, as the seed)".into(),
        Some(f) => format!(
            "calibration: radii fitted to {} surveyed {} runs: scale {:+.3} % ± {:.3} %, left/right {:+.3} % ± {:.3} %",
            f.runs,
            drive.scenario.name,
            100.0 * f.scale,
            100.0 * f.scale_sigma(),
            100.0 * f.differential,
            100.0 * f.differential_sigma()
        ),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let vehicle = args.vehicle.vehicle()?;
    let settings = args.vehicle.settings()?;
    let scenarios: Vec<Scenario> = if args.name == "all" {
        SCENARIOS.to_vec()
    } else {
        vec![scenario(&args.name)?]
    };
    let drive = CalibrationDrive::default();
    let (calibration, fit) = args.vehicle.calibrate(&drive, &vehicle, &settings)?;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut documents = Vec::new();
    for s in scenarios {
        let experiment = Experiment {
            vehicle: &vehicle,
            calibration: &calibration,
            settings: &settings,
            law: args.vehicle.wheel_law,
            scenario: s,
        };
        let results = experiment.monte_carlo(args.seed, args.runs, threads)?;
        let summary = summarize(&results);
        if !args.json {
            if documents.is_empty() {
                println!("{}\n", calibration_line(&drive, fit.as_ref()));
            }
            print_tables(&vehicle, args, s, &results, &summary);
        }
        documents.push(document(&vehicle, args, s, &results, &summary));
    }
    if args.json {
        let mut out = match documents.len() {
            1 => documents.remove(0),
            _ => json!({ "scenarios": documents }),
        };
        out["calibration"] = calibration_document(&drive, fit.as_ref());
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(())
}

/// Each estimator's summary, keyed by name (also `odocab sim --headless --json`'s).
pub fn estimators_document(sum: &Summary) -> Value {
    let mut estimators = Map::new();
    for e in &sum.estimators {
        estimators.insert(
            e.name.into(),
            json!({
                "end_error": {
                    "x_m": e.end_error.x_m,
                    "y_m": e.end_error.y_m,
                    "theta_deg": e.end_error.theta_rad.to_degrees(),
                },
                "end_position_error_m": { "median": e.position_m.median, "p95": e.position_m.p95 },
                "end_heading_error_deg": { "median": e.heading_deg.median, "p95": e.heading_deg.p95 },
                "ate_m": { "median": e.ate_m.median, "p95": e.ate_m.p95 },
                "rpe_pct": { "median": e.rpe_pct.median, "p95": e.rpe_pct.p95 },
                "nees": e.nees.map(|n| json!({ "mean": n.mean, "lower": n.lower, "upper": n.upper })),
            }),
        );
    }
    Value::Object(estimators)
}

fn document(v: &Vehicle, args: &Args, s: Scenario, results: &[RunResult], sum: &Summary) -> Value {
    let estimators = estimators_document(sum);
    let per_run: Vec<Value> = results
        .iter()
        .map(|r| {
            let errors: Map<String, Value> = r
                .end_errors
                .iter()
                .map(|(name, e)| {
                    let err = json!({ "x_m": e.x_m, "y_m": e.y_m, "theta_deg": e.theta_rad.to_degrees() });
                    ((*name).to_string(), err)
                })
                .collect();
            json!({ "seed": r.seed, "distance_m": r.distance_m, "duration_s": r.duration_s, "end_error": errors })
        })
        .collect();
    json!({
        "scenario": s.name,
        "description": s.description,
        "vehicle": v.name(),
        "runs": sum.runs,
        "first_seed": args.seed,
        "distance_m": sum.distance_m,
        "wheel_law": args.vehicle.wheel_law.name(),
        "estimators": estimators,
        "per_run": per_run,
    })
}

fn print_tables(v: &Vehicle, args: &Args, s: Scenario, results: &[RunResult], sum: &Summary) {
    println!(
        "scenario {}: {} ({}, wheel law {}, {} runs from seed {}, true path {:.2} m median)",
        s.name,
        s.description,
        v.name(),
        args.vehicle.wheel_law.name(),
        sum.runs,
        args.seed,
        sum.distance_m
    );
    println!("end error = estimate - truth, world frame");
    println!(
        "{:>6}  {:<12} {:>8} {:>8} {:>8}",
        "seed", "estimator", "x m", "y m", "θ °"
    );
    for r in results {
        for (name, e) in &r.end_errors {
            println!(
                "{:>6}  {:<12} {:>8.3} {:>8.3} {:>8.2}",
                r.seed,
                name,
                e.x_m,
                e.y_m,
                e.theta_rad.to_degrees()
            );
        }
    }
    println!();
    println!(
        "{:<12} {:>8} {:>8} {:>8}   {:>12} {:>8}   {:>11} {:>8}   {:>8} {:>7}   {:>22}",
        "estimator",
        "x m",
        "y m",
        "θ °",
        "|pos| m med",
        "p95",
        "|θ| ° med",
        "p95",
        "ATE m",
        "RPE %",
        "NEES mean [95 % bounds]"
    );
    for e in &sum.estimators {
        let nees = e.nees.map_or("-".to_string(), |n| {
            let mark = if n.consistent() { " " } else { "*" };
            format!("{:.2} [{:.2}, {:.2}]{mark}", n.mean, n.lower, n.upper)
        });
        println!(
            "{:<12} {:>8.3} {:>8.3} {:>8.2}   {:>12.3} {:>8.3}   {:>11.2} {:>8.2}   {:>8.3} {:>7.2}   {:>22}",
            e.name,
            e.end_error.x_m,
            e.end_error.y_m,
            e.end_error.theta_rad.to_degrees(),
            e.position_m.median,
            e.position_m.p95,
            e.heading_deg.median,
            e.heading_deg.p95,
            e.ate_m.median,
            e.rpe_pct.median,
            nees
        );
    }
    println!(
        "(x, y, θ: signed medians over the runs; ATE, RPE: medians; * NEES outside its bounds)"
    );
    println!();
}
