//! Cost of the channel certificate over a range of true inertia
//! ([`AdrcConfig::range_compatibility`](adrc::AdrcConfig::range_compatibility))
//! against the nominal sampled certificate of the same channel, in the
//! same run (the targets: one channel over a range within 2 ms however
//! many pieces, the robot's track verdict within 100 µs).
//!
//! `cargo bench --bench range`
//!
//! Cases: the paper's linear channel (7.7 kg) carrying up to 50 % more,
//! frozen (11 pieces of 4 %, and 64 pieces, certified as 16 sets refined
//! where the worst case sits; and 64 pieces from half to twice its mass,
//! the most certificates a range takes) and varying (one piece); the
//! nominal sampled test it reduces to with the controller's own inertia;
//! and the paper robot's track verdict at its nominal inertias.

use adrc::{DisturbanceClass, InertiaRange, Load, SaturationQuery, VelocityConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let config = VelocityConfig::<f64>::paper_experiment();
    let ch = config.linear;
    let t = config.period;
    let query = SaturationQuery {
        class: DisturbanceClass::RateAndJumps {
            rate: 2.0,
            jump: 5.0,
            dwell: 0.5,
        },
        disturbance_bound: Some(10.0),
        input_limit: 83.3,
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
    };
    let frozen = InertiaRange::frozen(7.7, 1.5 * 7.7);
    let varying = InertiaRange::varying(7.7, 1.5 * 7.7);
    let sampled = ch.sampled_loop(t).unwrap();
    let mut g = c.benchmark_group("range");
    g.bench_function("nominal_sampled", |b| {
        b.iter(|| black_box(sampled.compatibility(black_box(&query)).unwrap()))
    });
    g.bench_function("frozen_11_pieces", |b| {
        b.iter(|| {
            black_box(
                ch.range_compatibility(t, black_box(&query), 0.01, &frozen)
                    .unwrap(),
            )
        })
    });
    g.bench_function("varying_1_piece", |b| {
        b.iter(|| {
            black_box(
                ch.range_compatibility(t, black_box(&query), 0.01, &varying)
                    .unwrap(),
            )
        })
    });
    let pieces_64 = InertiaRange {
        pieces: 64,
        ..frozen
    };
    g.bench_function("frozen_64_pieces", |b| {
        b.iter(|| {
            black_box(
                ch.range_compatibility(t, black_box(&query), 0.01, &pieces_64)
                    .unwrap(),
            )
        })
    });
    // a range four times wide in 64 pieces: every halving spent, the most
    // certificates a range takes (29)
    let wide = InertiaRange {
        min: 0.5 * 7.7,
        max: 2.0 * 7.7,
        pieces: 64,
    };
    g.bench_function("frozen_64_pieces_wide", |b| {
        b.iter(|| {
            black_box(
                ch.range_compatibility(t, black_box(&query), 0.01, &wide)
                    .unwrap(),
            )
        })
    });
    // the controller-level verdict of the paper's robot, nominal inertias
    let load = |jump: f64, bound: f64| Load {
        class: DisturbanceClass::RateAndJumps {
            rate: 0.5 * jump,
            jump,
            dwell: 1.0,
        },
        disturbance_bound: Some(bound),
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: 0.005,
        inertia: None,
    };
    let (angular, linear) = (load(1.0, 2.0), load(5.0, 10.0));
    g.bench_function("track_verdict_nominal", |b| {
        b.iter(|| {
            black_box(
                config
                    .track_compatibility(black_box(&angular), &linear)
                    .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
