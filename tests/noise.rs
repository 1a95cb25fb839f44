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

/// `(Σ|u_k|, Σ|e_k|)`: the response of the linear loop to a unit noise
/// impulse at sample 0, summed, built by hand in f64 from the plant's
/// inertia `b`, the period and the gains the controller holds (`kP`, `kI`,
/// the observer's discrete `l₁`, `l₂`). The recursions are those of `Pi`
/// and `Eso` on the held-input plant, with the noise on the measurement.
/// The sum runs until the state is below 1e-30 of its peak (or 2·10⁶
/// samples), so it is a lower bound of each gain and, past that point,
/// short of it only by the decayed tail.
fn hand_built_gains(b: f64, kp: f64, ki: f64, t: f64, l1: f64, l2: f64) -> (f64, f64) {
    let (mut y, mut i, mut x1, mut x2) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let (mut sum_u, mut sum_e, mut peak) = (0.0, 0.0, 0.0_f64);
    for k in 0..2_000_000 {
        let n = if k == 0 { 1.0 } else { 0.0 };
        let measured = y + n;
        let e_meas = -measured; // reference at zero
        i += t * e_meas;
        let u = kp * e_meas + ki * i - x2;
        let innovation = measured - x1;
        x1 += t / b * (x2 + u) + l1 * innovation;
        x2 += l2 * innovation;
        sum_u += u.abs();
        sum_e += y.abs();
        y += t / b * u;
        let size = y.abs().max(i.abs()).max(x1.abs()).max(x2.abs() / b);
        peak = peak.max(size);
        if k > 10 && size < 1e-30 * peak {
            break;
        }
    }
    (sum_u, sum_e)
}

/// The hand-built loop is the running controller's: on the f64 configs,
/// its sums agree with the impulse response of `Adrc` itself.
#[test]
fn the_hand_built_loop_is_the_running_one() {
    for (cfg, t) in configs() {
        let cfg = unguarded(cfg);
        let running = Adrc::new(&cfg, t).unwrap();
        let (kp, ki) = (running.pi().kp(), running.pi().ki());
        let (l1, l2) = running.eso().discrete_gains();
        let (u, e) = hand_built_gains(cfg.inertia, kp, ki, t, l1, l2);
        let impulse = response(&cfg, t, 200_000, |k| if k == 0 { 1.0 } else { 0.0 });
        let sum_u: f64 = impulse.iter().map(|s| s.0.abs()).sum();
        let sum_e: f64 = impulse.iter().map(|s| s.1.abs()).sum();
        assert!((u - sum_u).abs() <= 1e-9 * u, "{cfg:?}: {u} vs {sum_u}");
        assert!((e - sum_e).abs() <= 1e-9 * e, "{cfg:?}: {e} vs {sum_e}");
    }
}

/// The f32 gains against the loop the f32 controller runs, with its f32
/// parameters taken exactly into f64: never below it. The reference's own
/// rounding (f64 sums over at most 2·10⁶ samples) is allowed for with
/// 1e-9 relative, far below an f32 ulp (6e-8).
fn f32_gains_cover(cfg: &AdrcConfig<f32>, t: f32) -> Result<(), String> {
    let gains = cfg.noise_gains(t).map_err(|e| e.to_string())?;
    let running = Adrc::new(cfg, t).map_err(|e| e.to_string())?;
    let f = f64::from;
    let (l1, l2) = running.eso().discrete_gains();
    let (u, e) = hand_built_gains(
        f(cfg.inertia),
        f(running.pi().kp()),
        f(running.pi().ki()),
        f(t),
        f(l1),
        f(l2),
    );
    let (gu, ge) = (f(gains.input), f(gains.error));
    if gu < u * (1.0 - 1e-9) || ge < e * (1.0 - 1e-9) {
        return Err(format!(
            "{cfg:?} at {t}: input {gu} (true {u}), error {ge} (true {e})"
        ));
    }
    Ok(())
}

fn bandwidth32(b: f32, wc: f32, wo: f32, d: Discretization) -> AdrcConfig<f32> {
    AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization: d,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    }
}

#[test]
fn f32_gains_are_never_below_the_f32_loop() {
    // a slow loop whose Φ_d − I loses four digits when Φ_d is rounded to f32
    let cfg = bandwidth32(
        0.510_373_95,
        0.053_316_08,
        0.053_316_08,
        Discretization::ForwardEuler,
    );
    f32_gains_cover(&cfg, 0.006_063_498).unwrap();
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    #[test]
    fn f32_gains_cover_random_f32_loops(
        log_b in -1.5_f64..2.0,
        log_t in -3.0_f64..-1.5,
        log_wct in -2.5_f64..-0.5,
        ratio in 1.0_f64..8.0,
        zoh in proptest::bool::ANY,
    ) {
        let t = 10f64.powf(log_t) as f32;
        let wc = 10f64.powf(log_wct) / f64::from(t);
        let wo = wc * ratio;
        let d = if zoh {
            Discretization::ZeroOrderHold
        } else {
            Discretization::ForwardEuler
        };
        let cfg = bandwidth32(10f64.powf(log_b) as f32, wc as f32, wo as f32, d);
        // loops the controller refuses (an unstable recursion) are not asked
        proptest::prop_assume!(Adrc::new(&cfg, t).is_ok() && cfg.noise_gains(t).is_ok());
        let covered = f32_gains_cover(&cfg, t);
        proptest::prop_assert!(covered.is_ok(), "{:?}", covered);
    }
}
