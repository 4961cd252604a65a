//! What the bridge publishes, on a Foxglove context of its own: the frames, the poses,
//! the vehicle's outline, the log and the dashboard's quantities (`docs/foxglove.md`).

use crate::protocol::step_label;
use foxglove::schemas::{FrameTransform, Log, PoseInFrame, SceneUpdate};
use foxglove::{Channel, Context, FoxgloveError, RawChannel, Schema, SinkId};
use odocab_log::foxglove_msgs::{
    frame_transform, log, pose_in_frame, vehicle_scene, LogLevel, VEHICLE_FRAME, WORLD_FRAME,
};
use odocab_model::{Pose2, Time, Vehicle};
use odocab_runtime::procedure::Actuation;
use odocab_runtime::{Catalogue, Telemetry};
use serde::Serialize;
use serde_json::Value;
use std::sync::{Arc, Mutex, PoisonError};

// The recordings' topics, so a live vehicle and its recording look the same in Foxglove:
// `/tf` (world → base_link, world → each estimator), `/odocab/vehicle` (the outline on
// base_link), `/odocab/log` (the runtime's events and the bridge's own messages),
// `/odocab/pose/NAME` (an estimator's, or `truth`'s, pose of R).
pub use odocab_log::recording::topics::{
    LOG as LOG_TOPIC, POSE_PREFIX as POSE_TOPIC_PREFIX, SCENE as SCENE_TOPIC, TF as TF_TOPIC,
};
/// The dashboard's quantities, JSON.
pub const DASHBOARD_TOPIC: &str = "/odocab/dashboard";
/// The `name` of the bridge's own log lines (the runtime's are `odocab`).
pub const BRIDGE_LOG_NAME: &str = "foxglove-bridge";
/// The dashboard channel's schema name.
pub const DASHBOARD_SCHEMA_NAME: &str = "odocab.Dashboard";

/// The dashboard channel's JSON Schema (its properties are [`Dashboard`]'s fields).
pub const DASHBOARD_SCHEMA: &str = r#"{
  "title": "odocab.Dashboard",
  "description": "The dashboard's instruments and state, at the telemetry rate",
  "type": "object",
  "properties": {
    "t_s": {"type": "number", "description": "runtime time, s"},
    "steer_rad": {"type": "number", "description": "steering sensor phi, rad (+ left)"},
    "compass_rad": {"type": ["number", "null"], "description": "last compass heading, rad"},
    "battery_v": {"type": "number", "description": "battery pack voltage, V"},
    "speed_m_s": {"type": "number", "description": "measured speed of R, m/s"},
    "cmd_speed_m_s": {"type": "number", "description": "command in force: v_F, m/s"},
    "cmd_steer_rad": {"type": "number", "description": "command in force: phi, rad"},
    "estop": {"type": "boolean", "description": "the e-stop is latched"},
    "driver": {"type": "boolean", "description": "someone drives with fresh commands"},
    "driver_held": {"type": "boolean", "description": "a client holds control"},
    "teleop": {"type": "boolean", "description": "the Foxglove bridge holds control"},
    "procedure": {"type": "string", "description": "the running procedure"},
    "step": {"type": "string", "description": "its step"},
    "actuation": {"type": "string", "enum": ["brake", "decelerate", "drive_by_driver", "drive_by_script"]}
  }
}"#;

/// One message of [`DASHBOARD_TOPIC`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct Dashboard<'a> {
    pub t_s: f64,
    pub steer_rad: f64,
    pub compass_rad: Option<f64>,
    pub battery_v: f64,
    pub speed_m_s: f64,
    pub cmd_speed_m_s: f64,
    pub cmd_steer_rad: f64,
    pub estop: bool,
    pub driver: bool,
    pub driver_held: bool,
    pub teleop: bool,
    pub procedure: &'a str,
    pub step: String,
    pub actuation: Actuation,
}

/// The server's state beside a snapshot.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct View {
    pub driver_held: bool,
    pub teleop: bool,
}

/// The bridge's channels.
pub(crate) struct Topics {
    tf: Channel<FrameTransform>,
    scene: Channel<SceneUpdate>,
    log: Channel<Log>,
    dashboard: Arc<RawChannel>,
    /// One per estimator seen, made when first seen (the names come with telemetry).
    poses: Mutex<Vec<(&'static str, Channel<PoseInFrame>)>>,
    context: Arc<Context>,
    vehicle: Vehicle,
    /// Runtime time 0 on the Unix clock, ns: stamps read as wall time in Foxglove.
    epoch_ns: i64,
}

impl Topics {
    /// The channels on `context`; runtime time `t_s` is now.
    pub(crate) fn new(
        context: &Arc<Context>,
        vehicle: Vehicle,
        t_s: f64,
    ) -> Result<Topics, FoxgloveError> {
        let now_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
        let dashboard = context
            .channel_builder(DASHBOARD_TOPIC)
            .message_encoding("json")
            .schema(Schema::new(
                DASHBOARD_SCHEMA_NAME,
                "jsonschema",
                DASHBOARD_SCHEMA.as_bytes(),
            ))
            .build_raw()?;
        Ok(Topics {
            tf: context.channel_builder(TF_TOPIC).build(),
            scene: context.channel_builder(SCENE_TOPIC).build(),
            log: context.channel_builder(LOG_TOPIC).build(),
            dashboard,
            poses: Mutex::new(Vec::new()),
            context: context.clone(),
            vehicle,
            epoch_ns: now_ns.saturating_sub(odocab_model::Duration::from_secs_f64(t_s).as_nanos()),
        })
    }

    pub(crate) fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Runtime time `t_s` as the stamp of a message.
    fn time(&self, t_s: f64) -> Time {
        let t = odocab_model::Duration::from_secs_f64(t_s.max(0.0)).as_nanos();
        Time::from_nanos(self.epoch_ns.saturating_add(t))
    }

    /// Whether `id` is the scene's channel (a new subscriber gets the outline at once).
    pub(crate) fn is_scene(&self, id: foxglove::ChannelId) -> bool {
        self.scene.id() == id
    }

    /// The vehicle's outline, to one sink or every subscriber.
    pub(crate) fn publish_scene(&self, t_s: f64, sink: Option<SinkId>) {
        let scene = vehicle_scene(self.time(t_s), &self.vehicle, VEHICLE_FRAME);
        self.scene.log_to_sink(&scene, sink);
    }

    /// A log line of the bridge's own.
    pub(crate) fn log(&self, t_s: f64, level: LogLevel, message: &str) {
        self.log
            .log(&log(self.time(t_s), level, BRIDGE_LOG_NAME, message));
    }

    /// A server `event` message (JSON text, as the dashboard gets it) as a log line.
    pub(crate) fn event(&self, json: &str) {
        if let Some((t_s, level, message)) = render_event(json) {
            self.log
                .log(&log(self.time(t_s), level, "odocab", &message));
        }
    }

    /// One telemetry snapshot on every channel but the scene's.
    pub(crate) fn publish(&self, t: &Telemetry, catalogue: &Catalogue, view: View) {
        let at = self.time(t.t_s);
        let estimates: Vec<(&'static str, Pose2)> = t
            .estimates
            .iter()
            .flatten()
            .map(|e| (e.name, e.pose))
            .collect();
        // The vehicle's frame is the truth where there is one, else the best estimator's.
        let body = t.truth.or_else(|| {
            estimates
                .iter()
                .find(|(n, _)| *n == "ekf")
                .or(estimates.first())
                .map(|(_, p)| *p)
        });
        if let Some(p) = body {
            self.tf
                .log(&frame_transform(at, WORLD_FRAME, VEHICLE_FRAME, p));
        }
        for (name, p) in &estimates {
            self.tf.log(&frame_transform(at, WORLD_FRAME, name, *p));
        }
        {
            let mut poses = self.poses.lock().unwrap_or_else(PoisonError::into_inner);
            let named = t.truth.map(|p| ("truth", p)).into_iter().chain(estimates);
            for (name, p) in named {
                let channel = match poses.iter().position(|(n, _)| *n == name) {
                    Some(i) => &poses[i].1,
                    None => {
                        let c = self
                            .context
                            .channel_builder(format!("{POSE_TOPIC_PREFIX}{name}"))
                            .build();
                        poses.push((name, c));
                        &poses[poses.len() - 1].1
                    }
                };
                channel.log(&pose_in_frame(at, p));
            }
        }
        if self.dashboard.has_sinks() {
            let d = Dashboard {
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
                teleop: view.teleop,
                procedure: catalogue.name(t.procedure).unwrap_or("?"),
                step: step_label(catalogue, t.procedure, t.position),
                actuation: t.actuation,
            };
            if let Ok(bytes) = serde_json::to_vec(&d) {
                self.dashboard.log(&bytes);
            }
        }
    }
}

/// An `event` (`{"type":"event","kind":…,"t_s":…,…}`) as its time, level and one line:
/// the kind, then the other fields as `key=value`.
pub(crate) fn render_event(json: &str) -> Option<(f64, LogLevel, String)> {
    let v: Value = serde_json::from_str(json).ok()?;
    let fields = v.as_object()?;
    let kind = fields.get("kind")?.as_str()?;
    let level = match kind {
        "exception" => match fields.get("level").and_then(Value::as_u64) {
            Some(3) => LogLevel::Fatal,
            Some(2) => LogLevel::Error,
            _ => LogLevel::Warning,
        },
        "refused" | "estop_requested" | "command_clamped" => LogLevel::Warning,
        _ => LogLevel::Info,
    };
    let details: Vec<String> = fields
        .iter()
        .filter(|(k, _)| !matches!(k.as_str(), "type" | "kind" | "t_s"))
        .map(|(k, v)| match v {
            Value::String(s) => format!("{k}={s}"),
            other => format!("{k}={other}"),
        })
        .collect();
    let kind = kind.replace('_', " ");
    let line = if details.is_empty() {
        kind
    } else {
        format!("{kind}: {}", details.join(", "))
    };
    let t_s = fields.get("t_s").and_then(Value::as_f64).unwrap_or(0.0);
    Some((t_s, level, line))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_names_every_field_and_no_other() {
        let schema: Value = serde_json::from_str(DASHBOARD_SCHEMA).expect("schema is JSON");
        let properties = schema["properties"].as_object().expect("properties");
        let d = Dashboard {
            t_s: 1.0,
            steer_rad: 0.1,
            compass_rad: None,
            battery_v: 24.0,
            speed_m_s: 0.5,
            cmd_speed_m_s: 0.5,
            cmd_steer_rad: 0.0,
            estop: false,
            driver: true,
            driver_held: true,
            teleop: true,
            procedure: "manual",
            step: "drive".into(),
            actuation: Actuation::DriveByDriver,
        };
        let v = serde_json::to_value(&d).expect("serializes");
        let keys: Vec<&String> = v.as_object().expect("object").keys().collect();
        let named: Vec<&String> = properties.keys().collect();
        assert_eq!(keys, named);
        assert_eq!(v["actuation"], "drive_by_driver");
    }

    #[test]
    fn events_read_as_one_line_at_their_level() {
        let (t, level, line) = render_event(
            r#"{"type":"event","kind":"exception","t_s":1.5,"event":"steer_over_limit","level":2}"#,
        )
        .expect("event");
        assert_eq!((t, level), (1.5, LogLevel::Error));
        assert_eq!(line, "exception: event=steer_over_limit, level=2");
        let (_, level, line) =
            render_event(r#"{"type":"event","kind":"control_taken","t_s":0}"#).expect("event");
        assert_eq!((level, line.as_str()), (LogLevel::Info, "control taken"));
        assert!(render_event("not json").is_none());
        assert!(render_event(r#"{"type":"error","message":"x"}"#).is_none());
    }
}
