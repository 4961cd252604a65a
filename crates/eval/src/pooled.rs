//! The NEES test pooled over the scenarios of a mismatch cell (`docs/estimation.md`,
//! "Consistency"): one verdict with the power of all the cell's runs.
//!
//! Scenario k has R_k runs of mean m_k and spread s_k; its expected NEES is c_k. The
//! pooled quantity is their average c̄ = (1/K)·Σ c_k, estimated by m̄ = (1/K)·Σ m_k with
//! variance (1/K²)·Σ s_k²/R_k (the scenarios are independent and each keeps its own
//! spread: scenarios differ in how widely a run's NEES scatters). Its 95 % interval is
//! m̄ ± t₀.₉₇₅(ν)·√that, ν from Welch–Satterthwaite: (Σ v_k)² / Σ v_k²/(R_k − 1) with
//! v_k = s_k²/R_k. A filter overconfident by the same factor everywhere has c̄ that
//! factor times 3, with an interval √K times narrower than one scenario's.
//!
//! The log test does the same with each run's mean of ln NEES. A run's mean NEES is
//! heavy-tailed (a few runs at 30–80 widen the interval past any verdict); its mean log
//! is not. For an error N(0, f·P) the NEES at any instant is f·χ²₃, whose log has
//! expectation ln f + [`LOG_NEES_EXPECTED`] whatever the samples' correlation over the
//! run: the interval of the mean log, mapped by 3·exp(· − [`LOG_NEES_EXPECTED`]), is
//! one of 3·f and takes the same verdict. Where f varies over a run it measures the
//! geometric mean of f, not the arithmetic one: the two tests are reported side by side.

use crate::metrics::{student_t_975, NeesSummary, RunMetrics, NEES_EXPECTED};
use crate::runner::RunResult;

/// E[ln χ²₃] = ψ(3/2) + ln 2 = 2 − γ − ln 2: a consistent filter's mean ln NEES of
/// (x, y, θ) at any instant.
pub const LOG_NEES_EXPECTED: f64 = 2.0 - 0.577_215_664_901_532_9 - std::f64::consts::LN_2;

/// Each estimator's pooled test over a cell's scenarios (`per_scenario[k]`: scenario k's
/// runs), in registry order; estimators without a covariance left out.
pub fn pooled_nees(per_scenario: &[Vec<RunResult>]) -> Vec<(&'static str, NeesSummary)> {
    per_estimator(per_scenario, |m| m.nees, NeesSummary::pooled)
}

/// The same, the log test ([`NeesSummary::pooled_log`]).
pub fn pooled_log_nees(per_scenario: &[Vec<RunResult>]) -> Vec<(&'static str, NeesSummary)> {
    per_estimator(per_scenario, |m| m.log_nees, NeesSummary::pooled_log)
}

/// `test` of each estimator's `value` per run, scenario by scenario.
fn per_estimator(
    per_scenario: &[Vec<RunResult>],
    value: impl Fn(&RunMetrics) -> Option<f64>,
    test: impl Fn(&[&[f64]]) -> Option<NeesSummary>,
) -> Vec<(&'static str, NeesSummary)> {
    let Some(first) = per_scenario.iter().find_map(|runs| runs.first()) else {
        return Vec::new();
    };
    first
        .end_errors
        .iter()
        .enumerate()
        .filter_map(|(i, &(name, _))| {
            let values: Vec<Vec<f64>> = per_scenario
                .iter()
                .map(|runs| {
                    runs.iter()
                        .filter_map(|r| r.metrics.get(i).and_then(&value))
                        .filter(|v| v.is_finite())
                        .collect()
                })
                .collect();
            let slices: Vec<&[f64]> = values.iter().map(Vec::as_slice).collect();
            test(&slices).map(|s| (name, s))
        })
        .collect()
}

/// The Welch–Satterthwaite interval of the mean over scenarios of their means:
/// (mean, half width, within-scenario spread). Every scenario needs two runs.
fn welch(scenarios: &[&[f64]]) -> Option<(f64, f64, f64)> {
    let k = scenarios.len() as f64;
    if k == 0.0 {
        return None;
    }
    let (mut mean, mut variance, mut dof_denominator) = (0.0, 0.0, 0.0);
    let (mut within, mut within_dof) = (0.0, 0.0);
    for runs in scenarios {
        let s = NeesSummary::of(runs)?;
        let r = runs.len() as f64;
        let v = s.spread * s.spread / r;
        mean += s.mean / k;
        variance += v / (k * k);
        dof_denominator += v * v / (r - 1.0);
        within += s.spread * s.spread * (r - 1.0);
        within_dof += r - 1.0;
    }
    let v_sum = variance * k * k;
    // No spread anywhere (identical runs): the interval is the point.
    let dof = if dof_denominator > 0.0 {
        (v_sum * v_sum / dof_denominator).floor().max(1.0) as usize
    } else {
        usize::MAX
    };
    let half = if variance > 0.0 {
        student_t_975(dof) * variance.sqrt()
    } else {
        0.0
    };
    Some((mean, half, (within / within_dof).sqrt()))
}

/// The non-empty slices.
fn non_empty<'a>(per_scenario: &[&'a [f64]]) -> Vec<&'a [f64]> {
    per_scenario
        .iter()
        .copied()
        .filter(|s| !s.is_empty())
        .collect()
}

impl NeesSummary {
    /// The pooled test of per-run NEES values, one slice per scenario (empty slices are
    /// left out; `None` if all are). With a scenario of a single run there is no spread
    /// to weigh it by: every run then counts as one value of the same expectation.
    pub fn pooled(per_scenario: &[&[f64]]) -> Option<NeesSummary> {
        let scenarios = non_empty(per_scenario);
        if scenarios.iter().any(|s| s.len() < 2) {
            let all: Vec<f64> = scenarios.concat();
            return NeesSummary::of(&all);
        }
        let (mean, half, spread) = welch(&scenarios)?;
        Some(NeesSummary {
            mean,
            lower: mean - half,
            upper: mean + half,
            spread,
        })
    }

    /// The pooled log test of per-run mean ln NEES values, one slice per scenario: the
    /// interval of the mean log, as 3·exp(· − [`LOG_NEES_EXPECTED`]) (the NEES of a
    /// filter overconfident by the same factor throughout), so that the verdict reads
    /// as the NEES test's; `spread` is the runs' within-scenario one, in ln units. A
    /// scenario of a single run: all runs as one sample; `None` below two runs.
    pub fn pooled_log(per_scenario: &[&[f64]]) -> Option<NeesSummary> {
        let scenarios = non_empty(per_scenario);
        let all: Vec<f64>;
        let (mean, half, spread) = if scenarios.iter().any(|s| s.len() < 2) {
            all = scenarios.concat();
            if all.len() < 2 {
                return None;
            }
            welch(&[&all])?
        } else {
            welch(&scenarios)?
        };
        let nees = |log: f64| NEES_EXPECTED * (log - LOG_NEES_EXPECTED).exp();
        Some(NeesSummary {
            mean: nees(mean),
            lower: nees(mean - half),
            upper: nees(mean + half),
            spread,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::LOG_NEES_EXPECTED;
    use crate::metrics::{student_t_975, NeesSummary, Verdict};
    use odocab_filter::chi_square_quantile;

    /// E[ln χ²₃] from χ²₃'s own quantiles (the midpoint rule on 20 000 of them) is
    /// the closed form 2 − γ − ln 2.
    #[test]
    fn the_expected_log_nees_is_that_of_chi_square_with_three_dof() {
        let n = 20_000;
        let mean = (0..n)
            .map(|i| {
                let p = (i as f64 + 0.5) / n as f64;
                chi_square_quantile(3, p).expect("quantile").ln()
            })
            .sum::<f64>()
            / n as f64;
        assert!((mean - LOG_NEES_EXPECTED).abs() < 2e-3, "{mean}");
        assert!((LOG_NEES_EXPECTED - 0.729_637).abs() < 1e-6);
    }

    /// A standard normal quantile, from χ²₁'s.
    fn normal_quantile(p: f64) -> f64 {
        let z = chi_square_quantile(1, (2.0 * p - 1.0).abs())
            .expect("quantile")
            .sqrt();
        z.copysign(p - 0.5)
    }

    /// Runs' mean logs of a filter overconfident by `factor`: ln factor + E[ln χ²₃]
    /// plus a spread of 0.4 (evenly spread normal quantiles), 20 runs in 7 scenarios.
    fn log_cell(factor: f64) -> Vec<Vec<f64>> {
        (0..7)
            .map(|k| {
                (0..20)
                    .map(|i| {
                        let p = (i as f64 + 0.2 + 0.08 * k as f64) / 20.0;
                        factor.ln() + LOG_NEES_EXPECTED + 0.4 * normal_quantile(p)
                    })
                    .collect()
            })
            .collect()
    }

    /// The log test maps its interval to the NEES of a filter overconfident by the
    /// same factor throughout: 1.5 flagged, 1 and 1.2 consistent, 1/1.6 conservative;
    /// its interval holds 3 × the factor.
    #[test]
    fn the_log_test_reads_as_the_nees_of_a_uniformly_overconfident_filter() {
        for (factor, verdict) in [
            (1.5, Verdict::Overconfident),
            (1.0, Verdict::Consistent),
            (1.2, Verdict::Consistent),
            (1.0 / 1.6, Verdict::Conservative),
        ] {
            let runs = log_cell(factor);
            let slices: Vec<&[f64]> = runs.iter().map(Vec::as_slice).collect();
            let s = NeesSummary::pooled_log(&slices).expect("runs");
            assert!(s.lower < 3.0 * factor && 3.0 * factor < s.upper, "{s:?}");
            assert!((s.mean / (3.0 * factor) - 1.0).abs() < 0.02, "{s:?}");
            assert_eq!(s.verdict(), verdict, "{factor}: {s:?}");
        }
        // One run each: all as one sample; one run in all: no test.
        let lone = NeesSummary::pooled_log(&[&[1.0], &[1.2]]).expect("two runs");
        assert!((lone.mean - 3.0 * (1.1 - LOG_NEES_EXPECTED).exp()).abs() < 1e-12);
        assert_eq!(NeesSummary::pooled_log(&[&[1.0], &[]]), None);
    }

    #[test]
    fn the_pooled_interval_is_welch_satterthwaites() {
        // Scenario a: 2, 4 (mean 3, s² 2, v = 1); b: 5, 5, 8 (mean 6, s² 3, v = 1).
        // m̄ = 4.5, variance (1 + 1)/4 = 0.5, ν = 4 / (1/1 + 1/2) = 2.67 → 2.
        let s = NeesSummary::pooled(&[&[2.0, 4.0], &[5.0, 5.0, 8.0]]).expect("runs");
        assert!((s.mean - 4.5).abs() < 1e-12);
        let half = student_t_975(2) * 0.5f64.sqrt();
        assert!((s.upper - 4.5 - half).abs() < 1e-12 && (4.5 - s.lower - half).abs() < 1e-12);
        // Within-scenario spread: (2·1 + 3·2) / 3 dof.
        assert!((s.spread - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(NeesSummary::pooled(&[&[], &[]]), None);
        // A lone run somewhere: all runs as one sample.
        let lone = NeesSummary::pooled(&[&[3.0], &[2.0, 4.0]]).expect("runs");
        assert_eq!(Some(lone), NeesSummary::of(&[3.0, 2.0, 4.0]));
    }

    /// Runs whose time-averaged NEES is (c/3)·χ²₆/6·3 (a run's samples correlated over
    /// the run: 6 effective degrees of freedom, a spread of 58 % of the mean as the
    /// campaigns show), 20 per scenario at evenly spread quantiles, 7 scenarios.
    fn cell(factor: f64) -> Vec<Vec<f64>> {
        (0..7)
            .map(|k| {
                (0..20)
                    .map(|i| {
                        // Each scenario its own offset into the quantiles.
                        let p = (i as f64 + 0.2 + 0.08 * k as f64) / 20.0;
                        let q = chi_square_quantile(6, p).expect("quantile");
                        3.0 * factor * q / 6.0
                    })
                    .collect()
            })
            .collect()
    }

    /// The test of power: a filter 1.5 times overconfident everywhere (expected NEES
    /// 4.5) slips through every scenario's test at 20 runs, and the pooled test flags
    /// it; a consistent one passes both; 1.25 times (the band's edge) is not flagged.
    #[test]
    fn the_pooled_test_flags_a_filter_half_again_overconfident_that_no_scenario_does() {
        let over = cell(1.5);
        for runs in &over {
            let s = NeesSummary::of(runs).expect("runs");
            assert_eq!(s.verdict(), Verdict::Consistent, "{s:?}");
        }
        let slices: Vec<&[f64]> = over.iter().map(Vec::as_slice).collect();
        let pooled = NeesSummary::pooled(&slices).expect("runs");
        assert_eq!(pooled.verdict(), Verdict::Overconfident, "{pooled:?}");
        for (factor, verdict) in [
            (1.0, Verdict::Consistent),
            (1.2, Verdict::Consistent),
            (1.0 / 1.6, Verdict::Conservative),
        ] {
            let runs = cell(factor);
            let slices: Vec<&[f64]> = runs.iter().map(Vec::as_slice).collect();
            let pooled = NeesSummary::pooled(&slices).expect("runs");
            assert_eq!(pooled.verdict(), verdict, "{factor}: {pooled:?}");
        }
    }
}
