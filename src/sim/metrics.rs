//! The paper's metrics (eqs. 28-30) and two that a signed mean hides.

/// Position mean absolute error (eq. 28): the mean distance between
/// reference and actual positions sampled at the same instants (m).
#[must_use]
pub fn pmae(reference: &[(f64, f64)], actual: &[(f64, f64)]) -> f64 {
    let n = reference.len().min(actual.len());
    if n == 0 {
        return 0.0;
    }
    reference
        .iter()
        .zip(actual)
        .map(|(r, a)| (r.0 - a.0).hypot(r.1 - a.1))
        .sum::<f64>()
        / n as f64
}

/// Signed mean error (eqs. 29-30).
#[must_use]
pub fn mean_error(errors: &[f64]) -> f64 {
    if errors.is_empty() {
        0.0
    } else {
        errors.iter().sum::<f64>() / errors.len() as f64
    }
}

/// Root mean square.
#[must_use]
pub fn rms(errors: &[f64]) -> f64 {
    if errors.is_empty() {
        0.0
    } else {
        (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
    }
}

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// PMAE (m).
    pub pmae: f64,
    /// Signed mean of `ω_ref − ω` (rad/s).
    pub omega_mean: f64,
    /// Signed mean of `v_ref − v` (m/s).
    pub v_mean: f64,
    /// Mean absolute `ω` error (rad/s).
    pub omega_mae: f64,
    /// Mean absolute `v` error (m/s).
    pub v_mae: f64,
    /// RMS `ω` error (rad/s).
    pub omega_rms: f64,
    /// RMS `v` error (m/s).
    pub v_rms: f64,
}

impl Metrics {
    /// From sampled positions and velocity errors.
    #[must_use]
    pub fn new(
        reference: &[(f64, f64)],
        actual: &[(f64, f64)],
        omega_errors: &[f64],
        v_errors: &[f64],
    ) -> Self {
        let mae = |e: &[f64]| {
            if e.is_empty() {
                0.0
            } else {
                e.iter().map(|x| x.abs()).sum::<f64>() / e.len() as f64
            }
        };
        Self {
            pmae: pmae(reference, actual),
            omega_mean: mean_error(omega_errors),
            v_mean: mean_error(v_errors),
            omega_mae: mae(omega_errors),
            v_mae: mae(v_errors),
            omega_rms: rms(omega_errors),
            v_rms: rms(v_errors),
        }
    }
}

/// One field of [`Metrics`], to pick a table's quantity as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// [`Metrics::pmae`] (m).
    Pmae,
    /// [`Metrics::omega_mean`] (rad/s).
    OmegaMean,
    /// [`Metrics::v_mean`] (m/s).
    VMean,
    /// [`Metrics::omega_mae`] (rad/s).
    OmegaMae,
    /// [`Metrics::v_mae`] (m/s).
    VMae,
    /// [`Metrics::omega_rms`] (rad/s).
    OmegaRms,
    /// [`Metrics::v_rms`] (m/s).
    VRms,
}

impl Metrics {
    /// The value of one metric.
    #[must_use]
    pub fn get(&self, metric: Metric) -> f64 {
        match metric {
            Metric::Pmae => self.pmae,
            Metric::OmegaMean => self.omega_mean,
            Metric::VMean => self.v_mean,
            Metric::OmegaMae => self.omega_mae,
            Metric::VMae => self.v_mae,
            Metric::OmegaRms => self.omega_rms,
            Metric::VRms => self.v_rms,
        }
    }

    /// The field-wise mean of several runs' metrics (summed in the order
    /// given); NaN for none, a table cell with no run.
    #[must_use]
    pub fn mean(runs: &[Metrics]) -> Self {
        let mean = |f: fn(&Metrics) -> f64| runs.iter().map(f).sum::<f64>() / runs.len() as f64;
        Self {
            pmae: mean(|m| m.pmae),
            omega_mean: mean(|m| m.omega_mean),
            v_mean: mean(|m| m.v_mean),
            omega_mae: mean(|m| m.omega_mae),
            v_mae: mean(|m| m.v_mae),
            omega_rms: mean(|m| m.omega_rms),
            v_rms: mean(|m| m.v_rms),
        }
    }
}
