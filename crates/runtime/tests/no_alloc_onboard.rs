//! Zero heap allocations per tick of the whole onboard pipeline after start: frames,
//! requests, watchdog, watch, every estimator, the automaton, the tasks, the wheel law,
//! telemetry and notices. Its own binary: the counting allocator is process-wide.

mod common;

use odocab_runtime::link::Request;
use odocab_runtime::{Executor, ExecutorSettings, LockstepClock};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use std::alloc::System;
use std::ops::ControlFlow;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn no_heap_allocation_per_tick_after_start() {
    let control = Region::new(GLOBAL);
    let v: Vec<u64> = Vec::with_capacity(std::hint::black_box(16));
    assert!(control.change().allocations >= 1, "the counter counts");
    drop(v);

    let mut r = common::rig("manual", 11);
    let requests = r.station.requests.clone();
    // Warm up: the first ticks may size the channels' internals.
    let mut seq = 0;
    r.drive_for(&mut seq, 50, 1.0, 0.0);
    let mut executor =
        Executor::new(LockstepClock::new(), ExecutorSettings::default()).expect("executor");
    let region = Region::new(GLOBAL);
    let runtime = &mut r.runtime;
    executor.run(|tick| {
        // Driving, steering over the limit, a stop request and an e-stop: every path.
        seq += 1;
        let steer = if tick.index > 3000 { 1.0 } else { 0.2 };
        if tick.index < 6000 {
            let _ = requests.try_send(Request::Drive {
                seq,
                command: odocab_model::DriveCommand {
                    front_speed_m_s: 1.5,
                    steer_rad: steer,
                },
            });
        }
        if tick.index == 6500 {
            let _ = requests.try_send(Request::Estop);
        }
        let _ = runtime.tick(tick);
        if tick.index >= 8000 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    let change = region.change();
    assert_eq!(
        (change.allocations, change.reallocations),
        (0, 0),
        "8000 ticks allocated"
    );
    assert!(runtime.stats().cycles > 8000);
}
