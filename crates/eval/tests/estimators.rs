//! Issue 4's targets on a few runs with fixed seeds (so the figures are exact and never
//! flake; the bounds leave room around the 50-run medians of docs/estimation.md):
//! `ekf` far better than odometry on circles50 and no worse on straight50, `seed-ekf`
//! reproducing the seed's finding (the gyro in its rate state, its pose the odometry's),
//! `ekf` consistent and no worse than odometry on every
//! scenario, the oracle in the table.

use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::metrics::Verdict;
use odocab_eval::report::summarize;
use odocab_eval::report::EstimatorSummary;
use odocab_eval::report::Summary;
use odocab_eval::runner::Experiment;
use odocab_filter::ekf::GYRO_SCALE;
use odocab_filter::{Calibration, Ekf, EkfSettings, StartPrior};
use odocab_model::{Vehicle, WheelLaw};
use odocab_sim::Simulator;
use odocab_sim::{scenario, SimSettings, SCENARIOS};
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

/// `runs` runs of `name` from a surveyed start: the vehicle exactly at the nominal
/// start and the estimators told so (the accuracy figures).
fn summary(name: &str, runs: usize) -> Summary {
    let mut surveyed = calibration().clone();
    surveyed.start = StartPrior::SURVEYED;
    summary_with(
        name,
        runs,
        &SimSettings::default().with_surveyed_start(),
        &surveyed,
    )
}

fn summary_with(
    name: &str,
    runs: usize,
    settings: &SimSettings,
    calibration: &Calibration,
) -> Summary {
    let vehicle = Vehicle::cycab();
    let experiment = Experiment {
        vehicle: &vehicle,
        calibration,
        settings,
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
        ekf.position_m.median <= 2.0 * oracle.position_m.median,
        "{ekf:?} {oracle:?}"
    );
}

/// Issue 13's target: put down by hand (the start heading drawn with σ 2°, the
/// estimators told so), `ekf` still ends circles50 under 0.3 m and its NEES test passes;
/// odometry, which cannot correct the start, ends further off.
#[test]
fn circles50_from_a_start_put_down_by_hand_ends_under_thirty_centimetres() {
    let settings = SimSettings::default();
    assert_eq!(settings.config().start.heading_sigma_deg, 2.0);
    let s = summary_with("circles50", 8, &settings, calibration());
    let (odo, ekf) = (get(&s, "odometry"), get(&s, "ekf"));
    assert!(ekf.position_m.p95 < 0.3, "{ekf:?}");
    assert!(ekf.nees.expect("covariance").consistent(), "{ekf:?}");
    assert!(
        ekf.position_m.median < odo.position_m.median / 5.0,
        "{ekf:?} {odo:?}"
    );
}

/// The seed's finding (digest §7): its filter's rate state follows the gyro, and its
/// pose stays the odometry's, since nothing couples θ̇ to θ. Both halves checked on the
/// simulated circles50 with the lab's calibration: the poses equal to the bit at every
/// frame, the rate state within a few tenths of °/s of the true yaw rate (the
/// odometry's own yaw rate, from the slipping rear wheels, is worse).
#[test]
fn seed_ekf_rate_follows_the_gyro_while_its_pose_stays_the_odometrys() {
    use odocab_filter::{Estimator, OdometryEstimator, SeedEkf};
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

/// On every scenario from a surveyed start, `ekf`'s NEES test passes (the interval of
/// its expected NEES from 6 runs' spread meets 3 ×/÷ 1.25; UMBmark's may be
/// conservative, below), its end errors are no
/// worse than odometry's, and its end position within ×2 of the oracle's (issue 13's
/// target; 50-run ratios 1.0 to 1.4, docs/estimation.md).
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
            ekf.position_m.median <= 2.0 * oracle.position_m.median,
            "{}: {ekf:?} {oracle:?}",
            sc.name
        );
        let nees = ekf.nees.expect("ekf has a covariance");
        // UMBmark's corners near full lock scrub: their yaw windows carry 4 % of the
        // turn as noise (× 1.8 there), so g and k learn little from them and, from a
        // surveyed start, keep a covariance larger than the errors (20 runs: mean NEES
        // 1.4). Cautious, never overconfident: that is what the test holds it to.
        let verdict = nees.verdict();
        match sc.name {
            "umbmark-cw" | "umbmark-ccw" => assert!(
                verdict != Verdict::Overconfident && nees.mean > 1.0,
                "{}: {nees:?}",
                sc.name
            ),
            _ => assert!(nees.consistent(), "{}: {nees:?}", sc.name),
        }
        assert!(
            ekf.position_m.median <= odo.position_m.median
                && ekf.heading_deg.median <= odo.heading_deg.median,
            "{}: {ekf:?} {odo:?}",
            sc.name
        );
    }
}

/// `ekf-smoother` in a campaign, from a start put down by hand: on a straight run and
/// on UMBmark's corners its RPE (translation and rotation) is at most half `ekf`'s
/// and its aligned ATE lower (50-run medians: 0.06 against 0.36 % and 0.0078 against
/// 0.0128 m on straight50, docs/estimation.md), it ends where `ekf` ends (the newest
/// frame has no future), and it is never overconfident.
#[test]
fn ekf_smoother_halves_ekfs_rpe_and_lowers_its_aligned_ate() {
    for name in ["straight50", "umbmark-cw"] {
        let s = summary_with(name, 6, &SimSettings::default(), calibration());
        let (ekf, smoother) = (get(&s, "ekf"), get(&s, "ekf-smoother"));
        assert!(
            smoother.rpe_pct.median < 0.5 * ekf.rpe_pct.median
                && smoother.rpe_deg.median < 0.5 * ekf.rpe_deg.median,
            "{name}: RPE {:?} {:?} against {:?} {:?}",
            smoother.rpe_pct,
            smoother.rpe_deg,
            ekf.rpe_pct,
            ekf.rpe_deg
        );
        assert!(
            smoother.ate_aligned_m.median < ekf.ate_aligned_m.median,
            "{name}: aligned ATE {:?} against {:?}",
            smoother.ate_aligned_m,
            ekf.ate_aligned_m
        );
        assert_eq!(smoother.position_m, ekf.position_m, "{name}: the same end");
        let nees = smoother.nees.expect("a covariance");
        assert!(nees.verdict() != Verdict::Overconfident, "{name}: {nees:?}");
    }
}

/// `ekf` on `script` with the lab's calibration on the simulator `settings`, from a
/// surveyed start, to the script's end.
fn ekf_after(settings: &SimSettings, script: &odocab_sim::Script, seed: u64) -> Ekf {
    use odocab_filter::Estimator;
    let vehicle = Vehicle::cycab();
    let settings = settings.clone().with_surveyed_start();
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, seed).expect("sim");
    let mut told = calibration().clone();
    told.start = StartPrior::SURVEYED;
    let mut ekf = Ekf::new(&told, sim.truth().pose).expect("ekf");
    let mut command = odocab_model::DriveCommand::default();
    ekf.update(sim.frame(), &command).expect("frame");
    let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as usize;
    for _ in 0..frames {
        let frame = *sim.step(&command);
        ekf.update(&frame, &command).expect("frame");
        command = script.command_at(sim.frame().time);
    }
    ekf
}

/// The alignment: at rest, the spread of the gyro's samples replaces the white noise
/// `ekf` was configured with (0.2 °/s a sample), whatever the gyro really has.
#[test]
fn ekf_measures_the_gyros_noise_at_rest() {
    let vehicle = Vehicle::cycab();
    let mut rest = odocab_sim::ScriptBuilder::new(&vehicle, "rest");
    rest.hold(3.0).expect("script");
    let rest = rest.finish(0.0).expect("script");
    for noise_deg_s in [0.1, 0.4] {
        let settings = SimSettings::from_toml(&format!("[gyro]\nnoise_deg_s = {noise_deg_s}\n"))
            .expect("toml");
        let sigma = ekf_after(&settings, &rest, 4)
            .gyro_sigma_rad_s()
            .to_degrees();
        // About 1450 samples at rest: σ to 2 %, plus the ADC's 0.055 °/s step.
        let expected = (noise_deg_s * noise_deg_s + 0.0545f64.powi(2) / 12.0).sqrt();
        assert!(
            (sigma / expected - 1.0).abs() < 0.06,
            "{noise_deg_s}: {sigma}"
        );
    }
    // A gyro that reads the same volts at rest is flat, not perfect: a quarter of the
    // configured noise at least (the lab's Allan figure, 0.1996 °/s a sample).
    let flat = SimSettings::from_toml("[gyro]\nnoise_deg_s = 0.0\n").expect("toml");
    let sigma = ekf_after(&flat, &rest, 4).gyro_sigma_rad_s();
    let configured = EkfSettings::calibrated(calibration()).gyro_sigma_rad_s;
    assert!(
        (configured.to_degrees() - 0.1996).abs() < 1e-3,
        "{configured}"
    );
    assert_eq!(sigma, 0.25 * configured);
}

/// A gyro whose scale moved 1 % since the rate table: `ekf`'s scale state finds it on
/// circles50 (the compass over three turns, and odometry's yaw), and stays near 0 when
/// nothing moved.
#[test]
fn ekf_learns_a_gyro_scale_that_moved_since_the_rate_table() {
    let vehicle = Vehicle::cycab();
    let script = scenario("circles50")
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let scaled = SimSettings::from_toml("[gyro]\nscale_mv_per_deg_s = -22.624\n").expect("toml");
    for seed in 1..=3 {
        let moved = ekf_after(&scaled, &script, seed).belief().x()[GYRO_SCALE];
        let kept = ekf_after(&SimSettings::default(), &script, seed)
            .belief()
            .x()[GYRO_SCALE];
        println!("seed {seed}: g {moved:+.4} (moved 1 %), {kept:+.4} (kept)");
        assert!((moved - 0.01).abs() < 0.003, "seed {seed}: {moved}");
        assert!(kept.abs() < 0.002, "seed {seed}: {kept}");
    }
}
