#![allow(dead_code, missing_docs)]
// Small closed-form linear algebra for the 2×2 matrices of one channel.
//
// The observer's error matrix (`A3` of eq. 22) can be very stiff: the
// paper's Section 4.1 uses eigenvalues from −0.3 to −10⁴ rad/s. Everything
// here is written so that such matrices lose no accuracy to cancellation,
// in f32 as in f64.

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

/// Eigenvalues of a real 2×2 matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Eigen2<T> {
    /// Two real eigenvalues.
    Real(T, T),
    /// The pair `re ± i·im`, `im > 0`.
    Complex(T, T),
}

/// Eigenvalues from trace and determinant, each to full relative accuracy:
/// the one of larger magnitude from `μ ∓ √q`, the other as `det/λ`, so a
/// stiff matrix (eigenvalues −0.3 and −10⁴, say) loses nothing to
/// cancellation.
pub(crate) fn eigenvalues<T: RealField + Copy>(a: &Matrix2<T>) -> Eigen2<T> {
    let mu = a.trace() * convert::<f64, T>(0.5);
    let det = a.determinant();
    let q = mu * mu - det;
    if q < T::zero() {
        return Eigen2::Complex(mu, (-q).sqrt());
    }
    let r = q.sqrt();
    let big = if mu < T::zero() { mu - r } else { mu + r };
    if big == T::zero() {
        Eigen2::Real(T::zero(), T::zero())
    } else {
        Eigen2::Real(big, det / big)
    }
}

/// For the eigenvalues `λ₁, λ₂` of `a`, returns `(p, s)` with
/// `p = (e^{λ₁t} − 1)(e^{λ₂t} − 1)` and `s = (e^{λ₁t} − 1) + (e^{λ₂t} − 1)`,
/// computed through `exp_m1` so that neither loses accuracy for small `t`.
/// These are the coefficients of `(z − e^{λ₁t})(z − e^{λ₂t}) =
/// (z − 1)² − s (z − 1) + p`, the characteristic polynomial of the sampled
/// dynamics written around `z = 1`.
pub(crate) fn sampled_poles<T: RealField + Copy>(a: &Matrix2<T>, t: T) -> (T, T) {
    match eigenvalues(a) {
        Eigen2::Real(l1, l2) => {
            let (m1, m2) = ((l1 * t).exp_m1(), (l2 * t).exp_m1());
            (m1 * m2, m1 + m2)
        }
        Eigen2::Complex(re, im) => {
            // e^{(re + i im)t} − 1 = [e^{re t} cos(im t) − 1] + i e^{re t} sin(im t)
            let half: T = convert(0.5);
            let h = (im * t * half).sin();
            let real = (re * t).exp_m1() * (im * t).cos() - convert::<f64, T>(2.0) * h * h;
            let imag = (re * t).exp() * (im * t).sin();
            (real * real + imag * imag, real + real)
        }
    }
}
