//! A CSV run (docs/formats.md) as a recording to replay: its samples as the sensor
//! frames the vehicle would have given (wrapping encoder counters, the steering, the
//! gyro, the compass), its truth paired with the first frame at or after each sample.

use crate::error::{bail, Context, Result};
use odocab_filter::Calibration;
use odocab_log::recording::{EstimatorSetup, Recording, RecordingHeader, TruthEntry};
use odocab_log::run_csv::Mapping;
use odocab_model::run::{GyroSignal, RecordedRun, SteerSignal};
use odocab_model::{Pose2, SensorFrame, Time, Vehicle, WheelId};
use std::collections::BTreeMap;
use std::path::Path;

/// The estimators a CSV run is replayed with by default: no oracle (no simulator), no
/// `model-ekf` (it predicts from the drive commands, which a CSV run does not have).
const DEFAULT: &[&str] = &["odometry", "seed-ekf", "ekf"];

/// Key of the recording's config saying the gyro column is a rate, not volts.
pub const GYRO_IS_RATE: &str = "gyro_signal";
/// The linear range given to a gyro logged in rad/s: notional, so that it never counts
/// as saturated (the logger's own unit clipped, if it did, before it wrote the rate).
const RATE_GYRO_RANGE_RAD_S: f64 = 1e3;

/// The |scale| a `[gyro]` characteristic of a logged rate may have: the rate's own
/// scale error, far from a voltage gyro's (the seed's 1.28 V per rad/s is inside, but it
/// is taken as no section at all).
const RATE_SCALES: std::ops::RangeInclusive<f64> = 0.5..=2.0;

/// Key saying the steering column is an encoder's counts.
pub const STEER_IS_COUNTS: &str = "steer_signal";

/// Prefix of the recording's config keys naming an estimator that cannot run on the
/// run's signals (`unavailable.seed-ekf`), with the reason as the value.
pub const UNAVAILABLE: &str = "unavailable.";

/// Key of the recording's config giving the tracked point (`DX,DY`, m) that a
/// positions-only truth follows: the estimators' poses are moved there to compare.
pub const TRACKER: &str = "tracker_m";

/// Reads `path` (through `mapping`) for the vehicle of `config`; the truth is of the
/// point `tracker` (body frame from R, m), else the `calibrated` tracked pose (point and
/// yaw, from a calibration file), else the mapping's `truth.point_m`, else R.
pub fn load(
    path: &Path,
    mapping: Option<&Path>,
    config: Option<&str>,
    tracker: Option<[f64; 2]>,
    calibrated: Option<([f64; 2], f64)>,
) -> Result<Recording> {
    let vehicle = crate::vehicle::load_vehicle(config)?;
    let mapping = mapping.map(Mapping::from_file).transpose()?;
    let run = crate::files::read_run_beside(path, mapping.as_ref(), &vehicle)?;
    from_run(
        &run,
        &vehicle,
        mapping.as_ref(),
        tracker,
        calibrated,
        &path.display().to_string(),
    )
}

/// A run already read (or simulated: `odocab_eval::bench_run::record_run`) as a
/// recording to replay, as [`load`] makes one of a file; `source` names it in messages.
pub fn from_run(
    run: &RecordedRun,
    vehicle: &Vehicle,
    mapping: Option<&Mapping>,
    tracker: Option<[f64; 2]>,
    calibrated: Option<([f64; 2], f64)>,
    source: &str,
) -> Result<Recording> {
    let vehicle = run.signals.vehicle_as_read(vehicle);
    let frames =
        crate::replay::frames::frames(run, &vehicle).with_context(|| source.to_string())?;
    let unavailable = unavailable(run, &vehicle);
    if unavailable.len() == DEFAULT.len() {
        let why: Vec<String> = unavailable
            .iter()
            .map(|(n, why)| format!("{n}: {why}"))
            .collect();
        bail!(
            "{source}: no estimator can run on this log ({})",
            why.join("; ")
        );
    }
    let mut config = BTreeMap::new();
    config.insert("command".to_string(), "csv".to_string());
    for (name, why) in &unavailable {
        config.insert(format!("{UNAVAILABLE}{name}"), why.clone());
    }
    if run.signals.gyro == Some(GyroSignal::RateRadS) {
        config.insert(GYRO_IS_RATE.into(), "rate_rad_s".into());
    }
    if run.signals.steer == Some(SteerSignal::Counts) {
        config.insert(STEER_IS_COUNTS.into(), "counts".into());
    }
    let (point, yaw) = match (tracker, calibrated) {
        (Some(p), _) => (p, 0.0),
        (None, Some(pose)) => pose,
        (None, None) => (
            mapping
                .and_then(Mapping::truth_point_m)
                .unwrap_or([0.0, 0.0]),
            0.0,
        ),
    };
    if point != [0.0, 0.0] && !run.truth_has_heading {
        config.insert(TRACKER.into(), format!("{},{}", point[0], point[1]));
    }
    let truth = match truth_of_r(run, mapping, point, yaw) {
        Ok(t) => pair(&t, &frames),
        Err(why) => {
            config.insert("truth".into(), why);
            Vec::new()
        }
    };
    // R at the first truth sample; without the truth's heading, facing +x (a guess,
    // as on a real vehicle: the ATE after alignment forgives it).
    let start = truth.first().map_or(Pose2::default(), |t| {
        let theta = if t.pose.theta.is_finite() {
            t.pose.theta
        } else {
            0.0
        };
        let at_point = config.contains_key(TRACKER);
        let (dx, dy) = if at_point {
            (point[0], point[1])
        } else {
            (0.0, 0.0)
        };
        let (s, c) = theta.sin_cos();
        Pose2::new(
            t.pose.x - (c * dx - s * dy),
            t.pose.y - (s * dx + c * dy),
            theta,
        )
    });
    let calibration = serde_json::to_string(&Calibration::nominal(&vehicle))?;
    Ok(Recording {
        header: RecordingHeader {
            software: "a CSV run".into(),
            source: source.to_string(),
            vehicle,
            estimators: DEFAULT
                .iter()
                .filter(|name| !unavailable.iter().any(|(n, _)| n == *name))
                .map(|name| EstimatorSetup {
                    name: name.to_string(),
                    calibration_json: calibration.clone(),
                    start,
                })
                .collect(),
            config,
        },
        frames,
        commands: Vec::new(),
        estimates: Vec::new(),
        end: None,
        truth,
        logs: Vec::new(),
        last_stats: None,
        damage: None,
    })
}

/// The default estimators that cannot run on what the run logged, and why: the seed's
/// `odometry` and `seed-ekf` difference the two rear wheels, and `seed-ekf` is that
/// odometry corrected by the gyro (without one it would be `odometry` again); `ekf`
/// needs one wheel the vehicle has an encoder on, and takes its heading from the wheels
/// and the steering when there is no gyro.
fn unavailable(run: &RecordedRun, vehicle: &Vehicle) -> Vec<(&'static str, String)> {
    let logged = |id: WheelId| run.signals.wheels().any(|(w, _)| w == id);
    let mut out = Vec::new();
    let rear = logged(WheelId::RearLeft) && logged(WheelId::RearRight);
    let no_rear = "it differences the two rear wheels, and the log lacks one";
    if !rear {
        out.push(("odometry", no_rear.to_string()));
    }
    if !rear {
        out.push(("seed-ekf", no_rear.to_string()));
    } else if run.signals.gyro.is_none() {
        out.push((
            "seed-ekf",
            "no gyro, which is what it adds to odometry".to_string(),
        ));
    }
    let encoder_wheel = vehicle
        .wheels()
        .iter()
        .any(|w| w.has_encoder && logged(w.id));
    if !encoder_wheel {
        out.push((
            "ekf",
            format!(
                "no logged wheel is one the vehicle {} has an encoder on",
                vehicle.name()
            ),
        ));
    }
    out
}

/// The truth as poses of R on the log's clock (or of the tracked point, without a
/// heading to place R), or why there is none to compare with. The tracked pose is at
/// `point` from R and turned by `yaw` from the body: R's heading is the truth's less
/// `yaw`, and R is `point` behind the truth along it.
fn truth_of_r(
    run: &RecordedRun,
    mapping: Option<&Mapping>,
    point: [f64; 2],
    yaw: f64,
) -> Result<Vec<(f64, Pose2)>, String> {
    if run.truth.is_empty() {
        return Err("none in the run".into());
    }
    if mapping.is_some_and(|m| !m.truth_on_log_clock()) {
        return Err(
            "on its own clock: its offset is unknown here (odocab calibrate odometry fits it)"
                .into(),
        );
    }
    if !run.truth_has_heading {
        return Ok(run
            .truth
            .iter()
            .map(|t| (t.time_s, Pose2::new(t.x_m, t.y_m, t.theta_rad)))
            .collect());
    }
    Ok(run
        .truth
        .iter()
        .map(|t| {
            let theta = t.theta_rad - yaw;
            let (s, c) = theta.sin_cos();
            let (dx, dy) = (c * point[0] - s * point[1], s * point[0] + c * point[1]);
            (t.time_s, Pose2::new(t.x_m - dx, t.y_m - dy, theta))
        })
        .collect())
}

/// Each truth sample at the first frame at or after it (one per frame), with the
/// path's length so far.
fn pair(truth: &[(f64, Pose2)], frames: &[SensorFrame]) -> Vec<TruthEntry> {
    let mut out: Vec<TruthEntry> = Vec::with_capacity(truth.len());
    let mut path = 0.0;
    let mut previous: Option<Pose2> = None;
    for &(t_s, pose) in truth {
        if let Some(p) = previous {
            path += (pose.x - p.x).hypot(pose.y - p.y);
        }
        previous = Some(pose);
        let t = Time::from_nanos((t_s * 1e9).round() as i64);
        let k = frames.partition_point(|f| f.time < t);
        let Some(frame) = frames.get(k) else { break };
        if out.last().is_some_and(|e| e.time == frame.time) {
            continue;
        }
        out.push(TruthEntry {
            time: frame.time,
            truth_time: t,
            pose,
            path_length_m: path,
        });
    }
    out
}

/// Adapts the setups to the run's signals: a gyro column in rad/s is read through the
/// calibration's `[gyro]` characteristic of that rate (a bias and a scale near ±1), or
/// the identity without one; a steering encoder needs a calibration that gives its gain.
pub fn adapt(
    config: &BTreeMap<String, String>,
    setups: &mut [odocab_eval::registry::Setup],
) -> Result<()> {
    for s in setups.iter_mut() {
        if config.contains_key(GYRO_IS_RATE) {
            let gyro = &mut s.calibration.gyro;
            if *gyro == odocab_model::GyroCalibration::seed() {
                // No [gyro] section: the seed's voltage characteristic is no rate's.
                *gyro = odocab_model::GyroCalibration {
                    zero_rate_v: 0.0,
                    scale_v_per_rad_s: 1.0,
                    linear_range_rad_s: RATE_GYRO_RANGE_RAD_S,
                    shape: None,
                };
            } else if !(RATE_SCALES.contains(&gyro.scale_v_per_rad_s.abs())) {
                bail!(
                    "the run logs the gyro's rate in rad/s, but the calibration's [gyro] scale is {} V per rad/s, a voltage characteristic: give a [gyro] calibrated on the logged rate (its scale near ±1) or none",
                    gyro.scale_v_per_rad_s
                );
            }
            // The seed datasheet's linearity is a fraction of its gyro's ±80 °/s; read
            // against this notional range it was 5 rad/s of unmodelled shape, and each
            // change of rate let ekf's bias jump by σ ≈ 0.1 rad/s (the CPM car's heading
            // −158.6° at the end instead of −3.6°). A logged rate has no datasheet here.
            s.calibration.gyro_nonlinearity_fs = 0.0;
        }
        if config.contains_key(STEER_IS_COUNTS)
            && s.calibration.steer == odocab_filter::SteerCalibration::IDENTITY
        {
            bail!("the steering is an encoder's counts: give --calibration with [odometry] steer_gain and steer_offset_rad (odocab calibrate odometry finds them)");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use odocab_filter::ekf::BIAS;
    use odocab_filter::{Ekf, EkfSettings, Estimator};
    use odocab_model::DriveCommand;

    /// A gyro logged in rad/s, read by `ekf` as `replay` sets it up: its bias's variance
    /// grows by the bias walk alone, P₀ + q·T, however the rate changes (here ±0.5 rad/s,
    /// a swing of 1 rad/s every 0.5 s for 20 s, with no other measurement to mix in).
    /// With the seed datasheet's linearity read against the notional range, each swing
    /// added 0.005² · 10³ · 1 (rad/s)²: σ ≈ 1 rad/s after 20 s.
    #[test]
    fn a_logged_rates_bias_grows_by_its_walk_alone_whatever_the_rate_does() {
        let cycab = Vehicle::cycab();
        let mut setups = vec![odocab_eval::registry::Setup {
            name: "ekf",
            calibration: Calibration::nominal(&cycab),
            start: Pose2::default(),
        }];
        let config = BTreeMap::from([(GYRO_IS_RATE.to_string(), "rate_rad_s".to_string())]);
        adapt(&config, &mut setups).expect("a rate gyro adapts");
        let calibration = &setups[0].calibration;
        let mut ekf = Ekf::new(calibration, Pose2::default()).expect("valid");
        let p0 = ekf.belief().p()[(BIAS, BIAS)];
        let dt = 0.01;
        let frames = 2000;
        for k in 0..=frames {
            let t = k as f64 * dt;
            let frame = SensorFrame {
                time: Time::from_nanos(k * 10_000_000),
                encoders: cycab.per_wheel(|_| None),
                steer_rad: 0.0,
                gyro_v: if (t / 0.5).floor() as i64 % 2 == 0 {
                    0.5
                } else {
                    -0.5
                },
                compass_rad: None,
                battery_v: f64::NAN,
                fix: None,
            };
            ekf.update(&frame, &DriveCommand::default())
                .expect("a good frame");
        }
        let walk = EkfSettings::calibrated(calibration).bias_walk_rad_s_sqrt_s;
        let expected = p0 + walk * walk * frames as f64 * dt;
        let got = ekf.belief().p()[(BIAS, BIAS)];
        assert!(
            (got - expected).abs() <= 1e-9 * expected,
            "bias variance {got:e}, P0 + q·T = {expected:e}"
        );
    }

    /// A `[gyro]` section calibrated on the logged rate (a bias of 0.01 rad/s, a scale
    /// of 0.98) is kept by `replay` where a rate column replaces the seed's voltage
    /// characteristic; one with a voltage gyro's scale is refused with one line.
    #[test]
    fn a_logged_rates_own_gyro_section_is_kept_and_a_voltage_one_refused() {
        let cycab = Vehicle::cycab();
        let config = BTreeMap::from([(GYRO_IS_RATE.to_string(), "rate_rad_s".to_string())]);
        let setup = |gyro: odocab_model::GyroCalibration| {
            let mut calibration = Calibration::nominal(&cycab);
            calibration.gyro = gyro;
            vec![odocab_eval::registry::Setup {
                name: "ekf",
                calibration,
                start: Pose2::default(),
            }]
        };
        let own = odocab_model::GyroCalibration {
            zero_rate_v: 0.01,
            scale_v_per_rad_s: 0.98,
            linear_range_rad_s: 5.0,
            shape: None,
        };
        let mut setups = setup(own);
        adapt(&config, &mut setups).expect("a rate's own section");
        assert_eq!(setups[0].calibration.gyro, own);
        assert_eq!(setups[0].calibration.gyro_nonlinearity_fs, 0.0);
        let mut setups = setup(odocab_model::GyroCalibration::seed());
        adapt(&config, &mut setups).expect("no section");
        assert_eq!(setups[0].calibration.gyro.scale_v_per_rad_s, 1.0);
        assert_eq!(setups[0].calibration.gyro.zero_rate_v, 0.0);
        let voltage = odocab_model::GyroCalibration {
            zero_rate_v: 1.65,
            scale_v_per_rad_s: 0.0067 / 1f64.to_radians(),
            ..own
        };
        let err = adapt(&config, &mut setup(voltage)).expect_err("a voltage gyro's section");
        assert!(
            err.to_string().contains("a voltage characteristic"),
            "{err}"
        );
        assert!(!err.to_string().contains('\n'), "{err}");
    }
}
