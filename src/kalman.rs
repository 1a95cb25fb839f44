//! Linear-velocity estimate from wheel encoders and an accelerometer
//! (Section 5: the robot measures `v` this way).

use nalgebra::RealField;

use crate::error::{positive, Error};

/// Plain-data configuration of a [`VelocityKalman`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct KalmanConfig<T> {
    /// Sample period `T` (s).
    pub period: T,
    /// Accelerometer noise, RMS (m/s²); the paper's IMU: 0.0098.
    pub accel_noise: T,
    /// Encoder-speed noise, RMS (m/s): quantization plus the slip the
    /// encoders cannot see.
    pub encoder_noise: T,
}

/// A scalar Kalman filter for `v`: predicted with the measured longitudinal
/// acceleration, corrected with the encoders' track speed.
///
/// ```text
/// predict:  v⁻ = v + T·a,           P⁻ = P + (T·σ_a)²
/// correct:  K = P⁻/(P⁻ + σ_e²),     v = v⁻ + K (v_enc − v⁻),   P = (1 − K) P⁻
/// ```
///
/// A non-finite acceleration skips the prediction's input (the estimate is
/// held, its variance grows); a non-finite encoder speed skips the
/// correction. The estimate itself never becomes non-finite.
///
/// # Example
/// ```
/// use adrc::{KalmanConfig, VelocityKalman};
///
/// let mut kf = VelocityKalman::new(&KalmanConfig { period: 0.01_f64, accel_noise: 0.0098, encoder_noise: 0.01 })?;
/// for _ in 0..200 {
///     kf.update(0.0, 0.3); // steady at 0.3 m/s
/// }
/// assert!((kf.velocity() - 0.3).abs() < 1e-6);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityKalman<T> {
    period: T,
    q: T,
    r: T,
    v: T,
    p: T,
}

impl<T: RealField + Copy> VelocityKalman<T> {
    /// Validates and starts at `v = 0` with a large variance.
    ///
    /// # Errors
    /// A non-finite or non-positive parameter.
    pub fn new(config: &KalmanConfig<T>) -> Result<Self, Error> {
        let period = positive("period", config.period)?;
        let sa = positive("accel_noise", config.accel_noise)?;
        let se = positive("encoder_noise", config.encoder_noise)?;
        let q = period * sa * period * sa;
        Ok(Self {
            period,
            q,
            r: se * se,
            v: T::zero(),
            p: se * se * nalgebra::convert(1e4),
        })
    }

    /// One sample: measured acceleration (m/s²) and encoder speed (m/s).
    /// Returns the new estimate.
    pub fn update(&mut self, acceleration: T, encoder_speed: T) -> T {
        if acceleration.is_finite() {
            self.v += self.period * acceleration;
        }
        self.p += self.q;
        if encoder_speed.is_finite() {
            let k = self.p / (self.p + self.r);
            let v = self.v + k * (encoder_speed - self.v);
            if v.is_finite() {
                self.v = v;
                self.p *= T::one() - k;
            }
        }
        self.v
    }

    /// The estimate (m/s).
    #[must_use]
    pub fn velocity(&self) -> T {
        self.v
    }

    /// Its variance (m²/s²).
    #[must_use]
    pub fn variance(&self) -> T {
        self.p
    }

    /// Restarts at `v`.
    pub fn reset(&mut self, v: T) {
        if v.is_finite() {
            self.v = v;
        }
    }
}
