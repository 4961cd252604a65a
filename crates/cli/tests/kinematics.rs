//! `odocab kinematics` end to end: the JSON contract and the bad-input contract.

mod common;

use common::{json, odocab};

#[test]
fn json_has_the_documented_fields_and_the_seed_numbers() {
    let doc = json(&["kinematics", "--speed", "1.5", "--steer", "10", "--json"]);
    let v = &doc["vehicle"];
    for key in [
        "wheelbase_m",
        "track_m",
        "wheel_radius_m",
        "rear_steer_ratio",
    ] {
        assert!(v[key].is_f64(), "vehicle.{key} missing");
    }
    let (l, k) = (
        v["wheelbase_m"].as_f64().unwrap(),
        v["rear_steer_ratio"].as_f64().unwrap(),
    );
    let phi = doc["steer_rad"].as_f64().unwrap();
    assert!((phi - 10f64.to_radians()).abs() < 1e-15);
    let yaw = 1.5 * (phi + k * phi).sin() / (l * (k * phi).cos());
    assert!((doc["yaw_rate_rad_s"].as_f64().unwrap() - yaw).abs() < 1e-12);
    assert!(doc["rear_speed_m_s"].is_f64() && doc["front_speed_m_s"] == 1.5);
    assert!(doc["radius_rear_m"].is_f64() && doc["radius_front_m"].is_f64());
    for w in ["fl", "fr", "rl", "rr"] {
        assert!(doc["wheels"][w]["speed_rad_s"].is_f64(), "wheel {w}");
        assert!(doc["wheels"][w]["steer_rad"].is_f64(), "wheel {w}");
    }
    // Turning left: the right wheels are outside and faster.
    assert!(
        doc["wheels"]["fr"]["speed_rad_s"].as_f64() > doc["wheels"]["fl"]["speed_rad_s"].as_f64()
    );
}

#[test]
fn straight_has_null_radii_and_radians_are_accepted() {
    let doc = json(&["kinematics", "--speed", "-2", "--steer", "0rad", "--json"]);
    assert!(doc["radius_rear_m"].is_null() && doc["radius_front_m"].is_null());
    assert_eq!(doc["yaw_rate_rad_s"], 0.0);
    assert!(doc["wheels"]["rl"]["speed_rad_s"].as_f64().unwrap() < 0.0);
    let tri = json(&[
        "kinematics",
        "--config",
        "tricycle",
        "--speed",
        "1",
        "--steer",
        "-0.5rad",
        "--json",
    ]);
    assert!(tri["wheels"]["f"]["steer_rad"].as_f64().unwrap() + 0.5 < 1e-12);
    assert!(tri["wheels"].get("fl").is_none());
    // The tricycle's wheels differ: `wheel_radius_m` is the rear one, each is listed.
    assert_eq!(tri["vehicle"]["wheel_radius_m"], 0.10);
    assert_eq!(tri["vehicle"]["wheel_radii_m"]["f"], 0.15);
}

#[test]
fn table_names_the_vehicle_and_every_wheel() {
    let out = odocab(&[
        "kinematics",
        "--config",
        "car",
        "--speed",
        "3",
        "--steer",
        "-12",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("car (front-steering)"), "{text}");
    for w in ["fl", "fr", "rl", "rr"] {
        assert!(
            text.lines().any(|l| l.starts_with(w)),
            "no row for {w}: {text}"
        );
    }
}

/// Every bad input: exit status 2 and one line on stderr that says what.
#[test]
fn bad_input_is_one_line_and_exit_2() {
    let bad_toml = std::env::temp_dir().join("odocab-bad-vehicle.toml");
    std::fs::write(
        &bad_toml,
        "name = \"x\"\nkind = \"tricycle\"\nwheel_base = 1\n",
    )
    .unwrap();
    let bad = bad_toml.to_string_lossy().to_string();
    let cases: &[(&[&str], &str)] = &[
        (
            &["kinematics", "--speed", "1", "--steer", "45"],
            "beyond the limit",
        ),
        (&["kinematics", "--speed", "9", "--steer", "0"], "top speed"),
        (&["kinematics", "--speed", "NaN", "--steer", "0"], "finite"),
        (
            &["kinematics", "--speed", "1", "--steer", "north"],
            "not an angle",
        ),
        (&["kinematics", "--speed", "1"], "--steer"),
        (
            &[
                "kinematics",
                "--config",
                "/no/such/file.toml",
                "--speed",
                "1",
                "--steer",
                "0",
            ],
            "cannot read",
        ),
        (
            &[
                "kinematics",
                "--config",
                "bus",
                "--speed",
                "1",
                "--steer",
                "0",
            ],
            "unknown vehicle",
        ),
        (
            &[
                "kinematics",
                "--config",
                &bad,
                "--speed",
                "1",
                "--steer",
                "0",
            ],
            "wheel_base",
        ),
        (
            &[
                "kinematics",
                "--speed",
                "1",
                "--steer",
                "0",
                "--wheel-law",
                "magic",
            ],
            "separate or uniform",
        ),
    ];
    for (args, needle) in cases {
        let out = odocab(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
