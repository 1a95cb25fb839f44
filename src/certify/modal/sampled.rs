//! Norms of sampled signals `hₖ = c Φ_dᵏ s₀`: the same eight functions as
//! the continuous case, with `μᵏ` in place of `e^{λt}`, evaluated at
//! integers only. Zero crossings and extrema are located between integer
//! grid points by Newton's method on the sign of `hₖ` and of the forward
//! difference `hₖ₊₁ − hₖ` ([`first_change`]); `Σ|hₖ|` over a run of one
//! sign is the difference of the tail sums `Tₖ = Σ_{j≥k} hⱼ = c (I −
//! Φ_d)⁻¹ Φ_dᵏ s₀` at its ends. The work depends on how many decades the
//! loop's time constants span, not on how many samples its slowest mode
//! lasts; but where a block turns so fast that the grid would take most
//! samples anyway, the walk takes them all ([`dense`]), by a recurrence
//! between exact evaluations, and sums `|hₖ|` directly.

use super::search::{hermite, Knot};
use super::signal::{Block, Loop, Modal, Signal};
use super::track::Track;
use super::walk::{
    checkpoint, fast_ringing, hidden_turn, look_after, values, Norms, MAX_SPLITS, MAX_WINDOWS,
};

/// Largest horizon (in samples) that f64 indexes exactly.
const MAX_HORIZON: f64 = 4.0e15;

/// Norms of sampled `signals`; with `window = Some((N, n))` the first `n`
/// signals also get their window sums for dwell windows of `N` samples.
/// `None` when the slowest mode is too slow for an exact horizon in f64.
pub(crate) fn sequence_norms<const K: usize>(
    lp: &Loop,
    signals: [Signal; K],
    window: Option<(u64, usize)>,
) -> Option<[Norms; K]> {
    spent_norms(lp, signals, window).map(|(n, _)| n)
}

/// As [`sequence_norms`], and whether the walk spent its budget, so that
/// the rest was bounded from where it stood (sound, and looser).
pub(crate) fn spent_norms<const K: usize>(
    lp: &Loop,
    mut signals: [Signal; K],
    window: Option<(u64, usize)>,
) -> Option<([Norms; K], bool)> {
    let windowed = window.map_or(0, |(_, n)| n.min(K));
    let dwell = window.map(|(n, _)| n);
    let (a, d) = (&lp.a, &lp.d);
    let slow_rate = a.rate.min(d.rate);
    let rho = a.rho.max(d.rho);
    let gap = -super::cx::exp_m1(-slow_rate); // 1 − ρ
    let horizon = super::cx::ceil((50.0 / slow_rate).max(4.0 / gap + 1.0));
    if horizon.is_nan() || horizon > MAX_HORIZON || rho.is_nan() || rho >= 1.0 {
        return None;
    }
    let mut k_end = horizon as u64;
    let b0 = lp.basis_at(0);
    let mut tracks: [Track; K] = core::array::from_fn(|i| Track::new(lp, &signals[i], &b0));
    let ratio = 1.211_527_658_628_588_4;
    let pi = core::f64::consts::PI;
    // as in the continuous case: π/4 per step while a block rings, unless
    // it is muted
    let mut ringing = fast_ringing(lp);
    let mut muted = None;
    let osc = |b: &super::Block, k: u64, quiet: bool| {
        (b.omega > 1e-300 && (k as f64) < b.osc_life && !quiet).then(|| {
            let s = pi / (4.0 * b.omega);
            if s < 1.0 {
                1
            } else {
                s as u64
            }
        })
    };
    let mut next_w: u64 = 1;
    // windows closed at grid points (each an evaluation)
    let mut costly: u32 = 0;
    let mut windows_open = dwell.is_some();
    let mut k: u64 = 0;
    let mut b_k = b0;
    // the recurrence of sample-by-sample runs, once one is needed
    let mut lift: Option<Lift> = None;
    let mut points: u32 = 0;
    let mut look = look_after(lp, 0.0, ringing.is_some());
    let mut splits = 0;
    // windows of one sample: the first boundary is sample 0, where the
    // walk starts, which no step reaches (every later one closes after the
    // step that reaches it; a sample-by-sample run from 0 missed it, and
    // with it every boundary of the run, which the grid then closed past
    // the last window summed one by one, so that the later windows' share
    // of the integral and variation lost the run's samples after it)
    if let (true, Some(1)) = (windows_open, dwell) {
        for (track, s) in tracks.iter_mut().zip(signals.iter()).take(windowed) {
            track.close_window(s, 0.0, &b0);
        }
        next_w += 1;
    }
    let mut spent = false;
    while k < k_end {
        points += 1;
        if points + tracks.iter().map(|t| t.work).sum::<u32>() > lp.max_points() {
            k_end = k;
            spent = true;
            break;
        }
        let mut next = ((k as f64) * ratio) as u64;
        next = next.max(k + 1);
        // a block ringing so fast that the grid would take most samples:
        // every sample, until its ringing ends
        let mut dense_until = None;
        for (b, o) in [(a, 0), (d, 2)] {
            if let Some(step) = osc(b, k, muted == Some(o)) {
                next = next.min(k + step);
                if step <= DENSE_STEP {
                    let life = super::cx::ceil(b.osc_life).min(k_end as f64) as u64;
                    dense_until = dense_until.max(Some(life));
                }
            }
        }
        next = next.min(k_end);
        // the last window evaluated one by one ends on a grid point (see
        // the continuous walk): the window closing at the `MAX_WINDOWS`-th
        // boundary met on the grid (those inside sample-by-sample runs cost
        // nothing and do not count)
        let last_window = match (windows_open, dwell) {
            (true, Some(n)) => (next_w + u64::from(MAX_WINDOWS - costly) - 1) * n - 1,
            _ => u64::MAX,
        };
        next = next.min(last_window).max(k + 1);
        let b1;
        if let Some(life) = dense_until {
            // to the next look (or the end, or the last window), within
            // what is left of the budget (`samples_per_point` samples to an
            // evaluation, anchors included)
            let spent = points + tracks.iter().map(|t| t.work).sum::<u32>();
            let left = lp.max_points().saturating_sub(spent);
            let look_at = if look < k_end as f64 {
                super::cx::ceil(look) as u64
            } else {
                k_end
            };
            let k1 = life
                .min(look_at)
                .min(k + u64::from(left) * lp.samples_per_point())
                .max(k + 1);
            // peak-only signals whose envelope from here on is below their
            // peak are done (as at a look, `retire`): a run would follow
            // each at every sample
            // (the envelopes only where there is such a signal)
            let may_retire =
                |i: usize, track: &Track| !track.retired && signals[i].peak_only && i >= windowed;
            if (0..K).any(|i| may_retire(i, &tracks[i])) {
                let tails = lp.tails(k as f64);
                for (i, track) in tracks.iter_mut().enumerate() {
                    if may_retire(i, track) {
                        let rest = lp.rest(
                            &signals[i].f,
                            k as f64,
                            &tails,
                            (false, (f64::INFINITY, f64::INFINITY)),
                        );
                        track.retired = rest.sup <= track.sup;
                    }
                }
            }
            points += 1;
            let k1 = k1.min(k + DENSE_RUN);
            let open = dwell.filter(|_| windows_open);
            let lift = &*lift.get_or_insert_with(|| Lift::new(lp));
            let (walk, windows) = ((&mut tracks, &signals), (windowed, open, &mut next_w));
            // (the coupling functions only where the loop is not decoupled)
            points += if lift.coupled {
                dense::<K, 8>((lp, lift), walk, (k, k1), &b_k, windows)
            } else {
                dense::<K, 4>((lp, lift), walk, (k, k1), &b_k, windows)
            };
            next = k1;
            b1 = lp.basis_at(next);
            let ends = values(&tracks, &signals, &b1);
            for (track, (s, (f1, df1, ddf1))) in tracks.iter_mut().zip(signals.iter().zip(ends)) {
                if !track.retired {
                    track.f = f1;
                    track.df = df1;
                    track.ddf = ddf1;
                    track.sup = track.sup.max(f1.abs());
                    track.seg_f = f1;
                    track.seg_int = s.int.at(&b1);
                }
            }
        } else {
            let mut b = lp.basis_at(next);
            let mut ends = values(&tracks, &signals, &b);
            // a turn and back within the step, as in the continuous walk
            for _ in 0..4 {
                if next < k + 2 || splits >= MAX_SPLITS {
                    break;
                }
                let span = (k as f64, next as f64);
                let Some(m) = hidden_turn(&tracks, &signals, span, &ends) else {
                    break;
                };
                next = (m as u64).clamp(k + 1, next - 1);
                b = lp.basis_at(next);
                ends = values(&tracks, &signals, &b);
                (points, splits) = (points + 1, splits + 1);
            }
            for (i, (track, s)) in tracks.iter_mut().zip(signals.iter()).enumerate() {
                if !track.retired {
                    let sup_only = s.peak_only && i >= windowed;
                    advance(lp, track, s, (k, next, &b), ends[i], sup_only);
                }
            }
            b1 = b;
        }
        if let (true, Some(n)) = (windows_open, dwell) {
            loop {
                // window w covers samples wN − 1 ..= (w+1)N − 1
                let kb = next_w * n - 1;
                if kb > next {
                    break;
                }
                let basis = lp.basis_at(kb);
                points += 1;
                for (track, s) in tracks.iter_mut().zip(signals.iter()).take(windowed) {
                    track.close_window(s, kb as f64, &basis);
                }
                (next_w, costly) = (next_w + 1, costly + 1);
                if costly >= MAX_WINDOWS {
                    windows_open = false;
                    for (track, s) in tracks.iter_mut().zip(signals.iter()) {
                        track.split(s, &basis);
                    }
                    break;
                }
            }
        }
        tracks.iter_mut().for_each(Track::end_step);
        k = next;
        b_k = b1;
        if k as f64 >= look && k < k_end {
            let tau = dwell.map(|n| n as f64);
            // the next window covers samples from next_w·N − 1 on
            let windows = (windows_open, tau.map_or(0.0, |n| next_w as f64 * n - 1.0));
            let (walk, state) = ((&mut tracks, &mut signals), (&mut ringing, &mut muted));
            let at = (k as f64, &b1);
            let done = checkpoint(lp, walk, at, (windowed, tau, windows), state);
            look = look_after(lp, k as f64, ringing.is_some());
            if done {
                k_end = k;
                break;
            }
        }
    }
    let b_end = lp.basis_at(k_end);
    let dwell = dwell.map(|n| n as f64);
    let tails = lp.tails(k_end as f64);
    let norms = core::array::from_fn(|i| {
        let s = &signals[i];
        tracks[i].finish(
            lp,
            s,
            (k_end as f64, &b_end),
            &tails,
            dwell,
            i < windowed,
            (windows_open, dwell.map_or(0.0, |n| next_w as f64 * n - 1.0)),
        )
    });
    Some((norms, spent))
}

/// The grid interval `(k0, k1]` for one signal; `sup_only` as in the
/// continuous case.
fn advance(
    lp: &Loop,
    track: &mut Track,
    s: &Signal,
    (k0, k1, b1): (u64, u64, &[f64; 8]),
    (f1, df1, ddf1): (f64, f64, f64),
    sup_only: bool,
) {
    // (sample, value, forward difference)
    let mut left = (k0, track.f, track.df);
    // the forward difference changes sign: hⱼ at the first such j is an
    // extremum (unless it cannot raise the peak, when only that is wanted)
    let ends = (k0 as f64, k1 as f64);
    let below = || track.below_peak(ends, track.ddf, (f1, df1, ddf1));
    if (track.df < 0.0) != (df1 < 0.0) && k1 > k0 + 1 && !(sup_only && below()) {
        let (j, at) = first_change(
            lp,
            (&s.df, &s.ddf),
            (k0, track.df, track.ddf),
            (k1, df1, ddf1),
            (track.df < 0.0, track.noise_df + track.noise_ddf),
            &mut track.work,
        );
        if j < k1 {
            let at = at.unwrap_or_else(|| {
                track.work += 1;
                At::On(lp.basis_at(j))
            });
            // read off the sample before: f and f' there plus their
            // differences, f carrying the difference's rounding too (in
            // the peak, in the variation on both sides of it, and in the
            // integral should its sign be wrong next to a zero)
            let ((fc, dfc), off) = match &at {
                At::On(b) => ((s.f.at(b), s.df.at(b)), 0.0),
                At::After(b) => {
                    let (f, df, ddf) = (s.f.at(b), s.df.at(b), s.ddf.at(b));
                    ((f + df, df + ddf), track.noise_df)
                }
            };
            if !s.peak_only {
                track.l1 += 2.0 * off;
                zero_between(lp, track, s, (left, (j, fc, dfc)), at);
            }
            track.sup = track.sup.max(fc.abs() + off);
            track.pending = Some((j as f64, fc.abs() + off));
            track.tv += (fc - track.seg_f).abs() + 2.0 * off;
            track.seg_f = fc;
            track.segments += 1.0;
            left = (j, fc, dfc);
        }
    }
    if !s.peak_only {
        zero_between(lp, track, s, (left, (k1, f1, df1)), At::On(*b1));
    }
    if (track.df < 0.0) != (df1 < 0.0) {
        // the last extremum may sit on k1 itself
        track.tv += (f1 - track.seg_f).abs();
        track.seg_f = f1;
        track.segments += 1.0;
    }
    track.f = f1;
    track.df = df1;
    track.ddf = ddf1;
    track.sup = track.sup.max(f1.abs());
}

/// Closes the run of one sign at the first sample of the other sign
/// (`a`, `b`: sample, value and forward difference; `end`: the basis at
/// `b`).
fn zero_between(
    lp: &Loop,
    track: &mut Track,
    s: &Signal,
    (a, b): ((u64, f64, f64), (u64, f64, f64)),
    end: At,
) {
    if (a.1 < 0.0) != (b.1 < 0.0) {
        let sign = (a.1 < 0.0, track.noise_f + track.noise_df);
        let (m, at) = first_change(lp, (&s.f, &s.df), a, b, sign, &mut track.work);
        let at = match at {
            Some(at) => at,
            None if m == b.0 => end,
            None => {
                track.work += 1;
                At::On(lp.basis_at(m))
            }
        };
        // the tail sum at m is the one at m − 1 less h there, whose
        // rounding is then added
        let int = match &at {
            At::On(b) => s.int.at(b),
            At::After(b) => {
                track.l1 += track.noise_f;
                s.int.at(b) - s.f.at(b)
            }
        };
        track.l1 += (int - track.seg_int).abs();
        track.seg_int = int;
        track.segments += 1.0;
    }
}

/// What a search knows of the sample it returns: the basis there, or at
/// the sample before, whose value plus forward difference gave the sign.
#[derive(Debug, Clone, Copy)]
enum At {
    On([f64; 8]),
    After([f64; 8]),
}

/// A `j` in `(lo, hi]` where `m` has left the sign class `negative` it
/// has at `lo` while `m` at `j − 1` is still in it (it has left it by
/// `hi`; `m_lo`, `m_hi` are its values at the ends), with what it
/// evaluated there ([`At`]). A probe in the class whose value plus forward
/// difference (the next sample's value, `m` and `dm` rounded by at most
/// `margin` together) lies outside it by more than `margin` ends the search
/// at the next sample unevaluated. Newton's method on the integers, in the
/// bracket: each probe gives `m` and its forward difference `dm` (the same
/// basis, one more product), whose line crosses zero at `x = j − m/dm`;
/// the next probe is `⌊x⌋`, or `⌊x⌋ + 1` when that is where the line
/// crosses. The sequence is smooth on the scale of a grid step, so after
/// the first probe (at the root of the cubic through the ends, [`hermite`])
/// the line lands within a sample, and the next probe or the difference
/// closes the bracket. A probe that does not at least halve the
/// bracket, twice running, is followed by a bisection.
fn first_change(
    lp: &Loop,
    (m, dm): (&Modal, &Modal),
    (lo, m_lo, d_lo): (u64, f64, f64),
    (hi, m_hi, d_hi): (u64, f64, f64),
    (negative, margin): (bool, f64),
    work: &mut u32,
) -> (u64, Option<At>) {
    // the first estimate: the root of the cubic through the ends' values
    // and differences (a difference is the slope half a sample on)
    let knot = |k: u64, v: f64, d: f64| Knot { t: k as f64, v, d };
    let mut x = hermite(knot(lo, m_lo, d_lo), knot(hi, m_hi, d_hi));
    let (mut lo, mut hi) = (lo, hi);
    let mut b_hi = None;
    let mut stalls = 0;
    while hi - lo > 1 {
        *work += 1;
        let span = hi - lo;
        let mid = if stalls >= 2 || !x.is_finite() {
            stalls = 0;
            lo + span / 2
        } else {
            (super::cx::floor(x).max(0.0) as u64).clamp(lo + 1, hi - 1)
        };
        let b = lp.basis_at(mid);
        let (v, dv) = (m.at(&b), dm.at(&b));
        if (v < 0.0) == negative {
            lo = mid;
            let next = v + dv;
            let out = if negative {
                next > margin
            } else {
                next < -margin
            };
            if out && mid + 1 < hi {
                return (mid + 1, Some(At::After(b)));
            }
        } else {
            hi = mid;
            b_hi = Some(At::On(b));
        }
        x = mid as f64 - v / dv;
        // the line crosses within the next sample: probe it
        if x > mid as f64 && x <= (mid + 1) as f64 {
            x = (mid + 1) as f64;
        }
        stalls = if 2 * (hi - lo) > span { stalls + 1 } else { 0 };
    }
    (hi, b_hi)
}

/// A ringing block that turns `π/64` a sample or more sets grid steps of
/// 16 samples or fewer, and each track's zeros and extrema between them
/// cost two or three evaluations each: the walk then takes the samples one
/// by one ([`dense`]), a few products each. (About where the two cost the
/// same: on the slowest loops of `cert_cost -- scan`, an observer turning
/// 0.049 rad a sample, steps of 16, took 16 % fewer instructions sample by
/// sample; one turning 0.026 rad, steps of 30, 47 % more.)
const DENSE_STEP: u64 = 16;

/// Samples of a [`dense`] run between exact evaluations of the functions
/// (32 took 9 % fewer instructions than 16 on the slowest ringing loops of
/// `cert_cost -- scan`; the drift bound grows with it, see [`Lift`]).
const ANCHOR: u64 = 32;

/// Most samples of one [`dense`] run: before each, the peak-only signals
/// are checked for retirement.
const DENSE_RUN: u64 = 256;

/// The eight functions carried from one sample to the next, from an exact
/// evaluation: each block's pair by `(p₀, p₁) ← (m p₀ + q p₁, p₀ + m p₁)`
/// (`m` the mean of the block's two `μ`, `q` the square of their half
/// difference: `−(Im μ)²` for a complex pair), and, unless the loop is
/// decoupled, the coupling functions by `ψ₀ᵦ ← m_A ψ₀ᵦ + q_A ψ₁ᵦ + pᵦᴰ`,
/// `ψ₁ᵦ ← ψ₀ᵦ + m_A ψ₁ᵦ` (the coupling block of `Mᵏ⁺¹ = M·Mᵏ` is
/// `A_M Cₖ + C D_Mᵏ`, and `N_A² = q_A I`). Each step rounds by at most
/// `R|v|` (componentwise: its products and sums, and `m` and `q`
/// themselves), and what is off propagates by the recurrence, at most by
/// its matrix in absolute values `|B|` (with the rounding of `m` and `q`):
/// fewer than [`ANCHOR`] steps from an exact value the functions are off
/// by at most `G R P`, `G = Σ_{i<ANCHOR} |B|ⁱ` and `P` the largest `|v|`
/// on the way. (`|B|` has spectral radius `max |μ|` for real modes and at
/// most `√2` times it for a complex pair, the most for one turning `π/4` a
/// sample: `G R` is then at most about `1.6·10⁵ · 6ε`, a drift below 1e-10
/// of the values.)
#[derive(Debug, Clone, Copy)]
struct Lift {
    /// `m` and `q` of the blocks `A`, `D`
    m: [f64; 2],
    q: [f64; 2],
    coupled: bool,
    /// `G R`
    gr: [[f64; 8]; 8],
}

impl Lift {
    fn new(lp: &Loop) -> Self {
        let u = 2.01 * 0.5 * f64::EPSILON;
        // `(m, q)` of a block and bounds on their rounding: of m from
        // 1 + δ and the mean, of q from the half difference, squared
        let block = |b: &Block| {
            let (x, y) = (b.nodes[0], b.nodes[1]);
            let (mx, my) = (1.0 + x.re, 1.0 + y.re);
            // half the difference: real, or imaginary for a complex pair
            let (hr, hi) = (0.5 * (x.re - y.re), 0.5 * (x.im - y.im));
            let q = hr * hr - hi * hi;
            (
                (0.5 * (mx + my), q),
                (2.0 * u * (mx.abs() + my.abs()), 3.0 * u * q.abs()),
            )
        };
        let (((ma, qa), (dma, dqa)), ((md, qd), (dmd, dqd))) = (block(&lp.a), block(&lp.d));
        let coupled = lp.decoupled.is_none();
        // |B| and R, row by row (a new value from old ones): each entry's
        // size with its rounding, and what a step rounds per unit of the
        // old value (at most three terms a new value)
        let (mut b, mut r) = ([[0.0; 8]; 8], [[0.0; 8]; 8]);
        let mut set = |i: usize, j: usize, c: f64, dc: f64| {
            b[i][j] = c.abs() + dc;
            r[i][j] = dc + 3.0 * u * c.abs();
        };
        for (o, m, q, dm, dq) in [(0, ma, qa, dma, dqa), (2, md, qd, dmd, dqd)] {
            set(o, o, m, dm);
            set(o, o + 1, q, dq);
            set(o + 1, o, 1.0, 0.0);
            set(o + 1, o + 1, m, dm);
        }
        if coupled {
            for i in [4, 5] {
                set(i, i, ma, dma);
                set(i, i + 2, qa, dqa);
                set(i, i - 2, 1.0, 0.0);
                set(i + 2, i, 1.0, 0.0);
                set(i + 2, i + 2, ma, dma);
            }
        }
        let g = if coupled {
            powers_sum::<8>(&b)
        } else {
            // block diagonal: the blocks' 4×4 corner
            let corner =
                powers_sum::<4>(&core::array::from_fn(|i| core::array::from_fn(|j| b[i][j])));
            core::array::from_fn(|i| {
                core::array::from_fn(|j| if i < 4 && j < 4 { corner[i][j] } else { 0.0 })
            })
        };
        // (rounding of G R itself: far below the slack in each bound)
        Self {
            m: [ma, md],
            q: [qa, qd],
            coupled,
            gr: mat_mul(&g, &r),
        }
    }

    /// One step of the first `N` functions (4: the blocks', for a decoupled
    /// loop; 8).
    fn step<const N: usize>(&self, v: &mut [f64; N]) {
        let ([ma, md], [qa, qd]) = (self.m, self.q);
        let (a0, a1, d0, d1) = (v[0], v[1], v[2], v[3]);
        (v[0], v[1]) = (ma * a0 + qa * a1, a0 + ma * a1);
        (v[2], v[3]) = (md * d0 + qd * d1, d0 + md * d1);
        if N == 8 {
            let (p00, p01, p10, p11) = (v[4], v[5], v[6], v[7]);
            (v[4], v[5]) = (ma * p00 + qa * p10 + d0, ma * p01 + qa * p11 + d1);
            (v[6], v[7]) = (p00 + ma * p10, p01 + ma * p11);
        }
    }

    /// What the first `N` functions may be off by, fewer than [`ANCHOR`]
    /// steps from an exact value, with at most `P` on the way.
    fn drift<const N: usize>(&self, p: &[f64; N]) -> [f64; N] {
        core::array::from_fn(|i| (0..N).map(|j| self.gr[i][j] * p[j]).sum())
    }
}

fn mat_mul<const N: usize>(x: &[[f64; N]; N], y: &[[f64; N]; N]) -> [[f64; N]; N] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..N).map(|k| x[i][k] * y[k][j]).sum()))
}

/// `Σ_{i<ANCHOR} bⁱ`.
fn powers_sum<const N: usize>(b: &[[f64; N]; N]) -> [[f64; N]; N] {
    let identity: [[f64; N]; N] =
        core::array::from_fn(|i| core::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }));
    let (mut g, mut power) = (identity, identity);
    for _ in 1..ANCHOR {
        power = mat_mul(&power, b);
        for (gi, pi) in g.iter_mut().zip(&power) {
            for (x, y) in gi.iter_mut().zip(pi) {
                *x += y;
            }
        }
    }
    g
}

/// A followed track in a [`dense`] run: its coefficients on the eight
/// functions (of `h` and of its difference), and over the run `Σ|h|`,
/// `Σ|Δh|` (once the windows are past one by one: before, the variation
/// is not used), the peak and the peak in the window under way.
#[derive(Debug, Clone, Copy)]
struct Lane<const N: usize> {
    track: usize,
    kf: [f64; N],
    kd: [f64; N],
    sum: f64,
    var: f64,
    peak: f64,
    in_window: f64,
}

/// Samples `k0 ..< k1` one by one, the first `N` of the eight functions
/// carried by `lift` (4 for a decoupled loop): each track closes its
/// segments at `k0` (its state is exact there, basis `b0`) and adds
/// `Σ|hⱼ|` and `Σ|hⱼ₊₁ − hⱼ|` over the run, its peak and, while windows
/// are open (`open`: their length in samples), the windows closing before
/// `k1` (advancing `next_w`), each with the drift of [`Lift`] and the
/// sums' own rounding added. The functions are evaluated exactly every
/// [`ANCHOR`] samples and carried by the recurrence between. The caller
/// sets the tracks' state at `k1`. Returns its cost in evaluations.
fn dense<const K: usize, const N: usize>(
    (lp, lift): (&Loop, &Lift),
    (tracks, signals): (&mut [Track; K], &[Signal; K]),
    (k0, k1): (u64, u64),
    b0: &[f64; 8],
    (windowed, open, next_w): (usize, Option<u64>, &mut u64),
) -> u32 {
    for (track, s) in tracks.iter_mut().zip(signals) {
        if !track.retired {
            let int = s.int.at(b0);
            track.l1 += (int - track.seg_int).abs();
            track.seg_int = int;
            track.tv += (track.f - track.seg_f).abs();
            track.seg_f = track.f;
            track.segments += 2.0;
        }
    }
    // the followed tracks, packed (the loop below is a few products per
    // track and sample); the first sample's values are the tracks' own
    let first = |k: &[f64; 8]| -> [f64; N] { core::array::from_fn(|i| k[i]) };
    let mut lanes = [Lane {
        track: 0,
        kf: [0.0; N],
        kd: [0.0; N],
        sum: 0.0,
        var: 0.0,
        peak: 0.0,
        in_window: 0.0,
    }; K];
    let mut n = 0;
    for (i, (track, s)) in tracks.iter().zip(signals).enumerate() {
        if !track.retired {
            lanes[n] = Lane {
                track: i,
                kf: first(&s.f.k),
                kd: first(&s.df.k),
                sum: track.f.abs(),
                var: track.df.abs(),
                ..lanes[n]
            };
            n += 1;
        }
    }
    let lanes = &mut lanes[..n];
    let windowed = lanes.iter().filter(|l| l.track < windowed).count();
    let windows = open.is_some();
    let mut closed = 0.0;
    // per function: the drift summed over the run, and its largest
    let (mut drift, mut worst) = ([0.0; N], [0.0f64; N]);
    let mut kb = open.map_or(u64::MAX, |w| *next_w * w - 1);
    let mut b = first(b0);
    // the largest |v| since the last exact evaluation (each step's rounding
    // scales with its input), and the samples since
    let (mut big, mut since) = (b.map(f64::abs), 0.0);
    // (the larger of two finite numbers)
    let larger = |a: f64, b: f64| if b > a { b } else { a };
    // closes a stretch from an exact evaluation: its samples' drift
    let mut close = |big: &[f64; N], since: f64| {
        for (i, e) in lift.drift(big).into_iter().enumerate() {
            drift[i] += since * e;
            worst[i] = larger(worst[i], e);
        }
    };
    // the variation of the windowed signals where it counts (below), from
    // the run's first step on: `h_{k₀+1} − h_{k₀}` here, the later ones
    // sample by sample
    let vary = !windows || open == Some(1);
    if vary {
        let first_step = |k: &[f64; N], b: &[f64; N]| -> f64 { (0..N).map(|i| k[i] * b[i]).sum() };
        for lane in lanes[..windowed].iter_mut() {
            lane.var += first_step(&lane.kd, &b).abs();
        }
    }
    let mut anchor = ANCHOR;
    for j in k0 + 1..k1 {
        anchor -= 1;
        if anchor == 0 {
            close(&big, since);
            b = first(&lp.basis_at(j));
            (big, since, anchor) = (b.map(f64::abs), 0.0, ANCHOR);
        } else {
            lift.step(&mut b);
            for (m, p) in big.iter_mut().zip(b) {
                *m = larger(*m, p.abs());
            }
            since += 1.0;
        }
        let dot = |k: &[f64; N]| {
            let blocks = (k[0] * b[0] + k[2] * b[2]) + (k[1] * b[1] + k[3] * b[3]);
            if N == 8 {
                blocks + (k[4] * b[4] + k[6] * b[6]) + (k[5] * b[5] + k[7] * b[7])
            } else {
                blocks
            }
        };
        if j == kb {
            // a window closes at this sample, which opens the next
            for lane in lanes[..windowed].iter_mut() {
                let (track, v) = (&mut tracks[lane.track], dot(&lane.kf).abs());
                track.windows += track.window_max.max(lane.in_window).max(v);
                track.windows_seen += 1.0;
                (track.window_max, lane.in_window) = (v, 0.0);
            }
            closed += 1.0;
            *next_w += 1;
            kb = open.map_or(u64::MAX, |w| *next_w * w - 1);
        }
        for lane in lanes.iter_mut() {
            let v = dot(&lane.kf).abs();
            lane.sum += v;
            lane.peak = larger(lane.peak, v);
            lane.in_window = larger(lane.in_window, v);
        }
        // the variation of the windowed signals, once the windows are past
        // one by one (`Track::finish`), or for windows of one sample
        if vary {
            for lane in lanes[..windowed].iter_mut() {
                lane.var += dot(&lane.kd).abs();
            }
        }
    }
    close(&big, since);
    // the drift on each signal: its coefficients' sizes times the
    // functions' drift; and the sums' rounding, `n·ε` of them
    let rounding = 1.0 + (k1 - k0) as f64 * f64::EPSILON;
    for (t, lane) in lanes.iter().enumerate() {
        let (track, s) = (&mut tracks[lane.track], &signals[lane.track]);
        let size = |m: &Modal, d: &[f64; N]| -> f64 {
            (0..N).map(|f| (m.k[f].abs() + m.ka[f]) * d[f]).sum()
        };
        let at_most = size(&s.f, &worst);
        if !s.peak_only {
            track.l1 += lane.sum * rounding + size(&s.f, &drift);
        }
        track.tv += lane.var * rounding + size(&s.df, &drift);
        if k1 > k0 + 1 {
            track.sup = track.sup.max(lane.peak + at_most);
            if windows && t < windowed {
                track.windows += closed * at_most;
                track.window_max = track.window_max.max(lane.in_window) + at_most;
            }
        }
    }
    ((k1 - k0) / lp.samples_per_point()) as u32
}
