//! `ekf-smoother` on synthetic frames (tests/common): what the data after a frame
//! teaches about it reaches it, every frame is settled once, in order, at least the
//! lag late, and the smoothed belief is never less certain than the filtered one.

mod common;

use common::{drive, straight, with_compass, Drive};
use odocab_filter::{Calibration, Ekf, EkfSettings, EkfSmoother, Estimate, Estimator, FilterError};
use odocab_model::{Pose2, Vehicle};

/// A straight 20 s drive with a compass reading every 0.1 s, and `ekf` started 3° off
/// (told 5°) with a compass it trusts (bias prior 0.5°).
fn compass_drive() -> (Drive, Ekf) {
    let cycab = Vehicle::cycab();
    let mut d = drive(&cycab, &straight(1.5, 20.0), 0.0, None);
    with_compass(&mut d, 50);
    let mut cal = Calibration::nominal(&cycab);
    cal.start.heading_sigma_rad = 5f64.to_radians();
    let settings = EkfSettings {
        mass_kg: 0.0,
        compass_bias_sigma_rad: 0.5f64.to_radians(),
        ..EkfSettings::default()
    };
    let start = Pose2::new(0.0, 0.0, -3f64.to_radians());
    let ekf = Ekf::with_settings(&cal, start, settings).expect("valid");
    (d, ekf)
}

/// Feeds every frame; returns the filter's estimate after each and the smoother's
/// settled estimates, with the number of frames in when each was settled.
fn run(d: &Drive, ekf: &Ekf, lag_s: f64) -> (Vec<Estimate>, Vec<(usize, Estimate)>) {
    let mut filter = ekf.clone();
    let mut smoother = EkfSmoother::with_lag(ekf.clone(), lag_s).expect("valid lag");
    assert!(smoother.is_delayed() && !filter.is_delayed());
    let (mut filtered, mut settled) = (Vec::new(), Vec::new());
    for (k, (f, c)) in d.frames.iter().zip(&d.commands).enumerate() {
        filter.update(f, c).expect("a good frame");
        smoother.update(f, c).expect("a good frame");
        filtered.push(filter.estimate());
        assert_eq!(smoother.estimate(), filter.estimate(), "online, it is ekf");
        while let Some(e) = smoother.settled() {
            settled.push((k + 1, e));
        }
    }
    smoother.finish();
    while let Some(e) = smoother.settled() {
        settled.push((d.frames.len(), e));
    }
    (filtered, settled)
}

#[test]
fn the_start_heading_the_compass_finds_later_is_the_smoothers_from_the_first_frame() {
    let (d, ekf) = compass_drive();
    let (filtered, settled) = run(&d, &ekf, 10.0);
    let error = |e: &Estimate, k: usize| e.pose.error_to(d.truth[k]).theta.to_degrees().abs();
    // The filter starts on its prior; the smoother already knows what the compass said.
    assert!(
        error(&filtered[0], 0) > 2.9,
        "filter {}",
        error(&filtered[0], 0)
    );
    assert!(
        error(&settled[0].1, 0) < 0.3,
        "smoother {}",
        error(&settled[0].1, 0)
    );
    let mean = |errors: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = errors.collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let first_second = 500;
    let f = mean(&mut (0..first_second).map(|k| error(&filtered[k], k)));
    let s = mean(&mut (0..first_second).map(|k| error(&settled[k].1, k)));
    assert!(
        s < f / 5.0,
        "mean heading error over the first second: {s}° against {f}°"
    );
}

#[test]
fn every_frame_is_settled_once_in_order_a_lag_late_and_no_less_certain() {
    let (d, ekf) = compass_drive();
    let lag = 2.0;
    let (filtered, settled) = run(&d, &ekf, lag);
    assert_eq!(settled.len(), d.frames.len());
    for (k, (frames_in, e)) in settled.iter().enumerate() {
        assert_eq!(e.time, d.frames[k].time, "frame {k} in order");
        if *frames_in < d.frames.len() {
            let newest = d.frames[frames_in - 1].time;
            let after = (newest - e.time).as_secs_f64();
            assert!(
                (lag..2.0 * lag + 0.01).contains(&after),
                "frame {k} settled {after} s before the newest"
            );
        }
        let (s, f) = (
            e.covariance.expect("covariance"),
            filtered[k].covariance.expect("covariance"),
        );
        for i in 0..3 {
            assert!(
                s[(i, i)] <= f[(i, i)] * (1.0 + 1e-9) + 1e-18,
                "frame {k}: smoothed variance {i} {} above the filtered {}",
                s[(i, i)],
                f[(i, i)]
            );
        }
    }
    // The newest frame has no future: there the smoother is the filter.
    let last = settled.last().expect("settled").1;
    assert_eq!(last, *filtered.last().expect("filtered"));
}

#[test]
fn a_refused_frame_leaves_the_smoother_as_it_was_and_a_bad_lag_is_refused() {
    let (d, ekf) = compass_drive();
    let mut smoother = EkfSmoother::with_lag(ekf.clone(), 1.0).expect("valid");
    let none = odocab_model::DriveCommand::default();
    for f in &d.frames[..10] {
        smoother.update(f, &none).expect("a good frame");
    }
    let held = smoother.smoother().held();
    let result = smoother.update(&d.frames[3], &none);
    assert!(matches!(result, Err(FilterError::TimeBackwards { .. })));
    assert_eq!(smoother.smoother().held(), held);
    for bad in [f64::NAN, -1.0, f64::INFINITY] {
        assert!(matches!(
            EkfSmoother::with_lag(ekf.clone(), bad),
            Err(FilterError::InvalidSetting { .. })
        ));
    }
}

#[test]
fn the_smoother_answers_to_ekf_smoother() {
    // The name the evaluation's registry builds it under and the tables print.
    let cycab = Vehicle::cycab();
    let smoother = EkfSmoother::new(&Calibration::nominal(&cycab), Pose2::default())
        .expect("the nominal calibration is valid");
    assert_eq!(smoother.name(), "ekf-smoother");
}
