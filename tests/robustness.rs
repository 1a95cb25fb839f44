//! Robustness: finite garbage, extreme configurations, resets, and fault
//! scenarios in closed loop on the crate's plant. Each of the hostile
//! probe's findings has a test here that failed before its fix.

mod common;

use adrc::{
    Adrc, AdrcConfig, Channel, ChannelConfig, ControllerOutput, Discretization, ErrorKind,
    MixerConfig, ObserverGains, Pi, PiConfig, PiGains, PlantConfig, SaturatedScalarPlant,
    SaturationPolicy, TrackMixer, Velocities, VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;
use proptest::prelude::*;

/// The two channels of eqs. 15-16 (no saturation of their own: the mixer
/// does it), with a multiplier on the delivered input for a failing motor.
struct Robot<T> {
    linear: SaturatedScalarPlant<T>,
    angular: SaturatedScalarPlant<T>,
}

impl<T: RealField + Copy> Robot<T> {
    fn new(mass: f64, inertia: f64) -> Self {
        let plant = |b: f64| {
            let cfg = PlantConfig {
                inertia: c(b),
                input_limit: None,
                panels: 1,
            };
            SaturatedScalarPlant::new(&cfg, T::zero()).unwrap()
        };
        Self {
            linear: plant(mass),
            angular: plant(inertia),
        }
    }

    fn measure(&self) -> Velocities<T> {
        Velocities {
            linear: self.linear.output(),
            angular: self.angular.output(),
        }
    }

    fn apply(&mut self, out: &ControllerOutput<T>, period: f64, d: (f64, f64), gain: f64) {
        let (force, torque) = (out.tracks.force * c(gain), out.tracks.torque * c(gain));
        self.linear.advance(force, T::zero(), c(period), |_| c(d.0));
        self.angular
            .advance(torque, T::zero(), c(period), |_| c(d.1));
    }
}

fn paper_adrc<T: RealField + Copy>() -> VelocityConfig<T> {
    VelocityConfig::<T>::paper_experiment()
}

fn paper_pi<T: RealField + Copy>() -> VelocityConfig<T, PiConfig<T>> {
    VelocityConfig::<T, PiConfig<T>>::paper_pi_baseline()
}

const REFERENCE: (f64, f64) = (0.3, 0.5);

fn reference<T: RealField + Copy>() -> Velocities<T> {
    Velocities {
        linear: c(REFERENCE.0),
        angular: c(REFERENCE.1),
    }
}

/// Runs `steps` samples of the paper's robot from the controller's state,
/// with `corrupt(k, measured)` deciding what the controller is told.
fn run<T, L>(
    controller: &mut VelocityController<T, L>,
    robot: &mut Robot<T>,
    steps: usize,
    mut corrupt: impl FnMut(usize, Velocities<T>) -> Velocities<T>,
) -> Vec<(f64, f64)>
where
    T: RealField + Copy,
    L: Channel<T>,
{
    let period = f(controller.period());
    let limit = controller.mixer().motor_limit();
    (0..steps)
        .map(|k| {
            let out = controller.step(reference(), corrupt(k, robot.measure()));
            assert!(out.tracks.left.is_finite() && out.tracks.right.is_finite());
            assert!(out.tracks.left.abs() <= limit && out.tracks.right.abs() <= limit);
            robot.apply(&out, period, (-2.0, 0.3), 1.0);
            let m = robot.measure();
            (f(m.linear), f(m.angular))
        })
        .collect()
}

/// Seconds after `from` until `run` stays within `tol` of `clean` for good.
fn recovery(run: &[(f64, f64)], clean: &[(f64, f64)], from: usize, period: f64, tol: f64) -> f64 {
    let last_off = (from..run.len())
        .rev()
        .find(|&k| (run[k].0 - clean[k].0).abs() > tol || (run[k].1 - clean[k].1).abs() > tol);
    last_off.map_or(0.0, |k| (k + 1 - from) as f64 * period)
}

/// A settled loop, then one sample of `spike` on `v` (or `±spike` on ω over
/// two samples): how long until the run is back on the clean one.
fn spike_recovery<T, L, C>(config: &VelocityConfig<T, C>, spike: f64, on_yaw: bool) -> f64
where
    T: RealField + Copy,
    L: Channel<T> + Copy,
    C: ChannelConfig<T, Channel = L>,
{
    let mut controller = VelocityController::new(config).unwrap();
    let mut robot = Robot::<T>::new(7.7, 0.2);
    run(&mut controller, &mut robot, 3000, |_, m| m);
    let (mut c2, mut r2) = (controller, Robot::<T>::new(7.7, 0.2));
    r2.linear.set_output(robot.linear.output());
    r2.angular.set_output(robot.angular.output());
    let clean = run(&mut c2, &mut r2, 20_000, |_, m| m);
    let hit = run(&mut controller, &mut robot, 20_000, |k, mut m| {
        if on_yaw && (k == 100 || k == 101) {
            m.angular = c(if k == 100 { spike } else { -spike });
        } else if !on_yaw && k == 100 {
            m.linear = c(spike);
        }
        m
    });
    recovery(&hit, &clean, 100, 0.01, 1e-3)
}

/// Before: a spike of `v = 1e3, 1e6, 1e10` m/s cost ADRC 6.7 s, 528 s and
/// 906 s, and `ω = ±1e300` ran ω away to 1.2e5 rad/s. Now every finite
/// spike a sensor could not have produced is held and flagged, and the run
/// never leaves the clean one by more than 1 mm/s (1 mrad/s).
#[test]
fn finite_spikes_cost_nothing() {
    for spike in [1e3, 1e6, 1e10, 1e300] {
        assert_eq!(
            spike_recovery(&paper_adrc::<f64>(), spike, false),
            0.0,
            "ADRC v {spike}"
        );
        assert_eq!(
            spike_recovery(&paper_adrc::<f64>(), spike, true),
            0.0,
            "ADRC ω ±{spike}"
        );
        assert_eq!(
            spike_recovery(&paper_pi::<f64>(), spike, false),
            0.0,
            "PI v {spike}"
        );
        assert_eq!(
            spike_recovery(&paper_adrc::<f32>(), spike.min(1e38), false),
            0.0,
            "f32"
        );
    }
}

/// The largest spike the plausibility check lets through (just under the
/// default step, 4·F_max·T/m = 0.43 m/s and 4·τ̄max·T/J = 4.8 rad/s for the
/// paper's robot) perturbs the loop; how long that lasts is the loop's own
/// transient, measured here and stated in `docs/validation.md`.
#[test]
fn spikes_below_the_check_are_the_loops_own_transient() {
    let config = paper_adrc::<f64>();
    let controller = VelocityController::new(&config).unwrap();
    let step_v = 4.0 * controller.mixer().force_limit() * 0.01 / 7.7;
    let step_w = 4.0 * controller.mixer().torque_limit() * 0.01 / 0.2;
    let v = spike_recovery(&config, REFERENCE.0 + 0.99 * step_v, false);
    let w = spike_recovery(&config, REFERENCE.1 + 0.99 * step_w / 2.0, true);
    let pi = spike_recovery(&paper_pi::<f64>(), REFERENCE.0 + 0.99 * step_v, false);
    eprintln!(
        "recovery to 1e-3 after the largest passing spike: ADRC v {v} s, ω {w} s; PI v {pi} s"
    );
    assert!(v < 4.0 && w < 2.0 && pi < 4.0, "{v} {w} {pi}");
}

/// Before: `track_height = 1e308` was accepted and made torques NaN; six
/// configurations had infinite channel limits. Now geometry is range
/// checked and every accepted one mixes finitely.
#[test]
fn extreme_geometry_is_refused() {
    let ok = MixerConfig::<f64>::from_limits(83.33, 24.17, 0.06);
    for (cfg, parameter) in [
        (
            MixerConfig {
                sprocket_diameter: 1e308,
                ..ok
            },
            "sprocket_diameter",
        ),
        (
            MixerConfig {
                track_spacing: 1e-300,
                ..ok
            },
            "track_spacing",
        ),
        (
            MixerConfig {
                torque_limit: 1e300,
                ..ok
            },
            "torque_limit",
        ),
    ] {
        let err = TrackMixer::new(&cfg).unwrap_err();
        assert_eq!(err.parameter, parameter);
        assert!(matches!(err.kind, ErrorKind::OutOfRange { .. }), "{err}");
    }
}

fn hostile() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0_f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => -1e300..1e300_f64,
        1 => -1e6..1e6_f64,
        1 => -10.0..10.0_f64,
    ]
}

/// A robot anywhere in the accepted ranges: geometry and limits at their
/// edges or in between (log-uniform), a mass from 10 g to 100 t, and the
/// plausibility the controller asks of them (full force at most 100 g, a
/// radius of gyration of at most twice the track spacing, tracks at most 100
/// sprocket diameters apart): `(mixer, mass, yaw inertia)`.
fn robot() -> impl Strategy<Value = (MixerConfig<f64>, f64, f64)> {
    let edge =
        |lo: f64, hi: f64| prop_oneof![Just(lo), Just(hi), (lo.ln()..hi.ln()).prop_map(f64::exp)];
    (
        edge(1e-3, 10.0),
        edge(1e-2, 100.0),
        edge(1e-6, 1e6),
        edge(1e-2, 1e5),
        edge(0.11, 1.99),
        prop_oneof![
            Just(SaturationPolicy::PerTrack),
            Just(SaturationPolicy::YawPriority),
            Just(SaturationPolicy::Proportional)
        ],
    )
        .prop_map(|(d, spacing, tau, mass, gyration, policy)| {
            let spacing = spacing.min(99.9 * d).max(1e-2);
            // accelerations at full force within what `new` finds plausible
            let tau = tau
                .min(0.999 * 1000.0 * mass * d / 4.0)
                .max(1.001 * 0.05 * mass * d / 4.0);
            let mixer = MixerConfig {
                sprocket_diameter: d,
                track_spacing: spacing,
                torque_limit: tau,
                policy,
            };
            (mixer, mass, mass * (gyration * spacing).powi(2))
        })
}

/// Bandwidth tunings within the period's bounds: `(ω_c T, ω_o T, Euler)`.
fn channel() -> impl Strategy<Value = (f64, f64, bool)> {
    (0.01..0.8_f64, 0.01..1.9_f64, any::<bool>())
}

fn adrc_config(period: f64, b: f64, (wc, wo, euler): (f64, f64, bool)) -> AdrcConfig<f64> {
    AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth {
            omega_c: wc / period,
        },
        observer: ObserverGains::Bandwidth {
            omega_o: wo / period,
        },
        discretization: if euler {
            Discretization::ForwardEuler
        } else {
            Discretization::ZeroOrderHold
        },
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    }
}

/// What every step must keep, whatever it is fed: finite torques within the
/// motor limit, flags that match the data, and a state within its bounds.
fn promises<T: RealField + Copy, L: Channel<T>>(
    controller: &VelocityController<T, L>,
    out: &ControllerOutput<T>,
    reference: (T, T),
    measurement: (T, T),
) -> Result<(), TestCaseError> {
    let limit = controller.mixer().motor_limit();
    prop_assert!(out.tracks.left.is_finite() && out.tracks.right.is_finite());
    prop_assert!(out.tracks.left.abs() <= limit && out.tracks.right.abs() <= limit);
    prop_assert!(out.tracks.force.is_finite() && out.tracks.torque.is_finite());
    for (ch, r, y) in [
        (&out.linear, reference.0, measurement.0),
        (&out.angular, reference.1, measurement.1),
    ] {
        prop_assert_eq!(ch.faults.reference, !r.is_finite());
        prop_assert_eq!(ch.faults.measurement, !y.is_finite());
        prop_assert!(!ch.faults.implausible || y.is_finite());
        prop_assert!(ch.applied.is_finite() && ch.integral_state.is_finite());
        prop_assert!(ch.disturbance.is_finite());
    }
    Ok(())
}

fn hostile_run<T, L, C>(
    config: &VelocityConfig<T, C>,
    data: &[(f64, f64, f64, f64)],
) -> Result<(), TestCaseError>
where
    T: RealField + Copy,
    L: Channel<T>,
    C: ChannelConfig<T, Channel = L>,
{
    let mut controller =
        VelocityController::new(config).map_err(|e| TestCaseError::fail(e.to_string()))?;
    for &(rv, rw, yv, yw) in data {
        let (r, y) = ((c::<T>(rv), c::<T>(rw)), (c::<T>(yv), c::<T>(yw)));
        let out = controller.step(
            Velocities {
                linear: r.0,
                angular: r.1,
            },
            Velocities {
                linear: y.0,
                angular: y.1,
            },
        );
        promises(&controller, &out, r, y)?;
    }
    Ok(())
}

proptest! {
    // 64 cases × 4 controllers × 500 steps = 128,000 hostile steps
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn hostile_sequences_keep_every_promise(
        data in prop::collection::vec((hostile(), hostile(), hostile(), hostile()), 500),
        (mixer, mass, yaw) in robot(),
        angular in channel(),
        linear in channel(),
        period in prop_oneof![Just(1e-3), Just(0.01), Just(0.02), Just(0.1)],
    ) {
        let adrc = VelocityConfig {
            period,
            angular: adrc_config(period, yaw, angular),
            linear: adrc_config(period, mass, linear),
            mixer,
            conditioning: Default::default(),
        };
        hostile_run(&adrc, &data)?;
        let pi = VelocityConfig {
            period,
            angular: adrc.angular.pi(),
            linear: adrc.linear.pi(),
            mixer,
            conditioning: Default::default(),
        };
        hostile_run(&pi, &data)?;
        // the same in f32
        let to32 = |x: f64| x as f32;
        let adrc32 = VelocityConfig {
            period: to32(period),
            angular: adrc_config32(period, yaw, angular),
            linear: adrc_config32(period, mass, linear),
            mixer: MixerConfig {
                sprocket_diameter: to32(mixer.sprocket_diameter),
                track_spacing: to32(mixer.track_spacing),
                torque_limit: to32(mixer.torque_limit),
                policy: mixer.policy,
            },
            conditioning: Default::default(),
        };
        hostile_run(&adrc32, &data)?;
        let pi32 = VelocityConfig {
            period: adrc32.period,
            angular: adrc32.angular.pi(),
            linear: adrc32.linear.pi(),
            mixer: adrc32.mixer,
            conditioning: Default::default(),
        };
        hostile_run(&pi32, &data)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Before: 481 of 1,112 resets to torques beyond the limits never
    /// recovered. Resets beyond the limits are refused; every reset within
    /// them recovers, for ADRC and PI.
    #[test]
    fn every_accepted_reset_recovers(
        left in -1.5..1.5_f64,
        right in -1.5..1.5_f64,
        v in -1.0..1.0_f64,
        w in -1.0..1.0_f64,
    ) {
        let limit = 83.33 * 0.06 / 4.0; // τ_max of the paper's robot
        let within = left.abs() <= limit && right.abs() <= limit;
        let measurement = Velocities { linear: v, angular: w };
        let mut adrc = VelocityController::new(&paper_adrc::<f64>()).unwrap();
        let mut pi = VelocityController::new(&paper_pi::<f64>()).unwrap();
        prop_assert_eq!(adrc.reset(measurement, left, right).is_ok(), within);
        prop_assert_eq!(pi.reset(measurement, left, right).is_ok(), within);
        if within {
            for (name, end) in [("adrc", settle(&mut adrc, measurement)), ("pi", settle(&mut pi, measurement))] {
                prop_assert!((end.0 - REFERENCE.0).abs() < 0.02 && (end.1 - REFERENCE.1).abs() < 0.02,
                    "{name}: {end:?} after reset({v}, {w}, {left}, {right})");
            }
        }
    }
}

fn adrc_config32(period: f64, b: f64, ch: (f64, f64, bool)) -> AdrcConfig<f32> {
    let cfg = adrc_config(period, b, ch);
    let (PiGains::Bandwidth { omega_c }, ObserverGains::Bandwidth { omega_o }) =
        (cfg.controller, cfg.observer)
    else {
        unreachable!()
    };
    AdrcConfig {
        inertia: cfg.inertia as f32,
        controller: PiGains::Bandwidth {
            omega_c: omega_c as f32,
        },
        observer: ObserverGains::Bandwidth {
            omega_o: omega_o as f32,
        },
        discretization: cfg.discretization,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    }
}

/// 600 s on the robot from a reset at `start` (the paper's linear ADRC
/// tuning has a mode of about 125 s); the final velocities.
fn settle<L: Channel<f64>>(
    ctl: &mut VelocityController<f64, L>,
    start: Velocities<f64>,
) -> (f64, f64) {
    let mut robot = Robot::<f64>::new(7.7, 0.2);
    robot.linear.set_output(start.linear);
    robot.angular.set_output(start.angular);
    *run(ctl, &mut robot, 60_000, |_, m| m).last().unwrap()
}

/// Before: PI gains `kp 200, ki 1e-11` with `reset(0, 1e300, 1e300)`
/// returned Ok and left the integral infinite. Now refused, and a channel
/// alone refuses an input beyond its own bound.
#[test]
fn resets_beyond_the_limits_are_refused() {
    let mut config = paper_pi::<f64>();
    config.linear.controller = PiGains::Explicit {
        kp: 200.0,
        ki: 1e-11,
    };
    let mut controller = VelocityController::new(&config).unwrap();
    let before = controller;
    let err = controller
        .reset(Velocities::default(), 1e300, 1e300)
        .unwrap_err();
    assert_eq!(err.parameter, "left");
    assert_eq!(controller, before);
    // at the limit: accepted, and the integral stays finite and bounded
    let limit = controller.mixer().motor_limit();
    controller
        .reset(Velocities::default(), limit, limit)
        .unwrap();
    let i = controller.linear().integral();
    assert!(i.is_finite() && (1e-11 * i).abs() <= 2.0 * controller.linear().output_limit());

    let cfg = PiConfig {
        inertia: 0.2,
        controller: PiGains::Explicit { kp: 1.0, ki: 1.0 },
        output_limit: Some(5.0),
        plausibility: Default::default(),
    };
    let mut pi = Pi::new(&cfg, 0.01).unwrap();
    let err = pi.reset(0.0, 6.0).unwrap_err();
    assert_eq!(err.parameter, "applied");
    let mut adrc = Adrc::new(
        &AdrcConfig {
            inertia: 0.2,
            controller: cfg.controller,
            observer: ObserverGains::Bandwidth { omega_o: 20.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: Some(5.0),
            plausibility: Default::default(),
            actuator: Default::default(),
        },
        0.01,
    )
    .unwrap();
    assert_eq!(adrc.reset(0.0, -5.5).unwrap_err().parameter, "applied");
}

/// Fault scenarios on the paper's robot: what the controller guarantees in
/// each, asserted.
fn scenario<T, L, C>(config: &VelocityConfig<T, C>, slack: f64)
where
    T: RealField + Copy,
    L: Channel<T> + Copy,
    C: ChannelConfig<T, Channel = L> + Copy,
{
    let fresh = || {
        (
            VelocityController::new(config).unwrap(),
            Robot::<T>::new(7.7, 0.2),
        )
    };
    let settled = |ctl: &mut VelocityController<T, L>, r: &mut Robot<T>| {
        run(ctl, r, 3000, |_, m| m);
    };
    let near = |m: Velocities<T>, tol: f64| {
        (f(m.linear) - REFERENCE.0).abs() < tol && (f(m.angular) - REFERENCE.1).abs() < tol
    };
    let period = f(config.period);

    // sensor dropout for k samples, within the fault timeout (25 samples):
    // the held input keeps the robot near its reference, and the loop picks
    // up where it left off
    for k in [1, 10, 24] {
        let (mut ctl, mut r) = fresh();
        settled(&mut ctl, &mut r);
        run(&mut ctl, &mut r, k, |_, _| Velocities {
            linear: c::<T>(f64::NAN),
            angular: c::<T>(f64::NAN),
        });
        assert!(
            near(r.measure(), 0.05 + slack),
            "dropout {k}: {:?}",
            r.measure()
        );
        run(&mut ctl, &mut r, 1000, |_, m| m);
        assert!(near(r.measure(), 0.01 + slack), "after dropout {k}");
    }

    // a dropout past the fault timeout: a safe stop (both track torques at
    // zero, at once without a slew limit), then back to the reference
    // once the sensors have been clean for a timeout
    let (mut ctl, mut r) = fresh();
    settled(&mut ctl, &mut r);
    let lost = Velocities {
        linear: c::<T>(f64::NAN),
        angular: c::<T>(f64::NAN),
    };
    let timeout = (0.25 / period).round() as usize;
    for k in 1..=60 {
        let out = ctl.step(reference(), lost);
        r.apply(&out, period, (-2.0, 0.3), 1.0);
        assert_eq!(out.safe_stop(), k >= timeout, "sample {k}");
        if out.safe_stop() {
            assert!(f(out.tracks.left) == 0.0 && f(out.tracks.right) == 0.0);
        }
    }
    run(&mut ctl, &mut r, 2000, |_, m| m);
    assert!(near(r.measure(), 0.01 + slack), "after a safe stop");

    // a motor that delivers only 30 % of its torque for 3 s: the observer
    // books the loss as disturbance (bounded), and nothing winds up
    let (mut ctl, mut r) = fresh();
    settled(&mut ctl, &mut r);
    for k in 0..600 {
        let out = ctl.step(reference(), r.measure());
        let gain = if k < 300 { 0.3 } else { 1.0 };
        r.apply(&out, period, (-2.0, 0.3), gain);
    }
    run(&mut ctl, &mut r, 2000, |_, m| m);
    assert!(
        near(r.measure(), 0.01 + slack),
        "after the stall: {:?}",
        r.measure()
    );

    // the mass grows by half, suddenly (the robot takes on its load): the
    // loop stays stable and keeps tracking
    let (mut ctl, mut r) = fresh();
    settled(&mut ctl, &mut r);
    let mut heavy = Robot::<T>::new(7.7 * 1.5, 0.2 * 1.5);
    heavy.linear.set_output(r.linear.output());
    heavy.angular.set_output(r.angular.output());
    let trace = run(&mut ctl, &mut heavy, 6000, |_, m| m);
    assert!(trace.iter().all(|s| s.0.abs() < 2.0 && s.1.abs() < 2.0));
    assert!(
        near(heavy.measure(), 0.02 + slack),
        "heavier: {:?}",
        heavy.measure()
    );

    // a drag beyond what the motors can give (twice F_max) for 2 s: bounded
    // during, and no wind-up: once it lets go, the overshoot is no larger
    // than that of the same loop with motors strong enough never to
    // saturate (what is left is the observer's own lag, slow in the paper's
    // linear tuning), and the loop returns to its reference
    let f_max = f(VelocityController::new(config)
        .unwrap()
        .mixer()
        .force_limit());
    let overshoot = |config: &VelocityConfig<T, C>| {
        let (mut ctl, mut r) = (
            VelocityController::new(config).unwrap(),
            Robot::<T>::new(7.7, 0.2),
        );
        run(&mut ctl, &mut r, 3000, |_, m| m);
        for _ in 0..200 {
            let out = ctl.step(reference(), r.measure());
            r.apply(&out, period, (-2.0 * f_max, 0.3), 1.0);
            assert!(f(out.linear.integral_state).is_finite());
            assert!(f(out.linear.disturbance).abs() <= 4.0 * f_max * (1.0 + 1e-6));
        }
        let trace = run(&mut ctl, &mut r, 6000, |_, m| m);
        let peak = trace.iter().map(|s| s.0).fold(f64::MIN, f64::max);
        (peak - REFERENCE.0, r.measure())
    };
    let (saturated, end) = overshoot(config);
    let mut strong = *config;
    strong.mixer.torque_limit *= c(50.0);
    let (linear, _) = overshoot(&strong);
    assert!(
        saturated <= linear * 1.05 + 1e-3,
        "overshoot {saturated} against {linear} unsaturated"
    );
    assert!(near(end, 0.02 + slack), "after the drag: {end:?}");

    // a reference that jumps far: bounded, and tracked
    let (mut ctl, mut r) = fresh();
    let jump = Velocities {
        linear: c::<T>(5.0),
        angular: c::<T>(-5.0),
    };
    for _ in 0..200 {
        let out = ctl.step(jump, r.measure());
        r.apply(&out, period, (-2.0, 0.3), 1.0);
    }
    run(&mut ctl, &mut r, 3000, |_, m| m);
    assert!(
        near(r.measure(), 0.02 + slack),
        "after the jump: {:?}",
        r.measure()
    );
}

#[test]
fn fault_scenarios_adrc_f64() {
    scenario(&paper_adrc::<f64>(), 0.0);
}

#[test]
fn fault_scenarios_adrc_f32() {
    scenario(&paper_adrc::<f32>(), 1e-3);
}

#[test]
fn fault_scenarios_pi_f64() {
    scenario(&paper_pi::<f64>(), 0.0);
}

#[test]
fn fault_scenarios_pi_f32() {
    scenario(&paper_pi::<f32>(), 1e-3);
}
