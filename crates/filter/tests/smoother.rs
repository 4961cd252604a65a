//! The fixed-lag smoother against the closed form: on a linear Gaussian system the
//! smoothed belief of every frame is the batch least-squares solution over the data
//! up to the pass that settled it (mean: the normal equations; covariance: the inverse
//! of their information matrix).

use nalgebra::{DMatrix, DVector, Matrix1x2, Matrix2, RowVector2, SMatrix, Vector1, Vector2};
use odocab_filter::{ExtendedKalman, FixedLag, Gaussian, LinearMeasurement, Stage};
use odocab_model::{Duration, Time};

/// One frame of a constant-velocity system (position, velocity): its step (0: no time
/// update) and its position reading, if any.
#[derive(Clone, Copy)]
struct Frame {
    dt: f64,
    z: Option<f64>,
}

const Q_ACCEL: f64 = 0.3;
const R_POS: f64 = 0.04;

fn prior() -> Gaussian<2> {
    Gaussian::new(Vector2::new(0.5, -0.2), Matrix2::new(1.0, 0.1, 0.1, 0.5)).expect("valid")
}

fn transition(dt: f64) -> (Matrix2<f64>, Matrix2<f64>) {
    let f = Matrix2::new(1.0, dt, 0.0, 1.0);
    let q = Matrix2::new(dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * Q_ACCEL;
    (f, q)
}

/// A reproducible drive: uneven steps, some of them zero, readings on most frames.
fn frames(n: usize) -> Vec<Frame> {
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|k| {
            let dt = if k == 0 || k % 7 == 3 {
                0.0
            } else {
                0.05 + 0.1 * next()
            };
            let z = (k % 5 != 2).then(|| (k as f64 * 0.1).sin() * 3.0 + 0.4 * (next() - 0.5));
            Frame { dt, z }
        })
        .collect()
}

/// The forward filter's stages.
fn stages(frames: &[Frame]) -> Vec<Stage<2, 1>> {
    let reading =
        LinearMeasurement::<2, 1>::new(Matrix1x2::new(1.0, 0.0), SMatrix::<f64, 1, 1>::new(R_POS));
    let mut ekf = ExtendedKalman::new(prior());
    let mut time = 0.0;
    frames
        .iter()
        .map(|fr| {
            time += fr.dt;
            let predicted = (fr.dt > 0.0).then(|| {
                let (f, q) = transition(fr.dt);
                let x = f * ekf.state().x();
                let top: SMatrix<f64, 1, 2> = f.fixed_rows::<1>(0).into_owned();
                ekf.predict_top_rows(x, &top, &q).expect("finite");
                (*ekf.state(), top)
            });
            if let Some(z) = fr.z {
                assert!(ekf.update(&reading, &Vector1::new(z)).is_accepted());
            }
            Stage {
                time: Time::ZERO + Duration::from_secs_f64(time),
                filtered: *ekf.state(),
                predicted,
            }
        })
        .collect()
}

/// The batch solution over `frames`: for each frame its mean and covariance. A frame
/// without a time update shares the state of the one before.
fn batch(frames: &[Frame]) -> Vec<(Vector2<f64>, Matrix2<f64>)> {
    let mut index = Vec::with_capacity(frames.len());
    let mut states = 0usize;
    for fr in frames {
        if fr.dt > 0.0 || states == 0 {
            states += 1;
        }
        index.push(states - 1);
    }
    let n = 2 * states;
    let mut info = DMatrix::<f64>::zeros(n, n);
    let mut eta = DVector::<f64>::zeros(n);
    // A factor A x − b ~ N(0, W⁻¹), A over the state blocks `blocks`.
    fn add(
        info: &mut DMatrix<f64>,
        eta: &mut DVector<f64>,
        blocks: &[(usize, DMatrix<f64>)],
        b: &DVector<f64>,
        w: &DMatrix<f64>,
    ) {
        for (i, ai) in blocks {
            let atw = ai.transpose() * w;
            for (j, aj) in blocks {
                let mut view = info.view_mut((2 * i, 2 * j), (2, 2));
                view += &atw * aj;
            }
            let mut v = eta.rows_mut(2 * i, 2);
            v += &atw * b;
        }
    }
    let m = |a: Matrix2<f64>| DMatrix::from_column_slice(2, 2, a.as_slice());
    let p0 = prior();
    let p0_inv = p0.p().try_inverse().expect("invertible");
    add(
        &mut info,
        &mut eta,
        &[(0, m(Matrix2::identity()))],
        &DVector::from_column_slice(p0.x().as_slice()),
        &m(p0_inv),
    );
    for (k, fr) in frames.iter().enumerate() {
        if k > 0 && fr.dt > 0.0 {
            let (f, q) = transition(fr.dt);
            let w = q.try_inverse().expect("invertible");
            add(
                &mut info,
                &mut eta,
                &[(index[k - 1], m(-f)), (index[k], m(Matrix2::identity()))],
                &DVector::zeros(2),
                &m(w),
            );
        }
        if let Some(z) = fr.z {
            let h = DMatrix::from_row_slice(1, 2, RowVector2::new(1.0, 0.0).as_slice());
            let w = DMatrix::from_element(1, 1, 1.0 / R_POS);
            let i = index[k];
            let atw = h.transpose() * &w;
            let mut view = info.view_mut((2 * i, 2 * i), (2, 2));
            view += &atw * &h;
            let mut v = eta.rows_mut(2 * i, 2);
            v += &atw * DVector::from_element(1, z);
        }
    }
    let cov = info
        .try_inverse()
        .expect("the information matrix is invertible");
    let mean = &cov * &eta;
    index
        .iter()
        .map(|&i| {
            let x = Vector2::new(mean[2 * i], mean[2 * i + 1]);
            let p = Matrix2::from_fn(|r, c| cov[(2 * i + r, 2 * i + c)]);
            (x, p)
        })
        .collect()
}

fn assert_close(what: &str, smoothed: &Gaussian<2>, expected: &(Vector2<f64>, Matrix2<f64>)) {
    let dx = (smoothed.x() - expected.0).amax();
    let dp = (smoothed.p() - expected.1).amax();
    assert!(
        dx < 1e-9 && dp < 1e-9 * expected.1.amax(),
        "{what}: mean off by {dx:e}, covariance by {dp:e}"
    );
}

#[test]
fn settled_over_the_whole_run_it_is_the_batch_solution() {
    let frames = frames(120);
    let expected = batch(&frames);
    let mut smoother = FixedLag::<2, 1>::new(1e9, [false; 2]);
    for s in stages(&frames) {
        smoother.push(s);
    }
    assert!(
        smoother.pop_settled().is_none(),
        "nothing settles before the lag"
    );
    smoother.finish();
    let mut count = 0;
    while let Some((_, belief)) = smoother.pop_settled() {
        assert_close(&format!("frame {count}"), &belief, &expected[count]);
        count += 1;
    }
    assert_eq!(count, frames.len());
    // The newest frame's smoothed belief is its filtered one; every earlier frame's
    // variance is at most its filtered one.
    let filtered = stages(&frames);
    for (k, s) in filtered.iter().enumerate() {
        assert!(expected[k].1[(0, 0)] <= s.filtered.p()[(0, 0)] * (1.0 + 1e-9));
    }
}

#[test]
fn each_frame_is_settled_on_the_data_up_to_its_pass_with_at_least_the_lag_after_it() {
    let frames = frames(400);
    let stages = stages(&frames);
    let lag = 2.0;
    let mut smoother = FixedLag::<2, 1>::new(lag, [false; 2]);
    let mut settled = 0usize;
    let mut passes = 0;
    for (j, s) in stages.iter().enumerate() {
        smoother.push(*s);
        let mut expected = None;
        while let Some((time, belief)) = smoother.pop_settled() {
            let exp = expected.get_or_insert_with(|| batch(&frames[..=j]));
            assert_eq!(time, stages[settled].time, "settled in order");
            let after = (s.time - time).as_secs_f64();
            assert!(
                after >= lag - 1e-12,
                "frame {settled} settled {after} s before the newest"
            );
            assert_close(
                &format!("frame {settled} at frame {j}"),
                &belief,
                &exp[settled],
            );
            settled += 1;
        }
        passes += usize::from(expected.is_some());
        assert!(smoother.held() <= j + 1);
        let span = (s.time - stages[settled.min(j)].time).as_secs_f64();
        assert!(span < 2.0 * lag + 0.15, "holds {span} s of frames");
    }
    assert!(passes >= 5, "{passes} passes");
    smoother.finish();
    let exp = batch(&frames);
    while let Some((_, belief)) = smoother.pop_settled() {
        assert_close(
            &format!("frame {settled} at the end"),
            &belief,
            &exp[settled],
        );
        settled += 1;
    }
    assert_eq!(settled, frames.len());
}

#[test]
fn an_angle_is_smoothed_across_plus_minus_pi() {
    // One angle, a prediction just below π, the next frame's smoothed value just past
    // it (−π + ε): the correction is the small step between them, not 2π.
    let (pi, eps) = (std::f64::consts::PI, 0.01);
    let g = |x: f64, p: f64| {
        Gaussian::new(SMatrix::<f64, 1, 1>::new(x), SMatrix::<f64, 1, 1>::new(p)).expect("ok")
    };
    let mut smoother = FixedLag::<1, 1>::new(1e9, [true]);
    smoother.push(Stage {
        time: Time::ZERO,
        filtered: g(pi - eps, 1.0),
        predicted: None,
    });
    smoother.push(Stage {
        time: Time::ZERO + Duration::from_secs_f64(1.0),
        filtered: g(-pi + eps, 0.5),
        predicted: Some((g(pi - eps, 2.0), SMatrix::<f64, 1, 1>::new(1.0))),
    });
    smoother.finish();
    let (_, first) = smoother.pop_settled().expect("settled");
    // C = 1/2: half the 2ε step past π.
    let expected = odocab_model::wrap_angle(pi - eps + eps);
    assert!(
        odocab_model::wrap_angle(first.x()[0] - expected).abs() < 1e-12,
        "{}",
        first.x()[0]
    );
}

#[test]
fn the_lag_is_the_one_asked_for() {
    assert_eq!(FixedLag::<2, 1>::new(2.5, [false; 2]).lag_s(), 2.5);
    assert_eq!(FixedLag::<2, 1>::new(0.0, [false; 2]).lag_s(), 0.0);
}

#[test]
fn a_singular_prediction_leaves_its_frame_filtered_and_is_counted() {
    // The second frame's predicted covariance is 0: no gain C can be formed, so the
    // first frame keeps its filtered belief and the step is counted.
    let g = |x: f64, p: f64| {
        Gaussian::new(SMatrix::<f64, 1, 1>::new(x), SMatrix::<f64, 1, 1>::new(p)).expect("ok")
    };
    let mut smoother = FixedLag::<1, 1>::new(1e9, [false]);
    let first = g(1.0, 1.0);
    smoother.push(Stage {
        time: Time::ZERO,
        filtered: first,
        predicted: None,
    });
    smoother.push(Stage {
        time: Time::ZERO + Duration::from_secs_f64(1.0),
        filtered: g(3.0, 0.0),
        predicted: Some((g(2.0, 0.0), SMatrix::<f64, 1, 1>::new(1.0))),
    });
    assert_eq!((smoother.singular_steps(), smoother.held()), (0, 2));
    smoother.finish();
    assert_eq!((smoother.singular_steps(), smoother.held()), (1, 0));
    assert_eq!(smoother.pop_settled().map(|(_, b)| b), Some(first));
    assert_eq!(smoother.pop_settled().map(|(_, b)| b), Some(g(3.0, 0.0)));
}

/// A consumer that takes nothing until the end still gets every frame once, in order:
/// each pass settles its own frames behind those already waiting.
#[test]
fn settled_frames_wait_in_order_for_a_consumer_that_takes_them_late() {
    let frames = frames(400);
    let stages = stages(&frames);
    let mut smoother = FixedLag::<2, 1>::new(2.0, [false; 2]);
    for s in &stages {
        smoother.push(*s);
    }
    smoother.finish();
    let mut times = Vec::new();
    while let Some((time, _)) = smoother.pop_settled() {
        times.push(time);
    }
    let expected: Vec<Time> = stages.iter().map(|s| s.time).collect();
    assert_eq!(times, expected);
    assert_eq!(smoother.held(), 0);
}
