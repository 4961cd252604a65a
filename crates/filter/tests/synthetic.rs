//! Every estimator on noise-free frames generated from the model (tests/common), and the
//! faults `ekf` must survive: a gyro dropout, a saturation episode, an encoder glitch, a
//! gyro bias to learn at standstill.

mod common;

use common::{drive, seg, straight, Drive};
use nalgebra::Vector3;
use odocab_filter::{
    chi_square_quantile, Calibration, EkfSettings, Estimator, FilterError, GyroEkf, ModelEkf,
    ModelNoise, OdometryEstimator, SeedEkf,
};
use odocab_model::geometry::{EncoderSpec, VehicleParams};
use odocab_model::{Pose2, SensorFrame, Traction, Vehicle, VehicleKind, WheelId};

fn run(e: &mut dyn Estimator, d: &Drive) -> Pose2 {
    for (f, c) in d.frames.iter().zip(&d.commands) {
        e.update(f, c).expect("a good frame");
    }
    let truth = d.truth.last().copied().unwrap_or_default();
    e.estimate().pose.error_to(truth)
}

/// `ekf` on the synthetic frames, which are kinematic (tyres that need no side force):
/// its side-slip model told so by a massless vehicle.
fn rigid_ekf(cal: &Calibration) -> GyroEkf {
    let settings = EkfSettings {
        mass_kg: 0.0,
        ..EkfSettings::default()
    };
    GyroEkf::with_settings(cal, Pose2::default(), settings).expect("valid")
}

fn all(vehicle: &Vehicle) -> Vec<Box<dyn Estimator>> {
    let cal = Calibration::nominal(vehicle);
    let start = Pose2::default();
    let instant = ModelNoise {
        response_s: 0.002,
        ..ModelNoise::default()
    };
    vec![
        Box::new(OdometryEstimator::new(vehicle, start).expect("valid")),
        Box::new(SeedEkf::new(&cal, start).expect("valid")),
        // The synthetic vehicle follows its command at once: no servo lag to model.
        Box::new(ModelEkf::with_noise(&cal, start, instant).expect("valid")),
        Box::new(rigid_ekf(&cal)),
    ]
}

/// A front-steered car with an ideal linkage and fine rear encoders: the seed's
/// differential odometry is exact for it.
fn car() -> Vehicle {
    Vehicle::new(VehicleParams {
        name: "test-car".into(),
        kind: VehicleKind::FrontSteering,
        traction: Traction::Rear,
        wheelbase_m: 2.6,
        front_track_m: 1.5,
        rear_track_m: 1.5,
        wheel_radius_m: [
            WheelId::FrontLeft,
            WheelId::FrontRight,
            WheelId::RearLeft,
            WheelId::RearRight,
        ]
        .into_iter()
        .map(|w| (w, 0.3))
        .collect(),
        rear_steer_ratio: 0.0,
        max_steer_rad: 35f64.to_radians(),
        top_speed_m_s: 30.0,
        ackermann_fraction: 1.0,
        encoder: EncoderSpec {
            counts_per_rev: 4096,
            counter_bits: 16,
        },
        encoder_wheels: vec![WheelId::RearLeft, WheelId::RearRight],
    })
    .expect("a valid car")
}

fn nees(e: &dyn Estimator, error: Pose2) -> f64 {
    let p = e.estimate().covariance.expect("a covariance");
    let v = Vector3::new(error.x, error.y, error.theta);
    let inv = p.try_inverse().expect("invertible");
    (v.transpose() * inv * v)[0]
}

#[test]
fn noise_free_straight_run_every_estimator_at_integration_level() {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &straight(1.5, 30.0), 0.0, None);
    for mut e in all(&cycab) {
        let err = run(e.as_mut(), &d);
        assert!(err.x.hypot(err.y) < 0.005, "{}: {err:?}", e.name());
        assert!(err.theta.abs() < 1e-4, "{}: {err:?}", e.name());
    }
}

#[test]
fn noise_free_turns_every_estimator_at_integration_level_where_its_model_holds() {
    // Cycab: the least-squares odometry inverts the model, so model-ekf and ekf are exact;
    // the seed's differential formula under-reads yaw by cos kφ (docs/kinematics.md).
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let segments = [
        seg(1.0, 0.0, phi),
        seg(2.0, 1.2, phi),
        seg(30.0, 1.2, phi),
        seg(2.0, 0.0, phi),
    ];
    let d = drive(&cycab, &segments, 0.0, None);
    // ekf's heading carries the quantization noise of the odometry's yaw, from which it
    // learns the gyro's bias (see below): a few mrad over half a minute.
    for mut e in all(&cycab).into_iter().skip(2) {
        let err = run(e.as_mut(), &d);
        assert!(err.x.hypot(err.y) < 0.01, "{}: {err:?}", e.name());
        assert!(err.theta.abs() < 5e-3, "{}: {err:?}", e.name());
    }
    // On a front-steered car with unsteered rear wheels the seed's formula is exact.
    let car = car();
    let segments = [
        seg(1.0, 0.0, 0.0),
        seg(2.0, 3.0, 0.1),
        seg(30.0, 3.0, 0.1),
        seg(2.0, 0.0, 0.0),
    ];
    let d = drive(&car, &segments, 0.0, None);
    // ekf learns its bias from odometry's quantized yaw (a 0.46 mm count on a 1.5 m
    // track): about 1e-4 rad/s of bias noise, 3 mrad over the 34 s turn.
    for mut e in all(&car) {
        let err = run(e.as_mut(), &d);
        assert!(err.x.hypot(err.y) < 0.02, "{}: {err:?}", e.name());
        assert!(err.theta.abs() < 5e-3, "{}: {err:?}", e.name());
    }
}

#[test]
fn seed_ekf_pose_is_the_odometry_pose_bit_for_bit() {
    let cycab = Vehicle::cycab();
    let phi = 10f64.to_radians();
    let d = drive(
        &cycab,
        &[seg(2.0, 1.0, phi), seg(10.0, 1.0, phi)],
        0.01,
        None,
    );
    let cal = Calibration::nominal(&cycab);
    let mut odo = OdometryEstimator::new(&cycab, Pose2::default()).expect("valid");
    let mut seed = SeedEkf::new(&cal, Pose2::default()).expect("valid");
    run(&mut odo, &d);
    run(&mut seed, &d);
    assert_eq!(odo.estimate().pose, seed.estimate().pose);
    // The gyro did reach the rate state.
    assert!(
        (seed.belief().x()[3] - 0.01 - odocab_model::motion(&cycab, 1.0, phi).twist.omega).abs()
            < 1e-3
    );
}

fn turn_with_fault(fault: common::Fault, speed: f64, phi: f64) -> (GyroEkf, Pose2) {
    let cycab = Vehicle::cycab();
    let segments = [
        seg(1.0, 0.0, 0.0),
        seg(3.0, speed, phi),
        seg(8.0, speed, phi),
        seg(3.0, 0.0, 0.0),
        seg(1.0, 0.0, 0.0),
    ];
    let d = drive(&cycab, &segments, 0.2f64.to_radians(), Some(fault));
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    let err = run(&mut ekf, &d);
    (ekf, err)
}

#[test]
fn gyro_dropout_falls_back_to_odometry_and_stays_consistent() {
    fn dropout(k: usize, f: &mut SensorFrame) {
        if (2500..4000).contains(&k) {
            f.gyro_v = f64::NAN;
        }
    }
    let (ekf, err) = turn_with_fault(dropout, 1.2, 15f64.to_radians());
    let d = ekf.diagnostics();
    assert!(d.fallback_frames >= 1499, "{d:?}");
    assert!(
        err.x.hypot(err.y) < 0.05 && err.theta.abs() < 0.01,
        "{err:?}"
    );
    assert!(nees(&ekf, err) < chi_square_quantile(3, 0.999).expect("valid"));
}

#[test]
fn gyro_saturation_is_detected_and_stays_consistent() {
    // 3 m/s at 22°: about 105 °/s of yaw, beyond the gyro's ±80 °/s.
    fn none(_: usize, _: &mut SensorFrame) {}
    let (ekf, err) = turn_with_fault(none, 3.0, 22f64.to_radians());
    let d = ekf.diagnostics();
    assert!(d.fallback_frames > 3000, "{d:?}");
    assert!(
        err.x.hypot(err.y) < 0.1 && err.theta.abs() < 0.02,
        "{err:?}"
    );
    assert!(nees(&ekf, err) < chi_square_quantile(3, 0.999).expect("valid"));
}

#[test]
fn encoder_glitch_is_gated() {
    fn glitch(k: usize, f: &mut SensorFrame) {
        if k == 3000 {
            let raw = f.encoders.get(WheelId::FrontLeft).flatten().unwrap_or(0);
            f.encoders
                .set(WheelId::FrontLeft, Some((raw + 400) % 65_536));
        }
    }
    let (ekf, err) = turn_with_fault(glitch, 1.2, 10f64.to_radians());
    assert!(
        ekf.diagnostics().speed_gated >= 2,
        "{:?}",
        ekf.diagnostics()
    );
    assert!(err.x.hypot(err.y) < 0.01, "{err:?}");
}

#[test]
fn gyro_bias_is_learnt_at_standstill_and_the_heading_held() {
    let cycab = Vehicle::cycab();
    let bias = 0.3f64.to_radians();
    let d = drive(&cycab, &[seg(5.0, 0.0, 0.0)], bias, None);
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    let err = run(&mut ekf, &d);
    let learnt = ekf.belief().x()[odocab_filter::gyro_ekf::BIAS];
    assert!(
        (learnt - bias).abs() < 0.01f64.to_radians(),
        "{}",
        learnt.to_degrees()
    );
    assert!(err.theta.abs() < 0.001f64.to_radians(), "{err:?}");
    assert!(ekf.diagnostics().still_frames > 2400);
}

#[test]
fn time_going_backwards_is_refused_without_changing_state() {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(1.0, 1.0, 0.1)], 0.0, None);
    for mut e in all(&cycab) {
        run(e.as_mut(), &d);
        let before = e.estimate();
        let mut old = d.frames[10];
        old.encoders = d.frames[d.frames.len() - 1].encoders;
        let result = e.update(&old, &d.commands[10]);
        assert!(
            matches!(result, Err(FilterError::TimeBackwards { .. })),
            "{}",
            e.name()
        );
        assert_eq!(e.estimate(), before, "{}", e.name());
    }
}

/// `model-ekf` considers odometry's yaw scale error (the tyres' scrub over a turn): its
/// heading variance grows with the turn as (σ_e·Θ)², not as a random walk, while its
/// estimate is the one it would make without (noise-free frames, 360° of turn).
#[test]
fn model_ekf_heading_variance_grows_with_the_turn() {
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let d = drive(
        &cycab,
        &[seg(1.0, 0.0, phi), seg(2.0, 1.2, phi), seg(30.0, 1.2, phi)],
        0.0,
        None,
    );
    let cal = Calibration::nominal(&cycab);
    let instant = ModelNoise {
        response_s: 0.002,
        ..ModelNoise::default()
    };
    let ignoring = ModelNoise {
        yaw_scale_sigma: 0.0,
        ..instant
    };
    let mut considering = ModelEkf::with_noise(&cal, Pose2::default(), instant).expect("valid");
    let mut plain = ModelEkf::with_noise(&cal, Pose2::default(), ignoring).expect("valid");
    run(&mut considering, &d);
    run(&mut plain, &d);
    let truth = d.truth.last().copied().unwrap_or_default();
    let turn = truth.theta.abs();
    assert!(turn > std::f64::consts::TAU, "{turn}");
    let (a, b) = (considering.estimate(), plain.estimate());
    assert_eq!(a.pose, b.pose);
    let (pa, pb) = (a.covariance.expect("P"), b.covariance.expect("P"));
    let added = pa[(2, 2)] - pb[(2, 2)];
    assert!(
        (added.sqrt() / (instant.yaw_scale_sigma * turn) - 1.0).abs() < 0.01,
        "{} vs {}",
        added.sqrt(),
        instant.yaw_scale_sigma * turn
    );
}

/// `ekf` learns the gyro's bias while it drives, from its yaw windows (odometry's turn
/// against the gyro's), with no stop to learn it at rest: turns both ways and
/// straights, so that the bias and the gyro's scale come apart.
#[test]
fn ekf_learns_the_gyro_bias_on_the_move_from_odometrys_yaw() {
    let cycab = Vehicle::cycab();
    let bias = 0.3f64.to_radians();
    let mut segments = vec![seg(1.0, 1.2, 0.0)];
    for _ in 0..3 {
        segments.extend([
            seg(8.0, 1.2, 0.0),
            seg(2.0, 1.2, 0.15),
            seg(10.0, 1.2, 0.15),
            seg(2.0, 1.2, 0.0),
            seg(8.0, 1.2, 0.0),
            seg(2.0, 1.2, -0.15),
            seg(10.0, 1.2, -0.15),
            seg(2.0, 1.2, 0.0),
        ]);
    }
    let d = drive(&cycab, &segments, bias, None);
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    run(&mut ekf, &d);
    assert_eq!(ekf.diagnostics().still_frames, 0, "never stopped");
    let learnt = ekf.belief().x()[odocab_filter::gyro_ekf::BIAS];
    assert!(
        (learnt - bias).abs() < 0.05 * bias,
        "{} °/s for {} °/s",
        learnt.to_degrees(),
        bias.to_degrees()
    );
}

/// The compass pulls a wrong start heading back, as far as its bias's prior lets it:
/// started 3° off (its start prior 5°) beside a compass known to 0.5°, `ekf` ends
/// within 0.3° of the truth; without the compass it keeps the 3°.
#[test]
fn the_compass_corrects_a_wrong_start_heading() {
    let cycab = Vehicle::cycab();
    let mut d = drive(&cycab, &straight(1.5, 20.0), 0.0, None);
    for (k, (frame, truth)) in d.frames.iter_mut().zip(&d.truth).enumerate() {
        if k % 50 == 0 {
            frame.compass_rad = Some(truth.theta);
        }
    }
    let mut cal = Calibration::nominal(&cycab);
    cal.start.heading_sigma_rad = 5f64.to_radians();
    let start = Pose2::new(0.0, 0.0, -3f64.to_radians());
    let end_heading = |use_compass: bool| {
        let settings = EkfSettings {
            mass_kg: 0.0,
            use_compass,
            compass_bias_sigma_rad: 0.5f64.to_radians(),
            ..EkfSettings::default()
        };
        let mut ekf = GyroEkf::with_settings(&cal, start, settings).expect("valid");
        run(&mut ekf, &d).theta.to_degrees().abs()
    };
    let (with, without) = (end_heading(true), end_heading(false));
    assert!(with < 0.3, "with the compass {with}°");
    assert!((without - 3.0).abs() < 0.05, "without {without}°");
}
