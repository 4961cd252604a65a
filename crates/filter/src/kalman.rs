//! The generic extended Kalman filter: N states, predict with a caller-supplied f(x, u),
//! Jacobian F and process noise Q, update with any [`Measurement`] in Joseph form behind
//! its Mahalanobis gate. Everything lives on the stack: no allocation per step.

use crate::error::FilterError;
use crate::gaussian::{all_finite, symmetrize, Gaussian};
use crate::measurement::{mask, Measurement};
use nalgebra::{SMatrix, SVector};
use odocab_model::wrap_angle;

/// Why an update was abandoned on numerical grounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// h(x), H, R or the innovation held a NaN or an infinity.
    NonFiniteModel,
    /// R has a negative diagonal entry.
    NegativeNoise,
    /// The innovation covariance S = H P Hᵀ + R is not positive definite (Cholesky failed).
    NotPositiveDefinite,
    /// The NIS, the updated state or the updated covariance overflowed.
    NonFinitePosterior,
}

/// What an update did. Only [`UpdateOutcome::Accepted`] changes the filter's state.
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateOutcome {
    /// Absorbed; `nis` = yᵀ S⁻¹ y.
    Accepted {
        /// The normalized innovation squared.
        nis: f64,
    },
    /// Refused by the measurement's gate.
    Gated {
        /// The normalized innovation squared.
        nis: f64,
        /// The gate's NIS threshold it exceeded.
        threshold: f64,
    },
    /// The measurement z held a NaN or an infinity.
    NonFinite,
    /// Abandoned on numerical grounds.
    Failed(Failure),
}

impl UpdateOutcome {
    /// Whether the measurement was absorbed.
    pub fn is_accepted(&self) -> bool {
        matches!(self, UpdateOutcome::Accepted { .. })
    }

    /// The NIS, when it was computed (accepted or gated).
    pub fn nis(&self) -> Option<f64> {
        match *self {
            UpdateOutcome::Accepted { nis } | UpdateOutcome::Gated { nis, .. } => Some(nis),
            UpdateOutcome::NonFinite | UpdateOutcome::Failed(_) => None,
        }
    }
}

/// How many updates of each outcome a filter has seen since it was built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UpdateCounts {
    /// Measurements absorbed.
    pub accepted: u64,
    /// Measurements refused by their gate.
    pub gated: u64,
    /// Measurements refused for a NaN or infinite component.
    pub non_finite: u64,
    /// Updates abandoned on numerical grounds.
    pub failed: u64,
}

impl UpdateCounts {
    /// All updates attempted.
    pub fn total(&self) -> u64 {
        self.accepted + self.gated + self.non_finite + self.failed
    }
}

/// An extended Kalman filter over N states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtendedKalman<const N: usize> {
    state: Gaussian<N>,
    angular: [bool; N],
    counts: UpdateCounts,
}

impl<const N: usize> ExtendedKalman<N> {
    /// A filter starting from `initial`, with no angular state and zero counts.
    pub fn new(initial: Gaussian<N>) -> ExtendedKalman<N> {
        ExtendedKalman {
            state: initial,
            angular: [false; N],
            counts: UpdateCounts::default(),
        }
    }

    /// The same, with the state components at `indices` kept wrapped into [−π, π) after
    /// every step (and now).
    pub fn with_angle_states(
        mut self,
        indices: &[usize],
    ) -> Result<ExtendedKalman<N>, FilterError> {
        self.angular = mask(indices)?;
        let x = self.wrap_state(*self.state.x());
        self.state = Gaussian::from_parts(x, *self.state.p());
        Ok(self)
    }

    /// The current belief.
    pub fn state(&self) -> &Gaussian<N> {
        &self.state
    }

    /// Replaces the belief (a re-initialization); the counts are kept.
    pub fn set_state(&mut self, state: Gaussian<N>) {
        let x = self.wrap_state(*state.x());
        self.state = Gaussian::from_parts(x, *state.p());
    }

    /// The update counts so far.
    pub fn counts(&self) -> UpdateCounts {
        self.counts
    }

    /// Time update: x⁻ = `x_new` (the caller's f(x, u)), P⁻ = F P Fᵀ + Q, symmetrized.
    /// A non-finite input, a Q with a negative diagonal entry or an overflowing result is
    /// refused and leaves the filter unchanged.
    pub fn predict(
        &mut self,
        x_new: SVector<f64, N>,
        f: &SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        check_prediction(&x_new, f.as_slice(), q)?;
        let p = f * self.state.p() * f.transpose();
        self.finish_predict(x_new, p, q)
    }

    /// The same time update for a transition that is the identity but in its first R
    /// rows, `f_top` (a pose driven by the other states, which stay as they are or
    /// random-walk): with A = F₁ P (R × N), F P Fᵀ is A F₁ᵀ in the top-left block, A's
    /// other columns beside it and P below, O(R N²) instead of the O(N³) of the full
    /// product (`benches/kalman.rs`, `predict`). The result is the full product's.
    pub fn predict_top_rows<const R: usize>(
        &mut self,
        x_new: SVector<f64, N>,
        f_top: &SMatrix<f64, R, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        check_prediction(&x_new, f_top.as_slice(), q)?;
        let a = f_top * self.state.p();
        let corner = a * f_top.transpose();
        let mut p = *self.state.p();
        for i in 0..R {
            for j in 0..N {
                let v = if j < R { corner[(i, j)] } else { a[(i, j)] };
                p[(i, j)] = v;
                p[(j, i)] = v;
            }
        }
        self.finish_predict(x_new, p, q)
    }

    fn finish_predict(
        &mut self,
        x_new: SVector<f64, N>,
        fpf: SMatrix<f64, N, N>,
        q: &SMatrix<f64, N, N>,
    ) -> Result<(), FilterError> {
        let p = symmetrize(&(fpf + q));
        if !all_finite(p.as_slice()) {
            return Err(FilterError::NonFinite {
                what: "predicted covariance F P Fᵀ + Q",
            });
        }
        self.state = Gaussian::from_parts(self.wrap_state(x_new), p);
        Ok(())
    }

    /// Measurement update with `z` through `model`: y = innovation(z, h(x)),
    /// S = H P Hᵀ + R, NIS = yᵀ S⁻¹ y checked against the model's gate, then
    /// K = P Hᵀ S⁻¹, x⁺ = x + K y and the Joseph form
    /// P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ, symmetrized. Anything but
    /// [`UpdateOutcome::Accepted`] leaves the state unchanged; every outcome is counted.
    pub fn update<const M: usize, Z: Measurement<N, M>>(
        &mut self,
        model: &Z,
        z: &SVector<f64, M>,
    ) -> UpdateOutcome {
        let outcome = self.try_update(model, z);
        let counter = match outcome {
            UpdateOutcome::Accepted { .. } => &mut self.counts.accepted,
            UpdateOutcome::Gated { .. } => &mut self.counts.gated,
            UpdateOutcome::NonFinite => &mut self.counts.non_finite,
            UpdateOutcome::Failed(_) => &mut self.counts.failed,
        };
        *counter += 1;
        outcome
    }

    fn try_update<const M: usize, Z: Measurement<N, M>>(
        &mut self,
        model: &Z,
        z: &SVector<f64, M>,
    ) -> UpdateOutcome {
        if !all_finite(z.as_slice()) {
            return UpdateOutcome::NonFinite;
        }
        let (x, p) = (self.state.x(), self.state.p());
        let h = model.jacobian(x);
        let r = model.noise();
        let y = model.innovation(z, &model.h(x));
        if !(all_finite(h.as_slice()) && all_finite(r.as_slice()) && all_finite(y.as_slice())) {
            return UpdateOutcome::Failed(Failure::NonFiniteModel);
        }
        if r.diagonal().iter().any(|&v| v < 0.0) {
            return UpdateOutcome::Failed(Failure::NegativeNoise);
        }
        let hp = h * p;
        let s = symmetrize(&(hp * h.transpose() + r));
        let Some(chol) = s.cholesky() else {
            return UpdateOutcome::Failed(Failure::NotPositiveDefinite);
        };
        let nis = y.dot(&chol.solve(&y));
        if !nis.is_finite() {
            return UpdateOutcome::Failed(Failure::NonFinitePosterior);
        }
        let gate = model.gate();
        if !gate.admits(nis) {
            return UpdateOutcome::Gated {
                nis,
                threshold: gate.nis_threshold(),
            };
        }
        // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ, P and S being symmetric.
        let k = chol.solve(&hp).transpose();
        let x_new = self.wrap_state(x + k * y);
        let p_new = symmetrize(&joseph(p, &hp, &h, &k, &r));
        if !(all_finite(x_new.as_slice()) && all_finite(p_new.as_slice())) {
            return UpdateOutcome::Failed(Failure::NonFinitePosterior);
        }
        self.state = Gaussian::from_parts(x_new, p_new);
        UpdateOutcome::Accepted { nis }
    }

    fn wrap_state(&self, mut x: SVector<f64, N>) -> SVector<f64, N> {
        for (component, &is_angle) in x.iter_mut().zip(&self.angular) {
            if is_angle {
                *component = wrap_angle(*component);
            }
        }
        x
    }
}

/// Refuses a non-finite predicted state, transition or Q, and a Q with a negative
/// diagonal entry.
fn check_prediction<const N: usize>(
    x_new: &SVector<f64, N>,
    f: &[f64],
    q: &SMatrix<f64, N, N>,
) -> Result<(), FilterError> {
    if !all_finite(x_new.as_slice()) {
        return Err(FilterError::NonFinite {
            what: "predicted state f(x, u)",
        });
    }
    if !all_finite(f) {
        return Err(FilterError::NonFinite {
            what: "process Jacobian F",
        });
    }
    if !all_finite(q.as_slice()) {
        return Err(FilterError::NonFinite {
            what: "process noise Q",
        });
    }
    if q.diagonal().iter().any(|&v| v < 0.0) {
        return Err(FilterError::InvalidCovariance {
            reason: "process noise Q has a negative diagonal entry",
        });
    }
    Ok(())
}

/// The Joseph form (I − KH) P (I − KH)ᵀ + K R Kᵀ, the product taken in its rank-M
/// structure: (I − KH) P = P − K (HP) and A (I − KH)ᵀ = A − (A Hᵀ) Kᵀ, so an update of
/// M measurements costs O(N²M) instead of the O(N³) of forming I − KH
/// (`benches/kalman.rs`, `joseph`). `hp` is H P.
pub fn joseph<const N: usize, const M: usize>(
    p: &SMatrix<f64, N, N>,
    hp: &SMatrix<f64, M, N>,
    h: &SMatrix<f64, M, N>,
    k: &SMatrix<f64, N, M>,
    r: &SMatrix<f64, M, M>,
) -> SMatrix<f64, N, N> {
    let a = p - k * hp;
    a - (a * h.transpose()) * k.transpose() + k * r * k.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::Gate;
    use crate::measurement::LinearMeasurement;
    use nalgebra::{Matrix1, Matrix1x2, Matrix2, Matrix2x4, Matrix4, Vector1, Vector2, Vector4};
    use proptest::prelude::*;

    fn scalar(x: f64, p: f64) -> ExtendedKalman<1> {
        ExtendedKalman::new(Gaussian::new(Vector1::new(x), Matrix1::new(p)).expect("valid"))
    }

    fn direct(r: f64) -> LinearMeasurement<1, 1> {
        LinearMeasurement::new(Matrix1::new(1.0), Matrix1::new(r))
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    proptest! {
        /// The rank-M Joseph form is the full product (I − KH) P (I − KH)ᵀ + K R Kᵀ for
        /// any gain K, not only the optimal one.
        #[test]
        fn the_structured_joseph_form_is_the_full_product(
            l in proptest::collection::vec(-2.0f64..2.0, 16),
            hv in proptest::collection::vec(-1.0f64..1.0, 8),
            kv in proptest::collection::vec(-1.0f64..1.0, 8),
            r in 1e-6f64..1.0,
        ) {
            let l = Matrix4::from_row_slice(&l);
            let p = l * l.transpose() + Matrix4::identity() * 1e-3;
            let h = Matrix2x4::from_row_slice(&hv);
            let k = Matrix2x4::from_row_slice(&kv).transpose();
            let r = Matrix2::identity() * r;
            let i_kh = Matrix4::identity() - k * h;
            let full = i_kh * p * i_kh.transpose() + k * r * k.transpose();
            let fast = joseph(&p, &(h * p), &h, &k, &r);
            let scale = full.abs().max().max(1.0);
            prop_assert!((full - fast).abs().max() <= 1e-12 * scale, "{full} {fast}");
        }
    }

    proptest! {
        /// The top-rows time update is the full F P Fᵀ + Q when F is the identity below
        /// its first rows.
        #[test]
        fn the_top_rows_prediction_is_the_full_product(
            l in proptest::collection::vec(-2.0f64..2.0, 25),
            top in proptest::collection::vec(-2.0f64..2.0, 10),
            q in proptest::collection::vec(0.0f64..1.0, 5),
        ) {
            use nalgebra::{Matrix5, Vector5, SMatrix};
            let l = Matrix5::from_row_slice(&l);
            let p = l * l.transpose() + Matrix5::identity() * 1e-3;
            let f_top = SMatrix::<f64, 2, 5>::from_row_slice(&top);
            let mut f = Matrix5::identity();
            f.fixed_view_mut::<2, 5>(0, 0).copy_from(&f_top);
            let q = Matrix5::from_diagonal(&Vector5::from_row_slice(&q));
            let x = Vector5::new(1.0, 2.0, 3.0, 4.0, 5.0);
            let mut full = ExtendedKalman::new(Gaussian::new(x, p).expect("valid"));
            let mut fast = full;
            full.predict(x, &f, &q).expect("finite");
            fast.predict_top_rows(x, &f_top, &q).expect("finite");
            let (a, b) = (full.state().p(), fast.state().p());
            let scale = a.abs().max().max(1.0);
            prop_assert!((a - b).abs().max() <= 1e-12 * scale, "{a} {b}");
            prop_assert_eq!(b, &b.transpose());
        }
    }

    #[test]
    fn scalar_random_walk_follows_the_hand_recursion_and_reaches_the_riccati_solution() {
        // x_{k+1} = x_k + w, Q = q; z = x + v, R = r. The steady prior variance solves
        // P⁻ = P⁻ r / (P⁻ + r) + q, i.e. P⁻ = (q + √(q² + 4 q r)) / 2: 2 for q = 1, r = 2,
        // and then P⁺ = P⁻ r / (P⁻ + r) = 1, K = 1/2.
        let (q, r) = (1.0, 2.0);
        let mut ekf = scalar(0.0, 10.0);
        let (mut x, mut p) = (0.0, 10.0);
        for k in 0..60 {
            let u = 0.1 * f64::from(k);
            ekf.predict(
                Vector1::new(ekf.state().x()[0] + u),
                &Matrix1::new(1.0),
                &Matrix1::new(q),
            )
            .expect("finite");
            (x, p) = (x + u, p + q);
            let z = (f64::from(k)).sin() * 3.0;
            let outcome = ekf.update(&direct(r), &Vector1::new(z));
            let gain = p / (p + r);
            let nis = (z - x) * (z - x) / (p + r);
            (x, p) = (x + gain * (z - x), (1.0 - gain) * p);
            assert!(close(outcome.nis().expect("accepted"), nis, 1e-12));
            assert!(close(ekf.state().x()[0], x, 1e-9), "step {k}");
            assert!(close(ekf.state().p()[0], p, 1e-12), "step {k}");
        }
        assert!(close(ekf.state().p()[0], 1.0, 1e-12));
        ekf.predict(*ekf.state().x(), &Matrix1::new(1.0), &Matrix1::new(q))
            .expect("finite");
        assert!(close(ekf.state().p()[0], 2.0, 1e-12));
        assert_eq!(ekf.counts().accepted, 60);
    }

    #[test]
    fn constant_velocity_two_steps_match_the_hand_computation() {
        // x = (position, velocity), dt = 1, Q = 0, z = position + v with R = 1, x₀ = 0,
        // P₀ = I. Step 1 (z = 1): P⁻ = [[2,1],[1,1]], S = 3, K = (2/3, 1/3),
        // x⁺ = (2/3, 1/3), P⁺ = [[2/3,1/3],[1/3,2/3]]. Step 2 (z = 3): x⁻ = (1, 1/3),
        // P⁻ = [[2,1],[1,2/3]], y = 2, S = 3, K = (2/3, 1/3), x⁺ = (7/3, 1),
        // P⁺ = [[2/3,1/3],[1/3,1/3]] — also the batch least-squares answer.
        let f = Matrix2::new(1.0, 1.0, 0.0, 1.0);
        let m = LinearMeasurement::new(Matrix1x2::new(1.0, 0.0), Matrix1::new(1.0));
        let mut ekf =
            ExtendedKalman::new(Gaussian::new(Vector2::zeros(), Matrix2::identity()).expect("ok"));
        let third = 1.0 / 3.0;
        let expect = |ekf: &ExtendedKalman<2>, x: [f64; 2], p: [f64; 4]| {
            for (a, b) in ekf.state().x().iter().zip(x) {
                assert!(close(*a, b, 1e-14), "x {a} vs {b}");
            }
            for (a, b) in ekf.state().p().iter().zip(p) {
                assert!(close(*a, b, 1e-14), "P {a} vs {b}");
            }
        };
        for (z, x, p) in [
            (
                1.0,
                [2.0 * third, third],
                [2.0 * third, third, third, 2.0 * third],
            ),
            (3.0, [7.0 * third, 1.0], [2.0 * third, third, third, third]),
        ] {
            let x_new = f * ekf.state().x();
            ekf.predict(x_new, &f, &Matrix2::zeros()).expect("finite");
            assert!(ekf.update(&m, &Vector1::new(z)).is_accepted());
            expect(&ekf, x, p);
        }
    }

    #[test]
    fn joseph_form_equals_the_standard_form_on_a_well_conditioned_case() {
        let p = Matrix4::new(
            2.0, 0.3, 0.1, 0.0, //
            0.3, 1.5, 0.2, 0.1, //
            0.1, 0.2, 1.0, 0.3, //
            0.0, 0.1, 0.3, 0.8,
        );
        let h = Matrix2x4::new(1.0, 0.0, 0.5, 0.0, 0.0, 1.0, 0.0, -0.3);
        let r = Matrix2::new(0.4, 0.05, 0.05, 0.3);
        let x = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let z = Vector2::new(1.4, -3.1);
        let mut ekf = ExtendedKalman::new(Gaussian::new(x, p).expect("valid"));
        assert!(ekf.update(&LinearMeasurement::new(h, r), &z).is_accepted());

        let s = h * p * h.transpose() + r;
        let k = p * h.transpose() * s.try_inverse().expect("invertible");
        let x_std = x + k * (z - h * x);
        let p_std = (Matrix4::identity() - k * h) * p;
        assert!((ekf.state().x() - x_std).amax() < 1e-13);
        assert!((ekf.state().p() - p_std).amax() < 1e-13);
    }

    #[test]
    fn an_angle_state_is_corrected_across_plus_minus_pi_and_stays_wrapped() {
        let deg = f64::to_radians;
        let mut ekf = scalar(deg(178.0), 1.0)
            .with_angle_states(&[0])
            .expect("index in range");
        let heading = direct(1.0).with_angles(&[0]).expect("index in range");
        // z = −176° is 6° ahead of 178°; K = 1/2 moves 3° to 181°, i.e. −179°.
        let outcome = ekf.update(&heading, &Vector1::new(deg(-176.0)));
        assert!(close(
            outcome.nis().expect("accepted"),
            deg(6.0).powi(2) / 2.0,
            1e-12
        ));
        assert!(close(ekf.state().x()[0], deg(-179.0), 1e-12));
        // Predicting past π wraps the state too.
        ekf.predict(
            Vector1::new(deg(-179.0) - deg(2.0)),
            &Matrix1::new(1.0),
            &Matrix1::zeros(),
        )
        .expect("finite");
        assert!(close(ekf.state().x()[0], deg(179.0), 1e-12));
    }

    #[test]
    fn the_gate_refuses_a_10_sigma_outlier_and_admits_a_1_sigma_measurement() {
        // P = R = 1/2, so S = 1 and the innovation is in sigmas.
        let gate = Gate::probability(1, 0.997).expect("valid");
        let m = direct(0.5).with_gate(gate);
        let mut ekf = scalar(0.0, 0.5);
        let before = *ekf.state();
        let outcome = ekf.update(&m, &Vector1::new(10.0));
        assert_eq!(
            outcome,
            UpdateOutcome::Gated {
                nis: 100.0,
                threshold: gate.nis_threshold()
            }
        );
        assert_eq!(*ekf.state(), before);
        assert_eq!(
            ekf.update(&m, &Vector1::new(1.0)),
            UpdateOutcome::Accepted { nis: 1.0 }
        );
        assert!(close(ekf.state().x()[0], 0.5, 1e-15));
        assert!(close(ekf.state().p()[0], 0.25, 1e-15));
        let counts = ekf.counts();
        assert_eq!((counts.accepted, counts.gated, counts.total()), (1, 1, 2));
    }

    #[test]
    fn nan_and_infinite_measurements_are_refused_counted_and_change_nothing() {
        let mut ekf = ExtendedKalman::new(
            Gaussian::new(Vector2::new(1.0, 2.0), Matrix2::identity()).expect("ok"),
        );
        let before = *ekf.state();
        let m = LinearMeasurement::new(Matrix2::identity(), Matrix2::identity());
        for z in [
            Vector2::new(f64::NAN, 0.0),
            Vector2::new(0.0, f64::INFINITY),
            Vector2::new(f64::NEG_INFINITY, f64::NAN),
        ] {
            assert_eq!(ekf.update(&m, &z), UpdateOutcome::NonFinite);
            assert_eq!(*ekf.state(), before);
        }
        assert_eq!(ekf.counts().non_finite, 3);
        assert_eq!(ekf.counts().accepted, 0);
    }

    #[test]
    fn numerical_failures_are_reported_counted_and_change_nothing() {
        // P = 0 and R = 0: S = 0 is not positive definite.
        let mut ekf = scalar(1.0, 0.0);
        let before = *ekf.state();
        assert_eq!(
            ekf.update(&direct(0.0), &Vector1::new(2.0)),
            UpdateOutcome::Failed(Failure::NotPositiveDefinite)
        );
        assert_eq!(
            ekf.update(&direct(-1.0), &Vector1::new(2.0)),
            UpdateOutcome::Failed(Failure::NegativeNoise)
        );
        let broken = LinearMeasurement::new(Matrix1::new(f64::NAN), Matrix1::new(1.0));
        assert_eq!(
            ekf.update(&broken, &Vector1::new(2.0)),
            UpdateOutcome::Failed(Failure::NonFiniteModel)
        );
        assert_eq!(*ekf.state(), before);
        assert_eq!(ekf.counts().failed, 3);
    }

    #[test]
    fn a_non_finite_noise_or_innovation_is_a_model_failure_even_with_a_finite_jacobian() {
        let mut ekf = scalar(1.0, 1.0);
        let before = *ekf.state();
        let nan_noise = LinearMeasurement::new(Matrix1::new(1.0), Matrix1::new(f64::NAN));
        assert_eq!(
            ekf.update(&nan_noise, &Vector1::new(2.0)),
            UpdateOutcome::Failed(Failure::NonFiniteModel)
        );
        // z and h(x) are both finite, but z − h(x) = 1e308 + 1e308 overflows.
        let mut far = scalar(-1e308, 1.0);
        assert_eq!(
            far.update(&direct(1.0), &Vector1::new(1e308)),
            UpdateOutcome::Failed(Failure::NonFiniteModel)
        );
        assert_eq!(*ekf.state(), before);
        assert_eq!(far.state().x()[0], -1e308);
    }

    #[test]
    fn an_update_that_overflows_the_state_is_refused_and_changes_nothing() {
        // The second state is fully correlated with the observed first one:
        // P = [[1, 1e150], [1e150, 1e300]], R = 1, so S = 2 and K = (1/2, 5e149). z = 1e150
        // gives a finite NIS (5e299) and a finite P⁺, but x₂ + K₂ y = MAX + 5e299 = ∞.
        let p = Matrix2::new(1.0, 1e150, 1e150, 1e300);
        let mut ekf =
            ExtendedKalman::new(Gaussian::new(Vector2::new(0.0, f64::MAX), p).expect("valid"));
        let before = *ekf.state();
        let m = LinearMeasurement::new(Matrix1x2::new(1.0, 0.0), Matrix1::new(1.0));
        assert_eq!(
            ekf.update(&m, &Vector1::new(1e150)),
            UpdateOutcome::Failed(Failure::NonFinitePosterior)
        );
        assert_eq!(*ekf.state(), before);
        assert_eq!(ekf.counts().failed, 1);
    }

    #[test]
    fn the_total_counts_every_outcome_once() {
        // 1 accepted, 2 gated, 3 non-finite, 4 failed: distinct counts, so a total that
        // dropped, doubled or subtracted one of them would differ from 10.
        let gate = Gate::threshold(1.0).expect("valid");
        let mut ekf = scalar(0.0, 1.0);
        let _ = ekf.update(&direct(1.0), &Vector1::new(0.5));
        for _ in 0..2 {
            let _ = ekf.update(&direct(1.0).with_gate(gate), &Vector1::new(100.0));
        }
        for _ in 0..3 {
            let _ = ekf.update(&direct(1.0), &Vector1::new(f64::NAN));
        }
        for _ in 0..4 {
            let _ = ekf.update(&direct(-1.0), &Vector1::new(0.0));
        }
        let counts = ekf.counts();
        assert_eq!(
            (
                counts.accepted,
                counts.gated,
                counts.non_finite,
                counts.failed
            ),
            (1, 2, 3, 4)
        );
        assert_eq!(counts.total(), 10);
    }

    #[test]
    fn set_state_replaces_the_belief_wraps_its_angles_and_keeps_the_counts() {
        let mut ekf =
            ExtendedKalman::new(Gaussian::new(Vector2::zeros(), Matrix2::identity()).expect("ok"))
                .with_angle_states(&[1])
                .expect("index in range");
        let m = LinearMeasurement::new(Matrix2::identity(), Matrix2::identity());
        assert!(ekf.update(&m, &Vector2::new(1.0, 1.0)).is_accepted());
        let p = Matrix2::new(3.0, 0.5, 0.5, 2.0);
        ekf.set_state(Gaussian::new(Vector2::new(5.0, 4.0), p).expect("valid"));
        // 4 rad is 4 − 2π in [−π, π); the first state is not an angle.
        assert_eq!(ekf.state().x()[0], 5.0);
        assert!(close(
            ekf.state().x()[1],
            4.0 - std::f64::consts::TAU,
            1e-15
        ));
        assert_eq!(*ekf.state().p(), p);
        assert_eq!(ekf.counts().accepted, 1);
    }

    #[test]
    fn a_non_finite_or_negative_prediction_is_refused_and_changes_nothing() {
        let mut ekf = scalar(1.0, 1.0);
        let before = *ekf.state();
        let one = Matrix1::new(1.0);
        let nan = Matrix1::new(f64::NAN);
        assert!(ekf.predict(Vector1::new(f64::NAN), &one, &one).is_err());
        assert!(ekf.predict(Vector1::new(1.0), &nan, &one).is_err());
        assert!(ekf.predict(Vector1::new(1.0), &one, &nan).is_err());
        assert!(ekf
            .predict(Vector1::new(1.0), &one, &Matrix1::new(-1.0))
            .is_err());
        assert!(ekf
            .predict(Vector1::new(1.0), &Matrix1::new(1e300), &one)
            .is_err());
        assert_eq!(*ekf.state(), before);
    }

    /// One random step: F − I (scaled later), diag Q, H, diag R, z.
    type Step = ([f64; 16], [f64; 4], [f64; 8], [f64; 2], [f64; 2]);

    fn step() -> impl Strategy<Value = Step> {
        (
            prop::array::uniform16(-1.0..1.0),
            prop::array::uniform4(1e-6..1.0),
            prop::array::uniform8(-2.0..2.0),
            prop::array::uniform2(1e-4..10.0),
            prop::array::uniform2(-100.0..100.0),
        )
    }

    proptest! {
        #[test]
        fn covariance_stays_symmetric_and_positive_over_random_steps(
            steps in prop::collection::vec(step(), 1..150)
        ) {
            let initial = Gaussian::new(Vector4::zeros(), Matrix4::identity()).expect("valid");
            let mut ekf = ExtendedKalman::new(initial);
            for (a, q, h, r, z) in steps {
                let f = Matrix4::identity() + Matrix4::from_row_slice(&a) * 0.05;
                let x_new = f * ekf.state().x();
                ekf.predict(x_new, &f, &Matrix4::from_diagonal(&Vector4::from(q)))
                    .expect("bounded");
                let m = LinearMeasurement::new(
                    Matrix2x4::from_row_slice(&h),
                    Matrix2::from_diagonal(&Vector2::from(r)),
                );
                let _ = ekf.update(&m, &Vector2::from(z));
                let p = *ekf.state().p();
                prop_assert_eq!(p, p.transpose());
                let eig = p.symmetric_eigenvalues();
                prop_assert!(eig.min() >= -1e-9 * eig.max().max(1.0), "eigenvalues {}", eig);
            }
            prop_assert_eq!(ekf.counts().failed, 0);
        }
    }
}
