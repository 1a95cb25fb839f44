//! `VelocityKalman` on a byte-derived configuration and sequence of
//! (acceleration, encoder speed): the estimate and its variance stay finite
//! whatever the input; afterwards a run of valid samples at a constant speed
//! brings the estimate to it, within the time the filter's slowest
//! steady-state gain allows (checked where that is under 5000 samples).
#![no_main]

use adrc::{KalmanConfig, VelocityKalman};
use adrc_fuzz::{known, Bytes, Num};
use libfuzzer_sys::fuzz_target;

fn kalman<T: Num>(bytes: &mut Bytes) {
    let mut config = KalmanConfig {
        period: T::of(0.01),
        accel_noise: T::of(0.0098),
        encoder_noise: T::of(0.01),
        max_acceleration: None,
    };
    for _ in 0..bytes.u8() % 5 {
        match bytes.u8() % 4 {
            0 => config.period = bytes.mutate(config.period),
            1 => config.accel_noise = bytes.mutate(config.accel_noise),
            2 => config.encoder_noise = bytes.mutate(config.encoder_noise),
            _ => config.max_acceleration = bytes.option(50.0),
        }
    }
    let Ok(mut kf) = VelocityKalman::new(&config) else {
        return;
    };
    let mut n = 0;
    while !bytes.is_empty() && n < 4096 {
        n += 1;
        let (a, e): (T, T) = (bytes.value(10.0), bytes.value(2.0));
        let v = kf.update(a, e);
        // finding 5: an unbounded max_acceleration lets the prediction overflow
        let huge = config
            .max_acceleration
            .is_some_and(|m| m.f() * config.period.f() > T::special(3).f() * 1e-20);
        if !v.is_finite() && huge && known(5, || format!("estimate {v:?}, {config:?}")) {
            return;
        }
        assert!(
            v.is_finite() && v.same(kf.velocity()),
            "estimate {v:?} after update({a:?}, {e:?}) #{n}, {config:?}: {kf:?}"
        );
        let p = kf.variance();
        assert!(
            p.is_finite() && p >= T::zero(),
            "variance {p:?} after update({a:?}, {e:?}) #{n}, {config:?}: {kf:?}"
        );
    }
    // recovery: the error contracts by (1 − K) per accepted sample with
    // K ≥ K_ss (the variance never drops below its steady state), an error
    // beyond the 10σ gate restarts the filter within three samples, and
    // inside it the error is at most 10·sqrt(P_max + q + r)
    let speed = T::of(bytes.moderate(20.0));
    let (t, sa, se) = (
        config.period.f(),
        config.accel_noise.f(),
        config.encoder_noise.f(),
    );
    let (q, r) = ((t * sa).powi(2), se * se);
    let p_minus = 0.5 * (q + (q * q + 4.0 * q * r).sqrt());
    let k_ss = p_minus / (p_minus + r);
    let e0 = 10.0 * (1e4 * r + q + r).sqrt();
    let samples = 5000;
    let expected = e0 * (1.0 - k_ss).powi(samples - 3);
    for _ in 0..samples {
        kf.update(T::zero(), speed);
    }
    let tol = 1e-3 + 64.0 * T::EPS * speed.f().abs();
    if expected < 0.5e-3 {
        assert!(
            (kf.velocity().f() - speed.f()).abs() <= tol,
            "no recovery: {:?} after {samples} samples of {speed:?}, {config:?}: {kf:?}",
            kf.velocity()
        );
    }
}

fuzz_target!(|data: &[u8]| {
    let mut bytes = Bytes::new(data);
    if bytes.u8() & 1 == 0 {
        kalman::<f64>(&mut bytes);
    } else {
        kalman::<f32>(&mut bytes);
    }
});
