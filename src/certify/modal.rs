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
//! block that rings is dropped (`walk::mute`) once its part adds less than
//! [`NEGLIGIBLE`] of every norm, its envelopes added, so the grid no longer
//! steps at its period. At the samples, a block that rings fast enough to
//! make the grid take most samples is followed sample by sample
//! (`sampled::dense`).
//!
//! # Files
//! `signal`: the loop, its blocks and its signals; `walk` and `track`: the
//! walk along the grid and each signal's state on it; `search`: the zeros
//! and extrema inside a step; `tails`: the envelopes from a given time on;
//! `rest`, with `ring` and `pair`: what a signal adds past the walk, in
//! closed form where the slow block has one; `beat`: the same for a loop
//! whose blocks beat; `sampled`: the walk at the samples; `dd` and `cx`:
//! the divided differences and the arithmetic under them.
//!
//! [`Slow`]: rest::Slow
//! [`Ring`]: ring::Ring
//! [`Pair`]: pair::Pair
//! [`NEGLIGIBLE`]: walk::NEGLIGIBLE

use nalgebra::{Matrix2, Matrix4, RowVector4, Vector4};

mod beat;
pub(crate) mod cx;
mod dd;
mod pair;
mod rest;
mod ring;
mod sampled;
mod search;
mod signal;
mod tails;
#[cfg(test)]
mod tests;
mod track;
mod walk;

pub(crate) use sampled::{sequence_norms, spent_norms};
pub(crate) use signal::{upper_block, Block, Loop, Time};
pub(crate) use walk::{norms, Norms};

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
