//! `odocab calibrate gyro`: the gyro's
//! characteristic from rate-table runs (the seed's chain, then robust fits, the linear
//! range, nonlinearity, asymmetry and the tilt from several mounting angles).

use crate::error::{bail, Context, Result};
use crate::files::{read_calibration, write_calibration};
use crate::report::Report;
use odocab_calib::gyro::line::Line;
use odocab_calib::gyro::{
    characterize_with, combine, plot, rate_pairs, rate_resolution, Characteristic, RateTableFit,
    SeedBlock,
};
use odocab_log::bench_csv::read_rate_table;
use serde::Serialize;
use std::io::{self, Write};
use std::path::PathBuf;

/// Arguments of `odocab calibrate gyro`.
#[derive(Clone, Debug)]
pub struct GyroSettings {
    /// Rate-table runs, each FILE or FILE@ANGLE (the mounting angle between the gyro's
    /// axis and the table's, degrees; overrides the file's `# angle_deg`).
    pub files: Vec<String>,
    /// The table encoder's counts per revolution (overrides the files'
    /// `# counts_per_rev`).
    pub counts_per_rev: Option<u64>,
    /// Draw the reference run's fit (the smallest angle) as SVG into this file.
    pub plot: Option<PathBuf>,
    /// Write the characteristic into the `[gyro]` section of this calibration file,
    /// keeping its other sections and `[gyro.noise]` (created if absent).
    pub write_calibration: Option<PathBuf>,
}

/// `FILE@DEG` → (FILE, Some(DEG)); anything else is a path.
fn split_angle(arg: &str) -> Result<(PathBuf, Option<f64>)> {
    if let Some((path, angle)) = arg.rsplit_once('@') {
        if let Ok(a) = angle.trim().parse::<f64>() {
            if !a.is_finite() {
                bail!("{arg}: the angle after @ must be a finite number of degrees");
            }
            return Ok((PathBuf::from(path), Some(a)));
        }
    }
    Ok((PathBuf::from(arg), None))
}

struct Run {
    path: PathBuf,
    angle_deg: Option<f64>,
    counts_per_rev: u64,
    fit: RateTableFit,
}

fn load(arg: &str, counts_per_rev: Option<u64>) -> Result<Run> {
    let (path, angle) = split_angle(arg)?;
    let table = read_rate_table(&path)?;
    let cpr = counts_per_rev
        .or(table.header.counts_per_rev)
        .with_context(|| {
            format!(
                "{}: the encoder's counts per revolution are unknown: give --counts-per-rev N or a `# counts_per_rev = N` line before the header",
                path.display()
            )
        })?;
    let pairs = rate_pairs(&table.time_s, &table.counts, &table.voltage_v, cpr as f64)
        .with_context(|| path.display().to_string())?;
    let resolution = rate_resolution(&table.time_s, cpr as f64);
    let fit = characterize_with(&pairs, resolution).with_context(|| path.display().to_string())?;
    Ok(Run {
        angle_deg: angle.or(table.header.angle_deg),
        path,
        counts_per_rev: cpr,
        fit,
    })
}

/// Fits the rate-table runs; writes the plot and the calibration file when asked.
pub fn run(args: &GyroSettings) -> Result<impl Report> {
    let runs = args
        .files
        .iter()
        .map(|f| load(f, args.counts_per_rev))
        .collect::<Result<Vec<Run>>>()?;
    let refs: Vec<(Option<f64>, &RateTableFit)> =
        runs.iter().map(|r| (r.angle_deg, &r.fit)).collect();
    let characteristic = combine(&refs).with_context(|| args.files.join(", "))?;
    let report = GyroReport::new(&runs, &characteristic);
    if let Some(svg_path) = &args.plot {
        let reference = &runs[characteristic.reference];
        let title = format!(
            "rate table: {} (angle {}°)",
            crate::files::file_name(&reference.path),
            reference.angle_deg.unwrap_or(0.0)
        );
        let svg = plot::rate_table_svg(&reference.fit, &title)?;
        std::fs::write(svg_path, svg).with_context(|| svg_path.display().to_string())?;
    }
    if let Some(toml_path) = &args.write_calibration {
        let source = format!("odocab calibrate gyro {}", args.files.join(" "));
        let mut file = read_calibration(toml_path)?;
        let mut section = characteristic.to_section(source);
        section.noise = file.gyro.take().and_then(|g| g.noise);
        file.gyro = Some(section);
        write_calibration(toml_path, &file)?;
    }
    Ok(report)
}

#[derive(Serialize)]
struct SeedCheck {
    slope_change: f64,
    error_ratio: f64,
    passed: bool,
}

#[derive(Serialize)]
struct Fits {
    ordinary: Line,
    orthogonal: Line,
    robust: Line,
}

/// One run's results.
#[derive(Serialize)]
struct FileReport {
    file: String,
    angle_deg: f64,
    counts_per_rev: u64,
    samples: usize,
    seed_fit: SeedBlock,
    seed_refit: SeedBlock,
    seed_check: SeedCheck,
    fits: Fits,
    scale_v_per_dps: f64,
    offset_v: f64,
    sigma_v: f64,
    linear_range_dps: [f64; 2],
    saturation_found: [bool; 2],
    outliers: usize,
    nonlinearity_pct_fs: Option<f64>,
    asymmetry_pct: Option<f64>,
    positive_scale_v_per_dps: Option<f64>,
    negative_scale_v_per_dps: Option<f64>,
}

impl FileReport {
    fn new(run: &Run) -> Self {
        let f = &run.fit;
        FileReport {
            file: run.path.display().to_string(),
            angle_deg: run.angle_deg.unwrap_or(0.0),
            counts_per_rev: run.counts_per_rev,
            samples: f.samples,
            seed_fit: f.seed.fit,
            seed_refit: f.seed.refit,
            seed_check: SeedCheck {
                slope_change: f.seed.slope_change,
                error_ratio: f.seed.error_ratio,
                passed: f.seed.check_passed,
            },
            fits: Fits {
                ordinary: f.ordinary,
                orthogonal: f.orthogonal,
                robust: f.robust,
            },
            scale_v_per_dps: f.scale_v_per_dps(),
            offset_v: f.offset_v(),
            sigma_v: f.sigma_v,
            linear_range_dps: f.linear_range_dps,
            saturation_found: f.saturation_found,
            outliers: f.outliers,
            nonlinearity_pct_fs: f.nonlinearity_pct_fs,
            asymmetry_pct: f.asymmetry_pct,
            positive_scale_v_per_dps: f.positive_scale_v_per_dps,
            negative_scale_v_per_dps: f.negative_scale_v_per_dps,
        }
    }
}

/// `calibrate gyro`'s result: the characteristic as mounted, the reference run's seed
/// blocks at the top level, every run in `files`.
#[derive(Serialize)]
struct GyroReport {
    /// Pairs of the reference run.
    samples: usize,
    scale_v_per_dps: f64,
    offset_v: f64,
    linear_range_dps: [f64; 2],
    outliers: usize,
    nonlinearity_pct_fs: Option<f64>,
    asymmetry_pct: Option<f64>,
    tilt_deg: Option<f64>,
    /// s0, with the tilt fit.
    aligned_scale_v_per_dps: Option<f64>,
    /// The shape as mounted (the halves' scales at zero rate and the cubic), what the
    /// calibration file's shape keys hold.
    shape: Option<odocab_calib::gyro::range::Shape>,
    seed_fit: SeedBlock,
    seed_refit: SeedBlock,
    /// Index in `files` of the reference run.
    reference: usize,
    files: Vec<FileReport>,
    #[serde(skip)]
    seed_text: Vec<String>,
}

impl GyroReport {
    fn new(runs: &[Run], c: &Characteristic) -> Self {
        let files: Vec<FileReport> = runs.iter().map(FileReport::new).collect();
        let r = &files[c.reference];
        GyroReport {
            samples: r.samples,
            scale_v_per_dps: c.scale_v_per_dps,
            offset_v: c.offset_v,
            linear_range_dps: c.linear_range_dps,
            outliers: r.outliers,
            nonlinearity_pct_fs: c.nonlinearity_pct_fs,
            asymmetry_pct: c.asymmetry_pct,
            tilt_deg: c.tilt.map(|t| t.tilt_deg),
            aligned_scale_v_per_dps: c.tilt.map(|t| t.aligned_scale_v_per_dps),
            shape: c.shape,
            seed_fit: r.seed_fit,
            seed_refit: r.seed_refit,
            reference: c.reference,
            seed_text: runs.iter().map(|run| run.fit.seed.to_string()).collect(),
            files,
        }
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:+.digits$}"))
}

impl Report for GyroReport {
    fn write_table(&self, out: &mut dyn Write) -> io::Result<()> {
        for (f, seed) in self.files.iter().zip(&self.seed_text) {
            writeln!(
                out,
                "{} (angle {}°, {} counts/rev): {} pairs\n",
                f.file, f.angle_deg, f.counts_per_rev, f.samples
            )?;
            writeln!(out, "{seed}\n")?;
            let [lo, hi] = f.linear_range_dps;
            let note = match f.saturation_found {
                [true, true] => "",
                [false, false] => " (no saturation in the run: a lower bound)",
                [false, true] => " (no saturation below: its low end is a lower bound)",
                [true, false] => " (no saturation above: its high end is a lower bound)",
            };
            writeln!(
                out,
                "beyond the seed, inside the linear range [{lo:.1}, {hi:.1}] °/s{note}:"
            )?;
            writeln!(out, "  fit          scale mV/(°/s)  offset V")?;
            for (name, l) in [
                ("ordinary", f.fits.ordinary),
                ("orthogonal", f.fits.orthogonal),
                ("robust", f.fits.robust),
            ] {
                writeln!(
                    out,
                    "  {name:<12} {:>14.4}  {:>8.4}",
                    1000.0 * l.slope_v_per_dps,
                    l.offset_v
                )?;
            }
            writeln!(
                out,
                "  noise σ {:.2} mV, {} outlier(s) (robust residual beyond 3.5σ)",
                1000.0 * f.sigma_v,
                f.outliers
            )?;
            writeln!(
                out,
                "  nonlinearity {} % FS, asymmetry {} % (s+ {} , s- {} mV/(°/s))\n",
                f.nonlinearity_pct_fs
                    .map_or_else(|| "-".into(), |v| format!("{v:.3}")),
                opt(f.asymmetry_pct, 2),
                opt(f.positive_scale_v_per_dps.map(|s| 1000.0 * s), 3),
                opt(f.negative_scale_v_per_dps.map(|s| 1000.0 * s), 3),
            )?;
        }
        if let (Some(t), Some(s0)) = (self.tilt_deg, self.aligned_scale_v_per_dps) {
            writeln!(
                out,
                "tilt: {t:+.2}° (s = s0·cos(α + tilt), s0 = {:.4} mV/(°/s), from {} runs)",
                1000.0 * s0,
                self.files.len()
            )?;
        }
        let [lo, hi] = self.linear_range_dps;
        writeln!(
            out,
            "characteristic as mounted: V = {:.4} V + {:.4} mV/(°/s) · ω, linear over [{lo:.1}, {hi:.1}] °/s",
            self.offset_v,
            1000.0 * self.scale_v_per_dps
        )?;
        if let Some(sh) = &self.shape {
            writeln!(
                out,
                "shape: ω = y + {:.4e}·y³ (°/s), y = (V − {:.4} V) / s±, s+ {:.4}, s- {:.4} mV/(°/s)",
                sh.cubic_per_dps2,
                self.offset_v,
                1000.0 * sh.positive_scale_v_per_dps,
                1000.0 * sh.negative_scale_v_per_dps
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_at_angle() {
        assert_eq!(
            split_angle("t.csv@30").expect("parsed"),
            (PathBuf::from("t.csv"), Some(30.0))
        );
        assert_eq!(
            split_angle("a@b.csv").expect("parsed"),
            (PathBuf::from("a@b.csv"), None)
        );
        assert_eq!(
            split_angle("t.csv@-12.5").expect("parsed"),
            (PathBuf::from("t.csv"), Some(-12.5))
        );
    }
}
