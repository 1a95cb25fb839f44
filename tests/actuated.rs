//! Certificates of the loop with a declared actuator path
//! (`AdrcConfig::actuated_loop`), checked against the running controller:
//! the real `Adrc` steps a plant whose input arrives `d` samples late
//! through the exact first-order lag, simulated here independently of the
//! certificate's matrices. A disturbance built to be the worst for one
//! sample (each increment at the rate limit, signed as the step response)
//! must stay at or below the bound and come close to it; random
//! disturbances of the class must stay below it at every sample.

mod common;

use std::collections::VecDeque;

use adrc::{
    Actuator, Adrc, AdrcConfig, Channel, Discretization, DisturbanceClass, ErrorKind, Load,
    ObserverGains, PiGains, VelocityConfig,
};
use common::{c, f};
use nalgebra::RealField;
use proptest::prelude::*;

fn config<T: RealField + Copy>(
    b: f64,
    omega_c: f64,
    ratio: f64,
    discretization: Discretization,
    actuator: Actuator<T>,
) -> AdrcConfig<T> {
    AdrcConfig {
        inertia: c(b),
        controller: PiGains::Bandwidth {
            omega_c: c(omega_c),
        },
        observer: ObserverGains::Bandwidth {
            omega_o: c(omega_c * ratio),
        },
        discretization,
        output_limit: None,
        plausibility: Default::default(),
        actuator,
    }
}

/// What one sample of a run shows: `x̃₂ = d̄ − x̂₂`, `e`, `u + d̄`.
type Signals = [f64; 3];

/// The simulated plant's actuator path, written from its physics: the
/// command arrives `delay` samples late, then drives `τ ȧ = arriving − a`
/// over the period (exactly, the arriving command held).
struct Path {
    line: VecDeque<f64>,
    lag: Option<f64>,
    lagged: f64,
    period: f64,
}

impl Path {
    fn new(delay: usize, lag: Option<f64>, period: f64) -> Self {
        Self {
            line: std::iter::repeat_n(0.0, delay).collect(),
            lag,
            lagged: 0.0,
            period,
        }
    }

    /// The mean input acting over the coming period, with `applied` the
    /// command of this sample.
    fn acting(&mut self, applied: f64) -> f64 {
        self.line.push_back(applied);
        let arriving = self.line.pop_front().unwrap();
        let Some(tau) = self.lag else {
            return arriving;
        };
        let x = self.period / tau;
        let end = 1.0 - (-x).exp();
        let mean = self.lagged + (arriving - self.lagged) * (1.0 - end / x);
        self.lagged += (arriving - self.lagged) * end;
        mean
    }
}

/// Runs the controller of `config` at `period` from rest against the mean
/// disturbance `d[k]` of each period, on the plant `b ẏ = a + d` whose input
/// `a` is the command `delay` samples late through the lag `lag` (s), with
/// `y` advanced exactly over each period. The reference is zero.
fn run<T: RealField + Copy>(
    config: &AdrcConfig<T>,
    period: f64,
    delay: usize,
    lag: Option<f64>,
    d: &[f64],
) -> Vec<Signals> {
    let mut channel = Adrc::new(config, c(period)).unwrap();
    let b = f(config.inertia);
    let mut path = Path::new(delay, lag, period);
    let mut y = 0.0_f64;
    let mut out = Vec::with_capacity(d.len());
    for &dk in d {
        let o = channel.step(T::zero(), c(y));
        out.push([dk - f(o.disturbance), f(o.error), f(o.command) + dk]);
        y += period / b * (path.acting(f(o.applied)) + dk);
    }
    out
}

type Case = (f64, f64, f64, Discretization, f64, usize, Option<f64>);

/// A well-damped family, bandwidths that a tuned loop has, with the
/// actuator paths that keep it stable (decaying by at least 0.5 % a
/// sample, so that 6 000 samples reach its worst case).
fn loops() -> Vec<Case> {
    all_loops()
        .into_iter()
        .filter(|&(b, wc, ratio, disc, t, d, lag)| {
            let actuator = Actuator {
                delay: d as u32,
                lag,
            };
            let lp = config::<f64>(b, wc, ratio, disc, actuator)
                .actuated_loop(t)
                .unwrap();
            lp.spectral_radius() < 0.995
        })
        .collect()
}

fn all_loops() -> Vec<Case> {
    let mut v = Vec::new();
    for (i, &(b, wc, ratio, t)) in [
        (45.0, 3.0, 5.0, 0.02),
        (2.5, 8.0, 4.0, 0.01),
        (120.0, 2.0, 3.0, 0.02),
        (0.8, 12.0, 2.5, 0.01),
        (30.0, 5.0, 6.0, 0.01),
    ]
    .iter()
    .enumerate()
    {
        for d in [0usize, 1, 2, 4] {
            for lag in [None, Some(0.01), Some(0.025)] {
                let disc = if i % 2 == 0 {
                    Discretization::ZeroOrderHold
                } else {
                    Discretization::ForwardEuler
                };
                v.push((b, wc, ratio, disc, t, d, lag));
            }
        }
    }
    v
}

#[test]
fn the_worst_disturbance_for_one_sample_meets_the_bound() {
    let rate = 10.0;
    let class = DisturbanceClass::BoundedRate { rate };
    let mut worst_gap = 0.0_f64;
    let cases = loops();
    // most of the family is kept; the loops left out are refused
    assert!(
        cases.len() * 10 >= all_loops().len() * 7,
        "{} kept",
        cases.len()
    );
    for (b, wc, ratio, disc, t, d, lag) in all_loops() {
        let actuator = Actuator {
            delay: d as u32,
            lag,
        };
        let lp = config::<f64>(b, wc, ratio, disc, actuator)
            .actuated_loop(t)
            .unwrap();
        if lp.spectral_radius() >= 1.0 {
            assert!(matches!(
                lp.ultimate_bounds(&class).unwrap_err().kind,
                ErrorKind::UnstableDiscretization { .. }
            ));
        }
    }
    for (b, wc, ratio, disc, t, d, lag) in cases {
        let actuator = Actuator {
            delay: d as u32,
            lag,
        };
        let cfg = config::<f64>(b, wc, ratio, disc, actuator);
        let lp = cfg.actuated_loop(t).unwrap();
        let Ok(bounds) = lp.ultimate_bounds(&class) else {
            panic!("{cfg:?} refused: spectral radius {}", lp.spectral_radius());
        };
        // the step response of each signal, long enough to have decayed
        let k = 6000;
        let step = run(&cfg, t, d, lag, &vec![1.0; k]);
        for (s, bound) in [bounds.estimation, bounds.tracking, bounds.effort]
            .into_iter()
            .enumerate()
        {
            // increments d̄ᵢ − d̄ᵢ₋₁ = ±rate·T, signed as s_{K−i}
            let mut level = 0.0;
            let dist: Vec<f64> = (0..k)
                .map(|i| {
                    level += rate * t * step[k - 1 - i][s].signum();
                    level
                })
                .collect();
            let reached = run(&cfg, t, d, lag, &dist)[k - 1][s].abs();
            assert!(
                reached <= bound * (1.0 + 1e-9),
                "signal {s} of {cfg:?} at T = {t}: {reached} above the bound {bound}"
            );
            worst_gap = worst_gap.max(1.0 - reached / bound);
            assert!(
                reached >= bound * (1.0 - 1e-6),
                "signal {s} of {cfg:?} at T = {t}: the bound {bound} is loose ({reached} reached)"
            );
        }
    }
    println!("largest relative gap between the bound and the worst case: {worst_gap:.2e}");
}

/// Runs the controller as `run` does, without disturbance, with the
/// measurement off by `noise[k]`: the command and the true error.
fn noisy<T: RealField + Copy>(
    config: &AdrcConfig<T>,
    period: f64,
    delay: usize,
    lag: Option<f64>,
    noise: &[f64],
) -> Vec<[f64; 2]> {
    let mut channel = Adrc::new(config, c(period)).unwrap();
    let b = f(config.inertia);
    let mut path = Path::new(delay, lag, period);
    let mut y = 0.0_f64;
    noise
        .iter()
        .map(|&n| {
            let o = channel.step(T::zero(), c(y + n));
            let out = [f(o.command), -y];
            y += period / b * path.acting(f(o.applied));
            out
        })
        .collect()
}

/// The noise gains, the channel's own and those the track verdict reports
/// (from its nominal piece), against the running controller's worst noise
/// for one sample (the signs of its impulse response, reversed): never
/// below it, within 1e-6 of it.
#[test]
fn the_worst_noise_for_one_sample_meets_the_noise_gains() {
    let mut worst_gap = 0.0_f64;
    for (b, wc, ratio, disc, t, d, lag) in loops() {
        let actuator = Actuator {
            delay: d as u32,
            lag,
        };
        let cfg = config::<f64>(b, wc, ratio, disc, actuator);
        let gains = cfg.noise_gains(t).unwrap();
        // the track verdict's, taken from its channel's nominal piece
        let robot = VelocityConfig {
            angular: cfg,
            linear: cfg,
            period: t,
            ..VelocityConfig::paper_experiment()
        };
        let load = Load {
            class: DisturbanceClass::BoundedVariation { variation: 1.0 },
            disturbance_bound: None,
            initial_error: 0.0,
            initial_estimation_error: [0.0, 0.0],
            measurement_noise: 0.01,
            inertia: None,
        };
        let track = robot
            .track_compatibility(&load, &load)
            .unwrap()
            .angular_noise;
        let k = 6000;
        let mut impulse = vec![0.0; k];
        impulse[0] = 1.0;
        let h = noisy(&cfg, t, d, lag, &impulse);
        let all = [gains.input, gains.error, track.input, track.error];
        for (i, gain) in all.into_iter().enumerate() {
            let s = i % 2;
            let worst: Vec<f64> = (0..k).map(|i| h[k - 1 - i][s].signum()).collect();
            let reached = noisy(&cfg, t, d, lag, &worst)[k - 1][s].abs();
            assert!(
                reached <= gain * (1.0 + 1e-9),
                "{cfg:?}: {reached} above {gain}"
            );
            assert!(
                reached >= gain * (1.0 - 1e-6),
                "{cfg:?}: {gain} loose ({reached})"
            );
            worst_gap = worst_gap.max(1.0 - reached / gain);
        }
    }
    println!("largest relative gap between the noise gain and the worst case: {worst_gap:.2e}");
}

#[test]
fn the_ideal_actuator_gives_the_sampled_loops_bounds() {
    let classes = [
        DisturbanceClass::BoundedRate { rate: 10.0 },
        DisturbanceClass::BoundedVariation { variation: 3.0 },
        DisturbanceClass::RateAndJumps {
            rate: 1.0,
            jump: 5.0,
            dwell: 0.5,
        },
    ];
    let paper = VelocityConfig::<f64>::paper_experiment();
    let mut cases: Vec<(AdrcConfig<f64>, f64)> =
        vec![(paper.angular, paper.period), (paper.linear, paper.period)];
    for (b, wc, ratio, disc, t, d, lag) in all_loops() {
        if d == 0 && lag.is_none() {
            cases.push((config(b, wc, ratio, disc, Actuator::default()), t));
        }
    }
    let mut widest = 0.0_f64;
    for (cfg, t) in cases {
        let (sampled, actuated) = (cfg.sampled_loop(t).unwrap(), cfg.actuated_loop(t).unwrap());
        assert_eq!(actuated.order(), 4);
        for class in &classes {
            let (a, s) = (
                actuated.ultimate_bounds(class).unwrap(),
                sampled.ultimate_bounds(class).unwrap(),
            );
            let (na, ns) = (actuated.noise_gains().unwrap(), cfg.noise_gains(t).unwrap());
            for (x, y) in [
                (a.estimation, s.estimation),
                (a.tracking, s.tracking),
                (a.effort, s.effort),
                (na.input, ns.input),
                (na.error, ns.error),
            ] {
                // both are upper bounds of the same norms, each within a
                // rounding budget of them (the modal engine's dwell windows
                // past its walk are bounded, not summed)
                assert!(
                    (x / y - 1.0).abs() < 2e-3,
                    "{cfg:?} under {class:?}: {x} against {y}"
                );
                widest = widest.max((x / y - 1.0).abs());
            }
        }
    }
    println!("largest relative difference from the sampled loop's bounds: {widest:.2e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Random disturbances of the class with jumps, on random delayed
    /// loops, in f64 and f32: every sample within the bounds (f32 with a
    /// relative allowance of 1e-4 for its own rounding, which the
    /// certificate of the recursion does not include).
    #[test]
    fn random_disturbances_stay_within_the_bounds(
        pick in 0usize..60,
        seed in any::<u64>(),
        single in any::<bool>(),
    ) {
        let cases = loops();
        let (b, wc, ratio, disc, t, d, lag) = cases[pick % cases.len()];
        let (rate, jump, dwell) = (20.0, 8.0, 0.3);
        let class = DisturbanceClass::RateAndJumps { rate, jump, dwell };
        let actuator = Actuator { delay: d as u32, lag };
        let mut s = seed | 1;
        let mut rand = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let gap = (dwell / t).ceil() as usize;
        let (mut level, mut since) = (0.0, gap);
        let dist: Vec<f64> = (0..3000)
            .map(|_| {
                level += rate * t * rand();
                if since >= gap && rand() > 0.6 {
                    level += jump * rand().signum();
                    since = 0;
                }
                since += 1;
                level
            })
            .collect();
        let check = |runs: Vec<Signals>, bounds: [f64; 3], slack: f64| {
            for (k, x) in runs.iter().enumerate() {
                for i in 0..3 {
                    prop_assert!(
                        x[i].abs() <= bounds[i] * (1.0 + slack),
                        "signal {} at sample {}: {} above {}", i, k, x[i], bounds[i]
                    );
                }
            }
            Ok(())
        };
        if single {
            let cfg = config::<f32>(b, wc, ratio, disc, Actuator { delay: d as u32, lag: lag.map(|l| l as f32) });
            let bd = cfg.actuated_loop(t as f32).unwrap().ultimate_bounds(&DisturbanceClass::RateAndJumps {
                rate: rate as f32, jump: jump as f32, dwell: dwell as f32,
            }).unwrap();
            let dist32: Vec<f64> = dist.iter().map(|&x| f64::from(x as f32)).collect();
            check(run(&cfg, f64::from(t as f32), d, lag.map(|l| f64::from(l as f32)), &dist32),
                [bd.estimation, bd.tracking, bd.effort].map(f64::from), 1e-4)?;
        } else {
            let cfg = config::<f64>(b, wc, ratio, disc, actuator);
            let bd = cfg.actuated_loop(t).unwrap().ultimate_bounds(&class).unwrap();
            check(run(&cfg, t, d, lag, &dist), [bd.estimation, bd.tracking, bd.effort], 1e-9)?;
        }
    }
}

#[test]
fn an_unstable_or_invalid_actuated_loop_is_refused() {
    // a fast loop at 50 Hz that one sample of delay destabilises
    let fast = config::<f64>(
        1.0,
        30.0,
        3.0,
        Discretization::ZeroOrderHold,
        Actuator {
            delay: 3,
            lag: None,
        },
    );
    let lp = fast.actuated_loop(0.02).unwrap();
    assert!(lp.spectral_radius() > 1.0);
    let class = DisturbanceClass::BoundedRate { rate: 1.0 };
    assert!(matches!(
        lp.ultimate_bounds(&class).unwrap_err().kind,
        ErrorKind::UnstableDiscretization { .. }
    ));
    let bad = config::<f64>(
        1.0,
        3.0,
        3.0,
        Discretization::ZeroOrderHold,
        Actuator {
            delay: 9,
            lag: None,
        },
    );
    assert!(bad.actuated_loop(0.02).is_err());
    // built from its parts, the same actuator is refused, not clamped
    let refused = adrc::ActuatedLoop::new(1.0, 6.0, 9.0, 0.02, 0.5, 0.1, &bad.actuator);
    assert!(refused.is_err());
}

/// Against the 50-digit reference of `scripts/delayed_reference.py`
/// (`tests/data/delayed_reference.txt`): the loop written from the
/// controller's recursions, its tails closed exactly or bounded below
/// 1e-30. Every norm bounded from above, and within 1e-6 of it, except
/// for the paper's linear channel, whose slowest mode decays by 8e-5 a
/// sample, so that its tail after the 262 144 samples propagated and the
/// rounding budget they carry reach 1e-4 of its smaller norms (within
/// 1e-3 asked).
#[test]
fn the_norms_bound_a_high_precision_reference() {
    use adrc::ActuatedLoop;
    let text = include_str!("data/delayed_reference.txt");
    let (mut rows, mut widest) = (0, 0.0_f64);
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let [t, b, kp, ki, l1, l2, d, tau, n] = v[..9].try_into().unwrap();
        let actuator = Actuator {
            delay: d as u32,
            lag: (tau > 0.0).then_some(tau),
        };
        let lp = ActuatedLoop::new(b, kp, ki, t, l1, l2, &actuator).unwrap();
        // near-double poles put the eigenvalues within √ε, not ε
        assert!((lp.spectral_radius() - v[9]).abs() < 1e-6, "{line}");
        // rate 1/T gives the ℓ1 norms, variation 1 the peaks, jumps of 1
        // with a dwell of N + ½ periods the window sums of N samples
        let classes = [
            DisturbanceClass::BoundedRate { rate: 1.0 / t },
            DisturbanceClass::BoundedVariation { variation: 1.0 },
            DisturbanceClass::RateAndJumps {
                rate: 0.0,
                jump: 1.0,
                dwell: (n + 0.5) * t,
            },
        ];
        // the 4×4 engine on the ideal loops: never below either
        if d == 0.0 && tau == 0.0 {
            let sampled = adrc::SampledLoop::new(b, kp, ki, t, l1, l2);
            for (i, class) in classes.iter().enumerate() {
                let x = sampled.ultimate_bounds(class).unwrap();
                for (s, got) in [x.estimation, x.tracking, x.effort].into_iter().enumerate() {
                    assert!(
                        got >= v[10 + 3 * s + i],
                        "SampledLoop below: {got} in {line}"
                    );
                }
            }
        }
        for (i, class) in classes.iter().enumerate() {
            let bounds = lp.ultimate_bounds(class).unwrap();
            for (s, got) in [bounds.estimation, bounds.tracking, bounds.effort]
                .into_iter()
                .enumerate()
            {
                let truth = v[10 + 3 * s + i];
                assert!(
                    got >= truth,
                    "norm {i} of signal {s} below the reference: {got} < {truth} in {line}"
                );
                let allowed = if v[9] > 0.9999 { 1e-3 } else { 1e-6 };
                assert!(
                    got <= truth * (1.0 + allowed),
                    "norm {i} of signal {s} loose: {got} against {truth} in {line}"
                );
                if v[9] <= 0.9999 {
                    widest = widest.max(got / truth - 1.0);
                }
            }
        }
        rows += 1;
    }
    assert!(rows >= 50, "{rows} rows read");
    println!(
        "{rows} loops; largest relative excess over the reference but for the slowest: {widest:.2e}"
    );
}

/// The range certificate of a channel with a declared actuator: the running
/// controller on delayed, lagged plants of constant inertia anywhere in the
/// range, under random disturbances of the class within the bound and
/// random noise within its bound, stays within the certified peak error
/// and input at every sample.
#[test]
fn a_range_certificate_with_a_declared_actuator_holds_on_the_running_controller() {
    use adrc::{InertiaRange, SaturationQuery};
    let (t, b) = (0.02, 45.0);
    let (rate, jump, dwell, bound, noise) = (30.0, 20.0, 0.4, 60.0, 0.002);
    let class = DisturbanceClass::RateAndJumps { rate, jump, dwell };
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut closest = 0.0_f64;
    for (d, lag) in [(1usize, None), (1, Some(0.01)), (2, Some(0.02))] {
        let cfg = config::<f64>(
            b,
            3.0,
            5.0,
            Discretization::ZeroOrderHold,
            Actuator {
                delay: d as u32,
                lag,
            },
        );
        let range = InertiaRange {
            min: 0.8 * b,
            max: 1.3 * b,
            pieces: 8,
        };
        let query = SaturationQuery {
            class,
            disturbance_bound: Some(bound),
            input_limit: 1e6,
            initial_error: 0.0,
            initial_estimation_error: [0.0, 0.0],
        };
        let verdict = cfg.range_compatibility(t, &query, noise, &range).unwrap();
        let nominal = cfg
            .range_compatibility(t, &query, noise, &InertiaRange::nominal(b))
            .unwrap();
        assert!(verdict.peak_error >= nominal.peak_error);
        let worst_input = verdict.worst_input.unwrap();
        for run in 0..12 {
            let bp = b * (0.8 + 0.5 * (run as f64 / 11.0));
            let mut channel = Adrc::new(&cfg, t).unwrap();
            let mut path = Path::new(d, lag, t);
            let (mut y, mut level, mut since) = (0.0_f64, 0.0_f64, 0usize);
            let gap = (dwell / t).ceil() as usize;
            for _ in 0..3000 {
                level += rate * t * rand();
                if since >= gap && rand() > 0.7 {
                    level += jump * rand().signum();
                    since = 0;
                }
                since += 1;
                level = level.clamp(-bound, bound);
                let o = channel.step(0.0, y + noise * rand());
                let (e, u) = (-y, o.command);
                assert!(
                    e.abs() <= verdict.peak_error,
                    "{e} beyond {}",
                    verdict.peak_error
                );
                assert!(u.abs() <= worst_input, "{u} beyond {worst_input}");
                closest = closest.max(e.abs() / verdict.peak_error);
                y += t / bp * (path.acting(o.applied) + level);
            }
        }
    }
    println!("largest |e| against the certified peak: {closest:.3}");
}

/// The track verdict of a robot whose channels declare their actuators:
/// given, and never more optimistic than the same robot's verdict with
/// the actuators taken as ideal by more than the delay's cost (a slower
/// loop needs more torque), with the robot's inertia range.
#[test]
fn the_track_verdict_takes_a_declared_actuator() {
    use adrc::{InertiaRange, Load};
    let paper = VelocityConfig::<f64>::paper_experiment();
    let load = |jump: f64, bound: f64, b: f64| Load {
        class: DisturbanceClass::RateAndJumps {
            rate: 0.5 * jump,
            jump,
            dwell: 1.0,
        },
        disturbance_bound: Some(bound),
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: 0.005,
        inertia: Some(InertiaRange::frozen(b, 1.2 * b)),
    };
    let (j, m) = (paper.angular.inertia, paper.linear.inertia);
    let ideal = paper
        .track_compatibility(&load(1.0, 2.0, j), &load(5.0, 10.0, m))
        .unwrap();
    let mut delayed = paper;
    let actuator = Actuator {
        delay: 1,
        lag: Some(0.01),
    };
    delayed.angular.actuator = actuator;
    delayed.linear.actuator = actuator;
    let verdict = delayed
        .track_compatibility(&load(1.0, 2.0, j), &load(5.0, 10.0, m))
        .unwrap();
    let (a, b) = (
        ideal.worst_track_torque.unwrap(),
        verdict.worst_track_torque.unwrap(),
    );
    println!("worst track torque: ideal {a:.4} N·m, one sample and 10 ms {b:.4} N·m");
    assert!(verdict.compatible);
    assert!(b > a, "the delay costs torque: {b} against {a}");
}

/// The expected error of a channel with a declared actuator against a long
/// simulation of the running controller on its delayed, lagged plant, a
/// heavier robot than the controller's, under a random-walk disturbance
/// and white measurement noise: within 4 % (the estimate of 400 000
/// correlated samples scatters by about 1 %).
#[test]
fn the_rms_error_with_a_declared_actuator_matches_a_long_simulation() {
    use adrc::Stochastic;
    let (t, b, bp, q, sigma) = (0.02, 45.0, 55.0, 5.0, 0.004);
    let (d, lag) = (2usize, Some(0.01));
    let cfg = config::<f64>(
        b,
        3.0,
        5.0,
        Discretization::ZeroOrderHold,
        Actuator {
            delay: d as u32,
            lag,
        },
    );
    let inputs = Stochastic {
        disturbance_rate: q,
        noise_rms: sigma,
    };
    let expected = cfg.rms_error(t, bp, &inputs).unwrap();
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut gauss = move || {
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut channel = Adrc::new(&cfg, t).unwrap();
    let mut path = Path::new(d, lag, t);
    let (mut y, mut dist) = (0.0_f64, 0.0_f64);
    let (mut sum, mut count) = (0.0, 0usize);
    for k in 0..420_000 {
        let o = channel.step(0.0, y + sigma * gauss());
        if k >= 20_000 {
            sum += y * y;
            count += 1;
        }
        y += t / bp * (path.acting(o.applied) + dist);
        dist += q * t.sqrt() * gauss();
    }
    let simulated = (sum / count as f64).sqrt();
    println!("RMS error: {expected:.5} expected, {simulated:.5} simulated");
    assert!((simulated / expected - 1.0).abs() < 0.04);
}
