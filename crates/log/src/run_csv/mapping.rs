//! The TOML mapping of a foreign run file: which column is each signal, in which unit.
//! Parsed into raw structs (`deny_unknown_fields` everywhere), then checked once into a
//! [`Mapping`] the reader cannot misread. Keys and an example: `docs/formats.md`.

use crate::error::{LogError, Result};
use crate::run_csv::convert::{Conv, CounterKind};
use odocab_model::run::SteerSignal;
use serde::Deserialize;
use std::path::{Path, PathBuf};

mod can;
mod truth;

pub(crate) use can::CanSignals;
use truth::{RawTruth, Section};
pub(crate) use truth::{TruthMap, TruthPosition};

/// A checked mapping: how to read a foreign run file (and its truth file) as a run.
///
/// Made by [`Mapping::from_file`] or [`Mapping::from_toml_str`]; the reader checks it
/// against the file's header when it reads.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub(crate) path: PathBuf,
    pub(crate) csv: CsvSettings,
    pub(crate) ignore: Vec<String>,
    pub(crate) ignore_other: bool,
    pub(crate) time: TimeColumn,
    /// Times are seconds since the run file's first row (`time.epoch = "first"`).
    pub(crate) epoch_first: bool,
    pub(crate) wheels: [Option<WheelMap>; 5],
    /// The rear-right slot holds the rear axle's centre (`[wheels.rear]`).
    pub(crate) rear_axle_mean: bool,
    pub(crate) steer: Option<SteerMap>,
    pub(crate) gyro: Option<(Column, GyroRead)>,
    pub(crate) compass: Option<Column>,
    pub(crate) truth: Option<TruthMap>,
    /// Position fixes, on the log's clock: the same keys as the truth's, less the
    /// heading and the tracked point, plus their σ.
    pub(crate) fix: Option<TruthMap>,
    /// A CAN mapping: the run file is a candump log, its columns the DBC's signals.
    pub(crate) can: Option<CanSignals>,
}

/// CSV dialect of one file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CsvSettings {
    pub delimiter: u8,
    pub comment: Option<u8>,
    pub skip_lines: u64,
    /// `Some`: the file has no header line; these are its columns, in order, and the
    /// mapping key that names them (for messages).
    pub columns: Option<(Vec<String>, String)>,
}

impl Default for CsvSettings {
    fn default() -> Self {
        CsvSettings {
            delimiter: b',',
            comment: None,
            skip_lines: 0,
            columns: None,
        }
    }
}

/// A time column: its conversion to seconds, and how many nanoseconds one file unit
/// is when that is an integer (s, ms, us, ns), so integer cells are read exactly.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TimeColumn {
    pub column: Column,
    pub ns_per_unit: Option<i128>,
}

/// A source column, its dotted key (for messages) and its conversion to SI.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Column {
    pub key: String,
    pub name: String,
    pub conv: Conv,
}

/// One wheel's signal.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum WheelMap {
    Counts {
        column: Column,
        counts_per_rev: Option<f64>,
        kind: CounterKind,
        bits: u32,
    },
    Speed(Column),
    /// A travelled distance, to m (direction included): read as counts of the
    /// vehicle's encoder on the wheel's nominal radius.
    Distance(Column),
}

/// The steering's signal: `column.conv` applied to the reading less `zero` (taken the
/// shortest way round a `bits`-wide encoder when `wrap` says so).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SteerMap {
    pub column: Column,
    pub zero: f64,
    pub wrap: Option<(CounterKind, u32)>,
    /// φ in rad, or counts whose gain the calibration fits.
    pub signal: SteerSignal,
}

impl Mapping {
    /// Reads and checks a mapping file; relative paths in it (the truth file) are taken
    /// from the mapping file's folder.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Mapping> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Mapping::from_toml_str(&text, path)
    }

    /// Parses and checks a mapping given as text; `path` names it in messages and its
    /// folder resolves the truth file.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Mapping> {
        let path = path.as_ref();
        if can::is_can_mapping(text) {
            return can::from_toml_str(text, path);
        }
        let raw: RawMapping = toml::from_str(text).map_err(|e| toml_error(text, path, e))?;
        raw.check(path)
    }

    /// The mapping file, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether it maps a candump log's DBC signals (its `dbc` key), not CSV columns.
    pub fn is_can(&self) -> bool {
        self.can.is_some()
    }

    /// The truth file the mapping names for the run file `run` (resolved against the
    /// mapping's folder, or the run file's with `truth.file_relative_to = "run"`), if
    /// the truth has its own file.
    pub fn truth_file(&self, run: impl AsRef<Path>) -> Option<PathBuf> {
        let file = self.truth.as_ref()?.file.as_ref()?;
        Some(file.resolve(&self.path, run.as_ref()))
    }

    /// The tracked point in the body frame (x forward, y left, m, from the reference
    /// point R), when the mapping states it (`truth.point_m`). The reader does not use
    /// it; the odometry calibration does (a tracker well ahead of R).
    pub fn truth_point_m(&self) -> Option<[f64; 2]> {
        self.truth.as_ref()?.point_m
    }

    /// The fix file the mapping names for the run file `run`, if the fixes have their
    /// own file (resolved as [`Mapping::truth_file`]).
    pub fn fix_file(&self, run: impl AsRef<Path>) -> Option<PathBuf> {
        let file = self.fix.as_ref()?.file.as_ref()?;
        Some(file.resolve(&self.path, run.as_ref()))
    }

    /// Whether the truth is on the log's clock (after the mapping's `time_offset_s`), so
    /// the reader checks that the two overlap. A CAN mapping's truth is a native truth
    /// file beside the log, on its clock.
    pub fn truth_on_log_clock(&self) -> bool {
        self.can.is_some() || self.truth.as_ref().is_some_and(|t| t.offset_s.is_some())
    }
}

/// A TOML error as the mapping file's line.
fn toml_error(text: &str, path: &Path, e: toml::de::Error) -> LogError {
    let line = e.span().map_or(1, |s| {
        1 + text[..s.start.min(text.len())].matches('\n').count()
    });
    LogError::Line {
        path: path.to_path_buf(),
        line: line as u64,
        message: e.message().trim().replace('\n', " "),
    }
}

fn err(path: &Path, key: &str, message: impl Into<String>) -> LogError {
    LogError::Mapping {
        path: path.to_path_buf(),
        key: key.to_string(),
        message: message.into(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMapping {
    #[serde(default)]
    csv: RawCsv,
    time: RawTime,
    #[serde(default)]
    encoders: RawEncoders,
    #[serde(default)]
    wheels: RawWheels,
    steer: Option<RawSteer>,
    gyro: Option<RawGyro>,
    compass: Option<RawCompass>,
    truth: Option<RawTruth>,
    fix: Option<RawTruth>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCsv {
    delimiter: Option<String>,
    comment: Option<String>,
    skip_lines: Option<u64>,
    header: Option<bool>,
    columns: Option<Vec<String>>,
    #[serde(default)]
    ignore: Vec<String>,
    #[serde(default)]
    ignore_other: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    column: String,
    unit: Option<TimeUnit>,
    factor: Option<f64>,
    epoch: Option<Epoch>,
}

#[derive(Clone, Copy, Deserialize, PartialEq)]
enum Epoch {
    #[serde(rename = "first")]
    First,
    #[serde(rename = "none")]
    None,
}

#[derive(Clone, Copy, Deserialize)]
enum TimeUnit {
    #[serde(rename = "s")]
    S,
    #[serde(rename = "ms")]
    Ms,
    #[serde(rename = "us")]
    Us,
    #[serde(rename = "ns")]
    Ns,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEncoders {
    counts_per_rev: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWheels {
    fl: Option<RawWheel>,
    fr: Option<RawWheel>,
    f: Option<RawWheel>,
    rl: Option<RawWheel>,
    rr: Option<RawWheel>,
    /// The rear axle's centre: one reading for both rear wheels.
    rear: Option<RawWheel>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWheel {
    counts: Option<String>,
    counts_per_rev: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
    direction: Option<f64>,
    speed: Option<String>,
    speed_unit: Option<SpeedUnit>,
    speed_factor: Option<f64>,
    distance: Option<String>,
    distance_factor: Option<f64>,
}

#[derive(Clone, Copy, Deserialize)]
enum SpeedUnit {
    #[serde(rename = "m/s")]
    MS,
    #[serde(rename = "km/h")]
    KmH,
}

#[derive(Clone, Copy, Deserialize)]
enum AngleUnit {
    #[serde(rename = "rad")]
    Rad,
    #[serde(rename = "deg")]
    Deg,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSteer {
    angle: Option<String>,
    unit: Option<AngleUnit>,
    factor: Option<f64>,
    counts: Option<String>,
    counts_per_rad: Option<f64>,
    zero: Option<f64>,
    direction: Option<f64>,
    counter: Option<CounterKind>,
    bits: Option<u32>,
}

#[derive(Clone, Copy, Deserialize)]
enum GyroUnit {
    #[serde(rename = "V")]
    V,
    #[serde(rename = "mV")]
    MV,
    #[serde(rename = "deg/s")]
    DegS,
    #[serde(rename = "rad/s")]
    RadS,
    /// An IMU's integrated yaw, not a rate.
    #[serde(rename = "rad")]
    Rad,
    #[serde(rename = "deg")]
    Deg,
}

/// What a mapped gyro column holds once converted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum GyroRead {
    /// The output voltage, V.
    Volts,
    /// A yaw rate, rad/s.
    Rate,
    /// An integrated yaw, rad (an IMU's fused heading, in its own frame): the reader
    /// differences it into the rate over each interval.
    Angle,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGyro {
    #[serde(alias = "signal")]
    column: String,
    unit: GyroUnit,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompass {
    #[serde(alias = "signal")]
    column: String,
    #[serde(default = "rad")]
    unit: AngleUnit,
}

fn rad() -> AngleUnit {
    AngleUnit::Rad
}

fn time_column(
    path: &Path,
    key: &str,
    column_key: &str,
    name: String,
    unit: Option<TimeUnit>,
    factor: Option<f64>,
) -> Result<TimeColumn> {
    let (conv, ns_per_unit) = match (unit, factor) {
        (Some(_), Some(_)) => return Err(err(path, key, "give a unit or a factor, not both")),
        (None, Some(f)) => (Conv::mul(positive(path, key, f)?), None),
        (Some(TimeUnit::Ms), None) => (Conv::div(1e3), Some(1_000_000)),
        (Some(TimeUnit::Us), None) => (Conv::div(1e6), Some(1_000)),
        (Some(TimeUnit::Ns), None) => (Conv::div(1e9), Some(1)),
        (Some(TimeUnit::S) | None, None) => (Conv::IDENTITY, Some(1_000_000_000)),
    };
    Ok(TimeColumn {
        column: column(column_key, name, conv),
        ns_per_unit,
    })
}

fn angle_conv(unit: Option<AngleUnit>) -> Conv {
    match unit {
        Some(AngleUnit::Deg) => Conv::mul(std::f64::consts::PI / 180.0),
        Some(AngleUnit::Rad) | None => Conv::IDENTITY,
    }
}

fn positive(path: &Path, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(err(
            path,
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

fn direction(path: &Path, key: &str, d: Option<f64>) -> Result<f64> {
    match d {
        None => Ok(1.0),
        Some(d) if d == 1.0 || d == -1.0 => Ok(d),
        Some(d) => Err(err(path, key, format!("must be 1 or -1, got {d}"))),
    }
}

fn one_byte(path: &Path, key: &str, s: &str) -> Result<u8> {
    match s.as_bytes() {
        [b] if b.is_ascii() && !b.is_ascii_alphanumeric() && !b"\"\r\n".contains(b) => Ok(*b),
        _ => Err(err(
            path,
            key,
            format!("must be one ASCII punctuation or space character (\",\", \";\", \"\\t\"), got {s:?}"),
        )),
    }
}

/// The columns of a file without a header (`header = false` and `columns`), checked.
fn no_header_columns(
    path: &Path,
    prefix: &str,
    header: Option<bool>,
    columns: Option<Vec<String>>,
) -> Result<Option<(Vec<String>, String)>> {
    let key = format!("{prefix}columns");
    match (header, columns) {
        (Some(false), None) => Err(err(
            path,
            &format!("{prefix}header"),
            format!("a file without a header needs {key}, its column names in order"),
        )),
        (Some(false), Some(cols)) => {
            if cols.is_empty() {
                return Err(err(path, &key, "names no column"));
            }
            for (i, c) in cols.iter().enumerate() {
                if c.trim().is_empty() {
                    return Err(err(path, &key, format!("column {} has no name", i + 1)));
                }
                if cols[..i].contains(c) {
                    return Err(err(path, &key, format!("column {c:?} appears twice")));
                }
            }
            Ok(Some((cols, key)))
        }
        (_, Some(_)) => Err(err(
            path,
            &key,
            format!("names the columns of a file without a header: set {prefix}header = false"),
        )),
        (_, None) => Ok(None),
    }
}

fn csv_settings(
    path: &Path,
    prefix: &str,
    delimiter: Option<&str>,
    comment: Option<&str>,
    skip_lines: Option<u64>,
    columns: Option<(Vec<String>, String)>,
    base: &CsvSettings,
) -> Result<CsvSettings> {
    Ok(CsvSettings {
        delimiter: match delimiter {
            Some(d) => one_byte(path, &format!("{prefix}delimiter"), d)?,
            None => base.delimiter,
        },
        comment: match comment {
            Some(c) => Some(one_byte(path, &format!("{prefix}comment"), c)?),
            None => base.comment,
        },
        skip_lines: skip_lines.unwrap_or(base.skip_lines),
        columns,
    })
}

fn column(key: &str, name: String, conv: Conv) -> Column {
    Column {
        key: key.to_string(),
        name,
        conv,
    }
}

impl RawMapping {
    fn check(self, path: &Path) -> Result<Mapping> {
        let columns = no_header_columns(path, "csv.", self.csv.header, self.csv.columns)?;
        let csv = csv_settings(
            path,
            "csv.",
            self.csv.delimiter.as_deref(),
            self.csv.comment.as_deref(),
            self.csv.skip_lines,
            columns,
            &CsvSettings::default(),
        )?;
        let time = time_column(
            path,
            "time",
            "time.column",
            self.time.column,
            self.time.unit,
            self.time.factor,
        )?;
        let Signals {
            wheels,
            rear_axle_mean,
            steer,
            gyro,
            compass,
        } = check_signals(
            path,
            &self.encoders,
            self.wheels,
            self.steer,
            self.gyro,
            self.compass,
        )?;
        let truth = self
            .truth
            .map(|t| t.check(Section::Truth, path, &csv))
            .transpose()?;
        let mut fix = self
            .fix
            .map(|f| f.check(Section::Fix, path, &csv))
            .transpose()?;
        share_the_plane(path, truth.as_ref(), fix.as_mut())?;
        Ok(Mapping {
            path: path.to_path_buf(),
            csv,
            ignore: self.csv.ignore,
            ignore_other: self.csv.ignore_other,
            time,
            epoch_first: self.time.epoch == Some(Epoch::First),
            wheels,
            rear_axle_mean,
            steer,
            gyro,
            compass,
            truth,
            fix,
            can: None,
        })
    }
}

/// The odometry signals both mappings name (a CSV column or a DBC signal), checked.
pub(crate) struct Signals {
    pub wheels: [Option<WheelMap>; 5],
    pub rear_axle_mean: bool,
    pub steer: Option<SteerMap>,
    pub gyro: Option<(Column, GyroRead)>,
    pub compass: Option<Column>,
}

fn check_signals(
    path: &Path,
    encoders: &RawEncoders,
    wheels: RawWheels,
    steer: Option<RawSteer>,
    gyro: Option<RawGyro>,
    compass: Option<RawCompass>,
) -> Result<Signals> {
    if let Some(c) = encoders.counts_per_rev {
        positive(path, "encoders.counts_per_rev", c)?;
    }
    let RawWheels {
        fl,
        fr,
        f,
        rl,
        rr,
        rear,
    } = wheels;
    let rear_axle_mean = rear.is_some();
    if rear_axle_mean && (rl.is_some() || rr.is_some()) {
        return Err(err(
                path,
                "wheels.rear",
                "the rear axle's centre, one reading for both rear wheels: give it or wheels.rl and wheels.rr, not both",
            ));
    }
    let (rr, rr_name) = match rear {
        Some(axle) => (Some(axle), "rear"),
        None => (rr, "rr"),
    };
    let mut wheels: [Option<WheelMap>; 5] = Default::default();
    for (i, (name, raw)) in [("fl", fl), ("fr", fr), ("f", f), ("rl", rl), (rr_name, rr)]
        .into_iter()
        .enumerate()
    {
        if let Some(raw) = raw {
            wheels[i] = Some(raw.check(path, name, encoders)?);
        }
    }
    let steer = steer.map(|s| s.check(path)).transpose()?;
    let gyro = gyro.map(|g| {
        let deg = Conv::mul(std::f64::consts::PI / 180.0);
        let (conv, read) = match g.unit {
            GyroUnit::V => (Conv::IDENTITY, GyroRead::Volts),
            GyroUnit::MV => (Conv::div(1e3), GyroRead::Volts),
            GyroUnit::DegS => (deg, GyroRead::Rate),
            GyroUnit::RadS => (Conv::IDENTITY, GyroRead::Rate),
            GyroUnit::Deg => (deg, GyroRead::Angle),
            GyroUnit::Rad => (Conv::IDENTITY, GyroRead::Angle),
        };
        (column("gyro.column", g.column, conv), read)
    });
    let compass = compass.map(|c| column("compass.column", c.column, angle_conv(Some(c.unit))));
    Ok(Signals {
        wheels,
        rear_axle_mean,
        steer,
        gyro,
        compass,
    })
}

/// Fixes in lat and lon are projected onto the truth's plane when the truth is in lat
/// and lon too, so the two compare: the fixes take `truth.origin`; without an origin
/// each would start its plane at its own first fix, so one is required.
fn share_the_plane(
    path: &Path,
    truth: Option<&TruthMap>,
    fix: Option<&mut TruthMap>,
) -> Result<()> {
    let Some(TruthPosition::Geodetic {
        origin: fix_origin, ..
    }) = fix.map(|f| &mut f.position)
    else {
        return Ok(());
    };
    let Some(TruthPosition::Geodetic { origin, .. }) = truth.map(|t| &t.position) else {
        return Ok(());
    };
    match (*origin, *fix_origin) {
        (Some(o), None) => *fix_origin = Some(o),
        (Some(o), Some(f)) if o != f => {
            return Err(err(path, "fix.origin", "differs from truth.origin: the fixes and the truth share one plane (give it once, in truth.origin)"))
        }
        (None, _) => {
            return Err(err(path, "truth.origin", "lat and lon fixes and a lat and lon truth share one plane: give its origin (lat, lon)"))
        }
        _ => {}
    }
    Ok(())
}

impl RawWheel {
    fn check(self, path: &Path, name: &str, defaults: &RawEncoders) -> Result<WheelMap> {
        let key = |k: &str| format!("wheels.{name}.{k}");
        let dir = direction(path, &key("direction"), self.direction)?;
        let given = [&self.counts, &self.speed, &self.distance]
            .iter()
            .filter(|c| c.is_some())
            .count();
        if given != 1 {
            let message = if given == 0 {
                "give the column of its counts, of its speed or of its distance"
            } else {
                "give one of counts, speed and distance"
            };
            return Err(err(path, &format!("wheels.{name}"), message));
        }
        let counter_keys =
            self.counts_per_rev.is_some() || self.counter.is_some() || self.bits.is_some();
        let speed_keys = self.speed_unit.is_some() || self.speed_factor.is_some();
        if let Some(counts) = self.counts {
            if speed_keys || self.distance_factor.is_some() {
                return Err(err(path, &key("speed_unit"), "is for a speed column"));
            }
            let counts_per_rev = self.counts_per_rev.or(defaults.counts_per_rev);
            if let Some(c) = self.counts_per_rev {
                positive(path, &key("counts_per_rev"), c)?;
            }
            let kind = self
                .counter
                .or(defaults.counter)
                .unwrap_or(CounterKind::Wrapping);
            let bits = self.bits.or(defaults.bits).unwrap_or(32);
            let bits_key = if self.bits.is_some() {
                key("bits")
            } else {
                "encoders.bits".to_string()
            };
            if matches!(kind, CounterKind::Wrapping | CounterKind::Signed)
                && !(2..=64).contains(&bits)
            {
                return Err(err(
                    path,
                    &bits_key,
                    format!("must be between 2 and 64 (16, 32, 64), got {bits}"),
                ));
            }
            return Ok(WheelMap::Counts {
                column: column(&key("counts"), counts, Conv::mul(dir)),
                counts_per_rev,
                kind,
                bits,
            });
        }
        if counter_keys {
            return Err(err(path, &key("counts_per_rev"), "is for a counts column"));
        }
        if let Some(distance) = self.distance {
            if speed_keys {
                return Err(err(path, &key("speed_unit"), "is for a speed column"));
            }
            let factor = match self.distance_factor {
                Some(f) => positive(path, &key("distance_factor"), f)?,
                None => 1.0,
            };
            return Ok(WheelMap::Distance(column(
                &key("distance"),
                distance,
                Conv::mul(dir * factor),
            )));
        }
        if self.distance_factor.is_some() {
            return Err(err(
                path,
                &key("distance_factor"),
                "is for a distance column",
            ));
        }
        let speed = self.speed.unwrap_or_default();
        let conv = match (self.speed_unit, self.speed_factor) {
            (Some(_), Some(_)) => {
                return Err(err(
                    path,
                    &key("speed_factor"),
                    "give speed_unit or speed_factor, not both",
                ))
            }
            (None, Some(f)) => Conv::mul(dir * positive(path, &key("speed_factor"), f)?),
            (Some(SpeedUnit::KmH), None) => Conv {
                offset: 0.0,
                mul: dir,
                div: 3.6,
            },
            (Some(SpeedUnit::MS) | None, None) => Conv::mul(dir),
        };
        Ok(WheelMap::Speed(column(&key("speed"), speed, conv)))
    }
}

impl RawSteer {
    fn check(self, path: &Path) -> Result<SteerMap> {
        let dir = direction(path, "steer.direction", self.direction)?;
        match (self.angle, self.counts) {
            (Some(_), Some(_)) => Err(err(path, "steer", "give angle or counts, not both")),
            (None, None) => Err(err(
                path,
                "steer",
                "give the column of its angle or of its encoder counts",
            )),
            (Some(angle), None) => {
                if self.counts_per_rad.is_some()
                    || self.zero.is_some()
                    || self.counter.is_some()
                    || self.bits.is_some()
                {
                    return Err(err(path, "steer.counts_per_rad", "is for a counts column"));
                }
                let conv = match (self.unit, self.factor) {
                    (Some(_), Some(_)) => {
                        return Err(err(path, "steer.factor", "give unit or factor, not both"))
                    }
                    (None, Some(f)) => Conv::mul(dir * positive(path, "steer.factor", f)?),
                    (u, None) => Conv::mul(dir * angle_conv(u).mul),
                };
                Ok(SteerMap {
                    column: column("steer.angle", angle, conv),
                    zero: 0.0,
                    wrap: None,
                    signal: SteerSignal::Rad,
                })
            }
            (None, Some(counts)) => {
                if self.unit.is_some() || self.factor.is_some() {
                    return Err(err(path, "steer.unit", "is for an angle column"));
                }
                let zero = self.zero.unwrap_or(0.0);
                if !zero.is_finite() {
                    return Err(err(path, "steer.zero", "must be a finite number"));
                }
                let wrap = match self.counter.unwrap_or(CounterKind::Continuous) {
                    CounterKind::Continuous => {
                        if self.bits.is_some() {
                            return Err(err(
                                path,
                                "steer.bits",
                                "is for a wrapping or signed encoder (steer.counter)",
                            ));
                        }
                        None
                    }
                    CounterKind::Delta => {
                        return Err(err(
                            path,
                            "steer.counter",
                            "\"delta\" is for wheels: a steering angle is absolute, log the encoder's reading (\"wrapping\", \"signed\" or \"continuous\")",
                        ))
                    }
                    kind => {
                        let bits = self.bits.ok_or_else(|| {
                            err(path, "steer.bits", format!("a {} encoder needs its width in bits", if kind == CounterKind::Signed { "signed" } else { "wrapping" }))
                        })?;
                        if !(2..=53).contains(&bits) {
                            return Err(err(
                                path,
                                "steer.bits",
                                format!("must be between 2 and 53 (12, 13, 14, 16), got {bits}"),
                            ));
                        }
                        Some((kind, bits))
                    }
                };
                let (div, signal) = match self.counts_per_rad {
                    Some(c) => (positive(path, "steer.counts_per_rad", c)?, SteerSignal::Rad),
                    None => (1.0, SteerSignal::Counts),
                };
                Ok(SteerMap {
                    column: column(
                        "steer.counts",
                        counts,
                        Conv {
                            offset: 0.0,
                            mul: dir,
                            div,
                        },
                    ),
                    zero,
                    wrap,
                    signal,
                })
            }
        }
    }
}
