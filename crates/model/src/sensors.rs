//! What a vehicle's sensors give and what its driver sends: the messages every part of
//! odocab exchanges (simulator, estimators, runtime, recorder). Plain `Copy` values, so
//! the 500 Hz path never allocates.

use crate::geometry::{PerWheel, Vehicle};
use crate::time::Time;
use crate::wheel_law::{wheel_commands, WheelLaw};

/// One sample of every sensor, as the hardware gives it (raw, uncalibrated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFrame {
    /// When the sample was taken.
    pub time: Time,
    /// Raw wrapping encoder counter of each wheel that has one (`None`: no encoder, or
    /// no reading this sample).
    pub encoders: PerWheel<Option<u64>>,
    /// Steering sensor: the virtual front angle φ, rad (quantized, may carry an offset).
    pub steer_rad: f64,
    /// Rate gyro output, V (`NaN` when the sample was lost).
    pub gyro_v: f64,
    /// Compass heading, rad, counter-clockwise from world x; `None` between its slower
    /// samples.
    pub compass_rad: Option<f64>,
    /// Battery pack voltage, V.
    pub battery_v: f64,
}

/// A drive command: what the driver (or an automatic task) asks of the vehicle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveCommand {
    /// Speed of F, v_F, m/s (+ forward).
    pub front_speed_m_s: f64,
    /// Virtual front steering angle φ, rad (+ left).
    pub steer_rad: f64,
}

/// What the vehicle's actuators are told each period (the Cycab's CAN nodes: one speed
/// set-point per traction motor, the steering actuator's target, one brake command).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorCommand {
    /// Each driven wheel's angular speed set-point, rad/s (+ rolls forward).
    pub wheel_speed_rad_s: PerWheel<f64>,
    /// The steering actuator's target: the virtual front angle φ, rad.
    pub steer_rad: f64,
    /// Brake applied (the set-points are then zero).
    pub brake: bool,
}

impl ActuatorCommand {
    /// Every motor at rest, the steering held at `steer_rad`, the brake on.
    pub fn braked(vehicle: &Vehicle, steer_rad: f64) -> ActuatorCommand {
        ActuatorCommand {
            wheel_speed_rad_s: vehicle.per_wheel(|_| 0.0),
            steer_rad,
            brake: true,
        }
    }

    /// The wheel command law applied to a drive command, as the vehicle's controller
    /// does: v_F and φ clamped to the vehicle's limits (a non-finite value becomes 0),
    /// then each wheel's speed from `law` at the steering sensor's reading
    /// `measured_steer_rad` (the wheels follow the linkage where it is, not where it is
    /// going).
    pub fn from_drive(
        vehicle: &Vehicle,
        law: WheelLaw,
        command: &DriveCommand,
        measured_steer_rad: f64,
    ) -> ActuatorCommand {
        let speed = clamp_or_zero(command.front_speed_m_s, vehicle.top_speed_m_s());
        let steer = clamp_or_zero(command.steer_rad, vehicle.max_steer_rad());
        let wheels = wheel_commands(vehicle, law, speed, measured_steer_rad);
        ActuatorCommand {
            wheel_speed_rad_s: wheels.map(|_, c| c.speed_rad_s),
            steer_rad: steer,
            brake: false,
        }
    }
}

/// `value` clamped to ±`limit`; 0 when it is not finite.
pub fn clamp_or_zero(value: f64, limit: f64) -> f64 {
    if value.is_finite() {
        value.clamp(-limit, limit)
    } else {
        0.0
    }
}

/// The rate gyro's characteristic V = V0 + s·ω (seed §3, digest §9), with s already
/// including cos α for the mounting, and its linear range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroCalibration {
    /// Output at zero rate, V (≈ 2.5 V).
    pub zero_rate_v: f64,
    /// Scale s, V per rad/s (the seed: −22.4 mV/(°/s) ≈ −1.2834 V/(rad/s)).
    pub scale_v_per_rad_s: f64,
    /// Largest |ω| inside the linear range, rad/s (≈ 80 °/s).
    pub linear_range_rad_s: f64,
}

impl GyroCalibration {
    /// The seed's characteristic: V0 = 2.5 V, s = −22.4 mV/(°/s), linear to ±80 °/s.
    pub fn seed() -> GyroCalibration {
        GyroCalibration {
            zero_rate_v: 2.5,
            scale_v_per_rad_s: -0.0224 / 1f64.to_radians(),
            linear_range_rad_s: 80f64.to_radians(),
        }
    }

    /// The rate a voltage stands for, rad/s (no saturation check).
    pub fn rate_rad_s(&self, volts: f64) -> f64 {
        (volts - self.zero_rate_v) / self.scale_v_per_rad_s
    }

    /// Whether a voltage lies inside the linear range.
    pub fn in_linear_range(&self, volts: f64) -> bool {
        self.rate_rad_s(volts).abs() <= self.linear_range_rad_s
    }
}
