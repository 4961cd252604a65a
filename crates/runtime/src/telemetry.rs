//! The snapshot the onboard loop publishes every tick, handed to readers (dashboard,
//! recorder) through a wait-free triple buffer: the loop never waits for a reader and
//! never allocates, a reader always gets the newest whole snapshot.

use crate::procedure::{Actuation, Position};
use nalgebra::Matrix3;
use odocab_model::Pose2;

/// At most this many estimators run onboard.
pub const MAX_ESTIMATORS: usize = 8;

/// One estimator's belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateSnapshot {
    /// Its name (`odometry`, `ekf`…).
    pub name: &'static str,
    /// Pose of R.
    pub pose: Pose2,
    /// Covariance of (x, y, θ), where it has one.
    pub covariance: Option<Matrix3<f64>>,
}

/// Everything a reader may show, as of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Telemetry {
    /// Runtime time (the frame's), s.
    pub t_s: f64,
    /// Ticks run.
    pub cycle: u64,
    /// Steering sensor φ, rad.
    pub steer_rad: f64,
    /// Last compass heading, rad.
    pub compass_rad: Option<f64>,
    /// Battery pack voltage, V.
    pub battery_v: f64,
    /// Measured speed of R, m/s.
    pub speed_m_s: f64,
    /// The command in force: v_F, m/s.
    pub cmd_speed_m_s: f64,
    /// The command in force: φ, rad.
    pub cmd_steer_rad: f64,
    /// E-stop latched.
    pub estop: bool,
    /// A live driver sends commands.
    pub driver: bool,
    /// The running procedure's index in the catalogue.
    pub procedure: usize,
    /// Where it is.
    pub position: Position,
    /// What the actuators do.
    pub actuation: Actuation,
    /// The backend's ground truth, where it has one.
    pub truth: Option<Pose2>,
    /// The estimators' beliefs (the first `estimator_count`).
    pub estimates: [Option<EstimateSnapshot>; MAX_ESTIMATORS],
    /// Deadline misses so far.
    pub deadline_misses: u64,
    /// Exceptions so far, by level (type 1, 2, 3).
    pub exceptions: [u64; 3],
    /// This tick's start jitter, µs.
    pub jitter_us: f64,
    /// The largest start jitter so far, µs.
    pub max_jitter_us: f64,
    /// The sequence number of the driver's command last sent to the actuators.
    pub applied_seq: Option<u64>,
}

impl Default for Telemetry {
    fn default() -> Telemetry {
        Telemetry {
            t_s: 0.0,
            cycle: 0,
            steer_rad: 0.0,
            compass_rad: None,
            battery_v: 0.0,
            speed_m_s: 0.0,
            cmd_speed_m_s: 0.0,
            cmd_steer_rad: 0.0,
            estop: false,
            driver: false,
            procedure: 0,
            position: Position::Start,
            actuation: Actuation::Brake,
            truth: None,
            estimates: [None; MAX_ESTIMATORS],
            deadline_misses: 0,
            exceptions: [0; 3],
            jitter_us: 0.0,
            max_jitter_us: 0.0,
            applied_seq: None,
        }
    }
}

/// The loop's end of the buffer.
pub type TelemetryWriter = triple_buffer::Input<Telemetry>;
/// A reader's end (one per reader thread; it fans out further itself).
pub type TelemetryReader = triple_buffer::Output<Telemetry>;

/// A connected writer and reader.
pub fn telemetry() -> (TelemetryWriter, TelemetryReader) {
    triple_buffer::triple_buffer(&Telemetry::default())
}
