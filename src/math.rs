//! Small closed-form linear algebra for the 2×2 matrices of one channel.
//!
//! The observer's error matrix (`A3` of eq. 22) can be very stiff: the
//! paper's Section 4.1 uses eigenvalues from −0.3 to −10⁴ rad/s. Everything
//! here is written so that such matrices lose no accuracy to cancellation,
//! in f32 as in f64.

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

/// `x` within `±limit` (`limit ≥ 0`) by two comparisons: unlike
/// `RealField::clamp` it has no panic path, and it costs less.
#[inline(always)]
pub(crate) fn bound<T: nalgebra::RealField + Copy>(x: T, limit: T) -> T {
    if x > limit {
        limit
    } else if x < -limit {
        -limit
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::ComplexField;

    #[test]
    fn stiff_eigenvalues_keep_full_accuracy() {
        // A3,1 of Section 4.1: λ = −0.3000090… and −9999.69999…
        let a = Matrix2::new(-10_000.0_f32, 5.0, -600.0, 0.0);
        let Eigen2::Real(big, small) = eigenvalues(&a) else {
            panic!("real expected")
        };
        // product = det = 3000, sum = trace = −10000, in f64
        let small64 = 3000.0 / (-5000.0 - (25e6_f64 - 3000.0).sqrt());
        assert_relative_eq!(f64::from(small), small64, max_relative = 1e-6);
        assert_relative_eq!(f64::from(big), -10_000.0 - small64, max_relative = 1e-6);
    }

    #[test]
    fn sampled_poles_match_direct_evaluation() {
        for (a, t) in [
            (Matrix2::new(-71.34, 5.0, -254.47, 0.0), 0.01), // double pole
            (Matrix2::new(-10.0, 5.0, -600.0, 0.0), 0.01),   // complex pair
            (Matrix2::new(-3.0, 1.0, -2.0, 0.0), 0.5),       // −1, −2
        ] {
            let (p, s) = sampled_poles(&a, t);
            let ev = a.complex_eigenvalues();
            let z = ev.map(|l| ComplexField::exp(l * t) - 1.0);
            assert_relative_eq!(p, (z[0] * z[1]).re, max_relative = 1e-6);
            assert_relative_eq!(s, (z[0] + z[1]).re, max_relative = 1e-9);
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
