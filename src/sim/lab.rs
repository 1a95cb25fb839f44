//! Section 5.1's protocol: the lab robot drives a step schedule of velocity
//! references on three grounds, and each controller's path and velocity
//! errors are measured (eqs. 28-30, Tables 2-4).

use std::boxed::Box;
use std::string::String;
use std::vec::Vec;

use super::actuators::{ActuatorState, Actuators};
use super::controllers::{Candidate, Controller, ControllerConfig};
use super::ground::{Ground, IndexedObstacles, ObstacleGround, Side, UniformGround};
use super::log::RunLog;
use super::metrics::{Metric, Metrics};
use super::path::{rounded_l, ReferenceSchedule};
use super::vehicle::{Sensors, TrackedVehicle, VehicleParams};
use crate::{Error, PiConfig, Velocities, VelocityConfig};

/// The grounds of Section 5.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabCase {
    /// Smooth floor.
    A,
    /// Loose obstacles under the right track: slippery patches.
    B,
    /// Fixed obstacles under both tracks: short resistance bumps.
    C,
}

impl LabCase {
    /// The three cases in the paper's order.
    pub const ALL: [LabCase; 3] = [LabCase::A, LabCase::B, LabCase::C];

    /// The case's letter.
    #[must_use]
    pub fn letter(self) -> char {
        match self {
            LabCase::A => 'A',
            LabCase::B => 'B',
            LabCase::C => 'C',
        }
    }
}

/// Section 5.1's protocol on a robot: the reference schedule is driven
/// open loop in the path (no position feedback, as on the paper's robot),
/// the velocity loops run at the controller's period on the simulated
/// sensors ([`Sensors::paper`]), and the errors are measured on the true
/// state (the paper measures with motion capture).
///
/// Every field is plain data: change the vehicle to run the protocol on
/// another robot, or the schedule, grounds and mass growth for another
/// scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct LabProtocol {
    /// The simulated robot.
    pub vehicle: VehicleParams,
    /// The velocity references and the reference pose they imply.
    pub schedule: ReferenceSchedule,
    /// The path along which the obstacles of cases B and C are laid (m):
    /// the schedule's own path.
    pub path: Vec<(f64, f64)>,
    /// Friction coefficient of the floor, every case.
    pub floor: f64,
    /// Friction coefficient on a loose obstacle (case B).
    pub slippery: f64,
    /// Rolling-resistance coefficient a fixed obstacle adds (case C).
    pub bump: f64,
    /// Number of obstacles along the path (case B: under the right track;
    /// case C: a bump under each track).
    pub obstacles: usize,
    /// Integration steps per controller period; the controller's output
    /// is held over them (eq. 27).
    pub substeps: u32,
    /// Transport delay and motor lag between the controller and the tracks;
    /// the paper's protocol has none ([`Actuators::default`]).
    pub actuators: Actuators,
    /// Mass gained over the run as a fraction of the vehicle's mass: at
    /// time `t` the mass is `m·(1 + mass_growth·t/duration)`, the inertia
    /// following it. Zero in the paper's protocol; 0.5 for a robot that
    /// collects half its mass in debris during the run.
    pub mass_growth: f64,
}

impl LabProtocol {
    /// The paper's protocol: [`VehicleParams::paper_robot`],
    /// [`ReferenceSchedule::paper`] along the rounded-corner L of 1.5 m
    /// straights and 0.5 m radius, floor friction 0.6 (rubber-like tracks
    /// on a smooth floor), 12 loose obstacles of friction 0.15 (case B) or
    /// 12 pairs of bumps adding 0.25 of rolling resistance (case C), 100
    /// integration steps per period, constant mass.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            vehicle: VehicleParams::paper_robot(),
            schedule: ReferenceSchedule::paper(),
            path: rounded_l(1.5, 0.5),
            floor: 0.6,
            slippery: 0.15,
            bump: 0.25,
            obstacles: 12,
            substeps: 100,
            actuators: Actuators::default(),
            mass_growth: 0.0,
        }
    }

    /// The paper's comparison, in the order of its tables: `"PI"`
    /// ([`VelocityConfig::paper_pi_baseline`]) and `"ADRC"`
    /// ([`VelocityConfig::paper_experiment`]).
    #[must_use]
    pub fn paper_candidates() -> Vec<Candidate> {
        std::vec![
            Candidate::new(
                "PI",
                VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline()
            ),
            Candidate::new("ADRC", VelocityConfig::<f64>::paper_experiment()),
        ]
    }

    /// The ground of `case`; the obstacles' places follow from `seed`.
    #[must_use]
    pub fn ground(&self, case: LabCase, seed: u64) -> Box<dyn Ground + Send + Sync> {
        Box::new(self.lab_ground(case, seed))
    }

    /// [`ground`](Self::ground) as a concrete type, which the runs of
    /// [`run_all`](Self::run_all) drive on so that the vehicle's ground
    /// queries are direct calls.
    fn lab_ground(&self, case: LabCase, seed: u64) -> LabGround {
        let half = self.vehicle.track_spacing / 2.0;
        match case {
            LabCase::A => LabGround::Floor(UniformGround {
                friction: self.floor,
            }),
            LabCase::B => {
                LabGround::Obstacles(IndexedObstacles::new(ObstacleGround::loose_one_side(
                    self.floor,
                    self.slippery,
                    &self.path,
                    half,
                    self.obstacles,
                    seed,
                )))
            }
            LabCase::C => {
                LabGround::Obstacles(IndexedObstacles::new(ObstacleGround::fixed_both_sides(
                    self.floor,
                    self.bump,
                    &self.path,
                    half,
                    self.obstacles,
                    seed,
                )))
            }
        }
    }

    /// One run of `controller` on `ground`, the sensor noise drawn from
    /// `seed`: the metrics (PMAE against the schedule's pose, velocity
    /// errors on the true velocities) and the log.
    ///
    /// # Errors
    /// The configuration's, from [`Controller::new`].
    pub fn run<G: Ground + ?Sized>(
        &self,
        controller: &ControllerConfig,
        ground: &G,
        seed: u64,
    ) -> Result<(Metrics, RunLog), Error> {
        let mut controller = Controller::new(controller)?;
        let mut robot = TrackedVehicle::new(self.vehicle);
        let mut actuators = ActuatorState::new(self.actuators);
        let period = controller.period();
        let mut sensors = Sensors::paper(period, seed);
        let h = period / f64::from(self.substeps);
        let duration = self.schedule.duration();
        let mut log = RunLog::default();
        let (mut e_omega, mut e_v) = (Vec::new(), Vec::new());
        let steps = (duration / period).round() as usize;
        for k in 0..steps {
            let t = period * k as f64;
            if self.mass_growth != 0.0 {
                robot.set_mass(self.vehicle.mass * (1.0 + self.mass_growth * t / duration));
            }
            let reading = sensors.read(&robot);
            let (v_ref, w_ref) = self.schedule.at(t);
            let out = controller.step(
                Velocities {
                    linear: v_ref,
                    angular: w_ref,
                },
                Velocities {
                    linear: reading.v,
                    angular: reading.omega,
                },
            );
            let s = *robot.state();
            let (rx, ry, _) = self.schedule.pose(t);
            log.t.push(t);
            log.path.push((s.x, s.y));
            log.reference.push((rx, ry));
            log.omega.push((w_ref, s.omega));
            log.v.push((v_ref, s.v));
            log.d_hat
                .push((out.angular.disturbance, out.linear.disturbance));
            log.mass.push(robot.mass());
            e_omega.push(w_ref - s.omega);
            e_v.push(v_ref - s.v);
            let command = actuators.command([out.tracks.left, out.tracks.right]);
            for _ in 0..self.substeps {
                robot.step(actuators.torques(command, h), h, ground);
            }
        }
        Ok((Metrics::new(&log.reference, &log.path, &e_omega, &e_v), log))
    }

    /// Every candidate on every case and seed, split over `threads`
    /// threads (at least one); the results do not depend on the split.
    ///
    /// # Errors
    /// The first candidate whose configuration is refused; nothing is run
    /// then.
    pub fn run_all(
        &self,
        candidates: &[Candidate],
        cases: &[LabCase],
        seeds: &[u64],
        threads: usize,
    ) -> Result<LabResults, Error> {
        for c in candidates {
            Controller::new(&c.controller)?;
        }
        let jobs: Vec<(usize, LabCase, u64)> = cases
            .iter()
            .flat_map(|&case| seeds.iter().map(move |&seed| (case, seed)))
            .flat_map(|(case, seed)| (0..candidates.len()).map(move |i| (i, case, seed)))
            .collect();
        let runs = super::parallel(&jobs, threads, |&(candidate, case, seed)| {
            let ground = self.lab_ground(case, seed);
            self.run(&candidates[candidate].controller, &ground, seed)
                .map(|(metrics, log)| LabRun {
                    candidate,
                    case,
                    seed,
                    metrics,
                    log,
                })
        });
        Ok(LabResults {
            names: candidates.iter().map(|c| c.name.clone()).collect(),
            cases: cases.to_vec(),
            runs: runs.into_iter().collect::<Result<_, _>>()?,
        })
    }
}

/// The grounds of the lab's cases.
enum LabGround {
    /// Case A.
    Floor(UniformGround),
    /// Cases B and C.
    Obstacles(IndexedObstacles),
}

impl Ground for LabGround {
    fn friction(&self, side: Side, x: f64, y: f64) -> f64 {
        match self {
            Self::Floor(g) => g.friction(side, x, y),
            Self::Obstacles(g) => g.friction(side, x, y),
        }
    }

    fn resistance(&self, side: Side, x: f64, y: f64) -> f64 {
        match self {
            Self::Floor(g) => g.resistance(side, x, y),
            Self::Obstacles(g) => g.resistance(side, x, y),
        }
    }

    fn sample(&self, side: Side, x: f64, y: f64) -> (f64, f64) {
        match self {
            Self::Floor(g) => g.sample(side, x, y),
            Self::Obstacles(g) => g.sample(side, x, y),
        }
    }
}

/// One run of [`LabProtocol::run_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabRun {
    /// Index of the candidate in the list run.
    pub candidate: usize,
    /// The ground.
    pub case: LabCase,
    /// The seed of the obstacles and the sensor noise.
    pub seed: u64,
    /// The run's metrics.
    pub metrics: Metrics,
    /// The run's samples.
    pub log: RunLog,
}

/// The runs of [`LabProtocol::run_all`] and the rows of the paper's
/// Tables 2-4 built from them: per case the mean over the seeds, and the
/// average over the cases.
#[derive(Debug, Clone, PartialEq)]
pub struct LabResults {
    /// The candidates' names, in the order run.
    pub names: Vec<String>,
    /// The cases run.
    pub cases: Vec<LabCase>,
    /// Every run, case by case, seed by seed, candidate by candidate.
    pub runs: Vec<LabRun>,
}

impl LabResults {
    /// Index of the candidate called `name`.
    #[must_use]
    pub fn candidate(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The run of one candidate on one case and seed.
    #[must_use]
    pub fn run(&self, candidate: usize, case: LabCase, seed: u64) -> Option<&LabRun> {
        self.runs
            .iter()
            .find(|r| r.candidate == candidate && r.case == case && r.seed == seed)
    }

    /// A table cell: the candidate's metrics on `case`, the mean over the
    /// seeds run (NaN for a pair not run).
    #[must_use]
    pub fn mean(&self, candidate: usize, case: LabCase) -> Metrics {
        let runs: Vec<Metrics> = self
            .runs
            .iter()
            .filter(|r| r.candidate == candidate && r.case == case)
            .map(|r| r.metrics)
            .collect();
        Metrics::mean(&runs)
    }

    /// The "Average" column: the mean over the cases of [`mean`](Self::mean).
    #[must_use]
    pub fn average(&self, candidate: usize) -> Metrics {
        let cases: Vec<Metrics> = self
            .cases
            .iter()
            .map(|&c| self.mean(candidate, c))
            .collect();
        Metrics::mean(&cases)
    }

    /// How much smaller `candidate`'s error is than `baseline`'s, in per
    /// cent of the baseline: `100·(p − a)/p`, where `a` and `p` are the
    /// means over the cases of the absolute case values of `metric`
    /// (negative when the candidate does worse).
    #[must_use]
    pub fn improvement(&self, candidate: usize, baseline: usize, metric: Metric) -> f64 {
        let abs_mean = |i: usize| {
            self.cases
                .iter()
                .map(|&c| self.mean(i, c).get(metric).abs())
                .sum::<f64>()
                / self.cases.len() as f64
        };
        let (a, p) = (abs_mean(candidate), abs_mean(baseline));
        100.0 * (p.abs() - a.abs()) / p.abs()
    }
}
