//! The gyro's characteristic V = V0 + s·cos(α + tilt)·ω from rate-table runs.
//!
//! - [`rate_pairs`]: the turntable encoder's unwrapped counts differenced into rates
//!   (ω_k = (n_k − n_{k−1}) / (t_k − t_{k−1}) · 360 / counts_per_rev, °/s) beside the
//!   voltage of row k, sorted by rate: the seed's first two steps.
//! - [`characterize`]: on one run's pairs, the seed's chain ([`seed`]: fit, far points
//!   replaced, refit, check) and, beyond it, ordinary, orthogonal and robust (Huber)
//!   fits, the linear range, the nonlinearity and the asymmetry ([`range`]).
//! - [`combine`]: several runs at known mounting angles α: the tilt from
//!   s_i = s0·cos(α_i + tilt), and the characteristic as mounted (α = 0) as a
//!   [`GyroSection`] of a calibration file.
//! - [`plot`]: the SVG pictures of a fit and of an Allan curve.
//!
//! Units: rates °/s, voltages V, slopes V per °/s, angles °. The derivation and the
//! choices are in `docs/gyro.md`.

pub mod line;
pub mod plot;
pub mod range;
pub mod seed;

use crate::error::{CalibError, Result};
use crate::file::GyroSection;
use line::{ordinary, orthogonal, Line, OrthogonalFit, Pair};
use serde::Serialize;

pub use seed::{seed_chain, SeedBlock, SeedChain};

/// Fewer pairs than this are refused.
pub const MIN_PAIRS: usize = 10;

/// The rates' spread (5th to 95th percentile) must reach this for a slope, °/s.
pub const MIN_RATE_SPAN_DPS: f64 = 1.0;

/// A robust residual beyond this many σ is an outlier (a motor drive's burst).
pub const OUTLIER_SIGMAS: f64 = 3.5;

/// The (rate, voltage) pairs of a run, sorted by rate: one pair per row after the first.
pub fn rate_pairs(
    time_s: &[f64],
    counts: &[i64],
    voltage_v: &[f64],
    counts_per_rev: f64,
) -> Result<Vec<Pair>> {
    if !(counts_per_rev.is_finite() && counts_per_rev > 0.0) {
        return Err(CalibError::Invalid {
            what: "counts per revolution",
            expected: "finite and positive",
            value: counts_per_rev,
        });
    }
    let n = time_s.len().min(counts.len()).min(voltage_v.len());
    let deg_per_count = 360.0 / counts_per_rev;
    let mut pairs: Vec<Pair> = (1..n)
        .map(|k| {
            let dt = time_s[k] - time_s[k - 1];
            let dn = (counts[k] - counts[k - 1]) as f64;
            [dn * deg_per_count / dt, voltage_v[k]]
        })
        .collect();
    pairs.sort_by(|a, b| a[0].total_cmp(&b[0]));
    Ok(pairs)
}

/// One count of the encoder over the median sample interval, as a rate: the
/// resolution of the finite difference, °/s (the pairs' rates are multiples of it).
pub fn rate_resolution(time_s: &[f64], counts_per_rev: f64) -> f64 {
    let mut dt: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
    let dt = line::median(&mut dt);
    if dt > 0.0 {
        360.0 / counts_per_rev / dt
    } else {
        0.0
    }
}

/// One run's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RateTableFit {
    /// Pairs fitted.
    pub samples: usize,
    /// The seed's chain on all pairs.
    pub seed: SeedChain,
    /// Ordinary least squares (V on ω) inside the linear range.
    pub ordinary: Line,
    /// The orthogonal fit inside the linear range.
    pub orthogonal: Line,
    /// The robust (Huber) fit inside the linear range: the result.
    pub robust: Line,
    /// Robust σ of the voltage about the robust line, V.
    pub sigma_v: f64,
    /// The rates between which the voltage follows the line, °/s.
    pub linear_range_dps: [f64; 2],
    /// Per side, whether the range ends where the voltage stopped following the rate
    /// (false: the run's rates ended first, and that side is only a lower bound).
    pub saturation_found: [bool; 2],
    /// Pairs inside the linear range whose robust residual exceeds [`OUTLIER_SIGMAS`].
    pub outliers: usize,
    /// Largest departure from the line inside the range, % of full scale.
    pub nonlinearity_pct_fs: Option<f64>,
    /// Scale of the positive half, V per °/s.
    pub positive_scale_v_per_dps: Option<f64>,
    /// Scale of the negative half, V per °/s.
    pub negative_scale_v_per_dps: Option<f64>,
    /// (s₊ − s₋) / mean, %.
    pub asymmetry_pct: Option<f64>,
    /// The two-halves fit's voltage at zero rate, V: the zero-rate voltage when the
    /// halves differ (a single line through asymmetric halves misses it by
    /// (s₊ − s₋)·mean|ω|/2).
    pub zero_rate_v: f64,
    /// The shape inside the linear range about `zero_rate_v` (the halves' scales at
    /// zero rate and the cubic), as the estimators invert it ([`range::shape`]).
    pub shape: Option<range::Shape>,
    /// The sorted pairs, for the picture.
    #[serde(skip)]
    pub pairs: Vec<Pair>,
    /// Indices (in `pairs`) of the robust outliers.
    #[serde(skip)]
    pub outlier_indices: Vec<usize>,
}

impl RateTableFit {
    /// The result's scale, V per °/s (the robust fit's slope).
    pub fn scale_v_per_dps(&self) -> f64 {
        self.robust.slope_v_per_dps
    }

    /// The result's zero-rate voltage, V (the two-halves fit's).
    pub fn offset_v(&self) -> f64 {
        self.zero_rate_v
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// The rates' quantization seen in the pairs: the median gap between consecutive
/// distinct rates, rates closer than 1 ppm being one (a finite difference of counts at
/// a steady period gives multiples of one step, up to the rounding of the times; with a
/// jittering period the gaps are small and so is the estimate: give the resolution to
/// [`characterize_with`] then).
pub fn estimated_resolution(sorted: &[Pair]) -> f64 {
    let mut gaps: Vec<f64> = sorted
        .windows(2)
        .map(|w| w[1][0] - w[0][0])
        .zip(sorted.iter().skip(1))
        .filter(|(g, p)| *g > 1e-6 * p[0].abs().max(1.0))
        .map(|(g, _)| g)
        .collect();
    line::median(&mut gaps)
}

/// Characterizes one run's pairs (sorted by rate, as [`rate_pairs`] gives them), their
/// quantization estimated from the pairs ([`estimated_resolution`]).
pub fn characterize(sorted: &[Pair]) -> Result<RateTableFit> {
    characterize_with(sorted, estimated_resolution(sorted))
}

/// Characterizes one run's pairs whose rates are quantized to `rate_resolution_dps`
/// ([`rate_resolution`]; 0 if unknown): a group of pairs at one quantized rate is off
/// by up to that, which the linear range's test allows for.
pub fn characterize_with(sorted: &[Pair], rate_resolution_dps: f64) -> Result<RateTableFit> {
    if sorted.len() < MIN_PAIRS {
        return Err(CalibError::NotEnoughData(format!(
            "{} rate/voltage pair(s): at least {MIN_PAIRS} needed",
            sorted.len()
        )));
    }
    let rates: Vec<f64> = sorted.iter().map(|p| p[0]).collect();
    let span = percentile(&rates, 0.95) - percentile(&rates, 0.05);
    if span < MIN_RATE_SPAN_DPS {
        return Err(CalibError::NotEnoughData(format!(
            "the rate is constant ({:.3} °/s, spread {span:.3} °/s): no slope to fit (turn the table at several rates)",
            percentile(&rates, 0.5)
        )));
    }
    let undetermined = || CalibError::NotEnoughData("the pairs do not determine a line".into());
    let seed = seed_chain(sorted).ok_or_else(undetermined)?;

    // Start the robust line on the central part, where saturation cannot be.
    let reach = rates[0].abs().max(rates[rates.len() - 1].abs());
    let mut central: Vec<Pair> = Vec::new();
    for frac in [0.25, 0.5, 1.0] {
        central = sorted
            .iter()
            .filter(|p| p[0].abs() <= frac * reach)
            .copied()
            .collect();
        if central.len() >= MIN_PAIRS && rate_span(&central) >= MIN_RATE_SPAN_DPS {
            break;
        }
    }
    let (mut robust, mut fit) = range::robust_line(&central).ok_or_else(undetermined)?;
    let mut kinked = range::asymmetry(&central).unwrap_or(range::TwoHalves::of(&robust));
    let mut range = [rates[0], rates[rates.len() - 1]];
    let mut found = [false; 2];
    let mut inside = sorted.to_vec();
    for _ in 0..3 {
        (range, found) = range::linear_range(sorted, &kinked, fit.sigma, rate_resolution_dps);
        inside = range::inside(sorted, range);
        if inside.len() < MIN_PAIRS || rate_span(&inside) < MIN_RATE_SPAN_DPS {
            return Err(CalibError::NotEnoughData(format!(
                "only {} pair(s) inside the linear range [{:.1}, {:.1}] °/s",
                inside.len(),
                range[0],
                range[1]
            )));
        }
        (robust, fit) = range::robust_line(&inside).ok_or_else(undetermined)?;
        kinked = range::asymmetry(&inside).unwrap_or(range::TwoHalves::of(&robust));
    }
    let ordinary = ordinary(&inside).ok_or_else(undetermined)?;
    let orthogonal = orthogonal(&inside)
        .as_ref()
        .and_then(OrthogonalFit::line)
        .ok_or_else(undetermined)?;
    let mut outlier_indices = Vec::new();
    for (i, p) in sorted.iter().enumerate() {
        if p[0] >= range[0]
            && p[0] <= range[1]
            && (p[1] - robust.at(p[0])).abs() > OUTLIER_SIGMAS * fit.sigma
        {
            outlier_indices.push(i);
        }
    }
    // Spikes out before the shape is measured.
    let clean: Vec<Pair> = inside
        .iter()
        .filter(|p| (p[1] - robust.at(p[0])).abs() <= OUTLIER_SIGMAS * fit.sigma)
        .copied()
        .collect();
    let asym = range::asymmetry(&clean);
    let shape = asym.unwrap_or(range::TwoHalves::of(&robust));
    let nonlinearity = range::nonlinearity_pct_fs(&clean, &robust, |w| shape.at(w), range);
    let fitted_shape = range::shape(&clean, shape.offset_v);
    Ok(RateTableFit {
        samples: sorted.len(),
        seed,
        ordinary,
        orthogonal,
        robust,
        sigma_v: fit.sigma,
        linear_range_dps: range,
        saturation_found: found,
        outliers: outlier_indices.len(),
        nonlinearity_pct_fs: nonlinearity,
        positive_scale_v_per_dps: asym.map(|a| a.positive),
        negative_scale_v_per_dps: asym.map(|a| a.negative),
        asymmetry_pct: asym.map(|a| a.asymmetry_pct()),
        zero_rate_v: shape.offset_v,
        shape: fitted_shape,
        pairs: sorted.to_vec(),
        outlier_indices,
    })
}

fn rate_span(pairs: &[Pair]) -> f64 {
    let (lo, hi) = pairs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[0]), hi.max(p[0]))
        });
    hi - lo
}

/// The tilt from scales measured at several mounting angles.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TiltFit {
    /// s0: the scale with the gyro's axis along the rotation, V per °/s.
    pub aligned_scale_v_per_dps: f64,
    /// The tilt, °: s(α) = s0·cos(α + tilt).
    pub tilt_deg: f64,
    /// RMS of s_i − s0·cos(α_i + tilt), V per °/s.
    pub rms_residual_v_per_dps: f64,
}

/// Fits s_i = s0·cos(α_i + tilt) to (α_i °, s_i) by linear least squares in
/// (A, B) = (s0·cos tilt, −s0·sin tilt): s_i = A·cos α_i + B·sin α_i. Needs two angles
/// that differ (modulo 180°); |tilt| < 90°.
pub fn fit_tilt(scales: &[(f64, f64)]) -> Result<TiltFit> {
    let rows: Vec<[f64; 2]> = scales
        .iter()
        .map(|(a, _)| [a.to_radians().cos(), a.to_radians().sin()])
        .collect();
    let y: Vec<f64> = scales.iter().map(|(_, s)| *s).collect();
    let c = line::weighted_ls(&rows, &y, None).ok_or(CalibError::NotEnoughData(
        "the tilt needs runs at two or more different mounting angles".into(),
    ))?;
    let (a, b) = (c[0], c[1]);
    let tilt = (-b / a).atan();
    let s0 = a / tilt.cos();
    let rms = (scales
        .iter()
        .map(|(al, s)| (s - s0 * (al.to_radians() + tilt).cos()).powi(2))
        .sum::<f64>()
        / scales.len() as f64)
        .sqrt();
    Ok(TiltFit {
        aligned_scale_v_per_dps: s0,
        tilt_deg: tilt.to_degrees(),
        rms_residual_v_per_dps: rms,
    })
}

/// The characteristic as mounted (the gyro's case on its axis, α = 0), from one or more
/// runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Characteristic {
    /// Which run the range, nonlinearity and asymmetry come from: the one with the
    /// smallest |α|.
    pub reference: usize,
    /// Scale as mounted, V per °/s: s0·cos(tilt) with a tilt fit, else the reference
    /// run's scale / cos α.
    pub scale_v_per_dps: f64,
    /// Zero-rate voltage, V: the mean of the runs' offsets.
    pub offset_v: f64,
    /// The linear range as mounted, °/s: the reference run's, times
    /// cos(α + tilt) / cos(tilt).
    pub linear_range_dps: [f64; 2],
    /// The tilt fit, when the runs' angles differ.
    pub tilt: Option<TiltFit>,
    /// The reference run's nonlinearity, % FS.
    pub nonlinearity_pct_fs: Option<f64>,
    /// The reference run's asymmetry, %.
    pub asymmetry_pct: Option<f64>,
    /// The reference run's shape as mounted: its halves' scales times
    /// `scale_v_per_dps` over the run's, its cubic (in the table's rate, which the
    /// sensing axis sees times cos(α + tilt)) times cos²(α + tilt) / cos²(tilt).
    pub shape: Option<range::Shape>,
}

/// Combines runs at mounting angles α (°; None = 0).
pub fn combine(runs: &[(Option<f64>, &RateTableFit)]) -> Result<Characteristic> {
    let angle = |a: Option<f64>| a.unwrap_or(0.0);
    let reference = runs
        .iter()
        .enumerate()
        .min_by(|x, y| angle(x.1 .0).abs().total_cmp(&angle(y.1 .0).abs()))
        .map(|(i, _)| i)
        .ok_or(CalibError::NotEnoughData("no runs".into()))?;
    let (ref_angle, ref_fit) = (angle(runs[reference].0), runs[reference].1);
    let distinct = runs
        .iter()
        .any(|(a, _)| (angle(*a) - ref_angle).abs() > 1e-6);
    let tilt = if distinct {
        let scales: Vec<(f64, f64)> = runs
            .iter()
            .map(|(a, f)| (angle(*a), f.scale_v_per_dps()))
            .collect();
        Some(fit_tilt(&scales)?)
    } else {
        None
    };
    let (scale, range_factor) = match tilt {
        Some(t) => (
            t.aligned_scale_v_per_dps * t.tilt_deg.to_radians().cos(),
            (ref_angle + t.tilt_deg).to_radians().cos() / t.tilt_deg.to_radians().cos(),
        ),
        None => (
            ref_fit.scale_v_per_dps() / ref_angle.to_radians().cos(),
            ref_angle.to_radians().cos(),
        ),
    };
    let offset = runs.iter().map(|(_, f)| f.offset_v()).sum::<f64>() / runs.len() as f64;
    let to_mounted = scale / ref_fit.scale_v_per_dps();
    let shape = ref_fit.shape.map(|s| range::Shape {
        positive_scale_v_per_dps: s.positive_scale_v_per_dps * to_mounted,
        negative_scale_v_per_dps: s.negative_scale_v_per_dps * to_mounted,
        cubic_per_dps2: s.cubic_per_dps2 / (range_factor * range_factor),
        sigma_dps: s.sigma_dps * range_factor,
    });
    Ok(Characteristic {
        reference,
        scale_v_per_dps: scale,
        offset_v: offset,
        linear_range_dps: ref_fit.linear_range_dps.map(|r| r * range_factor),
        tilt,
        nonlinearity_pct_fs: ref_fit.nonlinearity_pct_fs,
        asymmetry_pct: ref_fit.asymmetry_pct,
        shape,
    })
}

impl Characteristic {
    /// The `[gyro]` section (without `[gyro.noise]`, which `odocab allan` writes).
    pub fn to_section(&self, source: String) -> GyroSection {
        GyroSection {
            zero_rate_v: Some(self.offset_v),
            scale_v_per_dps: Some(self.scale_v_per_dps),
            linear_range_dps: Some(self.linear_range_dps),
            tilt_deg: self.tilt.map(|t| t.tilt_deg),
            nonlinearity_pct_fs: self.nonlinearity_pct_fs,
            asymmetry_pct: self.asymmetry_pct,
            scale_positive_v_per_dps: self.shape.map(|s| s.positive_scale_v_per_dps),
            scale_negative_v_per_dps: self.shape.map(|s| s.negative_scale_v_per_dps),
            cubic_per_dps2: self.shape.map(|s| s.cubic_per_dps2),
            shape_sigma_dps: self.shape.map(|s| s.sigma_dps),
            scale_sigma: None,
            noise: None,
            source: Some(source),
        }
    }
}
