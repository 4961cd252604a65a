//! Issue 4's targets on a few runs with fixed seeds (so the figures are exact and never
//! flake; the bounds leave room around the 50-run medians of docs/estimation.md):
//! `ekf` far better than odometry on circles50 and no worse on straight50, `seed-ekf`
//! reproducing the seed's finding (the gyro in its rate state, its pose the odometry's),
//! `ekf` consistent and no worse than odometry on every
//! scenario, the oracle in the table.

use odocab_eval::filter::Calibration;
use odocab_eval::sim::{scenario, SimSettings, SCENARIOS};
use odocab_eval::{summarize, CalibrationDrive, EstimatorSummary, Experiment, Summary};
use odocab_model::{Vehicle, WheelLaw};
use std::sync::OnceLock;

/// The default calibration (`odocab scenario`'s): the gyro bench, then the radii fitted
/// to the calibration drive, made once for every test of this file.
fn calibration() -> &'static Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION.get_or_init(|| {
        let drive = CalibrationDrive::default();
        let (_, calibration) = drive
            .calibrate(
                &Vehicle::cycab(),
                &SimSettings::default(),
                WheelLaw::Separate,
            )
            .expect("calibration drive");
        calibration
    })
}

fn summary(name: &str, runs: usize) -> Summary {
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let experiment = Experiment {
        vehicle: &vehicle,
        calibration: calibration(),
        settings: &settings,
        law: WheelLaw::Separate,
        scenario: scenario(name).expect("scenario"),
    };
    summarize(&experiment.monte_carlo(1, runs, 2).expect("runs"))
}

fn get<'a>(s: &'a Summary, name: &str) -> &'a EstimatorSummary {
    s.estimators
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("{name} is evaluated"))
}

#[test]
fn circles50_ekf_beats_odometry_fivefold_in_position_and_tenfold_in_heading() {
    let s = summary("circles50", 6);
    let (odo, ekf) = (get(&s, "odometry"), get(&s, "ekf"));
    assert!(
        ekf.position_m.median <= odo.position_m.median / 5.0,
        "{ekf:?} {odo:?}"
    );
    assert!(
        ekf.heading_deg.median <= odo.heading_deg.median / 10.0,
        "{ekf:?} {odo:?}"
    );
    // Median over 50 runs: 0.010 m, 0.12°.
    assert!(
        ekf.position_m.median < 0.05 && ekf.heading_deg.median < 0.5,
        "{ekf:?}"
    );
    let oracle = get(&s, "ekf-oracle");
    assert!(
        ekf.position_m.median <= 1.5 * oracle.position_m.median,
        "{ekf:?} {oracle:?}"
    );
}

/// The seed's finding (digest §7): its filter's rate state follows the gyro, and its
/// pose stays the odometry's, since nothing couples θ̇ to θ. Both halves checked on the
/// simulated circles50 with the lab's calibration: the poses equal to the bit at every
/// frame, the rate state within a few tenths of °/s of the true yaw rate (the
/// odometry's own yaw rate, from the slipping rear wheels, is worse).
#[test]
fn seed_ekf_rate_follows_the_gyro_while_its_pose_stays_the_odometrys() {
    use odocab_eval::filter::{Estimator, OdometryEstimator, SeedEkf};
    use odocab_eval::sim::Simulator;
    let vehicle = Vehicle::cycab();
    let settings = SimSettings::default();
    let script = scenario("circles50")
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, 3).expect("sim");
    let start = sim.truth().pose;
    let mut odo = OdometryEstimator::calibrated(calibration(), start).expect("odometry");
    let mut seed = SeedEkf::new(calibration(), start).expect("seed-ekf");
    let mut command = odocab_model::DriveCommand::default();
    let (mut sq, mut n, mut turning) = (0.0, 0usize, 0usize);
    let frames = (script.duration_s() / sim.period().as_secs_f64()) as usize;
    for _ in 0..frames {
        let frame = *sim.step(&command);
        odo.update(&frame, &command).expect("odometry");
        seed.update(&frame, &command).expect("seed-ekf");
        assert_eq!(
            odo.estimate().pose,
            seed.estimate().pose,
            "at {:?}",
            frame.time
        );
        let omega = sim.truth().twist.omega;
        if omega.abs() > 0.05 {
            let e = seed.belief().x()[3] - omega;
            sq += e * e;
            n += 1;
            turning += 1;
        }
        command = script.command_at(sim.frame().time);
    }
    assert!(turning > frames / 2, "circles50 turns most of the time");
    let rms_deg_s = (sq / n as f64).sqrt().to_degrees();
    // A rate state left alone (no gyro update) would stay near 0, ~19 °/s off here.
    assert!(
        rms_deg_s < 0.5,
        "rate state {rms_deg_s} °/s from the true yaw rate"
    );
    assert!(odo.estimate().covariance.is_none() && seed.estimate().covariance.is_some());
}

#[test]
fn straight50_ekf_no_worse_than_odometry() {
    let s = summary("straight50", 6);
    let (odo, ekf) = (get(&s, "odometry"), get(&s, "ekf"));
    assert!(
        ekf.position_m.median <= odo.position_m.median,
        "{ekf:?} {odo:?}"
    );
    assert!(
        ekf.heading_deg.median <= odo.heading_deg.median,
        "{ekf:?} {odo:?}"
    );
}

/// On every scenario, `ekf`'s mean NEES lies inside its 95 % bounds (which for 6 runs
/// are [1.37, 5.25]; the 50-run means of docs/estimation.md are 2.50 to 3.43), its end
/// errors are no worse than odometry's, and its end position within ×1.5 of the
/// oracle's (50-run ratios: 0.9 to 1.3).
///
/// On the default gyro unit, shape and all (issue 8): the bench fits the line and its
/// shape (the halves' scales and a cubic, `GyroShape`), and `ekf` reads the gyro
/// through both (20-run NEES 2.6 to 4.2). With the line alone, the default unit's
/// cubic of 0.27 % FS and asymmetry of 0.37 % made `ekf` over-confident (20-run NEES:
/// circles50 6.9, umbmark-cw 5.6, figure8 39.5, mixed 20.3).
#[test]
fn ekf_consistent_no_worse_than_odometry_and_near_the_oracle_on_every_scenario() {
    for sc in SCENARIOS {
        let s = summary(sc.name, 6);
        let (odo, ekf, oracle) = (get(&s, "odometry"), get(&s, "ekf"), get(&s, "ekf-oracle"));
        assert!(
            ekf.position_m.median <= 1.5 * oracle.position_m.median,
            "{}: {ekf:?} {oracle:?}",
            sc.name
        );
        let nees = ekf.nees.expect("ekf has a covariance");
        assert!(nees.consistent(), "{}: {nees:?}", sc.name);
        assert!(
            ekf.position_m.median <= odo.position_m.median
                && ekf.heading_deg.median <= odo.heading_deg.median,
            "{}: {ekf:?} {odo:?}",
            sc.name
        );
    }
}
