//! Linear-velocity estimate from wheel encoders and an accelerometer
//! (Section 5: the robot measures `v` this way).

use nalgebra::{convert, RealField};

use crate::error::{positive, within, Error};

/// Plain-data configuration of a [`VelocityKalman`].
///
/// Accepted ranges keep every product finite in f32 and f64: a period up to
/// 10 s, noise levels from 10⁻⁹ to 10³ (m/s² or m/s).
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
    /// Largest believable `|acceleration|` (m/s²); larger readings are
    /// skipped like NaN ones. Default 50 m/s² (about 5 g), at most 10⁶.
    #[cfg_attr(feature = "serde", serde(default))]
    pub max_acceleration: Option<T>,
}

/// Innovations beyond this many standard deviations are refused.
const GATE: f64 = 10.0;

/// Consecutive refused encoder readings after which the filter restarts on
/// the encoders: the estimate, not the encoders, has gone wrong.
const RESTART_AFTER: u32 = 3;

/// A scalar Kalman filter for `v`: predicted with the measured longitudinal
/// acceleration, corrected with the encoders' track speed.
///
/// ```text
/// predict:  v⁻ = v + T·a,           P⁻ = P + (T·σ_a)²
/// correct:  K = P⁻/(P⁻ + σ_e²),     v = v⁻ + K (v_enc − v⁻),   P = (1 − K) P⁻
/// ```
///
/// # Bad data
/// A non-finite acceleration, or one beyond `max_acceleration`, skips the
/// prediction's input (the estimate is held, its variance grows, up to its
/// starting value). A non-finite encoder speed skips the correction, and so
/// does one whose innovation exceeds ten standard deviations of
/// `P⁻ + σ_e²`; after three such refusals in a row the filter restarts on
/// the encoder reading, so no input sequence can leave it stuck once valid
/// data returns. The estimate is always finite.
///
/// # Example
/// ```
/// use adrc::{KalmanConfig, VelocityKalman};
///
/// let config = KalmanConfig {
///     period: 0.01_f64,
///     accel_noise: 0.0098,
///     encoder_noise: 0.01,
///     max_acceleration: None,
/// };
/// let mut kf = VelocityKalman::new(&config)?;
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
    max_acceleration: T,
    /// the starting variance, also the largest
    p_max: T,
    v: T,
    p: T,
    refused: u32,
}

impl<T: RealField + Copy> VelocityKalman<T> {
    /// Validates and starts at `v = 0` with a large variance.
    ///
    /// # Errors
    /// A non-finite, non-positive or out-of-range parameter.
    pub fn new(config: &KalmanConfig<T>) -> Result<Self, Error> {
        let ranged = |name, v, max| positive(name, v).and_then(|v| within(name, v, 1e-9, max));
        let period =
            positive("period", config.period).and_then(|v| within("period", v, 0.0, 10.0))?;
        let sa = ranged("accel_noise", config.accel_noise, 1e3)?;
        let se = ranged("encoder_noise", config.encoder_noise, 1e3)?;
        let max_acceleration = match config.max_acceleration {
            Some(a) => positive("max_acceleration", a)
                .and_then(|a| within("max_acceleration", a, 0.0, 1e6))?,
            None => convert(50.0),
        };
        let q = period * sa * period * sa;
        let p0 = se * se * convert::<f64, T>(1e4);
        Ok(Self {
            period,
            q,
            r: se * se,
            max_acceleration,
            p_max: p0,
            v: T::zero(),
            p: p0,
            refused: 0,
        })
    }

    /// One sample: measured acceleration (m/s²) and encoder speed (m/s).
    /// Returns the new estimate.
    pub fn update(&mut self, acceleration: T, encoder_speed: T) -> T {
        if acceleration.is_finite() && acceleration.abs() <= self.max_acceleration {
            let v = self.v + self.period * acceleration;
            if v.is_finite() {
                self.v = v;
            }
        }
        self.p = (self.p + self.q).min(self.p_max);
        if encoder_speed.is_finite() {
            let innovation = encoder_speed - self.v;
            let s = self.p + self.r;
            let gate: T = convert(GATE);
            if innovation * innovation <= gate * gate * s {
                let k = self.p / s;
                self.v += k * innovation;
                self.p *= T::one() - k;
                self.refused = 0;
            } else if self.refused + 1 >= RESTART_AFTER {
                self.v = encoder_speed;
                self.p = self.r;
                self.refused = 0;
            } else {
                self.refused += 1;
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

    /// Restarts at `v` (a non-finite `v` is ignored).
    pub fn reset(&mut self, v: T) {
        if v.is_finite() {
            self.v = v;
            self.refused = 0;
        }
    }
}
