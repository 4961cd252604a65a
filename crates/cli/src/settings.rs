//! The one place where flags become settings: each command's clap arguments
//! ([`crate::args`], as typed) checked and turned into the settings its job takes
//! (ripgrep's `HiArgs` from `LowArgs`). A flag that cannot be right is refused here,
//! before any work.

use crate::args;
use anyhow::{bail, Result};
use odocab_jobs::{allan, bench_data, calibrate, campaign, kinematics, replay, sim, vehicle};
use odocab_server::{FoxgloveSettings, ServerSettings};

/// The command line as typed, for a recording's header (its `source`).
fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// The simulated vehicle's flags.
pub fn simulated_vehicle(a: &args::vehicle::SimulatedVehicle) -> vehicle::SimulatedVehicle {
    vehicle::SimulatedVehicle {
        config: a.config.clone(),
        sim_config: a.sim_config.clone(),
        wheel_law: a.wheel_law,
        calibration: a.calibration.clone(),
        surveyed_start: a.surveyed_start,
    }
}

/// `odocab scenario`.
pub fn scenario(a: &args::scenario::Args) -> Result<campaign::Settings> {
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    Ok(campaign::Settings {
        name: a.name.clone(),
        runs: a.runs,
        seed: a.seed,
        vehicle: simulated_vehicle(&a.vehicle),
        record: a.record.clone(),
        mismatch: a.mismatch.clone(),
        // clap requires --shard and --out together.
        shard: a.shard.zip(a.out.clone()),
        command_line: command_line(),
    })
}

/// `odocab merge`.
pub fn merge(a: &args::scenario::MergeArgs) -> campaign::shard::MergeSettings {
    campaign::shard::MergeSettings {
        files: a.files.clone(),
    }
}

/// `odocab replay`.
pub fn replay(a: &args::replay::Args) -> replay::Settings {
    replay::Settings {
        file: a.file.clone(),
        estimators: a.estimators.clone(),
        calibration: a.calibration.clone(),
        mapping: a.mapping.clone(),
        config: a.config.clone(),
        tracker: a.tracker,
        export_tum: a.export_tum.clone(),
        plot: a.plot.clone(),
        record: a.record.clone(),
        salvage: a.salvage,
        command_line: command_line(),
    }
}

/// `odocab kinematics`.
pub fn kinematics(a: &args::kinematics::Args) -> kinematics::Settings {
    kinematics::Settings {
        config: a.config.clone(),
        speed: a.speed,
        steer: a.steer,
        wheel_law: a.wheel_law,
    }
}

/// `odocab allan`.
pub fn allan(a: &args::allan::Args) -> allan::Settings {
    allan::Settings {
        file: a.file.clone(),
        plot: a.plot.clone(),
        write_calibration: a.write_calibration.clone(),
        calibration: a.calibration.clone(),
        scale_v_per_dps: a.scale_v_per_dps,
    }
}

/// `odocab calibrate gyro`.
pub fn calibrate_gyro(a: &args::calibrate::GyroArgs) -> calibrate::gyro::GyroSettings {
    calibrate::gyro::GyroSettings {
        files: a.files.clone(),
        counts_per_rev: a.counts_per_rev,
        plot: a.plot.clone(),
        write_calibration: a.write_calibration.clone(),
    }
}

/// `odocab calibrate odometry`.
pub fn calibrate_odometry(
    a: &args::calibrate::OdometryArgs,
) -> calibrate::odometry::OdometrySettings {
    calibrate::odometry::OdometrySettings {
        files: a.files.clone(),
        mapping: a.mapping.clone(),
        config: a.config.clone(),
        hold_out: a.hold_out.clone(),
        umbmark_cw: a.umbmark_cw.clone(),
        umbmark_ccw: a.umbmark_ccw.clone(),
        umbmark_side: a.umbmark_side,
        tracker: a.tracker,
        steer_rad_per_count: a.steer_rad_per_count,
        fit_time_offset: a.fit_time_offset,
        window: a.window,
        loss: a.loss,
        plot: a.plot.clone(),
        write_calibration: a.write_calibration.clone(),
    }
}

fn bench_common(a: &args::bench_data::Common) -> bench_data::gyro::Common {
    bench_data::gyro::Common {
        unit: a.unit,
        seed: a.seed,
        sim_config: a.sim_config.clone(),
        out: a.out.clone(),
        truth: a.truth,
    }
}

/// `odocab bench-data gyro`.
pub fn bench_gyro(a: &args::bench_data::GyroArgs) -> bench_data::gyro::GyroSettings {
    bench_data::gyro::GyroSettings {
        angle: a.angle,
        seconds: a.seconds,
        rate: a.rate,
        counts_per_rev: a.counts_per_rev,
        counter_bits: a.counter_bits,
        max_rate: a.max_rate,
        step: a.step,
        one_way: a.one_way,
        no_bursts: a.no_bursts,
        common: bench_common(&a.common),
    }
}

/// `odocab bench-data static`.
pub fn bench_static(a: &args::bench_data::StaticArgs) -> bench_data::gyro::StaticSettings {
    bench_data::gyro::StaticSettings {
        hours: a.hours,
        rate: a.rate,
        common: bench_common(&a.common),
    }
}

/// `odocab bench-data run`.
pub fn bench_run(a: &args::bench_data::RunArgs) -> bench_data::run::RunSettings {
    bench_data::run::RunSettings {
        scenario: a.scenario.clone(),
        config: a.config.clone(),
        sim_config: a.sim_config.clone(),
        wheel_law: a.wheel_law,
        seed: a.seed,
        out: a.out.clone(),
        truth: a.truth.clone(),
        tracker_offset: a.tracker_offset,
        tracker_hz: a.tracker_hz,
        tracker_sigma: a.tracker_sigma,
        truth_heading: a.truth_heading,
    }
}

/// `odocab sim`: the run's settings; what the dashboard adds, `None` headless.
pub struct Sim {
    /// The run.
    pub run: sim::Settings,
    /// The dashboard's server and, with `--foxglove`, the bridge's.
    pub dashboard: Option<Dashboard>,
}

/// The dashboard of `odocab sim`.
pub struct Dashboard {
    /// The server's settings (with the driver token: `None` draws one).
    pub server: ServerSettings,
    /// The token given with `--token`.
    pub token: Option<String>,
    /// The Foxglove bridge's, with `--foxglove`.
    pub foxglove: Option<FoxgloveSettings>,
}

/// `odocab sim`, checked: the duration, the modes' flags, the token.
pub fn sim(a: &args::sim::Args) -> Result<Sim> {
    let duration = match a.duration {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            bail!("--duration {d}: expected a positive number of seconds")
        }
        d => d,
    };
    let run = sim::Settings {
        procedure: a.procedure.clone(),
        duration,
        faults: a.faults.clone(),
        fault: a.fault.clone(),
        seed: a.seed,
        vehicle: simulated_vehicle(&a.vehicle),
        lockstep: a.lockstep,
        record: a.record.clone(),
        record_estimates_hz: a.record_estimates_hz,
        grip: odocab_runtime::grip::parse_limit(&a.lateral_accel_limit)
            .map_err(|e| anyhow::anyhow!("--lateral-accel-limit {e}"))?,
        command_line: command_line(),
    };
    if a.headless {
        if a.foxglove.is_some() {
            bail!("--foxglove serves the live vehicle beside the dashboard: drop --headless (a headless run can be recorded with --record and opened in Foxglove)");
        }
        return Ok(Sim {
            run,
            dashboard: None,
        });
    }
    if a.lockstep || a.json {
        bail!("--lockstep and --json need --headless (the dashboard runs in real time)");
    }
    if a.token.as_deref() == Some("") {
        bail!("--token: must not be empty");
    }
    let server = ServerSettings {
        bind: a.bind,
        allow_remote: a.allow_remote,
        telemetry_hz: a.telemetry_hz,
        ..ServerSettings::with_token(String::new())
    };
    let foxglove = a.foxglove.map(|bind| FoxgloveSettings {
        bind,
        allow_remote: a.allow_remote,
    });
    Ok(Sim {
        run,
        dashboard: Some(Dashboard {
            server,
            token: a.token.clone(),
            foxglove,
        }),
    })
}
