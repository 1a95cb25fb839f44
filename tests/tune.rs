//! The certified tuner: every tuning it returns is certified again here
//! through the public certificates and run on plants at both ends of its
//! inertia range with disturbances of the class and bounded noise, never
//! exceeding its bounds; infeasible requests name the right constraint.

use adrc::{
    ChannelRequest, Constraint, Discretization, DisturbanceClass, ErrorKind, Goal, InertiaRange,
    Load, MarginRequirements, Margins, Noise, PlantConfig, Plausibility, SaturatedScalarPlant,
    TuningRequest, Velocities, VelocityConfig, VelocityController,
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
        margins: MarginRequirements::default(),
        actuator: Default::default(),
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
    // its margins are those of its configuration, and meet the request
    let (j, m) = (req.angular.inertia, req.linear.inertia);
    assert_eq!(tuning.margins, cfg.margins(&j, &m).unwrap());
    for margins in [tuning.margins.angular, tuning.margins.linear] {
        meets(&margins, &req.margins, cfg.period);
    }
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

/// Every requirement met by the margins over the whole range.
fn meets(m: &Margins<f64>, r: &MarginRequirements<f64>, period: f64) {
    assert!(m.delay.samples >= r.delay_samples, "{m:?}");
    assert!(
        m.delay.seconds >= f64::from(r.delay_samples) * period + r.actuator_lag,
        "{m:?}"
    );
    assert!(
        m.phase.is_none_or(|p| p.degrees >= r.phase_degrees),
        "{m:?}"
    );
    assert!(m.gain_db().is_none_or(|g| g >= r.gain_db), "{m:?}");
}

/// The robot of `tests/tune.rs` driven by `config` from rest to 0.5 m/s and
/// 0.5 rad/s for 40 s, its force and torque applied `delay` samples late
/// and then through a first-order lag of time constant `lag` (s, 0 for
/// none): the largest errors `(|e_ω|, |e_v|)` over the last quarter.
fn late_errors(config: &VelocityConfig<f64>, j: f64, m: f64, delay: usize, lag: f64) -> [f64; 2] {
    let mut controller = VelocityController::new(config).unwrap();
    let (mut yaw, mut surge) = (plant(j), plant(m));
    let t = config.period;
    let mut queue = std::collections::VecDeque::from(vec![(0.0, 0.0); delay]);
    // the lag's exact discretization over one period
    let keep = if lag > 0.0 { (-t / lag).exp() } else { 0.0 };
    let (mut tau, mut force) = (0.0, 0.0);
    let reference = Velocities {
        linear: 0.5,
        angular: 0.5,
    };
    let n = (40.0 / t) as usize;
    let mut late = [0.0_f64; 2];
    for k in 0..n {
        let out = controller.step(
            reference,
            Velocities {
                linear: surge.output(),
                angular: yaw.output(),
            },
        );
        queue.push_back((out.tracks.torque, out.tracks.force));
        let (tq, f) = queue.pop_front().unwrap();
        tau = keep * tau + (1.0 - keep) * tq;
        force = keep * force + (1.0 - keep) * f;
        let time = t * k as f64;
        yaw.advance(tau, time, t, |_| 0.0);
        surge.advance(force, time, t, |_| 0.0);
        if k >= 3 * n / 4 {
            late[0] = late[0].max((reference.angular - yaw.output()).abs());
            late[1] = late[1].max((reference.linear - surge.output()).abs());
        }
    }
    late
}

/// The tuner's choice settles with one sample of delay, and with one sample
/// plus a 10 ms motor lag, at both ends of the ranges: what its margins
/// claim. The tuning chosen without margin requirements (the tuner as it
/// was) has less than one sample of delay margin on the angular channel,
/// and the same simulation shows its limit cycle.
#[test]
fn the_tuning_survives_a_sample_of_delay_and_the_old_one_did_not() {
    let req = request(Goal::SmallestError);
    let tuning = req.tune().unwrap();
    let cfg = tuning.config;
    eprintln!(
        "with margins: {:?} {:?}\n{:?}",
        tuning.angular, tuning.linear, tuning.margins
    );
    let (j, m) = (req.angular.inertia, req.linear.inertia);
    for (jt, mt) in [(j.min, m.min), (j.max, m.max)] {
        for (delay, lag) in [(0, 0.0), (1, 0.0), (1, 0.01)] {
            let late = late_errors(&cfg, jt, mt, delay, lag);
            assert!(
                late[0] < 1e-3 && late[1] < 1e-3,
                "{delay} samples, lag {lag}: {late:?}"
            );
        }
    }
    let old = TuningRequest {
        margins: MarginRequirements::none(),
        ..req
    }
    .tune()
    .unwrap();
    eprintln!(
        "without: {:?} {:?}\n{:?}",
        old.angular, old.linear, old.margins
    );
    assert_eq!(old.margins.angular.delay.samples, 0);
    assert!(old.margins.angular.delay.seconds < req.period);
    let late = late_errors(&old.config, j.min, m.min, 1, 0.0);
    assert!(late[0] > 0.1, "{late:?}");
    // the old tuning settles without delay: the delay is what breaks it
    let late = late_errors(&old.config, j.min, m.min, 0, 0.0);
    assert!(late[0] < 1e-3, "{late:?}");
}

/// Margins no tuning can have: the channel, the requirement, what is
/// required and the best there is, in the requirement's unit.
#[test]
fn unreachable_margins_say_what_to_change() {
    let mut r = request(Goal::SmallestError);
    r.margins.phase_degrees = 89.0;
    let e = r.tune().unwrap_err();
    eprintln!("{e}");
    match e.kind {
        ErrorKind::Infeasible {
            constraint: Constraint::PhaseMargin,
            best,
            required,
            budget: None,
        } => assert!(best < required && required == 89.0, "{e}"),
        k => panic!("{k:?}"),
    }
    assert!(e.channel.is_some());
    assert!(e.to_string().contains('°'), "{e}");
    // a delay of 10 s at 100 Hz
    let mut r = request(Goal::SmallestError);
    r.margins.delay_samples = 1000;
    let e = r.tune().unwrap_err();
    eprintln!("{e}");
    match e.kind {
        ErrorKind::Infeasible {
            constraint: Constraint::DelayMargin,
            best,
            required,
            budget: None,
        } => assert!(best < required && (required - 10.01).abs() < 1e-9, "{e}"),
        k => panic!("{k:?}"),
    }
    assert!(e.to_string().contains(" s"), "{e}");
    // a range of ratio 10 leaves no tuning 12 dB each way (nor 45°: the
    // phase is not asked for here)
    let mut r = request(Goal::SmallestError);
    r.angular.inertia = InertiaRange::frozen(0.2, 2.0);
    r.margins.phase_degrees = 0.0;
    r.margins.gain_db = 12.0;
    let e = r.tune().unwrap_err();
    eprintln!("{e}");
    match e.kind {
        ErrorKind::Infeasible {
            constraint: Constraint::GainMargin,
            best,
            required,
            budget: None,
        } => assert!(best < required && required == 12.0, "{e}"),
        k => panic!("{k:?}"),
    }
    assert_eq!(e.channel, Some("angular"));
    assert!(e.to_string().contains("dB"), "{e}");
    // bad requirements are refused as such
    let mut r = request(Goal::SmallestError);
    r.margins.phase_degrees = f64::NAN;
    assert_eq!(r.tune().unwrap_err().parameter, "phase_degrees");
    let mut r = request(Goal::SmallestError);
    r.margins.actuator_lag = -0.01;
    assert_eq!(r.tune().unwrap_err().parameter, "actuator_lag");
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
        matches!(e.kind, ErrorKind::Infeasible { constraint: Constraint::Motors, best, required, budget: Some(_) } if best >= required),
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
            required,
            budget: None,
        } => {
            assert!(b > 0.5 * best.certificate.linear.peak_error, "{b}");
            assert_eq!(required, 0.5 * best.certificate.linear.peak_error);
        }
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
        margins: MarginRequirements::default(),
        actuator: Default::default(),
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

/// A request without margins reads as one with the defaults, and one that
/// sets only some of them keeps the defaults for the rest.
#[cfg(feature = "serde")]
#[test]
fn margin_requirements_default_when_left_out() {
    let req = request(Goal::SmallestError);
    let mut json = serde_json::to_value(req).unwrap();
    json.as_object_mut().unwrap().remove("margins");
    let back: TuningRequest<f64> = serde_json::from_value(json.clone()).unwrap();
    assert_eq!(back, req);
    json["margins"] = serde_json::json!({ "phase_degrees": 60.0 });
    let back: TuningRequest<f64> = serde_json::from_value(json).unwrap();
    assert_eq!(
        back.margins,
        MarginRequirements {
            phase_degrees: 60.0,
            ..MarginRequirements::default()
        }
    );
}

/// The running channel on an integrator plant of inertia `b` whose input
/// arrives `delay` samples late, from rest to a 0.5 step for `seconds`:
/// whether its error over the last quarter is below 1e-6 or below that
/// over the second quarter (decaying).
fn channel_settles(
    cfg: &adrc::AdrcConfig<f64>,
    period: f64,
    b: f64,
    delay: usize,
    seconds: f64,
) -> bool {
    use adrc::Channel;
    let mut ctl = adrc::Adrc::new(cfg, period).unwrap();
    let mut queue = std::collections::VecDeque::from(vec![0.0; delay]);
    let (mut y, r) = (0.0_f64, 0.5);
    let n = (seconds / period) as usize;
    let (mut mid, mut late) = (0.0_f64, 0.0_f64);
    for k in 0..n {
        let mut out = ctl.propose(r, y);
        let u = out.output;
        ctl.commit(&mut out, u);
        queue.push_back(u);
        y += period / b * queue.pop_front().unwrap();
        if !y.is_finite() {
            return false;
        }
        if k >= 3 * n / 4 {
            late = late.max((r - y).abs());
        } else if k >= n / 4 && k < n / 2 {
            mid = mid.max((r - y).abs());
        }
    }
    late < 1e-6 || late < mid
}

/// Robots drawn at random (5-200 kg, 50 or 100 Hz, ranges of ±10 to ±40 %,
/// loads of 2 to 27 % of their motors, noise bounds of 0.001-0.02): every tuning the tuner returns meets the
/// margin requirements, and each channel settles with as many samples of
/// unannounced input delay as its margin states, at both ends of its range.
#[test]
fn random_robots_hold_their_stated_delay_margins() {
    let mut s = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tuned = 0;
    for _ in 0..6 {
        let mass = 5.0 * 40f64.powf(uniform());
        let yaw = mass * (0.02 + 0.1 * uniform());
        let period = if uniform() < 0.5 { 0.01 } else { 0.02 };
        let (f_max, t_max) = (20.0 * mass, 4.0 * yaw * 20.0);
        let mixer = adrc::MixerConfig::from_limits(f_max, t_max, 0.1);
        let mut load = |limit: f64| {
            let share = 0.02 + 0.25 * uniform();
            Load {
                class: DisturbanceClass::RateAndJumps {
                    rate: 0.2 * share * limit,
                    jump: 0.5 * share * limit,
                    dwell: 1.0,
                },
                disturbance_bound: Some(share * limit),
                initial_error: 0.05,
                initial_estimation_error: [0.0, 0.0],
                measurement_noise: 0.001 + 0.019 * uniform(),
                inertia: None,
            }
        };
        let (angular, linear) = (load(t_max), load(f_max));
        let w = 0.1 + 0.3 * uniform();
        let req = TuningRequest {
            period,
            discretization: Discretization::ZeroOrderHold,
            mixer,
            conditioning: Default::default(),
            angular: ChannelRequest {
                inertia: InertiaRange::frozen((1.0 - w) * yaw, (1.0 + w) * yaw),
                load: angular,
            },
            linear: ChannelRequest {
                inertia: InertiaRange::frozen((1.0 - w) * mass, (1.0 + w) * mass),
                load: linear,
            },
            noise_share: 0.1,
            goal: Goal::SmallestError,
            margins: MarginRequirements::default(),
            actuator: Default::default(),
        };
        let tuning = match req.tune() {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{mass:.1} kg, {yaw:.2} kg·m² at {period} s: {e}");
                continue;
            }
        };
        tuned += 1;
        for (cfg, m, range) in [
            (
                tuning.config.angular,
                tuning.margins.angular,
                req.angular.inertia,
            ),
            (
                tuning.config.linear,
                tuning.margins.linear,
                req.linear.inertia,
            ),
        ] {
            meets(&m, &req.margins, period);
            eprintln!(
                "{mass:.1} kg at {period} s: delay margin {:.4} s = {} samples",
                m.delay.seconds, m.delay.samples
            );
            for b in [range.min, range.max] {
                let d = m.delay.samples as usize;
                assert!(
                    channel_settles(&cfg, period, b, d, 120.0),
                    "{cfg:?} at {b}, {d}"
                );
            }
        }
    }
    assert!(tuned >= 4, "only {tuned} of 6 tuned");
}

/// The RMS goal: its tuning has the margins and a compatible certificate,
/// and its expected track-speed error is no more than that of the tuning
/// chosen for the smallest worst case, measured the same way (the worst of
/// each channel's RMS at its range's ends and its own inertia).
#[test]
fn the_rms_goal_minimises_the_expected_error() {
    use adrc::Stochastic;
    // noisy sensors and slowly wandering loads: the expected error wants
    // slower loops than the worst case does
    let angular = Stochastic {
        disturbance_rate: 0.05,
        noise_rms: 0.02,
    };
    let linear = Stochastic {
        disturbance_rate: 0.25,
        noise_rms: 0.02,
    };
    let rms = request(Goal::SmallestRms { angular, linear })
        .tune()
        .unwrap();
    let worst = request(Goal::SmallestError).tune().unwrap();
    assert!(rms.certificate.compatible);
    let req = request(Goal::SmallestError);
    for m in [rms.margins.angular, rms.margins.linear] {
        meets(&m, &req.margins, req.period);
    }
    let expected = |t: &adrc::Tuning<f64>| {
        let ch = |cfg: &adrc::AdrcConfig<f64>, r: InertiaRange<f64>, s: &Stochastic<f64>| {
            [r.min, cfg.inertia, r.max]
                .iter()
                .map(|&b| cfg.rms_error(req.period, b, s).unwrap())
                .fold(0.0, f64::max)
        };
        ch(&t.config.linear, req.linear.inertia, &linear)
            + 0.5 * req.mixer.track_spacing * ch(&t.config.angular, req.angular.inertia, &angular)
    };
    let (mine, theirs) = (expected(&rms), expected(&worst));
    eprintln!(
        "RMS goal: {:?} {:?}, expected {mine:.5} m/s (certified worst {:.4}); \
         worst-case goal: expected {theirs:.5} m/s (certified worst {:.4})",
        rms.angular, rms.linear, rms.track_speed_error, worst.track_speed_error
    );
    assert!(mine <= theirs * (1.0 + 1e-12));
    let stated = rms.rms_track_speed_error.unwrap();
    assert!(
        stated >= mine && stated <= mine * (1.0 + 1e-9),
        "{stated} vs {mine}"
    );
    assert!(worst.rms_track_speed_error.is_none());
    // and the worst case is the worst-case goal's to win
    assert!(worst.track_speed_error <= rms.track_speed_error);
}

/// The 120-180 kg crawler: 35 N·m motors on 0.18 m sprockets, tracks
/// 0.62 m apart, 50 Hz; friction jumps of up to 120 N·m in yaw and 80 N in
/// surge, at least 1 s apart, drifting by a tenth of that per second;
/// encoders of 0.02 m/s RMS and a gyro of 0.01 rad/s RMS, bounded at 3σ
/// for the worst case. Yaw inertia 18-27 kg·m²: a radius of gyration of
/// 0.39 m, about that of a 1 m × 0.7 m body, growing with the mass.
fn crawler(goal: Goal<f64>) -> TuningRequest<f64> {
    let load = |jump: f64, noise: Noise<f64>| Load {
        class: DisturbanceClass::RateAndJumps {
            rate: 0.1 * jump,
            jump,
            dwell: 1.0,
        },
        disturbance_bound: Some(jump),
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: noise.bound().unwrap(),
        inertia: None,
    };
    TuningRequest {
        period: 0.02,
        discretization: Discretization::ZeroOrderHold,
        mixer: adrc::MixerConfig {
            sprocket_diameter: 0.18,
            track_spacing: 0.62,
            torque_limit: 35.0,
            policy: adrc::SaturationPolicy::YawPriority,
        },
        conditioning: Default::default(),
        angular: ChannelRequest {
            inertia: InertiaRange::frozen(18.0, 27.0),
            load: load(120.0, GYRO),
        },
        linear: ChannelRequest {
            inertia: InertiaRange::frozen(120.0, 180.0),
            load: load(80.0, ENCODERS),
        },
        noise_share: 0.1,
        goal,
        margins: MarginRequirements::default(),
        actuator: Default::default(),
    }
}

const GYRO: Noise<f64> = Noise::Rms {
    sigma: 0.01,
    bound_sigmas: 3.0,
};
const ENCODERS: Noise<f64> = Noise::Rms {
    sigma: 0.02,
    bound_sigmas: 3.0,
};

/// Mean time between the crawler's friction jumps in the simulation (s):
/// the gaps are uniform from the class's dwell of 1 s to 3 s.
const MEAN_GAP: f64 = 2.0;

/// The crawler's random inputs for the RMS goal, those of the simulation
/// (`crawler_run`): friction that jumps by a height uniform in `±J`, once
/// per `MEAN_GAP` on average, is a compound Poisson process whose
/// increments over `t` have variance `(J²/3)·t/MEAN_GAP`, a random walk of
/// level `J/√(3·MEAN_GAP)` (the clamp to `±J` only slows it).
fn crawler_rms() -> Goal<f64> {
    let level = |jump: f64| jump / (3.0 * MEAN_GAP).sqrt();
    Goal::SmallestRms {
        angular: adrc::Stochastic {
            disturbance_rate: level(120.0),
            noise_rms: GYRO.rms().unwrap(),
        },
        linear: adrc::Stochastic {
            disturbance_rate: level(80.0),
            noise_rms: ENCODERS.rms().unwrap(),
        },
    }
}

/// `config` on the crawler of yaw inertia `j` and mass `m` for 120 s: a
/// drive at 0.5 m/s with turns of ±0.3 rad/s every 5 s, friction that jumps
/// at random (1 to 3 s apart, by up to 120 N·m and 80 N, within ±120 N·m
/// and ±80 N), Gaussian sensor noise of the request's RMS, the track
/// torques saturated by the mixer. The RMS after the first 2 s of the true
/// errors `[e_ω, e_v, e_left, e_right]` (rad/s, then m/s: each track's
/// speed error `e_v ∓ (D/2)e_ω`), and the samples with a track saturated.
#[cfg(feature = "sim")]
fn crawler_run(config: &VelocityConfig<f64>, j: f64, m: f64, seed: u64) -> ([f64; 4], usize) {
    use adrc::sim::Rng;
    let mut config = *config;
    for ch in [&mut config.angular, &mut config.linear] {
        ch.plausibility = Plausibility {
            max_step: Some(f64::MAX),
            max_abs: None,
        };
    }
    let mut controller = VelocityController::new(&config).unwrap();
    let (mut yaw, mut surge) = (plant(j), plant(m));
    let mut rng = Rng::new(seed);
    let t = config.period;
    let n = (120.0 / t) as usize;
    let (mut friction, mut next_jump) = ([0.0_f64; 2], 1.0);
    let half = 0.5 * config.mixer.track_spacing;
    let (mut sq, mut count, mut saturated) = ([0.0_f64; 4], 0usize, 0usize);
    for k in 0..n {
        let time = t * k as f64;
        if time >= next_jump {
            for (f, size) in friction.iter_mut().zip([120.0, 80.0]) {
                *f = (*f + rng.range(-size, size)).clamp(-size, size);
            }
            next_jump += rng.range(1.0, 2.0 * MEAN_GAP - 1.0);
        }
        let turn = if ((time / 5.0) as u64).is_multiple_of(2) {
            0.3
        } else {
            -0.3
        };
        let reference = Velocities {
            linear: 0.5,
            angular: turn,
        };
        let out = controller.step(
            reference,
            Velocities {
                linear: surge.output() + 0.02 * rng.normal(),
                angular: yaw.output() + 0.01 * rng.normal(),
            },
        );
        saturated += usize::from(out.tracks.left_saturated || out.tracks.right_saturated);
        yaw.advance(out.tracks.torque, time, t, |_| friction[0]);
        surge.advance(out.tracks.force, time, t, |_| friction[1]);
        if time >= 2.0 {
            let (ew, ev) = (turn - yaw.output(), 0.5 - surge.output());
            for (s, e) in sq.iter_mut().zip([ew, ev, ev - half * ew, ev + half * ew]) {
                *s += e * e;
            }
            count += 1;
        }
    }
    (sq.map(|s| (s / count as f64).sqrt()), saturated)
}

/// The crawler tuned for the smallest RMS error: its margins are met, it
/// says that the motors' worst case is not certified, it settles with one
/// sample of unannounced delay (and with 10 ms of motor lag on top) at the
/// ends of its ranges, and in the same simulation each of its tracks
/// follows its speed at least as well as with the hand tuning ω_c 3 /
/// ω_o 15 of both channels (the RMS over three runs at each corner of the
/// ranges).
#[cfg(feature = "sim")]
#[test]
fn the_crawler_tunes_for_rms_and_tracks_as_well_as_the_hand_tuning() {
    let req = crawler(crawler_rms());
    let tuning = req.tune().unwrap();
    let cfg = tuning.config;
    eprintln!(
        "{:?} {:?}\n{}",
        tuning.angular,
        tuning.linear,
        tuning.report()
    );
    let (j, m) = (req.angular.inertia, req.linear.inertia);
    assert_eq!(tuning.margins, cfg.margins(&j, &m).unwrap());
    for margins in [tuning.margins.angular, tuning.margins.linear] {
        meets(&margins, &req.margins, cfg.period);
    }
    // the angular channel is refined up to its phase margin
    assert_eq!(tuning.binding, Constraint::PhaseMargin);
    // the worst case is beyond the motors, and the tuning says so
    assert!(!tuning.motors_certified());
    assert!(tuning.motor_share >= 1.0);
    let report = tuning.report().to_string();
    assert!(
        report.contains("NOT certified: that the motors never saturate"),
        "{report}"
    );
    // the hand tuning, in the same configuration otherwise
    let mut hand = cfg;
    for ch in [&mut hand.angular, &mut hand.linear] {
        ch.controller = adrc::PiGains::Bandwidth { omega_c: 3.0 };
        ch.observer = adrc::ObserverGains::Bandwidth { omega_o: 15.0 };
    }
    for (jt, mt) in [
        (j.min, m.min),
        (j.max, m.max),
        (j.min, m.max),
        (j.max, m.min),
    ] {
        let (mut tuned, mut theirs) = ([0.0_f64; 4], [0.0_f64; 4]);
        let mut saturated = [0; 2];
        for seed in 1..=3 {
            let (a, sa) = crawler_run(&cfg, jt, mt, seed);
            let (b, sb) = crawler_run(&hand, jt, mt, seed);
            for c in 0..4 {
                // the RMS over the three runs
                tuned[c] += a[c] * a[c] / 3.0;
                theirs[c] += b[c] * b[c] / 3.0;
            }
            saturated[0] += sa;
            saturated[1] += sb;
        }
        let (tuned, theirs) = (tuned.map(f64::sqrt), theirs.map(f64::sqrt));
        eprintln!(
            "J {jt} kg·m², m {mt} kg: RMS e_ω, e_v, left, right: tuned {:.4} rad/s, {:.4} m/s, \
             {:.4} m/s, {:.4} m/s ({} samples saturated); hand {:.4}, {:.4}, {:.4}, {:.4} \
             ({} saturated)",
            tuned[0],
            tuned[1],
            tuned[2],
            tuned[3],
            saturated[0],
            theirs[0],
            theirs[1],
            theirs[2],
            theirs[3],
            saturated[1]
        );
        assert!(
            tuned[2] <= theirs[2] && tuned[3] <= theirs[3],
            "at J {jt}, m {mt}: tuned {tuned:?} against hand {theirs:?}"
        );
        // one sample of delay the controller is not told of, and the lag
        for (delay, lag) in [(1, 0.0), (1, 0.01)] {
            let late = late_errors(&cfg, jt, mt, delay, lag);
            assert!(
                late[0] < 1e-3 && late[1] < 1e-3,
                "{delay} samples, lag {lag}: {late:?}"
            );
        }
    }
}

/// `req` with both channels' disturbances (bounds, jumps and rates) scaled
/// by `s`.
fn scaled(req: &TuningRequest<f64>, s: f64) -> TuningRequest<f64> {
    let mut r = *req;
    for ch in [&mut r.angular, &mut r.linear] {
        if let DisturbanceClass::RateAndJumps { rate, jump, dwell } = ch.load.class {
            ch.load.class = DisturbanceClass::RateAndJumps {
                rate: s * rate,
                jump: s * jump,
                dwell,
            };
        }
        ch.load.disturbance_bound = ch.load.disturbance_bound.map(|d| s * d);
    }
    r
}

/// The crawler for the smallest worst-case error: the motors cannot carry
/// it, and the error says, per channel and term, in units and shares, what
/// takes them, and the largest load some tuning carries: the request with
/// its disturbances scaled by that factor is tuned, and one scaled by 10 %
/// more is not (the factor is not loose by more than that).
#[test]
fn an_infeasible_crawler_is_told_what_takes_its_motors() {
    let req = crawler(Goal::SmallestError);
    let e = req.tune().unwrap_err();
    eprintln!("{e}");
    let ErrorKind::Infeasible {
        constraint: Constraint::Motors,
        best,
        required,
        budget: Some(budget),
    } = e.kind
    else {
        panic!("{e:?}")
    };
    assert!(best >= required && required == 1.0, "{e}");
    // the limits and the bounds' shares from the request itself
    let (t_max, f_max) = (2.0 * 0.62 * 35.0 / 0.18, 4.0 * 35.0 / 0.18);
    let close = |x: f32, y: f64| (f64::from(x) - y).abs() <= 1e-6 * y.abs();
    assert!(close(budget.angular.limit, t_max), "{budget:?}");
    assert!(close(budget.linear.limit, f_max), "{budget:?}");
    assert!(close(budget.angular.bound, 120.0 / t_max), "{budget:?}");
    assert!(close(budget.linear.bound, 80.0 / f_max), "{budget:?}");
    // each term is the worst over the range taken apart: together at least
    // the worst of their sum, the share reported
    let total = f64::from(budget.angular.total() + budget.linear.total());
    assert!(total >= best * (1.0 - 1e-6), "{total} < {best}");
    let text = e.to_string();
    for words in [
        "the angular channel's disturbance takes",
        "the linear channel's disturbance takes",
        "N·m of the 241.1 N·m yaw torque",
        "N of the 777.8 N force",
        "before any noise or initial error",
    ] {
        assert!(text.contains(words), "{words:?} not in {text}");
    }
    let s = f64::from(budget.load_scale);
    assert!(s > 0.0 && s < 1.0, "{budget:?}");
    let lighter = scaled(&req, s).tune().unwrap();
    assert!(lighter.motors_certified() && lighter.motor_share < 1.0);
    let e = scaled(&req, 1.1 * s).tune().unwrap_err();
    assert!(
        matches!(
            e.kind,
            ErrorKind::Infeasible {
                constraint: Constraint::Motors,
                ..
            }
        ),
        "{e}"
    );
}

/// A range of ratio 7 without margin requirements: some grid points are
/// stable over it but too wide for the small-gain certificate, and those
/// the search meets are counted as refused. The count is at most that of
/// the whole grid (module docs of the tuner: `ω_c T` on 16 geometric
/// steps from 0.002 to 0.8, `ω_o/ω_c ∈ {2, 3, 4, 6, 10}`, `ω_o T < 1.9`,
/// each channel built for its range's harmonic mean) refused by the
/// public range certificate.
#[test]
fn range_certificate_refusals_are_counted() {
    let mut req = request(Goal::SmallestError);
    req.margins = MarginRequirements::none();
    let (j, m) = (0.2, 7.7);
    req.angular.inertia = InertiaRange::frozen(j, 7.0 * j);
    req.linear.inertia = InertiaRange::frozen(m, 7.0 * m);
    let tuning = req.tune().unwrap();
    let mut recounted = 0;
    let mixer = adrc::TrackMixer::new(&req.mixer).unwrap();
    for (ch, limit) in [
        (&req.angular, mixer.torque_limit()),
        (&req.linear, mixer.force_limit()),
    ] {
        for cfg in grid(&req, ch) {
            let query = adrc::SaturationQuery {
                class: ch.load.class,
                disturbance_bound: ch.load.disturbance_bound,
                input_limit: limit,
                initial_error: ch.load.initial_error,
                initial_estimation_error: ch.load.initial_estimation_error,
            };
            let r =
                cfg.range_compatibility(req.period, &query, ch.load.measurement_noise, &ch.inertia);
            if let Err(e) = r {
                if matches!(
                    e.kind,
                    ErrorKind::RangeTooWide { .. }
                        | ErrorKind::BeyondPrecision { .. }
                        | ErrorKind::IllConditioned { .. }
                ) {
                    recounted += 1;
                }
            }
        }
    }
    eprintln!("refused {} of the grid's {recounted}", tuning.refused);
    assert!(
        tuning.refused >= 1 && tuning.refused <= recounted,
        "{} of {recounted}",
        tuning.refused
    );
}

/// The tuner's grid for one channel of `req` (module docs of the tuner:
/// `ω_c T` on 16 geometric steps from 0.002 to 0.8, `ω_o/ω_c ∈ {2, 3, 4,
/// 6, 10}`, `ω_o T < 1.9`, each built for its range's harmonic mean).
fn grid(req: &TuningRequest<f64>, ch: &ChannelRequest<f64>) -> Vec<adrc::AdrcConfig<f64>> {
    let (lo, hi) = (ch.inertia.min, ch.inertia.max);
    let mut out = Vec::new();
    for k in 0..16 {
        let wct = 0.002 * 400f64.powf(k as f64 / 15.0);
        for ratio in [2.0, 3.0, 4.0, 6.0, 10.0] {
            if wct * ratio >= 1.9 {
                continue;
            }
            out.push(adrc::AdrcConfig {
                inertia: 2.0 * lo * hi / (lo + hi),
                controller: adrc::PiGains::Bandwidth {
                    omega_c: wct / req.period,
                },
                observer: adrc::ObserverGains::Bandwidth {
                    omega_o: wct * ratio / req.period,
                },
                discretization: req.discretization,
                output_limit: None,
                plausibility: Plausibility::default(),
                actuator: Default::default(),
            });
        }
    }
    out
}

/// The RMS goal on the crawler: no grid point with the margins has a
/// smaller expected error than the tuning (recomputed through the public
/// margins and `rms_error`, the worst at the range's ends and the
/// controller's inertia), channel by channel; the refinement may only
/// improve on the grid.
#[test]
fn no_grid_point_with_the_margins_beats_the_rms_tuning() {
    let req = crawler(crawler_rms());
    let tuning = req.tune().unwrap();
    let Goal::SmallestRms { angular, linear } = req.goal else {
        unreachable!()
    };
    let expected =
        |cfg: &adrc::AdrcConfig<f64>, r: InertiaRange<f64>, s: &adrc::Stochastic<f64>| {
            [r.min, cfg.inertia, r.max]
                .iter()
                .map(|&b| cfg.rms_error(req.period, b, s).unwrap())
                .fold(0.0, f64::max)
        };
    for (ch, cfg, inputs) in [
        (&req.angular, &tuning.config.angular, &angular),
        (&req.linear, &tuning.config.linear, &linear),
    ] {
        let mine = expected(cfg, ch.inertia, inputs);
        let mut best = f64::INFINITY;
        for g in grid(&req, ch) {
            let Ok(m) = g.margins(req.period, ch.inertia.min, ch.inertia.max) else {
                continue;
            };
            let ok = m.delay.seconds
                >= f64::from(req.margins.delay_samples) * req.period + req.margins.actuator_lag
                && m.phase
                    .is_none_or(|p| p.degrees >= req.margins.phase_degrees)
                && m.gain_db().is_none_or(|d| d >= req.margins.gain_db);
            if ok {
                best = best.min(expected(&g, ch.inertia, inputs));
            }
        }
        eprintln!("expected error: tuned {mine:.6}, the grid's best {best:.6}");
        assert!(
            best.is_finite() && mine <= best * (1.0 + 1e-12),
            "{mine} > {best}"
        );
    }
}

/// The crawler in f32: the RMS goal tunes it with the margins, reports the
/// motors' worst case as not certified, and its bandwidths are those of
/// f64 within 2 %; the worst-case goal is refused
/// with the same budget.
#[test]
fn the_crawler_tunes_in_f32() {
    let r = crawler(crawler_rms());
    let f = |x: f64| x as f32;
    let ch32 = |c: ChannelRequest<f64>| {
        let DisturbanceClass::RateAndJumps { rate, jump, dwell } = c.load.class else {
            unreachable!()
        };
        ChannelRequest {
            inertia: InertiaRange::frozen(f(c.inertia.min), f(c.inertia.max)),
            load: Load {
                class: DisturbanceClass::RateAndJumps {
                    rate: f(rate),
                    jump: f(jump),
                    dwell: f(dwell),
                },
                disturbance_bound: c.load.disturbance_bound.map(f),
                initial_error: f(c.load.initial_error),
                initial_estimation_error: c.load.initial_estimation_error.map(f),
                measurement_noise: f(c.load.measurement_noise),
                inertia: None,
            },
        }
    };
    let Goal::SmallestRms { angular, linear } = r.goal else {
        unreachable!()
    };
    let st = |s: adrc::Stochastic<f64>| adrc::Stochastic {
        disturbance_rate: f(s.disturbance_rate),
        noise_rms: f(s.noise_rms),
    };
    let r32 = TuningRequest {
        period: 0.02_f32,
        discretization: r.discretization,
        mixer: adrc::MixerConfig {
            sprocket_diameter: 0.18_f32,
            track_spacing: 0.62,
            torque_limit: 35.0,
            policy: r.mixer.policy,
        },
        conditioning: Default::default(),
        angular: ch32(r.angular),
        linear: ch32(r.linear),
        noise_share: 0.1,
        goal: Goal::SmallestRms {
            angular: st(angular),
            linear: st(linear),
        },
        margins: MarginRequirements::default(),
        actuator: Default::default(),
    };
    let (t64, t32) = (r.tune().unwrap(), r32.tune().unwrap());
    assert!(!t32.motors_certified());
    let near = |a: f32, b: f64| (f64::from(a) - b).abs() <= 0.02 * b;
    for (a, b) in [(t32.angular, t64.angular), (t32.linear, t64.linear)] {
        assert!(
            near(a.omega_c, b.omega_c) && near(a.omega_o, b.omega_o),
            "{a:?} {b:?}"
        );
    }
    let e = TuningRequest {
        goal: Goal::SmallestError,
        ..r32
    }
    .tune()
    .unwrap_err();
    assert!(
        matches!(
            e.kind,
            ErrorKind::Infeasible {
                constraint: Constraint::Motors,
                budget: Some(_),
                ..
            }
        ),
        "{e}"
    );
}

/// A request that declares its actuator (two samples of delay and a 10 ms
/// motor lag) is tuned for the loop with it: its margins are beyond the
/// declared path and meet the requirements, and on a plant with that
/// delay and lag, and with one more sample nobody declared, it settles at
/// both ends of its ranges, where the tuning for the ideal actuator
/// oscillates.
#[test]
fn a_declared_actuator_is_tuned_for() {
    use adrc::Actuator;
    let actuator = Actuator {
        delay: 2,
        lag: Some(0.01),
    };
    let req = TuningRequest {
        actuator,
        ..request(Goal::SmallestError)
    };
    let started = std::time::Instant::now();
    let tuning = req.tune().unwrap();
    eprintln!(
        "declared: {:?} {:?} in {:?}\n{:?}",
        tuning.angular,
        tuning.linear,
        started.elapsed(),
        tuning.margins
    );
    assert_eq!(tuning.config.angular.actuator, actuator);
    assert_eq!(tuning.config.linear.actuator, actuator);
    meets(&tuning.margins.angular, &req.margins, req.period);
    meets(&tuning.margins.linear, &req.margins, req.period);
    let (j, m) = (req.angular.inertia, req.linear.inertia);
    for (jt, mt) in [(j.min, m.min), (j.max, m.max)] {
        for delay in [2, 3] {
            let late = late_errors(&tuning.config, jt, mt, delay, 0.01);
            assert!(
                late[0] < 1e-3 && late[1] < 1e-3,
                "{delay} samples, lag 10 ms: {late:?}"
            );
        }
    }
    // the tuning for the ideal actuator, on the same delayed plant
    let ideal = request(Goal::SmallestError).tune().unwrap();
    let blind = late_errors(&ideal.config, j.min, m.min, 3, 0.01);
    eprintln!(
        "ideal tuning with 3 samples and 10 ms it was not told of: {blind:?}; certified \
         track-speed error {} (declared) against {} (ideal)",
        tuning.track_speed_error, ideal.track_speed_error
    );
    // the tuning for the ideal actuator does not hold there: declaring the
    // delay is what makes the difference
    assert!(blind[0] > 0.1, "{blind:?}");
}

/// A newcomer's unit slips in a request are named as such: a period in
/// Hz, a lag in milliseconds, a delay beyond the line, each with the
/// request's own field.
#[test]
fn unit_slips_in_a_request_are_named() {
    use adrc::Actuator;
    let hz = TuningRequest {
        period: 50.0,
        ..request(Goal::SmallestError)
    };
    let e = hz.tune().unwrap_err();
    assert!(matches!(e.kind, ErrorKind::NotSeconds { .. }), "{e}");
    assert!(e.to_string().contains("0.02 s"), "{e}");
    let with = |actuator| TuningRequest {
        actuator,
        ..request(Goal::SmallestError)
    };
    let e = with(Actuator {
        delay: 1,
        lag: Some(15.0),
    })
    .tune()
    .unwrap_err();
    assert_eq!((e.channel, e.parameter), (None, "actuator.lag"), "{e}");
    assert!(e.to_string().contains("15 ms is 0.015"), "{e}");
    let e = with(Actuator {
        delay: 20,
        lag: None,
    })
    .tune()
    .unwrap_err();
    assert_eq!((e.channel, e.parameter), (None, "actuator.delay"), "{e}");
    assert!(e.to_string().contains("[0, 8]"), "{e}");
}
