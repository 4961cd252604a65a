//! The simulator's own settings: what the vehicle file does not say because only a
//! simulated vehicle has it (true tyre radii, tyre stiffness, servo gains, ground, sensor
//! noise). Read from TOML (`config/sim.toml` documents every key with unit and default;
//! unknown keys are errors), then checked once into [`SimSettings`].

use crate::error::{Result, SimError};
use serde::Deserialize;

/// The shipped settings file, embedded: its values are the defaults below.
pub const DEFAULT_TOML: &str = include_str!("../../../config/sim.toml");

/// The highest physics rate accepted, Hz: a hundred times the default.
pub const MAX_PHYSICS_HZ: u32 = 100_000;

macro_rules! section {
    ($(#[$m:meta])* $name:ident { $($(#[$fm:meta])* $field:ident : $ty:ty = $default:expr),* $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Debug, PartialEq, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name { $($(#[$fm])* pub $field: $ty),* }
        impl Default for $name {
            fn default() -> Self { $name { $($field: $default),* } }
        }
    };
}

section!(
    /// Integration and sampling rates.
    Integration {
        /// Physics steps per second, Hz; a multiple of `sensor_hz`.
        physics_hz: u32 = 1000,
        /// Sensor frames per second, Hz.
        sensor_hz: u32 = 500,
    }
);
section!(
    /// The rigid body.
    Body {
        /// Mass with batteries, kg.
        mass_kg: f64 = 300.0,
        /// Yaw moment of inertia about the centre of mass, kg·m².
        yaw_inertia_kg_m2: f64 = 100.0,
        /// Centre of mass ahead of R, as a fraction of the wheelbase.
        cog_fraction: f64 = 0.5,
    }
);
section!(
    /// The wheels as they really are.
    Wheels {
        /// Spin inertia of a wheel with its motor and gearbox, kg·m².
        inertia_kg_m2: f64 = 0.2,
        /// Mean relative deviation of the true rolling radius from nominal (tyre
        /// compression under load), e.g. −0.0015 = 0.15 % smaller.
        radius_bias: f64 = -0.0015,
        /// Standard deviation of each wheel's own relative deviation, drawn per run.
        radius_sigma: f64 = 0.0004,
        /// Rolling resistance coefficient (resisting force / load).
        rolling_resistance: f64 = 0.015,
        /// Counts by which the encoders advance at once (a coarser quantization than the
        /// datasheet's at the same scale); at least 1.
        encoder_step_counts: u32 = 1,
    }
);
section!(
    /// Each wheel's speed servo.
    Servo {
        /// Proportional speed gain, N·m per rad/s of speed error.
        gain_nm_s_per_rad: f64 = 50.0,
        /// Time constant of the servo's reference filter, s.
        reference_lag_s: f64 = 0.1,
        /// Largest motor torque at the wheel, N·m.
        max_torque_nm: f64 = 50.0,
        /// Largest mechanical power of one motor, W.
        max_power_w: f64 = 1000.0,
    }
);
section!(
    /// The steering actuator (it moves φ; the linkage sets every wheel from φ).
    Steering {
        /// Time constant, s.
        lag_s: f64 = 0.05,
        /// Rate limit of φ, °/s.
        max_rate_deg_s: f64 = 60.0,
    }
);
section!(
    /// The tyres: a contact-patch deflection model with relaxation and a friction circle.
    Tyre {
        /// Longitudinal slip stiffness, N per unit slip ratio.
        longitudinal_stiffness_n: f64 = 12000.0,
        /// Cornering stiffness, N/rad.
        cornering_stiffness_n_per_rad: f64 = 9000.0,
        /// Relaxation length, m.
        relaxation_length_m: f64 = 0.15,
        /// Damping of the contact-patch deflection, N·s/m.
        contact_damping_n_s_per_m: f64 = 1000.0,
        /// Friction coefficient (dry asphalt about 0.8).
        friction: f64 = 0.8,
    }
);
section!(
    /// The ground: random yielding under the tyres, small bumps, varying load.
    Ground {
        /// Standard deviation of the ground's yield speed under a tyre, fraction of speed.
        slip_rms: f64 = 0.001,
        /// Correlation length of that yield, m.
        slip_length_m: f64 = 1.0,
        /// Standard deviation of the ground's slope along a wheel's track (bumps).
        bump_slope_rms: f64 = 0.02,
        /// Correlation length of the slope, m.
        bump_length_m: f64 = 0.3,
        /// Standard deviation of a wheel's load variation, fraction of its static load.
        load_rms: f64 = 0.05,
        /// Correlation length of the load variation, m.
        load_length_m: f64 = 0.3,
    }
);
section!(
    /// The steering-angle sensor.
    SteerSensor {
        /// Resolution, °.
        resolution_deg: f64 = 0.05,
        /// Fixed offset, °.
        offset_deg: f64 = 0.0,
        /// Standard deviation of a further offset drawn per run, °.
        offset_sigma_deg: f64 = 0.03,
    }
);
section!(
    /// The rate gyro, as the seed measured it (digest §9).
    Gyro {
        /// Output at zero rate, V.
        zero_rate_v: f64 = 2.5,
        /// Scale with the axes aligned, mV per °/s.
        scale_mv_per_deg_s: f64 = -22.4,
        /// Angle between the gyro's axis and the vertical, ° (the output scales by cos α).
        mount_angle_deg: f64 = 0.0,
        /// Rate beyond which the output saturates, °/s.
        saturation_deg_s: f64 = 80.0,
        /// White noise, standard deviation of one 500 Hz sample, °/s.
        noise_deg_s: f64 = 0.2,
        /// Standard deviation of the bias drawn per run, °/s.
        bias_sigma_deg_s: f64 = 0.3,
        /// Bias random walk, °/s per √s.
        bias_walk_deg_s_per_sqrt_s: f64 = 0.005,
        /// ADC resolution, bits.
        adc_bits: u32 = 12,
        /// ADC input range, from 0 to this, V.
        adc_full_scale_v: f64 = 5.0,
        /// Serial number of the gyro unit: it alone draws the unit's errors below, so a
        /// vehicle keeps its gyro across runs (`crate::gyro_unit`).
        unit: u64 = 1,
        /// Standard deviation of the unit's scale error, fraction of the scale.
        scale_error_rms: f64 = 0.03,
        /// Standard deviation of the positive half's scale over the negative half's,
        /// fraction.
        asymmetry_rms: f64 = 0.003,
        /// Standard deviation of the unit's nonlinearity (largest departure from the
        /// best line over the range), fraction of full scale.
        nonlinearity_rms: f64 = 0.002,
        /// Standard deviation of the sensing axis' misalignment, per axis, °.
        tilt_sigma_deg: f64 = 1.0,
        /// Standard deviation of the unit's offset of the zero-rate voltage, mV.
        zero_rate_sigma_mv: f64 = 20.0,
    }
);
impl Gyro {
    /// These settings with the unit's shape errors (asymmetry, nonlinearity) at zero:
    /// a unit whose output is a straight line, its scale error, misalignment and null
    /// offset drawn as before (the draws keep their order), which a rate table's line
    /// describes completely.
    pub fn linear(&self) -> Gyro {
        Gyro {
            asymmetry_rms: 0.0,
            nonlinearity_rms: 0.0,
            ..self.clone()
        }
    }

    /// These settings with every unit error at zero: the datasheet's gyro, exactly.
    pub fn datasheet(&self) -> Gyro {
        Gyro {
            scale_error_rms: 0.0,
            asymmetry_rms: 0.0,
            nonlinearity_rms: 0.0,
            tilt_sigma_deg: 0.0,
            zero_rate_sigma_mv: 0.0,
            ..self.clone()
        }
    }
}

section!(
    /// The compass.
    Compass {
        /// Samples per second, Hz; divides the sensor rate.
        rate_hz: f64 = 10.0,
        /// White noise, °.
        noise_deg: f64 = 1.0,
        /// Standard deviation of the heading bias drawn per run, °.
        bias_sigma_deg: f64 = 2.0,
        /// Resolution, °.
        resolution_deg: f64 = 0.1,
    }
);
/// The position fix sensor: a GPS antenna, a total station's prism or a tracker's
/// marker on the body, sampled at its own rate. Off by default: the seed's vehicle has
/// none, and every run without it is as before. `Copy`, unlike the other sections, so
/// that a scenario can carry its own ([`crate::Scenario::fix`]).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fix {
    /// Whether the vehicle has one.
    pub enabled: bool,
    /// Fixes per second, Hz; divides the sensor rate.
    pub rate_hz: f64,
    /// White noise of each coordinate, standard deviation, m.
    pub noise_m: f64,
    /// The tracked point ahead of R along the body's x axis, m (its lever arm).
    pub lever_x_m: f64,
    /// The tracked point left of R along the body's y axis, m.
    pub lever_y_m: f64,
    /// Start of a scheduled outage (no fix at all), s from the run's start.
    pub outage_start_s: f64,
    /// Length of that outage, s (0: none).
    pub outage_s: f64,
    /// Probability that a fix is lost, each on its own.
    pub loss_probability: f64,
    /// Probability that a fix is a multipath jump.
    pub jump_probability: f64,
    /// Smallest jump, m (in a direction drawn uniformly).
    pub jump_min_m: f64,
    /// Largest jump, m.
    pub jump_max_m: f64,
    /// Whether each fix carries the receiver's σ (`noise_m`, which knows nothing of
    /// the jumps); otherwise the estimator uses its calibration's.
    pub report_sigma: bool,
}

impl Default for Fix {
    fn default() -> Fix {
        Fix {
            enabled: false,
            rate_hz: 1.0,
            noise_m: 2.0,
            lever_x_m: 0.0,
            lever_y_m: 0.0,
            outage_start_s: 0.0,
            outage_s: 0.0,
            loss_probability: 0.0,
            jump_probability: 0.0,
            jump_min_m: 10.0,
            jump_max_m: 30.0,
            report_sigma: false,
        }
    }
}

section!(
    /// The battery pack (four 12 V lead-acid blocks).
    Battery {
        /// Capacity, Ah.
        capacity_ah: f64 = 20.0,
        /// Open-circuit voltage when full, V.
        full_v: f64 = 51.0,
        /// Open-circuit voltage when empty, V.
        empty_v: f64 = 46.0,
        /// Internal resistance, Ω.
        internal_resistance_ohm: f64 = 0.05,
        /// Constant draw of the computers and electronics, W.
        electronics_w: f64 = 200.0,
        /// Efficiency of motors and drives, both ways, in (0, 1].
        drive_efficiency: f64 = 0.8,
        /// State of charge at the start, in [0, 1].
        initial_soc: f64 = 1.0,
        /// Resolution of the pack voltage's reading, V (0: exact).
        resolution_v: f64 = 0.01,
    }
);

section!(
    /// How the vehicle is put down at the start of a run: its true start is drawn per
    /// run about the nominal one (the origin, heading 0), as an operator puts a vehicle
    /// on a mark. What the estimators assume is theirs to say (their calibration's
    /// `[start]`), not this.
    Start {
        /// Standard deviation of the start heading, °.
        heading_sigma_deg: f64 = 2.0,
        /// Standard deviation of the start position, per axis, m.
        position_sigma_m: f64 = 0.01,
    }
);

/// Every simulator setting, as read (unchecked).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(missing_docs)]
pub struct SimConfig {
    pub integration: Integration,
    pub body: Body,
    pub wheels: Wheels,
    pub servo: Servo,
    pub steering: Steering,
    pub tyre: Tyre,
    pub ground: Ground,
    pub steer_sensor: SteerSensor,
    pub gyro: Gyro,
    pub compass: Compass,
    pub fix: Fix,
    pub battery: Battery,
    pub start: Start,
}

/// Checked simulator settings: every value physically possible.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimSettings(SimConfig);

fn bad(key: &str, message: String) -> SimError {
    SimError::Config {
        key: key.into(),
        message,
    }
}

fn check(key: &str, value: f64, ok: bool, expected: &str) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(bad(key, format!("must be {expected}, got {value}")))
    }
}

fn positive(key: &str, v: f64) -> Result<()> {
    check(key, v, v > 0.0, "a positive number")
}

fn non_negative(key: &str, v: f64) -> Result<()> {
    check(key, v, v >= 0.0, "zero or positive")
}

/// The fix sensor's values, checked (whether or not it is enabled).
fn check_fix(x: &Fix, sensor_hz: f64) -> Result<()> {
    let r = x.rate_hz;
    let per = sensor_hz / r;
    check(
        "fix.rate_hz",
        r,
        r > 0.0 && (per - per.round()).abs() < 1e-9 && per >= 1.0,
        "a rate that divides integration.sensor_hz",
    )?;
    non_negative("fix.noise_m", x.noise_m)?;
    check("fix.lever_x_m", x.lever_x_m, true, "finite")?;
    check("fix.lever_y_m", x.lever_y_m, true, "finite")?;
    non_negative("fix.outage_start_s", x.outage_start_s)?;
    non_negative("fix.outage_s", x.outage_s)?;
    let probability = |key: &str, p: f64| check(key, p, (0.0..=1.0).contains(&p), "in [0, 1]");
    probability("fix.loss_probability", x.loss_probability)?;
    probability("fix.jump_probability", x.jump_probability)?;
    non_negative("fix.jump_min_m", x.jump_min_m)?;
    check(
        "fix.jump_max_m",
        x.jump_max_m,
        x.jump_max_m >= x.jump_min_m,
        "at least jump_min_m",
    )
}

impl SimConfig {
    /// Parses settings from TOML; missing keys take their defaults.
    pub fn from_toml(text: &str) -> Result<SimConfig> {
        toml::from_str(text).map_err(|e| SimError::Toml(odocab_model::config::one_line(&e, text)))
    }

    /// Checks every value once.
    pub fn check(self) -> Result<SimSettings> {
        let c = &self;
        let i = &c.integration;
        if i.sensor_hz == 0 || i.physics_hz == 0 || i.physics_hz % i.sensor_hz != 0 {
            return Err(bad(
                "integration.physics_hz",
                format!(
                    "must be a positive multiple of sensor_hz ({}), got {}",
                    i.sensor_hz, i.physics_hz
                ),
            ));
        }
        // Every sensor frame takes physics_hz / sensor_hz steps: unbounded, 4·10⁹ Hz made
        // one frame 8·10⁶ steps (the sim_toml fuzz target's timeout).
        if !(1000..=MAX_PHYSICS_HZ).contains(&i.physics_hz) {
            return Err(bad(
                "integration.physics_hz",
                format!(
                    "must be from 1000 to {MAX_PHYSICS_HZ} Hz, got {}",
                    i.physics_hz
                ),
            ));
        }
        positive("body.mass_kg", c.body.mass_kg)?;
        positive("body.yaw_inertia_kg_m2", c.body.yaw_inertia_kg_m2)?;
        let f = c.body.cog_fraction;
        check(
            "body.cog_fraction",
            f,
            (0.0..=1.0).contains(&f),
            "in [0, 1]",
        )?;
        positive("wheels.inertia_kg_m2", c.wheels.inertia_kg_m2)?;
        let b = c.wheels.radius_bias;
        check("wheels.radius_bias", b, b.abs() < 0.1, "within ±0.1")?;
        let s = c.wheels.radius_sigma;
        check(
            "wheels.radius_sigma",
            s,
            (0.0..0.02).contains(&s),
            "in [0, 0.02)",
        )?;
        non_negative("wheels.rolling_resistance", c.wheels.rolling_resistance)?;
        let step = f64::from(c.wheels.encoder_step_counts);
        check(
            "wheels.encoder_step_counts",
            step,
            step >= 1.0,
            "at least 1",
        )?;
        positive("servo.gain_nm_s_per_rad", c.servo.gain_nm_s_per_rad)?;
        positive("servo.reference_lag_s", c.servo.reference_lag_s)?;
        positive("servo.max_torque_nm", c.servo.max_torque_nm)?;
        positive("servo.max_power_w", c.servo.max_power_w)?;
        positive("steering.lag_s", c.steering.lag_s)?;
        positive("steering.max_rate_deg_s", c.steering.max_rate_deg_s)?;
        positive(
            "tyre.longitudinal_stiffness_n",
            c.tyre.longitudinal_stiffness_n,
        )?;
        positive(
            "tyre.cornering_stiffness_n_per_rad",
            c.tyre.cornering_stiffness_n_per_rad,
        )?;
        positive("tyre.relaxation_length_m", c.tyre.relaxation_length_m)?;
        non_negative(
            "tyre.contact_damping_n_s_per_m",
            c.tyre.contact_damping_n_s_per_m,
        )?;
        positive("tyre.friction", c.tyre.friction)?;
        let g = &c.ground;
        non_negative("ground.slip_rms", g.slip_rms)?;
        positive("ground.slip_length_m", g.slip_length_m)?;
        non_negative("ground.bump_slope_rms", g.bump_slope_rms)?;
        positive("ground.bump_length_m", g.bump_length_m)?;
        let l = g.load_rms;
        check("ground.load_rms", l, (0.0..0.5).contains(&l), "in [0, 0.5)")?;
        positive("ground.load_length_m", g.load_length_m)?;
        non_negative("steer_sensor.resolution_deg", c.steer_sensor.resolution_deg)?;
        check(
            "steer_sensor.offset_deg",
            c.steer_sensor.offset_deg,
            true,
            "finite",
        )?;
        non_negative(
            "steer_sensor.offset_sigma_deg",
            c.steer_sensor.offset_sigma_deg,
        )?;
        let y = &c.gyro;
        check("gyro.zero_rate_v", y.zero_rate_v, true, "finite")?;
        let s = y.scale_mv_per_deg_s;
        check("gyro.scale_mv_per_deg_s", s, s != 0.0, "non-zero")?;
        check("gyro.mount_angle_deg", y.mount_angle_deg, true, "finite")?;
        positive("gyro.saturation_deg_s", y.saturation_deg_s)?;
        non_negative("gyro.noise_deg_s", y.noise_deg_s)?;
        non_negative("gyro.bias_sigma_deg_s", y.bias_sigma_deg_s)?;
        non_negative(
            "gyro.bias_walk_deg_s_per_sqrt_s",
            y.bias_walk_deg_s_per_sqrt_s,
        )?;
        if !(1..=24).contains(&y.adc_bits) {
            return Err(bad(
                "gyro.adc_bits",
                format!("must be between 1 and 24, got {}", y.adc_bits),
            ));
        }
        positive("gyro.adc_full_scale_v", y.adc_full_scale_v)?;
        let spread = |key: &str, v: f64, below: f64| {
            check(
                key,
                v,
                (0.0..below).contains(&v),
                &format!("in [0, {below})"),
            )
        };
        spread("gyro.scale_error_rms", y.scale_error_rms, 0.2)?;
        spread("gyro.asymmetry_rms", y.asymmetry_rms, 0.1)?;
        spread("gyro.nonlinearity_rms", y.nonlinearity_rms, 0.05)?;
        spread("gyro.tilt_sigma_deg", y.tilt_sigma_deg, 10.0)?;
        spread("gyro.zero_rate_sigma_mv", y.zero_rate_sigma_mv, 500.0)?;
        let r = c.compass.rate_hz;
        let per = f64::from(i.sensor_hz) / r;
        check(
            "compass.rate_hz",
            r,
            r > 0.0 && (per - per.round()).abs() < 1e-9 && per >= 1.0,
            "a rate that divides integration.sensor_hz",
        )?;
        non_negative("compass.noise_deg", c.compass.noise_deg)?;
        non_negative("compass.bias_sigma_deg", c.compass.bias_sigma_deg)?;
        non_negative("compass.resolution_deg", c.compass.resolution_deg)?;
        check_fix(&c.fix, f64::from(i.sensor_hz))?;
        let p = &c.battery;
        positive("battery.capacity_ah", p.capacity_ah)?;
        positive("battery.empty_v", p.empty_v)?;
        check(
            "battery.full_v",
            p.full_v,
            p.full_v > p.empty_v,
            "above empty_v",
        )?;
        non_negative("battery.internal_resistance_ohm", p.internal_resistance_ohm)?;
        non_negative("battery.electronics_w", p.electronics_w)?;
        non_negative("battery.resolution_v", p.resolution_v)?;
        let e = p.drive_efficiency;
        check(
            "battery.drive_efficiency",
            e,
            e > 0.0 && e <= 1.0,
            "in (0, 1]",
        )?;
        let s = p.initial_soc;
        check(
            "battery.initial_soc",
            s,
            (0.0..=1.0).contains(&s),
            "in [0, 1]",
        )?;
        non_negative("start.heading_sigma_deg", c.start.heading_sigma_deg)?;
        non_negative("start.position_sigma_m", c.start.position_sigma_m)?;
        Ok(SimSettings(self))
    }
}

impl SimSettings {
    /// The defaults with every random error source off: true radii nominal, flat
    /// ground that never yields, no steering-sensor offset, the datasheet's gyro unit,
    /// the start exactly at the origin (sensor noise stays).
    pub fn quiet() -> SimSettings {
        let mut c = SimConfig::default();
        c.gyro = c.gyro.datasheet();
        c.wheels.radius_bias = 0.0;
        c.wheels.radius_sigma = 0.0;
        c.ground.slip_rms = 0.0;
        c.ground.bump_slope_rms = 0.0;
        c.ground.load_rms = 0.0;
        c.steer_sensor.offset_sigma_deg = 0.0;
        c.start.heading_sigma_deg = 0.0;
        c.start.position_sigma_m = 0.0;
        SimSettings(c)
    }

    /// These settings with the fix sensor `fix` (checked against the rest).
    pub fn with_fix(self, fix: Fix) -> Result<SimSettings> {
        SimConfig { fix, ..self.0 }.check()
    }

    /// These settings with the start exactly the nominal one (a surveyed start).
    pub fn with_surveyed_start(mut self) -> SimSettings {
        self.0.start.heading_sigma_deg = 0.0;
        self.0.start.position_sigma_m = 0.0;
        self
    }

    /// Parses and checks settings from TOML.
    pub fn from_toml(text: &str) -> Result<SimSettings> {
        SimConfig::from_toml(text)?.check()
    }

    /// The values.
    pub fn config(&self) -> &SimConfig {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_file_is_the_defaults() {
        let parsed = SimConfig::from_toml(DEFAULT_TOML).expect("shipped file parses");
        assert_eq!(parsed, SimConfig::default());
        assert!(parsed.check().is_ok());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = SimConfig::from_toml("[tyre]\nfriction_coef = 0.8\n").expect_err("unknown");
        assert!(e.to_string().contains("friction_coef"), "{e}");
        let e = SimSettings::from_toml("[tyre]\nfriction = -1.0\n").expect_err("negative");
        assert!(e.to_string().contains("tyre.friction"), "{e}");
        let e = SimSettings::from_toml("[integration]\nphysics_hz = 750\n").expect_err("750");
        assert!(e.to_string().contains("integration.physics_hz"), "{e}");
        let text = "[integration]\nphysics_hz = 4000000000\nsensor_hz = 500\n";
        let e = SimSettings::from_toml(text).expect_err("4 GHz");
        assert!(e.to_string().contains("integration.physics_hz"), "{e}");
        let text = format!("[integration]\nphysics_hz = {MAX_PHYSICS_HZ}\n");
        assert!(SimSettings::from_toml(&text).is_ok(), "{text}");
        let e = SimSettings::from_toml("[fix]\nrate_hz = 3.0\n").expect_err("500/3");
        assert!(e.to_string().contains("fix.rate_hz"), "{e}");
        let e = SimSettings::from_toml("[fix]\njump_min_m = 5.0\njump_max_m = 4.0\n")
            .expect_err("empty range");
        assert!(e.to_string().contains("fix.jump_max_m"), "{e}");
        let e = SimSettings::from_toml("[fix]\njump_probability = 1.5\n").expect_err("> 1");
        assert!(e.to_string().contains("fix.jump_probability"), "{e}");
    }
}
