//! What an estimator is told about its vehicle: geometry, the gyro's characteristic and
//! what is known of the gyro's bias before the run. Never the simulator's truth, except
//! for `ekf-oracle`, which is given the true values through this same struct.

use crate::error::FilterError;
use odocab_model::geometry::VehicleParams;
use odocab_model::{GyroCalibration, PerWheel, Pose2, Vehicle};
use serde::{Deserialize, Serialize};

/// The rate at which the estimators sample the gyro, Hz (the seed's 1/500 s): turns an
/// angle random walk N (rad/√s) into one sample's σ = N·√f.
pub const GYRO_SAMPLE_HZ: f64 = 500.0;

/// An estimator's calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The vehicle's geometry, wheel radii and encoders as the estimator believes them.
    pub vehicle: Vehicle,
    /// The gyro's characteristic V = V0 + s·ω and its linear range (a rate-table fit).
    pub gyro: GyroCalibration,
    /// Prior mean of the gyro's rate bias at the start of the run, rad/s (0 unless known).
    pub gyro_bias_rad_s: f64,
    /// Prior standard deviation of that bias, rad/s.
    pub gyro_bias_sigma_rad_s: f64,
    /// Prior standard deviation of the odometry's distance scale error (unknown true
    /// radii), dimensionless; small when the radii are known.
    pub scale_sigma: f64,
    /// Prior standard deviation of the odometry's yaw bias per metre (unequal radii
    /// left and right), rad/m.
    pub curvature_sigma_rad_m: f64,
    /// The steering sensor's reading to φ.
    pub steer: SteerCalibration,
    /// The gyro's noise, when a static recording measured it (`odocab allan`); the
    /// estimators' own defaults otherwise.
    pub gyro_noise: Option<GyroNoise>,
    /// The seed's odometry noise constants, when a fit's residuals measured them
    /// (`odocab calibrate odometry`); the seed's own values otherwise.
    pub odometry_noise: Option<OdometryNoise>,
    /// Prior standard deviation of the gyro's scale error at the run: what the scale
    /// may have changed since the rate table (temperature, supply), dimensionless.
    #[serde(default = "default_gyro_scale_sigma")]
    pub gyro_scale_sigma: f64,
    /// How far, as a fraction of full scale, the gyro's output may depart from the
    /// straight line in use (the datasheet's linearity, for the datasheet's line); it
    /// counts only while `gyro` has no shape (a rate table's fit models it). 0 in files
    /// written before it existed.
    #[serde(default)]
    pub gyro_nonlinearity_fs: f64,
    /// How well the start pose is known.
    #[serde(default)]
    pub start: StartPrior,
    /// What is known of the position fix sensor, if the vehicle has one.
    #[serde(default)]
    pub fix: FixPrior,
}

/// A position fix sensor as its datasheet and its mounting say: the noise of a fix and
/// where its point (antenna, prism, marker) sits on the body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixPrior {
    /// Standard deviation of each coordinate of a fix that does not carry its own, m.
    pub sigma_m: f64,
    /// The point from R in the body frame, m: ahead along x, left along y (the lever
    /// arm, measured on the vehicle).
    pub lever_arm_m: [f64; 2],
}

/// Default σ of a fix, m: a single-frequency GPS receiver in the open (datasheets give
/// 2 to 2.5 m CEP; 2 m per coordinate).
pub const DEFAULT_FIX_SIGMA_M: f64 = 2.0;

impl Default for FixPrior {
    /// [`DEFAULT_FIX_SIGMA_M`], the point above R.
    fn default() -> FixPrior {
        FixPrior {
            sigma_m: DEFAULT_FIX_SIGMA_M,
            lever_arm_m: [0.0, 0.0],
        }
    }
}

impl FixPrior {
    /// The world position of the point for R's pose.
    pub fn point(&self, pose: Pose2) -> [f64; 2] {
        let (s, c) = pose.theta.sin_cos();
        let [lx, ly] = self.lever_arm_m;
        [pose.x + c * lx - s * ly, pose.y + s * lx + c * ly]
    }
}

/// How well the start pose is known: the vehicle put down on a mark by hand.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartPrior {
    /// Standard deviation of the start heading, rad.
    pub heading_sigma_rad: f64,
    /// Standard deviation of the start position, per axis, m.
    pub position_sigma_m: f64,
}

impl StartPrior {
    /// The prior variances of (x, y, θ), the start of every filter's P₀.
    pub fn variances(&self) -> [f64; 3] {
        let position = self.position_sigma_m.powi(2);
        [position, position, self.heading_sigma_rad.powi(2)]
    }

    /// A surveyed start: 1 mm and 0.01°. Never exactly zero, which would leave the
    /// covariance singular while the vehicle stands.
    pub const SURVEYED: StartPrior = StartPrior {
        heading_sigma_rad: 0.01 * std::f64::consts::PI / 180.0,
        position_sigma_m: 0.001,
    };
}

impl Default for StartPrior {
    /// 2° in heading and 1 cm in position: a vehicle lined up by eye on a mark.
    fn default() -> StartPrior {
        StartPrior {
            heading_sigma_rad: DEFAULT_START_HEADING_SIGMA_DEG.to_radians(),
            position_sigma_m: DEFAULT_START_POSITION_SIGMA_M,
        }
    }
}

fn default_gyro_scale_sigma() -> f64 {
    DEFAULT_GYRO_SCALE_SIGMA
}

/// φ = gain·reading + offset: what a steering sensor's reading stands for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteerCalibration {
    /// Gain, rad per unit of the reading (1 for a reading already in rad).
    pub gain: f64,
    /// Offset, rad.
    pub offset_rad: f64,
}

impl SteerCalibration {
    /// The reading taken as it is.
    pub const IDENTITY: SteerCalibration = SteerCalibration {
        gain: 1.0,
        offset_rad: 0.0,
    };

    /// φ for a reading.
    pub fn angle(&self, reading: f64) -> f64 {
        self.gain * reading + self.offset_rad
    }
}

/// A gyro's noise as an Allan deviation gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GyroNoise {
    /// White rate noise (angle random walk), rad/√s: a sample at rate f has σ = N·√f.
    pub white_rad_per_sqrt_s: f64,
    /// Random walk of the bias (rate random walk), rad/s per √s, when measured.
    pub bias_walk_rad_s_per_sqrt_s: Option<f64>,
}

/// The seed's odometry noise (digest §7): σ_s² = k_ss·|Δs|, σ_θ² = k_θs·|Δs| + k_θθ·|Δθ|.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// Distance noise, m²/m.
    pub k_ss: f64,
    /// Heading noise per distance, rad²/m.
    pub k_theta_s: f64,
    /// Heading noise per turn, rad²/rad.
    pub k_theta_theta: f64,
}

/// Default prior on the turn-on bias: 0.5 °/s, above the ±0.3 °/s spread of a
/// rate-table fit's zero between power cycles.
pub const DEFAULT_GYRO_BIAS_SIGMA_DEG_S: f64 = 0.5;
/// Default prior on the distance scale: 0.15 % (a 0.3 mm uncertainty on a 0.20 m rolling
/// radius: tyre flattening under load, pressure, wear).
pub const DEFAULT_SCALE_SIGMA: f64 = 0.0015;
/// Default prior on the yaw bias per metre: 2 mrad/m (0.1 % radius difference on a
/// 0.95 m track gives 1.5 mrad/m).
pub const DEFAULT_CURVATURE_SIGMA_RAD_M: f64 = 0.002;

/// Default prior on the gyro's scale at the run once a rate table measured it: 1 %. A rate table measures the scale at
/// one temperature to a few 0.01 %; a vibrating-structure gyro's scale then moves with
/// temperature and supply by a fraction of a percent per 10 K (the datasheets plot it),
/// so 1 % covers a lab-to-yard swing.
pub const DEFAULT_GYRO_SCALE_SIGMA: f64 = 0.01;
/// Default start heading uncertainty, °: a vehicle lined up by eye on a mark.
pub const DEFAULT_START_HEADING_SIGMA_DEG: f64 = 2.0;
/// Default start position uncertainty, per axis, m: the same mark.
pub const DEFAULT_START_POSITION_SIGMA_M: f64 = 0.01;

impl Calibration {
    /// The nominal calibration: the vehicle as configured, the seed's gyro
    /// characteristic, an unknown bias, and the datasheet's own uncertainty of that
    /// characteristic ([`SEED_GYRO_DATASHEET`](crate::SEED_GYRO_DATASHEET): its scale
    /// tolerance, its linearity).
    pub fn nominal(vehicle: &Vehicle) -> Calibration {
        Calibration {
            vehicle: vehicle.clone(),
            gyro: GyroCalibration::seed(),
            gyro_bias_rad_s: 0.0,
            gyro_bias_sigma_rad_s: DEFAULT_GYRO_BIAS_SIGMA_DEG_S.to_radians(),
            scale_sigma: DEFAULT_SCALE_SIGMA,
            curvature_sigma_rad_m: DEFAULT_CURVATURE_SIGMA_RAD_M,
            steer: SteerCalibration::IDENTITY,
            gyro_noise: None,
            odometry_noise: None,
            gyro_scale_sigma: crate::SEED_GYRO_DATASHEET.scale_sigma(),
            gyro_nonlinearity_fs: crate::SEED_GYRO_DATASHEET.nonlinearity_fs,
            start: StartPrior::default(),
            fix: FixPrior::default(),
        }
    }
}

/// `vehicle` with its wheels' radii replaced by `radii` (wheels absent from `radii`
/// keep theirs): the vehicle an estimator given true radii believes in.
pub fn with_wheel_radii(vehicle: &Vehicle, radii: &PerWheel<f64>) -> Result<Vehicle, FilterError> {
    let mut params = VehicleParams::of(vehicle);
    params.wheel_radius_m = vehicle
        .wheels()
        .iter()
        .map(|w| (w.id, radii.get(w.id).unwrap_or(w.radius_m)))
        .collect();
    Ok(Vehicle::new(params)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use odocab_model::WheelId;

    #[test]
    fn the_prior_variances_are_the_squared_sigmas_in_x_y_theta_order() {
        let start = StartPrior {
            heading_sigma_rad: 0.03,
            position_sigma_m: 0.2,
        };
        let [x, y, theta] = start.variances();
        assert!(
            (x - 0.04).abs() < 1e-15 && (y - 0.04).abs() < 1e-15,
            "{x} {y}"
        );
        assert!((theta - 0.0009).abs() < 1e-15, "{theta}");
    }

    #[test]
    fn a_surveyed_start_is_one_millimetre_and_a_hundredth_of_a_degree() {
        let surveyed = StartPrior::SURVEYED;
        assert_eq!(surveyed.position_sigma_m, 0.001);
        let hundredth = 0.01_f64.to_radians();
        assert!((surveyed.heading_sigma_rad - hundredth).abs() < 1e-9 * hundredth);
    }

    #[test]
    fn a_calibration_without_a_gyro_scale_sigma_assumes_one_percent() {
        // The serde default of `gyro_scale_sigma` (a calibration file written before the
        // field existed): 1 % as DEFAULT_GYRO_SCALE_SIGMA's documentation says.
        assert_eq!(default_gyro_scale_sigma(), 0.01);
    }

    #[test]
    fn the_fix_point_is_the_lever_arm_turned_by_the_heading() {
        let fix = FixPrior {
            lever_arm_m: [2.0, 1.0],
            ..FixPrior::default()
        };
        // Heading 90°: ahead is world +y, left is world −x.
        let [x, y] = fix.point(Pose2::new(10.0, 20.0, std::f64::consts::FRAC_PI_2));
        assert!(
            (x - 9.0).abs() < 1e-12 && (y - 22.0).abs() < 1e-12,
            "{x} {y}"
        );
        assert_eq!(
            FixPrior::default().point(Pose2::new(1.0, 2.0, 3.0)),
            [1.0, 2.0]
        );
    }

    #[test]
    fn a_steering_reading_is_scaled_by_the_gain_then_offset() {
        let steer = SteerCalibration {
            gain: 2.0,
            offset_rad: 0.1,
        };
        assert!((steer.angle(0.3) - 0.7).abs() < 1e-15);
        assert!((steer.angle(-0.3) + 0.5).abs() < 1e-15);
        assert_eq!(SteerCalibration::IDENTITY.angle(0.25), 0.25);
    }

    #[test]
    fn replacing_radii_keeps_everything_else() {
        let cycab = Vehicle::cycab();
        let mut radii = cycab.per_wheel(|w| w.radius_m);
        radii.set(WheelId::RearLeft, 0.1995);
        let v = with_wheel_radii(&cycab, &radii).expect("valid");
        assert_eq!(v.wheel(WheelId::RearLeft).map(|w| w.radius_m), Some(0.1995));
        assert_eq!(v.wheel(WheelId::FrontLeft), cycab.wheel(WheelId::FrontLeft));
        assert_eq!(v.encoder(), cycab.encoder());
        assert_eq!(v.wheelbase_m(), cycab.wheelbase_m());
    }
}
