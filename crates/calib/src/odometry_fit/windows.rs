//! The windows the relative motions are compared over: a geometric ladder of path
//! lengths L₀·2ᵏ, from a few metres up to the whole run, contiguous within one length.
//!
//! A window needs the truth at its two ends only (and, without the truth's heading, at a
//! middle sample for the chord): a gap of the truth inside it is fine. The ends are
//! nodes laid every L₀/2 of the nominal odometry's path at truth samples, shared by all
//! the lengths, so that a bad truth sample (a GPS jump) is seen by the shortest windows
//! on both sides of it and the longer ones ending there can be discounted (`lm`'s end
//! trust). At one length a window whose path exceeds twice that length (the truth was
//! lost over more path than the length) is left to the longer lengths: no time limit on
//! a gap, the path the odometry travels unobserved decides which lengths bridge it.

use super::lm::median;
use super::replay::{at, Blocks, Trajectory};
use super::window::{truth_motion, Window, MAX_LEVELS};
use odocab_model::run::RecordedRun;

/// The windows of one run over every length of the ladder from `base_m`, cut on the
/// nominal trajectory's path length at the truth's samples (shifted by the nominal time
/// offset `tau`), in order of length then time. Without a heading a window's first
/// half's chord must be at least a quarter of its length or twice the shortest length
/// (a direction to measure the second half in; a long window of a winding drive has a
/// short chord, which its length's robust scale allows for).
pub(crate) fn ladder(
    run_index: usize,
    run: &RecordedRun,
    blocks: &Blocks,
    nominal: &Trajectory,
    tau: f64,
    base_m: f64,
) -> Vec<Window> {
    let truth = &run.truth;
    let s: Vec<f64> = truth
        .iter()
        .map(|p| {
            if p.x_m.is_finite() && p.y_m.is_finite() {
                at(blocks, nominal, p.time_s - tau).map_or(f64::NAN, |(_, c)| c[0])
            } else {
                f64::NAN
            }
        })
        .collect();
    // Nodes: the first truth sample at or beyond every L₀/2 of path.
    let mut nodes: Vec<usize> = Vec::new();
    for (i, &si) in s.iter().enumerate() {
        if !si.is_finite() {
            continue;
        }
        match nodes.last() {
            Some(&last) if si - s[last] < base_m / 2.0 => {}
            _ => nodes.push(i),
        }
    }
    let Some((&first, &last)) = nodes.first().zip(nodes.last()) else {
        return Vec::new();
    };
    let total = s[last] - s[first];
    let mut out = Vec::new();
    for level in 0..MAX_LEVELS {
        let length = base_m * f64::from(1u32 << level);
        if length > total {
            break;
        }
        let mut p = 0;
        while p + 1 < nodes.len() {
            let Some(q) = (p + 1..nodes.len()).find(|&q| s[nodes[q]] - s[nodes[p]] >= length)
            else {
                break;
            };
            let (a, b) = (nodes[p], nodes[q]);
            let span = s[b] - s[a];
            // The middle: the node nearest half the window's path.
            let m = (p + 1..q)
                .map(|k| nodes[k])
                .min_by(|&x, &y| {
                    let h = s[a] + span / 2.0;
                    (s[x] - h).abs().total_cmp(&(s[y] - h).abs())
                })
                .unwrap_or(b);
            let chord_ok = run.truth_has_heading
                || (m != b
                    && (truth[m].x_m - truth[a].x_m).hypot(truth[m].y_m - truth[a].y_m)
                        >= (length / 4.0).min(2.0 * base_m));
            if span <= 2.0 * length && chord_ok {
                out.push(Window {
                    run: run_index,
                    level,
                    a,
                    m,
                    b,
                    truth: truth_motion(run, a, m, b),
                });
            }
            p = q;
        }
    }
    out
}

/// The ladder's shortest length: `longest` (the settings' 3 m, or 10 m without a
/// heading) halved, at most four times, while it still spans four truth samples'
/// worth of the nominal odometry's path (the median path between two samples over
/// every run): dense truth (motion capture) is compared over shorter windows, where it
/// sees the steering's nonlinearity and a tracked point's offset turn by turn.
pub(crate) fn shortest(spacings: &[f64], longest: f64) -> f64 {
    let mut v: Vec<f64> = spacings.iter().copied().filter(|s| s.is_finite()).collect();
    if v.is_empty() {
        return longest;
    }
    let spacing = median(&mut v);
    let mut base = longest;
    for _ in 0..4 {
        if base / 2.0 < 4.0 * spacing {
            break;
        }
        base /= 2.0;
    }
    base
}

/// The nominal odometry's path between consecutive truth samples of a run, where it
/// moves (samples where it stands still say nothing of the truth's density in path).
pub(crate) fn spacings(
    run: &RecordedRun,
    blocks: &Blocks,
    nominal: &Trajectory,
    tau: f64,
) -> Vec<f64> {
    let s: Vec<f64> = run
        .truth
        .iter()
        .filter_map(|p| at(blocks, nominal, p.time_s - tau).map(|(_, c)| c[0]))
        .collect();
    s.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 1e-6)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::replay::tests::{model, straight};
    use super::super::replay::{replay, window_residuals};
    use super::super::window::levels;
    use super::*;

    #[test]
    fn the_ladder_doubles_up_to_the_run_and_bridges_a_gap_only_at_longer_lengths() {
        // 20 m straight at 1 m/s, truth at 10 Hz with nothing from 10 s to 12 s.
        let (v, run) = straight();
        let blocks = Blocks::new(&run, &v, 0.02).expect("blocks");
        let mut traj = Trajectory::default();
        replay(&model(&v), &blocks, &mut traj);
        let w = ladder(0, &run, &blocks, &traj, 0.0, 1.0);
        // Lengths 1, 2, 4, 8, 16 m fit in 20 m; 32 m does not.
        assert_eq!(levels(&w), 5);
        for w in &w {
            let (ta, tb) = (run.truth[w.a].time_s, run.truth[w.b].time_s);
            let length = f64::from(1u32 << w.level);
            // The 2 m gap is bridged only by windows of 2 m and more.
            if ta < 10.0 && tb > 10.0 {
                assert!(w.level >= 1, "a 1 m window spans the gap: {ta}..{tb}");
            }
            assert!(tb - ta >= length - 1e-3 && tb - ta <= 2.0 * length + 1e-3);
            let r = window_residuals(&run, &blocks, &traj, &model(&v), w).expect("inside");
            assert!(r.iter().all(|x| x.abs() < 2e-3), "{r:?}");
        }
        // Contiguous within a length.
        let ones: Vec<&Window> = w.iter().filter(|w| w.level == 0).collect();
        assert!(ones.windows(2).all(|p| p[0].b <= p[1].a));
        // 20 m less the 2 m without truth and the window dropped across it.
        assert!(ones.len() >= 16, "{}", ones.len());
    }
}
