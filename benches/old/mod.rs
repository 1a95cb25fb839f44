//! The certificate method as it was before issue 8 (commit d8fa1d8): the
//! modal decoupling with pole-collision extrapolation, and the sampled
//! loop's sample-by-sample sums. Kept only to be timed against the new one.
#![allow(dead_code, missing_docs, clippy::all)]

pub mod math;
pub mod modal;

use modal::{norms, Block, Loop, Norms};
use nalgebra::{convert, Matrix2, Matrix4, RealField, RowVector4, Vector4};

type Twins<T> = Option<[Loop<T>; 2]>;

fn matrices(
    b: f64,
    kp: f64,
    ki: f64,
    l: f64,
    eta: f64,
) -> (Matrix2<f64>, Matrix2<f64>, Matrix2<f64>) {
    (
        Matrix2::new(0.0, 1.0, -ki / b, -kp / b),
        Matrix2::new(0.0, 0.0, 0.0, -1.0 / b),
        Matrix2::new(-l, 1.0 / b, -eta, 0.0),
    )
}

/// Whether an eigenvalue of `a1` lies within `√ε` (relative) of one of `a3`.
fn poles_collide<T: RealField + Copy>(a1: &Matrix2<T>, a3: &Matrix2<T>) -> bool {
    let tol = T::default_epsilon().sqrt();
    let (c, o) = (Block::new(a1), Block::new(a3));
    c.eigenvalues().iter().any(|&(cr, ci)| {
        o.eigenvalues().iter().any(|&(or, oi)| {
            let dist = (cr - or).hypot(ci - oi);
            let size = cr.hypot(ci).max(or.hypot(oi));
            dist <= tol * size
        })
    })
}

/// The modal loop, and when the blocks' poles collide the loops with `A₃`
/// (so its eigenvalues) scaled by `1 + δ`, `1 + 2δ`, `1 + 3δ`, `δ = ε^{1/6}`:
/// the decoupling's rounding error grows like `ε/δ³` for two coinciding
/// double poles, the extrapolation error like `δ³`.
fn loops<T: RealField + Copy>(
    a1: &Matrix2<T>,
    a2: &Matrix2<T>,
    a3: &Matrix2<T>,
) -> Option<(Loop<T>, Twins<T>)> {
    if !poles_collide(a1, a3) {
        return Some((Loop::new(a1, a2, a3)?, None));
    }
    let delta = T::default_epsilon().powf(convert(1.0 / 6.0));
    // k·A₃ has the observer's eigenvalues scaled by k
    let at = |n: f64| Loop::new(a1, a2, &(a3 * (T::one() + delta * convert::<f64, T>(n))));
    Some((at(1.0)?, Some([at(2.0)?, at(3.0)?])))
}

/// Norms on `lp`, extrapolated with `twin` when there is one:
/// `3·N(δ) − 3·N(2δ) + N(3δ)`.
fn evaluate<T: RealField + Copy, const K: usize>(
    lp: &Loop<T>,
    twin: Option<&[Loop<T>; 2]>,
    rows: &[(RowVector4<T>, Vector4<T>); K],
    dwell: Option<(T, usize)>,
) -> [Norms<T>; K] {
    let on = |lp: &Loop<T>| norms(lp, &rows.map(|(c, s0)| lp.signal(&c, &s0)), dwell);
    let n1 = on(lp);
    match twin {
        None => n1,
        Some([l2, l3]) => {
            let (n2, n3) = (on(l2), on(l3));
            let three: T = convert(3.0);
            let fit = |a: T, b: T, c: T| three * (a - b) + c;
            core::array::from_fn(|i| Norms {
                l1: fit(n1[i].l1, n2[i].l1, n3[i].l1),
                sup: fit(n1[i].sup, n2[i].sup, n3[i].sup),
                windows: fit(n1[i].windows, n2[i].windows, n3[i].windows),
            })
        }
    }
}

pub struct OldClosed {
    lp: Loop<f64>,
    twin: Twins<f64>,
    kp: f64,
    ki: f64,
}

impl OldClosed {
    pub fn new(b: f64, kp: f64, ki: f64, l: f64, eta: f64) -> Self {
        let (a1, a2, a3) = matrices(b, kp, ki, l, eta);
        let (lp, twin) = loops(&a1, &a2, &a3).unwrap();
        Self { lp, twin, kp, ki }
    }

    /// The nine norms of the old `compatibility` (impulse responses with
    /// dwell windows, then the six transient peaks), in one grid pass as it did.
    pub fn compatibility_norms(&self, dwell: Option<f64>) -> [Norms<f64>; 9] {
        let (z, o) = (0.0, 1.0);
        let starts = [
            Vector4::new(z, o, z, z),
            Vector4::new(z, z, o, z),
            Vector4::new(z, z, z, o),
        ];
        let u = RowVector4::new(self.ki, self.kp, 0.0, 1.0);
        let e = RowVector4::new(0.0, 1.0, 0.0, 0.0);
        let x2 = RowVector4::new(0.0, 0.0, 0.0, 1.0);
        let b = Vector4::new(0.0, 0.0, 0.0, 1.0);
        let rows: [(RowVector4<f64>, Vector4<f64>); 9] = core::array::from_fn(|i| match i {
            0 => (x2, b),
            1 => (e, b),
            2 => (u, b),
            _ => (if i < 6 { u } else { e }, starts[(i - 3) % 3]),
        });
        evaluate(&self.lp, self.twin.as_ref(), &rows, dwell.map(|t| (t, 3)))
    }
}

const MAX_SAMPLES: u64 = 1 << 26;

pub struct OldSampled {
    phi: Matrix4<f64>,
    period: f64,
    kp: f64,
    ki: f64,
}

impl OldSampled {
    pub fn new(phi: Matrix4<f64>, period: f64, kp: f64, ki: f64) -> Self {
        Self {
            phi,
            period,
            kp,
            ki,
        }
    }

    /// The nine norms of the old sampled `compatibility`.
    pub fn compatibility_norms(&self, window: Option<u64>) -> [Norms<f64>; 9] {
        let t = self.period;
        let starts = [
            Vector4::new(0.0, 0.0, 0.0, 1.0),
            Vector4::new(t, 1.0, 0.0, 0.0),
            Vector4::new(0.0, 0.0, 1.0, 0.0),
            Vector4::new(0.0, 0.0, 0.0, 1.0),
        ];
        let x2 = (RowVector4::new(0.0, 0.0, 0.0, 1.0), 0);
        let e = (RowVector4::new(0.0, 1.0, 0.0, 0.0), 0);
        let u = (RowVector4::new(self.ki, self.kp, 0.0, 1.0), 0);
        let rows = [
            x2,
            e,
            u,
            (u.0, 1),
            (u.0, 2),
            (u.0, 3),
            (e.0, 1),
            (e.0, 2),
            (e.0, 3),
        ];
        self.sequence_norms(&starts, &rows, window)
    }

    /// The smallest power of two `K ≤ MAX_SAMPLES` with `‖Φ_dᴷ‖∞ ≤ ½`.
    fn halving_block(&self) -> Option<u64> {
        let half: f64 = convert(0.5);
        let mut power = self.phi;
        let mut block: u64 = 1;
        // column_sum(): the sum of the columns, a column of row sums: max is ‖·‖∞
        while power.abs().column_sum().max() > half {
            if block >= MAX_SAMPLES || !power.iter().all(|v| v.is_finite()) {
                return None;
            }
            power *= power;
            block *= 2;
        }
        Some(block)
    }

    /// `Σ|gₘ|`, `max|gₘ|` and the windowed sum of `max(|gₙ|, |gₙ₋₁|)` for
    /// `gₘ = c Φ_dᵐ s₀` for each `(c, index of s₀)`, each with a rigorous
    /// bound on the tail added. The recursion runs on plain arrays: it may
    /// take 10⁵ steps for a slow loop, in debug builds too.
    fn sequence_norms<const S: usize, const K: usize>(
        &self,
        starts: &[Vector4<f64>; S],
        rows: &[(RowVector4<f64>, usize); K],
        window: Option<u64>,
    ) -> [Norms<f64>; K] {
        let zero = 0.0;
        // after a block of `block` steps with ‖Φ_d^block‖∞ ≤ ½, everything
        // that follows sums to at most the block's own sum (checked by
        // `stable`, which every caller passes first)
        let block = self.halving_block().unwrap_or(MAX_SAMPLES);
        let tol = f64::EPSILON.sqrt() * convert::<f64, f64>(0.1);
        let phi: [[f64; 4]; 4] =
            core::array::from_fn(|i| core::array::from_fn(|j| self.phi[(i, j)]));
        let c: [[f64; 4]; K] = core::array::from_fn(|k| core::array::from_fn(|j| rows[k].0[j]));
        let c_norm: [f64; K] = core::array::from_fn(|k| c[k].iter().fold(zero, |a, v| a + v.abs()));
        let mut v: [[f64; 4]; S] = core::array::from_fn(|s| core::array::from_fn(|j| starts[s][j]));
        let mut out = [Norms {
            l1: zero,
            sup: zero,
            windows: zero,
        }; K];
        let mut prev = [zero; K];
        let mut window_max = [zero; K];
        let mut m: u64 = 0;
        loop {
            let mut block_norm = [zero; S];
            for _ in 0..block {
                for (k, &(_, s)) in rows.iter().enumerate() {
                    let x = &v[s];
                    let g =
                        (c[k][0] * x[0] + c[k][1] * x[1] + c[k][2] * x[2] + c[k][3] * x[3]).abs();
                    let o = &mut out[k];
                    o.l1 += g;
                    o.sup = o.sup.max(g);
                    if let Some(n) = window {
                        window_max[k] = window_max[k].max(g.max(prev[k]));
                        if (m + 1).is_multiple_of(n) {
                            o.windows += window_max[k];
                            window_max[k] = zero;
                        }
                    }
                    prev[k] = g;
                }
                for (x, norm) in v.iter_mut().zip(block_norm.iter_mut()) {
                    *norm += x.iter().fold(zero, |a, e| a.max(e.abs()));
                    *x = core::array::from_fn(|i| {
                        phi[i][0] * x[0] + phi[i][1] * x[1] + phi[i][2] * x[2] + phi[i][3] * x[3]
                    });
                }
                m += 1;
            }
            let tail = |k: usize| block_norm[rows[k].1] * c_norm[k];
            let done = (0..K).all(|k| tail(k) <= tol * out[k].l1 || tail(k) == zero);
            // stopping early is safe: the tail bound holds after any block
            if done || m >= MAX_SAMPLES {
                for k in 0..K {
                    let t = tail(k);
                    out[k].l1 += t;
                    out[k].sup = out[k].sup.max(t);
                    // windows: the open window, the last g carried over, and
                    // the tail counted twice (each gₙ sits in two maxima)
                    out[k].windows += window_max[k] + prev[k] + t + t;
                }
                return out;
            }
        }
    }
}
