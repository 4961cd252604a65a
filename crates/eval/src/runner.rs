//! Runs a scenario on the simulator with every estimator, once or Monte-Carlo over seeds.

use crate::end_error::EndError;
use crate::error::{EvalError, Result};
use crate::metrics::RunMetrics;
use crate::registry::campaign_estimators;
use crate::tracks::Tracks;
use odocab_filter::{Calibration, Estimator};
use odocab_model::{ActuatorCommand, DriveCommand, Pose2, SensorFrame, Vehicle, WheelLaw};
use odocab_sim::{Scenario, Script, SimSettings, Simulator, Truth, ALIGN_S};

/// What to run: a vehicle, the simulator's settings, a wheel law, a scenario, and what
/// the estimators are told of the vehicle.
#[derive(Clone, Copy, Debug)]
pub struct Experiment<'a> {
    /// The vehicle as designed (what the wheel law commands).
    pub vehicle: &'a Vehicle,
    /// What the estimators believe: [`Calibration::nominal`] (the seed's uncalibrated
    /// vehicle) or the result of a [`CalibrationDrive`](crate::calibration_drive::CalibrationDrive).
    pub calibration: &'a Calibration,
    /// The simulator's settings (what the vehicle really is).
    pub settings: &'a SimSettings,
    /// The wheel speed law the vehicle drives with.
    pub law: WheelLaw,
    /// The test run.
    pub scenario: Scenario,
}

/// The outcome of one run (serializable for a shard file, `crate::run_serde`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// The run's seed.
    pub seed: u64,
    /// Length of R's true path, m.
    pub distance_m: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The true end pose.
    #[serde(with = "crate::run_serde::pose")]
    pub truth_end: Pose2,
    /// Each estimator's name and end error, in registry order.
    #[serde(with = "crate::run_serde::named")]
    pub end_errors: Vec<(&'static str, EndError)>,
    /// Each estimator's trajectory metrics (ATE, RPE, NEES), in registry order.
    pub metrics: Vec<RunMetrics>,
}

/// Frames between two trajectory samples (10 Hz at 500 Hz).
pub const SAMPLE_EVERY: u64 = 50;

/// A run after one frame, as an observer sees it.
pub struct Observation<'a> {
    /// The frame's index (0: the frame before anything is commanded).
    pub index: u64,
    /// The frame.
    pub frame: &'a SensorFrame,
    /// The command the estimators were given with it.
    pub command: &'a DriveCommand,
    /// What the actuators were told for the period that produced it (none before the
    /// first).
    pub actuators: Option<&'a ActuatorCommand>,
    /// The truth at the frame.
    pub truth: &'a Truth,
    /// The estimators, updated with the frame.
    pub estimators: &'a [Box<dyn Estimator>],
}

/// What watches one run of a campaign (a recorder): every frame, then the end.
pub trait RunObserver {
    /// After every frame.
    fn observe(&mut self, observation: &Observation<'_>);
    /// Once, with the truth at the end.
    fn finish(self: Box<Self>, truth: &Truth) -> Result<()>;
}

/// Makes the observer of the run with a seed (`None`: not observed).
pub type ObserverFactory<'a> = dyn Fn(u64) -> Result<Option<Box<dyn RunObserver>>> + Sync + 'a;

impl Experiment<'_> {
    /// The scenario's script for this vehicle, after [`ALIGN_S`] at rest for the
    /// estimators to align.
    pub fn script(&self) -> Result<Script> {
        Ok(self.scenario.script_aligned(self.vehicle, ALIGN_S)?)
    }

    /// One run with `seed`.
    pub fn run(&self, script: &Script, seed: u64) -> Result<RunResult> {
        self.run_observed(script, seed, |_| {})
    }

    /// One run with `seed`, watched by `observer` when there is one.
    fn run_with(
        &self,
        script: &Script,
        seed: u64,
        observer: Option<Box<dyn RunObserver>>,
    ) -> Result<RunResult> {
        let Some(mut observer) = observer else {
            return self.run(script, seed);
        };
        let mut end = None;
        let result = self.run_observed(script, seed, |o| {
            observer.observe(o);
            end = Some(*o.truth);
        })?;
        if let Some(truth) = end {
            observer.finish(&truth)?;
        }
        Ok(result)
    }

    /// One run with `seed`, calling `observer` after every frame with the frame, the
    /// command, the truth and the estimators.
    pub fn run_observed<F>(&self, script: &Script, seed: u64, mut observer: F) -> Result<RunResult>
    where
        F: FnMut(&Observation<'_>),
    {
        // A scenario with fixes brings its fix sensor (`Scenario::settings`).
        let settings = self.scenario.settings(self.settings)?;
        let mut sim = Simulator::new(self.vehicle, &settings, self.law, seed)?;
        let mut estimators = campaign_estimators(self.calibration, &sim)?;
        let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as u64;
        let mut tracks = Tracks::new(&estimators, (frames / SAMPLE_EVERY + 2) as usize, None);
        let sample = |tracks: &mut Tracks, sim: &Simulator, estimators: &[Box<dyn Estimator>]| {
            let truth = sim.truth();
            let time = truth.time.as_secs_f64();
            tracks.sample(
                sim.frame().time,
                time,
                truth.path_length_m,
                truth.pose,
                estimators,
            );
        };
        // Nothing is commanded before the first frame, as on the vehicle: its runtime
        // hands the estimators the command in force, and none is yet.
        for e in estimators.iter_mut() {
            e.update(sim.frame(), &DriveCommand::default())?;
        }
        observer(&Observation {
            index: 0,
            frame: sim.frame(),
            command: &DriveCommand::default(),
            actuators: None,
            truth: &sim.truth(),
            estimators: &estimators,
        });
        let mut command = script.command_at(sim.frame().time);
        sample(&mut tracks, &sim, &estimators);
        tracks.collect(&mut estimators);
        for k in 1..=frames {
            // What `Simulator::step` does, with the actuators kept for the observer.
            let actuators = ActuatorCommand::from_drive(
                self.vehicle,
                self.law,
                &command,
                sim.frame().steer_rad,
            );
            let frame = *sim.step_actuators(&actuators);
            for e in estimators.iter_mut() {
                e.update(&frame, &command)?;
            }
            observer(&Observation {
                index: k,
                frame: &frame,
                command: &command,
                actuators: Some(&actuators),
                truth: &sim.truth(),
                estimators: &estimators,
            });
            if k % SAMPLE_EVERY == 0 || k == frames {
                sample(&mut tracks, &sim, &estimators);
            }
            tracks.collect(&mut estimators);
            command = script.command_at(sim.frame().time);
        }
        tracks.finish(&mut estimators);
        let truth = sim.truth();
        Ok(RunResult {
            seed,
            distance_m: truth.path_length_m,
            duration_s: truth.time.as_secs_f64(),
            truth_end: truth.pose,
            end_errors: estimators
                .iter()
                .map(|e| (e.name(), EndError::between(e.estimate().pose, truth.pose)))
                .collect(),
            metrics: tracks.metrics(),
        })
    }

    /// `runs` runs with seeds `first_seed`, `first_seed + 1`, …, on up to `threads`
    /// threads; results in seed order, identical whatever the thread count.
    pub fn monte_carlo(
        &self,
        first_seed: u64,
        runs: usize,
        threads: usize,
    ) -> Result<Vec<RunResult>> {
        self.monte_carlo_observed(first_seed, runs, threads, &|| {}, &|_| Ok(None))
    }

    /// The same, calling `run_done` (from the worker threads) as each run ends (a
    /// progress bar's tick), each run watched by the observer `observers` makes for it.
    pub fn monte_carlo_observed(
        &self,
        first_seed: u64,
        runs: usize,
        threads: usize,
        run_done: &(dyn Fn() + Sync),
        observers: &ObserverFactory<'_>,
    ) -> Result<Vec<RunResult>> {
        if runs == 0 {
            return Err(EvalError::NoRuns);
        }
        let seeds: Vec<u64> = (0..runs as u64)
            .map(|i| first_seed.wrapping_add(i))
            .collect();
        self.runs_of(&seeds, threads, run_done, observers)
    }

    /// The runs with `seeds` (any of them: a shard's share of a campaign), on up to
    /// `threads` threads, watched as in [`monte_carlo_observed`](Self::monte_carlo_observed);
    /// results in the order of `seeds`, identical whatever the thread count and
    /// whichever other seeds run elsewhere. No seeds, no runs.
    pub fn runs_of(
        &self,
        seeds: &[u64],
        threads: usize,
        run_done: &(dyn Fn() + Sync),
        observers: &ObserverFactory<'_>,
    ) -> Result<Vec<RunResult>> {
        if seeds.is_empty() {
            return Ok(Vec::new());
        }
        let runs = seeds.len();
        let script = self.script()?;
        let threads = threads.clamp(1, runs);
        let chunks: Vec<Result<Vec<RunResult>>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|w| {
                    let script = &script;
                    scope.spawn(move || {
                        seeds
                            .iter()
                            .skip(w)
                            .step_by(threads)
                            .map(|&s| {
                                let result = self.run_with(script, s, observers(s)?);
                                run_done();
                                result
                            })
                            .collect::<Result<Vec<_>>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or(Err(EvalError::Worker)))
                .collect()
        });
        let mut results = Vec::with_capacity(runs);
        for chunk in chunks {
            results.extend(chunk?);
        }
        results.sort_by_key(|r| seeds.iter().position(|&s| s == r.seed));
        Ok(results)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_unknown_estimator_is_refused() {
        let text = r#"{"seed":1,"distance_m":1.0,"duration_s":1.0,"truth_end":[0,0,0],
            "end_errors":[["kalman",{"x_m":0,"y_m":0,"theta_rad":0}]],"metrics":[]}"#;
        let e = serde_json::from_str::<super::RunResult>(text).expect_err("unknown");
        assert!(
            e.to_string().contains("unknown estimator \"kalman\""),
            "{e}"
        );
    }
}
