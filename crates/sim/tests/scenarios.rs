//! Scenario shapes: each path has its intended length and heading change, starts and
//! ends at rest.

mod common;

use common::drive;
use odocab_model::{DriveCommand, Time, Vehicle, WheelLaw};
use odocab_sim::{scenario, SimSettings, SCENARIOS};
use std::f64::consts::TAU;

#[test]
fn every_scenario_starts_and_ends_at_rest() {
    let vehicle = Vehicle::cycab();
    for s in SCENARIOS {
        let script = s.script(&vehicle).expect("builds for the Cycab");
        assert_eq!(
            script.command_at(Time::ZERO).front_speed_m_s,
            0.0,
            "{}",
            s.name
        );
        let end = Time::from_nanos((script.duration_s() * 1e9) as i64);
        assert_eq!(
            script.command_at(end),
            DriveCommand::default(),
            "{}",
            s.name
        );
        let sim = drive(
            &vehicle,
            &SimSettings::default(),
            WheelLaw::Separate,
            1,
            &script,
            |_| {},
        );
        let t = sim.truth();
        assert!(
            t.twist.vx.abs() < 1e-3 && t.twist.omega.abs() < 1e-3,
            "{}: {:?}",
            s.name,
            t.twist
        );
    }
}

fn truth_of(name: &str) -> (f64, f64, odocab_model::Pose2) {
    let vehicle = Vehicle::cycab();
    let script = scenario(name)
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let mut max_heading: f64 = 0.0;
    // From the nominal start exactly: the script's own geometry.
    let sim = drive(
        &vehicle,
        &SimSettings::default().with_surveyed_start(),
        WheelLaw::Separate,
        1,
        &script,
        |sim| {
            max_heading = max_heading.max(sim.truth().pose.theta.abs());
        },
    );
    let t = sim.truth();
    (t.path_length_m, max_heading, t.pose)
}

#[test]
fn straight50_is_fifty_metres_straight() {
    let (length, _, end) = truth_of("straight50");
    assert!((length - 50.0).abs() < 1.0, "{length}");
    assert!(
        end.y.abs() < 0.5 && end.theta.to_degrees().abs() < 2.0,
        "{end:?}"
    );
}

#[test]
fn circles50_is_three_turns_in_fifty_metres() {
    let (length, _, end) = truth_of("circles50");
    assert!((length - 50.0).abs() < 1.0, "{length}");
    let turns = end.theta / TAU;
    // Open-loop commands: the tyres' slip makes the real circles a little wider.
    assert!((turns - 3.0).abs() < 0.15, "{turns} turns");
}

#[test]
fn umbmark_squares_turn_a_full_turn_each_way() {
    for (name, sign) in [("umbmark-ccw", 1.0), ("umbmark-cw", -1.0)] {
        let vehicle = Vehicle::cycab();
        let script = scenario(name)
            .and_then(|s| s.script(&vehicle))
            .expect("script");
        let nominal = script.nominal_end();
        assert!(
            nominal.x.hypot(nominal.y) < 1e-3,
            "{name} closes: {nominal:?}"
        );
        assert!(
            (nominal.theta - sign * TAU).abs() < 1e-3,
            "{name}: {nominal:?}"
        );
        let (length, _, end) = truth_of(name);
        assert!(length > 12.0 && length < 16.0, "{name}: {length}");
        // Near full lock the tyres' slip angles make the real corners short of 90°
        // (about 8° each, open-loop): within a tenth of a turn.
        assert!(
            (end.theta - sign * TAU).abs() < 0.1 * TAU,
            "{name}: {end:?}"
        );
    }
}

#[test]
fn figure8_goes_round_and_back() {
    let (_, max_heading, end) = truth_of("figure8");
    assert!(max_heading > 0.9 * TAU, "{max_heading}");
    assert!(end.theta.abs() < 0.5, "{end:?}");
}

#[test]
fn slalom_weaves_and_mixed_is_long() {
    let (length, max_heading, end) = truth_of("slalom");
    assert!(length > 55.0 && length < 65.0, "{length}");
    assert!(max_heading > 5f64.to_radians() && max_heading < 45f64.to_radians());
    assert!(end.theta.abs() < 0.2, "{end:?}");
    let (length, _, _) = truth_of("mixed");
    assert!(length > 300.0, "{length}");
}

#[test]
fn unknown_scenario_is_named_with_the_known_ones() {
    let e = scenario("square").expect_err("no such scenario");
    assert!(e.to_string().contains("circles50"), "{e}");
}
