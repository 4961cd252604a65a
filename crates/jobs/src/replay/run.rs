//! The replay loop: the estimators built again from their setups, fed the recorded
//! frames with the command each tick gave them, sampled at the recorded truth's
//! instants (as the live run sampled them), and checked against the estimates the
//! recording holds.

use crate::error::Result;
use odocab_eval::end_error::EndError;
use odocab_eval::registry::{build_all, Setup};
use odocab_eval::runner::RunResult;
use odocab_eval::tracks::{estimate_at_point, Tracks};
use odocab_filter::{Estimator, FixGateCounts};
use odocab_log::recording::{CommandEntry, Entry, EstimateEntry, RecordSender, TruthEntry};
use odocab_model::{DriveCommand, Pose2, SensorFrame};

/// What a replay is given.
pub struct Input<'a> {
    /// The estimators to build.
    pub setups: &'a [Setup],
    /// The frames, in time order.
    pub frames: &'a [SensorFrame],
    /// The commands, in time order (each in force until the next).
    pub commands: &'a [CommandEntry],
    /// The truth, in time order, each at a frame's time.
    pub truth: &'a [TruthEntry],
    /// The truth at the end, if the run ended cleanly.
    pub end: Option<TruthEntry>,
    /// Recorded estimates to compare with, and for each replayed estimator the
    /// recorded slot it reproduces (`None`: not compared).
    pub recorded: &'a [EstimateEntry],
    /// Per replayed estimator, the recorded slot it should reproduce.
    pub slots: Vec<Option<u8>>,
    /// The truth follows this point (body frame from R, m) and has no heading: the
    /// estimates are compared there, on positions.
    pub tracker: Option<[f64; 2]>,
}

/// How closely the replay reproduced the recorded estimates.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Reproduction {
    /// Estimates compared (pose and covariance).
    pub compared: u64,
    /// Of them, equal to the bit.
    pub identical: u64,
    /// The largest difference of a pose or covariance component.
    pub max_abs_difference: f64,
}

/// What a replay gives.
pub struct Replayed {
    /// Against the truth, when there is one.
    pub result: Option<RunResult>,
    /// The estimators' names and end poses.
    pub end_poses: Vec<(&'static str, Pose2)>,
    /// The comparison with the recorded estimates, when there were any to compare.
    pub reproduction: Option<Reproduction>,
    /// Frames an estimator refused.
    pub estimator_errors: u64,
    /// The sampled trajectories: the truth's, then each estimator's (for TUM files).
    pub trajectories: Vec<(String, Vec<(f64, Pose2)>)>,
    /// Each fix-taking estimator's gate decisions, when the frames had fixes.
    pub fix_gates: Vec<(&'static str, FixGateCounts)>,
}

/// Replays `input`, pushing what a recording of the replay holds to `record`.
pub fn replay(input: &Input<'_>, record: Option<&RecordSender>) -> Result<Replayed> {
    let mut estimators = build_all(input.setups)?;
    let mut tracks = Tracks::new(&estimators, input.truth.len() + 1, input.tracker);
    let mut truth_path = Vec::with_capacity(input.truth.len());
    let mut reproduction = Reproduction::default();
    let (mut ci, mut ti, mut ri) = (0, 0, 0);
    let mut given = DriveCommand::default();
    let mut errors = 0;
    for frame in input.frames {
        let mut command = None;
        while ci < input.commands.len() && input.commands[ci].time <= frame.time {
            given = input.commands[ci].given;
            command = Some(input.commands[ci]);
            ci += 1;
        }
        for e in estimators.iter_mut() {
            if e.update(frame, &given).is_err() {
                errors += 1;
            }
        }
        if let Some(r) = record {
            r.push(match command {
                Some(c) => Entry::Tick(*frame, c),
                None => Entry::Frame(*frame),
            });
        }
        while ti < input.truth.len() && input.truth[ti].time < frame.time {
            ti += 1;
        }
        while ti < input.truth.len() && input.truth[ti].time == frame.time {
            let t = input.truth[ti];
            let secs = t.truth_time.as_secs_f64();
            truth_path.push((secs, t.pose));
            tracks.sample(frame.time, secs, t.path_length_m, t.pose, &estimators);
            if let Some(r) = record {
                let truth = Some((t.truth_time, t.pose, t.path_length_m));
                crate::record::push_estimates(r, frame.time, truth, &estimators);
            }
            ti += 1;
        }
        tracks.collect(&mut estimators);
        while ri < input.recorded.len() && input.recorded[ri].time < frame.time {
            ri += 1;
        }
        while ri < input.recorded.len() && input.recorded[ri].time == frame.time {
            let rec = &input.recorded[ri];
            if let Some(i) = input.slots.iter().position(|s| *s == Some(rec.slot)) {
                compare(rec, estimators[i].as_ref(), &mut reproduction);
            }
            ri += 1;
        }
    }
    tracks.finish(&mut estimators);
    if let (Some(r), Some(end)) = (record, input.end) {
        r.push(Entry::End(end));
    }
    let end_poses: Vec<_> = estimators
        .iter()
        .map(|e| (e.name(), e.estimate().pose))
        .collect();
    let compared_at = |e: &dyn Estimator| match input.tracker {
        Some(point) => estimate_at_point(e.estimate(), point).pose,
        None => e.estimate().pose,
    };
    let end = input.end.or(input.truth.last().copied());
    let result = end.map(|end| RunResult {
        seed: 0,
        distance_m: end.path_length_m,
        duration_s: end.truth_time.as_secs_f64(),
        truth_end: end.pose,
        end_errors: estimators
            .iter()
            .map(|e| {
                (
                    e.name(),
                    EndError::between(compared_at(e.as_ref()), end.pose),
                )
            })
            .collect(),
        metrics: tracks.metrics(),
    });
    let mut trajectories = vec![("truth".to_string(), truth_path)];
    trajectories.extend(
        estimators
            .iter()
            .zip(tracks.tracks())
            .map(|(e, t)| (e.name().to_string(), t.estimates().collect())),
    );
    let had_fixes = input.frames.iter().any(|f| f.fix.is_some());
    let fix_gates = estimators
        .iter()
        .filter(|_| had_fixes)
        .filter_map(|e| Some((e.name(), e.fix_gate_counts()?)))
        .collect();
    Ok(Replayed {
        fix_gates,
        result: result.filter(|_| !input.truth.is_empty() || input.end.is_some()),
        end_poses,
        reproduction: (reproduction.compared > 0).then_some(reproduction),
        estimator_errors: errors,
        trajectories,
    })
}

/// Compares a recorded estimate with the replayed estimator's, component by component.
fn compare(recorded: &EstimateEntry, estimator: &dyn Estimator, out: &mut Reproduction) {
    let now = estimator.estimate();
    // Pose, then the covariance's upper triangle (what the recording keeps).
    let components = |p: odocab_model::Pose2| {
        let mut v = [0.0; 9];
        v[..3].copy_from_slice(&[p.x, p.y, p.theta]);
        v
    };
    let (mut a, mut b) = (components(recorded.pose), components(now.pose));
    match (recorded.covariance, now.covariance) {
        (Some(c), Some(p)) => {
            for (i, (r, k)) in [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
                .into_iter()
                .enumerate()
            {
                a[3 + i] = c[3 * r + k];
                b[3 + i] = p[(r, k)];
            }
        }
        (None, None) => {}
        // One has a covariance, the other not: never the same.
        _ => b[3] = f64::INFINITY,
    }
    out.compared += 1;
    let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
    if a.iter().zip(&b).all(|(x, y)| same(*x, *y)) {
        out.identical += 1;
    }
    for (x, y) in a.iter().zip(&b) {
        let d = (x - y).abs();
        if d.is_finite() {
            out.max_abs_difference = out.max_abs_difference.max(d);
        } else if !same(*x, *y) {
            out.max_abs_difference = f64::INFINITY;
        }
    }
}
