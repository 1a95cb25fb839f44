//! Optional conditioning around the two velocity loops, the parts a robot
//! stack puts between its planner and its motor drivers (ROS's
//! `diff_drive_controller` has the same set): limits on each reference's
//! value, rate and jerk, a command timeout, and a slew-rate limit on each
//! track torque. Everything is off by default and costs a branch when off.

use nalgebra::{convert, RealField};

use crate::error::{positive, within, Error};

/// Limits on one channel's reference (all optional).
///
/// Units are the channel's: rad/s, rad/s², rad/s³ for the angular one,
/// m/s, m/s², m/s³ for the linear one.
///
/// Each sample the target (the commanded velocity) is clipped to
/// `±velocity`; the reference then moves towards it with a rate of at most
/// `acceleration` while its magnitude grows, at most `deceleration` while
/// it shrinks (towards zero; the same as `acceleration` unless set), and a
/// rate that changes by at most `jerk·T` per sample. A reference that
/// crosses zero is accelerating again: it crosses at no more than the
/// smaller of the two limits (it may land on zero at the deceleration
/// limit), and with a jerk limit it brakes to the acceleration limit before
/// it gets there.
/// With a jerk limit the rate is also kept low enough that braking with that
/// jerk stops the reference at the target: for a target that stays put the
/// reference never passes it, and lands on it exactly (a target moved
/// closer than the reference, moving, can stop at is passed and come back
/// to, within the limits; from rest that never happens). The velocity limit
/// is kept exactly, but after a [`reset`](crate::VelocityController::reset)
/// at a speed beyond it: the reference then starts at the measurement and
/// comes back within the limit at the deceleration limit (at once without
/// one).
///
/// # Example
/// ```
/// use adrc::ReferenceLimits;
///
/// // speed up at 0.8 m/s², brake at up to 2 m/s²
/// let limits = ReferenceLimits {
///     velocity: Some(1.2),
///     acceleration: Some(0.8),
///     deceleration: Some(2.0),
///     ..Default::default()
/// };
/// assert_eq!(limits.jerk, None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ReferenceLimits<T> {
    /// Largest `|r|` (m/s or rad/s), within `[10⁻⁶, 10⁶]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub velocity: Option<T>,
    /// Largest `|ṙ|` while `|r|` grows (away from zero): m/s² or rad/s²,
    /// within `[10⁻⁶, 10⁶]`. Also the deceleration limit unless that is
    /// set.
    #[cfg_attr(feature = "serde", serde(default))]
    pub acceleration: Option<T>,
    /// Largest `|ṙ|` while `|r|` shrinks (braking towards zero): m/s² or
    /// rad/s², within `[10⁻⁶, 10⁶]`. `None` (the default): the
    /// `acceleration` limit, so that a symmetric limit is written once.
    #[cfg_attr(feature = "serde", serde(default))]
    pub deceleration: Option<T>,
    /// Largest `|r̈|` (m/s³ or rad/s³), within `[10⁻⁶, 10⁹]`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub jerk: Option<T>,
}

impl<T> Default for ReferenceLimits<T> {
    fn default() -> Self {
        Self {
            velocity: None,
            acceleration: None,
            deceleration: None,
            jerk: None,
        }
    }
}

/// Conditioning of a [`VelocityController`](crate::VelocityController)'s
/// references and track torques, and its watchdog: the default is all off
/// but the fault timeout (0.25 s).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: serde::Serialize",
            deserialize = "T: serde::Deserialize<'de> + Default + RealField + Copy"
        )
    )
)]
pub struct ConditioningConfig<T> {
    /// Limits on the linear reference `v` (m/s, m/s², m/s³).
    #[cfg_attr(feature = "serde", serde(default))]
    pub linear: ReferenceLimits<T>,
    /// Limits on the angular reference `ω` (rad/s, rad/s², rad/s³).
    #[cfg_attr(feature = "serde", serde(default))]
    pub angular: ReferenceLimits<T>,
    /// Time (s) after the last
    /// [`command`](crate::VelocityController::command) after which both
    /// targets become zero: the robot brakes to standstill, within the
    /// reference limits, and every output says `timed_out`. `None`: never.
    #[cfg_attr(feature = "serde", serde(default))]
    pub command_timeout: Option<T>,
    /// Time (s) a channel's faults may last before the robot is stopped
    /// (see the controller's *Faults*): the faulted channel's input is
    /// brought to zero, the other channel brakes to standstill, and every
    /// output says `safe_stop` until the channel's measurements have been
    /// clean for as long again. Default 0.25 s (the order of ROS's
    /// `cmd_vel_timeout` and of motor drivers' watchdogs); `None` holds a
    /// faulted channel's last input for as long as the fault lasts, which
    /// drives the robot blind.
    #[cfg_attr(feature = "serde", serde(default = "default_fault_timeout"))]
    pub fault_timeout: Option<T>,
    /// Largest rate of change of each track torque (N·m/s). The observers
    /// are fed the torque that was really applied.
    #[cfg_attr(feature = "serde", serde(default))]
    pub track_slew_rate: Option<T>,
}

/// The default fault timeout, 0.25 s.
fn default_fault_timeout<T: RealField + Copy>() -> Option<T> {
    Some(convert(0.25))
}

impl<T: RealField + Copy> Default for ConditioningConfig<T> {
    fn default() -> Self {
        Self {
            linear: ReferenceLimits::default(),
            angular: ReferenceLimits::default(),
            command_timeout: None,
            fault_timeout: default_fault_timeout(),
            track_slew_rate: None,
        }
    }
}

/// Which conditioning acted in a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Conditioned {
    /// No command arrived within the timeout: the targets are zero.
    pub timed_out: bool,
    /// The linear reference differs from its target (a limit acted).
    pub linear_limited: bool,
    /// The angular reference differs from its target (a limit acted).
    pub angular_limited: bool,
    /// A track torque was held back by the slew-rate limit.
    pub slew_limited: bool,
    /// The linear channel's faults outlasted the fault timeout: its input
    /// is being brought to zero, and the robot to standstill.
    pub linear_stopped: bool,
    /// The angular channel's faults outlasted the fault timeout: its input
    /// is being brought to zero, and the robot to standstill.
    pub angular_stopped: bool,
}

/// One channel's reference shaper (runtime state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Shaper<T> {
    velocity: Option<T>,
    /// the largest rate while `|r|` grows, and while it shrinks (the
    /// acceleration limit unless a deceleration limit is set)
    acceleration: Option<T>,
    deceleration: Option<T>,
    /// with a jerk limit and a deceleration limit above the acceleration
    /// limit: the distance braking from the one to the other may take
    /// beyond the braking to zero of [`Shaper::brake`]
    crossing: T,
    /// jerk limit times the period: the largest change of the rate per sample
    jerk_step: Option<T>,
    jerk: T,
    period: T,
    /// the shaped reference and its rate
    r: T,
    rate: T,
    /// the last goal, and whether the reference could stop at it when it
    /// was set (then it never passes it while it stays put)
    goal: T,
    stoppable: bool,
}

impl<T: RealField + Copy> Shaper<T> {
    fn new(limits: &ReferenceLimits<T>, period: T) -> Result<Self, Error> {
        // ranged like the other parameters: a subnormal limit would lose
        // its digits in the products below
        let opt = |name, v: Option<T>, max: f64| {
            v.map(|v| positive(name, v).and_then(|v| within(name, v, 1e-6, max)))
                .transpose()
        };
        let jerk = opt("jerk", limits.jerk, 1e9)?;
        let acceleration = opt("acceleration", limits.acceleration, 1e6)?;
        let deceleration = opt("deceleration", limits.deceleration, 1e6)?.or(acceleration);
        // Braking from a + b down to a takes at most b/(jT) + 1 samples
        // (b ≤ dec − a), each covering a·T more than braking b to zero.
        let crossing = match (acceleration, deceleration, jerk) {
            (Some(a), Some(d), Some(j)) if d > a => a * ((d - a) / j + period),
            _ => T::zero(),
        };
        Ok(Self {
            velocity: opt("velocity", limits.velocity, 1e6)?,
            acceleration,
            deceleration,
            crossing,
            jerk_step: jerk.map(|j| j * period),
            jerk: jerk.unwrap_or(T::zero()),
            period,
            r: T::zero(),
            rate: T::zero(),
            goal: T::zero(),
            stoppable: true,
        })
    }

    fn is_off(&self) -> bool {
        self.velocity.is_none()
            && self.acceleration.is_none()
            && self.deceleration.is_none()
            && self.jerk_step.is_none()
    }

    /// The largest rate from `r` towards `r + direction`: the acceleration
    /// limit away from zero; towards it, the deceleration limit while the
    /// reference stays on its side of zero, and no more than the
    /// acceleration limit across it (with a jerk limit: no more than the
    /// rate from which it can brake to the acceleration limit before zero).
    #[inline]
    fn rate_limit(&self, r: T, direction: T) -> Option<T> {
        if r * direction >= T::zero() {
            return self.acceleration;
        }
        let d = self.deceleration?;
        let Some(a) = self.acceleration else {
            return Some(d);
        };
        if d <= a {
            return Some(d);
        }
        let within = match self.jerk_step {
            Some(_) => a + self.brake(r.abs() - self.crossing),
            None => r.abs() / self.period,
        };
        Some(within.min(d).max(a))
    }

    /// The largest rate from which braking in jerk steps, this sample
    /// included, stops within `distance` (zero without a jerk limit).
    #[inline]
    fn brake(&self, distance: T) -> T {
        let Some(step) = self.jerk_step else {
            return T::zero();
        };
        // Braking from rate a in steps of jT covers at most
        // a(a + jT)/(2j) + jT²/8, this sample included (the last term is
        // the remainder of a not being a multiple of jT).
        let j = self.jerk;
        let eighth: T = convert(0.125);
        let room = (distance - eighth * step * self.period).max(T::zero());
        let root = (step * step + convert::<f64, T>(8.0) * j * room).sqrt();
        (root - step) * convert::<f64, T>(0.5)
    }

    /// Restarts at `r` with zero rate.
    pub(crate) fn reset(&mut self, r: T) {
        self.r = r;
        self.rate = T::zero();
        self.goal = r;
        self.stoppable = true;
    }

    /// The reference for this sample towards a finite `target`, and whether
    /// it differs from the target.
    fn next(&mut self, target: T) -> (T, bool) {
        let goal = match self.velocity {
            Some(v) => target.clamp(-v, v),
            None => target,
        };
        if self.acceleration.is_none() && self.deceleration.is_none() && self.jerk_step.is_none() {
            self.r = goal;
            return (goal, goal != target);
        }
        let delta = goal - self.r;
        // the rate that reaches the goal in one sample, within the limits
        // of its direction
        let mut want = delta / self.period;
        let limit = self.rate_limit(self.r, delta);
        if let Some(a) = limit {
            want = want.clamp(-a, a);
        }
        let fresh = goal != self.goal;
        self.goal = goal;
        if fresh {
            self.stoppable = true;
        }
        let rate = match self.jerk_step {
            Some(step) => {
                let land = delta / self.period;
                // landing takes a rate of `land` this sample and zero the
                // next: both changes within the jerk limit, and the rate
                // itself within the acceleration limit
                let within_acceleration = limit.is_none_or(|a| land.abs() <= a);
                if (land - self.rate).abs() <= step && land.abs() <= step && within_acceleration {
                    // reach the goal now and stop next sample, both within
                    // the jerk limit
                    land
                } else {
                    // keep braking within |delta|, so the reference never
                    // passes a goal that stays put
                    let brake = self.brake(delta.abs());
                    // Within a jerk step of the goal the bound above is
                    // zero (it leaves out the remainder): there any rate
                    // up to |delta|/T stops the reference at or before the
                    // goal and lands it next sample within the jerk limit.
                    // Without this, a goal the acceleration limit keeps
                    // from landing on in one sample is never reached.
                    let near = delta.abs() / self.period;
                    let brake = if near <= step { brake.max(near) } else { brake };
                    if fresh {
                        // From rest, or moving away from the goal, it can
                        // always stop there; moving towards it, only if
                        // this sample's braking brings the rate within the
                        // bound. Once stoppable, the exact recursion stays
                        // so while the goal stays put.
                        let towards = self.rate * delta > T::zero();
                        self.stoppable = !towards || self.rate.abs() <= brake + step;
                    }
                    let want = want.clamp(-brake, brake);
                    self.rate + (want - self.rate).clamp(-step, step)
                }
            }
            None => want,
        };
        let mut r = self.r + rate * self.period;
        // Rounding may carry the reference an ulp past a goal it can stop
        // at (riding the braking curve, the rate sits on its bound up to
        // rounding), or past the velocity limit, which the exact recursion
        // never does: such a goal reached or crossed is the goal. A goal
        // moved closer than the jerk limit can stop at is passed, and come
        // back to, within the limits.
        let (before, after) = (goal - self.r, goal - r);
        let crossed = (before > T::zero()) != (after > T::zero());
        if self.stoppable && (before == T::zero() || crossed) {
            // standing on the goal, it stays there while the rate winds
            // down within the jerk limit
            r = goal;
        }
        // Braking faster than it may accelerate, the rate that lands on
        // zero can carry the reference an ulp across it by rounding: a
        // crossing step only the deceleration limit allows lands on zero.
        if let (Some(a), true) = (self.acceleration, self.r * r < T::zero()) {
            if (r - self.r).abs() > a * self.period {
                r = T::zero();
            }
        }
        if let Some(v) = self.velocity {
            // a reset above the limit comes back at the deceleration
            // limit, so only a reference already within the limit is held
            // to it
            if self.r.abs() <= v {
                r = r.clamp(-v, v);
            }
        }
        if r.is_finite() {
            self.r = r;
            self.rate = rate;
        }
        (self.r, self.r != target)
    }
}

/// The target of a channel during a safe stop: standstill, but a
/// non-finite command passes on, so that it is still flagged.
#[inline]
pub(crate) fn stopped<T: RealField + Copy>(command: T) -> T {
    if command.is_finite() {
        T::zero()
    } else {
        command
    }
}

/// The runtime conditioning of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Conditioner<T> {
    pub(crate) linear: Shaper<T>,
    pub(crate) angular: Shaper<T>,
    /// largest change of a track torque per sample
    slew_step: Option<T>,
    /// track torques of the last sample `(left, right)`
    pub(crate) last: (T, T),
    /// nothing is configured: the controller skips all of it
    pub(crate) off: bool,
}

impl<T: RealField + Copy> Conditioner<T> {
    pub(crate) fn new(config: &ConditioningConfig<T>, period: T) -> Result<Self, Error> {
        let linear = Shaper::new(&config.linear, period).map_err(|e| e.in_channel("linear"))?;
        let angular = Shaper::new(&config.angular, period).map_err(|e| e.in_channel("angular"))?;
        let slew_step = config
            .track_slew_rate
            .map(|s| positive("track_slew_rate", s).map(|s| s * period))
            .transpose()?;
        Ok(Self {
            off: linear.is_off()
                && angular.is_off()
                && config.command_timeout.is_none()
                && slew_step.is_none(),
            linear,
            angular,
            slew_step,
            last: (T::zero(), T::zero()),
        })
    }

    /// This sample's references from the commands `(linear, angular)`, and
    /// the flags; `stale` (the command timed out) or `stop` (a safe stop)
    /// makes both targets zero (see [`stopped`]). A non-finite command passes through
    /// untouched (the channel flags it) and leaves its shaper as it was.
    pub(crate) fn references(
        &mut self,
        linear: T,
        angular: T,
        stale: bool,
        stop: bool,
        flags: &mut Conditioned,
    ) -> (T, T) {
        flags.timed_out = stale;
        let (linear, angular) = if stale {
            (T::zero(), T::zero())
        } else if stop {
            (stopped(linear), stopped(angular))
        } else {
            (linear, angular)
        };
        let shape = |s: &mut Shaper<T>, target: T, flag: &mut bool| {
            if target.is_finite() {
                let (r, limited) = s.next(target);
                *flag = limited;
                r
            } else {
                target
            }
        };
        (
            shape(&mut self.linear, linear, &mut flags.linear_limited),
            shape(&mut self.angular, angular, &mut flags.angular_limited),
        )
    }

    /// Limits the change of the track torques from the last sample's;
    /// `true` when it acted.
    pub(crate) fn slew(&mut self, left: &mut T, right: &mut T) -> bool {
        let mut acted = false;
        if let Some(step) = self.slew_step {
            let (l0, r0) = self.last;
            let (l, r) = (
                left.clamp(l0 - step, l0 + step),
                right.clamp(r0 - step, r0 + step),
            );
            acted = l != *left || r != *right;
            (*left, *right) = (l, r);
        }
        self.last = (*left, *right);
        acted
    }
}
