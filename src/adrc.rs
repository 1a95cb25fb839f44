//! One ADRC channel: observer, disturbance cancellation and PI (eqs. 17-21).

use nalgebra::RealField;

use crate::channel::{Channel, ChannelConfig, ChannelOutput};
use crate::analysis::{ClosedLoop, SampledLoop};
use crate::error::Error;
use crate::eso::{Eso, EsoConfig};
use crate::pi::{finite_pair, Pi, PiConfig, PiGains};

/// Plain-data configuration of one [`Adrc`] channel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AdrcConfig<T> {
    /// The observer, which also carries the channel's `b` and period.
    pub eso: EsoConfig<T>,
    /// PI gains of the feedback part.
    pub gains: PiGains<T>,
    /// Symmetric bound on the channel's command (N·m or N). In a
    /// [`VelocityController`](crate::VelocityController) the mixer's own
    /// limits (eqs. 13-14) apply on top of it.
    pub output_limit: T,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The PI part as a stand-alone configuration (same `b`, period, bound).
    #[must_use]
    pub fn pi(&self) -> PiConfig<T> {
        PiConfig {
            b: self.eso.b,
            gains: self.gains,
            period: self.eso.period,
            output_limit: self.output_limit,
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
/// The integral uses conditional integration (see [`Pi`]).
///
/// # Example
/// ```
/// use adrc::{Adrc, AdrcConfig, Channel, Discretization, EsoConfig, ObserverGains, PiGains};
///
/// // the paper's angular channel at 100 Hz (Section 5)
/// let mut channel = Adrc::new(&AdrcConfig {
///     eso: EsoConfig {
///         b: 0.2,
///         gains: ObserverGains::Explicit { l: 71.34, eta: 254.47 },
///         period: 0.01,
///         discretization: Discretization::ForwardEuler,
///     },
///     gains: PiGains::Explicit { kp: 0.85, ki: 0.1 },
///     output_limit: 24.17,
/// })?;
/// let out = channel.step(0.5, 0.0);
/// assert!(out.output > 0.0 && !out.faults.any());
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adrc<T> {
    eso: Eso<T>,
    pi: Pi<T>,
}

impl<T: RealField + Copy> Adrc<T> {
    /// Validates `config` and builds the channel at rest.
    ///
    /// # Errors
    /// Those of [`Eso::new`] and [`Pi::new`].
    pub fn new(config: &AdrcConfig<T>) -> Result<Self, Error> {
        Ok(Self {
            eso: Eso::new(&config.eso)?,
            pi: Pi::new(&config.pi())?,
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
    fn propose(&self, reference: T, measurement: T) -> ChannelOutput<T> {
        let d = self.eso.disturbance();
        self.pi.propose_with(reference, measurement, -d, d)
    }

    fn commit(&mut self, proposal: &mut ChannelOutput<T>, applied: T) {
        if let Some(applied) = self.pi.commit_with(proposal, applied) {
            // both arguments are finite here; an update refused for
            // overflow keeps the previous estimate, which is what we want
            let _ = self.eso.update(proposal.measurement, applied);
        }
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
    fn reset(&mut self, measurement: T, applied: T) -> Result<(), Error> {
        finite_pair(measurement, applied)?;
        self.eso.reset(measurement, -applied);
        self.pi.reset_to(T::zero(), applied);
        Ok(())
    }
}

impl<T: RealField + Copy> ChannelConfig<T> for AdrcConfig<T> {
    type Channel = Adrc<T>;

    fn build(&self) -> Result<Adrc<T>, Error> {
        Adrc::new(self)
    }
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The continuous closed loop (eqs. 22-23) of this channel's gains.
    ///
    /// # Errors
    /// Those of the gains' resolution and of [`ClosedLoop::new`].
    pub fn closed_loop(&self) -> Result<ClosedLoop<T>, Error> {
        let (l, eta) = self.eso.resolved_gains()?;
        let (kp, ki) = self.gains.resolve(self.eso.b)?;
        ClosedLoop::new(self.eso.b, kp, ki, l, eta)
    }

    /// The loop as implemented at this channel's period and discretization.
    /// Its stability is reported by [`SampledLoop::spectral_radius`], not
    /// refused here.
    ///
    /// # Errors
    /// Those of [`Eso::new`] (an unstable observer recursion is refused
    /// there) and of the gains' resolution.
    pub fn sampled_loop(&self) -> Result<SampledLoop<T>, Error> {
        let eso = Eso::new(&self.eso)?;
        let (kp, ki) = self.gains.resolve(self.eso.b)?;
        let (l1, l2) = eso.discrete_gains();
        Ok(SampledLoop::new(self.eso.b, kp, ki, self.eso.period, l1, l2))
    }
}
