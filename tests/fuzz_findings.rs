//! Minimal reproductions of what the fuzz targets in `fuzz/` found, through
//! the public API only; each failed before its fix in `src/`, and those
//! still ignored are open.

use adrc::{
    Channel, KalmanConfig, PiConfig, PiGains, SaturationPolicy, Velocities, VelocityConfig,
    VelocityController, VelocityKalman,
};

const REST: Velocities<f64> = Velocities {
    linear: 0.0,
    angular: 0.0,
};

/// Finding 1: bandwidth gains whose `kI = b·ω_c²` underflows to zero are
/// accepted, though `kI ≤ 0` is refused as not Hurwitz when given
/// explicitly: the channel then has no integral action.
#[test]
fn bandwidth_gains_that_underflow_are_refused() {
    let mut config = VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline();
    config.linear.controller = PiGains::Bandwidth { omega_c: 1e-170 };
    if let Ok(controller) = VelocityController::new(&config) {
        let (kp, ki) = (controller.linear().kp(), controller.linear().ki());
        assert!(kp > 0.0 && ki > 0.0, "accepted kp = {kp:e}, ki = {ki:e}");
    }
    // the same in f32, and for ADRC
    let mut config = VelocityConfig::<f32>::paper_experiment();
    config.angular.controller = PiGains::Bandwidth { omega_c: 1e-25 };
    if let Ok(controller) = VelocityController::new(&config) {
        let ki = controller.angular().pi().ki();
        assert!(ki > 0.0, "accepted ki = {ki:e}");
    }
}

/// Finding 2: when a track saturates, the channels commit the force and
/// torque the mixer maps back from the track torques, `D(τ_r − τ_l)/d`; with
/// a large common part that difference rounds by about `ulp(τ_max)·D/d`,
/// which can put the committed torque beyond the channel's `output_limit`.
/// A faulted sample then holds it, so its `output` exceeds the bound.
#[test]
fn held_output_stays_within_the_bound() {
    let mut worst = 0.0_f32;
    for k in 0..200 {
        let mut config = VelocityConfig::<f32>::paper_experiment();
        config.mixer.policy = SaturationPolicy::YawPriority;
        config.angular.output_limit = Some(0.1 + 0.001 * k as f32);
        let mut controller = VelocityController::new(&config).unwrap();
        let limit = controller.angular().output_limit();
        // full forward and full turn: the common part fills the tracks
        let push = Velocities {
            linear: 1e3,
            angular: 1e3,
        };
        let out = controller.step(push, Velocities::default());
        worst = worst.max(out.angular.applied.abs() / limit - 1.0);
        let nan = Velocities {
            linear: 0.0,
            angular: f32::NAN,
        };
        let out = controller.step(push, nan);
        assert!(out.angular.faults.measurement);
        worst = worst.max(out.angular.output.abs() / limit - 1.0);
    }
    assert!(
        worst <= 0.0,
        "held output beyond the bound by {worst:e} (relative)"
    );
}

/// Finding 3: the motor limit (and a channel's `output_limit`) have
/// no lower bound: a subnormal τ_max is accepted, the derived plausibility
/// step `4·limit·T/inertia` rounds to zero, and the channel then refuses
/// every measurement that moves: it is locked out for good.
#[test]
fn a_tiny_bound_is_refused_or_does_not_lock_out() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.mixer.torque_limit = 5e-324;
    locked_out(&config);
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.linear.output_limit = Some(1e-320);
    locked_out(&config);
}

fn locked_out(config: &VelocityConfig<f64>) {
    let Ok(mut controller) = VelocityController::new(config) else {
        return; // refused: fixed
    };
    controller.step(REST, REST);
    let moved = Velocities {
        linear: 0.1,
        angular: 0.0,
    };
    let mut out = controller.step(REST, moved);
    for _ in 0..10_000 {
        out = controller.step(REST, moved);
    }
    assert!(
        !out.linear.faults.implausible,
        "a steady 0.1 m/s is still refused after 10,000 samples with {:?} (τ_max {:e})",
        config.linear.output_limit, config.mixer.torque_limit
    );
}

/// Finding 4: a PI reset sets `∫e = applied/kI`, which overflows for an
/// accepted tiny `kI`; the integral is clamped and the first step after the
/// reset does not send the torques the reset was given.
#[test]
fn pi_reset_is_bumpless_for_every_accepted_ki() {
    let mut config = VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline();
    config.linear.controller = PiGains::Explicit {
        kp: 200.0,
        ki: 1e-307,
    };
    let Ok(mut controller) = VelocityController::new(&config) else {
        return; // refused: fixed
    };
    controller.reset(REST, 1.0, 1.0).unwrap();
    let out = controller.step(REST, REST);
    assert!(
        (out.tracks.left - 1.0).abs() < 1e-9 && (out.tracks.right - 1.0).abs() < 1e-9,
        "sent ({}, {}) after reset(0, 1, 1)",
        out.tracks.left,
        out.tracks.right
    );
}

/// Finding 5: `max_acceleration` has no upper bound, so the prediction
/// `v += T·a` overflows to infinity while the encoders are out, though the
/// docs promise an estimate that is always finite.
#[test]
fn kalman_estimate_stays_finite_with_any_max_acceleration() {
    let config = KalmanConfig {
        period: 0.01,
        accel_noise: 0.0098,
        encoder_noise: 0.01,
        max_acceleration: Some(f64::MAX),
    };
    let Ok(mut kf) = VelocityKalman::new(&config) else {
        return; // refused: fixed
    };
    for k in 0..200 {
        let v = kf.update(f64::MAX, f64::NAN);
        assert!(v.is_finite(), "estimate {v} after {} updates", k + 1);
    }
}

/// A linear sensor that goes dead for a fault timeout while the robot is
/// pushed forward, then reads a clean 0.3 m/s: the outputs of the paper's
/// controller (fault timeout 0.25 s = 25 samples) through the stop and the
/// resumption.
fn dead_then_clean() -> Vec<adrc::ControllerOutput<f64>> {
    let config = VelocityConfig::<f64>::paper_experiment();
    let mut controller = VelocityController::new(&config).unwrap();
    let push = Velocities {
        linear: 0.5,
        angular: 0.0,
    };
    let mut outs = Vec::new();
    for _ in 0..50 {
        outs.push(controller.step(push, REST));
    }
    let dead = Velocities {
        linear: f64::NAN,
        angular: 0.0,
    };
    for _ in 0..25 {
        outs.push(controller.step(push, dead));
    }
    let clean = Velocities {
        linear: 0.3,
        angular: 0.0,
    };
    for _ in 0..30 {
        outs.push(controller.step(push, clean));
    }
    outs
}

/// Finding 6 (fixed): a resumed channel's authority is to grow from zero over one
/// timeout, but the resuming sample itself runs at full authority: its
/// output is the bumpless restart's whole command (here −9 N, from the
/// acting 0 N, braking at `kP·e`), and only the sample after it is bounded
/// by `1/n` of the bound (3.3 N). For a sensor in the wrong unit that
/// sample is the one the ramp is there to soften.
#[test]
fn a_resuming_sample_is_within_the_ramp() {
    let outs = dead_then_clean();
    let stop = outs.iter().position(|o| o.conditioning.linear_stopped);
    let stop = stop.expect("the dead sensor stops the linear channel");
    let resume = stop + outs[stop..].iter().position(|o| !o.safe_stop()).unwrap();
    // what acted before the resumption: the stopped channel's zero
    let acting = outs[resume - 1].tracks.force;
    let (first, second) = (outs[resume].linear.output, outs[resume + 1].linear.output);
    assert!(
        first.abs() <= acting.abs() + 1e-9,
        "resumed at {first} N from an acting {acting} N; the next sample, ramped, \
         at {second} N"
    );
}

/// Finding 7 (fixed): `ChannelOutput::applied` is "the input that actually acted";
/// while a stopped channel's measurements stay faulted it reports the input
/// held from before the stop (a faulted sample commits nothing), though its
/// output is zero and the tracks apply none of it.
#[test]
fn a_stopped_channel_reports_the_input_that_acts() {
    let outs = dead_then_clean();
    for (k, o) in outs.iter().enumerate() {
        if o.conditioning.linear_stopped {
            assert_eq!(o.linear.output, 0.0);
            assert!(
                (o.linear.applied - o.tracks.force).abs() <= 1e-9,
                "sample {k}: stopped, the tracks apply {} N, `applied` says {} N",
                o.tracks.force,
                o.linear.applied
            );
        }
    }
}
