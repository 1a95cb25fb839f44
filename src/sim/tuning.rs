//! Identification runs on the simulated robot, for a certified tuning made
//! the way a user would make one: from what the sensors saw, never from
//! the simulator's constants.
//!
//! Each channel is identified on its own run: gentle PI loops (built for a
//! guessed mass and yaw inertia, 3 rad/s on `v` and 5 rad/s on `ω`, slow
//! enough to keep the track forces below traction) follow references that
//! switch at random every 0.3 s between `mean ± step`, through the
//! simulated sensors ([`Sensors::paper`]). The linear channel drives
//! forward (`v = 0.6 ± 0.3` m/s), the angular one turns on the spot
//! (`ω = 1.5 ± 0.5` rad/s); [`Identifier`] fits each with a constant and
//! viscous disturbance. `tests/identify.rs` measures how these estimates
//! compare with the inertia the input accelerates (body plus tracks):
//! within 0.7 %, the linear one biased low by track slip by up to 0.5 %,
//! which its statistical interval does not cover.

use std::vec::Vec;

use crate::control::pi::{PiConfig, PiGains};
use crate::control::velocity::{Velocities, VelocityConfig, VelocityController};
use crate::design::identify::{DisturbanceModel, Identified, Identifier};
use crate::sim::{Rng, Sensors, TrackedVehicle, UniformGround, VehicleParams, VehicleState};
use crate::{
    ChannelRequest, Discretization, DisturbanceClass, Error, Goal, InertiaRange, Load,
    TuningRequest,
};

/// The identification protocol (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentificationProtocol {
    /// The simulated robot.
    pub vehicle: VehicleParams,
    /// Friction coefficient of the floor.
    pub floor: f64,
    /// Controller period (s).
    pub period: f64,
    /// The mass (kg) and yaw inertia (kg·m²) the identification loops are
    /// built for: a guess, from a datasheet or a scale.
    pub guess: (f64, f64),
    /// Length of each run (s).
    pub duration: f64,
    /// Integration steps per period.
    pub substeps: u32,
}

/// What an identification run found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Identification {
    /// The linear channel: mass (kg) and drag.
    pub linear: Identified<f64>,
    /// The angular channel: yaw inertia (kg·m²) and turning resistance.
    pub angular: Identified<f64>,
}

impl IdentificationProtocol {
    /// The lab robot of Section 5.1 on its floor (friction 0.6) at 100 Hz,
    /// the loops built for the paper's 7.7 kg and 0.2 kg·m², 30 s per run.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            vehicle: VehicleParams::paper_robot(),
            floor: 0.6,
            period: 0.01,
            guess: (7.7, 0.2),
            duration: 30.0,
            substeps: 100,
        }
    }

    /// The skid robot of Section 4.2 on its even ground (friction 0.7) at
    /// 50 Hz, the loops built for the paper's 150 kg and 10 kg·m², 30 s per
    /// run, 100 µs integration steps (those of [`SkidProtocol::paper`],
    /// where they are argued; halving them moves the identified mass by
    /// 5·10⁻⁷ of itself).
    ///
    /// [`SkidProtocol::paper`]: crate::sim::SkidProtocol::paper
    #[must_use]
    pub fn skid() -> Self {
        Self {
            vehicle: VehicleParams::skid_drive(),
            floor: 0.7,
            period: 0.02,
            guess: (150.0, 10.0),
            duration: 30.0,
            substeps: 200,
        }
    }

    /// Both runs, each channel fitted from its own.
    ///
    /// # Errors
    /// The identification loops' configuration, or data that do not
    /// identify a channel ([`ErrorKind::NotExcited`](crate::ErrorKind::NotExcited)).
    pub fn run(&self, seed: u64) -> Result<Identification, Error> {
        let forward = self.log(seed, (0.6, 0.3), (0.0, 0.0))?;
        let turning = self.log(seed.wrapping_add(1), (0.0, 0.0), (1.5, 0.5))?;
        let fit = |data: &[(f64, f64)]| {
            let mut id = Identifier::new(self.period, DisturbanceModel::Viscous)?;
            for &(u, y) in data {
                id.push(u, y)?;
            }
            id.estimate()
        };
        Ok(Identification {
            linear: fit(&forward.0)?,
            angular: fit(&turning.1)?,
        })
    }

    /// One run of the identification loops with references switching
    /// between `v.0 ± v.1` (m/s) and `w.0 ± w.1` (rad/s), starting at the
    /// means: `(applied F, measured v)` and `(applied τ, measured ω)` per
    /// sample, what a user would log.
    ///
    /// # Errors
    /// The identification loops' configuration.
    #[allow(clippy::type_complexity)]
    pub fn log(
        &self,
        seed: u64,
        v: (f64, f64),
        w: (f64, f64),
    ) -> Result<(Vec<(f64, f64)>, Vec<(f64, f64)>), Error> {
        let channel = |inertia, omega_c| PiConfig {
            inertia,
            controller: PiGains::Bandwidth { omega_c },
            output_limit: None,
            plausibility: crate::Plausibility::default(),
        };
        let config = VelocityConfig {
            period: self.period,
            angular: channel(self.guess.1, 5.0),
            linear: channel(self.guess.0, 3.0),
            mixer: self.vehicle.mixer(),
            conditioning: crate::ConditioningConfig::default(),
        };
        let mut controller = VelocityController::new(&config)?;
        let half = self.vehicle.track_spacing / 2.0;
        let mut robot = TrackedVehicle::new(self.vehicle);
        robot.set_state(VehicleState {
            v: v.0,
            omega: w.0,
            tracks: [v.0 - w.0 * half, v.0 + w.0 * half],
            ..Default::default()
        });
        let mut sensors = Sensors::paper(self.period, seed);
        let mut rng = Rng::new(seed.wrapping_mul(7919) + 1);
        let ground = UniformGround {
            friction: self.floor,
        };
        let h = self.period / f64::from(self.substeps);
        let (mut sv, mut sw) = (1.0, 1.0);
        let steps = (self.duration / self.period).round() as usize;
        let hold = ((0.3 / self.period).round() as usize).max(1);
        let (mut linear, mut angular) = (Vec::new(), Vec::new());
        for k in 0..steps {
            if k % hold == 0 {
                sv = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                sw = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            }
            let reading = sensors.read(&robot);
            let out = controller.step(
                Velocities {
                    linear: v.0 + v.1 * sv,
                    angular: w.0 + w.1 * sw,
                },
                Velocities {
                    linear: reading.v,
                    angular: reading.omega,
                },
            );
            linear.push((out.linear.applied, reading.v));
            angular.push((out.angular.applied, reading.omega));
            for _ in 0..self.substeps {
                robot.step([out.tracks.left, out.tracks.right], h, &ground);
            }
        }
        Ok((linear, angular))
    }
}

impl Identification {
    /// The inertia ranges to certify over: each estimate's `k`-standard-
    /// error interval, widened by the relative `margin` on both sides for
    /// what the interval does not cover (a model bias such as track slip),
    /// and stretched above by `growth` (0.5 for a robot that may gain half
    /// its mass). Returns `(yaw inertia, mass)`: frozen (pieces of 4 %)
    /// without growth, varying (one piece) with it, since the mass then
    /// grows while the robot runs.
    ///
    /// # Errors
    /// Those of [`Identified::inertia_interval`].
    pub fn ranges(
        &self,
        k: f64,
        margin: f64,
        growth: f64,
    ) -> Result<(InertiaRange<f64>, InertiaRange<f64>), Error> {
        let range = |fit: &Identified<f64>| -> Result<InertiaRange<f64>, Error> {
            let (lo, hi) = fit.inertia_interval(k)?;
            let (lo, hi) = (lo * (1.0 - margin), hi * (1.0 + margin) * (1.0 + growth));
            Ok(if growth > 0.0 {
                InertiaRange::varying(lo, hi)
            } else {
                InertiaRange::frozen(lo, hi)
            })
        };
        Ok((range(&self.angular)?, range(&self.linear)?))
    }
}

/// A load of the rate-and-jumps class (jumps at least 0.5 s apart), with
/// no initial estimation error and the controller's own inertia.
fn load(rate: f64, jump: f64, bound: f64, initial_error: f64, noise: f64) -> Load<f64> {
    Load {
        class: DisturbanceClass::RateAndJumps {
            rate,
            jump,
            dwell: 0.5,
        },
        disturbance_bound: Some(bound),
        initial_error,
        initial_estimation_error: [0.0, 0.0],
        measurement_noise: noise,
        inertia: None,
    }
}

/// What the lab robot of Section 5.1 meets, as loads for the tuner: the
/// designer's assumptions, stated. The disturbances: turning resistance and
/// one-sided obstacles up to 2.5 N·m in jumps of at most 2 N·m, drag and
/// bumps up to 10 N in jumps of at most 8 N (the paper ADRC's disturbance
/// estimates in the protocol's runs peak at 1.9 N·m and 9.3 N), drifting
/// by at most 1 N·m/s and 2 N/s. The initial errors: the schedule's
/// reference steps (0.3 m/s, 0.628 rad/s). The noise: four times the
/// sensors' RMS (0.07 °/s gyro; about 5 mm/s on the filtered `v`). Returns
/// `(angular, linear)`.
#[must_use]
pub fn lab_loads() -> (Load<f64>, Load<f64>) {
    (
        load(1.0, 2.0, 2.5, 0.628, 4.0 * 0.07_f64.to_radians()),
        load(2.0, 8.0, 10.0, 0.3, 0.02),
    )
}

/// What the skid robot of Section 4.2 meets in each of the protocol's two
/// cases, from the paper ADRC's own disturbance estimates in those runs:
/// the largest `|d̂|`, its largest change over 0.5 s taken as the jump, and
/// its largest rate over 0.1 s. Case 1 (both sides 0.7): 111 N·m, 35 N·m,
/// 92 N·m/s of skid moment; 21 N, 3 N, 16 N/s of drag. Case 2 (one side
/// 0.08): 137 N·m, 40 N·m, 96 N·m/s; 354 N, 17 N, 46 N/s, the slipping side's
/// lost traction. The initial errors: the cruise speed (0.6 m/s) and
/// 0.5 rad/s; the noise: the protocol's ±0.03 on each velocity. Returns
/// `[(angular, linear); 2]`.
#[must_use]
pub fn skid_loads() -> [(Load<f64>, Load<f64>); 2] {
    [
        (
            load(92.0, 35.0, 111.0, 0.5, 0.03),
            load(16.0, 3.0, 21.0, 0.6, 0.03),
        ),
        (
            load(96.0, 40.0, 137.0, 0.5, 0.03),
            load(46.0, 17.0, 354.0, 0.6, 0.03),
        ),
    ]
}

/// The tuning request for a robot of `protocol`'s identification with the
/// given loads `(angular, linear)` and inertia ranges `(yaw, mass)`: at
/// its period, zero-order-hold observers, noise at most 10 % of the
/// motors, the smallest certified error among the tunings with the default
/// robustness margins ([`MarginRequirements`](crate::MarginRequirements)).
#[must_use]
pub fn request(
    protocol: &IdentificationProtocol,
    (yaw, mass): (InertiaRange<f64>, InertiaRange<f64>),
    (angular, linear): (Load<f64>, Load<f64>),
) -> TuningRequest<f64> {
    TuningRequest {
        period: protocol.period,
        discretization: Discretization::ZeroOrderHold,
        mixer: protocol.vehicle.mixer(),
        conditioning: crate::ConditioningConfig::default(),
        angular: ChannelRequest {
            inertia: yaw,
            load: angular,
        },
        linear: ChannelRequest {
            inertia: mass,
            load: linear,
        },
        noise_share: 0.1,
        goal: Goal::SmallestError,
        margins: crate::MarginRequirements::default(),
        actuator: Default::default(),
    }
}
