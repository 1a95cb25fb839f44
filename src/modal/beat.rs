//! What a signal may add past the end of a walk when the loop is not
//! decoupled and both blocks ring (continuous time): controller and
//! observer poles `α` and `β` close together, so that the signal beats
//! between them and its envelopes, built from coefficients that nearly
//! cancel, lie far above it.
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

use nalgebra::{Matrix4, Vector4};

use super::cx::{self, exp, C};
use super::Ring;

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
    /// `|α|`, the time scale of the system
    scale: f64,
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
    /// conjugate pair); `None` unless both are complex and stable and the
    /// system is invertible.
    pub(super) fn new(a: C, b: C) -> Option<Self> {
        if a.im == 0.0 || b.im == 0.0 {
            return None;
        }
        // both with positive imaginary parts, `α` the slower
        let (a, b) = (C::new(a.re, a.im.abs()), C::new(b.re, b.im.abs()));
        let (a, b) = if a.re >= b.re { (a, b) } else { (b, a) };
        let scale = a.abs();
        if !(a.re < 0.0 && scale.is_finite() && scale > 0.0) {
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
        let ring = |z: C| Ring {
            at: 0,
            other: 0,
            sigma: z.re,
            omega: z.im,
            psi: cx::atan2(z.re, z.im),
            im: z.im,
            delta: None,
        };
        let rho = (a.re - b.re).max(0.0);
        let fine = inverse.iter().all(|v| v.is_finite()) && rho.is_finite();
        fine.then_some(Self {
            ring: ring(a),
            second: ring(b),
            rho,
            delta: b - a,
            scale,
            inverse,
            system: v.abs(),
        })
    }

    /// Bounds `(sup, ∫, windows)` on a signal from the walk's end on, from
    /// its value and first three derivatives there (`jets`) with their
    /// rounding bounds (`err`): the peak and integral of `|h|` over
    /// `s ≥ 0`, and, for `windows = Some((x₀, τ))`, the sum over the windows
    /// `[x₀ + jτ, x₀ + (j+1)τ]` (`x₀ ≥ 0`) of the peak in each.
    pub(super) fn rest(
        &self,
        jets: [f64; 4],
        err: [f64; 4],
        windows_at: Option<(f64, f64)>,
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
        let decay = ring.decay_sum();
        let first_l1 = ring.l1_from((r, phi), 0.0) + r_err * decay;
        // the second part's integral: by its amplitude, or, as `E(s)` is
        // `s` within `|δ|s²/2`, a ring times `s` (its zeros the ring's) plus
        // that, whose integral is `|δ|/σ³`
        let by_amplitude = amp2 / (sigma * (sigma + rho));
        let by_ramp = ramp_l1(ring, (r2, phi2))
            + r2 * self.delta.abs() / (sigma * sigma * sigma)
            + da2 / (sigma * (sigma + rho));
        let mut l1 = first_l1 + by_amplitude.min(by_ramp);
        // the peak: of the ring plus the second part's, or of the
        // amplitude `e^{σs}(m + a₂ s)` (largest at `s = 1/σ − m/a₂`)
        let peak = (1.0 / (core::f64::consts::E * sigma)).min(1.0 / rho);
        let parts = ring.sup_between((r, phi), 0.0, f64::INFINITY) + r_err + amp2 * peak;
        let m = r + r_err;
        let top = 1.0 / sigma - m / amp2;
        let amplitude = if top > 0.0 {
            amp2 / sigma * exp(-sigma * top)
        } else {
            m
        };
        let mut sup = parts.min(amplitude.min(m + amp2 / rho));
        // or the two modes apart, `Re[(A₁ − K)e^{αs} + K e^{βs}]` with `K =
        // A₂/δ`: tighter where the poles are far enough apart that `K`
        // does not cancel much (each part a ring in closed form)
        let k = a2 / self.delta;
        let dk = da2 / self.delta.abs();
        let a1 = C::new(c[0], -c[1]) - k;
        let waves = [a1, k].map(|z| (z.abs(), cx::atan2(-z.im, z.re)));
        let errs = [r_err + dk, dk];
        let rings = [ring, &self.second];
        let mut apart = false;
        if waves.iter().all(|w| w.0.is_finite()) {
            let (mut l, mut p) = (0.0, 0.0);
            for (ring, (w, e)) in rings.iter().zip(waves.iter().zip(errs)) {
                l += ring.l1_from(*w, 0.0) + (e + ring.err(*w, 0.0)) * ring.decay_sum();
                p += ring.sup_between(*w, 0.0, f64::INFINITY) + e + ring.err(*w, 0.0);
            }
            apart = l < l1;
            (l1, sup) = (l1.min(l), sup.min(p));
        }
        // the windows in the form whose integral was the tighter (summing
        // both would double the cost for little)
        let windows = windows_at.map_or(0.0, |(x0, tau)| {
            if apart {
                let each = rings.iter().zip(waves.iter().zip(errs));
                return each
                    .map(|(ring, (w, e))| ring.windows(*w, x0, tau, e))
                    .sum();
            }
            let q = exp(-sigma * tau);
            let g = -cx::exp_m1(-sigma * tau);
            // Σⱼ e^{σxⱼ} E_ρ(xⱼ + τ): by E_ρ ≤ s, an arithmetic-geometric
            // sum, or by E_ρ ≤ 1/ρ, a geometric one
            let ramp = (x0 + tau) / g + tau * q / (g * g);
            let second = amp2 * exp(-sigma * x0) * ramp.min(1.0 / (rho * g));
            ring.windows((r, phi), x0, tau, r_err) + second
        });
        (sup, l1, windows)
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
