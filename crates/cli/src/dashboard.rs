//! `odocab sim` with the dashboard: the simulated vehicle, the onboard runtime on its
//! own real-time thread and the server (with `--foxglove`, the Foxglove bridge too) in
//! one process, until Ctrl-C.

use crate::settings::Dashboard;
use anyhow::{Context, Result};
use odocab_eval::registry::{build_all, setups};
use odocab_jobs::report::Report;
use odocab_jobs::sim::{Prepared, Settings};
use odocab_runtime::{ExecutorSettings, Pace, Runtime, RuntimeSettings, WallClock};
use odocab_server::{Limits, OnboardLoop, Server, ServerSettings, VehicleLink};
use serde::Serialize;
use std::io::{self, Read, Write};
use std::time::Duration;
use tokio::signal::unix::{signal, SignalKind};

/// Runs the dashboard until Ctrl-C (or `--duration`).
pub fn run(args: &Settings, dashboard: Dashboard, prepared: Prepared) -> Result<()> {
    let Prepared {
        vehicle,
        sim,
        calibration,
        catalogue,
        index,
    } = prepared;
    let duration = args.duration.map(Duration::from_secs_f64);
    let token = match dashboard.token {
        Some(t) => t,
        None => random_token()?,
    };
    let settings = ServerSettings {
        token: token.clone(),
        ..dashboard.server
    };
    let runtime_settings = RuntimeSettings {
        law: args.vehicle.wheel_law,
        // A scenario launched from the page, or an e-stop reset, returns to manual driving.
        home: catalogue.index("manual"),
        grip: args.grip,
        ..RuntimeSettings::default()
    };
    let setups = setups(&calibration, &sim)?;
    let est = build_all(&setups)?;
    let (mut runtime, station, reader) = Runtime::simulated(
        sim,
        Pace::Wall,
        runtime_settings,
        catalogue.clone(),
        index,
        est,
    )?;
    let recording = odocab_jobs::sim::attach_recording(
        args,
        &vehicle,
        &setups,
        &mut runtime,
        crate::record_tap,
    )?;
    let link = VehicleLink {
        station,
        telemetry: reader,
        catalogue,
        limits: Limits::of(&vehicle),
        command_timeout: runtime_settings.command_timeout,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("odocab-server")
        .enable_all()
        .build()
        .context("cannot start the server's runtime")?;
    let server = rt.block_on(Server::bind(settings.clone(), link))?;
    if !settings.is_loopback() {
        eprintln!(
            "warning: listening on {}: anyone who can reach it sees the vehicle and may \
             e-stop it; driving needs the token",
            server.local_addr()
        );
    }
    let foxglove = match dashboard.foxglove {
        Some(bridge) => {
            let addr = rt.block_on(server.start_foxglove(bridge, &vehicle))?;
            if !addr.ip().is_loopback() {
                eprintln!(
                    "warning: Foxglove bridge on {addr}: anyone who can reach it may drive \
                     the vehicle (its teleop needs no token)"
                );
            }
            Some(addr)
        }
        None => None,
    };
    // The simulator stops with the process: a stall of it is reported, not fatal.
    let executor = ExecutorSettings::for_backend(runtime.backend());
    let onboard = OnboardLoop::spawn(runtime, WallClock::new()?, executor, Some(50))?;
    for w in &onboard.warnings {
        eprintln!("warning: {w}");
    }
    // Ctrl-C and SIGTERM are ours from here on, before anyone has the URL to wait on.
    let (mut interrupt, mut terminate) = rt
        .block_on(async {
            Ok::<_, std::io::Error>((
                signal(SignalKind::interrupt())?,
                signal(SignalKind::terminate())?,
            ))
        })
        .context("cannot catch Ctrl-C")?;
    crate::output::emit(
        &Started {
            foxglove: foxglove.map(|a| format!("ws://{a}")),
            dashboard: format!("http://{}/", server.local_addr()),
            driver_token: token,
        },
        false,
    )?;
    let served = rt.block_on(server.serve(async move {
        let run_out = async {
            match duration {
                Some(d) => tokio::time::sleep(d).await,
                None => std::future::pending().await,
            }
        };
        tokio::select! {
            _ = run_out => {}
            _ = interrupt.recv() => {}
            _ = terminate.recv() => {}
        }
    }));
    // Stop the loop (it brakes) whatever became of the server.
    let report = onboard.stop()?;
    // The loop's thread dropped the tap: the writer drains and closes the file.
    let recorded = recording.map(|h| h.finish()).transpose();
    served?;
    eprintln!(
        "stopped: {} cycles, {} deadline misses ({} of them stalls of the process, {} slots), \
         jitter p99 {:.1} µs; vehicle {}",
        report.cycles.cycles,
        report.cycles.deadline_misses,
        report.cycles.stalls,
        report.cycles.stalled_slots,
        report.cycles.jitter_us.p99_us,
        if report.braked {
            "braked"
        } else {
            "NOT braked (the backend refused the brake)"
        }
    );
    if let Some(r) = recorded? {
        eprintln!("{}", odocab_jobs::record::RecordingDoc::new(&r).line());
    }
    Ok(())
}

/// 128 bits from the OS, in hex.
fn random_token() -> Result<String> {
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .context("cannot read /dev/urandom for the driver token (pass --token)")?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Where the dashboard is and the driver's token, printed once it listens.
#[derive(Serialize)]
struct Started {
    foxglove: Option<String>,
    dashboard: String,
    driver_token: String,
}

impl Report for Started {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        if let Some(url) = &self.foxglove {
            writeln!(out, "foxglove: {url}")?;
        }
        writeln!(out, "dashboard: {}", self.dashboard)?;
        writeln!(out, "driver token: {}", self.driver_token)
    }
}
