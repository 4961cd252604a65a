//! Rate-table runs, `time_s,encoder_count,voltage_v`: the turntable's raw encoder
//! counter (it may wrap at `# counter_bits`) beside the gyro's output, written buffered
//! and read row by row or whole, the counter unwrapped.

use super::lines::{find_columns, io_error, parse_f64, BenchHeader, Lines, DEFAULT_COUNTER_BITS};
use crate::error::{LogError, Result};
use odocab_model::encoder::EncoderCounter;
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// One row of a rate-table run, as in the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateTableSample {
    /// Time, s.
    pub time_s: f64,
    /// The turntable encoder's raw counter (it may wrap).
    pub encoder_count: u64,
    /// The gyro's output, V.
    pub voltage_v: f64,
}

/// A rate-table run written row by row, buffered.
pub struct RateTableWriter<W: Write> {
    out: BufWriter<W>,
}

impl<W: Write> RateTableWriter<W> {
    /// Writes the header comments and the column line.
    pub fn new(out: W, header: &BenchHeader) -> io::Result<Self> {
        let mut out = BufWriter::new(out);
        header.write_to(&mut out)?;
        writeln!(out, "time_s,encoder_count,voltage_v")?;
        Ok(RateTableWriter { out })
    }

    /// Writes one row (time to the microsecond, voltage to the microvolt).
    pub fn write(&mut self, s: &RateTableSample) -> io::Result<()> {
        writeln!(
            self.out,
            "{:.6},{},{:.6}",
            s.time_s, s.encoder_count, s.voltage_v
        )
    }

    /// Flushes the buffer: a full disk or a closed pipe is reported here at the latest.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes a whole rate-table run to `out`.
pub fn write_rate_table<W: Write>(
    out: W,
    header: &BenchHeader,
    samples: &[RateTableSample],
) -> io::Result<()> {
    let mut w = RateTableWriter::new(out, header)?;
    for s in samples {
        w.write(s)?;
    }
    w.finish().map(drop)
}

/// Writes a whole rate-table run to the file `path` (created or truncated).
pub fn write_rate_table_file(
    path: &Path,
    header: &BenchHeader,
    samples: &[RateTableSample],
) -> Result<()> {
    let file = File::create(path).map_err(|e| io_error(path, e))?;
    write_rate_table(file, header, samples).map_err(|e| io_error(path, e))
}

/// A rate-table run read row by row: an iterator of rows, each checked (numbers, time
/// increasing, the counter within its width).
pub struct RateTableReader<R: BufRead> {
    lines: Lines<R>,
    header: BenchHeader,
    bits: u32,
}

impl RateTableReader<BufReader<File>> {
    /// Opens the file `path` and reads its header.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| io_error(path, e))?;
        RateTableReader::new(BufReader::new(file), path)
    }
}

impl<R: BufRead> RateTableReader<R> {
    /// Reads the header of `input`, named `path` in messages.
    pub fn new(input: R, path: &Path) -> Result<Self> {
        let (lines, header) = Lines::open(input, path.to_path_buf(), |names| {
            find_columns(names, &["time_s", "encoder_count", "voltage_v"])
        })?;
        let bits = header.counter_bits.unwrap_or(DEFAULT_COUNTER_BITS);
        Ok(RateTableReader {
            lines,
            header,
            bits,
        })
    }

    /// The header comments.
    pub fn header(&self) -> &BenchHeader {
        &self.header
    }

    /// The file's name, for messages.
    pub fn path(&self) -> &Path {
        &self.lines.path
    }

    /// The line number of the last row read (1-based).
    pub fn line(&self) -> u64 {
        self.lines.line
    }

    fn read_row(&mut self) -> Result<Option<RateTableSample>> {
        if self.lines.next_row()?.is_none() {
            return Ok(None);
        }
        let row = {
            let f = self.lines.fields()?;
            let time_s = parse_f64(f[0], "time_s");
            let count = f[1].parse::<u64>().map_err(|_| {
                format!(
                    "encoder_count: expected a non-negative integer, found `{}`",
                    f[1]
                )
            });
            let voltage_v = parse_f64(f[2], "voltage_v");
            (time_s, count, voltage_v)
        };
        let time_s = row.0.map_err(|m| self.lines.error(m))?;
        let encoder_count = row.1.map_err(|m| self.lines.error(m))?;
        let voltage_v = row.2.map_err(|m| self.lines.error(m))?;
        if encoder_count >> self.bits != 0 {
            return Err(self.lines.error(format!(
                "encoder_count {encoder_count} does not fit the {}-bit counter (set `# counter_bits = N` before the header)",
                self.bits
            )));
        }
        self.lines.check_time(time_s)?;
        Ok(Some(RateTableSample {
            time_s,
            encoder_count,
            voltage_v,
        }))
    }
}

impl<R: BufRead> Iterator for RateTableReader<R> {
    type Item = Result<RateTableSample>;

    fn next(&mut self) -> Option<Self::Item> {
        self.read_row().transpose()
    }
}

/// A whole rate-table run in memory, the counter unwrapped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RateTableRun {
    /// The header comments.
    pub header: BenchHeader,
    /// Times, s, increasing.
    pub time_s: Vec<f64>,
    /// The encoder's count since the first row, unwrapped (continuous across wraps).
    pub counts: Vec<i64>,
    /// The gyro's output, V.
    pub voltage_v: Vec<f64>,
    /// The file's line of each row, for messages.
    pub lines: Vec<u64>,
}

/// Reads a whole rate-table file, unwrapping the counter at its width.
pub fn read_rate_table(path: &Path) -> Result<RateTableRun> {
    let reader = RateTableReader::open(path)?;
    collect_rate_table(reader)
}

/// Reads a whole rate-table run from `input` (named `path` in messages).
pub fn read_rate_table_from<R: BufRead>(input: R, path: &Path) -> Result<RateTableRun> {
    collect_rate_table(RateTableReader::new(input, path)?)
}

fn collect_rate_table<R: BufRead>(mut reader: RateTableReader<R>) -> Result<RateTableRun> {
    let mut counter = EncoderCounter::new(reader.bits).map_err(|e| LogError::File {
        path: reader.path().to_path_buf(),
        message: e.to_string(),
    })?;
    let mut run = RateTableRun {
        header: reader.header,
        ..RateTableRun::default()
    };
    while let Some(s) = reader.read_row()? {
        // In range: checked by read_row against the same width.
        counter
            .update(s.encoder_count)
            .map_err(|e| reader.lines.error(e.to_string()))?;
        run.time_s.push(s.time_s);
        run.counts.push(counter.total());
        run.voltage_v.push(s.voltage_v);
        run.lines.push(reader.line());
    }
    if run.time_s.is_empty() {
        return Err(LogError::File {
            path: reader.path().to_path_buf(),
            message: "no rows after the column header".into(),
        });
    }
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn path() -> PathBuf {
        PathBuf::from("bench.csv")
    }

    #[test]
    fn rate_table_round_trip_with_header_and_wrap() {
        let header = BenchHeader {
            angle_deg: Some(30.0),
            counts_per_rev: Some(4096),
            counter_bits: Some(16),
        };
        let samples: Vec<RateTableSample> = (0..100)
            .map(|i| RateTableSample {
                time_s: f64::from(i) * 0.002,
                encoder_count: (65_000 + 37 * i as u64) % 65_536,
                voltage_v: 2.5 + 0.001 * f64::from(i),
            })
            .collect();
        let mut out = Vec::new();
        write_rate_table(&mut out, &header, &samples).expect("written");
        let run = read_rate_table_from(out.as_slice(), &path()).expect("read");
        assert_eq!(run.header, header);
        assert_eq!(run.counts.len(), 100);
        assert_eq!(run.counts[99], 37 * 99);
        assert!((run.voltage_v[10] - 2.51).abs() < 1e-9);
        assert_eq!(run.lines[0], 5);
    }

    fn error_of(text: &str) -> String {
        match read_rate_table_from(text.as_bytes(), &path()) {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn bad_rate_tables_name_file_and_line() {
        assert_eq!(
            error_of("time_s,voltage_v\n0,1\n"),
            "bench.csv:1: missing column `encoder_count`: expected the columns time_s,encoder_count,voltage_v (found time_s,voltage_v)"
        );
        assert!(
            error_of("time_s,encoder_count,voltage_v\n0,0,2.5\n0.1,x,2.5\n")
                .starts_with("bench.csv:3: encoder_count:")
        );
        assert!(
            error_of("time_s,encoder_count,voltage_v\n0,0,2.5\n0.1,1,volts\n")
                .starts_with("bench.csv:3: voltage_v: expected a finite number")
        );
        assert!(
            error_of("time_s,encoder_count,voltage_v\n0.2,0,2.5\n\n0.1,1,2.5\n")
                .starts_with("bench.csv:4: time_s goes backwards")
        );
        assert!(error_of("time_s,encoder_count,voltage_v\n0,0\n")
            .starts_with("bench.csv:2: expected 3 fields"));
        assert!(
            error_of("# counter_bits = 16\ntime_s,encoder_count,voltage_v\n0,70000,2.5\n")
                .starts_with("bench.csv:3: encoder_count 70000 does not fit the 16-bit counter")
        );
        assert!(
            error_of("# counter_bits = 99\ntime_s,encoder_count,voltage_v\n")
                .starts_with("bench.csv:1: counter_bits")
        );
        assert_eq!(
            error_of(""),
            "bench.csv: empty file: expected a column header line"
        );
        assert_eq!(
            error_of("time_s,encoder_count,voltage_v\n"),
            "bench.csv: no rows after the column header"
        );
    }
}
