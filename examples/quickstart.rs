//! The README's quickstart, printed: the paper's experimental ADRC tuning on
//! the paper's own two-channel robot model (eqs. 15-16), with a friction
//! jump at 5 s.
//!
//! `cargo run --example quickstart`

use adrc::{PlantConfig, SaturatedScalarPlant, Velocities, VelocityConfig, VelocityController};

fn main() -> Result<(), adrc::Error> {
    let mut controller = VelocityController::new(&VelocityConfig::<f64>::paper_experiment())?;
    let plant = |b, limit| PlantConfig {
        inertia: b,
        input_limit: Some(limit),
        panels: 2,
    };
    let mut yaw = SaturatedScalarPlant::new(&plant(0.2, 24.17), 0.0)?;
    let mut surge = SaturatedScalarPlant::new(&plant(7.7, 83.33), 0.0)?;

    let reference = Velocities {
        linear: 0.3,
        angular: 0.628,
    };
    let period = controller.period();
    println!("   t [s]   v [m/s]  ω [rad/s]  τ_l [N·m]  τ_r [N·m]  d̂_F [N]  d̂_τ [N·m]");
    for k in 0..3000 {
        let t = period * f64::from(k);
        let measured = Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        };
        let out = controller.step(reference, measured);
        if k % 250 == 0 {
            println!(
                "{t:8.2} {:9.4} {:10.4} {:10.4} {:10.4} {:8.3} {:10.4}",
                measured.linear,
                measured.angular,
                out.tracks.left,
                out.tracks.right,
                out.linear.disturbance,
                out.angular.disturbance,
            );
        }
        let (friction, turning) = if t < 5.0 { (0.0, 0.0) } else { (-8.0, 1.5) };
        surge.advance(out.tracks.force, t, period, |_| friction);
        yaw.advance(out.tracks.torque, t, period, |_| turning);
    }
    Ok(())
}
