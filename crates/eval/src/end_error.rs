//! The seed's measure: where the estimate ends against where the vehicle ends.

use odocab_model::Pose2;

/// End error of one run: estimate minus truth, world frame, heading wrapped.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EndError {
    /// x error, m.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub x_m: f64,
    /// y error, m.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub y_m: f64,
    /// Heading error, rad, in [−π, π).
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub theta_rad: f64,
}

impl EndError {
    /// The error of `estimate` against `truth`.
    pub fn between(estimate: Pose2, truth: Pose2) -> EndError {
        let e = estimate.error_to(truth);
        EndError {
            x_m: e.x,
            y_m: e.y,
            theta_rad: e.theta,
        }
    }

    /// Distance between the end positions, m.
    pub fn position_m(&self) -> f64 {
        self.x_m.hypot(self.y_m)
    }

    /// |heading error|, degrees.
    pub fn heading_deg(&self) -> f64 {
        self.theta_rad.to_degrees().abs()
    }
}
