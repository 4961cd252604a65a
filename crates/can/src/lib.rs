//! # odocab-can
//!
//! A vehicle on a CAN bus as an [`odocab_runtime::backend::VehicleBackend`]: the
//! sensors' frames decoded through a CAN mapping and its DBC into
//! [`odocab_model::SensorFrame`]s, each [`odocab_model::ActuatorCommand`] encoded into
//! the frames the mapping's `[actuators]` name (`odocab_log::can::vehicle`).
//!
//! The backend works over any [`CanBus`]: [`ReplayBus`] replays a candump log (the
//! tests' double), and with the `socketcan` feature `SocketCanBus` is a Linux SocketCAN
//! interface. What is tested, and what only a vehicle can test: `docs/can.md`.

use odocab_log::can::candump::CandumpReader;
use odocab_log::can::vehicle::VehicleCan;
use odocab_log::can::CanFrame;
use odocab_log::run_csv::Mapping;
use odocab_model::{ActuatorCommand, Duration, Time, Vehicle};
use odocab_runtime::backend::{BackendFault, Reading, VehicleBackend};
use std::path::Path;

mod bus;
#[cfg(feature = "socketcan")]
mod socket;

pub use bus::CanBus;
#[cfg(feature = "socketcan")]
pub use socket::SocketCanBus;

/// A candump log as a bus: each instant's frames (one timestamp) are waiting in turn,
/// one instant per drain; what is sent is kept.
pub struct ReplayBus {
    frames: Vec<CanFrame>,
    next: usize,
    /// Whether the current instant's frames are all given (the next `recv` says none).
    drained: bool,
    /// The frames sent, in order.
    pub sent: Vec<CanFrame>,
}

impl ReplayBus {
    /// The frames of a candump log (every line checked, as the run reader checks it).
    pub fn open(path: impl AsRef<Path>) -> odocab_log::Result<ReplayBus> {
        let mut r = CandumpReader::open(path.as_ref())?;
        let mut frames = Vec::new();
        while let Some(f) = r.next_frame()? {
            frames.push(f);
        }
        Ok(ReplayBus::new(frames))
    }

    /// The given frames, in order.
    pub fn new(frames: Vec<CanFrame>) -> ReplayBus {
        ReplayBus {
            frames,
            next: 0,
            drained: false,
            sent: Vec::new(),
        }
    }
}

impl CanBus for ReplayBus {
    fn recv(&mut self) -> Result<Option<CanFrame>, BackendFault> {
        if std::mem::take(&mut self.drained) {
            return Ok(None);
        }
        let f = *self
            .frames
            .get(self.next)
            .ok_or(BackendFault::Disconnected)?;
        self.next += 1;
        self.drained = self
            .frames
            .get(self.next)
            .is_none_or(|n| n.time_ns != f.time_ns);
        Ok(Some(f))
    }

    fn send(&mut self, frame: &CanFrame) -> Result<(), BackendFault> {
        self.sent.push(*frame);
        Ok(())
    }
}

/// A vehicle on a CAN bus.
pub struct CanBackend<B: CanBus> {
    bus: B,
    can: VehicleCan,
    last: Time,
}

impl<B: CanBus> CanBackend<B> {
    /// The backend of `vehicle` on `bus`, its signals named by `mapping` (a CAN
    /// mapping); refused as [`VehicleCan::new`] refuses.
    pub fn new(bus: B, mapping: &Mapping, vehicle: &Vehicle) -> odocab_log::Result<CanBackend<B>> {
        Ok(CanBackend {
            bus,
            can: VehicleCan::new(mapping, vehicle)?,
            last: Time::ZERO,
        })
    }

    /// The bus (a replay's sent frames).
    pub fn bus(&self) -> &B {
        &self.bus
    }
}

impl<B: CanBus> VehicleBackend for CanBackend<B> {
    fn vehicle(&self) -> &Vehicle {
        self.can.vehicle()
    }

    /// Every frame waiting, gathered into one sensor frame; a timeout when none of
    /// them carried a mapped signal.
    fn read(&mut self) -> Result<Reading, BackendFault> {
        while let Some(f) = self.bus.recv()? {
            self.can.receive(&f);
        }
        let frame = self
            .can
            .take_frame(self.last)
            .ok_or(BackendFault::Timeout)?;
        self.last = frame.time;
        Ok(Reading {
            frame,
            late_by: Duration::ZERO,
        })
    }

    fn write(&mut self, actuators: &ActuatorCommand) -> Result<(), BackendFault> {
        let frames = self.can.command_frames(actuators, None).map_err(|_| {
            BackendFault::Device("an actuator command outside its DBC signal's range")
        })?;
        for f in &frames {
            self.bus.send(f)?;
        }
        Ok(())
    }
}
