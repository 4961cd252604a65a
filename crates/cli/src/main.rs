//! `odocab`: the command-line front end. Argument parsing and wiring only; the work is
//! done by the library crates.

mod dashboard;
mod kinematics;
mod procedure;
mod scenario;
mod sim;
mod vehicle_arg;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Localization and driving software for car-like vehicles (four-wheel steering first).
#[derive(Parser)]
#[command(name = "odocab", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Wheel speeds, steering angles, yaw rate and turning radii for one drive command.
    Kinematics(kinematics::Args),
    /// Test runs on the simulator: every estimator's end errors over seeded runs.
    Scenario(scenario::Args),
    /// The simulated vehicle under its onboard runtime (procedures, watchdog,
    /// estimators) in real time, with the dashboard until Ctrl-C: open the URL it
    /// prints. Example: odocab sim   (or: odocab sim --headless --procedure circles50)
    Sim(sim::Args),
    /// Check the procedures' automata exhaustively, or draw one.
    /// Example: odocab procedure check
    Procedure(procedure::Args),
}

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
    let result = match cli.command {
        Command::Kinematics(args) => kinematics::run(&args),
        Command::Scenario(args) => scenario::run(&args),
        Command::Sim(args) => sim::run(&args),
        Command::Procedure(args) => match procedure::run(&args) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(1),
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the chain of causes joined, never a backtrace.
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
