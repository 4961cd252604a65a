//! What `ekf`'s filter is handed frame by frame, and every constant it uses: the input
//! of its filter model written again elsewhere (`scripts/filterpy_ekf.py`, FilterPy's
//! EKF, which the Python module's `tests/test_filterpy.py` and
//! `scripts/filterpy-compare.sh` run against this one).
//!
//! Each frame's input is derived by the filter's own front end (its `WheelReader`:
//! encoder unwrapping, the least-squares odometry, the linkage at the step's φ; the
//! gyro's characteristic and its saturation test), so that a reimplementation of the
//! filter is checked on the filter alone, with the same numbers.

use super::adaptive_noise::gate_truncation;
use super::Ekf;
use crate::error::FilterError;
use crate::input::elapsed;
use odocab_model::kinematics::rear_path_curvature;
use odocab_model::odometry::WheelIncrement;
use odocab_model::{SensorFrame, SteerGeometry};

/// One frame as `ekf`'s filter sees it once its front end has read it.
#[derive(Clone, Copy, Debug)]
pub struct ModelFrame {
    /// The frame's time, s.
    pub time_s: f64,
    /// Seconds since the frame before (0 for the first: no step).
    pub dt_s: f64,
    /// The least-squares odometry's step (Δs, Δθ, whether Δθ came from the wheels), when
    /// a wheel gave a usable delta.
    pub odometry: Option<WheelIncrement>,
    /// The linkage at the step's φ: β and each wheel's (sin δ, cos δ), for the tyres'
    /// slide.
    pub geometry: SteerGeometry,
    /// The kinematic model's path curvature of R at the step's φ, rad/m (NaN without a
    /// steering reading): the slide detector's reference.
    pub curvature_per_m: f64,
    /// The gyro's rate, rad/s, when usable (finite, inside the linear range less the
    /// margin).
    pub rate_rad_s: Option<f64>,
    /// The compass's heading, rad, when the frame has one.
    pub compass_rad: Option<f64>,
    /// Frames without a count on any wheel, this one included (the standstill test).
    pub quiet_frames: u32,
    /// The counts the encoders were seen to advance by before this frame: the factor
    /// of the quantization's standard deviation this frame's updates use.
    pub quantum_counts: f64,
    /// Whether the frame has a position fix (not in the written model: see its doc).
    pub has_fix: bool,
}

impl Ekf {
    /// Every constant of the filter, by the names `scripts/filterpy_ekf.py` reads: the
    /// start, the prior, the settings, the gates, the quantization at one count, and
    /// each wheel's position from R (`x0`, `y0`, `x1`…) for the tyres' slide.
    pub fn model_constants(&self) -> Vec<(String, f64)> {
        let s = &self.settings;
        let x = self.filter.state().x();
        let p = self.filter.state().p();
        let eta = match self.gyro.shape {
            None => self.gyro_nonlinearity_fs,
            Some(_) => 0.0,
        };
        let mut c: Vec<(String, f64)> = [
            ("start_x", x[super::X]),
            ("start_y", x[super::Y]),
            ("start_theta", x[super::THETA]),
            ("start_bias", x[super::BIAS]),
            ("p_x", p[(super::X, super::X)]),
            ("p_y", p[(super::Y, super::Y)]),
            ("p_theta", p[(super::THETA, super::THETA)]),
            ("p_speed", p[(super::SPEED, super::SPEED)]),
            ("p_bias", p[(super::BIAS, super::BIAS)]),
            ("p_scale", p[(super::SCALE, super::SCALE)]),
            ("p_curv", p[(super::CURVATURE, super::CURVATURE)]),
            (
                "p_compass_bias",
                p[(super::COMPASS_BIAS, super::COMPASS_BIAS)],
            ),
            ("p_gyro_scale", p[(super::GYRO_SCALE, super::GYRO_SCALE)]),
            ("gyro_sigma", s.gyro_sigma_rad_s),
            ("bias_walk", s.bias_walk_rad_s_sqrt_s),
            ("gyro_scale_walk", s.gyro_scale_walk_per_sqrt_s),
            ("noise_samples", f64::from(s.noise_from_standstill_samples)),
            ("q_speed", s.q_speed),
            ("q_along", s.q_along),
            ("q_cross", s.q_cross),
            ("q_turn", s.q_turn),
            ("slip_rel", s.slip_rel),
            ("q_yaw_per_m", s.q_yaw_per_m),
            ("scrub_rel", s.scrub_rel),
            ("scrub_beta", s.scrub_beta_rad),
            ("fallback_q", s.fallback_q_per_rad),
            ("blind_var", s.blind_rate_var),
            ("slide_tau", s.slide_tau_s),
            ("slide_floor", s.slide_floor_rad_s),
            ("slide_gain", s.slide_gain),
            ("shape_block", s.shape_block_s),
            ("shape_eta", eta),
            ("linear", self.gyro.linear_range_rad_s),
            ("still_frames", f64::from(s.still_frames)),
            ("zupt_sigma", s.zupt_sigma_m_s),
            ("yaw_window", s.yaw_window_s),
            ("odo_gate", self.odometry_gate.nis_threshold()),
            ("use_compass", f64::from(u8::from(s.use_compass))),
            ("compass_sigma", s.compass_sigma_rad),
            ("compass_gate", self.compass_gate.nis_threshold()),
            ("compass_truncation", gate_truncation(self.compass_gate, 1)),
            ("learn", f64::from(u8::from(s.noise_learning.enabled))),
            ("compass_prior", s.noise_learning.compass_prior_samples),
            ("compass_window", s.noise_learning.compass_window_samples),
            ("var_s", self.quantization.0),
            ("var_theta", self.quantization.1),
            ("mass", s.mass_kg),
            ("cornering", s.cornering_n_per_rad),
            ("slide_uncertainty", s.slide_uncertainty),
            ("slide_length", s.slide_length_m),
            ("wheelbase", self.vehicle.wheelbase_m()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        for (i, w) in self.vehicle.wheels().iter().enumerate() {
            c.push((format!("x{i}"), w.x_m));
            c.push((format!("y{i}"), w.y_m));
        }
        c
    }

    /// `frames` read by this filter's front end as [`Estimator::update`] reads them,
    /// from the filter's present state (a new one: the first frame has no step).
    /// A frame the front end refuses (time backwards, a non-finite steering) is the
    /// error, as `update` would return it.
    ///
    /// [`Estimator::update`]: crate::Estimator::update
    pub fn model_input(&self, frames: &[SensorFrame]) -> Result<Vec<ModelFrame>, FilterError> {
        let (mut reader, mut time) = (self.reader, self.time);
        let mut out = Vec::with_capacity(frames.len());
        for frame in frames {
            let dt = elapsed(time, frame.time)?;
            let (next, step) = reader.read(&self.vehicle, &self.odometry, frame)?;
            let phi = step.geometry.phi;
            out.push(ModelFrame {
                time_s: frame.time.as_secs_f64(),
                dt_s: dt,
                odometry: step.increment,
                geometry: step.geometry,
                curvature_per_m: if phi.is_finite() {
                    rear_path_curvature(&self.vehicle, phi)
                } else {
                    f64::NAN
                },
                rate_rad_s: self.gyro_rate(frame.gyro_v),
                compass_rad: frame.compass_rad,
                quiet_frames: step.quiet_frames,
                quantum_counts: reader.quantum_counts(),
                has_fix: frame.fix.is_some(),
            });
            reader = next;
            time = Some(frame.time);
        }
        Ok(out)
    }
}
