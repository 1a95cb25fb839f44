//! Cost of the certificates: one case repeated, for callgrind, or
//! a scan over random loops for the slowest call.
//!
//! `cargo run --release --example cert_cost -- case <name> <N> [dwell]`
//! runs the named case's certificate `N` times (`list` names the cases;
//! with a dwell, the compatibility test for `RateAndJumps` with that
//! dwell); `-- show <name> [dwell]` prints its certificates, to compare two
//! builds; `-- scan <count> [seed]` draws loops as tests/soundness.rs does (`b` over
//! four decades, the controller's and observer's natural frequencies over
//! six each, damping 0.1 to 3), continuous and sampled at `T = 0.01` with a
//! forward-Euler observer, times `ultimate_bounds` and `compatibility` on
//! each (the least of three runs) and prints the slowest calls; `-- scan
//! <count> <seed> near` draws loops whose poles nearly coincide and ring
//! lightly instead (`ω_o = ω_c(1 + δ)`, `δ` from 1e-9 to 0.1, `ζ_c` from
//! 0.01 to 0.3, `ζ_o` within half of it). `-- range <name> <N>` runs a
//! range certificate of the paper's robot `N` times (`range list` names
//! them: the linear channel carrying up to 50 % more in 11 and 64 pieces,
//! from half to twice its mass in 64, its nominal test, and the robot's
//! track verdict at its nominal inertias).

use adrc::{
    ClosedLoop, DisturbanceClass, InertiaRange, Load, SampledLoop, SaturationQuery, VelocityConfig,
};
use std::hint::black_box;
use std::time::Instant;

const CLASS: DisturbanceClass<f64> = DisturbanceClass::RateAndJumps {
    rate: 10.0,
    jump: 1.0,
    dwell: std::f64::consts::PI,
};

fn query(limit: f64) -> SaturationQuery<f64> {
    SaturationQuery {
        class: CLASS,
        disturbance_bound: Some(2.0),
        input_limit: limit,
        initial_error: 1.0,
        initial_estimation_error: [0.01, 0.01],
    }
}

/// A loop from `(b, ω_c, ω_o, ζ_c, ζ_o)`: the controller's and observer's
/// gains, continuous and sampled at `t`.
fn gains(b: f64, wc: f64, wo: f64, zc: f64, zo: f64) -> [f64; 5] {
    [
        b,
        2.0 * zc * wc * b,
        wc * wc * b,
        2.0 * zo * wo,
        wo * wo * b,
    ]
}

fn sampled(g: [f64; 5], t: f64) -> SampledLoop<f64> {
    let [b, kp, ki, l, eta] = g;
    SampledLoop::new(b, kp, ki, t, l * t, eta * t)
}

#[allow(clippy::large_enum_variant)]
enum Case {
    Continuous(Box<ClosedLoop<f64>>),
    Sampled(SampledLoop<f64>),
}

impl Case {
    fn bounds(&self) -> bool {
        match self {
            Case::Continuous(lp) => lp.ultimate_bounds(black_box(&CLASS)).is_ok(),
            Case::Sampled(lp) => lp.ultimate_bounds(black_box(&CLASS)).is_ok(),
        }
    }

    fn with_dwell(&self, dwell: f64) -> bool {
        let class = DisturbanceClass::RateAndJumps {
            rate: 1.0,
            jump: 1.0,
            dwell,
        };
        let q = SaturationQuery {
            class,
            ..query(24.17)
        };
        match self {
            Case::Continuous(lp) => lp.compatibility(black_box(&q)).is_ok(),
            Case::Sampled(lp) => lp.compatibility(black_box(&q)).is_ok(),
        }
    }

    fn compat(&self) -> bool {
        match self {
            Case::Continuous(lp) => lp.compatibility(black_box(&query(24.17))).is_ok(),
            Case::Sampled(lp) => lp.compatibility(black_box(&query(24.17))).is_ok(),
        }
    }
}

fn case(name: &str) -> Option<(Case, bool)> {
    let robot = VelocityConfig::<f64>::paper_experiment().angular;
    let (wc, wo, t) = (1.5e-4, 10.0, 0.01);
    let slow = SampledLoop::new(1.0, 2.0 * wc, wc * wc, t, 2.0 * wo * t, wo * wo * t);
    let c = |g: [f64; 5]| {
        Case::Continuous(Box::new(
            ClosedLoop::new(g[0], g[1], g[2], g[3], g[4]).unwrap(),
        ))
    };
    let (base, compat) = name
        .strip_suffix("_bounds")
        .map_or((name, true), |b| (b, false));
    let lp = match base {
        "robot_c" => Case::Continuous(Box::new(robot.closed_loop().unwrap())),
        "stiff_c" => c([0.2, 82.0, 800.0, 10_500.0, 1e6]),
        "robot_s" => Case::Sampled(robot.sampled_loop(0.01).unwrap()),
        "slow_s" => Case::Sampled(slow),
        // the slowest loops `scan` found (as in benches/certificate.rs)
        "hostile_c" => c(gains(0.0579, 0.337, 0.618, 2.08, 0.127)),
        "hostile_s" => Case::Sampled(sampled(gains(1.0, 0.02415, 19.22, 0.1, 0.1), 0.01)),
        "coupled_c" => c([33.2077, 0.0173557, 2.72783e-4, 5.10586e-4, 2.72581e-4]),
        "beating_s" => Case::Sampled(sampled(
            gains(0.4136048, 0.72347083, 0.72347083, 0.01113769, 0.0074021),
            0.01,
        )),
        _ => {
            // "c:b,wc,wo,zc,zo" or "s:b,wc,wo,zc,zo"
            let (kind, rest) = base.split_once(':')?;
            let v: Vec<f64> = rest.split(',').map(|x| x.parse().unwrap()).collect();
            let g = gains(v[0], v[1], v[2], v[3], v[4]);
            match kind {
                "c" => c(g),
                "s" => Case::Sampled(sampled(g, 0.01)),
                _ => return None,
            }
        }
    };
    Some((lp, compat))
}

/// xorshift64*: a reproducible uniform draw in `[lo, hi)`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (x as f64 / (1u64 << 53) as f64)
    }
}

fn time(f: impl Fn() -> bool) -> (f64, bool) {
    let mut best = f64::INFINITY;
    let mut ok = false;
    for _ in 0..3 {
        let start = Instant::now();
        ok = f();
        best = best.min(start.elapsed().as_secs_f64());
    }
    (best, ok)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("list") => {
            for name in [
                "robot_c",
                "stiff_c",
                "robot_s",
                "slow_s",
                "hostile_c",
                "hostile_s",
                "coupled_c",
                "beating_s",
            ] {
                println!("{name}\n{name}_bounds");
            }
        }
        Some("case") => {
            let (lp, compat) = case(&args[1]).expect("unknown case");
            let n: u32 = args[2].parse().unwrap();
            let dwell: Option<f64> = args.get(3).map(|s| s.parse().unwrap());
            for _ in 0..n {
                black_box(match dwell {
                    Some(d) => lp.with_dwell(d),
                    None if compat => lp.compat(),
                    None => lp.bounds(),
                });
            }
        }
        Some("range") if args.get(1).map(String::as_str) == Some("list") => {
            for name in ["nominal", "frozen_11", "frozen_64", "wide_64", "track"] {
                println!("{name}");
            }
        }
        Some("range") => {
            let n: u32 = args[2].parse().unwrap();
            for _ in 0..n {
                range_case(&args[1]);
            }
        }
        Some("show") => {
            // one case's certificates, to compare two builds
            let (lp, _) = case(&args[1]).expect("unknown case");
            let class = DisturbanceClass::RateAndJumps {
                rate: 1.0,
                jump: 1.0,
                dwell: args
                    .get(2)
                    .map_or(std::f64::consts::PI, |s| s.parse().unwrap()),
            };
            let q = SaturationQuery {
                class,
                ..query(24.17)
            };
            match lp {
                Case::Continuous(lp) => {
                    println!(
                        "{:?}\n{:?}",
                        lp.ultimate_bounds(&class),
                        lp.compatibility(&q)
                    )
                }
                Case::Sampled(lp) => {
                    println!(
                        "{:?}\n{:?}",
                        lp.ultimate_bounds(&class),
                        lp.compatibility(&q)
                    )
                }
            }
        }
        Some("scan") => {
            let count: usize = args[1].parse().unwrap();
            let seed: u64 = args.get(2).map_or(1, |s| s.parse().unwrap());
            // `near`: poles that nearly coincide and ring lightly
            let near = args.get(3).is_some_and(|s| s == "near");
            let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
            let mut rows = Vec::new();
            for _ in 0..count {
                let (lb, lwc, lwo) = (
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-3.0, 3.0),
                );
                let (zc, zo) = (rng.uniform(0.1, 3.0), rng.uniform(0.1, 3.0));
                let mut p = [10f64.powf(lb), 10f64.powf(lwc), 10f64.powf(lwo), zc, zo];
                if near {
                    // ω_o = ω_c(1 + δ), ζ_o = ζ_c(1 + ε), δ and ε over
                    // eight decades, ζ_c from 0.01 to 0.3 (log-uniform)
                    let zc = 10f64.powf(rng.uniform(-2.0, -0.5));
                    let (d, e) = (10f64.powf(rng.uniform(-9.0, -1.0)), rng.uniform(-0.5, 0.5));
                    let wc = 10f64.powf(rng.uniform(-1.0, 1.0));
                    p = [p[0], wc, wc * (1.0 + d), zc, zc * (1.0 + e)];
                }
                let g = gains(p[0], p[1], p[2], p[3], p[4]);
                let name = format!("{},{},{},{},{}", p[0], p[1], p[2], p[3], p[4]);
                let lp = Case::Continuous(Box::new(
                    ClosedLoop::new(g[0], g[1], g[2], g[3], g[4]).unwrap(),
                ));
                let s = Case::Sampled(sampled(g, 0.01));
                for (kind, lp) in [("c", lp), ("s", s)] {
                    let (tb, okb) = time(|| lp.bounds());
                    let (tc, okc) = time(|| lp.compat());
                    rows.push((tb, format!("{kind}:{name}_bounds"), okb));
                    rows.push((tc, format!("{kind}:{name}"), okc));
                }
            }
            rows.sort_by(|a, b| b.0.total_cmp(&a.0));
            let ok: Vec<_> = rows.iter().filter(|r| r.2).collect();
            println!("{} calls, {} Ok", rows.len(), ok.len());
            for (t, name, _) in ok.iter().take(15) {
                println!("{:10.1} µs  {name}", t * 1e6);
            }
            let mut c: Vec<f64> = ok.iter().map(|r| r.0).collect();
            c.sort_by(f64::total_cmp);
            if !c.is_empty() {
                println!(
                    "median {:.1} µs, 90% {:.1} µs, 99% {:.1} µs, {} over 100 µs, slowest {:.1} µs",
                    c[c.len() / 2] * 1e6,
                    c[c.len() * 9 / 10] * 1e6,
                    c[c.len() * 99 / 100] * 1e6,
                    c.iter().filter(|&&t| t > 1e-4).count(),
                    c[c.len() - 1] * 1e6
                );
            }
        }
        Some("dump") => {
            // every certificate's value on random loops, to compare two builds
            let count: usize = args[1].parse().unwrap();
            let seed: u64 = args.get(2).map_or(1, |s| s.parse().unwrap());
            let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
            let classes = [
                CLASS,
                DisturbanceClass::BoundedRate { rate: 1.0 },
                DisturbanceClass::BoundedVariation { variation: 1.0 },
                DisturbanceClass::RateAndJumps {
                    rate: 1.0,
                    jump: 1.0,
                    dwell: 1e-3,
                },
            ];
            for _ in 0..count {
                let (lb, lwc, lwo) = (
                    rng.uniform(-2.0, 2.0),
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-3.0, 3.0),
                );
                let (zc, zo) = (rng.uniform(0.1, 3.0), rng.uniform(0.1, 3.0));
                let p = [10f64.powf(lb), 10f64.powf(lwc), 10f64.powf(lwo), zc, zo];
                let g = gains(p[0], p[1], p[2], p[3], p[4]);
                let lp = ClosedLoop::new(g[0], g[1], g[2], g[3], g[4]).unwrap();
                let s = sampled(g, 0.01);
                for class in classes {
                    let q = SaturationQuery {
                        class,
                        ..query(24.17)
                    };
                    println!("{:?}", lp.ultimate_bounds(&class));
                    println!("{:?}", lp.compatibility(&q));
                    println!("{:?}", s.ultimate_bounds(&class));
                    println!("{:?}", s.compatibility(&q));
                }
            }
        }
        _ => eprintln!(
            "cert_cost list | case <name> <N> [dwell] | show <name> [dwell] | scan <count> [seed] [near] | dump <count> [seed]"
        ),
    }
}

/// One range certificate of the paper's robot, as `benches/range.rs` runs
/// it.
fn range_case(name: &str) {
    let config = VelocityConfig::<f64>::paper_experiment();
    let (ch, t) = (config.linear, config.period);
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
    let range = |lo: f64, hi: f64, pieces| InertiaRange {
        min: lo * 7.7,
        max: hi * 7.7,
        pieces,
    };
    let on = |r: InertiaRange<f64>| {
        black_box(ch.range_compatibility(t, &query, 0.01, &r).unwrap());
    };
    match name {
        "nominal" => {
            black_box(ch.sampled_loop(t).unwrap().compatibility(&query).unwrap());
        }
        "frozen_11" => on(range(1.0, 1.5, 11)),
        "frozen_64" => on(range(1.0, 1.5, 64)),
        "wide_64" => on(range(0.5, 2.0, 64)),
        "track" => {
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
            black_box(config.track_compatibility(&angular, &linear).unwrap());
        }
        _ => panic!("unknown range case {name}"),
    }
}
