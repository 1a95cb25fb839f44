//! Closed-loop certificates for one channel (Section 3): the matrices of
//! eqs. 22-23, stability of the continuous and of the sampled loop, uniform
//! bounds under each disturbance class (Proposition 3.2) and the
//! saturation-compatibility test (eq. 25, Proposition 3.5).
//!
//! # The closed loop
//! With a constant reference, the state `s = [∫e, e, x̃₁, x̃₂]` (integral of
//! the tracking error, tracking error, output and disturbance estimation
//! errors) of one unsaturated ADRC channel obeys `ṡ = Φ s + B·D⁺d`,
//! `B = [0, 0, 0, 1]ᵀ`, with
//!
//! ```text
//!     ⎡   0       1     0     0  ⎤
//! Φ = ⎢ −kI/b  −kP/b    0   −1/b ⎥ = ⎡A₁ A₂⎤
//!     ⎢   0       0    −l   1/b  ⎥   ⎣0  A₃⎦
//!     ⎣   0       0    −η    0   ⎦
//! ```
//!
//! (row 2 from `b ė = −(u + d) = −(kI∫e + kP e + x̃₂)`, rows 3-4 from
//! subtracting eq. 17 from the plant). The input plus the disturbance is
//! `u + d = kI∫e + kP e + x̃₂`, so `|u| ≤ |d| + |[kI, kP, 0, 1]·s|`.
//!
//! # What a bound guarantees
//! [`Bounds`] hold for all `t ≥ 0` from a zero initial state (the loop at
//! rest, observer matched) for *every* disturbance of the class: they are
//! the peak-to-peak gains `M̄·∫|c e^{Φt}B|` (bounded rate), the peak
//! impulse responses `M̄·sup|c e^{Φt}B|` (bounded variation), or their
//! combination for rate-limited disturbances with dwell-separated jumps.
//! They are tight for the first two classes (a disturbance reaching them
//! exists, or comes arbitrarily close). The paper's ultimate bounds are the
//! same numbers: initial errors add a transient that decays.

use nalgebra::{
    convert, Complex, Const, DefaultAllocator, DimDiff, DimSub, Matrix2, Matrix4, RealField,
    RowVector4, SMatrix, SVector, Schur, Vector4, U1,
};

use crate::error::{non_negative, positive, stabilizing, Error, ErrorKind};
use crate::math::{spectral_radius as radius2, to_f64};
use crate::modal::{norms, upper_block, Block, Loop, Norms};

/// Eigenvalues of a square matrix and how fast its slowest mode decays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spectrum<T: RealField, const N: usize> {
    /// Eigenvalues (1/s for a continuous-time matrix).
    pub eigenvalues: SVector<Complex<T>, N>,
    /// `−max Re λ`: positive exactly when the matrix is Hurwitz. For the
    /// observer matrix `A₃` this is the paper's `λmax` (Section 4.1).
    pub decay_rate: T,
}

impl<T: RealField + Copy, const N: usize> Spectrum<T, N> {
    /// All eigenvalues have negative real parts.
    #[must_use]
    pub fn is_hurwitz(&self) -> bool {
        self.decay_rate > T::zero()
    }

    /// Largest eigenvalue modulus (the spectral radius, for a discrete-time
    /// matrix).
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        self.eigenvalues
            .iter()
            .map(|z| z.re.hypot(z.im))
            .fold(T::zero(), T::max)
    }
}

/// Eigenvalues of a static square matrix by the real Schur decomposition,
/// with the slowest decay rate. `None` if the iteration does not converge
/// (or the matrix is not finite).
#[must_use]
pub fn spectrum<T: RealField + Copy, const N: usize>(m: &SMatrix<T, N, N>) -> Option<Spectrum<T, N>>
where
    Const<N>: DimSub<U1>,
    DefaultAllocator: nalgebra::allocator::Allocator<Const<N>, DimDiff<Const<N>, U1>>
        + nalgebra::allocator::Allocator<DimDiff<Const<N>, U1>>,
{
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let schur = Schur::<T, Const<N>>::try_new(*m, T::default_epsilon(), 10_000)?;
    let eigenvalues = schur.complex_eigenvalues();
    let decay_rate = -eigenvalues
        .iter()
        .map(|z| z.re)
        .fold(eigenvalues[0].re, T::max);
    Some(Spectrum {
        eigenvalues,
        decay_rate,
    })
}

/// A class of total disturbances (Assumption 2.3), by what is known of
/// their upper Dini derivative `D⁺d` (input units per second).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum DisturbanceClass<T> {
    /// `|D⁺d(t)| ≤ rate` for all `t` (the `L∞` case): continuous, rate
    /// limited disturbances such as ramps and sines. `d(0) = 0`.
    BoundedRate {
        /// Bound `M̄` on the rate (N·m/s or N/s).
        rate: T,
    },
    /// `‖D⁺d‖₁ ≤ variation` (the `L1` case): total variation bounded, so
    /// steps and pulses whose heights add up to at most `variation`.
    BoundedVariation {
        /// Bound `M̄` on the total variation (N·m or N).
        variation: T,
    },
    /// A rate-limited part plus jumps of bounded height, consecutive jumps
    /// at least `dwell` apart: friction jumps on a surface that also varies
    /// smoothly, or the paper's `sin(10t) + pulse(t)`.
    RateAndJumps {
        /// Bound on the rate of the continuous part (N·m/s or N/s).
        rate: T,
        /// Bound on each jump's height (N·m or N).
        jump: T,
        /// Minimum time between jumps (s).
        dwell: T,
    },
}

impl<T: RealField + Copy> DisturbanceClass<T> {
    fn validate(&self) -> Result<(), Error> {
        match *self {
            Self::BoundedRate { rate } => non_negative("rate", rate).map(|_| ()),
            Self::BoundedVariation { variation } => {
                non_negative("variation", variation).map(|_| ())
            }
            Self::RateAndJumps { rate, jump, dwell } => {
                non_negative("rate", rate)?;
                non_negative("jump", jump)?;
                positive("dwell", dwell).map(|_| ())
            }
        }
    }

    fn dwell(&self) -> Option<T> {
        match *self {
            Self::RateAndJumps { dwell, .. } => Some(dwell),
            _ => None,
        }
    }

    /// Combines the impulse-response norms of one output into its bound.
    fn bound(&self, n: &Norms<T>, rate_scale: T) -> T {
        match *self {
            Self::BoundedRate { rate } => rate * rate_scale * n.l1,
            Self::BoundedVariation { variation } => variation * n.sup,
            Self::RateAndJumps { rate, jump, .. } => rate * rate_scale * n.l1 + jump * n.windows,
        }
    }
}

/// A quantity of the closed loop, as a row `c` of `c·s`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// `∫e` (output units × s).
    Integral,
    /// Tracking error `e = ref − y`.
    TrackingError,
    /// Output estimation error `x̃₁ = y − x̂₁`.
    OutputEstimationError,
    /// Disturbance estimation error `x̃₂ = d − x̂₂` (input units).
    DisturbanceEstimationError,
    /// `u + d = kI∫e + kP e + x̃₂`: the control effort beyond cancelling `d`
    /// (input units).
    Effort,
}

impl Quantity {
    fn row<T: RealField + Copy>(self, kp: T, ki: T) -> RowVector4<T> {
        let (o, z) = (T::one(), T::zero());
        match self {
            Self::Integral => RowVector4::new(o, z, z, z),
            Self::TrackingError => RowVector4::new(z, o, z, z),
            Self::OutputEstimationError => RowVector4::new(z, z, o, z),
            Self::DisturbanceEstimationError => RowVector4::new(z, z, z, o),
            Self::Effort => RowVector4::new(ki, kp, z, o),
        }
    }
}

/// Bounds on one channel's errors and effort for all `t ≥ 0`, from rest,
/// for every disturbance of a class.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bounds<T> {
    /// On `|x̃₂| = |d − x̂₂|`, the paper's `M_ESO` (input units).
    pub estimation: T,
    /// On `|e|`, the paper's ultimate bound `ν` (output units).
    pub tracking: T,
    /// On `|u + d|`: the input needed beyond cancelling the disturbance
    /// (input units). `|u| ≤ sup|d| + effort`.
    pub effort: T,
}

/// What a saturation-compatibility test is asked (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SaturationQuery<T> {
    /// The class of disturbances.
    pub class: DisturbanceClass<T>,
    /// `sup |d|` (input units); `None` for an unbounded disturbance such as
    /// a ramp, which no bounded input can cancel.
    pub disturbance_bound: Option<T>,
    /// Actuator bound `τ̄max` or `F_max` (input units).
    pub input_limit: T,
    /// Bound `Δ` on the initial tracking error `|e(0)|` (output units).
    pub initial_error: T,
    /// Bounds on the initial estimation errors `|x̃₁(0)|`, `|x̃₂(0)|`.
    pub initial_estimation_error: [T; 2],
}

/// The answer of a saturation-compatibility test.
///
/// It certifies: for every disturbance of the class with `|d| ≤
/// disturbance_bound`, every initial tracking error `|e(0)| ≤ Δ` with the
/// integral at zero, and every initial estimation error within the given
/// bounds, the *unsaturated* loop's input satisfies `|u(t)| ≤ worst_input`
/// for all `t ≥ 0`. When that is below the actuator bound, saturation never
/// acts, so the saturated loop follows the linear one exactly and
/// `|e(t)| ≤ peak_error` for all `t`, with `bounds.tracking` as its
/// ultimate bound. The three contributions are bounded separately and added
/// (they may peak at different times), so the certificate is conservative,
/// never optimistic.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Compatibility<T> {
    /// `worst_input < input_limit` (eq. 25 made precise).
    pub compatible: bool,
    /// Certified bound on `|u|`; `None` when the disturbance is unbounded.
    pub worst_input: Option<T>,
    /// `input_limit − worst_input`; `None` when the disturbance is unbounded.
    pub margin: Option<T>,
    /// Largest `Δ` for which the test passes with the other inputs as given
    /// (the domain of attraction of Proposition 3.5); `None` when none does.
    pub max_initial_error: Option<T>,
    /// The disturbance's contributions (the uniform bounds from rest).
    pub bounds: Bounds<T>,
    /// The initial errors' contribution to `|u + d|`.
    pub transient_effort: T,
    /// Bound on `|e(t)|` for all `t`, initial errors included.
    pub peak_error: T,
}

/// The continuous closed loop of one ADRC channel (eqs. 22-23).
///
/// # Example
/// The paper's angular channel (Section 5) against friction jumps of up to
/// 1 N·m at least 1 s apart on a surface whose friction drifts by at most
/// 0.5 N·m/s:
///
/// ```
/// use adrc::{DisturbanceClass, VelocityConfig};
///
/// let config = VelocityConfig::<f64>::paper_experiment();
/// let lp = config.angular.closed_loop()?;
/// assert!(lp.spectrum().is_hurwitz());
/// let class = DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 1.0 };
/// let bounds = lp.ultimate_bounds(&class)?;
/// assert!(bounds.estimation >= 1.0); // a jump is first seen whole
/// assert!(bounds.tracking > 0.0 && bounds.tracking.is_finite());
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoop<T> {
    b: T,
    kp: T,
    ki: T,
    l: T,
    eta: T,
    lp: Loop<T>,
    /// with the observer poles moved two and three times as far, when they
    /// collide with the controller's (see [`ClosedLoop::new`])
    twin: Twins<T>,
}

/// The loops with the observer poles moved further, for extrapolation.
type Twins<T> = Option<[Loop<T>; 2]>;

impl<T: RealField + Copy> ClosedLoop<T> {
    /// The loop for input gain `b` (`J` or `m`), PI gains `kP`, `kI` and
    /// observer gains `l`, `η`.
    ///
    /// When a controller pole equals an observer pole (to within `√ε`
    /// relative; bandwidth tunings with `ω_c = ω_o` do this) the modal
    /// decoupling does not exist. The norms are then computed with the
    /// observer poles scaled by `1 + δ`, `1 + 2δ` and `1 + 3δ`, `δ = ε^{1/6}`,
    /// and extrapolated to `δ = 0` by the quadratic through the three, which
    /// is accurate to about `ε^{1/2}` relative (1e-8 in f64, 1e-3 in f32) but,
    /// unlike the general case, not a proven upper bound.
    ///
    /// # Errors
    /// A non-finite or non-positive parameter: with all five positive both
    /// `A₁` and `A₃` are Hurwitz, and with any of them zero or negative one
    /// is not ([`ErrorKind::NotHurwitz`] names the gain).
    pub fn new(b: T, kp: T, ki: T, l: T, eta: T) -> Result<Self, Error> {
        let b = positive("b", b)?;
        let (kp, ki, l, eta) = (
            stabilizing("kp", kp)?,
            stabilizing("ki", ki)?,
            stabilizing("l", l)?,
            stabilizing("eta", eta)?,
        );
        let (a1, a2, a3) = matrices(b, kp, ki, l, eta);
        let (lp, twin) = loops(&a1, &a2, &a3).ok_or(Error::new("gains", ErrorKind::NonFinite))?;
        Ok(Self {
            b,
            kp,
            ki,
            l,
            eta,
            lp,
            twin,
        })
    }

    /// Norms of `c e^{Φt} s₀` for each `(c, s₀)`, the first `n` with dwell
    /// windows when `dwell = Some((τ, n))`.
    fn evaluate<const K: usize>(
        &self,
        rows: &[(RowVector4<T>, Vector4<T>); K],
        dwell: Option<(T, usize)>,
    ) -> [Norms<T>; K] {
        evaluate(&self.lp, self.twin.as_ref(), rows, dwell)
    }

    /// `A₁ = [[0, 1], [−kI/b, −kP/b]]`: tracking-error dynamics.
    #[must_use]
    pub fn a1(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).0
    }

    /// `A₂ = [[0, 0], [0, −1/b]]`: how the disturbance estimation error
    /// enters the tracking error. (The paper prints its `−1/b` in the first
    /// column; its full `Φ₁` and the loop equations put it in the second.)
    #[must_use]
    pub fn a2(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).1
    }

    /// `A₃ = [[−l, 1/b], [−η, 0]]`: observer error dynamics.
    #[must_use]
    pub fn a3(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).2
    }

    /// `Φ = [[A₁, A₂], [0, A₃]]` (eq. 22).
    #[must_use]
    pub fn phi(&self) -> Matrix4<T> {
        let (a1, a2, a3) = matrices(self.b, self.kp, self.ki, self.l, self.eta);
        upper_block(&a1, &a2, &a3)
    }

    /// `B = [0, 0, 0, 1]ᵀ`: where `D⁺d` enters.
    #[must_use]
    pub fn input(&self) -> Vector4<T> {
        Vector4::new(T::zero(), T::zero(), T::zero(), T::one())
    }

    /// Eigenvalues of `Φ`, from its two blocks (each to full relative
    /// accuracy, however stiff): controller pair, then observer pair.
    #[must_use]
    pub fn spectrum(&self) -> Spectrum<T, 4> {
        let (a1, _, a3) = matrices(self.b, self.kp, self.ki, self.l, self.eta);
        let (ctrl, obs) = (Block::new(&a1), Block::new(&a3));
        let [c1, c2] = ctrl.eigenvalues();
        let [o1, o2] = obs.eigenvalues();
        let eigenvalues = SVector::from([c1, c2, o1, o2].map(|(re, im)| Complex::new(re, im)));
        Spectrum {
            eigenvalues,
            decay_rate: -(ctrl.slow().max(obs.slow())),
        }
    }

    /// Slowest decay rate of the observer, the paper's `λmax` (1/s).
    #[must_use]
    pub fn observer_decay_rate(&self) -> T {
        let (_, _, a3) = matrices(self.b, self.kp, self.ki, self.l, self.eta);
        -Block::new(&a3).slow()
    }

    /// Uniform bounds from rest for every disturbance of `class`.
    ///
    /// # Errors
    /// A negative or non-finite class constant, or a non-positive dwell.
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        class.validate()?;
        let [est, trk, eff] = self.impulse_norms(class.dwell());
        Ok(Bounds {
            estimation: class.bound(&est, T::one()),
            tracking: class.bound(&trk, T::one()),
            effort: class.bound(&eff, T::one()),
        })
    }

    /// `sup_{t≥0} |c e^{Φt} s₀|` for the quantity `c` from the initial state
    /// `s₀ = [∫e, e, x̃₁, x̃₂]`.
    #[must_use]
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> T {
        let c = quantity.row(self.kp, self.ki);
        self.evaluate(&[(c, *initial)], None)[0].sup
    }

    /// The `M` of eqs. 24 and 26 for a decay rate `λ`: the smallest `M` with
    /// `|c e^{Φt} s₀| ≤ M e^{−λt}` for all `t ≥ 0`.
    ///
    /// # Errors
    /// `rate` negative, non-finite, or not below [`Spectrum::decay_rate`]
    /// (then no finite `M` exists).
    pub fn transient_gain(
        &self,
        quantity: Quantity,
        initial: &Vector4<T>,
        rate: T,
    ) -> Result<T, Error> {
        if !rate.is_finite() {
            return Err(Error::new("rate", ErrorKind::NonFinite));
        }
        if rate < T::zero() || rate >= self.spectrum().decay_rate {
            return Err(Error::new("rate", ErrorKind::NotHurwitz));
        }
        // e^{λt} e^{Φt} = e^{(Φ + λI)t}: the same machinery on the shifted loop
        let (a1, a2, a3) = matrices(self.b, self.kp, self.ki, self.l, self.eta);
        let shift = Matrix2::identity() * rate;
        let (lp, twin) = loops(&(a1 + shift), &a2, &(a3 + shift))
            .ok_or(Error::new("rate", ErrorKind::NonFinite))?;
        let c = quantity.row(self.kp, self.ki);
        Ok(evaluate(&lp, twin.as_ref(), &[(c, *initial)], None)[0].sup)
    }

    /// The saturation-compatibility test of eq. 25 made precise (see
    /// [`Compatibility`] for what it guarantees).
    ///
    /// # Errors
    /// Invalid class constants, a non-finite or non-positive input limit,
    /// negative or non-finite initial error bounds.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        query.class.validate()?;
        let (z, o) = (T::zero(), T::one());
        let starts = [
            Vector4::new(z, o, z, z),
            Vector4::new(z, z, o, z),
            Vector4::new(z, z, z, o),
        ];
        let u = Quantity::Effort.row(self.kp, self.ki);
        let e = Quantity::TrackingError.row(self.kp, self.ki);
        let x2 = Quantity::DisturbanceEstimationError.row(self.kp, self.ki);
        let b = self.input();
        // one pass over the grid: three impulse responses for the bounds,
        // six responses to unit initial errors for the transient
        let signals: [_; 9] = core::array::from_fn(|i| match i {
            0 => self.lp.signal(&x2, &b),
            1 => self.lp.signal(&e, &b),
            2 => self.lp.signal(&u, &b),
            _ => self
                .lp
                .signal(if i < 6 { &u } else { &e }, &starts[(i - 3) % 3]),
        });
        let n = norms(&self.lp, &signals, query.class.dwell().map(|tau| (tau, 3)));
        let bounds = Bounds {
            estimation: query.class.bound(&n[0], o),
            tracking: query.class.bound(&n[1], o),
            effort: query.class.bound(&n[2], o),
        };
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, bounds, effort, error)
    }

    fn impulse_norms(&self, dwell: Option<T>) -> [Norms<T>; 3] {
        let b = self.input();
        let rows = [
            Quantity::DisturbanceEstimationError,
            Quantity::TrackingError,
            Quantity::Effort,
        ]
        .map(|q| (q.row(self.kp, self.ki), b));
        self.evaluate(&rows, dwell.map(|tau| (tau, 3)))
    }
}

/// Shared by the continuous and the sampled test: `effort` and `error` are
/// the peaks of `|u + d|` and `|e|` per unit initial `e`, `x̃₁`, `x̃₂`.
fn compatibility<T: RealField + Copy>(
    query: &SaturationQuery<T>,
    bounds: Bounds<T>,
    effort: [T; 3],
    error: [T; 3],
) -> Result<Compatibility<T>, Error> {
    let limit = positive("input_limit", query.input_limit)?;
    let delta = non_negative("initial_error", query.initial_error)?;
    let [x1, x2] = query.initial_estimation_error;
    let (x1, x2) = (
        non_negative("initial_estimation_error", x1)?,
        non_negative("initial_estimation_error", x2)?,
    );
    let d = match query.disturbance_bound {
        Some(d) => Some(non_negative("disturbance_bound", d)?),
        None => None,
    };
    let observer_part = effort[1] * x1 + effort[2] * x2;
    let transient_effort = effort[0] * delta + observer_part;
    let peak_error = bounds.tracking + error[0] * delta + error[1] * x1 + error[2] * x2;
    let worst_input = d.map(|d| d + bounds.effort + transient_effort);
    let margin = worst_input.map(|w| limit - w);
    let max_initial_error = d.and_then(|d| {
        let room = limit - d - bounds.effort - observer_part;
        (room > T::zero()).then(|| {
            if effort[0] > T::zero() {
                room / effort[0]
            } else {
                room
            }
        })
    });
    Ok(Compatibility {
        compatible: margin.is_some_and(|m| m > T::zero()),
        worst_input,
        margin,
        max_initial_error,
        bounds,
        transient_effort,
        peak_error,
    })
}

fn matrices<T: RealField + Copy>(
    b: T,
    kp: T,
    ki: T,
    l: T,
    eta: T,
) -> (Matrix2<T>, Matrix2<T>, Matrix2<T>) {
    let (z, o) = (T::zero(), T::one());
    (
        Matrix2::new(z, o, -ki / b, -kp / b),
        Matrix2::new(z, z, z, -o / b),
        Matrix2::new(-l, o / b, -eta, z),
    )
}

/// Whether an eigenvalue of `a1` lies within `√ε` (relative) of one of `a3`.
fn poles_collide<T: RealField + Copy>(a1: &Matrix2<T>, a3: &Matrix2<T>) -> bool {
    let tol = T::default_epsilon().sqrt();
    let (c, o) = (Block::new(a1), Block::new(a3));
    c.eigenvalues().iter().any(|&(cr, ci)| {
        o.eigenvalues().iter().any(|&(or, oi)| {
            let dist = (cr - or).hypot(ci - oi);
            let size = cr.hypot(ci).max(or.hypot(oi));
            dist <= tol * size
        })
    })
}

/// The modal loop, and when the blocks' poles collide the loops with `A₃`
/// (so its eigenvalues) scaled by `1 + δ`, `1 + 2δ`, `1 + 3δ`, `δ = ε^{1/6}`:
/// the decoupling's rounding error grows like `ε/δ³` for two coinciding
/// double poles, the extrapolation error like `δ³`.
fn loops<T: RealField + Copy>(
    a1: &Matrix2<T>,
    a2: &Matrix2<T>,
    a3: &Matrix2<T>,
) -> Option<(Loop<T>, Twins<T>)> {
    if !poles_collide(a1, a3) {
        return Some((Loop::new(a1, a2, a3)?, None));
    }
    let delta = T::default_epsilon().powf(convert(1.0 / 6.0));
    // k·A₃ has the observer's eigenvalues scaled by k
    let at = |n: f64| Loop::new(a1, a2, &(a3 * (T::one() + delta * convert::<f64, T>(n))));
    Some((at(1.0)?, Some([at(2.0)?, at(3.0)?])))
}

/// Norms on `lp`, extrapolated with `twin` when there is one:
/// `3·N(δ) − 3·N(2δ) + N(3δ)`.
fn evaluate<T: RealField + Copy, const K: usize>(
    lp: &Loop<T>,
    twin: Option<&[Loop<T>; 2]>,
    rows: &[(RowVector4<T>, Vector4<T>); K],
    dwell: Option<(T, usize)>,
) -> [Norms<T>; K] {
    let on = |lp: &Loop<T>| norms(lp, &rows.map(|(c, s0)| lp.signal(&c, &s0)), dwell);
    let n1 = on(lp);
    match twin {
        None => n1,
        Some([l2, l3]) => {
            let (n2, n3) = (on(l2), on(l3));
            let three: T = convert(3.0);
            let fit = |a: T, b: T, c: T| three * (a - b) + c;
            core::array::from_fn(|i| Norms {
                l1: fit(n1[i].l1, n2[i].l1, n3[i].l1),
                sup: fit(n1[i].sup, n2[i].sup, n3[i].sup),
                windows: fit(n1[i].windows, n2[i].windows, n3[i].windows),
            })
        }
    }
}

/// Most samples a sampled-loop norm sums before bounding the rest.
const MAX_SAMPLES: u64 = 1 << 26;

/// The loop as it runs: sampled at the period `T`, held input (eq. 27),
/// observer recursion as configured, integral by the backward rectangle.
///
/// State `sₖ = [Iₖ, eₖ, x̃₁ₖ, x̃₂ₖ]` at the samples, with `d̄ₖ` the mean of
/// the disturbance over the `k`-th period and `x̃₂ₖ = d̄ₖ − x̂₂ₖ`:
/// `sₖ₊₁ = Φ_d sₖ + B (d̄ₖ₊₁ − d̄ₖ)`, where
///
/// ```text
///       ⎡1 − T²kI/b   T(1 − TkP/b)   0       −T²/b ⎤
/// Φ_d = ⎢  −TkI/b      1 − TkP/b     0        −T/b ⎥
///       ⎢     0            0       1 − l₁     T/b  ⎥
///       ⎣     0            0        −l₂        1   ⎦
/// ```
///
/// with the observer's discrete gains `l₁, l₂`. Its bounds hold at the
/// samples, for the mean disturbance per period, with no approximation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledLoop<T> {
    phi: Matrix4<T>,
    period: T,
    kp: T,
    ki: T,
}

impl<T: RealField + Copy> SampledLoop<T> {
    /// The sampled loop of input gain `b` (the inertia `J` or mass `m`), PI
    /// gains `kP`, `kI`, period `T` and the observer's discrete gains
    /// `l₁, l₂` (see [`Eso::discrete_gains`](crate::Eso::discrete_gains)).
    /// Stability is reported by [`spectral_radius`](Self::spectral_radius),
    /// not refused here.
    #[must_use]
    pub fn new(b: T, kp: T, ki: T, period: T, l1: T, l2: T) -> Self {
        let t = period;
        let tb = t / b;
        let (z, o) = (T::zero(), T::one());
        #[rustfmt::skip]
        let phi = Matrix4::new(
            o - t * tb * ki, t * (o - tb * kp), z,      -t * tb,
            -tb * ki,        o - tb * kp,       z,      -tb,
            z,               z,                 o - l1, tb,
            z,               z,                 -l2,    o,
        );
        Self {
            phi,
            period: t,
            kp,
            ki,
        }
    }

    /// `Φ_d`.
    #[must_use]
    pub fn matrix(&self) -> Matrix4<T> {
        self.phi
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.period
    }

    /// Spectral radius of `Φ_d`, from its two diagonal blocks.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        let ctrl = self.phi.fixed_view::<2, 2>(0, 0).into_owned();
        let obs = self.phi.fixed_view::<2, 2>(2, 2).into_owned();
        radius2(&ctrl).max(radius2(&obs))
    }

    /// Bounds at the samples from rest (`d` zero before the first sample),
    /// for every disturbance of `class`.
    ///
    /// # Errors
    /// Invalid class constants; a dwell not longer than one period; an
    /// unstable loop, or one whose slowest mode takes more than 2²⁶ samples
    /// to halve ([`ErrorKind::UnstableDiscretization`]).
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        let window = self.window(class)?;
        let e4 = Vector4::new(T::zero(), T::zero(), T::zero(), T::one());
        let rows = self.impulse_rows();
        let [est, trk, eff] = self.sequence_norms(&[e4], &rows, window);
        Ok(Bounds {
            estimation: class.bound(&est, self.period),
            tracking: class.bound(&trk, self.period),
            effort: class.bound(&eff, self.period),
        })
    }

    /// Validates the class and the loop; the dwell in samples (`N`).
    fn window(&self, class: &DisturbanceClass<T>) -> Result<Option<u64>, Error> {
        class.validate()?;
        self.stable()?;
        match class.dwell() {
            Some(dwell) => {
                // jumps ≥ dwell apart fall at least ⌈dwell/T⌉ − 1 samples apart
                let n = (dwell / self.period).ceil() - T::one();
                if n < T::one() {
                    return Err(Error::new("dwell", ErrorKind::NonPositive));
                }
                Ok(Some(to_f64(n) as u64))
            }
            None => Ok(None),
        }
    }

    /// `(x̃₂, e, u + d)` rows, on start 0.
    fn impulse_rows(&self) -> [(RowVector4<T>, usize); 3] {
        [
            Quantity::DisturbanceEstimationError,
            Quantity::TrackingError,
            Quantity::Effort,
        ]
        .map(|q| (q.row(self.kp, self.ki), 0))
    }

    /// `maxₖ |c Φ_dᵏ s₀|`.
    ///
    /// # Errors
    /// An unstable loop.
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> Result<T, Error> {
        self.stable()?;
        let c = quantity.row(self.kp, self.ki);
        Ok(self.sequence_norms(&[*initial], &[(c, 0)], None)[0].sup)
    }

    /// The compatibility test for the sampled loop: as
    /// [`ClosedLoop::compatibility`], at the samples, with the initial
    /// integral equal to `T·e(0)` (the integral includes the current error).
    ///
    /// # Errors
    /// As [`ClosedLoop::compatibility`], and an unstable loop.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        let window = self.window(&query.class)?;
        let (z, o) = (T::zero(), T::one());
        let starts = [
            Vector4::new(z, z, z, o),
            Vector4::new(self.period, o, z, z),
            Vector4::new(z, z, o, z),
            Vector4::new(z, z, z, o),
        ];
        let [x2, e, u] = self.impulse_rows();
        // one pass: the impulse responses, then |u + d| and |e| from each
        // unit initial error
        let rows = [
            x2,
            e,
            u,
            (u.0, 1),
            (u.0, 2),
            (u.0, 3),
            (e.0, 1),
            (e.0, 2),
            (e.0, 3),
        ];
        let n = self.sequence_norms(&starts, &rows, window);
        let class = &query.class;
        let bounds = Bounds {
            estimation: class.bound(&n[0], self.period),
            tracking: class.bound(&n[1], self.period),
            effort: class.bound(&n[2], self.period),
        };
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, bounds, effort, error)
    }

    /// The smallest power of two `K ≤ MAX_SAMPLES` with `‖Φ_dᴷ‖∞ ≤ ½`.
    fn halving_block(&self) -> Option<u64> {
        let half: T = convert(0.5);
        let mut power = self.phi;
        let mut block: u64 = 1;
        // column_sum(): the sum of the columns, a column of row sums: max is ‖·‖∞
        while power.abs().column_sum().max() > half {
            if block >= MAX_SAMPLES || !power.iter().all(|v| v.is_finite()) {
                return None;
            }
            power *= power;
            block *= 2;
        }
        Some(block)
    }

    fn stable(&self) -> Result<(), Error> {
        let rho = self.spectral_radius();
        // a loop whose powers need more than MAX_SAMPLES samples to halve in
        // norm cannot be summed: refused like an unstable one
        if rho < T::one() && self.halving_block().is_some() {
            Ok(())
        } else {
            Err(Error::new(
                "gains",
                ErrorKind::UnstableDiscretization {
                    spectral_radius: to_f64(rho),
                },
            ))
        }
    }

    /// `Σ|gₘ|`, `max|gₘ|` and the windowed sum of `max(|gₙ|, |gₙ₋₁|)` for
    /// `gₘ = c Φ_dᵐ s₀` for each `(c, index of s₀)`, each with a rigorous
    /// bound on the tail added. The recursion runs on plain arrays: it may
    /// take 10⁵ steps for a slow loop, in debug builds too.
    fn sequence_norms<const S: usize, const K: usize>(
        &self,
        starts: &[Vector4<T>; S],
        rows: &[(RowVector4<T>, usize); K],
        window: Option<u64>,
    ) -> [Norms<T>; K] {
        let zero = T::zero();
        // after a block of `block` steps with ‖Φ_d^block‖∞ ≤ ½, everything
        // that follows sums to at most the block's own sum (checked by
        // `stable`, which every caller passes first)
        let block = self.halving_block().unwrap_or(MAX_SAMPLES);
        let tol = T::default_epsilon().sqrt() * convert::<f64, T>(0.1);
        let phi: [[T; 4]; 4] = core::array::from_fn(|i| core::array::from_fn(|j| self.phi[(i, j)]));
        let c: [[T; 4]; K] = core::array::from_fn(|k| core::array::from_fn(|j| rows[k].0[j]));
        let c_norm: [T; K] = core::array::from_fn(|k| c[k].iter().fold(zero, |a, v| a + v.abs()));
        let mut v: [[T; 4]; S] = core::array::from_fn(|s| core::array::from_fn(|j| starts[s][j]));
        let mut out = [Norms {
            l1: zero,
            sup: zero,
            windows: zero,
        }; K];
        let mut prev = [zero; K];
        let mut window_max = [zero; K];
        let mut m: u64 = 0;
        loop {
            let mut block_norm = [zero; S];
            for _ in 0..block {
                for (k, &(_, s)) in rows.iter().enumerate() {
                    let x = &v[s];
                    let g =
                        (c[k][0] * x[0] + c[k][1] * x[1] + c[k][2] * x[2] + c[k][3] * x[3]).abs();
                    let o = &mut out[k];
                    o.l1 += g;
                    o.sup = o.sup.max(g);
                    if let Some(n) = window {
                        window_max[k] = window_max[k].max(g.max(prev[k]));
                        if (m + 1).is_multiple_of(n) {
                            o.windows += window_max[k];
                            window_max[k] = zero;
                        }
                    }
                    prev[k] = g;
                }
                for (x, norm) in v.iter_mut().zip(block_norm.iter_mut()) {
                    *norm += x.iter().fold(zero, |a, e| a.max(e.abs()));
                    *x = core::array::from_fn(|i| {
                        phi[i][0] * x[0] + phi[i][1] * x[1] + phi[i][2] * x[2] + phi[i][3] * x[3]
                    });
                }
                m += 1;
            }
            let tail = |k: usize| block_norm[rows[k].1] * c_norm[k];
            let done = (0..K).all(|k| tail(k) <= tol * out[k].l1 || tail(k) == zero);
            // stopping early is safe: the tail bound holds after any block
            if done || m >= MAX_SAMPLES {
                for k in 0..K {
                    let t = tail(k);
                    out[k].l1 += t;
                    out[k].sup = out[k].sup.max(t);
                    // windows: the open window, the last g carried over, and
                    // the tail counted twice (each gₙ sits in two maxima)
                    out[k].windows += window_max[k] + prev[k] + t + t;
                }
                return out;
            }
        }
    }
}

