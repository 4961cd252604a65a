//! Vehicle geometry: one description for the four-wheel-steering Cycab, the ordinary
//! front-steered car and the tricycle.
//!
//! Every kind is the same two-axle body: the front axle's virtual wheel at F steers by
//! the driver's angle φ, the rear axle's virtual wheel at R by −k·φ. A front-steered car
//! is k = 0; a tricycle is k = 0 with a single front wheel on the centre line (front
//! track 0). Wheel positions are in the body frame, from R, x forward and y left.

use crate::error::{ModelError, Result};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// The most wheels a vehicle has.
pub const MAX_WHEELS: usize = 4;

/// Which wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WheelId {
    /// Front left.
    FrontLeft,
    /// Front right.
    FrontRight,
    /// The single front wheel of a tricycle.
    Front,
    /// Rear left.
    RearLeft,
    /// Rear right.
    RearRight,
}

impl WheelId {
    /// Short name used in configuration files, JSON and logs: `fl`, `fr`, `f`, `rl`, `rr`.
    pub const fn name(self) -> &'static str {
        match self {
            WheelId::FrontLeft => "fl",
            WheelId::FrontRight => "fr",
            WheelId::Front => "f",
            WheelId::RearLeft => "rl",
            WheelId::RearRight => "rr",
        }
    }

    /// The wheel of a short name.
    pub fn from_name(name: &str) -> Option<WheelId> {
        [
            WheelId::FrontLeft,
            WheelId::FrontRight,
            WheelId::Front,
            WheelId::RearLeft,
            WheelId::RearRight,
        ]
        .into_iter()
        .find(|w| w.name() == name)
    }

    /// Whether the wheel is on the front axle.
    pub const fn is_front(self) -> bool {
        matches!(
            self,
            WheelId::FrontLeft | WheelId::FrontRight | WheelId::Front
        )
    }
}

/// How the wheels are steered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VehicleKind {
    /// Front and rear axles steer, the rear by −k·φ (the Cycab).
    FourWheelSteering,
    /// Only the front axle steers (k = 0): the usual car, bicycle model.
    FrontSteering,
    /// One steered front wheel on the centre line, a fixed rear axle.
    Tricycle,
}

impl VehicleKind {
    /// The configuration file's name for it.
    pub const fn name(self) -> &'static str {
        match self {
            VehicleKind::FourWheelSteering => "four-wheel-steering",
            VehicleKind::FrontSteering => "front-steering",
            VehicleKind::Tricycle => "tricycle",
        }
    }
}

/// Which wheels are driven by motors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Traction {
    /// Every wheel (the Cycab: one motor per wheel).
    All,
    /// The front wheel(s).
    Front,
    /// The rear wheels.
    Rear,
}

impl Traction {
    /// The configuration file's name for it.
    pub const fn name(self) -> &'static str {
        match self {
            Traction::All => "all",
            Traction::Front => "front",
            Traction::Rear => "rear",
        }
    }

    fn drives(self, wheel: WheelId) -> bool {
        match self {
            Traction::All => true,
            Traction::Front => wheel.is_front(),
            Traction::Rear => !wheel.is_front(),
        }
    }
}

/// One wheel of a vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheel {
    /// Which wheel.
    pub id: WheelId,
    /// Contact point, body frame from R, forward, m.
    pub x_m: f64,
    /// Contact point, body frame from R, left, m.
    pub y_m: f64,
    /// Nominal rolling radius, m (what the controller and odometry believe).
    pub radius_m: f64,
    /// Driven by a motor.
    pub driven: bool,
    /// Carries an encoder.
    pub has_encoder: bool,
}

/// The wheel encoders: resolution and counter width.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EncoderSpec {
    /// Counts per wheel revolution (after any gearbox), counts/rev.
    pub counts_per_rev: u32,
    /// Width of the hardware counter that wraps around, bits.
    pub counter_bits: u32,
}

impl EncoderSpec {
    /// Wheel rotation of one count, rad.
    pub fn rad_per_count(&self) -> f64 {
        std::f64::consts::TAU / f64::from(self.counts_per_rev)
    }
}

/// Unchecked vehicle parameters, as read from a configuration file or written in code.
/// [`Vehicle::new`] checks them once; the rest of the code only sees a [`Vehicle`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleParams {
    /// A short name, e.g. `cycab`.
    pub name: String,
    /// The steering arrangement.
    pub kind: VehicleKind,
    /// Which wheels are driven.
    pub traction: Traction,
    /// Distance from R to F, m.
    pub wheelbase_m: f64,
    /// Distance between the front wheels' contact points, m (0 for a tricycle).
    pub front_track_m: f64,
    /// Distance between the rear wheels' contact points, m.
    pub rear_track_m: f64,
    /// Nominal rolling radius of each wheel, m, in [`Vehicle::wheels`] order.
    pub wheel_radius_m: Vec<(WheelId, f64)>,
    /// Rear steering ratio k: the rear axle steers by −k·φ.
    pub rear_steer_ratio: f64,
    /// Limit of the driver's steering angle |φ|, rad.
    pub max_steer_rad: f64,
    /// Top speed |v_F|, m/s.
    pub top_speed_m_s: f64,
    /// How much of the ideal Jeantaud/Ackermann correction the steering linkage achieves:
    /// 1 = every wheel at the angle rolling without slip needs, 0 = all wheels of an axle
    /// parallel at the axle's angle.
    pub ackermann_fraction: f64,
    /// The wheel encoders.
    pub encoder: EncoderSpec,
    /// Wheels that carry an encoder.
    pub encoder_wheels: Vec<WheelId>,
    /// The rear encoders read the rear axle's mean rotation (one sensor ahead of the
    /// differential: a motor's Hall count, a drive-shaft encoder, a logged axle-centre
    /// speed): a rear wheel's reading stands for the mean of both.
    #[serde(default)]
    pub rear_axle_mean: bool,
}

impl From<Vehicle> for VehicleParams {
    fn from(vehicle: Vehicle) -> VehicleParams {
        VehicleParams::of(&vehicle)
    }
}

impl TryFrom<VehicleParams> for Vehicle {
    type Error = ModelError;
    fn try_from(params: VehicleParams) -> Result<Vehicle> {
        Vehicle::new(params)
    }
}

impl VehicleParams {
    /// The parameters of an existing vehicle (to change some and check it again).
    pub fn of(vehicle: &Vehicle) -> VehicleParams {
        VehicleParams {
            name: vehicle.name.clone(),
            kind: vehicle.kind,
            traction: vehicle.traction,
            wheelbase_m: vehicle.wheelbase_m,
            front_track_m: vehicle.front_track_m,
            rear_track_m: vehicle.rear_track_m,
            wheel_radius_m: vehicle
                .wheels()
                .iter()
                .map(|w| (w.id, w.radius_m))
                .collect(),
            rear_steer_ratio: vehicle.rear_steer_ratio(),
            max_steer_rad: vehicle.max_steer_rad(),
            top_speed_m_s: vehicle.top_speed_m_s(),
            ackermann_fraction: vehicle.ackermann_fraction(),
            encoder: vehicle.encoder(),
            encoder_wheels: vehicle
                .wheels()
                .iter()
                .filter(|w| w.has_encoder)
                .map(|w| w.id)
                .collect(),
            rear_axle_mean: vehicle.rear_axle_mean,
        }
    }
}

/// A checked vehicle: every value is physically possible, so the kinematics never
/// divides by zero inside the steering range (at a front-driven tricycle's 90°, where R
/// stands still, only what is per metre of R has no value:
/// the curvature of R's path, `kinematics::rear_path_curvature`).
/// Serialized as its [`VehicleParams`], and checked again when read (a recording
/// keeps the vehicle its estimators were given).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "VehicleParams", try_from = "VehicleParams")]
pub struct Vehicle {
    name: String,
    kind: VehicleKind,
    traction: Traction,
    wheelbase_m: f64,
    front_track_m: f64,
    rear_track_m: f64,
    rear_steer_ratio: f64,
    max_steer_rad: f64,
    top_speed_m_s: f64,
    ackermann_fraction: f64,
    encoder: EncoderSpec,
    wheels: [Wheel; MAX_WHEELS],
    wheel_count: usize,
    rear_axle_mean: bool,
}

fn config_error(key: impl Into<String>, message: impl Into<String>) -> ModelError {
    ModelError::Config {
        key: key.into(),
        message: message.into(),
    }
}

/// The steering limit, once it is known to be positive. Every vehicle stays below 90°
/// but a front-driven tricycle, which may reach it and turn on the spot about R:
/// - a car's or the Cycab's steered pair would have the centre of rotation between its
///   wheels well before 90° (the centre check refuses that too; this message is clearer);
/// - a rear-driven tricycle's rear axle moves at v_R = v_F cos φ, which is 0 at 90°: its
///   motor cannot move the vehicle there (and v_F from v_R is undetermined).
fn check_steer_limit(p: &VehicleParams) -> Result<()> {
    let front_driven_tricycle = p.kind == VehicleKind::Tricycle && p.traction == Traction::Front;
    let degrees = p.max_steer_rad.to_degrees();
    // A limit given as 90 in degrees converts to π/2 to the last bit; allow that bit.
    if front_driven_tricycle && p.max_steer_rad > FRAC_PI_2 * (1.0 + f64::EPSILON) {
        return Err(config_error(
            "max_steer_deg",
            format!("must be at most 90° for a tricycle, got {degrees:.3}°"),
        ));
    }
    if !front_driven_tricycle && p.max_steer_rad >= FRAC_PI_2 {
        let why = if p.kind == VehicleKind::Tricycle {
            " for a rear-driven tricycle (at 90° its rear axle stands still and cannot move it)"
        } else {
            ""
        };
        return Err(config_error(
            "max_steer_deg",
            format!("must be below 90°{why}, got {degrees:.3}°"),
        ));
    }
    Ok(())
}

fn positive(key: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(config_error(
            key,
            format!("must be a positive number, got {value}"),
        ))
    }
}

impl Vehicle {
    /// Checks `params` and builds the vehicle, or names the key that is impossible.
    pub fn new(params: VehicleParams) -> Result<Vehicle> {
        let p = params;
        let tricycle = p.kind == VehicleKind::Tricycle;
        positive("wheelbase_m", p.wheelbase_m)?;
        positive("rear_track_m", p.rear_track_m)?;
        if tricycle {
            if p.front_track_m != 0.0 {
                return Err(config_error(
                    "front_track_m",
                    "a tricycle has one front wheel on the centre line: leave it out or set 0",
                ));
            }
        } else {
            positive("front_track_m", p.front_track_m)?;
        }
        positive("max_steer_deg", p.max_steer_rad)?;
        check_steer_limit(&p)?;
        positive("top_speed_m_s", p.top_speed_m_s)?;
        let k = p.rear_steer_ratio;
        if !k.is_finite() {
            return Err(config_error(
                "rear_steer_ratio",
                format!("must be finite, got {k}"),
            ));
        }
        if p.kind != VehicleKind::FourWheelSteering && k != 0.0 {
            return Err(config_error(
                "rear_steer_ratio",
                format!(
                    "a {} vehicle has fixed rear wheels: k must be 0, got {k}",
                    p.kind.name()
                ),
            ));
        }
        if (k * p.max_steer_rad).abs() >= FRAC_PI_2 {
            return Err(config_error(
                "rear_steer_ratio",
                format!(
                    "k·φ reaches 90° inside the steering range (|k|·max_steer = {:.3}°): cos kφ would vanish",
                    (k * p.max_steer_rad).abs().to_degrees()
                ),
            ));
        }
        if !(0.0..=1.0).contains(&p.ackermann_fraction) {
            return Err(config_error(
                "ackermann_fraction",
                format!("must be between 0 and 1, got {}", p.ackermann_fraction),
            ));
        }
        if p.encoder.counts_per_rev == 0 {
            return Err(config_error("encoder.counts_per_rev", "must be at least 1"));
        }
        if !(2..=63).contains(&p.encoder.counter_bits) {
            return Err(config_error(
                "encoder.counter_bits",
                format!("must be between 2 and 63, got {}", p.encoder.counter_bits),
            ));
        }
        if tricycle && p.traction == Traction::All {
            return Err(config_error(
                "traction",
                "a tricycle is driven by its front wheel or its rear axle: \"front\" or \"rear\"",
            ));
        }

        let ids: &[WheelId] = if tricycle {
            &[WheelId::Front, WheelId::RearLeft, WheelId::RearRight]
        } else {
            &[
                WheelId::FrontLeft,
                WheelId::FrontRight,
                WheelId::RearLeft,
                WheelId::RearRight,
            ]
        };
        for (id, _) in &p.wheel_radius_m {
            if !ids.contains(id) {
                return Err(config_error(
                    format!("wheel_radius_m.{}", id.name()),
                    format!("a {} vehicle has no such wheel", p.kind.name()),
                ));
            }
        }
        for id in &p.encoder_wheels {
            if !ids.contains(id) {
                return Err(config_error(
                    "encoder.wheels",
                    format!("a {} vehicle has no wheel {:?}", p.kind.name(), id.name()),
                ));
            }
        }
        let placeholder = Wheel {
            id: WheelId::RearLeft,
            x_m: 0.0,
            y_m: 0.0,
            radius_m: 1.0,
            driven: false,
            has_encoder: false,
        };
        let mut wheels = [placeholder; MAX_WHEELS];
        for (slot, &id) in wheels.iter_mut().zip(ids) {
            let key = format!("wheel_radius_m.{}", id.name());
            let radius = p
                .wheel_radius_m
                .iter()
                .find(|(w, _)| *w == id)
                .map(|(_, r)| *r)
                .ok_or_else(|| config_error(&key, "missing"))?;
            positive(&key, radius)?;
            let (x, track) = if id.is_front() {
                (p.wheelbase_m, p.front_track_m)
            } else {
                (0.0, p.rear_track_m)
            };
            let y = match id {
                WheelId::FrontLeft | WheelId::RearLeft => track / 2.0,
                WheelId::FrontRight | WheelId::RearRight => -track / 2.0,
                WheelId::Front => 0.0,
            };
            *slot = Wheel {
                id,
                x_m: x,
                y_m: y,
                radius_m: radius,
                driven: p.traction.drives(id),
                has_encoder: p.encoder_wheels.contains(&id),
            };
        }
        let vehicle = Vehicle {
            name: p.name,
            kind: p.kind,
            traction: p.traction,
            wheelbase_m: p.wheelbase_m,
            front_track_m: p.front_track_m,
            rear_track_m: p.rear_track_m,
            rear_steer_ratio: k,
            max_steer_rad: p.max_steer_rad,
            top_speed_m_s: p.top_speed_m_s,
            ackermann_fraction: p.ackermann_fraction,
            encoder: p.encoder,
            wheels,
            wheel_count: ids.len(),
            rear_axle_mean: p.rear_axle_mean,
        };
        vehicle.check_centre_outside_steered_pairs()?;
        Ok(vehicle)
    }

    /// A pair of steered wheels (the front pair of a car or the Cycab, the Cycab's rear
    /// pair) cannot have the centre of rotation between them: the inner wheel would have
    /// to steer past 90°, which no linkage does. An unsteered pair may: its inner wheel
    /// just rolls backwards (the wheel law gives it that sign), as a tricycle's free rear
    /// wheels do when it turns on the spot. So only steered pairs are checked.
    fn check_centre_outside_steered_pairs(&self) -> Result<()> {
        let front = if self.kind == VehicleKind::Tricycle {
            None // one steered wheel, on the centre line
        } else {
            Some(self.front_track_m / 2.0)
        };
        let rear = (self.rear_steer_ratio != 0.0).then_some(self.rear_track_m / 2.0);
        let Some(steered_half_track) = front.into_iter().chain(rear).reduce(f64::max) else {
            return Ok(());
        };
        let (df, dr) = self.axle_angles(self.max_steer_rad);
        let centre =
            crate::axle_motion::motion_from_axle_angles(self.wheelbase_m(), 1.0, df, dr).centre;
        match centre {
            Some((_, cy)) if cy.abs() <= steered_half_track => Err(config_error(
                "max_steer_deg",
                format!(
                    "at full lock the centre of rotation is {:.3} m from the centre line, inside the steered wheels' half-track {steered_half_track:.3} m: the inner wheel would have to steer past 90°",
                    cy.abs()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// The vehicle's short name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The steering arrangement.
    pub fn kind(&self) -> VehicleKind {
        self.kind
    }
    /// Which wheels are driven.
    pub fn traction(&self) -> Traction {
        self.traction
    }
    /// l_w: distance from R to F, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.wheelbase_m
    }
    /// Front track, m (0 for a tricycle).
    pub fn front_track_m(&self) -> f64 {
        self.front_track_m
    }
    /// Rear track L (the seed's E), m: the one the rear-encoder odometry uses.
    pub fn rear_track_m(&self) -> f64 {
        self.rear_track_m
    }
    /// Rear steering ratio k.
    pub fn rear_steer_ratio(&self) -> f64 {
        self.rear_steer_ratio
    }
    /// Steering limit |φ|, rad.
    pub fn max_steer_rad(&self) -> f64 {
        self.max_steer_rad
    }
    /// Top speed |v_F|, m/s.
    pub fn top_speed_m_s(&self) -> f64 {
        self.top_speed_m_s
    }
    /// Share of the ideal Ackermann correction the linkage achieves, in [0, 1].
    pub fn ackermann_fraction(&self) -> f64 {
        self.ackermann_fraction
    }
    /// The wheel encoders.
    pub fn encoder(&self) -> EncoderSpec {
        self.encoder
    }
    /// Whether a rear wheel's reading is the rear axle's mean ([`VehicleParams::rear_axle_mean`]).
    pub fn rear_axle_mean(&self) -> bool {
        self.rear_axle_mean
    }
    /// This vehicle with its rear readings taken as the rear axle's mean.
    pub fn with_rear_axle_mean(mut self) -> Vehicle {
        self.rear_axle_mean = true;
        self
    }
    /// The wheels: fl, fr, rl, rr, or f, rl, rr for a tricycle.
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels[..self.wheel_count]
    }
    /// One wheel, if the vehicle has it.
    pub fn wheel(&self, id: WheelId) -> Option<&Wheel> {
        self.wheels().iter().find(|w| w.id == id)
    }

    /// The virtual axle angles (δ_F, δ_R) = (φ, −k·φ), rad.
    pub fn axle_angles(&self, phi: f64) -> (f64, f64) {
        (phi, -self.rear_steer_ratio * phi)
    }

    /// Checks a driver's steering angle against the limit.
    pub fn check_steer(&self, phi: f64) -> Result<f64> {
        crate::error::finite("steering angle", phi)?;
        // A margin of one part in 10¹² so that a limit given in degrees round-trips.
        if phi.abs() > self.max_steer_rad * (1.0 + 1e-12) {
            return Err(ModelError::SteerOutOfRange {
                angle_deg: phi.to_degrees(),
                limit_deg: self.max_steer_rad.to_degrees(),
            });
        }
        Ok(phi)
    }

    /// Checks a driver's front-axle speed against the top speed.
    pub fn check_speed(&self, v_f: f64) -> Result<f64> {
        crate::error::finite("speed", v_f)?;
        if v_f.abs() > self.top_speed_m_s * (1.0 + 1e-12) {
            return Err(ModelError::SpeedOutOfRange {
                speed_m_s: v_f,
                limit_m_s: self.top_speed_m_s,
            });
        }
        Ok(v_f)
    }

    /// A per-wheel table filled by `f`, in [`Vehicle::wheels`] order.
    pub fn per_wheel<T: Copy + Default>(&self, mut f: impl FnMut(&Wheel) -> T) -> PerWheel<T> {
        let mut out = PerWheel {
            ids: [WheelId::RearLeft; MAX_WHEELS],
            values: [T::default(); MAX_WHEELS],
            len: self.wheel_count,
        };
        for (i, w) in self.wheels().iter().enumerate() {
            out.ids[i] = w.id;
            out.values[i] = f(w);
        }
        out
    }
}

/// One value per wheel of a vehicle, without allocation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerWheel<T> {
    ids: [WheelId; MAX_WHEELS],
    values: [T; MAX_WHEELS],
    len: usize,
}

impl<T: Copy> PerWheel<T> {
    /// The value of one wheel, if the vehicle has it.
    pub fn get(&self, id: WheelId) -> Option<T> {
        self.iter().find(|(w, _)| *w == id).map(|(_, v)| v)
    }
    /// Sets the value of one wheel; returns false if the vehicle has no such wheel.
    pub fn set(&mut self, id: WheelId, value: T) -> bool {
        match self.ids[..self.len].iter().position(|w| *w == id) {
            Some(i) => {
                self.values[i] = value;
                true
            }
            None => false,
        }
    }
    /// (wheel, value) pairs in the vehicle's wheel order.
    pub fn iter(&self) -> impl Iterator<Item = (WheelId, T)> + '_ {
        self.ids[..self.len]
            .iter()
            .copied()
            .zip(self.values[..self.len].iter().copied())
    }
    /// The values in the vehicle's wheel order.
    pub fn values(&self) -> &[T] {
        &self.values[..self.len]
    }
    /// Number of wheels.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether there are no wheels (never, for a valid vehicle).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Applies `f` to every value.
    pub fn map<U: Copy + Default>(&self, mut f: impl FnMut(WheelId, T) -> U) -> PerWheel<U> {
        let mut values = [U::default(); MAX_WHEELS];
        for ((out, &id), &value) in values
            .iter_mut()
            .zip(&self.ids)
            .zip(&self.values)
            .take(self.len)
        {
            *out = f(id, value);
        }
        PerWheel {
            ids: self.ids,
            values,
            len: self.len,
        }
    }
}
