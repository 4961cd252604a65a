//! One predict + update of the EKF core, for a 4-state and a 6-state filter with one
//! scalar measurement, against the same step written with heap-allocated `DMatrix`
//! (the textbook way, and what a dynamically-sized filter library does), in the same run.
//!
//! The Joseph form's covariance update, through I − KH against its rank-1 form; the
//! time update of a 9-state filter through the full F P Fᵀ against its pose-rows form.
//!
//! `cargo bench -p odocab-filter --bench kalman`

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use odocab_filter::{ExtendedKalman, Gate, Gaussian, LinearMeasurement};
use std::hint::black_box;

/// A constant-velocity-like transition: F = I + dt on the superdiagonal.
fn transition<const N: usize>() -> SMatrix<f64, N, N> {
    let mut f = SMatrix::<f64, N, N>::identity();
    for i in 0..N - 1 {
        f[(i, i + 1)] = 0.002;
    }
    f
}

fn bench_static<const N: usize>(c: &mut Criterion, name: &str) {
    let f = transition::<N>();
    let q = SMatrix::<f64, N, N>::identity() * 1e-6;
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[N - 1] = 1.0;
    let m = LinearMeasurement::new(h, SMatrix::<f64, 1, 1>::new(1e-4))
        .with_gate(Gate::threshold(1e6).unwrap_or(Gate::OFF));
    let start = Gaussian::new(SVector::<f64, N>::zeros(), SMatrix::identity());
    let Ok(start) = start else { return };
    let mut ekf = ExtendedKalman::new(start);
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let z = SVector::<f64, 1>::new(f64::from(k % 100) * 1e-3);
            let x_new = f * ekf.state().x();
            let _ = ekf.predict(x_new, black_box(&f), black_box(&q));
            black_box(ekf.update(black_box(&m), &z))
        })
    });
}

/// The same step with `DMatrix`: predict, S, Cholesky, gain, Joseph form, symmetrize.
struct Dynamic {
    x: DVector<f64>,
    p: DMatrix<f64>,
}

impl Dynamic {
    fn step(
        &mut self,
        f: &DMatrix<f64>,
        q: &DMatrix<f64>,
        h: &DMatrix<f64>,
        r: &DMatrix<f64>,
        z: &DVector<f64>,
    ) -> f64 {
        self.x = f * &self.x;
        let p = f * &self.p * f.transpose() + q;
        self.p = (&p + p.transpose()) * 0.5;
        let y = z - h * &self.x;
        let hp = h * &self.p;
        let s = &hp * h.transpose() + r;
        let Some(chol) = s.cholesky() else {
            return f64::NAN;
        };
        let nis = y.dot(&chol.solve(&y));
        let k = chol.solve(&hp).transpose();
        self.x += &k * &y;
        let n = self.x.len();
        let i_kh = DMatrix::<f64>::identity(n, n) - &k * h;
        let p = &i_kh * &self.p * i_kh.transpose() + &k * r * k.transpose();
        self.p = (&p + p.transpose()) * 0.5;
        nis
    }
}

fn bench_dynamic<const N: usize>(c: &mut Criterion, name: &str) {
    let f = DMatrix::from_column_slice(N, N, transition::<N>().as_slice());
    let q = DMatrix::<f64>::identity(N, N) * 1e-6;
    let mut h = DMatrix::<f64>::zeros(1, N);
    h[N - 1] = 1.0;
    let r = DMatrix::from_element(1, 1, 1e-4);
    let mut filter = Dynamic {
        x: DVector::zeros(N),
        p: DMatrix::identity(N, N),
    };
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let z = DVector::from_element(1, f64::from(k % 100) * 1e-3);
            black_box(filter.step(black_box(&f), black_box(&q), black_box(&h), &r, &z))
        })
    });
}

fn ekf_step(c: &mut Criterion) {
    bench_static::<4>(c, "ekf_step/static/4x1");
    bench_dynamic::<4>(c, "ekf_step/dmatrix/4x1");
    bench_static::<6>(c, "ekf_step/static/6x1");
    bench_dynamic::<6>(c, "ekf_step/dmatrix/6x1");
}

/// The Joseph-form covariance update of one scalar measurement on `ekf`'s 8 states:
/// the product through I − KH (the code before) against the rank-1 form now in
/// `ExtendedKalman::update` (`odocab_filter::joseph`), in the same run.
fn joseph_update(c: &mut Criterion) {
    const N: usize = 8;
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 * 0.01);
    let p = l * l.transpose() + SMatrix::<f64, N, N>::identity() * 1e-3;
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[2] = 1.0;
    h[5] = -0.3;
    let r = SMatrix::<f64, 1, 1>::new(1e-4);
    let hp = h * p;
    let s = hp * h.transpose() + r;
    let k = hp.transpose() / s[(0, 0)];
    let mut group = c.benchmark_group("joseph_8_states_1_measurement");
    group.bench_function("through I - KH (before)", |b| {
        b.iter(|| {
            let (p, h, k, r) = (black_box(&p), black_box(&h), black_box(&k), black_box(&r));
            let i_kh = SMatrix::<f64, N, N>::identity() - k * h;
            black_box(i_kh * p * i_kh.transpose() + k * r * k.transpose())
        })
    });
    group.bench_function("rank-1 form (now)", |b| {
        b.iter(|| {
            let (p, h, k, r) = (black_box(&p), black_box(&h), black_box(&k), black_box(&r));
            black_box(odocab_filter::joseph(p, &(h * p), h, k, r))
        })
    });
    group.finish();
}

/// The time update of `ekf`'s 9 states, whose F is the identity but in the pose's three
/// rows: the full F P Fᵀ (the code before) against the product in that structure
/// (`ExtendedKalman::predict_top_rows`), in the same run, on the same F and P.
fn predict_structure(c: &mut Criterion) {
    const N: usize = 9;
    let l = SMatrix::<f64, N, N>::from_fn(|i, j| ((i * 5 + j * 3) % 7) as f64 * 0.01);
    let p = l * l.transpose() + SMatrix::<f64, N, N>::identity() * 1e-3;
    let top = SMatrix::<f64, 3, N>::from_fn(|i, j| match (i, j) {
        (i, j) if i == j => 1.0,
        (0, 2) => -0.003,
        (1, 2) => 0.002,
        (_, 3) => 0.002,
        (_, j) if j > 3 => 1e-4 * j as f64,
        _ => 0.0,
    });
    let mut f = SMatrix::<f64, N, N>::identity();
    f.fixed_view_mut::<3, N>(0, 0).copy_from(&top);
    let q = SMatrix::<f64, N, N>::identity() * 1e-8;
    let Ok(start) = Gaussian::new(SVector::<f64, N>::zeros(), p) else {
        return;
    };
    let x = *start.x();
    let mut group = c.benchmark_group("predict_9_states");
    group.bench_function("full F P F^T (before)", |b| {
        b.iter(|| {
            let mut ekf = ExtendedKalman::new(start);
            let _ = ekf.predict(x, black_box(&f), black_box(&q));
            black_box(ekf)
        })
    });
    group.bench_function("pose rows only (now)", |b| {
        b.iter(|| {
            let mut ekf = ExtendedKalman::new(start);
            let _ = ekf.predict_top_rows(x, black_box(&top), black_box(&q));
            black_box(ekf)
        })
    });
    group.finish();
}

criterion_group!(benches, ekf_step, joseph_update, predict_structure);
criterion_main!(benches);
