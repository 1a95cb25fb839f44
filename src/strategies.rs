//! Property testing of a tuning against every disturbance it may meet
//! (feature `proptest`).
//!
//! [`disturbances`] generates disturbances of a given class with given
//! constants; [`check_controller`] runs a [`VelocityController`]
//! configuration against one per channel on the saturated plant and fails
//! the test case when anything the simulation shows contradicts the
//! certificate of the loop as it runs ([`SampledLoop`](crate::SampledLoop)):
//!
//! ```
//! use adrc::strategies::{check_controller, disturbances};
//! use adrc::{DisturbanceClass, Velocities, VelocityConfig};
//! use proptest::prelude::*;
//!
//! // friction on the tracks: drifting at up to 0.5 N·m/s, jumping by up to
//! // 1 N·m at least 0.5 s apart, never above 3 N·m; the force likewise
//! let yaw = DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 0.5 };
//! let surge = DisturbanceClass::RateAndJumps { rate: 2.0, jump: 5.0, dwell: 0.5 };
//! proptest!(ProptestConfig::with_cases(8), |(
//!     d_tau in disturbances(yaw, 3.0).unwrap(),
//!     d_force in disturbances(surge, 15.0).unwrap(),
//! )| {
//!     let config = VelocityConfig::<f64>::paper_experiment();
//!     let reference = Velocities { linear: 0.3, angular: 0.5 };
//!     let report = check_controller(&config, reference, &d_tau, &d_force, 10.0)?;
//!     prop_assert!(report.compatible, "the motors may saturate: {report:?}");
//! });
//! ```

use std::vec::Vec;

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

use crate::certify::{Bounds, DisturbanceClass, SaturationQuery};
use crate::control::velocity::{Velocities, VelocityConfig, VelocityController};
use crate::error::{non_negative, positive, Error};
use crate::model::disturbance::{Disturbance, Profile};
use crate::model::plant::{PlantConfig, SaturatedScalarPlant};
use crate::{AdrcConfig, Channel, Load};

/// A generated disturbance: sines (zero at `t = 0`), a continuous piecewise
/// linear part, and piecewise-constant levels.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// `(amplitude, frequency)` of `a·sin(ωt)`.
    pub sines: Vec<(f64, f64)>,
    /// `(time, slope)`: the slope from each time on, the value continuous.
    pub slopes: Vec<(f64, f64)>,
    /// `(time, level)`: piecewise-constant levels, zero before the first.
    pub levels: Vec<(f64, f64)>,
}

impl Generated {
    fn ramp(&self, t: f64) -> f64 {
        let mut value = 0.0;
        for (i, &(start, slope)) in self.slopes.iter().enumerate() {
            let end = self.slopes.get(i + 1).map_or(f64::INFINITY, |s| s.0);
            if t > start {
                value += slope * (t.min(end) - start);
            }
        }
        value
    }
}

impl Disturbance<f64> for Generated {
    fn value(&self, t: f64) -> f64 {
        let sines: f64 = self.sines.iter().map(|&(a, w)| a * (w * t).sin()).sum();
        let level = self
            .levels
            .iter()
            .rev()
            .find(|&&(s, _)| t >= s)
            .map_or(0.0, |l| l.1);
        sines + self.ramp(t) + level
    }

    fn profile(&self) -> Profile<f64> {
        let rate = self.sines.iter().map(|&(a, w)| a.abs() * w).sum::<f64>()
            + self.slopes.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
        let (mut previous, mut jump, mut variation, mut level_max) =
            (0.0_f64, 0.0_f64, 0.0, 0.0_f64);
        let mut dwell: Option<f64> = None;
        for (i, &(t, level)) in self.levels.iter().enumerate() {
            let h = (level - previous).abs();
            jump = jump.max(h);
            variation += h;
            level_max = level_max.max(level.abs());
            previous = level;
            if i > 0 {
                let gap = t - self.levels[i - 1].0;
                dwell = Some(dwell.map_or(gap, |d| d.min(gap)));
            }
        }
        // the piecewise-linear part peaks at a knot (or runs away)
        let last_slope = self.slopes.last().map_or(0.0, |s| s.1);
        let ramp_max = self
            .slopes
            .iter()
            .map(|&(t, _)| self.ramp(t).abs())
            .fold(0.0, f64::max);
        let sines_max: f64 = self.sines.iter().map(|s| s.0.abs()).sum();
        let smooth =
            self.sines.iter().all(|s| s.0 == 0.0) && self.slopes.iter().all(|s| s.1 == 0.0);
        Profile {
            magnitude: (last_slope == 0.0).then_some(sines_max + ramp_max + level_max),
            rate,
            jump,
            dwell,
            variation: smooth.then_some(variation),
        }
    }
}

/// Sines with rates adding up to at most `rate` and amplitudes to at most
/// `magnitude`.
fn sines(rate: f64, magnitude: f64) -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((-1.0..1.0_f64, 0.1..50.0_f64), 0..4).prop_map(move |v| {
        let r: f64 = v.iter().map(|&(a, w)| a.abs() * w).sum();
        let m: f64 = v.iter().map(|&(a, _)| a.abs()).sum();
        let k = if r > 0.0 {
            (rate / r).min(magnitude / m)
        } else {
            0.0
        };
        v.into_iter().map(|(a, w)| (a * k, w)).collect()
    })
}

/// Disturbances of `class` with `sup|d| ≤ magnitude`, over the first 20 s
/// (their features all fall there; what follows is constant or periodic).
///
/// - Bounded rate: sines and a bang-bang piecewise-linear part whose rates
///   add up to the class's rate, kept within the magnitude.
/// - Bounded variation: piecewise-constant levels whose jumps add up to at
///   most the variation.
/// - Rate and jumps: sines within the rate plus levels whose jumps stay
///   within the jump height, at least the dwell apart.
///
/// # Errors
/// A negative or non-finite constant of the class or `magnitude`, or a dwell
/// that is not positive.
pub fn disturbances(
    class: DisturbanceClass<f64>,
    magnitude: f64,
) -> Result<BoxedStrategy<Generated>, Error> {
    non_negative("magnitude", magnitude)?;
    match class {
        DisturbanceClass::BoundedRate { rate } => non_negative("rate", rate).map(|_| ()),
        DisturbanceClass::BoundedVariation { variation } => {
            non_negative("variation", variation).map(|_| ())
        }
        DisturbanceClass::RateAndJumps { rate, jump, dwell } => {
            non_negative("rate", rate)?;
            non_negative("jump", jump)?;
            positive("dwell", dwell).map(|_| ())
        }
    }?;
    Ok(match class {
        DisturbanceClass::BoundedRate { rate } => (
            sines(rate, magnitude / 2.0),
            0.0..1.0_f64,
            prop::collection::vec((0.05..3.0_f64, any::<bool>()), 1..8),
        )
            .prop_map(move |(sines, share, knots)| {
                // the sines take (1 − share) of the rate, the ramp the rest,
                // turning back whenever it would leave ±magnitude/2
                let sines: Vec<_> = sines
                    .into_iter()
                    .map(|(a, w)| (a * (1.0 - share), w))
                    .collect();
                let slope = share * rate;
                let (mut t, mut value, mut slopes) = (0.0, 0.0_f64, Vec::new());
                for (gap, up) in knots {
                    let s = if up { slope } else { -slope };
                    let end = value + s * gap;
                    let s = if end.abs() > magnitude / 2.0 { -s } else { s };
                    slopes.push((t, s));
                    value = (value + s * gap).clamp(-magnitude / 2.0, magnitude / 2.0);
                    t += gap;
                }
                slopes.push((t, 0.0));
                let mut g = Generated {
                    sines,
                    slopes,
                    levels: Vec::new(),
                };
                clamp_ramp(&mut g, magnitude / 2.0);
                g
            })
            .boxed(),
        DisturbanceClass::BoundedVariation { variation } => {
            prop::collection::vec((0.0..20.0_f64, -1.0..1.0_f64), 1..6)
                .prop_map(move |mut steps| {
                    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let total: f64 = steps.iter().map(|s| s.1.abs()).sum::<f64>().max(1e-12);
                    let k = variation.min(magnitude) / total;
                    let mut level = 0.0;
                    let levels = steps
                        .into_iter()
                        .map(|(t, h)| {
                            level += h * k;
                            (t, level)
                        })
                        .collect();
                    Generated {
                        sines: Vec::new(),
                        slopes: Vec::new(),
                        levels,
                    }
                })
                .boxed()
        }
        DisturbanceClass::RateAndJumps { rate, jump, dwell } => (
            sines(rate, magnitude / 2.0),
            0.0..1.0_f64,
            prop::collection::vec((0.0..1.0_f64, -1.0..1.0_f64), 1..10),
        )
            .prop_map(move |(sines, first, jumps)| {
                let room = magnitude - sines.iter().map(|s| s.0.abs()).sum::<f64>();
                let (mut t, mut level, mut levels) = (first * dwell, 0.0_f64, Vec::new());
                for (gap, h) in jumps {
                    level = (level + h * jump).clamp(-room, room);
                    levels.push((t, level));
                    t += dwell * (1.0 + gap);
                }
                Generated {
                    sines,
                    slopes: Vec::new(),
                    levels,
                }
            })
            .boxed(),
    })
}

/// Longest run [`check_controller`] and [`check_channel`] accept, in
/// samples.
const MAX_STEPS: f64 = 1e7;

/// The number of samples in `horizon` at `period`, or why not.
fn steps(horizon: f64, period: f64) -> Result<usize, TestCaseError> {
    let n = horizon / period;
    if !(horizon > 0.0 && n.is_finite() && n <= MAX_STEPS) {
        return Err(TestCaseError::fail(std::format!(
            "horizon {horizon} s must be positive and at most {MAX_STEPS} samples"
        )));
    }
    Ok(n.ceil() as usize)
}

/// Moves the knots' slopes so that the ramp stays within `±limit`.
fn clamp_ramp(g: &mut Generated, limit: f64) {
    let mut value = 0.0_f64;
    for i in 0..g.slopes.len().saturating_sub(1) {
        let (t, s) = g.slopes[i];
        let gap = g.slopes[i + 1].0 - t;
        let end = value + s * gap;
        if end.abs() > limit {
            // slow down to land on the limit
            let target = limit.copysign(end);
            g.slopes[i].1 = (target - value) / gap;
        }
        value += g.slopes[i].1 * gap;
    }
}

/// What one channel did against its certificate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelReport {
    /// The certified bounds of the sampled loop from rest.
    pub bounds: Bounds<f64>,
    /// Certified bound on `|e|` including the initial error.
    pub error_bound: f64,
    /// Certified bound on `|u|`, `None` for an unbounded disturbance.
    pub input_bound: Option<f64>,
    /// Largest `|e|` seen.
    pub worst_error: f64,
    /// Largest `|d̄ − x̂₂|` seen.
    pub worst_estimation: f64,
    /// Largest `|u|` seen (command after the channel bound).
    pub worst_input: f64,
}

/// What [`check_controller`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Angular channel.
    pub angular: ChannelReport,
    /// Linear channel.
    pub linear: ChannelReport,
    /// The controller-level certificate
    /// ([`VelocityConfig::track_compatibility`]) excludes saturation of both
    /// tracks.
    pub compatible: bool,
    /// Its bound on each track's torque (N·m), `None` for an unbounded
    /// disturbance.
    pub track_bound: Option<f64>,
    /// Largest `|τ_l|`, `|τ_r|` sent (N·m).
    pub worst_track: f64,
    /// Samples at which a track or a channel bound was active.
    pub saturated_samples: usize,
}

/// Runs `config` from rest with constant `reference` for `horizon` seconds
/// on the paper's channel model (eqs. 15-16, the mixer's saturation
/// applied), with total disturbances `d_tau` (N·m) and `d_force` (N), and
/// checks every sample against the certificates of the loops as they run.
///
/// Fails the test case when:
/// - the certificates say compatible and a sample saturates;
/// - no sample saturated (so the loop was linear) and an error, an
///   estimation error or an input exceeds its certified bound;
/// - a disturbance fits no class, or a loop cannot be certified (unstable
///   at its period, or a dwell shorter than a period);
/// - the horizon is not positive or longer than 10⁷ samples.
///
/// # Errors
/// The failing test case, with what was seen and what was certified.
pub fn check_controller(
    config: &VelocityConfig<f64>,
    reference: Velocities<f64>,
    d_tau: &impl Disturbance<f64>,
    d_force: &impl Disturbance<f64>,
    horizon: f64,
) -> Result<Report, TestCaseError> {
    let mut controller = VelocityController::new(config).map_err(|e| fail("configuration", e))?;
    let period = config.period;
    let verdict = config
        .track_compatibility(
            &load(d_tau, reference.angular)?,
            &load(d_force, reference.linear)?,
        )
        .map_err(|e| fail("certificate", e))?;
    let (ang, lin, compatible) = (verdict.angular, verdict.linear, verdict.compatible);

    let plant = |b| {
        SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: b,
                input_limit: None,
                panels: 8,
            },
            0.0,
        )
    };
    let mut yaw = plant(config.angular.inertia).map_err(|e| fail("plant", e))?;
    let mut surge = plant(config.linear.inertia).map_err(|e| fail("plant", e))?;
    let steps = steps(horizon, period)?;
    let mut seen = [[0.0_f64; 3]; 2];
    let (mut saturated_samples, mut worst_track) = (0, 0.0_f64);
    for k in 0..steps {
        let t = period * k as f64;
        let measured = Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        };
        let out = controller.step(reference, measured);
        worst_track = worst_track
            .max(out.tracks.left.abs())
            .max(out.tracks.right.abs());
        let a = yaw.advance(out.tracks.torque, t, period, |s| d_tau.value(s));
        let l = surge.advance(out.tracks.force, t, period, |s| d_force.value(s));
        if out.angular.saturated || out.linear.saturated {
            saturated_samples += 1;
        }
        for (i, (ch, step)) in [(&out.angular, a), (&out.linear, l)]
            .into_iter()
            .enumerate()
        {
            seen[i][0] = seen[i][0].max(ch.error.abs());
            seen[i][1] = seen[i][1].max((step.mean_disturbance - ch.disturbance).abs());
            seen[i][2] = seen[i][2].max(ch.output.abs());
        }
    }
    let report = |c: &crate::Compatibility<f64>, s: [f64; 3]| ChannelReport {
        bounds: c.bounds,
        error_bound: c.peak_error,
        input_bound: c.worst_input,
        worst_error: s[0],
        worst_estimation: s[1],
        worst_input: s[2],
    };
    let result = Report {
        angular: report(&ang, seen[0]),
        linear: report(&lin, seen[1]),
        compatible,
        track_bound: verdict.worst_track_torque,
        worst_track,
        saturated_samples,
    };
    if compatible {
        prop_assert_eq!(
            saturated_samples,
            0,
            "certified compatible, yet saturated: {:?}",
            result
        );
    }
    if saturated_samples == 0 {
        within_bounds(&result.angular, &result)?;
        within_bounds(&result.linear, &result)?;
        if let Some(bound) = result.track_bound {
            prop_assert!(
                worst_track <= bound * (1.0 + 1e-9) + 1e-12,
                "track torque above its bound: {:?}",
                result
            );
        }
    }
    Ok(result)
}

/// The same check for one channel alone at the sample period `period` (s),
/// against its own output bound (none when `output_limit` is `None`).
///
/// # Errors
/// As [`check_controller`].
pub fn check_channel(
    config: &AdrcConfig<f64>,
    period: f64,
    reference: f64,
    d: &impl Disturbance<f64>,
    horizon: f64,
) -> Result<ChannelReport, TestCaseError> {
    let mut channel = crate::Adrc::new(config, period).map_err(|e| fail("configuration", e))?;
    let verdict = certify(config, period, d, reference, channel.output_limit())?;
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: config.inertia,
            input_limit: config.output_limit,
            panels: 8,
        },
        0.0,
    )
    .map_err(|e| fail("plant", e))?;
    let (mut seen, mut saturated) = ([0.0_f64; 3], 0usize);
    for k in 0..steps(horizon, period)? {
        let t = period * k as f64;
        let out = channel.step(reference, plant.output());
        let step = plant.advance(out.output, t, period, |s| d.value(s));
        saturated += usize::from(out.saturated);
        seen[0] = seen[0].max(out.error.abs());
        seen[1] = seen[1].max((step.mean_disturbance - out.disturbance).abs());
        seen[2] = seen[2].max(out.output.abs());
    }
    let report = ChannelReport {
        bounds: verdict.bounds,
        error_bound: verdict.peak_error,
        input_bound: verdict.worst_input,
        worst_error: seen[0],
        worst_estimation: seen[1],
        worst_input: seen[2],
    };
    if verdict.compatible {
        prop_assert_eq!(
            saturated,
            0,
            "certified compatible, yet saturated: {:?}",
            report
        );
    }
    if saturated == 0 {
        within_bounds(&report, &report)?;
    }
    Ok(report)
}

fn fail(what: &str, e: crate::Error) -> TestCaseError {
    TestCaseError::fail(std::format!("{what}: {e}"))
}

/// The sampled loop's compatibility verdict for `d`, from an initial
/// tracking error `|reference|`.
fn certify(
    config: &AdrcConfig<f64>,
    period: f64,
    d: &dyn Disturbance<f64>,
    reference: f64,
    limit: f64,
) -> Result<crate::Compatibility<f64>, TestCaseError> {
    let load = load(d, reference)?;
    config
        .sampled_loop(period)
        .and_then(|s| {
            s.compatibility(&SaturationQuery {
                class: load.class,
                disturbance_bound: load.disturbance_bound,
                input_limit: limit,
                initial_error: load.initial_error,
                initial_estimation_error: load.initial_estimation_error,
            })
        })
        .map_err(|e| fail("certificate", e))
}

/// What a channel meets when `d` acts and it starts at rest `|reference|`
/// away from its reference.
fn load(d: &dyn Disturbance<f64>, reference: f64) -> Result<Load<f64>, TestCaseError> {
    let profile = d.profile();
    let class = profile
        .class()
        .ok_or_else(|| TestCaseError::fail("a disturbance fits no class"))?;
    Ok(Load {
        class,
        disturbance_bound: profile.magnitude,
        initial_error: reference.abs(),
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: 0.0,
        inertia: None,
    })
}

/// What a channel that stayed linear must satisfy; `context` is printed on
/// failure.
fn within_bounds(c: &ChannelReport, context: &dyn core::fmt::Debug) -> Result<(), TestCaseError> {
    let within = |got: f64, bound: f64| got <= bound * (1.0 + 1e-9) + 1e-12;
    prop_assert!(
        within(c.worst_error, c.error_bound),
        "|e| above its bound: {:?}",
        context
    );
    prop_assert!(
        within(c.worst_estimation, c.bounds.estimation),
        "|d̄ − x̂₂| above its bound: {:?}",
        context
    );
    if let Some(u) = c.input_bound {
        prop_assert!(
            within(c.worst_input, u),
            "|u| above its bound: {:?}",
            context
        );
    }
    Ok(())
}
