//! Certified tuning: bandwidth gains for both channels that make every
//! certificate hold over the robot's whole inertia range, chosen for the
//! smallest certified error or the least motor effort among those with the
//! robustness margins the request requires.
//!
//! # Margins first
//! A tuning's first duty is to stay stable, with margin, on a robot whose
//! loop has delays and motor dynamics the model leaves out. Every grid
//! point is first held to [`MarginRequirements`] (by default one sample of
//! extra delay plus 10 ms of actuator lag counted as delay, 45° of phase
//! margin and 6 dB of gain margin each way) at every inertia of its
//! channel's range ([`AdrcConfig::margins`]); the points that miss them are
//! left out before anything is optimised, and a point that a certificate
//! refuses with an error (its margins, or over its range the small-gain
//! bound or the RMS error) is left out and counted ([`Tuning::refused`]). The tuning handed back carries its margins. When
//! no point of a channel has them, [`ErrorKind::Infeasible`] names the
//! channel, the requirement, the best margin there is and what was
//! required.
//!
//! # The search
//! Each channel is tuned in bandwidth form (`ω_c`, `ω_o`, the peers'
//! parametrisation), built for the harmonic mean of its inertia range (the
//! centre of the range in `1/inertia`, where the mismatch enters the loop).
//! A fixed grid, deterministic: `ω_c T` on 16 geometric steps from 0.002 to
//! 0.8 (below the bound `2(√2 − 1)` at which the PI recursion turns
//! unstable) and `ω_o/ω_c ∈ {2, 3, 4, 6, 10}` with `ω_o T < 1.9`. Every
//! candidate is certified by [`AdrcConfig::range_compatibility`] over its
//! channel's range with its load and noise: exact stability over the range
//! first, then the small-gain bounds. A pair of candidates is feasible when
//!
//! - the motors never saturate: `W_F/F_max + W_τ/τ̄max < 1`, the worst
//!   inputs `W` with disturbance, initial errors and noise (the track
//!   torque of eqs. 10-11 is at most `τ_max` times that sum);
//! - the noise takes at most `noise_share` of the motor:
//!   `N_F/F_max + N_τ/τ̄max ≤ noise_share`, `N` the noise's part of `W`.
//!
//! These two constraints hold for [`Goal::SmallestError`] and
//! [`Goal::MeetError`] only: [`Goal::SmallestRms`] reports the worst case
//! rather than requiring it, and its tuning says plainly when the motors'
//! worst case is not certified ([`Tuning::report`]). When the motors cannot
//! carry any tuning, the error gives each channel's terms (disturbance
//! bound, its transient, noise, initial errors) as shares of the motors in
//! units, and the largest factor on the disturbances that some tuning
//! carries ([`MotorBudget`]).
//!
//! Among feasible pairs, [`Goal::SmallestError`] takes the smallest
//! certified worst track-speed error `|e_v| + (D/2)|e_ω|` (m/s, `D` the
//! track spacing) and [`Goal::MeetError`] the least motor share
//! `W_F/F_max + W_τ/τ̄max` with each channel's certified `|e|` within its
//! target. [`Goal::SmallestRms`] takes the smallest expected track-speed
//! error `RMS(e_v) + (D/2)·RMS(e_ω)` under random disturbances and noise
//! ([`AdrcConfig::rms_error`], a discrete Lyapunov equation), each channel's
//! RMS the worst at its range's ends and its own inertia; nothing couples
//! the channels under that goal, so each channel's best grid point is then
//! refined by a pattern search in `(ln ω_c, ln ω_o/ω_c)` (from half a grid
//! step down to 1 %, within the grid's bounds, every point held to the
//! margins and certified over its range). The chosen pair is
//! certified again through
//! [`VelocityConfig::track_compatibility`], and the constraint with the
//! least slack there is reported as binding.

use nalgebra::{convert, RealField};

#[cfg(doc)]
use super::noise::Noise;
use crate::certify::modal::cx;
use crate::certify::{
    range_verdict, InertiaRange, Load, Margins, Stochastic, TrackCompatibility, VelocityMargins,
};
use crate::control::actuator::{Actuator, DelayLine};
use crate::control::adrc::AdrcConfig;
use crate::control::channel::Plausibility;
use crate::control::conditioning::ConditioningConfig;
use crate::control::eso::{Discretization, ObserverGains};
use crate::control::mixer::{MixerConfig, TrackMixer};
use crate::control::pi::PiGains;
use crate::control::velocity::VelocityConfig;
use crate::error::{
    non_negative, positive, ChannelBudget, Constraint, Error, ErrorKind, MotorBudget,
};
use crate::math::to_f64;

/// Steps of `ω_c T` on the grid.
const OMEGA_STEPS: usize = 16;
/// Ratios `ω_o/ω_c` on the grid.
const RATIOS: [f64; 5] = [2.0, 3.0, 4.0, 6.0, 10.0];
const CANDIDATES: usize = OMEGA_STEPS * RATIOS.len();

/// What one channel of the robot meets, for the tuner.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: serde::Deserialize<'de> + Default + RealField + Copy")
    )
)]
pub struct ChannelRequest<T> {
    /// The robot's true inertia for this channel (kg or kg·m²): from an
    /// identification run, or from empty to fully loaded.
    pub inertia: InertiaRange<T>,
    /// The disturbance, noise and initial errors it must withstand; its
    /// `inertia` must be `None` (the range above is the one certified).
    /// Its `measurement_noise` is a bound, not an RMS: from a datasheet's
    /// RMS, take [`Noise::bound`] of a [`Noise::Rms`].
    pub load: Load<T>,
}

/// What the tuner optimises.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum Goal<T> {
    /// The smallest certified worst track-speed error `|e_v| + (D/2)|e_ω|`.
    SmallestError,
    /// Each channel's certified `|e|` within its target, with the least
    /// motor share.
    MeetError {
        /// Target for `|e_ω|` (rad/s).
        angular: T,
        /// Target for `|e_v|` (m/s).
        linear: T,
    },
    /// The smallest expected track-speed error `RMS(e_v) + (D/2)·RMS(e_ω)`
    /// under random disturbances and noise
    /// ([`AdrcConfig::rms_error`]), the worst of each channel's RMS at the
    /// ends of its inertia range and at the controller's own inertia. The
    /// margins constrain the choice; the worst case (every channel's worst
    /// input at once against the motors, and the noise's worst-case share
    /// of them) does not: it is a valid verification and a poor objective
    /// for design, so it is reported instead ([`Tuning::motors_certified`],
    /// [`Tuning::report`]).
    SmallestRms {
        /// The angular channel's random inputs.
        angular: Stochastic<T>,
        /// The linear channel's random inputs.
        linear: Stochastic<T>,
    },
}

/// The robustness margins every tuning must have, at every inertia of each
/// channel's range ([`AdrcConfig::margins`]), before anything else is
/// optimised. The defaults hold on a robot nobody has characterised: one
/// sample of delay (measure, compute, send) plus 10 ms of first-order
/// actuator lag (the motor driver's current loop), 45° of phase margin and
/// 6 dB of gain margin each way.
///
/// The actuator lag is counted as that much extra pure delay: a first-order
/// lag of time constant `τ` takes less phase than a delay of `τ` at every
/// frequency (`atan ωτ < ωτ`), so this is a conservative stand-in.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct MarginRequirements<T> {
    /// Whole samples of extra input delay the loop must withstand (samples).
    pub delay_samples: u32,
    /// Further delay, on top of `delay_samples` periods, standing in for the
    /// actuator's first-order lag (s): the delay margin in seconds must be
    /// at least `delay_samples·T + actuator_lag`.
    pub actuator_lag: T,
    /// Least phase margin (degrees).
    pub phase_degrees: T,
    /// Least gain margin, up and down (dB).
    pub gain_db: T,
}

impl<T: RealField + Copy> Default for MarginRequirements<T> {
    fn default() -> Self {
        Self {
            delay_samples: 1,
            actuator_lag: convert(0.01),
            phase_degrees: convert(45.0),
            gain_db: convert(6.0),
        }
    }
}

impl<T: RealField + Copy> MarginRequirements<T> {
    /// No requirement: every tuning stable over its ranges is a candidate
    /// (the tuner as it was before it required margins). Its margins are
    /// still reported.
    #[must_use]
    pub fn none() -> Self {
        Self {
            delay_samples: 0,
            actuator_lag: T::zero(),
            phase_degrees: T::zero(),
            gain_db: T::zero(),
        }
    }

    /// `(delay s, phase °, gain dB)` in f64 after validation, for `period`.
    fn check(&self, period: f64) -> Result<[f64; 3], Error> {
        let lag = to_f64(non_negative("actuator_lag", self.actuator_lag)?);
        let phase = to_f64(crate::error::within(
            "phase_degrees",
            self.phase_degrees,
            0.0,
            180.0,
        )?);
        let gain = to_f64(non_negative("gain_db", self.gain_db)?);
        Ok([f64::from(self.delay_samples) * period + lag, phase, gain])
    }

    fn is_none(&self) -> bool {
        self.delay_samples == 0
            && self.actuator_lag == T::zero()
            && self.phase_degrees == T::zero()
            && self.gain_db == T::zero()
    }
}

/// A tuning request: the robot, its loop rate, and what it must withstand.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            deserialize = "T: serde::Deserialize<'de> + Default + RealField + Copy, \
                           MarginRequirements<T>: Default"
        )
    )
)]
pub struct TuningRequest<T> {
    /// Controller period `T` (s).
    pub period: T,
    /// Observer discretization of both channels.
    pub discretization: Discretization,
    /// Track geometry and motor limit.
    pub mixer: MixerConfig<T>,
    /// Reference and command conditioning, copied into the configuration.
    pub conditioning: ConditioningConfig<T>,
    /// The angular channel (yaw rate, rad/s; inertia `J`).
    pub angular: ChannelRequest<T>,
    /// The linear channel (speed, m/s; mass `m`).
    pub linear: ChannelRequest<T>,
    /// The largest share of the motor limit that measurement noise may take
    /// in the worst case (`0..1`; 0.1 leaves 90 % for the disturbance and
    /// the manoeuvres). A constraint of the worst-case goals; under
    /// [`Goal::SmallestRms`] the noise's worst-case share is reported
    /// ([`Tuning::noise_share`]), not required.
    pub noise_share: T,
    /// What to optimise.
    pub goal: Goal<T>,
    /// The margins every channel must have over its inertia range; the
    /// default when left out ([`MarginRequirements::default`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub margins: MarginRequirements<T>,
    /// The actuator path of both channels, when it is known (a step test
    /// or an identification log gives the delay): the tuning is designed
    /// and certified for the loop with it, and the required margins are
    /// beyond it. Default: the ideal actuator, which the default margins
    /// then stand in for.
    #[cfg_attr(feature = "serde", serde(default))]
    pub actuator: Actuator<T>,
}

/// The bandwidths of one tuned channel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bandwidths<T> {
    /// Controller bandwidth `ω_c` (rad/s): `kP = 2ω_c·b`, `kI = ω_c²·b`.
    pub omega_c: T,
    /// Observer bandwidth `ω_o` (rad/s): `l = 2ω_o`, `η = ω_o²·b`.
    pub omega_o: T,
}

/// A certified tuning.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Tuning<T> {
    /// The controller configuration to run (`no_std`).
    pub config: VelocityConfig<T>,
    /// The angular channel's bandwidths.
    pub angular: Bandwidths<T>,
    /// The linear channel's bandwidths.
    pub linear: Bandwidths<T>,
    /// The controller-level certificate of `config` over both inertia
    /// ranges, with the request's loads: every figure it states holds for
    /// every inertia in the ranges.
    pub certificate: TrackCompatibility<T>,
    /// The certified worst track-speed error `|e_v| + (D/2)|e_ω|` (m/s).
    pub track_speed_error: T,
    /// `W_F/F_max + W_τ/τ̄max`: the share of the motor limit the worst case
    /// takes.
    pub motor_share: T,
    /// The noise's part of the motor share.
    pub noise_share: T,
    /// For [`Goal::SmallestRms`], the expected track-speed error
    /// `RMS(e_v) + (D/2)·RMS(e_ω)` (m/s) it minimised; `None` otherwise.
    pub rms_track_speed_error: Option<T>,
    /// The constraint with the least slack; under [`Goal::SmallestRms`], a
    /// margin requirement within 1 % of what a channel has, where the
    /// refinement stopped (the worst case is not a constraint there).
    pub binding: Constraint,
    /// The robustness margins of `config` over both inertia ranges: gains
    /// are never handed back without them.
    pub margins: VelocityMargins<T>,
    /// Grid points that a certificate refused with an error rather than
    /// judged (skipped, not chosen): by the margins, or over the range by
    /// the small-gain certificate (a piece too wide, a loop too
    /// ill-conditioned or beyond the float type's precision) or the RMS
    /// error. Points the search never needed over their range are not
    /// counted.
    pub refused: usize,
    /// Where the motors' certified worst case goes in this tuning, per
    /// channel and term, and a factor on the disturbances it would carry
    /// without saturating (below 1 when the motors' worst case is not
    /// certified: see [`Tuning::report`]).
    pub budget: MotorBudget,
    /// The margins the tuning was required to have (the request's).
    pub requirements: MarginRequirements<T>,
}

/// A channel's certified figures for one grid point, in f64.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Figures {
    /// certified `|e|`
    error: f64,
    /// worst input as a share of the channel's limit
    share: f64,
    /// the noise's part of it
    noise: f64,
    /// the disturbance bound's part (`sup |d|` over the limit)
    bound: f64,
    /// the disturbance's transient part, the worst over the range
    transient: f64,
    /// the initial errors' part, the worst over the range
    initial: f64,
    /// the RMS error under the goal's random inputs (0 for other goals)
    rms: f64,
}

/// One grid point of a channel: its bandwidths, its figures at the
/// controller's own inertia (lower bounds of its figures over any range
/// that contains it) and, once computed, over the range.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Candidate {
    omega_c: f64,
    omega_o: f64,
    /// grid position `(ω_c step, ratio)`
    at: (usize, usize),
    nominal: Figures,
    /// `None` until computed; `Some(None)` when not certified over the range
    range: Option<Option<Figures>>,
}

/// The grid points of one channel that are stable at its own inertia.
struct Front {
    list: [Candidate; CANDIDATES],
    len: usize,
}

/// What the search needs of one channel.
struct Side<'a, T> {
    request: &'a ChannelRequest<T>,
    limit: f64,
    d: f64,
    initial: [f64; 3],
    front: Front,
    /// why a grid point (`step·ratios + ratio`) was left out by its margins
    excluded: [Option<Constraint>; CANDIDATES],
    /// grid points whose margin certificate refused them
    refused: usize,
    /// the goal's random inputs for this channel, if it has them
    stochastic: Option<Stochastic<T>>,
}

/// The margins of one grid point against the requirements: `None` when it
/// meets them, else the requirement it misses most (as a share of what is
/// required) with its value.
fn shortfall(m: &Margins<f64>, required: &[f64; 3]) -> Option<(f64, Constraint, f64)> {
    let delay = m.delay.seconds;
    let phase = m.phase.map_or(f64::INFINITY, |p| p.degrees);
    let gain = m.gain_db().unwrap_or(f64::INFINITY);
    let mut worst: Option<(f64, Constraint, f64)> = None;
    for (c, v, r) in [
        (Constraint::DelayMargin, delay, required[0]),
        (Constraint::PhaseMargin, phase, required[1]),
        (Constraint::GainMargin, gain, required[2]),
    ] {
        if v < r {
            let share = v / r;
            if worst.is_none_or(|(s, _, _)| share < s) {
                worst = Some((share, c, v));
            }
        }
    }
    worst
}

impl<T: RealField + Copy> TuningRequest<T> {
    /// Finds the certified tuning (module docs).
    ///
    /// # Errors
    /// Invalid request constants (as the configuration and the loads they
    /// describe); a `noise_share` above 1 ([`ErrorKind::OutOfRange`]); a
    /// load that names its own inertia ([`ErrorKind::Mismatch`]: the range
    /// belongs in [`ChannelRequest::inertia`]); an unbounded disturbance;
    /// and, when no pair on the grid
    /// meets every constraint, [`ErrorKind::Infeasible`] naming the
    /// constraint that fails and the best figure that can be had: the
    /// smallest motor share over all candidates when the motors cannot
    /// carry even the slowest tuning, the smallest noise share, or the
    /// smallest certified error per channel when a target is missed.
    pub fn tune(&self) -> Result<Tuning<T>, Error> {
        // first, so that a period in Hz or ms is named as such rather than
        // by what it makes of the rest
        let period = crate::error::period(self.period)?;
        let share_max = to_f64(non_negative("noise_share", self.noise_share)?);
        if share_max > 1.0 {
            let kind = ErrorKind::AtMost {
                value: share_max,
                max: 1.0,
            };
            return Err(Error::new("noise_share", kind));
        }
        // the request's own actuator, named as its field (the channels
        // built from it would name a channel the user never wrote)
        DelayLine::new(&self.actuator, period).map_err(|e| Error {
            parameter: match e.parameter {
                "delay" => "actuator.delay",
                "lag" => "actuator.lag",
                p => p,
            },
            ..e
        })?;
        for (ch, req) in [("angular", &self.angular), ("linear", &self.linear)] {
            // the range is the request's, not the load's: two would disagree
            if req.load.inertia.is_some() {
                return Err(Error::new("load.inertia", ErrorKind::Mismatch).in_channel(ch));
            }
        }
        self.margins.check(to_f64(period))?;
        if let Goal::SmallestRms { angular, linear } = self.goal {
            for (ch, st) in [("angular", angular), ("linear", linear)] {
                let named = |e: Error| e.in_channel(ch);
                non_negative("disturbance_rate", st.disturbance_rate).map_err(named)?;
                non_negative("noise_rms", st.noise_rms).map_err(named)?;
            }
        }
        let mixer = TrackMixer::new(&self.mixer)?;
        let (f_max, t_max) = (to_f64(mixer.force_limit()), to_f64(mixer.torque_limit()));
        let half_spacing = 0.5 * to_f64(self.mixer.track_spacing);
        let named = |ch: &'static str| move |e: Error| e.in_channel(ch);
        let mut ang = self.side(&self.angular, t_max).map_err(named("angular"))?;
        let mut lin = self.side(&self.linear, f_max).map_err(named("linear"))?;
        let target = match self.goal {
            Goal::SmallestError | Goal::SmallestRms { .. } => [f64::INFINITY; 2],
            Goal::MeetError { angular, linear } => [
                to_f64(positive("angular", angular)?),
                to_f64(positive("linear", linear)?),
            ],
        };
        // the worst case (the motors, the noise's share of them) constrains
        // the worst-case goals; the RMS goal reports it (`Tuning::report`)
        let motors_bind = !matches!(self.goal, Goal::SmallestRms { .. });
        // a pair's score, and whether its figures meet every constraint
        let judge = |a: &Figures, l: &Figures| {
            let share = a.share + l.share;
            let worst_case = share < 1.0 && a.noise + l.noise <= share_max;
            let feasible =
                (worst_case || !motors_bind) && a.error <= target[0] && l.error <= target[1];
            let score = match self.goal {
                Goal::SmallestError => l.error + half_spacing * a.error,
                Goal::MeetError { .. } => share,
                Goal::SmallestRms { .. } => l.rms + half_spacing * a.rms,
            };
            (score, feasible)
        };
        // Branch and bound: the nominal figures bound the range figures
        // from below (the nominal inertia lies in the range), so the pair
        // with the least nominal score is certified over the ranges first,
        // and the search stops when no unexamined pair's nominal score can
        // beat the best certified one.
        let mut examined = [[false; CANDIDATES]; CANDIDATES];
        let mut best: Option<(f64, usize, usize)> = None;
        let slack = 1.0 - 1e-9;
        loop {
            let mut next: Option<(f64, usize, usize)> = None;
            for (i, a) in ang.front.list[..ang.front.len].iter().enumerate() {
                for (j, l) in lin.front.list[..lin.front.len].iter().enumerate() {
                    if examined[i][j]
                        || matches!(a.range, Some(None))
                        || matches!(l.range, Some(None))
                    {
                        continue;
                    }
                    let lower = |f: &Figures| Figures {
                        error: f.error * slack,
                        share: f.share * slack,
                        noise: f.noise * slack,
                        rms: f.rms * slack,
                        ..*f
                    };
                    let (score, feasible) = judge(&lower(&a.nominal), &lower(&l.nominal));
                    if feasible && next.is_none_or(|(s, _, _)| score < s) {
                        next = Some((score, i, j));
                    }
                }
            }
            let Some((lower, i, j)) = next else { break };
            if best.is_some_and(|(s, _, _)| lower >= s) {
                break;
            }
            examined[i][j] = true;
            let (Some(fa), Some(fl)) = (self.certify(&mut ang, i)?, self.certify(&mut lin, j)?)
            else {
                continue;
            };
            let (score, feasible) = judge(&fa, &fl);
            if feasible && best.is_none_or(|(s, _, _)| score < s) {
                best = Some((score, i, j));
            }
        }
        let infeasible = |constraint, best: f64, required: f64| {
            Error::new(
                "goal",
                ErrorKind::Infeasible {
                    constraint,
                    best,
                    required,
                    budget: None,
                },
            )
        };
        let Some((_, i, j)) = best else {
            // what can be had: every grid point certified over its range
            let mut all = [[None; CANDIDATES]; 2];
            for (side, out) in [(&mut ang, 0), (&mut lin, 1)] {
                for (i, slot) in all[out][..side.front.len].iter_mut().enumerate() {
                    *slot = self.certify(side, i)?;
                }
            }
            for (side, ch, out) in [(&ang, "angular", 0), (&lin, "linear", 1)] {
                if all[out][..side.front.len].iter().all(Option::is_none) {
                    let r = &side.request.inertia;
                    let ratio = to_f64(r.max) / to_f64(r.min);
                    return Err(infeasible(Constraint::InertiaRange, ratio, ratio).in_channel(ch));
                }
            }
            let (mut least_share, mut least_noise) = (f64::INFINITY, f64::INFINITY);
            let mut least_error = [f64::INFINITY; 2];
            // the pair that asks the least of the motors, and the largest
            // factor on the disturbances some pair carries: the
            // disturbance's terms scale with its class and bound, the
            // others do not
            let mut thriftiest: Option<(Figures, Figures)> = None;
            let mut load_scale = 0.0_f64;
            for a in all[0][..ang.front.len].iter().flatten() {
                for l in all[1][..lin.front.len].iter().flatten() {
                    let share = a.share + l.share;
                    if share < least_share {
                        thriftiest = Some((*a, *l));
                    }
                    least_share = least_share.min(share);
                    if a.noise + l.noise <= share_max {
                        let room = 1.0 - (a.noise + a.initial + l.noise + l.initial);
                        let disturbance = a.bound + a.transient + l.bound + l.transient;
                        if room > 0.0 && disturbance > 0.0 {
                            load_scale = load_scale.max(room / disturbance);
                        }
                    }
                    if share < 1.0 || !motors_bind {
                        least_noise = least_noise.min(a.noise + l.noise);
                        if a.noise + l.noise <= share_max {
                            least_error[0] = least_error[0].min(a.error);
                            least_error[1] = least_error[1].min(l.error);
                        }
                    }
                }
            }
            if least_share >= 1.0 && motors_bind {
                let mut e = infeasible(Constraint::Motors, least_share, 1.0);
                if let (Some((a, l)), ErrorKind::Infeasible { budget, .. }) =
                    (thriftiest, &mut e.kind)
                {
                    *budget = Some(MotorBudget {
                        angular: channel_budget(&a, t_max),
                        linear: channel_budget(&l, f_max),
                        load_scale: f32_down(load_scale, 1e3),
                    });
                }
                return Err(e);
            }
            if least_noise > share_max && motors_bind {
                return Err(infeasible(Constraint::Noise, least_noise, share_max));
            }
            let (ch, best, required) = if least_error[0] > target[0] {
                ("angular", least_error[0], target[0])
            } else {
                ("linear", least_error[1], target[1])
            };
            return Err(infeasible(Constraint::ErrorTarget, best, required).in_channel(ch));
        };
        let (mut a, mut l) = (ang.front.list[i], lin.front.list[j]);
        if !motors_bind {
            // nothing couples the channels under the RMS goal: each is
            // refined on its own from the grid's best
            a = self.refine(&mut ang, a)?;
            l = self.refine(&mut lin, l)?;
        }
        // the chosen pair was certified over its ranges in the search
        let (Some(fa), Some(fl)) = (a.range.flatten(), l.range.flatten()) else {
            return Err(Error::new("goal", ErrorKind::NonFinite));
        };
        let config = self.config(&a, &l)?;
        // what is handed back is what a controller accepts
        crate::control::velocity::VelocityController::new(&config)?;
        let certificate =
            config.track_compatibility(&self.load(&self.angular), &self.load(&self.linear))?;
        let (wa, wl) = (
            certificate
                .angular
                .worst_input
                .ok_or(Error::new("disturbance_bound", ErrorKind::NonFinite))?,
            certificate
                .linear
                .worst_input
                .ok_or(Error::new("disturbance_bound", ErrorKind::NonFinite))?,
        );
        let motor_share = to_f64(wa) / t_max + to_f64(wl) / f_max;
        let track_speed_error = to_f64(certificate.linear.peak_error)
            + half_spacing * to_f64(certificate.angular.peak_error);
        // slack of each constraint at the chosen pair, relative
        let t = to_f64(period);
        let period_slack = (1.0 - a.omega_o.max(l.omega_o) * t / 1.9)
            .min(1.0 - a.omega_c.max(l.omega_c) * t / 0.8);
        // the RMS goal does not hold the motors to their worst case: its
        // slack cannot bind
        let motor_slack = if motors_bind {
            1.0 - motor_share
        } else {
            f64::INFINITY
        };
        let mut slacks = [
            (Constraint::Motors, motor_slack),
            (
                Constraint::Noise,
                if !motors_bind {
                    f64::INFINITY
                } else if share_max > 0.0 {
                    1.0 - (fa.noise + fl.noise) / share_max
                } else {
                    0.0
                },
            ),
            (Constraint::Period, period_slack),
        ];
        if let Goal::MeetError { .. } = self.goal {
            slacks[2] = (
                Constraint::ErrorTarget,
                (1.0 - fa.error / target[0]).min(1.0 - fl.error / target[1]),
            );
        }
        let mut binding = slacks
            .iter()
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map_or(Constraint::Motors, |s| s.0);
        // a faster controller failed over the range or missed its margins,
        // and nothing else is close to binding
        let stops = |side: &mut Side<'_, T>, c: &Candidate| -> Result<Option<Constraint>, Error> {
            let (k, r) = c.at;
            if k + 1 >= OMEGA_STEPS {
                return Ok(None);
            }
            if let Some(why) = side.excluded[(k + 1) * RATIOS.len() + r] {
                return Ok(Some(why));
            }
            match side.front.list[..side.front.len]
                .iter()
                .position(|x| x.at == (k + 1, r))
            {
                Some(n) => Ok(self
                    .certify(side, n)?
                    .is_none()
                    .then_some(Constraint::InertiaRange)),
                None => Ok(None),
            }
        };
        let stop = match stops(&mut ang, &a)? {
            Some(c) => Some(c),
            None => stops(&mut lin, &l)?,
        };
        if let Some(c) = stop {
            if slacks.iter().all(|s| s.1 > 0.05) {
                binding = c;
            }
        }
        let margins = config.margins(&self.angular.inertia, &self.linear.inertia)?;
        if !motors_bind {
            // the refinement stops where a margin requirement does: the
            // requirement within 1 % of its limit binds
            let required = self.margins.check(t)?;
            for m in [&margins.angular, &margins.linear] {
                let m = to_f64_margins(m);
                let values = [
                    (Constraint::DelayMargin, m.delay.seconds, required[0]),
                    (
                        Constraint::PhaseMargin,
                        m.phase.map_or(f64::INFINITY, |p| p.degrees),
                        required[1],
                    ),
                    (
                        Constraint::GainMargin,
                        m.gain_db().unwrap_or(f64::INFINITY),
                        required[2],
                    ),
                ];
                if let Some((c, _, _)) = values
                    .into_iter()
                    .find(|&(_, v, r)| r > 0.0 && v <= 1.01 * r)
                {
                    binding = c;
                }
            }
        }
        Ok(Tuning {
            config,
            angular: Bandwidths {
                omega_c: convert(a.omega_c),
                omega_o: convert(a.omega_o),
            },
            linear: Bandwidths {
                omega_c: convert(l.omega_c),
                omega_o: convert(l.omega_o),
            },
            certificate,
            track_speed_error: crate::certify::round_up(track_speed_error)?,
            motor_share: crate::certify::round_up(motor_share)?,
            noise_share: crate::certify::round_up(fa.noise + fl.noise)?,
            rms_track_speed_error: match self.goal {
                Goal::SmallestRms { .. } => {
                    Some(crate::certify::round_up(fl.rms + half_spacing * fa.rms)?)
                }
                _ => None,
            },
            binding,
            margins,
            refused: ang.refused + lin.refused,
            budget: MotorBudget {
                angular: channel_budget(&fa, t_max),
                linear: channel_budget(&fl, f_max),
                load_scale: f32_down(
                    (1.0 - (fa.noise + fa.initial + fl.noise + fl.initial)).max(0.0)
                        / (fa.bound + fa.transient + fl.bound + fl.transient),
                    1e3,
                ),
            },
            requirements: self.margins,
        })
    }

    fn load(&self, ch: &ChannelRequest<T>) -> Load<T> {
        Load {
            inertia: Some(ch.inertia),
            ..ch.load
        }
    }

    /// The channel's configuration for bandwidths `(ω_c, ω_o)`.
    fn channel(&self, ch: &ChannelRequest<T>, omega_c: f64, omega_o: f64) -> AdrcConfig<T> {
        let (lo, hi) = (ch.inertia.min, ch.inertia.max);
        let two: T = convert(2.0);
        AdrcConfig {
            // the harmonic mean: the range's centre in 1/inertia
            inertia: two * lo * hi / (lo + hi),
            controller: PiGains::Bandwidth {
                omega_c: convert(omega_c),
            },
            observer: ObserverGains::Bandwidth {
                omega_o: convert(omega_o),
            },
            discretization: self.discretization,
            output_limit: None,
            plausibility: Plausibility::default(),
            actuator: self.actuator,
        }
    }

    fn config(&self, a: &Candidate, l: &Candidate) -> Result<VelocityConfig<T>, Error> {
        Ok(VelocityConfig {
            period: self.period,
            angular: self.channel(&self.angular, a.omega_c, a.omega_o),
            linear: self.channel(&self.linear, l.omega_c, l.omega_o),
            mixer: self.mixer,
            conditioning: self.conditioning,
        })
    }

    /// One channel's grid points that are stable at its own inertia, with
    /// their nominal figures.
    fn side<'a>(&self, ch: &'a ChannelRequest<T>, limit: f64) -> Result<Side<'a, T>, Error> {
        let t = to_f64(self.period);
        let load = &ch.load;
        let d = load
            .disturbance_bound
            .map(|d| non_negative("disturbance_bound", d).map(to_f64))
            .transpose()?
            .ok_or(Error::new("disturbance_bound", ErrorKind::NonFinite))?;
        let [x1, x2] = load.initial_estimation_error;
        let initial = [
            to_f64(non_negative("initial_error", load.initial_error)?),
            to_f64(non_negative("initial_estimation_error", x1)?),
            to_f64(non_negative("initial_estimation_error", x2)?),
        ];
        let mut side = Side {
            request: ch,
            limit,
            d,
            initial,
            front: Front {
                list: [Candidate::default(); CANDIDATES],
                len: 0,
            },
            excluded: [None; CANDIDATES],
            refused: 0,
            // the request's own channel, told apart by address
            stochastic: match self.goal {
                Goal::SmallestRms { angular, linear } => {
                    Some(if core::ptr::eq(ch, &self.angular) {
                        angular
                    } else {
                        linear
                    })
                }
                _ => None,
            },
        };
        let (lo, hi) = (
            positive("min", ch.inertia.min)?,
            positive("max", ch.inertia.max)?,
        );
        if lo > hi {
            return Err(Error::new("min", ErrorKind::Mismatch));
        }
        let required = self.margins.check(t)?;
        let screen = !self.margins.is_none();
        // the best each requirement allows over the grid, and the grid point
        // nearest to meeting them all: what an infeasible request reports
        let mut best = [0.0_f64; 3];
        let mut nearest: Option<(f64, Constraint, f64)> = None;
        let mut screened = 0;
        for k in 0..OMEGA_STEPS {
            // ω_c T from 0.002 to 0.8, geometric
            let wct = 0.002 * cx::exp(cx::ln(400.0) * k as f64 / (OMEGA_STEPS - 1) as f64);
            for (r, ratio) in RATIOS.into_iter().enumerate() {
                if wct * ratio >= 1.9 {
                    continue;
                }
                let (omega_c, omega_o) = (wct / t, wct * ratio / t);
                let cfg = self.channel(ch, omega_c, omega_o);
                let nominal = InertiaRange::nominal(cfg.inertia);
                let mut refused = false;
                let nominal = self.figures(&side, &cfg, &nominal, &mut refused)?;
                side.refused += usize::from(refused);
                if let Some(nominal) = nominal {
                    if screen {
                        let m = match cfg.margins(self.period, lo, hi) {
                            Ok(m) => to_f64_margins(&m),
                            // unstable somewhere in the range: not a candidate
                            Err(e) if matches!(e.kind, ErrorKind::OutOfRange { .. }) => continue,
                            Err(_) => {
                                side.refused += 1;
                                continue;
                            }
                        };
                        screened += 1;
                        best[0] = best[0].max(m.delay.seconds);
                        best[1] = best[1].max(m.phase.map_or(f64::INFINITY, |p| p.degrees));
                        best[2] = best[2].max(m.gain_db().unwrap_or(f64::INFINITY));
                        if let Some(miss) = shortfall(&m, &required) {
                            if nearest.is_none_or(|(s, _, _)| miss.0 > s) {
                                nearest = Some(miss);
                            }
                            side.excluded[k * RATIOS.len() + r] = Some(miss.1);
                            continue;
                        }
                    }
                    side.front.list[side.front.len] = Candidate {
                        omega_c,
                        omega_o,
                        at: (k, r),
                        nominal,
                        range: None,
                    };
                    side.front.len += 1;
                }
            }
        }
        if side.front.len == 0 && screened > 0 {
            // what fails: a requirement no grid point reaches, or else the
            // one the nearest grid point misses
            let (constraint, value, req) = [
                (Constraint::DelayMargin, best[0], required[0]),
                (Constraint::PhaseMargin, best[1], required[1]),
                (Constraint::GainMargin, best[2], required[2]),
            ]
            .into_iter()
            .find(|(_, b, r)| b < r)
            .or_else(|| {
                nearest.map(|(_, c, v)| {
                    let i = match c {
                        Constraint::DelayMargin => 0,
                        Constraint::PhaseMargin => 1,
                        _ => 2,
                    };
                    (c, v, required[i])
                })
            })
            .unwrap_or((Constraint::DelayMargin, best[0], required[0]));
            let kind = ErrorKind::Infeasible {
                constraint,
                best: value,
                required: req,
                budget: None,
            };
            return Err(Error::new("margins", kind));
        }
        Ok(side)
    }

    /// The RMS goal's refinement of one channel around the grid's best `c`:
    /// a pattern search in `(ln ω_c, ln ω_o/ω_c)`, from half a grid step,
    /// halving the step until it is below 1 %, each point held to what a
    /// grid point is (the margins over the range, certified over the range,
    /// within the grid's bounds) and taken only when its RMS is smaller.
    fn refine(&self, side: &mut Side<'_, T>, c: Candidate) -> Result<Candidate, Error> {
        let Some(Some(mut best)) = c.range else {
            return Ok(c);
        };
        let t = to_f64(self.period);
        let required = self.margins.check(t)?;
        let (lo, hi) = (side.request.inertia.min, side.request.inertia.max);
        let mut at = c;
        let mut step = 0.5 * cx::ln(400.0) / (OMEGA_STEPS - 1) as f64;
        let (min_ratio, max_ratio) = (RATIOS[0], RATIOS[RATIOS.len() - 1]);
        while step > 0.01 {
            let mut moved = false;
            for (dc, dr) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let omega_c = at.omega_c * cx::exp(dc * step);
                let ratio = at.omega_o / at.omega_c * cx::exp(dr * step);
                let omega_o = omega_c * ratio;
                if !(0.002..=0.8).contains(&(omega_c * t))
                    || omega_o * t >= 1.9
                    || !(min_ratio..=max_ratio).contains(&ratio)
                {
                    continue;
                }
                let cfg = self.channel(side.request, omega_c, omega_o);
                match cfg.margins(self.period, lo, hi) {
                    Ok(m) if shortfall(&to_f64_margins(&m), &required).is_none() => {}
                    Ok(_) | Err(_) => continue,
                }
                let mut refused = false;
                let Some(f) = self.figures(side, &cfg, &side.request.inertia, &mut refused)? else {
                    continue;
                };
                if f.rms < best.rms {
                    best = f;
                    at = Candidate {
                        omega_c,
                        omega_o,
                        range: Some(Some(f)),
                        ..at
                    };
                    moved = true;
                    break;
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        Ok(at)
    }

    /// Grid point `i`'s figures over its channel's range (computed once);
    /// `None` when it is not certified there.
    fn certify(&self, side: &mut Side<'_, T>, i: usize) -> Result<Option<Figures>, Error> {
        if let Some(f) = side.front.list[i].range {
            return Ok(f);
        }
        let c = side.front.list[i];
        let cfg = self.channel(side.request, c.omega_c, c.omega_o);
        let mut refused = false;
        let f = self.figures(side, &cfg, &side.request.inertia, &mut refused)?;
        side.refused += usize::from(refused);
        side.front.list[i].range = Some(f);
        Ok(f)
    }

    /// A configuration's certified figures over `range`; `None` when it is
    /// unstable or not certifiable there, with `refused` set when a
    /// certificate refused a loop that is not known to be unstable.
    fn figures(
        &self,
        side: &Side<'_, T>,
        cfg: &AdrcConfig<T>,
        range: &InertiaRange<T>,
        refused: &mut bool,
    ) -> Result<Option<Figures>, Error> {
        let load = &side.request.load;
        let noise = load.measurement_noise;
        let pieces = match cfg.pieces(self.period, &load.class, noise, range, side.initial) {
            Ok(p) => p,
            Err(e) => {
                return match e.kind {
                    ErrorKind::UnstableDiscretization { .. }
                    | ErrorKind::TooFastForPeriod { .. }
                    | ErrorKind::NotHurwitz => Ok(None),
                    ErrorKind::RangeTooWide { .. }
                    | ErrorKind::BeyondPrecision { .. }
                    | ErrorKind::IllConditioned { .. } => {
                        *refused = true;
                        Ok(None)
                    }
                    _ => Err(e),
                }
            }
        };
        let c = range_verdict::<f64>(&pieces, side.limit, Some(side.d), side.initial)?;
        let [e0, x1, x2] = side.initial;
        let (mut noise, mut transient, mut initial) = (0.0_f64, 0.0_f64, 0.0_f64);
        for p in pieces.iter() {
            noise = noise.max(p.noise[2]);
            transient = transient.max(p.disturbance[2]);
            initial = initial.max(p.effort[0] * e0 + p.effort[1] * x1 + p.effort[2] * x2);
        }
        // the expected error: the worst of the range's ends and the
        // controller's own inertia (so the nominal figure bounds the
        // range's from below, as the search needs)
        let mut rms = 0.0_f64;
        if let Some(inputs) = side.stochastic {
            for b in [range.min, cfg.inertia, range.max] {
                match cfg.rms_error(self.period, b, &inputs) {
                    Ok(r) => rms = rms.max(to_f64(r)),
                    Err(_) => {
                        *refused = true;
                        return Ok(None);
                    }
                }
            }
        }
        Ok(Some(Figures {
            error: c.peak_error,
            share: c.worst_input.unwrap_or(f64::INFINITY) / side.limit,
            noise: noise / side.limit,
            bound: side.d / side.limit,
            transient: transient / side.limit,
            initial: initial / side.limit,
            rms,
        }))
    }
}

/// A channel's margins in f64, for comparing with the requirements.
fn to_f64_margins<T: RealField + Copy>(m: &Margins<T>) -> Margins<f64> {
    use crate::certify::{DelayMargin, DiskMargin, GainMargin, PhaseMargin};
    let g = |g: Option<GainMargin<T>>| {
        g.map(|g| GainMargin {
            factor: to_f64(g.factor),
            db: to_f64(g.db),
            frequency: to_f64(g.frequency),
        })
    };
    Margins {
        gain_up: g(m.gain_up),
        gain_down: g(m.gain_down),
        phase: m.phase.map(|p| PhaseMargin {
            degrees: to_f64(p.degrees),
            frequency: to_f64(p.frequency),
        }),
        delay: DelayMargin {
            seconds: to_f64(m.delay.seconds),
            samples: m.delay.samples,
            frequency: to_f64(m.delay.frequency),
        },
        disk: DiskMargin {
            distance: to_f64(m.disk.distance),
            frequency: to_f64(m.disk.frequency),
        },
    }
}

/// A channel's part of the motors' worst case, in the error's f32.
fn channel_budget(f: &Figures, limit: f64) -> ChannelBudget {
    // shares rounded to nearest: they are reported, not relied on
    ChannelBudget {
        limit: limit as f32,
        bound: f.bound as f32,
        transient: f.transient as f32,
        noise: f.noise as f32,
        initial: f.initial as f32,
    }
}

/// `x ≥ 0` rounded down to a multiple of `1/scale`, then to the largest
/// f32 not above it (0 for NaN or a negative `x`, infinity for infinity:
/// no disturbance to scale).
fn f32_down(x: f64, scale: f64) -> f32 {
    if x == f64::INFINITY {
        return f32::INFINITY;
    }
    if !(x.is_finite() && x > 0.0) {
        return 0.0;
    }
    let x = cx::floor(x * scale) / scale;
    let y = x as f32;
    if f64::from(y) > x {
        f32::from_bits(y.to_bits() - 1)
    } else {
        y
    }
}
