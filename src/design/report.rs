//! What a tuning guarantees and what it does not, in words.

use nalgebra::RealField;

use super::tune::Tuning;
use crate::math::to_f64;
#[cfg(doc)]
use crate::Goal;

impl<T: RealField + Copy> Tuning<T> {
    /// Whether the motors' worst case is certified: every channel's worst
    /// input added as if they came at once stays below the motor limit, so
    /// the motors never saturate and the certified error bounds hold. Always
    /// true for [`Goal::SmallestError`] and [`Goal::MeetError`], which
    /// require it; [`Goal::SmallestRms`] reports it.
    #[must_use]
    pub fn motors_certified(&self) -> bool {
        self.certificate.compatible
    }

    /// What the tuning guarantees and what it does not, in words with
    /// units: its margins, whether the motors' worst case is certified (and
    /// where it goes when it is not), the certified error bounds, and the
    /// expected error for the RMS goal.
    ///
    /// ```
    /// # use adrc::*;
    /// # let paper = VelocityConfig::<f64>::paper_experiment();
    /// # let load = |jump: f64, noise: f64| Load {
    /// #     class: DisturbanceClass::RateAndJumps { rate: 0.1 * jump, jump, dwell: 1.0 },
    /// #     disturbance_bound: Some(jump), initial_error: 0.1,
    /// #     initial_estimation_error: [0.0; 2], measurement_noise: noise, inertia: None,
    /// # };
    /// # let request = TuningRequest {
    /// #     period: paper.period, discretization: Discretization::ZeroOrderHold,
    /// #     mixer: paper.mixer, conditioning: paper.conditioning,
    /// #     angular: ChannelRequest { inertia: InertiaRange::frozen(0.2, 0.3), load: load(1.0, 0.005) },
    /// #     linear: ChannelRequest { inertia: InertiaRange::frozen(7.7, 11.0), load: load(5.0, 0.02) },
    /// #     noise_share: 0.1, goal: Goal::SmallestError, margins: MarginRequirements::default(),
    /// #     actuator: Default::default(),
    /// # };
    /// let tuning = request.tune()?;
    /// assert!(tuning.motors_certified());
    /// let text = format!("{}", tuning.report());
    /// assert!(text.contains("never saturate"));
    /// # Ok::<(), adrc::Error>(())
    /// ```
    #[must_use]
    pub fn report(&self) -> TuningReport<'_, T> {
        TuningReport(self)
    }
}

/// [`Tuning::report`]: a tuning's guarantees in words (no allocation).
#[derive(Debug, Clone, Copy)]
pub struct TuningReport<'a, T>(&'a Tuning<T>);

impl<T: RealField + Copy> core::fmt::Display for TuningReport<'_, T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let t = self.0;
        let r = &t.requirements;
        let lag_ms = 1000.0 * to_f64(r.actuator_lag);
        let samples = if r.delay_samples == 1 {
            "sample"
        } else {
            "samples"
        };
        write!(
            f,
            "Certified: at every inertia of both ranges, the margins required ({} {samples} \
             of extra delay plus {lag_ms:.1} ms of actuator lag, {:.1}° of phase, {:.1} dB \
             of gain each way)",
            r.delay_samples,
            to_f64(r.phase_degrees),
            to_f64(r.gain_db),
        )?;
        // the request's actuator is the angular channel's as much as the
        // linear one's
        let a = t.config.angular.actuator;
        match (a.delay, a.lag) {
            (0, None) => writeln!(f, ".")?,
            (d, lag) => {
                let samples = if d == 1 { "sample" } else { "samples" };
                let lag = lag.map_or(0.0, |l| 1000.0 * to_f64(l));
                writeln!(
                    f,
                    ", beyond the declared {d} {samples} of delay and {lag:.1} ms of lag."
                )?;
            }
        }
        let share = 100.0 * to_f64(t.motor_share);
        if t.motors_certified() {
            writeln!(
                f,
                "Certified: the motors never saturate; the worst case, every channel's worst \
                 input at once, takes {share:.1} % of them (noise {:.1} %).",
                100.0 * to_f64(t.noise_share)
            )?;
            writeln!(
                f,
                "Certified: |e_ω| ≤ {:.4} rad/s, |e_v| ≤ {:.4} m/s, each track's speed error \
                 ≤ {:.4} m/s, for every disturbance of the classes and noise within its bound.",
                to_f64(t.certificate.angular.peak_error),
                to_f64(t.certificate.linear.peak_error),
                to_f64(t.track_speed_error)
            )?;
        } else {
            writeln!(
                f,
                "NOT certified: that the motors never saturate. The worst case, every \
                 channel's worst input added as if all came at once, takes {share:.1} % of \
                 them; {}.",
                t.budget
            )?;
            writeln!(
                f,
                "NOT certified: the worst-case error bounds (|e_ω| ≤ {:.4} rad/s, |e_v| ≤ \
                 {:.4} m/s) hold only while the motors do not saturate.",
                to_f64(t.certificate.angular.peak_error),
                to_f64(t.certificate.linear.peak_error),
            )?;
        }
        match t.rms_track_speed_error {
            Some(rms) => write!(
                f,
                "Expected (not a bound): RMS(e_v) + (D/2)·RMS(e_ω) = {:.4} m/s under the \
                 random disturbances and noise of the goal, the worst at each range's ends \
                 and the controller's own inertia, with the loop linear (motors unsaturated).",
                to_f64(rms)
            ),
            None => Ok(()),
        }
    }
}
