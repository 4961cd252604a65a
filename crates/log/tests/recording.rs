//! Recordings: written and read back to the same values; opened by the `mcap` crate's
//! own reader with every message valid against its schema (our JSON Schemas through a
//! validator, Foxglove's protobuf through its decoder); damaged files refused at the
//! byte where the damage starts, or salvaged up to it; a recording still being written
//! (a crash) readable up to its last chunk; a full disk an error.

use foxglove::Decode;
use odocab_log::recording::{
    create_recording, read_recording, schema_json, CommandEntry, Entry, EstimateEntry,
    EstimatorSetup, LogEntry, LogLevel, ReadMode, Recording, RecordingHeader, ShortText,
    StatsEntry, TruthEntry, WriteOptions,
};
use odocab_model::{
    ActuatorCommand, DriveCommand, Pose2, PositionFix, SensorFrame, Time, Vehicle, WheelId,
};
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("odocab-rec-{name}-{}.mcap", std::process::id()))
}

fn header() -> RecordingHeader {
    RecordingHeader {
        software: "odocab test".into(),
        source: "crates/log/tests/recording.rs".into(),
        vehicle: Vehicle::cycab(),
        estimators: ["odometry", "ekf"]
            .iter()
            .map(|n| EstimatorSetup {
                name: n.to_string(),
                calibration_json: format!("{{\"of\": \"{n}\"}}"),
                start: Pose2::new(1.0, -2.0, 0.5),
            })
            .collect(),
        config: [("seed".to_string(), "7".to_string())]
            .into_iter()
            .collect(),
    }
}

/// Tick `k` of a synthetic run: counters that wrap (16 bits), a gyro sample lost now
/// and then, the compass at 10 Hz, a position fix at 1 Hz (every other one with the
/// receiver's σ), a command that ramps.
fn tick(k: i64, v: &Vehicle) -> (SensorFrame, CommandEntry) {
    let time = Time::from_nanos(2_000_000 * k);
    let count = |w: WheelId| Some((65_000 + 13 * k as u64 + w as u64) % 65_536);
    let frame = SensorFrame {
        time,
        encoders: v.per_wheel(|w| if w.has_encoder { count(w.id) } else { None }),
        steer_rad: ((k / 100) as f64 * 0.001).sin(),
        gyro_v: if k % 997 == 5 {
            f64::NAN
        } else {
            2.5 + (k % 7) as f64 * 5.0 / 4095.0
        },
        compass_rad: (k % 50 == 0).then_some(0.01 * k as f64),
        battery_v: 48.0 - 0.01 * (k / 1000) as f64,
        fix: (k % 500 == 3).then_some(PositionFix {
            x_m: 0.1 * k as f64 / 3.0,
            y_m: -7.0 - 1e-3 * k as f64,
            sigma_m: (k % 1000 == 3).then_some(1.0 / 3.0),
        }),
    };
    let command = CommandEntry {
        time,
        given: DriveCommand {
            front_speed_m_s: (k as f64 * 1e-3).min(1.5),
            steer_rad: 0.1,
        },
        actuators: ActuatorCommand {
            wheel_speed_rad_s: v.per_wheel(|w| k as f64 * 1e-3 / w.radius_m),
            steer_rad: 0.1,
            brake: k < 10,
        },
    };
    (frame, command)
}

/// Everything pushed: `ticks` ticks, estimates and truth every 50, a log line and stats
/// now and then, the end.
fn entries(ticks: i64) -> Vec<Entry> {
    let v = Vehicle::cycab();
    let mut out = Vec::new();
    for k in 0..ticks {
        let (f, c) = tick(k, &v);
        out.push(Entry::Frame(f));
        out.push(Entry::Command(c));
        if k % 50 == 0 {
            let pose = Pose2::new(0.01 * k as f64, 1.0 / 3.0, -0.2);
            out.push(Entry::Truth(TruthEntry {
                time: f.time,
                truth_time: f.time + odocab_model::Duration::from_nanos(2_000_000),
                pose,
                path_length_m: 0.01 * k as f64,
            }));
            for slot in 0..2u8 {
                let c = 1e-3 * (1.0 + f64::from(slot));
                out.push(Entry::Estimate(EstimateEntry {
                    time: f.time,
                    slot,
                    pose: Pose2::new(pose.x + 0.1, pose.y, pose.theta),
                    covariance: (slot == 1).then_some([c, 1e-5, 0.0, 1e-5, c, 0.0, 0.0, 0.0, 1e-4]),
                }));
            }
        }
        if k % 500 == 7 {
            out.push(Entry::Log(LogEntry {
                time: f.time,
                level: LogLevel::Warning,
                name: ShortText::from("runtime"),
                message: ShortText::format(format_args!("exception driver_lost (tick {k})")),
            }));
            out.push(Entry::Stats(StatsEntry {
                time: f.time,
                cycles: k as u64,
                ..StatsEntry::default()
            }));
        }
    }
    let last = Time::from_nanos(2_000_000 * ticks);
    out.push(Entry::End(TruthEntry {
        time: last,
        truth_time: last,
        pose: Pose2::new(9.0, 8.0, 7.0),
        path_length_m: 99.0,
    }));
    out
}

fn write(path: &Path, entries: &[Entry]) {
    let (sender, handle) =
        create_recording(path, &header(), WriteOptions::default()).expect("created");
    let sender = sender.lossless();
    for e in entries {
        sender.push(*e);
    }
    drop(sender);
    let summary = handle.finish().expect("finished");
    assert_eq!(summary.dropped, 0);
}

fn bits(x: f64) -> u64 {
    if x.is_nan() {
        u64::MAX
    } else {
        x.to_bits()
    }
}

fn same_frame(a: &SensorFrame, b: &SensorFrame) -> bool {
    a.time == b.time
        && a.encoders == b.encoders
        && bits(a.steer_rad) == bits(b.steer_rad)
        && bits(a.gyro_v) == bits(b.gyro_v)
        && a.compass_rad.map(bits) == b.compass_rad.map(bits)
        && bits(a.battery_v) == bits(b.battery_v)
        && a.fix
            .map(|f| (bits(f.x_m), bits(f.y_m), f.sigma_m.map(bits)))
            == b.fix
                .map(|f| (bits(f.x_m), bits(f.y_m), f.sigma_m.map(bits)))
}

fn frames_of(entries: &[Entry]) -> Vec<SensorFrame> {
    entries
        .iter()
        .filter_map(|e| match e {
            Entry::Frame(f) => Some(*f),
            _ => None,
        })
        .collect()
}

#[test]
fn a_recording_reads_back_to_what_was_written() {
    let path = temp("roundtrip");
    let written = entries(3000);
    write(&path, &written);
    let r: Recording = read_recording(&path, ReadMode::Strict).expect("read");
    assert_eq!(r.header, header());
    let frames = frames_of(&written);
    assert_eq!(r.frames.len(), frames.len());
    assert!(frames.iter().zip(&r.frames).all(|(a, b)| same_frame(a, b)));
    assert_eq!(r.frames.iter().filter(|f| f.fix.is_some()).count(), 6);
    let commands: Vec<_> = written
        .iter()
        .filter_map(|e| match e {
            Entry::Command(c) => Some(*c),
            _ => None,
        })
        .collect();
    assert_eq!(r.commands, commands);
    let estimates: Vec<_> = written
        .iter()
        .filter_map(|e| match e {
            Entry::Estimate(x) => Some(*x),
            _ => None,
        })
        .collect();
    assert_eq!(r.estimates, estimates);
    assert_eq!(r.truth.len(), 60);
    assert_eq!(r.end.map(|e| e.path_length_m), Some(99.0));
    assert_eq!(r.logs.len(), 6);
    assert!(r.logs[0].3.contains("driver_lost"), "{:?}", r.logs[0]);
    assert_eq!(r.last_stats.map(|s| s.cycles), Some(2507));
    assert!(r.damage.is_none());
    std::fs::remove_file(&path).ok();
}

#[test]
fn the_mcap_crate_reads_it_and_every_message_fits_its_schema() {
    let path = temp("schemas");
    write(&path, &entries(1200));
    let bytes = std::fs::read(&path).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    assert!(!summary.chunk_indexes.is_empty(), "chunked");
    let mut validators = std::collections::HashMap::new();
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("a message");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        *seen.entry(m.channel.topic.clone()).or_default() += 1;
        match schema.encoding.as_str() {
            "jsonschema" => {
                assert_eq!(m.channel.message_encoding, "json");
                let validator = validators.entry(schema.name.clone()).or_insert_with(|| {
                    let text = schema_json(&schema.name).expect("one of ours");
                    assert_eq!(
                        text.as_bytes(),
                        &schema.data[..],
                        "the schema as documented"
                    );
                    let s: serde_json::Value = serde_json::from_str(&text).expect("json");
                    jsonschema::validator_for(&s).expect("a valid JSON Schema")
                });
                let doc: serde_json::Value = serde_json::from_slice(&m.data).expect("json");
                let errors: Vec<String> =
                    validator.iter_errors(&doc).map(|e| e.to_string()).collect();
                assert!(errors.is_empty(), "{}: {errors:?}", m.channel.topic);
            }
            "protobuf" => {
                assert_eq!(m.channel.message_encoding, "protobuf");
                let data = &m.data[..];
                let ok = match schema.name.as_str() {
                    "foxglove.PoseInFrame" => foxglove::schemas::PoseInFrame::decode(data).is_ok(),
                    "foxglove.FrameTransform" => {
                        foxglove::schemas::FrameTransform::decode(data).is_ok()
                    }
                    "foxglove.SceneUpdate" => foxglove::schemas::SceneUpdate::decode(data).is_ok(),
                    "foxglove.Log" => foxglove::schemas::Log::decode(data).is_ok(),
                    other => panic!("unexpected schema {other}"),
                };
                assert!(ok, "{} does not decode as {}", m.channel.topic, schema.name);
            }
            other => panic!("unexpected schema encoding {other}"),
        }
    }
    for topic in [
        "/odocab/ticks",
        "/odocab/estimates",
        "/odocab/truth",
        "/odocab/end",
        "/odocab/stats",
        "/odocab/log",
        "/odocab/pose/ekf",
        "/odocab/vehicle",
        "/tf",
    ] {
        assert!(seen.get(topic).is_some_and(|n| *n > 0), "{topic}: {seen:?}");
    }
    // 1200 ticks in messages of 50.
    assert_eq!(seen["/odocab/ticks"], 24);
    std::fs::remove_file(&path).ok();
}

/// The error and its causes, as the binary prints them (each part says only its own).
fn message(e: odocab_log::LogError) -> String {
    let mut text = e.to_string();
    let mut cause = std::error::Error::source(&e);
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

#[test]
fn a_truncated_file_is_refused_at_its_end_and_salvaged_before_it() {
    let path = temp("whole");
    let written = entries(2600);
    write(&path, &written);
    let bytes = std::fs::read(&path).expect("read");
    let frames = frames_of(&written);
    let cut_path = temp("cut");
    let mut salvaged_some = false;
    for cut in (0..bytes.len())
        .step_by(bytes.len() / 37)
        .chain([bytes.len() - 1])
    {
        std::fs::write(&cut_path, &bytes[..cut]).expect("written");
        let e = message(read_recording(&cut_path, ReadMode::Strict).expect_err("truncated"));
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains(&cut_path.display().to_string()) && e.contains("byte "),
            "{e}"
        );
        if let Ok(r) = read_recording(&cut_path, ReadMode::Salvage) {
            assert!(r.damage.is_some(), "cut at {cut}: damage said");
            // Cut in the summary, everything is there; cut in the data, a prefix.
            assert!(r.frames.len() <= frames.len());
            assert!(
                r.frames.iter().zip(&frames).all(|(a, b)| same_frame(a, b)),
                "a prefix"
            );
            salvaged_some |= r.frames.len() > 500;
        }
    }
    assert!(salvaged_some, "the first chunks of a cut file are salvaged");
    std::fs::remove_file(&path).ok();
    std::fs::remove_file(&cut_path).ok();
}

#[test]
fn a_corrupted_chunk_is_named_and_what_precedes_it_salvaged() {
    let path = temp("corrupt");
    let written = entries(2600);
    write(&path, &written);
    let mut bytes = std::fs::read(&path).expect("read");
    // Inside the third chunk's compressed records.
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    let chunk = &summary.chunk_indexes[2];
    let at = (chunk.chunk_start_offset + chunk.chunk_length * 2 / 3) as usize;
    bytes[at] ^= 0x5a;
    bytes[at + 1] ^= 0xa5;
    std::fs::write(&path, &bytes).expect("written");
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("corrupt"));
    assert!(e.contains("byte ") && e.contains("--salvage"), "{e}");
    let r = read_recording(&path, ReadMode::Salvage).expect("salvaged");
    let frames = frames_of(&written);
    assert!(!r.frames.is_empty() && r.frames.len() < frames.len());
    assert!(r.frames.iter().zip(&frames).all(|(a, b)| same_frame(a, b)));
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_chunk_that_claims_a_huge_size_is_refused_not_allocated() {
    let path = temp("huge");
    write(&path, &entries(600));
    let mut bytes = std::fs::read(&path).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    // The chunk record: opcode, length, then start and end times, then the size.
    let at = summary.chunk_indexes[0].chunk_start_offset as usize + 9 + 16;
    bytes[at..at + 8].copy_from_slice(&(u64::MAX / 3).to_le_bytes());
    std::fs::write(&path, &bytes).expect("written");
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("hostile"));
    assert!(e.contains("claims") && e.lines().count() == 1, "{e}");
    std::fs::remove_file(&path).ok();
}

/// fuzz/corpus/mcap/crash-attachment-past-its-record: an attachment whose fields
/// leave no room for its CRC made `mcap`'s parser slice out of bounds (a panic); an
/// attachment that fits still passes.
#[test]
fn an_attachment_running_past_its_record_is_refused_not_a_panic() {
    let path = temp("attachment");
    // Magic, opcode 0x09, the body's length, then two times, an empty name and media
    // type, a data length of 0, and 1 byte where the CRC needs 4: mcap's parser reads
    // the fields, then sliced body[32..29].
    let mut bytes = mcap::MAGIC.to_vec();
    let mut body = vec![0u8; 16 + 4 + 4 + 8];
    body.push(b'r');
    bytes.push(0x09);
    bytes.extend((body.len() as u64).to_le_bytes());
    bytes.extend(&body);
    std::fs::write(&path, &bytes).expect("written");
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("cut short"));
    assert!(
        e.contains("byte 8: bad record: an attachment's fields run past its 33 bytes")
            && e.lines().count() == 1,
        "{e}"
    );
    // Salvaged, nothing comes before it: not a recording either.
    let e = message(read_recording(&path, ReadMode::Salvage).expect_err("nothing kept"));
    assert!(e.lines().count() == 1, "{e}");
    // A whole attachment in a foreign file reads past it, to the missing metadata.
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).expect("created"),
    ))
    .expect("writer");
    w.attach(&mcap::Attachment {
        log_time: 1,
        create_time: 2,
        name: "calibration.toml".into(),
        media_type: "text/plain".into(),
        data: std::borrow::Cow::Borrowed(b"[gyro]\n"),
    })
    .expect("attached");
    w.finish().expect("finished");
    drop(w);
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("foreign"));
    assert!(e.contains("not an odocab recording"), "{e}");
    std::fs::remove_file(&path).ok();
}

#[test]
fn empty_and_foreign_files_are_refused_in_one_line() {
    let path = temp("empty");
    std::fs::write(&path, b"").expect("written");
    let e = message(read_recording(&path, ReadMode::Salvage).expect_err("empty"));
    assert!(e.contains("empty file"), "{e}");
    std::fs::write(&path, b"time_s,enc_rl\n0,1\n").expect("written");
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("csv"));
    assert!(e.contains("not an MCAP file"), "{e}");
    // An MCAP file that is not ours.
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).expect("created"),
    ))
    .expect("writer");
    w.finish().expect("finished");
    drop(w);
    let e = message(read_recording(&path, ReadMode::Strict).expect_err("foreign"));
    assert!(e.contains("not an odocab recording"), "{e}");
    let missing = temp("missing-never-written");
    let e = message(read_recording(&missing, ReadMode::Strict).expect_err("missing"));
    assert!(e.contains("No such file"), "{e}");
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_recording_still_open_is_readable_up_to_its_last_chunk() {
    let path = temp("open");
    let (sender, handle) =
        create_recording(&path, &header(), WriteOptions::default()).expect("created");
    let written = entries(2000);
    for e in &written {
        sender.push(*e);
    }
    // 4 s of log time in 1 s chunks: the first three are closed and on disk.
    let mut r = None;
    for _ in 0..200 {
        std::thread::sleep(std::time::Duration::from_millis(20));
        if let Ok(rec) = read_recording(&path, ReadMode::Salvage) {
            if rec.frames.len() >= 1500 {
                r = Some(rec);
                break;
            }
        }
    }
    let r = r.expect("three seconds readable while the recording is open");
    assert!(r.damage.is_some());
    let frames = frames_of(&written);
    assert!(r.frames.iter().zip(&frames).all(|(a, b)| same_frame(a, b)));
    drop(sender);
    handle.finish().expect("finished");
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_full_disk_is_an_error_not_a_panic() {
    // Refused at once (the header does not fit), or when the queue's entries are written.
    let e = match create_recording(Path::new("/dev/full"), &header(), WriteOptions::default()) {
        Err(e) => message(e),
        Ok((sender, handle)) => {
            for e in entries(3000) {
                sender.push(e);
            }
            drop(sender);
            message(handle.finish().expect_err("no space"))
        }
    };
    assert!(e.contains("/dev/full") && e.contains("No space"), "{e}");
}

#[test]
fn what_the_queue_cannot_take_is_counted() {
    let path = temp("lossy");
    let options = WriteOptions {
        queue: 4,
        ..WriteOptions::default()
    };
    let (sender, handle) = create_recording(&path, &header(), options).expect("created");
    let written = entries(20_000);
    let frames = frames_of(&written).len() as u64;
    for e in &written {
        sender.push(*e);
    }
    drop(sender);
    let summary = handle.finish().expect("finished");
    let r = read_recording(&path, ReadMode::Strict).expect("read");
    // Every frame is either in the file or counted as dropped (with the other entries).
    assert!(r.frames.len() as u64 + summary.dropped >= frames);
    assert!(summary.dropped <= written.len() as u64);
    std::fs::remove_file(&path).ok();
}
