//! Least-squares identification of one channel's inertia and disturbance
//! from a logged run; see [`Identifier`].

use core::cmp::Ordering::Greater;

use nalgebra::{convert, ComplexField, RealField};

use crate::error::{Error, ErrorKind};
use crate::math::to_f64;

/// Which disturbance terms of `d = −(d0 + c·y + f·sgn y)` are fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
pub enum DisturbanceModel {
    /// `d = −d0`: a constant disturbance only (`c = f = 0`).
    Constant,
    /// `d = −(d0 + c·y)`: constant plus viscous.
    #[default]
    Viscous,
    /// `d = −(d0 + c·y + f·sgn y)`: constant, viscous and Coulomb. Needs a
    /// run in which the velocity changes sign (otherwise `sgn y` is the
    /// constant term again).
    Coulomb,
}

impl DisturbanceModel {
    /// Number of fitted coefficients, the start `y₀` included.
    const fn parameters(self) -> usize {
        match self {
            Self::Constant => 3,
            Self::Viscous => 4,
            Self::Coulomb => 5,
        }
    }
}

/// Most coefficients of any model, and the columns of a factor with the
/// regressand.
const P: usize = 5;
const COLS: usize = P + 1;

/// Rows of a block when the run starts; blocks double in length whenever
/// [`BLOCKS`] are full.
const FIRST_BLOCK: usize = 8;
/// Most blocks kept; after the first merge there are always at least half.
const BLOCKS: usize = 16;
/// Fewest full blocks for the jackknife.
const MIN_BLOCKS: usize = 8;

/// A column whose part not explained by the columns before it is smaller
/// than this share of its norm is taken as collinear with them.
const COLLINEAR: f64 = 1e-9;

/// The upper-triangular factor of `[X | z]` for a set of rows, from Givens
/// rotations.
///
/// The triangular algebra is written with indices, as the formulas read.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Factor {
    /// rows `0..p` of `R`, the regressand's column last (`[i][p]`)
    r: [[f64; COLS]; P],
    /// squared norm of each regressor column, for the collinearity test
    norms: [f64; P],
    /// residual sum of squares
    rss: f64,
    rows: usize,
}

#[allow(clippy::needless_range_loop)]
impl Factor {
    const EMPTY: Self = Self {
        r: [[0.0; COLS]; P],
        norms: [0.0; P],
        rss: 0.0,
        rows: 0,
    };

    /// Rotates the row `[x₀ … x_{p−1} | z]` (in `row[..=p]`) in.
    fn rotate(&mut self, mut row: [f64; COLS], p: usize) {
        for i in 0..p {
            if row[i] == 0.0 {
                continue;
            }
            let rii = self.r[i][i];
            let h = ComplexField::hypot(rii, row[i]);
            let (c, s) = (rii / h, row[i] / h);
            for j in i..=p {
                let (a, b) = (self.r[i][j], row[j]);
                self.r[i][j] = c * a + s * b;
                row[j] = c * b - s * a;
            }
        }
        self.rss += row[p] * row[p];
    }

    fn add_row(&mut self, row: [f64; COLS], p: usize) {
        for (n, x) in self.norms.iter_mut().zip(&row).take(p) {
            *n += x * x;
        }
        self.rotate(row, p);
        self.rows += 1;
    }

    /// The factor of the union of both sets of rows.
    fn merge(&mut self, other: &Self, p: usize) {
        for i in 0..p {
            self.rotate(other.r[i], p);
            self.norms[i] += other.norms[i];
        }
        self.rss += other.rss;
        self.rows += other.rows;
    }

    /// The index of the first column collinear with those before it.
    fn collinear(&self, p: usize) -> Option<usize> {
        (0..p).find(|&i| {
            let norm = ComplexField::sqrt(self.norms[i]);
            ComplexField::abs(self.r[i][i]).partial_cmp(&(COLLINEAR * norm)) != Some(Greater)
        })
    }

    /// Back substitution `R θ = Qᵀz`, and the physical parameters.
    fn solve(&self, p: usize) -> Option<Fit> {
        let mut theta = [0.0; P];
        for i in (0..p).rev() {
            let mut acc = self.r[i][p];
            for j in i + 1..p {
                acc -= self.r[i][j] * theta[j];
            }
            theta[i] = acc / self.r[i][i];
        }
        Fit::new(theta)
    }

    /// `‖R⁻ᵀ g‖`: the standard error of `gᵀθ` per unit noise.
    fn spread(&self, g: [f64; P], p: usize) -> f64 {
        let mut w = [0.0; P];
        let mut norm2 = 0.0;
        for i in 0..p {
            let mut acc = g[i];
            for j in 0..i {
                acc -= self.r[j][i] * w[j];
            }
            w[i] = acc / self.r[i][i];
            norm2 += w[i] * w[i];
        }
        ComplexField::sqrt(norm2)
    }
}

/// The coefficients `(y₀, β, α, γ, β_f)` of one fit and what they mean.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fit {
    theta: [f64; P],
    /// `L(γ) = ln(1 + γ)/γ` and its derivative
    l: f64,
    dl: f64,
    /// `T/b = α·L(γ)`
    q: f64,
    /// `[d0, c, f]`
    disturbance: [f64; 3],
}

impl Fit {
    /// `None` when the fit has no physical meaning: an unstable or
    /// oscillating pole (`γ ≤ −1`) or a non-positive inertia.
    fn new(theta: [f64; P]) -> Option<Self> {
        let [_, beta, alpha, gamma, beta_f] = theta;
        if gamma.partial_cmp(&-1.0) != Some(Greater) {
            return None;
        }
        let (l, dl) = if ComplexField::abs(gamma) < 1e-6 {
            (1.0 - gamma / 2.0, -0.5 + 2.0 * gamma / 3.0)
        } else {
            let ln = ComplexField::ln_1p(gamma);
            (ln / gamma, (gamma / (1.0 + gamma) - ln) / (gamma * gamma))
        };
        let q = alpha * l;
        if !(q > 0.0 && q.is_finite()) {
            return None;
        }
        let inv = 1.0 / alpha;
        Some(Self {
            theta,
            l,
            dl,
            q,
            disturbance: [-beta * inv, -gamma * inv, -beta_f * inv],
        })
    }

    /// Gradients in `θ` of `q` and of `d0, c, f`.
    fn gradients(&self) -> [[f64; P]; 4] {
        let [_, beta, alpha, gamma, beta_f] = self.theta;
        let inv = 1.0 / alpha;
        [
            [0.0, 0.0, self.l, alpha * self.dl, 0.0],
            [0.0, -inv, beta * inv * inv, 0.0, 0.0],
            [0.0, 0.0, gamma * inv * inv, -inv, 0.0],
            [0.0, 0.0, beta_f * inv * inv, 0.0, -inv],
        ]
    }

    /// `[q, d0, c, f]`
    fn values(&self) -> [f64; 4] {
        let [d0, c, f] = self.disturbance;
        [self.q, d0, c, f]
    }
}

/// Streaming least-squares identification of one channel from a logged run.
///
/// Feed the samples of one unbroken run in order with
/// [`push`](Self::push), then call [`estimate`](Self::estimate) (as often
/// as you like: it does not consume the accumulator). The accumulator is a
/// fixed 5 KB or so: no allocation, any run length.
///
/// # Model
/// One channel is the plant of eqs. 15-16 (see
/// [`SaturatedScalarPlant`](crate::SaturatedScalarPlant)):
/// `b·ẏ = u + d`, with the input `u` held over each period (eq. 27) and the
/// disturbance, in input units and with the sign of the plant (it adds to
/// `u`),
///
/// ```text
/// d = −(d0 + c·y + f·sgn y)
/// ```
///
/// so that positive `d0` pushes towards negative `y` (a slope, a constant
/// drag on a robot that only moves forward), positive `c` is a viscous loss
/// and positive `f` a Coulomb friction. [`DisturbanceModel`] chooses which of
/// the three terms are fitted.
///
/// # Why an integral form, and the exact discretization
/// Regressing the difference `(y_{k+1} − y_k)/T` on `u_k` is the obvious
/// fit, but the noisy measurement then sits in the regressand as a
/// difference (its variance doubled and divided by `T²`) and, in closed
/// loop, the input `u_k` computed from `y_k` is correlated with the noise
/// of that difference: least squares is biased. Summing the model instead
/// keeps each measurement in one row only.
///
/// With `u` and `sgn y` held over a period, the plant is linear and first
/// order, and its exact zero-order-hold solution is
/// `y_{k+1} − y_k = γ·y_k + α·(u_k − d0 − f·s_k)`, with `s_k = sgn y_k`,
/// `a = e^{−cT/b}`, `γ = a − 1` and `α = (1 − a)/c` (`α = T/b` when `c = 0`).
/// Summed from the first sample, this is
///
/// ```text
/// y_k = y₀ + β·k + α·Σ_{j<k} u_j + γ·Σ_{j<k} y_j + β_f·Σ_{j<k} s_j,
/// β = −α·d0,  β_f = −α·f
/// ```
///
/// which is linear in `(y₀, β, α, γ, β_f)`: each measured `y_k` is the
/// regressand of its own row, the start `y₀` is fitted (so that the noise
/// of the first sample is not carried into every row), and the regressors
/// are sums of the known input and of past measurements only. The inertia
/// follows exactly as `b = T/(α·ln(1 + γ)/γ)`, and `c = −γ/α`,
/// `d0 = −β/α`, `f = −β_f/α`. The only errors-in-variables left are the
/// noise in `Σ y_j` and `Σ s_j`; their effect on the fit is of the order of
/// `cT/b` (respectively the share of samples whose sign the noise flips)
/// and vanishes for `c = 0` (respectively for a velocity far from zero).
///
/// The fit is streamed through Givens rotations into a 5×5 triangular
/// factor: nothing is stored per sample, nothing is allocated, and the
/// normal equations (whose conditioning is the square of the data's) are
/// never formed. Everything is accumulated in f64 whatever `T`.
///
/// # The interval
/// The textbook least-squares standard error assumes residuals that are
/// independent from sample to sample. A real log breaks that: a filtered
/// velocity (the crate's [`VelocityKalman`](crate::VelocityKalman)) has
/// noise correlated over many samples, and any disturbance the model lacks
/// is summed into the residuals of every later row. The spread that the
/// interval uses is therefore measured on the data themselves, by a
/// delete-one-block jackknife over contiguous stretches of the run: the
/// rows are kept in 8 to 16 blocks of equal length (two neighbours are
/// merged whenever the sixteenth fills, so no length has to be known in
/// advance), the fit is redone with each block left out, and the spread of
/// those fits estimates the standard error. Errors correlated over less
/// than a block, and slow mismatches that differ between blocks, widen it.
/// See [`Identified::inertia_interval`] for what the interval then means.
///
/// # Example
/// ```
/// use adrc::{DisturbanceModel, Identifier, PlantConfig, SaturatedScalarPlant};
///
/// // a 7.7 kg channel, 2 N of constant drag, driven by a square wave
/// let period = 0.01;
/// let config = PlantConfig { inertia: 7.7_f64, input_limit: Some(80.0), panels: 1 };
/// let mut plant = SaturatedScalarPlant::new(&config, 0.0)?;
/// let mut id = Identifier::new(period, DisturbanceModel::Constant)?;
/// for k in 0..400 {
///     let u = if (k / 50) % 2 == 0 { 10.0 } else { -6.0 };
///     let y = plant.output();
///     let step = plant.advance(u, 0.0, period, |_t| -2.0);
///     id.push(step.applied, y)?;
/// }
/// let fit = id.estimate()?;
/// assert!((fit.inertia - 7.7).abs() < 1e-9 && (fit.constant - 2.0).abs() < 1e-9);
/// let (lo, hi) = fit.inertia_interval(3.0)?;
/// assert!(lo <= 7.7 && 7.7 <= hi);
/// # Ok::<(), adrc::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Identifier<T> {
    period: T,
    model: DisturbanceModel,
    /// every row of the run
    total: Factor,
    /// the same rows in contiguous blocks, `blocks[..filled]` full and
    /// `blocks[filled]` filling
    blocks: [Factor; BLOCKS],
    filled: usize,
    block_len: usize,
    /// samples seen, the skipped ones included (the time index `k`)
    samples: usize,
    skipped: usize,
    sum_u: f64,
    sum_y: f64,
    sum_s: f64,
    /// last finite measurement, standing in for a skipped one in the sums
    last_y: Option<f64>,
    /// a non-finite input was refused: the run is broken there
    broken: bool,
}

/// What [`Identifier::estimate`] found.
///
/// Units: input units are N (linear channel) or N·m (angular), output
/// units m/s or rad/s. Terms the chosen [`DisturbanceModel`] does not fit
/// are zero with zero standard error. The standard errors are the block
/// jackknife's (see [`Identifier`]); the
/// textbook one for white residuals is reported beside the inertia's for
/// comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Identified<T> {
    /// Inertia `b`: the mass `m` (kg) or yaw inertia `J` (kg·m²) that the
    /// input accelerates.
    pub inertia: T,
    /// Standard error of `T/b` relative to its estimate (dimensionless),
    /// by the block jackknife: the spread that
    /// [`inertia_interval`](Self::inertia_interval) scales.
    pub inertia_relative_error: T,
    /// The same from the least-squares covariance under white residuals
    /// (dimensionless). Much smaller than `inertia_relative_error` means
    /// the residuals are correlated (filtered noise, a missing model term).
    pub inertia_relative_error_white: T,
    /// Constant term `d0` of the disturbance (input units).
    pub constant: T,
    /// Standard error of `constant` (input units).
    pub constant_error: T,
    /// Viscous coefficient `c` (input units per output unit: N·s/m or
    /// N·m·s/rad).
    pub viscous: T,
    /// Standard error of `viscous` (same units).
    pub viscous_error: T,
    /// Coulomb friction `f` (input units).
    pub coulomb: T,
    /// Standard error of `coulomb` (input units).
    pub coulomb_error: T,
    /// Velocity at the first sample as fitted, `y₀` (output units).
    pub initial: T,
    /// Root mean square of the residuals, `√(RSS/(n − p))` (output units):
    /// with a correct model and white noise, the noise's standard
    /// deviation.
    pub residual_rms: T,
    /// Samples used in the fit.
    pub samples: usize,
    /// Samples whose measurement was not finite and was skipped.
    pub skipped: usize,
    /// Blocks of the jackknife (8 to 16; the standard errors have
    /// `blocks − 1` degrees of freedom).
    pub blocks: usize,
}

impl<T: RealField + Copy> Identified<T> {
    /// The `k`-sigma interval `[b/(1 + k·r), b/(1 − k·r)]` for the inertia
    /// (kg or kg·m²), with `r` the
    /// [`inertia_relative_error`](Self::inertia_relative_error).
    ///
    /// It is the interval `T/b ∈ q̂·(1 ± k·r)` on the quantity the fit is
    /// (nearly) linear in, mapped to `b`, so it is not symmetric about the
    /// estimate.
    ///
    /// What it means: if the channel is the plant of the model (the chosen
    /// disturbance terms and nothing else), the input is known exactly (as
    /// [`ChannelOutput::applied`](crate::ChannelOutput::applied) reports it)
    /// and the measurement noise is stationary with a correlation time
    /// much shorter than a block (a sixteenth to an eighth of the run), then
    /// the estimate is unbiased to first order and `(q̂ − q)/(q̂·r)` is
    /// approximately a Student t with `blocks − 1` degrees of freedom. For
    /// the 7 to 15 degrees of freedom of the jackknife, `k = 3` covers the
    /// true `b` with probability 98 % to 99 %, `k = 4` with 99.5 % to
    /// 99.9 %. It is a statistical interval, not a bound, and it does not
    /// cover a bias of the model: a disturbance that is not of the fitted
    /// form (Coulomb friction fitted as viscous, a traction limit reached
    /// during the run) moves the estimate by more than the interval shows
    /// unless it differs between blocks.
    ///
    /// # Errors
    /// [`ErrorKind::NonFinite`] or [`ErrorKind::NonPositive`] for a
    /// non-finite or negative `k`; [`ErrorKind::NotExcited`] when
    /// `k·r ≥ 1`: the data do not bound the inertia from above at this
    /// confidence.
    pub fn inertia_interval(&self, k: T) -> Result<(T, T), Error> {
        if !k.is_finite() {
            return Err(Error::new("k", ErrorKind::NonFinite));
        }
        if k < T::zero() {
            return Err(Error::new("k", ErrorKind::NonPositive));
        }
        let spread = k * self.inertia_relative_error;
        if spread >= T::one() {
            return Err(Error::new(
                "inertia",
                ErrorKind::NotExcited {
                    reason: "the interval at this confidence has no upper end",
                },
            ));
        }
        Ok((
            self.inertia / (T::one() + spread),
            self.inertia / (T::one() - spread),
        ))
    }
}

impl<T: RealField + Copy> Identifier<T> {
    /// An empty accumulator for samples taken every `period` s.
    ///
    /// # Errors
    /// A non-finite or non-positive `period`, or one outside `[10⁻⁶, 1]` s
    /// (one above 1 s is [`ErrorKind::NotSeconds`]: a rate in Hz, or
    /// milliseconds).
    pub fn new(period: T, model: DisturbanceModel) -> Result<Self, Error> {
        Ok(Self {
            period: crate::error::period(period)?,
            model,
            total: Factor::EMPTY,
            blocks: [Factor::EMPTY; BLOCKS],
            filled: 0,
            block_len: FIRST_BLOCK,
            samples: 0,
            skipped: 0,
            sum_u: 0.0,
            sum_y: 0.0,
            sum_s: 0.0,
            last_y: None,
            broken: false,
        })
    }

    /// The sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> T {
        self.period
    }

    /// The disturbance model fitted.
    #[must_use]
    pub fn model(&self) -> DisturbanceModel {
        self.model
    }

    /// Samples pushed and accepted so far, skipped ones included.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Samples whose measurement was not finite.
    #[must_use]
    pub fn skipped(&self) -> usize {
        self.skipped
    }

    /// Adds sample `k`: the input `applied` that acted from this sample to
    /// the next (input units, as
    /// [`ChannelOutput::applied`](crate::ChannelOutput::applied) reports
    /// it) and the velocity `measured` at this sample (output units), taken
    /// before the input was applied.
    ///
    /// A non-finite `measured` (a sensor fault) is skipped and counted: its
    /// row is left out of the fit and, in the sums of later rows, the last
    /// finite measurement stands in for it (an error of the order of
    /// `cT/b` times the change of `y` over one period, per skipped sample).
    /// Skipped samples at the very start are dropped from the run.
    ///
    /// # Errors
    /// A non-finite `applied` ([`ErrorKind::NonFinite`]): without the input
    /// the run cannot be integrated across this sample, so it is refused,
    /// and so is every later sample; [`estimate`](Self::estimate) still
    /// uses the run up to it. Start a new identifier for the rest of the
    /// log.
    pub fn push(&mut self, applied: T, measured: T) -> Result<(), Error> {
        let (u, y) = (to_f64(applied), to_f64(measured));
        if self.broken || !u.is_finite() {
            self.broken = true;
            return Err(Error::new("applied", ErrorKind::NonFinite));
        }
        if y.is_finite() {
            let p = self.model.parameters();
            let mut row = [
                1.0,
                self.samples as f64,
                self.sum_u,
                self.sum_y,
                self.sum_s,
                0.0,
            ];
            // the regressand follows the model's last regressor
            row[p] = y;
            self.total.add_row(row, p);
            self.add_to_block(row, p);
            self.last_y = Some(y);
        } else {
            self.skipped += 1;
            if self.last_y.is_none() {
                // nothing to integrate from yet: the run starts later
                return Ok(());
            }
        }
        let held = self.last_y.unwrap_or(0.0);
        self.sum_u += u;
        self.sum_y += held;
        self.sum_s += if held > 0.0 {
            1.0
        } else if held < 0.0 {
            -1.0
        } else {
            0.0
        };
        self.samples += 1;
        Ok(())
    }

    fn add_to_block(&mut self, row: [f64; COLS], p: usize) {
        self.blocks[self.filled].add_row(row, p);
        if self.blocks[self.filled].rows < self.block_len {
            return;
        }
        self.filled += 1;
        if self.filled == BLOCKS {
            // pairs of neighbours into one block of twice the length
            for i in 0..BLOCKS / 2 {
                let mut merged = self.blocks[2 * i];
                merged.merge(&self.blocks[2 * i + 1], p);
                self.blocks[i] = merged;
            }
            for b in &mut self.blocks[BLOCKS / 2..] {
                *b = Factor::EMPTY;
            }
            self.filled = BLOCKS / 2;
            self.block_len *= 2;
        }
    }

    /// The least-squares fit of the samples so far.
    ///
    /// # Errors
    /// [`ErrorKind::NotExcited`] when the data cannot determine the model:
    /// too few samples for the jackknife (`samples`: at least 64 finite
    /// ones), an input that is constant over the run (`applied`), a velocity that the summed input explains
    /// without the viscous term, as a constant velocity is (`measured`), a
    /// velocity that never changes sign under the Coulomb model
    /// (`coulomb`), or a fit with a non-positive inertia or an unstable
    /// pole (`inertia`), on the whole run or with one block left out: the
    /// data contradict the model; and a fit that is not finite, whose
    /// inertia is outside `[10⁻¹², 10¹²]`, or whose relative standard error
    /// is 1 or more (`measured`): a glitch far outside the other samples,
    /// or a period that is not the log's.
    pub fn estimate(&self) -> Result<Identified<T>, Error> {
        const WHY: [(&str, &str); P] = [
            ("samples", "the run has no samples"),
            ("samples", "the run is a single sample"),
            (
                "applied",
                "the input is constant over the run",
            ),
            (
                "measured",
                "the viscous term cannot be told from the input: the velocity does not vary independently of the summed input",
            ),
            (
                "coulomb",
                "the velocity never changes sign, so Coulomb friction is a constant: use the viscous model",
            ),
        ];
        let contradiction = Error::new(
            "inertia",
            ErrorKind::NotExcited {
                reason: "the fit gives a non-positive inertia or an unstable pole: the data contradict the model",
            },
        );
        let p = self.model.parameters();
        if self.filled < MIN_BLOCKS {
            return Err(Error::new(
                "samples",
                ErrorKind::NotExcited {
                    reason: "too few finite samples (at least 64 are needed)",
                },
            ));
        }
        if let Some(i) = self.total.collinear(p) {
            return Err(Error::new(
                WHY[i].0,
                ErrorKind::NotExcited { reason: WHY[i].1 },
            ));
        }
        let fit = self.total.solve(p).ok_or(contradiction)?;
        let dof = (self.total.rows - p) as f64;
        let sigma = ComplexField::sqrt(self.total.rss / dof);
        let gradients = fit.gradients();
        let values = fit.values();

        // delete-one-block jackknife; the partial last block stays in
        // every fit
        let blocks = self.filled;
        let mut fits = [[0.0; 4]; BLOCKS];
        for (left_out, v) in fits.iter_mut().enumerate().take(blocks) {
            let mut rest = self.blocks[blocks];
            for (i, b) in self.blocks[..blocks].iter().enumerate() {
                if i != left_out {
                    rest.merge(b, p);
                }
            }
            if let Some(i) = rest.collinear(p) {
                return Err(Error::new(
                    WHY[i].0,
                    ErrorKind::NotExcited { reason: WHY[i].1 },
                ));
            }
            *v = rest.solve(p).ok_or(contradiction)?.values();
        }
        let n = blocks as f64;
        // √((n − 1)/n · Σ(v − v̄)²)
        let jack = |j: usize| -> f64 {
            let mean = fits[..blocks].iter().map(|v| v[j]).sum::<f64>() / n;
            let ss: f64 = fits[..blocks]
                .iter()
                .map(|v| (v[j] - mean) * (v[j] - mean))
                .sum();
            ComplexField::sqrt((n - 1.0) / n * ss)
        };
        let used = |j: usize| j < 2 || (j == 2 && p > 3) || (j == 3 && p > 4);
        let error = |j: usize| if used(j) { jack(j) } else { 0.0 };
        let value = |j: usize| if used(j) { values[j] } else { 0.0 };
        let c = convert::<f64, T>;
        let fitted = Identified {
            inertia: c(to_f64(self.period) / fit.q),
            inertia_relative_error: c(jack(0) / fit.q),
            inertia_relative_error_white: c(sigma * self.total.spread(gradients[0], p) / fit.q),
            constant: c(value(1)),
            constant_error: c(error(1)),
            viscous: c(value(2)),
            viscous_error: c(error(2)),
            coulomb: c(value(3)),
            coulomb_error: c(error(3)),
            initial: c(fit.theta[0]),
            residual_rms: c(sigma),
            samples: self.total.rows,
            skipped: self.skipped,
            blocks,
        };
        // A sample far outside the others (a glitch of 1e300) or a period
        // far from the data's can leave a fit that is finite in part and
        // meaningless: it is refused, never passed off as a result.
        let values = [
            fitted.inertia,
            fitted.inertia_relative_error,
            fitted.inertia_relative_error_white,
            fitted.constant,
            fitted.constant_error,
            fitted.viscous,
            fitted.viscous_error,
            fitted.coulomb,
            fitted.coulomb_error,
            fitted.initial,
            fitted.residual_rms,
        ];
        let inertia = to_f64(fitted.inertia);
        // a standard error as large as the estimate leaves even the sign of
        // 1/b open: that is no inertia at all
        // (a NaN error is caught with the other non-finite values)
        let undetermined = to_f64(fitted.inertia_relative_error) >= 1.0;
        if values.iter().any(|v| !v.is_finite())
            || !(1e-12..=1e12).contains(&inertia)
            || undetermined
        {
            return Err(Error::new(
                "measured",
                ErrorKind::NotExcited {
                    reason: "the fit is not finite, its inertia is outside [1e-12, 1e12] or \
                             its standard error is as large as itself: a sample far outside the \
                             others (a sensor glitch), or a period that is not the log's",
                },
            ));
        }
        Ok(fitted)
    }
}
