//! Measurement models: what a sensor of M components observes of an N-state, with its
//! own residual so that angular components are wrapped where the innovation is formed.

use crate::error::FilterError;
use crate::gate::Gate;
use nalgebra::{SMatrix, SVector};
use odocab_model::wrap_angle;

/// A measurement model z = h(x) + w, w ~ N(0, R), of M components of an N-state.
pub trait Measurement<const N: usize, const M: usize> {
    /// The predicted measurement h(x).
    fn h(&self, x: &SVector<f64, N>) -> SVector<f64, M>;

    /// The Jacobian H = ∂h/∂x at x.
    fn jacobian(&self, x: &SVector<f64, N>) -> SMatrix<f64, M, N>;

    /// The measurement noise covariance R (symmetric positive semi-definite).
    fn noise(&self) -> SMatrix<f64, M, M>;

    /// The innovation y = z ⊖ z_pred. The default is the plain difference; a model with
    /// angular components wraps them into [−π, π) (see [`wrapped_difference`]).
    fn innovation(&self, z: &SVector<f64, M>, z_pred: &SVector<f64, M>) -> SVector<f64, M> {
        z - z_pred
    }

    /// The gate this measurement must pass; [`Gate::OFF`] by default.
    fn gate(&self) -> Gate {
        Gate::OFF
    }
}

/// z − z_pred with the components flagged in `angular` wrapped into [−π, π).
pub fn wrapped_difference<const M: usize>(
    z: &SVector<f64, M>,
    z_pred: &SVector<f64, M>,
    angular: &[bool; M],
) -> SVector<f64, M> {
    let mut y = z - z_pred;
    for (component, &is_angle) in y.iter_mut().zip(angular) {
        if is_angle {
            *component = wrap_angle(*component);
        }
    }
    y
}

/// A mask of size M with `indices` set, or the first index out of range.
pub(crate) fn mask<const M: usize>(indices: &[usize]) -> Result<[bool; M], FilterError> {
    let mut mask = [false; M];
    for &index in indices {
        *mask
            .get_mut(index)
            .ok_or(FilterError::IndexOutOfRange { index, size: M })? = true;
    }
    Ok(mask)
}

/// A linear measurement z = H x + w, with optional angular components and a gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMeasurement<const N: usize, const M: usize> {
    /// The observation matrix H.
    pub h: SMatrix<f64, M, N>,
    /// The noise covariance R.
    pub r: SMatrix<f64, M, M>,
    /// Which components of z are angles, wrapped in the innovation.
    pub angular: [bool; M],
    /// The gate the measurement must pass.
    pub gate: Gate,
}

impl<const N: usize, const M: usize> LinearMeasurement<N, M> {
    /// z = H x + w with noise covariance R, no angular component, no gate.
    pub fn new(h: SMatrix<f64, M, N>, r: SMatrix<f64, M, M>) -> LinearMeasurement<N, M> {
        LinearMeasurement {
            h,
            r,
            angular: [false; M],
            gate: Gate::OFF,
        }
    }

    /// The same, with the components at `indices` treated as angles.
    pub fn with_angles(
        mut self,
        indices: &[usize],
    ) -> Result<LinearMeasurement<N, M>, FilterError> {
        self.angular = mask(indices)?;
        Ok(self)
    }

    /// The same, behind `gate`.
    pub fn with_gate(mut self, gate: Gate) -> LinearMeasurement<N, M> {
        self.gate = gate;
        self
    }
}

impl<const N: usize, const M: usize> Measurement<N, M> for LinearMeasurement<N, M> {
    fn h(&self, x: &SVector<f64, N>) -> SVector<f64, M> {
        self.h * x
    }

    fn jacobian(&self, _x: &SVector<f64, N>) -> SMatrix<f64, M, N> {
        self.h
    }

    fn noise(&self) -> SMatrix<f64, M, M> {
        self.r
    }

    fn innovation(&self, z: &SVector<f64, M>, z_pred: &SVector<f64, M>) -> SVector<f64, M> {
        wrapped_difference(z, z_pred, &self.angular)
    }

    fn gate(&self) -> Gate {
        self.gate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1x2, Matrix2, Vector2};

    #[test]
    fn an_innovation_of_359_degrees_is_minus_one_degree() {
        let m = LinearMeasurement::<2, 2>::new(Matrix2::identity(), Matrix2::identity())
            .with_angles(&[1])
            .expect("index in range");
        let z = Vector2::new(359.0, 359.0_f64.to_radians());
        let y = m.innovation(&z, &Vector2::zeros());
        assert_eq!(y[0], 359.0, "a non-angular component is not wrapped");
        assert!((y[1] - (-1.0_f64).to_radians()).abs() < 1e-12);
        // Across ±π from the other side: z = −179°, predicted 179° gives +2°.
        let y = m.innovation(
            &Vector2::new(0.0, (-179.0_f64).to_radians()),
            &Vector2::new(0.0, 179.0_f64.to_radians()),
        );
        assert!((y[1] - 2.0_f64.to_radians()).abs() < 1e-12);
    }

    /// A model that keeps the trait's defaults: z = x², no angle, no gate.
    struct Square;

    impl Measurement<1, 1> for Square {
        fn h(&self, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            x.map(|v| v * v)
        }

        fn jacobian(&self, x: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(2.0 * x[0])
        }

        fn noise(&self) -> SMatrix<f64, 1, 1> {
            SMatrix::<f64, 1, 1>::new(1.0)
        }
    }

    #[test]
    fn by_default_the_innovation_is_the_plain_difference_and_there_is_no_gate() {
        let y = Square.innovation(&SVector::<f64, 1>::new(7.0), &SVector::<f64, 1>::new(3.0));
        assert_eq!(y[0], 4.0, "z − h(x), not wrapped");
        let y = Square.innovation(&SVector::<f64, 1>::new(4.0), &SVector::<f64, 1>::new(-3.0));
        assert_eq!(y[0], 7.0, "7 rad stays 7 rad");
        assert_eq!(Square.gate(), Gate::OFF);
    }

    #[test]
    fn an_angle_index_out_of_range_is_refused() {
        let m = LinearMeasurement::<2, 1>::new(Matrix1x2::new(1.0, 0.0), Default::default());
        assert_eq!(
            m.with_angles(&[1]),
            Err(FilterError::IndexOutOfRange { index: 1, size: 1 })
        );
    }
}
