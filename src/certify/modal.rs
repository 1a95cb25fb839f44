//! Signals of a block upper triangular 4×4 loop, `c·Mᵗ·s₀` in continuous
//! time (`M = e^Φ`) or at the samples (`M = Φ_d`), and their norms. Every
//! computation here is in f64, whatever the caller's float type.
//!
//! # The form of a signal
//! For `Φ = [[A, C], [0, D]]` with 2×2 blocks (eq. 22 is of this form, and
//! any real 4×4 matrix is, after an orthogonal change of basis), write each
//! block's power or exponential about the mean of its eigenvalues,
//! `f(A) = p₀ I + p₁ N_A`, `N_A = A − (tr A/2) I`, with `p₀ = (f(α₁) +
//! f(α₂))/2` and `p₁ = f[α₁, α₂]` the divided difference. The coupling block
//! of `f(Φ)` is the convolution `Σ_{a,b} N_Aᵃ C N_Dᵇ ψ_{ab}` with `ψ_{ab} =
//! p_a^A ∗ p_b^D`, and each `ψ` is a sum of divided differences of `f` at
//! two, three or all four eigenvalues (their Laplace or z-transforms are
//! `1/∏(s − λ)` over those nodes). So a signal is a fixed combination of
//! eight scalar functions of time, each a divided difference of `e^{λt}` or
//! `μᵏ`, which [`dd`] evaluates with no special case for poles that
//! coincide or nearly do: there is no modal decoupling to lose accuracy as
//! the controller's and the observer's poles approach each other.
//!
//! # Norms
//! Norms are taken on a time grid that is geometric (12 points per decade,
//! from well below the fastest time constant to 50 slowest ones) and fine
//! enough to resolve oscillating modes (π/4 of phase per step). Sign changes
//! of the signal and of its derivative are located between grid points
//! (each until what its misplacement could cost, bounded from its bracket,
//! is a tenth of the rounding); `∫|h|` (or `Σ|hₖ|`) is a sum of exact
//! differences of the antiderivative (or the tail sum) between consecutive
//! zeros, and the peak a maximum over grid points and extrema. What lies
//! past the grid is bounded by explicit envelopes `K tⁿ e^{−at}/n!` (or
//! `K C(k, n) ρ^{k−n}`) of each of the eight functions, and added. A
//! rounding budget, `KAPPA·ε` times the size of the terms (bounded by
//! Young's inequality), is added to every norm.
//!
//! In the decoupled form a signal is its two blocks' parts, and two of
//! them shorten the walk: the slow block's part has norms in closed form
//! from any time on ([`Slow`]: a ringing pair, [`Ring`], or two real modes,
//! [`Pair`]), so the walk ends once the other part has died out; a fast
//! block that rings is dropped ([`mute`]) once its part adds less than
//! [`NEGLIGIBLE`] of every norm, its envelopes added, so the grid no longer
//! steps at its period. At the samples, a block that rings fast enough to
//! make the grid take most samples is followed sample by sample
//! (`sampled::dense`).

use nalgebra::{Matrix2, Matrix4, RowVector2, RowVector4, Vector2, Vector4};

use crate::math::{eigenvalues, Eigen2};

mod beat;
pub(crate) mod cx;
mod dd;
mod sampled;

use beat::Beat;
use cx::{exp, Scalar, C};
use dd::{Kernel, Nodes, Table, ORDER};

pub(crate) use sampled::sequence_norms;

type M2 = Matrix2<f64>;
pub(crate) type M4 = Matrix4<f64>;
pub(crate) type R4 = RowVector4<f64>;
pub(crate) type V4 = Vector4<f64>;

/// The rounding budget per unit of `ε·(term size)·(conditioning)`: an
/// estimate, not an interval-arithmetic proof. Eigenvalues are accurate to
/// a few ε relative; a divided difference loses at most a factor of about
/// 2.5 per level of the split (three levels) or sums a Taylor series of
/// positive-majorized terms (about 30ε); coefficients carry their own bound
/// (`Modal::ka`). That is below 64ε per function relative to its Young
/// bound; 256 leaves a factor of four.
const KAPPA: f64 = 256.0;

/// Continuous or sampled time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Time {
    /// `e^{Φt}`, `t ≥ 0` real.
    Continuous,
    /// `Φ_dᵏ`, `k ≥ 0` integer; the loop is given as `Δ = Φ_d − I`.
    Sampled,
}

/// One 2×2 diagonal block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Block {
    /// eigenvalues (continuous) or eigenvalues minus one (sampled)
    nodes: [C; 2],
    n: M2,
    /// continuous: `a = −max Re λ`; sampled: `a = −ln max|μ|` (> 0 when
    /// stable, either way the decay per unit time)
    rate: f64,
    /// sampled only: `ρ = max|μ|`
    rho: f64,
    /// constant of the `p₁` envelope: `|p₁| ≤ pc·(e^{−at} or ρᵏ)`
    pc: f64,
    /// continuous: `|Im λ|` (rad/s); sampled: `max |arg μ|` (rad/sample)
    omega: f64,
    /// largest `|λ|` (continuous)
    size: f64,
    /// how long the oscillating nodes last (50 of their time constants)
    osc_life: f64,
}

impl Block {
    pub(crate) fn new(m: &M2, time: Time) -> Self {
        let (nodes, complex) = match eigenvalues(m) {
            Eigen2::Real(x, y) => ([C::new(x, 0.0), C::new(y, 0.0)], false),
            Eigen2::Complex(re, im) => ([C::new(re, im), C::new(re, -im)], true),
        };
        let sep = (nodes[0] - nodes[1]).abs();
        let n = m - M2::identity() * (m.trace() * 0.5);
        let pc = if sep > 0.0 { 2.0 / sep } else { f64::INFINITY };
        match time {
            Time::Continuous => Self {
                nodes,
                n,
                rate: -nodes[0].re.max(nodes[1].re),
                rho: 0.0,
                pc: if complex || sep == 0.0 { pc } else { 1.0 / sep },
                omega: nodes[0].im.abs(),
                size: nodes[0].abs().max(nodes[1].abs()),
                osc_life: 50.0 / -nodes[0].re.max(nodes[1].re),
            },
            Time::Sampled => {
                let logs = nodes.map(|z| z.log1p());
                let log_rho = logs[0].0.max(logs[1].0);
                let omega = logs[0].1.abs().max(logs[1].1.abs());
                // a negative real node alternates (arg π) only while it lasts
                let osc_life = logs
                    .iter()
                    .filter(|l| l.1 != 0.0)
                    .map(|l| 50.0 / -l.0)
                    .fold(0.0, f64::max);
                Self {
                    nodes,
                    n,
                    rate: -log_rho,
                    rho: exp(log_rho),
                    pc,
                    omega,
                    size: 0.0,
                    osc_life,
                }
            }
        }
    }

    /// `−max Re λ` or `−ln ρ`.
    pub(crate) fn rate(&self) -> f64 {
        self.rate
    }

    /// Eigenvalues (continuous) or eigenvalues minus one (sampled).
    pub(crate) fn nodes(&self) -> [C; 2] {
        self.nodes
    }

    /// How much a relative error in the eigenvalues is amplified over the
    /// life of the mode.
    fn conditioning(&self) -> f64 {
        if self.nodes[0].im == 0.0 {
            1.0
        } else {
            match self.size {
                s if s > 0.0 => s / self.rate,
                _ => cx::hypot(self.rate, self.omega) / self.rate,
            }
        }
    }

    /// `(sup, integral or sum)` of `|p₀|` and `|p₁|` over all time.
    fn young(&self, time: Time) -> [(f64, f64); 2] {
        let a = self.rate;
        match time {
            Time::Continuous => [
                (1.0, 1.0 / a),
                (
                    (1.0 / (core::f64::consts::E * a)).min(self.pc),
                    (1.0 / (a * a)).min(self.pc / a),
                ),
            ],
            Time::Sampled => {
                // 1 − ρ without cancellation: 1 − e^{−a}
                let g = -cx::exp_m1(-a);
                let rho = self.rho;
                // sup_k k ρ^{k−1}: 1 for ρ ≤ 1/e, else at most 1/(e ρ a)
                let s1 = if rho <= exp(-1.0) {
                    1.0
                } else {
                    1.0 / (core::f64::consts::E * rho * a)
                };
                [
                    (1.0, 1.0 / g),
                    (s1.min(self.pc), (1.0 / (g * g)).min(self.pc / g)),
                ]
            }
        }
    }
}

/// A signal `Σ kᵢ·basisᵢ` over the eight functions
/// `[p₀ᴬ, p₁ᴬ, p₀ᴰ, p₁ᴰ, ψ₀₀, ψ₀₁, ψ₁₀, ψ₁₁]`, with `ka` bounds on the
/// rounding of each coefficient (absolute-value products).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Modal {
    k: [f64; 8],
    ka: [f64; 8],
    /// decoupled: the coupling coefficients (the last four) are zero
    blocks: bool,
}

impl Modal {
    pub(crate) fn at(&self, b: &[f64; 8]) -> f64 {
        // independent sums (the compiler may pair them in vector
        // registers); any order is within the rounding budget
        let k = &self.k;
        if self.blocks {
            return (k[0] * b[0] + k[2] * b[2]) + (k[1] * b[1] + k[3] * b[3]);
        }
        let lo = (k[0] * b[0] + k[4] * b[4]) + (k[2] * b[2] + k[6] * b[6]);
        let hi = (k[1] * b[1] + k[5] * b[5]) + (k[3] * b[3] + k[7] * b[7]);
        lo + hi
    }

    /// `Σ |kᵢ|·sᵢ` and `Σ kaᵢ·sᵢ` for per-function sizes `s`.
    fn sizes(&self, s: &[f64; 8]) -> (f64, f64) {
        let value = self.k.iter().zip(s).map(|(k, s)| k.abs() * s).sum();
        let error = self.ka.iter().zip(s).map(|(ka, s)| ka * s).sum();
        (value, error)
    }

    /// `Σ |kᵢ|·sᵢ` for per-function sizes `s`, with the coefficients'
    /// rounding bounds included.
    fn size(&self, s: &[f64; 8]) -> f64 {
        self.k
            .iter()
            .zip(&self.ka)
            .zip(s)
            .map(|((k, ka), s)| (k.abs() + ka) * s)
            .sum()
    }

    fn finite(&self) -> bool {
        self.k.iter().chain(&self.ka).all(|v| v.is_finite())
    }

    /// Without its part on the block whose first function is `o`.
    fn without(&mut self, o: usize) {
        for i in [o, o + 1] {
            self.k[i] = 0.0;
            self.ka[i] = 0.0;
        }
    }

    /// What the rounding of its coefficients on the block whose first
    /// function is `o` may add, `(sup, ∫)` from the time of `tails` on.
    fn rounding_part(&self, o: usize, tails: &[(f64, f64); 8]) -> (f64, f64) {
        let (x, y) = (self.ka[o], self.ka[o + 1]);
        (
            x * tails[o].0 + y * tails[o + 1].0,
            x * tails[o].1 + y * tails[o + 1].1,
        )
    }

    /// `(sup, ∫)` from the time of `tails` on of its part on the block
    /// whose first function is `o`.
    fn part(&self, o: usize, tails: &[(f64, f64); 8]) -> (f64, f64) {
        let size = |i: usize| self.k[i].abs() + self.ka[i];
        let (x, y) = (size(o), size(o + 1));
        (
            x * tails[o].0 + y * tails[o + 1].0,
            x * tails[o].1 + y * tails[o + 1].1,
        )
    }
}

/// A signal with its derivative (continuous: `d/dt`; sampled: the forward
/// difference), second derivative, and antiderivative (continuous: zero at
/// infinity; sampled: the tail sum `Σ_{j≥k} hⱼ`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Signal {
    f: Modal,
    df: Modal,
    ddf: Modal,
    int: Modal,
    /// the row and the initial state it was made from (balanced
    /// coordinates), for [`Loop::jets`]
    rows: (R4, V4),
    /// the block dropped by [`Signal::without`], if any
    muted: Option<usize>,
    /// only the peak is wanted: zero crossings are not located, and the
    /// integral (or sum) is reported as infinite
    peak_only: bool,
}

impl Signal {
    /// The same signal, for its peak only.
    pub(crate) fn peak_only(mut self) -> Self {
        self.peak_only = true;
        self
    }

    pub(crate) fn finite(&self) -> bool {
        self.f.finite() && self.df.finite() && self.ddf.finite() && self.int.finite()
    }

    fn without(&mut self, o: usize) {
        for m in [&mut self.f, &mut self.df, &mut self.ddf, &mut self.int] {
            m.without(o);
        }
        self.muted = Some(o);
    }
}

/// A signal's third and fourth derivatives, for the root searches' starts
/// ([`septic`]) and their one-evaluation certificates ([`certified`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Jets {
    d3: Modal,
    d4: Modal,
}

/// Evaluations spent on root searches, in a walk, before the signals get
/// their [`Jets`]: below it (the paper's loops take a few dozen) the
/// jets' cost would exceed what they save, one evaluation in most searches.
/// Only loops that are not decoupled get them: a decoupled loop's basis
/// costs little more than the interpolant's root (measured on the slowest
/// loops of `cert_cost -- scan`: 5 to 8 % more instructions with jets).
const JETS_AFTER: u32 = 64;

/// The loop: its blocks, the coupling, and the maps that give derived
/// signals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Loop {
    time: Time,
    a: Block,
    d: Block,
    c: M2,
    /// `|N_A|, |C|, |N_D|`
    abs: [M2; 3],
    /// derivative map (`Φ`, or `Φ_d − I`)
    up: M4,
    /// antiderivative map (`Φ⁻¹`, or `(I − Φ_d)⁻¹`)
    int: M4,
    /// Young bounds `(sup, integral)` of the eight functions
    young: [(f64, f64); 8],
    /// the four eigenvalues (or eigenvalues minus one) and their subsets,
    /// in real arithmetic when all four are real
    nodes: Nodes<C>,
    real: Option<Nodes<f64>>,
    /// when the two blocks' poles are well apart: `X` with `A X − X D = −C`
    /// and `|X|` inflated by its solve's conditioning. Then
    /// `Mᵗ = T diag(f(A), f(D)) T⁻¹`, `T = [[I, X], [0, I]]`, and a signal
    /// needs only the four block functions (no coupling functions).
    decoupled: Option<(M2, M2)>,
    /// rounding budget per unit term size
    budget: f64,
    /// the diagonal similarity `S` (powers of two) that balances each block:
    /// the loop is held as `S⁻¹ Φ S`, a signal `c Mᵗ s₀` as `(c S)·(S⁻¹ s₀)`
    scale: V4,
    /// the slow block in closed form ([`Loop::slow`])
    slow: Option<Slow>,
    /// the other block in closed form, for the rest past a walk that ends
    /// before that block's part has died out ([`Loop::rest`])
    other: Option<Slow>,
}

/// What a [`Loop`] may occupy. Loops are built, checked and moved by value
/// (`Loop::new`, `continuous_loop`, `ClosedLoop`), so several are in stack
/// frames at once: on the Cortex-M3 of `ci/cortex-m3` (64 KiB of RAM) a
/// loop of 7.7 kB (per-subset copies of the nodes' power forms) overflowed
/// the stack into a HardFault, which the run shows as a hang. 4.4 kB before
/// the power forms were cached, 4.9 kB with them cached per node.
const LOOP_BYTES: usize = 5 * 1024;
const _: () = assert!(core::mem::size_of::<Loop>() <= LOOP_BYTES);

impl Loop {
    /// The loop `[[a, c], [0, d]]` (continuous), or the sampled loop whose
    /// `Φ_d − I` is `[[a, c], [0, d]]`. `None` unless both blocks are
    /// stable and every derived quantity is finite.
    pub(crate) fn new(a: &M2, c: &M2, d: &M2, time: Time) -> Option<Self> {
        let all = a.iter().chain(c.iter()).chain(d.iter());
        if !all.into_iter().all(|v| v.is_finite()) {
            return None;
        }
        // balanced blocks: off-diagonal entries of about equal size, by an
        // exact similarity (eigenvalues to the same bits: the trace and
        // the off-diagonal product are unchanged), so that neither the
        // decoupling nor the rounding budgets pay for a badly scaled
        // state (an observer's `η` of 10⁶ against its `1/b` of 5, say)
        let (sa, sd) = (balance(a), balance(d));
        let scale = V4::new(1.0, sa, 1.0, sd);
        let a = &M2::new(a[(0, 0)], a[(0, 1)] * sa, a[(1, 0)] / sa, a[(1, 1)]);
        let d = &M2::new(d[(0, 0)], d[(0, 1)] * sd, d[(1, 0)] / sd, d[(1, 1)]);
        let c = &M2::new(
            c[(0, 0)],
            c[(0, 1)] * sd,
            c[(1, 0)] / sa,
            c[(1, 1)] * sd / sa,
        );
        let (ba, bd) = (Block::new(a, time), Block::new(d, time));
        if !(ba.rate > 0.0 && bd.rate > 0.0) {
            return None;
        }
        let up = upper_block(a, c, d);
        // continuous: Φ⁻¹; sampled: (I − Φ_d)⁻¹ = (−Δ)⁻¹; both by blocks
        let sign = match time {
            Time::Continuous => 1.0,
            Time::Sampled => -1.0,
        };
        let ia = (a * sign).try_inverse()?;
        let id = (d * sign).try_inverse()?;
        let int = upper_block(&ia, &(-(ia * (c * sign) * id)), &id);
        let (ya, yd) = (ba.young(time), bd.young(time));
        let conv = |(sa, la): (f64, f64), (sd, ld): (f64, f64)| ((sa * ld).min(la * sd), la * ld);
        let young = [
            ya[0],
            ya[1],
            yd[0],
            yd[1],
            conv(ya[0], yd[0]),
            conv(ya[0], yd[1]),
            conv(ya[1], yd[0]),
            conv(ya[1], yd[1]),
        ];
        // a mode's rounding grows like t·δλ while it lasts: |λ|/|Re λ| for
        // a complex pair, O(1) for a real mode (eigenvalues are accurate to
        // a few ε relative, see `math::eigenvalues`)
        let cond = 2.0 + ba.conditioning().max(bd.conditioning());
        let lp = Self {
            time,
            a: ba,
            d: bd,
            c: *c,
            abs: [ba.n.abs(), c.abs(), bd.n.abs()],
            up,
            int,
            young,
            nodes: Nodes::new([ba.nodes[0], ba.nodes[1], bd.nodes[0], bd.nodes[1]]),
            real: [ba.nodes[0], ba.nodes[1], bd.nodes[0], bd.nodes[1]]
                .iter()
                .all(|z| z.im == 0.0)
                .then(|| {
                    Nodes::new([
                        ba.nodes[0].re,
                        ba.nodes[1].re,
                        bd.nodes[0].re,
                        bd.nodes[1].re,
                    ])
                }),
            budget: KAPPA * f64::EPSILON * cond,
            decoupled: decoupling(&ba, &bd, a, c, d),
            scale,
            slow: None,
            other: None,
        };
        // the decoupled form is faster; keep it only when, on every unit
        // response, its rounding is no worse than the coupled form's or
        // negligible (1e-9 of the terms' size, a thousandth of the
        // tightest stated factor, 1e-6); both forms are measured
        // on this one loop (a coupled copy would be another loop in this
        // frame, see `LOOP_BYTES`)
        let mut lp = lp;
        if let Some(x) = lp.decoupled {
            // every unit response, from every unit start
            let worse = (0..16).any(|n| {
                let (mut c, mut s0) = (R4::zeros(), V4::zeros());
                c[n / 4] = 1.0;
                s0[n % 4] = 1.0;
                // (rounding bound, Σ|kᵢ|·∫|fᵢ| ≥ the norm)
                let cost = |decoupled: Option<(M2, M2)>| {
                    let f = lp.modal_as(decoupled, &c, &s0, &c.abs(), &s0.abs());
                    let sum: [f64; 8] = core::array::from_fn(|i| lp.young[i].1);
                    (lp.rounding(&f).1, f.sizes(&sum).0)
                };
                let ((d, sd), (c, sc)) = (cost(Some(x)), cost(None));
                let fine = d <= 2.0 * c || d <= 1e-9 * sd.min(sc);

                !fine
            });
            if worse {
                lp.decoupled = None;
            }
        }
        (lp.slow, lp.other) = (lp.closed_form(true), lp.closed_form(false));
        let finite = up.iter().chain(int.iter()).all(|v| v.is_finite())
            && young.iter().all(|(s, l)| s.is_finite() && l.is_finite())
            && lp.budget.is_finite();
        finite.then_some(lp)
    }

    pub(crate) fn blocks(&self) -> [&Block; 2] {
        [&self.a, &self.d]
    }

    /// The eight functions at time `t` (continuous) or sample `k`.
    fn basis_with(&self, kernel: Kernel) -> [f64; 8] {
        let blocks_only = self.decoupled.is_some();
        if blocks_only {
            let fast = match &self.real {
                Some(nodes) => nodes.block(0, kernel).zip(nodes.block(2, kernel)),
                None => self.nodes.block(0, kernel).zip(self.nodes.block(2, kernel)),
            };
            if let Some(((a0, a1), (d0, d1))) = fast {
                return [a0, a1, d0, d1, 0.0, 0.0, 0.0, 0.0];
            }
        }
        match &self.real {
            Some(nodes) => combine(nodes, kernel, blocks_only),
            None => combine(&self.nodes, kernel, blocks_only),
        }
    }

    pub(crate) fn basis(&self, t: f64) -> [f64; 8] {
        self.basis_with(Kernel::Exp(t))
    }

    pub(crate) fn basis_at(&self, k: u64) -> [f64; 8] {
        self.basis_with(Kernel::Pow(k))
    }

    fn modal(&self, c: &R4, s0: &V4, ca: &R4, sa: &V4) -> Modal {
        self.modal_as(self.decoupled, c, s0, ca, sa)
    }

    /// [`Loop::modal`] in the decoupled form `decoupled` (or the coupled
    /// form for `None`) whatever the loop's own.
    fn modal_as(&self, decoupled: Option<(M2, M2)>, c: &R4, s0: &V4, ca: &R4, sa: &V4) -> Modal {
        let split = |c: &R4| (RowVector2::new(c[0], c[1]), RowVector2::new(c[2], c[3]));
        let vsplit = |s: &V4| (Vector2::new(s[0], s[1]), Vector2::new(s[2], s[3]));
        if let Some((x, xa)) = decoupled {
            // h = c₁ f(A)(z₀ − X x₀) + (c₁X + c₂) f(D) x₀
            // `sign` −1 for the values, +1 for the absolute-value bounds
            let block = |c: &R4, s0: &V4, x: &M2, sign: f64, na: &M2, nd: &M2| {
                let (c1, c2) = split(c);
                let (z0, x0) = vsplit(s0);
                let vc = z0 + x * x0 * sign;
                let wo = c1 * x + c2;
                [
                    (c1 * vc)[0],
                    (c1 * na * vc)[0],
                    (wo * x0)[0],
                    (wo * nd * x0)[0],
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ]
            };
            let k = block(c, s0, &x, -1.0, &self.a.n, &self.d.n);
            let [na, _, nd] = self.abs;
            let ka = block(ca, sa, &xa, 1.0, &na, &nd).map(|v| 8.0 * f64::EPSILON * v);
            return Modal {
                k,
                ka,
                blocks: true,
            };
        }
        // the eight coefficients of c·Mᵗ·s₀ for blocks (A, C, D) in basis
        // form: the same products on the values and, for the rounding
        // bound, on their absolute values
        let coefficients = |c: &R4, s0: &V4, [na, cc, nd]: [M2; 3]| {
            let (c1, c2) = split(c);
            let (z0, x0) = vsplit(s0);
            [
                (c1 * z0)[0],
                (c1 * na * z0)[0],
                (c2 * x0)[0],
                (c2 * nd * x0)[0],
                (c1 * cc * x0)[0],
                (c1 * cc * nd * x0)[0],
                (c1 * na * cc * x0)[0],
                (c1 * na * cc * nd * x0)[0],
            ]
        };
        let k = coefficients(c, s0, [self.a.n, self.c, self.d.n]);
        let ka = coefficients(ca, sa, self.abs).map(|v| 8.0 * f64::EPSILON * v);
        Modal {
            k,
            ka,
            blocks: false,
        }
    }

    /// `c·Mᵗ·s₀` with its derivatives and antiderivative. The rounding
    /// bounds of each derived row are those of `|c|·|map|`.
    pub(crate) fn signal(&self, c: &R4, s0: &V4) -> Signal {
        // in the balanced coordinates (exact: powers of two)
        let c = &c.component_mul(&self.scale.transpose());
        let s0 = &s0.component_div(&self.scale);
        let (ca, sa) = (c.abs(), s0.abs());
        let dc = c * self.up;
        let dca = ca * self.up.abs();
        let ddc = dc * self.up;
        let ddca = dca * self.up.abs();
        let ic = c * self.int;
        let ica = ca * self.int.abs();
        Signal {
            f: self.modal(c, s0, &ca, &sa),
            df: self.modal(&dc, s0, &dca, &sa),
            ddf: self.modal(&ddc, s0, &ddca, &sa),
            int: self.modal(&ic, s0, &ica, &sa),
            rows: (*c, *s0),
            muted: None,
            peak_only: false,
        }
    }

    /// The third and fourth derivatives of `s` (without its muted block).
    fn jets(&self, s: &Signal) -> Jets {
        let (c, s0) = &s.rows;
        let (ca, sa) = (c.abs(), s0.abs());
        let up = self.up * self.up * self.up;
        let upa = self.up.abs() * self.up.abs() * self.up.abs();
        let (d3c, d3ca) = (c * up, ca * upa);
        let (d4c, d4ca) = (d3c * self.up, d3ca * self.up.abs());
        let mut j = Jets {
            d3: self.modal(&d3c, s0, &d3ca, &sa),
            d4: self.modal(&d4c, s0, &d4ca, &sa),
        };
        if let Some(o) = s.muted {
            j.d3.without(o);
            j.d4.without(o);
        }
        j
    }

    /// Bounds on `|f|` from `t` on and on what `|f|` adds up to from `t`
    /// on (integral or sum), from the envelopes `tails` (of [`Loop::tails`]
    /// at `t`) of the eight functions.
    fn envelope(m: &Modal, tails: &[(f64, f64); 8]) -> (f64, f64) {
        let sup: [f64; 8] = core::array::from_fn(|i| tails[i].0);
        let sum: [f64; 8] = core::array::from_fn(|i| tails[i].1);
        (m.size(&sup), m.size(&sum))
    }

    /// [`Loop::rest`] from the envelopes alone.
    fn plain_rest(m: &Modal, tails: &[(f64, f64); 8]) -> Rest {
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
    fn slow(&self) -> Option<Slow> {
        self.slow
    }

    /// The slow block's closed form (`slow`), or the other block's.
    fn closed_form(&self, slow: bool) -> Option<Slow> {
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
    fn rest(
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

    /// `(sup, sum)` from `t` on of each of the eight functions: the least
    /// over several valid envelopes `K·tⁿ/n!·e^{−at}` (or `K·C(k, n)·ρ^{k−n}`).
    /// The coupling functions have, besides the plain convolution of the
    /// blocks' envelopes, one that integrates out the faster block: with
    /// `g` the gap between the decay rates, `|ψ(t)| ≤ K_f K_s/g^{n_f+1} ·
    /// t^{n_s}/n_s! e^{−a_s t}` (sampled: `g = ρ_s − ρ_f`), which stays tight
    /// when the two blocks' time scales are far apart.
    pub(crate) fn tails(&self, t: f64) -> [(f64, f64); 8] {
        let (a, d) = (&self.a, &self.d);
        let p0 = |_: &Block| [(1.0, 0u32), (1.0, 0)];
        let p1 = |b: &Block| [(1.0, 1u32), (b.pc, 0)];
        // e^{−at} for each decay rate used (the blocks'; the slower one is
        // the convolutions'), computed once
        let decay = match self.time {
            Time::Continuous => [exp(-a.rate * t), exp(-d.rate * t)],
            Time::Sampled => [0.0; 2],
        };
        let tail = |k: f64, n: u32, b: (f64, f64)| match self.time {
            Time::Continuous => {
                let e = if b.0 == a.rate { decay[0] } else { decay[1] };
                tail_continuous(k, n, b.0, t, e)
            }
            Time::Sampled => tail_sampled(k, n, b.0, t),
        };
        let least = |x: (f64, f64), y: (f64, f64)| (x.0.min(y.0), x.1.min(y.1));
        let none = (f64::INFINITY, f64::INFINITY);
        let single = |forms: [(f64, u32); 2], b: &Block| {
            forms
                .iter()
                .fold(none, |acc, &(k, n)| least(acc, tail(k, n, (b.rate, b.rho))))
        };
        let slow = if a.rate <= d.rate { a } else { d };
        let (fast, fast_is_a) = if a.rate <= d.rate {
            (d, false)
        } else {
            (a, true)
        };
        let gap = match self.time {
            Time::Continuous => fast.rate - slow.rate,
            Time::Sampled => slow.rho - fast.rho,
        };
        let conv = |x: [(f64, u32); 2], y: [(f64, u32); 2]| {
            let mut acc = none;
            for &(kx, nx) in &x {
                for &(ky, ny) in &y {
                    acc = least(acc, tail(kx * ky, nx + ny + 1, (slow.rate, slow.rho)));
                    if gap > 0.0 {
                        let (nf, ns) = if fast_is_a { (nx, ny) } else { (ny, nx) };
                        let k = kx * ky / cx::powi(gap, nf as i32 + 1);
                        acc = least(acc, tail(k, ns, (slow.rate, slow.rho)));
                    }
                }
            }
            acc
        };
        let blocks = [
            single(p0(a), a),
            single(p1(a), a),
            single(p0(d), d),
            single(p1(d), d),
        ];
        if self.decoupled.is_some() {
            // the decoupled form's signals have no coupling functions
            let [w, x, y, z] = blocks;
            return [w, x, y, z, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
        }
        let [w, x, y, z] = blocks;
        [
            w,
            x,
            y,
            z,
            conv(p0(a), p0(d)),
            conv(p0(a), p1(d)),
            conv(p1(a), p0(d)),
            conv(p1(a), p1(d)),
        ]
    }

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

    /// A loop that is not decoupled, both blocks ringing: the frame for the
    /// rest past a walk that ends before the ringing has died out
    /// ([`Beat`]).
    fn beat(&self) -> Option<Beat> {
        let sampled = self.time == Time::Sampled;
        let coupled = self.decoupled.is_none();
        coupled.then(|| Beat::new(self.a.nodes[0], self.d.nodes[0], sampled))?
    }

    /// Whether every envelope of [`Loop::tails`] falls from `t` on (their
    /// `tⁿe^{−at}` past `n/a`, at most `n = 3` at the slowest rate; sampled
    /// `C(k, n)ρ^{k−n}` past `(n + 1)/(1 − ρ)`), so that their integrals are
    /// those of their running peaks.
    fn envelopes_fall(&self, t: f64) -> bool {
        let slow = self.a.rate.min(self.d.rate);
        match self.time {
            Time::Continuous => t * slow >= 3.0,
            Time::Sampled => t * -cx::exp_m1(-slow) >= 4.0,
        }
    }

    /// For a decoupled loop whose blocks' `p₁` have an envelope without a
    /// power of time (`pc` finite), the envelopes of [`Loop::tails`] from
    /// `t` on that do not rise, `e^{−at}` (sampled `ρᵏ`) times `1` or `pc`:
    /// what [`Loop::envelopes_fall`] grants the envelopes only once their
    /// powers of time are past their peaks.
    fn falling_tails(&self, t: f64) -> Option<[(f64, f64); 8]> {
        self.decoupled?;
        let (a, d) = (&self.a, &self.d);
        if !(a.pc.is_finite() && d.pc.is_finite()) {
            return None;
        }
        let tail = |b: &Block, k: f64| match self.time {
            Time::Continuous => tail_continuous(k, 0, b.rate, t, exp(-b.rate * t)),
            Time::Sampled => tail_sampled(k, 0, b.rate, t),
        };
        let zero = (0.0, 0.0);
        Some([
            tail(a, 1.0),
            tail(a, a.pc),
            tail(d, 1.0),
            tail(d, d.pc),
            zero,
            zero,
            zero,
            zero,
        ])
    }

    /// Rounding bounds of a signal's values and of its integral (or sum):
    /// the functions' own rounding (the budget times the terms' size) plus
    /// the coefficients' (their bounds `ka` times the functions' sizes).
    fn rounding(&self, m: &Modal) -> (f64, f64) {
        let sup: [f64; 8] = core::array::from_fn(|i| self.young[i].0);
        let sum: [f64; 8] = core::array::from_fn(|i| self.young[i].1);
        let ((vs, es), (vl, el)) = (m.sizes(&sup), m.sizes(&sum));
        (self.budget * (vs + es) + es, self.budget * (vl + el) + el)
    }

    /// Time scales: `(slowest decay rate, fastest scale)`.
    fn scales(&self) -> (f64, f64) {
        let slow = self.a.rate.min(self.d.rate);
        let fast = self.a.size.max(self.d.size);
        (slow, fast)
    }
}

/// What a signal may add from some time `t` on, past the end of the walk.
#[derive(Debug, Clone, Copy)]
struct Rest {
    /// bounds on `sup |f|` and on `∫|f|` (or `Σ|f|`) over `[t, ∞)`
    sup: f64,
    l1: f64,
    /// how far `l1` and `sup` may lie above the truth
    loose: f64,
    loose_sup: f64,
    /// the fast block's part, `(sup, ∫)`, when the slow one is in closed
    /// form ([`Slow`])
    fast: (f64, f64),
    /// the slow part's [`Wave`] when the slow block is in closed form
    wave: Option<Wave>,
}

/// The slow block of a decoupled loop when it is an oscillating pair
/// `σ ± iω` (sampled: `μ = e^{σ ± iω}` per sample). A signal's part there,
/// `e^{σt}(k₀ cos ωt + k₁ sin(ωt)/Im λ) = R e^{σt} cos(ωt − φ)`, changes
/// sign every half period `π/ω` and shrinks by `q = e^{σπ/ω}` each time:
/// its zeros and extrema are known, its norms from any time on are closed
/// forms (sampled: geometric sums over the runs of one sign), and the walk
/// need not follow its ringing once the other block's part has died out.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ring {
    /// index of the slow block's first function (0 or 2), of the other's
    at: usize,
    other: usize,
    sigma: f64,
    omega: f64,
    /// `atan2(σ, ω)`: extrema where `ωx − φ = ψ + nπ`
    psi: f64,
    /// `Im λ` (sampled: `Im μ`), which scales the second function
    im: f64,
    /// sampled: the node `δ = μ − 1` with positive imaginary part
    delta: Option<C>,
}

impl Ring {
    /// `(R, φ)` of the slow part of `m`.
    fn wave(&self, m: &Modal) -> (f64, f64) {
        let (a, b) = (m.k[self.at], m.k[self.at + 1] / self.im);
        (cx::hypot(a, b), cx::atan2(b, a))
    }

    /// `∫_t^∞ e^{σx}` (sampled: `Σ_{k≥0} ρᵏ`), the scale of the closed
    /// forms' rounding.
    fn decay_sum(&self) -> f64 {
        match self.delta {
            None => 1.0 / -self.sigma,
            Some(_) => 1.0 / -cx::exp_m1(self.sigma),
        }
    }

    /// `|R e^{σt} cos(ωt − φ)|`.
    fn at(&self, (r, phi): (f64, f64), t: f64) -> f64 {
        (r * exp(self.sigma * t) * cx::sin_cos(self.omega * t - phi).1).abs()
    }

    /// The first time `≥ t` where `ωx − φ = θ + nπ` for an integer `n`.
    fn next(&self, phi: f64, theta: f64, t: f64) -> f64 {
        let pi = core::f64::consts::PI;
        let n = cx::ceil((self.omega * t - phi - theta) / pi);
        ((phi + theta + n * pi) / self.omega).max(t)
    }

    /// The slow part's peak over `[t, end]`: at `t` or at the first
    /// extremum after it (`tan(ωx − φ) = σ/ω`), beyond which the extrema
    /// shrink by `q`. Sampled: the samples around each extremum, until `R
    /// ρᵏ` falls below the largest (`|h_k| ≤ R ρᵏ`; between extrema `|h|`
    /// falls to a zero and rises again, so the samples next to the extrema
    /// are the candidates).
    fn sup_between(&self, wave: (f64, f64), t: f64, end: f64) -> f64 {
        self.peak(wave, (t, self.at(wave, t)), end).0
    }

    /// [`Ring::sup_between`] from `t` (where `|f|` is `at_t`) to `end`,
    /// with `|f(end)|` (zero for an infinite `end`).
    fn peak(&self, wave: (f64, f64), (t, at_t): (f64, f64), end: f64) -> (f64, f64) {
        let last = if end.is_finite() {
            self.at(wave, end)
        } else {
            0.0
        };
        self.peak_to(wave, (t, at_t), (end, last))
    }

    /// [`Ring::peak`] given `|f(end)|` too.
    fn peak_to(
        &self,
        wave: (f64, f64),
        (t, at_t): (f64, f64),
        (end, last): (f64, f64),
    ) -> (f64, f64) {
        let mut best = at_t.max(last);
        let (mut x, mut lo) = (t, t);
        for _ in 0..64 {
            let e = self.next(wave.1, self.psi, x);
            if e > end {
                return (best, last);
            }
            if self.delta.is_none() {
                return (best.max(self.at(wave, e)), last);
            }
            lo = cx::floor(e).max(t);
            best = best.max(self.at(wave, lo));
            if lo + 1.0 <= end {
                best = best.max(self.at(wave, lo + 1.0));
            }
            if wave.0 * exp(self.sigma * lo) <= best {
                return (best, last);
            }
            x = e + 0.5 * core::f64::consts::PI / self.omega;
        }
        // every sample from the last candidate on is at most `R ρᵏ`
        (best.max(wave.0 * exp(self.sigma * lo)), last)
    }

    /// `∫_t^∞` of the slow part's magnitude: to its first zero `z₀ ≥ t` by
    /// the antiderivative `G = R e^{σx}(σ cos + ω sin)(ωx − φ)/(σ² + ω²)`,
    /// then half periods of `R ω e^{σ z₀}(1 + q)/(σ² + ω²)` times `qⁿ`.
    fn l1_from(&self, (r, phi): (f64, f64), t: f64) -> f64 {
        if let Some(delta) = self.delta {
            return self.sum_from((r, phi), t, delta);
        }
        let (s, w) = (self.sigma, self.omega);
        let c2 = s * s + w * w;
        let g = |x: f64| {
            let (sin, cos) = cx::sin_cos(w * x - phi);
            r * exp(s * x) * (s * cos + w * sin) / c2
        };
        let z = self.next(phi, 0.5 * core::f64::consts::PI, t);
        let h = s * core::f64::consts::PI / w;
        let q = exp(h);
        (g(z) - g(t)).abs() + r * w * exp(s * z) * (1.0 + q) / (c2 * -cx::exp_m1(h))
    }

    /// Sampled: `Σ_{k≥t}` of the slow part's magnitude, run by run: within
    /// a run of one sign (between the first samples past consecutive zeros
    /// of `cos(ωx − φ)`) the sum is geometric, `R Re(e^{−iφ}(μᵃ − μᵇ)/(1 −
    /// μ))`; once the rest is small against the sum (or after [`RUNS`]
    /// runs) it is bounded: run by run, by the amplitude, or, for a ring
    /// that turns slowly, by the integral of the continuous ring through
    /// the samples ([`Ring::euler_maclaurin`]). Runs after the first are
    /// `⌊π/ω⌋` or one more samples long, so `μᵇ` is `μᵃ` times one of two
    /// powers computed once (the product's rounding, a few ε a run, is far
    /// inside [`Ring::err`], which grows by `256·ε·π` a run).
    fn sum_from(&self, (r, phi): (f64, f64), t: f64, delta: C) -> f64 {
        let (sin_phi, cos_phi) = cx::sin_cos(phi);
        let power = |k: f64| {
            let m = exp(self.sigma * k);
            let (s, c) = cx::sin_cos(self.omega * k);
            (m * c, m * s)
        };
        // 1/(1 − μ) = 1/(−δ)
        let (dr, di) = (-delta.re, -delta.im);
        let d2 = dr * dr + di * di;
        let inv_d2 = 1.0 / d2;
        let run = |pa: (f64, f64), pb: (f64, f64)| {
            let (nr, ni) = (pa.0 - pb.0, pa.1 - pb.1);
            let (qr, qi) = ((nr * dr + ni * di) * inv_d2, (ni * dr - nr * di) * inv_d2);
            (r * (cos_phi * qr + sin_phi * qi)).abs()
        };
        let half = core::f64::consts::PI / self.omega;
        let short = cx::floor(half);
        let steps = [power(short), power(short + 1.0)];
        let mut a = t;
        let mut pa = power(a);
        let mut z = self.next(phi, 0.5 * core::f64::consts::PI, t);
        let mut sum = 0.0;
        // the rest from a run's start `a`, per unit of `ρᵃ`: each run adds
        // at most `R(ρᵃ + ρᵇ)/|1 − μ|` and starts `⌊π/ω⌋` samples or more
        // after the one before, so at most `R(1 + ρˢ)/(|1 − μ|(1 − ρˢ))`
        // (`s = ⌊π/ω⌋`; within `ζ²/2 + 1/(2s)` of the truth for a slow
        // ring), or `R/(1 − ρ)`, a sum of the amplitude
        let per_run =
            r * (1.0 + exp(self.sigma * short)) / (cx::sqrt(d2) * -cx::exp_m1(self.sigma * short));
        let amplitude = r * self.decay_sum();
        let per_unit = per_run.min(amplitude);
        // (|μᵃ| = ρᵃ is at most the sum of the parts' magnitudes)
        let rest = |pa: (f64, f64)| (pa.0.abs() + pa.1.abs()) * per_unit;
        // until the rest is a millionth of the sum (when it lies above its
        // truth by a few thousandths of itself), or a billionth (by the
        // amplitude: up to `π/2` above)
        let stop = if per_run < amplitude { 1e-6 } else { 1e-9 };
        for _ in 0..RUNS {
            // (at once for a part that is zero; after the first run `a` is
            // a run's start)
            if rest(pa) <= stop * sum {
                break;
            }
            let b = ceil_fast(z).max(a);
            let long = b - a - short;
            let pb = if long == 0.0 || long == 1.0 {
                let (x, y) = steps[usize::from(long == 1.0)];
                (pa.0 * x - pa.1 * y, pa.0 * y + pa.1 * x)
            } else {
                power(b)
            };
            sum += run(pa, pb);
            (a, pa) = (b, pb);
            z += half;
        }
        let mut rest = rest(pa);
        if rest > stop * sum && self.omega <= SLOW_TURN {
            let at_a = (r * (cos_phi * pa.0 + sin_phi * pa.1)).abs();
            rest = rest.min(self.euler_maclaurin((r, phi), a, at_a));
        }
        sum + rest
    }

    /// Sampled, a ring that turns slowly: `Σ_{k≥a} |g(k)|` for `g(x) = R
    /// e^{σx} cos(ωx − φ)` (`a` a sample), by Euler–Maclaurin: at most
    /// `∫_a^∞ |g| + |g(a)|/2 + |g'(a)|/12 + ∫_a^∞ |(|g|)''|/12`, the last
    /// counting `|g''| ≤ R|λ|²e^{σx}` and the kinks at the zeros, `2|g'(z)| =
    /// 2Rω e^{σz}`, a geometric sum (`at_a` is `|g(a)|`). Within about
    /// `ω²/6` of the truth (1.5e-4 at `ω = 0.03`); the integral is the
    /// continuous closed form, with its rounding.
    fn euler_maclaurin(&self, (r, phi): (f64, f64), a: f64, at_a: f64) -> f64 {
        let continuous = Ring {
            delta: None,
            ..*self
        };
        let (s, w) = (self.sigma, self.omega);
        let lam = cx::hypot(s, w);
        let z = self.next(phi, 0.5 * core::f64::consts::PI, a);
        let g = -cx::exp_m1(s * core::f64::consts::PI / w);
        let ends = 0.5 * at_a + r * exp(s * a) * (lam / 12.0 + lam * lam / (12.0 * -s));
        let kinks = r * w * exp(s * z) / (6.0 * g);
        continuous.l1_from((r, phi), a) + ends + kinks + continuous.err((r, phi), a) / -s
    }

    /// The closed forms' own rounding, relative to `R e^{σt}` (the phase
    /// `ωt` carries `ε·ωt`).
    fn err(&self, (r, _): (f64, f64), t: f64) -> f64 {
        256.0 * f64::EPSILON * (2.0 + self.omega * t) * r * exp(self.sigma * t)
    }

    /// `Σ` over the windows `[x₀ + jτ, x₀ + (j+1)τ]`, `j ≥ 0`, of the slow
    /// part's peak in each (sampled: over the samples, `τ = N`): one by
    /// one until what is left is below 1e-13 of the sum (at most
    /// [`RING_WINDOWS`]), the rest bounded by `R e^{σx}` at their starts (a
    /// geometric sum), each window's rounding added. The part at the
    /// windows' ends is `|Re z|` for `z = R e^{(σ + iω)x − iφ}`, carried from
    /// one end to the next by the factor `e^{(σ + iω)τ}` (a few ε a window,
    /// far inside [`Ring::err`]).
    fn windows(&self, wave: (f64, f64), x0: f64, tau: f64, ka: f64) -> f64 {
        let (mut sum, mut err) = (0.0, 0.0);
        let mut x = x0;
        let polar = |r: f64, angle: f64| {
            let (s, c) = cx::sin_cos(angle);
            C::new(r * c, r * s)
        };
        let e0 = exp(self.sigma * x0);
        let mut z = polar(wave.0 * e0, self.omega * x0 - wave.1);
        let step = polar(exp(self.sigma * tau), self.omega * tau);
        let mut at_x = z.re.abs();
        // `R e^{σx}` and the rest's geometric factor, for the stop
        let (decay, g) = (exp(self.sigma * tau), -cx::exp_m1(self.sigma * tau));
        let mut envelope = wave.0 * e0;
        // the coefficients' rounding, at most `ka e^{σx}` at each window
        err += ka * e0 / g;
        let sampled = self.delta.is_some();
        if !sampled || self.omega <= SLOW_TURN {
            // a window peaks at its start, at its end, or at its first
            // extremum (`|h|` falls to a zero and rises to a smaller extremum
            // between extrema); extrema lie `π/ω` apart, so `R e^{σe}` there
            // is carried by powers of `q = e^{σπ/ω}` (a few ε a window,
            // inside `err`). Sampled (a ring that turns slowly), the
            // samples are those of `R e^{σx} cos(ωx − φ)` at the integers:
            // the window's samples are at most its ends, the two next to
            // its first extremum `e` ([`near_curve`] when both are inside,
            // else [`ring_near`]), and what the next extremum reaches, if
            // it is inside
            let half = core::f64::consts::PI / self.omega;
            let (s_psi, c_psi) = cx::sin_cos(self.psi);
            let mut e = self.next(wave.1, self.psi, x0);
            let mut amp_e = wave.0 * exp(self.sigma * e);
            let k0 = cx::floor(tau / half);
            let steps = [
                exp(self.sigma * half * k0),
                exp(self.sigma * half * (k0 + 1.0)),
            ];
            let q = exp(self.sigma * half);
            let (stop, eps) = (1e-13 * g, 256.0 * f64::EPSILON);
            let curve = near_curve(self.sigma, self.omega, self.psi);
            for _ in 0..RING_WINDOWS {
                if envelope <= stop * sum {
                    break;
                }
                z = z * step;
                let (end, at_end) = (x + tau, z.re.abs());
                let inner = if e > end {
                    at_end
                } else if !sampled {
                    amp_e * c_psi
                } else {
                    let near = |k: f64| {
                        let inside = k >= x && k <= end;
                        let d = k - e;
                        if inside {
                            amp_e
                                * ring_near(
                                    self.sigma * d,
                                    self.omega * d,
                                    (self.psi, s_psi, c_psi),
                                )
                        } else {
                            0.0
                        }
                    };
                    let next = if e + half <= end {
                        amp_e * q * c_psi
                    } else {
                        at_end
                    };
                    let below = floor_fast(e);
                    let both = below >= x && below + 1.0 <= end;
                    let by_near = match curve {
                        // both samples inside: the nearer bounds them, by
                        // [`near_curve`]
                        Some(k2) if both => {
                            let d = (e - below).min(below + 1.0 - e);
                            amp_e * (c_psi - k2 * d * d)
                        }
                        _ => near(below).max(near(below + 1.0)),
                    };
                    by_near.max(next)
                };
                sum += at_x.max(inner);
                err += eps * (2.0 + self.omega * x) * envelope;
                (x, at_x) = (end, at_end);
                envelope *= decay;
                // the first extremum from the next window's start on
                if e < x {
                    let k = floor_fast((x - e) / half) + 1.0;
                    amp_e *= if k == k0 {
                        steps[0]
                    } else if k == k0 + 1.0 {
                        steps[1]
                    } else {
                        exp(self.sigma * half * k)
                    };
                    e += k * half;
                }
            }
            return sum + self.windows_rest(wave, x, tau) + err;
        }
        for _ in 0..RING_WINDOWS {
            // (or fewer, once the remainder is below 1e-13 of the sum)
            if envelope / g <= 1e-13 * sum {
                break;
            }
            // a window's end opens the next
            z = z * step;
            let (peak, at_end) = self.peak_to(wave, (x, at_x), (x + tau, z.re.abs()));
            sum += peak;
            err += self.err(wave, x);
            (x, at_x) = (x + tau, at_end);
            envelope *= decay;
        }
        sum + self.windows_rest(wave, x, tau) + err
    }

    /// The peak from `t` on of this ring's part `wave` and the faster
    /// ring `other`'s part `wave_o` together: each `Re[K e^{λx}]` with `K =
    /// R e^{−iφ}` (sampled, `λ` in logarithms), so their sum from `t` on is
    /// `Re[e^{λs}(A₁ + A₂E(s))]`, `A₁ = K_t + K_{o,t}`, `A₂ = K_{o,t} δ`, `δ =
    /// λ_o − λ`, whose amplitude [`beat::amplitude_peak`] bounds, with the
    /// closed forms' rounding (the envelopes of the coefficients' are the
    /// caller's).
    fn joint_peak(&self, other: &Ring, (wave, wave_o): ((f64, f64), (f64, f64)), t: f64) -> f64 {
        let at = |ring: &Ring, (r, phi): (f64, f64)| {
            let (sin, cos) = cx::sin_cos(ring.omega * t - phi);
            C::new(cos, sin).scale(r * exp(ring.sigma * t))
        };
        let (k, ko) = (at(self, wave), at(other, wave_o));
        let delta = C::new(other.sigma - self.sigma, other.omega - self.omega);
        let peak = beat::amplitude_peak(k + ko, ko * delta, delta, -self.sigma);
        peak + self.err(wave, t) + other.err(wave_o, t)
    }

    /// What [`Ring::windows`] leaves past the windows from `x` on: at most
    /// `R e^{σx}` per window, a geometric sum.
    fn windows_rest(&self, wave: (f64, f64), x: f64, tau: f64) -> f64 {
        wave.0 * exp(self.sigma * x) / -cx::exp_m1(self.sigma * tau)
    }
}

/// Most runs of one sign a sampled ring's tail sum takes one by one
/// ([`Ring::sum_from`]) before it bounds the rest.
const RUNS: u32 = 64;

/// A sampled ring turning at most this much a sample (rad) has its dwell
/// windows summed with the samples next to each extremum bounded by
/// [`ring_near`] (a few products) rather than evaluated (an exponential
/// and a cosine each, for every window); the next extremum's value, which
/// bounds the window's later samples, is then below those samples unless
/// the ring loses less than `ω²/8 = 0.5 %` a half period.
pub(super) const SLOW_TURN: f64 = 0.2;

/// `⌊x⌋` for `x ≥ 0` by a conversion where it is exact (below 2⁵²), without
/// the library call of the windows' inner loops.
fn floor_fast(x: f64) -> f64 {
    if (0.0..4.5e15).contains(&x) {
        // (a signed conversion is one instruction, an unsigned one a few)
        (x as i64) as f64
    } else {
        cx::floor(x)
    }
}

/// `⌈x⌉` for `x ≥ 0`, as [`floor_fast`].
fn ceil_fast(x: f64) -> f64 {
    let f = floor_fast(x);
    if f < x {
        f + 1.0
    } else {
        f
    }
}

/// An upper bound on `e^{y}|cos(ψ + x)|` for the small `y = σd`, `x = ωd` at
/// a distance `d` (|d| < 1) from an extremum, where `ωe − φ = ψ` (mod π,
/// `ψ = atan2(σ, ω)` in `(−π/2, 0]`): `cos(ψ + x) = cos ψ cos x − sin ψ
/// sin x` with `cos x ≤ 1 − x²/2 + x⁴/24`, `sin x ≤ x − x³/6 + x⁵/120`
/// (`x ≥ 0`) or `≤ x − x³/6` (`x < 0`), and `e^y ≤ 1 + y + y²/2` (`y ≤ 0`)
/// or `≤ 1 + y + y²/2 + 0.28y³` (`0 ≤ y ≤ 1/2`); the cosine's factor at
/// most 1 where `ψ + x` leaves `(−π/2, π/2)`.
fn ring_near(y: f64, x: f64, (psi, s_psi, c_psi): (f64, f64, f64)) -> f64 {
    let ey = if y <= 0.0 {
        1.0 + y + 0.5 * y * y
    } else if y <= 0.5 {
        // the remainder y³e^ξ/6 with ξ ≤ 1/2
        1.0 + y * (1.0 + y * (0.5 + 0.28 * y))
    } else {
        return exp(y);
    };
    let x2 = x * x;
    let cos_x = 1.0 - 0.5 * x2 + x2 * x2 / 24.0;
    let sin_x = if x >= 0.0 {
        x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0))
    } else {
        x - x * x2 / 6.0
    };
    // (−sin ψ ≥ 0; the sum is cos(ψ + x), positive while ψ + x > −π/2)
    let c = c_psi * cos_x - s_psi * sin_x;
    let positive = psi + x > -0.5 * core::f64::consts::PI && psi + x < 0.5 * core::f64::consts::PI;
    ey * if positive { c.min(1.0) } else { 1.0 }
}

/// For a ring that turns slowly (at most 0.1 rad a sample) whose samples
/// next to an extremum keep their sign: `k` such that `e^{σd} cos(ψ + ωd)
/// ≤ cos ψ − k d²` for `|d| ≤ 1/2` (`d` the distance from the extremum, as
/// in [`ring_near`]; the nearer of the two samples around it is at most
/// half a sample away). The function `h(d) = e^{σd} cos(ψ + ωd)` has
/// `h'(0) = 0` (`tan ψ = σ/ω`) and `−h''(d) = |λ|² e^{σd} cos(ωd − ψ)`, at
/// least `|λ|² e^{σ/2} cos(ω/2 − ψ)` while `ω/2 − ψ < π/2` (which also
/// keeps `ψ + ωd` inside `(−π/2, π/2)`, so `h > 0`), and Taylor's
/// remainder gives `k` as half that (less a millionth, for the rounding).
/// One product a window instead of two polynomial bounds; within
/// `|λ|³/8` of the sample (the curvature's change over half a sample),
/// 1.3e-4 of the peak at `ω = 0.1`.
fn near_curve(sigma: f64, omega: f64, psi: f64) -> Option<f64> {
    let arg = 0.5 * omega - psi;
    if !(omega <= 0.1 && sigma < 0.0 && arg < 0.5 * core::f64::consts::PI) {
        return None;
    }
    let lam2 = sigma * sigma + omega * omega;
    let k = 0.5 * lam2 * exp(0.5 * sigma) * cx::sin_cos(arg).1 * (1.0 - 1e-6);
    (k > 0.0).then_some(k)
}

/// Most dwell windows of a [`Ring`] (or of a [`Pair`] before its last
/// extremum) summed one by one: the rest past them is below 1e-9 of the
/// first for a ring that loses 8 % a window (a slow observer against
/// windows of 300 samples), so the walk may end without following it for
/// 20 of its time constants. More would cost more in closed-form peaks
/// than they save in walking (measured on `cert_cost -- scan`: 64 windows
/// gave a 90th percentile of 53 µs, 256 of 50 µs, 1024 of 65 µs).
const RING_WINDOWS: u32 = 256;

/// A signal's part on the slow block in closed form: [`Ring`] `(R, φ)`,
/// [`Pair`] `(k₀, K)`.
type Wave = (f64, f64);

/// The slow block of a decoupled loop, whose part of a signal has norms in
/// closed form from any time on: the walk may end once the other block's
/// part has died out, however long the slow part lasts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slow {
    Ring(Ring),
    Pair(Pair),
}

impl Slow {
    /// The other block's first function.
    fn other(&self) -> usize {
        match self {
            Slow::Ring(r) => r.other,
            Slow::Pair(p) => p.other,
        }
    }

    fn wave(&self, m: &Modal) -> Wave {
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
    fn err(&self, w: Wave, t: f64) -> f64 {
        match self {
            Slow::Ring(r) => r.err(w, t),
            Slow::Pair(p) => p.err(w, t),
        }
    }

    fn sup_from(&self, w: Wave, t: f64) -> f64 {
        self.sup_between(w, t, f64::INFINITY)
    }

    /// The slow part's peak over `[t, end]` (sampled: the samples there).
    fn sup_between(&self, w: Wave, t: f64, end: f64) -> f64 {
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
    fn windows(&self, w: Wave, x0: f64, tau: f64, ka: Wave) -> f64 {
        match self {
            Slow::Ring(r) => r.windows(w, x0, tau, ka.0),
            Slow::Pair(p) => p.windows(w, x0, tau) + p.windows_rest(ka, x0, tau),
        }
    }

    /// The part's coefficients' rounding bounds as a wave whose magnitude
    /// bounds what they may add: the block functions are at most `e^{σx}`
    /// in magnitude (a ring's second function `e^{σx}/Im λ`), and two real
    /// modes' are positive.
    fn rounding(&self, m: &Modal) -> Wave {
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
    fn envelope_windows(&self, w: Wave, x: f64, tau: f64, ka: Wave) -> f64 {
        match self {
            Slow::Ring(r) => r.windows_rest((w.0 + ka.0, 0.0), x, tau),
            Slow::Pair(p) => p.windows_rest((w.0.abs() + ka.0, w.1.abs() + ka.1), x, tau),
        }
    }

    /// How far [`Slow::windows`] from `x0` on may lie above the truth,
    /// besides the rounding: the part bounded rather than summed.
    fn windows_slack(&self, w: Wave, x0: f64, tau: f64) -> f64 {
        let last = x0 + f64::from(RING_WINDOWS) * tau;
        match self {
            Slow::Ring(r) => r.windows_rest(w, last, tau),
            Slow::Pair(p) if p.settled(w) <= last => 0.0,
            Slow::Pair(p) => p.windows_rest(w, last, tau),
        }
    }
}

/// The slow block of a decoupled loop when its modes are real (sampled:
/// `μ = 1 + δ`, both positive). With `s₀ ≥ s₁` their exponents (`λ`, or
/// `ln μ` per sample), `c` the mean and `h = (s₀ − s₁)/2`, a signal's part
/// there, `k₀ p₀ + k₁ p₁`, is `e^{cx}(k₀ cosh hx + K sinh(hx)/h)` (`K =
/// k₁`; sampled `K = k₁ e^{−c} h/sinh h`, as `p₁ = (μ₀ᵏ − μ₁ᵏ)/(μ₀ − μ₁)`):
/// a form without cancellation however close the modes (`sinh(hx)/h → x`
/// as they coincide), evaluated as `e^{s₀x}(k₀(1 + v)/2 + K q(x))` with
/// `v = e^{−2hx}` and `q = (1 − v)/(2h)`.
///
/// Such a part has at most one zero, where `tanh(hx)/h = −k₀/K`, and one
/// extremum, where `tanh(hx)/h = −(c k₀ + K)/(c K + h² k₀)`, which comes
/// later; past it `|f|` falls, so each dwell window peaks at its start.
/// Its integral from `x` on (sampled: the tail sum) and its sum over
/// points `τ` apart are parts of the same form, whose coefficients are
/// geometric sums of the two modes ([`Pair::geometric`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pair {
    /// index of the slow block's first function (0 or 2), of the other's
    at: usize,
    other: usize,
    /// the slower exponent, the mean, the half difference (`h ≥ 0`)
    s0: f64,
    c: f64,
    h: f64,
    /// `K/k₁`
    k1_scale: f64,
    sampled: bool,
}

impl Pair {
    /// `(k₀, K)`.
    fn wave(&self, m: &Modal) -> Wave {
        (m.k[self.at], m.k[self.at + 1] * self.k1_scale)
    }

    /// `(e^{s₀x}, v, q)` at `x ≥ 0`: `v = e^{−2hx}` and `q = (1 − v)/(2h)`
    /// (`x` at `h = 0`; at most `x`, rising), `1 − v` by `expm1` where it
    /// would cancel.
    fn terms(&self, x: f64) -> (f64, f64, f64) {
        let u = 2.0 * self.h * x;
        let (v, q) = if self.h == 0.0 {
            (1.0, x)
        } else if u < 0.5 {
            let w = -cx::exp_m1(-u);
            (1.0 - w, w / (2.0 * self.h))
        } else {
            let v = exp(-u);
            (v, (1.0 - v) / (2.0 * self.h))
        };
        (exp(self.s0 * x), v, q)
    }

    fn q(&self, x: f64) -> f64 {
        self.terms(x).2
    }

    /// `f(x)` and its rounding: the exponentials' arguments carry `ε·|s
    /// x|`, the rest a few `ε` of the size `e^{s₀x}(|k₀| + |K| q)`.
    fn eval(&self, (p, k): Wave, x: f64) -> (f64, f64) {
        let (e, v, q) = self.terms(x);
        let s1 = self.s0 - 2.0 * self.h;
        let size = e * (p.abs() + k.abs() * q);
        (
            e * (0.5 * p * (1.0 + v) + k * q),
            256.0 * f64::EPSILON * (2.0 - s1 * x) * size,
        )
    }

    fn value(&self, w: Wave, x: f64) -> f64 {
        self.eval(w, x).0
    }

    /// `|f(x)|` with its rounding.
    fn at(&self, w: Wave, x: f64) -> f64 {
        let (v, err) = self.eval(w, x);
        v.abs() + err
    }

    fn err(&self, w: Wave, x: f64) -> f64 {
        self.eval(w, x).1
    }

    /// Where `tanh(hx)/h = r` (`x = r` at `h = 0`), if anywhere.
    fn solve(&self, r: f64) -> Option<f64> {
        let y = self.h * r;
        let x = if self.h == 0.0 {
            r
        } else if y.abs() < 1.0 {
            // atanh y = ln(1 + 2y/(1 − y))/2
            0.5 * cx::ln_1p(2.0 * y / (1.0 - y)) / self.h
        } else {
            f64::NAN
        };
        x.is_finite().then_some(x)
    }

    fn zero(&self, (p, k): Wave) -> Option<f64> {
        self.solve(-p / k)
    }

    fn turn(&self, (p, k): Wave) -> Option<f64> {
        let (c, h) = (self.c, self.h);
        self.solve(-(c * p + k) / (c * k + h * h * p))
    }

    /// From when on `|f|` falls: the extremum (sampled: two samples past
    /// it, whose computed time may be off by its rounding); never, should
    /// a zero have no extremum after it (not so in exact arithmetic).
    fn settled(&self, w: Wave) -> f64 {
        match (self.zero(w), self.turn(w)) {
            (_, Some(x)) if self.sampled => cx::floor(x) + 2.0,
            (_, Some(x)) => x,
            (None, None) => f64::NEG_INFINITY,
            (Some(_), None) => f64::INFINITY,
        }
    }

    fn decay_sum(&self) -> f64 {
        if self.sampled {
            1.0 / -cx::exp_m1(self.s0)
        } else {
            1.0 / -self.s0
        }
    }

    /// The part whose value at `x` is `Σ_{j≥0} f(x + jτ)` (`tau: Some(τ)`),
    /// or the tail from `x` on (`None`: `∫_x^∞ f`, sampled `Σ_{j≥x} f_j`).
    /// Each mode's share is geometric, `aᵢ = 1/(1 − e^{sᵢτ})` (`∫`:
    /// `−1/sᵢ`), so the coefficients are `k₀ m + K D` and `K m + k₀ h² D`
    /// with `m = (a₀ + a₁)/2` and `D = (a₀ − a₁)/(2h)`, the latter written
    /// without the difference.
    fn geometric(&self, (p, k): Wave, tau: Option<f64>) -> Wave {
        let s1 = self.s0 - 2.0 * self.h;
        let tau = match (tau, self.sampled) {
            (Some(tau), _) => tau,
            (None, true) => 1.0,
            (None, false) => {
                let (m, d) = (-self.c / (self.s0 * s1), 1.0 / (self.s0 * s1));
                return (p * m + k * d, k * m + p * self.h * self.h * d);
            }
        };
        let (g0, g1) = (-cx::exp_m1(self.s0 * tau), -cx::exp_m1(s1 * tau));
        let m = 0.5 * (1.0 / g0 + 1.0 / g1);
        let d = exp(self.s0 * tau) * self.q(tau) / (g0 * g1);
        (p * m + k * d, k * m + p * self.h * self.h * d)
    }

    /// The peak over `[t, end]`: at the ends or at the extremum (sampled:
    /// the samples around it).
    fn sup_between(&self, w: Wave, t: f64, end: f64) -> f64 {
        let last = if end.is_finite() {
            self.at(w, end)
        } else {
            0.0
        };
        self.peak_between(w, (t, self.at(w, t)), (end, last), self.turn(w))
    }

    /// [`Pair::sup_between`] given `|f|` at both ends (with its rounding)
    /// and the extremum [`Pair::turn`]: the larger end, or the extremum's
    /// value (sampled: the samples around it) where it lies inside.
    fn peak_between(
        &self,
        w: Wave,
        (t, at_t): (f64, f64),
        (end, at_end): (f64, f64),
        turn: Option<f64>,
    ) -> f64 {
        let mut best = at_t.max(at_end);
        if let Some(x) = turn {
            if self.sampled {
                let k = cx::floor(x);
                for k in [k - 1.0, k, k + 1.0, k + 2.0] {
                    if k >= t && k <= end {
                        best = best.max(self.at(w, k));
                    }
                }
            } else if x >= t && x <= end {
                best = best.max(self.at(w, x));
            }
        }
        best
    }

    /// `∫_t^∞ |f|` (sampled: `Σ_{k≥t} |f_k|`) from the tail `T`, split at
    /// the zero `z`: `|T(t) − T(z)| + |T(z)|`. Every split gives at most
    /// the truth (the triangle inequality) and the zero's gives it: the
    /// most over the candidates around the computed zero (sampled: the
    /// first sample past it, give or take one).
    fn l1_from(&self, w: Wave, t: f64) -> f64 {
        let tail = self.geometric(w, None);
        let at_t = self.value(tail, t);
        let mut best = at_t.abs();
        let mut err = self.err(tail, t);
        let mut split = |z: f64| {
            let at_z = self.value(tail, z);
            best = best.max((at_t - at_z).abs() + at_z.abs());
            err = err.max(self.err(tail, z));
        };
        if let Some(z) = self.zero(w) {
            if self.sampled {
                let k = cx::ceil(z);
                for k in [k - 1.0, k, k + 1.0] {
                    if k > t {
                        split(k);
                    }
                }
            } else if z > t {
                split(z);
            }
        }
        best + 3.0 * err
    }

    /// `Σ` over the windows `[x₀ + jτ, x₀ + (j+1)τ]`, `j ≥ 0`, of the peak
    /// in each (sampled: over the samples, `τ = N`): one by one until
    /// `|f|` falls, then each at its start, a geometric sum of one sign;
    /// should `|f|` still rise after [`RING_WINDOWS`] windows, the rest is
    /// bounded by [`Pair::windows_rest`].
    fn windows(&self, w: Wave, x0: f64, tau: f64) -> f64 {
        let (settled, turn) = (self.settled(w), self.turn(w));
        let (mut sum, mut x, mut at_x) = (0.0, x0, self.at(w, x0));
        for _ in 0..RING_WINDOWS {
            if x >= settled {
                break;
            }
            // (a window's end opens the next)
            let end = x + tau;
            let at_end = self.at(w, end);
            sum += self.peak_between(w, (x, at_x), (end, at_end), turn);
            (x, at_x) = (end, at_end);
        }
        if x >= settled {
            let g = self.geometric(w, Some(tau));
            sum + self.at(g, x)
        } else {
            sum + self.windows_rest(w, x, tau)
        }
    }

    /// A bound on the windows from `x` on: the one at `y` peaks at most at
    /// `e^{s₀y}(|k₀| + |K| q(y + τ))`, and `q(y + τ) ≤ q(x + τ) + y − x`.
    fn windows_rest(&self, w: Wave, x: f64, tau: f64) -> f64 {
        let (p, k) = w;
        let g = -cx::exp_m1(self.s0 * tau);
        let first = (p.abs() + k.abs() * self.q(x + tau)) / g;
        let ramp = k.abs() * tau * exp(self.s0 * tau) / (g * g);
        exp(self.s0 * x) * (first + ramp) + self.err(w, x) / g
    }
}

/// The eight functions from the divided differences at the subsets of
/// `[α₁, α₂, β₁, β₂]` (bit `i` of a mask for node `i`); with `blocks_only`
/// the four block functions, the coupling ones left at zero.
fn combine<S: Scalar>(nodes: &Nodes<S>, kernel: Kernel, blocks_only: bool) -> [f64; 8] {
    let masks = if blocks_only { &ORDER[..6] } else { &ORDER[..] };
    let f = Table::fill(nodes, kernel, masks);
    let g = |m: usize| f[m];
    let half = 0.5;
    if blocks_only {
        return [
            (g(1) + g(2)).real() * half,
            g(3).real(),
            (g(4) + g(8)).real() * half,
            g(12).real(),
            0.0,
            0.0,
            0.0,
            0.0,
        ];
    }
    [
        (g(1) + g(2)).real() * half,
        g(3).real(),
        (g(4) + g(8)).real() * half,
        g(12).real(),
        (g(5) + g(9) + g(6) + g(10)).real() * 0.25,
        (g(13) + g(14)).real() * half,
        (g(7) + g(11)).real() * half,
        g(15).real(),
    ]
}

/// `(sup_{s≥t}, ∫_t^∞)` of `K sⁿ/n! e^{−as}`, given `e_at = e^{−at}`.
fn tail_continuous(k: f64, n: u32, a: f64, t: f64, e_at: f64) -> (f64, f64) {
    let nf = f64::from(n);
    let g = |s: f64, e: f64| {
        let mut v = k * e;
        for i in 1..=n {
            v *= s / f64::from(i);
        }
        v
    };
    let sup = if t * a >= nf {
        g(t, e_at)
    } else {
        g(nf / a, exp(-a * (nf / a)))
    };
    // ∫_t^∞ sⁿ/n! e^{−as} ds = e^{−at} Σ_{j≤n} tʲ/j! a^{−(n−j+1)}
    let mut sum = 0.0;
    let mut tj = 1.0;
    for j in 0..=n {
        if j > 0 {
            tj *= t / f64::from(j);
        }
        sum += tj / cx::powi(a, (n - j + 1) as i32);
    }
    (sup, k * e_at * sum)
}

/// `(sup_{j≥k}, Σ_{j≥k})` of `K C(j, n) ρ^{j−n}` (`a = −ln ρ`): past the
/// peak (`k ≥ (n + 1)/(1 − ρ)`, and for `n = 0` from the start) the first
/// term and a geometric sum of the ratio there; before it, the whole
/// sequence's sum and the peak of `xⁿρ^{x−n}/n!` over real `x`.
fn tail_sampled(kc: f64, n: u32, a: f64, k: f64) -> (f64, f64) {
    let nf = f64::from(n);
    let g = -cx::exp_m1(-a); // 1 − ρ
    if n == 0 {
        // never rising: `ρᵏ`, and its sum by `1 − ρ` without cancellation
        let first = kc * exp(-k * a);
        return (first, first / g);
    }
    if k * g < nf + 1.0 {
        // whole sequence: Σ C(j, n) ρ^{j−n} = (1 − ρ)^{−n−1}; the peak, by
        // C(j, n) ≤ jⁿ/n!, at most (n/(ea))ⁿ ρ^{−n}/n! (at x = n/a)
        let total = kc / cx::powi(g, n as i32 + 1);
        let mut peak = exp(nf * (cx::ln(nf / a) - 1.0) + nf * a);
        for i in 1..=n {
            peak /= f64::from(i);
        }
        return (total.min(kc * peak), total);
    }
    let mut binom = 1.0;
    for i in 0..n {
        binom *= (k - f64::from(i)) / f64::from(i + 1);
    }
    let first = kc * binom * exp(-(k - nf) * a);
    // the ratio of the terms from k on is at most q = (k + 1)ρ/(k + 1 − n),
    // and 1 − q = ((k + 1)(1 − ρ) − n)/(k + 1 − n) without its cancellation
    let one_less = ((k + 1.0) * g - nf) / (k + 1.0 - nf);
    (first, first / one_less)
}

/// The decoupling `X` (`A X − X D = −C`) when every pole of one block is at
/// least 1 % of the larger magnitude of the two away from every pole of the
/// other (sampled: of the nodes `μ − 1`) and the solve is well conditioned
/// (`cond ≤ 10⁶`), with `|X|` inflated by its possible error for the
/// rounding bounds; `None` otherwise, and then the coupling functions carry
/// the signal. This is a speed path only: both forms are exact, and each
/// carries its own rounding budget.
fn decoupling(ba: &Block, bd: &Block, a: &M2, c: &M2, d: &M2) -> Option<(M2, M2)> {
    let size = ba
        .nodes
        .iter()
        .chain(&bd.nodes)
        .map(|z| z.abs())
        .fold(0.0, f64::max);
    // each pair's distance against the larger of its two poles: a pole
    // far from the others (a sampled mode near −1, say) does not make the
    // rest count as close
    let near = ba
        .nodes
        .iter()
        .flat_map(|x| {
            bd.nodes.iter().map(move |y| {
                let d = (*x - *y).abs();
                // (coinciding poles, zero ones among them, are near; a
                // NaN is refused below)
                if d > 0.0 || d.is_nan() {
                    d / x.abs().max(y.abs())
                } else {
                    0.0
                }
            })
        })
        .fold(f64::INFINITY, |m, v| {
            if v.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.min(v)
            }
        });
    if near.is_nan() || near < 1e-2 || size == 0.0 {
        return None;
    }
    let (x, cond) = sylvester(a, d, &(-c))?;
    // a non-normal block can make the Sylvester operator far worse
    // conditioned than the poles' distance suggests: then the coupling
    // functions are the safer form
    if cond.is_nan() || cond > 1e6 {
        return None;
    }
    // |δX| ≤ 16 cond ε ‖X‖: carried into the coefficients' rounding bounds
    // (which are 8ε times the absolute-value products)
    let xa = x.abs().add_scalar(2.0 * cond * x.amax());
    (x.iter().chain(xa.iter()).all(|v| v.is_finite())).then_some((x, xa))
}

/// Solves `A X − X B = C` for 2×2 matrices through the 4×4 Kronecker
/// system, with the system's condition number `‖K‖∞‖K⁻¹‖∞`.
fn sylvester(a: &M2, b: &M2, c: &M2) -> Option<(M2, f64)> {
    // vec(AX − XB) = (I⊗A − Bᵀ⊗I) vec(X), column-major vec
    let mut k = M4::zeros();
    for j in 0..2 {
        for i in 0..2 {
            for cj in 0..2 {
                for ci in 0..2 {
                    let mut v = 0.0;
                    if cj == j {
                        v += a[(i, ci)];
                    }
                    if ci == i {
                        v -= b[(cj, j)];
                    }
                    k[(2 * j + i, 2 * cj + ci)] = v;
                }
            }
        }
    }
    let inv = k.try_inverse()?;
    let norm = |m: &M4| m.abs().column_sum().max();
    let cond = norm(&k) * norm(&inv);
    let rhs = V4::new(c[(0, 0)], c[(1, 0)], c[(0, 1)], c[(1, 1)]);
    let v = k.lu().solve(&rhs)?;
    Some((M2::new(v[0], v[2], v[1], v[3]), cond))
}

/// The power of two `s` nearest `√|m₁₀/m₀₁|` (within `2^±60`, one when
/// either is zero): `diag(1, s)⁻¹ m diag(1, s)` has off-diagonal entries of
/// about equal size.
fn balance(m: &M2) -> f64 {
    let (q, r) = (m[(0, 1)].abs(), m[(1, 0)].abs());
    if q == 0.0 || r == 0.0 {
        return 1.0;
    }
    let target = r / q;
    let (mut s, mut k) = (1.0_f64, 0);
    while s * s < 0.5 * target && k < 60 {
        s *= 2.0;
        k += 1;
    }
    while s * s > 2.0 * target && k > -60 {
        s *= 0.5;
        k -= 1;
    }
    s
}

/// `[[a, b], [0, c]]` from 2×2 blocks.
pub(crate) fn upper_block(a: &M2, b: &M2, c: &M2) -> M4 {
    let mut m = M4::zeros();
    m.fixed_view_mut::<2, 2>(0, 0).copy_from(a);
    m.fixed_view_mut::<2, 2>(0, 2).copy_from(b);
    m.fixed_view_mut::<2, 2>(2, 2).copy_from(c);
    m
}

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
const MAX_WINDOWS: u32 = 48;

/// What a walk may spend, in units of about 750 instructions (a grid point
/// of a decoupled continuous loop costs two: [`Loop::max_points`]): past it
/// the rest is bounded from where the walk stands (closed forms where the
/// blocks have them, [`Beat`] where they beat, the envelopes otherwise).
/// That keeps every call's time bounded whatever the loop, at the price of
/// a looser, still sound, bound for the loop that needs more: one ringing
/// for hundreds of periods, or with time constants spread over dozens of
/// decades. Set so that the slowest calls found stay near 0.8M
/// instructions (`cert_cost -- scan … near`: 0.81M, 60 µs here).
const BUDGET: u32 = 800;

/// Streaming state of one signal along the grid.
struct Track {
    f: f64,
    df: f64,
    /// the second derivative (sampled: difference), for [`hidden_turn`]
    /// and the extremum tests
    ddf: f64,
    /// bounds on the third and fourth derivatives' magnitudes from the
    /// last look on (continuous time, [`Track::bound_jets`])
    k3: f64,
    k4: f64,
    /// antiderivative at the start of the current zero-free segment
    seg_int: f64,
    /// value at the start of the current monotone segment
    seg_f: f64,
    l1: f64,
    tv: f64,
    sup: f64,
    /// zero-free and monotone segments closed (for the rounding budget)
    segments: f64,
    /// critical point found in the current grid interval: `(t, |f|)`
    pending: Option<(f64, f64)>,
    /// evaluations spent locating zeros and extrema
    work: u32,
    /// rounding bounds of the values of `f`, `f'`, `f''` and of the
    /// antiderivative (see [`LOCATE`]), and of the integrals of `|f|` and
    /// `|f'|`: those of the whole signal, kept when a fast block is muted
    noise_f: f64,
    noise_df: f64,
    noise_ddf: f64,
    noise_d3: f64,
    noise_int: f64,
    noise_f1: f64,
    noise_df1: f64,
    /// what the muted block's part may add to the peak from the time it
    /// was muted on
    sup_extra: f64,
    /// a peak-only signal whose envelope from here on is below its peak:
    /// nothing later can raise it, so it is no longer followed
    retired: bool,
    window_max: f64,
    windows: f64,
    windows_seen: f64,
    /// `l1` and `tv` when window-by-window accounting stopped
    l1_mark: f64,
    tv_mark: f64,
}

impl Track {
    fn new(lp: &Loop, s: &Signal, b0: &[f64; 8]) -> Self {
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
    /// turns the one-evaluation certificates of [`root`] off.
    fn bound_jets(&mut self, j: &Jets, sup: &[f64; 8]) {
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
    fn below_peak(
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
    fn close_window(&mut self, s: &Signal, at: f64, b: &[f64; 8]) {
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
    fn end_step(&mut self) {
        if let Some((_, fc)) = self.pending.take() {
            self.window_max = self.window_max.max(fc);
        }
        self.window_max = self.window_max.max(self.f.abs());
    }

    fn split(&mut self, s: &Signal, b: &[f64; 8]) {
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
    fn finish(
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

/// Most steps a walk ends early at a [`hidden_turn`].
const MAX_SPLITS: u32 = 256;

/// What the envelope past the grid may add to a norm, relative to the norm
/// accumulated so far, for the walk to stop early: far below the rounding
/// of the references the certificates are tested against, and it is added
/// to the bound, not dropped.
const NEGLIGIBLE: f64 = 1e-9;

/// A zero or an extremum is located until what its misplacement may add
/// to a norm is a tenth of the rounding of the values, or of this much of
/// the norm so far: a few Newton steps more than √ε of the time would take,
/// for bounds that are tight to 1e-12.
const LOCATE: f64 = 1e-12;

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
fn checkpoint<const K: usize>(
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
fn fast_ringing(lp: &Loop) -> Option<usize> {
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
fn look_after(lp: &Loop, t: f64, ringing: bool) -> f64 {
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
fn hidden_turn<const K: usize>(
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
fn values<const K: usize>(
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

/// The cubic Hermite interpolant on `[0, 1]` at `s`, from the values and
/// slopes `(v0, m0)` at 0 and `(v1, m1)` at 1.
fn cubic((v0, m0): (f64, f64), (v1, m1): (f64, f64), s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * v0
        + (s3 - 2.0 * s2 + s) * m0
        + (3.0 * s2 - 2.0 * s3) * v1
        + (s3 - s2) * m1
}

/// A point of a function being located: time, the value and its first
/// three derivatives (for [`septic`]).
#[derive(Debug, Clone, Copy)]
struct Jet {
    t: f64,
    v: [f64; 4],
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
struct Knot {
    t: f64,
    v: f64,
    d: f64,
}

/// Processes the grid interval `(t0, t1]` for one signal (`f`, `f'`, `f''`
/// at `t1` given, from [`values`]; the bases at the ends, read only where
/// the signal has [`Jets`]): zeros, critical points, running maximum.
/// `sup_only`: nothing but the signal's peak is wanted (no integral, no
/// dwell windows), so an extremum that cannot raise the peak is not
/// located.
fn advance(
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
fn hermite(a: Knot, b: Knot) -> f64 {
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
struct Search<'a> {
    m: (&'a Modal, &'a Modal, &'a Modal),
    noise: (f64, f64, f64),
    k3: f64,
    tol: f64,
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
fn certified(q: &Search, (x, v, d, dd): (f64, f64, f64, f64), (lo, hi): (f64, f64)) -> Option<f64> {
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
fn septic(a: Jet, b: Jet) -> Option<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn jet(t: f64, f: impl Fn(f64) -> [f64; 4]) -> Jet {
        Jet { t, v: f(t) }
    }

    /// A damped ring `e^{−t/5} sin 3t` and its first three derivatives.
    fn ring(t: f64) -> [f64; 4] {
        let (a, w) = (-0.2, 3.0);
        // derivatives of e^{at} sin(wt): Im((a + iw)^n e^{(a+iw)t})
        let z = C::new(a, w);
        let e = C::new(a * t, w * t).exp_t(1.0);
        let mut p = C::new(1.0, 0.0);
        let mut out = [0.0; 4];
        for v in &mut out {
            *v = (p * e).im;
            p = p * z;
        }
        out
    }

    #[test]
    fn septic_starts_within_1e8_of_a_step() {
        // steps of π/4 of phase (the grid's widest) around each zero
        let w = core::f64::consts::PI / 12.0;
        for k in 1..=6 {
            let root = f64::from(k) * core::f64::consts::PI / 3.0;
            for shift in [0.05, 0.3, 0.5, 0.7, 0.95] {
                let a = root - shift * w;
                let x = septic(jet(a, ring), jet(a + w, ring)).unwrap();
                assert!(
                    (x - root).abs() <= 1e-8 * w,
                    "{k} {shift}: {x} against {root}"
                );
            }
        }
        // no jets (NaN derivatives): no start
        let nan = |t: f64| [t - 1.0, 1.0, 0.0, f64::NAN];
        assert_eq!(septic(jet(0.5, nan), jet(1.5, nan)), None);
    }

    /// `m(t) = t³ + t`, root 0, `|m'''| = 6`: Newton's doubled step holds
    /// the root only from `|x| ≤ 1`; every certificate given must hold it,
    /// and bound `∫|m|` from `x` to it; one is given near the root.
    #[test]
    fn one_evaluation_certificates_hold_the_root() {
        let zero = Modal {
            k: [0.0; 8],
            ka: [0.0; 8],
            blocks: true,
        };
        let q = Search {
            m: (&zero, &zero, &zero),
            noise: (1e-16, 1e-16, 1e-16),
            k3: 6.0,
            tol: f64::INFINITY,
        };
        let mut given = 0;
        for i in 0..=120 {
            let x = 10f64.powf(-12.0 + 0.1 * f64::from(i));
            for x in [x, -x] {
                let (v, d, dd) = (x * x * x + x, 3.0 * x * x + 1.0, 6.0 * x);
                let Some(slack) = certified(&q, (x, v, d, dd), (-10.0, 10.0)) else {
                    continue;
                };
                given += 1;
                let end = x - 2.0 * v / d;
                assert!(end * x <= 0.0, "{x}: the root is not between {x} and {end}");
                let integral = 0.25 * x.powi(4) + 0.5 * x * x;
                assert!(slack >= integral, "{x}: slack {slack} below {integral}");
            }
        }
        assert!(given >= 100, "{given}");
        // far from the root, or outside the bracket: none
        assert_eq!(certified(&q, (2.0, 10.0, 13.0, 12.0), (-10.0, 10.0)), None);
        assert_eq!(certified(&q, (0.1, 0.101, 1.03, 0.6), (0.05, 0.1)), None);
    }

    /// A sampled ring `R e^{σk} cos(ωk − φ)` (`ρ = e^σ` a sample).
    fn sampled_ring(sigma: f64, omega: f64) -> Ring {
        let mu = C::new(exp(sigma) * omega.cos(), exp(sigma) * omega.sin());
        Ring {
            at: 0,
            other: 2,
            sigma,
            omega,
            psi: cx::atan2(sigma, omega),
            im: mu.im,
            delta: Some(mu - C::new(1.0, 0.0)),
        }
    }

    /// Brute force `Σ_{k≥a} |R e^{σk} cos(ωk − φ)|`, to where the terms are
    /// below 1e-18 of the first.
    fn ring_sum(sigma: f64, omega: f64, (r, phi): (f64, f64), a: f64) -> f64 {
        let mut k = a;
        let mut sum = 0.0;
        while exp(sigma * (k - a)) > 1e-18 {
            sum += (r * exp(sigma * k) * (omega * k - phi).cos()).abs();
            k += 1.0;
        }
        sum
    }

    #[test]
    fn euler_maclaurin_bounds_slow_rings_from_above() {
        // slow rings, ζ from 0.002 to 0.3, turning 0.003 to 0.2 a sample;
        // the bound within ω²/3 of the sum (measured up to ω²/10)
        for (zeta, omega) in [
            (0.002, 0.003),
            (0.02, 0.01),
            (0.05, 0.03),
            (0.3, 0.2),
            (0.01, 0.2),
        ] {
            let sigma = -zeta * omega;
            let ring = sampled_ring(sigma, omega);
            for (phi, a) in [(0.0, 0.0), (1.3, 17.0), (-2.0, 401.0)] {
                let wave = (2.5, phi);
                let at_a = (wave.0 * exp(sigma * a) * (omega * a - phi).cos()).abs();
                let bound = ring.euler_maclaurin(wave, a, at_a);
                let sum = ring_sum(sigma, omega, wave, a);
                assert!(bound >= sum, "{zeta} {omega} {phi} {a}: {bound} < {sum}");
                assert!(
                    bound <= sum * (1.0 + omega * omega / 3.0),
                    "{zeta} {omega} {phi} {a}: {bound} against {sum}"
                );
                // and the tail sums through it agree: never below
                let tail = ring.l1_from(wave, a);
                assert!(tail >= sum * (1.0 - 1e-12), "{tail} < {sum}");
            }
        }
    }

    #[test]
    fn ring_near_bounds_the_samples_next_to_an_extremum() {
        for (sigma, omega) in [(-1e-4, 0.01), (-0.002, 0.2), (-0.05, 0.2), (0.0, 0.1)] {
            let psi = cx::atan2(sigma, omega);
            let (s_psi, c_psi) = cx::sin_cos(psi);
            for i in 0..=40 {
                let d = -1.0 + f64::from(i) / 20.0;
                let exact = exp(sigma * d) * (psi + omega * d).cos().abs();
                let bound = ring_near(sigma * d, omega * d, (psi, s_psi, c_psi));
                assert!(bound >= exact, "{sigma} {omega} {d}: {bound} < {exact}");
                // (what the Taylor bounds drop: sixth powers, and `y³`)
                assert!(
                    bound <= exact + 1e-4,
                    "{sigma} {omega} {d}: {bound} against {exact}"
                );
            }
        }
    }

    #[test]
    fn sampled_tails_bound_the_sequence() {
        // sup and sum of C(j, n) ρ^{j−n} from j = k on, term by term
        for n in 0..=3u32 {
            for rho in [0.5, 0.99, 0.9999, (-0.3f64).exp()] {
                let a = -rho.ln();
                for k in [0.0, 1.0, 3.0, 50.0, 300.0, 20_000.0, 200_000.0] {
                    let (sup, sum) = tail_sampled(1.0, n, a, k);
                    let (mut best, mut total) = (0.0f64, 0.0);
                    let mut j = k;
                    loop {
                        let mut c = 1.0;
                        for i in 0..n {
                            c *= (j - f64::from(i)) / f64::from(i + 1);
                        }
                        let term = c.max(0.0) * rho.powf(j - f64::from(n));
                        (best, total) = (best.max(term), total + term);
                        let past = j > k + f64::from(n) / (1.0 - rho);
                        if past && (term < 1e-18 * total || term < 1e-300) {
                            break;
                        }
                        j += 1.0;
                    }
                    let at = (n, rho, k, sup, sum, best, total);
                    assert!(sup >= best * (1.0 - 1e-12), "{at:?}");
                    assert!(sum >= total * (1.0 - 1e-12), "{at:?}");
                    // (the peak of xⁿρ^{x−n}/n! over real x, and the whole
                    // sum, before the peak; the ratio at k past it)
                    assert!(sup <= 3.0 * best + 1e-300, "{at:?}");
                    if n == 0 {
                        assert!(sum <= total * (1.0 + 1e-12), "{at:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn near_curve_bounds_the_samples_next_to_an_extremum() {
        // cos ψ − k d² against e^{σd} cos(ψ + ωd), including a ring so damped
        // that it has no curve (ω − ψ past π/2) and one turning too fast
        let mut curved = 0;
        for (sigma, omega) in [
            (-1e-4, 0.01),
            (-2.5e-5, 0.0089),
            (-0.01, 0.05),
            (-0.04, 0.05),
            (-1e-7, 1e-5),
            (-0.002, 0.1),
            (-0.05, 0.09),
            (-2.0, 0.05),
            (-1e-4, 0.11),
        ] {
            let psi = cx::atan2(sigma, omega);
            let Some(k) = near_curve(sigma, omega, psi) else {
                continue;
            };
            curved += 1;
            let c_psi = psi.cos();
            for i in 0..=400 {
                let d = -0.5 + f64::from(i) / 400.0;
                let exact = exp(sigma * d) * (psi + omega * d).cos().abs();
                let bound = c_psi - k * d * d;
                // (up to the rounding of both sides, which the windows'
                // sum carries as `256ε` of the envelope a window)
                assert!(
                    bound + 4.0 * f64::EPSILON >= exact,
                    "{sigma} {omega} {d}: {bound} < {exact}"
                );
                // (the curvature's change over `|d| ≤ 1/2` and the millionth)
                let lam = sigma.hypot(omega);
                let slack = lam.powi(3) / 8.0 + 1e-6 * lam * lam + 1e-15;
                assert!(
                    bound <= exact + slack,
                    "{sigma} {omega} {d}: {bound} against {exact}"
                );
            }
        }
        assert_eq!(curved, 7, "the two edge rings must have no curve");
    }

    #[test]
    fn amplitude_peak_holds_the_amplitude() {
        // e^{−σs}|A₁ + A₂E(s)| sampled finely, against the bound
        let cases = [
            (C::new(1.0, 0.0), C::new(0.02, 0.0), C::new(0.0, 0.0), 0.02),
            (
                C::new(0.3, -1.0),
                C::new(-0.01, 0.03),
                C::new(-0.005, 0.009),
                0.02,
            ),
            (C::new(0.0, 0.0), C::new(1.0, 1.0), C::new(-0.01, 0.0), 0.03),
            (C::new(2.0, 0.0), C::new(-0.1, 0.0), C::new(-0.5, 1.5), 0.5),
            (C::new(2.0, 0.0), C::new(-0.1, 0.0), C::new(-1.0, 3.0), 0.5),
        ];
        for (a1, a2, delta, sigma) in cases {
            let bound = beat::amplitude_peak(a1, a2, delta, sigma);
            let mut best = 0.0_f64;
            for i in 0..200_000 {
                let s = f64::from(i) * 0.01;
                let e = if delta.abs() == 0.0 {
                    C::new(s, 0.0)
                } else {
                    (delta.exp_t(s) - C::new(1.0, 0.0)) / delta
                };
                best = best.max(exp(-sigma * s) * (a1 + a2 * e).abs());
            }
            assert!(bound >= best, "{a1:?} {a2:?} {delta:?}: {bound} < {best}");
            if delta.abs() > 4.0 * sigma {
                // fast beats are left to the rings' peaks
                assert!(bound.is_infinite());
                continue;
            }
            assert!(
                bound <= best * (1.0 + 3e-3),
                "{a1:?} {a2:?} {delta:?}: {bound} against {best}"
            );
        }
    }

    #[test]
    fn fast_floors_are_floors() {
        for x in [0.0, 0.3, 1.0, 2.5, 1e15, 4.4e15, 4.6e15, 1e300] {
            assert_eq!(floor_fast(x), cx::floor(x), "{x}");
            assert_eq!(ceil_fast(x), cx::ceil(x), "{x}");
        }
    }
}
