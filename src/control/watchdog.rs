//! The controller's watchdog: how long the last command and each channel's
//! measurements may go bad before the robot is stopped. The command timeout
//! and the fault timeout are two faces of one question (how long may the
//! controller act on information it no longer has?), so they live here
//! together.
//!
//! # The fault timeout
//! A channel whose sample is faulted ([`Faults::any`](crate::Faults::any):
//! a NaN or implausible measurement, a NaN reference, an overflow) holds
//! its last input for that sample. That is right for a spike; it is wrong
//! for a sensor that has failed, wired in the wrong unit, or gone stuck at a
//! value it cannot have, because the held torque then drives the robot
//! blind. So faults are counted in *streaks*: a streak starts at a faulted
//! sample and goes on while faults recur with fewer clean samples between
//! them than a quarter of the timeout. Once a streak has lasted the fault
//! timeout, the channel is **stopped**:
//!
//! - its input is brought to zero (through the track slew limit when one is
//!   set, at once otherwise), whatever it measures;
//! - the other channel, if its measurements are clean, brakes the robot to
//!   standstill on its own loop (its target becomes zero): a robot on a
//!   slope is held rather than let roll; a stopped channel cannot brake,
//!   since it cannot see its own velocity;
//! - every output says `safe_stop`.
//!
//! A stopped channel resumes once it has given clean samples for a whole
//! fault timeout without a fault: its state is restarted bumplessly from
//! its measurement and the input acting on it, and it tracks the command
//! again. Isolated spikes (a quarter of the timeout or more apart) never
//! stop the robot; a fault that persists, or garbage every other sample,
//! stops it one timeout after it began.
//!
//! The resumed channel's authority grows from zero to its full bound over
//! one more timeout, and a channel stopped again within eight timeouts (2 s
//! by default) of resuming stays stopped until the controller is reset.
//! That is the mark of a sensor in the wrong unit (a gyro in deg/s, an
//! encoder in cm/s): it reads clean at rest and lies again as soon as the
//! robot moves. With the loop's gain 57 or 100 times too large the loop
//! oscillates at once, and the ramp keeps that from driving the robot far
//! before it stops again.
//!
//! Before the first stop, a sensor in the wrong unit can look plausible
//! now and then, and the controller acts on it: over that first timeout
//! the robot's speed can move by up to the channel's full input times the
//! timeout. A shorter `fault_timeout`, or a tighter
//! [`Plausibility::max_step`](crate::Plausibility::max_step), narrows it.

use nalgebra::RealField;

use crate::error::{positive, Error};

/// What the watchdog decides for one channel this sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// Run as usual.
    Run,
    /// Stopped: the channel's input goes to zero.
    Stopped,
    /// Stopped until now, and clean for a whole timeout: restart the
    /// channel bumplessly, then run.
    Resume,
    /// Resumed `k` samples ago: run with `k/n` of the channel's bound.
    Ramp(u32, u32),
}

/// The fault record of one channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Streak {
    /// samples since the streak's first fault; zero when no streak runs
    age: u32,
    /// clean samples in a row
    clean: u32,
    stopped: bool,
    /// samples since the channel last resumed (`None`: never, or long ago)
    since_resume: Option<u32>,
    /// stopped again soon after resuming: stays stopped until a reset
    latched: bool,
}

impl Streak {
    /// Records one sample; `timeout`, `gap` and `relapse` in samples.
    #[inline]
    fn record(&mut self, faulted: bool, timeout: u32, gap: u32, relapse: u32) -> Verdict {
        if self.latched {
            return Verdict::Stopped;
        }
        self.since_resume = self
            .since_resume
            .map(|n| n.saturating_add(1))
            .filter(|&n| n < relapse);
        if faulted {
            self.clean = 0;
            self.age = self.age.saturating_add(1);
        } else {
            self.clean = self.clean.saturating_add(1);
            if self.age > 0 {
                if self.clean >= gap {
                    // the streak ended a while ago: it never began
                    self.age = 0;
                } else {
                    self.age = self.age.saturating_add(1);
                }
            }
        }
        if self.stopped {
            if self.clean >= timeout {
                *self = Self {
                    since_resume: Some(0),
                    ..Self::default()
                };
                return Verdict::Resume;
            }
            return Verdict::Stopped;
        }
        if self.age >= timeout {
            self.stopped = true;
            // a sensor in the wrong unit reads clean at rest and lies again
            // as soon as the robot moves: a second stop so soon is not a
            // passing fault
            self.latched = self.since_resume.is_some();
            return Verdict::Stopped;
        }
        match self.since_resume {
            Some(k) if k < timeout => Verdict::Ramp(k, timeout),
            _ => Verdict::Run,
        }
    }
}

/// The runtime watchdog of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Watchdog {
    /// samples after which a command is stale
    command_timeout: Option<u32>,
    /// samples since the last command
    age: u32,
    /// samples of a fault streak after which a channel is stopped, and the
    /// clean run that ends a streak
    fault_timeout: Option<u32>,
    gap: u32,
    /// samples after a resumption within which a new stop latches
    relapse: u32,
    linear: Streak,
    angular: Streak,
    /// a streak runs, a channel is stopped or has just resumed: the one
    /// flag the usual sample reads
    busy: bool,
}

/// `ceil(t / period)` samples, capped at `u32::MAX` (which is "never" in
/// practice). A quotient within rounding of a whole number is that number:
/// 0.25 s at 0.01 s is 25 samples in f32 too, where the quotient comes out
/// a few ulps above 25.
fn samples<T: RealField + Copy>(name: &'static str, t: T, period: T) -> Result<u32, Error> {
    let n = crate::math::to_f64(positive(name, t)?) / crate::math::to_f64(period);
    let whole = nalgebra::ComplexField::round(n);
    let n = if (n - whole).abs() <= 1e-5 * whole {
        whole
    } else {
        nalgebra::ComplexField::ceil(n)
    };
    Ok(n.min(f64::from(u32::MAX)) as u32)
}

impl Watchdog {
    pub(crate) fn new<T: RealField + Copy>(
        command_timeout: Option<T>,
        fault_timeout: Option<T>,
        period: T,
    ) -> Result<Self, Error> {
        let command_timeout = command_timeout
            .map(|t| samples("command_timeout", t, period))
            .transpose()?;
        let fault_timeout = fault_timeout
            .map(|t| samples("fault_timeout", t, period))
            .transpose()?;
        Ok(Self {
            command_timeout,
            age: 0,
            gap: fault_timeout.map_or(1, |n| (n / 4).max(1)),
            relapse: fault_timeout.map_or(0, |n| n.saturating_mul(8)),
            fault_timeout,
            linear: Streak::default(),
            angular: Streak::default(),
            busy: false,
        })
    }

    /// A new command arrived.
    #[inline]
    pub(crate) fn fresh(&mut self) {
        self.age = 0;
    }

    /// One sample of the command's age: `true` once it is stale.
    #[inline]
    pub(crate) fn command_stale(&mut self) -> bool {
        let stale = self.command_timeout.is_some_and(|n| self.age >= n);
        self.age = self.age.saturating_add(1);
        stale
    }

    /// Whether a channel was stopped as of the last sample (the targets of
    /// this one are zero then).
    #[inline]
    pub(crate) fn stopping(&self) -> bool {
        self.linear.stopped || self.angular.stopped
    }

    /// Nothing to record: no streak runs, no channel is stopped or has just
    /// resumed, so a clean sample changes nothing.
    #[inline]
    pub(crate) fn quiet(&self) -> bool {
        !self.busy
    }

    /// Records one sample's faults `(linear, angular)`, and says what each
    /// channel does with it.
    #[inline]
    pub(crate) fn record(&mut self, linear: bool, angular: bool) -> (Verdict, Verdict) {
        let verdicts = match self.fault_timeout {
            Some(n) => (
                self.linear.record(linear, n, self.gap, self.relapse),
                self.angular.record(angular, n, self.gap, self.relapse),
            ),
            None => (Verdict::Run, Verdict::Run),
        };
        let busy = |s: &Streak| s.age > 0 || s.stopped || s.since_resume.is_some();
        self.busy = busy(&self.linear) || busy(&self.angular);
        verdicts
    }

    /// Forgets every streak and stop (a bumpless reset).
    pub(crate) fn clear(&mut self) {
        self.linear = Streak::default();
        self.angular = Streak::default();
        self.busy = false;
        self.age = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dog() -> Watchdog {
        // 10 samples of timeout, streaks end after 2 clean samples
        Watchdog::new(None, Some(0.1), 0.01).unwrap()
    }

    #[test]
    fn a_persistent_fault_stops_after_the_timeout_and_clean_data_resumes() {
        let mut w = dog();
        for k in 1..=10 {
            let (_, a) = w.record(false, true);
            assert_eq!(
                a,
                if k < 10 {
                    Verdict::Run
                } else {
                    Verdict::Stopped
                }
            );
        }
        for k in 1..=10 {
            let (_, a) = w.record(false, false);
            assert_eq!(
                a,
                if k < 10 {
                    Verdict::Stopped
                } else {
                    Verdict::Resume
                }
            );
        }
        for k in 1..10 {
            assert_eq!(w.record(false, false).1, Verdict::Ramp(k, 10));
        }
        assert_eq!(w.record(false, false).1, Verdict::Run);
        // quiet again once a relapse would no longer latch
        for _ in 0..70 {
            w.record(false, false);
        }
        assert!(w.quiet());
    }

    #[test]
    fn a_timeout_of_whole_samples_is_whole_in_f32_too() {
        let n = |t: f32, period: f32| samples("t", t, period).unwrap();
        assert_eq!(n(0.25, 0.01), 25);
        assert_eq!(n(0.251, 0.01), 26);
        assert_eq!(n(0.005, 0.01), 1);
    }

    #[test]
    fn a_relapse_soon_after_resuming_latches_the_stop() {
        let mut w = dog();
        let mut verdicts = [Verdict::Run; 200];
        // 10 faulted, 10 clean (resume), 10 faulted again: within 80 samples
        for (k, v) in verdicts.iter_mut().enumerate() {
            let faulted = k < 10 || (20..30).contains(&k);
            *v = w.record(false, faulted).1;
        }
        assert_eq!(verdicts[19], Verdict::Resume);
        assert_eq!(verdicts[20], Verdict::Ramp(1, 10));
        assert_eq!(verdicts[29], Verdict::Stopped);
        // clean ever after, and still stopped
        assert!(verdicts[29..].iter().all(|&v| v == Verdict::Stopped));
        w.clear();
        assert_eq!(w.record(false, false).1, Verdict::Run);
        // a relapse after the window is a new fault, resumed as the first
        let mut w = dog();
        let resumed = (0..300)
            .map(|k| w.record(false, k < 10 || (120..130).contains(&k)).1)
            .filter(|&v| v == Verdict::Resume)
            .count();
        assert_eq!(resumed, 2);
    }

    #[test]
    fn alternating_faults_stop_as_a_persistent_one_spikes_never() {
        let mut w = dog();
        let stopped_at = (1..100).find(|k| w.record(k % 2 == 0, false).0 == Verdict::Stopped);
        // the streak begins at sample 2 and has lasted 10 samples at 11
        assert_eq!(stopped_at, Some(11));
        let mut w = dog();
        assert!((1..1000).all(|k| w.record(k % 3 == 0, false).0 == Verdict::Run));
    }
}
