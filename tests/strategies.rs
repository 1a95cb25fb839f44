//! The exported strategies generate what they promise, and the checker runs.
#![cfg(feature = "proptest")]

use adrc::strategies::{check_channel, check_controller, disturbances};
use adrc::{Disturbance, DisturbanceClass, Velocities, VelocityConfig};
use proptest::prelude::*;

/// Every constant of the generated disturbance's own profile is within
/// the class it was drawn from.
fn inside(
    p: adrc::Profile<f64>,
    class: DisturbanceClass<f64>,
    magnitude: f64,
) -> Result<(), TestCaseError> {
    let slack = 1.0 + 1e-9;
    prop_assert!(p.magnitude.is_some_and(|m| m <= magnitude * slack), "{p:?}");
    match class {
        DisturbanceClass::BoundedRate { rate } => {
            prop_assert!(p.rate <= rate * slack && p.jump == 0.0, "{p:?}");
        }
        DisturbanceClass::BoundedVariation { variation } => {
            prop_assert!(
                p.rate == 0.0 && p.variation.is_some_and(|v| v <= variation * slack),
                "{p:?}"
            );
        }
        DisturbanceClass::RateAndJumps { rate, jump, dwell } => {
            prop_assert!(p.rate <= rate * slack && p.jump <= jump * slack, "{p:?}");
            prop_assert!(p.dwell.is_none_or(|d| d >= dwell * (1.0 - 1e-12)), "{p:?}");
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn generated_disturbances_stay_in_their_class(
        d_rate in disturbances(DisturbanceClass::BoundedRate { rate: 3.0 }, 2.0).unwrap(),
        d_var in disturbances(DisturbanceClass::BoundedVariation { variation: 1.5 }, 1.0).unwrap(),
        d_mix in disturbances(DisturbanceClass::RateAndJumps { rate: 3.0, jump: 0.5, dwell: 0.4 }, 2.0).unwrap(),
    ) {
        inside(d_rate.profile(), DisturbanceClass::BoundedRate { rate: 3.0 }, 2.0)?;
        inside(d_var.profile(), DisturbanceClass::BoundedVariation { variation: 1.5 }, 1.0)?;
        inside(d_mix.profile(), DisturbanceClass::RateAndJumps { rate: 3.0, jump: 0.5, dwell: 0.4 }, 2.0)?;
        // the profile is honest about the values too
        for i in 0..2000 {
            let t = i as f64 * 0.01;
            prop_assert!(d_rate.value(t).abs() <= 2.0 * (1.0 + 1e-9));
            prop_assert!(d_mix.value(t).abs() <= 2.0 * (1.0 + 1e-9));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn the_paper_tuning_against_rough_ground(
        d_tau in disturbances(DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 0.5 }, 3.0).unwrap(),
        d_force in disturbances(DisturbanceClass::RateAndJumps { rate: 2.0, jump: 5.0, dwell: 0.5 }, 15.0).unwrap(),
    ) {
        let config = VelocityConfig::<f64>::paper_experiment();
        let reference = Velocities { linear: 0.3, angular: 0.5 };
        let report = check_controller(&config, reference, &d_tau, &d_force, 10.0)?;
        prop_assert!(report.compatible, "{report:?}");
        prop_assert_eq!(report.saturated_samples, 0);
    }

    #[test]
    fn one_channel_alone(d in disturbances(DisturbanceClass::BoundedVariation { variation: 2.0 }, 2.0).unwrap()) {
        let mut config = VelocityConfig::<f64>::paper_experiment().angular;
        config.output_limit = Some(24.17);
        let report = check_channel(&config, 0.01, 0.2, &d, 10.0)?;
        prop_assert!(report.worst_error <= report.error_bound);
    }
}

/// A tuning whose motors are too weak is reported, not passed: the
/// checker says incompatible, the simulation saturates, and no bound is
/// asserted on a loop that left its linear regime.
#[test]
fn weak_motors_are_reported() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.mixer.torque_limit *= 0.02; // F_max ≈ 1.7 N, τ̄max ≈ 0.5 N·m
    let d_tau = adrc::Step {
        time: 1.0,
        height: 2.0,
    };
    let d_force = adrc::Step {
        time: 1.0,
        height: 10.0,
    };
    let report = check_controller(
        &config,
        Velocities {
            linear: 0.3,
            angular: 0.5,
        },
        &d_tau,
        &d_force,
        5.0,
    )
    .unwrap();
    assert!(!report.compatible);
    assert!(report.saturated_samples > 0);
}

/// Before: invalid classes panicked inside proptest ("min > max") and an
/// infinite horizon never returned. Now both are refused.
#[test]
fn invalid_inputs_are_errors_not_panics() {
    let bad = [
        (
            DisturbanceClass::RateAndJumps {
                rate: -1.0,
                jump: 1.0,
                dwell: f64::NAN,
            },
            1.0,
            "rate",
        ),
        (
            DisturbanceClass::RateAndJumps {
                rate: 1.0,
                jump: 1.0,
                dwell: f64::NAN,
            },
            1.0,
            "dwell",
        ),
        (
            DisturbanceClass::BoundedRate { rate: 1.0 },
            f64::NAN,
            "magnitude",
        ),
        (
            DisturbanceClass::BoundedVariation {
                variation: f64::INFINITY,
            },
            1.0,
            "variation",
        ),
    ];
    for (class, magnitude, parameter) in bad {
        let err = disturbances(class, magnitude).unwrap_err();
        assert_eq!(err.parameter, parameter);
    }
    let config = VelocityConfig::<f64>::paper_experiment();
    let reference = Velocities {
        linear: 0.3,
        angular: 0.5,
    };
    let d = adrc::Constant { value: 0.0 };
    for horizon in [f64::INFINITY, f64::NAN, -1.0, 1e9] {
        let err = check_controller(&config, reference, &d, &d, horizon).unwrap_err();
        assert!(err.to_string().contains("horizon"), "{err}");
    }
}
