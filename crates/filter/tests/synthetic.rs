//! Every estimator on noise-free frames generated from the model (tests/common), and the
//! faults `ekf` must survive: a gyro dropout, a saturation episode, an encoder glitch, a
//! gyro bias to learn at standstill.

mod common;

use common::{drive, seg, straight, with_compass, Drive};
use nalgebra::Vector3;
use odocab_filter::{
    chi_square_quantile, Calibration, Ekf, EkfSettings, Estimator, FilterError, ModelEkf,
    ModelNoise, OdometryEstimator, SeedEkf, SeedNoise, StartPrior, WheelDeadReckoning,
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
fn rigid_ekf(cal: &Calibration) -> Ekf {
    let settings = EkfSettings {
        mass_kg: 0.0,
        ..EkfSettings::default()
    };
    Ekf::with_settings(cal, Pose2::default(), settings).expect("valid")
}

fn all(vehicle: &Vehicle) -> Vec<Box<dyn Estimator>> {
    // The synthetic gyro is the datasheet's line exactly: told so, as a rate table
    // would tell it (no unmodelled shape, the table's scale prior), not the
    // datasheet's uncertainty of an unknown unit.
    let cal = Calibration {
        gyro_nonlinearity_fs: 0.0,
        gyro_scale_sigma: odocab_filter::calibration::DEFAULT_GYRO_SCALE_SIGMA,
        ..Calibration::nominal(vehicle)
    };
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
        rear_axle_mean: false,
    })
    .expect("a valid car")
}

fn nees(e: &dyn Estimator, error: Pose2) -> f64 {
    let p = e.estimate().covariance.expect("a covariance");
    let v = Vector3::new(error.x, error.y, error.theta);
    let inv = p.try_inverse().expect("invertible");
    (v.transpose() * inv * v)[0]
}

/// The length of an exact-arc step from its chord and its turn: |Δs| = chord/sinc(Δθ/2).
fn arc_length(chord: f64, dtheta: f64) -> f64 {
    let half = dtheta / 2.0;
    let sinc = if half == 0.0 { 1.0 } else { half.sin() / half };
    chord / sinc
}

/// Position noise per metre: q_along along the unit direction (c, s), q_cross across it.
fn along_across(q_along: f64, q_cross: f64, c: f64, s: f64) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(
        q_along * c * c + q_cross * s * s,
        (q_along - q_cross) * s * c,
        (q_along - q_cross) * s * c,
        q_along * s * s + q_cross * c * c,
    )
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

fn turn_with_fault(fault: common::Fault, speed: f64, phi: f64) -> (Ekf, Pose2) {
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
    let learnt = ekf.belief().x()[odocab_filter::ekf::BIAS];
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
    let learnt = ekf.belief().x()[odocab_filter::ekf::BIAS];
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
    with_compass(&mut d, 50);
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
        let mut ekf = Ekf::with_settings(&cal, start, settings).expect("valid");
        run(&mut ekf, &d).theta.to_degrees().abs()
    };
    let (with, without) = (end_heading(true), end_heading(false));
    assert!(with < 0.3, "with the compass {with}°");
    assert!((without - 3.0).abs() < 0.05, "without {without}°");
}

/// The names the evaluation's registry and the replay tools look the estimators up by.
#[test]
fn every_estimator_answers_to_its_registry_name() {
    let cycab = Vehicle::cycab();
    let names: Vec<&str> = all(&cycab).iter().map(|e| e.name()).collect();
    assert_eq!(names, ["odometry", "seed-ekf", "model-ekf", "ekf"]);
    let cal = Calibration::nominal(&cycab);
    let oracle = Ekf::new(&cal, Pose2::default())
        .expect("valid")
        .named("ekf-oracle");
    assert_eq!(oracle.name(), "ekf-oracle");
    let wheels = WheelDeadReckoning::new(&cycab, Pose2::default()).expect("valid");
    assert_eq!(wheels.name(), "wheel-odometry");
}

/// Dead reckoning on every encoder inverts the frames' ideal rolling: it ends on the
/// true pose, turns included, and reports the last frame's time without a covariance.
#[test]
fn wheel_dead_reckoning_follows_the_true_path_through_a_turn() {
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let segments = [seg(1.0, 0.0, phi), seg(2.0, 1.2, phi), seg(10.0, 1.2, phi)];
    let d = drive(&cycab, &segments, 0.0, None);
    let start = Pose2::new(1.0, -2.0, 0.0);
    let mut wheels = WheelDeadReckoning::new(&cycab, start).expect("valid");
    for (f, c) in d.frames.iter().zip(&d.commands) {
        wheels.update(f, c).expect("a good frame");
    }
    let truth = d.truth.last().copied().unwrap_or_default();
    let travelled = wheels.estimate().pose.error_to(start);
    assert!(truth.theta > 1.0, "a real turn: {}", truth.theta);
    let err = Pose2::new(travelled.x, travelled.y, travelled.theta).error_to(truth);
    assert!(
        err.x.hypot(err.y) < 0.01 && err.theta.abs() < 5e-3,
        "{err:?}"
    );
    let estimate = wheels.estimate();
    assert_eq!(estimate.time, d.frames.last().expect("frames").time);
    assert_eq!(estimate.covariance, None);
    // Time going backwards is refused and moves nothing.
    let before = wheels.estimate();
    assert!(matches!(
        wheels.update(&d.frames[3], &d.commands[3]),
        Err(FilterError::TimeBackwards { .. })
    ));
    assert_eq!(wheels.estimate(), before);
}

/// `seed-ekf`'s process noise is the seed's (module docs): σ_x² = k_ss·|Δs cos(θ + Δθ/2)|,
/// σ_y² = k_ss·|Δs sin(θ + Δθ/2)|, σ_θ² = k_θs·|Δs| + k_θθ·|Δθ|. Its pose is the seed's
/// midpoint odometry, so each frame's Δs cos(θ + Δθ/2), Δs sin(θ + Δθ/2) and Δθ are the
/// pose's own steps (on the car, whose R does not slip sideways: β = 0). With the heading
/// known to 1e-9 rad and one constant at a time (no heading variance coupling into x
/// and y), each variance grows by its constant times the summed |steps| of a turn.
#[test]
fn seed_ekf_process_noise_grows_with_the_steps_along_each_axis_the_distance_and_the_turn() {
    let car = car();
    let turn = drive(&car, &[seg(2.0, 3.0, 0.1), seg(6.0, 3.0, 0.1)], 0.0, None);
    let mut cal = Calibration::nominal(&car);
    cal.start = StartPrior {
        heading_sigma_rad: 1e-9,
        ..StartPrior::SURVEYED
    };
    let only = |k_ss: f64, k_thetas: f64, k_thetatheta: f64| SeedNoise {
        k_ss,
        k_thetas,
        k_thetatheta,
        ..SeedNoise::default()
    };
    // Σ|Δx|, Σ|Δy|, Σ|Δs| and Σ|Δθ| of the pose's steps, and how much each variance of
    // (x, y, θ) grew.
    let grown = |noise: SeedNoise| {
        let mut seed = SeedEkf::with_noise(&cal, Pose2::default(), noise).expect("valid");
        let p0 = *seed.belief().p();
        let mut sums = [0.0; 4];
        for (f, c) in turn.frames.iter().zip(&turn.commands) {
            let before = seed.estimate().pose;
            seed.update(f, c).expect("a good frame");
            let after = seed.estimate().pose;
            let (dx, dy) = (after.x - before.x, after.y - before.y);
            sums[0] += dx.abs();
            sums[1] += dy.abs();
            sums[2] += dx.hypot(dy);
            sums[3] += (after.theta - before.theta).abs();
        }
        let p = seed.belief().p();
        (sums, [0, 1, 2].map(|i| p[(i, i)] - p0[(i, i)]))
    };
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();

    let (sums, grew) = grown(only(0.002, 0.0, 0.0));
    assert!(sums[0] > 10.0 && sums[1] > 1.0 && sums[3] > 0.5, "{sums:?}");
    assert!(
        close(grew[0], 0.002 * sums[0]),
        "{} vs {}",
        grew[0],
        sums[0]
    );
    assert!(
        close(grew[1], 0.002 * sums[1]),
        "{} vs {}",
        grew[1],
        sums[1]
    );
    let (sums, grew) = grown(only(0.0, 0.004, 0.0));
    assert!(
        close(grew[2], 0.004 * sums[2]),
        "{} vs {}",
        grew[2],
        sums[2]
    );
    let (sums, grew) = grown(only(0.0, 0.0, 0.003));
    assert!(
        close(grew[2], 0.003 * sums[3]),
        "{} vs {}",
        grew[2],
        sums[3]
    );
}

/// The rate state θ̇ random-walks by q_rate·dt per frame and the gyro measures it with
/// σ_g²: its variance is the scalar Kalman recursion P ← (P + q·dt)·R/(P + q·dt + R),
/// frame by frame from the prior 0.1 (nothing couples θ̇ to the pose).
#[test]
fn seed_ekf_rate_variance_follows_the_scalar_kalman_recursion() {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &straight(1.0, 1.0), 0.0, None);
    let noise = SeedNoise {
        q_rate: 2.0,
        ..SeedNoise::default()
    };
    let cal = Calibration::nominal(&cycab);
    let mut seed = SeedEkf::with_noise(&cal, Pose2::default(), noise).expect("valid");
    let r = noise.gyro_sigma_rad_s.powi(2);
    let mut p = 0.1;
    let mut last = None;
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let dt = last.map_or(0.0, |t: odocab_model::Time| (f.time - t).as_secs_f64());
        last = Some(f.time);
        seed.update(f, c).expect("a good frame");
        p += noise.q_rate * dt;
        p = p * r / (p + r);
        let got = seed.belief().p()[(3, 3)];
        assert!((got - p).abs() <= 1e-12 * p, "{got} vs {p}");
    }
}

/// At standstill `ekf` measures the gyro's white noise from the spread of its samples
/// and uses it once `noise_from_standstill_samples` of them are in; the configured value
/// before. The samples here alternate ±0.5 °/s about the bias: their spread is 0.5 °/s
/// (to n/(n − 1) over the ~2400 still frames).
#[test]
fn ekf_measures_the_gyros_white_noise_at_standstill() {
    fn jitter(k: usize, f: &mut SensorFrame) {
        let gyro = odocab_model::GyroCalibration::seed();
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        f.gyro_v += gyro.scale_v_per_rad_s * sign * 0.5f64.to_radians();
    }
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(5.0, 0.0, 0.0)], 0.0, Some(jitter));
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    let configured = EkfSettings::default().gyro_sigma_rad_s;
    let needed = EkfSettings::default().noise_from_standstill_samples as usize;
    let (before, after) = d.frames.split_at(needed);
    for (f, c) in before.iter().zip(&d.commands) {
        ekf.update(f, c).expect("a good frame");
    }
    // Not all of the first frames were still ones: too few samples yet.
    assert_eq!(ekf.gyro_sigma_rad_s(), configured);
    for (f, c) in after.iter().zip(&d.commands[needed..]) {
        ekf.update(f, c).expect("a good frame");
    }
    let measured = ekf.gyro_sigma_rad_s().to_degrees();
    assert!((measured - 0.5).abs() < 1e-3, "{measured} °/s");
}

/// `model-ekf` takes one odometry reading per frame once a frame has passed (a wheel's
/// travel needs two readings), all absorbed on noise-free frames; a frame at the same
/// time as the last one moves the counters but is no reading (no time has passed to
/// turn its travel into a speed).
#[test]
fn model_ekf_absorbs_one_odometry_reading_per_elapsed_frame() {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(2.0, 1.2, 0.1), seg(2.0, 1.2, 0.1)], 0.0, None);
    let instant = ModelNoise {
        response_s: 0.002,
        ..ModelNoise::default()
    };
    let cal = Calibration::nominal(&cycab);
    let mut model = ModelEkf::with_noise(&cal, Pose2::default(), instant).expect("valid");
    let half = d.frames.len() / 2;
    for (f, c) in d.frames[..half].iter().zip(&d.commands) {
        model.update(f, c).expect("a good frame");
    }
    let counts = model.counts();
    assert_eq!(
        (counts.accepted, counts.total()),
        (half as u64 - 1, half as u64 - 1)
    );
    let mut again = d.frames[half];
    again.time = d.frames[half - 1].time;
    model
        .update(&again, &d.commands[half])
        .expect("a good frame");
    assert_eq!(model.counts(), counts);
}

/// With neither a usable gyro nor a single encoder reading `ekf` is blind: the heading is
/// held and its variance grows by that of the unknown rate, blind_rate_var·dt² a frame
/// (nothing else reaches θ: no odometry, no compass).
#[test]
fn blind_frames_hold_the_heading_with_the_unknown_rates_variance() {
    fn blind(_: usize, f: &mut SensorFrame) {
        f.gyro_v = f64::NAN;
        for w in [
            WheelId::FrontLeft,
            WheelId::FrontRight,
            WheelId::RearLeft,
            WheelId::RearRight,
        ] {
            f.encoders.set(w, None);
        }
    }
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(1.0, 0.0, 0.0)], 0.0, Some(blind));
    let settings = EkfSettings {
        mass_kg: 0.0,
        ..EkfSettings::default()
    };
    let cal = Calibration::nominal(&cycab);
    let start = Pose2::new(0.0, 0.0, 0.3);
    let mut ekf = Ekf::with_settings(&cal, start, settings).expect("valid");
    let theta = odocab_filter::ekf::THETA;
    let p0 = ekf.belief().p()[(theta, theta)];
    run(&mut ekf, &d);
    // The first frame has no time update.
    let steps = d.frames.len() - 1;
    assert_eq!(ekf.diagnostics().blind_frames, steps as u64);
    assert_eq!(ekf.belief().x()[theta], 0.3);
    let dt = common::DT_NS as f64 * 1e-9;
    let expected = p0 + steps as f64 * settings.blind_rate_var * dt * dt;
    let got = ekf.belief().p()[(theta, theta)];
    assert!(
        (got - expected).abs() <= 1e-9 * expected,
        "{got} vs {expected}"
    );
}

/// A standstill whose gyro samples do not spread at all (noise-free frames: a flat,
/// stuck or coarsely quantized output) never makes `ekf` trust the gyro more than a
/// quarter of its configured noise (steps.rs, STILL_NOISE_FLOOR); with
/// `noise_from_standstill_samples` 0 the standstill never replaces it.
#[test]
fn a_flat_gyro_at_standstill_is_floored_and_a_zero_sample_count_never_measures() {
    let cycab = Vehicle::cycab();
    let cal = Calibration::nominal(&cycab);
    let configured = EkfSettings::default().gyro_sigma_rad_s;
    let flat = drive(&cycab, &[seg(5.0, 0.0, 0.0)], 0.0, None);
    let mut ekf = rigid_ekf(&cal);
    run(&mut ekf, &flat);
    assert!(
        (ekf.gyro_sigma_rad_s() - 0.25 * configured).abs() < 1e-15,
        "{}",
        ekf.gyro_sigma_rad_s()
    );

    fn jitter(k: usize, f: &mut SensorFrame) {
        let gyro = odocab_model::GyroCalibration::seed();
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        f.gyro_v += gyro.scale_v_per_rad_s * sign * 0.5f64.to_radians();
    }
    let noisy = drive(&cycab, &[seg(5.0, 0.0, 0.0)], 0.0, Some(jitter));
    let never = EkfSettings {
        mass_kg: 0.0,
        noise_from_standstill_samples: 0,
        ..EkfSettings::default()
    };
    let mut ekf = Ekf::with_settings(&cal, Pose2::default(), never).expect("valid");
    run(&mut ekf, &noisy);
    assert_eq!(ekf.gyro_sigma_rad_s(), configured);
}

/// Frames of a drive stripped of their encoder readings: `model-ekf` then runs on its
/// model alone (no odometry to correct it).
fn without_encoders(d: &mut Drive) {
    for f in &mut d.frames {
        for w in [
            WheelId::FrontLeft,
            WheelId::FrontRight,
            WheelId::RearLeft,
            WheelId::RearRight,
        ] {
            f.encoders.set(w, None);
        }
    }
}

/// Without odometry `model-ekf`'s yaw rate relaxes towards the commanded one with the
/// response time τ: ω_k = ω_c (1 − r^k), r = e^(−dt/τ), from rest, and the heading
/// integrates it, θ_N = Σ_{k<N} ω_k dt = ω_c dt (N − (1 − r^N)/(1 − r)).
#[test]
fn model_ekf_without_odometry_follows_the_command_with_the_response_time() {
    let cycab = Vehicle::cycab();
    let command = odocab_model::DriveCommand {
        front_speed_m_s: 1.2,
        steer_rad: 0.15,
    };
    let mut d = drive(&cycab, &[seg(0.4, 0.0, 0.0)], 0.0, None);
    without_encoders(&mut d);
    let noise = ModelNoise {
        response_s: 0.05,
        ..ModelNoise::default()
    };
    let cal = Calibration::nominal(&cycab);
    let mut model = ModelEkf::with_noise(&cal, Pose2::default(), noise).expect("valid");
    for f in &d.frames {
        model.update(f, &command).expect("a good frame");
    }
    let omega = odocab_model::motion(&cycab, 1.2, 0.15).twist.omega;
    let dt = common::DT_NS as f64 * 1e-9;
    let n = (d.frames.len() - 1) as f64;
    let r = (-dt / noise.response_s).exp();
    let expected = omega * dt * (n - (1.0 - r.powf(n)) / (1.0 - r));
    let theta = model.estimate().pose.theta;
    assert!(expected > 0.02, "a visible turn: {expected}");
    assert!(
        (theta - expected).abs() < 1e-9 * expected,
        "{theta} vs {expected}"
    );
    assert_eq!(model.counts().total(), 0, "no odometry, no update");
}

/// `model-ekf`'s position noise is q_along·|Δs| along the step's direction θ + β + Δθ/2
/// and q_cross·|Δs| across it. Without odometry nothing is updated and a position error
/// carries over unchanged, so the position covariance grows by exactly the sum of each
/// step's rotated diag(q_along, q_cross)·|Δs| over that of the same run without them.
/// The step's direction and length are those of the pose's own exact-arc step (its
/// chord, along θ + β + Δθ/2, is |Δs|·sinc(Δθ/2) long).
#[test]
fn model_ekf_position_noise_is_along_and_across_each_step() {
    let cycab = Vehicle::cycab();
    let command = odocab_model::DriveCommand {
        front_speed_m_s: 2.0,
        steer_rad: 0.2,
    };
    let mut d = drive(&cycab, &[seg(2.0, 0.0, 0.0)], 0.0, None);
    without_encoders(&mut d);
    let cal = Calibration::nominal(&cycab);
    let start = Pose2::new(0.0, 0.0, 0.4);
    let quiet = ModelNoise {
        q_along: 0.0,
        q_cross: 0.0,
        yaw_scale_sigma: 0.0,
        ..ModelNoise::default()
    };
    let (q_along, q_cross) = (2e-3, 5e-4);
    let noisy = ModelNoise {
        q_along,
        q_cross,
        ..quiet
    };
    let mut a = ModelEkf::with_noise(&cal, start, noisy).expect("valid");
    let mut b = ModelEkf::with_noise(&cal, start, quiet).expect("valid");
    let mut expected = nalgebra::Matrix2::<f64>::zeros();
    for f in &d.frames {
        let before = b.estimate().pose;
        a.update(f, &command).expect("a good frame");
        b.update(f, &command).expect("a good frame");
        let after = b.estimate().pose;
        let (dx, dy, dtheta) = (
            after.x - before.x,
            after.y - before.y,
            after.theta - before.theta,
        );
        let chord = dx.hypot(dy);
        if chord == 0.0 {
            continue;
        }
        expected +=
            along_across(q_along, q_cross, dx / chord, dy / chord) * arc_length(chord, dtheta);
    }
    assert_eq!(a.estimate().pose, b.estimate().pose);
    let turned = b.estimate().pose.theta - start.theta;
    assert!(turned > 0.3, "a real turn: {turned}");
    let (pa, pb) = (
        a.estimate().covariance.expect("P"),
        b.estimate().covariance.expect("P"),
    );
    let grew = (pa - pb).fixed_view::<2, 2>(0, 0).into_owned();
    assert!(
        (grew - expected).amax() < 1e-9 * expected.amax(),
        "{grew} vs {expected}"
    );
}

/// `model-ekf`'s speed and yaw rate random-walk by q_speed·dt and q_rate·dt a frame
/// and then relax by r = e^(−dt/τ) a frame, so an error δ that enters after step k
/// moves θ_N by δ·dt·(1 − r^(N−k))/(1 − r) (and, on a straight line along θ₀, the
/// position by as much along θ₀). Without odometry nothing is updated: against the same
/// run without the walks, the covariance grows by q·S, S = Σ_k dt·(dt·(1 − r^(N−k))/(1 − r))².
#[test]
fn model_ekf_speed_and_rate_walks_reach_the_pose_through_the_response() {
    let cycab = Vehicle::cycab();
    let command = odocab_model::DriveCommand {
        front_speed_m_s: 1.5,
        steer_rad: 0.0,
    };
    let mut d = drive(&cycab, &[seg(0.5, 0.0, 0.0)], 0.0, None);
    without_encoders(&mut d);
    let cal = Calibration::nominal(&cycab);
    let theta0 = 0.6;
    let start = Pose2::new(0.0, 0.0, theta0);
    let still = ModelNoise {
        response_s: 0.1,
        q_speed: 0.0,
        q_rate: 0.0,
        yaw_scale_sigma: 0.0,
        ..ModelNoise::default()
    };
    let covariance = |noise: ModelNoise| {
        let mut model = ModelEkf::with_noise(&cal, start, noise).expect("valid");
        for f in &d.frames {
            model.update(f, &command).expect("a good frame");
        }
        model.estimate().covariance.expect("P")
    };
    let dt = common::DT_NS as f64 * 1e-9;
    let n = d.frames.len() - 1;
    let r = (-dt / still.response_s).exp();
    let s: f64 = (1..=n)
        .map(|k| dt * (dt * (1.0 - r.powi((n - k) as i32)) / (1.0 - r)).powi(2))
        .sum();
    let base = covariance(still);
    let speed = covariance(ModelNoise {
        q_speed: 0.7,
        ..still
    }) - base;
    let (sin, cos) = theta0.sin_cos();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(close(speed[(0, 0)], 0.7 * s * cos * cos), "{speed}");
    assert!(close(speed[(1, 1)], 0.7 * s * sin * sin), "{speed}");
    assert!(close(speed[(0, 1)], 0.7 * s * sin * cos), "{speed}");
    assert_eq!(speed[(2, 2)], 0.0, "the speed does not turn");
    let rate = covariance(ModelNoise {
        q_rate: 0.3,
        ..still
    }) - base;
    assert!(
        close(rate[(2, 2)], 0.3 * s),
        "{} vs {}",
        rate[(2, 2)],
        0.3 * s
    );
}

/// At rest `ekf` reads odometry's speed every frame until `still_frames` (25) frames
/// without a count make a standstill; from then on every frame is a zero-velocity
/// reading and a gyro-bias reading (the gyro reads its bias at rest). 1 s at 500 Hz:
/// frame 0 has no time update, frames 1–24 are moving (24 speed readings; their 48 ms
/// fill no 100 ms yaw window), frames 25–500 are still (2 × 476 readings).
#[test]
fn ekf_at_rest_counts_one_speed_reading_a_frame_then_two_standstill_readings() {
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(1.0, 0.0, 0.0)], 0.0, None);
    assert_eq!(d.frames.len(), 501);
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    run(&mut ekf, &d);
    let diagnostics = ekf.diagnostics();
    assert_eq!(
        (diagnostics.gyro_frames, diagnostics.still_frames),
        (24, 476)
    );
    let counts = ekf.counts();
    assert_eq!(
        (counts.accepted, counts.total()),
        (24 + 2 * 476, 24 + 2 * 476)
    );
}

/// A steering sensor read through its calibration: readings r with φ = 2r + 0.05 give
/// `ekf` and `model-ekf` the estimates they make from φ itself.
#[test]
fn a_calibrated_steering_sensor_gives_the_estimates_of_a_true_one() {
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let d = drive(&cycab, &[seg(1.0, 0.0, phi), seg(4.0, 1.2, phi)], 0.0, None);
    let mut read = drive(&cycab, &[seg(1.0, 0.0, phi), seg(4.0, 1.2, phi)], 0.0, None);
    for f in &mut read.frames {
        f.steer_rad = (f.steer_rad - 0.05) / 2.0;
    }
    let cal = Calibration::nominal(&cycab);
    let mut through = cal.clone();
    through.steer = odocab_filter::SteerCalibration {
        gain: 2.0,
        offset_rad: 0.05,
    };
    let estimators = |cal: &Calibration| -> Vec<Box<dyn Estimator>> {
        vec![
            Box::new(rigid_ekf(cal)),
            Box::new(ModelEkf::new(cal, Pose2::default()).expect("valid")),
        ]
    };
    for (mut a, mut b) in estimators(&cal).into_iter().zip(estimators(&through)) {
        run(a.as_mut(), &d);
        run(b.as_mut(), &read);
        let err = b.estimate().pose.error_to(a.estimate().pose);
        assert!(
            err.x.hypot(err.y) < 1e-9 && err.theta.abs() < 1e-9,
            "{}: {err:?}",
            a.name()
        );
        assert!(a.estimate().pose.theta > 0.5, "{}: a turn", a.name());
    }
}

/// `ekf`'s position noise: q_along·|Δs| along the step's direction θ + β + Δθ/2 and
/// q_cross·|Δs| across it, plus q_turn·|Δθ|·β⁸ both ways (the scrub near full lock).
/// Nothing measures x or y, so these add to the position covariance and nothing else:
/// against a run without them the position block grows by exactly their sum, each
/// step's read off the time update's own exact-arc step (the prediction kept for a
/// smoother: its chord, along θ + β + Δθ/2, is |Δs|·sinc(Δθ/2) long; the slide model
/// off so that R travels along β).
#[test]
fn ekf_position_noise_is_along_and_across_each_step_and_grows_with_the_travel_angle() {
    let cycab = Vehicle::cycab();
    let phi = 20f64.to_radians();
    let d = drive(&cycab, &[seg(1.0, 0.0, phi), seg(4.0, 1.2, phi)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    let base = EkfSettings {
        mass_kg: 0.0,
        cornering_n_per_rad: 0.0,
        q_along: 0.0,
        q_cross: 0.0,
        q_turn: 0.0,
        ..EkfSettings::default()
    };
    let (q_along, q_cross, q_turn) = (2e-3, 5e-4, 3.0);
    let mut quiet = Ekf::with_settings(&cal, Pose2::default(), base)
        .expect("valid")
        .keeping_predictions();
    let mut straight_noise = Ekf::with_settings(
        &cal,
        Pose2::default(),
        EkfSettings {
            q_along,
            q_cross,
            ..base
        },
    )
    .expect("valid");
    let mut turn_noise =
        Ekf::with_settings(&cal, Pose2::default(), EkfSettings { q_turn, ..base }).expect("valid");
    let (mut expected, mut scrub) = (nalgebra::Matrix2::<f64>::zeros(), 0.0);
    let mut steer = d.frames[0].steer_rad;
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let before = quiet.estimate().pose;
        for e in [&mut quiet, &mut straight_noise, &mut turn_noise] {
            e.update(f, c).expect("a good frame");
        }
        let last_steer = std::mem::replace(&mut steer, f.steer_rad);
        let Some((predicted, _)) = quiet.take_prediction() else {
            continue;
        };
        let x = predicted.x();
        let after = Pose2::new(x[0], x[1], x[2]);
        let (dx, dy) = (after.x - before.x, after.y - before.y);
        let dtheta = odocab_model::wrap_angle(after.theta - before.theta);
        // The step's travel angle: the linkage's at the mean of the two readings.
        let phi = (f.steer_rad + last_steer) / 2.0;
        let beta = odocab_model::SteerGeometry::unset().at(&cycab, phi).beta;
        scrub += q_turn * dtheta.abs() * beta.powi(8);
        let chord = dx.hypot(dy);
        if chord == 0.0 {
            continue;
        }
        expected +=
            along_across(q_along, q_cross, dx / chord, dy / chord) * arc_length(chord, dtheta);
    }
    assert_eq!(quiet.estimate().pose, straight_noise.estimate().pose);
    assert_eq!(quiet.estimate().pose, turn_noise.estimate().pose);
    assert!(quiet.estimate().pose.theta > 1.0, "a real turn");
    let p0 = quiet.estimate().covariance.expect("P");
    let grew = |e: &Ekf| {
        let p = e.estimate().covariance.expect("P") - p0;
        p.fixed_view::<2, 2>(0, 0).into_owned()
    };
    let along = grew(&straight_noise);
    assert!(
        (along - expected).amax() < 1e-9 * expected.amax(),
        "{along} vs {expected}"
    );
    let turning = grew(&turn_noise);
    assert!(scrub > 1e-7, "β⁸ matters at 20° of steering: {scrub}");
    let round = nalgebra::Matrix2::identity() * scrub;
    assert!(
        (turning - round).amax() < 1e-9 * scrub,
        "{turning} vs {round}"
    );
}

/// The tyres' steady slide in a turn (R travelling at β + slide instead of β) adds
/// cross-track noise (σ·slide)²·L·|Δs| across the linkage's direction θ + β + Δθ/2:
/// against the same run with σ = 0 the position block grows by exactly its sum. The
/// slide is read off the time update's chord (along θ + β + slide + Δθ/2), β being the
/// linkage's at the mean of the step's two steering readings; it is the model's steady
/// slide at the step's speed and yaw rate, sign included.
#[test]
fn ekf_side_slip_noise_is_across_the_linkages_direction() {
    let cycab = Vehicle::cycab();
    let phi = 20f64.to_radians();
    let d = drive(&cycab, &[seg(1.0, 0.0, phi), seg(4.0, 2.0, phi)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    let certain = EkfSettings {
        slide_uncertainty: 0.0,
        ..EkfSettings::default()
    };
    let sigma = 0.3;
    let mut base = Ekf::with_settings(&cal, Pose2::default(), certain)
        .expect("valid")
        .keeping_predictions();
    let mut noisy = Ekf::with_settings(
        &cal,
        Pose2::default(),
        EkfSettings {
            slide_uncertainty: sigma,
            ..certain
        },
    )
    .expect("valid");
    let mut expected = nalgebra::Matrix2::<f64>::zeros();
    let (mut steer, mut largest) = (d.frames[0].steer_rad, 0.0f64);
    let slides =
        odocab_model::slip::SlideModel::new(&cycab, certain.mass_kg, certain.cornering_n_per_rad);
    let dt = common::DT_NS as f64 * 1e-9;
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let before = base.estimate().pose;
        base.update(f, c).expect("a good frame");
        noisy.update(f, c).expect("a good frame");
        let last_steer = std::mem::replace(&mut steer, f.steer_rad);
        let Some((predicted, _)) = base.take_prediction() else {
            continue;
        };
        let x = predicted.x();
        let (dx, dy) = (x[0] - before.x, x[1] - before.y);
        let chord = dx.hypot(dy);
        if chord < 1e-9 {
            continue;
        }
        let dtheta = odocab_model::wrap_angle(x[2] - before.theta);
        let half = dtheta / 2.0;
        let phi = (f.steer_rad + last_steer) / 2.0;
        let geometry = odocab_model::SteerGeometry::unset().at(&cycab, phi);
        let beta = geometry.beta;
        let direction = before.theta + beta + half;
        let slide = odocab_model::wrap_angle(dy.atan2(dx) - direction);
        largest = largest.max(slide.abs());
        let ds = arc_length(chord, dtheta);
        // R slides the way the model's steady slide says, at this step's speed and rate.
        let modelled = slides.slide(&geometry, ds * beta.cos() / dt, dtheta / dt);
        assert!(
            (slide - modelled).abs() <= 1e-9 + 1e-6 * modelled.abs(),
            "{slide} vs {modelled}"
        );
        let across = (sigma * slide).powi(2) * certain.slide_length_m * ds;
        let (s, c) = direction.sin_cos();
        expected += nalgebra::Matrix2::new(s * s, -s * c, -s * c, c * c) * across;
    }
    assert_eq!(base.estimate().pose, noisy.estimate().pose);
    assert!(largest > 1e-3, "the tyres do slide: {largest}");
    let p = noisy.estimate().covariance.expect("P") - base.estimate().covariance.expect("P");
    let grew = p.fixed_view::<2, 2>(0, 0).into_owned();
    assert!(
        (grew - expected).amax() < 1e-6 * expected.amax(),
        "{grew} vs {expected}"
    );
}

/// On noise-free frames nothing is inconsistent: through a turn `ekf` refuses no
/// odometry speed, no yaw window and no compass reading (they would be counted), and it
/// does compare yaw windows (about one per 0.1 s beside the per-frame speed readings).
/// A compass reading 90° off is refused, counted once, and leaves the heading alone.
#[test]
fn ekf_refuses_nothing_on_noise_free_frames_and_counts_what_it_refuses() {
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let mut d = drive(&cycab, &[seg(2.0, 1.2, phi), seg(3.0, 1.2, phi)], 0.0, None);
    with_compass(&mut d, 50);
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    run(&mut ekf, &d);
    let diagnostics = ekf.diagnostics();
    assert_eq!(
        (
            diagnostics.speed_gated,
            diagnostics.yaw_gated,
            diagnostics.compass_gated
        ),
        (0, 0, 0)
    );
    let counts = ekf.counts();
    assert_eq!(counts.gated, 0);
    let frames = d.frames.len() as u64;
    assert!(counts.accepted > frames + frames / 60, "{counts:?}");

    let last = *d.frames.last().expect("frames");
    let mut off = last;
    off.time = last.time + odocab_model::Duration::from_secs_f64(0.002);
    off.compass_rad = Some(odocab_model::wrap_angle(
        d.truth.last().expect("truth").theta + std::f64::consts::FRAC_PI_2,
    ));
    let before = ekf.estimate().pose.theta;
    ekf.update(&off, d.commands.last().expect("commands"))
        .expect("a good frame");
    assert_eq!(ekf.diagnostics().compass_gated, 1);
    assert!((ekf.estimate().pose.theta - before).abs() < 0.01);
}

/// The variances of odometry's (Δs, Δθ) from the counters alone: one wheel's travel is
/// the difference of two floored counts (variance 2·count²/12, count = r·rad_per_count,
/// its mean over the encoder wheels d), Δs the mean over the n encoder wheels (d/n), Δθ
/// the least-squares fit at φ = 0 (d/Σy²).
fn quantization_variances(vehicle: &Vehicle) -> (f64, f64) {
    let q = vehicle.encoder().rad_per_count();
    let encoders: Vec<_> = vehicle.wheels().iter().filter(|w| w.has_encoder).collect();
    let n = encoders.len() as f64;
    let var_d = 2.0 * q * q * encoders.iter().map(|w| w.radius_m.powi(2)).sum::<f64>() / n / 12.0;
    let sum_y2 = encoders.iter().map(|w| w.y_m.powi(2)).sum::<f64>();
    (var_d / n, var_d / sum_y2)
}

/// At rest the speed state is measured every frame, by odometry's speed (variance: the
/// encoders' quantization over dt², the speed being 0) until the standstill and by the
/// zero-velocity update (zupt_sigma²) after, and random-walks by q_speed·dt between;
/// the bias is measured by the gyro at standstill (its configured σ², too few samples
/// in a second to measure it) and random-walks by bias_walk²·dt. Nothing correlates
/// either with what else is measured, so each variance follows the scalar Kalman
/// recursion P ← P + q·dt, P ← P·R/(P + R); the gyro's scale, which nothing measures
/// without a turn, only random-walks.
#[test]
fn ekf_speed_bias_and_gyro_scale_variances_at_rest_follow_their_scalar_recursions() {
    use odocab_filter::ekf::{BIAS, GYRO_SCALE, SPEED};
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(1.0, 0.0, 0.0)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    let s = EkfSettings {
        mass_kg: 0.0,
        q_speed: 0.3,
        bias_walk_rad_s_sqrt_s: 0.01,
        gyro_scale_walk_per_sqrt_s: 0.02,
        ..EkfSettings::default()
    };
    let mut ekf = Ekf::with_settings(&cal, Pose2::default(), s).expect("valid");
    let travel = quantization_variances(&cycab).0;
    let dt = common::DT_NS as f64 * 1e-9;
    let (mut p_speed, mut p_bias) = (1e-4, cal.gyro_bias_sigma_rad_s.powi(2));
    let mut p_gyro_scale = cal.gyro_scale_sigma.powi(2);
    let kalman = |p: f64, r: f64| p * r / (p + r);
    for (k, (f, c)) in d.frames.iter().zip(&d.commands).enumerate() {
        ekf.update(f, c).expect("a good frame");
        if k == 0 {
            continue;
        }
        p_speed += s.q_speed * dt;
        p_bias += s.bias_walk_rad_s_sqrt_s.powi(2) * dt;
        // No turn, no yaw window: nothing measures the gyro's scale, which only walks.
        p_gyro_scale += s.gyro_scale_walk_per_sqrt_s.powi(2) * dt;
        if k < s.still_frames as usize {
            p_speed = kalman(p_speed, travel / (dt * dt));
        } else {
            p_speed = kalman(p_speed, s.zupt_sigma_m_s.powi(2));
            p_bias = kalman(p_bias, s.gyro_sigma_rad_s.powi(2));
        }
        let p = ekf.belief().p();
        assert!(
            (p[(SPEED, SPEED)] - p_speed).abs() <= 1e-9 * p_speed,
            "frame {k}: speed {} vs {p_speed}",
            p[(SPEED, SPEED)]
        );
        assert!(
            (p[(BIAS, BIAS)] - p_bias).abs() <= 1e-9 * p_bias,
            "frame {k}: bias {} vs {p_bias}",
            p[(BIAS, BIAS)]
        );
        let got = p[(GYRO_SCALE, GYRO_SCALE)];
        assert!(
            (got - p_gyro_scale).abs() <= 1e-9 * p_gyro_scale,
            "frame {k}: gyro scale {got} vs {p_gyro_scale}"
        );
    }
}

/// The compass measures θ + b_c: a compass reading 3° more than the true heading, beside
/// a start heading known to 0.01°, teaches `ekf` a compass bias of 3° and leaves its
/// heading on the truth.
#[test]
fn ekf_learns_a_compass_bias_beside_a_known_heading() {
    let cycab = Vehicle::cycab();
    let bias = 3f64.to_radians();
    let mut d = drive(&cycab, &straight(1.5, 20.0), 0.0, None);
    for (k, (frame, truth)) in d.frames.iter_mut().zip(&d.truth).enumerate() {
        if k % 50 == 0 {
            frame.compass_rad = Some(truth.theta + bias);
        }
    }
    let mut cal = Calibration::nominal(&cycab);
    cal.start = odocab_filter::StartPrior::SURVEYED;
    let mut ekf = rigid_ekf(&cal);
    let err = run(&mut ekf, &d);
    let learnt = ekf.belief().x()[odocab_filter::ekf::COMPASS_BIAS];
    assert!(
        (learnt - bias).abs() < 0.1f64.to_radians(),
        "{}°",
        learnt.to_degrees()
    );
    assert!(err.theta.abs() < 0.1f64.to_radians(), "{err:?}");
}

/// Moving, odometry's speed noise is the quantization's over dt² plus the wheels' slip,
/// (slip_rel·u)² at the speed u read before the frame: the speed variance follows the
/// scalar recursion with that R (yaw windows measure other states, and nothing
/// correlates them with the speed).
#[test]
fn ekf_speed_variance_on_the_move_adds_the_slip_of_the_speed() {
    use odocab_filter::ekf::SPEED;
    let cycab = Vehicle::cycab();
    let d = drive(&cycab, &[seg(1.0, 2.0, 0.0), seg(2.0, 2.0, 0.0)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    let s = EkfSettings {
        mass_kg: 0.0,
        slip_rel: 0.05,
        ..EkfSettings::default()
    };
    let mut ekf = Ekf::with_settings(&cal, Pose2::default(), s).expect("valid");
    let travel = quantization_variances(&cycab).0;
    let dt = common::DT_NS as f64 * 1e-9;
    let mut p_speed = 1e-4;
    for (k, (f, c)) in d.frames.iter().zip(&d.commands).enumerate() {
        let u = ekf.belief().x()[SPEED];
        ekf.update(f, c).expect("a good frame");
        if k == 0 {
            continue;
        }
        p_speed += s.q_speed * dt;
        let r = travel / (dt * dt) + (s.slip_rel * u).powi(2);
        p_speed = p_speed * r / (p_speed + r);
        let got = ekf.belief().p()[(SPEED, SPEED)];
        assert!(
            (got - p_speed).abs() <= 1e-9 * p_speed,
            "frame {k}: {got} vs {p_speed}"
        );
    }
    assert_eq!(ekf.diagnostics().still_frames, 0);
    assert!(ekf.belief().x()[SPEED] > 1.9, "moving");
}

/// A one-off yaw glitch of odometry (left wheels jump forward, right wheels back: the
/// distance unchanged) is refused by the yaw window's gate and counted, while the speed
/// readings are not disturbed.
#[test]
fn an_odometry_yaw_glitch_is_gated_in_its_yaw_window() {
    fn twist(k: usize, f: &mut SensorFrame) {
        if k >= 3000 {
            for (w, jump) in [
                (WheelId::FrontLeft, 200),
                (WheelId::RearLeft, 200),
                (WheelId::FrontRight, 65_536 - 200),
                (WheelId::RearRight, 65_536 - 200),
            ] {
                let raw = f.encoders.get(w).flatten().unwrap_or(0);
                f.encoders.set(w, Some((raw + jump) % 65_536));
            }
        }
    }
    // Straight: the steering does not mix the wheels' jumps into the distance.
    let (ekf, _) = turn_with_fault(twist, 1.2, 0.0);
    let d = ekf.diagnostics();
    assert!(d.yaw_gated >= 1, "{d:?}");
    assert_eq!(d.speed_gated, 0, "{d:?}");
}

/// Unequal wheel radii make odometry turn by c per metre on a straight line: `ekf`
/// learns that yaw bias per metre from its yaw windows (the gyro reads no turn). The
/// reference c is what dead reckoning on every encoder turns per metre on the same
/// frames.
#[test]
fn ekf_learns_odometrys_yaw_bias_per_metre_from_unequal_radii() {
    let cycab = Vehicle::cycab();
    let mut radii = cycab.per_wheel(|w| w.radius_m);
    for w in [WheelId::FrontLeft, WheelId::RearLeft] {
        let r = radii.get(w).expect("a wheel");
        radii.set(w, r * 1.002);
    }
    let truth_vehicle = odocab_filter::with_wheel_radii(&cycab, &radii).expect("valid");
    let d = drive(&truth_vehicle, &straight(1.5, 40.0), 0.0, None);
    let mut wheels = WheelDeadReckoning::new(&cycab, Pose2::default()).expect("valid");
    run(&mut wheels, &d);
    let truth = d.truth.last().copied().unwrap_or_default();
    let c = wheels.estimate().pose.theta / truth.x;
    assert!(c.abs() > 1e-3, "odometry does turn: {c} rad/m");
    let mut ekf = rigid_ekf(&Calibration::nominal(&cycab));
    run(&mut ekf, &d);
    let learnt = ekf.belief().x()[odocab_filter::ekf::CURVATURE];
    assert!((learnt - c).abs() < 0.1 * c.abs(), "{learnt} vs {c} rad/m");
}

/// Without a gyro `ekf` turns by odometry's Δθ (less its yaw bias, over its scale) with
/// odometry's heading noise: the quantization's, q_yaw_per_m·|Δs| and
/// fallback_q_per_rad·|Δθ|. With the gyro lost from the start nothing measures θ, so
/// against a run without the last two the heading variance grows by exactly
/// q_yaw_per_m·Σ|Δs| + fallback_q_per_rad·Σ|Δθ|: Δθ each time update's own, Δs each
/// frame's least-squares odometry (what dead reckoning on every encoder integrates, its
/// chord |Δs|·sinc(Δθ/2) long).
#[test]
fn ekf_without_a_gyro_has_odometrys_heading_noise() {
    fn lost(_: usize, f: &mut SensorFrame) {
        f.gyro_v = f64::NAN;
    }
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let d = drive(
        &cycab,
        &[seg(2.0, 1.2, phi), seg(3.0, 1.2, phi)],
        0.0,
        Some(lost),
    );
    let cal = Calibration::nominal(&cycab);
    let base = EkfSettings {
        mass_kg: 0.0,
        fallback_q_per_rad: 0.0,
        q_yaw_per_m: 0.0,
        ..EkfSettings::default()
    };
    let (per_rad, per_m) = (2e-3, 3e-5);
    let build = |s: EkfSettings| Ekf::with_settings(&cal, Pose2::default(), s).expect("ok");
    let mut quiet = build(base).keeping_predictions();
    let mut turning = build(EkfSettings {
        fallback_q_per_rad: per_rad,
        ..base
    });
    let mut rolling = build(EkfSettings {
        q_yaw_per_m: per_m,
        ..base
    });
    let mut wheels = WheelDeadReckoning::new(&cycab, Pose2::default()).expect("valid");
    let (mut turned, mut rolled) = (0.0, 0.0);
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let before = quiet.estimate().pose.theta;
        let odometry = wheels.estimate().pose;
        for e in [&mut quiet, &mut turning, &mut rolling] {
            e.update(f, c).expect("a good frame");
        }
        wheels.update(f, c).expect("a good frame");
        if let Some((predicted, _)) = quiet.take_prediction() {
            turned += odocab_model::wrap_angle(predicted.x()[2] - before).abs();
        }
        let after = wheels.estimate().pose;
        rolled += arc_length(
            (after.x - odometry.x).hypot(after.y - odometry.y),
            odocab_model::wrap_angle(after.theta - odometry.theta),
        );
    }
    let diagnostics = quiet.diagnostics();
    assert_eq!(diagnostics.still_frames, 0);
    assert_eq!(diagnostics.fallback_frames, d.frames.len() as u64 - 1);
    assert!(turned > 1.0 && rolled > 4.0, "{turned} rad, {rolled} m");
    let theta = |e: &Ekf| e.estimate().covariance.expect("P")[(2, 2)];
    let p0 = theta(&quiet);
    let grew = theta(&turning) - p0;
    assert!(
        (grew - per_rad * turned).abs() < 1e-9 * grew,
        "{grew} vs {}",
        per_rad * turned
    );
    let grew = theta(&rolling) - p0;
    assert!(
        (grew - per_m * rolled).abs() < 1e-9 * grew,
        "{grew} vs {}",
        per_m * rolled
    );
}

/// A yaw window is the Kalman update of odometry's turn over it against the gyro's
/// (module docs): z = Σ Δθ_odo, h = (1 + k)·(∫ω̄_g − b·T)/(1 + g) + c·S, with variance
/// quantization + q_yaw_per_m·|S| + (scrub_rel·Δθ_odo·(1 + (β/β_s)⁴))² + σ_g²·(T/n)·T,
/// taken after the frame's speed reading. Replayed from the frame's prediction and
/// the window's sums (the gyro's mean rates; odometry's steps as dead reckoning on every
/// encoder integrates them; β the linkage's), each window's update is the filter's.
#[test]
fn ekf_yaw_window_is_the_kalman_update_of_odometrys_turn_against_the_gyros() {
    use nalgebra::{SMatrix, SVector};
    use odocab_filter::ekf::{BIAS, CURVATURE, GYRO_SCALE, SCALE, SPEED, STATES};
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let d = drive(&cycab, &[seg(2.0, 1.2, phi), seg(2.0, 1.2, phi)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    let s = EkfSettings {
        mass_kg: 0.0,
        ..EkfSettings::default()
    };
    let mut ekf = Ekf::with_settings(&cal, Pose2::default(), s)
        .expect("valid")
        .keeping_predictions();
    let mut wheels = WheelDeadReckoning::new(&cycab, Pose2::default()).expect("valid");
    let gyro = odocab_model::GyroCalibration::seed();
    let (var_s, var_theta) = quantization_variances(&cycab);
    let dt = common::DT_NS as f64 * 1e-9;
    let mut sums = (0.0, 0.0, 0.0, 0.0, 0u32, 0.0f64);
    let (mut last_rate, mut last_steer) = (None::<f64>, d.frames[0].steer_rad);
    let (mut closed, mut checked) = (0, 0);
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let accepted = ekf.counts().accepted;
        let odometry = wheels.estimate().pose;
        ekf.update(f, c).expect("a good frame");
        wheels.update(f, c).expect("a good frame");
        let rate = gyro.rate_rad_s(f.gyro_v);
        let mean_rate = last_rate.map_or(rate, |last| (last + rate) / 2.0);
        last_rate = Some(rate);
        let phi = (f.steer_rad + last_steer) / 2.0;
        last_steer = f.steer_rad;
        let Some((predicted, _)) = ekf.take_prediction() else {
            continue;
        };
        let after = wheels.estimate().pose;
        let dtheta = odocab_model::wrap_angle(after.theta - odometry.theta);
        let ds = arc_length((after.x - odometry.x).hypot(after.y - odometry.y), dtheta);
        let beta = odocab_model::SteerGeometry::unset().at(&cycab, phi).beta;
        sums.0 += mean_rate * dt;
        sums.1 += dtheta;
        sums.2 += ds;
        sums.3 += dt;
        sums.4 += 1;
        sums.5 = sums.5.max(beta.abs());
        if ekf.counts().accepted - accepted != 2 {
            continue;
        }
        // The window closed on this frame: its speed reading, then its yaw reading.
        let (gyro_rad, odometry_rad, distance, duration, frames, beta_max) =
            std::mem::take(&mut sums);
        closed += 1;
        if closed <= 3 {
            continue; // the first windows may have been cut short by the start
        }
        let (mut x, mut p) = (*predicted.x(), *predicted.p());
        let r = var_s / (dt * dt) + (s.slip_rel * x[SPEED]).powi(2);
        let k = p.column(SPEED) / (p[(SPEED, SPEED)] + r);
        x += k * (ds / dt - x[SPEED]);
        p -= k * p.row(SPEED);
        let (gyro_scale, odometry_scale) = (1.0 / (1.0 + x[GYRO_SCALE]), 1.0 + x[SCALE]);
        let turn = (gyro_rad - x[BIAS] * duration) * gyro_scale;
        let mut h = SMatrix::<f64, 1, STATES>::zeros();
        h[BIAS] = -odometry_scale * duration * gyro_scale;
        h[SCALE] = turn;
        h[CURVATURE] = distance;
        h[GYRO_SCALE] = -odometry_scale * turn * gyro_scale;
        let scrub = 1.0 + (beta_max / s.scrub_beta_rad).powi(4);
        let r = var_theta
            + s.q_yaw_per_m * distance.abs()
            + (s.scrub_rel * odometry_rad * scrub).powi(2)
            + s.gyro_sigma_rad_s.powi(2) * (duration / f64::from(frames)) * duration;
        let ph: SVector<f64, STATES> = p * h.transpose();
        let gain = ph / ((h * ph)[0] + r);
        let innovation = odometry_rad - (odometry_scale * turn + x[CURVATURE] * distance);
        x += gain * innovation;
        p -= gain * ph.transpose();
        let (got_x, got_p) = (ekf.belief().x(), ekf.belief().p());
        for i in [BIAS, SCALE, CURVATURE, GYRO_SCALE] {
            assert!(
                (got_x[i] - x[i]).abs() <= 1e-9 * x[i].abs() + 1e-15,
                "window {closed}: x{i} {} vs {}",
                got_x[i],
                x[i]
            );
            for j in [BIAS, SCALE, CURVATURE, GYRO_SCALE] {
                assert!(
                    (got_p[(i, j)] - p[(i, j)]).abs() <= 1e-7 * p[(i, i)].max(p[(j, j)]),
                    "window {closed}: P{i}{j} {} vs {}",
                    got_p[(i, j)],
                    p[(i, j)]
                );
            }
        }
        checked += 1;
    }
    assert!(checked >= 30, "{checked} windows checked");
}

/// `model-ekf`'s (v, ω) block follows its own 2×2 Riccati recursion: nothing in the pose
/// reaches it (F's rows 3 and 4 are 1 − α on the diagonal, α = 1 − e^(−dt/τ); Q adds
/// q_speed·dt and q_rate·dt), and odometry measures (v, ω) directly with noise
/// quantization/dt² + (slip_rel·v)² and quantization/dt² + (scrub_rel·ω)², v and ω the
/// predicted ones (relaxed by α towards the command's motion). Replayed from the
/// belief before each frame, every frame's (v, ω) covariance is the filter's.
#[test]
fn model_ekf_odometry_noise_adds_the_slip_of_the_speed_and_the_scrub_of_the_yaw_rate() {
    use nalgebra::{Matrix2, Vector2};
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let d = drive(&cycab, &[seg(1.0, 1.2, phi), seg(3.0, 1.2, phi)], 0.0, None);
    let cal = Calibration::nominal(&cycab);
    // Slip and scrub well above the counters' quantization, so that both count.
    let noise = ModelNoise {
        slip_rel: 0.2,
        scrub_rel: 0.3,
        ..ModelNoise::default()
    };
    let mut model = ModelEkf::with_noise(&cal, Pose2::default(), noise).expect("valid");
    let (var_s, var_theta) = quantization_variances(&cycab);
    let (mut checked, mut slip_share, mut scrub_share) = (0, 0.0f64, 0.0f64);
    let mut last = None::<odocab_model::Time>;
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let before = *model.belief();
        let accepted = model.counts().accepted;
        model.update(f, c).expect("a good frame");
        let dt = last.map_or(0.0, |t| (f.time - t).as_secs_f64());
        last = Some(f.time);
        if model.counts().accepted - accepted != 1 {
            continue;
        }
        let alpha = 1.0 - (-dt / noise.response_s).exp();
        let target = odocab_model::motion(&cycab, c.front_speed_m_s, c.steer_rad);
        let x = before.x();
        let v = x[3] + alpha * (target.rear_speed - x[3]);
        let w = x[4] + alpha * (target.twist.omega - x[4]);
        let p = before.p().fixed_view::<2, 2>(3, 3) * (1.0 - alpha).powi(2)
            + Matrix2::from_diagonal(&Vector2::new(noise.q_speed, noise.q_rate)) * dt;
        let slip = (noise.slip_rel * v).powi(2);
        let scrub = (noise.scrub_rel * w).powi(2);
        let r = Matrix2::from_diagonal(&Vector2::new(
            var_s / (dt * dt) + slip,
            var_theta / (dt * dt) + scrub,
        ));
        let gain = p * (p + r).try_inverse().expect("positive");
        let expected = p - gain * p;
        let got = model.belief().p().fixed_view::<2, 2>(3, 3).into_owned();
        assert!(
            (got - expected).amax() <= 1e-9 * expected.amax(),
            "frame {:?}: {got} vs {expected}",
            f.time
        );
        slip_share = slip_share.max(slip / r[(0, 0)]);
        scrub_share = scrub_share.max(scrub / r[(1, 1)]);
        checked += 1;
    }
    assert!(checked > 1500, "{checked} frames checked");
    assert!(
        slip_share > 0.5 && scrub_share > 0.5,
        "the slip ({slip_share}) and the scrub ({scrub_share}) dominate the noise"
    );
}

/// `ekf`'s time update turns the heading by the gyro's rate over its scale, (ω_g −
/// b)·dt/(1 + g), and adds the gyro's white noise through the same scale: Q_θθ =
/// (σ_g·dt/(1 + g))². Read off each kept prediction (P⁻_θθ − F_θ·P·F_θᵀ, F_θ the
/// prediction's heading row) on a drive whose gyro reads 5 % high, so that g is learnt
/// well away from 0.
#[test]
fn ekf_gyro_heading_noise_is_the_white_noise_through_the_gyros_scale() {
    use odocab_filter::ekf::GYRO_SCALE;
    fn reads_high(_: usize, f: &mut SensorFrame) {
        let gyro = odocab_model::GyroCalibration::seed();
        f.gyro_v = gyro.zero_rate_v + (f.gyro_v - gyro.zero_rate_v) * 1.05;
    }
    let cycab = Vehicle::cycab();
    let phi = 13f64.to_radians();
    let turns = [seg(2.0, 1.2, phi), seg(30.0, 1.2, phi)];
    let d = drive(&cycab, &turns, 0.0, Some(reads_high));
    let cal = Calibration::nominal(&cycab);
    let mut ekf = Ekf::new(&cal, Pose2::default())
        .expect("valid")
        .keeping_predictions();
    let dt = common::DT_NS as f64 * 1e-9;
    let (mut checked, mut largest_g) = (0, 0.0f64);
    for (f, c) in d.frames.iter().zip(&d.commands) {
        let before = *ekf.belief();
        let sigma = ekf.gyro_sigma_rad_s();
        ekf.update(f, c).expect("a good frame");
        let Some((predicted, rows)) = ekf.take_prediction() else {
            continue;
        };
        let heading_row = rows.row(2);
        let propagated = (heading_row * before.p() * heading_row.transpose())[0];
        let q_theta = predicted.p()[(2, 2)] - propagated;
        if f.steer_rad < phi {
            continue; // the ramp: the gyro's rate still small
        }
        let g = before.x()[GYRO_SCALE];
        let expected = (sigma * dt / (1.0 + g)).powi(2);
        assert!(
            (q_theta - expected).abs() <= 1e-6 * expected,
            "frame {:?}: Q_θθ {q_theta:e} vs {expected:e} (g = {g})",
            f.time
        );
        largest_g = largest_g.max(g.abs());
        checked += 1;
    }
    assert!(checked > 10_000, "{checked} frames checked");
    assert!(largest_g > 0.01, "g learnt: {largest_g}");
}
