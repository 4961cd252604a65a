//! Trajectory metrics of one run, sampled along it: ATE (RMS position error over the
//! run, as it is: a start put down by hand is part of it), the same after the rigid
//! motion that best lays the estimate on the truth (evo's `--align`), RPE per distance
//! (the error of the estimated motion over each stretch of true path of
//! [`RPE_DISTANCE_M`], RMS: its translation as a percentage of the stretch, its rotation
//! in degrees) and the NEES of (x, y, θ) against the estimator's own covariance.

use odocab_filter::Estimate;
use odocab_model::Pose2;

/// Length of true path over which RPE compares relative motions, m.
pub const RPE_DISTANCE_M: f64 = 5.0;
/// Samples before this time are left out of the NEES (the covariance starts at zero).
pub const NEES_FROM_S: f64 = 1.0;

#[derive(Clone, Copy, Debug)]
struct Sample {
    time_s: f64,
    distance_m: f64,
    truth: Pose2,
    estimate: Pose2,
}

/// The samples of one estimator in one run and the NEES accumulated on them.
#[derive(Clone, Debug, Default)]
pub struct Track {
    samples: Vec<Sample>,
    nees_sum: f64,
    nees_count: usize,
    /// Σ ln NEES over the same samples (`crate::pooled`, the log test).
    log_nees_sum: f64,
}

/// One run's metrics for one estimator.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunMetrics {
    /// RMS position error over the run, m.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub ate_m: f64,
    /// RMS position error after the rigid alignment (rotation and translation, no
    /// scale) that minimizes it, m: what is left once the start's error is forgiven.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub ate_aligned_m: f64,
    /// RMS translation error of the motion over each [`RPE_DISTANCE_M`] of true path, %
    /// of that distance; NaN for a run shorter than that.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub rpe_pct: f64,
    /// RMS rotation error of the same motions, °; NaN for a run shorter than that.
    #[serde(with = "crate::run_serde::nan_as_null")]
    pub rpe_deg: f64,
    /// Mean NEES of (x, y, θ) over the run; `None` without covariance.
    pub nees: Option<f64>,
    /// Mean of ln NEES over the same samples (`crate::pooled::LOG_NEES_EXPECTED` for a
    /// consistent filter); `None` without covariance or from a run recorded before it.
    #[serde(default)]
    pub log_nees: Option<f64>,
}

/// The NEES of `estimate` against `truth`, if it has a positive-definite covariance.
pub fn nees(estimate: &Estimate, truth: Pose2) -> Option<f64> {
    let p = estimate.covariance?;
    let e = estimate.pose.error_to(truth);
    let v = nalgebra::Vector3::new(e.x, e.y, e.theta);
    let chol = p.cholesky()?;
    Some(v.dot(&chol.solve(&v)))
}

/// The pose of `b` seen from `a`.
fn relative(a: Pose2, b: Pose2) -> Pose2 {
    let (s, c) = a.theta.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    Pose2::new(c * dx + s * dy, -s * dx + c * dy, b.theta - a.theta)
}

impl Track {
    /// A track with room for `samples` samples (no reallocation while recording).
    pub fn with_capacity(samples: usize) -> Track {
        Track {
            samples: Vec::with_capacity(samples),
            ..Track::default()
        }
    }

    /// Records one sample at `time_s`, `distance_m` along the true path.
    pub fn record(&mut self, time_s: f64, distance_m: f64, truth: Pose2, estimate: &Estimate) {
        self.samples.push(Sample {
            time_s,
            distance_m,
            truth,
            estimate: estimate.pose,
        });
        if time_s >= NEES_FROM_S {
            if let Some(n) = nees(estimate, truth) {
                self.nees_sum += n;
                self.nees_count += 1;
                // An error of exactly zero: ln of the smallest positive NEES, not −∞.
                self.log_nees_sum += n.max(f64::MIN_POSITIVE).ln();
            }
        }
    }

    /// The sampled estimates as (time s, pose), for a trajectory file.
    pub fn estimates(&self) -> impl Iterator<Item = (f64, Pose2)> + '_ {
        self.samples.iter().map(|s| (s.time_s, s.estimate))
    }

    /// The run's metrics.
    pub fn metrics(&self) -> RunMetrics {
        let n = self.samples.len().max(1) as f64;
        let ate = (self
            .samples
            .iter()
            .map(|s| {
                let e = s.estimate.error_to(s.truth);
                e.x * e.x + e.y * e.y
            })
            .sum::<f64>()
            / n)
            .sqrt();
        let aligned = odocab_model::rigid_alignment(
            self.samples
                .iter()
                .map(|s| ([s.estimate.x, s.estimate.y], [s.truth.x, s.truth.y])),
        );
        let ate_aligned = aligned.map_or(f64::NAN, |motion| {
            let sq: f64 = self
                .samples
                .iter()
                .map(|s| {
                    let p = motion.apply([s.estimate.x, s.estimate.y]);
                    (p[0] - s.truth.x).powi(2) + (p[1] - s.truth.y).powi(2)
                })
                .sum();
            (sq / n).sqrt()
        });
        let (mut sq, mut sq_rot, mut count, mut j) = (0.0, 0.0, 0usize, 0usize);
        for (i, a) in self.samples.iter().enumerate() {
            j = j.max(i);
            while j < self.samples.len()
                && self.samples[j].distance_m < a.distance_m + RPE_DISTANCE_M
            {
                j += 1;
            }
            let Some(b) = self.samples.get(j) else { break };
            let t = relative(a.truth, b.truth);
            let e = relative(a.estimate, b.estimate);
            sq += (e.x - t.x).powi(2) + (e.y - t.y).powi(2);
            sq_rot += odocab_model::wrap_angle(e.theta - t.theta).powi(2);
            count += 1;
        }
        let rms = |sum: f64| {
            if count > 0 {
                (sum / count as f64).sqrt()
            } else {
                f64::NAN
            }
        };
        RunMetrics {
            ate_m: ate,
            ate_aligned_m: ate_aligned,
            rpe_pct: 100.0 * rms(sq) / RPE_DISTANCE_M,
            rpe_deg: rms(sq_rot).to_degrees(),
            nees: (self.nees_count > 0).then(|| self.nees_sum / self.nees_count as f64),
            log_nees: (self.nees_count > 0).then(|| self.log_nees_sum / self.nees_count as f64),
        }
    }
}

/// How far a filter's covariance may be from its errors' before the NEES test calls it
/// inconsistent: a factor 1.25 (its σ within ±12 %), in either direction.
pub const NEES_TOLERANCE: f64 = 1.25;
/// The NEES a consistent filter of (x, y, θ) has on average: the error's dimension.
pub const NEES_EXPECTED: f64 = 3.0;

/// What the NEES test found (`docs/estimation.md`, "Consistency").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The expected NEES may lie within [`NEES_TOLERANCE`] of 3.
    Consistent,
    /// The expected NEES is above 3 × [`NEES_TOLERANCE`] with 95 % confidence: the
    /// filter claims to know more than it does.
    Overconfident,
    /// The expected NEES is below 3 / [`NEES_TOLERANCE`] with 95 % confidence: it
    /// claims to know less than it does (safe, but it wastes its measurements).
    Conservative,
}

/// The NEES of one estimator over runs, and the test of its consistency.
///
/// Each run's time average of the NEES is one value; the runs are independent, so the
/// expected NEES has the 95 % confidence interval mean ± t₀.₉₇₅(R − 1)·s/√R from their
/// empirical spread s (Student's t). A run's samples are correlated in time, so its
/// average is neither one χ²₃ draw (spread √6 = 2.45, the bounds this replaces, far too
/// wide) nor 3·T independent ones: the empirical spread is what the runs really show.
/// The verdict compares the interval with the tolerance band 3 ×/÷ [`NEES_TOLERANCE`].
/// A single run has no spread: its interval is the χ²₃ one of the single draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeesSummary {
    /// Mean over runs.
    pub mean: f64,
    /// Lower end of the expected NEES's 95 % confidence interval.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
    /// Standard deviation of the per-run averages (NaN for one run).
    pub spread: f64,
}

impl NeesSummary {
    /// The summary of per-run mean NEES values (`None` if there are none).
    pub fn of(per_run: &[f64]) -> Option<NeesSummary> {
        let r = per_run.len();
        if r == 0 {
            return None;
        }
        let mean = per_run.iter().sum::<f64>() / r as f64;
        if r == 1 {
            // The value is (c/3)·χ²₃ for an expected NEES c.
            let lower = 3.0 * mean / odocab_filter::chi_square_quantile(3, 0.975).ok()?;
            let upper = 3.0 * mean / odocab_filter::chi_square_quantile(3, 0.025).ok()?;
            return Some(NeesSummary {
                mean,
                lower,
                upper,
                spread: f64::NAN,
            });
        }
        let var = per_run.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (r - 1) as f64;
        let half = student_t_975(r - 1) * (var / r as f64).sqrt();
        Some(NeesSummary {
            mean,
            lower: mean - half,
            upper: mean + half,
            spread: var.sqrt(),
        })
    }

    /// The test's verdict.
    pub fn verdict(&self) -> Verdict {
        if self.lower > NEES_EXPECTED * NEES_TOLERANCE {
            Verdict::Overconfident
        } else if self.upper < NEES_EXPECTED / NEES_TOLERANCE {
            Verdict::Conservative
        } else {
            Verdict::Consistent
        }
    }

    /// Whether the verdict is [`Verdict::Consistent`].
    pub fn consistent(&self) -> bool {
        self.verdict() == Verdict::Consistent
    }
}

/// Student's t quantile at 0.975 for `dof` degrees of freedom: the table's values to 9,
/// the Cornish–Fisher expansion about the normal's 1.959964 beyond (within 1.3e-5 of
/// the tables from 10 on).
pub fn student_t_975(dof: usize) -> f64 {
    const TABLE: [f64; 9] = [
        12.706_205, 4.302_653, 3.182_446, 2.776_445, 2.570_582, 2.446_912, 2.364_624, 2.306_004,
        2.262_157,
    ];
    match dof {
        0 => f64::NAN,
        1..=9 => TABLE[dof - 1],
        _ => {
            let z: f64 = 1.959_963_985;
            let n = dof as f64;
            let (z3, z5, z7, z9) = (z.powi(3), z.powi(5), z.powi(7), z.powi(9));
            z + (z3 + z) / (4.0 * n)
                + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
                + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n.powi(3))
                + (79.0 * z9 + 776.0 * z7 + 1482.0 * z5 - 1920.0 * z3 - 945.0 * z)
                    / (92160.0 * n.powi(4))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use odocab_model::Time;

    fn est(pose: Pose2, var: f64) -> Estimate {
        Estimate {
            time: Time::ZERO,
            pose,
            covariance: Some(Matrix3::identity() * var),
        }
    }

    #[test]
    fn a_constant_offset_gives_its_ate_and_no_rpe() {
        let mut t = Track::default();
        for i in 0..100 {
            let truth = Pose2::new(i as f64 * 0.1, 0.0, 0.0);
            let e = est(Pose2::new(truth.x, 0.3, 0.0), 0.09);
            t.record(i as f64, truth.x, truth, &e);
        }
        let m = t.metrics();
        assert!((m.ate_m - 0.3).abs() < 1e-12);
        // A constant offset is a rigid motion: the alignment removes it.
        assert!(m.ate_aligned_m < 1e-9, "{}", m.ate_aligned_m);
        assert!(m.rpe_pct.abs() < 1e-9);
        assert!(m.rpe_deg.abs() < 1e-9);
        // (0.3² + 0.3²·0 ...) / 0.09 = 1 for y only.
        assert!((m.nees.expect("covariance") - 1.0).abs() < 1e-9);
        // Every sample's NEES is 1: its log 0.
        assert!(m.log_nees.expect("covariance").abs() < 1e-9);
    }

    #[test]
    fn a_turned_start_is_forgiven_by_the_alignment_and_a_heading_drift_is_not() {
        // A circle of radius 10 m, the estimate rotated 5° about the start and shifted.
        let motion = Pose2::new(0.2, -0.1, 5f64.to_radians());
        let mut turned = Track::default();
        let mut drifting = Track::default();
        for i in 0..=360 {
            let a = f64::from(i).to_radians();
            let truth = Pose2::new(10.0 * a.sin(), 10.0 * (1.0 - a.cos()), a);
            let [x, y] = motion.apply([truth.x, truth.y]);
            turned.record(
                0.0,
                10.0 * a,
                truth,
                &est(Pose2::new(x, y, a + motion.theta), 1.0),
            );
            // A heading that drifts 1° per 10 m of path: 0.5° per 5 m.
            let drift = (0.1 * 10.0 * a).to_radians();
            drifting.record(
                0.0,
                10.0 * a,
                truth,
                &est(Pose2::new(truth.x, truth.y, a + drift), 1.0),
            );
        }
        let m = turned.metrics();
        assert!(m.ate_m > 0.5, "{}", m.ate_m);
        assert!(m.ate_aligned_m < 1e-9, "{}", m.ate_aligned_m);
        assert!(m.rpe_deg < 1e-9, "{}", m.rpe_deg);
        let d = drifting.metrics();
        assert!((d.rpe_deg - 0.5).abs() < 0.01, "{}", d.rpe_deg);
    }

    #[test]
    fn a_scale_error_shows_in_rpe() {
        let mut t = Track::default();
        for i in 0..200 {
            let truth = Pose2::new(i as f64 * 0.1, 0.0, 0.0);
            t.record(
                i as f64,
                truth.x,
                truth,
                &est(Pose2::new(truth.x * 1.01, 0.0, 0.0), 1.0),
            );
        }
        assert!((t.metrics().rpe_pct - 1.0).abs() < 0.05);
    }

    #[test]
    fn student_t_matches_the_tables() {
        // Fisher and Yates' table, two-sided 95 % (the expansion's range).
        for (dof, t) in [
            (10, 2.228_139),
            (15, 2.131_450),
            (19, 2.093_024),
            (29, 2.045_230),
            (49, 2.009_575),
            (1000, 1.962_339),
        ] {
            let got = student_t_975(dof);
            assert!((got - t).abs() < 2e-5, "{dof}: {got} vs {t}");
        }
        assert_eq!(student_t_975(4), 2.776_445);
        assert!(student_t_975(0).is_nan());
    }

    #[test]
    fn the_interval_follows_the_runs_spread() {
        // Mean 3, s = 1 over 20 runs: 3 ± 2.093/√20 = 3 ± 0.468.
        let runs: Vec<f64> = (0..20)
            .map(|i| if i % 2 == 0 { 2.0 } else { 4.0 } * 1.0)
            .collect();
        let s = NeesSummary::of(&runs).expect("runs");
        let sd = (20.0f64 / 19.0).sqrt();
        assert!((s.spread - sd).abs() < 1e-12, "{s:?}");
        let half = 2.093_024 * sd / 20f64.sqrt();
        assert!((s.upper - 3.0 - half).abs() < 1e-3 && (3.0 - s.lower - half).abs() < 1e-3);
        assert_eq!(s.verdict(), Verdict::Consistent);
        assert_eq!(NeesSummary::of(&[]), None);
    }

    #[test]
    fn the_verdict_needs_the_interval_outside_the_tolerance() {
        let at = |mean: f64, spread: f64| {
            let runs: Vec<f64> = (0..20)
                .map(|i| mean + if i % 2 == 0 { -spread } else { spread })
                .collect();
            NeesSummary::of(&runs).expect("runs").verdict()
        };
        // 3.75 is the band's top: 4.0 ± 0.24 lies above it, 4.0 ± 1.2 does not.
        assert_eq!(at(4.0, 0.5), Verdict::Overconfident);
        assert_eq!(at(4.0, 2.5), Verdict::Consistent);
        assert_eq!(at(2.0, 0.3), Verdict::Conservative);
        assert_eq!(at(3.3, 0.3), Verdict::Consistent);
        // One run: the value is (c/3)·χ²₃, so c lies within 0.32 to 13.9 times it.
        assert_eq!(
            NeesSummary::of(&[3.0]).expect("run").verdict(),
            Verdict::Consistent
        );
        assert_eq!(
            NeesSummary::of(&[40.0]).expect("run").verdict(),
            Verdict::Overconfident
        );
    }

    #[test]
    fn nan_is_written_as_null_and_read_back() {
        let short = RunMetrics {
            ate_m: 0.1,
            ate_aligned_m: 0.05,
            rpe_pct: f64::NAN,
            rpe_deg: f64::NAN,
            nees: None,
            log_nees: None,
        };
        let text = serde_json::to_string(&short).expect("serializes");
        assert!(text.contains("\"rpe_pct\":null"), "{text}");
        let back: RunMetrics = serde_json::from_str(&text).expect("parses");
        assert!(back.rpe_pct.is_nan() && back.rpe_deg.is_nan());
        assert_eq!(
            (back.ate_m, back.ate_aligned_m, back.nees),
            (0.1, 0.05, None)
        );
    }
}
