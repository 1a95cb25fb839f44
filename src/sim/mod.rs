//! A planar tracked-vehicle simulator for the paper's protocols (feature
//! `sim`, std).
//!
//! The vehicle ([`TrackedVehicle`]) has a rigid body in the plane, two
//! tracks driven by torque-limited motors, and track-ground traction that
//! depends on slip through the Janosi-Hanamoto shear law, as presented in
//! J. Y. Wong, *Theory of Ground Vehicles* (4th ed., Wiley, 2008), ch. 2
//! and 4: for a track of contact length `L` on ground of shear deformation
//! modulus `K`, uniform pressure and slip `s`,
//! `F = μN·[1 − (K/(sL))(1 − e^{−sL/K})]`, smooth in `s` and saturating at
//! `μN`. Turning is resisted by the lateral skid moment of a uniformly
//! loaded track pair, `μ_lat·N·L/4` (Wong, ch. 7), rolling by a resistance
//! coefficient, and the mass may change with time (loading).
//!
//! [`Ground`] maps give the friction under each track and extra resistance
//! from obstacles; [`Sensors`] model the gyro, encoders and accelerometer
//! with the noise levels of Section 5, and the linear velocity comes from the
//! crate's [`VelocityKalman`](crate::VelocityKalman). Everything is
//! integrated with classic Runge-Kutta at a step much finer than the
//! controller period; the controllers' outputs are held between samples
//! (eq. 27).

mod ground;
mod metrics;
mod path;
mod random;
mod vehicle;

pub use ground::{Ground, ObstacleGround, Patch, Side, SplitGround, UniformGround};
pub use metrics::{mean_error, pmae, rms, Metrics};
pub use path::{rounded_l, PurePursuit, ReferenceSchedule};
pub use random::Rng;
pub use vehicle::{Reading, Sensors, TrackedVehicle, VehicleParams, VehicleState};
