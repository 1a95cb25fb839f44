//! A 120-180 kg crawler whose friction the motors cannot carry in the
//! worst case: tuned for the smallest expected (RMS) error, with the
//! margins required and the worst case reported, not required; and the
//! same robot asked for the smallest worst-case error, which is refused
//! with what takes the motors and the load they would carry.
//!
//! `cargo run --release --example tune_crawler`

use std::time::Instant;

use adrc::{
    ChannelRequest, Discretization, DisturbanceClass, Goal, InertiaRange, Load, MarginRequirements,
    MixerConfig, Noise, SaturationPolicy, Stochastic, TuningRequest,
};

/// The gyro: 0.01 rad/s RMS, bounded at 3σ for the worst case.
const GYRO: Noise<f64> = Noise::Rms {
    sigma: 0.01,
    bound_sigmas: 3.0,
};
/// The encoders' speed: 0.02 m/s RMS, bounded at 3σ.
const ENCODERS: Noise<f64> = Noise::Rms {
    sigma: 0.02,
    bound_sigmas: 3.0,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // friction jumps of up to 120 N·m (yaw) and 80 N (surge), at least 1 s
    // apart, drifting by a tenth of that per second, never beyond a jump
    let load = |jump: f64, noise: Noise<f64>| -> Result<Load<f64>, adrc::Error> {
        Ok(Load {
            class: DisturbanceClass::RateAndJumps {
                rate: 0.1 * jump,
                jump,
                dwell: 1.0,
            },
            disturbance_bound: Some(jump),
            initial_error: 0.1,
            initial_estimation_error: [0.0, 0.0],
            measurement_noise: noise.bound()?,
            inertia: None,
        })
    };
    // random inputs for the RMS goal: jumps uniform in ±J every 2 s on
    // average make a random walk of level J/√6 per √s
    let level = |jump: f64| jump / 6.0_f64.sqrt();
    let goal = Goal::SmallestRms {
        angular: Stochastic {
            disturbance_rate: level(120.0),
            noise_rms: GYRO.rms().unwrap_or(0.0),
        },
        linear: Stochastic {
            disturbance_rate: level(80.0),
            noise_rms: ENCODERS.rms().unwrap_or(0.0),
        },
    };
    // yaw inertia 18 to 27 kg·m²: a radius of gyration of 0.39 m, about a
    // 1 m × 0.7 m body, with the mass
    let request = TuningRequest {
        period: 0.02,
        discretization: Discretization::ZeroOrderHold,
        mixer: MixerConfig {
            sprocket_diameter: 0.18,
            track_spacing: 0.62,
            torque_limit: 35.0,
            policy: SaturationPolicy::YawPriority,
        },
        conditioning: Default::default(),
        angular: ChannelRequest {
            inertia: InertiaRange::frozen(18.0, 27.0),
            load: load(120.0, GYRO)?,
        },
        linear: ChannelRequest {
            inertia: InertiaRange::frozen(120.0, 180.0),
            load: load(80.0, ENCODERS)?,
        },
        noise_share: 0.1,
        goal,
        margins: MarginRequirements::default(),
        actuator: Default::default(),
    };
    let start = Instant::now();
    let tuning = request.tune()?;
    let took = start.elapsed();
    println!(
        "RMS goal, tuned in {:.1} ms: angular ω_c {:.3}, ω_o {:.3} rad/s; linear ω_c {:.3}, \
         ω_o {:.3} rad/s",
        1e3 * took.as_secs_f64(),
        tuning.angular.omega_c,
        tuning.angular.omega_o,
        tuning.linear.omega_c,
        tuning.linear.omega_o
    );
    println!("{}", tuning.report());
    for (name, m) in [
        ("angular", tuning.margins.angular),
        ("linear", tuning.margins.linear),
    ] {
        println!(
            "  {name} margins over the range: phase {:.1}°, gain {:.1} dB, delay {:.1} ms \
             ({} samples)",
            m.phase.map_or(f64::INFINITY, |p| p.degrees),
            m.gain_db().unwrap_or(f64::INFINITY),
            1e3 * m.delay.seconds,
            m.delay.samples
        );
    }
    let worst = TuningRequest {
        goal: Goal::SmallestError,
        ..request
    };
    let start = Instant::now();
    match worst.tune() {
        Ok(t) => println!("\nSmallest worst-case error: {}", t.report()),
        Err(e) => println!(
            "\nSmallest worst-case error, refused in {:.1} ms: {e}",
            1e3 * start.elapsed().as_secs_f64()
        ),
    }
    Ok(())
}
