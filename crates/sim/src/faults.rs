//! Scheduled faults: the failures the onboard software must survive, injected into the
//! simulated vehicle at given times (issue 10). A [`FaultSchedule`] is read once, from a
//! TOML file ([`FaultSchedule::from_toml`], `config/faults-example.toml`) or from
//! command-line specs ([`Fault::from_spec`]), and attached to a run with
//! [`Simulator::set_faults`](crate::Simulator::set_faults), which checks its wheels
//! against the vehicle. Physics and meaning of each kind: `docs/simulator.md`, "Fault
//! injection".
//!
//! A fault is active at the frames whose time t has `start ≤ t < end` (no end: to the
//! end of the run); a motor fault over the physics of the periods that begin inside its
//! window. Faults change what the sensors report or what a motor does, never the noise
//! drawn: a run with an empty schedule is bit-identical to one without, and the frames
//! after a sensor fault are those of the fault-free run.
//!
//! # Spec grammar
//!
//! ```text
//! spec      = kind [":" parameter] "@" start ["+" duration]
//! start     = seconds from the start of the run, ≥ 0, optionally suffixed "s"
//! duration  = seconds, > 0, optionally suffixed "s"; absent: to the end of the run
//! kind and its parameter:
//!   encoder_stuck:WHEEL    encoder_dropout:WHEEL    motor_failed:WHEEL
//!                          (WHEEL: fl, fr, f, rl, rr)
//!   gyro_silent            steer_frozen
//!   gyro_saturated:high    gyro_saturated:low
//!   compass_disturbed:OFFSETdeg   (signed, within ±180)
//!   frame_late:DELAYms            (> 0)
//! ```
//!
//! ```
//! use odocab_sim::faults::{Fault, FaultKind};
//! use odocab_model::{Time, WheelId};
//!
//! let f = Fault::from_spec("encoder_stuck:rl@10+5").expect("valid");
//! assert_eq!(f.kind, FaultKind::EncoderStuck { wheel: WheelId::RearLeft });
//! assert_eq!(f.start, Time::from_nanos(10_000_000_000));
//! assert_eq!(f.end, Some(Time::from_nanos(15_000_000_000)));
//! assert_eq!(Fault::from_spec("gyro_silent@30").expect("valid").end, None);
//! assert_eq!(f.to_string(), "encoder_stuck:rl@10+5");
//! ```

mod file;
pub(crate) mod inject;
mod kind;
mod names;
mod spec;

pub use kind::{FaultKind, Rail};

use crate::error::{Result, SimError};
use names::{check_offset_deg, secs, Name};
use odocab_model::{Duration, Time, WheelId};
use std::fmt;

/// One scheduled fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What fails.
    pub kind: FaultKind,
    /// When it begins (time of the run).
    pub start: Time,
    /// When it ends (exclusive); `None`: it lasts to the end of the run.
    pub end: Option<Time>,
}

/// A checked list of faults, in the order given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultSchedule {
    faults: Vec<Fault>,
}

impl FaultKind {
    /// The kind's name in specs and TOML (`encoder_stuck`, ...).
    pub fn name(&self) -> &'static str {
        self.name_of().text()
    }

    fn name_of(&self) -> Name {
        match self {
            FaultKind::EncoderStuck { .. } => Name::EncoderStuck,
            FaultKind::EncoderDropout { .. } => Name::EncoderDropout,
            FaultKind::GyroSilent => Name::GyroSilent,
            FaultKind::GyroSaturated { .. } => Name::GyroSaturated,
            FaultKind::CompassDisturbed { .. } => Name::CompassDisturbed,
            FaultKind::SteerFrozen => Name::SteerFrozen,
            FaultKind::MotorFailed { .. } => Name::MotorFailed,
            FaultKind::FrameLate { .. } => Name::FrameLate,
        }
    }

    /// The wheel it concerns, for the kinds that concern one.
    pub fn wheel(&self) -> Option<WheelId> {
        match *self {
            FaultKind::EncoderStuck { wheel }
            | FaultKind::EncoderDropout { wheel }
            | FaultKind::MotorFailed { wheel } => Some(wheel),
            _ => None,
        }
    }

    fn check(&self) -> std::result::Result<(), String> {
        match *self {
            FaultKind::CompassDisturbed { offset_deg } => check_offset_deg(offset_deg).map(drop),
            FaultKind::FrameLate { delay } if delay <= Duration::ZERO => Err(format!(
                "delay must be positive, got {} ns",
                delay.as_nanos()
            )),
            _ => Ok(()),
        }
    }
}

impl fmt::Display for FaultKind {
    /// The spec form: `encoder_stuck:rl`, `gyro_saturated:high`, `frame_late:15ms`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())?;
        match *self {
            FaultKind::EncoderStuck { wheel }
            | FaultKind::EncoderDropout { wheel }
            | FaultKind::MotorFailed { wheel } => write!(f, ":{}", wheel.name()),
            FaultKind::GyroSaturated { rail: Rail::High } => f.write_str(":high"),
            FaultKind::GyroSaturated { rail: Rail::Low } => f.write_str(":low"),
            FaultKind::CompassDisturbed { offset_deg } => write!(f, ":{offset_deg}deg"),
            FaultKind::FrameLate { delay } => write!(f, ":{}ms", delay.as_nanos() as f64 / 1e6),
            FaultKind::GyroSilent | FaultKind::SteerFrozen => Ok(()),
        }
    }
}

impl Fault {
    /// Parses a command-line spec (grammar in the [module documentation](self)), e.g.
    /// `encoder_stuck:rl@10+5`, `gyro_silent@30`, `compass_disturbed:20deg@5+10`,
    /// `frame_late:15ms@12+1`.
    pub fn from_spec(spec: &str) -> Result<Fault> {
        spec::parse(spec).map_err(|message| SimError::FaultSpec {
            spec: spec.into(),
            message,
        })
    }

    /// Whether the fault is active at `time`.
    pub fn is_active(&self, time: Time) -> bool {
        self.start <= time && self.end.is_none_or(|end| time < end)
    }

    fn check(&self) -> std::result::Result<(), String> {
        if self.start < Time::ZERO {
            return Err(format!(
                "start must be zero or positive, got {} s",
                secs(self.start.as_nanos())
            ));
        }
        if let Some(end) = self.end.filter(|end| *end <= self.start) {
            return Err(format!(
                "duration must be positive, got {} s",
                secs((end - self.start).as_nanos())
            ));
        }
        self.kind.check()
    }
}

impl fmt::Display for Fault {
    /// The spec form, which [`Fault::from_spec`] reads back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind, secs(self.start.as_nanos()))?;
        match self.end {
            Some(end) => write!(f, "+{}", secs((end - self.start).as_nanos())),
            None => Ok(()),
        }
    }
}

impl std::str::FromStr for Fault {
    type Err = SimError;
    fn from_str(spec: &str) -> Result<Fault> {
        Fault::from_spec(spec)
    }
}

impl FaultSchedule {
    /// Checks `faults` (start ≥ 0, a positive duration, parameters in range).
    pub fn new(faults: Vec<Fault>) -> Result<FaultSchedule> {
        for (i, f) in faults.iter().enumerate() {
            f.check()
                .map_err(|message| SimError::FaultSchedule(format!("fault[{i}] {f}: {message}")))?;
        }
        Ok(FaultSchedule { faults })
    }

    /// Reads a schedule from TOML: `[[fault]]` entries (`config/faults-example.toml`);
    /// an error names the entry and key (`fault[2].wheel`, counted from 0) with its line
    /// and column.
    pub fn from_toml(text: &str) -> Result<FaultSchedule> {
        file::parse(text).map(|faults| FaultSchedule { faults })
    }

    /// Reads a schedule from command-line specs, one fault each.
    pub fn from_specs<'a>(specs: impl IntoIterator<Item = &'a str>) -> Result<FaultSchedule> {
        let faults = specs
            .into_iter()
            .map(Fault::from_spec)
            .collect::<Result<Vec<_>>>()?;
        Ok(FaultSchedule { faults })
    }

    /// The faults, in the order given.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }
}
