//! The onboard tick on the simulated Cycab in lockstep (frame, watchdog, watch, every
//! estimator, the automaton, the tasks, the wheel law, the simulator's physics,
//! telemetry) against the batch runner doing the same run (simulator and estimators
//! only), measured in the same run: the difference is what the runtime adds per frame.
//!
//! `cargo bench -p odocab-runtime --bench onboard`

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_eval::filter::Calibration;
use odocab_eval::registry::estimators;
use odocab_eval::sim::{scenario, SimSettings, Simulator};
use odocab_eval::Experiment;
use odocab_model::{Duration, Time, Vehicle, WheelLaw};
use odocab_runtime::link::link;
use odocab_runtime::{telemetry, Catalogue, Pace, Runtime, RuntimeSettings, SimBackend, Tick};
use std::hint::black_box;

const SCENARIO: &str = "slalom";

/// One run, like the batch runner's: simulator and estimators built, then every frame.
/// The catalogue is compiled and checked once outside (a vehicle does it at boot).
fn runtime_run(vehicle: &Vehicle, settings: &SimSettings, catalogue: &Catalogue, seed: u64) -> u64 {
    let sim = Simulator::new(vehicle, settings, WheelLaw::Separate, seed).expect("sim");
    let est = estimators(&Calibration::nominal(vehicle), &sim).expect("estimators");
    let catalogue = catalogue.clone();
    let index = catalogue.index(SCENARIO).expect("scenario");
    let (_station, onboard) = link();
    let (writer, _reader) = telemetry();
    let rs = RuntimeSettings {
        exit_when_ended: true,
        ..RuntimeSettings::default()
    };
    let mut r = Runtime::new(
        SimBackend::new(sim, Pace::Lockstep),
        rs,
        catalogue,
        index,
        est,
        onboard,
        writer,
    )
    .expect("runtime");
    let period = Duration::from_millis(2).as_nanos();
    let mut k = 0u64;
    loop {
        let deadline = Time::from_nanos(period * k as i64);
        let tick = Tick {
            index: k,
            deadline,
            started: deadline,
            missed: 0,
            consecutive_missed: 0,
            miss_level: None,
        };
        k += 1;
        if r.tick(&tick).is_break() {
            return k;
        }
    }
}

fn bench(c: &mut Criterion) {
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let calibration = Calibration::nominal(&vehicle);
    let experiment = Experiment {
        vehicle: &vehicle,
        calibration: &calibration,
        settings: &settings,
        law: WheelLaw::Separate,
        scenario: scenario(SCENARIO).expect("scenario"),
    };
    let script = experiment.script().expect("script");
    let catalogue = Catalogue::shipped().expect("catalogue");
    let mut g = c.benchmark_group(format!("{SCENARIO} run, every estimator"));
    g.sample_size(10);
    g.bench_function("batch runner (baseline)", |b| {
        b.iter(|| black_box(experiment.run(&script, 3).expect("run")))
    });
    g.bench_function("runtime in lockstep", |b| {
        b.iter(|| black_box(runtime_run(&vehicle, &settings, &catalogue, 3)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
