//! The crate on the class of microcontroller the paper's robot used: the
//! paper's controller in f32 (no FPU: soft float) against the paper's
//! channel model with a friction jump, and certificates computed on the
//! target. Exits non-zero on any failure.
#![no_std]
#![no_main]

use adrc::{
    Actuator, DisturbanceClass, PlantConfig, SampledLoop, SaturatedScalarPlant, Velocities,
    VelocityConfig, VelocityController,
};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use panic_semihosting as _;

#[entry]
fn main() -> ! {
    let ok = run();
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {}
}

fn run() -> bool {
    let config = VelocityConfig::<f32>::paper_experiment();
    let Ok(mut controller) = VelocityController::new(&config) else {
        return false;
    };
    let plant = |b, limit| PlantConfig {
        inertia: b,
        input_limit: Some(limit),
        panels: 2,
    };
    let (Ok(mut yaw), Ok(mut surge)) = (
        SaturatedScalarPlant::new(&plant(0.2_f32, 24.17), 0.0),
        SaturatedScalarPlant::new(&plant(7.7_f32, 83.33), 0.0),
    ) else {
        return false;
    };
    let reference = Velocities {
        linear: 0.3_f32,
        angular: 0.628,
    };
    let mut faults = 0;
    for k in 0..3000 {
        let t = 0.01 * k as f32;
        let measured = Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        };
        let out = controller.step(reference, measured);
        faults += usize::from(out.faulted());
        let (friction, turning) = if t < 5.0 { (0.0, 0.0) } else { (-8.0, 1.5) };
        surge.advance(out.tracks.force, t, 0.01, |_| friction);
        yaw.advance(out.tracks.torque, t, 0.01, |_| turning);
    }
    let (w, v) = (yaw.output(), surge.output());
    hprintln!("after 30 s: omega = {} rad/s, v = {} m/s", w, v);
    let tracking = (w - 0.628).abs() < 1e-3 && (v - 0.3).abs() < 5e-3 && faults == 0;

    // a certificate, computed on the target
    let class = DisturbanceClass::RateAndJumps {
        rate: 0.5_f32,
        jump: 1.0,
        dwell: 1.0,
    };
    let certified = match config
        .angular
        .closed_loop()
        .and_then(|lp| lp.ultimate_bounds(&class))
    {
        Ok(b) => {
            hprintln!(
                "angular bounds: |x2~| <= {}, |e| <= {}, |u + d| <= {}",
                b.estimation,
                b.tracking,
                b.effort
            );
            (b.tracking - 0.3234).abs() < 1e-3
        }
        Err(_) => false,
    };
    // sampled certificates whose walks take their samples one by one: an
    // observer ringing 0.64 rad a sample, a loop whose controller
    // alternates for thousands of samples, and one not decoupled (all eight
    // functions carried); the host computes tracking <= 0.017533174,
    // 0.36076319 and 0.12383519 in f32
    let mut sampled_certified = true;
    for ((b, wc, wo, zc, zo), want) in [
        (
            (2.135_f32, 1.086_f32, 62.45_f32, 2.057_f32, 0.3333_f32),
            0.017_533_174_f32,
        ),
        ((0.05935, 55.16, 2.377, 1.670, 2.929), 0.360_763_19),
        ((1.0, 10.0, 10.0, 0.3, 0.35), 0.123_835_19),
    ] {
        let t = 0.01_f32;
        let (kp, ki) = (2.0 * zc * wc * b, wc * wc * b);
        let sampled = SampledLoop::new(b, kp, ki, t, 2.0 * zo * wo * t, wo * wo * b * t);
        sampled_certified &= match sampled.ultimate_bounds(&class) {
            Ok(b) => {
                hprintln!("ringing sampled loop: |e| <= {}", b.tracking);
                (b.tracking - want).abs() < 1e-5 * want
            }
            Err(_) => false,
        };
    }
    // the margins of a declared actuator (8 samples of delay, a 10 ms lag):
    // polynomials of degree 52, within the target's 64 KiB of RAM; the host
    // computes a phase margin of 33.45307° and 6 whole samples in f32
    let mut declared = config.angular;
    declared.actuator = Actuator {
        delay: 8,
        lag: Some(0.01),
    };
    let b = declared.inertia;
    let margins_certified = match declared.margins(config.period, b, 1.5 * b) {
        Ok(m) => {
            let phase = m.phase.map_or(0.0, |p| p.degrees);
            hprintln!(
                "declared actuator: phase margin {} deg, {} samples of delay",
                phase,
                m.delay.samples
            );
            (phase - 33.45307).abs() < 1e-4 && m.delay.samples == 6
        }
        Err(_) => false,
    };
    let certified = certified && sampled_certified && margins_certified;
    // a NaN from the gyro is held and flagged, not propagated
    let bad = Velocities {
        linear: surge.output(),
        angular: f32::NAN,
    };
    let out = controller.step(reference, bad);
    let guarded = out.angular.faults.measurement
        && out.tracks.left.is_finite()
        && out.tracks.right.is_finite();
    hprintln!(
        "tracking {}, certificate {}, NaN guarded {}",
        tracking,
        certified,
        guarded
    );
    tracking && certified && guarded
}
