//! The CAN backend on replayed frames: a simulated drive's sensor frames sent through
//! the simulated vehicle's DBC (config/can/sim.dbc) into a candump log, that log
//! replayed as the bus, the backend's frames compared with the simulator's, and its
//! commands decoded back from the frames it sent.

use odocab_can::{CanBackend, CanBus, ReplayBus};
use odocab_log::can::candump::write_candump;
use odocab_log::can::dbc::Dbc;
use odocab_log::can::vehicle::VehicleCan;
use odocab_log::run_csv::Mapping;
use odocab_model::run::RUN_WHEELS;
use odocab_model::{ActuatorCommand, DriveCommand, SensorFrame, Vehicle, WheelLaw};
use odocab_runtime::backend::{BackendFault, VehicleBackend};
use odocab_sim::{SimSettings, Simulator};
use std::path::{Path, PathBuf};

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/can")
        .join(name)
}

/// A drive of `n` periods turning left at 1 m/s, and each period's command.
fn drive(vehicle: &Vehicle, n: usize) -> (Vec<SensorFrame>, Vec<ActuatorCommand>) {
    let mut sim = Simulator::new(vehicle, &SimSettings::default(), WheelLaw::Separate, 3)
        .expect("the simulator");
    let drive = DriveCommand {
        front_speed_m_s: 1.0,
        steer_rad: 0.2,
    };
    let (mut frames, mut commands) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let cmd =
            ActuatorCommand::from_drive(vehicle, WheelLaw::Separate, &drive, sim.frame().steer_rad);
        frames.push(*sim.step_actuators(&cmd));
        commands.push(cmd);
    }
    (frames, commands)
}

#[test]
fn replayed_frames_become_the_simulators_sensor_frames() {
    let vehicle = Vehicle::cycab();
    let mapping = Mapping::from_file(config("sim.toml")).unwrap();
    let can = VehicleCan::new(&mapping, &vehicle).unwrap();
    let (frames, _) = drive(&vehicle, 600);
    let mut bus_frames = Vec::new();
    for f in &frames {
        bus_frames.extend(can.sensor_frames(f).unwrap());
    }
    let dir = std::env::temp_dir().join(format!("odocab-can-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("drive.log");
    write_candump(&log, "can0", &bus_frames).unwrap();
    let mut backend = CanBackend::new(ReplayBus::open(&log).unwrap(), &mapping, &vehicle).unwrap();
    let t0 = frames[0].time;
    let mut compasses = 0;
    for f in &frames {
        let got = backend.read().unwrap().frame;
        assert_eq!(got.time.as_nanos(), f.time.as_nanos() - t0.as_nanos());
        // The counters exactly; the rest to half the DBC's resolution.
        for id in RUN_WHEELS {
            assert_eq!(got.encoders.get(id), f.encoders.get(id), "{id:?}");
        }
        assert!((got.steer_rad - f.steer_rad).abs() <= 0.5e-9);
        assert!(
            (got.gyro_v - f.gyro_v).abs() <= 1e-9 || (got.gyro_v.is_nan() && f.gyro_v.is_nan())
        );
        match (got.compass_rad, f.compass_rad) {
            (Some(a), Some(b)) => {
                assert!((a - b).abs() <= 1e-9);
                compasses += 1;
            }
            (None, None) => {}
            other => panic!("compass {other:?}"),
        }
        assert!(got.battery_v.is_nan() && got.fix.is_none());
    }
    assert!(compasses > 0, "the drive has compass samples");
    assert_eq!(backend.read().unwrap_err(), BackendFault::Disconnected);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn commands_go_out_as_frames_the_dbc_decodes_back() {
    let vehicle = Vehicle::cycab();
    let mapping = Mapping::from_file(config("sim.toml")).unwrap();
    let dbc = Dbc::from_file(config("sim.dbc")).unwrap();
    let (_, commands) = drive(&vehicle, 50);
    let mut backend = CanBackend::new(ReplayBus::new(Vec::new()), &mapping, &vehicle).unwrap();
    let braked = ActuatorCommand::braked(&vehicle, -0.1);
    for c in commands.iter().chain([&braked]) {
        backend.write(c).unwrap();
    }
    let sent = &backend.bus().sent;
    // Four wheel frames (one per multiplexor value) and one steering frame each.
    assert_eq!(sent.len(), 5 * (commands.len() + 1));
    for (c, frames) in commands.iter().chain([&braked]).zip(sent.chunks(5)) {
        let mut wheels = Vec::new();
        let (mut steer, mut brake) = (f64::NAN, f64::NAN);
        for f in frames {
            let m = &dbc.messages()[dbc.message_of(f.id, f.extended).unwrap()];
            m.decode(f.data(), |_, s, v| match s.name.as_str() {
                "SteerTarget" => steer = v.physical,
                "Brake" => brake = v.physical,
                "Wheel" => {}
                name => wheels.push((name.to_string(), v.physical)),
            });
        }
        assert!((steer - c.steer_rad).abs() <= 0.5e-6);
        assert_eq!(brake, if c.brake { 1.0 } else { 0.0 });
        let names = ["SpeedFL", "SpeedFR", "SpeedRL", "SpeedRR"];
        let ids = [RUN_WHEELS[0], RUN_WHEELS[1], RUN_WHEELS[3], RUN_WHEELS[4]];
        assert_eq!(wheels.len(), 4);
        for (name, id) in names.iter().zip(ids) {
            let (_, v) = wheels.iter().find(|(n, _)| n == name).unwrap();
            let want = if c.brake {
                0.0
            } else {
                c.wheel_speed_rad_s.get(id).unwrap()
            };
            assert!((v - want).abs() <= 0.5e-6, "{name}: {v} for {want}");
        }
    }
    // Nothing on the bus: a timeout, not a frame.
    let mut quiet = CanBackend::new(ReplayBus::new(Vec::new()), &mapping, &vehicle).unwrap();
    assert_eq!(quiet.read().unwrap_err(), BackendFault::Disconnected);
    struct Silent;
    impl CanBus for Silent {
        fn recv(&mut self) -> Result<Option<odocab_log::can::CanFrame>, BackendFault> {
            Ok(None)
        }
        fn send(&mut self, _: &odocab_log::can::CanFrame) -> Result<(), BackendFault> {
            Ok(())
        }
    }
    let mut silent = CanBackend::new(Silent, &mapping, &vehicle).unwrap();
    assert_eq!(silent.read().unwrap_err(), BackendFault::Timeout);
}

#[test]
fn a_mapping_the_backend_cannot_drive_is_refused_with_its_key() {
    let vehicle = Vehicle::cycab();
    let dir = std::env::temp_dir().join(format!("odocab-can-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dbc = config("sim.dbc").display().to_string();
    let refused = |body: &str| {
        let p = dir.join("m.toml");
        std::fs::write(&p, format!("dbc = {dbc:?}\n{body}")).unwrap();
        let m = Mapping::from_file(&p).unwrap();
        VehicleCan::new(&m, &vehicle).unwrap_err().to_string()
    };
    let e = refused("[wheels.fl]\ncounts = \"CountFL\"\ncounter = \"wrapping\"\nbits = 8\n");
    assert!(
        e.contains("wheels.fl.counts") && e.contains("at least the vehicle's 16 bits"),
        "{e}"
    );
    let e = refused("[wheels.fl]\nspeed = \"CountFL\"\n");
    assert!(e.contains("not speeds"), "{e}");
    let e = refused("[gyro]\nsignal = \"GyroVoltage\"\nunit = \"deg/s\"\n");
    assert!(e.contains("gyro's voltage"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
