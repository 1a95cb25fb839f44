//! Total disturbances (Assumption 2.3) and what is known about them.
//!
//! A disturbance here is a function of time that is zero before `t = 0`, so
//! a non-zero `d(0)` counts as a jump at `t = 0`: that is how the loop sees
//! it when it starts from rest.

use nalgebra::{convert, RealField};

use crate::error::{non_negative, positive, Error};
use crate::math::to_f64;

/// What is known about a disturbance: the constants of Assumption 2.3 and
/// a little more. Units are input units (N·m or N) and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Profile<T> {
    /// `sup_{t≥0} |d(t)|`; `None` when unbounded (a ramp).
    pub magnitude: Option<T>,
    /// Bound on `|D⁺d|` away from the jumps (N·m/s or N/s).
    pub rate: T,
    /// Largest jump height, the jump at `t = 0` included.
    pub jump: T,
    /// Shortest time between two jumps: `None` when there are fewer than
    /// two, `Some(0)` when they may come arbitrarily close.
    pub dwell: Option<T>,
    /// Total variation over `t ≥ 0` (the jump at 0 included), which bounds
    /// `‖D⁺d‖₁`; `None` when infinite.
    pub variation: Option<T>,
}

impl<T: RealField + Copy> Profile<T> {
    /// The tightest class of [`DisturbanceClass`] that contains the
    /// disturbance, or `None` when none does (jumps that may coincide, on top
    /// of a non-zero rate).
    ///
    /// No jumps: [`BoundedRate`](DisturbanceClass::BoundedRate). Jumps and no
    /// rate with finite variation:
    /// [`BoundedVariation`](DisturbanceClass::BoundedVariation). Otherwise
    /// [`RateAndJumps`](DisturbanceClass::RateAndJumps), with a dwell of
    /// 10⁹ s standing for "a single jump".
    #[must_use]
    pub fn class(&self) -> Option<DisturbanceClass<T>> {
        let zero = T::zero();
        if self.jump == zero {
            return Some(DisturbanceClass::BoundedRate { rate: self.rate });
        }
        if self.rate == zero {
            if let Some(variation) = self.variation {
                return Some(DisturbanceClass::BoundedVariation { variation });
            }
        }
        match self.dwell {
            None => Some(DisturbanceClass::RateAndJumps {
                rate: self.rate,
                jump: self.jump,
                dwell: convert(1e9),
            }),
            Some(dwell) if dwell > zero => Some(DisturbanceClass::RateAndJumps {
                rate: self.rate,
                jump: self.jump,
                dwell,
            }),
            Some(_) => None,
        }
    }
}

/// A total disturbance `d(t)` in input units, zero before `t = 0`.
pub trait Disturbance<T> {
    /// `d(t)` (N·m or N) at `t ≥ 0` (s).
    fn value(&self, t: T) -> T;

    /// What is known about it.
    fn profile(&self) -> Profile<T>;
}

impl<T, D: Disturbance<T> + ?Sized> Disturbance<T> for &D {
    fn value(&self, t: T) -> T {
        (**self).value(t)
    }

    fn profile(&self) -> Profile<T> {
        (**self).profile()
    }
}

/// `d(t) = value`: a jump at `t = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Constant<T> {
    /// The value (N·m or N).
    pub value: T,
}

impl<T: RealField + Copy> Disturbance<T> for Constant<T> {
    fn value(&self, _t: T) -> T {
        self.value
    }

    fn profile(&self) -> Profile<T> {
        let a = self.value.abs();
        Profile {
            magnitude: Some(a),
            rate: T::zero(),
            jump: a,
            dwell: None,
            variation: Some(a),
        }
    }
}

/// `d(t) = height` from `time` on.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Step<T> {
    /// When it happens (s).
    pub time: T,
    /// Its height (N·m or N).
    pub height: T,
}

impl<T: RealField + Copy> Disturbance<T> for Step<T> {
    fn value(&self, t: T) -> T {
        if t >= self.time {
            self.height
        } else {
            T::zero()
        }
    }

    fn profile(&self) -> Profile<T> {
        Constant { value: self.height }.profile()
    }
}

/// `d(t) = slope·(t − start)` from `start` on: unbounded, like the mass a
/// loading robot keeps picking up.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ramp<T> {
    /// When it starts (s).
    pub start: T,
    /// Its slope (N·m/s or N/s).
    pub slope: T,
}

impl<T: RealField + Copy> Disturbance<T> for Ramp<T> {
    fn value(&self, t: T) -> T {
        if t > self.start {
            self.slope * (t - self.start)
        } else {
            T::zero()
        }
    }

    fn profile(&self) -> Profile<T> {
        let flat = self.slope == T::zero();
        Profile {
            magnitude: flat.then(T::zero),
            rate: self.slope.abs(),
            jump: T::zero(),
            dwell: None,
            variation: flat.then(T::zero),
        }
    }
}

/// `d(t) = amplitude·sin(frequency·t + phase)`; a non-zero phase makes a
/// jump at `t = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Sine<T> {
    /// Amplitude (N·m or N).
    pub amplitude: T,
    /// Angular frequency (rad/s).
    pub frequency: T,
    /// Phase at `t = 0` (rad).
    pub phase: T,
}

impl<T: RealField + Copy> Disturbance<T> for Sine<T> {
    fn value(&self, t: T) -> T {
        self.amplitude * (self.frequency * t + self.phase).sin()
    }

    fn profile(&self) -> Profile<T> {
        let a = self.amplitude.abs();
        let quiet = a == T::zero();
        Profile {
            magnitude: Some(a),
            rate: a * self.frequency.abs(),
            jump: (self.amplitude * self.phase.sin()).abs(),
            dwell: None,
            variation: quiet.then(T::zero),
        }
    }
}

/// A periodic pulse: `height` during the first `width` seconds of every
/// `period`, from `delay` on; bumps or cleats under the tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PulseTrain<T> {
    /// Pulse height (N·m or N).
    pub height: T,
    /// Period (s), larger than `width`.
    pub period: T,
    /// Pulse width (s).
    pub width: T,
    /// Start of the first pulse (s).
    pub delay: T,
}

impl<T: RealField + Copy> Disturbance<T> for PulseTrain<T> {
    fn value(&self, t: T) -> T {
        if t < self.delay {
            return T::zero();
        }
        let phase = (t - self.delay) % self.period;
        if phase < self.width {
            self.height
        } else {
            T::zero()
        }
    }

    fn profile(&self) -> Profile<T> {
        let h = self.height.abs();
        Profile {
            magnitude: Some(h),
            rate: T::zero(),
            jump: h,
            dwell: Some(self.width.min(self.period - self.width)),
            variation: (h == T::zero()).then(T::zero),
        }
    }
}

/// Piecewise-constant friction: `levels[i]` from `times[i]` to
/// `times[i + 1]` (the last level for ever), zero before `times[0]`.
/// `times` must increase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionJumps<T, const N: usize> {
    /// When each level starts (s), increasing.
    pub times: [T; N],
    /// The levels (N·m or N).
    pub levels: [T; N],
}

impl<T: RealField + Copy, const N: usize> Disturbance<T> for FrictionJumps<T, N> {
    fn value(&self, t: T) -> T {
        let mut d = T::zero();
        for (&start, &level) in self.times.iter().zip(self.levels.iter()) {
            if t >= start {
                d = level;
            }
        }
        d
    }

    fn profile(&self) -> Profile<T> {
        let zero = T::zero();
        let (mut previous, mut jump, mut variation, mut magnitude) = (zero, zero, zero, zero);
        let mut dwell: Option<T> = None;
        for (i, &level) in self.levels.iter().enumerate() {
            let h = (level - previous).abs();
            jump = jump.max(h);
            variation += h;
            magnitude = magnitude.max(level.abs());
            previous = level;
            if i > 0 {
                let gap = self.times[i] - self.times[i - 1];
                dwell = Some(dwell.map_or(gap, |d| d.min(gap)));
            }
        }
        Profile {
            magnitude: Some(magnitude),
            rate: zero,
            jump,
            dwell,
            variation: Some(variation),
        }
    }
}

/// `a(t) + b(t)`.
///
/// Its profile adds magnitudes, rates and variations. Jumps of the two may
/// coincide, so heights add; when both parts jump, they may also come
/// arbitrarily close, so the dwell is then zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sum<A, B>(pub A, pub B);

impl<T: RealField + Copy, A: Disturbance<T>, B: Disturbance<T>> Disturbance<T> for Sum<A, B> {
    fn value(&self, t: T) -> T {
        self.0.value(t) + self.1.value(t)
    }

    fn profile(&self) -> Profile<T> {
        let (a, b) = (self.0.profile(), self.1.profile());
        let zero = T::zero();
        let dwell = match (a.jump > zero, b.jump > zero) {
            (true, true) => Some(zero),
            (true, false) => a.dwell,
            (false, true) => b.dwell,
            (false, false) => None,
        };
        let add = |x: Option<T>, y: Option<T>| Some(x? + y?);
        Profile {
            magnitude: add(a.magnitude, b.magnitude),
            rate: a.rate + b.rate,
            jump: a.jump + b.jump,
            dwell,
            variation: add(a.variation, b.variation),
        }
    }
}

/// A class of total disturbances (Assumption 2.3), by what is known of
/// their upper Dini derivative `D⁺d` (input units per second).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum DisturbanceClass<T> {
    /// `|D⁺d(t)| ≤ rate` for all `t` (the `L∞` case): continuous, rate
    /// limited disturbances such as ramps and sines. `d(0) = 0`.
    BoundedRate {
        /// Bound `M̄` on the rate (N·m/s or N/s).
        rate: T,
    },
    /// `‖D⁺d‖₁ ≤ variation` (the `L1` case): total variation bounded, so
    /// steps and pulses whose heights add up to at most `variation`.
    BoundedVariation {
        /// Bound `M̄` on the total variation (N·m or N).
        variation: T,
    },
    /// A rate-limited part plus jumps of bounded height, consecutive jumps
    /// at least `dwell` apart: friction jumps on a surface that also varies
    /// smoothly, or the paper's `sin(10t) + pulse(t)`.
    RateAndJumps {
        /// Bound on the rate of the continuous part (N·m/s or N/s).
        rate: T,
        /// Bound on each jump's height (N·m or N).
        jump: T,
        /// Minimum time between jumps (s).
        dwell: T,
    },
}

impl<T: RealField + Copy> DisturbanceClass<T> {
    pub(crate) fn validate(&self) -> Result<(), Error> {
        match *self {
            Self::BoundedRate { rate } => non_negative("rate", rate).map(|_| ()),
            Self::BoundedVariation { variation } => {
                non_negative("variation", variation).map(|_| ())
            }
            Self::RateAndJumps { rate, jump, dwell } => {
                non_negative("rate", rate)?;
                non_negative("jump", jump)?;
                positive("dwell", dwell).map(|_| ())
            }
        }
    }

    pub(crate) fn dwell(&self) -> Option<f64> {
        match *self {
            Self::RateAndJumps { dwell, .. } => Some(to_f64(dwell)),
            _ => None,
        }
    }
}
