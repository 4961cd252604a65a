//! Issue 21's position-fix target: `ekf` on `fix-drive` (20 minutes, 1 Hz fixes of 2 m,
//! 5 % multipath jumps of 10–30 m, a 60 s outage half-way): ATE under 1 m, NEES
//! consistent over the runs, every jump refused, the error in the outage growing no
//! faster than odometry drifts over the same minute. And every scenario on every
//! shipped vehicle, briefly. Figures: `docs/estimation.md`, "Position fixes".

use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::metrics::NeesSummary;
use odocab_eval::metrics::Track;
use odocab_eval::runner::Experiment;
use odocab_filter::{Calibration, Ekf, Estimator, OdometryEstimator};
use odocab_model::{DriveCommand, Pose2, Vehicle, WheelLaw};
use odocab_sim::{every_scenario, scenario, Scenario, SimSettings, Simulator, ALIGN_S};
use std::sync::OnceLock;

/// The default calibration (`odocab scenario`'s): the gyro bench, then the radii fitted
/// to the calibration drive. Its `[fix]` is the default: 2 m, the antenna above R.
fn calibration() -> &'static Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION.get_or_init(|| {
        let (_, calibration) = CalibrationDrive::default()
            .calibrate(
                &Vehicle::cycab(),
                &SimSettings::default(),
                WheelLaw::Separate,
            )
            .expect("calibration drive");
        calibration
    })
}

/// What one run of a scenario with fixes gives.
#[derive(Debug, Default)]
struct FixRun {
    ate_m: f64,
    nees: f64,
    fixes: u64,
    jumps: u64,
    jumps_taken: u64,
    /// How far from the true point each jump that was taken lay, m.
    taken_miss_m: Vec<f64>,
    gated: u64,
    reacquired: u64,
    /// `ekf`'s position error when the outage begins and its largest in it, m.
    outage_error_m: (f64, f64),
    /// Odometry's largest drift over the outage: the error of its motion since the
    /// outage began, m.
    odometry_drift_m: f64,
    /// `ekf`'s position σ (√ of the trace of its x, y covariance) when the outage
    /// begins and when it ends, m.
    outage_sigma_m: (f64, f64),
}

/// The pose of `b` seen from `a`.
fn relative(a: Pose2, b: Pose2) -> (f64, f64) {
    let (s, c) = a.theta.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// One run of `s` on the Cycab with `seed`: `ekf` and odometry on its frames.
fn fix_run(s: &Scenario, seed: u64) -> FixRun {
    let vehicle = Vehicle::cycab();
    let settings = s.settings(&SimSettings::default()).expect("settings");
    let fix = settings.config().fix;
    let outage = fix.outage_start_s..fix.outage_start_s + fix.outage_s;
    let script = s.script_aligned(&vehicle, ALIGN_S).expect("script");
    let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, seed).expect("sim");
    let start = sim.nominal_start();
    let mut ekf = Ekf::new(calibration(), start).expect("ekf");
    let mut odometry = OdometryEstimator::calibrated(calibration(), start).expect("odometry");
    let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as u64;
    let mut track = Track::with_capacity((frames / 50 + 2) as usize);
    let mut run = FixRun::default();
    let mut at_outage: Option<(Pose2, Pose2)> = None;
    let mut command = DriveCommand::default();
    for k in 0..=frames {
        if k > 0 {
            sim.step(&command);
        }
        let frame = *sim.frame();
        let before = ekf.diagnostics();
        let absorbed = |d: odocab_filter::EkfDiagnostics| d.fix_accepted + d.fix_reacquired;
        ekf.update(&frame, &command).expect("ekf");
        odometry.update(&frame, &command).expect("odometry");
        let truth = sim.truth();
        let t = truth.time.as_secs_f64();
        if let Some(f) = frame.fix {
            run.fixes += 1;
            let jump = sim.fix_sensor().map_or(0.0, |f| f.last_jump_m());
            if jump > 0.0 {
                run.jumps += 1;
                // Taken: absorbed (the very first frame's fix is not: no time update).
                if absorbed(ekf.diagnostics()) > absorbed(before) {
                    run.jumps_taken += 1;
                    let p = truth.pose;
                    run.taken_miss_m.push((f.x_m - p.x).hypot(f.y_m - p.y));
                }
            }
        }
        let error = ekf.estimate().pose.error_to(truth.pose);
        let error = error.x.hypot(error.y);
        if outage.contains(&t) {
            let o = odometry.estimate().pose;
            let sigma = ekf
                .estimate()
                .covariance
                .map_or(f64::NAN, |p| (p[(0, 0)] + p[(1, 1)]).sqrt());
            let (t0, o0) = *at_outage.get_or_insert_with(|| {
                run.outage_error_m.0 = error;
                run.outage_sigma_m.0 = sigma;
                (truth.pose, o)
            });
            run.outage_sigma_m.1 = sigma;
            let (tx, ty) = relative(t0, truth.pose);
            let (ox, oy) = relative(o0, o);
            run.odometry_drift_m = run.odometry_drift_m.max((tx - ox).hypot(ty - oy));
            run.outage_error_m.1 = run.outage_error_m.1.max(error);
        }
        if k % 50 == 0 || k == frames {
            track.record(t, truth.path_length_m, truth.pose, &ekf.estimate());
        }
        command = script.command_at(frame.time);
    }
    let metrics = track.metrics();
    let d = ekf.diagnostics();
    (run.ate_m, run.nees) = (metrics.ate_m, metrics.nees.unwrap_or(f64::NAN));
    (run.gated, run.reacquired) = (d.fix_gated, d.fix_reacquired);
    run
}

/// `runs` runs from seed 1 on two threads.
fn fix_runs(s: &Scenario, runs: u64) -> Vec<FixRun> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2u64)
            .map(|w| {
                scope.spawn(move || {
                    (1 + w..=runs)
                        .step_by(2)
                        .map(|seed| fix_run(s, seed))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("worker"))
            .collect()
    })
}

#[test]
fn a_position_fixed_ekf_holds_a_metre_refuses_every_jump_and_drifts_as_odometry_in_the_outage() {
    let drive = scenario("fix-drive").expect("known");
    let runs = fix_runs(&drive, 8);
    for r in &runs {
        eprintln!("{r:?}");
    }
    let nees: Vec<f64> = runs.iter().map(|r| r.nees).collect();
    let summary = NeesSummary::of(&nees).expect("runs");
    eprintln!("NEES {summary:?}");
    assert!(summary.consistent(), "{summary:?}");
    let jumps: u64 = runs.iter().map(|r| r.jumps).sum();
    let taken: Vec<f64> = runs.iter().flat_map(|r| r.taken_miss_m.clone()).collect();
    eprintln!("jumps: {} of {jumps} taken, at {taken:?} m", taken.len());
    // Every one refused (only a 10 m jump whose noise brings it back within the gate's
    // reach, √(9.21·4.1) ≈ 6.2 m, could pass: about 1 in 1000).
    assert!(taken.is_empty(), "{taken:?} of {jumps}");
    for r in &runs {
        assert!(r.ate_m < 1.0, "{r:?}");
        assert!(r.jumps > 30, "{r:?}");
        // Good fixes refused: about the gate's 1 %.
        let good_refused = (r.gated + r.jumps_taken - r.jumps) as f64 / (r.fixes - r.jumps) as f64;
        assert!(good_refused < 0.03, "{good_refused}: {r:?}");
        assert_eq!(r.reacquired, 0, "{r:?}");
        // In the outage the error grows by no more than odometry drifts over the same
        // minute (and the covariance grows, the filter knows it is dead reckoning).
        let (at_start, worst) = r.outage_error_m;
        assert!(worst - at_start <= r.odometry_drift_m + 0.3, "{r:?}");
        assert!(r.outage_sigma_m.1 > r.outage_sigma_m.0, "{r:?}");
    }
}

/// Jumps of 5 m, 2.5 σ of a fix: the gate cannot tell most of them from the noise
/// (the figure `docs/estimation.md` gives), yet none re-acquires and the ATE holds.
#[test]
fn five_metre_jumps_mostly_pass_the_gate() {
    let drive = scenario("fix-drive").expect("known");
    let fix = drive.fix.expect("a fix sensor");
    let five = drive.with_fix(odocab_sim::config::Fix {
        jump_min_m: 5.0,
        jump_max_m: 5.0,
        ..fix
    });
    let runs = fix_runs(&five, 4);
    let (jumps, taken): (u64, u64) = runs
        .iter()
        .map(|r| (r.jumps, r.jumps_taken))
        .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let share = taken as f64 / jumps as f64;
    eprintln!(
        "5 m jumps: {taken} of {jumps} taken ({:.1} %)",
        100.0 * share
    );
    assert!((0.3..0.9).contains(&share), "{taken} of {jumps}");
    for r in &runs {
        assert!(r.ate_m < 1.0 && r.reacquired == 0, "{r:?}");
    }
}

/// Every scenario runs on every shipped vehicle with every estimator, the long ones
/// shortened to 20 s of laps.
#[test]
fn every_scenario_runs_on_every_shipped_vehicle() {
    for (name, _) in odocab_model::config::BUILTIN {
        let vehicle = Vehicle::builtin(name).expect("shipped");
        let calibration = Calibration::nominal(&vehicle);
        let settings = SimSettings::default();
        for s in every_scenario() {
            let brief = if s.drive_s > 0.0 {
                s.with_drive_s(20.0)
            } else {
                *s
            };
            let experiment = Experiment {
                vehicle: &vehicle,
                calibration: &calibration,
                settings: &settings,
                law: WheelLaw::Separate,
                scenario: brief,
            };
            let results = experiment
                .monte_carlo(1, 1, 1)
                .unwrap_or_else(|e| panic!("{} on the {name}: {e}", s.name));
            let ekf = results[0].metrics[3];
            assert!(ekf.ate_m.is_finite(), "{} on the {name}: {ekf:?}", s.name);
        }
    }
}
