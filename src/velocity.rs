//! The composed two-channel velocity controller.

use nalgebra::{convert, RealField};

use crate::adrc::{Adrc, AdrcConfig};
use crate::channel::{Channel, ChannelConfig, ChannelOutput};
use crate::error::{Error, ErrorKind};
use crate::eso::{Discretization, EsoConfig, ObserverGains};
use crate::mixer::{MixOutput, MixerConfig, TrackMixer};
use crate::pi::{finite_pair, PiConfig, PiGains};

/// A pair of body-frame velocities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Velocities<T> {
    /// Linear velocity `v` (m/s).
    pub linear: T,
    /// Angular (yaw) velocity `ω` (rad/s).
    pub angular: T,
}

/// Plain-data configuration of a [`VelocityController`]: one channel
/// configuration per loop ([`AdrcConfig`] or [`PiConfig`]) and the mixer.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VelocityConfig<T, C = AdrcConfig<T>> {
    /// Angular channel: `b = J`, input τ (N·m), output ω (rad/s).
    pub angular: C,
    /// Linear channel: `b = m`, input F (N), output v (m/s).
    pub linear: C,
    /// Track geometry, motor limit and saturation policy.
    pub mixer: MixerConfig<T>,
}

/// The paper's robot (Section 5): `F_max = 83.33 N`, `τ̄max = 24.17 N·m`.
/// The paper does not give the track height; 6 cm is assumed, which only
/// scales the track torques (the channel limits are what the paper gives).
fn paper_mixer<T: RealField + Copy>() -> MixerConfig<T> {
    MixerConfig::from_limits(convert(83.33), convert(24.17), convert(0.06))
}

impl<T: RealField + Copy> VelocityConfig<T, AdrcConfig<T>> {
    /// The ADRC tuning of the paper's experiments (Section 5): `J = 0.2`,
    /// `m = 7.7`, `T = 0.01 s`, angular `kP = 0.85, kI = 0.1, l = 71.34,
    /// η = 254.47`, linear `kP = 30.09, kI = 0.24, l = 71.34, η = 254.47`,
    /// bounded by `τ̄max` and `F_max`, observers discretized by forward Euler
    /// as on the robot.
    #[must_use]
    pub fn paper_experiment() -> Self {
        let channel = |b: f64, kp: f64, ki: f64, limit: f64| AdrcConfig {
            eso: EsoConfig {
                b: convert(b),
                gains: ObserverGains::Explicit {
                    l: convert(71.34),
                    eta: convert(254.47),
                },
                period: convert(0.01),
                discretization: Discretization::ForwardEuler,
            },
            gains: PiGains::Explicit {
                kp: convert(kp),
                ki: convert(ki),
            },
            output_limit: convert(limit),
        };
        Self {
            angular: channel(0.2, 0.85, 0.1, 24.17),
            linear: channel(7.7, 30.09, 0.24, 83.33),
            mixer: paper_mixer(),
        }
    }
}

impl<T: RealField + Copy> VelocityConfig<T, PiConfig<T>> {
    /// The PI baseline of the paper's experiments (Section 5.1): angular
    /// `kP = 12, kI = 6`, linear `kP = 200, kI = 100`, same robot and period
    /// as [`VelocityConfig::paper_experiment`].
    #[must_use]
    pub fn paper_pi_baseline() -> Self {
        let channel = |b: f64, kp: f64, ki: f64, limit: f64| PiConfig {
            b: convert(b),
            gains: PiGains::Explicit {
                kp: convert(kp),
                ki: convert(ki),
            },
            period: convert(0.01),
            output_limit: convert(limit),
        };
        Self {
            angular: channel(0.2, 12.0, 6.0, 24.17),
            linear: channel(7.7, 200.0, 100.0, 83.33),
            mixer: paper_mixer(),
        }
    }
}

/// Everything one [`VelocityController::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ControllerOutput<T> {
    /// Track torques to send, with the force and torque they apply.
    pub tracks: MixOutput<T>,
    /// Angular channel terms: `output` is the commanded τ, `applied` the τ
    /// the tracks deliver.
    pub angular: ChannelOutput<T>,
    /// Linear channel terms: `output` is the commanded F, `applied` the F
    /// the tracks deliver.
    pub linear: ChannelOutput<T>,
}

impl<T> ControllerOutput<T> {
    /// True when either channel reported a fault this sample.
    #[must_use]
    pub fn faulted(&self) -> bool {
        self.angular.faults.any() || self.linear.faults.any()
    }
}

/// Two velocity channels and a [`TrackMixer`]: the paper's motion controller
/// (Fig. 2), run from the user's fixed-rate loop.
///
/// Each [`step`](Self::step) proposes a yaw torque and a force from the two
/// channels, mixes them into track torques (eqs. 10-12), maps the saturated
/// track torques back to the force and torque that really act, and commits
/// those to the channels, so each observer sees the input that acted.
///
/// `L` is [`Adrc`] for the paper's controller or [`Pi`](crate::Pi) for its
/// baseline. The crate is `no_std` without `alloc`, so no step can allocate.
///
/// # Faults
/// A non-finite reference or measurement (or an overflowing command) never
/// enters a channel's state: that channel holds its last applied input, its
/// state is left as it was, and its [`Faults`](crate::Faults) say why. The
/// torques stay finite and within the motor limits, and the channel resumes
/// from its held state when valid data returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityController<T, L = Adrc<T>> {
    angular: L,
    linear: L,
    mixer: TrackMixer<T>,
}

impl<T: RealField + Copy, L: Channel<T>> VelocityController<T, L> {
    /// Validates `config` and builds the controller at rest.
    ///
    /// # Errors
    /// The channels' and mixer's errors (with the channel named), and
    /// [`ErrorKind::Mismatch`] on `period` when the two channels do not run at
    /// the same period.
    pub fn new<C>(config: &VelocityConfig<T, C>) -> Result<Self, Error>
    where
        C: ChannelConfig<T, Channel = L>,
    {
        let angular = config
            .angular
            .build()
            .map_err(|e| e.in_channel("angular"))?;
        let linear = config.linear.build().map_err(|e| e.in_channel("linear"))?;
        let mixer = TrackMixer::new(&config.mixer)?;
        if angular.period() != linear.period() {
            return Err(Error::new("period", ErrorKind::Mismatch));
        }
        Ok(Self {
            angular,
            linear,
            mixer,
        })
    }

    /// One control sample: references `(v_ref, ω_ref)` and measured
    /// `(v, ω)` in, track torques and every term out. Call once per period.
    pub fn step(
        &mut self,
        reference: Velocities<T>,
        measurement: Velocities<T>,
    ) -> ControllerOutput<T> {
        let mut angular = self.angular.propose(reference.angular, measurement.angular);
        let mut linear = self.linear.propose(reference.linear, measurement.linear);
        let tracks = self.mixer.mix(linear.output, angular.output);
        // Unless a track was limited, what acts is exactly what was asked
        // for; passing the round-tripped values instead would let rounding
        // look like saturation to the anti-windup.
        let (force, torque) = if tracks.left_saturated || tracks.right_saturated {
            (tracks.force, tracks.torque)
        } else {
            (linear.output, angular.output)
        };
        self.angular.commit(&mut angular, torque);
        self.linear.commit(&mut linear, force);
        ControllerOutput {
            tracks,
            angular,
            linear,
        }
    }

    /// Bumpless switch from manual control: `measurement` now, and the track
    /// torques the operator's remote is applying. The first step afterwards
    /// sends the same track torques when its references equal `measurement`.
    ///
    /// # Errors
    /// A non-finite argument (nothing is changed then).
    pub fn reset(&mut self, measurement: Velocities<T>, left: T, right: T) -> Result<(), Error> {
        let (force, torque) = self.mixer.applied(left, right);
        // validate everything first so that an error changes nothing
        finite_pair(measurement.angular, torque).map_err(|e| e.in_channel("angular"))?;
        finite_pair(measurement.linear, force).map_err(|e| e.in_channel("linear"))?;
        self.angular.reset(measurement.angular, torque)?;
        self.linear.reset(measurement.linear, force)
    }

    /// The angular channel.
    #[must_use]
    pub fn angular(&self) -> &L {
        &self.angular
    }

    /// The linear channel.
    #[must_use]
    pub fn linear(&self) -> &L {
        &self.linear
    }

    /// The mixer.
    #[must_use]
    pub fn mixer(&self) -> &TrackMixer<T> {
        &self.mixer
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.angular.period()
    }
}
