//! The overlapping Allan deviation on 10 h of 500 Hz samples (18 M), against a baseline
//! measured in the same run: one pass summing the samples (the least any estimator must
//! do). `scripts/allantools/time_allantools.py` times allantools' `oadev` on the same
//! data and τ grid. Under `cargo bench -- --test` (one pass each) the recording is 1 h,
//! to keep the check a few seconds.

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_calib::allan::{analyze, cluster_sizes, overlapping_adev};
use std::hint::black_box;

/// White noise plus a rate random walk, from splitmix64 and Box–Muller
/// (`scripts/allantools/common.py`'s `bench_recording` is the same generator in numpy).
fn recording(samples: usize) -> Vec<f64> {
    let mut state: u64 = 1;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut bias = 0.0;
    (0..samples)
        .map(|_| {
            let (u, v) = (next().max(1e-300), next());
            let g = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            bias += 1e-4 * g;
            bias + 0.4 * g
        })
        .collect()
}

/// One pass summing the samples in 8 independent accumulators, as the Allan loop sums
/// (a single accumulator would measure the addition's latency, not the pass).
fn sum_lanes(y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = y.chunks_exact(8);
    let tail: f64 = chunks.remainder().iter().sum();
    for c in chunks {
        for l in 0..8 {
            acc[l] += c[l];
        }
    }
    acc.iter().sum::<f64>() + tail
}

fn bench(c: &mut Criterion) {
    // Once each, small: `cargo bench -- --test`, or `cargo test` (which omits --bench).
    let test_mode =
        std::env::args().any(|a| a == "--test") || !std::env::args().any(|a| a == "--bench");
    let hours = if test_mode { 1.0 } else { 10.0 };
    let samples = (hours * 3600.0 * 500.0) as usize;
    let y = recording(samples);
    let ms = cluster_sizes(samples);
    let mut group = c.benchmark_group(format!("allan_{hours}h_500Hz"));
    group.sample_size(10);
    group.bench_function("baseline_sum", |b| b.iter(|| sum_lanes(black_box(&y))));
    group.bench_function(format!("oadev_{}_taus", ms.len()), |b| {
        b.iter(|| overlapping_adev(black_box(&y), 0.002, &ms).expect("no worker panics"))
    });
    let x = odocab_calib::allan::phase(&y, 0.002);
    for m in [1usize, 64, 4096, 262_144, 4_194_304] {
        group.bench_function(format!("one_tau_m{m}"), |b| {
            b.iter(|| odocab_calib::allan::adev_at(black_box(&x), m, 0.002))
        });
    }
    group.bench_function("analyze", |b| b.iter(|| analyze(black_box(&y), 0.002)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
