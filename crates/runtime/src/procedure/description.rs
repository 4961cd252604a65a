//! A procedure as its author writes it: steps in sequence (each awaiting an event, or
//! running tasks in parallel, or another procedure), and (event, handling) rules. Read
//! from TOML or built in code; [`Description::compile`](super::Automaton::compile) turns
//! it into the automaton the runtime runs and the checker explores.
//!
//! ```toml
//! name = "manual"
//! about = "The seed's manual driving"
//! [[step]]
//! label = "wait"
//! await = "driver_live"
//! [[step]]
//! label = "drive"
//! tasks = ["drive", "battery_watch"]
//! [[rule]]
//! on = "steer_over_limit"
//! do = "restart"
//! [[rule]]
//! on = "driver_lost"
//! do = "goto"
//! step = "wait"
//! ```

use crate::error::{Result, RuntimeError};
use crate::event::Event;
use serde::Deserialize;

/// A control law a step can run (the task catalogue).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum TaskKind {
    /// Manual driving: the driver's (v_F, φ) through the four-wheel law. Precondition: a
    /// live driver. Raises `steer_over_limit`, `speed_over_limit` (the command is
    /// clamped) and ends on `driver_lost`. No good end of its own.
    Drive,
    /// Plays a scenario's command script. Precondition: the vehicle at rest. Good end
    /// (`task_done`): the script's end.
    Script(String),
    /// A controlled stop: v_F ramped down at the configured deceleration, steering held.
    /// Good end: the vehicle at rest.
    Stop,
    /// Watches the battery voltage and reports `battery_low` (type 1). Never ends.
    BatteryWatch,
}

impl TaskKind {
    /// The task of a name in a procedure file (`drive`, `stop`, `battery_watch`,
    /// `script:NAME`).
    pub fn from_name(name: &str) -> Option<TaskKind> {
        match name {
            "drive" => Some(TaskKind::Drive),
            "stop" => Some(TaskKind::Stop),
            "battery_watch" => Some(TaskKind::BatteryWatch),
            _ => name
                .strip_prefix("script:")
                .filter(|s| !s.is_empty())
                .map(|s| TaskKind::Script(s.to_string())),
        }
    }

    /// Its name in procedure files.
    pub fn name(&self) -> String {
        match self {
            TaskKind::Drive => "drive".into(),
            TaskKind::Stop => "stop".into(),
            TaskKind::BatteryWatch => "battery_watch".into(),
            TaskKind::Script(s) => format!("script:{s}"),
        }
    }

    /// Whether it commands the actuators (at most one such task per step).
    pub fn actuates(&self) -> bool {
        !matches!(self, TaskKind::BatteryWatch)
    }
}

/// What a rule does when its event occurs during a step.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Handling {
    /// Report it; the step goes on.
    Report,
    /// Report it and restart the step's tasks (the command clamped, for a limit).
    Restart,
    /// Go on to the next step.
    Next,
    /// Go to the step with this label.
    Goto(String),
    /// A controlled stop, then the procedure ends (`stopped`).
    Stop,
    /// Brake at once; the procedure ends (`failed`).
    Exit,
}

/// One step of a sequence.
#[derive(Clone, Debug, PartialEq)]
pub enum StepBody {
    /// Brake and wait until the event (a condition: `driver_live`, `at_rest`…) holds.
    Await(Event),
    /// Run these tasks in parallel; the step ends with its actuating task's good end.
    Tasks(Vec<TaskKind>),
    /// Run another procedure's steps here, its rules applying inside them.
    Procedure(String),
}

/// A step with its label (for `goto`).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Its label, unique in the procedure.
    pub label: String,
    /// What it does.
    pub body: StepBody,
}

/// A whole procedure, as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// Its name (`manual`, `circles50`, `stop`…).
    pub name: String,
    /// One line for listings.
    pub about: String,
    /// The steps, run in sequence.
    pub steps: Vec<Step>,
    /// (event, handling) rules; the first one naming an event wins.
    pub rules: Vec<(Event, Handling)>,
}

impl Description {
    /// An empty procedure named `name` (the builder's start).
    pub fn new(name: &str, about: &str) -> Description {
        Description {
            name: name.into(),
            about: about.into(),
            steps: Vec::new(),
            rules: Vec::new(),
        }
    }

    /// Adds a step awaiting `event`.
    #[must_use]
    pub fn await_event(mut self, label: &str, event: Event) -> Description {
        self.steps.push(Step {
            label: label.into(),
            body: StepBody::Await(event),
        });
        self
    }

    /// Adds a step running `tasks` in parallel.
    #[must_use]
    pub fn tasks(mut self, label: &str, tasks: &[TaskKind]) -> Description {
        self.steps.push(Step {
            label: label.into(),
            body: StepBody::Tasks(tasks.to_vec()),
        });
        self
    }

    /// Adds a step running the procedure `name`.
    #[must_use]
    pub fn procedure(mut self, label: &str, name: &str) -> Description {
        self.steps.push(Step {
            label: label.into(),
            body: StepBody::Procedure(name.into()),
        });
        self
    }

    /// Adds the rule (`event`, `handling`).
    #[must_use]
    pub fn rule(mut self, event: Event, handling: Handling) -> Description {
        self.rules.push((event, handling));
        self
    }

    /// Reads a procedure file; errors name the key and the line.
    pub fn from_toml(text: &str) -> Result<Description> {
        let raw: RawDescription = toml::from_str(text)
            .map_err(|e| RuntimeError::Procedure(odocab_model::config::one_line(&e, text)))?;
        raw.check()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDescription {
    name: String,
    #[serde(default)]
    about: String,
    #[serde(default)]
    step: Vec<RawStep>,
    #[serde(default)]
    rule: Vec<RawRule>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    label: Option<String>,
    #[serde(rename = "await")]
    awaits: Option<String>,
    tasks: Option<Vec<String>>,
    procedure: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    on: String,
    #[serde(rename = "do")]
    handling: String,
    step: Option<String>,
}

fn bad(key: String, message: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Procedure(format!("{key}: {message}"))
}

fn event(key: String, name: &str) -> Result<Event> {
    Event::from_name(name).ok_or_else(|| bad(key, format!("unknown event {name:?}")))
}

/// `value` if it is a name: not empty, one line, no control characters. Names and labels
/// go into error messages, notices and the dashboard, each on one line.
fn name_in(key: String, value: String) -> Result<String> {
    if value.trim().is_empty() {
        return Err(bad(key, "is empty"));
    }
    if value.chars().any(char::is_control) {
        return Err(bad(
            key,
            format!("{value:?}: a name is one line without control characters"),
        ));
    }
    Ok(value)
}

impl RawDescription {
    fn check(self) -> Result<Description> {
        let name = name_in("name".into(), self.name)?;
        let mut d = Description::new(&name, &self.about);
        for (i, s) in self.step.into_iter().enumerate() {
            let key = |k: &str| format!("step[{i}].{k}");
            let label = s.label.map(|l| name_in(key("label"), l)).transpose()?;
            let body = match (s.awaits, s.tasks, s.procedure) {
                (Some(e), None, None) => StepBody::Await(event(key("await"), &e)?),
                (None, Some(tasks), None) => StepBody::Tasks(
                    tasks
                        .iter()
                        .map(|t| {
                            TaskKind::from_name(t).ok_or_else(|| {
                                bad(key("tasks"), format!(
                                    "unknown task {t:?} (expected drive, stop, battery_watch or script:NAME)"
                                ))
                            })
                        })
                        .collect::<Result<_>>()?,
                ),
                (None, None, Some(p)) => StepBody::Procedure(name_in(key("procedure"), p)?),
                _ => return Err(bad(format!("step[{i}]"), "needs exactly one of await, tasks, procedure")),
            };
            let label = label.unwrap_or_else(|| format!("step{i}"));
            d.steps.push(Step { label, body });
        }
        for (i, r) in self.rule.into_iter().enumerate() {
            let key = |k: &str| format!("rule[{i}].{k}");
            let on = event(key("on"), &r.on)?;
            let handling = match (r.handling.as_str(), r.step) {
                ("goto", Some(step)) => Handling::Goto(name_in(key("step"), step)?),
                ("goto", None) => return Err(bad(key("step"), "goto needs the step's label")),
                (_, Some(_)) => return Err(bad(key("step"), "only goto takes a step")),
                ("report", None) => Handling::Report,
                ("restart", None) => Handling::Restart,
                ("next", None) => Handling::Next,
                ("stop", None) => Handling::Stop,
                ("exit", None) => Handling::Exit,
                (other, None) => {
                    return Err(bad(
                        key("do"),
                        format!("unknown handling {other:?} (expected report, restart, next, goto, stop or exit)"),
                    ))
                }
            };
            d.rules.push((on, handling));
        }
        Ok(d)
    }
}
