//! What can fail, as plain values: the leaf that the fault names' parser and the
//! schedule both stand on.

use odocab_model::{Duration, WheelId};

/// Which ADC rail a saturated gyro's output is pinned at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rail {
    /// The ADC's full scale (5 V on the seed's board).
    High,
    /// 0 V.
    Low,
}

/// What fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// The wheel's encoder counter keeps its last value: the counts are lost, and it
    /// counts on from that value when the fault ends.
    EncoderStuck {
        /// The wheel.
        wheel: WheelId,
    },
    /// No reading from the wheel's encoder (`None` in the frame); the counter itself
    /// keeps counting, so the first reading after the fault carries the travel.
    EncoderDropout {
        /// The wheel.
        wheel: WheelId,
    },
    /// The gyro's samples are lost: NaN volts.
    GyroSilent,
    /// The gyro's output is pinned at an ADC rail.
    GyroSaturated {
        /// Which rail.
        rail: Rail,
    },
    /// A magnetic disturbance: the compass reads the heading plus this offset.
    CompassDisturbed {
        /// Added heading, °, counter-clockwise.
        offset_deg: f64,
    },
    /// The steering sensor repeats the reading it had when the fault began.
    SteerFrozen,
    /// The wheel's motor gives no torque; the wheel rolls freely.
    MotorFailed {
        /// The wheel.
        wheel: WheelId,
    },
    /// The frame is delivered late ([`Simulator::frame_delay`](crate::Simulator::frame_delay));
    /// its contents and timestamp are unchanged.
    FrameLate {
        /// How late.
        delay: Duration,
    },
}
