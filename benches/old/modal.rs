#![allow(dead_code, missing_docs, clippy::all)]
// Signals of the closed loop of eq. 22 in modal form, and their norms.
//
// `Φ = [[A₁, A₂], [0, A₃]]` is block upper triangular with 2×2 blocks. With
// `X` solving `A₁X − XA₃ = −A₂`, `e^{Φt} = T diag(e^{A₁t}, e^{A₃t}) T⁻¹`
// for `T = [[I, X], [0, I]]`, so every signal `c·e^{Φt}s₀` is a sum of a
// controller part `w_cᵀ e^{A₁t} v_c` and an observer part `w_oᵀ e^{A₃t} v_o`.
// Each 2×2 exponential is `e^{At} = φ₀(t) I + φ₁(t) N` with `N = A − μI`,
// `μ = tr A/2`, and `φ₀, φ₁` evaluated in whichever of three closed forms
// (complex pair, close real pair, well separated real pair) is accurate and
// cannot overflow. A signal is then four numbers, its derivative (`c Φ`)
// and its antiderivative (`c Φ⁻¹`, vanishing at infinity) four more each.
//
// Norms are computed on a time grid that is geometric (12 points per
// decade, from well below the fastest time constant to 50 slowest time
// constants) and, for oscillating modes, fine enough to resolve the
// oscillation. On it the sign changes of the signal and of its derivative
// are located and refined; `∫|h|` is then a sum of exact differences of the
// antiderivative between consecutive zeros, and `sup|h|` a maximum over the
// endpoints and the critical points, so neither carries quadrature error.
// What lies past the grid is bounded by an explicit exponential envelope and
// added, so every norm is an upper bound.

use nalgebra::{convert, Matrix2, Matrix4, RealField, RowVector2, RowVector4, Vector2, Vector4};

use super::math::{eigenvalues, Eigen2};

/// `e^{At}` of a 2×2 matrix in the form `φ₀(t) I + φ₁(t) N`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Block<T> {
    mu: T,
    q: T,
    /// `√|q|`
    r: T,
    /// real parts of the eigenvalues, slower (larger) first
    slow: T,
    fast: T,
    n: Matrix2<T>,
}

impl<T: RealField + Copy> Block<T> {
    pub(crate) fn new(a: &Matrix2<T>) -> Self {
        let half: T = convert(0.5);
        let mu = a.trace() * half;
        let q = mu * mu - a.determinant();
        let (slow, fast) = match eigenvalues(a) {
            Eigen2::Real(x, y) => (x.max(y), x.min(y)),
            Eigen2::Complex(re, _) => (re, re),
        };
        Self {
            mu,
            q,
            r: q.abs().sqrt(),
            slow,
            fast,
            n: a - Matrix2::identity() * mu,
        }
    }

    /// Largest real part of the eigenvalues (negative when stable).
    pub(crate) fn slow(&self) -> T {
        self.slow
    }

    /// Imaginary part of a complex pair, zero for real eigenvalues.
    pub(crate) fn omega(&self) -> T {
        if self.q < T::zero() {
            self.r
        } else {
            T::zero()
        }
    }

    /// Eigenvalues as `(re, im)` pairs.
    pub(crate) fn eigenvalues(&self) -> [(T, T); 2] {
        let w = self.omega();
        if w > T::zero() {
            [(self.mu, w), (self.mu, -w)]
        } else {
            [(self.slow, T::zero()), (self.fast, T::zero())]
        }
    }

    /// `(φ₀(t), φ₁(t))`.
    fn basis(&self, t: T) -> (T, T) {
        let one = T::one();
        let two = one + one;
        let half: T = convert(0.5);
        // below e^{4 ln ε} a mode is gone: zero it, sparing the work and the
        // subnormal arithmetic a long horizon would otherwise meet
        let gone = convert::<f64, T>(4.0) * T::default_epsilon().ln();
        let decay = |x: T| if x < gone { T::zero() } else { x.exp() };
        if self.slow * t < gone {
            return (T::zero(), T::zero());
        }
        if self.q < T::zero() {
            let e = decay(self.mu * t);
            let (sin, cos) = (self.r * t).sin_cos();
            return (e * cos, e * sin / self.r);
        }
        let rt = self.r * t;
        if rt <= one {
            // cosh and sinh from one exp_m1, without cancellation
            let e = decay(self.mu * t);
            let m = rt.exp_m1();
            let cosh = one + m * m / (two * (m + one));
            let s = if self.r > T::zero() {
                m * (m + two) / (two * (m + one) * self.r)
            } else {
                t
            };
            (e * cosh, e * s)
        } else {
            let es = decay(self.slow * t);
            let ef = decay(self.fast * t);
            (
                (es + ef) * half,
                es * (-(-two * rt).exp_m1()) / (two * self.r),
            )
        }
    }

    /// `e^{A(t+τ)}` from `e^{At}` and `e^{Aτ}` in basis form (`N² = qI`).
    fn compose(&self, a: (T, T), b: (T, T)) -> (T, T) {
        (a.0 * b.0 + self.q * a.1 * b.1, a.0 * b.1 + a.1 * b.0)
    }

    /// Bounds `(|φ₀|, |φ₁|)` for all times from `t` on, and their integrals
    /// from `t` to infinity: `|φ₀| ≤ e^{σt}`, `|φ₁| ≤ e^{σt} min(t, 1/sep)`.
    fn envelope(&self, t: T) -> ([T; 2], [T; 2]) {
        let two: T = convert(2.0);
        let sigma = self.slow;
        let e = (sigma * t).exp();
        let a = -sigma; // > 0 for a stable block
        let sep = if self.q < T::zero() {
            self.r
        } else {
            two * self.r
        };
        let by_t = e * (t / a + T::one() / (a * a));
        let (m, int1) = if sep > T::zero() {
            let inv = T::one() / sep;
            (t.min(inv), by_t.min(e * inv / a))
        } else {
            (t, by_t)
        };
        ([e, e * m], [e / a, int1])
    }
}

/// A signal `f(t) = Σ kᵢ·basisᵢ(t)` over the four basis functions
/// `[φ₀ᶜ, φ₁ᶜ, φ₀ᵒ, φ₁ᵒ]` of the controller and observer blocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Modal<T> {
    k: [T; 4],
}

impl<T: RealField + Copy> Modal<T> {
    fn at(&self, b: &[T; 4]) -> T {
        self.k[0] * b[0] + self.k[1] * b[1] + self.k[2] * b[2] + self.k[3] * b[3]
    }
}

/// A signal with its first two derivatives and its antiderivative (zero at
/// infinity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Signal<T> {
    f: Modal<T>,
    df: Modal<T>,
    ddf: Modal<T>,
    int: Modal<T>,
}

/// The closed loop's two blocks and the decoupling `X`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Loop<T> {
    ctrl: Block<T>,
    obs: Block<T>,
    x: Matrix2<T>,
    phi: Matrix4<T>,
    phi_inv: Matrix4<T>,
}

impl<T: RealField + Copy> Loop<T> {
    /// `None` when `Φ` is singular or the blocks share an eigenvalue so
    /// exactly that the decoupling does not exist (the caller perturbs).
    pub(crate) fn new(a1: &Matrix2<T>, a2: &Matrix2<T>, a3: &Matrix2<T>) -> Option<Self> {
        let x = sylvester(a1, a3, &(-a2))?;
        let phi = upper_block(a1, a2, a3);
        // block inverse: [[A₁⁻¹, −A₁⁻¹A₂A₃⁻¹], [0, A₃⁻¹]]
        let i1 = a1.try_inverse()?;
        let i3 = a3.try_inverse()?;
        let mut phi_inv = Matrix4::zeros();
        phi_inv.fixed_view_mut::<2, 2>(0, 0).copy_from(&i1);
        phi_inv
            .fixed_view_mut::<2, 2>(0, 2)
            .copy_from(&(-(i1 * a2 * i3)));
        phi_inv.fixed_view_mut::<2, 2>(2, 2).copy_from(&i3);
        let all = x.iter().chain(phi_inv.iter());
        if !all.into_iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(Self {
            ctrl: Block::new(a1),
            obs: Block::new(a3),
            x,
            phi,
            phi_inv,
        })
    }

    fn basis(&self, t: T) -> [T; 4] {
        let (c0, c1) = self.ctrl.basis(t);
        let (o0, o1) = self.obs.basis(t);
        [c0, c1, o0, o1]
    }

    fn modal(&self, c: &RowVector4<T>, s0: &Vector4<T>) -> Modal<T> {
        let c1 = RowVector2::new(c[0], c[1]);
        let c2 = RowVector2::new(c[2], c[3]);
        let z0 = Vector2::new(s0[0], s0[1]);
        let x0 = Vector2::new(s0[2], s0[3]);
        let vc = z0 - self.x * x0;
        let wo = c1 * self.x + c2;
        Modal {
            k: [
                (c1 * vc)[0],
                (c1 * self.ctrl.n * vc)[0],
                (wo * x0)[0],
                (wo * self.obs.n * x0)[0],
            ],
        }
    }

    /// `c·e^{Φt}s₀` with its derivative and antiderivative.
    pub(crate) fn signal(&self, c: &RowVector4<T>, s0: &Vector4<T>) -> Signal<T> {
        let dc = c * self.phi;
        Signal {
            f: self.modal(c, s0),
            df: self.modal(&dc, s0),
            ddf: self.modal(&(dc * self.phi), s0),
            int: self.modal(&(c * self.phi_inv), s0),
        }
    }

    /// Bound on `|f|` for all times from `t` on, and on `∫ₜ^∞ |f|`.
    fn envelope(&self, m: &Modal<T>, t: T) -> (T, T) {
        let (cv, ci) = self.ctrl.envelope(t);
        let (ov, oi) = self.obs.envelope(t);
        let k = m.k.map(|v| v.abs());
        (
            k[0] * cv[0] + k[1] * cv[1] + k[2] * ov[0] + k[3] * ov[1],
            k[0] * ci[0] + k[1] * ci[1] + k[2] * oi[0] + k[3] * oi[1],
        )
    }
}

/// `[[a, b], [0, c]]` from 2×2 blocks.
pub(crate) fn upper_block<T: RealField + Copy>(
    a: &Matrix2<T>,
    b: &Matrix2<T>,
    c: &Matrix2<T>,
) -> Matrix4<T> {
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<2, 2>(0, 0).copy_from(a);
    m.fixed_view_mut::<2, 2>(0, 2).copy_from(b);
    m.fixed_view_mut::<2, 2>(2, 2).copy_from(c);
    m
}

/// Solves `A X − X B = C` for 2×2 matrices (the 4×4 Kronecker system).
fn sylvester<T: RealField + Copy>(
    a: &Matrix2<T>,
    b: &Matrix2<T>,
    c: &Matrix2<T>,
) -> Option<Matrix2<T>> {
    // vec(AX − XB) = (I⊗A − Bᵀ⊗I) vec(X), column-major vec
    let mut k = Matrix4::zeros();
    for j in 0..2 {
        for i in 0..2 {
            let row = 2 * j + i;
            for col_j in 0..2 {
                for col_i in 0..2 {
                    let col = 2 * col_j + col_i;
                    let mut v = T::zero();
                    if col_j == j {
                        v += a[(i, col_i)];
                    }
                    if col_i == i {
                        v -= b[(col_j, j)];
                    }
                    k[(row, col)] = v;
                }
            }
        }
    }
    let rhs = Vector4::new(c[(0, 0)], c[(1, 0)], c[(0, 1)], c[(1, 1)]);
    let v = k.lu().solve(&rhs)?;
    Some(Matrix2::new(v[0], v[2], v[1], v[3]))
}

/// The three norms the certificates need, all upper bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Norms<T> {
    /// `∫₀^∞ |f|`
    pub(crate) l1: T,
    /// `sup_{t≥0} |f|`
    pub(crate) sup: T,
    /// `Σₖ sup over [kτ, (k+1)τ) of |f|`, for the dwell time `τ` given
    /// (zero when none was).
    pub(crate) windows: T,
}

/// Most dwell windows evaluated one by one; the rest is bounded by
/// `∫|f|/τ + ∫|f'|` over them.
const MAX_WINDOWS: u32 = 4096;

/// Most grid points per evaluation (a lightly damped loop needs many).
const MAX_POINTS: u32 = 1 << 20;

/// Streaming state of one signal along the grid.
struct Track<T> {
    f: T,
    df: T,
    /// antiderivative at the start of the current zero-free segment
    seg_int: T,
    /// value at the start of the current monotone segment
    seg_f: T,
    l1: T,
    tv: T,
    sup: T,
    /// critical point found in the current grid interval: `(t, |f|)`
    pending: Option<(T, T)>,
    window_max: T,
    windows: T,
    /// `l1` and `tv` when window-by-window accounting stopped
    l1_mark: T,
    tv_mark: T,
}

impl<T: RealField + Copy> Track<T> {
    fn split(&mut self, s: &Signal<T>, b: &[T; 4]) {
        let int = s.int.at(b);
        let f = s.f.at(b);
        self.l1 += (int - self.seg_int).abs();
        self.seg_int = int;
        self.tv += (f - self.seg_f).abs();
        self.seg_f = f;
        self.l1_mark = self.l1;
        self.tv_mark = self.tv;
    }
}

/// Norms of `signals`; with `dwell = Some((τ, n))` the first `n` signals
/// also get their dwell-window sums.
pub(crate) fn norms<T: RealField + Copy, const K: usize>(
    lp: &Loop<T>,
    signals: &[Signal<T>; K],
    dwell: Option<(T, usize)>,
) -> [Norms<T>; K] {
    let windowed = dwell.map_or(0, |(_, n)| n.min(K));
    let dwell = dwell.map(|(tau, _)| tau);
    let zero = T::zero();
    let b0 = lp.basis(zero);
    let mut tracks: [Track<T>; K] = core::array::from_fn(|i| {
        let s = &signals[i];
        let f = s.f.at(&b0);
        Track {
            f,
            df: s.df.at(&b0),
            seg_int: s.int.at(&b0),
            seg_f: f,
            l1: zero,
            tv: zero,
            sup: f.abs(),
            pending: None,
            window_max: f.abs(),
            windows: zero,
            l1_mark: zero,
            tv_mark: zero,
        }
    });

    // time scales
    let rates = [lp.ctrl.slow, lp.ctrl.fast, lp.obs.slow, lp.obs.fast].map(|v| -v);
    let slowest = rates.iter().copied().fold(rates[0], T::min);
    let fastest = rates.iter().copied().fold(rates[0], T::max);
    let omega = lp.ctrl.omega().max(lp.obs.omega());
    let mut t_end: T = convert::<f64, T>(50.0) / slowest;
    let first: T = convert::<f64, T>(0.02) / fastest.max(omega);
    // 10^(1/12): twelve points per decade
    let ratio: T = convert(1.211_527_658_628_588_4);
    let pi: T = convert(core::f64::consts::PI);
    // oscillating blocks: at most π/4 rad of phase per step while they last
    let osc = |b: &Block<T>, t: T| {
        let w = b.omega();
        if w > zero && t < convert::<f64, T>(50.0) / (-b.slow) {
            Some(pi / (convert::<f64, T>(4.0) * w))
        } else {
            None
        }
    };
    // dwell windows [kτ, (k+1)τ): boundaries stepped by e^{Aτ}
    let window = dwell.map(|tau| (tau, lp.ctrl.basis(tau), lp.obs.basis(tau)));
    let mut next_k: u32 = 1;
    let mut windows_open = dwell.is_some();

    let mut t = zero;
    let mut points: u32 = 0;
    while t < t_end {
        // a nearly undamped oscillation would take forever to sweep: stop,
        // and let the envelope bound what is left
        points += 1;
        if points > MAX_POINTS {
            t_end = t;
            break;
        }
        let mut next = if t == zero { first } else { t * ratio };
        for b in [&lp.ctrl, &lp.obs] {
            if let Some(step) = osc(b, t) {
                next = next.min(t + step);
            }
        }
        next = next.min(t_end);
        let b1 = lp.basis(next);
        for (track, s) in tracks.iter_mut().zip(signals.iter()) {
            advance(lp, track, s, t, next, &b1);
        }
        if let (true, Some((tau, ct, ot))) = (windows_open, window) {
            let mut bb: Option<[T; 4]> = None;
            loop {
                let tb = tau * convert::<f64, T>(f64::from(next_k));
                if tb > next {
                    break;
                }
                let basis = match bb {
                    None => lp.basis(tb),
                    Some(p) => {
                        let c = lp.ctrl.compose((p[0], p[1]), ct);
                        let o = lp.obs.compose((p[2], p[3]), ot);
                        [c.0, c.1, o.0, o.1]
                    }
                };
                bb = Some(basis);
                for (track, s) in tracks.iter_mut().zip(signals.iter()).take(windowed) {
                    if let Some((tc, fc)) = track.pending {
                        if tc < tb {
                            track.window_max = track.window_max.max(fc);
                            track.pending = None;
                        }
                    }
                    let v = s.f.at(&basis).abs();
                    track.windows += track.window_max.max(v);
                    track.window_max = v;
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
        for track in tracks.iter_mut() {
            if let Some((_, fc)) = track.pending.take() {
                track.window_max = track.window_max.max(fc);
            }
            track.window_max = track.window_max.max(track.f.abs());
        }
        t = next;
    }

    let b_end = lp.basis(t_end);
    core::array::from_fn(|i| {
        let track = &tracks[i];
        let s = &signals[i];
        let (env_f, tail_f) = lp.envelope(&s.f, t_end);
        let (_, tail_df) = lp.envelope(&s.df, t_end);
        let l1 = track.l1 + (s.int.at(&b_end) - track.seg_int).abs() + tail_f;
        let tv = track.tv + (track.f - track.seg_f).abs() + tail_df;
        // windows not evaluated one by one are bounded by the mean of |f|
        // over them plus the oscillation of f: Σ ≤ ∫|f|/τ + ∫|f'|
        let windows = match dwell {
            _ if i >= windowed => zero,
            Some(tau) if windows_open => track.windows + track.window_max + tail_f / tau + tail_df,
            Some(tau) => track.windows + (l1 - track.l1_mark) / tau + (tv - track.tv_mark),
            None => zero,
        };
        Norms {
            l1,
            sup: track.sup.max(env_f),
            windows,
        }
    })
}

/// Processes the grid interval `(t0, t1]` for one signal: zeros, critical
/// points, running maximum.
fn advance<T: RealField + Copy>(
    lp: &Loop<T>,
    track: &mut Track<T>,
    s: &Signal<T>,
    t0: T,
    t1: T,
    b1: &[T; 4],
) {
    let f1 = s.f.at(b1);
    let df1 = s.df.at(b1);
    let zero = T::zero();
    let mut left = (t0, track.f);
    // a critical point inside: record it, and look for zeros on each side
    if (track.df < zero) != (df1 < zero) && track.df != zero {
        let (c, bc) = root(lp, &s.df, &s.ddf, t0, t1, track.df);
        let fc = s.f.at(&bc);
        zero_between(lp, track, s, left, (c, fc));
        track.sup = track.sup.max(fc.abs());
        track.pending = Some((c, fc.abs()));
        track.tv += (fc - track.seg_f).abs();
        track.seg_f = fc;
        left = (c, fc);
    }
    zero_between(lp, track, s, left, (t1, f1));
    track.f = f1;
    track.df = df1;
    track.sup = track.sup.max(f1.abs());
}

/// If `f` changes sign between `a` and `b`, closes the zero-free segment at
/// the zero.
fn zero_between<T: RealField + Copy>(
    lp: &Loop<T>,
    track: &mut Track<T>,
    s: &Signal<T>,
    a: (T, T),
    b: (T, T),
) {
    let zero = T::zero();
    if a.1 != zero && (a.1 < zero) != (b.1 < zero) {
        let (_, bz) = root(lp, &s.f, &s.df, a.0, b.0, a.1);
        let int = s.int.at(&bz);
        track.l1 += (int - track.seg_int).abs();
        track.seg_int = int;
    }
}

/// A root of `m` in `[a, b]` (`a < b`) where `m(a) = fa` and `m(b)` have
/// opposite signs, with the basis at the root: Newton's method on the
/// derivative `dm`, kept inside the shrinking bracket (bisection whenever a
/// step would leave it). The tolerance is `√ε` relative: a misplaced zero or
/// extremum changes the norms only in second order.
fn root<T: RealField + Copy>(
    lp: &Loop<T>,
    m: &Modal<T>,
    dm: &Modal<T>,
    a: T,
    b: T,
    fa: T,
) -> (T, [T; 4]) {
    let half: T = convert(0.5);
    let tol = T::default_epsilon().sqrt() * b;
    let (mut lo, mut hi) = (a, b);
    let neg_at_lo = fa < T::zero();
    // start from the secant point of the bracket
    let bb = lp.basis(b);
    let fb = m.at(&bb);
    let mut x = b - fb * (b - a) / (fb - fa);
    if !(x > lo && x < hi) {
        x = (lo + hi) * half;
    }
    let mut bx = lp.basis(x);
    for _ in 0..100 {
        let f = m.at(&bx);
        if f == T::zero() {
            break;
        }
        if (f < T::zero()) == neg_at_lo {
            lo = x;
        } else {
            hi = x;
        }
        let d = dm.at(&bx);
        let newton = x - f / d;
        let next = if d != T::zero() && newton > lo && newton < hi {
            newton
        } else {
            (lo + hi) * half
        };
        let converged = (next - x).abs() <= tol || hi - lo <= tol;
        x = next;
        bx = lp.basis(x);
        if converged {
            break;
        }
    }
    (x, bx)
}
