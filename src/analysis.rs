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
//!
//! # What "certified" means
//! Every number returned is an upper bound (a margin or an admissible
//! initial error, a lower bound): the norms are computed in f64 whatever
//! the float type, with a rounding budget added (see `modal`), and rounded
//! the safe way into the caller's type. Where no finite bound can be
//! guaranteed the result is an [`Error`], never NaN or infinity.

use nalgebra::{
    convert, Complex, Const, DefaultAllocator, DimDiff, DimSub, Matrix2, Matrix4, RealField,
    SMatrix, SVector, Schur, Vector4, U1,
};

use crate::error::{non_negative, positive, stabilizing, Error, ErrorKind};
use crate::math::to_f64;
use crate::modal::{cx, norms, sequence_norms, Block, Loop, Norms, Time, M4, R4, V4};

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
/// with the slowest decay rate. `None` if the iteration does not converge,
/// the matrix is not finite, or an eigenvalue is not representable. The
/// matrix is scaled by a power of two before the decomposition (exactly),
/// so entries near the float type's largest value do not overflow inside.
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
    let big = m.iter().fold(T::zero(), |a, v| a.max(v.abs()));
    // a power of two near 1/big: exact to apply and to undo
    let two: T = convert(2.0);
    let scale = if big > T::zero() {
        two.powi(-(cx::ceil(cx::log2(to_f64(big))) as i32).clamp(-1000, 1000))
    } else {
        T::one()
    };
    if !(scale.is_finite() && scale > T::zero()) {
        return None;
    }
    let schur = Schur::<T, Const<N>>::try_new(m * scale, T::default_epsilon(), 10_000)?;
    let eigenvalues = schur.complex_eigenvalues().map(|z| z.unscale(scale));
    if !eigenvalues
        .iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
    {
        return None;
    }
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
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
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

    fn dwell(&self) -> Option<f64> {
        match *self {
            Self::RateAndJumps { dwell, .. } => Some(to_f64(dwell)),
            _ => None,
        }
    }

    /// Combines the norms of one output into its bound (in f64, rounded up).
    /// A bound that overflows is refused, naming the class constant.
    fn bound(&self, n: &Norms, rate_scale: f64) -> Result<f64, Error> {
        let up = |x: f64| x * (1.0 + 4.0 * f64::EPSILON);
        let (value, parameter) = match *self {
            Self::BoundedRate { rate } => (up(to_f64(rate) * rate_scale * n.l1), "rate"),
            Self::BoundedVariation { variation } => (up(to_f64(variation) * n.sup), "variation"),
            Self::RateAndJumps { rate, jump, .. } => (
                up(up(to_f64(rate) * rate_scale * n.l1) + up(to_f64(jump) * n.windows)),
                if n.windows.is_finite() {
                    "rate"
                } else {
                    "dwell"
                },
            ),
        };
        finite(parameter, value)
    }

    fn bounds<U: RealField + Copy>(
        &self,
        n: &[Norms; 3],
        rate_scale: f64,
    ) -> Result<Bounds<U>, Error> {
        // a bound beyond the float type's range names the class constant too
        let parameter = match *self {
            Self::BoundedRate { .. } => "rate",
            Self::BoundedVariation { .. } => "variation",
            Self::RateAndJumps { .. } => "jump",
        };
        let into = |x: f64| round_up(x).map_err(|e| Error::new(parameter, e.kind));
        Ok(Bounds {
            estimation: into(self.bound(&n[0], rate_scale)?)?,
            tracking: into(self.bound(&n[1], rate_scale)?)?,
            effort: into(self.bound(&n[2], rate_scale)?)?,
        })
    }
}

/// `Ok(x)` for a finite `x`, else the refusal naming `parameter`.
fn finite(parameter: &'static str, x: f64) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::new(parameter, ErrorKind::NonFinite))
    }
}

/// The float type's value at or above `x` (f64 → f32 rounds to nearest,
/// then steps up when that fell below). A bound that does not fit is
/// refused.
pub(crate) fn round_up<T: RealField + Copy>(x: f64) -> Result<T, Error> {
    let x = finite("bound", x)?;
    let mut r: T = convert(x);
    if r == T::zero() && x > 0.0 {
        // below the type's range: any small positive number is above it
        r = convert(x.max(1e-30));
    }
    for _ in 0..4 {
        if to_f64(r) >= x {
            break;
        }
        r += r.abs() * T::default_epsilon();
    }
    if r.is_finite() && to_f64(r) >= x {
        Ok(r)
    } else {
        Err(Error::new("bound", ErrorKind::NonFinite))
    }
}

/// The float type's value at or below `x`, for margins and admissible
/// initial errors (lower bounds).
pub(crate) fn round_down<T: RealField + Copy>(x: f64) -> Result<T, Error> {
    let x = finite("bound", x)?;
    let mut r: T = convert(x);
    for _ in 0..4 {
        if to_f64(r) <= x {
            break;
        }
        r -= r.abs() * T::default_epsilon();
    }
    if r.is_finite() && to_f64(r) <= x {
        Ok(r)
    } else {
        Err(Error::new("bound", ErrorKind::NonFinite))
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
    fn row(self, kp: f64, ki: f64) -> R4 {
        match self {
            Self::Integral => R4::new(1.0, 0.0, 0.0, 0.0),
            Self::TrackingError => R4::new(0.0, 1.0, 0.0, 0.0),
            Self::OutputEstimationError => R4::new(0.0, 0.0, 1.0, 0.0),
            Self::DisturbanceEstimationError => R4::new(0.0, 0.0, 0.0, 1.0),
            Self::Effort => R4::new(ki, kp, 0.0, 1.0),
        }
    }
}

/// The `(x̃₂, e, u + d)` rows.
fn impulse_rows(kp: f64, ki: f64) -> [R4; 3] {
    [
        Quantity::DisturbanceEstimationError,
        Quantity::TrackingError,
        Quantity::Effort,
    ]
    .map(|q| q.row(kp, ki))
}

/// A finite initial state in f64.
fn initial_state<T: RealField + Copy>(s: &Vector4<T>) -> Result<V4, Error> {
    let v = V4::from_iterator(s.iter().map(|&x| to_f64(x)));
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(Error::new("initial", ErrorKind::NonFinite))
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
    /// the loop in f64, where every certificate is computed
    lp: Loop,
    /// `kP`, `kI` in f64
    gains: (f64, f64),
}

impl<T: RealField + Copy> ClosedLoop<T> {
    /// The loop for input gain `b` (`J` or `m`), PI gains `kP`, `kI` and
    /// observer gains `l`, `η`.
    ///
    /// Every certificate is computed in f64 (from the parameters converted
    /// exactly) and rounded up to `T`, so an f32 loop gets the f64 bound of
    /// its own f32 parameters.
    ///
    /// # Errors
    /// A non-finite or non-positive parameter: with all five positive both
    /// `A₁` and `A₃` are Hurwitz, and with any of them zero or negative one
    /// is not ([`ErrorKind::NotHurwitz`] names the gain). Gains whose
    /// products overflow f64 (`kP/b`, `kI/b`, `1/b`, `η/b`, their squares in
    /// the eigenvalues, or the loop's coefficients) are refused as
    /// [`ErrorKind::NonFinite`], naming the parameter (`"gains"` when it is
    /// their combination).
    pub fn new(b: T, kp: T, ki: T, l: T, eta: T) -> Result<Self, Error> {
        let b = positive("b", b)?;
        let (kp, ki, l, eta) = (
            stabilizing("kp", kp)?,
            stabilizing("ki", ki)?,
            stabilizing("l", l)?,
            stabilizing("eta", eta)?,
        );
        let g = [b, kp, ki, l, eta].map(to_f64);
        let lp = continuous_loop(g, 0.0)?;
        Ok(Self {
            b,
            kp,
            ki,
            l,
            eta,
            lp,
            gains: (g[1], g[2]),
        })
    }

    fn f64s(&self) -> [f64; 5] {
        [self.b, self.kp, self.ki, self.l, self.eta].map(to_f64)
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
        let mut m = Matrix4::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(&a1);
        m.fixed_view_mut::<2, 2>(0, 2).copy_from(&a2);
        m.fixed_view_mut::<2, 2>(2, 2).copy_from(&a3);
        m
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
        let [ctrl, obs] = self.lp.blocks();
        let [c1, c2] = ctrl.nodes();
        let [o1, o2] = obs.nodes();
        let eigenvalues =
            SVector::from([c1, c2, o1, o2].map(|z| Complex::new(convert(z.re), convert(z.im))));
        Spectrum {
            eigenvalues,
            decay_rate: convert(ctrl.rate().min(obs.rate())),
        }
    }

    /// Slowest decay rate of the observer, the paper's `λmax` (1/s).
    #[must_use]
    pub fn observer_decay_rate(&self) -> T {
        convert(self.lp.blocks()[1].rate())
    }

    /// Uniform bounds from rest for every disturbance of `class`: upper
    /// bounds, never below the true peak-to-peak gains.
    ///
    /// # Errors
    /// A negative or non-finite class constant, or a non-positive dwell; a
    /// bound that overflows (a dwell so short that the jumps' effect has no
    /// finite bound, say) is refused as [`ErrorKind::NonFinite`].
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        class.validate()?;
        let (kp, ki) = self.gains;
        let b = V4::new(0.0, 0.0, 0.0, 1.0);
        let rows = impulse_rows(kp, ki);
        let signals = rows.map(|c| self.lp.signal(&c, &b));
        let n = norms(&self.lp, &signals, class.dwell().map(|tau| (tau, 3)));
        class.bounds(&n, 1.0)
    }

    /// `sup_{t≥0} |c e^{Φt} s₀|` for the quantity `c` from the initial state
    /// `s₀ = [∫e, e, x̃₁, x̃₂]`, an upper bound.
    ///
    /// # Errors
    /// A non-finite initial state, or a peak that overflows.
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> Result<T, Error> {
        let s0 = initial_state(initial)?;
        let (kp, ki) = self.gains;
        let s = self.lp.signal(&quantity.row(kp, ki), &s0).peak_only();
        if !s.finite() {
            return Err(Error::new("initial", ErrorKind::NonFinite));
        }
        round_up(norms(&self.lp, &[s], None)[0].sup)
    }

    /// The `M` of eqs. 24 and 26 for a decay rate `λ`: the smallest `M` with
    /// `|c e^{Φt} s₀| ≤ M e^{−λt}` for all `t ≥ 0` (an upper bound of it).
    ///
    /// # Errors
    /// `rate` negative, non-finite, or not below [`Spectrum::decay_rate`]
    /// (then no finite `M` exists); a non-finite initial state.
    pub fn transient_gain(
        &self,
        quantity: Quantity,
        initial: &Vector4<T>,
        rate: T,
    ) -> Result<T, Error> {
        if !rate.is_finite() {
            return Err(Error::new("rate", ErrorKind::NonFinite));
        }
        let lambda = to_f64(rate);
        let [ctrl, obs] = self.lp.blocks();
        if lambda < 0.0 || lambda >= ctrl.rate().min(obs.rate()) {
            return Err(Error::new("rate", ErrorKind::NotHurwitz));
        }
        let s0 = initial_state(initial)?;
        // e^{λt} e^{Φt} = e^{(Φ + λI)t}: the same machinery on the shifted loop
        let lp = continuous_loop(self.f64s(), lambda)
            .map_err(|_| Error::new("rate", ErrorKind::NotHurwitz))?;
        let (kp, ki) = self.gains;
        let s = lp.signal(&quantity.row(kp, ki), &s0).peak_only();
        if !s.finite() {
            return Err(Error::new("initial", ErrorKind::NonFinite));
        }
        round_up(norms(&lp, &[s], None)[0].sup)
    }

    /// The saturation-compatibility test of eq. 25 made precise (see
    /// [`Compatibility`] for what it guarantees).
    ///
    /// # Errors
    /// Invalid class constants, a non-finite or non-positive input limit,
    /// negative or non-finite initial error bounds, a bound that overflows.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        query.class.validate()?;
        let starts = [
            V4::new(0.0, 1.0, 0.0, 0.0),
            V4::new(0.0, 0.0, 1.0, 0.0),
            V4::new(0.0, 0.0, 0.0, 1.0),
        ];
        let (kp, ki) = self.gains;
        let [x2, e, u] = impulse_rows(kp, ki);
        let b = V4::new(0.0, 0.0, 0.0, 1.0);
        // one pass over the grid: three impulse responses for the bounds,
        // six responses to unit initial errors for the transient
        let signals: [_; 9] = core::array::from_fn(|i| match i {
            0 => self.lp.signal(&x2, &b),
            1 => self.lp.signal(&e, &b),
            2 => self.lp.signal(&u, &b),
            _ => self
                .lp
                .signal(if i < 6 { &u } else { &e }, &starts[(i - 3) % 3])
                .peak_only(),
        });
        let n = norms(&self.lp, &signals, query.class.dwell().map(|tau| (tau, 3)));
        let bounds = [n[0], n[1], n[2]];
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, &bounds, 1.0, effort, error)
    }
}

impl ClosedLoop<f64> {
    /// Certificates of a general loop `ṡ = Φ s` whose `Φ` is block upper
    /// triangular with 2×2 blocks `[[a, c], [0, d]]` (continuous), or of a
    /// sampled loop whose `Φ_d − I` is (sampled): the norms of `cᵢ e^{Φt} s₀ᵢ`
    /// (or `cᵢ Φ_dᵏ s₀ᵢ`) for each pair, dwell windows for the first `n` when
    /// `dwell = Some((τ, n))` (τ in samples for a sampled loop). The entry point
    /// for loops that are not of eq. 22's shape (see the crate README): bring
    /// a general `Φ` to this form by an orthogonal similarity first.
    #[doc(hidden)]
    #[must_use]
    pub fn block_norms<const K: usize>(
        blocks: [Matrix2<f64>; 3],
        sampled: bool,
        pairs: &[(nalgebra::RowVector4<f64>, Vector4<f64>); K],
        dwell: Option<(f64, usize)>,
    ) -> Option<[[f64; 3]; K]> {
        let time = if sampled {
            Time::Sampled
        } else {
            Time::Continuous
        };
        let [a, c, d] = blocks;
        let lp = Loop::new(&a, &c, &d, time)?;
        let signals = pairs.map(|(c, s0)| lp.signal(&c, &s0));
        if !signals.iter().all(|s| s.finite()) {
            return None;
        }
        let n = if sampled {
            sequence_norms(&lp, &signals, dwell.map(|(n, k)| (n as u64, k)))?
        } else {
            norms(&lp, &signals, dwell)
        };
        n.iter()
            .all(Norms::finite)
            .then(|| n.map(|n| [n.l1, n.sup, n.windows]))
    }
}

/// The continuous loop in f64 with `Φ` shifted by `λI`; construction
/// refusals name the parameter whose product overflows.
fn continuous_loop(g: [f64; 5], shift: f64) -> Result<Loop, Error> {
    let [b, kp, ki, l, eta] = g;
    for (name, v) in [
        ("b", 1.0 / b),
        ("kp", kp / b),
        ("kp", (kp / b) * (kp / b)),
        ("ki", ki / b),
        ("l", l * l),
        ("eta", eta / b),
    ] {
        if !v.is_finite() {
            return Err(Error::new(name, ErrorKind::NonFinite));
        }
    }
    let (a1, a2, a3) = matrices(b, kp, ki, l, eta);
    let s = Matrix2::identity() * shift;
    let lp = Loop::new(&(a1 + s), &a2, &(a3 + s), Time::Continuous)
        .ok_or(Error::new("gains", ErrorKind::NonFinite))?;
    // every signal a certificate uses must have finite coefficients
    let rows = impulse_rows(kp, ki);
    let starts = [
        V4::new(0.0, 1.0, 0.0, 0.0),
        V4::new(0.0, 0.0, 1.0, 0.0),
        V4::new(0.0, 0.0, 0.0, 1.0),
        V4::new(1.0, 0.0, 0.0, 0.0),
    ];
    let all = rows
        .iter()
        .chain(&[R4::new(1.0, 0.0, 0.0, 0.0), R4::new(0.0, 0.0, 1.0, 0.0)])
        .all(|c| starts.iter().all(|s0| lp.signal(c, s0).finite()));
    if all {
        Ok(lp)
    } else {
        Err(Error::new("gains", ErrorKind::NonFinite))
    }
}

/// Shared by the continuous and the sampled test: `bounds` the norms of the
/// three impulse responses, `effort` and `error` the peaks of `|u + d|` and
/// `|e|` per unit initial `e`, `x̃₁`, `x̃₂`. All arithmetic in f64, each
/// result rounded the safe way (bounds up, margins down).
fn compatibility<T: RealField + Copy>(
    query: &SaturationQuery<T>,
    bounds: &[Norms; 3],
    rate_scale: f64,
    effort: [f64; 3],
    error: [f64; 3],
) -> Result<Compatibility<T>, Error> {
    let limit = to_f64(positive("input_limit", query.input_limit)?);
    let delta = to_f64(non_negative("initial_error", query.initial_error)?);
    let [x1, x2] = query.initial_estimation_error;
    let (x1, x2) = (
        to_f64(non_negative("initial_estimation_error", x1)?),
        to_f64(non_negative("initial_estimation_error", x2)?),
    );
    let d = match query.disturbance_bound {
        Some(d) => Some(to_f64(non_negative("disturbance_bound", d)?)),
        None => None,
    };
    let class = &query.class;
    let b = [
        class.bound(&bounds[0], rate_scale)?,
        class.bound(&bounds[1], rate_scale)?,
        class.bound(&bounds[2], rate_scale)?,
    ];
    let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
    let observer_part = up(effort[1] * x1 + effort[2] * x2);
    let transient_effort = finite("initial_error", up(effort[0] * delta + observer_part))?;
    let peak_error = finite(
        "initial_error",
        up(b[1] + error[0] * delta + error[1] * x1 + error[2] * x2),
    )?;
    let worst_input = match d {
        Some(d) => Some(finite(
            "disturbance_bound",
            up(d + b[2] + transient_effort),
        )?),
        None => None,
    };
    let margin = worst_input.map(|w| limit - w);
    let max_initial_error = match d {
        Some(d) => {
            let room = (limit - up(d + b[2] + observer_part)) * (1.0 - 8.0 * f64::EPSILON);
            if room > 0.0 {
                Some(if effort[0] > 0.0 {
                    room / up(effort[0])
                } else {
                    room
                })
            } else {
                None
            }
        }
        None => None,
    };
    let opt_down = |x: Option<f64>| x.map(round_down::<T>).transpose();
    let opt_up = |x: Option<f64>| x.map(round_up::<T>).transpose();
    Ok(Compatibility {
        compatible: margin.is_some_and(|m| m > 0.0),
        worst_input: opt_up(worst_input)?,
        margin: opt_down(margin)?,
        max_initial_error: opt_down(max_initial_error)?,
        bounds: Bounds {
            estimation: round_up(b[0])?,
            tracking: round_up(b[1])?,
            effort: round_up(b[2])?,
        },
        transient_effort: round_up(transient_effort)?,
        peak_error: round_up(peak_error)?,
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
/// samples, for the mean disturbance per period. They are computed from
/// `Φ_d − I`, formed directly from the parameters in f64 (so a loop whose
/// modes decay by 1e-9 per sample keeps its digits), in time that does not
/// grow with the length of the slowest mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledLoop<T> {
    phi: Matrix4<T>,
    /// `Φ_d − I` in f64
    delta: M4,
    period: T,
    kp: T,
    ki: T,
}

impl<T: RealField + Copy> SampledLoop<T> {
    /// The sampled loop of input gain `b` (the inertia `J` or mass `m`), PI
    /// gains `kP`, `kI`, period `T` and the observer's discrete gains
    /// `l₁, l₂` (see [`Eso::discrete_gains`](crate::Eso::discrete_gains)).
    /// Stability is reported by [`spectral_radius`](Self::spectral_radius),
    /// and parameters that cannot be certified (not finite, overflowing)
    /// are refused by the certificates, not here.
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
        let [b, kp64, ki64, t, l1, l2] = [b, kp, ki, period, l1, l2].map(to_f64);
        let tb = t / b;
        #[rustfmt::skip]
        let delta = M4::new(
            -t * tb * ki64, t * (1.0 - tb * kp64), 0.0, -t * tb,
            -tb * ki64,     -tb * kp64,            0.0, -tb,
            0.0,            0.0,                   -l1, tb,
            0.0,            0.0,                   -l2, 0.0,
        );
        Self {
            phi,
            delta,
            period,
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

    fn blocks(&self) -> [Matrix2<f64>; 3] {
        let d = &self.delta;
        [
            d.fixed_view::<2, 2>(0, 0).into_owned(),
            d.fixed_view::<2, 2>(0, 2).into_owned(),
            d.fixed_view::<2, 2>(2, 2).into_owned(),
        ]
    }

    fn radius(&self) -> f64 {
        if !self.delta.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        let [a, _, d] = self.blocks();
        let r = |m: &Matrix2<f64>| {
            let b = Block::new(m, Time::Sampled);
            cx::exp(-b.rate())
        };
        r(&a).max(r(&d))
    }

    /// Spectral radius of `Φ_d`, from its two diagonal blocks.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        convert(self.radius())
    }

    /// The loop in f64, or the refusal: unstable, too close to the unit
    /// circle for f64 to index its horizon, or not finite.
    fn lp(&self) -> Result<Loop, Error> {
        let rho = self.radius();
        let unstable = Error::new(
            "gains",
            ErrorKind::UnstableDiscretization {
                spectral_radius: rho,
            },
        );
        if !rho.is_finite() {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        if rho.is_nan() || rho >= 1.0 {
            return Err(unstable);
        }
        let [a, c, d] = self.blocks();
        Loop::new(&a, &c, &d, Time::Sampled).ok_or(unstable)
    }

    fn gains(&self) -> (f64, f64) {
        (to_f64(self.kp), to_f64(self.ki))
    }

    /// Norms of the signals, refused when a coefficient overflows or the
    /// horizon does not fit.
    fn sequence<const K: usize>(
        &self,
        lp: &Loop,
        pairs: &[(R4, V4); K],
        window: Option<(u64, usize)>,
        full: usize,
    ) -> Result<[Norms; K], Error> {
        let mut i = 0;
        let signals = pairs.map(|(c, s0)| {
            i += 1;
            let s = lp.signal(&c, &s0);
            if i > full {
                s.peak_only()
            } else {
                s
            }
        });
        if !signals.iter().all(|s| s.finite()) {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        sequence_norms(lp, &signals, window).ok_or(Error::new(
            "gains",
            ErrorKind::UnstableDiscretization {
                spectral_radius: self.radius(),
            },
        ))
    }

    /// Bounds at the samples from rest (`d` zero before the first sample),
    /// for every disturbance of `class`: upper bounds.
    ///
    /// # Errors
    /// Invalid class constants; a dwell not longer than one period; an
    /// unstable loop, or one whose slowest mode is within about 1e-14 per
    /// sample of the unit circle ([`ErrorKind::UnstableDiscretization`]); a
    /// bound that overflows ([`ErrorKind::NonFinite`]).
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        let window = self.window(class)?;
        let lp = self.lp()?;
        let (kp, ki) = self.gains();
        let e4 = V4::new(0.0, 0.0, 0.0, 1.0);
        let pairs = impulse_rows(kp, ki).map(|c| (c, e4));
        let n = self.sequence(&lp, &pairs, window.map(|n| (n, 3)), 3)?;
        class.bounds(&n, to_f64(self.period))
    }

    /// Validates the class; the dwell in samples (`N`).
    fn window(&self, class: &DisturbanceClass<T>) -> Result<Option<u64>, Error> {
        class.validate()?;
        match class.dwell() {
            Some(dwell) => {
                // jumps ≥ dwell apart fall at least ⌈dwell/T⌉ − 1 samples apart
                let n = cx::ceil(dwell / to_f64(self.period)) - 1.0;
                if n.is_nan() || n < 1.0 {
                    return Err(Error::new("dwell", ErrorKind::NonPositive));
                }
                // beyond the horizon every window holds one sample at most
                Ok(Some(n.min(1e15) as u64))
            }
            None => Ok(None),
        }
    }

    /// `maxₖ |c Φ_dᵏ s₀|`, an upper bound.
    ///
    /// # Errors
    /// An unstable loop, a non-finite initial state, a peak that overflows.
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> Result<T, Error> {
        let lp = self.lp()?;
        let s0 = initial_state(initial)?;
        let (kp, ki) = self.gains();
        let n = self.sequence(&lp, &[(quantity.row(kp, ki), s0)], None, 0)?;
        round_up(n[0].sup)
    }

    /// The compatibility test for the sampled loop: as
    /// [`ClosedLoop::compatibility`], at the samples, with the initial
    /// integral equal to `T·e(0)` (the integral includes the current error).
    ///
    /// # Errors
    /// As [`ClosedLoop::compatibility`], and an unstable loop.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        let window = self.window(&query.class)?;
        let lp = self.lp()?;
        let t = to_f64(self.period);
        let starts = [
            V4::new(0.0, 0.0, 0.0, 1.0),
            V4::new(t, 1.0, 0.0, 0.0),
            V4::new(0.0, 0.0, 1.0, 0.0),
            V4::new(0.0, 0.0, 0.0, 1.0),
        ];
        let (kp, ki) = self.gains();
        let [x2, e, u] = impulse_rows(kp, ki);
        // one pass: the impulse responses, then |u + d| and |e| from each
        // unit initial error
        let pairs = [
            (x2, starts[0]),
            (e, starts[0]),
            (u, starts[0]),
            (u, starts[1]),
            (u, starts[2]),
            (u, starts[3]),
            (e, starts[1]),
            (e, starts[2]),
            (e, starts[3]),
        ];
        let n = self.sequence(&lp, &pairs, window.map(|n| (n, 3)), 3)?;
        let bounds = [n[0], n[1], n[2]];
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, &bounds, t, effort, error)
    }
}
