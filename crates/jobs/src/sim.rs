//! `odocab sim`: the simulated vehicle under its onboard runtime, in real time.

use crate::campaign::docs::EstimatorDocs;
use crate::error::{Context, Result};
use crate::procedure::description;
use crate::record::MakeTap;
use crate::report::Report;
use crate::vehicle::SimulatedVehicle;
use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::end_error::EndError;
use odocab_eval::metrics::Track;
use odocab_eval::registry::{build_all, setups, Setup};
use odocab_eval::report::summarize;
use odocab_eval::runner::RunResult;
use odocab_filter::Calibration;
use odocab_log::recording::RecordingHandle;
use odocab_model::Vehicle;
use odocab_runtime::{
    enter_realtime, Catalogue, Clock, Event, Executor, ExecutorSettings, LockstepClock, Pace,
    Runtime, RuntimeSettings, SimBackend, WallClock,
};
use odocab_sim::{FaultSchedule, Simulator};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::ops::ControlFlow;

/// A run of the simulated vehicle under its onboard runtime (with or without the
/// dashboard).
#[derive(Clone, Debug)]
pub struct Settings {
    /// The procedure to run: a shipped one (see --list-procedures) or a file.
    pub procedure: String,
    /// How long to run, s. Default: headless, until the procedure ends (10 s for
    /// manual); with the dashboard, until Ctrl-C.
    pub duration: Option<f64>,
    /// Faults to inject: a TOML schedule (see config/faults-example.toml).
    pub faults: Option<String>,
    /// A fault to inject, e.g. encoder_dropout:rl@10+5 (repeatable).
    pub fault: Vec<String>,
    /// The simulated run's seed.
    pub seed: u64,
    /// The simulated vehicle and what the estimators are told of it.
    pub vehicle: SimulatedVehicle,
    /// Lockstep with the simulator, as fast as possible, instead of real time.
    pub lockstep: bool,
    /// Record the run (every frame, command, estimate, event, the configuration) to
    /// an MCAP file, for `odocab replay` and Foxglove.
    pub record: Option<String>,
    /// With --record: estimates recorded per second: 10, 25, 50, 100, 250 or 500
    /// (every estimate). Five estimators of a drive take 0.75–1.06 MB a minute at
    /// 10 Hz, 4 MB at 100 Hz, 18 MB at 500 Hz. The truth stays at 10 Hz.
    pub record_estimates_hz: u32,
    /// The grip limit every command is held to (`None`: off).
    pub grip: Option<odocab_runtime::grip::GripLimit>,
    /// The command line that asked for the job, kept as a recording's source.
    pub command_line: String,
}

/// What both modes start from: the simulated vehicle, the estimators' calibration, the
/// procedures and the one to start.
pub struct Prepared {
    /// The vehicle as configured.
    pub vehicle: odocab_model::Vehicle,
    /// The simulator, its faults scheduled.
    pub sim: Simulator,
    /// What the estimators are told.
    pub calibration: Calibration,
    /// The shipped procedures, and a file's when one was given.
    pub catalogue: Catalogue,
    /// The procedure to start, in the catalogue.
    pub index: usize,
}

/// The simulated vehicle with its faults, the estimators' calibration and the procedure.
pub fn prepare(args: &Settings) -> Result<Prepared> {
    let vehicle = args.vehicle.vehicle()?;
    let settings = args.vehicle.settings()?;
    let mut sim = Simulator::new(&vehicle, &settings, args.vehicle.wheel_law, args.seed)?;
    sim.set_faults(load_faults(args)?)?;
    let (calibration, _) =
        args.vehicle
            .calibrate(&CalibrationDrive::default(), &vehicle, &settings)?;
    let mut catalogue = Catalogue::shipped()?;
    let index = match catalogue.index(&args.procedure) {
        Some(i) => i,
        None => {
            // Not a shipped name: a procedure file, compiled and checked as it is added.
            let d = description(&args.procedure)?;
            catalogue.add(&d).with_context(|| args.procedure.clone())?
        }
    };
    Ok(Prepared {
        vehicle,
        sim,
        calibration,
        catalogue,
        index,
    })
}

/// The shipped procedures, one a line with what each does.
pub fn procedures() -> Result<String> {
    Ok(Catalogue::shipped()?
        .iter()
        .map(|(name, a)| format!("{name:<12} {}\n", a.about))
        .collect())
}

/// Runs the procedure headless (wall clock or lockstep) and reports the runtime's
/// statistics and the estimators against the truth; `tap` makes the recording's tap.
pub fn headless(args: &Settings, prepared: Prepared, tap: MakeTap) -> Result<HeadlessReport> {
    let Prepared {
        vehicle,
        sim,
        calibration,
        catalogue,
        index,
    } = prepared;
    let duration = match args.duration {
        Some(d) => d,
        None if args.procedure == "manual" => 10.0,
        None => 3600.0,
    };
    let setups = setups(&calibration, &sim)?;
    let est = build_all(&setups)?;
    let names: Vec<&'static str> = est.iter().map(|e| e.name()).collect();
    let runtime_settings = RuntimeSettings {
        law: args.vehicle.wheel_law,
        exit_when_ended: true,
        grip: args.grip,
        ..RuntimeSettings::default()
    };
    let pace = if args.lockstep {
        Pace::Lockstep
    } else {
        Pace::Wall
    };
    let (mut runtime, station, _reader) =
        Runtime::simulated(sim, pace, runtime_settings, catalogue, index, est)?;
    let recording = attach_recording(args, &vehicle, &setups, &mut runtime, tap)?;
    let realtime = (!args.lockstep).then(|| enter_realtime(50));
    let last_tick = (duration / runtime_settings.period.as_secs_f64()).ceil() as u64;
    let samples = (last_tick / 50 + 2) as usize;
    let mut tracks: Vec<Track> = names
        .iter()
        .map(|_| Track::with_capacity(samples))
        .collect();
    // The simulator stops with the process: a stall of it is reported, not fatal.
    let executor_settings = ExecutorSettings::for_backend(runtime.backend());
    let observe = |runtime: &Runtime<SimBackend>, tracks: &mut [Track], index: u64| {
        if index % 50 == 0 {
            let truth = runtime.backend().simulator().truth();
            for (t, e) in tracks.iter_mut().zip(runtime.estimators()) {
                t.record(
                    truth.time.as_secs_f64(),
                    truth.path_length_m,
                    truth.pose,
                    &e.estimate(),
                );
            }
        }
    };
    let mut cycle = |tick: &odocab_runtime::Tick| {
        let flow = runtime.tick(tick);
        observe(&runtime, &mut tracks, tick.index);
        if tick.index >= last_tick {
            ControlFlow::Break(())
        } else {
            flow
        }
    };
    let stats = if args.lockstep {
        run_on(LockstepClock::new(), executor_settings, &mut cycle)?
    } else {
        run_on(WallClock::new()?, executor_settings, &mut cycle)?
    };
    drop(station);
    // The tap's sender goes, so the writer drains its queue and closes the file.
    drop(runtime.take_tap());
    let recording = recording.map(|h| h.finish()).transpose()?;
    let truth = runtime.backend().simulator().truth();
    let result = RunResult {
        seed: args.seed,
        distance_m: truth.path_length_m,
        duration_s: truth.time.as_secs_f64(),
        truth_end: truth.pose,
        end_errors: runtime
            .estimators()
            .iter()
            .map(|e| (e.name(), EndError::between(e.estimate().pose, truth.pose)))
            .collect(),
        metrics: tracks.iter().map(Track::metrics).collect(),
    };
    let summary = summarize(std::slice::from_ref(&result));
    let rs = runtime.stats();
    let (_, state) = runtime.procedure();
    let outcome = match state.position {
        odocab_runtime::procedure::Position::Ended(o) => format!("{o:?}").to_lowercase(),
        _ => "running (stopped at --duration)".to_string(),
    };
    let report = HeadlessReport {
        procedure: args.procedure.clone(),
        vehicle: vehicle.name().to_string(),
        seed: args.seed,
        clock: if args.lockstep { "lockstep" } else { "wall" },
        realtime: realtime.as_ref().map(|r| RealtimeDoc {
            fifo_priority: r.fifo_priority,
            memory_locked: r.memory_locked,
        }),
        duration_s: result.duration_s,
        distance_m: result.distance_m,
        outcome,
        cycles: stats.cycles,
        deadline_misses: stats.deadline_misses,
        jitter_us: stats.jitter.into(),
        compute_us: stats.compute.into(),
        exceptions: ExceptionsDoc {
            type1: rs.exceptions[0],
            type2: rs.exceptions[1],
            type3: rs.exceptions[2],
            by_event: Event::ALL
                .iter()
                .filter(|e| e.level().is_some() && rs.by_event[**e as usize] > 0)
                .map(|e| (e.name(), rs.by_event[*e as usize]))
                .collect(),
        },
        estimators: EstimatorDocs::new(&summary),
        recording: recording.as_ref().map(crate::record::RecordingDoc::new),
        warnings: realtime.map(|r| r.warnings).unwrap_or_default(),
    };
    Ok(report)
}

/// Where the runtime's thread ran.
#[derive(Serialize)]
struct RealtimeDoc {
    fifo_priority: Option<u8>,
    memory_locked: bool,
}

/// Percentiles of a latency, µs.
#[derive(Serialize)]
struct LatencyDoc {
    p50: f64,
    p99: f64,
    max: f64,
}

impl From<odocab_runtime::LatencySummary> for LatencyDoc {
    fn from(l: odocab_runtime::LatencySummary) -> Self {
        LatencyDoc {
            p50: l.p50_us,
            p99: l.p99_us,
            max: l.max_us,
        }
    }
}

/// Exceptions raised, by level and by event.
#[derive(Serialize)]
struct ExceptionsDoc {
    type1: u64,
    type2: u64,
    type3: u64,
    by_event: BTreeMap<&'static str, u64>,
}

/// The report of `odocab sim --headless`.
#[derive(Serialize)]
pub struct HeadlessReport {
    procedure: String,
    vehicle: String,
    seed: u64,
    clock: &'static str,
    realtime: Option<RealtimeDoc>,
    duration_s: f64,
    distance_m: f64,
    outcome: String,
    cycles: u64,
    deadline_misses: u64,
    jitter_us: LatencyDoc,
    compute_us: LatencyDoc,
    exceptions: ExceptionsDoc,
    estimators: EstimatorDocs,
    #[serde(skip_serializing_if = "Option::is_none")]
    recording: Option<crate::record::RecordingDoc>,
    /// What entering real time could not do (the binary prints them on stderr).
    #[serde(skip)]
    pub warnings: Vec<String>,
}

impl Report for HeadlessReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(
            out,
            "sim: procedure {} on {}, seed {}, {} clock; ended: {}",
            self.procedure, self.vehicle, self.seed, self.clock, self.outcome
        )?;
        writeln!(
            out,
            "{:.1} s, {:.2} m: {} cycles, {} deadline misses, jitter p50 {:.1} µs p99 {:.1} µs max {:.1} µs, compute p99 {:.1} µs",
            self.duration_s,
            self.distance_m,
            self.cycles,
            self.deadline_misses,
            self.jitter_us.p50,
            self.jitter_us.p99,
            self.jitter_us.max,
            self.compute_us.p99
        )?;
        let by_event: Vec<String> = self
            .exceptions
            .by_event
            .iter()
            .map(|(e, n)| format!("{e} {n}"))
            .collect();
        let by_event = if by_event.is_empty() {
            String::new()
        } else {
            format!(" ({})", by_event.join(", "))
        };
        writeln!(
            out,
            "exceptions: type 1 {}, type 2 {}, type 3 {}{by_event}",
            self.exceptions.type1, self.exceptions.type2, self.exceptions.type3,
        )?;
        self.estimators.write_table(out)?;
        if let Some(r) = &self.recording {
            writeln!(out, "{}", r.line())?;
        }
        Ok(())
    }
}

/// The statistics the executor's run gives, in µs.
struct RunFigures {
    cycles: u64,
    deadline_misses: u64,
    jitter: odocab_runtime::LatencySummary,
    compute: odocab_runtime::LatencySummary,
}

fn run_on<C: Clock>(
    clock: C,
    settings: ExecutorSettings,
    cycle: &mut dyn FnMut(&odocab_runtime::Tick) -> ControlFlow<()>,
) -> Result<RunFigures> {
    let mut executor = Executor::new(clock, settings)?;
    let stats = executor.run(cycle);
    Ok(RunFigures {
        cycles: stats.cycles,
        deadline_misses: stats.deadline_misses,
        jitter: stats.jitter.summary_us(),
        compute: stats.compute.summary_us(),
    })
}

fn load_faults(args: &Settings) -> Result<FaultSchedule> {
    let mut faults = Vec::new();
    if let Some(path) = &args.faults {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
        let file = FaultSchedule::from_toml(&text).with_context(|| path.clone())?;
        faults.extend_from_slice(file.faults());
    }
    let specs = FaultSchedule::from_specs(args.fault.iter().map(String::as_str))?;
    faults.extend_from_slice(specs.faults());
    Ok(FaultSchedule::new(faults)?)
}

/// The configuration a `sim` recording keeps beside the estimators' setups.
pub fn sim_config(args: &Settings) -> Result<BTreeMap<String, String>> {
    let mut config = BTreeMap::new();
    config.insert("command".into(), "sim".into());
    config.insert("seed".into(), args.seed.to_string());
    config.insert("procedure".into(), args.procedure.clone());
    crate::vehicle::describe(&args.vehicle, &mut config)?;
    Ok(config)
}

/// With `--record`, the recording started and its tap (of `make_tap`) set on `runtime`.
pub fn attach_recording(
    args: &Settings,
    vehicle: &Vehicle,
    setups: &[Setup],
    runtime: &mut odocab_runtime::Runtime<SimBackend>,
    make_tap: MakeTap,
) -> Result<Option<RecordingHandle>> {
    let Some(path) = &args.record else {
        return Ok(None);
    };
    let hz = args.record_estimates_hz;
    let every = [10, 25, 50, 100, 250, 500]
        .contains(&hz)
        .then_some(u64::from(500 / hz.max(1)))
        .with_context(|| {
            format!("--record-estimates-hz {hz}: expected 10, 25, 50, 100, 250 or 500")
        })?;
    let header = crate::record::header(vehicle, setups, sim_config(args)?, &args.command_line)?;
    let (sender, handle) = crate::record::start(path, &header)?;
    let sender = if args.lockstep {
        sender.lossless()
    } else {
        sender
    };
    let tap = make_tap(sender, every).context("the estimates' rate")?;
    runtime.set_tap(tap);
    Ok(Some(handle))
}
