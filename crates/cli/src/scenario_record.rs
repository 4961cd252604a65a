//! `odocab scenario … --record DIR`: one MCAP file per run, `DIR/SCENARIO-SEED.mcap`,
//! with what `sim --record` keeps (every frame and command, the truth and estimates at
//! the evaluation's samples, the end), so `odocab replay` gives the run's row again.

use crate::vehicle_arg::SimulatedVehicle;
use odocab_eval::registry::setups;
use odocab_eval::runner::SAMPLE_EVERY;
use odocab_eval::sim::{SimSettings, Simulator, Truth};
use odocab_eval::{EvalError, Observation, RunObserver};
use odocab_log::recording::{CommandEntry, Entry, RecordSender, RecordingHandle, TruthEntry};
use odocab_model::{ActuatorCommand, Vehicle};
use odocab_server::record_tap::push_estimates;
use std::collections::BTreeMap;
use std::path::Path;

/// What every run of a campaign shares.
pub struct Campaign<'a> {
    /// The directory.
    pub dir: &'a Path,
    /// The scenario's name.
    pub scenario: &'static str,
    /// The vehicle as designed.
    pub vehicle: &'a Vehicle,
    /// The simulator's settings.
    pub settings: &'a SimSettings,
    /// The estimators' calibration.
    pub calibration: &'a odocab_eval::filter::Calibration,
    /// The vehicle's flags, for the recorded configuration.
    pub flags: &'a SimulatedVehicle,
}

impl Campaign<'_> {
    /// The recorder of the run with `seed`.
    pub fn observer(&self, seed: u64) -> odocab_eval::error::Result<Option<Box<dyn RunObserver>>> {
        let invalid = |e: anyhow::Error| EvalError::Invalid(crate::report::one_line(&e));
        let sim = Simulator::new(self.vehicle, self.settings, self.flags.wheel_law, seed)?;
        let setups = setups(self.calibration, &sim)?;
        let mut config = BTreeMap::new();
        config.insert("command".into(), "scenario".into());
        config.insert("scenario".into(), self.scenario.to_string());
        config.insert("seed".into(), seed.to_string());
        crate::vehicle_arg::describe(self.flags, &mut config).map_err(invalid)?;
        let header = crate::record::header(self.vehicle, &setups, config).map_err(invalid)?;
        let path = self.dir.join(format!("{}-{seed}.mcap", self.scenario));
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
