//! Track mixing and saturation (eqs. 9-14).

use adrc::{ErrorKind, MixerConfig, SaturationPolicy, TrackMixer};
use approx::assert_relative_eq;
use proptest::prelude::*;

fn mixer(policy: SaturationPolicy) -> TrackMixer<f64> {
    TrackMixer::new(&MixerConfig {
        sprocket_diameter: 0.06,
        track_spacing: 0.58,
        torque_limit: 1.25,
        policy,
    })
    .unwrap()
}

const POLICIES: [SaturationPolicy; 3] = [
    SaturationPolicy::PerTrack,
    SaturationPolicy::YawPriority,
    SaturationPolicy::Proportional,
];

#[test]
fn channel_limits_follow_eqs_13_and_14() {
    let m = mixer(SaturationPolicy::PerTrack);
    assert_relative_eq!(m.force_limit(), 4.0 * 1.25 / 0.06, max_relative = 1e-15);
    assert_relative_eq!(
        m.torque_limit(),
        2.0 * 0.58 * 1.25 / 0.06,
        max_relative = 1e-15
    );
    // the paper's robot: the limits it reports come back from from_limits
    let paper = TrackMixer::new(&MixerConfig::from_limits(83.33, 24.17, 0.06)).unwrap();
    assert_relative_eq!(paper.force_limit(), 83.33, max_relative = 1e-12);
    assert_relative_eq!(paper.torque_limit(), 24.17, max_relative = 1e-12);
    // each limit is reached with both motors at their bound
    let out = paper.mix(83.33, 0.0);
    assert_relative_eq!(out.left, paper.motor_limit(), max_relative = 1e-12);
    assert_relative_eq!(out.right, paper.motor_limit(), max_relative = 1e-12);
    let out = paper.mix(0.0, 24.17);
    assert_relative_eq!(out.right, -out.left, max_relative = 1e-12);
    assert_relative_eq!(out.right, paper.motor_limit(), max_relative = 1e-12);
}

#[test]
fn eqs_10_and_11_by_hand() {
    let m = mixer(SaturationPolicy::PerTrack);
    let (left, right) = m.tracks(10.0, 2.0);
    // τ_r = ½(F d/2 + τ d/D), τ_l = ½(F d/2 − τ d/D)
    assert_relative_eq!(
        right,
        0.5 * (10.0 * 0.03 + 2.0 * 0.06 / 0.58),
        max_relative = 1e-15
    );
    assert_relative_eq!(
        left,
        0.5 * (10.0 * 0.03 - 2.0 * 0.06 / 0.58),
        max_relative = 1e-15
    );
}

#[test]
fn per_track_clips_each_track_alone() {
    let m = mixer(SaturationPolicy::PerTrack);
    // right track asks for more than it has, left does not
    let out = m.mix(60.0, 10.0);
    let (l0, r0) = m.tracks(60.0, 10.0);
    assert!(r0 > 1.25 && l0.abs() < 1.25);
    assert_eq!(out.right, 1.25);
    assert_eq!(out.left, l0);
    assert!(out.right_saturated && !out.left_saturated);
    // so both the force and the torque change
    assert!(out.force < 60.0 && out.torque < 10.0);
}

#[test]
fn invalid_input_is_zeroed_and_flagged() {
    for policy in POLICIES {
        let out = mixer(policy).mix(f64::NAN, 1.0);
        assert!(out.invalid_input);
        assert_eq!(
            (out.left, out.right, out.force, out.torque),
            (0.0, 0.0, 0.0, 0.0)
        );
        let out = mixer(policy).mix(f64::INFINITY, f64::NEG_INFINITY);
        assert!(out.invalid_input && out.left == 0.0);
    }
}

#[test]
fn bad_geometry_is_refused() {
    let ok = MixerConfig {
        sprocket_diameter: 0.06,
        track_spacing: 0.58,
        torque_limit: 1.25,
        policy: SaturationPolicy::PerTrack,
    };
    for (cfg, parameter, kind) in [
        (
            MixerConfig {
                sprocket_diameter: 0.0,
                ..ok
            },
            "sprocket_diameter",
            ErrorKind::NonPositive,
        ),
        (
            MixerConfig {
                track_spacing: f64::NAN,
                ..ok
            },
            "track_spacing",
            ErrorKind::NonFinite,
        ),
        (
            MixerConfig {
                torque_limit: -1.0,
                ..ok
            },
            "torque_limit",
            ErrorKind::NonPositive,
        ),
    ] {
        let err = TrackMixer::new(&cfg).unwrap_err();
        assert_eq!((err.parameter, err.kind), (parameter, kind));
    }
}

#[test]
fn f32_mixer_round_trips() {
    let m = TrackMixer::new(&MixerConfig::<f32>::from_limits(83.33, 24.17, 0.06)).unwrap();
    let out = m.mix(20.0, -3.0);
    assert!(!out.left_saturated && !out.right_saturated);
    assert_relative_eq!(out.force, 20.0, max_relative = 1e-5);
    assert_relative_eq!(out.torque, -3.0, max_relative = 1e-5);
}

proptest! {
    #[test]
    fn round_trip_inside_the_limits(f in -80.0..80.0_f64, t in -20.0..20.0_f64) {
        let m = mixer(SaturationPolicy::PerTrack);
        let (left, right) = m.tracks(f, t);
        let (f2, t2) = m.applied(left, right);
        prop_assert!((f2 - f).abs() <= 1e-12 * f.abs().max(1.0));
        prop_assert!((t2 - t).abs() <= 1e-12 * t.abs().max(1.0));
    }

    #[test]
    fn every_policy_respects_the_motor_limit_and_reports_what_acts(
        f in -1e3..1e3_f64, t in -1e2..1e2_f64, p in 0usize..3,
    ) {
        let m = mixer(POLICIES[p]);
        let out = m.mix(f, t);
        prop_assert!(out.left.abs() <= 1.25 && out.right.abs() <= 1.25);
        let (fa, ta) = m.applied(out.left, out.right);
        prop_assert_eq!((fa, ta), (out.force, out.torque));
        prop_assert!(out.force.abs() <= m.force_limit() * (1.0 + 1e-12));
        prop_assert!(out.torque.abs() <= m.torque_limit() * (1.0 + 1e-12));
        // within the limits nothing is changed
        let (l0, r0) = m.tracks(f, t);
        if l0.abs() <= 1.25 && r0.abs() <= 1.25 {
            prop_assert!(!out.left_saturated && !out.right_saturated);
            prop_assert_eq!((out.left, out.right), (l0, r0));
        }
    }

    #[test]
    fn yaw_priority_keeps_the_torque(f in -1e3..1e3_f64, t in -30.0..30.0_f64) {
        let m = mixer(SaturationPolicy::YawPriority);
        let out = m.mix(f, t);
        let kept = t.clamp(-m.torque_limit(), m.torque_limit());
        prop_assert!((out.torque - kept).abs() <= 1e-9 * kept.abs().max(1.0));
        // the force keeps its sign and does not grow
        prop_assert!(out.force * f >= 0.0 && out.force.abs() <= f.abs() * (1.0 + 1e-12));
    }

    #[test]
    fn proportional_keeps_the_ratio(f in -1e3..1e3_f64, t in -1e2..1e2_f64) {
        prop_assume!(f != 0.0 || t != 0.0);
        let m = mixer(SaturationPolicy::Proportional);
        let out = m.mix(f, t);
        // (F, τ) is scaled by one factor k in (0, 1]
        let k = if f.abs() > t.abs() { out.force / f } else { out.torque / t };
        prop_assert!(k > 0.0 && k <= 1.0 + 1e-12);
        prop_assert!((out.force - k * f).abs() <= 1e-9 * f.abs().max(1.0));
        prop_assert!((out.torque - k * t).abs() <= 1e-9 * t.abs().max(1.0));
        // and the larger track sits at its limit whenever scaling happened
        if k < 1.0 - 1e-12 {
            prop_assert!((out.left.abs().max(out.right.abs()) - 1.25).abs() < 1e-12);
        }
    }
}

/// Finite inputs whose track torques overflow: the proportional policy
/// scaled `∞·0` into NaN tracks without a flag.
#[test]
fn proportional_mixing_of_overflowing_inputs_is_finite() {
    let mixer = TrackMixer::new(&MixerConfig {
        sprocket_diameter: 7.05,
        track_spacing: 0.83,
        torque_limit: 6.94,
        policy: SaturationPolicy::Proportional,
    })
    .unwrap();
    for (force, torque) in [
        (-f64::MAX, 0.0),
        (f64::MAX, f64::MAX),
        (0.0, -f64::MAX),
        (1e300, -1e300),
    ] {
        let out = mixer.mix(force, torque);
        assert!(!out.invalid_input);
        assert!(out.left.is_finite() && out.right.is_finite(), "{out:?}");
        assert!(out.left.abs() <= 6.94 && out.right.abs() <= 6.94);
        // the direction of (force, torque) is kept: a pure force drives
        // both tracks alike, a pure torque them opposite
        if torque == 0.0 {
            assert_eq!(out.left, out.right);
            assert!(out.left.signum() == force.signum() && out.left.abs() == 6.94);
        }
        if force == 0.0 {
            assert_eq!(out.left, -out.right);
        }
    }
}
