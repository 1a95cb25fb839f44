//! `adrc simulate`: a step and disturbance test of a configuration on the
//! crate's plant, every term of every sample to CSV, optionally plotted.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use adrc::sim::{Ground, Side, TrackedVehicle, VehicleParams};
use adrc::{
    ControllerOutput, PlantConfig, SaturatedScalarPlant, TrackMixer, Velocities, VelocityConfig,
    VelocityController,
};
use serde_json::Value;

use crate::{files, Failure};

/// Simulate a step and disturbance test, every term to CSV, plots to SVG.
///
/// A speed step at 0.5 s, a yaw-rate step at 1 s, then a drag force and a
/// turning torque stepping on at half the run, on two saturated scalar plants
/// (the crate's `SaturatedScalarPlant`, eqs. 15-16, advanced exactly over
/// each period) fed the force and torque the tracks deliver.
///
/// The plant's mass and yaw inertia default to the configuration's own;
/// set them to see a heavier robot. The CSV has one row per period: the
/// time, the plant's inertias, velocities and disturbances, then every
/// term of the controller's output (`tracks.*`, `angular.*`, `linear.*`,
/// `conditioning.*`; flags as 0/1).
#[derive(clap::Args)]
#[command(after_help = crate::EXIT_CODES)]
pub struct Args {
    /// The configuration (TOML, or JSON by its extension)
    config: PathBuf,
    /// The plant's mass (kg); default the configuration's linear inertia
    #[arg(long, value_name = "M")]
    mass: Option<f64>,
    /// The plant's yaw inertia (kg·m²); default the configuration's angular inertia
    #[arg(long, value_name = "J")]
    yaw: Option<f64>,
    /// Transport delay between the controller and the plant, in seconds (not
    /// samples, unlike a configuration's `actuator.delay`), rounded to whole
    /// periods; at most 1 s
    #[arg(long, value_name = "D", default_value_t = 0.0)]
    delay: f64,
    /// Length of the run (s)
    #[arg(long, value_name = "S", default_value_t = 6.0)]
    duration: f64,
    /// The speed step (m/s) at 0.5 s
    #[arg(long, value_name = "V", default_value_t = 0.5)]
    speed: f64,
    /// The yaw-rate step (rad/s) at 1 s
    #[arg(long, value_name = "W", default_value_t = 0.5)]
    yaw_rate: f64,
    /// The drag force (N) stepping on at half the run; default a fifth of F_max
    #[arg(long, value_name = "F")]
    force: Option<f64>,
    /// The turning torque (N·m) stepping on at half the run; default a fifth of τ̄max
    #[arg(long, value_name = "TAU")]
    torque: Option<f64>,
    /// The plant: two scalar channels (exact, the certificates' model), or
    /// the crate's tracked-vehicle simulator (`adrc::sim`: track slip,
    /// skid moment, rolling resistance)
    #[arg(long, value_enum, default_value = "scalar")]
    plant: PlantKind,
    /// The tracked plant's ground friction coefficient
    #[arg(long, value_name = "MU", default_value_t = 0.6)]
    friction: f64,
    /// The tracked plant's disturbance: extra rolling resistance (a
    /// coefficient of the load) under the right track from half the run, a
    /// drag and a turning torque at once
    #[arg(long, value_name = "R", default_value_t = 0.05)]
    resistance: f64,
    /// Where to write the samples
    #[arg(long, value_name = "OUT.csv")]
    csv: PathBuf,
    /// Where to draw the velocities and the track torques (SVG)
    #[arg(long, value_name = "OUT.svg")]
    svg: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlantKind {
    /// `SaturatedScalarPlant` per channel, with force and torque steps
    Scalar,
    /// `adrc::sim::TrackedVehicle`, the lab robot's tracks and ground scaled
    /// to the configuration's robot, with a resistance step under one track
    Tracked,
}

/// The ground of the tracked plant: uniform friction, and the extra
/// resistance under the right track once the disturbance is on.
struct StepGround {
    friction: f64,
    resistance: f64,
}

impl Ground for StepGround {
    fn friction(&self, _: Side, _: f64, _: f64) -> f64 {
        self.friction
    }
    fn resistance(&self, side: Side, _: f64, _: f64) -> f64 {
        if side == Side::Right {
            self.resistance
        } else {
            0.0
        }
    }
}

/// The tracked vehicle for a configuration: its geometry and motors, the
/// given mass and yaw inertia, and the track and ground constants of the
/// paper's lab robot scaled to its size (the track mass with the mass, the
/// contact length with the track spacing). The tracks' mass adds to what
/// the force accelerates, as on a real robot.
fn vehicle(config: &VelocityConfig<f64>, mass: f64, yaw: f64) -> VehicleParams {
    let lab = VehicleParams::paper_robot();
    let size = config.mixer.track_spacing / lab.track_spacing;
    let weight = mass / lab.mass;
    VehicleParams {
        mass,
        inertia: yaw,
        track_spacing: config.mixer.track_spacing,
        sprocket_diameter: config.mixer.sprocket_diameter,
        torque_limit: config.mixer.torque_limit,
        contact_length: lab.contact_length * size,
        track_mass: lab.track_mass * weight,
        track_damping: lab.track_damping * weight,
        ..lab
    }
}

/// The terms of an output as `(dotted name, value)`, in a fixed order,
/// from its serde form: every field the library reports, without a list
/// here to fall behind it.
fn flatten(v: &Value, at: &str, out: &mut Vec<(String, f64)>) {
    let name = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match v {
        Value::Object(map) => map.iter().for_each(|(k, sub)| flatten(sub, &name(k), out)),
        Value::Bool(b) => out.push((at.to_string(), f64::from(u8::from(*b)))),
        Value::Number(n) => out.push((at.to_string(), n.as_f64().unwrap_or(f64::NAN))),
        // a non-finite term serializes as null
        _ => out.push((at.to_string(), f64::NAN)),
    }
}

fn positive(name: &str, x: f64) -> Result<f64, Failure> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Failure::usage(format!(
            "--{name} must be positive, not {x}"
        )))
    }
}

struct Sample {
    t: f64,
    reference: (f64, f64),
    velocity: (f64, f64),
    out: ControllerOutput<f64>,
}

pub fn run(args: &Args) -> Result<(), Failure> {
    let parsed = files::parse::<VelocityConfig<f64>>(&args.config)?;
    let config = parsed.value;
    let mut controller = VelocityController::new(&config)
        .map_err(|e| files::refusal(&args.config, &parsed.tree, &e))?;
    let mixer = TrackMixer::new(&config.mixer)
        .map_err(|e| files::refusal(&args.config, &parsed.tree, &e))?;
    let mass = positive("mass", args.mass.unwrap_or(config.linear.inertia))?;
    let yaw = positive("yaw", args.yaw.unwrap_or(config.angular.inertia))?;
    let duration = positive("duration", args.duration)?;
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        return Err(Failure::usage("--delay must be zero or positive"));
    }
    let t = config.period;
    // an actuator's delay is milliseconds: a second or more is most likely
    // a count of samples, as a configuration's `actuator.delay` is
    if args.delay > 1.0 {
        return Err(Failure::usage(format!(
            "--delay {} is in seconds and longer than any actuator's: {} samples would be \
             --delay {}",
            args.delay,
            args.delay,
            args.delay * t
        )));
    }
    let force = args.force.unwrap_or(0.2 * mixer.force_limit());
    let torque = args.torque.unwrap_or(0.2 * mixer.torque_limit());
    let plant = |inertia| {
        SaturatedScalarPlant::new(
            &PlantConfig {
                inertia,
                // the mixer saturates the tracks; the plant takes what they deliver
                input_limit: None,
                panels: 1,
            },
            0.0,
        )
        .map_err(|e| Failure::usage(format!("the plant: {e}")))
    };
    let (mut linear, mut angular) = (plant(mass)?, plant(yaw)?);
    let tracked = args.plant == PlantKind::Tracked;
    if tracked && !(args.friction.is_finite() && args.friction > 0.0) {
        return Err(Failure::usage("--friction must be positive"));
    }
    if tracked && !(args.resistance.is_finite() && args.resistance >= 0.0) {
        return Err(Failure::usage("--resistance must be zero or positive"));
    }
    let mut robot = TrackedVehicle::new(vehicle(&config, mass, yaw));
    // integration steps of at most 100 µs, those of the crate's protocols
    let substeps = (t / 1e-4).ceil().max(1.0) as u32;
    let lag = (args.delay / t).round() as usize;
    let mut queue: VecDeque<(f64, f64)> = std::iter::repeat_n((0.0, 0.0), lag).collect();
    let on = duration / 2.0;
    let steps = (duration / t).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    for k in 0..steps {
        // in whole nanoseconds, so that the CSV reads 2.8 and not 2.8000000000000003
        let time = (k as f64 * t * 1e9).round() / 1e9;
        let reference = (
            if time >= 0.5 { args.speed } else { 0.0 },
            if time >= 1.0 { args.yaw_rate } else { 0.0 },
        );
        let velocity = if tracked {
            (robot.state().v, robot.state().omega)
        } else {
            (linear.output(), angular.output())
        };
        let out = controller.step(
            Velocities {
                linear: reference.0,
                angular: reference.1,
            },
            Velocities {
                linear: velocity.0,
                angular: velocity.1,
            },
        );
        if tracked {
            queue.push_back((out.tracks.left, out.tracks.right));
            let (left, right) = queue.pop_front().unwrap_or_default();
            let ground = StepGround {
                friction: args.friction,
                resistance: if time >= on { args.resistance } else { 0.0 },
            };
            let h = t / f64::from(substeps);
            for _ in 0..substeps {
                robot.step([left, right], h, &ground);
            }
        } else {
            queue.push_back((out.linear.applied, out.angular.applied));
            let (f, tau) = queue.pop_front().unwrap_or_default();
            // drag and turning resistance oppose the motion: negative d
            let load = |x: f64| move |s: f64| if s >= on { -x } else { 0.0 };
            linear.advance(f, time, t, load(force));
            angular.advance(tau, time, t, load(torque));
        }
        samples.push(Sample {
            t: time,
            reference,
            velocity,
            out,
        });
    }
    let disturbance = if tracked {
        Disturbance::Resistance(args.resistance)
    } else {
        Disturbance::Steps(force, torque)
    };
    write_csv(&args.csv, &samples, (mass, yaw), disturbance, on)?;
    if let Some(svg) = &args.svg {
        plot(svg, &samples, mixer.motor_limit())?;
    }
    let last = samples.last().map(|s| s.velocity).unwrap_or_default();
    let peak = samples
        .iter()
        .map(|s| s.out.tracks.left.abs().max(s.out.tracks.right.abs()))
        .fold(0.0, f64::max);
    let saturated = samples
        .iter()
        .filter(|s| s.out.tracks.left_saturated || s.out.tracks.right_saturated)
        .count();
    println!(
        "{} samples of {} s on a {mass} kg, {yaw} kg·m² {} plant{}: v = {:.4} m/s, ω = {:.4} rad/s at the end; \
         the largest track torque {peak:.3} of {} N·m, saturated in {saturated} samples; wrote {}{}",
        samples.len(),
        t,
        if tracked { "tracked" } else { "scalar" },
        if lag == 1 {
            " with 1 period of delay".to_owned()
        } else if lag > 1 {
            format!(" with {lag} periods of delay")
        } else {
            String::new()
        },
        last.0,
        last.1,
        mixer.motor_limit(),
        args.csv.display(),
        args.svg
            .as_ref()
            .map(|p| format!(" and {}", p.display()))
            .unwrap_or_default()
    );
    Ok(())
}

/// What steps on at half the run.
#[derive(Clone, Copy)]
enum Disturbance {
    /// A drag force (N) and a turning torque (N·m) on the scalar plants.
    Steps(f64, f64),
    /// A rolling-resistance coefficient under the right track.
    Resistance(f64),
}

fn write_csv(
    path: &Path,
    samples: &[Sample],
    (mass, yaw): (f64, f64),
    disturbance: Disturbance,
    on: f64,
) -> Result<(), Failure> {
    let io = |e: csv::Error| Failure::usage(format!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(io)?;
    let mut header = false;
    for s in samples {
        let mut terms = Vec::new();
        let value = serde_json::to_value(s.out)
            .map_err(|e| Failure::usage(format!("cannot serialize an output: {e}")))?;
        flatten(&value, "", &mut terms);
        let on = if s.t >= on { 1.0 } else { 0.0 };
        let d = match disturbance {
            Disturbance::Steps(f, tau) => [
                ("plant.force_disturbance", -f * on),
                ("plant.torque_disturbance", -tau * on),
            ],
            Disturbance::Resistance(r) => [
                ("plant.right_resistance", r * on),
                ("plant.left_resistance", 0.0),
            ],
        };
        let plant = [
            ("time", s.t),
            ("plant.mass", mass),
            ("plant.yaw_inertia", yaw),
            ("plant.linear", s.velocity.0),
            ("plant.angular", s.velocity.1),
            d[0],
            d[1],
            ("reference.linear", s.reference.0),
            ("reference.angular", s.reference.1),
        ];
        if !header {
            let names = plant
                .iter()
                .map(|p| p.0.to_string())
                .chain(terms.iter().map(|t| t.0.clone()));
            w.write_record(names).map_err(io)?;
            header = true;
        }
        let values = plant
            .iter()
            .map(|p| p.1)
            .chain(terms.iter().map(|t| t.1))
            .map(|x| x.to_string());
        w.write_record(values).map_err(io)?;
    }
    w.flush()
        .map_err(|e| Failure::usage(format!("cannot write {}: {e}", path.display())))
}

fn plot(path: &Path, samples: &[Sample], motor: f64) -> Result<(), Failure> {
    use plotters::prelude::*;
    let fail = |e: String| Failure::usage(format!("cannot draw {}: {e}", path.display()));
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let (top, bottom) = root.split_vertically(320);
    let end = samples.last().map_or(1.0, |s| s.t);
    let series = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().map(|s| (s.t, f(s))).collect()
    };
    let (v, vr) = (series(&|s| s.velocity.0), series(&|s| s.reference.0));
    let (w, wr) = (series(&|s| s.velocity.1), series(&|s| s.reference.1));
    panel(
        &top,
        ("velocities", "m/s, rad/s"),
        end,
        &[
            (&v, BLUE.mix(1.0), Some("v (m/s)")),
            (&vr, BLUE.mix(0.4), Some("v reference")),
            (&w, RED.mix(1.0), Some("ω (rad/s)")),
            (&wr, RED.mix(0.4), Some("ω reference")),
        ],
    )
    .map_err(fail)?;
    let left = series(&|s| s.out.tracks.left);
    let right = series(&|s| s.out.tracks.right);
    let limit = [(0.0, motor), (end, motor)];
    let neg = [(0.0, -motor), (end, -motor)];
    panel(
        &bottom,
        ("track torques", "N·m"),
        end,
        &[
            (&left, GREEN.mix(1.0), Some("left")),
            (&right, MAGENTA.mix(1.0), Some("right")),
            (&limit, BLACK.mix(0.5), Some("motor limit")),
            (&neg, BLACK.mix(0.5), None),
        ],
    )
    .map_err(fail)?;
    root.present().map_err(|e| fail(e.to_string()))
}

/// A line of a panel: its points, colour and legend (none for a line the
/// legend already names, as the limit's other side).
type Line<'a> = (
    &'a [(f64, f64)],
    plotters::style::RGBAColor,
    Option<&'a str>,
);

/// One panel of the plot over `[0, end]` s, with `(caption, y label)`, its
/// y range padded around the lines (and zero).
fn panel(
    area: &plotters::drawing::DrawingArea<
        plotters::backend::SVGBackend<'_>,
        plotters::coord::Shift,
    >,
    (caption, y_desc): (&str, &str),
    end: f64,
    lines: &[Line<'_>],
) -> Result<(), String> {
    use plotters::prelude::*;
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.0.iter().map(|p| p.1))
        .fold((0.0_f64, 0.0_f64), |(a, b), y| (a.min(y), b.max(y)));
    let pad = 0.1 * (hi - lo).max(1e-3);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..end, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_desc)
        .draw()
        .map_err(|e| e.to_string())?;
    for &(data, color, name) in lines {
        let drawn = chart
            .draw_series(LineSeries::new(data.iter().copied(), color))
            .map_err(|e| e.to_string())?;
        if let Some(name) = name {
            drawn
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}
