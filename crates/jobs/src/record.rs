//! `--record FILE.mcap`: the recording's header (the estimators' setups, the
//! configuration in use) and its start, the type of the runtime's tap (the binary
//! passes the server's, `odocab_server::record_tap`; `sim` attaches it), and the
//! estimates pushed as the tap pushes them, for the offline jobs (replay, campaigns).

use crate::error::{Context, Result};
use odocab_eval::registry::Setup;
use odocab_filter::Estimator;
use odocab_log::recording::{
    create_recording, EstimatorSetup, RecordSender, RecordingHandle, RecordingHeader,
    RecordingSummary, WriteOptions,
};
use odocab_model::Vehicle;
use odocab_model::{Pose2, Time};
use odocab_runtime::SimBackend;
use odocab_runtime::Tap;
use std::collections::BTreeMap;
use std::path::Path;

/// The header of a recording of `setups` on `vehicle`, asked for by `command_line`.
pub fn header(
    vehicle: &Vehicle,
    setups: &[Setup],
    config: BTreeMap<String, String>,
    command_line: &str,
) -> Result<RecordingHeader> {
    // The offline estimators' estimates come late: a recording leaves them out.
    let estimators = setups
        .iter()
        .filter(|s| !odocab_eval::registry::OFFLINE.contains(&s.name))
        .map(|s| {
            Ok(EstimatorSetup {
                name: s.name.to_string(),
                calibration_json: serde_json::to_string(&s.calibration)
                    .context("the calibration as JSON")?,
                start: s.start,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(RecordingHeader {
        software: format!("odocab {}", env!("CARGO_PKG_VERSION")),
        source: command_line.to_string(),
        vehicle: vehicle.clone(),
        estimators,
        config,
    })
}

/// The header of a replay's recording: the source's, with the setups replayed.
pub fn replay_header(
    source: &RecordingHeader,
    setups: &[Setup],
    command_line: &str,
) -> Result<RecordingHeader> {
    let mut config = source.config.clone();
    config.insert("replayed_from".into(), source.source.clone());
    header(&source.vehicle, setups, config, command_line)
}

/// Creates the recording at `path`.
pub fn start(path: &str, header: &RecordingHeader) -> Result<(RecordSender, RecordingHandle)> {
    let (sender, handle) = create_recording(Path::new(path), header, WriteOptions::default())?;
    Ok((sender, handle))
}

/// A runtime's recording tap on `sender`, recording the estimates every `ticks` ticks
/// (`None` when it cannot).
pub type MakeTap = fn(RecordSender, u64) -> Option<Box<dyn Tap<SimBackend>>>;

/// What was recorded, for a report.
#[derive(serde::Serialize)]
pub struct RecordingDoc {
    path: String,
    messages: u64,
    bytes: u64,
    dropped: u64,
}

impl RecordingDoc {
    /// The summary's figures.
    pub fn new(summary: &RecordingSummary) -> RecordingDoc {
        RecordingDoc {
            path: summary.path.display().to_string(),
            messages: summary.messages,
            bytes: summary.bytes,
            dropped: summary.dropped,
        }
    }

    /// One line on what was recorded.
    pub fn line(&self) -> String {
        let dropped = if self.dropped > 0 {
            format!(
                ", {} entries DROPPED (the writer fell behind)",
                self.dropped
            )
        } else {
            String::new()
        };
        format!(
            "recorded: {} ({} messages, {:.2} MB){dropped}",
            self.path,
            self.messages,
            self.bytes as f64 / 1e6
        )
    }
}

/// Pushes the truth and every estimate at `time` as the runtime's tap does: a delayed
/// estimator's (a smoother's) is left out, and the slots number the others.
pub fn push_estimates(
    sender: &RecordSender,
    time: Time,
    truth: Option<(Time, Pose2, f64)>,
    estimators: &[Box<dyn Estimator>],
) {
    let estimates = estimators.iter().filter(|e| !e.is_delayed()).map(|e| {
        let est = e.estimate();
        (
            est.pose,
            est.covariance
                .as_ref()
                .map(odocab_log::recording::row_major),
        )
    });
    odocab_log::recording::push_estimates(sender, time, truth, estimates);
}
