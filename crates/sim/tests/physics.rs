//! Physics sanity: straight stays straight, an ideal linkage barely slips, the Cycab's
//! linkage scrubs, limits hold, reversing, standstill and crawling are clean. (The
//! odometry side of these checks lives in odocab-eval's tests.)

mod common;

use common::{cycab_with_ackermann, drive, quiet};
use odocab_model::{DriveCommand, Vehicle, WheelLaw};
use odocab_sim::{scenario, ScriptBuilder, SimSettings, Simulator};

#[test]
fn no_steering_drives_straight() {
    let vehicle = Vehicle::cycab();
    let script = scenario("straight50")
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let sim = drive(&vehicle, &quiet(), WheelLaw::Separate, 1, &script, |_| {});
    let end = sim.truth().pose;
    assert!(end.y.abs() < 1e-6, "y {}", end.y);
    assert!(end.theta.abs() < 1e-7, "θ {}", end.theta);
    assert!((end.x - 50.0).abs() < 1.0, "x {}", end.x);
}

/// Largest |slip angle| of any wheel while cruising on circles50.
fn max_slip_angle(vehicle: &Vehicle) -> f64 {
    let script = scenario("circles50")
        .and_then(|s| s.script(vehicle))
        .expect("script");
    let mut worst: f64 = 0.0;
    drive(vehicle, &quiet(), WheelLaw::Separate, 1, &script, |sim| {
        let t = sim.frame().time.as_secs_f64();
        if (10.0..30.0).contains(&t) {
            for w in sim.wheels() {
                worst = worst.max(w.slip_angle.abs());
            }
        }
    });
    worst
}

#[test]
fn the_cycab_linkage_scrubs_sideways_in_a_turn() {
    let ideal = max_slip_angle(&cycab_with_ackermann(1.0));
    let cycab = max_slip_angle(&cycab_with_ackermann(0.5));
    assert!(
        ideal.to_degrees() < 0.5,
        "ideal linkage {}°",
        ideal.to_degrees()
    );
    assert!(cycab > 2.0 * ideal, "cycab {cycab} vs ideal {ideal}");
    assert!(
        cycab.to_degrees() > 0.5,
        "cycab linkage {}°",
        cycab.to_degrees()
    );
}

#[test]
fn torque_power_and_speed_limits_hold() {
    let vehicle = Vehicle::cycab();
    let c = SimSettings::default();
    let script = scenario("mixed")
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let (mut torque, mut power, mut speed): (f64, f64, f64) = (0.0, 0.0, 0.0);
    drive(&vehicle, &c, WheelLaw::Uniform, 2, &script, |sim| {
        for w in sim.wheels() {
            torque = torque.max(w.torque.abs());
            power = power.max((w.torque * w.spin).abs());
        }
        speed = speed.max(sim.truth().twist.vx.abs());
    });
    let s = &c.config().servo;
    assert!(torque <= s.max_torque_nm + 1e-9, "torque {torque}");
    assert!(power <= s.max_power_w + 1e-6, "power {power}");
    assert!(speed <= vehicle.top_speed_m_s(), "speed {speed}");
    assert!(
        speed > 3.5,
        "the mixed drive reaches its 4 m/s stretch: {speed}"
    );
}

#[test]
fn standstill_stays_still_and_crawling_is_smooth() {
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, 4).expect("sim");
    let start = sim.truth().pose;
    for _ in 0..5000 {
        sim.step(&DriveCommand::default());
    }
    let rest = sim.truth();
    let moved = (rest.pose.x - start.x).hypot(rest.pose.y - start.y);
    assert!(
        moved < 1e-9 && rest.pose.theta == start.theta,
        "{:?}",
        rest.pose
    );
    assert!(sim.kinetic_energy() < 1e-12);
    // 1 cm/s for 10 s: never backwards, no oscillation. The proportional servos droop
    // under rolling resistance at such a crawl, so the vehicle covers 5 to 10 cm.
    let crawl = DriveCommand {
        front_speed_m_s: 0.01,
        steer_rad: 0.0,
    };
    let mut last_x = rest.pose.x;
    let mut max_speed: f64 = 0.0;
    for _ in 0..5000 {
        sim.step(&crawl);
        let t = sim.truth();
        assert!(t.pose.x >= last_x - 1e-9, "went backwards");
        last_x = t.pose.x;
        max_speed = max_speed.max(t.twist.vx);
    }
    let moved = last_x - rest.pose.x;
    assert!(moved > 0.05 && moved < 0.1, "moved {moved}");
    assert!(max_speed < 0.012, "overshoot {max_speed}");
}

#[test]
fn reverse_drives_backwards() {
    let vehicle = Vehicle::cycab();
    let mut b = ScriptBuilder::new(&vehicle, "reverse");
    b.speed_to(-1.0, 0.5)
        .and_then(|b| b.hold_distance(4.0))
        .and_then(|b| b.speed_to(0.0, 0.5))
        .expect("script");
    let script = b.finish(2.0).expect("script");
    assert!((script.nominal_distance_m() - 6.0).abs() < 1e-3);
    let sim = drive(&vehicle, &quiet(), WheelLaw::Separate, 1, &script, |_| {});
    let truth = sim.truth();
    assert!((truth.pose.x + 6.0).abs() < 0.2, "x {}", truth.pose.x);
    assert!(truth.pose.y.abs() < 1e-6 && truth.pose.theta.abs() < 1e-7);
    assert!(truth.twist.vx.abs() < 1e-3, "at rest: {}", truth.twist.vx);
    assert!(
        sim.wheels().iter().all(|w| w.angle < -20.0),
        "wheels rolled backwards"
    );
}

#[test]
fn the_true_start_is_drawn_about_the_nominal_one_as_the_settings_say() {
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let start = |settings: &SimSettings, seed| {
        let sim = Simulator::new(&vehicle, settings, WheelLaw::Separate, seed).expect("sim");
        (sim.truth().pose, *sim.frame(), sim.nominal_start())
    };
    let poses: Vec<_> = (0..400).map(|seed| start(&settings, seed).0).collect();
    let sd = |f: fn(&odocab_model::Pose2) -> f64| {
        let v: Vec<f64> = poses.iter().map(f).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (mean, var.sqrt())
    };
    // σ 2° and 1 cm (config/sim.toml): 400 draws give each σ to 3.5 %, the mean to σ/20.
    let (mean, sigma) = sd(|p| p.theta.to_degrees());
    assert!(
        (sigma / 2.0 - 1.0).abs() < 0.12 && mean.abs() < 0.3,
        "{mean} {sigma}"
    );
    for f in [|p: &odocab_model::Pose2| p.x, |p: &odocab_model::Pose2| p.y] {
        let (mean, sigma) = sd(f);
        assert!(
            (sigma / 0.01 - 1.0).abs() < 0.12 && mean.abs() < 0.0015,
            "{mean} {sigma}"
        );
    }
    // A surveyed start is the nominal one; the draw moves no other noise source: the
    // first frame's encoders and gyro are the same, the compass reads the turned heading.
    let (drawn, frame, nominal) = start(&settings, 5);
    let (exact, exact_frame, _) = start(&settings.clone().with_surveyed_start(), 5);
    assert_eq!(exact, nominal);
    assert_eq!(drawn, start(&settings, 5).0, "the seed fixes the draw");
    assert_eq!(frame.encoders, exact_frame.encoders);
    assert_eq!(frame.gyro_v, exact_frame.gyro_v);
    assert_ne!(drawn.theta, exact.theta);
}
