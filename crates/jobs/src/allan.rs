//! `odocab allan`: the overlapping Allan deviation of a static gyro recording and the
//! noise figures read from it (angle random walk, bias instability, rate random walk).

use crate::error::{bail, Context, Result};
use crate::files::{read_calibration, write_calibration};
use crate::report::Report;
use odocab_calib::allan::{analyze, AllanResult, MIN_SAMPLES};
use odocab_calib::file::GyroSection;
use odocab_calib::gyro::plot;
use odocab_log::bench_csv::{StaticQuantity, StaticReader};
use odocab_log::LogError;
use odocab_model::GyroCalibration;
use serde::Serialize;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Arguments of `odocab allan`.
#[derive(Clone, Debug)]
pub struct Settings {
    /// A static recording: CSV time_s,voltage_v (converted with the scale below) or
    /// time_s,rate_dps, evenly spaced.
    pub file: PathBuf,
    /// Draw the Allan curve with its fitted slopes as SVG into this file.
    pub plot: Option<PathBuf>,
    /// Write the figures into `[gyro.noise]` of this calibration file, keeping the rest
    /// (created if absent).
    pub write_calibration: Option<PathBuf>,
    /// Convert volts with this calibration file's `[gyro]` scale (default: the
    /// datasheet's, -22.4 mV/(°/s)).
    pub calibration: Option<PathBuf>,
    /// Convert volts with this scale, V per °/s.
    pub scale_v_per_dps: Option<f64>,
}

/// The rates of a recording and its sample period.
struct Recording {
    rate_dps: Vec<f64>,
    period_s: f64,
    quantity: StaticQuantity,
}

/// A sample interval outside [½, 1½] of the first one is a gap or a clock fault.
const SPACING_TOLERANCE: f64 = 0.5;

fn read(path: &Path, zero_v: f64, scale: f64) -> Result<Recording> {
    let mut reader = StaticReader::open(path)?;
    let quantity = reader.quantity();
    let mut rate = Vec::new();
    let (mut first, mut last, mut step): (Option<f64>, f64, Option<f64>) = (None, 0.0, None);
    while let Some(sample) = reader.next() {
        let s = sample?;
        if first.is_some() {
            let dt = s.time_s - last;
            match step {
                None => step = Some(dt),
                Some(p) if (dt - p).abs() > SPACING_TOLERANCE * p => {
                    return Err(LogError::Line {
                        path: path.to_path_buf(),
                        line: reader.line(),
                        message: format!(
                            "time_s steps by {dt} s here, the recording's period is {p} s: the Allan deviation needs evenly spaced samples"
                        ),
                    }
                    .into());
                }
                Some(_) => {}
            }
        } else {
            first = Some(s.time_s);
        }
        last = s.time_s;
        rate.push(match quantity {
            StaticQuantity::RateDps => s.value,
            StaticQuantity::VoltageV => (s.value - zero_v) / scale,
        });
    }
    if rate.len() < MIN_SAMPLES {
        bail!(
            "{}: {} sample(s): too short for any Allan cluster (at least {MIN_SAMPLES} needed)",
            path.display(),
            rate.len()
        );
    }
    let period_s = (last - first.unwrap_or(0.0)) / (rate.len() - 1) as f64;
    Ok(Recording {
        rate_dps: rate,
        period_s,
        quantity,
    })
}

/// Runs the command.
pub fn run(args: &Settings) -> Result<impl Report> {
    let datasheet = GyroCalibration::seed();
    let (mut zero_v, mut scale, mut scale_from) = (
        datasheet.zero_rate_v,
        datasheet.scale_v_per_rad_s * 1f64.to_radians(),
        "datasheet".to_string(),
    );
    if let Some(path) = &args.calibration {
        let file = read_calibration(path)?;
        let g: GyroSection = file
            .gyro
            .with_context(|| format!("{}: no [gyro] section", path.display()))?;
        scale = g.scale_v_per_dps.with_context(|| {
            format!(
                "{}: no gyro.scale_v_per_dps (run calibrate gyro)",
                path.display()
            )
        })?;
        zero_v = g.zero_rate_v.unwrap_or(zero_v);
        scale_from = path.display().to_string();
    }
    if let Some(s) = args.scale_v_per_dps {
        if !s.is_finite() || s == 0.0 {
            bail!("--scale-v-per-dps must be finite and non-zero, got {s}");
        }
        scale = s;
        scale_from = "--scale-v-per-dps".into();
    }
    let rec = read(&args.file, zero_v, scale)?;
    let result =
        analyze(&rec.rate_dps, rec.period_s).with_context(|| args.file.display().to_string())?;
    drop(rec.rate_dps);
    if let Some(svg_path) = &args.plot {
        let title = format!("Allan deviation: {}", crate::files::file_name(&args.file));
        let svg = plot::allan_svg(&result, &title)?;
        std::fs::write(svg_path, svg).with_context(|| svg_path.display().to_string())?;
    }
    if let Some(toml_path) = &args.write_calibration {
        if result.arw_dps_per_sqrt_s.is_none() {
            bail!(
                "{}: no angle random walk could be read: nothing to write",
                args.file.display()
            );
        }
        let mut file = read_calibration(toml_path)?;
        let mut gyro = file.gyro.take().unwrap_or_default();
        gyro.noise = Some(result.to_noise_section(format!("odocab allan {}", args.file.display())));
        file.gyro = Some(gyro);
        write_calibration(toml_path, &file)?;
    }
    let report = AllanReport {
        file: args.file.display().to_string(),
        column: rec.quantity.column(),
        scale_v_per_dps: (rec.quantity == StaticQuantity::VoltageV).then_some(scale),
        scale_from: (rec.quantity == StaticQuantity::VoltageV).then_some(scale_from),
        zero_rate_v: (rec.quantity == StaticQuantity::VoltageV).then_some(zero_v),
        result,
    };
    Ok(report)
}

/// `allan`'s result.
#[derive(Serialize)]
struct AllanReport {
    file: String,
    /// The file's second column.
    column: &'static str,
    /// The scale volts were converted with, V per °/s.
    scale_v_per_dps: Option<f64>,
    /// Where it came from.
    scale_from: Option<String>,
    /// The zero-rate voltage subtracted, V (no effect on the deviation).
    zero_rate_v: Option<f64>,
    #[serde(flatten)]
    result: AllanResult,
}

impl Report for AllanReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        let r = &self.result;
        write!(
            out,
            "{}: {} samples at {:.6} s ({})",
            self.file, r.samples, r.sample_period_s, self.column
        )?;
        if let (Some(s), Some(from)) = (self.scale_v_per_dps, &self.scale_from) {
            write!(out, ", scale {:.4} mV/(°/s) ({from})", 1000.0 * s)?;
        }
        writeln!(out, "\nmean rate {:+.6} °/s\n", r.mean_rate_dps)?;
        writeln!(out, "{:>12}  {:>14}  {:>10}", "tau_s", "adev_dps", "terms")?;
        for ((t, a), n) in r.tau_s.iter().zip(&r.adev_dps).zip(&r.terms) {
            writeln!(out, "{t:>12.4}  {a:>14.6e}  {n:>10}")?;
        }
        writeln!(out)?;
        let span = |s: Option<[f64; 2]>| {
            s.map_or_else(String::new, |[a, b]| {
                format!(" (fit over τ {a:.3} to {b:.3} s)")
            })
        };
        writeln!(
            out,
            "angle random walk   {:.4} °/√h{}",
            r.angle_random_walk_deg_per_sqrt_h,
            span(r.arw_fit_tau_s)
        )?;
        match (r.bias_instability_deg_per_h, r.bias_instability_tau_s) {
            (Some(b), Some(t)) => writeln!(
                out,
                "bias instability    {b:.4} °/h (flat minimum at τ {t:.1} s, /0.664)"
            )?,
            _ => writeln!(out, "bias instability    - (no minimum inside the curve)")?,
        }
        match r.rate_random_walk_deg_per_h_per_sqrt_h {
            Some(k) => writeln!(
                out,
                "rate random walk    {k:.4} °/h/√h{}",
                span(r.rrw_fit_tau_s)
            ),
            None => writeln!(out, "rate random walk    - (no +1/2 slope in the curve)"),
        }
    }
}
