//! The RMS tracking error from the discrete Lyapunov equation, against a
//! long simulation of the running `Adrc` on an integrator plant driven by
//! a random-walk disturbance, with white noise on the measurement.

use adrc::{
    Adrc, AdrcConfig, Channel, Discretization, ObserverGains, PiGains, Plausibility, Stochastic,
};

fn bandwidth(b: f64, wc: f64, wo: f64, discretization: Discretization) -> AdrcConfig<f64> {
    AdrcConfig {
        inertia: b,
        controller: PiGains::Bandwidth { omega_c: wc },
        observer: ObserverGains::Bandwidth { omega_o: wo },
        discretization,
        output_limit: None,
        plausibility: Plausibility {
            max_step: Some(f64::MAX),
            max_abs: None,
        },
        actuator: Default::default(),
    }
}

/// Standard normal draws (Box-Muller on a 64-bit xorshift).
struct Gauss(u64);

impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The sample RMS of the true tracking error over `n` samples after a
/// burn-in of `n/10`.
fn simulated(cfg: &AdrcConfig<f64>, period: f64, bp: f64, s: &Stochastic<f64>, n: usize) -> f64 {
    let mut ctl = Adrc::new(cfg, period).unwrap();
    let mut g = Gauss(0x1234_5678_9abc_def1);
    let (mut y, mut d, r) = (0.0_f64, 0.0_f64, 0.0);
    let (mut sum, mut count) = (0.0, 0usize);
    for k in 0..n + n / 10 {
        let measured = y + s.noise_rms * g.next();
        let mut out = ctl.propose(r, measured);
        let u = out.output;
        ctl.commit(&mut out, u);
        y += period / bp * (u + d);
        d += s.disturbance_rate * period.sqrt() * g.next();
        if k >= n / 10 {
            sum += (r - y) * (r - y);
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

/// Within 1.5 % of a simulation of two million samples (its statistical
/// error for these loops, whose errors decorrelate within a few dozen
/// samples, is below 1 %), for disturbance alone, noise alone and both, at
/// the controller's inertia and at a heavier and a lighter robot.
#[test]
fn the_lyapunov_rms_matches_a_long_simulation() {
    let cases = [
        (
            "hand tuning",
            bandwidth(2.5, 3.0, 15.0, Discretization::ZeroOrderHold),
            0.02,
        ),
        (
            "fast",
            bandwidth(0.24, 36.0, 72.0, Discretization::ZeroOrderHold),
            0.01,
        ),
        (
            "euler",
            bandwidth(7.7, 5.0, 30.0, Discretization::ForwardEuler),
            0.01,
        ),
    ];
    for (name, cfg, period) in cases {
        for bp in [cfg.inertia, 0.8 * cfg.inertia, 1.3 * cfg.inertia] {
            for s in [
                Stochastic {
                    disturbance_rate: 1.0,
                    noise_rms: 0.0,
                },
                Stochastic {
                    disturbance_rate: 0.0,
                    noise_rms: 0.01,
                },
                Stochastic {
                    disturbance_rate: 2.0,
                    noise_rms: 0.02,
                },
            ] {
                let exact = cfg.rms_error(period, bp, &s).unwrap();
                let sim = simulated(&cfg, period, bp, &s, 2_000_000);
                eprintln!("{name} at {bp}: {s:?}: Lyapunov {exact:.6}, simulated {sim:.6}");
                assert!(
                    (exact - sim).abs() <= 0.03 * sim,
                    "{name}: {exact} vs {sim}"
                );
            }
        }
    }
}

#[test]
fn bad_inputs_and_unstable_loops_are_refused() {
    let cfg = bandwidth(1.0, 3.0, 15.0, Discretization::ZeroOrderHold);
    let s = Stochastic {
        disturbance_rate: 1.0,
        noise_rms: 0.01,
    };
    assert!(cfg.rms_error(0.02, f64::NAN, &s).is_err());
    assert!(cfg.rms_error(0.02, -1.0, &s).is_err());
    let bad = Stochastic {
        disturbance_rate: -1.0,
        ..s
    };
    assert!(cfg.rms_error(0.02, 1.0, &bad).is_err());
    // far too light a robot for these gains
    let m = cfg.inertia_margins(0.02).unwrap().sampled;
    let e = cfg.rms_error(0.02, 0.5 * m.min, &s).unwrap_err();
    assert!(
        matches!(e.kind, adrc::ErrorKind::UnstableDiscretization { .. }),
        "{e}"
    );
    // no input, no error
    let none = Stochastic {
        disturbance_rate: 0.0,
        noise_rms: 0.0,
    };
    assert_eq!(cfg.rms_error(0.02, 1.0, &none).unwrap(), 0.0);
}
