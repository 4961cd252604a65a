//! The test runs, as command scripts: each starts at rest, straight, about the origin,
//! and ends at rest; [`Scenario::script_aligned`] first stands still a while, as a
//! vehicle does after power-up for its estimators to align.
//!
//! - `straight50`: 50 m straight at 1.5 m/s (seed §5, digest §8).
//! - `circles50`: three full circles, 50 m in all, at 1.2 m/s (seed §5).
//! - `umbmark-cw`, `umbmark-ccw`: a 4 m square, corners as arcs near full lock, 0.6 m/s
//!   (Borenstein's UMBmark, adapted to a car-like vehicle).
//! - `figure8`: a left circle then a right one, radius 3 m, 1.2 m/s.
//! - `slalom`: gates 5 m apart, ±5° of sinusoidal steering, 1.5 m/s.
//! - `mixed`: a long drive of about 3 min (178 s): straights up to 4 m/s, turns both ways, a
//!   U-turn, a reverse manoeuvre, a slalom and stops.

use crate::error::{Result, SimError};
use crate::script::{steer_for_curvature, Script, ScriptBuilder};
use odocab_model::Vehicle;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A named test run.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    /// Its name on the command line.
    pub name: &'static str,
    /// One line saying what it drives.
    pub description: &'static str,
    build: fn(&mut ScriptBuilder) -> Result<()>,
}

/// Every scenario, in the order `all` runs them.
pub const SCENARIOS: &[Scenario] = &[
    Scenario {
        name: "straight50",
        description: "50 m in a straight line at 1.5 m/s",
        build: straight50,
    },
    Scenario {
        name: "circles50",
        description: "three full circles, 50 m in all, at 1.2 m/s",
        build: circles50,
    },
    Scenario {
        name: "umbmark-cw",
        description: "a 4 m square driven clockwise at 0.6 m/s",
        build: umbmark_cw,
    },
    Scenario {
        name: "umbmark-ccw",
        description: "a 4 m square driven counter-clockwise at 0.6 m/s",
        build: umbmark_ccw,
    },
    Scenario {
        name: "figure8",
        description: "a left then a right circle of 3 m radius at 1.2 m/s",
        build: figure8,
    },
    Scenario {
        name: "slalom",
        description: "ten gates 5 m apart, ±5° of steering, at 1.5 m/s",
        build: slalom,
    },
    Scenario {
        name: "mixed",
        description: "a long drive: speeds to 4 m/s, turns, a U-turn, reversing, stops",
        build: mixed,
    },
];

/// The scenario of a name.
pub fn scenario(name: &str) -> Result<Scenario> {
    SCENARIOS
        .iter()
        .copied()
        .find(|s| s.name == name)
        .ok_or_else(|| SimError::UnknownScenario {
            name: name.into(),
            known: SCENARIOS
                .iter()
                .map(|s| s.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

impl Scenario {
    /// The script of this run for `vehicle`.
    pub fn script(&self, vehicle: &Vehicle) -> Result<Script> {
        self.script_aligned(vehicle, 0.0)
    }

    /// The same, standing still for `align_s` s first ([`ALIGN_S`] in the estimators'
    /// evaluation: the gyro's bias and noise, the compass, are learnt at rest).
    pub fn script_aligned(&self, vehicle: &Vehicle, align_s: f64) -> Result<Script> {
        let mut b = ScriptBuilder::new(vehicle, self.name);
        if align_s > 0.0 {
            b.hold(align_s)?;
        }
        (self.build)(&mut b)?;
        b.finish(SETTLE_S)
    }
}

/// Time at rest at the start of an evaluation run, before anything moves, s: what a
/// vehicle waits after power-up for its estimators to align.
pub const ALIGN_S: f64 = 2.0;
/// Time at rest at the end, for the servos to settle, s.
const SETTLE_S: f64 = 2.0;
const ACCEL: f64 = 0.5;
const STEER_RATE: f64 = 0.35; // rad/s, about 20 °/s

fn steer_for_radius(b: &ScriptBuilder, radius: f64) -> Result<f64> {
    steer_for_curvature(b.vehicle(), 1.0 / radius).ok_or_else(|| {
        b.error(format!(
            "a {radius:.2} m turning radius is beyond this vehicle's steering"
        ))
    })
}

fn straight50(b: &mut ScriptBuilder) -> Result<()> {
    let v = 1.5;
    let ramp = v * v / (2.0 * ACCEL);
    b.speed_to(v, ACCEL)?
        .hold_distance(50.0 - 2.0 * ramp)?
        .speed_to(0.0, ACCEL)?;
    Ok(())
}

fn circles50(b: &mut ScriptBuilder) -> Result<()> {
    let (v, length) = (1.2, 50.0);
    let phi = steer_for_radius(b, length / (3.0 * TAU))?;
    let ramp = v * v / (2.0 * ACCEL);
    // Steer at rest, so that every metre is driven on the circle.
    b.steer_to(phi, STEER_RATE)?
        .speed_to(v, ACCEL)?
        .hold_distance(length - 2.0 * ramp)?
        .speed_to(0.0, ACCEL)?;
    Ok(())
}

/// A turn by `angle` (signed) at steering magnitude `phi`, entered and left straight,
/// forwards or in reverse.
fn corner(b: &mut ScriptBuilder, angle: f64, phi: f64, rate: f64) -> Result<()> {
    let phi = phi.copysign(angle * b.speed());
    let ramp_s = phi.abs() / rate;
    let ramp_in = b.preview(b.speed(), phi, ramp_s).pose.theta;
    let rest = angle - 2.0 * ramp_in;
    if rest * angle < 0.0 {
        return Err(b.error("the steering ramps alone turn further than asked".into()));
    }
    let v = b.speed();
    b.ramp(v, phi, ramp_s)?
        .hold_heading(rest)?
        .ramp(v, 0.0, ramp_s)?;
    Ok(())
}

fn umbmark(b: &mut ScriptBuilder, direction: f64) -> Result<()> {
    let (side, v) = (4.0, 0.6);
    let phi = 0.95 * b.vehicle().max_steer_rad();
    let rate = 40f64.to_radians();
    // The corner's footprint: distance from its entry (and exit) to the square's vertex.
    let mut probe = ScriptBuilder::new(b.vehicle(), "umbmark");
    probe.ramp(v, 0.0, 0.0)?;
    corner(&mut probe, FRAC_PI_2 * direction, phi, rate)?;
    let p = probe.pose();
    let straight = side - p.x.abs() - p.y.abs();
    if straight <= 0.0 {
        return Err(b.error(format!(
            "a {side} m square is too tight for this vehicle's turning radius"
        )));
    }
    let accel = (v * v / straight).max(ACCEL);
    let ramp = v * v / (2.0 * accel);
    // Start and end at rest in the middle of a side.
    b.speed_to(v, accel)?.hold_distance(straight / 2.0 - ramp)?;
    for i in 0..4 {
        corner(b, FRAC_PI_2 * direction, phi, rate)?;
        let length = if i < 3 {
            straight
        } else {
            straight / 2.0 - ramp
        };
        b.hold_distance(length)?;
    }
    b.speed_to(0.0, accel)?;
    Ok(())
}

fn umbmark_cw(b: &mut ScriptBuilder) -> Result<()> {
    umbmark(b, -1.0)
}

fn umbmark_ccw(b: &mut ScriptBuilder) -> Result<()> {
    umbmark(b, 1.0)
}

fn figure8(b: &mut ScriptBuilder) -> Result<()> {
    let v = 1.2;
    let phi = steer_for_radius(b, 3.0)?;
    let switch_s = 2.0 * phi.abs() / STEER_RATE;
    b.steer_to(phi, STEER_RATE)?;
    let accel = b.preview(v, phi, v / ACCEL).pose.theta;
    b.speed_to(v, ACCEL)?;
    // The steering passes through zero half-way through the switch: the crossing.
    let half_switch = b.preview(v, 0.0, switch_s / 2.0).pose.theta;
    b.hold_heading(TAU - accel - half_switch)?
        .ramp(v, -phi, switch_s)?;
    let heading_now = b.pose().theta;
    let decel = b.preview(0.0, -phi, v / ACCEL).pose.theta;
    b.hold_heading(-heading_now - decel)?.speed_to(0.0, ACCEL)?;
    Ok(())
}

/// Sinusoidal steering over `gates` half-periods of `half_period_m` each.
fn weave(b: &mut ScriptBuilder, gates: usize, half_period_m: f64, amplitude: f64) -> Result<()> {
    const PIECES: usize = 8;
    let half_period_s = half_period_m / b.speed();
    for i in 0..gates * PIECES {
        let a = (i + 1) as f64 / PIECES as f64 * PI;
        let sign = if (i / PIECES) % 2 == 0 { 1.0 } else { -1.0 };
        let phi = sign * amplitude * (a % PI).sin();
        b.ramp(b.speed(), phi.abs() * sign, half_period_s / PIECES as f64)?;
    }
    Ok(())
}

fn slalom(b: &mut ScriptBuilder) -> Result<()> {
    let v = 1.5;
    b.speed_to(v, ACCEL)?.hold_distance(3.0)?;
    weave(b, 10, 5.0, 5f64.to_radians())?;
    b.hold_distance(3.0)?.speed_to(0.0, ACCEL)?;
    Ok(())
}

fn mixed(b: &mut ScriptBuilder) -> Result<()> {
    let tight = steer_for_radius(b, 4.0)?;
    let wide = steer_for_radius(b, 12.0)?;
    b.speed_to(2.0, ACCEL)?.hold_distance(20.0)?;
    corner(b, FRAC_PI_2, tight, STEER_RATE)?;
    b.speed_to(4.0, ACCEL)?.hold_distance(40.0)?;
    corner(b, -FRAC_PI_2, wide, STEER_RATE)?;
    b.speed_to(1.5, ACCEL)?;
    corner(b, PI, tight, STEER_RATE)?;
    b.hold_distance(10.0)?.speed_to(0.0, ACCEL)?.hold(2.0)?;
    // Reverse into a parking space, and out again.
    b.speed_to(-0.8, ACCEL)?.hold_distance(2.0)?;
    corner(b, -FRAC_PI_2, tight, STEER_RATE)?;
    b.speed_to(0.0, ACCEL)?.hold(3.0)?.speed_to(1.0, ACCEL)?;
    corner(b, FRAC_PI_2, tight, STEER_RATE)?;
    b.speed_to(2.5, ACCEL)?.hold_distance(15.0)?;
    weave(b, 8, 6.0, 4f64.to_radians())?;
    corner(b, TAU, wide, STEER_RATE)?;
    b.speed_to(3.0, ACCEL)?.hold_distance(30.0)?;
    corner(b, -PI, tight, STEER_RATE)?;
    b.hold_distance(25.0)?.speed_to(0.0, ACCEL)?;
    Ok(())
}
