//! Unit tests of the closed forms, the envelopes and the root search:
//! they reach private items of several of `modal`'s files, so they sit
//! beside them rather than in `tests/`.

use super::beat;
use super::cx::{self, exp, C};
use super::ring::{ceil_fast, floor_fast, near_curve, ring_near, Ring};
use super::search::{certified, septic, Jet, Search};
use super::signal::Modal;
use super::tails::tail_sampled;

fn jet(t: f64, f: impl Fn(f64) -> [f64; 4]) -> Jet {
    Jet { t, v: f(t) }
}

/// A damped ring `e^{−t/5} sin 3t` and its first three derivatives.
fn ring(t: f64) -> [f64; 4] {
    let (a, w) = (-0.2, 3.0);
    // derivatives of e^{at} sin(wt): Im((a + iw)^n e^{(a+iw)t})
    let z = C::new(a, w);
    let e = C::new(a * t, w * t).exp_t(1.0);
    let mut p = C::new(1.0, 0.0);
    let mut out = [0.0; 4];
    for v in &mut out {
        *v = (p * e).im;
        p = p * z;
    }
    out
}

#[test]
fn septic_starts_within_1e8_of_a_step() {
    // steps of π/4 of phase (the grid's widest) around each zero
    let w = core::f64::consts::PI / 12.0;
    for k in 1..=6 {
        let root = f64::from(k) * core::f64::consts::PI / 3.0;
        for shift in [0.05, 0.3, 0.5, 0.7, 0.95] {
            let a = root - shift * w;
            let x = septic(jet(a, ring), jet(a + w, ring)).unwrap();
            assert!(
                (x - root).abs() <= 1e-8 * w,
                "{k} {shift}: {x} against {root}"
            );
        }
    }
    // no jets (NaN derivatives): no start
    let nan = |t: f64| [t - 1.0, 1.0, 0.0, f64::NAN];
    assert_eq!(septic(jet(0.5, nan), jet(1.5, nan)), None);
}

/// `m(t) = t³ + t`, root 0, `|m'''| = 6`: Newton's doubled step holds
/// the root only from `|x| ≤ 1`; every certificate given must hold it,
/// and bound `∫|m|` from `x` to it; one is given near the root.
#[test]
fn one_evaluation_certificates_hold_the_root() {
    let zero = Modal {
        k: [0.0; 8],
        ka: [0.0; 8],
        blocks: true,
    };
    let q = Search {
        m: (&zero, &zero, &zero),
        noise: (1e-16, 1e-16, 1e-16),
        k3: 6.0,
        tol: f64::INFINITY,
    };
    let mut given = 0;
    for i in 0..=120 {
        let x = 10f64.powf(-12.0 + 0.1 * f64::from(i));
        for x in [x, -x] {
            let (v, d, dd) = (x * x * x + x, 3.0 * x * x + 1.0, 6.0 * x);
            let Some(slack) = certified(&q, (x, v, d, dd), (-10.0, 10.0)) else {
                continue;
            };
            given += 1;
            let end = x - 2.0 * v / d;
            assert!(end * x <= 0.0, "{x}: the root is not between {x} and {end}");
            let integral = 0.25 * x.powi(4) + 0.5 * x * x;
            assert!(slack >= integral, "{x}: slack {slack} below {integral}");
        }
    }
    assert!(given >= 100, "{given}");
    // far from the root, or outside the bracket: none
    assert_eq!(certified(&q, (2.0, 10.0, 13.0, 12.0), (-10.0, 10.0)), None);
    assert_eq!(certified(&q, (0.1, 0.101, 1.03, 0.6), (0.05, 0.1)), None);
}

/// A sampled ring `R e^{σk} cos(ωk − φ)` (`ρ = e^σ` a sample).
fn sampled_ring(sigma: f64, omega: f64) -> Ring {
    let mu = C::new(exp(sigma) * omega.cos(), exp(sigma) * omega.sin());
    Ring {
        at: 0,
        other: 2,
        sigma,
        omega,
        psi: cx::atan2(sigma, omega),
        im: mu.im,
        delta: Some(mu - C::new(1.0, 0.0)),
    }
}

/// Brute force `Σ_{k≥a} |R e^{σk} cos(ωk − φ)|`, to where the terms are
/// below 1e-18 of the first.
fn ring_sum(sigma: f64, omega: f64, (r, phi): (f64, f64), a: f64) -> f64 {
    let mut k = a;
    let mut sum = 0.0;
    while exp(sigma * (k - a)) > 1e-18 {
        sum += (r * exp(sigma * k) * (omega * k - phi).cos()).abs();
        k += 1.0;
    }
    sum
}

#[test]
fn euler_maclaurin_bounds_slow_rings_from_above() {
    // slow rings, ζ from 0.002 to 0.3, turning 0.003 to 0.2 a sample;
    // the bound within ω²/3 of the sum (measured up to ω²/10)
    for (zeta, omega) in [
        (0.002, 0.003),
        (0.02, 0.01),
        (0.05, 0.03),
        (0.3, 0.2),
        (0.01, 0.2),
    ] {
        let sigma = -zeta * omega;
        let ring = sampled_ring(sigma, omega);
        for (phi, a) in [(0.0, 0.0), (1.3, 17.0), (-2.0, 401.0)] {
            let wave = (2.5, phi);
            let at_a = (wave.0 * exp(sigma * a) * (omega * a - phi).cos()).abs();
            let bound = ring.euler_maclaurin(wave, a, at_a);
            let sum = ring_sum(sigma, omega, wave, a);
            assert!(bound >= sum, "{zeta} {omega} {phi} {a}: {bound} < {sum}");
            assert!(
                bound <= sum * (1.0 + omega * omega / 3.0),
                "{zeta} {omega} {phi} {a}: {bound} against {sum}"
            );
            // and the tail sums through it agree: never below
            let tail = ring.l1_from(wave, a);
            assert!(tail >= sum * (1.0 - 1e-12), "{tail} < {sum}");
        }
    }
}

#[test]
fn ring_near_bounds_the_samples_next_to_an_extremum() {
    for (sigma, omega) in [(-1e-4, 0.01), (-0.002, 0.2), (-0.05, 0.2), (0.0, 0.1)] {
        let psi = cx::atan2(sigma, omega);
        let (s_psi, c_psi) = cx::sin_cos(psi);
        for i in 0..=40 {
            let d = -1.0 + f64::from(i) / 20.0;
            let exact = exp(sigma * d) * (psi + omega * d).cos().abs();
            let bound = ring_near(sigma * d, omega * d, (psi, s_psi, c_psi));
            assert!(bound >= exact, "{sigma} {omega} {d}: {bound} < {exact}");
            // (what the Taylor bounds drop: sixth powers, and `y³`)
            assert!(
                bound <= exact + 1e-4,
                "{sigma} {omega} {d}: {bound} against {exact}"
            );
        }
    }
}

#[test]
fn sampled_tails_bound_the_sequence() {
    // sup and sum of C(j, n) ρ^{j−n} from j = k on, term by term
    for n in 0..=3u32 {
        for rho in [0.5, 0.99, 0.9999, (-0.3f64).exp()] {
            let a = -rho.ln();
            for k in [0.0, 1.0, 3.0, 50.0, 300.0, 20_000.0, 200_000.0] {
                let (sup, sum) = tail_sampled(1.0, n, a, k);
                let (mut best, mut total) = (0.0f64, 0.0);
                let mut j = k;
                loop {
                    let mut c = 1.0;
                    for i in 0..n {
                        c *= (j - f64::from(i)) / f64::from(i + 1);
                    }
                    let term = c.max(0.0) * rho.powf(j - f64::from(n));
                    (best, total) = (best.max(term), total + term);
                    let past = j > k + f64::from(n) / (1.0 - rho);
                    if past && (term < 1e-18 * total || term < 1e-300) {
                        break;
                    }
                    j += 1.0;
                }
                let at = (n, rho, k, sup, sum, best, total);
                assert!(sup >= best * (1.0 - 1e-12), "{at:?}");
                assert!(sum >= total * (1.0 - 1e-12), "{at:?}");
                // (the peak of xⁿρ^{x−n}/n! over real x, and the whole
                // sum, before the peak; the ratio at k past it)
                assert!(sup <= 3.0 * best + 1e-300, "{at:?}");
                if n == 0 {
                    assert!(sum <= total * (1.0 + 1e-12), "{at:?}");
                }
            }
        }
    }
}

#[test]
fn near_curve_bounds_the_samples_next_to_an_extremum() {
    // cos ψ − k d² against e^{σd} cos(ψ + ωd), including a ring so damped
    // that it has no curve (ω − ψ past π/2) and one turning too fast
    let mut curved = 0;
    for (sigma, omega) in [
        (-1e-4, 0.01),
        (-2.5e-5, 0.0089),
        (-0.01, 0.05),
        (-0.04, 0.05),
        (-1e-7, 1e-5),
        (-0.002, 0.1),
        (-0.05, 0.09),
        (-2.0, 0.05),
        (-1e-4, 0.11),
    ] {
        let psi = cx::atan2(sigma, omega);
        let Some(k) = near_curve(sigma, omega, psi) else {
            continue;
        };
        curved += 1;
        let c_psi = psi.cos();
        for i in 0..=400 {
            let d = -0.5 + f64::from(i) / 400.0;
            let exact = exp(sigma * d) * (psi + omega * d).cos().abs();
            let bound = c_psi - k * d * d;
            // (up to the rounding of both sides, which the windows'
            // sum carries as `256ε` of the envelope a window)
            assert!(
                bound + 4.0 * f64::EPSILON >= exact,
                "{sigma} {omega} {d}: {bound} < {exact}"
            );
            // (the curvature's change over `|d| ≤ 1/2` and the millionth)
            let lam = sigma.hypot(omega);
            let slack = lam.powi(3) / 8.0 + 1e-6 * lam * lam + 1e-15;
            assert!(
                bound <= exact + slack,
                "{sigma} {omega} {d}: {bound} against {exact}"
            );
        }
    }
    assert_eq!(curved, 7, "the two edge rings must have no curve");
}

#[test]
fn amplitude_peak_holds_the_amplitude() {
    // e^{−σs}|A₁ + A₂E(s)| sampled finely, against the bound
    let cases = [
        (C::new(1.0, 0.0), C::new(0.02, 0.0), C::new(0.0, 0.0), 0.02),
        (
            C::new(0.3, -1.0),
            C::new(-0.01, 0.03),
            C::new(-0.005, 0.009),
            0.02,
        ),
        (C::new(0.0, 0.0), C::new(1.0, 1.0), C::new(-0.01, 0.0), 0.03),
        (C::new(2.0, 0.0), C::new(-0.1, 0.0), C::new(-0.5, 1.5), 0.5),
        (C::new(2.0, 0.0), C::new(-0.1, 0.0), C::new(-1.0, 3.0), 0.5),
    ];
    for (a1, a2, delta, sigma) in cases {
        let bound = beat::amplitude_peak(a1, a2, delta, sigma);
        let mut best = 0.0_f64;
        for i in 0..200_000 {
            let s = f64::from(i) * 0.01;
            let e = if delta.abs() == 0.0 {
                C::new(s, 0.0)
            } else {
                (delta.exp_t(s) - C::new(1.0, 0.0)) / delta
            };
            best = best.max(exp(-sigma * s) * (a1 + a2 * e).abs());
        }
        assert!(bound >= best, "{a1:?} {a2:?} {delta:?}: {bound} < {best}");
        if delta.abs() > 4.0 * sigma {
            // fast beats are left to the rings' peaks
            assert!(bound.is_infinite());
            continue;
        }
        assert!(
            bound <= best * (1.0 + 3e-3),
            "{a1:?} {a2:?} {delta:?}: {bound} against {best}"
        );
    }
}

#[test]
fn fast_floors_are_floors() {
    for x in [0.0, 0.3, 1.0, 2.5, 1e15, 4.4e15, 4.6e15, 1e300] {
        assert_eq!(floor_fast(x), cx::floor(x), "{x}");
        assert_eq!(ceil_fast(x), cx::ceil(x), "{x}");
    }
}
