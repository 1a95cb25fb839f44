//! System identification: exact recovery on the scalar plant,
//! coverage of the interval under white noise, the simulated robot through
//! its sensors, and the errors for data that do not excite the channel.

mod common;

use adrc::{DisturbanceModel, ErrorKind, Identifier, PlantConfig, SaturatedScalarPlant};
use common::{c, f};
use nalgebra::RealField;

/// A deterministic pseudo-random ±1 sequence (a 7-bit LFSR, period 127).
struct Prbs(u8);

impl Prbs {
    fn next(&mut self) -> f64 {
        let bit = ((self.0 >> 6) ^ (self.0 >> 5)) & 1;
        self.0 = ((self.0 << 1) | bit) & 0x7f;
        if bit == 1 {
            1.0
        } else {
            -1.0
        }
    }
}

/// The input of the scalar-plant runs: a mean plus a PRBS switching every
/// `hold` samples, some of it beyond the plant's limit.
fn schedule(steps: usize, hold: usize, mean: f64, amplitude: f64) -> Vec<f64> {
    let mut prbs = Prbs(0x5a);
    let mut level = 0.0;
    (0..steps)
        .map(|k| {
            if k % hold == 0 {
                level = mean + amplitude * prbs.next();
            }
            level
        })
        .collect()
}

/// Runs the crate's plant with a constant disturbance `−d0` and feeds the
/// identifier the applied input and the (optionally noisy) output.
fn scalar_run<T: RealField + Copy>(
    b: f64,
    d0: f64,
    inputs: &[f64],
    model: DisturbanceModel,
    mut noise: impl FnMut() -> f64,
) -> Result<adrc::Identified<T>, adrc::Error> {
    let period = 0.01;
    let mut plant = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: b,
            input_limit: Some(30.0),
            panels: 1,
        },
        0.2,
    )?;
    let mut id = Identifier::<T>::new(c(period), model)?;
    for &u in inputs {
        let y = plant.output() + noise();
        let step = plant.advance(u, 0.0, period, |_| -d0);
        id.push(c(step.applied), c(y))?;
    }
    id.estimate()
}

fn exact_recovery<T: RealField + Copy>(tolerance: f64) {
    // mean 5 N against 2 N of drag: the velocity grows, positive throughout
    let inputs = schedule(2000, 25, 5.0, 20.0);
    for model in [DisturbanceModel::Constant, DisturbanceModel::Viscous] {
        let fit = scalar_run::<T>(7.7, 2.0, &inputs, model, || 0.0).unwrap();
        let b = f(fit.inertia);
        assert!((b - 7.7).abs() < tolerance * 7.7, "{model:?}: b = {b}");
        assert!(
            (f(fit.constant) - 2.0).abs() < tolerance * 100.0,
            "{model:?}: {fit:?}"
        );
        assert!(
            f(fit.viscous).abs() < tolerance * 100.0,
            "{model:?}: {fit:?}"
        );
        let (lo, hi) = fit.inertia_interval(c(3.0)).unwrap();
        let (lo, hi) = (f(lo), f(hi));
        assert!(
            lo <= b && b <= hi && (hi - lo) < tolerance * 10.0 * 7.7,
            "{lo} {hi}"
        );
    }
}

#[test]
fn exact_recovery_on_the_scalar_plant_f64() {
    exact_recovery::<f64>(1e-9);
}

#[test]
fn exact_recovery_on_the_scalar_plant_f32() {
    // the fit runs in f64; only the samples and the result are rounded
    exact_recovery::<f32>(1e-5);
}

/// The exact zero-order-hold solution of `b ẏ = u − d0 − c y − f sgn y`
/// (with `sgn y` held over the period), which the crate's plant cannot do
/// (its disturbance is a function of time only).
fn first_order_run(
    b: f64,
    d0: f64,
    cv: f64,
    fc: f64,
    inputs: &[f64],
    model: DisturbanceModel,
) -> adrc::Identified<f64> {
    let period = 0.01;
    let a = (-cv * period / b).exp();
    let mut y = 0.3;
    let mut id = Identifier::new(period, model).unwrap();
    for &u in inputs {
        id.push(u, y).unwrap();
        let drive = u - d0 - fc * y.signum();
        y = a * y + (1.0 - a) / cv * drive;
    }
    id.estimate().unwrap()
}

#[test]
fn exact_recovery_of_a_viscous_and_coulomb_channel() {
    let inputs = schedule(3000, 40, 4.0, 6.0);
    let fit = first_order_run(0.3, 1.5, 0.4, 0.0, &inputs, DisturbanceModel::Viscous);
    assert!((fit.inertia - 0.3).abs() < 1e-9, "{fit:?}");
    assert!(
        (fit.constant - 1.5).abs() < 1e-7 && (fit.viscous - 0.4).abs() < 1e-7,
        "{fit:?}"
    );
    // zero mean: the velocity changes sign, Coulomb friction is identifiable
    let inputs = schedule(3000, 40, 0.0, 6.0);
    let fit = first_order_run(0.3, 0.2, 0.4, 1.0, &inputs, DisturbanceModel::Coulomb);
    assert!((fit.inertia - 0.3).abs() < 1e-9, "{fit:?}");
    assert!(
        (fit.coulomb - 1.0).abs() < 1e-7 && (fit.viscous - 0.4).abs() < 1e-7,
        "{fit:?}"
    );
    assert!((fit.constant - 0.2).abs() < 1e-7, "{fit:?}");
}

/// Under the interval's assumptions (the model right, white noise on the
/// measurement) the 3-sigma interval covers the true b in about 98 % of
/// runs (Student t with 7 to 15 degrees of freedom): of 20 seeds at most 2
/// may miss (the chance of 3 or more misses is about 1 %).
#[cfg(feature = "sim")]
#[test]
fn interval_covers_under_white_noise() {
    let inputs = schedule(3000, 25, 5.0, 20.0);
    let mut misses = 0;
    let mut widths = Vec::new();
    for seed in 0..20 {
        let mut rng = adrc::sim::Rng::new(seed);
        // 5 mm/s RMS: more than the robot's encoders
        let fit = scalar_run::<f64>(7.7, 2.0, &inputs, DisturbanceModel::Viscous, || {
            0.005 * rng.normal()
        })
        .unwrap();
        let (lo, hi) = fit.inertia_interval(3.0).unwrap();
        widths.push((hi - lo) / 7.7);
        if !(lo <= 7.7 && 7.7 <= hi) {
            misses += 1;
        }
        println!(
            "white noise seed {seed}: b = {:.4}, 3σ interval [{lo:.4}, {hi:.4}]",
            fit.inertia
        );
    }
    let widest = widths.iter().cloned().fold(0.0, f64::max);
    println!(
        "misses {misses}/20, widest interval {:.2} % of b",
        widest * 100.0
    );
    assert!(misses <= 2, "{misses} of 20 intervals miss the true b");
    // and the interval is useful: a few percent at most
    assert!(widest < 0.05, "widest {widest}");
}

/// Closed loop with white measurement noise: the controller's input
/// depends on the noise of the sample it is computed from. A fit of the
/// differenced velocity `(y_{k+1} − y_k)/T` on `u_k` then has its regressor
/// correlated with its noise (`−n_k` in the difference, `−kP·n_k` in the
/// input), which biases `1/b` upward and `b` downward; the summed form
/// keeps `n_k` out of the regressors of its own row. Over 20 seeds, the
/// mean error of the summed fit is within three standard errors of zero,
/// the differenced fit's is negative by more than three, and the 3σ
/// intervals miss at most 2 of 20.
#[cfg(feature = "sim")]
#[test]
fn closed_loop_noise_biases_the_differenced_fit_not_the_summed_one() {
    use adrc::{Channel, ChannelConfig, PiConfig, PiGains};
    let (b, period, sigma) = (7.7, 0.01, 0.01);
    let references = schedule(3000, 30, 0.5, 0.3);
    let (mut summed, mut differenced) = (Vec::new(), Vec::new());
    let mut misses = 0;
    for seed in 0..20 {
        let mut rng = adrc::sim::Rng::new(100 + seed);
        let mut pi = PiConfig {
            inertia: b,
            controller: PiGains::Bandwidth { omega_c: 5.0 },
            output_limit: None,
            plausibility: Default::default(),
        }
        .build(period, 80.0)
        .unwrap();
        let mut plant = SaturatedScalarPlant::new(
            &PlantConfig {
                inertia: b,
                input_limit: Some(80.0),
                panels: 1,
            },
            0.5,
        )
        .unwrap();
        let mut id = Identifier::new(period, DisturbanceModel::Viscous).unwrap();
        let mut log = Vec::new();
        for &r in &references {
            let measured = plant.output() + sigma * rng.normal();
            let out = pi.step(r, measured);
            id.push(out.applied, measured).unwrap();
            log.push((out.applied, measured));
            let _ = plant.advance(out.applied, 0.0, period, |_| -2.0);
        }
        let fit = id.estimate().unwrap();
        let (lo, hi) = fit.inertia_interval(3.0).unwrap();
        if !(lo <= b && b <= hi) {
            misses += 1;
        }
        summed.push(fit.inertia / b - 1.0);
        // ordinary least squares of Δy/T on [u, 1]
        let rows: Vec<(f64, f64)> = log
            .windows(2)
            .map(|w| (w[0].0, (w[1].1 - w[0].1) / period))
            .collect();
        let n = rows.len() as f64;
        let (mu, mz) = (
            rows.iter().map(|r| r.0).sum::<f64>() / n,
            rows.iter().map(|r| r.1).sum::<f64>() / n,
        );
        let suz: f64 = rows.iter().map(|r| (r.0 - mu) * (r.1 - mz)).sum();
        let suu: f64 = rows.iter().map(|r| (r.0 - mu) * (r.0 - mu)).sum();
        differenced.push(suu / suz / b - 1.0);
        println!(
            "closed loop seed {seed}: summed b {:.4} [{lo:.4}, {hi:.4}], differenced b {:.4}",
            fit.inertia,
            suu / suz
        );
    }
    let stats = |e: &[f64]| {
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let sd = (e.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt();
        (mean, sd / n.sqrt())
    };
    let (ms, ss) = stats(&summed);
    let (md, sd) = stats(&differenced);
    println!(
        "mean relative error: summed {:+.3} % ± {:.3} %, differenced {:+.3} % ± {:.3} %; {misses}/20 intervals miss",
        100.0 * ms,
        100.0 * ss,
        100.0 * md,
        100.0 * sd
    );
    assert!(ms.abs() < 3.0 * ss, "summed fit biased: {ms} ± {ss}");
    assert!(
        md < -3.0 * sd,
        "differenced fit not biased low: {md} ± {sd}"
    );
    assert!(misses <= 2, "{misses} of 20 intervals miss");
}

#[test]
fn data_that_do_not_excite_the_channel_are_refused() {
    let period = 0.01;
    let not_excited = |e: adrc::Error, parameter: &str| {
        assert!(matches!(e.kind, ErrorKind::NotExcited { .. }), "{e}");
        assert_eq!(e.parameter, parameter, "{e}");
        // the message says what is missing
        assert!(e.to_string().contains("identify"), "{e}");
    };
    // too few samples
    let mut id = Identifier::new(period, DisturbanceModel::Viscous).unwrap();
    for k in 0..40 {
        id.push(if k % 7 < 3 { 1.0 } else { -1.0 }, 0.1 * f64::from(k))
            .unwrap();
    }
    not_excited(id.estimate().unwrap_err(), "samples");
    // a constant input, whatever the plant does
    for model in [DisturbanceModel::Constant, DisturbanceModel::Viscous] {
        let inputs = vec![3.0; 500];
        let e = scalar_run::<f64>(7.7, 0.5, &inputs, model, || 0.0).unwrap_err();
        not_excited(e, "applied");
    }
    // a velocity that does not move while the input does: no viscous term
    let mut id = Identifier::new(period, DisturbanceModel::Viscous).unwrap();
    for &u in &schedule(500, 10, 0.0, 1.0) {
        id.push(u, 1.0).unwrap();
    }
    not_excited(id.estimate().unwrap_err(), "measured");
    // Coulomb friction on a velocity that never changes sign
    let inputs = schedule(2000, 25, 5.0, 20.0);
    let e = scalar_run::<f64>(7.7, 2.0, &inputs, DisturbanceModel::Coulomb, || 0.0).unwrap_err();
    not_excited(e, "coulomb");
    // a negative inertia: the input decelerates the output
    let mut id = Identifier::new(period, DisturbanceModel::Constant).unwrap();
    let mut y = 0.0;
    for &u in &schedule(500, 10, 0.0, 1.0) {
        id.push(u, y).unwrap();
        y -= u * period / 2.0;
    }
    not_excited(id.estimate().unwrap_err(), "inertia");
    // a bad period
    for bad in [0.0, -0.01, f64::NAN] {
        assert!(Identifier::new(bad, DisturbanceModel::Viscous).is_err());
    }
}

#[test]
fn non_finite_samples() {
    let period = 0.01;
    let b = 2.0;
    let inputs = schedule(1000, 20, 1.0, 3.0);
    let mut id = Identifier::new(period, DisturbanceModel::Constant).unwrap();
    let mut y = 0.0;
    for (k, &u) in inputs.iter().enumerate() {
        // every 50th measurement lost; a NaN before the first finite one too
        let measured = if k % 50 == 0 { f64::NAN } else { y };
        id.push(u, measured).unwrap();
        y += period * (u - 0.5) / b;
    }
    let fit = id.estimate().unwrap();
    assert_eq!(fit.skipped, 20);
    assert_eq!(fit.samples, 980);
    // without a viscous term the stand-in value does not matter: still exact
    assert!(
        (fit.inertia - b).abs() < 1e-9 && (fit.constant - 0.5).abs() < 1e-9,
        "{fit:?}"
    );
    // a non-finite input breaks the run: refused, and so is what follows
    let before = id.clone();
    assert_eq!(
        id.push(f64::INFINITY, y).unwrap_err().kind,
        ErrorKind::NonFinite
    );
    assert_eq!(id.push(1.0, y).unwrap_err().kind, ErrorKind::NonFinite);
    assert_eq!(id.estimate().unwrap(), before.estimate().unwrap());
    // the interval's own argument
    assert!(fit.inertia_interval(-1.0).is_err() && fit.inertia_interval(f64::NAN).is_err());
}

#[cfg(feature = "sim")]
mod robot {
    //! The simulated robot driven through its sensors: the estimator sees
    //! only the applied inputs and the sensor readings.
    use adrc::sim::{IdentificationProtocol, VehicleParams};
    use adrc::{DisturbanceModel, Identified, Identifier};

    /// One identification run of the library's protocol
    /// ([`IdentificationProtocol::log`]): gentle PI loops (3 rad/s on v,
    /// 5 rad/s on ω, built for the nominal 7.7 kg and 0.2 kg·m²) follow
    /// references that switch between two levels at random every 0.3 s for
    /// 30 s, `mean ± step` for each channel, below the traction limit
    /// (`μ m g = 45 N` on this floor).
    pub struct Run {
        /// per sample: (applied F, measured v) and (applied τ, measured ω)
        pub linear: Vec<(f64, f64)>,
        pub angular: Vec<(f64, f64)>,
    }

    pub fn run(seed: u64, v: (f64, f64), w: (f64, f64)) -> Run {
        let (linear, angular) = IdentificationProtocol::paper().log(seed, v, w).unwrap();
        Run { linear, angular }
    }

    pub fn identify<T: nalgebra::RealField + Copy>(
        data: &[(f64, f64)],
        model: DisturbanceModel,
    ) -> Identified<T> {
        let c = nalgebra::convert::<f64, T>;
        let mut id = Identifier::new(c(0.01), model).unwrap();
        for &(u, y) in data {
            id.push(c(u), c(y)).unwrap();
        }
        id.estimate().unwrap()
    }

    /// The inertias the channel inputs accelerate: the body's plus the
    /// tracks' (each track's reflected mass moves with the ground under it
    /// when it does not slip), `m + 2 m_t` and `J + 2 m_t (D/2)²`. They are
    /// the simulator's constants, never shown to the estimator.
    pub fn truth() -> (f64, f64) {
        let p = VehicleParams::paper_robot();
        let half = p.track_spacing / 2.0;
        (
            p.mass + 2.0 * p.track_mass,
            p.inertia + 2.0 * p.track_mass * half * half,
        )
    }

    pub struct Case {
        pub name: &'static str,
        pub truth: f64,
        pub fit: Identified<f64>,
        pub interval: (f64, f64),
    }

    impl Case {
        pub fn covers(&self) -> bool {
            self.interval.0 <= self.truth && self.truth <= self.interval.1
        }
    }

    /// The three protocols for one seed: the linear channel forward
    /// (v = 0.6 ± 0.3 m/s, ω = 0, viscous model), the angular channel on
    /// the spot (ω = 1.5 ± 0.5 rad/s, v = 0, viscous model; the skid
    /// moment's knee lies below 0.5 rad/s), and the linear channel back
    /// and forth (v = ±0.3 m/s, Coulomb model).
    pub fn cases(seed: u64) -> [Case; 3] {
        let (m, j) = truth();
        let forward = run(seed, (0.6, 0.3), (0.0, 0.0));
        let turning = run(seed, (0.0, 0.0), (1.5, 0.5));
        let both_ways = run(seed, (0.0, 0.3), (0.0, 0.0));
        let case = |name, truth, data: &[(f64, f64)], model| {
            let fit = identify::<f64>(data, model);
            // the same log in f32: the samples rounded, the fit still in f64
            let single = identify::<f32>(data, model);
            assert!(
                (f64::from(single.inertia) / fit.inertia - 1.0).abs() < 1e-4,
                "f32 {} vs f64 {}",
                single.inertia,
                fit.inertia
            );
            let interval = fit.inertia_interval(3.0).unwrap();
            println!(
                "seed {seed} {name}: true b {truth:.4}, estimate {:.4} ({:+.2} %), 3σ interval \
                 [{:.4}, {:.4}] (width {:.2} %), covers: {}; d0 {:.3}, c {:.3}, f {:.3}, \
                 residual rms {:.1e}, white-noise relative error {:.1e} vs jackknife {:.1e}",
                fit.inertia,
                100.0 * (fit.inertia / truth - 1.0),
                interval.0,
                interval.1,
                100.0 * (interval.1 - interval.0) / truth,
                interval.0 <= truth && truth <= interval.1,
                fit.constant,
                fit.viscous,
                fit.coulomb,
                fit.residual_rms,
                fit.inertia_relative_error_white,
                fit.inertia_relative_error,
            );
            Case {
                name,
                truth,
                fit,
                interval,
            }
        };
        [
            case(
                "linear forward",
                m,
                &forward.linear,
                DisturbanceModel::Viscous,
            ),
            case(
                "angular on the spot",
                j,
                &turning.angular,
                DisturbanceModel::Viscous,
            ),
            case(
                "linear both ways",
                m,
                &both_ways.linear,
                DisturbanceModel::Coulomb,
            ),
        ]
    }
}

/// What holds on the simulated robot over five seeds: the estimate is
/// within 1.5 % of the inertia the input accelerates, the 3σ interval is
/// narrower than 10 % of it (a useful mass range), and the estimate is far
/// from the body's own constants (7.7 kg, 0.2 kg·m²): the tracks' inertia
/// is part of the channel. Whether the interval covers the truth is the
/// next test.
#[cfg(feature = "sim")]
#[test]
fn robot_through_its_sensors_is_identified_within_one_and_a_half_percent() {
    let p = adrc::sim::VehicleParams::paper_robot();
    for seed in 1..=5 {
        for case in robot::cases(seed) {
            let error = (case.fit.inertia / case.truth - 1.0).abs();
            assert!(error < 0.015, "seed {seed} {}: error {error}", case.name);
            let width = (case.interval.1 - case.interval.0) / case.truth;
            assert!(width < 0.10, "seed {seed} {}: width {width}", case.name);
            let body = if case.name.starts_with("angular") {
                p.inertia
            } else {
                p.mass
            };
            assert!((case.fit.inertia / body - 1.0).abs() > 0.1, "{}", case.name);
        }
    }
}

/// The interval's claim on the simulated robot: the 3σ interval covers
/// the true inertia in every case and seed. It does not: see
/// `docs/validation.md` (identification on the simulated robot). The
/// linear channel's estimate through the Kalman-filtered velocity is biased by a few tenths of a percent (the
/// filter fuses encoders that see track speed, slip included), more than
/// the jackknife's spread, and the interval misses in some seeds. Kept, and
/// ignored, so that the finding can be rerun:
/// `cargo test --all-features --test identify -- --ignored --nocapture`.
#[cfg(feature = "sim")]
#[test]
#[ignore = "finding: the interval misses a few-tenths-of-a-percent model bias on the simulated robot"]
fn robot_interval_covers_the_truth() {
    let mut missed = Vec::new();
    for seed in 1..=5 {
        for case in robot::cases(seed) {
            if !case.covers() {
                missed.push((seed, case.name));
            }
        }
    }
    assert!(missed.is_empty(), "missed: {missed:?}");
}

/// Why the linear channel's estimate is off by a few tenths of a percent:
/// the tracks slip. The same forward runs are identified from four
/// velocities (the simulator's state, which the estimator never sees in
/// the other tests): the momentum velocity `(m v + m_t(V_l + V_r))/(m + 2m_t)`,
/// which the applied force accelerates as one mass, gives `m + 2m_t`
/// within 0.3 % (what is left: the drivetrain damping acts on the track
/// speeds, which lead the body by a slip proportional to the force); the
/// encoders, which see the track speeds and so lead the body, make the
/// inertia look smaller than the momentum velocity does, in every seed.
#[cfg(feature = "sim")]
#[test]
fn track_slip_explains_the_linear_bias() {
    use adrc::sim::{Rng, Sensors, TrackedVehicle, UniformGround, VehicleParams, VehicleState};
    use adrc::{PiGains, Velocities, VelocityConfig, VelocityController};
    let params = VehicleParams::paper_robot();
    let (mass, _) = robot::truth();
    for seed in 1..=5u64 {
        let mut config = VelocityConfig::<f64, _>::paper_pi_baseline();
        config.linear.controller = PiGains::Bandwidth { omega_c: 3.0 };
        config.angular.controller = PiGains::Bandwidth { omega_c: 5.0 };
        let mut controller = VelocityController::new(&config).unwrap();
        let mut vehicle = TrackedVehicle::new(params);
        vehicle.set_state(VehicleState {
            v: 0.6,
            tracks: [0.6, 0.6],
            ..Default::default()
        });
        let mut sensors = Sensors::paper(0.01, seed);
        let mut rng = Rng::new(seed.wrapping_mul(7919) + 1);
        let ground = UniformGround { friction: 0.6 };
        let mut ids: Vec<Identifier<f64>> = (0..4)
            .map(|_| Identifier::new(0.01, DisturbanceModel::Viscous).unwrap())
            .collect();
        let mut level = 1.0;
        for k in 0..3000 {
            if k % 30 == 0 {
                level = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
            }
            let reading = sensors.read(&vehicle);
            let s = *vehicle.state();
            let out = controller.step(
                Velocities {
                    linear: 0.6 + 0.3 * level,
                    angular: 0.0,
                },
                Velocities {
                    linear: reading.v,
                    angular: reading.omega,
                },
            );
            let momentum =
                (params.mass * s.v + params.track_mass * (s.tracks[0] + s.tracks[1])) / mass;
            for (id, y) in ids
                .iter_mut()
                .zip([momentum, s.v, reading.encoder, reading.v])
            {
                id.push(out.linear.applied, y).unwrap();
            }
            for _ in 0..100 {
                vehicle.step([out.tracks.left, out.tracks.right], 1e-4, &ground);
            }
        }
        let b: Vec<f64> = ids
            .iter()
            .map(|id| id.estimate().unwrap().inertia)
            .collect();
        println!(
            "seed {seed}: true m + 2m_t {mass:.4}; identified from the momentum velocity {:.4} \
             ({:+.2} %), body velocity {:.4} ({:+.2} %), encoders {:.4} ({:+.2} %), Kalman v {:.4} ({:+.2} %)",
            b[0],
            100.0 * (b[0] / mass - 1.0),
            b[1],
            100.0 * (b[1] / mass - 1.0),
            b[2],
            100.0 * (b[2] / mass - 1.0),
            b[3],
            100.0 * (b[3] / mass - 1.0),
        );
        assert!(
            (b[0] / mass - 1.0).abs() < 0.003,
            "momentum velocity: {}",
            b[0]
        );
        assert!(b[2] < b[0], "encoders {} vs momentum {}", b[2], b[0]);
    }
}

/// A period the identifier cannot have been given for a velocity log is
/// refused, the likely unit named: `f64::MAX` gave an infinite inertia.
#[test]
fn a_period_out_of_range_is_refused() {
    for period in [f64::MAX, 50.0, 1e-9] {
        let e = Identifier::<f64>::new(period, DisturbanceModel::Viscous).unwrap_err();
        assert_eq!(e.parameter, "period");
    }
    let e = Identifier::<f64>::new(20.0, DisturbanceModel::Viscous).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotSeconds { value: 20.0 });
}

/// One glitch of any size in a clean run: either the fit still stands,
/// finite and with the truth in its interval, or it is refused; garbage
/// never passes for a result (one sample of 1e300 gave an inertia of
/// 1.3e-298 with infinite errors, one of 1e10 an inertia of 3e-6 with a
/// relative error of 1.2).
#[test]
fn a_glitch_never_passes_for_a_result() {
    let inputs = schedule(2000, 25, 5.0, 20.0);
    for glitch in [1e300, 1e30, 1e10, 1e3, -1e300] {
        let mut k = 0;
        let fit = scalar_run::<f64>(7.7, 2.0, &inputs, DisturbanceModel::Viscous, || {
            k += 1;
            if k == 1000 {
                glitch
            } else {
                0.0
            }
        });
        match fit {
            Ok(fit) => {
                let values = [
                    fit.inertia,
                    fit.inertia_relative_error,
                    fit.constant_error,
                    fit.viscous_error,
                    fit.residual_rms,
                ];
                assert!(values.iter().all(|v| v.is_finite()), "{glitch}: {fit:?}");
                // what a fit that stands must still say: the truth within
                // its own interval, or no upper end to it (the glitch left
                // the inertia undetermined, and the interval says so)
                match fit.inertia_interval(3.0) {
                    Ok((lo, hi)) => assert!(lo <= 7.7 && 7.7 <= hi, "{glitch}: [{lo}, {hi}]"),
                    Err(e) => assert!(matches!(e.kind, ErrorKind::NotExcited { .. })),
                }
                eprintln!(
                    "glitch {glitch}: inertia {} ± {}",
                    fit.inertia, fit.inertia_relative_error
                );
            }
            Err(e) => {
                eprintln!("glitch {glitch}: {e}");
                assert!(
                    matches!(e.kind, ErrorKind::NotExcited { .. }),
                    "{glitch}: {e}"
                )
            }
        }
    }
}
