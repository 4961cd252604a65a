//! Campaigns beyond one machine: a shard's raw results written to its file, and the
//! shards merged into the report one run would print, bit for bit
//! (`docs/campaigns.md`; the shards' share of the runs: [`plan`](super::plan)).

use crate::campaign::docs::CalibrationSummary;
use crate::campaign::plan::{Campaign, Shard};
use crate::campaign::report::{campaign_report, CampaignReport};
use crate::error::{bail, Context, JobsError, Result};
use crate::report::Report;
use odocab_eval::runner::RunResult;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// One run of a shard, where it belongs.
#[derive(Serialize, Deserialize)]
pub struct ShardRun {
    /// The cell's index (0 without a grid).
    pub cell: usize,
    /// The scenario's index in [`Campaign::scenarios`].
    pub scenario: usize,
    /// What the run gave.
    pub result: RunResult,
}

/// A shard file.
#[derive(Serialize, Deserialize)]
struct ShardFile {
    /// `odocab.shard`.
    format: String,
    /// The version of the software that ran it: shards of different builds may differ.
    software: String,
    shard: Shard,
    campaign: Campaign,
    /// The estimators' calibration, as the report gives it.
    calibration: serde_json::Value,
    runs: Vec<ShardRun>,
}

const FORMAT: &str = "odocab.shard";

/// Writes shard `shard` of `campaign` to `path`.
pub fn write(
    path: &Path,
    shard: Shard,
    campaign: &Campaign,
    calibration: &CalibrationSummary,
    runs: Vec<ShardRun>,
) -> Result<ShardWritten> {
    let file = ShardFile {
        format: FORMAT.into(),
        software: env!("CARGO_PKG_VERSION").into(),
        shard,
        campaign: campaign.clone(),
        calibration: serde_json::to_value(calibration)?,
        runs,
    };
    let count = file.runs.len();
    let text = serde_json::to_string(&file)?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(ShardWritten {
        shard,
        runs: count,
        of: campaign.units(),
        file: path.display().to_string(),
    })
}

/// The report of `scenario … --shard I/N --out FILE`: what was written.
#[derive(Serialize)]
pub struct ShardWritten {
    shard: Shard,
    runs: usize,
    of: usize,
    file: String,
}

impl Report for ShardWritten {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(
            out,
            "shard {}/{}: {} of the campaign's {} runs written to {}",
            self.shard.index, self.shard.count, self.runs, self.of, self.file
        )
    }
}

/// Arguments of `odocab merge`.
#[derive(Clone, Debug)]
pub struct MergeSettings {
    /// The shard files of one campaign (`scenario … --shard I/N --out FILE`), all N.
    pub files: Vec<PathBuf>,
}

fn read(path: &Path) -> Result<ShardFile> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file: ShardFile = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a shard file of odocab scenario --shard",
            path.display()
        )
    })?;
    if file.format != FORMAT {
        bail!(
            "{}: not a shard file (format {:?})",
            path.display(),
            file.format
        );
    }
    Ok(file)
}

/// Runs `odocab merge`: the report of the campaign whose shards are `args.files`.
pub fn merge(args: &MergeSettings) -> Result<CampaignReport> {
    let files: Vec<(PathBuf, ShardFile)> = args
        .files
        .iter()
        .map(|p| Ok((p.clone(), read(p)?)))
        .collect::<Result<_>>()?;
    let (first_path, first) = &files[0];
    let count = first.shard.count;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    for (path, f) in &files {
        let differs = |what: &str| {
            JobsError::Invalid(format!(
                "{} and {} are not shards of one campaign: their {what} differ",
                first_path.display(),
                path.display()
            ))
        };
        if f.software != first.software {
            return Err(differs("software versions"));
        }
        if f.campaign != first.campaign {
            return Err(differs(
                "campaigns (scenarios, cells, runs, seeds or flags)",
            ));
        }
        if f.calibration != first.calibration {
            return Err(differs("calibrations"));
        }
        if f.shard.count != count {
            return Err(differs("shard counts"));
        }
        if let Some(other) = seen.insert(f.shard.index, path) {
            bail!(
                "{} and {} are both shard {}/{count}",
                other.display(),
                path.display(),
                f.shard.index
            );
        }
    }
    let missing: Vec<String> = (0..count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!("shard {} missing", missing.join(", "));
    }
    let campaign = first.campaign.clone();
    let calibration = first.calibration.clone();
    let cells = campaign.cells.as_ref().map_or(1, Vec::len);
    let mut results: Vec<Vec<Vec<Option<RunResult>>>> =
        vec![vec![vec![None; campaign.runs]; campaign.scenarios.len()]; cells];
    for (path, f) in files {
        for run in f.runs {
            let index = run.result.seed.wrapping_sub(campaign.first_seed) as usize;
            let slot = results
                .get_mut(run.cell)
                .and_then(|c| c.get_mut(run.scenario))
                .and_then(|s| s.get_mut(index))
                .filter(|_| f.shard.takes(campaign.unit(run.cell, run.scenario, index)))
                .ok_or_else(|| {
                    JobsError::Invalid(format!(
                        "{}: a run that is not its shard's (cell {}, scenario {}, seed {})",
                        path.display(),
                        run.cell,
                        run.scenario,
                        run.result.seed
                    ))
                })?;
            if slot.replace(run.result).is_some() {
                bail!("{}: a run twice", path.display());
            }
        }
    }
    let results: Vec<Vec<Vec<RunResult>>> = results
        .into_iter()
        .map(|cell| {
            cell.into_iter()
                .map(|runs| runs.into_iter().collect::<Option<Vec<_>>>())
                .collect::<Option<Vec<_>>>()
        })
        .collect::<Option<Vec<_>>>()
        .context("the shards lack runs of the campaign")?;
    let calibration: CalibrationSummary =
        serde_json::from_value(calibration).context("the shards' calibration")?;
    let report = campaign_report(&campaign, calibration, results)?;
    Ok(report)
}
