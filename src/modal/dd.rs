//! Divided differences of `z ↦ e^{zt}` (continuous time) and `z ↦ zᵏ`
//! (sampled time) at any subset of four complex nodes, with no special case
//! for coinciding nodes.
//!
//! A subset whose nodes lie close together, measured on the scale of the
//! function (`diameter·t ≤ 1` for the exponential, `k·diameter ≤ |centre|/2`
//! for the power), is evaluated by the Taylor series about its centre,
//! `f[z₁…zₘ] = Σⱼ aⱼ₊ₘ₋₁ hⱼ(z − c)` with `aᵢ` the Taylor coefficients of `f`
//! and `hⱼ` the complete homogeneous symmetric polynomials: confluent and
//! nearly confluent nodes are the same case, and the series converges like
//! `1/j!`. A subset spread wider is split at its two farthest nodes,
//! `f[S] = (f[S∖{zⱼ}] − f[S∖{zᵢ}])/(zᵢ − zⱼ)`, dividing by at least the
//! function's own scale, so the difference loses at most a small constant
//! factor (about `1/(1 − e^{−1/2})`) to cancellation. Results are memoized
//! per subset.

use super::cx::{powi, C};

/// Which function the differences are of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kernel {
    /// `e^{zt}` at time `t ≥ 0`.
    Exp(f64),
    /// `zᵏ` at sample `k`, the nodes given as `δ = z − 1` (sampled loops
    /// live near `z = 1`, where `z` itself would lose `δ`'s digits).
    Pow(u64),
}

/// Terms of the Taylor series (`1/24! ≈ 1.6e-24`).
const TERMS: usize = 24;

pub(crate) struct Table {
    nodes: [C; 4],
    kernel: Kernel,
    memo: [Option<C>; 16],
}

impl Table {
    pub(crate) fn new(nodes: [C; 4], kernel: Kernel) -> Self {
        Self {
            nodes,
            kernel,
            memo: [None; 16],
        }
    }

    /// `f[zᵢ : bit i of mask set]`.
    pub(crate) fn get(&mut self, mask: u8) -> C {
        if let Some(v) = self.memo[usize::from(mask)] {
            return v;
        }
        let v = self.compute(mask);
        self.memo[usize::from(mask)] = Some(v);
        v
    }

    fn compute(&mut self, mask: u8) -> C {
        let mut idx = [0usize; 4];
        let mut m = 0;
        for (i, slot) in (0..4).filter(|i| mask & (1 << i) != 0).zip(0..) {
            idx[slot] = i;
            m += 1;
        }
        let z = |j: usize| self.nodes[idx[j]];
        if m == 1 {
            return match self.kernel {
                Kernel::Exp(t) => z(0).exp_t(t),
                Kernel::Pow(k) => z(0).pow1p(k),
            };
        }
        // the farthest pair and the centre
        let (mut far, mut pi, mut pj) = (0.0_f64, 0, 1);
        let mut centre = C::ZERO;
        for i in 0..m {
            centre = centre + z(i);
            for j in i + 1..m {
                let d = (z(i) - z(j)).abs();
                if d > far {
                    (far, pi, pj) = (d, i, j);
                }
            }
        }
        let centre = centre.scale(1.0 / m as f64);
        let close = match self.kernel {
            Kernel::Exp(t) => far * t <= 1.0,
            Kernel::Pow(k) => far == 0.0 || (k as f64) * far <= 0.5 * (C::ONE + centre).abs(),
        };
        if close {
            let u: [C; 4] = core::array::from_fn(|j| if j < m { z(j) - centre } else { C::ZERO });
            return self.taylor(&u[..m], centre);
        }
        let (i, j) = (idx[pi], idx[pj]);
        let without_j = self.get(mask & !(1 << j));
        let without_i = self.get(mask & !(1 << i));
        (without_j - without_i) / (self.nodes[i] - self.nodes[j])
    }

    /// `Σⱼ aⱼ₊ₘ₋₁ hⱼ(u)` about `centre`, `u` the nodes minus the centre.
    fn taylor(&self, u: &[C], centre: C) -> C {
        let m = u.len();
        // complete homogeneous symmetric polynomials h_0..h_{TERMS-1} of
        // the nodes `w` (already scaled for the exponential)
        let homogeneous = |w: &[C]| {
            let mut h = [C::ZERO; TERMS];
            h[0] = C::ONE;
            for &wi in w {
                for j in 1..TERMS {
                    h[j] = h[j] + wi * h[j - 1];
                }
            }
            h
        };
        match self.kernel {
            Kernel::Exp(t) => {
                // aᵢ = e^{ct} tⁱ/i!; with v = u·t (|v| ≤ 1):
                // f[z] = e^{ct} t^{m−1} Σⱼ hⱼ(v)/(j+m−1)!
                let v: [C; 4] =
                    core::array::from_fn(|j| if j < m { u[j].scale(t) } else { C::ZERO });
                let h = homogeneous(&v[..m]);
                let mut coef = 1.0;
                for i in 1..m {
                    coef /= i as f64;
                }
                let mut sum = C::ZERO;
                for (j, hj) in h.iter().enumerate() {
                    sum = sum + hj.scale(coef);
                    coef /= (j + m) as f64;
                }
                sum * centre.exp_t(t).scale(powi(t, (m - 1) as i32))
            }
            Kernel::Pow(k) => {
                let n0 = (m - 1) as u64;
                if k < n0 {
                    return C::ZERO;
                }
                let c = C::ONE + centre;
                if c == C::ZERO {
                    // all nodes at zero (a diameter of 0): zᵏ[0,…,0] = [k = m−1]
                    return if k == n0 { C::ONE } else { C::ZERO };
                }
                // aᵢ = C(k, i) c^{k−i}, for i = m−1, m, …
                let mut binom = 1.0;
                for i in 0..n0 {
                    binom = binom * (k - i) as f64 / (i + 1) as f64;
                }
                let h = homogeneous(u);
                let mut a = centre.pow1p(k - n0).scale(binom);
                let inv_c = C::ONE / c;
                let mut sum = C::ZERO;
                for (j, hj) in h.iter().enumerate() {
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
