//! A byte-derived configuration (the paper's presets or the example robot,
//! f32 or f64, ADRC or PI, with mutated gains, limits, discretization,
//! policy and conditioning), then a byte-derived sequence of `step`,
//! `command`, `update`, closed-loop stretches and occasional resets, every
//! call checked against the promises.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| adrc_fuzz::fuzz_controller(data, 16));
