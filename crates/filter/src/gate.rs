//! The Mahalanobis gate: a measurement whose normalized innovation squared
//! NIS = yᵀ S⁻¹ y exceeds a chi-square quantile is refused, and chi-square quantiles
//! computed from the regularized incomplete gamma function (no statistics dependency).

use crate::error::FilterError;

/// Largest number of degrees of freedom [`chi_square_quantile`] accepts (NEES bounds
/// over Monte-Carlo runs need 3 × the number of runs).
pub const MAX_DOF: usize = 10_000;

/// A NIS threshold: a measurement is admitted when NIS ≤ the threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    threshold: f64,
}

impl Gate {
    /// No gate: every finite NIS is admitted.
    pub const OFF: Gate = Gate {
        threshold: f64::INFINITY,
    };

    /// A gate at a given NIS threshold (positive; `f64::INFINITY` means no gate).
    pub fn threshold(threshold: f64) -> Result<Gate, FilterError> {
        if threshold > 0.0 {
            Ok(Gate { threshold })
        } else {
            Err(FilterError::InvalidGate {
                what: "threshold",
                expected: "positive",
                value: threshold,
            })
        }
    }

    /// A gate that admits a consistent measurement of `dof` components with probability
    /// `probability` (in (0, 1)): the threshold is the chi-square quantile.
    pub fn probability(dof: usize, probability: f64) -> Result<Gate, FilterError> {
        chi_square_quantile(dof, probability).map(|threshold| Gate { threshold })
    }

    /// The NIS threshold (infinite for [`Gate::OFF`]).
    pub fn nis_threshold(&self) -> f64 {
        self.threshold
    }

    /// Whether a measurement with this NIS passes.
    pub fn admits(&self, nis: f64) -> bool {
        nis <= self.threshold
    }
}

impl Default for Gate {
    fn default() -> Gate {
        Gate::OFF
    }
}

/// The chi-square cumulative distribution with `dof` degrees of freedom at `x`:
/// P(dof/2, x/2), the regularized lower incomplete gamma function.
pub fn chi_square_cdf(dof: usize, x: f64) -> f64 {
    if x <= 0.0 || dof == 0 {
        return 0.0;
    }
    if x.is_infinite() {
        return 1.0;
    }
    lower_gamma_regularized(dof as f64 / 2.0, x / 2.0)
}

/// The chi-square quantile: the x with `chi_square_cdf(dof, x) == probability`, found by
/// bisection (about 100 evaluations; for configuration time, not the per-step path).
pub fn chi_square_quantile(dof: usize, probability: f64) -> Result<f64, FilterError> {
    if !(1..=MAX_DOF).contains(&dof) {
        return Err(FilterError::InvalidGate {
            what: "degrees of freedom",
            expected: "in 1..=10000",
            value: dof as f64,
        });
    }
    if !(probability > 0.0 && probability < 1.0) {
        return Err(FilterError::InvalidGate {
            what: "probability",
            expected: "in (0, 1)",
            value: probability,
        });
    }
    let mut hi = dof as f64 + 10.0;
    while chi_square_cdf(dof, hi) < probability {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if chi_square_cdf(dof, mid) < probability {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// ln Γ(a) for a half-integer a = n/2, n ≥ 1, exactly by the recursion Γ(a + 1) = a Γ(a).
fn ln_gamma_half_integer(a: f64) -> f64 {
    let (mut value, mut start) = if (a - a.floor()) > 0.25 {
        (0.5 * std::f64::consts::PI.ln(), 0.5)
    } else {
        (0.0, 1.0)
    };
    while start < a - 0.25 {
        value += start.ln();
        start += 1.0;
    }
    value
}

/// P(a, x) by its series below x = a + 1 and by the continued fraction of Q above
/// (Lentz's method), as in Numerical Recipes §6.2.
fn lower_gamma_regularized(a: f64, x: f64) -> f64 {
    let prefactor = (a * x.ln() - x - ln_gamma_half_integer(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        (sum * prefactor).clamp(0.0, 1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - prefactor * h).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published chi-square table (e.g. NIST/SEMATECH e-Handbook §1.3.6.7.4), rows
    /// dof = 1..=6, columns p = 0.90, 0.95, 0.99, 0.999.
    const TABLE: [[f64; 4]; 6] = [
        [2.706, 3.841, 6.635, 10.828],
        [4.605, 5.991, 9.210, 13.816],
        [6.251, 7.815, 11.345, 16.266],
        [7.779, 9.488, 13.277, 18.467],
        [9.236, 11.070, 15.086, 20.515],
        [10.645, 12.592, 16.812, 22.458],
    ];

    #[test]
    fn quantiles_match_the_published_table_for_one_to_six_dof() {
        for (row, dof) in TABLE.iter().zip(1..) {
            for (&expected, p) in row.iter().zip([0.90, 0.95, 0.99, 0.999]) {
                let q = chi_square_quantile(dof, p).expect("valid");
                assert!(
                    (q - expected).abs() < 6e-4,
                    "dof {dof} p {p}: {q} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn closed_forms_for_one_and_two_dof() {
        // dof 2: CDF = 1 − e^(−x/2), so the quantile is −2 ln(1 − p).
        for p in [0.5, 0.9, 0.99, 0.999_99] {
            let q = chi_square_quantile(2, p).expect("valid");
            assert!((q + 2.0 * (1.0 - p).ln()).abs() < 1e-9 * q);
        }
        // dof 1: the 1-sigma point x = 1 has CDF erf(1/√2) = 0.682689492137086.
        assert!((chi_square_cdf(1, 1.0) - 0.682_689_492_137_086).abs() < 1e-13);
        // and the 3-sigma point.
        assert!((chi_square_cdf(1, 9.0) - 0.997_300_203_936_740).abs() < 1e-13);
    }

    #[test]
    fn large_dof_quantiles_match_wilson_hilferty() {
        // Wilson–Hilferty: χ²_k(p) ≈ k (1 − 2/(9k) + z √(2/(9k)))³, accurate to a few
        // 1e-4 relative at k = 150; z(0.975) = 1.959964, z(0.025) = −1.959964.
        for (k, p, z) in [
            (150usize, 0.975, 1.959_964),
            (150, 0.025, -1.959_964),
            (3000, 0.975, 1.959_964),
        ] {
            let kf = k as f64;
            let wh = kf * (1.0 - 2.0 / (9.0 * kf) + z * (2.0 / (9.0 * kf)).sqrt()).powi(3);
            let q = chi_square_quantile(k, p).expect("valid");
            assert!((q - wh).abs() < 1e-3 * wh, "k {k} p {p}: {q} vs {wh}");
        }
    }

    #[test]
    fn bad_settings_are_refused() {
        assert!(chi_square_quantile(0, 0.9).is_err());
        assert!(chi_square_quantile(1, 1.0).is_err());
        assert!(chi_square_quantile(1, 0.0).is_err());
        assert!(chi_square_quantile(1, f64::NAN).is_err());
        assert!(Gate::threshold(0.0).is_err());
        assert!(Gate::threshold(f64::NAN).is_err());
        assert!(Gate::threshold(f64::INFINITY).is_ok());
    }

    #[test]
    fn a_gate_reports_the_threshold_it_was_built_with() {
        assert_eq!(Gate::threshold(4.0).expect("valid").nis_threshold(), 4.0);
        assert_eq!(Gate::OFF.nis_threshold(), f64::INFINITY);
        // dof 2: the quantile is −2 ln(1 − p), 2 ln 10 for p = 0.9.
        let gate = Gate::probability(2, 0.9).expect("valid");
        assert!((gate.nis_threshold() - 2.0 * 10f64.ln()).abs() < 1e-9);
    }

    #[test]
    fn the_cdf_is_zero_at_and_below_zero() {
        // A chi-square variable is never negative.
        for dof in [1, 2, 5] {
            assert_eq!(chi_square_cdf(dof, -1.0), 0.0, "dof {dof}");
            assert_eq!(chi_square_cdf(dof, 0.0), 0.0, "dof {dof}");
        }
    }

    #[test]
    fn the_cdf_keeps_its_relative_precision_deep_in_the_lower_tail() {
        // dof 2: CDF = 1 − e^(−x/2) = −expm1(−x/2), accurate to the last digits even
        // where it is 1e-11 (a value formed as 1 − Q there would keep only 5 digits).
        for x in [1e-10f64, 1e-6, 1e-3, 0.5, 1.9, 2.1, 10.0, 50.0] {
            let exact = -(-x / 2.0).exp_m1();
            let cdf = chi_square_cdf(2, x);
            assert!(
                (cdf - exact).abs() <= 1e-13 * exact,
                "x {x}: {cdf} vs {exact}"
            );
        }
    }

    #[test]
    fn gate_admits_at_and_below_its_threshold_only() {
        let gate = Gate::probability(1, 0.99).expect("valid");
        assert!(gate.admits(1.0));
        assert!(!gate.admits(100.0));
        assert!(!gate.admits(f64::NAN));
        assert!(Gate::OFF.admits(1e300));
    }
}
