//! Robustness margins of one channel's loop as it runs: gain (up and down),
//! phase, delay and disk margins, at the samples, worst over a range of
//! true inertia.
//!
//! # The loop broken at the plant input
//! At sample `k` the controller reads `yₖ`, forms `eₖ = r − yₖ`, the
//! integral `Iₖ = Iₖ₋₁ + T eₖ` (which includes the current error) and
//! `uₖ = −x̂₂ₖ + kP eₖ + kI Iₖ` (eqs. 18-21), then advances its observer
//! with the input it applied, `x̂₁ₖ₊₁ = x̂₁ₖ + (T/b)(x̂₂ₖ + uₖ) + l₁(yₖ − x̂₁ₖ)`,
//! `x̂₂ₖ₊₁ = x̂₂ₖ + l₂(yₖ − x̂₁ₖ)` (eq. 17 as discretized, forward Euler or
//! zero-order hold: both are this recursion with their own `l₁, l₂`). The
//! observer is fed the controller's own command, so an actuator delay or a
//! gain error acts outside it. In `w = z − 1`, with `a = kP + kI T`,
//! `c = kI T` and `g = l₂T/b`, the controller is `u = −K(z) y` with
//!
//! ```text
//! K = [(a w + c)(w² + l₁w + g) + l₂w²] / (w²(w + l₁))
//! ```
//!
//! and the plant `b_p ẏ = u` sampled with a held input is `T/(b_p w)`, so
//! the loop is `L = κ L₀`, `κ = b/b_p`, with
//!
//! ```text
//! L₀(z) = (T/b) [(a w + c)(w² + l₁w + g) + l₂w²] / (w³(w + l₁))
//! ```
//!
//! (its characteristic polynomial `w³(w + l₁) + κ(T/b)[…]` is the one of
//! [`AdrcConfig::inertia_margins`]). A PI channel has `L₀ = (T/b)(a w + c)/w²`.
//! A range of true inertia `[lo, hi]` is the gain range `κ ∈ [b/hi, b/lo]`;
//! each margin below is the worst over it, for an inertia that is constant
//! during a run.
//!
//! # A declared actuator
//! With [`Actuator`](crate::Actuator) `{ delay: d, lag: τ }` the running
//! controller feeds its observer the mean input acting on the plant over
//! the coming period, `āₖ = F(z) uₖ`, `F = z^{−d} R/Q` with `Q = w + ε`,
//! `R = μw + ε` (`ε = 1 − e^{−T/τ}`, `μ = 1 − ετ/T`; `Q = R = 1` without a
//! lag), and the plant moves by `yₖ₊₁ = yₖ + (T/b_p) āₖ`. Solving the
//! observer for `x̂₂ = l₂(w y − (T/b)ā)/P`, `P = w² + l₁w + g`, gives the
//! controller `u = −K_a y` with
//!
//! ```text
//! K_a = [(a w + c)P + l₂w²] / (w (P − g F))
//! ```
//!
//! and the loop broken at the plant input (after the actuator path, so that
//! every margin is what is left *beyond* the declared delay and lag: an
//! extra gain, phase or delay there multiplies `F K_a T/(b_p w)`) is
//! `L = κ L₀` with
//!
//! ```text
//! L₀ = (T/b) R [(a w + c)P + l₂w²] / (w² (P (1 + w)^d Q − g R))
//! ```
//!
//! (`z^d` and `Q` cancel from the numerator). The bracket vanishes at
//! `w = 0`, so the denominator is `w³ D_r(w)` of degree `5 + d` (`4 + d`
//! without a lag), up to 13; the polynomials in `σ` below then reach degree
//! `4(5 + d)`. With `d = 0` and no lag it is the loop above, and the ideal
//! actuator keeps the degree-4 computation as it was. Stability at the
//! lightest robot is decided for any degree by Routh's array of the
//! polynomial mapped from the circle to the half plane (`w = 2x/(1 − x)`),
//! formed in the `w` basis. The `w` basis loses accuracy towards `θ = π`
//! as the degree grows (the powers of `1 + w` cancel there, by up to
//! `3^d` in a coefficient): at the delays tested (1 to 4) the margins agree
//! with the independent sweep to its own resolution.
//!
//! # How the crossings are found
//! On the unit circle `z = e^{jθ}`, `w = 2σ e^{jφ}` with `σ = sin(θ/2)` and
//! `φ = (θ + π)/2`, so for polynomials `A`, `B` in `w` the real part of
//! `A(w) B(w)*` is a polynomial in `σ`, and its imaginary part is `cos(θ/2)`
//! times one (`cos mφ`, `sin mφ / sin φ` are Chebyshev polynomials in
//! `cos φ = −σ`). Written in `w` and `σ`, the coefficients are sums of
//! products of the gains without the cancellation that `cos θ` near 1 would
//! bring (a slow loop's crossings are at `θ ≈ 10⁻³`). Every condition below
//! is then a polynomial equation in `σ ∈ (0, 1]`, and its real roots are
//! isolated between the roots of its derivative (found the same way,
//! recursively), so in exact arithmetic none is missed:
//!
//! - gain margins: the phase crossovers `Im(L₀) = 0`; at each one with
//!   `L₀ < 0`, the gain `−1/L₀` puts a pole on the circle. Given that the
//!   loop is stable over the whole range (decided exactly first), the
//!   nearest such gains above and below the range bound it;
//! - phase and delay margins: the band of gain crossovers of the range,
//!   `|L₀| ∈ [1/κ_hi, 1/κ_lo]`, is cut by the roots of `|D|² − κ²|N|²` at
//!   both ends of the range and by the stationary points of the phase
//!   (`Re(zN'N*)|D|² = Re(zD'D*)|N|²`), so the phase is monotone on each
//!   piece. The phase margin is the least distance of the phase to −180°
//!   over the band (at a piece's end). The delay margin is the least
//!   `φₘ(θ)/θ` (samples; `φₘ` the phase lag that takes the loop to −180°):
//!   where `φₘ` falls on a piece this is at its end, and where it rises a
//!   branch and bound takes `φₘ(θ_a)/θ_b` as the bound on `[θ_a, θ_b]` and
//!   bisects until the bound is within 1e-7 of the least value seen;
//! - disk (modulus) margin, `min |1 + κL₀|` over `θ` and the range: either
//!   at an end of the range (a stationary point of the rational function
//!   `|D + κN|²/|D|²`, a polynomial equation) or inside it, where the best
//!   `κ` leaves `|sin arg L₀|`, least at a stationary point of the phase.
//!
//! # What the delay margin in samples means
//! `d` samples of extra delay multiply the loop by `z^{-d}`. One more sample
//! is reached from `z^{-(d-1)}` through the all-pass `(1 − αz)/(z − α)`,
//! `α` from −1 to 0: its lag at `θ` grows from 0 to `θ`, and its pole stays
//! inside the circle. A pole can cross the circle on the way only at a gain
//! crossover where the lag reaches `φₘ`, or (as `α` leaves −1) at `z = −1`
//! where the loop gain is 1 or more. So when `κ|L₀(−1)| < 1` over the range,
//! every delay of `d < min φₘ/θ` samples keeps the loop stable; when it is
//! not, no delay margin is claimed (0).
//!
//! # Rounding
//! Everything is computed in f64 from the configuration's values (an f32
//! configuration's observer gains as its own recursion computes them), and
//! every margin is moved inward by 1e-9 relative before it is rounded down
//! into the caller's type. `tests/margins.rs` checks the margins against a
//! dense sweep of the loop built from its state-space matrices, against the
//! closed loop's eigenvalues, and against simulations of the running
//! controller with delayed inputs.

use nalgebra::{Complex, ComplexField, RealField};

use super::{round_down, InertiaRange};
use crate::control::actuator::{DelayLine, MAX_DELAY};
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;
use crate::control::pi::{Pi, PiConfig};
use crate::control::velocity::VelocityConfig;
use crate::error::{positive, Error, ErrorKind};
use crate::math::to_f64;

/// A gain margin: the loop gain may be multiplied (up) or divided (down) by
/// any factor below `factor` at every inertia of the range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GainMargin<T> {
    /// The factor (dimensionless, `> 1`), a lower bound.
    pub factor: T,
    /// The same in decibels (`20·log₁₀ factor`, dB), a lower bound.
    pub db: T,
    /// Where the loop's phase crosses −180° at that gain (rad/s).
    pub frequency: T,
}

/// A phase margin: the least distance of the loop's phase to −180° at its
/// gain crossovers, over the range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PhaseMargin<T> {
    /// The margin (degrees), a lower bound.
    pub degrees: T,
    /// The gain crossover where it is least (rad/s).
    pub frequency: T,
}

/// A delay margin: extra input delay the loop withstands at every inertia
/// of the range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DelayMargin<T> {
    /// `min φₘ/ω` over the gain crossovers (s), a lower bound: the loop's
    /// frequency response at the samples times `e^{−jωτ}` stays off −1 for
    /// every delay `τ` below it.
    pub seconds: T,
    /// The largest whole number of sample periods of extra input delay
    /// (`z^{−d}` in the loop) for which the loop is certified stable, and
    /// stable for every smaller delay (samples).
    pub samples: u32,
    /// The gain crossover where `φₘ/ω` is least (rad/s).
    pub frequency: T,
}

/// The disk (modulus) margin: the least distance of the loop's frequency
/// response to −1, `min |1 + L(e^{jωT})|`, over the range.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DiskMargin<T> {
    /// `min |1 + L|` (dimensionless, the inverse of the sensitivity's
    /// peak), a lower bound.
    pub distance: T,
    /// Where it is least (rad/s).
    pub frequency: T,
}

/// Robustness margins of one channel's loop as it runs, broken at the plant
/// input, each the worst over a range of true inertia (module docs of
/// `src/certify/margins.rs`). Every value is a lower bound.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Margins<T> {
    /// How much the loop gain may grow; `None` when no gain above destabilizes
    /// the loop.
    pub gain_up: Option<GainMargin<T>>,
    /// How much the loop gain may shrink; `None` when no gain below (down to
    /// zero) destabilizes the loop.
    pub gain_down: Option<GainMargin<T>>,
    /// `None` when the loop gain is above 1 at every frequency (no gain
    /// crossover).
    pub phase: Option<PhaseMargin<T>>,
    /// Extra input delay withstood.
    pub delay: DelayMargin<T>,
    /// Distance to −1.
    pub disk: DiskMargin<T>,
}

impl<T: RealField + Copy> Margins<T> {
    /// The smaller of the two gain margins (dB); `None` when neither is
    /// bounded.
    #[must_use]
    pub fn gain_db(&self) -> Option<T> {
        match (self.gain_up, self.gain_down) {
            (Some(u), Some(d)) => Some(u.db.min(d.db)),
            (Some(m), None) | (None, Some(m)) => Some(m.db),
            (None, None) => None,
        }
    }
}

/// The margins of both channels of a velocity controller.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VelocityMargins<T> {
    /// The angular channel (yaw rate, rad/s).
    pub angular: Margins<T>,
    /// The linear channel (speed, m/s).
    pub linear: Margins<T>,
}

/// Coefficients of the ideal loop's polynomials in `w` (degree 4), and of
/// the polynomials in `σ` built from them (degree at most 16).
const W4: usize = 5;
const S4: usize = 4 * (W4 - 1) + 1;
/// The same for a declared actuator: degree `5 + d` in `w` at most.
const WD: usize = 6 + MAX_DELAY;
const SD: usize = 4 * (WD - 1) + 1;

/// A polynomial in `σ` of `L` coefficients, ascending.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Poly<const L: usize> {
    c: [f64; L],
}

impl<const L: usize> Poly<L> {
    const ZERO: Self = Self { c: [0.0; L] };

    fn degree(&self) -> usize {
        self.c.iter().rposition(|&x| x != 0.0).unwrap_or(0)
    }

    fn eval(&self, s: f64) -> f64 {
        self.c[..=self.degree()]
            .iter()
            .rev()
            .fold(0.0, |acc, &x| acc * s + x)
    }

    fn derivative(&self) -> Self {
        self.derivative_n(1)
    }

    /// The `j`-th derivative, rounded as `j` derivatives taken one after
    /// the other: the coefficient of `σᵏ` is `c_{k+j}` times `k + j`, then
    /// `k + j − 1`, down to `k + 1`.
    fn derivative_n(&self, j: usize) -> Self {
        let mut d = Self::ZERO;
        for k in 0..L.saturating_sub(j) {
            let mut x = self.c[k + j];
            for f in (k + 1..=k + j).rev() {
                x *= f as f64;
            }
            d.c[k] = x;
        }
        d
    }

    /// The product; terms past `L − 1` cannot arise from the degrees used
    /// here (the analysis multiplies two squares of polynomials in `w`),
    /// and would be dropped.
    fn mul(&self, o: &Self) -> Self {
        let mut p = Self::ZERO;
        for (i, &a) in self.c.iter().enumerate() {
            for (j, &b) in o.c.iter().enumerate().take(L - i) {
                p.c[i + j] += a * b;
            }
        }
        p
    }

    fn sub(&self, o: &Self) -> Self {
        let mut p = *self;
        for (x, y) in p.c.iter_mut().zip(o.c.iter()) {
            *x -= y;
        }
        p
    }

    /// Scaled so its largest coefficient is 1 (same roots), keeping products
    /// of high powers in range.
    fn normalized(&self) -> Self {
        let m = self.c.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
        let mut p = *self;
        if m > 0.0 && m.is_finite() {
            p.c.iter_mut().for_each(|x| *x /= m);
        }
        p
    }

    fn finite(&self) -> bool {
        self.c.iter().all(|x| x.is_finite())
    }
}

/// A polynomial in `w` of `W` coefficients, ascending.
type WPoly<const W: usize> = [f64; W];

/// `Tₘ(−σ)` (`second` false) or `Uₘ(−σ)` (true), `m < WD`, ascending
/// coefficients in `σ`, by the three-term recurrence (exact integers).
const fn chebyshev(second: bool) -> [[f64; WD]; WD] {
    let mut t = [[0.0; WD]; WD];
    t[0][0] = 1.0;
    t[1][1] = if second { -2.0 } else { -1.0 };
    let mut m = 2;
    while m < WD {
        let mut j = 0;
        while j < WD {
            // P_m(−σ) = −2σ P_{m−1}(−σ) − P_{m−2}(−σ)
            let mut v = -t[m - 2][j];
            if j > 0 {
                v -= 2.0 * t[m - 1][j - 1];
            }
            t[m][j] = v;
            j += 1;
        }
        m += 1;
    }
    t
}
const CHEB_T: [[f64; WD]; WD] = chebyshev(false);
const CHEB_U: [[f64; WD]; WD] = chebyshev(true);

/// `Re(A(w) B(w)*)` on the unit circle, as a polynomial in `σ`.
fn re_conj<const W: usize, const L: usize>(a: &WPoly<W>, b: &WPoly<W>) -> Poly<L> {
    const { assert!(W <= WD && L > 2 * (W - 1)) };
    let mut p = Poly::ZERO;
    for (i, &ai) in a.iter().enumerate() {
        for (k, &bk) in b.iter().enumerate() {
            let coef = ai * bk * f64::from(1u32 << (i + k));
            if coef == 0.0 {
                continue;
            }
            let m = i.abs_diff(k);
            for (j, &tj) in CHEB_T[m][..=m].iter().enumerate() {
                p.c[i + k + j] += coef * tj;
            }
        }
    }
    p
}

/// `Im(A(w) B(w)*) / cos(θ/2)` on the unit circle, as a polynomial in `σ`.
fn im_conj<const W: usize, const L: usize>(a: &WPoly<W>, b: &WPoly<W>) -> Poly<L> {
    const { assert!(W <= WD && L > 2 * (W - 1)) };
    let mut p = Poly::ZERO;
    for (i, &ai) in a.iter().enumerate() {
        for (k, &bk) in b.iter().enumerate() {
            if i == k {
                continue;
            }
            let sign = if i > k { 1.0 } else { -1.0 };
            let coef = sign * ai * bk * f64::from(1u32 << (i + k));
            if coef == 0.0 {
                continue;
            }
            let m = i.abs_diff(k);
            for (j, &uj) in CHEB_U[m - 1][..m].iter().enumerate() {
                p.c[i + k + j] += coef * uj;
            }
        }
    }
    p
}

/// `(1 + w) A'(w)`: `z A'(z)` written in `w`.
fn z_derivative<const W: usize>(a: &WPoly<W>) -> WPoly<W> {
    let mut d = [0.0; W];
    for i in 1..W {
        d[i - 1] = i as f64 * a[i];
    }
    let mut out = [0.0; W];
    for i in 0..W {
        out[i] += d[i];
        if i > 0 {
            out[i] += d[i - 1];
        }
    }
    out
}

/// The real roots of `p` in `[lo, hi]`, ascending, each found between two
/// consecutive roots of its derivative (where `p` is monotone). The
/// derivatives are taken from the highest down, each one's roots
/// bracketing the next's, in a loop: a recursion held three polynomials a
/// degree, over 80 KB of stack (x86-64) for the degree 52 of eight samples
/// of declared delay, and the 64 KiB Cortex-M3 of `ci/cortex-m3` hung in
/// it.
fn roots<const L: usize>(p: &Poly<L>, lo: f64, hi: f64, out: &mut [f64; L], n: &mut usize) {
    *n = 0;
    let deg = p.degree();
    if deg == 0 {
        return;
    }
    // the roots of the derivative of the degree last done (at first the
    // linear one's: none bracket it)
    let mut crit = [0.0; L];
    let mut nc = 0;
    for j in (0..deg).rev() {
        monotone_roots(&p.derivative_n(j), lo, hi, &crit[..nc], out, n);
        crit = *out;
        nc = *n;
    }
}

/// The real roots of `p` in `[lo, hi]`, ascending, given the roots `crit`
/// of its derivative there (ascending): one at most between two of them.
fn monotone_roots<const L: usize>(
    p: &Poly<L>,
    lo: f64,
    hi: f64,
    crit: &[f64],
    out: &mut [f64; L],
    n: &mut usize,
) {
    *n = 0;
    // lo, the derivative's roots (at most L − 2 of them) and hi
    let mut knots = [0.0; L];
    knots[0] = lo;
    let mut k = 1;
    for &c in crit {
        if c > knots[k - 1] && c < hi && k + 1 < L {
            knots[k] = c;
            k += 1;
        }
    }
    knots[k] = hi;
    k += 1;
    let mut push = |x: f64, n: &mut usize| {
        if *n < L - 1 && (*n == 0 || x > out[*n - 1]) {
            out[*n] = x;
            *n += 1;
        }
    };
    for win in knots[..k].windows(2) {
        let (a, b) = (win[0], win[1]);
        let (fa, fb) = (p.eval(a), p.eval(b));
        if fa == 0.0 {
            push(a, n);
        } else if fa * fb < 0.0 {
            push(bisect(p, a, b, fa), n);
        }
    }
    if p.eval(hi) == 0.0 {
        push(hi, n);
    }
}

/// The sign change of `p` in `[a, b]`, to a few ulps: regula falsi with the
/// Illinois step (the stale end's value halved), which keeps the bracket
/// and converges superlinearly, with a bisection whenever a step gains
/// less than half the bracket twice running.
fn bisect<const L: usize>(p: &Poly<L>, mut a: f64, mut b: f64, fa: f64) -> f64 {
    let (mut fa, mut fb) = (fa, p.eval(b));
    let mut side = 0i8;
    let mut slow = 0;
    for _ in 0..400 {
        let width = b - a;
        if width <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) {
            break;
        }
        let falsi = (a * fb - b * fa) / (fb - fa);
        let m = if slow >= 2 || !(falsi > a && falsi < b) {
            slow = 0;
            0.5 * (a + b)
        } else {
            falsi
        };
        if m <= a || m >= b {
            break;
        }
        let fm = p.eval(m);
        if fm == 0.0 {
            return m;
        }
        if (fm > 0.0) == (fa > 0.0) {
            a = m;
            fa = fm;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = m;
            fb = fm;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if b - a > 0.5 * width {
            slow += 1;
        } else {
            slow = 0;
        }
    }
    0.5 * (a + b)
}

/// An open loop `L₀ = N(w)/D(w)` at period `T`.
struct Open<const W: usize> {
    n: WPoly<W>,
    d: WPoly<W>,
    period: f64,
}

/// `θ` from `σ = sin(θ/2)`.
fn theta(s: f64) -> f64 {
    2.0 * ComplexField::asin(s.min(1.0))
}

fn horner<const W: usize>(p: &WPoly<W>, w: Complex<f64>) -> Complex<f64> {
    p.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &x| {
        acc * w + Complex::new(x, 0.0)
    })
}

impl<const W: usize> Open<W> {
    /// `L₀` at `σ`.
    fn at(&self, s: f64) -> Complex<f64> {
        // w = e^{jθ} − 1 = −2σ² + j 2σ cos(θ/2), without cancellation
        let cos_half = ComplexField::sqrt((1.0 - s * s).max(0.0));
        let w = Complex::new(-2.0 * s * s, 2.0 * s * cos_half);
        horner(&self.n, w) / horner(&self.d, w)
    }

    fn omega(&self, s: f64) -> f64 {
        theta(s) / self.period
    }
}

/// `|v|` without overflow (and without std).
fn modulus(v: Complex<f64>) -> f64 {
    ComplexField::hypot(v.re, v.im)
}

/// The phase lag from `L` to −180°, in `(0, 2π]`.
fn lag(v: Complex<f64>) -> f64 {
    RealField::atan2(v.im, v.re) + core::f64::consts::PI
}

/// The margins in f64: `(value, σ)` pairs.
#[derive(Debug, Clone, Copy)]
struct Raw {
    up: Option<(f64, f64)>,
    down: Option<(f64, f64)>,
    phase: Option<(f64, f64)>,
    /// samples (`φₘ/θ`), σ, and whether whole samples are certified
    delay: (f64, f64, bool),
    disk: (f64, f64),
}

fn unstable() -> Error {
    Error::new(
        "inertia",
        ErrorKind::UnstableDiscretization {
            spectral_radius: 1.0,
        },
    )
}

/// The margins of `κ L₀` over `κ ∈ [k_lo, k_hi]`, for a loop known to be
/// stable over that range (module docs).
fn analyse<const W: usize, const L: usize>(
    open: &Open<W>,
    k_lo: f64,
    k_hi: f64,
) -> Result<Raw, Error> {
    let non_finite = Error::new("gains", ErrorKind::NonFinite);
    let (n, d) = (&open.n, &open.d);
    let nn: Poly<L> = re_conj(n, n);
    let dd: Poly<L> = re_conj(d, d);
    if !(nn.finite() && dd.finite()) {
        return Err(non_finite);
    }
    let mut buf = [0.0; L];
    let mut count = 0;

    // gain margins: where the phase is ±180°
    let mut up: Option<(f64, f64)> = None;
    let mut down: Option<(f64, f64)> = None;
    let im: Poly<L> = im_conj(n, d);
    let im = im.normalized();
    roots(&im, 0.0, 1.0, &mut buf, &mut count);
    let mut crossings = [0.0; L];
    crossings[..count].copy_from_slice(&buf[..count]);
    crossings[count] = 1.0;
    for &s in &crossings[..=count] {
        if s <= 0.0 {
            continue;
        }
        let v = open.at(s);
        if !(v.re.is_finite() && v.im.is_finite()) {
            return Err(non_finite);
        }
        if v.re >= 0.0 {
            continue;
        }
        let k = -1.0 / v.re;
        if k > k_hi {
            if up.is_none_or(|(u, _)| k / k_hi < u) {
                up = Some((k / k_hi, s));
            }
        } else if k < k_lo {
            if down.is_none_or(|(u, _)| k_lo / k < u) {
                down = Some((k_lo / k, s));
            }
        } else {
            return Err(unstable());
        }
    }

    // the pieces of the gain-crossover band, the phase monotone on each
    let e_lo = dd.sub(&scaled(&nn, k_lo * k_lo)).normalized();
    let e_hi = dd.sub(&scaled(&nn, k_hi * k_hi)).normalized();
    let zn = z_derivative(n);
    let zd = z_derivative(d);
    let (zn_n, zd_d): (Poly<L>, Poly<L>) = (re_conj(&zn, n), re_conj(&zd, d));
    let stationary = zn_n.mul(&dd).sub(&zd_d.mul(&nn));
    if !stationary.finite() {
        return Err(non_finite);
    }
    let stationary = stationary.normalized();
    // the roots of three polynomials and σ = 1
    let mut knots = [[0.0; L]; 3];
    let knots = knots.as_flattened_mut();
    let mut nk = 0;
    let mut band_points = [[0.0; L]; 2];
    let band_points = band_points.as_flattened_mut();
    let mut nb = 0;
    for p in [&e_lo, &e_hi] {
        roots(p, 0.0, 1.0, &mut buf, &mut count);
        for &s in &buf[..count] {
            if s > 0.0 {
                knots[nk] = s;
                nk += 1;
                band_points[nb] = s;
                nb += 1;
            }
        }
    }
    let mut phase_points = [0.0; L];
    let mut np = 0;
    roots(&stationary, 0.0, 1.0, &mut buf, &mut count);
    for &s in &buf[..count] {
        if s > 0.0 {
            knots[nk] = s;
            nk += 1;
            phase_points[np] = s;
            np += 1;
        }
    }
    knots[nk] = 1.0;
    nk += 1;
    knots[..nk].sort_unstable_by(f64::total_cmp);
    let in_band = |v: Complex<f64>| {
        let m = modulus(v);
        m * k_hi >= 1.0 && m * k_lo <= 1.0
    };
    // φₘ(σ)/θ (samples) and the phase distance, at one point of the band
    let mut phase: Option<(f64, f64)> = None;
    let mut delay: Option<(f64, f64)> = None;
    let note = |s: f64, phase: &mut Option<(f64, f64)>, delay: &mut Option<(f64, f64)>| {
        let v = open.at(s);
        let l = lag(v);
        let dist = l.min(2.0 * core::f64::consts::PI - l);
        if phase.is_none_or(|(p, _)| dist < p) {
            *phase = Some((dist, s));
        }
        let r = l / theta(s);
        if delay.is_none_or(|(p, _)| r < p) {
            *delay = Some((r, s));
        }
    };
    for &s in &band_points[..nb] {
        note(s, &mut phase, &mut delay);
    }
    // lower bounds left by the branch and bound where it stopped early
    let mut floor = f64::INFINITY;
    let mut prev = 0.0;
    for &s in &knots[..nk] {
        let (a, b) = (prev, s);
        prev = s;
        if b <= a || !in_band(open.at(0.5 * (a + b))) {
            continue;
        }
        note(a, &mut phase, &mut delay);
        note(b, &mut phase, &mut delay);
        floor = floor.min(delay_bound(open, a, b, &mut delay));
    }
    let (delay_samples, delay_at) = match delay {
        Some((r, s)) => (r.min(floor), s),
        // no gain crossover: the loop gain is above 1 everywhere
        None => (0.0, 1.0),
    };
    // whole samples are certified only while the gain at z = −1 is below 1
    let nyquist = modulus(open.at(1.0)) * k_hi < 1.0 && delay.is_some();

    // disk margin
    let mut disk: Option<(f64, f64)> = None;
    let mut keep = |value: f64, s: f64| {
        if disk.is_none_or(|(m, _)| value < m) {
            disk = Some((value, s));
        }
    };
    for k in [k_lo, k_hi] {
        let mut sum = [0.0; W];
        for i in 0..W {
            sum[i] = d[i] + k * n[i];
        }
        let p: Poly<L> = re_conj(&sum, &sum);
        let crit = p.derivative().mul(&dd).sub(&p.mul(&dd.derivative()));
        if !crit.finite() {
            return Err(non_finite);
        }
        roots(&crit.normalized(), 0.0, 1.0, &mut buf, &mut count);
        for &s in buf[..count].iter().chain(core::iter::once(&1.0)) {
            if s > 0.0 {
                let v = open.at(s);
                keep(modulus(Complex::new(1.0, 0.0) + v * k), s);
            }
        }
    }
    for &s in &phase_points[..np] {
        let v = open.at(s);
        let m2 = v.norm_sqr();
        let best = -v.re / m2;
        if v.re < 0.0 && best > k_lo && best < k_hi {
            keep(v.im.abs() / modulus(v), s);
        }
    }
    let disk = disk.ok_or(non_finite)?;
    Ok(Raw {
        up,
        down,
        phase,
        delay: (delay_samples, delay_at, nyquist),
        disk,
    })
}

fn scaled<const L: usize>(p: &Poly<L>, k: f64) -> Poly<L> {
    let mut q = *p;
    q.c.iter_mut().for_each(|x| *x *= k);
    q
}

/// Certified least `φₘ(θ)/θ` on a piece `[σ_a, σ_b]` of the band where the
/// phase is monotone: updates the least value seen and returns a lower
/// bound for what was not refined to 1e-7 of it.
fn delay_bound<const W: usize>(
    open: &Open<W>,
    a: f64,
    b: f64,
    best: &mut Option<(f64, f64)>,
) -> f64 {
    let f = |s: f64| (lag(open.at(s)), theta(s));
    let (la, ta) = f(a);
    let (lb, tb) = f(b);
    let mut seen = best.map_or(f64::INFINITY, |x| x.0);
    let mut at = best.map_or(b, |x| x.1);
    // a falling lag over a rising θ: the least ratio is at the end, seen
    if lb <= la {
        return f64::INFINITY;
    }
    const TOL: f64 = 1e-7;
    let mut stack = [(0.0, 0.0, 0.0, 0.0); 64];
    stack[0] = (a, b, la, tb.max(ta));
    let mut top = 1;
    let mut floor = f64::INFINITY;
    let mut budget = 20_000;
    while top > 0 {
        top -= 1;
        let (sa, sb, l_at_a, t_at_b) = stack[top];
        let lower = l_at_a / t_at_b;
        if lower >= seen * (1.0 - TOL) {
            floor = floor.min(lower.min(seen * (1.0 - TOL)));
            continue;
        }
        if budget == 0 || top + 2 > stack.len() || sb - sa <= f64::EPSILON * sb {
            floor = floor.min(lower);
            continue;
        }
        budget -= 1;
        let m = 0.5 * (sa + sb);
        let (lm, tm) = f(m);
        if lm / tm < seen {
            seen = lm / tm;
            at = m;
        }
        stack[top] = (m, sb, lm, t_at_b);
        stack[top + 1] = (sa, m, l_at_a, tm);
        top += 2;
    }
    *best = Some((seen, at));
    floor
}

/// 1e-9 relative inward: a margin claims everything inside holds, so its
/// rounding errs inside.
fn inward(x: f64) -> f64 {
    x * (1.0 - 1e-9)
}

/// The raw margins in the caller's type.
fn finish<T: RealField + Copy, const W: usize>(
    open: &Open<W>,
    raw: &Raw,
) -> Result<Margins<T>, Error> {
    let rd = round_down::<T>;
    let gain = |g: Option<(f64, f64)>| -> Result<Option<GainMargin<T>>, Error> {
        g.map(|(f, s)| {
            let f = inward(f).max(1.0);
            Ok(GainMargin {
                factor: rd(f)?,
                db: rd(inward(20.0 * ComplexField::log10(f)))?,
                frequency: rd(open.omega(s))?,
            })
        })
        .transpose()
    };
    let phase = raw
        .phase
        .map(|(p, s)| -> Result<PhaseMargin<T>, Error> {
            Ok(PhaseMargin {
                degrees: rd(inward(p.to_degrees()))?,
                frequency: rd(open.omega(s))?,
            })
        })
        .transpose()?;
    let (samples, at, whole) = raw.delay;
    let samples = inward(samples);
    // the largest whole d strictly below the margin
    let whole_samples = if whole && samples > 0.0 {
        (ComplexField::ceil(samples) - 1.0).clamp(0.0, f64::from(u32::MAX)) as u32
    } else {
        0
    };
    Ok(Margins {
        gain_up: gain(raw.up)?,
        gain_down: gain(raw.down)?,
        phase,
        delay: DelayMargin {
            seconds: rd(samples * open.period)?,
            samples: whole_samples,
            frequency: rd(open.omega(at))?,
        },
        disk: DiskMargin {
            distance: rd(inward(raw.disk.0))?,
            frequency: rd(open.omega(raw.disk.1))?,
        },
    })
}

/// A validated range `[lo, hi]` in f64.
fn range<T: RealField + Copy>(lo: T, hi: T) -> Result<(f64, f64), Error> {
    let lo = to_f64(positive("lo", lo)?);
    let hi = to_f64(positive("hi", hi)?);
    if lo > hi {
        return Err(Error::new("lo", ErrorKind::Mismatch));
    }
    Ok((lo, hi))
}

/// The range is not inside the stable interval `(min, max)` of inertia.
fn outside(lo: f64, hi: f64, min: f64, max: Option<f64>) -> Error {
    let (parameter, value) = if lo <= min { ("lo", lo) } else { ("hi", hi) };
    Error::new(
        parameter,
        ErrorKind::OutOfRange {
            value,
            min,
            max: max.unwrap_or(f64::MAX),
        },
    )
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// Robustness margins of this channel's loop as it runs at `period`
    /// (s), broken at the plant input, each the worst over every constant
    /// true inertia in `[lo, hi]` (kg or kg·m²) while the controller keeps
    /// its own [`inertia`](Self::inertia): gain margins up and down, phase,
    /// delay (in seconds and whole samples) and disk margin, with the
    /// frequencies where they occur. Exact up to the f64 rounding of the
    /// roots (module docs of `src/certify/margins.rs`), and rounded inward.
    ///
    /// A declared [`actuator`](Self::actuator) delay and lag are part of the
    /// loop, as the running controller compensates them: the margins are
    /// what is left beyond them (a delay margin of 2 samples with 3
    /// declared: up to 5 samples of true delay hold).
    ///
    /// # Example
    /// ```
    /// use adrc::VelocityConfig;
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let j = config.angular.inertia;
    /// let m = config.angular.margins(config.period, j, 1.5 * j)?;
    /// // the paper's gains withstand several samples of actuator delay
    /// assert!(m.delay.samples >= 2);
    /// assert!(m.phase.unwrap().degrees > 45.0);
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration at `period` (as [`Eso::new`] and the
    /// gains' resolution), an interval that is not positive, finite and
    /// ordered, a declared actuator that [`Adrc::new`](crate::Adrc::new)
    /// refuses, and a loop that is not stable at every inertia of it
    /// ([`ErrorKind::OutOfRange`] with the stable interval of inertia, from
    /// [`inertia_margins`](Self::inertia_margins) for the ideal actuator,
    /// from the phase crossovers' gains for a declared one).
    pub fn margins(&self, period: T, lo: T, hi: T) -> Result<Margins<T>, Error> {
        let (lo, hi) = range(lo, hi)?;
        let eso = Eso::new(&self.eso(), period)?;
        DelayLine::new(&self.actuator, period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        let [b, t, kp, ki, l1, l2] = [self.inertia, period, kp, ki, l1, l2].map(to_f64);
        let beta = t / b;
        let (a, c, g) = (kp + ki * t, ki * t, l2 * t / b);
        // (a w + c)(w² + l₁w + g) + l₂w², over β
        let n0 = [c * g, a * g + c * l1, a * l1 + c + l2, a];
        if !self.actuator.is_ideal() {
            let delay = self.actuator.delay as usize;
            let open = declared(n0, beta, l1, g, delay, self.lag_coefficients(period), t);
            return certify::<T, WD, SD>(&open, b, lo, hi);
        }
        let open = Open {
            n: [
                beta * c * g,
                beta * (a * g + c * l1),
                beta * (a * l1 + c + l2),
                beta * a,
                0.0,
            ],
            d: [0.0, 0.0, 0.0, l1, 1.0],
            period: t,
        };
        // stable at the lightest robot, and no pole crosses the circle over
        // the range (the analysis refuses a crossing inside it)
        let raw = if schur_stable(&open, b / lo) {
            analyse::<W4, S4>(&open, b / hi, b / lo)
        } else {
            Err(unstable())
        };
        match raw {
            Ok(raw) => finish(&open, &raw),
            Err(e) if matches!(e.kind, ErrorKind::UnstableDiscretization { .. }) => {
                // the slower exact interval, for a refusal that says which
                // inertias are stable
                let stable = self.inertia_margins(period)?.sampled;
                let (min, max) = (to_f64(stable.min), stable.max.map(to_f64));
                if !(lo > min && max.is_none_or(|m| hi < m)) {
                    Err(outside(lo, hi, min, max))
                } else {
                    Err(e)
                }
            }
            Err(e) => Err(e),
        }
    }

    /// The interval `(min, max)` of constant true inertia over which the
    /// loop with its declared actuator is stable, rounded inward by 1e-9
    /// relative ([`stable_interval`]).
    pub(crate) fn declared_stable(&self, period: T) -> Result<(f64, Option<f64>), Error> {
        let eso = Eso::new(&self.eso(), period)?;
        DelayLine::new(&self.actuator, period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        let [b, t, kp, ki, l1, l2] = [self.inertia, period, kp, ki, l1, l2].map(to_f64);
        let (a, c, g) = (kp + ki * t, ki * t, l2 * t / b);
        let n0 = [c * g, a * g + c * l1, a * l1 + c + l2, a];
        let delay = self.actuator.delay as usize;
        let open = declared(n0, t / b, l1, g, delay, self.lag_coefficients(period), t);
        match stable_interval::<WD, SD>(&open, b) {
            Some((min, max)) => Ok((min * (1.0 + 1e-9), max.map(|m| m * (1.0 - 1e-9)))),
            None => Err(Error::new(
                "gains",
                ErrorKind::UnstableDiscretization {
                    spectral_radius: to_f64(self.actuated_loop(period)?.spectral_radius()),
                },
            )),
        }
    }

    /// The declared lag over one period as the running controller computes
    /// it, in its own float type: `(ε, μ)`, the fraction of a step in the
    /// arriving command reached by the period's end and its mean over the
    /// period; `None` without a lag.
    fn lag_coefficients(&self, period: T) -> Option<(f64, f64)> {
        self.actuator.lag.map(|tau| {
            let x = period / tau;
            let reached = -ComplexField::exp_m1(-x);
            (to_f64(reached), to_f64(T::one() - reached / x))
        })
    }
}

/// The open loop of a channel with a declared actuator (module docs, "A
/// declared actuator"): `L₀ = β R N₀ / (w³ D_r)` with
/// `w D_r = P (1 + w)^d Q − g R`, `P = w² + l₁w + g`, and the lag's
/// `Q = w + ε`, `R = μw + ε` (both 1 without a lag).
fn declared(
    n0: [f64; 4],
    beta: f64,
    l1: f64,
    g: f64,
    delay: usize,
    lag: Option<(f64, f64)>,
    period: f64,
) -> Open<WD> {
    let mul = |p: &WPoly<WD>, q: &[f64]| -> WPoly<WD> {
        let mut out = [0.0; WD];
        for (i, &pi) in p.iter().enumerate() {
            for (j, &qj) in q.iter().enumerate() {
                if pi != 0.0 && qj != 0.0 {
                    out[i + j] += pi * qj;
                }
            }
        }
        out
    };
    let mut pz = [0.0; WD];
    pz[..3].copy_from_slice(&[g, l1, 1.0]);
    for _ in 0..delay {
        pz = mul(&pz, &[1.0, 1.0]);
    }
    let (q, r): ([f64; 2], [f64; 2]) = match lag {
        Some((eps, mu)) => ([eps, 1.0], [eps, mu]),
        None => ([1.0, 0.0], [1.0, 0.0]),
    };
    let pzq = mul(&pz, &q);
    // the constant term P(0)Q(0) − gR(0) = 0: the observer's integrator
    let mut d = [0.0; WD];
    d[3] = pzq[1] - g * r[1];
    d[4..].copy_from_slice(&pzq[2..WD - 2]);
    let mut n = [0.0; WD];
    n[..4].copy_from_slice(&n0);
    let n = mul(&n, &r).map(|x| beta * x);
    Open { n, d, period }
}

/// The margins of `open` for true inertias `[lo, hi]` (controller's `b`),
/// with a refusal of an unstable range that names the stable interval.
fn certify<T: RealField + Copy, const W: usize, const L: usize>(
    open: &Open<W>,
    b: f64,
    lo: f64,
    hi: f64,
) -> Result<Margins<T>, Error> {
    let raw = if schur_stable(open, b / lo) {
        analyse::<W, L>(open, b / hi, b / lo)
    } else {
        Err(unstable())
    };
    match raw {
        Ok(raw) => finish(open, &raw),
        Err(e) if matches!(e.kind, ErrorKind::UnstableDiscretization { .. }) => {
            match stable_interval::<W, L>(open, b) {
                Some((min, max)) if !(lo > min && max.is_none_or(|m| hi < m)) => {
                    Err(outside(lo, hi, min, max))
                }
                _ => Err(e),
            }
        }
        Err(e) => Err(e),
    }
}

/// The interval of true inertia `(min, max)` around the controller's own
/// `b` (gain 1) where the loop is stable: stability changes only at the
/// gains `−1/L₀` of the phase crossovers, so it is the interval between the
/// nearest of them. `None` when the nominal loop is not stable.
fn stable_interval<const W: usize, const L: usize>(
    open: &Open<W>,
    b: f64,
) -> Option<(f64, Option<f64>)> {
    if !schur_stable(open, 1.0) {
        return None;
    }
    let im: Poly<L> = im_conj(&open.n, &open.d);
    let mut buf = [0.0; L];
    let mut count = 0;
    roots(&im.normalized(), 0.0, 1.0, &mut buf, &mut count);
    let (mut below, mut above) = (0.0_f64, f64::INFINITY);
    for &s in buf[..count].iter().chain(core::iter::once(&1.0)) {
        let v = open.at(s);
        if s > 0.0 && v.re < 0.0 && v.re.is_finite() {
            let k = -1.0 / v.re;
            if k < 1.0 {
                below = below.max(k);
            } else {
                above = above.min(k);
            }
        }
    }
    let min = if above.is_finite() { b / above } else { 0.0 };
    Some((min, (below > 0.0).then(|| b / below)))
}
/// Binomial coefficients `C(m, j)`, `m < WD`.
const fn pascal() -> [[f64; WD]; WD] {
    let mut c = [[0.0; WD]; WD];
    let mut m = 0;
    while m < WD {
        c[m][0] = 1.0;
        let mut j = 1;
        while j <= m {
            c[m][j] = c[m - 1][j - 1] + if j < m { c[m - 1][j] } else { 0.0 };
            j += 1;
        }
        m += 1;
    }
    c
}
const BINOM: [[f64; WD]; WD] = pascal();

/// Whether `p = D + κN` has every root strictly inside the unit circle of
/// `z = 1 + w`: `w = 2x/(1 − x)` takes the circle's inside to the left half
/// plane, and Routh's array of `r(x) = (1 − x)ⁿ p(2x/(1 − x))` decides it
/// (every entry of its first column of one sign, none zero). `r` is formed
/// in the `w` basis, so a slow loop's roots near `z = 1` (small `w`, small
/// `x`) keep their relative accuracy. A zero or non-finite entry, or a
/// root at `z = −1` (`r` of lower degree), is taken as not stable.
fn schur_stable<const W: usize>(open: &Open<W>, k: f64) -> bool {
    let p: [f64; W] = core::array::from_fn(|i| open.d[i] + k * open.n[i]);
    let Some(n) = p.iter().rposition(|&x| x != 0.0) else {
        return false;
    };
    let mut r = [0.0; W];
    for (j, rj) in r.iter_mut().enumerate().take(n + 1) {
        for (i, &pi) in p.iter().enumerate().take(j + 1) {
            let sign = if (j - i) % 2 == 0 { 1.0 } else { -1.0 };
            *rj += pi * f64::from(1u32 << i) * BINOM[n - i][j - i] * sign;
        }
    }
    if !r.iter().all(|x| x.is_finite()) || r[n] == 0.0 {
        return false;
    }
    let flip = if r[n] < 0.0 { -1.0 } else { 1.0 };
    // every coefficient positive is necessary, and cheap
    if !r[..=n].iter().all(|&x| x * flip > 0.0) {
        return false;
    }
    // the two rows above, by descending powers: r_n, r_{n−2}, … and
    // r_{n−1}, r_{n−3}, …
    let mut upper = [0.0; W];
    let mut lower = [0.0; W];
    for j in 0..=n {
        let row = if j % 2 == 0 { &mut upper } else { &mut lower };
        row[j / 2] = r[n - j] * flip;
    }
    for _ in 1..n {
        let pivot = lower[0];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return false;
        }
        let mut next = [0.0; W];
        for j in 0..W - 1 {
            next[j] = upper[j + 1] - upper[0] * lower[j + 1] / pivot;
        }
        upper = lower;
        lower = next;
    }
    lower[0] > 0.0 && lower[0].is_finite()
}

impl<T: RealField + Copy> PiConfig<T> {
    /// Robustness margins of a PI channel's loop as it runs at `period`
    /// (s), as [`AdrcConfig::margins`]: `L₀ = (T/b)(a w + c)/w²` with
    /// `a = kP + kI T`, `c = kI T`, `w = z − 1`.
    ///
    /// # Errors
    /// Those of the configuration at `period` (as [`Pi::new`]), an interval
    /// that is not positive, finite and ordered, and a loop that is not
    /// stable at every inertia of it: the sampled PI loop is stable exactly
    /// for true inertias above `T(2kP + kI T)/4` (Jury's test on its
    /// quadratic), reported as [`ErrorKind::OutOfRange`].
    pub fn margins(&self, period: T, lo: T, hi: T) -> Result<Margins<T>, Error> {
        let (lo, hi) = range(lo, hi)?;
        Pi::new(self, period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let [b, t, kp, ki] = [self.inertia, period, kp, ki].map(to_f64);
        let min = t * (2.0 * kp + ki * t) / 4.0;
        if lo <= min * (1.0 + 1e-10) {
            return Err(outside(lo, hi, min, None));
        }
        let beta = t / b;
        let open = Open {
            n: [beta * ki * t, beta * (kp + ki * t), 0.0, 0.0, 0.0],
            d: [0.0, 0.0, 1.0, 0.0, 0.0],
            period: t,
        };
        let raw = analyse::<W4, S4>(&open, b / hi, b / lo)?;
        finish(&open, &raw)
    }
}

/// A channel's range, validated; its pieces play no part here.
fn ends<T: RealField + Copy>(r: &InertiaRange<T>) -> (T, T) {
    (r.min, r.max)
}

impl<T: RealField + Copy> VelocityConfig<T, AdrcConfig<T>> {
    /// Both channels' margins ([`AdrcConfig::margins`]) over their inertia
    /// ranges (the ranges' pieces play no part: margins are exact over the
    /// whole range for a constant inertia).
    ///
    /// # Errors
    /// Those of [`AdrcConfig::margins`], with the channel named.
    pub fn margins(
        &self,
        angular: &InertiaRange<T>,
        linear: &InertiaRange<T>,
    ) -> Result<VelocityMargins<T>, Error> {
        let (a, l) = (ends(angular), ends(linear));
        Ok(VelocityMargins {
            angular: self
                .angular
                .margins(self.period, a.0, a.1)
                .map_err(|e| e.in_channel("angular"))?,
            linear: self
                .linear
                .margins(self.period, l.0, l.1)
                .map_err(|e| e.in_channel("linear"))?,
        })
    }
}

impl<T: RealField + Copy> VelocityConfig<T, PiConfig<T>> {
    /// Both PI channels' margins ([`PiConfig::margins`]) over their inertia
    /// ranges.
    ///
    /// # Errors
    /// Those of [`PiConfig::margins`], with the channel named.
    pub fn margins(
        &self,
        angular: &InertiaRange<T>,
        linear: &InertiaRange<T>,
    ) -> Result<VelocityMargins<T>, Error> {
        let (a, l) = (ends(angular), ends(linear));
        Ok(VelocityMargins {
            angular: self
                .angular
                .margins(self.period, a.0, a.1)
                .map_err(|e| e.in_channel("angular"))?,
            linear: self
                .linear
                .margins(self.period, l.0, l.1)
                .map_err(|e| e.in_channel("linear"))?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial in `w` with roots `z_i − 1`, leading coefficient 1.
    fn from_roots(z: &[Complex<f64>]) -> Open<WD> {
        let mut p = [Complex::new(0.0, 0.0); WD];
        p[0] = Complex::new(1.0, 0.0);
        for &zi in z {
            let r = zi - 1.0;
            for i in (0..WD).rev() {
                let lower = if i > 0 {
                    p[i - 1]
                } else {
                    Complex::new(0.0, 0.0)
                };
                p[i] = lower - r * p[i];
            }
        }
        Open {
            n: [0.0; WD],
            d: p.map(|c| c.re),
            period: 1.0,
        }
    }

    /// Routh's verdict against the roots a polynomial was built from, degree
    /// 1 to 13, roots near the circle (0.97 to 1.03) and near z = 1 (slow
    /// loops); and the degree-4 Hurwitz conditions it replaces.
    #[test]
    fn routh_decides_stability_at_any_degree() {
        let mut s = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut stable, mut unstable) = (0, 0);
        for _ in 0..20_000 {
            let degree = 1 + (13.0 * uniform()) as usize;
            let mut z = [Complex::new(0.0, 0.0); 13];
            let mut n = 0;
            while n < degree {
                let slow = uniform() < 0.3;
                let radius = if slow {
                    1.0 - 1e-3 * (2.0 * uniform() - 0.9)
                } else {
                    0.97 + 0.06 * uniform()
                };
                let angle = if slow {
                    1e-3 * uniform()
                } else {
                    core::f64::consts::PI * uniform()
                };
                // `from_polar` needs std; the crate's tests also run without
                let zi = Complex::new(
                    radius * ComplexField::cos(angle),
                    radius * ComplexField::sin(angle),
                );
                if n + 2 <= degree && uniform() < 0.7 {
                    z[n] = zi;
                    z[n + 1] = zi.conj();
                    n += 2;
                } else {
                    z[n] = Complex::new(zi.re.signum() * radius, 0.0);
                    n += 1;
                }
            }
            let inside = z[..n].iter().all(|r| modulus(*r) < 1.0);
            let open = from_roots(&z[..n]);
            assert_eq!(schur_stable(&open, 0.0), inside, "{:?}", &z[..n]);
            if inside {
                stable += 1;
            } else {
                unstable += 1;
            }
            if n == 4 {
                let o4 = Open {
                    n: [0.0; W4],
                    d: core::array::from_fn(|i| open.d[i]),
                    period: 1.0,
                };
                assert_eq!(schur_stable(&o4, 0.0), hurwitz4(&o4.d), "{:?}", &z[..n]);
            }
        }
        assert!(stable > 2_000 && unstable > 2_000, "{stable} {unstable}");
    }

    /// The degree-4 Hurwitz conditions of `(1 − x)⁴ p(2x/(1 − x))`.
    fn hurwitz4(p: &[f64; W4]) -> bool {
        let mut r = [0.0; 5];
        for (j, rj) in r.iter_mut().enumerate() {
            for (i, &pi) in p.iter().enumerate().take(j + 1) {
                let sign = if (j - i) % 2 == 0 { 1.0 } else { -1.0 };
                *rj += pi * f64::from(1u32 << i) * BINOM[4 - i][j - i] * sign;
            }
        }
        let d2 = r[3] * r[2] - r[4] * r[1];
        let d3 = r[1] * d2 - r[3] * r[3] * r[0];
        r.iter().all(|&x| x > 0.0) && d2 > 0.0 && d3 > 0.0
    }
}
