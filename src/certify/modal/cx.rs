//! f64 elementary functions (through nalgebra's libm-backed traits, so they
//! exist without std) and the few complex operations the divided
//! differences need.

use core::ops::{Add, Div, Mul, Sub};

use nalgebra::{ComplexField, RealField};

pub(crate) fn exp(x: f64) -> f64 {
    <f64 as ComplexField>::exp(x)
}

pub(crate) fn ln(x: f64) -> f64 {
    <f64 as ComplexField>::ln(x)
}

pub(crate) fn exp_m1(x: f64) -> f64 {
    <f64 as ComplexField>::exp_m1(x)
}

pub(crate) fn ceil(x: f64) -> f64 {
    <f64 as ComplexField>::ceil(x)
}

pub(crate) fn sqrt(x: f64) -> f64 {
    <f64 as ComplexField>::sqrt(x)
}

pub(crate) fn floor(x: f64) -> f64 {
    <f64 as ComplexField>::floor(x)
}

pub(crate) fn log2(x: f64) -> f64 {
    <f64 as ComplexField>::log2(x)
}

pub(crate) fn ln_1p(x: f64) -> f64 {
    <f64 as ComplexField>::ln_1p(x)
}

/// `√(x² + y²)`: by the squares where neither can overflow nor the larger
/// underflow (within an ε of the libm call, which guards its scaling at
/// some 50 instructions a call, and the certificates take a few hundred a
/// call), else by libm.
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    let top = x.abs().max(y.abs());
    if top > 1e-150 && top < 1e150 {
        sqrt(x * x + y * y)
    } else {
        <f64 as ComplexField>::hypot(x, y)
    }
}

pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    <f64 as ComplexField>::sin_cos(x)
}

pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    <f64 as RealField>::atan2(y, x)
}

pub(crate) fn powi(x: f64, n: i32) -> f64 {
    <f64 as ComplexField>::powi(x, n)
}

/// A complex number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct C {
    pub(crate) re: f64,
    pub(crate) im: f64,
}

impl C {
    pub(crate) const ZERO: Self = Self { re: 0.0, im: 0.0 };
    pub(crate) const ONE: Self = Self { re: 1.0, im: 0.0 };

    pub(crate) const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    pub(crate) fn abs(self) -> f64 {
        hypot(self.re, self.im)
    }

    pub(crate) fn scale(self, k: f64) -> Self {
        Self::new(self.re * k, self.im * k)
    }

    /// `e^{z t}`.
    pub(crate) fn exp_t(self, t: f64) -> Self {
        let m = exp(self.re * t);
        if self.im == 0.0 {
            return Self::new(m, 0.0);
        }
        let (s, c) = sin_cos(self.im * t);
        Self::new(m * c, m * s)
    }

    /// `(1 + δ)ᵏ` for `δ = self` and an integer `k ≥ 0`, with `ln(1 + δ)`
    /// through `ln_1p` so that a node within 1e-9 of one keeps its digits.
    /// A real node keeps its exact sign (an alternating mode stays exact).
    pub(crate) fn pow1p(self, k: u64) -> Self {
        if k == 0 {
            return Self::ONE;
        }
        self.pow1p_form().pow(k)
    }

    /// What [`C::pow1p`] computes of `δ` before it takes the power: the
    /// logarithm of `1 + δ`, once per node instead of once per sample.
    pub(crate) fn pow1p_form(self) -> Pow1p {
        if self.im == 0.0 {
            let x = 1.0 + self.re;
            if x == 0.0 {
                return Pow1p::Zero;
            }
            let log = if x > 0.0 { ln_1p(self.re) } else { ln(-x) };
            return Pow1p::Real {
                log,
                alternating: x < 0.0,
            };
        }
        let (log_r, arg) = self.log1p();
        // near the negative axis `arg` is about ±π, and `k·arg` carries an
        // absolute error of `k·ε·π`, which a conjugate pair's divided
        // difference `Im (1 + δ)ᵏ / Im δ` divides by the small `Im δ` (1e-8
        // of it for `1 + δ = −0.5 ± 2e-8 i`, found by a probe): the angle
        // of `−(1 + δ)` instead, and the sign `(−1)ᵏ`
        let x = 1.0 + self.re;
        if x < 0.0 {
            return Pow1p::Complex {
                log_r,
                arg: atan2(-self.im, -x),
                alternating: true,
            };
        }
        Pow1p::Complex {
            log_r,
            arg,
            alternating: false,
        }
    }

    /// `(ln|1 + δ|, arg(1 + δ))`, accurate for small `δ`.
    pub(crate) fn log1p(self) -> (f64, f64) {
        let (x, y) = (self.re, self.im);
        // |1 + δ|² − 1 = 2x + x² + y²
        (0.5 * ln_1p(2.0 * x + x * x + y * y), atan2(y, 1.0 + x))
    }
}

/// `e^z − 1` for a small `z = x + iy` (`|y| < π/2`), without cancellation:
/// `expm1(x) cos y − sin²y/(1 + cos y)` (the second term is `1 − cos y`)
/// and `eˣ sin y`, each within a few ε of the modulus.
pub(crate) fn exp_m1_c(z: C) -> C {
    let e = exp_m1(z.re);
    let (s, c) = sin_cos(z.im);
    C::new(e * c - s * s / (1.0 + c), (1.0 + e) * s)
}

/// `zᵏ[z_a, z_b]` for two complex nodes close on the scale of the power
/// (`k|z_a − z_b| ≤ |z_b|/4`, say), given as `δ = z − 1`, from `z_bᵏ`:
/// `z_b^{k−1}((1 + w)ᵏ − 1)/w` with `w = (δ_a − δ_b)/(1 + δ_b)`, the power
/// through `ln(1 + w)` and `e^{·} − 1`, so that it does not cancel however
/// close the nodes ([`C::log1p`], [`exp_m1_c`]); within some 16 ε of the
/// modulus. `None` for a node at zero.
pub(crate) fn near_pow_pair(da: C, db: C, k: u64, pow_b: C) -> Option<C> {
    let zb = C::ONE + db;
    if zb == C::ZERO || k == 0 {
        return None;
    }
    let w = (da - db) / zb;
    let n = k as f64;
    let ratio = if w == C::ZERO {
        C::new(n, 0.0)
    } else {
        let (log_r, arg) = w.log1p();
        let z = C::new(log_r * n, arg * n);
        // (the nodes far apart on the power's scale: not this form's case)
        if !(z.re.abs() <= 1.0 && z.im.abs() <= 1.0) {
            return None;
        }
        exp_m1_c(z) / w
    };
    Some(pow_b / zb * ratio)
}

/// `1 + δ` in logarithmic form, for its powers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Pow1p {
    /// `1 + δ = 0`
    Zero,
    /// `1 + δ = ±e^{log}` (negative when `alternating`)
    Real { log: f64, alternating: bool },
    /// `1 + δ = ±e^{log_r + i·arg}` (negative when `alternating`)
    Complex {
        log_r: f64,
        arg: f64,
        alternating: bool,
    },
}

impl Pow1p {
    /// `(1 + δ)ᵏ`, exactly as [`C::pow1p`] computes it.
    pub(crate) fn pow(&self, k: u64) -> C {
        if k == 0 {
            return C::ONE;
        }
        let n = k as f64;
        match *self {
            Pow1p::Zero => C::ZERO,
            Pow1p::Real { log, alternating } => {
                let m = exp(n * log);
                let negative = alternating && k % 2 == 1;
                C::new(if negative { -m } else { m }, 0.0)
            }
            Pow1p::Complex {
                log_r,
                arg,
                alternating,
            } => {
                let m = exp(n * log_r);
                let m = if alternating && k % 2 == 1 { -m } else { m };
                let (s, c) = sin_cos(n * arg);
                C::new(m * c, m * s)
            }
        }
    }
}

impl Add for C {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for C {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for C {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Div for C {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        // Smith's algorithm: no overflow from squaring the divisor
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Self::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Self::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
}

/// `e^{zt}[hi, lo]` for real `hi ≥ lo` given `e_hi = e^{hi·t}`:
/// `e^{hi·t}·(1 − e^{−gap·t})/gap` through `expm1`.
pub(crate) fn pair_exp(hi: f64, lo: f64, e_hi: f64, t: f64) -> f64 {
    let gap = hi - lo;
    if gap == 0.0 {
        t * e_hi
    } else {
        e_hi * -exp_m1(-gap * t) / gap
    }
}

/// A real pair's powers in closed form (the sampled case of [`pair`]), with
/// what does not depend on `k` computed once. The nodes' own logarithmic
/// forms are not kept here but passed to [`PowPair::at`]: the divided
/// differences hold them once per node (a pair's copy would double the
/// loop's size, see `dd::Subset`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PowPair {
    gap: f64,
    /// `ln(x/y) = ln1p(gap/y)` when `x = 1 + hi` and `y = 1 + lo` are both
    /// positive
    log_ratio: Option<f64>,
}

impl PowPair {
    /// The pair `hi ≥ lo` (nodes minus one).
    pub(crate) fn new(hi: f64, lo: f64) -> Self {
        let gap = hi - lo;
        let (x, y) = (1.0 + hi, 1.0 + lo);
        Self {
            gap,
            log_ratio: (x > 0.0 && y > 0.0).then(|| ln_1p(gap / y)),
        }
    }

    /// `zᵏ[hi, lo]`, or `None` when the nodes straddle zero, given the
    /// powers `(xᵏ, yᵏ)` of the pair (in the order given to
    /// [`PowPair::new`]) and the lower node's [`C::pow1p_form`].
    pub(crate) fn at(&self, k: u64, lo: &Pow1p, (x_k, y_k): (f64, f64)) -> Option<f64> {
        let gap = self.gap;
        Some(if k == 0 {
            0.0
        } else if gap == 0.0 {
            (k as f64) * lo.pow(k - 1).re
        } else if let Some(l) = self.log_ratio {
            // y^k ((x/y)^k − 1) over x − y, with ln(x/y) = ln1p(gap/y),
            // where the powers are close; directly where they are not
            let log_ratio = (k as f64) * l;
            if log_ratio <= 1.0 {
                y_k * exp_m1(log_ratio) / gap
            } else {
                (x_k - y_k) / gap
            }
        } else {
            return None;
        })
    }
}

/// What the divided differences need of a number: the complex numbers, and
/// the reals as a fast path when every node is real.
pub(crate) trait Scalar:
    Copy + PartialEq + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    const ZERO: Self;
    const ONE: Self;
    fn scale(self, k: f64) -> Self;
    /// `e^{zt}`
    fn exp_t(self, t: f64) -> Self;
    /// `(1 + z)ᵏ`
    fn pow1p(self, k: u64) -> Self;
    /// `(1 + z)` in the logarithmic form of [`Pow1p`]
    fn pow1p_form(self) -> Pow1p;
    /// the value of a power taken in [`Pow1p`] form
    fn from_c(c: C) -> Self;
    fn modulus(self) -> f64;
    fn conj(self) -> Self;
    fn real(self) -> f64;
    fn is_real(self) -> bool;
    fn from_real(x: f64) -> Self;
    fn imag(self) -> f64;
}

/// `f[a, b]` in closed form, without cancellation, when the pair is real or
/// a conjugate pair: for `e^{zt}`, `e^{bt}·t·φ₁((a−b)t)` through `expm1`, or
/// `e^{σt} sin(ωt)/ω`; for `(1 + z)ᵏ`, `(1+b)ᵏ expm1(k ln((1+a)/(1+b)))/(a − b)`
/// (both of one sign), or `Im (1+a)ᵏ / Im a`. `None` for any other pair.
pub(crate) fn pair<S: Scalar>(a: S, b: S, exp_kernel: Option<f64>, k: u64) -> Option<S> {
    if a.is_real() && b.is_real() {
        let (hi, lo) = if a.real() >= b.real() {
            (a.real(), b.real())
        } else {
            (b.real(), a.real())
        };
        return Some(S::from_real(match exp_kernel {
            Some(t) => pair_exp(hi, lo, exp(hi * t), t),
            None => {
                let (x, y) = (C::new(hi, 0.0).pow1p_form(), C::new(lo, 0.0).pow1p_form());
                return PowPair::new(hi, lo)
                    .at(k, &y, (x.pow(k).re, y.pow(k).re))
                    .map(S::from_real);
            }
        }));
    }
    if a == b.conj() && a.imag() != 0.0 {
        let w = a.imag();
        return Some(S::from_real(match exp_kernel {
            Some(t) => {
                let (sn, _) = sin_cos(w * t);
                exp(a.real() * t) * sn / w
            }
            None => C::new(a.real(), w).pow1p(k).im / w,
        }));
    }
    None
}

impl Scalar for C {
    const ZERO: Self = C::ZERO;
    const ONE: Self = C::ONE;
    fn scale(self, k: f64) -> Self {
        C::scale(self, k)
    }
    fn exp_t(self, t: f64) -> Self {
        C::exp_t(self, t)
    }
    fn pow1p(self, k: u64) -> Self {
        C::pow1p(self, k)
    }
    fn pow1p_form(self) -> Pow1p {
        C::pow1p_form(self)
    }
    fn from_c(c: C) -> Self {
        c
    }
    fn modulus(self) -> f64 {
        self.abs()
    }
    fn conj(self) -> Self {
        C::new(self.re, -self.im)
    }
    fn real(self) -> f64 {
        self.re
    }
    fn is_real(self) -> bool {
        self.im == 0.0
    }
    fn from_real(x: f64) -> Self {
        C::new(x, 0.0)
    }
    fn imag(self) -> f64 {
        self.im
    }
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    fn scale(self, k: f64) -> Self {
        self * k
    }
    fn exp_t(self, t: f64) -> Self {
        exp(self * t)
    }
    fn pow1p(self, k: u64) -> Self {
        C::new(self, 0.0).pow1p(k).re
    }
    fn pow1p_form(self) -> Pow1p {
        C::new(self, 0.0).pow1p_form()
    }
    fn from_c(c: C) -> Self {
        c.re
    }
    fn modulus(self) -> f64 {
        self.abs()
    }
    fn conj(self) -> Self {
        self
    }
    fn real(self) -> f64 {
        self
    }
    fn is_real(self) -> bool {
        true
    }
    fn from_real(x: f64) -> Self {
        x
    }
    fn imag(self) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `zᵏ[z_a, z_b] = Σ_{j<k} z_aʲ z_b^{k−1−j}` by the recurrence `f ←
    /// z_a f + z_bⁱ`: every term of one sign and size for close nodes, so it
    /// is within `k·ε` of the truth, a reference that shares nothing with
    /// the logarithmic form.
    fn by_sum(za: C, zb: C, k: u64) -> C {
        let (mut f, mut pb) = (C::ZERO, C::ONE);
        for _ in 0..k {
            f = f * za + pb;
            pb = pb * zb;
        }
        f
    }

    #[test]
    fn near_pow_pair_matches_the_sum_of_its_terms() {
        let mut checked = 0;
        for db in [
            C::new(-0.01, 0.05),
            C::new(-1e-4, 0.0089),
            C::new(-0.3, -0.4),
            C::new(-2e-6, 1e-3),
        ] {
            for gap in [0.0, 1e-14, 1e-9, 1e-6, 1e-4, 3e-3] {
                for (dir, k) in [
                    (C::new(0.6, 0.8), 1),
                    (C::new(-1.0, 0.0), 7),
                    (C::new(0.0, 1.0), 300),
                    (C::new(0.28, -0.96), 2000),
                ] {
                    let da = db + dir.scale(gap);
                    let zb = C::ONE + db;
                    // the form's case: the nodes close on the power's scale
                    if (k as f64) * gap > 0.25 * zb.abs() {
                        continue;
                    }
                    let pow_b = db.pow1p(k);
                    let Some(v) = near_pow_pair(da, db, k, pow_b) else {
                        panic!("{da:?} {db:?} {k}: refused");
                    };
                    let want = by_sum(C::ONE + da, zb, k);
                    let err = (v - want).abs() / want.abs();
                    assert!(
                        err < 1e-13 + (k as f64) * 4.0 * f64::EPSILON,
                        "{da:?} {db:?} {k}: {err:e}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 60, "{checked}");
    }
}
