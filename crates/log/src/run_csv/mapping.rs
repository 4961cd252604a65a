//! The TOML mapping of a foreign run file: which column is each signal, in which unit.
//! Parsed into raw structs (`deny_unknown_fields` everywhere), then checked once into a
//! [`Mapping`] the reader cannot misread. Keys and an example: `docs/formats.md`.
//!
//! This file only picks the reader: `csv_run` (a CSV run file) or `can` (a candump
//! log). The other files lean one way, each on those after it: both readers on
//! `checked` (the [`Mapping`] they make), on `signals` (the odometry keys they share)
//! and on `truth` (`[truth]` and `[fix]`); all of them on `columns` (a column, a time
//! column, a CSV dialect and their keys' checks) and `errors`.

mod can;
mod checked;
mod columns;
mod csv_run;
mod errors;
mod signals;
mod truth;

pub(crate) use checked::CanSignals;
pub use checked::Mapping;
pub(crate) use columns::{Column, CsvSettings, TimeColumn};
pub(crate) use signals::{GyroRead, WheelMap};
pub(crate) use truth::{TruthMap, TruthPosition};

use crate::error::{LogError, Result};
use std::path::Path;

impl Mapping {
    /// Reads and checks a mapping file; relative paths in it (the truth file) are taken
    /// from the mapping file's folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Mapping> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Mapping::from_toml_str(&text, path)
    }

    /// Parses and checks a mapping given as text; `path` names it in messages and its
    /// folder resolves the truth file.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Mapping> {
        let path = path.as_ref();
        if can::is_can_mapping(text) {
            return can::from_toml_str(text, path);
        }
        csv_run::from_toml_str(text, path)
    }
}
