//! Pins `VelocityController::step` on a fixed closed-loop sequence, so that
//! an optimization of the step can show that it changed nothing.
//!
//! Each configuration runs 250 samples against a cheap plant (the one of
//! `benches/harness`), with references that step every 0.5 s, saturating the
//! tracks after every edge and a few non-finite references and measurements
//! that exercise the fault paths. Every sample's track torques, applied force
//! and torque, and each channel's `command`, `output` and `applied` are
//! compared with `tests/data/pinned_<config>.txt`, which stores them as hex
//! bit patterns (`f64::to_bits` / `f32::to_bits`), one sample per line.
//!
//! * `bit_exact` demands identical bits, in f64 and in f32 (Rust never fuses
//!   a multiply and an add on its own, so SSE2 and soft-float targets agree;
//!   x87-only targets, and a different `exp_m1` for the ZOH gains at
//!   construction, could move the last bits);
//! * `within_rounding` accepts `|Δ| ≤ ε·(1 + |x|)`, `ε = 1e-9` (f64) or
//!   `1e-4` (f32): a reordering of the arithmetic that rounds differently
//!   passes it and fails `bit_exact`, and is then a deliberate change of
//!   the recorded values.
//!
//! To record new values after such a deliberate change:
//! `ADRC_PIN_WRITE=1 cargo test --test pinned`.

use std::fmt::Write as _;
use std::path::PathBuf;

use adrc::{
    Channel, ControllerOutput, Discretization, Pi, PiConfig, Velocities, VelocityConfig,
    VelocityController,
};
use nalgebra::{convert, RealField};

/// ─── the one line that follows the config rework on main ───────────────
fn set_discretization<T: RealField + Copy>(
    config: &mut VelocityConfig<T>,
    discretization: Discretization,
) {
    config.angular.discretization = discretization;
    config.linear.discretization = discretization;
}

const STEPS: u32 = 250;
const FIELDS: usize = 10;

/// The float types the data can hold.
trait Bits: RealField + Copy {
    fn hex(self) -> String;
    fn from_hex(s: &str) -> Self;
    fn to_f64(self) -> f64;
    const EPS: f64;
}

impl Bits for f64 {
    fn hex(self) -> String {
        format!("{:016x}", self.to_bits())
    }
    fn from_hex(s: &str) -> Self {
        f64::from_bits(u64::from_str_radix(s, 16).expect("hex"))
    }
    fn to_f64(self) -> f64 {
        self
    }
    const EPS: f64 = 1e-9;
}

impl Bits for f32 {
    fn hex(self) -> String {
        format!("{:08x}", self.to_bits())
    }
    fn from_hex(s: &str) -> Self {
        f32::from_bits(u32::from_str_radix(s, 16).expect("hex"))
    }
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    const EPS: f64 = 1e-4;
}

/// The recorded terms of one sample, in file order.
fn fields<T: Copy>(o: &ControllerOutput<T>) -> [T; FIELDS] {
    [
        o.tracks.left,
        o.tracks.right,
        o.tracks.force,
        o.tracks.torque,
        o.angular.command,
        o.angular.output,
        o.angular.applied,
        o.linear.command,
        o.linear.output,
        o.linear.applied,
    ]
}

const NAMES: [&str; FIELDS] = [
    "tracks.left",
    "tracks.right",
    "tracks.force",
    "tracks.torque",
    "angular.command",
    "angular.output",
    "angular.applied",
    "linear.command",
    "linear.output",
    "linear.applied",
];

/// The recorded terms of the fixed sequence.
fn run<T: RealField + Copy, L: Channel<T>>(
    controller: VelocityController<T, L>,
) -> Vec<[T; FIELDS]> {
    outputs(controller).iter().map(fields).collect()
}

/// The fixed closed-loop sequence: what `controller` returns at each sample.
fn outputs<T: RealField + Copy, L: Channel<T>>(
    mut controller: VelocityController<T, L>,
) -> Vec<ControllerOutput<T>> {
    let c = |x: f64| -> T { convert(x) };
    let (t_over_m, t_over_j) = (c(0.01 / 7.7), c(0.01 / 0.2));
    let (d_force, d_torque) = (c(-2.0), c(0.3));
    let mut y = Velocities {
        linear: T::zero(),
        angular: T::zero(),
    };
    let mut log = Vec::new();
    for k in 0..STEPS {
        // edges every 0.5 s: a small step, then steps big enough to
        // saturate the tracks
        let (linear, angular) = match (k / 50) % 3 {
            0 => (0.6, 1.2),
            1 => (3.0, 25.0),
            _ => (-2.5, -20.0),
        };
        let mut r = Velocities {
            linear: c(linear),
            angular: c(angular),
        };
        let mut m = y;
        match k {
            60 | 61 => m.linear = c(f64::NAN),
            140 => r.angular = c(f64::INFINITY),
            141..=143 => {
                m.linear = c(f64::NAN);
                m.angular = c(f64::NEG_INFINITY);
            }
            200 => r.linear = c(f64::NAN),
            _ => {}
        }
        let o = controller.step(r, m);
        log.push(o);
        y.linear += t_over_m * (o.tracks.force + d_force);
        y.angular += t_over_j * (o.tracks.torque + d_torque);
    }
    log
}

fn adrc<T: RealField + Copy>(d: Discretization) -> VelocityController<T> {
    let mut config = VelocityConfig::<T>::paper_experiment();
    set_discretization(&mut config, d);
    VelocityController::new(&config).unwrap()
}

fn pi<T: RealField + Copy>() -> VelocityController<T, Pi<T>> {
    VelocityController::new(&VelocityConfig::<T, PiConfig<T>>::paper_pi_baseline()).unwrap()
}

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(format!("pinned_{name}.txt"))
}

/// The recorded values of `name`, written from `log` first under
/// `ADRC_PIN_WRITE=1` when `write` (by one test only, so that two test
/// threads never write one file).
fn expected<T: Bits>(name: &str, log: &[[T; FIELDS]], write: bool) -> Vec<[T; FIELDS]> {
    let path = path(name);
    if write && std::env::var_os("ADRC_PIN_WRITE").is_some() {
        let mut text = format!(
            "# VelocityController::step, {name}, tests/pinned.rs: one sample per line, \
             hex bits of {}\n",
            NAMES.join(" ")
        );
        for row in log {
            let line: Vec<String> = row.iter().map(|x| x.hex()).collect();
            writeln!(text, "{}", line.join(" ")).unwrap();
        }
        std::fs::write(&path, text).unwrap();
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (record with ADRC_PIN_WRITE=1)", path.display()));
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<T> = l.split_whitespace().map(T::from_hex).collect();
            v.try_into().expect("ten fields per line")
        })
        .collect()
}

/// Compares a run with the recorded values of `name`.
fn check<T: Bits>(name: &str, log: &[[T; FIELDS]], exact: bool) {
    let want = expected::<T>(name, log, exact);
    assert_eq!(want.len(), log.len(), "{name}: number of samples");
    for (k, (got, want)) in log.iter().zip(&want).enumerate() {
        for i in 0..FIELDS {
            let (g, w) = (got[i], want[i]);
            let ok = if exact {
                g.hex() == w.hex()
            } else {
                // a term not computed (NaN) must stay not computed
                let (g, w) = (g.to_f64(), w.to_f64());
                (g.is_nan() && w.is_nan()) || (g - w).abs() <= T::EPS * (1.0 + w.abs())
            };
            assert!(
                ok,
                "{name}: sample {k}, {}: got {} ({}), recorded {} ({})",
                NAMES[i],
                g,
                g.hex(),
                w,
                w.hex()
            );
        }
    }
}

fn all(exact: bool) {
    check(
        "adrc_zoh_f64",
        &run(adrc::<f64>(Discretization::ZeroOrderHold)),
        exact,
    );
    check(
        "adrc_euler_f64",
        &run(adrc::<f64>(Discretization::ForwardEuler)),
        exact,
    );
    check("pi_f64", &run(pi::<f64>()), exact);
    check(
        "adrc_zoh_f32",
        &run(adrc::<f32>(Discretization::ZeroOrderHold)),
        exact,
    );
    check(
        "adrc_euler_f32",
        &run(adrc::<f32>(Discretization::ForwardEuler)),
        exact,
    );
    check("pi_f32", &run(pi::<f32>()), exact);
}

#[test]
fn bit_exact() {
    all(true);
}

#[test]
fn within_rounding() {
    all(false);
}

/// The sequence reaches what it is meant to: saturated tracks, faulted
/// samples and free ones, in every configuration.
#[test]
fn sequence_covers_saturation_and_faults() {
    fn cover<T: RealField + Copy, L: Channel<T>>(name: &str, controller: VelocityController<T, L>) {
        let outputs = outputs(controller);
        let saturated = outputs
            .iter()
            .filter(|o| o.tracks.left_saturated || o.tracks.right_saturated)
            .count();
        let faulted = outputs.iter().filter(|o| o.faulted()).count();
        let free = outputs.len() - saturated - faulted;
        assert!(
            saturated >= 20 && faulted >= 6 && free >= 100,
            "{name}: {saturated} saturated, {faulted} faulted, {free} free"
        );
    }
    cover("adrc_zoh_f64", adrc::<f64>(Discretization::ZeroOrderHold));
    cover("adrc_euler_f32", adrc::<f32>(Discretization::ForwardEuler));
    cover("pi_f64", pi::<f64>());
    cover("pi_f32", pi::<f32>());
}
