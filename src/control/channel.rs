//! What one scalar velocity loop looks like to the composed controller.

use crate::error::Error;

/// Which measurements a channel believes; a measurement outside them is a
/// fault, flagged ([`Faults::implausible`]) and held like a NaN.
///
/// A measurement is believed when `|y| ≤ max_abs` and it lies within a
/// window of the last believed one: `max_step` after a believed sample, one
/// more `max_step` for every sample refused since. A real motion moves at
/// most `max_step` per sample, so it is never locked out, while a spike is
/// refused for as long as it stands out.
///
/// A channel starts from what it was told: at rest when built, at the
/// measurement given to a reset. So the first sample is judged from there
/// too, and garbage on it is refused rather than taken as the speed that
/// later samples are judged from (a robot already moving when the
/// controller is built is caught up with at `max_step` per sample; reset
/// the controller to start from its speed). A garbage sample that lands
/// within the window is believed for that sample; clean data is then
/// believed again within two samples.
///
/// A sensor that keeps lying (dead, stuck, in the wrong unit) is refused
/// sample after sample: the controller's fault timeout then stops the
/// robot rather than hold its torque, see
/// [`ConditioningConfig::fault_timeout`](crate::ConditioningConfig::fault_timeout).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Plausibility<T> {
    /// Largest change of the measurement from one sample to the next (rad/s
    /// or m/s). Default: what four times the channel's full input can do in
    /// one period, `4·output_limit·T/inertia` (the motors plus a
    /// disturbance three times as strong), and at least `10⁻⁶`; none for a
    /// channel without a bound.
    #[cfg_attr(feature = "serde", serde(default))]
    pub max_step: Option<T>,
    /// Largest `|measurement|` (rad/s or m/s); default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub max_abs: Option<T>,
}

impl<T> Default for Plausibility<T> {
    fn default() -> Self {
        Self {
            max_step: None,
            max_abs: None,
        }
    }
}

/// Run-time problems seen in one sample of one channel.
///
/// Whenever any flag is set the channel's state (observer, integral) was left
/// as it was, and its output is the last input that was applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Faults {
    /// The reference was NaN or infinite.
    pub reference: bool,
    /// The measurement was NaN or infinite.
    pub measurement: bool,
    /// The measurement was finite but implausible (see [`Plausibility`]).
    pub implausible: bool,
    /// Finite inputs produced a non-finite command (overflow).
    pub numeric: bool,
}

impl Faults {
    /// True when any flag is set.
    #[must_use]
    #[inline]
    pub fn any(&self) -> bool {
        self.reference || self.measurement || self.implausible || self.numeric
    }
}

/// Every term of one channel's sample, for logging and tuning.
///
/// Units are the channel's: input units N·m (angular) or N (linear), output
/// units rad/s or m/s.
///
/// # Faulted samples
/// When [`faults`](Self::faults) has a flag set, `reference` and
/// `measurement` are what arrived (possibly NaN), `error` is their
/// difference, `integral_state` and `disturbance` are the held state, and
/// `output` and `applied` the held input. The terms that were not computed,
/// `proportional`, `integral` and `command`, are NaN, so a log can never
/// mistake the sample for a real one at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ChannelOutput<T> {
    /// Reference `r` of this sample (after any conditioning).
    pub reference: T,
    /// Measured output `y` of this sample.
    pub measurement: T,
    /// Tracking error `e = reference − y` (eqs. 19, 21).
    pub error: T,
    /// Proportional term `kP·e`.
    pub proportional: T,
    /// Integral term `kI·∫e`.
    pub integral: T,
    /// The integral `∫e` (output units × s) this sample's integral term used.
    pub integral_state: T,
    /// Disturbance estimate `x̂₂` that was cancelled (zero for a law without
    /// an observer).
    pub disturbance: T,
    /// Unbounded command `−x̂₂ + kP·e + kI·∫e` (eqs. 18, 20).
    pub command: T,
    /// Command after the channel's symmetric bound.
    pub output: T,
    /// Input that actually acted (after the mixer), as committed.
    pub applied: T,
    /// `applied` differs from `command`: a bound was active.
    pub saturated: bool,
    /// Run-time faults of this sample.
    pub faults: Faults,
}

impl<T: nalgebra::RealField + Copy> ChannelOutput<T> {
    /// The output of a faulted sample: what arrived, the held state and
    /// input `last`, NaN for the terms not computed.
    pub(crate) fn hold(
        reference: T,
        measurement: T,
        held: (T, T),
        last: T,
        faults: Faults,
    ) -> Self {
        // RealField has no NaN constant; 0/0 is one
        #[allow(clippy::eq_op)]
        let nan = T::zero() / T::zero();
        Self {
            reference,
            measurement,
            error: reference - measurement,
            proportional: nan,
            integral: nan,
            integral_state: held.0,
            disturbance: held.1,
            command: nan,
            output: last,
            applied: last,
            saturated: false,
            faults,
        }
    }
}

/// One scalar velocity loop run in two phases, so that a mixer can sit
/// between the command and the input that really acts.
///
/// 1. [`propose`](Self::propose) computes this sample's command without
///    changing state;
/// 2. the caller applies it (through a [`TrackMixer`](crate::TrackMixer),
///    say) and passes the applied value to [`commit`](Self::commit), which
///    advances the state with it.
///
/// [`step`](Self::step) does both for a channel used alone, with its own
/// bound as the only limit.
pub trait Channel<T: nalgebra::RealField + Copy> {
    /// Command for this sample; changes nothing.
    fn propose(&self, reference: T, measurement: T) -> ChannelOutput<T>;

    /// Advances the state with the input that was applied after `proposal`.
    /// A faulted proposal changes nothing; a non-finite `applied` is replaced
    /// by the proposal's bounded output.
    fn commit(&mut self, proposal: &mut ChannelOutput<T>, applied: T);

    /// The input that really acted over the period since the last
    /// [`commit`](Self::commit), as the actuator reports it (input units):
    /// a channel with an observer replaces the input its last update took
    /// as acting by it, exactly as if it had been committed, and its next
    /// commit counts the shortfall as saturation (holding the integral when
    /// it pushes the way of the error, the conditional integration of a
    /// saturated input). Once per
    /// sample: calling it again before the next commit changes nothing.
    /// `false` when nothing was corrected: a channel without an observer
    /// (the default), a non-finite `acting`, a last sample that did not
    /// update the observer (a fault, a reset), or a repeated call.
    fn correct_applied(&mut self, acting: T) -> bool {
        let _ = acting;
        false
    }

    /// Sample period `T` (s) the channel was built for.
    fn period(&self) -> T;

    /// Symmetric bound on the channel's output (input units).
    fn output_limit(&self) -> T;

    /// Bumpless start from a measured output and the input acting now (for
    /// a switch from manual to automatic control).
    ///
    /// # Errors
    /// A non-finite argument, or `applied` beyond the channel's bound
    /// ([`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange)); nothing is
    /// changed then.
    fn reset(&mut self, measurement: T, applied: T) -> Result<(), Error>;

    /// The plant's inertia changed (a payload was loaded, a weighing cell
    /// says so): rebuilds what depends on it (bandwidth gains, the sampled
    /// observer, the plausibility default) at the same period and bound,
    /// keeps the state, and shifts the integral so that the next command
    /// does not jump at the last error.
    ///
    /// # Errors
    /// Those of building the channel with the new inertia; nothing is
    /// changed then.
    fn set_inertia(&mut self, inertia: T) -> Result<(), Error>;

    /// The inertia the channel is built for (`J` or `m`).
    fn inertia(&self) -> T;

    /// One sample of the channel alone: propose, apply the bounded output,
    /// commit.
    fn step(&mut self, reference: T, measurement: T) -> ChannelOutput<T> {
        let mut out = self.propose(reference, measurement);
        let applied = out.output;
        self.commit(&mut out, applied);
        out
    }
}

/// A configuration that validates and builds into a [`Channel`].
pub trait ChannelConfig<T: nalgebra::RealField + Copy> {
    /// The runtime channel.
    type Channel: Channel<T>;

    /// Validates and builds for the sample period `period` (s), inside a
    /// controller whose mixer bounds this channel's input by `limit`: the
    /// default bound, and one a configured bound may not exceed.
    ///
    /// # Errors
    /// See the implementing configuration.
    fn build(&self, period: T, limit: T) -> Result<Self::Channel, Error>;

    /// The channel's inertia (`J` or `m`).
    fn inertia(&self) -> T;
}
