//! `odocab`: the command-line front end. It only wires: clap parses the flags
//! ([`args`]), [`settings`] checks them into the jobs' settings in one place, a job of
//! `odocab_jobs` (or, for the dashboard, the server) does the work, and [`output`]
//! writes its report on stdout, or its error's chain once on stderr.

mod args;
mod dashboard;
mod output;
mod progress;
mod settings;

use args::{Cli, Command};
use clap::Parser;
use odocab_jobs::{allan, bench_data, calibrate, campaign, kinematics, procedure, replay, sim};
use output::{emit, emit_text};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: print them as clap would, and succeed.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // A usage error: clap's message without its usage block, on one line.
            let text = e.render().to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty() && !l.starts_with("Usage:"))
                .map(str::trim)
                .collect();
            eprintln!("{}", message.join(" "));
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(true) => ExitCode::SUCCESS,
        // A property of a procedure fails.
        Ok(false) => ExitCode::from(1),
        // The reader of our output went away (`| head`): nothing to report.
        Err(e) if output::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // One line, each cause once, never a backtrace.
            eprintln!("error: {}", odocab_jobs::error::chain(e.as_ref()));
            ExitCode::from(2)
        }
    }
}

/// The server's recording tap, for the jobs that record a runtime.
fn record_tap(
    sender: odocab_log::recording::RecordSender,
    every: u64,
) -> Option<Box<dyn odocab_runtime::Tap<odocab_runtime::SimBackend>>> {
    odocab_server::record_tap::RecordTap::with_estimates_every(sender, every)
        .map(|tap| Box::new(tap) as Box<_>)
}

/// Runs `command`; `Ok(false)` when a checked property fails.
fn run(command: Command) -> anyhow::Result<bool> {
    let progress = progress::Terminal::default();
    match command {
        Command::Kinematics(a) => emit(&kinematics::run(&settings::kinematics(&a))?, a.json)?,
        Command::Scenario(a) => {
            let s = settings::scenario(&a)?;
            emit(&campaign::run(&s, &progress)?, a.json)?
        }
        Command::Merge(a) => emit(&campaign::shard::merge(&settings::merge(&a))?, a.json)?,
        Command::Replay(a) => emit(&replay::run(&settings::replay(&a))?, a.json)?,
        Command::Sim(a) => {
            if a.list_procedures {
                return emit_text(&sim::procedures()?).map(|()| true);
            }
            let s = settings::sim(&a)?;
            let prepared = sim::prepare(&s.run)?;
            match s.dashboard {
                Some(d) => dashboard::run(&s.run, d, prepared)?,
                None => {
                    let report = sim::headless(&s.run, prepared, record_tap)?;
                    for w in &report.warnings {
                        eprintln!("warning: {w}");
                    }
                    emit(&report, a.json)?
                }
            }
        }
        Command::BenchData(a) => match &a.what {
            args::bench_data::What::Gyro(g) => {
                let truth =
                    bench_data::gyro::gyro(&settings::bench_gyro(g), &mut std::io::stdout())?;
                truth.into_iter().for_each(|t| eprintln!("{t}"));
            }
            args::bench_data::What::Static(s) => {
                let truth = bench_data::gyro::static_recording(
                    &settings::bench_static(s),
                    &mut std::io::stdout(),
                )?;
                truth.into_iter().for_each(|t| eprintln!("{t}"));
            }
            args::bench_data::What::Run(r) => {
                eprintln!(
                    "{}",
                    bench_data::run::run(&settings::bench_run(r), &progress)?
                );
            }
        },
        Command::Calibrate(a) => match &a.what {
            args::calibrate::What::Gyro(g) => {
                emit(&calibrate::gyro::run(&settings::calibrate_gyro(g))?, g.json)?
            }
            args::calibrate::What::Odometry(o) => {
                let s = settings::calibrate_odometry(o);
                emit(&calibrate::odometry::run(&s, &progress)?, o.json)?
            }
        },
        Command::Allan(a) => emit(&allan::run(&settings::allan(&a))?, a.json)?,
        Command::Procedure(a) => match &a.action {
            args::procedure::Action::Check { name, json } => {
                let report = procedure::check(name.as_deref())?;
                emit(&report, *json)?;
                return Ok(report.holds());
            }
            args::procedure::Action::Show { name, svg } => {
                let text = procedure::show(name)?;
                emit_text(&text)?;
                if let Some(path) = svg {
                    procedure::write_svg(&text, path)?;
                }
            }
        },
    }
    Ok(true)
}
