//! The mapping of a candump log: the same `[encoders]`, `[wheels.*]`, `[steer]`,
//! `[gyro]` and `[compass]` keys as a CSV mapping's, naming a DBC signal
//! (`MESSAGE.SIGNAL`, or `SIGNAL` alone when unique) where a CSV mapping names a
//! column; `dbc` names the DBC file, `[time] epoch`, and `[actuators]` the signals a
//! backend sends its commands in. Checked into a [`Mapping`] whose columns are the
//! signals, so the CSV reader's conversions, counters and checks apply unchanged.

use super::checked::{ActuatorMap, CanSignals, Mapping, SignalIndex};
use super::columns::{Column, CsvSettings, Epoch, TimeColumn};
use super::errors::{err, toml_error};
use super::signals::{
    check_signals, RawCompass, RawEncoders, RawGyro, RawSteer, RawWheels, WheelMap,
};
use crate::can::dbc::{Dbc, Mux};
use crate::error::Result;
use crate::run_csv::convert::Conv;
use serde::Deserialize;
use std::path::Path;

/// The time column's name: no DBC signal can have it.
pub(crate) const TIME_COLUMN: &str = "(candump time)";

/// Whether a mapping's text is a CAN mapping: it names a DBC file.
pub(super) fn is_can_mapping(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("dbc"))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCanMapping {
    dbc: String,
    time: Option<RawCanTime>,
    #[serde(default)]
    encoders: RawEncoders,
    #[serde(default)]
    wheels: RawWheels,
    steer: Option<RawSteer>,
    gyro: Option<RawGyro>,
    compass: Option<RawCompass>,
    actuators: Option<RawActuators>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCanTime {
    epoch: Option<Epoch>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuators {
    #[serde(default)]
    wheels: RawActuatorWheels,
    steer: Option<String>,
    brake: Option<String>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuatorWheels {
    fl: Option<String>,
    fr: Option<String>,
    f: Option<String>,
    rl: Option<String>,
    rr: Option<String>,
}

/// A CAN mapping's text, parsed and checked, its DBC read from beside it.
pub(super) fn from_toml_str(text: &str, path: &Path) -> Result<Mapping> {
    let raw: RawCanMapping = toml::from_str(text).map_err(|e| toml_error(text, path, e))?;
    // An empty name joins to the mapping's own folder, which no message could name.
    if raw.dbc.trim().is_empty() {
        return Err(err(
            path,
            "dbc",
            "names no file: give the DBC file's path, relative to the mapping",
        ));
    }
    let dbc_path = path.parent().unwrap_or(Path::new("")).join(&raw.dbc);
    let dbc = Dbc::from_file(&dbc_path)?;
    let signals = check_signals(
        path,
        &raw.encoders,
        raw.wheels,
        raw.steer,
        raw.gyro,
        raw.compass,
    )?;
    let mut mapped: Vec<&Column> = Vec::new();
    for w in signals.wheels.iter().flatten() {
        mapped.push(match w {
            WheelMap::Counts { column, .. } => column,
            WheelMap::Speed(c) | WheelMap::Distance(c) => c,
        });
    }
    mapped.extend(signals.steer.as_ref().map(|s| &s.column));
    mapped.extend(signals.gyro.as_ref().map(|g| &g.0));
    mapped.extend(signals.compass.as_ref());
    if mapped.is_empty() {
        return Err(err(
            path,
            "wheels",
            "maps no signal: name the wheels', the steering's, the gyro's or the compass's",
        ));
    }
    let mut names = vec![TIME_COLUMN.to_string()];
    let mut columns = Vec::new();
    for c in mapped {
        let index = resolve(&dbc, path, &c.key, &c.name)?;
        if !names.contains(&c.name) {
            names.push(c.name.clone());
            columns.push(index);
        }
    }
    let actuators = match raw.actuators {
        None => ActuatorMap::default(),
        Some(a) => {
            let one = |key: &str, name: Option<String>| {
                name.map(|n| resolve(&dbc, path, key, &n)).transpose()
            };
            let w = a.wheels;
            ActuatorMap {
                wheels: [
                    one("actuators.wheels.fl", w.fl)?,
                    one("actuators.wheels.fr", w.fr)?,
                    one("actuators.wheels.f", w.f)?,
                    one("actuators.wheels.rl", w.rl)?,
                    one("actuators.wheels.rr", w.rr)?,
                ],
                steer: one("actuators.steer", a.steer)?,
                brake: one("actuators.brake", a.brake)?,
            }
        }
    };
    let csv = CsvSettings {
        columns: Some((names, "the DBC signals it maps".into())),
        ..CsvSettings::default()
    };
    let time = TimeColumn {
        column: Column {
            key: "time".into(),
            name: TIME_COLUMN.into(),
            conv: Conv::IDENTITY,
        },
        ns_per_unit: Some(1),
    };
    let epoch_first = raw.time.and_then(|t| t.epoch) == Some(Epoch::First);
    Ok(Mapping {
        can: Some(CanSignals {
            dbc,
            columns,
            actuators,
        }),
        ..Mapping::new(path, csv, time, epoch_first, signals)
    })
}

/// A signal named in the mapping, found in the DBC and decodable.
fn resolve(dbc: &Dbc, path: &Path, key: &str, name: &str) -> Result<SignalIndex> {
    let (m, s) = dbc.find(name).map_err(|m| err(path, key, m))?;
    if let Mux::Unsupported(why) = dbc.messages()[m].signals[s].mux {
        return Err(err(
            path,
            key,
            format!("signal {name}: {why} is not decoded"),
        ));
    }
    Ok((m, s))
}
