//! Every promise of the reference shaping (`ReferenceLimits`), as property
//! tests over random limits, periods and target sequences, in f32 and f64:
//! the reference stays within the velocity limit, moves at most at the
//! acceleration limit while its magnitude grows and at the deceleration
//! limit while it shrinks (crossing zero at the smaller of the two),
//! changes its rate at most at the jerk limit, never
//! passes a target that stays put, and lands on it exactly. Limits are
//! ranged like every other parameter. The velocity limit and the goal are
//! kept exactly; the rate and jerk checks allow the rounding of the
//! recursion, 64 ulps of the largest reference, and nothing more.

mod common;

use adrc::{
    ConditioningConfig, ErrorKind, ObserverGains, PiGains, ReferenceLimits, Velocities,
    VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;
use proptest::prelude::*;

fn controller<T: RealField + Copy>(
    period: f64,
    limits: ReferenceLimits<T>,
) -> Result<VelocityController<T>, adrc::Error> {
    // bandwidth gains slow enough for every period tried
    let mut config = VelocityConfig::<T>::paper_experiment();
    config.period = c(period);
    for channel in [&mut config.linear, &mut config.angular] {
        channel.controller = PiGains::Bandwidth { omega_c: c(1.0) };
        channel.observer = ObserverGains::Bandwidth { omega_o: c(4.0) };
    }
    config.conditioning = ConditioningConfig {
        linear: limits,
        ..Default::default()
    };
    VelocityController::new(&config)
}

/// The linear references the controller shapes from `targets`, one per
/// sample (the measurement plays no part in the shaping).
fn shaped<T: RealField + Copy>(controller: &mut VelocityController<T>, targets: &[f64]) -> Vec<T> {
    targets
        .iter()
        .map(|&t| {
            let r = Velocities {
                linear: c(t),
                angular: T::zero(),
            };
            controller
                .step(
                    r,
                    Velocities {
                        linear: T::zero(),
                        angular: T::zero(),
                    },
                )
                .linear
                .reference
        })
        .collect()
}

/// Checks every promise on one run with a symmetric acceleration limit;
/// `Err` names the first broken one.
fn promises<T: RealField + Copy>(
    period: f64,
    (v, a, j): (Option<f64>, Option<f64>, Option<f64>),
    segments: &[(f64, usize)],
) -> Result<(), String> {
    asymmetric::<T>(period, (v, a, None, j), segments)
}

/// Checks every promise on one run with acceleration limit `a` and
/// deceleration limit `d` (`None`: `a`).
fn asymmetric<T: RealField + Copy>(
    period: f64,
    (v, a, d, j): (Option<f64>, Option<f64>, Option<f64>, Option<f64>),
    segments: &[(f64, usize)],
) -> Result<(), String> {
    let limits = ReferenceLimits {
        velocity: v.map(c::<T>),
        acceleration: a.map(c::<T>),
        deceleration: d.map(c::<T>),
        jerk: j.map(c::<T>),
    };
    let mut controller = controller::<T>(period, limits).map_err(|e| e.to_string())?;
    let targets: Vec<f64> = segments
        .iter()
        .flat_map(|&(t, n)| std::iter::repeat_n(t, n))
        .collect();
    let r = shaped(&mut controller, &targets);
    // the limits as the controller holds them, in T and back
    let (vt, at, dt, jt) = (
        v.map(|x| f(c::<T>(x))),
        a.map(|x| f(c::<T>(x))),
        d.or(a).map(|x| f(c::<T>(x))),
        j.map(|x| f(c::<T>(x))),
    );
    let t = f(c::<T>(period));
    let eps = f(T::default_epsilon());
    let mut rs: Vec<f64> = vec![0.0, 0.0];
    rs.extend(r.iter().map(|&x| f(x)));
    // rounding: the braking bound's square root and the steps `r + ṙT`
    // leave the reference within a few dozen ulps (of the largest value it
    // has carried) of the exact recursion's, and landing snaps it onto the
    // goal
    let size = rs.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let slack = 64.0 * eps * size;
    for k in 2..rs.len() {
        let (r0, r1, r2) = (rs[k - 2], rs[k - 1], rs[k]);
        if let Some(v) = vt {
            if r2.abs() > v {
                return Err(format!("sample {k}: |r| = {r2} beyond {v}"));
            }
        }
        // away from zero the acceleration limit, towards it the
        // deceleration limit, across it both
        let step = (r2 - r1).abs();
        let towards = r1 * (r2 - r1) < 0.0;
        let crosses = r1 * r2 < 0.0;
        let bound = if crosses {
            dt.map(|d| at.map_or(d, |a| a.min(d)))
        } else if towards {
            dt
        } else {
            at
        };
        if let Some(b) = bound {
            if step > b * t * (1.0 + 8.0 * eps) + slack {
                let what = if crosses {
                    "across zero"
                } else if towards {
                    "towards zero"
                } else {
                    "away from zero"
                };
                return Err(format!(
                    "sample {k}: step {step} {what} (from {r1}) beyond {}",
                    b * t
                ));
            }
        }
        if let Some(j) = jt {
            let change = ((r2 - r1) - (r1 - r0)).abs();
            if change > j * t * t * (1.0 + 8.0 * eps) + 2.0 * slack {
                return Err(format!(
                    "sample {k}: Δ² {change} beyond jT² = {}",
                    j * t * t
                ));
            }
        }
    }
    // per segment: never past the goal, and on it at the end when the
    // segment is long enough to land
    let mut k = 2;
    for &(target, n) in segments {
        let goal = f(vt.map_or(c::<T>(target), |v| {
            c::<T>(target).clamp(-c::<T>(v), c::<T>(v))
        }));
        let start = rs[k - 1];
        let side = (goal - start).signum();
        // a jerk limit can stop short of any goal from rest only
        let at_rest = rs[k - 1] == rs[k - 2];
        for (i, &x) in rs[k..k + n].iter().enumerate() {
            if jt.is_some() && !at_rest {
                break;
            }
            if (goal - x) * side < 0.0 || (start == goal && x != goal) {
                return Err(format!(
                    "sample {}: r = {x} passed the goal {goal} (from {start})",
                    k + i
                ));
            }
        }
        // time to land from anywhere within the limits: reverse the rate,
        // cover the distance, brake (generous)
        let distance = (goal - start).abs();
        let slowest = match (at, dt) {
            (Some(a), Some(d)) => Some(a.min(d)),
            (a, d) => a.or(d),
        };
        let rate = slowest.unwrap_or(distance / t + 2.0 * vt.unwrap_or(distance) / t);
        let land = match (slowest, jt) {
            // braking from the deceleration limit to the acceleration
            // limit before crossing zero adds at most (d − a)/j; a rate
            // still running at the segment's start carries the reference
            // on by up to r'²/(2j) while the jerk limit brakes it (r'/j),
            // and that is covered back at the slowest rate
            (_, Some(j)) => {
                let crossing = match (at, dt) {
                    (Some(a), Some(d)) => (d - a).max(0.0) / j,
                    _ => 0.0,
                };
                let running = ((rs[k - 1] - rs[k - 2]) / t).abs();
                let overshoot = running * running / (2.0 * j) + running * t;
                4.0 * rate / j
                    + 4.0 * (distance / j).cbrt()
                    + distance / rate
                    + crossing
                    + running / j
                    + 2.0 * overshoot / rate
            }
            (Some(a), None) => distance / a,
            (None, None) => 0.0,
        };
        if (n as f64) * t > 2.0 * land + 4.0 * t && rs[k + n - 1] != goal {
            return Err(format!(
                "segment to {goal}: {} after {n} samples",
                rs[k + n - 1]
            ));
        }
        k += n;
    }
    Ok(())
}

fn limit(lo: f64, hi: f64) -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        Just(None),
        (lo.ln()..hi.ln()).prop_map(|x| Some(x.exp())),
        Just(Some(lo)),
        Just(Some(hi)),
    ]
}

fn segments() -> impl Strategy<Value = Vec<(f64, usize)>> {
    prop::collection::vec(
        (
            prop_oneof![(-3.0..3.0_f64), Just(0.0), Just(1e-7), Just(-2.0)],
            prop_oneof![1..20usize, 100..3000usize],
        ),
        1..8,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_limit_holds_in_every_combination(
        period in prop_oneof![Just(1e-3), Just(0.01), Just(0.02), Just(0.1)],
        v in limit(1e-3, 10.0),
        a in limit(1e-2, 100.0),
        j in limit(1e-1, 1e4),
        segments in segments(),
    ) {
        prop_assert_eq!(promises::<f64>(period, (v, a, j), &segments), Ok(()));
        prop_assert_eq!(promises::<f32>(period, (v, a, j), &segments), Ok(()));
    }

    #[test]
    fn every_limit_holds_with_asymmetric_acceleration_and_deceleration(
        period in prop_oneof![Just(1e-3), Just(0.01), Just(0.02), Just(0.1)],
        v in limit(1e-3, 10.0),
        a in limit(1e-2, 100.0),
        d in limit(1e-2, 100.0),
        j in limit(1e-1, 1e4),
        segments in segments(),
    ) {
        prop_assert_eq!(asymmetric::<f64>(period, (v, a, d, j), &segments), Ok(()));
        prop_assert_eq!(asymmetric::<f32>(period, (v, a, d, j), &segments), Ok(()));
    }
}

/// Braking harder than it speeds up: from rest to 1 m/s at 0.5 m/s², back
/// to −1 m/s braking at 2 m/s² and crossing zero at 0.5 m/s² again, with
/// and without a jerk limit; the deceleration limit is what sets the
/// braking, so it must bind somewhere.
#[test]
fn braking_uses_the_deceleration_limit_and_crosses_zero_at_the_acceleration_limit() {
    for jerk in [None, Some(20.0)] {
        let segments = [(1.0, 600), (-1.0, 800)];
        let limits = (None, Some(0.5), Some(2.0), jerk);
        asymmetric::<f64>(0.01, limits, &segments).unwrap();
        asymmetric::<f32>(0.01, limits, &segments).unwrap();
        let mut controller = controller::<f64>(
            0.01,
            ReferenceLimits {
                acceleration: Some(0.5),
                deceleration: Some(2.0),
                jerk,
                ..Default::default()
            },
        )
        .unwrap();
        let targets: Vec<f64> = segments
            .iter()
            .flat_map(|&(t, n)| std::iter::repeat_n(t, n))
            .collect();
        let r = shaped(&mut controller, &targets);
        assert_eq!(r[599], 1.0);
        let steps: Vec<f64> = r.windows(2).map(|w| w[1] - w[0]).collect();
        let fastest_braking = steps[600..]
            .iter()
            .zip(&r[600..])
            .filter(|&(_, &x)| x > 0.0)
            .fold(0.0_f64, |m, (s, _)| m.max(-s));
        assert!(
            (fastest_braking - 0.02).abs() < 1e-12,
            "jerk {jerk:?}: braking step {fastest_braking}"
        );
        // 1 m/s shed at up to 2 m/s², then 1 m/s gained at 0.5 m/s²: far
        // sooner than the 4 s of a symmetric 0.5 m/s²
        let back = r.iter().rposition(|&x| x != -1.0).unwrap();
        assert!(back < 600 + 300, "jerk {jerk:?}: at −1 m/s after {back}");
    }
}

/// A symmetric limit written out in full is the shorthand: bit for bit the
/// same references.
#[test]
fn a_deceleration_equal_to_the_acceleration_is_the_shorthand() {
    let targets: Vec<f64> = (0..2000)
        .map(|k| ((k / 150) as f64 * 1.7).sin() * 1.5)
        .collect();
    for jerk in [None, Some(5.0)] {
        let run = |deceleration| {
            let mut controller = controller::<f64>(
                0.01,
                ReferenceLimits {
                    velocity: Some(1.2),
                    acceleration: Some(0.8),
                    deceleration,
                    jerk,
                },
            )
            .unwrap();
            shaped(&mut controller, &targets)
        };
        assert_eq!(run(None), run(Some(0.8)));
        assert_ne!(run(None), run(Some(1.6)));
    }
}

/// The case that broke the acceleration limit: with a jerk limit, a small
/// step was reached in one sample, at five times the acceleration limit.
#[test]
fn a_jerk_limit_keeps_the_acceleration_limit() {
    let segments = [(0.05, 200)];
    let limits = (None, Some(1.0), Some(1000.0));
    promises::<f64>(0.01, limits, &segments).unwrap();
    promises::<f32>(0.01, limits, &segments).unwrap();
    let mut controller = controller::<f64>(
        0.01,
        ReferenceLimits {
            velocity: None,
            acceleration: Some(1.0),
            deceleration: None,
            jerk: Some(1000.0),
        },
    )
    .unwrap();
    let r = shaped(&mut controller, &[0.05; 2]);
    assert!(r[0] <= 0.01 + 1e-15, "first step {}", r[0]);
}

/// Limits are ranged like the other parameters: a subnormal or absurd one
/// is refused at construction, naming the limit and its channel.
#[test]
fn limits_out_of_range_are_refused() {
    for (v, a, d, j, name) in [
        (Some(1e-310), None, None, None, "velocity"),
        (None, Some(5e-324), None, None, "acceleration"),
        (None, Some(1.0), Some(1e-315), None, "deceleration"),
        (None, None, Some(2e6), None, "deceleration"),
        (None, None, None, Some(1e-320), "jerk"),
        (Some(1e7), None, None, None, "velocity"),
        (None, None, None, Some(1e10), "jerk"),
    ] {
        let limits = ReferenceLimits {
            velocity: v,
            acceleration: a,
            deceleration: d,
            jerk: j,
        };
        let e = controller::<f64>(0.01, limits).unwrap_err();
        assert_eq!((e.channel, e.parameter), (Some("linear"), name));
        assert!(
            matches!(e.kind, ErrorKind::OutOfRange { .. }),
            "{name}: {e}"
        );
    }
    let e = controller::<f32>(
        0.01,
        ReferenceLimits {
            velocity: Some(1e-40),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.parameter, "velocity");
}

/// After a reset at a speed above the velocity limit, the reference starts
/// at the measurement (bumpless) and comes back within the limit at the
/// acceleration limit, then stays within it; without an acceleration limit
/// it is back at once.
#[test]
fn a_reset_above_the_velocity_limit_comes_back_at_the_acceleration_limit() {
    for acceleration in [Some(0.5), None] {
        let mut controller = controller::<f64>(
            0.01,
            ReferenceLimits {
                velocity: Some(0.1),
                acceleration,
                ..Default::default()
            },
        )
        .unwrap();
        let moving = Velocities {
            linear: 0.99,
            angular: 0.0,
        };
        controller.reset(moving, 0.0, 0.0).unwrap();
        let r = shaped(&mut controller, &[1.0; 400]);
        match acceleration {
            Some(a) => {
                // 0.89 m/s to shed at 0.5 m/s²: 178 samples
                assert!((r[0] - (0.99 - a * 0.01)).abs() < 1e-12, "{}", r[0]);
                for w in r.windows(2) {
                    assert!((w[1] - w[0]).abs() <= a * 0.01 * (1.0 + 1e-12));
                }
                let back = r.iter().position(|&x| x <= 0.1).unwrap();
                assert_eq!(back, 177);
            }
            None => assert_eq!(r[0], 0.1),
        }
        assert!(r.iter().skip(200).all(|&x| x == 0.1));
    }
}
