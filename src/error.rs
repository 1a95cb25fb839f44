//! The one error type of the crate.

use core::fmt;

/// Why a parameter was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ErrorKind {
    /// The value is NaN or infinite.
    NonFinite,
    /// The value must be strictly positive.
    NonPositive,
    /// The continuous-time loop or observer built from these gains is not
    /// asymptotically stable (its matrix is not Hurwitz).
    NotHurwitz,
    /// The discrete-time recursion actually run at the sample period is
    /// unstable: its spectral radius (reported) is not below one.
    UnstableDiscretization {
        /// Spectral radius of the discrete error dynamics.
        spectral_radius: f64,
    },
    /// The sampled loop is stable, but its slowest mode decays too slowly
    /// for the float type the controller runs in: by `decay = 1 − ρ` per
    /// sample (`ρ` the spectral radius), below `min_decay`, four machine
    /// epsilons of the type. The running controller's own rounding moves
    /// each state by up to about one epsilon of its size per sample (an
    /// integral's increment below half an ulp of it is lost), so it cannot
    /// be trusted to realise the certified pole. Run the controller in
    /// f64, or tune the slow mode faster.
    BeyondPrecision {
        /// `1 − ρ`: how much the slowest mode decays per sample.
        decay: f64,
        /// The least decay the float type is trusted to realise.
        min_decay: f64,
    },
    /// Two parts that must agree do not.
    Mismatch,
    /// The value lies outside the range the crate accepts (a physically
    /// meaningful range, or one that keeps the arithmetic from overflowing).
    OutOfRange {
        /// The value given.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// The value is above the largest the crate accepts, where zero is
    /// accepted too (a count, a share).
    AtMost {
        /// The value given.
        value: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// The value is finite and in range, but together with the rest of the
    /// configuration it describes no tracked robot: the typical slip of a
    /// unit (a radius for a diameter, centimetres for metres, `1/m` for
    /// `m`).
    Implausible {
        /// What it implies, in words with its unit.
        what: &'static str,
        /// The implied value.
        value: f64,
        /// The smallest plausible value (zero where only an upper bound is
        /// checked).
        min: f64,
        /// The largest plausible value.
        max: f64,
        /// The likely slip.
        hint: &'static str,
    },
    /// The gain makes the recursion that actually runs at the sample period
    /// unstable, though the continuous loop may be stable: it must stay
    /// below `max` at this period (with the other gains as configured).
    TooFastForPeriod {
        /// The value given.
        value: f64,
        /// The bound it must stay below at this period.
        max: f64,
        /// The sample period (s).
        period: f64,
    },
    /// The configuration declares something the certificates do not model
    /// (an actuator delay or lag): they refuse rather than certify another
    /// loop than the one that runs.
    Unmodelled {
        /// What is not modelled, in words.
        reason: &'static str,
    },
    /// The loop is too ill-conditioned to certify: the residual of its
    /// Schur form, relative to its slowest decay rate (reported), is
    /// beyond the `1e-8` the certificates allow for. A nearby gain or
    /// inertia is usually certified.
    IllConditioned {
        /// The residual over the slowest decay rate.
        residual: f64,
    },
    /// A sample period longer than the 1 s a velocity loop allows, most
    /// likely a rate in Hz or a period in milliseconds: the message gives
    /// both readings in seconds.
    NotSeconds {
        /// The value given.
        value: f64,
    },
    /// A piece of an inertia range is too wide for its small-gain bound:
    /// the loop gain from the inertia's deviation (reported) is not below
    /// one. Split the range into more pieces, or narrow it.
    RangeTooWide {
        /// `r·g_{ζw}` of the widest piece (see `InertiaRange`).
        loop_gain: f64,
    },
    /// No tuning on the tuner's grid meets every constraint: the one that
    /// fails, the best figure the others allow and what was required, in the
    /// constraint's unit ([`Constraint::unit`]). For `Motors` and `Noise`,
    /// the smallest share of the motor limit any tuning takes (required:
    /// below 1, and at most the request's `noise_share`); for
    /// `ErrorTarget`, the smallest certified `|e|` of the channel named
    /// (rad/s or m/s) against its target; for `InertiaRange`, the range's
    /// ratio `max/min`, over which no tuning of the grid is certified (and
    /// `required` the same ratio); for `DelayMargin`, `PhaseMargin` and
    /// `GainMargin`, the largest margin any tuning of the channel named has
    /// over its whole inertia range (s, degrees, dB) against the request's
    /// requirement.
    Infeasible {
        /// The constraint no tuning meets.
        constraint: Constraint,
        /// The best that can be had.
        best: f64,
        /// What the request requires, in the same unit.
        required: f64,
        /// For `Motors`: where the motors go in the tuning that asks the
        /// least of them, per channel and term, and the largest load that
        /// some tuning carries; `None` for the other constraints.
        budget: Option<MotorBudget>,
    },
    /// A logged run does not excite the channel enough to identify it
    /// ([`Identifier`](crate::Identifier)): the parameter names what is
    /// missing (`samples`, `applied`, `measured`, ...).
    NotExcited {
        /// What the data lack, in words.
        reason: &'static str,
    },
}

/// A refused configuration or run-time argument: which parameter, and why.
///
/// `channel` is filled in by composed controllers (`"angular"` or
/// `"linear"`) so that an error in a two-channel configuration says where it
/// is.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Error {
    /// The channel the parameter belongs to, when the error comes from a
    /// composed controller.
    pub channel: Option<&'static str>,
    /// The parameter's name as it appears in the configuration.
    pub parameter: &'static str,
    /// Why it was refused.
    pub kind: ErrorKind,
}

impl Error {
    pub(crate) const fn new(parameter: &'static str, kind: ErrorKind) -> Self {
        Self {
            channel: None,
            parameter,
            kind,
        }
    }

    pub(crate) fn in_channel(mut self, channel: &'static str) -> Self {
        self.channel = Some(channel);
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(channel) = self.channel {
            write!(f, "{channel} channel: ")?;
        }
        let p = self.parameter;
        match self.kind {
            ErrorKind::NonFinite => write!(f, "`{p}` is not finite"),
            ErrorKind::NonPositive => write!(f, "`{p}` must be strictly positive"),
            ErrorKind::NotHurwitz => write!(
                f,
                "`{p}` does not give an asymptotically stable continuous-time loop"
            ),
            ErrorKind::UnstableDiscretization { spectral_radius } => write!(
                f,
                "`{p}` gives an unstable discrete-time recursion at this sample period \
                 (spectral radius {spectral_radius:.6} >= 1)"
            ),
            ErrorKind::BeyondPrecision { decay, min_decay } => write!(
                f,
                "`{p}` gives a sampled loop whose slowest mode decays by {decay:.3e} per \
                 sample, below the {min_decay:.3e} this float type's rounding can realise; \
                 run the controller in f64 or make the slow mode faster"
            ),
            ErrorKind::Mismatch => write!(f, "`{p}` differs between parts that must agree"),
            // a range from zero is of positive values: zero is refused
            ErrorKind::OutOfRange {
                value,
                min: 0.0,
                max,
            } => write!(
                f,
                "`{p}` = {value} is outside the accepted range (0, {max}]"
            ),
            ErrorKind::OutOfRange { value, min, max } => write!(
                f,
                "`{p}` = {value} is outside the accepted range [{min}, {max}]"
            ),
            ErrorKind::AtMost { value, max } => write!(
                f,
                "`{p}` = {value} is above the accepted range [0, {max}]"
            ),
            ErrorKind::Implausible {
                what,
                value,
                min: 0.0,
                max,
                hint,
            } => write!(
                f,
                "`{p}` is implausible: {what} would be {value:.4} (at most {max} is plausible); {hint}"
            ),
            ErrorKind::Implausible {
                what,
                value,
                min,
                max,
                hint,
            } => write!(
                f,
                "`{p}` is implausible: {what} would be {value:.4} (from {min} to {max} is \
                 plausible); {hint}"
            ),
            ErrorKind::TooFastForPeriod { value, max, period } => write!(
                f,
                "`{p}` = {value} makes the loop unstable at the sample period {period} s: \
                 at this period it must be below {}",
                round_down(max)
            ),
            ErrorKind::IllConditioned { residual } => write!(
                f,
                "`{p}` is too ill-conditioned to certify: the residual of its Schur form is \
                 {residual:e} of its slowest decay rate, beyond 1e-8; a nearby gain or \
                 inertia will usually do"
            ),
            ErrorKind::Unmodelled { reason } => {
                write!(f, "`{p}` cannot be certified: {reason}")
            }
            ErrorKind::NotSeconds { value } => write!(
                f,
                "`{p}` = {value} is longer than the 1 s a velocity loop allows: the period is \
                 in seconds (as a rate in Hz, {value} would be a period of {} s; as \
                 milliseconds, {} s)",
                1.0 / value,
                value / 1000.0
            ),
            ErrorKind::RangeTooWide { loop_gain } => write!(
                f,
                "`{p}`: a piece of the inertia range is too wide to certify (small-gain loop \
                 gain {loop_gain} is not below 1); split the range into more pieces"
            ),
            ErrorKind::Infeasible {
                constraint,
                best,
                required,
                budget,
            } => {
                infeasible(f, p, constraint, best, required)?;
                match budget {
                    Some(b) => write!(f, "; in the tuning that asks the least of them, {b}"),
                    None => Ok(()),
                }
            }
            ErrorKind::NotExcited { reason } => {
                write!(f, "the data do not identify the channel (`{p}`): {reason}")
            }
        }
    }
}

impl core::error::Error for Error {}

/// What no tuning meets, in words with units.
fn infeasible(
    f: &mut fmt::Formatter<'_>,
    p: &str,
    constraint: Constraint,
    best: f64,
    required: f64,
) -> fmt::Result {
    let unit = constraint.unit();
    write!(f, "`{p}` cannot be met: ")?;
    match constraint {
        Constraint::Motors => write!(
            f,
            "every tuning asks the motors for more than they have (the least share of the \
             motor limit: {best:.4}, which must stay below {required})"
        ),
        Constraint::Noise => write!(
            f,
            "every tuning lets the noise take more of the motors than allowed (the least \
             share: {best:.4}; allowed: {required})"
        ),
        Constraint::InertiaRange => write!(
            f,
            "no tuning is certified over an inertia range of ratio {best:.4} max/min; \
             narrow the range"
        ),
        Constraint::Period => write!(
            f,
            "the bandwidths are at the end of what the period allows ({best} against {required})"
        ),
        Constraint::ErrorTarget => write!(
            f,
            "the least certified error is {best:.6}, the target {required} (rad/s for the \
             angular channel, m/s for the linear one)"
        ),
        Constraint::DelayMargin | Constraint::PhaseMargin | Constraint::GainMargin => write!(
            f,
            "no tuning has the {constraint:?} required over the whole inertia range: the \
             largest is {best:.4} {unit}, {required:.4} {unit} required (short by {:.4} \
             {unit}); lower the requirement, narrow the inertia range or raise the loop rate",
            required - best
        ),
    }
}

/// One channel's part of the motors' certified worst case, as shares of
/// the motor limit (`W/limit`, the terms of `W_F/F_max + W_τ/τ̄max`), each
/// term the worst over the channel's inertia range. Kept in f32 so that
/// the error stays small (it is returned by value, without allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ChannelBudget {
    /// The channel's limit: the yaw torque `τ̄max` (N·m) or the force
    /// `F_max` (N) of the two tracks together (eq. 14).
    pub limit: f32,
    /// The disturbance's bound `sup |d|` itself, which the controller must
    /// cancel whatever its gains (share).
    pub bound: f32,
    /// The further input the disturbance's jumps and drift take while the
    /// observer catches up, from rest (share).
    pub transient: f32,
    /// The measurement noise's part (share).
    pub noise: f32,
    /// The initial errors' part (share).
    pub initial: f32,
}

impl ChannelBudget {
    /// The disturbance's whole part: `bound + transient` (share).
    #[must_use]
    pub fn disturbance(&self) -> f32 {
        self.bound + self.transient
    }

    /// All of it: disturbance, noise and initial errors (share).
    #[must_use]
    pub fn total(&self) -> f32 {
        self.disturbance() + self.noise + self.initial
    }
}

/// Where the motors go when no tuning keeps them from saturating: each
/// channel's terms in the tuning that asks the least of them, and the
/// largest factor on the disturbance classes that a tuning of the grid
/// carries.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MotorBudget {
    /// The angular channel (shares of `τ̄max`).
    pub angular: ChannelBudget,
    /// The linear channel (shares of `F_max`).
    pub linear: ChannelBudget,
    /// A factor `s` on both channels' disturbances (bounds, jumps and rates
    /// alike; the noise and initial errors as requested) that the motors
    /// carry without saturating, rounded down: in an infeasible request's
    /// error, the largest of any tuning of the grid that meets the noise
    /// share; in a [`Tuning`](crate::Tuning), that tuning's. Each term is
    /// the worst over the range taken apart, so it is on the safe side of
    /// the certificate. 0 when the noise and initial errors alone take the
    /// motors; infinite when there is no disturbance.
    pub load_scale: f32,
}

impl fmt::Display for MotorBudget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pc = |x: f32| 100.0 * x;
        for (i, (name, unit, limit, c)) in [
            ("angular", "N·m", "yaw torque", &self.angular),
            ("linear", "N", "force", &self.linear),
        ]
        .into_iter()
        .enumerate()
        {
            if i > 0 {
                write!(f, "; ")?;
            }
            write!(
                f,
                "the {name} channel's disturbance takes {:.0} % of the motors before any \
                 noise or initial error ({:.1} {unit} of the {:.1} {unit} {limit}: its bound \
                 {:.0} %, its jumps and drift while the observer catches up {:.0} %), its \
                 noise {:.1} % and its initial errors {:.1} %",
                pc(c.disturbance()),
                c.disturbance() * c.limit,
                c.limit,
                pc(c.bound),
                pc(c.transient),
                pc(c.noise),
                pc(c.initial),
            )?;
        }
        if self.load_scale == f32::INFINITY {
            write!(f, "; there is no disturbance to scale")
        } else if self.load_scale > 0.0 {
            write!(
                f,
                "; with the disturbances scaled by {:.3} (bounds, jumps and rates alike) and \
                 the same noise and initial errors, the motors would carry them",
                self.load_scale
            )
        } else {
            write!(f, "; the noise and initial errors alone take the motors")
        }
    }
}

/// `x > 0` rounded down to four significant digits, for a bound a user
/// reads: every value below the printed number is below `x`.
fn round_down(x: f64) -> f64 {
    use nalgebra::ComplexField;
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let scale = 10f64.powi(3 - ComplexField::floor(ComplexField::log10(x)) as i32);
    ComplexField::floor(x * scale) / scale
}

/// A velocity loop's sample period: finite, within `[10⁻⁶, 1]` s, and a
/// longer one named as the likely unit slip (Hz or ms).
pub(crate) fn period<T: nalgebra::RealField + Copy>(value: T) -> Result<T, Error> {
    let t = positive("period", value)?;
    if t > nalgebra::convert(1.0) {
        let value = crate::math::to_f64(t);
        return Err(Error::new("period", ErrorKind::NotSeconds { value }));
    }
    within("period", t, 1e-6, 1.0)
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive<T: nalgebra::RealField + Copy>(
    parameter: &'static str,
    value: T,
) -> Result<T, Error> {
    if !value.is_finite() {
        Err(Error::new(parameter, ErrorKind::NonFinite))
    } else if value <= T::zero() {
        Err(Error::new(parameter, ErrorKind::NonPositive))
    } else {
        Ok(value)
    }
}

/// Checks that `value` is finite and within `[min, max]`.
pub(crate) fn within<T: nalgebra::RealField + Copy>(
    parameter: &'static str,
    value: T,
    min: f64,
    max: f64,
) -> Result<T, Error> {
    if !value.is_finite() {
        return Err(Error::new(parameter, ErrorKind::NonFinite));
    }
    // compared in `T`, so that a bound such as 0.01 rounds as the value does
    let v = crate::math::to_f64(value);
    if value < nalgebra::convert(min) || value > nalgebra::convert(max) {
        Err(Error::new(
            parameter,
            ErrorKind::OutOfRange { value: v, min, max },
        ))
    } else {
        Ok(value)
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative<T: nalgebra::RealField + Copy>(
    parameter: &'static str,
    value: T,
) -> Result<T, Error> {
    if !value.is_finite() {
        Err(Error::new(parameter, ErrorKind::NonFinite))
    } else if value < T::zero() {
        Err(Error::new(parameter, ErrorKind::NonPositive))
    } else {
        Ok(value)
    }
}

/// A gain that must be positive for the loop to be Hurwitz: a zero or
/// negative value is reported as [`ErrorKind::NotHurwitz`].
pub(crate) fn stabilizing<T: nalgebra::RealField + Copy>(
    parameter: &'static str,
    value: T,
) -> Result<T, Error> {
    match positive(parameter, value) {
        Err(e) if e.kind == ErrorKind::NonPositive => {
            Err(Error::new(parameter, ErrorKind::NotHurwitz))
        }
        r => r,
    }
}

/// A constraint of the tuning problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Constraint {
    /// The motors' limit: a faster tuning would ask the tracks for more
    /// torque than they have (disturbance, initial errors and noise).
    Motors,
    /// The noise share: a faster observer would put more noise into the
    /// tracks than allowed.
    Noise,
    /// The sample period: the bandwidths are at the end of what the
    /// recursion accepts at this period.
    Period,
    /// The inertia range: a faster tuning is unstable or cannot be
    /// certified somewhere in the range.
    InertiaRange,
    /// The error targets of [`Goal::MeetError`](crate::Goal::MeetError).
    ErrorTarget,
    /// The delay margin required of every channel over its inertia range
    /// ([`MarginRequirements`](crate::MarginRequirements)): a faster tuning
    /// withstands less delay.
    DelayMargin,
    /// The phase margin required over the inertia range.
    PhaseMargin,
    /// The gain margin (up and down) required over the inertia range.
    GainMargin,
}

impl Constraint {
    /// The unit of the figures an [`ErrorKind::Infeasible`] reports for
    /// this constraint (`""` for dimensionless shares and ratios).
    #[must_use]
    pub fn unit(&self) -> &'static str {
        match self {
            Constraint::DelayMargin => "s",
            Constraint::PhaseMargin => "°",
            Constraint::GainMargin => "dB",
            Constraint::Period => "rad/s",
            _ => "",
        }
    }
}

/// The inertia of a channel: finite, within `[10⁻¹², 10¹²]` (kg or
/// kg·m²), so that no product with a gain or a period leaves the float
/// type's normal range.
pub(crate) fn inertia<T: nalgebra::RealField + Copy>(b: T) -> Result<T, Error> {
    positive("inertia", b).and_then(|b| within("inertia", b, 1e-12, 1e12))
}
