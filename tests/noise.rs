//! Noise gains against the running controller: the response of the real
//! channel to a unit noise impulse, summed (a lower bound of the gain that
//! shares nothing with the certificate's method), and a worst-case noise
//! sequence built from it reaching the bound.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, ObserverGains, PiGains, PlantConfig, Plausibility,
    SaturatedScalarPlant, VelocityConfig,
};

fn unguarded(mut cfg: AdrcConfig<f64>) -> AdrcConfig<f64> {
    // the noise impulses below are no sensor's: let them through
    cfg.plausibility = Plausibility {
        max_step: Some(f64::MAX),
        max_abs: None,
    };
    cfg.output_limit = None;
    cfg
}

/// `(u_k, e_k)` of the channel on its nominal plant, from rest, with noise
/// `n(k)` on the measurement and the reference at zero.
fn response(
    cfg: &AdrcConfig<f64>,
    t: f64,
    steps: usize,
    mut n: impl FnMut(usize) -> f64,
) -> Vec<(f64, f64)> {
    let mut channel = Adrc::new(cfg, t).unwrap();
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: cfg.inertia,
            input_limit: None,
            panels: 1,
        },
        0.0,
    )
    .unwrap();
    (0..steps)
        .map(|k| {
            let y = plant.output();
            let out = channel.step(0.0, y + n(k));
            assert!(!out.faults.any());
            plant.advance(out.applied, 0.0, t, |_| 0.0);
            (out.applied, -y)
        })
        .collect()
}

fn configs() -> Vec<(AdrcConfig<f64>, f64)> {
    let paper = VelocityConfig::<f64>::paper_experiment();
    let bandwidth = |b: f64, wc: f64, wo: f64, d| AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization: d,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    vec![
        (paper.angular, 0.01),
        (
            bandwidth(45.0, 3.0, 15.0, Discretization::ZeroOrderHold),
            0.02,
        ),
        (
            bandwidth(0.2, 10.0, 40.0, Discretization::ForwardEuler),
            0.01,
        ),
        (
            bandwidth(
                2.5,
                10.0,
                10.0 * (1.0 + 1e-9),
                Discretization::ZeroOrderHold,
            ),
            0.01,
        ),
    ]
}

#[test]
fn gains_bound_the_running_controller_and_are_reached() {
    for (cfg, t) in configs() {
        let cfg = unguarded(cfg);
        let gains = cfg.noise_gains(t).unwrap();
        let steps = 20_000;
        let impulse = response(&cfg, t, steps, |k| if k == 0 { 1.0 } else { 0.0 });
        let sum_u: f64 = impulse.iter().map(|s| s.0.abs()).sum();
        let sum_e: f64 = impulse.iter().map(|s| s.1.abs()).sum();
        // the partial sums are lower bounds of the gains, and close to them
        assert!(
            sum_u <= gains.input * (1.0 + 1e-9),
            "{cfg:?}: {sum_u} > {}",
            gains.input
        );
        assert!(
            sum_e <= gains.error * (1.0 + 1e-9) + 1e-15,
            "{cfg:?}: {sum_e} > {}",
            gains.error
        );
        assert!(
            sum_u >= gains.input * (1.0 - 1e-4),
            "{cfg:?}: {sum_u} ≪ {}",
            gains.input
        );
        assert!(
            sum_e >= gains.error * (1.0 - 1e-4),
            "{cfg:?}: {sum_e} ≪ {}",
            gains.error
        );
        // the noise that reaches the bound on u at sample K: n_k = sign(h_{K−k})
        let k_end = 5_000;
        let worst = response(&cfg, t, k_end + 1, |k| impulse[k_end - k].0.signum());
        let reached = worst[k_end].0.abs();
        assert!(reached >= 0.999 * gains.input && reached <= gains.input * (1.0 + 1e-9));
        // random noise within the bound never exceeds it
        let mut seed = 1u64;
        let noisy = response(&cfg, t, 20_000, |_| {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        });
        for s in noisy {
            assert!(s.0.abs() <= gains.input * (1.0 + 1e-9));
            assert!(s.1.abs() <= gains.error * (1.0 + 1e-9));
        }
    }
}

/// The paper's robot with its sensors (Section 5): gyro noise 0.07 °/s RMS
/// and, through the Kalman filter, about 0.005 m/s on `v`; bounds of four
/// times the RMS give these shares of the channel limits.
#[test]
fn the_papers_sensors() {
    let config = VelocityConfig::<f64>::paper_experiment();
    let ang = config.angular.noise_gains(0.01).unwrap();
    let lin = config.linear.noise_gains(0.01).unwrap();
    let (n_w, n_v) = (4.0 * 0.07_f64.to_radians(), 4.0 * 0.005);
    let share = |g: f64, n: f64, limit: f64| g * n / limit;
    eprintln!(
        "angular: {:.3} N·m per rad/s ({:.2} % of τ̄max); linear: {:.1} N per m/s ({:.2} % of F_max)",
        ang.input,
        100.0 * share(ang.input, n_w, 24.17),
        lin.input,
        100.0 * share(lin.input, n_v, 83.33)
    );
    assert!(share(ang.input, n_w, 24.17) < 0.05 && share(lin.input, n_v, 83.33) < 0.05);
}
