//! The CAN targets' bodies: the candump reader (and a log read as a run through the
//! simulated vehicle's CAN mapping), and the DBC parser with its signals' decoding.

use crate::checks::{cycab, one_line, scratch, text};
use odocab_log::can::candump::{format_frame, parse_line, CandumpReader};
use odocab_log::can::dbc::{Dbc, Mux};
use odocab_log::run_csv::{read_run, Mapping, ReadOptions};
use std::sync::OnceLock;

/// The byte that parts a `dbc_decode` input: the DBC's text before it, frame data after
/// (each message decodes the data's first bytes, then the rest from each offset).
pub const DBC_SEPARATOR: u8 = 0;

/// The simulated vehicle's DBC and a mapping of its every sensor signal.
const SIM_DBC: &str = include_str!("../../../config/can/sim.dbc");
const SIM_MAPPING: &str = r#"dbc = "sim.dbc"
[encoders]
counts_per_rev = 4096
counter = "wrapping"
bits = 32
[wheels.fl]
counts = "CountFL"
[wheels.rr]
counts = "CountRR"
[steer]
angle = "SteerAngle"
[gyro]
signal = "GyroVoltage"
unit = "V"
[compass]
signal = "Heading"
"#;

/// Whether a mapping's text names a DBC file by a path (not a bare name in the
/// mapping's folder): the file is read as the mapping is parsed, and a fuzzed path may
/// be a device (`/dev/zero`) that never ends.
pub(crate) fn names_a_dbc_elsewhere(mapping: &str) -> bool {
    // Parsing the TOML here was a quarter of each `mapping_toml` execution. A `dbc` key
    // is spelt `dbc` or with an escape (`"\u0064bc"`): a text with neither has none.
    if !mapping.contains("dbc") && !mapping.contains('\\') {
        return false;
    }
    let Ok(table) = toml::from_str::<toml::Table>(mapping) else {
        return false;
    };
    table.get("dbc").is_some_and(|d| {
        d.as_str()
            .is_none_or(|name| name.contains(['/', '\\']) || name.starts_with('.'))
    })
}

fn sim_mapping() -> &'static Mapping {
    static MAPPING: OnceLock<Mapping> = OnceLock::new();
    MAPPING.get_or_init(|| {
        let dir = scratch();
        let written = std::fs::write(dir.join("sim.dbc"), SIM_DBC);
        assert!(written.is_ok(), "cannot write {}", dir.display());
        let parsed = Mapping::from_toml_str(SIM_MAPPING, dir.join("sim.can.toml"));
        parsed.unwrap_or_else(|e| panic!("the shipped DBC's mapping: {e}"))
    })
}

/// A candump log: every line parsed (a frame written back reads back the same), times
/// never going back; then the log read as a run of the simulated vehicle (sample times
/// strictly increasing).
pub fn candump(data: &[u8]) {
    let path = scratch().join("fuzz.log");
    let written = std::fs::write(&path, data);
    assert!(written.is_ok(), "cannot write {}", path.display());
    match CandumpReader::open(&path) {
        Ok(mut r) => {
            let mut last = None;
            loop {
                match r.next_frame() {
                    Ok(Some(f)) => {
                        let back = parse_line(&format_frame(&f, "can0"));
                        assert_eq!(back, Ok(Some(f)), "a frame written back reads back");
                        if let (Some(a), Some(b)) = (last, f.time_ns) {
                            assert!(b >= a, "time went back");
                        }
                        last = f.time_ns.or(last);
                    }
                    Ok(None) => break,
                    Err(e) => {
                        one_line(e);
                        break;
                    }
                }
            }
        }
        Err(e) => one_line(e),
    }
    let options = ReadOptions::for_vehicle(cycab());
    match read_run(&path, Some(sim_mapping()), &options) {
        Ok(run) => {
            let times: Vec<f64> = run.samples.iter().map(|s| s.time_s).collect();
            assert!(
                times.windows(2).all(|w| w[0] < w[1]),
                "sample times not increasing"
            );
        }
        Err(e) => one_line(e),
    }
}

/// A DBC file (its text, [`DBC_SEPARATOR`], frame data): parsed and checked; each
/// message decodes the data; each decoded integer signal encodes back to its raw bits.
pub fn dbc_decode(data: &[u8]) {
    let (dbc_text, bytes) = match data.iter().position(|&b| b == DBC_SEPARATOR) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[][..]),
    };
    let Some(t) = text(dbc_text) else { return };
    let dbc = match Dbc::from_str(t, "fuzz.dbc") {
        Ok(d) => d,
        Err(e) => return one_line(e),
    };
    for m in dbc.messages() {
        for start in 0..bytes.len().clamp(1, 8) {
            let window = &bytes[start.min(bytes.len())..];
            let window = &window[..window.len().min(64)];
            m.decode(window, |_, s, v| {
                assert!(
                    v.physical.is_finite() || !s.factor.is_finite(),
                    "{}: {v:?}",
                    s.name
                );
                if s.is_integer() && s.mux != Mux::Multiplexor {
                    // Its raw bits back: encoding the value into zeroed bytes.
                    if let Ok(raw) = s.raw_of(v.physical) {
                        let mut buf = vec![0u8; window.len()];
                        if s.layout.insert(&mut buf, raw) {
                            let again = s.decode(&buf).map(|x| x.raw);
                            // Encoding goes through the f64 value: exact below 2⁵³.
                            if v.physical as i128 == v.raw {
                                assert_eq!(again, Some(v.raw), "{} re-encoded", s.name);
                            }
                        }
                    }
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::names_a_dbc_elsewhere;

    #[test]
    fn a_dbc_named_elsewhere_is_seen_however_spelt() {
        assert!(names_a_dbc_elsewhere("dbc = \"/dev/zero\""));
        assert!(names_a_dbc_elsewhere("'dbc' = \"../x.dbc\""));
        assert!(names_a_dbc_elsewhere("\"\\u0064bc\" = \"/dev/zero\""));
        assert!(names_a_dbc_elsewhere("dbc = 1"));
        assert!(!names_a_dbc_elsewhere("dbc = \"sim.dbc\""));
        assert!(!names_a_dbc_elsewhere("[columns]\ntime = \"t\""));
        assert!(!names_a_dbc_elsewhere("\"\\u0064bd\" = \"/dev/zero\""));
    }
}
