//! A simulated test run recorded as a lab records one (`odocab bench-data run`): every
//! sensor frame, and the truth of a tracked point (a total station's prism, a GPS
//! antenna) at the tracker's own rate, with its noise, on its own clock. What the
//! odometry calibration and replay read, made from the simulator so the whole chain
//! can be checked against a known vehicle.

use crate::error::{EvalError, Result};
use odocab_model::run::{RecordedRun, TruthSample};
use odocab_model::{Vehicle, WheelLaw};
use odocab_sim::rng::Rng;
use odocab_sim::{Scenario, SimSettings, Simulator};

/// The random stream of the tracker's noise, apart from the simulator's own streams.
const TRACKER_STREAM: u64 = 0x7ac4;

/// How the truth of a recorded run is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracker {
    /// Where the tracked point sits on the vehicle, body frame from R, m (x forward).
    pub offset_m: [f64; 2],
    /// Samples per second, Hz (at most the sensor rate).
    pub rate_hz: f64,
    /// Standard deviation of each position, per axis, m.
    pub sigma_m: f64,
    /// Whether the truth gives the heading too (a total station with two prisms does,
    /// a single GPS antenna does not).
    pub heading: bool,
    /// The truth's clock minus the log's, s.
    pub clock_offset_s: f64,
}

impl Default for Tracker {
    /// A total station tracking a prism 0.5 m ahead of R at 10 Hz to 5 mm, positions
    /// only, on the log's clock.
    fn default() -> Tracker {
        Tracker {
            offset_m: [0.5, 0.0],
            rate_hz: 10.0,
            sigma_m: 0.005,
            heading: false,
            clock_offset_s: 0.0,
        }
    }
}

/// Drives `scenario` on `vehicle` with `seed` and records it.
pub fn record_run(
    vehicle: &Vehicle,
    settings: &SimSettings,
    law: WheelLaw,
    scenario: Scenario,
    seed: u64,
    tracker: &Tracker,
) -> Result<RecordedRun> {
    let valid = tracker.rate_hz.is_finite()
        && tracker.rate_hz > 0.0
        && tracker.sigma_m.is_finite()
        && tracker.sigma_m >= 0.0
        && tracker.clock_offset_s.is_finite()
        && tracker.offset_m.iter().all(|v| v.is_finite());
    if !valid {
        return Err(EvalError::Invalid(format!(
            "tracker: rate must be positive, σ and offsets finite, got {tracker:?}"
        )));
    }
    let script = scenario.script(vehicle)?;
    let mut sim = Simulator::new(vehicle, settings, law, seed)?;
    let period = sim.period().as_secs_f64();
    let every = ((1.0 / tracker.rate_hz) / period).round().max(1.0) as usize;
    let frames_n = (script.duration_s() / period).ceil() as usize;
    let mut noise = Rng::stream(seed, TRACKER_STREAM);
    let mut frames = Vec::with_capacity(frames_n + 1);
    let mut truth = Vec::with_capacity(frames_n / every + 2);
    for i in 0..=frames_n {
        if i > 0 {
            let command = script.command_at(sim.frame().time);
            sim.step(&command);
        }
        frames.push(*sim.frame());
        if i % every == 0 {
            let t = sim.truth();
            let (s, c) = t.pose.theta.sin_cos();
            let [dx, dy] = tracker.offset_m;
            truth.push(TruthSample {
                time_s: t.time.as_secs_f64() + tracker.clock_offset_s,
                x_m: t.pose.x + c * dx - s * dy + tracker.sigma_m * noise.normal(),
                y_m: t.pose.y + s * dx + c * dy + tracker.sigma_m * noise.normal(),
                theta_rad: if tracker.heading {
                    t.pose.theta
                } else {
                    f64::NAN
                },
            });
        }
    }
    let source = format!("{} seed {seed}", scenario.name);
    Ok(RecordedRun::from_frames(&source, vehicle, &frames, truth)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use odocab_sim::scenario;

    #[test]
    fn the_tracked_point_moves_with_the_vehicle() {
        let cycab = Vehicle::cycab();
        let tracker = Tracker {
            sigma_m: 0.0,
            heading: true,
            ..Tracker::default()
        };
        let s = scenario("straight50").expect("shipped");
        let run = record_run(
            &cycab,
            &SimSettings::default().with_surveyed_start(),
            WheelLaw::Separate,
            s,
            3,
            &tracker,
        )
        .expect("runs");
        assert!(run.truth_has_heading);
        let first = run.truth[0];
        let last = run.truth[run.truth.len() - 1];
        // At rest at the nominal start, the prism is 0.5 m ahead of R along its heading.
        assert!(
            (first.x_m - (0.5 * first.theta_rad.cos())).abs() < 1e-9,
            "{first:?}"
        );
        let travelled = (last.x_m - first.x_m).hypot(last.y_m - first.y_m);
        assert!((travelled - 50.0).abs() < 0.5, "{travelled}");
        // 10 Hz against 500 Hz frames.
        assert!((run.samples.len() as f64 / run.truth.len() as f64 - 50.0).abs() < 1.0);
    }

    #[test]
    fn a_bad_tracker_is_refused() {
        let tracker = Tracker {
            rate_hz: 0.0,
            ..Tracker::default()
        };
        let s = scenario("straight50").expect("shipped");
        let e = record_run(
            &Vehicle::cycab(),
            &SimSettings::default(),
            WheelLaw::Separate,
            s,
            1,
            &tracker,
        )
        .expect_err("refused");
        assert!(e.to_string().contains("tracker"), "{e}");
    }
}
