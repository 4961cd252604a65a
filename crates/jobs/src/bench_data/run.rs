//! `odocab bench-data run`: a simulated test run written as a lab's logger would write
//! it, in the native CSV run format (docs/formats.md), its truth (a tracked point at
//! the tracker's own rate) in its own file: the input of `calibrate odometry` and
//! `replay`, made from a known vehicle.

use crate::files::truth_beside;
use crate::progress::Progress;
use crate::vehicle::{load_sim_settings, load_vehicle};
use anyhow::Result;
use odocab_eval::bench_run::{record_run, Tracker};
use odocab_model::run::RecordedRun;
use odocab_model::WheelLaw;
use odocab_sim::scenario;
use std::path::PathBuf;

/// Arguments of `odocab bench-data run`.
#[derive(Clone, Debug)]
pub struct RunSettings {
    /// The scenario driven (straight50, circles50, umbmark-cw, umbmark-ccw, figure8,
    /// slalom, mixed).
    pub scenario: String,
    /// Vehicle: a TOML file, or a shipped vehicle (cycab, car, tricycle). Default: cycab.
    pub config: Option<String>,
    /// Simulator settings (TOML, see config/sim.toml). Default: the shipped ones.
    pub sim_config: Option<String>,
    /// Wheel speed law: separate (the seed's) or uniform.
    pub wheel_law: WheelLaw,
    /// Seed of the run.
    pub seed: u64,
    /// The run's CSV (native columns).
    pub out: PathBuf,
    /// The truth's CSV. Default: beside --out, `NAME.truth.csv`.
    pub truth: Option<PathBuf>,
    /// Where the tracked point sits on the vehicle, body frame from the rear axle's
    /// middle R, m: DX,DY (x forward, y left).
    pub tracker_offset: [f64; 2],
    /// The tracker's samples per second, Hz.
    pub tracker_hz: f64,
    /// Standard deviation of each tracked position, per axis, m.
    pub tracker_sigma: f64,
    /// The truth gives the heading too (a tracker with two prisms).
    pub truth_heading: bool,
}

/// Simulates the run and writes its files; what was written, in one line.
pub fn run(args: &RunSettings, progress: &dyn Progress) -> Result<String> {
    progress.spin("simulating");
    let run = simulate(args)?;
    progress.done();
    let truth = args
        .truth
        .clone()
        .unwrap_or_else(|| truth_beside(&args.out));
    odocab_log::run_csv::write_run(&args.out, Some(&truth), &run)?;
    Ok(format!(
        "{}: {} samples of {}; truth: {} ({} samples)",
        args.out.display(),
        run.samples.len(),
        run.source,
        truth.display(),
        run.truth.len()
    ))
}

/// The run `args` describe, simulated and held in memory (`out` and `truth` unused).
pub fn simulate(args: &RunSettings) -> Result<RecordedRun> {
    let vehicle = load_vehicle(args.config.as_deref())?;
    let settings = load_sim_settings(args.sim_config.as_deref())?;
    let tracker = Tracker {
        offset_m: args.tracker_offset,
        rate_hz: args.tracker_hz,
        sigma_m: args.tracker_sigma,
        heading: args.truth_heading,
        clock_offset_s: 0.0,
    };
    let s = scenario(&args.scenario)?;
    Ok(record_run(
        &vehicle,
        &settings,
        args.wheel_law,
        s,
        args.seed,
        &tracker,
    )?)
}
