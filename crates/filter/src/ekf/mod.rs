//! `ekf`: the project's best online estimator.
//!
//! State (x, y, θ, u, b, k, c, b_c, g): R's pose, R's speed along its travel direction
//! β = −kφ as odometry reads it (u = (1 + k)·v), the gyro's rate bias b, the odometry's
//! distance scale error k (Δs_odo = (1 + k)·Δs, and its turns as well:
//! Δθ_odo = (1 + k)·Δθ + c·Δs_odo), its yaw bias per metre c (unequal radii left and
//! right), the compass's bias b_c and the gyro's scale error g (ω_g = (1 + g)·ω + b).
//! The start pose is as uncertain as the calibration's `start` says.
//!
//! - Predict: θ advances by the gyro's rate less its bias, (ω̄_g − b)·dt/(1 + g), ω̄_g
//!   the mean of this frame's and the last frame's samples; the pose follows the arc of
//!   u·dt/(1 + k).
//!   A saturated or lost gyro sample (outside the linear range, NaN volts) makes
//!   odometry stand in, Δθ = Δθ_odo − c·Δs_odo, with its own, larger heading noise.
//!   At standstill (no count on any wheel for a few frames) the heading is held.
//! - Updates: every frame the least-squares odometry's speed measures u; every
//!   yaw window the odometry's heading change measures the gyro's,
//!   (1 + k)·(∫ω̄_g − b·T)/(1 + g) + c·S; both behind chi-square gates, which is what
//!   rejects an encoder glitch. At standstill, v = 0 and the gyro's rate = b
//!   (zero-velocity update: the bias is learnt there), and the spread of the samples
//!   measures the gyro's white noise, which replaces the configured one once a second
//!   of them is in (the alignment). The compass, when enabled, measures θ + b_c behind
//!   its gate. A position fix measures the calibration's point on the body,
//!   (x, y) + R(θ)·l, behind a χ² gate that refuses multipath jumps; a run of refused
//!   fixes that agree with each other re-acquires instead (the filter is wrong, not
//!   they). No fix, no update.

mod adaptive_noise;
mod blind;
pub mod model_input;
mod settings;
mod shape;
mod steps;

pub use adaptive_noise::{LearntNoise, NoiseLearning, NoiseScale};
pub use settings::EkfSettings;

use crate::calibration::{Calibration, FixPrior};
use crate::error::FilterError;
use crate::estimator::{Estimate, Estimator};
use crate::gate::Gate;
use crate::gaussian::Gaussian;
use crate::input::{elapsed, quantization_variances, WheelReader};
use crate::kalman::{ExtendedKalman, UpdateCounts};
use nalgebra::{SMatrix, SVector};
use odocab_model::slip::SlideModel;
use odocab_model::{
    DriveCommand, GyroCalibration, Pose2, SensorFrame, Time, Vehicle, WheelOdometry,
};

/// Number of states.
pub const STATES: usize = 9;
/// Index of x, m.
pub const X: usize = 0;
/// Index of y, m.
pub const Y: usize = 1;
/// Index of θ, rad.
pub const THETA: usize = 2;
/// Index of R's speed as odometry reads it, u = (1 + k)·v, m/s.
pub const SPEED: usize = 3;
/// Index of the gyro's bias, rad/s.
pub const BIAS: usize = 4;
/// Index of the odometry's distance scale error.
pub const SCALE: usize = 5;
/// Index of the odometry's yaw bias per metre, rad/m.
pub const CURVATURE: usize = 6;
/// Index of the compass's bias, rad.
pub const COMPASS_BIAS: usize = 7;
/// Index of the gyro's scale error.
pub const GYRO_SCALE: usize = 8;

/// How often each path was taken, for tests and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EkfDiagnostics {
    /// Frames with the heading from the gyro.
    pub gyro_frames: u64,
    /// Frames with the heading from odometry, the gyro being saturated or lost.
    pub fallback_frames: u64,
    /// Frames with neither: heading held with growing variance.
    pub blind_frames: u64,
    /// Frames at standstill.
    pub still_frames: u64,
    /// Moving frames in which the wheels slid (odometry's yaw off the model's beyond
    /// the dead band: blind.rs).
    pub slide_frames: u64,
    /// Odometry speed measurements refused by the gate.
    pub speed_gated: u64,
    /// Odometry yaw windows refused by the gate.
    pub yaw_gated: u64,
    /// Compass readings refused by the gate.
    pub compass_gated: u64,
    /// Position fixes absorbed by the gate.
    pub fix_accepted: u64,
    /// Position fixes refused by the gate.
    pub fix_gated: u64,
    /// Re-acquisitions: runs of refused fixes that agreed with each other, after which
    /// the position's covariance was widened and the last of them absorbed.
    pub fix_reacquired: u64,
}

/// The run of consecutive fixes the gate refused: how many, and the last one's
/// innovation, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RefusedFixes {
    count: u32,
    last: [f64; 2],
}

/// The gyro's samples at standstill, pooled over the stops: their variance about each
/// stop's own mean is the gyro's white noise (the bias barely walks in a stop).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct StillNoise {
    /// Sum of squared deviations of the stops before this one.
    pooled_m2: f64,
    /// Their degrees of freedom.
    pooled_dof: f64,
    /// The current stop (Welford).
    n: f64,
    mean: f64,
    m2: f64,
}

impl StillNoise {
    fn add(&mut self, rate: f64) {
        self.n += 1.0;
        let d = rate - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (rate - self.mean);
    }

    /// Closes the current stop.
    fn moved(&mut self) {
        if self.n > 1.0 {
            self.pooled_m2 += self.m2;
            self.pooled_dof += self.n - 1.0;
        }
        (self.n, self.mean, self.m2) = (0.0, 0.0, 0.0);
    }

    /// The white noise of one sample, rad/s, once `min_dof` samples are in.
    fn sigma(&self, min_dof: f64) -> Option<f64> {
        let dof = self.pooled_dof + (self.n - 1.0).max(0.0);
        (dof >= min_dof).then(|| ((self.pooled_m2 + self.m2) / dof).sqrt())
    }
}

/// The yaw comparison window being accumulated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct YawWindow {
    gyro_rad: f64,
    odometry_rad: f64,
    distance_m: f64,
    duration_s: f64,
    frames: u32,
    /// The largest |β| of its frames, rad.
    beta_rad: f64,
    /// The slide's yaw error over it, Σ σ_ω·dt, rad (blind.rs).
    slide_rad: f64,
}

/// The project's EKF (see the module documentation).
#[derive(Clone, Debug)]
pub struct Ekf {
    vehicle: Vehicle,
    odometry: WheelOdometry,
    gyro: GyroCalibration,
    settings: EkfSettings,
    quantization: (f64, f64),
    odometry_gate: Gate,
    compass_gate: Gate,
    fix_gate: Gate,
    fix: FixPrior,
    refused_fixes: RefusedFixes,
    reader: WheelReader,
    last_rate: Option<f64>,
    window: YawWindow,
    still_noise: StillNoise,
    gyro_sigma_rad_s: f64,
    noise: LearntNoise,
    time: Option<Time>,
    filter: ExtendedKalman<STATES>,
    slide: SlideModel,
    slide_watch: blind::SlideWatch,
    gyro_nonlinearity_fs: f64,
    shape_watch: shape::ShapeWatch,
    /// Variance the gyro's shape adds to the bias at the next prediction, (rad/s)².
    shape_variance_pending: f64,
    diagnostics: EkfDiagnostics,
    name: &'static str,
    /// Keep each frame's prediction for a smoother ([`Ekf::keeping_predictions`]).
    keep_predictions: bool,
    prediction: Option<Prediction>,
}

/// A frame's time update as a smoother needs it: the predicted belief and the pose's
/// three rows of F (the rest of F is the identity).
pub type Prediction = (Gaussian<STATES>, SMatrix<f64, 3, STATES>);

impl Ekf {
    /// `ekf` with the default settings, starting at `start` (as uncertain as the
    /// calibration's `start`).
    pub fn new(calibration: &Calibration, start: Pose2) -> Result<Ekf, FilterError> {
        Ekf::with_settings(calibration, start, EkfSettings::calibrated(calibration))
    }

    /// `ekf` with other settings.
    pub fn with_settings(
        calibration: &Calibration,
        start: Pose2,
        settings: EkfSettings,
    ) -> Result<Ekf, FilterError> {
        let vehicle = calibration.vehicle.clone();
        let mut x0 = SVector::<f64, STATES>::zeros();
        x0[X] = start.x;
        x0[Y] = start.y;
        x0[THETA] = start.theta;
        x0[BIAS] = calibration.gyro_bias_rad_s;
        let mut var = SVector::<f64, STATES>::zeros();
        [var[X], var[Y], var[THETA]] = calibration.start.variances();
        var[GYRO_SCALE] = calibration.gyro_scale_sigma.powi(2);
        var[SPEED] = 1e-4;
        var[BIAS] = calibration.gyro_bias_sigma_rad_s.powi(2);
        var[SCALE] = calibration.scale_sigma.powi(2);
        var[CURVATURE] = calibration.curvature_sigma_rad_m.powi(2);
        var[COMPASS_BIAS] = settings.compass_bias_sigma_rad.powi(2);
        let initial = Gaussian::new(x0, SMatrix::from_diagonal(&var))?;
        let compass_gate = Gate::probability(1, settings.compass_gate)?;
        let fix_gate = Gate::probability(2, settings.fix_gate)?;
        Ok(Ekf {
            odometry: WheelOdometry::new(&vehicle),
            reader: WheelReader::new(&vehicle)?.with_steer(calibration.steer),
            slide: SlideModel::new(&vehicle, settings.mass_kg, settings.cornering_n_per_rad),
            quantization: quantization_variances(&vehicle),
            gyro: calibration.gyro,
            odometry_gate: Gate::probability(1, settings.odometry_gate)?,
            compass_gate,
            fix_gate,
            fix: calibration.fix,
            refused_fixes: RefusedFixes::default(),
            settings,
            vehicle,
            last_rate: None,
            window: YawWindow::default(),
            still_noise: StillNoise::default(),
            gyro_sigma_rad_s: settings.gyro_sigma_rad_s,
            noise: LearntNoise::new(&settings.noise_learning, compass_gate, fix_gate),
            time: None,
            filter: ExtendedKalman::new(initial),
            slide_watch: blind::SlideWatch::default(),
            gyro_nonlinearity_fs: calibration.gyro_nonlinearity_fs,
            shape_watch: shape::ShapeWatch::default(),
            shape_variance_pending: 0.0,
            diagnostics: EkfDiagnostics::default(),
            name: "ekf",
            keep_predictions: false,
            prediction: None,
        })
    }

    /// The same filter under another name (`ekf-oracle` when given true parameters).
    pub fn named(mut self, name: &'static str) -> Ekf {
        self.name = name;
        self
    }

    /// The same filter keeping each frame's prediction for [`Ekf::take_prediction`]
    /// (what a smoother runs on).
    pub fn keeping_predictions(mut self) -> Ekf {
        self.keep_predictions = true;
        self
    }

    /// The time update of the last frame, if it had one and predictions are kept.
    pub fn take_prediction(&mut self) -> Option<Prediction> {
        self.prediction.take()
    }

    /// The full belief (see the state indices).
    pub fn belief(&self) -> &Gaussian<STATES> {
        self.filter.state()
    }

    /// The core's update counts.
    pub fn counts(&self) -> UpdateCounts {
        self.filter.counts()
    }

    /// How often each path was taken.
    pub fn diagnostics(&self) -> EkfDiagnostics {
        self.diagnostics
    }

    /// The white noise of one gyro sample in use, rad/s: measured at standstill once
    /// enough samples are in, the settings' before.
    pub fn gyro_sigma_rad_s(&self) -> f64 {
        self.gyro_sigma_rad_s
    }

    /// The absolute sensors' noise learnt so far.
    pub fn learnt_noise(&self) -> &LearntNoise {
        &self.noise
    }

    /// The compass's σ in use, rad: the settings' scaled by what was learnt.
    pub fn compass_sigma_rad(&self) -> f64 {
        self.settings.compass_sigma_rad * self.noise.compass.scale().sqrt()
    }

    /// The gyro's rate for `volts` if it is usable: finite and inside the linear range
    /// less the margin.
    fn gyro_rate(&self, volts: f64) -> Option<f64> {
        let rate = self.gyro.rate_rad_s(volts);
        let limit = self.gyro.linear_range_rad_s - self.settings.saturation_margin_rad_s;
        (rate.is_finite() && rate.abs() <= limit).then_some(rate)
    }
}

impl Estimator for Ekf {
    fn name(&self) -> &'static str {
        self.name
    }

    fn update(&mut self, frame: &SensorFrame, _command: &DriveCommand) -> Result<(), FilterError> {
        let dt = elapsed(self.time, frame.time)?;
        let (reader, step) = self.reader.read(&self.vehicle, &self.odometry, frame)?;
        let rate = self.gyro_rate(frame.gyro_v);
        self.prediction = None;
        if dt > 0.0 {
            self.step(&step, rate, frame, dt)?;
        } else if let Some(fix) = &frame.fix {
            // The first frame (no time step to predict over) still has its fix.
            self.fix_update(fix, true);
        }
        self.reader = reader;
        self.last_rate = rate;
        self.time = Some(frame.time);
        Ok(())
    }

    fn estimate(&self) -> Estimate {
        Estimate::from_belief(self.time, self.filter.state())
    }

    fn fix_gate_counts(&self) -> Option<crate::FixGateCounts> {
        let d = self.diagnostics;
        Some(crate::FixGateCounts {
            accepted: d.fix_accepted,
            gated: d.fix_gated,
            reacquired: d.fix_reacquired,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standstill_noise_is_the_pooled_variance_about_each_stops_own_mean() {
        // Stop 1: 1, 2, 3 (mean 2, squared deviations 2, 2 dof); a one-sample
        // stop (no dof); stop 3: 10, 14 (mean 12, squared deviations 8, 1 dof). Pooled:
        // 10 over 3 dof.
        let mut noise = StillNoise::default();
        for rate in [1.0, 2.0, 3.0] {
            noise.add(rate);
        }
        // The current stop counts before it closes: 2 over 2 dof.
        assert_eq!(noise.sigma(2.0), Some(1.0));
        noise.moved();
        noise.moved(); // a moving frame after another: nothing to close
        noise.add(100.0);
        noise.moved();
        noise.add(10.0);
        assert_eq!(noise.sigma(2.0), Some(1.0), "a lone sample adds no dof");
        noise.add(14.0);
        let pooled = (10.0f64 / 3.0).sqrt();
        let sigma = noise.sigma(3.0).expect("3 dof are in");
        assert!((sigma - pooled).abs() < 1e-15, "{sigma} vs {pooled}");
        assert_eq!(noise.sigma(4.0), None, "not yet 4 dof");
        noise.moved();
        let sigma = noise.sigma(3.0).expect("closed stops still count");
        assert!((sigma - pooled).abs() < 1e-15, "{sigma} vs {pooled}");
    }
}
