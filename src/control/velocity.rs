//! The composed two-channel velocity controller.

use nalgebra::{convert, RealField};

use crate::control::adrc::{Adrc, AdrcConfig};
use crate::control::channel::{Channel, ChannelConfig, ChannelOutput};
use crate::control::conditioning::{stopped, Conditioned, Conditioner, ConditioningConfig};
use crate::control::eso::{Discretization, ObserverGains};
use crate::control::mixer::{MixOutput, MixerConfig, TrackMixer};
use crate::control::pi::{finite_pair, PiConfig, PiGains};
use crate::control::watchdog::{Verdict, Watchdog};
use crate::error::{Error, ErrorKind};
use crate::math::bound;
use crate::math::to_f64;

/// A pair of body-frame velocities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Velocities<T> {
    /// Linear velocity `v` (m/s).
    pub linear: T,
    /// Angular (yaw) velocity `ω` (rad/s).
    pub angular: T,
}

/// Plain-data configuration of a [`VelocityController`]: the one sample
/// period, one channel configuration per loop ([`AdrcConfig`] or
/// [`PiConfig`]), the mixer, and the optional conditioning.
///
/// With the `serde` feature every configuration type refuses unknown fields
/// (a misspelled field is an error naming it), and the fields marked
/// "default" may be left out.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: serde::Serialize, C: serde::Serialize",
            deserialize = "T: serde::Deserialize<'de> + Default + RealField + Copy, \
                           C: serde::Deserialize<'de>"
        )
    )
)]
pub struct VelocityConfig<T, C = AdrcConfig<T>> {
    /// Sample period `T` (s) of both channels: call
    /// [`step`](VelocityController::step) once per period.
    pub period: T,
    /// Angular channel: inertia `J`, input τ (N·m), output ω (rad/s).
    pub angular: C,
    /// Linear channel: inertia `m`, input F (N), output v (m/s).
    pub linear: C,
    /// Track geometry, motor limit and saturation policy.
    pub mixer: MixerConfig<T>,
    /// Reference limits, command and fault timeouts, track slew limit;
    /// default all off but the fault timeout (0.25 s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub conditioning: ConditioningConfig<T>,
}

/// The paper's robot (Section 5): `F_max = 83.33 N`, `τ̄max = 24.17 N·m`.
/// The paper does not give the sprocket diameter; 6 cm is assumed, which only
/// scales the track torques (the channel limits are what the paper gives).
fn paper_mixer<T: RealField + Copy>() -> MixerConfig<T> {
    MixerConfig::from_limits(convert(83.33), convert(24.17), convert(0.06))
}

impl<T: RealField + Copy> VelocityConfig<T, AdrcConfig<T>> {
    /// The ADRC tuning of the paper's experiments (Section 5): `J = 0.2`,
    /// `m = 7.7`, `T = 0.01 s`, angular `kP = 0.85, kI = 0.1, l = 71.34,
    /// η = 254.47`, linear `kP = 30.09, kI = 0.24, l = 71.34, η = 254.47`,
    /// bounded by the mixer's `τ̄max` and `F_max`, observers discretized by
    /// forward Euler as on the robot.
    #[must_use]
    pub fn paper_experiment() -> Self {
        let channel = |inertia: f64, kp: f64, ki: f64| AdrcConfig {
            inertia: convert(inertia),
            controller: PiGains::Explicit {
                kp: convert(kp),
                ki: convert(ki),
            },
            observer: ObserverGains::Explicit {
                l: convert(71.34),
                eta: convert(254.47),
            },
            discretization: Discretization::ForwardEuler,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        };
        Self {
            period: convert(0.01),
            angular: channel(0.2, 0.85, 0.1),
            linear: channel(7.7, 30.09, 0.24),
            mixer: paper_mixer(),
            conditioning: ConditioningConfig::default(),
        }
    }
}

impl<T: RealField + Copy> VelocityConfig<T, PiConfig<T>> {
    /// The PI baseline of the paper's experiments (Section 5.1): angular
    /// `kP = 12, kI = 6`, linear `kP = 200, kI = 100`, same robot and period
    /// as [`VelocityConfig::paper_experiment`].
    #[must_use]
    pub fn paper_pi_baseline() -> Self {
        let channel = |inertia: f64, kp: f64, ki: f64| PiConfig {
            inertia: convert(inertia),
            controller: PiGains::Explicit {
                kp: convert(kp),
                ki: convert(ki),
            },
            output_limit: None,
            plausibility: Default::default(),
        };
        Self {
            period: convert(0.01),
            angular: channel(0.2, 12.0, 6.0),
            linear: channel(7.7, 200.0, 100.0),
            mixer: paper_mixer(),
            conditioning: ConditioningConfig::default(),
        }
    }
}

/// Refuses inertias that describe no tracked robot with this mixer, the
/// slips the ranges alone let through: a mass entered as `1/m` or in grams,
/// a yaw inertia as `1/J` (the mixer refuses track spacing in centimetres).
fn plausible_robot<T: RealField + Copy>(
    mass: T,
    yaw_inertia: T,
    mixer: &TrackMixer<T>,
) -> Result<(), Error> {
    let (m, j) = (to_f64(mass), to_f64(yaw_inertia));
    let f_max = to_f64(mixer.force_limit());
    // the hint names the slip that gives a value on that side
    let implausible = |what, value: f64, min: f64, max: f64, hints: [&'static str; 2]| {
        (!(min..=max).contains(&value)).then_some(ErrorKind::Implausible {
            what,
            value,
            min,
            max,
            hint: if value < min { hints[0] } else { hints[1] },
        })
    };
    // above: 100 g at full force, with no load at all; below: motors that
    // could not climb a slope of 0.3°
    if let Some(kind) = implausible(
        "the acceleration at full force, in m/s²,",
        f_max / m,
        0.05,
        1000.0,
        [
            "`inertia` is the mass m in kg, not grams",
            "`inertia` is the mass m in kg, not b₀ = 1/m",
        ],
    ) {
        return Err(Error::new("inertia", kind).in_channel("linear"));
    }
    // a radius of gyration of more than twice the track spacing would put
    // the robot's mass far outside its tracks; below a tenth of it, the
    // mass would sit in a column at the centre (a box as wide as the
    // tracks has 0.29)
    let d = to_f64(mixer.spacing());
    if let Some(kind) = implausible(
        "the radius of gyration √(J/m), in track spacings,",
        nalgebra::ComplexField::sqrt(j / m) / d,
        0.1,
        2.0,
        ["`inertia` is the yaw inertia J in kg·m², not b₀ = 1/J"; 2],
    ) {
        return Err(Error::new("inertia", kind).in_channel("angular"));
    }
    Ok(())
}

/// Everything one [`VelocityController::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ControllerOutput<T> {
    /// Track torques to send, with the force and torque they apply.
    pub tracks: MixOutput<T>,
    /// Angular channel terms: `reference` is the conditioned ω reference,
    /// `output` the commanded τ, `applied` the τ the tracks deliver.
    pub angular: ChannelOutput<T>,
    /// Linear channel terms: `reference` is the conditioned v reference,
    /// `output` the commanded F, `applied` the F the tracks deliver.
    pub linear: ChannelOutput<T>,
    /// Which conditioning acted (all false when it is off).
    pub conditioning: Conditioned,
}

impl<T> ControllerOutput<T> {
    /// True when either channel reported a fault this sample.
    #[must_use]
    pub fn faulted(&self) -> bool {
        self.angular.faults.any() || self.linear.faults.any()
    }

    /// True while the watchdog stops the robot: a channel's faults outlasted
    /// the fault timeout (see [`VelocityController`]'s *Faults*);
    /// [`conditioning`](Self::conditioning) says which.
    #[must_use]
    pub fn safe_stop(&self) -> bool {
        self.conditioning.linear_stopped || self.conditioning.angular_stopped
    }
}

/// What [`VelocityController::report_applied`] made of the track torques a
/// motor driver reported.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DriverReport<T> {
    /// The force (N) the reported track torques apply, `2(τ_r + τ_l)/d`.
    pub force: T,
    /// The yaw torque (N·m) they apply, `D(τ_r − τ_l)/d`.
    pub torque: T,
    /// The report was refused: a track torque not finite, or beyond twice
    /// the motor limit (a garbled frame, a unit slip). The observers keep
    /// the mixer's model of what acted, as without a report.
    pub refused: bool,
    /// The linear observer took the reported force. False when refused, for
    /// a law without an observer, after a sample that did not update the
    /// observer (a fault, a stop, a reset), and for a second report in one
    /// period: there was nothing to correct.
    pub linear: bool,
    /// The angular observer took the reported torque (see `linear`).
    pub angular: bool,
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
/// # Commands and the timeout
/// [`step`](Self::step) takes a fresh reference every sample. A planner that
/// publishes at its own rate calls [`command`](Self::command) when a new
/// reference arrives and [`update`](Self::update) every sample; with
/// [`ConditioningConfig::command_timeout`] set, a command older than the
/// timeout is replaced by standstill.
///
/// # Faults
/// A non-finite reference or measurement, an implausible measurement (see
/// [`Plausibility`](crate::Plausibility)) or an overflowing command never
/// enters a channel's state: that channel holds its last applied input for
/// the sample, its state is left as it was, and its
/// [`Faults`](crate::Faults) say why. The torques stay finite and within
/// the motor limits, and the channel resumes from its held state when
/// valid data returns.
///
/// Holding is right for a spike, and wrong for a sensor that has failed:
/// once a channel's faults have lasted
/// [`fault_timeout`](ConditioningConfig::fault_timeout) (0.25 s by
/// default), the watchdog brings that channel's input to zero (at the
/// track slew limit when one is set), the other channel brakes the robot
/// to standstill if its own measurements are clean, and every output says
/// [`safe_stop`](ControllerOutput::safe_stop). The channel resumes,
/// bumplessly from its measurement and the input acting, after clean
/// measurements for as long again, its authority growing from zero to its
/// full bound over one more timeout. Isolated spikes never stop the robot;
/// garbage every other sample stops it like a dead sensor. A channel that
/// stops again within eight timeouts of resuming (a sensor in the wrong
/// unit reads clean at rest, and lies as soon as the robot moves) stays
/// stopped until [`reset`](Self::reset). Faults count in streaks that end
/// after a clean quarter of the timeout.
///
/// # Driver feedback
/// The observers are told that the mixer's saturated track torques acted.
/// A motor driver that delivers less (its own current limit, thermal
/// derating) makes them book the shortfall as disturbance, which the
/// cancellation then asks for again, winding up through the observer as an
/// unmodelled saturation would. A driver that reports the torque it really
/// delivered (current-sensed, or its own status) can say so through
/// [`report_applied`](Self::report_applied), between two steps: the
/// observers' last update is redone with what acted. Without a report
/// nothing changes, and a report equal to the track torques sent changes
/// nothing either (bit for bit, with the ideal actuator).
///
/// # Timing
/// The controller is a fixed-period recursion: every call advances it by
/// exactly [`period`](Self::period). A call that comes late (the loop
/// jittered or stalled) sees a plant that moved for longer under the held
/// input; the observer books the difference as disturbance for a sample
/// and corrects it, so jitter acts like a small extra disturbance, not an
/// instability. `tests/conditioning.rs` measures it in closed loop on the
/// crate's plant (a 45 kg robot at 50 Hz, bandwidths 3 and 15 rad/s,
/// tracking slowly varying references): call times jittered by σ = 5 ms
/// raise the largest tracking error by 0.4 % after a 50 N drag step and by
/// 2.5 % while tracking; a 100 ms stall 40 ms into the drag step's
/// transient raises its peak from 0.074 to 0.117 m/s and leaves no trace
/// once the transient has passed. Call it at a steady rate; a loop that can
/// stall for long should [`reset`](Self::reset) it on resuming.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityController<T, L = Adrc<T>> {
    angular: L,
    linear: L,
    mixer: TrackMixer<T>,
    period: T,
    conditioner: Conditioner<T>,
    watchdog: Watchdog,
    /// the last command `(linear, angular)`
    command: (T, T),
    /// the force and torque that acted in the last sample
    applied: (T, T),
}

impl<T: RealField + Copy, L: Channel<T>> VelocityController<T, L> {
    /// Validates `config` and builds the controller at rest.
    ///
    /// # Errors
    /// A non-finite or non-positive `period`, or one outside `[10⁻⁶, 1]` s
    /// (above 1 s: [`ErrorKind::NotSeconds`]); the mixer's errors; an
    /// implausible mass or yaw inertia ([`ErrorKind::Implausible`]); the
    /// channels' errors with the channel named (a channel's `output_limit`
    /// above the mixer's `τ̄max` or `F_max` is
    /// [`ErrorKind::OutOfRange`]); a non-positive conditioning limit.
    pub fn new<C>(config: &VelocityConfig<T, C>) -> Result<Self, Error>
    where
        C: ChannelConfig<T, Channel = L>,
    {
        // a velocity loop runs at 1 Hz or faster (a larger value is most
        // likely a rate in Hz or milliseconds), and no faster than 1 MHz
        let period = crate::error::period(config.period)?;
        let mixer = TrackMixer::new(&config.mixer)?;
        let angular = config
            .angular
            .build(period, mixer.torque_limit())
            .map_err(|e| e.in_channel("angular"))?;
        let linear = config
            .linear
            .build(period, mixer.force_limit())
            .map_err(|e| e.in_channel("linear"))?;
        plausible_robot(config.linear.inertia(), config.angular.inertia(), &mixer)?;
        Ok(Self {
            angular,
            linear,
            mixer,
            period,
            conditioner: Conditioner::new(&config.conditioning, period)?,
            watchdog: Watchdog::new(
                config.conditioning.command_timeout,
                config.conditioning.fault_timeout,
                period,
            )?,
            command: (T::zero(), T::zero()),
            applied: (T::zero(), T::zero()),
        })
    }

    /// One control sample with a fresh reference: [`command`](Self::command)
    /// then [`update`](Self::update). References `(v_ref, ω_ref)` and
    /// measured `(v, ω)` in, track torques and every term out. Call once per
    /// period.
    #[inline]
    pub fn step(
        &mut self,
        reference: Velocities<T>,
        measurement: Velocities<T>,
    ) -> ControllerOutput<T> {
        self.command(reference);
        self.update(measurement)
    }

    /// [`step`](Self::step) for a caller that only sends the track torques
    /// on: the same computation and state, without handing back every term
    /// (inlined, the unused terms cost nothing). Faults still act as in
    /// `step`; only their report is dropped, so use `step` where they are
    /// logged.
    #[inline]
    pub fn step_tracks(
        &mut self,
        reference: Velocities<T>,
        measurement: Velocities<T>,
    ) -> MixOutput<T> {
        self.step(reference, measurement).tracks
    }

    /// Records a new reference (restarting the command timeout). A
    /// non-finite one is flagged by the next [`update`](Self::update).
    #[inline]
    pub fn command(&mut self, reference: Velocities<T>) {
        self.command = (reference.linear, reference.angular);
        self.watchdog.fresh();
    }

    /// One control sample towards the last [`command`](Self::command).
    #[inline]
    pub fn update(&mut self, measurement: Velocities<T>) -> ControllerOutput<T> {
        // one branch here, and none in the sample itself when conditioning
        // is off
        if self.conditioner.off {
            self.sample::<false>(measurement)
        } else {
            self.sample::<true>(measurement)
        }
    }

    #[inline(always)]
    fn sample<const CONDITIONED: bool>(
        &mut self,
        measurement: Velocities<T>,
    ) -> ControllerOutput<T> {
        let mut conditioning = Conditioned::default();
        // with nothing on the watchdog's record and clean data, a sample
        // never leaves this path: one flag and the faults to test
        let busy = !self.watchdog.quiet();
        let stopping = busy && self.watchdog.stopping();
        let (v_ref, w_ref) = if CONDITIONED {
            let (v, w) = self.command;
            let stale = self.watchdog.command_stale();
            self.conditioner
                .references(v, w, stale, stopping, &mut conditioning)
        } else if stopping {
            let (v, w) = self.command;
            (stopped(v), stopped(w))
        } else {
            self.command
        };
        let angular = self.angular.propose(w_ref, measurement.angular);
        let linear = self.linear.propose(v_ref, measurement.linear);
        if busy || linear.faults.any() || angular.faults.any() {
            return self.watched::<CONDITIONED>(
                linear,
                angular,
                (v_ref, w_ref),
                measurement,
                conditioning,
            );
        }
        self.finish::<CONDITIONED>(linear, angular, conditioning)
    }

    /// A sample the watchdog has to see: it records the faults, and its
    /// verdicts change the proposals before they are mixed.
    #[cold]
    #[inline(never)]
    fn watched<const CONDITIONED: bool>(
        &mut self,
        mut linear: ChannelOutput<T>,
        mut angular: ChannelOutput<T>,
        (v_ref, w_ref): (T, T),
        measurement: Velocities<T>,
        mut conditioning: Conditioned,
    ) -> ControllerOutput<T> {
        let (l, a) = self
            .watchdog
            .record(linear.faults.any(), angular.faults.any());
        let (force, torque) = self.applied;
        // a resumed channel's authority grows from zero: the resuming
        // sample itself has none (what acted while stopped was nothing, so
        // that is bumpless too)
        match Self::obey(
            &mut self.linear,
            l,
            linear.output,
            measurement.linear,
            force,
        ) {
            Some(output) => linear.output = output,
            None => {
                linear = self.linear.propose(v_ref, measurement.linear);
                linear.output = T::zero();
            }
        }
        match Self::obey(
            &mut self.angular,
            a,
            angular.output,
            measurement.angular,
            torque,
        ) {
            Some(output) => angular.output = output,
            None => {
                angular = self.angular.propose(w_ref, measurement.angular);
                angular.output = T::zero();
            }
        }
        conditioning.linear_stopped = l == Verdict::Stopped;
        conditioning.angular_stopped = a == Verdict::Stopped;
        let mut out = self.finish::<CONDITIONED>(linear, angular, conditioning);
        // a faulted sample commits nothing, so a stopped channel's proposal
        // still holds the input from before the stop: report what acts
        let (force, torque) = self.applied;
        if l == Verdict::Stopped {
            out.linear.applied = force;
        }
        if a == Verdict::Stopped {
            out.angular.applied = torque;
        }
        out
    }

    /// Mixes the proposals, limits the slew, and commits what acted.
    #[inline(always)]
    fn finish<const CONDITIONED: bool>(
        &mut self,
        mut linear: ChannelOutput<T>,
        mut angular: ChannelOutput<T>,
        mut conditioning: Conditioned,
    ) -> ControllerOutput<T> {
        let mut tracks = self.mixer.mix(linear.output, angular.output);
        if CONDITIONED && self.conditioner.slew(&mut tracks.left, &mut tracks.right) {
            conditioning.slew_limited = true;
            (tracks.force, tracks.torque) = self.mixer.applied(tracks.left, tracks.right);
        }
        // Unless a track was limited, what acts is exactly what was asked
        // for; passing the round-tripped values instead would let rounding
        // look like saturation to the anti-windup.
        let limited = tracks.left_saturated || tracks.right_saturated;
        let (force, torque) = if limited || conditioning.slew_limited {
            (tracks.force, tracks.torque)
        } else {
            (linear.output, angular.output)
        };
        self.angular.commit(&mut angular, torque);
        self.linear.commit(&mut linear, force);
        self.applied = (force, torque);
        ControllerOutput {
            tracks,
            angular,
            linear,
            conditioning,
        }
    }

    /// Applies the watchdog's verdict to one channel: the output its
    /// proposal is to have (none for a stopped channel, a growing share of
    /// its bound for a resumed one), or `None` when it was restarted
    /// bumplessly from its measurement and the input `acting` on it, and
    /// must propose again.
    fn obey(channel: &mut L, verdict: Verdict, output: T, measurement: T, acting: T) -> Option<T> {
        match verdict {
            Verdict::Run => Some(output),
            Verdict::Stopped => Some(T::zero()),
            Verdict::Ramp(k, n) => {
                let share = convert::<f64, T>(f64::from(k) / f64::from(n));
                Some(bound(output, share * channel.output_limit()))
            }
            Verdict::Resume => {
                // a resuming sample is a clean one, and what acted came out
                // of the mixer within the channel's bound (up to an ulp)
                let acting = bound(acting, channel.output_limit());
                match channel.reset(measurement, acting) {
                    Ok(()) => None,
                    Err(_) => Some(output),
                }
            }
        }
    }

    /// The track torques `left`, `right` (N·m) the motor drivers report as
    /// having really acted over the period since the last
    /// [`step`](Self::step) (or [`update`](Self::update)): call it after
    /// the step that sent them and before the next one. The torques are
    /// mapped to the force and yaw torque they apply through the mixer's
    /// geometry (eq. 12), and each observer's last update is redone with
    /// those in place of the mixer's model (the input enters the update
    /// linearly, and the command of the next step does not depend on it,
    /// so this is exact; see [`Channel::correct_applied`]); the next step
    /// counts the shortfall as saturation, so that one in the direction of
    /// a channel's error holds its integral, as a saturated mix does. The
    /// state the watchdog resumes from keeps the mixer's model (what was
    /// sent).
    ///
    /// The report is the torque that acted, not the one commanded: with a
    /// delay or lag declared in [`Actuator`](crate::Actuator), the mean
    /// torque the driver measured over the period, which replaces the delay
    /// line's model of it for that period. A report that arrives a period
    /// late describes an earlier period: leave it out rather than pass it
    /// here. One report per period: calling this again before the next
    /// step changes nothing (it says so: `linear` and `angular` false);
    /// report track torques equal to the ones sent (the driver did as
    /// asked) and nothing changes at all.
    ///
    /// A non-finite torque, or one beyond twice the motor limit, is refused
    /// ([`DriverReport::refused`]) and changes nothing: the observers keep
    /// the mixer's model, which is safe (it is the controller without
    /// feedback). Never panics, never allocates.
    ///
    /// # Example
    /// ```
    /// use adrc::{Velocities, VelocityConfig, VelocityController};
    ///
    /// let mut controller = VelocityController::new(&VelocityConfig::<f64>::paper_experiment())?;
    /// let reference = Velocities { linear: 0.5, angular: 0.0 };
    /// let out = controller.step(reference, Velocities::default());
    /// // ... send out.tracks.left and .right; during the period the driver
    /// // delivers only 60 % of them (thermal derating), and says so
    /// let (left, right) = (0.6 * out.tracks.left, 0.6 * out.tracks.right);
    /// let report = controller.report_applied(left, right);
    /// assert!(report.linear && !report.refused);
    /// assert!((report.force - 0.6 * out.linear.applied).abs() < 1e-9);
    /// # Ok::<(), adrc::Error>(())
    /// ```
    pub fn report_applied(&mut self, left: T, right: T) -> DriverReport<T> {
        let absurd = convert::<f64, T>(2.0) * self.mixer.motor_limit();
        let believable = |tau: T| tau.is_finite() && tau.abs() <= absurd;
        if !(believable(left) && believable(right)) {
            let (force, torque) = self.applied;
            return DriverReport {
                force,
                torque,
                refused: true,
                linear: false,
                angular: false,
            };
        }
        // Track torques equal to the ones an unsaturated mix sent apply
        // exactly what was committed: map them to that rather than round
        // trip them, so that a driver doing as asked changes nothing (a
        // saturated mix committed the round trip itself).
        let (force, torque) = self.applied;
        let (force, torque) = if (left, right) == self.mixer.tracks(force, torque) {
            (force, torque)
        } else {
            self.mixer.applied(left, right)
        };
        DriverReport {
            force,
            torque,
            refused: false,
            linear: self.linear.correct_applied(force),
            angular: self.angular.correct_applied(torque),
        }
    }

    /// Bumpless switch from manual control: `measurement` now, and the track
    /// torques `left`, `right` (N·m) the operator's remote is applying. The
    /// first step afterwards sends the same track torques when its
    /// references equal `measurement`; the command becomes `measurement`
    /// and the reference shapers restart there.
    ///
    /// # Errors
    /// A non-finite argument, a track torque beyond the motor limit
    /// ([`ErrorKind::OutOfRange`], parameter `left` or `right`), or a force
    /// or torque beyond a channel bound set below the mixer's (parameter
    /// `applied`, with the channel); nothing is changed then.
    pub fn reset(&mut self, measurement: Velocities<T>, left: T, right: T) -> Result<(), Error> {
        let lim = self.mixer.motor_limit();
        for (name, tau) in [("left", left), ("right", right)] {
            if !tau.is_finite() {
                return Err(Error::new(name, ErrorKind::NonFinite));
            }
            if tau.abs() > lim {
                let l = to_f64(lim);
                return Err(Error::new(
                    name,
                    ErrorKind::OutOfRange {
                        value: to_f64(tau),
                        min: -l,
                        max: l,
                    },
                ));
            }
        }
        let (force, torque) = self.mixer.applied(left, right);
        // validate everything first so that an error changes nothing; the
        // round trip through the tracks may leave a value an ulp past a
        // channel bound, which is clamped, while a channel bound set below
        // the mixer's is a real refusal
        let within = |name, y: T, u: T, limit: T| {
            finite_pair(y, u).map_err(|e| e.in_channel(name))?;
            let slack = T::one() + convert::<f64, T>(4.0) * T::default_epsilon();
            if u.abs() > limit * slack {
                let l = to_f64(limit);
                let kind = ErrorKind::OutOfRange {
                    value: to_f64(u),
                    min: -l,
                    max: l,
                };
                return Err(Error::new("applied", kind).in_channel(name));
            }
            Ok(u.clamp(-limit, limit))
        };
        let torque = within(
            "angular",
            measurement.angular,
            torque,
            self.angular.output_limit(),
        )?;
        let force = within(
            "linear",
            measurement.linear,
            force,
            self.linear.output_limit(),
        )?;
        self.angular.reset(measurement.angular, torque)?;
        self.linear.reset(measurement.linear, force)?;
        self.command = (measurement.linear, measurement.angular);
        self.watchdog.clear();
        self.applied = (force, torque);
        self.conditioner.linear.reset(measurement.linear);
        self.conditioner.angular.reset(measurement.angular);
        self.conditioner.last = (left, right);
        Ok(())
    }

    /// The robot's mass (kg) or yaw inertia (kg·m²) changed while it runs
    /// (it took on a load): rebuilds the channels for the new values, with
    /// their state carried over so that the track torques do not jump
    /// (see [`Channel::set_inertia`]). `None` leaves a channel as it is.
    ///
    /// # Errors
    /// Those of the channels' construction, with the channel named, and a
    /// pair that describes no robot, as [`new`](Self::new) refuses it
    /// ([`ErrorKind::Implausible`]); nothing is changed then.
    pub fn set_inertia(&mut self, mass: Option<T>, yaw_inertia: Option<T>) -> Result<(), Error>
    where
        L: Copy,
    {
        let (mut linear, mut angular) = (self.linear, self.angular);
        if let Some(m) = mass {
            linear.set_inertia(m).map_err(|e| e.in_channel("linear"))?;
        }
        if let Some(j) = yaw_inertia {
            angular
                .set_inertia(j)
                .map_err(|e| e.in_channel("angular"))?;
        }
        // the pair must describe a robot, as at construction
        plausible_robot(linear.inertia(), angular.inertia(), &self.mixer)?;
        (self.linear, self.angular) = (linear, angular);
        Ok(())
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
        self.period
    }
}
