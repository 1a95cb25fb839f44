//! Runs `N` closed-loop steps of one configuration of the step harness,
//! for `scripts/instructions.sh` to count under callgrind (it runs `N` and
//! `2N` and takes the difference, so start-up cost drops out).
//!
//! `cargo run --release --example step_count -- <config> <N>`, or
//! `-- sizes` for the size of the controllers; `-- list` names the
//! configurations.

#[path = "../benches/harness/mod.rs"]
mod harness;

use adrc::{Adrc, Pi, VelocityController};
use core::mem::size_of;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("list") => {
            for name in harness::CONFIGS {
                println!("{name}");
            }
        }
        Some("sizes") => {
            println!(
                "VelocityController<f32>: {} bytes",
                size_of::<VelocityController<f32, Adrc<f32>>>()
            );
            println!(
                "VelocityController<f64>: {} bytes",
                size_of::<VelocityController<f64, Adrc<f64>>>()
            );
            println!(
                "VelocityController<f32, Pi<f32>>: {} bytes",
                size_of::<VelocityController<f32, Pi<f32>>>()
            );
            println!(
                "VelocityController<f64, Pi<f64>>: {} bytes",
                size_of::<VelocityController<f64, Pi<f64>>>()
            );
            println!(
                "ControllerOutput<f32>: {} bytes, ControllerOutput<f64>: {} bytes",
                size_of::<adrc::ControllerOutput<f32>>(),
                size_of::<adrc::ControllerOutput<f64>>()
            );
        }
        Some(name) => {
            let n: u32 = args
                .get(1)
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| usage());
            let Some(sum) = harness::run_named(name, n) else {
                usage()
            };
            println!("{name} {n} {sum}");
        }
        None => usage(),
    }
}

fn usage() -> ! {
    eprintln!(
        "usage: step_count <config> <steps> | sizes | list\nconfigs: {}",
        harness::CONFIGS.join(" ")
    );
    std::process::exit(2)
}
