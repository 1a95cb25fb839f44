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
//!
//! The module is split by concept: [`continuous`] holds the loop of eqs.
//! 22-23 ([`ClosedLoop`]), [`sampled`] the loop as it runs ([`SampledLoop`]),
//! [`compatibility`] the saturation tests of one channel, [`tracks`] the
//! controller-level test of both channels through the tracks, [`mass`] the
//! stability over a range of true inertia and [`noise`] the gains from
//! measurement noise.

use nalgebra::{
    convert, Complex, Const, DefaultAllocator, DimDiff, DimSub, Matrix2, Matrix4, RealField,
    SMatrix, SVector, Schur, Vector4, U1,
};

use crate::error::{non_negative, positive, stabilizing, Error, ErrorKind};
use crate::math::to_f64;
pub use crate::model::disturbance::DisturbanceClass;
use modal::{
    cx, norms, sequence_norms, spent_norms, upper_block, Block, Loop, Norms, Time, M4, R4, V4,
};

mod actuated;
mod compatibility;
mod continuous;
mod margins;
mod mass;
pub(crate) mod modal;
mod noise;
mod range;
mod sampled;
mod stochastic;
mod tracks;

pub use actuated::ActuatedLoop;
use compatibility::compatibility;
pub use compatibility::{Compatibility, SaturationQuery};
pub use continuous::ClosedLoop;
pub use margins::{DelayMargin, DiskMargin, GainMargin, Margins, PhaseMargin, VelocityMargins};
pub use mass::{InertiaMargin, InertiaMargins};
pub use noise::NoiseGains;
pub(crate) use range::range_verdict;
pub use range::InertiaRange;
pub use sampled::SampledLoop;
pub use stochastic::Stochastic;
pub use tracks::{Load, TrackCompatibility};

impl<T: RealField + Copy> crate::control::adrc::AdrcConfig<T> {
    /// The loops of the ideal actuator (`sampled_loop`, `closed_loop`): a
    /// declared delay or lag makes a loop of higher order, which they
    /// refuse rather than describe the ideal loop in its place.
    pub(crate) fn modelled(&self) -> Result<(), Error> {
        if self.actuator.is_ideal() {
            Ok(())
        } else {
            Err(Error::new(
                "actuator",
                ErrorKind::Unmodelled {
                    reason: "this certificate models the loop without actuator delay or lag; \
                             `actuated_loop` certifies the loop with its declared actuator",
                },
            ))
        }
    }
}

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

impl<T: RealField + Copy> DisturbanceClass<T> {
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
/// initial errors (lower bounds): the type's largest value for an `x`
/// beyond its range.
pub(crate) fn round_down<T: RealField + Copy>(x: f64) -> Result<T, Error> {
    let x = finite("bound", x)?;
    let mut r: T = convert(x);
    if !r.is_finite() && x > 0.0 {
        r = T::max_value().unwrap_or(r);
    }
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
