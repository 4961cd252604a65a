//! Summaries over runs: the seed's table (signed end errors) with medians and 95th
//! percentiles.

use crate::end_error::EndError;
use crate::metrics::NeesSummary;
use crate::runner::RunResult;
use crate::stats::{median, Spread};

/// One estimator over all runs.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorSummary {
    /// Its name.
    pub name: &'static str,
    /// Signed medians of x, y (m) and θ (rad) end errors.
    pub end_error: EndError,
    /// End position error, m.
    pub position_m: Spread,
    /// |End heading error|, degrees.
    pub heading_deg: Spread,
    /// ATE, RMS position error over the run, m.
    pub ate_m: Spread,
    /// ATE after the best rigid alignment, m.
    pub ate_aligned_m: Spread,
    /// RPE, RMS translation error per 5 m of path, %.
    pub rpe_pct: Spread,
    /// RPE, RMS rotation error per 5 m of path, °.
    pub rpe_deg: Spread,
    /// Mean NEES over runs with its test; `None` without covariance.
    pub nees: Option<NeesSummary>,
}

/// One scenario over all runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Number of runs.
    pub runs: usize,
    /// Median length of R's true path, m.
    pub distance_m: f64,
    /// Each estimator, in registry order.
    pub estimators: Vec<EstimatorSummary>,
}

/// Summarizes `results` (all from one experiment).
pub fn summarize(results: &[RunResult]) -> Summary {
    let distances: Vec<f64> = results.iter().map(|r| r.distance_m).collect();
    let names: Vec<&'static str> = results
        .first()
        .map(|r| r.end_errors.iter().map(|(n, _)| *n).collect())
        .unwrap_or_default();
    let estimators = names
        .iter()
        .enumerate()
        .map(|(i, &name)| {
            let errors: Vec<EndError> = results.iter().map(|r| r.end_errors[i].1).collect();
            let pick = |f: fn(&EndError) -> f64| errors.iter().map(f).collect::<Vec<f64>>();
            EstimatorSummary {
                name,
                end_error: EndError {
                    x_m: median(&pick(|e| e.x_m)),
                    y_m: median(&pick(|e| e.y_m)),
                    theta_rad: median(&pick(|e| e.theta_rad)),
                },
                position_m: Spread::of(&pick(EndError::position_m)),
                heading_deg: Spread::of(&pick(EndError::heading_deg)),
                ate_m: Spread::of(&metric(results, i, |m| Some(m.ate_m))),
                ate_aligned_m: Spread::of(&metric(results, i, |m| Some(m.ate_aligned_m))),
                rpe_pct: Spread::of(&metric(results, i, |m| Some(m.rpe_pct))),
                rpe_deg: Spread::of(&metric(results, i, |m| Some(m.rpe_deg))),
                nees: NeesSummary::of(&metric(results, i, |m| m.nees)),
            }
        })
        .collect();
    Summary {
        runs: results.len(),
        distance_m: median(&distances),
        estimators,
    }
}

/// One metric of estimator `i` over the runs (runs without it left out).
fn metric(
    results: &[RunResult],
    i: usize,
    f: fn(&crate::metrics::RunMetrics) -> Option<f64>,
) -> Vec<f64> {
    results
        .iter()
        .filter_map(|r| r.metrics.get(i).and_then(f))
        .filter(|v| v.is_finite())
        .collect()
}
