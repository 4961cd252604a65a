//! Odometry on synthetic paths: only integration error, exact-arc exact on an arc,
//! Jacobians against finite differences, graceful loss of wheels.

mod common;
use common::{close, four_ws};
use odocab_model::odometry::{integrate, jacobians};
use odocab_model::wheel_law::linkage_steer_angles;
use odocab_model::{
    motion, wheel_commands, Increment, Integration, PerWheel, Pose2, SeedOdometry, SteerGeometry,
    Vehicle, WheelId, WheelLaw, WheelOdometry,
};

/// Drive a constant (v_F, φ) for `steps` samples of `dt`, feeding the seed's odometry
/// the exact rear wheel rotations of rolling without slip.
fn seed_run(v: &Vehicle, vf: f64, phi: f64, dt: f64, steps: usize, how: Integration) -> Pose2 {
    let odo = SeedOdometry::new(v);
    let cmds = wheel_commands(v, WheelLaw::Separate, vf, phi);
    let rl = cmds.get(WheelId::RearLeft).expect("rl").speed_rad_s * dt;
    let rr = cmds.get(WheelId::RearRight).expect("rr").speed_rad_s * dt;
    let mut pose = Pose2::default();
    for _ in 0..steps {
        pose = integrate(pose, odo.increment(rl, rr, phi).expect("finite"), how);
    }
    pose
}

/// Where R really is after time t on the constant arc (closed form).
fn arc_truth(v: &Vehicle, vf: f64, phi: f64, t: f64) -> Pose2 {
    let m = motion(v, vf, phi);
    let (w, beta) = (m.twist.omega, m.rear_angle);
    let theta = w * t;
    let rho = m.rear_speed / w;
    // R's travel direction is θ + β; it turns at rate ω.
    Pose2::new(
        rho * ((theta + beta).sin() - beta.sin()),
        -rho * ((theta + beta).cos() - beta.cos()),
        theta,
    )
}

#[test]
fn straight_line_is_exact() {
    let v = Vehicle::cycab();
    let p = seed_run(&v, 1.5, 0.0, 0.002, 5000, Integration::Midpoint);
    assert!(close(p.x, 15.0, 1e-12) && p.y == 0.0 && p.theta == 0.0);
}

/// With k = 0 (rear axle not steered) the seed's rear-encoder formula is the exact
/// inverse, so the exact-arc form is exact on the arc and the midpoint form is off by
/// its O(Δθ²) chord error only.
#[test]
fn exact_arc_is_exact_on_a_constant_arc() {
    let v = four_ws(1.2, 0.95, 0.2, 0.0, 25.0);
    let (vf, phi, dt, n) = (2.0, 0.3, 0.002, 10_000);
    let truth = arc_truth(&v, vf, phi, dt * n as f64);
    let exact = seed_run(&v, vf, phi, dt, n, Integration::ExactArc).error_to(truth);
    assert!(exact.x.hypot(exact.y) < 1e-9, "exact arc off by {exact:?}");
    assert!(exact.theta.abs() < 1e-10);
    let mid = seed_run(&v, vf, phi, dt, n, Integration::Midpoint).error_to(truth);
    let mid_err = mid.x.hypot(mid.y);
    assert!(
        mid_err > 1e-9 && mid_err < 1e-4,
        "midpoint off by {mid_err}"
    );
    // A coarser step is worse by about the square of the ratio.
    let coarse = seed_run(&v, vf, phi, dt * 10.0, n / 10, Integration::Midpoint).error_to(truth);
    let ratio = coarse.x.hypot(coarse.y) / mid_err;
    assert!((50.0..200.0).contains(&ratio), "ratio {ratio}");
}

/// The seed's formula on a steered rear axle: Δθ* from the rear wheels under-reads the
/// turn because the differential formula ignores that the rear wheels are steered. The
/// least-squares odometry inverts the model exactly.
#[test]
fn on_the_cycab_least_squares_odometry_follows_the_arc_and_seeds_does_not() {
    let v = four_ws(1.2, 0.95, 0.2, 1.0, 23.0);
    let (vf, phi, dt, n) = (1.5, 0.3, 0.002, 5_000);
    let truth = arc_truth(&v, vf, phi, dt * n as f64);
    let odo = WheelOdometry::new(&v);
    let rot: PerWheel<Option<f64>> =
        wheel_commands(&v, WheelLaw::Separate, vf, phi).map(|_, c| Some(c.speed_rad_s * dt));
    let mut pose = Pose2::default();
    for _ in 0..n {
        let step = odo.increment(&rot, phi).expect("four wheels");
        pose = integrate(pose, step.increment, Integration::ExactArc);
    }
    let e = pose.error_to(truth);
    assert!(e.x.hypot(e.y) < 1e-9 && e.theta.abs() < 1e-10, "{e:?}");
    let seed = seed_run(&v, vf, phi, dt, n, Integration::ExactArc).error_to(truth);
    assert!(seed.theta.abs() > 0.01, "the seed's heading error {seed:?}");
}

#[test]
fn losing_wheels_degrades_gracefully() {
    let v = four_ws(1.2, 0.95, 0.2, 1.0, 23.0);
    let (vf, phi, dt) = (1.0, -0.2, 0.002);
    let full: PerWheel<Option<f64>> =
        wheel_commands(&v, WheelLaw::Separate, vf, phi).map(|_, c| Some(c.speed_rad_s * dt));
    let odo = WheelOdometry::new(&v);
    let reference = odo.increment(&full, phi).expect("four").increment;
    for missing in [
        vec![WheelId::FrontLeft],
        vec![WheelId::FrontLeft, WheelId::RearRight],
        vec![WheelId::FrontLeft, WheelId::FrontRight, WheelId::RearRight],
    ] {
        let mut some = full;
        for id in &missing {
            some.set(*id, None);
        }
        let step = odo.increment(&some, phi).expect("some wheels remain");
        assert_eq!(step.wheels_used, 4 - missing.len());
        assert!(close(step.increment.ds, reference.ds, 1e-12));
        assert!(close(step.increment.dtheta, reference.dtheta, 1e-12));
        assert_eq!(step.yaw_from_wheels, missing.len() < 3);
    }
    let none = full.map(|_, _| None);
    assert!(odo.increment(&none, phi).is_err());
    let mut nan = full;
    nan.set(WheelId::RearLeft, Some(f64::NAN));
    assert!(odo.increment(&nan, phi).is_err());
}

#[test]
fn seed_odometry_refuses_non_finite_input() {
    let odo = SeedOdometry::new(&Vehicle::cycab());
    assert!(odo.increment(f64::NAN, 0.0, 0.0).is_err());
    assert!(odo.increment(0.0, f64::INFINITY, 0.0).is_err());
    assert!(odo.increment(0.0, 0.0, f64::NAN).is_err());
}

/// The Jacobians against central finite differences, both integration forms, including
/// a tiny Δθ where the exact arc switches to its series.
#[test]
fn jacobians_match_finite_differences() {
    let pose = Pose2::new(1.0, -2.0, 0.7);
    for how in [Integration::Midpoint, Integration::ExactArc] {
        for inc in [
            Increment {
                ds: 0.05,
                dtheta: 0.02,
                beta: -0.1,
            },
            Increment {
                ds: -0.3,
                dtheta: 0.9,
                beta: 0.2,
            },
            Increment {
                ds: 0.01,
                dtheta: 1e-6,
                beta: 0.0,
            },
        ] {
            let (jp, ji) = jacobians(pose, inc, how);
            let h = 1e-6;
            let f = |p: Pose2, i: Increment| {
                let q = integrate(p, i, how);
                [q.x, q.y, q.theta]
            };
            for col in 0..3 {
                let (mut pp, mut pm) = (pose, pose);
                let (mut ip, mut im) = (inc, inc);
                match col {
                    0 => {
                        pp.x += h;
                        pm.x -= h;
                        ip.ds += h;
                        im.ds -= h;
                    }
                    1 => {
                        pp.y += h;
                        pm.y -= h;
                        ip.dtheta += h;
                        im.dtheta -= h;
                    }
                    _ => {
                        pp.theta += h;
                        pm.theta -= h;
                        ip.beta += h;
                        im.beta -= h;
                    }
                }
                let (a, b) = (f(pp, inc), f(pm, inc));
                let (c, d) = (f(pose, ip), f(pose, im));
                for row in 0..3 {
                    let dp = (a[row] - b[row]) / (2.0 * h);
                    let di = (c[row] - d[row]) / (2.0 * h);
                    assert!(
                        (jp[(row, col)] - dp).abs() < 1e-7,
                        "{how:?} pose ({row},{col})"
                    );
                    assert!(
                        (ji[(row, col)] - di).abs() < 1e-7,
                        "{how:?} inc ({row},{col})"
                    );
                }
            }
        }
    }
}

#[test]
fn a_reused_steer_geometry_gives_the_same_increment() {
    let v = Vehicle::cycab();
    let phi = 0.2;
    let odo = WheelOdometry::new(&v);
    let rotations: PerWheel<Option<f64>> =
        wheel_commands(&v, WheelLaw::Separate, 1.5, phi).map(|_, c| Some(c.speed_rad_s * 0.002));
    let geometry = SteerGeometry::unset().at(&v, phi);
    assert_eq!(geometry, SteerGeometry::new(&v, phi));
    let direct = odo.increment(&rotations, phi).expect("four wheels");
    let reused = odo
        .increment_with(&rotations, &geometry.at(&v, phi))
        .expect("four wheels");
    assert_eq!(direct, reused);
    // Another φ is computed afresh; no geometry yet is refused, not used.
    assert_eq!(geometry.at(&v, -0.1), SteerGeometry::new(&v, -0.1));
    assert!(odo
        .increment_with(&rotations, &SteerGeometry::unset())
        .is_err());
}

/// The seed's travel angle is R's true one, sign included: β = −kφ, so on a
/// four-wheel-steering vehicle turning left (φ > 0) R moves to the right of its heading
/// (digest §6), and not at all sideways with k = 0.
#[test]
fn the_seed_odometry_moves_r_along_its_true_travel_angle() {
    for (k, phi) in [(1.0, 0.3), (1.0, -0.2), (0.5, 0.25), (0.0, 0.3)] {
        let v = four_ws(1.2, 0.95, 0.2, k, 23.0);
        let inc = SeedOdometry::new(&v)
            .increment(1.0, 1.2, phi)
            .expect("finite");
        let truth = motion(&v, 1.0, phi).rear_angle;
        assert!(
            close(inc.beta, truth, 1e-15),
            "k {k} φ {phi}: {} vs {truth}",
            inc.beta
        );
        assert!(close(inc.beta, -k * phi, 1e-15));
    }
    // Turning left on the Cycab: the first metre ends to the right of R's heading.
    let v = four_ws(1.2, 0.95, 0.2, 1.0, 23.0);
    let step = SeedOdometry::new(&v)
        .increment(1.0, 1.0, 0.3)
        .expect("finite");
    let end = integrate(Pose2::default(), step, Integration::ExactArc);
    assert!(end.y < 0.0 && end.x > 0.0, "{end:?}");
}

/// Two wheels on the same side going straight travel the same line: their measurements
/// say nothing about turning, so Δθ comes from the steering angle (0 here), Δs is the
/// mean of their travels and the residual the RMS of their disagreement.
#[test]
fn two_wheels_on_one_side_going_straight_take_the_yaw_from_the_steering() {
    let v = Vehicle::cycab();
    let odo = WheelOdometry::new(&v);
    let (front, rear) = (0.0102, 0.0098); // travels, m: one wheel slips a little
    let mut rotations: PerWheel<Option<f64>> = v.per_wheel(|_| None);
    for (id, travel) in [(WheelId::FrontLeft, front), (WheelId::RearLeft, rear)] {
        let radius = v.wheel(id).expect("wheel").radius_m;
        rotations.set(id, Some(travel / radius));
    }
    let step = odo.increment(&rotations, 0.0).expect("two wheels");
    assert!(!step.yaw_from_wheels);
    assert_eq!(step.wheels_used, 2);
    assert_eq!(step.increment.dtheta, 0.0);
    assert!(
        close(step.increment.ds, (front + rear) / 2.0, 1e-14),
        "{step:?}"
    );
    // Each wheel is off the mean by half the difference.
    assert!(
        close(step.residual_m, (front - rear) / 2.0, 1e-12),
        "{step:?}"
    );
}

/// det/(Σa² + Σb²)² of the least-squares normal equations of the wheels `ids`, whose
/// rows are d_i = Δs·cos(δ_i − β) + Δθ·(x_i sin δ_i − y_i cos δ_i).
fn relative_determinant(v: &Vehicle, phi: f64, ids: &[WheelId]) -> f64 {
    let beta = v.axle_angles(phi).1;
    let angles = linkage_steer_angles(v, phi);
    let (mut saa, mut sab, mut sbb) = (0.0, 0.0, 0.0);
    for w in v.wheels().iter().filter(|w| ids.contains(&w.id)) {
        let delta = angles.get(w.id).expect("wheel");
        let (a, b) = (
            (delta - beta).cos(),
            w.x_m * delta.sin() - w.y_m * delta.cos(),
        );
        (saa, sab, sbb) = (saa + a * a, sab + a * b, sbb + b * b);
    }
    (saa * sbb - sab * sab) / (saa + sbb).powi(2)
}

/// Two wheels on the same side at a tiny steering angle nearly travel the same line:
/// below the relative determinant 1e-9 they cannot separate turning from rolling and
/// the yaw comes from the steering; at ten times the angle (a hundred times the
/// determinant) it comes from the wheels. Both give the model's motion. A wide vehicle
/// (6 m, a straddle carrier: Σb² ≫ Σa²) and a narrow one (0.1 m: Σb² ≪ Σa²) test the
/// determinant's scale from both sides.
#[test]
fn nearly_parallel_wheels_take_the_yaw_from_the_steering_angle() {
    let left = [WheelId::FrontLeft, WheelId::RearLeft];
    let dt = 0.01;
    for (vehicle, phi, conditioning) in [
        (four_ws(4.0, 6.0, 0.5, 0.0, 10.0), 8.5e-5, 1.5e-10..5e-10),
        (four_ws(1.0, 0.1, 0.1, 0.0, 30.0), 2e-5, 0.5e-10..2e-10),
    ] {
        let r = relative_determinant(&vehicle, phi, &left);
        assert!(conditioning.contains(&r), "relative determinant {r:e}");
        let odo = WheelOdometry::new(&vehicle);
        for (phi, from_wheels) in [(phi, false), (10.0 * phi, true)] {
            let commands = wheel_commands(&vehicle, WheelLaw::Separate, 1.0, phi);
            let mut rotations: PerWheel<Option<f64>> = vehicle.per_wheel(|_| None);
            for id in left {
                rotations.set(id, Some(commands.get(id).expect("wheel").speed_rad_s * dt));
            }
            let step = odo.increment(&rotations, phi).expect("two wheels");
            assert_eq!(step.yaw_from_wheels, from_wheels, "φ {phi:e}: {step:?}");
            let m = motion(&vehicle, 1.0, phi);
            assert!(
                close(step.increment.ds, m.rear_speed * dt, 1e-9),
                "{step:?}"
            );
            assert!(
                close(step.increment.dtheta, m.twist.omega * dt, 1e-9),
                "{step:?}"
            );
        }
    }
}
