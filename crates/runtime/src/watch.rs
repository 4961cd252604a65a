//! What the runtime watches on every frame, whatever the procedure: the measured speed
//! and standstill, and the sensors it cannot drive without.

use crate::event::{Event, Events};
use odocab_model::encoder::wrapped_delta;
use odocab_model::{Duration, SensorFrame, Time, Vehicle, WheelId};

/// Frames in the speed window (50 ms at 500 Hz: a count or more at walking pace).
const WINDOW: usize = 25;
const REAR: [WheelId; 2] = [WheelId::RearLeft, WheelId::RearRight];

/// The thresholds of the watch (from [`crate::RuntimeSettings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WatchSettings {
    /// Below this speed the vehicle may be at rest, m/s.
    pub standstill_speed_m_s: f64,
    /// … and it is once it stayed below for this long.
    pub standstill_time: Duration,
    /// A rear encoder silent this long is a sensor fault (type 3).
    pub encoder_timeout: Duration,
    /// A rear encoder that does not count while the other one's wheel rolls this far is
    /// stuck (type 3), m. A distance, not a time: creeping at a count a second is not
    /// a fault, and even the inner wheel of the tightest turn rolls a third as far.
    pub encoder_stuck_distance_m: f64,
    /// A steering reading this far from the actuator's target …, rad
    pub steer_mismatch_rad: f64,
    /// … for this long is a steering fault (type 3).
    pub steer_mismatch_time: Duration,
}

/// Measured speed, standstill and sensor faults, from the raw frames.
#[derive(Clone, Debug)]
pub struct Watch {
    settings: WatchSettings,
    bits: u32,
    metres_per_count: [f64; 2],
    last: [Option<u64>; 2],
    /// Cumulative counts per rear wheel, one slot per frame of the window.
    window: [[i64; 2]; WINDOW],
    times: [Time; WINDOW],
    head: usize,
    filled: usize,
    totals: [i64; 2],
    silent_since: [Option<Time>; 2],
    /// Counts of the other rear wheel since this one last counted.
    other_travel: [i64; 2],
    slow_since: Option<Time>,
    steer_off_since: Option<Time>,
    gyro_lost: bool,
    speed_m_s: f64,
}

impl Watch {
    /// A watch of `vehicle`'s rear encoders (nominal radii).
    pub fn new(vehicle: &Vehicle, settings: WatchSettings) -> Watch {
        let spec = vehicle.encoder();
        let radius = |id| vehicle.wheel(id).map_or(0.0, |w| w.radius_m);
        Watch {
            settings,
            bits: spec.counter_bits,
            metres_per_count: REAR.map(|id| spec.rad_per_count() * radius(id)),
            last: [None; 2],
            window: [[0; 2]; WINDOW],
            times: [Time::ZERO; WINDOW],
            head: 0,
            filled: 0,
            totals: [0; 2],
            silent_since: [None; 2],
            other_travel: [0; 2],
            slow_since: None,
            steer_off_since: None,
            gyro_lost: false,
            speed_m_s: 0.0,
        }
    }

    /// Speed of R over the last window, m/s (mean of the rear wheels).
    pub fn speed_m_s(&self) -> f64 {
        self.speed_m_s
    }

    /// Takes one frame and the steering target in force; raises `sensor_fault`,
    /// `gyro_lost` (once per episode), and `at_rest` or `moving`.
    pub fn step(&mut self, frame: &SensorFrame, steer_target: f64, raised: &mut Events) {
        let now = frame.time;
        let mut counted = [0i64; 2];
        for (i, id) in REAR.into_iter().enumerate() {
            match frame.encoders.get(id).flatten() {
                Some(raw) => {
                    self.silent_since[i] = None;
                    let delta = self.last[i].map_or(0, |l| wrapped_delta(l, raw, self.bits));
                    self.last[i] = Some(raw);
                    self.totals[i] += delta;
                    counted[i] = delta;
                }
                None => {
                    let since = *self.silent_since[i].get_or_insert(now);
                    if now - since >= self.settings.encoder_timeout {
                        raised.insert(Event::SensorFault);
                    }
                }
            }
        }
        self.stuck(counted, raised);
        self.window[self.head] = self.totals;
        self.times[self.head] = now;
        let oldest = if self.filled + 1 < WINDOW {
            0
        } else {
            (self.head + 1) % WINDOW
        };
        self.filled = (self.filled + 1).min(WINDOW);
        let span = (now - self.times[oldest]).as_secs_f64();
        self.speed_m_s = if span > 0.0 {
            (0..2)
                .map(|i| {
                    (self.totals[i] - self.window[oldest][i]) as f64 * self.metres_per_count[i]
                })
                .sum::<f64>()
                / (2.0 * span)
        } else {
            0.0
        };
        self.head = (self.head + 1) % WINDOW;

        if self.speed_m_s.abs() < self.settings.standstill_speed_m_s {
            // Slow but not yet for long: no verdict, the context keeps the last one.
            let since = *self.slow_since.get_or_insert(now);
            if now - since >= self.settings.standstill_time {
                raised.insert(Event::AtRest);
            }
        } else {
            self.slow_since = None;
            raised.insert(Event::Moving);
        }

        let steer_ok = frame.steer_rad.is_finite()
            && (frame.steer_rad - steer_target).abs() <= self.settings.steer_mismatch_rad;
        if steer_ok {
            self.steer_off_since = None;
        } else {
            let since = *self.steer_off_since.get_or_insert(now);
            if !frame.steer_rad.is_finite() || now - since >= self.settings.steer_mismatch_time {
                raised.insert(Event::SensorFault);
            }
        }

        let gyro_lost = !frame.gyro_v.is_finite();
        if gyro_lost && !self.gyro_lost {
            raised.insert(Event::GyroLost);
        }
        self.gyro_lost = gyro_lost;
    }

    /// A rear counter frozen while the other wheel rolls on: stuck.
    fn stuck(&mut self, counted: [i64; 2], raised: &mut Events) {
        for i in 0..2 {
            if counted[i] != 0 {
                self.other_travel[i] = 0;
                continue;
            }
            self.other_travel[i] += counted[1 - i].abs();
            let rolled = self.other_travel[i] as f64 * self.metres_per_count[1 - i];
            if rolled >= self.settings.encoder_stuck_distance_m {
                raised.insert(Event::SensorFault);
            }
        }
    }
}
