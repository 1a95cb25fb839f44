//! Design-time tools built on the certificates: identification of a
//! channel's inertia and disturbance from a logged run ([`identify`]) and
//! the certified tuner ([`tune`]).

pub(crate) mod identify;
pub(crate) mod tune;
