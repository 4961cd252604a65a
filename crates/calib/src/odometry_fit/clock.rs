//! Coarse clock alignment of a truth on its own clock: the shift of the truth's speed
//! profile against the odometry's that makes them agree, over every shift at which the
//! two time ranges overlap (a receiver's clock may be hours from the log's boot time).
//!
//! Both speeds are taken over bins of `dt` (chords of the truth's samples inside a bin,
//! the nominal odometry's path length over it), so that the truth's noise (5 mm at
//! 10 Hz is 0.07 m/s over one sample interval) and a GPS jump weigh little. The score of
//! a shift is the speeds' product summed over the bins both have, over the norm of one
//! side's speeds over those bins and the other's over all its bins (the larger of the
//! two ways round): at most 1, near 1 at the shift where one profile covers the other,
//! and small for a short overlap that only happens to look alike. The coarse maximum
//! (bins of 0.5 s, or longer for very long runs) is refined with bins of 0.1 s; the fit's
//! own search (± 0.5 s) then starts from it.

use super::lm::{self, Problem, GROUPS};
use super::params::Kind;
use super::replay;
use super::replay::{at, Blocks, Trajectory};
use crate::error::{CalibError, Result};
use odocab_model::run::RecordedRun;

/// What the alignment found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ClockAlignment {
    /// Truth clock minus log clock, s.
    pub offset_s: f64,
    /// The score at that offset, in [0, 1].
    pub score: f64,
    /// Distance both the truth and the odometry travel in the bins they share at that
    /// offset (the smaller of the two speeds summed), m.
    pub common_m: f64,
}

/// The truth's speed over bins of `dt` from its first sample: for each bin, the chord
/// from the last sample at or before its start to the first at or after its end, over
/// their interval (at most `dt + max_gap_s`), capped at `cap`: (start, end, m/s).
fn truth_speeds(run: &RecordedRun, dt: f64, max_gap_s: f64, cap: f64) -> Vec<(f64, f64, f64)> {
    let finite: Vec<_> = run
        .truth
        .iter()
        .filter(|p| p.x_m.is_finite() && p.y_m.is_finite() && p.time_s.is_finite())
        .collect();
    let (Some(first), Some(last)) = (finite.first(), finite.last()) else {
        return Vec::new();
    };
    let t0 = first.time_s;
    let n = ((last.time_s - t0) / dt).floor() as usize;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (start, end) = (t0 + i as f64 * dt, t0 + (i + 1) as f64 * dt);
        let after = finite.partition_point(|p| p.time_s <= start);
        let a = finite[after.saturating_sub(1)];
        let k = finite.partition_point(|p| p.time_s < end);
        let Some(b) = finite.get(k) else {
            break;
        };
        let elapsed = b.time_s - a.time_s;
        if elapsed > 0.0 && elapsed <= dt + max_gap_s {
            let v = (b.x_m - a.x_m).hypot(b.y_m - a.y_m) / elapsed;
            out.push((a.time_s, b.time_s, v.min(cap)));
        }
    }
    out
}

/// The odometry's speed over `[t, t + dt]` (log clock), NaN outside the replay.
fn odometry_speed(blocks: &Blocks, traj: &Trajectory, t: f64, dt: f64) -> f64 {
    match (at(blocks, traj, t), at(blocks, traj, t + dt)) {
        (Some((_, a)), Some((_, b))) if dt > 0.0 => (b[0] - a[0]) / dt,
        _ => f64::NAN,
    }
}

/// The odometry's path length on a uniform grid of the log's clock, for the searches'
/// bins × shifts look-ups (4·10⁷ over an hour): one division each, on one contiguous
/// array read in order. Linear between grid points, a step of a 25th of the bins the
/// speeds are taken over: the path's curvature in time (an acceleration of 1 m/s² over
/// a step of 20 ms) moves a speed over 0.5 s by 0.1 mm/s.
struct PathGrid {
    t0: f64,
    t1: f64,
    per_s: f64,
    path: Vec<f64>,
}

impl PathGrid {
    fn new(blocks: &Blocks, traj: &Trajectory, bin_s: f64) -> PathGrid {
        let (t0, t1) = match (blocks.t.first(), blocks.t.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            _ => {
                return PathGrid {
                    t0: 0.0,
                    t1: -1.0,
                    per_s: 0.0,
                    path: Vec::new(),
                }
            }
        };
        let n = ((t1 - t0) / (bin_s / 25.0)).ceil().max(1.0) as usize;
        let per_s = n as f64 / (t1 - t0);
        let path = (0..=n)
            .map(|k| {
                let time = (t0 + k as f64 / per_s).min(t1);
                at(blocks, traj, time).map_or(f64::NAN, |(_, c)| c[0])
            })
            .collect();
        PathGrid {
            t0,
            t1,
            per_s,
            path,
        }
    }

    /// The path at `time`; NaN outside the replay.
    fn at(&self, time: f64) -> f64 {
        if !(time >= self.t0 && time <= self.t1) {
            return f64::NAN;
        }
        let x = (time - self.t0) * self.per_s;
        let k = (x.floor() as usize).min(self.path.len() - 2);
        let f = x - k as f64;
        self.path[k] + f * (self.path[k + 1] - self.path[k])
    }

    /// The speed over `[t, t + dt]`; NaN outside the replay.
    fn speed(&self, t: f64, dt: f64) -> f64 {
        if dt > 0.0 {
            (self.at(t + dt) - self.at(t)) / dt
        } else {
            f64::NAN
        }
    }
}

/// Score and common distance of the shift `tau`: the truth's segments against the
/// odometry over the same intervals shifted to the log's clock.
fn score(truth: &[(f64, f64, f64)], grid: &PathGrid, odometry_norm2: f64, tau: f64) -> (f64, f64) {
    let truth_norm2: f64 = truth.iter().map(|s| s.2 * s.2).sum();
    let (mut c, mut nt, mut no, mut common) = (0.0, 0.0, 0.0, 0.0);
    for &(ta, tb, vt) in truth {
        let vo = grid.speed(ta - tau, tb - ta);
        if !vo.is_finite() {
            continue;
        }
        c += vt * vo;
        nt += vt * vt;
        no += vo * vo;
        common += vt.min(vo) * (tb - ta);
    }
    if c <= 0.0 {
        return (0.0, common);
    }
    let s1 = c / (truth_norm2 * no).sqrt();
    let s2 = c / (nt * odometry_norm2).sqrt();
    (s1.max(s2), common)
}

/// The truth's clock offset of `run` (truth clock minus log clock) from its speed
/// profile against the nominal odometry's `traj`; an error when at no offset the truth
/// and the odometry move together over at least `min_common_m`.
pub(crate) fn align_clock(
    run: &RecordedRun,
    blocks: &Blocks,
    traj: &Trajectory,
    max_gap_s: f64,
    min_common_m: f64,
) -> Result<ClockAlignment> {
    let (Some(&log_start), Some(&log_end)) = (blocks.t.first(), blocks.t.last()) else {
        return Err(CalibError::NotEnoughData(format!(
            "{}: no samples to align the truth's clock with",
            run.source
        )));
    };
    let truth_times = || run.truth.iter().map(|p| p.time_s).filter(|t| t.is_finite());
    let truth_start = truth_times().fold(f64::INFINITY, f64::min);
    let truth_end = truth_times().fold(f64::NEG_INFINITY, f64::max);
    if truth_end <= truth_start {
        return Err(CalibError::NotEnoughData(format!(
            "{}: the truth has no time span to align",
            run.source
        )));
    }
    // Shifts at which the ranges overlap: τ from truth_start − log_end to
    // truth_end − log_start.
    let (lo, hi) = (truth_start - log_end, truth_end - log_start);
    let (truth_len, log_len) = (truth_end - truth_start, log_end - log_start);
    // Bins of 0.5 s, longer when (bins × shifts) would pass 2·10⁷.
    let coarse = 0.5f64.max((truth_len * (hi - lo) / 2e7).sqrt());
    let odometry_max = (0..=(log_len / coarse) as usize)
        .map(|i| odometry_speed(blocks, traj, log_start + i as f64 * coarse, coarse))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let cap = 1.5 * odometry_max + 0.5;
    // The shifts scored on all cores, the first best kept (what a scan keeps).
    let search = |dt: f64, from: f64, to: f64, step: f64| -> Result<ClockAlignment> {
        let truth = truth_speeds(run, dt, max_gap_s, cap);
        let norm2 = odometry_norm2(blocks, traj, dt);
        let grid = PathGrid::new(blocks, traj, dt);
        let n = ((to - from) / step).ceil().max(0.0) as usize;
        let taus: Vec<f64> = (0..=n).map(|k| from + k as f64 * step).collect();
        let scores = lm::par_map(&taus, |&tau| score(&truth, &grid, norm2, tau))?;
        let mut best = ClockAlignment {
            offset_s: from,
            score: f64::NEG_INFINITY,
            common_m: 0.0,
        };
        for (tau, (s, common)) in taus.into_iter().zip(scores) {
            if s > best.score {
                best = ClockAlignment {
                    offset_s: tau,
                    score: s,
                    common_m: common,
                };
            }
        }
        Ok(best)
    };
    let first = search(coarse, lo, hi, coarse / 2.0)?;
    let fine = 0.1f64.min(coarse);
    let refined = search(
        fine,
        first.offset_s - coarse,
        first.offset_s + coarse,
        fine / 5.0,
    )?;
    if refined.common_m.is_nan() || refined.common_m < min_common_m {
        return Err(CalibError::NotEnoughData(format!(
            "{}: the truth never moves with the log: at its best clock offset ({:.2} s, truth \
             clock minus log clock, over every offset at which the truth's {:.0} s overlap \
             the log's {:.0} s) they move together over {:.1} m only (at least {:.1} m needed)",
            run.source,
            refined.offset_s,
            truth_len,
            log_len,
            refined.common_m.max(0.0),
            min_common_m
        )));
    }
    Ok(refined)
}

/// Σ v² of the odometry's speeds in bins of `dt` over the whole log.
fn odometry_norm2(blocks: &Blocks, traj: &Trajectory, dt: f64) -> f64 {
    let (Some(&start), Some(&end)) = (blocks.t.first(), blocks.t.last()) else {
        return 0.0;
    };
    (0..=((end - start) / dt) as usize)
        .map(|i| odometry_speed(blocks, traj, start + i as f64 * dt, dt))
        .filter(|v| v.is_finite())
        .map(|v| v * v)
        .sum()
}

/// The clock-offset search's grids, coarse to fine, each around the last one's best:
/// (half-width, step), s. A shift τ − τ* moves every window's ends by their speeds
/// times it, so each window's residual, and the cost, grows with |τ − τ*| on either
/// side: 50 ms steps find the basin that 10 ms steps over the same ± 0.5 s would, in
/// 53 evaluations instead of 122.
const SEARCH_GRIDS: [(f64, f64); 3] = [(0.5, 0.05), (0.05, 0.01), (0.01, 0.001)];

/// Each free clock offset set to the minimum over the grids [`SEARCH_GRIDS`] (nominal
/// ± 0.5 s, down to 1 ms steps) of the Cauchy cost Σ ln(1 + (r/σ_g)²) of its run's
/// windows, the other parameters as in `values`.
pub(super) fn search_time_offsets(
    problem: &Problem,
    values: &mut [f64],
    free: &[usize],
    trajs: &[Trajectory],
    scales: &lm::Scales,
) -> Result<()> {
    for &j in free {
        let Kind::TimeOffset(run) = problem.layout.params[j].kind else {
            continue;
        };
        let windows: Vec<&super::window::Window> =
            problem.windows.iter().filter(|w| w.run == run).collect();
        let cost = |values: &[f64]| -> f64 {
            let Ok(model) = problem.model(values) else {
                return f64::INFINITY;
            };
            let mut residuals = replay::RunResiduals::new(
                &problem.runs[run],
                &problem.blocks[run],
                &trajs[run],
                model.time_offsets.get(run).copied().unwrap_or(0.0),
            );
            windows
                .iter()
                .map(|w| {
                    residuals.of(w, model.tracker).map_or(0.0, |r| {
                        (0..GROUPS)
                            .map(|g| (r[g] / scales[w.level][g]).powi(2).ln_1p())
                            .sum::<f64>()
                    })
                })
                .sum()
        };
        let at = |tau: &f64| {
            let mut v = values.to_vec();
            v[j] = *tau;
            cost(&v)
        };
        let mut best = (at(&values[j]), values[j]);
        for (half, step) in SEARCH_GRIDS {
            let centre = best.1;
            let n = (half / step).round() as i32;
            let taus: Vec<f64> = (-n..=n).map(|i| centre + f64::from(i) * step).collect();
            for (c, tau) in lm::par_map(&taus, at)?.into_iter().zip(taus) {
                if c < best.0 {
                    best = (c, tau);
                }
            }
        }
        values[j] = best.1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::odometry_fit::params::Model;
    use crate::odometry_fit::replay::replay;
    use odocab_model::run::{RunSample, RunSignals, TruthSample, WheelSignal};
    use odocab_model::Vehicle;

    /// A straight run on the rear counts at 100 Hz over 60 s: starts, stops, starts
    /// again at another speed; its truth at 10 Hz on a clock `offset` s ahead, `moving`
    /// or standing where it started.
    fn run(offset: f64, moving: bool) -> (Vehicle, RecordedRun) {
        let v = Vehicle::cycab();
        let cpr = 4096.0;
        let mut signals = RunSignals::default();
        for i in [3, 4] {
            signals.wheels[i] = Some(WheelSignal::Counts {
                counts_per_rev: cpr,
            });
        }
        // Distance at t: 1 m/s over 5–20 s, 2 m/s over 30–40 s.
        let x = |t: f64| (t.clamp(5.0, 20.0) - 5.0) + 2.0 * (t.clamp(30.0, 40.0) - 30.0);
        let samples = (0..=6000)
            .map(|k| {
                let t = f64::from(k) * 0.01;
                let mut s = RunSample::empty(t);
                let counts = (x(t) / 0.2 / std::f64::consts::TAU * cpr).floor();
                s.wheels[3] = counts;
                s.wheels[4] = counts;
                s
            })
            .collect();
        let truth = (0..600)
            .map(|k| f64::from(k) * 0.1)
            .map(|t| TruthSample {
                time_s: t + offset,
                x_m: if moving { x(t) } else { 0.0 },
                y_m: 0.0,
                theta_rad: f64::NAN,
            })
            .collect();
        let run = RecordedRun {
            source: "lab".into(),
            signals,
            samples,
            truth,
            truth_has_heading: false,
        };
        (v, run)
    }

    fn aligned(offset: f64, moving: bool) -> Result<ClockAlignment> {
        let (v, run) = run(offset, moving);
        let blocks = Blocks::new(&run, &v, 0.02).expect("blocks");
        let model = Model {
            vehicle: v,
            steer: odocab_filter::SteerCalibration::IDENTITY,
            tracker: [0.0; 3],
            time_offsets: vec![0.0],
        };
        let mut traj = Trajectory::default();
        replay(&model, &blocks, &mut traj);
        align_clock(&run, &blocks, &traj, 1.0, 6.0)
    }

    #[test]
    fn the_speed_profiles_give_the_clock_offset_from_any_distance() {
        for offset in [0.0, 5.08, -17.3, 3700.0] {
            let found = aligned(offset, true).expect("aligned");
            assert!(
                (found.offset_s - offset).abs() < 0.05 && found.score > 0.95,
                "{offset}: {found:?}"
            );
        }
    }

    #[test]
    fn a_truth_that_stands_still_is_refused() {
        let err = aligned(100.0, false).expect_err("refused").to_string();
        assert!(err.contains("never moves with the log"), "{err}");
    }
}
