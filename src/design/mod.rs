//! Design-time tools built on the certificates: identification of a
//! channel's inertia and disturbance from a logged run ([`identify`]), the
//! certified tuner ([`tune`]), what its tunings guarantee in words
//! ([`report`]), and sensor noise as a datasheet gives it ([`noise`]).

pub(crate) mod identify;
pub(crate) mod noise;
pub(crate) mod report;
pub(crate) mod tune;
