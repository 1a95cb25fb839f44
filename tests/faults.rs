//! What the controller does when a sensor lies, in closed loop on the
//! crate's plant (the paper's robot, with a viscous drag so that a robot
//! without torque comes to rest): a garbage first sample cannot latch it,
//! a fault that lasts ends in a safe stop (torque at zero, never held), and
//! clean data brings it back bumplessly.

mod common;

use adrc::{
    ConditioningConfig, ControllerOutput, PlantConfig, SaturatedScalarPlant, Velocities,
    VelocityConfig, VelocityController,
};
use common::{c, f};
use nalgebra::RealField;
use proptest::prelude::*;

/// Drag coefficients (N per m/s, N·m per rad/s): the robot coasts to rest
/// within about a second without torque (time constants 0.39 and 0.4 s).
const DRAG: (f64, f64) = (20.0, 0.5);
const REFERENCE: (f64, f64) = (0.5, 0.5);

struct Robot<T> {
    linear: SaturatedScalarPlant<T>,
    angular: SaturatedScalarPlant<T>,
}

impl<T: RealField + Copy> Robot<T> {
    fn new() -> Self {
        let plant = |b: f64| {
            let cfg = PlantConfig {
                inertia: c(b),
                input_limit: None,
                panels: 1,
            };
            SaturatedScalarPlant::new(&cfg, T::zero()).unwrap()
        };
        Self {
            linear: plant(7.7),
            angular: plant(0.2),
        }
    }

    fn truth(&self) -> (f64, f64) {
        (f(self.linear.output()), f(self.angular.output()))
    }

    fn apply(&mut self, out: &ControllerOutput<T>, period: f64) {
        let (v, w) = self.truth();
        let drag_v: T = c(-DRAG.0 * v);
        let drag_w: T = c(-DRAG.1 * w);
        let h: T = c(period);
        self.linear
            .advance(out.tracks.force, T::zero(), h, |_| drag_v);
        self.angular
            .advance(out.tracks.torque, T::zero(), h, |_| drag_w);
    }
}

fn reference<T: RealField + Copy>() -> Velocities<T> {
    Velocities {
        linear: c(REFERENCE.0),
        angular: c(REFERENCE.1),
    }
}

fn config<T: RealField + Copy>(slew: Option<f64>) -> VelocityConfig<T> {
    let mut config = VelocityConfig::<T>::paper_experiment();
    config.conditioning = ConditioningConfig {
        track_slew_rate: slew.map(c),
        ..Default::default()
    };
    config
}

/// Which channels a fault hits.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hit {
    Linear,
    Angular,
    Both,
}

/// The ways a sensor lies: `(k, true value) → measurement`, `k` counting
/// from the fault's start.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lie {
    Nan,
    /// stuck at a value no robot reaches
    Stuck,
    /// a gyro in deg/s (for the linear channel: an encoder in cm/s)
    Unit,
    /// garbage every other sample
    Alternating,
}

impl Lie {
    fn apply(self, k: usize, y: f64, angular: bool) -> f64 {
        match self {
            Lie::Nan => f64::NAN,
            Lie::Stuck => 1e4,
            Lie::Unit if angular => y.to_degrees(),
            Lie::Unit => 100.0 * y,
            Lie::Alternating if k.is_multiple_of(2) => -3e3,
            Lie::Alternating => y,
        }
    }
}

/// Settles the robot at the reference, then lets `lie` corrupt the `hit`
/// channels for `seconds`; the outputs from the fault's start on.
fn lied_to<T: RealField + Copy>(
    slew: Option<f64>,
    lie: Lie,
    hit: Hit,
    seconds: f64,
) -> (Vec<ControllerOutput<T>>, Vec<(f64, f64)>) {
    let config = config::<T>(slew);
    let period = f(config.period);
    let mut controller = VelocityController::new(&config).unwrap();
    let mut robot = Robot::<T>::new();
    for _ in 0..1000 {
        let (v, w) = robot.truth();
        let m = Velocities {
            linear: c(v),
            angular: c(w),
        };
        let out = controller.step(reference(), m);
        robot.apply(&out, period);
    }
    let (v, w) = robot.truth();
    assert!((v - REFERENCE.0).abs() < 0.05 && (w - REFERENCE.1).abs() < 0.05);
    let (mut outs, mut truth) = (Vec::new(), Vec::new());
    for k in 0..(seconds / period) as usize {
        let (v, w) = robot.truth();
        let linear = if hit != Hit::Angular {
            lie.apply(k, v, false)
        } else {
            v
        };
        let angular = if hit != Hit::Linear {
            lie.apply(k, w, true)
        } else {
            w
        };
        let m = Velocities {
            linear: c(linear),
            angular: c(angular),
        };
        let out = controller.step(reference(), m);
        robot.apply(&out, period);
        outs.push(out);
        truth.push(robot.truth());
    }
    (outs, truth)
}

/// Every persistent lie on every channel set stops the robot within the
/// fault timeout plus the ramp: the lying channel's input is zero from then
/// on for as long as it lies (never a held torque), the healthy channel
/// brakes, and the robot comes to rest.
fn persistent_faults_end_in_a_safe_stop<T: RealField + Copy>() {
    let period: f64 = 0.01;
    let timeout = (0.25 / period) as usize;
    for slew in [None, Some(25.0)] {
        // the paper's motor limit is 1.25 N·m: a 25 N·m/s slew needs 0.05 s
        let ramp = slew.map_or(0, |s: f64| (1.25 / s / period).ceil() as usize);
        for lie in [Lie::Nan, Lie::Stuck, Lie::Unit, Lie::Alternating] {
            for hit in [Hit::Linear, Hit::Angular, Hit::Both] {
                let (outs, truth) = lied_to::<T>(slew, lie, hit, 5.0);
                let case = format!("{lie:?} on {hit:?}, slew {slew:?}");
                // the first stop comes at the timeout, not later
                let first = outs.iter().position(|o| o.safe_stop());
                let first = first.unwrap_or_else(|| panic!("{case}: never stopped"));
                assert!(first < timeout, "{case}: stopped at sample {first}");
                // a lie that lasts keeps the robot stopped, or stops it
                // again within a timeout of each restart: over the run the
                // lying channel's input is zero within timeout + ramp of
                // every stop's start
                let zero = |o: &ControllerOutput<T>, linear: bool| {
                    if linear {
                        f(o.tracks.force) == 0.0
                    } else {
                        f(o.tracks.torque).abs() < 1e-5
                    }
                };
                for (k, o) in outs.iter().enumerate().skip(first + ramp) {
                    let window = &outs[k - ramp..=k];
                    if window.iter().all(|o| o.conditioning.linear_stopped) {
                        assert!(zero(o, true), "{case}: sample {k} pushes: {:?}", o.tracks);
                    }
                    if window.iter().all(|o| o.conditioning.angular_stopped) {
                        assert!(zero(o, false), "{case}: sample {k} turns: {:?}", o.tracks);
                    }
                    // the lying channel stops, never the healthy one
                    assert!(hit != Hit::Angular || !o.conditioning.linear_stopped);
                    assert!(hit != Hit::Linear || !o.conditioning.angular_stopped);
                }
                // stopped for most of the run; for the lies that never look
                // clean, the lying channel at rest at its end, and the
                // healthy one braked towards it (on the paper's gains,
                // whose integral mode is slow, to about a tenth of its
                // speed in 5 s)
                let stopped = outs.iter().filter(|o| o.safe_stop()).count();
                assert!(
                    stopped * 2 > outs.len(),
                    "{case}: stopped {stopped} samples"
                );
                let (v, w) = *truth.last().unwrap();
                {
                    let (lv, lw) = match hit {
                        Hit::Linear => (0.02, 0.1),
                        Hit::Angular => (0.1, 0.02),
                        Hit::Both => (0.02, 0.02),
                    };
                    assert!(v.abs() < lv && w.abs() < lw, "{case}: ({v}, {w})");
                }
                // A lie that never looks plausible never drives the robot:
                // no speed beyond the reference's. A sensor in the wrong
                // unit reads plausibly now and then (at rest, or once the
                // window has grown to the reading), and the controller acts
                // on it until the stop: the speed then moves by at most
                // the full input over one timeout (τ̄max/J = 121 rad/s²,
                // F_max/m = 10.8 m/s², for 0.25 s), and the stop latches
                // at the second one.
                let fastest = |ch: fn(&(f64, f64)) -> f64| {
                    truth.iter().map(ch).fold(0.0_f64, |m, x| m.max(x.abs()))
                };
                let (v_max, w_max) = (fastest(|t| t.0), fastest(|t| t.1));
                let (v_bound, w_bound, stops) = if lie == Lie::Unit {
                    (0.5 + 0.25 * 10.83, 0.5 + 0.25 * 120.85, 2)
                } else {
                    (1.0, 1.0, 1)
                };
                assert!(
                    v_max < v_bound && w_max < w_bound,
                    "{case}: reached ({v_max}, {w_max})"
                );
                let starts = outs
                    .windows(2)
                    .filter(|p| p[1].safe_stop() && !p[0].safe_stop())
                    .count();
                assert!(starts <= stops, "{case}: {starts} stops");
                assert!(outs.last().unwrap().safe_stop(), "{case}: resumed");
            }
        }
    }
}

#[test]
fn persistent_faults_end_in_a_safe_stop_f64() {
    persistent_faults_end_in_a_safe_stop::<f64>();
}

#[test]
fn persistent_faults_end_in_a_safe_stop_f32() {
    persistent_faults_end_in_a_safe_stop::<f32>();
}

/// A fault that ends: after a safe stop, a timeout of clean samples brings
/// the controller back, without a jump of the track torques, and it tracks
/// its reference again.
#[test]
fn clean_data_resumes_bumplessly() {
    let config = config::<f64>(None);
    let mut controller = VelocityController::new(&config).unwrap();
    let mut robot = Robot::<f64>::new();
    let mut last = (0.0, 0.0);
    let mut resumed = None;
    for k in 0..1500 {
        let (v, w) = robot.truth();
        // the gyro is dead from 3 s to 4 s
        let w = if (300..400).contains(&k) { f64::NAN } else { w };
        let out = controller.step(
            reference(),
            Velocities {
                linear: v,
                angular: w,
            },
        );
        if k > 400 && !out.safe_stop() && resumed.is_none() {
            resumed = Some(k);
            // the first sample after the stop asks for about what acted
            let jump = (out.tracks.left - last.0)
                .abs()
                .max((out.tracks.right - last.1).abs());
            assert!(jump < 0.2, "torque jump {jump} N·m at resumption");
        }
        last = (out.tracks.left, out.tracks.right);
        robot.apply(&out, 0.01);
    }
    // clean again at 4 s (sample 400), resumed on the timeout's 25th clean
    // sample
    assert_eq!(resumed, Some(424));
    let (v, w) = robot.truth();
    assert!(
        (v - REFERENCE.0).abs() < 0.01 && (w - REFERENCE.1).abs() < 0.01,
        "({v}, {w})"
    );
}

/// The latch: one garbage first sample, then clean data. A controller
/// built at rest judges its first sample from zero: garbage beyond the
/// plausible step is refused, garbage within it is believed for that one
/// sample, and clean data is followed again from the third sample on. The
/// run then tracks its reference, never driven away.
fn garbage_first_sample<T: RealField + Copy>(garbage: f64, angular: bool) -> Result<(), String> {
    let config = config::<T>(None);
    let period = f(config.period);
    let mut controller = VelocityController::new(&config).unwrap();
    let mut robot = Robot::<T>::new();
    let followed_by = 2;
    for k in 0..1500 {
        let (mut v, mut w) = robot.truth();
        if k == 0 {
            if angular {
                w = garbage;
            } else {
                v = garbage;
            }
        }
        let out = controller.step(
            reference(),
            Velocities {
                linear: c(v),
                angular: c(w),
            },
        );
        robot.apply(&out, period);
        if k >= followed_by && (out.faulted() || out.safe_stop()) {
            return Err(format!(
                "sample {k} still refused: {:?}",
                out.angular.faults
            ));
        }
        let (v, w) = robot.truth();
        if v.abs() > 2.0 || w.abs() > 2.0 {
            return Err(format!("driven away at sample {k}: ({v}, {w})"));
        }
    }
    let (v, w) = robot.truth();
    if (v - REFERENCE.0).abs() > 0.01 || (w - REFERENCE.1).abs() > 0.01 {
        return Err(format!("not back at the reference: ({v}, {w})"));
    }
    Ok(())
}

#[test]
fn the_latch_cases() {
    for garbage in [1e300, 1e6, -1e6, 241.0, 50.0, -3.0] {
        for angular in [true, false] {
            // f32 cannot carry 1e300: it arrives as infinity, a NaN-like fault
            garbage_first_sample::<f64>(garbage, angular).unwrap();
            garbage_first_sample::<f32>(garbage, angular).unwrap();
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Finite garbage of every size and sign on the first sample, on
    /// either channel.
    #[test]
    fn garbage_of_every_size_on_the_first_sample(
        exponent in -3.0..300.0_f64,
        negative in any::<bool>(),
        angular in any::<bool>(),
    ) {
        let garbage = if negative { -1.0 } else { 1.0 } * 10f64.powf(exponent);
        prop_assert_eq!(garbage_first_sample::<f64>(garbage, angular), Ok(()));
        prop_assert_eq!(garbage_first_sample::<f32>(garbage, angular), Ok(()));
    }
}

/// Without a fault timeout the old behaviour stays available, and is what
/// the timeout exists to prevent: the held torque drives the robot on.
#[test]
fn without_a_fault_timeout_the_torque_is_held() {
    let mut config = config::<f64>(None);
    config.conditioning.fault_timeout = None;
    let mut controller = VelocityController::new(&config).unwrap();
    let mut robot = Robot::<f64>::new();
    for _ in 0..300 {
        let (v, w) = robot.truth();
        let out = controller.step(
            reference(),
            Velocities {
                linear: v,
                angular: w,
            },
        );
        robot.apply(&out, 0.01);
    }
    let lost = Velocities {
        linear: f64::NAN,
        angular: f64::NAN,
    };
    let held = controller.step(reference(), lost);
    for _ in 0..500 {
        let out = controller.step(reference(), lost);
        assert!(!out.safe_stop());
        assert_eq!(out.tracks, held.tracks);
    }
}
