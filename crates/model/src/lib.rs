//! # odocab-model
//!
//! The vehicle model every other part of odocab stands on, with no I/O and no clock:
//!
//! - [`geometry`]: a checked [`Vehicle`] (four-wheel steering with rear ratio k, the
//!   front-steered car, the tricycle) and its wheels; [`config`] reads one from TOML.
//! - [`kinematics`]: the rigid-body model of seed §3 for a vehicle's command: v_R, θ̇,
//!   turning radii, centre of rotation; [`axle_motion`], its leaf: the motion from two
//!   axle angles, which the vehicle's own checks use too.
//! - [`wheel_law`]: the four-wheel speed law of seed §4 (and the uniform law it
//!   replaced), the ideal and the linkage's steering angle of every wheel.
//! - [`odometry`]: the seed's rear-encoder odometry, a least-squares odometry over every
//!   wheel, midpoint and exact-arc integration, and their Jacobians.
//! - [`encoder`]: wrapping hardware counters.
//! - [`sensors`]: the sensor frame, the drive and actuator commands and the gyro
//!   characteristic.
//! - [`time`] and [`pose`]: time as a value, planar poses and twists.
//! - [`run`]: a recorded run in memory (what the log reader gives and the calibrations
//!   read); [`slip`]: where R really goes in a steady turn on slipping tyres;
//!   [`error`]: the one error type.
//!
//! Conventions: world x, y in m, θ counter-clockwise in rad; body x forward, y left;
//! R the middle of the rear axle, F of the front axle; φ > 0 turns left.
//! Derivations: `docs/kinematics.md`.
//!
//! ```
//! use odocab_model::{motion, Vehicle};
//!
//! // The Cycab (four-wheel steering, rear ratio k) at v_F = 1.5 m/s, steering 0.2 rad left.
//! let cycab = Vehicle::cycab();
//! let (v_f, phi) = (1.5, 0.2);
//! let m = motion(&cycab, v_f, phi);
//! // Seed §3: θ̇ = v_F sin(φ + kφ) / (l_w cos kφ), and R moves along −kφ.
//! let (l, k) = (cycab.wheelbase_m(), cycab.rear_steer_ratio());
//! let yaw = v_f * (phi + k * phi).sin() / (l * (k * phi).cos());
//! assert!(m.twist.omega > 0.0 && (m.twist.omega - yaw).abs() < 1e-12);
//! assert!((m.twist.vy.atan2(m.twist.vx) + k * phi).abs() < 1e-12);
//! ```

pub mod axle_motion;
pub mod config;
pub mod encoder;
pub mod error;
pub mod geometry;
pub mod kinematics;
pub mod odometry;
pub mod pose;
pub mod run;
pub mod sensors;
pub mod slip;
pub mod time;
pub mod wheel_law;

pub use error::{ModelError, Result};
pub use geometry::{PerWheel, Traction, Vehicle, VehicleKind, Wheel, WheelId};
pub use kinematics::{motion, Motion};
pub use odometry::{Increment, Integration, SeedOdometry, WheelOdometry};
pub use pose::{rigid_alignment, wrap_angle, Pose2, Twist2};
pub use sensors::{
    ActuatorCommand, DriveCommand, GyroCalibration, GyroShape, PositionFix, SensorFrame,
};
pub use time::{Duration, Time};
pub use wheel_law::{wheel_commands, SteerGeometry, WheelCommand, WheelLaw};
