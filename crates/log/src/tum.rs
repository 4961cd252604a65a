//! Planar trajectories in the TUM format, as evo reads them (`evo_ape tum truth.txt
//! ekf.txt --align`): one line per pose, `timestamp tx ty tz qx qy qz qw` (s, m, the
//! unit quaternion of the heading), separated by single spaces, after one `#` comment
//! line.
//!
//! The writer puts z = 0 and the yaw quaternion (0, 0, sin θ/2, cos θ/2), every number
//! in Rust's shortest form that reads back to the same `f64`, so evo sees exactly the
//! samples odocab computed its figures on. The reader takes any TUM file of a planar
//! trajectory (runs of spaces or tabs, `#` comments and blank lines skipped) and refuses,
//! with the file and the line, what is not one: a wrong number of columns, a value that
//! is not a finite number, a time that does not increase, a quaternion that is not a
//! unit one or tilts the plane, a z off the plane. The heading is unwrapped as it is
//! read (each θ the one of its 2π-family nearest the previous), as [`Pose2`] keeps turns.
//!
//! Format: `docs/formats.md` ("TUM trajectories").

use crate::error::{LogError, Result};
use crate::foxglove_msgs::yaw_quaternion;
use odocab_model::Pose2;
use std::f64::consts::{PI, TAU};
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// The comment line the writer starts with (evo skips lines starting with `#`).
pub const HEADER: &str = "# timestamp tx ty tz qx qy qz qw (s, m, unit quaternion; odocab)";

/// How far a quaternion's norm may be from 1: numpy's `allclose`, as evo checks.
const UNIT_TOLERANCE: f64 = 1e-5;
/// How large a quaternion's x or y may be and the pose still planar (a tilt of ~4e-5 rad).
const PLANAR_TOLERANCE: f64 = 2e-5;
/// How far off z = 0 a position may be, m.
const Z_TOLERANCE_M: f64 = 1e-6;

/// Writes `poses` (time in s, the planar pose) to `path`, created or truncated. Refuses,
/// before creating the file, a value that is not finite or a time that does not
/// increase strictly (evo would refuse the file).
pub fn write_tum(path: &Path, poses: &[(f64, Pose2)]) -> Result<()> {
    check_poses(path, poses)?;
    let file = File::create(path).map_err(|e| io_error(path, e))?;
    write_lines(BufWriter::new(file), poses).map_err(|e| io_error(path, e))
}

fn check_poses(path: &Path, poses: &[(f64, Pose2)]) -> Result<()> {
    let refuse = |i: usize, message: String| LogError::File {
        path: path.to_path_buf(),
        message: format!("pose {i}: {message}"),
    };
    let mut previous: Option<f64> = None;
    for (i, &(t, p)) in poses.iter().enumerate() {
        if ![t, p.x, p.y, p.theta].iter().all(|v| v.is_finite()) {
            return Err(refuse(i, format!("not finite: t = {t}, {p:?}")));
        }
        if let Some(before) = previous.filter(|&before| t <= before) {
            return Err(refuse(
                i,
                format!("time {t} s after {before} s (it must increase)"),
            ));
        }
        previous = Some(t);
    }
    Ok(())
}

fn write_lines<W: Write>(mut out: BufWriter<W>, poses: &[(f64, Pose2)]) -> io::Result<()> {
    writeln!(out, "{HEADER}")?;
    for &(t, p) in poses {
        let q = yaw_quaternion(p.theta);
        // `{:?}` of an f64 is its shortest round-trip form, with an exponent for the very
        // small and large (`{}` would spell 1e-300 with 300 zeros).
        writeln!(
            out,
            "{t:?} {:?} {:?} 0 {:?} {:?} {:?} {:?}",
            p.x, p.y, q.x, q.y, q.z, q.w
        )?;
    }
    // A full disk is reported here at the latest, not lost in the BufWriter's drop.
    out.flush()?;
    out.into_inner().map_err(|e| e.into_error())?.flush()
}

/// Reads a planar TUM trajectory: (time in s, pose) per line, in the file's order.
pub fn read_tum(path: &Path) -> Result<Vec<(f64, Pose2)>> {
    let file = File::open(path).map_err(|e| io_error(path, e))?;
    let mut poses: Vec<(f64, Pose2)> = Vec::new();
    for (index, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| io_error(path, e))?;
        let number = index as u64 + 1;
        let text = line.trim();
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let previous = poses.last().copied();
        let pose = parse_line(text, previous).map_err(|message| LogError::Line {
            path: path.to_path_buf(),
            line: number,
            message,
        })?;
        poses.push(pose);
    }
    if poses.is_empty() {
        return Err(LogError::File {
            path: path.to_path_buf(),
            message: "no poses: a TUM trajectory needs at least one line \
                      `timestamp tx ty tz qx qy qz qw`"
                .to_string(),
        });
    }
    Ok(poses)
}

const COLUMNS: [&str; 8] = ["timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"];

fn parse_line(text: &str, previous: Option<(f64, Pose2)>) -> Result<(f64, Pose2), String> {
    let fields: Vec<&str> = text.split_whitespace().collect();
    if fields.len() != COLUMNS.len() {
        return Err(format!(
            "{} column(s): expected 8, `{}`",
            fields.len(),
            COLUMNS.join(" ")
        ));
    }
    let mut v = [0.0; 8];
    for ((slot, field), name) in v.iter_mut().zip(&fields).zip(COLUMNS) {
        *slot = match field.parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            _ => return Err(format!("{name}: expected a finite number, found `{field}`")),
        };
    }
    let [t, x, y, z, qx, qy, qz, qw] = v;
    if let Some((before, _)) = previous.filter(|&(before, _)| t <= before) {
        return Err(format!(
            "timestamp goes backwards or repeats: {t} after {before} (it must increase)"
        ));
    }
    let norm = (qx * qx + qy * qy + qz * qz + qw * qw).sqrt();
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(format!(
            "the quaternion ({qx}, {qy}, {qz}, {qw}) has norm {norm}, not 1"
        ));
    }
    if qx.abs() > PLANAR_TOLERANCE || qy.abs() > PLANAR_TOLERANCE {
        return Err(format!(
            "the quaternion ({qx}, {qy}, {qz}, {qw}) is not a rotation about z \
             (qx and qy must be 0 for a planar pose)"
        ));
    }
    if z.abs() > Z_TOLERANCE_M {
        return Err(format!("tz = {z} m: a planar pose has tz = 0"));
    }
    let mut theta = 2.0 * qz.atan2(qw);
    if let Some((_, p)) = previous {
        theta -= TAU * ((theta - p.theta + PI) / TAU).floor();
    } else if theta > PI {
        theta -= TAU;
    } else if theta <= -PI {
        theta += TAU;
    }
    Ok((t, Pose2 { x, y, theta }))
}

fn io_error(path: &Path, source: io::Error) -> LogError {
    LogError::Io {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests;
