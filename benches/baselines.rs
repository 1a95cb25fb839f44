//! One two-channel velocity step of the crate against two bare loops of
//! `pid` 4 and two first-order channels of `ladrc-no-std` 0.2, in the same
//! closed-loop harness (see `benches/harness/mod.rs`), with the ratios to
//! `pid` printed at the end.
//!
//! `cargo bench --bench baselines`
//!
//! Criterion reports times; after it, every configuration is timed again in
//! this process, interleaved over several rounds (best round kept), and the
//! ratio of its wall time per step to that of `pid` in f64 is printed. These
//! are wall-time ratios from one run: on a shared machine they move by tens
//! of percent between runs, which is why `scripts/instructions.sh` counts
//! instructions as well.

mod harness;

use std::hint::black_box;
use std::time::Instant;

use adrc::Discretization;
use criterion::{criterion_group, Criterion};
use harness::{ClosedLoop, LadrcPair, PidPair, TwoLoops, CONFIGS};
use pid::Pid;

/// Criterion measurement of one configuration: one closed-loop sample per
/// iteration, the loop's state carried across iterations.
fn bench_one<T, L>(c: &mut Criterion, name: &str, mut controller: L)
where
    T: nalgebra::RealField + Copy,
    L: TwoLoops<T>,
{
    let mut plant = ClosedLoop::<T>::new();
    c.bench_function(&format!("two_loops/{name}"), |b| {
        b.iter(|| plant.sample(black_box(&mut controller)))
    });
}

fn bench(c: &mut Criterion) {
    use harness::{adrc, pi};
    bench_one(c, "pid_f64", PidPair::<Pid<f64>>::paper());
    bench_one(c, "pid_f32", PidPair::<Pid<f32>>::paper());
    bench_one(c, "ladrc_f32", LadrcPair::paper());
    bench_one(
        c,
        "adrc_zoh_f64",
        adrc::<f64>(Discretization::ZeroOrderHold),
    );
    bench_one(
        c,
        "adrc_euler_f64",
        adrc::<f64>(Discretization::ForwardEuler),
    );
    bench_one(c, "pi_f64", pi::<f64>());
    bench_one(
        c,
        "adrc_zoh_f32",
        adrc::<f32>(Discretization::ZeroOrderHold),
    );
    bench_one(
        c,
        "adrc_euler_f32",
        adrc::<f32>(Discretization::ForwardEuler),
    );
    bench_one(c, "pi_f32", pi::<f32>());
}

criterion_group!(benches, bench);

/// Steps per timed round of the summary.
const STEPS: u32 = 2_000_000;
/// Rounds, interleaved across configurations; the best is kept.
const ROUNDS: usize = 7;

/// Wall time per step of every configuration, timed in this process.
fn summary() {
    let mut best = [f64::INFINITY; CONFIGS.len()];
    for _ in 0..ROUNDS {
        for (i, name) in CONFIGS.iter().enumerate() {
            let start = Instant::now();
            black_box(harness::run_named(black_box(name), STEPS));
            let ns = start.elapsed().as_secs_f64() * 1e9 / f64::from(STEPS);
            best[i] = best[i].min(ns);
        }
    }
    let reference = CONFIGS
        .iter()
        .position(|&n| n == "pid_f64")
        .map(|i| best[i])
        .expect("pid_f64 is measured");
    println!();
    println!(
        "wall-time ratio in one run (best of {ROUNDS} rounds of {STEPS} closed-loop steps; \
         noisy shared machine), against two `pid` 4 PI loops in f64:"
    );
    println!("{:<16} {:>10} {:>8}", "configuration", "ns/step", "ratio");
    for (name, ns) in CONFIGS.iter().zip(best) {
        println!("{name:<16} {ns:>10.2} {:>7.2}x", ns / reference);
    }
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // `cargo test --benches` runs this binary with `--bench` absent: skip
    // the long summary there
    if std::env::args().any(|a| a == "--bench") {
        summary();
    }
}
