//! Recordings: every raw sensor frame, every command, the estimates with their
//! covariance, the truth where there is one, the runtime's events and statistics, and
//! the configuration and calibration in use, in one MCAP file that Foxglove opens and
//! [`read_recording`] reads back exactly (`docs/formats.md`, "Recordings").
//!
//! The loop hands [`Entry`] values (plain `Copy` data) to a [`RecordSender`], which
//! never blocks and never allocates: a bounded queue to a writer thread that encodes
//! and writes them, chunked and zstd-compressed, one chunk a second of log time, so a
//! crash loses at most the last second. What the queue cannot take is counted.

mod entries;
mod messages;
mod reader;
mod writer;

pub use entries::{
    CommandEntry, Entry, EstimateEntry, EstimatorSetup, LogEntry, Recording, RecordingHeader,
    ShortText, StatsEntry, TruthEntry, FORMAT_VERSION,
};
pub use messages::{schema_json, topics, OWN_SCHEMAS};
pub use reader::{read_recording, read_recording_bytes, ReadMode};
pub use writer::{
    create_recording, record_channel, RecordSender, RecordingHandle, RecordingSummary, WriteOptions,
};

use odocab_model::{Pose2, Time};

pub use crate::foxglove_msgs::LogLevel;

/// The row-major array of a 3×3 covariance.
pub fn row_major(m: &impl std::ops::Index<(usize, usize), Output = f64>) -> [f64; 9] {
    let mut out = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            out[3 * r + c] = m[(r, c)];
        }
    }
    out
}

/// Pushes the truth (`(truth time, pose, path length)`) and the estimates (pose,
/// row-major covariance) at `time`, the slots numbering the estimates in order: what
/// a live run's tap and the offline jobs record alike.
pub fn push_estimates(
    sender: &RecordSender,
    time: Time,
    truth: Option<(Time, Pose2, f64)>,
    estimates: impl IntoIterator<Item = (Pose2, Option<[f64; 9]>)>,
) {
    if let Some((truth_time, pose, path_length_m)) = truth {
        sender.push(Entry::Truth(TruthEntry {
            time,
            truth_time,
            pose,
            path_length_m,
        }));
    }
    for (slot, (pose, covariance)) in estimates.into_iter().enumerate() {
        sender.push(Entry::Estimate(EstimateEntry {
            time,
            slot: slot as u8,
            pose,
            covariance,
        }));
    }
}
