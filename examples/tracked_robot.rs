//! The paper's path-tracking protocols on the simulated tracked robot:
//! Section 5.1 (Tables 2-4: the lab robot on three grounds, ADRC against
//! PI) and Section 4.2 (Table 1: a 150 kg skid drive following an L path
//! with a pure-pursuit planner, PI, ADRC, and a slip-estimating unicycle
//! approach).
//!
//! `cargo run --release --features sim --example tracked_robot [folder]`
//!
//! Prints the tables next to the paper's values and writes SVG figures into
//! the folder (default `figures/tracked`).

use std::path::{Path, PathBuf};

use adrc::sim::{
    rounded_l, Ground, Metrics, ObstacleGround, PurePursuit, ReferenceSchedule, Rng, Sensors,
    SplitGround, TrackedVehicle, UniformGround, VehicleParams,
};
use adrc::{
    AdrcConfig, Channel, Discretization, MixerConfig, ObserverGains, PiConfig, PiGains, Velocities,
    VelocityConfig, VelocityController,
};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use plotters::prelude::*;

/// The floor's friction in the lab (rubber-like tracks on a smooth floor).
const FLOOR: f64 = 0.6;

/// A logged run.
#[derive(Default, Clone)]
struct Log {
    t: Vec<f64>,
    path: Vec<(f64, f64)>,
    reference: Vec<(f64, f64)>,
    omega: Vec<(f64, f64)>, // (reference, actual)
    v: Vec<(f64, f64)>,
    d_hat: Vec<(f64, f64)>, // (torque, force) estimates
}

/// Section 5.1: the step schedule driven open loop in the path (no position
/// feedback, as on the robot), velocity loops at 100 Hz.
fn run_lab<L: Channel<f64>>(
    mut controller: VelocityController<f64, L>,
    ground: &dyn Ground,
    seed: u64,
) -> (Metrics, Log) {
    let params = VehicleParams::paper_robot();
    let mut robot = TrackedVehicle::new(params);
    let period = controller.period();
    let mut sensors = Sensors::paper(period, seed);
    let schedule = ReferenceSchedule::paper();
    let substeps = 100;
    let h = period / f64::from(substeps);
    let mut log = Log::default();
    let (mut e_omega, mut e_v) = (Vec::new(), Vec::new());
    let steps = (schedule.duration() / period).round() as usize;
    for k in 0..steps {
        let t = period * k as f64;
        let reading = sensors.read(&robot);
        let (v_ref, w_ref) = schedule.at(t);
        let out = controller.step(
            Velocities {
                linear: v_ref,
                angular: w_ref,
            },
            Velocities {
                linear: reading.v,
                angular: reading.omega,
            },
        );
        let s = *robot.state();
        let (rx, ry, _) = schedule.pose(t);
        log.t.push(t);
        log.path.push((s.x, s.y));
        log.reference.push((rx, ry));
        log.omega.push((w_ref, s.omega));
        log.v.push((v_ref, s.v));
        log.d_hat
            .push((out.angular.disturbance, out.linear.disturbance));
        // the paper measures the velocities with motion capture: the truth
        e_omega.push(w_ref - s.omega);
        e_v.push(v_ref - s.v);
        for _ in 0..substeps {
            robot.step([out.tracks.left, out.tracks.right], h, ground);
        }
    }
    (Metrics::new(&log.reference, &log.path, &e_omega, &e_v), log)
}

/// The three grounds of Section 5.1 for a seed.
fn lab_ground(case: char, seed: u64) -> Box<dyn Ground + Send + Sync> {
    let path = rounded_l(1.5, 0.5);
    let half = VehicleParams::paper_robot().track_spacing / 2.0;
    match case {
        'A' => Box::new(UniformGround { friction: FLOOR }),
        // loose obstacles under the right track: slippery where they lie
        'B' => Box::new(ObstacleGround::loose_one_side(
            FLOOR, 0.15, &path, half, 12, seed,
        )),
        // fixed obstacles under both tracks: short resistance bumps
        _ => Box::new(ObstacleGround::fixed_both_sides(
            FLOOR, 0.25, &path, half, 12, seed,
        )),
    }
}

/// The slip-estimating approach the paper compares against in Section 4.2
/// (its reference [15]): a unicycle with longitudinal and angular slip
/// `ẋ = (1−α)v cos θ, ẏ = (1−α)v sin θ, θ̇ = (1−β)ω`, `[x, y, θ, α, β]`
/// estimated by an extended Kalman filter from the pose measurements, and
/// the planner's commands divided by `(1 − α̂)`, `(1 − β̂)`.
struct SlipEkf {
    x: SVector<f64, 5>,
    p: SMatrix<f64, 5, 5>,
    q: SMatrix<f64, 5, 5>,
    r: Matrix3<f64>,
}

impl SlipEkf {
    fn new(pose: (f64, f64, f64)) -> Self {
        let mut q = SMatrix::<f64, 5, 5>::identity() * 1e-6;
        // the paper's Q for the slip parameters and R for the pose
        q[(3, 3)] = 3e-4;
        q[(4, 4)] = 3e-4;
        Self {
            x: SVector::from([pose.0, pose.1, pose.2, 0.0, 0.0]),
            p: SMatrix::identity() * 1e-3,
            q,
            r: Matrix3::identity() * 8.3e-4,
        }
    }

    fn predict(&mut self, v: f64, w: f64, dt: f64) {
        let (th, a, b) = (self.x[2], self.x[3], self.x[4]);
        let (s, c) = th.sin_cos();
        self.x[0] += dt * (1.0 - a) * v * c;
        self.x[1] += dt * (1.0 - a) * v * s;
        self.x[2] += dt * (1.0 - b) * w;
        let mut f = SMatrix::<f64, 5, 5>::identity();
        f[(0, 2)] = -dt * (1.0 - a) * v * s;
        f[(0, 3)] = -dt * v * c;
        f[(1, 2)] = dt * (1.0 - a) * v * c;
        f[(1, 3)] = -dt * v * s;
        f[(2, 4)] = -dt * w;
        self.p = f * self.p * f.transpose() + self.q;
    }

    fn correct(&mut self, z: Vector3<f64>) {
        let h = SMatrix::<f64, 3, 5>::from_fn(|i, j| if i == j { 1.0 } else { 0.0 });
        let mut y = z - h * self.x;
        y[2] = y[2].sin().atan2(y[2].cos());
        let s = h * self.p * h.transpose() + self.r;
        if let Some(si) = s.try_inverse() {
            let k = self.p * h.transpose() * si;
            self.x += k * y;
            self.p = (SMatrix::<f64, 5, 5>::identity() - k * h) * self.p;
        }
        self.x[3] = self.x[3].clamp(-0.5, 0.8);
        self.x[4] = self.x[4].clamp(-0.5, 0.8);
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Follower {
    Pi,
    Adrc,
    SlipEkf,
}

/// Section 4.2: pure pursuit at 10 Hz on noisy poses, velocity loops at
/// 50 Hz on noisy velocities. PMAE here is the mean distance to the path.
fn run_skid(kind: Follower, ground: &dyn Ground, seed: u64) -> (f64, Log) {
    let params = VehicleParams::skid_drive();
    let mixer = MixerConfig {
        sprocket_diameter: params.sprocket_diameter,
        track_spacing: params.track_spacing,
        torque_limit: params.torque_limit,
        policy: adrc::SaturationPolicy::PerTrack,
    };
    let period = 0.02;
    let pi = |inertia: f64, kp: f64, ki: f64| PiConfig {
        inertia,
        controller: PiGains::Explicit { kp, ki },
        output_limit: None,
        plausibility: Default::default(),
    };
    let adrc = |inertia: f64, kp: f64, ki: f64| AdrcConfig {
        inertia,
        controller: PiGains::Explicit { kp, ki },
        observer: ObserverGains::Explicit {
            l: 60.0,
            eta: 900.0,
        },
        discretization: Discretization::ForwardEuler,
        output_limit: None,
        plausibility: Default::default(),
    };
    // the channels are bounded by the mixer's own limits, 240 N·m and 800 N
    // (eqs. 13-14)
    let pi_cfg = VelocityConfig {
        period,
        angular: pi(10.0, 100.0, 3.0),
        linear: pi(150.0, 1000.0, 10.0),
        mixer,
        conditioning: Default::default(),
    };
    let adrc_cfg = VelocityConfig {
        period,
        angular: adrc(10.0, 100.0, 3.0),
        linear: adrc(150.0, 1000.0, 10.0),
        mixer,
        conditioning: Default::default(),
    };
    enum Ctrl {
        Pi(Box<VelocityController<f64, adrc::Pi<f64>>>),
        Adrc(Box<VelocityController<f64, adrc::Adrc<f64>>>),
    }
    let mut ctrl = match kind {
        Follower::Adrc => Ctrl::Adrc(Box::new(VelocityController::new(&adrc_cfg).expect("valid"))),
        _ => Ctrl::Pi(Box::new(VelocityController::new(&pi_cfg).expect("valid"))),
    };
    let path = rounded_l(1.5, 1.5);
    let mut follower = PurePursuit::new(path, 0.8, 0.6);
    let mut robot = TrackedVehicle::new(params);
    let mut rng = Rng::new(seed);
    let mut ekf = SlipEkf::new((0.0, 0.0, 0.0));
    let h = 5e-5;
    let substeps = (period / h).round() as usize;
    let mut command = (0.0, 0.0);
    let mut log = Log::default();
    let mut distance = Vec::new();
    for k in 0..(60.0 / period) as usize {
        let t = period * k as f64;
        let s = *robot.state();
        if k % 5 == 0 {
            // 10 Hz: the planner on the localization's noisy pose
            let noisy = (
                s.x + rng.range(-0.05, 0.05),
                s.y + rng.range(-0.05, 0.05),
                s.theta + rng.range(-0.05, 0.05),
            );
            if kind == Follower::SlipEkf {
                ekf.correct(Vector3::new(noisy.0, noisy.1, noisy.2));
            }
            match follower.command(noisy.0, noisy.1, noisy.2) {
                None => break,
                Some((v, w)) => {
                    command = if kind == Follower::SlipEkf {
                        (v / (1.0 - ekf.x[3]), w / (1.0 - ekf.x[4]))
                    } else {
                        (v, w)
                    };
                }
            }
        }
        if kind == Follower::SlipEkf {
            ekf.predict(command.0, command.1, period);
        }
        let reference = Velocities {
            linear: command.0,
            angular: command.1,
        };
        let measured = Velocities {
            linear: s.v + rng.range(-0.03, 0.03),
            angular: s.omega + rng.range(-0.03, 0.03),
        };
        let tracks = match &mut ctrl {
            Ctrl::Pi(c) => c.step(reference, measured).tracks,
            Ctrl::Adrc(c) => c.step(reference, measured).tracks,
        };
        log.t.push(t);
        log.path.push((s.x, s.y));
        distance.push(follower.distance(s.x, s.y));
        for _ in 0..substeps {
            robot.step([tracks.left, tracks.right], h, ground);
        }
    }
    (
        distance.iter().sum::<f64>() / distance.len().max(1) as f64,
        log,
    )
}

fn main() {
    let folder = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("figures/tracked"));
    std::fs::create_dir_all(&folder).expect("create the output folder");
    let started = std::time::Instant::now();

    // ---- Section 5.1: 3 cases × 3 seeds × 2 controllers, on two threads
    let adrc_cfg = VelocityConfig::<f64>::paper_experiment();
    let pi_cfg = VelocityConfig::<f64, PiConfig<f64>>::paper_pi_baseline();
    let jobs: Vec<(char, u64)> = ['A', 'B', 'C']
        .iter()
        .flat_map(|&c| (1..=3).map(move |s| (c, s)))
        .collect();
    let lab = |&(case, seed): &(char, u64)| {
        let ground = lab_ground(case, seed);
        let a = run_lab(
            VelocityController::new(&adrc_cfg).expect("valid"),
            ground.as_ref(),
            seed,
        );
        let p = run_lab(
            VelocityController::new(&pi_cfg).expect("valid"),
            ground.as_ref(),
            seed,
        );
        (case, seed, a, p)
    };
    let skid_jobs: Vec<(usize, Follower)> = (0..2)
        .flat_map(|c| [Follower::Pi, Follower::Adrc, Follower::SlipEkf].map(|f| (c, f)))
        .collect();
    let skid = |&(case, kind): &(usize, Follower)| {
        let ground: Box<dyn Ground> = if case == 0 {
            Box::new(UniformGround { friction: 0.7 })
        } else {
            Box::new(SplitGround {
                left: 0.7,
                right: 0.08,
            })
        };
        (case, kind, run_skid(kind, ground.as_ref(), 7 + case as u64))
    };
    let (lab_results, skid_results) = std::thread::scope(|scope| {
        // the lab runs split over two threads, the skid runs on this one
        let other = scope.spawn(|| jobs.iter().skip(5).map(lab).collect::<Vec<_>>());
        let mut first: Vec<_> = jobs.iter().take(5).map(lab).collect();
        let skid: Vec<_> = skid_jobs.iter().map(skid).collect();
        first.extend(other.join().expect("simulation thread"));
        (first, skid)
    });

    println!("Section 5.1 protocol on the simulated lab robot (m = 7.7 kg, J = 0.2 kg·m², 100 Hz)");
    println!("paper values in brackets; each case the mean of three seeds\n");
    let paper = [
        (
            "Table 2: PMAE (m)",
            [0.313, 0.431, 0.402, 0.382],
            [0.238, 0.365, 0.346, 0.316],
        ),
        (
            "Table 3: mean ω error (rad/s)",
            [0.0038, 0.0260, 0.0060, 0.0119],
            [-0.0043, 0.0087, 0.0064, 0.0064],
        ),
        (
            "Table 4: mean v error (m/s)",
            [0.0233, 0.0404, 0.0335, 0.0321],
            [0.0048, 0.0250, 0.0193, 0.0163],
        ),
    ];
    let metric = |m: &Metrics, i: usize| match i {
        0 => m.pmae,
        1 => m.omega_mean,
        2 => m.v_mean,
        3 => m.omega_mae,
        4 => m.v_mae,
        5 => m.omega_rms,
        _ => m.v_rms,
    };
    let mean_of = |case: char, adrc: bool, i: usize| {
        let v: Vec<f64> = lab_results
            .iter()
            .filter(|r| r.0 == case)
            .map(|r| metric(if adrc { &(r.2).0 } else { &(r.3).0 }, i))
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    for (i, (title, pi_paper, adrc_paper)) in paper.iter().enumerate() {
        println!("{title}");
        println!(
            "{:<6} {:>18} {:>18} {:>18} {:>18}",
            "", "Case A", "Case B", "Case C", "Average"
        );
        for (name, adrc, paper) in [("PI", false, pi_paper), ("ADRC", true, adrc_paper)] {
            let vals: Vec<f64> = ['A', 'B', 'C']
                .iter()
                .map(|&c| mean_of(c, adrc, i))
                .collect();
            let avg = vals.iter().sum::<f64>() / 3.0;
            print!("{name:<6}");
            for (v, p) in vals.iter().chain([avg].iter()).zip(paper.iter()) {
                print!(" {:>9.4} [{:>7.4}]", v, p);
            }
            println!();
        }
        let improvement = |adrc: f64, pi: f64| 100.0 * (pi.abs() - adrc.abs()) / pi.abs();
        let (a, p): (Vec<f64>, Vec<f64>) = ['A', 'B', 'C']
            .iter()
            .map(|&c| (mean_of(c, true, i).abs(), mean_of(c, false, i).abs()))
            .unzip();
        println!(
            "ADRC over PI, |average|: {:+.1} %\n",
            improvement(a.iter().sum::<f64>() / 3.0, p.iter().sum::<f64>() / 3.0)
        );
    }
    println!("Velocity errors a signed mean hides (mean absolute / RMS)");
    println!(
        "{:<6} {:>24} {:>24} {:>24}",
        "", "Case A", "Case B", "Case C"
    );
    for (name, adrc) in [("PI", false), ("ADRC", true)] {
        for (label, i, j) in [("ω", 3, 5), ("v", 4, 6)] {
            print!("{name:<4} {label}");
            for c in ['A', 'B', 'C'] {
                print!(
                    " {:>11.4} / {:>9.4}",
                    mean_of(c, adrc, i),
                    mean_of(c, adrc, j)
                );
            }
            println!();
        }
    }

    println!("\nSection 4.2 protocol: 150 kg skid drive, pure pursuit at 10 Hz on noisy poses, loops at 50 Hz");
    println!("PMAE (m) as the mean distance to the path; paper values in brackets\n");
    println!(
        "{:<24} {:>18} {:>18} {:>18}",
        "", "Case 1 (0.7/0.7)", "Case 2 (0.7/0.08)", "Average"
    );
    for (kind, name, paper) in [
        (Follower::Pi, "PI", [0.236, 0.507, 0.372]),
        (Follower::Adrc, "ADRC (this paper)", [0.127, 0.254, 0.191]),
        (Follower::SlipEkf, "slip EKF [15]", [0.195, 0.386, 0.291]),
    ] {
        let v: Vec<f64> = (0..2)
            .map(|c| {
                skid_results
                    .iter()
                    .find(|r| r.0 == c && r.1 == kind)
                    .map_or(f64::NAN, |r| (r.2).0)
            })
            .collect();
        let avg = (v[0] + v[1]) / 2.0;
        print!("{name:<24}");
        for (x, p) in [v[0], v[1], avg].iter().zip(paper) {
            print!(" {:>9.4} [{:>6.3}]", x, p);
        }
        println!();
    }

    figures(&folder, &lab_results, &skid_results).expect("write the figures");
    println!(
        "\nfigures written to {} ({:.1} s)",
        folder.display(),
        started.elapsed().as_secs_f64()
    );
}

type LabResult = (char, u64, (Metrics, Log), (Metrics, Log));
type SkidResult = (usize, Follower, (f64, Log));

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
    lab: &[LabResult],
    skid: &[SkidResult],
) -> Result<(), Box<dyn std::error::Error>> {
    for case in ['A', 'B', 'C'] {
        let Some(r) = lab.iter().find(|r| r.0 == case && r.1 == 1) else {
            continue;
        };
        xy_plot(
            &folder.join(format!("lab_path_case_{}.svg", case.to_ascii_lowercase())),
            &format!("Section 5.1, case {case}: reference and driven paths (seed 1)"),
            &[
                ("reference".into(), (r.2).1.reference.clone()),
                ("ADRC".into(), (r.2).1.path.clone()),
                ("PI".into(), (r.3).1.path.clone()),
            ],
        )?;
    }
    if let Some(r) = lab.iter().find(|r| r.0 == 'B' && r.1 == 1) {
        let (a, p) = (&(r.2).1, &(r.3).1);
        time_plot(
            &folder.join("lab_velocity_case_b.svg"),
            "Case B: angular velocity (reference, ADRC, PI)",
            "ω [rad/s]",
            &a.t,
            &[
                ("reference".into(), a.omega.iter().map(|x| x.0).collect()),
                ("ADRC".into(), a.omega.iter().map(|x| x.1).collect()),
                ("PI".into(), p.omega.iter().map(|x| x.1).collect()),
            ],
        )?;
        time_plot(
            &folder.join("lab_linear_velocity_case_b.svg"),
            "Case B: linear velocity (reference, ADRC, PI)",
            "v [m/s]",
            &a.t,
            &[
                ("reference".into(), a.v.iter().map(|x| x.0).collect()),
                ("ADRC".into(), a.v.iter().map(|x| x.1).collect()),
                ("PI".into(), p.v.iter().map(|x| x.1).collect()),
            ],
        )?;
    }
    for case in ['B', 'C'] {
        if let Some(r) = lab.iter().find(|r| r.0 == case && r.1 == 1) {
            let a = &(r.2).1;
            time_plot(
                &folder.join(format!(
                    "lab_disturbance_case_{}.svg",
                    case.to_ascii_lowercase()
                )),
                &format!("Case {case}: ADRC's estimated total disturbances"),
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
    for case in 0..2 {
        let mut lines = vec![("path".to_string(), rounded_l(1.5, 1.5))];
        for (kind, name) in [
            (Follower::Pi, "PI"),
            (Follower::Adrc, "ADRC"),
            (Follower::SlipEkf, "slip EKF [15]"),
        ] {
            if let Some(r) = skid.iter().find(|r| r.0 == case && r.1 == kind) {
                lines.push((name.into(), (r.2).1.path.clone()));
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
