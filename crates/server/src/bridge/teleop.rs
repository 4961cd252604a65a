//! Foxglove's teleop as a drive command: a `geometry_msgs/Twist` (JSON) read as the
//! speed of F and a yaw rate, turned into (v_F, φ) with the vehicle's own kinematics;
//! and the check that the commands come often enough to beat the command timeout.

use odocab_model::kinematics::motion;
use odocab_model::{DriveCommand, Vehicle};
use serde::Deserialize;
use std::time::{Duration, Instant};

/// Below this |v_F| (m/s) a yaw rate cannot be steered for: the steering is held.
pub(crate) const STILL_M_S: f64 = 0.01;
/// Halvings of the steering range: far below a micro-radian.
const BISECTIONS: usize = 60;
/// Consecutive slow intervals before the warning (one long gap is a pause, not a rate).
const SLOW_INTERVALS: u32 = 2;
/// At most one slow-rate warning per this.
const WARN_EVERY: Duration = Duration::from_secs(10);

/// A vector of a Twist; a missing component is 0.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub(crate) struct Vector3 {
    #[serde(default)]
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    #[serde(default)]
    pub z: f64,
}

/// `geometry_msgs/Twist` in its JSON encoding (as the Foxglove app publishes it).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
pub(crate) struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

impl Twist {
    /// Parses a message's payload; the error says what is wrong, for the client.
    pub(crate) fn parse(payload: &[u8]) -> Result<Twist, String> {
        let t: Twist = serde_json::from_slice(payload)
            .map_err(|e| format!("not a geometry_msgs/Twist in JSON: {e}"))?;
        if !t.angular.z.is_finite() {
            return Err("angular.z must be a finite yaw rate, rad/s".to_string());
        }
        Ok(t)
    }
}

/// A Twist as a drive command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mapped {
    pub command: DriveCommand,
    /// The yaw rate asked for needs more steering than the vehicle has: φ is at its limit.
    pub steer_saturated: bool,
}

/// v_F = `linear.x`; φ is the steering at which the vehicle's kinematics
/// (`motion(vehicle, v_F, φ)`) turn at `angular.z`, found by bisection (the yaw rate per
/// unit v_F grows with φ), or the steering limit where no φ does. At |v_F| below
/// [`STILL_M_S`] the vehicle cannot turn: φ stays `held` (the last one sent).
pub(crate) fn drive_of_twist(vehicle: &Vehicle, twist: &Twist, held: f64) -> Mapped {
    let (v, omega) = (twist.linear.x, twist.angular.z);
    let command = |steer_rad| DriveCommand {
        front_speed_m_s: v,
        steer_rad,
    };
    if !(v.abs() >= STILL_M_S && v.is_finite()) {
        return Mapped {
            command: command(held),
            steer_saturated: false,
        };
    }
    let per_speed = |phi: f64| motion(vehicle, 1.0, phi).twist.omega;
    let target = omega / v;
    let limit = vehicle.max_steer_rad();
    let (phi, saturated) = if target >= per_speed(limit) {
        (limit, target > per_speed(limit))
    } else if target <= per_speed(-limit) {
        (-limit, target < per_speed(-limit))
    } else {
        let (mut lo, mut hi) = (-limit, limit);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if per_speed(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi), false)
    };
    Mapped {
        command: command(phi),
        steer_saturated: saturated,
    }
}

/// Watches the Twists' arrival: commands further apart than the command timeout let the
/// vehicle brake between them.
#[derive(Clone, Debug)]
pub(crate) struct SlowRate {
    timeout: Duration,
    pause: Duration,
    last: Option<Instant>,
    slow_in_a_row: u32,
    warned: Option<Instant>,
}

impl SlowRate {
    /// Intervals above `timeout` are slow; one above `pause` starts afresh (the client
    /// stopped and started again).
    pub(crate) fn new(timeout: Duration, pause: Duration) -> SlowRate {
        SlowRate {
            timeout,
            pause,
            last: None,
            slow_in_a_row: 0,
            warned: None,
        }
    }

    /// A Twist arrived at `now`: the rate seen (Hz) when it is time to warn.
    pub(crate) fn arrival(&mut self, now: Instant) -> Option<f64> {
        let interval = self.last.map(|t| now.saturating_duration_since(t));
        self.last = Some(now);
        match interval {
            Some(i) if i > self.timeout && i <= self.pause => self.slow_in_a_row += 1,
            _ => self.slow_in_a_row = 0,
        }
        let due = self
            .warned
            .is_none_or(|w| now.saturating_duration_since(w) >= WARN_EVERY);
        match interval {
            Some(i) if self.slow_in_a_row >= SLOW_INTERVALS && due => {
                self.warned = Some(now);
                Some(1.0 / i.as_secs_f64())
            }
            _ => None,
        }
    }

    /// The warning for a rate of `hz`: what it does and how to raise the Teleop panel's.
    pub(crate) fn warning(&self, hz: f64) -> String {
        let timeout = self.timeout.as_secs_f64();
        format!(
            "teleop: Twist commands arrive at {hz:.1} Hz, slower than the {:.0} ms command \
             timeout allows (above {:.0} Hz): the vehicle brakes between them. Raise the \
             Teleop panel's \"Publish rate\" (its settings) to {:.0} Hz or more.",
            timeout * 1e3,
            1.0 / timeout,
            recommended_hz(self.timeout)
        )
    }
}

/// A publish rate that keeps a few commands within each timeout (10 Hz for 250 ms).
pub(crate) fn recommended_hz(timeout: Duration) -> f64 {
    (2.5 / timeout.as_secs_f64()).ceil()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twist(v: f64, omega: f64) -> Twist {
        Twist {
            linear: Vector3 {
                x: v,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: omega,
                ..Vector3::default()
            },
        }
    }

    #[test]
    fn the_steering_found_turns_at_the_yaw_rate_asked() {
        for name in ["cycab", "car", "tricycle"] {
            let vehicle = Vehicle::builtin(name).expect("shipped vehicle");
            let pairs = [
                (1.0, 0.9),
                (2.0, -0.5),
                (-1.0, 0.3),
                (0.5, 0.99),
                (3.0, 0.0),
            ];
            for (v, share) in pairs {
                // A share of the yaw rate at the steering limit, so always reachable.
                let omega = share * motion(&vehicle, v, vehicle.max_steer_rad()).twist.omega;
                let m = drive_of_twist(&vehicle, &twist(v, omega), 0.0);
                assert!(!m.steer_saturated, "{name} {v} {omega}");
                let turned = motion(&vehicle, v, m.command.steer_rad).twist.omega;
                assert!(
                    (turned - omega).abs() < 1e-9,
                    "{name}: {turned} for {omega}"
                );
                assert_eq!(m.command.front_speed_m_s, v);
            }
        }
    }

    #[test]
    fn beyond_the_steering_limit_it_saturates_and_at_rest_it_holds() {
        let vehicle = Vehicle::cycab();
        let m = drive_of_twist(&vehicle, &twist(0.5, 5.0), 0.0);
        assert!(m.steer_saturated);
        assert_eq!(m.command.steer_rad, vehicle.max_steer_rad());
        let r = drive_of_twist(&vehicle, &twist(-0.5, 5.0), 0.0);
        assert_eq!(r.command.steer_rad, -vehicle.max_steer_rad(), "reversing");
        let held = drive_of_twist(&vehicle, &twist(0.0, 1.0), 0.2);
        assert_eq!(held.command.steer_rad, 0.2);
        assert_eq!(held.command.front_speed_m_s, 0.0);
    }

    #[test]
    fn twists_parse_and_nonsense_does_not() {
        let t = Twist::parse(br#"{"linear":{"x":1,"y":0,"z":0},"angular":{"x":0,"y":0,"z":-0.5}}"#)
            .expect("twist");
        assert_eq!(t, twist(1.0, -0.5));
        assert_eq!(
            Twist::parse(br#"{"linear":{"x":2},"angular":{}}"#).expect("partial"),
            twist(2.0, 0.0)
        );
        for bad in [
            &b"not json"[..],
            br#"{"linear":{"x":"fast"},"angular":{}}"#,
            br#"{"linear":{"x":1}}"#,
            br#"[1,2]"#,
            br#"{"linear":{"x":1e400},"angular":{}}"#,
            b"",
        ] {
            assert!(
                Twist::parse(bad).is_err(),
                "{}",
                String::from_utf8_lossy(bad)
            );
        }
    }

    #[test]
    fn a_slow_rate_warns_once_and_a_pause_does_not() {
        let t0 = Instant::now();
        let ms = |n: u64| t0 + Duration::from_millis(n);
        let mut s = SlowRate::new(Duration::from_millis(250), Duration::from_secs(10));
        // 20 Hz, then a 3 s pause, then 20 Hz again: no warning.
        let fast: Vec<u64> = (0..20)
            .map(|i| i * 50)
            .chain((0..20).map(|i| 4000 + i * 50))
            .collect();
        assert!(fast.iter().all(|&t| s.arrival(ms(t)).is_none()));
        // 1 Hz: the second slow interval warns, with the rate seen.
        assert_eq!(s.arrival(ms(6000)), None);
        let hz = s.arrival(ms(7000)).expect("warned");
        assert!((hz - 1.0).abs() < 1e-9);
        // Not again for 10 s.
        assert!((8..17).all(|k| s.arrival(ms(k * 1000)).is_none()));
        assert!(s.arrival(ms(17_000)).is_some());
        let w = s.warning(1.0);
        assert!(
            w.contains("Publish rate") && w.contains("10 Hz") && w.contains("250 ms"),
            "{w}"
        );
    }

    #[test]
    fn the_recommended_rate_beats_the_timeout() {
        assert_eq!(recommended_hz(Duration::from_millis(250)), 10.0);
        assert!(recommended_hz(Duration::from_millis(100)) > 10.0);
    }
}
