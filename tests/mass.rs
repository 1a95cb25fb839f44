//! Stability over a range of true inertia, against eigenvalues computed
//! independently (nalgebra's Schur decomposition of loop matrices written
//! here from the loop equations), and against the running controller.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, ObserverGains, PiGains, PlantConfig,
    SaturatedScalarPlant, VelocityConfig,
};
use nalgebra::Matrix4;

/// The loop with plant inertia `bp`: continuous in `[∫e, e, x̃₁, x̃₂]`
/// with `x̃ = (y, d) − x̂` for a constant reference and no disturbance.
fn continuous(b: f64, kp: f64, ki: f64, l: f64, eta: f64, bp: f64) -> Matrix4<f64> {
    // u = kI∫e + kP e − x̂₂, x̂₂ = −x̃₂ (d = 0); ė = −u/bp;
    // x̂₁' = (x̂₂ + u)/b + l(y − x̂₁): x̃₁' = u/bp − (x̂₂ + u)/b − l x̃₁
    // x̃₂' = −x̂₂' = −η x̃₁
    let u = [ki, kp, 0.0, 1.0]; // u in terms of [∫e, e, x̃₁, x̃₂]
    let mut m = Matrix4::zeros();
    m[(0, 1)] = 1.0;
    for j in 0..4 {
        m[(1, j)] = -u[j] / bp;
        m[(2, j)] = u[j] / bp - u[j] / b;
    }
    // −x̂₂/b = +x̃₂/b
    m[(2, 3)] += 1.0 / b;
    m[(2, 2)] -= l;
    m[(3, 2)] = -eta;
    m
}

/// The sampled loop in `[I_k, e_k, x̂₁ₖ − y_k, x̂₂ₖ]` (other coordinates
/// than the crate's), from the recursions of `Pi` and `Eso`.
fn sampled(b: f64, kp: f64, ki: f64, t: f64, l1: f64, l2: f64, bp: f64) -> Matrix4<f64> {
    // one step as a function of the state, column by column
    let step = |s: [f64; 4]| -> [f64; 4] {
        let (i_prev, e, x1_minus_y, x2) = (s[0], s[1], s[2], s[3]);
        let y = -e; // reference 0
        let x1 = x1_minus_y + y;
        let i = i_prev + t * e;
        let u = -x2 + kp * e + ki * i;
        let y_next = y + t / bp * u;
        let x1_next = x1 + t / b * (x2 + u) + l1 * (y - x1);
        let x2_next = x2 + l2 * (y - x1);
        [i, -y_next, x1_next - y_next, x2_next]
    };
    let mut m = Matrix4::zeros();
    for j in 0..4 {
        let mut s = [0.0; 4];
        s[j] = 1.0;
        let col = step(s);
        for i in 0..4 {
            m[(i, j)] = col[i];
        }
    }
    m
}

fn max_re(m: &Matrix4<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::MIN, f64::max)
}

fn radius(m: &Matrix4<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(0.0, f64::max)
}

fn configs() -> Vec<(AdrcConfig<f64>, f64)> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let bandwidth = |b: f64, wc: f64, wo: f64, d: Discretization| AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization: d,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    let mut zoh = paper.linear;
    zoh.discretization = Discretization::ZeroOrderHold;
    vec![
        (paper.angular, 0.01),
        (paper.linear, 0.01),
        (zoh, 0.01),
        (
            bandwidth(45.0, 3.0, 15.0, Discretization::ZeroOrderHold),
            0.02,
        ),
        (
            bandwidth(45.0, 8.0, 60.0, Discretization::ForwardEuler),
            0.02,
        ),
        (
            bandwidth(0.2, 10.0, 40.0, Discretization::ZeroOrderHold),
            0.01,
        ),
        (
            bandwidth(2.5, 20.0, 30.0, Discretization::ZeroOrderHold),
            0.02,
        ),
    ]
}

/// On a grid of true inertias from 1/100 to 100 times the nominal, the
/// margins agree with the eigenvalues, and at each finite end the loop
/// turns from stable to unstable.
#[test]
fn margins_agree_with_eigenvalues() {
    for (cfg, t) in configs() {
        let m = cfg.inertia_margins(t).unwrap();
        let adrc = Adrc::new(&cfg, t).unwrap();
        let (kp, ki) = (adrc.pi().kp(), adrc.pi().ki());
        let (l, eta) = (adrc.eso().l(), adrc.eso().eta());
        let (l1, l2) = adrc.eso().discrete_gains();
        let b = cfg.inertia;
        let cont = |bp: f64| max_re(&continuous(b, kp, ki, l, eta, bp)) < 0.0;
        let samp = |bp: f64| radius(&sampled(b, kp, ki, t, l1, l2, bp)) < 1.0;
        for k in -200..=200 {
            let bp = b * 10f64.powf(f64::from(k) / 100.0);
            let near = |edge: f64| (bp / edge - 1.0).abs() < 1e-3;
            let (cm, sm) = (m.continuous, m.sampled);
            if !(near(cm.min) || cm.max.is_some_and(near)) {
                assert_eq!(
                    cm.contains(bp, bp),
                    cont(bp),
                    "continuous {cfg:?} at {bp}: {cm:?}"
                );
            }
            if !(near(sm.min) || sm.max.is_some_and(near)) {
                assert_eq!(
                    sm.contains(bp, bp),
                    samp(bp),
                    "sampled {cfg:?} at {bp}: {sm:?}"
                );
            }
        }
        for (edge, test) in [
            (Some(m.continuous.min), &cont as &dyn Fn(f64) -> bool),
            (m.continuous.max, &cont),
            (Some(m.sampled.min), &samp),
            (m.sampled.max, &samp),
        ] {
            if let Some(e) = edge.filter(|&e| e > 0.0) {
                // 0.1 %: nalgebra's eigenvalues lose half their digits for
                // the nearly double slow poles of a very heavy robot (about
                // 1e-8 in the radius at 550 times the paper's mass)
                let (inside, outside) = if e < b {
                    (e * 1.001, e * 0.999)
                } else {
                    (e * 0.999, e * 1.001)
                };
                assert!(test(inside) && !test(outside), "{cfg:?}: edge {e}");
            }
        }
    }
}

/// The running controller on the plant: inside the sampled margin it
/// settles, just outside it diverges.
#[test]
fn the_running_controller_turns_at_the_margin() {
    let cfg = AdrcConfig {
        inertia: 45.0,
        controller: PiGains::Bandwidth { omega_c: 8.0 },
        observer: ObserverGains::Bandwidth { omega_o: 60.0 },
        discretization: Discretization::ForwardEuler,
        output_limit: None,
        plausibility: adrc::Plausibility {
            max_step: Some(f64::MAX),
            max_abs: None,
        },
        actuator: Default::default(),
    };
    let t = 0.02;
    let m = cfg.inertia_margins(t).unwrap();
    let edge = m.sampled.min;
    assert!(edge > 0.0, "{m:?}");
    let run = |bp: f64| {
        let mut channel = Adrc::new(&cfg, t).unwrap();
        let mut plant = SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: bp,
                input_limit: None,
                panels: 1,
            },
            0.0,
        )
        .unwrap();
        let mut late = 0.0_f64;
        for k in 0..20_000 {
            let out = channel.step(1.0, plant.output());
            plant.advance(out.applied, 0.0, t, |_| -10.0);
            if k > 19_000 {
                late = late.max((plant.output() - 1.0).abs());
            }
        }
        late
    };
    assert!(run(edge * 1.05) < 1e-6, "inside: {}", run(edge * 1.05));
    let outside = run(edge * 0.95);
    assert!(outside.is_nan() || outside >= 1.0, "outside: {outside}");
}

/// The paper's experimental tuning on its robot: the figures
/// `docs/certificates.md` gives, and the 50 % heavier robot.
#[test]
fn the_papers_robot() {
    let config = VelocityConfig::<f64>::paper_experiment();
    for (name, cfg, b) in [
        ("angular", config.angular, 0.2),
        ("linear", config.linear, 7.7),
    ] {
        let m = cfg.inertia_margins(config.period).unwrap();
        eprintln!("{name}: {m:?}");
        assert!(
            cfg.stable_over(config.period, b, 1.5 * b).unwrap(),
            "{name}"
        );
    }
    let err = config.linear.stable_over(0.01, 8.0, 7.0).unwrap_err();
    assert_eq!(err.parameter, "lo");
}

/// Against 50-digit eigenvalues bisected to the boundary
/// (`scripts/mass_reference.py`, mpmath): the margins of the paper's linear
/// channel lie inside the true ones, by less than 1e-9 relative.
/// (nalgebra's f64 eigenvalues alone cannot settle these: the heavy
/// robot's two slow poles nearly coincide.)
#[test]
fn the_papers_linear_margins_match_a_high_precision_reference() {
    let mut cfg = VelocityConfig::<f64>::paper_experiment().linear;
    // a lower end at or above the truth, an upper end at or below, close
    let min_ok = |x: f64, truth: f64| x >= truth && x / truth - 1.0 < 1e-9;
    let max_ok = |x: f64, truth: f64| x <= truth && 1.0 - x / truth < 1e-9;
    let m = cfg.inertia_margins(0.01).unwrap();
    assert!(min_ok(m.sampled.min, 0.140_759_990_272_963_47), "{m:?}");
    assert!(
        max_ok(m.sampled.max.unwrap(), 4_249.288_132_154_894),
        "{m:?}"
    );
    assert!(
        max_ok(m.continuous.max.unwrap(), 4_267.063_234_847_454),
        "{m:?}"
    );
    assert_eq!(m.continuous.min, 0.0);
    cfg.discretization = Discretization::ZeroOrderHold;
    let m = cfg.inertia_margins(0.01).unwrap();
    assert!(min_ok(m.sampled.min, 0.144_462_425_922_412_6), "{m:?}");
    assert!(
        max_ok(m.sampled.max.unwrap(), 4_237.737_230_740_596),
        "{m:?}"
    );
}

/// Exact arithmetic for the f32 margins' reference: every f32 (and every
/// f64) is a dyadic rational, so the loop matrix of f32 parameters, its
/// characteristic polynomial and the stability tests below are computed
/// without rounding, and decide stability exactly.
mod exact {
    use num_bigint::BigInt;
    use num_rational::BigRational as Q;
    use num_traits::{Signed, Zero};

    pub fn q(x: f64) -> Q {
        Q::from_float(x).expect("finite")
    }

    type M = [[Q; 4]; 4];

    fn mul(a: &M, b: &M) -> M {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| (0..4).map(|k| &a[i][k] * &b[k][j]).sum())
        })
    }

    /// `det(zI − A)`, lowest degree first, by Faddeev–LeVerrier.
    fn charpoly(a: &M) -> [Q; 5] {
        let mut c: [Q; 5] = core::array::from_fn(|_| Q::zero());
        c[4] = Q::from_integer(BigInt::from(1));
        let mut m: M = core::array::from_fn(|_| core::array::from_fn(|_| Q::zero()));
        for k in 1..=4 {
            // M_k = A M_{k−1} + c_{4−k+1} I, c_{4−k} = −tr(A M_k)/k
            let mut next = mul(a, &m);
            for (i, row) in next.iter_mut().enumerate() {
                row[i] += &c[5 - k];
            }
            m = next;
            let am = mul(a, &m);
            let trace: Q = (0..4).map(|i| am[i][i].clone()).sum();
            c[4 - k] = -trace / Q::from_integer(BigInt::from(k));
        }
        c
    }

    /// All roots strictly inside the unit circle (the Schur–Cohn
    /// recursion: `|a₀| < |aₙ|`, then `(aₙ p − a₀ p*)/z` of degree n − 1 has
    /// the same roots inside, one fewer).
    pub fn schur_stable(a: &M) -> bool {
        let mut p: Vec<Q> = charpoly(a).to_vec();
        while p.len() > 1 {
            let n = p.len() - 1;
            if p[0].abs() >= p[n].abs() {
                return false;
            }
            p = (0..n)
                .map(|k| &p[n] * &p[k + 1] - &p[0] * &p[n - k - 1])
                .collect();
        }
        true
    }

    /// All roots in the open left half-plane (the Hurwitz conditions of a
    /// quartic).
    pub fn hurwitz(a: &M) -> bool {
        let c = charpoly(a);
        let positive = c.iter().all(Signed::is_positive);
        let d2 = &c[3] * &c[2] - &c[4] * &c[1];
        let d3 = &c[1] * &d2 - &c[3] * &c[3] * &c[0];
        positive && d2.is_positive() && d3.is_positive()
    }

    /// [`super::sampled`] in exact arithmetic.
    pub fn sampled(p: [f64; 6], bp: f64) -> M {
        let [b, kp, ki, t, l1, l2] = p.map(q);
        let bp = q(bp);
        let step = |s: &[Q; 4]| -> [Q; 4] {
            let (i_prev, e, x1_minus_y, x2) = (&s[0], &s[1], &s[2], &s[3]);
            let y = -e.clone();
            let x1 = x1_minus_y + &y;
            let i = i_prev + &t * e;
            let u = -x2 + &kp * e + &ki * &i;
            let y_next = &y + &t / &bp * &u;
            let x1_next = &x1 + &t / &b * (x2 + &u) + &l1 * (&y - &x1);
            let x2_next = x2 + &l2 * (&y - &x1);
            [i, -y_next.clone(), x1_next - &y_next, x2_next]
        };
        columns(step)
    }

    /// [`super::continuous`] in exact arithmetic.
    pub fn continuous(p: [f64; 5], bp: f64) -> M {
        let [b, kp, ki, l, eta] = p.map(q);
        let bp = q(bp);
        let u = [ki, kp, Q::zero(), Q::from_integer(BigInt::from(1))];
        let mut m: M = core::array::from_fn(|_| core::array::from_fn(|_| Q::zero()));
        m[0][1] = Q::from_integer(BigInt::from(1));
        for j in 0..4 {
            m[1][j] = -&u[j] / &bp;
            m[2][j] = &u[j] / &bp - &u[j] / &b;
        }
        m[2][3] += Q::from_integer(BigInt::from(1)) / &b;
        m[2][2] -= &l;
        m[3][2] = -eta;
        m
    }

    fn columns(step: impl Fn(&[Q; 4]) -> [Q; 4]) -> M {
        let mut m: M = core::array::from_fn(|_| core::array::from_fn(|_| Q::zero()));
        for j in 0..4 {
            let mut s: [Q; 4] = core::array::from_fn(|_| Q::zero());
            s[j] = Q::from_integer(BigInt::from(1));
            let col = step(&s);
            for (i, v) in col.into_iter().enumerate() {
                m[i][j] = v;
            }
        }
        m
    }
}

/// The ends of an f32 channel's margins, decided exactly for the loop the
/// f32 controller runs (its f32 gains taken exactly into f64): each finite
/// end, as the f32 number returned, is a stable inertia, so the returned
/// interval lies inside the true one. The continuous lower end 0 and an
/// absent upper end are the crate's claims of no limit, checked on the
/// grid by `margins_agree_with_eigenvalues`.
fn f32_ends_inside(cfg: &AdrcConfig<f32>, t: f32) -> Result<(), String> {
    let m = cfg.inertia_margins(t).map_err(|e| e.to_string())?;
    let adrc = Adrc::new(cfg, t).map_err(|e| e.to_string())?;
    let f = f64::from;
    let (kp, ki) = (f(adrc.pi().kp()), f(adrc.pi().ki()));
    let (l, eta) = (f(adrc.eso().l()), f(adrc.eso().eta()));
    let (l1, l2) = adrc.eso().discrete_gains();
    let b = f(cfg.inertia);
    let samp =
        |bp: f32| exact::schur_stable(&exact::sampled([b, kp, ki, f(t), f(l1), f(l2)], f(bp)));
    let cont = |bp: f32| exact::hurwitz(&exact::continuous([b, kp, ki, l, eta], f(bp)));
    let ends = [
        (
            "sampled min",
            Some(m.sampled.min),
            &samp as &dyn Fn(f32) -> bool,
        ),
        ("sampled max", m.sampled.max, &samp),
        ("continuous min", Some(m.continuous.min), &cont),
        ("continuous max", m.continuous.max, &cont),
    ];
    for (name, end, stable) in ends {
        if let Some(e) = end.filter(|&e| e > 0.0) {
            if !stable(e) {
                return Err(format!("{cfg:?} at {t}: {name} {e} is unstable"));
            }
        }
    }
    Ok(())
}

#[test]
fn the_papers_f32_margins_lie_inside_the_f32_loops() {
    let config = VelocityConfig::<f32>::paper_experiment();
    for mut cfg in [config.angular, config.linear] {
        for d in [Discretization::ForwardEuler, Discretization::ZeroOrderHold] {
            cfg.discretization = d;
            f32_ends_inside(&cfg, config.period).unwrap();
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    #[test]
    fn f32_margins_lie_inside_random_f32_loops(
        log_b in -1.5_f64..2.5,
        log_t in -3.0_f64..-1.3,
        log_wct in -2.5_f64..-0.5,
        ratio in 1.0_f64..10.0,
        zoh in proptest::bool::ANY,
    ) {
        let t = 10f64.powf(log_t) as f32;
        let wc = 10f64.powf(log_wct) / f64::from(t);
        let d = if zoh {
            Discretization::ZeroOrderHold
        } else {
            Discretization::ForwardEuler
        };
        let cfg = AdrcConfig {
            inertia: 10f64.powf(log_b) as f32,
            controller: PiGains::Bandwidth { omega_c: wc as f32 },
            observer: ObserverGains::Bandwidth { omega_o: (wc * ratio) as f32 },
            discretization: d,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        };
        // loops the controller refuses (an unstable recursion) are not asked
        proptest::prop_assume!(Adrc::new(&cfg, t).is_ok() && cfg.inertia_margins(t).is_ok());
        let inside = f32_ends_inside(&cfg, t);
        proptest::prop_assert!(inside.is_ok(), "{:?}", inside);
    }
}
