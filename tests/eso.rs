//! The extended state observer (eq. 17): convergence, discretizations,
//! refusal of unstable configurations.

mod common;

use adrc::{Discretization, Error, ErrorKind, Eso, EsoConfig, ObserverGains};
use common::{c, f};
use nalgebra::RealField;

fn config<T: RealField + Copy>(
    b: f64,
    gains: ObserverGains<T>,
    period: f64,
    discretization: Discretization,
) -> EsoConfig<T> {
    EsoConfig {
        b: c(b),
        gains,
        period: c(period),
        discretization,
    }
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
    let b = f(eso.b());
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
        let mut eso = Eso::new(&config::<T>(b, bandwidth(omega_o), 0.01, discretization)).unwrap();
        let err = estimate_error(&mut eso, 5.0, 1.0, |_| 1.5);
        assert!(err < 1e-3, "constant: b={b} err={err}");

        let mut eso = Eso::new(&config::<T>(b, bandwidth(omega_o), 0.01, discretization)).unwrap();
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
    let eso = Eso::new(&config::<f64>(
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
    let mut euler = Eso::new(&config::<f64>(
        0.2,
        bandwidth(60.0),
        period,
        Discretization::ForwardEuler,
    ))
    .unwrap();
    let mut zoh = Eso::new(&config::<f64>(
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
        let mut eso = Eso::new(&config(0.2, gains, period, Discretization::ZeroOrderHold)).unwrap();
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

#[test]
fn euler_refused_where_unstable_and_zoh_accepted() {
    // Section 4.1's observers at the robot's 10 ms period
    for (l, eta) in [
        (10_000.0, 600.0),
        (10_010.0, 20_000.0),
        (15_000.0, 1e7),
        (10_500.0, 1e6),
    ] {
        let euler = Eso::new(&config::<f64>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ForwardEuler,
        ));
        match euler {
            Err(Error {
                parameter: "gains",
                kind: ErrorKind::UnstableDiscretization { spectral_radius },
                ..
            }) => {
                // Euler's error matrix is I + T·A3; nalgebra's eigensolver
                // gives the expected radius independently
                let a = nalgebra::Matrix2::new(-l, 5.0, -eta, 0.0);
                let expected = (nalgebra::Matrix2::identity() + a * 0.01)
                    .complex_eigenvalues()
                    .iter()
                    .map(|z| z.re.hypot(z.im))
                    .fold(0.0, f64::max);
                assert!(spectral_radius > 1.0, "{spectral_radius}");
                assert!((spectral_radius - expected).abs() < 1e-9 * expected);
            }
            other => panic!("Euler must be refused for l = {l}: {other:?}"),
        }
        let zoh = Eso::new(&config::<f64>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ZeroOrderHold,
        ))
        .unwrap();
        assert!(zoh.spectral_radius() < 1.0);
        let zoh32 = Eso::new(&config::<f32>(
            0.2,
            explicit(l, eta),
            0.01,
            Discretization::ZeroOrderHold,
        ))
        .unwrap();
        assert!(zoh32.spectral_radius() < 1.0);
    }
    // and Euler is accepted once the period is small enough (l·T < 2)
    assert!(Eso::new(&config::<f64>(
        0.2,
        explicit(10_000.0, 600.0),
        1e-4,
        Discretization::ForwardEuler
    ))
    .is_ok());
}

#[test]
fn unstable_message_names_the_spectral_radius() {
    let err = Eso::new(&config::<f64>(
        0.2,
        explicit(10_000.0, 600.0),
        0.01,
        Discretization::ForwardEuler,
    ))
    .unwrap_err();
    let text = err.to_string();
    assert!(text.contains("spectral radius 98.997"), "{text}");
    assert!(text.contains("gains"), "{text}");
}

#[test]
fn bad_configurations_are_refused() {
    let ok = config::<f64>(0.2, bandwidth(30.0), 0.01, Discretization::ZeroOrderHold);
    let cases: [(EsoConfig<f64>, &str, ErrorKind); 8] = [
        (EsoConfig { b: 0.0, ..ok }, "b", ErrorKind::NonPositive),
        (EsoConfig { b: f64::NAN, ..ok }, "b", ErrorKind::NonFinite),
        (
            EsoConfig {
                period: -0.01,
                ..ok
            },
            "period",
            ErrorKind::NonPositive,
        ),
        (
            EsoConfig {
                period: f64::INFINITY,
                ..ok
            },
            "period",
            ErrorKind::NonFinite,
        ),
        (
            EsoConfig {
                gains: bandwidth(0.0),
                ..ok
            },
            "omega_o",
            ErrorKind::NonPositive,
        ),
        (
            EsoConfig {
                gains: explicit(-1.0, 10.0),
                ..ok
            },
            "l",
            ErrorKind::NotHurwitz,
        ),
        (
            EsoConfig {
                gains: explicit(10.0, 0.0),
                ..ok
            },
            "eta",
            ErrorKind::NotHurwitz,
        ),
        (
            EsoConfig {
                gains: explicit(10.0, f64::NAN),
                ..ok
            },
            "eta",
            ErrorKind::NonFinite,
        ),
    ];
    for (cfg, parameter, kind) in cases {
        let err = Eso::new(&cfg).unwrap_err();
        assert_eq!((err.parameter, err.kind), (parameter, kind), "{cfg:?}");
    }
}

#[test]
fn non_finite_updates_leave_the_estimate_alone() {
    let mut eso = Eso::new(&config::<f32>(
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
