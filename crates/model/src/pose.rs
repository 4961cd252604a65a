//! Planar poses and body twists, and angle wrapping.

use std::f64::consts::{PI, TAU};

/// Wraps an angle into [−π, π).
pub fn wrap_angle(angle: f64) -> f64 {
    let wrapped = (angle + PI).rem_euclid(TAU) - PI;
    // rem_euclid can return TAU itself for tiny negative inputs.
    if wrapped >= PI {
        wrapped - TAU
    } else {
        wrapped
    }
}

/// A pose in the world frame: position of the reference point (the middle of the rear
/// axle, R) in metres and heading θ in radians, counter-clockwise from world x.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose2 {
    /// World x of R, m.
    pub x: f64,
    /// World y of R, m.
    pub y: f64,
    /// Heading θ, rad, not wrapped (so that turns can be counted).
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its three components.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose2 { x, y, theta }
    }

    /// The pose error `self − truth`, position in the world frame and heading wrapped.
    pub fn error_to(self, truth: Pose2) -> Pose2 {
        Pose2::new(
            self.x - truth.x,
            self.y - truth.y,
            wrap_angle(self.theta - truth.theta),
        )
    }
}

/// A rigid body's velocity expressed in the body frame at R: x forward, y left.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist2 {
    /// Forward velocity of R, m/s.
    pub vx: f64,
    /// Leftward velocity of R, m/s (non-zero when the rear wheels steer).
    pub vy: f64,
    /// Yaw rate θ̇, rad/s.
    pub omega: f64,
}

impl Twist2 {
    /// Velocity, in the body frame, of the body point at `(px, py)` from R.
    pub fn velocity_at(self, px: f64, py: f64) -> (f64, f64) {
        (self.vx - self.omega * py, self.vy + self.omega * px)
    }

    /// World-frame velocity of R (ẋ, ẏ) when the body's heading is `theta`.
    pub fn world_velocity(self, theta: f64) -> (f64, f64) {
        let (s, c) = theta.sin_cos();
        (c * self.vx - s * self.vy, s * self.vx + c * self.vy)
    }
}

/// The rigid motion (rotation φ about the origin, then translation) that best maps the
/// points `from` onto `to` in least squares, as a pose (x, y, φ) (Horn's closed form in
/// the plane; evo's `--align` without scale): `None` without points.
pub fn rigid_alignment(pairs: impl Iterator<Item = ([f64; 2], [f64; 2])> + Clone) -> Option<Pose2> {
    let (mut n, mut f, mut t) = (0.0, [0.0; 2], [0.0; 2]);
    for (a, b) in pairs.clone() {
        n += 1.0;
        f = [f[0] + a[0], f[1] + a[1]];
        t = [t[0] + b[0], t[1] + b[1]];
    }
    if n == 0.0 {
        return None;
    }
    let (f, t) = ([f[0] / n, f[1] / n], [t[0] / n, t[1] / n]);
    let (mut cos_sum, mut sin_sum) = (0.0, 0.0);
    for (a, b) in pairs {
        let (ax, ay, bx, by) = (a[0] - f[0], a[1] - f[1], b[0] - t[0], b[1] - t[1]);
        cos_sum += ax * bx + ay * by;
        sin_sum += ax * by - ay * bx;
    }
    let phi = sin_sum.atan2(cos_sum);
    let (s, c) = phi.sin_cos();
    Some(Pose2::new(
        t[0] - (c * f[0] - s * f[1]),
        t[1] - (s * f[0] + c * f[1]),
        phi,
    ))
}

impl Pose2 {
    /// A point given in this pose's frame, in the world frame.
    pub fn apply(self, point: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [
            self.x + c * point[0] - s * point[1],
            self.y + s * point[0] + c * point[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(-PI), -PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(-7.0 * TAU + 0.25) - 0.25).abs() < 1e-12);
        assert!(wrap_angle(-1e-300) < PI);
    }

    /// Just below −π, `angle + π` is a tiny negative number and `rem_euclid` rounds it
    /// up to 2π itself: the result must still land in [−π, π) on the same angle.
    #[test]
    fn an_angle_just_below_minus_pi_wraps_into_the_interval() {
        for angle in [
            (-PI).next_down(),
            (-PI).next_down().next_down(),
            (-3.0 * PI).next_down(),
        ] {
            let w = wrap_angle(angle);
            assert!((-PI..PI).contains(&w), "{angle} wrapped to {w}");
            let turns = (w - angle) / TAU;
            assert!(
                (turns - turns.round()).abs() < 1e-15,
                "{angle} wrapped to {w}"
            );
        }
    }

    /// (ẋ, ẏ) is the body velocity turned by θ: same speed, direction θ + atan2(vy, vx).
    #[test]
    fn world_velocity_is_the_body_velocity_turned_by_the_heading() {
        let twist = Twist2 {
            vx: 2.0,
            vy: -0.5,
            omega: 0.3,
        };
        let speed = twist.vx.hypot(twist.vy);
        for theta in [0.0, 0.7, -2.0, PI / 2.0, 3.0] {
            let direction = theta + twist.vy.atan2(twist.vx);
            let (x, y) = twist.world_velocity(theta);
            assert!((x - speed * direction.cos()).abs() < 1e-14, "{theta}: {x}");
            assert!((y - speed * direction.sin()).abs() < 1e-14, "{theta}: {y}");
        }
    }

    #[test]
    fn rigid_alignment_undoes_a_rigid_motion() {
        let motion = Pose2::new(3.0, -1.5, 0.7);
        let from = [[0.0, 0.0], [2.0, 0.5], [4.0, 3.0], [-1.0, 2.0]];
        let pairs = from.iter().map(|p| (*p, motion.apply(*p)));
        let found = rigid_alignment(pairs).expect("points");
        for (a, b) in [(found.x, 3.0), (found.y, -1.5), (found.theta, 0.7)] {
            assert!((a - b).abs() < 1e-12, "{found:?}");
        }
        assert!(rigid_alignment(std::iter::empty()).is_none());
    }

    /// A track in UTM coordinates sits millions of metres from the origin: the rotation
    /// must come from the points' spread about their centroids, not be lost in the
    /// offset (a known rotation recovered to 1e-10 rad).
    #[test]
    fn rigid_alignment_far_from_the_origin_keeps_its_precision() {
        let motion = Pose2::new(-12.5, 40.0, 0.02);
        let origin = [452_000.0, 5_411_000.0];
        let from: Vec<[f64; 2]> = (0..50)
            .map(|i| {
                let s = f64::from(i);
                [origin[0] + 3.0 * s, origin[1] + 40.0 * (0.1 * s).sin()]
            })
            .collect();
        let pairs = from.iter().map(|p| (*p, motion.apply(*p)));
        let found = rigid_alignment(pairs).expect("points");
        assert!((found.theta - motion.theta).abs() < 1e-10, "{found:?}");
    }

    #[test]
    fn error_to_wraps_heading_across_pi() {
        let e = Pose2::new(1.0, 2.0, PI - 0.1).error_to(Pose2::new(0.5, 2.5, -PI + 0.1));
        assert!((e.theta + 0.2).abs() < 1e-12);
        assert_eq!((e.x, e.y), (0.5, -0.5));
    }
}
