//! The overlapping Allan deviation of a static gyro recording, and the noise figures
//! read from it (IEEE Std 952, annex C).
//!
//! With y_k the rate samples at period τ0 and the phase (angle) x_0 = 0,
//! x_{k+1} = x_k + (y_k − ȳ)·τ0, for a cluster of m samples (τ = m·τ0) and
//! n = N + 1 − 2m overlapping terms,
//!
//! σ²(τ) = Σ_{k<n} (x_{k+2m} − 2·x_{k+m} + x_k)² / (2·n·τ²),
//!
//! the estimator of allantools' `oadev` (the mean ȳ removed first only keeps the
//! cumulative sum small: a constant rate has no second difference). One cumulative sum,
//! then O(N) per τ, in eight partial sums (they vectorize), the τ shared among the
//! cores.
//!
//! The figures, each the usual fixed-slope line fitted on log-log axes (each point
//! weighted by its count of independent clusters) over the τ where its term holds most
//! of the variance (the terms' shares from a fit of
//! σ²(τ) = N²/τ + C + K²·τ/3 to the curve):
//! - angle random walk N: the −1/2 line σ = N/√τ, read at τ = 1 s;
//! - rate random walk K: the +1/2 line σ = K·√(τ/3), read at τ = 3 s;
//! - bias instability B: the flat minimum of σ divided by 0.664 (√(2 ln 2 / π)).
//!
//! Units: rates °/s, τ s; the figures in the datasheets' units (°/√h, °/h, °/h/√h).

use crate::error::{CalibError, Result};
use crate::file::GyroNoiseSection;
use crate::gyro::line::weighted_ls;
use serde::Serialize;

/// τ points per octave of the grid.
pub const POINTS_PER_OCTAVE: u32 = 4;

/// Fewer samples than this have no Allan cluster (τ reaches a quarter of the recording).
pub const MIN_SAMPLES: usize = 4;

/// A slope line is fitted where its term holds at least this share of the variance.
pub const REGION_SHARE: f64 = 0.9;

/// The bias instability's flat: σ_min = 0.664·B.
pub const FLICKER_FACTOR: f64 = 0.664;

/// Threads for the τ grid, at most.
pub const MAX_THREADS: usize = 4;

/// Independent partial sums of the O(N) loop.
const LANES: usize = 8;

/// The grid's cluster sizes below 16: round(2^(j/4)) without repeats.
const SMALL_SIZES: [usize; 11] = [1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 13];

/// From 16 on, each octave is these times a power of two (≈ 16·2^(i/4)): every size
/// has its double in the grid, so a chain m, 2m, 4m… shares its passes over the phase
/// ([`adev_all`]).
const OCTAVE_BASES: [usize; 4] = [16, 19, 23, 27];

/// The cluster sizes m of the grid: `POINTS_PER_OCTAVE` log-spaced per octave
/// (1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 13, then 16, 19, 23, 27 times 2^p) up to N/4.
pub fn cluster_sizes(samples: usize) -> Vec<usize> {
    let max = samples / 4;
    let mut out: Vec<usize> = SMALL_SIZES.iter().copied().filter(|&m| m <= max).collect();
    let mut scale = 1usize;
    loop {
        for b in OCTAVE_BASES {
            let m = b * scale;
            if m > max {
                return out;
            }
            out.push(m);
        }
        scale *= 2;
    }
}

/// The phase x (N + 1 values, x_0 = 0) of `rate` with its mean removed.
pub fn phase(rate: &[f64], tau0: f64) -> Vec<f64> {
    let mean = rate.iter().sum::<f64>() / rate.len().max(1) as f64;
    let mut x = Vec::with_capacity(rate.len() + 1);
    let mut acc = 0.0;
    x.push(0.0);
    for y in rate {
        acc += (y - mean) * tau0;
        x.push(acc);
    }
    x
}

/// σ(τ = m·τ0) from the phase, and the number of terms n (None when n < 1).
pub fn adev_at(x: &[f64], m: usize, tau0: f64) -> Option<(f64, usize)> {
    let n = x.len().checked_sub(2 * m)?;
    if n == 0 || m == 0 {
        return None;
    }
    // x_k, x_{k+m}, x_{k+2m} for k < n: three aligned slices, summed in LANES
    // independent accumulators so that the additions pipeline and vectorize (one
    // accumulator would wait on each addition's latency).
    let (a, b, c) = (&x[..n], &x[m..m + n], &x[2 * m..2 * m + n]);
    let mut acc = [0.0f64; LANES];
    let (ac, bc, cc) = (
        a.chunks_exact(LANES),
        b.chunks_exact(LANES),
        c.chunks_exact(LANES),
    );
    let tail: f64 = ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .zip(cc.remainder())
        .map(|((a, b), c)| (c - 2.0 * b + a).powi(2))
        .sum();
    for ((a, b), c) in ac.zip(bc).zip(cc) {
        for l in 0..LANES {
            let d = c[l] - 2.0 * b[l] + a[l];
            acc[l] += d * d;
        }
    }
    let s = acc.iter().sum::<f64>() + tail;
    let tau = m as f64 * tau0;
    Some(((s / (2.0 * n as f64)).sqrt() / tau, n))
}

/// The overlapping Allan deviation at each cluster size of `ms`, °/s (the rate's unit).
pub fn overlapping_adev(rate: &[f64], tau0: f64, ms: &[usize]) -> Result<Vec<f64>> {
    let x = phase(rate, tau0);
    Ok(adev_all(&x, tau0, ms)?
        .into_iter()
        .map(|r| r.map_or(f64::NAN, |(d, _)| d))
        .collect())
}

/// [`adev_at`] at every m of `ms`. Sizes that double (m, 2m, 4m, up to [`CHAIN`] of
/// them) are computed in one pass: x_{k+2m} of one is x_{k+m'} of the next, so a chain
/// of c sizes reads c + 2 streams of the phase instead of 3c (for large m each stream
/// comes from memory). The chains are shared out between the machine's cores (at most
/// [`MAX_THREADS`]); a worker's panic is an error, not a curve with holes.
pub fn adev_all(x: &[f64], tau0: f64, ms: &[usize]) -> Result<Vec<Option<(f64, usize)>>> {
    let groups = chains(ms);
    let threads = crate::parallel::threads(groups.len(), MAX_THREADS);
    let mut out = vec![None; ms.len()];
    let run = |g: &Vec<usize>| -> Vec<(usize, Option<(f64, usize)>)> {
        let sizes: Vec<usize> = g.iter().map(|&i| ms[i]).collect();
        g.iter().copied().zip(adev_chain(x, tau0, &sizes)).collect()
    };
    // Small recordings: not worth a thread.
    if threads == 1 || x.len() < 1 << 16 {
        for (i, r) in groups.iter().flat_map(run) {
            out[i] = r;
        }
        return Ok(out);
    }
    // Interleaved, so that each thread gets small and large m alike.
    let shares = crate::parallel::on_threads(threads, "Allan deviation", |t| {
        (t..groups.len())
            .step_by(threads)
            .flat_map(|i| run(&groups[i]))
            .collect::<Vec<_>>()
    })?;
    for (i, r) in shares.into_iter().flatten() {
        out[i] = r;
    }
    Ok(out)
}

/// Sizes per pass, at most.
pub const CHAIN: usize = 4;

/// Indices of `ms` grouped into doubling chains of at most [`CHAIN`].
fn chains(ms: &[usize]) -> Vec<Vec<usize>> {
    let mut used = vec![false; ms.len()];
    let mut out = Vec::new();
    for start in 0..ms.len() {
        if used[start] {
            continue;
        }
        let mut group = vec![start];
        used[start] = true;
        let mut m = ms[start];
        while group.len() < CHAIN {
            match ms.iter().position(|&n| n == 2 * m) {
                Some(j) if !used[j] => {
                    used[j] = true;
                    group.push(j);
                    m *= 2;
                }
                _ => break,
            }
        }
        out.push(group);
    }
    out
}

/// σ at sizes m, 2m, 4m… (`sizes`, each the double of the one before; one or more,
/// at most [`CHAIN`]) in one pass over the phase.
fn adev_chain(x: &[f64], tau0: f64, sizes: &[usize]) -> Vec<Option<(f64, usize)>> {
    let doubling = sizes.windows(2).all(|w| w[1] == 2 * w[0]);
    let last = sizes.last().copied().unwrap_or(0);
    if !doubling || sizes.len() > CHAIN || sizes.len() < 2 || x.len() <= 2 * last {
        return sizes.iter().map(|&m| adev_at(x, m, tau0)).collect();
    }
    let n_min = x.len() - 2 * last;
    // Offsets o_0 = m, o_i = 2^i·m, o_c = 2·last: τ_i's terms are
    // x[k + o_{i+1}] − 2·x[k + o_i] + x[k].
    let mut offsets = [0usize; CHAIN + 1];
    for (i, &m) in sizes.iter().enumerate() {
        offsets[i] = m;
    }
    offsets[sizes.len()] = 2 * last;
    let sums = match sizes.len() {
        2 => chain_sums::<2>(x, &offsets, n_min),
        3 => chain_sums::<3>(x, &offsets, n_min),
        _ => chain_sums::<4>(x, &offsets, n_min),
    };
    sizes
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let n = x.len() - 2 * m;
            // The terms beyond the shortest size's count, one by one.
            let tail: f64 = (n_min..n)
                .map(|k| (x[k + 2 * m] - 2.0 * x[k + m] + x[k]).powi(2))
                .sum();
            let tau = m as f64 * tau0;
            Some((((sums[i] + tail) / (2.0 * n as f64)).sqrt() / tau, n))
        })
        .collect()
}

/// The first `n` terms' sums of squares of a chain of `C` sizes (offsets as in
/// [`adev_chain`]), in [`LANES`] partial sums per size.
fn chain_sums<const C: usize>(x: &[f64], offsets: &[usize; CHAIN + 1], n: usize) -> Vec<f64> {
    let base = &x[..n];
    let lagged: Vec<&[f64]> = (0..=C).map(|i| &x[offsets[i]..offsets[i] + n]).collect();
    let mut acc = [[0.0f64; LANES]; C];
    let blocks = n / LANES;
    for c in 0..blocks {
        let k = c * LANES;
        let Ok(x0) = <&[f64; LANES]>::try_from(&base[k..k + LANES]) else {
            continue;
        };
        let mut rows = [[0.0f64; LANES]; CHAIN + 1];
        for (row, lag) in rows.iter_mut().zip(&lagged) {
            if let Ok(r) = <&[f64; LANES]>::try_from(&lag[k..k + LANES]) {
                *row = *r;
            }
        }
        for i in 0..C {
            for l in 0..LANES {
                let d = rows[i + 1][l] - 2.0 * rows[i][l] + x0[l];
                acc[i][l] += d * d;
            }
        }
    }
    let mut sums: Vec<f64> = acc.iter().map(|a| a.iter().sum::<f64>()).collect();
    for (i, sum) in sums.iter_mut().enumerate() {
        *sum += (blocks * LANES..n)
            .map(|k| (lagged[i + 1][k] - 2.0 * lagged[i][k] + base[k]).powi(2))
            .sum::<f64>();
    }
    sums
}

/// The curve and the figures read from it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllanResult {
    /// Samples.
    pub samples: usize,
    /// Sample period τ0, s.
    pub sample_period_s: f64,
    /// The rate's mean, °/s (the bias at rest).
    pub mean_rate_dps: f64,
    /// τ, s.
    pub tau_s: Vec<f64>,
    /// Overlapping Allan deviation, °/s.
    pub adev_dps: Vec<f64>,
    /// Overlapping terms per τ.
    pub terms: Vec<usize>,
    /// Angle random walk N, °/√s (σ = N/√τ).
    pub arw_dps_per_sqrt_s: Option<f64>,
    /// Angle random walk, °/√h (N × 60); 0 when the curve has no −1/2 part.
    pub angle_random_walk_deg_per_sqrt_h: f64,
    /// τ span of the −1/2 fit, s.
    pub arw_fit_tau_s: Option<[f64; 2]>,
    /// Bias instability B, °/s.
    pub bias_instability_dps: Option<f64>,
    /// Bias instability, °/h.
    pub bias_instability_deg_per_h: Option<f64>,
    /// τ of the flat minimum, s.
    pub bias_instability_tau_s: Option<f64>,
    /// Rate random walk K, °/s/√s (σ = K·√(τ/3)).
    pub rrw_dps_per_s_sqrt_s: Option<f64>,
    /// Rate random walk, °/h/√h (K × 3600 × 60).
    pub rate_random_walk_deg_per_h_per_sqrt_h: Option<f64>,
    /// τ span of the +1/2 fit, s.
    pub rrw_fit_tau_s: Option<[f64; 2]>,
}

/// The Allan deviation of a static recording's rates (°/s, evenly spaced at `tau0` s)
/// and its noise figures.
pub fn analyze(rate: &[f64], tau0: f64) -> Result<AllanResult> {
    if !(tau0.is_finite() && tau0 > 0.0) {
        return Err(CalibError::Invalid {
            what: "sample period",
            expected: "finite and positive",
            value: tau0,
        });
    }
    let ms = cluster_sizes(rate.len());
    if ms.is_empty() {
        return Err(CalibError::NotEnoughData(format!(
            "{} sample(s): too short for any Allan cluster (at least {MIN_SAMPLES} needed)",
            rate.len()
        )));
    }
    let x = phase(rate, tau0);
    let mut tau_s = Vec::with_capacity(ms.len());
    let mut adev = Vec::with_capacity(ms.len());
    let mut terms = Vec::with_capacity(ms.len());
    for (&m, result) in ms.iter().zip(adev_all(&x, tau0, &ms)?) {
        if let Some((d, n)) = result {
            tau_s.push(m as f64 * tau0);
            adev.push(d);
            terms.push(n);
        }
    }
    drop(x);
    let mean = rate.iter().sum::<f64>() / rate.len() as f64;
    let mut r = AllanResult {
        samples: rate.len(),
        sample_period_s: tau0,
        mean_rate_dps: mean,
        tau_s,
        adev_dps: adev,
        terms,
        arw_dps_per_sqrt_s: None,
        angle_random_walk_deg_per_sqrt_h: 0.0,
        arw_fit_tau_s: None,
        bias_instability_dps: None,
        bias_instability_deg_per_h: None,
        bias_instability_tau_s: None,
        rrw_dps_per_s_sqrt_s: None,
        rate_random_walk_deg_per_h_per_sqrt_h: None,
        rrw_fit_tau_s: None,
    };
    read_figures(&mut r);
    Ok(r)
}

/// Fits σ²(τ) = a/τ + c + b·τ (non-negative, by trying the subsets of terms), weighted
/// for equal relative errors with the clusters' count.
fn variance_model(r: &AllanResult) -> [f64; 3] {
    let rows: Vec<[f64; 3]> = r.tau_s.iter().map(|&t| [1.0 / t, 1.0, t]).collect();
    let y: Vec<f64> = r.adev_dps.iter().map(|a| a * a).collect();
    let w: Vec<f64> = r
        .tau_s
        .iter()
        .zip(&y)
        .map(|(t, v)| {
            let clusters = (r.samples as f64 * r.sample_period_s / t).max(1.0);
            if *v > 0.0 {
                clusters / (v * v)
            } else {
                0.0
            }
        })
        .collect();
    let mut best: Option<([f64; 3], f64)> = None;
    for mask in 1u8..8 {
        let cols: Vec<usize> = (0..3).filter(|k| mask & (1 << k) != 0).collect();
        let sub: Vec<[f64; 3]> = rows
            .iter()
            .map(|row| {
                let mut s = [0.0; 3];
                for (j, &k) in cols.iter().enumerate() {
                    s[j] = row[k];
                }
                s
            })
            .collect();
        let coef = match cols.len() {
            1 => weighted_ls(
                &sub.iter().map(|s| [s[0]]).collect::<Vec<_>>(),
                &y,
                Some(&w),
            )
            .map(|c| vec![c[0]]),
            2 => weighted_ls(
                &sub.iter().map(|s| [s[0], s[1]]).collect::<Vec<_>>(),
                &y,
                Some(&w),
            )
            .map(|c| c.to_vec()),
            _ => weighted_ls(&sub, &y, Some(&w)).map(|c| c.to_vec()),
        };
        let Some(coef) = coef else { continue };
        if coef.iter().any(|c| *c < 0.0) {
            continue;
        }
        let mut full = [0.0; 3];
        for (j, &k) in cols.iter().enumerate() {
            full[k] = coef[j];
        }
        let sse: f64 = rows
            .iter()
            .zip(&y)
            .zip(&w)
            .map(|((row, y), w)| {
                let m = full[0] * row[0] + full[1] * row[1] + full[2] * row[2];
                w * (y - m).powi(2)
            })
            .sum();
        if best.is_none_or(|(_, b)| sse < b) {
            best = Some((full, sse));
        }
    }
    best.map_or([0.0; 3], |b| b.0)
}

/// The mean of `value(i)` over `idx`, each point weighted by its count of independent
/// clusters T/τ (the inverse variance of ln σ, to a constant): the short τ of a region
/// are the sure ones.
fn weighted_mean(r: &AllanResult, idx: &[usize], value: impl Fn(usize) -> f64) -> f64 {
    let total = r.samples as f64 * r.sample_period_s;
    let (mut sum, mut weights) = (0.0, 0.0);
    for &i in idx {
        let w = total / r.tau_s[i];
        sum += w * value(i);
        weights += w;
    }
    sum / weights
}

fn read_figures(r: &mut AllanResult) {
    let [white, flat, walk] = variance_model(r);
    let share = |t: f64, term: f64| {
        let total = white / t + flat + walk * t;
        if total > 0.0 {
            term / total
        } else {
            0.0
        }
    };
    // −1/2: ln N = mean of ln σ + ½ ln τ over the white region.
    let white_idx: Vec<usize> = (0..r.tau_s.len())
        .filter(|&i| share(r.tau_s[i], white / r.tau_s[i]) >= REGION_SHARE)
        .collect();
    let arw_idx = if white_idx.is_empty() {
        vec![0]
    } else {
        white_idx
    };
    let ln_n = weighted_mean(r, &arw_idx, |i| (r.adev_dps[i] * r.tau_s[i].sqrt()).ln());
    let n = ln_n.exp();
    if n.is_finite() && n > 0.0 {
        r.arw_dps_per_sqrt_s = Some(n);
        r.angle_random_walk_deg_per_sqrt_h = n * 60.0;
        r.arw_fit_tau_s = Some([r.tau_s[arw_idx[0]], r.tau_s[arw_idx[arw_idx.len() - 1]]]);
    }
    // +1/2: ln K = mean of ln σ − ½ ln(τ/3) over the walk region.
    let walk_idx: Vec<usize> = (0..r.tau_s.len())
        .filter(|&i| walk > 0.0 && share(r.tau_s[i], walk * r.tau_s[i]) >= REGION_SHARE)
        .collect();
    if !walk_idx.is_empty() {
        let ln_k = weighted_mean(r, &walk_idx, |i| {
            (r.adev_dps[i] / (r.tau_s[i] / 3.0).sqrt()).ln()
        });
        let k = ln_k.exp();
        r.rrw_dps_per_s_sqrt_s = Some(k);
        r.rate_random_walk_deg_per_h_per_sqrt_h = Some(k * 3600.0 * 60.0);
        r.rrw_fit_tau_s = Some([r.tau_s[walk_idx[0]], r.tau_s[walk_idx[walk_idx.len() - 1]]]);
    }
    // The flat: an interior minimum of the curve.
    let len = r.adev_dps.len();
    if let Some((i, min)) = r
        .adev_dps
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
    {
        if i > 0 && i + 1 < len {
            let b = min / FLICKER_FACTOR;
            r.bias_instability_dps = Some(b);
            r.bias_instability_deg_per_h = Some(b * 3600.0);
            r.bias_instability_tau_s = Some(r.tau_s[i]);
        }
    }
}

impl AllanResult {
    /// The `[gyro.noise]` section.
    pub fn to_noise_section(&self, source: String) -> GyroNoiseSection {
        GyroNoiseSection {
            angle_random_walk_deg_per_sqrt_h: self.angle_random_walk_deg_per_sqrt_h,
            bias_instability_deg_per_h: self.bias_instability_deg_per_h,
            rate_random_walk_deg_per_h_per_sqrt_h: self.rate_random_walk_deg_per_h_per_sqrt_h,
            source: Some(source),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_log_spaced_and_capped() {
        let ms = cluster_sizes(1000);
        assert_eq!(&ms[..6], &[1, 2, 3, 4, 5, 6]);
        assert!(ms.windows(2).all(|w| w[1] > w[0]));
        assert!(*ms.last().expect("non-empty") <= 250);
        assert!(cluster_sizes(3).is_empty());
        assert_eq!(cluster_sizes(4), vec![1]);
    }

    #[test]
    fn adev_of_a_known_sequence() {
        // y = +1, −1, +1, −1: every m = 1 term is (y_{k+1} − y_k)·τ0 = ∓2·τ0.
        let y = [1.0, -1.0, 1.0, -1.0, 1.0];
        let d = overlapping_adev(&y, 0.5, &[1]).expect("no worker panics");
        assert!((d[0] - 2f64.sqrt()).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn too_short_is_refused() {
        assert!(matches!(
            analyze(&[1.0, 2.0, 3.0], 0.01),
            Err(CalibError::NotEnoughData(_))
        ));
    }
}
