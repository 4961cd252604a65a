//! One frame of `ekf`: the predict and the measurement updates.

use super::{
    Ekf, RefusedFixes, YawWindow, BIAS, COMPASS_BIAS, CURVATURE, GYRO_SCALE, SCALE, SPEED, STATES,
    THETA, X, Y,
};
use crate::error::FilterError;
use crate::gate::Gate;
use crate::gaussian::Gaussian;
use crate::input::WheelStep;
use crate::kalman::UpdateOutcome;
use crate::linearized::Linearized;
use nalgebra::{Matrix2, SMatrix, SVector, Vector1, Vector2};
use odocab_model::odometry::{integrate, jacobians};
use odocab_model::{Increment, Integration, Pose2, PositionFix, SensorFrame, SteerGeometry};

/// How much more odometry's yaw scrubs at travel angle β than at moderate steering:
/// 1 + (β/β_s)⁴, steep towards full lock as the position's turn noise is.
fn lock_scrub(beta: f64, beta_s: f64) -> f64 {
    1.0 + (beta / beta_s).powi(4)
}

/// f(x), the pose rows of F, and Q.
type Transition = (
    SVector<f64, STATES>,
    SMatrix<f64, 3, STATES>,
    SMatrix<f64, STATES, STATES>,
);

/// The smallest share of the configured gyro noise a standstill may measure.
const STILL_NOISE_FLOOR: f64 = 0.25;

/// Where this frame's heading change comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Heading {
    /// Stopped: held.
    Still,
    /// The gyro's mean rate over the frame, rad/s.
    Gyro(f64),
    /// Odometry's (Δθ, Δs), the gyro being unusable.
    Odometry(f64, f64),
    /// Neither gyro nor odometry.
    Blind,
}

/// A scalar measurement with the given predicted value, non-zero Jacobian entries,
/// variance and gate.
fn scalar(
    predicted: f64,
    entries: &[(usize, f64)],
    variance: f64,
    gate: Gate,
    angular: bool,
) -> Linearized<STATES, 1> {
    let mut jacobian = SMatrix::<f64, 1, STATES>::zeros();
    for &(i, v) in entries {
        jacobian[i] = v;
    }
    Linearized {
        predicted: Vector1::new(predicted),
        jacobian,
        noise: SMatrix::<f64, 1, 1>::new(variance),
        angular: [angular],
        gate,
    }
}

impl Ekf {
    /// One frame's (Δs, Δθ) quantization variances: the datasheet's count times the
    /// counts the encoders are seen to advance by (`WheelReader::quantum_counts`).
    fn quantization(&self) -> (f64, f64) {
        let k = self.reader.quantum_counts().powi(2);
        (self.quantization.0 * k, self.quantization.1 * k)
    }

    /// Predict and update for one frame `dt` s after the last one.
    pub(super) fn step(
        &mut self,
        step: &WheelStep,
        rate: Option<f64>,
        frame: &SensorFrame,
        dt: f64,
    ) -> Result<(), FilterError> {
        let s = self.settings;
        let odo = step.increment.map(|w| w.increment);
        let still = step.quiet_frames >= s.still_frames;
        let mean_rate = match (rate, self.last_rate) {
            (Some(now), Some(last)) => Some((now + last) / 2.0),
            (now, _) => now,
        };
        self.shape_variance_pending += self.shape_variance(rate, dt);
        let model = self.model_yaw_rate(step.increment.as_ref(), step.geometry.phi, dt);
        self.slide_watch
            .observe(step.increment.as_ref(), model, dt, s.slide_tau_s);
        let heading = match (still, mean_rate, odo) {
            (true, _, _) => Heading::Still,
            (false, Some(r), _) => Heading::Gyro(r),
            (false, None, Some(o)) => Heading::Odometry(o.dtheta, o.ds),
            (false, None, None) => Heading::Blind,
        };
        self.predict(heading, &step.geometry, dt)?;
        let sliding = heading != Heading::Still && self.slide_sigma_rad_s() > 0.0;
        let d = &mut self.diagnostics;
        d.slide_frames += u64::from(sliding);
        match heading {
            Heading::Still => d.still_frames += 1,
            Heading::Gyro(_) => d.gyro_frames += 1,
            Heading::Odometry(..) => d.fallback_frames += 1,
            Heading::Blind => d.blind_frames += 1,
        }
        if heading != Heading::Still {
            self.still_noise.moved();
            self.noise.compass.moved();
        }
        match (heading, odo) {
            (Heading::Still, _) => {
                self.window = YawWindow::default();
                self.zero_velocity(rate);
            }
            (_, Some(o)) => {
                let accepted = self.speed_update(o.ds, dt);
                match (heading, accepted) {
                    (Heading::Gyro(r), true) => {
                        self.accumulate_yaw(r, o.dtheta, o.ds, step.geometry.beta, dt)
                    }
                    _ => self.window = YawWindow::default(),
                }
            }
            (_, None) => self.window = YawWindow::default(),
        }
        // Blind (the gyro saturated or lost, the tyres sliding), the belief's spread is
        // the blind model's guess, not a calibrated one: the noise is not learnt from
        // the innovations it shapes.
        let learn = !sliding && matches!(heading, Heading::Still | Heading::Gyro(_));
        if s.use_compass {
            if let Some(c) = frame.compass_rad {
                self.compass_update(c, heading == Heading::Still, learn);
            }
        }
        if let Some(fix) = &frame.fix {
            self.fix_update(fix, learn);
        }
        Ok(())
    }

    fn predict(
        &mut self,
        heading: Heading,
        geometry: &SteerGeometry,
        dt: f64,
    ) -> Result<(), FilterError> {
        let x = *self.filter.state().x();
        let (x_new, f, mut q) = self.transition(&x, heading, geometry, dt);
        if heading != Heading::Still {
            let fallback = !matches!(heading, Heading::Gyro(_));
            q += self.blind_noise(x[THETA] + geometry.beta, fallback, dt);
        }
        q[(BIAS, BIAS)] += std::mem::take(&mut self.shape_variance_pending);
        self.filter.predict_top_rows(x_new, &f, &q)?;
        if self.keep_predictions {
            self.prediction = Some((*self.filter.state(), f));
        }
        Ok(())
    }

    /// The time update of `x` over one frame: f(x), the pose's three rows of its
    /// Jacobian F (the rest is the identity; the slide's own dependence on the state is
    /// left out, as a small correction) and Q.
    fn transition(
        &self,
        x: &SVector<f64, STATES>,
        heading: Heading,
        geometry: &SteerGeometry,
        dt: f64,
    ) -> Transition {
        let beta = geometry.beta;
        let s = &self.settings;
        let x = *x;
        let gyro_scale = 1.0 / (1.0 + x[GYRO_SCALE]);
        // (Δθ, its variance, ∂Δθ/∂b, ∂Δθ/∂c, ∂Δθ/∂g, ∂Δθ/∂k)
        let (dtheta, q_theta, d_bias, d_curv, d_gyro_scale, d_scale) = match heading {
            Heading::Still => (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            Heading::Gyro(r) => {
                let turn = (r - x[BIAS]) * dt * gyro_scale;
                (
                    turn,
                    (self.gyro_sigma_rad_s * dt * gyro_scale).powi(2),
                    -dt * gyro_scale,
                    0.0,
                    -turn * gyro_scale,
                    0.0,
                )
            }
            Heading::Odometry(dth, ds) => {
                let turn = (dth - x[CURVATURE] * ds) / (1.0 + x[SCALE]);
                let var = self.quantization().1
                    + s.q_yaw_per_m * ds.abs()
                    + s.fallback_q_per_rad * turn.abs();
                let per_scale = 1.0 / (1.0 + x[SCALE]);
                (turn, var, 0.0, -ds * per_scale, 0.0, -turn * per_scale)
            }
            Heading::Blind => (0.0, s.blind_rate_var * dt * dt, 0.0, 0.0, 0.0, 0.0),
        };
        let moving = heading != Heading::Still;
        // The state holds the speed odometry reads, (1 + k)·v; R travels u·dt/(1 + k).
        let true_scale = 1.0 / (1.0 + x[SCALE]);
        let ds = if moving {
            x[SPEED] * dt * true_scale
        } else {
            0.0
        };
        // The tyres' side slip in a turn (scrub of the linkage, centripetal force).
        let slide = if moving && dt > 0.0 {
            self.slide
                .slide(geometry, ds * beta.cos() / dt, dtheta / dt)
        } else {
            0.0
        };
        let inc = Increment {
            ds,
            dtheta,
            beta: beta + slide,
        };
        let pose = Pose2::new(x[X], x[Y], x[THETA]);
        let next = integrate(pose, inc, Integration::ExactArc);
        let (wrt_pose, wrt_inc) = jacobians(pose, inc, Integration::ExactArc);
        // F is the identity but in the pose's rows.
        let mut f = SMatrix::<f64, 3, STATES>::zeros();
        f.fixed_view_mut::<3, 3>(0, X).copy_from(&wrt_pose);
        let turn_column = wrt_inc.column(1).into_owned();
        if moving {
            f.set_column(SPEED, &(wrt_inc.column(0) * (dt * true_scale)));
            f.set_column(
                SCALE,
                &(wrt_inc.column(0) * (-ds * true_scale) + turn_column * d_scale),
            );
        }
        f.set_column(BIAS, &(turn_column * d_bias));
        f.set_column(CURVATURE, &(turn_column * d_curv));
        f.set_column(GYRO_SCALE, &(turn_column * d_gyro_scale));
        let mut q = SMatrix::<f64, STATES, STATES>::zeros();
        let (sin, cos) = (pose.theta + beta + dtheta / 2.0).sin_cos();
        let scrub = s.q_turn * dtheta.abs() * beta.powi(8);
        let side_slip = (s.slide_uncertainty * slide).powi(2) * s.slide_length_m;
        let qa = s.q_along * ds.abs() + scrub;
        let qc = (s.q_cross + side_slip) * ds.abs() + scrub;
        q[(X, X)] = qa * cos * cos + qc * sin * sin;
        q[(Y, Y)] = qa * sin * sin + qc * cos * cos;
        q[(X, Y)] = (qa - qc) * sin * cos;
        q[(Y, X)] = q[(X, Y)];
        let turn_noise = turn_column * turn_column.transpose() * q_theta;
        let mut pose_block = q.fixed_view_mut::<3, 3>(X, X);
        pose_block += turn_noise;
        q[(SPEED, SPEED)] = s.q_speed * dt;
        q[(BIAS, BIAS)] = s.bias_walk_rad_s_sqrt_s.powi(2) * dt;
        q[(GYRO_SCALE, GYRO_SCALE)] = s.gyro_scale_walk_per_sqrt_s.powi(2) * dt;
        let mut x_new: SVector<f64, STATES> = x;
        x_new[X] = next.x;
        x_new[Y] = next.y;
        x_new[THETA] = next.theta;
        (x_new, f, q)
    }

    /// Stopped: v = 0, and the gyro reads its bias.
    fn zero_velocity(&mut self, rate: Option<f64>) {
        let s = self.settings;
        let v = scalar(
            self.filter.state().x()[SPEED],
            &[(SPEED, 1.0)],
            s.zupt_sigma_m_s.powi(2),
            Gate::OFF,
            false,
        );
        let _ = self.filter.update(&v, &Vector1::new(0.0));
        if let Some(r) = rate {
            self.still_noise.add(r);
            let min_dof = f64::from(s.noise_from_standstill_samples);
            if let Some(sigma) = self.still_noise.sigma(min_dof).filter(|_| min_dof > 0.0) {
                // A spread far below the datasheet's is a flat, stuck or coarsely
                // quantized output, not a quieter gyro: never trust the heading more.
                self.gyro_sigma_rad_s = sigma.max(STILL_NOISE_FLOOR * s.gyro_sigma_rad_s);
            }
            let b = scalar(
                self.filter.state().x()[BIAS],
                &[(BIAS, 1.0)],
                self.gyro_sigma_rad_s.powi(2),
                self.odometry_gate,
                false,
            );
            let _ = self.filter.update(&b, &Vector1::new(r));
        }
    }

    /// Odometry's speed measures the speed state, (1 + k)·v, directly: a linear
    /// measurement, so the unobservable scale k keeps its prior (with h = (1 + k)·v the
    /// EKF's linearization lets k drift by several per cent over 50 m).
    /// Returns whether it was absorbed.
    fn speed_update(&mut self, ds_odo: f64, dt: f64) -> bool {
        let x = *self.filter.state().x();
        let variance = self.quantization().0 / (dt * dt)
            + (self.settings.slip_rel * x[SPEED]).powi(2)
            + self.slide_speed_variance();
        let m = scalar(
            x[SPEED],
            &[(SPEED, 1.0)],
            variance,
            self.odometry_gate,
            false,
        );
        let outcome = self.filter.update(&m, &Vector1::new(ds_odo / dt));
        if !outcome.is_accepted() {
            self.diagnostics.speed_gated += 1;
        }
        outcome.is_accepted()
    }

    /// Adds one frame to the yaw window and, when it is full, compares odometry's
    /// heading change with the gyro's: Δθ_odo = ∫ω̄_g dt − b·T + c·S.
    fn accumulate_yaw(&mut self, rate: f64, dtheta_odo: f64, ds_odo: f64, beta: f64, dt: f64) {
        let slide = self.slide_sigma_rad_s() * dt;
        let w = &mut self.window;
        w.beta_rad = w.beta_rad.max(beta.abs());
        w.gyro_rad += rate * dt;
        w.odometry_rad += dtheta_odo;
        w.distance_m += ds_odo;
        w.duration_s += dt;
        w.frames += 1;
        w.slide_rad += slide;
        if w.duration_s < self.settings.yaw_window_s {
            return;
        }
        let w = std::mem::take(&mut self.window);
        let s = &self.settings;
        let x = *self.filter.state().x();
        let variance = self.quantization().1
            + s.q_yaw_per_m * w.distance_m.abs()
            + (s.scrub_rel * w.odometry_rad * lock_scrub(w.beta_rad, s.scrub_beta_rad)).powi(2)
            + self.gyro_sigma_rad_s.powi(2) * (w.duration_s / f64::from(w.frames)) * w.duration_s
            + w.slide_rad.powi(2);
        // The true turn from the gyro, and odometry's reading of it with its scale.
        let (gyro_scale, odometry_scale) = (1.0 / (1.0 + x[GYRO_SCALE]), 1.0 + x[SCALE]);
        let unbiased = w.gyro_rad - x[BIAS] * w.duration_s;
        let turn = unbiased * gyro_scale;
        let m = scalar(
            odometry_scale * turn + x[CURVATURE] * w.distance_m,
            &[
                (BIAS, -odometry_scale * w.duration_s * gyro_scale),
                (SCALE, turn),
                (CURVATURE, w.distance_m),
                (GYRO_SCALE, -odometry_scale * turn * gyro_scale),
            ],
            variance,
            self.odometry_gate,
            false,
        );
        if !self
            .filter
            .update(&m, &Vector1::new(w.odometry_rad))
            .is_accepted()
        {
            self.diagnostics.yaw_gated += 1;
        }
    }

    /// The fix's point, (x, y) + R(θ)·l, as a measurement of the state `x` with
    /// noise σ per coordinate: h, H (∂/∂x, ∂/∂y the identity; ∂/∂θ = R'(θ)·l) and R.
    pub(super) fn fix_measurement(
        &self,
        x: &SVector<f64, STATES>,
        sigma_m: f64,
        gate: Gate,
    ) -> Linearized<STATES, 2> {
        let pose = Pose2::new(x[X], x[Y], x[THETA]);
        let [px, py] = self.fix.point(pose);
        let (s, c) = pose.theta.sin_cos();
        let [lx, ly] = self.fix.lever_arm_m;
        let mut jacobian = SMatrix::<f64, 2, STATES>::zeros();
        jacobian[(0, X)] = 1.0;
        jacobian[(1, Y)] = 1.0;
        jacobian[(0, THETA)] = -s * lx - c * ly;
        jacobian[(1, THETA)] = c * lx - s * ly;
        Linearized {
            predicted: Vector2::new(px, py),
            jacobian,
            noise: Matrix2::identity() * sigma_m.powi(2),
            angular: [false; 2],
            gate,
        }
    }

    /// A position fix behind its gate. A refused fix that agrees with the refused one
    /// before it (their innovations' difference inside the same gate, its covariance
    /// 2σ²) lengthens the run; after `fix_reacquire` of them the filter is the one
    /// that is wrong: the position's variance grows by the squared innovation and the
    /// fix is absorbed ungated.
    /// `learn`: its innovation may teach the fixes' noise.
    pub(super) fn fix_update(&mut self, fix: &PositionFix, learn: bool) {
        let nominal = fix.sigma_m.unwrap_or(self.fix.sigma_m).powi(2);
        let sigma = (nominal * self.noise.fix.scale()).sqrt();
        let x = *self.filter.state().x();
        let m = self.fix_measurement(&x, sigma, self.fix_gate);
        let z = Vector2::new(fix.x_m, fix.y_m);
        let y = [z[0] - m.predicted[0], z[1] - m.predicted[1]];
        let hph = (m.jacobian * self.filter.state().p() * m.jacobian.transpose()).trace();
        match self.filter.update(&m, &z) {
            UpdateOutcome::Accepted { .. } => {
                if learn {
                    self.noise
                        .fix
                        .innovation(y[0] * y[0] + y[1] * y[1], hph, nominal);
                }
                self.diagnostics.fix_accepted += 1;
                self.refused_fixes = RefusedFixes::default();
            }
            UpdateOutcome::Gated { .. } => {
                self.diagnostics.fix_gated += 1;
                let run = &mut self.refused_fixes;
                let d = (y[0] - run.last[0]).hypot(y[1] - run.last[1]);
                let agrees = run.count > 0 && self.fix_gate.admits(d * d / (2.0 * sigma * sigma));
                run.count = if agrees { run.count + 1 } else { 1 };
                run.last = y;
                let reacquire = self.settings.fix_reacquire;
                if reacquire > 0 && run.count >= reacquire {
                    self.reacquire(&m, &z, y[0] * y[0] + y[1] * y[1]);
                }
            }
            // A non-finite fix or a numerical failure: counted by the core, skipped.
            UpdateOutcome::NonFinite | UpdateOutcome::Failed(_) => {}
        }
    }

    /// Widens the position's variance by `spread` m² and absorbs the fix ungated.
    fn reacquire(&mut self, m: &Linearized<STATES, 2>, z: &Vector2<f64>, spread: f64) {
        let belief = self.filter.state();
        let mut p = *belief.p();
        p[(X, X)] += spread;
        p[(Y, Y)] += spread;
        self.filter.set_state(Gaussian::from_parts(*belief.x(), p));
        let ungated = Linearized {
            gate: Gate::OFF,
            ..*m
        };
        // The state is unchanged, so h and H still hold; only S grew.
        if self.filter.update(&ungated, z).is_accepted() {
            self.diagnostics.fix_reacquired += 1;
            self.refused_fixes = RefusedFixes::default();
        }
    }

    /// The compass measures θ + b_c, with the noise learnt: from its spread at rest
    /// (`still`), from its absorbed innovations on the move when `learn`.
    fn compass_update(&mut self, heading: f64, still: bool, learn: bool) {
        let nominal = self.settings.compass_sigma_rad.powi(2);
        if still {
            self.noise.compass.at_rest(heading, nominal, true);
        }
        let (x, p) = (*self.filter.state().x(), self.filter.state().p());
        let predicted = x[THETA] + x[COMPASS_BIAS];
        let hph =
            p[(THETA, THETA)] + 2.0 * p[(THETA, COMPASS_BIAS)] + p[(COMPASS_BIAS, COMPASS_BIAS)];
        let m = scalar(
            predicted,
            &[(THETA, 1.0), (COMPASS_BIAS, 1.0)],
            nominal * self.noise.compass.scale(),
            self.compass_gate,
            true,
        );
        if self.filter.update(&m, &Vector1::new(heading)).is_accepted() {
            if learn && !still {
                let y = odocab_model::wrap_angle(heading - predicted);
                self.noise.compass.innovation(y * y, hph, nominal);
            }
        } else {
            self.diagnostics.compass_gated += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ekf::{Ekf, EkfSettings};
    use crate::Calibration;
    use odocab_model::Vehicle;

    #[test]
    fn the_yaw_scrub_doubles_at_its_travel_angle_and_grows_as_its_fourth_power() {
        // 1 + (β/β_s)⁴ (settings: UMBmark's corners, β ≈ 0.38 at β_s = 0.4, get 1.8
        // times the noise; circles50's 0.23, 1.1 times), either way of steering.
        assert_eq!(lock_scrub(0.0, 0.4), 1.0);
        assert!((lock_scrub(0.4, 0.4) - 2.0).abs() < 1e-15);
        assert!((lock_scrub(-0.4, 0.4) - 2.0).abs() < 1e-15);
        assert!((lock_scrub(0.38, 0.4) - 1.8145).abs() < 1e-4);
        assert!((lock_scrub(0.23, 0.4) - 1.1093).abs() < 1e-4);
    }

    /// H of a fix 1.5 m ahead and 0.4 m right of R is the Jacobian of h (central
    /// differences in x, y and θ; nothing else enters), and h is R's position plus the
    /// lever arm turned by θ.
    #[test]
    fn the_fix_jacobian_is_that_of_the_tracked_point() {
        let cycab = Vehicle::cycab();
        let mut calibration = Calibration::nominal(&cycab);
        calibration.fix.lever_arm_m = [1.5, -0.4];
        let ekf = Ekf::new(&calibration, Pose2::default()).expect("valid");
        let x = SVector::<f64, STATES>::from_column_slice(&[
            3.0, -1.0, 2.2, 1.0, 0.01, 0.0, 0.0, 0.0, 0.0,
        ]);
        let m = ekf.fix_measurement(&x, 2.0, Gate::OFF);
        let (s, c) = 2.2f64.sin_cos();
        assert!((m.predicted[0] - (3.0 + 1.5 * c + 0.4 * s)).abs() < 1e-12);
        assert!((m.predicted[1] - (-1.0 + 1.5 * s - 0.4 * c)).abs() < 1e-12);
        assert_eq!(m.noise, Matrix2::identity() * 4.0);
        for j in 0..STATES {
            let h = 1e-6;
            let (mut up, mut down) = (x, x);
            up[j] += h;
            down[j] -= h;
            let (pu, pd) = (
                ekf.fix_measurement(&up, 2.0, Gate::OFF).predicted,
                ekf.fix_measurement(&down, 2.0, Gate::OFF).predicted,
            );
            for i in 0..2 {
                let numeric = (pu[i] - pd[i]) / (2.0 * h);
                assert!(
                    (m.jacobian[(i, j)] - numeric).abs() < 1e-8,
                    "∂h{i}/∂x{j} = {} against {numeric}",
                    m.jacobian[(i, j)]
                );
            }
        }
    }

    /// F's pose rows are the Jacobian of f (central differences), for the gyro's and
    /// odometry's heading and every state: a sign or a factor wrong in any column
    /// (the distance scale's, the bias's, the gyro scale's…) would show. The slide model
    /// off (no stiffness), since F leaves the slide's own dependence out.
    #[test]
    fn the_pose_rows_of_f_are_the_jacobian_of_the_transition() {
        let cycab = Vehicle::cycab();
        let settings = EkfSettings {
            mass_kg: 0.0,
            cornering_n_per_rad: 0.0,
            ..EkfSettings::default()
        };
        let ekf = Ekf::with_settings(&Calibration::nominal(&cycab), Pose2::default(), settings)
            .expect("valid");
        let geometry = SteerGeometry::unset().at(&cycab, 0.2);
        let x = SVector::<f64, STATES>::from_column_slice(&[
            1.0, -2.0, 0.7, 1.4, 0.004, 0.003, 0.001, 0.02, -0.006,
        ]);
        for heading in [Heading::Gyro(0.35), Heading::Odometry(0.004, 0.003)] {
            let (_, f, _) = ekf.transition(&x, heading, &geometry, 0.002);
            for j in 0..STATES {
                // Large enough that the pose's rounding (1e-16 of a metre) stays
                // below the tolerance, small enough for f's curvature.
                let h = 1e-3 * x[j].abs().max(1e-2);
                let (mut up, mut down) = (x, x);
                up[j] += h;
                down[j] -= h;
                let (xu, ..) = ekf.transition(&up, heading, &geometry, 0.002);
                let (xd, ..) = ekf.transition(&down, heading, &geometry, 0.002);
                for i in 0..3 {
                    let numeric = (xu[i] - xd[i]) / (2.0 * h);
                    let err = (f[(i, j)] - numeric).abs();
                    assert!(
                        err <= 1e-4 * numeric.abs() + 1e-12,
                        "{heading:?}: ∂x{i}/∂x{j} = {} against {numeric}",
                        f[(i, j)]
                    );
                }
            }
        }
    }
}
