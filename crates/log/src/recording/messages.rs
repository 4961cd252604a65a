//! The recording's own messages, JSON with a JSON Schema each (the MCAP `jsonschema`
//! encoding, so Foxglove lists their fields): the ticks (raw frames and commands) and
//! the estimates in batches, column by column, the truth, the runtime's counts. Every
//! number reads back to the same f64; a NaN (a lost gyro sample) is `null`.
//!
//! Batches, because one small JSON message per 500 Hz frame costs its keys and its
//! MCAP record every time: a tenth of a second in columns compresses to a few bytes a
//! frame (`docs/formats.md`, "Recordings").

use super::entries::{CommandEntry, EstimateEntry, StatsEntry, TruthEntry};
use odocab_model::WheelId;
use odocab_model::{ActuatorCommand, DriveCommand, Pose2, PositionFix, SensorFrame, Time, Vehicle};
use serde::{Deserialize, Serialize};

/// The topics.
pub mod topics {
    /// Ticks: raw sensor frames and each tick's commands, a batch per message.
    pub const TICKS: &str = "/odocab/ticks";
    /// Every estimator's belief with its covariance, one time per message.
    pub const ESTIMATES: &str = "/odocab/estimates";
    /// The truth.
    pub const TRUTH: &str = "/odocab/truth";
    /// The truth at the run's end (schema `odocab.Truth`), once.
    pub const END: &str = "/odocab/end";
    /// The runtime's counts.
    pub const STATS: &str = "/odocab/stats";
    /// The estimators' poses (`foxglove.PoseInFrame`): this prefix and the name.
    pub const POSE_PREFIX: &str = "/odocab/pose/";
    /// Transforms (`foxglove.FrameTransform`): world → base_link.
    pub const TF: &str = "/tf";
    /// The vehicle's outline (`foxglove.SceneUpdate`).
    pub const SCENE: &str = "/odocab/vehicle";
    /// The runtime's events (`foxglove.Log`).
    pub const LOG: &str = "/odocab/log";
}

/// Our schemas' names, with their topics (documented in `docs/formats.md`).
pub const OWN_SCHEMAS: &[(&str, &str)] = &[
    ("odocab.Ticks", topics::TICKS),
    ("odocab.Estimates", topics::ESTIMATES),
    ("odocab.Truth", topics::TRUTH),
    ("odocab.RuntimeStats", topics::STATS),
];

const NUMBER_OR_NULL: &str = r#"{"type": ["number", "null"]}"#;

fn column(items: &str, description: &str) -> String {
    format!(r#"{{"type": "array", "description": "{description}", "items": {items}}}"#)
}

fn wheels(item: &str) -> String {
    let props: Vec<String> = WHEEL_IDS
        .iter()
        .map(|w| format!(r#""{}": {item}"#, w.name()))
        .collect();
    format!(
        r#"{{"type": "object", "additionalProperties": false, "properties": {{{}}}}}"#,
        props.join(", ")
    )
}

fn object(title: &str, description: &str, props: &[(&str, String)]) -> String {
    object_with_optional(title, description, props, &[])
}

/// An object whose `optional` properties may be left out (a column newer recordings
/// add, absent from older ones).
fn object_with_optional(
    title: &str,
    description: &str,
    props: &[(&str, String)],
    optional: &[(&str, String)],
) -> String {
    let required: Vec<String> = props.iter().map(|(k, _)| format!(r#""{k}""#)).collect();
    let props: Vec<String> = props
        .iter()
        .chain(optional)
        .map(|(k, v)| format!(r#""{k}": {v}"#))
        .collect();
    format!(
        r#"{{"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "{title}", "description": "{description}", "type": "object", "additionalProperties": false, "required": [{}], "properties": {{{}}}}}"#,
        required.join(", "),
        props.join(", ")
    )
}

/// The JSON Schema of one of [`OWN_SCHEMAS`].
pub fn schema_json(name: &str) -> Option<String> {
    let int = || r#"{"type": "integer"}"#.to_string();
    let n = || NUMBER_OR_NULL.to_string();
    let t = || {
        (
            "t_ns",
            r#"{"type": "integer", "description": "log time, ns"}"#.to_string(),
        )
    };
    let per_tick = |what: &str| column(NUMBER_OR_NULL, &format!("{what}, one per tick"));
    Some(match name {
        "odocab.Ticks" => object_with_optional(
            name,
            "Ticks of the loop, column by column: each tick's raw sensor frame and its commands",
            &[
                ("t_ns", r#"{"type": "integer", "description": "time of the first tick, ns"}"#.to_string()),
                ("dt_ns", column(r#"{"type": "integer"}"#, "each tick's time minus the previous tick's, ns (0 for the first)")),
                (
                    "encoders",
                    wheels(r#"{"type": "object", "description": "a wheel's raw counter: its first reading, then each reading minus the previous one, wrapping in 64 bits; null: no reading", "properties": {"first": {"type": ["integer", "null"], "minimum": 0}, "delta": {"type": "array", "items": {"type": ["integer", "null"]}}}}"#),
                ),
                ("steer_rad", per_tick("steering sensor, rad")),
                ("gyro_v", per_tick("rate gyro output, V (null: sample lost)")),
                ("compass_rad", per_tick("compass heading, rad (null between its samples)")),
                ("battery_v", per_tick("battery pack voltage, V")),
                ("given_speed_m_s", per_tick("v_F of the drive command the estimators were given, m/s")),
                ("given_steer_rad", per_tick("phi of the drive command the estimators were given, rad")),
                ("wheel_speed_rad_s", wheels(&per_tick("a wheel's speed set-point, rad/s"))),
                ("actuator_steer_rad", per_tick("steering actuator's target, rad")),
                ("brake", column(r#"{"type": ["boolean", "null"]}"#, "brake applied (null: no command that tick)")),
            ],
            &[(
                "fix",
                column(
                    &format!(r#"{{"type": ["object", "null"], "additionalProperties": false, "required": ["x_m", "y_m", "sigma_m"], "properties": {{"x_m": {NUMBER_OR_NULL}, "y_m": {NUMBER_OR_NULL}, "sigma_m": {NUMBER_OR_NULL}}}}}"#),
                    "position fix of the tracked point, world m, with the receiver's sigma (null: none that tick); the column is left out of a batch without any",
                ),
            )],
        ),
        "odocab.Estimates" => object(
            name,
            "Every estimator's belief at one time, in the order of the recording's estimator.N metadata",
            &[
                t(),
                ("x", column(NUMBER_OR_NULL, "x of R, m")),
                ("y", column(NUMBER_OR_NULL, "y of R, m")),
                ("theta", column(NUMBER_OR_NULL, "heading, rad")),
                (
                    "covariance",
                    column(
                        &format!(r#"{{"type": ["array", "null"], "items": {NUMBER_OR_NULL}, "minItems": 6, "maxItems": 6}}"#),
                        "upper triangle of the covariance of (x, y, theta): xx, xy, xtheta, yy, ytheta, thetatheta; null: none",
                    ),
                ),
            ],
        ),
        "odocab.Truth" => object(
            name,
            "The ground truth after a tick",
            &[
                t(),
                ("truth_t_ns", int()),
                ("x", n()),
                ("y", n()),
                ("theta", n()),
                ("path_length_m", n()),
            ],
        ),
        "odocab.RuntimeStats" => object(
            name,
            "The onboard runtime's counts",
            &[
                t(),
                ("cycles", int()),
                ("deadline_misses", int()),
                ("exceptions", column(r#"{"type": "integer"}"#, "exception episodes of type 1, 2, 3")),
                ("estimator_errors", int()),
                ("jitter_us", n()),
                ("max_jitter_us", n()),
                ("dropped", int()),
            ],
        ),
        _ => return None,
    })
}

/// An f64 that may be NaN: JSON has no NaN, so it is `null`.
mod nan_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// One value per wheel, the absent wheels left out.
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct Wheels<T> {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fl: Option<T>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fr: Option<T>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    f: Option<T>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rl: Option<T>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rr: Option<T>,
}

const WHEEL_IDS: [WheelId; 5] = [
    WheelId::FrontLeft,
    WheelId::FrontRight,
    WheelId::Front,
    WheelId::RearLeft,
    WheelId::RearRight,
];

impl<T> Wheels<T> {
    fn slot(&mut self, id: WheelId) -> &mut Option<T> {
        match id {
            WheelId::FrontLeft => &mut self.fl,
            WheelId::FrontRight => &mut self.fr,
            WheelId::Front => &mut self.f,
            WheelId::RearLeft => &mut self.rl,
            WheelId::RearRight => &mut self.rr,
        }
    }

    /// Every wheel's value, [`WHEEL_IDS`] order; a wheel `vehicle` lacks is an error.
    fn into_slots(mut self, vehicle: &Vehicle) -> Result<[Option<T>; 5], String> {
        let slots = WHEEL_IDS.map(|id| self.slot(id).take());
        for (id, v) in WHEEL_IDS.iter().zip(&slots) {
            if v.is_some() && !vehicle.wheels().iter().any(|w| w.id == *id) {
                return Err(format!(
                    "wheel {} is not on the recorded vehicle",
                    id.name()
                ));
            }
        }
        Ok(slots)
    }
}

fn wheel_index(id: WheelId) -> usize {
    WHEEL_IDS.iter().position(|w| *w == id).unwrap_or(0)
}

type Json = serde_json::Result<()>;

/// One wheel's counter over a batch: its first reading, then each reading's wrapping
/// difference from the one before (exact for any u64, and a few bytes once compressed
/// where the raw counts would be many).
#[derive(Serialize, Deserialize, Default, Clone)]
#[serde(deny_unknown_fields)]
struct Counter {
    first: Option<u64>,
    delta: Vec<Option<i64>>,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct NanColumn(#[serde(with = "nan_null_vec")] Vec<f64>);

/// A batch of ticks, column by column.
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct TicksMsg {
    t_ns: i64,
    dt_ns: Vec<i64>,
    encoders: Wheels<Counter>,
    steer_rad: NanColumn,
    gyro_v: NanColumn,
    compass_rad: Vec<Option<f64>>,
    battery_v: NanColumn,
    given_speed_m_s: NanColumn,
    given_steer_rad: NanColumn,
    wheel_speed_rad_s: Wheels<NanColumn>,
    actuator_steer_rad: NanColumn,
    brake: Vec<Option<bool>>,
    /// Left out of a batch without a fix (and of every batch recorded before fixes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    fix: Vec<Option<FixMsg>>,
}

/// A position fix; a NaN coordinate is `null` like any other.
#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct FixMsg {
    #[serde(with = "nan_null")]
    x_m: f64,
    #[serde(with = "nan_null")]
    y_m: f64,
    sigma_m: Option<f64>,
}

impl FixMsg {
    fn of(f: &PositionFix) -> FixMsg {
        FixMsg {
            x_m: f.x_m,
            y_m: f.y_m,
            sigma_m: f.sigma_m,
        }
    }

    fn fix(self) -> PositionFix {
        PositionFix {
            x_m: self.x_m,
            y_m: self.y_m,
            sigma_m: self.sigma_m,
        }
    }
}

/// Columns of f64 that may hold NaN.
mod nan_null_vec {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let column: Vec<Option<f64>> = v.iter().map(|x| x.is_finite().then_some(*x)).collect();
        column.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let column = Vec::<Option<f64>>::deserialize(d)?;
        Ok(column.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

/// The ticks of a batch: each frame and the tick's commands, where they were recorded.
pub(super) type Tick = (SensorFrame, Option<CommandEntry>);

pub(super) fn write_ticks(out: &mut Vec<u8>, ticks: &[Tick]) -> Json {
    let Some((first, _)) = ticks.first() else {
        return Ok(());
    };
    let mut m = TicksMsg {
        t_ns: first.time.as_nanos(),
        ..TicksMsg::default()
    };
    let mut previous = first.time;
    let mut last_count: [Option<u64>; 5] = [None; 5];
    for (f, c) in ticks {
        m.dt_ns.push((f.time - previous).as_nanos());
        previous = f.time;
        for (id, reading) in f.encoders.iter() {
            let counter = m.encoders.slot(id).get_or_insert_with(Counter::default);
            let last = &mut last_count[wheel_index(id)];
            let delta = match (reading, *last) {
                (None, _) => None,
                (Some(r), None) => {
                    counter.first = Some(r);
                    Some(0)
                }
                (Some(r), Some(l)) => Some(r.wrapping_sub(l) as i64),
            };
            counter.delta.push(delta);
            if reading.is_some() {
                *last = reading;
            }
        }
        m.steer_rad.0.push(f.steer_rad);
        m.gyro_v.0.push(f.gyro_v);
        m.compass_rad.push(f.compass_rad.filter(|x| x.is_finite()));
        m.battery_v.0.push(f.battery_v);
        let given = c.map_or((f64::NAN, f64::NAN), |c| {
            (c.given.front_speed_m_s, c.given.steer_rad)
        });
        m.given_speed_m_s.0.push(given.0);
        m.given_steer_rad.0.push(given.1);
        for (id, _) in f.encoders.iter() {
            let speed = c
                .and_then(|c| c.actuators.wheel_speed_rad_s.get(id))
                .unwrap_or(f64::NAN);
            m.wheel_speed_rad_s
                .slot(id)
                .get_or_insert_with(NanColumn::default)
                .0
                .push(speed);
        }
        m.actuator_steer_rad
            .0
            .push(c.map_or(f64::NAN, |c| c.actuators.steer_rad));
        m.brake.push(c.map(|c| c.actuators.brake));
    }
    if ticks.iter().any(|(f, _)| f.fix.is_some()) {
        m.fix = ticks
            .iter()
            .map(|(f, _)| f.fix.as_ref().map(FixMsg::of))
            .collect();
    }
    serde_json::to_writer(out, &m)
}

pub(super) fn read_ticks(
    data: &[u8],
    vehicle: &Vehicle,
    frames: &mut Vec<SensorFrame>,
    commands: &mut Vec<CommandEntry>,
) -> Result<(), String> {
    let mut m: TicksMsg = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let n = m.dt_ns.len();
    let columns = [
        m.steer_rad.0.len(),
        m.gyro_v.0.len(),
        m.compass_rad.len(),
        m.battery_v.0.len(),
        m.given_speed_m_s.0.len(),
        m.given_steer_rad.0.len(),
        m.actuator_steer_rad.0.len(),
        m.brake.len(),
    ];
    if columns.iter().any(|&c| c != n) || !(m.fix.is_empty() || m.fix.len() == n) {
        return Err(format!("columns of unequal lengths ({n} times)"));
    }
    let counters = std::mem::take(&mut m.encoders).into_slots(vehicle)?;
    let speeds = std::mem::take(&mut m.wheel_speed_rad_s).into_slots(vehicle)?;
    if counters.iter().flatten().any(|c| c.delta.len() != n)
        || speeds.iter().flatten().any(|c| c.0.len() != n)
    {
        return Err("a wheel's column of another length".into());
    }
    let mut counts: [Option<u64>; 5] = [None; 5];
    let mut time = Time::from_nanos(m.t_ns);
    for k in 0..n {
        time = time + odocab_model::Duration::from_nanos(m.dt_ns[k]);
        let mut encoders = vehicle.per_wheel(|_| None);
        for (i, counter) in counters.iter().enumerate() {
            let Some(counter) = counter else { continue };
            let Some(d) = counter.delta[k] else { continue };
            let now = match counts[i] {
                Some(last) => last.wrapping_add(d as u64),
                None if d == 0 => counter
                    .first
                    .ok_or("an encoder column without its first count")?,
                None => return Err("an encoder column starts with a delta".into()),
            };
            counts[i] = Some(now);
            encoders.set(WHEEL_IDS[i], Some(now));
        }
        frames.push(SensorFrame {
            time,
            encoders,
            steer_rad: m.steer_rad.0[k],
            gyro_v: m.gyro_v.0[k],
            compass_rad: m.compass_rad[k],
            battery_v: m.battery_v.0[k],
            fix: m.fix.get(k).copied().flatten().map(FixMsg::fix),
        });
        let Some(brake) = m.brake[k] else { continue };
        let mut wheel_speed_rad_s = vehicle.per_wheel(|_| f64::NAN);
        for (i, column) in speeds.iter().enumerate() {
            if let Some(c) = column {
                wheel_speed_rad_s.set(WHEEL_IDS[i], c.0[k]);
            }
        }
        commands.push(CommandEntry {
            time,
            given: DriveCommand {
                front_speed_m_s: m.given_speed_m_s.0[k],
                steer_rad: m.given_steer_rad.0[k],
            },
            actuators: ActuatorCommand {
                wheel_speed_rad_s,
                steer_rad: m.actuator_steer_rad.0[k],
                brake,
            },
        });
    }
    Ok(())
}

/// Every estimator's belief at one time, by slot.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EstimatesMsg {
    t_ns: i64,
    x: NanColumn,
    y: NanColumn,
    theta: NanColumn,
    /// Upper triangle of each covariance: xx, xy, xθ, yy, yθ, θθ.
    covariance: Vec<Option<[Option<f64>; 6]>>,
}

const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

pub(super) fn write_estimates(out: &mut Vec<u8>, estimates: &[EstimateEntry]) -> Json {
    let Some(first) = estimates.first() else {
        return Ok(());
    };
    let slots = estimates
        .iter()
        .map(|e| usize::from(e.slot) + 1)
        .max()
        .unwrap_or(0);
    let mut m = EstimatesMsg {
        t_ns: first.time.as_nanos(),
        x: NanColumn(vec![f64::NAN; slots]),
        y: NanColumn(vec![f64::NAN; slots]),
        theta: NanColumn(vec![f64::NAN; slots]),
        covariance: vec![None; slots],
    };
    for e in estimates {
        let i = usize::from(e.slot);
        m.x.0[i] = e.pose.x;
        m.y.0[i] = e.pose.y;
        m.theta.0[i] = e.pose.theta;
        m.covariance[i] = e
            .covariance
            .map(|c| UPPER.map(|(r, k)| Some(c[3 * r + k]).filter(|v| v.is_finite())));
    }
    serde_json::to_writer(out, &m)
}

pub(super) fn read_estimates(data: &[u8], out: &mut Vec<EstimateEntry>) -> Result<(), String> {
    let m: EstimatesMsg = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let n = m.x.0.len();
    if m.y.0.len() != n || m.theta.0.len() != n || m.covariance.len() != n || n > 256 {
        return Err("columns of unequal lengths".into());
    }
    for i in 0..n {
        let covariance = m.covariance[i].map(|upper| {
            let mut c = [f64::NAN; 9];
            for (v, (r, k)) in upper.iter().zip(UPPER) {
                let v = v.unwrap_or(f64::NAN);
                c[3 * r + k] = v;
                c[3 * k + r] = v;
            }
            c
        });
        out.push(EstimateEntry {
            time: Time::from_nanos(m.t_ns),
            slot: i as u8,
            pose: Pose2::new(m.x.0[i], m.y.0[i], m.theta.0[i]),
            covariance,
        });
    }
    Ok(())
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthMsg {
    t_ns: i64,
    truth_t_ns: i64,
    #[serde(with = "nan_null")]
    x: f64,
    #[serde(with = "nan_null")]
    y: f64,
    #[serde(with = "nan_null")]
    theta: f64,
    #[serde(with = "nan_null")]
    path_length_m: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StatsMsg {
    t_ns: i64,
    cycles: u64,
    deadline_misses: u64,
    exceptions: [u64; 3],
    estimator_errors: u64,
    #[serde(with = "nan_null")]
    jitter_us: f64,
    #[serde(with = "nan_null")]
    max_jitter_us: f64,
    dropped: u64,
}

pub(super) fn write_truth(out: &mut Vec<u8>, t: &TruthEntry) -> Json {
    serde_json::to_writer(
        out,
        &TruthMsg {
            t_ns: t.time.as_nanos(),
            truth_t_ns: t.truth_time.as_nanos(),
            x: t.pose.x,
            y: t.pose.y,
            theta: t.pose.theta,
            path_length_m: t.path_length_m,
        },
    )
}

pub(super) fn read_truth(data: &[u8]) -> Result<TruthEntry, String> {
    let m: TruthMsg = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(TruthEntry {
        time: Time::from_nanos(m.t_ns),
        truth_time: Time::from_nanos(m.truth_t_ns),
        pose: Pose2::new(m.x, m.y, m.theta),
        path_length_m: m.path_length_m,
    })
}

pub(super) fn write_stats(out: &mut Vec<u8>, s: &StatsEntry) -> Json {
    serde_json::to_writer(
        out,
        &StatsMsg {
            t_ns: s.time.as_nanos(),
            cycles: s.cycles,
            deadline_misses: s.deadline_misses,
            exceptions: s.exceptions,
            estimator_errors: s.estimator_errors,
            jitter_us: s.jitter_us,
            max_jitter_us: s.max_jitter_us,
            dropped: s.dropped,
        },
    )
}

pub(super) fn read_stats(data: &[u8]) -> Result<StatsEntry, String> {
    let m: StatsMsg = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(StatsEntry {
        time: Time::from_nanos(m.t_ns),
        cycles: m.cycles,
        deadline_misses: m.deadline_misses,
        exceptions: m.exceptions,
        estimator_errors: m.estimator_errors,
        jitter_us: m.jitter_us,
        max_jitter_us: m.max_jitter_us,
        dropped: m.dropped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_is_json_and_names_its_fields() {
        for (name, _) in OWN_SCHEMAS {
            let text = schema_json(name).expect("schema");
            let v: serde_json::Value = serde_json::from_str(&text).expect(name);
            assert_eq!(v["title"], *name);
            assert!(
                v["properties"].as_object().is_some_and(|p| p.len() > 3),
                "{name}"
            );
        }
        assert!(schema_json("odocab.Nothing").is_none());
    }

    fn frame(k: i64, v: &Vehicle) -> SensorFrame {
        let mut encoders = v.per_wheel(|_| None);
        // A counter near the top of u64 wraps inside the batch; one wheel misses a reading.
        encoders.set(
            WheelId::RearLeft,
            Some(u64::MAX - 2).map(|c| c.wrapping_add(k as u64)),
        );
        if k != 3 {
            encoders.set(WheelId::RearRight, Some(12345 + 7 * k as u64));
        }
        SensorFrame {
            time: Time::from_nanos(1_234_567_890_123 + 2_000_000 * k),
            encoders,
            steer_rad: 0.1 + 0.2 * k as f64,
            gyro_v: if k == 2 { f64::NAN } else { 2.47008547008547 },
            compass_rad: (k == 0).then_some(-std::f64::consts::PI / 3.0),
            battery_v: 23.999999999999996,
            fix: (k % 2 == 1).then_some(PositionFix {
                x_m: 0.1 + 0.2 * k as f64,
                y_m: -1.0 / 3.0,
                sigma_m: (k == 3).then_some(2.5e-3),
            }),
        }
    }

    /// NaN-blind equality, bit for bit.
    fn same(a: &SensorFrame, b: &SensorFrame) -> bool {
        let bits = |x: f64| if x.is_nan() { u64::MAX } else { x.to_bits() };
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

    #[test]
    fn ticks_read_back_to_the_same_bits() {
        let v = Vehicle::cycab();
        let ticks: Vec<Tick> = (0..6)
            .map(|k| {
                let f = frame(k, &v);
                let c = (k != 4).then(|| CommandEntry {
                    time: f.time,
                    given: DriveCommand {
                        front_speed_m_s: 1.0 / 3.0,
                        steer_rad: -0.1,
                    },
                    actuators: ActuatorCommand {
                        wheel_speed_rad_s: v.per_wheel(|w| w.x_m / 7.0),
                        steer_rad: 0.25,
                        brake: k == 5,
                    },
                });
                (f, c)
            })
            .collect();
        let mut buf = Vec::new();
        write_ticks(&mut buf, &ticks).expect("written");
        let (mut frames, mut commands) = (Vec::new(), Vec::new());
        read_ticks(&buf, &v, &mut frames, &mut commands).expect("read");
        assert_eq!(frames.len(), 6);
        for ((f, c), back) in ticks.iter().zip(&frames) {
            assert!(same(f, back), "{f:?} != {back:?}");
            let _ = c;
        }
        let written: Vec<CommandEntry> = ticks.iter().filter_map(|(_, c)| *c).collect();
        assert_eq!(commands, written);
    }

    #[test]
    fn estimates_read_back_with_a_symmetric_covariance() {
        let c = [1.0, 0.1, 0.2, 0.1, 2.0, 0.3, 0.2, 0.3, 1.0 / 3.0];
        let es = [
            EstimateEntry {
                time: Time::from_nanos(5),
                slot: 0,
                pose: Pose2::new(1.0, 2.0, 0.1),
                covariance: None,
            },
            EstimateEntry {
                time: Time::from_nanos(5),
                slot: 1,
                pose: Pose2::new(0.1 + 0.2, -2.0, 3.0),
                covariance: Some(c),
            },
        ];
        let mut buf = Vec::new();
        write_estimates(&mut buf, &es).expect("written");
        let mut back = Vec::new();
        read_estimates(&buf, &mut back).expect("read");
        assert_eq!(back, es);
    }

    /// A batch without a fix leaves the column out, as every recording made before
    /// fixes existed did: such a batch reads back with no fix on any frame.
    #[test]
    fn a_batch_without_fixes_has_no_fix_column_and_reads_back_without_fixes() {
        let v = Vehicle::cycab();
        let ticks: Vec<Tick> = [0, 2, 4].iter().map(|&k| (frame(k, &v), None)).collect();
        let mut buf = Vec::new();
        write_ticks(&mut buf, &ticks).expect("written");
        let text = String::from_utf8(buf.clone()).expect("JSON");
        assert!(!text.contains("fix"), "{text}");
        let mut frames = Vec::new();
        read_ticks(&buf, &v, &mut frames, &mut Vec::new()).expect("read");
        assert_eq!(frames.len(), 3);
        assert!(frames.iter().all(|f| f.fix.is_none()));
        // And a batch of the old format, written by hand, reads the same way.
        let old = br#"{"t_ns":0,"dt_ns":[0,2],"encoders":{},"steer_rad":[0,0],"gyro_v":[0,0],"compass_rad":[null,null],"battery_v":[1,1],"given_speed_m_s":[0,0],"given_steer_rad":[0,0],"wheel_speed_rad_s":{},"actuator_steer_rad":[0,0],"brake":[null,null]}"#;
        let mut frames = Vec::new();
        read_ticks(old, &v, &mut frames, &mut Vec::new()).expect("old format");
        assert_eq!(frames.len(), 2);
        assert!(frames.iter().all(|f| f.fix.is_none()));
        let short = br#"{"t_ns":0,"dt_ns":[0,2],"encoders":{},"steer_rad":[0,0],"gyro_v":[0,0],"compass_rad":[null,null],"battery_v":[1,1],"given_speed_m_s":[0,0],"given_steer_rad":[0,0],"wheel_speed_rad_s":{},"actuator_steer_rad":[0,0],"brake":[null,null],"fix":[null]}"#;
        let e = read_ticks(short, &v, &mut Vec::new(), &mut Vec::new()).expect_err("short");
        assert!(e.contains("unequal"), "{e}");
    }

    #[test]
    fn a_wheel_the_vehicle_lacks_is_refused() {
        let tricycle = Vehicle::builtin("tricycle").expect("tricycle");
        let cycab = Vehicle::cycab();
        let mut buf = Vec::new();
        write_ticks(&mut buf, &[(frame(0, &cycab), None)]).expect("written");
        let e = read_ticks(&buf, &tricycle, &mut Vec::new(), &mut Vec::new())
            .expect_err("fl on a tricycle");
        assert!(e.contains("wheel fl"), "{e}");
    }

    #[test]
    fn columns_of_unequal_lengths_are_refused() {
        let v = Vehicle::cycab();
        let text = br#"{"t_ns":0,"dt_ns":[0,2],"encoders":{},"steer_rad":[0],"gyro_v":[0,0],"compass_rad":[null,null],"battery_v":[1,1],"given_speed_m_s":[0,0],"given_steer_rad":[0,0],"wheel_speed_rad_s":{},"actuator_steer_rad":[0,0],"brake":[null,null]}"#;
        let e = read_ticks(text, &v, &mut Vec::new(), &mut Vec::new()).expect_err("short column");
        assert!(e.contains("unequal"), "{e}");
    }
}
