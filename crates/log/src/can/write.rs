//! A recorded run written as the candump log a vehicle's bus would give: each sample's
//! counters (its continuous counts, wrapped to the vehicle's counter width), steering,
//! gyro and compass as the frames a CAN mapping names.

use crate::can::candump::write_candump;
use crate::can::vehicle::VehicleCan;
use crate::error::{LogError, Result};
use crate::run_csv::Mapping;
use odocab_model::run::{RecordedRun, RUN_WHEELS};
use odocab_model::{SensorFrame, Time, Vehicle};
use std::path::Path;

/// Writes `run` of `vehicle` to `path` in candump's log form, on interface `can0`,
/// through `mapping` (a CAN mapping whose wheels are counters, steering in rad and gyro
/// in volts, as [`VehicleCan::new`] requires). Times are whole nanoseconds (the
/// simulator's clock); a value outside its signal's range is refused.
pub fn write_run(
    path: &Path,
    run: &RecordedRun,
    mapping: &Mapping,
    vehicle: &Vehicle,
) -> Result<()> {
    let can = VehicleCan::new(mapping, vehicle)?;
    let mask = vehicle_mask(vehicle);
    let mut frames = Vec::with_capacity(run.samples.len() * 6);
    for (i, s) in run.samples.iter().enumerate() {
        let mut encoders = vehicle.per_wheel(|_| None);
        for (slot, id) in RUN_WHEELS.iter().enumerate() {
            let c = s.wheels[slot];
            if c.is_finite() {
                // Two's complement wrap: a count below zero is the counter's top.
                encoders.set(*id, Some((c as i64 as u64) & mask));
            }
        }
        let frame = SensorFrame {
            time: Time::from_nanos((s.time_s * 1e9).round() as i64),
            encoders,
            steer_rad: s.steer,
            gyro_v: s.gyro,
            compass_rad: s.compass_rad.is_finite().then_some(s.compass_rad),
            battery_v: f64::NAN,
            fix: None,
        };
        frames.extend(
            can.sensor_frames(&frame)
                .map_err(|message| LogError::File {
                    path: path.to_path_buf(),
                    message: format!("sample {} (t = {} s): {message}", i + 1, s.time_s),
                })?,
        );
    }
    write_candump(path, "can0", &frames)
}

fn vehicle_mask(vehicle: &Vehicle) -> u64 {
    let bits = vehicle.encoder().counter_bits;
    if bits >= 64 {
        u64::MAX
    } else {
        (1 << bits) - 1
    }
}
