//! The extended state observer (eq. 17): convergence, discretizations,
//! refusal of unstable configurations.

mod common;

use adrc::{Discretization, Error, ErrorKind, Eso, EsoConfig, ObserverGains};
use common::{c, f};
use nalgebra::RealField;

/// An observer configuration with the period it is built for.
#[derive(Debug, Clone, Copy)]
struct Cfg<T> {
    eso: EsoConfig<T>,
    period: T,
}

fn config<T: RealField + Copy>(
    b: f64,
    observer: ObserverGains<T>,
    period: f64,
    discretization: Discretization,
) -> Cfg<T> {
    Cfg {
        eso: EsoConfig {
            inertia: c(b),
            observer,
            discretization,
        },
        period: c(period),
    }
}

fn new<T: RealField + Copy>(cfg: &Cfg<T>) -> Result<Eso<T>, Error> {
    Eso::new(&cfg.eso, cfg.period)
}

fn bandwidth<T: RealField + Copy>(omega_o: f64) -> ObserverGains<T> {
    ObserverGains::Bandwidth {
        omega_o: c(omega_o),
    }
}

fn explicit<T: RealField + Copy>(l: f64, eta: f64) -> ObserverGains<T> {
    ObserverGains::Explicit {
        l: c(l),
        eta: c(eta),
    }
}

/// Drives a plant `ẏ = (u + d)/b` open loop with a known input and feeds the
/// observer the exact sampled output; returns the worst disturbance-estimate
/// error over the last `tail` seconds.
fn estimate_error<T: RealField + Copy>(
    eso: &mut Eso<T>,
    seconds: f64,
    tail: f64,
    d: impl Fn(f64) -> f64,
) -> f64 {
    let period = f(eso.period());
    let b = f(eso.inertia());
    let steps = (seconds / period).round() as usize;
    let mut y = 0.0_f64;
    let mut worst = 0.0_f64;
    for k in 0..steps {
        let t = period * k as f64;
        let u = 0.3 * (2.0 * t).sin();
        if t >= seconds - tail {
            worst = worst.max((f(eso.disturbance()) - d(t)).abs());
        }
        eso.update(c(y), c(u));
        // exact for piecewise-constant d between samples (all d used here)
        y += (u + d(t)) * period / b;
    }
    worst
}

fn converges_on_constant_and_step<T: RealField + Copy>(discretization: Discretization) {
    for (b, omega_o) in [(0.2, 35.67), (7.7, 20.0)] {
        let mut eso = new(&config::<T>(b, bandwidth(omega_o), 0.01, discretization)).unwrap();
        let err = estimate_error(&mut eso, 5.0, 1.0, |_| 1.5);
        assert!(err < 1e-3, "constant: b={b} err={err}");

        let mut eso = new(&config::<T>(b, bandwidth(omega_o), 0.01, discretization)).unwrap();
        let step = |t: f64| if t < 2.0 { 0.5 } else { -2.0 };
        let err = estimate_error(&mut eso, 6.0, 1.0, step);
        assert!(err < 1e-3, "step: b={b} err={err}");
    }
}

#[test]
fn converges_f64() {
    converges_on_constant_and_step::<f64>(Discretization::ZeroOrderHold);
    converges_on_constant_and_step::<f64>(Discretization::ForwardEuler);
}

#[test]
fn converges_f32() {
    converges_on_constant_and_step::<f32>(Discretization::ZeroOrderHold);
    converges_on_constant_and_step::<f32>(Discretization::ForwardEuler);
}

#[test]
fn bandwidth_gains_place_a_double_pole() {
    let eso = new(&config::<f64>(
        0.2,
        bandwidth(35.67),
        0.01,
        Discretization::ZeroOrderHold,
    ))
    .unwrap();
    assert!((eso.l() - 71.34).abs() < 1e-12);
    assert!((eso.eta() - 0.2 * 35.67 * 35.67).abs() < 1e-9);
    // the paper's robot gains are this double pole, to the printed digits
    assert!((eso.eta() - 254.47).abs() < 0.01);
    // the ZOH recursion then has a double eigenvalue e^{−ω_o T}
    let rho = eso.spectral_radius();
    assert!((rho - (-0.3567_f64).exp()).abs() < 1e-6, "rho={rho}");
}

#[test]
fn euler_and_zoh_agree_at_small_periods() {
    // the same observer at T = 0.1 ms: both recursions approximate eq. 17
    // with O(T) error, so their estimates must agree closely
    let period = 1e-4;
    let d = |t: f64| (3.0 * t).sin() + if t > 0.5 { 1.0 } else { 0.0 };
    let mut euler = new(&config::<f64>(
        0.2,
        bandwidth(60.0),
        period,
        Discretization::ForwardEuler,
    ))
    .unwrap();
    let mut zoh = new(&config::<f64>(
        0.2,
        bandwidth(60.0),
        period,
        Discretization::ZeroOrderHold,
    ))
    .unwrap();
    let mut y = 0.0;
    let mut worst = 0.0_f64;
    for k in 0..20_000 {
        let t = period * f64::from(k);
        let u = 0.2 * (5.0 * t).cos();
        euler.update(y, u);
        zoh.update(y, u);
        worst = worst.max((euler.disturbance() - zoh.disturbance()).abs());
        y += (u + d(t)) * period / 0.2;
    }
    assert!(worst < 5e-3, "worst difference {worst}");
    assert!(worst > 0.0, "the two recursions are distinct");
}

#[test]
fn zoh_keeps_the_continuous_fixed_point() {
    // y and u held: the continuous observer settles at x̂₁ = y, x̂₂ = −u, and
    // so must the exact discretization, for a stiff observer too
    for (gains, period) in [
        (explicit::<f64>(10_000.0, 600.0), 0.01),
        (explicit(15_000.0, 1e7), 0.01),
        (bandwidth(35.67), 0.01),
    ] {
        let mut eso = new(&config(0.2, gains, period, Discretization::ZeroOrderHold)).unwrap();
        // slowest pole of A3,1 is −0.3: 20 000 samples are 200 s
        for _ in 0..20_000 {
            eso.update(0.7, -1.25);
        }
        assert!(
            (eso.output() - 0.7).abs() < 1e-9,
            "{gains:?}: {}",
            eso.output()
        );
        assert!(
            (eso.disturbance() - 1.25).abs() < 1e-9,
            "{gains:?}: {}",
            eso.disturbance()
        );
    }
}

/// Spectral radius of forward Euler's error recursion `I + T·A₃`, by
/// nalgebra's general eigensolver (independent of the crate's closed forms).
fn euler_radius(b: f64, l: f64, eta: f64, period: f64) -> f64 {
    let a = nalgebra::Matrix2::new(-l, 1.0 / b, -eta, 0.0);
    (nalgebra::Matrix2::identity() + a * period)
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(0.0, f64::max)
}

#[test]
fn euler_refused_where_unstable_and_zoh_accepted() {
    // Section 4.1's observers at the robot's 10 ms period
    for (l, eta) in [
        (10_000.0, 600.0),
        (10_010.0, 20_000.0),
        (15_000.0, 1e7),
        (10_500.0, 1e6),
    ] {
        let euler = new(&config::<f64>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ForwardEuler,
        ));
        match euler {
            Err(Error {
                parameter,
                kind: ErrorKind::TooFastForPeriod { value, max, period },
                ..
            }) => {
                assert!(euler_radius(0.2, l, eta, 0.01) > 1.0);
                assert_eq!(period, 0.01);
                assert!(value >= max, "{parameter} = {value} < {max}");
                // the named gain just inside its bound is stable again
                let inside = 0.999 * max;
                let (l2, eta2) = match parameter {
                    "l" => (inside, eta),
                    "eta" => (l, inside),
                    other => panic!("unexpected parameter {other}"),
                };
                if euler_radius(0.2, l2, eta2, 0.01) < 1.0 {
                    assert!(new(&config::<f64>(
                        0.2,
                        explicit(l2, eta2),
                        0.01,
                        Discretization::ForwardEuler
                    ))
                    .is_ok());
                }
            }
            other => panic!("Euler must be refused for l = {l}: {other:?}"),
        }
        let zoh = new(&config::<f64>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ZeroOrderHold,
        ))
        .unwrap();
        assert!(zoh.spectral_radius() < 1.0);
        let zoh32 = new(&config::<f32>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ZeroOrderHold,
        ))
        .unwrap();
        assert!(zoh32.spectral_radius() < 1.0);
    }
    // and Euler is accepted once the period is small enough (l·T < 2)
    assert!(new(&config::<f64>(
        0.2,
        explicit(10_000.0, 600.0),
        1e-4,
        Discretization::ForwardEuler
    ))
    .is_ok());
}

/// The accepted range reported for forward Euler is exactly the stable one:
/// checked against the eigenvalues of `I + T·A₃` on both sides of the bound.
#[test]
fn euler_bounds_are_the_stability_boundary() {
    let (b, t) = (0.2, 0.02);
    for omega_o in [10.0, 60.0, 99.0, 100.5, 150.0, 400.0] {
        let result = new(&config::<f64>(
            b,
            bandwidth(omega_o),
            t,
            Discretization::ForwardEuler,
        ));
        let stable = euler_radius(b, 2.0 * omega_o, b * omega_o * omega_o, t) < 1.0;
        assert_eq!(result.is_ok(), stable, "omega_o = {omega_o}");
        if let Err(e) = result {
            assert_eq!(e.parameter, "omega_o");
            let ErrorKind::TooFastForPeriod { max, .. } = e.kind else {
                panic!("{e:?}")
            };
            assert!((max - 2.0 / t).abs() < 1e-9, "{max}");
        }
    }
    for (l, eta) in [(50.0, 100.0), (120.0, 100.0), (20.0, 300.0), (101.0, 1.0)] {
        let result = new(&config::<f64>(
            b,
            explicit(l, eta),
            t,
            Discretization::ForwardEuler,
        ));
        let stable = euler_radius(b, l, eta, t) < 1.0;
        assert_eq!(result.is_ok(), stable, "l = {l}, eta = {eta}: {result:?}");
        if let Err(e) = result {
            let ErrorKind::TooFastForPeriod { value, max, .. } = e.kind else {
                panic!("{e:?}")
            };
            // moving the named gain just inside its bound restores stability
            let (l2, eta2) = match e.parameter {
                "l" => (0.999 * max, eta),
                "eta" => (l, 0.999 * max),
                other => panic!("{other}"),
            };
            assert!(value >= max);
            assert!(euler_radius(b, l2, eta2, t) < 1.0, "{e}");
        }
    }
}

#[test]
fn unstable_message_names_the_gain_and_its_bound() {
    let err = new(&config::<f64>(
        0.2,
        explicit(10_000.0, 600.0),
        0.01,
        Discretization::ForwardEuler,
    ))
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "`l` = 10000 makes the loop unstable at the sample period 0.01 s: \
         at this period it must be below 215"
    );
}

#[test]
fn bad_configurations_are_refused() {
    let ok = config::<f64>(0.2, bandwidth(30.0), 0.01, Discretization::ZeroOrderHold);
    let with = |eso: EsoConfig<f64>| Cfg { eso, ..ok };
    let cases: [(Cfg<f64>, &str, ErrorKind); 8] = [
        (
            with(EsoConfig {
                inertia: 0.0,
                ..ok.eso
            }),
            "inertia",
            ErrorKind::NonPositive,
        ),
        (
            with(EsoConfig {
                inertia: f64::NAN,
                ..ok.eso
            }),
            "inertia",
            ErrorKind::NonFinite,
        ),
        (
            Cfg {
                period: -0.01,
                ..ok
            },
            "period",
            ErrorKind::NonPositive,
        ),
        (
            Cfg {
                period: f64::INFINITY,
                ..ok
            },
            "period",
            ErrorKind::NonFinite,
        ),
        (
            with(EsoConfig {
                observer: bandwidth(0.0),
                ..ok.eso
            }),
            "omega_o",
            ErrorKind::NonPositive,
        ),
        (
            with(EsoConfig {
                observer: explicit(-1.0, 10.0),
                ..ok.eso
            }),
            "l",
            ErrorKind::NotHurwitz,
        ),
        (
            with(EsoConfig {
                observer: explicit(10.0, 0.0),
                ..ok.eso
            }),
            "eta",
            ErrorKind::NotHurwitz,
        ),
        (
            with(EsoConfig {
                observer: explicit(10.0, f64::NAN),
                ..ok.eso
            }),
            "eta",
            ErrorKind::NonFinite,
        ),
    ];
    for (cfg, parameter, kind) in cases {
        let err = new(&cfg).unwrap_err();
        assert_eq!((err.parameter, err.kind), (parameter, kind), "{cfg:?}");
    }
}

#[test]
fn non_finite_updates_leave_the_estimate_alone() {
    let mut eso = new(&config::<f32>(
        0.2,
        bandwidth(30.0),
        0.01,
        Discretization::ZeroOrderHold,
    ))
    .unwrap();
    for _ in 0..50 {
        assert!(eso.update(0.1, 0.5));
    }
    let before = (eso.output(), eso.disturbance());
    assert!(!eso.update(f32::NAN, 0.5));
    assert!(!eso.update(0.1, f32::INFINITY));
    assert!(!eso.reset(f32::NAN, 0.0));
    assert_eq!((eso.output(), eso.disturbance()), before);
}
