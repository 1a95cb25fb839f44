//! Certificates over a range of true inertia, against the running
//! controller on plants of other inertias: the responses of the real
//! channel (summed or maximised over a fine grid of true inertias, which
//! shares nothing with the certificate's method) never exceed the bounds,
//! and come within a stated factor of them.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, DisturbanceClass, ErrorKind, InertiaRange,
    ObserverGains, PiGains, PlantConfig, Plausibility, SaturatedScalarPlant, SaturationQuery,
    VelocityConfig,
};

fn unguarded(mut cfg: AdrcConfig<f64>) -> AdrcConfig<f64> {
    // the impulses below are no sensor's: let them through
    cfg.plausibility = Plausibility {
        max_step: Some(f64::MAX),
        max_abs: None,
    };
    cfg.output_limit = None;
    cfg
}

/// One sample of the running channel: `(u + d, e, x̃₂)` with `x̃₂ = d − x̂₂`.
type Sample = (f64, f64, f64);

/// The channel on a plant of inertia `inertia(k)` (held input, the crate's
/// plant when it is constant), from rest at zero reference, with the
/// disturbance `d(k)` held over sample `k`, noise `n(k)` on the
/// measurement and the initial errors `(e, x̃₁)` set by the plant's start.
fn run(
    cfg: &AdrcConfig<f64>,
    t: f64,
    steps: usize,
    mut inertia: impl FnMut(usize) -> f64,
    mut d: impl FnMut(usize) -> f64,
    mut n: impl FnMut(usize) -> f64,
) -> Vec<Sample> {
    let mut channel = Adrc::new(cfg, t).unwrap();
    let mut y = 0.0;
    (0..steps)
        .map(|k| {
            let out = channel.step(0.0, y + n(k));
            assert!(!out.faults.any());
            let (dk, bk) = (d(k), inertia(k));
            let s = (out.applied + dk, -y, dk - out.disturbance);
            y += t / bk * (out.applied + dk);
            s
        })
        .collect()
}

/// The same on the crate's plant (constant inertia), for the cross-check.
fn run_plant(cfg: &AdrcConfig<f64>, t: f64, steps: usize, inertia: f64, d: f64) -> Vec<Sample> {
    let mut channel = Adrc::new(cfg, t).unwrap();
    let plant_cfg = PlantConfig {
        inertia,
        input_limit: None,
        panels: 1,
    };
    let mut plant = SaturatedScalarPlant::new(&plant_cfg, 0.0).unwrap();
    (0..steps)
        .map(|k| {
            let y = plant.output();
            let out = channel.step(0.0, y);
            let s = (out.applied + d, -y, d - out.disturbance);
            plant.advance(out.applied, k as f64 * t, t, |_| d);
            s
        })
        .collect()
}

fn bandwidth(b: f64, wc: f64, wo: f64, d: Discretization) -> AdrcConfig<f64> {
    AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization: d,
        output_limit: None,
        plausibility: Plausibility::default(),
        actuator: Default::default(),
    }
}

/// Channels, their period and the range of true inertia certified.
fn cases() -> Vec<(AdrcConfig<f64>, f64, f64, f64)> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    vec![
        (paper.angular, 0.01, 0.2, 0.3),
        (paper.linear, 0.01, 7.7, 1.5 * 7.7),
        (
            bandwidth(45.0, 3.0, 15.0, Discretization::ZeroOrderHold),
            0.02,
            40.0,
            70.0,
        ),
        (
            bandwidth(0.2, 10.0, 40.0, Discretization::ForwardEuler),
            0.01,
            0.15,
            0.25,
        ),
        (
            bandwidth(
                2.5,
                10.0,
                10.0 * (1.0 + 1e-9),
                Discretization::ZeroOrderHold,
            ),
            0.01,
            2.0,
            3.5,
        ),
    ]
}

fn query(class: DisturbanceClass<f64>) -> SaturationQuery<f64> {
    SaturationQuery {
        class,
        disturbance_bound: Some(0.0),
        input_limit: 1e9,
        initial_error: 0.0,
        initial_estimation_error: [0.0, 0.0],
    }
}

/// With the controller's own inertia the range test is the sampled test.
#[test]
fn the_nominal_range_is_the_sampled_test() {
    for (cfg, t, _, _) in cases() {
        let q = SaturationQuery {
            class: DisturbanceClass::RateAndJumps {
                rate: 0.5,
                jump: 1.0,
                dwell: 0.5,
            },
            disturbance_bound: Some(2.0),
            input_limit: 1e3,
            initial_error: 0.1,
            initial_estimation_error: [0.01, 0.2],
        };
        let old = cfg.sampled_loop(t).unwrap().compatibility(&q).unwrap();
        let new = cfg
            .range_compatibility(t, &q, 0.0, &InertiaRange::nominal(cfg.inertia))
            .unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
        assert!(close(old.peak_error, new.peak_error), "{old:?}\n{new:?}");
        assert!(close(old.worst_input.unwrap(), new.worst_input.unwrap()));
        assert!(close(old.bounds.tracking, new.bounds.tracking));
        assert!(close(old.bounds.estimation, new.bounds.estimation));
        assert!(close(old.transient_effort, new.transient_effort));
        assert!(close(
            old.max_initial_error.unwrap(),
            new.max_initial_error.unwrap()
        ));
        // noise adds the noise gains' share
        let n = 0.01;
        let noisy = cfg
            .range_compatibility(t, &q, n, &InertiaRange::nominal(cfg.inertia))
            .unwrap();
        let gains = cfg.noise_gains(t).unwrap();
        // (a difference of two bounds, each from its own walk: within 1e-9
        // of the bounds, as below, not of the difference)
        let added = noisy.worst_input.unwrap() - new.worst_input.unwrap();
        assert!(
            (added - gains.input * n).abs() <= 1e-9 * noisy.worst_input.unwrap(),
            "{added} vs {}",
            gains.input * n
        );
        let added = noisy.peak_error - new.peak_error;
        assert!((added - gains.error * n).abs() <= 1e-9 * noisy.peak_error);
    }
}

/// For every true inertia on a fine grid of the range, the running
/// controller's worst response to a disturbance step (the bounded-variation
/// bound's witness), its summed impulse response (the bounded-rate gain)
/// and its summed noise response stay below the range certificate, and the
/// grid's worst comes within 6 % of it (frozen pieces).
#[test]
fn range_bounds_hold_on_every_plant_and_are_close() {
    for (cfg, t, lo, hi) in cases() {
        let worst = on_every_plant(&cfg, t, &InertiaRange::frozen(lo, hi), 24).unwrap();
        for (what, reached, bound) in worst {
            assert!(bound <= 1.06 * reached, "{what}: {bound} ≫ {reached}");
        }
        // the crate's plant agrees with the hand-written one
        let cfg = unguarded(cfg);
        let a = run_plant(&cfg, t, 2000, hi, 1.0);
        let b = run(&cfg, t, 2000, |_| hi, |_| 1.0, |_| 0.0);
        for (x, y) in a.iter().zip(&b) {
            assert!((x.1 - y.1).abs() <= 1e-9 * (1.0 + y.1.abs()));
        }
    }
}

/// The same for ranges of 64 pieces, certified in refined sets: each
/// loop's range, and a wider one (0.6 to 1.8 times its inertia) where its
/// margins allow.
#[test]
fn ranges_of_many_pieces_hold_on_every_plant() {
    let mut wide = 0;
    for (cfg, t, lo, hi) in cases() {
        let range = InertiaRange {
            min: lo,
            max: hi,
            pieces: 64,
        };
        on_every_plant(&cfg, t, &range, 32).unwrap();
        let b = cfg.inertia;
        let range = InertiaRange {
            min: 0.6 * b,
            max: 1.8 * b,
            pieces: 64,
        };
        match on_every_plant(&cfg, t, &range, 32) {
            Ok(_) => wide += 1,
            Err(e) => eprintln!("{b}: 0.6-1.8× not certified: {e}"),
        }
    }
    assert!(wide >= 3, "{wide} wide ranges certified");
}

/// The running controller on plants of `grid + 1` inertias across `range`
/// against its certificate: each (what, the grid's worst, the bound), every
/// worst asserted at most its bound.
fn on_every_plant(
    cfg: &AdrcConfig<f64>,
    t: f64,
    range: &InertiaRange<f64>,
    grid: u32,
) -> Result<[(&'static str, f64, f64); 6], adrc::Error> {
    let cfg = unguarded(*cfg);
    let var = DisturbanceClass::BoundedVariation { variation: 1.0 };
    let rate = DisturbanceClass::BoundedRate { rate: 1.0 };
    let by_var = cfg.range_compatibility(t, &query(var), 0.0, range)?;
    let by_rate = cfg.range_compatibility(t, &query(rate), 0.0, range)?;
    let by_noise = cfg.range_compatibility(t, &query(var), 1.0, range)?;
    let noise_u = by_noise.worst_input.unwrap() - by_var.worst_input.unwrap();
    let (lo, hi) = (range.min, range.max);
    // the slowest mode sets the horizon
    let steps = 400_000;
    let (mut step_u, mut step_e, mut step_x) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut l1_u, mut l1_e, mut n_u) = (0.0_f64, 0.0_f64, 0.0_f64);
    for i in 0..=grid {
        let b = lo * (hi / lo).powf(f64::from(i) / f64::from(grid));
        let step = run(&cfg, t, steps, |_| b, |_| 1.0, |_| 0.0);
        step_u = step.iter().fold(step_u, |m, s| m.max(s.0.abs()));
        step_e = step.iter().fold(step_e, |m, s| m.max(s.1.abs()));
        step_x = step.iter().fold(step_x, |m, s| m.max(s.2.abs()));
        // the step response is the impulse response of Δd̄; at rate 1
        // each increment is at most T, so T·Σ|h| is the rate gain
        let sum = |f: fn(&Sample) -> f64| step.iter().map(|s| f(s).abs()).sum::<f64>();
        l1_u = l1_u.max(t * sum(|s| s.0));
        l1_e = l1_e.max(t * sum(|s| s.1));
        let imp = run(
            &cfg,
            t,
            steps,
            |_| b,
            |_| 0.0,
            |k| f64::from(u8::from(k == 0)),
        );
        n_u = n_u.max(imp.iter().map(|s| s.0.abs()).sum::<f64>());
    }
    let pairs = [
        ("step |u + d|", step_u, by_var.bounds.effort),
        ("step |e|", step_e, by_var.bounds.tracking),
        ("step |x̃₂|", step_x, by_var.bounds.estimation),
        ("rate |u + d|", l1_u, by_rate.bounds.effort),
        ("rate |e|", l1_e, by_rate.bounds.tracking),
        ("noise |u|", n_u, noise_u),
    ];
    for (what, reached, bound) in pairs {
        eprintln!(
            "{:>8.3}..{:<8.3} in {}: {what}: reached {reached:.6e}, bound {bound:.6e}, ratio {:.4}",
            lo,
            hi,
            range.pieces,
            bound / reached
        );
        assert!(
            reached <= bound * (1.0 + 1e-9),
            "{what}: {reached} > {bound}"
        );
    }
    Ok(pairs)
}

/// One piece holds while the inertia jumps about inside the range at every
/// sample: the running controller on such a plant stays below it.
#[test]
fn a_varying_inertia_stays_within_the_one_piece_bound() {
    for (cfg, t, lo, hi) in cases() {
        let cfg = unguarded(cfg);
        let var = DisturbanceClass::BoundedVariation { variation: 1.0 };
        let q = query(var);
        let one = cfg
            .range_compatibility(t, &q, 0.0, &InertiaRange::varying(lo, hi))
            .unwrap();
        let frozen = cfg
            .range_compatibility(t, &q, 0.0, &InertiaRange::frozen(lo, hi))
            .unwrap();
        assert!(one.bounds.tracking >= frozen.bounds.tracking);
        let mut seed = 3u64;
        let mut coin = move || {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (seed >> 63) == 1
        };
        for period in [1_usize, 7, 50] {
            let mut b = lo;
            let steps = 100_000;
            let out = run(
                &cfg,
                t,
                steps,
                |k| {
                    if k % period == 0 {
                        b = if coin() { lo } else { hi };
                    }
                    b
                },
                |_| 1.0,
                |_| 0.0,
            );
            let e = out.iter().fold(0.0_f64, |m, s| m.max(s.1.abs()));
            let u = out.iter().fold(0.0_f64, |m, s| m.max(s.0.abs()));
            assert!(e <= one.bounds.tracking, "{e} > {}", one.bounds.tracking);
            assert!(u <= one.bounds.effort, "{u} > {}", one.bounds.effort);
        }
    }
}

#[test]
fn bad_ranges_are_refused() {
    let cfg = VelocityConfig::<f64>::paper_experiment().linear;
    let q = query(DisturbanceClass::BoundedVariation { variation: 1.0 });
    let err = |r: InertiaRange<f64>| cfg.range_compatibility(0.01, &q, 0.0, &r).unwrap_err();
    assert_eq!(err(InertiaRange::frozen(-1.0, 2.0)).parameter, "min");
    assert_eq!(
        err(InertiaRange::frozen(3.0, 2.0)).kind,
        ErrorKind::Mismatch
    );
    let mut r = InertiaRange::frozen(7.0, 8.0);
    r.pieces = 0;
    assert_eq!(err(r).parameter, "pieces");
    // beyond the mass margin (stable from about 0.141 kg)
    let e = err(InertiaRange::frozen(0.1, 8.0));
    assert!(matches!(e.kind, ErrorKind::UnstableDiscretization { .. }));
    // the angular channel's range given to the linear one
    let e = err(InertiaRange::frozen(0.2, 0.3));
    assert!(matches!(e.kind, ErrorKind::Implausible { .. }), "{e:?}");
    // one piece from 0.8 to 70 kg is too wide for the small gain
    let e = err(InertiaRange::varying(0.8, 70.0));
    assert!(matches!(e.kind, ErrorKind::RangeTooWide { .. }), "{e:?}");
    assert_eq!(
        cfg.range_compatibility(0.01, &q, -1.0, &InertiaRange::nominal(7.7))
            .unwrap_err()
            .parameter,
        "measurement_noise"
    );
}

#[cfg(feature = "proptest")]
mod property {
    use super::unguarded;
    use adrc::strategies::disturbances;
    use adrc::{
        Adrc, Channel, Disturbance, DisturbanceClass, InertiaRange, Load, PlantConfig,
        SaturatedScalarPlant, SaturationQuery, Velocities, VelocityConfig, VelocityController,
    };
    use proptest::prelude::*;

    fn plant(inertia: f64) -> SaturatedScalarPlant<f64> {
        let cfg = PlantConfig {
            inertia,
            input_limit: None,
            panels: 8,
        };
        SaturatedScalarPlant::new(&cfg, 0.0).unwrap()
    }

    /// Bounded noise from a seed, uniform in `[−n, n]`.
    fn noise(seed: u64, n: f64) -> impl FnMut() -> f64 {
        let mut s = seed | 1;
        move || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            n * (((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0)
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// The paper's linear channel on the crate's plant, its true mass
        /// drawn from the certified range, a disturbance of the class and
        /// bounded noise: no sample's true error or input exceeds the range
        /// certificate.
        #[test]
        fn a_channel_stays_within_its_range_bounds(
            d in disturbances(DisturbanceClass::RateAndJumps { rate: 2.0, jump: 5.0, dwell: 0.5 }, 10.0).unwrap(),
            share in 0.0..=1.0_f64,
            reference in -0.5..0.5_f64,
            seed in any::<u64>(),
        ) {
            let config = VelocityConfig::<f64>::paper_experiment();
            let cfg = unguarded(config.linear);
            let (t, n) = (config.period, 0.01);
            let (lo, hi) = (7.7, 1.5 * 7.7);
            let profile = d.profile();
            let query = SaturationQuery {
                class: profile.class().unwrap(),
                disturbance_bound: profile.magnitude,
                input_limit: 1e6,
                initial_error: reference.abs(),
                initial_estimation_error: [0.0, 0.0],
            };
            let c = cfg.range_compatibility(t, &query, n, &InertiaRange::frozen(lo, hi)).unwrap();
            let mut channel = Adrc::new(&cfg, t).unwrap();
            let mut robot = plant(lo * (hi / lo).powf(share));
            let mut noise = noise(seed, n);
            for k in 0..3000 {
                let y = robot.output();
                let out = channel.step(reference, y + noise());
                prop_assert!(!out.faults.any());
                prop_assert!((reference - y).abs() <= c.peak_error, "|e| {} > {}", (reference - y).abs(), c.peak_error);
                prop_assert!(out.applied.abs() <= c.worst_input.unwrap());
                let time = t * f64::from(k);
                robot.advance(out.applied, time, t, |s| d.value(s));
            }
        }

        /// The robot carrying up to 50 % more mass and yaw inertia than its
        /// controller assumes, noisy sensors and disturbances of the
        /// classes: when the controller-level verdict over the ranges says
        /// the motors cannot saturate, no track does, and no track torque
        /// exceeds its bound.
        #[test]
        fn the_loaded_robot_never_saturates_when_certified(
            d_tau in disturbances(DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 0.5 }, 3.0).unwrap(),
            d_force in disturbances(DisturbanceClass::RateAndJumps { rate: 2.0, jump: 5.0, dwell: 0.5 }, 10.0).unwrap(),
            shares in (0.0..=1.0_f64, 0.0..=1.0_f64),
            v in -0.3..0.3_f64,
            w in -0.5..0.5_f64,
            seed in any::<u64>(),
        ) {
            let mut config = VelocityConfig::<f64>::paper_experiment();
            config.angular = unguarded(config.angular);
            config.linear = unguarded(config.linear);
            let (n_w, n_v) = (0.02, 0.01);
            let (j, m) = (config.angular.inertia, config.linear.inertia);
            let load = |d: &dyn Disturbance<f64>, r: f64, n: f64, b: f64| {
                let p = d.profile();
                Load {
                    class: p.class().unwrap(),
                    disturbance_bound: p.magnitude,
                    initial_error: r.abs(),
                    initial_estimation_error: [0.0, 0.0],
                    measurement_noise: n,
                    inertia: Some(InertiaRange::frozen(b, 1.5 * b)),
                }
            };
            let verdict = config
                .track_compatibility(&load(&d_tau, w, n_w, j), &load(&d_force, v, n_v, m))
                .unwrap();
            let mut controller = VelocityController::new(&config).unwrap();
            let (mut yaw, mut surge) = (plant(j * 1.5_f64.powf(shares.0)), plant(m * 1.5_f64.powf(shares.1)));
            let (mut nw, mut nv) = (noise(seed, n_w), noise(seed ^ 0x5555, n_v));
            let reference = Velocities { linear: v, angular: w };
            let mut saturated = 0;
            let mut worst = 0.0_f64;
            for k in 0..2000 {
                let t = config.period * f64::from(k);
                let out = controller.step(
                    reference,
                    Velocities { linear: surge.output() + nv(), angular: yaw.output() + nw() },
                );
                saturated += usize::from(out.tracks.left_saturated || out.tracks.right_saturated);
                worst = worst.max(out.tracks.left.abs()).max(out.tracks.right.abs());
                yaw.advance(out.tracks.torque, t, config.period, |s| d_tau.value(s));
                surge.advance(out.tracks.force, t, config.period, |s| d_force.value(s));
            }
            if verdict.compatible {
                prop_assert_eq!(saturated, 0, "{:?}", verdict);
                prop_assert!(worst <= verdict.worst_track_torque.unwrap());
            }
        }
    }

    /// The verdict above is not vacuous: the loads it draws are certified
    /// at their largest, so every case checks the robot.
    #[test]
    fn the_loaded_robot_is_certified_for_the_drawn_loads() {
        let config = VelocityConfig::<f64>::paper_experiment();
        let (j, m) = (config.angular.inertia, config.linear.inertia);
        let load = |class, bound, r: f64, n, b: f64| Load {
            class,
            disturbance_bound: Some(bound),
            initial_error: r,
            initial_estimation_error: [0.0, 0.0],
            measurement_noise: n,
            inertia: Some(InertiaRange::frozen(b, 1.5 * b)),
        };
        let verdict = config
            .track_compatibility(
                &load(
                    DisturbanceClass::RateAndJumps {
                        rate: 0.5,
                        jump: 1.0,
                        dwell: 0.5,
                    },
                    3.0,
                    0.5,
                    0.02,
                    j,
                ),
                &load(
                    DisturbanceClass::RateAndJumps {
                        rate: 2.0,
                        jump: 5.0,
                        dwell: 0.5,
                    },
                    10.0,
                    0.3,
                    0.01,
                    m,
                ),
            )
            .unwrap();
        eprintln!("{verdict:?}");
        assert!(verdict.compatible);
    }
}

/// The paper's experimental tuning (Section 5) on the robot carrying 50 %
/// more mass and yaw inertia, with its sensors' noise (four times the RMS)
/// and the loads of `docs/certificates.md`: the figures it quotes.
#[test]
fn the_papers_robot_carrying_half_again() {
    use adrc::Load;
    let config = VelocityConfig::<f64>::paper_experiment();
    let (j, m) = (config.angular.inertia, config.linear.inertia);
    let load = |jump: f64, bound: f64, noise: f64, range| Load {
        class: DisturbanceClass::RateAndJumps {
            rate: 0.5 * jump,
            jump,
            dwell: 1.0,
        },
        disturbance_bound: Some(bound),
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: noise,
        inertia: range,
    };
    let (n_w, n_v) = (4.0 * 0.07_f64.to_radians(), 4.0 * 0.005);
    let mut rows = Vec::new();
    for (name, ang, lin) in [
        ("nominal", None, None),
        (
            "+50 %, frozen",
            Some(InertiaRange::frozen(j, 1.5 * j)),
            Some(InertiaRange::frozen(m, 1.5 * m)),
        ),
        (
            "+50 %, varying",
            Some(InertiaRange::varying(j, 1.5 * j)),
            Some(InertiaRange::varying(m, 1.5 * m)),
        ),
    ] {
        let v = config
            .track_compatibility(&load(1.0, 2.0, n_w, ang), &load(5.0, 10.0, n_v, lin))
            .unwrap();
        eprintln!(
            "{name:>15}: angular |e| ≤ {:.4} rad/s, |τ| ≤ {:.3} N·m; linear |e| ≤ {:.4} m/s, \
             |F| ≤ {:.2} N; track ≤ {:.4} of {:.4} N·m; compatible {}",
            v.angular.peak_error,
            v.angular.worst_input.unwrap(),
            v.linear.peak_error,
            v.linear.worst_input.unwrap(),
            v.worst_track_torque.unwrap(),
            1.25,
            v.compatible
        );
        rows.push(v);
    }
    // a heavier robot moves less per newton: its bounds grow, and the
    // varying-mass certificate is the more conservative
    assert!(rows[1].linear.peak_error > rows[0].linear.peak_error);
    assert!(rows[2].linear.peak_error >= rows[1].linear.peak_error);
    assert!(rows.iter().all(|v| v.compatible));
    let margins = config.linear.inertia_margins(config.period).unwrap();
    assert!(margins.sampled.contains(m, 1.5 * m));
}

/// In f32 the certificate is the f64 one of the f32 parameters, rounded up:
/// never below the f64 figure of the same configuration by more than the
/// f32 parameters' own rounding.
#[test]
fn f32_range_bounds_match_f64() {
    let c64 = VelocityConfig::<f64>::paper_experiment().linear;
    let c32 = VelocityConfig::<f32>::paper_experiment().linear;
    let q64 = query(DisturbanceClass::BoundedRate { rate: 1.0 });
    let q32 = SaturationQuery {
        class: DisturbanceClass::BoundedRate { rate: 1.0_f32 },
        disturbance_bound: Some(0.0),
        input_limit: 1e9,
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
    };
    let q64 = SaturationQuery {
        initial_error: 0.1,
        ..q64
    };
    let a = c64
        .range_compatibility(0.01, &q64, 0.01, &InertiaRange::frozen(7.7, 11.55))
        .unwrap();
    let b = c32
        .range_compatibility(0.01_f32, &q32, 0.01, &InertiaRange::frozen(7.7, 11.55))
        .unwrap();
    for (x, y) in [
        (a.peak_error, f64::from(b.peak_error)),
        (a.worst_input.unwrap(), f64::from(b.worst_input.unwrap())),
        (a.bounds.tracking, f64::from(b.bounds.tracking)),
    ] {
        assert!((x - y).abs() <= 1e-5 * x, "{x} vs {y}");
    }
}

/// A loop whose Schur form is too ill-conditioned to certify is refused as
/// such, naming the loop: it was reported as an inertia out of the range
/// `(0, 1e-8]`, the residual ratio passed off as an inertia, which the
/// tuner then returned as the whole request's error. Found by a scan of
/// bandwidth loops (forward Euler, `ω_c T = 0.3`, `ω_o = 4ω_c`, 100 Hz) over
/// ±20 % frozen ranges; the neighbouring inertias certify.
#[test]
fn an_ill_conditioned_loop_is_refused_as_such() {
    let (t, b) = (0.01, 912.0108393559096);
    let cfg = |b: f64| AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: 0.3 / t },
        observer: ObserverGains::Bandwidth { omega_o: 1.2 / t },
        discretization: Discretization::ForwardEuler,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    let query = SaturationQuery {
        class: DisturbanceClass::RateAndJumps {
            rate: 1.0,
            jump: 1.0,
            dwell: 0.5,
        },
        disturbance_bound: Some(1.0),
        input_limit: 1e6,
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
    };
    let range = |b: f64| InertiaRange::frozen(b / 1.2, b * 1.2);
    let e = cfg(b)
        .range_compatibility(t, &query, 0.01, &range(b))
        .unwrap_err();
    assert_eq!(e.parameter, "loop");
    assert!(
        matches!(e.kind, ErrorKind::IllConditioned { residual } if residual > 1e-8 && residual < 2e-8),
        "{e}"
    );
    assert!(e.to_string().contains("ill-conditioned"), "{e}");
    cfg(1.05 * b)
        .range_compatibility(t, &query, 0.01, &range(1.05 * b))
        .unwrap();
}

/// Loops whose fifteen signals spend the walk's shared budget in the
/// single-inertia certificate (a robot heavier than the controller's): the
/// rest of every signal was bounded from where the walk stood, up to 52×
/// the worst case. Such a piece is now also bounded by propagation and the
/// smaller bound taken: within 1 % of the running controller's worst case.
#[test]
fn a_piece_that_spends_its_budget_stays_tight() {
    let cases = [
        (
            88.609_910_283_673_93,
            1.011_254_883_083_72,
            5.390_128_980_059_126,
            Discretization::ForwardEuler,
            120.330_376_504_062_26,
        ),
        (
            60.778_051_689_387_15,
            3.841_549_552_147_946,
            3.300_536_856_642_276_4,
            Discretization::ForwardEuler,
            73.604_350_787_154_36,
        ),
        (
            71.243_081_119_268_37,
            3.250_314_562_134_185,
            5.064_364_075_712_698,
            Discretization::ZeroOrderHold,
            85.767_418_439_083_68,
        ),
    ];
    let t = 0.01;
    for (bc, wc, ratio, disc, b) in cases {
        let cfg = unguarded(bandwidth(bc, wc, wc * ratio, disc));
        let range = InertiaRange::nominal(b);
        let rate = DisturbanceClass::BoundedRate { rate: 1.0 };
        let var = DisturbanceClass::BoundedVariation { variation: 1.0 };
        let by_rate = cfg
            .range_compatibility(t, &query(rate), 0.0, &range)
            .unwrap();
        let by_var = cfg
            .range_compatibility(t, &query(var), 0.0, &range)
            .unwrap();
        let step = run(&cfg, t, 60_000, |_| b, |_| 1.0, |_| 0.0);
        let sum = |f: fn(&Sample) -> f64| t * step.iter().map(|s| f(s).abs()).sum::<f64>();
        let peak = |f: fn(&Sample) -> f64| step.iter().fold(0.0_f64, |m, s| m.max(f(s).abs()));
        for (what, reached, bound) in [
            ("rate |u + d|", sum(|s| s.0), by_rate.bounds.effort),
            ("rate |e|", sum(|s| s.1), by_rate.bounds.tracking),
            ("step |u + d|", peak(|s| s.0), by_var.bounds.effort),
            ("step |e|", peak(|s| s.1), by_var.bounds.tracking),
        ] {
            eprintln!("{bc:.2} on {b:.2}: {what} reached {reached:.6e}, bound {bound:.6e}");
            assert!(
                reached <= bound * (1.0 + 1e-9),
                "{what}: {reached} > {bound}"
            );
            assert!(bound <= 1.01 * reached, "{what}: {bound} ≫ {reached}");
        }
        // frozen pieces are never looser than the one piece of the range
        let jumps = DisturbanceClass::RateAndJumps {
            rate: 1.0,
            jump: 1.0,
            dwell: 0.5,
        };
        let (frozen, varying) = (
            InertiaRange::frozen(b, 1.1 * b),
            InertiaRange::varying(b, 1.1 * b),
        );
        let by = |r: &InertiaRange<f64>| {
            cfg.range_compatibility(t, &query(jumps), 0.01, r)
                .unwrap()
                .worst_input
                .unwrap()
        };
        let (f, v) = (by(&frozen), by(&varying));
        eprintln!("{bc:.2} on {b:.2}..: frozen {f:.6e}, varying {v:.6e}");
        assert!(f <= v, "frozen {f} looser than varying {v}");
    }
}

/// A range of many pieces: up to 16, its verdict is never looser than the
/// largest of its pieces certified one by one; beyond, never looser than
/// its 16 first sets of neighbouring pieces so certified, and tighter than
/// them in the worst input, whose worst case sits at one end. How close it
/// comes to its pieces one by one is printed (`cargo test --release --test
/// range -- --nocapture one_by_one`) and quoted in the certificates guide.
#[test]
fn a_range_is_never_looser_than_its_pieces_one_by_one() {
    let jumps = DisturbanceClass::RateAndJumps {
        rate: 2.0,
        jump: 5.0,
        dwell: 0.5,
    };
    let q = SaturationQuery {
        disturbance_bound: Some(10.0),
        initial_error: 0.1,
        ..query(jumps)
    };
    for (cfg, t, lo, hi) in cases() {
        for n in [5, 16, 64] {
            let range = InertiaRange {
                min: lo,
                max: hi,
                pieces: n,
            };
            let Ok(whole) = cfg.range_compatibility(t, &q, 0.01, &range) else {
                continue;
            };
            let at = |i: usize| lo * (hi / lo).powf(i as f64 / n as f64);
            // the largest worst input and peak error of the sets `i·step..`
            let one_by_one = |step: usize| {
                let (mut worst, mut peak) = (0.0_f64, 0.0_f64);
                for i in (0..n).step_by(step) {
                    let set = InertiaRange::varying(at(i), at(i + step));
                    let c = cfg.range_compatibility(t, &q, 0.01, &set).unwrap();
                    worst = worst.max(c.worst_input.unwrap());
                    peak = peak.max(c.peak_error);
                }
                (worst, peak)
            };
            let (worst, peak) = one_by_one(1);
            let (w, p) = (whole.worst_input.unwrap(), whole.peak_error);
            eprintln!(
                "{lo}..{hi} in {n}: input {w:.6e} against {worst:.6e} ({:.5}), \
                 error {p:.6e} against {peak:.6e} ({:.5})",
                w / worst,
                p / peak
            );
            let (sets_w, sets_p) = if n > 16 {
                one_by_one(n / 16)
            } else {
                (worst, peak)
            };
            assert!(w <= sets_w * (1.0 + 1e-9), "{w} looser than {sets_w}");
            assert!(p <= sets_p * (1.0 + 1e-9), "{p} looser than {sets_p}");
            if n > 16 {
                // the sets that hold the worst input were refined
                assert!(w < sets_w, "{w} not below the 16 sets' {sets_w}");
            }
        }
    }
}

/// How loose the single-inertia certificate is, over a random family: a
/// controller built for `b_c` on a robot of inertia `b` (0.7 to 1.4 times
/// `b_c`), bandwidths `ω_c` 1-20 rad/s, `ω_o/ω_c` 2-6, 100 and 50 Hz, both
/// discretizations. Each bound against the worst case on the running
/// controller (a rate-limited disturbance: `T·Σ|h|` of the step response;
/// a bounded variation: its peak; noise: `Σ|h|` of the input's impulse
/// response), never below it, within 1 % of it; the medians and worst
/// ratios are printed (`cargo test --release --test range -- --nocapture
/// looseness`) and quoted in the certificates guide.
#[test]
fn looseness_over_a_random_family() {
    let mut s = 0x5851_f42d_4c95_7f2d_u64;
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let names = [
        "rate |u + d|",
        "rate |e|",
        "step |u + d|",
        "step |e|",
        "noise |u|",
    ];
    let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut loops = 0;
    while loops < 40 {
        let bc = 0.5 * (5.3 * uniform()).exp();
        let wc = 1.0 + 19.0 * uniform();
        let ratio = 2.0 + 4.0 * uniform();
        let t = if uniform() < 0.5 { 0.01 } else { 0.02 };
        let disc = if uniform() < 0.5 {
            Discretization::ZeroOrderHold
        } else {
            Discretization::ForwardEuler
        };
        let b = bc * (0.7 + 0.7 * uniform());
        let cfg = unguarded(bandwidth(bc, wc, wc * ratio, disc));
        let range = InertiaRange::nominal(b);
        let rate = DisturbanceClass::BoundedRate { rate: 1.0 };
        let var = DisturbanceClass::BoundedVariation { variation: 1.0 };
        let (Ok(by_rate), Ok(by_var), Ok(by_noise)) = (
            cfg.range_compatibility(t, &query(rate), 0.0, &range),
            cfg.range_compatibility(t, &query(var), 0.0, &range),
            cfg.range_compatibility(t, &query(var), 1.0, &range),
        ) else {
            continue;
        };
        let steps = 60_000;
        let step = run(&cfg, t, steps, |_| b, |_| 1.0, |_| 0.0);
        let imp = run(
            &cfg,
            t,
            steps,
            |_| b,
            |_| 0.0,
            |k| f64::from(u8::from(k == 0)),
        );
        // only loops that have decayed within the run: their sums are whole
        let peak = step.iter().fold(0.0_f64, |m, x| m.max(x.0.abs()));
        if step[steps - 1].0.abs() > 1e-12 * peak {
            continue;
        }
        let sum = |v: &[Sample], f: fn(&Sample) -> f64| v.iter().map(|x| f(x).abs()).sum::<f64>();
        let top =
            |v: &[Sample], f: fn(&Sample) -> f64| v.iter().fold(0.0_f64, |m, x| m.max(f(x).abs()));
        let pairs = [
            (t * sum(&step, |x| x.0), by_rate.bounds.effort),
            (t * sum(&step, |x| x.1), by_rate.bounds.tracking),
            (top(&step, |x| x.0), by_var.bounds.effort),
            (top(&step, |x| x.1), by_var.bounds.tracking),
            (
                sum(&imp, |x| x.0),
                by_noise.worst_input.unwrap() - by_var.worst_input.unwrap(),
            ),
        ];
        for (i, (reached, bound)) in pairs.into_iter().enumerate() {
            assert!(
                reached <= bound * (1.0 + 1e-9),
                "{}: {reached} > {bound} for {cfg:?} on {b}",
                names[i]
            );
            assert!(
                bound <= 1.01 * reached,
                "{}: {bound} ≫ {reached} for {cfg:?} on {b}",
                names[i]
            );
            ratios[i].push(bound / reached);
        }
        loops += 1;
    }
    for (name, mut r) in names.iter().zip(ratios) {
        r.sort_by(f64::total_cmp);
        println!(
            "{name}: bound / worst case − 1: median {:.1e}, worst {:.1e} over {} loops",
            r[r.len() / 2] - 1.0,
            r[r.len() - 1] - 1.0,
            r.len()
        );
    }
}
