//! Cost of the robustness margins: one channel's margins over a ±25 %
//! inertia range, and one tuning of both channels of the paper's robot over
//! ±25 % ranges with the default margin requirements, beside the same
//! tuning without them (the tuner as it was) as the baseline.
//!
//! `cargo bench --bench margins`

use adrc::{
    ChannelRequest, Discretization, DisturbanceClass, Goal, InertiaRange, Load, MarginRequirements,
    TuningRequest, VelocityConfig,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn request(margins: MarginRequirements<f64>) -> TuningRequest<f64> {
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
    let range = |b: f64| InertiaRange::frozen(0.75 * b, 1.25 * b);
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
        margins,
        actuator: Default::default(),
    }
}

fn bench(c: &mut Criterion) {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let j = paper.angular.inertia;
    let mut g = c.benchmark_group("margins");
    g.bench_function("one_channel_25_percent", |b| {
        b.iter(|| {
            black_box(
                black_box(&paper.angular)
                    .margins(paper.period, 0.75 * j, 1.25 * j)
                    .unwrap(),
            )
        })
    });
    g.finish();
    let mut g = c.benchmark_group("tune_25_percent");
    g.sample_size(10);
    for (name, m) in [
        ("with_margins", MarginRequirements::default()),
        ("without_margins", MarginRequirements::none()),
    ] {
        let r = request(m);
        g.bench_function(name, |b| {
            b.iter(|| black_box(black_box(&r).tune().unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
