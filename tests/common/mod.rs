//! Helpers shared by the integration tests: float conversion, the README's
//! 45 kg robot and a closed-loop simulation of one channel on the
//! saturated plant.
#![allow(dead_code)]

use adrc::{
    AdrcConfig, Channel, ChannelOutput, ConditioningConfig, Discretization, MixerConfig,
    ObserverGains, PiGains, PlantConfig, SaturatedScalarPlant, SaturationPolicy, VelocityConfig,
};
use nalgebra::RealField;

/// Literal in the test's float type.
pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// The README's robot at 50 Hz: 45 kg, J = 2.5 kg·m², 15 cm sprockets
/// 0.5 m apart, 20 N·m motors (F_max 533 N, τ̄max 133 N·m), both channels
/// bandwidth-tuned (ω_c 3, ω_o 15 rad/s).
pub fn robot<T: RealField + Copy>(
    conditioning: ConditioningConfig<T>,
    policy: SaturationPolicy,
) -> VelocityConfig<T> {
    let channel = |inertia: f64| AdrcConfig {
        inertia: c(inertia),
        controller: PiGains::Bandwidth { omega_c: c(3.0) },
        observer: ObserverGains::Bandwidth { omega_o: c(15.0) },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    VelocityConfig {
        period: c(0.02),
        angular: channel(2.5),
        linear: channel(45.0),
        mixer: MixerConfig {
            sprocket_diameter: c(0.15),
            track_spacing: c(0.5),
            torque_limit: c(20.0),
            policy,
        },
        conditioning,
    }
}

/// Back to f64 for comparisons.
pub fn f<T: RealField + Copy>(x: T) -> f64 {
    nalgebra::try_convert(x).unwrap()
}

/// One logged sample of a closed-loop run.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub y: f64,
    pub reference: f64,
    pub disturbance: f64,
    pub out: ChannelOutput<f64>,
}

/// Runs `channel` against `ẏ = (sat(u) + d(t))/b` for `steps` periods with
/// the input held between samples (eq. 27), logging every sample in f64.
pub fn closed_loop<T: RealField + Copy, C: Channel<T>>(
    channel: &mut C,
    b: f64,
    input_limit: Option<f64>,
    steps: usize,
    reference: impl Fn(f64) -> f64,
    disturbance: impl Fn(f64) -> f64,
) -> Vec<Sample> {
    let period = f(channel.period());
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: c::<T>(b),
            input_limit: input_limit.map(c::<T>),
            panels: 4,
        },
        T::zero(),
    )
    .unwrap();
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = period * k as f64;
        let y = plant.output();
        let out = channel.step(c(reference(t)), y);
        plant.advance(out.applied, c(t), c(period), |s| c(disturbance(f(s))));
        log.push(Sample {
            t,
            y: f(y),
            reference: reference(t),
            disturbance: disturbance(t),
            out: ChannelOutput {
                reference: f(out.reference),
                measurement: f(out.measurement),
                error: f(out.error),
                proportional: f(out.proportional),
                integral: f(out.integral),
                integral_state: f(out.integral_state),
                disturbance: f(out.disturbance),
                command: f(out.command),
                output: f(out.output),
                applied: f(out.applied),
                saturated: out.saturated,
                faults: out.faults,
            },
        });
    }
    log
}
