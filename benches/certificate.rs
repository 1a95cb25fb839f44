//! Cost of a full certificate for one channel (the saturation-compatibility
//! test: three impulse responses with dwell windows plus six transient
//! peaks, one call), continuous and sampled.
//!
//! `cargo bench --bench certificate`
//!
//! Cases: the paper's robot (angular channel, Section 5), the stiff Section
//! 4.1 loop (observer poles at −500 and −10⁴), a slow sampled loop
//! (`ω_c = 1.5e-4` rad/s at `T = 0.01` s), and the slowest loops that
//! `cert_cost -- scan` found (`hostile`): continuous, a lightly damped
//! observer (`ζ_o = 0.13`) ringing while an overdamped controller decays
//! about as slowly; sampled, a forward-Euler observer left with a discrete
//! damping near 0.003, ringing for 1100 periods over a slow ringing
//! controller; the slowest continuous loop a wider scan found (`coupled`):
//! controller and observer poles nearly coinciding (`ω ≈ 2.87e-3` rad/s,
//! `ζ ≈ 0.09` both), so the loop is not decoupled; and the slowest sampled
//! one (`beating`, `cert_cost -- scan 300 42 near`): controller and observer
//! at one frequency, `ζ ≈ 0.01`, beating, so that the walk spends its
//! budget and the rest is bounded in closed form.
//!
//! # The previous method, as recorded
//! The crate's first certificate method (modal decoupling with
//! pole-collision extrapolation, and sample-by-sample sums for the sampled
//! loop) was unsound near coinciding poles and has been removed. Its cost on
//! the same loops, measured in one run beside this method on this project's
//! two-core machine (wall time): robot 15.8 µs, stiff 16.3 µs, hostile
//! 404 µs, coupled 932 µs (continuous); robot 2.0 ms, slow 4.5 s, hostile
//! 0.07 s, beating 0.05 s (sampled). Against this bench's figures (12-71 µs
//! for the same loops) that is the ratio the method change bought.

use adrc::{
    Actuator, AdrcConfig, ClosedLoop, Discretization, DisturbanceClass, ObserverGains, PiGains,
    SampledLoop, SaturationQuery, VelocityConfig,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let class = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: std::f64::consts::PI,
    };
    let query = |limit| SaturationQuery {
        class,
        disturbance_bound: Some(2.0),
        input_limit: limit,
        initial_error: 1.0,
        initial_estimation_error: [0.01, 0.01],
    };
    let robot = VelocityConfig::<f64>::paper_experiment()
        .angular
        .closed_loop()
        .unwrap();
    let stiff = ClosedLoop::new(0.2, 82.0, 800.0, 10_500.0, 1e6).unwrap();

    let robot_sampled = VelocityConfig::<f64>::paper_experiment()
        .angular
        .sampled_loop(0.01)
        .unwrap();
    let (wc, wo, t) = (1.5e-4, 10.0, 0.01);
    let (kp, ki) = (2.0 * wc, wc * wc);
    let slow = SampledLoop::new(1.0, kp, ki, t, 2.0 * wo * t, wo * wo * t);
    // `(b, ω_c, ω_o, ζ_c, ζ_o)` to gains
    let gains = |b: f64, wc: f64, wo: f64, zc: f64, zo: f64| {
        (
            b,
            2.0 * zc * wc * b,
            wc * wc * b,
            2.0 * zo * wo,
            wo * wo * b,
        )
    };
    let hostile_numbers = gains(0.0579, 0.337, 0.618, 2.08, 0.127);
    let (b, kp, ki, l, eta) = hostile_numbers;
    let hostile = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
    let coupled_numbers = (33.2077, 0.0173557, 2.72783e-4, 5.10586e-4, 2.72581e-4);
    let (b, kp, ki, l, eta) = coupled_numbers;
    let coupled = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
    let (b, kp, ki, l, eta) = gains(1.0, 0.02415, 19.22, 0.1, 0.1);
    let hostile_sampled = SampledLoop::new(b, kp, ki, t, l * t, eta * t);
    let (b, kp, ki, l, eta) = gains(
        0.413_604_8,
        0.723_470_83,
        0.723_470_83,
        0.011_137_69,
        0.007_402_1,
    );
    let beating_sampled = SampledLoop::new(b, kp, ki, t, l * t, eta * t);

    let mut g = c.benchmark_group("certificate");
    g.bench_function("continuous_robot_new", |b| {
        b.iter(|| black_box(robot.compatibility(black_box(&query(24.17))).unwrap()))
    });
    g.bench_function("continuous_stiff_new", |b| {
        b.iter(|| black_box(stiff.compatibility(black_box(&query(5.0))).unwrap()))
    });
    g.bench_function("sampled_robot_new", |b| {
        b.iter(|| {
            black_box(
                robot_sampled
                    .compatibility(black_box(&query(24.17)))
                    .unwrap(),
            )
        })
    });
    g.bench_function("sampled_slow_new", |b| {
        b.iter(|| black_box(slow.compatibility(black_box(&query(24.17))).unwrap()))
    });
    g.bench_function("continuous_hostile_new", |b| {
        b.iter(|| black_box(hostile.compatibility(black_box(&query(24.17))).unwrap()))
    });
    g.bench_function("continuous_coupled_new", |b| {
        b.iter(|| black_box(coupled.compatibility(black_box(&query(24.17))).unwrap()))
    });
    g.bench_function("sampled_hostile_new", |b| {
        b.iter(|| {
            black_box(
                hostile_sampled
                    .compatibility(black_box(&query(24.17)))
                    .unwrap(),
            )
        })
    });
    g.bench_function("sampled_beating_new", |b| {
        b.iter(|| {
            black_box(
                beating_sampled
                    .compatibility(black_box(&query(24.17)))
                    .unwrap(),
            )
        })
    });
    g.finish();

    // the loop with a declared actuator path against the delay and the lag,
    // beside the 4×4 engine on the same loop: the paper's angular channel
    // (slowest mode 1.2e-3 per sample) and a tuned one (ω_c 3, ω_o 15 rad/s,
    // 45 kg at 50 Hz)
    let mut g = c.benchmark_group("actuated");
    let paper = VelocityConfig::<f64>::paper_experiment().angular;
    let tuned = AdrcConfig {
        inertia: 45.0,
        controller: PiGains::Bandwidth { omega_c: 3.0 },
        observer: ObserverGains::Bandwidth { omega_o: 15.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    for (name, cfg, t) in [("robot", paper, 0.01), ("tuned", tuned, 0.02)] {
        let ideal = cfg.sampled_loop(t).unwrap();
        g.bench_function(format!("{name}_4x4"), |b| {
            b.iter(|| black_box(ideal.compatibility(black_box(&query(24.17))).unwrap()))
        });
        for delay in [0, 1, 2, 4] {
            for lag in [None, Some(0.01)] {
                let mut cfg = cfg;
                cfg.actuator = Actuator { delay, lag };
                let lp = cfg.actuated_loop(t).unwrap();
                let lag = if lag.is_some() { "_lag" } else { "" };
                g.bench_function(format!("{name}_d{delay}{lag}"), |b| {
                    b.iter(|| black_box(lp.compatibility(black_box(&query(24.17))).unwrap()))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
