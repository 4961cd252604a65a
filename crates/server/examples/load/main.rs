//! The dashboard under load, and its soak: N viewers and one driver (20 Hz; each cycle
//! it e-stops and resets, releases and takes control again) for a while, on loopback.
//! It samples the serving process's RSS, threads and file descriptors (/proc), and
//! prints the telemetry rate each viewer received, the command-to-actuator latency
//! (p50, p99, max: the server's histogram, and the client's from the command's echo in
//! telemetry), the deadline misses, and with a recording, what it holds and whether it
//! replays bit for bit. Each target is a PASS or a FAIL; a FAIL exits with status 1.
//!
//! ```sh
//! cargo run --release -p odocab-server --example load -- --viewers 100 --seconds 60
//! # the soak of a running `odocab sim --record FILE` (scripts/soak.sh does it all):
//! cargo run --release -p odocab-server --example load -- --url 127.0.0.1:8080 \
//!     --token T --pid PID --recording FILE --seconds 3600
//! ```
//!
//! Without `--url` it starts the simulated Cycab, its runtime (wall clock, real-time
//! priority where granted) and the server in this process (recording with `--record`).
//! The clients run on their own tokio runtime, the server on another.

mod soak;

use clap::Parser;
use odocab_runtime::WallClock;
use soak::{Plan, Result, Target};
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// 100 viewers and a driver against the dashboard's server.
#[derive(Parser)]
struct Args {
    /// Viewer clients.
    #[arg(long, default_value_t = 100)]
    viewers: usize,
    /// Measured duration, s (after the warm-up).
    #[arg(long, default_value_t = 60.0)]
    seconds: f64,
    /// Warm-up, s: RSS is compared with its end.
    #[arg(long, default_value_t = 10.0)]
    warmup: f64,
    /// Between two samples of the process, s.
    #[arg(long, default_value_t = 10.0)]
    sample_every: f64,
    /// The driver's cycle, s (at least 6): e-stop at a third, release at two thirds.
    #[arg(long, default_value_t = 30.0)]
    cycle: f64,
    /// The server's telemetry rate (the rate a running server was given, with --url).
    #[arg(long, default_value_t = 50.0)]
    telemetry_hz: f64,
    /// A running server's address (host:port) instead of one in this process.
    #[arg(long)]
    url: Option<SocketAddr>,
    /// The driver token of the server at --url.
    #[arg(long)]
    token: Option<String>,
    /// The process serving --url, for /proc.
    #[arg(long)]
    pid: Option<u32>,
    /// The recording of the process at --pid: at the end the process is sent SIGTERM,
    /// waited for, and its recording checked.
    #[arg(long, value_name = "FILE.mcap")]
    recording: Option<PathBuf>,
    /// In-process server only: record to FILE.mcap, and check it at the end.
    #[arg(long, value_name = "FILE.mcap")]
    record: Option<PathBuf>,
    /// A line on stderr per sample.
    #[arg(long)]
    progress: bool,
    /// Print one JSON document.
    #[arg(long)]
    json: bool,
}

const TOKEN_LEN: usize = 16;

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(args: Args) -> Result<bool> {
    if !(args.cycle >= 6.0 && args.sample_every > 0.0 && args.seconds > 0.0) {
        return Err("--cycle must be at least 6 s, --sample-every and --seconds above 0".into());
    }
    let server_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("server")
        .enable_all()
        .build()?;
    let client_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("clients")
        .enable_all()
        .build()?;
    let plan = Plan {
        viewers: args.viewers,
        seconds: args.seconds,
        warmup_s: args.warmup,
        telemetry_hz: args.telemetry_hz,
        sample_every_s: args.sample_every,
        cycle_s: args.cycle,
    };
    let (measured, recording, recorder_dropped) = match args.url {
        Some(addr) => {
            let target = Target {
                addr,
                token: args
                    .token
                    .clone()
                    .ok_or("--url needs the server's --token")?,
                pid: args.pid.ok_or("--url needs the server's --pid")?,
            };
            let measured = soak::run_clients(&client_rt, &target, &plan, args.progress)?;
            let recording = match &args.recording {
                Some(path) => {
                    soak::stop_process(target.pid, Duration::from_secs(120))?;
                    Some(soak::check_recording(path)?)
                }
                None => None,
            };
            (measured, recording, None)
        }
        None => {
            let token: String = (0..TOKEN_LEN)
                .map(|i| char::from(b'a' + (i as u8 % 26)))
                .collect();
            let (server, onboard, recorder) = soak::start_local(
                &server_rt,
                &token,
                args.telemetry_hz,
                WallClock::new()?,
                args.record.as_deref(),
            )?;
            let target = Target {
                addr: server.local_addr(),
                token,
                pid: std::process::id(),
            };
            let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
            let serving = server_rt.spawn(server.serve(async {
                let _ = stopped.await;
            }));
            let measured = soak::run_clients(&client_rt, &target, &plan, args.progress)?;
            let _ = stop.send(());
            server_rt.block_on(serving)??;
            let report = onboard.stop()?;
            if !report.braked {
                return Err("the vehicle was not braked at the end".into());
            }
            match (recorder, &args.record) {
                (Some(h), Some(path)) => {
                    let summary = h.finish()?;
                    let check = soak::check_recording(path)?;
                    (measured, Some(check), Some(summary.dropped))
                }
                _ => (measured, None, None),
            }
        }
    };
    let checks = soak::checks(&plan, &measured, recording.as_ref(), recorder_dropped);
    let pass = checks.iter().all(|c| c.pass != Some(false));
    let mut out = std::io::stdout().lock();
    if args.json {
        let doc = serde_json::json!({
            "plan": plan, "measured": measured, "recording": recording, "checks": checks,
            "pass": pass,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        writeln!(
            out,
            "soak: {} viewers + 1 driver for {:.1} s after {:.0} s of warm-up, telemetry at {} Hz",
            plan.viewers, measured.seconds, plan.warmup_s, plan.telemetry_hz
        )?;
        for line in soak::verdict_lines(&checks) {
            writeln!(out, "{line}")?;
        }
        writeln!(out, "{}", if pass { "soak: PASS" } else { "soak: FAIL" })?;
    }
    Ok(pass)
}
