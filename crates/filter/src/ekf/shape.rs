//! The gyro's unmodelled shape: a straight-line characteristic (the datasheet's) read
//! from a unit whose output curves and whose halves differ. Its departure e(ω) from the
//! line is at most η·ω_L over the linear range ±ω_L (the datasheet's linearity η, a
//! fraction of full scale); the part of e that is constant is the bias b, the part
//! linear in ω the scale g, and what is left changes as the rate changes, which
//! neither state follows at once. Taken as a random walk of e in the rate, with
//! Var[e(ω₂) − e(ω₁)] = η²·ω_L·|ω₂ − ω₁| (a full-scale swing moves it by η·ω_L, the
//! datasheet's bound), each change of the rate adds that variance to b. The rate is
//! the mean over blocks of `shape_block_s`, so that the samples' noise does not count
//! as a change (0.01 °/s a block, against the tens of °/s of a turn).
//! `docs/estimation.md`, "The datasheet gyro".

use super::Ekf;

/// The gyro's rate averaged over blocks, and the last block's mean.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct ShapeWatch {
    sum_rad: f64,
    duration_s: f64,
    last_mean_rad_s: Option<f64>,
}

impl ShapeWatch {
    /// Adds a sample of `rate` held for `dt`; at the end of a block of `block_s`, the
    /// change of the block's mean rate since the last block's, rad/s.
    pub(super) fn add(&mut self, rate: f64, dt: f64, block_s: f64) -> Option<f64> {
        self.sum_rad += rate * dt;
        self.duration_s += dt;
        if self.duration_s < block_s {
            return None;
        }
        let mean = self.sum_rad / self.duration_s;
        (self.sum_rad, self.duration_s) = (0.0, 0.0);
        let change = self.last_mean_rad_s.map(|last| (mean - last).abs());
        self.last_mean_rad_s = Some(mean);
        change
    }
}

impl Ekf {
    /// Takes this frame's usable rate; at the end of a block, the variance the change of
    /// rate adds to the bias, (rad/s)², for the next prediction's Q.
    pub(super) fn shape_variance(&mut self, rate: Option<f64>, dt: f64) -> f64 {
        let eta = match self.gyro.shape {
            None => self.gyro_nonlinearity_fs,
            Some(_) => 0.0,
        };
        match rate {
            Some(r) if eta > 0.0 => self
                .shape_watch
                .add(r, dt, self.settings.shape_block_s)
                .map_or(0.0, |change| {
                    eta * eta * self.gyro.linear_range_rad_s * change
                }),
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_reports_the_change_of_its_mean_rate_from_the_last_blocks() {
        let mut w = ShapeWatch::default();
        // Block 1 (0.5 s at 0.2 rad/s in 0.1 s samples): no block before it.
        let firsts: Vec<_> = (0..5).map(|_| w.add(0.2, 0.1, 0.5)).collect();
        assert_eq!(firsts, vec![None; 5]);
        // Block 2: a mean of (0.3 + 0.5 + 0.4 + 0.4 + 0.4)/5 = 0.4, 0.2 above.
        let mut out = None;
        for r in [0.3, 0.5, 0.4, 0.4, 0.4] {
            out = w.add(r, 0.1, 0.5);
        }
        assert!((out.expect("a block ended") - 0.2).abs() < 1e-12, "{out:?}");
        // Block 3 back down to −0.1: 0.5 of change, whatever its sign.
        for _ in 0..4 {
            assert_eq!(w.add(-0.1, 0.1, 0.5), None);
        }
        let out = w.add(-0.1, 0.1, 0.5).expect("a block ended");
        assert!((out - 0.5).abs() < 1e-12, "{out}");
    }
}
