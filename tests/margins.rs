//! Robustness margins of one channel's loop as it runs, checked against
//! methods that share no code with the crate's: the open loop built here
//! from the controller's recursion as state-space matrices, a dense sweep of
//! its frequency response, the closed loop's eigenvalues with the plant's
//! gain scaled or its input delayed, and simulations of the running `Adrc`
//! with its commands applied late.
//!
//! The reference builds dynamically sized matrices and complex norms, which
//! nalgebra has with `std` only.
#![cfg(feature = "std")]

use adrc::nalgebra::{Complex, DMatrix, DVector, Matrix4, Vector4};
use adrc::{
    Actuator, Adrc, AdrcConfig, Channel, Discretization, Eso, Margins, ObserverGains, PiConfig,
    PiGains, Plausibility, VelocityConfig,
};

/// The controller's parameters as it runs, in f64: `(b, kP, kI, l₁, l₂)`.
/// A PI channel has no observer (`None`).
#[derive(Clone, Copy, Debug)]
struct Law {
    b: f64,
    kp: f64,
    ki: f64,
    observer: Option<(f64, f64)>,
    period: f64,
}

fn adrc_law<T: adrc::nalgebra::RealField + Copy + Into<f64>>(
    cfg: &AdrcConfig<T>,
    period: T,
) -> Law {
    let eso = Eso::new(&cfg.eso(), period).unwrap();
    let (kp, ki) = cfg.controller.resolve(cfg.inertia).unwrap();
    let (l1, l2) = eso.discrete_gains();
    Law {
        b: cfg.inertia.into(),
        kp: kp.into(),
        ki: ki.into(),
        observer: Some((l1.into(), l2.into())),
        period: period.into(),
    }
}

fn pi_law(cfg: &PiConfig<f64>, period: f64) -> Law {
    let (kp, ki) = cfg.controller.resolve(cfg.inertia).unwrap();
    Law {
        b: cfg.inertia,
        kp,
        ki,
        observer: None,
        period,
    }
}

/// The open loop from the plant's input to the controller's command, with
/// state `[y, x̂₁, x̂₂, I]`: `x⁺ = A x + B u_in`, `u = C x`, for a plant of
/// true inertia `b_true`. The loop gain is `L = −C (zI − A)⁻¹ B`.
fn open_loop(law: &Law, b_true: f64) -> (Matrix4<f64>, Vector4<f64>, Vector4<f64>) {
    let t = law.period;
    let tb = t / law.b;
    // u = −x̂₂ + kP(−y) + kI(I − T y)
    let (c_y, c_x2) = (
        -law.kp - law.ki * t,
        if law.observer.is_some() { -1.0 } else { 0.0 },
    );
    let c = Vector4::new(c_y, 0.0, c_x2, law.ki);
    let (l1, l2) = law.observer.unwrap_or((0.0, 0.0));
    let mut a = Matrix4::zeros();
    a[(0, 0)] = 1.0;
    // x̂₁⁺ = x̂₁ + (T/b)(x̂₂ + u) + l₁(y − x̂₁)
    a[(1, 0)] = l1 + tb * c[0];
    a[(1, 1)] = 1.0 - l1 + tb * c[1];
    a[(1, 2)] = tb + tb * c[2];
    a[(1, 3)] = tb * c[3];
    // x̂₂⁺ = x̂₂ + l₂(y − x̂₁)
    a[(2, 0)] = l2;
    a[(2, 1)] = -l2;
    a[(2, 2)] = 1.0;
    // I⁺ = I + T(0 − y)
    a[(3, 0)] = -t;
    a[(3, 3)] = 1.0;
    if law.observer.is_none() {
        for j in 0..4 {
            a[(1, j)] = 0.0;
            a[(2, j)] = 0.0;
        }
    }
    let b = Vector4::new(t / b_true, 0.0, 0.0, 0.0);
    (a, b, c)
}

/// `L(e^{jθ})` from the matrices.
fn response(a: &Matrix4<f64>, b: &Vector4<f64>, c: &Vector4<f64>, theta: f64) -> Complex<f64> {
    let z = Complex::new(theta.cos(), theta.sin());
    let m = Matrix4::<Complex<f64>>::identity() * z - a.map(|x| Complex::new(x, 0.0));
    let x = m
        .lu()
        .solve(&b.map(|x| Complex::new(x, 0.0)))
        .expect("z off the open loop's poles");
    -(c.map(|x| Complex::new(x, 0.0)).transpose() * x)[(0, 0)]
}

/// The closed loop with the plant's input `delay` samples late, as one
/// matrix over `[y, x̂₁, x̂₂, I, u_{k−1}, …, u_{k−d}]`.
fn closed_loop(law: &Law, b_true: f64, delay: usize) -> DMatrix<f64> {
    let (a, b, c) = open_loop(law, b_true);
    let n = 4 + delay;
    let mut m = DMatrix::zeros(n, n);
    for i in 0..4 {
        for j in 0..4 {
            m[(i, j)] = a[(i, j)];
        }
    }
    if delay == 0 {
        for j in 0..4 {
            m[(0, j)] += b[0] * c[j];
        }
    } else {
        m[(0, n - 1)] = b[0];
        for j in 0..4 {
            m[(4, j)] = c[j];
        }
        for i in 5..n {
            m[(i, i - 1)] = 1.0;
        }
    }
    m
}

fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The sweep's figures at one true inertia: `(gain up, gain down, phase°,
/// delay in samples, disk)`, from crossings located between grid points by
/// linear interpolation of the response on a grid of `n` points in `θ`.
#[derive(Debug, Clone, Copy)]
struct Swept {
    up: f64,
    down: f64,
    phase: f64,
    delay: f64,
    disk: f64,
}

fn sweep(law: &Law, b_true: f64, n: usize) -> Swept {
    let (a, b, c) = open_loop(law, b_true);
    sweep_response(|th| response(&a, &b, &c, th), n)
}

/// The sweep of a loop given by its frequency response `L(e^{jθ})`.
fn sweep_response(response: impl Fn(f64) -> Complex<f64>, n: usize) -> Swept {
    // geometric from 1e-6 rad a sample to π: dense where slow loops cross
    let grid = |i: usize| 1e-6 * (std::f64::consts::PI / 1e-6).powf(i as f64 / (n - 1) as f64);
    let mut out = Swept {
        up: f64::INFINITY,
        down: 0.0,
        phase: f64::INFINITY,
        delay: f64::INFINITY,
        disk: f64::INFINITY,
    };
    let mut prev: Option<(f64, Complex<f64>)> = None;
    let pi = std::f64::consts::PI;
    for i in 0..n {
        let th = grid(i).min(pi);
        let v = response(th);
        out.disk = out.disk.min((v + 1.0).norm());
        if let Some((t0, v0)) = prev {
            // phase crossover: Im L changes sign on the negative real side
            if v0.im * v.im <= 0.0 && (v0.re < 0.0 || v.re < 0.0) {
                let f = v0.im / (v0.im - v.im);
                let re = v0.re + f * (v.re - v0.re);
                if re < 0.0 {
                    let k = -1.0 / re;
                    if k > 1.0 {
                        out.up = out.up.min(k);
                    } else {
                        out.down = out.down.max(k);
                    }
                }
            }
            // gain crossover
            let (m0, m1) = (v0.norm() - 1.0, v.norm() - 1.0);
            if m0 * m1 <= 0.0 && m0 != m1 {
                let f = m0 / (m0 - m1);
                let th_c = t0 + f * (th - t0);
                let w = v0 + (v - v0) * f;
                let lag = w.im.atan2(w.re) + pi;
                out.phase = out.phase.min(lag.min(2.0 * pi - lag).to_degrees());
                out.delay = out.delay.min(lag / th_c);
            }
        }
        prev = Some((th, v));
    }
    // at θ = π the response is real: a crossing when it is negative
    let v = response(pi);
    if v.re < 0.0 {
        let k = -1.0 / v.re;
        if k > 1.0 {
            out.up = out.up.min(k);
        } else {
            out.down = out.down.max(k);
        }
    }
    out
}

/// The worst of the sweep over `inertias`.
fn sweep_range(law: &Law, inertias: &[f64], n: usize) -> Swept {
    let mut w = sweep(law, inertias[0], n);
    for &bt in &inertias[1..] {
        let s = sweep(law, bt, n);
        w.up = w.up.min(s.up);
        w.phase = w.phase.min(s.phase);
        w.delay = w.delay.min(s.delay);
        w.disk = w.disk.min(s.disk);
        w.down = w.down.max(s.down);
    }
    w
}

fn geometric(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1).max(1) as f64))
        .collect()
}

/// The loops the tests run on, with their inertia ranges: the paper's gains
/// (forward Euler, Section 5), the README's hand tuning (ω_c 3, ω_o 15 at
/// 50 Hz), and the tuning the tuner gave for the paper's robot +50 %
/// before it required margins (ω_c 36, ω_o 72 angular at 100 Hz).
fn cases() -> Vec<(&'static str, AdrcConfig<f64>, f64, f64, f64)> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let bw = |b: f64, wc: f64, wo: f64| AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Plausibility::default(),
        actuator: Default::default(),
    };
    let (j, m) = (paper.angular.inertia, paper.linear.inertia);
    vec![
        ("paper angular", paper.angular, 0.01, j, j),
        ("paper angular +50 %", paper.angular, 0.01, j, 1.5 * j),
        ("paper linear", paper.linear, 0.01, m, m),
        ("paper linear +50 %", paper.linear, 0.01, m, 1.5 * m),
        ("README angular", bw(2.5, 3.0, 15.0), 0.02, 2.5, 2.5),
        ("README linear", bw(45.0, 3.0, 15.0), 0.02, 45.0, 45.0),
        ("old tuner angular", bw(0.24, 36.0, 72.0), 0.01, j, 1.5 * j),
        ("slow", bw(1.0, 0.05, 0.3), 0.01, 0.8, 1.25),
    ]
}

fn show(name: &str, m: &Margins<f64>) {
    let g = |x: Option<adrc::GainMargin<f64>>| {
        x.map_or("none".to_owned(), |g| {
            format!(
                "{:.3} ({:.2} dB) at {:.2} rad/s",
                g.factor, g.db, g.frequency
            )
        })
    };
    eprintln!(
        "{name}: gain up {}, down {}; phase {}; delay {:.4} s = {} samples at {:.2} rad/s; disk {:.4} at {:.2} rad/s",
        g(m.gain_up),
        g(m.gain_down),
        m.phase.map_or("none".to_owned(), |p| format!(
            "{:.2}° at {:.2} rad/s",
            p.degrees, p.frequency
        )),
        m.delay.seconds,
        m.delay.samples,
        m.delay.frequency,
        m.disk.distance,
        m.disk.frequency,
    );
}

/// Never above the sweep's worst (within 1e-4 relative, the sweep's own
/// interpolation error), and within 1e-3 of it at a single inertia, 2 %
/// over a range swept at 9 inertias.
#[test]
fn margins_agree_with_a_dense_sweep_of_the_matrices() {
    for (name, cfg, period, lo, hi) in cases() {
        let m = cfg.margins(period, lo, hi).unwrap();
        show(name, &m);
        let law = adrc_law(&cfg, period);
        let single = lo == hi;
        let inertias = geometric(lo, hi, if single { 1 } else { 9 });
        let s = sweep_range(&law, &inertias, 400_000);
        eprintln!("  sweep: {s:?}");
        let close = if single { 1e-3 } else { 2e-2 };
        let check = |what: &str, mine: f64, swept: f64, worst_is_low: bool| {
            let (above, below) = if worst_is_low {
                (mine <= swept * (1.0 + 1e-4), mine >= swept * (1.0 - close))
            } else {
                (mine >= swept * (1.0 - 1e-4), mine <= swept * (1.0 + close))
            };
            assert!(above, "{name}: {what} {mine} beyond the sweep's {swept}");
            assert!(below, "{name}: {what} {mine} far from the sweep's {swept}");
        };
        // gain up as a factor on the lightest robot (the range's worst)
        match m.gain_up {
            Some(g) => check("gain up", g.factor, s.up, true),
            None => assert!(s.up.is_infinite(), "{name}: the sweep finds a gain limit"),
        }
        let down = m.gain_down.unwrap().factor;
        // the sweep's `down` is the lowest destabilising gain on the heaviest
        // robot's loop, relative to the lightest's: the factor is its inverse
        let swept_down = sweep(&law, hi, 400_000).down;
        check("gain down", down, 1.0 / swept_down, true);
        check("phase", m.phase.unwrap().degrees, s.phase, true);
        check("delay", m.delay.seconds / period, s.delay, true);
        check("disk", m.disk.distance, s.disk, true);
        // the whole samples are the largest integer below the delay margin
        let samples = f64::from(m.delay.samples);
        assert!(samples < m.delay.seconds / period + 1e-12);
        assert!(samples + 1.0 >= m.delay.seconds / period);
    }
}

/// The PI baseline of the paper, over its nominal inertia and +50 %.
#[test]
fn pi_margins_agree_with_a_dense_sweep() {
    let pi = VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline();
    for (name, cfg, k) in [
        ("PI angular", pi.angular, 1.0),
        ("PI linear", pi.linear, 1.5),
    ] {
        let (lo, hi) = (cfg.inertia, k * cfg.inertia);
        let m = cfg.margins(pi.period, lo, hi).unwrap();
        show(name, &m);
        let law = pi_law(&cfg, pi.period);
        let s = sweep_range(&law, &geometric(lo, hi, 9), 200_000);
        eprintln!("  sweep: {s:?}");
        let up = m.gain_up.unwrap().factor;
        assert!(up <= s.up * (1.0 + 1e-4) && up >= s.up * (1.0 - 1e-3));
        assert!(
            m.gain_down.is_none(),
            "a PI loop is stable at any lower gain"
        );
        let p = m.phase.unwrap().degrees;
        assert!(p <= s.phase * (1.0 + 1e-4) && p >= s.phase * 0.98);
        let d = m.delay.seconds / pi.period;
        assert!(d <= s.delay * (1.0 + 1e-4) && d >= s.delay * 0.98);
        assert!(m.disk.distance <= s.disk * (1.0 + 1e-4) && m.disk.distance >= s.disk * 0.98);
    }
}

/// Scaling the plant gain just inside the margins keeps every eigenvalue of
/// the closed loop inside the unit circle, just outside puts one out; in
/// f64 and in f32 (the f32 configuration's own observer gains).
#[test]
fn gain_margins_bound_the_closed_loop_eigenvalues() {
    fn check(name: &str, law: &Law, m: &Margins<f64>, lo: f64, hi: f64) {
        for eps in [1e-3, 1e-6] {
            if let Some(g) = m.gain_up {
                // the gain times f on the lightest robot: inertia lo/f
                let inside = spectral_radius(&closed_loop(law, lo / (g.factor * (1.0 - eps)), 0));
                let outside = spectral_radius(&closed_loop(law, lo / (g.factor * (1.0 + eps)), 0));
                assert!(inside < 1.0, "{name}: {inside} inside the gain margin");
                assert!(outside > 1.0, "{name}: {outside} outside the gain margin");
            }
            if let Some(g) = m.gain_down {
                let inside = spectral_radius(&closed_loop(law, hi * g.factor * (1.0 - eps), 0));
                let outside = spectral_radius(&closed_loop(law, hi * g.factor * (1.0 + eps), 0));
                assert!(inside < 1.0, "{name}: {inside} inside the gain margin down");
                assert!(
                    outside > 1.0,
                    "{name}: {outside} outside the gain margin down"
                );
            }
        }
    }
    for (name, cfg, period, lo, hi) in cases() {
        let m = cfg.margins(period, lo, hi).unwrap();
        check(name, &adrc_law(&cfg, period), &m, lo, hi);
        // the same configuration in f32
        let c32 = AdrcConfig::<f32> {
            inertia: cfg.inertia as f32,
            controller: match cfg.controller {
                PiGains::Bandwidth { omega_c } => PiGains::Bandwidth {
                    omega_c: omega_c as f32,
                },
                PiGains::Explicit { kp, ki } => PiGains::Explicit {
                    kp: kp as f32,
                    ki: ki as f32,
                },
            },
            observer: match cfg.observer {
                ObserverGains::Bandwidth { omega_o } => ObserverGains::Bandwidth {
                    omega_o: omega_o as f32,
                },
                ObserverGains::Explicit { l, eta } => ObserverGains::Explicit {
                    l: l as f32,
                    eta: eta as f32,
                },
            },
            discretization: cfg.discretization,
            output_limit: None,
            plausibility: Plausibility::default(),
            actuator: Default::default(),
        };
        let (p32, lo32, hi32) = (period as f32, lo as f32, hi as f32);
        let m32 = c32.margins(p32, lo32, hi32).unwrap();
        let to64 = |g: Option<adrc::GainMargin<f32>>| {
            g.map(|g| adrc::GainMargin {
                factor: f64::from(g.factor),
                db: f64::from(g.db),
                frequency: f64::from(g.frequency),
            })
        };
        let m64 = Margins {
            gain_up: to64(m32.gain_up),
            gain_down: to64(m32.gain_down),
            ..m
        };
        check(
            name,
            &adrc_law(&c32, p32),
            &m64,
            f64::from(lo32),
            f64::from(hi32),
        );
    }
}

/// The running controller on an integrator plant whose input arrives
/// `delay` samples late, from rest to a 0.5 step: whether it settles, that
/// is its largest error over the last quarter of `seconds` is below 1e-6 or
/// below that over the second quarter (a loop near its margin
/// decays slowly, one past it grows).
fn settles(cfg: &AdrcConfig<f64>, period: f64, b_true: f64, delay: usize, seconds: f64) -> bool {
    let mut ctl = Adrc::new(cfg, period).unwrap();
    let mut queue = std::collections::VecDeque::from(vec![0.0; delay]);
    let (mut y, r) = (0.0_f64, 0.5);
    let n = (seconds / period) as usize;
    let (mut mid, mut late) = (0.0_f64, 0.0_f64);
    for k in 0..n {
        let mut out = ctl.propose(r, y);
        let u = out.output;
        ctl.commit(&mut out, u);
        queue.push_back(u);
        let applied = queue.pop_front().unwrap();
        y += period / b_true * applied;
        if !y.is_finite() || y.abs() > 1e6 {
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

/// `d` samples of delay up to the margin settle, at both ends of the range;
/// within two samples past it the loop does not (the first unstable delay
/// is at most two past the certified one, and the eigenvalues agree).
#[test]
fn delay_margin_in_samples_holds_in_closed_loop_simulation() {
    for (name, cfg, period, lo, hi) in cases() {
        let m = cfg.margins(period, lo, hi).unwrap();
        let d = m.delay.samples as usize;
        // long enough for the slowest loop's transient to decay
        let seconds = if name == "slow" { 4000.0 } else { 120.0 };
        let law = adrc_law(&cfg, period);
        for bt in [lo, hi] {
            for k in 0..=d {
                assert!(
                    spectral_radius(&closed_loop(&law, bt, k)) < 1.0,
                    "{name}: {k}"
                );
            }
            if d <= 60 {
                assert!(settles(&cfg, period, bt, d, seconds), "{name} at {bt}: {d}");
            }
        }
        let past = |k: usize| {
            [lo, hi]
                .iter()
                .any(|&bt| spectral_radius(&closed_loop(&law, bt, k)) > 1.0)
        };
        assert!(
            past(d + 1) || past(d + 2),
            "{name}: still stable two samples past {d}"
        );
        if d + 2 <= 60 {
            let bad = [lo, hi].iter().any(|&bt| {
                !settles(&cfg, period, bt, d + 1, seconds)
                    || !settles(&cfg, period, bt, d + 2, seconds)
            });
            assert!(bad, "{name}: the simulation settles past the margin");
        }
    }
}

/// The tuner's choice before margins were required (the paper's robot
/// +50 %, 100 Hz: ω_c 36, ω_o 72 on the angular channel) oscillates with one
/// sample of actuator delay: its margin is below one sample.
#[test]
fn the_old_tuning_has_less_than_one_sample_of_delay_margin() {
    let (_, cfg, period, lo, hi) = cases()
        .into_iter()
        .find(|c| c.0 == "old tuner angular")
        .unwrap();
    let m = cfg.margins(period, lo, hi).unwrap();
    assert_eq!(m.delay.samples, 0);
    assert!(m.delay.seconds < period);
    assert!(!settles(&cfg, period, lo, 1, 40.0));
    assert!(settles(&cfg, period, lo, 0, 40.0));
}

/// Refusals: an unstable range, bad numbers, and the margins of the
/// velocity controller name the channel.
#[test]
fn bad_input_is_refused_with_typed_errors() {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let a = paper.angular;
    assert!(a.margins(0.01, f64::NAN, 0.2).is_err());
    assert!(a.margins(0.01, 0.3, 0.2).is_err());
    assert!(a.margins(0.01, -1.0, 0.2).is_err());
    assert!(a.margins(f64::INFINITY, 0.2, 0.2).is_err());
    let m = a.inertia_margins(0.01).unwrap().sampled;
    let e = a.margins(0.01, 0.5 * m.min, 0.2).unwrap_err();
    assert!(matches!(e.kind, adrc::ErrorKind::OutOfRange { .. }), "{e}");
    let bad = VelocityConfig {
        angular: AdrcConfig {
            inertia: f64::NAN,
            ..paper.angular
        },
        ..paper
    };
    let r = adrc::InertiaRange::nominal(0.2);
    let e = bad
        .margins(&r, &adrc::InertiaRange::nominal(7.7))
        .unwrap_err();
    assert_eq!(e.channel, Some("angular"));
    let both = paper
        .margins(&r, &adrc::InertiaRange::nominal(7.7))
        .unwrap();
    assert_eq!(both.angular, a.margins(0.01, 0.2, 0.2).unwrap());
}

/// Channels drawn at random (both discretizations, bandwidth and explicit
/// gains, ranges up to a ratio of 3): the margins are refused or hold. No
/// panic; where they are given, the gain margins bracket the eigenvalues'
/// verdict and every delay up to the stated whole samples keeps the closed
/// loop's eigenvalues inside the circle at both ends of the range.
#[test]
fn random_channels_are_refused_or_hold() {
    let mut s = 0x9e37_79b9_7f4a_7c15_u64;
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut given, mut refused) = (0, 0);
    for _ in 0..300 {
        let period = 0.001 * 50f64.powf(uniform());
        let b = 0.05 * 4000f64.powf(uniform());
        let wc = 0.001 / period * 1000f64.powf(uniform());
        let wo = wc * (1.0 + 15.0 * uniform());
        let explicit = uniform() < 0.3;
        let cfg = AdrcConfig {
            inertia: b,
            controller: if explicit {
                PiGains::Explicit {
                    kp: 2.0 * b * wc * (0.3 + uniform()),
                    ki: b * wc * wc * (0.3 + uniform()),
                }
            } else {
                PiGains::Bandwidth { omega_c: wc }
            },
            observer: ObserverGains::Bandwidth { omega_o: wo },
            discretization: if uniform() < 0.5 {
                Discretization::ForwardEuler
            } else {
                Discretization::ZeroOrderHold
            },
            output_limit: None,
            plausibility: Plausibility::default(),
            actuator: Default::default(),
        };
        let (lo, hi) = (b * (0.6 + 0.4 * uniform()), b * (1.0 + 0.8 * uniform()));
        let Ok(m) = cfg.margins(period, lo, hi) else {
            refused += 1;
            continue;
        };
        given += 1;
        let law = adrc_law(&cfg, period);
        for bt in [lo, hi] {
            assert!(spectral_radius(&closed_loop(&law, bt, 0)) < 1.0, "{cfg:?}");
        }
        if let Some(g) = m.gain_up {
            let r = spectral_radius(&closed_loop(&law, lo / (g.factor * (1.0 - 1e-4)), 0));
            assert!(r < 1.0, "{cfg:?}: {m:?}");
        }
        if let Some(g) = m.gain_down {
            let r = spectral_radius(&closed_loop(&law, hi * g.factor * (1.0 - 1e-4), 0));
            assert!(r < 1.0, "{cfg:?}: {m:?}");
        }
        for d in 1..=(m.delay.samples as usize).min(30) {
            for bt in [lo, hi] {
                let r = spectral_radius(&closed_loop(&law, bt, d));
                assert!(r < 1.0, "{cfg:?} at {bt} with {d}: {r} ({m:?})");
            }
        }
        assert!(m.disk.distance > 0.0, "{m:?}");
    }
    eprintln!("{given} given, {refused} refused");
    assert!(given >= 100, "{given} given, {refused} refused");
}

/// A declared actuator as these tests model it, from its physical values:
/// the delay (samples) and, for a lag τ, the fraction `ε = 1 − e^{−T/τ}` of
/// a step in the arriving command reached by the period's end and its mean
/// `μ = 1 − ετ/T` over the period.
#[derive(Clone, Copy, Debug)]
struct Path {
    delay: usize,
    lag: Option<(f64, f64)>,
}

fn path(actuator: &Actuator<f64>, period: f64) -> Path {
    Path {
        delay: actuator.delay as usize,
        lag: actuator.lag.map(|tau| {
            let eps = 1.0 - (-period / tau).exp();
            (eps, 1.0 - eps * tau / period)
        }),
    }
}

/// The loop of a channel with a declared actuator, broken at the plant's
/// input (after the actuator path), from the running controller's
/// recursion: state `[y, x̂₁, x̂₂, I, u_{k−1}, …, u_{k−d}, lag]`, input the
/// plant's input `a_in`, output the actuator path's mean input over the
/// period `ā = C x`, which is also what the observer is advanced with.
/// `L = −C (zI − A)⁻¹ B`.
fn delayed_open_loop(
    law: &Law,
    p: &Path,
    b_true: f64,
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let t = law.period;
    let tb = t / law.b;
    let (l1, l2) = law.observer.unwrap();
    let d = p.delay;
    let lag = 4 + d;
    let n = lag + usize::from(p.lag.is_some());
    // u = −x̂₂ + kP(−y) + kI(I − T y)
    let mut cu = DVector::zeros(n);
    cu[0] = -law.kp - law.ki * t;
    cu[2] = -1.0;
    cu[3] = law.ki;
    // the command arriving at the actuator: u_{k−d}
    let arriving = if d == 0 {
        cu.clone()
    } else {
        let mut e = DVector::zeros(n);
        e[4 + d - 1] = 1.0;
        e
    };
    // its mean over the period through the lag: L + μ(arriving − L)
    let mean = match p.lag {
        Some((_, mu)) => {
            let mut m = &arriving * mu;
            m[lag] += 1.0 - mu;
            m
        }
        None => arriving.clone(),
    };
    let mut a = DMatrix::zeros(n, n);
    a[(0, 0)] = 1.0;
    // x̂₁⁺ = x̂₁ + (T/b)(x̂₂ + ā) + l₁(y − x̂₁)
    a[(1, 0)] = l1;
    a[(1, 1)] = 1.0 - l1;
    a[(1, 2)] = tb;
    for j in 0..n {
        a[(1, j)] += tb * mean[j];
    }
    // x̂₂⁺ = x̂₂ + l₂(y − x̂₁)
    a[(2, 0)] = l2;
    a[(2, 1)] = -l2;
    a[(2, 2)] = 1.0;
    // I⁺ = I − T y
    a[(3, 0)] = -t;
    a[(3, 3)] = 1.0;
    // the delay line: u_{k−1}⁺ = u_k, u_{k−i}⁺ = u_{k−i+1}
    if d > 0 {
        for j in 0..n {
            a[(4, j)] = cu[j];
        }
        for i in 5..4 + d {
            a[(i, i - 1)] = 1.0;
        }
    }
    // L⁺ = L + ε(arriving − L)
    if let Some((eps, _)) = p.lag {
        for j in 0..n {
            a[(lag, j)] += eps * arriving[j];
        }
        a[(lag, lag)] += 1.0 - eps;
    }
    let mut b = DVector::zeros(n);
    b[0] = t / b_true;
    (a, b, mean)
}

fn response_dyn(a: &DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>, theta: f64) -> Complex<f64> {
    let z = Complex::new(theta.cos(), theta.sin());
    let n = a.nrows();
    let m = DMatrix::<Complex<f64>>::identity(n, n) * z - a.map(|x| Complex::new(x, 0.0));
    let x = m
        .lu()
        .solve(&b.map(|x| Complex::new(x, 0.0)))
        .expect("z off the open loop's poles");
    -(c.map(|x| Complex::new(x, 0.0)).transpose() * x)[(0, 0)]
}

/// The closed loop of [`delayed_open_loop`] with `extra` more samples of
/// delay before the plant, unknown to the controller.
fn delayed_closed_loop(law: &Law, p: &Path, b_true: f64, extra: usize) -> DMatrix<f64> {
    let (a, b, c) = delayed_open_loop(law, p, b_true);
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + extra, n + extra);
    if extra == 0 {
        m.view_mut((0, 0), (n, n))
            .copy_from(&(a + &b * c.transpose()));
    } else {
        m.view_mut((0, 0), (n, n)).copy_from(&a);
        for j in 0..n {
            m[(n, j)] = c[j];
        }
        for i in n + 1..n + extra {
            m[(i, i - 1)] = 1.0;
        }
        m[(0, n + extra - 1)] = b[0];
    }
    m
}

/// The running controller (`Adrc::step`) on an integrator plant
/// `b_true ẏ = a(t)` whose input is the command `delay` samples late
/// through the first-order lag `lag` (s), integrated exactly (the mean of
/// the lagged input over each period moves `y` at the samples), from rest
/// to a 0.5 step; settled as [`settles`] decides.
fn settles_through(
    cfg: &AdrcConfig<f64>,
    period: f64,
    b_true: f64,
    delay: usize,
    lag: Option<f64>,
    steps: usize,
) -> bool {
    let mut ctl = Adrc::new(cfg, period).unwrap();
    let mut queue = std::collections::VecDeque::from(vec![0.0; delay]);
    let (mut y, mut lagged, r) = (0.0_f64, 0.0_f64, 0.5);
    let (mut mid, mut late) = (0.0_f64, 0.0_f64);
    for k in 0..steps {
        let u = ctl.step(r, y).output;
        queue.push_back(u);
        let v = queue.pop_front().unwrap();
        let mean = match lag {
            // a(s) = v + (L − v)e^{−s/τ} over the period
            Some(tau) => {
                let decay = (-period / tau).exp();
                let m = v + (lagged - v) * tau / period * (1.0 - decay);
                lagged = v + (lagged - v) * decay;
                m
            }
            None => v,
        };
        y += period / b_true * mean;
        if !y.is_finite() || y.abs() > 1e6 {
            return false;
        }
        if k >= 3 * steps / 4 {
            late = late.max((r - y).abs());
        } else if k >= steps / 4 && k < steps / 2 {
            mid = mid.max((r - y).abs());
        }
    }
    late < 1e-6 || late < mid
}

fn with_actuator(cfg: &AdrcConfig<f64>, delay: u32, lag: Option<f64>) -> AdrcConfig<f64> {
    AdrcConfig {
        actuator: Actuator { delay, lag },
        ..*cfg
    }
}

/// Channels drawn at random with a declared delay of 1 to 8 samples and a
/// lag of none to 30 ms, each with the inertia range it is checked over.
fn declared_cases(count: usize) -> Vec<(AdrcConfig<f64>, f64, f64, f64)> {
    let mut s = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::new();
    while out.len() < count {
        let period = 0.002 * 10f64.powf(uniform());
        let b = 0.1 * 1000f64.powf(uniform());
        let wc = 0.003 / period * 60f64.powf(uniform());
        let wo = wc * (2.0 + 8.0 * uniform());
        let delay = 1 + (8.0 * uniform()) as u32;
        let lag = (uniform() < 0.75).then(|| 0.001 + 0.029 * uniform());
        let cfg = AdrcConfig {
            inertia: b,
            controller: PiGains::Bandwidth { omega_c: wc },
            observer: ObserverGains::Bandwidth { omega_o: wo },
            discretization: if uniform() < 0.5 {
                Discretization::ForwardEuler
            } else {
                Discretization::ZeroOrderHold
            },
            output_limit: None,
            plausibility: Plausibility::default(),
            actuator: Actuator { delay, lag },
        };
        let (lo, hi) = if uniform() < 0.5 {
            (b, b)
        } else {
            (b * (0.7 + 0.3 * uniform()), b * (1.0 + 0.5 * uniform()))
        };
        if Adrc::new(&cfg, period).is_ok() {
            out.push((cfg, period, lo, hi));
        }
    }
    out
}

/// The paper's gains with declared delays and lags, over their nominal
/// inertia and +50 %.
fn paper_declared() -> Vec<(String, AdrcConfig<f64>, f64, f64, f64)> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let mut out = Vec::new();
    for (name, ch) in [("angular", paper.angular), ("linear", paper.linear)] {
        for (d, lag) in [
            (1, None),
            (2, None),
            (2, Some(0.01)),
            (4, Some(0.03)),
            (8, Some(0.01)),
        ] {
            for k in [1.0, 1.5] {
                out.push((
                    format!("paper {name} d {d} lag {lag:?} ×{k}"),
                    with_actuator(&ch, d, lag),
                    paper.period,
                    ch.inertia,
                    k * ch.inertia,
                ));
            }
        }
    }
    out
}

/// (a) With a declared actuator the margins agree with a dense sweep of the
/// loop built from the controller's recursion with its delay line and lag
/// as state-space matrices: never above the sweep's worst (1e-4 relative),
/// within 1e-3 of it at a single inertia and 3 % over a range swept at 5
/// inertias. Every delay up to the whole samples keeps the closed loop's
/// eigenvalues inside the circle, and so does the gain just inside each
/// gain margin.
#[test]
fn declared_actuator_margins_agree_with_a_dense_sweep_of_the_matrices() {
    let mut cases = paper_declared();
    for (i, (cfg, period, lo, hi)) in declared_cases(24).into_iter().enumerate() {
        cases.push((format!("random {i}"), cfg, period, lo, hi));
    }
    let (mut given, mut refused) = (0, 0);
    for (name, cfg, period, lo, hi) in cases {
        let m = match cfg.margins(period, lo, hi) {
            Ok(m) => m,
            Err(e) => {
                // a refusal must be right: unstable somewhere in the range
                let law = adrc_law(&cfg, period);
                let p = path(&cfg.actuator, period);
                let worst = geometric(lo, hi, 5)
                    .iter()
                    .map(|&bt| spectral_radius(&delayed_closed_loop(&law, &p, bt, 0)))
                    .fold(0.0, f64::max);
                assert!(worst > 1.0 - 1e-9, "{name}: refused ({e}) at {worst}");
                refused += 1;
                continue;
            }
        };
        given += 1;
        show(&name, &m);
        let law = adrc_law(&cfg, period);
        let p = path(&cfg.actuator, period);
        let single = lo == hi;
        let n = 100_000;
        let swept = |bt: f64| {
            let (a, b, c) = delayed_open_loop(&law, &p, bt);
            sweep_response(|th| response_dyn(&a, &b, &c, th), n)
        };
        let inertias = geometric(lo, hi, if single { 1 } else { 5 });
        let all: Vec<Swept> = inertias.iter().map(|&bt| swept(bt)).collect();
        let s = all.iter().skip(1).fold(all[0], |w, s| Swept {
            up: w.up.min(s.up),
            down: w.down.max(s.down),
            phase: w.phase.min(s.phase),
            delay: w.delay.min(s.delay),
            disk: w.disk.min(s.disk),
        });
        eprintln!("  sweep: {s:?}");
        let close = if single { 1e-3 } else { 3e-2 };
        let check = |what: &str, mine: f64, swept: f64| {
            assert!(
                mine <= swept * (1.0 + 1e-4),
                "{name}: {what} {mine} beyond the sweep's {swept}"
            );
            assert!(
                mine >= swept * (1.0 - close),
                "{name}: {what} {mine} far from the sweep's {swept}"
            );
        };
        match m.gain_up {
            Some(g) => check("gain up", g.factor, s.up),
            None => assert!(s.up.is_infinite(), "{name}: the sweep finds a gain limit"),
        }
        // the lowest destabilising gain on the heaviest robot's loop
        let down = all.last().unwrap().down;
        match m.gain_down {
            Some(g) => check("gain down", g.factor, 1.0 / down),
            None => assert!(down == 0.0, "{name}: the sweep finds a gain limit down"),
        }
        match m.phase {
            Some(ph) => check("phase", ph.degrees, s.phase),
            None => assert!(s.phase.is_infinite(), "{name}: the sweep finds a crossover"),
        }
        check("delay", m.delay.seconds / period, s.delay);
        check("disk", m.disk.distance, s.disk);
        for bt in [lo, hi] {
            for extra in 0..=(m.delay.samples as usize).min(40) {
                let r = spectral_radius(&delayed_closed_loop(&law, &p, bt, extra));
                assert!(r < 1.0, "{name} at {bt} with {extra} more: {r}");
            }
        }
        if let Some(g) = m.gain_up {
            let r = spectral_radius(&delayed_closed_loop(
                &law,
                &p,
                lo / (g.factor * (1.0 - 1e-4)),
                0,
            ));
            assert!(r < 1.0, "{name}: {r} inside the gain margin");
            let r = spectral_radius(&delayed_closed_loop(
                &law,
                &p,
                lo / (g.factor * (1.0 + 1e-3)),
                0,
            ));
            assert!(r > 1.0, "{name}: {r} outside the gain margin");
        }
        if let Some(g) = m.gain_down {
            let r = spectral_radius(&delayed_closed_loop(
                &law,
                &p,
                hi * g.factor * (1.0 - 1e-4),
                0,
            ));
            assert!(r < 1.0, "{name}: {r} inside the gain margin down");
        }
    }
    eprintln!("{given} given, {refused} refused");
    assert!(given >= 20, "{given} given, {refused} refused");
}

/// (b) The running controller with a declared actuator, on a plant that
/// applies its input the declared samples late through the exact lag plus
/// `extra` unannounced samples: every extra delay up to the whole samples
/// settles at both ends of the range, and within three samples past them
/// the closed loop's eigenvalues leave the circle and the simulation at
/// that delay does not settle. (c) With a margin of one sample or more,
/// a true delay of the declared one plus one holds.
#[test]
fn declared_delay_margin_holds_in_closed_loop_simulation() {
    let mut cases = paper_declared();
    for (i, (cfg, period, lo, hi)) in declared_cases(10).into_iter().enumerate() {
        cases.push((format!("random {i}"), cfg, period, lo, hi));
    }
    let mut one_more = 0;
    for (name, cfg, period, lo, hi) in cases {
        let Ok(m) = cfg.margins(period, lo, hi) else {
            continue;
        };
        let law = adrc_law(&cfg, period);
        let p = path(&cfg.actuator, period);
        let (d, lag) = (p.delay, cfg.actuator.lag);
        let e = m.delay.samples as usize;
        // long enough for the slowest mode at the margin to show its trend
        let radius = |bt: f64, k: usize| spectral_radius(&delayed_closed_loop(&law, &p, bt, k));
        let slowest = [lo, hi].iter().map(|&bt| radius(bt, e)).fold(0.0, f64::max);
        assert!(slowest < 1.0, "{name}: {slowest} at {e}");
        let steps = ((40.0 / (1.0 - slowest)) as usize).clamp(4_000, 400_000);
        for bt in [lo, hi] {
            assert!(
                settles_through(&cfg, period, bt, d + e, lag, steps),
                "{name} at {bt}: {e} more"
            );
            if e >= 1 {
                assert!(
                    settles_through(&cfg, period, bt, d + 1, lag, steps),
                    "{name} at {bt}: one more than declared"
                );
                one_more += 1;
            }
        }
        let past = (e + 1..=e + 3)
            .flat_map(|k| [lo, hi].map(|bt| (k, bt)))
            .find(|&(k, bt)| radius(bt, k) > 1.0);
        let Some((k, bt)) = past else {
            panic!("{name}: still stable three samples past {e}");
        };
        assert!(
            !settles_through(&cfg, period, bt, d + k, lag, 20_000),
            "{name}: settles {k} samples more, past the margin's {e}"
        );
    }
    assert!(one_more >= 20, "{one_more}");
}

/// (c) on the paper's gains: declared 2 samples and a 10 ms lag, the
/// robot's true delay 3 samples; the margin says at least one more sample
/// holds, and it does, at the nominal inertia and +50 %.
#[test]
fn a_declared_delay_with_a_sample_of_margin_holds_one_more() {
    let paper = VelocityConfig::<f64>::paper_experiment();
    for ch in [paper.angular, paper.linear] {
        let cfg = with_actuator(&ch, 2, Some(0.01));
        let (lo, hi) = (ch.inertia, 1.5 * ch.inertia);
        let m = cfg.margins(paper.period, lo, hi).unwrap();
        assert!(m.delay.samples >= 1, "{m:?}");
        let law = adrc_law(&cfg, paper.period);
        let p = path(&cfg.actuator, paper.period);
        for bt in [lo, hi] {
            assert!(spectral_radius(&delayed_closed_loop(&law, &p, bt, 1)) < 1.0);
            assert!(settles_through(
                &cfg,
                paper.period,
                bt,
                3,
                Some(0.01),
                12_000
            ));
        }
    }
}

/// In f32 the margins of a declared actuator are those of the f64
/// configuration, to the f32 rounding of the gains; the velocity
/// controller's margins with declared actuators are its channels'.
#[test]
fn declared_margins_in_f32_and_for_the_velocity_controller() {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let cfg = with_actuator(&paper.angular, 2, Some(0.01));
    let j = cfg.inertia;
    let m64 = cfg.margins(paper.period, j, 1.5 * j).unwrap();
    let c32 = AdrcConfig::<f32> {
        inertia: j as f32,
        controller: PiGains::Explicit { kp: 0.85, ki: 0.1 },
        observer: ObserverGains::Explicit {
            l: 71.34,
            eta: 254.47,
        },
        discretization: cfg.discretization,
        output_limit: None,
        plausibility: Plausibility::default(),
        actuator: Actuator {
            delay: 2,
            lag: Some(0.01),
        },
    };
    assert_eq!(
        (cfg.controller, cfg.observer),
        (
            PiGains::Explicit { kp: 0.85, ki: 0.1 },
            ObserverGains::Explicit {
                l: 71.34,
                eta: 254.47
            }
        )
    );
    let m32 = c32.margins(0.01, j as f32, 1.5 * j as f32).unwrap();
    let rel = |a: f32, b: f64| (f64::from(a) - b).abs() / b.abs();
    assert!(
        rel(m32.delay.seconds, m64.delay.seconds) < 1e-4,
        "{m32:?} {m64:?}"
    );
    assert!(rel(m32.phase.unwrap().degrees, m64.phase.unwrap().degrees) < 1e-4);
    assert!(rel(m32.disk.distance, m64.disk.distance) < 1e-4);
    assert!(rel(m32.gain_db().unwrap(), m64.gain_db().unwrap()) < 1e-4);
    assert_eq!(m32.delay.samples, m64.delay.samples);

    let declared = VelocityConfig {
        angular: cfg,
        linear: with_actuator(&paper.linear, 1, None),
        ..paper
    };
    let (ra, rl) = (
        adrc::InertiaRange::frozen(j, 1.5 * j),
        adrc::InertiaRange::nominal(paper.linear.inertia),
    );
    let both = declared.margins(&ra, &rl).unwrap();
    assert_eq!(both.angular, m64);
    let lin = declared
        .linear
        .margins(paper.period, paper.linear.inertia, paper.linear.inertia);
    assert_eq!(both.linear, lin.unwrap());
    // and they differ from the ideal declaration's
    assert_ne!(
        both.angular,
        paper.angular.margins(paper.period, j, 1.5 * j).unwrap()
    );
}

/// With a declared actuator, the stable interval of `inertia_margins`
/// against the eigenvalues of the closed loop built from the controller's
/// recursion: stable just inside each end, unstable just past it.
#[test]
fn the_stable_interval_of_a_declared_actuator_brackets_the_eigenvalues() {
    let mut checked = 0;
    let mut cases: Vec<(AdrcConfig<f64>, f64)> = declared_cases(30)
        .into_iter()
        .map(|(cfg, t, _, _)| (cfg, t))
        .collect();
    cases.extend(
        paper_declared()
            .into_iter()
            .map(|(_, cfg, t, _, _)| (cfg, t)),
    );
    for (cfg, t) in cases {
        let Ok(m) = cfg.inertia_margins(t) else {
            // refused: the nominal loop itself is not stable
            let law = adrc_law(&cfg, t);
            let p = path(&cfg.actuator, t);
            let rho = spectral_radius(&delayed_closed_loop(&law, &p, cfg.inertia, 0));
            assert!(rho >= 1.0 - 1e-9, "{cfg:?} refused at ρ = {rho}");
            continue;
        };
        let law = adrc_law(&cfg, t);
        let p = path(&cfg.actuator, t);
        let rho = |b: f64| spectral_radius(&delayed_closed_loop(&law, &p, b, 0));
        let (lo, hi) = (m.sampled.min, m.sampled.max);
        assert!(rho(cfg.inertia) < 1.0);
        if lo > 0.0 {
            assert!(rho(lo * 1.001) < 1.0, "{cfg:?}: inside {lo}");
            assert!(rho(lo * 0.99) > 1.0, "{cfg:?}: past {lo}");
        }
        if let Some(hi) = hi {
            assert!(rho(hi * 0.999) < 1.0, "{cfg:?}: inside {hi}");
            assert!(rho(hi * 1.01) > 1.0, "{cfg:?}: past {hi}");
        }
        checked += 1;
    }
    assert!(checked >= 30, "{checked} intervals checked");
}
