//! The control laws the tasks wrap: plain structs, no clock (time is a value), no
//! allocation in `step`.

use crate::event::{Event, Events};
use odocab_model::{DriveCommand, Duration, Time, Vehicle};
use odocab_sim::Script;

/// Manual driving: the driver's command, clamped to the vehicle's limits; a command
/// beyond a limit raises its type-2 exception (the procedure reports it and restarts
/// the task, so driving goes on with the clamped command).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverLaw {
    max_steer_rad: f64,
    top_speed_m_s: f64,
}

impl DriverLaw {
    /// The law for `vehicle`'s limits.
    pub fn new(vehicle: &Vehicle) -> DriverLaw {
        DriverLaw {
            max_steer_rad: vehicle.max_steer_rad(),
            top_speed_m_s: vehicle.top_speed_m_s(),
        }
    }

    /// The command to apply for the driver's `command`; a non-finite field is zero
    /// (the server refuses those before they get here).
    pub fn step(&self, command: &DriveCommand, raised: &mut Events) -> DriveCommand {
        let steer = finite_or_zero(command.steer_rad);
        let speed = finite_or_zero(command.front_speed_m_s);
        if steer.abs() > self.max_steer_rad {
            raised.insert(Event::SteerOverLimit);
        }
        if speed.abs() > self.top_speed_m_s {
            raised.insert(Event::SpeedOverLimit);
        }
        DriveCommand {
            front_speed_m_s: speed.clamp(-self.top_speed_m_s, self.top_speed_m_s),
            steer_rad: steer.clamp(-self.max_steer_rad, self.max_steer_rad),
        }
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// Plays a command script from the time it starts; its good end is the script's end.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptLaw {
    script: Script,
    started: Time,
}

impl ScriptLaw {
    /// The law playing `script`.
    pub fn new(script: Script) -> ScriptLaw {
        ScriptLaw {
            script,
            started: Time::ZERO,
        }
    }

    /// Starts the script at `now`.
    pub fn start(&mut self, now: Time) {
        self.started = now;
    }

    /// The command at `now`; raises `task_done` once the script has played to its end.
    pub fn step(&self, now: Time, raised: &mut Events) -> DriveCommand {
        let elapsed = now - self.started;
        if elapsed.as_secs_f64() >= self.script.duration_s() {
            raised.insert(Event::TaskDone);
        }
        self.script.command_at(Time::ZERO + elapsed)
    }
}

/// A controlled stop: v_F ramped from the speed in force to zero at a fixed
/// deceleration, the steering held where it was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopLaw {
    decel_m_s2: f64,
    from: DriveCommand,
    started: Time,
}

impl StopLaw {
    /// A stop at `decel_m_s2` (> 0).
    pub fn new(decel_m_s2: f64) -> StopLaw {
        StopLaw {
            decel_m_s2,
            from: DriveCommand::default(),
            started: Time::ZERO,
        }
    }

    /// Starts the stop at `now` from the command in force.
    pub fn start(&mut self, now: Time, in_force: &DriveCommand) {
        self.started = now;
        self.from = *in_force;
    }

    /// The command at `now`.
    pub fn step(&self, now: Time) -> DriveCommand {
        let t = (now - self.started).as_secs_f64();
        let v0 = self.from.front_speed_m_s;
        let v = (v0.abs() - self.decel_m_s2 * t).max(0.0);
        DriveCommand {
            front_speed_m_s: v.copysign(v0),
            steer_rad: self.from.steer_rad,
        }
    }
}

/// Watches the pack voltage: `battery_low` (type 1) once it stays below the threshold,
/// raised again only after it recovered above threshold + hysteresis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryWatch {
    low_v: f64,
    hysteresis_v: f64,
    hold: Duration,
    below_since: Option<Time>,
    reported: bool,
}

impl BatteryWatch {
    /// A watch raising below `low_v` held for `hold` (load peaks sag the voltage).
    pub fn new(low_v: f64, hysteresis_v: f64, hold: Duration) -> BatteryWatch {
        BatteryWatch {
            low_v,
            hysteresis_v,
            hold,
            below_since: None,
            reported: false,
        }
    }

    /// Takes one voltage reading.
    pub fn step(&mut self, now: Time, battery_v: f64, raised: &mut Events) {
        if battery_v < self.low_v {
            let since = *self.below_since.get_or_insert(now);
            if !self.reported && now - since >= self.hold {
                raised.insert(Event::BatteryLow);
                self.reported = true;
            }
        } else {
            self.below_since = None;
            if battery_v > self.low_v + self.hysteresis_v {
                self.reported = false;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_driver_law_clamps_and_raises() {
        let v = Vehicle::cycab();
        let law = DriverLaw::new(&v);
        let mut raised = Events::NONE;
        let out = law.step(
            &DriveCommand {
                front_speed_m_s: 1.0,
                steer_rad: 1.0,
            },
            &mut raised,
        );
        assert_eq!(out.steer_rad, v.max_steer_rad());
        assert_eq!(out.front_speed_m_s, 1.0);
        assert_eq!(raised, Events::of(&[Event::SteerOverLimit]));
        let mut raised = Events::NONE;
        let out = law.step(
            &DriveCommand {
                front_speed_m_s: f64::NAN,
                steer_rad: -0.1,
            },
            &mut raised,
        );
        assert_eq!((out.front_speed_m_s, out.steer_rad), (0.0, -0.1));
        assert!(raised.is_empty());
    }

    #[test]
    fn the_stop_ramps_down_at_the_deceleration_and_holds_the_steering() {
        let mut stop = StopLaw::new(1.0);
        let from = DriveCommand {
            front_speed_m_s: -2.0,
            steer_rad: 0.2,
        };
        stop.start(Time::from_nanos(1_000_000_000), &from);
        let at = |s: f64| stop.step(Time::from_nanos(((1.0 + s) * 1e9) as i64));
        assert_eq!(at(0.0), from);
        assert!((at(0.5).front_speed_m_s + 1.5).abs() < 1e-12);
        assert_eq!(at(3.0).front_speed_m_s, 0.0);
        assert_eq!(at(3.0).steer_rad, 0.2);
    }

    #[test]
    fn the_battery_watch_reports_once_per_episode() {
        let mut w = BatteryWatch::new(46.5, 0.5, Duration::from_millis(100));
        let t = |ms: i64| Time::ZERO + Duration::from_millis(ms);
        let mut count = 0;
        for (ms, v) in [
            (0, 46.0),
            (50, 46.0),
            (100, 46.0),
            (150, 46.0),
            (200, 46.8),
            (300, 46.0),
            (400, 46.0),
            (500, 47.5),
            (600, 46.0),
            (700, 46.0),
        ] {
            let mut raised = Events::NONE;
            w.step(t(ms), v, &mut raised);
            count += usize::from(raised.contains(Event::BatteryLow));
        }
        // Once for the first episode; 46.8 V is inside the hysteresis, so the second
        // dip is the same episode; after 47.5 V a new one is reported.
        assert_eq!(count, 2);
    }
}
