//! The wire messages (`docs/protocol.md`): JSON text frames over one WebSocket, each an
//! object whose `type` says which message it is. One enum per direction.
//!
//! Units: metres, radians (φ > 0 turns left, θ counter-clockwise), seconds (`t_s` is the
//! runtime's time, from its first frame), m/s, volts, microseconds where a name says
//! `_us`.

use odocab_model::{Pose2, Vehicle};
use odocab_runtime::event::Event;
use odocab_runtime::link::Notice;
use odocab_runtime::procedure::{Actuation, Outcome, Position};
use odocab_runtime::telemetry::EstimateSnapshot;
use odocab_runtime::{Catalogue, Telemetry};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize, Serializer};

/// The protocol's version number, in `hello` (raised on an incompatible change).
pub const PROTOCOL: u32 = 1;

/// A client's role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Sees everything, may e-stop; needs no token.
    Viewer,
    /// Holds control (with the token): drives, resets the e-stop, starts procedures.
    Driver,
}

/// The vehicle's command limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Top speed of F, |v_F|, m/s.
    pub max_speed_m_s: f64,
    /// Largest virtual front steering angle |φ|, rad.
    pub max_steer_rad: f64,
}

impl Limits {
    /// The limits of `vehicle`.
    pub fn of(vehicle: &Vehicle) -> Limits {
        Limits {
            max_speed_m_s: vehicle.top_speed_m_s(),
            max_steer_rad: vehicle.max_steer_rad(),
        }
    }
}

/// Server → client.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerMessage {
    /// The first message on every connection.
    Hello(Hello),
    /// The vehicle's state, at the telemetry rate.
    Telemetry(Box<TelemetryMessage>),
    /// After `take_control` or `release_control` (or a lost lock): the client's role now.
    Control {
        /// The new role.
        role: Role,
    },
    /// Something happened: a runtime notice or the server's own.
    Event(EventMessage),
    /// A message was refused; nothing changed.
    Error {
        /// What and why, for a person.
        message: String,
    },
}

/// The greeting: who the client is and what the vehicle accepts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Hello {
    /// The server's crate version.
    pub version: &'static str,
    /// The wire protocol's version ([`PROTOCOL`]).
    pub protocol: u32,
    /// Every connection starts as a viewer.
    pub role: Role,
    /// The procedures `procedure` accepts, by name.
    pub procedures: Vec<&'static str>,
    /// The command limits beyond which `drive` values are clamped.
    pub limits: Limits,
    /// Telemetry messages per second.
    pub telemetry_hz: f64,
    /// Without a fresh `drive` for this long the vehicle brakes, ms.
    pub command_timeout_ms: u64,
}

/// A pose of R: x, y in m, θ in rad; `cov` (3×3, row-major, m², m·rad, rad²) where the
/// estimator has one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PoseMessage {
    /// World x, m.
    pub x: f64,
    /// World y, m.
    pub y: f64,
    /// Heading θ, rad, not wrapped.
    pub theta: f64,
    /// Covariance of (x, y, θ), row-major; absent for a pose without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cov: Option<[f64; 9]>,
}

impl PoseMessage {
    fn of(pose: Pose2) -> PoseMessage {
        PoseMessage {
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
            cov: None,
        }
    }

    fn of_estimate(e: &EstimateSnapshot) -> PoseMessage {
        PoseMessage {
            cov: e.covariance.map(|c| {
                let mut rows = [0.0; 9];
                for (k, v) in rows.iter_mut().enumerate() {
                    *v = c[(k / 3, k % 3)];
                }
                rows
            }),
            ..PoseMessage::of(e.pose)
        }
    }
}

/// The three poses the map draws.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Poses {
    /// The simulator's ground truth (null on a real vehicle).
    pub truth: Option<PoseMessage>,
    /// The `odometry` estimator's pose.
    pub odometry: Option<PoseMessage>,
    /// The `ekf` estimator's pose, with `cov`.
    pub ekf: Option<PoseMessage>,
}

/// Every estimator's pose by name, serialized as a JSON object in the runtime's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimates(pub Vec<(&'static str, PoseMessage)>);

impl Serialize for Estimates {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, pose) in &self.0 {
            map.serialize_entry(name, pose)?;
        }
        map.end()
    }
}

/// One telemetry snapshot.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TelemetryMessage {
    /// Runtime time of the snapshot's frame, s.
    pub t_s: f64,
    /// Steering sensor φ, rad.
    pub steer_rad: f64,
    /// Last compass heading, rad (null before the first reading).
    pub compass_rad: Option<f64>,
    /// Battery pack voltage, V.
    pub battery_v: f64,
    /// Measured speed of R, m/s.
    pub speed_m_s: f64,
    /// The command in force: v_F, m/s (0 when braked).
    pub cmd_speed_m_s: f64,
    /// The command in force: φ, rad.
    pub cmd_steer_rad: f64,
    /// The e-stop is latched.
    pub estop: bool,
    /// Someone drives: a client holds control and the runtime sees fresh commands.
    pub driver: bool,
    /// A client holds control (whether or not its commands are fresh).
    pub driver_held: bool,
    /// The running procedure's name.
    pub procedure: &'static str,
    /// Where it is: a step's label, `start`, `controlled stop`, or `ended: OUTCOME`.
    pub step: String,
    /// What the actuators do.
    pub actuation: Actuation,
    /// The driver's `seq` of the command last sent to the actuators (null: none yet, or
    /// of a driver before).
    pub applied_seq: Option<u64>,
    /// That command's `t_ms`, as the client sent it (null without one).
    pub applied_t_ms: Option<f64>,
    /// Ticks run.
    pub cycle: u64,
    /// Deadline misses so far.
    pub deadline_misses: u64,
    /// This tick's start jitter, µs.
    pub jitter_us: f64,
    /// The largest start jitter so far, µs.
    pub max_jitter_us: f64,
    /// Exceptions so far by type: [type 1, type 2, type 3].
    pub exceptions: [u64; 3],
    /// The map's poses.
    pub pose: Poses,
    /// Every onboard estimator's pose, by name.
    pub estimates: Estimates,
}

/// Where the server's own state enters a telemetry message.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ServerView {
    /// A client holds control.
    pub driver_held: bool,
    /// The applied command's client `seq` and `t_ms`.
    pub applied: Option<(u64, Option<f64>)>,
}

impl TelemetryMessage {
    /// The message for snapshot `t`, names and labels from `catalogue`.
    pub fn new(t: &Telemetry, catalogue: &Catalogue, view: ServerView) -> TelemetryMessage {
        let estimates: Vec<(&'static str, PoseMessage)> = t
            .estimates
            .iter()
            .flatten()
            .map(|e| (e.name, PoseMessage::of_estimate(e)))
            .collect();
        let named = |name: &str| estimates.iter().find(|(n, _)| *n == name).map(|(_, p)| *p);
        let pose = Poses {
            truth: t.truth.map(PoseMessage::of),
            odometry: named("odometry").map(|p| PoseMessage { cov: None, ..p }),
            ekf: named("ekf"),
        };
        TelemetryMessage {
            t_s: t.t_s,
            steer_rad: t.steer_rad,
            compass_rad: t.compass_rad,
            battery_v: t.battery_v,
            speed_m_s: t.speed_m_s,
            cmd_speed_m_s: t.cmd_speed_m_s,
            cmd_steer_rad: t.cmd_steer_rad,
            estop: t.estop,
            driver: t.driver && view.driver_held,
            driver_held: view.driver_held,
            procedure: catalogue.name(t.procedure).unwrap_or("?"),
            step: step_label(catalogue, t.procedure, t.position),
            actuation: t.actuation,
            applied_seq: view.applied.map(|a| a.0),
            applied_t_ms: view.applied.and_then(|a| a.1),
            cycle: t.cycle,
            deadline_misses: t.deadline_misses,
            jitter_us: t.jitter_us,
            max_jitter_us: t.max_jitter_us,
            exceptions: t.exceptions,
            pose,
            estimates: Estimates(estimates),
        }
    }
}

/// How a procedure's position reads: the step's label, `start`, `controlled stop`,
/// `ended: done|stopped|failed|estopped`.
pub fn step_label(catalogue: &Catalogue, procedure: usize, position: Position) -> String {
    match position {
        Position::Start => "start".to_string(),
        Position::Step(i) => catalogue
            .get(procedure)
            .and_then(|a| a.steps.get(usize::from(i)))
            .map_or_else(|| format!("step {i}"), |s| s.label.clone()),
        Position::Stopping => "controlled stop".to_string(),
        Position::Ended(o) => format!("ended: {}", outcome_name(o)),
    }
}

fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Done => "done",
        Outcome::Stopped => "stopped",
        Outcome::Failed => "failed",
        Outcome::Estopped => "estopped",
    }
}

/// Why control was released.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReleaseReason {
    /// The driver sent `release_control`.
    Released,
    /// The driver's connection closed.
    Disconnected,
    /// The driver sent nothing for the idle time.
    Idle,
}

/// An `event`'s body: `kind` says which; every one has `t_s` (runtime time, s).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventMessage {
    /// The runtime raised an exception (once per episode).
    Exception {
        /// Runtime time, s.
        t_s: f64,
        /// Which (`steer_over_limit`, `sensor_fault`…).
        event: Event,
        /// Its type: 1 (reported), 2 (ends the task), 3 (fatal: braked).
        level: u8,
    },
    /// A procedure started.
    ProcedureStarted {
        /// Runtime time, s.
        t_s: f64,
        /// Its name.
        name: &'static str,
    },
    /// A procedure moved to another step.
    Step {
        /// Runtime time, s.
        t_s: f64,
        /// The procedure's name.
        name: &'static str,
        /// The step's label, or `controlled stop`.
        step: String,
        /// The event that moved it (null: an await was met).
        cause: Option<Event>,
    },
    /// A procedure ended.
    ProcedureEnded {
        /// Runtime time, s.
        t_s: f64,
        /// Its name.
        name: &'static str,
        /// `done`, `stopped`, `failed` or `estopped`.
        outcome: Outcome,
    },
    /// The runtime refused a request (a procedure while moving, a reset without e-stop).
    Refused {
        /// Runtime time, s.
        t_s: f64,
        /// Why.
        reason: &'static str,
    },
    /// The e-stop latch was cleared.
    EstopReset {
        /// Runtime time, s.
        t_s: f64,
    },
    /// A client pressed the e-stop.
    EstopRequested {
        /// Runtime time, s.
        t_s: f64,
        /// The role of the client that did.
        by: Role,
    },
    /// A client took control.
    ControlTaken {
        /// Runtime time, s.
        t_s: f64,
    },
    /// The driver let go (the vehicle brakes).
    ControlReleased {
        /// Runtime time, s.
        t_s: f64,
        /// How.
        reason: ReleaseReason,
    },
    /// The driver's command went beyond the limits; the runtime applies it clamped
    /// (sent when an episode of over-limit commands begins).
    CommandClamped {
        /// Runtime time, s.
        t_s: f64,
        /// The command's `seq`.
        seq: u64,
        /// v_F asked for, m/s.
        speed: f64,
        /// φ asked for, rad.
        steer: f64,
        /// v_F applied, m/s.
        applied_speed: f64,
        /// φ applied, rad.
        applied_steer: f64,
    },
    /// Teleop commands arrive more slowly than the command timeout, so the vehicle
    /// brakes between them (Foxglove's Teleop panel at its default 1 Hz).
    CommandsTooSlow {
        /// Runtime time, s.
        t_s: f64,
        /// Who sends them (`foxglove`).
        source: &'static str,
        /// The rate they arrive at, Hz.
        rate_hz: f64,
        /// The command timeout, ms.
        timeout_ms: u64,
    },
}

impl EventMessage {
    /// The event of a runtime notice (step labels from `catalogue`).
    pub fn of_notice(notice: Notice, catalogue: &Catalogue) -> EventMessage {
        match notice {
            Notice::Exception { t_s, event, level } => EventMessage::Exception {
                t_s,
                event,
                level: level.number(),
            },
            Notice::ProcedureStarted { t_s, name } => EventMessage::ProcedureStarted { t_s, name },
            Notice::Step {
                t_s,
                name,
                step,
                cause,
            } => EventMessage::Step {
                t_s,
                name,
                step: match (step, catalogue.index(name)) {
                    (Some(i), Some(p)) => step_label(catalogue, p, Position::Step(i)),
                    (Some(i), None) => format!("step {i}"),
                    (None, _) => "controlled stop".to_string(),
                },
                cause,
            },
            Notice::ProcedureEnded { t_s, name, outcome } => {
                EventMessage::ProcedureEnded { t_s, name, outcome }
            }
            Notice::Refused { t_s, reason } => EventMessage::Refused { t_s, reason },
            Notice::EstopReset { t_s } => EventMessage::EstopReset { t_s },
        }
    }
}

/// Client → server.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientMessage {
    /// Asks to drive, with the driver token.
    TakeControl {
        /// The driver token the server printed.
        token: String,
    },
    /// Lets go of control (the vehicle brakes).
    ReleaseControl,
    /// The driver's command, sent continuously (20 Hz).
    Drive {
        /// Increases with every command; an older one is dropped.
        seq: u64,
        /// v_F, m/s (+ forward).
        speed: f64,
        /// φ, rad (+ left).
        steer: f64,
        /// The client's clock when it sent the command, ms (echoed as `applied_t_ms`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        t_ms: Option<f64>,
    },
    /// Emergency stop: taken from anyone, latches.
    Estop,
    /// Clears the e-stop: the driver only, with the token.
    Reset {
        /// The driver token.
        token: String,
    },
    /// Starts a procedure by name (the driver only; the vehicle at rest, braked or
    /// commanded to zero speed).
    Procedure {
        /// Its name, one of `hello`'s `procedures`.
        name: String,
    },
    /// A controlled stop of the running procedure (the driver only).
    Stop,
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::{json, Value};

    fn value(m: &ServerMessage) -> Value {
        serde_json::to_value(m).expect("serializes")
    }

    #[test]
    fn server_messages_carry_their_type_and_events_their_kind() {
        let e = ServerMessage::Event(EventMessage::Exception {
            t_s: 1.5,
            event: Event::SteerOverLimit,
            level: 2,
        });
        assert_eq!(
            value(&e),
            json!({"type": "event", "kind": "exception", "t_s": 1.5,
                   "event": "steer_over_limit", "level": 2})
        );
        let c = ServerMessage::Control { role: Role::Driver };
        assert_eq!(value(&c), json!({"type": "control", "role": "driver"}));
        let r = ServerMessage::Event(EventMessage::ControlReleased {
            t_s: 0.0,
            reason: ReleaseReason::Disconnected,
        });
        assert_eq!(value(&r)["reason"], "disconnected");
    }

    #[test]
    fn telemetry_has_the_documented_shape() {
        let catalogue = Catalogue::shipped().expect("catalogue");
        let t = Telemetry {
            truth: Some(Pose2 {
                x: 1.0,
                y: 2.0,
                theta: 0.5,
            }),
            ..Telemetry::default()
        };
        let m = ServerMessage::Telemetry(Box::new(TelemetryMessage::new(
            &t,
            &catalogue,
            ServerView::default(),
        )));
        let v = value(&m);
        assert_eq!(v["type"], "telemetry");
        assert_eq!(
            v["pose"]["truth"],
            json!({"x": 1.0, "y": 2.0, "theta": 0.5})
        );
        assert!(v["pose"]["ekf"].is_null() && v["compass_rad"].is_null());
        assert_eq!(v["actuation"], "brake");
        assert_eq!(v["step"], "start");
        assert_eq!(v["exceptions"], json!([0, 0, 0]));
        assert!(v["estimates"].as_object().expect("object").is_empty());
    }

    #[test]
    fn client_messages_parse_and_bad_fields_do_not() {
        let ok: ClientMessage =
            serde_json::from_str(r#"{"type":"drive","seq":3,"speed":0.5,"steer":-0.1}"#)
                .expect("drive");
        assert_eq!(
            ok,
            ClientMessage::Drive {
                seq: 3,
                speed: 0.5,
                steer: -0.1,
                t_ms: None
            }
        );
        let integer: ClientMessage =
            serde_json::from_str(r#"{"type":"drive","seq":3,"speed":1,"steer":0,"t_ms":12}"#)
                .expect("integers are numbers");
        assert!(matches!(
            integer,
            ClientMessage::Drive { t_ms: Some(_), .. }
        ));
        for bad in [
            r#"{"type":"drive","seq":3,"speed":"fast","steer":0}"#,
            r#"{"type":"drive","seq":3,"steer":0}"#,
            r#"{"type":"drive","seq":3,"speed":NaN,"steer":0}"#,
            r#"{"type":"drive","seq":3,"speed":1e400,"steer":0}"#,
            r#"{"type":"drive","seq":3,"speed":null,"steer":0}"#,
            r#"{"type":"drive","seq":-1,"speed":0,"steer":0}"#,
            r#"{"type":"drive","seq":1.5,"speed":0,"steer":0}"#,
            r#"{"type":"fly"}"#,
            r#"{"speed":1}"#,
            r#"[1,2]"#,
        ] {
            assert!(serde_json::from_str::<ClientMessage>(bad).is_err(), "{bad}");
        }
        let estop: ClientMessage = serde_json::from_str(r#"{"type":"estop"}"#).expect("estop");
        assert_eq!(estop, ClientMessage::Estop);
    }
}
