//! The controller-level certificate: both channels through the same two
//! motors.

#[cfg(feature = "proptest")]
use adrc::strategies::{check_controller, disturbances};
use adrc::{
    DisturbanceClass, Load, PlantConfig, SaturatedScalarPlant, Velocities, VelocityConfig,
    VelocityController,
};
#[cfg(feature = "proptest")]
use proptest::prelude::*;

fn load(class: DisturbanceClass<f64>, bound: f64, initial_error: f64) -> Load<f64> {
    Load {
        class,
        disturbance_bound: Some(bound),
        initial_error,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: 0.0,
        inertia: None,
    }
}

/// One unsaturated channel of the robot, at rest (the mixer saturates).
fn plant(inertia: f64) -> SaturatedScalarPlant<f64> {
    let cfg = PlantConfig {
        inertia,
        input_limit: None,
        panels: 1,
    };
    SaturatedScalarPlant::new(&cfg, 0.0).unwrap()
}

const NONE: DisturbanceClass<f64> = DisturbanceClass::BoundedVariation { variation: 0.0 };

/// Each channel passes its own test, the controller-level test refuses,
/// and the robot does saturate: a turn started while accelerating, each
/// channel asking for 70 % of its own limit at once, asks 140 % of one
/// track.
#[test]
fn channels_pass_alone_and_the_tracks_saturate() {
    let config = VelocityConfig::<f64>::paper_experiment();
    // the certified input per unit initial error, then the initial errors
    // that take each channel to 70 % of its limit
    let unit = config
        .track_compatibility(&load(NONE, 0.0, 1.0), &load(NONE, 0.0, 1.0))
        .unwrap();
    let controller = VelocityController::new(&config).unwrap();
    let (f_max, t_max) = (
        controller.mixer().force_limit(),
        controller.mixer().torque_limit(),
    );
    let dv = 0.7 * f_max / unit.linear.worst_input.unwrap();
    let dw = 0.7 * t_max / unit.angular.worst_input.unwrap();
    let verdict = config
        .track_compatibility(&load(NONE, 0.0, dw), &load(NONE, 0.0, dv))
        .unwrap();
    assert!(verdict.angular.compatible && verdict.linear.compatible);
    assert!(!verdict.compatible);
    let tau = controller.mixer().motor_limit();
    let worst = verdict.worst_track_torque.unwrap();
    assert!((worst - 1.4 * tau).abs() < 1e-9 * tau, "{worst}");
    // the same check done by hand: |F|/F_max + |τ|/τ̄max
    let by_hand = tau
        * (verdict.linear.worst_input.unwrap() / f_max
            + verdict.angular.worst_input.unwrap() / t_max);
    assert!((worst - by_hand).abs() <= 1e-12 * tau);

    // the robot: from rest towards (dv, dw)
    let (mut surge, mut yaw) = (plant(7.7), plant(0.2));
    let mut controller = controller;
    let mut saturated = 0;
    for _ in 0..100 {
        let out = controller.step(
            Velocities {
                linear: dv,
                angular: dw,
            },
            Velocities {
                linear: surge.output(),
                angular: yaw.output(),
            },
        );
        saturated += usize::from(out.tracks.left_saturated || out.tracks.right_saturated);
        surge.advance(out.tracks.force, 0.0, 0.01, |_| 0.0);
        yaw.advance(out.tracks.torque, 0.0, 0.01, |_| 0.0);
    }
    assert!(saturated > 0, "the tracks must saturate");

    // half of those initial errors: certified, and the scale says how far
    let half = config
        .track_compatibility(&load(NONE, 0.0, dw / 2.0), &load(NONE, 0.0, dv / 2.0))
        .unwrap();
    assert!(half.compatible);
    let scale = half.max_initial_error_scale.unwrap();
    assert!((scale - 2.0 / 1.4).abs() < 1e-6, "{scale}");
}

#[test]
fn bad_loads_are_refused_with_the_channel() {
    let config = VelocityConfig::<f64>::paper_experiment();
    let good = load(NONE, 0.0, 0.1);
    let bad = Load {
        initial_error: -1.0,
        ..good
    };
    let err = config.track_compatibility(&good, &bad).unwrap_err();
    assert_eq!(
        (err.channel, err.parameter),
        (Some("linear"), "initial_error")
    );
    // an unbounded disturbance cannot be certified
    let ramp = Load {
        class: DisturbanceClass::BoundedRate { rate: 1.0 },
        disturbance_bound: None,
        ..good
    };
    let verdict = config.track_compatibility(&ramp, &good).unwrap();
    assert!(!verdict.compatible && verdict.worst_track_torque.is_none());
}

#[cfg(feature = "proptest")]
proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The real controller on the crate's plant, disturbances of the class:
    /// no track torque above the certified bound, and no saturation when
    /// the controller-level verdict says so (`check_controller` asserts
    /// both on every sample).
    #[test]
    fn the_track_bound_holds_on_the_robot(
        d_tau in disturbances(DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 0.5 }, 3.0).unwrap(),
        d_force in disturbances(DisturbanceClass::RateAndJumps { rate: 2.0, jump: 5.0, dwell: 0.5 }, 12.0).unwrap(),
        v in -0.5..0.5_f64,
        w in -0.8..0.8_f64,
    ) {
        let config = VelocityConfig::<f64>::paper_experiment();
        let report = check_controller(&config, Velocities { linear: v, angular: w }, &d_tau, &d_force, 10.0)?;
        prop_assert!(report.compatible, "{report:?}");
        prop_assert!(report.worst_track <= report.track_bound.unwrap());
    }
}

/// Measurement noise in the controller-level test: it adds exactly its
/// gains' share to the track bound, and the robot with bounded noise on
/// both sensors (and the loads' disturbances) never asks a track for more.
#[test]
fn noise_enters_the_track_bound_and_it_holds() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    for ch in [&mut config.angular, &mut config.linear] {
        // the noise below is bounded but not smooth: no plausibility check
        ch.plausibility = adrc::Plausibility {
            max_step: Some(f64::MAX),
            max_abs: None,
        };
    }
    // the disturbances below: 0 → −1 → +1 N·m and 0 → 4 → −4 N
    let yaw_class = DisturbanceClass::BoundedVariation { variation: 3.0 };
    let surge_class = DisturbanceClass::BoundedVariation { variation: 12.0 };
    let quiet = config
        .track_compatibility(&load(yaw_class, 1.0, 0.3), &load(surge_class, 4.0, 0.2))
        .unwrap();
    let (n_w, n_v) = (0.02, 0.01);
    let noisy = |l: Load<f64>, n| Load {
        measurement_noise: n,
        ..l
    };
    let verdict = config
        .track_compatibility(
            &noisy(load(yaw_class, 1.0, 0.3), n_w),
            &noisy(load(surge_class, 4.0, 0.2), n_v),
        )
        .unwrap();
    let controller = VelocityController::new(&config).unwrap();
    let m = controller.mixer();
    let added = m.motor_limit()
        * (verdict.linear_noise.input * n_v / m.force_limit()
            + verdict.angular_noise.input * n_w / m.torque_limit());
    let (w0, w1) = (
        quiet.worst_track_torque.unwrap(),
        verdict.worst_track_torque.unwrap(),
    );
    assert!(
        (w1 - w0 - added).abs() <= 1e-9 * w1,
        "{w0} + {added} vs {w1}"
    );
    assert!(verdict.compatible, "{verdict:?}");

    // the robot: steps of disturbance, bounded random noise on both sensors
    let (mut surge, mut yaw) = (plant(7.7), plant(0.2));
    let mut controller = controller;
    let mut seed = 7u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut worst = 0.0_f64;
    for k in 0..3000 {
        let t = 0.01 * f64::from(k);
        let out = controller.step(
            Velocities {
                linear: 0.2,
                angular: 0.3,
            },
            Velocities {
                linear: surge.output() + n_v * noise(),
                angular: yaw.output() + n_w * noise(),
            },
        );
        assert!(!out.tracks.left_saturated && !out.tracks.right_saturated);
        worst = worst.max(out.tracks.left.abs()).max(out.tracks.right.abs());
        let (d_f, d_t) = if t < 10.0 { (4.0, -1.0) } else { (-4.0, 1.0) };
        surge.advance(out.tracks.force, t, 0.01, |_| d_f);
        yaw.advance(out.tracks.torque, t, 0.01, |_| d_t);
    }
    assert!(worst <= w1, "{worst} > {w1}");
}
