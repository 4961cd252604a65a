//! The rigid body's motion from its two axle angles (δ_F, δ_R) and wheelbase alone,
//! with no vehicle: the leaf that both the vehicle's own checks (`geometry`) and
//! `kinematics` stand on, so neither leans on the other. See `docs/kinematics.md`.

use crate::pose::Twist2;

/// The motion of the body for one (v_F, φ) command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// v_F: speed of F along δ_F, m/s (signed, + forward).
    pub front_speed: f64,
    /// v_R: speed of R along δ_R, m/s (signed).
    pub rear_speed: f64,
    /// δ_F, rad.
    pub front_angle: f64,
    /// δ_R, rad.
    pub rear_angle: f64,
    /// The body twist at R.
    pub twist: Twist2,
    /// Turning radius of R, m; `None` when the path is straight.
    pub radius_rear: Option<f64>,
    /// Turning radius of F, m; `None` when the path is straight.
    pub radius_front: Option<f64>,
    /// Instantaneous centre of rotation in the body frame from R, m; `None` when straight.
    pub centre: Option<(f64, f64)>,
}

/// The motion from a front-axle speed and explicit axle angles (δ_F, δ_R).
pub fn motion_from_axle_angles(
    wheelbase: f64,
    front_speed: f64,
    front_angle: f64,
    rear_angle: f64,
) -> Motion {
    let cos_f = front_angle.cos();
    let (sin_r, cos_r) = rear_angle.sin_cos();
    let sin_diff = (front_angle - rear_angle).sin();
    let rear_speed = front_speed * cos_f / cos_r;
    let omega = front_speed * sin_diff / (wheelbase * cos_r);
    let centre = signed_rear_radius(wheelbase, cos_f, sin_diff).map(|s| (-s * sin_r, s * cos_r));
    Motion {
        front_speed,
        rear_speed,
        front_angle,
        rear_angle,
        twist: Twist2 {
            vx: rear_speed * cos_r,
            vy: rear_speed * sin_r,
            omega,
        },
        radius_rear: (sin_diff != 0.0).then(|| wheelbase * cos_f / sin_diff.abs()),
        radius_front: (sin_diff != 0.0).then(|| wheelbase * cos_r / sin_diff.abs()),
        centre,
    }
}

/// v_R/θ̇ = l_w cos δ_F / sin(δ_F − δ_R): positive when the centre is on the left.
fn signed_rear_radius(wheelbase: f64, cos_f: f64, sin_diff: f64) -> Option<f64> {
    (sin_diff != 0.0).then(|| wheelbase * cos_f / sin_diff)
}
