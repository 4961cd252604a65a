//! Planar rigid-body dynamics of the vehicle: the body (mass, yaw inertia), each wheel's
//! spin with its speed servo, the steering actuator and linkage, the tyres.
//!
//! Semi-implicit Euler at the physics rate: forces from the current state, then
//! velocities, then positions with the new velocities. Nothing here allocates.

use crate::config::SimConfig;
use crate::tyre::{Patch, TyreParams};
use odocab_model::geometry::MAX_WHEELS;
use odocab_model::wheel_law::linkage_steer_angles;
use odocab_model::{Pose2, Twist2, Vehicle};

const GRAVITY: f64 = 9.81;
/// Below this surface speed rolling resistance fades linearly to zero, m/s.
const ROLLING_RESISTANCE_BLEND_M_S: f64 = 0.02;

/// What the ground does under one wheel during a step.
#[derive(Clone, Copy, Debug, Default)]
pub struct GroundInput {
    /// Yield of the ground along the wheel, fraction of the contact speed.
    pub yield_x: f64,
    /// Yield of the ground across the wheel, fraction of the contact speed.
    pub yield_y: f64,
    /// Extra rolled distance from bumps, fraction of the horizontal distance (h′²/2).
    pub bump_stretch: f64,
    /// Relative load change (0 = static load).
    pub load: f64,
}

/// One wheel: fixed values and state.
#[derive(Clone, Copy, Debug, Default)]
pub struct WheelState {
    /// Contact point from the centre of mass, body frame, m.
    pub qx: f64,
    /// Contact point from the centre of mass, body frame, m.
    pub qy: f64,
    /// True rolling radius, m.
    pub radius: f64,
    /// Has a motor.
    pub driven: bool,
    /// Static load, N.
    pub load: f64,
    /// Spin, rad/s.
    pub spin: f64,
    /// Total rotation, rad (what an encoder counts).
    pub angle: f64,
    /// The servo's filtered set-point, rad/s.
    pub reference: f64,
    /// Steering angle, rad.
    pub steer: f64,
    /// Motor torque of the last step, N·m.
    pub torque: f64,
    /// Contact patch.
    pub patch: Patch,
    /// Longitudinal slip velocity of the last step, m/s (surface minus ground).
    pub slip_x: f64,
    /// Slip angle of the last step, rad (0 below 5 cm/s).
    pub slip_angle: f64,
    /// Whether the tyre slid in the last step.
    pub sliding: bool,
    /// Contact speed over the ground, m/s.
    pub ground_speed: f64,
}

/// The whole vehicle's state.
#[derive(Clone, Debug)]
pub struct Dynamics {
    vehicle: Vehicle,
    tyre: TyreParams,
    mass: f64,
    inertia: f64,
    cog_x: f64,
    wheel_inertia: f64,
    rolling: f64,
    servo_gain: f64,
    servo_lag: f64,
    max_torque: f64,
    max_power: f64,
    steer_lag: f64,
    steer_rate: f64,
    /// Centre of mass, world, m.
    x: f64,
    y: f64,
    theta: f64,
    /// Body-frame velocity of the centre of mass, m/s, and yaw rate, rad/s.
    u: f64,
    v: f64,
    r: f64,
    /// Steering actuator's angle φ, rad.
    phi: f64,
    linkage_phi: f64,
    wheels: [WheelState; MAX_WHEELS],
    /// Wheels whose motor gives no torque (a fault), vehicle order.
    failed_motors: [bool; MAX_WHEELS],
    count: usize,
    path_length: f64,
    /// Mechanical power of all motors in the last step, W (negative when braking).
    pub motor_power: f64,
    /// Electrical power drawn by the drives in the last step, W.
    pub drive_power: f64,
    efficiency: f64,
}

impl Dynamics {
    /// The vehicle at rest at the origin, heading 0, with the true wheel radii given.
    pub fn new(vehicle: &Vehicle, c: &SimConfig, radii: &[f64]) -> Dynamics {
        let cog_x = c.body.cog_fraction * vehicle.wheelbase_m();
        let weight = c.body.mass_kg * GRAVITY;
        let front_share = cog_x / vehicle.wheelbase_m();
        let fronts = vehicle.wheels().iter().filter(|w| w.id.is_front()).count() as f64;
        let rears = vehicle.wheels().len() as f64 - fronts;
        let mut wheels = [WheelState::default(); MAX_WHEELS];
        for (i, w) in vehicle.wheels().iter().enumerate() {
            let load = if w.id.is_front() {
                weight * front_share / fronts
            } else {
                weight * (1.0 - front_share) / rears
            };
            wheels[i] = WheelState {
                qx: w.x_m - cog_x,
                qy: w.y_m,
                radius: radii.get(i).copied().unwrap_or(w.radius_m),
                driven: w.driven,
                load,
                ..WheelState::default()
            };
        }
        let t = &c.tyre;
        Dynamics {
            vehicle: vehicle.clone(),
            tyre: TyreParams {
                kx: t.longitudinal_stiffness_n / t.relaxation_length_m,
                ky: t.cornering_stiffness_n_per_rad / t.relaxation_length_m,
                inv_relaxation: 1.0 / t.relaxation_length_m,
                damping: t.contact_damping_n_s_per_m,
                friction: t.friction,
            },
            mass: c.body.mass_kg,
            inertia: c.body.yaw_inertia_kg_m2,
            cog_x,
            wheel_inertia: c.wheels.inertia_kg_m2,
            rolling: c.wheels.rolling_resistance,
            servo_gain: c.servo.gain_nm_s_per_rad,
            servo_lag: c.servo.reference_lag_s,
            max_torque: c.servo.max_torque_nm,
            max_power: c.servo.max_power_w,
            steer_lag: c.steering.lag_s,
            steer_rate: c.steering.max_rate_deg_s.to_radians(),
            x: cog_x,
            y: 0.0,
            theta: 0.0,
            u: 0.0,
            v: 0.0,
            r: 0.0,
            phi: 0.0,
            linkage_phi: f64::NAN,
            wheels,
            failed_motors: [false; MAX_WHEELS],
            count: vehicle.wheels().len(),
            path_length: 0.0,
            motor_power: 0.0,
            drive_power: 0.0,
            efficiency: c.battery.drive_efficiency,
        }
    }

    /// Advances by `dt` s: wheel speed set-points (rad/s, vehicle wheel order), the
    /// driver's steering φ (rad), the ground under each wheel.
    pub fn step(&mut self, dt: f64, set_points: &[f64], phi_command: f64, ground: &[GroundInput]) {
        self.steer_actuator(dt, phi_command);
        let tyre = self.tyre;
        let (mut fbx, mut fby, mut moment) = (0.0, 0.0, 0.0);
        let (mut motor_power, mut drive_power) = (0.0, 0.0);
        for (i, w) in self.wheels[..self.count].iter_mut().enumerate() {
            let g = ground.get(i).copied().unwrap_or_default();
            let (vbx, vby) = (self.u - self.r * w.qy, self.v + self.r * w.qx);
            let (s, c) = w.steer.sin_cos();
            let vx = c * vbx + s * vby;
            let vy = -s * vbx + c * vby;
            let speed = (vx * vx + vy * vy).sqrt();
            let slip_x = w.spin * w.radius - vx * (1.0 + g.bump_stretch) + g.yield_x * speed;
            let slip_y = -vy + g.yield_y * speed;
            let fz = w.load * (1.0 + g.load);
            let f = w.patch.step(&tyre, slip_x, slip_y, vx, fz, dt);
            let surface = w.spin * w.radius;
            let blend = (surface / ROLLING_RESISTANCE_BLEND_M_S).clamp(-1.0, 1.0);
            let resistance = self.rolling * fz * w.radius * blend;
            let torque = if w.driven {
                let set_point = set_points.get(i).copied().unwrap_or(0.0);
                // The reference filter is the controller's: it runs on while the motor
                // has failed, so the servo resumes smoothly when the motor returns.
                w.reference += (set_point - w.reference) * dt / self.servo_lag;
                if self.failed_motors[i] {
                    0.0
                } else {
                    let mut t = (self.servo_gain * (w.reference - w.spin))
                        .clamp(-self.max_torque, self.max_torque);
                    if (t * w.spin).abs() > self.max_power {
                        t = self.max_power / w.spin.abs() * t.signum();
                    }
                    t
                }
            } else {
                0.0
            };
            let power = torque * w.spin;
            motor_power += power;
            drive_power += if power > 0.0 {
                power / self.efficiency
            } else {
                power * self.efficiency
            };
            w.spin += dt * (torque - w.radius * f.fx - resistance) / self.wheel_inertia;
            w.angle += dt * w.spin;
            w.torque = torque;
            w.slip_x = slip_x;
            w.slip_angle = if speed > 0.05 {
                (-vy).atan2(vx.abs())
            } else {
                0.0
            };
            w.sliding = f.sliding;
            w.ground_speed = speed;
            let bx = c * f.fx - s * f.fy;
            let by = s * f.fx + c * f.fy;
            fbx += bx;
            fby += by;
            moment += w.qx * by - w.qy * bx;
        }
        self.motor_power = motor_power;
        self.drive_power = drive_power;
        let (u, v) = (self.u, self.v);
        self.u += dt * (fbx / self.mass + v * self.r);
        self.v += dt * (fby / self.mass - u * self.r);
        self.r += dt * moment / self.inertia;
        self.theta += dt * self.r;
        let (s, c) = self.theta.sin_cos();
        self.x += dt * (c * self.u - s * self.v);
        self.y += dt * (s * self.u + c * self.v);
        let twist = self.twist_at_rear();
        self.path_length += dt * (twist.vx * twist.vx + twist.vy * twist.vy).sqrt();
    }

    fn steer_actuator(&mut self, dt: f64, command: f64) {
        let limit = self.vehicle.max_steer_rad();
        let target = command.clamp(-limit, limit);
        let rate = ((target - self.phi) / self.steer_lag).clamp(-self.steer_rate, self.steer_rate);
        self.phi += dt * rate;
        if self.phi != self.linkage_phi {
            let angles = linkage_steer_angles(&self.vehicle, self.phi);
            for (w, a) in self.wheels[..self.count].iter_mut().zip(angles.values()) {
                w.steer = *a;
            }
            self.linkage_phi = self.phi;
        }
    }

    /// Which motors give no torque (vehicle wheel order), from the next step on: such a
    /// wheel rolls freely, driven only by its tyre and braked by its rolling resistance.
    pub fn set_failed_motors(&mut self, failed: [bool; MAX_WHEELS]) {
        self.failed_motors = failed;
    }

    /// Puts the vehicle, at rest, with R at `pose`.
    pub fn place(&mut self, pose: Pose2) {
        let (s, c) = pose.theta.sin_cos();
        self.x = pose.x + self.cog_x * c;
        self.y = pose.y + self.cog_x * s;
        self.theta = pose.theta;
    }

    /// Pose of R (the middle of the rear axle), world frame.
    pub fn pose(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(self.x - self.cog_x * c, self.y - self.cog_x * s, self.theta)
    }

    /// Body twist at R.
    pub fn twist_at_rear(&self) -> Twist2 {
        Twist2 {
            vx: self.u,
            vy: self.v - self.r * self.cog_x,
            omega: self.r,
        }
    }

    /// The steering actuator's angle φ, rad.
    pub fn steer(&self) -> f64 {
        self.phi
    }

    /// The wheels, in the vehicle's order.
    pub fn wheels(&self) -> &[WheelState] {
        &self.wheels[..self.count]
    }

    /// Length of R's path so far, m.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// Kinetic energy of the body and the wheels, J.
    pub fn kinetic_energy(&self) -> f64 {
        let body = 0.5 * self.mass * (self.u * self.u + self.v * self.v)
            + 0.5 * self.inertia * self.r * self.r;
        let spin: f64 = self.wheels().iter().map(|w| w.spin * w.spin).sum();
        body + 0.5 * self.wheel_inertia * spin
    }
}
