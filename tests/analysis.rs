//! Certificates (Section 3) against independent computations and against
//! the controller itself. The references use nalgebra's std-only matrix
//! exponential and complex functions.
#![cfg(feature = "std")]

mod common;

use adrc::{
    spectrum, AdrcConfig, Channel, ClosedLoop, Discretization, DisturbanceClass, ErrorKind,
    ObserverGains, PiGains, PlantConfig, Quantity, SaturatedScalarPlant, SaturationQuery,
    VelocityConfig,
};
use nalgebra::{Complex, Matrix4, Vector4};

type C = Complex<f64>;

/// Impulse responses from the transfer functions, derived by hand and
/// independently of `Φ`: with `D_o = s² + l s + η/b`, `D_c = s² + (kP/b)s +
/// kI/b`, `x̃₂ = (s + l)/D_o`, `e = −s(s + l)/(b D_c D_o)`,
/// `u + d = s²(s + l)/(D_c D_o)`. Distinct poles only.
struct Reference {
    poles: Vec<C>,
    residues: Vec<C>,
}

fn quadratic_roots(p: f64, q: f64) -> [C; 2] {
    // s² + p s + q
    let disc = C::new(p * p / 4.0 - q, 0.0).sqrt();
    [C::new(-p / 2.0, 0.0) + disc, C::new(-p / 2.0, 0.0) - disc]
}

impl Reference {
    fn new(numerator: impl Fn(C) -> C, poles: Vec<C>) -> Self {
        let residues = (0..poles.len())
            .map(|i| {
                let mut den = C::new(1.0, 0.0);
                for j in 0..poles.len() {
                    if j != i {
                        den *= poles[i] - poles[j];
                    }
                }
                numerator(poles[i]) / den
            })
            .collect();
        Self { poles, residues }
    }

    fn h(&self, t: f64) -> f64 {
        self.poles
            .iter()
            .zip(&self.residues)
            .map(|(p, r)| (r * (p * t).exp()).re)
            .sum()
    }

    /// Antiderivative vanishing at infinity.
    fn int(&self, t: f64) -> f64 {
        self.poles
            .iter()
            .zip(&self.residues)
            .map(|(p, r)| (r * (p * t).exp() / p).re)
            .sum()
    }

    fn rates(&self) -> (f64, f64) {
        let re: Vec<f64> = self.poles.iter().map(|p| -p.re).collect();
        (
            re.iter().copied().fold(f64::MAX, f64::min),
            re.iter().copied().fold(0.0, f64::max),
        )
    }

    /// Dense logarithmic samples: 400 per decade.
    fn grid(&self) -> Vec<f64> {
        let (slow, fast) = self.rates();
        let (t0, t1) = (1e-4 / fast, 60.0 / slow);
        let n = (400.0 * (t1 / t0).log10()) as usize;
        let mut g = vec![0.0];
        g.extend((0..=n).map(|i| t0 * (t1 / t0).powf(i as f64 / n as f64)));
        g
    }

    /// `(∫|h|, sup|h|)` with zeros and maxima refined by bisection.
    fn norms(&self) -> (f64, f64) {
        let g = self.grid();
        let mut zeros = vec![0.0];
        let mut sup = self.h(0.0).abs();
        for w in g.windows(2) {
            let (a, b) = (w[0], w[1]);
            if self.h(a).signum() != self.h(b).signum() && self.h(a) != 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if self.h(mid).signum() == self.h(lo).signum() {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                zeros.push(0.5 * (lo + hi));
            }
            sup = sup.max(self.h(b).abs());
        }
        // refine the largest sample by golden-section search around it
        let k = (1..g.len() - 1).max_by(|&i, &j| self.h(g[i]).abs().total_cmp(&self.h(g[j]).abs()));
        if let Some(k) = k {
            let (mut a, mut b) = (g[k - 1], g[k + 1]);
            for _ in 0..200 {
                let m1 = a + 0.382 * (b - a);
                let m2 = a + 0.618 * (b - a);
                if self.h(m1).abs() < self.h(m2).abs() {
                    a = m1;
                } else {
                    b = m2;
                }
            }
            sup = sup.max(self.h(0.5 * (a + b)).abs());
        }
        let mut l1 = 0.0;
        for w in zeros.windows(2) {
            l1 += (self.int(w[1]) - self.int(w[0])).abs();
        }
        l1 += self.int(*zeros.last().unwrap()).abs();
        (l1, sup)
    }

    /// `Σ_k max over [kτ, (k+1)τ) of |h|`, from dense samples (a lower
    /// estimate of the exact value).
    fn windows(&self, tau: f64) -> f64 {
        let (slow, fast) = self.rates();
        let end = 60.0 / slow;
        let per = ((tau * fast * 20.0) as usize).clamp(2000, 200_000);
        let mut sum = 0.0;
        let mut k = 0.0;
        while k * tau < end {
            let mut m = 0.0_f64;
            for i in 0..=per {
                m = m.max(self.h(k * tau + tau * i as f64 / per as f64).abs());
            }
            // the start of a window also needs the fast part resolved
            for i in 1..400 {
                m = m.max(self.h(k * tau + tau * 1e-6 * (1.02_f64).powi(i)).abs());
            }
            sum += m;
            k += 1.0;
        }
        sum
    }
}

struct Gains {
    b: f64,
    kp: f64,
    ki: f64,
    l: f64,
    eta: f64,
}

fn references(g: &Gains) -> [Reference; 3] {
    let obs = quadratic_roots(g.l, g.eta / g.b);
    let ctrl = quadratic_roots(g.kp / g.b, g.ki / g.b);
    let all = vec![ctrl[0], ctrl[1], obs[0], obs[1]];
    let (b, l) = (g.b, g.l);
    [
        Reference::new(move |s| s + l, obs.to_vec()),
        Reference::new(move |s| -s * (s + l) / b, all.clone()),
        Reference::new(move |s| s * s * (s + l), all),
    ]
}

/// Distinct-pole tunings: the paper's Section 4.1 (stiff observer, −500 and
/// −10⁴), its robot's linear channel (slow: −0.008 rad/s), and one with an
/// oscillating controller pair.
fn distinct_cases() -> Vec<(&'static str, Gains)> {
    vec![
        (
            "4.1 D1",
            Gains {
                b: 0.2,
                kp: 4.2,
                ki: 4.0,
                l: 10_500.0,
                eta: 1e6,
            },
        ),
        (
            "4.1 D2",
            Gains {
                b: 0.2,
                kp: 82.0,
                ki: 800.0,
                l: 10_500.0,
                eta: 1e6,
            },
        ),
        (
            "4.1 A3,1",
            Gains {
                b: 0.2,
                kp: 4.2,
                ki: 4.0,
                l: 10_000.0,
                eta: 600.0,
            },
        ),
        (
            "robot linear",
            Gains {
                b: 7.7,
                kp: 30.09,
                ki: 0.24,
                l: 71.34,
                eta: 254.47,
            },
        ),
        (
            "oscillating",
            Gains {
                b: 0.2,
                kp: 0.2,
                ki: 5.0,
                l: 20.0,
                eta: 12.0,
            },
        ),
    ]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn bounds_match_an_independent_computation() {
    for (name, g) in distinct_cases() {
        let lp = ClosedLoop::new(g.b, g.kp, g.ki, g.l, g.eta).unwrap();
        let [x2, e, u] = references(&g).map(|r| r.norms());
        let rate = lp
            .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1.0 })
            .unwrap();
        let var = lp
            .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 1.0 })
            .unwrap();
        for (what, got, want) in [
            ("∫|x̃₂|", rate.estimation, x2.0),
            ("∫|e|", rate.tracking, e.0),
            ("∫|u+d|", rate.effort, u.0),
            ("sup|x̃₂|", var.estimation, x2.1),
            ("sup|e|", var.tracking, e.1),
            ("sup|u+d|", var.effort, u.1),
        ] {
            assert!(
                rel(got, want) < 1e-6,
                "{name} {what}: crate {got:e}, reference {want:e}"
            );
            // an upper bound may not fall below the truth beyond rounding
            assert!(
                got >= want * (1.0 - 1e-9),
                "{name} {what}: {got:e} < {want:e}"
            );
        }
    }
}

#[test]
fn dwell_windows_bound_the_jump_response() {
    for (name, g) in distinct_cases().into_iter().take(2) {
        let lp = ClosedLoop::new(g.b, g.kp, g.ki, g.l, g.eta).unwrap();
        let tau = std::f64::consts::PI;
        let class = DisturbanceClass::RateAndJumps {
            rate: 0.0,
            jump: 1.0,
            dwell: tau,
        };
        let got = lp.ultimate_bounds(&class).unwrap();
        let [x2, e, _] = references(&g).map(|r| r.windows(tau));
        for (what, got, want) in [("x̃₂", got.estimation, x2), ("e", got.tracking, e)] {
            assert!(
                got >= want * (1.0 - 1e-9),
                "{name} {what}: {got:e} < {want:e}"
            );
            assert!(
                rel(got, want) < 1e-4,
                "{name} {what}: crate {got:e}, reference {want:e}"
            );
        }
    }
}

/// Repeated and coinciding poles, where residues do not exist: against
/// `c e^{Φt} B` from nalgebra's matrix exponential, integrated with
/// Simpson's rule between located zeros.
#[test]
fn bounds_with_repeated_and_coinciding_poles() {
    for (name, omega_c, omega_o) in [
        ("double poles", 2.0_f64, 20.0_f64),
        ("all four at −5", 5.0, 5.0),
    ] {
        let b = 0.2;
        let (kp, ki, l, eta) = (
            2.0 * b * omega_c,
            b * omega_c * omega_c,
            2.0 * omega_o,
            b * omega_o * omega_o,
        );
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        let phi = lp.phi();
        let got = lp
            .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1.0 })
            .unwrap();
        for (row, value) in [
            (
                nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0),
                got.estimation,
            ),
            (nalgebra::RowVector4::new(0.0, 1.0, 0.0, 0.0), got.tracking),
            (nalgebra::RowVector4::new(ki, kp, 0.0, 1.0), got.effort),
        ] {
            let end = 60.0 / omega_c.min(omega_o);
            let n = 200_000;
            let dt = end / n as f64;
            // e^{Φ dt} once, then exact propagation of e^{Φt}B
            let step = (phi * dt).exp();
            let mut v = lp.input();
            let mut samples = Vec::with_capacity(n + 1);
            for _ in 0..=n {
                samples.push((row * v)[0].abs());
                v = step * v;
            }
            let sum: f64 = samples
                .chunks_exact(2)
                .zip(samples[2..].iter().step_by(2))
                .map(|(w, z)| dt / 3.0 * (w[0] + 4.0 * w[1] + z))
                .sum();
            assert!(
                rel(value, sum) < 1e-6,
                "{name}: crate {value:e}, reference {sum:e}"
            );
        }
    }
}

#[test]
fn spectrum_from_blocks_matches_schur() {
    for (name, g) in distinct_cases() {
        let lp = ClosedLoop::new(g.b, g.kp, g.ki, g.l, g.eta).unwrap();
        let blocks = lp.spectrum();
        let schur = spectrum(&lp.phi()).unwrap();
        let mut a: Vec<_> = blocks.eigenvalues.iter().copied().collect();
        let mut b: Vec<_> = schur.eigenvalues.iter().copied().collect();
        let key = |z: &C| (z.re, z.im);
        a.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        b.sort_by(|x, y| key(x).partial_cmp(&key(y)).unwrap());
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).norm() <= 1e-9 * x.norm().max(1.0),
                "{name}: {x} vs {y}"
            );
        }
        assert!(blocks.is_hurwitz() && schur.is_hurwitz());
        assert!(rel(blocks.decay_rate, schur.decay_rate) < 1e-6, "{name}");
    }
    // a matrix that is not Hurwitz is reported as such
    let unstable = Matrix4::from_diagonal(&Vector4::new(-1.0_f64, -2.0, 0.5, -3.0));
    let s = spectrum(&unstable).unwrap();
    assert!(!s.is_hurwitz() && (s.decay_rate + 0.5).abs() < 1e-12);
    assert!(spectrum(&Matrix4::from_element(f64::NAN)).is_none());
}

/// The paper's Section 4.1: `λmax` of each observer, and whether each
/// stated tuning meets the target ultimate bound 0.01.
#[test]
fn section_4_1_cases() {
    let b = 0.2;
    for (l, eta, lambda) in [
        (10_000.0, 600.0, 0.300_009),
        (10_010.0, 20_000.0, 10.0),
        (15_000.0, 1e7, 5_000.0),
        (10_500.0, 1e6, 500.0),
    ] {
        let lp = ClosedLoop::new(b, 4.2, 4.0, l, eta).unwrap();
        assert!(
            rel(lp.observer_decay_rate(), lambda) < 1e-5,
            "{l}: {}",
            lp.observer_decay_rate()
        );
    }
    // D1 = sin(10t) + t: |D⁺d| ≤ 11, kP = 4.2, kI = 4 → meets 0.01
    let d1 = ClosedLoop::new(b, 4.2, 4.0, 10_500.0, 1e6).unwrap();
    let bound = d1
        .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 11.0 })
        .unwrap();
    assert!(
        bound.tracking < 0.01 && bound.tracking > 0.0098,
        "{}",
        bound.tracking
    );
    // D2 = sin(10t) + pulse(t): rate 10 and unit jumps π apart (height 1,
    // half duty: our reading), kP = 82, kI = 800 → meets 0.01
    let d2 = ClosedLoop::new(b, 82.0, 800.0, 10_500.0, 1e6).unwrap();
    let class = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: std::f64::consts::PI,
    };
    let bound = d2.ultimate_bounds(&class).unwrap();
    assert!(bound.tracking < 0.005, "{}", bound.tracking);
    // read as the paper states it (an L1 class with M̄ = 10) the same
    // tuning would not be certified: the pulses' jumps are not rate
    // limited and the sine's rate is not integrable, so neither single
    // class of Assumption 2.3 contains D2
    let as_l1 = d2
        .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 10.0 })
        .unwrap();
    assert!(as_l1.tracking > 0.01, "{}", as_l1.tracking);
}

#[test]
fn transient_gain_is_the_smallest_envelope() {
    let lp = ClosedLoop::new(0.2, 0.85, 0.1, 71.34, 254.47).unwrap();
    let s0 = Vector4::new(0.0, 1.0, 0.01, 0.01);
    let rate = 0.1; // below the slowest decay rate, 0.121
    let m = lp
        .transient_gain(Quantity::TrackingError, &s0, rate)
        .unwrap();
    let phi = lp.phi();
    let mut worst = 0.0_f64;
    for i in 0..40_000 {
        let t = i as f64 * 0.01;
        let e = ((phi * t).exp() * s0)[1];
        worst = worst.max(e.abs() * (rate * t).exp());
    }
    assert!(
        m >= worst * (1.0 - 1e-9) && rel(m, worst) < 1e-4,
        "{m} vs {worst}"
    );
    assert_eq!(
        lp.transient_gain(Quantity::TrackingError, &s0, 0.2)
            .unwrap_err()
            .kind,
        ErrorKind::NotHurwitz
    );
}

/// `Φ` against the controller itself: the crate's ADRC at a 0.1 ms period
/// on the plant, and `ṡ = Φs + B ḋ` integrated independently (RK4).
#[test]
fn phi_matches_the_running_controller() {
    let b = 0.2;
    let cfg = AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: 3.0 },
        observer: ObserverGains::Bandwidth { omega_o: 20.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    let lp = cfg.closed_loop().unwrap();
    let phi = lp.phi();
    let d = |t: f64| 0.3 * (2.0 * t).sin() + 0.1 * t;
    let dd = |t: f64| 0.6 * (2.0 * t).cos() + 0.1;
    let mut channel = adrc::Adrc::new(&cfg, 1e-4).unwrap();
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: b,
            input_limit: None,
            panels: 4,
        },
        0.0,
    )
    .unwrap();
    let r = 0.5;
    let mut s = Vector4::new(0.0, r, 0.0, 0.0);
    let h = 1e-4;
    let f = |t: f64, s: &Vector4<f64>| phi * s + lp.input() * dd(t);
    for k in 0..30_000 {
        let t = h * k as f64;
        if k % 5_000 == 0 && k > 0 {
            let y = plant.output();
            let sim = Vector4::new(
                channel.pi().integral(),
                r - y,
                y - channel.eso().output(),
                d(t) - channel.eso().disturbance(),
            );
            for i in 0..4 {
                assert!(
                    (sim[i] - s[i]).abs() < 2e-3 * s.amax().max(0.05),
                    "t={t} state {i}: {sim} vs {s}"
                );
            }
        }
        let out = channel.step(r, plant.output());
        plant.advance(out.applied, t, h, d);
        let k1 = f(t, &s);
        let k2 = f(t + h / 2.0, &(s + k1 * (h / 2.0)));
        let k3 = f(t + h / 2.0, &(s + k2 * (h / 2.0)));
        let k4 = f(t + h, &(s + k3 * h));
        s += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
}

/// The sampled loop's matrix against the controller: with a disturbance
/// constant over each period, the controller's own state must follow
/// `sₖ₊₁ = Φ_d sₖ + B (d̄ₖ₊₁ − d̄ₖ)` to rounding.
#[test]
fn sampled_matrix_matches_the_running_controller() {
    for discretization in [Discretization::ForwardEuler, Discretization::ZeroOrderHold] {
        let mut cfg = VelocityConfig::<f64>::paper_experiment().angular;
        cfg.discretization = discretization;
        let sampled = cfg.sampled_loop(0.01).unwrap();
        let phi = sampled.matrix();
        let t = sampled.period();
        let d = |k: usize| [0.0, 0.4, 0.4, -0.3, 0.1][k % 5] * (1.0 + 0.01 * k as f64);
        let mut channel = adrc::Adrc::new(&cfg, 0.01).unwrap();
        let mut plant = SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: 0.2,
                input_limit: None,
                panels: 1,
            },
            0.0,
        )
        .unwrap();
        let r = 0.3;
        let mut predicted: Option<Vector4<f64>> = None;
        for k in 0..200 {
            let y = plant.output();
            let x1 = channel.eso().output(); // x̂₁ₖ, before this sample's update
            let out = channel.step(r, y);
            // sₖ = [Iₖ, eₖ, yₖ − x̂₁ₖ, d̄ₖ − x̂₂ₖ]
            let state = Vector4::new(
                out.integral_state,
                out.error,
                y - x1,
                d(k) - out.disturbance,
            );
            if let Some(p) = predicted {
                assert!(
                    (p - state).amax() < 1e-10 * state.amax().max(1.0),
                    "k={k}: {p} vs {state}"
                );
            }
            predicted = Some(phi * state + Vector4::new(0.0, 0.0, 0.0, d(k + 1) - d(k)));
            plant.advance(out.applied, t * k as f64, t, |_| d(k));
        }
    }
}

/// Section 4.1's saturation cases (Figs. 8 and 9) through the certificate,
/// with `kP = 2.02, kI = 0.2`, `|e(0)| ≤ 1`, `|x̃(0)| ≤ 0.01`.
///
/// What the crate finds: D1 (a ramp) is never compatible, as the paper
/// says; D2 against `τ̄max = 1` is not, as the paper says; D2 against
/// `τ̄max = 5` the paper calls compatible for all three observers, but the
/// certificate cannot confirm it for any of them: with `A3,1` the slow
/// observer (λmax = 0.3) lets the sine's rate build up a large estimation
/// error, with `A3,3` the initial `x̃₁(0) = 0.01` times `η = 10⁷` kicks the
/// estimate hard, and with `A3,2` saturation is excluded only for
/// `|e(0)| ≤ 0.60`.
#[test]
fn section_4_1_saturation_cases() {
    let d2 = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: std::f64::consts::PI,
    };
    let query = |class, bound, limit| SaturationQuery {
        class,
        disturbance_bound: bound,
        input_limit: limit,
        initial_error: 1.0,
        initial_estimation_error: [0.01, 0.01],
    };
    let mut max_e0 = vec![];
    for (l, eta) in [(10_000.0, 600.0), (10_010.0, 20_000.0), (15_000.0, 1e7)] {
        let lp = ClosedLoop::new(0.2, 2.02, 0.2, l, eta).unwrap();
        let d1 = lp
            .compatibility(&query(
                DisturbanceClass::BoundedRate { rate: 11.0 },
                None,
                5.0,
            ))
            .unwrap();
        assert!(!d1.compatible && d1.worst_input.is_none());
        let tight = lp.compatibility(&query(d2, Some(2.0), 1.0)).unwrap();
        assert!(!tight.compatible && tight.max_initial_error.is_none());
        let five = lp.compatibility(&query(d2, Some(2.0), 5.0)).unwrap();
        assert!(!five.compatible, "l = {l}: {five:?}");
        max_e0.push(five.max_initial_error);
    }
    assert!(max_e0[0].is_none() && max_e0[2].is_none());
    let m = max_e0[1].unwrap();
    assert!((0.6..0.61).contains(&m), "{m}");
}

/// The sampled loop's certificate tends to the continuous one as the
/// period shrinks.
#[test]
fn sampled_bounds_converge_to_continuous_ones() {
    let class = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: std::f64::consts::PI,
    };
    let at = |period: f64| {
        let cfg = AdrcConfig {
            inertia: 0.2,
            controller: PiGains::Bandwidth { omega_c: 4.0 },
            observer: ObserverGains::Bandwidth { omega_o: 40.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        };
        (
            cfg.closed_loop().unwrap().ultimate_bounds(&class).unwrap(),
            cfg.sampled_loop(period)
                .unwrap()
                .ultimate_bounds(&class)
                .unwrap(),
        )
    };
    let (c, coarse) = at(1e-3);
    let (_, fine) = at(1e-4);
    for (cont, coarse, fine) in [
        (c.estimation, coarse.estimation, fine.estimation),
        (c.tracking, coarse.tracking, fine.tracking),
        (c.effort, coarse.effort, fine.effort),
    ] {
        assert!(rel(fine, cont) < 5e-3, "{fine} vs {cont}");
        assert!(
            rel(fine, cont) < rel(coarse, cont),
            "{coarse} → {fine} → {cont}"
        );
    }
}
