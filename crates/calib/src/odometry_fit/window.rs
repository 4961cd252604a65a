//! One window of the truth, the relative motion the fit compares over it, and the plane
//! rotations that motion is written with: the leaf the ladder (`windows`), the replay's
//! residuals and the fit's weights all build on.

use odocab_model::run::RecordedRun;

/// One window of the truth: samples `a` (start), `m` (middle, for the chord when the
/// truth has no heading) and `b` (end), at ladder step `level` (length L₀·2^level).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Window {
    pub run: usize,
    pub level: usize,
    pub a: usize,
    pub m: usize,
    pub b: usize,
    /// The truth's own motion over it, in the residuals' terms ([`truth_motion`]).
    pub truth: [f64; 3],
}

/// At most this many ladder steps (L₀·2¹⁵: 100 km from 3 m).
pub(crate) const MAX_LEVELS: usize = 16;

/// The number of ladder steps among `windows` (the highest level + 1).
pub(crate) fn levels(windows: &[Window]) -> usize {
    windows.iter().map(|w| w.level + 1).max().unwrap_or(0)
}

/// The truth's own motion over the window `a`–`m`–`b` in the terms of the residuals
/// (`replay::window_residuals`): with a heading, the displacement in the start's frame and the
/// heading change; without, the first half's chord length and the second half's
/// displacement in its frame. It depends on no parameter: each window keeps it.
pub(crate) fn truth_motion(run: &RecordedRun, a: usize, m: usize, b: usize) -> [f64; 3] {
    let (ta, tm, tb) = (&run.truth[a], &run.truth[m], &run.truth[b]);
    if run.truth_has_heading {
        let d = rotate(-ta.theta_rad, [tb.x_m - ta.x_m, tb.y_m - ta.y_m]);
        [d[0], d[1], tb.theta_rad - ta.theta_rad]
    } else {
        let chord = [tm.x_m - ta.x_m, tm.y_m - ta.y_m];
        let e = in_chord_frame(chord, [tb.x_m - tm.x_m, tb.y_m - tm.y_m]);
        [chord[0].hypot(chord[1]), e[0], e[1]]
    }
}

/// `v` in the frame whose x axis is along `chord` (`v` itself for a null chord, as a
/// rotation by atan2(0, 0) = 0 would give): the rotation by −atan2 without its trig.
pub(crate) fn in_chord_frame(chord: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    let length = chord[0].hypot(chord[1]);
    if length > 0.0 {
        let (c, s) = (chord[0] / length, chord[1] / length);
        [c * v[0] + s * v[1], c * v[1] - s * v[0]]
    } else {
        v
    }
}

/// `v` turned by `angle`.
pub(crate) fn rotate(angle: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}
