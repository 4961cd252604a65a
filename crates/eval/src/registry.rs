//! Every estimator the evaluation runs. Adding one is one line in [`setups`] (the
//! onboard ones) or [`campaign_setups`] (the offline ones: `ekf-smoother`, whose
//! estimates come late).
//!
//! `ekf-oracle` is `ekf` given the simulator's true parameters through its calibration
//! ([`oracle_calibration`]): the only place where truth reaches an estimator, as a
//! reference bound for what better calibration could buy.

use crate::error::{EvalError, Result};
use odocab_filter::{
    with_wheel_radii, Calibration, Ekf, EkfSmoother, Estimator, FixPrior, ModelEkf,
    OdometryEstimator, SeedEkf, StartPrior,
};
use odocab_model::{Pose2, Vehicle};
use odocab_sim::Simulator;

/// The oracle's prior on the gyro's bias: known to 0.01 °/s (it still walks).
const ORACLE_BIAS_SIGMA_DEG_S: f64 = 0.01;
/// The oracle's prior on the gyro's scale: its true characteristic, to 0.01 %.
const ORACLE_GYRO_SCALE_SIGMA: f64 = 1e-4;
/// The oracle's prior on the distance scale: the true radii leave only the ground's
/// bumps and the tyres' slip, 0.05 %.
const ORACLE_SCALE_SIGMA: f64 = 5e-4;

/// A fresh instance of every onboard estimator on `sim`'s run ([`setups`]): all given
/// `calibration` and starting at the run's nominal start, as uncertain as
/// `calibration.start` says (but `ekf-oracle`, given the truth and the true start as if
/// surveyed). Each run gets its own; the vector is built once per run, outside the
/// 500 Hz loop.
pub fn estimators(calibration: &Calibration, sim: &Simulator) -> Result<Vec<Box<dyn Estimator>>> {
    build_all(&setups(calibration, sim)?)
}

/// The same for a campaign: the onboard estimators, then the offline ones
/// ([`campaign_setups`]).
pub fn campaign_estimators(
    calibration: &Calibration,
    sim: &Simulator,
) -> Result<Vec<Box<dyn Estimator>>> {
    build_all(&campaign_setups(calibration, sim)?)
}

/// The estimators run offline only, after the onboard ones in a campaign: their
/// estimates of a frame come later ([`Estimator::is_delayed`]), so the vehicle's
/// runtime and its recordings leave them out.
pub const OFFLINE: &[&str] = &["ekf-smoother"];

/// The setups of a campaign: the onboard ones ([`setups`]), then `ekf-smoother` on
/// `ekf`'s.
pub fn campaign_setups(calibration: &Calibration, sim: &Simulator) -> Result<Vec<Setup>> {
    let mut all = setups(calibration, sim)?;
    let smoother = all.iter().find(|s| s.name == "ekf").map(|ekf| Setup {
        name: "ekf-smoother",
        ..ekf.clone()
    });
    all.extend(smoother);
    Ok(all)
}

/// Every estimator of `setups`, built.
pub fn build_all(setups: &[Setup]) -> Result<Vec<Box<dyn Estimator>>> {
    setups
        .iter()
        .map(|s| build(s.name, &s.calibration, s.start))
        .collect()
}

/// One estimator as it is set up: its name, its calibration and its start. A
/// recording keeps these, so replay builds the very same estimators.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Its name.
    pub name: &'static str,
    /// What it is told of the vehicle.
    pub calibration: Calibration,
    /// Where it starts.
    pub start: Pose2,
}

/// The onboard estimators of a run, unbuilt: what the vehicle's runtime runs and its
/// recordings hold.
pub fn setups(calibration: &Calibration, sim: &Simulator) -> Result<Vec<Setup>> {
    let start = sim.nominal_start();
    let oracle = oracle_calibration(sim.vehicle(), sim)?;
    let setup = |name, calibration: &Calibration| Setup {
        name,
        calibration: calibration.clone(),
        start,
    };
    let oracle = Setup {
        start: sim.truth().pose,
        ..setup("ekf-oracle", &oracle)
    };
    Ok(vec![
        setup("odometry", calibration),
        setup("seed-ekf", calibration),
        setup("model-ekf", calibration),
        setup("ekf", calibration),
        oracle,
    ])
}

/// Every estimator name [`build`] knows, in table order.
pub const NAMES: &[&str] = &[
    "odometry",
    "seed-ekf",
    "model-ekf",
    "ekf",
    "ekf-oracle",
    "ekf-smoother",
];

/// The estimator called `name`, given `calibration`, starting at `start`.
pub fn build(name: &str, calibration: &Calibration, start: Pose2) -> Result<Box<dyn Estimator>> {
    Ok(match name {
        "odometry" => Box::new(OdometryEstimator::calibrated(calibration, start)?),
        "seed-ekf" => Box::new(SeedEkf::new(calibration, start)?),
        "model-ekf" => Box::new(ModelEkf::new(calibration, start)?),
        "ekf" => Box::new(Ekf::new(calibration, start)?),
        "ekf-oracle" => Box::new(Ekf::new(calibration, start)?.named("ekf-oracle")),
        "ekf-smoother" => Box::new(EkfSmoother::new(calibration, start)?),
        other => {
            return Err(EvalError::Invalid(format!(
                "unknown estimator {other:?}; known: {}",
                NAMES.join(", ")
            )))
        }
    })
}

/// `ekf`'s calibration with the simulator's truth: the true rolling radii, the gyro's
/// true characteristic and its turn-on bias, the start surveyed, the fix sensor's true
/// noise and lever arm.
pub fn oracle_calibration(vehicle: &Vehicle, sim: &Simulator) -> Result<Calibration> {
    let mut radii = vehicle.per_wheel(|w| w.radius_m);
    for (w, state) in vehicle.wheels().iter().zip(sim.wheels()) {
        radii.set(w.id, state.radius);
    }
    let nominal = Calibration::nominal(vehicle);
    let fix = sim.fix_sensor().map_or(nominal.fix, |f| {
        let c = f.config();
        FixPrior {
            sigma_m: c.noise_m,
            lever_arm_m: [c.lever_x_m, c.lever_y_m],
        }
    });
    Ok(Calibration {
        vehicle: with_wheel_radii(vehicle, &radii)?,
        gyro: sim.gyro_calibration(),
        gyro_bias_rad_s: sim.truth().gyro_bias_rad_s,
        gyro_bias_sigma_rad_s: ORACLE_BIAS_SIGMA_DEG_S.to_radians(),
        scale_sigma: ORACLE_SCALE_SIGMA,
        gyro_scale_sigma: ORACLE_GYRO_SCALE_SIGMA,
        start: StartPrior::SURVEYED,
        fix,
        ..nominal
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `OFFLINE` (what recordings and the runtime leave out, by name) and
    /// `Estimator::is_delayed` (what the record tap skips, by estimator) say the same,
    /// or a recording's slots would not match its header.
    #[test]
    fn the_offline_estimators_are_exactly_the_delayed_ones() {
        let cycab = Vehicle::cycab();
        let calibration = Calibration::nominal(&cycab);
        for name in NAMES {
            let e = build(name, &calibration, Pose2::default()).expect("known");
            assert_eq!(e.is_delayed(), OFFLINE.contains(name), "{name}");
            assert_eq!(e.name(), *name);
        }
    }
}
