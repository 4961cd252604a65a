//! CAN logs: candump's formats, DBC signals (Intel and Motorola bits, signedness,
//! factor and offset, multiplexing) on closed-form vectors, and a candump log read as
//! a run through a CAN mapping. cantools checks the same decoding independently
//! (scripts/cantools/check.sh).

mod common;

use common::TempDir;
use odocab_log::can::bits::{sign_extend, Layout};
use odocab_log::can::candump::{format_frame, parse_line, CandumpReader};
use odocab_log::can::dbc::Dbc;
use odocab_log::can::CanFrame;
use odocab_log::run_csv::{read_run, Mapping, ReadOptions};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/can")
        .join(name)
}

fn frames(path: &Path) -> Vec<(u64, CanFrame)> {
    let mut r = CandumpReader::open(path).expect("open");
    let mut out = Vec::new();
    while let Some(f) = r.next_frame().expect("frame") {
        out.push((r.line(), f));
    }
    out
}

/// Every decoded signal of a log: (line, MESSAGE.SIGNAL, raw, physical).
fn decoded(dbc: &Dbc, log: &Path) -> Vec<(u64, String, i128, f64)> {
    let mut out = Vec::new();
    for (line, f) in frames(log) {
        if f.remote {
            continue;
        }
        if let Some(mi) = dbc.message_of(f.id, f.extended) {
            let m = &dbc.messages()[mi];
            m.decode(f.data(), |_, s, v| {
                out.push((line, format!("{}.{}", m.name, s.name), v.raw, v.physical))
            });
        }
    }
    out
}

#[test]
fn intel_and_motorola_bits_on_closed_forms() {
    let d = [0x78, 0x56, 0x34, 0x12, 0, 0, 0, 0];
    let intel = |start, size| {
        Layout {
            start,
            size,
            little_endian: true,
        }
        .extract(&d)
    };
    let motorola = |start, size| {
        Layout {
            start,
            size,
            little_endian: false,
        }
        .extract(&d)
    };
    assert_eq!(intel(0, 32), Some(0x1234_5678));
    assert_eq!(intel(4, 12), Some(0x567));
    assert_eq!(intel(60, 4), Some(0));
    assert_eq!(intel(61, 4), None); // past the 8 bytes
    assert_eq!(motorola(7, 32), Some(0x7856_3412));
    // Bits 7…0 of byte 0, then 7…4 of byte 1.
    assert_eq!(motorola(7, 12), Some(0x785));
    // From bit 3 of byte 0 down, then byte 1 whole: 0x8 then 0x56.
    assert_eq!(motorola(3, 12), Some(0x856));
    // Bits 4, 3, 2 of 0x78: 1, 1, 0.
    assert_eq!(motorola(4, 3), Some(0b110));
    // Bit 0 of byte 0 (0x78: 0), then bit 7 of byte 1 (0x56: 0) and bit 6 (1).
    assert_eq!(motorola(0, 3), Some(0b001));
    assert_eq!(motorola(62, 16), None); // runs past byte 7
    assert_eq!(sign_extend(0xFFF, 12), -1);
    assert_eq!(sign_extend(0x800, 12), -2048);
    assert_eq!(sign_extend(0x7FF, 12), 2047);
    assert_eq!(sign_extend(u64::MAX, 64), -1);
}

proptest! {
    /// Writing a value then reading it gives it back, and leaves every other bit as it was.
    #[test]
    fn insert_then_extract_round_trips(
        start in 0u32..64, size in 1u32..=64, little_endian: bool,
        raw: u64, bytes: [u8; 8],
    ) {
        let l = Layout { start, size, little_endian };
        prop_assume!(l.fits(8));
        let mut d = bytes;
        prop_assert!(l.insert(&mut d, raw));
        let mask = if size == 64 { u64::MAX } else { (1 << size) - 1 };
        prop_assert_eq!(l.extract(&d), Some(raw & mask));
        // The other bits: clear the signal's in both and compare.
        let (mut a, mut b) = (bytes, d);
        l.insert(&mut a, 0);
        l.insert(&mut b, 0);
        prop_assert_eq!(a, b);
    }
}

#[test]
fn log_form_classic_fd_extended_remote_and_error_frames() {
    let f = parse_line("(1700000000.123456) can0 123#DEADBEEF")
        .unwrap()
        .unwrap();
    assert_eq!(f.time_ns, Some(1_700_000_000_123_456_000));
    assert_eq!(
        (f.id, f.extended, f.remote, f.fd_flags),
        (0x123, false, false, None)
    );
    assert_eq!(f.data(), [0xDE, 0xAD, 0xBE, 0xEF]);
    let fd = parse_line("(1.5) can1 123##1DEADBEEF").unwrap().unwrap();
    assert_eq!(
        (fd.time_ns, fd.fd_flags, fd.len),
        (Some(1_500_000_000), Some(1), 4)
    );
    let ext = parse_line("(0.000001) can0 1ABCDEF0#00").unwrap().unwrap();
    assert_eq!(
        (ext.id, ext.extended, ext.time_ns),
        (0x1ABC_DEF0, true, Some(1000))
    );
    let r = parse_line("(0.0) can0 7FF#R").unwrap().unwrap();
    assert!(r.remote && r.len == 0);
    let err = parse_line("(0.0) can0 20000080#0000000000000000")
        .unwrap()
        .unwrap();
    assert!(err.error && err.id == 0x80);
    assert_eq!(parse_line("   ").unwrap(), None);
    // Written back as candump -l writes it.
    for line in [
        "(1700000000.123456) can0 123#DEADBEEF",
        "(1.500000) can1 123##1DEADBEEF",
        "(0.000001) can0 1ABCDEF0#00",
        "(0.000000) can0 7FF#R",
        "(0.000000) can0 20000080#0000000000000000",
    ] {
        assert_eq!(
            format_frame(
                &parse_line(line).unwrap().unwrap(),
                line.split(' ').nth(1).unwrap()
            ),
            line
        );
    }
}

#[test]
fn ascii_form_gives_the_frames_of_the_log_form() {
    let log = frames(&data("mixed.log"));
    let ascii = frames(&data("ascii.log"));
    let pick: Vec<CanFrame> = [1, 2, 5, 7].iter().map(|l| log[l - 1].1).collect();
    assert_eq!(ascii.iter().map(|(_, f)| *f).collect::<Vec<_>>(), pick);
    let untimed = frames(&data("untimed.log"));
    assert_eq!(untimed.len(), 2);
    assert!(untimed.iter().all(|(_, f)| f.time_ns.is_none()));
    assert_eq!(untimed[0].1.data(), log[0].1.data());
}

#[test]
fn malformed_lines_are_refused_naming_file_and_line() {
    let dir = TempDir::new("can-bad");
    for (text, line, wanted) in [
        ("(0.0) can0 12#00\n", 1, "3 hex digits (standard) or 8"),
        ("(0.0) can0 800#00\n", 1, "at most 7FF"),
        ("(0.0) can0 123#001122334455667788\n", 1, "at most 8"),
        (
            "(0.0) can0 123##1001122334455667788\n",
            1,
            "CAN FD frame has 0",
        ),
        ("(0.0) can0 123##\n", 1, "flags nibble"),
        ("(0.0) can0 123#0G\n", 1, "pairs of hex digits"),
        ("(0.0) can0 123#00 extra\n", 1, "after the frame"),
        (
            "(1.0) can0 123#00\n(0.5) can0 123#00\n",
            2,
            "time goes backwards",
        ),
        ("(x) can0 123#00\n", 1, "not a timestamp"),
        ("(1.0)\n", 1, "no interface"),
        ("(1.0) can0 123#00\ncan0 123 [1] 00\n", 2, "no timestamp"),
        ("can0 123 [2] 00\n", 1, "[2] but 1 data bytes"),
        ("can0 123 [9] 00\n", 1, "frame length"),
    ] {
        let p = dir.write("bad.log", text);
        let mut r = CandumpReader::open(&p).unwrap();
        let e = loop {
            match r.next_frame() {
                Ok(Some(_)) => continue,
                Ok(None) => panic!("{text:?} accepted"),
                Err(e) => break e.to_string(),
            }
        };
        let at = format!("{}:{line}: ", p.display());
        assert!(e.starts_with(&at) && e.contains(wanted), "{text:?}: {e}");
        assert!(!e.contains('\n'));
    }
}

#[test]
fn dbc_signals_decode_to_their_closed_forms() {
    let dbc = Dbc::from_file(data("mixed.dbc")).unwrap();
    let got = decoded(&dbc, &data("mixed.log"));
    let physical = |line: u64, name: &str| {
        got.iter()
            .find(|(l, n, _, _)| *l == line && n == name)
            .map(|(_, _, _, p)| *p)
    };
    // ENGINE 10 27 0F 7F 0A 5B: Rpm 0x2710 · 0.25, Temp 15 − 40, Torque (Motorola,
    // signed 12 bits from bit 31) 0x7F0 · 0.5, Flags the high nibble of byte 5.
    assert_eq!(physical(1, "ENGINE.Rpm"), Some(2500.0));
    assert_eq!(physical(1, "ENGINE.Temp"), Some(-25.0));
    assert_eq!(physical(1, "ENGINE.Torque"), Some(1016.0));
    assert_eq!(physical(1, "ENGINE.Flags"), Some(5.0));
    // FF FF 80 FF 80 F0: the extremes, −128 − 40 and 0xFF8 = −8 · 0.5.
    assert_eq!(physical(9, "ENGINE.Rpm"), Some(16383.75));
    assert_eq!(physical(9, "ENGINE.Temp"), Some(-168.0));
    assert_eq!(physical(9, "ENGINE.Torque"), Some(-4.0));
    assert_eq!(physical(9, "ENGINE.Flags"), Some(15.0));
    // Multiplexed: page 0 has A (0xFDE8 = −536 · 0.01), page 1 B (100 · 0.1 + 5) and C
    // (Motorola byte 3), page 2 none of them; Common on every page.
    assert_eq!(physical(2, "MUXED.A"), Some(-536.0 * 0.01));
    assert_eq!(physical(2, "MUXED.B"), None);
    assert_eq!(physical(2, "MUXED.Common"), Some(170.0));
    assert_eq!(physical(3, "MUXED.B"), Some(15.0));
    assert_eq!(physical(3, "MUXED.C"), Some(60.0));
    assert_eq!(physical(3, "MUXED.A"), None);
    let page2: Vec<&str> = got
        .iter()
        .filter(|g| g.0 == 4)
        .map(|g| g.1.as_str())
        .collect();
    assert_eq!(page2, ["MUXED.Page", "MUXED.Common"]);
    // A 64-bit Motorola counter on an extended id, exact as an integer.
    let big = got.iter().find(|g| g.1 == "EXT.Big").unwrap();
    assert_eq!(big.2, 0xFEDC_BA98_7654_3210);
    // A CAN FD frame's bytes 12…15, Intel, signed: 0xFFFF0F0C = −61684 · 0.001.
    assert_eq!(physical(6, "FD_MSG.Far"), Some(-61684.0 * 0.001));
    assert_eq!(physical(6, "FD_MSG.Near"), Some(1.0));
    // The remote frame, the unknown id: nothing.
    assert!(got.iter().all(|g| g.0 != 7 && g.0 != 8));
}

#[test]
fn dbc_errors_name_the_signal() {
    let dir = TempDir::new("dbc-bad");
    let head = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: A\n\n";
    let p = dir.write(
        "out.dbc",
        &format!("{head}BO_ 1 M: 2 A\n SG_ S : 8|16@1+ (1,0) [0|0] \"\" A\n"),
    );
    let e = Dbc::from_file(&p).unwrap_err().to_string();
    assert!(
        e.contains("signal S of message M") && e.contains("leave its 2 bytes"),
        "{e}"
    );
    let p = dir.write("junk.dbc", "this is not a dbc");
    let e = Dbc::from_file(&p).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: not a DBC file", p.display())),
        "{e}"
    );
    let p = dir.write(
        "zero.dbc",
        &format!("{head}BO_ 1 M: 2 A\n SG_ S : 0|16@1+ (0,0) [0|0] \"\" A\n"),
    );
    assert!(Dbc::from_file(&p)
        .unwrap_err()
        .to_string()
        .contains("the factor not 0"));
}

#[test]
fn encoding_then_decoding_gives_the_values_back() {
    let dbc = Dbc::from_file(data("mixed.dbc")).unwrap();
    let m = &dbc.messages()[dbc.message_of(0x123, false).unwrap()];
    let idx = |n: &str| m.signal(n).unwrap();
    let f = m
        .encode(
            Some(5),
            &[
                (idx("Rpm"), 2500.0),
                (idx("Temp"), -25.0),
                (idx("Torque"), 1016.0),
                (idx("Flags"), 5.0),
            ],
        )
        .unwrap();
    assert_eq!(f.data(), [0x10, 0x27, 0x0F, 0x7F, 0x00, 0x50, 0x00, 0x00]);
    let e = m.encode(None, &[(idx("Temp"), 100.0)]).unwrap_err();
    assert!(e.contains("outside its range"), "{e}");
}

/// fuzz/corpus/dbc_decode/crash-u64-above-2p63: an unsigned 64-bit signal's raw
/// value of 2⁶³ or more went through i64 and saturated to 2⁶³ − 1.
#[test]
fn a_64_bit_unsigned_signal_encodes_above_2_63_and_refuses_2_64() {
    let dbc = Dbc::from_file(data("mixed.dbc")).unwrap();
    let m = dbc.messages().iter().find(|m| m.name == "EXT").unwrap();
    let big = m.signal("Big").unwrap();
    // 0xF55B_0000_0000_0000, a multiple of 2¹¹: exact in f64.
    let raw: u64 = 0xF55B_0000_0000_0000;
    let f = m.encode(None, &[(big, raw as f64)]).unwrap();
    assert_eq!(f.data(), [0xF5, 0x5B, 0, 0, 0, 0, 0, 0]);
    let back = m.signals[big].decode(f.data()).unwrap();
    assert_eq!(back.raw, i128::from(raw));
    assert_eq!(m.signals[big].raw_of(2f64.powi(63)), Ok(1 << 63));
    // 2⁶⁴ is one past the range (2⁶⁴ − 1 rounds to it in f64): refused, not saturated.
    let e = m.encode(None, &[(big, 2f64.powi(64))]).unwrap_err();
    assert!(e.contains("outside its range"), "{e}");
}

#[test]
fn a_candump_log_reads_as_a_run_through_a_can_mapping() {
    let mapping = Mapping::from_file(data("run.toml")).unwrap();
    let run = read_run(data("run.log"), Some(&mapping), &ReadOptions::default()).unwrap();
    let s = &run.samples;
    assert_eq!(s.len(), 3, "one sample per instant with a mapped signal");
    assert_eq!([s[0].time_s, s[1].time_s, s[2].time_s], [0.0, 0.002, 0.004]);
    // fl wraps its 32 bits by +5 counts; rl counts on.
    assert_eq!(
        [s[0].wheels[0], s[1].wheels[0]],
        [4294967294.0, 4294967299.0]
    );
    assert_eq!([s[0].wheels[3], s[1].wheels[3]], [10.0, 20.0]);
    assert!(s[2].wheels[0].is_nan() && s[0].wheels[1].is_nan());
    // 0x05F5E100 = 10⁸ and 0xFD050F80 = −5·10⁷ (Motorola, signed) nrad.
    assert!(
        (s[0].steer - 0.1).abs() < 1e-15 && (s[1].steer + 0.05).abs() < 1e-15,
        "{} {}",
        s[0].steer,
        s[1].steer
    );
    // 0x4A817C80 = 1.25·10⁹ · 2 nV (Intel).
    assert!((s[0].gyro - 2.5).abs() < 1e-15 && s[1].gyro.is_nan());
    // 0x1DCD6500 = 5·10⁸ · 2 nrad on the 29-bit id.
    assert!((s[2].compass_rad - 1.0).abs() < 1e-15 && s[0].compass_rad.is_nan());
    assert!(run.signals.compass);
}

#[test]
fn can_mapping_errors_name_the_key() {
    let dir = TempDir::new("can-map");
    let sim = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/can/sim.dbc");
    let map = |body: &str| {
        let text = format!("dbc = {:?}\n{body}", sim.display().to_string());
        let p = dir.write("m.toml", &text);
        Mapping::from_file(&p).map(|_| ()).unwrap_err().to_string()
    };
    let e = map("[wheels.fl]\ncounts = \"WHEEL_COUNTS.Nope\"\n");
    assert!(
        e.contains("wheels.fl.counts: message WHEEL_COUNTS has no signal \"Nope\""),
        "{e}"
    );
    let e = map("[wheels.fl]\ncounts = \"Wheel\"\n");
    assert!(e.contains("several messages"), "{e}");
    let e = map("");
    assert!(e.contains("maps no signal"), "{e}");
    let e = map("[steer]\nangle = \"SteerAngle\"\nbogus = 1\n");
    assert!(e.contains("m.toml:") && e.contains("bogus"), "{e}");
    // An empty DBC name (found by the mapping_toml fuzz target: its error was empty).
    let p = dir.write("empty.toml", "dbc = \"\"\n");
    let e = Mapping::from_file(&p).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("empty.toml: dbc: names no file"), "{e}");
    // A DBC name with a newline (the same target): the path it names is shown quoted.
    let p = dir.write("newline.toml", "dbc = \"Y\\n \"\n");
    let e = Mapping::from_file(&p).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("Y\\n \"") && !e.contains('\n'), "{e}");
    // Time going backwards in the log, with the log's file and line.
    let m = Mapping::from_file(data("run.toml")).unwrap();
    let log = dir.write(
        "back.log",
        "(1.0) can0 110#00000000\n(0.5) can0 110#00000000\n",
    );
    let e = read_run(&log, Some(&m), &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{}:2: ", log.display())) && e.contains("backwards"),
        "{e}"
    );
}
