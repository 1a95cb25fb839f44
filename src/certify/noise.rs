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

use nalgebra::RealField;

use crate::certify::modal::{M4, R4, V4};
use crate::certify::round_up;
use crate::control::adrc::AdrcConfig;
use crate::error::Error;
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
    /// [`NoiseGains`]): upper bounds for the loop with the gains this
    /// configuration gives in `T` (`kP`, `kI`, the observer's `l₁`, `l₂`),
    /// its inertia and `period`, each taken exactly into f64. Everything
    /// after that, `Φ_d − I` included, is computed in f64, and the gains
    /// are rounded up into `T`. A declared actuator's loop is certified by
    /// [`ActuatedLoop::noise_gains`](crate::ActuatedLoop::noise_gains).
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
    /// Those of [`sampled_loop`](Self::sampled_loop), a loop that is not
    /// stable at `period`
    /// ([`ErrorKind::UnstableDiscretization`](crate::ErrorKind::UnstableDiscretization)),
    /// and one whose slowest mode decays too slowly for `T` to realise
    /// ([`ErrorKind::BeyondPrecision`](crate::ErrorKind::BeyondPrecision):
    /// see [`SampledLoop`](crate::SampledLoop)'s precision).
    pub fn noise_gains(&self, period: T) -> Result<NoiseGains<T>, Error> {
        if !self.actuator.is_ideal() {
            return self.actuated_loop(period)?.noise_gains();
        }
        let sampled = self.sampled_loop(period)?;
        let lp = sampled.lp()?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let f = to_f64::<T>;
        let (kp, ki, t, b) = (f(kp), f(ki), f(period), f(self.inertia));
        // Φ_d from Φ_d − I, which is formed in f64 from the parameters: Φ_d
        // rounded to `T` first would lose the digits of a slow loop's decay
        let phi = sampled.delta() + M4::identity();
        let eso = crate::control::eso::Eso::new(&self.eso(), period)?;
        let (l1, l2) = eso.discrete_gains();
        let b0 = V4::new(t * t * kp / b, t * kp / b, -f(l1), -f(l2));
        let b1 = V4::new(-t, 0.0, 0.0, 0.0);
        let start = b0 + phi * b1;
        let c_u = R4::new(ki, kp, 0.0, 1.0);
        let c_e = R4::new(0.0, 1.0, 0.0, 0.0);
        let [u, e] = sampled.sequence(&lp, &[(c_u, start), (c_e, start)], None, 2)?;
        // h₀ = c B₁ + D: −T kI − kP for the input, 0 for the error
        let direct = (t * ki + kp).abs();
        let up = |x: f64| x * (1.0 + 1e-12);
        Ok(NoiseGains {
            input: round_up(up(direct + u.l1))?,
            error: round_up(up(e.l1))?,
        })
    }
}
