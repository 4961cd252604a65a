//! The odometry's wheel radii from surveyed runs.
//!
//! Each wheel's effective rolling radius is taken as r_i = r0_i·(1 + s)·(1 + d·σ_i/2),
//! with r0_i the nominal radius, σ_i = +1 on the left, −1 on the right, 0 on the axis:
//! s is the common distance scale (tyres flattened under load, the ground's bumps), d the
//! left/right difference that bends the odometry's straight lines. Runs are replayed
//! through [`WheelDeadReckoning`] from their surveyed start; the residuals are the dead
//! reckoning's end position minus the surveyed end, along and across the run's start
//! heading. Gauss-Newton on p = (s, d) with central-difference Jacobians, weighted first
//! by the survey's σ, then by each group's own scatter (at least the survey's): the runs
//! wander across the track far more than along it (a per-run left/right tyre difference
//! bends a 50 m line by decimetres, the distance varies by millimetres), and one common
//! weight would let the lateral scatter inflate the scale's uncertainty. The covariance
//! is (JᵀWJ)⁻¹ with those weights, so it stays honest with few runs.
//!
//! A closed loop hides s (a scaled square still closes), so straight runs are what
//! determine it; a straight run determines d through its lateral drift, d·L²/(2·b)
//! for a track b.

use crate::error::{CalibError, Result};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use odocab_filter::{with_wheel_radii, Calibration, Estimator, WheelDeadReckoning};
use odocab_model::{DriveCommand, Pose2, SensorFrame, Vehicle};

/// How much the scale may drift between the calibration and a later run: 0.3 %, 0.6 mm
/// on the Cycab's 0.20 m rolling radius. A tyre's rolling radius moves by a few tenths
/// of a millimetre with 0.2 bar of pressure, 10 K of tyre temperature or a passenger's
/// load, and by more with wear; the mismatch grid's ±0.3 % cells are a 1σ drift.
pub const DEFAULT_SCALE_DRIFT: f64 = 3e-3;

/// One run recorded between surveyed marks.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyedRun {
    /// Every sensor frame of the run, in time order.
    pub frames: Vec<SensorFrame>,
    /// The surveyed start pose (the run's frame of reference).
    pub start: Pose2,
    /// The surveyed end position of R, m.
    pub end_m: [f64; 2],
}

/// The fitted radii and how well the runs determine them.
#[derive(Clone, Debug, PartialEq)]
pub struct OdometryFit {
    /// Common relative radius correction s.
    pub scale: f64,
    /// Left/right relative radius difference d.
    pub differential: f64,
    /// Covariance of (s, d).
    pub covariance: Matrix2<f64>,
    /// Number of runs fitted.
    pub runs: usize,
    /// Scatter of the runs' end positions along their start heading, m (the survey's σ
    /// at least): the weight of the along-track residuals in the final fit and its
    /// covariance.
    pub along_sigma_m: f64,
    /// The same across the start heading, m (the runs' heading drift shows here).
    pub cross_sigma_m: f64,
}

/// Gauss-Newton stops when a step changes no parameter by more than this.
const CONVERGED: f64 = 1e-10;
/// Fits with the survey's weights, then twice with the runs' own scatter.
const REWEIGHTINGS: usize = 3;
/// At most this many Gauss-Newton steps (the problem is almost linear: two suffice).
const MAX_ITERATIONS: usize = 8;
/// Central-difference step on s and d.
const STEP: f64 = 1e-4;
/// Below this reciprocal condition number JᵀJ does not determine (s, d).
const CONDITION_LIMIT: f64 = 1e-10;

/// Fits (s, d) to `runs` of `nominal`, whose end points were surveyed to `survey_sigma_m`
/// per axis.
pub fn fit_odometry(
    nominal: &Vehicle,
    runs: &[SurveyedRun],
    survey_sigma_m: f64,
) -> Result<OdometryFit> {
    check_inputs(runs, survey_sigma_m)?;
    let mut sigmas = [survey_sigma_m; 2];
    let mut p = Vector2::zeros();
    let mut normal = Matrix2::zeros();
    for pass in 0..REWEIGHTINGS {
        if pass > 0 {
            sigmas = scatter(&end_residuals(nominal, runs, p)?, survey_sigma_m);
        }
        (p, normal) = gauss_newton(nominal, runs, p, sigmas)?;
    }
    Ok(OdometryFit {
        scale: p[0],
        differential: p[1],
        covariance: normal,
        runs: runs.len(),
        along_sigma_m: sigmas[0],
        cross_sigma_m: sigmas[1],
    })
}

/// Gauss-Newton from `p` with the along- and cross-track residuals weighted by
/// `sigmas`: the solution and its (JᵀWJ)⁻¹.
fn gauss_newton(
    nominal: &Vehicle,
    runs: &[SurveyedRun],
    mut p: Vector2<f64>,
    sigmas: [f64; 2],
) -> Result<(Vector2<f64>, Matrix2<f64>)> {
    let weights = DVector::from_fn(2 * runs.len(), |i, _| 1.0 / sigmas[i % 2]);
    let residuals = |p: Vector2<f64>| -> Result<DVector<f64>> {
        Ok(end_residuals(nominal, runs, p)?.component_mul(&weights))
    };
    let mut jacobian = DMatrix::zeros(2 * runs.len(), 2);
    let mut normal = Matrix2::zeros();
    for _ in 0..MAX_ITERATIONS {
        let r = residuals(p)?;
        for k in 0..2 {
            let h = Vector2::ith(k, STEP);
            let column = (residuals(p + h)? - residuals(p - h)?) / (2.0 * STEP);
            jacobian.set_column(k, &column);
        }
        normal = normal_matrix(&jacobian)?;
        let gradient = jacobian.transpose() * &r;
        let step = -(normal * Vector2::new(gradient[0], gradient[1]));
        p += step;
        if step.amax() < CONVERGED {
            break;
        }
    }
    Ok((p, normal))
}

/// The runs' own scatter along and across the track, never below the survey's: the
/// root mean square of each group's residuals over its n − 1 degrees of freedom (one
/// parameter per group), or the survey's σ from a single run.
fn scatter(residuals: &DVector<f64>, survey_sigma_m: f64) -> [f64; 2] {
    let n = residuals.len() / 2;
    [0, 1].map(|axis| {
        if n < 2 {
            return survey_sigma_m;
        }
        let sum: f64 = residuals.iter().skip(axis).step_by(2).map(|r| r * r).sum();
        (sum / (n - 1) as f64).sqrt().max(survey_sigma_m)
    })
}

impl OdometryFit {
    /// Standard deviation of s.
    pub fn scale_sigma(&self) -> f64 {
        self.covariance[(0, 0)].sqrt()
    }

    /// Standard deviation of d.
    pub fn differential_sigma(&self) -> f64 {
        self.covariance[(1, 1)].sqrt()
    }

    /// `nominal` with the fitted radii.
    pub fn vehicle(&self, nominal: &Vehicle) -> Result<Vehicle> {
        calibrated_vehicle(nominal, Vector2::new(self.scale, self.differential))
    }

    /// An estimator's calibration for `nominal` with the fitted radii: the distance
    /// scale's prior is the fit's σ combined with `scale_drift` (what the radii may
    /// have changed since); the gyro's characteristic and the other priors are
    /// [`Calibration::nominal`]'s.
    pub fn calibration(&self, nominal: &Vehicle, scale_drift: f64) -> Result<Calibration> {
        if !(scale_drift.is_finite() && scale_drift >= 0.0) {
            return Err(CalibError::Invalid {
                what: "scale drift",
                expected: "finite and non-negative",
                value: scale_drift,
            });
        }
        Ok(Calibration {
            vehicle: self.vehicle(nominal)?,
            scale_sigma: self.scale_sigma().hypot(scale_drift),
            ..Calibration::nominal(nominal)
        })
    }
}

fn check_inputs(runs: &[SurveyedRun], survey_sigma_m: f64) -> Result<()> {
    if !(survey_sigma_m.is_finite() && survey_sigma_m > 0.0) {
        return Err(CalibError::Invalid {
            what: "survey sigma",
            expected: "finite and positive (m)",
            value: survey_sigma_m,
        });
    }
    if runs.is_empty() {
        return Err(CalibError::NotEnoughData("no surveyed runs to fit".into()));
    }
    for (i, run) in runs.iter().enumerate() {
        if run.frames.len() < 2 {
            return Err(CalibError::NotEnoughData(format!(
                "run {i} has {} frame(s), at least 2 are needed",
                run.frames.len()
            )));
        }
        let surveyed = [
            run.start.x,
            run.start.y,
            run.start.theta,
            run.end_m[0],
            run.end_m[1],
        ];
        if let Some(&value) = surveyed.iter().find(|v| !v.is_finite()) {
            return Err(CalibError::Invalid {
                what: "surveyed coordinate",
                expected: "finite",
                value,
            });
        }
    }
    Ok(())
}

/// (JᵀJ)⁻¹, or [`CalibError::Undetermined`] when the runs do not separate s and d.
fn normal_matrix(jacobian: &DMatrix<f64>) -> Result<Matrix2<f64>> {
    let jtj = jacobian.transpose() * jacobian;
    let m = Matrix2::new(jtj[(0, 0)], jtj[(0, 1)], jtj[(1, 0)], jtj[(1, 1)]);
    let eigen = m.symmetric_eigenvalues();
    let (low, high) = (eigen.min(), eigen.max());
    if !(low.is_finite() && high > 0.0 && low > CONDITION_LIMIT * high) {
        return Err(CalibError::Undetermined(
            "distance scale and left/right radius difference",
        ));
    }
    m.try_inverse().ok_or(CalibError::Undetermined(
        "distance scale and left/right radius difference",
    ))
}

fn calibrated_vehicle(nominal: &Vehicle, p: Vector2<f64>) -> Result<Vehicle> {
    let radii =
        nominal.per_wheel(|w| w.radius_m * (1.0 + p[0]) * (1.0 + p[1] * w.y_m.signum() * 0.5));
    Ok(with_wheel_radii(nominal, &radii)?)
}

/// Each run's end position error, m, along then across its start heading, run after run.
fn end_residuals(nominal: &Vehicle, runs: &[SurveyedRun], p: Vector2<f64>) -> Result<DVector<f64>> {
    let vehicle = calibrated_vehicle(nominal, p)?;
    let mut r = DVector::zeros(2 * runs.len());
    for (i, run) in runs.iter().enumerate() {
        let end = dead_reckoning_end(&vehicle, run, i)?;
        let (dx, dy) = (end.x - run.end_m[0], end.y - run.end_m[1]);
        let (sin, cos) = run.start.theta.sin_cos();
        r[2 * i] = dx * cos + dy * sin;
        r[2 * i + 1] = -dx * sin + dy * cos;
    }
    Ok(r)
}

fn dead_reckoning_end(vehicle: &Vehicle, run: &SurveyedRun, index: usize) -> Result<Pose2> {
    let mut odometry = WheelDeadReckoning::new(vehicle, run.start)?;
    let command = DriveCommand::default();
    for (k, frame) in run.frames.iter().enumerate() {
        odometry
            .update(frame, &command)
            .map_err(|source| CalibError::Frame {
                run: index,
                frame: k,
                source,
            })?;
    }
    Ok(odometry.estimate().pose)
}
