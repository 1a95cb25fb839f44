//! Proof by test: disturbances drawn from each class drive the running
//! controller on the saturated plant, and nothing the simulation shows may
//! exceed what the sampled loop's certificate claims. A single violation is
//! a bug in the certificate, not noise: the only slack allowed is rounding.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, DisturbanceClass, ObserverGains, PiGains,
    PlantConfig, SaturatedScalarPlant, SaturationQuery, VelocityConfig,
};
use proptest::prelude::*;

/// A disturbance: sines (rate-limited part, zero at t = 0), a ramp, and
/// steps.
#[derive(Debug, Clone)]
struct Disturbance {
    sines: Vec<(f64, f64, f64)>, // amplitude, frequency, phase
    slope: f64,
    steps: Vec<(f64, f64)>, // time, height
}

impl Disturbance {
    fn at(&self, t: f64) -> f64 {
        let smooth: f64 = self
            .sines
            .iter()
            .map(|&(a, w, p)| a * ((w * t + p).sin() - p.sin()))
            .sum();
        let steps: f64 = self
            .steps
            .iter()
            .filter(|&&(s, _)| t >= s)
            .map(|&(_, h)| h)
            .sum();
        smooth + self.slope * t + steps
    }

    /// Bound on `|D⁺d|` of the continuous part.
    fn rate(&self) -> f64 {
        self.sines.iter().map(|&(a, w, _)| a.abs() * w).sum::<f64>() + self.slope.abs()
    }

    /// Bound on `sup|d|` over `[0, horizon]`.
    fn magnitude(&self, horizon: f64) -> f64 {
        self.sines
            .iter()
            .map(|&(a, _, _)| 2.0 * a.abs())
            .sum::<f64>()
            + self.slope.abs() * horizon
            + self.steps.iter().map(|&(_, h)| h.abs()).sum::<f64>()
    }
}

/// Sines scaled so that their rates add up to `rate`.
fn sines(rate: f64) -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    prop::collection::vec((0.1..1.0_f64, 0.2..40.0_f64, 0.0..6.3_f64), 1..4).prop_map(move |v| {
        let total: f64 = v.iter().map(|&(a, w, _)| a * w).sum();
        v.into_iter()
            .map(|(a, w, p)| (a * rate / total, w, p))
            .collect()
    })
}

fn bounded_rate(rate: f64) -> impl Strategy<Value = Disturbance> {
    (sines(1.0), 0.0..1.0_f64, any::<bool>()).prop_map(move |(s, share, sign)| {
        let slope = if sign { share * rate } else { -share * rate };
        let s = s
            .into_iter()
            .map(|(a, w, p)| (a * (1.0 - share) * rate, w, p))
            .collect();
        Disturbance {
            sines: s,
            slope,
            steps: vec![],
        }
    })
}

fn bounded_variation(variation: f64) -> impl Strategy<Value = Disturbance> {
    prop::collection::vec((0.0..4.0_f64, -1.0..1.0_f64), 1..6).prop_map(move |v| {
        let total: f64 = v.iter().map(|&(_, h)| h.abs()).sum::<f64>().max(1e-9);
        let steps = v
            .into_iter()
            .map(|(t, h)| (t, h / total * variation))
            .collect();
        Disturbance {
            sines: vec![],
            slope: 0.0,
            steps,
        }
    })
}

fn rate_and_jumps(rate: f64, jump: f64, dwell: f64) -> impl Strategy<Value = Disturbance> {
    (
        sines(rate),
        0.0..1.0_f64,
        prop::collection::vec((0.0..1.0_f64, -1.0..1.0_f64), 1..8),
    )
        .prop_map(move |(s, first, jumps)| {
            let mut t = first * dwell;
            let mut steps = vec![];
            for (gap, h) in jumps {
                steps.push((t, h * jump));
                t += dwell * (1.0 + gap);
            }
            Disturbance {
                sines: s,
                slope: 0.0,
                steps,
            }
        })
}

/// Channels to certify: the paper's robot (angular, forward Euler, 100 Hz)
/// and a bandwidth tuning with an exact observer at 200 Hz.
/// Each with its sample period (s).
fn channels() -> [(AdrcConfig<f64>, f64); 2] {
    let robot = VelocityConfig::<f64>::paper_experiment().angular;
    let tuned = AdrcConfig {
        inertia: 0.2,
        controller: PiGains::Bandwidth { omega_c: 4.0 },
        observer: ObserverGains::Bandwidth { omega_o: 40.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    [(robot, 0.01), (tuned, 0.005)]
}

/// Largest values seen: `(|e|, |d̄ − x̂₂|, |u + d̄|, saturated samples)`.
fn simulate(
    (cfg, period): &(AdrcConfig<f64>, f64),
    d: &Disturbance,
    e0: f64,
    limit: Option<f64>,
    horizon: f64,
) -> (f64, f64, f64, usize) {
    let (period, b) = (*period, cfg.inertia);
    let mut channel = Adrc::new(cfg, period).unwrap();
    let r = 0.5;
    let y0 = r - e0;
    // the observer starts on the output, the disturbance zero before t = 0
    channel.reset(y0, 0.0).unwrap();
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: b,
            input_limit: limit,
            panels: 8,
        },
        y0,
    )
    .unwrap();
    let (mut e, mut est, mut eff, mut sat) = (0.0_f64, 0.0_f64, 0.0_f64, 0);
    let steps = (horizon / period) as usize;
    for k in 0..steps {
        let t = period * k as f64;
        let out = channel.step(r, plant.output());
        let step = plant.advance(out.applied, t, period, |s| d.at(s));
        e = e.max(out.error.abs());
        est = est.max((step.mean_disturbance - out.disturbance).abs());
        eff = eff.max((out.applied + step.mean_disturbance).abs());
        if step.applied != out.applied {
            sat += 1;
        }
    }
    (e, est, eff, sat)
}

/// `got ≤ bound`, up to rounding.
fn within(got: f64, bound: f64) -> bool {
    got <= bound * (1.0 + 1e-9) + 1e-12
}

fn check_class(
    cfg: &(AdrcConfig<f64>, f64),
    class: DisturbanceClass<f64>,
    d: &Disturbance,
) -> Result<(), TestCaseError> {
    let bounds = cfg
        .0
        .sampled_loop(cfg.1)
        .unwrap()
        .ultimate_bounds(&class)
        .unwrap();
    let (e, est, eff, _) = simulate(cfg, d, 0.0, None, 8.0);
    prop_assert!(within(e, bounds.tracking), "|e| {e} > {}", bounds.tracking);
    prop_assert!(
        within(est, bounds.estimation),
        "|x̃₂| {est} > {}",
        bounds.estimation
    );
    prop_assert!(
        within(eff, bounds.effort),
        "|u + d| {eff} > {}",
        bounds.effort
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn bounded_rate_never_exceeds_its_certificate(d in bounded_rate(2.0), which in 0usize..2) {
        prop_assert!(d.rate() <= 2.0 * (1.0 + 1e-12));
        check_class(&channels()[which], DisturbanceClass::BoundedRate { rate: 2.0 }, &d)?;
    }

    #[test]
    fn bounded_variation_never_exceeds_its_certificate(d in bounded_variation(1.5), which in 0usize..2) {
        check_class(&channels()[which], DisturbanceClass::BoundedVariation { variation: 1.5 }, &d)?;
    }

    #[test]
    fn rate_and_jumps_never_exceeds_its_certificate(d in rate_and_jumps(1.0, 0.8, 0.7), which in 0usize..2) {
        let class = DisturbanceClass::RateAndJumps { rate: 1.0, jump: 0.8, dwell: 0.7 };
        check_class(&channels()[which], class, &d)?;
    }

    /// When the certificate says compatible, no sample saturates, and the
    /// input and error stay within what it claims, initial error included.
    #[test]
    fn compatible_means_no_saturation(
        d in rate_and_jumps(1.0, 0.8, 0.7),
        e0 in -0.3..0.3_f64,
        which in 0usize..2,
    ) {
        let cfg = channels()[which];
        let class = DisturbanceClass::RateAndJumps { rate: 1.0, jump: 0.8, dwell: 0.7 };
        let horizon = 8.0;
        let magnitude = d.magnitude(horizon);
        let sampled = cfg.0.sampled_loop(cfg.1).unwrap();
        let probe = SaturationQuery {
            class,
            disturbance_bound: Some(magnitude),
            input_limit: 1e9,
            initial_error: 0.3,
            initial_estimation_error: [0.0, 0.0],
        };
        let worst = sampled.compatibility(&probe).unwrap().worst_input.unwrap();
        // an actuator just strong enough: the certificate must say yes ...
        let limit = worst * 1.001;
        let verdict = sampled.compatibility(&SaturationQuery { input_limit: limit, ..probe }).unwrap();
        prop_assert!(verdict.compatible);
        prop_assert!(verdict.max_initial_error.unwrap() >= 0.3);
        // ... and the plant with that actuator must never saturate
        let (e, _, _, saturated) = simulate(&cfg, &d, e0, Some(limit), horizon);
        prop_assert_eq!(saturated, 0);
        prop_assert!(within(e, verdict.peak_error), "|e| {e} > {}", verdict.peak_error);
    }
}

/// The certificate is not vacuous: a disturbance built from the sampled
/// impulse response reaches the bounded-variation bound on `|x̃₂|` at once
/// (a step of the full variation at t = 0 is seen whole by the observer).
#[test]
fn the_variation_bound_is_reached() {
    for cfg in channels() {
        let bounds = cfg
            .0
            .sampled_loop(cfg.1)
            .unwrap()
            .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 1.0 })
            .unwrap();
        let d = Disturbance {
            sines: vec![],
            slope: 0.0,
            steps: vec![(0.0, 1.0)],
        };
        let (_, est, _, _) = simulate(&cfg, &d, 0.0, None, 2.0);
        assert!(
            within(est, bounds.estimation) && est > 0.999 * bounds.estimation,
            "{est} vs {}",
            bounds.estimation
        );
    }
}

/// The certificates in f32 agree with f64 to the precision f32 allows.
#[test]
fn certificates_work_in_f32() {
    let d2 = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: core::f64::consts::PI,
    };
    let d2_32 = DisturbanceClass::RateAndJumps {
        rate: 10.0_f32,
        jump: 1.0,
        dwell: core::f32::consts::PI,
    };
    for (b, kp, ki, l, eta) in [
        (0.2, 82.0, 800.0, 10_500.0, 1e6),
        (0.2, 0.85, 0.1, 71.34, 254.47),
    ] {
        let c64 = adrc::ClosedLoop::new(b, kp, ki, l, eta)
            .unwrap()
            .ultimate_bounds(&d2)
            .unwrap();
        let c32 = adrc::ClosedLoop::new(b as f32, kp as f32, ki as f32, l as f32, eta as f32)
            .unwrap()
            .ultimate_bounds(&d2_32)
            .unwrap();
        for (x, y) in [
            (c64.estimation, c32.estimation),
            (c64.tracking, c32.tracking),
            (c64.effort, c32.effort),
        ] {
            assert!((x - f64::from(y)).abs() <= 2e-3 * x, "{x} vs {y}");
        }
    }
    let mut cfg = VelocityConfig::<f32>::paper_experiment().angular;
    cfg.discretization = Discretization::ZeroOrderHold;
    let s32 = cfg.sampled_loop(0.01).unwrap();
    assert!(s32.spectral_radius() < 1.0);
    let b32 = s32
        .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 1.0 })
        .unwrap();
    let mut cfg64 = VelocityConfig::<f64>::paper_experiment().angular;
    cfg64.discretization = Discretization::ZeroOrderHold;
    let b64 = cfg64
        .sampled_loop(0.01)
        .unwrap()
        .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 1.0 })
        .unwrap();
    assert!((f64::from(b32.tracking) - b64.tracking).abs() <= 1e-3 * b64.tracking);
}

#[test]
fn bad_classes_and_queries_are_refused() {
    let lp = adrc::ClosedLoop::new(0.2, 0.85, 0.1, 71.34, 254.47).unwrap();
    for (class, parameter) in [
        (DisturbanceClass::BoundedRate { rate: -1.0 }, "rate"),
        (
            DisturbanceClass::BoundedVariation {
                variation: f64::NAN,
            },
            "variation",
        ),
        (
            DisturbanceClass::RateAndJumps {
                rate: 1.0,
                jump: 1.0,
                dwell: 0.0,
            },
            "dwell",
        ),
    ] {
        assert_eq!(lp.ultimate_bounds(&class).unwrap_err().parameter, parameter);
    }
    let query = SaturationQuery {
        class: DisturbanceClass::BoundedRate { rate: 1.0 },
        disturbance_bound: Some(1.0),
        input_limit: 0.0,
        initial_error: 0.0,
        initial_estimation_error: [0.0, 0.0],
    };
    assert_eq!(
        lp.compatibility(&query).unwrap_err().parameter,
        "input_limit"
    );
    let query = SaturationQuery {
        input_limit: 5.0,
        initial_error: -1.0,
        ..query
    };
    assert_eq!(
        lp.compatibility(&query).unwrap_err().parameter,
        "initial_error"
    );
    // gains that are not Hurwitz cannot be analysed
    let err = adrc::ClosedLoop::new(0.2, 0.85, 0.0, 71.34, 254.47).unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("ki", adrc::ErrorKind::NotHurwitz)
    );
    // a dwell within one sample period is refused by the sampled loop
    let sampled = VelocityConfig::<f64>::paper_experiment()
        .angular
        .sampled_loop(0.01)
        .unwrap();
    let class = DisturbanceClass::RateAndJumps {
        rate: 1.0,
        jump: 1.0,
        dwell: 0.005,
    };
    assert_eq!(
        sampled.ultimate_bounds(&class).unwrap_err().parameter,
        "dwell"
    );
}

#[test]
fn an_unstable_sampled_loop_is_reported_and_refused() {
    let mut cfg = VelocityConfig::<f64>::paper_experiment().angular;
    cfg.controller = PiGains::Explicit { kp: 100.0, ki: 1.0 }; // T·kP/J = 5
                                                               // the continuous loop is fine ...
    assert!(cfg.closed_loop().unwrap().spectrum().is_hurwitz());
    // ... the loop at 100 Hz is not: reported, refused by the bounds and by
    // the controller itself
    let sampled = cfg.sampled_loop(0.01).unwrap();
    assert!(sampled.spectral_radius() > 1.0);
    let err = sampled
        .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1.0 })
        .unwrap_err();
    assert!(
        matches!(err.kind, adrc::ErrorKind::UnstableDiscretization { spectral_radius } if spectral_radius > 1.0)
    );
    let err = Adrc::new(&cfg, 0.01).unwrap_err();
    assert_eq!(err.parameter, "kp");
    assert!(matches!(
        err.kind,
        adrc::ErrorKind::TooFastForPeriod { value, max, period }
            if value == 100.0 && period == 0.01 && max < 100.0
    ));
}

fn slow_loop<T: nalgebra::RealField + Copy>(omega_c: T) -> AdrcConfig<T> {
    AdrcConfig {
        inertia: T::one(),
        controller: PiGains::Bandwidth { omega_c },
        observer: ObserverGains::Bandwidth {
            omega_o: nalgebra::convert(10.0),
        },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    }
}

/// Every certificate of `cfg` at `t`: the kinds of their refusals, or the
/// tracking bound.
fn slow_certificates<T: nalgebra::RealField + Copy>(
    cfg: &AdrcConfig<T>,
    t: T,
) -> Vec<Result<f64, adrc::ErrorKind>> {
    let one = T::one();
    let class = DisturbanceClass::BoundedVariation { variation: one };
    let query = SaturationQuery {
        class,
        disturbance_bound: Some(one),
        input_limit: nalgebra::convert(1e9),
        initial_error: one,
        initial_estimation_error: [T::zero(), T::zero()],
    };
    let sampled = cfg.sampled_loop(t).unwrap();
    let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap();
    let initial = nalgebra::Vector4::new(T::zero(), one, T::zero(), T::zero());
    let range = adrc::InertiaRange::nominal(cfg.inertia);
    vec![
        sampled.ultimate_bounds(&class).map(|b| f(b.tracking)),
        sampled.peak(adrc::Quantity::TrackingError, &initial).map(f),
        sampled.compatibility(&query).map(|c| f(c.peak_error)),
        cfg.noise_gains(t).map(|g| f(g.error)),
        cfg.range_compatibility(t, &query, T::zero(), &range)
            .map(|c| f(c.peak_error)),
    ]
    .into_iter()
    .map(|r| r.map_err(|e| e.kind))
    .collect()
}

/// A loop whose slowest mode decays by about 1e-8 per sample (`ω_c T`):
/// certified in f64, refused in f32, whose controller moves its states by
/// up to about 1.2e-7 of their size per sample in rounding alone (an
/// integral's increment below half an ulp of it is lost).
#[test]
fn a_loop_f32_cannot_realise_is_refused_in_f32_only() {
    let cfg32 = slow_loop(1e-6_f32);
    let decay = 1.0 - f64::from(cfg32.sampled_loop(0.01).unwrap().spectral_radius());
    assert!(decay < 1e-7, "{decay}");
    for r in slow_certificates(&cfg32, 0.01_f32) {
        match r {
            Err(adrc::ErrorKind::BeyondPrecision { decay, min_decay }) => {
                assert!(decay > 0.0 && decay < 2e-8 && decay < min_decay, "{decay}");
                assert!(min_decay == 4.0 * f64::from(f32::EPSILON));
            }
            other => panic!("f32: {other:?}"),
        }
    }
    let message = cfg32.noise_gains(0.01).unwrap_err().to_string();
    assert!(
        message.contains("per sample, below the 4.768e-7"),
        "{message}"
    );
    assert!(message.contains("run the controller in f64"), "{message}");
    for r in slow_certificates(&slow_loop(1e-6_f64), 0.01_f64) {
        assert!(r.is_ok_and(f64::is_finite), "f64: {r:?}");
    }
    // a hundred and a thousand times faster (1e-6 and 1e-5 per sample,
    // eight and eighty times the least decay): accepted in f32, and as in
    // f64
    for wc in [1e-4, 1e-3] {
        let b32 = slow_certificates(&slow_loop(wc as f32), 0.01_f32);
        let b64 = slow_certificates(&slow_loop(f64::from(wc as f32)), 0.01);
        for (x, y) in b32.into_iter().zip(b64) {
            let (x, y) = (x.unwrap(), y.unwrap());
            assert!((x - y).abs() <= 1e-5 * y, "{wc}: {x} against {y}");
        }
    }
}
