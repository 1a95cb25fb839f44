//! Section 4.2's protocol: a skid-steered robot follows an L path with a
//! pure-pursuit planner on noisy poses, its velocity loops on noisy
//! velocities, on even and one-sided slippery ground (Table 1).

use std::string::String;
use std::vec::Vec;

use super::actuators::{ActuatorState, Actuators};
use super::controllers::{Controller, ControllerConfig};
use super::ground::SplitGround;
use super::log::RunLog;
use super::path::{rounded_l, PurePursuit};
use super::random::Rng;
use super::slip::SlipEkf;
use super::vehicle::{TrackedVehicle, VehicleParams};
use crate::{
    AdrcConfig, Discretization, Error, ObserverGains, PiConfig, PiGains, Velocities, VelocityConfig,
};

/// One ground of the protocol: a friction coefficient under each side, and
/// the seed of the run's measurement noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkidCase {
    /// Friction coefficient under the left side.
    pub left: f64,
    /// Friction coefficient under the right side.
    pub right: f64,
    /// Seed of the pose and velocity noise.
    pub seed: u64,
}

impl SkidCase {
    /// The paper's two cases: 0.7 under both sides (case 1) and 0.7 left,
    /// 0.08 right (case 2), with seeds 7 and 8.
    #[must_use]
    pub fn paper() -> [SkidCase; 2] {
        [
            SkidCase {
                left: 0.7,
                right: 0.7,
                seed: 7,
            },
            SkidCase {
                left: 0.7,
                right: 0.08,
                seed: 8,
            },
        ]
    }

    /// The ground.
    #[must_use]
    pub fn ground(&self) -> SplitGround {
        SplitGround {
            left: self.left,
            right: self.right,
        }
    }
}

/// One row of the Section 4.2 table: a name, the velocity controller, and
/// whether the planner's commands go through the slip EKF of the paper's
/// reference 15 ([`SlipEkf`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SkidCandidate {
    /// Row label.
    pub name: String,
    /// The velocity controller.
    pub controller: ControllerConfig,
    /// Scale the planner's commands by the estimated slip.
    pub slip_compensation: bool,
}

impl SkidCandidate {
    /// A candidate from a name, either kind of configuration, and whether
    /// the slip EKF corrects the commands.
    #[must_use]
    pub fn new(
        name: impl Into<String>,
        controller: impl Into<ControllerConfig>,
        slip_compensation: bool,
    ) -> Self {
        Self {
            name: name.into(),
            controller: controller.into(),
            slip_compensation,
        }
    }
}

/// The PI baseline of Section 4.2 on [`VehicleParams::skid_drive`]: 50 Hz,
/// angular `kP = 100, kI = 3` with `J = 10 kg·m²`, linear `kP = 1000,
/// kI = 10` with `m = 150 kg`, bounded by the mixer's own limits (240 N·m
/// and 800 N, eqs. 13-14).
#[must_use]
pub fn section4_2_pi() -> VelocityConfig<f64, PiConfig<f64>> {
    let pi = |inertia: f64, kp: f64, ki: f64| PiConfig {
        inertia,
        controller: PiGains::Explicit { kp, ki },
        output_limit: None,
        plausibility: Default::default(),
    };
    VelocityConfig {
        period: 0.02,
        angular: pi(10.0, 100.0, 3.0),
        linear: pi(150.0, 1000.0, 10.0),
        mixer: VehicleParams::skid_drive().mixer(),
        conditioning: Default::default(),
    }
}

/// The paper's ADRC of Section 4.2: the PI gains of [`section4_2_pi`] on
/// both channels with observers `l = 60, η = 900` (the matrices `A3`,
/// `A6`), discretized by forward Euler as the paper does (eq. 27).
#[must_use]
pub fn section4_2_adrc() -> VelocityConfig<f64, AdrcConfig<f64>> {
    let adrc = |inertia: f64, kp: f64, ki: f64| AdrcConfig {
        inertia,
        controller: PiGains::Explicit { kp, ki },
        observer: ObserverGains::Explicit {
            l: 60.0,
            eta: 900.0,
        },
        discretization: Discretization::ForwardEuler,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    VelocityConfig {
        period: 0.02,
        angular: adrc(10.0, 100.0, 3.0),
        linear: adrc(150.0, 1000.0, 10.0),
        mixer: VehicleParams::skid_drive().mixer(),
        conditioning: Default::default(),
    }
}

/// Section 4.2's protocol: the planner ([`PurePursuit`]) runs every
/// `planner_period` on the true pose plus uniform noise, the velocity loop
/// every controller period on the true velocities plus uniform noise, and
/// the run ends when the planner reaches the end of the path or at
/// `horizon`. The score is the mean distance to the path (m): the planner
/// is not synchronised with a timed reference, so the paper's PMAE
/// (eq. 28) is taken against the nearest point of the path.
#[derive(Debug, Clone, PartialEq)]
pub struct SkidProtocol {
    /// The simulated robot.
    pub vehicle: VehicleParams,
    /// The path to follow (m).
    pub path: Vec<(f64, f64)>,
    /// Pure pursuit's lookahead distance (m).
    pub lookahead: f64,
    /// Pure pursuit's cruise speed (m/s).
    pub speed: f64,
    /// Period of the planner (s), a multiple of the controller's.
    pub planner_period: f64,
    /// Half-width of the uniform noise on each pose coordinate (m, rad).
    pub pose_noise: f64,
    /// Half-width of the uniform noise on each measured velocity (m/s,
    /// rad/s).
    pub velocity_noise: f64,
    /// Integration step (s); the controller's output is held over the
    /// steps of a period (eq. 27).
    pub step: f64,
    /// Longest run (s).
    pub horizon: f64,
    /// Transport delay and motor lag between the controller and the tracks;
    /// the paper's protocol has none ([`Actuators::default`]).
    pub actuators: Actuators,
}

impl SkidProtocol {
    /// The paper's protocol: [`VehicleParams::skid_drive`] on the
    /// rounded-corner L of 1.5 m straights and 1.5 m radius, 0.8 m
    /// lookahead at 0.6 m/s, planner at 10 Hz, pose noise ±0.05, velocity
    /// noise ±0.03, 100 µs integration steps, at most 60 s.
    ///
    /// The step is set by the stiffest motion, a track slipping against
    /// the ground below the slip speed: about 1.6·10⁴ s⁻¹ on this robot, so
    /// `hλ ≈ 1.6`, inside classic Runge-Kutta's stability bound of 2.8. At
    /// this step the table's distances are converged: halving it moves
    /// none of them by more than 1.2·10⁻⁵ m, well below the 10⁻⁴ m they
    /// are printed to.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            vehicle: VehicleParams::skid_drive(),
            path: rounded_l(1.5, 1.5),
            lookahead: 0.8,
            speed: 0.6,
            planner_period: 0.1,
            pose_noise: 0.05,
            velocity_noise: 0.03,
            step: 1e-4,
            horizon: 60.0,
            actuators: Actuators::default(),
        }
    }

    /// The paper's comparison in the order of Table 1: `"PI"`
    /// ([`section4_2_pi`]), `"ADRC (this paper)"` ([`section4_2_adrc`]) and
    /// `"slip EKF [15]"` (the PI loops behind the slip-compensated
    /// planner).
    #[must_use]
    pub fn paper_candidates() -> Vec<SkidCandidate> {
        std::vec![
            SkidCandidate::new("PI", section4_2_pi(), false),
            SkidCandidate::new("ADRC (this paper)", section4_2_adrc(), false),
            SkidCandidate::new("slip EKF [15]", section4_2_pi(), true),
        ]
    }

    /// One run: the mean distance to the path (m) and the log (`t`,
    /// `path`, `mass` and the disturbance estimates `d_hat` only).
    ///
    /// # Errors
    /// The configuration's, from [`Controller::new`].
    pub fn run(&self, candidate: &SkidCandidate, case: &SkidCase) -> Result<(f64, RunLog), Error> {
        let mut controller = Controller::new(&candidate.controller)?;
        let period = controller.period();
        let ground = case.ground();
        let mut follower = PurePursuit::new(self.path.clone(), self.lookahead, self.speed);
        let mut robot = TrackedVehicle::new(self.vehicle);
        let mut actuators = ActuatorState::new(self.actuators);
        let mut rng = Rng::new(case.seed);
        let mut ekf = SlipEkf::new((0.0, 0.0, 0.0));
        let substeps = (period / self.step).round() as usize;
        let every = ((self.planner_period / period).round() as usize).max(1);
        let (pn, vn) = (self.pose_noise, self.velocity_noise);
        let mut command = (0.0, 0.0);
        let mut log = RunLog::default();
        let mut distance = Vec::new();
        for k in 0..(self.horizon / period) as usize {
            let t = period * k as f64;
            let s = *robot.state();
            if k % every == 0 {
                let noisy = (
                    s.x + rng.range(-pn, pn),
                    s.y + rng.range(-pn, pn),
                    s.theta + rng.range(-pn, pn),
                );
                if candidate.slip_compensation {
                    ekf.correct(noisy);
                }
                match follower.command(noisy.0, noisy.1, noisy.2) {
                    None => break,
                    Some(c) => {
                        command = if candidate.slip_compensation {
                            ekf.compensate(c)
                        } else {
                            c
                        };
                    }
                }
            }
            if candidate.slip_compensation {
                ekf.predict(command.0, command.1, period);
            }
            let reference = Velocities {
                linear: command.0,
                angular: command.1,
            };
            let measured = Velocities {
                linear: s.v + rng.range(-vn, vn),
                angular: s.omega + rng.range(-vn, vn),
            };
            let out = controller.step(reference, measured);
            let tracks = out.tracks;
            log.t.push(t);
            log.d_hat
                .push((out.angular.disturbance, out.linear.disturbance));
            log.path.push((s.x, s.y));
            log.mass.push(robot.mass());
            distance.push(follower.distance(s.x, s.y));
            let command = actuators.command([tracks.left, tracks.right]);
            for _ in 0..substeps {
                robot.step(actuators.torques(command, self.step), self.step, &ground);
            }
        }
        Ok((
            distance.iter().sum::<f64>() / distance.len().max(1) as f64,
            log,
        ))
    }

    /// Every candidate on every case, split over `threads` threads (at
    /// least one); the results do not depend on the split.
    ///
    /// # Errors
    /// The first candidate whose configuration is refused; nothing is run
    /// then.
    pub fn run_all(
        &self,
        candidates: &[SkidCandidate],
        cases: &[SkidCase],
        threads: usize,
    ) -> Result<SkidResults, Error> {
        for c in candidates {
            Controller::new(&c.controller)?;
        }
        let jobs: Vec<(usize, usize)> = (0..cases.len())
            .flat_map(|case| (0..candidates.len()).map(move |i| (i, case)))
            .collect();
        let runs = super::parallel(&jobs, threads, |&(candidate, case)| {
            self.run(&candidates[candidate], &cases[case])
                .map(|(distance, log)| SkidRun {
                    candidate,
                    case,
                    distance,
                    log,
                })
        });
        Ok(SkidResults {
            names: candidates.iter().map(|c| c.name.clone()).collect(),
            cases: cases.to_vec(),
            runs: runs.into_iter().collect::<Result<_, _>>()?,
        })
    }
}

/// One run of [`SkidProtocol::run_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct SkidRun {
    /// Index of the candidate in the list run.
    pub candidate: usize,
    /// Index of the case in the list run.
    pub case: usize,
    /// Mean distance to the path (m).
    pub distance: f64,
    /// The run's samples (`t`, `path`, `mass`).
    pub log: RunLog,
}

/// The runs of [`SkidProtocol::run_all`] and the rows of Table 1.
#[derive(Debug, Clone, PartialEq)]
pub struct SkidResults {
    /// The candidates' names, in the order run.
    pub names: Vec<String>,
    /// The cases run.
    pub cases: Vec<SkidCase>,
    /// Every run, case by case, candidate by candidate.
    pub runs: Vec<SkidRun>,
}

impl SkidResults {
    /// The run of one candidate on one case (indices into the lists run).
    #[must_use]
    pub fn run(&self, candidate: usize, case: usize) -> Option<&SkidRun> {
        self.runs
            .iter()
            .find(|r| r.candidate == candidate && r.case == case)
    }

    /// A table cell: the mean distance to the path (m); NaN for a pair not
    /// run.
    #[must_use]
    pub fn distance(&self, candidate: usize, case: usize) -> f64 {
        self.run(candidate, case).map_or(f64::NAN, |r| r.distance)
    }

    /// The "Average" column: the mean over the cases of
    /// [`distance`](Self::distance) (m).
    #[must_use]
    pub fn average(&self, candidate: usize) -> f64 {
        (0..self.cases.len())
            .map(|c| self.distance(candidate, c))
            .sum::<f64>()
            / self.cases.len() as f64
    }
}
