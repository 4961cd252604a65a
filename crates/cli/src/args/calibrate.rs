//! The flags of `odocab calibrate gyro|odometry`.

use odocab_calib::odometry_fit::RobustLoss;
use std::path::PathBuf;

/// Arguments of `odocab calibrate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

/// Which sensor.
#[derive(clap::Subcommand)]
pub enum What {
    /// The gyro's characteristic V = V0 + s·ω from rate-table runs (CSV
    /// time_s,encoder_count,voltage_v): the seed's fit, far points replaced and refit,
    /// printed as the seed printed them; then ordinary, orthogonal and robust fits, the
    /// linear range, nonlinearity and asymmetry; with runs at several mounting angles,
    /// the gyro's tilt. The angle of a run: FILE@DEG, or a `# angle_deg = DEG` line in
    /// the file (default 0).
    /// Example: odocab calibrate gyro table0.csv table45.csv@45 --write-calibration lab.toml
    Gyro(GyroArgs),
    /// The odometry's parameters from recorded runs against their truth (native CSV,
    /// or any CSV through --mapping): wheel radii or speed scales, tracks, steering gain
    /// and offset, k, the tracker's offset, the clocks' offset, with σ; what the runs
    /// cannot determine is refused with the reason.
    /// Example: odocab calibrate odometry run1.csv run2.csv --write-calibration lab.toml
    Odometry(OdometryArgs),
}

/// Arguments of `odocab calibrate gyro`.
#[derive(clap::Args)]
pub struct GyroArgs {
    /// Rate-table runs, each FILE or FILE@ANGLE (the mounting angle between the gyro's
    /// axis and the table's, degrees; overrides the file's `# angle_deg`).
    #[arg(required = true, value_name = "FILE[@DEG]")]
    pub files: Vec<String>,
    /// The table encoder's counts per revolution (overrides the files'
    /// `# counts_per_rev`).
    #[arg(long, value_name = "N")]
    pub counts_per_rev: Option<u64>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Draw the reference run's fit (the smallest angle) as SVG into this file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Write the characteristic into the `[gyro]` section of this calibration file,
    /// keeping its other sections and `[gyro.noise]` (created if absent).
    #[arg(long, value_name = "FILE.toml")]
    pub write_calibration: Option<PathBuf>,
}
/// Arguments of `odocab calibrate odometry`.
#[derive(clap::Args)]
pub struct OdometryArgs {
    /// Recorded runs with their truth. A native run's truth is its own columns or the
    /// file beside it named NAME.truth.csv (as `bench-data run` writes it); a mapped
    /// run's is what its mapping says.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// A TOML mapping that reads foreign files (docs/formats.md), for every file given.
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,
    /// The vehicle's nominal parameters: a TOML file, or a shipped vehicle (cycab, car,
    /// tricycle). Default: cycab.
    #[arg(long, value_name = "FILE")]
    pub config: Option<String>,
    /// Runs kept out of the fit and evaluated with its result (ATE before and after).
    #[arg(long, value_name = "FILE")]
    pub hold_out: Vec<PathBuf>,
    /// Squares driven clockwise for UMBmark (their truth must give the heading).
    #[arg(long, value_name = "FILE")]
    pub umbmark_cw: Vec<PathBuf>,
    /// Squares driven counter-clockwise for UMBmark.
    #[arg(long, value_name = "FILE")]
    pub umbmark_ccw: Vec<PathBuf>,
    /// Side of the UMBmark squares, m.
    #[arg(long, value_name = "M", default_value_t = 4.0)]
    pub umbmark_side: f64,
    /// The tracked point's nominal position on the vehicle, body frame from R, m
    /// (the mapping's `truth.point_m` when it gives one; else 0,0).
    #[arg(long, value_name = "DX,DY", value_parser = odocab_jobs::files::parse_offset, allow_hyphen_values = true)]
    pub tracker: Option<[f64; 2]>,
    /// A steering encoder's nominal gain, rad per count, when the runs record steering
    /// counts (the fit refines it). Default: the readings' spread taken to reach the
    /// vehicle's steering limit (the fit searches 0.15 to 6.7 times that).
    #[arg(long, value_name = "RAD")]
    pub steer_rad_per_count: Option<f64>,
    /// Fit a clock offset between each run's truth and its log even when they share a
    /// clock (a native truth file, or a mapping without `clock = "own"`): by default
    /// only a truth on its own clock gets one.
    #[arg(long)]
    pub fit_time_offset: bool,
    /// The shortest of the windows whose relative motions are compared, m (the others
    /// double it up to whole runs). Default: 3 m when the truth gives the heading, 10 m
    /// for positions only.
    #[arg(long, value_name = "M")]
    pub window: Option<f64>,
    /// Robust loss: huber, cauchy or none (plain least squares).
    #[arg(long, default_value = "huber", value_parser = parse_loss)]
    pub loss: RobustLoss,
    /// Print one JSON document instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Draw the first run's trajectories before and after against the truth as SVG into
    /// this file, and its residuals over time beside it (NAME.residuals.svg).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Write the result into the `[odometry]` section of this calibration file, keeping
    /// its other sections (created if absent).
    #[arg(long, value_name = "FILE.toml")]
    pub write_calibration: Option<PathBuf>,
}

pub use odocab_jobs::calibrate::odometry::parse_loss;
