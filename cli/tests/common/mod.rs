//! How `tests/data/robot_log.csv` is made: a logged run of the crate's own
//! controller on the crate's own plant, as a user would log their robot.
//!
//! The controller is `tests/data/robot.toml` (built for 45 kg and
//! 2.5 kg·m²); the robot is heavier than it believes, 48 kg and 2.7 kg·m²,
//! each channel a `SaturatedScalarPlant` fed the force or torque the tracks
//! delivered, against a constant plus viscous drag (8 N + 3 N·s/m·v, and
//! 1.5 N·m + 0.8 N·m·s/rad·ω) that it integrates over 50 substeps per
//! period (so that the viscous term is the continuous one the identifier
//! models, to 10⁻⁵ of itself). References switch at random every 0.4 s
//! between 0.3 ± 0.2 m/s and 0.5 ± 0.3 rad/s; the velocities are measured
//! with white noise of 5 mm/s and 2 mrad/s, and that noisy measurement is
//! both fed back and logged. 30 s at 50 Hz.
//!
//! `ADRC_WRITE_DATA=1 cargo test -p adrc-cli --test cli generated_log`
//! writes the file again; without it that test checks that the committed
//! file is what this code makes.

#![allow(dead_code)]

use adrc::sim::Rng;
use adrc::{PlantConfig, SaturatedScalarPlant, Velocities, VelocityConfig, VelocityController};

/// The robot's true mass (kg) and yaw inertia (kg·m²).
pub const MASS: f64 = 48.0;
pub const YAW: f64 = 2.7;

pub fn robot_log() -> String {
    let config: VelocityConfig<f64> =
        toml::from_str(include_str!("../data/robot.toml")).expect("robot.toml");
    let mut controller = VelocityController::new(&config).expect("a valid configuration");
    let t = config.period;
    let plant = |inertia| {
        SaturatedScalarPlant::new(
            &PlantConfig {
                inertia,
                input_limit: None,
                panels: 1,
            },
            0.0,
        )
        .expect("a valid plant")
    };
    let (mut linear, mut angular) = (plant(MASS), plant(YAW));
    let mut rng = Rng::new(28);
    let (mut sv, mut sw) = (1.0, 1.0);
    let substeps = 50;
    let h = t / f64::from(substeps);
    let mut csv = String::from("time,v_ref,w_ref,v,w,force,torque\n");
    for k in 0..1500 {
        if k % 20 == 0 {
            sv = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            sw = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
        }
        let reference = Velocities {
            linear: 0.3 + 0.2 * sv,
            angular: 0.5 + 0.3 * sw,
        };
        let measured = Velocities {
            linear: linear.output() + 0.005 * rng.normal(),
            angular: angular.output() + 0.002 * rng.normal(),
        };
        let out = controller.step(reference, measured);
        let (f, tau) = (out.linear.applied, out.angular.applied);
        csv += &format!(
            "{:.2},{},{},{},{},{},{}\n",
            k as f64 * t,
            reference.linear,
            reference.angular,
            measured.linear,
            measured.angular,
            f,
            tau
        );
        for i in 0..substeps {
            let s = k as f64 * t + f64::from(i) * h;
            let (v, w) = (linear.output(), angular.output());
            linear.advance(f, s, h, |_| -(8.0 + 3.0 * v));
            angular.advance(tau, s, h, |_| -(1.5 + 0.8 * w));
        }
    }
    csv
}
