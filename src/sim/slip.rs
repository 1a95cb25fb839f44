//! The slip-estimating planner correction the paper compares against in
//! Section 4.2 (its reference 15).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// An extended Kalman filter for a unicycle with longitudinal slip `α` and
/// angular slip `β`:
/// `ẋ = (1−α)v cos θ`, `ẏ = (1−α)v sin θ`, `θ̇ = (1−β)ω`, with the state
/// `[x, y, θ, α, β]` corrected from pose measurements. The planner's
/// commands are divided by `(1 − α̂)` and `(1 − β̂)`
/// ([`compensate`](Self::compensate)), so that the slipping robot drives
/// what the planner asked for.
///
/// Process noise `10⁻⁶` on the pose and `3·10⁻⁴` on each slip, pose
/// measurement noise `8.3·10⁻⁴` (m², rad²), initial covariance `10⁻³`;
/// the slip estimates are held in `[−0.5, 0.8]` so the division stays
/// bounded.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipEkf {
    x: SVector<f64, 5>,
    p: SMatrix<f64, 5, 5>,
    q: SMatrix<f64, 5, 5>,
    r: Matrix3<f64>,
}

impl SlipEkf {
    /// A filter starting at the pose `(x m, y m, θ rad)` with no slip.
    #[must_use]
    pub fn new(pose: (f64, f64, f64)) -> Self {
        let mut q = SMatrix::<f64, 5, 5>::identity() * 1e-6;
        q[(3, 3)] = 3e-4;
        q[(4, 4)] = 3e-4;
        Self {
            x: SVector::from([pose.0, pose.1, pose.2, 0.0, 0.0]),
            p: SMatrix::identity() * 1e-3,
            q,
            r: Matrix3::identity() * 8.3e-4,
        }
    }

    /// Prediction over `dt` s with the commanded `v` (m/s) and `ω`
    /// (rad/s), forward Euler.
    pub fn predict(&mut self, v: f64, w: f64, dt: f64) {
        let (th, a, b) = (self.x[2], self.x[3], self.x[4]);
        let (s, c) = th.sin_cos();
        self.x[0] += dt * (1.0 - a) * v * c;
        self.x[1] += dt * (1.0 - a) * v * s;
        self.x[2] += dt * (1.0 - b) * w;
        let mut f = SMatrix::<f64, 5, 5>::identity();
        f[(0, 2)] = -dt * (1.0 - a) * v * s;
        f[(0, 3)] = -dt * v * c;
        f[(1, 2)] = dt * (1.0 - a) * v * c;
        f[(1, 3)] = -dt * v * s;
        f[(2, 4)] = -dt * w;
        self.p = f * self.p * f.transpose() + self.q;
    }

    /// Correction with a measured pose `(x m, y m, θ rad)`; the heading
    /// innovation is wrapped to `(−π, π]`.
    pub fn correct(&mut self, pose: (f64, f64, f64)) {
        let z = Vector3::new(pose.0, pose.1, pose.2);
        let h = SMatrix::<f64, 3, 5>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 });
        let mut y = z - h * self.x;
        y[2] = y[2].sin().atan2(y[2].cos());
        let s = h * self.p * h.transpose() + self.r;
        if let Some(si) = s.try_inverse() {
            let k = self.p * h.transpose() * si;
            self.x += k * y;
            self.p = (SMatrix::<f64, 5, 5>::identity() - k * h) * self.p;
        }
        self.x[3] = self.x[3].clamp(-0.5, 0.8);
        self.x[4] = self.x[4].clamp(-0.5, 0.8);
    }

    /// The slip estimates `(α̂, β̂)` (dimensionless).
    #[must_use]
    pub fn slip(&self) -> (f64, f64) {
        (self.x[3], self.x[4])
    }

    /// A planner command `(v m/s, ω rad/s)` scaled up for the estimated
    /// slip: `(v/(1 − α̂), ω/(1 − β̂))`.
    #[must_use]
    pub fn compensate(&self, command: (f64, f64)) -> (f64, f64) {
        (command.0 / (1.0 - self.x[3]), command.1 / (1.0 - self.x[4]))
    }
}
