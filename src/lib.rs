// The README links the guides by reference. These definitions come
// first, and the first definition of a label wins, so rustdoc links the
// rendered guides; the README read on its own has only its own, the
// guides' sources.
#![doc = "[guide-identification]: crate::guide::method#identification"]
#![doc = "[guide-configuration]: crate::guide::configuration"]
#![doc = "[guide-certificates]: crate::guide::certificates"]
#![doc = "[guide-validation]: crate::guide::validation"]
#![doc = "[guide-method]: crate::guide::method"]
#![doc = "[guide-reproduction]: crate::guide::reproduction"]
#![doc = ""]
#![doc = include_str!("../README.md")]
#![no_std]

// the simulator and the proptest helpers are std-only; the controller never is
#[cfg(any(feature = "sim", feature = "proptest"))]
extern crate std;

// Layers, each importing only those listed before it (`tests/layers.rs`
// holds the tree to it): `math` and `error` at the bottom; the runtime
// (`control`) and the models (`model`) beside each other; the certificates
// (`certify`) over both; the design tools (`design`) over the certificates;
// the simulator and the proptest helpers on top.
mod error;
mod math;

mod control;
mod model;

mod certify;

mod design;

/// Long-form documentation, rendered with the API: the configuration, the
/// method, the certificates, the validation and the paper's results
/// reproduced. The sources are the markdown files in `docs/`.
pub mod guide {
    #[doc = include_str!("../docs/configuration.md")]
    pub mod configuration {}
    #[doc = include_str!("../docs/method.md")]
    pub mod method {}
    #[doc = include_str!("../docs/certificates.md")]
    pub mod certificates {}
    #[doc = include_str!("../docs/validation.md")]
    pub mod validation {}
    #[doc = include_str!("../docs/reproduction.md")]
    pub mod reproduction {}
}

#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "proptest")]
pub mod strategies;

/// The linear-algebra crate of the public API (`Matrix4`, `Vector4`,
/// `Complex`, `RealField`), re-exported so that a user need not depend on
/// the same nalgebra version.
pub use nalgebra;

pub use certify::{
    spectrum, ActuatedLoop, Bounds, ClosedLoop, Compatibility, DelayMargin, DiskMargin,
    DisturbanceClass, GainMargin, InertiaMargin, InertiaMargins, InertiaRange, Load, Margins,
    NoiseGains, PhaseMargin, Quantity, SampledLoop, SaturationQuery, Spectrum, Stochastic,
    TrackCompatibility, VelocityMargins,
};
pub use control::actuator::{Actuator, MAX_DELAY};
pub use control::adrc::{Adrc, AdrcConfig};
pub use control::channel::{Channel, ChannelConfig, ChannelOutput, Faults, Plausibility};
pub use control::conditioning::{Conditioned, ConditioningConfig, ReferenceLimits};
pub use control::eso::{Discretization, Eso, EsoConfig, ObserverGains};
pub use control::kalman::{KalmanConfig, VelocityKalman};
pub use control::mixer::{MixOutput, MixerConfig, SaturationPolicy, TrackMixer};
pub use control::pi::{Pi, PiConfig, PiGains};
pub use control::velocity::{
    ControllerOutput, DriverReport, Velocities, VelocityConfig, VelocityController,
};
pub use design::identify::{DisturbanceModel, Identified, Identifier};
pub use design::noise::Noise;
pub use design::report::TuningReport;
pub use design::tune::{
    Bandwidths, ChannelRequest, Goal, MarginRequirements, Tuning, TuningRequest,
};
pub use error::{ChannelBudget, Constraint, Error, ErrorKind, MotorBudget};
pub use model::disturbance::{
    Constant, Disturbance, FrictionJumps, Profile, PulseTrain, Ramp, Sine, Step, Sum,
};
pub use model::plant::{Advance, PlantConfig, SaturatedScalarPlant};
