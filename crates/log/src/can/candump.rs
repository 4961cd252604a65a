//! candump's text formats, one frame a line: the log form (`candump -l`),
//! `(1700000000.123456) can0 123#DEADBEEF`, CAN FD `123##1DEADBEEF` (a flags nibble
//! after `##`), remote `123#R`, extended ids in 8 digits; and the ASCII form,
//! `can0  123   [4]  DE AD BE EF`, with or without a leading `(1700000000.123456)`.

use crate::can::CanFrame;
use crate::error::{LogError, Result};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// Lengths a CAN FD frame may have.
const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];
/// CAN_ERR_FLAG of linux/can.h: an error frame's id carries it.
const ERROR_FLAG: u32 = 0x2000_0000;

/// One line parsed: `Ok(None)` for a blank line.
pub fn parse_line(line: &str) -> std::result::Result<Option<CanFrame>, String> {
    let mut tokens = line.split_ascii_whitespace().peekable();
    let Some(first) = tokens.peek() else {
        return Ok(None);
    };
    let time_ns = if first.starts_with('(') {
        let t = tokens.next().unwrap_or_default();
        Some(timestamp(t)?)
    } else {
        None
    };
    let _interface = tokens
        .next()
        .ok_or("a timestamp and no interface: expected `(TIME) can0 123#DATA`")?;
    let frame_token = tokens
        .next()
        .ok_or("no frame after the interface: expected `123#DATA` or `123  [N]  DATA`")?;
    let mut frame = if frame_token.contains('#') {
        log_frame(frame_token)?
    } else {
        ascii_frame(frame_token, &mut tokens)?
    };
    if let Some(extra) = tokens.next() {
        return Err(format!("unexpected {extra:?} after the frame"));
    }
    frame.time_ns = time_ns;
    Ok(Some(frame))
}

/// `(SECONDS.FRACTION)` to nanoseconds, exactly.
fn timestamp(t: &str) -> std::result::Result<i128, String> {
    let bad = || format!("{t:?} is not a timestamp (SECONDS.FRACTION in parentheses)");
    let inner = t
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(bad)?;
    let (secs, frac) = inner.split_once('.').unwrap_or((inner, ""));
    let digits = |s: &str| !s.is_empty() && s.len() <= 18 && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(secs) || frac.len() > 9 || !(frac.is_empty() || digits(frac)) {
        return Err(bad());
    }
    let secs: i128 = secs.parse().map_err(|_| bad())?;
    let frac_ns: i128 = if frac.is_empty() {
        0
    } else {
        frac.parse::<i128>().map_err(|_| bad())? * 10i128.pow(9 - frac.len() as u32)
    };
    Ok(secs * 1_000_000_000 + frac_ns)
}

/// An id of 3 hex digits (standard, up to 0x7FF) or 8 (extended, up to 0x1FFFFFFF,
/// or an error frame's with CAN_ERR_FLAG), as a frame of that id with no data yet: both
/// forms start from it and fill in its length, bytes and kind.
fn frame_of_id(t: &str) -> std::result::Result<CanFrame, String> {
    let v = (t.bytes().all(|b| b.is_ascii_hexdigit()) && !t.is_empty() && t.len() <= 8)
        .then(|| u32::from_str_radix(t, 16).ok())
        .flatten()
        .ok_or_else(|| format!("{t:?} is not a CAN id (3 or 8 hex digits)"))?;
    let (id, extended, error) = match t.len() {
        3 if v <= 0x7FF => (v, false, false),
        8 if v & ERROR_FLAG != 0 && v & !(ERROR_FLAG | 0x1FFF_FFFF) == 0 => {
            (v & 0x1FFF_FFFF, false, true)
        }
        8 if v <= 0x1FFF_FFFF => (v, true, false),
        3 => return Err(format!("{t:?}: a standard id is at most 7FF")),
        8 => return Err(format!("{t:?}: an extended id is at most 1FFFFFFF")),
        _ => {
            return Err(format!(
                "{t:?}: an id has 3 hex digits (standard) or 8 (extended)"
            ))
        }
    };
    Ok(CanFrame {
        time_ns: None,
        id,
        extended,
        remote: false,
        error,
        fd_flags: None,
        len: 0,
        data: [0; 64],
    })
}

fn hex_bytes(t: &str, data: &mut [u8; 64]) -> std::result::Result<usize, String> {
    if t.len() % 2 != 0 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(format!("{t:?} is not data (pairs of hex digits)"));
    }
    let n = t.len() / 2;
    if n > 64 {
        return Err(format!("{n} data bytes: a frame has at most 64"));
    }
    for (i, d) in data.iter_mut().enumerate().take(n) {
        *d = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).map_err(|e| e.to_string())?;
    }
    Ok(n)
}

fn log_frame(t: &str) -> std::result::Result<CanFrame, String> {
    let (id_text, rest) = t.split_once('#').unwrap_or((t, ""));
    let mut frame = frame_of_id(id_text)?;
    if let Some(fd) = rest.strip_prefix('#') {
        let mut chars = fd.chars();
        let flags = chars
            .next()
            .and_then(|c| c.to_digit(16))
            .ok_or_else(|| format!("{t:?}: CAN FD `##` needs its flags nibble (0 … F) first"))?;
        let n = hex_bytes(chars.as_str(), &mut frame.data)?;
        if !FD_LENGTHS.contains(&n) {
            return Err(format!(
                "{n} data bytes: a CAN FD frame has 0 … 8, 12, 16, 20, 24, 32, 48 or 64"
            ));
        }
        frame.fd_flags = Some(flags as u8);
        frame.len = n as u8;
    } else if let Some(r) = rest.strip_prefix(['R', 'r']) {
        frame.remote = true;
        frame.len = match r {
            "" => 0,
            d if d.len() == 1 && d.as_bytes()[0].is_ascii_digit() && d != "9" => {
                d.parse().unwrap_or(0)
            }
            _ => {
                return Err(format!(
                    "{t:?}: a remote frame is `ID#R` or `ID#R` and its length 0 … 8"
                ))
            }
        };
    } else {
        let n = hex_bytes(rest, &mut frame.data)?;
        if n > 8 {
            return Err(format!(
                "{n} data bytes: a classic frame has at most 8 (CAN FD is written `ID##FLAGS DATA`)"
            ));
        }
        frame.len = n as u8;
    }
    Ok(frame)
}

fn ascii_frame<'a>(
    id_text: &str,
    tokens: &mut impl Iterator<Item = &'a str>,
) -> std::result::Result<CanFrame, String> {
    let mut frame = frame_of_id(id_text)?;
    let len_token = tokens
        .next()
        .ok_or_else(|| format!("no length after id {id_text}: expected `[N]`"))?;
    let n: usize = len_token
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .and_then(|t| t.parse().ok())
        .filter(|n| FD_LENGTHS.contains(n))
        .ok_or_else(|| {
            format!("{len_token:?} is not a frame length `[N]` (0 … 8, or a CAN FD length)")
        })?;
    frame.fd_flags = (n > 8).then_some(0);
    frame.len = n as u8;
    let mut rest: Vec<&str> = Vec::with_capacity(n);
    for t in tokens.by_ref() {
        if rest.len() == n && !(rest.is_empty() && t == "remote") {
            return Err(format!("unexpected {t:?} after the frame's {n} bytes"));
        }
        if t == "remote" && rest.is_empty() {
            if tokens.next() != Some("request") {
                return Err("`remote` without `request`".into());
            }
            if n > 8 {
                return Err(format!("a remote frame of {n} bytes: it has at most 8"));
            }
            frame.fd_flags = None;
            frame.remote = true;
            return Ok(frame);
        }
        rest.push(t);
    }
    if rest.len() != n {
        return Err(format!("[{n}] but {} data bytes", rest.len()));
    }
    for (d, t) in frame.data.iter_mut().zip(&rest) {
        if t.len() != 2 {
            return Err(format!("{t:?} is not a data byte (two hex digits)"));
        }
        *d = u8::from_str_radix(t, 16)
            .map_err(|_| format!("{t:?} is not a data byte (two hex digits)"))?;
    }
    Ok(frame)
}

/// A candump file read line by line.
pub struct CandumpReader {
    path: PathBuf,
    lines: std::io::Lines<BufReader<std::fs::File>>,
    line: u64,
    last: Option<(i128, u64)>,
    /// The first line without a timestamp.
    untimed: Option<u64>,
}

impl CandumpReader {
    /// Opens `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<CandumpReader> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(CandumpReader {
            path: path.to_path_buf(),
            lines: BufReader::with_capacity(1 << 16, file).lines(),
            line: 0,
            last: None,
            untimed: None,
        })
    }

    /// The line of the frame last returned.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// An error at the current line.
    pub fn line_err(&self, line: u64, message: impl Into<String>) -> LogError {
        LogError::Line {
            path: self.path.clone(),
            line,
            message: message.into(),
        }
    }

    /// The next frame (`Ok(None)` at the end); a malformed line, a line without a
    /// timestamp after one with, or a time before the previous line's is refused.
    pub fn next_frame(&mut self) -> Result<Option<CanFrame>> {
        loop {
            let Some(text) = self.lines.next() else {
                return Ok(None);
            };
            self.line += 1;
            let text = text.map_err(|e| match e.kind() {
                std::io::ErrorKind::InvalidData => self.line_err(self.line, "not valid UTF-8"),
                _ => LogError::Io {
                    path: self.path.clone(),
                    source: e,
                },
            })?;
            let Some(frame) = parse_line(&text).map_err(|m| self.line_err(self.line, m))? else {
                continue;
            };
            match (frame.time_ns, self.last, self.untimed) {
                (Some(t), Some((pt, pl)), _) if t < pt => {
                    return Err(self.line_err(
                        self.line,
                        format!(
                            "time {} s is before {} s of line {pl}: time goes backwards",
                            seconds(t),
                            seconds(pt)
                        ),
                    ))
                }
                (None, Some((_, pl)), _) => {
                    return Err(
                        self.line_err(self.line, format!("no timestamp, but line {pl} had one"))
                    )
                }
                (Some(_), _, Some(ul)) => {
                    return Err(
                        self.line_err(self.line, format!("a timestamp, but line {ul} had none"))
                    )
                }
                (Some(t), _, _) => self.last = Some((t, self.line)),
                (None, _, _) => self.untimed = self.untimed.or(Some(self.line)),
            }
            return Ok(Some(frame));
        }
    }
}

/// `(1700000000.123456)` of a time in ns, as candump writes it (to the µs when that
/// is exact, else to the ns).
pub fn format_time(ns: i128) -> String {
    let (s, f) = (ns.div_euclid(1_000_000_000), ns.rem_euclid(1_000_000_000));
    if f % 1000 == 0 {
        format!("({s}.{:06})", f / 1000)
    } else {
        format!("({s}.{f:09})")
    }
}

fn seconds(ns: i128) -> String {
    format_time(ns).trim_matches(['(', ')']).to_string()
}

/// One frame in the log form, without the newline.
pub fn format_frame(frame: &CanFrame, interface: &str) -> String {
    let mut s = String::with_capacity(48);
    if let Some(t) = frame.time_ns {
        s.push_str(&format_time(t));
        s.push(' ');
    }
    s.push_str(interface);
    s.push(' ');
    if frame.error {
        s.push_str(&format!("{:08X}", frame.id | ERROR_FLAG));
    } else if frame.extended {
        s.push_str(&format!("{:08X}", frame.id));
    } else {
        s.push_str(&format!("{:03X}", frame.id));
    }
    s.push('#');
    if frame.remote {
        s.push('R');
        if frame.len > 0 {
            s.push_str(&frame.len.to_string());
        }
        return s;
    }
    if let Some(flags) = frame.fd_flags {
        s.push_str(&format!("#{flags:X}"));
    }
    for b in frame.data() {
        s.push_str(&format!("{b:02X}"));
    }
    s
}

/// Writes frames in the log form to `path`, one a line.
pub fn write_candump(path: impl AsRef<Path>, interface: &str, frames: &[CanFrame]) -> Result<()> {
    let path = path.as_ref();
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    for f in frames {
        writeln!(w, "{}", format_frame(f, interface)).map_err(io)?;
    }
    w.into_inner()
        .map_err(|e| io(e.into_error()))?
        .sync_all()
        .map_err(io)
}
