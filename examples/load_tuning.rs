//! Loads a controller tuning from a JSON file and builds the controller, so
//! a robot's gains can live in a file instead of in code.
//!
//! `cargo run --features serde --example load_tuning [path/to/tuning.json]`
//! (default: `examples/robot_tuning.json`). A tuning the crate refuses is
//! reported with the channel and parameter at fault.

use adrc::{AdrcConfig, Channel, VelocityConfig, VelocityController};

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/robot_tuning.json").into()
    });
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) => {
            eprintln!("cannot read {path}: {e}");
            std::process::exit(1);
        }
    };
    let config: VelocityConfig<f64, AdrcConfig<f64>> = match serde_json::from_str(&text) {
        Ok(config) => config,
        Err(e) => {
            eprintln!("{path} is not a tuning: {e}");
            std::process::exit(1);
        }
    };
    match VelocityController::new(&config) {
        Ok(controller) => {
            println!("loaded {path}");
            for (name, channel) in [
                ("angular", controller.angular()),
                ("linear", controller.linear()),
            ] {
                let eso = channel.eso();
                let pi = channel.pi();
                println!(
                    "  {name:7}: inertia = {}, l = {:.3}, η = {:.3}, kP = {:.3}, kI = {:.3}, \
                     observer spectral radius {:.4} at T = {} s ({:?})",
                    eso.inertia(),
                    eso.l(),
                    eso.eta(),
                    pi.kp(),
                    pi.ki(),
                    eso.spectral_radius(),
                    channel.period(),
                    eso.discretization(),
                );
            }
            let m = controller.mixer();
            println!(
                "  mixer  : F_max = {:.2} N, τ̄max = {:.2} N·m, {:?}",
                m.force_limit(),
                m.torque_limit(),
                m.policy()
            );
        }
        Err(e) => {
            eprintln!("{path}: refused: {e}");
            std::process::exit(1);
        }
    }
}
