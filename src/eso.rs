//! The linear extended state observer of eq. 17.

use nalgebra::{convert, Matrix2, RealField, Vector2};

use crate::error::{positive, Error, ErrorKind};
use crate::math::{spectral_radius, to_f64, zoh};

/// How the continuous observer of eq. 17 is turned into a recursion at the
/// sample period `T`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Discretization {
    /// `x̂ₖ₊₁ = x̂ₖ + T·f(x̂ₖ, yₖ, uₖ)`: what the paper ran on its robot and in
    /// its Unity simulation. Unstable once the observer gains times `T` are
    /// too large; construction refuses such gains.
    ForwardEuler,
    /// Exact solution of eq. 17 over one period with `y` and `u` held
    /// (zero-order hold). Stable at every period for which the continuous
    /// observer is, because its eigenvalues are `e^{λT}`.
    #[default]
    ZeroOrderHold,
}

/// Observer gains `l` and `η` of eq. 17.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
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

/// Plain-data configuration of one [`Eso`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EsoConfig<T> {
    /// Input gain `b` of the channel `ẏ = (u + d)/b`: the yaw inertia `J`
    /// (kg·m²) for the angular channel, the mass `m` (kg) for the linear one.
    pub b: T,
    /// Observer gains.
    pub gains: ObserverGains<T>,
    /// Sample period `T` (s).
    pub period: T,
    /// Discretization of eq. 17 at `period`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub discretization: Discretization,
}

impl<T: RealField + Copy> EsoConfig<T> {
    /// Resolves the gains to `(l, η)`, validating `b` and the gains.
    ///
    /// # Errors
    /// Non-finite or non-positive `b`, `omega_o`, `l` or `eta`. A negative or
    /// zero `l` or `eta` makes the continuous observer unstable and is
    /// reported as [`ErrorKind::NotHurwitz`].
    pub fn resolved_gains(&self) -> Result<(T, T), Error> {
        let b = positive("b", self.b)?;
        match self.gains {
            ObserverGains::Bandwidth { omega_o } => {
                let w = positive("omega_o", omega_o)?;
                Ok((convert::<f64, T>(2.0) * w, b * w * w))
            }
            ObserverGains::Explicit { l, eta } => {
                // s² + l s + η/b is Hurwitz iff both coefficients are positive
                let hurwitz = |name, x: T| match positive(name, x) {
                    Err(e) if e.kind == ErrorKind::NonPositive => {
                        Err(Error::new(name, ErrorKind::NotHurwitz))
                    }
                    r => r,
                };
                Ok((hurwitz("l", l)?, hurwitz("eta", eta)?))
            }
        }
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
///     b: 0.2, // yaw inertia J, kg·m²
///     gains: ObserverGains::Bandwidth { omega_o: 35.67 },
///     period: 0.01,
///     discretization: Discretization::ZeroOrderHold,
/// };
/// let mut eso = Eso::new(&config)?;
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
    /// `x̂ₖ₊₁ = ad x̂ₖ + bu uₖ + by yₖ`
    ad: Matrix2<T>,
    bu: Vector2<T>,
    by: Vector2<T>,
    x: Vector2<T>,
}

impl<T: RealField + Copy> Eso<T> {
    /// Validates `config` and builds the observer at rest (`x̂ = 0`).
    ///
    /// # Errors
    /// Those of [`EsoConfig::resolved_gains`]; a non-finite or non-positive
    /// `period`; [`ErrorKind::UnstableDiscretization`] (parameter `gains`)
    /// when the recursion at `period` has spectral radius ≥ 1, which happens
    /// for forward Euler once `l·T` or `η T²/b` is too large.
    pub fn new(config: &EsoConfig<T>) -> Result<Self, Error> {
        let (l, eta) = config.resolved_gains()?;
        let period = positive("period", config.period)?;
        let b = config.b;
        let a = error_matrix(b, l, eta);
        let (ad, gamma) = match config.discretization {
            Discretization::ForwardEuler => (
                Matrix2::identity() + a * period,
                Matrix2::identity() * period,
            ),
            Discretization::ZeroOrderHold => zoh(&a, period)
                .ok_or(Error::new("gains", ErrorKind::NonFinite))?,
        };
        let bu = gamma * Vector2::new(T::one() / b, T::zero());
        let by = gamma * Vector2::new(l, eta);
        let finite = ad.iter().chain(bu.iter()).chain(by.iter()).all(|x| x.is_finite());
        if !finite {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        let rho = spectral_radius(&ad);
        if rho >= T::one() {
            return Err(Error::new(
                "gains",
                ErrorKind::UnstableDiscretization {
                    spectral_radius: to_f64(rho),
                },
            ));
        }
        Ok(Self {
            b,
            l,
            eta,
            period,
            discretization: config.discretization,
            ad,
            bu,
            by,
            x: Vector2::zeros(),
        })
    }

    /// Advances the estimate by one period with the measured output `y` and
    /// the applied input `u` of this sample. Non-finite arguments, or a
    /// result that would not be finite, leave the estimate unchanged and
    /// return `false`.
    pub fn update(&mut self, y: T, u: T) -> bool {
        if !(y.is_finite() && u.is_finite()) {
            return false;
        }
        let next = self.ad * self.x + self.bu * u + self.by * y;
        if next.iter().all(|x| x.is_finite()) {
            self.x = next;
            true
        } else {
            false
        }
    }

    /// Sets the estimate: output `y` and disturbance `d` (input units).
    /// Non-finite arguments are refused (`false`) and change nothing.
    pub fn reset(&mut self, y: T, d: T) -> bool {
        if y.is_finite() && d.is_finite() {
            self.x = Vector2::new(y, d);
            true
        } else {
            false
        }
    }

    /// Estimated output `x̂₁` (rad/s or m/s).
    #[must_use]
    pub fn output(&self) -> T {
        self.x[0]
    }

    /// Estimated total disturbance `x̂₂` in input units (N·m or N).
    #[must_use]
    pub fn disturbance(&self) -> T {
        self.x[1]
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

    /// Input gain `b` (`J` or `m`).
    #[must_use]
    pub fn b(&self) -> T {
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

    /// Discrete transition matrix of the recursion (also the matrix of its
    /// estimation-error dynamics).
    #[must_use]
    pub fn transition(&self) -> Matrix2<T> {
        self.ad
    }

    /// Spectral radius of [`transition`](Self::transition); below one by
    /// construction.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        spectral_radius(&self.ad)
    }
}

fn error_matrix<T: RealField + Copy>(b: T, l: T, eta: T) -> Matrix2<T> {
    Matrix2::new(-l, T::one() / b, -eta, T::zero())
}
