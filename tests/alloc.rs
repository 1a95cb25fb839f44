//! `VelocityController::step` and `report_applied` never allocate.
//!
//! The crate forbids `unsafe_code`, and `[lints.rust]` applies to the tests
//! too, so this file cannot implement `GlobalAlloc` itself; `stats_alloc`
//! provides the counting allocator. It is the global allocator of this test
//! binary only, and this file holds a single test, so no other thread
//! allocates while the region is open.

use std::alloc::System;
use std::hint::black_box;

use adrc::{Discretization, PiConfig, Velocities, VelocityConfig, VelocityController};
use nalgebra::RealField;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// ─── the one line that follows the config rework on main ───────────────
fn set_discretization<T: RealField + Copy>(
    config: &mut VelocityConfig<T>,
    discretization: Discretization,
) {
    config.angular.discretization = discretization;
    config.linear.discretization = discretization;
}

/// References and measurements that saturate the loops and include faults.
fn input<T: RealField + Copy>(k: u32) -> (Velocities<T>, Velocities<T>) {
    let s: T = nalgebra::convert(f64::from(k % 97) / 97.0 - 0.5);
    let big: T = nalgebra::convert(if k % 50 < 25 { 3.0 } else { -3.0 });
    let nan: T = nalgebra::convert(f64::NAN);
    let inf: T = nalgebra::convert(f64::INFINITY);
    let measurement = match k % 31 {
        7 => nan,
        13 => inf,
        _ => s,
    };
    (
        Velocities {
            linear: big,
            angular: if k % 37 == 5 { nan } else { -big },
        },
        Velocities {
            linear: measurement,
            angular: s,
        },
    )
}

/// Allocations during `steps` steps of `controller` (built outside).
fn allocations_in_steps<T: RealField + Copy, L: adrc::Channel<T>>(
    mut controller: VelocityController<T, L>,
) -> usize {
    let region = Region::new(GLOBAL);
    for k in 0..2_000 {
        let (r, y) = input::<T>(k);
        let out = controller.step(black_box(r), black_box(y));
        // and neither does a driver's report, taken or refused
        let derated: T = nalgebra::convert(if k % 7 == 0 { f64::NAN } else { 0.8 });
        black_box(controller.report_applied(out.tracks.left * derated, out.tracks.right));
    }
    let change = region.change();
    change.allocations + change.reallocations + change.deallocations
}

fn adrc<T: RealField + Copy>(d: Discretization) -> VelocityController<T> {
    let mut config = VelocityConfig::<T>::paper_experiment();
    set_discretization(&mut config, d);
    VelocityController::new(&config).unwrap()
}

fn pi<T: RealField + Copy>() -> VelocityController<T, adrc::Pi<T>> {
    VelocityController::new(&VelocityConfig::<T, PiConfig<T>>::paper_pi_baseline()).unwrap()
}

#[test]
fn step_never_allocates() {
    // the counter works: an allocation inside a region is seen
    let region = Region::new(GLOBAL);
    black_box(Vec::<u8>::with_capacity(black_box(16)));
    assert!(region.change().allocations >= 1);

    for d in [Discretization::ZeroOrderHold, Discretization::ForwardEuler] {
        assert_eq!(allocations_in_steps(adrc::<f64>(d)), 0, "ADRC f64 {d:?}");
        assert_eq!(allocations_in_steps(adrc::<f32>(d)), 0, "ADRC f32 {d:?}");
    }
    assert_eq!(allocations_in_steps(pi::<f64>()), 0, "PI f64");
    assert_eq!(allocations_in_steps(pi::<f32>()), 0, "PI f32");
}
