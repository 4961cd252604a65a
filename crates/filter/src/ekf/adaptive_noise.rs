//! The absolute sensors' noise learnt on board (`docs/estimation.md`, "Noise learnt on
//! board"): each sensor's variance is its nominal one (datasheet, calibration, or the
//! fix's own σ) times a scale λ that the filter learns.
//!
//! - At rest, where the sensor allows it (the compass: the heading does not move), the
//!   spread of the readings about each stop's own mean: Welford's increment
//!   d·(z − z̄ₖ) of the k-th reading, times k/(k − 1), has expectation σ².
//! - On the move, covariance matching: an absorbed innovation y of k components has
//!   E[yᵀy] = tr(H P⁻ Hᵀ) + k·λ·r₀, less the gate's truncation: a consistent
//!   innovation passes a gate at NIS c with E[NIS/k | NIS ≤ c] = κ =
//!   P(χ²ₖ₊₂ ≤ c) / P(χ²ₖ ≤ c). So (yᵀy/κ − tr(H P⁻ Hᵀ)) / (k·r₀) has expectation λ.
//!   Its information about λ is that of a reading with a known state times
//!   w = (λr₀ / (λr₀ + tr(H P⁻ Hᵀ)/k))² (the Fisher information of a variance λr₀ + t
//!   about λ, over t = 0's): it counts as w samples. Where the belief's own spread
//!   dominates (a loose start, a blind moment) y says almost nothing about the sensor.
//!   While `ekf` is blind (blind.rs) the innovations teach nothing at all.
//!
//! λ is a weighted running mean of those samples over a prior of `prior_samples` at 1
//! (the calibration), then an exponential one over `window_samples` (slow enough that a bias
//! is not taken for noise, fast enough to follow a noise that changes), clamped to
//! [1/`MAX_SCALE`, `MAX_SCALE`]. Refused innovations never feed it: an outlier the gate
//! stops neither moves λ nor, by widening it, opens the gate to the next.

use crate::gate::{chi_square_cdf, Gate};

/// The learnt variance stays within this factor of the nominal one, either way (σ
/// within ×/÷ 4: a sensor further off is broken, not miscalibrated).
pub const MAX_SCALE: f64 = 16.0;

/// How fast each sensor's noise is learnt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseLearning {
    /// Learn at all; off, every sensor keeps its nominal noise.
    pub enabled: bool,
    /// The compass: weight of the calibration's σ, in readings.
    pub compass_prior_samples: f64,
    /// The compass's memory, in readings (at 10 Hz, 600 is a minute).
    pub compass_window_samples: f64,
    /// The position fixes: weight of the nominal σ, in fixes.
    pub fix_prior_samples: f64,
    /// The fixes' memory, in fixes (at 1 Hz, 120 is two minutes).
    pub fix_window_samples: f64,
}

impl Default for NoiseLearning {
    /// A prior worth 2 s of compass and 10 fixes; memories of a minute of compass and
    /// two of fixes (a σ from N samples is within √(1/(2N)): 3 % and 6 %).
    fn default() -> NoiseLearning {
        NoiseLearning {
            enabled: true,
            compass_prior_samples: 20.0,
            compass_window_samples: 600.0,
            fix_prior_samples: 10.0,
            fix_window_samples: 120.0,
        }
    }
}

/// One sensor's learnt scale λ of its nominal variance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseScale {
    scale: f64,
    weight: f64,
    window: f64,
    enabled: bool,
    /// κ of the sensor's gate and dimension.
    truncation: f64,
    dof: f64,
    rest: RestSpread,
}

/// The readings of the current stop (Welford, relative to its first reading).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct RestSpread {
    first: f64,
    n: f64,
    mean: f64,
}

/// E[NIS/k | NIS ≤ c] for a consistent innovation of `dof` components behind `gate`.
pub fn gate_truncation(gate: Gate, dof: usize) -> f64 {
    let c = gate.nis_threshold();
    if c.is_infinite() {
        return 1.0;
    }
    chi_square_cdf(dof + 2, c) / chi_square_cdf(dof, c)
}

impl NoiseScale {
    /// λ = 1 worth `prior` samples, remembering `window`, for innovations of `dof`
    /// components behind `gate`; `enabled` false keeps λ = 1.
    pub fn new(enabled: bool, prior: f64, window: f64, gate: Gate, dof: usize) -> NoiseScale {
        NoiseScale {
            scale: 1.0,
            weight: prior.max(0.0),
            window: window.max(1.0),
            enabled,
            truncation: gate_truncation(gate, dof),
            dof: dof as f64,
            rest: RestSpread::default(),
        }
    }

    /// λ: the sensor's variance over its nominal one.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// An absorbed innovation: yᵀy, tr(H P⁻ Hᵀ) and the nominal variance of one
    /// component, r₀. It counts for its information about λ relative to a reading
    /// with a known state, (λr₀ / (λr₀ + tr/k))²: where the belief's own spread
    /// dominates (a loose start, a blind moment), y says little about the sensor.
    pub fn innovation(&mut self, y_squared: f64, hph_trace: f64, nominal: f64) {
        let sample = (y_squared / self.truncation - hph_trace) / (self.dof * nominal);
        let own = self.scale * nominal;
        let weight = (own / (own + hph_trace.max(0.0) / self.dof)).powi(2);
        self.absorb_weighted(sample, weight);
    }

    /// A reading at rest (`angular`: its deviations wrapped to (−π, π]), of nominal
    /// variance `nominal`.
    pub fn at_rest(&mut self, reading: f64, nominal: f64, angular: bool) {
        let r = &mut self.rest;
        if r.n == 0.0 {
            *r = RestSpread {
                first: reading,
                n: 1.0,
                mean: 0.0,
            };
            return;
        }
        let mut z = reading - r.first;
        if angular {
            z = odocab_model::wrap_angle(z);
        }
        r.n += 1.0;
        let d = z - r.mean;
        r.mean += d / r.n;
        let unbiased = d * (z - r.mean) * r.n / (r.n - 1.0);
        self.absorb(unbiased / nominal);
    }

    /// The vehicle moved: the stop, if any, is over.
    pub fn moved(&mut self) {
        self.rest = RestSpread::default();
    }

    fn absorb(&mut self, sample: f64) {
        self.absorb_weighted(sample, 1.0);
    }

    /// The weighted running (then exponential) mean: a sample of weight w moves λ by
    /// w/W of its difference, W the samples' total weight (at most the window).
    fn absorb_weighted(&mut self, sample: f64, weight: f64) {
        if !(self.enabled && sample.is_finite() && weight.is_finite() && weight > 0.0) {
            return;
        }
        self.weight = (self.weight + weight).min(self.window);
        self.scale += (sample - self.scale) * weight / self.weight;
        self.scale = self.scale.clamp(1.0 / MAX_SCALE, MAX_SCALE);
    }
}

/// The learnt noise of each absolute sensor of `ekf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearntNoise {
    /// The compass's λ.
    pub compass: NoiseScale,
    /// The position fixes' λ (of the fix's own σ², or the calibration's).
    pub fix: NoiseScale,
}

impl LearntNoise {
    /// Nothing learnt yet, for the compass behind `compass_gate` and fixes behind
    /// `fix_gate`.
    pub fn new(learning: &NoiseLearning, compass_gate: Gate, fix_gate: Gate) -> LearntNoise {
        let l = learning;
        LearntNoise {
            compass: NoiseScale::new(
                l.enabled,
                l.compass_prior_samples,
                l.compass_window_samples,
                compass_gate,
                1,
            ),
            fix: NoiseScale::new(
                l.enabled,
                l.fix_prior_samples,
                l.fix_window_samples,
                fix_gate,
                2,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::Gate;

    #[test]
    fn the_gates_truncation_is_the_closed_form_one() {
        // One component: P(χ²₃ ≤ c) = p − √(2c/π)·e^(−c/2) with p = P(χ²₁ ≤ c).
        let gate = Gate::probability(1, 0.999).expect("gate");
        let c = gate.nis_threshold();
        let closed = (0.999 - (2.0 * c / std::f64::consts::PI).sqrt() * (-c / 2.0).exp()) / 0.999;
        assert!((gate_truncation(gate, 1) - closed).abs() < 1e-9);
        // Two: P(χ²₄ ≤ c) = p − (1 − p)·c/2 with p = 1 − e^(−c/2).
        let gate = Gate::probability(2, 0.99).expect("gate");
        let c = gate.nis_threshold();
        let closed = (0.99 - 0.01 * c / 2.0) / 0.99;
        assert!((gate_truncation(gate, 2) - closed).abs() < 1e-9);
        assert_eq!(gate_truncation(Gate::OFF, 1), 1.0);
    }

    #[test]
    fn the_scale_is_the_running_mean_over_the_prior_then_an_exponential_one() {
        let mut n = NoiseScale::new(true, 2.0, 4.0, Gate::OFF, 1);
        // (2·1 + 4) / 3 = 2, then (3·2 + 6)/4 = 3, then the window of 4: 3 + (7 − 3)/4.
        n.innovation(4.0, 0.0, 1.0);
        assert!((n.scale() - 2.0).abs() < 1e-15);
        n.innovation(6.0, 0.0, 1.0);
        assert!((n.scale() - 3.0).abs() < 1e-15);
        n.innovation(7.0, 0.0, 1.0);
        assert!((n.scale() - 4.0).abs() < 1e-15);
        // Bounded: a run of huge samples stops at MAX_SCALE, negative ones at its inverse.
        for _ in 0..100 {
            n.innovation(1e6, 0.0, 1.0);
        }
        assert_eq!(n.scale(), MAX_SCALE);
        for _ in 0..100 {
            n.innovation(0.0, 0.0, 1.0);
        }
        assert_eq!(n.scale(), 1.0 / MAX_SCALE);
        let mut off = NoiseScale::new(false, 2.0, 4.0, Gate::OFF, 1);
        off.innovation(100.0, 0.0, 1.0);
        assert_eq!(off.scale(), 1.0);
    }

    #[test]
    fn an_innovation_counts_for_its_information_about_the_sensor() {
        // λ = 1, r₀ = 1, tr(HPHᵀ) = 1: weight (1/(1 + 1))² = 1/4, sample 5 − 1 = 4;
        // over a prior of 1: 1 + (4 − 1)·(1/4)/(5/4) = 1.6.
        let mut n = NoiseScale::new(true, 1.0, 100.0, Gate::OFF, 1);
        n.innovation(5.0, 1.0, 1.0);
        assert!((n.scale() - 1.6).abs() < 1e-15, "{}", n.scale());
        // A start 4 m off told σ = 5 m, fixes of 0.5 m: y² = 32 against a trace of 50
        // gives a sample of (32 − 50)/0.5 = −36, worth (0.25/25.25)² ≈ 1e-4 of a fix:
        // λ barely moves (at face value, over the prior of 10, it would clamp at 1/16).
        let mut fix = NoiseScale::new(true, 10.0, 120.0, Gate::OFF, 2);
        fix.innovation(32.0, 50.0, 0.25);
        let weight = (0.25f64 / 25.25).powi(2);
        let expected = 1.0 + (-36.0 - 1.0) * weight / (10.0 + weight);
        assert!((fix.scale() - expected).abs() < 1e-12, "{}", fix.scale());
        assert!(fix.scale() > 0.999);
    }

    #[test]
    fn readings_at_rest_give_their_unbiased_spread_across_the_wrap() {
        // π − 0.01 then −π + 0.01: 0.02 apart across the wrap. Welford's second
        // increment: d = 0.02, z − mean = 0.01, times k/(k − 1) = 2: 4e-4, the unbiased
        // variance of the two. Window 1 (no prior): λ is the last sample over r₀.
        let mut n = NoiseScale::new(true, 0.0, 1.0, Gate::OFF, 1);
        let pi = std::f64::consts::PI;
        n.at_rest(pi - 0.01, 1e-4, true);
        assert_eq!(n.scale(), 1.0, "one reading has no spread");
        n.at_rest(-pi + 0.01, 1e-4, true);
        assert!((n.scale() - 4.0).abs() < 1e-6, "{}", n.scale());
        n.moved();
        n.at_rest(0.3, 1e-4, true);
        assert!((n.scale() - 4.0).abs() < 1e-6, "a new stop starts over");
    }

    /// Gaussian samples of a known σ behind the gate: λ comes within 5 % of σ²/r₀,
    /// twice or half the nominal one, truncation and all.
    #[test]
    fn gated_gaussian_innovations_give_their_variance() {
        let gate = Gate::probability(1, 0.999).expect("gate");
        for truth in [4.0f64, 0.25] {
            let mut n = NoiseScale::new(true, 20.0, 5000.0, gate, 1);
            // A deterministic normal stream (Box–Muller over a Weyl sequence).
            let (mut u, mut v) = (0.1f64, 0.7f64);
            for _ in 0..20_000 {
                u = (u + 0.618_033_988_749_895).fract();
                v = (v + 0.414_213_562_373_095).fract();
                let z = (-2.0 * u.max(1e-12).ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                let hph = 0.5;
                let y = z * (truth + hph).sqrt();
                // The gate the filter applies with its current λ.
                if gate.admits(y * y / (n.scale() + hph)) {
                    n.innovation(y * y, hph, 1.0);
                }
            }
            assert!(
                (n.scale() / truth - 1.0).abs() < 0.05,
                "{truth}: {}",
                n.scale()
            );
        }
    }
}
