//! A DBC file (parsed by the `can-dbc` crate) checked once into the messages and
//! signals odocab decodes and encodes: every signal's bits inside its message, one
//! multiplexor per message at most.

use crate::can::bits::{sign_extend, Layout};
use crate::can::CanFrame;
use crate::error::{LogError, Result};
use can_dbc::{ByteOrder, MessageId, MultiplexIndicator, SignalExtendedValueType, ValueType};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A checked DBC file.
#[derive(Clone, Debug, PartialEq)]
pub struct Dbc {
    path: PathBuf,
    messages: Vec<Message>,
    by_id: HashMap<(u32, bool), usize>,
}

/// One message: its id, its length, its signals.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// The DBC's name.
    pub name: String,
    /// The identifier (29 bits when `extended`, else 11).
    pub id: u32,
    /// A 29-bit identifier.
    pub extended: bool,
    /// Length, bytes.
    pub len: usize,
    /// The signals, in the DBC's order.
    pub signals: Vec<Signal>,
    /// The index of its multiplexor signal, if it has one.
    multiplexor: Option<usize>,
}

/// One signal: its bits and its scaling, `physical = raw · factor + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// The DBC's name.
    pub name: String,
    /// Its bits.
    pub layout: Layout,
    /// Two's complement.
    pub signed: bool,
    /// Scale of the raw value.
    pub factor: f64,
    /// Added after the scale.
    pub offset: f64,
    /// The DBC's unit, as written.
    pub unit: String,
    /// Its part in the message's multiplexing.
    pub mux: Mux,
}

/// A signal's part in its message's multiplexing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mux {
    /// Always present.
    Plain,
    /// The multiplexor (`M`): its raw value says which multiplexed signals are present.
    Multiplexor,
    /// Present when the multiplexor's raw value is this (`mN`).
    When(u64),
    /// Not decoded: a float signal, or extended multiplexing (`mNM`).
    Unsupported(&'static str),
}

/// A decoded signal value: the raw integer, and the physical value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    /// The raw bits, sign-extended for a signed signal.
    pub raw: i128,
    /// `raw · factor + offset`.
    pub physical: f64,
}

impl Signal {
    /// Whether `physical` is the raw integer itself (factor 1, offset 0): the value is
    /// then kept as an integer, exact beyond 2⁵³.
    pub fn is_integer(&self) -> bool {
        self.factor == 1.0 && self.offset == 0.0
    }

    /// The signal's value in `data`, or `None` when it does not fit the bytes given.
    pub fn decode(&self, data: &[u8]) -> Option<Value> {
        let bits = self.layout.extract(data)?;
        let raw = if self.signed {
            i128::from(sign_extend(bits, self.layout.size))
        } else {
            i128::from(bits)
        };
        Some(Value {
            raw,
            physical: raw as f64 * self.factor + self.offset,
        })
    }

    /// The raw value nearest `physical` (`(physical − offset) / factor`, rounded),
    /// or why it has none: not finite, or outside the signal's range.
    pub fn raw_of(&self, physical: f64) -> std::result::Result<u64, String> {
        let r = ((physical - self.offset) / self.factor).round();
        let size = self.layout.size;
        // The range is [lo, end): powers of two, exact in f64 where 2⁶⁴ − 1 is not.
        let (lo, end) = if self.signed {
            (-(2f64.powi(size as i32 - 1)), 2f64.powi(size as i32 - 1))
        } else {
            (0.0, 2f64.powi(size as i32))
        };
        if !r.is_finite() || r < lo || r >= end {
            return Err(format!(
                "signal {}: {physical} is outside its range ({} … {})",
                self.name,
                lo * self.factor + self.offset,
                (end - 1.0) * self.factor + self.offset
            ));
        }
        let mask = if size == 64 {
            u64::MAX
        } else {
            (1 << size) - 1
        };
        // In range, both casts are exact: through i64 a raw value of 2⁶³ or more would
        // saturate, so an unsigned one goes straight to u64.
        let bits = if self.signed {
            r as i64 as u64
        } else {
            r as u64
        };
        Ok(bits & mask)
    }
}

impl Message {
    /// Decodes every signal present in `data` (the multiplexed ones whose multiplexor
    /// value matches, and only those fitting in the bytes given) into `out`, by index.
    pub fn decode(&self, data: &[u8], mut out: impl FnMut(usize, &Signal, Value)) {
        let selector = self
            .multiplexor
            .and_then(|m| self.signals[m].layout.extract(data));
        for (i, s) in self.signals.iter().enumerate() {
            let present = match s.mux {
                Mux::Plain | Mux::Multiplexor => true,
                Mux::When(v) => selector == Some(v),
                Mux::Unsupported(_) => false,
            };
            if present {
                if let Some(v) = s.decode(data) {
                    out(i, s, v);
                }
            }
        }
    }

    /// The index of a signal by name.
    pub fn signal(&self, name: &str) -> Option<usize> {
        self.signals.iter().position(|s| s.name == name)
    }

    /// A frame of this message at `time_ns` with `values` (by signal index) written into
    /// zeroed bytes; the multiplexor must be among them for a multiplexed signal.
    pub fn encode(
        &self,
        time_ns: Option<i128>,
        values: &[(usize, f64)],
    ) -> std::result::Result<CanFrame, String> {
        let mut frame = CanFrame {
            time_ns,
            id: self.id,
            extended: self.extended,
            remote: false,
            error: false,
            fd_flags: (self.len > 8).then_some(0),
            len: self.len as u8,
            data: [0; 64],
        };
        for &(i, physical) in values {
            let s = &self.signals[i];
            let raw = s.raw_of(physical)?;
            s.layout.insert(&mut frame.data[..self.len], raw);
        }
        Ok(frame)
    }
}

impl Dbc {
    /// Reads and checks a DBC file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Dbc> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Dbc::from_str(&text, path)
    }

    /// Parses and checks a DBC given as text; `path` names it in messages.
    pub fn from_str(text: &str, path: impl AsRef<Path>) -> Result<Dbc> {
        let path = path.as_ref();
        let file_err = |message: String| LogError::File {
            path: path.to_path_buf(),
            message,
        };
        let parsed = can_dbc::Dbc::try_from(text)
            .map_err(|e| file_err(format!("not a DBC file: {}", one_line(&e.to_string()))))?;
        let float = |id: MessageId, name: &str| {
            parsed.signal_extended_value_type_list.iter().any(|t| {
                t.message_id == id
                    && t.signal_name == name
                    && t.signal_extended_value_type
                        != SignalExtendedValueType::SignedOrUnsignedInteger
            })
        };
        let mut messages = Vec::new();
        let mut by_id = HashMap::new();
        for m in &parsed.messages {
            let (id, extended) = match m.id {
                MessageId::Standard(id) => (u32::from(id), false),
                MessageId::Extended(id) => (id, true),
            };
            // The editors' pseudo-message holding signals placed in no message.
            if m.name == "VECTOR__INDEPENDENT_SIG_MSG" {
                continue;
            }
            let len = usize::try_from(m.size).unwrap_or(usize::MAX);
            if len > 64 {
                return Err(file_err(format!(
                    "message {}: {len} bytes, a CAN FD frame has at most 64",
                    m.name
                )));
            }
            let mut signals = Vec::new();
            let mut multiplexor = None;
            for s in &m.signals {
                let layout = Layout {
                    start: u32::try_from(s.start_bit).unwrap_or(u32::MAX),
                    size: u32::try_from(s.size).unwrap_or(u32::MAX),
                    little_endian: s.byte_order == ByteOrder::LittleEndian,
                };
                if !layout.fits(len) {
                    return Err(file_err(format!(
                        "signal {} of message {}: {} bits from bit {} ({}) leave its {len} bytes",
                        s.name,
                        m.name,
                        s.size,
                        s.start_bit,
                        if layout.little_endian {
                            "Intel"
                        } else {
                            "Motorola"
                        }
                    )));
                }
                if !(s.factor.is_finite() && s.factor != 0.0 && s.offset.is_finite()) {
                    return Err(file_err(format!(
                        "signal {} of message {}: factor {} and offset {} must be finite, the factor not 0",
                        s.name, m.name, s.factor, s.offset
                    )));
                }
                let mux = if float(m.id, &s.name) {
                    Mux::Unsupported("a floating-point signal")
                } else {
                    match s.multiplexer_indicator {
                        MultiplexIndicator::Plain => Mux::Plain,
                        MultiplexIndicator::Multiplexor => {
                            if multiplexor.is_some() {
                                return Err(file_err(format!(
                                    "message {}: two multiplexors",
                                    m.name
                                )));
                            }
                            multiplexor = Some(signals.len());
                            Mux::Multiplexor
                        }
                        MultiplexIndicator::MultiplexedSignal(v) => Mux::When(v),
                        MultiplexIndicator::MultiplexorAndMultiplexedSignal(_) => {
                            Mux::Unsupported("extended multiplexing")
                        }
                    }
                };
                signals.push(Signal {
                    name: s.name.clone(),
                    layout,
                    signed: s.value_type == ValueType::Signed,
                    factor: s.factor,
                    offset: s.offset,
                    unit: s.unit.clone(),
                    mux,
                });
            }
            if multiplexor.is_none() {
                for s in &mut signals {
                    if matches!(s.mux, Mux::When(_)) {
                        s.mux = Mux::Unsupported("multiplexed in a message without multiplexor");
                    }
                }
            }
            if by_id.insert((id, extended), messages.len()).is_some() {
                return Err(file_err(format!(
                    "message {}: its id {id:#x} is another message's",
                    m.name
                )));
            }
            messages.push(Message {
                name: m.name.clone(),
                id,
                extended,
                len,
                signals,
                multiplexor,
            });
        }
        Ok(Dbc {
            path: path.to_path_buf(),
            messages,
            by_id,
        })
    }

    /// The file, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The messages, in the DBC's order.
    pub fn messages(&self) -> &[Message] {
        &self.messages
    }

    /// The index of the message a frame carries, if the DBC defines it.
    pub fn message_of(&self, id: u32, extended: bool) -> Option<usize> {
        self.by_id.get(&(id, extended)).copied()
    }

    /// A signal by `MESSAGE.SIGNAL`, or by its name alone when no other message has
    /// one so named: (message index, signal index), or why not.
    pub fn find(&self, name: &str) -> std::result::Result<(usize, usize), String> {
        if let Some((m, s)) = name.split_once('.') {
            let mi = self
                .messages
                .iter()
                .position(|x| x.name == m)
                .ok_or_else(|| format!("no message {m:?} in {}", self.path.display()))?;
            let si = self.messages[mi]
                .signal(s)
                .ok_or_else(|| format!("message {m} has no signal {s:?}"))?;
            return Ok((mi, si));
        }
        let found: Vec<(usize, usize)> = self
            .messages
            .iter()
            .enumerate()
            .filter_map(|(mi, m)| m.signal(name).map(|si| (mi, si)))
            .collect();
        match found.as_slice() {
            [one] => Ok(*one),
            [] => Err(format!("no signal {name:?} in {}", self.path.display())),
            _ => Err(format!(
                "signal {name:?} is in several messages: name it MESSAGE.{name}"
            )),
        }
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
