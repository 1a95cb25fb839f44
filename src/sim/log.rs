//! What a protocol run records at each controller sample.

use std::vec::Vec;

/// One run's samples, one entry per controller period, taken before the
/// controller's output is applied. The Section 4.2 protocol records only
/// `t` and `path`; the others stay empty there.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunLog {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// True positions `(x, y)` (m).
    pub path: Vec<(f64, f64)>,
    /// Reference positions `(x, y)` (m).
    pub reference: Vec<(f64, f64)>,
    /// `(reference, true)` yaw rate (rad/s).
    pub omega: Vec<(f64, f64)>,
    /// `(reference, true)` forward velocity (m/s).
    pub v: Vec<(f64, f64)>,
    /// The controller's disturbance estimates `(d̂_τ N·m, d̂_F N)` (zero for
    /// PI channels, which have no observer).
    pub d_hat: Vec<(f64, f64)>,
    /// The vehicle's mass (kg).
    pub mass: Vec<f64>,
}
