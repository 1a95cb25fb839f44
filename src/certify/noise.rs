//! What measurement noise does to a channel: a bounded noise `|n| ≤ N` on
//! the measured velocity moves the input and the tracking error of the loop
//! as it runs by at most `N` times its peak-to-peak gains.
//!
//! The noise enters where the measurement does, in the error the PI acts on
//! and in the observer's innovation. In the sampled loop's state
//! `sₖ = [Iₖ, eₖ, x̃₁ₖ, x̃₂ₖ]` (eq. 27, with `eₖ` the true tracking error and
//! `Iₖ` the integral the controller keeps) one sample is
//!
//! ```text
//! sₖ₊₁ = Φ_d sₖ + B₀ nₖ + B₁ nₖ₊₁,   B₀ = [T²kP/b, TkP/b, −l₁, −l₂]ᵀ,
//!                                     B₁ = [−T, 0, 0, 0]ᵀ
//! uₖ = [kI, kP, 0, 1]·sₖ − d̄ₖ − kP nₖ
//! ```
//!
//! so the response of a quantity `c·s + D n` to the noise has the kernel
//! `h₀ = c B₁ + D`, `hₘ = c Φ_dᵐ⁻¹ (B₀ + Φ_d B₁)`, and its peak-to-peak gain
//! is `|h₀| + Σ|c Φ_dᵐ (B₀ + Φ_d B₁)|`, computed by the certificates'
//! machinery (an upper bound, in f64, rounded up).

use nalgebra::{Matrix4, RealField, RowVector4, Vector4};

use crate::certify::{round_up, ClosedLoop};
use crate::control::adrc::AdrcConfig;
use crate::error::{Error, ErrorKind};
use crate::math::to_f64;

/// Peak-to-peak gains from measurement noise, for the loop as it runs:
/// with `|n| ≤ N` the noise's share of `|u|` is at most `input·N` and of
/// `|e|` at most `error·N`, whatever the noise does within its bound.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NoiseGains<T> {
    /// Input per unit of noise (N·m per rad/s, or N per m/s).
    pub input: T,
    /// Tracking error per unit of noise.
    pub error: T,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The noise gains of this channel sampled at `period` (see
    /// [`NoiseGains`]).
    ///
    /// # Example
    /// ```
    /// use adrc::VelocityConfig;
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let gains = config.angular.noise_gains(config.period)?;
    /// // the paper's gyro: 0.07 °/s RMS; take four times that as the bound
    /// let n = 4.0 * 0.07_f64.to_radians();
    /// assert!(gains.input * n < 0.05 * 24.17); // under 5 % of τ̄max
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of [`sampled_loop`](Self::sampled_loop), and a loop that is
    /// not stable at `period` ([`ErrorKind::UnstableDiscretization`]).
    pub fn noise_gains(&self, period: T) -> Result<NoiseGains<T>, Error> {
        self.modelled()?;
        let sampled = self.sampled_loop(period)?;
        let rho = sampled.spectral_radius();
        if rho >= T::one() || !rho.is_finite() {
            let kind = ErrorKind::UnstableDiscretization {
                spectral_radius: to_f64(rho),
            };
            return Err(Error::new("gains", kind));
        }
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let f = to_f64::<T>;
        let (kp, ki, t, b) = (f(kp), f(ki), f(period), f(self.inertia));
        let phi: Matrix4<f64> = sampled.matrix().map(f);
        let eso = crate::control::eso::Eso::new(&self.eso(), period)?;
        let (l1, l2) = eso.discrete_gains();
        let b0 = Vector4::new(t * t * kp / b, t * kp / b, -f(l1), -f(l2));
        let b1 = Vector4::new(-t, 0.0, 0.0, 0.0);
        let start = b0 + phi * b1;
        let c_u = RowVector4::new(ki, kp, 0.0, 1.0);
        let c_e = RowVector4::new(0.0, 1.0, 0.0, 0.0);
        let delta = phi - Matrix4::identity();
        let block = |i, j| delta.fixed_view::<2, 2>(i, j).into_owned();
        let refuse = || Error::new("gains", ErrorKind::NonFinite);
        let [u, e] = ClosedLoop::block_norms(
            [block(0, 0), block(0, 2), block(2, 2)],
            true,
            &[(c_u, start), (c_e, start)],
            None,
        )
        .ok_or_else(refuse)?;
        // h₀ = c B₁ + D: −T kI − kP for the input, 0 for the error
        let direct = (t * ki + kp).abs();
        let up = |x: f64| x * (1.0 + 1e-12);
        Ok(NoiseGains {
            input: round_up(up(direct + u[0]))?,
            error: round_up(up(e[0]))?,
        })
    }
}
