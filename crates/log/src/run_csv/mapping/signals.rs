//! The odometry signals both kinds of mapping name, a CSV column or a DBC signal each:
//! the `[encoders]`, `[wheels.*]`, `[steer]`, `[gyro]` and `[compass]` keys, checked.

use super::columns::{angle_conv, column, positive, AngleUnit, Column};
use super::errors::err;
use crate::error::Result;
use crate::run_csv::convert::{Conv, CounterKind};
use odocab_model::run::SteerSignal;
use serde::Deserialize;
use std::path::Path;

/// The odometry signals both mappings name (a CSV column or a DBC signal), checked.
pub(super) struct Signals {
    pub wheels: [Option<WheelMap>; 5],
    /// The rear-right slot holds the rear axle's centre (`[wheels.rear]`).
    pub rear_axle_mean: bool,
    pub steer: Option<SteerMap>,
    pub gyro: Option<(Column, GyroRead)>,
    pub compass: Option<Column>,
}

pub(super) fn check_signals(
    path: &Path,
    encoders: &RawEncoders,
    wheels: RawWheels,
    steer: Option<RawSteer>,
    gyro: Option<RawGyro>,
    compass: Option<RawCompass>,
) -> Result<Signals> {
    if let Some(c) = encoders.counts_per_rev {
        positive(path, "encoders.counts_per_rev", c)?;
    }
    let RawWheels {
        fl,
        fr,
        f,
        rl,
        rr,
        rear,
    } = wheels;
    let rear_axle_mean = rear.is_some();
    if rear_axle_mean && (rl.is_some() || rr.is_some()) {
        return Err(err(
                path,
                "wheels.rear",
                "the rear axle's centre, one reading for both rear wheels: give it or wheels.rl and wheels.rr, not both",
            ));
    }
    let (rr, rr_name) = match rear {
        Some(axle) => (Some(axle), "rear"),
        None => (rr, "rr"),
    };
    let mut wheels: [Option<WheelMap>; 5] = Default::default();
    for (i, (name, raw)) in [("fl", fl), ("fr", fr), ("f", f), ("rl", rl), (rr_name, rr)]
        .into_iter()
        .enumerate()
    {
        if let Some(raw) = raw {
            wheels[i] = Some(raw.check(path, name, encoders)?);
        }
    }
    let steer = steer.map(|s| s.check(path)).transpose()?;
    let gyro = gyro.map(|g| {
        let deg = Conv::mul(std::f64::consts::PI / 180.0);
        let (conv, read) = match g.unit {
            GyroUnit::V => (Conv::IDENTITY, GyroRead::Volts),
            GyroUnit::MV => (Conv::div(1e3), GyroRead::Volts),
            GyroUnit::DegS => (deg, GyroRead::Rate),
            GyroUnit::RadS => (Conv::IDENTITY, GyroRead::Rate),
            GyroUnit::Deg => (deg, GyroRead::Angle),
            GyroUnit::Rad => (Conv::IDENTITY, GyroRead::Angle),
        };
        (column("gyro.column", g.column, conv), read)
    });
    let compass = compass.map(|c| column("compass.column", c.column, angle_conv(Some(c.unit))));
    Ok(Signals {
        wheels,
        rear_axle_mean,
        steer,
        gyro,
        compass,
    })
}

/// One wheel's signal.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum WheelMap {
    Counts {
        column: Column,
        counts_per_rev: Option<f64>,
        kind: CounterKind,
        bits: u32,
    },
    Speed(Column),
    /// A travelled distance, to m (direction included): read as counts of the
    /// vehicle's encoder on the wheel's nominal radius.
    Distance(Column),
}

/// The steering's signal: `column.conv` applied to the reading less `zero` (taken the
/// shortest way round a `bits`-wide encoder when `wrap` says so).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SteerMap {
    pub column: Column,
    pub zero: f64,
    pub wrap: Option<(CounterKind, u32)>,
    /// φ in rad, or counts whose gain the calibration fits.
    pub signal: SteerSignal,
}

/// What a mapped gyro column holds once converted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum GyroRead {
    /// The output voltage, V.
    Volts,
    /// A yaw rate, rad/s.
    Rate,
    /// An integrated yaw, rad (an IMU's fused heading, in its own frame): the reader
    /// differences it into the rate over each interval.
    Angle,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEncoders {
    counts_per_rev: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWheels {
    fl: Option<RawWheel>,
    fr: Option<RawWheel>,
    f: Option<RawWheel>,
    rl: Option<RawWheel>,
    rr: Option<RawWheel>,
    /// The rear axle's centre: one reading for both rear wheels.
    rear: Option<RawWheel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWheel {
    counts: Option<String>,
    counts_per_rev: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
    direction: Option<f64>,
    speed: Option<String>,
    speed_unit: Option<SpeedUnit>,
    speed_factor: Option<f64>,
    distance: Option<String>,
    distance_factor: Option<f64>,
}

#[derive(Clone, Copy, Deserialize)]
enum SpeedUnit {
    #[serde(rename = "m/s")]
    MS,
    #[serde(rename = "km/h")]
    KmH,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSteer {
    angle: Option<String>,
    unit: Option<AngleUnit>,
    factor: Option<f64>,
    counts: Option<String>,
    counts_per_rad: Option<f64>,
    zero: Option<f64>,
    direction: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
}

#[derive(Clone, Copy, Deserialize)]
enum GyroUnit {
    #[serde(rename = "V")]
    V,
    #[serde(rename = "mV")]
    MV,
    #[serde(rename = "deg/s")]
    DegS,
    #[serde(rename = "rad/s")]
    RadS,
    /// An IMU's integrated yaw, not a rate.
    #[serde(rename = "rad")]
    Rad,
    #[serde(rename = "deg")]
    Deg,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGyro {
    #[serde(alias = "signal")]
    column: String,
    unit: GyroUnit,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCompass {
    #[serde(alias = "signal")]
    column: String,
    #[serde(default = "rad")]
    unit: AngleUnit,
}

fn rad() -> AngleUnit {
    AngleUnit::Rad
}

fn direction(path: &Path, key: &str, d: Option<f64>) -> Result<f64> {
    match d {
        None => Ok(1.0),
        Some(d) if d == 1.0 || d == -1.0 => Ok(d),
        Some(d) => Err(err(path, key, format!("must be 1 or -1, got {d}"))),
    }
}

impl RawWheel {
    fn check(self, path: &Path, name: &str, defaults: &RawEncoders) -> Result<WheelMap> {
        let key = |k: &str| format!("wheels.{name}.{k}");
        let dir = direction(path, &key("direction"), self.direction)?;
        let given = [&self.counts, &self.speed, &self.distance]
            .iter()
            .filter(|c| c.is_some())
            .count();
        if given != 1 {
            let message = if given == 0 {
                "give the column of its counts, of its speed or of its distance"
            } else {
                "give one of counts, speed and distance"
            };
            return Err(err(path, &format!("wheels.{name}"), message));
        }
        let counter_keys =
            self.counts_per_rev.is_some() || self.counter.is_some() || self.bits.is_some();
        let speed_keys = self.speed_unit.is_some() || self.speed_factor.is_some();
        if let Some(counts) = self.counts {
            if speed_keys || self.distance_factor.is_some() {
                return Err(err(path, &key("speed_unit"), "is for a speed column"));
            }
            let counts_per_rev = self.counts_per_rev.or(defaults.counts_per_rev);
            if let Some(c) = self.counts_per_rev {
                positive(path, &key("counts_per_rev"), c)?;
            }
            let kind = self
                .counter
                .or(defaults.counter)
                .unwrap_or(CounterKind::Wrapping);
            let bits = self.bits.or(defaults.bits).unwrap_or(32);
            let bits_key = if self.bits.is_some() {
                key("bits")
            } else {
                "encoders.bits".to_string()
            };
            if matches!(kind, CounterKind::Wrapping | CounterKind::Signed)
                && !(2..=64).contains(&bits)
            {
                return Err(err(
                    path,
                    &bits_key,
                    format!("must be between 2 and 64 (16, 32, 64), got {bits}"),
                ));
            }
            return Ok(WheelMap::Counts {
                column: column(&key("counts"), counts, Conv::mul(dir)),
                counts_per_rev,
                kind,
                bits,
            });
        }
        if counter_keys {
            return Err(err(path, &key("counts_per_rev"), "is for a counts column"));
        }
        if let Some(distance) = self.distance {
            if speed_keys {
                return Err(err(path, &key("speed_unit"), "is for a speed column"));
            }
            let factor = match self.distance_factor {
                Some(f) => positive(path, &key("distance_factor"), f)?,
                None => 1.0,
            };
            return Ok(WheelMap::Distance(column(
                &key("distance"),
                distance,
                Conv::mul(dir * factor),
            )));
        }
        if self.distance_factor.is_some() {
            return Err(err(
                path,
                &key("distance_factor"),
                "is for a distance column",
            ));
        }
        let speed = self.speed.unwrap_or_default();
        let conv = match (self.speed_unit, self.speed_factor) {
            (Some(_), Some(_)) => {
                return Err(err(
                    path,
                    &key("speed_factor"),
                    "give speed_unit or speed_factor, not both",
                ))
            }
            (None, Some(f)) => Conv::mul(dir * positive(path, &key("speed_factor"), f)?),
            (Some(SpeedUnit::KmH), None) => Conv {
                offset: 0.0,
                mul: dir,
                div: 3.6,
            },
            (Some(SpeedUnit::MS) | None, None) => Conv::mul(dir),
        };
        Ok(WheelMap::Speed(column(&key("speed"), speed, conv)))
    }
}

impl RawSteer {
    fn check(self, path: &Path) -> Result<SteerMap> {
        let dir = direction(path, "steer.direction", self.direction)?;
        match (self.angle, self.counts) {
            (Some(_), Some(_)) => Err(err(path, "steer", "give angle or counts, not both")),
            (None, None) => Err(err(
                path,
                "steer",
                "give the column of its angle or of its encoder counts",
            )),
            (Some(angle), None) => {
                if self.counts_per_rad.is_some()
                    || self.zero.is_some()
                    || self.counter.is_some()
                    || self.bits.is_some()
                {
                    return Err(err(path, "steer.counts_per_rad", "is for a counts column"));
                }
                let conv = match (self.unit, self.factor) {
                    (Some(_), Some(_)) => {
                        return Err(err(path, "steer.factor", "give unit or factor, not both"))
                    }
                    (None, Some(f)) => Conv::mul(dir * positive(path, "steer.factor", f)?),
                    (u, None) => Conv::mul(dir * angle_conv(u).mul),
                };
                Ok(SteerMap {
                    column: column("steer.angle", angle, conv),
                    zero: 0.0,
                    wrap: None,
                    signal: SteerSignal::Rad,
                })
            }
            (None, Some(counts)) => {
                if self.unit.is_some() || self.factor.is_some() {
                    return Err(err(path, "steer.unit", "is for an angle column"));
                }
                let zero = self.zero.unwrap_or(0.0);
                if !zero.is_finite() {
                    return Err(err(path, "steer.zero", "must be a finite number"));
                }
                let wrap = match self.counter.unwrap_or(CounterKind::Continuous) {
                    CounterKind::Continuous => {
                        if self.bits.is_some() {
                            return Err(err(
                                path,
                                "steer.bits",
                                "is for a wrapping or signed encoder (steer.counter)",
                            ));
                        }
                        None
                    }
                    CounterKind::Delta => {
                        return Err(err(
                            path,
                            "steer.counter",
                            "\"delta\" is for wheels: a steering angle is absolute, log the encoder's reading (\"wrapping\", \"signed\" or \"continuous\")",
                        ))
                    }
                    kind => {
                        let bits = self.bits.ok_or_else(|| {
                            err(path, "steer.bits", format!("a {} encoder needs its width in bits", if kind == CounterKind::Signed { "signed" } else { "wrapping" }))
                        })?;
                        if !(2..=53).contains(&bits) {
                            return Err(err(
                                path,
                                "steer.bits",
                                format!("must be between 2 and 53 (12, 13, 14, 16), got {bits}"),
                            ));
                        }
                        Some((kind, bits))
                    }
                };
                let (div, signal) = match self.counts_per_rad {
                    Some(c) => (positive(path, "steer.counts_per_rad", c)?, SteerSignal::Rad),
                    None => (1.0, SteerSignal::Counts),
                };
                Ok(SteerMap {
                    column: column(
                        "steer.counts",
                        counts,
                        Conv {
                            offset: 0.0,
                            mul: dir,
                            div,
                        },
                    ),
                    zero,
                    wrap,
                    signal,
                })
            }
        }
    }
}
