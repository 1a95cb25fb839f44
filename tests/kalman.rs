//! The velocity Kalman filter.

use adrc::{ErrorKind, KalmanConfig, VelocityKalman};

#[test]
fn bad_configurations_are_refused() {
    let ok = KalmanConfig {
        period: 0.01,
        accel_noise: 0.0098,
        encoder_noise: 0.02,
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
