//! A vehicle's CAN frames through a CAN mapping and its DBC: sensor frames in, the
//! [`SensorFrame`] they make; an [`ActuatorCommand`] out, the frames that carry it.
//! No I/O: a backend feeds it frames from its bus and sends what it returns.

use crate::can::dbc::{Dbc, Mux};
use crate::can::CanFrame;
use crate::error::{LogError, Result};
use crate::run_csv::convert::{Conv, CounterKind};
use crate::run_csv::mapping::{GyroRead, Mapping, WheelMap};
use odocab_model::run::{SteerSignal, RUN_WHEELS};
use odocab_model::{ActuatorCommand, PerWheel, SensorFrame, Time, Vehicle};

/// The values one frame carries: its message, its multiplexor value, (signal, value)s.
type Group = (usize, Option<u64>, Vec<(usize, f64)>);

/// What a mapped sensor signal sets in a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    /// A wheel's raw wrapping counter (reversed when `negate`).
    Encoder {
        slot: usize,
        negate: bool,
    },
    Steer(Conv),
    Gyro(Conv),
    Compass(Conv),
}

/// The sensors and actuators of a vehicle on its CAN bus.
#[derive(Clone, Debug)]
pub struct VehicleCan {
    dbc: Dbc,
    vehicle: Vehicle,
    /// Per DBC message: (signal, target).
    sensors: Vec<Vec<(usize, Target)>>,
    mask: u64,
    wheels: [Option<(usize, usize)>; 5],
    steer: Option<(usize, usize)>,
    brake: Option<(usize, usize)>,
    state: State,
}

/// The values gathered since the last frame was taken.
#[derive(Clone, Copy, Debug)]
struct State {
    time_ns: Option<i128>,
    epoch_ns: Option<i128>,
    encoders: [Option<u64>; 5],
    steer_rad: f64,
    gyro_v: f64,
    compass_rad: Option<f64>,
    updated: bool,
}

fn mapping_err(m: &Mapping, key: &str, message: &str) -> LogError {
    LogError::Mapping {
        path: m.path.clone(),
        key: key.to_string(),
        message: message.to_string(),
    }
}

impl VehicleCan {
    /// The vehicle's sensors and actuators as `mapping` (a CAN mapping) names them.
    /// Refused, naming the key: a mapping without a DBC, a wheel that is not a raw
    /// wrapping or signed counter of the vehicle's width (the runtime unwraps its
    /// counters itself), a steering not in rad, a gyro not in volts.
    pub fn new(mapping: &Mapping, vehicle: &Vehicle) -> Result<VehicleCan> {
        let m = mapping;
        let can = m.can.as_ref().ok_or_else(|| {
            mapping_err(
                m,
                "dbc",
                "a CAN backend needs a CAN mapping (its `dbc` key)",
            )
        })?;
        let dbc = can.dbc.clone();
        let bits = vehicle.encoder().counter_bits;
        let mut sensors = vec![Vec::new(); dbc.messages().len()];
        let mut place = |name: &str, key: &str, target: Target| -> Result<()> {
            let (mi, si) = dbc.find(name).map_err(|e| mapping_err(m, key, &e))?;
            sensors[mi].push((si, target));
            Ok(())
        };
        for (slot, w) in m.wheels.iter().enumerate() {
            let Some(w) = w else { continue };
            match w {
                WheelMap::Counts {
                    column,
                    kind: CounterKind::Wrapping | CounterKind::Signed,
                    bits: b,
                    ..
                } if *b >= bits => place(
                    &column.name,
                    &column.key,
                    Target::Encoder {
                        slot,
                        negate: column.conv.mul < 0.0,
                    },
                )?,
                WheelMap::Counts { column, .. } => {
                    return Err(mapping_err(
                        m,
                        &column.key,
                        &format!("the backend reads a wheel's raw wrapping counter, at least the vehicle's {bits} bits wide (counter = \"wrapping\" or \"signed\", bits >= {bits})"),
                    ))
                }
                WheelMap::Speed(c) | WheelMap::Distance(c) => {
                    return Err(mapping_err(
                        m,
                        &c.key,
                        "the backend reads wheel encoder counts, not speeds or distances",
                    ))
                }
            }
        }
        if let Some(s) = &m.steer {
            if s.signal != SteerSignal::Rad || s.wrap.is_some() {
                return Err(mapping_err(
                    m,
                    &s.column.key,
                    "the backend reads the steering angle in rad (an angle, or counts with counts_per_rad, not wrapping)",
                ));
            }
            let conv = Conv {
                offset: s.zero,
                ..s.column.conv
            };
            place(&s.column.name, &s.column.key, Target::Steer(conv))?;
        }
        if let Some((c, read)) = &m.gyro {
            if *read != GyroRead::Volts {
                return Err(mapping_err(
                    m,
                    &c.key,
                    "the backend reads the gyro's voltage (unit = \"V\" or \"mV\")",
                ));
            }
            place(&c.name, &c.key, Target::Gyro(c.conv))?;
        }
        if let Some(c) = &m.compass {
            place(&c.name, &c.key, Target::Compass(c.conv))?;
        }
        Ok(VehicleCan {
            mask: if bits >= 64 {
                u64::MAX
            } else {
                (1 << bits) - 1
            },
            wheels: can.actuators.wheels,
            steer: can.actuators.steer,
            brake: can.actuators.brake,
            dbc,
            vehicle: vehicle.clone(),
            sensors,
            state: State {
                time_ns: None,
                epoch_ns: None,
                encoders: [None; 5],
                steer_rad: f64::NAN,
                gyro_v: f64::NAN,
                compass_rad: None,
                updated: false,
            },
        })
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Takes one received frame: its mapped signals update the frame being gathered.
    /// Returns whether it carried any (frames of other messages are ignored).
    pub fn receive(&mut self, frame: &CanFrame) -> bool {
        if frame.remote || frame.error {
            return false;
        }
        let Some(mi) = self.dbc.message_of(frame.id, frame.extended) else {
            return false;
        };
        let wanted = &self.sensors[mi];
        if wanted.is_empty() {
            return false;
        }
        let st = &mut self.state;
        let mask = self.mask;
        let mut any = false;
        self.dbc.messages()[mi].decode(frame.data(), |si, _, v| {
            for (_, target) in wanted.iter().filter(|(s, _)| *s == si) {
                any = true;
                match *target {
                    Target::Encoder { slot, negate } => {
                        let raw = v.raw as u64;
                        st.encoders[slot] =
                            Some(if negate { raw.wrapping_neg() } else { raw } & mask);
                    }
                    Target::Steer(c) => st.steer_rad = c.apply(v.physical),
                    Target::Gyro(c) => st.gyro_v = c.apply(v.physical),
                    Target::Compass(c) => st.compass_rad = Some(c.apply(v.physical)),
                }
            }
        });
        if any {
            st.updated = true;
            if let Some(t) = frame.time_ns {
                st.epoch_ns.get_or_insert(t);
                st.time_ns = Some(t);
            }
        }
        any
    }

    /// The sensor frame gathered since the last one, if any signal came: its time the
    /// last frame's since the first frame's (its receipt time when the bus gives
    /// none: `now`); encoders, gyro and compass present only when they came, the
    /// steering's last value held; no battery (`NaN`) and no fix.
    pub fn take_frame(&mut self, now: Time) -> Option<SensorFrame> {
        let st = &mut self.state;
        if !st.updated {
            return None;
        }
        let time = match (st.time_ns, st.epoch_ns) {
            (Some(t), Some(e)) => Time::from_nanos(i64::try_from(t - e).unwrap_or(i64::MAX)),
            _ => now,
        };
        let mut encoders: PerWheel<Option<u64>> = self.vehicle.per_wheel(|_| None);
        for (slot, id) in RUN_WHEELS.iter().enumerate() {
            if let Some(raw) = st.encoders[slot].take() {
                encoders.set(*id, Some(raw));
            }
        }
        let frame = SensorFrame {
            time,
            encoders,
            steer_rad: st.steer_rad,
            gyro_v: std::mem::replace(&mut st.gyro_v, f64::NAN),
            compass_rad: st.compass_rad.take(),
            battery_v: f64::NAN,
            fix: None,
        };
        st.updated = false;
        Some(frame)
    }

    /// The frames carrying `command` (time-stamped `time_ns`): one per message (and
    /// per multiplexor value) the mapping's `[actuators]` name; wheel speeds in rad/s,
    /// the steering in rad, the brake as 1 or 0 (zero speeds when braked). An empty
    /// list when the mapping names no actuator; an error when a value is outside its
    /// signal's range.
    pub fn command_frames(
        &self,
        command: &ActuatorCommand,
        time_ns: Option<i128>,
    ) -> std::result::Result<Vec<CanFrame>, String> {
        let mut values: Vec<((usize, usize), f64)> = Vec::new();
        for (slot, id) in RUN_WHEELS.iter().enumerate() {
            if let (Some(sig), Some(speed)) =
                (self.wheels[slot], command.wheel_speed_rad_s.get(*id))
            {
                values.push((sig, if command.brake { 0.0 } else { speed }));
            }
        }
        values.extend(self.steer.map(|s| (s, command.steer_rad)));
        values.extend(
            self.brake
                .map(|s| (s, if command.brake { 1.0 } else { 0.0 })),
        );
        self.frames_of(values, time_ns)
    }

    /// The frames carrying `frame`'s mapped sensor values (the inverse of
    /// [`VehicleCan::receive`], to the signals' resolution): what the vehicle's
    /// nodes send, for a bus double or a simulated vehicle on a bus. A lost gyro
    /// sample and a compass between its samples are left out.
    pub fn sensor_frames(&self, frame: &SensorFrame) -> std::result::Result<Vec<CanFrame>, String> {
        let inverse = |c: Conv, v: f64| v * c.div / c.mul + c.offset;
        let mut values = Vec::new();
        for (mi, sigs) in self.sensors.iter().enumerate() {
            for &(si, target) in sigs {
                let v = match target {
                    Target::Encoder { slot, negate } => {
                        frame.encoders.get(RUN_WHEELS[slot]).flatten().map(|raw| {
                            (if negate { raw.wrapping_neg() } else { raw } & self.mask) as f64
                        })
                    }
                    Target::Steer(c) => Some(inverse(c, frame.steer_rad)),
                    Target::Gyro(c) => Some(inverse(c, frame.gyro_v)),
                    Target::Compass(c) => frame.compass_rad.map(|v| inverse(c, v)),
                };
                if let Some(v) = v.filter(|v| !v.is_nan()) {
                    values.push(((mi, si), v));
                }
            }
        }
        self.frames_of(values, Some(i128::from(frame.time.as_nanos())))
    }

    /// One frame per message and multiplexor value among `values`, in the order first
    /// named, the multiplexor set for a multiplexed group.
    fn frames_of(
        &self,
        values: Vec<((usize, usize), f64)>,
        time_ns: Option<i128>,
    ) -> std::result::Result<Vec<CanFrame>, String> {
        let mut groups: Vec<Group> = Vec::new();
        for ((mi, si), v) in values {
            let mux = match self.dbc.messages()[mi].signals[si].mux {
                Mux::When(k) => Some(k),
                _ => None,
            };
            match groups.iter_mut().find(|g| g.0 == mi && g.1 == mux) {
                Some(g) => g.2.push((si, v)),
                None => groups.push((mi, mux, vec![(si, v)])),
            }
        }
        let mut frames = Vec::with_capacity(groups.len());
        for (mi, mux, mut vals) in groups {
            let message = &self.dbc.messages()[mi];
            if let (Some(k), Some(ms)) = (
                mux,
                message
                    .signals
                    .iter()
                    .position(|s| s.mux == Mux::Multiplexor),
            ) {
                let s = &message.signals[ms];
                vals.push((ms, k as f64 * s.factor + s.offset));
            }
            frames.push(message.encode(time_ns, &vals)?);
        }
        Ok(frames)
    }
}
