//! Tune your own robot: its mass, yaw inertia, track geometry, motor limit
//! and loop rate in; a certified configuration out, as TOML, with its
//! robustness margins and what the certificate guarantees in words.
//!
//! `cargo run --example tune_robot --features serde`
//!
//! Edit the numbers in `main` (or fill them from an identification run:
//! the inertia ranges are what the tuner certifies over).

use adrc::{
    ChannelRequest, ConditioningConfig, Discretization, DisturbanceClass, Goal, InertiaRange, Load,
    MarginRequirements, Margins, MixerConfig, Noise, SaturationPolicy, TuningRequest,
    VelocityConfig, VelocityController,
};

/// The gyro's noise as its datasheet gives it: an RMS (rad/s), and the
/// multiple of it the certificates take as a bound.
const GYRO: Noise<f64> = Noise::Rms {
    sigma: 0.0025,
    bound_sigmas: 4.0,
};
/// The encoders' speed noise (m/s RMS), bounded at 4σ.
const ENCODERS: Noise<f64> = Noise::Rms {
    sigma: 0.005,
    bound_sigmas: 4.0,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // the robot: 45 kg empty, up to 60 kg full of debris; yaw inertia
    // 2.5 kg·m² empty, 3.4 full; tracks 0.5 m apart on 0.12 m sprockets;
    // 12 N·m per motor; the loop at 50 Hz
    let (mass, yaw) = ((45.0, 60.0), (2.5, 3.4));
    let request = TuningRequest {
        period: 0.02,
        discretization: Discretization::ZeroOrderHold,
        mixer: MixerConfig {
            sprocket_diameter: 0.12,
            track_spacing: 0.5,
            torque_limit: 12.0,
            policy: SaturationPolicy::YawPriority,
        },
        conditioning: ConditioningConfig::default(),
        angular: ChannelRequest {
            inertia: InertiaRange::frozen(yaw.0, yaw.1),
            load: Load {
                // ground friction on the turn: jumps of up to 5 N·m at least
                // 0.5 s apart, drifting by 2 N·m/s, never beyond 15 N·m
                class: DisturbanceClass::RateAndJumps {
                    rate: 2.0,
                    jump: 5.0,
                    dwell: 0.5,
                },
                disturbance_bound: Some(15.0),
                initial_error: 0.2, // rad/s
                initial_estimation_error: [0.0, 0.0],
                // a bound on the gyro's error (rad/s), never its RMS: the
                // datasheet's 0.0025 rad/s RMS taken as bounded at 4σ
                measurement_noise: GYRO.bound()?,
                inertia: None,
            },
        },
        linear: ChannelRequest {
            inertia: InertiaRange::frozen(mass.0, mass.1),
            load: Load {
                // drag: jumps of up to 20 N, 5 N/s drift, never beyond 60 N
                class: DisturbanceClass::RateAndJumps {
                    rate: 5.0,
                    jump: 20.0,
                    dwell: 0.5,
                },
                disturbance_bound: Some(60.0),
                initial_error: 0.2, // m/s
                initial_estimation_error: [0.0, 0.0],
                // a bound on the encoders' speed error (m/s): 0.005 m/s
                // RMS at 4σ
                measurement_noise: ENCODERS.bound()?,
                inertia: None,
            },
        },
        noise_share: 0.1,
        goal: Goal::SmallestError,
        // the defaults: one sample of delay plus 10 ms of motor lag, 45°,
        // 6 dB each way, at every mass and inertia of the ranges
        margins: MarginRequirements::default(),
        actuator: Default::default(),
    };
    let tuning = request.tune()?;
    let c = &tuning.certificate;
    let text = toml::to_string(&tuning.config)?;
    // what is printed is what a controller loads
    let back: VelocityConfig<f64> = toml::from_str(&text)?;
    VelocityController::new(&back)?;
    println!("# certified tuning: paste into your configuration file");
    println!("{text}");
    println!(
        "# angular: ω_c = {:.3} rad/s, ω_o = {:.3} rad/s; linear: ω_c = {:.3} rad/s, ω_o = {:.3} rad/s",
        tuning.angular.omega_c, tuning.angular.omega_o, tuning.linear.omega_c, tuning.linear.omega_o
    );
    println!(
        "For every mass from {} to {} kg and yaw inertia from {} to {} kg·m², constant during a run,",
        mass.0, mass.1, yaw.0, yaw.1
    );
    println!("every disturbance of the classes above, sensor errors within their bounds and");
    println!("initial errors up to 0.2, sampled at {} s:", request.period);
    println!(
        "  - no track ever asks for more than {:.2} of its {} N·m: the motors never saturate;",
        c.worst_track_torque.unwrap_or(f64::NAN),
        request.mixer.torque_limit
    );
    println!(
        "  - the yaw-rate error stays within {:.4} rad/s, the speed error within {:.4} m/s;",
        c.angular.peak_error, c.linear.peak_error
    );
    println!(
        "  - each track's speed error within {:.4} m/s; noise takes {:.1} % of the motors.",
        tuning.track_speed_error,
        100.0 * tuning.noise_share
    );
    println!("The tightest constraint: {:?}.", tuning.binding);
    println!("Robustness margins, the worst over the ranges (loop broken at the motors):");
    print_margins("angular", &tuning.margins.angular);
    print_margins("linear", &tuning.margins.linear);
    println!("In short:\n{}", tuning.report());
    Ok(())
}

fn print_margins(channel: &str, m: &Margins<f64>) {
    let gain = |g: Option<adrc::GainMargin<f64>>| {
        g.map_or("unlimited".to_owned(), |g| {
            format!("{:.1} dB (at {:.1} rad/s)", g.db, g.frequency)
        })
    };
    println!(
        "  - {channel}: gain up {}, down {}; phase {}; delay {:.1} ms ({} samples); \
         disk {:.2}",
        gain(m.gain_up),
        gain(m.gain_down),
        m.phase.map_or("unlimited".to_owned(), |p| format!(
            "{:.1}° (at {:.1} rad/s)",
            p.degrees, p.frequency
        )),
        1000.0 * m.delay.seconds,
        m.delay.samples,
        m.disk.distance,
    );
}
