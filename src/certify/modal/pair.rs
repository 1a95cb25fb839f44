//! The closed forms of a slow block with two real modes ([`Pair`]),
//! written so that they do not cancel as the modes coincide. One file per
//! kind of closed form, as for the ringing block (`ring`): they share only
//! the interface of [`Slow`](super::rest::Slow).

use super::cx::{self, exp};
use super::rest::{Wave, RING_WINDOWS};
use super::signal::Modal;

/// The slow block of a decoupled loop when its modes are real (sampled:
/// `μ = 1 + δ`, both positive). With `s₀ ≥ s₁` their exponents (`λ`, or
/// `ln μ` per sample), `c` the mean and `h = (s₀ − s₁)/2`, a signal's part
/// there, `k₀ p₀ + k₁ p₁`, is `e^{cx}(k₀ cosh hx + K sinh(hx)/h)` (`K =
/// k₁`; sampled `K = k₁ e^{−c} h/sinh h`, as `p₁ = (μ₀ᵏ − μ₁ᵏ)/(μ₀ − μ₁)`):
/// a form without cancellation however close the modes (`sinh(hx)/h → x`
/// as they coincide), evaluated as `e^{s₀x}(k₀(1 + v)/2 + K q(x))` with
/// `v = e^{−2hx}` and `q = (1 − v)/(2h)`.
///
/// Such a part has at most one zero, where `tanh(hx)/h = −k₀/K`, and one
/// extremum, where `tanh(hx)/h = −(c k₀ + K)/(c K + h² k₀)`, which comes
/// later; past it `|f|` falls, so each dwell window peaks at its start.
/// Its integral from `x` on (sampled: the tail sum) and its sum over
/// points `τ` apart are parts of the same form, whose coefficients are
/// geometric sums of the two modes ([`Pair::geometric`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Pair {
    /// index of the slow block's first function (0 or 2), of the other's
    pub(super) at: usize,
    pub(super) other: usize,
    /// the slower exponent, the mean, the half difference (`h ≥ 0`)
    pub(super) s0: f64,
    pub(super) c: f64,
    pub(super) h: f64,
    /// `K/k₁`
    pub(super) k1_scale: f64,
    pub(super) sampled: bool,
}

impl Pair {
    /// `(k₀, K)`.
    pub(super) fn wave(&self, m: &Modal) -> Wave {
        (m.k[self.at], m.k[self.at + 1] * self.k1_scale)
    }

    /// `(e^{s₀x}, v, q)` at `x ≥ 0`: `v = e^{−2hx}` and `q = (1 − v)/(2h)`
    /// (`x` at `h = 0`; at most `x`, rising), `1 − v` by `expm1` where it
    /// would cancel.
    fn terms(&self, x: f64) -> (f64, f64, f64) {
        let u = 2.0 * self.h * x;
        let (v, q) = if self.h == 0.0 {
            (1.0, x)
        } else if u < 0.5 {
            let w = -cx::exp_m1(-u);
            (1.0 - w, w / (2.0 * self.h))
        } else {
            let v = exp(-u);
            (v, (1.0 - v) / (2.0 * self.h))
        };
        (exp(self.s0 * x), v, q)
    }

    fn q(&self, x: f64) -> f64 {
        self.terms(x).2
    }

    /// `f(x)` and its rounding: the exponentials' arguments carry `ε·|s
    /// x|`, the rest a few `ε` of the size `e^{s₀x}(|k₀| + |K| q)`.
    fn eval(&self, (p, k): Wave, x: f64) -> (f64, f64) {
        let (e, v, q) = self.terms(x);
        let s1 = self.s0 - 2.0 * self.h;
        let size = e * (p.abs() + k.abs() * q);
        (
            e * (0.5 * p * (1.0 + v) + k * q),
            256.0 * f64::EPSILON * (2.0 - s1 * x) * size,
        )
    }

    fn value(&self, w: Wave, x: f64) -> f64 {
        self.eval(w, x).0
    }

    /// `|f(x)|` with its rounding.
    fn at(&self, w: Wave, x: f64) -> f64 {
        let (v, err) = self.eval(w, x);
        v.abs() + err
    }

    pub(super) fn err(&self, w: Wave, x: f64) -> f64 {
        self.eval(w, x).1
    }

    /// Where `tanh(hx)/h = r` (`x = r` at `h = 0`), if anywhere.
    fn solve(&self, r: f64) -> Option<f64> {
        let y = self.h * r;
        let x = if self.h == 0.0 {
            r
        } else if y.abs() < 1.0 {
            // atanh y = ln(1 + 2y/(1 − y))/2
            0.5 * cx::ln_1p(2.0 * y / (1.0 - y)) / self.h
        } else {
            f64::NAN
        };
        x.is_finite().then_some(x)
    }

    fn zero(&self, (p, k): Wave) -> Option<f64> {
        self.solve(-p / k)
    }

    fn turn(&self, (p, k): Wave) -> Option<f64> {
        let (c, h) = (self.c, self.h);
        self.solve(-(c * p + k) / (c * k + h * h * p))
    }

    /// From when on `|f|` falls: the extremum (sampled: two samples past
    /// it, whose computed time may be off by its rounding); never, should
    /// a zero have no extremum after it (not so in exact arithmetic).
    pub(super) fn settled(&self, w: Wave) -> f64 {
        match (self.zero(w), self.turn(w)) {
            (_, Some(x)) if self.sampled => cx::floor(x) + 2.0,
            (_, Some(x)) => x,
            (None, None) => f64::NEG_INFINITY,
            (Some(_), None) => f64::INFINITY,
        }
    }

    pub(super) fn decay_sum(&self) -> f64 {
        if self.sampled {
            1.0 / -cx::exp_m1(self.s0)
        } else {
            1.0 / -self.s0
        }
    }

    /// The part whose value at `x` is `Σ_{j≥0} f(x + jτ)` (`tau: Some(τ)`),
    /// or the tail from `x` on (`None`: `∫_x^∞ f`, sampled `Σ_{j≥x} f_j`).
    /// Each mode's share is geometric, `aᵢ = 1/(1 − e^{sᵢτ})` (`∫`:
    /// `−1/sᵢ`), so the coefficients are `k₀ m + K D` and `K m + k₀ h² D`
    /// with `m = (a₀ + a₁)/2` and `D = (a₀ − a₁)/(2h)`, the latter written
    /// without the difference.
    fn geometric(&self, (p, k): Wave, tau: Option<f64>) -> Wave {
        let s1 = self.s0 - 2.0 * self.h;
        let tau = match (tau, self.sampled) {
            (Some(tau), _) => tau,
            (None, true) => 1.0,
            (None, false) => {
                let (m, d) = (-self.c / (self.s0 * s1), 1.0 / (self.s0 * s1));
                return (p * m + k * d, k * m + p * self.h * self.h * d);
            }
        };
        let (g0, g1) = (-cx::exp_m1(self.s0 * tau), -cx::exp_m1(s1 * tau));
        let m = 0.5 * (1.0 / g0 + 1.0 / g1);
        let d = exp(self.s0 * tau) * self.q(tau) / (g0 * g1);
        (p * m + k * d, k * m + p * self.h * self.h * d)
    }

    /// The peak over `[t, end]`: at the ends or at the extremum (sampled:
    /// the samples around it).
    pub(super) fn sup_between(&self, w: Wave, t: f64, end: f64) -> f64 {
        let last = if end.is_finite() {
            self.at(w, end)
        } else {
            0.0
        };
        self.peak_between(w, (t, self.at(w, t)), (end, last), self.turn(w))
    }

    /// [`Pair::sup_between`] given `|f|` at both ends (with its rounding)
    /// and the extremum [`Pair::turn`]: the larger end, or the extremum's
    /// value (sampled: the samples around it) where it lies inside.
    fn peak_between(
        &self,
        w: Wave,
        (t, at_t): (f64, f64),
        (end, at_end): (f64, f64),
        turn: Option<f64>,
    ) -> f64 {
        let mut best = at_t.max(at_end);
        if let Some(x) = turn {
            if self.sampled {
                let k = cx::floor(x);
                for k in [k - 1.0, k, k + 1.0, k + 2.0] {
                    if k >= t && k <= end {
                        best = best.max(self.at(w, k));
                    }
                }
            } else if x >= t && x <= end {
                best = best.max(self.at(w, x));
            }
        }
        best
    }

    /// `∫_t^∞ |f|` (sampled: `Σ_{k≥t} |f_k|`) from the tail `T`, split at
    /// the zero `z`: `|T(t) − T(z)| + |T(z)|`. Every split gives at most
    /// the truth (the triangle inequality) and the zero's gives it: the
    /// most over the candidates around the computed zero (sampled: the
    /// first sample past it, give or take one).
    pub(super) fn l1_from(&self, w: Wave, t: f64) -> f64 {
        let tail = self.geometric(w, None);
        let at_t = self.value(tail, t);
        let mut best = at_t.abs();
        let mut err = self.err(tail, t);
        let mut split = |z: f64| {
            let at_z = self.value(tail, z);
            best = best.max((at_t - at_z).abs() + at_z.abs());
            err = err.max(self.err(tail, z));
        };
        if let Some(z) = self.zero(w) {
            if self.sampled {
                let k = cx::ceil(z);
                for k in [k - 1.0, k, k + 1.0] {
                    if k > t {
                        split(k);
                    }
                }
            } else if z > t {
                split(z);
            }
        }
        best + 3.0 * err
    }

    /// `Σ` over the windows `[x₀ + jτ, x₀ + (j+1)τ]`, `j ≥ 0`, of the peak
    /// in each (sampled: over the samples, `τ = N`): one by one until
    /// `|f|` falls, then each at its start, a geometric sum of one sign;
    /// should `|f|` still rise after [`RING_WINDOWS`] windows, the rest is
    /// bounded by [`Pair::windows_rest`].
    pub(super) fn windows(&self, w: Wave, x0: f64, tau: f64) -> f64 {
        let (settled, turn) = (self.settled(w), self.turn(w));
        let (mut sum, mut x, mut at_x) = (0.0, x0, self.at(w, x0));
        for _ in 0..RING_WINDOWS {
            if x >= settled {
                break;
            }
            // (a window's end opens the next)
            let end = x + tau;
            let at_end = self.at(w, end);
            sum += self.peak_between(w, (x, at_x), (end, at_end), turn);
            (x, at_x) = (end, at_end);
        }
        if x >= settled {
            let g = self.geometric(w, Some(tau));
            sum + self.at(g, x)
        } else {
            sum + self.windows_rest(w, x, tau)
        }
    }

    /// A bound on the windows from `x` on: the one at `y` peaks at most at
    /// `e^{s₀y}(|k₀| + |K| q(y + τ))`, and `q(y + τ) ≤ q(x + τ) + y − x`.
    pub(super) fn windows_rest(&self, w: Wave, x: f64, tau: f64) -> f64 {
        let (p, k) = w;
        let g = -cx::exp_m1(self.s0 * tau);
        let first = (p.abs() + k.abs() * self.q(x + tau)) / g;
        let ramp = k.abs() * tau * exp(self.s0 * tau) / (g * g);
        exp(self.s0 * x) * (first + ramp) + self.err(w, x) / g
    }
}
