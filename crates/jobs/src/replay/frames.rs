//! A CSV run's samples as the sensor frames the vehicle would have given: its wheels as
//! the vehicle's wrapping encoder counters, whether the run logged counts or rim speeds;
//! a sample's position fix as the frame's fix.
//!
//! A logged speed v_k (m/s) is taken as the wheel's travel over the interval that ends
//! at its sample, divided by that interval (what a logger that differences its encoder
//! gives back), so the travel is Σ v_k (t_k − t_{k−1}); it is counted at the vehicle's
//! own encoder resolution, the running travel rounded to the nearest count with the
//! remainder kept. So the frames' counts are within half a count of the logged travel at
//! every sample and never drift (0.15 mm on the Cycab, 1 cm on the car's 96-count ABS
//! rings), and the estimators see the quantization their noise models assume for that
//! vehicle. For speeds sampled at an instant, the trapezoid rule (the odometry
//! calibration's) would differ by half a sample's travel at most: the two sums differ
//! by (v_first − v_last)·Δt/2, which telescopes. The counts use the vehicle's nominal radius, so a calibration's radius
//! then acts on the logged speed as its scale.

use crate::error::{bail, Result};
use odocab_model::run::{RecordedRun, RunSample, WheelSignal, RUN_WHEELS};
use odocab_model::{PositionFix, SensorFrame, Time, Vehicle};
use std::f64::consts::TAU;

/// The run's samples as frames.
pub fn frames(run: &RecordedRun, vehicle: &Vehicle) -> Result<Vec<SensorFrame>> {
    let encoder = vehicle.encoder();
    let modulus = 1i128 << encoder.counter_bits;
    // Per wheel: counts per metre of a logged speed (None: logged counts, or absent).
    let mut per_metre = [None; RUN_WHEELS.len()];
    for (i, id) in RUN_WHEELS.iter().enumerate() {
        match run.signals.wheels[i] {
            Some(WheelSignal::SpeedMS) => {
                per_metre[i] = vehicle
                    .wheel(*id)
                    .map(|w| f64::from(encoder.counts_per_rev) / (TAU * w.radius_m));
            }
            Some(WheelSignal::Counts { counts_per_rev }) if counts_per_rev != f64::from(encoder.counts_per_rev) => bail!(
                "wheel {}: {counts_per_rev} counts per revolution, the vehicle's encoders have {} (give the vehicle with --config)",
                id.name(),
                encoder.counts_per_rev
            ),
            _ => {}
        }
    }
    // Per speed wheel: the travel so far (m), the time of its last sample and its count.
    let mut travel: [Option<(f64, f64, i128)>; RUN_WHEELS.len()] = [None; RUN_WHEELS.len()];
    // A step the short way round the counter must stay under half its range.
    let half_range = modulus / 2;
    let mut frames = Vec::with_capacity(run.samples.len());
    for s in &run.samples {
        let mut encoders = vehicle.per_wheel(|_| None);
        for (i, id) in RUN_WHEELS.iter().enumerate() {
            let value = s.wheels[i];
            if !value.is_finite() {
                continue;
            }
            let count = match per_metre[i] {
                None => value as i128,
                Some(counts_per_metre) => {
                    let (metres, last_count) = match travel[i] {
                        Some((metres, last_s, last_count)) => {
                            (metres + value * (s.time_s - last_s), last_count)
                        }
                        None => (0.0, 0),
                    };
                    let count = (metres * counts_per_metre).round() as i128;
                    if (count - last_count).abs() >= half_range {
                        bail!(
                            "wheel {}: {:.3} m at t = {} s since its last speed, beyond what the vehicle's {}-bit counters carry between two frames",
                            id.name(),
                            (count - last_count) as f64 / counts_per_metre,
                            s.time_s,
                            encoder.counter_bits
                        );
                    }
                    travel[i] = Some((metres, s.time_s, count));
                    count
                }
            };
            // The continuous count back to the hardware's wrapping counter.
            encoders.set(*id, Some(count.rem_euclid(modulus) as u64));
        }
        frames.push(SensorFrame {
            time: Time::from_nanos((s.time_s * 1e9).round() as i64),
            encoders,
            steer_rad: s.steer,
            gyro_v: s.gyro,
            compass_rad: s.compass_rad.is_finite().then_some(s.compass_rad),
            battery_v: f64::NAN,
            fix: fix(s),
        });
    }
    Ok(frames)
}

/// The sample's position fix, its σ when the receiver gave one (the calibration's
/// `[fix]` gives the σ of the others, and the lever arm of all).
fn fix(s: &RunSample) -> Option<PositionFix> {
    (s.fix_x_m.is_finite() && s.fix_y_m.is_finite()).then(|| PositionFix {
        x_m: s.fix_x_m,
        y_m: s.fix_y_m,
        sigma_m: s.fix_sigma_m.is_finite().then_some(s.fix_sigma_m),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use odocab_model::encoder::EncoderCounter;
    use odocab_model::run::{wheel_index, RunSignals};
    use odocab_model::WheelId;

    /// A Cycab run logging its rear-right wheel's speed at 100 Hz: 1 m/s for 1 s then
    /// −1 m/s for 2 s, the sample at 1.5 s lost.
    fn speed_run(dt: f64, samples: usize) -> RecordedRun {
        let mut signals = RunSignals::default();
        signals.wheels[wheel_index(WheelId::RearRight)] = Some(WheelSignal::SpeedMS);
        let samples = (0..samples)
            .map(|k| {
                let t = k as f64 * dt;
                let mut s = RunSample::empty(t);
                s.steer = 0.0;
                s.wheels[wheel_index(WheelId::RearRight)] = match k {
                    150 => f64::NAN,
                    _ if t <= 1.0 + 1e-9 => 1.0,
                    _ => -1.0,
                };
                s
            })
            .collect();
        RecordedRun {
            source: "speeds".into(),
            signals,
            samples,
            truth: Vec::new(),
            truth_has_heading: false,
        }
    }

    /// The counters, unwrapped and turned back into metres with the nominal radius, give
    /// Σ v_k Δt_k to within half a count at every sample, across the lost one (its
    /// interval goes to the next sample) and the 16-bit counter's wrap below 0.
    #[test]
    fn logged_speeds_become_counts_within_half_a_count_of_the_travel() {
        let cycab = Vehicle::cycab();
        let r = cycab.wheel(WheelId::RearRight).expect("rr").radius_m;
        let metre_per_count = TAU * r / f64::from(cycab.encoder().counts_per_rev);
        let run = speed_run(0.01, 301);
        let frames = frames(&run, &cycab).expect("converts");
        let mut counter = EncoderCounter::new(cycab.encoder().counter_bits).expect("bits");
        let mut travel = 0.0;
        let mut last_t = 0.0;
        for (k, (f, s)) in frames.iter().zip(&run.samples).enumerate() {
            let raw = f.encoders.get(WheelId::RearRight).flatten();
            if k == 150 {
                assert_eq!(raw, None, "a lost speed is a missed reading");
                continue;
            }
            let v = s.wheel(WheelId::RearRight);
            if k > 0 {
                travel += v * (s.time_s - last_t);
            }
            last_t = s.time_s;
            counter.update(raw.expect("read")).expect("short way round");
            let counted = counter.total() as f64 * metre_per_count;
            assert!(
                (counted - travel).abs() <= metre_per_count / 2.0 + 1e-12,
                "sample {k}: {counted} m counted for {travel} m"
            );
            assert_eq!(f.encoders.get(WheelId::RearLeft).flatten(), None);
        }
        // 1 m out (3 259 counts), 2 m back: 1 m behind the start, where the counter wrapped.
        assert!((travel + 1.0).abs() < 1e-9, "{travel}");
        assert!(counter.total() < 0);
    }

    /// A sample's fix is its frame's, a `NaN` σ none (the calibration's then holds); a
    /// sample without a fix gives a frame without one.
    #[test]
    fn a_samples_fix_is_its_frames_fix() {
        let cycab = Vehicle::cycab();
        let mut run = speed_run(0.01, 3);
        run.signals.fix = true;
        for (k, sigma) in [(0, f64::NAN), (2, 0.4)] {
            let s = &mut run.samples[k];
            (s.fix_x_m, s.fix_y_m, s.fix_sigma_m) = (12.5, -7.0, sigma);
        }
        let frames = frames(&run, &cycab).expect("converts");
        let fix = |x_m, y_m, sigma_m| Some(PositionFix { x_m, y_m, sigma_m });
        assert_eq!(frames[0].fix, fix(12.5, -7.0, None));
        assert_eq!(frames[1].fix, None);
        assert_eq!(frames[2].fix, fix(12.5, -7.0, Some(0.4)));
    }

    /// A gap longer than the counter can carry in one step is refused in one line.
    #[test]
    fn a_gap_beyond_half_the_counter_is_refused() {
        let cycab = Vehicle::cycab();
        // 16-bit counters, 4096 counts per 1.257 m: 32 768 counts are 10.05 m.
        let mut run = speed_run(0.01, 3);
        run.samples[2].time_s = 12.0;
        run.samples[2].wheels[wheel_index(WheelId::RearRight)] = 1.0;
        let error = frames(&run, &cycab).expect_err("refused").to_string();
        assert!(
            error.contains("wheel rr") && error.contains("16-bit"),
            "{error}"
        );
        assert!(!error.contains('\n'));
    }
}
