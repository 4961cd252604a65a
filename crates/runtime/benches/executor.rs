//! The executor's overhead per cycle, in lockstep (no sleeping), against a plain loop
//! calling the same closure on the same ticks, measured in the same run. The difference
//! is the executor's own work: two clock readings and a sleep on the clock, two
//! histogram records, the miss check.
//!
//! `cargo bench -p odocab-runtime --bench executor`

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_model::time::Time;
use odocab_runtime::{Executor, ExecutorSettings, LockstepClock, Tick, DEFAULT_PERIOD};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// A cycle's stand-in: a little arithmetic on the tick, kept alive by `black_box`.
fn work(state: &mut u64, tick: &Tick) {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(black_box(tick).index);
}

/// The same closure for both loops: the work, the clock started on the first cycle (so
/// neither loop's set-up is timed), and the stop after `iters` cycles.
fn cycle<'a>(
    iters: u64,
    state: &'a mut u64,
    start: &'a mut Option<Instant>,
) -> impl FnMut(&Tick) -> ControlFlow<()> + 'a {
    move |tick| {
        if tick.index == 0 {
            *start = Some(Instant::now());
        }
        work(state, tick);
        if tick.index + 1 >= iters {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

fn elapsed(start: Option<Instant>) -> Duration {
    start.map(|s| s.elapsed()).unwrap_or_default()
}

fn bench(c: &mut Criterion) {
    let Ok(mut executor) = Executor::new(LockstepClock::new(), ExecutorSettings::default()) else {
        return;
    };
    let period = DEFAULT_PERIOD.as_nanos();
    let mut group = c.benchmark_group("cycle");
    group.bench_function("plain_loop", |b| {
        b.iter_custom(|iters| {
            let (mut state, mut start) = (0u64, None);
            let mut f = cycle(iters, &mut state, &mut start);
            for k in 0..iters.max(1) {
                let deadline = Time::from_nanos(k as i64 * period);
                let tick = Tick {
                    index: k,
                    deadline,
                    started: deadline,
                    missed: 0,
                    consecutive_missed: 0,
                    miss_level: None,
                };
                if f(&tick).is_break() {
                    break;
                }
            }
            drop(f);
            black_box(state);
            elapsed(start)
        })
    });
    group.bench_function("lockstep_executor", |b| {
        b.iter_custom(|iters| {
            let (mut state, mut start) = (0u64, None);
            executor.run(cycle(iters, &mut state, &mut start));
            black_box(state);
            elapsed(start)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
