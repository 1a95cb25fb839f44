//! What a signal may add past the end of the walk ([`Rest`]): the
//! envelopes' bound or, tighter, the slow block's part in closed form
//! ([`Slow`]: a [`Ring`] or a [`Pair`]) plus the other block's, and the
//! frame of a loop whose two blocks beat. The walk only asks how much is
//! left; how that is bounded is here.

use super::beat::Beat;
use super::cx::{self, exp, C};
use super::pair::Pair;
use super::ring::Ring;
use super::signal::{Loop, Modal, Time};

/// What a signal may add from some time `t` on, past the end of the walk.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rest {
    /// bounds on `sup |f|` and on `∫|f|` (or `Σ|f|`) over `[t, ∞)`
    pub(super) sup: f64,
    pub(super) l1: f64,
    /// how far `l1` and `sup` may lie above the truth
    pub(super) loose: f64,
    pub(super) loose_sup: f64,
    /// the fast block's part, `(sup, ∫)`, when the slow one is in closed
    /// form ([`Slow`])
    pub(super) fast: (f64, f64),
    /// the slow part's [`Wave`] when the slow block is in closed form
    pub(super) wave: Option<Wave>,
}

impl Loop {
    /// Bounds on `|f|` from `t` on and on what `|f|` adds up to from `t`
    /// on (integral or sum), from the envelopes `tails` (of [`Loop::tails`]
    /// at `t`) of the eight functions.
    pub(super) fn envelope(m: &Modal, tails: &[(f64, f64); 8]) -> (f64, f64) {
        let sup: [f64; 8] = core::array::from_fn(|i| tails[i].0);
        let sum: [f64; 8] = core::array::from_fn(|i| tails[i].1);
        (m.size(&sup), m.size(&sum))
    }

    /// [`Loop::rest`] from the envelopes alone.
    pub(super) fn plain_rest(m: &Modal, tails: &[(f64, f64); 8]) -> Rest {
        let (sup, l1) = Loop::envelope(m, tails);
        Rest {
            sup,
            l1,
            loose: l1,
            loose_sup: sup,
            fast: (sup, l1),
            wave: None,
        }
    }

    /// The slow block in closed form, when this is a decoupled loop whose
    /// slow block is an oscillating pair ([`Ring`]) or two real modes,
    /// positive in sampled time ([`Pair`]).
    pub(super) fn slow(&self) -> Option<Slow> {
        self.slow
    }

    /// The slow block's closed form (`slow`), or the other block's.
    pub(super) fn closed_form(&self, slow: bool) -> Option<Slow> {
        self.decoupled?;
        let (slow, at, other) = if (self.a.rate <= self.d.rate) == slow {
            (&self.a, 0, 2)
        } else {
            (&self.d, 2, 0)
        };
        let [z, w] = slow.nodes;
        // (both blocks are stable: `Loop::new`)
        if z.im == 0.0 {
            let sampled = self.time == Time::Sampled;
            // sampled: `μ = 1 + δ > 0`, so `μᵏ = e^{k ln μ}`
            if sampled && z.re.min(w.re) <= -1.0 {
                return None;
            }
            let (hi, lo) = (z.re.max(w.re), z.re.min(w.re));
            let pair = if sampled {
                let s0 = cx::ln_1p(hi);
                // μ₀/μ₁ = 1 + (δ₀ − δ₁)/(1 + δ₁), without cancellation
                let h = 0.5 * cx::ln_1p((hi - lo) / (1.0 + lo));
                let c = s0 - h;
                // sinh h/h (its differences of `expm1` do not cancel)
                let shc = if h == 0.0 {
                    1.0
                } else {
                    0.5 * (cx::exp_m1(h) - cx::exp_m1(-h)) / h
                };
                Pair {
                    at,
                    other,
                    s0,
                    c,
                    h,
                    k1_scale: exp(-c) / shc,
                    sampled,
                }
            } else {
                let h = 0.5 * (hi - lo);
                Pair {
                    at,
                    other,
                    s0: hi,
                    c: hi - h,
                    h,
                    k1_scale: 1.0,
                    sampled,
                }
            };
            let fine = [pair.s0, pair.c, pair.h, pair.k1_scale]
                .iter()
                .all(|v| v.is_finite());
            return (fine && pair.s0 < 0.0).then_some(Slow::Pair(pair));
        }
        // the node with positive imaginary part
        let z = C::new(z.re, z.im.abs());
        let (sigma, omega, delta) = match self.time {
            Time::Continuous => (z.re, z.im, None),
            Time::Sampled => {
                let (log_r, arg) = z.log1p();
                (log_r, arg, Some(z))
            }
        };
        Some(Slow::Ring(Ring {
            at,
            other,
            sigma,
            omega,
            psi: cx::atan2(sigma, omega),
            im: z.im,
            delta,
        }))
    }

    /// What `m` may add from `t` on (`tails` the envelopes there): the
    /// envelopes' bounds, or, when they are looser, those of [`Slow`]: the
    /// slow block's part in closed form plus the other block's part, in
    /// closed form too where that block has one and it is tighter, or by
    /// its envelopes (the closed form only where those exceed `worth`,
    /// `(sup, ∫)`, so that a walk that has followed that part until it died
    /// out does not pay for it); the coefficients' rounding by the
    /// envelopes. Without `with_l1` the parts' integrals are not summed
    /// (`l1` is then the envelopes'; `loose` is what the least of the two
    /// would have, either way).
    pub(super) fn rest(
        &self,
        m: &Modal,
        t: f64,
        tails: &[(f64, f64); 8],
        (with_l1, worth): (bool, (f64, f64)),
    ) -> Rest {
        let plain = Loop::plain_rest(m, tails);
        let Some(slow) = self.slow() else {
            return plain;
        };
        let o = slow.other();
        let ka = |o: usize| m.rounding_part(o, tails);
        let (mut fast_sup, mut fast_l1) = m.part(o, tails);
        let worth_sup = worth.0;
        let worth = fast_sup > worth.0 || (with_l1 && fast_l1 > worth.1);
        let wave = slow.wave(m);
        let s_sup = slow.sup_from(wave, t);
        // two rings' peak together, beats and all ([`beat::amplitude_peak`])
        let mut joint = f64::INFINITY;
        if let (Some(other), true) = (self.other, worth) {
            let w = other.wave(m);
            let (e, (ka_sup, ka_l1)) = (other.err(w, t), ka(o));
            let (sup, l1) = other.bounds_from(w, t, with_l1);
            let (sup, l1) = (sup + e + ka_sup, l1 + e * other.decay_sum() + ka_l1);
            if sup.is_finite() {
                fast_sup = fast_sup.min(sup);
            }
            if l1.is_finite() {
                fast_l1 = fast_l1.min(l1);
            }
            // (where the peak may matter: `worth.0` is half the walk's)
            if let (Slow::Ring(rs), Slow::Ring(ro)) = (slow, other) {
                if s_sup + fast_sup > 2.0 * worth_sup {
                    joint = rs.joint_peak(&ro, (wave, w), t) + e + ka_sup;
                }
            }
        }
        let s_l1 = if with_l1 {
            slow.l1_from(wave, t)
        } else {
            f64::INFINITY
        };
        let err = slow.err(wave, t);
        let (ka_sup, ka_l1) = ka(2 - o);
        let (err, err_l1) = (err + ka_sup, err * slow.decay_sum() + ka_l1);
        let split = Rest {
            sup: (s_sup + fast_sup).min(joint) + err,
            l1: s_l1 + fast_l1 + err_l1,
            loose: 2.0 * fast_l1 + 2.0 * err_l1,
            loose_sup: fast_sup + 2.0 * err,
            fast: (fast_sup, fast_l1),
            wave: Some(wave),
        };
        if !(split.sup.is_finite() && split.loose.is_finite() && (split.l1.is_finite() || !with_l1))
        {
            return plain;
        }
        // the least of two upper bounds lies above the truth by at most
        // what either does
        Rest {
            sup: plain.sup.min(split.sup),
            l1: plain.l1.min(split.l1),
            loose: plain.loose.min(split.loose),
            loose_sup: plain.loose_sup.min(split.loose_sup),
            ..split
        }
    }

    /// A loop that is not decoupled, both blocks ringing: the frame for the
    /// rest past a walk that ends before the ringing has died out
    /// ([`Beat`]).
    pub(super) fn beat(&self) -> Option<Beat> {
        let sampled = self.time == Time::Sampled;
        let coupled = self.decoupled.is_none();
        coupled.then(|| Beat::new(self.a.nodes[0], self.d.nodes[0], sampled))?
    }
}

/// Most dwell windows of a [`Ring`] (or of a [`Pair`] before its last
/// extremum) summed one by one: the rest past them is below 1e-9 of the
/// first for a ring that loses 8 % a window (a slow observer against
/// windows of 300 samples), so the walk may end without following it for
/// 20 of its time constants. More would cost more in closed-form peaks
/// than they save in walking (measured on `cert_cost -- scan`: 64 windows
/// gave a 90th percentile of 53 µs, 256 of 50 µs, 1024 of 65 µs).
pub(super) const RING_WINDOWS: u32 = 256;

/// A signal's part on the slow block in closed form: [`Ring`] `(R, φ)`,
/// [`Pair`] `(k₀, K)`.
pub(super) type Wave = (f64, f64);

/// The slow block of a decoupled loop, whose part of a signal has norms in
/// closed form from any time on: the walk may end once the other block's
/// part has died out, however long the slow part lasts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Slow {
    Ring(Ring),
    Pair(Pair),
}

impl Slow {
    /// The other block's first function.
    pub(super) fn other(&self) -> usize {
        match self {
            Slow::Ring(r) => r.other,
            Slow::Pair(p) => p.other,
        }
    }

    pub(super) fn wave(&self, m: &Modal) -> Wave {
        match self {
            Slow::Ring(r) => r.wave(m),
            Slow::Pair(p) => p.wave(m),
        }
    }

    /// `∫_t^∞` (sampled: `Σ_{k≥t}`) of the slowest mode's `e^{s(x−t)}`,
    /// the scale of the closed forms' rounding.
    fn decay_sum(&self) -> f64 {
        match self {
            Slow::Ring(r) => r.decay_sum(),
            Slow::Pair(p) => p.decay_sum(),
        }
    }

    /// The closed forms' rounding at `t`.
    pub(super) fn err(&self, w: Wave, t: f64) -> f64 {
        match self {
            Slow::Ring(r) => r.err(w, t),
            Slow::Pair(p) => p.err(w, t),
        }
    }

    fn sup_from(&self, w: Wave, t: f64) -> f64 {
        self.sup_between(w, t, f64::INFINITY)
    }

    /// The slow part's peak over `[t, end]` (sampled: the samples there).
    pub(super) fn sup_between(&self, w: Wave, t: f64, end: f64) -> f64 {
        match self {
            Slow::Ring(r) => r.sup_between(w, t, end),
            Slow::Pair(p) => p.sup_between(w, t, end),
        }
    }

    /// `∫_t^∞ |f|` (sampled: `Σ_{k≥t} |f_k|`) of the slow part.
    fn l1_from(&self, w: Wave, t: f64) -> f64 {
        match self {
            Slow::Ring(r) => r.l1_from(w, t),
            Slow::Pair(p) => p.l1_from(w, t),
        }
    }

    /// The dwell windows from `x0` on, as [`Ring::windows`], with what the
    /// coefficients' rounding `ka` ([`Slow::rounding`]) may add.
    pub(super) fn windows(&self, w: Wave, x0: f64, tau: f64, ka: Wave) -> f64 {
        match self {
            Slow::Ring(r) => r.windows(w, x0, tau, ka.0),
            Slow::Pair(p) => p.windows(w, x0, tau) + p.windows_rest(ka, x0, tau),
        }
    }

    /// The part's coefficients' rounding bounds as a wave whose magnitude
    /// bounds what they may add: the block functions are at most `e^{σx}`
    /// in magnitude (a ring's second function `e^{σx}/Im λ`), and two real
    /// modes' are positive.
    pub(super) fn rounding(&self, m: &Modal) -> Wave {
        match self {
            Slow::Ring(r) => (m.ka[r.at] + m.ka[r.at + 1] / r.im, 0.0),
            Slow::Pair(p) => (m.ka[p.at], m.ka[p.at + 1] * p.k1_scale),
        }
    }

    /// Bounds on the part's peak and integral (sampled: sum) from `t` on
    /// for the other block, whose part the walk has followed until its
    /// envelopes are small: a ring's peak by its amplitude `R e^{σt}`, its
    /// integral (only with `with_l1`) in closed form; two real modes' in
    /// closed form.
    fn bounds_from(&self, w: Wave, t: f64, with_l1: bool) -> (f64, f64) {
        match self {
            Slow::Ring(r) => {
                let amplitude = w.0 * exp(r.sigma * t);
                let l1 = if with_l1 {
                    r.l1_from(w, t)
                } else {
                    f64::INFINITY
                };
                (amplitude, l1)
            }
            Slow::Pair(p) => (
                p.sup_between(w, t, f64::INFINITY),
                if with_l1 {
                    p.l1_from(w, t)
                } else {
                    f64::INFINITY
                },
            ),
        }
    }

    /// A bound on [`Slow::windows`] from `x` on by each window's envelope
    /// at its start (a geometric sum), the rounding `ka` included: for the
    /// other block, whose part the walk has followed until its envelopes
    /// are small.
    pub(super) fn envelope_windows(&self, w: Wave, x: f64, tau: f64, ka: Wave) -> f64 {
        match self {
            Slow::Ring(r) => r.windows_rest((w.0 + ka.0, 0.0), x, tau),
            Slow::Pair(p) => p.windows_rest((w.0.abs() + ka.0, w.1.abs() + ka.1), x, tau),
        }
    }

    /// How far [`Slow::windows`] from `x0` on may lie above the truth,
    /// besides the rounding: the part bounded rather than summed.
    pub(super) fn windows_slack(&self, w: Wave, x0: f64, tau: f64) -> f64 {
        let last = x0 + f64::from(RING_WINDOWS) * tau;
        match self {
            Slow::Ring(r) => r.windows_rest(w, last, tau),
            Slow::Pair(p) if p.settled(w) <= last => 0.0,
            Slow::Pair(p) => p.windows_rest(w, last, tau),
        }
    }
}
