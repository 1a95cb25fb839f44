//! The paper's Section 4.1 reproduced: one angular channel (`J = 0.2`)
//! against D1 = sin(10t) + t and D2 = sin(10t) + pulse(t), with the three
//! observers `A3,1..A3,3`, the tuned PI gains, and the saturation cases.
//!
//! `cargo run --release --example section4_1 [output folder]`
//!
//! Prints one row per scenario (certified bound, simulated ultimate value,
//! worst input, saturated or not, compatible or not) and writes the figures
//! as SVG into the folder (default `figures/section4_1`).

mod sim;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use adrc::{ClosedLoop, DisturbanceClass, SaturationQuery};
use plotters::prelude::*;
use sim::{d1, d2, run, Run, Setup, J};

/// Simulation period: at most 10 µs, at most 0.004 over the slowest
/// observer pole (0.8 µs for `A3,3`, whose poles are −5000 and −10⁴), so that
/// the observer's one-sample delay stays small, and at most 0.0005 over the
/// fastest controller pole (1.25 µs for `kP = 82, kI = 800`, poles −10 and
/// −400), so that the jump transients are resolved.
fn period(setup: &Setup) -> f64 {
    let lp = ClosedLoop::new(J, setup.kp, setup.ki, setup.l, setup.eta).expect("Hurwitz");
    let controller = lp
        .spectrum()
        .eigenvalues
        .iter()
        .take(2)
        .map(|z| z.re.abs())
        .fold(0.0, f64::max);
    (0.004 / lp.observer_decay_rate())
        .min(0.0005 / controller)
        .min(1e-5)
}
/// Records every 1 ms.
const RECORD: f64 = 1e-3;

const OBSERVERS: [(&str, f64, f64); 3] = [
    ("A3,1", 10_000.0, 600.0),
    ("A3,2", 10_010.0, 20_000.0),
    ("A3,3", 15_000.0, 1e7),
];
const FIXED: (f64, f64) = (10_500.0, 1e6);

struct Scenario {
    figure: &'static str,
    name: String,
    setup: Setup,
    disturbance: (&'static str, fn(f64) -> f64),
    class: DisturbanceClass<f64>,
    /// sup |d|, `None` when unbounded
    magnitude: Option<f64>,
    horizon: f64,
}

fn scenarios() -> Vec<Scenario> {
    let d1c = DisturbanceClass::BoundedRate { rate: 11.0 };
    let d2c = DisturbanceClass::RateAndJumps {
        rate: 10.0,
        jump: 1.0,
        dwell: PI,
    };
    let rest = |kp, ki, (l, eta): (f64, f64), limit| Setup {
        kp,
        ki,
        l,
        eta,
        limit,
        e0: 0.0,
        x0: [0.01, 0.01],
    };
    let mut v = Vec::new();
    for (figure, dist, class, magnitude) in [
        ("5-6", ("D1", d1 as fn(f64) -> f64), d1c, None),
        ("5-6", ("D2", d2), d2c, Some(2.0)),
    ] {
        for (name, l, eta) in OBSERVERS {
            v.push(Scenario {
                figure,
                name: format!("{} {name}, kP 4.2 kI 4", dist.0),
                setup: rest(4.2, 4.0, (l, eta), None),
                disturbance: dist,
                class,
                magnitude,
                horizon: 30.0,
            });
        }
    }
    v.push(Scenario {
        figure: "7",
        name: "D1 fixed A3, kP 4.2 kI 4".into(),
        setup: rest(4.2, 4.0, FIXED, None),
        disturbance: ("D1", d1),
        class: d1c,
        magnitude: None,
        horizon: 30.0,
    });
    v.push(Scenario {
        figure: "7",
        name: "D2 fixed A3, kP 82 kI 800".into(),
        setup: rest(82.0, 800.0, FIXED, None),
        disturbance: ("D2", d2),
        class: d2c,
        magnitude: Some(2.0),
        horizon: 30.0,
    });
    for (name, l, eta) in OBSERVERS {
        v.push(Scenario {
            figure: "8",
            name: format!("D1 {name}, kP 4.2 kI 4, τ̄max 5"),
            setup: rest(4.2, 4.0, (l, eta), Some(5.0)),
            disturbance: ("D1", d1),
            class: d1c,
            magnitude: None,
            horizon: 20.0,
        });
    }
    for limit in [5.0, 1.0] {
        for (name, l, eta) in OBSERVERS {
            v.push(Scenario {
                figure: if limit == 5.0 { "9" } else { "—" },
                name: format!("D2 {name}, kP 2.02 kI 0.2, e(0) 1, τ̄max {limit}"),
                setup: Setup {
                    kp: 2.02,
                    ki: 0.2,
                    l,
                    eta,
                    limit: Some(limit),
                    e0: 1.0,
                    x0: [0.01, 0.01],
                },
                disturbance: ("D2", d2),
                class: d2c,
                magnitude: Some(2.0),
                horizon: 60.0,
            });
        }
    }
    v
}

fn main() {
    let folder = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("figures/section4_1"));
    std::fs::create_dir_all(&folder).expect("create the output folder");

    println!("Section 4.1, J = {J} kg·m² (how the runs were discretized: below the table)\n");
    println!(
        "{:<4} {:<46} {:>10} {:>10} {:>10} {:>10} {:>8} {:>9} {:>4}  compatible",
        "fig",
        "scenario",
        "cert |x̃₂|",
        "sim |x̃₂|",
        "cert |e|",
        "sim |e|",
        "Δ(2T)",
        "max |u|",
        "sat",
    );
    // each scenario at its period and, to measure the discretization error,
    // at twice it; on two threads
    let all = scenarios();
    let simulate = |s: &Scenario| {
        let t = period(&s.setup);
        let d = s.disturbance.1;
        let r = run(&s.setup, &d, s.horizon, t, RECORD);
        let coarse = run(&s.setup, &d, s.horizon, 2.0 * t, RECORD);
        let (a, b) = (r.ultimate(&r.e, 0.25), coarse.ultimate(&coarse.e, 0.25));
        (r, (a - b).abs() / a.max(1e-12))
    };
    let (even, odd): (Vec<_>, Vec<_>) = std::thread::scope(|scope| {
        let evens = scope.spawn(|| all.iter().step_by(2).map(simulate).collect::<Vec<_>>());
        let odds: Vec<_> = all.iter().skip(1).step_by(2).map(simulate).collect();
        (evens.join().expect("simulation thread"), odds)
    });
    let mut results = Vec::new();
    let (mut even, mut odd) = (even.into_iter(), odd.into_iter());
    for i in 0..all.len() {
        results.push(
            if i % 2 == 0 { even.next() } else { odd.next() }.expect("one result per scenario"),
        );
    }
    let mut runs = Vec::new();
    let mut worst_change: f64 = 0.0;
    for (s, (r, change)) in all.into_iter().zip(results) {
        if r.saturated == 0 {
            worst_change = worst_change.max(change);
        }
        let lp =
            ClosedLoop::new(J, s.setup.kp, s.setup.ki, s.setup.l, s.setup.eta).expect("Hurwitz");
        let bounds = lp.ultimate_bounds(&s.class).expect("valid class");
        let compatible = match s.setup.limit {
            None => "no limit".to_string(),
            Some(limit) => {
                let c = lp
                    .compatibility(&SaturationQuery {
                        class: s.class,
                        disturbance_bound: s.magnitude,
                        input_limit: limit,
                        initial_error: s.setup.e0.abs(),
                        initial_estimation_error: s.setup.x0,
                    })
                    .expect("valid query");
                match c.worst_input {
                    None => "no (unbounded d)".into(),
                    Some(w) => {
                        format!("{} (|u| ≤ {w:.2})", if c.compatible { "yes" } else { "no" })
                    }
                }
            }
        };
        println!(
            "{:<4} {:<46} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>8.1e} {:>9.3} {:>4}  {}",
            s.figure,
            s.name,
            bounds.estimation,
            r.ultimate(&r.est, 0.25),
            bounds.tracking,
            r.ultimate(&r.e, 0.25),
            change,
            r.worst_u,
            if r.saturated > 0 { "yes" } else { "no" },
            compatible
        );
        runs.push((s, r));
    }
    println!(
        "\ncert: the crate's certified bound for the continuous, unsaturated loop (uniform in t, from rest,\n\
         eq. 22); sim: the largest |·| over the last quarter of the run; Δ(2T): relative change of sim |e|\n\
         when the run is repeated at twice the period; sat: the actuator bound was active at some sample.\n\
         Where the loop saturated, the linear bounds do not apply to it.\n\n\
         Discretization: the crate's controller with the zero-order-hold observer, whose error dynamics\n\
         have exactly the continuous poles mapped by e^(λT), at T = min(10 µs, 0.004/λmax, 0.0005/|λc|),\n\
         λc the fastest controller pole (0.8 µs for A3,3); the plant integrated exactly for the held input\n\
         (Gauss-Legendre on the disturbance). What remains is the sample-and-hold of the input and the\n\
         observer's one-sample delay, both O(T):\n\
         halving the period changes no unsaturated run's ultimate |e| by more than {:.1e} (relative).\n\
         The delay adds about M̄·T to |x̃₂|: under D1 (whose rate reaches M̄ = 11, and whose x̃₂ impulse\n\
         response keeps one sign, so the continuous bound is attained) the sampled runs sit that much\n\
         above the continuous bound.",
        worst_change
    );

    figures(&folder, &runs).expect("write the figures");
    println!("\nfigures written to {}", folder.display());
}

type Series<'a> = (String, &'a [f64], &'a [f64]);

/// Min/max envelope per pixel column, so that thin peaks survive.
fn decimate(t: &[f64], x: &[f64], columns: usize) -> Vec<(f64, f64)> {
    let per = (t.len() / columns).max(1);
    let mut out = Vec::with_capacity(2 * columns);
    for (tc, xc) in t.chunks(per).zip(x.chunks(per)) {
        let (lo, hi) = xc.iter().enumerate().fold((0, 0), |(lo, hi), (i, v)| {
            (
                if *v < xc[lo] { i } else { lo },
                if *v > xc[hi] { i } else { hi },
            )
        });
        let (a, b) = if lo < hi { (lo, hi) } else { (hi, lo) };
        out.push((tc[a], xc[a]));
        out.push((tc[b], xc[b]));
    }
    out
}

fn plot(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[Series<'_>],
    y_range: Option<(f64, f64)>,
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let t_end = series
        .iter()
        .map(|s| *s.1.last().unwrap_or(&1.0))
        .fold(0.0, f64::max);
    let (lo, hi) = y_range.unwrap_or_else(|| {
        let m = series
            .iter()
            .flat_map(|s| s.2.iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        (-1.05 * m, 1.05 * m)
    });
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .draw()?;
    let colors = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
    ];
    for (i, (name, t, x)) in series.iter().enumerate() {
        let color = colors[i % colors.len()];
        let points: Vec<_> = decimate(t, x, 900)
            .into_iter()
            .map(|(t, x)| (t, x.clamp(lo, hi)))
            .collect();
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(1)))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn figures(folder: &Path, runs: &[(Scenario, Run)]) -> Result<(), Box<dyn std::error::Error>> {
    let pick = |figure: &str, dist: &str| -> Vec<&(Scenario, Run)> {
        runs.iter()
            .filter(|(s, _)| s.figure == figure && s.disturbance.0 == dist)
            .collect()
    };
    for dist in ["D1", "D2"] {
        let chosen = pick("5-6", dist);
        let est: Vec<Series> = chosen
            .iter()
            .map(|(s, r)| (s.name.clone(), &r.t[..], &r.est[..]))
            .collect();
        plot(
            &folder.join(format!("fig5_estimation_{}.svg", dist.to_lowercase())),
            &format!("Fig. 5: estimation error x̃₂ under {dist}, three observers"),
            "x̃₂ [N·m]",
            &est,
            None,
        )?;
        let e: Vec<Series> = chosen
            .iter()
            .map(|(s, r)| (s.name.clone(), &r.t[..], &r.e[..]))
            .collect();
        plot(
            &folder.join(format!("fig6_tracking_{}.svg", dist.to_lowercase())),
            &format!("Fig. 6: tracking error e under {dist}, kP 4.2, kI 4"),
            "e [rad/s]",
            &e,
            None,
        )?;
    }
    let mut tuned: Vec<Series> = runs
        .iter()
        .filter(|(s, _)| s.figure == "7")
        .map(|(s, r)| (s.name.clone(), &r.t[..], &r.e[..]))
        .collect();
    // the target band ±0.01
    let span = [
        0.0,
        tuned.first().map_or(1.0, |s| *s.1.last().unwrap_or(&1.0)),
    ];
    let (up, down) = ([0.01, 0.01], [-0.01, -0.01]);
    tuned.push(("target +0.01".into(), &span, &up));
    tuned.push(("target −0.01".into(), &span, &down));
    plot(
        &folder.join("fig7_tuned.svg"),
        "Fig. 7: tuned for the ultimate bound 0.01",
        "e [rad/s]",
        &tuned,
        Some((-0.03, 0.03)),
    )?;
    let d1: Vec<Series> = runs
        .iter()
        .filter(|(s, _)| s.figure == "8")
        .map(|(s, r)| (s.name.clone(), &r.t[..], &r.e[..]))
        .collect();
    plot(
        &folder.join("fig8_d1_saturated.svg"),
        "Fig. 8: D1 against τ̄max = 5 (incompatible)",
        "e [rad/s]",
        &d1,
        None,
    )?;
    for (figure, file, title) in [
        (
            "9",
            "fig9_d2_saturated.svg",
            "Fig. 9: D2 against τ̄max = 5, e(0) = 1",
        ),
        ("—", "d2_tau_max_1.svg", "D2 against τ̄max = 1, e(0) = 1"),
    ] {
        let s: Vec<Series> = runs
            .iter()
            .filter(|(s, _)| s.figure == figure)
            .map(|(s, r)| (s.name.clone(), &r.t[..], &r.e[..]))
            .collect();
        plot(&folder.join(file), title, "e [rad/s]", &s, None)?;
    }
    Ok(())
}
