//! Writes the input of `scripts/filterpy-compare.sh` and times `ekf` on the same drive.
//!
//! `cargo run --release -p odocab-filter --example filterpy_input -- OUT.csv [MINUTES]`
//!
//! The drive is synthetic (tests/common: ideal rolling, exact gyro volts, a 0.2 °/s
//! bias). OUT.csv holds, per frame, what `ekf`'s front end derives from the raw frame
//! before its filter runs (`Ekf::model_input`: the step, the least-squares odometry's
//! Δs, Δθ, β, the gyro's usable rate, the standstill counter…), and a header with every
//! constant (`Ekf::model_constants`), so that the FilterPy side runs the same filter
//! model on the same numbers. The Rust figure printed here is for
//! the whole estimator on the raw frames (encoder unwrapping and the least-squares
//! odometry included), which the FilterPy side is handed precomputed.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{drive, lap};
use odocab_filter::{Calibration, Ekf, Estimator};
use odocab_model::{Pose2, Vehicle};
use std::fmt::Write as _;
use std::time::Instant;

type Error = Box<dyn std::error::Error>;

fn main() -> Result<(), Error> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .ok_or("usage: filterpy_input OUT.csv [MINUTES]")?;
    let minutes: f64 = args.next().map_or(Ok(5.0), |m| m.parse())?;
    let vehicle = Vehicle::cycab();
    let d = drive(&vehicle, &lap(minutes), 0.2f64.to_radians(), None);
    let cal = Calibration::nominal(&vehicle);
    let ekf = Ekf::new(&cal, Pose2::default())?;

    // The header: every constant the filter uses, as the filter holds it.
    let mut text = String::new();
    let header: Vec<String> = ekf
        .model_constants()
        .iter()
        .map(|(k, v)| format!("{k}={v:e}"))
        .collect();
    writeln!(text, "# {}", header.join(" "))?;
    // Per frame, what ekf's front end hands its filter (Ekf::model_input): the step, the
    // odometry's (Δs, Δθ, Δθ from the wheels), β and the model's curvature at the step's
    // φ, the gyro's usable rate and the compass (NaN: none), the standstill count, the
    // encoders' quantum, and the linkage's (sin δ_i, cos δ_i).
    writeln!(
        text,
        "t,dt,has_odo,ds,dtheta,yaw_from_wheels,beta,curvature,rate,compass,quiet,quantum,trig..."
    )?;
    let wheels = vehicle.wheels().len();
    for f in ekf.model_input(&d.frames)? {
        let (has, ds, dth, yaw) = match f.odometry {
            Some(w) => (
                1,
                w.increment.ds,
                w.increment.dtheta,
                u8::from(w.yaw_from_wheels),
            ),
            None => (0, 0.0, 0.0, 0),
        };
        write!(
            text,
            "{},{:e},{has},{ds:e},{dth:e},{yaw},{:e},{:e},{:e},{:e},{},{:e}",
            f.time_s,
            f.dt_s,
            f.geometry.beta,
            f.curvature_per_m,
            f.rate_rad_s.unwrap_or(f64::NAN),
            f.compass_rad.unwrap_or(f64::NAN),
            f.quiet_frames,
            f.quantum_counts
        )?;
        for (s, c) in &f.geometry.trig[..wheels] {
            write!(text, ",{s:e},{c:e}")?;
        }
        writeln!(text)?;
    }
    std::fs::write(&out, text)?;

    // Time the whole estimator on the raw frames, repeating until a second has passed.
    let (mut steps, mut reps) = (0u64, 0u32);
    let start = Instant::now();
    let mut last = None;
    while reps == 0 || start.elapsed().as_secs_f64() < 1.0 {
        let mut e = Ekf::new(&cal, Pose2::default())?;
        for (f, c) in d.frames.iter().zip(&d.commands) {
            e.update(f, c)?;
        }
        steps += d.frames.len() as u64;
        reps += 1;
        last = Some(e);
    }
    let rate = steps as f64 / start.elapsed().as_secs_f64();
    let e = last.ok_or("no run")?;
    let x = e.belief().x();
    let truth = d.truth.last().copied().unwrap_or_default();
    println!("frames {}", d.frames.len());
    println!("rust_steps_per_s {rate:.0}");
    println!(
        "rust_final x={:.6} y={:.6} theta={:.6} bias={:.6e}",
        x[0], x[1], x[2], x[4]
    );
    println!(
        "truth_final x={:.6} y={:.6} theta={:.6}",
        truth.x, truth.y, truth.theta
    );
    Ok(())
}
