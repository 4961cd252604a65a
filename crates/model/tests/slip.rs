//! Known answers for `slip::steady_slide`, the angle by which R's travel leaves the
//! kinematic β = −kφ in a steady turn on tyres of cornering stiffness C.
//!
//! Each expectation is derived here, not read off the code: straight ahead nothing
//! slides; massless tyres on an ideal (Jeantaud) linkage need no force, so the kinematic
//! model is exact; with mass, linearising Σ −C·α_i = m·v_x·ω with every α_i ≈ Δv_y/|v_x|
//! gives the bicycle model's side slip −m·|v_x|·ω/(n·C), in both directions of travel;
//! mirroring the turn mirrors the slide; and the returned slide must satisfy the force
//! balance it claims to solve, which is checked again by rebuilding the wheels'
//! velocities from the body twist.

mod common;
use common::four_ws;
use odocab_model::config::BUILTIN;
use odocab_model::slip::steady_slide;
use odocab_model::wheel_law::linkage_steer_angles;
use odocab_model::{motion, Twist2, Vehicle};
use proptest::prelude::*;

const MASS: f64 = 300.0;
const STIFF: f64 = 9000.0;

/// The Cycab's geometry with an ideal Jeantaud linkage (ackermann_fraction 1).
fn ideal_cycab() -> Vehicle {
    four_ws(1.2, 0.95, 0.2, 1.0, 23.0)
}

/// (v_x, ω) of R for the driver's (v_F, φ), and the slide with tyres of mass `m`.
fn slide(v: &Vehicle, vf: f64, phi: f64, m: f64) -> (f64, f64, f64) {
    let t = motion(v, vf, phi).twist;
    (t.vx, t.omega, steady_slide(v, phi, t.vx, t.omega, m, STIFF))
}

/// The bicycle model's side slip of R: −m·|v_x|·ω/(n·C).
fn bicycle(v: &Vehicle, vx: f64, omega: f64, m: f64) -> f64 {
    -m * vx.abs() * omega / (v.wheels().len() as f64 * STIFF)
}

/// Σ of the tyres' lateral forces (body y) minus m·v_x·ω when R travels at β + slide.
fn force_residual(v: &Vehicle, phi: f64, vx: f64, omega: f64, m: f64, slide: f64) -> f64 {
    rolling_force_residual(v, phi, vx, omega, m, slide, 0.0).0
}

/// [`force_residual`] over the wheels rolling at `min_speed` m/s or more, and the
/// slowest wheel's speed along its own axis.
fn rolling_force_residual(
    v: &Vehicle,
    phi: f64,
    vx: f64,
    omega: f64,
    m: f64,
    slide: f64,
    min_speed: f64,
) -> (f64, f64) {
    let vy = vx * (v.axle_angles(phi).1 + slide).tan();
    let body = Twist2 { vx, vy, omega };
    let steer = linkage_steer_angles(v, phi);
    let (mut force, mut slowest) = (0.0, f64::INFINITY);
    for w in v.wheels() {
        let d = steer.get(w.id).expect("steered wheel");
        let (px, py) = body.velocity_at(w.x_m, w.y_m);
        let (long, lat) = (px * d.cos() + py * d.sin(), -px * d.sin() + py * d.cos());
        slowest = slowest.min(long.abs());
        if long.abs() >= min_speed {
            force += -STIFF * (lat / long.abs()).atan() * d.cos();
        }
    }
    (force - m * vx * omega, slowest)
}

#[test]
fn straight_ahead_nothing_slides() {
    for (name, _) in BUILTIN {
        let v = Vehicle::builtin(name).expect("builtin");
        for vx in [-5.0, -0.3, 0.3, 3.0, 40.0] {
            let s = steady_slide(&v, 0.0, vx, 0.0, MASS, STIFF);
            assert!(s.abs() <= 1e-12, "{name} at {vx} m/s: {s}");
        }
    }
}

#[test]
fn massless_tyres_on_an_ideal_linkage_follow_the_kinematics() {
    let v = ideal_cycab();
    for deg in [-23.0, -10.0, 0.5, 2.0, 15.0, 23.0_f64] {
        for vf in [-4.0, 0.2, 1.0, 5.5] {
            let (_, _, s) = slide(&v, vf, deg.to_radians(), 0.0);
            assert!(s.abs() <= 1e-9, "φ {deg}°, v_F {vf}: {s}");
        }
    }
}

#[test]
fn small_steering_gives_the_bicycle_side_slip_forwards_and_backwards() {
    let v = ideal_cycab();
    let phi = 2f64.to_radians();
    let (vx, omega, fwd) = slide(&v, 3.0, phi, MASS);
    let expected = bicycle(&v, vx, omega, MASS);
    assert!(expected < -1e-3, "a left turn slides outwards: {expected}");
    assert!((fwd / expected - 1.0).abs() < 0.02, "{fwd} vs {expected}");
    // Reversing flips v_x and ω: the same outward slide, opposite in angle.
    let (rvx, romega, rev) = slide(&v, -3.0, phi, MASS);
    assert!(rvx < 0.0 && romega < 0.0);
    let expected = bicycle(&v, rvx, romega, MASS);
    assert!((rev / expected - 1.0).abs() < 0.02, "{rev} vs {expected}");
    assert!((rev / fwd + 1.0).abs() < 0.01, "{rev} vs {fwd}");
}

#[test]
fn reversing_the_cycab_mirrors_its_mass_term() {
    let v = Vehicle::cycab();
    for deg in [2.0, 10.0_f64] {
        let phi = deg.to_radians();
        let (_, _, scrub_fwd) = slide(&v, 3.0, phi, 0.0);
        let (_, _, scrub_rev) = slide(&v, -3.0, phi, 0.0);
        let (_, _, fwd) = slide(&v, 3.0, phi, MASS);
        let (_, _, rev) = slide(&v, -3.0, phi, MASS);
        assert!(fwd.is_finite() && rev.is_finite());
        let (mf, mr) = (fwd - scrub_fwd, rev - scrub_rev);
        assert!(
            mf.abs() > 1e-3 && (mr / mf + 1.0).abs() < 0.02,
            "φ {deg}°: {mf} vs {mr}"
        );
    }
}

#[test]
fn a_mirrored_turn_slides_the_other_way() {
    let car = Vehicle::builtin("car").expect("builtin");
    for v in [Vehicle::cycab(), car] {
        for deg in [1.0, 8.0, 20.0_f64] {
            for vf in [-2.0, 0.5, 4.0] {
                let (vx, omega, s) = slide(&v, vf, deg.to_radians(), MASS);
                let m = steady_slide(&v, -deg.to_radians(), vx, -omega, MASS, STIFF);
                assert!(
                    s != 0.0 && (m + s).abs() <= 1e-12,
                    "{} φ {deg}°: {s} vs {m}",
                    v.name()
                );
            }
        }
    }
}

#[test]
fn crawling_or_no_stiffness_gives_no_slide() {
    let v = Vehicle::cycab();
    let phi = 0.3;
    for vx in [0.0, 0.0499, -0.0499] {
        assert_eq!(steady_slide(&v, phi, vx, vx * 0.4, MASS, STIFF), 0.0);
    }
    for c in [0.0, -9000.0, f64::NAN] {
        assert_eq!(steady_slide(&v, phi, 2.0, 0.8, MASS, c), 0.0);
    }
}

/// "Below" the crawl speed of 0.05 m/s: at the speed itself the slide is computed, and
/// it is the limit of the slide from above.
#[test]
fn at_the_crawl_speed_itself_the_slide_is_computed() {
    let v = Vehicle::cycab();
    let (phi, crawl) = (0.3, 0.05);
    let at = steady_slide(&v, phi, crawl, crawl * 0.4, MASS, STIFF);
    let above = crawl * (1.0 + 1e-9);
    let just_above = steady_slide(&v, phi, above, above * 0.4, MASS, STIFF);
    assert!(at.abs() > 1e-3, "{at}");
    assert!((at - just_above).abs() < 1e-9, "{at} vs {just_above}");
}

/// On the tricycle at full lock the inner rear wheel, near the centre of the turn,
/// crawls slower than 0.05 m/s: its slip angle would divide by almost nothing, so it
/// exerts no side force, and the slide balances the forces of the wheels that roll.
#[test]
fn a_wheel_crawling_near_the_centre_of_the_turn_exerts_no_side_force() {
    let v = Vehicle::builtin("tricycle").expect("builtin");
    let phi = v.max_steer_rad();
    for vf in [0.15, 0.3, -0.3] {
        let t = motion(&v, vf, phi).twist;
        let s = steady_slide(&v, phi, t.vx, t.omega, MASS, STIFF);
        let (residual, slowest) = rolling_force_residual(&v, phi, t.vx, t.omega, MASS, s, 0.05);
        assert!(
            slowest < 0.05,
            "v_F {vf}: the slowest wheel rolls at {slowest} m/s"
        );
        assert!(s.is_finite() && s != 0.0, "v_F {vf}: {s}");
        assert!(
            residual.abs() <= 1e-6 * (1.0 + MASS * (t.vx * t.omega).abs()),
            "v_F {vf}: {residual} N"
        );
    }
}

proptest! {
    /// On the Cycab the slide is finite, outwards, near the bicycle model, solves the
    /// force balance, and stays below 0.1 rad up to 1 g of lateral acceleration.
    #[test]
    fn cycab_slide_is_bounded_and_balances_the_forces(
        deg in -20.0..20.0f64, speed in 0.2..5.0f64, forward in any::<bool>()
    ) {
        let v = Vehicle::cycab();
        let (phi, vf) = (deg.to_radians(), if forward { speed } else { -speed });
        let (vx, omega, s) = slide(&v, vf, phi, MASS);
        prop_assert!(s.is_finite());
        prop_assert!(s * omega <= 0.0, "not outwards: {s}");
        let lin = bicycle(&v, vx, omega, MASS);
        prop_assert!((s - lin).abs() <= 0.1 * lin.abs() + 1e-12, "{s} vs {lin}");
        let residual = force_residual(&v, phi, vx, omega, MASS, s);
        prop_assert!(residual.abs() <= 1e-6 * (1.0 + MASS * (vx * omega).abs()), "{residual} N");
        if (vx * omega).abs() <= 9.81 {
            prop_assert!(s.abs() < 0.1, "{s}");
        }
    }
}
