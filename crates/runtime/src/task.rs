//! Tasks with a fixed lifecycle (the seed's algorithmic modules: `init`, `compute`,
//! `end`): `init` once before the loop (may allocate), `start` when the step that runs
//! it begins, `step` every period (must not allocate), `stop` when its step ends.
//! Inputs and outputs are typed; each task is a thin wrapper around a plain law of
//! [`crate::laws`].

use crate::event::Events;
use crate::laws::{BatteryWatch, DriverLaw, ScriptLaw, StopLaw};
use odocab_model::{DriveCommand, SensorFrame, Time};

/// What every vehicle task reads in a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// This tick's sensor frame.
    pub frame: SensorFrame,
    /// The driver's latest command (zero when there is none).
    pub driver: DriveCommand,
    /// The drive command in force (what the actuators were last given).
    pub in_force: DriveCommand,
    /// Measured speed of R, m/s.
    pub speed_m_s: f64,
}

/// A task: a control law with a lifecycle.
pub trait Task {
    /// What it reads each period.
    type Input;
    /// What it produces each period.
    type Output;
    /// Its name in procedure files and logs.
    fn name(&self) -> &'static str;
    /// Once, before the loop.
    fn init(&mut self) {}
    /// When its step begins.
    fn start(&mut self, _now: Time, _input: &Self::Input) {}
    /// Every period; exceptions go into `raised`.
    fn step(&mut self, now: Time, input: &Self::Input, raised: &mut Events) -> Self::Output;
    /// When its step ends.
    fn stop(&mut self, _now: Time) {}
}

/// `drive`: the driver's command through [`DriverLaw`].
#[derive(Clone, Debug)]
pub struct DriveTask(pub DriverLaw);

impl Task for DriveTask {
    type Input = Inputs;
    type Output = DriveCommand;
    fn name(&self) -> &'static str {
        "drive"
    }
    fn step(&mut self, _now: Time, input: &Inputs, raised: &mut Events) -> DriveCommand {
        self.0.step(&input.driver, raised)
    }
}

/// `script:NAME`: a scenario's command script through [`ScriptLaw`].
#[derive(Clone, Debug)]
pub struct ScriptTask {
    /// The scenario's name.
    pub scenario: &'static str,
    /// Its law.
    pub law: ScriptLaw,
}

impl Task for ScriptTask {
    type Input = Inputs;
    type Output = DriveCommand;
    fn name(&self) -> &'static str {
        self.scenario
    }
    fn start(&mut self, now: Time, _input: &Inputs) {
        self.law.start(now);
    }
    fn step(&mut self, now: Time, _input: &Inputs, raised: &mut Events) -> DriveCommand {
        self.law.step(now, raised)
    }
}

/// `stop`: a controlled stop through [`StopLaw`].
#[derive(Clone, Debug)]
pub struct StopTask(pub StopLaw);

impl Task for StopTask {
    type Input = Inputs;
    type Output = DriveCommand;
    fn name(&self) -> &'static str {
        "stop"
    }
    fn start(&mut self, now: Time, input: &Inputs) {
        self.0.start(now, &input.in_force);
    }
    fn step(&mut self, now: Time, _input: &Inputs, _raised: &mut Events) -> DriveCommand {
        self.0.step(now)
    }
}

/// `battery_watch`: [`BatteryWatch`] on the frame's pack voltage.
#[derive(Clone, Debug)]
pub struct BatteryTask(pub BatteryWatch);

impl Task for BatteryTask {
    type Input = Inputs;
    type Output = ();
    fn name(&self) -> &'static str {
        "battery_watch"
    }
    fn step(&mut self, now: Time, input: &Inputs, raised: &mut Events) {
        self.0.step(now, input.frame.battery_v, raised);
    }
}

/// A task added beside the procedure's, run every tick (a custom monitor).
pub type Monitor = Box<dyn Task<Input = Inputs, Output = ()> + Send>;
