//! Divided differences of `z ↦ e^{zt}` (continuous time) and `z ↦ zᵏ`
//! (sampled time) at any subset of four complex nodes, with no special case
//! for coinciding nodes.
//!
//! A subset whose nodes lie close together, measured on the scale of the
//! function (`diameter·t ≤ 1/2` for the exponential, `k·diameter ≤ |centre|/4`
//! for the power), is evaluated by the Taylor series about its centre,
//! `f[z₁…zₘ] = Σⱼ aⱼ₊ₘ₋₁ hⱼ(z − c)` with `aᵢ` the Taylor coefficients of `f`
//! and `hⱼ` the complete homogeneous symmetric polynomials: confluent and
//! nearly confluent nodes are the same case, and the series converges like
//! `1/j!`. A subset spread wider is split at its two farthest nodes,
//! `f[S] = (f[S∖{zⱼ}] − f[S∖{zᵢ}])/(zᵢ − zⱼ)`, dividing by at least the
//! function's own scale, so the difference loses at most a small constant
//! factor (about `1/(1 − e^{−1/2})`) to cancellation. Each subset is
//! evaluated once, in an order that has its parts ready ([`ORDER`]).

use super::cx::{near_pow_pair, pair, pair_exp, powi, Pow1p, PowPair, Scalar, C};

/// Which function the differences are of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kernel {
    /// `e^{zt}` at time `t ≥ 0`.
    Exp(f64),
    /// `zᵏ` at sample `k`, the nodes given as `δ = z − 1` (sampled loops
    /// live near `z = 1`, where `z` itself would lose `δ`'s digits).
    Pow(u64),
}

/// Most terms of the Taylor series (`1/24! ≈ 1.6e-24`).
const TERMS: usize = 24;

/// Terms enough for a series majorized by `Σ rʲ/j!`, `r ≤ 1`: the first
/// `J` with `r^J/J! < 2⁻⁶⁰` (the rest then sums below 2⁻⁵⁹ of the first).
/// Subsets are expanded only for `r ≤ 1/2` (at most 13 terms).
fn terms(r: f64) -> usize {
    let mut bound = 1.0;
    for j in 1..TERMS {
        bound *= r / j as f64;
        if bound < 8.7e-19 {
            return j + 1;
        }
    }
    TERMS
}

/// What does not depend on time about each subset of the nodes: its
/// members, the farthest pair, the centre and the offsets from it.
///
/// Kept small (byte indices, per-node data in [`Nodes`]): a `Nodes` holds
/// sixteen of these, a loop two `Nodes`, and loops are passed by value
/// through stack frames that must fit a microcontroller's RAM (the
/// `ci/cortex-m3` run overflows its 64 KiB stack when they grow).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Subset<S> {
    m: u8,
    idx: [u8; 4],
    far: f64,
    pair: (u8, u8),
    centre: S,
    u: [S; 4],
    /// for a single node: the index of its conjugate, if listed before it
    conj: Option<u8>,
    /// for a real pair: what its powers' closed form needs besides the
    /// nodes' own logarithmic forms (`Nodes::leaf`)
    pow: Option<PowPair>,
    /// `|1 + centre|`
    centre_size: f64,
}

/// Four nodes (two per block, a complex pair as `(z, z̄)`) with their
/// subsets' geometry, computed once per loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Nodes<S> {
    nodes: [S; 4],
    sub: [Subset<S>; 16],
    /// the subset of the conjugate nodes (the same mask when closed under
    /// conjugation): its divided difference is the conjugate
    conj: [u8; 16],
    /// how [`Table::fill`] takes each subset ([`Way`])
    way: [Way; 16],
    /// each node's `1 + z` in logarithmic form (for `zᵏ`)
    leaf: [Pow1p; 4],
}

/// How a subset's value is had, decided once per loop from its nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Way {
    /// the conjugate of its conjugate subset's, which [`ORDER`] lists first
    Twin,
    /// a single node's function value
    Leaf,
    /// a conjugate pair: `Im f(a) / Im a`
    Pair,
    /// by the size of the subset on the function's scale ([`Table::compute`])
    Spread,
}

impl<S: Scalar> Nodes<S> {
    pub(crate) fn new(nodes: [S; 4]) -> Self {
        let sub = core::array::from_fn(|mask| {
            let mut idx = [0usize; 4];
            let mut m = 0;
            for i in (0..4).filter(|i| mask & (1 << i) != 0) {
                idx[m] = i;
                m += 1;
            }
            let (mut far, mut pair) = (0.0_f64, (idx[0], idx[1]));
            let mut centre = S::ZERO;
            for i in 0..m {
                centre = centre + nodes[idx[i]];
                for j in i + 1..m {
                    let d = (nodes[idx[i]] - nodes[idx[j]]).modulus();
                    if d > far {
                        (far, pair) = (d, (idx[i], idx[j]));
                    }
                }
            }
            let centre = if m > 0 {
                centre.scale(1.0 / m as f64)
            } else {
                S::ZERO
            };
            let u = core::array::from_fn(|j| {
                if j < m {
                    nodes[idx[j]] - centre
                } else {
                    S::ZERO
                }
            });
            let z = nodes[idx[0]];
            let conj = (m == 1 && !z.is_real())
                .then(|| (0..idx[0]).find(|&j| nodes[j] == z.conj()))
                .flatten();
            let pow = (m == 2 && nodes[idx[0]].is_real() && nodes[idx[1]].is_real()).then(|| {
                let (a, b) = (nodes[idx[0]].real(), nodes[idx[1]].real());
                if a >= b {
                    PowPair::new(a, b)
                } else {
                    PowPair::new(b, a)
                }
            });
            // (indices below four)
            let byte = |i: usize| i as u8;
            Subset {
                m: byte(m),
                idx: idx.map(byte),
                far,
                pair: (byte(pair.0), byte(pair.1)),
                centre,
                u,
                conj: conj.map(byte),
                pow,
                centre_size: (S::ONE + centre).modulus(),
            }
        });
        // each node's conjugate: its block partner when the block's pair is
        // complex, itself when real (a permutation, so masks map to masks)
        let partner: [usize; 4] = core::array::from_fn(|i| {
            let other = i ^ 1;
            if !nodes[i].is_real() && nodes[other] == nodes[i].conj() {
                other
            } else {
                i
            }
        });
        let conj = core::array::from_fn(|mask| {
            (0..4)
                .filter(|i| mask & (1 << i) != 0)
                .fold(0u8, |m, i| m | (1 << partner[i]))
        });
        let position = |mask: u8| ORDER.iter().position(|&m| m == mask);
        let way = core::array::from_fn(|mask: usize| {
            let (sub, twin) = (&sub[mask], conj[mask]);
            let (i, j) = (usize::from(sub.idx[0]), usize::from(sub.idx[1]));
            if mask == 0 {
                Way::Spread
            } else if usize::from(twin) != mask && position(twin) < position(mask as u8) {
                Way::Twin
            } else if sub.m == 1 {
                Way::Leaf
            } else if sub.m == 2 && !nodes[i].is_real() && nodes[i] == nodes[j].conj() {
                Way::Pair
            } else {
                Way::Spread
            }
        });
        Self {
            nodes,
            sub,
            conj,
            way,
            leaf: nodes.map(S::pow1p_form),
        }
    }
}

impl<S: Scalar> Nodes<S> {
    /// A single node's function value, as [`Table::get`] computes it for a
    /// node whose conjugate is not listed before it.
    fn leaf(&self, i: usize, kernel: Kernel) -> S {
        match kernel {
            Kernel::Exp(t) => self.nodes[i].exp_t(t),
            Kernel::Pow(k) => S::from_c(self.leaf[i].pow(k)),
        }
    }

    /// `zᵏ[zᵢ, zⱼ]` for a real pair, in the closed form of [`PowPair`],
    /// given the nodes' powers `(fᵢ, fⱼ)`.
    fn pair_at(
        &self,
        p: &PowPair,
        (i, j): (usize, usize),
        k: u64,
        (fi, fj): (S, S),
    ) -> Option<f64> {
        // the order `PowPair::new` was given: the larger node first
        if self.nodes[i].real() >= self.nodes[j].real() {
            p.at(k, &self.leaf[j], (fi.real(), fj.real()))
        } else {
            p.at(k, &self.leaf[i], (fj.real(), fi.real()))
        }
    }

    /// `((f(zᵢ) + f(zᵢ₊₁))/2, f[zᵢ, zᵢ₊₁])` for the block of nodes `i`,
    /// `i + 1`, with the same arithmetic as [`Table`] (so the same bits);
    /// `None` where the table would take its Taylor series.
    pub(crate) fn block(&self, i: usize, kernel: Kernel) -> Option<(f64, f64)> {
        // a node whose conjugate sits in the other block: the table's way
        if self.sub[1 << i].conj.is_some() {
            return None;
        }
        let fa = self.leaf(i, kernel);
        let fb = match self.sub[2 << i].conj {
            Some(j) if usize::from(j) == i => fa.conj(),
            Some(_) => return None,
            None => self.leaf(i + 1, kernel),
        };
        let p0 = (fa + fb).real() * 0.5;
        let sub = &self.sub[3 << i];
        let (a, b) = (self.nodes[i], self.nodes[i + 1]);
        if !a.is_real() && a == b.conj() {
            return Some((p0, fa.imag() / a.imag()));
        }
        let scale = match kernel {
            Kernel::Exp(t) => sub.far * t,
            Kernel::Pow(k) => 2.0 * (k as f64) * sub.far,
        };
        if a.is_real() && b.is_real() && scale <= 1.0 {
            let closed = match (kernel, &sub.pow) {
                // e^{hi·t} is the leaf already there
                (Kernel::Exp(t), _) => Some(if a.real() >= b.real() {
                    pair_exp(a.real(), b.real(), fa.real(), t)
                } else {
                    pair_exp(b.real(), a.real(), fb.real(), t)
                }),
                (Kernel::Pow(k), Some(p)) => self.pair_at(p, (i, i + 1), k, (fa, fb)),
                (Kernel::Pow(k), None) => pair(a, b, None, k).map(S::real),
            };
            if let Some(v) = closed {
                return Some((p0, v));
            }
        }
        let r = match kernel {
            Kernel::Exp(t) => sub.far * t,
            Kernel::Pow(k) => {
                let c = sub.centre_size;
                if sub.far == 0.0 {
                    0.0
                } else if c > 0.0 {
                    (k as f64) * sub.far / c * 2.0
                } else {
                    f64::INFINITY
                }
            }
        };
        if r <= 0.5 {
            return None;
        }
        // the split at the pair (i, i + 1): f[a, b] = (f(a) − f(b))/(a − b)
        debug_assert_eq!(sub.pair, (i as u8, i as u8 + 1));
        Some((p0, ((fa - fb) / (a - b)).real()))
    }
}

/// The subsets, in an order that lists each after those its value is
/// built from (its members, the two it is split into) and after its
/// conjugate when that comes first: every subset ([`Table::fill`] of the
/// eight functions) or the blocks' alone (the first six).
pub(crate) const ORDER: [u8; 15] = [1, 2, 4, 8, 3, 12, 5, 9, 6, 10, 13, 14, 7, 11, 15];

pub(crate) struct Table<'a, S> {
    nodes: &'a Nodes<S>,
    kernel: Kernel,
    memo: [S; 16],
}

impl<'a, S: Scalar> Table<'a, S> {
    /// `f[zᵢ : bit i of mask set]` for each `mask` of `masks` (a prefix of
    /// [`ORDER`]), indexed by mask. A straight pass: each value reads those
    /// it is built from, already there.
    pub(crate) fn fill(nodes: &'a Nodes<S>, kernel: Kernel, masks: &[u8]) -> [S; 16] {
        let mut tab = Self {
            nodes,
            kernel,
            memo: [S::ZERO; 16],
        };
        for &mask in masks {
            let m = usize::from(mask);
            let sub = &nodes.sub[m];
            tab.memo[m] = match nodes.way[m] {
                Way::Twin => tab.memo[usize::from(nodes.conj[m])].conj(),
                Way::Leaf => nodes.leaf(usize::from(sub.idx[0]), kernel),
                Way::Pair => {
                    let i = usize::from(sub.idx[0]);
                    S::from_real(tab.memo[1 << i].imag() / nodes.nodes[i].imag())
                }
                Way::Spread => tab.compute(mask),
            };
        }
        tab.memo
    }

    fn get(&self, mask: u8) -> S {
        self.memo[usize::from(mask)]
    }

    fn compute(&self, mask: u8) -> S {
        let sub = &self.nodes.sub[usize::from(mask)];
        let m = usize::from(sub.m);
        if m == 1 {
            // a node whose conjugate comes first: its conjugate value
            if let Some(j) = sub.conj {
                return self.get(1 << j).conj();
            }
            return self.nodes.leaf(usize::from(sub.idx[0]), self.kernel);
        }
        if m == 2 {
            let (i, j) = (usize::from(sub.idx[0]), usize::from(sub.idx[1]));
            let (a, b) = (self.nodes.nodes[i], self.nodes.nodes[j]);
            // a conjugate pair: Im f(a) / Im a, from the leaf already there
            if !a.is_real() && a == b.conj() {
                return S::from_real(self.get(1 << i).imag() / a.imag());
            }
            // a real pair close on the function's scale: the expm1 form
            let scale = match self.kernel {
                Kernel::Exp(t) => sub.far * t,
                Kernel::Pow(k) => 2.0 * (k as f64) * sub.far,
            };
            if a.is_real() && b.is_real() && scale <= 1.0 {
                let closed = match (self.kernel, &sub.pow) {
                    (Kernel::Exp(t), _) => pair(a, b, Some(t), 0),
                    (Kernel::Pow(k), Some(p)) => {
                        let powers = (self.get(1 << i), self.get(1 << j));
                        self.nodes.pair_at(p, (i, j), k, powers).map(S::from_real)
                    }
                    (Kernel::Pow(k), None) => pair(a, b, None, k),
                };
                if let Some(v) = closed {
                    return v;
                }
            }
        }
        let (far, centre) = (sub.far, sub.centre);
        // `r` bounds the ratio of successive Taylor terms times j (the
        // series is majorized by Σ rʲ/j!)
        let r = match self.kernel {
            Kernel::Exp(t) => far * t,
            Kernel::Pow(k) => {
                let c = sub.centre_size;
                if far == 0.0 {
                    0.0
                } else if c > 0.0 {
                    (k as f64) * far / c * 2.0
                } else {
                    f64::INFINITY
                }
            }
        };
        if r <= 0.5 {
            if let (2, Kernel::Pow(k)) = (m, self.kernel) {
                // two complex nodes (a real pair has its closed form
                // above): by `ln(1 + w)` and `e^{·} − 1`, from the second
                // node's power already there
                let (a, b) = (usize::from(sub.idx[0]), usize::from(sub.idx[1]));
                let c = |z: S| C::new(z.real(), z.imag());
                let (da, db) = (c(self.nodes.nodes[a]), c(self.nodes.nodes[b]));
                if let Some(v) = near_pow_pair(da, db, k, c(self.get(1 << b))) {
                    return S::from_c(v);
                }
            }
            if let (2, Kernel::Exp(t)) = (m, self.kernel) {
                // two nodes: f[a, b] = e^{bt}·t·φ₁((a − b)t), φ₁(z) =
                // (e^z − 1)/z = Σ zᵏ/(k+1)!, from the node's value already
                // there (the series is majorized as the general one is)
                let (a, b) = (usize::from(sub.idx[0]), usize::from(sub.idx[1]));
                let z = (self.nodes.nodes[a] - self.nodes.nodes[b]).scale(t);
                let mut sum = S::ONE;
                for k in (1..terms(r)).rev() {
                    sum = S::ONE + z * sum.scale(1.0 / (k + 1) as f64);
                }
                return self.get(1 << b) * sum.scale(t);
            }
            return self.taylor(&sub.u[..m], centre, terms(r));
        }
        let (i, j) = sub.pair;
        let without_j = self.get(mask & !(1 << j));
        let without_i = self.get(mask & !(1 << i));
        let (i, j) = (usize::from(i), usize::from(j));
        (without_j - without_i) / (self.nodes.nodes[i] - self.nodes.nodes[j])
    }

    /// `Σⱼ aⱼ₊ₘ₋₁ hⱼ(u)` about `centre`, `u` the nodes minus the centre.
    fn taylor(&self, u: &[S], centre: S, terms: usize) -> S {
        let m = u.len();
        // complete homogeneous symmetric polynomials h_0..h_{TERMS-1} of
        // the nodes `w` (already scaled for the exponential); real nodes in
        // real arithmetic
        let homogeneous = |w: &[S]| {
            let mut h = [S::ZERO; TERMS];
            h[0] = S::ONE;
            for &wi in w {
                for j in 1..terms {
                    h[j] = h[j] + wi * h[j - 1];
                }
            }
            h
        };
        match self.kernel {
            Kernel::Exp(t) => {
                // aᵢ = e^{ct} tⁱ/i!; with v = u·t (|v| ≤ 1):
                // f[z] = e^{ct} t^{m−1} Σⱼ hⱼ(v)/(j+m−1)!
                let v: [S; 4] =
                    core::array::from_fn(|j| if j < m { u[j].scale(t) } else { S::ZERO });
                let h = homogeneous(&v[..m]);
                let mut coef = 1.0;
                for i in 1..m {
                    coef /= i as f64;
                }
                let mut sum = S::ZERO;
                for (j, hj) in h.iter().take(terms).enumerate() {
                    sum = sum + hj.scale(coef);
                    coef /= (j + m) as f64;
                }
                sum * centre.exp_t(t).scale(powi(t, (m - 1) as i32))
            }
            Kernel::Pow(k) => {
                let n0 = (m - 1) as u64;
                if k < n0 {
                    return S::ZERO;
                }
                let c = S::ONE + centre;
                if c == S::ZERO {
                    // all nodes at zero (a diameter of 0): zᵏ[0,…,0] = [k = m−1]
                    return if k == n0 { S::ONE } else { S::ZERO };
                }
                // aᵢ = C(k, i) c^{k−i}, for i = m−1, m, …
                let mut binom = 1.0;
                for i in 0..n0 {
                    binom = binom * (k - i) as f64 / (i + 1) as f64;
                }
                let h = homogeneous(u);
                let mut a = centre.pow1p(k - n0).scale(binom);
                let inv_c = S::ONE / c;
                let mut sum = S::ZERO;
                for (j, hj) in h.iter().take(terms).enumerate() {
                    sum = sum + a * *hj;
                    let i = n0 + j as u64; // index of a
                    if i >= k {
                        break;
                    }
                    a = a * inv_c.scale((k - i) as f64 / (i + 1) as f64);
                }
                sum
            }
        }
    }
}
