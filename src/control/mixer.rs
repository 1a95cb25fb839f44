//! From force and torque to left and right track torques (eqs. 9-14).

use nalgebra::{convert, RealField};

use crate::error::{positive, within, Error};
use crate::math::bound;

/// What to give up when a track's motor cannot deliver its share.
///
/// Per-track clipping is the paper's eq. 12. It is the simplest, but when
/// one track saturates both the applied force and the applied torque change,
/// and in a hard turn at speed most of the turning torque can be lost. The
/// other two policies choose what to keep:
///
/// | policy | keeps | gives up |
/// |---|---|---|
/// | [`PerTrack`](Self::PerTrack) | each track's own command up to its limit | both `F` and `τ`, in no particular proportion |
/// | [`YawPriority`](Self::YawPriority) | the turning torque `τ` (up to `τ̄max`) | forward force first |
/// | [`Proportional`](Self::Proportional) | the ratio `τ/F` (the commanded curvature of the push) | both magnitudes, scaled by one factor |
///
/// Yaw priority suits path following in tight spaces (heading errors are
/// what make a tracked robot leave its path); proportional scaling keeps the
/// direction of the command and so the shape of the manoeuvre, at the cost of
/// slowing both loops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum SaturationPolicy {
    /// Clip each track to `±τ_max` independently (eq. 12).
    #[default]
    PerTrack,
    /// Clip `τ` to `±τ̄max`, then shrink `F` until both tracks fit.
    YawPriority,
    /// Scale `F` and `τ` by one factor so that the larger track fits.
    Proportional,
}

/// Plain-data geometry and limits of a [`TrackMixer`].
///
/// The accepted ranges keep every product in the mixer far from overflow
/// in f32 and f64 and cover any tracked robot: sprocket diameter 1 mm to
/// 10 m, track spacing 1 cm to 100 m, motor torque from 10⁻⁶ to 10⁶ N·m.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MixerConfig<T> {
    /// Diameter `d` (m) of the sprocket that drives each track (the paper's
    /// "track height"): a track torque `τᵢ` pushes with `Fᵢ = 2τᵢ/d`
    /// (eq. 9). Not the radius: entering the radius doubles every force the
    /// mixer assumes.
    pub sprocket_diameter: T,
    /// Distance `D` between the two tracks' centre lines (m).
    pub track_spacing: T,
    /// Torque limit `τ_max` of each track motor, at the sprocket (N·m).
    pub torque_limit: T,
    /// Saturation policy; default [`SaturationPolicy::PerTrack`] (eq. 12).
    #[cfg_attr(feature = "serde", serde(default))]
    pub policy: SaturationPolicy,
}

impl<T: RealField + Copy> MixerConfig<T> {
    /// Geometry that yields the given channel limits `F_max = 4τ_max/d` and
    /// `τ̄max = 2Dτ_max/d` (eqs. 13-14) for a chosen sprocket diameter `d`:
    /// the paper reports only the two limits for its robot.
    #[must_use]
    pub fn from_limits(force_limit: T, torque_limit: T, sprocket_diameter: T) -> Self {
        let two: T = convert(2.0);
        let four: T = convert(4.0);
        Self {
            sprocket_diameter,
            track_spacing: two * torque_limit / force_limit,
            torque_limit: force_limit * sprocket_diameter / four,
            policy: SaturationPolicy::PerTrack,
        }
    }
}

/// Result of one [`TrackMixer::mix`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct MixOutput<T> {
    /// Left track torque `τ_l` (N·m), within `±τ_max`.
    pub left: T,
    /// Right track torque `τ_r` (N·m), within `±τ_max`.
    pub right: T,
    /// Force the two track torques apply, `F = 2(τ_r + τ_l)/d` (N).
    pub force: T,
    /// Yaw torque they apply, `τ = D(τ_r − τ_l)/d` (N·m).
    pub torque: T,
    /// The left track's torque differs from its unsaturated value (eq. 11).
    pub left_saturated: bool,
    /// The right track's torque differs from its unsaturated value (eq. 10).
    pub right_saturated: bool,
    /// A non-finite force or torque was given and replaced by zero.
    pub invalid_input: bool,
}

/// Maps the channels' force `F` and yaw torque `τ` to track torques with
/// saturation, and back.
///
/// Unsaturated (eqs. 10-11): `τ_r = ½(F d/2 + τ d/D)`,
/// `τ_l = ½(F d/2 − τ d/D)`. Inverse: `F = 2(τ_r + τ_l)/d`,
/// `τ = D(τ_r − τ_l)/d`. Channel limits (eqs. 13-14): `|F| ≤ 4τ_max/d`,
/// `|τ| ≤ 2Dτ_max/d`.
///
/// # Example
/// ```
/// use adrc::{MixerConfig, TrackMixer};
///
/// let mixer = TrackMixer::new(&MixerConfig::<f64>::from_limits(83.33, 24.17, 0.06))?;
/// let out = mixer.mix(10.0, 2.0);
/// assert!((out.force - 10.0).abs() < 1e-12 && (out.torque - 2.0).abs() < 1e-12);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackMixer<T> {
    diameter: T,
    spacing: T,
    /// `d/4`, `d/(2D)`, `2/d`, `D/d`: the factors of eqs. 10-11 and their
    /// inverse, computed once
    common: T,
    differential: T,
    force_per_torque: T,
    torque_per_torque: T,
    limit: T,
    policy: SaturationPolicy,
    /// the largest `|F|` or `|τ|` whose track torques cannot overflow
    overflow: T,
}

impl<T: RealField + Copy> TrackMixer<T> {
    /// Validates the geometry.
    ///
    /// # Errors
    /// A non-finite `sprocket_diameter`, `track_spacing` or `torque_limit`
    /// ([`ErrorKind::NonFinite`](crate::ErrorKind::NonFinite)), a zero or
    /// negative one ([`ErrorKind::NonPositive`](crate::ErrorKind::NonPositive)),
    /// or one outside the ranges of [`MixerConfig`]
    /// ([`ErrorKind::OutOfRange`](crate::ErrorKind::OutOfRange)).
    pub fn new(config: &MixerConfig<T>) -> Result<Self, Error> {
        let ranged =
            |name, value, min, max| positive(name, value).and_then(|v| within(name, v, min, max));
        let d = ranged("sprocket_diameter", config.sprocket_diameter, 1e-3, 10.0)?;
        let spacing = ranged("track_spacing", config.track_spacing, 1e-2, 100.0)?;
        // tracks more than 100 sprocket diameters apart: a unit slip
        let ratio = crate::math::to_f64(spacing / d);
        if ratio > 100.0 {
            return Err(Error::new(
                "track_spacing",
                crate::error::ErrorKind::Implausible {
                    what: "the track spacing, in sprocket diameters,",
                    value: ratio,
                    min: 0.0,
                    max: 100.0,
                    hint: "both lengths are in metres",
                },
            ));
        }
        let two: T = convert(2.0);
        let (common, differential) = (d / convert::<f64, T>(4.0), d / (two * spacing));
        // a sum of two products by at most the larger factor stays finite
        let huge = T::max_value().unwrap_or(T::one());
        let overflow = huge / (convert::<f64, T>(4.0) * common.max(differential));
        Ok(Self {
            diameter: d,
            spacing,
            common,
            differential,
            overflow,
            force_per_torque: two / d,
            torque_per_torque: spacing / d,
            limit: ranged("torque_limit", config.torque_limit, 1e-6, 1e6)?,
            policy: config.policy,
        })
    }

    /// Largest force the tracks can apply, `F_max = 4τ_max/d` (eq. 13), N.
    #[must_use]
    pub fn force_limit(&self) -> T {
        convert::<f64, T>(4.0) * self.limit / self.diameter
    }

    /// Largest yaw torque, `τ̄max = 2Dτ_max/d` (eq. 14), N·m.
    #[must_use]
    pub fn torque_limit(&self) -> T {
        convert::<f64, T>(2.0) * self.spacing * self.limit / self.diameter
    }

    /// Distance `D` between the tracks, m.
    #[must_use]
    pub fn spacing(&self) -> T {
        self.spacing
    }

    /// Per-motor torque limit `τ_max`, N·m.
    #[must_use]
    pub fn motor_limit(&self) -> T {
        self.limit
    }

    /// The saturation policy.
    #[must_use]
    pub fn policy(&self) -> SaturationPolicy {
        self.policy
    }

    /// Unsaturated `(left, right)` track torques of eqs. 10-11.
    #[must_use]
    pub fn tracks(&self, force: T, torque: T) -> (T, T) {
        let (common, differential) = self.split(force, torque);
        (common - differential, common + differential)
    }

    /// `(F, τ)` applied by the track torques `(left, right)`:
    /// `F = 2(τ_r + τ_l)/d`, `τ = D(τ_r − τ_l)/d`.
    #[must_use]
    #[inline]
    pub fn applied(&self, left: T, right: T) -> (T, T) {
        (
            (right + left) * self.force_per_torque,
            (right - left) * self.torque_per_torque,
        )
    }

    /// Track torques for `force` (N) and `torque` (N·m), saturated by the
    /// policy, with the force and torque they really apply. A non-finite
    /// force or torque is replaced by zero and flagged.
    #[must_use]
    #[inline]
    pub fn mix(&self, force: T, torque: T) -> MixOutput<T> {
        if force.is_finite() && torque.is_finite() {
            // finite inputs whose track torques would overflow are scaled
            // down together first: only their direction matters then, and
            // the proportional policy would make `∞·0` of them
            let size = force.abs().max(torque.abs());
            let s = if size > self.overflow {
                self.overflow / size
            } else {
                T::one()
            };
            self.mix_finite(force * s, torque * s, false)
        } else {
            self.mix_finite(T::zero(), T::zero(), true)
        }
    }

    #[inline]
    fn mix_finite(&self, force: T, torque: T, invalid_input: bool) -> MixOutput<T> {
        let lim = self.limit;
        let (common, differential) = self.split(force, torque);
        let (l0, r0) = (common - differential, common + differential);
        // every branch ends within ±τ_max, whatever the rounding
        let fit = |l: T, r: T| (bound(l, lim), bound(r, lim));
        let (left, right) = match self.policy {
            SaturationPolicy::PerTrack => fit(l0, r0),
            SaturationPolicy::YawPriority => {
                let differential = bound(differential, lim);
                let common = bound(common, lim - differential.abs());
                fit(common - differential, common + differential)
            }
            SaturationPolicy::Proportional => {
                let peak = l0.abs().max(r0.abs());
                if peak > lim {
                    let k = lim / peak;
                    fit(l0 * k, r0 * k)
                } else {
                    (l0, r0)
                }
            }
        };
        let (force, torque) = self.applied(left, right);
        MixOutput {
            left,
            right,
            force,
            torque,
            left_saturated: left != l0,
            right_saturated: right != r0,
            invalid_input,
        }
    }

    /// `(common, differential)` parts of the track torques:
    /// `τ_r = common + differential`, `τ_l = common − differential`.
    #[inline]
    fn split(&self, force: T, torque: T) -> (T, T) {
        (force * self.common, torque * self.differential)
    }
}
