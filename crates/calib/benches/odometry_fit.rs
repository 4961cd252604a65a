//! The recorded-run odometry fit over one hour of 500 Hz samples (1.8 million), against
//! one plain dead-reckoning pass over the same run in the same process.
//!
//! `cargo bench -p odocab-calib --bench odometry_fit`; with `-- --test` each runs once,
//! on five minutes of driving instead of an hour.

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_calib::{calibrate_odometry, OdometryFitSettings};
use odocab_model::odometry::integrate;
use odocab_model::run::{wheel_index, RecordedRun, TruthSample, WheelSignal};
use odocab_model::{Integration, Pose2, SteerGeometry, Time, Vehicle, WheelLaw, WheelOdometry};
use odocab_sim::{scenario, SimSettings, Simulator};
use std::hint::black_box;
use std::time::Duration;

/// Scenarios driven one after the other until `duration_s` is reached.
const DRIVE: &[&str] = &[
    "figure8",
    "slalom",
    "umbmark-cw",
    "circles50",
    "straight50",
    "umbmark-ccw",
    "mixed",
];

/// A simulated Cycab run of about `duration_s`, its truth (R's pose) at 20 Hz.
fn run(duration_s: f64) -> RecordedRun {
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, 1).expect("sim");
    let mut frames = vec![*sim.frame()];
    let mut truth = Vec::new();
    let mut k = 0usize;
    'drive: loop {
        for name in DRIVE {
            let script = scenario(name)
                .and_then(|s| s.script(&vehicle))
                .expect("script");
            let start = sim.frame().time;
            let n = (script.duration_s() / sim.period().as_secs_f64()).ceil() as usize;
            for _ in 0..n {
                let local = sim.frame().time - start;
                let command = script.command_at(Time::ZERO + local);
                frames.push(*sim.step(&command));
                k += 1;
                if k % 25 == 0 {
                    let p = sim.truth();
                    truth.push(TruthSample {
                        time_s: p.time.as_secs_f64(),
                        x_m: p.pose.x,
                        y_m: p.pose.y,
                        theta_rad: p.pose.theta,
                    });
                }
                if sim.frame().time.as_secs_f64() >= duration_s {
                    break 'drive;
                }
            }
        }
    }
    RecordedRun::from_frames("bench", &vehicle, &frames, truth).expect("run")
}

/// One dead-reckoning pass over every sample: the least-squares odometry over the
/// four encoders and the exact arc, as the fit's replay does per block.
fn dead_reckoning(vehicle: &Vehicle, run: &RecordedRun) -> Pose2 {
    let odometry = WheelOdometry::new(vehicle);
    let mut pose = Pose2::default();
    let mut geometry = SteerGeometry::unset();
    let mut last = run.samples[0].wheels;
    let rad_per_count: Vec<f64> = vehicle
        .wheels()
        .iter()
        .map(|w| match run.signals.wheels[wheel_index(w.id)] {
            Some(WheelSignal::Counts { counts_per_rev }) => std::f64::consts::TAU / counts_per_rev,
            _ => 0.0,
        })
        .collect();
    for s in &run.samples[1..] {
        geometry = geometry.at(vehicle, s.steer);
        let mut rotations = vehicle.per_wheel(|_| None);
        for (w, scale) in vehicle.wheels().iter().zip(&rad_per_count) {
            let i = wheel_index(w.id);
            if s.wheels[i].is_finite() && last[i].is_finite() {
                rotations.set(w.id, Some((s.wheels[i] - last[i]) * scale));
            }
        }
        last = s.wheels;
        if let Ok(step) = odometry.increment_with(&rotations, &geometry) {
            pose = integrate(pose, step.increment, Integration::ExactArc);
        }
    }
    pose
}

fn bench(c: &mut Criterion) {
    // Once each, small: `cargo bench -- --test`, or `cargo test` (which omits --bench).
    let test_mode =
        std::env::args().any(|a| a == "--test") || !std::env::args().any(|a| a == "--bench");
    let duration_s = if test_mode { 300.0 } else { 3600.0 };
    let run = run(duration_s);
    let vehicle = Vehicle::cycab();
    let settings = OdometryFitSettings::default();
    let label = if test_mode {
        "five minutes"
    } else {
        "one hour"
    };
    let mut group = c.benchmark_group(format!("odometry fit, {label} at 500 Hz"));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(if test_mode { 1 } else { 60 }));
    group.bench_function("dead reckoning (baseline)", |b| {
        b.iter(|| black_box(dead_reckoning(&vehicle, black_box(&run))))
    });
    group.bench_function("calibrate_odometry", |b| {
        b.iter(|| {
            black_box(calibrate_odometry(
                &vehicle,
                black_box(std::slice::from_ref(&run)),
                &settings,
            ))
        })
    });
    group.finish();
    if let Ok(cal) = calibrate_odometry(&vehicle, std::slice::from_ref(&run), &settings) {
        println!(
            "{} samples, {} windows, {} iterations, ATE {:.3} → {:.3} m, {} refused",
            run.samples.len(),
            cal.windows,
            cal.iterations,
            cal.ate_before_m,
            cal.ate_after_m,
            cal.refused.len()
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
