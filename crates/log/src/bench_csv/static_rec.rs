//! Static recordings, `time_s,voltage_v` (the gyro's raw output) or `time_s,rate_dps`
//! (already converted): the gyro at rest, for the Allan deviation, written buffered
//! and read row by row.

use super::lines::{find_columns, io_error, parse_f64, Lines};
use crate::error::Result;
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// One row of a static recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticSample {
    /// Time, s.
    pub time_s: f64,
    /// The gyro's output, in the file's [`StaticQuantity`].
    pub value: f64,
}

/// What a static recording's second column holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StaticQuantity {
    /// `voltage_v`: the gyro's raw output, V.
    VoltageV,
    /// `rate_dps`: the rate, °/s.
    RateDps,
}

impl StaticQuantity {
    /// The column's name in the file.
    pub fn column(self) -> &'static str {
        match self {
            StaticQuantity::VoltageV => "voltage_v",
            StaticQuantity::RateDps => "rate_dps",
        }
    }
}

/// A static recording written row by row, buffered.
pub struct StaticWriter<W: Write> {
    out: BufWriter<W>,
}

impl<W: Write> StaticWriter<W> {
    /// Writes the column line for `quantity`.
    pub fn new(out: W, quantity: StaticQuantity) -> io::Result<Self> {
        let mut out = BufWriter::new(out);
        writeln!(out, "time_s,{}", quantity.column())?;
        Ok(StaticWriter { out })
    }

    /// Writes one row (time to the microsecond, the value to 9 significant digits).
    pub fn write(&mut self, s: &StaticSample) -> io::Result<()> {
        writeln!(self.out, "{:.6},{:.9e}", s.time_s, s.value)
    }

    /// Flushes the buffer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes a whole static recording to `out`.
pub fn write_static<W: Write>(
    out: W,
    quantity: StaticQuantity,
    samples: &[StaticSample],
) -> io::Result<()> {
    let mut w = StaticWriter::new(out, quantity)?;
    for s in samples {
        w.write(s)?;
    }
    w.finish().map(drop)
}

/// Writes a whole static recording to the file `path` (created or truncated).
pub fn write_static_file(
    path: &Path,
    quantity: StaticQuantity,
    samples: &[StaticSample],
) -> Result<()> {
    let file = File::create(path).map_err(|e| io_error(path, e))?;
    write_static(file, quantity, samples).map_err(|e| io_error(path, e))
}

/// A static recording read row by row.
pub struct StaticReader<R: BufRead> {
    lines: Lines<R>,
    quantity: StaticQuantity,
}

impl StaticReader<BufReader<File>> {
    /// Opens the file `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| io_error(path, e))?;
        StaticReader::new(BufReader::with_capacity(1 << 16, file), path)
    }
}

impl<R: BufRead> StaticReader<R> {
    /// Reads the header of `input`, named `path` in messages.
    pub fn new(input: R, path: &Path) -> Result<Self> {
        let mut quantity = StaticQuantity::VoltageV;
        let (lines, _) = Lines::open(input, path.to_path_buf(), |names| {
            let has = |c: &str| names.contains(&c);
            if has("encoder_count") {
                return Err(
                    "an encoder_count column: a rate-table run, not a static recording (`odocab calibrate gyro` reads those)"
                        .into(),
                );
            }
            let value = if has("rate_dps") && !has("voltage_v") {
                quantity = StaticQuantity::RateDps;
                "rate_dps"
            } else if has("rate_dps") {
                return Err(
                    "both voltage_v and rate_dps: expected one of them beside time_s".into(),
                );
            } else if has("voltage_v") || !has("time_s") {
                "voltage_v"
            } else {
                return Err(format!(
                    "missing column `voltage_v` or `rate_dps`: expected time_s,voltage_v or time_s,rate_dps (found {})",
                    names.join(",")
                ));
            };
            find_columns(names, &["time_s", value])
        })?;
        Ok(StaticReader { lines, quantity })
    }

    /// What the second column holds.
    pub fn quantity(&self) -> StaticQuantity {
        self.quantity
    }

    /// The file's name, for messages.
    pub fn path(&self) -> &Path {
        &self.lines.path
    }

    /// The line number of the last row read (1-based).
    pub fn line(&self) -> u64 {
        self.lines.line
    }

    fn read_row(&mut self) -> Result<Option<StaticSample>> {
        if self.lines.next_row()?.is_none() {
            return Ok(None);
        }
        let column = self.quantity.column();
        let (time_s, value) = {
            let f = self.lines.fields()?;
            (parse_f64(f[0], "time_s"), parse_f64(f[1], column))
        };
        let time_s = time_s.map_err(|m| self.lines.error(m))?;
        let value = value.map_err(|m| self.lines.error(m))?;
        self.lines.check_time(time_s)?;
        Ok(Some(StaticSample { time_s, value }))
    }
}

impl<R: BufRead> Iterator for StaticReader<R> {
    type Item = Result<StaticSample>;

    fn next(&mut self) -> Option<Self::Item> {
        self.read_row().transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn path() -> PathBuf {
        PathBuf::from("bench.csv")
    }

    #[test]
    fn static_round_trip_both_quantities() {
        for q in [StaticQuantity::VoltageV, StaticQuantity::RateDps] {
            let samples = [
                StaticSample {
                    time_s: 0.0,
                    value: 2.5,
                },
                StaticSample {
                    time_s: 0.002,
                    value: -1.25e-3,
                },
            ];
            let mut out = Vec::new();
            write_static(&mut out, q, &samples).expect("written");
            let r = StaticReader::new(out.as_slice(), &path()).expect("header");
            assert_eq!(r.quantity(), q);
            let back: Vec<StaticSample> = r.map(|s| s.expect("row")).collect();
            assert_eq!(back, samples);
        }
    }

    #[test]
    fn bad_static_files() {
        let err = |t: &str| -> String {
            match StaticReader::new(t.as_bytes(), &path())
                .and_then(|r| r.collect::<Result<Vec<_>>>())
            {
                Ok(_) => panic!("accepted: {t}"),
                Err(e) => e.to_string(),
            }
        };
        assert!(
            err("time_s\n0\n").starts_with("bench.csv:1: missing column `voltage_v` or `rate_dps`")
        );
        assert!(err("time_s,encoder_count,voltage_v\n0,0,2.5\n").contains("a rate-table run"));
        assert!(err("time_s,rate_dps\n0,1\n1,nan\n")
            .starts_with("bench.csv:3: rate_dps: expected a finite number"));
        assert!(err("time_s,rate_dps\n1,1\n1,1\n")
            .starts_with("bench.csv:3: time_s goes backwards or repeats"));
    }
}
