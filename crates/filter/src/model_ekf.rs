//! `model-ekf`: the seed's second design (digest §7): predict with the vehicle's
//! kinematic model from the commanded speed and steering, correct with odometry.
//!
//! State (x, y, θ, v, ω): R's pose, R's speed along its travel direction β and the yaw
//! rate. Predict: (v, ω) relax towards the commanded motion (seed §3 model of the command
//! (v_F, φ)) with the servos' time constant, the pose follows the arc of (v dt, ω dt)
//! along β = −kφ of the command. Update: every frame, the least-squares odometry over
//! every encoder measures (Δs/dt, Δθ/dt) behind a chi-square gate.
//!
//! Its heading is the wheels': the tyres' scrub in a turn is one error for the whole
//! turn (odometry's yaw reads (1 + e) times the true one), which white noise on each
//! frame's yaw rate cannot stand for and nothing on board observes. The filter ignores e
//! in its estimate and considers it in its covariance: the pose's sensitivity s to e is
//! carried along (s ← ∂f/∂pose·s + ∂f/∂Δθ·Δθ), and the reported covariance is
//! P + σ_e²·s·sᵀ (consider covariance analysis).

use crate::calibration::Calibration;
use crate::error::FilterError;
use crate::estimator::{Estimate, Estimator};
use crate::gate::Gate;
use crate::gaussian::Gaussian;
use crate::input::{elapsed, quantization_variances, WheelReader};
use crate::kalman::ExtendedKalman;
use crate::linearized::Linearized;
use nalgebra::{Matrix2, Matrix2x5, SMatrix, Vector2, Vector3, Vector5};
use odocab_model::odometry::{integrate, jacobians};
use odocab_model::{
    motion, DriveCommand, Increment, Integration, Pose2, SensorFrame, Time, Vehicle, WheelOdometry,
};

/// The model-driven filter's noise and time constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelNoise {
    /// Time constant of the vehicle's response to a command, s (the servos' 0.1 s lag).
    pub response_s: f64,
    /// Random walk of v around the model, (m/s)²/s.
    pub q_speed: f64,
    /// Random walk of ω around the model, (rad/s)²/s.
    pub q_rate: f64,
    /// Along-track position noise, m²/m.
    pub q_along: f64,
    /// Cross-track position noise, m²/m.
    pub q_cross: f64,
    /// Odometry speed noise from wheel slip, relative to the speed.
    pub slip_rel: f64,
    /// Odometry yaw-rate noise from tyre scrub, relative to the yaw rate.
    pub scrub_rel: f64,
    /// Probability of the odometry's chi-square gate.
    pub gate_probability: f64,
    /// Standard deviation of odometry's yaw scale error e: the scrub of a linkage that
    /// misses the Jeantaud condition, which UMBmark's corners near full lock show as
    /// 2 % of the turn (docs/estimation.md, `model-ekf`).
    pub yaw_scale_sigma: f64,
}

impl Default for ModelNoise {
    fn default() -> ModelNoise {
        ModelNoise {
            response_s: 0.1,
            q_speed: 0.5,
            q_rate: 0.5,
            q_along: 1e-4,
            q_cross: 1e-4,
            slip_rel: 0.01,
            scrub_rel: 0.03,
            gate_probability: 0.9999,
            yaw_scale_sigma: 0.02,
        }
    }
}

/// The model-driven EKF.
#[derive(Clone, Debug)]
pub struct ModelEkf {
    vehicle: Vehicle,
    odometry: WheelOdometry,
    reader: WheelReader,
    noise: ModelNoise,
    quantization: (f64, f64),
    gate: Gate,
    time: Option<Time>,
    filter: ExtendedKalman<5>,
    /// ∂(x, y, θ)/∂e: how the pose would move with odometry's yaw scale error.
    yaw_scale_sensitivity: Vector3<f64>,
}

impl ModelEkf {
    /// The filter for `calibration`'s vehicle, starting at rest at `start` (as uncertain
    /// as the calibration's `start`).
    pub fn new(calibration: &Calibration, start: Pose2) -> Result<ModelEkf, FilterError> {
        ModelEkf::with_noise(calibration, start, ModelNoise::default())
    }

    /// The same with other constants.
    pub fn with_noise(
        calibration: &Calibration,
        start: Pose2,
        noise: ModelNoise,
    ) -> Result<ModelEkf, FilterError> {
        let vehicle = calibration.vehicle.clone();
        let x0 = Vector5::new(start.x, start.y, start.theta, 0.0, 0.0);
        let [vx, vy, vtheta] = calibration.start.variances();
        let p0 = SMatrix::<f64, 5, 5>::from_diagonal(&Vector5::new(vx, vy, vtheta, 1e-4, 1e-4));
        Ok(ModelEkf {
            odometry: WheelOdometry::new(&vehicle),
            reader: WheelReader::new(&vehicle)?.with_steer(calibration.steer),
            quantization: quantization_variances(&vehicle),
            gate: Gate::probability(2, noise.gate_probability)?,
            noise,
            vehicle,
            time: None,
            filter: ExtendedKalman::new(Gaussian::new(x0, p0)?),
            yaw_scale_sensitivity: Vector3::zeros(),
        })
    }

    /// The full belief over (x, y, θ, v, ω), without the yaw scale's consider term.
    pub fn belief(&self) -> &Gaussian<5> {
        self.filter.state()
    }

    /// The filter's update counts (accepted, gated…) so far.
    pub fn counts(&self) -> crate::kalman::UpdateCounts {
        self.filter.counts()
    }

    fn predict(&mut self, command: &DriveCommand, dt: f64) -> Result<(), FilterError> {
        let n = &self.noise;
        let target = motion(&self.vehicle, command.front_speed_m_s, command.steer_rad);
        let x = *self.filter.state().x();
        let pose = Pose2::new(x[0], x[1], x[2]);
        let inc = Increment {
            ds: x[3] * dt,
            dtheta: x[4] * dt,
            beta: target.rear_angle,
        };
        let next = integrate(pose, inc, Integration::ExactArc);
        let (wrt_pose, wrt_inc) = jacobians(pose, inc, Integration::ExactArc);
        let alpha = 1.0 - (-dt / n.response_s).exp();
        let mut f = SMatrix::<f64, 5, 5>::identity();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&wrt_pose);
        f.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&(wrt_inc.column(0) * dt));
        f.fixed_view_mut::<3, 1>(0, 4)
            .copy_from(&(wrt_inc.column(1) * dt));
        f[(3, 3)] = 1.0 - alpha;
        f[(4, 4)] = 1.0 - alpha;
        let (s, c) = (pose.theta + inc.beta + inc.dtheta / 2.0).sin_cos();
        let d = inc.ds.abs();
        let (qa, qc) = (n.q_along * d, n.q_cross * d);
        let mut q = SMatrix::<f64, 5, 5>::zeros();
        q[(0, 0)] = qa * c * c + qc * s * s;
        q[(1, 1)] = qa * s * s + qc * c * c;
        q[(0, 1)] = (qa - qc) * s * c;
        q[(1, 0)] = q[(0, 1)];
        q[(3, 3)] = n.q_speed * dt;
        q[(4, 4)] = n.q_rate * dt;
        self.yaw_scale_sensitivity =
            wrt_pose * self.yaw_scale_sensitivity + wrt_inc.column(1) * inc.dtheta;
        let v = x[3] + alpha * (target.rear_speed - x[3]);
        let w = x[4] + alpha * (target.twist.omega - x[4]);
        self.filter
            .predict(Vector5::new(next.x, next.y, next.theta, v, w), &f, &q)
    }
}

impl Estimator for ModelEkf {
    fn name(&self) -> &'static str {
        "model-ekf"
    }

    fn update(&mut self, frame: &SensorFrame, command: &DriveCommand) -> Result<(), FilterError> {
        let dt = elapsed(self.time, frame.time)?;
        let (reader, step) = self.reader.read(&self.vehicle, &self.odometry, frame)?;
        if dt > 0.0 {
            self.predict(command, dt)?;
        }
        self.reader = reader;
        self.time = Some(frame.time);
        let (Some(odo), true) = (step.increment, dt > 0.0) else {
            return Ok(());
        };
        let x = *self.filter.state().x();
        let n = &self.noise;
        // The quantization as the encoders show it (`WheelReader::quantum_counts`).
        let k = self.reader.quantum_counts().powi(2);
        let (var_s, var_theta) = (self.quantization.0 * k, self.quantization.1 * k);
        let z = Vector2::new(odo.increment.ds / dt, odo.increment.dtheta / dt);
        let m = Linearized {
            predicted: Vector2::new(x[3], x[4]),
            jacobian: Matrix2x5::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
            noise: Matrix2::new(
                var_s / (dt * dt) + (n.slip_rel * x[3]).powi(2),
                0.0,
                0.0,
                var_theta / (dt * dt) + (n.scrub_rel * x[4]).powi(2),
            ),
            angular: [false; 2],
            gate: self.gate,
        };
        let _ = self.filter.update(&m, &z);
        Ok(())
    }

    fn estimate(&self) -> Estimate {
        let mut estimate = Estimate::from_belief(self.time, self.filter.state());
        let s = self.yaw_scale_sensitivity;
        if let Some(p) = estimate.covariance.as_mut() {
            *p += s * s.transpose() * self.noise.yaw_scale_sigma.powi(2);
        }
        estimate
    }
}
