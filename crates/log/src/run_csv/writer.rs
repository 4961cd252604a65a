//! The native writer: one buffered row per sample, numbers in Rust's shortest
//! round-trip form, counts as the 32-bit wrapping values a logger would record.

use crate::error::{LogError, Result};
use odocab_model::run::{GyroSignal, RecordedRun, SteerSignal, WheelSignal, RUN_WHEELS};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

const WHEEL_NAMES: [&str; 5] = ["fl", "fr", "f", "rl", "rr"];

/// Largest count an `f64` holds exactly.
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

struct Out {
    path: std::path::PathBuf,
    w: BufWriter<File>,
}

impl Out {
    fn create(path: &Path) -> Result<Out> {
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Out {
            path: path.to_path_buf(),
            w: BufWriter::with_capacity(1 << 16, file),
        })
    }

    fn put(&mut self, line: &str) -> Result<()> {
        self.w
            .write_all(line.as_bytes())
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })
    }

    fn finish(mut self) -> Result<()> {
        self.w.flush().map_err(|source| LogError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

fn bad(path: &Path, message: String) -> LogError {
    LogError::File {
        path: path.to_path_buf(),
        message,
    }
}

/// `,value` (empty for `NaN`); an infinite value cannot be written.
fn cell(line: &mut String, v: f64, what: &str, t: f64, path: &Path) -> Result<()> {
    line.push(',');
    if v.is_nan() {
        return Ok(());
    }
    if v.is_infinite() {
        return Err(bad(
            path,
            format!("sample at t = {t} s: {what} is {v}, not a finite number"),
        ));
    }
    number(line, v);
    Ok(())
}

/// A finite `f64` in its shortest round-trip form: positional for everyday magnitudes,
/// with an exponent for tiny and huge ones (`1e-300`, not 300 zeros).
fn number(line: &mut String, v: f64) {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        let _ = write!(line, "{v}");
    } else {
        let _ = write!(line, "{v:e}");
    }
}

/// Writes a run; see [`crate::run_csv::write_run`].
pub(crate) fn write_run(
    samples_path: &Path,
    truth_path: Option<&Path>,
    run: &RecordedRun,
) -> Result<()> {
    if !run.truth.is_empty() && truth_path.is_none() {
        return Err(bad(
            samples_path,
            format!(
                "the run has {} truth samples: give a truth file to write them to",
                run.truth.len()
            ),
        ));
    }
    let mut out = Out::create(samples_path)?;
    let mut line = String::with_capacity(256);
    line.push_str("time_s");
    let wheels: Vec<(usize, bool)> = (0..RUN_WHEELS.len())
        .filter_map(|i| run.signals.wheels[i].map(|s| (i, matches!(s, WheelSignal::Counts { .. }))))
        .collect();
    for &(i, counts) in &wheels {
        if counts {
            let _ = write!(line, ",enc_{}", WHEEL_NAMES[i]);
        } else {
            let _ = write!(line, ",speed_{}_m_s", WHEEL_NAMES[i]);
        }
    }
    match run.signals.steer {
        Some(SteerSignal::Rad) => line.push_str(",steer_rad"),
        Some(SteerSignal::Counts) => line.push_str(",steer_counts"),
        None => {}
    }
    match run.signals.gyro {
        Some(GyroSignal::Volts) => line.push_str(",gyro_v"),
        Some(GyroSignal::RateRadS) => line.push_str(",gyro_rad_s"),
        None => {}
    }
    if run.signals.compass {
        line.push_str(",compass_rad");
    }
    if run.signals.fix {
        line.push_str(",fix_x_m,fix_y_m");
    }
    if run.signals.fix_sigma {
        line.push_str(",fix_sigma_m");
    }
    line.push('\n');
    out.put(&line)?;
    let mut last_count = [f64::NAN; 5];
    for s in &run.samples {
        line.clear();
        let t = s.time_s;
        if !t.is_finite() {
            return Err(bad(samples_path, format!("a sample's time is {t}")));
        }
        number(&mut line, t);
        for &(i, counts) in &wheels {
            let v = s.wheels[i];
            if !counts || v.is_nan() {
                cell(&mut line, v, "a wheel speed", t, samples_path)?;
                continue;
            }
            if !(v.fract() == 0.0 && v.abs() <= MAX_EXACT) {
                return Err(bad(
                    samples_path,
                    format!(
                        "sample at t = {t} s: count {v} of wheel {} is not an integer count",
                        WHEEL_NAMES[i]
                    ),
                ));
            }
            let prev = last_count[i];
            if !prev.is_nan() && (v - prev).abs() >= 2_147_483_648.0 {
                return Err(bad(
                    samples_path,
                    format!(
                        "sample at t = {t} s: wheel {} moves {} counts in one step, more than a \
                         32-bit counter can tell apart",
                        WHEEL_NAMES[i],
                        v - prev
                    ),
                ));
            }
            last_count[i] = v;
            let raw = (v as i64).rem_euclid(1 << 32);
            let _ = write!(line, ",{raw}");
        }
        if run.signals.steer.is_some() {
            cell(&mut line, s.steer, "the steering", t, samples_path)?;
        }
        if run.signals.gyro.is_some() {
            cell(&mut line, s.gyro, "the gyro", t, samples_path)?;
        }
        if run.signals.compass {
            cell(&mut line, s.compass_rad, "the compass", t, samples_path)?;
        }
        if run.signals.fix {
            cell(&mut line, s.fix_x_m, "a fix's x", t, samples_path)?;
            cell(&mut line, s.fix_y_m, "a fix's y", t, samples_path)?;
        }
        if run.signals.fix_sigma {
            cell(&mut line, s.fix_sigma_m, "a fix's σ", t, samples_path)?;
        }
        line.push('\n');
        out.put(&line)?;
    }
    out.finish()?;
    if let Some(tp) = truth_path {
        write_truth(tp, run)?;
    }
    Ok(())
}

pub(crate) fn write_truth(path: &Path, run: &RecordedRun) -> Result<()> {
    let heading = run.truth.iter().any(|t| !t.theta_rad.is_nan());
    let mut out = Out::create(path)?;
    out.put(if heading {
        "time_s,truth_x_m,truth_y_m,truth_theta_rad\n"
    } else {
        "time_s,truth_x_m,truth_y_m\n"
    })?;
    let mut line = String::with_capacity(128);
    for s in &run.truth {
        line.clear();
        let t = s.time_s;
        if !t.is_finite() || !s.x_m.is_finite() || !s.y_m.is_finite() {
            return Err(bad(
                path,
                format!("truth sample at t = {t} s: time and position must be finite numbers"),
            ));
        }
        number(&mut line, t);
        line.push(',');
        number(&mut line, s.x_m);
        line.push(',');
        number(&mut line, s.y_m);
        if heading {
            cell(&mut line, s.theta_rad, "the truth heading", t, path)?;
        }
        line.push('\n');
        out.put(&line)?;
    }
    out.finish()
}
