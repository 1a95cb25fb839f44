//! The harness the fuzz targets share: a byte cursor that decodes hostile
//! numbers, configurations derived from the paper's presets by byte-driven
//! mutations, and [`Checked`], a [`VelocityController`] whose every call is
//! checked against the promises the crate documents. A broken promise
//! panics, which is what libFuzzer reports.
//!
//! The promises checked on every sample (`VelocityController`, `Faults`,
//! `ChannelOutput`, `Pi`, `Adrc` docs):
//! - the track torques, force and torque are finite, `|τ_l|, |τ_r| ≤ τ_max`,
//!   and the mixer never sees a non-finite input;
//! - `faults.measurement` is exactly "the measurement is not finite", and
//!   `measurement` is what was passed;
//! - `faults.reference` is exactly "the reference the channel used is not
//!   finite"; with no conditioning that reference is the last command, bit
//!   for bit; with conditioning a non-finite command is flagged unless the
//!   command timed out;
//! - `applied`, `output`, `integral_state` and `disturbance` are finite,
//!   `|output| ≤ output_limit`, `|kI·∫e| ≤ 2·limit`, `|x̂₂| ≤ 4·limit`;
//! - a faulted sample leaves the integral and the observer as they were,
//!   and repeats the last applied input;
//! - `reset` returning `Err` changes nothing; a reset with finite track
//!   torques within `τ_max` is accepted when the channels use the mixer's
//!   bounds; after a reset, a step whose references equal the measurement
//!   sends the same track torques (bumpless), unless a reference limit
//!   moves the reference away from it.

use core::fmt::Debug;

use adrc::{
    Adrc, AdrcConfig, Channel, ChannelConfig, ChannelOutput, ConditioningConfig, ControllerOutput,
    Discretization, Eso, MixerConfig, ObserverGains, Pi, PiConfig, PiGains, ReferenceLimits,
    SaturationPolicy, Velocities, VelocityConfig, VelocityController,
};
use nalgebra::RealField;

/// Reports a finding already known (listed in `fuzz/README.md`): a panic,
/// unless `ADRC_FUZZ_SKIP_KNOWN` is set, in which case the input is
/// skipped (returns `true`), so that a run can look past it for new ones.
pub fn known(finding: u32, what: impl FnOnce() -> String) -> bool {
    static SKIP: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    if *SKIP.get_or_init(|| std::env::var_os("ADRC_FUZZ_SKIP_KNOWN").is_some()) {
        return true;
    }
    panic!("fuzz finding {finding}: {}", what())
}

/// With `ADRC_FUZZ_TRACE` set, every call is printed to stderr, so that a
/// crash input can be read as a sequence of calls.
pub fn trace(what: impl FnOnce() -> String) {
    static TRACE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    if *TRACE.get_or_init(|| std::env::var_os("ADRC_FUZZ_TRACE").is_some()) {
        eprintln!("{}", what());
    }
}

/// The two float types the crate runs in.
pub trait Num: RealField + Copy + Debug + PartialEq + Default {
    /// Machine epsilon as f64.
    const EPS: f64;
    /// `x as Self`.
    fn of(x: f64) -> Self;
    /// `self as f64`.
    fn f(self) -> f64;
    /// Same bits (so NaN matches NaN).
    fn same(self, other: Self) -> bool;
    /// A value from raw bits.
    fn raw(bytes: &mut Bytes) -> Self;
    /// Hostile values of this type.
    fn special(i: u8) -> Self;
}

macro_rules! num {
    ($t:ty, $bits:ty, $read:ident) => {
        impl Num for $t {
            const EPS: f64 = <$t>::EPSILON as f64;
            fn of(x: f64) -> Self {
                x as $t
            }
            fn f(self) -> f64 {
                self as f64
            }
            fn same(self, other: Self) -> bool {
                self.to_bits() == other.to_bits()
            }
            fn raw(bytes: &mut Bytes) -> Self {
                <$t>::from_bits(bytes.$read() as $bits)
            }
            fn special(i: u8) -> Self {
                match i % 24 {
                    0 => <$t>::NAN,
                    1 => <$t>::INFINITY,
                    2 => <$t>::NEG_INFINITY,
                    3 => <$t>::MAX,
                    4 => <$t>::MIN,
                    5 => <$t>::MIN_POSITIVE,
                    6 => <$t>::from_bits(1),  // smallest subnormal
                    7 => -<$t>::from_bits(1), // its negative
                    8 => -0.0,
                    9 => 0.0,
                    10 => Self::of(1e300),
                    11 => Self::of(-1e300),
                    12 => 1e30,
                    13 => -1e30,
                    14 => 1e10,
                    15 => -1e10,
                    16 => 1e6,
                    17 => -1e3,
                    18 => <$t>::MAX / 2.0,
                    19 => <$t>::EPSILON,
                    20 => Self::of(1e-300),
                    21 => -1.0,
                    22 => 1.0,
                    _ => <$t>::from_bits(!0 >> 1), // a NaN with payload
                }
            }
        }
    };
}
num!(f64, u64, u64);
num!(f32, u32, u32);

/// A cursor over the fuzzer's bytes; reads past the end give zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    /// Starts at the first byte.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    /// All bytes were read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }

    /// One byte.
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// Two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// Four bytes, little-endian.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// Eight bytes, little-endian.
    pub fn u64(&mut self) -> u64 {
        u64::from(self.u32()) | (u64::from(self.u32()) << 32)
    }

    /// A moderate value in `[-scale, scale]`.
    pub fn moderate(&mut self, scale: f64) -> f64 {
        f64::from(self.u16() as i16) / 32768.0 * scale
    }

    /// A hostile value: special, raw bits, or moderate at a random scale.
    pub fn value<T: Num>(&mut self, scale: f64) -> T {
        match self.u8() {
            t @ 0..=47 => T::special(t),
            48..=55 => T::raw(self),
            56..=95 => {
                let k = f64::from(self.u8() % 32) - 16.0;
                T::of(self.moderate(scale * 10f64.powf(k / 2.0)))
            }
            _ => T::of(self.moderate(scale)),
        }
    }

    /// `x` scaled by `10^k`, `k ∈ [-14, 14]` in steps of 1/8, or replaced
    /// by a hostile value.
    pub fn mutate<T: Num>(&mut self, x: T) -> T {
        match self.u8() {
            b @ 0..=224 => x * T::of(10f64.powf((f64::from(b) - 112.0) / 8.0)),
            b => T::special(b),
        }
    }

    /// `None`, or `Some` of a mutated `base`.
    pub fn option<T: Num>(&mut self, base: f64) -> Option<T> {
        if self.u8() & 1 == 0 {
            None
        } else {
            Some(self.mutate(T::of(base)))
        }
    }
}

/// What the harness needs to see of a channel's state.
pub trait Law<T: Num>: Channel<T> + Copy + PartialEq + Debug {
    /// The integral `∫e`.
    fn integral(&self) -> T;
    /// `kP`.
    fn kp(&self) -> T;
    /// `kI`.
    fn ki(&self) -> T;
    /// The observer, if the law has one.
    fn observer(&self) -> Option<Eso<T>>;
}

impl<T: Num> Law<T> for Adrc<T> {
    fn integral(&self) -> T {
        self.pi().integral()
    }
    fn kp(&self) -> T {
        self.pi().kp()
    }
    fn ki(&self) -> T {
        self.pi().ki()
    }
    fn observer(&self) -> Option<Eso<T>> {
        Some(*self.eso())
    }
}

impl<T: Num> Law<T> for Pi<T> {
    fn integral(&self) -> T {
        Pi::integral(self)
    }
    fn kp(&self) -> T {
        Pi::kp(self)
    }
    fn ki(&self) -> T {
        Pi::ki(self)
    }
    fn observer(&self) -> Option<Eso<T>> {
        None
    }
}

/// A channel configuration the mutations know how to change.
pub trait Tunable<T: Num>: ChannelConfig<T> + Copy + Debug {
    /// Changes one field, chosen by `field`.
    fn tune(&mut self, field: u8, bytes: &mut Bytes);
}

fn tune_gains<T: Num>(gains: &mut PiGains<T>, bytes: &mut Bytes) {
    *gains = match (*gains, bytes.u8() % 4) {
        (PiGains::Explicit { kp, ki }, 0) => PiGains::Explicit {
            kp: bytes.mutate(kp),
            ki,
        },
        (PiGains::Explicit { kp, ki }, 1) => PiGains::Explicit {
            kp,
            ki: bytes.mutate(ki),
        },
        (PiGains::Explicit { .. }, _) => PiGains::Bandwidth {
            omega_c: bytes.mutate(T::of(3.0)),
        },
        (PiGains::Bandwidth { omega_c }, 0 | 1) => PiGains::Bandwidth {
            omega_c: bytes.mutate(omega_c),
        },
        (PiGains::Bandwidth { .. }, _) => PiGains::Explicit {
            kp: bytes.mutate(T::of(1.0)),
            ki: bytes.mutate(T::of(1.0)),
        },
    }
}

fn tune_observer<T: Num>(gains: &mut ObserverGains<T>, bytes: &mut Bytes) {
    *gains = match (*gains, bytes.u8() % 4) {
        (ObserverGains::Explicit { l, eta }, 0) => ObserverGains::Explicit {
            l: bytes.mutate(l),
            eta,
        },
        (ObserverGains::Explicit { l, eta }, 1) => ObserverGains::Explicit {
            l,
            eta: bytes.mutate(eta),
        },
        (ObserverGains::Explicit { .. }, _) => ObserverGains::Bandwidth {
            omega_o: bytes.mutate(T::of(15.0)),
        },
        (ObserverGains::Bandwidth { omega_o }, 0 | 1) => ObserverGains::Bandwidth {
            omega_o: bytes.mutate(omega_o),
        },
        (ObserverGains::Bandwidth { .. }, _) => ObserverGains::Explicit {
            l: bytes.mutate(T::of(71.34)),
            eta: bytes.mutate(T::of(254.47)),
        },
    }
}

impl<T: Num> Tunable<T> for AdrcConfig<T> {
    fn tune(&mut self, field: u8, bytes: &mut Bytes) {
        match field % 7 {
            0 => self.inertia = bytes.mutate(self.inertia),
            1 => tune_gains(&mut self.controller, bytes),
            2 => tune_observer(&mut self.observer, bytes),
            3 => {
                self.discretization = if bytes.u8() & 1 == 0 {
                    Discretization::ForwardEuler
                } else {
                    Discretization::ZeroOrderHold
                }
            }
            4 => self.output_limit = bytes.option(10.0),
            5 => self.plausibility.max_step = bytes.option(1.0),
            _ => self.plausibility.max_abs = bytes.option(10.0),
        }
    }
}

impl<T: Num> Tunable<T> for PiConfig<T> {
    fn tune(&mut self, field: u8, bytes: &mut Bytes) {
        match field % 5 {
            0 => self.inertia = bytes.mutate(self.inertia),
            1 => tune_gains(&mut self.controller, bytes),
            2 => self.output_limit = bytes.option(10.0),
            3 => self.plausibility.max_step = bytes.option(1.0),
            _ => self.plausibility.max_abs = bytes.option(10.0),
        }
    }
}

fn tune_limits<T: Num>(limits: &mut ReferenceLimits<T>, bytes: &mut Bytes) {
    match bytes.u8() % 3 {
        0 => limits.velocity = bytes.option(1.0),
        1 => limits.acceleration = bytes.option(2.0),
        _ => limits.jerk = bytes.option(4.0),
    }
}

/// Byte-driven mutations of a whole configuration: none to seven fields
/// changed (scaled by up to 10¹⁴ either way, or replaced by a hostile
/// value).
pub fn mutate<T: Num, C: Tunable<T>>(config: &mut VelocityConfig<T, C>, bytes: &mut Bytes) {
    for _ in 0..bytes.u8() % 8 {
        let field = bytes.u8();
        match field % 12 {
            0 => config.period = bytes.mutate(config.period),
            1..=3 => config.angular.tune(bytes.u8(), bytes),
            4..=6 => config.linear.tune(bytes.u8(), bytes),
            7 => {
                let m = &mut config.mixer;
                match bytes.u8() % 4 {
                    0 => m.sprocket_diameter = bytes.mutate(m.sprocket_diameter),
                    1 => m.track_spacing = bytes.mutate(m.track_spacing),
                    2 => m.torque_limit = bytes.mutate(m.torque_limit),
                    _ => {
                        m.policy = match bytes.u8() % 3 {
                            0 => SaturationPolicy::PerTrack,
                            1 => SaturationPolicy::YawPriority,
                            _ => SaturationPolicy::Proportional,
                        }
                    }
                }
            }
            8 => tune_limits(&mut config.conditioning.linear, bytes),
            9 => tune_limits(&mut config.conditioning.angular, bytes),
            10 => config.conditioning.command_timeout = bytes.option(0.5),
            _ => config.conditioning.track_slew_rate = bytes.option(100.0),
        }
    }
}

/// The example robot of `examples/robot_loop.toml`: 45 kg at 50 Hz, tuned
/// by bandwidth, yaw priority, with conditioning.
fn robot_loop<T: Num, C>(channel: impl Fn(f64) -> C) -> VelocityConfig<T, C> {
    let limits = |v: f64, a: f64, j: Option<f64>| ReferenceLimits {
        velocity: Some(T::of(v)),
        acceleration: Some(T::of(a)),
        jerk: j.map(T::of),
    };
    VelocityConfig {
        period: T::of(0.02),
        angular: channel(2.5),
        linear: channel(45.0),
        mixer: MixerConfig {
            sprocket_diameter: T::of(0.15),
            track_spacing: T::of(0.5),
            torque_limit: T::of(20.0),
            policy: SaturationPolicy::YawPriority,
        },
        conditioning: ConditioningConfig {
            linear: limits(1.2, 0.8, Some(4.0)),
            angular: limits(1.0, 2.0, None),
            command_timeout: Some(T::of(0.5)),
            fault_timeout: Some(T::of(0.25)),
            track_slew_rate: Some(T::of(100.0)),
        },
    }
}

/// An ADRC configuration: the paper's experiment or the example robot
/// (chosen by a byte), mutated.
pub fn adrc_config<T: Num>(bytes: &mut Bytes) -> VelocityConfig<T> {
    let mut config = if bytes.u8() & 1 == 0 {
        VelocityConfig::<T>::paper_experiment()
    } else {
        robot_loop(|inertia| AdrcConfig {
            inertia: T::of(inertia),
            controller: PiGains::Bandwidth {
                omega_c: T::of(3.0),
            },
            observer: ObserverGains::Bandwidth {
                omega_o: T::of(15.0),
            },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        })
    };
    mutate(&mut config, bytes);
    config
}

/// A PI configuration: the paper's baseline or the example robot, mutated.
pub fn pi_config<T: Num>(bytes: &mut Bytes) -> VelocityConfig<T, PiConfig<T>> {
    let mut config = if bytes.u8() & 1 == 0 {
        VelocityConfig::<T, PiConfig<T>>::paper_pi_baseline()
    } else {
        robot_loop(|inertia| PiConfig {
            inertia: T::of(inertia),
            controller: PiGains::Bandwidth {
                omega_c: T::of(3.0),
            },
            output_limit: None,
            plausibility: Default::default(),
        })
    };
    mutate(&mut config, bytes);
    config
}

/// A [`VelocityController`] whose every call is checked.
pub struct Checked<T: Num, L: Law<T>> {
    /// The controller under test.
    pub ctl: VelocityController<T, L>,
    conditioning: ConditioningConfig<T>,
    /// the last command
    cmd: Velocities<T>,
    /// the input each channel applied last (linear F, angular τ)
    held: Velocities<T>,
    /// a toy plant for closed-loop stretches: `(v, ω)` and `(m, J)`
    plant: Velocities<T>,
    inertia: Velocities<T>,
    /// samples run
    pub samples: u64,
}

/// `|x| ≤ bound·(1 + slack)`, in f64 so that the product cannot overflow.
fn within<T: Num>(x: T, bound: T, slack: f64) -> bool {
    x.f().abs() <= bound.f() * (1.0 + slack)
}

impl<T: Num, L: Law<T>> Checked<T, L> {
    /// Builds the controller; `None` when the configuration is refused
    /// (which must not panic).
    pub fn new<C: ChannelConfig<T, Channel = L> + Debug>(
        config: &VelocityConfig<T, C>,
    ) -> Option<Self> {
        let built = VelocityController::new(config);
        trace(|| format!("new({config:?}) -> {:?}", built.as_ref().map(|_| ())));
        let ctl = built.ok()?;
        for (name, law) in [("linear", ctl.linear()), ("angular", ctl.angular())] {
            let (kp, ki) = (law.kp(), law.ki());
            if !(kp > T::zero() && ki > T::zero() && kp.is_finite() && ki.is_finite())
                && known(1, || {
                    format!("{name} gains resolved to kp = {kp:?}, ki = {ki:?}")
                })
            {
                return None;
            }
        }
        // bounds near the subnormal range: every product with them rounds
        // away, including the derived plausibility step
        let tiny = T::special(5) * T::of(1e6); // MIN_POSITIVE·10⁶
        let bounds = [
            ctl.mixer().motor_limit(),
            ctl.linear().output_limit(),
            ctl.angular().output_limit(),
        ];
        if bounds.iter().any(|&b| b < tiny)
            && known(3, || {
                format!("accepted bounds {bounds:?} near the subnormal range")
            })
        {
            return None;
        }
        let zero = Velocities::default();
        Some(Self {
            ctl,
            conditioning: config.conditioning,
            cmd: zero,
            held: zero,
            plant: zero,
            inertia: Velocities {
                linear: config.linear.inertia(),
                angular: config.angular.inertia(),
            },
            samples: 0,
        })
    }

    /// `command`, remembered for the checks.
    pub fn command(&mut self, reference: Velocities<T>) {
        trace(|| format!("command({reference:?})"));
        self.ctl.command(reference);
        self.cmd = reference;
    }

    /// `update`, checked.
    pub fn update(&mut self, measurement: Velocities<T>) -> ControllerOutput<T> {
        let before = self.ctl;
        let out = self.ctl.update(measurement);
        trace(|| format!("update({measurement:?}) -> {out:?}"));
        self.samples += 1;
        self.check(&before, &out, measurement);
        out
    }

    /// `step`, checked.
    pub fn step(
        &mut self,
        reference: Velocities<T>,
        measurement: Velocities<T>,
    ) -> ControllerOutput<T> {
        self.command(reference);
        self.update(measurement)
    }

    /// `reset`, checked: an `Err` changes nothing; arguments the docs
    /// accept are accepted.
    pub fn reset(&mut self, measurement: Velocities<T>, left: T, right: T) -> bool {
        let before = self.ctl;
        let result = self.ctl.reset(measurement, left, right);
        trace(|| format!("reset({measurement:?}, {left:?}, {right:?}) -> {result:?}"));
        let lim = self.ctl.mixer().motor_limit();
        let finite = measurement.linear.is_finite()
            && measurement.angular.is_finite()
            && left.is_finite()
            && right.is_finite();
        let valid = finite && left.abs() <= lim && right.abs() <= lim;
        match result {
            Err(e) => {
                // `==` is not enough: the stored command may be NaN, and
                // NaN != NaN; Debug prints every float exactly
                assert!(
                    self.ctl == before || format!("{:?}", self.ctl) == format!("{before:?}"),
                    "reset({measurement:?}, {left:?}, {right:?}) returned Err({e}) \
                     but changed the controller:\n{before:?}\n->\n{:?}",
                    self.ctl
                );
                let mixer = self.ctl.mixer();
                let default_bounds = self.ctl.linear().output_limit() == mixer.force_limit()
                    && self.ctl.angular().output_limit() == mixer.torque_limit();
                assert!(
                    !(valid && default_bounds),
                    "reset({measurement:?}, {left:?}, {right:?}) refused ({e}) with finite \
                     track torques within τ_max = {lim:?} and the mixer's channel bounds"
                );
                false
            }
            Ok(()) => {
                assert!(
                    valid,
                    "reset({measurement:?}, {left:?}, {right:?}) accepted beyond τ_max = {lim:?}"
                );
                for (name, law) in [
                    ("linear", self.ctl.linear()),
                    ("angular", self.ctl.angular()),
                ] {
                    let eso_finite = law
                        .observer()
                        .is_none_or(|e| e.output().is_finite() && e.disturbance().is_finite());
                    assert!(
                        law.integral().is_finite() && eso_finite,
                        "reset left a non-finite {name} state: {law:?}"
                    );
                }
                let (force, torque) = self.ctl.mixer().applied(left, right);
                let f = self.ctl.linear().output_limit();
                let t = self.ctl.angular().output_limit();
                self.held = Velocities {
                    linear: force.clamp(-f, f),
                    angular: torque.clamp(-t, t),
                };
                self.cmd = measurement;
                true
            }
        }
    }

    /// A reset, then a step whose references equal the measurement: the
    /// same track torques must come out (unless a reference velocity limit
    /// moves the reference).
    pub fn bumpless(&mut self, measurement: Velocities<T>, left: T, right: T) {
        if !self.reset(measurement, left, right) {
            return;
        }
        let inside = |l: &ReferenceLimits<T>, x: T| l.velocity.is_none_or(|v| x.abs() <= v);
        if !(inside(&self.conditioning.linear, measurement.linear)
            && inside(&self.conditioning.angular, measurement.angular))
        {
            return;
        }
        let out = self.step(measurement, measurement);
        let lim = self.ctl.mixer().motor_limit();
        let tol = 1e3 * T::EPS * lim.f();
        let close = |a: T, b: T| (a.f() - b.f()).abs() <= tol;
        if close(out.tracks.left, left) && close(out.tracks.right, right) {
            return;
        }
        // PI resets its integral to applied/kI, which overflows for a tiny kI
        let overflows = |law: &L| {
            law.observer().is_none() && !(T::of(2.0) * law.output_limit() / law.ki()).is_finite()
        };
        let tiny_ki = overflows(self.ctl.linear()) || overflows(self.ctl.angular());
        assert!(
            tiny_ki && known(4, || format!("PI reset with a tiny kI: {:?}", self.ctl)),
            "not bumpless: reset({measurement:?}, {left:?}, {right:?}) then step(r = y) sent \
             ({:?}, {:?}); τ_max = {lim:?}\n{out:?}\n{:?}",
            out.tracks.left,
            out.tracks.right,
            self.ctl
        );
    }

    /// `n` samples in closed loop on a toy plant `b·ẏ = u + d`, towards
    /// `reference`, with a constant disturbance `d`.
    pub fn closed_loop(&mut self, n: u32, reference: Velocities<T>, d: Velocities<T>) {
        let period = self.ctl.period();
        self.command(reference);
        for _ in 0..n {
            let out = self.update(self.plant);
            let advance = |y: T, u: T, d: T, b: T| {
                let next = y + period / b * (u + d);
                if next.is_finite() {
                    next
                } else {
                    T::zero()
                }
            };
            self.plant = Velocities {
                linear: advance(
                    self.plant.linear,
                    out.tracks.force,
                    d.linear,
                    self.inertia.linear,
                ),
                angular: advance(
                    self.plant.angular,
                    out.tracks.torque,
                    d.angular,
                    self.inertia.angular,
                ),
            };
        }
    }

    fn check(
        &mut self,
        before: &VelocityController<T, L>,
        out: &ControllerOutput<T>,
        measurement: Velocities<T>,
    ) {
        let tracks = &out.tracks;
        let lim = self.ctl.mixer().motor_limit();
        assert!(
            tracks.left.is_finite()
                && tracks.right.is_finite()
                && tracks.force.is_finite()
                && tracks.torque.is_finite(),
            "non-finite tracks: {out:?}"
        );
        assert!(
            tracks.left.abs() <= lim && tracks.right.abs() <= lim,
            "track torque beyond τ_max = {lim:?}: {out:?}"
        );
        assert!(
            !tracks.invalid_input,
            "the mixer was given a non-finite command: {out:?}"
        );
        let timed_out = out.conditioning.timed_out;
        let conditioned = self.conditioning != ConditioningConfig::default();
        let channels = [
            (
                "linear",
                &out.linear,
                self.cmd.linear,
                measurement.linear,
                before.linear(),
                self.ctl.linear(),
                self.held.linear,
            ),
            (
                "angular",
                &out.angular,
                self.cmd.angular,
                measurement.angular,
                before.angular(),
                self.ctl.angular(),
                self.held.angular,
            ),
        ];
        for (name, ch, cmd, y, old, new, held) in channels {
            check_channel(name, ch, cmd, y, old, new, held, conditioned, timed_out);
        }
        assert_eq!(
            out.faulted(),
            out.linear.faults.any() || out.angular.faults.any()
        );
        self.held = Velocities {
            linear: out.linear.applied,
            angular: out.angular.applied,
        };
    }
}

#[allow(clippy::too_many_arguments)]
fn check_channel<T: Num, L: Law<T>>(
    name: &str,
    ch: &ChannelOutput<T>,
    cmd: T,
    y: T,
    old: &L,
    new: &L,
    held: T,
    conditioned: bool,
    timed_out: bool,
) {
    let f = &ch.faults;
    assert!(
        ch.measurement.same(y),
        "{name}: measurement {:?} reported for {y:?}",
        ch.measurement
    );
    assert_eq!(
        f.measurement,
        !y.is_finite(),
        "{name}: faults.measurement wrong for {y:?}: {ch:?}"
    );
    assert_eq!(
        f.reference,
        !ch.reference.is_finite(),
        "{name}: faults.reference wrong: {ch:?}"
    );
    if !conditioned {
        assert!(
            ch.reference.same(cmd),
            "{name}: reference {:?} used for the command {cmd:?}",
            ch.reference
        );
    } else if !timed_out && !cmd.is_finite() {
        assert!(
            f.reference,
            "{name}: non-finite command {cmd:?} not flagged: {ch:?}"
        );
    }
    assert!(
        ch.applied.is_finite()
            && ch.output.is_finite()
            && ch.integral_state.is_finite()
            && ch.disturbance.is_finite(),
        "{name}: non-finite term: {ch:?}"
    );
    let limit = new.output_limit();
    // finding 2: a faulted sample holds the last applied input, which the
    // mixer maps back from the track torques and which rounding can put
    // past the bound (by about ulp(τ_max)·D/d)
    if ch.output.abs() > limit {
        let what = || format!("{name}: output beyond the bound {limit:?}: {ch:?}");
        assert!(f.any() && known(2, what), "{}", what());
    }
    let ki_integral = new.ki().f() * ch.integral_state.f();
    if ki_integral.abs() > 2.0 * limit.f() * (1.0 + 1e-5) {
        // a bound near the subnormal range loses it to rounding
        let tiny = T::special(5).f() * 1e6; // special 5: MIN_POSITIVE
        let tiny = limit.f() < tiny || ch.integral_state.f().abs() < tiny;
        let what = || format!("{name}: |kI·∫e| = {ki_integral} beyond 2·limit = {limit:?}: {ch:?}");
        assert!(tiny && known(3, what), "{}", what());
    }
    assert!(
        within(ch.disturbance, limit * T::of(4.0), 1e-5),
        "{name}: |x̂₂| beyond 4·limit = {:?}: {ch:?}",
        limit * T::of(4.0)
    );
    if f.any() {
        assert!(
            ch.output.same(held) && ch.applied.same(held),
            "{name}: faulted sample did not repeat the held input {held:?}: {ch:?}"
        );
        assert!(
            new.integral().same(old.integral()) && new.observer() == old.observer(),
            "{name}: faulted sample changed the state:\n{old:?}\n->\n{new:?}\n{ch:?}"
        );
        let d = old.observer().map_or(T::zero(), |e| e.disturbance());
        assert!(
            ch.integral_state.same(old.integral()) && ch.disturbance.same(d),
            "{name}: faulted sample reported a state it does not hold: {ch:?}"
        );
    } else {
        assert!(
            ch.command.is_finite() && ch.output.same(ch.command.clamp(-limit, limit)),
            "{name}: output is not the bounded command: {ch:?}"
        );
    }
}

/// A velocity pair of hostile values.
pub fn velocities<T: Num>(bytes: &mut Bytes, scale: f64) -> Velocities<T> {
    Velocities {
        linear: bytes.value(scale),
        angular: bytes.value(scale),
    }
}

/// A track torque for a reset: hostile, a fraction of `τ_max` (up to 1.5),
/// exactly `±τ_max`, or an ulp beyond it.
pub fn track_torque<T: Num>(bytes: &mut Bytes, lim: T) -> T {
    match bytes.u8() % 8 {
        0 => bytes.value(1.0),
        1 => lim,
        2 => -lim,
        3 => lim * T::of(1.0 + T::EPS),
        4 => -lim * T::of(1.0 + T::EPS),
        _ => lim * T::of(bytes.moderate(1.5)),
    }
}

/// Runs the byte-driven sequence of calls on `checked`: steps, commands,
/// updates, resets (bumpless or arbitrary) and closed-loop stretches;
/// `reset_weight` (0-255) is how often a call is a reset.
pub fn run<T: Num, L: Law<T>>(checked: &mut Checked<T, L>, bytes: &mut Bytes, reset_weight: u8) {
    let mut calls = 0;
    while !bytes.is_empty() && calls < 4096 {
        calls += 1;
        let op = bytes.u8();
        if op < reset_weight {
            let lim = checked.ctl.mixer().motor_limit();
            let m = velocities(bytes, 2.0);
            let (l, r) = (track_torque(bytes, lim), track_torque(bytes, lim));
            if op & 1 == 0 {
                checked.reset(m, l, r);
            } else {
                checked.bumpless(m, l, r);
            }
            continue;
        }
        match op % 8 {
            0..=2 => {
                let r = velocities(bytes, 2.0);
                let m = velocities(bytes, 2.0);
                checked.step(r, m);
            }
            3 => checked.command(velocities(bytes, 2.0)),
            4 | 5 => {
                let m = velocities(bytes, 2.0);
                checked.update(m);
            }
            _ => {
                let n = u32::from(bytes.u8() % 64) + 1;
                let r = Velocities {
                    linear: T::of(bytes.moderate(2.0)),
                    angular: T::of(bytes.moderate(2.0)),
                };
                let d = Velocities {
                    linear: T::of(bytes.moderate(200.0)),
                    angular: T::of(bytes.moderate(50.0)),
                };
                checked.closed_loop(n, r, d);
            }
        }
    }
}

/// Decodes a configuration and a sequence from `data` and runs it:
/// byte 0 picks f32 or f64 and ADRC or PI.
pub fn fuzz_controller(data: &[u8], reset_weight: u8) {
    let mut bytes = Bytes::new(data);
    match bytes.u8() % 4 {
        0 => controller::<f64, _>(adrc_config(&mut bytes), &mut bytes, reset_weight),
        1 => controller::<f64, _>(pi_config(&mut bytes), &mut bytes, reset_weight),
        2 => controller::<f32, _>(adrc_config(&mut bytes), &mut bytes, reset_weight),
        _ => controller::<f32, _>(pi_config(&mut bytes), &mut bytes, reset_weight),
    }
}

fn controller<T: Num, C>(config: VelocityConfig<T, C>, bytes: &mut Bytes, reset_weight: u8)
where
    C: ChannelConfig<T> + Debug,
    C::Channel: Law<T>,
{
    if let Some(mut checked) = Checked::new(&config) {
        run(&mut checked, bytes, reset_weight);
    }
}

/// The fixed sequence a loaded configuration is run through: 50 samples of
/// moderate references and measurements, a NaN and a finite spike among
/// them, a reset, and 50 closed-loop samples.
pub fn fixed_sequence<T: Num, C>(config: &VelocityConfig<T, C>)
where
    C: ChannelConfig<T> + Debug,
    C::Channel: Law<T>,
{
    let Some(mut checked) = Checked::new(config) else {
        return;
    };
    for k in 0..50 {
        let t = f64::from(k) * 0.1;
        let r = Velocities {
            linear: T::of(0.5 * t.sin()),
            angular: T::of(0.3 * t.cos()),
        };
        let mut m = Velocities {
            linear: T::of(0.4 * (t - 0.2).sin()),
            angular: T::of(0.2 * (t - 0.3).cos()),
        };
        match k {
            20 => m.linear = T::of(f64::NAN),
            30 => m.angular = T::of(1e6),
            _ => {}
        }
        checked.step(r, m);
    }
    let lim = checked.ctl.mixer().motor_limit();
    let half = lim * T::of(0.5);
    checked.bumpless(Velocities::default(), half, -half);
    let r = Velocities {
        linear: T::of(0.5),
        angular: T::of(0.2),
    };
    checked.closed_loop(50, r, Velocities::default());
}
