//! With the `defmt` feature, every output a firmware logs and the error it
//! may get at construction implement `defmt::Format`, in f32 and f64.
//!
//! The check is the bound itself: this file does not compile (and
//! `cargo test --all-features` fails) if one of them lacks the impl.
//! Formatting needs a global logger, which only a firmware links:
//! `examples/firmware` logs a `ControllerOutput` and its faults through
//! `defmt-rtt` on a Cortex-M4F, and CI builds and links it.
#![cfg(feature = "defmt")]

use adrc::{
    ChannelBudget, ChannelOutput, Conditioned, Constraint, ControllerOutput, DriverReport, Error,
    ErrorKind, Faults, MixOutput, MotorBudget, Velocities,
};

fn loggable<T: defmt::Format>() {}

const _: fn() = || {
    loggable::<ControllerOutput<f32>>();
    loggable::<ControllerOutput<f64>>();
    loggable::<ChannelOutput<f32>>();
    loggable::<ChannelOutput<f64>>();
    loggable::<MixOutput<f32>>();
    loggable::<MixOutput<f64>>();
    loggable::<Velocities<f32>>();
    loggable::<Velocities<f64>>();
    loggable::<DriverReport<f32>>();
    loggable::<DriverReport<f64>>();
    loggable::<Faults>();
    loggable::<Conditioned>();
    loggable::<Error>();
    loggable::<ErrorKind>();
    loggable::<Constraint>();
    loggable::<MotorBudget>();
    loggable::<ChannelBudget>();
    // a result that carries either
    loggable::<Result<ControllerOutput<f32>, Error>>();
};
