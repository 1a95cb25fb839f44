//! The controller-level certificate: both channels push through the same
//! two motors, so the question "can the motors saturate?" is answered by
//! the channels' input bounds together, through the track geometry
//! (eqs. 10-14), not by each channel against its own limit.
//!
//! With `a = d/4 = τ_max/F_max` and `b = d/(2D) = τ_max/τ̄max`, each track
//! torque of eqs. 10-11 obeys `|τ_{r,l}| ≤ a|F| + b|τ|`. If the channels'
//! inputs stay within `|F| ≤ W_F` and `|τ| ≤ W_τ` for all time, no track
//! ever asks for more than `a·W_F + b·W_τ = τ_max(W_F/F_max + W_τ/τ̄max)`;
//! below `τ_max` no track saturates, so the loops stay linear and every
//! channel bound holds for the robot.

use nalgebra::RealField;

use super::noise::NoiseGains;
use crate::adrc::AdrcConfig;
use crate::analysis::{round_down, round_up, Compatibility, DisturbanceClass, SaturationQuery};
use crate::error::{non_negative, Error};
use crate::math::to_f64;
use crate::mixer::TrackMixer;
use crate::pi::output_limit;
use crate::velocity::VelocityConfig;

/// What one channel meets, for [`VelocityConfig::track_compatibility`]: as
/// [`SaturationQuery`], without the input limit, which comes from the
/// configuration (the channel's bound, by default the mixer's).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Load<T> {
    /// The class of the channel's total disturbance.
    pub class: DisturbanceClass<T>,
    /// `sup |d|` (N·m or N); `None` for an unbounded disturbance.
    pub disturbance_bound: Option<T>,
    /// Bound on the initial tracking error `|e(0)|` (rad/s or m/s).
    pub initial_error: T,
    /// Bounds on the initial estimation errors `|x̃₁(0)|`, `|x̃₂(0)|`.
    pub initial_estimation_error: [T; 2],
    /// Bound `N` on the measurement noise `|n|` of this channel's velocity
    /// (rad/s or m/s); `0` for none.
    pub measurement_noise: T,
}

/// The answer of the controller-level test.
///
/// It certifies, for the loops as they run (sampled at the controller's
/// period, with its discretization, at the samples): for every pair of
/// disturbances of the classes and bounds given and every initial error
/// within the bounds, no track torque ever reaches the motor limit, so the
/// robot's loops are linear and the channels' bounds hold. Like the
/// channel test it is sufficient, not necessary: the two channels' worst
/// inputs are added as if they came at the same time.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TrackCompatibility<T> {
    /// Both channels within their own bounds and the worst track torque
    /// below the motor limit: the motors never saturate.
    pub compatible: bool,
    /// Certified bound on each track's torque (N·m); `None` when a
    /// disturbance is unbounded.
    pub worst_track_torque: Option<T>,
    /// `τ_max − worst_track_torque` (N·m).
    pub margin: Option<T>,
    /// The largest factor by which both channels' initial errors may be
    /// multiplied with the verdict still compatible; `None` when it fails
    /// even from zero initial errors, or when the query has no initial
    /// error to scale.
    pub max_initial_error_scale: Option<T>,
    /// The angular channel's own test, against its bound, without noise.
    pub angular: Compatibility<T>,
    /// The linear channel's own test, against its bound, without noise.
    pub linear: Compatibility<T>,
    /// The angular channel's noise gains: its noise adds at most
    /// `input·N` to its input (included in the verdict) and `error·N` to
    /// `angular.peak_error` and `angular.bounds.tracking`.
    pub angular_noise: NoiseGains<T>,
    /// The linear channel's noise gains, likewise.
    pub linear_noise: NoiseGains<T>,
}

impl<T: RealField + Copy> VelocityConfig<T, AdrcConfig<T>> {
    /// Can the motors saturate? The channels' sampled-loop tests
    /// ([`SampledLoop::compatibility`](crate::SampledLoop::compatibility))
    /// combined through the track geometry (see [`TrackCompatibility`]).
    /// This is the test that answers the question for the robot; each
    /// channel's own verdict only says whether that channel stays within
    /// its bound.
    ///
    /// # Example
    /// ```
    /// use adrc::{DisturbanceClass, Load, VelocityConfig};
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let load = |jump: f64, bound: f64| Load {
    ///     class: DisturbanceClass::RateAndJumps { rate: 0.5 * jump, jump, dwell: 1.0 },
    ///     disturbance_bound: Some(bound),
    ///     initial_error: 0.1,
    ///     initial_estimation_error: [0.0, 0.0],
    ///     measurement_noise: 0.005, // rad/s or m/s
    /// };
    /// // 1 N·m and 5 N friction jumps, 2 N·m and 10 N at most
    /// let verdict = config.track_compatibility(&load(1.0, 2.0), &load(5.0, 10.0))?;
    /// assert!(verdict.compatible);
    /// assert!(verdict.worst_track_torque.unwrap() < 1.25); // τ_max = 1.25 N·m
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration (as [`VelocityController::new`](crate::VelocityController::new)),
    /// of the channels' sampled loops, and of the load constants.
    pub fn track_compatibility(
        &self,
        angular: &Load<T>,
        linear: &Load<T>,
    ) -> Result<TrackCompatibility<T>, Error> {
        let mixer = TrackMixer::new(&self.mixer)?;
        let (f_max, t_max, tau) = (
            mixer.force_limit(),
            mixer.torque_limit(),
            mixer.motor_limit(),
        );
        let named = |ch: &'static str| move |e: Error| e.in_channel(ch);
        let ang_limit =
            output_limit(self.angular.output_limit, Some(t_max)).map_err(named("angular"))?;
        let lin_limit =
            output_limit(self.linear.output_limit, Some(f_max)).map_err(named("linear"))?;
        // the channel test, from the load's initial errors scaled by `s`
        let test = |cfg: &AdrcConfig<T>, load: &Load<T>, limit: T, s: T| {
            let [x1, x2] = load.initial_estimation_error;
            let query = SaturationQuery {
                class: load.class,
                disturbance_bound: load.disturbance_bound,
                input_limit: limit,
                initial_error: load.initial_error * s,
                initial_estimation_error: [x1 * s, x2 * s],
            };
            cfg.sampled_loop(self.period)?.compatibility(&query)
        };
        let (zero, one) = (T::zero(), T::one());
        let ang = test(&self.angular, angular, ang_limit, one).map_err(named("angular"))?;
        let lin = test(&self.linear, linear, lin_limit, one).map_err(named("linear"))?;
        let ang_noise = self
            .angular
            .noise_gains(self.period)
            .map_err(named("angular"))?;
        let lin_noise = self
            .linear
            .noise_gains(self.period)
            .map_err(named("linear"))?;
        let noise = |load: &Load<T>, gains: &NoiseGains<T>, ch| {
            non_negative("measurement_noise", load.measurement_noise)
                .map(|n| to_f64(n) * to_f64(gains.input))
                .map_err(named(ch))
        };
        let (n_t, n_f) = (
            noise(angular, &ang_noise, "angular")?,
            noise(linear, &lin_noise, "linear")?,
        );
        // in f64: |τ_track| ≤ a|F| + b|τ|, a = τ_max/F_max, b = τ_max/τ̄max
        let f = to_f64::<T>;
        let (f_max, t_max, tau) = (f(f_max), f(t_max), f(tau));
        let (ang_lim, lin_lim) = (f(ang_limit), f(lin_limit));
        let track = |w_f: f64, w_t: f64| tau * (w_f / f_max + w_t / t_max);
        // each channel's worst input with its noise
        let worst_of = |c: &Compatibility<T>, n: f64| c.worst_input.map(|w| f(w) + n);
        let (w_t1, w_f1) = (worst_of(&ang, n_t), worst_of(&lin, n_f));
        let worst = w_f1.zip(w_t1).map(|(wf, wt)| track(wf, wt));
        let compatible = match (w_t1, w_f1, worst) {
            (Some(wt), Some(wf), Some(w)) => wt < ang_lim && wf < lin_lim && w < tau,
            _ => false,
        };

        // every worst input is affine in the scale s of the initial errors,
        // W(s) = W₀ + s (W₁ − W₀): the largest s keeping all three below
        // their limits
        let mut scale = None;
        if let (Some(f1), Some(t1)) = (w_f1, w_t1) {
            let ang0 = test(&self.angular, angular, ang_limit, zero).map_err(named("angular"))?;
            let lin0 = test(&self.linear, linear, lin_limit, zero).map_err(named("linear"))?;
            if let (Some(t0), Some(f0)) = (worst_of(&ang0, n_t), worst_of(&lin0, n_f)) {
                let constraints = [
                    (t0, t1, ang_lim),
                    (f0, f1, lin_lim),
                    (track(f0, t0), track(f1, t1), tau),
                ];
                if constraints.iter().all(|&(w0, _, limit)| w0 < limit) {
                    scale = constraints
                        .iter()
                        .filter(|&&(w0, w1, _)| w1 > w0)
                        .map(|&(w0, w1, limit)| (limit - w0) / (w1 - w0))
                        .reduce(f64::min);
                }
            }
        }
        let worst_track_torque = worst.map(round_up).transpose()?;
        Ok(TrackCompatibility {
            compatible,
            worst_track_torque,
            margin: worst.map(|w| round_down(tau - w)).transpose()?,
            max_initial_error_scale: scale.map(round_down).transpose()?,
            angular: ang,
            linear: lin,
            angular_noise: ang_noise,
            linear_noise: lin_noise,
        })
    }
}
