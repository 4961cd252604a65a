//! A vehicle (a TOML file or a shipped vehicle's name), the simulator's settings and a
//! calibration file read and checked, and the simulated vehicle that `scenario` and `sim`
//! share.

use crate::error::{Context, Result};
use odocab_calib::CalibrationFile;
use odocab_eval::calibration_drive::CalibrationDrive;
use odocab_eval::calibration_drive::LabCalibration;
use odocab_filter::Calibration;
use odocab_model::{Vehicle, WheelLaw};
use odocab_sim::SimSettings;
use std::path::Path;

/// The simulated vehicle and what its estimators are told of it (`--config`,
/// `--sim-config`, `--wheel-law`, `--calibration`, `--surveyed-start`).
#[derive(Clone, Debug)]
pub struct SimulatedVehicle {
    /// A vehicle's TOML file or a shipped vehicle's name; the Cycab when absent.
    pub config: Option<String>,
    /// The simulator's settings file; the shipped ones when absent.
    pub sim_config: Option<String>,
    /// The wheel speed law.
    pub wheel_law: WheelLaw,
    /// What the estimators are told of the vehicle.
    pub calibration: CalibrationMethod,
    /// The vehicle exactly at the nominal start, and the estimators told so.
    pub surveyed_start: bool,
}

/// How the estimators' calibration is obtained.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CalibrationMethod {
    /// The odometry calibration drive: straight runs between surveyed marks.
    Drive,
    /// The configured radii, uncalibrated (the seed's setting).
    Nominal,
    /// A calibration file.
    File(String),
}

/// Reads a calibration file and applies it to `vehicle`'s nominal calibration.
pub fn load_calibration(path: &str, vehicle: &Vehicle) -> Result<Calibration> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
    let file = CalibrationFile::from_toml(&text).with_context(|| path.to_string())?;
    file.apply(&Calibration::nominal(vehicle))
        .with_context(|| path.to_string())
}

/// The tracked pose (point from R, m; yaw, rad) a calibration file's `[odometry]`
/// gives, if it gives one.
pub fn load_tracked_pose(path: &str) -> Result<Option<([f64; 2], f64)>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
    let file = CalibrationFile::from_toml(&text).with_context(|| path.to_string())?;
    Ok(file.tracked_pose())
}

impl SimulatedVehicle {
    /// The vehicle of `--config`.
    pub fn vehicle(&self) -> Result<Vehicle> {
        load_vehicle(self.config.as_deref())
    }

    /// The simulator's settings of `--sim-config`.
    pub fn settings(&self) -> Result<SimSettings> {
        let settings = load_sim_settings(self.sim_config.as_deref())?;
        Ok(if self.surveyed_start {
            settings.with_surveyed_start()
        } else {
            settings
        })
    }

    /// The estimators' calibration and, for `drive`, the lab's fits.
    pub fn calibrate(
        &self,
        drive: &CalibrationDrive,
        vehicle: &Vehicle,
        settings: &SimSettings,
    ) -> Result<(Calibration, Option<LabCalibration>)> {
        let (mut calibration, lab) = match &self.calibration {
            CalibrationMethod::Nominal => (Calibration::nominal(vehicle), None),
            CalibrationMethod::File(path) => (load_calibration(path, vehicle)?, None),
            CalibrationMethod::Drive => {
                let lab = drive.lab(vehicle, settings, self.wheel_law)?;
                (lab.calibration.clone(), Some(lab))
            }
        };
        if self.surveyed_start {
            calibration.start = odocab_filter::StartPrior::SURVEYED;
        }
        Ok((calibration, lab))
    }
}

/// What a recording keeps of these flags: the vehicle, the simulator's settings and the
/// calibration, each as given (a file's text), the wheel law and a surveyed start.
pub fn describe(
    v: &SimulatedVehicle,
    config: &mut std::collections::BTreeMap<String, String>,
) -> Result<()> {
    let text =
        |path: &str| std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"));
    let vehicle = match v.config.as_deref() {
        Some(c) if Path::new(c).exists() => text(c)?,
        Some(name) => name.to_string(),
        None => "cycab".to_string(),
    };
    config.insert("vehicle".into(), vehicle);
    let sim = match v.sim_config.as_deref() {
        Some(path) => text(path)?,
        None => "shipped".to_string(),
    };
    config.insert("sim_config".into(), sim);
    config.insert(
        "wheel_law".into(),
        format!("{:?}", v.wheel_law).to_lowercase(),
    );
    let calibration = match &v.calibration {
        CalibrationMethod::Drive => "drive".to_string(),
        CalibrationMethod::Nominal => "nominal".to_string(),
        CalibrationMethod::File(path) => text(path)?,
    };
    config.insert("calibration".into(), calibration);
    if v.surveyed_start {
        config.insert("start".into(), "surveyed".into());
    }
    Ok(())
}

/// The simulator's settings of `--sim-config FILE`; the shipped ones when absent.
pub fn load_sim_settings(path: Option<&str>) -> Result<SimSettings> {
    let Some(path) = path else {
        return Ok(SimSettings::default());
    };
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
    SimSettings::from_toml(&text).with_context(|| path.to_string())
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
