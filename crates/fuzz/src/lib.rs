//! # odocab-fuzz
//!
//! The bodies of the fuzz targets (`fuzz/fuzz_targets/`, run by cargo-fuzz, see
//! `docs/testing.md`), here so that `./test` replays every corpus file through the very
//! same code without a fuzz engine (`tests/corpus.rs`). Each body takes arbitrary bytes
//! and must neither panic nor fail an assertion: bad input gets an error of one line,
//! and what is accepted keeps the reader's promises (times strictly increasing, a
//! file written back reads back).

use odocab_calib::CalibrationFile;
use odocab_filter::Calibration;
use odocab_log::recording::{read_recording_bytes, ReadMode};
use odocab_log::run_csv::{read_run, Mapping, ReadOptions};
use odocab_model::{ActuatorCommand, Vehicle, WheelLaw};
use odocab_runtime::procedure::Description;
use odocab_runtime::Catalogue;
use odocab_sim::{SimSettings, Simulator};
use std::path::Path;
use std::sync::OnceLock;

/// A target's body.
pub type Body = fn(&[u8]);

/// Every target, by the name of its corpus folder and of its cargo-fuzz binary.
pub const TARGETS: [(&str, Body); 10] = [
    ("csv_mapping", csv_mapping),
    ("mcap", mcap),
    ("vehicle_toml", vehicle_toml),
    ("sim_toml", sim_toml),
    ("calibration_toml", calibration_toml),
    ("mapping_toml", mapping_toml),
    ("procedure_toml", procedure_toml),
    ("client_message", client_message),
    ("candump", can::candump),
    ("dbc_decode", can::dbc_decode),
];

mod can;
mod checks;
pub use can::{candump, dbc_decode, DBC_SEPARATOR};
use checks::{cycab, one_line, scratch, text};

/// The byte that parts a `csv_mapping` input: the mapping's TOML before it, the CSV
/// after; an input without it is a CSV in the native columns.
pub const MAPPING_SEPARATOR: u8 = 0;

/// A recorded run in CSV, native or through a mapping (TOML, then
/// [`MAPPING_SEPARATOR`], then the CSV), read as `odocab replay` and `calibrate
/// odometry` read one, for the Cycab's encoders.
pub fn csv_mapping(data: &[u8]) {
    let (mapping_text, csv) = match data.iter().position(|&b| b == MAPPING_SEPARATOR) {
        Some(i) => (Some(&data[..i]), &data[i + 1..]),
        None => (None, data),
    };
    let dir = scratch();
    let mapping = match mapping_text {
        None => None,
        Some(t) => {
            let Some(t) = text(t) else { return };
            if can::names_a_dbc_elsewhere(t) {
                return;
            }
            match Mapping::from_toml_str(t, dir.join("mapping.toml")) {
                Ok(m) => Some(m),
                Err(e) => return one_line(e),
            }
        }
    };
    let run_path = dir.join("run.csv");
    if let Some(m) = &mapping {
        // The files a mapping names are read too: only this folder's, never a device's.
        let named = [m.truth_file(&run_path), m.fix_file(&run_path)];
        if named.iter().flatten().any(|p| p.parent() != Some(dir)) {
            return;
        }
    }
    let written = std::fs::write(&run_path, csv);
    assert!(written.is_ok(), "cannot write {}", run_path.display());
    let options = ReadOptions::for_vehicle(cycab());
    match read_run(&run_path, mapping.as_ref(), &options) {
        Ok(run) => {
            let increasing = |t: &[f64]| t.windows(2).all(|w| w[0] < w[1]);
            let times: Vec<f64> = run.samples.iter().map(|s| s.time_s).collect();
            assert!(increasing(&times), "sample times not increasing");
            let truth: Vec<f64> = run.truth.iter().map(|s| s.time_s).collect();
            assert!(increasing(&truth), "truth times not increasing");
        }
        Err(e) => one_line(e),
    }
}

/// A recording (MCAP), read strictly and salvaged, as `odocab replay` reads one.
pub fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    for mode in [ReadMode::Strict, ReadMode::Salvage] {
        if let Err(e) = read_recording_bytes(data, path, mode) {
            one_line(e);
        }
    }
}

/// A vehicle file; one accepted gives its nominal calibration and its CSV options.
pub fn vehicle_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match Vehicle::from_toml(t) {
        Ok(v) => {
            let _ = Calibration::nominal(&v);
            let _ = ReadOptions::for_vehicle(&v);
        }
        Err(e) => one_line(e),
    }
}

/// The simulator's settings; settings accepted drive the Cycab braked for 20 periods.
pub fn sim_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let settings = match SimSettings::from_toml(t) {
        Ok(s) => s,
        Err(e) => return one_line(e),
    };
    let vehicle = cycab();
    match Simulator::new(vehicle, &settings, WheelLaw::Separate, 1) {
        Ok(mut sim) => {
            let brake = ActuatorCommand::braked(vehicle, 0.0);
            for _ in 0..20 {
                sim.step_actuators(&brake);
            }
        }
        Err(e) => one_line(e),
    }
}

/// A calibration file: applied to the Cycab's nominal calibration, and written back
/// to a text that reads back.
pub fn calibration_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let file = match CalibrationFile::from_toml(t) {
        Ok(f) => f,
        Err(e) => return one_line(e),
    };
    if let Err(e) = file.apply(&Calibration::nominal(cycab())) {
        one_line(e);
    }
    match file.to_toml() {
        Ok(written) => {
            let back = CalibrationFile::from_toml(&written);
            assert!(back.is_ok(), "written back, refused: {back:?}\n{written}");
        }
        Err(e) => one_line(e),
    }
}

/// A mapping file alone.
pub fn mapping_toml(data: &[u8]) {
    let Some(t) = text(data) else { return };
    if can::names_a_dbc_elsewhere(t) {
        return;
    }
    if let Err(e) = Mapping::from_toml_str(t, "mapping.toml") {
        one_line(e);
    }
}

/// A procedure file, added to the shipped catalogue (its properties verified).
pub fn procedure_toml(data: &[u8]) {
    static SHIPPED: OnceLock<Option<Catalogue>> = OnceLock::new();
    let Some(t) = text(data) else { return };
    let description = match Description::from_toml(t) {
        Ok(d) => d,
        Err(e) => return one_line(e),
    };
    let shipped = SHIPPED.get_or_init(|| Catalogue::shipped().ok());
    let Some(mut catalogue) = shipped.clone() else {
        panic!("the shipped catalogue does not build");
    };
    if let Err(e) = catalogue.add(&description) {
        one_line(e);
    }
}

/// A client's WebSocket text message, as a session takes it; one accepted serializes
/// back to the same message.
pub fn client_message(data: &[u8]) {
    let Some(t) = text(data) else { return };
    match odocab_server::parse_client_message(t) {
        Ok(message) => {
            let json = serde_json::to_string(&message).unwrap_or_default();
            let back = odocab_server::parse_client_message(&json);
            assert_eq!(back, Ok(message), "serialized back differently: {json}");
        }
        Err(e) => one_line(e),
    }
}
