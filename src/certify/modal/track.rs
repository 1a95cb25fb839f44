//! One signal's state along a walk ([`Track`]): its running peak,
//! integral, variation and dwell windows, and how they are closed into
//! [`Norms`] with the rest past the walk. The continuous and the sampled
//! walks share it.

use super::signal::{Jets, Loop, Signal, Time};
use super::walk::{Norms, NEGLIGIBLE};

/// Streaming state of one signal along the grid.
pub(super) struct Track {
    pub(super) f: f64,
    pub(super) df: f64,
    /// the second derivative (sampled: difference), for [`hidden_turn`]
    /// and the extremum tests
    ///
    /// [`hidden_turn`]: super::walk::hidden_turn
    pub(super) ddf: f64,
    /// bounds on the third and fourth derivatives' magnitudes from the
    /// last look on (continuous time, [`Track::bound_jets`])
    pub(super) k3: f64,
    pub(super) k4: f64,
    /// antiderivative at the start of the current zero-free segment
    pub(super) seg_int: f64,
    /// value at the start of the current monotone segment
    pub(super) seg_f: f64,
    pub(super) l1: f64,
    pub(super) tv: f64,
    pub(super) sup: f64,
    /// zero-free and monotone segments closed (for the rounding budget)
    pub(super) segments: f64,
    /// critical point found in the current grid interval: `(t, |f|)`
    pub(super) pending: Option<(f64, f64)>,
    /// evaluations spent locating zeros and extrema
    pub(super) work: u32,
    /// rounding bounds of the values of `f`, `f'`, `f''` and of the
    /// antiderivative (see `search::LOCATE`), and of the integrals of `|f|` and
    /// `|f'|`: those of the whole signal, kept when a fast block is muted
    pub(super) noise_f: f64,
    pub(super) noise_df: f64,
    pub(super) noise_ddf: f64,
    pub(super) noise_d3: f64,
    pub(super) noise_int: f64,
    noise_f1: f64,
    noise_df1: f64,
    /// what the muted block's part may add to the peak from the time it
    /// was muted on
    pub(super) sup_extra: f64,
    /// a peak-only signal whose envelope from here on is below its peak:
    /// nothing later can raise it, so it is no longer followed
    pub(super) retired: bool,
    pub(super) window_max: f64,
    pub(super) windows: f64,
    pub(super) windows_seen: f64,
    /// `l1` and `tv` when window-by-window accounting stopped
    l1_mark: f64,
    tv_mark: f64,
}

impl Track {
    pub(super) fn new(lp: &Loop, s: &Signal, b0: &[f64; 8]) -> Self {
        let f = s.f.at(b0);
        let (noise_f, noise_f1) = lp.rounding(&s.f);
        let (noise_df, noise_df1) = lp.rounding(&s.df);
        Self {
            noise_f,
            noise_df,
            noise_ddf: lp.rounding(&s.ddf).0,
            noise_d3: f64::INFINITY,
            noise_int: lp.rounding(&s.int).0,
            noise_f1,
            noise_df1,
            sup_extra: 0.0,
            f,
            df: s.df.at(b0),
            ddf: s.ddf.at(b0),
            k3: f64::INFINITY,
            k4: f64::INFINITY,
            seg_int: s.int.at(b0),
            seg_f: f,
            l1: 0.0,
            tv: 0.0,
            sup: f.abs(),
            segments: 0.0,
            pending: None,
            work: 0,
            retired: false,
            window_max: f.abs(),
            windows: 0.0,
            windows_seen: 0.0,
            l1_mark: 0.0,
            tv_mark: 0.0,
        }
    }

    /// Bounds on `|f'''|` and `|f''''|` from the time of `sup` (the
    /// functions' envelopes there) on; infinite where they overflow, which
    /// turns the one-evaluation certificates of `search::root` off.
    pub(super) fn bound_jets(&mut self, j: &Jets, sup: &[f64; 8]) {
        let finite = |v: f64| if v.is_finite() { v } else { f64::INFINITY };
        self.k3 = finite(j.d3.size(sup));
        self.k4 = finite(j.d4.size(sup));
    }

    /// Whether the extremum between the grid points `t0` (this track's
    /// last point, second derivative `ddf0` there) and `t1` (value,
    /// derivative and second derivative there; sampled: forward
    /// differences) stays below the peak found.
    /// With `f'` monotone between them (`f''` of the extremum's sign at
    /// both ends, as at an extremum the grid resolves) `f` lies within the
    /// tangents at the ends (sampled: the lines of the end differences),
    /// whose crossing bounds the extremum.
    pub(super) fn below_peak(
        &self,
        (t0, t1): (f64, f64),
        ddf0: f64,
        (f1, df1, ddf1): (f64, f64, f64),
    ) -> bool {
        let (f0, df0) = (self.f, self.df);
        let x = (f1 - f0 + df0 * t0 - df1 * t1) / (df0 - df1);
        let peak = f0 + df0 * (x - t0);
        let curved = (ddf0 < 0.0) == (df0 > 0.0) && (ddf1 < 0.0) == (df0 > 0.0);
        curved && x >= t0 && x <= t1 && peak.abs() + self.noise_f <= 0.999 * self.sup
    }

    /// Closes the window that ends at the boundary `at` (basis `b`): its
    /// peak is the larger of what it held and the boundary's value, which
    /// opens the next window (an extremum found at or before `at` counts
    /// in the window closed).
    pub(super) fn close_window(&mut self, s: &Signal, at: f64, b: &[f64; 8]) {
        if let Some((tc, fc)) = self.pending {
            if tc <= at {
                self.window_max = self.window_max.max(fc);
                self.pending = None;
            }
        }
        let v = s.f.at(b).abs();
        self.windows += self.window_max.max(v);
        self.windows_seen += 1.0;
        self.window_max = v;
    }

    /// Ends a grid step: the window under way holds the step's extremum and
    /// its end value.
    pub(super) fn end_step(&mut self) {
        if let Some((_, fc)) = self.pending.take() {
            self.window_max = self.window_max.max(fc);
        }
        self.window_max = self.window_max.max(self.f.abs());
    }

    pub(super) fn split(&mut self, s: &Signal, b: &[f64; 8]) {
        let int = s.int.at(b);
        let f = s.f.at(b);
        self.l1 += (int - self.seg_int).abs();
        self.seg_int = int;
        self.tv += (f - self.seg_f).abs();
        self.seg_f = f;
        self.segments += 2.0;
        self.l1_mark = self.l1;
        self.tv_mark = self.tv;
    }

    /// Adds the rounding budgets, the rest past `t_end` and the windows not
    /// evaluated one by one (`windows_open`: from the window that starts
    /// at `next_window` on).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn finish(
        &self,
        lp: &Loop,
        s: &Signal,
        (t_end, b_end): (f64, &[f64; 8]),
        tails: &[(f64, f64); 8],
        dwell: Option<f64>,
        windowed: bool,
        (windows_open, next_window): (bool, f64),
    ) -> Norms {
        let last_int = s.int.at(b_end);
        let (r_f, r_f1, r_df1, r_int) =
            (self.noise_f, self.noise_f1, self.noise_df1, self.noise_int);
        // retired (peak only, no windows): what lies past the retirement was
        // below the peak found by then
        if self.retired {
            return Norms {
                l1: f64::INFINITY,
                sup: self.sup + self.sup_extra + r_f,
                windows: 0.0,
            };
        }
        // a peak needs no integral, nor a signal without windows its
        // derivative's; the other block's part is in closed form only where
        // its envelopes are not negligible (the walk ended before it died
        // out; for the peak, where they may matter against the peak found)
        let worth = (0.5 * self.sup, NEGLIGIBLE * self.l1);
        let mut rf = lp.rest(&s.f, t_end, tails, (!s.peak_only, worth));
        // a beating loop's rest by the signal's jets at the end, likewise
        // only where the envelopes may matter
        let x0 = (next_window - t_end).max(0.0);
        let mut beat_windows = f64::INFINITY;
        let matters = rf.sup > self.sup || rf.l1 > worth.1;
        if let Some(beat) = lp.beat().filter(|_| matters) {
            let d3 = lp.jets(s).d3;
            let rows = [&s.f, &s.df, &s.ddf, &d3];
            let jets = rows.map(|m| m.at(b_end));
            let err = rows.map(|m| lp.rounding(m).0);
            let windows = dwell.filter(|_| windowed && windows_open);
            let at = (!s.peak_only, windows.map(|tau| (x0, tau)), self.sup);
            let (sup, l1, w) = beat.rest(jets, err, at);
            (rf.sup, rf.l1, beat_windows) = (rf.sup.min(sup), rf.l1.min(l1), w);
        }
        // the derivative's integral from here on bounds the variation, used
        // by windows no longer summed one by one, and by the open ones
        // unless the slow block's closed form sums them
        let closed_windows = windows_open && lp.slow().is_some() && rf.wave.is_some();
        let rd = if windowed {
            lp.rest(
                &s.df,
                t_end,
                tails,
                (!closed_windows, (f64::INFINITY, NEGLIGIBLE * self.tv)),
            )
        } else {
            Loop::plain_rest(&s.df, tails)
        };
        let (env_f, tail_f, tail_df) = (rf.sup, rf.l1, rd.l1);
        let segments = self.segments + 2.0;
        let l1_err = r_f1 + segments * 2.0 * r_int;
        let tv_err = r_df1 + segments * 2.0 * r_f;
        let l1 = self.l1 + (last_int - self.seg_int).abs() + tail_f + l1_err;
        let tv = self.tv + (self.f - self.seg_f).abs() + tail_df + tv_err;
        let windows = match dwell {
            _ if !windowed => 0.0,
            Some(tau) if windows_open => {
                // the window under way peaks before `t_end` or after; the
                // later ones: each at most its mean plus its variation, or
                // (a beating loop) as `Beat` sums them, or, once every
                // envelope falls, each at most its envelopes' peak at its
                // start: the first at `sup`, the others at most their mean
                // over the window before (a ringing or alternating part
                // varies far more than it peaks); for a slow block in
                // closed form, its windows plus the other block's
                let mut plain = (tail_f / tau + tail_df).min(beat_windows);
                if lp.envelopes_fall(t_end) {
                    plain = plain.min(rf.sup + Loop::plain_rest(&s.f, tails).l1 / tau);
                } else if let Some(falling) = lp.falling_tails(t_end) {
                    plain = plain.min(rf.sup + Loop::envelope(&s.f, &falling).1 / tau);
                }
                let (current, later) = match (lp.slow(), rf.wave) {
                    (Some(slow), Some(wave)) => {
                        let o = slow.other();
                        let (ka_sup, _) = s.f.rounding_part(2 - o, tails);
                        let (fast, err) = (rf.fast.0, slow.err(wave, t_end) + ka_sup);
                        let rest = slow.sup_between(wave, t_end, next_window) + fast + err;
                        // the other block's windows by its mean and variation,
                        // or in closed form
                        let mut fast_windows = rf.fast.1 / tau + rd.fast.1;
                        let worth = NEGLIGIBLE * (self.windows + self.window_max);
                        if let (Some(other), true) = (lp.other, fast_windows > worth) {
                            let (w, ka) = (other.wave(&s.f), other.rounding(&s.f));
                            let closed = other.envelope_windows(w, next_window, tau, ka);
                            fast_windows = fast_windows.min(closed);
                        }
                        let ka = slow.rounding(&s.f);
                        let later = slow.windows(wave, next_window, tau, ka) + fast_windows;
                        (env_f.min(rest), plain.min(later))
                    }
                    _ => (env_f, plain),
                };
                self.windows
                    + self.window_max.max(current)
                    + later
                    + (self.windows_seen + 2.0) * r_f
                    + l1_err / tau
                    + tv_err
            }
            Some(tau) => {
                self.windows
                    + (self.windows_seen + 1.0) * r_f
                    + (l1 - self.l1_mark) / tau
                    + (tv - self.tv_mark)
            }
            None => 0.0,
        };
        let sup = self.sup.max(env_f) + self.sup_extra + r_f;
        // windows of one sample (two samples each, `[w − 1, w]`): their sum
        // is also at most `Σ|hₖ| + |h₀|/2 + Σ|hₖ₊₁ − hₖ|/2`, as `max(a, b) =
        // (a + b)/2 + |a − b|/2`, the tighter where a response alternates
        let windows = match (lp.time, dwell) {
            (Time::Sampled, Some(tau)) if windowed && tau <= 1.0 => {
                windows.min(l1 + 0.5 * (sup + tv))
            }
            _ => windows,
        };
        Norms {
            l1: if s.peak_only { f64::INFINITY } else { l1 },
            sup,
            windows,
        }
    }
}
