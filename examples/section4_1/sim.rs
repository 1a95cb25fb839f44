//! One angular channel of Section 4.1 simulated close to continuous time:
//! the crate's ADRC with the exact (zero-order-hold) observer at a small
//! period on the saturated plant, which is itself integrated exactly for
//! the held input. Shared by the `section4_1` example and its tests.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, Disturbance, ObserverGains, PiGains, PlantConfig,
    Plausibility, PulseTrain, Ramp, SaturatedScalarPlant, Sine, Sum,
};

/// D1 = sin(10t) + t.
pub fn d1(t: f64) -> f64 {
    Sum(
        Sine {
            amplitude: 1.0,
            frequency: 10.0,
            phase: 0.0,
        },
        Ramp {
            start: 0.0,
            slope: 1.0,
        },
    )
    .value(t)
}

/// D2 = sin(10t) + pulse(t), the pulse read as height 1, half duty, period 2π
/// (the paper gives neither height nor width).
pub fn d2(t: f64) -> f64 {
    Sum(
        Sine {
            amplitude: 1.0,
            frequency: 10.0,
            phase: 0.0,
        },
        PulseTrain {
            height: 1.0,
            period: 2.0 * core::f64::consts::PI,
            width: core::f64::consts::PI,
            delay: 0.0,
        },
    )
    .value(t)
}

/// The paper's inertia in Section 4.1 (kg·m²).
pub const J: f64 = 0.2;

/// A run's recorded signals and statistics.
pub struct Run {
    /// Times of the records (s).
    pub t: Vec<f64>,
    /// Tracking error `e = ω_ref − ω`.
    pub e: Vec<f64>,
    /// Disturbance estimation error `d̄ − x̂₂` (period mean of `d`).
    pub est: Vec<f64>,
    /// Largest commanded `|u|`.
    pub worst_u: f64,
    /// Samples at which the actuator bound was active.
    pub saturated: usize,
}

impl Run {
    /// Largest `|x|` over the last `fraction` of the run.
    pub fn ultimate(&self, x: &[f64], fraction: f64) -> f64 {
        let start = ((1.0 - fraction) * x.len() as f64) as usize;
        x[start..].iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// The loop's parameters.
#[derive(Clone, Copy)]
pub struct Setup {
    pub kp: f64,
    pub ki: f64,
    pub l: f64,
    pub eta: f64,
    /// `τ̄max`, `None` for no saturation.
    pub limit: Option<f64>,
    /// Initial tracking error `e(0)`.
    pub e0: f64,
    /// Initial estimation errors `x̃(0)`.
    pub x0: [f64; 2],
}

impl Setup {
    pub fn config(&self) -> AdrcConfig<f64> {
        AdrcConfig {
            inertia: J,
            controller: PiGains::Explicit {
                kp: self.kp,
                ki: self.ki,
            },
            observer: ObserverGains::Explicit {
                l: self.l,
                eta: self.eta,
            },
            discretization: Discretization::ZeroOrderHold,
            output_limit: self.limit,
            // the runs start with an observer error that no real measurement
            // jump could cause (x̃₁(0) in 10 µs): the plausibility check, a
            // run-time guard the paper's model does not have, is off
            plausibility: Plausibility {
                max_step: Some(f64::MAX),
                max_abs: None,
            },
            actuator: Default::default(),
        }
    }
}

/// Runs `setup` against `d` for `horizon` s at `period`, recording every
/// `record` s.
pub fn run(setup: &Setup, d: &dyn Fn(f64) -> f64, horizon: f64, period: f64, record: f64) -> Run {
    let mut channel = Adrc::new(&setup.config(), period).expect("valid Section 4.1 tuning");
    // reference 0; start at ω = −e(0) with x̂₁ = ω − x̃₁(0), x̂₂ = d(0) − x̃₂(0)
    let y0 = -setup.e0;
    channel
        .reset(y0 - setup.x0[0], -(d(0.0) - setup.x0[1]))
        .expect("finite start");
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: J,
            input_limit: setup.limit,
            panels: 1,
        },
        y0,
    )
    .expect("valid plant");
    let steps = (horizon / period).round() as usize;
    let every = ((record / period).round() as usize).max(1);
    let mut out = Run {
        t: Vec::new(),
        e: Vec::new(),
        est: Vec::new(),
        worst_u: 0.0,
        saturated: 0,
    };
    for k in 0..steps {
        let t = period * k as f64;
        let o = channel.step(0.0, plant.output());
        let step = plant.advance(o.command, t, period, d);
        out.worst_u = out.worst_u.max(o.command.abs());
        if step.applied != o.command {
            out.saturated += 1;
        }
        if k % every == 0 {
            out.t.push(t);
            out.e.push(o.error);
            out.est.push(step.mean_disturbance - o.disturbance);
        }
    }
    out
}
