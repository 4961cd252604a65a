//! The constants of `ekf`, each with its unit and why it has its value
//! (`docs/estimation.md` gives the numbers behind them).

/// Settings of [`Ekf`](super::Ekf).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EkfSettings {
    /// White noise of one gyro sample, rad/s (seed's rate table: ≈ 0.2 °/s).
    pub gyro_sigma_rad_s: f64,
    /// Random walk of the gyro's bias, rad/s per √s.
    pub bias_walk_rad_s_sqrt_s: f64,
    /// Random walk of the gyro's scale error, per √s (it follows the gyro's
    /// temperature).
    pub gyro_scale_walk_per_sqrt_s: f64,
    /// Samples at standstill (degrees of freedom, pooled over the stops) after which
    /// their spread replaces `gyro_sigma_rad_s`; 0 never.
    pub noise_from_standstill_samples: u32,
    /// A reading this close to the edge of the linear range, rad/s, counts as saturated
    /// (noise and bias let a clipped output wander just inside the range).
    pub saturation_margin_rad_s: f64,
    /// Random walk of R's speed between frames, (m/s)²/s.
    pub q_speed: f64,
    /// Along-track position noise, m²/m.
    pub q_along: f64,
    /// Cross-track position noise (tyre side slip, steering sensor offset), m²/m.
    pub q_cross: f64,
    /// Position noise in turns, along and across, per radian of turn and per rad⁸ of R's
    /// travel angle β: what is left of the scrub of a linkage that misses the Jeantaud
    /// condition once its steady slide is modelled, steeply more near full lock (an
    /// empirical eighth power, fitted to UMBmark's corners; docs/estimation.md), m²/rad⁹.
    pub q_turn: f64,
    /// Mass of the vehicle, kg (seed: 300 kg with batteries): with the tyres' cornering
    /// stiffness it sets how far R's direction of travel leaves β in a turn
    /// ([`steady_slide`](odocab_model::slip::steady_slide)).
    pub mass_kg: f64,
    /// Cornering stiffness of one tyre, N/rad (a tyre's data: about 12 times its
    /// static load per radian, 9000 N/rad under the Cycab's 75 kg).
    pub cornering_n_per_rad: f64,
    /// Relative uncertainty of that slide (load transfer, tyre pressure, ground).
    pub slide_uncertainty: f64,
    /// Length over which the slide's error stays the same, m: the cross-track noise is
    /// (σ·slide)²·L·|Δs|.
    pub slide_length_m: f64,
    /// Odometry speed noise from wheel slip, relative to the speed.
    pub slip_rel: f64,
    /// Odometry yaw noise from differential slip, rad²/m.
    pub q_yaw_per_m: f64,
    /// Odometry yaw noise from tyre scrub in turns, relative to the turn, per yaw window
    /// (4 %: at 2 % the corners' scrub, the same sign corner after corner, taught the
    /// gyro and wheel scales an error that `ekf-smoother` then carried back over the
    /// whole run; docs/estimation.md).
    pub scrub_rel: f64,
    /// Travel angle at which the yaw windows' scrub noise has doubled, rad (it grows as
    /// 1 + (β/β_s)⁴): near full lock the scrub is one error over the whole corner,
    /// which the windows would otherwise take for a gyro or wheel scale (UMBmark's
    /// corners, β ≈ 0.38, get 1.8 times the noise; circles50's 0.23, 1.1 times).
    pub scrub_beta_rad: f64,
    /// Heading noise when odometry stands in for the gyro, rad²/rad of turn.
    pub fallback_q_per_rad: f64,
    /// Heading noise when neither gyro nor odometry is there, (rad/s)² of unknown rate.
    pub blind_rate_var: f64,
    /// Time constant of the low-pass on odometry's yaw rate less the model's, s: the
    /// slide detector (blind.rs; a frame's counts alone are 9 °/s of quantization).
    pub slide_tau_s: f64,
    /// Disagreement the linkage's scrub explains while the wheels roll, rad/s (4.8 °/s
    /// at most over the shipped scenarios, seed 1).
    pub slide_floor_rad_s: f64,
    /// σ of odometry's yaw rate per rad/s of disagreement beyond the floor under slide
    /// (odometry's yaw error is 1–1.9 times the disagreement at 20 km/h at full lock,
    /// seeds 1–3).
    pub slide_gain: f64,
    /// Length of the blocks over which the gyro's rate is averaged to see it change,
    /// s (shape.rs: the datasheet gyro's unmodelled shape).
    pub shape_block_s: f64,
    /// Frames without a single count on any wheel before the vehicle counts as stopped.
    pub still_frames: u32,
    /// Noise of the zero-velocity pseudo-measurement, m/s.
    pub zupt_sigma_m_s: f64,
    /// Length of the window over which odometry's yaw is compared with the gyro's, s.
    pub yaw_window_s: f64,
    /// Probability of the odometry gates (speed and yaw).
    pub odometry_gate: f64,
    /// Use the compass.
    pub use_compass: bool,
    /// Compass noise, rad.
    pub compass_sigma_rad: f64,
    /// Prior standard deviation of the compass's bias, rad.
    pub compass_bias_sigma_rad: f64,
    /// Probability of the compass gate.
    pub compass_gate: f64,
    /// Probability of the position fixes' gate (χ² with 2 degrees of freedom): 0.99,
    /// NIS ≤ 9.21, refuses 1 % of good fixes; of 10–30 m jumps at σ = 2 m only those
    /// the noise brings back within about 6 m pass, 0.1 % (none of 459 in the test;
    /// 0.999 let one through; docs/estimation.md).
    pub fix_gate: f64,
    /// Consecutive fixes refused by the gate, each agreeing with the one before, after
    /// which the filter takes itself for wrong and re-acquires on the fixes; 0 never.
    pub fix_reacquire: u32,
    /// How the compass's and the fixes' noise is learnt on board.
    pub noise_learning: super::NoiseLearning,
}

impl EkfSettings {
    /// The defaults, with the gyro's noise taken from `calibration` where a static
    /// recording measured it.
    pub fn calibrated(calibration: &crate::Calibration) -> EkfSettings {
        let mut s = EkfSettings::default();
        if let Some(g) = calibration.gyro_noise {
            s.gyro_sigma_rad_s = g.white_rad_per_sqrt_s * crate::GYRO_SAMPLE_HZ.sqrt();
            if let Some(walk) = g.bias_walk_rad_s_per_sqrt_s {
                s.bias_walk_rad_s_sqrt_s = walk;
            }
        }
        s
    }
}

impl Default for EkfSettings {
    fn default() -> EkfSettings {
        EkfSettings {
            gyro_sigma_rad_s: 0.2f64.to_radians(),
            bias_walk_rad_s_sqrt_s: 0.005f64.to_radians(),
            gyro_scale_walk_per_sqrt_s: 1e-4,
            noise_from_standstill_samples: 500,
            saturation_margin_rad_s: 2f64.to_radians(),
            q_speed: 0.5,
            q_along: 2e-7,
            q_cross: 5e-7,
            q_turn: 0.04,
            mass_kg: 300.0,
            cornering_n_per_rad: 9000.0,
            slide_uncertainty: 0.07,
            slide_length_m: 3.0,
            slip_rel: 0.005,
            q_yaw_per_m: 1e-5,
            scrub_rel: 0.04,
            scrub_beta_rad: 0.4,
            fallback_q_per_rad: 1e-3,
            blind_rate_var: 0.25,
            slide_tau_s: 0.1,
            slide_floor_rad_s: 6f64.to_radians(),
            slide_gain: 2.0,
            shape_block_s: 0.5,
            still_frames: 25,
            zupt_sigma_m_s: 0.005,
            yaw_window_s: 0.1,
            odometry_gate: 0.9999,
            use_compass: true,
            compass_sigma_rad: 1.0f64.to_radians(),
            compass_bias_sigma_rad: 5f64.to_radians(),
            compass_gate: 0.999,
            fix_gate: 0.99,
            fix_reacquire: 5,
            noise_learning: super::NoiseLearning::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{Calibration, GyroNoise};
    use odocab_model::Vehicle;

    #[test]
    fn a_measured_gyro_noise_replaces_the_default_white_noise_and_bias_walk() {
        let mut cal = Calibration::nominal(&Vehicle::cycab());
        assert_eq!(EkfSettings::calibrated(&cal), EkfSettings::default());
        cal.gyro_noise = Some(GyroNoise {
            white_rad_per_sqrt_s: 0.01,
            bias_walk_rad_s_per_sqrt_s: None,
        });
        let white_only = EkfSettings::calibrated(&cal);
        // One 500 Hz sample of an angle random walk N has σ = N·√500.
        assert!((white_only.gyro_sigma_rad_s - 0.223_606_797_749_979).abs() < 1e-15);
        assert_eq!(
            white_only.bias_walk_rad_s_sqrt_s,
            EkfSettings::default().bias_walk_rad_s_sqrt_s
        );
        cal.gyro_noise = Some(GyroNoise {
            white_rad_per_sqrt_s: 0.01,
            bias_walk_rad_s_per_sqrt_s: Some(3e-5),
        });
        assert_eq!(EkfSettings::calibrated(&cal).bias_walk_rad_s_sqrt_s, 3e-5);
    }
}
