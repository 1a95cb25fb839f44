//! Norms of sampled signals `hₖ = c Φ_dᵏ s₀`: the same eight functions as
//! the continuous case, with `μᵏ` in place of `e^{λt}`, evaluated at
//! integers only. Zero crossings and extrema are located between integer
//! grid points by bisection on the sign of `hₖ` and of the forward
//! difference `hₖ₊₁ − hₖ`; `Σ|hₖ|` over a run of one sign is the difference
//! of the tail sums `Tₖ = Σ_{j≥k} hⱼ = c (I − Φ_d)⁻¹ Φ_dᵏ s₀` at its ends. The
//! work depends on how many decades the loop's time constants span, not on
//! how many samples its slowest mode lasts.

use super::{
    checkpoint, fast_ringing, hidden_turn, look_after, values, Loop, Norms, Signal, Track,
    MAX_POINTS, MAX_SPLITS, MAX_WINDOWS,
};

/// Largest horizon (in samples) that f64 indexes exactly.
const MAX_HORIZON: f64 = 4.0e15;

/// Norms of sampled `signals`; with `window = Some((N, n))` the first `n`
/// signals also get their window sums for dwell windows of `N` samples.
/// `None` when the slowest mode is too slow for an exact horizon in f64.
pub(crate) fn sequence_norms<const K: usize>(
    lp: &Loop,
    mut signals: [Signal; K],
    window: Option<(u64, usize)>,
) -> Option<[Norms; K]> {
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
    let mut windows_open = dwell.is_some();
    let mut k: u64 = 0;
    let mut points: u32 = 0;
    let mut look = look_after(lp, 0.0, ringing.is_some());
    let mut splits = 0;
    while k < k_end {
        points += 1;
        if points + tracks.iter().map(|t| t.work).sum::<u32>() > MAX_POINTS {
            k_end = k;
            break;
        }
        let mut next = ((k as f64) * ratio) as u64;
        next = next.max(k + 1);
        for (b, o) in [(a, 0), (d, 2)] {
            if let Some(step) = osc(b, k, muted == Some(o)) {
                next = next.min(k + step);
            }
        }
        next = next.min(k_end);
        // the last window evaluated one by one ends on a grid point (see
        // the continuous walk)
        if let (true, Some(n)) = (windows_open, dwell) {
            next = next.min(u64::from(MAX_WINDOWS) * n - 1).max(k + 1);
        }
        let mut b1 = lp.basis_at(next);
        let mut ends = values(&tracks, &signals, &b1);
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
            b1 = lp.basis_at(next);
            ends = values(&tracks, &signals, &b1);
            (points, splits) = (points + 1, splits + 1);
        }
        for (i, (track, s)) in tracks.iter_mut().zip(signals.iter()).enumerate() {
            if !track.retired {
                let sup_only = s.peak_only && i >= windowed;
                advance(lp, track, s, (k, next), ends[i], sup_only);
            }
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
                next_w += 1;
                if next_w > u64::from(MAX_WINDOWS) {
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
    Some(core::array::from_fn(|i| {
        let s = &signals[i];
        tracks[i].finish(
            lp,
            s,
            (k_end as f64, s.int.at(&b_end)),
            &tails,
            dwell,
            i < windowed,
            (windows_open, dwell.map_or(0.0, |n| next_w as f64 * n - 1.0)),
        )
    }))
}

/// The grid interval `(k0, k1]` for one signal; `sup_only` as in the
/// continuous case.
fn advance(
    lp: &Loop,
    track: &mut Track,
    s: &Signal,
    (k0, k1): (u64, u64),
    (f1, df1, ddf1): (f64, f64, f64),
    sup_only: bool,
) {
    let mut left = (k0, track.f);
    // the forward difference changes sign: hⱼ at the first such j is an
    // extremum (unless it cannot raise the peak, when only that is wanted)
    let ends = (k0 as f64, k1 as f64);
    let below = || track.below_peak(ends, track.ddf, (f1, df1, ddf1));
    if (track.df < 0.0) != (df1 < 0.0) && k1 > k0 + 1 && !(sup_only && below()) {
        let j = first_change(
            lp,
            &s.df,
            (k0, track.df),
            (k1, df1),
            track.df < 0.0,
            &mut track.work,
        );
        if j < k1 {
            track.work += 1;
            let fc = s.f.at(&lp.basis_at(j));
            if !s.peak_only {
                zero_between(lp, track, s, left, (j, fc));
            }
            track.sup = track.sup.max(fc.abs());
            track.pending = Some((j as f64, fc.abs()));
            track.tv += (fc - track.seg_f).abs();
            track.seg_f = fc;
            track.segments += 1.0;
            left = (j, fc);
        }
    }
    if !s.peak_only {
        zero_between(lp, track, s, left, (k1, f1));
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

/// Closes the run of one sign at the first sample of the other sign.
fn zero_between(lp: &Loop, track: &mut Track, s: &Signal, a: (u64, f64), b: (u64, f64)) {
    if (a.1 < 0.0) != (b.1 < 0.0) {
        let m = first_change(lp, &s.f, a, b, a.1 < 0.0, &mut track.work);
        track.work += 1;
        let int = s.int.at(&lp.basis_at(m));
        track.l1 += (int - track.seg_int).abs();
        track.seg_int = int;
        track.segments += 1.0;
    }
}

/// A `j` in `(lo, hi]` where `m` has left the sign class `negative` it
/// has at `lo` while `m` at `j − 1` is still in it (it has left it by
/// `hi`; `m_lo`, `m_hi` are its values at the ends). Regula falsi on the
/// integers (the sequence is smooth on the scale of a grid step, so the
/// secant lands within a sample in a few steps, and two more close the
/// bracket), with a bisection whenever a step fails to halve the bracket:
/// never more than about twice the steps of plain bisection.
fn first_change(
    lp: &Loop,
    m: &super::Modal,
    (lo, m_lo): (u64, f64),
    (hi, m_hi): (u64, f64),
    negative: bool,
    work: &mut u32,
) -> u64 {
    let (mut lo, mut hi) = (lo, hi);
    let (mut f_lo, mut f_hi) = (m_lo, m_hi);
    // which end moved last (for the Illinois step), and whether the last
    // step at least halved the bracket
    let mut last_lo: Option<bool> = None;
    let mut bisect = false;
    while hi - lo > 1 {
        *work += 1;
        let span = hi - lo;
        let secant = lo as f64 + (span as f64) * (f_lo / (f_lo - f_hi));
        let mid = if bisect || !secant.is_finite() {
            lo + span / 2
        } else {
            (secant as u64).clamp(lo + 1, hi - 1)
        };
        let v = m.at(&lp.basis_at(mid));
        if (v < 0.0) == negative {
            lo = mid;
            f_lo = v;
            if last_lo == Some(true) {
                f_hi *= 0.5;
            }
            last_lo = Some(true);
        } else {
            hi = mid;
            f_hi = v;
            if last_lo == Some(false) {
                f_lo *= 0.5;
            }
            last_lo = Some(false);
        }
        bisect = !bisect && 2 * (hi - lo) > span;
    }
    hi
}
