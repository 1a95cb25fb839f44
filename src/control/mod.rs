//! The runtime: everything [`VelocityController::step`] touches, and nothing
//! else. `no_std`, allocation-free, and free of the certificate engine: a
//! firmware build links only this layer (with `error` and `math` below it).
//!
//! - [`eso`]: the extended state observer of one channel (eqs. 16-17);
//! - [`pi`]: the PI law, also the paper's baseline controller;
//! - [`adrc`]: one ADRC channel, the observer and the PI law composed, and
//!   [`actuator`], the delay and lag its observer can be told of;
//! - [`channel`]: what one scalar velocity loop looks like to the composed
//!   controller, and the plausibility checks on its measurement;
//! - [`mixer`]: channel inputs to track torques and back (eqs. 10-11);
//! - [`conditioning`]: the reference shaping and the command timeout;
//! - [`kalman`]: an optional velocity estimator for noisy encoders;
//! - [`watchdog`]: the command and fault timeouts;
//! - [`velocity`]: the two channels, the mixer, the conditioning and the
//!   watchdog composed.

pub(crate) mod actuator;
pub(crate) mod adrc;
pub(crate) mod channel;
pub(crate) mod conditioning;
pub(crate) mod eso;
pub(crate) mod kalman;
pub(crate) mod mixer;
pub(crate) mod pi;
pub(crate) mod velocity;
pub(crate) mod watchdog;
