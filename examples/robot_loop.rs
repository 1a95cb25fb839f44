//! A 50 Hz robot loop configured from TOML: a planner that publishes
//! commands at 10 Hz and then goes silent, the controller with reference
//! limits, a command timeout and a track slew limit, and the crate's model
//! of the robot's two velocity channels against ground drag.
//!
//! `cargo run --features serde --example robot_loop [path/to/robot.toml]`
//! (default: `examples/robot_loop.toml`).

use adrc::{PlantConfig, SaturatedScalarPlant, Velocities, VelocityConfig, VelocityController};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/examples/robot_loop.toml").into());
    let text = std::fs::read_to_string(&path)?;
    let config: VelocityConfig<f64> = toml::from_str(&text)?;
    let mut controller = VelocityController::new(&config)?;
    let period = controller.period();

    // the robot: ẏ = (u + d)/inertia per channel; the mixer saturates
    let plant = |inertia| {
        let cfg = PlantConfig {
            inertia,
            input_limit: None,
            panels: 1,
        };
        SaturatedScalarPlant::new(&cfg, 0.0)
    };
    let mut surge = plant(config.linear.inertia)?;
    let mut yaw = plant(config.angular.inertia)?;

    println!("   t (s) | v_ref   v      | ω_ref   ω      | τ_l     τ_r    | flags");
    for k in 0..(8.0 / period) as usize {
        let t = period * k as f64;
        // the planner: 10 Hz, asks for more than the limits allow, and stops
        // publishing at 4 s
        if k % 5 == 0 && t < 4.0 {
            let (v, w) = if t < 2.0 { (1.5, 0.0) } else { (0.8, 0.6) };
            controller.command(Velocities {
                linear: v,
                angular: w,
            });
        }
        let out = controller.update(Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        });
        // send out.tracks.left / .right (N·m) to the motor drivers
        let drag = -60.0 * (surge.output() / 0.05).tanh(); // N, rolling resistance
        surge.advance(out.tracks.force, t, period, |_| drag);
        let skid = -4.0 * yaw.output(); // N·m, the tracks' skid resistance
        yaw.advance(out.tracks.torque, t, period, |_| skid);
        if k % 25 == 0 {
            let c = out.conditioning;
            let flags = [
                (c.timed_out, "timed out"),
                (c.linear_limited, "v limited"),
                (c.angular_limited, "ω limited"),
                (c.slew_limited, "slew"),
                (
                    out.tracks.left_saturated || out.tracks.right_saturated,
                    "saturated",
                ),
            ];
            let flags: Vec<_> = flags.iter().filter(|f| f.0).map(|f| f.1).collect();
            println!(
                "{t:8.2} | {:6.3} {:6.3} | {:6.3} {:6.3} | {:6.2} {:6.2} | {}",
                out.linear.reference,
                surge.output(),
                out.angular.reference,
                yaw.output(),
                out.tracks.left,
                out.tracks.right,
                flags.join(", ")
            );
        }
    }
    Ok(())
}
