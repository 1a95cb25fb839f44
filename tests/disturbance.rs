//! Disturbances know their class constants (Assumption 2.3): checked here
//! on dense samples.

use adrc::{
    Constant, Disturbance, DisturbanceClass, FrictionJumps, Profile, PulseTrain, Ramp, Sine, Step,
    Sum,
};
use std::f64::consts::PI;

/// Samples `d` every `dt` over `[0, horizon]` (with `d = 0` before 0) and
/// checks the profile: magnitude, rate between jumps, jump heights, dwell,
/// total variation. A sample difference counts as a jump when it exceeds
/// what the rate allows by a margin.
fn check(d: &impl Disturbance<f64>, horizon: f64, dt: f64) -> Profile<f64> {
    let p = d.profile();
    let n = (horizon / dt) as usize;
    let mut previous = 0.0; // d(0⁻)
    let mut last_jump: Option<f64> = None;
    let mut variation = 0.0;
    for i in 0..=n {
        let t = i as f64 * dt;
        let v = d.value(t);
        if let Some(m) = p.magnitude {
            assert!(v.abs() <= m * (1.0 + 1e-12) + 1e-12, "|d({t})| = {v} > {m}");
        }
        let step = v - previous;
        variation += step.abs();
        let allowed = p.rate * dt * (1.0 + 1e-9) + 1e-12;
        if step.abs() > allowed {
            // a jump inside (t − dt, t]: its height, less what the rate explains
            let height = step.abs() - p.rate * dt;
            assert!(
                height <= p.jump * (1.0 + 1e-9) + 1e-12,
                "jump {height} at {t} > {}",
                p.jump
            );
            if let (Some(prev), Some(dwell)) = (last_jump, p.dwell) {
                assert!(
                    t - prev >= dwell - 2.0 * dt,
                    "jumps at {prev} and {t} closer than {dwell}"
                );
            }
            if last_jump.is_some() {
                assert!(p.dwell.is_some(), "two jumps, yet the profile says fewer");
            }
            last_jump = Some(t);
        }
        previous = v;
    }
    if let Some(total) = p.variation {
        assert!(
            variation <= total * (1.0 + 1e-9) + 1e-12,
            "variation {variation} > {total}"
        );
    }
    p
}

#[test]
fn built_ins_know_their_constants() {
    let p = check(&Constant { value: -1.5 }, 5.0, 1e-3);
    assert_eq!(
        (p.magnitude, p.rate, p.jump, p.variation),
        (Some(1.5), 0.0, 1.5, Some(1.5))
    );
    let p = check(
        &Step {
            time: 1.25,
            height: 2.0,
        },
        5.0,
        1e-3,
    );
    assert_eq!(
        p.class(),
        Some(DisturbanceClass::BoundedVariation { variation: 2.0 })
    );
    let p = check(
        &Ramp {
            start: 0.5,
            slope: -3.0,
        },
        5.0,
        1e-3,
    );
    assert_eq!(
        (p.magnitude, p.rate, p.class()),
        (None, 3.0, Some(DisturbanceClass::BoundedRate { rate: 3.0 }))
    );
    let p = check(
        &Sine {
            amplitude: 2.0,
            frequency: 7.0,
            phase: 0.0,
        },
        5.0,
        1e-4,
    );
    assert_eq!((p.rate, p.jump), (14.0, 0.0));
    // a phase makes d(0) ≠ 0: a jump at t = 0
    let p = check(
        &Sine {
            amplitude: 2.0,
            frequency: 7.0,
            phase: 0.5,
        },
        5.0,
        1e-4,
    );
    assert!((p.jump - 2.0 * 0.5_f64.sin()).abs() < 1e-15);
    let p = check(
        &PulseTrain {
            height: 0.7,
            period: 2.0,
            width: 0.5,
            delay: 0.3,
        },
        10.0,
        1e-3,
    );
    assert_eq!((p.dwell, p.jump, p.variation), (Some(0.5), 0.7, None));
    let jumps = FrictionJumps {
        times: [0.5, 1.5, 1.9, 4.0],
        levels: [0.2, -0.4, 0.1, 0.1],
    };
    let p = check(&jumps, 6.0, 1e-3);
    assert!((p.dwell.unwrap() - 0.4).abs() < 1e-12);
    assert!((p.variation.unwrap() - (0.2 + 0.6 + 0.5)).abs() < 1e-12);
    assert!((p.jump - 0.6).abs() < 1e-12);
}

/// The paper's Section 4.1 disturbances.
#[test]
fn the_papers_disturbances() {
    // D1 = sin(10t) + t: unbounded, |D⁺d| ≤ 11
    let d1 = Sum(
        Sine {
            amplitude: 1.0,
            frequency: 10.0,
            phase: 0.0,
        },
        Ramp {
            start: 0.0,
            slope: 1.0,
        },
    );
    let p = check(&d1, 10.0, 1e-4);
    assert_eq!(p.magnitude, None);
    assert_eq!(
        p.class(),
        Some(DisturbanceClass::BoundedRate { rate: 11.0 })
    );
    // D2 = sin(10t) + pulse(t), the pulse of period 2π, height 1, half duty
    let d2 = Sum(
        Sine {
            amplitude: 1.0,
            frequency: 10.0,
            phase: 0.0,
        },
        PulseTrain {
            height: 1.0,
            period: 2.0 * PI,
            width: PI,
            delay: 0.0,
        },
    );
    let p = check(&d2, 20.0, 1e-4);
    assert_eq!(p.magnitude, Some(2.0));
    assert_eq!(
        p.class(),
        Some(DisturbanceClass::RateAndJumps {
            rate: 10.0,
            jump: 1.0,
            dwell: PI
        })
    );
}

#[test]
fn sums_of_jumping_parts_have_no_dwell() {
    let a = Step {
        time: 1.0,
        height: 1.0,
    };
    let b = Step {
        time: 1.001,
        height: -1.0,
    };
    let p = Sum(a, b).profile();
    assert_eq!((p.dwell, p.jump, p.variation), (Some(0.0), 2.0, Some(2.0)));
    // rate-free: still in the bounded-variation class
    assert_eq!(
        p.class(),
        Some(DisturbanceClass::BoundedVariation { variation: 2.0 })
    );
    // with a rate on top, no class of the crate contains it
    let s = Sum(
        Sum(a, b),
        Sine {
            amplitude: 1.0,
            frequency: 1.0,
            phase: 0.0,
        },
    );
    assert_eq!(s.profile().class(), None);
}

#[test]
fn works_in_f32() {
    let d = Sum(
        Sine {
            amplitude: 1.0_f32,
            frequency: 10.0,
            phase: 0.0,
        },
        Ramp {
            start: 0.0,
            slope: 1.0,
        },
    );
    assert!((d.value(1.0) - (10.0_f32.sin() + 1.0)).abs() < 1e-6);
    assert_eq!(
        d.profile().class(),
        Some(DisturbanceClass::BoundedRate { rate: 11.0_f32 })
    );
}
