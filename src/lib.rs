#![doc = include_str!("../README.md")]
#![no_std]

// the simulator and the proptest helpers are std-only; the controller never is
#[cfg(any(feature = "sim", feature = "proptest"))]
extern crate std;

mod adrc;
mod analysis;
mod channel;
mod conditioning;
mod disturbance;
mod error;
mod eso;
mod identify;
mod kalman;
mod math;
mod mixer;
mod modal;
mod pi;
mod plant;
#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "proptest")]
pub mod strategies;
mod tune;
mod velocity;

/// The linear-algebra crate of the public API (`Matrix4`, `Vector4`,
/// `Complex`, `RealField`), re-exported so that a user need not depend on
/// the same nalgebra version.
pub use nalgebra;

pub use crate::adrc::{Adrc, AdrcConfig};
pub use analysis::{
    spectrum, Bounds, ClosedLoop, Compatibility, DisturbanceClass, InertiaMargin, InertiaMargins,
    InertiaRange, Load, NoiseGains, Quantity, SampledLoop, SaturationQuery, Spectrum,
    TrackCompatibility,
};
pub use channel::{Channel, ChannelConfig, ChannelOutput, Faults, Plausibility};
pub use conditioning::{Conditioned, ConditioningConfig, ReferenceLimits};
pub use disturbance::{
    Constant, Disturbance, FrictionJumps, Profile, PulseTrain, Ramp, Sine, Step, Sum,
};
pub use error::{Error, ErrorKind};
pub use eso::{Discretization, Eso, EsoConfig, ObserverGains};
pub use identify::{DisturbanceModel, Identified, Identifier};
pub use kalman::{KalmanConfig, VelocityKalman};
pub use mixer::{MixOutput, MixerConfig, SaturationPolicy, TrackMixer};
pub use pi::{Pi, PiConfig, PiGains};
pub use plant::{Advance, PlantConfig, SaturatedScalarPlant};
pub use tune::{Bandwidths, ChannelRequest, Constraint, Goal, Tuning, TuningRequest};
pub use velocity::{ControllerOutput, Velocities, VelocityConfig, VelocityController};
