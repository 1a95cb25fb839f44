//! The controllers a protocol compares, as data: each is a name and a
//! velocity-controller configuration of either kind.

use std::boxed::Box;
use std::string::String;

use crate::{
    Adrc, AdrcConfig, ControllerOutput, Error, Pi, PiConfig, Velocities, VelocityConfig,
    VelocityController,
};

/// The configuration of one velocity controller under test: the paper's
/// ADRC (eqs. 17-21) or the PI baseline, both with the crate's mixer
/// (eqs. 9-12). Everything the protocol needs to know about a controller,
/// including its sample period, is in the configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerConfig {
    /// ADRC channels.
    Adrc(VelocityConfig<f64, AdrcConfig<f64>>),
    /// PI channels.
    Pi(VelocityConfig<f64, PiConfig<f64>>),
}

impl ControllerConfig {
    /// Sample period `T` (s) of the configuration.
    #[must_use]
    pub fn period(&self) -> f64 {
        match self {
            Self::Adrc(c) => c.period,
            Self::Pi(c) => c.period,
        }
    }
}

impl From<VelocityConfig<f64, AdrcConfig<f64>>> for ControllerConfig {
    fn from(config: VelocityConfig<f64, AdrcConfig<f64>>) -> Self {
        Self::Adrc(config)
    }
}

impl From<VelocityConfig<f64, PiConfig<f64>>> for ControllerConfig {
    fn from(config: VelocityConfig<f64, PiConfig<f64>>) -> Self {
        Self::Pi(config)
    }
}

/// A running controller built from a [`ControllerConfig`].
#[derive(Debug, Clone)]
pub enum Controller {
    /// ADRC channels.
    Adrc(Box<VelocityController<f64, Adrc<f64>>>),
    /// PI channels.
    Pi(Box<VelocityController<f64, Pi<f64>>>),
}

impl Controller {
    /// Validates and builds the configuration.
    ///
    /// # Errors
    /// What [`VelocityController::new`] refuses.
    pub fn new(config: &ControllerConfig) -> Result<Self, Error> {
        Ok(match config {
            ControllerConfig::Adrc(c) => Self::Adrc(Box::new(VelocityController::new(c)?)),
            ControllerConfig::Pi(c) => Self::Pi(Box::new(VelocityController::new(c)?)),
        })
    }

    /// One sample: [`VelocityController::step`] of the controller inside.
    pub fn step(
        &mut self,
        reference: Velocities<f64>,
        measurement: Velocities<f64>,
    ) -> ControllerOutput<f64> {
        match self {
            Self::Adrc(c) => c.step(reference, measurement),
            Self::Pi(c) => c.step(reference, measurement),
        }
    }

    /// Sample period `T` (s).
    #[must_use]
    pub fn period(&self) -> f64 {
        match self {
            Self::Adrc(c) => c.period(),
            Self::Pi(c) => c.period(),
        }
    }
}

/// One row of a protocol's table: a name and the controller it stands for.
///
/// A comparison is a list of candidates; adding a row is adding an entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Row label in the tables and figures.
    pub name: String,
    /// The controller.
    pub controller: ControllerConfig,
}

impl Candidate {
    /// A candidate from a name and either kind of configuration.
    #[must_use]
    pub fn new(name: impl Into<String>, controller: impl Into<ControllerConfig>) -> Self {
        Self {
            name: name.into(),
            controller: controller.into(),
        }
    }
}
