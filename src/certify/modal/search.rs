//! Locating the zeros and extrema inside a grid step: whether a step holds
//! one, the root search (a degree-7 start, Newton's method within a
//! bracket, a one-evaluation certificate) and the Hermite cubic it falls
//! back on. It has an accuracy argument of its own, apart from the walk
//! that calls it once a step.

use super::signal::{Jets, Loop, Modal, Signal};
use super::track::Track;

/// A zero or an extremum is located until what its misplacement may add
/// to a norm is a tenth of the rounding of the values, or of this much of
/// the norm so far: a few Newton steps more than √ε of the time would take,
/// for bounds that are tight to 1e-12.
const LOCATE: f64 = 1e-12;

/// The cubic Hermite interpolant on `[0, 1]` at `s`, from the values and
/// slopes `(v0, m0)` at 0 and `(v1, m1)` at 1.
pub(super) fn cubic((v0, m0): (f64, f64), (v1, m1): (f64, f64), s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * v0
        + (s3 - 2.0 * s2 + s) * m0
        + (3.0 * s2 - 2.0 * s3) * v1
        + (s3 - s2) * m1
}

/// A point of a function being located: time, the value and its first
/// three derivatives (for [`septic`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Jet {
    pub(super) t: f64,
    pub(super) v: [f64; 4],
}

impl Jet {
    fn knot(&self) -> Knot {
        Knot {
            t: self.t,
            v: self.v[0],
            d: self.v[1],
        }
    }
}

/// A point of a function being located: time, value, derivative.
#[derive(Debug, Clone, Copy)]
pub(super) struct Knot {
    pub(super) t: f64,
    pub(super) v: f64,
    pub(super) d: f64,
}

/// Processes the grid interval `(t0, t1]` for one signal (`f`, `f'`, `f''`
/// at `t1` given, from [`values`]; the bases at the ends, read only where
/// the signal has [`Jets`]): zeros, critical points, running maximum.
/// `sup_only`: nothing but the signal's peak is wanted (no integral, no
/// dwell windows), so an extremum that cannot raise the peak is not
/// located.
///
/// [`values`]: super::walk::values
pub(super) fn advance(
    lp: &Loop,
    track: &mut Track,
    s: (&Signal, Option<&Jets>),
    (t0, t1): (f64, f64),
    bases: (&[f64; 8], &[f64; 8]),
    ends: (f64, f64, f64),
    sup_only: bool,
) {
    let (f0, df0) = (track.f, track.df);
    let (f1, df1, _) = ends;
    // a critical point or a zero inside (most steps have neither)
    let turns = (df0 < 0.0) != (df1 < 0.0) && df0 != 0.0;
    let crosses = f0 != 0.0 && (f0 < 0.0) != (f1 < 0.0);
    if turns || crosses {
        inside(lp, track, s, (t0, t1), bases, ends, sup_only);
    }
    track.f = f1;
    track.df = df1;
    track.ddf = ends.2;
    track.sup = track.sup.max(f1.abs());
}

/// [`advance`]'s step with a critical point or a zero inside: the
/// extremum, unless it cannot raise a peak-only signal's peak, and the
/// zeros on each side of it.
#[inline(never)]
fn inside(
    lp: &Loop,
    track: &mut Track,
    (s, jets): (&Signal, Option<&Jets>),
    (t0, t1): (f64, f64),
    (b0, b1): (&[f64; 8], &[f64; 8]),
    (f1, df1, ddf1): (f64, f64, f64),
    sup_only: bool,
) {
    let (f0, df0, ddf0) = (track.f, track.df, track.ddf);
    let left = Jet {
        t: t0,
        v: [f0, df0, ddf0, f64::NAN],
    };
    let right = Jet {
        t: t1,
        v: [f1, df1, ddf1, f64::NAN],
    };
    let turns = (df0 < 0.0) != (df1 < 0.0) && df0 != 0.0;
    if turns && !(sup_only && track.below_peak((t0, t1), ddf0, (f1, df1, ddf1))) {
        let (knot, bc) = extremum(lp, track, (s, jets), (left, right), (b0, b1));
        if !s.peak_only {
            zero_between(lp, track, (s, jets), (left, knot), (b0, &bc));
            zero_between(lp, track, (s, jets), (knot, right), (&bc, b1));
        }
    } else if !s.peak_only {
        zero_between(lp, track, (s, jets), (left, right), (b0, b1));
    }
}

/// The extremum of `f` between the jets `a`, `b` of `f` (bases `ba`, `bb`),
/// where `f'` changes sign: located, counted in the peak, the pending
/// window maximum and the variation; returned as `f`'s jet there (third
/// derivative left out) with the basis.
#[inline(always)]
fn extremum(
    lp: &Loop,
    track: &mut Track,
    (s, jets): (&Signal, Option<&Jets>),
    (a, b): (Jet, Jet),
    (ba, bb): (&[f64; 8], &[f64; 8]),
) -> (Jet, [f64; 8]) {
    // the third and fourth derivatives, where the signal has them
    let at = |x: &[f64; 8]| jets.map_or([f64::NAN; 2], |j| [j.d3.at(x), j.d4.at(x)]);
    let ([d3a, d4a], [d3b, d4b]) = (at(ba), at(bb));
    let ends = (
        Jet {
            t: a.t,
            v: [a.v[1], a.v[2], d3a, d4a],
        },
        Jet {
            t: b.t,
            v: [b.v[1], b.v[2], d3b, d4b],
        },
    );
    let search = Search {
        // (`k4` is infinite while there are no jets: `s.ddf` unused)
        m: (&s.df, &s.ddf, jets.map_or(&s.ddf, |j| &j.d3)),
        noise: (track.noise_df, track.noise_ddf, track.noise_d3),
        k3: track.k4,
        tol: 0.1 * track.noise_f.max(LOCATE * track.sup),
    };
    let (c, bc, hidden) = root(lp, &search, ends, &mut track.work);
    let fc = s.f.at(&bc);
    // the extremum lies within the final bracket, where `f` differs
    // from `f(c)` by at most `hidden`
    track.sup = track.sup.max(fc.abs() + hidden);
    track.pending = Some((c, fc.abs() + hidden));
    track.tv += (fc - track.seg_f).abs() + 2.0 * hidden;
    track.seg_f = fc;
    track.segments += 1.0;
    let knot = Jet {
        t: c,
        v: [fc, s.df.at(&bc), s.ddf.at(&bc), f64::NAN],
    };
    (knot, bc)
}

/// If `f` changes sign between `a` and `b` (bases `ba`, `bb`: their third
/// derivatives are taken from them), closes the zero-free segment at the
/// zero.
#[inline(always)]
fn zero_between(
    lp: &Loop,
    track: &mut Track,
    (s, jets): (&Signal, Option<&Jets>),
    (mut a, mut b): (Jet, Jet),
    (ba, bb): (&[f64; 8], &[f64; 8]),
) {
    if a.v[0] != 0.0 && (a.v[0] < 0.0) != (b.v[0] < 0.0) {
        if let Some(j) = jets {
            a.v[3] = j.d3.at(ba);
            b.v[3] = j.d3.at(bb);
        }
        let search = Search {
            m: (&s.f, &s.df, &s.ddf),
            noise: (track.noise_f, track.noise_df, track.noise_ddf),
            k3: track.k3,
            tol: 0.1 * track.noise_int.max(LOCATE * track.l1),
        };
        let (_, bz, lost) = root(lp, &search, (a, b), &mut track.work);
        let int = s.int.at(&bz);
        // the segments closed at `x` instead of the zero: each side's
        // integral is off by at most what lies between the two
        track.l1 += (int - track.seg_int).abs() + 2.0 * lost;
        track.seg_int = int;
        track.segments += 1.0;
    }
}

/// A start for a root search in `(a.t, b.t)`: one guarded Newton step on
/// the cubic through the knots `a`, `b` (values and derivatives) from the
/// secant. (More steps would approach the cubic's root, within `O(w⁴)` of
/// the function's own, but the searches' own Newton steps cost less than
/// the difference: measured on the slowest loops of `cert_cost -- scan`,
/// one step 2 to 3 % fewer instructions than two, 7 to 8 % fewer than four.)
pub(super) fn hermite(a: Knot, b: Knot) -> f64 {
    let w = b.t - a.t;
    let (va, vb, ma, mb) = (a.v, b.v, a.d * w, b.d * w);
    let p = |s: f64| cubic((va, ma), (vb, mb), s);
    let dp = |s: f64| {
        let s2 = s * s;
        6.0 * (s2 - s) * (va - vb) + (3.0 * s2 - 4.0 * s + 1.0) * ma + (3.0 * s2 - 2.0 * s) * mb
    };
    let mut s = va / (va - vb);
    if !(s > 0.0 && s < 1.0) {
        s = 0.5;
    }
    let v = p(s);
    let (lo, hi) = if (v < 0.0) == (va < 0.0) {
        (s, 1.0)
    } else {
        (0.0, s)
    };
    let next = s - v / dp(s);
    let s = if next > lo && next < hi {
        next
    } else {
        0.5 * (lo + hi)
    };
    a.t + s * w
}

/// What a root search looks for: the function `m` with its first two
/// derivatives, their rounding bounds, a bound `k3` on `|m'''|` over the
/// bracket (infinite when there is none), and the slack wanted.
pub(super) struct Search<'a> {
    pub(super) m: (&'a Modal, &'a Modal, &'a Modal),
    pub(super) noise: (f64, f64, f64),
    pub(super) k3: f64,
    pub(super) tol: f64,
}

/// A root of `m` between the jets `a`, `b` (values of opposite signs,
/// `m` monotone between them: the grid resolves the signals' extrema),
/// with the basis at the point `x` returned and the slack `|m(x)|·w`, `w`
/// the width of a bracket of the root with `x` at one end. On the way from
/// `x` to the root `|m|` falls from `|m(x)|` to zero: the slack bounds
/// `∫|m|` between the two (a zero of `f`), or `|f(root) − f(x)|` when
/// `m = f'` (an extremum).
///
/// From the root of the degree-7 interpolant of the jets ([`septic`]),
/// accurate to about 1e-8 of a grid step, where one evaluation usually
/// closes the search ([`certified`]). Otherwise Newton's method aimed a
/// little past the root (by twice its own error estimate, from the secant
/// of `m'`), so that the next point closes the bracket; a bisection
/// whenever two steps fail to halve it; until the slack is at most `tol`.
fn root(lp: &Loop, q: &Search, (a, b): (Jet, Jet), work: &mut u32) -> (f64, [f64; 8], f64) {
    let (m, dm, ddm) = q.m;
    let (mut lo, mut hi) = (a.t, b.t);
    let neg_at_lo = a.v[0] < 0.0;
    // the bracket's widths one and two steps back
    let mut widths = [f64::INFINITY; 2];
    // the last point's `(t, m')`, for the secant of `m'`
    let mut last = (b.t, b.v[1]);
    let mut x = septic(a, b).unwrap_or_else(|| hermite(a.knot(), b.knot()));
    if !(x > lo && x < hi) {
        x = 0.5 * (lo + hi);
    }
    loop {
        *work += 1;
        let bx = lp.basis(x);
        let f = m.at(&bx);
        if f == 0.0 {
            return (x, bx, 0.0);
        }
        if (f < 0.0) == neg_at_lo {
            lo = x;
        } else {
            hi = x;
        }
        let slack = f.abs() * (hi - lo);
        // done, or the bracket is down to a few ulps (or the budget of
        // evaluations is spent: the slack is still a valid bound)
        if slack <= q.tol || hi - lo <= 4.0 * f64::EPSILON * hi || *work > lp.max_points() {
            return (x, bx, slack);
        }
        let d = dm.at(&bx);
        if q.k3.is_finite() {
            if let Some(slack) = certified(q, (x, f, d, ddm.at(&bx)), (lo, hi)) {
                return (x, bx, slack);
            }
        }
        let step = -f / d;
        // Newton's error is about |m''/(2m')|·step²
        let curvature = ((d - last.1) / (x - last.0)).abs();
        last = (x, d);
        let error = 0.5 * curvature / d.abs() * step * step;
        let past = if error <= 0.1 * step.abs() {
            step.signum() * (2.0 * error + 8.0 * f64::EPSILON * x.abs())
        } else {
            0.0
        };
        let newton = x + step + past;
        let stalled = hi - lo > 0.5 * widths[0];
        widths = [widths[1], hi - lo];
        x = if d != 0.0 && newton > lo && newton < hi && !stalled {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
}

/// The slack of a root search ended at `x` by one evaluation (`m`, `m'`,
/// `m''` there: `v`, `d`, `dd`), when it is at most the search's `tol`.
/// With `δ = −v/d` and `J` the interval from `x` to `x + 2δ` (inside the
/// bracket `(lo, hi)`), `|m''| ≤ |dd| + k3·|J| =: K` on `J` (rounding
/// included); if `m'` keeps its sign on `J` (`|d| > K·|J|`) and
/// `|v| > K·|J|²/2` (the most `m(x + 2δ) = −v + 2δ²m''(ξ)` may differ from
/// `−v`), then `m` changes sign on `J` exactly once: the root lies in `J`,
/// and `(|v| + ε_m)·|J|` is the slack.
pub(super) fn certified(
    q: &Search,
    (x, v, d, dd): (f64, f64, f64, f64),
    (lo, hi): (f64, f64),
) -> Option<f64> {
    let (e_m, e_dm, e_ddm) = q.noise;
    let step = -v / d;
    let end = x + 2.0 * step;
    if !(end >= lo && end <= hi) {
        return None;
    }
    let w = 2.0 * step.abs();
    let k2 = dd.abs() + e_ddm + q.k3 * w;
    let slope = d.abs() - e_dm - k2 * w;
    let reach = e_m + w * e_dm + 0.5 * w * w * k2;
    let slack = (v.abs() + e_m) * w;
    (slope > 0.0 && v.abs() > reach && slack <= q.tol).then_some(slack)
}

/// A start for a root search in `(a.t, b.t)`: the root of the polynomial of
/// degree 7 that matches the value and first three derivatives at both
/// ends (written `A(s) + s⁴B(s)` on `s ∈ [0, 1]`, `A` the cubic Taylor
/// polynomial at 0 and `B` a cubic fitted at 1), by Newton's method kept
/// inside the bracket; `None` if that fails to give a finite point. On a
/// step of `π/4` of phase it is within about `1e-8` of the step of the
/// function's root.
pub(super) fn septic(a: Jet, b: Jet) -> Option<f64> {
    if !a.v.iter().chain(&b.v).all(|v| v.is_finite()) {
        return None;
    }
    let w = b.t - a.t;
    let [v0, m0, q0, r0] = [a.v[0], a.v[1] * w, a.v[2] * w * w, a.v[3] * w * w * w];
    let [v1, m1, q1, r1] = [b.v[0], b.v[1] * w, b.v[2] * w * w, b.v[3] * w * w * w];
    // what the cubic Taylor polynomial at 0 leaves at 1, and B's Taylor
    // coefficients at 1 (from the derivatives of s⁴: 1, 4, 12, 24)
    let e0 = v1 - (v0 + m0 + 0.5 * q0 + r0 / 6.0);
    let e1 = m1 - (m0 + q0 + 0.5 * r0);
    let e2 = q1 - (q0 + r0);
    let e3 = r1 - r0;
    let b0 = e0;
    let b1 = e1 - 4.0 * b0;
    let b2 = e2 - 12.0 * b0 - 8.0 * b1;
    let b3 = e3 - 24.0 * b0 - 36.0 * b1 - 12.0 * b2;
    let p = |s: f64| {
        let u = s - 1.0;
        let s3 = s * s * s;
        let big_a = v0 + s * (m0 + s * (0.5 * q0 + s * r0 / 6.0));
        let da = m0 + s * (q0 + 0.5 * s * r0);
        let big_b = b0 + u * (b1 + u * (0.5 * b2 + u * b3 / 6.0));
        let db = b1 + u * (b2 + 0.5 * u * b3);
        (big_a + s3 * s * big_b, da + s3 * (4.0 * big_b + s * db))
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    let neg_at_lo = v0 < 0.0;
    // from the cubic's start (within about 1e-3 of the step)
    let mut s = (hermite(a.knot(), b.knot()) - a.t) / w;
    if !(s > 0.0 && s < 1.0) {
        s = 0.5;
    }
    // (Newton's steps shrink quadratically: the last one taken is below
    // 1e-10 of the step, far below the interpolant's own error)
    for _ in 0..8 {
        let (v, d) = p(s);
        if v == 0.0 {
            break;
        }
        if (v < 0.0) == neg_at_lo {
            lo = s;
        } else {
            hi = s;
        }
        let step = v / d;
        if step.abs() <= 1e-10 {
            s -= step;
            break;
        }
        let next = s - step;
        s = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    let x = a.t + s * w;
    x.is_finite().then_some(x)
}
