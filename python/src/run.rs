//! Runs: simulated, read from a CSV run or an MCAP recording, all held as the
//! recording `odocab replay` reads; their frames and truth as dicts of arrays; and one
//! estimator's estimate of every frame.

use crate::arrays::{column, mats3, rows3, table};
use crate::py_error;
use odocab_jobs::bench_data::run::RunSettings;
use odocab_jobs::replay::{csv, estimates::estimates, setups};
use odocab_log::recording::{read_recording as read_mcap, ReadMode, Recording};
use odocab_log::run_csv::Mapping;
use odocab_model::run::{RecordedRun, RUN_WHEELS};
use odocab_model::WheelLaw;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A run: its frames (`frames`), its truth (`truth`), the vehicle; what `estimate`,
/// `Run.write_csv` and the metrics take.
#[pyclass(frozen, module = "odocab")]
pub struct Run {
    recording: Recording,
    /// The run as a CSV run holds it (not for an MCAP recording).
    recorded: Option<RecordedRun>,
}

const WHEEL_COLUMNS: [&str; 5] = [
    "encoder_fl",
    "encoder_fr",
    "encoder_f",
    "encoder_rl",
    "encoder_rr",
];

#[pymethods]
impl Run {
    /// Where the run came from: a file, or a scenario and seed.
    #[getter]
    fn source(&self) -> String {
        self.recording.header.source.clone()
    }

    /// The vehicle's name.
    #[getter]
    fn vehicle(&self) -> String {
        self.recording.header.vehicle.name().to_string()
    }

    fn __len__(&self) -> usize {
        self.recording.frames.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Run({:?}, {} frames, {} truth samples)",
            self.recording.header.source,
            self.recording.frames.len(),
            self.recording.truth.len()
        )
    }

    /// The sensor frames, one array per column: `time_s`, `encoder_WHEEL` (raw wrapping
    /// counts; NaN without an encoder or a reading), `steer_rad`, `gyro_v`, `compass_rad`,
    /// `battery_v`, `fix_x_m`, `fix_y_m` (NaN between samples).
    #[getter]
    fn frames<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = &self.recording.frames;
        let col = |g: &dyn Fn(&odocab_model::SensorFrame) -> f64| -> Vec<f64> {
            f.iter().map(g).collect()
        };
        let mut columns: Vec<(&str, Vec<f64>)> = vec![("time_s", col(&|x| x.time.as_secs_f64()))];
        for (name, id) in WHEEL_COLUMNS.iter().zip(RUN_WHEELS) {
            if f.iter().any(|x| x.encoders.get(id).flatten().is_some()) {
                let counts = col(&|x| x.encoders.get(id).flatten().map_or(f64::NAN, |c| c as f64));
                columns.push((*name, counts));
            }
        }
        columns.extend([
            ("steer_rad", col(&|x| x.steer_rad)),
            ("gyro_v", col(&|x| x.gyro_v)),
            ("compass_rad", col(&|x| x.compass_rad.unwrap_or(f64::NAN))),
            ("battery_v", col(&|x| x.battery_v)),
            ("fix_x_m", col(&|x| x.fix.map_or(f64::NAN, |p| p.x_m))),
            ("fix_y_m", col(&|x| x.fix.map_or(f64::NAN, |p| p.y_m))),
        ]);
        table(py, columns)
    }

    /// The truth of R, one array per column: `time_s` (the frame it is paired with),
    /// `x_m`, `y_m`, `theta_rad` (NaN for a truth of positions only), `path_length_m`;
    /// empty without a truth.
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.recording.truth;
        let col = |g: &dyn Fn(&odocab_log::recording::TruthEntry) -> f64| -> Vec<f64> {
            t.iter().map(g).collect()
        };
        table(
            py,
            vec![
                ("time_s", col(&|x| x.time.as_secs_f64())),
                ("x_m", col(&|x| x.pose.x)),
                ("y_m", col(&|x| x.pose.y)),
                ("theta_rad", col(&|x| x.pose.theta)),
                ("path_length_m", col(&|x| x.path_length_m)),
            ],
        )
    }

    /// Writes the run as a native CSV run (docs/formats.md) at `path`, its truth beside
    /// it (`NAME.truth.csv`) as `odocab bench-data run` does: the files `read_run` and
    /// `calibrate_odometry` read.
    fn write_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let Some(run) = &self.recorded else {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "an MCAP recording is not written as a CSV run here (odocab replay reads it as it is)",
            ));
        };
        py.detach(|| {
            let truth = odocab_jobs::files::truth_beside(&path);
            odocab_log::run_csv::write_run(&path, Some(&truth), run).map_err(anyhow::Error::from)
        })
        .map_err(py_error)
    }
}

/// Simulates `scenario` as `odocab bench-data run` does; the truth is of R with its
/// heading, exact and at every frame unless the tracker's settings say otherwise.
#[pyfunction]
#[pyo3(signature = (scenario, seed=0, config=None, sim_config=None, wheel_law="separate",
    tracker_offset=(0.0, 0.0), tracker_hz=None, tracker_sigma=0.0, truth_heading=true))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    scenario: String,
    seed: u64,
    config: Option<String>,
    sim_config: Option<String>,
    wheel_law: &str,
    tracker_offset: (f64, f64),
    tracker_hz: Option<f64>,
    tracker_sigma: f64,
    truth_heading: bool,
) -> PyResult<Run> {
    let wheel_law: WheelLaw = wheel_law
        .parse()
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("wheel_law: {e}")))?;
    let settings = RunSettings {
        scenario,
        config,
        sim_config,
        wheel_law,
        seed,
        // Not written: the run stays in memory (Run.write_csv writes it).
        out: PathBuf::new(),
        truth: None,
        tracker_offset: [tracker_offset.0, tracker_offset.1],
        // Faster than the frames: one truth sample per frame.
        tracker_hz: tracker_hz.unwrap_or(1e9),
        tracker_sigma,
        truth_heading,
        format: odocab_jobs::bench_data::run::RunFormat::Csv,
    };
    py.detach(|| {
        let run = odocab_jobs::bench_data::run::simulate(&settings)?;
        let vehicle = odocab_jobs::vehicle::load_vehicle(settings.config.as_deref())?;
        let tracker = Some(settings.tracker_offset);
        let recording = csv::from_run(&run, &vehicle, None, tracker, None, &run.source)?;
        Ok::<_, anyhow::Error>(Run {
            recording,
            recorded: Some(run),
        })
    })
    .map_err(py_error)
}

/// Reads a CSV run (native columns, its truth beside it; or a foreign file through a
/// TOML `mapping`) for the vehicle `config`, as `odocab replay` reads it.
#[pyfunction]
#[pyo3(signature = (path, mapping=None, config=None, tracker=None))]
pub fn read_run(
    py: Python<'_>,
    path: PathBuf,
    mapping: Option<PathBuf>,
    config: Option<String>,
    tracker: Option<(f64, f64)>,
) -> PyResult<Run> {
    py.detach(|| {
        let vehicle = odocab_jobs::vehicle::load_vehicle(config.as_deref())?;
        let mapping = mapping.as_deref().map(Mapping::from_file).transpose()?;
        let run = odocab_jobs::files::read_run_beside(&path, mapping.as_ref(), &vehicle)?;
        let tracker = tracker.map(|(x, y)| [x, y]);
        let source = path.display().to_string();
        let recording = csv::from_run(&run, &vehicle, mapping.as_ref(), tracker, None, &source)?;
        Ok::<_, anyhow::Error>(Run {
            recording,
            recorded: Some(run),
        })
    })
    .map_err(py_error)
}

/// Reads an MCAP recording (`odocab sim --record`); `salvage` keeps what comes before
/// a damage.
#[pyfunction]
#[pyo3(signature = (path, salvage=false))]
pub fn read_recording(py: Python<'_>, path: PathBuf, salvage: bool) -> PyResult<Run> {
    let mode = if salvage {
        ReadMode::Salvage
    } else {
        ReadMode::Strict
    };
    py.detach(|| read_mcap(&path, mode).map_err(anyhow::Error::from))
        .map(|recording| Run {
            recording,
            recorded: None,
        })
        .map_err(py_error)
}

/// `estimator`'s estimate of every frame of `run`, as `odocab replay` runs it (the
/// recording's setup, or the calibration file `calibration`): a dict of `time_s` (n,),
/// `pose` (n, 3: x, y, θ) and `covariance` (n, 3, 3; None for `odometry`).
#[pyfunction]
#[pyo3(signature = (run, estimator="ekf", calibration=None))]
pub fn estimate<'py>(
    py: Python<'py>,
    run: &Bound<'py, Run>,
    estimator: &str,
    calibration: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let recording = &run.get().recording;
    let (all, _) = py
        .detach(|| {
            let setup = setups(&[estimator.to_string()], calibration.as_deref(), recording)?;
            estimates(&setup[0], &recording.frames, &recording.commands)
        })
        .map_err(py_error)?;
    let time: Vec<f64> = all.iter().map(|e| e.time.as_secs_f64()).collect();
    let pose: Vec<[f64; 3]> = all
        .iter()
        .map(|e| [e.pose.x, e.pose.y, e.pose.theta])
        .collect();
    let covariance: Option<Vec<[f64; 9]>> = all
        .iter()
        .map(|e| {
            e.covariance.map(|p| {
                // Row-major, as numpy lays out (n, 3, 3).
                let mut m = [0.0; 9];
                for r in 0..3 {
                    for c in 0..3 {
                        m[3 * r + c] = p[(r, c)];
                    }
                }
                m
            })
        })
        .collect();
    let d = PyDict::new(py);
    d.set_item("time_s", column(py, time))?;
    d.set_item("pose", rows3(py, pose)?)?;
    match covariance {
        Some(c) if !all.is_empty() => d.set_item("covariance", mats3(py, c)?)?,
        _ => d.set_item("covariance", py.None())?,
    }
    Ok(d)
}

/// What `ekf`'s front end hands its filter for every frame of `run`, and every constant
/// of the filter, with the setup `estimate(run, "ekf", calibration)` uses: the input of
/// a reimplementation of its filter model (FilterPy's, `tests/test_filterpy.py`).
/// A dict of per-frame arrays (`time_s`, `dt_s`, `has_odometry`, `ds_m`, `dtheta_rad`,
/// `yaw_from_wheels`, `beta_rad`, `curvature_per_m`, `rate_rad_s`, `compass_rad`,
/// `quiet_frames`, `quantum_counts`, `has_fix`; `trig` (n, wheels, 2): each wheel's
/// (sin δ, cos δ)) and `constants`, a dict of floats.
#[pyfunction]
#[pyo3(signature = (run, calibration=None))]
pub fn ekf_inputs<'py>(
    py: Python<'py>,
    run: &Bound<'py, Run>,
    calibration: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let recording = &run.get().recording;
    let wheels = recording.header.vehicle.wheels().len();
    let (constants, frames) = py
        .detach(|| {
            let setup = setups(&["ekf".to_string()], calibration.as_deref(), recording)?;
            let ekf = odocab_filter::Ekf::new(&setup[0].calibration, setup[0].start)?;
            let frames = ekf.model_input(&recording.frames)?;
            Ok::<_, anyhow::Error>((ekf.model_constants(), frames))
        })
        .map_err(py_error)?;
    let col = |g: &dyn Fn(&odocab_filter::ekf::model_input::ModelFrame) -> f64| -> Vec<f64> {
        frames.iter().map(g).collect()
    };
    let flag = |g: &dyn Fn(&odocab_filter::ekf::model_input::ModelFrame) -> bool| -> Vec<bool> {
        frames.iter().map(g).collect()
    };
    let d = table(
        py,
        vec![
            ("time_s", col(&|f| f.time_s)),
            ("dt_s", col(&|f| f.dt_s)),
            ("ds_m", col(&|f| f.odometry.map_or(0.0, |w| w.increment.ds))),
            (
                "dtheta_rad",
                col(&|f| f.odometry.map_or(0.0, |w| w.increment.dtheta)),
            ),
            ("beta_rad", col(&|f| f.geometry.beta)),
            ("curvature_per_m", col(&|f| f.curvature_per_m)),
            ("rate_rad_s", col(&|f| f.rate_rad_s.unwrap_or(f64::NAN))),
            ("compass_rad", col(&|f| f.compass_rad.unwrap_or(f64::NAN))),
            ("quiet_frames", col(&|f| f64::from(f.quiet_frames))),
            ("quantum_counts", col(&|f| f.quantum_counts)),
        ],
    )?;
    for (name, values) in [
        ("has_odometry", flag(&|f| f.odometry.is_some())),
        (
            "yaw_from_wheels",
            flag(&|f| f.odometry.is_some_and(|w| w.yaw_from_wheels)),
        ),
        ("has_fix", flag(&|f| f.has_fix)),
    ] {
        d.set_item(name, numpy::PyArray1::from_vec(py, values))?;
    }
    let trig: Vec<f64> = frames
        .iter()
        .flat_map(|f| f.geometry.trig[..wheels].iter().flat_map(|&(s, c)| [s, c]))
        .collect();
    let trig = numpy::ndarray::Array3::from_shape_vec((frames.len(), wheels, 2), trig)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    d.set_item("trig", numpy::IntoPyArray::into_pyarray(trig, py))?;
    let c = PyDict::new(py);
    for (k, v) in constants {
        c.set_item(k, v)?;
    }
    d.set_item("constants", c)?;
    Ok(d)
}
