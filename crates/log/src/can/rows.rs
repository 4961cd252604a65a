//! A candump log as the rows of a CSV file whose columns are a mapping's DBC signals:
//! the frames of one instant (one timestamp) make one row, each mapped signal's cell
//! its value as text (the raw integer when the signal is unscaled, so a 64-bit counter
//! stays exact; else the shortest text of the `f64`, read back to the same value).

use crate::can::candump::CandumpReader;
use crate::can::CanFrame;
use crate::error::Result;
use crate::run_csv::mapping::CanSignals;
use std::fmt::Write;
use std::path::Path;

/// The rows of a candump log.
pub(crate) struct CanRows {
    reader: CandumpReader,
    signals: CanSignals,
    /// Per DBC message: its mapped signals and their columns (after the time's).
    by_message: Vec<Vec<(usize, usize)>>,
    /// The instant being gathered: its time, its last line, its cells.
    pending: Option<(i128, u64)>,
    cells: Vec<Option<String>>,
    /// A frame read past the pending instant, for the next row.
    carry: Option<(CanFrame, u64)>,
}

impl CanRows {
    pub(crate) fn open(path: &Path, signals: &CanSignals) -> Result<CanRows> {
        let mut by_message = vec![Vec::new(); signals.dbc.messages().len()];
        for (col, &(m, s)) in signals.columns.iter().enumerate() {
            by_message[m].push((s, col));
        }
        Ok(CanRows {
            reader: CandumpReader::open(path)?,
            cells: vec![None; signals.columns.len()],
            signals: signals.clone(),
            by_message,
            pending: None,
            carry: None,
        })
    }

    /// The next row into `rec` (the time in ns, then one cell per signal): `Ok(None)`
    /// at the end, else the line of the row's last frame.
    pub(crate) fn next(&mut self, rec: &mut csv::ByteRecord) -> Result<Option<u64>> {
        loop {
            let next = match self.carry.take() {
                Some(c) => Some(c),
                None => self.reader.next_frame()?.map(|f| (f, self.reader.line())),
            };
            let Some((frame, line)) = next else {
                return Ok(self.emit(rec));
            };
            let Some(t) = frame.time_ns else {
                return Err(self.reader.line_err(
                    line,
                    "no timestamp: a run needs each frame's time (candump -l, or -t a)",
                ));
            };
            if frame.remote || frame.error {
                continue;
            }
            let Some(m) = self.signals.dbc.message_of(frame.id, frame.extended) else {
                continue;
            };
            if self.by_message[m].is_empty() {
                continue;
            }
            if let Some((pt, _)) = self.pending {
                if t > pt {
                    self.carry = Some((frame, line));
                    return Ok(self.emit(rec));
                }
            }
            let message = &self.signals.dbc.messages()[m];
            let wanted = &self.by_message[m];
            let cells = &mut self.cells;
            let mut any = false;
            message.decode(frame.data(), |si, signal, value| {
                if let Some(&(_, col)) = wanted.iter().find(|(s, _)| *s == si) {
                    let mut text = String::new();
                    let _ = if signal.is_integer() {
                        write!(text, "{}", value.raw)
                    } else {
                        write!(text, "{}", value.physical)
                    };
                    cells[col] = Some(text);
                    any = true;
                }
            });
            if any {
                self.pending = Some((t, line));
            }
        }
    }

    fn emit(&mut self, rec: &mut csv::ByteRecord) -> Option<u64> {
        let (t, line) = self.pending.take()?;
        rec.clear();
        rec.push_field(t.to_string().as_bytes());
        for c in &mut self.cells {
            rec.push_field(c.take().unwrap_or_default().as_bytes());
        }
        Some(line)
    }
}
