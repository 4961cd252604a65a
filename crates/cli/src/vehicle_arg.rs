//! `--config FILE` (or a shipped vehicle's name) to a checked vehicle, and the flags of
//! a simulated vehicle that `scenario` and `sim` share.

use anyhow::{Context, Result};
use odocab_eval::calib::OdometryFit;
use odocab_eval::filter::Calibration;
use odocab_eval::sim::SimSettings;
use odocab_eval::CalibrationDrive;
use odocab_model::{Vehicle, WheelLaw};
use std::path::Path;

/// The simulated vehicle and what its estimators are told of it.
#[derive(clap::Args)]
pub struct SimulatedVehicle {
    /// Vehicle: a TOML file, or a shipped vehicle (cycab, car, tricycle). Default: cycab.
    #[arg(long, value_name = "FILE")]
    pub config: Option<String>,
    /// Simulator settings (TOML, see config/sim.toml). Default: the shipped ones.
    #[arg(long, value_name = "FILE")]
    pub sim_config: Option<String>,
    /// Wheel speed law: separate (the seed's) or uniform (every wheel at v_F).
    #[arg(long, default_value = "separate")]
    pub wheel_law: WheelLaw,
    /// What the estimators are told of the wheel radii: `drive` fits them first to five
    /// simulated straight50 runs whose ends are surveyed to 5 mm (seeds from 2^40, apart
    /// from the test runs'); `nominal` keeps the configured radii, as the seed did.
    #[arg(long, default_value = "drive")]
    pub calibration: CalibrationMethod,
}

/// How the estimators' calibration is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CalibrationMethod {
    /// The odometry calibration drive: straight runs between surveyed marks.
    Drive,
    /// The configured radii, uncalibrated (the seed's setting).
    Nominal,
}

impl SimulatedVehicle {
    /// The vehicle of `--config`.
    pub fn vehicle(&self) -> Result<Vehicle> {
        load_vehicle(self.config.as_deref())
    }

    /// The simulator's settings of `--sim-config`.
    pub fn settings(&self) -> Result<SimSettings> {
        let Some(path) = self.sim_config.as_deref() else {
            return Ok(SimSettings::default());
        };
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
        SimSettings::from_toml(&text).with_context(|| path.to_string())
    }

    /// The estimators' calibration and, for `drive`, its fit.
    pub fn calibrate(
        &self,
        drive: &CalibrationDrive,
        vehicle: &Vehicle,
        settings: &SimSettings,
    ) -> Result<(Calibration, Option<OdometryFit>)> {
        Ok(match self.calibration {
            CalibrationMethod::Nominal => (Calibration::nominal(vehicle), None),
            CalibrationMethod::Drive => {
                let (fit, calibration) = drive.calibrate(vehicle, settings, self.wheel_law)?;
                (calibration, Some(fit))
            }
        })
    }
}

/// The vehicle of `--config`: a TOML file, or the name of a shipped vehicle
/// (`cycab`, `car`, `tricycle`); the Cycab when absent.
pub fn load_vehicle(config: Option<&str>) -> Result<Vehicle> {
    let Some(config) = config else {
        return Ok(Vehicle::cycab());
    };
    let path = Path::new(config);
    if !path.exists() && !config.contains(['/', '.']) {
        return Ok(Vehicle::builtin(config)?);
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {config}"))?;
    Vehicle::from_toml(&text).with_context(|| config.to_string())
}
