//! The composed two-channel controller.

mod common;

use adrc::{
    ErrorKind, PiConfig, PlantConfig, SaturatedScalarPlant, SaturationPolicy, Velocities,
    VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;

/// The two decoupled channels of eqs. 15-16 for the paper's robot.
struct Robot<T> {
    angular: SaturatedScalarPlant<T>,
    linear: SaturatedScalarPlant<T>,
}

impl<T: RealField + Copy> Robot<T> {
    fn new() -> Self {
        let plant = |b: f64, limit: f64| {
            SaturatedScalarPlant::new(
                &PlantConfig {
                    inertia: c(b),
                    input_limit: Some(c(limit)),
                    panels: 2,
                },
                T::zero(),
            )
            .unwrap()
        };
        Self {
            angular: plant(0.2, 24.17),
            linear: plant(7.7, 83.33),
        }
    }

    fn measure(&self) -> Velocities<T> {
        Velocities {
            linear: self.linear.output(),
            angular: self.angular.output(),
        }
    }

    /// Applies what the tracks deliver for `period`, against disturbances.
    fn apply(&mut self, force: T, torque: T, t: f64, period: f64, d_force: f64, d_torque: f64) {
        self.linear.advance(force, c(t), c(period), |_| c(d_force));
        self.angular
            .advance(torque, c(t), c(period), |_| c(d_torque));
    }
}

fn drive<T: RealField + Copy>(tolerance: f64) {
    let mut controller = VelocityController::new(&VelocityConfig::<T>::paper_experiment()).unwrap();
    let mut robot = Robot::<T>::new();
    let limit = f(controller.mixer().motor_limit());
    let reference = Velocities {
        linear: c(0.3),
        angular: c(0.628),
    };
    let mut out = None;
    for k in 0..60_000 {
        let t = 0.01 * f64::from(k);
        // friction jump in both channels at 20 s
        let (d_force, d_torque) = if t >= 20.0 { (-8.0, 1.5) } else { (0.0, 0.0) };
        let o = controller.step(reference, robot.measure());
        assert!(f(o.tracks.left).abs() <= limit && f(o.tracks.right).abs() <= limit);
        assert!(!o.faulted());
        robot.apply(o.tracks.force, o.tracks.torque, t, 0.01, d_force, d_torque);
        out = Some(o);
    }
    let o = out.unwrap();
    assert!(
        f(o.linear.error).abs() < tolerance,
        "v error {}",
        f(o.linear.error)
    );
    assert!(
        f(o.angular.error).abs() < tolerance,
        "ω error {}",
        f(o.angular.error)
    );
    assert!((f(o.linear.disturbance) + 8.0).abs() < 10.0 * tolerance);
    assert!((f(o.angular.disturbance) - 1.5).abs() < 10.0 * tolerance);
}

#[test]
fn drives_both_channels_to_their_references() {
    // the paper's linear tuning has a closed-loop pole near −0.008 rad/s
    // (s² + (kP/m) s + kI/m with kP = 30.09, kI = 0.24, m = 7.7), so after
    // 600 s the last of the transient is still about 1e-4 m/s
    drive::<f64>(2e-4);
    drive::<f32>(1e-3);
}

#[test]
fn a_saturated_track_reports_what_really_acts() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.mixer.policy = SaturationPolicy::PerTrack;
    let mut controller = VelocityController::new(&config).unwrap();
    // a hard turn from rest at full speed: both channels ask for a lot
    let out = controller.step(
        Velocities {
            linear: 2.7,
            angular: 3.0,
        },
        Velocities {
            linear: 0.0,
            angular: 0.0,
        },
    );
    assert!(out.tracks.right_saturated);
    assert!(out.linear.saturated || out.angular.saturated);
    assert_eq!(out.linear.applied, out.tracks.force);
    assert_eq!(out.angular.applied, out.tracks.torque);
    assert!(out.linear.applied < out.linear.output);
}

#[test]
fn a_bad_sensor_value_is_held_flagged_and_recovered_from() {
    let mut controller =
        VelocityController::new(&VelocityConfig::<f64>::paper_experiment()).unwrap();
    let mut robot = Robot::<f64>::new();
    let reference = Velocities {
        linear: 0.3,
        angular: 0.2,
    };
    let mut last = None;
    for k in 0..300 {
        let o = controller.step(reference, robot.measure());
        robot.apply(
            o.tracks.force,
            o.tracks.torque,
            0.01 * f64::from(k),
            0.01,
            -2.0,
            0.3,
        );
        last = Some(o);
    }
    let last = last.unwrap();
    let before = controller;
    let limit = controller.mixer().motor_limit();
    // gyro returns NaN: the angular channel holds, the linear one goes on
    let mut bad = robot.measure();
    bad.angular = f64::NAN;
    let o = controller.step(reference, bad);
    assert!(o.faulted() && o.angular.faults.measurement && !o.linear.faults.any());
    assert_eq!(o.angular.output, last.angular.applied);
    assert!(o.tracks.left.is_finite() && o.tracks.left.abs() <= limit);
    assert!(o.tracks.right.is_finite() && o.tracks.right.abs() <= limit);
    assert_eq!(
        controller.angular().eso(),
        before.angular().eso(),
        "angular observer untouched"
    );
    assert_eq!(
        controller.angular().pi().integral(),
        before.angular().pi().integral()
    );
    assert_ne!(
        controller.linear(),
        before.linear(),
        "linear state advanced"
    );
    // everything non-finite at once
    let o = controller.step(
        Velocities {
            linear: f64::INFINITY,
            angular: f64::NAN,
        },
        Velocities {
            linear: f64::NAN,
            angular: f64::NEG_INFINITY,
        },
    );
    assert!(o.angular.faults.reference && o.angular.faults.measurement);
    assert!(o.linear.faults.reference && o.linear.faults.measurement);
    assert!(o.tracks.left.is_finite() && o.tracks.right.is_finite());
    // good data again: both channels run and keep tracking
    for k in 0..500 {
        let o = controller.step(reference, robot.measure());
        assert!(!o.faulted());
        robot.apply(
            o.tracks.force,
            o.tracks.torque,
            3.0 + 0.01 * f64::from(k),
            0.01,
            -2.0,
            0.3,
        );
    }
    let m = robot.measure();
    assert!(
        (m.linear - 0.3).abs() < 0.01 && (m.angular - 0.2).abs() < 0.01,
        "{m:?}"
    );
}

#[test]
fn configuration_errors_name_the_channel() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.linear.inertia = -7.7;
    let err = VelocityController::new(&config).unwrap_err();
    assert_eq!(
        (err.channel, err.parameter, err.kind),
        (Some("linear"), "inertia", ErrorKind::NonPositive)
    );
    assert_eq!(
        err.to_string(),
        "linear channel: `inertia` must be strictly positive"
    );

    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.mixer.torque_limit = f64::NAN;
    let err = VelocityController::new(&config).unwrap_err();
    assert_eq!((err.channel, err.parameter), (None, "torque_limit"));
}

#[test]
fn reset_is_bumpless_for_the_tracks() {
    let mut controller =
        VelocityController::new(&VelocityConfig::<f64>::paper_experiment()).unwrap();
    let measured = Velocities {
        linear: 0.21,
        angular: -0.1,
    };
    let (left, right) = (0.4, 0.9);
    controller.reset(measured, left, right).unwrap();
    let o = controller.step(measured, measured);
    assert!((o.tracks.left - left).abs() < 1e-12 && (o.tracks.right - right).abs() < 1e-12);
    assert!(controller.reset(measured, f64::NAN, 0.0).is_err());
}

#[test]
fn pi_baseline_drives_the_same_mixer() {
    let mut controller: VelocityController<f64, adrc::Pi<f64>> =
        VelocityController::new(&VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline())
            .unwrap();
    let mut robot = Robot::<f64>::new();
    let reference = Velocities {
        linear: 0.3,
        angular: 0.5,
    };
    for k in 0..3000 {
        let o = controller.step(reference, robot.measure());
        assert_eq!(o.linear.disturbance, 0.0);
        robot.apply(
            o.tracks.force,
            o.tracks.torque,
            0.01 * f64::from(k),
            0.01,
            -5.0,
            0.5,
        );
    }
    let m = robot.measure();
    assert!(
        (m.linear - 0.3).abs() < 1e-3 && (m.angular - 0.5).abs() < 1e-3,
        "{m:?}"
    );
}

#[cfg(feature = "serde")]
#[test]
fn configurations_round_trip_through_json() {
    let config = VelocityConfig::<f64>::paper_experiment();
    let text = serde_json::to_string_pretty(&config).unwrap();
    let back: VelocityConfig<f64, adrc::AdrcConfig<f64>> = serde_json::from_str(&text).unwrap();
    assert_eq!(back, config);
    let pi = VelocityConfig::<f32, PiConfig<f32>>::paper_pi_baseline();
    let back: VelocityConfig<f32, PiConfig<f32>> =
        serde_json::from_str(&serde_json::to_string(&pi).unwrap()).unwrap();
    assert_eq!(back, pi);
}

#[cfg(feature = "serde")]
#[test]
fn the_example_tuning_file_loads() {
    // the file the load_tuning example reads must stay valid
    let text = include_str!("../examples/robot_tuning.json");
    let config: VelocityConfig<f64, adrc::AdrcConfig<f64>> = serde_json::from_str(text).unwrap();
    VelocityController::new(&config).unwrap();
}
