//! The vehicle's derived quantities and its input checks: names, driven wheels,
//! encoder resolution, tracks, the limits' margin, per-wheel tables.

use odocab_model::config::BUILTIN;
use odocab_model::geometry::{EncoderSpec, VehicleParams};
use odocab_model::{Traction, Vehicle, VehicleKind};
use std::f64::consts::TAU;

/// The shipped file `name` with its line `key = ...` set to `key = "value"`.
fn builtin_with(name: &str, key: &str, value: &str) -> String {
    let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).expect("shipped");
    let prefix = format!("{key} = ");
    let lines: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with(&prefix) {
                format!("{prefix}\"{value}\"")
            } else {
                l.to_string()
            }
        })
        .collect();
    lines.join("\n")
}

/// `name()` is the configuration file's spelling: writing it in a file reads back the
/// same kind and traction.
#[test]
fn kind_and_traction_names_read_back_from_a_configuration_file() {
    for (file, kind) in [
        ("cycab", VehicleKind::FourWheelSteering),
        ("car", VehicleKind::FrontSteering),
        ("tricycle", VehicleKind::Tricycle),
    ] {
        let v = Vehicle::from_toml(&builtin_with(file, "kind", kind.name()))
            .unwrap_or_else(|e| panic!("{file} as {:?}: {e}", kind.name()));
        assert_eq!(v.kind(), kind);
    }
    for traction in [Traction::All, Traction::Front, Traction::Rear] {
        let v = Vehicle::from_toml(&builtin_with("car", "traction", traction.name()))
            .unwrap_or_else(|e| panic!("car driven by {:?}: {e}", traction.name()));
        assert_eq!(v.traction(), traction);
    }
}

/// All drives every wheel, Front the front wheel(s) only, Rear the rear axle only.
#[test]
fn each_traction_drives_exactly_its_wheels() {
    for name in ["cycab", "car", "tricycle"] {
        let base = Vehicle::builtin(name).expect("shipped");
        for traction in [Traction::All, Traction::Front, Traction::Rear] {
            if base.kind() == VehicleKind::Tricycle && traction == Traction::All {
                continue; // refused for a tricycle
            }
            let v = Vehicle::new(VehicleParams {
                traction,
                ..VehicleParams::of(&base)
            })
            .expect("valid");
            for w in v.wheels() {
                let expected = match traction {
                    Traction::All => true,
                    Traction::Front => w.id.is_front(),
                    Traction::Rear => !w.id.is_front(),
                };
                assert_eq!(w.driven, expected, "{name} {traction:?} {:?}", w.id);
            }
        }
    }
}

/// Counts-per-revolution counts make one full turn of the wheel.
#[test]
fn counts_per_revolution_counts_make_one_full_turn() {
    for counts_per_rev in [1, 96, 2048, 4096, 1 << 20] {
        let spec = EncoderSpec {
            counts_per_rev,
            counter_bits: 16,
        };
        let turn = spec.rad_per_count() * f64::from(counts_per_rev);
        assert!((turn - TAU).abs() < 1e-12, "{counts_per_rev}: {turn}");
    }
}

/// The front track is the distance between the front contact points (0 for the
/// tricycle's single wheel), the rear track between the rear ones.
#[test]
fn the_tracks_are_the_distances_between_the_contact_points() {
    use odocab_model::WheelId::*;
    let gap = |v: &Vehicle, left, right| {
        let (l, r) = (v.wheel(left).expect("left"), v.wheel(right).expect("right"));
        (l.y_m - r.y_m).hypot(l.x_m - r.x_m)
    };
    for name in ["cycab", "car"] {
        let v = Vehicle::builtin(name).expect("shipped");
        assert!((v.front_track_m() - gap(&v, FrontLeft, FrontRight)).abs() < 1e-15);
        assert!((v.rear_track_m() - gap(&v, RearLeft, RearRight)).abs() < 1e-15);
    }
    let t = Vehicle::builtin("tricycle").expect("shipped");
    assert_eq!(t.front_track_m(), 0.0);
    assert_eq!(t.wheel(Front).expect("f").y_m, 0.0);
}

/// The limits have a margin of one part in 10¹² (so that a limit written in degrees
/// round-trips): a value exactly at the margin's edge is accepted, the next float
/// beyond it is not, in either direction.
#[test]
fn a_value_exactly_at_the_edge_of_the_limits_margin_is_accepted() {
    let v = Vehicle::cycab();
    let steer = v.max_steer_rad() * (1.0 + 1e-12);
    let speed = v.top_speed_m_s() * (1.0 + 1e-12);
    for sign in [1.0, -1.0] {
        assert_eq!(v.check_steer(sign * steer), Ok(sign * steer));
        assert!(v.check_steer(sign * steer.next_up()).is_err());
        assert_eq!(v.check_speed(sign * speed), Ok(sign * speed));
        assert!(v.check_speed(sign * speed.next_up()).is_err());
    }
}

/// A per-wheel table has one entry per wheel of the vehicle, never none.
#[test]
fn a_per_wheel_table_has_one_entry_per_wheel() {
    for name in ["cycab", "car", "tricycle"] {
        let v = Vehicle::builtin(name).expect("shipped");
        let table = v.per_wheel(|w| w.radius_m);
        assert_eq!(table.len(), v.wheels().len(), "{name}");
        assert_eq!(table.len(), table.iter().count(), "{name}");
        assert!(!table.is_empty(), "{name}");
        let mapped = table.map(|_, r| 2.0 * r);
        assert_eq!(mapped.len(), table.len());
    }
}
