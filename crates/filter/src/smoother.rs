//! Fixed-lag Rauch–Tung–Striebel smoothing of an EKF's frames.
//!
//! The forward filter hands over every frame as a [`Stage`]: its belief after the
//! frame's updates and, when the frame had a time update, the predicted belief and F.
//! The backward pass runs from the newest frame, where the smoothed belief is the
//! filtered one, to the oldest (`docs/estimation.md`, "ekf-smoother"):
//!
//! C = P_{k|k} Fᵀ P_{k+1|k}⁻¹, x_{k|n} = x_{k|k} + C (x_{k+1|n} − x_{k+1|k}),
//! P_{k|n} = P_{k|k} + C (P_{k+1|n} − P_{k+1|k}) Cᵀ.
//!
//! It runs in blocks: once the frames held span twice the lag, one pass settles those
//! with at least the lag of data after them, so every frame is smoothed over between
//! one and two lags of the future at a cost of about two backward steps per frame (a
//! pass per frame would cost a lag's worth). Memory is bounded by the two lags of
//! frames held.

use crate::gaussian::{symmetrize, Gaussian};
use nalgebra::{SMatrix, SVector};
use odocab_model::{wrap_angle, Duration, Time};
use std::collections::VecDeque;

/// One frame of the forward filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage<const N: usize, const R: usize> {
    /// The frame's time.
    pub time: Time,
    /// The belief after the frame's updates, x_{k|k} and P_{k|k}.
    pub filtered: Gaussian<N>,
    /// The time update into this frame: x_{k|k−1}, P_{k|k−1} and the first R rows of F
    /// (the rest is the identity). `None`: no time update, the belief carried over.
    pub predicted: Option<(Gaussian<N>, SMatrix<f64, R, N>)>,
}

/// A fixed-lag smoother over N states whose transitions differ from the identity in
/// their first R rows.
#[derive(Clone, Debug)]
pub struct FixedLag<const N: usize, const R: usize> {
    lag: Duration,
    angular: [bool; N],
    stages: VecDeque<Stage<N, R>>,
    settled: VecDeque<(Time, Gaussian<N>)>,
    singular: u64,
}

impl<const N: usize, const R: usize> FixedLag<N, R> {
    /// A smoother settling each frame once `lag_s` seconds of frames follow it (a
    /// negative lag is 0: every frame settled at once, the filter itself); the states
    /// flagged in `angular` are differenced on the circle.
    pub fn new(lag_s: f64, angular: [bool; N]) -> FixedLag<N, R> {
        FixedLag {
            lag: Duration::from_secs_f64(lag_s.max(0.0)),
            angular,
            stages: VecDeque::new(),
            settled: VecDeque::new(),
            singular: 0,
        }
    }

    /// The lag, s.
    pub fn lag_s(&self) -> f64 {
        self.lag.as_secs_f64()
    }

    /// Takes the next frame (in time order); settles a block when the frames held
    /// span twice the lag.
    pub fn push(&mut self, stage: Stage<N, R>) {
        let newest = stage.time;
        self.stages.push_back(stage);
        let oldest = self.stages[0].time;
        if (newest - oldest).as_nanos() >= 2 * self.lag.as_nanos() {
            let lag = self.lag.as_nanos();
            self.smooth(|t| (newest - t).as_nanos() >= lag);
        }
    }

    /// No more frames: settles every frame held, on the data there is.
    pub fn finish(&mut self) {
        self.smooth(|_| true);
    }

    /// The oldest settled frame not yet taken: its time and smoothed belief.
    pub fn pop_settled(&mut self) -> Option<(Time, Gaussian<N>)> {
        self.settled.pop_front()
    }

    /// Frames held, not yet settled.
    pub fn held(&self) -> usize {
        self.stages.len()
    }

    /// Backward steps whose predicted covariance could not be inverted (the smoothed
    /// belief of that frame is then its filtered one, and the pass goes on from it).
    pub fn singular_steps(&self) -> u64 {
        self.singular
    }

    /// One backward pass over the frames held; those `settle` accepts (the oldest)
    /// leave for the settled queue, oldest first.
    fn smooth(&mut self, settle: impl Fn(Time) -> bool) {
        let Some(newest) = self.stages.back() else {
            return;
        };
        // The settled frames go to the back of the queue newest first, then turn round.
        let first = self.settled.len();
        let mut smoothed = newest.filtered;
        let last = self.stages.len() - 1;
        if settle(newest.time) {
            self.settled.push_back((newest.time, smoothed));
        }
        for k in (0..last).rev() {
            let (now, next) = (&self.stages[k], &self.stages[k + 1]);
            smoothed = match &next.predicted {
                Some((predicted, f_top)) => {
                    match self.backward(&now.filtered, predicted, f_top, &smoothed) {
                        Some(s) => s,
                        None => {
                            self.singular += 1;
                            now.filtered
                        }
                    }
                }
                // The same state as the next frame's: its smoothed belief.
                None => smoothed,
            };
            if settle(now.time) {
                self.settled.push_back((now.time, smoothed));
            }
        }
        let count = self.settled.len() - first;
        self.settled.make_contiguous()[first..].reverse();
        self.stages.drain(..count);
    }

    /// One RTS step: the smoothed belief of a frame from its filtered belief, the next
    /// frame's prediction (with F's top rows) and the next frame's smoothed belief.
    fn backward(
        &self,
        filtered: &Gaussian<N>,
        predicted: &Gaussian<N>,
        f_top: &SMatrix<f64, R, N>,
        next: &Gaussian<N>,
    ) -> Option<Gaussian<N>> {
        let p = filtered.p();
        // F P: the identity's rows of P below, F's top rows times P above.
        let mut fp = *p;
        fp.fixed_rows_mut::<R>(0).copy_from(&(f_top * p));
        // Cᵀ = P_{k+1|k}⁻¹ F P (P symmetric).
        let gain_t = predicted.p().cholesky()?.solve(&fp);
        let gain = gain_t.transpose();
        let mut dx: SVector<f64, N> = next.x() - predicted.x();
        for (d, angular) in dx.iter_mut().zip(self.angular) {
            if angular {
                *d = wrap_angle(*d);
            }
        }
        let x = filtered.x() + gain * dx;
        let dp = next.p() - predicted.p();
        let p_new = symmetrize(&(p + gain * dp * gain_t));
        (x.iter().chain(p_new.iter()).all(|v| v.is_finite()))
            .then(|| Gaussian::from_parts(x, p_new))
    }
}
