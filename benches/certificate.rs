//! Cost of a full certificate for one channel (all uniform bounds plus the
//! saturation-compatibility test, one call), against a fixed-step baseline
//! computing just one of its integrals.
//!
//! `cargo bench --bench certificate`
//!
//! The baseline propagates `e^{Φt}B` exactly on a uniform grid and applies
//! the trapezoid rule to `|e(t)|` for the paper's stiff Section 4.1 loop
//! (poles from −10 to −10⁴): the step must resolve the fast pole, the
//! horizon the slow one. Its error against the certificate's value is
//! printed once, so the ratio compares like with like.

use adrc::{ClosedLoop, DisturbanceClass, SaturationQuery, VelocityConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{RowVector4, Vector4};
use std::hint::black_box;

fn uniform_grid_l1(lp: &ClosedLoop<f64>, dt: f64, end: f64) -> f64 {
    // e^{Φ dt} by a long Taylor series (‖Φ dt‖ ≤ 0.02 here)
    let a = lp.phi() * dt;
    let mut step = nalgebra::Matrix4::identity();
    let mut term = nalgebra::Matrix4::identity();
    for i in 1..20 {
        term = term * a / f64::from(i);
        step += term;
    }
    let row = RowVector4::new(0.0, 1.0, 0.0, 0.0);
    let mut v: Vector4<f64> = lp.input();
    let mut prev = (row * v)[0].abs();
    let mut sum = 0.0;
    let n = (end / dt) as usize;
    for _ in 0..n {
        v = step * v;
        let now = (row * v)[0].abs();
        sum += 0.5 * dt * (prev + now);
        prev = now;
    }
    sum
}

fn bench(c: &mut Criterion) {
    let d2 = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: std::f64::consts::PI,
    };
    let stiff = ClosedLoop::new(0.2, 82.0, 800.0, 10_500.0, 1e6).unwrap();
    let robot = VelocityConfig::<f64>::paper_experiment()
        .angular
        .closed_loop()
        .unwrap();
    let query = |limit| SaturationQuery {
        class: d2,
        disturbance_bound: Some(2.0),
        input_limit: limit,
        initial_error: 1.0,
        initial_estimation_error: [0.01, 0.01],
    };

    let exact = stiff
        .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1.0 })
        .unwrap()
        .tracking;
    let (dt, end) = (2e-6, 5.0);
    let naive = uniform_grid_l1(&stiff, dt, end);
    eprintln!(
        "baseline ∫|e| with dt = {dt} s over {end} s: {naive:.9e}, certificate {exact:.9e}, \
         relative difference {:.1e}",
        (naive - exact).abs() / exact
    );

    let mut group = c.benchmark_group("certificate");
    group.bench_function("section_4_1_stiff_loop", |b| {
        b.iter(|| black_box(stiff.compatibility(black_box(&query(5.0))).unwrap()))
    });
    group.bench_function("paper_robot_angular", |b| {
        b.iter(|| black_box(robot.compatibility(black_box(&query(24.17))).unwrap()))
    });
    group.sample_size(10);
    group.bench_function("baseline_uniform_grid_one_integral", |b| {
        b.iter(|| black_box(uniform_grid_l1(black_box(&stiff), dt, end)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
