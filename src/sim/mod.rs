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
//!
//! The paper's protocols are library code, so they run on any robot and
//! any list of controllers: [`LabProtocol`] is Section 5.1 (the lab robot
//! on three grounds, Tables 2-4) and [`SkidProtocol`] Section 4.2 (a skid
//! drive with a path planner, Table 1). The controllers compared are data,
//! a list of named configurations ([`Candidate`], [`SkidCandidate`]);
//! the results give the tables' cells.
//!
//! ```no_run
//! use adrc::sim::{Candidate, LabCase, LabProtocol, Metric};
//! use adrc::{PiConfig, VelocityConfig};
//!
//! let mut protocol = LabProtocol::paper();
//! protocol.vehicle.mass = 9.0; // your robot
//! let mut mine = VelocityConfig::<f64>::paper_experiment();
//! mine.linear.inertia = 9.0;
//! let candidates = [
//!     Candidate::new("PI", VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline()),
//!     Candidate::new("ADRC, m = 9 kg", mine),
//! ];
//! let results = protocol.run_all(&candidates, &LabCase::ALL, &[1, 2, 3], 2)?;
//! for (i, name) in results.names.iter().enumerate() {
//!     println!("{name}: PMAE {:.3} m", results.average(i).get(Metric::Pmae));
//! }
//! # Ok::<(), adrc::Error>(())
//! ```

mod actuators;
mod controllers;
mod ground;
mod lab;
mod log;
mod metrics;
mod path;
mod random;
mod skid;
mod slip;
mod tuning;
mod vehicle;

pub use actuators::Actuators;
pub use controllers::{Candidate, Controller, ControllerConfig};
pub use ground::{Ground, ObstacleGround, Patch, Side, SplitGround, UniformGround};
pub use lab::{LabCase, LabProtocol, LabResults, LabRun};
pub use log::RunLog;
pub use metrics::{mean_error, pmae, rms, Metric, Metrics};
pub use path::{rounded_l, PurePursuit, ReferenceSchedule};
pub use random::Rng;
pub use skid::{
    section4_2_adrc, section4_2_pi, SkidCandidate, SkidCase, SkidProtocol, SkidResults, SkidRun,
};
pub use slip::SlipEkf;
pub use tuning::{lab_loads, request, skid_loads, Identification, IdentificationProtocol};
pub use vehicle::{Reading, Sensors, TrackedVehicle, VehicleParams, VehicleState};

use std::vec::Vec;

/// `run` on every job on at most `threads` threads; the results in the
/// jobs' order. Each thread takes the next job not yet taken, so a slow
/// job (a run on a costly ground, or one that goes to its horizon) does
/// not leave the other threads idle behind a fixed share; every job is
/// run alone from its own inputs, so which thread ran it changes nothing.
/// A panic in a job is resumed on the caller's thread.
fn parallel<J: Sync, R: Send>(jobs: &[J], threads: usize, run: impl Fn(&J) -> R + Sync) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = threads.clamp(1, jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let worker = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(job) = jobs.get(i) else {
                return done;
            };
            done.push((i, run(job)));
        }
    };
    let mut results: Vec<(usize, R)> = if threads == 1 {
        worker()
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads).map(|_| scope.spawn(worker)).collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    };
    results.sort_unstable_by_key(|r| r.0);
    results.into_iter().map(|r| r.1).collect()
}
