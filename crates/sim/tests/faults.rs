//! Scheduled faults (issue 10, item 8): each kind's effect on the frames against a
//! fault-free run of the same seed, the schedule's parsing and its errors, and that a
//! schedule without effect leaves a run bit-identical.

mod common;

use odocab_model::{
    wrap_angle, ActuatorCommand, Duration, SensorFrame, Vehicle, WheelId, WheelLaw,
};
use odocab_sim::faults::{Fault, FaultKind, FaultSchedule, Rail};
use odocab_sim::{scenario, Script, ScriptBuilder, SimConfig, SimSettings, Simulator, Truth};

const SEED: u64 = 7;

/// What a run gives at one frame.
#[derive(Clone, Copy, Debug)]
struct Sample {
    frame: SensorFrame,
    truth: Truth,
    delay: Duration,
    torques: [f64; 4],
}

/// Runs `script` on the Cycab (seed [`SEED`]) with the faults of `specs`, for at most
/// `seconds`; one sample per frame, the initial one first.
fn run_with(settings: &SimSettings, script: &Script, specs: &[&str], seconds: f64) -> Vec<Sample> {
    let vehicle = Vehicle::cycab();
    let mut sim = Simulator::new(&vehicle, settings, WheelLaw::Separate, SEED).expect("sim");
    let schedule = FaultSchedule::from_specs(specs.iter().copied()).expect("schedule");
    sim.set_faults(schedule).expect("faults fit the cycab");
    let sample = |sim: &Simulator| {
        let mut torques = [0.0; 4];
        for (t, w) in torques.iter_mut().zip(sim.wheels()) {
            *t = w.torque;
        }
        Sample {
            frame: *sim.frame(),
            truth: sim.truth(),
            delay: sim.frame_delay(),
            torques,
        }
    };
    let mut out = vec![sample(&sim)];
    let frames = (script.duration_s().min(seconds) / sim.period().as_secs_f64()).ceil() as u64;
    for _ in 0..frames {
        let command = script.command_at(sim.frame().time);
        sim.step(&command);
        out.push(sample(&sim));
    }
    out
}

fn run(script: &Script, specs: &[&str], seconds: f64) -> Vec<Sample> {
    run_with(&SimSettings::default(), script, specs, seconds)
}

fn straight() -> Script {
    scenario("straight50")
        .and_then(|s| s.script(&Vehicle::cycab()))
        .expect("script")
}

fn t(sample: &Sample) -> f64 {
    sample.frame.time.as_secs_f64()
}

fn inside(sample: &Sample, from: f64, to: f64) -> bool {
    (from..to).contains(&t(sample))
}

fn encoder(sample: &Sample, wheel: WheelId) -> Option<u64> {
    sample.frame.encoders.get(wheel).flatten()
}

/// Bit-identical frames, NaN gyro samples included.
fn same_frame(a: &SensorFrame, b: &SensorFrame) -> bool {
    let no_gyro = |f: &SensorFrame| SensorFrame { gyro_v: 0.0, ..*f };
    a.gyro_v.to_bits() == b.gyro_v.to_bits() && no_gyro(a) == no_gyro(b)
}

#[test]
fn a_stuck_encoder_holds_its_count_while_the_wheel_turns_then_counts_on() {
    let clean = run(&straight(), &[], 6.0);
    let faulty = run(&straight(), &["encoder_stuck:rl@3+1"], 6.0);
    let before = faulty
        .iter()
        .rposition(|s| t(s) < 3.0)
        .expect("frames before");
    let held = encoder(&faulty[before], WheelId::RearLeft).expect("reading");
    let window: Vec<_> = faulty.iter().filter(|s| inside(s, 3.0, 4.0)).collect();
    assert_eq!(window.len(), 500);
    for s in &window {
        assert_eq!(encoder(s, WheelId::RearLeft), Some(held), "at {} s", t(s));
    }
    // Meanwhile the wheel turned: the other rear encoder moved by hundreds of counts.
    let rr = |s: &Sample| encoder(s, WheelId::RearRight).expect("rr");
    let moved = rr(window[window.len() - 1]).wrapping_sub(rr(window[0])) % 65_536;
    assert!(moved > 1000, "rr moved {moved} counts");
    // Afterwards it counts on from the held value: the window's counts are lost for good.
    let end = faulty.len() - 1;
    let counted = |run: &[Sample]| {
        let a = encoder(&run[before], WheelId::RearLeft).expect("rl");
        let b = encoder(&run[end], WheelId::RearLeft).expect("rl");
        b.wrapping_sub(a) % 65_536
    };
    let lost = counted(&clean) - counted(&faulty);
    assert!(lost.abs_diff(moved) < 30, "lost {lost}, rr moved {moved}");
    assert!(counted(&faulty) > 1000);
}

#[test]
fn a_dropout_reads_none_and_the_counter_carries_on() {
    let clean = run(&straight(), &[], 5.0);
    let faulty = run(&straight(), &["encoder_dropout:rr@2+1"], 5.0);
    for (c, f) in clean.iter().zip(&faulty) {
        if inside(f, 2.0, 3.0) {
            assert_eq!(encoder(f, WheelId::RearRight), None, "at {} s", t(f));
            assert_eq!(encoder(f, WheelId::RearLeft), encoder(c, WheelId::RearLeft));
        } else {
            // The counter kept counting: after the dropout it reads what it would have.
            assert!(same_frame(&c.frame, &f.frame), "at {} s", t(f));
        }
    }
}

#[test]
fn a_silent_gyro_reads_nan_and_the_noise_after_it_is_unshifted() {
    let clean = run(&straight(), &[], 5.0);
    let faulty = run(&straight(), &["gyro_silent@2+1"], 5.0);
    for (c, f) in clean.iter().zip(&faulty) {
        if inside(f, 2.0, 3.0) {
            assert!(f.frame.gyro_v.is_nan(), "at {} s", t(f));
            assert_eq!(f.frame.encoders, c.frame.encoders);
        } else {
            assert!(same_frame(&c.frame, &f.frame), "at {} s", t(f));
        }
    }
}

#[test]
fn a_saturated_gyro_sits_at_the_adc_rail() {
    let clean = run(&straight(), &[], 4.0);
    let faulty = run(
        &straight(),
        &["gyro_saturated:high@1+1", "gyro_saturated:low@2+1"],
        4.0,
    );
    let full_scale = SimConfig::default().gyro.adc_full_scale_v;
    for (c, f) in clean.iter().zip(&faulty) {
        let v = f.frame.gyro_v;
        if inside(f, 1.0, 2.0) {
            assert!((v - full_scale).abs() < 1e-12, "{v} V at {} s", t(f));
        } else if inside(f, 2.0, 3.0) {
            assert_eq!(v, 0.0, "at {} s", t(f));
        } else {
            assert!(same_frame(&c.frame, &f.frame), "at {} s", t(f));
        }
    }
}

/// Compass readings of the first 4 s of straight50 with `specs`.
fn compass(settings: &SimSettings, specs: &[&str]) -> Vec<(f64, Option<f64>)> {
    run_with(settings, &straight(), specs, 4.0)
        .iter()
        .map(|s| (t(s), s.frame.compass_rad))
        .collect()
}

#[test]
fn a_disturbed_compass_reads_exactly_the_offset_more() {
    // Without quantization the difference is the offset to rounding; with it, within
    // one resolution step (0.1°).
    let mut exact = SimConfig::default();
    exact.compass.resolution_deg = 0.0;
    let exact = exact.check().expect("settings");
    for (settings, tolerance) in [
        (exact, 1e-12),
        (SimSettings::default(), 0.1f64.to_radians()),
    ] {
        let clean = compass(&settings, &[]);
        let faulty = compass(&settings, &["compass_disturbed:20deg@1+2"]);
        let mut disturbed = 0;
        for ((time, c), (_, f)) in clean.iter().zip(&faulty) {
            match (c, f, (1.0..3.0).contains(time)) {
                (Some(c), Some(f), true) => {
                    let offset = wrap_angle(f - c);
                    assert!(
                        (offset - 20f64.to_radians()).abs() <= tolerance,
                        "{offset} at {time} s"
                    );
                    disturbed += 1;
                }
                (c, f, _) => assert_eq!(c.map(f64::to_bits), f.map(f64::to_bits), "at {time} s"),
            }
        }
        assert_eq!(disturbed, 20);
    }
}

#[test]
fn a_frozen_steering_sensor_repeats_its_reading_while_the_actuator_turns() {
    let vehicle = Vehicle::cycab();
    let mut b = ScriptBuilder::new(&vehicle, "steer");
    b.speed_to(1.0, 0.5)
        .and_then(|b| b.steer_to(15f64.to_radians(), 1.5))
        .and_then(|b| b.steer_to(0.0, 1.5))
        .expect("script");
    let script = b.finish(1.0).expect("script");
    let faulty = run(&script, &["steer_frozen@1+1.5"], 4.0);
    let before = faulty
        .iter()
        .rposition(|s| t(s) < 1.0)
        .expect("frames before");
    let held = faulty[before].frame.steer_rad;
    let window: Vec<_> = faulty.iter().filter(|s| inside(s, 1.0, 2.5)).collect();
    for s in &window {
        assert_eq!(s.frame.steer_rad, held, "at {} s", t(s));
    }
    let turned = window
        .iter()
        .map(|s| s.truth.steer_rad)
        .fold(f64::MIN, f64::max)
        - held;
    assert!(
        turned > 8f64.to_radians(),
        "the actuator turned {turned} rad"
    );
    // Released, it reads the actuator again (to its 0.05° resolution and small offset).
    for s in faulty.iter().filter(|s| t(s) >= 2.5) {
        assert!((s.frame.steer_rad - s.truth.steer_rad).abs() < 0.2f64.to_radians());
    }
}

#[test]
fn a_failed_motor_gives_no_torque_and_the_vehicle_yaws_towards_it() {
    // While straight50 accelerates: the other three motors take over (their
    // proportional servos need a larger speed error for it), the left rear drags.
    let clean = run(&straight(), &[], 5.0);
    let left = run(&straight(), &["motor_failed:rl@0.2+3"], 5.0);
    let right = run(&straight(), &["motor_failed:rr@0.2+3"], 5.0);
    let (rl, rr) = (2, 3); // the cycab's wheel order: fl, fr, rl, rr
    for ((c, l), r) in clean.iter().zip(&left).zip(&right) {
        if inside(l, 0.202, 3.2) {
            assert_eq!((l.torques[rl], r.torques[rr]), (0.0, 0.0), "at {} s", t(l));
            assert!(l.torques[rr] > 1.0);
        } else if t(l) < 0.2 {
            assert_eq!(l.torques, c.torques);
        }
    }
    let at = |run: &[Sample], time: f64| run[(time * 500.0).round() as usize];
    assert!(at(&left, 4.0).torques[rl] > 1.0, "the motor is back");
    let (c, l, r) = (at(&clean, 3.0), at(&left, 3.0), at(&right, 3.0));
    let yaw = |s: Sample| (s.truth.pose.theta - c.truth.pose.theta).to_degrees();
    assert!(
        yaw(l) > 0.15,
        "yawed {}° towards the failed left wheel",
        yaw(l)
    );
    assert!(
        yaw(r) < -0.15,
        "yawed {}° towards the failed right wheel",
        yaw(r)
    );
    let slower = 1.0 - l.truth.twist.vx / c.truth.twist.vx;
    assert!(slower > 0.005, "{:.2} % slower", 100.0 * slower);
}

#[test]
fn a_late_frame_reports_its_delay_only_inside_its_window() {
    let clean = run(&straight(), &[], 3.0);
    let faulty = run(
        &straight(),
        &["frame_late:15ms@1+0.5", "frame_late:2.5ms@1.2+0.1"],
        3.0,
    );
    for (c, f) in clean.iter().zip(&faulty) {
        let expected = match t(f) {
            x if (1.2..1.3).contains(&x) => Duration::from_micros(17_500),
            x if (1.0..1.5).contains(&x) => Duration::from_millis(15),
            _ => Duration::ZERO,
        };
        assert_eq!(f.delay, expected, "at {} s", t(f));
        assert!(
            same_frame(&c.frame, &f.frame),
            "contents and timestamp unchanged"
        );
    }
}

#[test]
fn active_faults_are_those_of_the_current_frame() {
    let vehicle = Vehicle::cycab();
    let mut sim =
        Simulator::new(&vehicle, &SimSettings::default(), WheelLaw::Separate, 1).expect("sim");
    let schedule = FaultSchedule::from_specs(["gyro_silent@0.01+0.01", "steer_frozen@0.016"])
        .expect("schedule");
    sim.set_faults(schedule).expect("fits");
    let command = Default::default();
    let mut seen = Vec::new();
    for _ in 0..15 {
        sim.step(&command);
        let names: Vec<_> = sim.active_faults().map(|f| f.kind.name()).collect();
        seen.push((sim.frame().time.as_nanos() / 1_000_000, names));
    }
    let at = |ms: i64| &seen.iter().find(|(t, _)| *t == ms).expect("frame").1;
    assert!(at(8).is_empty());
    assert_eq!(at(10), &["gyro_silent"]);
    assert_eq!(at(16), &["gyro_silent", "steer_frozen"]);
    assert_eq!(at(20), &["steer_frozen"]);
    assert_eq!(at(30), &["steer_frozen"]);
}

#[test]
fn faults_act_on_step_actuators_as_on_step() {
    let vehicle = Vehicle::cycab();
    let mut sim =
        Simulator::new(&vehicle, &SimSettings::default(), WheelLaw::Separate, 1).expect("sim");
    sim.set_faults(
        FaultSchedule::from_specs(["motor_failed:fl@0.1", "gyro_silent@0.1"]).expect("schedule"),
    )
    .expect("fits");
    let drive = ActuatorCommand {
        wheel_speed_rad_s: vehicle.per_wheel(|_| 5.0),
        steer_rad: 0.0,
        brake: false,
    };
    for _ in 0..100 {
        sim.step_actuators(&drive);
    }
    assert!(sim.frame().gyro_v.is_nan());
    let torques: Vec<_> = sim.wheels().iter().map(|w| w.torque).collect();
    assert_eq!(torques[0], 0.0);
    assert!(torques[1..].iter().all(|t| *t > 1.0), "{torques:?}");
    for _ in 0..100 {
        sim.step_actuators(&ActuatorCommand::braked(&vehicle, 0.0));
    }
    assert_eq!(
        sim.wheels()[0].torque,
        0.0,
        "a failed motor does not brake either"
    );
    assert!(sim.wheels()[1].torque < -1.0);
}

#[test]
fn a_schedule_without_effect_leaves_a_run_bit_identical() {
    let vehicle = Vehicle::cycab();
    let script = scenario("figure8")
        .and_then(|s| s.script(&vehicle))
        .expect("script");
    let settings = SimSettings::default();
    let record = |schedule: Option<FaultSchedule>| {
        let mut sim = Simulator::new(&vehicle, &settings, WheelLaw::Separate, 42).expect("sim");
        if let Some(schedule) = schedule {
            sim.set_faults(schedule).expect("fits");
        }
        let mut frames = vec![*sim.frame()];
        for _ in 0..5000 {
            let command = script.command_at(sim.frame().time);
            frames.push(*sim.step(&command));
            assert_eq!(sim.frame_delay(), Duration::ZERO);
        }
        (frames, sim.truth())
    };
    let (reference, truth) = record(None);
    // One fault of each kind, all after these 10 s.
    let later = FaultSchedule::from_specs([
        "encoder_stuck:rl@20+5",
        "encoder_dropout:rr@20",
        "gyro_silent@20",
        "gyro_saturated:high@20",
        "compass_disturbed:20deg@20",
        "steer_frozen@20",
        "motor_failed:fl@20",
        "frame_late:15ms@20",
    ])
    .expect("schedule");
    for schedule in [FaultSchedule::default(), later] {
        let (frames, end) = record(Some(schedule));
        assert_eq!(end, truth);
        for (a, b) in frames.iter().zip(&reference) {
            assert_eq!(a.gyro_v.to_bits(), b.gyro_v.to_bits());
            assert_eq!(a, b);
        }
    }
}

#[test]
fn the_example_file_has_one_fault_of_each_kind() {
    let schedule = FaultSchedule::from_toml(include_str!("../../../config/faults-example.toml"))
        .expect("example");
    let kinds: Vec<_> = schedule.faults().iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [
            FaultKind::EncoderStuck {
                wheel: WheelId::RearLeft
            },
            FaultKind::EncoderDropout {
                wheel: WheelId::RearRight
            },
            FaultKind::GyroSilent,
            FaultKind::GyroSaturated { rail: Rail::High },
            FaultKind::CompassDisturbed { offset_deg: 20.0 },
            FaultKind::SteerFrozen,
            FaultKind::MotorFailed {
                wheel: WheelId::FrontLeft
            },
            FaultKind::FrameLate {
                delay: Duration::from_millis(15)
            },
        ]
    );
    let first = schedule.faults()[0];
    assert_eq!(
        first,
        Fault::from_spec("encoder_stuck:rl@10+5").expect("spec")
    );
    assert_eq!(schedule.faults()[6].end, None);
    // Every fault of the example fits the cycab.
    let mut sim = Simulator::new(
        &Vehicle::cycab(),
        &SimSettings::default(),
        WheelLaw::Separate,
        1,
    )
    .expect("sim");
    sim.set_faults(schedule).expect("fits");
}

#[test]
fn whole_seconds_may_be_written_as_integers() {
    let text = "[[fault]]\nkind = \"gyro_silent\"\nstart_s = 3\nduration_s = 2\n";
    let schedule = FaultSchedule::from_toml(text).expect("integers");
    assert_eq!(
        schedule.faults()[0],
        Fault::from_spec("gyro_silent@3+2").expect("spec")
    );
    assert!(FaultSchedule::from_toml("").expect("empty").is_empty());
}

/// The error of reading `text` as a schedule, as printed.
fn toml_error(text: &str) -> String {
    let e = FaultSchedule::from_toml(text).expect_err(text).to_string();
    assert!(!e.contains('\n'), "one line: {e}");
    e
}

#[test]
fn schedule_errors_name_the_entry_key_line_and_column() {
    let two = "[[fault]]\nkind = \"gyro_silent\"\nstart_s = 1.0\n\n[[fault]]\n";
    assert_eq!(
        toml_error(&format!("{two}kind = \"encoder_stuck\"\nwheel = \"rx\"\nstart_s = 2.0\n")),
        "fault schedule: line 7, column 9: fault[1].wheel: unknown wheel \"rx\"; wheels are fl, fr, f, rl, rr"
    );
    assert_eq!(
        toml_error(&format!("{two}kind = \"steer_frozen\"\nstart_s = 2.0\nduration_s = -1.5\n")),
        "fault schedule: line 8, column 14: fault[1].duration_s: duration must be positive, got -1.5 s"
    );
    assert_eq!(
        toml_error(&format!(
            "{two}kind = \"gyro_silent\"\nwheel = \"rl\"\nstart_s = 2.0\n"
        )),
        "fault schedule: line 7, column 9: fault[1].wheel: gyro_silent takes no wheel"
    );
    assert_eq!(
        toml_error(&format!("{two}kind = \"motor_failed\"\nstart_s = 2.0\n")),
        "fault schedule: line 6, column 8: fault[1].wheel: missing: motor_failed needs wheel"
    );
    assert_eq!(
        toml_error(&format!("{two}kind = \"gyro_cooked\"\nstart_s = 2.0\n")),
        "fault schedule: line 6, column 8: fault[1].kind: unknown fault kind \"gyro_cooked\"; kinds are \
         encoder_stuck, encoder_dropout, gyro_silent, gyro_saturated, compass_disturbed, \
         steer_frozen, motor_failed, frame_late"
    );
    let e = toml_error(&format!("{two}kind = \"gyro_silent\"\nstart = 2.0\n"));
    assert!(
        e.starts_with("fault schedule: line 7, column 1: unknown field `start`"),
        "{e}"
    );
    let e = toml_error("[[fault]]\nkind = \"gyro_silent\"\n");
    assert!(e.contains("missing field `start_s`"), "{e}");
    let e = toml_error("[[faults]]\nkind = \"gyro_silent\"\n");
    assert!(e.contains("unknown field `faults`"), "{e}");
}

#[test]
fn malformed_specs_get_a_clear_one_line_message() {
    for (spec, message) in [
        (
            "encoder_stuck:rl",
            "fault spec \"encoder_stuck:rl\": no \"@start\"; expected kind[:parameter]@start[+duration], e.g. encoder_stuck:rl@10+5",
        ),
        (
            "encoder_stuck@10+5",
            "fault spec \"encoder_stuck@10+5\": encoder_stuck needs a wheel, e.g. encoder_stuck:rl@10+5",
        ),
        (
            "encoder_stuck:left@10",
            "fault spec \"encoder_stuck:left@10\": unknown wheel \"left\"; wheels are fl, fr, f, rl, rr",
        ),
        (
            "gyro_silent:rl@10",
            "fault spec \"gyro_silent:rl@10\": gyro_silent takes no parameter, got \"rl\"",
        ),
        (
            "gyro_saturated:max@10",
            "fault spec \"gyro_saturated:max@10\": unknown rail \"max\"; rails are high, low",
        ),
        (
            "compass_disturbed:20@5+10",
            "fault spec \"compass_disturbed:20@5+10\": offset \"20\" needs its unit, e.g. 20deg",
        ),
        (
            "compass_disturbed:200deg@5",
            "fault spec \"compass_disturbed:200deg@5\": offset must be within ±180°, got 200°",
        ),
        (
            "frame_late:0ms@12+1",
            "fault spec \"frame_late:0ms@12+1\": delay must be positive, got 0 ms",
        ),
        (
            "frame_late:15ms@twelve",
            "fault spec \"frame_late:15ms@twelve\": start \"twelve\" is not a number",
        ),
        (
            "gyro_silent@-1",
            "fault spec \"gyro_silent@-1\": start must be zero or positive, got -1 s",
        ),
        (
            "gyro_silent@10+-5",
            "fault spec \"gyro_silent@10+-5\": duration must be positive, got -5 s",
        ),
        (
            "gyro_silent@10+nan",
            "fault spec \"gyro_silent@10+nan\": duration \"nan\" is not a number",
        ),
    ] {
        let e = Fault::from_spec(spec).expect_err(spec).to_string();
        assert_eq!(e, message);
    }
}

#[test]
fn a_wheel_the_vehicle_lacks_is_refused_when_attached() {
    let attach = |vehicle: &str, spec: &str| {
        let vehicle = Vehicle::builtin(vehicle).expect("shipped");
        let mut sim =
            Simulator::new(&vehicle, &SimSettings::default(), WheelLaw::Separate, 1).expect("sim");
        let schedule = FaultSchedule::from_specs(["gyro_silent@1", spec]).expect("schedule");
        sim.set_faults(schedule).map_err(|e| e.to_string())
    };
    assert_eq!(
        attach("tricycle", "encoder_stuck:fl@10+5"),
        Err("fault[1] encoder_stuck:fl@10+5: the tricycle has no wheel fl; its wheels are f, rl, rr".into())
    );
    assert_eq!(
        attach("cycab", "encoder_dropout:f@1"),
        Err(
            "fault[1] encoder_dropout:f@1: the cycab has no wheel f; its wheels are fl, fr, rl, rr"
                .into()
        )
    );
    assert_eq!(
        attach("tricycle", "motor_failed:rl@1"),
        Err(
            "fault[1] motor_failed:rl@1: the tricycle's wheel rl has no motor; motors drive f"
                .into()
        )
    );
    assert_eq!(attach("tricycle", "motor_failed:f@1"), Ok(()));
    assert_eq!(attach("tricycle", "encoder_stuck:f@1"), Ok(()));
}

#[test]
fn a_hand_built_schedule_is_checked_too() {
    let at = |s: f64| odocab_model::Time::ZERO + Duration::from_secs_f64(s);
    let fault = |kind, start, end: Option<f64>| Fault {
        kind,
        start: at(start),
        end: end.map(at),
    };
    let ok = fault(FaultKind::SteerFrozen, 1.0, Some(2.0));
    assert!(FaultSchedule::new(vec![ok]).is_ok());
    for (bad, message) in [
        (
            fault(FaultKind::SteerFrozen, 2.0, Some(2.0)),
            "fault schedule: fault[1] steer_frozen@2+0: duration must be positive, got 0 s",
        ),
        (
            fault(FaultKind::CompassDisturbed { offset_deg: f64::NAN }, 1.0, None),
            "fault schedule: fault[1] compass_disturbed:NaNdeg@1: offset must be within ±180°, got NaN°",
        ),
        (
            fault(FaultKind::FrameLate { delay: Duration::ZERO }, 1.0, None),
            "fault schedule: fault[1] frame_late:0ms@1: delay must be positive, got 0 ns",
        ),
    ] {
        let e = FaultSchedule::new(vec![ok, bad]).expect_err(message);
        assert_eq!(e.to_string(), message);
    }
}
