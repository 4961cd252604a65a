//! The soak in short (`examples/load`, `scripts/soak.sh` for the hour): the server over
//! the simulated Cycab, recording, with a few viewers and a driver that drives,
//! e-stops and resets, releases and takes control again, for half a minute. Counts and
//! growth are asserted: file descriptors not growing, no thread started after the
//! warm-up, the driver's every reset and take acknowledged, no recording entry lost,
//! the recording replayed bit for bit. The rates and latencies are printed, and only a
//! rate at half the configured one fails (a loaded machine may slow it, not stop it).
//! RSS is printed, not asserted: in 20 s the allocator's one step for the recorder's
//! encoder (about 15 MiB, at a moment glibc chooses) cannot be told from growth.

mod common;
// The soak itself, as the example runs it (which uses what this test leaves out).
#[allow(dead_code)]
#[path = "../examples/load/soak.rs"]
mod soak;

use soak::{Plan, Target};

#[test]
fn a_short_soak_loses_nothing_and_grows_nothing() {
    let server_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("server runtime");
    let client_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("client runtime");
    let dir = std::env::temp_dir().join(format!("odocab-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let file = dir.join("soak.mcap");
    let plan = Plan {
        viewers: 8,
        seconds: 20.0,
        warmup_s: 5.0,
        telemetry_hz: 20.0,
        sample_every_s: 1.0,
        cycle_s: 7.0,
    };
    let (server, onboard, recorder) = soak::start_local(
        &server_rt,
        common::TOKEN,
        plan.telemetry_hz,
        common::PacedClock::new(),
        Some(&file),
    )
    .expect("server and runtime");
    let target = Target {
        addr: server.local_addr(),
        token: common::TOKEN.to_string(),
        pid: std::process::id(),
    };
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let serving = server_rt.spawn(server.serve(async {
        let _ = stopped.await;
    }));
    let measured = soak::run_clients(&client_rt, &target, &plan, false).expect("clients ran");
    let _ = stop.send(());
    server_rt
        .block_on(serving)
        .expect("server task")
        .expect("served");
    assert!(onboard.stop().expect("loop ends").braked);
    let summary = recorder.expect("recording").finish().expect("recorded");
    let recording = soak::check_recording(&file).expect("recording checked");
    std::fs::remove_dir_all(&dir).ok();
    let checks = soak::checks(&plan, &measured, Some(&recording), Some(summary.dropped));
    for line in soak::verdict_lines(&checks) {
        println!("{line}");
    }
    for c in &checks {
        let timing = c.name.contains("rate") || c.name.contains("p99");
        let rss = c.name.starts_with("RSS");
        assert!(
            timing || rss || c.pass != Some(false),
            "{}: {}",
            c.name,
            c.detail
        );
    }
    let d = &measured.driver;
    assert!(d.estops >= 2 && d.releases >= 2, "{d:?}");
    assert_eq!(measured.viewer_hz.len(), plan.viewers);
    let slowest = measured.viewer_hz[0];
    assert!(
        slowest >= 0.5 * plan.telemetry_hz,
        "a viewer at {slowest} Hz"
    );
    assert!(
        recording.frames > 0 && recording.replay_compared > 0,
        "{recording:?}"
    );
    // Every tick is in the file, and the tick count is the runtime's own.
    let ticks = measured.cycles as u64;
    assert!(
        recording.frames >= ticks,
        "{} frames, {ticks} ticks",
        recording.frames
    );
}
