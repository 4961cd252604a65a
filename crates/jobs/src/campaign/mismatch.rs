//! `odocab scenario … --mismatch FILE|default`: the scenarios on every vehicle of a
//! mismatch grid, and the report that says, cell by cell, how each estimator fares and
//! where its NEES test finds it overconfident or conservative.

use crate::campaign::docs::{CalibrationSummary, NeesDoc, ScenarioDoc};
use crate::error::{Context, Result};
use crate::report::Report;
use odocab_eval::mismatch::Grid;
use serde::Serialize;
use std::io::{self, Write};

/// The grid of `--mismatch`: `default`, or a file.
pub fn load_grid(arg: &str) -> Result<Grid> {
    if arg == "default" {
        return Ok(Grid::default_grid());
    }
    let text = std::fs::read_to_string(arg).with_context(|| format!("cannot read {arg}"))?;
    Grid::from_toml(&text).with_context(|| arg.to_string())
}

/// The settings file of `--sim-config` as a table (empty: the shipped settings).
pub fn base_table(path: Option<&str>) -> Result<toml::Table> {
    let Some(path) = path else {
        return Ok(toml::Table::new());
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
    toml::from_str(&text).with_context(|| path.to_string())
}

/// One cell's scenarios, and each estimator's NEES test pooled over them.
#[derive(Serialize)]
pub struct CellDoc {
    cell: String,
    scenarios: Vec<ScenarioDoc>,
    #[serde(serialize_with = "crate::report::ordered_map")]
    pooled_nees: Vec<(&'static str, NeesDoc)>,
}

impl CellDoc {
    /// The cell `name`, its scenarios' documents and the pooled tests
    /// ([`odocab_eval::pooled::pooled_nees`]).
    pub fn new(
        name: &str,
        scenarios: Vec<ScenarioDoc>,
        pooled: Vec<(&'static str, odocab_eval::metrics::NeesSummary)>,
    ) -> CellDoc {
        CellDoc {
            cell: name.to_string(),
            scenarios,
            pooled_nees: pooled.into_iter().map(|(n, s)| (n, s.into())).collect(),
        }
    }
}

/// The report of a mismatch campaign.
#[derive(Serialize)]
pub struct MismatchReport {
    calibration: CalibrationSummary,
    runs: usize,
    first_seed: u64,
    cells: Vec<CellDoc>,
    /// Cells × scenarios × estimators found overconfident (scenario `pooled`: the
    /// test over all of a cell's scenarios).
    overconfident: Vec<String>,
    /// Cells × scenarios × estimators found conservative.
    conservative: Vec<String>,
}

impl MismatchReport {
    /// The campaign's documents; the overconfident and conservative ones listed.
    pub fn new(
        calibration: CalibrationSummary,
        runs: usize,
        first_seed: u64,
        cells: Vec<CellDoc>,
    ) -> MismatchReport {
        let (mut overconfident, mut conservative) = (Vec::new(), Vec::new());
        for c in &cells {
            for s in &c.scenarios {
                for (name, e) in &s.estimators.0 {
                    let entry = format!("{} / {} / {name}", c.cell, s.scenario);
                    match e.nees.map(|n| n.verdict) {
                        Some("overconfident") => overconfident.push(entry),
                        Some("conservative") => conservative.push(entry),
                        _ => {}
                    }
                }
            }
            for (name, n) in &c.pooled_nees {
                let entry = format!("{} / pooled / {name}", c.cell);
                match n.verdict {
                    "overconfident" => overconfident.push(entry),
                    "conservative" => conservative.push(entry),
                    _ => {}
                }
            }
        }
        MismatchReport {
            calibration,
            runs,
            first_seed,
            cells,
            overconfident,
            conservative,
        }
    }
}

impl Report for MismatchReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(out, "{}", self.calibration.line())?;
        writeln!(
            out,
            "mismatch: {} cells, {} runs each from seed {}; per estimator: end position \
             error m (median), ATE m (median), mean NEES (* overconfident, ~ conservative)\n",
            self.cells.len(),
            self.runs,
            self.first_seed
        )?;
        let Some(first) = self.cells.first() else {
            return Ok(());
        };
        for (k, s) in first.scenarios.iter().enumerate() {
            writeln!(out, "scenario {}", s.scenario)?;
            write!(out, "{:<42}", "cell")?;
            for (name, _) in &s.estimators.0 {
                write!(out, " {name:>24}")?;
            }
            writeln!(out)?;
            for c in &self.cells {
                let Some(doc) = c.scenarios.get(k) else {
                    continue;
                };
                write!(out, "{:<42}", c.cell)?;
                for (_, e) in &doc.estimators.0 {
                    let nees = e.nees.map_or("      -".to_string(), |n| {
                        format!("{:>7.2}{}", n.mean, n.mark())
                    });
                    write!(
                        out,
                        " {:>7.3} {:>7.3} {nees}",
                        e.end_position_error_m.median, e.ate_m.median
                    )?;
                }
                writeln!(out)?;
            }
            writeln!(out)?;
        }
        writeln!(out, "pooled over the scenarios: mean NEES [95 % interval]")?;
        for c in &self.cells {
            write!(out, "{:<42}", c.cell)?;
            for (name, n) in &c.pooled_nees {
                write!(
                    out,
                    " {name} {:.2} [{:.2}, {:.2}]{}",
                    n.mean,
                    n.lower,
                    n.upper,
                    n.mark()
                )?;
            }
            writeln!(out)?;
        }
        writeln!(out)?;
        for (what, list) in [
            ("overconfident", &self.overconfident),
            ("conservative", &self.conservative),
        ] {
            if list.is_empty() {
                writeln!(out, "{what}: none")?;
            } else {
                writeln!(out, "{what} ({}): {}", list.len(), list.join("; "))?;
            }
        }
        Ok(())
    }
}
