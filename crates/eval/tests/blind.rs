//! `ekf` in a driver's worst case, the grip limit off (issue 22, item 4): the
//! `full-lock` scenario, 20 km/h at full lock for 15 s, takes the yaw rate beyond the
//! gyro's range and the tyres into slide. `ekf` must say how blind it is: its NEES
//! within twice the top of the tolerance band, the truth inside its 95 % position
//! ellipse about as often as it claims. Seeds 101–103 (the slide's constants were set
//! on seeds 1–3).

use odocab_calib::CalibrationFile;
use odocab_eval::calibration_drive::GyroBench;
use odocab_eval::metrics::{nees, NEES_TOLERANCE};
use odocab_filter::{
    chi_square_quantile, Calibration, Ekf, EkfDiagnostics, EkfSettings, Estimator, StartPrior,
};
use odocab_model::{Vehicle, WheelLaw};
use odocab_sim::{scenario, SimConfig, SimSettings, Simulator, ALIGN_S};
use std::sync::OnceLock;

/// The default simulated vehicle (its gyro unit curved and asymmetric), from a
/// surveyed start: the slide, not the start, is under test.
fn settings() -> SimSettings {
    SimConfig::default()
        .check()
        .expect("valid settings")
        .with_surveyed_start()
}

/// The gyro as the lab's bench characterized it, the nominal radii. Made once.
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

/// One run: `ekf`'s NEES averaged over the run at 10 Hz, the share of those instants
/// with the true position inside its 95 % ellipse, and its diagnostics.
fn run(seed: u64, ekf_settings: EkfSettings) -> (f64, f64, EkfDiagnostics) {
    let vehicle = Vehicle::cycab();
    let script = scenario("full-lock")
        .and_then(|s| s.script_aligned(&vehicle, ALIGN_S))
        .expect("script");
    let mut sim = Simulator::new(&vehicle, &settings(), WheelLaw::Separate, seed).expect("sim");
    let mut ekf = Ekf::with_settings(calibration(), sim.truth().pose, ekf_settings).expect("ekf");
    let inside = chi_square_quantile(2, 0.95).expect("quantile");
    let frames = (script.duration_s() / sim.period().as_secs_f64()).ceil() as u64;
    let (mut sum, mut covered, mut n) = (0.0, 0u32, 0u32);
    let mut command = script.command_at(sim.frame().time);
    for i in 1..=frames {
        let frame = *sim.step(&command);
        ekf.update(&frame, &command).expect("frame");
        command = script.command_at(sim.frame().time);
        if i % 50 == 0 {
            let (e, truth) = (ekf.estimate(), sim.truth().pose);
            sum += nees(&e, truth).expect("covariance");
            let p = e.covariance.expect("covariance");
            let (dx, dy) = (truth.x - e.pose.x, truth.y - e.pose.y);
            let det = p[(0, 0)] * p[(1, 1)] - p[(0, 1)] * p[(1, 0)];
            let d2 = (p[(1, 1)] * dx * dx - 2.0 * p[(0, 1)] * dx * dy + p[(0, 0)] * dy * dy) / det;
            covered += u32::from(d2 <= inside);
            n += 1;
        }
    }
    (
        sum / f64::from(n),
        f64::from(covered) / f64::from(n),
        ekf.diagnostics(),
    )
}

#[test]
fn at_full_lock_and_full_speed_ekf_knows_it_is_blind() {
    let band_top = 3.0 * NEES_TOLERANCE;
    let defaults = EkfSettings::calibrated(calibration());
    for seed in 101..=103 {
        let (mean, coverage, d) = run(seed, defaults);
        eprintln!("seed {seed}: mean NEES {mean:.2}, inside the 95 % ellipse {coverage:.2}");
        // Seconds beyond the gyro's range, on odometry's heading, and seen sliding.
        assert!(d.fallback_frames > 5000 && d.slide_frames > 5000, "{d:?}");
        assert!(mean < 2.0 * band_top, "seed {seed}: mean NEES {mean}");
        assert!(
            coverage > 0.85,
            "seed {seed}: inside the 95 % ellipse {coverage}"
        );
    }
    // Blind to the slide (σ_ω = 0), the same filter is off by thousands.
    let (mean, _, _) = run(
        101,
        EkfSettings {
            slide_gain: 0.0,
            ..defaults
        },
    );
    assert!(mean > 100.0 * band_top, "mean NEES {mean}");
}
