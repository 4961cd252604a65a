//! Time as a value: the algorithms never read a clock, the caller hands them time.
//!
//! Integer nanoseconds, so that replay and simulation are bit-identical and time
//! arithmetic never accumulates rounding.

use std::ops::{Add, Sub};

/// An instant, in nanoseconds since an arbitrary epoch (the start of a run, usually).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Time(i64);

/// A signed span of time, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Duration(i64);

impl Time {
    /// The epoch.
    pub const ZERO: Time = Time(0);

    /// From nanoseconds since the epoch.
    pub const fn from_nanos(nanos: i64) -> Self {
        Time(nanos)
    }

    /// Nanoseconds since the epoch.
    pub const fn as_nanos(self) -> i64 {
        self.0
    }

    /// Seconds since the epoch, as a float (for display and physics, never for ordering).
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
}

impl Duration {
    /// No time at all.
    pub const ZERO: Duration = Duration(0);

    /// From nanoseconds.
    pub const fn from_nanos(nanos: i64) -> Self {
        Duration(nanos)
    }

    /// From microseconds.
    pub const fn from_micros(micros: i64) -> Self {
        Duration(micros * 1_000)
    }

    /// From milliseconds.
    pub const fn from_millis(millis: i64) -> Self {
        Duration(millis * 1_000_000)
    }

    /// From seconds, rounded to the nearest nanosecond.
    pub fn from_secs_f64(secs: f64) -> Self {
        Duration((secs * 1e9).round() as i64)
    }

    /// The period of a frequency in hertz, rounded to the nearest nanosecond.
    pub fn from_hz(hz: f64) -> Self {
        Self::from_secs_f64(1.0 / hz)
    }

    /// Nanoseconds.
    pub const fn as_nanos(self) -> i64 {
        self.0
    }

    /// Seconds as a float.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 * 1e-9
    }
}

impl Add<Duration> for Time {
    type Output = Time;
    fn add(self, rhs: Duration) -> Time {
        Time(self.0 + rhs.0)
    }
}

impl Sub<Time> for Time {
    type Output = Duration;
    fn sub(self, rhs: Time) -> Duration {
        Duration(self.0 - rhs.0)
    }
}

impl Add for Duration {
    type Output = Duration;
    fn add(self, rhs: Duration) -> Duration {
        Duration(self.0 + rhs.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 µs = 10³ ns, 1 ms = 10⁶ ns, 1 s = 10⁹ ns; the difference of two instants is
    /// the later less the earlier, and spans add.
    #[test]
    fn units_and_arithmetic_of_time() {
        assert_eq!(Duration::from_micros(250).as_nanos(), 250_000);
        assert_eq!(Duration::from_millis(-3).as_nanos(), -3_000_000);
        assert_eq!(Time::from_nanos(1_500_000_000).as_secs_f64(), 1.5);
        let (early, late) = (
            Time::from_nanos(2_000_000_000),
            Time::from_nanos(5_250_000_000),
        );
        assert_eq!(late - early, Duration::from_millis(3250));
        assert_eq!(early - late, Duration::from_millis(-3250));
        let sum = Duration::from_millis(2) + Duration::from_micros(700);
        assert_eq!(sum, Duration::from_micros(2700));
        assert_eq!(early + sum, Time::from_nanos(2_002_700_000));
    }

    #[test]
    fn arithmetic_is_exact_over_an_hour_of_500_hz_ticks() {
        let dt = Duration::from_hz(500.0);
        assert_eq!(dt.as_nanos(), 2_000_000);
        let mut t = Time::ZERO;
        for _ in 0..(3600 * 500) {
            t = t + dt;
        }
        assert_eq!(t.as_nanos(), 3_600_000_000_000);
        assert_eq!((t - Time::ZERO).as_secs_f64(), 3600.0);
    }
}
