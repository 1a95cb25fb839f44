//! Helpers shared by the integration tests: float conversion and a
//! closed-loop simulation of one channel on the saturated plant.
#![allow(dead_code)]

use adrc::{Channel, ChannelOutput, PlantConfig, SaturatedScalarPlant};
use nalgebra::RealField;

/// Literal in the test's float type.
pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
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
