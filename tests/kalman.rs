//! The velocity Kalman filter.

use adrc::{ErrorKind, KalmanConfig, VelocityKalman};
use proptest::prelude::*;

#[test]
fn bad_configurations_are_refused() {
    let ok = KalmanConfig {
        period: 0.01,
        accel_noise: 0.0098,
        encoder_noise: 0.02,
        max_acceleration: None,
    };
    for (cfg, parameter, kind) in [
        (
            KalmanConfig { period: 0.0, ..ok },
            "period",
            ErrorKind::NonPositive,
        ),
        (
            KalmanConfig {
                accel_noise: f64::NAN,
                ..ok
            },
            "accel_noise",
            ErrorKind::NonFinite,
        ),
        (
            KalmanConfig {
                encoder_noise: -1.0,
                ..ok
            },
            "encoder_noise",
            ErrorKind::NonPositive,
        ),
    ] {
        let err = VelocityKalman::new(&cfg).unwrap_err();
        assert_eq!((err.parameter, err.kind), (parameter, kind));
    }
}

#[test]
fn tracks_an_accelerating_robot_in_f32() {
    let mut kf = VelocityKalman::new(&KalmanConfig {
        period: 0.01_f32,
        accel_noise: 0.0098,
        encoder_noise: 0.02,
        max_acceleration: None,
    })
    .unwrap();
    let mut v = 0.0_f32;
    for _ in 0..500 {
        v += 0.01 * 0.2;
        kf.update(0.2, v);
    }
    assert!((kf.velocity() - v).abs() < 1e-3, "{} vs {v}", kf.velocity());
    // the variance settles to a positive steady value
    assert!(kf.variance() > 0.0 && kf.variance() < 0.02 * 0.02);
    // a lost encoder reading: predicted on the accelerometer alone
    let before = kf.velocity();
    kf.update(0.2, f32::NAN);
    assert!((kf.velocity() - (before + 0.002)).abs() < 1e-6);
}

fn config<T: nalgebra::RealField + Copy>() -> KalmanConfig<T> {
    KalmanConfig {
        period: nalgebra::convert(0.01),
        accel_noise: nalgebra::convert(0.0098),
        encoder_noise: nalgebra::convert(0.02),
        max_acceleration: None,
    }
}

/// Before: 101 updates of `(f64::MAX, NaN)` left the estimate at infinity
/// for good (f32: 341 updates of 1e38). Now such accelerations are skipped,
/// and valid data brings the estimate back at once.
#[test]
fn huge_accelerations_cannot_stick_the_estimate() {
    let mut kf = VelocityKalman::new(&config::<f64>()).unwrap();
    for _ in 0..101 {
        kf.update(f64::MAX, f64::NAN);
    }
    assert!(kf.velocity().is_finite() && kf.variance().is_finite());
    for _ in 0..10 {
        kf.update(0.0, 0.5);
    }
    assert!((kf.velocity() - 0.5).abs() < 1e-3, "{}", kf.velocity());

    let mut kf = VelocityKalman::new(&config::<f32>()).unwrap();
    for _ in 0..341 {
        kf.update(1e38, f32::NAN);
    }
    for _ in 0..10 {
        kf.update(0.0, 0.5);
    }
    assert!((kf.velocity() - 0.5).abs() < 1e-3, "{}", kf.velocity());
}

/// A glitching encoder: one wild reading is refused, a persistent change is
/// believed after three samples.
#[test]
fn encoder_glitches_are_gated_and_real_jumps_followed() {
    let mut kf = VelocityKalman::new(&config::<f64>()).unwrap();
    for _ in 0..300 {
        kf.update(0.0, 0.3);
    }
    let before = kf.velocity();
    kf.update(0.0, 1e6);
    assert_eq!(kf.velocity(), before);
    kf.update(0.0, 0.3);
    // the estimate itself went wrong (say, a reset to a wrong value): the
    // encoders win after three refusals
    kf.reset(100.0);
    for _ in 0..3 {
        kf.update(0.0, 0.3);
    }
    assert!((kf.velocity() - 0.3).abs() < 1e-9, "{}", kf.velocity());
}

/// Configurations the filter cannot use are refused with the reason.
#[test]
fn unusable_noise_levels_are_refused() {
    let ok = config::<f64>();
    for (cfg, parameter) in [
        (
            KalmanConfig {
                encoder_noise: 1e200,
                ..ok
            },
            "encoder_noise",
        ),
        (
            KalmanConfig {
                accel_noise: 1e-30,
                ..ok
            },
            "accel_noise",
        ),
        (KalmanConfig { period: 1e6, ..ok }, "period"),
    ] {
        let err = VelocityKalman::new(&cfg).unwrap_err();
        assert_eq!(err.parameter, parameter);
        assert!(matches!(err.kind, ErrorKind::OutOfRange { .. }), "{err}");
    }
    let err = VelocityKalman::new(&KalmanConfig {
        max_acceleration: Some(0.0),
        ..ok
    })
    .unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("max_acceleration", ErrorKind::NonPositive)
    );
}

fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(f64::MIN_POSITIVE),
        -1e300..1e300_f64,
        -1e6..1e6_f64,
        -10.0..10.0_f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Whatever came before, the filter is finite throughout; once valid
    /// data returns it is within its gate (ten standard deviations) after
    /// at most three samples, and then converges at its own rate (a time
    /// constant of about 2 s for these noise levels).
    #[test]
    fn recovers_from_any_sequence(
        garbage in prop::collection::vec((hostile(), hostile()), 0..400),
        speed in -5.0..5.0_f64,
    ) {
        let mut kf = VelocityKalman::new(&config::<f64>()).unwrap();
        for (a, v) in garbage {
            let out = kf.update(a, v);
            prop_assert!(out.is_finite() && kf.variance().is_finite());
        }
        for _ in 0..3 {
            kf.update(0.0, speed);
        }
        let gate = 10.0 * (kf.variance() + 0.02 * 0.02).sqrt();
        prop_assert!((kf.velocity() - speed).abs() <= gate, "{} vs {speed}", kf.velocity());
        for _ in 0..2000 {
            kf.update(0.0, speed);
        }
        prop_assert!((kf.velocity() - speed).abs() < 1e-3, "{} vs {speed}", kf.velocity());
    }
}
