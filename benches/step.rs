//! Cost of one `VelocityController::step`, ADRC against the PI baseline on
//! the same mixer: the ratio is the price of the observers.
//!
//! `cargo bench --bench step`

use adrc::{Discretization, PiConfig, Velocities, VelocityConfig, VelocityController};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn inputs(k: u32) -> (Velocities<f64>, Velocities<f64>) {
    let s = f64::from(k % 1000) * 1e-3;
    (
        Velocities {
            linear: 0.3,
            angular: 0.628,
        },
        Velocities {
            linear: 0.29 + 0.01 * s,
            angular: 0.62 - 0.01 * s,
        },
    )
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    let mut pi: VelocityController<f64, adrc::Pi<f64>> =
        VelocityController::new(&VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline())
            .unwrap();
    let mut k = 0;
    group.bench_function("pi_baseline", |b| {
        b.iter(|| {
            k += 1;
            let (r, y) = inputs(k);
            black_box(pi.step(black_box(r), black_box(y)))
        })
    });
    for (name, discretization) in [
        ("adrc_euler", Discretization::ForwardEuler),
        ("adrc_zoh", Discretization::ZeroOrderHold),
    ] {
        let mut config = VelocityConfig::<f64>::paper_experiment();
        config.angular.discretization = discretization;
        config.linear.discretization = discretization;
        let mut adrc = VelocityController::new(&config).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                let (r, y) = inputs(k);
                black_box(adrc.step(black_box(r), black_box(y)))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
