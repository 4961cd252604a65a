//! Every job's result is one typed value that renders both ways: the table a person
//! reads and the JSON document a program reads, so the two cannot disagree. The binary
//! writes it ([`write`]) on stdout, its one writer.

use serde::Serialize;
use std::error::Error;
use std::io::{self, Write};

/// A job's result.
pub trait Report: Serialize {
    /// The human-readable form.
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()>;
}

/// Writes `report` to `out`: one JSON document with `json`, else the table.
pub fn write(report: &dyn ErasedReport, json: bool, out: &mut dyn Write) -> io::Result<()> {
    if json {
        report.write_json(out)?;
        writeln!(out)
    } else {
        report.table(out)
    }
}

/// A [`Report`] behind a reference, whatever its type (what the binary's writer takes).
pub trait ErasedReport {
    /// The JSON document, pretty-printed.
    fn write_json(&self, out: &mut dyn Write) -> io::Result<()>;
    /// The table.
    fn table(&self, out: &mut dyn Write) -> io::Result<()>;
}

impl<R: Report> ErasedReport for R {
    fn write_json(&self, out: &mut dyn Write) -> io::Result<()> {
        serde_json::to_writer_pretty(out, self).map_err(io::Error::from)
    }
    fn table(&self, out: &mut dyn Write) -> io::Result<()> {
        self.write_table(out)
    }
}

/// Serializes (name, value) pairs as a map in their order (a table's row order).
pub fn ordered_map<K: Serialize, V: Serialize, S: serde::Serializer>(
    pairs: &[(K, V)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_map(pairs.iter().map(|(k, v)| (k, v)))
}

/// The error and its causes on one line, `a: b: c`, each printed once (every library
/// message says only its own part; a multi-line message is joined): how the binary and
/// the Python module report a job's error.
pub fn chain(error: &(dyn Error + 'static)) -> String {
    let mut parts = Vec::new();
    let mut cause = Some(error);
    while let Some(e) = cause {
        let text = e.to_string();
        let line = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        if !line.is_empty() {
            parts.push(line);
        }
        cause = e.source();
    }
    parts.join(": ")
}
