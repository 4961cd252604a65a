//! Streaming reader: the header resolved once into column indices and conversions, then
//! one reused `ByteRecord` per row, each turned into a `RunSample` pushed to one `Vec`.

use crate::error::{LogError, Result};
use crate::run_csv::layout::{
    mapped_layout, native_layout, time_cell, truth_cells, Layout, PositionCells, TruthCells,
};
use crate::run_csv::mapping::{CsvSettings, Mapping};
use crate::run_csv::source::{Cell, Header, Source};
use crate::run_csv::time::{Instant, TimeCell};
use crate::run_csv::ReadOptions;
use odocab_model::run::{RecordedRun, RunSample, TruthSample};
use std::path::Path;

/// An integrated yaw (rad) turned into the mean rate over the interval since its
/// previous reading, the step taken the short way round (an IMU's heading wraps at
/// ±π): the first reading, and an empty cell, give no rate.
#[derive(Default)]
struct YawDifference {
    last: Option<(f64, f64)>,
}

impl YawDifference {
    fn rate(&mut self, t: f64, yaw: f64) -> f64 {
        if !yaw.is_finite() {
            return f64::NAN;
        }
        let rate = self.last.map_or(f64::NAN, |(t0, y0)| {
            odocab_model::wrap_angle(yaw - y0) / (t - t0)
        });
        self.last = Some((t, yaw));
        rate
    }
}

/// Reads a run; see [`crate::run_csv::read_run`].
pub(crate) fn read_run(
    path: &Path,
    mapping: Option<&Mapping>,
    options: &ReadOptions,
) -> Result<RecordedRun> {
    if mapping.is_some_and(|m| m.truth.is_some()) && options.truth_path.is_some() {
        return Err(LogError::File {
            path: path.to_path_buf(),
            message: "the mapping has a truth and ReadOptions::truth_path too: give one truth"
                .into(),
        });
    }
    let csv_settings = mapping.map_or_else(CsvSettings::default, |m| m.csv.clone());
    let mut src = match mapping.and_then(|m| m.can.as_ref()) {
        Some(can) => Source::candump(path, can, &csv_settings)?,
        None => Source::open(path, &csv_settings)?,
    };
    let mut header = src.header()?;
    let mut layout = match mapping {
        None => native_layout(&src, &mut header, options)?,
        Some(m) => mapped_layout(&src, &mut header, m, options)?,
    };
    let mut samples: Vec<RunSample> = Vec::new();
    let mut truth: Vec<TruthSample> = Vec::new();
    let mut rec = csv::ByteRecord::new();
    let mut prev: Option<(f64, u64)> = None;
    let mut first_byte = 0;
    let epoch_first = mapping.is_some_and(|m| m.epoch_first);
    let mut epoch: Option<Instant> = None;
    let mut yaw = YawDifference::default();
    while let Some(line) = src.next(&mut rec)? {
        let at = |m: String| src.line_err(line, m);
        let instant = layout.time.read(&rec).map_err(at)?;
        if epoch_first && epoch.is_none() {
            epoch = Some(instant);
        }
        let t = instant.since(epoch);
        if let Some((pt, pl)) = prev {
            if t <= pt {
                return Err(at(format!(
                    "time {t} s is not after {pt} s of line {pl}: time must increase strictly"
                )));
            }
        }
        prev = Some((t, line));
        let mut s = RunSample::empty(t);
        for w in &mut layout.wheels {
            s.wheels[w.slot] = w.value(&rec).map_err(at)?;
        }
        if let Some(c) = &layout.steer {
            s.steer = c.value(&rec).map_err(at)?;
        }
        lost_increment(&layout, &s).map_err(at)?;
        if let Some(c) = &layout.gyro {
            s.gyro = c.value(&rec).map_err(at)?;
            if layout.gyro_angle {
                s.gyro = yaw.rate(t, s.gyro);
            }
        }
        if let Some(c) = &layout.compass {
            s.compass_rad = c.value(&rec).map_err(at)?;
        }
        if let Some(tc) = &mut layout.truth {
            if let Some(ts) = tc.sample(t, &rec).map_err(at)? {
                truth.push(ts);
            }
        }
        if let Some(fc) = &mut layout.fix {
            if let Some(f) = fc.sample(t, &rec).map_err(at)? {
                s.fix_x_m = f.x_m;
                s.fix_y_m = f.y_m;
                s.fix_sigma_m = fc.sigma(&rec).map_err(at)?;
            }
        }
        samples.push(s);
        reserve_from_size(&mut samples, &rec, &mut first_byte, src.len);
    }
    if samples.is_empty() {
        return Err(LogError::File {
            path: path.to_path_buf(),
            message: "no rows after the header: a run needs at least one sample".into(),
        });
    }
    let mut check_overlap = layout.truth.is_some() && !truth.is_empty();
    let mut truth_path = path.to_path_buf();
    if let Some((m, t)) = mapping.and_then(|m| Some((m, m.truth.as_ref()?))) {
        if let Some(tf) = &t.file {
            let tf_path = tf.resolve(&m.path, path);
            let mut tsrc = Source::open(&tf_path, &tf.csv)?;
            let mut h = tsrc.header()?;
            let time = time_cell(&mut h, &tf.time, &m.path, &tf_path)?;
            let mut cells = truth_cells(&mut h, t, false, &m.path, &tf_path)?;
            h.check_leftovers(
                &tsrc,
                &tf.ignore,
                tf.ignore_other,
                Some(&m.path),
                "truth.ignore",
            )?;
            // On the log's clock the truth shares the run's epoch, so the two stay
            // comparable; on its own clock it has its own.
            let clock = match t.offset_s {
                Some(offset_s) => TruthClock::Log { epoch, offset_s },
                None => TruthClock::Own { epoch_first },
            };
            truth = read_truth(&mut tsrc, &time, &mut cells, clock, tf.drop_repeated_times)?
                .into_iter()
                .map(|(t, _)| t)
                .collect();
            check_overlap = t.offset_s.is_some();
            truth_path = tf_path;
        }
    } else if let Some(tp) = &options.truth_path {
        let mut tsrc = Source::open(tp, &CsvSettings::default())?;
        let mut h = tsrc.header()?;
        let native = |h: &mut Header, name: &str, need: bool| -> Result<Option<Cell>> {
            match h.find(name) {
                Some(i) => Ok(Some(Cell::native(i, name))),
                None if need => Err(tsrc.line_err(
                    h.line,
                    format!(
                        "no {name} column (a truth file has time_s, truth_x_m, truth_y_m and \
                         optionally truth_theta_rad)"
                    ),
                )),
                None => Ok(None),
            }
        };
        let time = native(&mut h, "time_s", true)?;
        let x = native(&mut h, "truth_x_m", true)?;
        let y = native(&mut h, "truth_y_m", true)?;
        let theta = native(&mut h, "truth_theta_rad", false)?;
        h.check_leftovers(&tsrc, &[], false, None, "")?;
        let (Some(time), Some(x), Some(y)) = (time, x, y) else {
            return Err(tsrc.line_err(h.line, "no time_s, truth_x_m or truth_y_m column"));
        };
        let time = TimeCell {
            cell: time,
            ns_per_unit: Some(1_000_000_000),
        };
        let mut cells = TruthCells {
            position: PositionCells::Plane { x, y },
            theta,
            sigma: None,
            is_fix: false,
        };
        let clock = TruthClock::Log {
            epoch: None,
            offset_s: 0.0,
        };
        truth = read_truth(&mut tsrc, &time, &mut cells, clock, false)?
            .into_iter()
            .map(|(t, _)| t)
            .collect();
        check_overlap = true;
        truth_path = tp.clone();
    }
    if check_overlap {
        overlap(&truth_path, &samples, &truth, ["the truth", "overlaps"])?;
    }
    if let Some((m, f)) = mapping.and_then(|m| Some((m, m.fix.as_ref()?))) {
        if let Some(ff) = &f.file {
            let ff_path = ff.resolve(&m.path, path);
            let mut fsrc = Source::open(&ff_path, &ff.csv)?;
            let mut h = fsrc.header()?;
            let time = time_cell(&mut h, &ff.time, &m.path, &ff_path)?;
            let mut cells = truth_cells(&mut h, f, true, &m.path, &ff_path)?;
            h.check_leftovers(
                &fsrc,
                &ff.ignore,
                ff.ignore_other,
                Some(&m.path),
                "fix.ignore",
            )?;
            let clock = TruthClock::Log {
                epoch,
                offset_s: f.offset_s.unwrap_or(0.0),
            };
            let fixes = read_truth(&mut fsrc, &time, &mut cells, clock, ff.drop_repeated_times)?;
            let as_truth: Vec<TruthSample> = fixes.iter().map(|(t, _)| *t).collect();
            overlap(&ff_path, &samples, &as_truth, ["the fixes", "overlap"])?;
            place_fixes(&mut samples, &fixes);
        }
    }
    let truth_has_heading = !truth.is_empty() && truth.iter().all(|t| t.theta_rad.is_finite());
    Ok(RecordedRun {
        source: path.display().to_string(),
        signals: layout.signals,
        samples,
        truth,
        truth_has_heading,
    })
}

/// Once 64 rows are read, reserve for the rest of the file from their mean length, so
/// a long run grows its `Vec` once instead of doubling (a doubling holds old and new).
fn reserve_from_size(
    samples: &mut Vec<RunSample>,
    rec: &csv::ByteRecord,
    first: &mut u64,
    len: u64,
) {
    let Some(pos) = rec.position() else { return };
    match samples.len() {
        1 => *first = pos.byte(),
        65 => {
            let per_row = (pos.byte().saturating_sub(*first) / 64).max(1);
            let rest = len.saturating_sub(pos.byte()) / per_row;
            samples.reserve((rest + rest / 50 + 64) as usize);
        }
        _ => {}
    }
}

/// An empty increment of a delta counter in a row where another wheel or the steering
/// has a value: the logger ran that cycle and this wheel's counts are lost (a merged
/// cycle, 82 for 41 + 41, is a sum and no loss). A row with no wheel and no steering
/// (the truth's or the gyro's own row) is no cycle of the encoders.
fn lost_increment(layout: &Layout, s: &RunSample) -> Result<(), String> {
    let others_present = |slot: usize| {
        s.steer.is_finite()
            || layout
                .wheels
                .iter()
                .any(|o| o.slot != slot && s.wheels[o.slot].is_finite())
    };
    match layout
        .wheels
        .iter()
        .find(|w| w.delta && s.wheels[w.slot].is_nan() && others_present(w.slot))
    {
        Some(w) => Err(format!(
            "column {}: empty, but the row has other odometry: a counter of increments \
             loses this cycle's counts (fill it, 0 if the wheel did not turn)",
            w.cell.name
        )),
        None => Ok(()),
    }
}

/// The clock of a truth file, and what its times are measured from.
#[derive(Clone, Copy)]
enum TruthClock {
    /// The log's clock: log time = truth time + `offset_s`, less the run's epoch.
    Log {
        epoch: Option<Instant>,
        offset_s: f64,
    },
    /// Its own clock, from its own first row with `epoch_first`.
    Own { epoch_first: bool },
}

/// Each fix file's fix on the first sample at or after its time (the filters take a fix
/// at a frame, and a fix is never used before it was taken); when several fall on one
/// sample, the latest. A fix before the first sample or after the last has no sample
/// to go on and is dropped.
fn place_fixes(samples: &mut [RunSample], fixes: &[(TruthSample, f64)]) {
    for (f, sigma) in fixes {
        if f.time_s < samples[0].time_s {
            continue;
        }
        let k = samples.partition_point(|s| s.time_s < f.time_s);
        let Some(s) = samples.get_mut(k) else { break };
        s.fix_x_m = f.x_m;
        s.fix_y_m = f.y_m;
        s.fix_sigma_m = *sigma;
    }
}

/// The positions of a truth file or a fix file, each with its σ (`NaN` without one).
fn read_truth(
    src: &mut Source,
    time: &TimeCell,
    cells: &mut TruthCells,
    clock: TruthClock,
    drop_repeated_times: bool,
) -> Result<Vec<(TruthSample, f64)>> {
    let mut rec = csv::ByteRecord::new();
    let mut truth = Vec::new();
    let mut prev: Option<(f64, u64)> = None;
    let mut rows = 0u64;
    let mut own_epoch = None;
    while let Some(line) = src.next(&mut rec)? {
        rows += 1;
        if cells.is_empty(&rec) {
            continue;
        }
        if time.cell.is_empty(&rec) {
            return Err(src.line_err(
                line,
                format!(
                    "column {}: empty, but the row has a position: {} needs its time",
                    time.cell.name,
                    if cells.is_fix {
                        "a fix"
                    } else {
                        "a truth sample"
                    }
                ),
            ));
        }
        let instant = time.read(&rec).map_err(|m| src.line_err(line, m))?;
        let t = match clock {
            TruthClock::Log { epoch, offset_s } => instant.since(epoch) + offset_s,
            TruthClock::Own { epoch_first } => {
                if epoch_first && own_epoch.is_none() {
                    own_epoch = Some(instant);
                }
                instant.since(own_epoch)
            }
        };
        if let Some((pt, pl)) = prev {
            if t == pt && drop_repeated_times {
                continue;
            }
            if t <= pt {
                let hint = if t == pt {
                    " (a truth file may drop repeated times: truth.duplicate_time = \"drop\")"
                } else {
                    ""
                };
                return Err(src.line_err(
                    line,
                    format!(
                        "time {t} s is not after {pt} s of line {pl}: time must increase strictly{hint}"
                    ),
                ));
            }
        }
        prev = Some((t, line));
        if let Some(s) = cells.sample(t, &rec).map_err(|m| src.line_err(line, m))? {
            let sigma = cells.sigma(&rec).map_err(|m| src.line_err(line, m))?;
            truth.push((s, sigma));
        }
    }
    if truth.is_empty() {
        let why = if rows == 0 {
            "no rows after the header"
        } else {
            "every row's position is empty"
        };
        return Err(LogError::File {
            path: src.path.clone(),
            message: format!(
                "{why}: a {} file needs at least one position",
                if cells.is_fix { "fix" } else { "truth" }
            ),
        });
    }
    Ok(truth)
}

fn overlap(
    path: &Path,
    samples: &[RunSample],
    truth: &[TruthSample],
    [what, verb]: [&str; 2],
) -> Result<()> {
    let (Some(s0), Some(s1), Some(t0), Some(t1)) =
        (samples.first(), samples.last(), truth.first(), truth.last())
    else {
        return Ok(());
    };
    let (a, b, c, d) = (t0.time_s, t1.time_s, s0.time_s, s1.time_s);
    if a <= d && c <= b {
        Ok(())
    } else {
        Err(LogError::File {
            path: path.to_path_buf(),
            message: format!("{what} (t = {a} … {b} s) never {verb} the log (t = {c} … {d} s)"),
        })
    }
}
