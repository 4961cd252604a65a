//! `odocab scenario … --record DIR`: one MCAP file per run, `DIR/SCENARIO-SEED.mcap`,
//! with what `sim --record` keeps (every frame and command, the truth and estimates at
//! the evaluation's samples, the end), so `odocab replay` gives the run's row again.

use crate::record::push_estimates;
use crate::vehicle::SimulatedVehicle;
use odocab_eval::error::EvalError;
use odocab_eval::registry::setups;
use odocab_eval::runner::Observation;
use odocab_eval::runner::RunObserver;
use odocab_eval::runner::SAMPLE_EVERY;
use odocab_log::recording::{CommandEntry, Entry, RecordSender, RecordingHandle, TruthEntry};
use odocab_model::{ActuatorCommand, Vehicle};
use odocab_sim::{SimSettings, Simulator, Truth};
use std::collections::BTreeMap;
use std::path::Path;

/// What every run of a campaign shares.
pub struct Campaign<'a> {
    /// The directory.
    pub dir: &'a Path,
    /// The scenario's name.
    pub scenario: &'static str,
    /// The command line, each recording's source.
    pub command_line: &'a str,
    /// The vehicle as designed.
    pub vehicle: &'a Vehicle,
    /// The simulator's settings.
    pub settings: &'a SimSettings,
    /// The estimators' calibration.
    pub calibration: &'a odocab_filter::Calibration,
    /// The vehicle's flags, for the recorded configuration.
    pub flags: &'a SimulatedVehicle,
    /// The mismatch cell the runs drive and its index in the grid, if any: its runs go
    /// to DIR/NN-CELL/ (NN from 01, in grid order).
    pub cell: Option<(usize, &'a odocab_eval::mismatch::Cell)>,
}

impl Campaign<'_> {
    /// The recorder of the run with `seed`.
    pub fn observer(&self, seed: u64) -> odocab_eval::error::Result<Option<Box<dyn RunObserver>>> {
        let invalid = |e: crate::error::JobsError| EvalError::Invalid(crate::error::chain(&e));
        let sim = Simulator::new(self.vehicle, self.settings, self.flags.wheel_law, seed)?;
        let setups = setups(self.calibration, &sim)?;
        let mut config = BTreeMap::new();
        config.insert("command".into(), "scenario".into());
        config.insert("scenario".into(), self.scenario.to_string());
        config.insert("seed".into(), seed.to_string());
        crate::vehicle::describe(self.flags, &mut config).map_err(invalid)?;
        let mut dir = self.dir.to_path_buf();
        if let Some((index, cell)) = self.cell {
            config.insert("mismatch_cell".into(), cell.name.clone());
            config.insert("mismatch_sim".into(), cell.sim.to_string());
            dir.push(format!("{:02}-{}", index + 1, slug(&cell.name)));
            std::fs::create_dir_all(&dir)
                .map_err(|e| EvalError::Invalid(format!("--record: {}: {e}", dir.display())))?;
        }
        let header = crate::record::header(self.vehicle, &setups, config, self.command_line)
            .map_err(invalid)?;
        let path = dir.join(format!("{}-{seed}.mcap", self.scenario));
        let (sender, handle) =
            crate::record::start(&path.to_string_lossy(), &header).map_err(invalid)?;
        Ok(Some(Box::new(RunRecorder {
            sender: sender.lossless(),
            handle,
            vehicle: self.vehicle.clone(),
            last: None,
        })))
    }
}

/// A cell's name as a directory name: letters and digits, the rest `-`.
fn slug(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    let parts: Vec<&str> = s.split('-').filter(|p| !p.is_empty()).collect();
    parts.join("-")
}

struct RunRecorder {
    sender: RecordSender,
    handle: RecordingHandle,
    vehicle: Vehicle,
    /// The last frame's index and time.
    last: Option<(u64, odocab_model::Time)>,
}

impl RunObserver for RunRecorder {
    fn observe(&mut self, o: &Observation<'_>) {
        let time = o.frame.time;
        let actuators = o
            .actuators
            .copied()
            .unwrap_or_else(|| ActuatorCommand::braked(&self.vehicle, o.frame.steer_rad));
        self.sender.push(Entry::Tick(
            *o.frame,
            CommandEntry {
                time,
                given: *o.command,
                actuators,
            },
        ));
        if o.index % SAMPLE_EVERY == 0 {
            let truth = Some((o.truth.time, o.truth.pose, o.truth.path_length_m));
            push_estimates(&self.sender, time, truth, o.estimators);
        }
        self.last = Some((o.index, time));
    }

    fn finish(self: Box<Self>, truth: &Truth) -> odocab_eval::error::Result<()> {
        let this = *self;
        if let Some((index, time)) = this.last {
            let entry = TruthEntry {
                time,
                truth_time: truth.time,
                pose: truth.pose,
                path_length_m: truth.path_length_m,
            };
            // The runner samples the last frame too.
            if index % SAMPLE_EVERY != 0 {
                this.sender.push(Entry::Truth(entry));
            }
            this.sender.push(Entry::End(entry));
        }
        drop(this.sender);
        this.handle
            .finish()
            .map(|_| ())
            .map_err(|e| EvalError::Invalid(e.to_string()))
    }
}
