//! The closed-loop step harness, shared by `benches/baselines.rs` and
//! `examples/step_count.rs` (which `scripts/instructions.sh` runs under
//! callgrind), so that wall time and instruction counts measure the same
//! loop.
//!
//! Every step feeds a cheap plant, `v += T/m·(F + d_F)`, `ω += T/J·(τ + d_τ)`
//! with a small constant disturbance, so each step depends on the last. The
//! references are a square wave (period 5 s); after each edge the PI loops
//! (`kP = 200` on a 0.5 m/s step) saturate, the ADRC loops do not.
//! The plant, the references and the wrapping are identical for the crate's
//! configurations and for the two baselines:
//!
//! * `pid` 4: two PI loops with the paper's PI gains (angular `kP = 12`,
//!   `kI = 6`, linear `kP = 200`, `kI = 100`; `pid` takes the integral gain
//!   per sample, so `kI·T`) bounded by `τ̄max = 24.17 N·m` and
//!   `F_max = 83.33 N`;
//! * `ladrc-no-std` 0.2: two first-order channels in f32 (`b0 = 1/J`, `1/m`)
//!   with the bandwidths of the paper's ADRC tuning (controller poles `kP/b`,
//!   observer `l/2 = 35.67 rad/s`) and the same bounds, through the plain
//!   fixed-period `update`.
//!
//! Each loop's step is one non-inlined call whose complete output is passed
//! to [`black_box`], as a caller that logs every term would use it.
#![allow(dead_code)]

use std::hint::black_box;

use adrc::{Discretization, Pi, PiConfig, Velocities, VelocityConfig, VelocityController};
use ladrc_no_std::ladrc::{LadrcFirstOrder, LadrcFirstOrderConfig};
use ladrc_no_std::OutputLimit;
use nalgebra::{convert, RealField};
use pid::Pid;

/// Sample period `T` (s).
pub const PERIOD: f64 = 0.01;
/// Yaw inertia `J` (kg·m²) and mass `m` (kg) of the paper's robot.
pub const J: f64 = 0.2;
pub const M: f64 = 7.7;
/// Channel bounds `τ̄max` (N·m) and `F_max` (N).
pub const TORQUE_LIMIT: f64 = 24.17;
pub const FORCE_LIMIT: f64 = 83.33;

/// ─── the one line that follows the config rework on main ───────────────
/// Sets the observers' discretization of an ADRC configuration.
pub fn set_discretization<T: RealField + Copy>(
    config: &mut VelocityConfig<T>,
    discretization: Discretization,
) {
    config.angular.discretization = discretization;
    config.linear.discretization = discretization;
}

/// The paper's ADRC controller with the given observer discretization.
pub fn adrc<T: RealField + Copy>(discretization: Discretization) -> VelocityController<T> {
    let mut config = VelocityConfig::<T>::paper_experiment();
    set_discretization(&mut config, discretization);
    VelocityController::new(&config).expect("the paper's tuning is valid")
}

/// The paper's PI baseline through the crate.
pub fn pi<T: RealField + Copy>() -> VelocityController<T, Pi<T>> {
    VelocityController::new(&VelocityConfig::<T, PiConfig<T>>::paper_pi_baseline())
        .expect("the paper's PI tuning is valid")
}

/// Two velocity loops: one step from references and measurements to the
/// `(force, torque)` that acts on the plant.
pub trait TwoLoops<T> {
    /// One control sample.
    fn step(&mut self, reference: Velocities<T>, measurement: Velocities<T>) -> (T, T);
}

impl<T: RealField + Copy, L: adrc::Channel<T>> TwoLoops<T> for VelocityController<T, L> {
    #[inline(never)]
    fn step(&mut self, reference: Velocities<T>, measurement: Velocities<T>) -> (T, T) {
        let out = VelocityController::step(self, reference, measurement);
        black_box(&out);
        // what the tracks deliver
        (out.tracks.force, out.tracks.torque)
    }
}

/// Two PI loops of `pid` 4 (`P` is `Pid<f32>` or `Pid<f64>`).
pub struct PidPair<P> {
    angular: P,
    linear: P,
}

macro_rules! pid_pair {
    ($t:ty) => {
        impl PidPair<Pid<$t>> {
            /// The paper's PI gains, `kI` per sample as `pid` takes it.
            pub fn paper() -> Self {
                let loop_ = |kp: f64, ki: f64, limit: f64| {
                    let mut p = Pid::new(0.0 as $t, limit as $t);
                    p.p(kp as $t, limit as $t)
                        .i((ki * PERIOD) as $t, limit as $t);
                    p
                };
                Self {
                    angular: loop_(12.0, 6.0, TORQUE_LIMIT),
                    linear: loop_(200.0, 100.0, FORCE_LIMIT),
                }
            }
        }

        impl TwoLoops<$t> for PidPair<Pid<$t>> {
            #[inline(never)]
            fn step(&mut self, reference: Velocities<$t>, measurement: Velocities<$t>) -> ($t, $t) {
                self.angular.setpoint(reference.angular);
                self.linear.setpoint(reference.linear);
                let out = (
                    self.angular.next_control_output(measurement.angular),
                    self.linear.next_control_output(measurement.linear),
                );
                black_box(&out);
                (out.1.output, out.0.output)
            }
        }
    };
}
pid_pair!(f32);
pid_pair!(f64);

/// Two first-order channels of `ladrc-no-std` 0.2 (f32 only).
pub struct LadrcPair {
    angular: LadrcFirstOrder,
    linear: LadrcFirstOrder,
}

impl LadrcPair {
    /// Bandwidths of the paper's ADRC tuning: controller `kP/b`
    /// (0.85/0.2 and 30.09/7.7 rad/s), observer `l/2 = 35.67 rad/s`.
    pub fn paper() -> Self {
        let channel = |b: f64, kp: f64, limit: f64| {
            let config = LadrcFirstOrderConfig::from_bandwidth(
                PERIOD as f32,
                (1.0 / b) as f32,
                (kp / b) as f32,
                35.67,
            )
            .with_output_limit(OutputLimit::new(-limit as f32, limit as f32));
            LadrcFirstOrder::new(config).expect("valid LADRC tuning")
        };
        Self {
            angular: channel(J, 0.85, TORQUE_LIMIT),
            linear: channel(M, 30.09, FORCE_LIMIT),
        }
    }
}

impl TwoLoops<f32> for LadrcPair {
    #[inline(never)]
    fn step(&mut self, reference: Velocities<f32>, measurement: Velocities<f32>) -> (f32, f32) {
        let out = (
            self.angular.update(reference.angular, measurement.angular),
            self.linear.update(reference.linear, measurement.linear),
        );
        black_box(&out);
        (out.1.control, out.0.control)
    }
}

/// The crate's controller through its lean entry point
/// [`VelocityController::step_tracks`]: only the track torques come back.
pub struct Tracks<C>(pub C);

impl<T: RealField + Copy, L: adrc::Channel<T>> TwoLoops<T> for Tracks<VelocityController<T, L>> {
    #[inline(never)]
    fn step(&mut self, reference: Velocities<T>, measurement: Velocities<T>) -> (T, T) {
        let tracks = self.0.step_tracks(reference, measurement);
        black_box(&tracks);
        (tracks.force, tracks.torque)
    }
}

/// No controller at all, only the call and the harness around it: its count
/// is the part of every other figure that is not the controller's.
pub struct Harness;

impl<T: RealField + Copy> TwoLoops<T> for Harness {
    #[inline(never)]
    fn step(&mut self, reference: Velocities<T>, measurement: Velocities<T>) -> (T, T) {
        let out = (reference, measurement);
        black_box(&out);
        (T::zero(), T::zero())
    }
}

/// The plant `v' = (F + d_F)/m`, `ω' = (τ + d_τ)/J`, one Euler step per
/// sample, and the square-wave references.
pub struct ClosedLoop<T> {
    velocities: Velocities<T>,
    k: u32,
    t_over_m: T,
    t_over_j: T,
    d_force: T,
    d_torque: T,
    high: Velocities<T>,
    low: Velocities<T>,
}

impl<T: RealField + Copy> ClosedLoop<T> {
    /// At rest, at time zero.
    pub fn new() -> Self {
        Self {
            velocities: Velocities {
                linear: T::zero(),
                angular: T::zero(),
            },
            k: 0,
            t_over_m: convert(PERIOD / M),
            t_over_j: convert(PERIOD / J),
            d_force: convert(-2.0),
            d_torque: convert(0.3),
            high: Velocities {
                linear: convert(0.3),
                angular: convert(0.628),
            },
            low: Velocities {
                linear: convert(-0.2),
                angular: convert(-0.4),
            },
        }
    }

    /// Runs `n` samples of `controller` against the plant; returns the sum of
    /// the final velocities so that nothing can be optimized away.
    pub fn run<L: TwoLoops<T>>(&mut self, controller: &mut L, n: u32) -> T {
        for _ in 0..n {
            self.sample(controller);
        }
        self.velocities.linear + self.velocities.angular
    }

    /// One sample: reference, controller step, plant step.
    #[inline(always)]
    pub fn sample<L: TwoLoops<T>>(&mut self, controller: &mut L) {
        let reference = if (self.k / 250).is_multiple_of(2) {
            self.high
        } else {
            self.low
        };
        self.k = self.k.wrapping_add(1);
        let (force, torque) = controller.step(reference, self.velocities);
        self.velocities.linear += self.t_over_m * (force + self.d_force);
        self.velocities.angular += self.t_over_j * (torque + self.d_torque);
    }
}

impl<T: RealField + Copy> Default for ClosedLoop<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Every configuration the harness measures, by name: the crate's first,
/// then the baselines.
pub const CONFIGS: [&str; 13] = [
    "adrc_zoh_f64",
    "adrc_euler_f64",
    "pi_f64",
    "adrc_zoh_f32",
    "adrc_euler_f32",
    "pi_f32",
    "adrc_zoh_f64_tracks",
    "pi_f64_tracks",
    "adrc_zoh_f32_tracks",
    "pid_f64",
    "pid_f32",
    "ladrc_f32",
    "harness_f64",
];

/// Runs `n` closed-loop samples of the configuration `name` from rest;
/// `None` for an unknown name.
pub fn run_named(name: &str, n: u32) -> Option<f64> {
    let f = |x: f32| f64::from(x);
    Some(match name {
        "adrc_zoh_f64" => ClosedLoop::new().run(&mut adrc::<f64>(Discretization::ZeroOrderHold), n),
        "adrc_euler_f64" => {
            ClosedLoop::new().run(&mut adrc::<f64>(Discretization::ForwardEuler), n)
        }
        "pi_f64" => ClosedLoop::new().run(&mut pi::<f64>(), n),
        "adrc_zoh_f32" => {
            f(ClosedLoop::new().run(&mut adrc::<f32>(Discretization::ZeroOrderHold), n))
        }
        "adrc_euler_f32" => {
            f(ClosedLoop::new().run(&mut adrc::<f32>(Discretization::ForwardEuler), n))
        }
        "pi_f32" => f(ClosedLoop::new().run(&mut pi::<f32>(), n)),
        "adrc_zoh_f64_tracks" => {
            ClosedLoop::new().run(&mut Tracks(adrc::<f64>(Discretization::ZeroOrderHold)), n)
        }
        "pi_f64_tracks" => ClosedLoop::new().run(&mut Tracks(pi::<f64>()), n),
        "adrc_zoh_f32_tracks" => {
            f(ClosedLoop::new().run(&mut Tracks(adrc::<f32>(Discretization::ZeroOrderHold)), n))
        }
        "pid_f64" => ClosedLoop::new().run(&mut PidPair::<Pid<f64>>::paper(), n),
        "pid_f32" => f(ClosedLoop::new().run(&mut PidPair::<Pid<f32>>::paper(), n)),
        "ladrc_f32" => f(ClosedLoop::new().run(&mut LadrcPair::paper(), n)),
        "harness_f64" => ClosedLoop::new().run(&mut Harness, n),
        _ => return None,
    })
}
