//! Cost of a certified tuning of both channels of the paper's robot over a
//! +50 % inertia range (the target: under 200 ms), and how it grows
//! with the pieces each range is certified in: one (a varying inertia), 11
//! (frozen, 4 % pieces) and 21 (2 % pieces). The grid of gains is fixed
//! (80 points per channel), so the pieces are the dimension that varies.
//!
//! `cargo bench --bench tune`

use adrc::{
    ChannelRequest, Discretization, DisturbanceClass, Goal, InertiaRange, Load, MarginRequirements,
    TuningRequest, VelocityConfig,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn request(pieces: usize) -> TuningRequest<f64> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let load = |jump: f64, bound: f64, noise: f64| Load {
        class: DisturbanceClass::RateAndJumps {
            rate: 0.5 * jump,
            jump,
            dwell: 1.0,
        },
        disturbance_bound: Some(bound),
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: noise,
        inertia: None,
    };
    let range = |b: f64| InertiaRange {
        pieces,
        ..InertiaRange::frozen(b, 1.5 * b)
    };
    TuningRequest {
        period: paper.period,
        discretization: Discretization::ZeroOrderHold,
        mixer: paper.mixer,
        conditioning: paper.conditioning,
        angular: ChannelRequest {
            inertia: range(paper.angular.inertia),
            load: load(1.0, 2.0, 0.005),
        },
        linear: ChannelRequest {
            inertia: range(paper.linear.inertia),
            load: load(5.0, 10.0, 0.02),
        },
        noise_share: 0.1,
        goal: Goal::SmallestError,
        margins: MarginRequirements::default(),
        actuator: Default::default(),
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("tune");
    g.sample_size(10);
    for pieces in [1, 11, 21] {
        let r = request(pieces);
        g.bench_function(format!("pieces_{pieces}"), |b| {
            b.iter(|| black_box(black_box(&r).tune().unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
