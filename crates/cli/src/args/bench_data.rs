//! The flags of `odocab bench-data gyro|static|run`.

use odocab_jobs::files::parse_offset;
use odocab_model::WheelLaw;
use odocab_sim::bench::{DEFAULT_COUNTER_BITS, DEFAULT_COUNTS_PER_REV};
use std::path::PathBuf;

/// Arguments of `odocab bench-data`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

/// Which bench file.
#[derive(clap::Subcommand)]
pub enum What {
    /// A rate-table run: the gyro on a turntable stepped from -120 to +120 °/s and back (beyond
    /// its ±80 °/s saturation), the table's encoder and the gyro's voltage sampled
    /// together, with the motor drives' noise bursts. CSV time_s,encoder_count,voltage_v.
    /// Example: odocab bench-data gyro --angle 45 --out table45.csv
    Gyro(GyroArgs),
    /// A static recording: the gyro at rest, its voltage at 500 Hz, for the Allan
    /// deviation. CSV time_s,voltage_v.
    /// Example: odocab bench-data static --hours 2 --out static.csv
    Static(StaticArgs),
    /// A test run: a scenario driven by the simulated vehicle, written as a logger
    /// writes it (native CSV run format), its truth (a tracked point at 10 Hz) beside
    /// it as NAME.truth.csv.
    /// Example: odocab bench-data run --scenario figure8 --seed 7 --out fig8.csv
    /// (or --format candump --out fig8.log: the CAN bus's log, DBC and mapping).
    Run(RunArgs),
}

/// What both files share: which gyro, which noise, where to.
#[derive(clap::Args)]
pub struct Common {
    /// The gyro unit's serial number (the same unit as a vehicle's `[gyro] unit`).
    /// Default: the simulator settings' (1).
    #[arg(long, value_name = "N")]
    pub unit: Option<u64>,
    /// Seed of the run's noise (another seed: another session on the same unit).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Simulator settings (TOML, see config/sim.toml) for the gyro's datasheet values,
    /// unit spreads and noise. Default: the shipped ones.
    #[arg(long, value_name = "FILE")]
    pub sim_config: Option<String>,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<String>,
    /// Print the unit's true characteristic on stderr (the answer the tools should
    /// find).
    #[arg(long)]
    pub truth: bool,
}

/// Arguments of `bench-data gyro`.
#[derive(clap::Args)]
pub struct GyroArgs {
    /// Angle between the gyro's axis and the table's, ° (files at several angles give
    /// the tools the gyro's own tilt).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub angle: f64,
    /// Length of the run, s, shared evenly between the speed levels (up and back down:
    /// 50 levels by default).
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub seconds: f64,
    /// Samples per second, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 500.0)]
    pub rate: f64,
    /// The table encoder's counts per turn (4096 per motor turn behind a 50:1 gear).
    #[arg(long, value_name = "N", default_value_t = DEFAULT_COUNTS_PER_REV)]
    pub counts_per_rev: u64,
    /// Width of the encoder's counter, bits: it wraps at 2^bits.
    #[arg(long, value_name = "BITS", default_value_t = DEFAULT_COUNTER_BITS)]
    pub counter_bits: u32,
    /// Highest table speed, °/s: levels from -MAX to +MAX.
    #[arg(long, value_name = "DPS", default_value_t = 120.0)]
    pub max_rate: f64,
    /// Step between speed levels, °/s.
    #[arg(long, value_name = "DPS", default_value_t = 10.0)]
    pub step: f64,
    /// Sweep the levels one way only, from -MAX to +MAX (the bias's drift during the
    /// run then reads as a curvature of the characteristic).
    #[arg(long)]
    pub one_way: bool,
    /// No motor-drive bursts (a clean run).
    #[arg(long)]
    pub no_bursts: bool,
    #[command(flatten)]
    pub common: Common,
}

/// Arguments of `bench-data static`.
#[derive(clap::Args)]
pub struct StaticArgs {
    /// Length of the recording, h.
    #[arg(long, value_name = "H", default_value_t = 1.0)]
    pub hours: f64,
    /// Samples per second, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 500.0)]
    pub rate: f64,
    #[command(flatten)]
    pub common: Common,
}
/// Arguments of `odocab bench-data run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario driven (straight50, circles50, umbmark-cw, umbmark-ccw, figure8,
    /// slalom, mixed).
    #[arg(long)]
    pub scenario: String,
    /// Vehicle: a TOML file, or a shipped vehicle (cycab, car, tricycle). Default: cycab.
    #[arg(long, value_name = "FILE")]
    pub config: Option<String>,
    /// Simulator settings (TOML, see config/sim.toml). Default: the shipped ones.
    #[arg(long, value_name = "FILE")]
    pub sim_config: Option<String>,
    /// Wheel speed law: separate (the seed's) or uniform.
    #[arg(long, default_value = "separate")]
    pub wheel_law: WheelLaw,
    /// Seed of the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The run's file: CSV (native columns), or the candump log with --format candump.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The truth's CSV. Default: beside --out, `NAME.truth.csv`.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Where the tracked point sits on the vehicle, body frame from the rear axle's
    /// middle R, m: DX,DY (x forward, y left).
    #[arg(long, value_name = "DX,DY", default_value = "0.5,0", value_parser = parse_offset, allow_hyphen_values = true)]
    pub tracker_offset: [f64; 2],
    /// The tracker's samples per second, Hz.
    #[arg(long, value_name = "HZ", default_value_t = 10.0)]
    pub tracker_hz: f64,
    /// Standard deviation of each tracked position, per axis, m.
    #[arg(long, value_name = "M", default_value_t = 0.005)]
    pub tracker_sigma: f64,
    /// The truth gives the heading too (a tracker with two prisms).
    #[arg(long)]
    pub truth_heading: bool,
    /// csv: the native CSV columns; candump: the vehicle's CAN bus as `candump -l`
    /// logs it, its DBC (NAME.dbc) and CAN mapping (NAME.can.toml) beside it, to read
    /// with --mapping NAME.can.toml (docs/can.md).
    #[arg(long, value_enum, default_value = "csv")]
    pub format: RunFormat,
}

/// How `bench-data run` writes the run.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum RunFormat {
    /// The native CSV columns.
    Csv,
    /// A candump log with its DBC and CAN mapping.
    Candump,
}
