//! One ADRC channel (eqs. 17-21) in closed loop on the saturated plant
//! (eqs. 15-16), with the paper's experimental gains (Section 5).

mod common;

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, ObserverGains, Pi, PiConfig, PiGains, VelocityConfig,
};
use common::{c, closed_loop, f, Sample};
use nalgebra::RealField;

/// The sample period of every channel here (s).
const PERIOD: f64 = 0.01;

/// The paper's angular and linear channels, in `T`, with a chosen
/// discretization: `(config, b, limit)`.
fn paper_channels<T: RealField + Copy>(
    discretization: Discretization,
) -> [(AdrcConfig<T>, f64, f64); 2] {
    let paper = VelocityConfig::<T>::paper_experiment();
    let with = |mut cfg: AdrcConfig<T>, limit: f64| {
        cfg.discretization = discretization;
        cfg.output_limit = Some(c(limit));
        (cfg, f(cfg.inertia), limit)
    };
    [with(paper.angular, 24.17), with(paper.linear, 83.33)]
}

fn last(log: &[Sample], seconds: f64) -> impl Iterator<Item = &Sample> {
    let end = log.last().unwrap().t;
    log.iter().filter(move |s| s.t >= end - seconds)
}

/// Step reference at t = 1 s, step disturbance at t = 60 s; both channels
/// must end with zero tracking error and an exact disturbance estimate.
fn tracks_step_under_step_disturbance<T: RealField + Copy>(
    discretization: Discretization,
    tolerance: f64,
) {
    for (cfg, b, limit) in paper_channels::<T>(discretization) {
        let r = 0.3;
        let d_step = -0.1 * limit; // a friction jump of 10 % of the actuator bound
        let mut channel = Adrc::new(&cfg, c(PERIOD)).unwrap();
        // the linear channel's slowest closed-loop pole is about −0.008 rad/s
        // (s² + (kP/m)s + kI/m): give it time
        let log = closed_loop(
            &mut channel,
            b,
            Some(limit),
            120_000,
            |t| if t >= 1.0 { r } else { 0.0 },
            |t| if t >= 60.0 { d_step } else { 0.0 },
        );
        let worst_e = last(&log, 10.0)
            .map(|s| s.out.error.abs())
            .fold(0.0, f64::max);
        // zero steady-state error, not a small offset: the error still
        // shrinks at the end (an offset would not)
        let earlier = log
            .iter()
            .filter(|s| (700.0..710.0).contains(&s.t))
            .map(|s| s.out.error.abs())
            .fold(0.0, f64::max);
        // ... unless it already sits at the float type's resolution
        let resolution = 64.0 * f(T::default_epsilon()) * r;
        assert!(
            worst_e <= 0.5 * earlier || worst_e < resolution,
            "b={b}: {worst_e} vs {earlier}"
        );
        let worst_d = last(&log, 10.0)
            .map(|s| (s.out.disturbance - s.disturbance).abs())
            .fold(0.0, f64::max);
        assert!(worst_e < tolerance * r, "b={b}: final |e| = {worst_e}");
        assert!(
            worst_d < tolerance * d_step.abs(),
            "b={b}: final |d̂ − d| = {worst_d}"
        );
        assert!(
            log.iter().all(|s| !s.out.saturated && !s.out.faults.any()),
            "b={b}"
        );
    }
}

#[test]
fn paper_gains_track_with_zero_steady_state_error_f64() {
    tracks_step_under_step_disturbance::<f64>(Discretization::ForwardEuler, 1e-5);
    tracks_step_under_step_disturbance::<f64>(Discretization::ZeroOrderHold, 1e-5);
}

#[test]
fn paper_gains_track_with_zero_steady_state_error_f32() {
    tracks_step_under_step_disturbance::<f32>(Discretization::ForwardEuler, 1e-3);
    tracks_step_under_step_disturbance::<f32>(Discretization::ZeroOrderHold, 1e-3);
}

/// A tuning that saturates: a large step against a small bound.
fn saturating_config() -> AdrcConfig<f64> {
    AdrcConfig {
        inertia: 0.2,
        controller: PiGains::Bandwidth { omega_c: 4.0 },
        observer: ObserverGains::Bandwidth { omega_o: 40.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: Some(1.0),
        plausibility: Default::default(),
        actuator: Default::default(),
    }
}

#[test]
fn observer_fed_the_applied_input_does_not_wind_up() {
    // 0.5 N·m of the 1 N·m bound goes to a constant disturbance; a 2 rad/s
    // step then keeps the actuator at its bound for a while
    let d = -0.5;
    let mut channel = Adrc::new(&saturating_config(), PERIOD).unwrap();
    let log = closed_loop(&mut channel, 0.2, Some(1.0), 3_000, |_| 2.0, |_| d);
    let saturated: Vec<_> = log.iter().filter(|s| s.out.saturated).collect();
    assert!(saturated.len() > 20, "the scenario must saturate");
    // while saturated, the estimate stays on the true disturbance
    for s in saturated.iter().filter(|s| s.t > 0.5) {
        assert!(
            (s.out.disturbance - d).abs() < 1e-3,
            "t={} d̂={}",
            s.t,
            s.out.disturbance
        );
    }
    // and the integral does not grow while the actuator is at its bound
    let first = saturated.iter().find(|s| s.t > 0.5).unwrap();
    let last_sat = saturated.last().unwrap();
    assert!(last_sat.out.integral_state - first.out.integral_state <= 0.01 * 2.0 + 1e-12);
    // the loop settles with little overshoot (a wound-up integral would
    // carry the output far past the reference)
    let peak = log.iter().map(|s| s.y).fold(f64::MIN, f64::max);
    assert!(peak < 2.1, "peak {peak}");
    assert!((log.last().unwrap().y - 2.0).abs() < 1e-6);
}

/// The same loop with an observer fed the *commanded* input: what the crate
/// avoids. Kept as a test so that the claim in the docs stays measured.
#[test]
fn observer_fed_the_command_winds_up() {
    let cfg = saturating_config();
    let mut eso = adrc::Eso::new(&cfg.eso(), PERIOD).unwrap();
    let mut pi = Pi::new(&cfg.pi(), PERIOD).unwrap();
    let (d, mut y, period) = (-0.5, 0.0, 0.01);
    let mut worst = 0.0_f64;
    for _ in 0..300 {
        let u_pi = pi.step(2.0, y).command;
        let command = -eso.disturbance() + u_pi;
        let applied = command.clamp(-1.0, 1.0);
        eso.update(y, command); // wrong on purpose
        y += (applied + d) * period / 0.2;
        worst = worst.max((eso.disturbance() - d).abs());
    }
    assert!(
        worst > 0.5,
        "the commanded-input observer drifts by {worst}"
    );
}

fn bumpless<T: RealField + Copy, C: Channel<T>>(channel: &mut C, y: f64, manual: f64) {
    channel.reset(c(y), c(manual)).unwrap();
    // the planner starts from the current velocity
    let out = channel.step(c(y), c(y));
    assert!(
        (f(out.output) - manual).abs() <= 1e-6 * manual.abs().max(1.0),
        "{}",
        f(out.output)
    );
}

#[test]
fn reset_is_bumpless() {
    for (cfg, _, _) in paper_channels::<f64>(Discretization::ForwardEuler) {
        let mut channel = Adrc::new(&cfg, PERIOD).unwrap();
        // some history first, so the reset really replaces state
        for k in 0..100 {
            channel.step(0.3, f64::from(k) * 1e-3);
        }
        bumpless(&mut channel, 0.25, 3.7);
        let mut pi = Pi::new(&cfg.pi(), PERIOD).unwrap();
        bumpless(&mut pi, 0.25, -3.7);
    }
    for (cfg, _, _) in paper_channels::<f32>(Discretization::ZeroOrderHold) {
        bumpless(&mut Adrc::new(&cfg, c(PERIOD)).unwrap(), 0.1, 1.5);
    }
}

#[test]
fn reset_refuses_non_finite_and_changes_nothing() {
    let [(cfg, _, _), _] = paper_channels::<f64>(Discretization::ZeroOrderHold);
    let mut channel = Adrc::new(&cfg, PERIOD).unwrap();
    channel.step(0.3, 0.1);
    let before = channel;
    assert!(channel.reset(f64::NAN, 1.0).is_err());
    assert!(channel.reset(0.0, f64::INFINITY).is_err());
    assert_eq!(channel, before);
}

#[test]
fn non_finite_inputs_hold_the_last_applied_input() {
    let [(cfg, _, _), _] = paper_channels::<f64>(Discretization::ZeroOrderHold);
    let mut channel = Adrc::new(&cfg, PERIOD).unwrap();
    let mut last = 0.0;
    for k in 0..50 {
        last = channel.step(0.3, 0.002 * f64::from(k)).applied;
    }
    let frozen = channel;
    for (r, y) in [
        (f64::NAN, 0.1),
        (0.3, f64::NAN),
        (0.3, f64::INFINITY),
        (f64::NEG_INFINITY, 0.0),
    ] {
        let out = channel.step(r, y);
        assert!(out.faults.any());
        assert_eq!(out.faults.reference, !r.is_finite());
        assert_eq!(out.faults.measurement, !y.is_finite());
        assert_eq!(out.applied, last);
        assert_eq!(channel.eso(), frozen.eso(), "the observer must not change");
        assert_eq!(channel.pi().integral(), frozen.pi().integral());
    }
    // a finite but impossible jump of the measurement: flagged, held
    let out = channel.step(0.3, -f64::MAX);
    assert!(out.faults.implausible && !out.faults.measurement && out.applied == last);
    assert_eq!(channel.eso(), frozen.eso());
    // valid data again: the channel resumes from where it was
    let out = channel.step(0.3, 0.1);
    assert!(!out.faults.any() && out.applied.is_finite());
    assert_ne!(channel, frozen);

    // a huge but finite reference overflows the command (kP = 30): flagged
    let [_, (cfg, _, _)] = paper_channels::<f64>(Discretization::ZeroOrderHold);
    let mut channel = Adrc::new(&cfg, PERIOD).unwrap();
    let out = channel.step(f64::MAX, 0.0);
    assert!(out.faults.numeric && out.applied == 0.0);
}

#[test]
fn pi_baseline_config_is_refused_when_unstable() {
    let bad = PiConfig::<f64> {
        inertia: 0.2,
        controller: PiGains::Explicit { kp: 1.0, ki: -0.1 },
        output_limit: Some(1.0),
        plausibility: Default::default(),
    };
    let err = Pi::new(&bad, PERIOD).unwrap_err();
    assert_eq!(err.parameter, "ki");
    assert_eq!(err.kind, adrc::ErrorKind::NotHurwitz);
    let err = Pi::new(
        &PiConfig {
            output_limit: Some(0.0),
            plausibility: Default::default(),
            ..bad
        },
        PERIOD,
    )
    .unwrap_err();
    assert_eq!(err.parameter, "ki", "gains are checked first");
    let ok = PiConfig {
        controller: PiGains::Bandwidth { omega_c: 2.0 },
        ..bad
    };
    let err = Pi::new(
        &PiConfig {
            output_limit: Some(-1.0),
            plausibility: Default::default(),
            ..ok
        },
        PERIOD,
    )
    .unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("output_limit", adrc::ErrorKind::NonPositive)
    );
    let pi = Pi::new(&ok, PERIOD).unwrap();
    assert!((pi.kp() - 0.8).abs() < 1e-12 && (pi.ki() - 0.8).abs() < 1e-12);
}
