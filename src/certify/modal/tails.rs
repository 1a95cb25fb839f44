//! The envelopes of the eight functions from a given time on
//! (`K tⁿe^{−at}/n!`, sampled `K C(k, n)ρ^{k−n}`): the bound past the grid
//! that every loop has, kept apart from the closed forms that tighten it
//! where a block has one.

use super::cx::{self, exp};
use super::signal::{Block, Loop, Time};

impl Loop {
    /// `(sup, sum)` from `t` on of each of the eight functions: the least
    /// over several valid envelopes `K·tⁿ/n!·e^{−at}` (or `K·C(k, n)·ρ^{k−n}`).
    /// The coupling functions have, besides the plain convolution of the
    /// blocks' envelopes, one that integrates out the faster block: with
    /// `g` the gap between the decay rates, `|ψ(t)| ≤ K_f K_s/g^{n_f+1} ·
    /// t^{n_s}/n_s! e^{−a_s t}` (sampled: `g = ρ_s − ρ_f`), which stays tight
    /// when the two blocks' time scales are far apart.
    pub(crate) fn tails(&self, t: f64) -> [(f64, f64); 8] {
        let (a, d) = (&self.a, &self.d);
        let p0 = |_: &Block| [(1.0, 0u32), (1.0, 0)];
        let p1 = |b: &Block| [(1.0, 1u32), (b.pc, 0)];
        // e^{−at} for each decay rate used (the blocks'; the slower one is
        // the convolutions'), computed once
        let decay = match self.time {
            Time::Continuous => [exp(-a.rate * t), exp(-d.rate * t)],
            Time::Sampled => [0.0; 2],
        };
        let tail = |k: f64, n: u32, b: (f64, f64)| match self.time {
            Time::Continuous => {
                let e = if b.0 == a.rate { decay[0] } else { decay[1] };
                tail_continuous(k, n, b.0, t, e)
            }
            Time::Sampled => tail_sampled(k, n, b.0, t),
        };
        let least = |x: (f64, f64), y: (f64, f64)| (x.0.min(y.0), x.1.min(y.1));
        let none = (f64::INFINITY, f64::INFINITY);
        let single = |forms: [(f64, u32); 2], b: &Block| {
            forms
                .iter()
                .fold(none, |acc, &(k, n)| least(acc, tail(k, n, (b.rate, b.rho))))
        };
        let slow = if a.rate <= d.rate { a } else { d };
        let (fast, fast_is_a) = if a.rate <= d.rate {
            (d, false)
        } else {
            (a, true)
        };
        let gap = match self.time {
            Time::Continuous => fast.rate - slow.rate,
            Time::Sampled => slow.rho - fast.rho,
        };
        let conv = |x: [(f64, u32); 2], y: [(f64, u32); 2]| {
            let mut acc = none;
            for &(kx, nx) in &x {
                for &(ky, ny) in &y {
                    acc = least(acc, tail(kx * ky, nx + ny + 1, (slow.rate, slow.rho)));
                    if gap > 0.0 {
                        let (nf, ns) = if fast_is_a { (nx, ny) } else { (ny, nx) };
                        let k = kx * ky / cx::powi(gap, nf as i32 + 1);
                        acc = least(acc, tail(k, ns, (slow.rate, slow.rho)));
                    }
                }
            }
            acc
        };
        let blocks = [
            single(p0(a), a),
            single(p1(a), a),
            single(p0(d), d),
            single(p1(d), d),
        ];
        if self.decoupled.is_some() {
            // the decoupled form's signals have no coupling functions
            let [w, x, y, z] = blocks;
            return [w, x, y, z, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
        }
        let [w, x, y, z] = blocks;
        [
            w,
            x,
            y,
            z,
            conv(p0(a), p0(d)),
            conv(p0(a), p1(d)),
            conv(p1(a), p0(d)),
            conv(p1(a), p1(d)),
        ]
    }

    /// Whether every envelope of [`Loop::tails`] falls from `t` on (their
    /// `tⁿe^{−at}` past `n/a`, at most `n = 3` at the slowest rate; sampled
    /// `C(k, n)ρ^{k−n}` past `(n + 1)/(1 − ρ)`), so that their integrals are
    /// those of their running peaks.
    pub(super) fn envelopes_fall(&self, t: f64) -> bool {
        let slow = self.a.rate.min(self.d.rate);
        match self.time {
            Time::Continuous => t * slow >= 3.0,
            Time::Sampled => t * -cx::exp_m1(-slow) >= 4.0,
        }
    }

    /// For a decoupled loop whose blocks' `p₁` have an envelope without a
    /// power of time (`pc` finite), the envelopes of [`Loop::tails`] from
    /// `t` on that do not rise, `e^{−at}` (sampled `ρᵏ`) times `1` or `pc`:
    /// what [`Loop::envelopes_fall`] grants the envelopes only once their
    /// powers of time are past their peaks.
    pub(super) fn falling_tails(&self, t: f64) -> Option<[(f64, f64); 8]> {
        self.decoupled?;
        let (a, d) = (&self.a, &self.d);
        if !(a.pc.is_finite() && d.pc.is_finite()) {
            return None;
        }
        let tail = |b: &Block, k: f64| match self.time {
            Time::Continuous => tail_continuous(k, 0, b.rate, t, exp(-b.rate * t)),
            Time::Sampled => tail_sampled(k, 0, b.rate, t),
        };
        let zero = (0.0, 0.0);
        Some([
            tail(a, 1.0),
            tail(a, a.pc),
            tail(d, 1.0),
            tail(d, d.pc),
            zero,
            zero,
            zero,
            zero,
        ])
    }
}

/// `(sup_{s≥t}, ∫_t^∞)` of `K sⁿ/n! e^{−as}`, given `e_at = e^{−at}`.
fn tail_continuous(k: f64, n: u32, a: f64, t: f64, e_at: f64) -> (f64, f64) {
    let nf = f64::from(n);
    let g = |s: f64, e: f64| {
        let mut v = k * e;
        for i in 1..=n {
            v *= s / f64::from(i);
        }
        v
    };
    let sup = if t * a >= nf {
        g(t, e_at)
    } else {
        g(nf / a, exp(-a * (nf / a)))
    };
    // ∫_t^∞ sⁿ/n! e^{−as} ds = e^{−at} Σ_{j≤n} tʲ/j! a^{−(n−j+1)}
    let mut sum = 0.0;
    let mut tj = 1.0;
    for j in 0..=n {
        if j > 0 {
            tj *= t / f64::from(j);
        }
        sum += tj / cx::powi(a, (n - j + 1) as i32);
    }
    (sup, k * e_at * sum)
}

/// `(sup_{j≥k}, Σ_{j≥k})` of `K C(j, n) ρ^{j−n}` (`a = −ln ρ`): past the
/// peak (`k ≥ (n + 1)/(1 − ρ)`, and for `n = 0` from the start) the first
/// term and a geometric sum of the ratio there; before it, the whole
/// sequence's sum and the peak of `xⁿρ^{x−n}/n!` over real `x`.
pub(super) fn tail_sampled(kc: f64, n: u32, a: f64, k: f64) -> (f64, f64) {
    let nf = f64::from(n);
    let g = -cx::exp_m1(-a); // 1 − ρ
    if n == 0 {
        // never rising: `ρᵏ`, and its sum by `1 − ρ` without cancellation
        let first = kc * exp(-k * a);
        return (first, first / g);
    }
    if k * g < nf + 1.0 {
        // whole sequence: Σ C(j, n) ρ^{j−n} = (1 − ρ)^{−n−1}; the peak, by
        // C(j, n) ≤ jⁿ/n!, at most (n/(ea))ⁿ ρ^{−n}/n! (at x = n/a)
        let total = kc / cx::powi(g, n as i32 + 1);
        let mut peak = exp(nf * (cx::ln(nf / a) - 1.0) + nf * a);
        for i in 1..=n {
            peak /= f64::from(i);
        }
        return (total.min(kc * peak), total);
    }
    let mut binom = 1.0;
    for i in 0..n {
        binom *= (k - f64::from(i)) / f64::from(i + 1);
    }
    let first = kc * binom * exp(-(k - nf) * a);
    // the ratio of the terms from k on is at most q = (k + 1)ρ/(k + 1 − n),
    // and 1 − q = ((k + 1)(1 − ρ) − n)/(k + 1 − n) without its cancellation
    let one_less = ((k + 1.0) * g - nf) / (k + 1.0 - nf);
    (first, first / one_less)
}
