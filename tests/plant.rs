//! The saturated scalar plant (eqs. 15-16).

use adrc::{ErrorKind, PlantConfig, SaturatedScalarPlant};
use approx::assert_relative_eq;

fn plant(limit: Option<f64>, panels: u32) -> SaturatedScalarPlant<f64> {
    SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: 0.2,
            input_limit: limit,
            panels,
        },
        0.0,
    )
    .unwrap()
}

#[test]
fn exact_for_smooth_disturbances() {
    // ẏ = (u + sin(10t) + t)/b: the paper's D1, integrated in closed form
    let d = |t: f64| (10.0 * t).sin() + t;
    let integral = |t: f64| (1.0 - (10.0 * t).cos()) / 10.0 + t * t / 2.0;
    let mut p = plant(None, 4);
    let (u, h) = (0.5, 0.01);
    for k in 0..1000 {
        p.advance(u, h * f64::from(k), h, d);
    }
    let t = 10.0;
    let exact = (u * t + integral(t)) / 0.2;
    assert_relative_eq!(p.output(), exact, max_relative = 1e-12);
}

#[test]
fn jumps_inside_a_period_cost_at_most_a_panel() {
    // a unit jump at t = 0.0137 inside the period [0.01, 0.02)
    let d = |t: f64| if t >= 0.0137 { 1.0 } else { 0.0 };
    for panels in [1, 4, 16] {
        let mut p = plant(None, panels);
        let mean = p.advance(0.0, 0.01, 0.01, d).mean_disturbance;
        let exact = (0.02 - 0.0137) / 0.2;
        assert!((mean - 0.63).abs() <= 1.0 / f64::from(panels));
        let bound = 0.01 / f64::from(panels) / 0.2;
        assert!((p.output() - exact).abs() <= bound, "panels={panels}");
    }
}

#[test]
fn saturates_the_input() {
    let mut p = plant(Some(5.0), 1);
    assert_eq!(p.advance(10.0, 0.0, 0.1, |_| 0.0).applied, 5.0);
    assert_eq!(p.advance(-7.0, 0.1, 0.1, |_| 0.0).applied, -5.0);
    assert_eq!(p.advance(f64::NAN, 0.2, 0.1, |_| 0.0).applied, 0.0);
    assert_relative_eq!(p.output(), 0.0, epsilon = 1e-15);
    let mut free = plant(None, 1);
    assert_eq!(free.advance(1e6, 0.0, 0.1, |_| 0.0).applied, 1e6);
}

#[test]
fn bad_configurations_are_refused() {
    let ok = PlantConfig {
        inertia: 0.2,
        input_limit: Some(1.0),
        panels: 2,
    };
    for (cfg, y0, parameter, kind) in [
        (
            PlantConfig {
                inertia: -1.0,
                ..ok
            },
            0.0,
            "inertia",
            ErrorKind::NonPositive,
        ),
        (
            PlantConfig {
                input_limit: Some(0.0),
                ..ok
            },
            0.0,
            "input_limit",
            ErrorKind::NonPositive,
        ),
        (
            PlantConfig {
                input_limit: Some(f64::INFINITY),
                ..ok
            },
            0.0,
            "input_limit",
            ErrorKind::NonFinite,
        ),
        (
            PlantConfig { panels: 0, ..ok },
            0.0,
            "panels",
            ErrorKind::NonPositive,
        ),
        (ok, f64::NAN, "y0", ErrorKind::NonFinite),
    ] {
        let err = SaturatedScalarPlant::new(&cfg, y0).unwrap_err();
        assert_eq!((err.parameter, err.kind), (parameter, kind));
    }
}

#[test]
fn works_in_f32() {
    let mut p = SaturatedScalarPlant::new(
        &PlantConfig {
            inertia: 7.7_f32,
            input_limit: Some(83.33),
            panels: 2,
        },
        0.0,
    )
    .unwrap();
    for k in 0..100 {
        p.advance(7.7, 0.01 * k as f32, 0.01, |_| 0.0);
    }
    assert_relative_eq!(p.output(), 1.0, max_relative = 1e-5);
}
