//! Cost of the channel certificate over a range of true inertia
//! ([`AdrcConfig::range_compatibility`](adrc::AdrcConfig::range_compatibility))
//! against the nominal sampled certificate of the same channel, in the
//! same run (the target: one channel over a range within 2 ms).
//!
//! `cargo bench --bench range`
//!
//! Cases: the paper's linear channel (7.7 kg) carrying up to 50 % more,
//! frozen (11 pieces of 4 %) and varying (one piece); and the nominal
//! sampled test it reduces to with the controller's own inertia.

use adrc::{DisturbanceClass, InertiaRange, SaturationQuery, VelocityConfig};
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
