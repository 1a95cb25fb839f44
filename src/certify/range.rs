//! Bounds over a range of true inertia: the loop as it runs, with the
//! controller built for its nominal inertia `b_c` and the robot's anywhere
//! in `[min, max]`, with measurement noise.
//!
//! # The loop with a mismatched inertia
//! With the plant `b_p ẏ = u + d` and `β = 1/b_p`, the sampled loop of
//! [`SampledLoop`] becomes (the controller's rows keep `T/b_c`)
//!
//! ```text
//! sₖ₊₁ = Φ(β) sₖ + B (d̄ₖ₊₁ − d̄ₖ) + B₀(β) nₖ + B₁ nₖ₊₁
//! Φ(β) = Φ(β_m) + (β − β_m) E c_ζ,   E = [−T², −T, T, 0]ᵀ
//! ζₖ = uₖ + d̄ₖ = c_ζ sₖ − kP nₖ,     c_ζ = [kI, kP, 0, 1]
//! ```
//!
//! since the plant moves by `Tβζ` per period while the observer expects
//! `T ζ/b_c`: the inertia enters only through one rank-one term. About a
//! centre `β_m`, the loop is the fixed loop `Φ(β_m)` driven by the
//! disturbance, the noise, the initial errors and `wₖ = (βₖ − β_m)ζₖ`.
//!
//! # The certificate of one piece
//! Write `g_{qw} = Σ|c_q Φ(β_m)ᵐ E|`, the peak-to-peak gain from `w` to a
//! quantity `q`, and `Z₀` the bound on `|ζ|` that the fixed loop gives from
//! the other inputs. If `|β − β_m| ≤ r` at every sample and `r·g_{ζw} < 1`,
//! then `|w| ≤ r|ζ|` and (the small-gain theorem for peak-to-peak gains,
//! e.g. Dahleh & Diaz-Bobillo, *Control of Uncertain Systems*, 1995, ch. 7)
//!
//! ```text
//! |ζ| ≤ Z₀ / (1 − r g_{ζw}),     |q| ≤ Q₀ + r g_{qw} Z₀ / (1 − r g_{ζw})
//! ```
//!
//! for every `βₖ` in the piece, constant or changing at any rate. Each
//! source (disturbance, initial errors, noise) is carried through this
//! separately, and the sum bounds the whole. As the pieces shrink, `r → 0`
//! and the bound tends to the largest exact bound over the piece.
//!
//! A range is split into pieces of equal ratio `b_{i+1}/b_i`: with one
//! piece the bounds hold while the inertia changes at any rate within the
//! range, with more they hold for an inertia that stays within one piece
//! (a frozen mass, or one that drifts inside a piece), and are tighter.
//! The loop's stability over the whole range is first decided exactly
//! ([`AdrcConfig::inertia_margins`]).
//!
//! # Many pieces at a bounded cost
//! Up to 16 pieces, each is certified on its own. A range of more is
//! first certified as 16 sets of neighbouring pieces (each set a piece of
//! the argument above: its bounds hold for every inertia in it). Every
//! figure drawn from the pieces grows with their bounds, so only the set
//! that holds a largest figure can lower it: while one holds a figure
//! more than 0.5 % above both the largest the loops at the sets' centres
//! give alone (the same figure at a single inertia, which no bound over
//! the range can be below) and every other set's, it is halved, down to
//! single pieces, at most six times. A range therefore costs at most 29
//! certificates however many pieces it has; it is never looser than its
//! 16 sets, and where a figure peaks sharply (the worst input, at one end
//! of the range, typically) it comes to within a fraction of a per cent of
//! its pieces certified one by one. A flat figure keeps about what the 16
//! sets give it (up to 2.3 % above the pieces one by one in the loops of
//! `tests/range.rs`).
//!
//! # How the fixed loop's norms are computed
//! `Φ(β_m)` is not block triangular when `β_m ≠ 1/b_c`; its real Schur form
//! `Φ(β_m) − I = Q U Qᵀ` is, after the one reordering a 4×4 may need (a 2×2
//! block in the middle is moved down past the last 1×1 block), and the
//! norms of `c Q (I + U)ᵏ Qᵀ s₀` are those of [`SampledLoop`] (the `modal`
//! method). The Schur form's residual `‖Φ − I − Q U Qᵀ‖` is measured; the
//! norms are inflated by `1 + 16·residual/rate` (the slowest block's decay
//! per sample), a first-order estimate of its effect like the rounding
//! budget, and a residual above `1e-8·rate` is refused as too stiff for f64.
//! With the controller's own inertia (`r = 0`, `β_m = 1/b_c`) the loop is
//! block triangular already and no Schur form is taken.

use nalgebra::{Matrix3, Vector2, Vector3};

type M2 = Matrix2<f64>;

use super::*;
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;

/// Most pieces a range may be split into.
pub(crate) const MAX_PIECES: usize = 64;

/// A range of true inertia (kg for the linear channel, kg·m² for the
/// angular one) for the certificates over a range: a robot that carries a
/// load, or whose inertia is known only within an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct InertiaRange<T> {
    /// Lightest true inertia.
    pub min: T,
    /// Heaviest true inertia (`≥ min`).
    pub max: T,
    /// Pieces of equal ratio the range is split into, `1..=64`. With one
    /// piece the bounds hold while the inertia changes at any rate inside
    /// the range; with more they hold for an inertia that stays inside one
    /// piece, and are tighter. Beyond 16, the pieces are certified in sets
    /// refined where the worst case sits, at a bounded cost (the method is
    /// in the docs of `src/certify/range.rs`).
    pub pieces: usize,
}

impl<T: RealField + Copy> InertiaRange<T> {
    /// An inertia that may change at any rate inside `[min, max]` while the
    /// robot runs (one piece). The force that changing mass needs (`ṁ·v`
    /// for collected debris at rest) belongs in the disturbance.
    #[must_use]
    pub fn varying(min: T, max: T) -> Self {
        Self {
            min,
            max,
            pieces: 1,
        }
    }

    /// An inertia constant during a run, anywhere in `[min, max]`: split
    /// into pieces of at most 4 % ratio each, up to 64.
    #[must_use]
    pub fn frozen(min: T, max: T) -> Self {
        let ratio = to_f64(max) / to_f64(min);
        let n = if ratio.is_finite() && ratio > 1.0 {
            cx::ceil(cx::ln(ratio) / cx::ln(1.04)).clamp(1.0, MAX_PIECES as f64) as usize
        } else {
            1
        };
        Self {
            min,
            max,
            pieces: n,
        }
    }

    /// The controller's own inertia, exactly (the nominal loop).
    #[must_use]
    pub fn nominal(inertia: T) -> Self {
        Self::varying(inertia, inertia)
    }

    /// The range in f64 after validation.
    fn check(&self) -> Result<(f64, f64, usize), Error> {
        let lo = to_f64(positive("min", self.min)?);
        let hi = to_f64(positive("max", self.max)?);
        if lo > hi {
            return Err(Error::new("min", ErrorKind::Mismatch));
        }
        if !(1..=MAX_PIECES).contains(&self.pieces) {
            return Err(Error::new(
                "pieces",
                ErrorKind::OutOfRange {
                    value: self.pieces as f64,
                    min: 1.0,
                    max: MAX_PIECES as f64,
                },
            ));
        }
        Ok((lo, hi, self.pieces))
    }
}

/// What one piece contributes, in f64, every figure an upper bound: the
/// bounds from each source after the small-gain loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Piece {
    /// from the disturbance, from rest: `|x̃₂|`, `|e|`, `|ζ|`
    pub(crate) disturbance: [f64; 3],
    /// from the noise bound: `|x̃₂|`, `|e|`, `|ζ|`
    pub(crate) noise: [f64; 3],
    /// per unit initial `e`, `x̃₁`, `x̃₂`: `|ζ|`
    pub(crate) effort: [f64; 3],
    /// per unit initial `e`, `x̃₁`, `x̃₂`: `|e|`
    pub(crate) error: [f64; 3],
    /// per unit of noise: `|ζ|` (the noise's share of the input) and `|e|`
    pub(crate) noise_gains: [f64; 2],
}

impl Piece {
    /// Each bound the smaller of two pieces' bounds of the same quantities.
    pub(crate) fn min(&self, other: &Self) -> Self {
        self.zip(other, f64::min)
    }

    /// Each bound `f` of the two pieces' bounds of the same quantity.
    fn zip(&self, other: &Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let m = |a: [f64; 3], b: [f64; 3]| core::array::from_fn(|i| f(a[i], b[i]));
        let [a, b] = [self.noise_gains, other.noise_gains];
        Self {
            disturbance: m(self.disturbance, other.disturbance),
            noise: m(self.noise, other.noise),
            effort: m(self.effort, other.effort),
            error: m(self.error, other.error),
            noise_gains: [f(a[0], b[0]), f(a[1], b[1])],
        }
    }
}

/// The pieces of a range, without allocation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Pieces {
    pub(crate) list: [Piece; MAX_PIECES],
    pub(crate) len: usize,
}

impl Pieces {
    pub(crate) fn iter(&self) -> impl Iterator<Item = &Piece> {
        self.list[..self.len].iter()
    }
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The channel's saturation test for the loop as it runs at `period`,
    /// with the robot's true inertia anywhere in `range` and the velocity
    /// measured with an error `|n| ≤ noise` (rad/s or m/s): as
    /// [`SampledLoop::compatibility`], with both included in every figure
    /// (`bounds` from rest without noise; `transient_effort`, `peak_error`
    /// and `worst_input` with everything). The method is in the docs of
    /// `src/certify/range.rs`: exact stability over the range, then a
    /// small-gain bound per piece of the range (an upper bound, never an
    /// estimate from a grid). With a declared
    /// [`actuator`](Self::actuator), each piece is the loop with it
    /// ([`ActuatedLoop`](crate::ActuatedLoop)'s method), and the small-gain
    /// bound at every piece is what proves the range stable.
    ///
    /// # Example
    /// ```
    /// use adrc::{DisturbanceClass, InertiaRange, SaturationQuery, VelocityConfig};
    ///
    /// let config = VelocityConfig::<f64>::paper_experiment();
    /// let query = SaturationQuery {
    ///     class: DisturbanceClass::BoundedVariation { variation: 5.0 },
    ///     disturbance_bound: Some(5.0),
    ///     input_limit: 24.0,
    ///     initial_error: 0.1,
    ///     initial_estimation_error: [0.0, 0.0],
    /// };
    /// // the paper's 7.7 kg robot carrying up to 50 % more, 0.01 m/s noise
    /// let range = InertiaRange::frozen(7.7, 1.5 * 7.7);
    /// let c = config.linear.range_compatibility(config.period, &query, 0.01, &range)?;
    /// let nominal = config.linear.sampled_loop(config.period)?.compatibility(&query)?;
    /// assert!(c.peak_error >= nominal.peak_error);
    /// # Ok::<(), adrc::Error>(())
    /// ```
    ///
    /// # Errors
    /// Those of the configuration at `period` and of the query; a range
    /// that is not positive and ordered, or with pieces outside `1..=64`;
    /// a range more than ten times away from the controller's inertia
    /// ([`ErrorKind::Implausible`]: the other channel's, or another unit);
    /// a range not inside the sampled loop's mass margin
    /// ([`ErrorKind::UnstableDiscretization`]); a piece too wide for the
    /// small-gain bound ([`ErrorKind::RangeTooWide`]: use more pieces); a
    /// piece whose slowest mode decays too slowly for `T` to realise
    /// ([`ErrorKind::BeyondPrecision`], as [`SampledLoop`]'s precision).
    /// Everything is computed in f64 from the parameters as `T` holds
    /// them; bounds are rounded up into `T`, margins down.
    pub fn range_compatibility(
        &self,
        period: T,
        query: &SaturationQuery<T>,
        noise: T,
        range: &InertiaRange<T>,
    ) -> Result<Compatibility<T>, Error> {
        let limit = to_f64(positive("input_limit", query.input_limit)?);
        let [x1, x2] = query.initial_estimation_error;
        let initial = [
            to_f64(non_negative("initial_error", query.initial_error)?),
            to_f64(non_negative("initial_estimation_error", x1)?),
            to_f64(non_negative("initial_estimation_error", x2)?),
        ];
        let d = query
            .disturbance_bound
            .map(|d| non_negative("disturbance_bound", d).map(to_f64))
            .transpose()?;
        let pieces = self.pieces(period, &query.class, noise, range, initial)?;
        range_verdict(&pieces, limit, d, initial)
    }

    /// The pieces of `range`, each certified (module docs), refined where
    /// the figures with the initial errors `initial` (`|e|`, `|x̃₁|`,
    /// `|x̃₂|`) are largest.
    pub(crate) fn pieces(
        &self,
        period: T,
        class: &DisturbanceClass<T>,
        noise: T,
        range: &InertiaRange<T>,
        initial: [f64; 3],
    ) -> Result<Pieces, Error> {
        let (lo, hi, n) = range.check()?;
        let noise = to_f64(non_negative("measurement_noise", noise)?);
        if !self.actuator.is_ideal() {
            return super::actuated::pieces(self, period, class, noise, (lo, hi, n), initial);
        }
        let sampled = self.sampled_loop(period)?;
        let window = sampled.window(class)?;
        // stability over the whole range, decided exactly
        let nominal = to_f64(self.inertia);
        near(lo, hi, nominal)?;
        if lo != nominal || hi != nominal {
            let margin = self.inertia_margins(period)?.sampled;
            if !margin.contains(convert(lo), convert(hi)) {
                let kind = ErrorKind::UnstableDiscretization {
                    spectral_radius: 1.0,
                };
                return Err(Error::new("inertia", kind));
            }
        }
        let eso = Eso::new(&self.eso(), period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        let g = Fixed {
            t: to_f64(period),
            beta_c: 1.0 / nominal,
            kp: to_f64(kp),
            ki: to_f64(ki),
            l1: to_f64(l1),
            l2: to_f64(l2),
        };
        partition((lo, hi, n), nominal, initial, |beta_m, r| {
            g.piece(beta_m, r, class, window, noise)
        })
    }
}

/// A range ten times away from the controller's inertia is the other
/// channel's, or in another unit.
pub(super) fn near(lo: f64, hi: f64, nominal: f64) -> Result<(), Error> {
    let away = (lo / nominal).max(nominal / hi);
    if away > 10.0 {
        let kind = ErrorKind::Implausible {
            what: "the distance of the inertia range from the controller's inertia, as a factor,",
            value: away,
            min: 0.0,
            max: 10.0,
            hint: "the range of this channel (kg for linear, kg·m² for angular)",
        };
        return Err(Error::new("inertia", kind));
    }
    Ok(())
}

/// Pieces `i0..i1` of `n` of equal ratio in `[lo, hi]`, together, as `1/b`
/// from `1/b_b` to `1/b_a`: their centre `β_m` and radius `r` (rounded up
/// to cover both ends); the nominal range is centred exactly on the
/// controller.
pub(super) fn span(
    lo: f64,
    hi: f64,
    n: usize,
    (i0, i1): (usize, usize),
    nominal: f64,
) -> (f64, f64) {
    let ratio = hi / lo;
    let at = |i: usize| match i {
        0 => lo,
        i if i == n => hi,
        i => lo * cx::exp(cx::ln(ratio) * i as f64 / n as f64),
    };
    let (b_a, b_b) = (at(i0), at(i1));
    if b_a == nominal && b_b == nominal {
        (1.0 / nominal, 0.0)
    } else {
        let (x, y) = (1.0 / b_b, 1.0 / b_a);
        let m = 0.5 * (x + y);
        (
            m,
            (m - x).max(y - m) * (1.0 + 1e-12) + 4.0 * f64::EPSILON * m,
        )
    }
}

/// Sets of neighbouring pieces a range is first certified as, at most.
const SETS: usize = 16;

/// Halvings of a range's worst sets, at most, after the first sets (two
/// certificates each): with [`SETS`], a range costs 29 certificates at
/// most, however many pieces it has.
const HALVINGS: usize = 6;

/// How far, relative, the set that holds a largest figure may stay above
/// both every other set's and the largest the loops at the sets' centres
/// give alone before it is halved.
const CLOSE: f64 = 5e-3;

/// What the certificate of a set of pieces gives: bounds that hold over
/// all of it, and the bounds of the loop at its centre alone. The latter
/// are those of one inertia of the range, which the worst case over the
/// range reaches (to the walk's accuracy), so no bound over the range can
/// be below them.
pub(super) struct Certified {
    pub(super) over: Piece,
    pub(super) centre: Piece,
}

/// A set of pieces `first..end`: whether its certificate held, whether
/// the pieces' bounds in the list hold (its own, or those it inherits from
/// the set it was cut from), and the figures at its centre.
#[derive(Clone, Copy)]
struct Set {
    first: usize,
    end: usize,
    held: bool,
    bounded: bool,
    centre: [f64; 7],
}

/// The `n` pieces of `[lo, hi]`, each bounded by the certificate
/// `piece(β_m, r)` of a set of neighbouring pieces that contains it.
///
/// Up to [`SETS`] pieces, each piece is its own set. A range of more is
/// first certified as [`SETS`] sets of neighbouring pieces; then, while a
/// set holds a largest figure more than [`CLOSE`] above both every other
/// set's and the largest of that figure at the sets' centres alone, it is
/// halved (down to single pieces, at most [`HALVINGS`] times). So a range
/// of many pieces is never looser than its first sets, is tight where its
/// worst case sits, and costs at most 29 certificates: each figure drawn
/// from the pieces grows with their bounds, so the sets that do not hold
/// a largest figure do not change it.
///
/// Every set keeps the smaller of its own bounds and those of the set it
/// was cut from, and the first sets those of the whole range's one piece
/// where that is certified: both hold for it, and the pieces are never
/// looser than the range's one piece. A set that `piece` refuses is halved
/// until its halves are certified; a single piece that it refuses refuses
/// the range, as it would alone.
pub(super) fn partition(
    (lo, hi, n): (f64, f64, usize),
    nominal: f64,
    initial: [f64; 3],
    mut piece: impl FnMut(f64, f64) -> Result<Certified, Error>,
) -> Result<Pieces, Error> {
    let mut out = Pieces {
        list: [Piece::default(); MAX_PIECES],
        len: n,
    };
    let mut bounded = false;
    if n > 1 {
        let (beta, r) = span(lo, hi, n, (0, n), nominal);
        if let Ok(whole) = piece(beta, r) {
            out.list[..n].fill(whole.over);
            bounded = true;
        }
    }
    // certifies pieces `first..end`, each keeping the smaller of its own
    // bounds and those it inherits
    let mut certify = |list: &mut [Piece], (first, end): (usize, usize), inherits: bool| {
        let (beta, r) = span(lo, hi, n, (first, end), nominal);
        match piece(beta, r) {
            Ok(c) => {
                for p in &mut list[first..end] {
                    *p = if inherits { c.over.min(p) } else { c.over };
                }
                Ok(Set {
                    first,
                    end,
                    held: true,
                    bounded: true,
                    centre: figures(&c.centre, initial),
                })
            }
            Err(e) if end - first == 1 => Err(e),
            Err(_) => Ok(Set {
                first,
                end,
                held: false,
                bounded: inherits,
                centre: [0.0; 7],
            }),
        }
    };
    let empty = Set {
        first: 0,
        end: 0,
        held: false,
        bounded: false,
        centre: [0.0; 7],
    };
    let mut sets = [empty; MAX_PIECES];
    let m = n.min(SETS);
    for (j, set) in sets[..m].iter_mut().enumerate() {
        *set = certify(&mut out.list, (j * n / m, (j + 1) * n / m), bounded)?;
    }
    let (mut len, mut halvings) = (m, 0);
    loop {
        // a refused set is always halved, down to the pieces
        let k = match sets[..len].iter().position(|s| !s.held) {
            Some(k) => k,
            None if halvings < HALVINGS => match worst(&sets[..len], &out.list, initial) {
                Some(k) => {
                    halvings += 1;
                    k
                }
                None => break,
            },
            None => break,
        };
        let Set {
            first,
            end,
            bounded,
            ..
        } = sets[k];
        let mid = first + (end - first) / 2;
        sets[k] = certify(&mut out.list, (first, mid), bounded)?;
        sets[len] = certify(&mut out.list, (mid, end), bounded)?;
        len += 1;
    }
    Ok(out)
}

/// The figures drawn from a piece, with `initial` the initial errors'
/// bounds: each bound of `x̃₂`, `e` and `ζ` from the disturbance, those of
/// `e` and `ζ` from the noise, and those of `ζ` and `e` from the initial
/// errors. Every consumer's figure grows with these.
fn figures(p: &Piece, initial: [f64; 3]) -> [f64; 7] {
    let dot = |a: [f64; 3]| a[0] * initial[0] + a[1] * initial[1] + a[2] * initial[2];
    let [d0, d1, d2] = p.disturbance;
    [
        d0,
        d1,
        d2,
        p.noise[1],
        p.noise[2],
        dot(p.effort),
        dot(p.error),
    ]
}

/// The set to halve next: one of more than one piece that holds a
/// largest figure more than [`CLOSE`] above both the largest at the sets'
/// centres and every other set's (the one farthest above), so that
/// halving it can lower that figure. `list` holds the pieces' bounds.
fn worst(sets: &[Set], list: &[Piece], initial: [f64; 3]) -> Option<usize> {
    let of = |s: &Set| figures(&list[s.first], initial);
    let mut best = None;
    for i in 0..7 {
        let reach = sets.iter().map(|s| s.centre[i]).fold(0.0, f64::max);
        let (mut k, mut top, mut second) = (0, 0.0, 0.0);
        for (j, s) in sets.iter().enumerate() {
            let f = of(s)[i];
            if f > top {
                (k, top, second) = (j, f, top);
            } else {
                second = f64::max(second, f);
            }
        }
        let below = f64::max(reach, second);
        if sets[k].end - sets[k].first > 1 && top > (1.0 + CLOSE) * below {
            let ratio = top / below;
            if best.is_none_or(|(_, r)| ratio > r) {
                best = Some((k, ratio));
            }
        }
    }
    best.map(|(k, _)| k)
}

/// The fixed parts of the sampled loop, in f64.
struct Fixed {
    t: f64,
    beta_c: f64,
    kp: f64,
    ki: f64,
    l1: f64,
    l2: f64,
}

impl Fixed {
    /// `Φ(β_m) − I` (the module docs' loop) formed from the parameters.
    fn delta(&self, beta: f64) -> M4 {
        let (t, kp, ki, l1, l2) = (self.t, self.kp, self.ki, self.l1, self.l2);
        let tb = t * beta;
        // T(β − β_c): what the observer misses per unit ζ
        let miss = t * (beta - self.beta_c);
        #[rustfmt::skip]
        let delta = M4::new(
            -t * tb * ki, t * (1.0 - tb * kp), 0.0, -t * tb,
            -tb * ki,     -tb * kp,            0.0, -tb,
            miss * ki,    miss * kp,           -l1, tb,
            0.0,          0.0,                 -l2, 0.0,
        );
        delta
    }

    /// One set of pieces: centre `β_m`, radius `r`.
    fn piece<U: RealField + Copy>(
        &self,
        beta: f64,
        r: f64,
        class: &DisturbanceClass<U>,
        window: Option<u64>,
        noise: f64,
    ) -> Result<Certified, Error> {
        let (t, kp, ki) = (self.t, self.kp, self.ki);
        let delta = self.delta(beta);
        // a form that fails, or a loop that the modal method cannot index,
        // is refused as not certifiable at this centre
        let refuse = || Error::new("inertia", ErrorKind::NonFinite);
        let (q, blocks, residual) = if r == 0.0 {
            let block = |i, j| delta.fixed_view::<2, 2>(i, j).into_owned();
            (M4::identity(), [block(0, 0), block(0, 2), block(2, 2)], 0.0)
        } else {
            block_form(&delta).ok_or_else(refuse)?
        };
        let [a, c, d] = blocks;
        let lp = Loop::new(&a, &c, &d, Time::Sampled).ok_or_else(refuse)?;
        let inflate = inflate_for(&lp, residual)?;
        // the controller runs in `U`: its rounding must not swamp the
        // slowest mode of any piece
        let [slow_a, slow_d] = lp.blocks();
        let slowest = slow_a.rate().min(slow_d.rate());
        super::sampled::realisable::<U>(cx::exp(-slowest))?;
        let [x2, e, z] = impulse_rows(kp, ki);
        let phi = delta + M4::identity();
        // noise: B₀ at nₖ, B₁ at nₖ₊₁ (analysis/noise.rs), with the observer
        // also missing T(β − β_c)·(−kP n)
        let tb = t * beta;
        let b0 = V4::new(
            t * tb * kp,
            tb * kp,
            -self.l1 - t * (beta - self.beta_c) * kp,
            -self.l2,
        );
        let b1 = V4::new(-t, 0.0, 0.0, 0.0);
        let noise_start = b0 + phi * b1;
        let w = V4::new(-t * t, -t, t, 0.0);
        let e4 = V4::new(0.0, 0.0, 0.0, 1.0);
        let starts = [
            V4::new(t, 1.0, 0.0, 0.0),
            V4::new(0.0, 0.0, 1.0, 0.0),
            V4::new(0.0, 0.0, 0.0, 1.0),
        ];
        // every signal in the Schur basis: c Q, Qᵀ s₀
        let qt = q.transpose();
        let pairs = [
            (x2, e4),
            (e, e4),
            (z, e4),
            (x2, noise_start),
            (e, noise_start),
            (z, noise_start),
            (z, starts[0]),
            (z, starts[1]),
            (z, starts[2]),
            (e, starts[0]),
            (e, starts[1]),
            (e, starts[2]),
            (x2, w),
            (e, w),
            (z, w),
        ]
        .map(|(c, s0): (R4, V4)| (c * q, qt * s0));
        // the initial errors' responses (6..12) are wanted for their peaks
        // only, which lets the walk retire them early
        let peaks = 6..12;
        let signals: [_; 15] = core::array::from_fn(|i| {
            let s = lp.signal(&pairs[i].0, &pairs[i].1);
            if peaks.contains(&i) {
                s.peak_only()
            } else {
                s
            }
        });
        if !signals.iter().all(|s| s.finite()) {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        let windows = window.map(|n| (n, 3));
        // the gains from `w` (12..15) only where the inertia can differ
        // from the centre's
        let (n, spent) = if r == 0.0 {
            let first: [_; 12] = core::array::from_fn(|i| signals[i]);
            let (n, spent) = spent_norms(&lp, first, windows).ok_or_else(refuse)?;
            let none = Norms {
                l1: 0.0,
                sup: 0.0,
                windows: 0.0,
            };
            (
                core::array::from_fn(|i| n.get(i).copied().unwrap_or(none)),
                spent,
            )
        } else {
            spent_norms(&lp, signals, windows).ok_or_else(refuse)?
        };
        let n: [Norms; 15] = n.map(|n| Norms {
            l1: n.l1 * inflate,
            sup: n.sup * inflate,
            windows: n.windows * inflate,
        });
        let finite = |i: usize| {
            let n = &n[i];
            if peaks.contains(&i) {
                n.sup.is_finite()
            } else {
                n.finite()
            }
        };
        if !(0..15).all(finite) {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
        // the small-gain loop
        let loop_gain = up(r * n[14].l1);
        if loop_gain.is_nan() || loop_gain >= 1.0 {
            return Err(Error::new("inertia", ErrorKind::RangeTooWide { loop_gain }));
        }
        let amplify = up(1.0 / (1.0 - loop_gain));
        let gw = [n[12].l1, n[13].l1, n[14].l1];
        // a source's bounds [x̃₂, e, ζ] in the fixed loop → with the loop
        let through = |q0: [f64; 3]| -> [f64; 3] {
            let zeta = up(q0[2] * amplify);
            [
                up(q0[0] + up(r * gw[0] * zeta)),
                up(q0[1] + up(r * gw[1] * zeta)),
                zeta,
            ]
        };
        let dist = [
            class.bound(&n[0], t)?,
            class.bound(&n[1], t)?,
            class.bound(&n[2], t)?,
        ];
        // noise: |h₀| + Σ|c Φᵐ (B₀ + Φ B₁)|, h₀ = c B₁ + D (−T kI − kP for ζ)
        let direct = (t * ki + kp).abs();
        let noisy = [
            up(noise * n[3].l1),
            up(noise * n[4].l1),
            up(noise * up(direct + n[5].l1)),
        ];
        let per_noise = [n[3].l1, n[4].l1, up(direct + n[5].l1)];
        let gains = through(per_noise);
        let unit = |i: usize| through([0.0, n[9 + i].sup, n[6 + i].sup]);
        let units = [unit(0), unit(1), unit(2)];
        let piece = Certified {
            over: Piece {
                disturbance: through(dist),
                noise: through(noisy),
                effort: units.map(|u| u[2]),
                error: units.map(|u| u[1]),
                noise_gains: [gains[2], gains[1]],
            },
            centre: Piece {
                disturbance: dist,
                noise: noisy,
                effort: [n[6].sup, n[7].sup, n[8].sup],
                error: [n[9].sup, n[10].sup, n[11].sup],
                noise_gains: [per_noise[2], per_noise[1]],
            },
        };
        // propagation takes about 25 time constants of the slowest mode to
        // reach the tail: beyond 20 000 samples it costs more than the
        // looseness it would remove is worth
        if !spent || 25.0 / slowest > 20_000.0 {
            return Ok(piece);
        }
        // the signals share the walk's budget, and one that spends it
        // leaves the rest of every signal bounded from where the walk
        // stood, which can be loose by a large factor; the propagation
        // engine bounds the same quantities, and the smaller of two upper
        // bounds is one
        let gains = super::actuated::Gains {
            t,
            beta_c: self.beta_c,
            kp,
            ki,
            l1: self.l1,
            l2: self.l2,
            delay: 0,
            lag: None,
        };
        Ok(match gains.piece::<U>(beta, r, class, window, noise) {
            Ok(other) => Certified {
                over: piece.over.min(&other.over),
                centre: piece.centre.min(&other.centre),
            },
            Err(_) => piece,
        })
    }
}

/// `Q` orthogonal and the blocks `[A, C, D]` of `QᵀΔQ = [[A, C], [0, D]]`
/// (2×2 blocks), with the Schur form's residual relative to `‖Δ‖`.
fn block_form(delta: &M4) -> Option<(M4, [M2; 3], f64)> {
    let schur = Schur::try_new(*delta, f64::EPSILON, 10_000)?;
    let (mut q, mut u) = schur.unpack();
    if u[(2, 1)] != 0.0 {
        // blocks of size 1, 2, 1: move the last eigenvalue above the 2×2
        // block. Its eigenvector in the trailing 3×3 is [x; 1] with
        // (B − tI)x = −r; a reflector taking e₁ to it reorders the blocks.
        let b = u.fixed_view::<2, 2>(1, 1).into_owned();
        let rhs = -Vector2::new(u[(1, 3)], u[(2, 3)]);
        let x = (b - M2::identity() * u[(3, 3)]).try_inverse()? * rhs;
        let v = Vector3::new(x[0], x[1], 1.0).normalize();
        let mut w = v;
        w[0] += if v[0] >= 0.0 { 1.0 } else { -1.0 };
        let h = Matrix3::identity() - w * w.transpose() * (2.0 / w.norm_squared());
        let mut h4 = M4::identity();
        h4.fixed_view_mut::<3, 3>(1, 1).copy_from(&h);
        u = h4 * u * h4;
        q *= h4;
    }
    let block = |i, j| u.fixed_view::<2, 2>(i, j).into_owned();
    let blocks = [block(0, 0), block(0, 2), block(2, 2)];
    let bt = upper_block(&blocks[0], &blocks[1], &blocks[2]);
    let residual = (delta - q * bt * q.transpose()).amax();
    let orth = (q.transpose() * q - M4::identity()).amax();
    let size = delta.amax();
    let rel = residual + orth * size;
    (rel.is_finite() && size > 0.0).then_some((q, blocks, rel))
}

/// The norms' inflation for a Schur residual `res` (absolute; zero for the
/// block-triangular loop itself): `1 + 16·res/rate`, refused beyond
/// `1e-8·rate`.
fn inflate_for(lp: &Loop, res: f64) -> Result<f64, Error> {
    let [a, d] = lp.blocks();
    let rate = a.rate().min(d.rate());
    let rel = res / rate;
    if rel.is_finite() && rel <= 1e-8 {
        Ok(1.0 + 16.0 * rel)
    } else {
        Err(Error::new(
            "loop",
            ErrorKind::IllConditioned { residual: rel },
        ))
    }
}

/// The channel verdict from its pieces: the worst piece for every figure.
pub(crate) fn range_verdict<T: RealField + Copy>(
    pieces: &Pieces,
    limit: f64,
    d: Option<f64>,
    initial: [f64; 3],
) -> Result<Compatibility<T>, Error> {
    let up = |x: f64| x * (1.0 + 8.0 * f64::EPSILON);
    let dot = |a: [f64; 3]| up(a[0] * initial[0] + a[1] * initial[1] + a[2] * initial[2]);
    let max = |f: &dyn Fn(&Piece) -> f64| pieces.iter().map(f).fold(0.0, f64::max);
    let effort = max(&|p| up(p.disturbance[2] + p.noise[2] + dot(p.effort)));
    let worst_input = d.map(|d| up(d + effort));
    let margin = worst_input.map(|w| limit - w);
    // the largest Δ with every piece below the limit
    let max_initial_error = d.and_then(|d| {
        pieces
            .iter()
            .map(|p| {
                let rest = [0.0, p.effort[1], p.effort[2]];
                let room = (limit - up(d + p.disturbance[2] + p.noise[2] + dot(rest)))
                    * (1.0 - 8.0 * f64::EPSILON);
                (room > 0.0).then(|| {
                    if p.effort[0] > 0.0 {
                        room / up(p.effort[0])
                    } else {
                        room
                    }
                })
            })
            .try_fold(f64::INFINITY, |acc, x| x.map(|x| acc.min(x)))
    });
    let opt_down = |x: Option<f64>| x.map(round_down::<T>).transpose();
    let opt_up = |x: Option<f64>| x.map(round_up::<T>).transpose();
    Ok(Compatibility {
        compatible: margin.is_some_and(|m| m > 0.0),
        worst_input: opt_up(worst_input)?,
        margin: opt_down(margin)?,
        max_initial_error: opt_down(max_initial_error)?,
        bounds: Bounds {
            estimation: round_up(max(&|p| p.disturbance[0]))?,
            tracking: round_up(max(&|p| p.disturbance[1]))?,
            effort: round_up(max(&|p| p.disturbance[2]))?,
        },
        transient_effort: round_up(max(&|p| dot(p.effort)))?,
        peak_error: round_up(max(&|p| up(p.disturbance[1] + p.noise[1] + dot(p.error))))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A made-up certificate: each bound the largest over the set of a
    /// figure of `β = 1/b` that grows with it (steeply for the
    /// disturbance, flat for the rest), inflated by the set's width as the
    /// small-gain bound is; the centre's the figure there.
    fn made_up(beta: f64, r: f64) -> Certified {
        let at = |beta: f64| {
            let steep = 10.0 * beta;
            let flat = 1.0 + 0.01 * beta;
            Piece {
                disturbance: [steep; 3],
                noise: [flat; 3],
                effort: [flat; 3],
                error: [flat; 3],
                noise_gains: [flat; 2],
            }
        };
        let worst = at(beta + r);
        let mut over = worst.zip(&worst, |x, _| x * (1.0 + 2.0 * r / beta));
        // a narrow set whose walk spent its budget: looser than a wider one
        if r < 0.015 * beta {
            over.error = over.error.map(|x| 1.1 * x);
        }
        Certified {
            over,
            centre: at(beta),
        }
    }

    /// The largest of each figure over piece `i` of `n`: at its lightest
    /// inertia.
    fn truth(lo: f64, hi: f64, n: usize, i: usize) -> Piece {
        made_up(1.0 / (lo * (hi / lo).powf(i as f64 / n as f64)), 0.0).centre
    }

    #[test]
    fn every_piece_is_covered_and_the_cost_is_bounded() {
        let (lo, hi) = (2.0, 8.0);
        for n in [1, 5, 16, 17, 40, 64] {
            let mut calls = 0;
            let pieces = partition((lo, hi, n), 5.0, [1.0, 0.0, 0.0], |b, r| {
                calls += 1;
                Ok(made_up(b, r))
            })
            .unwrap();
            let sets = n.min(SETS);
            if n <= SETS {
                assert_eq!(calls, n + usize::from(n > 1));
            } else {
                assert!(calls <= 1 + SETS + 2 * HALVINGS, "{calls} calls");
            }
            for (i, p) in pieces.iter().enumerate() {
                // each piece's bounds hold over it, and are no looser
                // than its first set's
                let t = truth(lo, hi, n, i);
                let j = (0..sets).find(|j| (j + 1) * n / sets > i).unwrap();
                let (beta, r) = span(lo, hi, n, (j * n / sets, (j + 1) * n / sets), 5.0);
                let first = made_up(beta, r).over;
                for (b, (t, f)) in figures(p, [1.0; 3])
                    .iter()
                    .zip(figures(&t, [1.0; 3]).iter().zip(figures(&first, [1.0; 3])))
                {
                    assert!(
                        b >= t && *b <= f,
                        "piece {i} of {n}: {b} outside [{t}, {f}]"
                    );
                }
            }
            if n > SETS {
                // the steep figure is refined where it peaks, at `lo`,
                // down to the single piece there
                let top = pieces.iter().map(|p| p.disturbance[0]).fold(0.0, f64::max);
                let (beta, r) = span(lo, hi, n, (0, 1), 5.0);
                let single = made_up(beta, r).over.disturbance[0];
                assert_eq!(top, single, "{n} pieces");
            }
        }
    }

    #[test]
    fn refused_sets_are_halved_and_a_refused_piece_refuses() {
        let (lo, hi, n) = (2.0, 8.0, 40);
        let too_wide = || Error::new("inertia", ErrorKind::RangeTooWide { loop_gain: 1.0 });
        // sets wider than the two lightest pieces are refused: the whole
        // range and some first sets of three pieces
        let width = span(lo, hi, n, (0, 2), 5.0).1;
        let (mut refused, mut held) = (0, 0);
        let pieces = partition((lo, hi, n), 5.0, [1.0, 0.0, 0.0], |b, r| {
            if r > width * 1.001 {
                refused += 1;
                Err(too_wide())
            } else {
                held += 1;
                Ok(made_up(b, r))
            }
        })
        .unwrap();
        assert!(refused > 1 && held > 16, "{refused} refused, {held} held");
        for (i, p) in pieces.iter().enumerate() {
            assert!(p.disturbance[0] >= truth(lo, hi, n, i).disturbance[0]);
        }
        // every set refused: the single pieces are too
        let e = partition((lo, hi, n), 5.0, [1.0, 0.0, 0.0], |_, _| {
            Err::<Certified, _>(too_wide())
        });
        assert!(matches!(
            e.unwrap_err().kind,
            ErrorKind::RangeTooWide { .. }
        ));
    }
}
