//! The loop as it runs: sampled at the period, at the samples (eq. 27).

use super::*;
use crate::control::adrc::AdrcConfig;
use crate::control::eso::Eso;

/// The loop as it runs: sampled at the period `T`, held input (eq. 27),
/// observer recursion as configured, integral by the backward rectangle.
///
/// State `sₖ = [Iₖ, eₖ, x̃₁ₖ, x̃₂ₖ]` at the samples, with `d̄ₖ` the mean of
/// the disturbance over the `k`-th period and `x̃₂ₖ = d̄ₖ − x̂₂ₖ`:
/// `sₖ₊₁ = Φ_d sₖ + B (d̄ₖ₊₁ − d̄ₖ)`, where
///
/// ```text
///       ⎡1 − T²kI/b   T(1 − TkP/b)   0       −T²/b ⎤
/// Φ_d = ⎢  −TkI/b      1 − TkP/b     0        −T/b ⎥
///       ⎢     0            0       1 − l₁     T/b  ⎥
///       ⎣     0            0        −l₂        1   ⎦
/// ```
///
/// with the observer's discrete gains `l₁, l₂`. Its bounds hold at the
/// samples, for the mean disturbance per period. They are computed from
/// `Φ_d − I`, formed directly from the parameters in f64 (so a loop whose
/// modes decay by 1e-9 per sample keeps its digits), in time that does not
/// grow with the length of the slowest mode.
///
/// # Precision
/// The parameters are taken as `T` holds them (exactly into f64), every
/// computation is in f64, and the bounds are rounded up into `T`. The
/// certificates are of the linear recursion with those coefficients; the
/// controller running in `T` also rounds each state update, by up to about
/// one machine epsilon `ε_T` of the state per sample. So a loop whose
/// slowest mode decays by less than `4·ε_T` per sample (`1 − ρ < 4ε_T`:
/// 4.8e-7 in f32, 8.9e-16 in f64) is refused
/// ([`ErrorKind::BeyondPrecision`]): that recursion cannot be trusted to
/// realise the certified pole (an f32 integral whose increment is below
/// half an ulp of it does not move at all). In f64 the bound is below
/// the 1e-14 the certificates need to index the horizon anyway.
/// [`spectral_radius`](Self::spectral_radius) is rounded to the nearest
/// `T`, so in f32 a loop that decays by less than 3e-8 per sample reports
/// 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledLoop<T> {
    phi: Matrix4<T>,
    /// `Φ_d − I` in f64
    delta: M4,
    period: T,
    kp: T,
    ki: T,
}

impl<T: RealField + Copy> SampledLoop<T> {
    /// The sampled loop of input gain `b` (the inertia `J` or mass `m`), PI
    /// gains `kP`, `kI`, period `T` and the observer's discrete gains
    /// `l₁, l₂` (see [`Eso::discrete_gains`](crate::Eso::discrete_gains)).
    /// Stability is reported by [`spectral_radius`](Self::spectral_radius),
    /// and parameters that cannot be certified (not finite, overflowing)
    /// are refused by the certificates, not here.
    #[must_use]
    pub fn new(b: T, kp: T, ki: T, period: T, l1: T, l2: T) -> Self {
        let t = period;
        let tb = t / b;
        let (z, o) = (T::zero(), T::one());
        #[rustfmt::skip]
        let phi = Matrix4::new(
            o - t * tb * ki, t * (o - tb * kp), z,      -t * tb,
            -tb * ki,        o - tb * kp,       z,      -tb,
            z,               z,                 o - l1, tb,
            z,               z,                 -l2,    o,
        );
        let [b, kp64, ki64, t, l1, l2] = [b, kp, ki, period, l1, l2].map(to_f64);
        let tb = t / b;
        #[rustfmt::skip]
        let delta = M4::new(
            -t * tb * ki64, t * (1.0 - tb * kp64), 0.0, -t * tb,
            -tb * ki64,     -tb * kp64,            0.0, -tb,
            0.0,            0.0,                   -l1, tb,
            0.0,            0.0,                   -l2, 0.0,
        );
        Self {
            phi,
            delta,
            period,
            kp,
            ki,
        }
    }

    /// `Φ_d`.
    #[must_use]
    pub fn matrix(&self) -> Matrix4<T> {
        self.phi
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.period
    }

    fn blocks(&self) -> [Matrix2<f64>; 3] {
        let d = &self.delta;
        [
            d.fixed_view::<2, 2>(0, 0).into_owned(),
            d.fixed_view::<2, 2>(0, 2).into_owned(),
            d.fixed_view::<2, 2>(2, 2).into_owned(),
        ]
    }

    fn radius(&self) -> f64 {
        if !self.delta.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        let [a, _, d] = self.blocks();
        let r = |m: &Matrix2<f64>| {
            let b = Block::new(m, Time::Sampled);
            cx::exp(-b.rate())
        };
        r(&a).max(r(&d))
    }

    /// Spectral radius of `Φ_d`, from its two diagonal blocks.
    #[must_use]
    pub fn spectral_radius(&self) -> T {
        convert(self.radius())
    }

    /// `Φ_d − I` in f64, formed from the parameters as `T` holds them.
    pub(super) fn delta(&self) -> M4 {
        self.delta
    }

    /// The loop in f64, or the refusal: unstable, too close to the unit
    /// circle for f64 to index its horizon, or not finite.
    pub(super) fn lp(&self) -> Result<Loop, Error> {
        let rho = self.radius();
        let unstable = Error::new(
            "gains",
            ErrorKind::UnstableDiscretization {
                spectral_radius: rho,
            },
        );
        if !rho.is_finite() {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        if rho.is_nan() || rho >= 1.0 {
            return Err(unstable);
        }
        let [a, c, d] = self.blocks();
        let lp = Loop::new(&a, &c, &d, Time::Sampled).ok_or(unstable)?;
        realisable::<T>(rho)?;
        Ok(lp)
    }

    fn gains(&self) -> (f64, f64) {
        (to_f64(self.kp), to_f64(self.ki))
    }

    /// Norms of the signals, refused when a coefficient overflows or the
    /// horizon does not fit.
    pub(super) fn sequence<const K: usize>(
        &self,
        lp: &Loop,
        pairs: &[(R4, V4); K],
        window: Option<(u64, usize)>,
        full: usize,
    ) -> Result<[Norms; K], Error> {
        let mut i = 0;
        let signals = pairs.map(|(c, s0)| {
            i += 1;
            let s = lp.signal(&c, &s0);
            if i > full {
                s.peak_only()
            } else {
                s
            }
        });
        if !signals.iter().all(|s| s.finite()) {
            return Err(Error::new("gains", ErrorKind::NonFinite));
        }
        sequence_norms(lp, signals, window).ok_or(Error::new(
            "gains",
            ErrorKind::UnstableDiscretization {
                spectral_radius: self.radius(),
            },
        ))
    }

    /// Bounds at the samples from rest (`d` zero before the first sample),
    /// for every disturbance of `class`: upper bounds.
    ///
    /// # Errors
    /// Invalid class constants; a dwell not longer than one period; an
    /// unstable loop, or one whose slowest mode is within about 1e-14 per
    /// sample of the unit circle ([`ErrorKind::UnstableDiscretization`]); a
    /// loop whose slowest mode decays by less than four machine epsilons of
    /// `T` per sample ([`ErrorKind::BeyondPrecision`], see the type's
    /// docs); a bound that overflows ([`ErrorKind::NonFinite`]).
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        let window = self.window(class)?;
        let lp = self.lp()?;
        let (kp, ki) = self.gains();
        let e4 = V4::new(0.0, 0.0, 0.0, 1.0);
        let pairs = impulse_rows(kp, ki).map(|c| (c, e4));
        let n = self.sequence(&lp, &pairs, window.map(|n| (n, 3)), 3)?;
        class.bounds(&n, to_f64(self.period))
    }

    /// Validates the class; the dwell in samples (`N`).
    pub(super) fn window(&self, class: &DisturbanceClass<T>) -> Result<Option<u64>, Error> {
        class.validate()?;
        match class.dwell() {
            Some(dwell) => {
                // jumps ≥ dwell apart fall at least ⌈dwell/T⌉ − 1 samples apart
                let n = cx::ceil(dwell / to_f64(self.period)) - 1.0;
                if n.is_nan() || n < 1.0 {
                    return Err(Error::new("dwell", ErrorKind::NonPositive));
                }
                // beyond the horizon every window holds one sample at most
                Ok(Some(n.min(1e15) as u64))
            }
            None => Ok(None),
        }
    }

    /// `maxₖ |c Φ_dᵏ s₀|`, an upper bound.
    ///
    /// # Errors
    /// An unstable loop, or one `T` cannot realise (as
    /// [`ultimate_bounds`](Self::ultimate_bounds)), a non-finite initial
    /// state, a peak that overflows.
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> Result<T, Error> {
        let lp = self.lp()?;
        let s0 = initial_state(initial)?;
        let (kp, ki) = self.gains();
        let n = self.sequence(&lp, &[(quantity.row(kp, ki), s0)], None, 0)?;
        round_up(n[0].sup)
    }

    /// The compatibility test for the sampled loop: as
    /// [`ClosedLoop::compatibility`], at the samples, with the initial
    /// integral equal to `T·e(0)` (the integral includes the current error).
    ///
    /// # Errors
    /// As [`ClosedLoop::compatibility`], and an unstable loop, or one `T`
    /// cannot realise (as [`ultimate_bounds`](Self::ultimate_bounds)).
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        let window = self.window(&query.class)?;
        let lp = self.lp()?;
        let t = to_f64(self.period);
        let starts = [
            V4::new(0.0, 0.0, 0.0, 1.0),
            V4::new(t, 1.0, 0.0, 0.0),
            V4::new(0.0, 0.0, 1.0, 0.0),
            V4::new(0.0, 0.0, 0.0, 1.0),
        ];
        let (kp, ki) = self.gains();
        let [x2, e, u] = impulse_rows(kp, ki);
        // one pass: the impulse responses, then |u + d| and |e| from each
        // unit initial error
        let pairs = [
            (x2, starts[0]),
            (e, starts[0]),
            (u, starts[0]),
            (u, starts[1]),
            (u, starts[2]),
            (u, starts[3]),
            (e, starts[1]),
            (e, starts[2]),
            (e, starts[3]),
        ];
        let n = self.sequence(&lp, &pairs, window.map(|n| (n, 3)), 3)?;
        let bounds = [n[0], n[1], n[2]];
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, &bounds, t, effort, error)
    }
}

/// The least decay per sample, `1 − ρ`, of the slowest mode that a
/// controller running in `T` is trusted to realise: four machine epsilons
/// of `T` (4.8e-7 in f32, 8.9e-16 in f64). Each state update of the running
/// controller is a sum rounded to the state's grid, which moves the state
/// by up to half an ulp, up to `ε_T/2` of its size; with two such sums in
/// the observer's output estimate, rounding alone moves a state by up to
/// about `ε_T` per sample. A mode that decays by less than four times that
/// is not one the recursion can be trusted to follow: an integral whose
/// increment is below half an ulp of it does not move at all.
pub(super) fn min_decay<T: RealField + Copy>() -> f64 {
    4.0 * to_f64(T::default_epsilon())
}

/// Refuses a stable loop of spectral radius `rho` (in f64) whose slowest
/// mode decays by less than [`min_decay`] per sample.
pub(super) fn realisable<T: RealField + Copy>(rho: f64) -> Result<(), Error> {
    let (decay, min_decay) = (1.0 - rho, min_decay::<T>());
    if decay < min_decay {
        Err(Error::new(
            "gains",
            ErrorKind::BeyondPrecision { decay, min_decay },
        ))
    } else {
        Ok(())
    }
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The loop as implemented at the sample period `period` (s) with this
    /// channel's discretization. Its stability is reported by
    /// [`SampledLoop::spectral_radius`], not refused here.
    ///
    /// # Errors
    /// Those of [`Eso::new`] (an unstable observer recursion is refused
    /// there) and of the gains' resolution.
    pub fn sampled_loop(&self, period: T) -> Result<SampledLoop<T>, Error> {
        self.modelled()?;
        let eso = Eso::new(&self.eso(), period)?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        let (l1, l2) = eso.discrete_gains();
        Ok(SampledLoop::new(self.inertia, kp, ki, period, l1, l2))
    }
}
