//! Driver feedback (`VelocityController::report_applied`): a motor driver
//! that delivers less than it is sent, and says so, on the 45 kg robot of
//! tests/conditioning.rs at 50 Hz. With the report the disturbance estimate
//! stays the real disturbance and a saturating step recovers without the
//! observer's wind-up; a report of what was sent is the controller without
//! feedback, bit for bit; a garbled report is refused and changes nothing.

mod common;

use adrc::{
    ConditioningConfig, ControllerOutput, PlantConfig, SaturatedScalarPlant, SaturationPolicy,
    Velocities, VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;

const PERIOD: f64 = 0.02;
const MOTOR_LIMIT: f64 = 20.0;

/// A 45 kg robot (J = 2.5 kg·m²), 15 cm sprockets 0.5 m apart, 20 N·m
/// motors (F_max 533 N), bandwidth-tuned.
fn config<T: RealField + Copy>(conditioning: ConditioningConfig<T>) -> VelocityConfig<T> {
    common::robot(conditioning, SaturationPolicy::YawPriority)
}

/// One logged sample.
struct Sample {
    v: f64,
    w: f64,
    /// the linear observer's disturbance estimate and the true one (N)
    estimate: f64,
    disturbance: f64,
}

/// Runs the robot for `steps` samples towards `reference(t)` against a
/// drag `drag(t)` (N); `driver` turns a sent track torque into the one
/// delivered; with `feedback` the delivered ones are reported after each
/// step.
fn run<T: RealField + Copy>(
    feedback: bool,
    driver: impl Fn(f64) -> f64,
    steps: usize,
    reference: impl Fn(f64) -> (f64, f64),
    drag: impl Fn(f64) -> f64,
) -> Vec<Sample> {
    let cfg = config::<T>(Default::default());
    let mut controller = VelocityController::new(&cfg).unwrap();
    let plant = |b: f64| {
        let cfg = PlantConfig {
            inertia: c(b),
            input_limit: None,
            panels: 1,
        };
        SaturatedScalarPlant::new(&cfg, T::zero()).unwrap()
    };
    let (mut linear, mut angular) = (plant(45.0), plant(2.5));
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = PERIOD * k as f64;
        let (v, w) = reference(t);
        let out = controller.step(
            Velocities {
                linear: c(v),
                angular: c(w),
            },
            Velocities {
                linear: linear.output(),
                angular: angular.output(),
            },
        );
        let (left, right) = (
            c::<T>(driver(f(out.tracks.left))),
            c::<T>(driver(f(out.tracks.right))),
        );
        let (force, torque) = controller.mixer().applied(left, right);
        let d = drag(t);
        linear.advance(force, T::zero(), c(PERIOD), |_| c(d));
        angular.advance(torque, T::zero(), c(PERIOD), |_| T::zero());
        if feedback {
            let report = controller.report_applied(left, right);
            assert!(!report.refused && report.linear && report.angular);
        }
        log.push(Sample {
            v: f(linear.output()),
            w: f(angular.output()),
            estimate: f(out.linear.disturbance),
            disturbance: d,
        });
    }
    log
}

/// A driver whose own current limit is 60 % of the configured motor limit.
fn clipping(tau: f64) -> f64 {
    tau.clamp(-0.6 * MOTOR_LIMIT, 0.6 * MOTOR_LIMIT)
}

/// A step to 3 m/s that asks for more than the clipping driver gives
/// (kP·e alone is 405 N against the 320 N it delivers), against a 50 N
/// drag.
fn step_to_3(t: f64) -> (f64, f64) {
    (if t < 0.2 { 0.0 } else { 3.0 }, 0.0)
}

/// Overshoot (m/s) of the step, and the time (s) from the step after
/// which the speed stays within 1 % of it.
fn overshoot_and_settling(log: &[Sample]) -> (f64, f64) {
    let peak = log.iter().fold(0.0_f64, |m, s| m.max(s.v));
    let last = log
        .iter()
        .rposition(|s| (s.v - 3.0).abs() > 0.03)
        .unwrap_or(0);
    (peak - 3.0, PERIOD * (last + 1) as f64 - 0.2)
}

fn a_clipping_driver_reported_keeps_the_estimate_and_recovers<T: RealField + Copy>() {
    let drag = |_| -50.0;
    let without = run::<T>(false, clipping, 500, step_to_3, drag);
    let with = run::<T>(true, clipping, 500, step_to_3, drag);
    // while the driver clips (0.4 s to 1 s), the estimate of the −50 N
    // drag: the model books the 213 N shortfall as drag, the report keeps
    // the estimate on it
    let worst = |log: &[Sample]| {
        log[20..50]
            .iter()
            .fold(0.0_f64, |m, s| m.max((s.estimate - s.disturbance).abs()))
    };
    let (bad, good) = (worst(&without), worst(&with));
    assert!(
        bad > 100.0,
        "without the report the estimate is off by {bad} N"
    );
    assert!(
        good < 5.0,
        "with the report the estimate is off by {good} N"
    );
    let (over_without, settle_without) = overshoot_and_settling(&without);
    let (over_with, settle_with) = overshoot_and_settling(&with);
    // measured (f64 and f32 alike): overshoot 0.255 m/s without the
    // report, 0.120 with it (0.227 with a driver that delivers everything:
    // the PI's zero); settling within 1 % takes 1.14 s without and 1.88 s
    // with it (1.94 s for the full driver): the wound-up observer's extra
    // push settles sooner, at the price of the overshoot
    assert!(
        over_with < 0.7 * over_without,
        "overshoot {over_with} with the report, {over_without} without"
    );
    assert!(settle_with < 2.0 && settle_without < 2.0);
    // both settle on the reference: the report only removes the wind-up
    for log in [&without, &with] {
        assert!((log[499].v - 3.0).abs() < 1e-3, "{}", log[499].v);
        assert!(log[499].w.abs() < 1e-9);
    }
}

/// A hill the clipping driver cannot climb (a 400 N drag for 2 s against
/// the 320 N it delivers, within the 533 N the mixer believes in): the
/// robot rolls back either way, and once over it overshoots half as much
/// with the report.
fn a_reported_clip_on_a_hill_overshoots_less<T: RealField + Copy>() {
    let hill = |t: f64| {
        if (1.0..3.0).contains(&t) {
            -400.0
        } else {
            -50.0
        }
    };
    let cruise = |_| (1.0, 0.0);
    let overshoot = |feedback| {
        let log = run::<T>(feedback, clipping, 400, cruise, hill);
        assert!((log[399].v - 1.0).abs() < 1e-3, "{}", log[399].v);
        // during the drag the wound-up estimate is 213 N off (the
        // shortfall), the reported one only in the observer's transient
        let est = log[100..150]
            .iter()
            .fold(0.0_f64, |m, s| m.max((s.estimate - s.disturbance).abs()));
        let peak = log[150..].iter().fold(0.0_f64, |m, s| m.max(s.v - 1.0));
        (est, peak)
    };
    let ((est_without, without), (est_with, with)) = (overshoot(false), overshoot(true));
    assert!(
        est_without > 200.0 && est_with < 5.0,
        "{est_without} {est_with}"
    );
    // measured: 0.381 m/s without, 0.170 with (f32 and f64)
    assert!(
        with < 0.6 * without,
        "overshoot {with} with, {without} without"
    );
}

#[test]
fn a_reported_clip_on_a_hill_overshoots_less_f64() {
    a_reported_clip_on_a_hill_overshoots_less::<f64>();
}

#[test]
fn a_reported_clip_on_a_hill_overshoots_less_f32() {
    a_reported_clip_on_a_hill_overshoots_less::<f32>();
}

#[test]
fn a_clipping_driver_reported_keeps_the_estimate_and_recovers_f64() {
    a_clipping_driver_reported_keeps_the_estimate_and_recovers::<f64>();
}

#[test]
fn a_clipping_driver_reported_keeps_the_estimate_and_recovers_f32() {
    a_clipping_driver_reported_keeps_the_estimate_and_recovers::<f32>();
}

/// Steps one controller with reports of exactly what it sent and one
/// without any, through saturation (both tracks and yaw priority) and a
/// slew limit: the outputs agree bit for bit.
fn a_report_of_what_was_sent_changes_nothing<T: RealField + Copy>() {
    for conditioning in [
        ConditioningConfig::default(),
        ConditioningConfig {
            track_slew_rate: Some(c(200.0)),
            ..Default::default()
        },
    ] {
        let cfg = config::<T>(conditioning);
        let mut plain = VelocityController::new(&cfg).unwrap();
        let mut reported = VelocityController::new(&cfg).unwrap();
        let mut y = (0.0, 0.0);
        let mut saturated = 0;
        for k in 0..600 {
            let t = PERIOD * k as f64;
            // square waves that ask for more than the motors give
            let square = |period: f64, size: f64| {
                if (t / period).fract() < 0.5 {
                    size
                } else {
                    -size
                }
            };
            let reference = Velocities {
                linear: c(square(2.0, 4.0)),
                angular: c(square(1.4, 3.0)),
            };
            let measurement = Velocities {
                linear: c(y.0),
                angular: c(y.1),
            };
            let a: ControllerOutput<T> = plain.step(reference, measurement);
            let b = reported.step(reference, measurement);
            assert_eq!(a, b, "sample {k}");
            let report = reported.report_applied(b.tracks.left, b.tracks.right);
            assert!(report.linear && report.angular && !report.refused);
            saturated += usize::from(a.tracks.left_saturated || a.tracks.right_saturated);
            // a crude plant: the loops see their applied inputs
            y.0 += f(a.linear.applied) / 45.0 * PERIOD;
            y.1 += f(a.angular.applied) / 2.5 * PERIOD;
        }
        assert!(saturated > 50, "the run saturated {saturated} times");
    }
}

#[test]
fn a_report_of_what_was_sent_changes_nothing_f64() {
    a_report_of_what_was_sent_changes_nothing::<f64>();
}

#[test]
fn a_report_of_what_was_sent_changes_nothing_f32() {
    a_report_of_what_was_sent_changes_nothing::<f32>();
}

/// Non-finite and absurd reports are refused and leave the controller as
/// without them; a report after a faulted sample corrects nothing; a
/// repeated report corrects once.
#[test]
fn garbled_reports_are_refused_and_repeats_count_once() {
    let cfg = config::<f64>(Default::default());
    let mut plain = VelocityController::new(&cfg).unwrap();
    let mut garbled = VelocityController::new(&cfg).unwrap();
    let reference = Velocities {
        linear: 1.0,
        angular: 0.5,
    };
    let rest = Velocities::default();
    let bad = [f64::NAN, f64::INFINITY, -f64::INFINITY, 40.0001, -1e9];
    for (k, &x) in bad.iter().enumerate() {
        let a = plain.step(reference, rest);
        let b = garbled.step(reference, rest);
        assert_eq!(a, b, "sample {k}");
        for (l, r) in [(x, 1.0), (1.0, x), (x, x)] {
            let report = garbled.report_applied(l, r);
            assert!(report.refused && !report.linear && !report.angular, "{x}");
            assert!(report.force.is_finite() && report.torque.is_finite());
        }
    }
    assert_eq!(plain.step(reference, rest), garbled.step(reference, rest));

    // a second report in one period is refused as nothing to correct
    let mut once = garbled;
    let out = garbled.step(reference, rest);
    once.step(reference, rest);
    let (l, r) = (0.5 * out.tracks.left, 0.5 * out.tracks.right);
    once.report_applied(l, r);
    garbled.report_applied(l, r);
    let again = garbled.report_applied(0.3 * l, r);
    assert!(!again.linear && !again.angular && !again.refused);
    assert_eq!(once, garbled);
    assert_eq!(once.step(reference, rest), garbled.step(reference, rest));

    // a faulted sample did not update the observers: nothing to correct
    let nan = Velocities {
        linear: f64::NAN,
        angular: 0.0,
    };
    let before = garbled;
    let out = garbled.step(reference, nan);
    assert!(out.linear.faults.measurement);
    let report = garbled.report_applied(0.0, 0.0);
    assert!(!report.linear && report.angular && !report.refused);
    assert_eq!(before.linear().eso(), garbled.linear().eso());
}
