//! The linear extended state observer of eq. 17.

use nalgebra::{convert, Matrix2, RealField};

use crate::error::{positive, stabilizing, Error, ErrorKind};
use crate::math::{sampled_poles, spectral_radius, to_f64};

/// How the continuous observer of eq. 17 becomes a recursion at the sample
/// period `T`.
///
/// Both variants run the same predictor-form observer of the sampled plant
/// `yₖ₊₁ = yₖ + (T/b)(uₖ + dₖ)` (exact when the input and the disturbance are
/// constant over a sample, as under eq. 27):
///
/// ```text
/// x̂₁ₖ₊₁ = x̂₁ₖ + (T/b)(x̂₂ₖ + uₖ) + l₁ (yₖ − x̂₁ₖ)
/// x̂₂ₖ₊₁ = x̂₂ₖ              + l₂ (yₖ − x̂₁ₖ)
/// ```
///
/// and differ only in the discrete gains `l₁, l₂` they derive from `l, η`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum Discretization {
    /// Forward Euler of eq. 17: `l₁ = l T`, `l₂ = η T`. What the paper ran on
    /// its robot and in its Unity simulation. Unstable once `l T` or
    /// `η T²/b` is too large; construction refuses such gains.
    ForwardEuler,
    /// Zero-order-hold pole mapping: `l₁, l₂` put the eigenvalues of the
    /// discrete error dynamics exactly at `e^{λᵢT}`, the images of the
    /// eigenvalues `λᵢ` of the continuous `A₃`, which is what sampling the
    /// continuous error dynamics exactly gives. Stable at every period for
    /// which the continuous observer is, and equal to Euler to first order in
    /// `T`.
    ///
    /// (Discretizing eq. 17 itself with the measurement held over the period
    /// has the same eigenvalues but treats `y` as constant while the plant
    /// moves, which biases `x̂₂` whenever the acceleration changes; the form
    /// above has no such bias.)
    #[default]
    ZeroOrderHold,
}

/// Observer gains `l` and `η` of eq. 17.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum ObserverGains<T> {
    /// The paper's gains as printed: `l` in 1/s and `η` in input units per
    /// output unit per second (N·m·s⁻¹ per rad/s for the angular channel).
    Explicit {
        /// Output-error gain `l` (1/s).
        l: T,
        /// Disturbance-error gain `η`.
        eta: T,
    },
    /// A double observer pole at `−ω_o` (rad/s): `l = 2ω_o`, `η = b·ω_o²`,
    /// so the characteristic polynomial `s² + l s + η/b` is `(s + ω_o)²`.
    Bandwidth {
        /// Observer bandwidth `ω_o` (rad/s).
        omega_o: T,
    },
}

/// Plain-data configuration of one [`Eso`]. The sample period is given to
/// [`Eso::new`] (in a [`VelocityController`](crate::VelocityController) it is
/// the controller's one period).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct EsoConfig<T> {
    /// Inertia of the channel `inertia·ẏ = u + d`: the mass `m` (kg) of the
    /// linear channel, the yaw moment of inertia `J` (kg·m²) of the angular
    /// one (the paper's `b`). Peers that take `b₀ = 1/m` (ladrc-no-std,
    /// pyadrc, MATLAB's ADRC block) map as `inertia = 1/b₀`.
    pub inertia: T,
    /// Observer gains.
    pub observer: ObserverGains<T>,
    /// Discretization of eq. 17 at the sample period; default
    /// [`Discretization::ZeroOrderHold`].
    #[cfg_attr(feature = "serde", serde(default))]
    pub discretization: Discretization,
}

impl<T: RealField + Copy> EsoConfig<T> {
    /// Resolves the gains to `(l, η)`, validating the inertia and the gains.
    ///
    /// # Errors
    /// Non-finite or non-positive `inertia`, `omega_o`, `l` or `eta`. A
    /// negative or zero `l` or `eta` makes the continuous observer unstable
    /// and is reported as [`ErrorKind::NotHurwitz`].
    pub fn resolved_gains(&self) -> Result<(T, T), Error> {
        let b = crate::error::inertia(self.inertia)?;
        match self.observer {
            ObserverGains::Bandwidth { omega_o } => {
                let w = positive("omega_o", omega_o)?;
                let (l, eta) = (convert::<f64, T>(2.0) * w, b * w * w);
                Ok((stabilizing("omega_o", l)?, stabilizing("omega_o", eta)?))
            }
            ObserverGains::Explicit { l, eta } => {
                // s² + l s + η/b is Hurwitz iff both coefficients are positive
                Ok((stabilizing("l", l)?, stabilizing("eta", eta)?))
            }
        }
    }

    /// Which gain to name, and the bound it must stay below, when forward
    /// Euler at `period` is unstable. With `l₁ = lT` and `g = ηT²/b` the
    /// recursion is stable exactly when `g < l₁ < 2 + g/2` (Jury's test on
    /// `z² − (2 − l₁)z + 1 − l₁ + g`); for bandwidth gains that is
    /// `ω_o T < 2`.
    fn euler_limit(&self, l: T, eta: T, period: T) -> Option<Error> {
        let (t, b) = (to_f64(period), to_f64(self.inertia));
        let (l, eta) = (to_f64(l), to_f64(eta));
        let (l1, g) = (l * t, eta * t * t / b);
        let (parameter, value, max) = match self.observer {
            ObserverGains::Bandwidth { omega_o } => ("omega_o", to_f64(omega_o), 2.0 / t),
            ObserverGains::Explicit { .. } if l1 >= 2.0 + 0.5 * g => ("l", l, (2.0 + 0.5 * g) / t),
            ObserverGains::Explicit { .. } if g >= l1 => ("eta", eta, l * b / t),
            ObserverGains::Explicit { .. } => return None,
        };
        (value >= max).then_some(Error::new(
            parameter,
            ErrorKind::TooFastForPeriod {
                value,
                max,
                period: t,
            },
        ))
    }
}

/// Linear extended state observer (eq. 17) for `ẏ = (u + d)/b`.
///
/// State `x̂ = [x̂₁, x̂₂]`: `x̂₁` estimates the output `y` (rad/s or m/s) and
/// `x̂₂` the total disturbance `d` in *input units* (N·m or N), so that the
/// control law cancels it by subtracting `x̂₂` (eq. 18):
///
/// ```text
/// x̂₁' = (x̂₂ + u)/b + l (y − x̂₁)
/// x̂₂' = η (y − x̂₁)
/// ```
///
/// The estimation error `x̃ = x − x̂` obeys `x̃' = A₃ x̃ + [0, 1]ᵀ ḋ` with
/// `A₃ = [[−l, 1/b], [−η, 0]]`.
///
/// At the sample period the recursion is the one of [`Discretization`].
///
/// # Update order
/// At sample `k` the caller measures `yₖ`, reads [`disturbance`](Self::disturbance)
/// (`x̂₂ₖ`, built from samples up to `k − 1`) to form its command, applies the
/// input `uₖ`, then calls [`update`](Self::update)`(yₖ, uₖ)` which produces
/// `x̂ₖ₊₁` for the next sample. `uₖ` must be the input that actually acted
/// (after saturation), not the one that was asked for.
///
/// # Example
/// ```
/// use adrc::{Discretization, Eso, EsoConfig, ObserverGains};
///
/// let config = EsoConfig {
///     inertia: 0.2_f64, // yaw inertia J, kg·m²
///     observer: ObserverGains::Bandwidth { omega_o: 35.67 },
///     discretization: Discretization::ZeroOrderHold,
/// };
/// let mut eso = Eso::new(&config, 0.01)?; // 100 Hz
/// // the plant holds still at ω = 0 against a constant 1 N·m disturbance
/// // because the applied torque is −1 N·m
/// for _ in 0..300 {
///     eso.update(0.0, -1.0);
/// }
/// assert!((eso.disturbance() - 1.0).abs() < 1e-6);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eso<T> {
    b: T,
    l: T,
    eta: T,
    period: T,
    discretization: Discretization,
    /// `T/b`
    t_over_b: T,
    /// discrete gains `l₁` (dimensionless) and `l₂` (input units per output unit)
    l1: T,
    l2: T,
    /// how far the output estimate moves per unit the disturbance estimate
    /// is moved by its bound (see [`bound_disturbance`](Self::bound_disturbance))
    bound_shift: T,
    x1: T,
    x2: T,
}

impl<T: RealField + Copy> Eso<T> {
    /// Validates `config` and builds the observer at rest (`x̂ = 0`) for the
    /// sample period `period` (s).
    ///
    /// # Errors
    /// Those of [`EsoConfig::resolved_gains`]; a non-finite or non-positive
    /// `period`; for forward Euler, [`ErrorKind::TooFastForPeriod`] naming
    /// the gain the user set (`omega_o`, `l` or `eta`) and the bound it must
    /// stay below at this period; [`ErrorKind::UnstableDiscretization`]
    /// (parameter `observer`) when rounding alone leaves the recursion
    /// without a spectral radius below one.
    pub fn new(config: &EsoConfig<T>, period: T) -> Result<Self, Error> {
        let (l, eta) = config.resolved_gains()?;
        let period = positive("period", period)?;
        if config.discretization == Discretization::ForwardEuler {
            if let Some(e) = config.euler_limit(l, eta, period) {
                return Err(e);
            }
        }
        let b = config.inertia;
        let t_over_b = period / b;
        let (l1, l2) = match config.discretization {
            Discretization::ForwardEuler => (l * period, eta * period),
            Discretization::ZeroOrderHold => {
                // char. polynomial of [[1 − l₁, T/b], [−l₂, 1]] around z = 1:
                // (z − 1)² + l₁ (z − 1) + l₂ T/b; match it to the sampled poles
                let (p, s) = sampled_poles(&error_matrix(b, l, eta), period);
                (-s, p / t_over_b)
            }
        };
        let eso = Self {
            b,
            l,
            eta,
            period,
            discretization: config.discretization,
            t_over_b,
            l1,
            l2,
            bound_shift: bound_shift(l1, l2, t_over_b),
            x1: T::zero(),
            x2: T::zero(),
        };
        if !(l1.is_finite() && l2.is_finite() && t_over_b.is_finite()) {
            return Err(Error::new("observer", ErrorKind::NonFinite));
        }
        let rho = eso.spectral_radius();
        if rho >= T::one() {
            return Err(Error::new(
                "observer",
                ErrorKind::UnstableDiscretization {
                    spectral_radius: to_f64(rho),
                },
            ));
        }
        Ok(eso)
    }

    /// Advances the estimate by one period with the measured output `y` and
    /// the applied input `u` of this sample. Non-finite arguments, or a
    /// result that would not be finite, leave the estimate unchanged and
    /// return `false`.
    pub fn update(&mut self, y: T, u: T) -> bool {
        if !(y.is_finite() && u.is_finite()) {
            return false;
        }
        self.advance(y, u)
    }

    /// [`update`](Self::update) for arguments the caller knows are finite:
    /// only the result is checked.
    #[inline]
    pub(crate) fn advance(&mut self, y: T, u: T) -> bool {
        let innovation = y - self.x1;
        let x1 = self.x1 + self.t_over_b * (self.x2 + u) + self.l1 * innovation;
        let x2 = self.x2 + self.l2 * innovation;
        // one test for both: a sum of finite values is finite, or huge
        // enough to be refused as well
        if (x1 + x2).is_finite() {
            self.x1 = x1;
            self.x2 = x2;
            true
        } else {
            false
        }
    }

    /// Replaces the input `was` of the last [`advance`](Self::advance) by
    /// `acted`: the recursion is linear in the input, which enters only the
    /// output estimate (by `T/b`), so this is the update that `acted` would
    /// have made. A result that would not be finite changes nothing
    /// (`false`).
    #[inline]
    pub(crate) fn replace_input(&mut self, was: T, acted: T) -> bool {
        let x1 = self.x1 + self.t_over_b * (acted - was);
        if x1.is_finite() {
            self.x1 = x1;
            true
        } else {
            false
        }
    }

    /// Sets the estimate: output `y` and disturbance `d` (input units).
    /// Non-finite arguments are refused (`false`) and change nothing.
    pub fn reset(&mut self, y: T, d: T) -> bool {
        if y.is_finite() && d.is_finite() {
            self.x1 = y;
            self.x2 = d;
            true
        } else {
            false
        }
    }

    /// Keeps `|x̂₂| ≤ limit`, moving `x̂₁` with it so that the estimate
    /// comes no further from any state within the bound (see
    /// `bound_shift`): clipping `x̂₂` alone breaks the loop through which
    /// the disturbance estimate stabilizes the output estimate, and once
    /// `l₁ > 2` (forward Euler at `ω_o T > 1`) `x̂₁` then diverges
    /// (`x̂₁ₖ₊₁ − yₖ₊₁ ≈ (1 − l₁)(x̂₁ₖ − yₖ)`) and never lets go of the bound.
    /// Within the bound `x̂₁` is left bit for bit as it was.
    #[inline]
    pub(crate) fn bound_disturbance(&mut self, limit: T) {
        let x2 = crate::math::bound(self.x2, limit);
        if x2 != self.x2 {
            self.x1 += self.bound_shift * (x2 - self.x2);
            self.x2 = x2;
        }
    }

    /// Estimated output `x̂₁` (rad/s or m/s).
    #[must_use]
    pub fn output(&self) -> T {
        self.x1
    }

    /// Estimated total disturbance `x̂₂` in input units (N·m or N).
    #[must_use]
    pub fn disturbance(&self) -> T {
        self.x2
    }

    /// Output-error gain `l` (1/s), resolved from the configuration.
    #[must_use]
    pub fn l(&self) -> T {
        self.l
    }

    /// Disturbance-error gain `η`, resolved from the configuration.
    #[must_use]
    pub fn eta(&self) -> T {
        self.eta
    }

    /// The channel's inertia (`J` or `m`, the paper's `b`).
    #[must_use]
    pub fn inertia(&self) -> T {
        self.b
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.period
    }

    /// The discretization this observer runs.
    #[must_use]
    pub fn discretization(&self) -> Discretization {
        self.discretization
    }

    /// Continuous error matrix `A₃ = [[−l, 1/b], [−η, 0]]` (eq. 22).
    #[must_use]
    pub fn error_matrix(&self) -> Matrix2<T> {
        error_matrix(self.b, self.l, self.eta)
    }

    /// Discrete gains `(l₁, l₂)` of the recursion (see [`Discretization`]).
    #[must_use]
    pub fn discrete_gains(&self) -> (T, T) {
        (self.l1, self.l2)
    }

    /// Matrix of the discrete estimation-error dynamics,
    /// `x̃ₖ₊₁ = [[1 − l₁, T/b], [−l₂, 1]] x̃ₖ + [0, 1]ᵀ (dₖ₊₁ − dₖ)`.
    #[must_use]
    pub fn transition(&self) -> Matrix2<T> {
        Matrix2::new(T::one() - self.l1, self.t_over_b, -self.l2, T::one())
    }

    /// Spectral radius of [`transition`](Self::transition); below one by
    /// construction.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        spectral_radius(&self.transition())
    }
}

/// The step of `x̂₁` per unit step of `x̂₂` that makes moving `x̂₂` onto a
/// bound the projection onto the bounded set in the norm `‖x̃‖_P` in which
/// the estimation error contracts (`AᵀPA − P = −I` in the coordinates
/// `[x̃₁, x̃₂·T/b]`, with `A` the [`transition`](Eso::transition)
/// `[[a, 1], [−γ, 1]]`, `a = 1 − l₁`, `γ = l₂T/b`): `−P₁₂/P₁₁·T/b`, which
/// solving the three equations gives as
/// `(2 − a² − aγ)/(2 + γ + aγ + γ²)·T/b`. A projection onto a convex set
/// comes no further from any point of it, so a disturbance within the
/// bound is still approached at the observer's own rate. Held on the bound
/// (a disturbance beyond it), `x̂₁ − y` is multiplied by
/// `a + γ·(2 − a² − aγ)/(2 + γ + aγ + γ²)` per sample, within `(−1, 1)`
/// for the stable pairs of gains, so it stays bounded there too.
fn bound_shift<T: RealField + Copy>(l1: T, l2: T, t_over_b: T) -> T {
    let (a, g) = (1.0 - to_f64(l1), to_f64(l2) * to_f64(t_over_b));
    let ratio = (2.0 - a * a - a * g) / (2.0 + g + a * g + g * g);
    convert::<f64, T>(ratio) * t_over_b
}

fn error_matrix<T: RealField + Copy>(b: T, l: T, eta: T) -> Matrix2<T> {
    Matrix2::new(-l, T::one() / b, -eta, T::zero())
}
