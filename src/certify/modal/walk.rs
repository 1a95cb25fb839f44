//! The walk along the time grid for a set of signals ([`norms`]): the
//! grid's steps, when to look at the envelopes, when a fast ringing block
//! may be dropped and when the walk may end, and what it may spend. The
//! sampled walk (`sampled`) reuses its checkpoints; what happens inside a
//! step is in `search`, what lies past the end in `rest`.

use super::cx;
use super::search::{advance, cubic};
use super::signal::{Block, Jets, Loop, Modal, Signal, Time};
use super::track::Track;

/// The three norms the certificates need, all upper bounds (rounding
/// budget included).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Norms {
    /// `∫₀^∞ |f|` or `Σ_k |f_k|`
    pub(crate) l1: f64,
    /// `sup |f|`
    pub(crate) sup: f64,
    /// dwell-window sums (zero when no dwell was given): continuous
    /// `Σₖ sup_{[kτ,(k+1)τ]} |f|`; sampled `Σ_w max_{wN−1 ≤ m ≤ (w+1)N−1} |f_m|`
    pub(crate) windows: f64,
}

impl Norms {
    pub(crate) fn finite(&self) -> bool {
        self.l1.is_finite() && self.sup.is_finite() && self.windows.is_finite()
    }
}

/// Most dwell windows evaluated one by one; the rest is bounded by
/// `∫|f|/τ + ∫|f'|` over them (each window's peak is at most its mean plus
/// its variation), which is close to the window-by-window sum once the
/// windows are short against the loop's time constants, or late enough
/// that the response has decayed.
pub(super) const MAX_WINDOWS: u32 = 48;

/// What a walk may spend, in units of about 750 instructions (a grid point
/// of a decoupled continuous loop costs two: [`Loop::max_points`]): past it
/// the rest is bounded from where the walk stands (closed forms where the
/// blocks have them, [`Beat`] where they beat, the envelopes otherwise).
/// That keeps every call's time bounded whatever the loop, at the price of
/// a looser, still sound, bound for the loop that needs more: one ringing
/// for hundreds of periods, or with time constants spread over dozens of
/// decades. Set so that the slowest calls found stay near 0.8M
/// instructions (`cert_cost -- scan … near`: 0.81M, 60 µs here).
///
/// [`Beat`]: super::beat::Beat
const BUDGET: u32 = 800;

impl Loop {
    /// Most evaluations of the eight functions per walk (grid points, window
    /// boundaries, root-finding steps; [`Loop::samples_per_point`] samples of a
    /// sample-by-sample run count as one): the [`BUDGET`] over what one
    /// costs (measured on the slowest loops of each kind, the walk's work
    /// included): about 1.5k instructions for a decoupled continuous loop
    /// or one whose poles are all real, 2.1k decoupled at the samples, 3k
    /// coupled (the eight functions, their divided differences at all four
    /// poles) and 5k so at the samples (complex powers), whose rest past
    /// the cut (`beat`) costs about as much again and runs slower an
    /// instruction (10 units then, 80 evaluations).
    pub(crate) fn max_points(&self) -> u32 {
        BUDGET / self.weight()
    }

    /// What an evaluation costs, in units of [`BUDGET`].
    fn weight(&self) -> u32 {
        match (self.time, self.decoupled.is_some(), self.real.is_some()) {
            (_, _, true) | (Time::Continuous, true, _) => 2,
            (Time::Sampled, true, false) => 3,
            (Time::Continuous, false, false) => 4,
            (Time::Sampled, false, false) => 10,
        }
    }

    /// Samples of a sample-by-sample run that count as one evaluation: a
    /// sample costs about a third of a unit of [`BUDGET`] where the
    /// recurrence carries the four block functions, half a unit where it
    /// carries the coupling functions too (measured on `cert_cost -- case`
    /// of the slowest ringing loops, nine responses, anchors included).
    pub(crate) fn samples_per_point(&self) -> u64 {
        let per_unit = if self.decoupled.is_some() { 3 } else { 2 };
        u64::from(self.weight()) * per_unit
    }
}

/// Evaluations spent on root searches, in a walk, before the signals get
/// their [`Jets`]: below it (the paper's loops take a few dozen) the
/// jets' cost would exceed what they save, one evaluation in most searches.
/// Only loops that are not decoupled get them: a decoupled loop's basis
/// costs little more than the interpolant's root (measured on the slowest
/// loops of `cert_cost -- scan`: 5 to 8 % more instructions with jets).
const JETS_AFTER: u32 = 64;

/// Most steps a walk ends early at a [`hidden_turn`].
pub(super) const MAX_SPLITS: u32 = 256;

/// What the envelope past the grid may add to a norm, relative to the norm
/// accumulated so far, for the walk to stop early: far below the rounding
/// of the references the certificates are tested against, and it is added
/// to the bound, not dropped.
pub(super) const NEGLIGIBLE: f64 = 1e-9;

/// At a grid point `t` (basis `b`, envelopes `tails` from `t` on): retires
/// the peak-only tracks whose envelope is below their peak (their `sup`
/// can no longer grow: what `finish` adds for `t_end ≥ t` is at most the
/// envelope at `t`), and tells whether every track is done, that is, what
/// the envelopes add past `t` to each norm is at most `negligible` of it
/// ([`NEGLIGIBLE`]; the walk may then end at `t`, `finish` adding the
/// envelopes from `t`).
#[allow(clippy::too_many_arguments)]
fn retire<const K: usize>(
    lp: &Loop,
    tracks: &mut [Track; K],
    signals: &[Signal; K],
    (t, b, negligible): (f64, &[f64; 8], f64),
    tails: &[(f64, f64); 8],
    windowed: usize,
    dwell: Option<f64>,
    (windows_open, next_window): (bool, f64),
) -> bool {
    let mut done = true;
    for (i, (track, s)) in tracks.iter_mut().zip(signals).enumerate() {
        if track.retired {
            continue;
        }
        if s.peak_only && i >= windowed {
            if lp
                .rest(&s.f, t, tails, (false, (f64::INFINITY, f64::INFINITY)))
                .sup
                <= track.sup
            {
                track.retired = true;
            } else {
                done = false;
            }
            continue;
        }
        let l1 = track.l1 + (s.int.at(b) - track.seg_int).abs();
        // the closed form can end the walk only once the other block's part
        // is negligible (`finish` may add twice its integral); until then
        // the envelopes alone decide, at less cost and never less cautiously
        let quiet = lp.slow().is_some_and(|slow| {
            s.peak_only || 2.0 * s.f.part(slow.other(), tails).1 <= negligible * l1
        });
        let rest = |m: &Modal| {
            if quiet {
                lp.rest(m, t, tails, (false, (f64::INFINITY, f64::INFINITY)))
            } else {
                Loop::plain_rest(m, tails)
            }
        };
        let rf = rest(&s.f);
        let sup_fine = rf.sup <= track.sup || rf.loose_sup <= negligible * track.sup;
        let mut fine = sup_fine && (s.peak_only || rf.loose <= negligible * l1);
        if let (true, Some(tau)) = (i < windowed, dwell) {
            let rd = rest(&s.df);
            let tv = track.tv + (track.f - track.seg_f).abs();
            // what `finish` would add to the windows beyond their truth
            let loose = match (windows_open, lp.slow(), rf.wave) {
                (false, _, _) => rf.loose / tau + rd.loose,
                // the closed form's windows are exact but for what
                // `windows_slack` tells
                (true, Some(slow), Some(wave)) => {
                    let rest = slow.windows_slack(wave, next_window, tau);
                    rf.loose_sup + rf.fast.1 / tau + rd.fast.1 + rest
                }
                _ => rf.sup + rf.l1 / tau + rd.l1,
            };
            // (the variation counts only once the windows are past one by
            // one: `finish`)
            fine = fine
                && (windows_open || rd.loose <= negligible * tv)
                && loose <= negligible * (track.windows + track.window_max);
        }
        done = done && fine;
    }
    done
}

/// At a look point `t` (basis `b`): mutes the ringing fast block where
/// [`mute`] may, then tells whether the walk may end there ([`retire`]).
/// `windows`: the windowed signals' count, the dwell, and whether windows
/// are open with the start of the next one.
pub(super) fn checkpoint<const K: usize>(
    lp: &Loop,
    (tracks, signals): (&mut [Track; K], &mut [Signal; K]),
    (t, b): (f64, &[f64; 8]),
    (windowed, dwell, windows): (usize, Option<f64>, (bool, f64)),
    (ringing, muted): (&mut Option<usize>, &mut Option<usize>),
) -> bool {
    let tails = lp.tails(t);
    let negligible = NEGLIGIBLE;
    if let Some(o) = *ringing {
        let at = (b, &tails, negligible);
        if mute(tracks, signals, at, o, windowed, dwell, windows.0) {
            (*muted, *ringing) = (Some(o), None);
        }
    }
    retire(
        lp,
        tracks,
        signals,
        (t, b, negligible),
        &tails,
        windowed,
        dwell,
        windows,
    )
}

/// The first function's index of the faster block when the loop is
/// decoupled and that block rings fast enough to set the grid's step where
/// its part dies out (`ω ≥ rate/10`: π/4 of phase is then below the grid's
/// ratio at 20 time constants): the block [`mute`] may silence.
pub(super) fn fast_ringing(lp: &Loop) -> Option<usize> {
    lp.decoupled?;
    let (fast, o) = if lp.a.rate > lp.d.rate {
        (&lp.a, 0)
    } else {
        (&lp.d, 2)
    };
    (fast.omega >= 0.1 * fast.rate).then_some(o)
}

/// At a grid point `t` (basis `b`, envelopes `tails` from `t` on): when
/// the part of the fast block `o` in every signal still followed adds at
/// most `negligible` of its norms from `t` on ([`negligible`]), drops that
/// part from the signals (`|h| ≤ |h − h_o| + |h_o|`): each track closes its
/// segments at `t` on the whole signal, adds the part's envelopes (to the
/// integrals, the peak and the open windows), and follows the rest, which
/// no longer rings with the fast block. Retired tracks keep their signals.
#[allow(clippy::too_many_arguments)]
fn mute<const K: usize>(
    tracks: &mut [Track; K],
    signals: &mut [Signal; K],
    (b, tails, negligible): (&[f64; 8], &[(f64, f64); 8], f64),
    o: usize,
    windowed: usize,
    dwell: Option<f64>,
    windows_open: bool,
) -> bool {
    let small = tracks
        .iter()
        .zip(signals.iter())
        .enumerate()
        .all(|(i, (track, s))| {
            if track.retired {
                return true;
            }
            let (sup, l1) = s.f.part(o, tails);
            let mut fine = sup <= negligible * track.sup;
            if !s.peak_only {
                let now = track.l1 + (s.int.at(b) - track.seg_int).abs();
                fine = fine && l1 <= negligible * now;
            }
            if let (true, Some(tau)) = (i < windowed, dwell) {
                let (_, tv) = s.df.part(o, tails);
                let now = track.tv + (track.f - track.seg_f).abs();
                fine = fine
                    && tv <= negligible * now
                    && sup + l1 / tau + tv <= negligible * (track.windows + track.window_max);
            }
            fine
        });
    if !small {
        return false;
    }
    for (i, (track, s)) in tracks.iter_mut().zip(signals.iter_mut()).enumerate() {
        if track.retired {
            continue;
        }
        let (sup, l1) = s.f.part(o, tails);
        let (_, tv) = s.df.part(o, tails);
        track.l1 += (s.int.at(b) - track.seg_int).abs() + l1;
        track.tv += (track.f - track.seg_f).abs() + tv;
        track.segments += 2.0;
        track.sup_extra += sup;
        if let (true, true, Some(tau)) = (i < windowed, windows_open, dwell) {
            track.windows += sup + l1 / tau + tv;
        }
        s.without(o);
        track.seg_int = s.int.at(b);
        track.f = s.f.at(b);
        track.seg_f = track.f;
        track.df = s.df.at(b);
        track.ddf = s.ddf.at(b);
    }
    true
}

/// When to look next: on the slowest time scale ([`next_look`]) and, up to
/// 40 of its time constants, on the fast block's while it rings unmuted (to
/// [`mute`] it) or while the slow block is in closed form ([`Slow`], which
/// lets the walk stop once the fast block's part has died out).
///
/// [`Slow`]: super::rest::Slow
pub(super) fn look_after(lp: &Loop, t: f64, ringing: bool) -> f64 {
    let (slow, fast) = (lp.a.rate.min(lp.d.rate), lp.a.rate.max(lp.d.rate));
    let next = next_look(t, slow);
    if (ringing || lp.slow().is_some()) && t * fast < 40.0 {
        next.min(next_look(t, fast))
    } else {
        next
    }
}

/// When to look at the envelopes next (each look costs about as much as a
/// dozen grid points): at one and four slowest time constants, to retire
/// the peak-only tracks, then from twenty on (where an envelope `K e^{−at}`
/// falls below [`NEGLIGIBLE`] of a norm) at every 25 % more.
fn next_look(t: f64, slowest: f64) -> f64 {
    let x = t * slowest;
    let next = if x < 1.0 {
        1.0
    } else if x < 4.0 {
        4.0
    } else if x < 20.0 {
        20.0
    } else {
        1.25 * x
    };
    next / slowest
}

/// Norms of continuous-time `signals`; with `dwell = Some((τ, n))` the
/// first `n` signals also get their dwell-window sums.
pub(crate) fn norms<const K: usize>(
    lp: &Loop,
    mut signals: [Signal; K],
    dwell: Option<(f64, usize)>,
) -> [Norms; K] {
    let windowed = dwell.map_or(0, |(_, n)| n.min(K));
    let dwell = dwell.map(|(tau, _)| tau);
    let b0 = lp.basis(0.0);
    let mut tracks: [Track; K] = core::array::from_fn(|i| Track::new(lp, &signals[i], &b0));

    let (slowest, fastest) = lp.scales();
    let omega = lp.a.omega.max(lp.d.omega);
    let mut t_end = 50.0 / slowest;
    // a tenth of the fastest time scale: over the first step every mode
    // `e^{λt}` is within 5e-6 of its cubic Taylor polynomial, which the
    // cubic of `hidden_turn` follows
    let first = 0.1 / fastest.max(omega);
    // 10^(1/12): twelve points per decade
    let ratio = 1.211_527_658_628_588_4;
    let pi = core::f64::consts::PI;
    // oscillating blocks: at most π/4 rad of phase per step while they
    // last, unless muted
    let mut ringing = fast_ringing(lp);
    let mut muted = None;
    let osc = |b: &Block, t: f64, quiet: bool| {
        (b.omega > 0.0 && t < b.osc_life && !quiet).then(|| pi / (4.0 * b.omega))
    };
    let mut next_k: u32 = 1;
    let mut windows_open = dwell.is_some();

    let mut t = 0.0;
    // the basis at `t`, kept only while the signals have jets (read only
    // by their searches)
    let mut b_prev = b0;
    // the signals' third and fourth derivatives, once the searches have
    // spent enough to pay for them (loops that are not decoupled)
    let mut jets: Option<[Jets; K]> = None;
    let mut points: u32 = 0;
    let mut look = look_after(lp, 0.0, ringing.is_some());
    let mut splits = 0;
    while t < t_end {
        points += 1;
        if points + tracks.iter().map(|t| t.work).sum::<u32>() > lp.max_points() {
            t_end = t;
            break;
        }
        let mut next = if t == 0.0 { first } else { t * ratio };
        for (b, o) in [(&lp.a, 0), (&lp.d, 2)] {
            if let Some(step) = osc(b, t, muted == Some(o)) {
                next = next.min(t + step);
            }
        }
        next = next.min(t_end);
        // the last window evaluated one by one ends on a grid point: the
        // integrals' marks there must hold only what lies before it (a
        // zero or extremum just past it would be counted on the wrong side)
        if let (true, Some(tau)) = (windows_open, dwell) {
            next = next.min(tau * f64::from(MAX_WINDOWS));
        }
        let mut b1 = lp.basis(next);
        let mut ends = values(&tracks, &signals, &b1);
        // (a few times: the shorter step may hide a turn of its own)
        for _ in 0..4 {
            if splits >= MAX_SPLITS {
                break;
            }
            let Some(m) = hidden_turn(&tracks, &signals, (t, next), &ends) else {
                break;
            };
            next = m;
            b1 = lp.basis(next);
            ends = values(&tracks, &signals, &b1);
            (points, splits) = (points + 1, splits + 1);
        }
        for (i, (track, s)) in tracks.iter_mut().zip(signals.iter()).enumerate() {
            if !track.retired {
                let sup_only = s.peak_only && i >= windowed;
                let followed = (s, jets.as_ref().map(|j| &j[i]));
                advance(
                    lp,
                    track,
                    followed,
                    (t, next),
                    (&b_prev, &b1),
                    ends[i],
                    sup_only,
                );
            }
        }
        if let (true, Some(tau)) = (windows_open, dwell) {
            loop {
                let tb = tau * f64::from(next_k);
                if tb > next {
                    break;
                }
                let basis = lp.basis(tb);
                points += 1;
                for (track, s) in tracks.iter_mut().zip(signals.iter()).take(windowed) {
                    track.close_window(s, tb, &basis);
                }
                next_k += 1;
                if next_k > MAX_WINDOWS {
                    windows_open = false;
                    for (track, s) in tracks.iter_mut().zip(signals.iter()) {
                        track.split(s, &basis);
                    }
                    break;
                }
            }
        }
        tracks.iter_mut().for_each(Track::end_step);
        t = next;
        if t >= look && t < t_end {
            let windows = (
                windows_open,
                dwell.map_or(0.0, |tau| tau * f64::from(next_k)),
            );
            let (walk, state) = ((&mut tracks, &mut signals), (&mut ringing, &mut muted));
            let at = (t, &b1);
            let done = checkpoint(lp, walk, at, (windowed, dwell, windows), state);
            look = look_after(lp, t, ringing.is_some());
            if done {
                t_end = t;
                break;
            }
            let searched: u32 = tracks.iter().map(|t| t.work).sum();
            if lp.decoupled.is_none() && searched >= JETS_AFTER {
                // (such a loop has no block to mute: the jets stay valid)
                let sup = lp.tails(t).map(|x| x.0);
                let made =
                    jets.get_or_insert_with(|| core::array::from_fn(|i| lp.jets(&signals[i])));
                for (track, j) in tracks.iter_mut().zip(made.iter()) {
                    track.noise_d3 = lp.rounding(&j.d3).0;
                    track.bound_jets(j, &sup);
                }
            }
        }
        // the step's start for the searches' jets, once there are jets
        if jets.is_some() {
            b_prev = b1;
        }
    }

    let b_end = lp.basis(t_end);
    let tails = lp.tails(t_end);
    core::array::from_fn(|i| {
        let s = &signals[i];
        tracks[i].finish(
            lp,
            s,
            (t_end, &b_end),
            &tails,
            dwell,
            i < windowed,
            (
                windows_open,
                dwell.map_or(0.0, |tau| tau * f64::from(next_k)),
            ),
        )
    })
}

/// Where a step `(t0, t1]` should end early because a followed signal may
/// turn twice inside it, unseen by the signs of its slope at the ends
/// (`ends`: each signal's `f`, `f'`, `f''` at `t1`): the cubic through the
/// slope and its derivative at both ends dips to a crossing, or to within
/// 5 % of the smaller end slope, of zero; the step
/// then ends at the dip (and the next one starts there). Signals whose
/// change over the step is at the level of their rounding are left out
/// (their slopes' signs are noise). A heuristic: it sees the pairs of
/// extrema that a step's ends would hide (a bump where a ringing part's
/// slope just overcomes a slow decay), not every pair a step could hold.
pub(super) fn hidden_turn<const K: usize>(
    tracks: &[Track; K],
    signals: &[Signal; K],
    (t0, t1): (f64, f64),
    ends: &[(f64, f64, f64); K],
) -> Option<f64> {
    let w = t1 - t0;
    if w.is_nan() || w <= 1e-9 * t1 {
        return None;
    }
    let mut split: Option<f64> = None;
    for ((track, s), &(_, v1, dd1)) in tracks.iter().zip(signals).zip(ends) {
        if track.retired {
            continue;
        }
        // a peak already far above the step's start is not at stake; the
        // slope must fall in magnitude at the start and rise at the end
        // for the cubic to dip
        let (v0, m0, m1) = (track.df, track.ddf * w, dd1 * w);
        let far = s.peak_only && track.f.abs() <= 0.5 * track.sup;
        let dips = (m0 < 0.0) != (v0 < 0.0) && (m1 < 0.0) == (v1 < 0.0);
        if far || v0 == 0.0 || !dips || (v0 < 0.0) != (v1 < 0.0) {
            continue;
        }
        if v0.abs().max(v1.abs()) * w <= 16.0 * track.noise_f {
            continue;
        }
        if let Some(x) = dip(v0, v1, m0, m1) {
            let at = t0 + x * w;
            split = Some(split.map_or(at, |s: f64| s.min(at)));
        }
    }
    split.filter(|&m| m > t0 && m < t1)
}

/// `(f, f', f'')` of every followed signal at the basis `b` (zeros for the
/// retired).
pub(super) fn values<const K: usize>(
    tracks: &[Track; K],
    signals: &[Signal; K],
    b: &[f64; 8],
) -> [(f64, f64, f64); K] {
    core::array::from_fn(|i| {
        let s = &signals[i];
        if tracks[i].retired {
            (0.0, 0.0, 0.0)
        } else {
            (s.f.at(b), s.df.at(b), s.ddf.at(b))
        }
    })
}

/// For the cubic `q` on `[0, 1]` with `q(0) = v0`, `q(1) = v1` (of one
/// sign) and slopes `m0`, `m1`: its interior critical point where `|q|` is
/// least, if there `q` crosses zero or falls below 5 % of
/// `min(|v0|, |v1|)`.
fn dip(v0: f64, v1: f64, m0: f64, m1: f64) -> Option<f64> {
    let q = |s: f64| cubic((v0, m0), (v1, m1), s);
    // q'(s) = a s² + b s + c
    let a = 6.0 * (v0 - v1) + 3.0 * (m0 + m1);
    let b = -6.0 * (v0 - v1) - 4.0 * m0 - 2.0 * m1;
    let c = m0;
    let disc = b * b - 4.0 * a * c;
    if disc.is_nan() || disc < 0.0 || (a == 0.0 && b == 0.0) {
        return None;
    }
    let r = cx::sqrt(disc);
    let roots = if a == 0.0 {
        [-c / b, f64::NAN]
    } else {
        [(-b - r) / (2.0 * a), (-b + r) / (2.0 * a)]
    };
    let floor = 0.05 * v0.abs().min(v1.abs());
    let mut best: Option<(f64, f64)> = None;
    for s in roots {
        if !(s > 0.0 && s < 1.0) {
            continue;
        }
        let v = q(s);
        let low = (v < 0.0) != (v0 < 0.0) || v.abs() < floor;
        if low && best.is_none_or(|(_, b)| v.abs() < b) {
            best = Some((s, v.abs()));
        }
    }
    best.map(|(s, _)| s)
}
