//! The wheel speed law, one odometry step and the tyres' slide, in ns per call.
//!
//! Baseline in the same run: the seed's four closed-form wheel speeds written inline
//! (what ORCCAD's compute.c did), against which the general rigid-body law is compared.
//! Run: `cargo bench -p odocab-model --bench model`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_model::odometry::integrate;
use odocab_model::slip::SlideModel;
use odocab_model::{
    motion, wheel_commands, Integration, PerWheel, Pose2, SeedOdometry, SteerGeometry, Vehicle,
    WheelLaw, WheelOdometry,
};
use std::hint::black_box;

/// Seed §4 written out for the Cycab: the baseline.
fn seed_closed_form(v_f: f64, phi: f64, l: f64, track: f64, r: f64, k: f64) -> [f64; 4] {
    let yaw = v_f * (phi + k * phi).sin() / (l * (k * phi).cos());
    let psi_f = v_f / r;
    let psi_r = psi_f * phi.cos() / (k * phi).cos();
    let a = track * yaw / (2.0 * r);
    let wheel = |psi: f64, c: f64, s: f64| (psi * psi + a * a + s * 2.0 * a * psi * c).sqrt();
    [
        wheel(psi_f, phi.cos(), -1.0),
        wheel(psi_f, phi.cos(), 1.0),
        wheel(psi_r, (k * phi).cos(), -1.0),
        wheel(psi_r, (k * phi).cos(), 1.0),
    ]
}

fn speed_law(c: &mut Criterion) {
    let v = Vehicle::cycab();
    let mut g = c.benchmark_group("speed_law");
    g.bench_function("seed_closed_form_baseline", |b| {
        b.iter(|| seed_closed_form(black_box(1.5), black_box(0.2), 1.2, 0.95, 0.2, 1.0))
    });
    g.bench_function("wheel_commands_separate", |b| {
        b.iter(|| wheel_commands(&v, WheelLaw::Separate, black_box(1.5), black_box(0.2)))
    });
    g.bench_function("motion", |b| {
        b.iter(|| motion(&v, black_box(1.5), black_box(0.2)))
    });
    g.finish();
}

fn odometry_step(c: &mut Criterion) {
    let v = Vehicle::cycab();
    let seed = SeedOdometry::new(&v);
    let wheels = WheelOdometry::new(&v);
    let rotations: PerWheel<Option<f64>> =
        wheel_commands(&v, WheelLaw::Separate, 1.5, 0.2).map(|_, c| Some(c.speed_rad_s * 0.002));
    let mut g = c.benchmark_group("odometry_step");
    g.bench_function("seed_midpoint", |b| {
        let mut pose = Pose2::default();
        b.iter(|| {
            let inc = seed.increment(black_box(0.014), black_box(0.016), black_box(0.2));
            pose = integrate(pose, inc.unwrap_or_default(), Integration::Midpoint);
            pose
        })
    });
    g.bench_function("least_squares_exact_arc", |b| {
        let mut pose = Pose2::default();
        b.iter(|| {
            let step = wheels.increment(black_box(&rotations), black_box(0.2));
            let inc = step.map(|s| s.increment).unwrap_or_default();
            pose = integrate(pose, inc, Integration::ExactArc);
            pose
        })
    });
    g.finish();
}

/// What `ekf` adds to the odometry every frame: the tyres' slide on the step's linkage
/// geometry, and the geometry itself (computed again only when the steering moves),
/// against `motion` as the baseline.
fn slide(c: &mut Criterion) {
    let v = Vehicle::cycab();
    let model = SlideModel::new(&v, 300.0, 9000.0);
    let geometry = SteerGeometry::new(&v, 0.2);
    let mut g = c.benchmark_group("slide");
    g.bench_function("motion_baseline", |b| {
        b.iter(|| motion(&v, black_box(1.5), black_box(0.2)))
    });
    g.bench_function("slide", |b| {
        b.iter(|| model.slide(black_box(&geometry), black_box(1.5), black_box(0.45)))
    });
    g.bench_function("steer_geometry", |b| {
        b.iter(|| SteerGeometry::new(&v, black_box(0.2)))
    });
    g.finish();
}

criterion_group!(benches, speed_law, odometry_step, slide);
criterion_main!(benches);
