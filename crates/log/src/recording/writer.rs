//! The recorder: a bounded queue the loop pushes to without blocking, and a writer
//! thread that encodes each entry (our JSON, or Foxglove's protobuf schemas for the
//! views) into an MCAP file, one compressed chunk per second of log time.

use super::entries::{Entry, EstimateEntry, RecordingHeader, FORMAT_VERSION};
use super::messages::{self, topics};
use crate::error::{LogError, Result};
use crate::foxglove_msgs::{self, VEHICLE_FRAME, WORLD_FRAME};
use foxglove::Encode;
use mcap::records::MessageHeader;
use odocab_model::{Time, Vehicle};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;

/// How a recording is written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WriteOptions {
    /// Entries the queue holds before it drops (allocated once, at the start).
    pub queue: usize,
    /// Log time per chunk, s: what a crash may lose. The file's index, kept until
    /// the end, grows by a chunk's entry (about 350 B) each.
    pub chunk_s: f64,
    /// zstd level.
    pub zstd_level: u32,
}

impl Default for WriteOptions {
    fn default() -> WriteOptions {
        // 16 Ki entries: 4 s of a 500 Hz loop's frames, commands and estimates.
        WriteOptions {
            queue: 16 * 1024,
            chunk_s: 1.0,
            zstd_level: 9,
        }
    }
}

/// The loop's end: pushes never allocate, and in real time never block.
#[derive(Debug)]
pub struct RecordSender {
    tx: SyncSender<Entry>,
    dropped: Arc<AtomicU64>,
    wait: bool,
}

impl RecordSender {
    /// Queues an entry. In real time a full queue (or a writer that has stopped)
    /// counts a drop; after [`RecordSender::lossless`], a full queue is waited for.
    pub fn push(&self, entry: Entry) {
        let sent = if self.wait {
            self.tx.send(entry).is_ok()
        } else {
            match self.tx.try_send(entry) {
                Ok(()) => true,
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => false,
            }
        };
        if !sent {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Waits for room instead of dropping: for a loop that is not paced by a clock
    /// (lockstep, a scenario, a replay), where waiting costs nothing but time.
    pub fn lossless(mut self) -> RecordSender {
        self.wait = true;
        self
    }

    /// Entries dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

/// What was written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordingSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages written.
    pub messages: u64,
    /// Entries the queue dropped.
    pub dropped: u64,
    /// The file's size, bytes.
    pub bytes: u64,
}

/// The writer thread: joined by [`RecordingHandle::finish`] once every sender is gone.
#[derive(Debug)]
pub struct RecordingHandle {
    path: PathBuf,
    dropped: Arc<AtomicU64>,
    thread: Option<JoinHandle<Result<u64>>>,
}

impl RecordingHandle {
    /// Waits for the writer to drain the queue and close the file (drop every
    /// [`RecordSender`] first), and says what it wrote.
    pub fn finish(mut self) -> Result<RecordingSummary> {
        let thread = self.thread.take();
        let messages = match thread.map(JoinHandle::join) {
            Some(Ok(r)) => r?,
            _ => return Err(self.failed("the recording's writer thread failed")),
        };
        let bytes = std::fs::metadata(&self.path)
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })?
            .len();
        Ok(RecordingSummary {
            path: self.path.clone(),
            messages,
            dropped: self.dropped.load(Ordering::Relaxed),
            bytes,
        })
    }

    fn failed(&self, message: &str) -> LogError {
        LogError::File {
            path: self.path.clone(),
            message: message.to_string(),
        }
    }
}

/// A sender and the receiving end of its queue of `queue` entries, allocated now: what
/// [`create_recording`] connects to its writer, and what a test or another sink reads.
pub fn record_channel(queue: usize) -> (RecordSender, Receiver<Entry>) {
    let (tx, rx) = sync_channel(queue.max(1));
    let sender = RecordSender {
        tx,
        dropped: Arc::new(AtomicU64::new(0)),
        wait: false,
    };
    (sender, rx)
}

/// Creates `path` (replacing it), writes `header`, and starts the writer.
pub fn create_recording(
    path: &Path,
    header: &RecordingHeader,
    options: WriteOptions,
) -> Result<(RecordSender, RecordingHandle)> {
    let io = |source: std::io::Error| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(io)?;
    let mut sink = Sink::new(path, BufWriter::new(file), header, options)?;
    let (sender, rx) = record_channel(options.queue);
    let dropped = sender.dropped.clone();
    let thread = std::thread::Builder::new()
        .name("odocab-recorder".into())
        .spawn(move || sink.drain(rx))
        .map_err(io)?;
    Ok((
        sender,
        RecordingHandle {
            path: path.to_path_buf(),
            dropped,
            thread: Some(thread),
        },
    ))
}

/// A channel's id and its next sequence number.
struct Topic {
    id: u16,
    sequence: u32,
}

struct Channels {
    ticks: Topic,
    estimates: Topic,
    truth: Topic,
    end: Topic,
    stats: Topic,
    tf: Topic,
    scene: Topic,
    log: Topic,
    poses: Vec<Topic>,
}

struct Sink {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Channels,
    vehicle: Vehicle,
    names: Vec<String>,
    buf: Vec<u8>,
    chunk_ns: i64,
    chunk_start: Option<Time>,
    ticks: Vec<messages::Tick>,
    estimates: Vec<EstimateEntry>,
    have_truth: bool,
    next_scene: Time,
    messages: u64,
}

const SCENE_EVERY_NS: i64 = 10_000_000_000;
/// How long the writer sleeps when the queue is empty: 5 ms is 12 entries of a 500 Hz
/// loop, far below the queue's room.
const POLL: std::time::Duration = std::time::Duration::from_millis(5);
/// Ticks per message: a tenth of a second at 500 Hz.
const TICKS_PER_MESSAGE: usize = 50;
/// Uncompressed bytes a chunk may hold before it closes early (a burst of logs).
const CHUNK_CAP: u64 = 4 << 20;

fn mcap_error(path: &Path, e: mcap::McapError) -> LogError {
    match e {
        mcap::McapError::Io(source) => LogError::Io {
            path: path.to_path_buf(),
            source,
        },
        e => LogError::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        },
    }
}

impl Sink {
    fn new(
        path: &Path,
        out: BufWriter<File>,
        header: &RecordingHeader,
        options: WriteOptions,
    ) -> Result<Sink> {
        let err = |e| mcap_error(path, e);
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(options.zstd_level)
            .profile("")
            .library(header.software.clone())
            // Chunks end by time (`chunk_s`); this only caps a burst.
            .chunk_size(Some(CHUNK_CAP))
            // mcap's default, a zstd worker per core, starts a pool of threads and
            // reserves 80 MiB of job buffers for every chunk (each a new encoder): for
            // a second's 120 KiB, one job anyway. Compressed here, in this thread, a
            // chunk costs one encoder (about 15 MiB at level 9), made and freed each
            // second in the same thread, so the same memory again (docs/testing.md,
            // "The soak").
            .compression_threads(0)
            .create(out)
            .map_err(err)?;
        write_metadata(&mut writer, header).map_err(err)?;
        let own = |w: &mut mcap::Writer<_>, schema: &str, topic: &str| -> Result<Topic> {
            let text = messages::schema_json(schema).unwrap_or_default();
            let sid = w
                .add_schema(schema, "jsonschema", text.as_bytes())
                .map_err(err)?;
            let id = w
                .add_channel(sid, topic, "json", &BTreeMap::new())
                .map_err(err)?;
            Ok(Topic { id, sequence: 0 })
        };
        let ticks = own(&mut writer, "odocab.Ticks", topics::TICKS)?;
        let estimates = own(&mut writer, "odocab.Estimates", topics::ESTIMATES)?;
        let truth = own(&mut writer, "odocab.Truth", topics::TRUTH)?;
        let end = own(&mut writer, "odocab.Truth", topics::END)?;
        let stats = own(&mut writer, "odocab.RuntimeStats", topics::STATS)?;
        let tf = foxglove_channel::<foxglove::schemas::FrameTransform>(&mut writer, topics::TF)
            .map_err(err)?;
        let scene = foxglove_channel::<foxglove::schemas::SceneUpdate>(&mut writer, topics::SCENE)
            .map_err(err)?;
        let log =
            foxglove_channel::<foxglove::schemas::Log>(&mut writer, topics::LOG).map_err(err)?;
        let mut poses = Vec::new();
        for e in &header.estimators {
            let topic = format!("{}{}", topics::POSE_PREFIX, e.name);
            poses.push(
                foxglove_channel::<foxglove::schemas::PoseInFrame>(&mut writer, &topic)
                    .map_err(err)?,
            );
        }
        Ok(Sink {
            path: path.to_path_buf(),
            writer,
            channels: Channels {
                ticks,
                estimates,
                truth,
                end,
                stats,
                tf,
                scene,
                log,
                poses,
            },
            vehicle: header.vehicle.clone(),
            names: header.estimators.iter().map(|e| e.name.clone()).collect(),
            buf: Vec::with_capacity(4096),
            chunk_ns: (options.chunk_s.max(1e-3) * 1e9) as i64,
            chunk_start: None,
            ticks: Vec::with_capacity(TICKS_PER_MESSAGE),
            estimates: Vec::with_capacity(header.estimators.len()),
            have_truth: false,
            next_scene: Time::ZERO,
            messages: 0,
        })
    }

    /// Writes every entry until the senders are gone, then closes the file. After a
    /// write error the rest is drained unwritten and the error returned.
    fn drain(&mut self, rx: Receiver<Entry>) -> Result<u64> {
        let mut failure = None;
        loop {
            // Polled, never waited on: a sender that finds the writer asleep in `recv`
            // must wake it, a system call inside the loop's tick for every entry.
            let entry = match rx.try_recv() {
                Ok(entry) => entry,
                Err(TryRecvError::Empty) => {
                    std::thread::sleep(POLL);
                    continue;
                }
                Err(TryRecvError::Disconnected) => break,
            };
            if failure.is_none() {
                if let Err(e) = self.write(&entry) {
                    failure = Some(e);
                }
            }
        }
        if let Some(e) = failure {
            return Err(e);
        }
        self.flush_batches()?;
        self.writer
            .finish()
            .map_err(|e| mcap_error(&self.path, e))?;
        Ok(self.messages)
    }

    fn write(&mut self, entry: &Entry) -> Result<()> {
        let time = entry.time();
        match self.chunk_start {
            Some(start) if (time - start).as_nanos() >= self.chunk_ns => {
                // The chunk is closed and on disk: a crash from here loses only later data.
                self.flush_batches()?;
                self.writer.flush().map_err(|e| mcap_error(&self.path, e))?;
                self.chunk_start = Some(time);
            }
            None => self.chunk_start = Some(time),
            _ => {}
        }
        if time >= self.next_scene {
            self.next_scene = time + odocab_model::Duration::from_nanos(SCENE_EVERY_NS);
            let scene = foxglove_msgs::vehicle_scene(time, &self.vehicle, VEHICLE_FRAME);
            self.foxglove(Which::Scene, time, &scene)?;
        }
        if !matches!(entry, Entry::Estimate(e) if self.estimates.first().is_none_or(|p| p.time == e.time))
        {
            self.flush_estimates()?;
        }
        match entry {
            Entry::Frame(f) => {
                if self.ticks.len() >= TICKS_PER_MESSAGE {
                    self.flush_ticks()?;
                }
                self.ticks.push((*f, None));
                Ok(())
            }
            Entry::Tick(f, c) => {
                if self.ticks.len() >= TICKS_PER_MESSAGE {
                    self.flush_ticks()?;
                }
                self.ticks.push((*f, (c.time == f.time).then_some(*c)));
                Ok(())
            }
            Entry::Command(c) => {
                // A command belongs to its tick's frame (same time); alone, it is dropped.
                if let Some((f, slot @ None)) = self.ticks.last_mut() {
                    if f.time == c.time {
                        *slot = Some(*c);
                    }
                }
                Ok(())
            }
            Entry::Estimate(e) => {
                let slot = usize::from(e.slot);
                if slot >= self.names.len() {
                    return Ok(());
                }
                self.estimates.push(*e);
                let pose = foxglove_msgs::pose_in_frame(time, e.pose);
                self.foxglove(Which::Pose(slot), time, &pose)?;
                // Without a truth, the vehicle is drawn where the first estimator puts it.
                if slot == 0 && !self.have_truth {
                    let tf =
                        foxglove_msgs::frame_transform(time, WORLD_FRAME, VEHICLE_FRAME, e.pose);
                    self.foxglove(Which::Tf, time, &tf)?;
                }
                Ok(())
            }
            Entry::Truth(t) => {
                self.have_truth = true;
                self.buf.clear();
                json(messages::write_truth(&mut self.buf, t))?;
                self.emit(Which::Truth, time)?;
                let tf = foxglove_msgs::frame_transform(time, WORLD_FRAME, VEHICLE_FRAME, t.pose);
                self.foxglove(Which::Tf, time, &tf)
            }
            Entry::Log(l) => {
                let log = foxglove_msgs::log(time, l.level, l.name.as_str(), l.message.as_str());
                self.foxglove(Which::Log, time, &log)
            }
            Entry::End(t) => {
                self.buf.clear();
                json(messages::write_truth(&mut self.buf, t))?;
                self.emit(Which::End, time)
            }
            Entry::Stats(s) => {
                self.buf.clear();
                json(messages::write_stats(&mut self.buf, s))?;
                self.emit(Which::Stats, time)
            }
        }
    }

    fn flush_batches(&mut self) -> Result<()> {
        self.flush_ticks()?;
        self.flush_estimates()
    }

    fn flush_ticks(&mut self) -> Result<()> {
        let Some((first, _)) = self.ticks.first() else {
            return Ok(());
        };
        let time = first.time;
        self.buf.clear();
        json(messages::write_ticks(&mut self.buf, &self.ticks))?;
        self.ticks.clear();
        self.emit(Which::Ticks, time)
    }

    fn flush_estimates(&mut self) -> Result<()> {
        let Some(first) = self.estimates.first() else {
            return Ok(());
        };
        let time = first.time;
        self.buf.clear();
        json(messages::write_estimates(&mut self.buf, &self.estimates))?;
        self.estimates.clear();
        self.emit(Which::Estimates, time)
    }

    fn foxglove<T: Encode>(&mut self, which: Which, time: Time, msg: &T) -> Result<()> {
        self.buf.clear();
        msg.encode(&mut self.buf).map_err(|e| LogError::File {
            path: self.path.clone(),
            message: format!("cannot encode a Foxglove message: {e}"),
        })?;
        self.emit(which, time)
    }

    /// Writes `self.buf` on `which`'s channel.
    fn emit(&mut self, which: Which, time: Time) -> Result<()> {
        let c = &mut self.channels;
        let topic = match which {
            Which::Ticks => &mut c.ticks,
            Which::Estimates => &mut c.estimates,
            Which::Truth => &mut c.truth,
            Which::End => &mut c.end,
            Which::Stats => &mut c.stats,
            Which::Tf => &mut c.tf,
            Which::Scene => &mut c.scene,
            Which::Log => &mut c.log,
            Which::Pose(i) => &mut c.poses[i],
        };
        let t = u64::try_from(time.as_nanos()).unwrap_or(0);
        let header = MessageHeader {
            channel_id: topic.id,
            sequence: topic.sequence,
            log_time: t,
            publish_time: t,
        };
        topic.sequence = topic.sequence.wrapping_add(1);
        self.messages += 1;
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(|e| mcap_error(&self.path, e))
    }
}

#[derive(Clone, Copy)]
enum Which {
    Ticks,
    Estimates,
    Truth,
    End,
    Stats,
    Tf,
    Scene,
    Log,
    Pose(usize),
}

fn json(r: serde_json::Result<()>) -> Result<()> {
    r.map_err(|e| LogError::File {
        path: PathBuf::new(),
        message: format!("cannot encode an entry: {e}"),
    })
}

fn foxglove_channel<T: Encode>(
    w: &mut mcap::Writer<BufWriter<File>>,
    topic: &str,
) -> mcap::McapResult<Topic> {
    let (name, encoding, data) = match T::get_schema() {
        Some(s) => (s.name, s.encoding, s.data.into_owned()),
        None => (String::new(), String::new(), Vec::new()),
    };
    let sid = w.add_schema(&name, &encoding, &data)?;
    let id = w.add_channel(sid, topic, &T::get_message_encoding(), &BTreeMap::new())?;
    Ok(Topic { id, sequence: 0 })
}

/// The header as MCAP metadata records: `odocab` (format, software, source), `vehicle`
/// (its parameters as JSON), `estimator.N` (name, calibration, start) and `config`.
fn write_metadata(
    w: &mut mcap::Writer<BufWriter<File>>,
    header: &RecordingHeader,
) -> mcap::McapResult<()> {
    let record = |name: &str, pairs: Vec<(&str, String)>| mcap::records::Metadata {
        name: name.to_string(),
        metadata: pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect(),
    };
    w.write_metadata(&record(
        "odocab",
        vec![
            ("format_version", FORMAT_VERSION.to_string()),
            ("software", header.software.clone()),
            ("source", header.source.clone()),
            ("estimators", header.estimators.len().to_string()),
        ],
    ))?;
    let vehicle = serde_json::to_string(&header.vehicle).unwrap_or_default();
    w.write_metadata(&record("vehicle", vec![("json", vehicle)]))?;
    for (i, e) in header.estimators.iter().enumerate() {
        let start =
            serde_json::to_string(&[e.start.x, e.start.y, e.start.theta]).unwrap_or_default();
        w.write_metadata(&record(
            &format!("estimator.{i}"),
            vec![
                ("name", e.name.clone()),
                ("calibration", e.calibration_json.clone()),
                ("start", start),
            ],
        ))?;
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "config".to_string(),
        metadata: header.config.clone(),
    })
}
