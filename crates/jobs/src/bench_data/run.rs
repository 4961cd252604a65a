//! `odocab bench-data run`: a simulated test run written as a lab's logger would write
//! it, in the native CSV run format (docs/formats.md) or as a candump log of the
//! vehicle's CAN bus with its DBC and CAN mapping beside it, its truth (a tracked point
//! at the tracker's own rate) in its own file: the input of `calibrate odometry` and
//! `replay`, made from a known vehicle.

use crate::error::{Context, Result};
use crate::files::truth_beside;
use crate::progress::Progress;
use crate::vehicle::{load_sim_settings, load_vehicle};
use odocab_eval::bench_run::{record_run, Tracker};
use odocab_log::run_csv::Mapping;
use odocab_model::run::{RecordedRun, RUN_WHEELS};
use odocab_model::Vehicle;
use odocab_model::WheelLaw;
use odocab_sim::scenario;
use std::path::{Path, PathBuf};

/// The simulated vehicle's DBC (its sensors' and actuators' messages).
pub const SIM_DBC: &str = include_str!("../../../../config/can/sim.dbc");

/// How the run is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunFormat {
    /// The native CSV columns.
    Csv,
    /// A candump log (`candump -l`), with `NAME.dbc` and its CAN mapping `NAME.can.toml`.
    Candump,
}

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
    /// CSV or candump.
    pub format: RunFormat,
}

/// Simulates the run and writes its files; what was written, in one line.
pub fn run(args: &RunSettings, progress: &dyn Progress) -> Result<String> {
    let vehicle = load_vehicle(args.config.as_deref())?;
    progress.spin("simulating");
    let run = simulate_on(&vehicle, args)?;
    progress.done();
    let truth = args
        .truth
        .clone()
        .unwrap_or_else(|| truth_beside(&args.out));
    let also = match args.format {
        RunFormat::Csv => {
            odocab_log::run_csv::write_run(&args.out, Some(&truth), &run)?;
            String::new()
        }
        RunFormat::Candump => {
            let mapping = write_can_files(&args.out, &run, &vehicle)?;
            odocab_log::run_csv::write_run_truth(&truth, &run)?;
            format!("; DBC and mapping: {}", mapping.display())
        }
    };
    Ok(format!(
        "{}: {} samples of {}; truth: {} ({} samples){also}",
        args.out.display(),
        run.samples.len(),
        run.source,
        truth.display(),
        run.truth.len()
    ))
}

/// The run `args` describe, simulated and held in memory (`out`, `truth` and `format`
/// unused).
pub fn simulate(args: &RunSettings) -> Result<RecordedRun> {
    simulate_on(&load_vehicle(args.config.as_deref())?, args)
}

fn simulate_on(vehicle: &Vehicle, args: &RunSettings) -> Result<RecordedRun> {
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
        vehicle,
        &settings,
        args.wheel_law,
        s,
        args.seed,
        &tracker,
    )?)
}

/// `run.log` → `run.can.toml` (and `run.dbc`), the CAN mapping `bench-data run` writes
/// beside a candump log.
pub fn can_mapping_beside(log: &Path) -> PathBuf {
    let stem = log
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned());
    log.with_file_name(format!("{stem}.can.toml"))
}

/// Writes the DBC, the mapping of the vehicle's wheels (raw counters of its width),
/// steering, gyro and compass, and the log; returns the mapping's path.
fn write_can_files(log: &Path, run: &RecordedRun, vehicle: &Vehicle) -> Result<PathBuf> {
    let mapping_path = can_mapping_beside(log);
    let dbc_path = mapping_path.with_extension("").with_extension("dbc");
    std::fs::write(&dbc_path, SIM_DBC).with_context(|| dbc_path.display().to_string())?;
    let dbc_name = dbc_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut text = format!(
        "# The CAN mapping of {} (odocab bench-data run --format candump).\n\
         dbc = {dbc_name:?}\n\n[encoders]\ncounter = \"wrapping\"\nbits = {}\n",
        log.display(),
        vehicle.encoder().counter_bits
    );
    let names = ["FL", "FR", "F", "RL", "RR"];
    for (slot, id) in RUN_WHEELS.iter().enumerate() {
        if run.signals.wheels[slot].is_some() {
            let key = id.name();
            text.push_str(&format!(
                "\n[wheels.{key}]\ncounts = \"WHEEL_COUNTS.Count{}\"\n",
                names[slot]
            ));
        }
    }
    text.push_str(
        "\n[steer]\nangle = \"STEER.SteerAngle\"\n\n[gyro]\nsignal = \"GYRO.GyroVoltage\"\nunit = \"V\"\n\n[compass]\nsignal = \"COMPASS.Heading\"\n",
    );
    std::fs::write(&mapping_path, text).with_context(|| mapping_path.display().to_string())?;
    let mapping = Mapping::from_file(&mapping_path)?;
    odocab_log::can::write::write_run(log, run, &mapping, vehicle)?;
    Ok(mapping_path)
}
