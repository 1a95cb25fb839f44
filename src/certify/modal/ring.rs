//! The closed forms of a slow block that rings ([`Ring`]): its peak,
//! integral or tail sum and dwell windows from any time on, with the
//! bounds on the samples next to an extremum they use. The largest of the
//! closed forms, with numerical helpers of its own, so in a file of its own.

use super::beat;
use super::cx::{self, exp, C};
use super::rest::RING_WINDOWS;
use super::signal::Modal;

/// The slow block of a decoupled loop when it is an oscillating pair
/// `σ ± iω` (sampled: `μ = e^{σ ± iω}` per sample). A signal's part there,
/// `e^{σt}(k₀ cos ωt + k₁ sin(ωt)/Im λ) = R e^{σt} cos(ωt − φ)`, changes
/// sign every half period `π/ω` and shrinks by `q = e^{σπ/ω}` each time:
/// its zeros and extrema are known, its norms from any time on are closed
/// forms (sampled: geometric sums over the runs of one sign), and the walk
/// need not follow its ringing once the other block's part has died out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ring {
    /// index of the slow block's first function (0 or 2), of the other's
    pub(super) at: usize,
    pub(super) other: usize,
    pub(super) sigma: f64,
    pub(super) omega: f64,
    /// `atan2(σ, ω)`: extrema where `ωx − φ = ψ + nπ`
    pub(super) psi: f64,
    /// `Im λ` (sampled: `Im μ`), which scales the second function
    pub(super) im: f64,
    /// sampled: the node `δ = μ − 1` with positive imaginary part
    pub(super) delta: Option<C>,
}

impl Ring {
    /// `(R, φ)` of the slow part of `m`.
    pub(super) fn wave(&self, m: &Modal) -> (f64, f64) {
        let (a, b) = (m.k[self.at], m.k[self.at + 1] / self.im);
        (cx::hypot(a, b), cx::atan2(b, a))
    }

    /// `∫_t^∞ e^{σx}` (sampled: `Σ_{k≥0} ρᵏ`), the scale of the closed
    /// forms' rounding.
    pub(super) fn decay_sum(&self) -> f64 {
        match self.delta {
            None => 1.0 / -self.sigma,
            Some(_) => 1.0 / -cx::exp_m1(self.sigma),
        }
    }

    /// `|R e^{σt} cos(ωt − φ)|`.
    fn at(&self, (r, phi): (f64, f64), t: f64) -> f64 {
        (r * exp(self.sigma * t) * cx::sin_cos(self.omega * t - phi).1).abs()
    }

    /// The first time `≥ t` where `ωx − φ = θ + nπ` for an integer `n`.
    pub(super) fn next(&self, phi: f64, theta: f64, t: f64) -> f64 {
        let pi = core::f64::consts::PI;
        let n = cx::ceil((self.omega * t - phi - theta) / pi);
        ((phi + theta + n * pi) / self.omega).max(t)
    }

    /// The slow part's peak over `[t, end]`: at `t` or at the first
    /// extremum after it (`tan(ωx − φ) = σ/ω`), beyond which the extrema
    /// shrink by `q`. Sampled: the samples around each extremum, until `R
    /// ρᵏ` falls below the largest (`|h_k| ≤ R ρᵏ`; between extrema `|h|`
    /// falls to a zero and rises again, so the samples next to the extrema
    /// are the candidates).
    pub(super) fn sup_between(&self, wave: (f64, f64), t: f64, end: f64) -> f64 {
        self.peak(wave, (t, self.at(wave, t)), end).0
    }

    /// [`Ring::sup_between`] from `t` (where `|f|` is `at_t`) to `end`,
    /// with `|f(end)|` (zero for an infinite `end`).
    fn peak(&self, wave: (f64, f64), (t, at_t): (f64, f64), end: f64) -> (f64, f64) {
        let last = if end.is_finite() {
            self.at(wave, end)
        } else {
            0.0
        };
        self.peak_to(wave, (t, at_t), (end, last))
    }

    /// [`Ring::peak`] given `|f(end)|` too.
    fn peak_to(
        &self,
        wave: (f64, f64),
        (t, at_t): (f64, f64),
        (end, last): (f64, f64),
    ) -> (f64, f64) {
        let mut best = at_t.max(last);
        let (mut x, mut lo) = (t, t);
        for _ in 0..64 {
            let e = self.next(wave.1, self.psi, x);
            if e > end {
                return (best, last);
            }
            if self.delta.is_none() {
                return (best.max(self.at(wave, e)), last);
            }
            lo = cx::floor(e).max(t);
            best = best.max(self.at(wave, lo));
            if lo + 1.0 <= end {
                best = best.max(self.at(wave, lo + 1.0));
            }
            if wave.0 * exp(self.sigma * lo) <= best {
                return (best, last);
            }
            x = e + 0.5 * core::f64::consts::PI / self.omega;
        }
        // every sample from the last candidate on is at most `R ρᵏ`
        (best.max(wave.0 * exp(self.sigma * lo)), last)
    }

    /// `∫_t^∞` of the slow part's magnitude: to its first zero `z₀ ≥ t` by
    /// the antiderivative `G = R e^{σx}(σ cos + ω sin)(ωx − φ)/(σ² + ω²)`,
    /// then half periods of `R ω e^{σ z₀}(1 + q)/(σ² + ω²)` times `qⁿ`.
    pub(super) fn l1_from(&self, (r, phi): (f64, f64), t: f64) -> f64 {
        if let Some(delta) = self.delta {
            return self.sum_from((r, phi), t, delta);
        }
        let (s, w) = (self.sigma, self.omega);
        let c2 = s * s + w * w;
        let g = |x: f64| {
            let (sin, cos) = cx::sin_cos(w * x - phi);
            r * exp(s * x) * (s * cos + w * sin) / c2
        };
        let z = self.next(phi, 0.5 * core::f64::consts::PI, t);
        let h = s * core::f64::consts::PI / w;
        let q = exp(h);
        (g(z) - g(t)).abs() + r * w * exp(s * z) * (1.0 + q) / (c2 * -cx::exp_m1(h))
    }

    /// Sampled: `Σ_{k≥t}` of the slow part's magnitude, run by run: within
    /// a run of one sign (between the first samples past consecutive zeros
    /// of `cos(ωx − φ)`) the sum is geometric, `R Re(e^{−iφ}(μᵃ − μᵇ)/(1 −
    /// μ))`; once the rest is small against the sum (or after [`RUNS`]
    /// runs) it is bounded: run by run, by the amplitude, or, for a ring
    /// that turns slowly, by the integral of the continuous ring through
    /// the samples ([`Ring::euler_maclaurin`]). Runs after the first are
    /// `⌊π/ω⌋` or one more samples long, so `μᵇ` is `μᵃ` times one of two
    /// powers computed once (the product's rounding, a few ε a run, is far
    /// inside [`Ring::err`], which grows by `256·ε·π` a run).
    fn sum_from(&self, (r, phi): (f64, f64), t: f64, delta: C) -> f64 {
        let (sin_phi, cos_phi) = cx::sin_cos(phi);
        let power = |k: f64| {
            let m = exp(self.sigma * k);
            let (s, c) = cx::sin_cos(self.omega * k);
            (m * c, m * s)
        };
        // 1/(1 − μ) = 1/(−δ)
        let (dr, di) = (-delta.re, -delta.im);
        let d2 = dr * dr + di * di;
        let inv_d2 = 1.0 / d2;
        let run = |pa: (f64, f64), pb: (f64, f64)| {
            let (nr, ni) = (pa.0 - pb.0, pa.1 - pb.1);
            let (qr, qi) = ((nr * dr + ni * di) * inv_d2, (ni * dr - nr * di) * inv_d2);
            (r * (cos_phi * qr + sin_phi * qi)).abs()
        };
        let half = core::f64::consts::PI / self.omega;
        let short = cx::floor(half);
        let steps = [power(short), power(short + 1.0)];
        let mut a = t;
        let mut pa = power(a);
        let mut z = self.next(phi, 0.5 * core::f64::consts::PI, t);
        let mut sum = 0.0;
        // the rest from a run's start `a`, per unit of `ρᵃ`: each run adds
        // at most `R(ρᵃ + ρᵇ)/|1 − μ|` and starts `⌊π/ω⌋` samples or more
        // after the one before, so at most `R(1 + ρˢ)/(|1 − μ|(1 − ρˢ))`
        // (`s = ⌊π/ω⌋`; within `ζ²/2 + 1/(2s)` of the truth for a slow
        // ring), or `R/(1 − ρ)`, a sum of the amplitude
        let per_run =
            r * (1.0 + exp(self.sigma * short)) / (cx::sqrt(d2) * -cx::exp_m1(self.sigma * short));
        let amplitude = r * self.decay_sum();
        let per_unit = per_run.min(amplitude);
        // (|μᵃ| = ρᵃ is at most the sum of the parts' magnitudes)
        let rest = |pa: (f64, f64)| (pa.0.abs() + pa.1.abs()) * per_unit;
        // until the rest is a millionth of the sum (when it lies above its
        // truth by a few thousandths of itself), or a billionth (by the
        // amplitude: up to `π/2` above)
        let stop = if per_run < amplitude { 1e-6 } else { 1e-9 };
        for _ in 0..RUNS {
            // (at once for a part that is zero; after the first run `a` is
            // a run's start)
            if rest(pa) <= stop * sum {
                break;
            }
            let b = ceil_fast(z).max(a);
            let long = b - a - short;
            let pb = if long == 0.0 || long == 1.0 {
                let (x, y) = steps[usize::from(long == 1.0)];
                (pa.0 * x - pa.1 * y, pa.0 * y + pa.1 * x)
            } else {
                power(b)
            };
            sum += run(pa, pb);
            (a, pa) = (b, pb);
            z += half;
        }
        let mut rest = rest(pa);
        if rest > stop * sum && self.omega <= SLOW_TURN {
            let at_a = (r * (cos_phi * pa.0 + sin_phi * pa.1)).abs();
            rest = rest.min(self.euler_maclaurin((r, phi), a, at_a));
        }
        sum + rest
    }

    /// Sampled, a ring that turns slowly: `Σ_{k≥a} |g(k)|` for `g(x) = R
    /// e^{σx} cos(ωx − φ)` (`a` a sample), by Euler–Maclaurin: at most
    /// `∫_a^∞ |g| + |g(a)|/2 + |g'(a)|/12 + ∫_a^∞ |(|g|)''|/12`, the last
    /// counting `|g''| ≤ R|λ|²e^{σx}` and the kinks at the zeros, `2|g'(z)| =
    /// 2Rω e^{σz}`, a geometric sum (`at_a` is `|g(a)|`). Within about
    /// `ω²/6` of the truth (1.5e-4 at `ω = 0.03`); the integral is the
    /// continuous closed form, with its rounding.
    pub(super) fn euler_maclaurin(&self, (r, phi): (f64, f64), a: f64, at_a: f64) -> f64 {
        let continuous = Ring {
            delta: None,
            ..*self
        };
        let (s, w) = (self.sigma, self.omega);
        let lam = cx::hypot(s, w);
        let z = self.next(phi, 0.5 * core::f64::consts::PI, a);
        let g = -cx::exp_m1(s * core::f64::consts::PI / w);
        let ends = 0.5 * at_a + r * exp(s * a) * (lam / 12.0 + lam * lam / (12.0 * -s));
        let kinks = r * w * exp(s * z) / (6.0 * g);
        continuous.l1_from((r, phi), a) + ends + kinks + continuous.err((r, phi), a) / -s
    }

    /// The closed forms' own rounding, relative to `R e^{σt}` (the phase
    /// `ωt` carries `ε·ωt`).
    pub(super) fn err(&self, (r, _): (f64, f64), t: f64) -> f64 {
        256.0 * f64::EPSILON * (2.0 + self.omega * t) * r * exp(self.sigma * t)
    }

    /// `Σ` over the windows `[x₀ + jτ, x₀ + (j+1)τ]`, `j ≥ 0`, of the slow
    /// part's peak in each (sampled: over the samples, `τ = N`): one by
    /// one until what is left is below 1e-13 of the sum (at most
    /// [`RING_WINDOWS`]), the rest bounded by `R e^{σx}` at their starts (a
    /// geometric sum), each window's rounding added. The part at the
    /// windows' ends is `|Re z|` for `z = R e^{(σ + iω)x − iφ}`, carried from
    /// one end to the next by the factor `e^{(σ + iω)τ}` (a few ε a window,
    /// far inside [`Ring::err`]).
    pub(super) fn windows(&self, wave: (f64, f64), x0: f64, tau: f64, ka: f64) -> f64 {
        let (mut sum, mut err) = (0.0, 0.0);
        let mut x = x0;
        let polar = |r: f64, angle: f64| {
            let (s, c) = cx::sin_cos(angle);
            C::new(r * c, r * s)
        };
        let e0 = exp(self.sigma * x0);
        let mut z = polar(wave.0 * e0, self.omega * x0 - wave.1);
        let step = polar(exp(self.sigma * tau), self.omega * tau);
        let mut at_x = z.re.abs();
        // `R e^{σx}` and the rest's geometric factor, for the stop
        let (decay, g) = (exp(self.sigma * tau), -cx::exp_m1(self.sigma * tau));
        let mut envelope = wave.0 * e0;
        // the coefficients' rounding, at most `ka e^{σx}` at each window
        err += ka * e0 / g;
        let sampled = self.delta.is_some();
        if !sampled || self.omega <= SLOW_TURN {
            // a window peaks at its start, at its end, or at its first
            // extremum (`|h|` falls to a zero and rises to a smaller extremum
            // between extrema); extrema lie `π/ω` apart, so `R e^{σe}` there
            // is carried by powers of `q = e^{σπ/ω}` (a few ε a window,
            // inside `err`). Sampled (a ring that turns slowly), the
            // samples are those of `R e^{σx} cos(ωx − φ)` at the integers:
            // the window's samples are at most its ends, the two next to
            // its first extremum `e` ([`near_curve`] when both are inside,
            // else [`ring_near`]), and what the next extremum reaches, if
            // it is inside
            let half = core::f64::consts::PI / self.omega;
            let (s_psi, c_psi) = cx::sin_cos(self.psi);
            let mut e = self.next(wave.1, self.psi, x0);
            let mut amp_e = wave.0 * exp(self.sigma * e);
            let k0 = cx::floor(tau / half);
            let steps = [
                exp(self.sigma * half * k0),
                exp(self.sigma * half * (k0 + 1.0)),
            ];
            let q = exp(self.sigma * half);
            let (stop, eps) = (1e-13 * g, 256.0 * f64::EPSILON);
            let curve = near_curve(self.sigma, self.omega, self.psi);
            for _ in 0..RING_WINDOWS {
                if envelope <= stop * sum {
                    break;
                }
                z = z * step;
                let (end, at_end) = (x + tau, z.re.abs());
                let inner = if e > end {
                    at_end
                } else if !sampled {
                    amp_e * c_psi
                } else {
                    let near = |k: f64| {
                        let inside = k >= x && k <= end;
                        let d = k - e;
                        if inside {
                            amp_e
                                * ring_near(
                                    self.sigma * d,
                                    self.omega * d,
                                    (self.psi, s_psi, c_psi),
                                )
                        } else {
                            0.0
                        }
                    };
                    let next = if e + half <= end {
                        amp_e * q * c_psi
                    } else {
                        at_end
                    };
                    let below = floor_fast(e);
                    let both = below >= x && below + 1.0 <= end;
                    let by_near = match curve {
                        // both samples inside: the nearer bounds them, by
                        // [`near_curve`]
                        Some(k2) if both => {
                            let d = (e - below).min(below + 1.0 - e);
                            amp_e * (c_psi - k2 * d * d)
                        }
                        _ => near(below).max(near(below + 1.0)),
                    };
                    by_near.max(next)
                };
                sum += at_x.max(inner);
                err += eps * (2.0 + self.omega * x) * envelope;
                (x, at_x) = (end, at_end);
                envelope *= decay;
                // the first extremum from the next window's start on
                if e < x {
                    let k = floor_fast((x - e) / half) + 1.0;
                    amp_e *= if k == k0 {
                        steps[0]
                    } else if k == k0 + 1.0 {
                        steps[1]
                    } else {
                        exp(self.sigma * half * k)
                    };
                    e += k * half;
                }
            }
            return sum + self.windows_rest(wave, x, tau) + err;
        }
        for _ in 0..RING_WINDOWS {
            // (or fewer, once the remainder is below 1e-13 of the sum)
            if envelope / g <= 1e-13 * sum {
                break;
            }
            // a window's end opens the next
            z = z * step;
            let (peak, at_end) = self.peak_to(wave, (x, at_x), (x + tau, z.re.abs()));
            sum += peak;
            err += self.err(wave, x);
            (x, at_x) = (x + tau, at_end);
            envelope *= decay;
        }
        sum + self.windows_rest(wave, x, tau) + err
    }

    /// The peak from `t` on of this ring's part `wave` and the faster
    /// ring `other`'s part `wave_o` together: each `Re[K e^{λx}]` with `K =
    /// R e^{−iφ}` (sampled, `λ` in logarithms), so their sum from `t` on is
    /// `Re[e^{λs}(A₁ + A₂E(s))]`, `A₁ = K_t + K_{o,t}`, `A₂ = K_{o,t} δ`, `δ =
    /// λ_o − λ`, whose amplitude [`beat::amplitude_peak`] bounds, with the
    /// closed forms' rounding (the envelopes of the coefficients' are the
    /// caller's).
    pub(super) fn joint_peak(
        &self,
        other: &Ring,
        (wave, wave_o): ((f64, f64), (f64, f64)),
        t: f64,
    ) -> f64 {
        let at = |ring: &Ring, (r, phi): (f64, f64)| {
            let (sin, cos) = cx::sin_cos(ring.omega * t - phi);
            C::new(cos, sin).scale(r * exp(ring.sigma * t))
        };
        let (k, ko) = (at(self, wave), at(other, wave_o));
        let delta = C::new(other.sigma - self.sigma, other.omega - self.omega);
        let peak = beat::amplitude_peak(k + ko, ko * delta, delta, -self.sigma);
        peak + self.err(wave, t) + other.err(wave_o, t)
    }

    /// What [`Ring::windows`] leaves past the windows from `x` on: at most
    /// `R e^{σx}` per window, a geometric sum.
    pub(super) fn windows_rest(&self, wave: (f64, f64), x: f64, tau: f64) -> f64 {
        wave.0 * exp(self.sigma * x) / -cx::exp_m1(self.sigma * tau)
    }
}

/// Most runs of one sign a sampled ring's tail sum takes one by one
/// ([`Ring::sum_from`]) before it bounds the rest.
const RUNS: u32 = 64;

/// A sampled ring turning at most this much a sample (rad) has its dwell
/// windows summed with the samples next to each extremum bounded by
/// [`ring_near`] (a few products) rather than evaluated (an exponential
/// and a cosine each, for every window); the next extremum's value, which
/// bounds the window's later samples, is then below those samples unless
/// the ring loses less than `ω²/8 = 0.5 %` a half period.
pub(super) const SLOW_TURN: f64 = 0.2;

/// `⌊x⌋` for `x ≥ 0` by a conversion where it is exact (below 2⁵²), without
/// the library call of the windows' inner loops.
pub(super) fn floor_fast(x: f64) -> f64 {
    if (0.0..4.5e15).contains(&x) {
        // (a signed conversion is one instruction, an unsigned one a few)
        (x as i64) as f64
    } else {
        cx::floor(x)
    }
}

/// `⌈x⌉` for `x ≥ 0`, as [`floor_fast`].
pub(super) fn ceil_fast(x: f64) -> f64 {
    let f = floor_fast(x);
    if f < x {
        f + 1.0
    } else {
        f
    }
}

/// An upper bound on `e^{y}|cos(ψ + x)|` for the small `y = σd`, `x = ωd` at
/// a distance `d` (|d| < 1) from an extremum, where `ωe − φ = ψ` (mod π,
/// `ψ = atan2(σ, ω)` in `(−π/2, 0]`): `cos(ψ + x) = cos ψ cos x − sin ψ
/// sin x` with `cos x ≤ 1 − x²/2 + x⁴/24`, `sin x ≤ x − x³/6 + x⁵/120`
/// (`x ≥ 0`) or `≤ x − x³/6` (`x < 0`), and `e^y ≤ 1 + y + y²/2` (`y ≤ 0`)
/// or `≤ 1 + y + y²/2 + 0.28y³` (`0 ≤ y ≤ 1/2`); the cosine's factor at
/// most 1 where `ψ + x` leaves `(−π/2, π/2)`.
pub(super) fn ring_near(y: f64, x: f64, (psi, s_psi, c_psi): (f64, f64, f64)) -> f64 {
    let ey = if y <= 0.0 {
        1.0 + y + 0.5 * y * y
    } else if y <= 0.5 {
        // the remainder y³e^ξ/6 with ξ ≤ 1/2
        1.0 + y * (1.0 + y * (0.5 + 0.28 * y))
    } else {
        return exp(y);
    };
    let x2 = x * x;
    let cos_x = 1.0 - 0.5 * x2 + x2 * x2 / 24.0;
    let sin_x = if x >= 0.0 {
        x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0))
    } else {
        x - x * x2 / 6.0
    };
    // (−sin ψ ≥ 0; the sum is cos(ψ + x), positive while ψ + x > −π/2)
    let c = c_psi * cos_x - s_psi * sin_x;
    let positive = psi + x > -0.5 * core::f64::consts::PI && psi + x < 0.5 * core::f64::consts::PI;
    ey * if positive { c.min(1.0) } else { 1.0 }
}

/// For a ring that turns slowly (at most 0.1 rad a sample) whose samples
/// next to an extremum keep their sign: `k` such that `e^{σd} cos(ψ + ωd)
/// ≤ cos ψ − k d²` for `|d| ≤ 1/2` (`d` the distance from the extremum, as
/// in [`ring_near`]; the nearer of the two samples around it is at most
/// half a sample away). The function `h(d) = e^{σd} cos(ψ + ωd)` has
/// `h'(0) = 0` (`tan ψ = σ/ω`) and `−h''(d) = |λ|² e^{σd} cos(ωd − ψ)`, at
/// least `|λ|² e^{σ/2} cos(ω/2 − ψ)` while `ω/2 − ψ < π/2` (which also
/// keeps `ψ + ωd` inside `(−π/2, π/2)`, so `h > 0`), and Taylor's
/// remainder gives `k` as half that (less a millionth, for the rounding).
/// One product a window instead of two polynomial bounds; within
/// `|λ|³/8` of the sample (the curvature's change over half a sample),
/// 1.3e-4 of the peak at `ω = 0.1`.
pub(super) fn near_curve(sigma: f64, omega: f64, psi: f64) -> Option<f64> {
    let arg = 0.5 * omega - psi;
    if !(omega <= 0.1 && sigma < 0.0 && arg < 0.5 * core::f64::consts::PI) {
        return None;
    }
    let lam2 = sigma * sigma + omega * omega;
    let k = 0.5 * lam2 * exp(0.5 * sigma) * cx::sin_cos(arg).1 * (1.0 - 1e-6);
    (k > 0.0).then_some(k)
}
