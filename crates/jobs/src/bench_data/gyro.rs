//! `odocab bench-data gyro|static`: the gyro bench's files from the simulator, for the desk tools
//! (`calibrate gyro`, `allan`): a rate-table run of a gyro unit and a static recording
//! of it. Rows are generated and written one at a time (a 10 h recording needs no
//! memory), through `odocab_log::bench_csv`'s writers, whose errors are returned: a
//! closed pipe ends the command quietly.

use crate::error::{Context, Result};
use odocab_log::bench_csv::{
    BenchHeader, RateTableSample, RateTableWriter, StaticQuantity, StaticSample, StaticWriter,
};
use odocab_sim::bench::{Bursts, RateTable, StaticRecording};
use odocab_sim::{SimConfig, SimSettings};
use std::fs::File;
use std::io::Write;

/// What both files share: which gyro, which noise, where to.
#[derive(Clone, Debug)]
pub struct Common {
    /// The gyro unit's serial number (the same unit as a vehicle's `[gyro] unit`).
    /// Default: the simulator settings' (1).
    pub unit: Option<u64>,
    /// Seed of the run's noise (another seed: another session on the same unit).
    pub seed: u64,
    /// Simulator settings (TOML, see config/sim.toml) for the gyro's datasheet values,
    /// unit spreads and noise. Default: the shipped ones.
    pub sim_config: Option<String>,
    /// Write the CSV here instead of stdout.
    pub out: Option<String>,
    /// Print the unit's true characteristic on stderr (the answer the tools should
    /// find).
    pub truth: bool,
}

/// Arguments of `bench-data gyro`.
#[derive(Clone, Debug)]
pub struct GyroSettings {
    /// Angle between the gyro's axis and the table's, ° (files at several angles give
    /// the tools the gyro's own tilt).
    pub angle: f64,
    /// Length of the run, s, shared evenly between the speed levels (up and back down:
    /// 50 levels by default).
    pub seconds: f64,
    /// Samples per second, Hz.
    pub rate: f64,
    /// The table encoder's counts per turn (4096 per motor turn behind a 50:1 gear).
    pub counts_per_rev: u64,
    /// Width of the encoder's counter, bits: it wraps at 2^bits.
    pub counter_bits: u32,
    /// Highest table speed, °/s: levels from -MAX to +MAX.
    pub max_rate: f64,
    /// Step between speed levels, °/s.
    pub step: f64,
    /// Sweep the levels one way only, from -MAX to +MAX (the bias's drift during the
    /// run then reads as a curvature of the characteristic).
    pub one_way: bool,
    /// No motor-drive bursts (a clean run).
    pub no_bursts: bool,
    /// Which gyro, which noise, where to.
    pub common: Common,
}

/// Arguments of `bench-data static`.
#[derive(Clone, Debug)]
pub struct StaticSettings {
    /// Length of the recording, h.
    pub hours: f64,
    /// Samples per second, Hz.
    pub rate: f64,
    /// Which gyro, which noise, where to.
    pub common: Common,
}

impl Common {
    /// The simulator settings with `--unit`.
    fn settings(&self) -> Result<SimSettings> {
        let mut config = match self.sim_config.as_deref() {
            None => SimConfig::default(),
            Some(path) => {
                let text =
                    std::fs::read_to_string(path).with_context(|| format!("cannot read {path}"))?;
                SimConfig::from_toml(&text).with_context(|| path.to_string())?
            }
        };
        if let Some(unit) = self.unit {
            config.gyro.unit = unit;
        }
        Ok(config.check()?)
    }

    /// Where the rows go: the file, or `stdout`.
    fn output<'a>(&self, stdout: &'a mut dyn Write) -> Result<Box<dyn Write + 'a>> {
        Ok(match self.out.as_deref() {
            None => Box::new(stdout),
            Some(path) => {
                Box::new(File::create(path).with_context(|| format!("cannot create {path}"))?)
            }
        })
    }

    /// The context of a write error: the file, or stdout.
    fn target(&self) -> String {
        self.out.clone().unwrap_or_else(|| "stdout".into())
    }
}

/// Writes a rate-table run to its file or `stdout`; with `truth`, the unit's true
/// characteristic in one line.
pub fn gyro(a: &GyroSettings, stdout: &mut dyn Write) -> Result<Option<String>> {
    let settings = a.common.settings()?;
    let table = RateTable {
        angle_deg: a.angle,
        seconds: a.seconds,
        sample_hz: a.rate,
        counts_per_rev: a.counts_per_rev,
        counter_bits: a.counter_bits,
        levels_dps: if a.one_way {
            RateTable::steps(a.max_rate, a.step)
        } else {
            RateTable::sweep(a.max_rate, a.step)
        },
        bursts: if a.no_bursts {
            Bursts {
                per_s: 0.0,
                amplitude_v: 0.0,
                ..Bursts::default()
            }
        } else {
            Bursts::default()
        },
        ..RateTable::default()
    };
    let run = table.run(&settings, a.common.seed)?;
    let truth = a.common.truth.then(|| {
        let line = run.calibration();
        let unit = run.unit();
        format!(
            "unit {}: zero_rate_v {:.6}, scale_v_per_dps {:.7}, linear_range_dps ±{:.3}, \
             tilt in plane {:.3}°, asymmetry {:.3} %, nonlinearity {:.3} % FS",
            unit.serial,
            line.zero_rate_v,
            line.scale_v_per_rad_s * 1f64.to_radians(),
            line.linear_range_rad_s.to_degrees(),
            unit.tilt_in_plane_rad.to_degrees(),
            100.0 * unit.asymmetry,
            100.0 * unit.nonlinearity_fs()
        )
    });
    let header = BenchHeader {
        angle_deg: Some(a.angle),
        counts_per_rev: Some(a.counts_per_rev),
        counter_bits: Some(a.counter_bits),
    };
    let target = a.common.target();
    let mut w = RateTableWriter::new(a.common.output(stdout)?, &header)
        .with_context(|| format!("writing {target}"))?;
    for row in run {
        w.write(&RateTableSample {
            time_s: row.time_s,
            encoder_count: row.encoder_count,
            voltage_v: row.voltage_v,
        })
        .with_context(|| format!("writing {target}"))?;
    }
    w.finish().with_context(|| format!("writing {target}"))?;
    Ok(truth)
}

/// Writes a static recording to its file or `stdout`; with `truth`, the unit's true
/// noise in one line.
pub fn static_recording(a: &StaticSettings, stdout: &mut dyn Write) -> Result<Option<String>> {
    let settings = a.common.settings()?;
    let recording = StaticRecording {
        seconds: a.hours * 3600.0,
        sample_hz: a.rate,
    };
    let run = recording.run(&settings, a.common.seed)?;
    let truth = a.common.truth.then(|| {
        let (arw, rrw) = odocab_sim::bench::generated_noise(&settings);
        let line = run.calibration();
        format!(
            "unit {}: zero_rate_v {:.6}, scale_v_per_dps {:.7}, angle random walk {arw:.4} °/√h, \
             rate random walk {rrw:.1} °/h/√h, turn-on bias {:.4} °/s",
            run.unit().serial,
            line.zero_rate_v,
            line.scale_v_per_rad_s * 1f64.to_radians(),
            run.bias().to_degrees()
        )
    });
    let target = a.common.target();
    let mut w = StaticWriter::new(a.common.output(stdout)?, StaticQuantity::VoltageV)
        .with_context(|| format!("writing {target}"))?;
    for row in run {
        w.write(&StaticSample {
            time_s: row.time_s,
            value: row.voltage_v,
        })
        .with_context(|| format!("writing {target}"))?;
    }
    w.finish().with_context(|| format!("writing {target}"))?;
    Ok(truth)
}
