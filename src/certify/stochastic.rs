//! The expected (RMS) tracking error of one channel's loop as it runs,
//! under a random disturbance and random measurement noise: an H2 norm,
//! computed exactly from a discrete Lyapunov equation.
//!
//! # The model
//! The disturbance (input units, as in eqs. 3-4) is a random walk at the
//! samples: its mean over a period moves by independent zero-mean steps of
//! variance `q²T` (`q` its rate's spectral level, input units/√s; a
//! Wiener disturbance of intensity `q²`, sampled). The measured velocity
//! carries white noise of RMS `σ`, independent from sample to sample. With
//! the plant `b_p ẏ = u + d` held over the period and the controller as it
//! runs (eqs. 17-21 discretized, its integral including the current
//! error), the state `x = [y, x̂₁, x̂₂ − d̄, Iₖ₋₁]` (reference 0) obeys
//! `xₖ₊₁ = A xₖ + G wₖ`, `w = [Δd̄, n]`: every input is white, so the
//! stationary covariance solves `P = A P Aᵀ + G W Gᵀ` and the RMS of the
//! true tracking error is `√P₁₁`. A disturbance that wanders without
//! bound leaves a stationary error because of the integral action.
//!
//! The equation is solved as the 16 × 16 linear system `(I − A ⊗ A) vec P =
//! vec(G W Gᵀ)` by LU with partial pivoting in f64, and refused when the
//! loop is not stable or the solution is not a covariance.

use nalgebra::{RealField, SMatrix, SVector};

use super::round_up;
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;
use crate::error::{non_negative, positive, Error, ErrorKind};
use crate::math::to_f64;

/// Stochastic inputs of one channel, for its RMS tracking error.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Stochastic<T> {
    /// Spectral level of the disturbance's rate (N·m/√s or N/√s): the
    /// disturbance is a random walk whose steps over a period `T` have RMS
    /// `disturbance_rate·√T`.
    pub disturbance_rate: T,
    /// RMS of the measurement noise (rad/s or m/s), white at the samples.
    /// An RMS, not a bound: the worst-case certificates take a bound
    /// (`Load::measurement_noise`), for which three or four times the RMS
    /// is usual.
    pub noise_rms: T,
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The stationary RMS of this channel's tracking error (rad/s or m/s)
    /// at `period` (s) on a robot of true inertia `inertia` (the controller
    /// keeps its own), under the random disturbance and noise of `inputs`
    /// (module docs of `src/certify/stochastic.rs`). Rounded up. With a
    /// declared actuator the loop has its delay and lag states, and the
    /// variance is summed along its impulse responses (`actuated.rs`).
    ///
    /// # Example
    /// ```
    /// use adrc::{Stochastic, VelocityConfig};
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let inputs = Stochastic { disturbance_rate: 0.5, noise_rms: 0.0012 };
    /// let rms = config.angular.rms_error(config.period, 0.2, &inputs)?;
    /// assert!(rms > 0.0);
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration at `period`, a non-positive inertia,
    /// negative or non-finite inputs, a loop that is not stable at that
    /// inertia ([`ErrorKind::UnstableDiscretization`]), and a solution that
    /// overflows.
    pub fn rms_error(&self, period: T, inertia: T, inputs: &Stochastic<T>) -> Result<T, Error> {
        let bp = to_f64(positive("inertia", inertia)?);
        let q = to_f64(non_negative("disturbance_rate", inputs.disturbance_rate)?);
        let sigma = to_f64(non_negative("noise_rms", inputs.noise_rms)?);
        if !self.actuator.is_ideal() {
            return round_up(super::actuated::rms(self, period, bp, q, sigma)?);
        }
        let eso = Eso::new(&self.eso(), period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        let [b, t, kp, ki, l1, l2] = [self.inertia, period, kp, ki, l1, l2].map(to_f64);
        let rms = rms(b, bp, t, kp, ki, l1, l2, q, sigma)?;
        round_up(rms)
    }
}

type M4 = SMatrix<f64, 4, 4>;

/// The stationary RMS of `y` (module docs), in f64.
#[allow(clippy::too_many_arguments)]
fn rms(
    b: f64,
    bp: f64,
    t: f64,
    kp: f64,
    ki: f64,
    l1: f64,
    l2: f64,
    q: f64,
    sigma: f64,
) -> Result<f64, Error> {
    let (bc, bq) = (t / b, t / bp);
    // u + d = −(x̂₂ − d̄) + kP(−y − n) + kI(I₋₁ − T y − T n), and the
    // observer's x̂₂ + u = kP e + kI I
    let pi_y = -kp - ki * t;
    let pi_n = -kp - ki * t;
    #[rustfmt::skip]
    let a = M4::new(
        1.0 + bq * pi_y, 0.0,      -bq,  bq * ki,
        bc * pi_y + l1,  1.0 - l1, 0.0,  bc * ki,
        l2,              -l2,      1.0,  0.0,
        -t,              0.0,      0.0,  1.0,
    );
    // columns: the disturbance's step, the noise
    let g = SMatrix::<f64, 4, 2>::new(0.0, bq * pi_n, 0.0, bc * pi_n + l1, -1.0, l2, 0.0, -t);
    let w = SMatrix::<f64, 2, 2>::new(q * q * t, 0.0, 0.0, sigma * sigma);
    let source = g * w * g.transpose();
    if !(a.iter().all(|x| x.is_finite()) && source.iter().all(|x| x.is_finite())) {
        return Err(Error::new("gains", ErrorKind::NonFinite));
    }
    let radius = a
        .complex_eigenvalues()
        .iter()
        .map(|z| nalgebra::ComplexField::hypot(z.re, z.im))
        .fold(0.0, f64::max);
    if radius.is_nan() || radius >= 1.0 {
        return Err(Error::new(
            "inertia",
            ErrorKind::UnstableDiscretization {
                spectral_radius: radius,
            },
        ));
    }
    // (I − A ⊗ A) vec P = vec S, column-major vec
    let mut k = SMatrix::<f64, 16, 16>::identity();
    for i in 0..4 {
        for j in 0..4 {
            for r in 0..4 {
                for c in 0..4 {
                    // (A P Aᵀ)_{ij} = Σ A_ir P_rc A_jc
                    k[(i + 4 * j, r + 4 * c)] -= a[(i, r)] * a[(j, c)];
                }
            }
        }
    }
    let s = SVector::<f64, 16>::from_iterator(source.iter().copied());
    let p = k
        .lu()
        .solve(&s)
        .ok_or(Error::new("gains", ErrorKind::NonFinite))?;
    let var = p[0];
    if !(var.is_finite() && var >= 0.0) {
        return Err(Error::new("gains", ErrorKind::NonFinite));
    }
    Ok(nalgebra::ComplexField::sqrt(var))
}
