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
//! channel bound holds for the robot. Each channel's `W` is the worst over
//! the pieces of its load's inertia range (`range.rs`), noise included.

use nalgebra::RealField;

use super::noise::NoiseGains;
use super::range::{range_verdict, InertiaRange, Piece, Pieces};
use crate::certify::{round_down, round_up, Compatibility, DisturbanceClass};
use crate::control::adrc::AdrcConfig;
use crate::control::mixer::TrackMixer;
use crate::control::pi::output_limit;
use crate::control::velocity::VelocityConfig;
use crate::error::{non_negative, Error};
use crate::math::to_f64;

/// What one channel meets, for [`VelocityConfig::track_compatibility`]: as
/// [`SaturationQuery`](crate::SaturationQuery), without the input limit, which comes from the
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
    /// The robot's true inertia for this channel (kg or kg·m²), when it is
    /// not the controller's: a load it carries, or an inertia known only
    /// within a range. `None` for the controller's own.
    #[cfg_attr(feature = "serde", serde(default))]
    pub inertia: Option<InertiaRange<T>>,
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
    /// The angular channel's own test against its bound, over its load's
    /// inertia range, noise included (as
    /// [`AdrcConfig::range_compatibility`]): `bounds` from rest without
    /// noise, the other figures with everything.
    pub angular: Compatibility<T>,
    /// The linear channel's own test, likewise.
    pub linear: Compatibility<T>,
    /// The angular channel's noise gains at the controller's inertia: there
    /// its noise adds `input·N` to its input and `error·N` to its error
    /// (both included in the figures above).
    pub angular_noise: NoiseGains<T>,
    /// The linear channel's noise gains, likewise.
    pub linear_noise: NoiseGains<T>,
}

impl<T: RealField + Copy> VelocityConfig<T, AdrcConfig<T>> {
    /// Can the motors saturate? The channels' tests for the loops as they
    /// run ([`AdrcConfig::range_compatibility`], with each load's noise and
    /// inertia range) combined through the track geometry (see
    /// [`TrackCompatibility`]). This is the test that answers the question
    /// for the robot; each channel's own verdict only says whether that
    /// channel stays within its bound.
    ///
    /// # Example
    /// ```
    /// use adrc::{DisturbanceClass, InertiaRange, Load, VelocityConfig};
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let load = |jump: f64, bound: f64| Load {
    ///     class: DisturbanceClass::RateAndJumps { rate: 0.5 * jump, jump, dwell: 1.0 },
    ///     disturbance_bound: Some(bound),
    ///     initial_error: 0.1,
    ///     initial_estimation_error: [0.0, 0.0],
    ///     measurement_noise: 0.005, // rad/s or m/s
    ///     inertia: None,            // the controller's own
    /// };
    /// // 1 N·m and 5 N friction jumps, 2 N·m and 10 N at most
    /// let verdict = config.track_compatibility(&load(1.0, 2.0), &load(5.0, 10.0))?;
    /// assert!(verdict.compatible);
    /// assert!(verdict.worst_track_torque.unwrap() < 1.25); // τ_max = 1.25 N·m
    ///
    /// // the robot carrying up to 50 % more mass and yaw inertia
    /// let heavy = |l: Load<f64>, b: f64| Load { inertia: Some(InertiaRange::frozen(b, 1.5 * b)), ..l };
    /// let loaded = config.track_compatibility(
    ///     &heavy(load(1.0, 2.0), config.angular.inertia),
    ///     &heavy(load(5.0, 10.0), config.linear.inertia),
    /// )?;
    /// assert!(loaded.compatible);
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration (as [`VelocityController::new`](crate::VelocityController::new)),
    /// of the channels' sampled loops, of the load constants, and those of
    /// [`AdrcConfig::range_compatibility`] for an inertia range.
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
        let f = to_f64::<T>;
        let (f_max, t_max, tau) = (f(f_max), f(t_max), f(tau));
        let (ang_lim, lin_lim) = (f(ang_limit), f(lin_limit));
        let ang =
            Side::new(&self.angular, angular, self.period, ang_lim).map_err(named("angular"))?;
        let lin = Side::new(&self.linear, linear, self.period, lin_lim).map_err(named("linear"))?;
        let ang_noise = ang
            .noise_gains(&self.angular, self.period)
            .map_err(named("angular"))?;
        let lin_noise = lin
            .noise_gains(&self.linear, self.period)
            .map_err(named("linear"))?;
        // in f64: |τ_track| ≤ a|F| + b|τ|, a = τ_max/F_max, b = τ_max/τ̄max
        let (a, b) = (tau / f_max, tau / t_max);
        let (ang_c, lin_c) = (ang.verdict::<T>()?, lin.verdict::<T>()?);
        let (w_t, w_f) = (ang_c.worst_input.map(f), lin_c.worst_input.map(f));
        let worst = w_f.zip(w_t).map(|(wf, wt)| a * wf + b * wt);
        let compatible = match (w_t, w_f, worst) {
            (Some(wt), Some(wf), Some(w)) => wt < ang_lim && wf < lin_lim && w < tau,
            _ => false,
        };

        // Each piece's worst input is affine in the scale s of the initial
        // errors, W(s) = W₀ + s W₁; a channel's is the largest of its
        // pieces', and the track's the sum over one piece of each: the
        // largest s keeping every such combination below its limit.
        let mut scale = None;
        if let (Some(da), Some(dl)) = (ang.d, lin.d) {
            let mut ok = true;
            let mut s = f64::INFINITY;
            let mut fit = |w0: f64, w1: f64, limit: f64| {
                if w0 >= limit {
                    ok = false;
                } else if w1 > 0.0 {
                    s = s.min((limit - w0) / w1);
                }
            };
            for (w0, w1) in ang.lines(da) {
                fit(w0, w1, ang_lim);
            }
            for (w0, w1) in lin.lines(dl) {
                fit(w0, w1, lin_lim);
            }
            for (t0, t1) in ang.lines(da) {
                for (f0, f1) in lin.lines(dl) {
                    fit(a * f0 + b * t0, a * f1 + b * t1, tau);
                }
            }
            // no initial error to scale: no scale to report
            scale = (ok && s.is_finite()).then_some(s * (1.0 - 8.0 * f64::EPSILON));
        }
        let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
        let worst = worst.map(up);
        let worst_track_torque = worst.map(round_up).transpose()?;
        Ok(TrackCompatibility {
            compatible,
            worst_track_torque,
            margin: worst.map(|w| round_down(tau - w)).transpose()?,
            max_initial_error_scale: scale.map(round_down).transpose()?,
            angular: ang_c,
            linear: lin_c,
            angular_noise: ang_noise,
            linear_noise: lin_noise,
        })
    }
}

/// One channel of the controller-level test: its certified pieces and its
/// load's constants, in f64.
struct Side {
    pieces: Pieces,
    limit: f64,
    d: Option<f64>,
    initial: [f64; 3],
    /// the load's inertia is the controller's own
    nominal: bool,
}

impl Side {
    fn new<T: RealField + Copy>(
        cfg: &AdrcConfig<T>,
        load: &Load<T>,
        period: T,
        limit: f64,
    ) -> Result<Self, Error> {
        let [x1, x2] = load.initial_estimation_error;
        let initial = [
            to_f64(non_negative("initial_error", load.initial_error)?),
            to_f64(non_negative("initial_estimation_error", x1)?),
            to_f64(non_negative("initial_estimation_error", x2)?),
        ];
        let d = load
            .disturbance_bound
            .map(|d| non_negative("disturbance_bound", d).map(to_f64))
            .transpose()?;
        let range = load
            .inertia
            .unwrap_or_else(|| InertiaRange::nominal(cfg.inertia));
        let noise = load.measurement_noise;
        let pieces = cfg.pieces(period, &load.class, noise, &range, initial)?;
        Ok(Self {
            pieces,
            limit,
            d,
            initial,
            nominal: range == InertiaRange::nominal(cfg.inertia),
        })
    }

    /// The channel's noise gains at the controller's inertia: those of its
    /// one piece when that is the load's inertia (the same walk), else
    /// their own certificate.
    fn noise_gains<T: RealField + Copy>(
        &self,
        cfg: &AdrcConfig<T>,
        period: T,
    ) -> Result<NoiseGains<T>, Error> {
        match self.pieces.iter().next() {
            Some(p) if self.nominal => Ok(NoiseGains {
                input: round_up(p.noise_gains[0])?,
                error: round_up(p.noise_gains[1])?,
            }),
            _ => cfg.noise_gains(period),
        }
    }

    /// `(W₀, W₁)` of one piece: its worst input from zero initial errors,
    /// and the part per unit scale of the load's initial errors.
    fn line(&self, p: &Piece, d: f64) -> (f64, f64) {
        let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
        let per_scale = up(p.effort[0] * self.initial[0]
            + p.effort[1] * self.initial[1]
            + p.effort[2] * self.initial[2]);
        (up(d + p.disturbance[2] + p.noise[2]), per_scale)
    }

    /// `(W₀, W₁)` of every piece.
    fn lines(&self, d: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.pieces.iter().map(move |p| self.line(p, d))
    }

    fn verdict<T: RealField + Copy>(&self) -> Result<Compatibility<T>, Error> {
        range_verdict(&self.pieces, self.limit, self.d, self.initial)
    }
}
