//! The command-line form of a fault: `kind[:parameter]@start[+duration]` (grammar in the
//! parent module's documentation).

use super::names::{
    check_delay_ms, check_duration_s, check_offset_deg, check_start_s, rail_named, wheel_named,
    Name, Parameters,
};
use super::{Fault, Rail};
use odocab_model::{Duration, WheelId};

const GRAMMAR: &str = "expected kind[:parameter]@start[+duration], e.g. encoder_stuck:rl@10+5";

/// The text after the kind's `:`, handed to the one getter the kind calls.
struct Param<'a> {
    name: Name,
    text: Option<&'a str>,
}

impl Param<'_> {
    fn take(&mut self, what: &str, example: &str) -> Result<&str, String> {
        let kind = self.name.text();
        self.text
            .take()
            .ok_or_else(|| format!("{kind} needs {what}, e.g. {kind}:{example}@10+5"))
    }
}

impl Parameters for Param<'_> {
    type Error = String;
    fn wheel(&mut self) -> Result<WheelId, String> {
        wheel_named(self.take("a wheel", "rl")?)
    }
    fn rail(&mut self) -> Result<Rail, String> {
        rail_named(self.take("a rail", "high")?)
    }
    fn offset_deg(&mut self) -> Result<f64, String> {
        number(self.take("an offset", "20deg")?, "deg", true, "offset").and_then(check_offset_deg)
    }
    fn delay(&mut self) -> Result<Duration, String> {
        number(self.take("a delay", "15ms")?, "ms", true, "delay").and_then(check_delay_ms)
    }
}

/// A finite number followed by `unit` (which may be left out unless `required`).
fn number(text: &str, unit: &str, required: bool, what: &str) -> Result<f64, String> {
    let digits = match text.strip_suffix(unit) {
        Some(digits) => digits,
        None if !required => text,
        None => return Err(format!("{what} {text:?} needs its unit, e.g. 20{unit}")),
    };
    digits
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{what} {text:?} is not a number"))
}

/// Parses a spec; the error says what is wrong, without the spec itself.
pub(super) fn parse(spec: &str) -> Result<Fault, String> {
    let (head, window) = spec
        .trim()
        .split_once('@')
        .ok_or_else(|| format!("no \"@start\"; {GRAMMAR}"))?;
    let (name, param) = match head.split_once(':') {
        Some((name, param)) => (name, Some(param)),
        None => (head, None),
    };
    let name = Name::parse(name)?;
    let mut param = Param { name, text: param };
    let kind = name.assemble(&mut param)?;
    if let Some(extra) = param.text {
        return Err(format!("{} takes no parameter, got {extra:?}", name.text()));
    }
    let (start, duration) = match window.split_once('+') {
        Some((start, duration)) => (start, Some(duration)),
        None => (window, None),
    };
    let start = check_start_s(number(start, "s", false, "start")?)?;
    let end = duration
        .map(|d| number(d, "s", false, "duration").and_then(|d| check_duration_s(start, d)))
        .transpose()?;
    Ok(Fault { kind, start, end })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::FaultKind;

    #[test]
    fn every_kind_reads_back_from_its_display() {
        for spec in [
            "encoder_stuck:rl@10+5",
            "encoder_dropout:f@0.5",
            "gyro_silent@30",
            "gyro_saturated:low@1+0.25",
            "compass_disturbed:-20.5deg@5+10",
            "steer_frozen@2+3",
            "motor_failed:fr@4+1",
            "frame_late:2.5ms@12+1",
        ] {
            let fault = parse(spec).expect(spec);
            assert_eq!(fault.to_string(), spec);
        }
    }

    #[test]
    fn seconds_may_carry_their_unit() {
        let a = parse("frame_late:15ms@12s+1s").expect("with units");
        let b = parse("frame_late:15ms@12+1").expect("without");
        assert_eq!(a, b);
        assert_eq!(
            a.kind,
            FaultKind::FrameLate {
                delay: Duration::from_millis(15)
            }
        );
    }
}
