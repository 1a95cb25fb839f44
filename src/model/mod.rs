//! What the certificates assume of the robot: the plant of one channel
//! (eq. 1, [`plant`]) and the total disturbances acting on it
//! (Assumption 2.3, [`disturbance`]). Below the certificates, beside the
//! runtime: neither imports the other.

pub(crate) mod disturbance;
pub(crate) mod plant;
