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

use crate::geometry::{Vehicle, MAX_WHEELS};
use crate::wheel_law::SteerGeometry;

/// Below this speed, m/s, the slide is taken as 0 (the slip angles divide by it).
const CRAWL_M_S: f64 = 0.05;
/// Newton steps from the kinematic v_y (the balance is almost linear in v_y: the second
/// step already moves it by less than 1e-9 rad).
const NEWTON_STEPS: usize = 2;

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
    let geometry = SteerGeometry::new(vehicle, phi);
    SlideModel::new(vehicle, mass_kg, cornering_n_per_rad).slide(&geometry, vx, omega)
}

/// [`steady_slide`] for one vehicle, frame after frame, on the linkage geometry the
/// odometry already computed for the step.
#[derive(Clone, Debug)]
pub struct SlideModel {
    /// (x_i, y_i) of each wheel from R.
    wheels: [(f64, f64); MAX_WHEELS],
    count: usize,
    mass_kg: f64,
    cornering_n_per_rad: f64,
}

impl SlideModel {
    /// The slide of `vehicle`, of mass `mass_kg` on tyres of `cornering_n_per_rad` each.
    pub fn new(vehicle: &Vehicle, mass_kg: f64, cornering_n_per_rad: f64) -> SlideModel {
        let mut wheels = [(0.0, 0.0); MAX_WHEELS];
        for (p, w) in wheels.iter_mut().zip(vehicle.wheels()) {
            *p = (w.x_m, w.y_m);
        }
        SlideModel {
            wheels,
            count: vehicle.wheels().len(),
            mass_kg,
            cornering_n_per_rad,
        }
    }

    /// The slide, rad, with the linkage at `geometry` (this vehicle's), R's forward speed
    /// `vx` and yaw rate `omega`.
    pub fn slide(&self, geometry: &SteerGeometry, vx: f64, omega: f64) -> f64 {
        let stiffness = self.cornering_n_per_rad;
        if vx.abs() < CRAWL_M_S || stiffness.is_nan() || stiffness <= 0.0 {
            return 0.0;
        }
        let centripetal = self.mass_kg * vx * omega / stiffness;
        // Per wheel: sin δ, cos δ, its forward speed v_x − y·ω, and x·ω.
        let mut terms = [(0.0, 1.0, 0.0, 0.0); MAX_WHEELS];
        for ((t, &(x, y)), &(s, c)) in terms.iter_mut().zip(&self.wheels).zip(&geometry.trig) {
            *t = (s, c, vx - y * omega, x * omega);
        }
        let mut vy = vx * geometry.beta.tan();
        for _ in 0..NEWTON_STEPS {
            let (mut balance, mut slope) = (centripetal, 0.0);
            for &(s, c, u, xw) in &terms[..self.count] {
                let v = vy + xw;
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
        (vy / vx).atan() - geometry.beta
    }
}
