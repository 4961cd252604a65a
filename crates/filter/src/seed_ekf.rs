//! `seed-ekf`: the seed's filter exactly as written (seed §5.2, digest §7), kept to
//! reproduce its finding that it barely improves on odometry, and to show why.
//!
//! State (x, y, θ, θ̇). Predict: the seed's rear-encoder odometry for (x, y, θ) and
//! θ̇ₖ₊₁ = θ̇ₖ; process noise diagonal, σ_x² = k_ss|Δs cos(θ + Δθ/2)|,
//! σ_y² = k_ss|Δs sin(θ + Δθ/2)|, σ_θ² = k_θs|Δs| + k_θθ|Δθ|, σ_θ̇² = q_rate·dt. Update:
//! the gyro's rate measures θ̇. Nothing couples θ̇ to θ (F has no θ–θ̇ term, and P starts
//! diagonal so no cross-covariance ever appears): the gyro corrects θ̇ only, and the pose
//! is the odometry's, bit for bit. That is the flaw the digest names.

use crate::calibration::Calibration;
use crate::error::FilterError;
use crate::estimator::{Estimate, Estimator};
use crate::gaussian::Gaussian;
use crate::input::{elapsed, RearReader};
use crate::kalman::ExtendedKalman;
use crate::measurement::LinearMeasurement;
use nalgebra::{Matrix1, Matrix1x4, Matrix4, Vector1, Vector4};
use odocab_model::odometry::{integrate, jacobians};
use odocab_model::{DriveCommand, GyroCalibration, Integration, Pose2, SensorFrame, Time};

/// The seed's noise constants, from its own results (digest §8): a variance that grows
/// with distance and turn so that the 1σ end errors of its 50 m runs come out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedNoise {
    /// k_ss, m²/m: 0.29 m of end error after 50 m straight, 0.29²/50.
    pub k_ss: f64,
    /// k_θs, rad²/m: 3° of heading error after 50 m straight, (3°)²/50.
    pub k_thetas: f64,
    /// k_θθ, rad²/rad: 30° of heading error after three turns (6π rad), (30°)²/(6π).
    pub k_thetatheta: f64,
    /// The rate's random walk, (rad/s)²/s ("set by hand"): 1 (rad/s²)² of yaw
    /// acceleration.
    pub q_rate: f64,
    /// The gyro's noise, rad/s (0.2 °/s per sample).
    pub gyro_sigma_rad_s: f64,
}

impl Default for SeedNoise {
    fn default() -> SeedNoise {
        SeedNoise {
            k_ss: 0.29 * 0.29 / 50.0,
            k_thetas: 3f64.to_radians().powi(2) / 50.0,
            k_thetatheta: 30f64.to_radians().powi(2) / (6.0 * std::f64::consts::PI),
            q_rate: 1.0,
            gyro_sigma_rad_s: 0.2f64.to_radians(),
        }
    }
}

/// The seed's EKF.
#[derive(Clone, Copy, Debug)]
pub struct SeedEkf {
    reader: RearReader,
    gyro: GyroCalibration,
    noise: SeedNoise,
    time: Option<Time>,
    filter: ExtendedKalman<4>,
    rate: LinearMeasurement<4, 1>,
}

impl SeedNoise {
    /// The seed's constants, with the odometry's and the gyro's noise taken from
    /// `calibration` where it measured them.
    pub fn calibrated(calibration: &Calibration) -> SeedNoise {
        let mut noise = SeedNoise::default();
        if let Some(n) = calibration.odometry_noise {
            noise.k_ss = n.k_ss;
            noise.k_thetas = n.k_theta_s;
            noise.k_thetatheta = n.k_theta_theta;
        }
        if let Some(g) = calibration.gyro_noise {
            noise.gyro_sigma_rad_s = g.white_rad_per_sqrt_s * crate::GYRO_SAMPLE_HZ.sqrt();
        }
        noise
    }
}

impl SeedEkf {
    /// The seed's filter with its noise constants, starting at `start` (as uncertain as the
    /// calibration's `start`).
    pub fn new(calibration: &Calibration, start: Pose2) -> Result<SeedEkf, FilterError> {
        SeedEkf::with_noise(calibration, start, SeedNoise::calibrated(calibration))
    }

    /// The same with other noise constants.
    pub fn with_noise(
        calibration: &Calibration,
        start: Pose2,
        noise: SeedNoise,
    ) -> Result<SeedEkf, FilterError> {
        let x0 = Vector4::new(start.x, start.y, start.theta, 0.0);
        let [vx, vy, vtheta] = calibration.start.variances();
        let p0 = Matrix4::from_diagonal(&Vector4::new(vx, vy, vtheta, 0.1));
        let rate = LinearMeasurement::new(
            Matrix1x4::new(0.0, 0.0, 0.0, 1.0),
            Matrix1::new(noise.gyro_sigma_rad_s.powi(2)),
        );
        Ok(SeedEkf {
            reader: RearReader::new(&calibration.vehicle)?.with_steer(calibration.steer),
            gyro: calibration.gyro,
            noise,
            time: None,
            filter: ExtendedKalman::new(Gaussian::new(x0, p0)?),
            rate,
        })
    }

    /// The filter's full belief (x, y, θ, θ̇).
    pub fn belief(&self) -> &Gaussian<4> {
        self.filter.state()
    }

    fn predict(&mut self, frame: &SensorFrame, dt: f64) -> Result<(), FilterError> {
        let (reader, Some(inc)) = self.reader.read(frame)? else {
            return Ok(());
        };
        let x = *self.filter.state().x();
        let pose = Pose2::new(x[0], x[1], x[2]);
        let next = integrate(pose, inc, Integration::Midpoint);
        let (wrt_pose, _) = jacobians(pose, inc, Integration::Midpoint);
        let mut f = Matrix4::identity();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&wrt_pose);
        let a = pose.theta + inc.dtheta / 2.0;
        let n = &self.noise;
        let q = Matrix4::from_diagonal(&Vector4::new(
            n.k_ss * (inc.ds * a.cos()).abs(),
            n.k_ss * (inc.ds * a.sin()).abs(),
            n.k_thetas * inc.ds.abs() + n.k_thetatheta * inc.dtheta.abs(),
            n.q_rate * dt,
        ));
        self.filter
            .predict(Vector4::new(next.x, next.y, next.theta, x[3]), &f, &q)?;
        self.reader = reader;
        Ok(())
    }
}

impl Estimator for SeedEkf {
    fn name(&self) -> &'static str {
        "seed-ekf"
    }

    fn update(&mut self, frame: &SensorFrame, _command: &DriveCommand) -> Result<(), FilterError> {
        let dt = elapsed(self.time, frame.time)?;
        // `predict` commits nothing unless it succeeds.
        self.predict(frame, dt)?;
        if self.gyro.in_linear_range(frame.gyro_v) {
            let z = Vector1::new(self.gyro.rate_rad_s(frame.gyro_v));
            // A refused measurement (NaN, gated) is counted by the core and changes nothing.
            let _ = self.filter.update(&self.rate, &z);
        }
        self.time = Some(frame.time);
        Ok(())
    }

    fn estimate(&self) -> Estimate {
        Estimate::from_belief(self.time, self.filter.state())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{GyroNoise, OdometryNoise};
    use odocab_model::Vehicle;

    #[test]
    fn measured_odometry_and_gyro_noise_replace_the_seeds_constants() {
        let mut cal = Calibration::nominal(&Vehicle::cycab());
        assert_eq!(SeedNoise::calibrated(&cal), SeedNoise::default());
        cal.odometry_noise = Some(OdometryNoise {
            k_ss: 1e-3,
            k_theta_s: 2e-4,
            k_theta_theta: 3e-3,
        });
        cal.gyro_noise = Some(GyroNoise {
            white_rad_per_sqrt_s: 0.01,
            bias_walk_rad_s_per_sqrt_s: None,
        });
        let noise = SeedNoise::calibrated(&cal);
        assert_eq!(
            (noise.k_ss, noise.k_thetas, noise.k_thetatheta),
            (1e-3, 2e-4, 3e-3)
        );
        // One 500 Hz sample of an angle random walk N has σ = N·√500.
        assert!((noise.gyro_sigma_rad_s - 0.223_606_797_749_979).abs() < 1e-15);
        assert_eq!(noise.q_rate, SeedNoise::default().q_rate);
    }
}
