//! Writes the input of `scripts/filterpy-compare.sh` and times `ekf` on the same drive.
//!
//! `cargo run --release -p odocab-filter --example filterpy_input -- OUT.csv [MINUTES]`
//!
//! The drive is synthetic (tests/common: ideal rolling, exact gyro volts, a 0.2 °/s
//! bias). OUT.csv holds, per frame, what `ekf` derives from the raw frame before its
//! filter runs (time, the least-squares odometry's Δs, Δθ, β, the gyro's volts, the
//! standstill counter), and a header with every constant, so that the FilterPy side
//! runs the same filter model on the same numbers. The Rust figure printed here is for
//! the whole estimator on the raw frames (encoder unwrapping and the least-squares
//! odometry included), which the FilterPy side is handed precomputed.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{drive, lap};
use odocab_filter::{chi_square_quantile, Calibration, Ekf, EkfSettings, Estimator};
use odocab_model::encoder::EncoderCounter;
use odocab_model::{Pose2, SteerGeometry, Vehicle, WheelOdometry};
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
    let s = EkfSettings::default();

    // The header: every constant the filter uses.
    let q = vehicle.encoder().rad_per_count();
    let wheels: Vec<_> = vehicle.wheels().iter().filter(|w| w.has_encoder).collect();
    let n = wheels.len() as f64;
    let r2 = wheels.iter().map(|w| w.radius_m * w.radius_m).sum::<f64>() / n;
    let sbb: f64 = wheels.iter().map(|w| w.y_m * w.y_m).sum();
    let var_d = 2.0 * q * q * r2 / 12.0;
    let mut text = String::new();
    let consts = [
        ("v0", cal.gyro.zero_rate_v),
        ("scale", cal.gyro.scale_v_per_rad_s),
        ("linear", cal.gyro.linear_range_rad_s),
        ("bias_sigma", cal.gyro_bias_sigma_rad_s),
        ("scale_sigma", cal.scale_sigma),
        ("curv_sigma", cal.curvature_sigma_rad_m),
        ("gyro_scale_sigma", cal.gyro_scale_sigma),
        ("start_position_sigma", cal.start.position_sigma_m),
        ("start_heading_sigma", cal.start.heading_sigma_rad),
        ("gyro_sigma", s.gyro_sigma_rad_s),
        ("bias_walk", s.bias_walk_rad_s_sqrt_s),
        ("gyro_scale_walk", s.gyro_scale_walk_per_sqrt_s),
        ("noise_samples", f64::from(s.noise_from_standstill_samples)),
        ("margin", s.saturation_margin_rad_s),
        ("q_speed", s.q_speed),
        ("q_along", s.q_along),
        ("q_cross", s.q_cross),
        ("q_turn", s.q_turn),
        ("slip_rel", s.slip_rel),
        ("q_yaw_per_m", s.q_yaw_per_m),
        ("scrub_rel", s.scrub_rel),
        ("fallback_q", s.fallback_q_per_rad),
        ("blind_var", s.blind_rate_var),
        ("still_frames", f64::from(s.still_frames)),
        ("zupt_sigma", s.zupt_sigma_m_s),
        ("yaw_window", s.yaw_window_s),
        ("odo_gate", chi_square_quantile(1, s.odometry_gate)?),
        ("compass_bias_sigma", s.compass_bias_sigma_rad),
        ("var_s", var_d / n),
        ("var_theta", var_d / sbb),
        ("mass", s.mass_kg),
        ("cornering", s.cornering_n_per_rad),
        ("slide_uncertainty", s.slide_uncertainty),
        ("slide_length", s.slide_length_m),
    ];
    let mut header: Vec<String> = consts.iter().map(|(k, v)| format!("{k}={v:e}")).collect();
    // Every wheel's position from R, for the tyres' slide.
    for (i, w) in vehicle.wheels().iter().enumerate() {
        header.push(format!("x{i}={:e} y{i}={:e}", w.x_m, w.y_m));
    }
    writeln!(text, "# {}", header.join(" "))?;
    // Per frame: the odometry step, the gyro, the standstill count, and the linkage's
    // (sin δ_i, cos δ_i) at the step's φ, as ekf's front end derives them.
    writeln!(text, "t,has_odo,ds,dtheta,beta,gyro_v,quiet,trig...")?;

    // What ekf's front end derives from each frame (the same rules as its WheelReader).
    let odometry = WheelOdometry::new(&vehicle);
    let bits = vehicle.encoder().counter_bits;
    let mut counters = vec![EncoderCounter::new(bits)?; vehicle.wheels().len()];
    let mut fresh = vec![false; vehicle.wheels().len()];
    let (mut last_steer, mut quiet) = (None::<f64>, 0u32);
    for f in &d.frames {
        let mut rotations = vehicle.per_wheel(|_| None);
        let (mut used, mut moved) = (0, false);
        for (i, w) in vehicle.wheels().iter().enumerate() {
            if let (true, Some(raw)) = (w.has_encoder, f.encoders.get(w.id).flatten()) {
                let delta = counters[i].update(raw)?;
                if fresh[i] {
                    rotations.set(w.id, Some(delta as f64 * q));
                    used += 1;
                    moved |= delta != 0;
                }
                fresh[i] = true;
            }
        }
        let phi = last_steer.map_or(f.steer_rad, |l| (l + f.steer_rad) / 2.0);
        last_steer = Some(f.steer_rad);
        quiet = if used == 0 || moved { 0 } else { quiet + 1 };
        let geometry = SteerGeometry::new(&vehicle, phi);
        let (has, ds, dth) = if used > 0 {
            let inc = odometry.increment_with(&rotations, &geometry)?.increment;
            (1, inc.ds, inc.dtheta)
        } else {
            (0, 0.0, 0.0)
        };
        let t = f.time.as_secs_f64();
        let beta = geometry.beta;
        write!(
            text,
            "{t},{has},{ds:e},{dth:e},{beta:e},{:e},{quiet}",
            f.gyro_v
        )?;
        for (s, c) in &geometry.trig[..vehicle.wheels().len()] {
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
