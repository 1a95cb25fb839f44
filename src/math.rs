//! Small closed-form linear algebra for the 2×2 matrices of one channel.
//!
//! The observer's error matrix (`A3` of eq. 22) can be very stiff: the
//! paper's Section 4.1 uses eigenvalues from −0.3 to −10⁴ rad/s. General
//! purpose matrix exponentials (scaling and squaring) lose accuracy there and
//! are not available without `std` in nalgebra, so the exponential and its
//! integral are written out for 2×2 matrices with the cancellation-prone
//! differences computed through `exp_m1`.

use nalgebra::{convert, Matrix2, RealField};

/// Lossy conversion for error reports.
pub(crate) fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    nalgebra::try_convert(x).unwrap_or(f64::NAN)
}

/// Spectral radius of a real 2×2 matrix, from its trace and determinant.
pub(crate) fn spectral_radius<T: RealField + Copy>(a: &Matrix2<T>) -> T {
    let mu = a.trace() * convert::<f64, T>(0.5);
    let det = a.determinant();
    let q = mu * mu - det;
    if q >= T::zero() {
        mu.abs() + q.sqrt()
    } else {
        // complex pair: |λ|² = λ·λ̄ = det > 0
        det.sqrt()
    }
}

/// Zero-order-hold discretization of `ẋ = A x + w` with `w` held over `t`:
/// returns `(e^{A t}, ∫₀ᵗ e^{A s} ds)`. `A` must be invertible (the observer
/// matrices it is used for are Hurwitz, hence invertible).
///
/// With `μ = tr A / 2`, `q = μ² − det A` and `N = A − μ I` (so `N² = q I`),
/// `e^{A t} = (1 + E) I + S N` where `E = e^{μt} c − 1`, `S = e^{μt} s`, and
/// `(c, s) = (cosh √q t, sinh(√q t)/√q)` for `q ≥ 0` or `(cos, sin)` of
/// `√(−q) t` for `q < 0`. The integral is `A⁻¹ (e^{A t} − I)`, which also
/// keeps the discrete fixed point equal to the continuous one exactly.
pub(crate) fn zoh<T: RealField + Copy>(a: &Matrix2<T>, t: T) -> Option<(Matrix2<T>, Matrix2<T>)> {
    let one = T::one();
    let two = one + one;
    let half: T = convert(0.5);
    let mu = a.trace() * half;
    let det = a.determinant();
    let q = mu * mu - det;
    let mt = mu * t;
    let (e, s) = if q >= T::zero() {
        let r = q.sqrt();
        let rt = r * t;
        if rt <= one {
            // near-repeated or moderately separated real eigenvalues
            let sh = if r > T::zero() { rt.sinh() / r } else { t };
            let h = (rt * half).sinh();
            (mt.exp_m1() * rt.cosh() + two * h * h, mt.exp() * sh)
        } else {
            // well separated real eigenvalues: work with them directly so that
            // nothing overflows for stiff matrices (cosh of a large argument)
            let (big, small) = if mu <= T::zero() {
                let big = mu - r;
                (big, det / big)
            } else {
                let big = mu + r;
                (big, det / big)
            };
            let (hi, lo) = if big > small { (big, small) } else { (small, big) };
            let e = ((hi * t).exp_m1() + (lo * t).exp_m1()) * half;
            let s = (hi * t).exp() * (-(-two * rt).exp_m1()) / (two * r);
            (e, s)
        }
    } else {
        let w = (-q).sqrt();
        let wt = w * t;
        let h = (wt * half).sin();
        (mt.exp_m1() * wt.cos() - two * h * h, mt.exp() * wt.sin() / w)
    };
    let n = a - Matrix2::identity() * mu;
    let ad_minus_i = Matrix2::identity() * e + n * s;
    let gamma = a.try_inverse()? * ad_minus_i;
    Some((ad_minus_i + Matrix2::identity(), gamma))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Reference: Taylor series with many terms for a small-norm argument,
    /// then repeated squaring (`e^{A t} = (e^{A t / 2^k})^{2^k}`).
    fn exp_reference(a: &Matrix2<f64>, t: f64) -> Matrix2<f64> {
        let k = 10;
        let m = a * (t / f64::from(1u32 << k));
        let mut term = Matrix2::identity();
        let mut sum = Matrix2::identity();
        for i in 1..30 {
            term = term * m / f64::from(i);
            sum += term;
        }
        for _ in 0..k {
            sum = sum * sum;
        }
        sum
    }

    fn cases() -> [(Matrix2<f64>, f64); 6] {
        [
            (Matrix2::new(-71.34, 5.0, -254.47, 0.0), 0.01), // double pole
            (Matrix2::new(-10.0, 5.0, -600.0, 0.0), 0.01),   // complex pair
            (Matrix2::new(-3.0, 1.0, -2.0, 0.0), 0.5),       // real, rt > 1
            (Matrix2::new(-3.0, 1.0, -2.0, 0.0), 0.05),      // real, rt < 1
            (Matrix2::new(-1.0, 1.0, -0.25, 0.0), 2.0),      // exact double pole
            (Matrix2::new(-2.0, 0.5, -4.0, 0.0), 0.001),     // tiny period
        ]
    }

    #[test]
    fn exponential_matches_series() {
        for (a, t) in cases() {
            let (ad, _) = zoh(&a, t).unwrap();
            let r = exp_reference(&a, t);
            assert_relative_eq!(ad, r, epsilon = 1e-12, max_relative = 1e-9);
        }
    }

    #[test]
    fn integral_matches_quadrature() {
        for (a, t) in cases() {
            let (_, gamma) = zoh(&a, t).unwrap();
            // composite Simpson on the exact exponential
            let n = 2000;
            let h = t / f64::from(n);
            let mut sum = Matrix2::zeros();
            for i in 0..=n {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                sum += exp_reference(&a, h * f64::from(i)) * w;
            }
            let simpson = sum * (h / 3.0);
            assert_relative_eq!(gamma, simpson, epsilon = 1e-12, max_relative = 1e-8);
        }
    }

    #[test]
    fn stiff_matrices_do_not_overflow() {
        // Section 4.1's observers at a 10 ms period, in f32 and f64.
        for (l, eta) in [(10_000.0, 600.0), (10_010.0, 20_000.0), (15_000.0, 1e7)] {
            let a = Matrix2::new(-l, 5.0, -eta, 0.0);
            let (ad, gamma) = zoh(&a, 0.01_f64).unwrap();
            assert!(ad.iter().chain(gamma.iter()).all(|x| x.is_finite()));
            assert!(spectral_radius(&ad) < 1.0);
            let a32: Matrix2<f32> = a.cast();
            let (ad32, gamma32) = zoh(&a32, 0.01_f32).unwrap();
            assert!(ad32.iter().chain(gamma32.iter()).all(|x| x.is_finite()));
            assert_relative_eq!(ad32.cast::<f64>(), ad, epsilon = 1e-5, max_relative = 1e-3);
        }
    }

    #[test]
    fn spectral_radius_of_known_matrices() {
        // eigenvalues 0.5 and -0.9
        let a = Matrix2::new(0.5, 0.0, 0.0, -0.9);
        assert_relative_eq!(spectral_radius(&a), 0.9, epsilon = 1e-15);
        // rotation scaled by 0.8: complex pair of modulus 0.8
        let (s, c) = 0.3_f64.sin_cos();
        let r = Matrix2::new(c, -s, s, c) * 0.8;
        assert_relative_eq!(spectral_radius(&r), 0.8, epsilon = 1e-15);
    }
}
