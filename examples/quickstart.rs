//! The README's quickstart, printed: a 45 kg robot at 50 Hz with the hand
//! tuning of `examples/robot_loop.toml` (bandwidths 3 and 15 rad/s on both
//! channels), on the crate's model of its two velocity channels, with a
//! drag step at 8 s.
//!
//! `cargo run --example quickstart`

use adrc::{
    AdrcConfig, Discretization, MixerConfig, ObserverGains, PiGains, PlantConfig,
    SaturatedScalarPlant, Velocities, VelocityConfig, VelocityController,
};

fn main() -> Result<(), adrc::Error> {
    let channel = |inertia: f64| AdrcConfig {
        inertia,                                              // kg (linear) or kg·m² (angular)
        controller: PiGains::Bandwidth { omega_c: 3.0 },      // rad/s
        observer: ObserverGains::Bandwidth { omega_o: 15.0 }, // rad/s
        discretization: Discretization::ZeroOrderHold,
        output_limit: None, // the mixer's limit
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    let config = VelocityConfig {
        period: 0.02, // s: 50 Hz
        angular: channel(2.5),
        linear: channel(45.0),
        mixer: MixerConfig {
            sprocket_diameter: 0.15, // m
            track_spacing: 0.5,      // m
            torque_limit: 20.0,      // N·m per motor
            policy: Default::default(),
        },
        conditioning: Default::default(),
    };
    let mut controller = VelocityController::new(&config)?;

    // stand-in for the robot: inertia · dy/dt = input + disturbance, per loop
    let model = |inertia| PlantConfig {
        inertia,
        input_limit: None,
        panels: 1,
    };
    let mut surge = SaturatedScalarPlant::new(&model(45.0), 0.0)?;
    let mut yaw = SaturatedScalarPlant::new(&model(2.5), 0.0)?;

    let reference = Velocities {
        linear: 0.5,
        angular: 0.5,
    }; // m/s, rad/s
    let period = controller.period();
    println!("   t [s]   v [m/s]  ω [rad/s]  τ_l [N·m]  τ_r [N·m]  d̂_F [N]  d̂_τ [N·m]");
    for k in 0..1000 {
        let t = period * f64::from(k);
        let measured = Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        };
        let out = controller.step(reference, measured);
        if k % 50 == 0 {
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
        let (drag, skid) = if t < 8.0 { (0.0, 0.0) } else { (-60.0, -8.0) }; // N, N·m
        surge.advance(out.tracks.force, t, period, |_| drag);
        yaw.advance(out.tracks.torque, t, period, |_| skid);
    }
    Ok(())
}
