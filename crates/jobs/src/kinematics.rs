//! `odocab kinematics`: the model's answer for one drive command.

use crate::error::{bail, Result};
use crate::report::Report;
use crate::vehicle::load_vehicle;
use odocab_model::wheel_law::linkage_steer_angles;
use odocab_model::{motion, wheel_commands, Vehicle, WheelLaw};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};

/// One drive command on a vehicle.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Vehicle: a TOML file, or a shipped vehicle (cycab, car, tricycle). Default: cycab.
    pub config: Option<String>,
    /// Speed of the front axle's middle F, v_F, in m/s (negative: reverse).
    pub speed: f64,
    /// Steering angle φ of the virtual front wheel, in degrees (positive turns left);
    /// append "rad" for radians, e.g. 0.2rad.
    pub steer: f64,
    /// Wheel speed law: separate (the seed's) or uniform (every wheel at v_F).
    pub wheel_law: WheelLaw,
}

/// The wheels' speeds and angles, the yaw rate and the radii for one command.
pub fn run(args: &Settings) -> Result<impl Report> {
    let vehicle = load_vehicle(args.config.as_deref())?;
    let (speed, phi) = (args.speed, args.steer);
    if !speed.is_finite() || !phi.is_finite() {
        bail!("--speed and --steer must be finite numbers");
    }
    vehicle.check_speed(speed)?;
    vehicle.check_steer(phi)?;
    Ok(KinematicsReport::new(&vehicle, args.wheel_law, speed, phi))
}

/// The vehicle as the report gives it.
#[derive(Serialize)]
struct VehicleSummary {
    name: String,
    kind: &'static str,
    wheelbase_m: f64,
    /// The rear track (`track_is`), as the seed's odometry uses it.
    track_m: f64,
    track_is: &'static str,
    front_track_m: f64,
    rear_track_m: f64,
    /// Mean nominal radius of the rear wheels, like `track_m`; every wheel's own is in
    /// `wheel_radii_m`.
    wheel_radius_m: f64,
    wheel_radius_is: &'static str,
    wheel_radii_m: BTreeMap<&'static str, f64>,
    rear_steer_ratio: f64,
    ackermann_fraction: f64,
}

/// One wheel's command.
#[derive(Serialize)]
struct WheelRow {
    speed_rad_s: f64,
    steer_rad: f64,
    linkage_steer_rad: Option<f64>,
}

/// A point in the body frame, m.
#[derive(Serialize)]
struct Centre {
    x: f64,
    y: f64,
}

/// The model's answer for one drive command.
#[derive(Serialize)]
struct KinematicsReport {
    vehicle: VehicleSummary,
    wheel_law: &'static str,
    front_speed_m_s: f64,
    steer_rad: f64,
    rear_speed_m_s: f64,
    rear_steer_rad: f64,
    yaw_rate_rad_s: f64,
    lateral_speed_rear_m_s: f64,
    radius_rear_m: Option<f64>,
    radius_front_m: Option<f64>,
    centre_m: Option<Centre>,
    wheels: BTreeMap<&'static str, WheelRow>,
    /// The wheels in the vehicle's order, for the table.
    #[serde(skip)]
    order: Vec<&'static str>,
}

impl KinematicsReport {
    fn new(vehicle: &Vehicle, law: WheelLaw, speed: f64, phi: f64) -> KinematicsReport {
        let m = motion(vehicle, speed, phi);
        let commands = wheel_commands(vehicle, law, speed, phi);
        let linkage = linkage_steer_angles(vehicle, phi);
        let wheels = commands
            .iter()
            .map(|(id, c)| {
                let row = WheelRow {
                    speed_rad_s: c.speed_rad_s,
                    steer_rad: c.ideal_steer_rad,
                    linkage_steer_rad: linkage.get(id),
                };
                (id.name(), row)
            })
            .collect();
        KinematicsReport {
            vehicle: VehicleSummary {
                name: vehicle.name().to_string(),
                kind: vehicle.kind().name(),
                wheelbase_m: vehicle.wheelbase_m(),
                track_m: vehicle.rear_track_m(),
                track_is: "rear",
                front_track_m: vehicle.front_track_m(),
                rear_track_m: vehicle.rear_track_m(),
                wheel_radius_m: rear_radius(vehicle),
                wheel_radius_is: "rear mean",
                wheel_radii_m: vehicle
                    .wheels()
                    .iter()
                    .map(|w| (w.id.name(), w.radius_m))
                    .collect(),
                rear_steer_ratio: vehicle.rear_steer_ratio(),
                ackermann_fraction: vehicle.ackermann_fraction(),
            },
            wheel_law: law.name(),
            front_speed_m_s: speed,
            steer_rad: phi,
            rear_speed_m_s: m.rear_speed,
            rear_steer_rad: m.rear_angle,
            yaw_rate_rad_s: m.twist.omega,
            lateral_speed_rear_m_s: m.twist.vy,
            radius_rear_m: m.radius_rear,
            radius_front_m: m.radius_front,
            centre_m: m.centre.map(|(x, y)| Centre { x, y }),
            wheels,
            order: vehicle.wheels().iter().map(|w| w.id.name()).collect(),
        }
    }
}

/// Mean nominal radius of the rear wheels.
fn rear_radius(vehicle: &Vehicle) -> f64 {
    let rear: Vec<f64> = vehicle
        .wheels()
        .iter()
        .filter(|w| !w.id.is_front())
        .map(|w| w.radius_m)
        .collect();
    rear.iter().sum::<f64>() / rear.len() as f64
}

fn radius(r: Option<f64>) -> String {
    r.map_or("straight (infinite)".into(), |r| format!("{r:.4} m"))
}

impl Report for KinematicsReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        let v = &self.vehicle;
        let tracks = if v.front_track_m == v.rear_track_m {
            format!("track {:.3} m", v.rear_track_m)
        } else {
            format!(
                "front track {:.3} m, rear track {:.3} m",
                v.front_track_m, v.rear_track_m
            )
        };
        writeln!(
            out,
            "vehicle      {} ({}), wheelbase {:.3} m, {tracks}, k = {}, ackermann {}",
            v.name, v.kind, v.wheelbase_m, v.rear_steer_ratio, v.ackermann_fraction,
        )?;
        let phi = self.steer_rad;
        writeln!(
            out,
            "command      v_F = {:.4} m/s, φ = {:.4}° ({phi:.6} rad), wheel law {}",
            self.front_speed_m_s,
            phi.to_degrees(),
            self.wheel_law,
        )?;
        writeln!(
            out,
            "rear axle    v_R = {:.4} m/s along {:.4}°",
            self.rear_speed_m_s,
            self.rear_steer_rad.to_degrees()
        )?;
        let yaw = self.yaw_rate_rad_s;
        writeln!(
            out,
            "yaw rate     {yaw:.6} rad/s ({:.4} °/s)",
            yaw.to_degrees()
        )?;
        writeln!(out, "radius R     {}", radius(self.radius_rear_m))?;
        writeln!(out, "radius F     {}", radius(self.radius_front_m))?;
        if let Some(c) = &self.centre_m {
            writeln!(
                out,
                "centre       x = {:.4} m, y = {:.4} m (body frame, from R)",
                c.x, c.y
            )?;
        }
        writeln!(out)?;
        writeln!(out, "wheel  speed rad/s  ideal steer °  linkage steer °")?;
        for name in &self.order {
            let row = &self.wheels[name];
            writeln!(
                out,
                "{:<5}  {:>11.4}  {:>13.4}  {:>15.4}",
                name,
                row.speed_rad_s,
                row.steer_rad.to_degrees(),
                row.linkage_steer_rad.unwrap_or(f64::NAN).to_degrees(),
            )?;
        }
        Ok(())
    }
}
