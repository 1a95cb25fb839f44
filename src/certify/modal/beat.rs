//! What a signal may add past the end of a walk when the loop is not
//! decoupled and both blocks ring: controller and observer poles `α` and
//! `β` close together, so that the signal beats between them and its
//! envelopes, built from coefficients that nearly cancel, lie far above it.
//!
//! From the walk's end on, with `s` the time since, every signal of such a
//! loop is `Re[e^{αs}(A₁ + A₂ E(s))]`, `E(s) = (e^{δs} − 1)/δ` (`δ = β − α`,
//! `E(s) = s` at `δ = 0`): the functions `Re, Im` of `e^{αs}` and of
//! `e^{αs}E(s)` span what `e^{αs}` and `e^{βs}` span, and do so without
//! cancellation however close the poles. Their value and first three
//! derivatives at `s = 0` form a triangular-like 4×4 system, `E⁽ⁿ⁾(0)`
//! being the divided differences of `λⁿ` at `α, β`; the signal's own four
//! (the walk has them) give `A₁, A₂`. The first part is a [`Ring`], in
//! closed form; the second is at most `|A₂| e^{σs} E_ρ(s)` with `σ = Re α`
//! and `E_ρ(s) = (1 − e^{−ρs})/ρ ≤ min(s, 1/ρ)`, `ρ = −Re δ ≥ 0` (`α` is the
//! pole that decays slower), whose integral, peak and sums over windows are
//! closed forms too.
//!
//! At the samples the same holds with `μᵏ` for `e^{αs}`, the divided
//! difference `gₖ = (νᵏ − μᵏ)/(ν − μ)` for `e^{αs}E(s)`, and the forward
//! differences for the derivatives: `Δⁿ` of `μᵏ` at 0 is `(μ − 1)ⁿ`, of
//! `gₖ` the divided difference of `(z − 1)ⁿ`, so the system is the one above
//! at the nodes `μ − 1`, `ν − 1`. Then `|gₖ| ≤ |μ|^{k−1} min(k, 1/(1 − r))`,
//! `r = |ν|/|μ| ≤ 1`.

use nalgebra::{Matrix4, Vector4};

use super::cx::{self, exp, powi, C};
use super::ring::{Ring, SLOW_TURN};

/// The frame of a beating loop: its slower pole `α`, `ρ`, and the inverse
/// of the jets' system in the time scale `1/|α|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Beat {
    /// `e^{αs}` and `e^{βs}`
    ring: Ring,
    second: Ring,
    rho: f64,
    /// `δ = β − α`
    delta: C,
    /// `|α|` (sampled: `|μ − 1|`), the time scale of the system
    scale: f64,
    sampled: bool,
    inverse: Matrix4<f64>,
    /// `|V|`, for the solve's rounding
    system: Matrix4<f64>,
}

/// The closed forms' and the solve's rounding, per unit of the terms'
/// size: as `KAPPA` in `modal.rs`, an estimate with a wide margin (a 4×4
/// solve loses a few ε times its growth, which `|V⁻¹||V|` carries).
const SOLVE: f64 = 64.0 * f64::EPSILON;

impl Beat {
    /// For the poles `α` and `β` of the two blocks (either of each
    /// conjugate pair; sampled, the nodes `μ − 1` and `ν − 1`); `None` unless
    /// both are complex and stable and the system is invertible.
    pub(super) fn new(a: C, b: C, sampled: bool) -> Option<Self> {
        if a.im == 0.0 || b.im == 0.0 {
            return None;
        }
        // both with positive imaginary parts; the decay rate and turn of
        // each (sampled: `ln|μ|` and `arg μ` a sample)
        let (a, b) = (C::new(a.re, a.im.abs()), C::new(b.re, b.im.abs()));
        let rate = |z: C| if sampled { z.log1p() } else { (z.re, z.im) };
        // `α` the slower
        let (a, b) = if rate(a).0 >= rate(b).0 {
            (a, b)
        } else {
            (b, a)
        };
        let ((sa, wa), (sb, wb)) = (rate(a), rate(b));
        let scale = a.abs();
        if !(sa < 0.0 && scale.is_finite() && scale > 0.0) {
            return None;
        }
        let (x, y) = (a.scale(1.0 / scale), b.scale(1.0 / scale));
        let x2 = x * x;
        let x3 = x2 * x;
        // E⁽ⁿ⁾(0) = (βⁿ − αⁿ)/(β − α): 0, 1, α + β, α² + αβ + β²
        let h1 = x + y;
        let h2 = x2 + x * y + y * y;
        let v = Matrix4::new(
            1.0, 0.0, 0.0, 0.0, //
            x.re, x.im, 1.0, 0.0, //
            x2.re, x2.im, h1.re, h1.im, //
            x3.re, x3.im, h2.re, h2.im,
        );
        let inverse = v.try_inverse()?;
        let ring = |z: C, (sigma, omega): (f64, f64)| Ring {
            at: 0,
            other: 0,
            sigma,
            omega,
            psi: cx::atan2(sigma, omega),
            im: z.im,
            delta: sampled.then_some(z),
        };
        let rho = (sa - sb).max(0.0);
        let fine = inverse.iter().all(|v| v.is_finite()) && rho.is_finite();
        fine.then_some(Self {
            ring: ring(a, (sa, wa)),
            second: ring(b, (sb, wb)),
            rho,
            delta: b - a,
            scale,
            sampled,
            inverse,
            system: v.abs(),
        })
    }

    /// Bounds `(sup, ∫, windows)` on a signal from the walk's end on, from
    /// its value and first three derivatives there (`jets`) with their
    /// rounding bounds (`err`): the peak and integral of `|h|` over
    /// `s ≥ 0`, and, for `windows = Some((x₀, τ))`, the sum over the windows
    /// `[x₀ + jτ, x₀ + (j+1)τ]` (`x₀ ≥ 0`) of the peak in each; the peak
    /// only as tight as it may matter against `found`, the walk's.
    pub(super) fn rest(
        &self,
        jets: [f64; 4],
        err: [f64; 4],
        (with_l1, windows_at, found): (bool, Option<(f64, f64)>, f64),
    ) -> (f64, f64, f64) {
        let mut unit = 1.0;
        let mut j = Vector4::zeros();
        let mut e = Vector4::zeros();
        for n in 0..4 {
            j[n] = jets[n] * unit;
            e[n] = err[n] * unit;
            unit /= self.scale;
        }
        let c = self.inverse * j;
        // what the jets' rounding and the solve's may move the coefficients
        let dc = self.inverse.abs() * (e + (self.system * c.abs() + j.abs()) * SOLVE);
        let (r, phi) = (cx::hypot(c[0], c[1]), cx::atan2(c[1], c[0]));
        let ring = &self.ring;
        // the first part's error, `|Δc₀| + |Δc₁|` at most at `s = 0` and
        // decaying like `e^{σs}`, with the closed form's own rounding
        let r_err = dc[0] + dc[1] + ring.err((r, phi), 0.0);
        // the second part's coefficient `A₂ = c₂ − i c₃` and amplitude, back
        // to seconds (`E` is a time, the scaled one `|α|` times it)
        let a2 = C::new(c[2], -c[3]).scale(self.scale);
        let da2 = (dc[2] + dc[3]) * self.scale;
        let (r2, phi2) = (a2.abs(), cx::atan2(c[3], c[2]));
        let amp2 = r2 + da2;
        let (sigma, rho) = (-ring.sigma, self.rho);
        let envelope = Envelope {
            sigma,
            rho,
            sampled: self.sampled,
        };
        let c1 = C::new(c[0], -c[1]);
        let parts = ring.sup_between((r, phi), 0.0, f64::INFINITY) + r_err + amp2 * envelope.peak();
        let at = (with_l1, windows_at);
        // the amplitude `|μ|ᵏ(m + a₂|μ|⁻¹ min(k, (1 − rᵏ)/(1 − r)))` at the
        // samples, as a function of a real `k`
        let sup = parts.min(if self.sampled {
            let mu = exp(-sigma);
            let k = amp2 / (mu * -cx::exp_m1(-rho));
            self.peak((r + r_err, amp2 / mu, k))
        } else {
            self.peak((r + r_err, amp2, amp2 / rho))
        });
        // or the peak of the amplitude itself, beats included, where the
        // peak may matter against the walk's (`found`)
        let sup = if sup > found {
            let (a2s, beat) = self.amplitude_form(a2);
            let err = r_err + da2 * envelope.peak();
            sup.min(amplitude_peak(c1, a2s, beat, sigma) + err)
        } else {
            sup
        };
        if self.sampled || !with_l1 {
            let l1 = if !with_l1 {
                f64::INFINITY
            } else {
                let ring_l1 = ring.l1_from((r, phi), 0.0) + r_err * ring.decay_sum();
                ring_l1 + (amp2 * envelope.l1()).min(self.sampled_ramp(a2, da2, envelope))
            };
            return self.apart((c1, r_err), (a2, da2), envelope, (sup, l1), at);
        }
        let decay = ring.decay_sum();
        let first_l1 = ring.l1_from((r, phi), 0.0) + r_err * decay;
        // the second part's integral: by its amplitude, or, as `E(s)` is
        // `s` within `|δ|s²/2`, a ring times `s` (its zeros the ring's) plus
        // that, whose integral is `|δ|/σ³`
        let by_amplitude = amp2 * envelope.l1();
        let by_ramp = ramp_l1(ring, (r2, phi2))
            + r2 * self.delta.abs() / (sigma * sigma * sigma)
            + da2 / (sigma * (sigma + rho));
        // or, as `E(s)` is the real `E_ρ(s)` within `|Im δ| s²/2`, that
        // times the ring (its zeros the ring's again), whose integral is the
        // difference of two rings' over `ρ`, `(L(σ) − L(σ + ρ))/ρ` (decay
        // rates `σ` and `σ + ρ`; its cancellation bounded, and left to the
        // ramp where `ρ` is small)
        let by_weight = if rho > 1e-3 * sigma {
            let faster = Ring {
                sigma: ring.sigma - rho,
                psi: cx::atan2(ring.sigma - rho, ring.omega),
                ..*ring
            };
            let (slow, fast) = (
                ring.l1_from((r2, phi2), 0.0),
                faster.l1_from((r2, phi2), 0.0),
            );
            (slow - fast + SOLVE * slow) / rho
                + r2 * self.delta.im.abs() / (sigma * sigma * sigma)
                + da2 / (sigma * (sigma + rho))
        } else {
            f64::INFINITY
        };
        let l1 = first_l1 + by_amplitude.min(by_ramp).min(by_weight);
        self.apart((c1, r_err), (a2, da2), envelope, (sup, l1), at)
    }

    /// The signal as `Re[e^{(−σ+iω)s} G(s)]`, `G(s) = A₁ + A₂′E(s)`, `E(s) =
    /// (e^{δ′s} − 1)/δ′`: continuous `A₂′ = A₂`, `δ′ = δ`; at the samples
    /// (`s = k`), `gₖ/μᵏ = (wᵏ − 1)/(μ(w − 1))` with `w = ν/μ`, so `δ′ = ln
    /// w` and `A₂′ = A₂ δ′/(ν − μ)` (`ln(1 + x)/x → 1` without cancellation
    /// as the modes meet). Returns `(A₂′, δ′)`.
    fn amplitude_form(&self, a2: C) -> (C, C) {
        if !self.sampled {
            return (a2, self.delta);
        }
        let mu = C::new(1.0, 0.0) + self.ring.delta.unwrap_or(C::new(0.0, 0.0));
        let x = self.delta / mu;
        let (log_r, arg) = x.log1p();
        let d = C::new(log_r, arg);
        // ln(1 + x)/x, by its series where x is small
        let ratio = if x.abs() < 1e-4 {
            C::new(1.0, 0.0) - x.scale(0.5) + x * x.scale(1.0 / 3.0)
        } else {
            d / x
        };
        (a2 * ratio / mu, d)
    }

    /// At the samples, the second part's sum as a ramp: `gₖ = kμ^{k−1}`
    /// within `|μ|^{k−1}|ν/μ − 1| k(k − 1)/2`, whose sum is `|ν/μ − 1|
    /// |μ|/(1 − |μ|)³`; `Σ k|Re(A₂μ^{k−1})|`, for a ring that turns slowly,
    /// by Euler–Maclaurin on `s g(s)`, `g(s) = R₂ e^{−σs} cos(ωs − φ₂)` with
    /// `A₂/μ = R₂e^{−iφ₂}`: at most `∫₀^∞ s|g| + |g(0)|/12 + ∫|(s|g|)''|/12`,
    /// the last by `|(sg)''| ≤ R₂e^{−σs}(2|λ| + s|λ|²)` and the kinks at the
    /// zeros `zₙ`, `2zₙ|g'(zₙ)| = 2zₙR₂ω e^{−σzₙ}`, an arithmetic-geometric
    /// sum (`∞` for a ring that turns fast).
    fn sampled_ramp(&self, a2: C, da2: f64, envelope: Envelope) -> f64 {
        let ring = &self.ring;
        let (sigma, w) = (-ring.sigma, ring.omega);
        if w > SLOW_TURN {
            return f64::INFINITY;
        }
        // A₂/μ, μ = 1 + node
        let mu = C::new(1.0, 0.0) + ring.delta.unwrap_or(C::new(0.0, 0.0));
        let b = a2 / mu;
        let (r2, phi2) = (b.abs(), cx::atan2(-b.im, b.re));
        let continuous = Ring {
            delta: None,
            ..*ring
        };
        let lam = cx::hypot(sigma, w);
        let half = core::f64::consts::PI / w;
        let z0 = continuous.next(phi2, 0.5 * core::f64::consts::PI, 0.0);
        let q = exp(-sigma * half);
        let g = -cx::exp_m1(-sigma * half);
        let kinks = 2.0 * r2 * w * exp(-sigma * z0) * (z0 / g + half * q / (g * g)) / 12.0;
        let smooth = r2 * (2.0 * lam / sigma + lam * lam / (sigma * sigma)) / 12.0;
        let em = ramp_l1(&continuous, (r2, phi2)) + r2 / 12.0 + smooth + kinks;
        let rho_mu = exp(-sigma);
        let off = (self.delta / mu).abs() * rho_mu / powi(-cx::exp_m1(-sigma), 3);
        em + a2.abs() * off + da2 * envelope.l1()
    }

    /// The peak of an amplitude `e^{−σs}(m + a s)`, or `e^{−σs}(m + k(1 −
    /// e^{−ρs}))` (the second part's `E_ρ ≤ s`, and `E_ρ` itself: `k =
    /// a₂/ρ`; sampled, `a = a₂/|μ|`, `k = a₂/(|μ|(1 − r))`): the first
    /// largest at `s = 1/σ − m/a`; the second, `(m + k)e^{−σs} −
    /// ke^{−(σ+ρ)s}`, where `e^{−ρs} = σ(m + k)/((σ + ρ)k)` (a hair above,
    /// for the rounding of that point: the top is flat), and at most `m + k`.
    fn peak(&self, (m, a, k): (f64, f64, f64)) -> f64 {
        let (sigma, rho) = (-self.ring.sigma, self.rho);
        let top = 1.0 / sigma - m / a;
        let by_ramp = if top > 0.0 {
            a / sigma * exp(-sigma * top)
        } else {
            m
        };
        let at = sigma * (m + k) / ((sigma + rho) * k);
        let exact = if rho.is_nan() || rho <= 1e-6 * sigma {
            // (left to the ramp)
            f64::INFINITY
        } else if at < 1.0 {
            let s = -cx::ln(at) / rho;
            ((m + k) * exp(-sigma * s) - k * exp(-(sigma + rho) * s)) * (1.0 + 1e-12)
        } else {
            // falling from the start
            m
        };
        let exact = if exact.is_finite() {
            exact
        } else {
            f64::INFINITY
        };
        by_ramp.min(exact).min(m + k)
    }

    /// The bounds `(sup, l1)` of the joint form against those of the two
    /// modes apart, `Re[(A₁ − K)e^{αs} + K e^{βs}]` with `K = A₂/δ` (sampled
    /// `μᵏ`, `νᵏ`, `δ = ν − μ`): tighter where the poles are far enough
    /// apart that `K` does not cancel much (each part a ring in closed
    /// form); the windows in the form whose integral was the tighter
    /// (summing both would double the cost for little).
    fn apart(
        &self,
        (c1, r_err): (C, f64),
        (a2, da2): (C, f64),
        envelope: Envelope,
        (mut sup, mut l1): (f64, f64),
        (with_l1, windows_at): (bool, Option<(f64, f64)>),
    ) -> (f64, f64, f64) {
        let ring = &self.ring;
        let k = a2 / self.delta;
        let dk = da2 / self.delta.abs();
        let waves = [c1 - k, k].map(|z| (z.abs(), cx::atan2(-z.im, z.re)));
        let errs = [r_err + dk, dk];
        let rings = [ring, &self.second];
        let mut apart = false;
        // (not worth summing where the two modes' parts nearly cancel: at
        // least `|K|` each against `|A₁| + |A₂|/σ` for the joint form)
        let worth = k.abs() < 4.0 * (c1.abs() + a2.abs() * envelope.sigma.recip());
        if worth && waves.iter().all(|w| w.0.is_finite()) {
            let (mut l, mut p) = (0.0, 0.0);
            for (ring, (w, e)) in rings.iter().zip(waves.iter().zip(errs)) {
                if with_l1 {
                    l += ring.l1_from(*w, 0.0) + (e + ring.err(*w, 0.0)) * ring.decay_sum();
                }
                p += ring.sup_between(*w, 0.0, f64::INFINITY) + e + ring.err(*w, 0.0);
            }
            if !with_l1 {
                l = f64::INFINITY;
            }
            apart = l < l1;
            (l1, sup) = (l1.min(l), sup.min(p));
        }
        let windows = windows_at.map_or(0.0, |(x0, tau)| {
            if apart {
                let each = rings.iter().zip(waves.iter().zip(errs));
                return each
                    .map(|(ring, (w, e))| ring.windows(*w, x0, tau, e))
                    .sum();
            }
            let wave = (c1.abs(), cx::atan2(-c1.im, c1.re));
            let second = (a2.abs() + da2) * envelope.windows(x0, tau);
            ring.windows(wave, x0, tau, r_err) + second
        });
        (sup, l1, windows)
    }
}

/// The second part's envelope `e^{−σs} E_ρ(s)` (sampled: `|μ|^{k−1} min(k,
/// 1/(1 − r))`, `σ = −ln|μ|`, `r = e^{−ρ}`) and its integral, peak and
/// sums over windows.
#[derive(Debug, Clone, Copy)]
struct Envelope {
    /// the slower mode's decay rate (positive) and the gap to the other's
    sigma: f64,
    rho: f64,
    sampled: bool,
}

impl Envelope {
    /// `∫₀^∞ e^{−σs}E_ρ(s) = 1/(σ(σ + ρ))`; sampled `Σ_k |μ|^{k−1}(1 −
    /// rᵏ)/(1 − r) = 1/((1 − |μ|)(1 − r|μ|))`.
    fn l1(&self) -> f64 {
        let (s, r) = (self.sigma, self.rho);
        if self.sampled {
            1.0 / (-cx::exp_m1(-s) * -cx::exp_m1(-s - r))
        } else {
            1.0 / (s * (s + r))
        }
    }

    /// `max s e^{−σs} = 1/(eσ)`, or `1/ρ` (sampled: `k|μ|^{k−1} ≤
    /// 1/(e|μ|σ)`, or `1/(|μ|(1 − r))`).
    fn peak(&self) -> f64 {
        let (s, r) = (self.sigma, self.rho);
        let e = core::f64::consts::E;
        if self.sampled {
            exp(s) * (1.0 / (e * s)).min(1.0 / -cx::exp_m1(-r))
        } else {
            (1.0 / (e * s)).min(1.0 / r)
        }
    }

    /// `Σⱼ` of the envelope's peak over `[x₀ + jτ, x₀ + (j+1)τ]`: at most
    /// `e^{−σxⱼ}E_ρ(xⱼ + τ)`, by `E_ρ(x) ≤ x` an arithmetic-geometric sum,
    /// by `E_ρ ≤ 1/ρ` a geometric one (sampled: `|μ|^{xⱼ−1}` and `1/(1 −
    /// r)`).
    fn windows(&self, x0: f64, tau: f64) -> f64 {
        let (s, r) = (self.sigma, self.rho);
        let q = exp(-s * tau);
        let g = -cx::exp_m1(-s * tau);
        let ramp = (x0 + tau) / g + tau * q / (g * g);
        let (flat, start) = if self.sampled {
            (1.0 / (-cx::exp_m1(-r) * g), exp(-s * (x0 - 1.0)))
        } else {
            (1.0 / (r * g), exp(-s * x0))
        };
        start * ramp.min(flat)
    }
}

/// `∫₀^∞ s |R e^{σs} cos(ωs − φ)| ds` (`σ < 0`): to the first zero `z₀ ≥ 0`
/// by the antiderivative `K(s) = R e^{σs}[s(σ cos + ω sin) − ((σ² − ω²) cos +
/// 2σω sin)/c]/c` (`c = σ² + ω²`, the functions of `ωs − φ`), then half
/// periods `h = π/ω` apart: at the zeros `K = ±R e^{σz} ω (z − 2σ/c)/c`
/// with alternating signs, so each half period adds `R ω e^{σzₙ}((1 + q)(zₙ
/// − 2σ/c) + q h)/c` (`q = e^{σh}`), an arithmetic-geometric sum in `n`;
/// with the closed form's rounding.
fn ramp_l1(ring: &Ring, (r, phi): (f64, f64)) -> f64 {
    let (s, w) = (ring.sigma, ring.omega);
    let c = s * s + w * w;
    let k = |x: f64| {
        let (sin, cos) = cx::sin_cos(w * x - phi);
        r * exp(s * x) * (x * (s * cos + w * sin) - ((s * s - w * w) * cos + 2.0 * s * w * sin) / c)
            / c
    };
    let z0 = ring.next(phi, 0.5 * core::f64::consts::PI, 0.0);
    let h = core::f64::consts::PI / w;
    let q = exp(s * h);
    let g = -cx::exp_m1(s * h);
    let e0 = r * w * exp(s * z0) / c;
    let first = (k(z0) - k(0.0)).abs();
    let base = (1.0 + q) * (z0 - 2.0 * s / c) + q * h;
    let halves = e0 * (base / g + (1.0 + q) * h * q / (g * g));
    let size = r * (2.0 / (s * s) + 2.0 * w / -(s * s * s));
    first + halves + 256.0 * f64::EPSILON * size
}

/// Beats slower than this many decay rates have their peak from
/// [`amplitude_peak`] (its grid then takes some 20(1 + BEATS) steps a decay
/// time); faster ones are left to the two rings' peaks, which their
/// drifting phases meet anyway.
const BEATS: f64 = 4.0;

/// `sup_{s≥0} e^{−σs}|A₁ + A₂E(s)|`, `E(s) = (e^{δs} − 1)/δ` (`Re δ ≤ 0`),
/// which bounds the signal's magnitude (beats and all), for `|δ| ≤ BEATS·σ`
/// (else infinite): on a grid of steps `Δ = 0.05/(σ + |δ|)`, `E` and
/// `e^{δs}` carried by `E(s + Δ) = E(s) + e^{δs}E(Δ)`, each step's top at
/// most the larger end of `F² = e^{−2σs}|G|²` plus `Δ²/8` times a bound on
/// `(F²)''` there (`G' = A₂e^{δs}`, `G'' = δG'`); until the largest `F`
/// can reach from where the grid stands, `|G|` growing by at most `|A₂|` a
/// unit of time, is below the largest top (or after 1024 steps, then at
/// most `e^{−σs}(|A₁| + |A₂|s)`, which falls past `1/σ − |A₁|/|A₂|`).
pub(super) fn amplitude_peak(a1: C, a2: C, delta: C, sigma: f64) -> f64 {
    let (m, a) = (a1.abs(), a2.abs());
    let d = delta.abs();
    if sigma.is_nan() || sigma <= 0.0 || !(m + a).is_finite() {
        return f64::INFINITY;
    }
    if a == 0.0 {
        return m;
    }
    // (for slow beats only: past a few decay rates the rings' phases drift
    // apart so fast that the sum of their peaks is met anyway, and the grid
    // would be long)
    if d > BEATS * sigma {
        return f64::INFINITY;
    }
    let step = 0.05 / (sigma + d);
    // E(Δ) = Δ φ₁(δΔ), e^{δΔ} = 1 + δE(Δ)
    let z = delta.scale(step);
    let phi1 = C::new(1.0, 0.0)
        + z * (C::new(0.5, 0.0) + z * (C::new(1.0 / 6.0, 0.0) + z * C::new(1.0 / 24.0, 0.0)));
    let e_step = phi1.scale(step);
    let turn = C::new(1.0, 0.0) + delta * e_step;
    let fall = exp(-sigma * step);
    let falls_from = (1.0 / sigma - m / a).max(0.0);
    let (mut e, mut rot, mut decay, mut s) = (C::new(0.0, 0.0), C::new(1.0, 0.0), 1.0, 0.0);
    // `|G(s)|²`, carried from each step to the next
    let mut g2 = a1.re * a1.re + a1.im * a1.im;
    let mut f2 = g2;
    let mut best = f2;
    for n in 0..512 {
        // from here on `|G|` grows by at most `a` a unit of time, so `F` is
        // at most the peak of `e^{−σs}(|G(s)| + a u)`, `u ≥ 0`: `(a/σ)
        // e^{σ|G|/a − 1}`, or by `e^{x−1} ≤ x + 1/e` (`x ≤ 1`, the chord of
        // a convex function) `|G| + a/(eσ)`, which spares the exponential
        // on three steps in four
        let here = cx::sqrt(g2);
        let ahead = if a <= sigma * here {
            decay * here
        } else if n % 4 == 0 {
            decay * a / sigma * exp(sigma * here / a - 1.0)
        } else {
            decay * (here + a / (core::f64::consts::E * sigma))
        };
        if ahead * ahead <= best {
            return cx::sqrt(best) * (1.0 + 1e-9);
        }
        let g = here + a * step;
        let curve =
            4.0 * sigma * sigma * g * g + 8.0 * sigma * g * a + 2.0 * a * a + 2.0 * g * a * d;
        e = e + rot * e_step;
        rot = rot * turn;
        decay *= fall;
        s += step;
        let g1 = a1 + a2 * e;
        g2 = g1.re * g1.re + g1.im * g1.im;
        let f2_next = g2 * decay * decay;
        let top = f2.max(f2_next) + step * step * curve * (decay / fall) * (decay / fall) / 8.0;
        best = best.max(top);
        f2 = f2_next;
    }
    let upper = if s >= falls_from {
        decay * (m + a * s)
    } else {
        exp(-sigma * falls_from) * (m + a * falls_from)
    };
    cx::sqrt(best).max(upper) * (1.0 + 1e-9)
}
