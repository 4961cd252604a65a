//! Reading a recording back: the MCAP framing walked record by record (so a damaged
//! file is named at the byte where the damage starts), each chunk decompressed and its
//! CRC checked by the `mcap` crate, our messages decoded, Foxglove's views skipped
//! (they are derived from the rest).

use super::entries::{
    CommandEntry, EstimateEntry, EstimatorSetup, Recording, RecordingHeader, StatsEntry,
    TruthEntry, FORMAT_VERSION,
};
use super::messages::{self, topics};
use crate::error::{LogError, Result};
use crate::foxglove_msgs::LogLevel;
use mcap::records::Record;
use odocab_model::{Pose2, SensorFrame, Time, Vehicle};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The largest chunk read (the writer's are a second of data, a few MB at most).
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// What to do with a damaged file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadMode {
    /// Refuse it, naming the byte where the damage starts.
    Strict,
    /// Keep what comes before the damage (whole chunks only) and say where it was.
    Salvage,
}

/// Reads the recording at `path`.
pub fn read_recording(path: &Path, mode: ReadMode) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_recording_bytes(&bytes, path, mode)
}

/// Reads a recording already in memory; `path` names it in messages.
pub fn read_recording_bytes(bytes: &[u8], path: &Path, mode: ReadMode) -> Result<Recording> {
    // One line: serde quotes what it refused (a recorded name with a newline, say).
    let fail = |offset: usize, message: String| LogError::Recording {
        path: path.to_path_buf(),
        offset: offset as u64,
        message: message.replace('\n', "\\n").replace('\r', "\\r"),
    };
    if bytes.is_empty() {
        return Err(fail(0, "empty file: not an MCAP recording".into()));
    }
    if bytes.len() < mcap::MAGIC.len() || bytes[..mcap::MAGIC.len()] != mcap::MAGIC[..] {
        return Err(fail(0, "not an MCAP file (no MCAP magic)".into()));
    }
    let mut state = State::default();
    let mut offset = mcap::MAGIC.len();
    let damage = loop {
        match state.record(bytes, offset) {
            Ok(Step::Next(n)) => offset = n,
            Ok(Step::End) => break None,
            Err(message) => break Some((offset, message)),
        }
    };
    if let Some((at, message)) = damage {
        match mode {
            ReadMode::Strict => {
                let kept = state.data.frames.len();
                return Err(fail(
                    at,
                    format!(
                        "{message} (of {} bytes); --salvage replays the {kept} frames before it",
                        bytes.len()
                    ),
                ));
            }
            ReadMode::Salvage => state.damage = Some(format!("byte {at}: {message}")),
        }
    }
    state.finish().map_err(|m| fail(0, m))
}

/// Walks a chunk's records (opcode, u64 length, body) in its decompressed data and
/// refuses one longer than what is left: `mcap` would reserve the length claimed (an
/// abort on 2⁶² bytes). Decompresses into a buffer that grows with the data, never
/// past the chunk's `uncompressed_size` (itself at most [`MAX_CHUNK_BYTES`]).
fn check_chunk_records(
    header: &mcap::records::ChunkHeader,
    data: &[u8],
) -> std::result::Result<(), String> {
    use std::io::Read;
    let limit = header.uncompressed_size;
    let plain = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => {
            let mut out = Vec::new();
            zstd::stream::read::Decoder::new(data)
                .and_then(|d| d.take(limit).read_to_end(&mut out))
                .map_err(|e| format!("bad chunk: zstd: {e}"))?;
            out
        }
        other => return Err(format!("bad chunk: compression {other:?} not supported")),
    };
    let mut at = 0usize;
    while at < plain.len() {
        let left = plain.len() - at;
        if left < 9 {
            return Err("bad chunk: truncated inside a record's header".into());
        }
        let mut len8 = [0u8; 8];
        len8.copy_from_slice(&plain[at + 1..at + 9]);
        let len = u64::from_le_bytes(len8);
        if len > (left - 9) as u64 {
            return Err(format!(
                "bad chunk: a record claims {len} bytes, {} left in the chunk",
                left - 9
            ));
        }
        check_attachment(plain[at], &plain[at + 9..at + 9 + len as usize])
            .map_err(|e| format!("bad chunk: {e}"))?;
        at += 9 + len as usize;
    }
    Ok(())
}

/// Refuses an attachment record (opcode 0x09) whose fields (two times, a name, a media
/// type, a data length) leave no room for its CRC's 4 bytes: `mcap`'s parser slices
/// the body by them and panics on one that runs past the record. Other records pass.
fn check_attachment(op: u8, body: &[u8]) -> std::result::Result<(), String> {
    if op != mcap::records::op::ATTACHMENT {
        return Ok(());
    }
    let short = || {
        format!(
            "bad record: an attachment's fields run past its {} bytes",
            body.len()
        )
    };
    // log_time and create_time, then each string's u32 length and bytes.
    let mut at = 16usize;
    for _ in 0..2 {
        let len4: [u8; 4] = body
            .get(at..at + 4)
            .and_then(|b| b.try_into().ok())
            .ok_or_else(short)?;
        at = at
            .checked_add(4 + u32::from_le_bytes(len4) as usize)
            .ok_or_else(short)?;
    }
    // The data's u64 length, then (the data, checked by `mcap`) the CRC.
    match at.checked_add(8 + 4) {
        Some(end) if end <= body.len() => Ok(()),
        _ => Err(short()),
    }
}

enum Step {
    Next(usize),
    End,
}

#[derive(Default)]
struct State {
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    vehicle: Option<Vehicle>,
    /// Channel id → topic.
    channels: HashMap<u16, String>,
    /// What the whole chunks read so far hold.
    data: Contents,
    damage: Option<String>,
}

/// What one chunk holds, committed only when all of it reads.
#[derive(Default)]
struct Pending {
    channels: Vec<(u16, String)>,
    messages: Vec<(u16, Vec<u8>)>,
}

impl State {
    fn record(&mut self, bytes: &[u8], offset: usize) -> std::result::Result<Step, String> {
        let rest = &bytes[offset..];
        if rest.is_empty() {
            return Err(
                "truncated: the file ends without its footer (the recording was not closed)".into(),
            );
        }
        if rest.len() < 9 {
            return Err("truncated inside a record's header".into());
        }
        let op = rest[0];
        let mut len8 = [0u8; 8];
        len8.copy_from_slice(&rest[1..9]);
        let len = u64::from_le_bytes(len8);
        if len > (rest.len() - 9) as u64 {
            return Err(format!(
                "truncated inside a record (opcode {op:#04x}, {len} bytes announced, {} left)",
                rest.len() - 9
            ));
        }
        let body = &rest[9..9 + len as usize];
        let next = offset + 9 + len as usize;
        check_attachment(op, body)?;
        let record = mcap::read::parse_record(op, body).map_err(|e| format!("bad record: {e}"))?;
        let mut pending = Pending::default();
        match record {
            // The data ends here; the summary and footer after it must be whole.
            Record::Footer(_) | Record::DataEnd(_) => {
                return match mcap::read::footer(bytes) {
                    Ok(_) => Ok(Step::End),
                    Err(_) => Err(format!(
                        "truncated after the data, at byte {next}: the summary and footer are missing"
                    )),
                };
            }
            Record::Metadata(m) => {
                self.metadata.insert(m.name, m.metadata);
                self.on_metadata()?;
            }
            Record::Channel(c) => pending.channels.push((c.id, c.topic)),
            Record::Message { header, data } => pending
                .messages
                .push((header.channel_id, data.into_owned())),
            Record::Chunk { header, data } => {
                // A hostile header must not make the reader allocate what it claims.
                if header.uncompressed_size > MAX_CHUNK_BYTES {
                    return Err(format!(
                        "a chunk claims {} bytes uncompressed (more than {MAX_CHUNK_BYTES})",
                        header.uncompressed_size
                    ));
                }
                check_chunk_records(&header, &data)?;
                let reader = mcap::read::ChunkReader::new(header, &data)
                    .map_err(|e| format!("bad chunk: {e}"))?;
                for r in reader {
                    match r.map_err(|e| format!("bad chunk: {e}"))? {
                        Record::Channel(c) => pending.channels.push((c.id, c.topic)),
                        Record::Message { header, data } => pending
                            .messages
                            .push((header.channel_id, data.into_owned())),
                        _ => {}
                    }
                }
            }
            _ => {}
        }
        self.commit(pending)?;
        Ok(Step::Next(next))
    }

    /// Once the header's records are all there, the vehicle and the estimators' slots.
    fn on_metadata(&mut self) -> std::result::Result<(), String> {
        if self.vehicle.is_some() {
            return Ok(());
        }
        let Some(v) = self.metadata.get("vehicle").and_then(|m| m.get("json")) else {
            return Ok(());
        };
        let vehicle: Vehicle =
            serde_json::from_str(v).map_err(|e| format!("the recorded vehicle: {e}"))?;
        self.vehicle = Some(vehicle);
        Ok(())
    }

    fn commit(&mut self, pending: Pending) -> std::result::Result<(), String> {
        // A damaged chunk ends the reading, so its channels may stay declared.
        self.channels.extend(pending.channels);
        let mut staged = Contents::default();
        for (channel, data) in &pending.messages {
            let Some(topic) = self.channels.get(channel) else {
                return Err(format!("a message on channel {channel}, never declared"));
            };
            decode(self.vehicle.as_ref(), topic, data, &mut staged)
                .map_err(|e| format!("{topic}: {e}"))?;
        }
        let last = self.data.frames.last().map(|f| f.time);
        let times = last.into_iter().chain(staged.frames.iter().map(|f| f.time));
        if times.clone().zip(times.skip(1)).any(|(a, b)| b < a) {
            return Err("a frame goes back in time".into());
        }
        self.data.append(staged);
        Ok(())
    }

    fn finish(self) -> std::result::Result<Recording, String> {
        let odocab = self
            .metadata
            .get("odocab")
            .ok_or("not an odocab recording (no odocab metadata)")?;
        let version = odocab.get("format_version").map_or("", String::as_str);
        if version != FORMAT_VERSION {
            return Err(format!(
                "recording format {version:?}, this odocab reads {FORMAT_VERSION:?}"
            ));
        }
        let vehicle = self.vehicle.clone().ok_or("no recorded vehicle")?;
        let count: usize = odocab
            .get("estimators")
            .and_then(|n| n.parse().ok())
            .ok_or("no estimator count in the odocab metadata")?;
        // Each has its own metadata record: a count beyond them is refused below, and
        // must not reserve what it claims first (a capacity overflow, a panic).
        let mut estimators = Vec::with_capacity(count.min(self.metadata.len()));
        for i in 0..count {
            let m = self
                .metadata
                .get(&format!("estimator.{i}"))
                .ok_or_else(|| format!("no metadata for estimator {i}"))?;
            let get = |k: &str| {
                m.get(k)
                    .cloned()
                    .ok_or_else(|| format!("estimator {i}: no {k}"))
            };
            let start: [f64; 3] = serde_json::from_str(&get("start")?)
                .map_err(|e| format!("estimator {i}: start: {e}"))?;
            estimators.push(EstimatorSetup {
                name: get("name")?,
                calibration_json: get("calibration")?,
                start: Pose2::new(start[0], start[1], start[2]),
            });
        }
        Ok(Recording {
            header: RecordingHeader {
                software: odocab.get("software").cloned().unwrap_or_default(),
                source: odocab.get("source").cloned().unwrap_or_default(),
                vehicle,
                estimators,
                config: self.metadata.get("config").cloned().unwrap_or_default(),
            },
            frames: self.data.frames,
            commands: self.data.commands,
            estimates: self.data.estimates,
            truth: self.data.truth,
            end: self.data.end,
            logs: self.data.logs,
            last_stats: self.data.stats,
            damage: self.damage,
        })
    }
}

/// Decodes one message of `topic` into `out`; Foxglove's views and unknown topics are
/// skipped.
fn decode(
    vehicle: Option<&Vehicle>,
    topic: &str,
    data: &[u8],
    out: &mut Contents,
) -> std::result::Result<(), String> {
    let vehicle = || vehicle.ok_or_else(|| "a message before the recording's header".to_string());
    match topic {
        topics::TICKS => {
            messages::read_ticks(data, vehicle()?, &mut out.frames, &mut out.commands)?
        }
        topics::ESTIMATES => messages::read_estimates(data, &mut out.estimates)?,
        topics::TRUTH => out.truth.push(messages::read_truth(data)?),
        topics::END => out.end = Some(messages::read_truth(data)?),
        topics::STATS => out.stats = Some(messages::read_stats(data)?),
        topics::LOG => out.logs.extend(prost_free::decode_log(data)),
        _ => {}
    }
    Ok(())
}

/// What messages hold: a chunk's, then the whole file's.
#[derive(Default)]
struct Contents {
    frames: Vec<SensorFrame>,
    commands: Vec<CommandEntry>,
    estimates: Vec<EstimateEntry>,
    truth: Vec<TruthEntry>,
    end: Option<TruthEntry>,
    logs: Vec<(Time, LogLevel, String, String)>,
    stats: Option<StatsEntry>,
}

impl Contents {
    fn append(&mut self, mut later: Contents) {
        self.frames.append(&mut later.frames);
        self.commands.append(&mut later.commands);
        self.estimates.append(&mut later.estimates);
        self.truth.append(&mut later.truth);
        self.logs.append(&mut later.logs);
        self.stats = later.stats.or(self.stats);
        self.end = later.end.or(self.end);
    }
}

/// The Foxglove `Log` messages, decoded with the schema's own types.
mod prost_free {
    use super::{LogLevel, Time};
    use foxglove::Decode;

    pub fn decode_log(data: &[u8]) -> Option<(Time, LogLevel, String, String)> {
        let log = foxglove::schemas::Log::decode(data).ok()?;
        let t = log.timestamp.map_or(0, |t| {
            i64::from(t.sec()) * 1_000_000_000 + i64::from(t.nsec())
        });
        let level = match log.level {
            2 => LogLevel::Info,
            3 => LogLevel::Warning,
            4 => LogLevel::Error,
            _ => LogLevel::Fatal,
        };
        Some((Time::from_nanos(t), level, log.name, log.message))
    }
}
