//! Issue 22: the compass's noise learnt on board (`docs/estimation.md`, "Noise learnt
//! on board"), and the pooled NEES test's power on the real filter. Few, short runs on
//! fixed seeds (the campaign's figures are in docs/estimation.md, "Under mismatch").

use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::metrics::Track;
use odocab_eval::metrics::{NeesSummary, Verdict};
use odocab_filter::{Calibration, Ekf, EkfSettings, Estimator, NoiseLearning};
use odocab_model::{Vehicle, WheelLaw};
use odocab_sim::{scenario, Scenario, SimSettings, Simulator, ALIGN_S};
use std::sync::OnceLock;

/// The lab's calibration of the shipped Cycab, made once for this file.
fn calibration() -> &'static Calibration {
    static CALIBRATION: OnceLock<Calibration> = OnceLock::new();
    CALIBRATION.get_or_init(|| {
        CalibrationDrive::default()
            .calibrate(
                &Vehicle::cycab(),
                &SimSettings::default(),
                WheelLaw::Separate,
            )
            .expect("calibration drive")
            .1
    })
}

/// A compass `noise_deg` noisy (the calibration says 1°).
fn compass(noise_deg: f64) -> SimSettings {
    SimSettings::from_toml(&format!("[compass]\nnoise_deg = {noise_deg}\n")).expect("settings")
}

/// What one run of `ekf` ends with.
struct Run {
    /// Its mean NEES.
    nees: f64,
    /// Its mean ln NEES.
    log_nees: f64,
    /// The compass σ it used at the end, rad.
    compass_sigma_rad: f64,
    /// That σ when `extra` began plus `after_s`, rad (NaN without `extra`).
    compass_sigma_later_rad: f64,
}

/// Extra white noise on the compass from a time on: (start s, σ rad, read σ after s).
type Extra = (f64, f64, f64);

/// One run of `ekf` with `learning` on `sc` and `settings`, the compass given `extra`
/// noise when asked.
fn run(
    sc: Scenario,
    seed: u64,
    settings: &SimSettings,
    learning: bool,
    extra: Option<Extra>,
) -> Run {
    let vehicle = Vehicle::cycab();
    let script = sc.script_aligned(&vehicle, ALIGN_S).expect("script");
    let mut sim = Simulator::new(&vehicle, settings, WheelLaw::Separate, seed).expect("sim");
    let ekf_settings = EkfSettings {
        noise_learning: NoiseLearning {
            enabled: learning,
            ..NoiseLearning::default()
        },
        ..EkfSettings::calibrated(calibration())
    };
    let start = sim.nominal_start();
    let mut ekf = Ekf::with_settings(calibration(), start, ekf_settings).expect("ekf");
    let mut command = script.command_at(sim.frame().time);
    ekf.update(sim.frame(), &command).expect("frame");
    let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as u64;
    let mut track = Track::default();
    // A Weyl sequence through Box–Muller: the extra noise, the same every time.
    let (mut u, mut v) = (0.31f64, 0.77f64);
    let mut later = f64::NAN;
    for k in 1..=frames {
        let mut frame = *sim.step(&command);
        let t = frame.time.as_secs_f64();
        if let (Some((from, sigma, after)), Some(c)) = (extra, frame.compass_rad.as_mut()) {
            if t >= from {
                u = (u + 0.618_033_988_749_895).fract();
                v = (v + 0.414_213_562_373_095).fract();
                let z = (-2.0 * u.max(1e-12).ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                *c += sigma * z;
            }
            if later.is_nan() && t >= from + after {
                later = ekf.compass_sigma_rad();
            }
        }
        ekf.update(&frame, &command).expect("frame");
        command = script.command_at(sim.frame().time);
        if k % 50 == 0 {
            let truth = sim.truth();
            track.record(t, truth.path_length_m, truth.pose, &ekf.estimate());
        }
    }
    let metrics = track.metrics();
    Run {
        nees: metrics.nees.expect("covariance"),
        log_nees: metrics.log_nees.expect("covariance"),
        compass_sigma_rad: ekf.compass_sigma_rad(),
        compass_sigma_later_rad: later,
    }
}

/// Issue 22's check: a compass twice as noisy as configured, and one half as noisy,
/// are learnt within 15 % of their true σ by the end of a run (its quantization of
/// 0.1° adds 0.03°).
#[test]
fn a_compass_twice_or_half_as_noisy_as_configured_is_learnt_within_fifteen_percent() {
    for (noise_deg, seed) in [(2.0f64, 3), (0.5, 4)] {
        let truth = (noise_deg.powi(2) + 0.1f64.powi(2) / 12.0)
            .sqrt()
            .to_radians();
        let r = run(
            scenario("mixed").expect("scenario"),
            seed,
            &compass(noise_deg),
            true,
            None,
        );
        let ratio = r.compass_sigma_rad / truth;
        assert!(
            (ratio - 1.0).abs() < 0.15,
            "{noise_deg}°: learnt {ratio} of the truth"
        );
    }
}

/// A compass that turns noisier midway (a motor starts beside it: from 1° to 2°, on
/// laps without fixes) is followed within a minute and a half: σ within 15 % of the new
/// one (the window's time constant is a minute: λ = 4 − 3·e^(−t/60 s)).
#[test]
fn a_compass_that_turns_noisier_midway_is_followed_within_a_minute_and_a_half() {
    let mut laps = scenario("fix-outage")
        .expect("scenario")
        .with_drive_s(180.0);
    laps.fix = None;
    let from = ALIGN_S + 60.0;
    let extra = 3f64.sqrt().to_radians();
    let r = run(
        laps,
        5,
        &SimSettings::default(),
        true,
        Some((from, extra, 90.0)),
    );
    let truth = (4.0f64 + 0.1f64.powi(2) / 12.0).sqrt().to_radians();
    let ratio = r.compass_sigma_later_rad / truth;
    assert!((ratio - 1.0).abs() < 0.15, "90 s on: {ratio} of the new σ");
    let ratio = r.compass_sigma_rad / truth;
    assert!(
        (ratio - 1.0).abs() < 0.15,
        "at the end: {ratio} of the new σ"
    );
}

/// Four scenarios of a cell.
const CELL: [&str; 4] = ["circles50", "figure8", "slalom", "umbmark-ccw"];

/// `runs` runs of `ekf` from seed 11 on each scenario of [`CELL`]: (per-scenario mean
/// NEES, per-scenario mean ln NEES).
fn cell(settings: &SimSettings, learning: bool, runs: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    CELL.iter()
        .map(|name| {
            (0..runs)
                .map(|i| {
                    let r = run(
                        scenario(name).expect("scenario"),
                        11 + i,
                        settings,
                        learning,
                        None,
                    );
                    (r.nees, r.log_nees)
                })
                .unzip()
        })
        .unzip()
}

/// The pooled test and the pooled log test of a cell's runs.
fn pooled(per_scenario: &(Vec<Vec<f64>>, Vec<Vec<f64>>)) -> (NeesSummary, NeesSummary) {
    fn slices(v: &[Vec<f64>]) -> Vec<&[f64]> {
        v.iter().map(Vec::as_slice).collect()
    }
    (
        NeesSummary::pooled(&slices(&per_scenario.0)).expect("runs"),
        NeesSummary::pooled_log(&slices(&per_scenario.1)).expect("runs"),
    )
}

/// The pooled tests' power on the real filter, 20 runs on each of four scenarios: a
/// compass 2.5 times as noisy as told, the learning off, is flagged; told the truth, or
/// learning, it is not. A few runs of NEES near 30–80 (the gate refusing the readings
/// it should take) make the mean test's interval wide (5 runs: lower end 2.8, not
/// flagged); the log test sees the misstatement too (its mean well above the told
/// compass's interval) but measures the geometric mean of a factor that varies over the
/// runs, and has no more power here (`docs/estimation.md`, "Consistency").
#[test]
fn the_pooled_tests_flag_a_compass_misstated_and_pass_it_learnt() {
    let (mean, log) = pooled(&cell(&compass(2.5), false, 20));
    eprintln!("compass 2.5°, told 1°: pooled {mean:?}, log {log:?}");
    let (mean_told, log_told) = pooled(&cell(&compass(1.0), false, 20));
    eprintln!("compass as told: pooled {mean_told:?}, log {log_told:?}");
    let (mean_learnt, log_learnt) = pooled(&cell(&compass(2.5), true, 20));
    eprintln!("compass 2.5°, learnt: pooled {mean_learnt:?}, log {log_learnt:?}");
    assert_eq!(mean.verdict(), Verdict::Overconfident, "{mean:?}");
    assert!(log.mean > log_told.upper, "{log:?} {log_told:?}");
    for s in [mean_told, log_told, mean_learnt, log_learnt] {
        assert_ne!(s.verdict(), Verdict::Overconfident, "{s:?}");
    }
}
