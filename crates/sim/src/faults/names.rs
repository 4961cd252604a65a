//! The kinds' names and parameters, shared by the two readers (TOML entries and
//! command-line specs), and the checks of their values.

use super::kind::{FaultKind, Rail};
use odocab_model::{Duration, Time, WheelId};

/// A kind without its parameter: what specs and TOML name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Name {
    EncoderStuck,
    EncoderDropout,
    GyroSilent,
    GyroSaturated,
    CompassDisturbed,
    SteerFrozen,
    MotorFailed,
    FrameLate,
}

/// The parameters a kind may be built from; each source (TOML entry, spec) reads them
/// its own way, [`Name::assemble`] decides which one a kind needs.
pub(super) trait Parameters {
    type Error;
    fn wheel(&mut self) -> std::result::Result<WheelId, Self::Error>;
    fn rail(&mut self) -> std::result::Result<Rail, Self::Error>;
    fn offset_deg(&mut self) -> std::result::Result<f64, Self::Error>;
    fn delay(&mut self) -> std::result::Result<Duration, Self::Error>;
}

impl Name {
    /// Every kind, in the documentation's order.
    const ALL: [Name; 8] = [
        Name::EncoderStuck,
        Name::EncoderDropout,
        Name::GyroSilent,
        Name::GyroSaturated,
        Name::CompassDisturbed,
        Name::SteerFrozen,
        Name::MotorFailed,
        Name::FrameLate,
    ];

    pub(super) fn text(self) -> &'static str {
        match self {
            Name::EncoderStuck => "encoder_stuck",
            Name::EncoderDropout => "encoder_dropout",
            Name::GyroSilent => "gyro_silent",
            Name::GyroSaturated => "gyro_saturated",
            Name::CompassDisturbed => "compass_disturbed",
            Name::SteerFrozen => "steer_frozen",
            Name::MotorFailed => "motor_failed",
            Name::FrameLate => "frame_late",
        }
    }

    pub(super) fn parse(text: &str) -> std::result::Result<Name, String> {
        Name::ALL
            .into_iter()
            .find(|n| n.text() == text)
            .ok_or_else(|| {
                let names: Vec<_> = Name::ALL.iter().map(|n| n.text()).collect();
                format!(
                    "unknown fault kind {text:?}; kinds are {}",
                    names.join(", ")
                )
            })
    }

    /// The kind, its parameter taken from `p`.
    pub(super) fn assemble<P: Parameters>(
        self,
        p: &mut P,
    ) -> std::result::Result<FaultKind, P::Error> {
        Ok(match self {
            Name::EncoderStuck => FaultKind::EncoderStuck { wheel: p.wheel()? },
            Name::EncoderDropout => FaultKind::EncoderDropout { wheel: p.wheel()? },
            Name::GyroSilent => FaultKind::GyroSilent,
            Name::GyroSaturated => FaultKind::GyroSaturated { rail: p.rail()? },
            Name::CompassDisturbed => FaultKind::CompassDisturbed {
                offset_deg: p.offset_deg()?,
            },
            Name::SteerFrozen => FaultKind::SteerFrozen,
            Name::MotorFailed => FaultKind::MotorFailed { wheel: p.wheel()? },
            Name::FrameLate => FaultKind::FrameLate { delay: p.delay()? },
        })
    }
}

pub(super) fn wheel_named(name: &str) -> std::result::Result<WheelId, String> {
    WheelId::from_name(name)
        .ok_or_else(|| format!("unknown wheel {name:?}; wheels are fl, fr, f, rl, rr"))
}

pub(super) fn rail_named(name: &str) -> std::result::Result<Rail, String> {
    match name {
        "high" => Ok(Rail::High),
        "low" => Ok(Rail::Low),
        _ => Err(format!("unknown rail {name:?}; rails are high, low")),
    }
}

pub(super) fn check_offset_deg(deg: f64) -> std::result::Result<f64, String> {
    if deg.is_finite() && deg.abs() <= 180.0 {
        Ok(deg)
    } else {
        Err(format!("offset must be within ±180°, got {deg}°"))
    }
}

pub(super) fn check_delay_ms(ms: f64) -> std::result::Result<Duration, String> {
    if ms.is_finite() && ms > 0.0 {
        Ok(Duration::from_secs_f64(ms * 1e-3))
    } else {
        Err(format!("delay must be positive, got {ms} ms"))
    }
}

pub(super) fn check_start_s(s: f64) -> std::result::Result<Time, String> {
    if s.is_finite() && s >= 0.0 {
        Ok(Time::ZERO + Duration::from_secs_f64(s))
    } else {
        Err(format!("start must be zero or positive, got {s} s"))
    }
}

/// The end of a fault lasting `s` seconds from `start`.
pub(super) fn check_duration_s(start: Time, s: f64) -> std::result::Result<Time, String> {
    let d = Duration::from_secs_f64(s);
    if s.is_finite() && d > Duration::ZERO {
        Ok(start + d)
    } else {
        Err(format!("duration must be positive, got {s} s"))
    }
}

/// Seconds of a nanosecond count, for display (exact for whole milliseconds and more).
pub(super) fn secs(nanos: i64) -> f64 {
    nanos as f64 / 1e9
}
