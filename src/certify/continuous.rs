//! The continuous closed loop of one channel (eqs. 22-23).

use super::*;
use crate::control::adrc::AdrcConfig;

/// The continuous closed loop of one ADRC channel (eqs. 22-23).
///
/// # Example
/// The paper's angular channel (Section 5) against friction jumps of up to
/// 1 N·m at least 1 s apart on a surface whose friction drifts by at most
/// 0.5 N·m/s:
///
/// ```
/// use adrc::{DisturbanceClass, VelocityConfig};
///
/// let config = VelocityConfig::<f64>::paper_experiment();
/// let lp = config.angular.closed_loop()?;
/// assert!(lp.spectrum().is_hurwitz());
/// let class = DisturbanceClass::RateAndJumps { rate: 0.5, jump: 1.0, dwell: 1.0 };
/// let bounds = lp.ultimate_bounds(&class)?;
/// assert!(bounds.estimation >= 1.0); // a jump is first seen whole
/// assert!(bounds.tracking > 0.0 && bounds.tracking.is_finite());
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoop<T> {
    b: T,
    kp: T,
    ki: T,
    l: T,
    eta: T,
    /// the loop in f64, where every certificate is computed
    lp: Loop,
    /// `kP`, `kI` in f64
    gains: (f64, f64),
}

impl<T: RealField + Copy> ClosedLoop<T> {
    /// The loop for input gain `b` (`J` or `m`), PI gains `kP`, `kI` and
    /// observer gains `l`, `η`.
    ///
    /// Every certificate is computed in f64 (from the parameters converted
    /// exactly) and rounded up to `T`, so an f32 loop gets the f64 bound of
    /// its own f32 parameters.
    ///
    /// # Errors
    /// A non-finite or non-positive parameter: with all five positive both
    /// `A₁` and `A₃` are Hurwitz, and with any of them zero or negative one
    /// is not ([`ErrorKind::NotHurwitz`] names the gain). Gains whose
    /// products overflow f64 (`kP/b`, `kI/b`, `1/b`, `η/b`, their squares in
    /// the eigenvalues, or the loop's coefficients) are refused as
    /// [`ErrorKind::NonFinite`], naming the parameter (`"gains"` when it is
    /// their combination).
    pub fn new(b: T, kp: T, ki: T, l: T, eta: T) -> Result<Self, Error> {
        let b = positive("b", b)?;
        let (kp, ki, l, eta) = (
            stabilizing("kp", kp)?,
            stabilizing("ki", ki)?,
            stabilizing("l", l)?,
            stabilizing("eta", eta)?,
        );
        let g = [b, kp, ki, l, eta].map(to_f64);
        let lp = continuous_loop(g, 0.0)?;
        Ok(Self {
            b,
            kp,
            ki,
            l,
            eta,
            lp,
            gains: (g[1], g[2]),
        })
    }

    fn f64s(&self) -> [f64; 5] {
        [self.b, self.kp, self.ki, self.l, self.eta].map(to_f64)
    }

    /// `A₁ = [[0, 1], [−kI/b, −kP/b]]`: tracking-error dynamics.
    #[must_use]
    pub fn a1(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).0
    }

    /// `A₂ = [[0, 0], [0, −1/b]]`: how the disturbance estimation error
    /// enters the tracking error. (The paper prints its `−1/b` in the first
    /// column; its full `Φ₁` and the loop equations put it in the second.)
    #[must_use]
    pub fn a2(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).1
    }

    /// `A₃ = [[−l, 1/b], [−η, 0]]`: observer error dynamics.
    #[must_use]
    pub fn a3(&self) -> Matrix2<T> {
        matrices(self.b, self.kp, self.ki, self.l, self.eta).2
    }

    /// `Φ = [[A₁, A₂], [0, A₃]]` (eq. 22).
    #[must_use]
    pub fn phi(&self) -> Matrix4<T> {
        let (a1, a2, a3) = matrices(self.b, self.kp, self.ki, self.l, self.eta);
        let mut m = Matrix4::zeros();
        m.fixed_view_mut::<2, 2>(0, 0).copy_from(&a1);
        m.fixed_view_mut::<2, 2>(0, 2).copy_from(&a2);
        m.fixed_view_mut::<2, 2>(2, 2).copy_from(&a3);
        m
    }

    /// `B = [0, 0, 0, 1]ᵀ`: where `D⁺d` enters.
    #[must_use]
    pub fn input(&self) -> Vector4<T> {
        Vector4::new(T::zero(), T::zero(), T::zero(), T::one())
    }

    /// Eigenvalues of `Φ`, from its two blocks (each to full relative
    /// accuracy, however stiff): controller pair, then observer pair.
    #[must_use]
    pub fn spectrum(&self) -> Spectrum<T, 4> {
        let [ctrl, obs] = self.lp.blocks();
        let [c1, c2] = ctrl.nodes();
        let [o1, o2] = obs.nodes();
        let eigenvalues =
            SVector::from([c1, c2, o1, o2].map(|z| Complex::new(convert(z.re), convert(z.im))));
        Spectrum {
            eigenvalues,
            decay_rate: convert(ctrl.rate().min(obs.rate())),
        }
    }

    /// Slowest decay rate of the observer, the paper's `λmax` (1/s).
    #[must_use]
    pub fn observer_decay_rate(&self) -> T {
        convert(self.lp.blocks()[1].rate())
    }

    /// Uniform bounds from rest for every disturbance of `class`: upper
    /// bounds, never below the true peak-to-peak gains.
    ///
    /// # Errors
    /// A negative or non-finite class constant, or a non-positive dwell; a
    /// bound that overflows (a dwell so short that the jumps' effect has no
    /// finite bound, say) is refused as [`ErrorKind::NonFinite`].
    pub fn ultimate_bounds(&self, class: &DisturbanceClass<T>) -> Result<Bounds<T>, Error> {
        class.validate()?;
        let (kp, ki) = self.gains;
        let b = V4::new(0.0, 0.0, 0.0, 1.0);
        let rows = impulse_rows(kp, ki);
        let signals = rows.map(|c| self.lp.signal(&c, &b));
        let n = norms(&self.lp, signals, class.dwell().map(|tau| (tau, 3)));
        class.bounds(&n, 1.0)
    }

    /// `sup_{t≥0} |c e^{Φt} s₀|` for the quantity `c` from the initial state
    /// `s₀ = [∫e, e, x̃₁, x̃₂]`, an upper bound.
    ///
    /// # Errors
    /// A non-finite initial state, or a peak that overflows.
    pub fn peak(&self, quantity: Quantity, initial: &Vector4<T>) -> Result<T, Error> {
        let s0 = initial_state(initial)?;
        let (kp, ki) = self.gains;
        let s = self.lp.signal(&quantity.row(kp, ki), &s0).peak_only();
        if !s.finite() {
            return Err(Error::new("initial", ErrorKind::NonFinite));
        }
        round_up(norms(&self.lp, [s], None)[0].sup)
    }

    /// The `M` of eqs. 24 and 26 for a decay rate `λ`: the smallest `M` with
    /// `|c e^{Φt} s₀| ≤ M e^{−λt}` for all `t ≥ 0` (an upper bound of it).
    ///
    /// # Errors
    /// `rate` negative, non-finite, or not below [`Spectrum::decay_rate`]
    /// (then no finite `M` exists); a non-finite initial state.
    pub fn transient_gain(
        &self,
        quantity: Quantity,
        initial: &Vector4<T>,
        rate: T,
    ) -> Result<T, Error> {
        if !rate.is_finite() {
            return Err(Error::new("rate", ErrorKind::NonFinite));
        }
        let lambda = to_f64(rate);
        let [ctrl, obs] = self.lp.blocks();
        if lambda < 0.0 || lambda >= ctrl.rate().min(obs.rate()) {
            return Err(Error::new("rate", ErrorKind::NotHurwitz));
        }
        let s0 = initial_state(initial)?;
        // e^{λt} e^{Φt} = e^{(Φ + λI)t}: the same machinery on the shifted loop
        let lp = continuous_loop(self.f64s(), lambda)
            .map_err(|_| Error::new("rate", ErrorKind::NotHurwitz))?;
        let (kp, ki) = self.gains;
        let s = lp.signal(&quantity.row(kp, ki), &s0).peak_only();
        if !s.finite() {
            return Err(Error::new("initial", ErrorKind::NonFinite));
        }
        round_up(norms(&lp, [s], None)[0].sup)
    }

    /// The saturation-compatibility test of eq. 25 made precise (see
    /// [`Compatibility`] for what it guarantees).
    ///
    /// # Errors
    /// Invalid class constants, a non-finite or non-positive input limit,
    /// negative or non-finite initial error bounds, a bound that overflows.
    pub fn compatibility(&self, query: &SaturationQuery<T>) -> Result<Compatibility<T>, Error> {
        query.class.validate()?;
        let starts = [
            V4::new(0.0, 1.0, 0.0, 0.0),
            V4::new(0.0, 0.0, 1.0, 0.0),
            V4::new(0.0, 0.0, 0.0, 1.0),
        ];
        let (kp, ki) = self.gains;
        let [x2, e, u] = impulse_rows(kp, ki);
        let b = V4::new(0.0, 0.0, 0.0, 1.0);
        // one pass over the grid: three impulse responses for the bounds,
        // six responses to unit initial errors for the transient
        let signals: [_; 9] = core::array::from_fn(|i| match i {
            0 => self.lp.signal(&x2, &b),
            1 => self.lp.signal(&e, &b),
            2 => self.lp.signal(&u, &b),
            _ => self
                .lp
                .signal(if i < 6 { &u } else { &e }, &starts[(i - 3) % 3])
                .peak_only(),
        });
        let n = norms(&self.lp, signals, query.class.dwell().map(|tau| (tau, 3)));
        let bounds = [n[0], n[1], n[2]];
        let effort = [n[3].sup, n[4].sup, n[5].sup];
        let error = [n[6].sup, n[7].sup, n[8].sup];
        compatibility(query, &bounds, 1.0, effort, error)
    }
}

impl ClosedLoop<f64> {
    /// Certificates of a general loop `ṡ = Φ s` whose `Φ` is block upper
    /// triangular with 2×2 blocks `[[a, c], [0, d]]` (continuous), or of a
    /// sampled loop whose `Φ_d − I` is (sampled): the norms of `cᵢ e^{Φt} s₀ᵢ`
    /// (or `cᵢ Φ_dᵏ s₀ᵢ`) for each pair, dwell windows for the first `n` when
    /// `dwell = Some((τ, n))` (τ in samples for a sampled loop). The entry point
    /// for loops that are not of eq. 22's shape (the method is in
    /// `docs/certificates.md`): bring a general `Φ` to this form by an
    /// orthogonal similarity first.
    #[doc(hidden)]
    #[must_use]
    pub fn block_norms<const K: usize>(
        blocks: [Matrix2<f64>; 3],
        sampled: bool,
        pairs: &[(nalgebra::RowVector4<f64>, Vector4<f64>); K],
        dwell: Option<(f64, usize)>,
    ) -> Option<[[f64; 3]; K]> {
        let time = if sampled {
            Time::Sampled
        } else {
            Time::Continuous
        };
        let [a, c, d] = blocks;
        let lp = Loop::new(&a, &c, &d, time)?;
        let signals = pairs.map(|(c, s0)| lp.signal(&c, &s0));
        if !signals.iter().all(|s| s.finite()) {
            return None;
        }
        let n = if sampled {
            sequence_norms(&lp, signals, dwell.map(|(n, k)| (n as u64, k)))?
        } else {
            norms(&lp, signals, dwell)
        };
        n.iter()
            .all(Norms::finite)
            .then(|| n.map(|n| [n.l1, n.sup, n.windows]))
    }
}

/// The continuous loop in f64 with `Φ` shifted by `λI`; construction
/// refusals name the parameter whose product overflows.
fn continuous_loop(g: [f64; 5], shift: f64) -> Result<Loop, Error> {
    let [b, kp, ki, l, eta] = g;
    for (name, v) in [
        ("b", 1.0 / b),
        ("kp", kp / b),
        ("kp", (kp / b) * (kp / b)),
        ("ki", ki / b),
        ("l", l * l),
        ("eta", eta / b),
    ] {
        if !v.is_finite() {
            return Err(Error::new(name, ErrorKind::NonFinite));
        }
    }
    let (a1, a2, a3) = matrices(b, kp, ki, l, eta);
    let s = Matrix2::identity() * shift;
    let lp = Loop::new(&(a1 + s), &a2, &(a3 + s), Time::Continuous)
        .ok_or(Error::new("gains", ErrorKind::NonFinite))?;
    // every signal a certificate uses must have finite coefficients
    let rows = impulse_rows(kp, ki);
    let starts = [
        V4::new(0.0, 1.0, 0.0, 0.0),
        V4::new(0.0, 0.0, 1.0, 0.0),
        V4::new(0.0, 0.0, 0.0, 1.0),
        V4::new(1.0, 0.0, 0.0, 0.0),
    ];
    let all = rows
        .iter()
        .chain(&[R4::new(1.0, 0.0, 0.0, 0.0), R4::new(0.0, 0.0, 1.0, 0.0)])
        .all(|c| starts.iter().all(|s0| lp.signal(c, s0).finite()));
    if all {
        Ok(lp)
    } else {
        Err(Error::new("gains", ErrorKind::NonFinite))
    }
}

fn matrices<T: RealField + Copy>(
    b: T,
    kp: T,
    ki: T,
    l: T,
    eta: T,
) -> (Matrix2<T>, Matrix2<T>, Matrix2<T>) {
    let (z, o) = (T::zero(), T::one());
    (
        Matrix2::new(z, o, -ki / b, -kp / b),
        Matrix2::new(z, z, z, -o / b),
        Matrix2::new(-l, o / b, -eta, z),
    )
}

impl<T: RealField + Copy> AdrcConfig<T> {
    /// The continuous closed loop (eqs. 22-23) of this channel's gains.
    ///
    /// # Errors
    /// Those of the gains' resolution and of [`ClosedLoop::new`].
    pub fn closed_loop(&self) -> Result<ClosedLoop<T>, Error> {
        self.modelled()?;
        let (l, eta) = self.eso().resolved_gains()?;
        let (kp, ki) = self.controller.resolve(self.inertia)?;
        ClosedLoop::new(self.inertia, kp, ki, l, eta)
    }
}
