//! The README's quickstart tuning (the hand tuning of
//! `examples/robot_loop.toml`: a 45 kg robot at 50 Hz, bandwidths
//! `ω_c = 3` and `ω_o = 15` rad/s on both channels) behaves on the crate's
//! plant as the README says, and still does with one and two samples of
//! delay between the controller and the motors: it settles on its
//! references with the overshoot of its double poles, rejects a drag step,
//! and never saturates a motor.

use std::collections::VecDeque;

use adrc::{
    AdrcConfig, Discretization, MixerConfig, ObserverGains, PiGains, PlantConfig,
    SaturatedScalarPlant, Velocities, VelocityConfig, VelocityController,
};

/// The quickstart's configuration, as the README writes it.
fn quickstart() -> VelocityConfig<f64> {
    let channel = |inertia: f64| AdrcConfig {
        inertia,
        controller: PiGains::Bandwidth { omega_c: 3.0 },
        observer: ObserverGains::Bandwidth { omega_o: 15.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    VelocityConfig {
        period: 0.02,
        angular: channel(2.5),
        linear: channel(45.0),
        mixer: MixerConfig {
            sprocket_diameter: 0.15,
            track_spacing: 0.5,
            torque_limit: 20.0,
            policy: Default::default(),
        },
        conditioning: Default::default(),
    }
}

/// What one 20 s run shows: the peaks of `v` and `ω`, their largest
/// deviation from the reference over the last 2 s, and the samples with a
/// saturated track.
struct Run {
    peak: (f64, f64),
    settled: (f64, f64),
    saturated: usize,
}

/// The quickstart's loop, the motors acting `delay` samples late.
fn run(delay: usize) -> Run {
    let config = quickstart();
    let mut controller = VelocityController::new(&config).unwrap();
    let model = |inertia| {
        let cfg = PlantConfig {
            inertia,
            input_limit: None,
            panels: 1,
        };
        SaturatedScalarPlant::new(&cfg, 0.0).unwrap()
    };
    let mut surge = model(45.0);
    let mut yaw = model(2.5);
    let mut pipe = VecDeque::from(vec![(0.0, 0.0); delay]);
    let reference = Velocities {
        linear: 0.5,
        angular: 0.5,
    };
    let period = controller.period();
    let mut result = Run {
        peak: (0.0, 0.0),
        settled: (0.0, 0.0),
        saturated: 0,
    };
    for k in 0..1000 {
        let t = period * f64::from(k);
        let measured = Velocities {
            linear: surge.output(),
            angular: yaw.output(),
        };
        let out = controller.step(reference, measured);
        if out.tracks.left_saturated || out.tracks.right_saturated {
            result.saturated += 1;
        }
        pipe.push_back((out.tracks.force, out.tracks.torque));
        let (force, torque) = pipe.pop_front().unwrap();
        let (drag, skid) = if t < 8.0 { (0.0, 0.0) } else { (-60.0, -8.0) };
        surge.advance(force, t, period, |_| drag);
        yaw.advance(torque, t, period, |_| skid);
        let (v, w) = (surge.output(), yaw.output());
        result.peak = (result.peak.0.max(v), result.peak.1.max(w));
        if k >= 900 {
            result.settled = (
                result.settled.0.max((v - 0.5).abs()),
                result.settled.1.max((w - 0.5).abs()),
            );
        }
    }
    result
}

#[test]
fn the_quickstart_tuning_holds_with_one_and_two_samples_of_delay() {
    for delay in 0..=2 {
        let r = run(delay);
        // back on the references within 1 mm/s and 1 mrad/s (the README's
        // assertion), in fact far closer
        assert!(
            r.settled.0 < 1e-6 && r.settled.1 < 1e-6,
            "delay {delay}: settled within {:?}",
            r.settled
        );
        // the double poles' overshoot (about 14 %), a little more with the
        // delay, never a ringing loop
        assert!(
            r.peak.0 < 0.5 * 1.2 && r.peak.1 < 0.5 * 1.2,
            "delay {delay}: peaks {:?}",
            r.peak
        );
        assert_eq!(r.saturated, 0, "delay {delay}");
    }
}

/// The margins the README quotes for this tuning, from `AdrcConfig::margins`
/// (which `tests/margins.rs` holds against a dense sweep of the loop built
/// from its matrices and against the delayed loop's eigenvalues); the runs
/// above settle with up to 2 samples of delay, inside the 3 stated.
#[test]
fn the_margins_the_readme_quotes() {
    let config = quickstart();
    for ch in [&config.angular, &config.linear] {
        let m = ch.margins(config.period, ch.inertia, ch.inertia).unwrap();
        assert_eq!(m.delay.samples, 3);
        assert!((m.delay.seconds - 0.0792).abs() < 5e-4, "{m:?}");
        let phase = m.phase.unwrap().degrees;
        assert!((phase - 51.6).abs() < 0.05, "{phase}");
        let (up, down) = (m.gain_up.unwrap().db, m.gain_down.unwrap().db);
        assert!(
            (up - 28.0).abs() < 0.05 && (down - 18.3).abs() < 0.05,
            "{up} {down}"
        );
    }
}
