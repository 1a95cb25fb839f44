//! Sensor noise as a datasheet gives it, turned into the bound the
//! worst-case certificates take.

use nalgebra::RealField;

use crate::error::{non_negative, Error};
#[cfg(doc)]
use crate::{ErrorKind, Load, Stochastic};

/// A sensor's measurement noise, as a datasheet states it: a bound, or an
/// RMS with the multiple of it that is taken as the bound. The worst-case
/// certificates take a bound ([`Load::measurement_noise`]) and the RMS
/// goal an RMS ([`Stochastic::noise_rms`]); this is the one place where
/// one is turned into the other, so that an RMS is never read as a bound.
///
/// ```
/// use adrc::Noise;
///
/// // a gyro of 0.01 rad/s RMS, bounded at 4 σ for the certificates
/// let gyro = Noise::Rms { sigma: 0.01, bound_sigmas: 4.0 };
/// assert_eq!(gyro.bound()?, 0.04);
/// assert_eq!(gyro.rms(), Some(0.01));
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum Noise<T> {
    /// A bound on `|n|` (rad/s or m/s) that the noise never exceeds.
    Bound(T),
    /// Noise of RMS `sigma` (rad/s or m/s), taken as bounded by
    /// `bound_sigmas·sigma`. Gaussian noise has no bound: 3σ is exceeded by
    /// 0.3 % of samples and 4σ by 0.006 %, so the certificates then hold
    /// for the samples within it; choose the multiple with that in mind.
    Rms {
        /// The RMS (rad/s or m/s).
        sigma: T,
        /// The multiple of `sigma` taken as the bound (at least 1, at most
        /// 10).
        bound_sigmas: T,
    },
}

impl<T: RealField + Copy> Noise<T> {
    /// The bound the worst-case certificates take (rad/s or m/s).
    ///
    /// # Errors
    /// A negative or non-finite value, and a `bound_sigmas` outside
    /// `[1, 10]` ([`ErrorKind::OutOfRange`]: a bound below the RMS cannot
    /// be, and one beyond 10σ is most likely a bound given as an RMS).
    pub fn bound(&self) -> Result<T, Error> {
        match *self {
            Noise::Bound(b) => non_negative("measurement_noise", b),
            Noise::Rms {
                sigma,
                bound_sigmas,
            } => {
                let sigma = non_negative("sigma", sigma)?;
                let k = crate::error::within("bound_sigmas", bound_sigmas, 1.0, 10.0)?;
                Ok(sigma * k)
            }
        }
    }

    /// The RMS (rad/s or m/s), for [`Stochastic::noise_rms`]; `None` for a
    /// bound, which says nothing of it.
    #[must_use]
    pub fn rms(&self) -> Option<T> {
        match *self {
            Noise::Bound(_) => None,
            Noise::Rms { sigma, .. } => Some(sigma),
        }
    }
}
