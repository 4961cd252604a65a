//! Zero heap allocations per cycle, on both clocks, counted by a global allocator.
//!
//! Its own test binary because the counting allocator is global, and one `#[test]` in
//! it because the counts are process-wide: a second test running beside it (or the
//! harness printing that test's result) would be counted here too.

use odocab_model::time::Duration;
use odocab_runtime::{Clock, Executor, ExecutorSettings, LockstepClock, WallClock};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use std::alloc::System;
use std::hint::black_box;
use std::ops::ControlFlow;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Allocations and reallocations so far, process-wide.
fn allocations() -> usize {
    let stats = GLOBAL.stats();
    stats.allocations + stats.reallocations
}

/// Runs `cycles` cycles after the executor is made (its histograms are allocated in
/// `new`, before the count starts) and returns (allocations during the whole run,
/// cycles whose span from their start to the next one's allocated).
fn count_run<C: Clock>(clock: C, period: Duration, cycles: u64) -> (usize, u64) {
    let settings = ExecutorSettings {
        period,
        ..ExecutorSettings::default()
    };
    let mut executor = Executor::new(clock, settings).expect("executor");
    let region = Region::new(GLOBAL);
    let mut last = allocations();
    let mut allocating_cycles = 0u64;
    let mut sum = 0u64;
    let stats = executor.run(|tick| {
        // A little work that must not allocate either, so the loop is not empty.
        sum = sum.wrapping_add(black_box(tick.index));
        let now = allocations();
        if now != last {
            allocating_cycles += 1;
            last = now;
        }
        if tick.index + 1 >= cycles {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    let ran = stats.cycles;
    let change = region.change();
    black_box(sum);
    assert!(ran >= 1);
    (change.allocations + change.reallocations, allocating_cycles)
}

/// [`count_run`], once more if the first run's allocations fell in one cycle: libtest's
/// main thread books a test's start (its entry, its timeout) after spawning it, and on a
/// loaded machine that can come after the count has begun (4 allocations in 1 cycle of
/// 100 000, seen in a workspace run at load 6). An allocation per cycle, or in any
/// cycle but one, fails either way.
fn count_run_settled<C: Clock>(
    clock: impl Fn() -> C,
    period: Duration,
    cycles: u64,
) -> (usize, u64) {
    match count_run(clock(), period, cycles) {
        (_, 1) => count_run(clock(), period, cycles),
        found => found,
    }
}

#[test]
fn no_heap_allocation_per_cycle_on_either_clock() {
    // The counter counts: a positive control, so a zero below means something.
    let control = Region::new(GLOBAL);
    black_box(Box::new(42u64));
    assert_eq!(
        control.change().allocations,
        1,
        "the counting allocator is not wired"
    );

    let (total, cycles) = count_run_settled(LockstepClock::new, Duration::from_millis(2), 100_000);
    assert_eq!(
        (total, cycles),
        (0, 0),
        "lockstep: allocations, allocating cycles"
    );

    // A short period, so a few hundred real cycles take a fraction of a second.
    let wall = || WallClock::new().expect("monotonic clock");
    let (total, cycles) = count_run_settled(wall, Duration::from_micros(200), 500);
    assert_eq!(
        (total, cycles),
        (0, 0),
        "wall clock: allocations, allocating cycles"
    );
}
