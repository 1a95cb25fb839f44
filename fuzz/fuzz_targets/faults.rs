//! Multi-sample faults in closed loop on a toy plant: a preset (mutated one
//! input in four) with a chosen fault timeout and track slew limit, then
//! segments of a dead, stuck, mis-scaled, alternating or bursting sensor, or
//! a non-finite command, on one or both channels for a chosen length, clean
//! stretches and resets; every promise of the harness on every sample, and
//! the watchdog's: nothing holds a torque beyond the timeout, a stopped
//! channel's share of the tracks reaches zero within the slew ramp, clean
//! data for a timeout resumes it unless it latched.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| adrc_fuzz::fuzz_faults(data));
