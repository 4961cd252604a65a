//! `odocab procedure`: the procedures' automata explored and checked, or drawn.

use crate::error::{bail, Context, Result};
use crate::report::Report;
use odocab_runtime::procedure::{shipped, Automaton, Description};
use odocab_runtime::verify::{check as check_automaton, dot, Verdict};
use serde::Serialize;
use std::io::{self, Write};

/// A shipped procedure's description, or one read from a file.
pub fn description(name: &str) -> Result<Description> {
    if let Some(d) = shipped::description(name) {
        return Ok(d);
    }
    if !name.ends_with(".toml") && !std::path::Path::new(name).exists() {
        bail!(
            "no procedure {name:?}: expected one of {} or a procedure file",
            shipped::names().join(", ")
        );
    }
    let text = std::fs::read_to_string(name).with_context(|| format!("cannot read {name}"))?;
    Description::from_toml(&text).with_context(|| name.to_string())
}

/// A shipped procedure, or one read from a file, compiled.
pub fn load(name: &str) -> Result<Automaton> {
    let d = description(name)?;
    Automaton::compile(&d, &shipped::description).with_context(|| name.to_string())
}

/// Every property of the procedure `name` (all shipped ones when `None`) checked.
pub fn check(name: Option<&str>) -> Result<CheckReport> {
    let names: Vec<String> = match name {
        Some(n) => vec![n.to_string()],
        None => shipped::names().into_iter().map(String::from).collect(),
    };
    let verdicts = names
        .iter()
        .map(|n| {
            let a = load(n)?;
            Ok(ProcedureVerdict {
                verdict: check_automaton(&a),
                procedure: a.name,
            })
        })
        .collect::<Result<_>>()?;
    Ok(CheckReport(verdicts))
}

/// The automaton of procedure `name` as Graphviz DOT.
pub fn show(name: &str) -> Result<String> {
    let a = load(name)?;
    Ok(dot(&a, &a.name))
}

/// One procedure's verdict.
#[derive(Serialize)]
struct ProcedureVerdict {
    procedure: String,
    verdict: Verdict,
}

/// The report of `odocab procedure check`: a JSON array, one verdict per procedure.
#[derive(Serialize)]
#[serde(transparent)]
pub struct CheckReport(Vec<ProcedureVerdict>);

impl CheckReport {
    /// Whether every property of every procedure holds.
    pub fn holds(&self) -> bool {
        self.0.iter().all(|p| p.verdict.holds())
    }
}

impl Report for CheckReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        for p in &self.0 {
            let v = &p.verdict;
            writeln!(
                out,
                "{}: {} states, {} transitions explored; positions: {}",
                p.procedure,
                v.states,
                v.transitions,
                v.positions.join(", ")
            )?;
            for c in &v.checks {
                let verdict = if c.holds { "holds" } else { "FAILS" };
                writeln!(out, "  {:<13} {verdict}", c.property)?;
                for line in &c.counterexample {
                    writeln!(out, "      {line}")?;
                }
            }
        }
        Ok(())
    }
}

/// DOT `text` drawn as SVG into `path` by Graphviz's `dot`.
pub fn write_svg(text: &str, path: &str) -> Result<()> {
    let mut child = std::process::Command::new("dot")
        .args(["-Tsvg", "-o", path])
        .stdin(std::process::Stdio::piped())
        .spawn()
        .context("--svg needs Graphviz's dot (apt-get install graphviz)")?;
    child
        .stdin
        .take()
        .context("dot's input")?
        .write_all(text.as_bytes())?;
    if !child.wait()?.success() {
        bail!("dot failed to write {path}");
    }
    Ok(())
}
