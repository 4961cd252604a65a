//! `ekf` (and the seed's `odometry`) through faults on the simulated vehicle (issue 4,
//! "how it is checked"; issue 10, item 8): the faults come from the simulator's schedule
//! (`odocab_sim::faults`), the seeds are fixed, so nothing flakes.

use odocab_calib::CalibrationFile;
use odocab_eval::calibration_drive::GyroBench;
use odocab_eval::metrics::nees;
use odocab_filter::{
    chi_square_quantile, Calibration, Ekf, Estimator, OdometryEstimator, StartPrior,
};
use odocab_model::{wrap_angle, Pose2, Vehicle, WheelLaw};
use odocab_sim::{
    scenario, FaultSchedule, Script, ScriptBuilder, SimConfig, SimSettings, Simulator,
};
use std::sync::OnceLock;

/// The simulator's settings: the default ones with a linear gyro unit (the default
/// unit's scale error, misalignment and null offset, without its asymmetry and
/// nonlinearity, which `ekf` does not model: with them it is not consistent on
/// circles50 even without a fault; see tests/estimators.rs), from a surveyed start (the
/// faults, not the start, are under test).
fn settings() -> SimSettings {
    let mut c = SimConfig::default();
    c.gyro = c.gyro.linear();
    c.check().expect("valid settings").with_surveyed_start()
}

/// `ekf`'s calibration: the nominal radii, as the seed had them, and the gyro unit as
/// the lab's bench characterized it (the simulated unit is not its datasheet: with the
/// datasheet's scale, 2.5 % off, no fault test would be about the fault). Made once.
fn calibration() -> &'static Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION.get_or_init(|| {
        let bench = GyroBench::default()
            .calibrate(&settings())
            .expect("gyro bench");
        CalibrationFile {
            gyro: Some(bench.section),
            odometry: None,
            start: None,
            fix: None,
        }
        .apply(&Calibration {
            start: StartPrior::SURVEYED,
            ..Calibration::nominal(&Vehicle::cycab())
        })
        .expect("gyro section applies")
    })
}

/// What one run gives.
struct Outcome {
    ekf: Ekf,
    /// `ekf`'s NEES at the end.
    nees: f64,
    /// `ekf`'s end position error, m.
    position_m: f64,
    /// `ekf`'s largest heading error, sampled at 10 Hz, rad.
    worst_heading_rad: f64,
    /// `odometry`'s estimate at the end.
    odometry: Pose2,
    /// The true pose at the end.
    truth: Pose2,
    /// The true steering angle's range over the run, rad (smallest, largest).
    steer_range_rad: (f64, f64),
}

/// Runs `ekf` and `odometry` on the Cycab through `script` with the faults of `specs`.
fn run(script: &Script, seed: u64, specs: &[&str]) -> Outcome {
    let vehicle = Vehicle::cycab();
    let settings = settings();
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, seed).expect("sim");
    let schedule = FaultSchedule::from_specs(specs.iter().copied()).expect("schedule");
    sim.set_faults(schedule).expect("faults fit the cycab");
    let start = sim.truth().pose;
    let mut ekf = Ekf::new(calibration(), start).expect("ekf");
    let mut odometry = OdometryEstimator::new(&vehicle, start).expect("odometry");
    let mut command = script.command_at(sim.frame().time);
    ekf.update(sim.frame(), &command).expect("frame");
    odometry.update(sim.frame(), &command).expect("frame");
    let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as u64;
    let (mut worst_heading_rad, mut steer_range_rad) = (0f64, (0f64, 0f64));
    for i in 0..frames {
        let frame = *sim.step(&command);
        ekf.update(&frame, &command).expect("frame");
        odometry.update(&frame, &command).expect("frame");
        command = script.command_at(sim.frame().time);
        let truth = sim.truth();
        steer_range_rad = (
            steer_range_rad.0.min(truth.steer_rad),
            steer_range_rad.1.max(truth.steer_rad),
        );
        if i % 50 == 0 {
            let error = wrap_angle(ekf.estimate().pose.theta - truth.pose.theta);
            worst_heading_rad = worst_heading_rad.max(error.abs());
        }
    }
    let truth = sim.truth().pose;
    let estimate = ekf.estimate();
    Outcome {
        nees: nees(&estimate, truth).expect("covariance"),
        position_m: (estimate.pose.x - truth.x).hypot(estimate.pose.y - truth.y),
        ekf,
        worst_heading_rad,
        odometry: odometry.estimate().pose,
        truth,
        steer_range_rad,
    }
}

fn circles50() -> Script {
    scenario("circles50")
        .and_then(|s| s.script(&Vehicle::cycab()))
        .expect("script")
}

fn bound() -> f64 {
    chi_square_quantile(3, 0.999).expect("quantile")
}

fn distance(a: Pose2, b: Pose2) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

#[test]
fn a_ten_second_gyro_dropout_keeps_ekf_consistent() {
    for seed in 1..=3 {
        let r = run(&circles50(), seed, &["gyro_silent@10+10"]);
        let d = r.ekf.diagnostics();
        assert!(d.fallback_frames >= 4999, "{d:?}");
        assert!(r.nees < bound(), "seed {seed}: NEES {}", r.nees);
        // Odometry's 22° of heading error over circles50 come back for a fifth of it.
        assert!(r.position_m < 0.5, "seed {seed}: {} m", r.position_m);
    }
}

#[test]
fn a_saturating_turn_keeps_ekf_consistent() {
    let vehicle = Vehicle::cycab();
    let mut b = ScriptBuilder::new(&vehicle, "saturation");
    // 2.6 m/s at 22°: about 97 °/s of yaw for 4 s, beyond the gyro's ±80 °/s.
    b.speed_to(2.6, 0.5)
        .and_then(|b| b.steer_to(22f64.to_radians(), 0.35))
        .and_then(|b| b.hold(4.0))
        .and_then(|b| b.steer_to(0.0, 0.35))
        .and_then(|b| b.speed_to(0.0, 0.5))
        .expect("script");
    let script = b.finish(2.0).expect("script");
    for seed in 1..=3 {
        let r = run(&script, seed, &[]);
        let d = r.ekf.diagnostics();
        assert!(d.fallback_frames > 1000, "{d:?}");
        assert!(r.nees < bound(), "seed {seed}: NEES {}", r.nees);
        assert!(r.position_m < 0.5, "seed {seed}: {} m", r.position_m);
    }
}

#[test]
fn a_gyro_pinned_at_its_rail_is_replaced_by_odometry_for_exactly_those_frames() {
    for seed in 1..=3 {
        let r = run(&circles50(), seed, &["gyro_saturated:high@15+5"]);
        let d = r.ekf.diagnostics();
        assert_eq!(d.fallback_frames, 2500, "{d:?}");
        assert!(r.nees < bound(), "seed {seed}: NEES {}", r.nees);
        assert!(r.worst_heading_rad < 1.5f64.to_radians(), "seed {seed}");
        assert!(r.position_m < 0.1, "seed {seed}: {} m", r.position_m);
    }
}

#[test]
fn a_five_second_rear_encoder_dropout_leaves_ekf_consistent() {
    for seed in 1..=3 {
        let clean = run(&circles50(), seed, &[]);
        let r = run(&circles50(), seed, &["encoder_dropout:rl@15+5"]);
        // ekf carries on with the other three wheels.
        assert!(r.nees < bound(), "seed {seed}: NEES {}", r.nees);
        assert!(r.position_m < 0.1, "seed {seed}: {} m", r.position_m);
        assert!(r.worst_heading_rad < 1f64.to_radians(), "seed {seed}");
        // The seed's odometry needs both rear wheels: it waits, then integrates the
        // 6 m of arc (130° of turn) the counters carried over as one midpoint step,
        // whose chord is a metre too long. It ends that far from its fault-free run.
        let offset = distance(r.odometry, clean.odometry);
        assert!((0.8..1.3).contains(&offset), "seed {seed}: {offset} m");
        assert_eq!(
            r.truth, clean.truth,
            "an encoder fault leaves the vehicle alone"
        );
    }
}

#[test]
fn a_twenty_degree_compass_disturbance_is_gated_out() {
    for seed in 1..=3 {
        let r = run(&circles50(), seed, &["compass_disturbed:20deg@15+10"]);
        // All 100 readings of the 10 s are refused (the gate opens at about 10°).
        let d = r.ekf.diagnostics();
        assert!(d.compass_gated >= 100, "{d:?}");
        assert!(r.worst_heading_rad < 1.5f64.to_radians(), "seed {seed}");
        assert!(r.nees < bound(), "seed {seed}: NEES {}", r.nees);
        assert!(r.position_m < 0.1, "seed {seed}: {} m", r.position_m);
    }
}

#[test]
fn a_steering_sensor_frozen_through_the_change_of_turn_keeps_ekf_close() {
    let script = scenario("figure8")
        .and_then(|s| s.script(&Vehicle::cycab()))
        .expect("script");
    for seed in 1..=3 {
        let clean = run(&script, seed, &[]);
        let r = run(&script, seed, &["steer_frozen@15+5"]);
        // figure8 swings the steering from one lock to the other inside the window.
        let (low, high) = r.steer_range_rad;
        assert!(high - low > 20f64.to_radians());
        // The heading is the gyro's: untouched. The position suffers from a wrong
        // travel direction β = −kφ for 5 s, ten times the fault-free error but bounded.
        // (ekf is not consistent here: its NEES ends near 100, it trusts the reading.)
        assert!(r.worst_heading_rad < 1f64.to_radians(), "seed {seed}");
        assert!(r.position_m < 0.3, "seed {seed}: {} m", r.position_m);
        assert!(r.position_m > 5.0 * clean.position_m, "seed {seed}");
        // Odometry, which turns by the rear wheels' difference with the same β, ends
        // twice as far off as without the fault.
        let odometry = distance(r.odometry, r.truth);
        assert!(
            odometry > 2.0 * distance(clean.odometry, clean.truth),
            "seed {seed}"
        );
    }
}
