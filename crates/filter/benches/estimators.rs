//! `ekf` speed: one step of the filter core at its size (8 states: predict + one scalar
//! update), one full `ekf` frame (encoders, least-squares odometry, predict, updates),
//! and the replay of one hour of 500 Hz frames held in memory, with `odometry` replayed
//! beside it as the baseline; `ekf-smoother`'s frame and hour (its settled estimates
//! taken as they come), against `ekf`'s in the same run; `ekf`'s frame with a compass,
//! its noise learnt and not.
//!
//! `cargo bench -p odocab-filter --bench estimators`

#[path = "../tests/common/mod.rs"]
mod common;

use common::{drive, lap, with_compass, Drive};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector};
use odocab_filter::{
    Calibration, Ekf, EkfSettings, EkfSmoother, Estimator, ExtendedKalman, Gate, Gaussian,
    Linearized, NoiseLearning, OdometryEstimator,
};
use odocab_model::{Pose2, Vehicle};
use std::hint::black_box;
use std::time::{Duration, Instant};

fn core_step(c: &mut Criterion) {
    const N: usize = 8;
    let mut f = SMatrix::<f64, N, N>::identity();
    for i in 0..3 {
        f[(i, 3)] = 0.002;
        f[(i, 4)] = -1e-5;
    }
    let q = SMatrix::<f64, N, N>::from_diagonal(&SVector::<f64, N>::repeat(1e-9));
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[3] = 1.0;
    let Ok(start) = Gaussian::new(SVector::zeros(), SMatrix::identity() * 1e-4) else {
        return;
    };
    let mut ekf = ExtendedKalman::new(start);
    let mut k = 0u32;
    c.bench_function("ekf core step (8 states: predict + scalar update)", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let x = *ekf.state().x();
            let _ = ekf.predict(f * x, black_box(&f), black_box(&q));
            let m = Linearized {
                predicted: SVector::<f64, 1>::new(ekf.state().x()[3]),
                jacobian: h,
                noise: SMatrix::<f64, 1, 1>::new(1e-3),
                angular: [false],
                gate: Gate::OFF,
            };
            black_box(ekf.update(&m, &SVector::<f64, 1>::new(f64::from(k % 7) * 1e-3)))
        })
    });
}

/// Runs `make()`'s estimator over `d`, `iters` frames in all (restarting at the end of
/// the drive), timing only the updates.
fn replay_frames<E: Estimator>(make: &dyn Fn() -> E, d: &Drive, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters as usize;
    while left > 0 {
        let mut e = make();
        let n = left.min(d.frames.len());
        let start = Instant::now();
        for (f, c) in d.frames[..n].iter().zip(&d.commands) {
            let _ = black_box(e.update(black_box(f), c));
            while let Some(s) = e.settled() {
                black_box(s);
            }
        }
        // A smoother settles the frames it still holds (a filter: nothing to do).
        e.finish();
        while let Some(s) = e.settled() {
            black_box(s);
        }
        total += start.elapsed();
        left -= n;
    }
    total
}

fn frame_step(c: &mut Criterion) {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &lap(2.0), 0.003, None);
    let cal = Calibration::nominal(&cycab);
    let make_ekf = || Ekf::new(&cal, Pose2::default()).unwrap_or_else(|_| unreachable!());
    let make_odo =
        || OdometryEstimator::new(&cycab, Pose2::default()).unwrap_or_else(|_| unreachable!());
    c.bench_function("ekf frame (encoders, odometry, predict, updates)", |b| {
        b.iter_custom(|iters| replay_frames(&make_ekf, &d, iters))
    });
    c.bench_function("odometry frame", |b| {
        b.iter_custom(|iters| replay_frames(&make_odo, &d, iters))
    });
    // With a compass at 10 Hz, its noise learnt (the default) or not, in the same run.
    let mut with_readings = drive(&cycab, &lap(2.0), 0.003, None);
    with_compass(&mut with_readings, 50);
    for (name, enabled) in [
        ("ekf frame, compass at 10 Hz, noise learnt", true),
        ("ekf frame, compass at 10 Hz, learning off", false),
    ] {
        let settings = EkfSettings {
            noise_learning: NoiseLearning {
                enabled,
                ..NoiseLearning::default()
            },
            ..EkfSettings::default()
        };
        let make = || {
            Ekf::with_settings(&cal, Pose2::default(), settings).unwrap_or_else(|_| unreachable!())
        };
        c.bench_function(name, |b| {
            b.iter_custom(|iters| replay_frames(&make, &with_readings, iters))
        });
    }
    let make_smoother =
        || EkfSmoother::new(&cal, Pose2::default()).unwrap_or_else(|_| unreachable!());
    c.bench_function("ekf-smoother frame (ekf, then the backward passes)", |b| {
        b.iter_custom(|iters| replay_frames(&make_smoother, &d, iters))
    });
}

fn hour_replay(c: &mut Criterion) {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &lap(60.0), 0.003, None);
    let hour = 3600 * 500 + 1;
    let d = Drive {
        frames: d.frames[..hour].to_vec(),
        commands: d.commands[..hour].to_vec(),
        truth: Vec::new(),
    };
    let cal = Calibration::nominal(&cycab);
    let mut group = c.benchmark_group("one hour of 500 Hz frames");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("ekf", |b| {
        b.iter(|| {
            let mut e = Ekf::new(&cal, Pose2::default()).unwrap_or_else(|_| unreachable!());
            for (f, c) in d.frames.iter().zip(&d.commands) {
                let _ = black_box(e.update(f, c));
            }
            black_box(e.estimate())
        })
    });
    group.bench_function("ekf-smoother", |b| {
        b.iter(|| {
            let mut e = EkfSmoother::new(&cal, Pose2::default()).unwrap_or_else(|_| unreachable!());
            let mut last = None;
            for (f, c) in d.frames.iter().zip(&d.commands) {
                let _ = black_box(e.update(f, c));
                while let Some(s) = e.settled() {
                    last = Some(black_box(s));
                }
            }
            e.finish();
            while let Some(s) = e.settled() {
                last = Some(s);
            }
            black_box(last)
        })
    });
    group.bench_function("odometry", |b| {
        b.iter(|| {
            let mut e =
                OdometryEstimator::new(&cycab, Pose2::default()).unwrap_or_else(|_| unreachable!());
            for (f, c) in d.frames.iter().zip(&d.commands) {
                let _ = black_box(e.update(f, c));
            }
            black_box(e.estimate())
        })
    });
    group.finish();
}

criterion_group!(benches, core_step, frame_step, hour_replay);
criterion_main!(benches);
