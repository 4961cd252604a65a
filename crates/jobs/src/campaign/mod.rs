//! `odocab scenario`: test runs on the simulator, every estimator against the truth,
//! one campaign (scenarios × seeds, on every cell of a mismatch grid) or a shard of it.
//!
//! - [`plan`]: what a campaign is, its runs numbered, a shard's share of them.
//! - [`docs`]: the report's documents (what the estimators were told, errors over runs).
//! - [`mismatch`]: a grid's cells and its report.
//! - [`report`]: the campaign's report from its runs.
//! - [`shard`]: a shard's file written, the shards merged into the one report.
//! - [`record`]: each run recorded for `odocab replay`.

pub mod docs;
pub mod mismatch;
pub mod plan;
pub mod record;
pub mod report;
pub mod shard;

use crate::campaign::docs::CalibrationSummary;
use crate::campaign::plan::{Campaign, Shard};
use crate::campaign::report::{campaign_report, CampaignReport};
use crate::error::{bail, Context, Result};
use crate::progress::Progress;
use crate::report::Report;
use crate::vehicle::SimulatedVehicle;
use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::runner::Experiment;
use odocab_eval::runner::RunResult;
use odocab_filter::Calibration;
use odocab_model::Vehicle;
use odocab_sim::{scenario, Scenario, SimSettings, SCENARIOS};
use serde::Serialize;
use std::io::{self, Write};

/// Arguments of `odocab scenario`.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The scenario (straight50, circles50, umbmark-cw, umbmark-ccw, figure8, slalom,
    /// mixed), or `all`.
    pub name: String,
    /// Number of runs, each with its own seed.
    pub runs: usize,
    /// Seed of the first run; run i uses seed + i.
    pub seed: u64,
    /// The simulated vehicle and what the estimators are told of it.
    pub vehicle: SimulatedVehicle,
    /// Record every run to DIR/SCENARIO-SEED.mcap (for `odocab replay` and Foxglove).
    pub record: Option<std::path::PathBuf>,
    /// Run on every simulated vehicle of a mismatch grid: `default`
    /// (config/mismatch.toml) or a grid file (docs/estimation.md, "Under mismatch").
    /// The lab calibrates the configured vehicle; the runs drive each cell's.
    pub mismatch: Option<String>,
    /// Run only shard I of N of the campaign (the runs whose number, cell by cell,
    /// scenario by scenario, seed by seed, is I mod N; I from 0) and write their raw
    /// results to the file, for `odocab merge` (docs/campaigns.md).
    pub shard: Option<(Shard, std::path::PathBuf)>,
    /// The command line that asked for the job, kept as a recording's source.
    pub command_line: String,
}

/// What a campaign gives: its report, or a shard's file written.
#[derive(Serialize)]
#[serde(untagged)]
pub enum Outcome {
    /// The whole campaign's report.
    Report(CampaignReport),
    /// A shard's runs written to its file.
    Shard(shard::ShardWritten),
}

impl Report for Outcome {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        match self {
            Outcome::Report(r) => r.write_table(out),
            Outcome::Shard(s) => s.write_table(out),
        }
    }
}

/// Runs the campaign (or its shard).
pub fn run(args: &Settings, progress: &dyn Progress) -> Result<Outcome> {
    if args.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let vehicle = args.vehicle.vehicle()?;
    let settings = args.vehicle.settings()?;
    let scenarios: Vec<Scenario> = if args.name == "all" {
        SCENARIOS.to_vec()
    } else {
        vec![scenario(&args.name)?]
    };
    if let Some(dir) = &args.record {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("--record: cannot create {}", dir.display()))?;
    }
    let drive = CalibrationDrive::default();
    progress.spin("calibrating");
    let (calibration, lab) = args.vehicle.calibrate(&drive, &vehicle, &settings)?;
    progress.done();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let calibration_doc = CalibrationSummary::new(&args.vehicle.calibration, &drive, lab.as_ref());
    let grid = args
        .mismatch
        .as_deref()
        .map(crate::campaign::mismatch::load_grid)
        .transpose()?;
    // What each cell simulates; one cell, the configured vehicle, without a grid.
    let cells: Vec<(Option<(usize, &odocab_eval::mismatch::Cell)>, SimSettings)> = match &grid {
        None => vec![(None, settings.clone())],
        Some(grid) => {
            let mut base =
                crate::campaign::mismatch::base_table(args.vehicle.sim_config.as_deref())?;
            if args.vehicle.surveyed_start {
                // Under the cells, so that a cell of its own start still draws one.
                let start: toml::Table =
                    toml::from_str("heading_sigma_deg = 0.0\nposition_sigma_m = 0.0\n")?;
                base.insert("start".into(), toml::Value::Table(start));
            }
            // The lab calibrated the base vehicle; the test runs drive the cell's.
            grid.cells
                .iter()
                .enumerate()
                .map(|(i, c)| Ok((Some((i, c)), c.settings(&base)?)))
                .collect::<Result<_>>()?
        }
    };
    let campaign = Campaign {
        scenarios: scenarios.iter().map(|s| s.name.to_string()).collect(),
        cells: grid
            .as_ref()
            .map(|g| g.cells.iter().map(|c| c.name.clone()).collect()),
        runs: args.runs,
        first_seed: args.seed,
        vehicle: vehicle.name().to_string(),
        wheel_law: args.vehicle.wheel_law.name().to_string(),
        given: given(args)?,
    };
    let taken = |unit: usize| args.shard.as_ref().is_none_or(|(s, _)| s.takes(unit));
    progress.steps(
        (0..campaign.units()).filter(|&u| taken(u)).count() as u64,
        "runs",
    );
    let mut results = Vec::with_capacity(cells.len());
    for (ci, (cell, settings)) in cells.iter().enumerate() {
        let mut per_scenario = Vec::with_capacity(scenarios.len());
        for (si, s) in scenarios.iter().enumerate() {
            let seeds: Vec<u64> = (0..args.runs)
                .filter(|&r| taken(campaign.unit(ci, si, r)))
                .map(|r| args.seed.wrapping_add(r as u64))
                .collect();
            progress.label(match cell {
                Some((_, c)) => format!("{}: {}", c.name, s.name),
                None => s.name.to_string(),
            });
            let on = On {
                vehicle: &vehicle,
                settings,
                calibration: &calibration,
                cell: *cell,
            };
            per_scenario.push(run_scenario(args, &on, *s, &seeds, threads, progress)?);
        }
        results.push(per_scenario);
    }
    progress.done();
    if let Some((shard, out)) = &args.shard {
        let runs = results
            .into_iter()
            .enumerate()
            .flat_map(|(cell, per_scenario)| {
                per_scenario
                    .into_iter()
                    .enumerate()
                    .flat_map(move |(scenario, runs)| {
                        runs.into_iter().map(move |result| shard::ShardRun {
                            cell,
                            scenario,
                            result,
                        })
                    })
            })
            .collect();
        let written = shard::write(out, *shard, &campaign, &calibration_doc, runs)?;
        return Ok(Outcome::Shard(written));
    }
    let report = campaign_report(&campaign, calibration_doc, results)?;
    Ok(Outcome::Report(report))
}

/// The flags that decide a campaign, as given: the files' text rather than their paths.
fn given(args: &Settings) -> Result<std::collections::BTreeMap<String, String>> {
    let mut given = std::collections::BTreeMap::new();
    crate::vehicle::describe(&args.vehicle, &mut given)?;
    given.insert("scenario".into(), args.name.clone());
    if let Some(grid) = &args.mismatch {
        let text = match grid.as_str() {
            "default" => odocab_eval::mismatch::DEFAULT_GRID.to_string(),
            path => std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?,
        };
        given.insert("mismatch".into(), text);
    }
    Ok(given)
}

/// What the runs drive and what the estimators are told.
struct On<'a> {
    vehicle: &'a Vehicle,
    /// The simulated vehicle (a mismatch cell's, with `cell`).
    settings: &'a SimSettings,
    calibration: &'a Calibration,
    /// The mismatch cell and its index in the grid.
    cell: Option<(usize, &'a odocab_eval::mismatch::Cell)>,
}

/// The runs of `seeds` of one scenario on the vehicle `on.settings` simulates, the
/// estimators told `on.calibration`; each recorded under `--record`.
fn run_scenario(
    args: &Settings,
    on: &On<'_>,
    s: Scenario,
    seeds: &[u64],
    threads: usize,
    progress: &dyn Progress,
) -> Result<Vec<RunResult>> {
    let On {
        vehicle,
        settings,
        calibration,
        cell,
    } = *on;
    let experiment = Experiment {
        vehicle,
        calibration,
        settings,
        law: args.vehicle.wheel_law,
        scenario: s,
    };
    let campaign = args
        .record
        .as_deref()
        .map(|dir| crate::campaign::record::Campaign {
            dir,
            scenario: s.name,
            command_line: &args.command_line,
            vehicle,
            settings,
            calibration,
            flags: &args.vehicle,
            cell,
        });
    let observers = |seed| match &campaign {
        Some(c) => c.observer(seed),
        None => Ok(None),
    };
    Ok(experiment.runs_of(seeds, threads, &|| progress.step(), &observers)?)
}
