//! The Allan deviation on synthetic noise with closed-form answers: white rate noise of
//! σ per sample at rate f has N = σ/√f and σ(τ) = N/√τ; a rate random walk K has
//! σ(τ) = K·√(τ/3). Our own generator (splitmix64, Box–Muller), independent of the
//! simulator.

use odocab_calib::allan::{analyze, cluster_sizes, overlapping_adev};

mod common;

use common::Rng;

/// `seconds` of rates at `rate_hz`: white noise N (°/√s) plus a bias walking with K
/// (°/s/√s), plus a constant bias.
fn recording(n_white: f64, k_walk: f64, rate_hz: f64, seconds: f64, seed: u64) -> Vec<f64> {
    let mut rng = Rng(seed);
    let dt = 1.0 / rate_hz;
    let sigma = n_white * rate_hz.sqrt();
    let mut bias = 0.3;
    (0..(seconds * rate_hz) as usize)
        .map(|_| {
            bias += k_walk * dt.sqrt() * rng.normal();
            bias + sigma * rng.normal()
        })
        .collect()
}

#[test]
fn white_noise_and_rate_random_walk_are_recovered() {
    // A vibrating gyro of the seed's class: 1.2 °/√h, 1080 °/h/√h (the simulator's
    // default walk); one hour at 500 Hz.
    let (n, k) = (0.02, 5e-3);
    for seed in 1..=6 {
        let y = recording(n, k, 500.0, 3600.0, seed);
        let r = analyze(&y, 0.002).expect("analyzed");
        let arw = r.angle_random_walk_deg_per_sqrt_h;
        assert!(
            (arw / (n * 60.0) - 1.0).abs() < 0.05,
            "seed {seed}: ARW {arw}"
        );
        let rrw = r
            .rate_random_walk_deg_per_h_per_sqrt_h
            .expect("a +1/2 slope");
        assert!(
            (rrw / (k * 216_000.0) - 1.0).abs() < 0.25,
            "seed {seed}: RRW {rrw}"
        );
        // No flicker was generated: the flat is the crossing of the two slopes, whose
        // minimum is σ = √(2·N·K/√3)… read as B = σ_min / 0.664.
        let b = r.bias_instability_deg_per_h.expect("a minimum");
        let sigma_min = (2.0 * n * k / 3f64.sqrt()).sqrt() * 3600.0;
        assert!(
            (b * 0.664 / sigma_min - 1.0).abs() < 0.15,
            "seed {seed}: B {b}"
        );
    }
}

#[test]
fn pure_white_noise_follows_minus_one_half() {
    let n = 0.01;
    let y = recording(n, 0.0, 100.0, 3600.0, 9);
    let r = analyze(&y, 0.01).expect("analyzed");
    for (t, a) in r.tau_s.iter().zip(&r.adev_dps) {
        if *t <= 100.0 {
            let expected = n / t.sqrt();
            assert!((a / expected - 1.0).abs() < 0.1, "τ {t}: {a} vs {expected}");
        }
    }
    assert!((r.angle_random_walk_deg_per_sqrt_h / (n * 60.0) - 1.0).abs() < 0.03);
    let section = r.to_noise_section("test".into());
    assert_eq!(
        section.angle_random_walk_deg_per_sqrt_h,
        r.angle_random_walk_deg_per_sqrt_h
    );
}

/// The cumulative-sum form against the definition computed directly from cluster
/// averages (every overlapping pair of adjacent clusters).
#[test]
fn cumulative_sums_match_the_definition() {
    let y = recording(0.05, 1e-2, 50.0, 60.0, 4);
    let tau0 = 0.02;
    let ms = cluster_sizes(y.len());
    let fast = overlapping_adev(&y, tau0, &ms).expect("no worker panics");
    for (&m, d) in ms.iter().zip(&fast) {
        let n = y.len() + 1 - 2 * m;
        let mean = |k: usize| y[k..k + m].iter().sum::<f64>() / m as f64;
        let s: f64 = (0..n).map(|k| (mean(k + m) - mean(k)).powi(2)).sum();
        let direct = (s / (2.0 * n as f64)).sqrt();
        assert!((d / direct - 1.0).abs() < 1e-9, "m {m}: {d} vs {direct}");
    }
}
