//! What a recording holds, as plain values: its header (the estimators' setups, the
//! configuration), the entries the loop hands the writer, and a whole recording read
//! back. The leaf the writer, the reader and the message codecs all stand on.

use crate::foxglove_msgs::LogLevel;
use odocab_model::{ActuatorCommand, DriveCommand, Pose2, SensorFrame, Time, Vehicle};
use std::collections::BTreeMap;
use std::fmt;

/// The recording format's version, in its `odocab` metadata (readers refuse others).
pub const FORMAT_VERSION: &str = "1";

/// One estimator as it was set up: what replay needs to build it again.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorSetup {
    /// Its name (`odometry`, `ekf`…).
    pub name: String,
    /// Its calibration, as the JSON of `odocab_filter::Calibration` (opaque here).
    pub calibration_json: String,
    /// The pose it started from.
    pub start: Pose2,
}

/// What a recording says about itself, written once at its start.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingHeader {
    /// The software that wrote it (`odocab 0.1.0`).
    pub software: String,
    /// What was recorded: the command line, or a scenario and seed.
    pub source: String,
    /// The vehicle as designed (its frames' wheels, the 3D scene).
    pub vehicle: Vehicle,
    /// The estimators in recording order (an [`EstimateEntry`]'s `slot`).
    pub estimators: Vec<EstimatorSetup>,
    /// Everything else in use, by name: the simulator's settings, the seed, the wheel
    /// law, the procedure, the calibration file (as text).
    pub config: BTreeMap<String, String>,
}

/// A tick's commands: what the estimators were given, and what the actuators were told.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandEntry {
    /// The tick's frame time.
    pub time: Time,
    /// The drive command the estimators were handed with this tick's frame.
    pub given: DriveCommand,
    /// The actuators' command written at the end of the tick.
    pub actuators: ActuatorCommand,
}

/// One estimator's belief after a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateEntry {
    /// The tick's frame time.
    pub time: Time,
    /// The estimator's index in [`RecordingHeader::estimators`].
    pub slot: u8,
    /// Pose of R.
    pub pose: Pose2,
    /// Covariance of (x, y, θ), row-major, where it has one.
    pub covariance: Option<[f64; 9]>,
}

/// The truth after a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthEntry {
    /// The tick's frame time (what it pairs with).
    pub time: Time,
    /// The truth's own time.
    pub truth_time: Time,
    /// Pose of R.
    pub pose: Pose2,
    /// Length of R's path since the start, m.
    pub path_length_m: f64,
}

/// An event of the runtime, as one log line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogEntry {
    /// When.
    pub time: Time,
    /// How serious.
    pub level: LogLevel,
    /// Who says it (`runtime`, a procedure's name).
    pub name: ShortText,
    /// What happened.
    pub message: ShortText,
}

/// The runtime's counts, a few times a second.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StatsEntry {
    /// The tick's frame time.
    pub time: Time,
    /// Ticks run.
    pub cycles: u64,
    /// Deadline misses so far.
    pub deadline_misses: u64,
    /// Exception episodes by level (type 1, 2, 3).
    pub exceptions: [u64; 3],
    /// Frames an estimator refused.
    pub estimator_errors: u64,
    /// This tick's start jitter, µs.
    pub jitter_us: f64,
    /// The largest start jitter so far, µs.
    pub max_jitter_us: f64,
    /// Entries the recorder's queue could not take so far.
    pub dropped: u64,
}

/// What the loop records.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Entry {
    /// A raw sensor frame.
    Frame(SensorFrame),
    /// A tick's commands.
    Command(CommandEntry),
    /// A tick's frame and its commands in one push (what a loop records every tick).
    Tick(SensorFrame, CommandEntry),
    /// An estimate.
    Estimate(EstimateEntry),
    /// The truth.
    Truth(TruthEntry),
    /// An event.
    Log(LogEntry),
    /// The runtime's counts.
    Stats(StatsEntry),
    /// The truth at the run's end (after the last tick), once.
    End(TruthEntry),
}

impl Entry {
    /// Its log time.
    pub fn time(&self) -> Time {
        match self {
            Entry::Frame(f) => f.time,
            Entry::Command(c) => c.time,
            Entry::Tick(f, _) => f.time,
            Entry::Estimate(e) => e.time,
            Entry::Truth(t) => t.time,
            Entry::Log(l) => l.time,
            Entry::Stats(s) => s.time,
            Entry::End(t) => t.time,
        }
    }
}

/// Everything a recording holds, read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// Its header.
    pub header: RecordingHeader,
    /// The frames, in time order.
    pub frames: Vec<SensorFrame>,
    /// The commands, in time order (a command stays in force until the next).
    pub commands: Vec<CommandEntry>,
    /// The estimates, in time order.
    pub estimates: Vec<EstimateEntry>,
    /// The truth, in time order.
    pub truth: Vec<TruthEntry>,
    /// The truth at the run's end, when the run ended cleanly.
    pub end: Option<TruthEntry>,
    /// The events.
    pub logs: Vec<(Time, LogLevel, String, String)>,
    /// The last statistics written.
    pub last_stats: Option<StatsEntry>,
    /// Where a salvaged file was damaged, and how (`None`: read whole).
    pub damage: Option<String>,
}

/// Text of at most [`ShortText::CAPACITY`] bytes held inline (no allocation), cut at a
/// character boundary when longer.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ShortText {
    bytes: [u8; ShortText::CAPACITY],
    len: u8,
}

impl ShortText {
    /// Bytes it can hold.
    pub const CAPACITY: usize = 96;

    /// The text of `args`, formatted without allocating.
    pub fn format(args: fmt::Arguments<'_>) -> ShortText {
        let mut t = ShortText {
            bytes: [0; ShortText::CAPACITY],
            len: 0,
        };
        // Writing into it never fails: what does not fit is dropped.
        let _ = fmt::write(&mut t, args);
        t
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or("")
    }
}

impl fmt::Write for ShortText {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = ShortText::CAPACITY - usize::from(self.len);
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        let start = usize::from(self.len);
        self.bytes[start..start + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take as u8;
        Ok(())
    }
}

impl fmt::Debug for ShortText {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl From<&str> for ShortText {
    fn from(s: &str) -> ShortText {
        ShortText::format(format_args!("{s}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_text_cuts_at_a_character_boundary() {
        let long = "é".repeat(100);
        let t = ShortText::from(long.as_str());
        assert_eq!(t.as_str().len(), ShortText::CAPACITY);
        assert!(long.starts_with(t.as_str()));
        let odd = format!("x{long}");
        let t = ShortText::from(odd.as_str());
        assert_eq!(t.as_str().len(), ShortText::CAPACITY - 1);
    }
}
