//! Optional conditioning around the two velocity loops, the parts a robot
//! stack puts between its planner and its motor drivers (ROS's
//! `diff_drive_controller` has the same set): limits on each reference's
//! value, rate and jerk, a command timeout, and a slew-rate limit on each
//! track torque. Everything is off by default and costs a branch when off.

use nalgebra::{convert, RealField};

use crate::error::{positive, Error};

/// Limits on one channel's reference (all optional).
///
/// Units are the channel's: rad/s, rad/s², rad/s³ for the angular one,
/// m/s, m/s², m/s³ for the linear one.
///
/// Each sample the target (the commanded velocity) is clipped to
/// `±velocity`; the reference then moves towards it with a rate of at most
/// `acceleration` and a rate that changes by at most `jerk·T` per sample.
/// With a jerk limit the rate is also kept low enough that braking with that
/// jerk stops the reference at the target: for a target that stays put the
/// reference never passes it, and lands on it exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ReferenceLimits<T> {
    /// Largest `|r|`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub velocity: Option<T>,
    /// Largest `|ṙ|`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub acceleration: Option<T>,
    /// Largest `|r̈|`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub jerk: Option<T>,
}

impl<T> Default for ReferenceLimits<T> {
    fn default() -> Self {
        Self {
            velocity: None,
            acceleration: None,
            jerk: None,
        }
    }
}

/// Conditioning of a [`VelocityController`](crate::VelocityController)'s
/// references and track torques; the default is all off.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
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
    /// Largest rate of change of each track torque (N·m/s). The observers
    /// are fed the torque that was really applied.
    #[cfg_attr(feature = "serde", serde(default))]
    pub track_slew_rate: Option<T>,
}

impl<T> Default for ConditioningConfig<T> {
    fn default() -> Self {
        Self {
            linear: ReferenceLimits::default(),
            angular: ReferenceLimits::default(),
            command_timeout: None,
            track_slew_rate: None,
        }
    }
}

/// Which conditioning acted in a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Conditioned {
    /// No command arrived within the timeout: the targets are zero.
    pub timed_out: bool,
    /// The linear reference differs from its target (a limit acted).
    pub linear_limited: bool,
    /// The angular reference differs from its target (a limit acted).
    pub angular_limited: bool,
    /// A track torque was held back by the slew-rate limit.
    pub slew_limited: bool,
}

/// One channel's reference shaper (runtime state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Shaper<T> {
    velocity: Option<T>,
    acceleration: Option<T>,
    /// jerk limit times the period: the largest change of the rate per sample
    jerk_step: Option<T>,
    jerk: T,
    period: T,
    /// the shaped reference and its rate
    r: T,
    rate: T,
}

impl<T: RealField + Copy> Shaper<T> {
    fn new(limits: &ReferenceLimits<T>, period: T) -> Result<Self, Error> {
        let opt = |name, v: Option<T>| v.map(|v| positive(name, v)).transpose();
        let jerk = opt("jerk", limits.jerk)?;
        Ok(Self {
            velocity: opt("velocity", limits.velocity)?,
            acceleration: opt("acceleration", limits.acceleration)?,
            jerk_step: jerk.map(|j| j * period),
            jerk: jerk.unwrap_or(T::zero()),
            period,
            r: T::zero(),
            rate: T::zero(),
        })
    }

    fn is_off(&self) -> bool {
        self.velocity.is_none() && self.acceleration.is_none() && self.jerk_step.is_none()
    }

    /// Restarts at `r` with zero rate.
    pub(crate) fn reset(&mut self, r: T) {
        self.r = r;
        self.rate = T::zero();
    }

    /// The reference for this sample towards a finite `target`, and whether
    /// it differs from the target.
    fn next(&mut self, target: T) -> (T, bool) {
        let goal = match self.velocity {
            Some(v) => target.clamp(-v, v),
            None => target,
        };
        if self.acceleration.is_none() && self.jerk_step.is_none() {
            self.r = goal;
            return (goal, goal != target);
        }
        let delta = goal - self.r;
        // the rate that reaches the goal in one sample, within the limits
        let mut want = delta / self.period;
        if let Some(a) = self.acceleration {
            want = want.clamp(-a, a);
        }
        let rate = match self.jerk_step {
            Some(step) => {
                let land = delta / self.period;
                if (land - self.rate).abs() <= step && land.abs() <= step {
                    // reach the goal now and stop next sample, both within
                    // the jerk limit
                    land
                } else {
                    // Braking from rate a in steps of jT covers at most
                    // a(a + jT)/(2j) + jT²/8, this sample included (the
                    // last term is the remainder of a not being a multiple
                    // of jT): keep that within |delta|, so the reference
                    // never passes a goal that stays put.
                    let j = self.jerk;
                    let eighth: T = convert(0.125);
                    let room = (delta.abs() - eighth * step * self.period).max(T::zero());
                    let root = (step * step + convert::<f64, T>(8.0) * j * room).sqrt();
                    let brake = (root - step) * convert::<f64, T>(0.5);
                    let want = want.clamp(-brake, brake);
                    self.rate + (want - self.rate).clamp(-step, step)
                }
            }
            None => want,
        };
        let r = self.r + rate * self.period;
        if r.is_finite() {
            self.r = r;
            self.rate = rate;
        }
        (self.r, self.r != target)
    }
}

/// The runtime conditioning of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Conditioner<T> {
    pub(crate) linear: Shaper<T>,
    pub(crate) angular: Shaper<T>,
    /// samples after which a command is stale
    timeout: Option<u32>,
    /// samples since the last command
    age: u32,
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
        let timeout = match config.command_timeout {
            Some(t) => {
                let samples = (positive("command_timeout", t)? / period).ceil();
                // anything beyond u32::MAX samples is "never" in practice
                let cap: T = convert(f64::from(u32::MAX));
                Some(crate::math::to_f64(samples.min(cap)) as u32)
            }
            None => None,
        };
        let slew_step = config
            .track_slew_rate
            .map(|s| positive("track_slew_rate", s).map(|s| s * period))
            .transpose()?;
        Ok(Self {
            off: linear.is_off() && angular.is_off() && timeout.is_none() && slew_step.is_none(),
            linear,
            angular,
            timeout,
            age: 0,
            slew_step,
            last: (T::zero(), T::zero()),
        })
    }

    /// A new command arrived.
    pub(crate) fn fresh(&mut self) {
        self.age = 0;
    }

    /// This sample's references from the commands `(linear, angular)`, and
    /// the flags. A non-finite command passes through untouched (the channel
    /// flags it) and leaves its shaper as it was.
    pub(crate) fn references(&mut self, linear: T, angular: T, flags: &mut Conditioned) -> (T, T) {
        let stale = self.timeout.is_some_and(|n| self.age >= n);
        self.age = self.age.saturating_add(1);
        let (linear, angular) = if stale {
            flags.timed_out = true;
            (T::zero(), T::zero())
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
