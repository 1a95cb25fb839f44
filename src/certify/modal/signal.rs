//! The loop and its signals: the two diagonal blocks, the eight functions
//! of time every signal is made of and their evaluation, and a signal as
//! a combination of them with its derived rows. The rest of `modal` builds
//! on these; they stand apart from the norms so that what a signal is can
//! be read without how it is walked.

use nalgebra::{RowVector2, Vector2};

use super::cx::{self, exp, Scalar, C};
use super::dd::{Kernel, Nodes, Table, ORDER};
use super::rest::Slow;
use super::{KAPPA, M2, M4, R4, V4};
use crate::math::{eigenvalues, Eigen2};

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
    pub(super) nodes: [C; 2],
    n: M2,
    /// continuous: `a = −max Re λ`; sampled: `a = −ln max|μ|` (> 0 when
    /// stable, either way the decay per unit time)
    pub(super) rate: f64,
    /// sampled only: `ρ = max|μ|`
    pub(super) rho: f64,
    /// constant of the `p₁` envelope: `|p₁| ≤ pc·(e^{−at} or ρᵏ)`
    pub(super) pc: f64,
    /// continuous: `|Im λ|` (rad/s); sampled: `max |arg μ|` (rad/sample)
    pub(super) omega: f64,
    /// largest `|λ|` (continuous)
    size: f64,
    /// how long the oscillating nodes last (50 of their time constants)
    pub(super) osc_life: f64,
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
    pub(super) k: [f64; 8],
    pub(super) ka: [f64; 8],
    /// decoupled: the coupling coefficients (the last four) are zero
    pub(super) blocks: bool,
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
    pub(super) fn size(&self, s: &[f64; 8]) -> f64 {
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
    pub(super) fn rounding_part(&self, o: usize, tails: &[(f64, f64); 8]) -> (f64, f64) {
        let (x, y) = (self.ka[o], self.ka[o + 1]);
        (
            x * tails[o].0 + y * tails[o + 1].0,
            x * tails[o].1 + y * tails[o + 1].1,
        )
    }

    /// `(sup, ∫)` from the time of `tails` on of its part on the block
    /// whose first function is `o`.
    pub(super) fn part(&self, o: usize, tails: &[(f64, f64); 8]) -> (f64, f64) {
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
    pub(super) f: Modal,
    pub(super) df: Modal,
    pub(super) ddf: Modal,
    pub(super) int: Modal,
    /// the row and the initial state it was made from (balanced
    /// coordinates), for [`Loop::jets`]
    rows: (R4, V4),
    /// the block dropped by [`Signal::without`], if any
    muted: Option<usize>,
    /// only the peak is wanted: zero crossings are not located, and the
    /// integral (or sum) is reported as infinite
    pub(super) peak_only: bool,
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

    pub(super) fn without(&mut self, o: usize) {
        for m in [&mut self.f, &mut self.df, &mut self.ddf, &mut self.int] {
            m.without(o);
        }
        self.muted = Some(o);
    }
}

/// A signal's third and fourth derivatives, for the root searches' starts
/// ([`septic`]) and their one-evaluation certificates ([`certified`]).
///
/// [`septic`]: super::search::septic
/// [`certified`]: super::search::certified
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Jets {
    pub(super) d3: Modal,
    pub(super) d4: Modal,
}

/// The loop: its blocks, the coupling, and the maps that give derived
/// signals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Loop {
    pub(super) time: Time,
    pub(super) a: Block,
    pub(super) d: Block,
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
    pub(super) real: Option<Nodes<f64>>,
    /// when the two blocks' poles are well apart: `X` with `A X − X D = −C`
    /// and `|X|` inflated by its solve's conditioning. Then
    /// `Mᵗ = T diag(f(A), f(D)) T⁻¹`, `T = [[I, X], [0, I]]`, and a signal
    /// needs only the four block functions (no coupling functions).
    pub(super) decoupled: Option<(M2, M2)>,
    /// rounding budget per unit term size
    budget: f64,
    /// the diagonal similarity `S` (powers of two) that balances each block:
    /// the loop is held as `S⁻¹ Φ S`, a signal `c Mᵗ s₀` as `(c S)·(S⁻¹ s₀)`
    scale: V4,
    /// the slow block in closed form ([`Loop::slow`])
    pub(super) slow: Option<Slow>,
    /// the other block in closed form, for the rest past a walk that ends
    /// before that block's part has died out ([`Loop::rest`])
    pub(super) other: Option<Slow>,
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
    pub(super) fn jets(&self, s: &Signal) -> Jets {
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

    /// Rounding bounds of a signal's values and of its integral (or sum):
    /// the functions' own rounding (the budget times the terms' size) plus
    /// the coefficients' (their bounds `ka` times the functions' sizes).
    pub(super) fn rounding(&self, m: &Modal) -> (f64, f64) {
        let sup: [f64; 8] = core::array::from_fn(|i| self.young[i].0);
        let sum: [f64; 8] = core::array::from_fn(|i| self.young[i].1);
        let ((vs, es), (vl, el)) = (m.sizes(&sup), m.sizes(&sum));
        (self.budget * (vs + es) + es, self.budget * (vl + el) + el)
    }

    /// Time scales: `(slowest decay rate, fastest scale)`.
    pub(super) fn scales(&self) -> (f64, f64) {
        let slow = self.a.rate.min(self.d.rate);
        let fast = self.a.size.max(self.d.size);
        (slow, fast)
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
