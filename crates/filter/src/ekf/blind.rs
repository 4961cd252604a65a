//! Blind moments of `ekf`: the tyres slide, and odometry (and, while the gyro is
//! saturated, the heading) no longer says where the vehicle goes.
//!
//! The slide is seen as a disagreement between odometry's yaw rate (the wheels' least
//! squares) and the kinematic model's for odometry's own distance at the measured
//! steering, d = (Δθ_odo − κ(φ)·Δs_odo)/dt, low-passed over `slide_tau_s`. Rolling
//! wheels agree with the model to the linkage's scrub (a few °/s: 4.8 °/s at most over
//! the shipped scenarios, seed 1); sliding ones do not (20 °/s median, 84 °/s at most at
//! 20 km/h at full lock). What d says beyond a dead band `slide_floor_rad_s` becomes
//! σ_ω = `slide_gain` · (|d| − floor), the standard deviation of odometry's yaw rate (and,
//! times the wheelbase, of the sideways speed of R off its modelled direction and of
//! odometry's speed). Those errors persist over the slide, so they add to the standard
//! deviation, not to the variance: σ ← σ + σ_ω·dt (`coherent_growth`).
//! `docs/estimation.md`, "Blind moments".

use super::{Ekf, STATES, THETA, X, Y};
use nalgebra::SMatrix;
use odocab_model::kinematics::rear_path_curvature;
use odocab_model::odometry::WheelIncrement;

/// The largest disagreement one frame may add, rad/s: a slide's frames stay within
/// ±2 rad/s (84 °/s low-passed at full lock and full speed, ±9 °/s of quantization);
/// an encoder glitch's one frame (64 rad/s for 200 counts) is the yaw gate's business,
/// not a slide.
const FRAME_MAX_RAD_S: f64 = 3.0;

/// The low-passed disagreement between odometry's yaw rate and the model's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct SlideWatch {
    /// d, rad/s.
    disagreement_rad_s: f64,
}

impl SlideWatch {
    /// Takes one frame's odometry; a frame without one (or without the wheels' own yaw)
    /// lets d decay.
    pub(super) fn observe(
        &mut self,
        step: Option<&WheelIncrement>,
        model_rad_s: Option<f64>,
        dt: f64,
        tau_s: f64,
    ) {
        let d = match (step, model_rad_s) {
            (Some(w), Some(model)) if w.yaw_from_wheels => {
                (w.increment.dtheta / dt - model).clamp(-FRAME_MAX_RAD_S, FRAME_MAX_RAD_S)
            }
            _ => 0.0,
        };
        let share = (dt / tau_s).min(1.0);
        self.disagreement_rad_s += (d - self.disagreement_rad_s) * share;
    }

    /// |d| beyond `floor`, rad/s (0 while the wheels roll).
    pub(super) fn excess_rad_s(&self, floor: f64) -> f64 {
        (self.disagreement_rad_s.abs() - floor).max(0.0)
    }
}

/// The variance to add to a variance `p` so that its standard deviation grows by
/// `delta`: (√p + δ)² − p.
pub(super) fn coherent_growth(p: f64, delta: f64) -> f64 {
    let delta = delta.abs();
    2.0 * p.max(0.0).sqrt() * delta + delta * delta
}

impl Ekf {
    /// The kinematic model's yaw rate for odometry's distance at the step's φ, rad/s.
    pub(super) fn model_yaw_rate(
        &self,
        step: Option<&WheelIncrement>,
        phi: f64,
        dt: f64,
    ) -> Option<f64> {
        let w = step?;
        (phi.is_finite() && dt > 0.0)
            .then(|| w.increment.ds * rear_path_curvature(&self.vehicle, phi) / dt)
    }

    /// σ_ω of this frame, rad/s: what the slide makes odometry's yaw rate worth.
    pub(super) fn slide_sigma_rad_s(&self) -> f64 {
        let s = &self.settings;
        s.slide_gain * self.slide_watch.excess_rad_s(s.slide_floor_rad_s)
    }

    /// The blind moment's process noise over `dt`: across R's direction of travel
    /// `travel` (rad, world), R slides at σ_ω·l_w; the heading, when odometry stands in
    /// for a saturated or lost gyro, drifts at σ_ω. Both grow coherently from the
    /// belief's present spread.
    pub(super) fn blind_noise(
        &self,
        travel: f64,
        fallback: bool,
        dt: f64,
    ) -> SMatrix<f64, STATES, STATES> {
        let mut q = SMatrix::<f64, STATES, STATES>::zeros();
        let sigma = self.slide_sigma_rad_s();
        if sigma == 0.0 {
            return q;
        }
        let p = self.filter.state().p();
        let (sin, cos) = travel.sin_cos();
        // n = (−sin, cos): across the travel.
        let across = sin * sin * p[(X, X)] - 2.0 * sin * cos * p[(X, Y)] + cos * cos * p[(Y, Y)];
        let grow = coherent_growth(across, sigma * self.vehicle.wheelbase_m() * dt);
        q[(X, X)] = grow * sin * sin;
        q[(Y, Y)] = grow * cos * cos;
        q[(X, Y)] = -grow * sin * cos;
        q[(Y, X)] = q[(X, Y)];
        if fallback {
            q[(THETA, THETA)] = coherent_growth(p[(THETA, THETA)], sigma * dt);
        }
        q
    }

    /// Odometry's speed variance under slide, (m/s)²: the wheels' disagreement with the
    /// body's motion at the wheelbase.
    pub(super) fn slide_speed_variance(&self) -> f64 {
        (self.slide_sigma_rad_s() * self.vehicle.wheelbase_m()).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coherent_growth_adds_standard_deviations() {
        // σ = 3, δ = 4: (3 + 4)² − 9 = 40, either sign of δ; from nothing, δ².
        assert_eq!(coherent_growth(9.0, 4.0), 40.0);
        assert_eq!(coherent_growth(9.0, -4.0), 40.0);
        assert_eq!(coherent_growth(0.0, 0.5), 0.25);
        // N steps of δ from 0 end at σ = N·δ, not √N·δ.
        let mut p = 0.0;
        for _ in 0..100 {
            p += coherent_growth(p, 0.01);
        }
        assert!((p.sqrt() - 1.0).abs() < 1e-12, "{}", p.sqrt());
    }
}
