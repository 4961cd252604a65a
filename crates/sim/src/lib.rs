//! # odocab-sim
//!
//! The simulated vehicle that stands in for the Cycab everywhere in odocab. Its errors
//! come from physical causes, never from noise added to the pose:
//!
//! - [`dynamics`]: a planar body (mass, yaw inertia) on four (or three) wheels, each with
//!   its steering angle from the linkage ([`odocab_model::wheel_law::linkage_steer_angles`],
//!   so a linkage that misses the Jeantaud condition scrubs), its own speed servo (lag,
//!   torque and power limits) and a [`tyre`] with relaxation and a friction circle.
//!   Slip emerges from the linkage, the wheel speed law, true radii that differ from the
//!   nominal ones, and the [`ground`] (random yield, bumps, load changes).
//! - [`sensors`] and [`battery`]: wrapping encoder counters, the steering sensor, the
//!   seed's rate gyro behind a 12-bit ADC, a compass, the pack voltage; all produce an
//!   [`odocab_model::SensorFrame`] at 500 Hz.
//! - [`gyro_unit`]: one rate gyro as it left the factory (scale error, asymmetry,
//!   nonlinearity, axis misalignment, null offset), drawn from its serial number
//!   (`[gyro] unit`), never from a run's seed; its true best line.
//! - [`bench`](mod@bench): that unit on the seed's rate table (a wrapping encoder, speed steps
//!   beyond saturation, the motor drives' noise bursts) and at rest for a static
//!   recording: the gyro bench's files, row by row.
//! - [`script`] and [`scenarios`]: test runs as command scripts (`straight50`,
//!   `circles50`, `umbmark-cw`/`-ccw`, `figure8`, `slalom`, `mixed`; with position
//!   fixes, `fix-drive` and `fix-outage`).
//! - [`simulator`]: all of it behind `Simulator::step`, with the ground truth.
//! - [`faults`]: scheduled faults (an encoder stuck or silent, the gyro silent or at a
//!   rail, the compass disturbed, the steering sensor frozen, a motor failed, frames
//!   late) from TOML or command-line specs, attached with `Simulator::set_faults`.
//! - [`config`]: the simulator's settings (`config/sim.toml`), checked once.
//!
//! Everything random follows from a run's seed through [`rng`]: the same seed gives a
//! bit-identical run. Time is a value; nothing reads a clock, nothing allocates per step.
//! Physics and calibration: `docs/simulator.md`.
//!
//! ```
//! use odocab_model::{DriveCommand, Time, Vehicle, WheelLaw};
//! use odocab_sim::{SimSettings, Simulator};
//!
//! // The Cycab asked for 1 m/s straight ahead for 2 s (1000 frames at 500 Hz).
//! let cycab = Vehicle::cycab();
//! let mut sim = Simulator::new(&cycab, &SimSettings::quiet(), WheelLaw::Separate, 7)?;
//! let go = DriveCommand { front_speed_m_s: 1.0, steer_rad: 0.0 };
//! let start = sim.truth();
//! for _ in 0..1000 {
//!     sim.step(&go);
//! }
//! let truth = sim.truth();
//! assert_eq!(truth.time - start.time, odocab_model::Duration::from_millis(2000));
//! // The servos take time to reach the speed: less than 2 m, but well on the way.
//! assert!(truth.path_length_m > 1.0 && truth.path_length_m < 2.0, "{}", truth.path_length_m);
//! # Ok::<(), odocab_sim::SimError>(())
//! ```

pub mod battery;
pub mod bench;
pub mod config;
pub mod dynamics;
pub mod error;
pub mod faults;
pub mod ground;
pub mod gyro_unit;
pub mod rng;
pub mod scenarios;
pub mod script;
pub mod sensors;
pub mod simulator;
pub mod tyre;

pub use config::{SimConfig, SimSettings};
pub use error::{Result, SimError};
pub use faults::{Fault, FaultKind, FaultSchedule};
pub use gyro_unit::GyroUnit;
pub use scenarios::{
    every_scenario, scenario, Scenario, ALIGN_S, FIX_SCENARIOS, SCENARIOS, STRESS_SCENARIOS,
};
pub use script::{Script, ScriptBuilder};
pub use simulator::{Simulator, Truth};
