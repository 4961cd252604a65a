//! The checker on the largest procedure shipped (`config/procedures/hour.toml`: twenty
//! laps of `mixed`) and on `manual`, against compiling the hour, measured in the same
//! run: a vehicle does both when it loads a procedure file.
//!
//! `cargo bench -p odocab-runtime --bench verify`

use criterion::{criterion_group, criterion_main, Criterion};
use odocab_runtime::procedure::{shipped, Automaton, Description};
use odocab_runtime::verify::check;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let text = include_str!("../../../config/procedures/hour.toml");
    let hour = Description::from_toml(text).expect("hour.toml");
    let compiled = Automaton::compile(&hour, &shipped::description).expect("compiles");
    let manual = shipped::automaton("manual").expect("manual");
    let mut g = c.benchmark_group("verify");
    g.sample_size(10);
    g.bench_function("compile hour", |b| {
        b.iter(|| {
            Automaton::compile(black_box(&hour), &shipped::description).map(|a| a.steps.len())
        })
    });
    g.bench_function("check hour", |b| {
        b.iter(|| check(black_box(&compiled)).states)
    });
    g.bench_function("check manual", |b| {
        b.iter(|| check(black_box(&manual)).states)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
