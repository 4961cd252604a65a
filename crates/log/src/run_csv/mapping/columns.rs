//! The pieces every mapping key check builds on: a column and its conversion to SI, a
//! time column, a file's CSV dialect, and the units and numbers their keys take.

use super::errors::err;
use crate::error::Result;
use crate::run_csv::convert::Conv;
use serde::Deserialize;
use std::path::Path;

/// CSV dialect of one file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CsvSettings {
    pub delimiter: u8,
    pub comment: Option<u8>,
    pub skip_lines: u64,
    /// `Some`: the file has no header line; these are its columns, in order, and the
    /// mapping key that names them (for messages).
    pub columns: Option<(Vec<String>, String)>,
}

impl Default for CsvSettings {
    fn default() -> Self {
        CsvSettings {
            delimiter: b',',
            comment: None,
            skip_lines: 0,
            columns: None,
        }
    }
}

/// A time column: its conversion to seconds, and how many nanoseconds one file unit
/// is when that is an integer (s, ms, us, ns), so integer cells are read exactly.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TimeColumn {
    pub column: Column,
    pub ns_per_unit: Option<i128>,
}

/// A source column, its dotted key (for messages) and its conversion to SI.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Column {
    pub key: String,
    pub name: String,
    pub conv: Conv,
}

pub(super) fn column(key: &str, name: String, conv: Conv) -> Column {
    Column {
        key: key.to_string(),
        name,
        conv,
    }
}

/// `time.epoch`: whether times count from the run file's first row.
#[derive(Clone, Copy, Deserialize, PartialEq)]
pub(super) enum Epoch {
    #[serde(rename = "first")]
    First,
    #[serde(rename = "none")]
    None,
}

#[derive(Clone, Copy, Deserialize)]
pub(super) enum TimeUnit {
    #[serde(rename = "s")]
    S,
    #[serde(rename = "ms")]
    Ms,
    #[serde(rename = "us")]
    Us,
    #[serde(rename = "ns")]
    Ns,
}

#[derive(Clone, Copy, Deserialize)]
pub(super) enum AngleUnit {
    #[serde(rename = "rad")]
    Rad,
    #[serde(rename = "deg")]
    Deg,
}

pub(super) fn time_column(
    path: &Path,
    key: &str,
    column_key: &str,
    name: String,
    unit: Option<TimeUnit>,
    factor: Option<f64>,
) -> Result<TimeColumn> {
    let (conv, ns_per_unit) = match (unit, factor) {
        (Some(_), Some(_)) => return Err(err(path, key, "give a unit or a factor, not both")),
        (None, Some(f)) => (Conv::mul(positive(path, key, f)?), None),
        (Some(TimeUnit::Ms), None) => (Conv::div(1e3), Some(1_000_000)),
        (Some(TimeUnit::Us), None) => (Conv::div(1e6), Some(1_000)),
        (Some(TimeUnit::Ns), None) => (Conv::div(1e9), Some(1)),
        (Some(TimeUnit::S) | None, None) => (Conv::IDENTITY, Some(1_000_000_000)),
    };
    Ok(TimeColumn {
        column: column(column_key, name, conv),
        ns_per_unit,
    })
}

pub(super) fn angle_conv(unit: Option<AngleUnit>) -> Conv {
    match unit {
        Some(AngleUnit::Deg) => Conv::mul(std::f64::consts::PI / 180.0),
        Some(AngleUnit::Rad) | None => Conv::IDENTITY,
    }
}

pub(super) fn positive(path: &Path, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(err(
            path,
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

fn one_byte(path: &Path, key: &str, s: &str) -> Result<u8> {
    match s.as_bytes() {
        [b] if b.is_ascii() && !b.is_ascii_alphanumeric() && !b"\"\r\n".contains(b) => Ok(*b),
        _ => Err(err(
            path,
            key,
            format!("must be one ASCII punctuation or space character (\",\", \";\", \"\\t\"), got {s:?}"),
        )),
    }
}

/// The columns of a file without a header (`header = false` and `columns`), checked.
pub(super) fn no_header_columns(
    path: &Path,
    prefix: &str,
    header: Option<bool>,
    columns: Option<Vec<String>>,
) -> Result<Option<(Vec<String>, String)>> {
    let key = format!("{prefix}columns");
    match (header, columns) {
        (Some(false), None) => Err(err(
            path,
            &format!("{prefix}header"),
            format!("a file without a header needs {key}, its column names in order"),
        )),
        (Some(false), Some(cols)) => {
            if cols.is_empty() {
                return Err(err(path, &key, "names no column"));
            }
            for (i, c) in cols.iter().enumerate() {
                if c.trim().is_empty() {
                    return Err(err(path, &key, format!("column {} has no name", i + 1)));
                }
                if cols[..i].contains(c) {
                    return Err(err(path, &key, format!("column {c:?} appears twice")));
                }
            }
            Ok(Some((cols, key)))
        }
        (_, Some(_)) => Err(err(
            path,
            &key,
            format!("names the columns of a file without a header: set {prefix}header = false"),
        )),
        (_, None) => Ok(None),
    }
}

pub(super) fn csv_settings(
    path: &Path,
    prefix: &str,
    delimiter: Option<&str>,
    comment: Option<&str>,
    skip_lines: Option<u64>,
    columns: Option<(Vec<String>, String)>,
    base: &CsvSettings,
) -> Result<CsvSettings> {
    Ok(CsvSettings {
        delimiter: match delimiter {
            Some(d) => one_byte(path, &format!("{prefix}delimiter"), d)?,
            None => base.delimiter,
        },
        comment: match comment {
            Some(c) => Some(one_byte(path, &format!("{prefix}comment"), c)?),
            None => base.comment,
        },
        skip_lines: skip_lines.unwrap_or(base.skip_lines),
        columns,
    })
}
