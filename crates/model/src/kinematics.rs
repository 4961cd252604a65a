//! The rigid-body kinematic model of seed §3 (digest §3), for any axle angles.
//!
//! F moves along its axle angle δ_F, R along δ_R (for the Cycab δ_F = φ, δ_R = −kφ).
//! Equal longitudinal components give v_R = v_F cos δ_F / cos δ_R; the lateral ones give
//! θ̇ = v_F sin(δ_F − δ_R) / (l_w cos δ_R). See `docs/kinematics.md`.

pub use crate::axle_motion::{motion_from_axle_angles, Motion};
use crate::geometry::Vehicle;

/// The motion of `vehicle` for the driver's command (v_F, φ). The inputs are not range
/// checked here (see [`Vehicle::check_speed`], [`Vehicle::check_steer`]).
pub fn motion(vehicle: &Vehicle, front_speed: f64, phi: f64) -> Motion {
    let (df, dr) = vehicle.axle_angles(phi);
    motion_from_axle_angles(vehicle.wheelbase_m(), front_speed, df, dr)
}

/// The centre of rotation for the steering angle φ (it does not depend on speed), in the
/// body frame from R; `None` when the path is straight.
pub fn rotation_centre(vehicle: &Vehicle, phi: f64) -> Option<(f64, f64)> {
    motion(vehicle, 1.0, phi).centre
}

/// Curvature of R's path, θ̇ / v_R = sin(δ_F − δ_R) / (l_w cos δ_F), 1/m (signed). It
/// grows without bound as a tricycle's φ nears 90°, where R stands still (about
/// 10¹⁶/l_w at φ = π/2 in f64); code that must hold there works per unit of F's travel
/// instead ([`motion`] with v_F = 1).
pub fn rear_path_curvature(vehicle: &Vehicle, phi: f64) -> f64 {
    let (df, dr) = vehicle.axle_angles(phi);
    (df - dr).sin() / (vehicle.wheelbase_m() * df.cos())
}

/// Below this |cos δ_F| R's speed no longer determines F's: R stands still (a tricycle
/// at φ = ±90°, where cos φ is 6·10⁻¹⁷ in f64).
const REAR_STANDS_STILL: f64 = 1e-12;

/// The front-axle speed v_F that gives R the speed v_R at steering φ; `None` where R
/// stands still whatever v_F (|cos δ_F| < 10⁻¹²: a tricycle at φ = ±90°), which is why
/// a rear-driven tricycle may not steer to 90°.
pub fn front_speed_from_rear(vehicle: &Vehicle, rear_speed: f64, phi: f64) -> Option<f64> {
    let (df, dr) = vehicle.axle_angles(phi);
    let cos_f = df.cos();
    (cos_f.abs() >= REAR_STANDS_STILL).then(|| rear_speed * dr.cos() / cos_f)
}
