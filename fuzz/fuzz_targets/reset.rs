//! Like `step`, but about a third of the calls are resets with arbitrary
//! measurements and track torques (hostile, within, at and an ulp beyond
//! τ_max), half of them followed by a bumpless check.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| adrc_fuzz::fuzz_controller(data, 96));
