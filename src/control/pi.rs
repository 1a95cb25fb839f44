//! Proportional-integral law: the paper's baseline, and the feedback part of
//! the ADRC law.

use nalgebra::{convert, RealField};

use crate::control::channel::{Channel, ChannelConfig, ChannelOutput, Faults, Plausibility};
use crate::error::{inertia, positive, stabilizing, Error, ErrorKind};
use crate::math::bound;
use crate::math::to_f64;

/// PI gains `kP`, `kI` of eqs. 18 and 20.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum PiGains<T> {
    /// Gains as the paper prints them: `kP` in input units per output unit
    /// (N·m per rad/s, N per m/s) and `kI` in the same per second.
    Explicit {
        /// Proportional gain `kP`.
        kp: T,
        /// Integral gain `kI`.
        ki: T,
    },
    /// A double pole of the tracking-error dynamics at `−ω_c` (rad/s):
    /// `kP = 2 b ω_c`, `kI = b ω_c²`, so `s² + (kP/b) s + kI/b = (s + ω_c)²`
    /// (the matrix `A₁` of eq. 22 with the disturbance cancelled).
    Bandwidth {
        /// Controller bandwidth `ω_c` (rad/s).
        omega_c: T,
    },
}

impl<T: RealField + Copy> PiGains<T> {
    /// Resolves to `(kP, kI)` for the channel's inertia `b` (`J` or `m`).
    ///
    /// # Errors
    /// Non-finite values; `omega_c ≤ 0`; `kP ≤ 0` or `kI ≤ 0`, which leave
    /// the tracking-error dynamics `s² + (kP/b)s + kI/b` without asymptotic
    /// stability ([`ErrorKind::NotHurwitz`]).
    pub fn resolve(&self, b: T) -> Result<(T, T), Error> {
        let b = inertia(b)?;
        match *self {
            PiGains::Bandwidth { omega_c } => {
                let w = positive("omega_c", omega_c)?;
                // products that underflow to zero (or overflow) leave no
                // stabilizing gain: named as the bandwidth the user set
                let (kp, ki) = (convert::<f64, T>(2.0) * b * w, b * w * w);
                Ok((stabilizing("omega_c", kp)?, stabilizing("omega_c", ki)?))
            }
            PiGains::Explicit { kp, ki } => Ok((stabilizing("kp", kp)?, stabilizing("ki", ki)?)),
        }
    }
}

/// Plain-data configuration of a [`Pi`] channel. The sample period is given
/// to [`Pi::new`] (in a [`VelocityController`](crate::VelocityController) it
/// is the controller's one period).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PiConfig<T> {
    /// Inertia of the channel `inertia·ẏ = u + d`: the mass `m` (kg) or the
    /// yaw moment of inertia `J` (kg·m²) (the paper's `b`; peers' `b₀` is
    /// `1/inertia`). Used to resolve bandwidth gains, to check the sampled
    /// loop and by the closed-loop analysis.
    pub inertia: T,
    /// Gains of the PI law.
    pub controller: PiGains<T>,
    /// Symmetric output bound (N·m or N). `None` (the default): in a
    /// [`VelocityController`](crate::VelocityController) the mixer's limit
    /// for this channel (`τ̄max` or `F_max`, eqs. 13-14); for a channel used
    /// alone, no bound.
    #[cfg_attr(feature = "serde", serde(default))]
    pub output_limit: Option<T>,
    /// Which measurements to believe; default derived from the bound.
    #[cfg_attr(feature = "serde", serde(default))]
    pub plausibility: Plausibility<T>,
}

impl<T: RealField + Copy> PiConfig<T> {
    /// Which gain to name, and the bound it must stay below, when the PI
    /// loop sampled at `period` is unstable on the nominal plant. With
    /// `p = TkP/b`, `q = T²kI/b` its characteristic polynomial is
    /// `z² − (2 − p − q)z + 1 − p`, stable exactly when `2p + q < 4` (with
    /// `p, q > 0`, Jury's test); for bandwidth gains `ω_c T < 2(√2 − 1)`.
    pub(crate) fn sampling_limit(&self, kp: T, ki: T, period: T) -> Option<Error> {
        let (t, b) = (to_f64(period), to_f64(self.inertia));
        let (kp, ki) = (to_f64(kp), to_f64(ki));
        let (p, q) = (t * kp / b, t * t * ki / b);
        let (parameter, value, max) = match self.controller {
            PiGains::Bandwidth { omega_c } => (
                "omega_c",
                to_f64(omega_c),
                2.0 * (core::f64::consts::SQRT_2 - 1.0) / t,
            ),
            // kP alone cannot fix it: the bound on kI with kP as it is
            // (or, if kP is too large as well, the bound at kP → 0)
            PiGains::Explicit { .. } if q >= 4.0 => {
                let room = if p < 2.0 { 4.0 - 2.0 * p } else { 4.0 };
                ("ki", ki, room * b / (t * t))
            }
            PiGains::Explicit { .. } => ("kp", kp, (4.0 - q) * b / (2.0 * t)),
        };
        (2.0 * p + q >= 4.0).then_some(Error::new(
            parameter,
            ErrorKind::TooFastForPeriod {
                value,
                max,
                period: t,
            },
        ))
    }
}

/// PI law `u = kP·e + kI·∫e` with conditional-integration anti-windup.
///
/// # Discrete form
/// At sample `k`, with `eₖ = rₖ − yₖ`, the integral is advanced by the
/// backward rectangle rule `Iₖ = Iₖ₋₁ + T·eₖ` and `uₖ = kP·eₖ + kI·Iₖ`,
/// bounded to `±output_limit`.
///
/// # Anti-windup
/// Conditional integration (also called clamping): when the applied input
/// differs from the command and the error pushes the command further the same
/// way, the sample's increment is dropped, so the integral stops growing
/// while the actuator is saturated and unwinds as soon as the error turns.
/// Whatever the data, the integral term stays within `|kI·∫e| ≤ 2·limit`.
///
/// # Implausible measurements
/// A measurement outside the channel's [`Plausibility`] is a fault like a
/// NaN one: the state holds, the last applied input is repeated, and
/// [`Faults::implausible`] is set.
///
/// # Example
/// ```
/// use adrc::{Channel, Pi, PiConfig, PiGains};
///
/// let mut pi = Pi::new(
///     &PiConfig::<f64> {
///         inertia: 0.2, // J, kg·m²
///         controller: PiGains::Explicit { kp: 12.0, ki: 6.0 },
///         output_limit: Some(24.17), // N·m
///         plausibility: Default::default(),
///     },
///     0.01, // s
/// )?;
/// let out = pi.step(1.0, 0.0);
/// assert!((out.output - (12.0 + 6.0 * 0.01)).abs() < 1e-12);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi<T> {
    kp: T,
    ki: T,
    period: T,
    limit: T,
    /// largest `|∫e|`: `2·limit/kI`
    integral_max: T,
    /// largest plausible change per sample, and `|y|`
    max_step: T,
    max_abs: T,
    integral: T,
    /// how far the input fell short of what the last commit took as
    /// applied, when an actuator reported it (see [`Pi::fell_short`]);
    /// zero otherwise
    shortfall: T,
    last: T,
    /// last accepted measurement (zero when built), and how far the next
    /// may be from it: `max_step` after an accepted sample, one more
    /// `max_step` for every sample rejected since
    last_y: T,
    window: T,
    /// the error of the last sample that ran
    last_error: T,
    /// what [`Channel::set_inertia`] rebuilds from: the inertia, the gain
    /// specification and the configured step (`None`: derived)
    inertia: T,
    gains: PiGains<T>,
    configured_step: Option<T>,
}

impl<T: RealField + Copy> Pi<T> {
    /// Validates `config` and builds the law at rest for the sample period
    /// `period` (s).
    ///
    /// # Errors
    /// Those of [`PiGains::resolve`]; a non-finite or non-positive `period`
    /// or `output_limit`; [`ErrorKind::TooFastForPeriod`] naming `omega_c`,
    /// `kp` or `ki` when the sampled tracking-error dynamics on the nominal
    /// plant, `[[1 − T²kI/b, T(1 − TkP/b)], [−TkI/b, 1 − TkP/b]]` in
    /// `[∫e, e]`, are unstable (gains too high for the period), with the
    /// bound that would be accepted.
    pub fn new(config: &PiConfig<T>, period: T) -> Result<Self, Error> {
        Self::build(config, period, None)
    }

    /// [`new`](Self::new) inside a composed controller whose mixer bounds
    /// this channel by `outer`: the default bound, and one a configured bound
    /// may not exceed.
    pub(crate) fn build(config: &PiConfig<T>, period: T, outer: Option<T>) -> Result<Self, Error> {
        let (kp, ki) = config.controller.resolve(config.inertia)?;
        let period = positive("period", period)?;
        let limit = output_limit(config.output_limit, outer)?;
        if let Some(e) = config.sampling_limit(kp, ki, period) {
            return Err(e);
        }
        let huge = T::max_value().unwrap_or(T::one());
        let finite_or = |x: T| if x.is_finite() { x } else { huge };
        let four: T = convert(4.0);
        // the default window: what four times the full input can do in a
        // period, and never less than 1e-6 (rad/s or m/s), below which a
        // real sensor's own resolution would lock the channel out
        let derived = if limit < huge {
            finite_or(four * limit * period / config.inertia).max(convert(1e-6))
        } else {
            huge
        };
        // a bounded channel needs `2·limit/kI` finite: its integral bound,
        // and the integral a bumpless reset sets
        let two_limit: T = convert::<f64, T>(2.0) * limit;
        if limit < huge && !(two_limit / ki).is_finite() {
            // the smallest kI, and for bandwidth gains the ω_c giving it
            let min_ki = to_f64(two_limit) / f64::MAX;
            let (name, value, min) = match config.controller {
                PiGains::Bandwidth { omega_c } => (
                    "omega_c",
                    to_f64(omega_c),
                    nalgebra::ComplexField::sqrt(min_ki / to_f64(config.inertia)),
                ),
                PiGains::Explicit { .. } => ("ki", to_f64(ki), min_ki),
            };
            let kind = ErrorKind::OutOfRange {
                value,
                min,
                max: f64::MAX,
            };
            return Err(Error::new(name, kind));
        }
        let check = |name, v: Option<T>, default: T| match v {
            Some(v) => positive(name, v),
            None => Ok(default),
        };
        let max_step = check("max_step", config.plausibility.max_step, derived)?;
        Ok(Self {
            kp,
            ki,
            period,
            limit,
            integral_max: finite_or(convert::<f64, T>(2.0) * limit / ki),
            max_step,
            max_abs: check("max_abs", config.plausibility.max_abs, huge)?,
            integral: T::zero(),
            shortfall: T::zero(),
            last: T::zero(),
            // built at rest: the first measurement is judged from zero, so
            // garbage on it cannot become the speed later samples are
            // judged from
            last_y: T::zero(),
            window: max_step,
            last_error: T::zero(),
            inertia: config.inertia,
            gains: config.controller,
            configured_step: config.plausibility.max_step,
        })
    }

    /// The law rebuilt for a new inertia (same period, bound and gain
    /// specification), with this one's state carried over and the integral
    /// shifted so that `kI·∫e + kP·e` is unchanged at the last error.
    pub(crate) fn with_inertia(&self, inertia: T) -> Result<Self, Error> {
        let huge = T::max_value().unwrap_or(T::one());
        let config = PiConfig {
            inertia,
            controller: self.gains,
            output_limit: Some(self.limit),
            plausibility: Plausibility {
                max_step: self.configured_step,
                max_abs: (self.max_abs < huge).then_some(self.max_abs),
            },
        };
        let mut next = Self::build(&config, self.period, None)?;
        let e = self.last_error;
        next.integral = bound(
            (self.ki * self.integral + (self.kp - next.kp) * e) / next.ki,
            next.integral_max,
        );
        (next.last, next.last_y, next.last_error) = (self.last, self.last_y, e);
        next.window = if self.window > self.max_step {
            self.window
        } else {
            next.max_step
        };
        Ok(next)
    }

    /// Proportional gain `kP`.
    #[must_use]
    pub fn kp(&self) -> T {
        self.kp
    }

    /// Integral gain `kI`.
    #[must_use]
    pub fn ki(&self) -> T {
        self.ki
    }

    /// The integral `∫e` accumulated so far.
    #[must_use]
    pub fn integral(&self) -> T {
        self.integral
    }

    /// The PI terms plus `offset`, for this law and for ADRC (which passes
    /// `offset = −x̂₂`).
    #[inline]
    pub(crate) fn propose_with(&self, r: T, y: T, offset: T, disturbance: T) -> ChannelOutput<T> {
        let error = r - y;
        // one test for the usual sample: a finite error needs a finite
        // reference and measurement (or it overflowed, a fault as well), and
        // the comparisons fail for a NaN; the flags are sorted out only when
        // it fails
        let usual =
            error.is_finite() && (y - self.last_y).abs() <= self.window && y.abs() <= self.max_abs;
        let mut faults = Faults::default();
        if !usual {
            faults.reference = !r.is_finite();
            faults.measurement = !y.is_finite();
            faults.implausible = !faults.measurement && !self.plausible(y);
            faults.numeric = !faults.any();
        }
        if usual {
            let integral_state = bound(self.integral + self.period * error, self.integral_max);
            let proportional = self.kp * error;
            let integral = self.ki * integral_state;
            let command = offset + proportional + integral;
            // the bounded integral is finite unless the error overflowed,
            // and then so is not the command: one check covers both
            if command.is_finite() {
                let output = bound(command, self.limit);
                return ChannelOutput {
                    reference: r,
                    measurement: y,
                    error,
                    proportional,
                    integral,
                    integral_state,
                    disturbance,
                    command,
                    output,
                    applied: output,
                    saturated: output != command,
                    faults,
                };
            }
            faults.numeric = true;
        }
        ChannelOutput::hold(r, y, (self.integral, disturbance), self.last, faults)
    }

    /// Records `applied` into `out` and advances the integral; returns the
    /// sanitized applied input, or `None` for a faulted sample.
    #[inline]
    pub(crate) fn commit_with(&mut self, out: &mut ChannelOutput<T>, applied: T) -> Option<T> {
        if out.faults.any() {
            if out.faults.measurement || out.faults.implausible {
                self.window += self.max_step;
            }
            return None;
        }
        self.last_y = out.measurement;
        self.last_error = out.error;
        self.window = self.max_step;
        // what acted, within the channel's bound: the mixer's round trip
        // may put it an ulp beyond
        let applied = if applied.is_finite() {
            bound(applied, self.limit)
        } else {
            out.output
        };
        out.applied = applied;
        out.saturated = applied != out.command;
        // a shortfall the actuator reported for the last period is taken to
        // last into this one, and counts as saturation
        let excess = out.command - applied + self.shortfall;
        let zero = T::zero();
        self.shortfall = zero;
        let winding = (excess > zero && out.error > zero) || (excess < zero && out.error < zero);
        if !winding {
            self.integral = out.integral_state;
        }
        self.last = applied;
        Some(applied)
    }

    /// The input the last commit applied (held on a fault).
    #[inline]
    pub(crate) fn last(&self) -> T {
        self.last
    }

    /// The input of the last commit fell short of what it was taken to be
    /// by `shortfall` (input units), an actuator reports: the next commit
    /// counts it as saturation, and holds the integral when it pushes the
    /// way of the error, as conditional integration holds it for a
    /// saturated mix (one period late: what acts is reported only after).
    #[inline]
    pub(crate) fn fell_short(&mut self, shortfall: T) {
        self.shortfall = shortfall;
    }

    /// Whether a finite `y` lies within the plausibility limits: `|y|` within
    /// range, and within the window of the last accepted one.
    #[inline]
    fn plausible(&self, y: T) -> bool {
        y.abs() <= self.max_abs && (y - self.last_y).abs() <= self.window
    }

    /// Checks a bumpless reset's arguments against this law: finite, and
    /// `applied` within the bound.
    pub(crate) fn check_reset(&self, measurement: T, applied: T) -> Result<(), Error> {
        finite_pair(measurement, applied)?;
        if applied.abs() > self.limit {
            let l = to_f64(self.limit);
            return Err(Error::new(
                "applied",
                ErrorKind::OutOfRange {
                    value: to_f64(applied),
                    min: -l,
                    max: l,
                },
            ));
        }
        Ok(())
    }

    /// Sets the integral `∫e`, the input held on a fault and the last
    /// accepted measurement (used by both laws' bumpless resets, after
    /// [`check_reset`](Self::check_reset)).
    pub(crate) fn reset_to(&mut self, integral: T, applied: T, measurement: T) {
        self.integral = bound(integral, self.integral_max);
        self.shortfall = T::zero();
        self.last = applied;
        self.last_y = measurement;
        self.last_error = T::zero();
        self.window = self.max_step;
    }
}

impl<T: RealField + Copy> Channel<T> for Pi<T> {
    #[inline]
    fn propose(&self, reference: T, measurement: T) -> ChannelOutput<T> {
        self.propose_with(reference, measurement, T::zero(), T::zero())
    }

    #[inline]
    fn commit(&mut self, proposal: &mut ChannelOutput<T>, applied: T) {
        self.commit_with(proposal, applied);
    }

    fn period(&self) -> T {
        self.period
    }

    fn output_limit(&self) -> T {
        self.limit
    }

    /// Sets `∫e = applied / kI`, so that with a reference equal to the
    /// measurement the first output equals `applied`.
    fn reset(&mut self, measurement: T, applied: T) -> Result<(), Error> {
        self.check_reset(measurement, applied)?;
        self.reset_to(applied / self.ki, applied, measurement);
        Ok(())
    }

    fn set_inertia(&mut self, inertia: T) -> Result<(), Error> {
        *self = self.with_inertia(inertia)?;
        Ok(())
    }

    fn inertia(&self) -> T {
        self.inertia
    }
}

impl<T: RealField + Copy> ChannelConfig<T> for PiConfig<T> {
    type Channel = Pi<T>;

    fn build(&self, period: T, limit: T) -> Result<Pi<T>, Error> {
        Pi::build(self, period, Some(limit))
    }

    fn inertia(&self) -> T {
        self.inertia
    }
}

/// The channel bound: the configured one, else the mixer's (`outer`), else
/// none; a configured bound above the mixer's is refused.
pub(crate) fn output_limit<T: RealField + Copy>(
    configured: Option<T>,
    outer: Option<T>,
) -> Result<T, Error> {
    match (configured, outer) {
        (Some(l), Some(outer)) => {
            positive("output_limit", l)?;
            crate::error::within("output_limit", l, 1e-9, f64::MAX)?;
            if l > outer {
                return Err(Error::new(
                    "output_limit",
                    ErrorKind::OutOfRange {
                        value: to_f64(l),
                        min: 0.0,
                        max: to_f64(outer),
                    },
                ));
            }
            Ok(l)
        }
        (Some(l), None) => positive("output_limit", l)
            .and_then(|l| crate::error::within("output_limit", l, 1e-9, f64::MAX)),
        (None, Some(outer)) => Ok(outer),
        (None, None) => Ok(T::max_value().unwrap_or(T::one())),
    }
}

/// Run-time check of a bumpless reset's arguments.
pub(crate) fn finite_pair<T: RealField + Copy>(measurement: T, applied: T) -> Result<(), Error> {
    if !measurement.is_finite() {
        Err(Error::new("measurement", ErrorKind::NonFinite))
    } else if !applied.is_finite() {
        Err(Error::new("applied", ErrorKind::NonFinite))
    } else {
        Ok(())
    }
}
