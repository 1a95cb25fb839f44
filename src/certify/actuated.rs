//! The loop as it runs with a declared actuator path: a transport delay of
//! `d` samples and a first-order lag between the command and the plant,
//! the observer fed the input acting on the plant.
//!
//! # The loop
//! With the delay-compensated observer the observer's error dynamics are
//! those of [`SampledLoop`] (its model of the plant is driven by the input
//! that really acts), and only the control path sees the actuator. Writing
//! each stored input together with the current mean disturbance `d̄ₖ`, so
//! that the loop is again driven by the disturbance's increments alone,
//! the state is
//!
//! ```text
//! sₖ = [Iₖ, eₖ, x̃₁ₖ, x̃₂ₖ, p₁ₖ … p_dₖ, Lₖ],   p_jₖ = u_{k−j} + d̄ₖ,
//!                                           Lₖ = (lagged input)ₖ + d̄ₖ,
//! ```
//!
//! with `Pₖ = p_dₖ` the arriving input plus the disturbance (`uₖ + d̄ₖ =
//! kI Iₖ + kP eₖ + x̃₂ₖ` when `d = 0`) and `Qₖ = (1 − μ)Lₖ + μPₖ` the mean
//! acting input over the period plus the disturbance (`Qₖ = Pₖ` without a
//! lag; `ε = 1 − e^{−T/τ}` and `μ = 1 − ετ/T` as in the controller). Then
//!
//! ```text
//! eₖ₊₁ = eₖ − (T/b) Qₖ,         Iₖ₊₁ = Iₖ + T eₖ₊₁,
//! p₁ₖ₊₁ = kI Iₖ + kP eₖ + x̃₂ₖ + Δd̄ₖ,   p_{j+1}ₖ₊₁ = p_jₖ + Δd̄ₖ,
//! Lₖ₊₁ = (1 − ε)Lₖ + ε Pₖ + Δd̄ₖ,
//! ```
//!
//! and the observer rows of eq. 27. The order is `4 + d` plus one for the
//! lag, at most [`ActuatedLoop::MAX_ORDER`]. A loop started from rest with
//! its actuator path holding the initial disturbance (`p = L = 0`) is the
//! undelayed loop's start; a disturbance that steps at the first sample
//! sets every stored input's `p` and `L` with `x̃₂`, which is the input
//! vector `B`.
//!
//! # Noise, and a robot of another inertia
//! Noise on the measured velocity enters the controller's error, its
//! integral and the observer's innovation, as in `noise.rs`. A plant of
//! inertia `1/β` other than the controller's moves by `TβQₖ` a period
//! where the observer expects `TQₖ/b`: the rank-one term of `range.rs`,
//! through the acting input `Q`, so that the range certificate's
//! small-gain bound closes the loop on `Q` ([`Gains::model`]).
//!
//! # How the norms are bounded
//! The impulse responses `c Aᵏ B` are propagated in f64, and what is not
//! propagated is bounded by a contraction: `A` is squared until some power
//! `A^m` has `‖A^m‖∞ ≤ q < 1` (each product's rounding bounded), so that
//! past the last block of `m` samples propagated, the state norms sum to at
//! most `q/(1 − q)` times that block's. The rounding of the propagation is
//! bounded through the same powers: a state update's error is at most
//! `γ ‖|A|‖∞ ‖x̂ₖ‖∞`, and it is carried forward by powers of `A` whose norms
//! are at most the product of the squared powers' norms. Every term is
//! added up, so the norms are upper bounds of those of the recursion with
//! these coefficients (formed in f64 from the parameters as `T` holds
//! them). The walk stops when each signal's tail is below 1e-11 of its sum
//! or after [`ActuatedLoop::MAX_SAMPLES`] samples; a loop whose powers do
//! not contract within as many samples is refused rather than guessed.
//!
//! # Precision
//! The plant's lag is taken to be the declared one, with the observer's
//! coefficients computed in f64 from the period and the lag as `T` holds
//! them (the running controller computes them in `T`, which differs by a
//! rounding of `ε_T` relative, not modelled). Loops that `T`'s arithmetic
//! cannot realise are refused as for [`SampledLoop`].

use super::range::{near, partition, Certified, Piece, Pieces};
use super::sampled::realisable;
use super::*;
use crate::control::actuator::{Actuator, DelayLine, MAX_DELAY};
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;

const MAX_ORDER: usize = 5 + MAX_DELAY;
// `radius` names every order up to this one
const _: () = assert!(MAX_ORDER == 13);
const MAX_SAMPLES: usize = 1 << 18;

type Mat = [[f64; MAX_ORDER]; MAX_ORDER];
type Vect = [f64; MAX_ORDER];

/// Unit roundoff of f64.
const U: f64 = f64::EPSILON / 2.0;

/// One channel's sampled loop with its declared actuator path (module docs
/// of `src/certify/actuated.rs`): bounds at the samples for every
/// disturbance of a class, and the compatibility test, as
/// [`SampledLoop`]'s, for the loop of order `4 + d (+ 1)`.
///
/// # Example
/// ```
/// use adrc::{Actuator, DisturbanceClass, VelocityConfig};
///
/// let config = VelocityConfig::<f64>::paper_experiment();
/// let mut angular = config.angular;
/// angular.actuator = Actuator { delay: 1, lag: Some(0.01) };
/// let lp = angular.actuated_loop(config.period)?;
/// assert_eq!(lp.order(), 6);
/// let class = DisturbanceClass::BoundedRate { rate: 10.0 };
/// let delayed = lp.ultimate_bounds(&class)?;
/// let ideal = config.angular.sampled_loop(config.period)?.ultimate_bounds(&class)?;
/// // the delay and the lag cost tracking
/// assert!(delayed.tracking > ideal.tracking);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatedLoop<T> {
    gains: Gains,
    a: Mat,
    input: Vect,
    n: usize,
    period: T,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The loop as implemented at the sample period `period` (s), with this
    /// channel's [`actuator`](Self::actuator) path; with the ideal actuator
    /// it is the loop of [`sampled_loop`](Self::sampled_loop) (the same
    /// norms, through another method).
    ///
    /// # Errors
    /// Those of [`Eso::new`], of the gains' resolution and of the actuator
    /// (a delay beyond [`MAX_DELAY`], a lag out of range).
    pub fn actuated_loop(&self, period: T) -> Result<ActuatedLoop<T>, Error> {
        Ok(ActuatedLoop::of(Gains::of(self, period)?, period))
    }
}

impl<T: RealField + Copy> ActuatedLoop<T> {
    /// The largest order of a loop with its actuator path: four states of
    /// the loop, one per sample of delay, one for the lag.
    pub const MAX_ORDER: usize = MAX_ORDER;

    /// The most samples a certificate propagates; past them the tail is
    /// bounded from where the walk stands (looser, still sound).
    pub const MAX_SAMPLES: usize = MAX_SAMPLES;

    /// The loop of input gain `b`, PI gains `kP`, `kI`, period `T`, the
    /// observer's discrete gains `l₁, l₂` and the actuator path. Stability
    /// is reported by [`spectral_radius`](Self::spectral_radius), and
    /// gains that cannot be certified are refused by the certificates.
    ///
    /// # Errors
    /// An actuator the controller refuses: a delay beyond [`MAX_DELAY`], a
    /// lag out of range, or a period that is not (as
    /// [`AdrcConfig::actuated_loop`]).
    pub fn new(
        b: T,
        kp: T,
        ki: T,
        period: T,
        l1: T,
        l2: T,
        actuator: &Actuator<T>,
    ) -> Result<Self, Error> {
        DelayLine::new(actuator, period)?;
        Ok(Self::of(
            Gains::new(b, kp, ki, period, l1, l2, actuator),
            period,
        ))
    }

    /// The loop of `gains` at the controller's own inertia.
    fn of(gains: Gains, period: T) -> Self {
        let m = gains.model(gains.beta_c);
        Self {
            gains,
            a: m.a,
            input: m.input,
            n: m.n,
            period,
        }
    }

    /// The loop's order: `4 + d`, plus one with a lag.
    #[must_use]
    pub fn order(&self) -> usize {
        self.n
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.period
    }

    /// The closed-loop matrix, its unused rows and columns zero.
    #[must_use]
    pub fn matrix(&self) -> SMatrix<T, MAX_ORDER, MAX_ORDER> {
        SMatrix::from_fn(|i, j| convert(self.a[i][j]))
    }

    fn radius(&self) -> f64 {
        let rho = radius(&self.a, self.n);
        if rho.is_nan() {
            // the bound the contraction gives, where there is one
            Contraction::of(&self.a, self.n).map_or(rho, |c| c.radius())
        } else {
            rho
        }
    }

    /// Spectral radius of the closed-loop matrix (its eigenvalues in f64,
    /// rounded to nearest; where they cannot be found, the upper bound a
    /// contraction of its powers gives, or NaN): below 1 exactly when the
    /// loop is stable. The certificates do not rest on it; they prove a
    /// contraction instead.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        convert(self.radius())
    }

    /// The contraction the certificates rest on, or the refusal.
    fn contraction(&self) -> Result<Contraction, Error> {
        contraction::<T>(&self.a, self.n)
    }

    /// The `(x̃₂, e, u + d)` rows.
    fn rows(&self) -> [Vect; 3] {
        let mut r = [[0.0; MAX_ORDER]; 3];
        r[0][3] = 1.0;
        r[1][1] = 1.0;
        r[2][..4].copy_from_slice(&[self.gains.ki, self.gains.kp, 0.0, 1.0]);
        r
    }

    /// Bounds at the samples from rest, for every disturbance of `class`:
    /// upper bounds, as [`SampledLoop::ultimate_bounds`].
    ///
    /// # Errors
    /// Invalid class constants; a dwell not longer than one period; an
    /// unstable loop ([`ErrorKind::UnstableDiscretization`]); one that `T`
    /// cannot realise ([`ErrorKind::BeyondPrecision`]); one whose powers
    /// do not contract within [`MAX_SAMPLES`](Self::MAX_SAMPLES) samples
    /// ([`ErrorKind::Unmodelled`]); a bound that overflows.
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        let window = dwell_samples(class, to_f64(self.period))?;
        let c = self.contraction()?;
        let n = c.walk(self.n, &self.input, &self.rows(), window)?;
        class.bounds(&n, to_f64(self.period))
    }

    /// Peak-to-peak gains from measurement noise, as
    /// [`AdrcConfig::noise_gains`]: the noise enters the controller's
    /// error, its integral and the observer's innovation, and reaches the
    /// plant through the actuator path.
    ///
    /// # Errors
    /// As [`ultimate_bounds`](Self::ultimate_bounds).
    pub fn noise_gains(&self) -> Result<NoiseGains<T>, Error> {
        let c = self.contraction()?;
        let m = self.gains.model(self.gains.beta_c);
        let n = m.n;
        let mut start = m.b0;
        for (s, row) in start[..n].iter_mut().zip(&m.a) {
            *s += row[..n]
                .iter()
                .zip(&m.b1[..n])
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
        let rows = [m.rows[2], m.rows[1]];
        let [u, e] = c.walk(n, &start, &rows, None)?;
        // h₀ = c B₁ + D: −T kI − kP for the input, 0 for the error
        let direct = (self.gains.t * self.gains.ki + self.gains.kp).abs();
        let up = |x: f64| x * (1.0 + 1e-12);
        Ok(NoiseGains {
            input: round_up(up(direct + u.l1))?,
            error: round_up(up(e.l1))?,
        })
    }

    /// The compatibility test, as [`SampledLoop::compatibility`]: the
    /// initial errors are of a robot at rest whose actuator path holds the
    /// initial disturbance (`p = L = 0`), the initial integral `T·e(0)`.
    ///
    /// # Errors
    /// As [`ultimate_bounds`](Self::ultimate_bounds) and those of the query.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        let t = to_f64(self.period);
        let window = dwell_samples(&query.class, t)?;
        let c = self.contraction()?;
        let rows = self.rows();
        let bounds = c.walk(self.n, &self.input, &rows, window)?;
        let (mut effort, mut error) = ([0.0; 3], [0.0; 3]);
        let unit = |i: usize| {
            let mut s = [0.0; MAX_ORDER];
            s[i] = 1.0;
            s
        };
        let mut tracking = unit(1);
        tracking[0] = t;
        for (i, s) in [tracking, unit(2), unit(3)].iter().enumerate() {
            let [_, e, u] = c.walk(self.n, s, &rows, None)?;
            effort[i] = u.sup;
            error[i] = e.sup;
        }
        compatibility(query, &bounds, t, effort, error)
    }
}

/// The largest eigenvalue modulus of the loop `a` of order `n` (NaN when
/// it cannot be found), from its own `n × n` matrix: the QR iteration can
/// stall on the unused rows and columns of zeros.
fn radius(a: &Mat, n: usize) -> f64 {
    // balanced first: the same eigenvalues, better found
    let (a, _) = balance(a, n);
    macro_rules! of {
        ($n:literal) => {{
            let m = SMatrix::<f64, $n, $n>::from_fn(|i, j| a[i][j]);
            spectrum(&m).map_or(f64::NAN, |s| s.spectral_radius())
        }};
    }
    match n {
        4 => of!(4),
        5 => of!(5),
        6 => of!(6),
        7 => of!(7),
        8 => of!(8),
        9 => of!(9),
        10 => of!(10),
        11 => of!(11),
        12 => of!(12),
        _ => of!(13),
    }
}

/// A proven contraction of the loop `a` of order `n`, or the refusal: not
/// finite, unstable, beyond what `T` realises, or too slow to contract.
fn contraction<T: RealField + Copy>(a: &Mat, n: usize) -> Result<Contraction, Error> {
    if !a.iter().flatten().all(|v| v.is_finite()) {
        return Err(Error::new("gains", ErrorKind::NonFinite));
    }
    let rho = radius(a, n);
    if rho >= 1.0 {
        return Err(Error::new(
            "gains",
            ErrorKind::UnstableDiscretization {
                spectral_radius: rho,
            },
        ));
    }
    let c = Contraction::of(a, n).ok_or(Error::new(
        "gains",
        ErrorKind::Unmodelled {
            reason: "the loop with its actuator decays too slowly for its certificate \
                     (no power of its matrix within 262 144 samples contracts)",
        },
    ))?;
    // where the eigenvalues cannot be found, the contraction bounds them:
    // ρ ≤ q^(1/m)
    let rho = if rho.is_finite() { rho } else { c.radius() };
    realisable::<T>(rho)?;
    Ok(c)
}

/// A channel's coefficients in f64, with its actuator path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Gains {
    pub(super) t: f64,
    /// `1/b` of the controller
    pub(super) beta_c: f64,
    pub(super) kp: f64,
    pub(super) ki: f64,
    pub(super) l1: f64,
    pub(super) l2: f64,
    pub(super) delay: usize,
    pub(super) lag: Option<f64>,
}

/// The loop of a plant `b_p ẏ = a + d`, `β = 1/b_p`, with its inputs and
/// outputs (the module docs' state; with noise `n` on the measured output,
/// `sₖ₊₁ = A sₖ + B Δd̄ₖ + B₀ nₖ + B₁ nₖ₊₁`).
pub(super) struct Model {
    pub(super) a: Mat,
    pub(super) n: usize,
    /// `B`, the disturbance's increments
    pub(super) input: Vect,
    /// `E = ∂A/∂β` per unit `Qₖ`: a mismatched inertia enters as
    /// `A(β) = A(β_m) + (β − β_m) E c_Q`
    pub(super) w: Vect,
    pub(super) b0: Vect,
    pub(super) b1: Vect,
    /// the rows of `x̃₂`, `e`, `ζ = u + d̄` and `Q` (the acting input plus
    /// the disturbance), and the noise's direct terms in `ζ` and `Q`
    pub(super) rows: [Vect; 4],
    pub(super) direct: [f64; 4],
}

impl Gains {
    /// The coefficients of `cfg` running at `period`, as its recursion
    /// computes them in `T`, into f64.
    ///
    /// # Errors
    /// Those of the actuator, of [`Eso::new`] and of the gains' resolution.
    fn of<T: RealField + Copy>(cfg: &AdrcConfig<T>, period: T) -> Result<Self, Error> {
        DelayLine::new(&cfg.actuator, period)?;
        let eso = Eso::new(&cfg.eso(), period)?;
        let (kp, ki) = cfg.controller.resolve(cfg.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        Ok(Self::new(
            cfg.inertia,
            kp,
            ki,
            period,
            l1,
            l2,
            &cfg.actuator,
        ))
    }

    /// The coefficients as given, into f64, for a validated actuator (a
    /// delay beyond [`MAX_DELAY`] would be clamped to it).
    fn new<T: RealField + Copy>(
        b: T,
        kp: T,
        ki: T,
        period: T,
        l1: T,
        l2: T,
        actuator: &Actuator<T>,
    ) -> Self {
        let [b, kp, ki, t, l1, l2] = [b, kp, ki, period, l1, l2].map(to_f64);
        Self {
            t,
            beta_c: 1.0 / b,
            kp,
            ki,
            l1,
            l2,
            delay: (actuator.delay as usize).min(MAX_DELAY),
            lag: actuator.lag.map(to_f64),
        }
    }

    /// The loop with the plant's `β`: the controller and its observer keep
    /// `β_c`, the plant moves by `TβQ` a period, so the observer misses
    /// `T(β − β_c)Q` (the rank-one term of `range.rs`, through the acting
    /// input). Noise enters the controller's error, its integral and the
    /// observer's innovation.
    pub(super) fn model(&self, beta: f64) -> Model {
        let Self {
            t,
            beta_c,
            kp,
            ki,
            l1,
            l2,
            delay: d,
            lag,
        } = *self;
        let n = 4 + d + usize::from(lag.is_some());
        let mut a = [[0.0; MAX_ORDER]; MAX_ORDER];
        let unit = |i: usize| {
            let mut v = [0.0; MAX_ORDER];
            v[i] = 1.0;
            v
        };
        // ζ = u + d̄, and the arriving input plus the disturbance, as rows
        // with their noise terms (u reads e − n)
        let mut zeta = [0.0; MAX_ORDER];
        zeta[..4].copy_from_slice(&[ki, kp, 0.0, 1.0]);
        let (mut p, mut p_noise) = (zeta, -kp);
        let (mut b0, mut input) = ([0.0; MAX_ORDER], [0.0; MAX_ORDER]);
        if d > 0 {
            p = unit(3 + d);
            p_noise = 0.0;
            a[4] = zeta;
            b0[4] = -kp;
            for j in 1..d {
                a[4 + j][3 + j] = 1.0;
            }
        }
        let (q, q_noise) = match lag {
            None => (p, p_noise),
            Some(tau) => {
                let x = t / tau;
                let end = -nalgebra::ComplexField::exp_m1(-x);
                let mean = 1.0 - end / x;
                let l = 4 + d;
                let mut q = p.map(|v| mean * v);
                q[l] += 1.0 - mean;
                a[l] = p.map(|v| end * v);
                a[l][l] += 1.0 - end;
                b0[l] = end * p_noise;
                (q, mean * p_noise)
            }
        };
        let (tb, miss) = (t * beta, t * (beta - beta_c));
        a[1] = q.map(|v| -tb * v);
        a[1][1] += 1.0;
        a[0] = q.map(|v| -t * tb * v);
        a[0][0] += 1.0;
        a[0][1] += t;
        a[2] = q.map(|v| miss * v);
        a[2][2] += 1.0 - l1;
        a[2][3] += t * beta_c;
        a[3][2] = -l2;
        a[3][3] = 1.0;
        for v in input.iter_mut().take(n).skip(3) {
            *v = 1.0;
        }
        b0[0] = -t * tb * q_noise;
        b0[1] = -tb * q_noise;
        b0[2] = miss * q_noise - l1;
        b0[3] = -l2;
        let mut w = [0.0; MAX_ORDER];
        w[..3].copy_from_slice(&[-t * t, -t, t]);
        Model {
            a,
            n,
            input,
            w,
            b0,
            b1: {
                let mut v = [0.0; MAX_ORDER];
                v[0] = -t;
                v
            },
            rows: [unit(3), unit(1), zeta, q],
            direct: [0.0, 0.0, -kp, q_noise],
        }
    }
}

/// The pieces of a range of true inertia for a channel with a declared
/// actuator: each piece's loop at its centre `β_m`, closed through the
/// rank-one mismatch `w = (β − β_m)Q` by the small-gain bound of `range.rs`
/// (on the acting input `Q`, which is what the plant's inertia scales).
/// The small-gain condition at every piece also proves the loop stable at
/// every inertia of it, so no separate test of the range is needed.
pub(super) fn pieces<T: RealField + Copy>(
    cfg: &AdrcConfig<T>,
    period: T,
    class: &DisturbanceClass<T>,
    noise: f64,
    (lo, hi, count): (f64, f64, usize),
    initial: [f64; 3],
) -> Result<Pieces, Error> {
    let gains = Gains::of(cfg, period)?;
    let window = dwell_samples(class, gains.t)?;
    let nominal = to_f64(cfg.inertia);
    near(lo, hi, nominal)?;
    partition((lo, hi, count), nominal, initial, |beta, r| {
        gains.piece::<T>(beta, r, class, window, noise)
    })
}

impl Gains {
    pub(super) fn piece<T: RealField + Copy>(
        &self,
        beta: f64,
        r: f64,
        class: &DisturbanceClass<T>,
        window: Option<u64>,
        noise: f64,
    ) -> Result<Certified, Error> {
        let m = self.model(beta);
        let n = m.n;
        let c = contraction::<T>(&m.a, n).map_err(|e| match e.kind {
            // an unstable centre is an inertia of the range the loop does
            // not hold
            ErrorKind::UnstableDiscretization { .. } => Error::new("inertia", e.kind),
            _ => e,
        })?;
        let dist = c.walk(n, &m.input, &m.rows, window)?;
        let gw = c.walk(n, &m.w, &m.rows, None)?.map(|x| x.l1);
        let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
        let loop_gain = up(r * gw[3]);
        if loop_gain.is_nan() || loop_gain >= 1.0 {
            return Err(Error::new("inertia", ErrorKind::RangeTooWide { loop_gain }));
        }
        let amplify = up(1.0 / (1.0 - loop_gain));
        // a source's bounds [x̃₂, e, ζ, Q] in the loop at the centre → with
        // the mismatch: |Q| ≤ Q₀/(1 − r g_Qw), |q| ≤ q₀ + r g_qw |Q|
        let through = |q0: [f64; 4]| -> [f64; 3] {
            let q = up(q0[3] * amplify);
            core::array::from_fn(|i| up(q0[i] + up(r * gw[i] * q)))
        };
        let rate = self.t;
        let mut bounds = [0.0; 4];
        for (b, n) in bounds.iter_mut().zip(&dist) {
            *b = class.bound(n, rate)?;
        }
        // noise: |c B₁ + D| + Σ|c Aᵐ (B₀ + A B₁)|
        let mut start = m.b0;
        for (s, row) in start[..n].iter_mut().zip(&m.a) {
            *s += row[..n]
                .iter()
                .zip(&m.b1[..n])
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
        let noisy = c.walk(n, &start, &m.rows, None)?;
        let per_noise: [f64; 4] = core::array::from_fn(|i| {
            let direct: f64 = m.direct[i]
                + m.rows[i][..n]
                    .iter()
                    .zip(&m.b1[..n])
                    .map(|(a, b)| a * b)
                    .sum::<f64>();
            up(direct.abs() * (1.0 + 4.0 * f64::EPSILON) + noisy[i].l1)
        });
        let gains = per_noise.map(|g| up(noise * g));
        let unit_noise = through(per_noise);
        // the initial errors' peaks: e(0) with its integral T·e(0), x̃₁(0),
        // x̃₂(0), the actuator path holding the disturbance
        let mut units = [[0.0; 3]; 3];
        let mut alone = [[0.0; 3]; 3];
        for (j, (unit, alone)) in units.iter_mut().zip(&mut alone).enumerate() {
            let mut s0 = [0.0; MAX_ORDER];
            if j == 0 {
                s0[0] = self.t;
                s0[1] = 1.0;
            } else {
                s0[j + 1] = 1.0;
            }
            let peaks = c.walk(n, &s0, &m.rows, None)?.map(|x| x.sup);
            *unit = through([0.0, peaks[1], peaks[2], peaks[3]]);
            *alone = [0.0, peaks[1], peaks[2]];
        }
        let first = |q: [f64; 4]| [q[0], q[1], q[2]];
        Ok(Certified {
            over: Piece {
                disturbance: through(bounds),
                noise: through(gains),
                effort: units.map(|u| u[2]),
                error: units.map(|u| u[1]),
                noise_gains: [unit_noise[2], unit_noise[1]],
            },
            centre: Piece {
                disturbance: first(bounds),
                noise: first(gains),
                effort: alone.map(|u| u[2]),
                error: alone.map(|u| u[1]),
                noise_gains: [per_noise[2], per_noise[1]],
            },
        })
    }
}

/// The stationary RMS of the true tracking error of a channel with a
/// declared actuator on a robot of inertia `inertia`, under the random
/// inputs of `stochastic.rs` (disturbance steps of variance `q²T` a
/// period, white noise `σ` on the measurement): `q²T Σ(c_e Aᵏ B)²` plus
/// `σ² Σ(c_e Aᵏ (B₀ + A B₁))²`, the H2 norms summed along the walk.
pub(super) fn rms<T: RealField + Copy>(
    cfg: &AdrcConfig<T>,
    period: T,
    inertia: f64,
    q: f64,
    sigma: f64,
) -> Result<f64, Error> {
    let gains = Gains::of(cfg, period)?;
    let m = gains.model(1.0 / inertia);
    let n = m.n;
    let c = contraction::<T>(&m.a, n).map_err(|e| match e.kind {
        ErrorKind::UnstableDiscretization { .. } => Error::new("inertia", e.kind),
        _ => e,
    })?;
    let mut start = m.b0;
    for (s, row) in start[..n].iter_mut().zip(&m.a) {
        *s += row[..n]
            .iter()
            .zip(&m.b1[..n])
            .map(|(a, b)| a * b)
            .sum::<f64>();
    }
    let e = [m.rows[1]];
    let (_, [from_d]) = c.walk_squares(n, &m.input, &e, None)?;
    let (_, [from_n]) = c.walk_squares(n, &start, &e, None)?;
    let var = q * q * gains.t * from_d + sigma * sigma * from_n;
    if var.is_finite() {
        Ok(nalgebra::ComplexField::sqrt(var))
    } else {
        Err(Error::new("gains", ErrorKind::NonFinite))
    }
}

/// Validates the class; the dwell in samples (`N`), as the sampled loop's.
fn dwell_samples<T: RealField + Copy>(
    class: &DisturbanceClass<T>,
    period: f64,
) -> Result<Option<u64>, Error> {
    class.validate()?;
    match class.dwell() {
        Some(dwell) => {
            let n = cx::ceil(dwell / period) - 1.0;
            if n.is_nan() || n < 1.0 {
                return Err(Error::new("dwell", ErrorKind::NonPositive));
            }
            Ok(Some(n.min(1e15) as u64))
        }
        None => Ok(None),
    }
}

/// `‖|M|‖∞`, the largest row sum of magnitudes, rounded up.
fn norm(m: &Mat, n: usize) -> f64 {
    let s = m[..n]
        .iter()
        .map(|r| r[..n].iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    s * (1.0 + 2.0 * n as f64 * U)
}

/// `‖x‖∞`.
fn max_abs(x: &Vect, n: usize) -> f64 {
    x[..n].iter().fold(0.0, |a, v| a.max(v.abs()))
}

/// The matrix balanced by a diagonal similarity of powers of two (exact):
/// each state's row and column brought to the same size, so that states in
/// units far apart (an integral in m·s beside a torque in N·m) do not make
/// the ∞-norm of the powers grow before they decay. Returns the balanced
/// matrix `S⁻¹AS` and `S`'s diagonal.
fn balance(a: &Mat, n: usize) -> (Mat, Vect) {
    let mut a = *a;
    let mut scale = [1.0; MAX_ORDER];
    for _ in 0..32 {
        let mut done = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[j][i].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[i][j].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (s, mut f, mut cc) = (c + r, 1.0, c);
            while cc < r / 2.0 && f < 1e100 {
                f *= 2.0;
                cc *= 4.0;
            }
            while cc > r * 2.0 && f > 1e-100 {
                f /= 2.0;
                cc /= 4.0;
            }
            if c * f + r / f < 0.95 * s {
                done = false;
                scale[i] *= f;
                for v in &mut a[i][..n] {
                    *v /= f;
                }
                for row in &mut a[..n] {
                    row[i] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    (a, scale)
}

/// A proven contraction of the loop's matrix.
struct Contraction {
    /// the balanced matrix and the similarity's diagonal
    a: Mat,
    scale: Vect,
    /// `A^m` has `‖A^m‖∞ ≤ q < 1`
    m: usize,
    q: f64,
    /// `‖Aʲ‖∞ ≤ g` for every `j ≥ 0`
    g: f64,
    /// a state update's rounding, per unit state norm
    gamma: f64,
}

impl Contraction {
    /// The bound on the spectral radius it gives: `ρ ≤ q^(1/m)`.
    fn radius(&self) -> f64 {
        cx::exp(cx::ln(self.q) / self.m as f64)
    }

    /// Squares `A` until a power contracts to half (or at least below one
    /// at the last square): each product's rounding `γₙ|X||X|`, and the
    /// error carried from the factors, bounded in the ∞-norm.
    fn of(a: &Mat, n: usize) -> Option<Self> {
        let (a, scale) = balance(a, n);
        let a = &a;
        let gn = |k: usize| {
            let k = k as f64 * U;
            k / (1.0 - k)
        };
        let a_norm = norm(a, n);
        // each entry is formed with at most six roundings of summands
        // whose magnitudes add up to at most the entry's plus twice the
        // constants added in its row (1 on the diagonal and the period,
        // below 1, in the integral's), so the formed matrix is within this
        // of the exact one (the lag's coefficients taken as computed)
        let mut err = 8.0 * U * (a_norm + 4.0);
        let gamma = gn(n) * a_norm + err;
        let mut x = *a;
        let (mut m, mut g) = (1usize, 1.0_f64.max(a_norm + err));
        loop {
            let bound = norm(&x, n) + err;
            if !bound.is_finite() {
                return None;
            }
            if bound <= 0.5 || (m >= MAX_SAMPLES && bound < 1.0) {
                return Some(Self {
                    a: *a,
                    scale,
                    m,
                    q: bound,
                    g,
                    gamma,
                });
            }
            if m >= MAX_SAMPLES {
                return None;
            }
            let mut y = [[0.0; MAX_ORDER]; MAX_ORDER];
            for (yi, xi) in y[..n].iter_mut().zip(&x[..n]) {
                for (&xik, xk) in xi[..n].iter().zip(&x[..n]) {
                    if xik != 0.0 {
                        for (v, &w) in yi[..n].iter_mut().zip(&xk[..n]) {
                            *v += xik * w;
                        }
                    }
                }
            }
            // ‖|X||X|‖∞ ≤ ‖X‖∞² bounds the product's rounding
            let xn = norm(&x, n);
            let up = 1.0 + 4.0 * U;
            err = (gn(n) * xn * xn + 2.0 * xn * err + err * err) * up;
            x = y;
            m *= 2;
            // every power below the next is a product of the squares so far
            g = (g * 1.0_f64.max(norm(&x, n) + err)) * up;
        }
    }

    /// The norms of `rows · Aᵏ s₀`, `k ≥ 0`, with dwell windows of `window`
    /// samples: upper bounds.
    fn walk<const K: usize>(
        &self,
        n: usize,
        start: &Vect,
        rows: &[Vect; K],
        window: Option<u64>,
    ) -> Result<[Norms; K], Error> {
        self.walk_squares(n, start, rows, window).map(|(n, _)| n)
    }

    /// As [`walk`](Self::walk), with the sums of squares `Σ|c Aᵏ s₀|²`
    /// (estimates, accurate to the propagation's rounding; their tail is
    /// bounded by the tail's peak times its sum).
    fn walk_squares<const K: usize>(
        &self,
        n: usize,
        start: &Vect,
        rows: &[Vect; K],
        window: Option<u64>,
    ) -> Result<([Norms; K], [f64; K]), Error> {
        let a = &self.a;
        // in the balanced coordinates: x = S x', c x = (c S) x'
        let mut x: Vect = core::array::from_fn(|i| start[i] / self.scale[i]);
        let rows: [Vect; K] =
            core::array::from_fn(|r| core::array::from_fn(|i| rows[r][i] * self.scale[i]));
        let (mut l1, mut sup, mut squares) = ([0.0_f64; K], [0.0_f64; K], [0.0_f64; K]);
        // dwell windows: the sum of the closed ones, the open one's max
        let (mut closed, mut open) = ([0.0_f64; K], [0.0_f64; K]);
        let (mut total, mut largest) = (0.0_f64, 0.0_f64);
        let mut k = 0usize;
        let (chunk_sum, chunk_max) = loop {
            let (mut chunk_sum, mut chunk_max) = (0.0_f64, 0.0_f64);
            for _ in 0..self.m {
                let norm = max_abs(&x, n);
                chunk_sum += norm;
                chunk_max = chunk_max.max(norm);
                for r in 0..K {
                    let h = rows[r][..n]
                        .iter()
                        .zip(&x[..n])
                        .map(|(c, v)| c * v)
                        .sum::<f64>()
                        .abs();
                    l1[r] += h;
                    squares[r] += h * h;
                    sup[r] = sup[r].max(h);
                    if let Some(w) = window {
                        // sample k ends window (k + 1)/N − 1 when N divides
                        // k + 1, and belongs to window ⌊(k + 1)/N⌋
                        let w = w as usize;
                        open[r] = open[r].max(h);
                        if (k + 1).is_multiple_of(w) {
                            closed[r] += open[r];
                            open[r] = h;
                        }
                    }
                }
                let mut y = [0.0; MAX_ORDER];
                for (yi, ai) in y[..n].iter_mut().zip(a) {
                    *yi = ai[..n].iter().zip(&x[..n]).map(|(c, v)| c * v).sum();
                }
                x = y;
                k += 1;
            }
            total += chunk_sum;
            largest = largest.max(chunk_max);
            let tail = self.q / (1.0 - self.q) * chunk_sum;
            if !total.is_finite() {
                return Err(Error::new("gains", ErrorKind::NonFinite));
            }
            // each signal's tail small against its own sum (a signal that
            // stays zero against the state's)
            let small = (0..K).all(|r| {
                let cn: f64 = rows[r][..n].iter().map(|v| v.abs()).sum();
                cn * tail <= 1e-11 * l1[r] || tail <= 1e-14 * total
            });
            if small || k >= MAX_SAMPLES {
                break (chunk_sum, chunk_max);
            }
        };
        // the propagation's rounding: every error δᵢ ≤ γ‖x̂ᵢ‖ carried by
        // powers of norm ≤ g, summed over the samples by S ≤ m g/(1 − q)
        let deltas = self.gamma * total * (1.0 + 2.0 * k as f64 * U);
        // and each row's product with a computed state, γₙ‖c‖₁‖x̂ₖ‖∞
        let gn = n as f64 * U / (1.0 - n as f64 * U);
        let (row_sum, row_max) = (gn * total * (1.0 + 2.0 * k as f64 * U), gn * largest);
        let each = self.g * deltas;
        let summed = self.m as f64 * self.g / (1.0 - self.q) * deltas;
        let tail_l1 = self.q / (1.0 - self.q) * (chunk_sum + self.m as f64 * each);
        let tail_sup = self.q * (chunk_max + each);
        let up = |x: f64| x * (1.0 + 4.0 * U);
        let grow = 1.0 + 2.0 * (k + 2 * n) as f64 * U / (1.0 - 2.0 * (k + 2 * n) as f64 * U);
        let out = core::array::from_fn(|r| {
            let cn = rows[r][..n].iter().map(|v| v.abs()).sum::<f64>() * (1.0 + n as f64 * U);
            let l1 = up(l1[r] * grow + cn * (summed + row_sum + tail_l1));
            let sup = up((sup[r] * grow + cn * (each + row_max)).max(cn * tail_sup));
            let windows = match window {
                // the open window may run into the tail, and every later
                // window is within two samples' sums of the tail
                // the errors add at most each window's largest, or twice
                // their sum
                Some(w) => {
                    let count = (k as u64 / w + 2) as f64;
                    let errors = (2.0 * (summed + row_sum)).min(count * (each + row_max));
                    up(closed[r] * grow
                        + (open[r] * grow + cn * (each + row_max)).max(cn * tail_sup)
                        + cn * (errors + 2.0 * tail_l1))
                }
                None => 0.0,
            };
            Norms { l1, sup, windows }
        });
        let squares = core::array::from_fn(|r| {
            let cn: f64 = rows[r][..n].iter().map(|v| v.abs()).sum();
            squares[r] + cn * tail_sup * cn * tail_l1
        });
        if out.iter().all(Norms::finite) {
            Ok((out, squares))
        } else {
            Err(Error::new("gains", ErrorKind::NonFinite))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::velocity::VelocityConfig;

    /// With the ideal actuator the H2 sums along the walk give the RMS of
    /// the discrete Lyapunov equation.
    #[test]
    fn the_rms_of_the_ideal_actuator_is_the_lyapunov_equations() {
        let paper = VelocityConfig::<f64>::paper_experiment();
        for cfg in [paper.angular, paper.linear] {
            for (q, sigma, scale) in [(0.5, 0.0, 1.0), (0.0, 0.002, 1.3), (2.0, 0.01, 0.8)] {
                let inputs = crate::certify::Stochastic {
                    disturbance_rate: q,
                    noise_rms: sigma,
                };
                let b = scale * cfg.inertia;
                let lyapunov = cfg.rms_error(paper.period, b, &inputs).unwrap();
                let walked = rms(&cfg, paper.period, b, q, sigma).unwrap();
                assert!(
                    (walked / lyapunov - 1.0).abs() < 1e-6,
                    "{walked} against {lyapunov}"
                );
            }
        }
    }

    /// With the ideal actuator the range pieces of this method and of the
    /// 4×4 engine bound the same loops: they agree to their budgets.
    #[test]
    fn the_pieces_of_the_ideal_actuator_are_the_4x4_engines() {
        let paper = VelocityConfig::<f64>::paper_experiment();
        let class = DisturbanceClass::RateAndJumps {
            rate: 2.0,
            jump: 1.0,
            dwell: 0.5,
        };
        for (cfg, noise) in [(paper.angular, 0.01), (paper.linear, 0.002)] {
            let b = cfg.inertia;
            for (lo, hi, n) in [(b, b, 1), (0.9 * b, 1.3 * b, 1), (0.8 * b, 1.5 * b, 6)] {
                let range = InertiaRange {
                    min: lo,
                    max: hi,
                    pieces: n,
                };
                let initial = [0.1, 0.0, 0.0];
                let modal = cfg
                    .pieces(paper.period, &class, noise, &range, initial)
                    .unwrap();
                let walked =
                    pieces(&cfg, paper.period, &class, noise, (lo, hi, n), initial).unwrap();
                for (x, y) in modal.iter().zip(walked.iter()) {
                    let pairs = x
                        .disturbance
                        .iter()
                        .chain(&x.noise)
                        .chain(&x.effort)
                        .chain(&x.error)
                        .zip(
                            y.disturbance
                                .iter()
                                .chain(&y.noise)
                                .chain(&y.effort)
                                .chain(&y.error),
                        );
                    for (a, b) in pairs {
                        assert!(
                            (a / b - 1.0).abs() < 2e-3 || (a - b).abs() < 1e-12,
                            "{lo}..{hi} in {n}: {x:?} against {y:?}"
                        );
                    }
                }
            }
        }
    }
}
