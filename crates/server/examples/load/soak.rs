//! The soak: viewers and a driver that drives, e-stops and resets, releases and takes
//! control again, against a server for a while; the serving process's RSS, threads and
//! file descriptors sampled from /proc; its recording checked entry by entry and
//! replayed at the end; each target a PASS or a FAIL. Shared by the `load` example
//! (`scripts/soak.sh`) and the short soak in `tests/soak.rs`.

use futures_util::{SinkExt, StreamExt};
use hdrhistogram::Histogram;
use serde::Serialize;
use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::Message;

#[path = "growth.rs"]
pub mod growth;

/// Anything, printed once.
pub type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// The targets (issue 25; memory and threads in [`growth`]): every viewer at 95 % of
/// the configured rate, command-to-actuator p99 under 10 ms.
pub const RATE_FRACTION: f64 = 0.95;
/// See [`RATE_FRACTION`].
pub const LATENCY_P99_LIMIT_MS: f64 = 10.0;

/// What to run.
#[derive(Clone, Debug, Serialize)]
pub struct Plan {
    /// Viewer clients (the driver comes on top).
    pub viewers: usize,
    /// Measured duration after the warm-up, s.
    pub seconds: f64,
    /// Warm-up, s: connections made, buffers grown; RSS is compared with its end.
    pub warmup_s: f64,
    /// The server's telemetry rate, Hz.
    pub telemetry_hz: f64,
    /// Between two samples of the process, s.
    pub sample_every_s: f64,
    /// The driver's cycle, s: drives, e-stops at a third (resets a second later),
    /// releases control at two thirds (takes it again a second later).
    pub cycle_s: f64,
}

/// Where the clients go.
#[derive(Clone, Debug)]
pub struct Target {
    /// The dashboard's address.
    pub addr: SocketAddr,
    /// Its driver token.
    pub token: String,
    /// The serving process, for /proc.
    pub pid: u32,
}

/// One look at the serving process.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    /// Since the clients connected, s.
    pub t_s: f64,
    /// Resident set, KiB.
    pub rss_kib: u64,
    /// Open file descriptors.
    pub fds: u64,
    /// Threads.
    pub threads: u64,
    /// Of them, started after the warm-up's end.
    pub new_threads: u64,
    /// The loop's deadline misses so far.
    pub deadline_misses: f64,
    /// The slowest viewer's telemetry rate since the previous sample, Hz.
    pub slowest_viewer_hz: f64,
}

/// What the driver did and saw.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct DriverCounts {
    /// `drive` messages sent.
    pub drives: u64,
    /// E-stops sent.
    pub estops: u64,
    /// Resets sent.
    pub resets: u64,
    /// `estop_reset` events received.
    pub resets_seen: u64,
    /// `release_control` sent.
    pub releases: u64,
    /// `take_control` sent.
    pub takes: u64,
    /// `control` replies making it the driver.
    pub became_driver: u64,
    /// `error` messages received.
    pub errors: u64,
    /// Commands whose `seq` came back as `applied_seq` in telemetry.
    pub echoed: u64,
}

/// Quantiles of a latency, ms.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Quantiles {
    /// Values.
    pub count: u64,
    /// Median.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Largest.
    pub max_ms: f64,
}

impl Quantiles {
    fn of(h: &Histogram<u64>) -> Quantiles {
        let ms = |us: u64| us as f64 * 1e-3;
        Quantiles {
            count: h.len(),
            p50_ms: ms(h.value_at_quantile(0.5)),
            p99_ms: ms(h.value_at_quantile(0.99)),
            max_ms: ms(h.max()),
        }
    }
}

/// What the clients measured.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// Measured duration, s.
    pub seconds: f64,
    /// Every viewer's telemetry rate over the measured duration, Hz, sorted.
    pub viewer_hz: Vec<f64>,
    /// The process, every `sample_every_s` from the connection on.
    pub samples: Vec<Sample>,
    /// The driver's counts.
    pub driver: DriverCounts,
    /// Server side, from `/metrics`: a `drive`'s receipt to its first write to the
    /// actuators.
    pub command_to_actuator: Quantiles,
    /// Client side: a `drive` sent to its `seq` back in telemetry (the actuation plus
    /// up to one telemetry period and the socket both ways).
    pub command_to_echo: Quantiles,
    /// `/metrics` at the end: deadline misses, cycles, accepted commands.
    pub deadline_misses: f64,
    /// Ticks run.
    pub cycles: f64,
    /// `drive` messages the server handed to the runtime.
    pub commands_accepted: f64,
    /// Telemetry messages written, and snapshots slow clients skipped.
    pub telemetry_sent: f64,
    /// See `telemetry_sent`.
    pub telemetry_dropped: f64,
    /// Events slow clients' queues dropped.
    pub events_dropped: f64,
    /// Clients that ended with an error, and the first error.
    pub client_failures: Vec<String>,
    /// The process's threads by name at the warm-up's end, and at the last sample.
    pub threads_at_warmup: String,
    /// See `threads_at_warmup`.
    pub threads_at_end: String,
}

/// What the recording holds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RecordingCheck {
    /// Frames (one a tick).
    pub frames: u64,
    /// Commands (one a tick).
    pub commands: u64,
    /// Estimates.
    pub estimates: u64,
    /// Ticks run by the last statistics record.
    pub cycles_at_last_stats: u64,
    /// Frames up to that record's time.
    pub frames_to_last_stats: u64,
    /// Entries the recorder's queue dropped, by the last statistics record.
    pub dropped: u64,
    /// `e-stop reset` log lines.
    pub resets_logged: u64,
    /// Estimates a replay compared with the recorded ones, and of them bit-identical.
    pub replay_compared: u64,
    /// See `replay_compared`.
    pub replay_identical: u64,
}

/// One target's verdict.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What.
    pub name: &'static str,
    /// Whether it holds (`None`: reported only).
    pub pass: Option<bool>,
    /// The figures.
    pub detail: String,
}

/// Reads `/proc/PID/status` and `/proc/PID/fd`.
pub fn look(pid: u32) -> Result<(u64, u64, u64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let field = |name: &str| -> Result<u64> {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("no {name} in /proc/{pid}/status").into())
    };
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd"))?.count() as u64;
    Ok((field("VmRSS:")?, fds, field("Threads:")?))
}

/// `GET path` over a plain TCP connection: the body.
pub fn http_get(addr: SocketAddr, path: &str) -> Result<String> {
    let mut s = std::net::TcpStream::connect(addr)?;
    s.set_read_timeout(Some(Duration::from_secs(10)))?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )?;
    let mut raw = String::new();
    s.read_to_string(&mut raw)?;
    Ok(raw
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default())
}

/// An un-labelled (or exactly labelled) sample of a Prometheus text; NaN without it.
pub fn metric(text: &str, name: &str) -> f64 {
    text.lines()
        .find_map(|l| l.strip_prefix(name).and_then(|r| r.strip_prefix(' ')))
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

/// Runs the viewers and the driver on `rt` against `target` as `plan` says, sampling
/// the process meanwhile (a line each on stderr with `progress`).
pub fn run_clients(
    rt: &tokio::runtime::Runtime,
    target: &Target,
    plan: &Plan,
    progress: bool,
) -> Result<Measured> {
    let counters: Vec<Arc<AtomicU64>> = (0..plan.viewers)
        .map(|_| Arc::new(AtomicU64::new(0)))
        .collect();
    let running = Arc::new(AtomicBool::new(true));
    let mut viewers = Vec::new();
    for c in &counters {
        let (c, running) = (c.clone(), running.clone());
        viewers.push(rt.spawn(viewer(target.addr, c, running)));
    }
    let echo = Arc::new(Mutex::new(Histogram::<u64>::new_with_bounds(
        1, 60_000_000, 3,
    )?));
    let driver = rt.spawn(drive(
        target.clone(),
        plan.cycle_s,
        echo.clone(),
        running.clone(),
    ));
    let start = Instant::now();
    let mut samples = Vec::new();
    let mut last: Vec<u64> = vec![0; plan.viewers];
    let mut last_t = 0.0;
    let mut at_warmup: Option<(Instant, Vec<u64>)> = None;
    let mut threads_at_warmup = String::new();
    let mut warmup_tids = std::collections::BTreeSet::new();
    let end = plan.warmup_s + plan.seconds;
    let mut next = 0.0;
    loop {
        let t = start.elapsed().as_secs_f64();
        if at_warmup.is_none() && t >= plan.warmup_s {
            at_warmup = Some((Instant::now(), counts(&counters)));
            threads_at_warmup = growth::thread_names(target.pid)?;
            warmup_tids = growth::thread_ids(target.pid)?;
        }
        if t >= next {
            let now = counts(&counters);
            let dt = (t - last_t).max(1e-9);
            let slowest = now
                .iter()
                .zip(&last)
                .map(|(n, l)| (n - l) as f64 / dt)
                .fold(f64::INFINITY, f64::min);
            let (rss_kib, fds, threads) = look(target.pid)?;
            let new_threads = match at_warmup {
                Some(_) => growth::thread_ids(target.pid)?
                    .difference(&warmup_tids)
                    .count() as u64,
                None => 0,
            };
            let m = http_get(target.addr, "/metrics")?;
            let s = Sample {
                t_s: t,
                rss_kib,
                fds,
                threads,
                new_threads,
                deadline_misses: metric(&m, "odocab_runtime_deadline_misses_total"),
                slowest_viewer_hz: if samples.is_empty() { 0.0 } else { slowest },
            };
            if progress {
                eprintln!(
                    "t {:7.1} s  rss {:7} KiB  fds {:4}  threads {:3}  deadline misses {}  \
                     slowest viewer {:.1} Hz",
                    s.t_s, s.rss_kib, s.fds, s.threads, s.deadline_misses, s.slowest_viewer_hz
                );
            }
            samples.push(s);
            (last, last_t) = (now, t);
            next += plan.sample_every_s;
        }
        if t >= end {
            break;
        }
        let until = next.min(end).min(if at_warmup.is_none() {
            plan.warmup_s
        } else {
            end
        });
        std::thread::sleep(Duration::from_secs_f64((until - t).clamp(0.001, 1.0)));
    }
    let (t0, start_counts) = at_warmup.ok_or("no warm-up")?;
    let seconds = t0.elapsed().as_secs_f64();
    let threads_at_end = growth::thread_names(target.pid)?;
    let mut viewer_hz: Vec<f64> = counts(&counters)
        .iter()
        .zip(&start_counts)
        .map(|(n, s)| (n - s) as f64 / seconds)
        .collect();
    viewer_hz.sort_by(f64::total_cmp);
    running.store(false, Ordering::Relaxed);
    let mut client_failures = Vec::new();
    let mut note = |r: std::result::Result<std::result::Result<(), String>, _>| match r {
        Ok(Ok(())) => {}
        Ok(Err(e)) => client_failures.push(e),
        Err(e) => client_failures.push(format!("{e}")),
    };
    for v in viewers {
        note(rt.block_on(v));
    }
    let driver = match rt.block_on(driver) {
        Ok(Ok(d)) => d,
        Ok(Err(e)) => {
            client_failures.push(e);
            DriverCounts::default()
        }
        Err(e) => {
            client_failures.push(format!("{e}"));
            DriverCounts::default()
        }
    };
    let m = http_get(target.addr, "/metrics")?;
    let q = |p: &str| {
        metric(
            &m,
            &format!("odocab_command_latency_seconds{{quantile=\"{p}\"}}"),
        ) * 1e3
    };
    let command_to_echo = Quantiles::of(&*echo.lock().map_err(|_| "echo histogram")?);
    Ok(Measured {
        seconds,
        viewer_hz,
        samples,
        driver,
        command_to_actuator: Quantiles {
            count: metric(&m, "odocab_command_latency_seconds_count") as u64,
            p50_ms: q("0.5"),
            p99_ms: q("0.99"),
            max_ms: q("1"),
        },
        command_to_echo,
        deadline_misses: metric(&m, "odocab_runtime_deadline_misses_total"),
        cycles: metric(&m, "odocab_runtime_cycles_total"),
        commands_accepted: metric(&m, "odocab_server_commands_accepted_total"),
        telemetry_sent: metric(&m, "odocab_server_telemetry_sent_total"),
        telemetry_dropped: metric(&m, "odocab_server_telemetry_dropped_total"),
        events_dropped: metric(&m, "odocab_server_events_dropped_total"),
        client_failures,
        threads_at_warmup,
        threads_at_end,
    })
}

fn counts(c: &[Arc<AtomicU64>]) -> Vec<u64> {
    c.iter().map(|c| c.load(Ordering::Relaxed)).collect()
}

async fn connect(
    addr: SocketAddr,
) -> std::result::Result<
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>,
    String,
> {
    let (ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .map_err(|e| format!("connect: {e}"))?;
    Ok(ws)
}

/// A viewer: counts telemetry; any `error` fails it.
async fn viewer(
    addr: SocketAddr,
    counter: Arc<AtomicU64>,
    running: Arc<AtomicBool>,
) -> std::result::Result<(), String> {
    let (mut tx, mut rx) = connect(addr).await?.split();
    let mut poll = tokio::time::interval(Duration::from_millis(100));
    while running.load(Ordering::Relaxed) {
        tokio::select! {
            m = rx.next() => match m {
                Some(Ok(Message::Text(t))) => {
                    // Cheap: the type is the first field the server writes.
                    if t.starts_with("{\"type\":\"telemetry\"") {
                        counter.fetch_add(1, Ordering::Relaxed);
                    } else if t.starts_with("{\"type\":\"error\"") {
                        return Err(format!("viewer: server error: {t}"));
                    }
                }
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(format!("viewer: receive: {e}")),
                None => return Err("viewer: the server closed the connection".into()),
            },
            _ = poll.tick() => {}
        }
    }
    let _ = tx.close().await;
    Ok(())
}

/// What the driver does at `phase` of its cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Want {
    Drive,
    Estopped,
    Released,
}

fn want(phase_s: f64, cycle_s: f64) -> Want {
    let third = cycle_s / 3.0;
    if (third..third + 1.0).contains(&phase_s) {
        Want::Estopped
    } else if (2.0 * third..2.0 * third + 1.0).contains(&phase_s) {
        Want::Released
    } else {
        Want::Drive
    }
}

/// The driver: takes control, drives a slow slalom at 20 Hz, and each cycle e-stops
/// and resets, releases and takes control again; times each command's echo.
async fn drive(
    target: Target,
    cycle_s: f64,
    echo: Arc<Mutex<Histogram<u64>>>,
    running: Arc<AtomicBool>,
) -> std::result::Result<DriverCounts, String> {
    let (mut tx, mut rx) = connect(target.addr).await?.split();
    let mut n = DriverCounts::default();
    let send = |v: Value| Message::text(v.to_string());
    let take = || send(json!({"type": "take_control", "token": target.token}));
    tx.send(take()).await.map_err(|e| e.to_string())?;
    n.takes += 1;
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let start = Instant::now();
    let (mut seq, mut last_echo) = (0u64, 0u64);
    let (mut driver, mut state) = (false, Want::Drive);
    while running.load(Ordering::Relaxed) {
        tokio::select! {
            m = rx.next() => match m {
                Some(Ok(Message::Text(t))) => {
                    let v: Value = serde_json::from_str(&t).map_err(|e| e.to_string())?;
                    match v["type"].as_str() {
                        Some("telemetry") => {
                            let applied = v["applied_seq"].as_u64().unwrap_or(0);
                            if applied > last_echo {
                                last_echo = applied;
                                if let Some(t_ms) = v["applied_t_ms"].as_f64() {
                                    n.echoed += 1;
                                    let ms = start.elapsed().as_secs_f64() * 1e3 - t_ms;
                                    if let Ok(mut h) = echo.lock() {
                                        h.saturating_record((ms * 1e3).max(1.0) as u64);
                                    }
                                }
                            }
                        }
                        Some("control") => {
                            driver = v["role"] == "driver";
                            n.became_driver += u64::from(driver);
                        }
                        Some("event") if v["kind"] == "estop_reset" => n.resets_seen += 1,
                        Some("error") => {
                            n.errors += 1;
                            eprintln!("driver: server error: {}", v["message"]);
                        }
                        _ => {}
                    }
                }
                Some(Ok(_)) => {}
                Some(Err(e)) => return Err(format!("driver: receive: {e}")),
                None => return Err("driver: the server closed the connection".into()),
            },
            _ = tick.tick() => {
                let t = start.elapsed().as_secs_f64();
                let now = want(t % cycle_s, cycle_s);
                if now != state {
                    // Leaving a state undoes it; entering one does it.
                    match state {
                        Want::Estopped => {
                            tx.send(send(json!({"type": "reset", "token": target.token})))
                                .await
                                .map_err(|e| e.to_string())?;
                            n.resets += 1;
                        }
                        Want::Released => {
                            tx.send(take()).await.map_err(|e| e.to_string())?;
                            n.takes += 1;
                        }
                        Want::Drive => {}
                    }
                    match now {
                        Want::Estopped => {
                            tx.send(send(json!({"type": "estop"})))
                                .await
                                .map_err(|e| e.to_string())?;
                            n.estops += 1;
                        }
                        Want::Released => {
                            tx.send(send(json!({"type": "release_control"})))
                                .await
                                .map_err(|e| e.to_string())?;
                            n.releases += 1;
                            driver = false;
                        }
                        Want::Drive => {}
                    }
                    state = now;
                }
                if state == Want::Drive && driver {
                    seq += 1;
                    let m = json!({
                        "type": "drive", "seq": seq, "speed": 0.5,
                        "steer": 0.2 * (0.5 * t).sin(), "t_ms": t * 1e3,
                    });
                    tx.send(send(m)).await.map_err(|e| e.to_string())?;
                    n.drives += 1;
                }
            }
        }
    }
    // The replies to the last reset or take may be on their way: a moment for them.
    let grace = Instant::now() + Duration::from_secs(2);
    while n.resets_seen < n.resets || n.became_driver < n.takes {
        let left = grace.saturating_duration_since(Instant::now());
        match tokio::time::timeout(left, rx.next()).await {
            Ok(Some(Ok(Message::Text(t)))) => {
                let v: Value = serde_json::from_str(&t).map_err(|e| e.to_string())?;
                if v["type"] == "control" && v["role"] == "driver" {
                    n.became_driver += 1;
                } else if v["type"] == "event" && v["kind"] == "estop_reset" {
                    n.resets_seen += 1;
                }
            }
            Ok(Some(Ok(_))) => {}
            _ => break,
        }
    }
    let _ = tx.send(send(json!({"type": "release_control"}))).await;
    let _ = tx.close().await;
    Ok(n)
}

/// Sends SIGTERM to `pid` (through `kill(1)`: no unsafe) and waits up to `within` for
/// it to end (gone, or a zombie its parent has yet to reap).
pub fn stop_process(pid: u32, within: Duration) -> Result<()> {
    let status = std::process::Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()?;
    if !status.success() {
        return Err(format!("kill -TERM {pid} failed").into());
    }
    let end = Instant::now() + within;
    while Instant::now() < end {
        match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
            Err(_) => return Ok(()),
            Ok(s) if s.rsplit_once(") ").is_some_and(|(_, r)| r.starts_with('Z')) => return Ok(()),
            Ok(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    Err(format!(
        "process {pid} still running {} s after SIGTERM",
        within.as_secs()
    )
    .into())
}

/// Reads the recording at `path` back, counts what it holds, and replays its own
/// estimators on it (`odocab replay`'s job), comparing with the recorded estimates.
pub fn check_recording(path: &Path) -> Result<RecordingCheck> {
    use odocab_log::recording::{read_recording, ReadMode};
    let r = read_recording(path, ReadMode::Strict)?;
    let stats = r
        .last_stats
        .ok_or("the recording has no statistics record")?;
    let mut check = RecordingCheck {
        frames: r.frames.len() as u64,
        commands: r.commands.len() as u64,
        estimates: r.estimates.len() as u64,
        cycles_at_last_stats: stats.cycles,
        frames_to_last_stats: r.frames.iter().filter(|f| f.time <= stats.time).count() as u64,
        dropped: stats.dropped,
        resets_logged: r.logs.iter().filter(|l| l.3 == "e-stop reset").count() as u64,
        ..RecordingCheck::default()
    };
    let estimators = r.header.estimators.iter().map(|e| e.name.clone()).collect();
    drop(r);
    let report = odocab_jobs::replay::run(&odocab_jobs::replay::Settings {
        file: path.to_path_buf(),
        estimators,
        calibration: None,
        mapping: None,
        config: None,
        tracker: None,
        export_tum: None,
        plot: None,
        record: None,
        salvage: false,
        command_line: "load: the soak's replay".to_string(),
    })?;
    let v = serde_json::to_value(&report)?;
    check.replay_compared = v["reproduction"]["compared"].as_u64().unwrap_or(0);
    check.replay_identical = v["reproduction"]["identical"].as_u64().unwrap_or(0);
    Ok(check)
}

/// The simulated Cycab, its runtime on `clock` (recording to `record`, if given) and a
/// server for it on 127.0.0.1 (port chosen by the OS), bound on `rt`.
pub fn start_local<C: odocab_runtime::Clock + Send + 'static>(
    rt: &tokio::runtime::Runtime,
    token: &str,
    telemetry_hz: f64,
    clock: C,
    record: Option<&Path>,
) -> Result<(
    odocab_server::Server,
    odocab_server::OnboardLoop,
    Option<odocab_log::recording::RecordingHandle>,
)> {
    use odocab_runtime::{Catalogue, ExecutorSettings, Pace, Runtime, RuntimeSettings};
    use odocab_server::{Limits, OnboardLoop, Server, ServerSettings, VehicleLink};
    let vehicle = odocab_model::Vehicle::cycab();
    let sim = odocab_sim::Simulator::new(
        &vehicle,
        &odocab_sim::SimSettings::default(),
        odocab_model::WheelLaw::Separate,
        1,
    )?;
    let setups =
        odocab_eval::registry::setups(&odocab_filter::Calibration::nominal(&vehicle), &sim)?;
    let est = odocab_eval::registry::build_all(&setups)?;
    let catalogue = Catalogue::shipped()?;
    let manual = catalogue.index("manual").ok_or("no manual procedure")?;
    let settings = RuntimeSettings {
        home: Some(manual),
        ..RuntimeSettings::default()
    };
    let (mut runtime, station, reader) =
        Runtime::simulated(sim, Pace::Wall, settings, catalogue.clone(), manual, est)?;
    let recording = match record {
        Some(path) => {
            let config = [("command".to_string(), "load".to_string())].into();
            let header = odocab_jobs::record::header(&vehicle, &setups, config, "load --soak")?;
            let (sender, handle) = odocab_jobs::record::start(&path.to_string_lossy(), &header)?;
            runtime.set_tap(Box::new(odocab_server::record_tap::RecordTap::new(sender)));
            Some(handle)
        }
        None => None,
    };
    let server = rt.block_on(Server::bind(
        ServerSettings {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            telemetry_hz,
            ..ServerSettings::with_token(token)
        },
        VehicleLink {
            station,
            telemetry: reader,
            catalogue,
            limits: Limits::of(&vehicle),
            command_timeout: settings.command_timeout,
        },
    ))?;
    let executor = ExecutorSettings::for_backend(runtime.backend());
    let onboard = OnboardLoop::spawn(runtime, clock, executor, Some(50))?;
    for w in &onboard.warnings {
        eprintln!("warning: {w}");
    }
    Ok((server, onboard, recording))
}

/// The median of `xs` (0 for none).
fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs.get(xs.len() / 2).copied().unwrap_or(0.0)
}

/// Every target's verdict. `recorder_dropped` is the recorder's own count at its end
/// (`None` where it is not known here).
pub fn checks(
    plan: &Plan,
    m: &Measured,
    recording: Option<&RecordingCheck>,
    recorder_dropped: Option<u64>,
) -> Vec<Check> {
    let mut out = Vec::new();
    let mut check = |name, pass, detail| out.push(Check { name, pass, detail });
    let after: Vec<&Sample> = m
        .samples
        .iter()
        .filter(|s| s.t_s >= plan.warmup_s)
        .collect();
    // The first five and the last five samples after the warm-up: a median each, so
    // a connection open for a moment (the sampler's own GET) does not count.
    let ends = |f: fn(&Sample) -> f64| {
        let k = after.len().min(5);
        let first = median(after[..k].iter().map(|s| f(s)).collect());
        let last = median(after[after.len() - k..].iter().map(|s| f(s)).collect());
        (first, last)
    };
    let points: Vec<(f64, u64)> = m.samples.iter().map(|s| (s.t_s, s.rss_kib)).collect();
    match growth::Rss::of(&points, plan.warmup_s) {
        Some(r) => {
            let slope = r.slope_holds();
            check(
                "RSS: the second half's peak within 5 % of the first's, its slope bounded",
                Some(r.peak_holds() && slope != Some(false)),
                format!(
                    "peak {} KiB in the first half, {} KiB in the second ({:+.1} %); slope \
                     over the second half's {:.0} s {:+.2} MiB/h ({}); {} KiB after the \
                     warm-up ({:+.1} % at most since), {} KiB at the end",
                    r.first_peak_kib,
                    r.second_peak_kib,
                    (r.second_peak_kib as f64 / r.first_peak_kib as f64 - 1.0) * 1e2,
                    r.window_s,
                    r.slope_mib_h,
                    match slope {
                        Some(_) => format!("limit {} MiB/h", growth::RSS_SLOPE_LIMIT_MIB_H),
                        None => format!("not judged under {:.0} s", growth::SLOPE_MIN_WINDOW_S),
                    },
                    r.base_kib,
                    (r.first_peak_kib.max(r.second_peak_kib) as f64 / r.base_kib as f64 - 1.0)
                        * 1e2,
                    r.last_kib
                ),
            );
        }
        None => check(
            "RSS: the second half's peak within 5 % of the first's, its slope bounded",
            Some(false),
            "fewer than two samples in each half after the warm-up".into(),
        ),
    }
    if let Some(base) = after.first() {
        let (f0, f1) = ends(|s| s.fds as f64);
        check(
            "file descriptors do not grow",
            Some(f1 <= f0),
            format!(
                "{f0} after warm-up, {f1} at the end (medians of five samples; range {}–{})",
                after.iter().map(|s| s.fds).min().unwrap_or(0),
                after.iter().map(|s| s.fds).max().unwrap_or(0)
            ),
        );
        // Every thread is made at the start: one made later is made per event.
        let most = after.iter().map(|s| s.threads).max().unwrap_or(0);
        let started = after.iter().map(|s| s.new_threads).max().unwrap_or(0);
        let seen = after.iter().filter(|s| s.new_threads > 0).count();
        check(
            "threads: none started after the warm-up, never more than then",
            Some(started == 0 && most <= base.threads),
            format!(
                "{} at the warm-up's end ({}), at most {most} after, {} at the end ({}); \
                 started since: up to {started} at once, in {seen} of {} samples",
                base.threads,
                m.threads_at_warmup,
                after.last().map_or(0, |s| s.threads),
                m.threads_at_end,
                after.len()
            ),
        );
    }
    let floor = RATE_FRACTION * plan.telemetry_hz;
    let below = m.viewer_hz.iter().filter(|r| **r < floor).count();
    let worst_window = after
        .iter()
        .skip(1)
        .map(|s| s.slowest_viewer_hz)
        .fold(f64::INFINITY, f64::min);
    check(
        "every viewer at the configured rate",
        Some(below == 0 && m.viewer_hz.len() == plan.viewers),
        format!(
            "{} viewers: min {:.2} Hz, median {:.2} Hz, max {:.2} Hz of {} Hz ({below} below \
             {:.0} %); slowest viewer in the worst {} s window {:.1} Hz; server: {} sent, {} \
             skipped by slow clients, {} events dropped",
            m.viewer_hz.len(),
            m.viewer_hz.first().copied().unwrap_or(0.0),
            median(m.viewer_hz.clone()),
            m.viewer_hz.last().copied().unwrap_or(0.0),
            plan.telemetry_hz,
            RATE_FRACTION * 1e2,
            plan.sample_every_s,
            worst_window,
            m.telemetry_sent,
            m.telemetry_dropped,
            m.events_dropped
        ),
    );
    let l = &m.command_to_actuator;
    let e = &m.command_to_echo;
    check(
        "command-to-actuator p99 under 10 ms",
        Some(l.p99_ms < LATENCY_P99_LIMIT_MS),
        format!(
            "server (receipt to actuators): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms of {} \
             commands; client (sent to echoed in telemetry, + up to {:.0} ms of telemetry \
             period): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms of {}",
            l.p50_ms,
            l.p99_ms,
            l.max_ms,
            l.count,
            1e3 / plan.telemetry_hz,
            e.p50_ms,
            e.p99_ms,
            e.max_ms,
            e.count
        ),
    );
    let d = &m.driver;
    check(
        "the driver drove, e-stopped, reset, released and took control",
        Some(
            d.estops > 0
                && d.resets_seen == d.resets
                && d.takes == d.became_driver
                && d.releases > 0
                && d.errors == 0
                && m.client_failures.is_empty()
                && d.echoed > 0
                && l.count as f64 >= 0.9 * m.commands_accepted,
        ),
        format!(
            "{} drives ({} accepted, {} actuated, {} echoed), {} e-stops, {} resets ({} \
             acknowledged), {} releases, {} takes ({} granted), {} errors; {} clients failed{}",
            d.drives,
            m.commands_accepted,
            l.count,
            d.echoed,
            d.estops,
            d.resets,
            d.resets_seen,
            d.releases,
            d.takes,
            d.became_driver,
            d.errors,
            m.client_failures.len(),
            m.client_failures
                .first()
                .map(|f| format!(", first: {f}"))
                .unwrap_or_default()
        ),
    );
    check(
        "deadline misses",
        None,
        format!("{} in {} cycles", m.deadline_misses, m.cycles),
    );
    if let Some(r) = recording {
        let dropped = recorder_dropped.unwrap_or(r.dropped).max(r.dropped);
        check(
            "zero lost recording entries",
            Some(
                dropped == 0
                    && r.frames_to_last_stats == r.cycles_at_last_stats
                    && r.commands == r.frames
                    && r.resets_logged == d.resets,
            ),
            format!(
                "{} frames ({} up to the last statistics, which count {} ticks), {} commands, \
                 {} estimates, {} e-stop resets logged of {} sent, {dropped} dropped",
                r.frames,
                r.frames_to_last_stats,
                r.cycles_at_last_stats,
                r.commands,
                r.estimates,
                r.resets_logged,
                d.resets
            ),
        );
        check(
            "the recording replays bit for bit",
            Some(r.replay_compared > 0 && r.replay_identical == r.replay_compared),
            format!(
                "{} of {} recorded estimates reproduced bit for bit",
                r.replay_identical, r.replay_compared
            ),
        );
    }
    out
}

/// The checks as lines, `PASS`, `FAIL` or `INFO` first.
pub fn verdict_lines(checks: &[Check]) -> Vec<String> {
    checks
        .iter()
        .map(|c| {
            let v = match c.pass {
                Some(true) => "PASS",
                Some(false) => "FAIL",
                None => "INFO",
            };
            format!("{v} {}: {}", c.name, c.detail)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cycle_estops_then_releases() {
        assert_eq!(want(0.0, 30.0), Want::Drive);
        assert_eq!(want(10.5, 30.0), Want::Estopped);
        assert_eq!(want(11.0, 30.0), Want::Drive);
        assert_eq!(want(20.0, 30.0), Want::Released);
        assert_eq!(want(29.9, 30.0), Want::Drive);
    }
}
