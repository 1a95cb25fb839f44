//! The paper's path-tracking protocols on the simulated tracked robot:
//! Section 5.1 (Tables 2-4: the lab robot on three grounds, ADRC against
//! PI) and Section 4.2 (Table 1: a 150 kg skid drive following an L path
//! with a pure-pursuit planner, PI, ADRC, and a slip-estimating unicycle
//! approach). The protocols are `adrc::sim::{LabProtocol, SkidProtocol}`;
//! this script prints their tables and draws the figures.
//!
//! `cargo run --release --features sim --example tracked_robot [folder]`
//!
//! Prints the tables next to the paper's values and writes SVG figures into
//! the folder (default `figures/tracked`).

use std::path::{Path, PathBuf};

use adrc::sim::{
    lab_loads, request, skid_loads, Actuators, Candidate, Identification, IdentificationProtocol,
    LabCase, LabProtocol, LabResults, Metric, SkidCandidate, SkidCase, SkidProtocol, SkidResults,
};
use adrc::{Actuator, Tuning, TuningRequest};
use plotters::prelude::*;

/// The row of the tuner's configuration.
const CERTIFIED: &str = "ADRC, certified tuning";
/// The row of the tuning certified over the clean-up's mass range.
const CERTIFIED_GROWN: &str = "ADRC, certified over +50 %";
const CERTIFIED_TOLD: &str = "ADRC, tuned with delay";

/// The paper's values of Tables 2-4 per row name: cases A-C and average.
fn paper_lab(name: &str, metric: Metric) -> Option<[f64; 4]> {
    Some(match (name, metric) {
        ("PI", Metric::Pmae) => [0.313, 0.431, 0.402, 0.382],
        ("ADRC", Metric::Pmae) => [0.238, 0.365, 0.346, 0.316],
        ("PI", Metric::OmegaMean) => [0.0038, 0.0260, 0.0060, 0.0119],
        ("ADRC", Metric::OmegaMean) => [-0.0043, 0.0087, 0.0064, 0.0064],
        ("PI", Metric::VMean) => [0.0233, 0.0404, 0.0335, 0.0321],
        ("ADRC", Metric::VMean) => [0.0048, 0.0250, 0.0193, 0.0163],
        _ => return None,
    })
}

/// The paper's values of Table 1 per row name: cases 1-2 and average.
fn paper_skid(name: &str) -> Option<[f64; 3]> {
    Some(match name {
        "PI" => [0.236, 0.507, 0.372],
        "ADRC (this paper)" => [0.127, 0.254, 0.191],
        "slip EKF [15]" => [0.195, 0.386, 0.291],
        _ => return None,
    })
}

/// What the lab robot's half of the demonstration computes: its
/// identification, the two certified tunings, and the Section 5.1 protocol
/// without and with the growing mass.
struct LabStudy {
    id: Identification,
    tuned: Tuning<f64>,
    grown: Tuning<f64>,
    /// the tuning told of the real actuators' delay and lag
    told: Tuning<f64>,
    lab: LabResults,
    clean: LabResults,
    /// the same runs through real actuators: one period of delay and a
    /// 15 ms motor lag, which only the tuning told of it knows
    delayed: LabResults,
}

/// The lab robot's half: identified as a user would (an identification run
/// through the sensors, its 3σ intervals widened by 1 % for the track slip
/// they do not cover, tests/identify.rs), tuned for the lab's loads, then
/// Section 5.1 (3 cases × 3 seeds × the candidates) and the clean-up.
fn lab_study(threads: usize) -> LabStudy {
    let ident = IdentificationProtocol::paper();
    let id = ident.run(1).expect("an identification run");
    let tune = |growth| {
        let ranges = id.ranges(3.0, 0.01, growth).expect("identified ranges");
        request(&ident, ranges, lab_loads())
            .tune()
            .expect("a certified tuning")
    };
    let (tuned, grown) = (tune(0.0), tune(0.5));
    let real = Actuators::typical();
    let told = TuningRequest {
        actuator: Actuator {
            delay: real.delay,
            lag: Some(real.lag),
        },
        ..request(
            &ident,
            id.ranges(3.0, 0.01, 0.0).expect("identified ranges"),
            lab_loads(),
        )
    }
    .tune()
    .expect("a certified tuning told of the delay");
    let mut candidates = LabProtocol::paper_candidates();
    candidates.push(Candidate::new(CERTIFIED, tuned.config));
    candidates.push(Candidate::new(CERTIFIED_TOLD, told.config));
    let lab = LabProtocol::paper()
        .run_all(&candidates, &LabCase::ALL, &[1, 2, 3], threads)
        .expect("valid configurations");
    let delayed = LabProtocol {
        actuators: Actuators::typical(),
        ..LabProtocol::paper()
    }
    .run_all(&candidates, &LabCase::ALL, &[1, 2, 3], threads)
    .expect("valid configurations");
    // the clean-up robot: half its mass again in debris over the run, the
    // tuning certified over that range (the mass changes while it runs, so
    // the range is one piece: any rate of change)
    let cleanup = LabProtocol {
        mass_growth: 0.5,
        ..LabProtocol::paper()
    };
    let mut cleaners = LabProtocol::paper_candidates();
    cleaners.push(Candidate::new(CERTIFIED_GROWN, grown.config));
    let clean = cleanup
        .run_all(&cleaners, &LabCase::ALL, &[1, 2, 3], threads)
        .expect("valid configurations");
    LabStudy {
        id,
        tuned,
        grown,
        told,
        lab,
        clean,
        delayed,
    }
}

/// What the skid robot's half computes: its identification, the tuning
/// for case 1, the tuner's answer for case 2, and Table 1's runs.
struct SkidStudy {
    id: Identification,
    tuned: Tuning<f64>,
    case2: Result<Tuning<f64>, adrc::Error>,
    protocol: SkidProtocol,
    skid: SkidResults,
    /// the same runs through real actuators, and the tuning told of them
    /// (which the motors may not carry)
    delayed: SkidResults,
    told: Result<Tuning<f64>, adrc::Error>,
}

/// The skid robot's half: identified the same way, tuned for case 1's
/// loads (case 2's exceed what any tuning can certify on its motors), then
/// Section 4.2 (2 cases × the candidates).
fn skid_study(threads: usize) -> SkidStudy {
    let ident = IdentificationProtocol::skid();
    let id = ident.run(1).expect("an identification run");
    let ranges = id.ranges(3.0, 0.01, 0.0).expect("identified ranges");
    let [case1, case2] = skid_loads();
    let tuned = request(&ident, ranges, case1)
        .tune()
        .expect("a certified tuning for case 1");
    let case2 = request(&ident, ranges, case2).tune();
    let protocol = SkidProtocol::paper();
    let mut candidates = SkidProtocol::paper_candidates();
    candidates.push(SkidCandidate::new(
        "ADRC, certified for case 1",
        tuned.config,
        false,
    ));
    let real = Actuators::typical();
    let told = TuningRequest {
        actuator: Actuator {
            delay: real.delay,
            lag: Some(real.lag),
        },
        ..request(&ident, ranges, case1)
    }
    .tune();
    if let Ok(t) = &told {
        candidates.push(SkidCandidate::new(CERTIFIED_TOLD, t.config, false));
    }
    let skid = protocol
        .run_all(&candidates, &SkidCase::paper(), threads)
        .expect("valid configurations");
    let delayed = SkidProtocol {
        actuators: real,
        ..protocol.clone()
    }
    .run_all(&candidates, &SkidCase::paper(), threads)
    .expect("valid configurations");
    SkidStudy {
        id,
        tuned,
        case2,
        delayed,
        told,
        protocol,
        skid,
    }
}

/// A tuning's delay and phase margins over its ranges, never left out
/// where its gains are shown.
fn margins(t: &Tuning<f64>) -> String {
    let one = |m: &adrc::Margins<f64>| {
        format!(
            "{:.1} ms ({} samples), {}",
            1e3 * m.delay.seconds,
            m.delay.samples,
            m.phase
                .map_or("no phase limit".into(), |p| format!("{:.1}°", p.degrees))
        )
    };
    format!(
        "margins: angular {}, linear {}",
        one(&t.margins.angular),
        one(&t.margins.linear)
    )
}

/// A number in `width` columns, or `—` where there is none (a paper value
/// the paper does not give, a cell not run).
fn cell(value: Option<f64>, width: usize, decimals: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:>width$.decimals$}"),
        _ => format!("{:>width$}", "—"),
    }
}

/// How `candidate` compares with `baseline` on one table, as a sentence:
/// `improvement` is [`LabResults::improvement`], so the candidate's mean
/// over the cases of the absolute cells is `1 − improvement/100` times the
/// baseline's.
fn comparison(candidate: &str, baseline: &str, improvement: f64) -> String {
    let ratio = 1.0 - improvement / 100.0;
    if !ratio.is_finite() {
        format!("{candidate}'s and {baseline}'s cannot be compared (a zero or missing cell)")
    } else if (ratio - 1.0).abs() < 5e-4 {
        format!("{candidate}'s equals {baseline}'s")
    } else if ratio < 1.0 {
        format!(
            "{candidate}'s is {:.1} % smaller than {baseline}'s, so {candidate} is better",
            100.0 * (1.0 - ratio)
        )
    } else {
        format!("{candidate}'s is {ratio:.2}× {baseline}'s, so {baseline} is better")
    }
}

fn main() {
    let folder = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("figures/tracked"));
    std::fs::create_dir_all(&folder).expect("create the output folder");
    let started = std::time::Instant::now();

    // the two robots' halves share nothing, so they run side by side, and
    // each splits its protocol runs over two threads as well: the cores
    // stay busy through the serial identification runs and the uneven
    // lengths of the runs. Every run depends only on its own inputs and
    // the results come back in a fixed order, so the output is the same
    // whatever the scheduling.
    let threads = 2;
    let (study, skid_study) = std::thread::scope(|scope| {
        let skid = scope.spawn(|| skid_study(threads));
        let lab = lab_study(threads);
        let skid = skid.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
        (lab, skid)
    });
    let LabStudy {
        id,
        tuned,
        grown,
        told,
        lab,
        clean,
        delayed,
    } = study;

    println!(
        "Identified through the sensors: m = {:.3} kg, J = {:.4} kg·m² (the body alone: 7.7, 0.2)",
        id.linear.inertia, id.angular.inertia
    );
    for (what, t) in [
        ("as identified", &tuned),
        ("over +50 % mass", &grown),
        ("told of one period of delay and a 15 ms lag", &told),
    ] {
        println!(
            "certified tuning {what}: ω_c, ω_o = {:.2}, {:.1} rad/s (angular), {:.2}, {:.1} rad/s \
             (linear); track-speed error ≤ {:.3} m/s, motors ≤ {:.1} %, binding {:?}; {}",
            t.angular.omega_c,
            t.angular.omega_o,
            t.linear.omega_c,
            t.linear.omega_o,
            t.track_speed_error,
            100.0 * t.motor_share,
            t.binding,
            margins(t)
        );
    }
    println!();

    let SkidStudy {
        id: skid_id,
        tuned: skid_tuned,
        case2,
        protocol: skid_protocol,
        skid,
        delayed: skid_delayed,
        told: skid_told,
    } = skid_study;
    println!(
        "Skid robot identified: m = {:.1} kg, J = {:.2} kg·m² (the body alone: 150, 10); \
         tuned for case 1's loads: ω_c, ω_o = {:.2}, {:.1} rad/s (angular), {:.3}, {:.2} rad/s \
         (linear), binding {:?}; {}",
        skid_id.linear.inertia,
        skid_id.angular.inertia,
        skid_tuned.angular.omega_c,
        skid_tuned.angular.omega_o,
        skid_tuned.linear.omega_c,
        skid_tuned.linear.omega_o,
        skid_tuned.binding,
        margins(&skid_tuned)
    );
    match &skid_told {
        Ok(t) => println!(
            "  told of one period of delay and a 15 ms lag: ω_c, ω_o = {:.2}, {:.1} rad/s \
             (angular), {:.3}, {:.2} rad/s (linear), binding {:?}; {}",
            t.angular.omega_c,
            t.angular.omega_o,
            t.linear.omega_c,
            t.linear.omega_o,
            t.binding,
            margins(t)
        ),
        Err(e) => println!("  told of one period of delay and a 15 ms lag, case 1's loads: {e}"),
    }
    match case2 {
        Ok(t) => println!("case 2's loads certified too: {:?}", t.binding),
        Err(e) => println!("case 2's loads: {e}"),
    }
    println!();

    println!("Section 5.1 protocol on the simulated lab robot (m = 7.7 kg, J = 0.2 kg·m², 100 Hz)");
    println!("paper values in brackets (— where the paper has no such row); each case the mean of three seeds\n");
    let (pi, adrc) = (
        lab.candidate("PI").expect("a PI row"),
        lab.candidate("ADRC").expect("an ADRC row"),
    );
    let certified = lab.candidate(CERTIFIED).expect("the certified row");
    for (title, metric) in [
        ("Table 2: PMAE (m)", Metric::Pmae),
        ("Table 3: mean ω error (rad/s)", Metric::OmegaMean),
        ("Table 4: mean v error (m/s)", Metric::VMean),
    ] {
        println!("{title}");
        println!(
            "{:<22} {:>18} {:>18} {:>18} {:>18}",
            "", "Case A", "Case B", "Case C", "Average"
        );
        for (i, name) in lab.names.iter().enumerate() {
            let paper = paper_lab(name, metric).map_or([None; 4], |p| p.map(Some));
            print!("{name:<22}");
            let cells = LabCase::ALL
                .map(|c| lab.mean(i, c).get(metric))
                .into_iter()
                .chain([lab.average(i).get(metric)]);
            for (v, p) in cells.zip(paper) {
                print!(" {} [{}]", cell(Some(v), 9, 4), cell(p, 7, 4));
            }
            println!();
        }
        println!(
            "Mean of the three cases' |error|: {}; {}\n",
            comparison("ADRC", "PI", lab.improvement(adrc, pi, metric)),
            comparison(
                "the certified tuning",
                "PI",
                lab.improvement(certified, pi, metric)
            )
        );
    }
    println!("Velocity errors a signed mean hides (mean absolute / RMS)");
    println!(
        "{:<24} {:>24} {:>24} {:>24}",
        "", "Case A", "Case B", "Case C"
    );
    for (i, name) in lab.names.iter().enumerate() {
        for (label, mae, rms) in [
            ("ω", Metric::OmegaMae, Metric::OmegaRms),
            ("v", Metric::VMae, Metric::VRms),
        ] {
            print!("{name:<22} {label}");
            for c in LabCase::ALL {
                let m = lab.mean(i, c);
                print!(
                    " {} / {}",
                    cell(Some(m.get(mae)), 11, 4),
                    cell(Some(m.get(rms)), 9, 4)
                );
            }
            println!();
        }
    }

    println!(
        "\nThe same runs through real actuators: one period (10 ms) of delay and a 15 ms motor \
         lag, which only the tuning told of it knows"
    );
    println!(
        "{:<30} {:>22} {:>22} {:>22}",
        "PMAE (m) / RMS ω (rad/s)", "Case A", "Case B", "Case C"
    );
    for (i, name) in delayed.names.iter().enumerate() {
        print!("{name:<30}");
        for c in LabCase::ALL {
            let (ideal, real) = (lab.mean(i, c), delayed.mean(i, c));
            print!(
                " {} / {} (ideal {})",
                cell(Some(real.get(Metric::Pmae)), 7, 4),
                cell(Some(real.get(Metric::OmegaRms)), 6, 3),
                cell(Some(ideal.get(Metric::OmegaRms)), 6, 3)
            );
        }
        println!();
    }

    println!("\nClean-up: the Section 5.1 protocol while the mass grows by half (7.7 → 11.55 kg)");
    println!(
        "{:<30} {:>26} {:>26} {:>26}",
        "PMAE (m) / RMS v (m/s) / RMS ω", "Case A", "Case B", "Case C"
    );
    for (i, name) in clean.names.iter().enumerate() {
        print!("{name:<30}");
        for c in LabCase::ALL {
            let m = clean.mean(i, c);
            print!(
                " {} / {} / {}",
                cell(Some(m.get(Metric::Pmae)), 8, 4),
                cell(Some(m.get(Metric::VRms)), 6, 4),
                cell(Some(m.get(Metric::OmegaRms)), 6, 4)
            );
        }
        println!();
    }

    println!("\nSection 4.2 protocol: 150 kg skid drive, pure pursuit at 10 Hz on noisy poses, loops at 50 Hz");
    println!("PMAE (m) as the mean distance to the path; paper values in brackets (— where the paper has no such row)\n");
    println!(
        "{:<28} {:>18} {:>18} {:>18}",
        "", "Case 1 (0.7/0.7)", "Case 2 (0.7/0.08)", "Average"
    );
    for (i, name) in skid.names.iter().enumerate() {
        let paper = paper_skid(name).map_or([None; 3], |p| p.map(Some));
        print!("{name:<28}");
        let cells = [skid.distance(i, 0), skid.distance(i, 1), skid.average(i)];
        for (x, p) in cells.into_iter().zip(paper) {
            print!(" {} [{}]", cell(Some(x), 9, 4), cell(p, 6, 3));
        }
        println!();
    }

    let who = if skid_told.is_ok() {
        "which only the tuning told of it knows"
    } else {
        "which none of these is told of (told of it, no tuning is certified on these motors)"
    };
    println!(
        "\nThe same runs through real actuators: one period (20 ms) of delay and a 15 ms motor \
         lag, {who} (PMAE in m; the ideal actuators' in brackets)"
    );
    for (i, name) in skid_delayed.names.iter().enumerate() {
        print!("{name:<28}");
        let real = [
            skid_delayed.distance(i, 0),
            skid_delayed.distance(i, 1),
            skid_delayed.average(i),
        ];
        let ideal = [skid.distance(i, 0), skid.distance(i, 1), skid.average(i)];
        for (x, p) in real.into_iter().zip(ideal) {
            print!(" {} [{}]", cell(Some(x), 9, 4), cell(Some(p), 6, 3));
        }
        println!();
    }

    figures(&folder, &lab, &skid, &skid_protocol.path).expect("write the figures");
    cleanup_figure(&folder, &clean).expect("write the clean-up figure");
    println!(
        "\nfigures written to {} ({:.1} s)",
        folder.display(),
        started.elapsed().as_secs_f64()
    );
}

fn xy_plot(
    path: &Path,
    title: &str,
    lines: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (560, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = lines.iter().flat_map(|l| l.1.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let span = (x1 - x0).max(y1 - y0) * 1.1 + 0.1;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(
            cx - span / 2.0..cx + span / 2.0,
            cy - span / 2.0..cy + span / 2.0,
        )?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .draw()?;
    let colors = [
        BLACK,
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
    ];
    for (i, (name, pts)) in lines.iter().enumerate() {
        let c = colors[i % colors.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn time_plot(
    path: &Path,
    title: &str,
    y: &str,
    t: &[f64],
    lines: &[(String, Vec<f64>)],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 360)).into_drawing_area();
    root.fill(&WHITE)?;
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.1.iter())
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-6);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..*t.last().unwrap_or(&1.0), lo - pad..hi + pad)?;
    chart.configure_mesh().x_desc("t [s]").y_desc(y).draw()?;
    let colors = [
        BLACK,
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
    ];
    for (i, (name, v)) in lines.iter().enumerate() {
        let c = colors[i % colors.len()];
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(v.iter().copied()),
                c.stroke_width(1),
            ))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn figures(
    folder: &Path,
    lab: &LabResults,
    skid: &SkidResults,
    skid_path: &[(f64, f64)],
) -> Result<(), Box<dyn std::error::Error>> {
    // the rows drawn last-first, so that the paper's ADRC is drawn over PI
    let order: Vec<usize> = (0..lab.names.len()).rev().collect();
    let names = order
        .iter()
        .map(|&i| lab.names[i].as_str())
        .collect::<Vec<_>>()
        .join(", ");
    for case in LabCase::ALL {
        let runs: Vec<_> = order.iter().filter_map(|&i| lab.run(i, case, 1)).collect();
        let Some(first) = runs.first() else {
            continue;
        };
        let mut lines = vec![("reference".to_string(), first.log.reference.clone())];
        for r in &runs {
            lines.push((lab.names[r.candidate].clone(), r.log.path.clone()));
        }
        let letter = case.letter();
        xy_plot(
            &folder.join(format!("lab_path_case_{}.svg", letter.to_ascii_lowercase())),
            &format!("Section 5.1, case {letter}: reference and driven paths (seed 1)"),
            &lines,
        )?;
    }
    let runs: Vec<_> = order
        .iter()
        .filter_map(|&i| lab.run(i, LabCase::B, 1))
        .collect();
    if let Some(first) = runs.first() {
        let t = &first.log.t;
        let velocity = |pick: fn(&adrc::sim::RunLog) -> &Vec<(f64, f64)>| {
            let mut lines = vec![(
                "reference".to_string(),
                pick(&first.log).iter().map(|x| x.0).collect::<Vec<_>>(),
            )];
            for r in &runs {
                let actual = pick(&r.log).iter().map(|x| x.1).collect();
                lines.push((lab.names[r.candidate].clone(), actual));
            }
            lines
        };
        time_plot(
            &folder.join("lab_velocity_case_b.svg"),
            &format!("Case B: angular velocity (reference, {names})"),
            "ω [rad/s]",
            t,
            &velocity(|l| &l.omega),
        )?;
        time_plot(
            &folder.join("lab_linear_velocity_case_b.svg"),
            &format!("Case B: linear velocity (reference, {names})"),
            "v [m/s]",
            t,
            &velocity(|l| &l.v),
        )?;
    }
    for case in [LabCase::B, LabCase::C] {
        let adrc = lab.candidate("ADRC").and_then(|i| lab.run(i, case, 1));
        if let Some(r) = adrc {
            let a = &r.log;
            let letter = case.letter();
            time_plot(
                &folder.join(format!(
                    "lab_disturbance_case_{}.svg",
                    letter.to_ascii_lowercase()
                )),
                &format!("Case {letter}: ADRC's estimated total disturbances"),
                "d̂",
                &a.t,
                &[
                    ("d̂_τ [N·m]".into(), a.d_hat.iter().map(|x| x.0).collect()),
                    (
                        "d̂_F / 10 [N]".into(),
                        a.d_hat.iter().map(|x| x.1 / 10.0).collect(),
                    ),
                ],
            )?;
        }
    }
    for case in 0..skid.cases.len() {
        let mut lines = vec![("path".to_string(), skid_path.to_vec())];
        for (i, name) in skid.names.iter().enumerate() {
            if let Some(r) = skid.run(i, case) {
                lines.push((name.clone(), r.log.path.clone()));
            }
        }
        xy_plot(
            &folder.join(format!("skid_path_case_{}.svg", case + 1)),
            &format!("Section 4.2, case {}: paths", case + 1),
            &lines,
        )?;
    }
    Ok(())
}

/// The clean-up scenario, case C, seed 1: the speed each controller
/// drives while the mass grows, against the reference.
fn cleanup_figure(folder: &Path, clean: &LabResults) -> Result<(), Box<dyn std::error::Error>> {
    let runs: Vec<_> = (0..clean.names.len())
        .rev()
        .filter_map(|i| clean.run(i, LabCase::C, 1))
        .collect();
    let Some(first) = runs.first() else {
        return Ok(());
    };
    let mut lines = vec![(
        "reference".to_string(),
        first.log.v.iter().map(|x| x.0).collect::<Vec<_>>(),
    )];
    for r in &runs {
        lines.push((
            clean.names[r.candidate].clone(),
            r.log.v.iter().map(|x| x.1).collect(),
        ));
    }
    time_plot(
        &folder.join("cleanup_velocity_case_c.svg"),
        "Clean-up, case C: linear velocity while the mass grows 7.7 → 11.55 kg (seed 1)",
        "v [m/s]",
        &first.log.t,
        &lines,
    )?;
    let mut paths = vec![("reference".to_string(), first.log.reference.clone())];
    for r in &runs {
        paths.push((clean.names[r.candidate].clone(), r.log.path.clone()));
    }
    xy_plot(
        &folder.join("cleanup_path_case_c.svg"),
        "Clean-up, case C: reference and driven paths (seed 1)",
        &paths,
    )
}
