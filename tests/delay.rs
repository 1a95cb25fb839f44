//! The delay-compensated observer: a channel told of its actuator's delay
//! (and lag) feeds its observer the input acting on the plant, so its
//! estimate stays right through reference steps and disturbances, where an
//! observer fed the input just computed books the delay as disturbance.
//! `ActuatedLoop`, the range and track certificates and the margins
//! certify the loop with its declared actuator (`tests/actuated.rs`,
//! `tests/margins.rs`); the certificates of the ideal loop refuse it.

mod common;

use std::collections::VecDeque;

use adrc::{
    Actuator, Adrc, AdrcConfig, Channel, Discretization, ErrorKind, ObserverGains, PiGains,
    PlantConfig, SaturatedScalarPlant, MAX_DELAY,
};
use common::{c, f};
use nalgebra::RealField;

const PERIOD: f64 = 0.02;
const MASS: f64 = 45.0;

fn config<T: RealField + Copy>(actuator: Actuator<T>) -> AdrcConfig<T> {
    AdrcConfig {
        inertia: c(MASS),
        controller: PiGains::Bandwidth { omega_c: c(3.0) },
        observer: ObserverGains::Bandwidth { omega_o: c(15.0) },
        discretization: Discretization::ZeroOrderHold,
        output_limit: Some(c(500.0)),
        plausibility: Default::default(),
        actuator,
    }
}

/// What one run shows: the RMS of the disturbance estimate's error through
/// the reference step, of the tracking error from the reference step on,
/// and the last error.
struct Run {
    estimate_rms: f64,
    tracking_rms: f64,
    last_error: f64,
}

/// A reference step to 0.5 m/s at 0.5 s and a 50 N drag step at 4 s, on a
/// plant whose input arrives `delay` samples late and through a first-order
/// lag of `lag` s (integrated exactly over 20 substeps), the controller
/// told of `declared`.
fn run<T: RealField + Copy>(delay: usize, lag: f64, declared: Actuator<T>) -> Run {
    let mut channel = Adrc::new(&config(declared), c(PERIOD)).unwrap();
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: c(MASS),
            input_limit: None,
            panels: 1,
        },
        T::zero(),
    )
    .unwrap();
    let mut line: VecDeque<f64> = std::iter::repeat_n(0.0, delay).collect();
    let substeps = 20;
    let h = PERIOD / f64::from(substeps);
    let mut acting = 0.0;
    let (mut est, mut n) = (0.0, 0);
    let (mut track, mut m) = (0.0, 0);
    let mut last_error = 0.0;
    for k in 0..500 {
        let t = k as f64 * PERIOD;
        let r = if t >= 0.5 { 0.5 } else { 0.0 };
        let drag = if t >= 4.0 { -50.0 } else { 0.0 };
        let out = channel.step(c(r), plant.output());
        line.push_back(f(out.applied));
        let command = line.pop_front().unwrap();
        for _ in 0..substeps {
            let u = if lag > 0.0 {
                // the exact mean of the lagged input over the substep
                let reached = -(-h / lag).exp_m1();
                let mean = acting + (command - acting) * (1.0 - reached * lag / h);
                acting += (command - acting) * reached;
                mean
            } else {
                command
            };
            plant.advance(c(u), T::zero(), c(h), |_| c(drag));
        }
        if t >= 0.5 {
            track += (r - f(plant.output())).powi(2);
            m += 1;
        }
        // the estimate through the reference step, where there is no
        // disturbance to estimate: all of its error comes from the input
        // it was fed (the drag step's own transient is the same for both)
        if (0.5..4.0).contains(&t) {
            let d_err = f(out.disturbance) - drag;
            est += d_err * d_err;
            n += 1;
        }
        last_error = r - f(plant.output());
    }
    Run {
        estimate_rms: (est / f64::from(n)).sqrt(),
        tracking_rms: (track / f64::from(m)).sqrt(),
        last_error,
    }
}

fn declared<T>(delay: u32, lag: Option<T>) -> Actuator<T> {
    Actuator { delay, lag }
}

/// With the delay declared, the loop settles for 1 to 4 samples of delay
/// and the estimate through a reference step is exact (the observer's model
/// is the plant), where an observer fed the input just computed books the
/// delay as disturbance (measured: RMS 2.8, 7.1, 15.6 and 72.8 N for 1 to 4
/// samples on this 45 kg robot). What that does to tracking is honest to
/// state: the blind observer's phantom disturbance acts as a little lead,
/// so at 1 and 2 samples it tracks 4-5 % better (0.047 against 0.049 m/s
/// RMS); at 3 samples compensation wins by 3 %, and at 4, the blind loop's
/// delay margin, it oscillates (0.25 against 0.068 m/s).
fn compensation_converges_and_beats_none<T: RealField + Copy>() {
    for delay in 1..=4 {
        let told = run::<T>(delay, 0.0, declared(delay as u32, None));
        let blind = run::<T>(delay, 0.0, declared(0, None));
        assert!(
            told.last_error.abs() < 1e-4,
            "delay {delay}: error {} at the end",
            told.last_error
        );
        let ratio = told.estimate_rms / blind.estimate_rms;
        println!(
            "delay {delay}: estimate RMS {:.3} N told, {:.3} N blind ({ratio:.3}); tracking RMS {:.4} / {:.4} m/s",
            told.estimate_rms, blind.estimate_rms, told.tracking_rms, blind.tracking_rms
        );
        // exact up to rounding (f32 leaves 2e-4 N)
        assert!(
            told.estimate_rms < 1e-3,
            "delay {delay}: {}",
            told.estimate_rms
        );
        assert!(ratio < 0.5, "delay {delay}: ratio {ratio}");
        if delay == 4 {
            assert!(blind.tracking_rms > 2.0 * told.tracking_rms);
        }
    }
}

#[test]
fn compensation_converges_and_beats_none_f64() {
    compensation_converges_and_beats_none::<f64>();
}

#[test]
fn compensation_converges_and_beats_none_f32() {
    compensation_converges_and_beats_none::<f32>();
}

/// A declared lag on top of the delay: the observer models the lagged
/// input's mean over each period, which the plant integrates exactly.
#[test]
fn a_declared_lag_is_compensated_too() {
    let told = run::<f64>(1, 0.015, declared(1, Some(0.015)));
    let delay_only = run::<f64>(1, 0.015, declared(1, None));
    println!(
        "1 sample + 15 ms: estimate RMS {:.3} N with the lag, {:.3} N without",
        told.estimate_rms, delay_only.estimate_rms
    );
    assert!(told.last_error.abs() < 1e-4);
    assert!(told.estimate_rms < 0.5 * delay_only.estimate_rms);
}

#[test]
fn a_declared_actuator_is_validated_and_refused_by_the_certificates_of_the_ideal_loop() {
    let too_long = config::<f64>(declared(MAX_DELAY as u32 + 1, None));
    let e = Adrc::new(&too_long, PERIOD).unwrap_err();
    assert_eq!(e.parameter, "delay");
    // a negative lag, and 15 ms typed as 15
    for lag in [-1.0, 15.0] {
        let e = Adrc::new(&config::<f64>(declared(1, Some(lag))), PERIOD).unwrap_err();
        assert_eq!(e.parameter, "lag");
    }
    let delayed = config::<f64>(declared(1, None));
    for e in [
        delayed.sampled_loop(PERIOD).unwrap_err(),
        delayed.closed_loop().unwrap_err(),
    ] {
        assert_eq!(e.parameter, "actuator");
        assert!(matches!(e.kind, ErrorKind::Unmodelled { .. }), "{e}");
    }
}
