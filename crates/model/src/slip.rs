//! Where R really goes in a steady turn on tyres that slip: the lateral velocity that
//! balances the tyres' side forces against the centripetal force, with the linkage's
//! own steering angles (which miss the Jeantaud condition, so the tyres scrub).
//!
//! Each tyre pushes sideways −C·α_i, α_i = atan(v_lat,i / |v_long,i|) its slip angle,
//! with the wheel's velocity (v_x − y_i·ω, v_y + x_i·ω) turned into its own frame by
//! δ_i. In a steady turn Σ −C·α_i·cos δ_i = m·v_x·ω; given v_x and the measured ω this
//! fixes R's lateral velocity v_y, solved by Newton's method. The kinematic model's
//! direction is β = −kφ; the tyres' is atan(v_y / v_x). Their difference is the slide:
//! outwards by m·|v|·ω / (n·C) (the bicycle model's side slip), plus what the measured
//! ω says of the linkage: one that misses Jeantaud scrubs, so the vehicle turns at
//! another rate than the kinematic one, and the side forces balance only with R
//! sliding (on the UMBmark's corners at 22° of steering, 1.2°; 0 at the kinematic ω on
//! the Cycab's symmetric 4WS, where front and rear scrub cancel).
//! Derivation: `docs/kinematics.md` ("Side slip").

use crate::geometry::Vehicle;
use crate::wheel_law::linkage_steer_angles;

/// Below this speed, m/s, the slide is taken as 0 (the slip angles divide by it).
const CRAWL_M_S: f64 = 0.05;
/// Newton steps (the balance is almost linear in v_y: two give 1e-9 rad).
const NEWTON_STEPS: usize = 3;

/// The angle, rad, by which R's direction of travel leaves the kinematic β = −kφ when
/// `vehicle` (mass `mass_kg`, each tyre `cornering_n_per_rad`) runs at R's forward speed
/// `vx` and yaw rate `omega` with steering `phi`. 0 when crawling or on massless,
/// infinitely stiff tyres that meet Jeantaud.
pub fn steady_slide(
    vehicle: &Vehicle,
    phi: f64,
    vx: f64,
    omega: f64,
    mass_kg: f64,
    cornering_n_per_rad: f64,
) -> f64 {
    if vx.abs() < CRAWL_M_S || cornering_n_per_rad.is_nan() || cornering_n_per_rad <= 0.0 {
        return 0.0;
    }
    let beta = vehicle.axle_angles(phi).1;
    let steer = linkage_steer_angles(vehicle, phi);
    let centripetal = mass_kg * vx * omega / cornering_n_per_rad;
    let mut vy = vx * beta.tan();
    for _ in 0..NEWTON_STEPS {
        let (mut balance, mut slope) = (centripetal, 0.0);
        for (w, &delta) in vehicle.wheels().iter().zip(steer.values()) {
            let (s, c) = delta.sin_cos();
            let (u, v) = (vx - w.y_m * omega, vy + w.x_m * omega);
            let long = c * u + s * v;
            let lat = -s * u + c * v;
            if long.abs() < CRAWL_M_S {
                continue;
            }
            balance += (lat / long.abs()).atan() * c;
            // d/dv_y of atan(lat / |long|): (c·|long| − lat·sign(long)·s) / (long² + lat²).
            slope += c * (c * long.abs() - lat * long.signum() * s) / (long * long + lat * lat);
        }
        if slope == 0.0 {
            return 0.0;
        }
        vy -= balance / slope;
    }
    (vy / vx).atan() - beta
}
