//! An open CSV file (its dialect, the lines skipped above its header), its header, and
//! its cells: the parsing every reader shares.

use crate::can::rows::CanRows;
use crate::error::{LogError, Result};
use crate::run_csv::convert::{not_a_number, quoted, Conv};
use crate::run_csv::mapping::{CanSignals, Column, CsvSettings};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// The native columns, for the unknown-column message.
pub(super) const NATIVE_COLUMNS: &str = "time_s, enc_{fl,fr,f,rl,rr}, speed_{fl,fr,f,rl,rr}_m_s, \
     steer_rad, steer_counts, gyro_v, gyro_dps, gyro_rad_s, compass_rad, truth_x_m, \
     truth_y_m, truth_theta_rad, fix_x_m, fix_y_m, fix_sigma_m";

/// Where the rows come from.
enum Rows {
    Csv(csv::Reader<BufReader<File>>),
    /// A candump log's instants, as rows of its mapping's signals.
    Can(Box<CanRows>),
}

/// An open CSV file with its line count before the header.
pub(super) struct Source {
    pub(super) path: PathBuf,
    rows: Rows,
    pub(super) skipped: u64,
    pub(super) len: u64,
    /// A file without a header: the mapping's columns and their key.
    columns: Option<(Vec<String>, String)>,
}

impl Source {
    pub(super) fn open(path: &Path, csv_settings: &CsvSettings) -> Result<Source> {
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        let mut buf = BufReader::with_capacity(1 << 16, file);
        let mut skipped = 0;
        let mut line = Vec::new();
        while skipped < csv_settings.skip_lines {
            line.clear();
            if buf.read_until(b'\n', &mut line).map_err(io)? == 0 {
                break;
            }
            skipped += 1;
        }
        // Comment and blank lines above the header too, so the header's line is known
        // (csv would skip them without saying how many).
        loop {
            let next = buf.fill_buf().map_err(io)?;
            let skip = match next.first() {
                None => false,
                Some(&b) => b == b'\n' || b == b'\r' || Some(b) == csv_settings.comment,
            };
            if !skip {
                break;
            }
            line.clear();
            buf.read_until(b'\n', &mut line).map_err(io)?;
            skipped += 1;
        }
        // Without a header, rows are checked against the mapping's columns instead.
        let headed = csv_settings.columns.is_none();
        let rdr = csv::ReaderBuilder::new()
            .delimiter(csv_settings.delimiter)
            .comment(csv_settings.comment)
            .has_headers(headed)
            .flexible(!headed)
            .from_reader(buf);
        Ok(Source {
            path: path.to_path_buf(),
            rows: Rows::Csv(rdr),
            skipped,
            len,
            columns: csv_settings.columns.clone(),
        })
    }

    /// A candump log read through a CAN mapping's signals (`csv_settings.columns`).
    pub(super) fn candump(
        path: &Path,
        signals: &CanSignals,
        csv_settings: &CsvSettings,
    ) -> Result<Source> {
        let len = std::fs::metadata(path)
            .map_err(|source| LogError::Io {
                path: path.to_path_buf(),
                source,
            })?
            .len();
        Ok(Source {
            path: path.to_path_buf(),
            rows: Rows::Can(Box::new(CanRows::open(path, signals)?)),
            skipped: 0,
            len,
            columns: csv_settings.columns.clone(),
        })
    }

    pub(super) fn line_err(&self, line: u64, message: impl Into<String>) -> LogError {
        LogError::Line {
            path: self.path.clone(),
            line,
            message: message.into(),
        }
    }

    pub(super) fn csv_err(&self, e: csv::Error) -> LogError {
        let line = e.position().map_or(0, |p| p.line()) + self.skipped;
        let text = e.to_string();
        match e.into_kind() {
            csv::ErrorKind::Io(source) => LogError::Io {
                path: self.path.clone(),
                source,
            },
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => self.line_err(line, format!("{len} fields, the header has {expected_len}")),
            csv::ErrorKind::Utf8 { .. } => self.line_err(line, "not valid UTF-8"),
            _ => self.line_err(line, text),
        }
    }

    /// The header, trimmed; an error for an empty file or repeated names. A file
    /// without a header has the mapping's columns.
    pub(super) fn header(&mut self) -> Result<Header> {
        if let Some((names, key)) = &self.columns {
            return Ok(Header {
                used: vec![false; names.len()],
                names: names.clone(),
                line: self.skipped + 1,
                columns_key: Some(key.clone()),
            });
        }
        let Rows::Csv(rdr) = &mut self.rows else {
            return Err(LogError::File {
                path: self.path.clone(),
                message: "a candump log is read through a mapping's DBC signals".into(),
            });
        };
        let (names, line): (Vec<String>, u64) = match rdr.byte_headers() {
            Ok(h) => (
                h.iter()
                    .map(|f| String::from_utf8_lossy(f.trim_ascii()).into_owned())
                    .collect(),
                self.skipped + 1,
            ),
            Err(e) => return Err(self.csv_err(e)),
        };
        if names.iter().all(|n| n.is_empty()) {
            return Err(LogError::File {
                path: self.path.clone(),
                message: "empty file: expected a header line naming the columns".into(),
            });
        }
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(self.line_err(line, format!("column {n:?} appears twice")));
            }
        }
        Ok(Header {
            used: vec![false; names.len()],
            names,
            line,
            columns_key: None,
        })
    }

    /// The next row into `rec`; `Ok(None)` at the end, else its line.
    pub(super) fn next(&mut self, rec: &mut csv::ByteRecord) -> Result<Option<u64>> {
        let read = match &mut self.rows {
            Rows::Csv(rdr) => rdr
                .read_byte_record(rec)
                .map(|more| more.then(|| rec.position().map_or(0, |p| p.line()) + self.skipped)),
            Rows::Can(rows) => return rows.next(rec),
        };
        match read {
            Ok(Some(line)) => {
                if let Some((names, key)) = &self.columns {
                    if rec.len() != names.len() {
                        return Err(self.line_err(
                            line,
                            format!("{} fields, {key} names {}", rec.len(), names.len()),
                        ));
                    }
                }
                Ok(Some(line))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(self.csv_err(e)),
        }
    }
}

pub(super) struct Header {
    pub(super) names: Vec<String>,
    pub(super) used: Vec<bool>,
    /// The header's line (a file without one: its first row's).
    pub(super) line: u64,
    /// `Some(key)`: no header line, the names are the mapping's `key`.
    pub(super) columns_key: Option<String>,
}

impl Header {
    pub(super) fn find(&mut self, name: &str) -> Option<usize> {
        let i = self.names.iter().position(|n| n == name)?;
        self.used[i] = true;
        Some(i)
    }

    /// A mapped column, or the mapping's error naming its key and the column.
    pub(super) fn mapped(&mut self, col: &Column, mapping: &Path, file: &Path) -> Result<Cell> {
        match self.find(&col.name) {
            Some(idx) => Ok(Cell {
                idx,
                name: col.name.clone(),
                conv: col.conv,
            }),
            None => Err(LogError::Mapping {
                path: mapping.to_path_buf(),
                key: col.key.clone(),
                message: match &self.columns_key {
                    Some(k) => format!("column {:?} is not in {k}", col.name),
                    None => format!(
                        "column {:?} is not in the header of {}",
                        col.name,
                        file.display()
                    ),
                },
            }),
        }
    }

    /// Columns used by nothing, not ignored: an error naming them.
    pub(super) fn check_leftovers(
        &mut self,
        src: &Source,
        ignore: &[String],
        ignore_other: bool,
        mapping: Option<&Path>,
        key: &str,
    ) -> Result<()> {
        for name in ignore {
            if self.find(name).is_none() {
                if let Some(m) = mapping {
                    return Err(LogError::Mapping {
                        path: m.to_path_buf(),
                        key: key.to_string(),
                        message: format!(
                            "column {name:?} is not in the header of {}",
                            src.path.display()
                        ),
                    });
                }
            }
        }
        if ignore_other {
            return Ok(());
        }
        let left: Vec<String> = self
            .names
            .iter()
            .zip(&self.used)
            .filter(|(_, u)| !**u)
            .map(|(n, _)| format!("{n:?}"))
            .collect();
        if left.is_empty() {
            return Ok(());
        }
        let s = if left.len() == 1 { "" } else { "s" };
        if let (Some(m), Some(columns)) = (mapping, &self.columns_key) {
            return Err(LogError::Mapping {
                path: m.to_path_buf(),
                key: columns.clone(),
                message: format!(
                    "column{s} {} mapped to no signal (list them in {key}, or set {key}_other = true)",
                    left.join(", ")
                ),
            });
        }
        let message = match mapping {
            Some(m) => format!(
                "unknown column{s} {}: not in the mapping {} (list them in {key}, or set {}_other = true)",
                left.join(", "),
                m.display(),
                key
            ),
            None => format!(
                "unknown column{s} {} (native columns: {NATIVE_COLUMNS}; a mapping can ignore others)",
                left.join(", ")
            ),
        };
        Err(src.line_err(self.line, message))
    }
}

/// A resolved column: its index in the row and its conversion to SI.
#[derive(Clone, Debug)]
pub(super) struct Cell {
    pub(super) idx: usize,
    pub(super) name: String,
    pub(super) conv: Conv,
}

impl Cell {
    pub(super) fn native(idx: usize, name: &str) -> Cell {
        Cell {
            idx,
            name: name.to_string(),
            conv: Conv::IDENTITY,
        }
    }

    /// An optional value: `NaN` for an empty cell or a `NaN` literal.
    #[inline]
    pub(super) fn value(&self, rec: &csv::ByteRecord) -> Result<f64, String> {
        let b = rec.get(self.idx).unwrap_or(b"").trim_ascii();
        if b.is_empty() {
            return Ok(f64::NAN);
        }
        match parse(b) {
            Some(v) if v.is_nan() => Ok(f64::NAN),
            Some(v) if v.is_finite() => Ok(self.conv.apply(v)),
            Some(_) => Err(format!(
                "column {}: {} is not a finite number",
                self.name,
                quoted(b)
            )),
            None => Err(format!("column {}: {}", self.name, not_a_number(b))),
        }
    }

    pub(super) fn is_empty(&self, rec: &csv::ByteRecord) -> bool {
        rec.get(self.idx).unwrap_or(b"").trim_ascii().is_empty()
    }
}

#[inline]
pub(super) fn parse(b: &[u8]) -> Option<f64> {
    std::str::from_utf8(b).ok()?.parse().ok()
}
