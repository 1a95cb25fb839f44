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
//!   for bit, while no channel is stopped; with conditioning a non-finite
//!   command is flagged unless the command timed out;
//! - `applied`, `output`, `integral_state` and `disturbance` are finite,
//!   `|output| ≤ output_limit`, `|kI·∫e| ≤ 2·limit`, `|x̂₂| ≤ 4·limit`;
//! - a faulted sample leaves the integral and the observer as they were,
//!   and repeats the last applied input, unless the watchdog stops that
//!   channel (its output is zero) or ramps it after resuming (the held
//!   input within the ramp's share of the bound);
//! - the watchdog, kept by the harness as its docs state it ([`Watch`]):
//!   `conditioning.linear_stopped`/`angular_stopped` are exactly its
//!   verdicts, so `safe_stop()` comes only once a streak of faults has
//!   lasted `fault_timeout`; a stopped channel outputs zero; while a channel
//!   is stopped both targets are zero (a non-finite command still passes,
//!   and is flagged); a resumed channel's output stays within `k/n` of its
//!   bound `k` samples after resuming, and the resuming sample within the
//!   input acting (finding 6); a stopped channel's `applied` is what its
//!   share of the tracks delivers (finding 7); a relapse soon after latches;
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
        match field % 13 {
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
            11 => config.conditioning.fault_timeout = bytes.option(0.25),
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
        deceleration: None,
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
    let mut config = adrc_preset(bytes.u8() & 1 == 1);
    mutate(&mut config, bytes);
    config
}

/// The paper's experiment, or the example robot.
fn adrc_preset<T: Num>(robot: bool) -> VelocityConfig<T> {
    if !robot {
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
    }
}

/// A PI configuration: the paper's baseline or the example robot, mutated.
pub fn pi_config<T: Num>(bytes: &mut Bytes) -> VelocityConfig<T, PiConfig<T>> {
    let mut config = pi_preset(bytes.u8() & 1 == 1);
    mutate(&mut config, bytes);
    config
}

/// The paper's PI baseline, or the example robot.
fn pi_preset<T: Num>(robot: bool) -> VelocityConfig<T, PiConfig<T>> {
    if !robot {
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
    }
}

/// What the watchdog does with one channel in a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Runs as usual.
    Run,
    /// Stopped: its output is zero.
    Stopped,
    /// Clean for a whole timeout after a stop: restarted bumplessly.
    Resume,
    /// `k` samples after resuming, of `n`: the output within `k/n` of the
    /// bound.
    Ramp(u32, u32),
}

/// The fault record of one channel, as `VelocityController`'s *Faults* and
/// `watchdog.rs` describe it: a streak starts at a faulted sample and goes
/// on while faults recur fewer than `gap` clean samples apart; once it has
/// lasted `n` samples the channel stops; `n` clean samples in a row resume
/// it, its bound ramping over `n` more; a stop within `relapse` samples of
/// resuming latches until a reset. Kept apart from the controller so that
/// the checks say what must happen, not what the code did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Watch {
    /// samples since the streak's first fault (0: no streak)
    age: u32,
    /// clean samples in a row
    clean: u32,
    stopped: bool,
    latched: bool,
    /// samples since the last resumption, while a relapse would latch
    since_resume: Option<u32>,
}

impl Watch {
    /// Records one sample; `(n, gap, relapse)` in samples.
    fn record(&mut self, faulted: bool, (n, gap, relapse): (u32, u32, u32)) -> Mode {
        if self.latched {
            return Mode::Stopped;
        }
        self.since_resume = self
            .since_resume
            .map(|k| k.saturating_add(1))
            .filter(|&k| k < relapse);
        if faulted {
            self.clean = 0;
            self.age = self.age.saturating_add(1);
        } else {
            self.clean = self.clean.saturating_add(1);
            // a clean run of `gap` ends the streak: it never began
            self.age = match self.age {
                0 => 0,
                _ if self.clean >= gap => 0,
                a => a.saturating_add(1),
            };
        }
        if self.stopped {
            if self.clean >= n {
                *self = Self {
                    since_resume: Some(0),
                    ..Self::default()
                };
                return Mode::Resume;
            }
            return Mode::Stopped;
        }
        if self.age >= n {
            self.stopped = true;
            self.latched = self.since_resume.is_some();
            return Mode::Stopped;
        }
        match self.since_resume {
            Some(k) if k < n => Mode::Ramp(k, n),
            _ => Mode::Run,
        }
    }

    /// Stopped until a reset.
    pub fn latched(&self) -> bool {
        self.latched
    }
}

/// The fault timeout in samples, as the watchdog counts it: `t/period`
/// rounded up (in f64), a quotient within 10⁻⁵ of a whole number being that
/// number, capped at `u32::MAX`.
fn timeout_samples<T: Num>(t: T, period: T) -> u32 {
    let n = t.f() / period.f();
    let whole = n.round();
    let n = if (n - whole).abs() <= 1e-5 * whole {
        whole
    } else {
        n.ceil()
    };
    n.min(f64::from(u32::MAX)) as u32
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
    /// the force and torque that acted in the last sample
    acting: Velocities<T>,
    /// a toy plant for closed-loop stretches: `(v, ω)` and `(m, J)`
    plant: Velocities<T>,
    inertia: Velocities<T>,
    /// samples run
    pub samples: u64,
    /// the fault timeout, the streak gap and the relapse window, in
    /// samples; `None` without a fault timeout
    pub timeout: Option<(u32, u32, u32)>,
    /// the watchdog's record of each channel (linear, angular)
    pub watch: (Watch, Watch),
    /// what the watchdog did with each channel in the last sample
    pub modes: (Mode, Mode),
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
        let timeout = config.conditioning.fault_timeout.map(|t| {
            let n = timeout_samples(t, ctl.period());
            (n, (n / 4).max(1), n.saturating_mul(8))
        });
        Some(Self {
            timeout,
            watch: Default::default(),
            modes: (Mode::Run, Mode::Run),
            ctl,
            conditioning: config.conditioning,
            cmd: zero,
            held: zero,
            acting: zero,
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
                self.acting = self.held;
                self.cmd = measurement;
                // a reset forgets every streak and stop, a latch included
                self.watch = Default::default();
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
        self.command(reference);
        for _ in 0..n {
            self.plant_sample(|y| y, d);
        }
    }

    /// The toy plant's velocities `(v, ω)`.
    pub fn plant(&self) -> Velocities<T> {
        self.plant
    }

    /// One sample in closed loop on the toy plant, its velocities measured
    /// through `sensor` (which may lie), then the plant advanced under the
    /// forces the tracks apply and the disturbance `d`.
    pub fn plant_sample(
        &mut self,
        sensor: impl FnOnce(Velocities<T>) -> Velocities<T>,
        d: Velocities<T>,
    ) -> ControllerOutput<T> {
        let period = self.ctl.period();
        let out = self.update(sensor(self.plant));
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
        out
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
        // the fault timeout alone leaves the conditioner off: references
        // are then the commands themselves
        let c = &self.conditioning;
        let off = ReferenceLimits::default();
        let conditioned = c.linear != off
            || c.angular != off
            || c.command_timeout.is_some()
            || c.track_slew_rate.is_some();
        // both targets are zero while a channel was stopped as of the last
        // sample
        let stopping = self.watch.0.stopped || self.watch.1.stopped;
        self.modes = match self.timeout {
            Some(t) => (
                self.watch.0.record(out.linear.faults.any(), t),
                self.watch.1.record(out.angular.faults.any(), t),
            ),
            None => (Mode::Run, Mode::Run),
        };
        let (ml, ma) = self.modes;
        assert_eq!(
            (
                out.conditioning.linear_stopped,
                out.conditioning.angular_stopped
            ),
            (ml == Mode::Stopped, ma == Mode::Stopped),
            "stop flags are not the watchdog's verdicts {:?} (record {:?}, timeout {:?}): {out:?}",
            self.modes,
            self.watch,
            self.timeout
        );
        assert_eq!(out.safe_stop(), ml == Mode::Stopped || ma == Mode::Stopped);
        let channels = [
            (
                "linear",
                &out.linear,
                self.cmd.linear,
                measurement.linear,
                before.linear(),
                self.ctl.linear(),
                self.held.linear,
                ml,
                out.tracks.force,
                self.acting.linear,
            ),
            (
                "angular",
                &out.angular,
                self.cmd.angular,
                measurement.angular,
                before.angular(),
                self.ctl.angular(),
                self.held.angular,
                ma,
                out.tracks.torque,
                self.acting.angular,
            ),
        ];
        for (name, ch, cmd, y, old, new, held, mode, share, acting) in channels {
            let watched = Watched {
                mode,
                share,
                acting,
                stopping,
                conditioned,
                timed_out,
            };
            check_channel(name, ch, cmd, y, old, new, held, watched);
        }
        assert_eq!(
            out.faulted(),
            out.linear.faults.any() || out.angular.faults.any()
        );
        self.held = Velocities {
            linear: out.linear.applied,
            angular: out.angular.applied,
        };
        // what the controller commits as acting: the tracks' force and
        // torque once a track was limited, else what the channels asked for
        let limited = tracks.left_saturated || tracks.right_saturated;
        self.acting = if limited || out.conditioning.slew_limited {
            Velocities {
                linear: tracks.force,
                angular: tracks.torque,
            }
        } else {
            Velocities {
                linear: out.linear.output,
                angular: out.angular.output,
            }
        };
    }
}

/// What the watchdog and the conditioning did around one channel's sample.
struct Watched<T> {
    /// the watchdog's verdict on this channel
    mode: Mode,
    /// the channel's share of this sample's track torques (force or torque)
    share: T,
    /// the input that acted on the channel in the last sample, which a
    /// resumption restarts from
    acting: T,
    /// a channel was stopped as of the last sample: the targets are zero
    stopping: bool,
    /// the conditioner is on
    conditioned: bool,
    /// the command timed out
    timed_out: bool,
}

/// `x` within `±b`, as the controller bounds a ramping channel.
fn bound<T: Num>(x: T, b: T) -> T {
    if x > b {
        b
    } else if x < -b {
        -b
    } else {
        x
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
    watched: Watched<T>,
) {
    let Watched {
        mode,
        share,
        acting,
        stopping,
        conditioned,
        timed_out,
    } = watched;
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
        // during a stop the target is standstill, but a non-finite command
        // passes on so that it is still flagged
        let target = if stopping && cmd.is_finite() {
            T::zero()
        } else {
            cmd
        };
        assert!(
            ch.reference.same(target),
            "{name}: reference {:?} used for the command {cmd:?} (stopping: {stopping})",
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
    // what the output must be: the held input on a faulted sample, the
    // bounded command on a clean one; zero when stopped; within the ramp's
    // share of the bound after resuming
    let base = if f.any() {
        held
    } else {
        assert!(
            ch.command.is_finite(),
            "{name}: a clean sample with a non-finite command: {ch:?}"
        );
        ch.command.clamp(-limit, limit)
    };
    let expected = match mode {
        Mode::Stopped => T::zero(),
        Mode::Ramp(k, n) => bound(base, T::of(f64::from(k) / f64::from(n)) * limit),
        Mode::Run | Mode::Resume => base,
    };
    // finding 6: a resuming sample runs at full authority, before the ramp
    // that follows it starts from a share of 1/n
    let slack = 1e3 * T::EPS * limit.f();
    if mode == Mode::Resume && ch.output.f().abs() > bound(acting, limit).f().abs() + slack {
        let what = || {
            format!(
                "{name}: resumed at {:?}, beyond the input acting, {acting:?}, that its \
                 authority ramps from: {ch:?}",
                ch.output
            )
        };
        assert!(known(6, what), "{}", what());
    }
    assert!(
        ch.output.same(expected),
        "{name}: output {:?}, not {expected:?} (watchdog {mode:?}, faulted {}, held {held:?}): {ch:?}",
        ch.output,
        f.any()
    );
    // `applied` is the input that acted; while stopped that is the
    // channel's share of the tracks
    if mode == Mode::Stopped && (ch.applied.f() - bound(share, limit).f()).abs() > slack {
        // finding 7: a faulted sample commits nothing, so it reports the
        // input held from before the stop
        let what = || {
            format!(
                "{name}: stopped, the tracks apply {share:?}, yet `applied` is {:?}: {ch:?}",
                ch.applied
            )
        };
        assert!(f.any() && known(7, what), "{}", what());
    }
    if f.any() {
        // a faulted sample commits nothing: `applied` is the channel's
        // last committed input
        assert!(
            ch.applied.same(held),
            "{name}: faulted sample did not report the held input {held:?}: {ch:?}"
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

/// A sensor (or command) fault the `faults` target injects on a channel.
#[derive(Debug, Clone, Copy)]
enum Fault<T> {
    /// the true velocity
    Clean,
    /// a dead sensor: NaN or infinite every sample
    Dead(T),
    /// stuck at one value
    Stuck(T),
    /// in the wrong unit: the true velocity times a factor (deg/s: 57.3)
    Scale(T),
    /// a hostile value every other sample, the true one between
    Alternating,
    /// bursts of `on` NaN samples every `every` samples
    Bursts { on: u32, every: u32 },
    /// a non-finite command on the channel every sample
    Command(T),
}

/// A xorshift stream for per-sample garbage, so that a long fault costs
/// the fuzzer no bytes.
struct Garbage(u64);

impl Garbage {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn value<T: Num>(&mut self) -> T {
        let r = self.next();
        match r % 4 {
            0 => T::special((r >> 8) as u8),
            1 => T::of(f64::from_bits(r >> 2 | 0x3ff0_0000_0000_0000) * 1e3),
            _ => T::of(((r >> 16) as i16) as f64 * 10f64.powi((r >> 32) as i32 % 12)),
        }
    }
}

impl<T: Num> Fault<T> {
    fn decode(bytes: &mut Bytes, n: u32) -> Self {
        match bytes.u8() % 8 {
            0 | 1 => Self::Clean,
            2 => Self::Dead(T::special([0, 1, 2, 23][usize::from(bytes.u8() % 4)])),
            3 => Self::Stuck(bytes.value(2.0)),
            4 => Self::Scale(match bytes.u8() % 8 {
                0 => T::of(180.0 / core::f64::consts::PI),
                1 => T::of(100.0),
                2 => T::of(1000.0),
                3 => T::of(-1.0),
                4 => T::of(0.01),
                5 => T::of(1e6),
                6 => T::zero(),
                _ => T::of(bytes.moderate(100.0)),
            }),
            5 => Self::Alternating,
            6 => {
                // bursts around the streak gap and the timeout
                let scale = n.clamp(1, 1000);
                Self::Bursts {
                    on: 1 + u32::from(bytes.u8()) * scale / 64,
                    every: 1 + u32::from(bytes.u8()) * scale / 32,
                }
            }
            _ => Self::Command(T::special([0, 1, 2, 23][usize::from(bytes.u8() % 4)])),
        }
    }

    /// What the sensor reads at sample `k` of the fault for a true `y`.
    fn read(&self, y: T, k: u32, garbage: &mut Garbage) -> T {
        match *self {
            Self::Clean | Self::Command(_) => y,
            Self::Dead(x) | Self::Stuck(x) => x,
            Self::Scale(s) => y * s,
            Self::Alternating => {
                if k.is_multiple_of(2) {
                    garbage.value()
                } else {
                    y
                }
            }
            Self::Bursts { on, every } => {
                if k % every.max(on + 1) < on {
                    T::of(f64::NAN)
                } else {
                    y
                }
            }
        }
    }
}

/// The `faults` target: a sane configuration (a preset, with a chosen fault
/// timeout and slew limit, mutated only when a byte says so), then a
/// sequence of segments in closed loop on the toy plant, each a fault of a
/// chosen kind on one or both channels for a chosen length, a clean stretch
/// or a reset. Besides every promise of [`Checked`], on every sample:
/// - a channel whose reported faults have lasted `n` samples in a row is
///   stopped (nothing holds a torque beyond the timeout);
/// - a stopped channel's share of the tracks (the force for the linear one,
///   the torque for the angular one) is zero at once without a slew limit,
///   and with one, once the stop has lasted the ramp `2τ_max/(rate·T)`,
///   on every sample the slew limit did not hold back; both channels
///   stopped that long, the track torques are exactly zero;
/// - a channel clean for `n` samples in a row is not stopped unless it
///   latched, and clean for `2n`, it runs unramped.
pub fn fuzz_faults(data: &[u8]) {
    let mut bytes = Bytes::new(data);
    let kind = bytes.u8();
    let robot = bytes.u8() & 1 == 1;
    match kind % 4 {
        0 => faults::<f64, _>(sane(adrc_preset(robot), &mut bytes), &mut bytes),
        1 => faults::<f64, _>(sane(pi_preset(robot), &mut bytes), &mut bytes),
        2 => faults::<f32, _>(sane(adrc_preset(robot), &mut bytes), &mut bytes),
        _ => faults::<f32, _>(sane(pi_preset(robot), &mut bytes), &mut bytes),
    }
}

/// The fault timeout and slew limit under test, on a preset mutated only
/// when a byte says so (one input in four): most inputs then run a robot
/// that tracks, which is where stops and resumptions mean something.
fn sane<T: Num, C: Tunable<T>>(
    mut config: VelocityConfig<T, C>,
    bytes: &mut Bytes,
) -> VelocityConfig<T, C> {
    if bytes.u8().is_multiple_of(4) {
        mutate(&mut config, bytes);
    }
    let period = config.period.f();
    config.conditioning.fault_timeout = match bytes.u8() % 8 {
        0 => Some(T::of(0.25)),
        1 => Some(T::of(0.05)),
        2 => Some(T::of(0.1)),
        3 => Some(T::of(0.5)),
        4 => Some(T::of(period)),
        5 => Some(T::of(3.0 * period + 1e-4)),
        6 => Some(T::of(0.0301)),
        _ => Some(bytes.mutate(T::of(0.25))),
    };
    config.conditioning.track_slew_rate = match bytes.u8() % 4 {
        0 => None,
        1 => Some(T::of(100.0)),
        2 => Some(T::of(20.0)),
        _ => Some(T::of(1000.0)),
    };
    config
}

/// One channel's record in the `faults` target.
#[derive(Default, Clone, Copy)]
struct Run {
    /// reported faulted samples in a row
    faulted: u32,
    /// reported clean samples in a row
    clean: u32,
    /// samples in a row the channel was stopped
    stopped: u64,
}

impl Run {
    fn record(&mut self, faulted: bool, stopped: bool) {
        if faulted {
            self.faulted += 1;
            self.clean = 0;
        } else {
            self.clean += 1;
            self.faulted = 0;
        }
        self.stopped = if stopped { self.stopped + 1 } else { 0 };
    }
}

fn faults<T: Num, C>(config: VelocityConfig<T, C>, bytes: &mut Bytes)
where
    C: ChannelConfig<T> + Debug,
    C::Channel: Law<T>,
{
    let Some(mut checked) = Checked::new(&config) else {
        return;
    };
    // the target's checks are about the watchdog: without a timeout there
    // is none to check (the harness's promises still are, above)
    let Some((n, _, _)) = checked.timeout else {
        return;
    };
    let lim = checked.ctl.mixer().motor_limit();
    // samples the slew limit takes to bring a track from -τ_max to τ_max
    let ramp = config.conditioning.track_slew_rate.map_or(0.0, |rate| {
        (2.0 * lim.f() / (rate.f() * checked.ctl.period().f())).ceil() + 1.0
    });
    let mut runs = [Run::default(); 2];
    let mut last = (T::zero(), T::zero());
    let mut samples = 0u32;
    while !bytes.is_empty() && samples < 16384 {
        let fault = Fault::<T>::decode(bytes, n);
        let mask = bytes.u8();
        // a length in samples, up to four timeouts or 1024 samples
        let len = match bytes.u8() {
            b @ 0..=127 => u32::from(b) + 1,
            b => (u32::from(b - 127) * n.min(1 << 20) / 32).clamp(1, 1024),
        };
        let reference = Velocities {
            linear: T::of(bytes.moderate(1.0)),
            angular: T::of(bytes.moderate(1.0)),
        };
        let d = Velocities {
            linear: T::of(bytes.moderate(50.0)),
            angular: T::of(bytes.moderate(5.0)),
        };
        if mask >= 240 {
            // a bumpless reset from where the robot is, under the torques
            // acting
            trace(|| "-- reset".into());
            let plant = checked.plant();
            checked.reset(plant, last.0, last.1);
            runs = [Run::default(); 2];
            continue;
        }
        // linear, angular, or both
        let on = (mask % 3 != 1, !mask.is_multiple_of(3));
        trace(|| format!("-- {fault:?} on {on:?} for {len} samples"));
        let mut garbage = Garbage(u64::from(bytes.u32()) | 1);
        for k in 0..len {
            samples += 1;
            let mut command = reference;
            if let Fault::Command(x) = fault {
                if on.0 {
                    command.linear = x;
                }
                if on.1 {
                    command.angular = x;
                }
            }
            checked.command(command);
            let sensor = |y: Velocities<T>| Velocities {
                linear: if on.0 {
                    fault.read(y.linear, k, &mut garbage)
                } else {
                    y.linear
                },
                angular: if on.1 {
                    fault.read(y.angular, k, &mut garbage)
                } else {
                    y.angular
                },
            };
            let out = checked.plant_sample(sensor, d);
            last = (out.tracks.left, out.tracks.right);
            check_watchdog(&checked, &out, &mut runs, n, ramp);
        }
    }
}

/// The `faults` target's checks on one sample, from the faults the channels
/// reported (a stuck or mis-scaled sensor that reads plausibly is no fault
/// the controller can see).
fn check_watchdog<T: Num, L: Law<T>>(
    checked: &Checked<T, L>,
    out: &ControllerOutput<T>,
    runs: &mut [Run; 2],
    n: u32,
    ramp: f64,
) {
    let stopped = [
        out.conditioning.linear_stopped,
        out.conditioning.angular_stopped,
    ];
    let faulted = [out.linear.faults.any(), out.angular.faults.any()];
    let latched = [checked.watch.0.latched(), checked.watch.1.latched()];
    let modes = [checked.modes.0, checked.modes.1];
    let mixer = checked.ctl.mixer();
    let shares = [
        (out.tracks.force, mixer.force_limit()),
        (out.tracks.torque, mixer.torque_limit()),
    ];
    for (i, name) in ["linear", "angular"].into_iter().enumerate() {
        let run = &mut runs[i];
        run.record(faulted[i], stopped[i]);
        assert!(
            run.faulted < n || stopped[i],
            "{name}: faulted {} samples in a row (timeout {n}) and not stopped: {out:?}",
            run.faulted
        );
        assert!(
            run.clean < n || !stopped[i] || latched[i],
            "{name}: clean {} samples in a row (timeout {n}), not latched, and still \
             stopped: {out:?}",
            run.clean
        );
        assert!(
            run.clean < 2 * n.min(u32::MAX / 2) || latched[i] || modes[i] == Mode::Run,
            "{name}: clean {} samples in a row (timeout {n}) and not running ({:?}): {out:?}",
            run.clean,
            modes[i]
        );
        let (share, limit) = shares[i];
        if stopped[i] {
            let settled = run.stopped as f64 > ramp;
            let held_back = out.conditioning.slew_limited;
            let tol = T::of(1e3 * T::EPS) * limit;
            assert!(
                !settled || held_back || share.abs() <= tol,
                "{name}: stopped for {} samples (slew ramp {ramp}), yet its share of the \
                 tracks is {share:?}: {out:?}",
                run.stopped
            );
        }
    }
    if stopped[0] && stopped[1] && runs[0].stopped.min(runs[1].stopped) as f64 > ramp {
        assert!(
            out.tracks.left == T::zero() && out.tracks.right == T::zero(),
            "both channels stopped for {} samples (slew ramp {ramp}), yet the tracks are \
             not at rest: {out:?}",
            runs[0].stopped.min(runs[1].stopped)
        );
    }
}
