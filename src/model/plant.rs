//! The saturated scalar channel used as a simulation model (eqs. 15-16).

use nalgebra::{convert, RealField};

use crate::error::{positive, Error, ErrorKind};

/// Plain-data configuration of a [`SaturatedScalarPlant`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PlantConfig<T> {
    /// Inertia of the channel (the paper's `b`): `J` (kg·m²) or `m` (kg).
    pub inertia: T,
    /// Actuator bound `τ̄max` or `F_max` (N·m or N); `None` for no
    /// saturation (the paper's `τ̄max = +∞`).
    pub input_limit: Option<T>,
    /// Gauss-Legendre panels per [`advance`](SaturatedScalarPlant::advance)
    /// used to integrate the disturbance (at least 1).
    pub panels: u32,
}

/// What one [`SaturatedScalarPlant::advance`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advance<T> {
    /// `sat(u, u_max)`, the input that acted (N·m or N).
    pub applied: T,
    /// Mean disturbance over the period, `(1/h)∫d` (N·m or N): the value the
    /// sampled observer can at best estimate.
    pub mean_disturbance: T,
}

/// `ẏ = (sat(u, u_max) + d(t))/b` (eqs. 15-16), advanced exactly over a
/// sample period with `u` held (eq. 27).
///
/// With the input held the solution is
/// `y(t + h) = y(t) + (sat(u)·h + ∫ₜ^{t+h} d)/b`: the only approximation is the
/// integral of the disturbance, done with three-point Gauss-Legendre on
/// `panels` equal panels (exact for polynomials up to degree five on each
/// panel; for a disturbance that jumps inside a panel the error is at most
/// the jump height times the panel width, divided by `b`). No state is
/// stiff here: the stiffness of Section 4.1 lives in the observer, which the
/// zero-order-hold [`Eso`](crate::Eso) handles exactly, so plant and
/// observer can be stepped together at any period.
///
/// # Example
/// ```
/// use adrc::{PlantConfig, SaturatedScalarPlant};
///
/// let mut plant = SaturatedScalarPlant::new(
///     &PlantConfig { inertia: 0.2_f64, input_limit: Some(5.0), panels: 4 },
///     0.0,
/// )?;
/// // 10 N·m is clipped to 5 N·m; the disturbance adds 1 N·m: ω̇ = 30 rad/s²
/// let step = plant.advance(10.0, 0.0, 0.1, |_t| 1.0);
/// assert_eq!((step.applied, step.mean_disturbance), (5.0, 1.0));
/// assert!((plant.output() - 3.0).abs() < 1e-12);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaturatedScalarPlant<T> {
    b: T,
    limit: Option<T>,
    panels: u32,
    y: T,
}

impl<T: RealField + Copy> SaturatedScalarPlant<T> {
    /// Validates `config` and starts at output `y0`.
    ///
    /// # Errors
    /// Non-finite or non-positive `inertia` or `input_limit`, `panels == 0`, or a
    /// non-finite `y0`.
    pub fn new(config: &PlantConfig<T>, y0: T) -> Result<Self, Error> {
        let limit = match config.input_limit {
            Some(l) => Some(positive("input_limit", l)?),
            None => None,
        };
        if config.panels == 0 {
            return Err(Error::new("panels", ErrorKind::NonPositive));
        }
        if !y0.is_finite() {
            return Err(Error::new("y0", ErrorKind::NonFinite));
        }
        Ok(Self {
            b: positive("inertia", config.inertia)?,
            limit,
            panels: config.panels,
            y: y0,
        })
    }

    /// Output `y` (rad/s or m/s).
    #[must_use]
    pub fn output(&self) -> T {
        self.y
    }

    /// Sets the output.
    pub fn set_output(&mut self, y: T) {
        self.y = y;
    }

    /// `sat(u, u_max)` (eq. 12); a non-finite `u` acts as zero.
    #[must_use]
    pub fn saturate(&self, u: T) -> T {
        if !u.is_finite() {
            return T::zero();
        }
        match self.limit {
            Some(l) => u.clamp(-l, l),
            None => u,
        }
    }

    /// Holds `u` over `[t, t + h]` against the disturbance `d` (input units,
    /// a function of time in s); returns the input that acted and the mean
    /// disturbance over the period.
    pub fn advance(&mut self, u: T, t: T, h: T, mut d: impl FnMut(T) -> T) -> Advance<T> {
        let applied = self.saturate(u);
        let half: T = convert(0.5);
        let node: T = convert::<f64, T>(0.6).sqrt();
        let (w_out, w_mid): (T, T) = (convert(5.0 / 9.0), convert(8.0 / 9.0));
        let width = h / convert::<f64, T>(f64::from(self.panels));
        let mut integral = T::zero();
        for i in 0..self.panels {
            let centre = t + width * (convert::<f64, T>(f64::from(i)) + half);
            let r = width * half * node;
            integral +=
                (d(centre - r) * w_out + d(centre) * w_mid + d(centre + r) * w_out) * width * half;
        }
        self.y += (applied * h + integral) / self.b;
        Advance {
            applied,
            mean_disturbance: integral / h,
        }
    }
}
