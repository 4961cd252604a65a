//! The gyro bench's files: rate-table runs and static recordings, read streaming (one
//! row at a time, every bad row refused with its file and line) and written buffered.
//!
//! - A rate-table run: `time_s,encoder_count,voltage_v`, the turntable's raw encoder
//!   counter (it may wrap: `# counter_bits = 16`) and the gyro's output, at any rate.
//! - A static recording: `time_s,voltage_v` (the gyro's raw output) or `time_s,rate_dps`
//!   (already converted), the gyro at rest for the Allan deviation.
//!
//! Before the column header, comment lines `# key = value` describe the run:
//! `angle_deg` (the mounting angle between the gyro's axis and the table's, °),
//! `counts_per_rev` (the encoder's counts per turn of the table) and `counter_bits` (the
//! width at which the counter wraps, 2 to 63; 32 when absent). Other comment lines, and
//! comments anywhere else, are skipped; blank lines too. Columns may come in any order;
//! other columns are ignored. Time must increase strictly from row to row.
//!
//! Format, with examples: `docs/formats.md` ("Gyro bench files").
//!
//! Its files: `lines.rs`, the header comments and the line reader both formats share;
//! `rate_table.rs`, rate-table runs written and read; `static_rec.rs`, static
//! recordings written and read.

mod lines;
mod rate_table;
mod static_rec;

pub use lines::{BenchHeader, DEFAULT_COUNTER_BITS};
pub use rate_table::{
    read_rate_table, read_rate_table_from, write_rate_table, write_rate_table_file,
    RateTableReader, RateTableRun, RateTableSample, RateTableWriter,
};
pub use static_rec::{
    write_static, write_static_file, StaticQuantity, StaticReader, StaticSample, StaticWriter,
};

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{self, Write};

    struct Full;
    impl Write for Full {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err(io::Error::new(io::ErrorKind::BrokenPipe, "closed"))
        }
        fn flush(&mut self) -> io::Result<()> {
            Err(io::Error::new(io::ErrorKind::BrokenPipe, "closed"))
        }
    }

    #[test]
    fn a_closed_pipe_is_an_error_not_a_panic() {
        let s = [StaticSample {
            time_s: 0.0,
            value: 1.0,
        }];
        assert_eq!(
            write_static(Full, StaticQuantity::RateDps, &s).map_err(|e| e.kind()),
            Err(io::ErrorKind::BrokenPipe)
        );
        let r = [RateTableSample {
            time_s: 0.0,
            encoder_count: 1,
            voltage_v: 1.0,
        }];
        assert!(write_rate_table(Full, &BenchHeader::default(), &r).is_err());
    }
}
