//! `odocab calibrate odometry`: a vehicle's odometry parameters from its recorded runs
//! (native CSV, or any CSV through a mapping) against their truth, with uncertainties,
//! refusals, hold-out runs, UMBmark squares and before/after pictures.

use crate::error::{bail, Context, Result};
use crate::files::read_run_beside;
use crate::files::{read_calibration, write_calibration};
use crate::progress::Progress;
use crate::report::Report;
use crate::vehicle::load_vehicle;
use odocab_calib::file::OdometrySection;
use odocab_calib::odometry_fit::{
    calibrate_odometry, EndError, HoldOut, OdometryCalibration, OdometryFitSettings, RobustLoss,
};
use odocab_calib::plot::{residuals_svg, trajectories_svg};
use odocab_calib::umbmark::{umbmark, Direction, Umbmark, UmbmarkReturn};
use odocab_filter::SteerCalibration;
use odocab_log::run_csv::Mapping;
use odocab_model::run::{RecordedRun, SteerSignal};
use odocab_model::Vehicle;
use serde::Serialize;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Arguments of `odocab calibrate odometry`.
#[derive(Clone, Debug)]
pub struct OdometrySettings {
    /// Recorded runs with their truth. A native run's truth is its own columns or the
    /// file beside it named NAME.truth.csv (as `bench-data run` writes it); a mapped
    /// run's is what its mapping says.
    pub files: Vec<PathBuf>,
    /// A TOML mapping that reads foreign files (docs/formats.md), for every file given.
    pub mapping: Option<PathBuf>,
    /// The vehicle's nominal parameters: a TOML file, or a shipped vehicle (cycab, car,
    /// tricycle). Default: cycab.
    pub config: Option<String>,
    /// Runs kept out of the fit and evaluated with its result (ATE before and after).
    pub hold_out: Vec<PathBuf>,
    /// Squares driven clockwise for UMBmark (their truth must give the heading).
    pub umbmark_cw: Vec<PathBuf>,
    /// Squares driven counter-clockwise for UMBmark.
    pub umbmark_ccw: Vec<PathBuf>,
    /// Side of the UMBmark squares, m.
    pub umbmark_side: f64,
    /// The tracked point's nominal position on the vehicle, body frame from R, m
    /// (the mapping's `truth.point_m` when it gives one; else 0,0).
    pub tracker: Option<[f64; 2]>,
    /// A steering encoder's nominal gain, rad per count, when the runs record steering
    /// counts (the fit refines it). Default: the readings' spread taken to reach the
    /// vehicle's steering limit (the fit searches 0.15 to 6.7 times that).
    pub steer_rad_per_count: Option<f64>,
    /// Fit a clock offset between each run's truth and its log even when they share a
    /// clock (a native truth file, or a mapping without `clock = "own"`): by default
    /// only a truth on its own clock gets one.
    pub fit_time_offset: bool,
    /// The shortest of the windows whose relative motions are compared, m (the others
    /// double it up to whole runs). Default: 3 m when the truth gives the heading, 10 m
    /// for positions only.
    pub window: Option<f64>,
    /// Robust loss: huber, cauchy or none (plain least squares).
    pub loss: RobustLoss,
    /// Draw the first run's trajectories before and after against the truth as SVG into
    /// this file, and its residuals over time beside it (NAME.residuals.svg).
    pub plot: Option<PathBuf>,
    /// Write the result into the `[odometry]` section of this calibration file, keeping
    /// its other sections (created if absent).
    pub write_calibration: Option<PathBuf>,
}

/// `--loss`: huber (the fit's default), cauchy or none.
pub fn parse_loss(text: &str) -> Result<RobustLoss, String> {
    let default = OdometryFitSettings::default().loss;
    match text {
        "huber" => Ok(default),
        "cauchy" => Ok(RobustLoss::Cauchy { c: 2.385 }),
        "none" => Ok(RobustLoss::None),
        _ => Err(format!("{text:?}: expected huber, cauchy or none")),
    }
}

/// A steering encoder's start when no gain is given: the readings' median taken as
/// straight ahead and their 98th percentile of |reading − median| as the vehicle's
/// steering limit. The fit's global stage searches 0.15 to 6.7 times the gain, both signs.
fn steer_from_spread(runs: &[RecordedRun], max_steer_rad: f64) -> Result<SteerCalibration> {
    let mut readings: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.samples.iter().map(|s| s.steer))
        .filter(|x| x.is_finite())
        .collect();
    readings.sort_by(f64::total_cmp);
    let Some(&median) = readings.get(readings.len() / 2) else {
        bail!("the runs record steering counts but no reading: give their nominal gain with --steer-rad-per-count");
    };
    let mut spread: Vec<f64> = readings.iter().map(|x| (x - median).abs()).collect();
    spread.sort_by(f64::total_cmp);
    let wide = spread[(spread.len() * 98 / 100).min(spread.len() - 1)];
    if wide <= 0.0 {
        bail!(
            "the steering counts never change: give their nominal gain with --steer-rad-per-count"
        );
    }
    let gain = max_steer_rad / wide;
    Ok(SteerCalibration {
        gain,
        offset_rad: -gain * median,
    })
}

/// UMBmark's result, and what its own correction and the fitted vehicle leave of it.
#[derive(Serialize)]
struct UmbmarkDoc {
    #[serde(flatten)]
    result: Umbmark,
    /// E_max,syst of the squares replayed with UMBmark's correction (E_d, E_b), m.
    e_max_syst_corrected_m: f64,
    /// E_max,syst of the squares replayed with the fitted vehicle, m.
    e_max_syst_fitted_m: f64,
}

/// The report of `odocab calibrate odometry`.
#[derive(Serialize)]
struct OdometryReport {
    vehicle: String,
    files: Vec<String>,
    /// The runs' end errors with the nominal parameters: signed medians over the runs
    /// per component (each run's own under `runs`).
    end_error_before: EndError,
    /// The same with the fitted parameters.
    end_error_after: EndError,
    #[serde(flatten)]
    fit: OdometryCalibration,
    #[serde(skip_serializing_if = "Option::is_none")]
    hold_out: Option<HoldOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    umbmark: Option<UmbmarkDoc>,
}

impl Report for OdometryReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        let f = &self.fit;
        writeln!(
            out,
            "odometry calibration of {} from {} run(s), {} windows, {} LM iterations, variance factor {:.2}",
            self.vehicle,
            self.files.len(),
            f.windows,
            f.iterations,
            f.variance_factor
        )?;
        writeln!(out)?;
        writeln!(
            out,
            "{:<22} {:>14} {:>12} {:>14}",
            "parameter", "value", "σ", "nominal"
        )?;
        for (name, p) in &f.parameters {
            writeln!(
                out,
                "{name:<22} {:>14.6} {:>12.6} {:>14.6}",
                p.value, p.sigma, p.nominal
            )?;
        }
        for r in &f.refused {
            writeln!(out, "{:<22} {:>14} ({})", r.name, "refused", r.reason)?;
        }
        writeln!(out)?;
        writeln!(
            out,
            "{:<28} {:>8} {:>8}   {:>26}   {:>26}",
            "run", "ATE m", "after", "end error before x y θ°", "after x y θ°"
        )?;
        let deg = |d: Option<f64>| d.map_or("-".to_string(), |d| format!("{d:.2}"));
        for r in &f.runs {
            let (b, a) = (&r.end_error_before, &r.end_error_after);
            writeln!(
                out,
                "{:<28} {:>8.3} {:>8.3}   {:>8.3} {:>8.3} {:>8}   {:>8.3} {:>8.3} {:>8}",
                short(&r.source),
                r.ate_before_m,
                r.ate_after_m,
                b.x_m,
                b.y_m,
                deg(b.theta_deg),
                a.x_m,
                a.y_m,
                deg(a.theta_deg)
            )?;
        }
        writeln!(
            out,
            "{:<28} {:>8.3} {:>8.3}",
            "all", f.ate_before_m, f.ate_after_m
        )?;
        if let Some(h) = &self.hold_out {
            writeln!(
                out,
                "{:<28} {:>8.3} {:>8.3}",
                "hold-out", h.ate_before_m, h.ate_after_m
            )?;
        }
        if let Some(n) = &f.noise {
            writeln!(
                out,
                "\nnoise constants: k_ss {:.3e} m²/m, k_θs {:.3e} rad²/m, k_θθ {:.3e} rad²/rad",
                n.k_ss, n.k_theta_s, n.k_theta_theta
            )?;
        }
        if let Some(u) = &self.umbmark {
            writeln!(
                out,
                "UMBmark ({} m squares): E_max,syst {:.3} m, E_d {:.5}, E_b {:.5}; corrected {:.3} m; with the fitted vehicle {:.3} m",
                u.result.side_m,
                u.result.e_max_syst_m,
                u.result.e_d,
                u.result.e_b,
                u.e_max_syst_corrected_m,
                u.e_max_syst_fitted_m
            )?;
        }
        Ok(())
    }
}

/// The signed median of each component over the runs (θ only when every run has one).
fn median_end_error(errors: impl Iterator<Item = EndError> + Clone) -> EndError {
    fn median(mut v: Vec<f64>) -> f64 {
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => v[n / 2],
            n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }
    let theta: Option<Vec<f64>> = errors.clone().map(|e| e.theta_deg).collect();
    EndError {
        x_m: median(errors.clone().map(|e| e.x_m).collect()),
        y_m: median(errors.map(|e| e.y_m).collect()),
        theta_deg: theta.map(median),
    }
}

/// A file's name without its folders, for the table.
fn short(source: &str) -> String {
    Path::new(source)
        .file_name()
        .map_or(source.to_string(), |n| n.to_string_lossy().into_owned())
}

/// Runs the command.
pub fn run(args: &OdometrySettings, progress: &dyn Progress) -> Result<impl Report> {
    let vehicle = load_vehicle(args.config.as_deref())?;
    let mapping = args
        .mapping
        .as_deref()
        .map(Mapping::from_file)
        .transpose()?;
    let read_all = |paths: &[PathBuf]| -> Result<Vec<RecordedRun>> {
        paths
            .iter()
            .map(|p| read_run_beside(p, mapping.as_ref(), &vehicle))
            .collect()
    };
    progress.spin("reading the runs");
    let runs = read_all(&args.files)?;
    progress.label("fitting".into());
    let defaults = OdometryFitSettings::default();
    let mut settings = OdometryFitSettings {
        window_m: args.window.unwrap_or(defaults.window_m),
        window_positions_m: args.window.unwrap_or(defaults.window_positions_m),
        loss: args.loss,
        tracker_m: args
            .tracker
            .or_else(|| mapping.as_ref().and_then(Mapping::truth_point_m))
            .unwrap_or([0.0, 0.0]),
        fit_time_offset: args.fit_time_offset
            || mapping.as_ref().is_some_and(|m| !m.truth_on_log_clock()),
        ..defaults
    };
    if runs
        .iter()
        .any(|r| r.signals.steer == Some(SteerSignal::Counts))
    {
        settings.steer = match args.steer_rad_per_count {
            Some(gain) => SteerCalibration {
                gain,
                offset_rad: 0.0,
            },
            None => steer_from_spread(&runs, vehicle.max_steer_rad())?,
        };
    }
    let names = args
        .files
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>();
    let fit = calibrate_odometry(&vehicle, &runs, &settings).with_context(|| names.join(", "))?;
    let hold_out = if args.hold_out.is_empty() {
        None
    } else {
        Some(fit.hold_out(&read_all(&args.hold_out)?)?)
    };
    let mut section = fit.to_section();
    let umbmark = umbmark_of(
        args,
        &vehicle,
        &section,
        &read_all(&args.umbmark_cw)?,
        &read_all(&args.umbmark_ccw)?,
    )?;
    progress.done();
    if let Some(path) = &args.plot {
        write_plots(path, &fit)?;
    }
    if let Some(path) = &args.write_calibration {
        let mut file = read_calibration(path)?;
        section.umbmark = umbmark
            .as_ref()
            .map(|u| u.result.to_section(Some(u.e_max_syst_corrected_m)));
        section.source = Some(format!("odocab calibrate odometry {}", names.join(" ")));
        file.odometry = Some(section);
        write_calibration(path, &file)?;
    }
    let report = OdometryReport {
        vehicle: vehicle.name().to_string(),
        files: names,
        end_error_before: median_end_error(fit.runs.iter().map(|r| r.end_error_before)),
        end_error_after: median_end_error(fit.runs.iter().map(|r| r.end_error_after)),
        fit,
        hold_out,
        umbmark,
    };
    Ok(report)
}

/// UMBmark on the squares given: before with the nominal vehicle, after with the
/// fitted one.
fn umbmark_of(
    args: &OdometrySettings,
    nominal: &Vehicle,
    section: &OdometrySection,
    cw: &[RecordedRun],
    ccw: &[RecordedRun],
) -> Result<Option<UmbmarkDoc>> {
    if cw.is_empty() && ccw.is_empty() {
        return Ok(None);
    }
    if cw.is_empty() || ccw.is_empty() {
        bail!("UMBmark needs squares both ways: --umbmark-cw FILE and --umbmark-ccw FILE");
    }
    let fitted = odocab_calib::file::CalibrationFile {
        odometry: Some(section.clone()),
        gyro: None,
        start: None,
        fix: None,
    }
    .apply(&odocab_filter::Calibration::nominal(nominal))?;
    let returns = |vehicle: &Vehicle, steer: SteerCalibration| -> Result<Vec<UmbmarkReturn>> {
        let mut all = Vec::new();
        for (runs, direction) in [(cw, Direction::Cw), (ccw, Direction::Ccw)] {
            for r in runs {
                all.push(
                    UmbmarkReturn::of_run(vehicle, steer, direction, r)
                        .with_context(|| r.source.clone())?,
                );
            }
        }
        Ok(all)
    };
    let track = nominal.rear_track_m();
    let before = umbmark(
        args.umbmark_side,
        track,
        &returns(nominal, SteerCalibration::IDENTITY)?,
    )?;
    let corrected = umbmark(
        args.umbmark_side,
        track,
        &returns(&before.corrected(nominal)?, SteerCalibration::IDENTITY)?,
    )?;
    let with_fit = umbmark(
        args.umbmark_side,
        track,
        &returns(&fitted.vehicle, fitted.steer)?,
    )?;
    Ok(Some(UmbmarkDoc {
        result: before,
        e_max_syst_corrected_m: corrected.e_max_syst_m,
        e_max_syst_fitted_m: with_fit.e_max_syst_m,
    }))
}

/// The first run's trajectories into `path`, its residuals beside it.
fn write_plots(path: &Path, fit: &OdometryCalibration) -> Result<()> {
    let Some(track) = fit.tracks.first() else {
        return Ok(());
    };
    let svg = trajectories_svg(track)?;
    std::fs::write(path, svg).with_context(|| path.display().to_string())?;
    let stem = path
        .file_stem()
        .map_or("plot".into(), |s| s.to_string_lossy().into_owned());
    let residuals = path.with_file_name(format!("{stem}.residuals.svg"));
    std::fs::write(&residuals, residuals_svg(&fit.residuals, 0)?)
        .with_context(|| residuals.display().to_string())?;
    Ok(())
}
