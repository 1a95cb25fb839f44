//! Every certificate is an upper bound, at every valid input, in
//! f64 and in f32; none is NaN or infinite.
//!
//! The references share nothing with the crate's method (divided
//! differences on a geometric grid): continuous norms come from propagating
//! the state with nalgebra's matrix exponential (Padé, scaling and
//! squaring) over piecewise uniform steps, ten per decade of time, 2000 steps
//! per decade, integrated by Simpson's rule (trapezoids with the zero
//! interpolated where `h` changes sign); sampled norms are partial sums of
//! `|c Φ_dᵏ B|` by plain matrix-vector products, which are lower bounds of
//! the truth. Stated factors: f64 bounds lie within `[1 − 1e-6, 1 + 1e-4]`
//! of the quadrature (whose own error is below 1e-7 here) and of its
//! sampled peak, within `[1 − 1e-8, 1 + 1e-4]` of
//! a partial sum (lower bounds of the truth but for the rounding of their
//! many propagation steps); f32 bounds, computed
//! internally in f64 and rounded up, obey the same factors against the f64
//! reference of their own (f32) parameters, widened to `1 + 2e-3` above.
#![cfg(feature = "std")]

use adrc::{
    spectrum, ClosedLoop, DisturbanceClass, Quantity, SampledLoop, SaturationQuery, VelocityConfig,
};
use nalgebra::{Matrix4, RowVector4, Vector4};
use proptest::prelude::*;

/// `M v` on plain arrays (fast in debug builds too).
fn mul(m: &[[f64; 4]; 4], v: &[f64; 4]) -> [f64; 4] {
    core::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3] * v[3])
}

fn dot(c: &[f64; 4], v: &[f64; 4]) -> f64 {
    c[0] * v[0] + c[1] * v[1] + c[2] * v[2] + c[3] * v[3]
}

fn arr(m: &Matrix4<f64>) -> [[f64; 4]; 4] {
    core::array::from_fn(|i| core::array::from_fn(|j| m[(i, j)]))
}

/// `(∫|h|, max|h| on the samples)` for `h(t) = c e^{Φt} s₀`, for each row
/// `c` (one propagation of the state for all).
fn reference<const K: usize>(
    phi: &Matrix4<f64>,
    rows: &[RowVector4<f64>; K],
    s0: &Vector4<f64>,
) -> [(f64, f64); K] {
    let ev = phi.complex_eigenvalues();
    let fastest = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let slowest = ev.iter().map(|z| -z.re).fold(f64::MAX, f64::min);
    let t0 = 1e-4 / fastest;
    let t_end = 70.0 / slowest;
    let c: [[f64; 4]; K] = rows.map(|r| [r[0], r[1], r[2], r[3]]);
    let mut s = [s0[0], s0[1], s0[2], s0[3]];
    let mut h0: [f64; K] = core::array::from_fn(|k| dot(&c[k], &s));
    let mut out: [(f64, f64); K] = core::array::from_fn(|k| (0.0, h0[k].abs()));
    // [0, t0], then decades
    let mut a = 0.0;
    let mut b = t0;
    while a < t_end {
        let span = b - a;
        // resolve the oscillations that are still alive
        let omega = ev
            .iter()
            .filter(|z| -z.re * a < 60.0)
            .map(|z| z.im.abs())
            .fold(0.0, f64::max);
        let mut n = 2000.0_f64.max(span * omega / 0.01).ceil() as usize;
        n += n % 2;
        let dt = span / n as f64;
        let step = arr(&(phi * dt).exp());
        let mut fine: Option<[[f64; 4]; 4]> = None;
        let mut i = 0;
        while i < n {
            let s1 = mul(&step, &s);
            let s2 = mul(&step, &s1);
            for k in 0..K {
                let (h1, h2) = (dot(&c[k], &s1), dot(&c[k], &s2));
                if (h0[k] < 0.0) == (h1 < 0.0) && (h1 < 0.0) == (h2 < 0.0) {
                    out[k].0 += dt / 3.0 * (h0[k].abs() + 4.0 * h1.abs() + h2.abs());
                } else {
                    // a zero inside: trapezoids on a step 1000 times finer
                    let fine = *fine.get_or_insert_with(|| arr(&(phi * (dt / 1000.0)).exp()));
                    let mut x = s;
                    let mut hx = h0[k];
                    for _ in 0..2000 {
                        x = mul(&fine, &x);
                        let hn = dot(&c[k], &x);
                        out[k].0 += trapezoid(hx, hn, dt / 1000.0);
                        hx = hn;
                    }
                }
                out[k].1 = out[k].1.max(h1.abs()).max(h2.abs());
                h0[k] = h2;
            }
            s = s2;
            i += 2;
        }
        a = b;
        b = (b * 10.0).min(t_end);
    }
    out
}

/// `∫|h|` over one step from linear interpolation, split at a zero.
fn trapezoid(a: f64, b: f64, dt: f64) -> f64 {
    if (a < 0.0) == (b < 0.0) {
        0.5 * dt * (a.abs() + b.abs())
    } else {
        let z = a.abs() / (a.abs() + b.abs());
        0.5 * dt * (z * a.abs() + (1.0 - z) * b.abs())
    }
}

/// The three impulse-response rows and their references for a loop given
/// by its numbers: `[(∫|x̃₂|, sup), (∫|e|, sup), (∫|u+d|, sup)]`.
fn references(b: f64, kp: f64, ki: f64, l: f64, eta: f64) -> [(f64, f64); 3] {
    let input = Vector4::new(0.0, 0.0, 0.0, 1.0);
    reference(&eq22(b, kp, ki, l, eta), &impulse_rows(kp, ki), &input)
}

/// `Φ` of eq. 22, written out here (not taken from the crate).
fn eq22(b: f64, kp: f64, ki: f64, l: f64, eta: f64) -> Matrix4<f64> {
    #[rustfmt::skip]
    let phi = Matrix4::new(
        0.0,     1.0,     0.0, 0.0,
        -ki / b, -kp / b, 0.0, -1.0 / b,
        0.0,     0.0,     -l,  1.0 / b,
        0.0,     0.0,     -eta, 0.0,
    );
    phi
}

/// Its blocks `[A₁, A₂, A₃]`, for `ClosedLoop::block_norms`.
fn eq22_blocks(b: f64, kp: f64, ki: f64, l: f64, eta: f64) -> [nalgebra::Matrix2<f64>; 3] {
    use nalgebra::Matrix2;
    [
        Matrix2::new(0.0, 1.0, -ki / b, -kp / b),
        Matrix2::new(0.0, 0.0, 0.0, -1.0 / b),
        Matrix2::new(-l, 1.0 / b, -eta, 0.0),
    ]
}

const RATE: DisturbanceClass<f64> = DisturbanceClass::BoundedRate { rate: 1.0 };
const VARIATION: DisturbanceClass<f64> = DisturbanceClass::BoundedVariation { variation: 1.0 };

/// Checks a loop's rate and variation bounds (as f64) against the
/// reference; `above` is the allowed factor above it.
fn check(name: &str, got: [[f64; 2]; 3], want: [(f64, f64); 3], above: f64) {
    check_within(name, got, want, 1e-6, above);
}

/// As [`check`], with `below` the reference's own relative accuracy.
fn check_within(name: &str, got: [[f64; 2]; 3], want: [(f64, f64); 3], below: f64, above: f64) {
    for (q, (g, w)) in ["x̃₂", "e", "u+d"].iter().zip(got.iter().zip(want)) {
        let (l1, sup) = (g[0], g[1]);
        assert!(
            l1 >= w.0 * (1.0 - below) && l1 <= w.0 * (1.0 + above),
            "{name} ∫|{q}|: bound {l1:e}, reference {:e}",
            w.0
        );
        // the reference peak is a maximum over propagated samples, whose
        // rounding (up to 10⁵ steps) put it 1.7e-9 above the 40-digit truth
        // in a case found by proptest (see `peaks_against_forty_digits`)
        assert!(
            sup >= w.1 * (1.0 - 1e-6) && sup <= w.1 * (1.0 + above),
            "{name} sup|{q}|: bound {sup:e}, reference {:e}",
            w.1
        );
    }
}

fn bounds64(lp: &ClosedLoop<f64>) -> [[f64; 2]; 3] {
    let r = lp.ultimate_bounds(&RATE).unwrap();
    let v = lp.ultimate_bounds(&VARIATION).unwrap();
    [
        [r.estimation, v.estimation],
        [r.tracking, v.tracking],
        [r.effort, v.effort],
    ]
}

fn bounds32(lp: &ClosedLoop<f32>) -> [[f64; 2]; 3] {
    let r = lp
        .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1.0 })
        .unwrap();
    let v = lp
        .ultimate_bounds(&DisturbanceClass::BoundedVariation { variation: 1.0 })
        .unwrap();
    let f = f64::from;
    [
        [f(r.estimation), f(v.estimation)],
        [f(r.tracking), f(v.tracking)],
        [f(r.effort), f(v.effort)],
    ]
}

/// `b = 0.2`, `ω_c = 10`, `ω_o = 10(1 + δ)`: the bandwidth tuning where the
/// issue found bounds 46 % too low (f64, δ = 1e-5) and 42 % (f32, δ = 5e-8).
fn near_double(delta: f64) -> [f64; 5] {
    let (b, wc) = (0.2, 10.0);
    let wo = wc * (1.0 + delta);
    [b, 2.0 * b * wc, b * wc * wc, 2.0 * wo, b * wo * wo]
}

#[test]
fn near_double_poles_f64() {
    let mut deltas = vec![0.0];
    deltas.extend((0..=32).map(|i| 10f64.powf(-16.0 + 0.5 * f64::from(i))));
    for delta in deltas {
        let [b, kp, ki, l, eta] = near_double(delta);
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        let got = bounds64(&lp);
        check(
            &format!("δ = {delta:e}"),
            got,
            references(b, kp, ki, l, eta),
            1e-4,
        );
        if delta < 1e-6 {
            // the issue's value for the tracking bound
            assert!((got[1][0] - 0.04705).abs() < 5e-5, "{delta}: {}", got[1][0]);
        }
    }
}

/// Controller and observer that ring at nearly one frequency (`ζ = 0.2`
/// both, `ω_o = ω_c(1 + δ)`): the loop is not decoupled, and the pairs
/// `{λ_c, λ_o}` of its divided differences are nearly confluent complex
/// nodes (the two-node series `e^{bt}·t·φ₁((a − b)t)`), against propagation:
/// within 1e-4 above it (measured 4.1e-5 at `δ = 1e-2`, where the walk
/// spends its budget following some 25 periods and the rest is bounded from
/// the jets at its end: 1.1e-6 with a budget without end; the reference's
/// sampled peaks lie up to 1e-5 below the truth).
#[test]
fn near_coincident_rings() {
    for delta in [0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2, 0.1] {
        let (b, wc, z) = (0.5, 10.0, 0.2);
        let wo = wc * (1.0 + delta);
        let [kp, ki, l, eta] = [2.0 * z * wc * b, wc * wc * b, 2.0 * z * wo, wo * wo * b];
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        check(
            &format!("δ = {delta:e}"),
            bounds64(&lp),
            references(b, kp, ki, l, eta),
            1e-4,
        );
    }
}

/// Controller and observer ringing together for hundreds of periods
/// (`ζ ≈ 0.02` and `0.014`, `ω ≈ 1.74` both; found by a scan of
/// coupled loops): the walk spends its whole budget, and the rest is
/// bounded from the signals' jets at its end (the two modes' beat in closed
/// form: `src/certify/modal/beat.rs`). Against propagation: never below, within
/// 2e-2 above (measured 7.6e-3 for the integrals, 4.3e-4 for the peaks;
/// 1.7e-3 with ten times the budget).
#[test]
fn coupled_rings_past_the_budget() {
    let (b, kp, ki, l, eta) = (
        20.257_540_069_544_888,
        1.422_099_665_444_676_3,
        61.255_617_319_785_69,
        0.049_449_315_865_145_144,
        61.254_825_387_372_97,
    );
    let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
    check(
        "coupled rings",
        bounds64(&lp),
        references(b, kp, ki, l, eta),
        2e-2,
    );
}

/// Lightly damped rings that beat (`ζ = 0.02` both, `ω_o = ω_c(1 + δ)`),
/// continuous and at the samples (`T = 0.01`, forward-Euler observer): each
/// walk spends its budget, and the rest comes from the signals' jets at its
/// end (`src/certify/modal/beat.rs`: the joint form, or the two modes apart where
/// they are far enough apart). Against propagation and partial sums: never
/// below, within 50 % above: measured, the peaks within 1.6e-3 (2.6 times
/// the truth before the two rings' peak was taken together, beats and
/// all), the integrals within 4e-2 for `δ ≤ 1e-3` continuous, and up to
/// 35 % (continuous, `δ = 9e-3`, where the rings beat over about their
/// decay time) and 43 % (sampled): what the budget's cut leaves to the
/// triangle inequality (with 2048 evaluations, 1.7e-3). Their dwell
/// windows (`τ = π`) against propagated window maxima: never below, within
/// a factor of two (measured 1.11 continuous, 1.50 sampled).
#[test]
fn beating_rings_past_the_budget() {
    for delta in [0.0, 1e-6, 1e-4, 1e-3, 9e-3] {
        let (b, wc, z) = (1.0, 1.0, 0.02);
        let wo = wc * (1.0 + delta);
        let [kp, ki, l, eta] = [2.0 * z * wc * b, wc * wc * b, 2.0 * z * wo, wo * wo * b];
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        let name = format!("δ = {delta:e}");
        check(&name, bounds64(&lp), references(b, kp, ki, l, eta), 0.5);
        // and their dwell windows (τ = π): the windows of the beat's forms
        for ratio in window_ratios([b, kp, ki, l, eta], std::f64::consts::PI, 400.0, 1e6).unwrap() {
            assert!(
                (1.0 - 1e-6..=2.0).contains(&ratio),
                "{name} windows: {ratio}"
            );
        }
        let (sampled, (kp, ki)) = forward_euler([b, wc, wo, z, z]);
        let horizon = (35.0 / -sampled.spectral_radius().ln()) as usize;
        check_sampled_within(&name, &sampled, (kp, ki), horizon, 0.5);
        for ratio in sampled_window_ratios(&sampled, (kp, ki), 314, horizon) {
            assert!(
                (1.0 - 1e-8..=2.0).contains(&ratio),
                "{name} sampled windows: {ratio}"
            );
        }
    }
}

#[test]
fn near_double_poles_f32() {
    let mut deltas = vec![0.0];
    deltas.extend((0..=16).map(|i| 10f64.powf(-16.0 + f64::from(i))));
    deltas.extend([5e-8, 1e-3]);
    for delta in deltas {
        let p = near_double(delta).map(|v| v as f32);
        let lp = ClosedLoop::new(p[0], p[1], p[2], p[3], p[4]).unwrap();
        // the reference of the f32 loop's own parameters
        let [b, kp, ki, l, eta] = p.map(f64::from);
        check(
            &format!("f32 δ = {delta:e}"),
            bounds32(&lp),
            references(b, kp, ki, l, eta),
            2e-3,
        );
    }
}

/// The issue's very slow observers: 3.2e-17 and 1.1e-20 were returned.
/// Ten decades between the controller's and the observer's time scales
/// cost the quadrature digits (its matrix exponentials over steps of 1e5 s
/// carry errors of ε·‖Φ dt‖), so it is trusted to 1e-4 here; the bounds are
/// also held to the analytic values (2/kI, and 2/(e·100) for `u + d` of the
/// second loop, whose controller has a double pole at −100) to 1e-1. The
/// stated factor is 1e-1 above: the integral action makes the eight-function
/// form cancel by eight to ten orders of magnitude here, and the rounding
/// budget, charged on the size of the cancelling terms, adds up to 6.2e-2
/// relative (measured; `u + d` of the second loop).
#[test]
fn very_slow_observers() {
    for ([b, kp, ki, l, eta], tracking) in [
        ([1e-3, 2e-3, 1e-3, 2e-8, 1e-19], 2000.0),
        ([1.0, 200.0, 1e4, 2e-8, 1e-16], 2e-4),
    ] {
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        let got = bounds64(&lp);
        check_within(
            &format!("{b} {kp}"),
            got,
            references(b, kp, ki, l, eta),
            1e-4,
            1e-1,
        );
        assert!(
            (got[1][0] - tracking).abs() < 1e-1 * tracking,
            "{}",
            got[1][0]
        );
        if kp == 200.0 {
            let want = 2.0 / (100.0 * std::f64::consts::E);
            assert!((got[2][0] - want).abs() < 1e-1 * want, "{}", got[2][0]);
        }
        // f32 agrees (computed in f64 from its own parameters)
        let lp32 = ClosedLoop::new(b as f32, kp as f32, ki as f32, l as f32, eta as f32).unwrap();
        let got32 = bounds32(&lp32);
        assert!(
            (got32[1][0] - tracking).abs() < 1e-1 * tracking,
            "{}",
            got32[1][0]
        );
    }
}

#[test]
fn the_papers_loops() {
    let cfg = VelocityConfig::<f64>::paper_experiment();
    for (name, lp, numbers) in [
        (
            "robot angular",
            cfg.angular.closed_loop().unwrap(),
            [0.2, 0.85, 0.1, 71.34, 254.47],
        ),
        (
            "robot linear",
            cfg.linear.closed_loop().unwrap(),
            [7.7, 30.09, 0.24, 71.34, 254.47],
        ),
        (
            "4.1 D1",
            ClosedLoop::new(0.2, 4.2, 4.0, 10_500.0, 1e6).unwrap(),
            [0.2, 4.2, 4.0, 10_500.0, 1e6],
        ),
        (
            "4.1 D2",
            ClosedLoop::new(0.2, 82.0, 800.0, 10_500.0, 1e6).unwrap(),
            [0.2, 82.0, 800.0, 10_500.0, 1e6],
        ),
        (
            "4.1 A3,1",
            ClosedLoop::new(0.2, 2.02, 0.2, 10_000.0, 600.0).unwrap(),
            [0.2, 2.02, 0.2, 10_000.0, 600.0],
        ),
    ] {
        let [b, kp, ki, l, eta] = numbers;
        check(name, bounds64(&lp), references(b, kp, ki, l, eta), 5e-3);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Loops over twelve decades of gains: `b` over four decades, the
    /// controller's and observer's natural frequencies over six each
    /// (independently), damping from 0.1 to 3.
    #[test]
    fn random_loops_are_bounded_from_above(
        lb in -2.0..2.0_f64,
        lwc in -3.0..3.0_f64,
        lwo in -3.0..3.0_f64,
        zc in 0.1..3.0_f64,
        zo in 0.1..3.0_f64,
    ) {
        let (b, wc, wo) = (10f64.powf(lb), 10f64.powf(lwc), 10f64.powf(lwo));
        let (kp, ki, l, eta) = (2.0 * zc * wc * b, wc * wc * b, 2.0 * zo * wo, wo * wo * b);
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        check(&format!("{b} {kp} {ki} {l} {eta}"), bounds64(&lp), references(b, kp, ki, l, eta), 5e-3);
    }
}

/// The loop of `(b, ω_c, ω_o, ζ_c, ζ_o)` sampled at `T = 0.01` with a
/// forward-Euler observer, and its `(kp, ki)`.
fn forward_euler([b, wc, wo, zc, zo]: [f64; 5]) -> (SampledLoop<f64>, (f64, f64)) {
    let t = 0.01;
    let (kp, ki, l, eta) = (2.0 * zc * wc * b, wc * wc * b, 2.0 * zo * wo, wo * wo * b);
    (SampledLoop::new(b, kp, ki, t, l * t, eta * t), (kp, ki))
}

/// `Σ_{k<K} |c Φ_dᵏ s₀|` and the largest term for each row: lower bounds
/// of the truth.
fn partial_sums(sampled: &SampledLoop<f64>, rows: &[[f64; 4]; 3], k: usize) -> [(f64, f64); 3] {
    let phi = arr(&sampled.matrix());
    let mut s = [0.0, 0.0, 0.0, 1.0];
    let mut out = [(0.0, 0.0_f64); 3];
    for _ in 0..k {
        for (o, c) in out.iter_mut().zip(rows) {
            let h = dot(c, &s).abs();
            o.0 += h;
            o.1 = o.1.max(h);
        }
        s = mul(&phi, &s);
    }
    out
}

fn check_sampled(name: &str, sampled: &SampledLoop<f64>, kp: f64, ki: f64, horizon: usize) {
    check_sampled_within(name, sampled, (kp, ki), horizon, 1e-4);
}

/// As [`check_sampled`], `above` the allowed factor above the references.
fn check_sampled_within(
    name: &str,
    sampled: &SampledLoop<f64>,
    (kp, ki): (f64, f64),
    horizon: usize,
    above: f64,
) {
    let t = sampled.period();
    let rate = sampled.ultimate_bounds(&RATE).unwrap();
    let var = sampled.ultimate_bounds(&VARIATION).unwrap();
    let rows = [
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 0.0],
        [ki, kp, 0.0, 1.0],
    ];
    let sums = partial_sums(sampled, &rows, horizon);
    for (q, (sum, peak), l1, sup) in [
        ("x̃₂", sums[0], rate.estimation, var.estimation),
        ("e", sums[1], rate.tracking, var.tracking),
        ("u+d", sums[2], rate.effort, var.effort),
    ] {
        // rate bounds are T·Σ|h|
        let sum = sum * t;
        // partial sums are lower bounds up to the rounding of up to 2·10⁷
        // matrix-vector products
        assert!(
            l1 >= sum * (1.0 - 1e-8) && l1 <= sum * (1.0 + above),
            "{name} Σ|{q}|: bound {l1:e}, partial sum {sum:e}"
        );
        assert!(
            sup >= peak * (1.0 - 1e-8) && sup <= peak * (1.0 + above),
            "{name} max|{q}|: bound {sup:e}, reference {peak:e}"
        );
    }
}

/// A forward-Euler loop at the edge (`ω_c T ≈ 0.8`) whose controller
/// alternates, `μ = −0.99983`, for some 6 000 samples, longer than a walk
/// goes: its envelopes past the cut are `ρᵏ` times a constant, which does
/// not rise, where the tails had taken their whole sum for the peak until
/// one time constant had passed (peaks up to 10⁴ times the truth, `u + d`
/// 13 907 against 1.32), and its later dwell windows each at most the
/// envelope at its start (windows 800 times the truth before). Against
/// partial sums and window maxima of 60 000 propagated samples: never
/// below, peaks within 1.25 times the truth, integrals and windows within
/// 2.5 (measured 1.21, 1.87 and 1.94).
#[test]
fn an_alternating_controller_past_the_budget() {
    let (sampled, (kp, ki)) = forward_euler([26.6614, 80.5188, 10.1652, 1.04056, 2.84787]);
    check_sampled_within("alternating", &sampled, (kp, ki), 60_000, 1.5);
    // (the sup within 1.25: checked on its own, tighter than the integral)
    let var = sampled.ultimate_bounds(&VARIATION).unwrap();
    let rows = [
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 0.0],
        [ki, kp, 0.0, 1.0],
    ];
    let sums = partial_sums(&sampled, &rows, 60_000);
    for (sup, (_, peak)) in [var.estimation, var.tracking, var.effort]
        .into_iter()
        .zip(sums)
    {
        assert!(sup <= 1.25 * peak, "peak {sup} against {peak}");
    }
    let horizon = 60_000;
    for (k, ratio) in sampled_window_ratios(&sampled, (kp, ki), 314, horizon)
        .into_iter()
        .enumerate()
    {
        assert!((1.0 - 1e-8..=2.5).contains(&ratio), "row {k}: {ratio}");
    }
}

/// An observer pole pair next to the negative axis, `μ ≈ −0.5 ± 2e-8 i`
/// (`ζ_o = 1` with `ω_o T` between 1 and 2; the last bit of `l₂` makes the
/// pair complex), found by a probe: powers taken in polar form carried
/// `k·ε·π` of absolute error in the angle, which the pair's divided
/// difference divides by `Im μ`, and bounds came out up to 4e-9 below the
/// truth. Against partial sums over 751 samples (their own rounding far
/// below 1e-12): never below by more than 1e-12, within 1e-6 above.
#[test]
fn poles_next_to_the_negative_axis() {
    let (b, kp, ki, t, l1, l2) = (1.0, 0.3, 0.02, 1.0, 3.0, 2.250_000_000_000_000_4);
    let sampled: SampledLoop<f64> = SampledLoop::new(b, kp, ki, t, l1, l2);
    let r = sampled.spectral_radius();
    let horizon = (35.0 / -r.ln()) as usize;
    let rows = [
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 0.0],
        [ki, kp, 0.0, 1.0],
    ];
    let sums = partial_sums(&sampled, &rows, horizon);
    let rate = sampled.ultimate_bounds(&RATE).unwrap();
    let var = sampled.ultimate_bounds(&VARIATION).unwrap();
    for (q, (sum, peak), l1, sup) in [
        ("x̃₂", sums[0], rate.estimation, var.estimation),
        ("e", sums[1], rate.tracking, var.tracking),
        ("u+d", sums[2], rate.effort, var.effort),
    ] {
        let sum = sum * t;
        for (what, got, want) in [("Σ", l1, sum), ("max", sup, peak)] {
            assert!(
                got >= want * (1.0 - 1e-12) && got <= want * (1.0 + 1e-6),
                "{what}|{q}|: bound {got:e}, reference {want:e}"
            );
        }
    }
}

/// `ω_c = 1.5e-4` rad/s at `T = 0.01` s (the issue's 49 s call), with a
/// forward-Euler observer of bandwidth 10 rad/s: about 3e7 samples to
/// settle, certified from a grid of a few hundred.
#[test]
fn slow_sampled_loop_is_quick_and_right() {
    let (b, wc, wo, t) = (1.0, 1.5e-4, 10.0, 0.01);
    let (kp, ki) = (2.0 * wc * b, wc * wc * b);
    let (l1, l2) = (2.0 * wo * t, b * wo * wo * t);
    let sampled: SampledLoop<f64> = SampledLoop::new(b, kp, ki, t, l1, l2);
    let start = std::time::Instant::now();
    let query = SaturationQuery {
        class: DisturbanceClass::RateAndJumps {
            rate: 1.0,
            jump: 1.0,
            dwell: 0.5,
        },
        disturbance_bound: Some(1.0),
        input_limit: 10.0,
        initial_error: 0.1,
        initial_estimation_error: [0.0, 0.0],
    };
    let verdict = sampled.compatibility(&query).unwrap();
    let elapsed = start.elapsed();
    assert!(elapsed.as_secs_f64() < 0.5, "{elapsed:?}");
    assert!(verdict.worst_input.unwrap().is_finite());
    // 30 time constants of the slow mode (1/(ω_c T) samples each): what
    // is left after them is below 1e-11 of the sum
    let horizon = (30.0 / (wc * t)) as usize;
    check_sampled("slow", &sampled, kp, ki, horizon);
}

#[test]
fn sampled_loops_against_partial_sums() {
    for discretization_zoh in [false, true] {
        let mut cfg = VelocityConfig::<f64>::paper_experiment().angular;
        if discretization_zoh {
            cfg.discretization = adrc::Discretization::ZeroOrderHold;
        }
        let sampled = cfg.sampled_loop(0.01).unwrap();
        check_sampled("robot angular", &sampled, 0.85, 0.1, 200_000);
    }
    // near-double poles, sampled by hand with a forward-Euler observer
    for delta in [0.0, 1e-12, 1e-8, 1e-5, 1e-2] {
        let [b, kp, ki, l, eta] = near_double(delta);
        let t = 0.005;
        let sampled = SampledLoop::new(b, kp, ki, t, l * t, eta * t);
        check_sampled(&format!("δ = {delta:e}"), &sampled, kp, ki, 200_000);
    }
    // an alternating observer mode (l·T > 1) and an oscillating one
    for (l, eta) in [(150.0, 20.0), (30.0, 300.0)] {
        let t = 0.01;
        let sampled = SampledLoop::new(0.2, 0.85, 0.1, t, l * t, eta * t);
        assert!(sampled.spectral_radius() < 1.0);
        check_sampled(&format!("l = {l}"), &sampled, 0.85, 0.1, 200_000);
    }
    // ringing or alternating fast blocks over slow ones, muted once their
    // part is negligible (from `cert_cost scan`): `(b, ω_c, ω_o, ζ_c, ζ_o)`
    // and slow rings summed in closed form
    for [b, wc, wo, zc, zo] in [
        [20.2, 0.001, 31.1, 0.62, 0.23],
        [0.67, 32.3, 0.0093, 2.96, 2.05],
        [40.9, 1.15, 5.63, 0.27, 0.67],
        [1.81, 0.294, 0.0162, 1.09, 0.13],
        [0.296, 2.59, 4.06, 1.58, 0.12],
    ] {
        let (sampled, (kp, ki)) = forward_euler([b, wc, wo, zc, zo]);
        let slowest = -sampled.spectral_radius().ln();
        let horizon = (30.0 / slowest) as usize;
        check_sampled(
            &format!("{b} {wc} {wo} {zc} {zo}"),
            &sampled,
            kp,
            ki,
            horizon,
        );
    }
}

/// `Ok` never holds NaN or infinity: every public certificate on every
/// finite input either refuses or returns finite numbers.
fn all_finite(b: f64, kp: f64, ki: f64, l: f64, eta: f64, scale: f64, dwell: f64) {
    let classes = [
        DisturbanceClass::BoundedRate { rate: scale },
        DisturbanceClass::BoundedVariation { variation: scale },
        DisturbanceClass::RateAndJumps {
            rate: scale,
            jump: scale,
            dwell,
        },
    ];
    let fin = |x: f64| {
        assert!(
            x.is_finite(),
            "{b} {kp} {ki} {l} {eta} {scale} {dwell}: {x}"
        )
    };
    let check_bounds = |r: adrc::Bounds<f64>| {
        fin(r.estimation);
        fin(r.tracking);
        fin(r.effort);
    };
    let query = |class| SaturationQuery {
        class,
        disturbance_bound: Some(scale),
        input_limit: 1.0,
        initial_error: scale,
        initial_estimation_error: [scale, scale],
    };
    let check_compat = |c: adrc::Compatibility<f64>| {
        check_bounds(c.bounds);
        fin(c.transient_effort);
        fin(c.peak_error);
        c.worst_input.map(fin);
        c.margin.map(fin);
        c.max_initial_error.map(fin);
    };
    let s0 = Vector4::new(scale, scale, scale, scale);
    if let Ok(lp) = ClosedLoop::new(b, kp, ki, l, eta) {
        for class in classes {
            if let Ok(r) = lp.ultimate_bounds(&class) {
                check_bounds(r);
            }
            if let Ok(c) = lp.compatibility(&query(class)) {
                check_compat(c);
            }
        }
        if let Ok(p) = lp.peak(Quantity::Effort, &s0) {
            fin(p);
        }
        let s = lp.spectrum();
        fin(s.decay_rate);
        if let Ok(m) = lp.transient_gain(Quantity::TrackingError, &s0, 0.5 * s.decay_rate) {
            fin(m);
        }
    }
    let t = 0.01;
    let sampled = SampledLoop::new(b, kp, ki, t, l * t, eta * t);
    for class in classes {
        if let Ok(r) = sampled.ultimate_bounds(&class) {
            check_bounds(r);
        }
        if let Ok(c) = sampled.compatibility(&query(class)) {
            check_compat(c);
        }
    }
    if let Ok(p) = sampled.peak(Quantity::TrackingError, &s0) {
        fin(p);
    }
}

#[test]
fn the_issues_non_finite_cases_are_refused() {
    // accepted before, and Ok(NaN) from every bound
    let err = ClosedLoop::new(0.2, 1e284, 0.1, 71.34, 254.47).unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("kp", adrc::ErrorKind::NonFinite)
    );
    all_finite(0.2, 1e284, 0.1, 71.34, 254.47, 1.0, 1.0);
    // a dwell of 1e-300 (NaN before): a huge but finite bound, or a refusal
    let lp = VelocityConfig::<f64>::paper_experiment()
        .angular
        .closed_loop()
        .unwrap();
    let class = DisturbanceClass::RateAndJumps {
        rate: 1.0,
        jump: 1.0,
        dwell: 1e-300,
    };
    match lp.ultimate_bounds(&class) {
        Ok(b) => assert!(b.estimation.is_finite() && b.estimation > 1e200, "{b:?}"),
        Err(e) => assert_eq!(e.kind, adrc::ErrorKind::NonFinite),
    }
    all_finite(0.2, 0.85, 0.1, 71.34, 254.47, 1.0, 1e-300);
    // a bound beyond f64's range is refused, naming the class constant
    let huge = DisturbanceClass::BoundedRate { rate: 1e308 };
    let slow = ClosedLoop::new(1e-3, 2e-3, 1e-3, 2e-8, 1e-19).unwrap();
    assert_eq!(slow.ultimate_bounds(&huge).unwrap_err().parameter, "rate");
    // in f32, a bound beyond f32's range is refused too
    let lp32 = ClosedLoop::new(1e-3_f32, 2e-3, 1e-3, 2e-8, 1e-19).unwrap();
    let err = lp32
        .ultimate_bounds(&DisturbanceClass::BoundedRate { rate: 1e36_f32 })
        .unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("rate", adrc::ErrorKind::NonFinite)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn no_ok_result_is_nan_or_infinite(
        e in prop::array::uniform5(-300.0..300.0_f64),
        scale in -300.0..300.0_f64,
        dwell in -300.0..3.0_f64,
    ) {
        let p = e.map(|x| 10f64.powf(x));
        all_finite(p[0], p[1], p[2], p[3], p[4], 10f64.powf(scale), 10f64.powf(dwell));
    }

    #[test]
    fn no_ok_result_is_nan_or_infinite_near_the_paper(
        e in prop::array::uniform5(-30.0..30.0_f64),
        dwell in -300.0..3.0_f64,
    ) {
        let base = [0.2, 0.85, 0.1, 71.34, 254.47];
        let p: Vec<f64> = base.iter().zip(e).map(|(b, x)| b * 10f64.powf(x)).collect();
        all_finite(p[0], p[1], p[2], p[3], p[4], 1.0, 10f64.powf(dwell));
    }
}

#[test]
fn spectrum_is_never_nan() {
    let big = 1e308_f64;
    for m in [
        Matrix4::from_element(big),
        Matrix4::new(
            big, -big, 0.0, 1.0, big, big, 1.0, 0.0, 0.0, 0.0, -big, big, 0.0, 0.0, -big, -big,
        ),
        Matrix4::from_diagonal(&Vector4::new(-big, big, 1e-308, -1.0)),
    ] {
        if let Some(s) = spectrum(&m) {
            assert!(s
                .eigenvalues
                .iter()
                .all(|z| z.re.is_finite() && z.im.is_finite()));
            assert!(s.decay_rate.is_finite());
        }
    }
    // a diagonal matrix near the top of the range keeps its eigenvalues
    // (the small ones to the precision left after scaling by 2^-1024)
    let d = Matrix4::from_diagonal(&Vector4::new(-1e308, 1e307, -3.0, 2.0));
    let s = spectrum(&d).unwrap();
    let mut re: Vec<f64> = s.eigenvalues.iter().map(|z| z.re).collect();
    re.sort_by(f64::total_cmp);
    for (got, want) in re.iter().zip([-1e308, -3.0, 2.0, 1e307]) {
        assert!((got - want).abs() <= 1e-12 * want.abs(), "{got} vs {want}");
    }
}

/// The entry point for loops not of eq. 22's shape takes blocks and rows:
/// on eq. 22's own blocks it gives the same norms as `ClosedLoop`, and on a
/// sampled loop's `Φ_d − I` the same as `SampledLoop` (for the same rows:
/// the walk's grid depends on the signals it follows, see `hidden_turn`).
#[test]
fn the_block_entry_point_agrees() {
    let (b, kp, ki, l, eta) = (0.2, 0.85, 0.1, 71.34, 254.47);
    let e = RowVector4::new(0.0, 1.0, 0.0, 0.0);
    let input = Vector4::new(0.0, 0.0, 0.0, 1.0);
    let pairs = impulse_rows(kp, ki).map(|r| (r, input));
    let blocks = eq22_blocks(b, kp, ki, l, eta);
    let [_, n, _] = ClosedLoop::block_norms(blocks, false, &pairs, None).unwrap();
    let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
    let got = bounds64(&lp);
    assert!(
        (n[0] - got[1][0]).abs() <= 1e-12 * got[1][0],
        "{n:?} {got:?}"
    );
    assert!(
        (n[1] - got[1][1]).abs() <= 1e-12 * got[1][1],
        "{n:?} {got:?}"
    );
    let sampled = VelocityConfig::<f64>::paper_experiment()
        .angular
        .sampled_loop(0.01)
        .unwrap();
    let delta = sampled.matrix() - Matrix4::identity();
    let block = |i, j| delta.fixed_view::<2, 2>(i, j).into_owned();
    let [n] = ClosedLoop::block_norms(
        [block(0, 0), block(0, 2), block(2, 2)],
        true,
        &[(e, input)],
        None,
    )
    .unwrap();
    let want = sampled.ultimate_bounds(&VARIATION).unwrap().tracking;
    assert!((n[1] - want).abs() <= 1e-9 * want, "{n:?} {want}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The same in f32: every `Ok` is finite in f32 (a bound beyond f32's
    /// range is refused, not returned as infinity).
    #[test]
    fn no_ok_result_is_nan_or_infinite_in_f32(
        e in prop::array::uniform5(-37.0..37.0_f64),
        scale in -37.0..37.0_f64,
        dwell in -37.0..3.0_f64,
    ) {
        let p = e.map(|x| 10f64.powf(x) as f32);
        let (scale, dwell) = (10f64.powf(scale) as f32, 10f64.powf(dwell) as f32);
        let classes = [
            DisturbanceClass::BoundedRate { rate: scale },
            DisturbanceClass::BoundedVariation { variation: scale },
            DisturbanceClass::RateAndJumps { rate: scale, jump: scale, dwell },
        ];
        let query = |class| SaturationQuery {
            class,
            disturbance_bound: Some(scale),
            input_limit: 1.0_f32,
            initial_error: scale,
            initial_estimation_error: [scale, scale],
        };
        let ok = |b: adrc::Bounds<f32>| b.estimation.is_finite() && b.tracking.is_finite() && b.effort.is_finite();
        if let Ok(lp) = ClosedLoop::new(p[0], p[1], p[2], p[3], p[4]) {
            for class in classes {
                if let Ok(b) = lp.ultimate_bounds(&class) {
                    prop_assert!(ok(b), "{p:?} {b:?}");
                }
                if let Ok(c) = lp.compatibility(&query(class)) {
                    prop_assert!(ok(c.bounds) && c.peak_error.is_finite(), "{p:?} {c:?}");
                }
            }
        }
        let sampled = SampledLoop::new(p[0], p[1], p[2], 0.01, p[3] * 0.01, p[4] * 0.01);
        for class in classes {
            if let Ok(b) = sampled.ultimate_bounds(&class) {
                prop_assert!(ok(b), "{p:?} {b:?}");
            }
        }
    }
}

/// Two loops proptest found where the quadrature's sampled peak came out
/// above the crate's bound (by 1.7e-9 and 1.1e-11 relative): against an
/// independent 40-digit evaluation (mpmath: the eigen-decomposition of `Φ`
/// at 40 digits, the critical point of `e(t)` by bisection), the bounds
/// are above the truth and within 2e-12 of it (their rounding budgets:
/// 0.7e-12 in the coupled form, 1.1e-12 in the decoupled one the second
/// loop takes once its blocks are balanced); it was the reference that was
/// off.
#[test]
fn peaks_against_forty_digits() {
    for ([b, kp, ki, l, eta], truth) in [
        (
            [
                51.91033081437578,
                0.6793793035065178,
                0.0005614466642209978,
                3533.1095905349202,
                46495433.614373975,
            ],
            7.595_231_310_513_466e-5,
        ),
        (
            [
                10.36214934833989,
                0.009002029029786581,
                0.00003410541764590421,
                626.6382174979135,
                826089.3378814412,
            ],
            7.585_142_510_721_089e-4,
        ),
    ] {
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        let sup = lp.ultimate_bounds(&VARIATION).unwrap().tracking;
        assert!(
            sup >= truth && sup <= truth * (1.0 + 2e-12),
            "{sup:e} vs {truth:e}"
        );
    }
}

/// `Σ_k max_{[kτ, (k+1)τ]} |h|` for each row, from samples every `dt` up
/// to `t_end`: lower bounds of the truth (each window's peak is at least
/// its largest sample).
fn window_reference<const K: usize>(
    phi: &Matrix4<f64>,
    rows: &[RowVector4<f64>; K],
    s0: &Vector4<f64>,
    tau: f64,
    (t_end, dt): (f64, f64),
) -> [f64; K] {
    let step = arr(&(phi * dt).exp());
    let c: [[f64; 4]; K] = rows.map(|r| [r[0], r[1], r[2], r[3]]);
    let mut s = [s0[0], s0[1], s0[2], s0[3]];
    let (mut sums, mut peaks) = ([0.0; K], [0.0_f64; K]);
    let mut window = 0;
    let n = (t_end / dt).ceil() as usize;
    for i in 0..=n {
        let w = (i as f64 * dt / tau).floor() as usize;
        if w != window {
            for k in 0..K {
                sums[k] += peaks[k];
                peaks[k] = 0.0;
            }
            window = w;
        }
        for k in 0..K {
            peaks[k] = peaks[k].max(dot(&c[k], &s).abs());
        }
        s = mul(&step, &s);
    }
    core::array::from_fn(|k| sums[k] + peaks[k])
}

/// The dwell-window sums of eq. 22's loop `g = [b, kP, kI, l, η]` for the
/// three impulse rows, over the crate's bounds from `block_norms` against
/// [`window_reference`] sampled `per_period` times per period of the
/// fastest mode over 40 slowest time constants; `None` when that
/// propagation would take more than `max_steps` steps.
fn window_ratios(g: [f64; 5], tau: f64, per_period: f64, max_steps: f64) -> Option<[f64; 3]> {
    let [b, kp, ki, l, eta] = g;
    let (phi, blocks) = (eq22(b, kp, ki, l, eta), eq22_blocks(b, kp, ki, l, eta));
    let input = Vector4::new(0.0, 0.0, 0.0, 1.0);
    let rows = impulse_rows(kp, ki);
    let ev = phi.complex_eigenvalues();
    let slowest = ev.iter().map(|z| -z.re).fold(f64::MAX, f64::min);
    let fastest = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let t_end = 40.0 / slowest;
    let dt = 2.0 * std::f64::consts::PI / (per_period * fastest);
    if t_end / dt > max_steps {
        return None;
    }
    let pairs = rows.map(|r| (r, input));
    let got = ClosedLoop::block_norms(blocks, false, &pairs, Some((tau, 3))).unwrap();
    let want = window_reference(&phi, &rows, &input, tau, (t_end, dt));
    Some(core::array::from_fn(|k| got[k][2] / want[k]))
}

/// [`window_ratios`] at 400 samples per period, asserted never below the
/// reference and at most `above` over it.
fn check_windows(name: &str, g: [f64; 5], tau: f64, max_steps: f64, above: f64) {
    for ratio in window_ratios(g, tau, 400.0, max_steps).unwrap() {
        assert!(
            (1.0..=1.0 + above).contains(&ratio),
            "{name} τ = {tau}: windows {ratio} of the reference"
        );
    }
}

/// Ringing blocks. A slow, lightly damped controller (`ζ = 0.1`) under a
/// fast observer: once the observer's part has died out, the walk stops and
/// the controller's ringing is summed in closed form (its zeros and extrema
/// repeat every half period). A fast, lightly damped observer over a slow
/// controller: once its part is negligible it is muted, and the walk no
/// longer steps at its period. Integrals, peaks and dwell-window sums
/// against the quadrature and against window maxima of a propagation
/// sampled 400 times per period of the fastest mode: within 1e-4
/// (integrals, peaks) and 1e-3 (windows: a sample misses a window's peak by
/// up to `(ωdt)²/2` of it) above, never below.
#[test]
fn ringing_blocks_in_closed_form_or_muted() {
    let cases = [
        (1.0, 0.1, 50.0, 0.7),
        (0.3, 0.15, 40.0, 1.5),
        (2.0, 0.1, 300.0, 0.3),
        (0.5, 1.5, 200.0, 0.1),
        (0.05, 0.8, 30.0, 0.12),
    ];
    for (wc, zc, wo, zo) in cases {
        let b = 1.0;
        let (kp, ki, l, eta) = (2.0 * zc * wc * b, wc * wc * b, 2.0 * zo * wo, wo * wo * b);
        let name = format!("{wc} {zc} {wo} {zo}");
        let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
        check(&name, bounds64(&lp), references(b, kp, ki, l, eta), 5e-3);
        // windows longer than the whole response, and 20 s long (the walk's
        // 48 windows then outlast the ringing)
        let response = 40.0 / lp.spectrum().decay_rate;
        for tau in [2.0 * response, 20.0] {
            check_windows(&name, [b, kp, ki, l, eta], tau, f64::INFINITY, 1e-3);
        }
    }
}

/// Real slow blocks. A controller critically damped (a double pole, the
/// bandwidth tuning's default), nearly so on either side (a pair of real
/// poles 2e-9 apart, or a complex pair with `ω` of 4e-5) or overdamped,
/// under a faster observer: once the observer's part has died out, the
/// walk stops and the controller's part is summed in closed form (one zero
/// and one extremum at most, then geometric window sums). Integrals and
/// peaks against the quadrature within 1e-4, never below. Dwell-window
/// sums against window maxima of a propagation, never below: one window
/// longer than the response, in closed form, within 1e-5 (7.1e-6
/// measured, the reference's sampling); windows of `τ = 0.05/ω_c`, most of
/// them past the 48th and bounded by their mean plus their variation,
/// within 1e-2 (0.45 % measured). Sampled (`T = 0.01`, where stable):
/// against partial sums, and windows of `5/ω_c` against propagated samples
/// within 1e-6 (2.2e-9 measured).
#[test]
fn real_slow_blocks_in_closed_form() {
    for zc in [1.0, 1.0 + 1e-9, 1.0 - 1e-9, 1.3, 4.0] {
        for (wc, wo, zo) in [(1.0, 30.0, 0.8), (0.2, 5.0, 1.5), (3.0, 400.0, 0.3)] {
            let b = 0.5;
            let (kp, ki, l, eta) = (2.0 * zc * wc * b, wc * wc * b, 2.0 * zo * wo, wo * wo * b);
            let name = format!("ζ_c {zc}, ω_c {wc}, ω_o {wo}, ζ_o {zo}");
            let lp = ClosedLoop::new(b, kp, ki, l, eta).unwrap();
            check(&name, bounds64(&lp), references(b, kp, ki, l, eta), 5e-3);
            let response = 40.0 / lp.spectrum().decay_rate;
            for (tau, above) in [(0.05 / wc, 1e-2), (2.0 * response, 1e-5)] {
                check_windows(&name, [b, kp, ki, l, eta], tau, 2e7, above);
            }
            let t = 0.01;
            let sampled = SampledLoop::new(b, kp, ki, t, l * t, eta * t);
            let r = sampled.spectral_radius();
            // (ω_o = 400 at T = 0.01 is past the forward-Euler observer's
            // stability)
            if r.is_nan() || r >= 1.0 {
                continue;
            }
            let horizon = (35.0 / -r.ln()) as usize;
            check_sampled(&name, &sampled, kp, ki, horizon);
            let n = (5.0 / (wc * t)) as usize;
            for ratio in sampled_window_ratios(&sampled, (kp, ki), n, horizon) {
                assert!(
                    (1.0 - 1e-8..=1.0 + 1e-6).contains(&ratio),
                    "{name} sampled, N = {n}: windows {ratio} of the reference"
                );
            }
        }
    }
}

/// Sampled dwell-window sums `Σ_w max_{wN−1 ≤ m ≤ (w+1)N−1} |h_m|` against
/// the same sums over propagated samples (exact but for their rounding), on
/// loops whose slow block rings (closed-form windows once the fast block's
/// part has died out) or whose fast block is muted: within 1e-8 below and
/// 1e-4 above while the windows are summed one by one (in the walk or in
/// closed form; 1e-6 for a slow ring's hundreds of windows), 1e-2 above
/// where the response outlasts the walk's 48 windows (the rest is bounded
/// by each window's mean plus its variation, see `MAX_WINDOWS`: here
/// 1.4e-4 and 2.0e-3 above).
#[test]
fn sampled_windows_against_propagation() {
    for ([b, wc, wo, zc, zo], n, above) in [
        ([0.296, 2.59, 4.06, 1.58, 0.12], 314, 1e-4),
        ([40.9, 1.15, 5.63, 0.27, 0.67], 50, 1e-2),
        ([1.81, 0.294, 0.0162, 1.09, 0.13], 20_000, 1e-4),
        ([20.2, 0.001, 31.1, 0.62, 0.23], 314, 1e-2),
        // a slow ring losing 9 % a window: its windows past the walk's end
        // summed one by one in closed form (4e-12 above measured; 0.2 %
        // above when only 64 could be, the rest by their means and
        // variations)
        ([0.0369, 7.59, 0.112, 2.31, 0.261], 314, 1e-6),
    ] {
        let (sampled, (kp, ki)) = forward_euler([b, wc, wo, zc, zo]);
        let horizon = (35.0 / -sampled.spectral_radius().ln()) as usize;
        let ratios = sampled_window_ratios(&sampled, (kp, ki), n, horizon);
        for (k, ratio) in ratios.into_iter().enumerate() {
            assert!(
                (1.0 - 1e-8..=1.0 + above).contains(&ratio),
                "{b} {wc} {wo} {zc} {zo} N = {n}, row {k}: windows {ratio} of the reference"
            );
        }
    }
}

/// Loops with a block that turns `π/64` a sample or more, whose walk takes
/// the samples one by one (a recurrence between exact evaluations, its
/// drift bounded and added): an observer ringing at 0.33, 0.64 and 0.14
/// rad a sample over a controller of about its decay, one with a mode
/// alternating in sign (`μ ≈ −0.96`), one whose pair sits next to the
/// negative axis (`μ ≈ −0.9 ± 0.19i`), one whose controller alternates (`μ
/// ≈ −0.99`) for thousands of samples (not decoupled until decoupling
/// judged each pole pair by its own size), and two not decoupled, their
/// observer's poles on the controller's (0.1 and 0.2 rad a sample). Against
/// partial sums (integrals and peaks) and propagated window maxima: within
/// 1e-8 below (the references' own rounding) and 1e-5 above (integrals and
/// peaks) or 1e-4 (windows, `N = 100` and `314`). Measured: at most 2e-6
/// and 2.5e-5 above, both on the loop whose controller alternates, which
/// spends the walk's budget sample by sample and leaves the alternating
/// part to its envelopes (with a budget without end, 1.7e-7).
#[test]
fn fast_rings_sample_by_sample() {
    for [b, wc, wo, zc, zo] in [
        [1.163, 0.682, 33.26, 1.003, 0.1816],
        [2.135, 1.086, 62.45, 2.057, 0.3333],
        [1.922, 0.2498, 139.5, 1.808, 1.056],
        [6.672, 0.8594, 13.99, 2.969, 0.1646],
        [0.5, 0.8, 191.0, 0.8, 0.995],
        // a controller alternating (μ ≈ −0.99) for thousands of samples
        [0.05935, 55.16, 2.377, 1.670, 2.929],
        // not decoupled (the forward-Euler observer lands on the
        // controller's poles): the coupling functions carried too
        [1.0, 10.0, 10.0, 0.3, 0.35],
        [1.0, 20.0, 20.0, 0.1, 0.2],
    ] {
        let (sampled, (kp, ki)) = forward_euler([b, wc, wo, zc, zo]);
        let name = format!("{b} {wc} {wo} {zc} {zo}");
        let horizon = (35.0 / -sampled.spectral_radius().ln()) as usize;
        check_sampled_within(&name, &sampled, (kp, ki), horizon, 1e-5);
        for n in [100, 314] {
            for (k, ratio) in sampled_window_ratios(&sampled, (kp, ki), n, horizon)
                .into_iter()
                .enumerate()
            {
                assert!(
                    (1.0 - 1e-8..=1.0 + 1e-4).contains(&ratio),
                    "{name} N = {n}, row {k}: windows {ratio} of the reference"
                );
            }
        }
    }
}

/// A slow observer ring turning 2.27 rad a sample (`ρ = 0.99998`) under a
/// controller ringing at 0.12 rad, found by a hostile review: its walk runs
/// sample by sample to the end of its budget, past the 48 windows it would
/// sum one by one if they were met on the grid. Counting those too, the
/// rest came out 75 and 389 times the truth (`N = 50`, `314`); windows
/// closed inside the run no longer count, and the slow ring's closed form
/// sums the rest: within 1e-2 above (measured 5.6e-4 and 1.3e-4).
#[test]
fn windows_of_a_fast_turning_slow_ring() {
    let (b, kp, ki) = (
        5.753_960_660_488_328,
        5.153_876_098_394_283,
        791.146_985_453_639_6,
    );
    let (l1, l2) = (3.287_270_498_600_722_4, 1_891.459_039_233_976);
    let sampled: SampledLoop<f64> = SampledLoop::new(b, kp, ki, 0.01, l1, l2);
    let horizon = (35.0 / -sampled.spectral_radius().ln()) as usize;
    for n in [50, 314] {
        for (k, ratio) in sampled_window_ratios(&sampled, (kp, ki), n, horizon)
            .into_iter()
            .enumerate()
        {
            assert!(
                (1.0 - 1e-8..=1.0 + 1e-2).contains(&ratio),
                "N = {n}, row {k}: windows {ratio} of the reference"
            );
        }
    }
}

/// The window sums of a sampled loop's three impulse rows over windows of
/// `n` samples, the crate's (`block_norms` on the blocks of `Φ_d − I`)
/// over [`sampled_window_sums`] from `horizon` propagated samples.
fn sampled_window_ratios(
    sampled: &SampledLoop<f64>,
    (kp, ki): (f64, f64),
    n: usize,
    horizon: usize,
) -> [f64; 3] {
    let delta = sampled.matrix() - Matrix4::identity();
    let block = |i, j| delta.fixed_view::<2, 2>(i, j).into_owned();
    let rows = impulse_rows(kp, ki);
    let pairs = rows.map(|r| (r, Vector4::new(0.0, 0.0, 0.0, 1.0)));
    let blocks = [block(0, 0), block(0, 2), block(2, 2)];
    let got = ClosedLoop::block_norms(blocks, true, &pairs, Some((n as f64, 3))).unwrap();
    let want = sampled_window_sums(sampled, &rows.map(|r| [r[0], r[1], r[2], r[3]]), n, horizon);
    core::array::from_fn(|k| got[k][2] / want[k])
}

/// `Σ_w max_{wN−1 ≤ m ≤ (w+1)N−1} |h_m|` for the three impulse rows of a
/// sampled loop, from `horizon` propagated samples.
fn sampled_window_sums(
    sampled: &SampledLoop<f64>,
    rows: &[[f64; 4]; 3],
    n: usize,
    horizon: usize,
) -> [f64; 3] {
    let phi = arr(&sampled.matrix());
    let mut s = [0.0, 0.0, 0.0, 1.0];
    let (mut sums, mut peaks) = ([0.0; 3], [0.0_f64; 3]);
    for m in 0..horizon {
        let h: [f64; 3] = core::array::from_fn(|k| dot(&rows[k], &s).abs());
        for (peak, h) in peaks.iter_mut().zip(h) {
            *peak = peak.max(h);
        }
        // sample (w+1)N − 1 closes window w and opens window w + 1
        if (m + 1) % n == 0 {
            for (sum, peak) in sums.iter_mut().zip(&peaks) {
                *sum += peak;
            }
            peaks = h;
        }
        s = mul(&phi, &s);
    }
    core::array::from_fn(|k| sums[k] + peaks[k])
}

/// The impulse rows `x̃₂, e, u + d` of eq. 22's loop.
fn impulse_rows(kp: f64, ki: f64) -> [RowVector4<f64>; 3] {
    [
        RowVector4::new(0.0, 0.0, 0.0, 1.0),
        RowVector4::new(0.0, 1.0, 0.0, 0.0),
        RowVector4::new(ki, kp, 0.0, 1.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Dwell-window sums of random continuous loops against window maxima
    /// of a propagation sampled 400 times per period of the fastest mode
    /// (lower bounds of the truth up to `(ωdt)²/2`): never below, within
    /// 20 % above (windows past the 48th are bounded by their means plus
    /// their variations: 5.4 % measured here, 13 % by a probe on coinciding
    /// poles). This found windows up to 1 % below the truth: a zero just
    /// past the 48th window was counted before its mark.
    #[test]
    fn random_windows_are_bounded_from_above(
        lwc in -1.0..1.0_f64,
        lwo in -1.0..2.0_f64,
        zc in 0.1..2.0_f64,
        zo in 0.1..2.0_f64,
        ltau in -1.0..2.0_f64,
    ) {
        let (b, wc, wo, tau) = (1.0, 10f64.powf(lwc), 10f64.powf(lwo), 10f64.powf(ltau));
        let (kp, ki, l, eta) = (2.0 * zc * wc * b, wc * wc * b, 2.0 * zo * wo, wo * wo * b);
        let ratios = window_ratios([b, kp, ki, l, eta], tau, 400.0, 3e6);
        prop_assume!(ratios.is_some());
        for ratio in ratios.unwrap() {
            prop_assert!((1.0..=1.2).contains(&ratio), "{wc} {wo} {zc} {zo} τ = {tau}: {ratio}");
        }
    }

    /// The same for random sampled loops (`T = 0.01`, forward-Euler
    /// observer) against propagated samples, which are exact: never below
    /// (but for 1e-8 of rounding), within 20 % above (3.3 % measured by a
    /// probe); and their integrals
    /// and peaks against partial sums as in [`check_sampled`]. A loop that
    /// rings for more than 10 periods before its ringing falls to 1e-9
    /// (the forward-Euler observer can leave a discrete damping of 0.01)
    /// may spend the walk's budget: past it its bounds come from closed
    /// forms and the envelopes, valid but looser, and 5e-3 is asserted up
    /// to 100 periods (measured 6e-4: an observer at `ζ = 0.1` ringing 33
    /// periods over a slow overdamped controller), a factor of two beyond
    /// (measured 2.6e-2).
    #[test]
    fn random_sampled_loops_are_bounded_from_above(
        lb in -2.0..2.0_f64,
        lwc in -3.0..1.5_f64,
        lwo in -3.0..1.5_f64,
        zc in 0.1..3.0_f64,
        zo in 0.1..3.0_f64,
        ln in 0.0..4.0_f64,
    ) {
        let (b, wc, wo) = (10f64.powf(lb), 10f64.powf(lwc), 10f64.powf(lwo));
        let (sampled, (kp, ki)) = forward_euler([b, wc, wo, zc, zo]);
        let r = sampled.spectral_radius();
        prop_assume!(r < 1.0 && 35.0 / -r.ln() < 3e6);
        let horizon = (35.0 / -r.ln()) as usize;
        let name = format!("{b} {wc} {wo} {zc} {zo}");
        // periods of ringing down to 1e-9, of the ringiest mode
        let periods = sampled
            .matrix()
            .complex_eigenvalues()
            .iter()
            .filter(|z| z.im != 0.0 || z.re < 0.0)
            .map(|z| 20.7 / -z.norm().ln() * z.im.atan2(z.re).abs() / std::f64::consts::TAU)
            .fold(0.0, f64::max);
        let (above, windows_above) = if periods > 100.0 {
            (1.0, 1.0)
        } else if periods > 10.0 {
            (5e-3, 0.2)
        } else {
            (1e-4, 0.2)
        };
        check_sampled_within(&name, &sampled, (kp, ki), horizon, above);
        let n = 10f64.powf(ln) as usize + 1;
        for ratio in sampled_window_ratios(&sampled, (kp, ki), n, horizon) {
            prop_assert!((1.0 - 1e-8..=1.0 + windows_above).contains(&ratio), "{name} N = {n}: {ratio}");
        }
    }
}

/// Loops a hostile probe found with dwell-window sums below the truth (by
/// up to 8.2e-5): a minimum and a maximum of the tracking error inside one
/// grid step, unseen by the signs of its slope at the step's ends (a bump
/// where a ringing part's slope just overcomes a slow decay). The walk now
/// ends a step early where the cubic through the slopes dips to zero.
/// Against window maxima of a propagation sampled 4000 times per period
/// of the fastest mode (below the truth by at most `(ωdt)²/2 ≈ 1e-6`):
/// never below, within 1e-3 above.
#[test]
fn hidden_extremum_pairs_found_by_a_probe() {
    for ([b, kp, ki, l, eta], tau) in [
        (
            [
                1.0,
                1.0809773169825412,
                1.0,
                5.080801875393145,
                0.6418108769028128,
            ],
            2.3854492089119006,
        ),
        (
            [
                9.921833198781217e-2,
                1.8681957378885e-3,
                6.016188773995316e-5,
                3.680504122912711e-2,
                1.3952173236711093e-5,
            ],
            669.6294449919515,
        ),
        (
            [
                19.568475240090837,
                3.6987002788159398,
                0.5912195727502596,
                0.9218246898270794,
                0.3941068302277671,
            ],
            14.12432355541622,
        ),
    ] {
        let ratio = window_ratios([b, kp, ki, l, eta], tau, 4000.0, f64::INFINITY).unwrap()[1];
        assert!(
            (1.0..=1.0 + 1e-3).contains(&ratio),
            "{b} {kp} {ki} {l} {eta} τ = {tau}: {ratio}"
        );
    }
    // the sampled one (T = 1 ms, windows of 213 samples), against exact sums
    let sampled: SampledLoop<f64> = SampledLoop::new(
        4.7427179664609805e-2,
        8.31643150436419e-1,
        1.771030049371248e1,
        1e-3,
        2.4696115319362572e-1,
        7.062605855466783e-2,
    );
    let (kp, ki) = (8.31643150436419e-1, 1.771030049371248e1);
    let horizon = (35.0 / -sampled.spectral_radius().ln()) as usize;
    let ratio = sampled_window_ratios(&sampled, (kp, ki), 213, horizon)[1];
    assert!(
        (1.0 - 1e-12..=1.0 + 1e-3).contains(&ratio),
        "sampled: {ratio}"
    );
}

/// Windows of one sample (`N = 1`, a dwell between `T` and `2T`: each
/// window the two samples `w − 1` and `w`), found by scans of loops up
/// to 28 % below the truth (the walk's window sums, 2 %; then a bound whose
/// variation missed what sample-by-sample runs saw while windows were
/// open, 28 %; `N = 2` and `3` were above). The 2 % had a cause, found
/// later: the first boundary, sample 0, was never closed, so that a
/// sample-by-sample run from 0 closed none of its boundaries, and the
/// grid closed them past the last window summed one by one, whose mark
/// for the later windows' integral and variation then held samples after
/// it (the first loop below: 0.2 % below; its integral 4.7 % above). Now
/// the walk's sums, or `Σ|hₖ| + |h₀|/2 + Σ|hₖ₊₁ − hₖ|/2` (from `max(a, b)
/// = (a + b)/2 + |a − b|/2`) where that is less. The probes' worst loops
/// against propagated window maxima: never below, within 2 % above
/// (measured 1.0095; the bound alone had come to 1.96).
#[test]
fn windows_of_one_sample() {
    for g in [
        [
            9.539_044_315_965_757,
            17.605_507_377_655_435,
            9.047_791_101_555_104,
            0.054_653_232_174_274_716,
            0.060_566_757_022_068_31,
        ],
        [
            0.859_445_482_027_225_6,
            8.380_198_016_379_683,
            8.380_303_321_593_54,
            0.286_430_271_496_643,
            0.356_356_455_569_040_33,
        ],
        [
            0.013_637_799_358_018_314,
            49.012_987_927_241_504,
            9.424_641_514_233_446,
            0.060_105_220_087_869_46,
            0.084_218_278_954_664_44,
        ],
        [
            0.307_375_347_409_762_6,
            36.581_458_977_731_35,
            0.011_580_785_652_791_156,
            2.561_905_779_576_332,
            1.493_133_351_493_176_6,
        ],
        [
            0.516_065_002_943_126_5,
            46.433_497_386_718_834,
            14.976_166_486_132_215,
            1.948_664_636_231_293_4,
            0.633_280_943_349_888_8,
        ],
    ] {
        let (sampled, (kp, ki)) = forward_euler(g);
        let horizon = (80.0 / -sampled.spectral_radius().ln()) as usize;
        for n in [1, 2, 3] {
            for (k, ratio) in sampled_window_ratios(&sampled, (kp, ki), n, horizon)
                .into_iter()
                .enumerate()
            {
                assert!(
                    (1.0 - 1e-8..=1.02).contains(&ratio),
                    "{g:?} N = {n}, row {k}: {ratio}"
                );
            }
        }
    }
}
