//! What both bench files share: the `# key = value` header before the column line,
//! and the line reader that finds the wanted columns and hands out checked rows with
//! their line numbers (every message names the file and the line).

use crate::error::{LogError, Result};
use std::io::{self, BufRead, Write};
use std::path::{Path, PathBuf};

/// The counter width assumed when a rate-table file does not say (`# counter_bits`).
pub const DEFAULT_COUNTER_BITS: u32 = 32;

/// The `# key = value` lines before a bench file's column header.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BenchHeader {
    /// Angle between the gyro's axis and the table's rotation axis, °.
    pub angle_deg: Option<f64>,
    /// The turntable encoder's counts per revolution.
    pub counts_per_rev: Option<u64>,
    /// The width at which the encoder's counter wraps, bits.
    pub counter_bits: Option<u32>,
}

impl BenchHeader {
    /// Writes the header comments (the readers parse them back).
    pub(super) fn write_to<W: Write>(&self, out: &mut W) -> io::Result<()> {
        if let Some(a) = self.angle_deg {
            writeln!(out, "# angle_deg = {a}")?;
        }
        if let Some(c) = self.counts_per_rev {
            writeln!(out, "# counts_per_rev = {c}")?;
        }
        if let Some(b) = self.counter_bits {
            writeln!(out, "# counter_bits = {b}")?;
        }
        Ok(())
    }
}

pub(super) fn io_error(path: &Path, source: io::Error) -> LogError {
    LogError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The line-level reader both file kinds share: header comments, the column line, then
/// rows of numbers with their line numbers.
pub(super) struct Lines<R: BufRead> {
    input: R,
    /// The file, for messages.
    pub(super) path: PathBuf,
    /// The line last read (1-based).
    pub(super) line: u64,
    buf: String,
    /// Column index of each wanted field.
    index: Vec<usize>,
    width: usize,
    last_time: Option<f64>,
}

impl<R: BufRead> Lines<R> {
    /// Reads the header comments and the column line; `pick` chooses the wanted columns
    /// from the names found (or says what is missing).
    pub(super) fn open(
        mut input: R,
        path: PathBuf,
        pick: impl FnOnce(&[&str]) -> std::result::Result<Vec<usize>, String>,
    ) -> Result<(Self, BenchHeader)> {
        let mut header = BenchHeader::default();
        let mut buf = String::new();
        let mut line = 0u64;
        loop {
            buf.clear();
            let n = input.read_line(&mut buf).map_err(|e| io_error(&path, e))?;
            if n == 0 {
                return Err(LogError::File {
                    path,
                    message: "empty file: expected a column header line".into(),
                });
            }
            line += 1;
            let text = buf.trim();
            if text.is_empty() {
                continue;
            }
            if let Some(comment) = text.strip_prefix('#') {
                parse_header_comment(comment, &mut header)
                    .map_err(|message| line_error(&path, line, message))?;
                continue;
            }
            break;
        }
        let names: Vec<&str> = buf.trim().split(',').map(str::trim).collect();
        let width = names.len();
        let index = pick(&names).map_err(|message| line_error(&path, line, message))?;
        Ok((
            Lines {
                input,
                path,
                line,
                buf: String::new(),
                index,
                width,
                last_time: None,
            },
            header,
        ))
    }

    pub(super) fn error(&self, message: String) -> LogError {
        line_error(&self.path, self.line, message)
    }

    /// The next row's raw fields (trimmed), or None at the end of the file.
    pub(super) fn next_row(&mut self) -> Result<Option<()>> {
        loop {
            self.buf.clear();
            let n = self
                .input
                .read_line(&mut self.buf)
                .map_err(|e| io_error(&self.path, e))?;
            if n == 0 {
                return Ok(None);
            }
            self.line += 1;
            let text = self.buf.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            return Ok(Some(()));
        }
    }

    /// The wanted fields of the current row, as text, in the order asked for.
    pub(super) fn fields(&self) -> Result<Vec<&str>> {
        let fields: Vec<&str> = self.buf.trim().split(',').map(str::trim).collect();
        if fields.len() != self.width {
            return Err(self.error(format!(
                "expected {} fields, found {}",
                self.width,
                fields.len()
            )));
        }
        Ok(self.index.iter().map(|&i| fields[i]).collect())
    }

    /// Checks the row's time (column 0 of the wanted ones) against the previous row's.
    pub(super) fn check_time(&mut self, time: f64) -> Result<()> {
        if let Some(last) = self.last_time {
            if time <= last {
                return Err(self.error(format!(
                    "time_s goes backwards or repeats: {time} after {last} (it must increase)"
                )));
            }
        }
        self.last_time = Some(time);
        Ok(())
    }
}

fn parse_header_comment(
    comment: &str,
    header: &mut BenchHeader,
) -> std::result::Result<(), String> {
    let Some((key, value)) = comment.split_once('=') else {
        return Ok(());
    };
    let (key, value) = (key.trim(), value.trim());
    match key {
        "angle_deg" => {
            let a: f64 = value
                .parse()
                .map_err(|_| format!("angle_deg: expected a number of degrees, found `{value}`"))?;
            if !a.is_finite() {
                return Err(format!(
                    "angle_deg: expected a finite angle, found `{value}`"
                ));
            }
            header.angle_deg = Some(a);
        }
        "counts_per_rev" => {
            let c: u64 = value.parse().ok().filter(|&c| c > 0).ok_or_else(|| {
                format!("counts_per_rev: expected a positive integer, found `{value}`")
            })?;
            header.counts_per_rev = Some(c);
        }
        "counter_bits" => {
            let b: u32 = value
                .parse()
                .ok()
                .filter(|b| (2..=63).contains(b))
                .ok_or_else(|| {
                    format!("counter_bits: expected an integer from 2 to 63, found `{value}`")
                })?;
            header.counter_bits = Some(b);
        }
        // Other comments are the writer's notes.
        _ => {}
    }
    Ok(())
}

pub(super) fn line_error(path: &Path, line: u64, message: String) -> LogError {
    LogError::Line {
        path: path.to_path_buf(),
        line,
        message,
    }
}

pub(super) fn find_columns(
    names: &[&str],
    wanted: &[&str],
) -> std::result::Result<Vec<usize>, String> {
    wanted
        .iter()
        .map(|w| {
            names.iter().position(|n| n == w).ok_or_else(|| {
                format!(
                    "missing column `{w}`: expected the columns {} (found {})",
                    wanted.join(","),
                    names.join(",")
                )
            })
        })
        .collect()
}

pub(super) fn parse_f64(field: &str, column: &str) -> std::result::Result<f64, String> {
    match field.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!(
            "{column}: expected a finite number, found `{field}`"
        )),
    }
}
