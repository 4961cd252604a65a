//! The periodic executor on the wall clock against a plain `thread::sleep` loop, for the
//! same time in the same run, both with the same busy work per cycle.
//!
//! ```text
//! cargo run --release -p odocab-runtime --example jitter -- --seconds S [--json]
//!     [--load-us U] [--period-us P] [--priority N] [--no-realtime]
//! ```
//!
//! Prints for each loop: cycles, deadline misses, start jitter and period error
//! (p50/p99/p99.9/max), compute time, and the drift after the run. Start jitter is
//! `started − intended start`: the absolute slot `t0 + k·T` for the executor, the
//! previous start plus T for the sleep loop (what it aims at). Drift is how far the last
//! cycle's start is behind `first start + (cycles − 1)·T`. Host steal is the time a
//! hypervisor took the loop's CPU away (10 ms resolution), to tell a virtual machine's
//! stalls from the program's. Definitions: `docs/runtime.md`.
//! `scripts/realtime-check.sh` runs this with the other core busy.

use odocab_model::time::{Duration, Time};
use odocab_runtime::realtime::DEFAULT_PRIORITY;
use odocab_runtime::{
    enter_realtime, Clock, Executor, ExecutorSettings, LatencyHistogram, LatencySummary,
    RealtimeReport, RuntimeError, WallClock,
};
use serde::Serialize;
use std::hint::black_box;
use std::io::{self, Write};
use std::ops::ControlFlow;
use std::process::ExitCode;

const USAGE: &str = "usage: jitter --seconds S [--json] [--load-us U] [--period-us P] [--priority N] [--no-realtime]";

struct Args {
    seconds: f64,
    json: bool,
    load: Duration,
    period: Duration,
    priority: u8,
    realtime: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        seconds: 10.0,
        json: false,
        load: Duration::from_micros(200),
        period: Duration::from_millis(2),
        priority: DEFAULT_PRIORITY,
        realtime: true,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |name: &str| {
            it.next()
                .ok_or_else(|| format!("{name} needs a value; {USAGE}"))
        };
        let number = |name: &str, text: String| {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("{name}: expected a non-negative number, got {text:?}"))
        };
        match flag.as_str() {
            "--seconds" => args.seconds = number("--seconds", value("--seconds")?)?,
            "--load-us" => {
                args.load =
                    Duration::from_secs_f64(number("--load-us", value("--load-us")?)? * 1e-6)
            }
            "--period-us" => {
                let us = number("--period-us", value("--period-us")?)?;
                args.period = Duration::from_secs_f64(us * 1e-6);
            }
            "--priority" => {
                let text = value("--priority")?;
                args.priority = text
                    .parse()
                    .map_err(|_| format!("--priority: expected 1 to 99, got {text:?}"))?;
            }
            "--json" => args.json = true,
            "--no-realtime" => args.realtime = false,
            other => return Err(format!("unknown argument {other:?}; {USAGE}")),
        }
    }
    if args.period.as_nanos() <= 0 {
        return Err("--period-us must be positive".to_string());
    }
    Ok(args)
}

/// One loop's figures.
#[derive(Serialize)]
struct LoopResult {
    cycles: u64,
    expected_cycles: u64,
    deadline_misses: u64,
    jitter_us: LatencySummary,
    period_error_us: LatencySummary,
    compute_us: LatencySummary,
    drift_ms: f64,
    /// Time the hypervisor took the loop's CPU away (a virtual machine's steal time),
    /// during the loop; `None` where /proc does not tell or the thread changed CPU.
    steal_ms: Option<f64>,
}

#[derive(Serialize)]
struct Report {
    seconds: f64,
    period_us: f64,
    load_us: f64,
    realtime: Option<RealtimeReport>,
    executor: LoopResult,
    plain_sleep: LoopResult,
}

/// Busy work for `load`: floating-point arithmetic the optimizer cannot remove, read
/// against the clock so the load is the same whatever the processor's speed.
fn busy(clock: &mut WallClock, load: Duration) {
    let until = clock.now() + load;
    let mut x = 1.0f64;
    while clock.now() < until {
        for _ in 0..32 {
            x = black_box(x * 1.000_000_1 + 1e-9);
        }
    }
    black_box(x);
}

/// The steal time so far of the CPU this thread last ran on: (CPU, ms), from
/// /proc/stat's `steal` column (in USER_HZ = 100 ticks).
fn steal_on_this_cpu() -> Option<(usize, f64)> {
    let own = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Field 39, "processor", counted after the command name's closing parenthesis.
    let cpu: usize = own
        .rsplit_once(')')?
        .1
        .split_whitespace()
        .nth(36)?
        .parse()
        .ok()?;
    let all = std::fs::read_to_string("/proc/stat").ok()?;
    let name = format!("cpu{cpu}");
    let line = all
        .lines()
        .find(|l| l.split_whitespace().next() == Some(&name))?;
    let ticks: f64 = line.split_whitespace().nth(8)?.parse().ok()?;
    Some((cpu, ticks * 10.0))
}

/// Steal time between two readings, if both are of the same CPU.
fn steal_between(before: Option<(usize, f64)>, after: Option<(usize, f64)>) -> Option<f64> {
    match (before, after) {
        (Some((a, from)), Some((b, to))) if a == b => Some(to - from),
        _ => None,
    }
}

/// Start-to-start time error `|interval − T|`, and the drift bookkeeping.
struct Intervals {
    error: LatencyHistogram,
    first: Option<Time>,
    last: Time,
    period: Duration,
}

impl Intervals {
    fn new(period: Duration) -> Result<Self, RuntimeError> {
        Ok(Intervals {
            error: LatencyHistogram::new()?,
            first: None,
            last: Time::ZERO,
            period,
        })
    }

    fn start(&mut self, started: Time) {
        if self.first.is_some() {
            let error = (started - self.last).as_nanos() - self.period.as_nanos();
            self.error.record(Duration::from_nanos(error.abs()));
        } else {
            self.first = Some(started);
        }
        self.last = started;
    }

    /// How far the last start is behind `first + (cycles − 1)·T`, in ms.
    fn drift_ms(&self, cycles: u64) -> f64 {
        let Some(first) = self.first else { return 0.0 };
        let nominal = self.period.as_nanos() * (cycles.saturating_sub(1) as i64);
        ((self.last - first).as_nanos() - nominal) as f64 * 1e-6
    }
}

fn run_executor(args: &Args, expected: u64) -> Result<LoopResult, RuntimeError> {
    let settings = ExecutorSettings {
        period: args.period,
        ..ExecutorSettings::default()
    };
    let mut executor = Executor::new(WallClock::new()?, settings)?;
    let mut load_clock = WallClock::new()?;
    let mut intervals = Intervals::new(args.period)?;
    let steal_before = steal_on_this_cpu();
    let stats = executor.run(|tick| {
        intervals.start(tick.started);
        busy(&mut load_clock, args.load);
        if tick.index + 1 >= expected {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    Ok(LoopResult {
        cycles: stats.cycles,
        expected_cycles: expected,
        deadline_misses: stats.deadline_misses,
        jitter_us: stats.jitter_us(),
        period_error_us: intervals.error.summary_us(),
        compute_us: stats.compute_us(),
        drift_ms: intervals.drift_ms(stats.cycles),
        steal_ms: steal_between(steal_before, steal_on_this_cpu()),
    })
}

/// The loop everyone writes first: work, then sleep one period. It aims each start at
/// the previous start plus T, and misses when its work outlasts T.
fn run_plain_sleep(args: &Args, expected: u64) -> Result<LoopResult, RuntimeError> {
    let mut clock = WallClock::new()?;
    let mut jitter = LatencyHistogram::new()?;
    let mut compute = LatencyHistogram::new()?;
    let mut intervals = Intervals::new(args.period)?;
    let period = std::time::Duration::from_nanos(args.period.as_nanos().unsigned_abs());
    let length = Duration::from_secs_f64(args.seconds);
    let (mut cycles, mut misses) = (0u64, 0u64);
    let steal_before = steal_on_this_cpu();
    let t0 = clock.now();
    let mut intended = t0;
    loop {
        let started = clock.now();
        if started - t0 >= length && cycles > 0 {
            break;
        }
        jitter.record(started - intended);
        intervals.start(started);
        busy(&mut clock, args.load);
        let ended = clock.now();
        compute.record(ended - started);
        if ended > started + args.period {
            misses += 1;
        }
        cycles += 1;
        intended = started + args.period;
        std::thread::sleep(period);
    }
    Ok(LoopResult {
        cycles,
        expected_cycles: expected,
        deadline_misses: misses,
        jitter_us: jitter.summary_us(),
        period_error_us: intervals.error.summary_us(),
        compute_us: compute.summary_us(),
        drift_ms: intervals.drift_ms(cycles),
        steal_ms: steal_between(steal_before, steal_on_this_cpu()),
    })
}

/// Picks one of a loop's latency figures.
type Pick = fn(&LoopResult) -> LatencySummary;

fn row(out: &mut dyn Write, name: &str, a: String, b: String) -> io::Result<()> {
    writeln!(out, "{name:<34}{a:>16}{b:>16}")
}

fn print_table(out: &mut dyn Write, r: &Report) -> io::Result<()> {
    match &r.realtime {
        Some(rt) => writeln!(out, "real-time: {rt}")?,
        None => writeln!(out, "real-time: not asked for (--no-realtime)")?,
    }
    writeln!(
        out,
        "period {} µs, load {} µs per cycle, {} s per loop\n",
        r.period_us, r.load_us, r.seconds
    )?;
    let (e, p) = (&r.executor, &r.plain_sleep);
    row(out, "", "executor".into(), "plain sleep".into())?;
    let cycles = format!("cycles (expected {})", e.expected_cycles);
    row(out, &cycles, e.cycles.to_string(), p.cycles.to_string())?;
    let (em, pm) = (e.deadline_misses, p.deadline_misses);
    row(out, "deadline misses", em.to_string(), pm.to_string())?;
    let figures: [(&str, Pick); 3] = [
        ("start jitter", |l| l.jitter_us),
        ("period error", |l| l.period_error_us),
        ("compute", |l| l.compute_us),
    ];
    for (name, of) in figures {
        let (a, b) = (of(e), of(p));
        let quantiles = [
            ("p50", a.p50_us, b.p50_us),
            ("p99", a.p99_us, b.p99_us),
            ("p99.9", a.p999_us, b.p999_us),
            ("max", a.max_us, b.max_us),
        ];
        for (q, x, y) in quantiles {
            row(
                out,
                &format!("{name} {q} µs"),
                format!("{x:.1}"),
                format!("{y:.1}"),
            )?;
        }
    }
    let (ed, pd) = (format!("{:.3}", e.drift_ms), format!("{:.3}", p.drift_ms));
    row(out, "drift after the run ms", ed, pd)?;
    let steal = |l: &LoopResult| {
        l.steal_ms
            .map_or("n/a".to_string(), |ms| format!("{ms:.0}"))
    };
    row(out, "host steal on its CPU ms", steal(e), steal(p))
}

fn run(args: &Args) -> Result<Report, RuntimeError> {
    let realtime = args.realtime.then(|| enter_realtime(args.priority));
    for warning in realtime.iter().flat_map(|r| r.warnings.iter()) {
        eprintln!("warning: {warning}");
    }
    let expected = (args.seconds / args.period.as_secs_f64()).round().max(1.0) as u64;
    eprintln!("executor: {} s on absolute deadlines...", args.seconds);
    let executor = run_executor(args, expected)?;
    eprintln!("plain sleep: {} s of work-then-sleep...", args.seconds);
    let plain_sleep = run_plain_sleep(args, expected)?;
    Ok(Report {
        seconds: args.seconds,
        period_us: args.period.as_nanos() as f64 * 1e-3,
        load_us: args.load.as_nanos() as f64 * 1e-3,
        realtime,
        executor,
        plain_sleep,
    })
}

fn main() -> ExitCode {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let args = match parse_args() {
        Ok(args) => args,
        Err(message) => {
            eprintln!("error: {message}");
            return ExitCode::from(2);
        }
    };
    let report = match run(&args) {
        Ok(report) => report,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut out = io::stdout().lock();
    let written = if args.json {
        serde_json::to_writer_pretty(&mut out, &report)
            .map_err(io::Error::from)
            .and_then(|()| writeln!(out))
    } else {
        print_table(&mut out, &report)
    };
    match written {
        Ok(()) => ExitCode::SUCCESS,
        // A closed pipe (`| head`) is not a failure.
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: writing the report: {e}");
            ExitCode::FAILURE
        }
    }
}
