//! A vehicle: a shipped one by name or a TOML file, and its kinematics.

use crate::{py_error, to_dict};
use odocab_jobs::kinematics;
use odocab_model::WheelLaw;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A vehicle's geometry, read as `--config` reads it.
#[pyclass(frozen, module = "odocab")]
pub struct Vehicle {
    /// What it was loaded from (a shipped name or a path), passed on to the jobs.
    config: String,
    vehicle: odocab_model::Vehicle,
}

#[pymethods]
impl Vehicle {
    /// `cycab`, `car`, `tricycle`, or a vehicle's TOML file.
    #[staticmethod]
    fn load(config: String) -> PyResult<Vehicle> {
        let vehicle = odocab_jobs::vehicle::load_vehicle(Some(&config)).map_err(py_error)?;
        Ok(Vehicle { config, vehicle })
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.vehicle.name().to_string()
    }

    /// The wheelbase, m.
    #[getter]
    fn wheelbase_m(&self) -> f64 {
        self.vehicle.wheelbase_m()
    }

    /// The largest virtual front steering angle, rad.
    #[getter]
    fn max_steer_rad(&self) -> f64 {
        self.vehicle.max_steer_rad()
    }

    /// `odocab kinematics`: the model's answer for driving F at `speed` m/s with the
    /// virtual front angle `steer` rad: each wheel's angle and speed, the yaw rate; a dict.
    #[pyo3(signature = (speed, steer, wheel_law="separate"))]
    fn kinematics<'py>(
        &self,
        py: Python<'py>,
        speed: f64,
        steer: f64,
        wheel_law: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let wheel_law: WheelLaw = wheel_law
            .parse()
            .map_err(|e| PyValueError::new_err(format!("wheel_law: {e}")))?;
        let settings = kinematics::Settings {
            config: Some(self.config.clone()),
            speed,
            steer,
            wheel_law,
        };
        let json = kinematics::run(&settings)
            .and_then(|r| Ok::<_, odocab_jobs::error::JobsError>(serde_json::to_string(&r)?))
            .map_err(py_error)?;
        to_dict(py, &json)
    }

    fn __repr__(&self) -> String {
        format!("Vehicle({:?})", self.vehicle.name())
    }
}
