//! What lies between a channel's command and the robot: a transport delay
//! of whole samples and a first-order actuator lag. Declared, they let the
//! observer be fed the input that is acting on the plant now rather than
//! the one just computed (the delay-compensated observer of time-delay
//! ADRC), so that its error dynamics stay those of the undelayed loop and
//! only the control path sees the delay.

use nalgebra::{ComplexField, RealField};

use crate::error::{positive, within, Error, ErrorKind};

/// The largest input delay a channel compensates, in samples.
pub const MAX_DELAY: usize = 8;

/// The actuator path of one channel, as plain data; the default is the
/// ideal actuator of the paper's model (no delay, no lag).
///
/// Measure it with a step test or read it off an identification log: the
/// delay is the number of whole periods between a command and the first
/// sample that moves, the lag the time constant of the rise after it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Actuator<T> {
    /// Samples from computing a command to the period it starts acting in:
    /// the compute time, the bus and the motor driver's own cycle, rounded
    /// up to whole periods (12 ms at 100 Hz is 2). At most [`MAX_DELAY`];
    /// default 0.
    #[cfg_attr(feature = "serde", serde(default))]
    pub delay: u32,
    /// Time constant (s) of the actuator's first-order response to its
    /// command (a motor's current loop, 5 to 30 ms), within `[10⁻⁶, 1]` s
    /// (a lag in milliseconds is refused); default none.
    #[cfg_attr(feature = "serde", serde(default))]
    pub lag: Option<T>,
}

impl<T> Default for Actuator<T> {
    fn default() -> Self {
        Self {
            delay: 0,
            lag: None,
        }
    }
}

impl<T> Actuator<T> {
    /// Whether this is the ideal actuator: no delay, no lag.
    #[must_use]
    pub fn is_ideal(&self) -> bool {
        self.delay == 0 && self.lag.is_none()
    }
}

/// The runtime model of the actuator path: the commands on their way, and
/// the lag's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DelayLine<T> {
    /// the commands of the last `delay` samples, oldest at `head`
    pending: [T; MAX_DELAY],
    head: usize,
    delay: usize,
    /// the lag over one period: the fraction of a step in the command
    /// reached by its end, and its mean over the period
    end: T,
    mean: T,
    /// the lagged input at the start of the period
    lagged: T,
    lag: bool,
    /// no delay and no lag: the one flag the usual step reads
    ideal: bool,
    /// the last input given out as acting
    last: T,
}

impl<T: RealField + Copy> DelayLine<T> {
    /// Validates `actuator` for the sample period `period` and starts at
    /// rest.
    pub(crate) fn new(actuator: &Actuator<T>, period: T) -> Result<Self, Error> {
        if actuator.delay as usize > MAX_DELAY {
            return Err(Error::new(
                "delay",
                ErrorKind::AtMost {
                    value: f64::from(actuator.delay),
                    max: MAX_DELAY as f64,
                },
            ));
        }
        let (mut end, mut mean) = (T::one(), T::one());
        if let Some(lag) = actuator.lag {
            // a motor's lag is milliseconds: more than 1 s is most likely a
            // lag typed in milliseconds
            let tau = positive("lag", lag)?;
            if tau > T::one() {
                return Err(Error::new(
                    "lag",
                    ErrorKind::Implausible {
                        what: "the actuator's time constant in seconds",
                        value: crate::math::to_f64(tau),
                        min: 1e-6,
                        max: 1.0,
                        hint: "the lag is in seconds: 15 ms is 0.015",
                    },
                ));
            }
            let tau = within("lag", tau, 1e-6, 1.0)?;
            // a step in the command held over the period, through
            // τu̇ = u_cmd − u: 1 − e^(−T/τ) of it by the end, and
            // 1 − (τ/T)(1 − e^(−T/τ)) of it on average
            let x = period / tau;
            let reached = -ComplexField::exp_m1(-x);
            end = reached;
            mean = T::one() - reached / x;
        }
        Ok(Self {
            pending: [T::zero(); MAX_DELAY],
            head: 0,
            delay: actuator.delay as usize,
            end,
            mean,
            lagged: T::zero(),
            lag: actuator.lag.is_some(),
            ideal: actuator.is_ideal(),
            last: T::zero(),
        })
    }

    /// The path has nothing to model.
    #[inline]
    pub(crate) fn ideal(&self) -> bool {
        self.ideal
    }

    /// Takes the input applied this sample and gives the mean input acting
    /// on the plant over the coming period: the one applied `delay`
    /// samples ago, through the lag. Not inlined, so that the step of a
    /// channel with the ideal actuator stays as small as it was.
    #[inline(never)]
    pub(crate) fn acting(&mut self, applied: T) -> T {
        let arriving = if self.delay == 0 {
            applied
        } else {
            let oldest = self.pending[self.head];
            self.pending[self.head] = applied;
            self.head = (self.head + 1) % self.delay;
            oldest
        };
        if !self.lag {
            self.last = arriving;
            return arriving;
        }
        let step = arriving - self.lagged;
        let mean = self.lagged + step * self.mean;
        self.lagged += step * self.end;
        self.last = mean;
        mean
    }

    /// The input the last [`acting`](Self::acting) gave out.
    pub(crate) fn last(&self) -> T {
        self.last
    }

    /// A steady input `applied`, acting for as long as the path reaches
    /// back (a bumpless start).
    pub(crate) fn fill(&mut self, applied: T) {
        self.pending = [applied; MAX_DELAY];
        self.head = 0;
        self.lagged = applied;
        self.last = applied;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_of_three_passes_each_input_three_samples_late() {
        let mut line = DelayLine::new(
            &Actuator {
                delay: 3,
                lag: None,
            },
            0.01,
        )
        .unwrap();
        let out: [f64; 6] = core::array::from_fn(|k| line.acting(k as f64 + 1.0));
        assert_eq!(out, [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn the_lag_gives_the_mean_of_the_exact_response_over_each_period() {
        let (t, tau) = (0.01, 0.02);
        let mut line = DelayLine::new(
            &Actuator {
                delay: 0,
                lag: Some(tau),
            },
            t,
        )
        .unwrap();
        // a unit step at 0: u(s) = 1 − e^(−s/τ), its mean over [kT, (k+1)T]
        for k in 0..5 {
            let (a, b) = (k as f64 * t, (k + 1) as f64 * t);
            let exact = 1.0 - tau * ((-a / tau).exp() - (-b / tau).exp()) / t;
            let mean = line.acting(1.0);
            assert!(
                (mean - exact).abs() < 1e-14,
                "period {k}: {mean} against {exact}"
            );
        }
    }

    #[test]
    fn a_delay_beyond_the_line_or_a_bad_lag_is_refused() {
        let bad = [
            Actuator {
                delay: 9,
                lag: None,
            },
            Actuator {
                delay: 0,
                lag: Some(-0.01),
            },
            Actuator {
                delay: 0,
                lag: Some(f64::NAN),
            },
        ];
        for a in bad {
            assert!(DelayLine::new(&a, 0.01).is_err(), "{a:?}");
        }
    }
}
