//! Command conditioning in closed loop: reference limits, the command
//! timeout and the track slew limit hold, and the observers do not wind up
//! under them; and what a jittering or stalling loop does to the tracking
//! error. f32 and f64.

mod common;

use adrc::{
    Channel, ConditioningConfig, PlantConfig, ReferenceLimits, SaturatedScalarPlant, Velocities,
    VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;

/// 50 Hz.
const PERIOD: f64 = 0.02;

/// A 45 kg robot (J = 2.5 kg·m²), 15 cm sprockets 0.5 m apart, 20 N·m
/// motors (F_max 533 N, τ̄max 133 N·m), bandwidth-tuned.
fn config<T: RealField + Copy>(conditioning: ConditioningConfig<T>) -> VelocityConfig<T> {
    common::robot(conditioning, Default::default())
}

/// The two channels of eqs. 15-16, unsaturated: the mixer does the
/// saturating.
struct Robot<T> {
    linear: SaturatedScalarPlant<T>,
    angular: SaturatedScalarPlant<T>,
}

impl<T: RealField + Copy> Robot<T> {
    fn new() -> Self {
        let plant = |b: f64| {
            let cfg = PlantConfig {
                inertia: c(b),
                input_limit: None,
                panels: 1,
            };
            SaturatedScalarPlant::new(&cfg, T::zero()).unwrap()
        };
        Self {
            linear: plant(45.0),
            angular: plant(2.5),
        }
    }

    fn measure(&self) -> Velocities<T> {
        Velocities {
            linear: self.linear.output(),
            angular: self.angular.output(),
        }
    }

    fn apply(&mut self, force: T, torque: T, dt: f64, d_force: f64, d_torque: f64) {
        self.linear.advance(force, T::zero(), c(dt), |_| c(d_force));
        self.angular
            .advance(torque, T::zero(), c(dt), |_| c(d_torque));
    }
}

fn limits<T: RealField + Copy>(velocity: f64, acceleration: f64, jerk: f64) -> ReferenceLimits<T> {
    ReferenceLimits {
        velocity: Some(c(velocity)),
        acceleration: Some(c(acceleration)),
        deceleration: None,
        jerk: Some(c(jerk)),
    }
}

fn reference_limits_hold<T: RealField + Copy>(slack: f64) {
    let (vmax, amax, jmax) = (1.0, 0.5, 2.0);
    let (wmax, alpha, wjerk) = (0.8, 1.0, 5.0);
    let conditioning = ConditioningConfig {
        linear: limits(vmax, amax, jmax),
        angular: limits(wmax, alpha, wjerk),
        ..Default::default()
    };
    let mut controller = VelocityController::new(&config::<T>(conditioning)).unwrap();
    let mut robot = Robot::<T>::new();
    let (d_force, d_torque) = (-60.0, 8.0);
    let mut history: Vec<(f64, f64)> = vec![(0.0, 0.0), (0.0, 0.0)];
    let (mut limited_v, mut limited_w) = (0, 0);
    for k in 0..1500 {
        // beyond both velocity limits, then back inside them
        let (v, w) = if k < 750 { (2.0, -1.5) } else { (0.2, 0.3) };
        let target = (f64::min(v, vmax), w.clamp(-wmax, wmax));
        let out = controller.step(
            Velocities {
                linear: c(v),
                angular: c(w),
            },
            robot.measure(),
        );
        assert!(!out.faulted());
        let r = (f(out.linear.reference), f(out.angular.reference));
        limited_v += usize::from(out.conditioning.linear_limited);
        limited_w += usize::from(out.conditioning.angular_limited);
        assert_eq!(
            out.conditioning.linear_limited,
            r.0 != f(c::<T>(v)),
            "k = {k}"
        );
        let [prev2, prev] = [history[history.len() - 2], history[history.len() - 1]];
        for (i, (x, x1, x2, max, a, j)) in [
            (r.0, prev.0, prev2.0, vmax, amax, jmax),
            (r.1, prev.1, prev2.1, wmax, alpha, wjerk),
        ]
        .into_iter()
        .enumerate()
        {
            let tol = slack * (1.0 + x.abs());
            assert!(x.abs() <= max + tol, "k={k} channel {i}: |r| = {x}");
            let rate = (x - x1) / PERIOD;
            assert!(
                rate.abs() <= a + tol / PERIOD,
                "k={k} channel {i}: ṙ = {rate}"
            );
            let jerk = (x - 2.0 * x1 + x2) / (PERIOD * PERIOD);
            assert!(
                jerk.abs() <= j * (1.0 + 1e-6) + 2.0 * tol / (PERIOD * PERIOD),
                "k={k} channel {i}: r̈ = {jerk}"
            );
        }
        // jerk-limited braking never carries the reference past its target
        if k < 750 {
            assert!(
                r.0 <= target.0 + slack && r.1 >= target.1 - slack,
                "k={k}: {r:?}"
            );
        }
        history.push(r);
        robot.apply(
            out.tracks.force,
            out.tracks.torque,
            PERIOD,
            d_force,
            d_torque,
        );
    }
    assert!(limited_v > 100 && limited_w > 100);
    // settled on the last targets, and the observers hold the true
    // disturbances: nothing wound up while the references were shaped
    let m = robot.measure();
    assert!((f(m.linear) - 0.2).abs() < 1e-3, "{}", f(m.linear));
    assert!((f(m.angular) - 0.3).abs() < 1e-3, "{}", f(m.angular));
    let d_hat = (
        f(controller.linear().eso().disturbance()),
        f(controller.angular().eso().disturbance()),
    );
    assert!(
        (d_hat.0 - d_force).abs() < 0.01 * d_force.abs(),
        "{d_hat:?}"
    );
    assert!(
        (d_hat.1 - d_torque).abs() < 0.01 * d_torque.abs(),
        "{d_hat:?}"
    );
}

#[test]
fn reference_limits_hold_f64() {
    reference_limits_hold::<f64>(1e-12);
}

#[test]
fn reference_limits_hold_f32() {
    reference_limits_hold::<f32>(2e-6);
}

fn timeout_brakes_to_standstill<T: RealField + Copy>(slack: f64) {
    let (amax, alpha) = (0.5, 1.0);
    let conditioning = ConditioningConfig {
        linear: ReferenceLimits {
            acceleration: Some(c(amax)),
            ..Default::default()
        },
        angular: ReferenceLimits {
            acceleration: Some(c(alpha)),
            ..Default::default()
        },
        command_timeout: Some(c(1.0)),
        ..Default::default()
    };
    let mut controller = VelocityController::new(&config::<T>(conditioning)).unwrap();
    let mut robot = Robot::<T>::new();
    controller.command(Velocities {
        linear: c(0.8),
        angular: c(0.5),
    });
    let mut prev = (0.0, 0.0);
    let mut first_timeout = None;
    for k in 0..400 {
        let out = controller.update(robot.measure());
        let r = (f(out.linear.reference), f(out.angular.reference));
        if out.conditioning.timed_out {
            first_timeout.get_or_insert(k);
        } else {
            assert!(
                first_timeout.is_none(),
                "the timeout latches until a command"
            );
        }
        assert!(((r.0 - prev.0) / PERIOD).abs() <= amax + slack / PERIOD);
        assert!(((r.1 - prev.1) / PERIOD).abs() <= alpha + slack / PERIOD);
        prev = r;
        robot.apply(out.tracks.force, out.tracks.torque, PERIOD, -30.0, 0.0);
    }
    // 1 s at 50 Hz: the 51st update is the first without a fresh command
    assert_eq!(first_timeout, Some(50));
    let m = robot.measure();
    assert!(
        f(m.linear).abs() < 1e-3 && f(m.angular).abs() < 1e-3,
        "{m:?}"
    );
    // a new command clears it
    controller.command(Velocities {
        linear: c(0.1),
        angular: c(0.0),
    });
    assert!(!controller.update(robot.measure()).conditioning.timed_out);
}

#[test]
fn timeout_brakes_to_standstill_f64() {
    timeout_brakes_to_standstill::<f64>(1e-12);
}

#[test]
fn timeout_brakes_to_standstill_f32() {
    timeout_brakes_to_standstill::<f32>(1e-6);
}

fn slew_limit_holds<T: RealField + Copy>(slack: f64) {
    let rate = 20.0; // N·m/s: 0.4 N·m per sample, a full motor in 1 s
    let conditioning = ConditioningConfig {
        track_slew_rate: Some(c(rate)),
        ..Default::default()
    };
    let mut controller = VelocityController::new(&config::<T>(conditioning)).unwrap();
    let mut robot = Robot::<T>::new();
    let d_force = -100.0;
    let mut prev = (0.0, 0.0);
    let (mut slewed, mut peak) = (0, 0.0_f64);
    for _ in 0..500 {
        let out = controller.step(
            Velocities {
                linear: c(1.0),
                angular: c(0.0),
            },
            robot.measure(),
        );
        let (l, r) = (f(out.tracks.left), f(out.tracks.right));
        assert!((l - prev.0).abs() <= rate * PERIOD + slack);
        assert!((r - prev.1).abs() <= rate * PERIOD + slack);
        assert!(l.abs() <= 20.0 && r.abs() <= 20.0);
        // the channels are committed what the slewed tracks really apply
        if out.conditioning.slew_limited {
            assert_eq!(out.linear.applied, out.tracks.force);
        }
        slewed += usize::from(out.conditioning.slew_limited);
        prev = (l, r);
        robot.apply(out.tracks.force, out.tracks.torque, PERIOD, d_force, 0.0);
        peak = peak.max(f(robot.measure().linear));
    }
    assert!(slewed > 5, "the slew limit must act in this scenario");
    // an observer booking the held-back torque as disturbance would wind up
    // and overshoot; fed the applied torque it settles cleanly
    assert!(peak < 1.1, "overshoot: peak {peak}");
    let m = robot.measure();
    assert!((f(m.linear) - 1.0).abs() < 1e-3, "{m:?}");
    let d_hat = f(controller.linear().eso().disturbance());
    assert!((d_hat - d_force).abs() < 0.01 * d_force.abs(), "{d_hat}");
}

#[test]
fn slew_limit_holds_f64() {
    slew_limit_holds::<f64>(1e-12);
}

#[test]
fn slew_limit_holds_f32() {
    slew_limit_holds::<f32>(1e-5);
}

/// Conditioning that is configured but never binds changes nothing.
#[test]
fn conditioning_that_does_not_bind_is_transparent() {
    let loose = ConditioningConfig {
        linear: limits(100.0, 1e4, 1e7),
        angular: limits(100.0, 1e4, 1e7),
        command_timeout: Some(60.0),
        track_slew_rate: Some(1e6),
        ..Default::default()
    };
    let mut plain = VelocityController::new(&config::<f64>(Default::default())).unwrap();
    let mut shaped = VelocityController::new(&config::<f64>(loose)).unwrap();
    let mut robot = Robot::<f64>::new();
    for k in 0..200 {
        let r = Velocities {
            linear: 0.5 * f64::from(k / 50),
            angular: 0.1,
        };
        let (a, b) = (
            plain.step(r, robot.measure()),
            shaped.step(r, robot.measure()),
        );
        assert_eq!(b.conditioning, Default::default(), "k = {k}");
        assert_eq!(a.tracks, b.tracks, "k = {k}");
        robot.apply(a.tracks.force, a.tracks.torque, PERIOD, -20.0, 1.0);
    }
}

/// Bad conditioning limits are refused with the field and channel named.
#[test]
fn bad_limits_are_refused() {
    let bad = ConditioningConfig {
        angular: ReferenceLimits {
            jerk: Some(-1.0),
            ..Default::default()
        },
        ..Default::default()
    };
    let err = VelocityController::new(&config::<f64>(bad)).unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("angular"), "jerk"));
    let bad = ConditioningConfig {
        command_timeout: Some(f64::NAN),
        ..ConditioningConfig::default()
    };
    let err = VelocityController::new(&config::<f64>(bad)).unwrap_err();
    assert_eq!(err.parameter, "command_timeout");
}

/// A small deterministic generator for jittered call times.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * core::f64::consts::PI * v).cos()
    }
}

/// Largest `|e|` of both channels over `[from, to)` s of a run whose calls
/// come `dt(k)` apart, tracking slowly varying references with a step of
/// the ground's drag at 3 s.
fn tracking_error<T: RealField + Copy>(
    mut dt: impl FnMut(usize) -> f64,
    window: (f64, f64),
) -> f64 {
    let mut controller = VelocityController::new(&config::<T>(Default::default())).unwrap();
    let mut robot = Robot::<T>::new();
    let (mut t, mut worst) = (0.0, 0.0_f64);
    for k in 0.. {
        if t >= window.1 {
            break;
        }
        let reference = Velocities {
            linear: c(0.5 + 0.2 * f64::sin(0.5 * t)),
            angular: c(0.3 * f64::sin(t)),
        };
        let out = controller.step(reference, robot.measure());
        if t >= window.0 {
            worst = worst
                .max(f(out.linear.error).abs())
                .max(f(out.angular.error).abs());
        }
        let h = dt(k);
        let d_force = if t < 3.0 { -40.0 } else { -90.0 };
        robot.apply(out.tracks.force, out.tracks.torque, h, d_force, 5.0);
        t += h;
    }
    worst
}

/// The controller assumes its period; what a jittering or stalling loop
/// costs, measured (the figures are in the docs of `VelocityController`).
fn jitter_and_stall<T: RealField + Copy>() {
    let run = |sigma: f64, stall: bool, window| {
        let mut rng = Lcg(7);
        tracking_error::<T>(
            |k| {
                if stall && k == 152 {
                    0.1 // just after the drag step
                } else {
                    (PERIOD + sigma * rng.normal()).clamp(0.002, 0.05)
                }
            },
            window,
        )
    };
    let (step, steady) = ((3.0, 6.0), (6.0, 12.0));
    let nominal = (run(0.0, false, step), run(0.0, false, steady));
    let jittered = (run(0.005, false, step), run(0.005, false, steady));
    let stalled = (run(0.0, true, step), run(0.0, true, steady));
    eprintln!(
        "max |e| after a 50 N drag step: nominal {:.4}, jittered (σ = 5 ms) {:.4}; \
         steady: nominal {:.2e}, jittered {:.2e}; with a 100 ms stall 40 ms after the \
         step {:.4}, steady {:.2e}",
        nominal.0, jittered.0, nominal.1, jittered.1, stalled.0, stalled.1
    );
    // jitter acts like an extra disturbance of the order of the plant's
    // motion in one period: it adds a few per cent to the tracking error
    assert!(jittered.0 < 1.1 * nominal.0, "{jittered:?} vs {nominal:?}");
    assert!(jittered.1 < 1.1 * nominal.1, "{jittered:?} vs {nominal:?}");
    // a stall is one long sample under the held input: it adds to the
    // transient it falls into, and is gone once the transient is
    assert!(stalled.0 < 2.0 * nominal.0, "{stalled:?}");
    assert!(stalled.1 < 1.1 * nominal.1, "{stalled:?} vs {nominal:?}");
}
#[test]
fn jitter_and_stall_f64() {
    jitter_and_stall::<f64>();
}

#[test]
fn jitter_and_stall_f32() {
    jitter_and_stall::<f32>();
}

/// A load taken on while running: the controller is told the new mass and
/// inertia mid-transient; the torques do not jump (against the same sample
/// without the update), and the loop settles on the heavier robot.
fn mass_update_is_bumpless<T: RealField + Copy>(tolerance: f64) {
    let mut controller = VelocityController::new(&config::<T>(Default::default())).unwrap();
    let mut robot = Robot::<T>::new();
    let reference = Velocities {
        linear: c(0.8),
        angular: c(0.4),
    };
    for _ in 0..40 {
        // mid-transient: errors and integrals far from zero
        let out = controller.step(reference, robot.measure());
        robot.apply(out.tracks.force, out.tracks.torque, PERIOD, -60.0, 4.0);
    }
    let mut unchanged = controller;
    controller
        .set_inertia(Some(c(67.5)), Some(c(3.75)))
        .unwrap();
    assert_eq!(f(controller.linear().inertia()), 67.5);
    let (a, b) = (
        controller.step(reference, robot.measure()),
        unchanged.step(reference, robot.measure()),
    );
    let limit = f(controller.mixer().motor_limit());
    for (x, y) in [
        (a.tracks.left, b.tracks.left),
        (a.tracks.right, b.tracks.right),
    ] {
        assert!(
            (f(x) - f(y)).abs() <= 0.02 * limit,
            "jump {} vs {}",
            f(x),
            f(y)
        );
    }
    // the robot really is heavier now
    let mut heavy = Robot::<T> {
        linear: SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: c(67.5),
                input_limit: None,
                panels: 1,
            },
            robot.linear.output(),
        )
        .unwrap(),
        angular: SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: c(3.75),
                input_limit: None,
                panels: 1,
            },
            robot.angular.output(),
        )
        .unwrap(),
    };
    for _ in 0..500 {
        let out = controller.step(reference, heavy.measure());
        heavy.apply(out.tracks.force, out.tracks.torque, PERIOD, -60.0, 4.0);
    }
    let m = heavy.measure();
    assert!((f(m.linear) - 0.8).abs() < tolerance && (f(m.angular) - 0.4).abs() < tolerance);
    // refused updates name the channel and change nothing
    let before = controller;
    let err = controller
        .set_inertia(Some(c(45.0)), Some(c(-1.0)))
        .unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("angular"), "inertia"));
    assert_eq!(controller, before);
}

#[test]
fn mass_update_is_bumpless_f64() {
    mass_update_is_bumpless::<f64>(1e-3);
}

#[test]
fn mass_update_is_bumpless_f32() {
    mass_update_is_bumpless::<f32>(1e-3);
}

/// Explicit gains do not follow the inertia: a lighter robot can make them
/// too fast for the period, which the update refuses.
#[test]
fn a_mass_update_that_destabilizes_is_refused() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.period = 0.01;
    let mut controller = VelocityController::new(&config).unwrap();
    // kP = 30.09 at T = 0.01 needs m > T·kP/2 ≈ 0.15 kg
    let err = controller.set_inertia(Some(0.1), None).unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("linear"), "kp"));
    controller.set_inertia(Some(0.2), None).unwrap();
}
