//! odocab's values on Foxglove's standard schemas (`foxglove::schemas`, protobuf): what
//! the MCAP recorder writes and the live bridge publishes, so a recording and a live
//! vehicle look the same in Foxglove. The plane is z = 0 of Foxglove's `world` frame;
//! a heading θ is the rotation about z.

use foxglove::schemas::{
    log::Level, Color, CubePrimitive, FrameTransform, Log, Pose, PoseInFrame, Quaternion,
    SceneEntity, SceneUpdate, Timestamp, Vector3,
};
use odocab_model::{Pose2, Time, Vehicle};

/// The fixed frame the plane's poses are in.
pub const WORLD_FRAME: &str = "world";
/// The frame of the vehicle's reference point R (the true pose, where there is a truth,
/// else the best estimator's).
pub const VEHICLE_FRAME: &str = "base_link";

/// A runtime time as Foxglove's timestamp (times before the epoch clamp to it).
pub fn timestamp(t: Time) -> Timestamp {
    let nanos = u64::try_from(t.as_nanos()).unwrap_or(0);
    let sec = u32::try_from(nanos / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (nanos % 1_000_000_000) as u32)
}

/// A heading about z as a unit quaternion.
pub fn yaw_quaternion(theta: f64) -> Quaternion {
    let half = 0.5 * theta;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    }
}

/// A planar pose in 3D.
pub fn pose(p: Pose2) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        }),
        orientation: Some(yaw_quaternion(p.theta)),
    }
}

/// A pose of R in the world frame at `t`.
pub fn pose_in_frame(t: Time, p: Pose2) -> PoseInFrame {
    PoseInFrame {
        timestamp: Some(timestamp(t)),
        frame_id: WORLD_FRAME.to_string(),
        pose: Some(pose(p)),
    }
}

/// The transform placing `child` at `p` in `parent` at `t`.
pub fn frame_transform(t: Time, parent: &str, child: &str, p: Pose2) -> FrameTransform {
    FrameTransform {
        timestamp: Some(timestamp(t)),
        parent_frame_id: parent.to_string(),
        child_frame_id: child.to_string(),
        translation: Some(Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        }),
        rotation: Some(yaw_quaternion(p.theta)),
    }
}

/// The vehicle drawn in `frame_id` (attached to it, so it follows the frame's
/// transforms): its body over the wheels' footprint and one block per wheel at its
/// contact point, 1 cm thick.
pub fn vehicle_scene(t: Time, vehicle: &Vehicle, frame_id: &str) -> SceneUpdate {
    let wheels = vehicle.wheels();
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for w in wheels {
        x0 = x0.min(w.x_m - w.radius_m);
        x1 = x1.max(w.x_m + w.radius_m);
        y0 = y0.min(w.y_m - 0.1);
        y1 = y1.max(w.y_m + 0.1);
    }
    let cube = |x: f64, y: f64, sx: f64, sy: f64, color: Color| CubePrimitive {
        pose: Some(pose(Pose2::new(x, y, 0.0))),
        size: Some(Vector3 {
            x: sx,
            y: sy,
            z: 0.01,
        }),
        color: Some(color),
    };
    let body = Color {
        r: 0.2,
        g: 0.45,
        b: 0.8,
        a: 0.5,
    };
    let tyre = Color {
        r: 0.1,
        g: 0.1,
        b: 0.1,
        a: 0.9,
    };
    let mut cubes = vec![cube(
        0.5 * (x0 + x1),
        0.5 * (y0 + y1),
        x1 - x0,
        y1 - y0,
        body,
    )];
    cubes.extend(
        wheels
            .iter()
            .map(|w| cube(w.x_m, w.y_m, 2.0 * w.radius_m, 0.12, tyre)),
    );
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(t)),
            frame_id: frame_id.to_string(),
            id: vehicle.name().to_string(),
            frame_locked: true,
            cubes,
            ..SceneEntity::default()
        }],
    }
}

/// How serious a log line is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    /// What happened (a procedure's step, a reset).
    Info,
    /// Reported, handled (a type 1 exception, a refused request).
    Warning,
    /// A task ended by it (type 2).
    Error,
    /// The vehicle brakes (type 3).
    Fatal,
}

/// A log line from `name` at `t`.
pub fn log(t: Time, level: LogLevel, name: &str, message: &str) -> Log {
    let level = match level {
        LogLevel::Info => Level::Info,
        LogLevel::Warning => Level::Warning,
        LogLevel::Error => Level::Error,
        LogLevel::Fatal => Level::Fatal,
    };
    Log {
        timestamp: Some(timestamp(t)),
        level: level as i32,
        message: message.to_string(),
        name: name.to_string(),
        file: String::new(),
        line: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_quaternion_rotates_x_onto_the_heading() {
        let theta = 2.0;
        let q = yaw_quaternion(theta);
        // The image of (1, 0, 0) under q: (1 − 2(y² + z²), 2(xy + wz), 2(xz − wy)).
        let rx = 1.0 - 2.0 * (q.y * q.y + q.z * q.z);
        let ry = 2.0 * (q.x * q.y + q.w * q.z);
        assert!((rx - theta.cos()).abs() < 1e-15 && (ry - theta.sin()).abs() < 1e-15);
    }

    #[test]
    fn timestamps_split_nanoseconds() {
        let t = timestamp(Time::from_nanos(12_345_678_901));
        assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
        let before = timestamp(Time::from_nanos(-5));
        assert_eq!((before.sec(), before.nsec()), (0, 0));
    }

    #[test]
    fn the_scene_has_the_body_and_each_wheel() {
        let v = Vehicle::cycab();
        let scene = vehicle_scene(Time::ZERO, &v, VEHICLE_FRAME);
        let e = &scene.entities[0];
        assert_eq!(e.cubes.len(), 1 + v.wheels().len());
        assert!(e.frame_locked);
        let body = e.cubes[0].size.expect("size");
        assert!(body.x > v.wheelbase_m() && body.y > v.rear_track_m());
    }
}
