//! The procedures a runtime can run, each compiled and verified before the loop starts:
//! a procedure that fails the checker is refused, so the vehicle only ever runs
//! automata whose properties hold.

use crate::error::{Result, RuntimeError};
use crate::laws::ScriptLaw;
use crate::procedure::{shipped, Automaton, Description, Outcome, Position, TaskKind};
use crate::task::ScriptTask;
use crate::verify::check;
use odocab_model::Vehicle;
use odocab_sim::SCENARIOS;
use std::sync::{Mutex, PoisonError};

/// Named, verified automata.
#[derive(Clone, Debug)]
pub struct Catalogue {
    entries: Vec<(&'static str, Automaton)>,
}

impl Catalogue {
    /// Every shipped procedure.
    pub fn shipped() -> Result<Catalogue> {
        let mut c = Catalogue {
            entries: Vec::new(),
        };
        for name in shipped::names() {
            c.insert(name, shipped::automaton(name)?)?;
        }
        Ok(c)
    }

    /// Adds a procedure from a file's description (it may include shipped ones),
    /// under its own name; refused unless every property holds.
    pub fn add(&mut self, description: &Description) -> Result<usize> {
        let automaton = Automaton::compile(description, &shipped::description)?;
        self.insert(&description.name, automaton)
    }

    fn insert(&mut self, name: &str, automaton: Automaton) -> Result<usize> {
        let verdict = check(&automaton);
        if let Some(c) = verdict.checks.iter().find(|c| !c.holds) {
            return Err(RuntimeError::Procedure(format!(
                "{name}: fails the check {} (odocab procedure check shows why)",
                c.property
            )));
        }
        for step in &automaton.steps {
            for t in &step.tasks {
                if let TaskKind::Script(s) = t {
                    if !SCENARIOS.iter().any(|x| x.name == s) {
                        return Err(RuntimeError::Procedure(format!(
                            "{name}: no scenario {s:?}"
                        )));
                    }
                }
            }
        }
        self.entries.retain(|(n, _)| *n != name);
        self.entries.push((interned(name), automaton));
        Ok(self.entries.len() - 1)
    }

    /// The index of a procedure.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|(n, _)| *n == name)
    }

    /// The name of a procedure.
    pub fn name(&self, index: usize) -> Option<&'static str> {
        self.entries.get(index).map(|(n, _)| *n)
    }

    /// A procedure.
    pub fn get(&self, index: usize) -> Option<&Automaton> {
        self.entries.get(index).map(|(_, a)| a)
    }

    /// How procedure `index`'s `position` reads: the step's label, `start`,
    /// `controlled stop`, `ended: done|stopped|failed|estopped`.
    pub fn position_label(&self, index: usize, position: Position) -> String {
        match position {
            Position::Start => "start".to_string(),
            Position::Step(i) => self
                .get(index)
                .and_then(|a| a.steps.get(usize::from(i)))
                .map_or_else(|| format!("step {i}"), |s| s.label.clone()),
            Position::Stopping => "controlled stop".to_string(),
            Position::Ended(o) => format!("ended: {}", outcome_name(o)),
        }
    }

    /// A procedure, or the first one for an index out of range (never, for an index
    /// the catalogue gave).
    pub(crate) fn automaton(&self, index: usize) -> &Automaton {
        let i = if index < self.entries.len() { index } else { 0 };
        &self.entries[i].1
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Every (name, automaton).
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &Automaton)> {
        self.entries.iter().map(|(n, a)| (*n, a))
    }

    /// One script task per scenario any procedure plays, its script built for
    /// `vehicle` (before the loop: building a script allocates), after the estimators'
    /// alignment at rest (`odocab_sim::ALIGN_S`), as the evaluation's runs.
    pub fn scripts(&self, vehicle: &Vehicle) -> Result<Vec<ScriptTask>> {
        let mut tasks: Vec<ScriptTask> = Vec::new();
        for s in SCENARIOS {
            let used = self.entries.iter().any(|(_, a)| {
                a.steps
                    .iter()
                    .any(|st| st.tasks.contains(&TaskKind::Script(s.name.to_string())))
            });
            if used {
                let script = s
                    .script_aligned(vehicle, odocab_sim::ALIGN_S)
                    .map_err(|e| RuntimeError::Procedure(format!("script {}: {e}", s.name)))?;
                tasks.push(ScriptTask {
                    scenario: s.name,
                    law: ScriptLaw::new(script),
                });
            }
        }
        Ok(tasks)
    }
}

/// `name` as a `&'static str`, which the loop's notices carry without allocating: each
/// distinct name is leaked once a process, so loading the same procedure file again (a
/// notebook's repeated `simulate`) allocates nothing more, and a refused one nothing.
fn interned(name: &str) -> &'static str {
    static NAMES: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());
    let mut names = NAMES.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(n) = names.iter().find(|n| **n == name) {
        return n;
    }
    let n: &'static str = Box::leak(name.into());
    names.push(n);
    n
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Done => "done",
        Outcome::Stopped => "stopped",
        Outcome::Failed => "failed",
        Outcome::Estopped => "estopped",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_procedure_added_again_reuses_its_name() {
        let text = "name = \"again\"\n[[step]]\nlabel = \"stop\"\ntasks = [\"stop\"]\n";
        let d = Description::from_toml(text).expect("a procedure");
        let mut first = Catalogue::shipped().expect("shipped");
        let mut second = Catalogue::shipped().expect("shipped");
        let i = first.add(&d).expect("holds");
        let j = second.add(&d).expect("holds");
        let (a, b) = (first.name(i).expect("a"), second.name(j).expect("b"));
        assert_eq!(a, "again");
        assert!(std::ptr::eq(a, b), "the name was leaked twice");
        assert!(!std::ptr::eq(a, d.name.as_str()));
    }
}
