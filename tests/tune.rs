//! The certified tuner: every tuning it returns is certified again here
//! through the public certificates and run on plants at both ends of its
//! inertia range with disturbances of the class and bounded noise, never
//! exceeding its bounds; infeasible requests name the right constraint.

use adrc::{
    ChannelRequest, Constraint, Discretization, DisturbanceClass, ErrorKind, Goal, InertiaRange,
    Load, PlantConfig, Plausibility, SaturatedScalarPlant, TuningRequest, Velocities,
    VelocityConfig, VelocityController,
};

fn load(class: DisturbanceClass<f64>, bound: f64, initial: f64, noise: f64) -> Load<f64> {
    Load {
        class,
        disturbance_bound: Some(bound),
        initial_error: initial,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: noise,
        inertia: None,
    }
}

const YAW: DisturbanceClass<f64> = DisturbanceClass::RateAndJumps {
    rate: 0.5,
    jump: 1.0,
    dwell: 1.0,
};
const SURGE: DisturbanceClass<f64> = DisturbanceClass::RateAndJumps {
    rate: 2.5,
    jump: 5.0,
    dwell: 1.0,
};

/// The paper's robot carrying up to 50 % more, its sensors' noise (4× RMS).
fn request(goal: Goal<f64>) -> TuningRequest<f64> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let (j, m) = (paper.angular.inertia, paper.linear.inertia);
    TuningRequest {
        period: paper.period,
        discretization: Discretization::ZeroOrderHold,
        mixer: paper.mixer,
        conditioning: paper.conditioning,
        angular: ChannelRequest {
            inertia: InertiaRange::frozen(j, 1.5 * j),
            load: load(YAW, 2.0, 0.1, 4.0 * 0.07_f64.to_radians()),
        },
        linear: ChannelRequest {
            inertia: InertiaRange::frozen(m, 1.5 * m),
            load: load(SURGE, 10.0, 0.1, 4.0 * 0.005),
        },
        noise_share: 0.1,
        goal,
    }
}

fn plant(inertia: f64) -> SaturatedScalarPlant<f64> {
    let cfg = PlantConfig {
        inertia,
        input_limit: None,
        panels: 8,
    };
    SaturatedScalarPlant::new(&cfg, 0.0).unwrap()
}

/// The tuned robot at the corners of its inertia ranges, a disturbance of
/// each class (jumps of full height at the dwell, a drift at the full rate,
/// within the bound) and bounded noise, from 0.1 away from its reference:
/// the worst true errors, inputs and track torque seen, and saturations.
fn drive(
    config: &VelocityConfig<f64>,
    j: f64,
    m: f64,
    seed: u64,
) -> ([f64; 2], [f64; 2], f64, usize) {
    let mut config = *config;
    for ch in [&mut config.angular, &mut config.linear] {
        ch.plausibility = Plausibility {
            max_step: Some(f64::MAX),
            max_abs: None,
        };
    }
    let mut controller = VelocityController::new(&config).unwrap();
    let (mut yaw, mut surge) = (plant(j), plant(m));
    let mut s = seed | 1;
    let mut uniform = move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    // jumps of ±1 N·m and ±5 N every second on a drift of 0.25 N·m/s and 1.25 N/s
    let d = |t: f64, jump: f64, rate: f64| {
        let level = if (t as u64).is_multiple_of(2) {
            0.5 * jump
        } else {
            -0.5 * jump
        };
        level + rate * 0.5 * (t % 4.0 - 2.0).abs()
    };
    let reference = Velocities {
        linear: 0.1,
        angular: 0.1,
    };
    let (mut e, mut u, mut track, mut saturated) = ([0.0_f64; 2], [0.0_f64; 2], 0.0_f64, 0);
    let (n_w, n_v) = (4.0 * 0.07_f64.to_radians(), 4.0 * 0.005);
    for k in 0..3000 {
        let t = config.period * f64::from(k);
        let out = controller.step(
            reference,
            Velocities {
                linear: surge.output() + n_v * uniform(),
                angular: yaw.output() + n_w * uniform(),
            },
        );
        e[0] = e[0].max((reference.angular - yaw.output()).abs());
        e[1] = e[1].max((reference.linear - surge.output()).abs());
        u[0] = u[0].max(out.tracks.torque.abs());
        u[1] = u[1].max(out.tracks.force.abs());
        track = track.max(out.tracks.left.abs()).max(out.tracks.right.abs());
        saturated += usize::from(out.tracks.left_saturated || out.tracks.right_saturated);
        yaw.advance(out.tracks.torque, t, config.period, |s| d(s, 1.0, 0.25));
        surge.advance(out.tracks.force, t, config.period, |s| d(s, 5.0, 1.25));
    }
    (e, u, track, saturated)
}

#[test]
fn the_tuning_is_certified_again_and_holds_on_the_robot() {
    let req = request(Goal::SmallestError);
    let tuning = req.tune().unwrap();
    let cfg = tuning.config;
    eprintln!(
        "{:?}\n{:?}\nbinding {:?}",
        tuning.angular, tuning.linear, tuning.binding
    );
    eprintln!(
        "track-speed error ≤ {:.4} m/s, motor share {:.3}, noise share {:.4}",
        tuning.track_speed_error, tuning.motor_share, tuning.noise_share
    );
    // certified again through the public certificates
    let with = |ch: &ChannelRequest<f64>| Load {
        inertia: Some(ch.inertia),
        ..ch.load
    };
    let again = cfg
        .track_compatibility(&with(&req.angular), &with(&req.linear))
        .unwrap();
    assert_eq!(again, tuning.certificate);
    assert!(again.compatible);
    let (j, m) = (req.angular.inertia, req.linear.inertia);
    assert!(cfg.angular.stable_over(cfg.period, j.min, j.max).unwrap());
    assert!(cfg.linear.stable_over(cfg.period, m.min, m.max).unwrap());
    assert!(tuning.noise_share <= 0.1 && tuning.motor_share < 1.0);
    // the configuration is what the controller runs
    VelocityController::new(&cfg).unwrap();

    // on the robot at the corners of the ranges
    for (jt, mt) in [
        (j.min, m.min),
        (j.max, m.max),
        (j.min, m.max),
        (j.max, m.min),
    ] {
        let (e, u, track, saturated) = drive(&cfg, jt, mt, 11);
        assert_eq!(saturated, 0);
        assert!(
            e[0] <= again.angular.peak_error,
            "{} > {}",
            e[0],
            again.angular.peak_error
        );
        assert!(
            e[1] <= again.linear.peak_error,
            "{} > {}",
            e[1],
            again.linear.peak_error
        );
        assert!(u[0] <= again.angular.worst_input.unwrap());
        assert!(u[1] <= again.linear.worst_input.unwrap());
        assert!(track <= again.worst_track_torque.unwrap());
    }
}

/// The paper's experimental tuning on the same request, certified the same
/// way: the tuner's certified track-speed error is smaller.
#[test]
fn the_tuner_beats_the_papers_certified_bound() {
    let req = request(Goal::SmallestError);
    let tuning = req.tune().unwrap();
    let paper = VelocityConfig::<f64>::paper_experiment();
    let with = |ch: &ChannelRequest<f64>| Load {
        inertia: Some(ch.inertia),
        ..ch.load
    };
    let theirs = paper
        .track_compatibility(&with(&req.angular), &with(&req.linear))
        .unwrap();
    let d = 0.5 * paper.mixer.track_spacing;
    let paper_error = theirs.linear.peak_error + d * theirs.angular.peak_error;
    eprintln!(
        "certified track-speed error: paper {paper_error:.4} m/s, tuned {:.4} m/s",
        tuning.track_speed_error
    );
    assert!(tuning.track_speed_error < paper_error);
}

#[test]
fn meeting_a_target_takes_less_effort() {
    let best = request(Goal::SmallestError).tune().unwrap();
    let target = request(Goal::MeetError {
        angular: 2.0 * best.certificate.angular.peak_error,
        linear: 2.0 * best.certificate.linear.peak_error,
    })
    .tune()
    .unwrap();
    assert!(target.certificate.angular.peak_error <= 2.0 * best.certificate.angular.peak_error);
    assert!(target.certificate.linear.peak_error <= 2.0 * best.certificate.linear.peak_error);
    assert!(target.motor_share <= best.motor_share);
}

#[test]
fn infeasible_requests_name_their_constraint() {
    let kind = |r: TuningRequest<f64>| r.tune().unwrap_err();
    // a drag beyond the motors
    let mut r = request(Goal::SmallestError);
    r.linear.load.disturbance_bound = Some(90.0);
    let e = kind(r);
    assert!(
        matches!(e.kind, ErrorKind::Infeasible { constraint: Constraint::Motors, best } if best >= 1.0),
        "{e:?}"
    );
    // a load that names its own range: which one is meant?
    let mut r = request(Goal::SmallestError);
    r.linear.load.inertia = Some(InertiaRange::frozen(7.7, 9.0));
    let e = kind(r);
    assert_eq!(
        (e.channel, e.parameter, e.kind),
        (Some("linear"), "load.inertia", ErrorKind::Mismatch)
    );
    let mut r = request(Goal::SmallestError);
    r.noise_share = 10.0; // a percentage for a share
    assert_eq!(kind(r).parameter, "noise_share");
    // no room for noise at all
    let mut r = request(Goal::SmallestError);
    r.noise_share = 0.0;
    let e = kind(r);
    assert!(
        matches!(
            e.kind,
            ErrorKind::Infeasible {
                constraint: Constraint::Noise,
                ..
            }
        ),
        "{e:?}"
    );
    // an error target below what can be certified: the best is reported
    let best = request(Goal::SmallestError).tune().unwrap();
    let r = request(Goal::MeetError {
        angular: 1.0,
        linear: 0.5 * best.certificate.linear.peak_error,
    });
    let e = kind(r);
    assert_eq!(e.channel, Some("linear"));
    match e.kind {
        ErrorKind::Infeasible {
            constraint: Constraint::ErrorTarget,
            best: b,
        } => assert!(b > 0.5 * best.certificate.linear.peak_error, "{b}"),
        k => panic!("{k:?}"),
    }
}

#[test]
fn tuning_is_deterministic_and_works_in_f32() {
    let a = request(Goal::SmallestError).tune().unwrap();
    let b = request(Goal::SmallestError).tune().unwrap();
    assert_eq!(a, b);
    // the same request in f32: a tuning whose f32 certificate holds
    let r = request(Goal::SmallestError);
    let f = |x: f64| x as f32;
    let load32 = |l: Load<f64>| Load {
        class: match l.class {
            DisturbanceClass::RateAndJumps { rate, jump, dwell } => {
                DisturbanceClass::RateAndJumps {
                    rate: f(rate),
                    jump: f(jump),
                    dwell: f(dwell),
                }
            }
            _ => unreachable!(),
        },
        disturbance_bound: l.disturbance_bound.map(f),
        initial_error: f(l.initial_error),
        initial_estimation_error: l.initial_estimation_error.map(f),
        measurement_noise: f(l.measurement_noise),
        inertia: None,
    };
    let ch32 = |c: ChannelRequest<f64>| ChannelRequest {
        inertia: InertiaRange::frozen(f(c.inertia.min), f(c.inertia.max)),
        load: load32(c.load),
    };
    let paper32 = VelocityConfig::<f32>::paper_experiment();
    let r32 = TuningRequest {
        period: 0.01_f32,
        discretization: r.discretization,
        mixer: paper32.mixer,
        conditioning: paper32.conditioning,
        angular: ch32(r.angular),
        linear: ch32(r.linear),
        noise_share: 0.1,
        goal: Goal::SmallestError,
    };
    let t32 = r32.tune().unwrap();
    assert!(t32.certificate.compatible);
    let rel = (f64::from(t32.track_speed_error) - a.track_speed_error).abs() / a.track_speed_error;
    assert!(
        rel < 1e-3,
        "f32 {} vs f64 {}",
        t32.track_speed_error,
        a.track_speed_error
    );
}
