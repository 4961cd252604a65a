//! Whether the serving process grows: its resident memory and its threads after the
//! warm-up (docs/testing.md, "The soak", says why these targets).
//!
//! RSS is not compared with its value at the warm-up's end: bounded buffers and the
//! allocator's arenas reach their high-water mark later, in swings, so that test fails
//! a bounded process and passes a leak slower than its margin per run. Instead a leak
//! must show as the second half's peak above the first half's, and as a steady slope
//! over the second half.

use serde::Serialize;

/// The second half's RSS peak may exceed the first half's by this fraction.
pub const RSS_PEAK_GROWTH: f64 = 0.05;
/// The least-squares slope of RSS over the second half may reach this, MiB an hour:
/// what grows by design, the recording's MCAP index (a chunk index a second, kept
/// for the summary at the end: about 1 MiB an hour), with room for page noise.
pub const RSS_SLOPE_LIMIT_MIB_H: f64 = 8.0;
/// A slope over a shorter second half is reported, not judged: one allocator step of
/// a MiB in a minute is 60 MiB an hour.
pub const SLOPE_MIN_WINDOW_S: f64 = 300.0;

/// The RSS figures after the warm-up, KiB.
#[derive(Clone, Debug, Serialize)]
pub struct Rss {
    /// At the first sample after the warm-up (the old target's base).
    pub base_kib: u64,
    /// The first half's peak, and the second half's.
    pub first_peak_kib: u64,
    /// See `first_peak_kib`.
    pub second_peak_kib: u64,
    /// The least-squares slope over the second half, MiB an hour.
    pub slope_mib_h: f64,
    /// The second half's span, s.
    pub window_s: f64,
    /// At the last sample.
    pub last_kib: u64,
}

impl Rss {
    /// The halves of `points` (time s, RSS KiB) from `warmup_s` on; `None` without
    /// two samples in each half.
    pub fn of(points: &[(f64, u64)], warmup_s: f64) -> Option<Rss> {
        let after: Vec<(f64, u64)> = points.iter().copied().filter(|p| p.0 >= warmup_s).collect();
        let (t0, t1) = (after.first()?.0, after.last()?.0);
        let mid = 0.5 * (t0 + t1);
        // The samples come in time order.
        let (first, second) = after.split_at(after.partition_point(|p| p.0 < mid));
        if first.len() < 2 || second.len() < 2 {
            return None;
        }
        let peak = |h: &[(f64, u64)]| h.iter().map(|p| p.1).max().unwrap_or(0);
        let xy: Vec<(f64, f64)> = second.iter().map(|p| (p.0, p.1 as f64)).collect();
        let kib_per_s = slope(&xy)?;
        Some(Rss {
            base_kib: after[0].1,
            first_peak_kib: peak(first),
            second_peak_kib: peak(second),
            slope_mib_h: kib_per_s * 3600.0 / 1024.0,
            window_s: second[second.len() - 1].0 - second[0].0,
            last_kib: after[after.len() - 1].1,
        })
    }

    /// Whether the second half's peak is within [`RSS_PEAK_GROWTH`] of the first's.
    pub fn peak_holds(&self) -> bool {
        self.second_peak_kib as f64 <= self.first_peak_kib as f64 * (1.0 + RSS_PEAK_GROWTH)
    }

    /// Whether the slope is under [`RSS_SLOPE_LIMIT_MIB_H`]; `None` when the window
    /// is too short to judge one.
    pub fn slope_holds(&self) -> Option<bool> {
        (self.window_s >= SLOPE_MIN_WINDOW_S).then_some(self.slope_mib_h <= RSS_SLOPE_LIMIT_MIB_H)
    }
}

/// The least-squares slope of `y` on `x`; `None` for fewer than two distinct `x`.
pub fn slope(xy: &[(f64, f64)]) -> Option<f64> {
    let n = xy.len() as f64;
    let mx = xy.iter().map(|p| p.0).sum::<f64>() / n;
    let my = xy.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The ids of `pid`'s threads: one absent at the warm-up's end was started since, so
/// a thread made per event shows however briefly it lives, not only as a count.
pub fn thread_ids(pid: u32) -> std::io::Result<std::collections::BTreeSet<u64>> {
    let mut ids = std::collections::BTreeSet::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))? {
        if let Some(id) = task?.file_name().to_str().and_then(|n| n.parse().ok()) {
            ids.insert(id);
        }
    }
    Ok(ids)
}

/// The threads of `pid` by name, as "name ×count" sorted by name.
pub fn thread_names(pid: u32) -> std::io::Result<String> {
    let mut names = std::collections::BTreeMap::<String, usize>::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))? {
        // A thread may end between the listing and the read: not counted.
        if let Ok(comm) = std::fs::read_to_string(task?.path().join("comm")) {
            *names.entry(comm.trim_end().to_string()).or_default() += 1;
        }
    }
    let parts: Vec<String> = names
        .iter()
        .map(|(n, k)| {
            if *k == 1 {
                n.clone()
            } else {
                format!("{n} ×{k}")
            }
        })
        .collect();
    Ok(parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every 10 s from 0 to `end_s`, RSS from `f`.
    fn series(end_s: u32, f: impl Fn(f64) -> f64) -> Vec<(f64, u64)> {
        (0..=end_s / 10)
            .map(|i| f64::from(i * 10))
            .map(|t| (t, f(t) as u64))
            .collect()
    }

    #[test]
    fn the_slope_of_a_line_is_its_own() {
        let xy = [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (4.0, 9.0)];
        assert!((slope(&xy).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(slope(&[(1.0, 1.0), (1.0, 2.0)]), None);
    }

    #[test]
    fn a_leak_of_20_mib_an_hour_fails_both_in_an_hour() {
        let mib_per_s = 20.0 / 3600.0;
        let r = Rss::of(&series(3660, |t| 150e3 + t * mib_per_s * 1024.0), 60.0).unwrap();
        assert!((r.slope_mib_h - 20.0).abs() < 0.1, "{r:?}");
        assert_eq!(r.slope_holds(), Some(false));
        assert!(!r.peak_holds(), "{r:?}");
    }

    #[test]
    fn regular_swings_pass_where_the_old_target_failed() {
        // 140 to 190 MiB and back every 40 s, the first long run's range.
        let swing = |t: f64| {
            if (t as u64 / 20) % 2 == 1 {
                140e3
            } else {
                190e3
            }
        };
        let points = series(960, swing);
        let r = Rss::of(&points, 60.0).unwrap();
        assert!(r.peak_holds(), "{r:?}");
        assert!(r.second_peak_kib as f64 > 1.1 * r.base_kib as f64, "{r:?}");
        // The slope of a 15-minute run's second half is judged, and flat.
        assert!(r.window_s >= SLOPE_MIN_WINDOW_S, "{r:?}");
        assert_eq!(r.slope_holds(), Some(true), "{r:?}");
    }

    #[test]
    fn a_short_run_reports_its_slope_without_judging_it() {
        let r = Rss::of(&series(120, |t| 100e3 + 50.0 * t), 20.0).unwrap();
        assert_eq!(r.slope_holds(), None);
        assert!(r.slope_mib_h > RSS_SLOPE_LIMIT_MIB_H);
        assert!(Rss::of(&series(30, |_| 1.0), 20.0).is_none());
    }

    #[test]
    fn a_thread_started_later_has_a_new_id() {
        let pid = std::process::id();
        let before = thread_ids(pid).unwrap();
        let (started_tx, started) = std::sync::mpsc::channel::<()>();
        let (stop, stop_rx) = std::sync::mpsc::channel::<()>();
        let t = std::thread::Builder::new()
            .name("growth-test".into())
            .spawn(move || {
                // Named by now: std names a thread before running its closure.
                let _ = started_tx.send(());
                let _ = stop_rx.recv();
            })
            .unwrap();
        started.recv().unwrap();
        let during = thread_ids(pid).unwrap();
        let names = thread_names(pid).unwrap();
        drop(stop);
        let _ = t.join();
        assert!(
            during.difference(&before).count() >= 1,
            "{before:?} {during:?}"
        );
        assert!(names.contains("growth-test"), "{names}");
    }
}
