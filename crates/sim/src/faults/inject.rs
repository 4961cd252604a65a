//! A schedule applied to a run: which faults are active at a frame and what they do to
//! the readings, the motors and the frame's delivery. The schedule is resolved against
//! the vehicle once, when attached; nothing here allocates per step.

use super::{Fault, FaultKind, FaultSchedule, Rail};
use crate::error::{Result, SimError};
use odocab_model::geometry::{Wheel, MAX_WHEELS};
use odocab_model::{Duration, Time, Vehicle, WheelId};

/// What the gyro reports instead of its sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum GyroOverride {
    /// The sample is lost.
    Silent,
    /// The output sits at a rail.
    Pinned(Rail),
}

/// What the sensor faults active at one frame do.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Effects {
    /// Encoders that are stuck, vehicle wheel order.
    pub stuck: [bool; MAX_WHEELS],
    /// Encoders that give no reading.
    pub dropout: [bool; MAX_WHEELS],
    /// The gyro's replacement output; silence wins over a rail, the first rail listed
    /// over a later one.
    pub gyro: Option<GyroOverride>,
    /// Added heading, rad (overlapping disturbances add up).
    pub compass_offset_rad: f64,
    /// The steering sensor repeats its reading.
    pub steer_frozen: bool,
    /// The frame's delivery delay (overlapping delays add up).
    pub delay: Duration,
}

/// A fault with its wheel's index in the vehicle (0 for the kinds without a wheel).
#[derive(Clone, Copy, Debug)]
struct Entry {
    fault: Fault,
    wheel: usize,
}

/// A run's faults and what they hold from one frame to the next.
#[derive(Clone, Debug, Default)]
pub(crate) struct Injector {
    entries: Vec<Entry>,
    /// Rotation each encoder failed to count while stuck, rad: a stuck counter loses
    /// its counts for good and counts on from its held value.
    lost_rad: [f64; MAX_WHEELS],
    /// The counted rotation a stuck encoder holds, rad.
    held_rad: [Option<f64>; MAX_WHEELS],
    /// Each encoder's counted rotation at the last frame, rad.
    last_counted_rad: [f64; MAX_WHEELS],
    /// The reading a frozen steering sensor repeats, rad.
    held_steer: Option<f64>,
}

/// The names of the wheels that pass `keep`, comma separated.
fn names(wheels: &[Wheel], keep: fn(&Wheel) -> bool) -> String {
    let names: Vec<_> = wheels
        .iter()
        .filter(|w| keep(w))
        .map(|w| w.id.name())
        .collect();
    names.join(", ")
}

/// The index of `id` in `vehicle`, if the vehicle has it with what `kind` needs.
fn wheel_index(vehicle: &Vehicle, kind: &FaultKind, id: WheelId) -> Result<usize, String> {
    let wheels = vehicle.wheels();
    let (vehicle, wheel) = (vehicle.name(), id.name());
    let i = wheels.iter().position(|w| w.id == id).ok_or_else(|| {
        let all = names(wheels, |_| true);
        format!("the {vehicle} has no wheel {wheel}; its wheels are {all}")
    })?;
    match kind {
        FaultKind::EncoderStuck { .. } | FaultKind::EncoderDropout { .. }
            if !wheels[i].has_encoder =>
        {
            let on = names(wheels, |w| w.has_encoder);
            Err(format!(
                "the {vehicle}'s wheel {wheel} has no encoder; encoders are on {on}"
            ))
        }
        FaultKind::MotorFailed { .. } if !wheels[i].driven => {
            let on = names(wheels, |w| w.driven);
            Err(format!(
                "the {vehicle}'s wheel {wheel} has no motor; motors drive {on}"
            ))
        }
        _ => Ok(i),
    }
}

impl Injector {
    /// Replaces the schedule by `schedule`, checked against `vehicle`. What the old
    /// faults hold (a held reading, lost counts) carries on and is released at the next
    /// frame that has no such fault.
    pub fn attach(&mut self, vehicle: &Vehicle, schedule: FaultSchedule) -> Result<()> {
        let mut entries = Vec::with_capacity(schedule.faults().len());
        for (index, fault) in schedule.faults().iter().enumerate() {
            let wheel = match fault.kind.wheel() {
                Some(id) => wheel_index(vehicle, &fault.kind, id).map_err(|message| {
                    SimError::FaultVehicle {
                        index,
                        fault: fault.to_string(),
                        message,
                    }
                })?,
                None => 0,
            };
            entries.push(Entry {
                fault: *fault,
                wheel,
            });
        }
        self.entries = entries;
        Ok(())
    }

    /// The faults active at `time`, in schedule order.
    pub fn active(&self, time: Time) -> impl Iterator<Item = &Fault> + '_ {
        self.entries
            .iter()
            .map(|e| &e.fault)
            .filter(move |f| f.is_active(time))
    }

    /// What the sensor faults active at `time` do.
    pub fn effects(&self, time: Time) -> Effects {
        let mut fx = Effects::default();
        for e in self.entries.iter().filter(|e| e.fault.is_active(time)) {
            match e.fault.kind {
                FaultKind::EncoderStuck { .. } => fx.stuck[e.wheel] = true,
                FaultKind::EncoderDropout { .. } => fx.dropout[e.wheel] = true,
                FaultKind::GyroSilent => fx.gyro = Some(GyroOverride::Silent),
                FaultKind::GyroSaturated { rail } => {
                    fx.gyro.get_or_insert(GyroOverride::Pinned(rail));
                }
                FaultKind::CompassDisturbed { offset_deg } => {
                    fx.compass_offset_rad += offset_deg.to_radians();
                }
                FaultKind::SteerFrozen => fx.steer_frozen = true,
                FaultKind::FrameLate { delay } => fx.delay = fx.delay + delay,
                FaultKind::MotorFailed { .. } => {}
            }
        }
        fx
    }

    /// The motors that give no torque over the period beginning at `time`.
    pub fn failed_motors(&self, time: Time) -> [bool; MAX_WHEELS] {
        let mut failed = [false; MAX_WHEELS];
        for e in self.entries.iter().filter(|e| e.fault.is_active(time)) {
            if let FaultKind::MotorFailed { .. } = e.fault.kind {
                failed[e.wheel] = true;
            }
        }
        failed
    }

    /// The rotation wheel `i`'s encoder has counted when the wheel has turned
    /// `angle_rad` in all; called at every frame for every encoder.
    pub fn counted(&mut self, i: usize, angle_rad: f64, stuck: bool) -> f64 {
        let free = angle_rad - self.lost_rad[i];
        let counted = if stuck {
            *self.held_rad[i].get_or_insert(self.last_counted_rad[i])
        } else if let Some(held) = self.held_rad[i].take() {
            // Released: what turned while stuck stays uncounted.
            self.lost_rad[i] += free - held;
            held
        } else {
            free
        };
        self.last_counted_rad[i] = counted;
        counted
    }

    /// The steering reading reported for the sensor's `reading`, `previous` being the
    /// last frame's report.
    pub fn steer(&mut self, reading: f64, frozen: bool, previous: f64) -> f64 {
        if frozen {
            *self.held_steer.get_or_insert(previous)
        } else {
            self.held_steer = None;
            reading
        }
    }
}
