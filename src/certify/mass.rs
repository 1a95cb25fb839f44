//! Stability when the robot's true inertia differs from the one the
//! controller is built for: a clean-up robot's mass grows as it collects.
//!
//! With the controller built for `b_c` and the plant `b_p ẏ = u + d`, the
//! loop of eqs. 17-21 is no longer block triangular; its characteristic
//! polynomial is affine in the plant's inertia:
//!
//! ```text
//! continuous:  b_p·b_c s³(s + l) + kP b_c s³ + b_c(η + kP l + kI) s²
//!              + (kP η + kI b_c l) s + kI η
//! sampled:     w³(w + l₁) + β[l₂w² + (a w + c)(w² + l₁w + g)],  w = z − 1
//! ```
//!
//! with `β = T/b_p`, `a = kP + kI T`, `c = kI T`, `g = l₂T/b_c` and the
//! observer's discrete gains `l₁, l₂`. So the set of stable inertias is
//! decided exactly by the Hurwitz conditions, as polynomials in the
//! plant's inertia:
//!
//! - continuous: the Hurwitz determinants of the quartic are `Δ₂`, linear
//!   in `b_p`, and `Δ₃`, a concave quadratic (the other conditions hold for
//!   every `b_p > 0`): their roots bound the stable interval;
//! - sampled: `w = 2s/(1 − s)` maps the unit circle to the imaginary axis;
//!   the mapped quartic's coefficients are affine in `β`, its `Δ₂` and `Δ₃`
//!   of degree two and three, and their positive roots bound the stable
//!   interval in `β`. Writing the polynomial around `z = 1`, where a heavy
//!   robot's poles crowd, keeps its coefficients free of cancellation: the
//!   margins agree with a 50-digit eigenvalue computation to ten digits and
//!   lie inside it (`tests/mass.rs`): the computed ends are moved inward by
//!   1e-10 relative, so rounding errs on the stable side.
//!
//! Everything is computed in f64 from the configuration's values (as the
//! caller's float type holds them), and the ends are rounded inward into
//! that type. A mass
//! that changes while the robot runs is not covered: the margins are for
//! every constant inertia in the interval ("frozen mass"), and the closed-
//! loop tests of a sudden 50 % gain (`tests/robustness.rs`) are simulation
//! evidence, not a proof.

use nalgebra::{ComplexField, RealField};

use crate::certify::{round_down, round_up};
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;
use crate::error::{positive, Error, ErrorKind};
use crate::math::to_f64;

/// The interval of true inertias around the nominal one for which a loop
/// stays asymptotically stable: the mass margin, as a gain margin is
/// reported. Open at both ends (the ends are where a pole reaches the
/// stability boundary); `max` is `None` when no inertia above the nominal
/// destabilizes it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InertiaMargin<T> {
    /// Smallest stable inertia (exclusive; `0` when every lighter robot is
    /// stable).
    pub min: T,
    /// Largest stable inertia (exclusive), `None` for no limit.
    pub max: Option<T>,
}

impl<T: RealField + Copy> InertiaMargin<T> {
    /// Whether every inertia in `[lo, hi]` lies inside the margin.
    #[must_use]
    pub fn contains(&self, lo: T, hi: T) -> bool {
        lo > self.min && self.max.is_none_or(|m| hi < m)
    }
}

/// The mass margins of one channel, of the continuous loop and of the loop
/// as it runs at its period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InertiaMargins<T> {
    /// The continuous loop (eqs. 17-22 with the plant's inertia free).
    pub continuous: InertiaMargin<T>,
    /// The sampled loop at the period and with the discretization given.
    pub sampled: InertiaMargin<T>,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The largest intervals of true inertia around [`inertia`](Self::inertia)
    /// (the controller's) for which this channel stays stable, continuous
    /// and sampled at `period`, decided exactly from the closed loop's
    /// characteristic polynomial (the docs of `src/certify/mass.rs` give
    /// the method: no sampling over the inertia).
    ///
    /// The margins are those of the loop with the gains this configuration
    /// gives in `T` (`kP`, `kI`, `l`, `η`, the observer's `l₁`, `l₂`), its
    /// inertia and `period`, each taken exactly into f64. They are computed
    /// in f64, moved inward by 1e-10 relative, and rounded inward into `T`
    /// (the lower end up, the upper end down; an upper end beyond `T`'s
    /// range becomes its largest value), so every inertia strictly inside
    /// the returned interval is stable.
    ///
    /// With a declared [`actuator`](Self::actuator), `sampled` is the
    /// interval of the loop with it, between the nearest gains at which a
    /// pole crosses the unit circle (the phase crossovers of the loop of
    /// `src/certify/margins.rs`, moved inward by 1e-9), and `continuous`
    /// remains that of the paper's continuous loop, which has no actuator.
    ///
    /// # Example
    /// ```
    /// use adrc::VelocityConfig;
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let margin = config.linear.inertia_margins(config.period)?;
    /// // the robot may carry 50 % more than its 7.7 kg
    /// assert!(margin.sampled.contains(7.7, 1.5 * 7.7));
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration at `period`, and a nominal loop that is
    /// not stable ([`ErrorKind::NotHurwitz`] or
    /// [`ErrorKind::UnstableDiscretization`]).
    pub fn inertia_margins(&self, period: T) -> Result<InertiaMargins<T>, Error> {
        if !self.actuator.is_ideal() {
            // the continuous loop has no actuator path; the sampled one is
            // the loop with it
            let ideal = Self {
                actuator: Default::default(),
                ..*self
            };
            let (min, max) = self.declared_stable(period)?;
            return Ok(InertiaMargins {
                continuous: ideal.inertia_margins(period)?.continuous,
                sampled: InertiaMargin {
                    min: round_up(min)?,
                    max: max.map(round_down).transpose()?,
                },
            });
        }
        let eso = Eso::new(&self.eso(), period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l, eta) = (eso.l(), eso.eta());
        let (l1, l2) = eso.discrete_gains();
        let f = to_f64::<T>;
        let g = Gains {
            b: f(self.inertia),
            kp: f(kp),
            ki: f(ki),
            l: f(l),
            eta: f(eta),
        };
        // a margin claims that everything inside it is stable: its ends
        // are rounded into `T` inward, the lower end up and the upper down
        let back = |m: (f64, Option<f64>)| -> Result<InertiaMargin<T>, Error> {
            Ok(InertiaMargin {
                min: round_up(m.0)?,
                max: m.1.map(round_down).transpose()?,
            })
        };
        Ok(InertiaMargins {
            continuous: back(continuous_margin(&g)?)?,
            sampled: back(sampled_margin(&g, f(period), f(l1), f(l2))?)?,
        })
    }

    /// Whether this channel is stable for every constant true inertia in
    /// `[lo, hi]` (kg or kg·m²), continuous and sampled at `period`.
    ///
    /// # Errors
    /// As [`inertia_margins`](Self::inertia_margins), and an interval that
    /// is not positive, finite and ordered.
    pub fn stable_over(&self, period: T, lo: T, hi: T) -> Result<bool, Error> {
        let lo = positive("lo", lo)?;
        let hi = positive("hi", hi)?;
        if lo > hi {
            return Err(Error::new("lo", ErrorKind::Mismatch));
        }
        let m = self.inertia_margins(period)?;
        Ok(m.continuous.contains(lo, hi) && m.sampled.contains(lo, hi))
    }
}

/// The gains in f64.
struct Gains {
    b: f64,
    kp: f64,
    ki: f64,
    l: f64,
    eta: f64,
}

/// The stable interval of the continuous loop from its Hurwitz
/// determinants (module docs).
fn continuous_margin(g: &Gains) -> Result<(f64, Option<f64>), Error> {
    let (b, kp, ki, l, eta) = (g.b, g.kp, g.ki, g.l, g.eta);
    let a1 = kp * eta + ki * b * l;
    let a0 = ki * eta;
    // Δ₂(p) = α p + γ
    let alpha = b * (eta * (b * l - kp) + b * kp * l * l);
    let gamma = kp * b * b * (eta + kp * l + ki);
    // Δ₃(p) = a1 Δ₂(p) − a0 b²(l p + kP)² = A p² + B p + C, A < 0
    let qa = -a0 * b * b * l * l;
    let qb = a1 * alpha - 2.0 * a0 * b * b * l * kp;
    let qc = a1 * gamma - a0 * b * b * kp * kp;
    let delta3 = |p: f64| (qa * p + qb) * p + qc;
    let delta2 = |p: f64| alpha * p + gamma;
    if !(delta2(b) > 0.0 && delta3(b) > 0.0) {
        return Err(Error::new("inertia", ErrorKind::NotHurwitz));
    }
    // the roots of the concave Δ₃ around b (it is positive at b)
    let disc = qb * qb - 4.0 * qa * qc;
    let sq = ComplexField::sqrt(disc.max(0.0));
    let q = -0.5 * (qb + sq.copysign(qb));
    let (r1, r2) = (q / qa, if q != 0.0 { qc / q } else { 0.0 });
    let (lo3, hi3) = (r1.min(r2), r1.max(r2));
    let mut max = Some(hi3);
    if alpha < 0.0 {
        let r = -gamma / alpha;
        max = Some(hi3.min(r));
    }
    Ok(inside((lo3.max(0.0), max)))
}

/// The computed ends moved inward by 1e-10 relative: a margin is a claim
/// that everything inside is stable, so its rounding must err inside.
fn inside((min, max): (f64, Option<f64>)) -> (f64, Option<f64>) {
    (min * (1.0 + 1e-10), max.map(|m| m * (1.0 - 1e-10)))
}

/// The stable interval of the sampled loop, decided on its characteristic
/// polynomial written around `z = 1`, where a heavy robot's poles crowd.
///
/// In `w = z − 1`, with `a = kP + kI T`, `c = kI T`, `g = l₂T/b_c` and
/// `β = T/b_p`, the loop's polynomial is (plant `w Y = βU`, integral
/// `I = TzE/w`, observer `X₂ = l₂(wY − (T/b_c)U)/(w² + l₁w + g)`)
///
/// ```text
/// p(w) = w³(w + l₁) + β[l₂w² + (a w + c)(w² + l₁w + g)]
/// ```
///
/// every coefficient a sum of positive products, with no cancellation. The
/// map `w = 2s/(1 − s)` takes the unit circle of `z` to the imaginary axis
/// of `s`; `r(s) = (1 − s)⁴ p(2s/(1 − s))` is Hurwitz exactly when the loop
/// is Schur stable. Its coefficients are affine in `β`, so its Hurwitz
/// conditions are polynomials in `β` of degree one (the coefficients), two
/// (`Δ₂`) and three (`Δ₃`): the stable set is bounded by their positive
/// roots, isolated between the extrema of each polynomial and refined by
/// bisection on the directly evaluated conditions.
fn sampled_margin(g: &Gains, t: f64, l1: f64, l2: f64) -> Result<(f64, Option<f64>), Error> {
    let beta_c = t / g.b;
    let (a, c, gg) = (g.kp + g.ki * t, g.ki * t, l2 * beta_c);
    // p(w) = Σ (u_k + β v_k) w^k
    let u = [0.0, 0.0, 0.0, l1, 1.0];
    let v = [c * gg, a * gg + c * l1, a * l1 + c + l2, a, 0.0];
    // r_j = Σ_k p_k 2^k C(4 − k, j − k) (−1)^(j − k)
    let binom = |n: i32, k: i32| -> f64 {
        if k < 0 || k > n {
            return 0.0;
        }
        (1..=k).fold(1.0, |acc, i| acc * f64::from(n - k + i) / f64::from(i))
    };
    let mut ru = [0.0; 5];
    let mut rv = [0.0; 5];
    for j in 0..5_i32 {
        for k in 0..=j {
            let w =
                f64::from(1 << k) * binom(4 - k, j - k) * if (j - k) % 2 == 0 { 1.0 } else { -1.0 };
            ru[j as usize] += u[k as usize] * w;
            rv[j as usize] += v[k as usize] * w;
        }
    }
    let r = |beta: f64| -> [f64; 5] { core::array::from_fn(|j| ru[j] + beta * rv[j]) };
    // the Hurwitz conditions of r at β, evaluated directly
    let conditions = |beta: f64| -> [f64; 7] {
        let r = r(beta);
        let d2 = r[3] * r[2] - r[4] * r[1];
        let d3 = r[1] * d2 - r[3] * r[3] * r[0];
        [r[0], r[1], r[2], r[3], r[4], d2, d3]
    };
    let nominal = conditions(beta_c);
    if !nominal.iter().all(|&x| x > 0.0) {
        return Err(Error::new("inertia", ErrorKind::NotHurwitz));
    }
    // each condition as a polynomial in β, lowest degree first
    let mul = |x: [f64; 2], y: [f64; 2]| [x[0] * y[0], x[0] * y[1] + x[1] * y[0], x[1] * y[1]];
    let rp = |j: usize| [ru[j], rv[j]];
    let d2p = {
        let (x, y) = (mul(rp(3), rp(2)), mul(rp(4), rp(1)));
        [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
    };
    let d3p = {
        let (r1, r0, r3) = (rp(1), rp(0), rp(3));
        let x = [
            r1[0] * d2p[0],
            r1[0] * d2p[1] + r1[1] * d2p[0],
            r1[0] * d2p[2] + r1[1] * d2p[1],
            r1[1] * d2p[2],
        ];
        let r33 = mul(r3, r3);
        let y = [
            r33[0] * r0[0],
            r33[0] * r0[1] + r33[1] * r0[0],
            r33[1] * r0[1] + r33[2] * r0[0],
            r33[2] * r0[1],
        ];
        [x[0] - y[0], x[1] - y[1], x[2] - y[2], x[3] - y[3]]
    };
    let polys: [([f64; 4], usize); 7] = [
        ([ru[0], rv[0], 0.0, 0.0], 0),
        ([ru[1], rv[1], 0.0, 0.0], 1),
        ([ru[2], rv[2], 0.0, 0.0], 2),
        ([ru[3], rv[3], 0.0, 0.0], 3),
        ([ru[4], rv[4], 0.0, 0.0], 4),
        ([d2p[0], d2p[1], d2p[2], 0.0], 5),
        (d3p, 6),
    ];
    // nearest sign changes of any condition below and above β_c
    let (mut below, mut above) = (0.0_f64, f64::INFINITY);
    for (poly, index) in polys {
        let value = |beta: f64| conditions(beta)[index];
        for root in positive_roots(poly, value) {
            if root < beta_c {
                below = below.max(root);
            } else if root > beta_c {
                above = above.min(root);
            }
        }
    }
    // b = T/β: a larger β is a lighter robot
    let min = if above.is_finite() { t / above } else { 0.0 };
    let max = (below > 0.0).then(|| t / below);
    Ok(inside((min, max)))
}

/// The positive real roots of the polynomial `poly` (lowest degree first,
/// degree at most three), located by its coefficients and refined on
/// `value`, the same polynomial evaluated directly: the half-line is split
/// at the polynomial's extrema, and each monotone piece with a sign change
/// is bisected to the last bit.
fn positive_roots(poly: [f64; 4], value: impl Fn(f64) -> f64) -> impl Iterator<Item = f64> {
    let [_, c1, c2, c3] = poly;
    // extrema: 3c₃x² + 2c₂x + c₁ = 0
    let mut cuts = [0.0, f64::NAN, f64::NAN, f64::INFINITY];
    let (a, b, c) = (3.0 * c3, 2.0 * c2, c1);
    if a != 0.0 {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let q = -0.5 * (b + ComplexField::sqrt(disc).copysign(b));
            cuts[1] = q / a;
            cuts[2] = if q != 0.0 { c / q } else { 0.0 };
        }
    } else if b != 0.0 {
        cuts[1] = -c / b;
    }
    for x in &mut cuts[1..3] {
        if !(*x > 0.0 && x.is_finite()) {
            *x = 0.0;
        }
    }
    cuts.sort_unstable_by(f64::total_cmp);
    let mut roots = [f64::NAN; 3];
    for (i, root) in roots.iter_mut().enumerate() {
        let lo = cuts[i];
        let mut hi = cuts[i + 1];
        if hi <= lo {
            continue;
        }
        if hi.is_infinite() {
            // bracket the last piece by doubling
            hi = lo.max(1e-300) * 2.0;
            let s = value(lo).signum();
            while value(hi).signum() == s && hi < 1e300 {
                hi *= 2.0;
            }
        }
        let (mut lo, mut hi) = (lo, hi);
        let s = value(lo).signum();
        if s == 0.0 {
            *root = lo;
            continue;
        }
        if value(hi).signum() == s {
            continue;
        }
        for _ in 0..2100 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if value(mid).signum() == s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        *root = 0.5 * (lo + hi);
    }
    roots.into_iter().filter(|r| *r > 0.0)
}
