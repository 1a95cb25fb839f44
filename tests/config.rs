//! The configuration traps a new user met, each now refused or impossible:
//! the inertia named for what it is, unknown fields refused (JSON and TOML),
//! one name for the sprocket, one period, channel limits from the mixer,
//! errors in the user's words, faulted samples that cannot pass for real
//! ones, and a README and guides that render as crate docs.

use adrc::{
    AdrcConfig, Channel, Discretization, ErrorKind, MixerConfig, ObserverGains, Pi, PiConfig,
    PiGains, Velocities, VelocityConfig, VelocityController,
};

/// A 45 kg robot at 50 Hz, tuned by bandwidth, as a user writes it.
#[cfg(feature = "serde")]
const ROBOT_JSON: &str = r#"{
  "period": 0.02,
  "angular": {
    "inertia": 2.5,
    "controller": { "bandwidth": { "omega_c": 3.0 } },
    "observer": { "bandwidth": { "omega_o": 15.0 } }
  },
  "linear": {
    "inertia": 45.0,
    "controller": { "bandwidth": { "omega_c": 3.0 } },
    "observer": { "bandwidth": { "omega_o": 15.0 } },
    "discretization": "forward_euler"
  },
  "mixer": { "sprocket_diameter": 0.15, "track_spacing": 0.5, "torque_limit": 20.0 }
}"#;

#[cfg(feature = "serde")]
fn json(text: &str) -> Result<VelocityConfig<f64>, String> {
    serde_json::from_str(text).map_err(|e| e.to_string())
}

#[cfg(feature = "serde")]
fn toml(text: &str) -> Result<VelocityConfig<f64>, String> {
    ::toml::from_str(text).map_err(|e| e.to_string())
}

/// The same robot in TOML.
#[cfg(feature = "serde")]
const ROBOT_TOML: &str = r#"
period = 0.02

[angular]
inertia = 2.5
controller = { bandwidth = { omega_c = 3.0 } }
observer = { bandwidth = { omega_o = 15.0 } }

[linear]
inertia = 45.0
controller = { bandwidth = { omega_c = 3.0 } }
observer = { bandwidth = { omega_o = 15.0 } }
discretization = "forward_euler"

[mixer]
sprocket_diameter = 0.15
track_spacing = 0.5
torque_limit = 20.0
"#;

#[cfg(feature = "serde")]
#[test]
fn the_robot_loads_from_json_and_toml_with_documented_defaults() {
    let from_json = json(ROBOT_JSON).unwrap();
    assert_eq!(toml(ROBOT_TOML).unwrap(), from_json);
    // left out: the angular discretization, both output limits, the policy,
    // the conditioning
    assert_eq!(
        from_json.angular.discretization,
        Discretization::ZeroOrderHold
    );
    assert_eq!(
        from_json.linear.discretization,
        Discretization::ForwardEuler
    );
    assert_eq!(from_json.angular.output_limit, None);
    assert_eq!(from_json.mixer.policy, adrc::SaturationPolicy::PerTrack);
    assert_eq!(from_json.conditioning, Default::default());
    VelocityController::new(&from_json).unwrap();
}

/// Trap 1: `b` was the inertia while the peers' `b0` is its inverse. The
/// field is now `inertia`; the old name is refused, not silently read.
#[cfg(feature = "serde")]
#[test]
fn the_input_gain_is_called_inertia_and_b_is_refused() {
    let old = ROBOT_JSON.replacen("\"inertia\": 45.0", "\"b\": 45.0", 1);
    let err = json(&old).unwrap_err();
    assert!(err.contains("unknown field `b`"), "{err}");
    // the peers' b0 = 1/m maps by inversion, documented on the field
    let b0 = 1.0 / 45.0;
    let mut config = json(ROBOT_JSON).unwrap();
    config.linear.inertia = 1.0 / b0;
    assert_eq!(config, json(ROBOT_JSON).unwrap());
}

/// Trap 2: misspelled and unknown fields are errors naming the field, in
/// JSON and in TOML, at every level.
#[cfg(feature = "serde")]
#[test]
fn unknown_fields_are_refused_by_name() {
    for (from, to, field) in [
        ("\"discretization\"", "\"discretisation\"", "discretisation"),
        ("\"period\"", "\"rate_hz\"", "rate_hz"),
        (
            "\"torque_limit\": 20.0",
            "\"torque_limit\": 20.0, \"saturation_policy\": \"yaw_priority\"",
            "saturation_policy",
        ),
        (
            "\"omega_c\": 3.0",
            "\"omega_c\": 3.0, \"omega_o\": 1.0",
            "omega_o",
        ),
    ] {
        let text = ROBOT_JSON.replacen(from, to, 1);
        let err = json(&text).unwrap_err();
        assert!(
            err.contains(&format!("unknown field `{field}`")),
            "{field}: {err}"
        );
    }
    for (from, to, field) in [
        ("discretization =", "discretisation =", "discretisation"),
        ("period = 0.02", "period = 0.02\nrate_hz = 50", "rate_hz"),
        (
            "torque_limit = 20.0",
            "torque_limit = 20.0\nsaturation_policy = \"yaw_priority\"",
            "saturation_policy",
        ),
    ] {
        let text = ROBOT_TOML.replacen(from, to, 1);
        let err = toml(&text).unwrap_err();
        assert!(err.contains(field), "{field}: {err}");
    }
    // a conditioning section is checked as strictly
    let text = format!("{ROBOT_TOML}\n[conditioning]\ncommand_timeut = 0.5\n");
    assert!(toml(&text).unwrap_err().contains("command_timeut"));
    // an unknown variant is refused too
    let text = ROBOT_JSON.replacen("\"forward_euler\"", "\"euler\"", 1);
    assert!(json(&text).unwrap_err().contains("unknown variant `euler`"));
}

/// Trap 3: the mixer and the simulator speak of the sprocket diameter; the
/// old `track_height` is refused.
#[cfg(feature = "serde")]
#[test]
fn the_sprocket_is_one_diameter_everywhere() {
    let old = ROBOT_JSON.replacen("sprocket_diameter", "track_height", 1);
    assert!(json(&old)
        .unwrap_err()
        .contains("unknown field `track_height`"));
}

/// Trap 3, the simulator: its robot and the mixer built from its
/// parameters agree on the paper's channel limits.
#[cfg(feature = "sim")]
#[test]
fn the_simulator_and_the_mixer_agree_on_the_geometry() {
    let p = adrc::sim::VehicleParams::paper_robot();
    let mixer = adrc::TrackMixer::new(&MixerConfig {
        sprocket_diameter: p.sprocket_diameter,
        track_spacing: p.track_spacing,
        torque_limit: p.torque_limit,
        policy: Default::default(),
    })
    .unwrap();
    assert!((mixer.force_limit() - 83.33).abs() < 1e-9);
    assert!((mixer.torque_limit() - 24.17).abs() < 1e-9);
}

/// Trap 4: one period; channel limits default to the mixer's, a smaller one
/// may be set, a larger one is refused with the channel and the range.
#[test]
fn channel_limits_default_to_the_mixer_and_cannot_exceed_it() {
    let config = VelocityConfig::<f64>::paper_experiment();
    let controller = VelocityController::new(&config).unwrap();
    let mixer = controller.mixer();
    assert_eq!(controller.angular().output_limit(), mixer.torque_limit());
    assert_eq!(controller.linear().output_limit(), mixer.force_limit());
    assert_eq!(controller.angular().period(), controller.linear().period());

    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.angular.output_limit = Some(10.0);
    let controller = VelocityController::new(&config).unwrap();
    assert_eq!(controller.angular().output_limit(), 10.0);

    config.linear.output_limit = Some(100.0); // F_max is 83.33 N
    let err = VelocityController::new(&config).unwrap_err();
    assert_eq!(
        (err.channel, err.parameter),
        (Some("linear"), "output_limit")
    );
    let ErrorKind::OutOfRange { value, max, .. } = err.kind else {
        panic!("{err:?}")
    };
    assert_eq!(value, 100.0);
    assert!((max - 83.33).abs() < 1e-9);
}

/// Spectral radius of the PI loop sampled at `t` on the nominal plant, by
/// nalgebra's general eigensolver (independent of the crate's closed form).
fn pi_radius(b: f64, kp: f64, ki: f64, t: f64) -> f64 {
    let (p, q) = (t * kp / b, t * t * ki / b);
    let m = nalgebra::Matrix2::new(1.0 - q, t * (1.0 - p), -q / t, 1.0 - p);
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(0.0, f64::max)
}

/// Trap 5: a too-fast `omega_c` is reported as the parameter the user set,
/// with the channel and the bound accepted at this period; the bound is the
/// true stability boundary.
#[test]
fn a_too_fast_bandwidth_names_itself_and_its_bound() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.period = 0.02;
    config.angular.controller = PiGains::Bandwidth { omega_c: 60.0 };
    config.angular.discretization = Discretization::ZeroOrderHold;
    let err = VelocityController::new(&config).unwrap_err();
    assert_eq!(
        err.to_string(),
        "angular channel: `omega_c` = 60 makes the loop unstable at the sample period 0.02 s: \
         at this period it must be below 41.42"
    );
    let b = 0.2;
    for t in [0.001, 0.02, 0.1] {
        let max = 2.0 * (2f64.sqrt() - 1.0) / t;
        for (w, stable) in [(0.999 * max, true), (1.001 * max, false)] {
            assert_eq!(pi_radius(b, 2.0 * b * w, b * w * w, t) < 1.0, stable);
            let cfg = PiConfig {
                inertia: b,
                controller: PiGains::Bandwidth { omega_c: w },
                output_limit: None,
                plausibility: Default::default(),
            };
            assert_eq!(Pi::new(&cfg, t).is_ok(), stable, "omega_c {w} at {t}");
        }
    }
    // explicit gains: the gain named, and its bound, are the boundary too
    for (kp, ki) in [(45.0, 1.0), (15.0, 6e3), (0.5, 9e3), (5.0, 9e3)] {
        let t = 0.01;
        let cfg = PiConfig {
            inertia: b,
            controller: PiGains::Explicit { kp, ki },
            output_limit: None,
            plausibility: Default::default(),
        };
        let result = Pi::new(&cfg, t);
        assert_eq!(result.is_ok(), pi_radius(b, kp, ki, t) < 1.0, "{kp} {ki}");
        let err = result.unwrap_err();
        let ErrorKind::TooFastForPeriod { max, .. } = err.kind else {
            panic!("{err:?}")
        };
        let (kp2, ki2) = match err.parameter {
            "kp" => (0.999 * max, ki),
            "ki" => (kp, 0.999 * max),
            other => panic!("{other}"),
        };
        let inside = PiConfig {
            controller: PiGains::Explicit { kp: kp2, ki: ki2 },
            ..cfg
        };
        // just inside the bound for the named gain, the loop is stable,
        // unless the other gain alone is already too large
        if pi_radius(b, kp2, ki2, t) < 1.0 {
            assert!(Pi::new(&inside, t).is_ok(), "{err}");
        } else {
            assert_eq!(err.parameter, "kp");
        }
    }
}

/// The same for the observer: a too-fast `omega_o` with forward Euler.
#[test]
fn a_too_fast_observer_names_itself_and_its_bound() {
    let mut config = VelocityConfig::<f64>::paper_experiment();
    config.linear.observer = ObserverGains::Bandwidth { omega_o: 250.0 };
    let err = VelocityController::new(&config).unwrap_err();
    assert_eq!(
        err.to_string(),
        "linear channel: `omega_o` = 250 makes the loop unstable at the sample period 0.01 s: \
         at this period it must be below 200"
    );
    // the zero-order hold has no such limit
    config.linear.discretization = Discretization::ZeroOrderHold;
    VelocityController::new(&config).unwrap();
}

/// Trap 6: a faulted sample reports what arrived, the held state, and NaN
/// for what was not computed; it cannot be mistaken for a sample at rest.
#[test]
fn a_faulted_sample_reports_what_arrived() {
    let mut controller =
        VelocityController::new(&VelocityConfig::<f64>::paper_experiment()).unwrap();
    let reference = Velocities {
        linear: 0.3,
        angular: 0.5,
    };
    let mut last = None;
    for k in 0..50 {
        let y = Velocities {
            linear: 0.001 * f64::from(k),
            angular: 0.002 * f64::from(k),
        };
        last = Some(controller.step(reference, y));
    }
    let last = last.unwrap();
    let integral = controller.linear().pi().integral();
    let out = controller.step(
        reference,
        Velocities {
            linear: f64::NAN,
            angular: 0.1,
        },
    );
    let lin = out.linear;
    assert!(lin.faults.measurement && !out.angular.faults.any());
    assert!(lin.measurement.is_nan() && lin.error.is_nan());
    assert_eq!(lin.reference, 0.3);
    assert!(lin.proportional.is_nan() && lin.integral.is_nan() && lin.command.is_nan());
    assert_eq!(lin.integral_state, integral);
    assert_eq!(lin.disturbance, controller.linear().eso().disturbance());
    assert_eq!(lin.output, last.linear.applied);
    // the motors still get finite torques
    assert!(out.tracks.left.is_finite() && out.tracks.right.is_finite());

    // a reference fault shows the measurement that did arrive
    let out = controller.step(
        Velocities {
            linear: f64::INFINITY,
            angular: 0.5,
        },
        Velocities {
            linear: 0.2,
            angular: 0.1,
        },
    );
    assert!(out.linear.faults.reference);
    assert_eq!(out.linear.measurement, 0.2);
    assert!(out.linear.command.is_nan());
}

/// Trap 7: the README and the guides in `docs/` are the crate's
/// documentation, so they must render there: no relative image or link
/// paths (docs.rs has no repository files), every guide included as a
/// module, every feature listed, and the test command CI runs.
#[test]
fn the_readme_and_the_guides_render_as_crate_docs() {
    let root = env!("CARGO_MANIFEST_DIR");
    let lib = include_str!("../src/lib.rs");
    let mut pages = vec![(
        "README.md".to_string(),
        include_str!("../README.md").to_string(),
    )];
    let mut guides: Vec<_> = std::fs::read_dir(format!("{root}/docs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".md"))
        .collect();
    guides.sort();
    assert!(!guides.is_empty());
    for name in guides {
        assert!(
            lib.contains(&format!("include_str!(\"../docs/{name}\")")),
            "docs/{name} is not included in src/lib.rs: docs.rs would not show it"
        );
        let text = std::fs::read_to_string(format!("{root}/docs/{name}")).unwrap();
        pages.push((format!("docs/{name}"), text));
    }
    for (page, text) in &pages {
        for (i, line) in text.lines().enumerate() {
            let mut rest = line;
            while let Some(at) = rest.find("](") {
                let target = &rest[at + 2..];
                assert!(
                    target.starts_with("http")
                        || target.starts_with('#')
                        || target.starts_with("crate::"),
                    "{page} line {}: relative link {line}",
                    i + 1
                );
                rest = target;
            }
        }
    }
    let readme = &pages[0].1;
    let cargo = include_str!("../Cargo.toml");
    let features = cargo
        .split("[features]")
        .nth(1)
        .unwrap()
        .split("\n[")
        .next()
        .unwrap();
    let names = features
        .lines()
        .filter_map(|l| l.split_once(" = ").map(|(n, _)| n));
    for feature in names.filter(|&n| n != "default") {
        assert!(
            readme.contains(&format!("`{feature}`")),
            "feature {feature} is not in the README"
        );
    }
    // `.ci/run` runs the README's test command: keep it, alone on a line of
    // a code block
    assert!(
        readme
            .split("```")
            .skip(1)
            .step_by(2)
            .any(|block| block.lines().any(|l| l == "cargo test --all-features")),
        "the README has no code block with the line `cargo test --all-features`"
    );
}

/// The channel-level configurations used alone: the period is given to
/// `new`, and no bound means unbounded.
#[test]
fn a_channel_alone_takes_its_period() {
    let cfg = AdrcConfig {
        inertia: 0.2,
        controller: PiGains::Bandwidth { omega_c: 4.0 },
        observer: ObserverGains::Bandwidth { omega_o: 40.0 },
        discretization: Discretization::ZeroOrderHold,
        output_limit: None,
        plausibility: Default::default(),
        actuator: Default::default(),
    };
    let channel = adrc::Adrc::new(&cfg, 0.005).unwrap();
    assert_eq!(channel.period(), 0.005);
    assert_eq!(channel.output_limit(), f64::MAX);
    let err = adrc::Adrc::new(&cfg, 0.0).unwrap_err();
    assert_eq!(
        (err.parameter, err.kind),
        ("period", ErrorKind::NonPositive)
    );
    let _ = MixerConfig::<f64>::from_limits(83.33, 24.17, 0.06);
}

/// Trap 1 again, as a newcomer made it: the peers' `b₀ = 1/m` and `1/J`
/// typed where the inertias go. The ranges alone let it through; the
/// controller refuses a robot whose motors would accelerate it at 15,000
/// m/s², or whose mass would sit nine track spacings from its centre.
#[test]
fn inverse_inertias_are_refused_as_implausible() {
    let robot = |m: f64, j: f64, spacing: f64| VelocityConfig {
        period: 0.02,
        angular: AdrcConfig {
            inertia: j,
            controller: PiGains::Bandwidth { omega_c: 4.0 },
            observer: ObserverGains::Bandwidth { omega_o: 20.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        },
        linear: AdrcConfig {
            inertia: m,
            controller: PiGains::Bandwidth { omega_c: 4.0 },
            observer: ObserverGains::Bandwidth { omega_o: 20.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        },
        mixer: MixerConfig {
            sprocket_diameter: 0.12,
            track_spacing: spacing,
            torque_limit: 15.0,
            policy: Default::default(),
        },
        conditioning: Default::default(),
    };
    // the right numbers: 30 kg, 1.8 kg·m², tracks 0.45 m apart
    VelocityController::new(&robot(30.0, 1.8, 0.45)).unwrap();
    let err = VelocityController::new(&robot(1.0 / 30.0, 1.0 / 1.8, 0.45)).unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("linear"), "inertia"));
    assert!(
        matches!(err.kind, ErrorKind::Implausible { value, .. } if (value - 15_000.0).abs() < 1.0)
    );
    assert_eq!(
        err.to_string(),
        "linear channel: `inertia` is implausible: the acceleration at full force, in m/s², \
         would be 15000.0000 (from 0.05 to 1000 is plausible); `inertia` is the mass m in kg, \
         not b₀ = 1/m"
    );
    // only the yaw inertia inverted
    let err = VelocityController::new(&robot(30.0, 1.0 / 0.018, 0.45)).unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("angular"), "inertia"));
    // the spacing in centimetres
    let err = VelocityController::new(&robot(30.0, 1.8, 45.0)).unwrap_err();
    assert_eq!(err.parameter, "track_spacing");
    // a rate in Hz typed as the period
    let mut hz = robot(30.0, 1.8, 0.45);
    hz.period = 50.0;
    let err = VelocityController::new(&hz).unwrap_err();
    assert_eq!(err.kind, ErrorKind::NotSeconds { value: 50.0 });
    assert_eq!(
        err.to_string(),
        "`period` = 50 is longer than the 1 s a velocity loop allows: the period is in \
         seconds (as a rate in Hz, 50 would be a period of 0.02 s; as milliseconds, 0.05 s)"
    );
    // and in milliseconds
    hz.period = 20.0;
    let err = VelocityController::new(&hz).unwrap_err();
    assert!(err.to_string().contains("as milliseconds, 0.02 s"), "{err}");
    // the mass in grams
    let err = VelocityController::new(&robot(30_000.0, 1800.0, 0.45)).unwrap_err();
    assert_eq!((err.channel, err.parameter), (Some("linear"), "inertia"));
    assert!(err.to_string().ends_with("not grams"), "{err}");
}

/// A heavy robot's yaw inertia entered as `1/J` is small, not large: the
/// radius of gyration it implies is refused from below as well as above.
#[test]
fn a_heavy_robots_inverse_yaw_inertia_is_refused() {
    let robot = |yaw: f64| VelocityConfig::<f64> {
        period: 0.02,
        angular: AdrcConfig {
            inertia: yaw,
            controller: PiGains::Bandwidth { omega_c: 3.0 },
            observer: ObserverGains::Bandwidth { omega_o: 15.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        },
        linear: AdrcConfig {
            inertia: 120.0,
            controller: PiGains::Bandwidth { omega_c: 3.0 },
            observer: ObserverGains::Bandwidth { omega_o: 15.0 },
            discretization: Discretization::ZeroOrderHold,
            output_limit: None,
            plausibility: Default::default(),
            actuator: Default::default(),
        },
        mixer: MixerConfig {
            sprocket_diameter: 0.18,
            track_spacing: 0.62,
            torque_limit: 35.0,
            policy: Default::default(),
        },
        conditioning: Default::default(),
    };
    // J = 18 kg·m² for a 120 kg crawler: a radius of gyration of 0.39 m
    VelocityController::new(&robot(18.0)).unwrap();
    for inverse in [1.0 / 18.0, 1e-3, 1e-6] {
        let err = VelocityController::new(&robot(inverse)).unwrap_err();
        assert_eq!((err.channel, err.parameter), (Some("angular"), "inertia"));
        assert!(
            matches!(err.kind, ErrorKind::Implausible { min, .. } if min == 0.1),
            "{err:?}"
        );
    }
    // and after construction, as a load update
    let mut controller = VelocityController::new(&robot(18.0)).unwrap();
    let err = controller.set_inertia(None, Some(1.0 / 18.0)).unwrap_err();
    assert_eq!(err.parameter, "inertia");
    assert_eq!(controller.angular().inertia(), 18.0);
}

/// The acceleration limit alone is the symmetric shorthand, as it always
/// was; a deceleration limit beside it is read, in TOML and JSON, and
/// refused out of range naming the field.
#[cfg(feature = "serde")]
#[test]
fn a_deceleration_limit_is_optional_beside_the_acceleration_limit() {
    let symmetric = format!(
        "{ROBOT_TOML}\n[conditioning]\nlinear = {{ velocity = 1.2, acceleration = 0.8 }}\n"
    );
    let config = toml(&symmetric).unwrap();
    assert_eq!(config.conditioning.linear.acceleration, Some(0.8));
    assert_eq!(config.conditioning.linear.deceleration, None);
    let asymmetric = symmetric.replace(
        "acceleration = 0.8",
        "acceleration = 0.8, deceleration = 2.0",
    );
    let config = toml(&asymmetric).unwrap();
    assert_eq!(config.conditioning.linear.deceleration, Some(2.0));
    let from_json = json(&ROBOT_JSON.replacen(
        "\"mixer\"",
        "\"conditioning\": { \"linear\": { \"velocity\": 1.2, \"acceleration\": 0.8, \
         \"deceleration\": 2.0 } },\n  \"mixer\"",
        1,
    ))
    .unwrap();
    assert_eq!(from_json, config);
    VelocityController::new(&config).unwrap();
    let err =
        VelocityController::new(&toml(&asymmetric.replace("2.0 }", "0.0 }")).unwrap()).unwrap_err();
    assert_eq!(
        (err.channel, err.parameter),
        (Some("linear"), "deceleration")
    );
}
