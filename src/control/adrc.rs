//! One ADRC channel: observer, disturbance cancellation and PI (eqs. 17-21).

use nalgebra::{convert, RealField};

use crate::control::actuator::{Actuator, DelayLine};
use crate::control::channel::{Channel, ChannelConfig, ChannelOutput, Plausibility};
use crate::control::eso::{Discretization, Eso, EsoConfig, ObserverGains};
use crate::control::pi::{Pi, PiConfig, PiGains};
use crate::error::Error;

/// Plain-data configuration of one [`Adrc`] channel. The sample period is
/// given to [`Adrc::new`] (in a
/// [`VelocityController`](crate::VelocityController) it is the controller's
/// one period).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct AdrcConfig<T> {
    /// Inertia of the channel `inertia·ẏ = u + d`: the mass `m` (kg) of the
    /// linear channel, the yaw moment of inertia `J` (kg·m²) of the angular
    /// one (the paper's `b`). Peers that take `b₀ = 1/m` (ladrc-no-std,
    /// pyadrc, MATLAB's ADRC block) map as `inertia = 1/b₀`.
    pub inertia: T,
    /// Gains of the PI feedback part (eqs. 18, 20).
    pub controller: PiGains<T>,
    /// Gains of the extended state observer (eq. 17).
    pub observer: ObserverGains<T>,
    /// How the observer is sampled; default
    /// [`Discretization::ZeroOrderHold`].
    #[cfg_attr(feature = "serde", serde(default))]
    pub discretization: Discretization,
    /// Symmetric bound on the channel's command (N·m or N). `None` (the
    /// default): in a [`VelocityController`](crate::VelocityController) the
    /// mixer's limit for this channel (`τ̄max` or `F_max`, eqs. 13-14), and a
    /// configured bound above it is refused; for a channel used alone, no
    /// bound.
    #[cfg_attr(feature = "serde", serde(default))]
    pub output_limit: Option<T>,
    /// Which measurements to believe; default derived from the bound (see
    /// [`Plausibility`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub plausibility: Plausibility<T>,
    /// The delay and lag between the channel's command and the robot, when
    /// known: the observer is then fed the input acting on the plant, not
    /// the one just computed. Default: the ideal actuator of the paper's
    /// model. The certificates model only that one, and refuse another.
    #[cfg_attr(feature = "serde", serde(default))]
    pub actuator: Actuator<T>,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The observer part as a stand-alone configuration.
    #[must_use]
    pub fn eso(&self) -> EsoConfig<T> {
        EsoConfig {
            inertia: self.inertia,
            observer: self.observer,
            discretization: self.discretization,
        }
    }

    /// The PI part as a stand-alone configuration (same inertia and bound).
    #[must_use]
    pub fn pi(&self) -> PiConfig<T> {
        PiConfig {
            inertia: self.inertia,
            controller: self.controller,
            output_limit: self.output_limit,
            plausibility: self.plausibility,
        }
    }
}

/// One channel of the paper's controller: `u = −x̂₂ + kP·e + kI·∫e`
/// (eqs. 18, 20), with `x̂₂` from the [`Eso`] (eq. 17).
///
/// # Feeding the observer the applied input
/// The paper's analysis assumes the actuator never saturates. When it does,
/// an observer fed the *commanded* input sees the plant respond less than
/// the model predicts and books the missing input as disturbance: `x̂₂`
/// drifts away from the true disturbance by the saturation excess, the
/// cancellation asks for even more, and the loop winds up through the
/// observer. [`commit`](Channel::commit) therefore advances the observer with
/// the input that actually acted (after the channel bound and the mixer).
///
/// The integral uses conditional integration (see [`Pi`]), and the
/// disturbance estimate is kept within `|x̂₂| ≤ 4·limit`: a disturbance
/// beyond that cannot be cancelled by any input the channel may give, and
/// the bound keeps a corrupted estimate from winding the loop up. With both
/// bounds and the plausibility check of [`Pi`] in place, no finite
/// measurement sequence can drive the state beyond them.
///
/// # Example
/// ```
/// use adrc::{Adrc, AdrcConfig, Channel, Discretization, ObserverGains, PiGains};
///
/// // the paper's angular channel at 100 Hz (Section 5)
/// let config = AdrcConfig {
///     inertia: 0.2, // J, kg·m²
///     controller: PiGains::Explicit { kp: 0.85, ki: 0.1 },
///     observer: ObserverGains::Explicit { l: 71.34, eta: 254.47 },
///     discretization: Discretization::ForwardEuler,
///     output_limit: Some(24.17), // N·m
///     plausibility: Default::default(),
///     actuator: Default::default(),
/// };
/// let mut channel = Adrc::new(&config, 0.01)?;
/// let out = channel.step(0.5, 0.0);
/// assert!(out.output > 0.0 && !out.faults.any());
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adrc<T> {
    eso: Eso<T>,
    pi: Pi<T>,
    /// bound on `|x̂₂|`: `4·limit`
    disturbance_max: T,
    observer: ObserverGains<T>,
    /// the actuator path the observer is told of
    line: DelayLine<T>,
    /// the observer's last update may still be redone with the input
    /// reported to have acted (false after a sample that did not update
    /// it); the input it took is the PI's last applied one, or the delay
    /// line's last acting one
    correctable: bool,
}

impl<T: RealField + Copy> Adrc<T> {
    /// Validates `config` and builds the channel at rest for the sample
    /// period `period` (s).
    ///
    /// # Errors
    /// Those of [`Eso::new`] and [`Pi::new`].
    pub fn new(config: &AdrcConfig<T>, period: T) -> Result<Self, Error> {
        Self::build(config, period, None)
    }

    fn build(config: &AdrcConfig<T>, period: T, outer: Option<T>) -> Result<Self, Error> {
        let pi = Pi::build(&config.pi(), period, outer)?;
        let huge = T::max_value().unwrap_or(T::one());
        let bound = convert::<f64, T>(4.0) * pi.output_limit();
        Ok(Self {
            pi,
            eso: Eso::new(&config.eso(), period)?,
            disturbance_max: if bound.is_finite() { bound } else { huge },
            observer: config.observer,
            line: DelayLine::new(&config.actuator, period)?,
            correctable: false,
        })
    }

    /// The observer.
    #[must_use]
    pub fn eso(&self) -> &Eso<T> {
        &self.eso
    }

    /// The PI part (gains and integral).
    #[must_use]
    pub fn pi(&self) -> &Pi<T> {
        &self.pi
    }
}

impl<T: RealField + Copy> Channel<T> for Adrc<T> {
    #[inline]
    fn propose(&self, reference: T, measurement: T) -> ChannelOutput<T> {
        let d = self.eso.disturbance();
        self.pi.propose_with(reference, measurement, -d, d)
    }

    // always inlined: the composed controller's step is one function, and
    // the delay line's branch must not push this out of it
    #[inline(always)]
    fn commit(&mut self, proposal: &mut ChannelOutput<T>, applied: T) {
        if let Some(applied) = self.pi.commit_with(proposal, applied) {
            // with a declared delay or lag, the input that acts on the
            // plant over the coming period is an earlier one
            let acting = if self.line.ideal() {
                applied
            } else {
                self.line.acting(applied)
            };
            // both arguments are finite here; an update refused for
            // overflow keeps the previous estimate, which is what we want
            let advanced = self.eso.advance(proposal.measurement, acting);
            self.eso.bound_disturbance(self.disturbance_max);
            self.correctable = advanced;
        } else {
            self.correctable = false;
        }
    }

    /// Replaces the input the observer's last update took as acting by
    /// `acting`, the one the actuator reports (see
    /// [`Channel::correct_applied`]), and tells the integral of the
    /// shortfall; the delay line keeps the model.
    fn correct_applied(&mut self, acting: T) -> bool {
        // within the channel's bound, as a committed input is
        let acting = crate::math::bound(acting, self.pi.output_limit());
        if !(self.correctable && acting.is_finite()) {
            return false;
        }
        let was = if self.line.ideal() {
            self.pi.last()
        } else {
            self.line.last()
        };
        if !self.eso.replace_input(was, acting) {
            return false;
        }
        self.pi.fell_short(was - acting);
        // once per sample: a repeated report changes nothing more
        self.correctable = false;
        true
    }

    fn period(&self) -> T {
        self.eso.period()
    }

    fn output_limit(&self) -> T {
        self.pi.output_limit()
    }

    /// Sets `x̂₁ = measurement`, `x̂₂ = −applied` (the disturbance that keeps
    /// the output steady under `applied`) and `∫e = 0`, so that with a
    /// reference equal to the measurement the first command equals
    /// `applied`.
    /// The observer keeps its estimate `x̂` (the disturbance is in input
    /// units, so it does not depend on the inertia); its gains and, for
    /// bandwidth gains, its `η = inertia·ω_o²` follow the new inertia.
    fn set_inertia(&mut self, inertia: T) -> Result<(), Error> {
        let pi = self.pi.with_inertia(inertia)?;
        let eso_config = EsoConfig {
            inertia,
            observer: self.observer,
            discretization: self.eso.discretization(),
        };
        let mut eso = Eso::new(&eso_config, self.eso.period())?;
        eso.reset(self.eso.output(), self.eso.disturbance());
        (self.pi, self.eso) = (pi, eso);
        // the last update was made with the old inertia
        self.correctable = false;
        Ok(())
    }

    fn inertia(&self) -> T {
        self.eso.inertia()
    }

    fn reset(&mut self, measurement: T, applied: T) -> Result<(), Error> {
        self.pi.check_reset(measurement, applied)?;
        self.eso.reset(measurement, -applied);
        self.pi.reset_to(T::zero(), applied, measurement);
        self.line.fill(applied);
        self.correctable = false;
        Ok(())
    }
}

impl<T: RealField + Copy> ChannelConfig<T> for AdrcConfig<T> {
    type Channel = Adrc<T>;

    fn build(&self, period: T, limit: T) -> Result<Adrc<T>, Error> {
        Adrc::build(self, period, Some(limit))
    }

    fn inertia(&self) -> T {
        self.inertia
    }
}
