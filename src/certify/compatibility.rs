//! The saturation-compatibility test of one channel (eq. 25, Proposition
//! 3.5), shared by the continuous and the sampled loop.

use super::*;

/// What a saturation-compatibility test is asked (eq. 25).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SaturationQuery<T> {
    /// The class of disturbances.
    pub class: DisturbanceClass<T>,
    /// `sup |d|` (input units); `None` for an unbounded disturbance such as
    /// a ramp, which no bounded input can cancel.
    pub disturbance_bound: Option<T>,
    /// Actuator bound `τ̄max` or `F_max` (input units).
    pub input_limit: T,
    /// Bound `Δ` on the initial tracking error `|e(0)|` (output units).
    pub initial_error: T,
    /// Bounds on the initial estimation errors `|x̃₁(0)|`, `|x̃₂(0)|`.
    pub initial_estimation_error: [T; 2],
}

/// The answer of a saturation-compatibility test.
///
/// It certifies: for every disturbance of the class with `|d| ≤
/// disturbance_bound`, every initial tracking error `|e(0)| ≤ Δ` with the
/// integral at zero, and every initial estimation error within the given
/// bounds, the *unsaturated* loop's input satisfies `|u(t)| ≤ worst_input`
/// for all `t ≥ 0`. When that is below the actuator bound, saturation never
/// acts, so the saturated loop follows the linear one exactly and
/// `|e(t)| ≤ peak_error` for all `t`, with `bounds.tracking` as its
/// ultimate bound. The three contributions are bounded separately and added
/// (they may peak at different times), so the certificate is conservative,
/// never optimistic.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Compatibility<T> {
    /// `worst_input < input_limit` (eq. 25 made precise).
    pub compatible: bool,
    /// Certified bound on `|u|`; `None` when the disturbance is unbounded.
    pub worst_input: Option<T>,
    /// `input_limit − worst_input`; `None` when the disturbance is unbounded.
    pub margin: Option<T>,
    /// Largest `Δ` for which the test passes with the other inputs as given
    /// (the domain of attraction of Proposition 3.5); `None` when none does.
    pub max_initial_error: Option<T>,
    /// The disturbance's contributions (the uniform bounds from rest).
    pub bounds: Bounds<T>,
    /// The initial errors' contribution to `|u + d|`.
    pub transient_effort: T,
    /// Bound on `|e(t)|` for all `t`, initial errors included.
    pub peak_error: T,
}

/// Shared by the continuous and the sampled test: `bounds` the norms of the
/// three impulse responses, `effort` and `error` the peaks of `|u + d|` and
/// `|e|` per unit initial `e`, `x̃₁`, `x̃₂`. All arithmetic in f64, each
/// result rounded the safe way (bounds up, margins down).
pub(super) fn compatibility<T: RealField + Copy>(
    query: &SaturationQuery<T>,
    bounds: &[Norms; 3],
    rate_scale: f64,
    effort: [f64; 3],
    error: [f64; 3],
) -> Result<Compatibility<T>, Error> {
    let limit = to_f64(positive("input_limit", query.input_limit)?);
    let delta = to_f64(non_negative("initial_error", query.initial_error)?);
    let [x1, x2] = query.initial_estimation_error;
    let (x1, x2) = (
        to_f64(non_negative("initial_estimation_error", x1)?),
        to_f64(non_negative("initial_estimation_error", x2)?),
    );
    let d = match query.disturbance_bound {
        Some(d) => Some(to_f64(non_negative("disturbance_bound", d)?)),
        None => None,
    };
    let class = &query.class;
    let b = [
        class.bound(&bounds[0], rate_scale)?,
        class.bound(&bounds[1], rate_scale)?,
        class.bound(&bounds[2], rate_scale)?,
    ];
    let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
    let observer_part = up(effort[1] * x1 + effort[2] * x2);
    let transient_effort = finite("initial_error", up(effort[0] * delta + observer_part))?;
    let peak_error = finite(
        "initial_error",
        up(b[1] + error[0] * delta + error[1] * x1 + error[2] * x2),
    )?;
    let worst_input = match d {
        Some(d) => Some(finite(
            "disturbance_bound",
            up(d + b[2] + transient_effort),
        )?),
        None => None,
    };
    let margin = worst_input.map(|w| limit - w);
    let max_initial_error = match d {
        Some(d) => {
            let room = (limit - up(d + b[2] + observer_part)) * (1.0 - 8.0 * f64::EPSILON);
            if room > 0.0 {
                Some(if effort[0] > 0.0 {
                    room / up(effort[0])
                } else {
                    room
                })
            } else {
                None
            }
        }
        None => None,
    };
    let opt_down = |x: Option<f64>| x.map(round_down::<T>).transpose();
    let opt_up = |x: Option<f64>| x.map(round_up::<T>).transpose();
    Ok(Compatibility {
        compatible: margin.is_some_and(|m| m > 0.0),
        worst_input: opt_up(worst_input)?,
        margin: opt_down(margin)?,
        max_initial_error: opt_down(max_initial_error)?,
        bounds: Bounds {
            estimation: round_up(b[0])?,
            tracking: round_up(b[1])?,
            effort: round_up(b[2])?,
        },
        transient_effort: round_up(transient_effort)?,
        peak_error: round_up(peak_error)?,
    })
}
