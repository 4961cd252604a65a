//! `ekf-smoother`: `ekf` run forward, then smoothed backward over a fixed lag
//! ([`FixedLag`]): for offline use (campaigns, replayed logs), where every frame's
//! estimate may wait for the data after it. Not for the vehicle: its estimates come
//! [`DEFAULT_LAG_S`] to twice that late.

use crate::calibration::Calibration;
use crate::ekf::{Ekf, STATES, THETA};
use crate::error::FilterError;
use crate::estimator::{Estimate, Estimator};
use crate::smoother::{FixedLag, Stage};
use odocab_model::{DriveCommand, Pose2, SensorFrame};

/// The default lag, s: a frame is settled once this much data follows it (and at most
/// twice this). The RPE falls with the lag up to here (the compass's corrections
/// spread further back; docs/estimation.md), for 50 MB of frames held.
pub const DEFAULT_LAG_S: f64 = 30.0;

/// `ekf` with a fixed-lag smoother behind it.
#[derive(Clone, Debug)]
pub struct EkfSmoother {
    filter: Ekf,
    smoother: FixedLag<STATES, 3>,
}

impl EkfSmoother {
    /// `ekf` as [`Ekf::new`] builds it, smoothed over [`DEFAULT_LAG_S`].
    pub fn new(calibration: &Calibration, start: Pose2) -> Result<EkfSmoother, FilterError> {
        EkfSmoother::with_lag(Ekf::new(calibration, start)?, DEFAULT_LAG_S)
    }

    /// `filter` smoothed over `lag_s` seconds (non-negative and finite).
    pub fn with_lag(filter: Ekf, lag_s: f64) -> Result<EkfSmoother, FilterError> {
        if !(lag_s.is_finite() && lag_s >= 0.0) {
            return Err(FilterError::InvalidSetting {
                what: "the smoother's lag (s)",
                expected: "finite and non-negative",
                value: lag_s,
            });
        }
        let mut angular = [false; STATES];
        angular[THETA] = true;
        Ok(EkfSmoother {
            filter: filter.keeping_predictions(),
            smoother: FixedLag::new(lag_s, angular),
        })
    }

    /// The forward filter (its diagnostics: the fixes it took and refused).
    pub fn filter(&self) -> &Ekf {
        &self.filter
    }

    /// The smoother behind it.
    pub fn smoother(&self) -> &FixedLag<STATES, 3> {
        &self.smoother
    }
}

impl Estimator for EkfSmoother {
    fn name(&self) -> &'static str {
        "ekf-smoother"
    }

    fn fix_gate_counts(&self) -> Option<crate::FixGateCounts> {
        self.filter.fix_gate_counts()
    }

    fn update(&mut self, frame: &SensorFrame, command: &DriveCommand) -> Result<(), FilterError> {
        self.filter.update(frame, command)?;
        self.smoother.push(Stage {
            time: frame.time,
            filtered: *self.filter.belief(),
            predicted: self.filter.take_prediction(),
        });
        Ok(())
    }

    /// The forward filter's estimate of the newest frame (`ekf`'s); the smoothed ones
    /// come through [`Estimator::settled`].
    fn estimate(&self) -> Estimate {
        self.filter.estimate()
    }

    fn is_delayed(&self) -> bool {
        true
    }

    fn settled(&mut self) -> Option<Estimate> {
        let (time, belief) = self.smoother.pop_settled()?;
        Some(Estimate::from_belief(Some(time), &belief))
    }

    fn finish(&mut self) {
        self.smoother.finish();
    }
}
