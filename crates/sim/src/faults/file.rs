//! The TOML form of a schedule: `[[fault]]` entries read into raw structs (unknown keys
//! refused), then checked once into [`Fault`]s. Errors carry the entry and key
//! (`fault[2].wheel`, counted from 0) and the line and column of the offending value.

use super::names::{
    check_delay_ms, check_duration_s, check_offset_deg, check_start_s, rail_named, wheel_named,
    Name, Parameters,
};
use super::{Fault, Rail};
use crate::error::{Result, SimError};
use odocab_model::config::one_line;
use odocab_model::{Duration, WheelId};
use serde::de::{self, DeserializeSeed, Deserializer, Visitor};
use serde::Deserialize;
use std::convert::Infallible;
use std::fmt;
use std::ops::Range;
use toml::de::{DeValue, ValueDeserializer};
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    fault: Vec<RawFault>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFault {
    kind: Spanned<String>,
    start_s: Spanned<f64>,
    duration_s: Option<Spanned<f64>>,
    wheel: Option<Spanned<String>>,
    rail: Option<Spanned<String>>,
    offset_deg: Option<Spanned<f64>>,
    delay_ms: Option<Spanned<f64>>,
}

/// A check that failed: the key and where its value is.
struct Refused {
    key: &'static str,
    span: Range<usize>,
    message: String,
}

fn refuse<T>(key: &'static str, value: &Spanned<T>, message: String) -> Refused {
    Refused {
        key,
        span: value.span(),
        message,
    }
}

/// An entry's parameters, each taken by the getter the kind calls; what is left over
/// was not for this kind.
struct Entry {
    raw: RawFault,
    name: Name,
}

impl Entry {
    /// The parameter `key`, or an error at the entry's kind, which needs it.
    fn required<T>(
        &self,
        value: Option<Spanned<T>>,
        key: &'static str,
    ) -> Result<Spanned<T>, Refused> {
        value.ok_or_else(|| {
            refuse(
                key,
                &self.raw.kind,
                format!("missing: {} needs {key}", self.name.text()),
            )
        })
    }
}

impl Parameters for Entry {
    type Error = Refused;
    fn wheel(&mut self) -> Result<WheelId, Refused> {
        let v = self.raw.wheel.take();
        let v = self.required(v, "wheel")?;
        wheel_named(v.get_ref()).map_err(|m| refuse("wheel", &v, m))
    }
    fn rail(&mut self) -> Result<Rail, Refused> {
        let v = self.raw.rail.take();
        let v = self.required(v, "rail")?;
        rail_named(v.get_ref()).map_err(|m| refuse("rail", &v, m))
    }
    fn offset_deg(&mut self) -> Result<f64, Refused> {
        let v = self.raw.offset_deg.take();
        let v = self.required(v, "offset_deg")?;
        check_offset_deg(*v.get_ref()).map_err(|m| refuse("offset_deg", &v, m))
    }
    fn delay(&mut self) -> Result<Duration, Refused> {
        let v = self.raw.delay_ms.take();
        let v = self.required(v, "delay_ms")?;
        check_delay_ms(*v.get_ref()).map_err(|m| refuse("delay_ms", &v, m))
    }
}

/// Refuses a key the kind does not take.
fn unused<T>(kind: Name, key: &'static str, value: &Option<Spanned<T>>) -> Result<(), Refused> {
    match value {
        Some(v) => Err(refuse(key, v, format!("{} takes no {key}", kind.text()))),
        None => Ok(()),
    }
}

fn check(raw: RawFault) -> Result<Fault, Refused> {
    let name = Name::parse(raw.kind.get_ref()).map_err(|m| refuse("kind", &raw.kind, m))?;
    let mut entry = Entry { raw, name };
    let kind = name.assemble(&mut entry)?;
    let raw = entry.raw;
    unused(name, "wheel", &raw.wheel)?;
    unused(name, "rail", &raw.rail)?;
    unused(name, "offset_deg", &raw.offset_deg)?;
    unused(name, "delay_ms", &raw.delay_ms)?;
    let start =
        check_start_s(*raw.start_s.get_ref()).map_err(|m| refuse("start_s", &raw.start_s, m))?;
    let end = match &raw.duration_s {
        Some(d) => {
            Some(check_duration_s(start, *d.get_ref()).map_err(|m| refuse("duration_s", d, m))?)
        }
        None => None,
    };
    Ok(Fault { kind, start, end })
}

/// Reads and checks a schedule file.
pub(super) fn parse(text: &str) -> Result<Vec<Fault>> {
    let file: RawFile =
        toml::from_str(text).map_err(|e| SimError::FaultSchedule(one_line(&e, text)))?;
    file.fault
        .into_iter()
        .enumerate()
        .map(|(i, raw)| {
            check(raw).map_err(|r| {
                let message = format!("fault[{i}].{}: {}", r.key, r.message);
                SimError::FaultSchedule(one_line(&toml_error_at(r.span, message), text))
            })
        })
        .collect()
}

/// A toml error at `span`, so that [`one_line`] gives a check's error the line and
/// column it gives a parse error. toml attaches a position only to the errors raised
/// while it reads a value, so this reads a stand-in value at `span` and refuses it.
fn toml_error_at(span: Range<usize>, message: String) -> toml::de::Error {
    let stand_in = ValueDeserializer::from(Spanned::new(span, DeValue::Boolean(false)));
    match Refuse(message).deserialize(stand_in) {
        Ok(never) => match never {},
        Err(e) => e,
    }
}

/// Refuses whatever value it is given, with its message.
struct Refuse(String);

impl<'de> DeserializeSeed<'de> for Refuse {
    type Value = Infallible;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Infallible, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Refuse {
    type Value = Infallible;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("nothing")
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<Infallible, E> {
        Err(E::custom(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_error_gets_the_line_and_column_of_its_value() {
        let text = "[[fault]]\nkind = \"gyro_silent\"\nstart_s = 1.0\n\n[[fault]]\nkind = \"motor_failed\"\nwheel   = \"rx\"\nstart_s = 2.0\n";
        let e = parse(text).expect_err("rx");
        assert_eq!(
            e.to_string(),
            "fault schedule: line 7, column 11: fault[1].wheel: unknown wheel \"rx\"; wheels are fl, fr, f, rl, rr"
        );
    }
}
