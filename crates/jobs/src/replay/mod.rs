//! `odocab replay`: the estimators run again on a recording (an MCAP file of `sim
//! --record`, or a CSV run), with the table `scenario` prints against the truth. A
//! recording replayed with its own setups reproduces its estimates bit for bit, and
//! the report says how many it compared.

pub mod csv;
pub mod estimates;
pub mod frames;
pub mod plot;
pub mod run;

use crate::campaign::docs::EstimatorDocs;
use crate::error::{bail, Context, JobsError, Result};
use crate::record::RecordingDoc;
use crate::replay::run::{replay, Input, Replayed, Reproduction};
use crate::report::Report;
use odocab_eval::registry::{Setup, NAMES, OFFLINE};
use odocab_eval::report::summarize;
use odocab_filter::Calibration;
use odocab_log::recording::{read_recording, ReadMode, Recording};
use odocab_model::Pose2;
use serde::Serialize;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Arguments of `odocab replay`.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The recording: an MCAP file (`odocab sim --record`), or a CSV run (native
    /// columns, or a foreign file with --mapping; docs/formats.md).
    pub file: PathBuf,
    /// An estimator to run (repeatable). Default: the recording's and ekf-smoother; for
    /// a CSV run odometry, seed-ekf, ekf and ekf-smoother.
    pub estimators: Vec<String>,
    /// A calibration file (docs/formats.md) for the estimators instead of what the
    /// recording says they were given (ekf-oracle keeps its own).
    pub calibration: Option<String>,
    /// CSV run: the TOML mapping of a foreign file's columns.
    pub mapping: Option<PathBuf>,
    /// CSV run: the vehicle, a TOML file or a shipped name (cycab, car, tricycle).
    /// Default: cycab.
    pub config: Option<String>,
    /// CSV run: where the truth's tracked point is on the vehicle, body frame from R,
    /// m (the mapping's `truth.point_m` when it gives one; else 0,0). Without the
    /// truth's heading, the estimates are compared at that point.
    pub tracker: Option<[f64; 2]>,
    /// Write the sampled trajectories as TUM files (truth.txt, NAME.txt) into DIR,
    /// for `evo_ape tum DIR/truth.txt DIR/ekf.txt --align`.
    pub export_tum: Option<PathBuf>,
    /// Draw the truth and each estimator's trajectory (as the ATE compares them), named
    /// with its ATE, and the log's position fixes as dots, to an SVG map.
    pub plot: Option<PathBuf>,
    /// Record the replay to an MCAP file.
    pub record: Option<String>,
    /// Replay what a damaged recording holds before the damage.
    pub salvage: bool,
    /// The command line that asked for the job, kept as a recording's source.
    pub command_line: String,
}

/// Runs the command.
pub fn run(args: &Settings) -> Result<impl Report> {
    // A run: a CSV file, or any file but a recording read through a mapping (a
    // candump log through a CAN mapping).
    let extension_is = |x: &str| {
        args.file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(x))
    };
    let is_csv = extension_is("csv") || (args.mapping.is_some() && !extension_is("mcap"));
    let source = if is_csv {
        let calibrated = match &args.calibration {
            Some(path) => crate::vehicle::load_tracked_pose(path)?,
            None => None,
        };
        crate::replay::csv::load(
            &args.file,
            args.mapping.as_deref(),
            args.config.as_deref(),
            args.tracker,
            calibrated,
        )?
    } else {
        if args.mapping.is_some() || args.config.is_some() || args.tracker.is_some() {
            bail!("--mapping, --config and --tracker are for CSV runs: a recording names its vehicle and truth");
        }
        let mode = if args.salvage {
            ReadMode::Salvage
        } else {
            ReadMode::Strict
        };
        read_recording(&args.file, mode)?
    };
    let (mut setups, slots, compare) =
        choose(&args.estimators, args.calibration.as_deref(), &source)?;
    crate::replay::csv::adapt(&source.header.config, &mut setups)?;
    let header = crate::record::replay_header(&source.header, &setups, &args.command_line)?;
    let recording = match &args.record {
        // Not paced by a clock: the recorder is waited for, never dropped from.
        Some(path) => crate::record::start(path, &header).map(|(s, h)| Some((s.lossless(), h)))?,
        None => None,
    };
    let input = Input {
        setups: &setups,
        frames: &source.frames,
        commands: &source.commands,
        truth: &source.truth,
        end: source.end,
        recorded: if compare { &source.estimates } else { &[] },
        slots,
        tracker: source
            .header
            .config
            .get(crate::replay::csv::TRACKER)
            .map(|t| crate::files::parse_offset(t))
            .transpose()
            .map_err(|e| JobsError::Invalid(format!("the tracked point: {e}")))?,
    };
    let replayed = replay(&input, recording.as_ref().map(|(sender, _)| sender))?;
    let recorded = match recording {
        Some((sender, handle)) => {
            drop(sender);
            Some(RecordingDoc::new(&handle.finish()?))
        }
        None => None,
    };
    let tum = match &args.export_tum {
        Some(dir) => Some(export_tum(dir, &replayed)?),
        None => None,
    };
    if let Some(path) = &args.plot {
        crate::replay::plot::write(path, &source.header.source, &replayed, &source.frames)?;
    }
    let report = ReplayReport::new(args, &source, &replayed, tum, recorded);
    Ok(report)
}

/// The setups of `estimators` (none: the recording's and the offline ones) on
/// `source`, given the calibration file `calibration` or what the recording says, adapted
/// to a CSV run's signals: what `odocab replay` builds.
pub fn setups(
    estimators: &[String],
    calibration: Option<&str>,
    source: &Recording,
) -> Result<Vec<Setup>> {
    let (mut setups, _, _) = choose(estimators, calibration, source)?;
    crate::replay::csv::adapt(&source.header.config, &mut setups)?;
    Ok(setups)
}

/// The estimators to replay, the recorded slot each reproduces, and whether the
/// recorded estimates are to be compared (not when the calibration is replaced).
fn choose(
    estimators: &[String],
    calibration: Option<&str>,
    source: &Recording,
) -> Result<(Vec<Setup>, Vec<Option<u8>>, bool)> {
    let vehicle = &source.header.vehicle;
    let replaced = match calibration {
        Some(path) => Some(crate::vehicle::load_calibration(path, vehicle)?),
        None => None,
    };
    let recorded: Vec<(Setup, u8)> = source
        .header
        .estimators
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let name = NAMES.iter().find(|n| **n == e.name).with_context(|| {
                format!("the recording's estimator {:?} is unknown here", e.name)
            })?;
            let calibration: Calibration = serde_json::from_str(&e.calibration_json)
                .with_context(|| format!("the recorded calibration of {name}"))?;
            Ok((
                Setup {
                    name,
                    calibration,
                    start: e.start,
                },
                i as u8,
            ))
        })
        .collect::<Result<_>>()?;
    let names: Vec<String> = if estimators.is_empty() {
        // Replay is offline: the smoother too, on ekf's setup.
        let mut names: Vec<String> = recorded.iter().map(|(s, _)| s.name.to_string()).collect();
        for offline in OFFLINE {
            if !names.iter().any(|n| n == offline) {
                names.push(offline.to_string());
            }
        }
        names
    } else {
        estimators.to_vec()
    };
    let mut names = names;
    if estimators.is_empty() {
        names.retain(|n| unavailable(source, n).is_none());
    }
    // What an estimator the recording lacks is given: the recorded `ekf`'s calibration
    // and start, or the nominal vehicle at the first recorded start.
    let base = recorded
        .iter()
        .find(|(s, _)| s.name == "ekf")
        .or(recorded.first())
        .map(|(s, _)| (s.calibration.clone(), s.start));
    let (base_calibration, base_start) =
        base.unwrap_or_else(|| (Calibration::nominal(vehicle), Pose2::default()));
    let mut setups = Vec::new();
    let mut slots = Vec::new();
    for name in &names {
        let known = NAMES
            .iter()
            .find(|n| **n == name.as_str())
            .with_context(|| format!("--estimator {name}: unknown; known: {}", NAMES.join(", ")))?;
        if let Some(why) = unavailable(source, known) {
            bail!("--estimator {known}: it cannot run on this log: {why}");
        }
        let mut setup = match recorded.iter().find(|(s, _)| s.name == *known) {
            Some((s, slot)) => {
                slots.push(Some(*slot));
                s.clone()
            }
            None if *known == "ekf-oracle" => {
                bail!(
                    "--estimator ekf-oracle: the recording has no oracle (its truth's calibration)"
                )
            }
            None => {
                slots.push(None);
                Setup {
                    name: known,
                    calibration: base_calibration.clone(),
                    start: base_start,
                }
            }
        };
        if let (Some(c), false) = (&replaced, setup.name == "ekf-oracle") {
            setup.calibration = c.clone();
        }
        setups.push(setup);
    }
    Ok((setups, slots, replaced.is_none()))
}

/// Why `name` cannot run on a CSV run's signals, if it cannot (`ekf-smoother` runs on
/// `ekf`'s).
fn unavailable<'a>(source: &'a Recording, name: &str) -> Option<&'a String> {
    let base = if name == "ekf-smoother" { "ekf" } else { name };
    let key = format!("{}{base}", crate::replay::csv::UNAVAILABLE);
    source.header.config.get(&key)
}

/// The estimators a CSV run's signals leave out, with the reason.
fn not_replayed(source: &Recording) -> Vec<NotReplayed> {
    let prefix = crate::replay::csv::UNAVAILABLE;
    source
        .header
        .config
        .iter()
        .filter_map(|(key, why)| {
            key.strip_prefix(prefix).map(|name| NotReplayed {
                estimator: name.to_string(),
                why: why.clone(),
            })
        })
        .collect()
}

/// Writes `DIR/truth.txt` and one `DIR/NAME.txt` per estimator; and whether the truth
/// has positions only (a tracked point without a heading, whose orientation is then
/// written as the identity: evo_ape's default, the translation part, compares positions
/// only, so its aligned ATE is still odocab's).
fn export_tum(dir: &Path, replayed: &Replayed) -> Result<(Vec<String>, bool)> {
    if replayed
        .trajectories
        .first()
        .is_none_or(|(_, t)| t.is_empty())
    {
        bail!("--export-tum: the recording has no truth to sample the trajectories at");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut written = Vec::new();
    let mut positions_only = false;
    for (i, (name, poses)) in replayed.trajectories.iter().enumerate() {
        let path = dir.join(format!("{name}.txt"));
        if i == 0 && poses.iter().any(|(_, p)| p.theta.is_nan()) {
            positions_only = true;
            let identity: Vec<(f64, Pose2)> = poses
                .iter()
                .map(|&(t, p)| (t, Pose2::new(p.x, p.y, 0.0)))
                .collect();
            odocab_log::tum::write_tum(&path, &identity)?;
        } else {
            odocab_log::tum::write_tum(&path, poses)?;
        }
        written.push(path.display().to_string());
    }
    Ok((written, positions_only))
}

/// The report of `odocab replay`.
#[derive(Serialize)]
struct ReplayReport {
    file: String,
    source: String,
    software: String,
    frames: usize,
    duration_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    damage: Option<String>,
    reproduction: Option<Reproduction>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    not_replayed: Vec<NotReplayed>,
    estimator_errors: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    estimators: Option<EstimatorDocs>,
    end_poses: Vec<EndPose>,
    /// Each fix-taking estimator's gate decisions (accepted, gated, reacquired).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    fix_gates: Vec<FixGate>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tum: Option<Vec<String>>,
    /// The truth in the TUM files has positions only, its orientation the identity.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    tum_truth_positions_only: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    plot: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<RecordingDoc>,
}

/// An estimator a CSV run cannot feed, and why.
#[derive(Serialize)]
struct NotReplayed {
    estimator: String,
    why: String,
}

#[derive(Serialize)]
struct FixGate {
    estimator: &'static str,
    #[serde(flatten)]
    counts: odocab_filter::FixGateCounts,
}

#[derive(Serialize)]
struct EndPose {
    estimator: &'static str,
    x_m: f64,
    y_m: f64,
    theta_deg: f64,
}

impl ReplayReport {
    fn new(
        args: &Settings,
        source: &Recording,
        replayed: &Replayed,
        tum: Option<(Vec<String>, bool)>,
        recording: Option<RecordingDoc>,
    ) -> ReplayReport {
        let positions_only = tum.as_ref().is_some_and(|(_, p)| *p);
        let duration_s = match (source.frames.first(), source.frames.last()) {
            (Some(a), Some(b)) => (b.time - a.time).as_secs_f64(),
            _ => 0.0,
        };
        ReplayReport {
            file: args.file.display().to_string(),
            source: source.header.source.clone(),
            software: source.header.software.clone(),
            frames: source.frames.len(),
            duration_s,
            damage: source.damage.clone(),
            reproduction: replayed.reproduction,
            not_replayed: not_replayed(source),
            estimator_errors: replayed.estimator_errors,
            estimators: replayed
                .result
                .as_ref()
                .map(|r| EstimatorDocs::new(&summarize(std::slice::from_ref(r)))),
            end_poses: replayed
                .end_poses
                .iter()
                .map(|(estimator, p)| EndPose {
                    estimator,
                    x_m: p.x,
                    y_m: p.y,
                    theta_deg: p.theta.to_degrees(),
                })
                .collect(),
            fix_gates: replayed
                .fix_gates
                .iter()
                .map(|&(estimator, counts)| FixGate { estimator, counts })
                .collect(),
            tum: tum.map(|(files, _)| files),
            tum_truth_positions_only: positions_only,
            plot: args.plot.as_ref().map(|p| p.display().to_string()),
            recording,
        }
    }
}

impl Report for ReplayReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(
            out,
            "replay: {} ({} frames, {:.1} s), recorded by {}: {}",
            self.file, self.frames, self.duration_s, self.software, self.source
        )?;
        if let Some(d) = &self.damage {
            writeln!(
                out,
                "salvaged: the file is damaged at {d}; replayed what came before"
            )?;
        }
        match &self.reproduction {
            Some(r) if r.identical == r.compared => writeln!(
                out,
                "reproduced: all {} recorded estimates, bit for bit",
                r.compared
            )?,
            Some(r) => writeln!(
                out,
                "NOT reproduced: {} of {} recorded estimates identical, largest difference {:e}",
                r.identical, r.compared, r.max_abs_difference
            )?,
            None => writeln!(out, "reproduction: nothing to compare")?,
        }
        if !self.not_replayed.is_empty() {
            let each: Vec<String> = self
                .not_replayed
                .iter()
                .map(|n| format!("{} ({})", n.estimator, n.why))
                .collect();
            writeln!(out, "not replayed on this log: {}", each.join("; "))?;
        }
        if self.estimator_errors > 0 {
            writeln!(
                out,
                "{} frames refused by an estimator",
                self.estimator_errors
            )?;
        }
        match &self.estimators {
            Some(e) => e.write_table(out)?,
            None => {
                writeln!(out, "no truth: end poses only")?;
                for p in &self.end_poses {
                    writeln!(
                        out,
                        "{:<12} x {:>10.3} m  y {:>10.3} m  θ {:>8.2}°",
                        p.estimator, p.x_m, p.y_m, p.theta_deg
                    )?;
                }
            }
        }
        for g in &self.fix_gates {
            let c = g.counts;
            writeln!(
                out,
                "{} fixes: {} accepted, {} gated, {} re-acquisitions",
                g.estimator, c.accepted, c.gated, c.reacquired
            )?;
        }
        for t in self.tum.iter().flatten() {
            writeln!(out, "wrote {t}")?;
        }
        if self.tum_truth_positions_only {
            writeln!(out, "the truth has no heading: truth.txt holds its positions with the identity orientation (evo_ape's default, the translation part, compares positions only)")?;
        }
        if let Some(p) = &self.plot {
            writeln!(out, "wrote {p}")?;
        }
        if let Some(r) = &self.recording {
            writeln!(out, "{}", r.line())?;
        }
        Ok(())
    }
}
