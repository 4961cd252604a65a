//! The shipped configurations load, and every impossible value names its key.

use odocab_model::config::BUILTIN;
use odocab_model::{ModelError, Traction, Vehicle, VehicleKind, WheelId};

#[test]
fn every_shipped_vehicle_loads() {
    for (name, text) in BUILTIN {
        let v = Vehicle::from_toml(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(v.name(), *name);
    }
    let c = Vehicle::cycab();
    assert_eq!(c.kind(), VehicleKind::FourWheelSteering);
    assert_eq!(c.wheels().len(), 4);
    let t = Vehicle::builtin("tricycle").expect("shipped");
    assert_eq!(t.wheels().len(), 3);
    assert!(t.wheel(WheelId::Front).is_some() && t.wheel(WheelId::FrontLeft).is_none());
    assert!(Vehicle::builtin("bus").is_err());
}

/// The Cycab's file with one line replaced (or appended when `old` is empty).
fn cycab_with(old: &str, new: &str) -> Result<Vehicle, ModelError> {
    let text = BUILTIN[0].1;
    let changed = if old.is_empty() {
        format!("{new}\n{text}")
    } else {
        assert!(text.contains(old), "cycab.toml has no {old:?}");
        text.replacen(old, new, 1)
    };
    Vehicle::from_toml(&changed)
}

fn key_of(result: Result<Vehicle, ModelError>) -> String {
    match result {
        Err(ModelError::Config { key, .. }) => key,
        Err(other) => panic!("expected a config error, got {other}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn impossible_values_name_their_key() {
    assert_eq!(
        key_of(cycab_with("rl = 0.20", "rl = -0.20")),
        "wheel_radius_m.rl"
    );
    assert_eq!(
        key_of(cycab_with("rl = 0.20", "rl = nan")),
        "wheel_radius_m.rl"
    );
    assert_eq!(key_of(cycab_with("rl = 0.20", "")), "wheel_radius_m.rl");
    assert_eq!(
        key_of(cycab_with("rl = 0.20", "rl = 0.2\nf = 0.2")),
        "wheel_radius_m.f"
    );
    assert_eq!(
        key_of(cycab_with("rl = 0.20", "rl = 0.2\nxx = 0.2")),
        "wheel_radius_m.xx"
    );
    assert_eq!(
        key_of(cycab_with("wheelbase_m = 1.20", "wheelbase_m = 0")),
        "wheelbase_m"
    );
    assert_eq!(
        key_of(cycab_with("max_steer_deg = 23.0", "max_steer_deg = 90")),
        "max_steer_deg"
    );
    assert_eq!(
        key_of(cycab_with("max_steer_deg = 23.0", "max_steer_deg = -5")),
        "max_steer_deg"
    );
    // k·φ reaches 90° inside the range: cos kφ would vanish.
    assert_eq!(
        key_of(cycab_with(
            "rear_steer_ratio = 1.0",
            "rear_steer_ratio = 4.0"
        )),
        "rear_steer_ratio"
    );
    // Centre of rotation inside the track at full lock.
    assert_eq!(
        key_of(cycab_with("max_steer_deg = 23.0", "max_steer_deg = 60")),
        "max_steer_deg"
    );
    assert_eq!(
        key_of(cycab_with(
            "ackermann_fraction = 0.5",
            "ackermann_fraction = 1.5"
        )),
        "ackermann_fraction"
    );
    assert_eq!(
        key_of(cycab_with("counter_bits = 16", "counter_bits = 64")),
        "encoder.counter_bits"
    );
    assert_eq!(
        key_of(cycab_with("counts_per_rev = 4096", "counts_per_rev = 0")),
        "encoder.counts_per_rev"
    );
    assert_eq!(
        key_of(cycab_with(
            "wheels = [\"fl\", \"fr\", \"rl\", \"rr\"]",
            "wheels = [\"f\"]"
        )),
        "encoder.wheels"
    );
    let front = cycab_with(
        "kind = \"four-wheel-steering\"",
        "kind = \"front-steering\"",
    );
    assert_eq!(key_of(front), "rear_steer_ratio");
}

#[test]
fn tricycle_rules() {
    let text = BUILTIN[2].1;
    let with_track = text.replacen(
        "rear_track_m = 0.80",
        "rear_track_m = 0.80\nfront_track_m = 0.5",
        1,
    );
    assert_eq!(key_of(Vehicle::from_toml(&with_track)), "front_track_m");
    let all = text.replacen("traction = \"front\"", "traction = \"all\"", 1);
    assert_eq!(key_of(Vehicle::from_toml(&all)), "traction");
    let four = text.replacen("f = 0.15", "fl = 0.15", 1);
    assert_eq!(key_of(Vehicle::from_toml(&four)), "wheel_radius_m.fl");
}

#[test]
fn unknown_or_mistyped_keys_are_toml_errors_that_name_them() {
    let unknown = cycab_with("", "wheel_base_m = 1.2");
    match unknown {
        Err(ModelError::Toml(msg)) => {
            assert!(msg.contains("wheel_base_m") && !msg.contains('\n'), "{msg}")
        }
        other => panic!("expected a TOML error, got {other:?}"),
    }
    match cycab_with("wheelbase_m = 1.20", "wheelbase_m = \"long\"") {
        Err(ModelError::Toml(msg)) => assert!(!msg.contains('\n'), "{msg}"),
        other => panic!("expected a TOML error, got {other:?}"),
    }
    match cycab_with("kind = \"four-wheel-steering\"", "kind = \"hovercraft\"") {
        Err(ModelError::Toml(msg)) => assert!(
            msg.contains("hovercraft") || msg.contains("variant"),
            "{msg}"
        ),
        other => panic!("expected a TOML error, got {other:?}"),
    }
}

#[test]
fn a_vehicle_rebuilt_from_its_own_parameters_is_the_same_vehicle() {
    for name in ["cycab", "car", "tricycle"] {
        let v = odocab_model::Vehicle::builtin(name).expect("shipped");
        let again = odocab_model::Vehicle::new(odocab_model::geometry::VehicleParams::of(&v))
            .expect("valid");
        assert_eq!(again, v, "{name}");
    }
}

/// `line L, column C` of the position `at` in `text`, counted by hand: lines and
/// columns from 1, the column in bytes after the last newline.
fn position_of(text: &str, at: usize) -> String {
    let (mut line, mut column) = (1, 1);
    for ch in text[..at].chars() {
        if ch == '\n' {
            (line, column) = (line + 1, 1);
        } else {
            column += ch.len_utf8();
        }
    }
    format!("line {line}, column {column}")
}

/// An error in a multi-line file points at its own line and column, so that a user can
/// find it: an indented unknown key on the fourth line, one on the first, a mistyped
/// value after a table header.
#[test]
fn a_toml_error_reports_the_line_and_column_it_points_at() {
    for (text, bad) in [
        (
            "name = \"x\"\nkind = \"tricycle\"\nwheelbase_m = 1.0\n    wheel_base_m = 1.0\n",
            "wheel_base_m",
        ),
        // No newline before it.
        ("  bogus = 1\nname = \"x\"\n", "bogus"),
        // The span starts at the value, not the key.
        (
            "name = \"x\"\n\n[encoder]\ncounts_per_rev = \"many\"\n",
            "\"many\"",
        ),
    ] {
        let at = text.find(bad).expect("the bad token is in the text");
        let expected = position_of(text, at);
        match Vehicle::from_toml(text) {
            Err(ModelError::Toml(msg)) => assert!(
                msg.starts_with(&format!("{expected}:")),
                "expected {expected:?}, got {msg:?}"
            ),
            other => panic!("expected a TOML error, got {other:?}"),
        }
    }
}

/// `text` with the line that starts with `line` left out.
fn without(text: &str, line: &str) -> String {
    let kept: Vec<&str> = text.lines().filter(|l| !l.starts_with(line)).collect();
    assert_eq!(kept.len() + 1, text.lines().count(), "no single {line:?}");
    kept.join("\n")
}

/// The shipped file `name` with the line that starts with `line` left out.
fn builtin_without(name: &str, line: &str) -> String {
    let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).expect("shipped");
    without(text, line)
}

/// The documented defaults (config/cycab.toml): without `traction` a four-wheel-steering
/// vehicle is driven on every wheel, any other kind on its rear axle.
#[test]
fn without_a_traction_key_four_wheel_steering_drives_all_wheels_and_others_the_rear() {
    for (name, expected) in [
        ("cycab", Traction::All),
        ("car", Traction::Rear),
        ("tricycle", Traction::Rear),
    ] {
        let v = Vehicle::from_toml(&builtin_without(name, "traction =")).expect("valid");
        assert_eq!(v.traction(), expected, "{name}");
    }
}

/// Without `encoder.wheels` each motor carries an encoder: the encoders are on exactly
/// the driven wheels, for every traction.
#[test]
fn without_an_encoder_wheels_key_every_driven_wheel_has_an_encoder() {
    use WheelId::*;
    let cases: [(&str, &str, &[WheelId]); 5] = [
        (
            "cycab",
            "all",
            &[FrontLeft, FrontRight, RearLeft, RearRight],
        ),
        ("car", "front", &[FrontLeft, FrontRight]),
        ("car", "rear", &[RearLeft, RearRight]),
        ("tricycle", "front", &[Front]),
        ("tricycle", "rear", &[RearLeft, RearRight]),
    ];
    for (name, traction, expected) in cases {
        // The top-level key goes first, before any table header.
        let text = format!(
            "traction = \"{traction}\"\n{}",
            without(&builtin_without(name, "wheels ="), "traction =")
        );
        let v = Vehicle::from_toml(&text).expect("valid");
        let with_encoder: Vec<WheelId> = v
            .wheels()
            .iter()
            .filter(|w| w.has_encoder)
            .map(|w| w.id)
            .collect();
        assert_eq!(with_encoder, expected, "{name} driven by {traction}");
    }
}
