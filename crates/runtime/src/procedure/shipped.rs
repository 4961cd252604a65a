//! The procedures odocab ships: `manual` (the seed's), `stop` (a controlled stop) and
//! one per scenario, named after it (`circles50`: its command script, then a stop).

use super::automaton::Automaton;
use super::description::{Description, TaskKind};
use crate::error::{Result, RuntimeError};
use odocab_sim::SCENARIOS;

const MANUAL: &str = include_str!("../../procedures/manual.toml");
const STOP: &str = include_str!("../../procedures/stop.toml");

/// The description of a shipped procedure, if `name` is one.
pub fn description(name: &str) -> Option<Description> {
    match name {
        // The shipped files are tested to parse (`shipped_procedures_parse`).
        "manual" => Description::from_toml(MANUAL).ok(),
        "stop" => Description::from_toml(STOP).ok(),
        _ => SCENARIOS.iter().find(|s| s.name == name).map(|s| {
            Description::new(s.name, s.description)
                .tasks(
                    "run",
                    &[TaskKind::Script(s.name.to_string()), TaskKind::BatteryWatch],
                )
                .procedure("end", "stop")
        }),
    }
}

/// Every shipped procedure's name, `manual` first.
pub fn names() -> Vec<&'static str> {
    let mut names = vec!["manual", "stop"];
    names.extend(SCENARIOS.iter().map(|s| s.name));
    names
}

/// A shipped procedure, compiled.
pub fn automaton(name: &str) -> Result<Automaton> {
    let d = description(name).ok_or_else(|| RuntimeError::UnknownProcedure(name.into()))?;
    Automaton::compile(&d, &description)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_procedures_parse() {
        Description::from_toml(MANUAL).expect("manual.toml");
        Description::from_toml(STOP).expect("stop.toml");
        for name in names() {
            automaton(name).expect(name);
        }
    }
}
