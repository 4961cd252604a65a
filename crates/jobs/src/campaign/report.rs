//! The report of a campaign from its runs: what `scenario` prints, and `merge` from
//! the shards; the scenarios, or a mismatch grid's cells.

use crate::campaign::docs::{CalibrationSummary, ScenarioDoc};
use crate::campaign::mismatch;
use crate::campaign::plan::Campaign;
use crate::error::Result;
use crate::report::Report;
use odocab_eval::runner::RunResult;
use odocab_sim::scenario;
use serde::Serialize;
use std::io::{self, Write};

/// One scenario's document, or several under `scenarios`.
#[derive(Serialize)]
#[serde(untagged)]
enum Scenarios {
    One(ScenarioDoc),
    All { scenarios: Vec<ScenarioDoc> },
}

/// The report of `odocab scenario` without a grid.
#[derive(Serialize)]
pub struct ScenarioReport {
    #[serde(flatten)]
    scenarios: Scenarios,
    calibration: CalibrationSummary,
}

impl Report for ScenarioReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(out, "{}\n", self.calibration.line())?;
        match &self.scenarios {
            Scenarios::One(doc) => doc.write_table(out),
            Scenarios::All { scenarios } => scenarios.iter().try_for_each(|d| d.write_table(out)),
        }
    }
}

/// A campaign's report from its runs (`results[cell][scenario]`, in seed order): what
/// `scenario` prints, and `merge` from the shards.
pub fn campaign_report(
    campaign: &Campaign,
    calibration: CalibrationSummary,
    results: Vec<Vec<Vec<RunResult>>>,
) -> Result<CampaignReport> {
    let docs = |per_scenario: Vec<Vec<RunResult>>| -> Result<Vec<ScenarioDoc>> {
        campaign
            .scenarios
            .iter()
            .zip(per_scenario)
            .map(|(name, runs)| Ok(ScenarioDoc::new(campaign, scenario(name)?, &runs)))
            .collect()
    };
    if let Some(names) = &campaign.cells {
        let cells = names
            .iter()
            .zip(results)
            .map(|(name, per_scenario)| {
                let pooled = odocab_eval::pooled::pooled_nees(&per_scenario);
                Ok(mismatch::CellDoc::new(name, docs(per_scenario)?, pooled))
            })
            .collect::<Result<Vec<_>>>()?;
        return Ok(CampaignReport::Mismatch(mismatch::MismatchReport::new(
            calibration,
            campaign.runs,
            campaign.first_seed,
            cells,
        )));
    }
    let mut docs = docs(results.into_iter().next().unwrap_or_default())?;
    let scenarios = match docs.len() {
        1 => Scenarios::One(docs.remove(0)),
        _ => Scenarios::All { scenarios: docs },
    };
    Ok(CampaignReport::Scenarios(ScenarioReport {
        scenarios,
        calibration,
    }))
}

/// The report of `odocab scenario` (or `merge`): the scenarios, or a mismatch grid's.
#[derive(Serialize)]
#[serde(untagged)]
pub enum CampaignReport {
    /// The scenarios on the configured vehicle.
    Scenarios(ScenarioReport),
    /// The scenarios on every cell of a mismatch grid.
    Mismatch(mismatch::MismatchReport),
}

impl Report for CampaignReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        match self {
            CampaignReport::Scenarios(r) => r.write_table(out),
            CampaignReport::Mismatch(r) => r.write_table(out),
        }
    }
}
