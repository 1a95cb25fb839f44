#![doc = include_str!("../README.md")]
#![no_std]

mod adrc;
mod analysis;
mod channel;
mod error;
mod eso;
mod math;
mod mixer;
mod modal;
mod pi;
mod plant;
mod velocity;

pub use crate::adrc::{Adrc, AdrcConfig};
pub use analysis::{
    spectrum, Bounds, ClosedLoop, Compatibility, DisturbanceClass, Quantity, SampledLoop,
    SaturationQuery, Spectrum,
};
pub use channel::{Channel, ChannelConfig, ChannelOutput, Faults};
pub use error::{Error, ErrorKind};
pub use eso::{Discretization, Eso, EsoConfig, ObserverGains};
pub use mixer::{MixOutput, MixerConfig, SaturationPolicy, TrackMixer};
pub use pi::{Pi, PiConfig, PiGains};
pub use plant::{Advance, PlantConfig, SaturatedScalarPlant};
pub use velocity::{ControllerOutput, Velocities, VelocityConfig, VelocityController};
