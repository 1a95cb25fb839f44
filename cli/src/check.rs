//! `adrc check`: validate a configuration and say what it guarantees.

use std::path::{Path, PathBuf};

use adrc::{AdrcConfig, Load, TuningRequest, VelocityConfig, VelocityController};
use serde::Deserialize;

use crate::{files, tune, words, Failure};

/// Validate a configuration and say in words what it guarantees.
///
/// Validates CONFIG.toml or CONFIG.json (every refusal names the field's
/// full path) and prints what it guarantees:
/// each channel's stability and inertia margins, and, with `--load`, the
/// track verdict (can the motors saturate?) with the errors it bounds.
#[derive(clap::Args)]
#[command(after_help = crate::EXIT_CODES)]
pub struct Args {
    /// The configuration (TOML, or JSON by its extension), as `adrc tune`
    /// writes it
    config: PathBuf,
    /// What the robot meets: a file with `[angular]` and `[linear]` loads
    /// (`class`, `disturbance_bound`, `initial_error`,
    /// `initial_estimation_error`, `measurement_noise`, optional `inertia`
    /// range), or the tuning request the configuration was tuned from
    #[arg(long, value_name = "LOAD.toml")]
    load: Option<PathBuf>,
}

/// A load file: one load per channel.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Loads {
    angular: Load<f64>,
    linear: Load<f64>,
}

/// The loads of `path`: a tuning request (it has a `period`) gives its
/// channels' loads over their inertia ranges, as `tune` certified them.
fn read_loads(path: &Path) -> Result<(Load<f64>, Load<f64>, serde_json::Value), Failure> {
    let text = files::read(path)?;
    let json = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let refused = |e: String| Failure::refused(format!("{}: {e}", path.display()));
    let is_request = files::parse_text::<serde_json::Value>(&text, json)
        .map_err(refused)?
        .tree
        .get("period")
        .is_some();
    if is_request {
        let p = files::parse_text::<TuningRequest<f64>>(&text, json).map_err(refused)?;
        let (a, l) = tune::loads(&p.value);
        Ok((a, l, p.tree))
    } else {
        let p = files::parse_text::<Loads>(&text, json).map_err(refused)?;
        Ok((p.value.angular, p.value.linear, p.tree))
    }
}

fn margin(m: &adrc::InertiaMargin<f64>, unit: &str) -> String {
    match m.max {
        Some(max) => format!("({:.4}, {:.4}) {unit}", m.min, max),
        None => format!("({:.4}, ∞) {unit}", m.min),
    }
}

pub fn run(args: &Args) -> Result<(), Failure> {
    let parsed = files::parse::<VelocityConfig<f64>>(&args.config)?;
    let config = parsed.value;
    let refusal = |e: adrc::Error| files::refusal(&args.config, &parsed.tree, &e);
    VelocityController::new(&config).map_err(refusal)?;
    println!(
        "{}: valid; sampled at {} s ({} Hz).",
        args.config.display(),
        config.period,
        1.0 / config.period
    );
    for (u, ch) in [
        (&words::ANGULAR, &config.angular),
        (&words::LINEAR, &config.linear),
    ] {
        let named = |e: adrc::Error| {
            refusal(adrc::Error {
                channel: Some(u.name),
                ..e
            })
        };
        let m = AdrcConfig::inertia_margins(ch, config.period).map_err(named)?;
        println!(
            "  {}: built for {} {}; stable for every constant true inertia in {} as it runs \
             (the continuous loop: {}).",
            u.name,
            ch.inertia,
            u.inertia,
            margin(&m.sampled, u.inertia),
            margin(&m.continuous, u.inertia)
        );
        // the robustness margins at the inertia the channel is built for:
        // how much unmodelled delay and gain error the loop survives
        let r = ch
            .margins(config.period, ch.inertia, ch.inertia)
            .map_err(named)?;
        let db = |g: Option<adrc::GainMargin<f64>>| {
            g.map_or_else(|| "unlimited".to_owned(), |g| format!("{:.1} dB", g.db))
        };
        // with a declared actuator the margins are beyond it
        let samples = |d: u32| {
            if d == 1 {
                "1 sample".to_owned()
            } else {
                format!("{d} samples")
            }
        };
        let beyond = match (ch.actuator.delay, ch.actuator.lag) {
            (0, None) => String::new(),
            (d, None) => format!(" beyond the declared {} of delay", samples(d)),
            (d, Some(lag)) => format!(
                " beyond the declared {} of delay and {:.1} ms of lag",
                samples(d),
                1e3 * lag
            ),
        };
        println!(
            "    margins{beyond}, at the inertia it is built for: delay {:.1} ms ({} whole \
             samples of extra input delay), phase {}, gain {} up and {} down, disk {:.3}.",
            1e3 * r.delay.seconds,
            r.delay.samples,
            r.phase
                .map_or_else(|| "unlimited".to_owned(), |p| format!("{:.1}°", p.degrees)),
            db(r.gain_up),
            db(r.gain_down),
            r.disk.distance
        );
    }
    let Some(load_path) = &args.load else {
        println!(
            "No load given: the track verdict (can the motors saturate?) needs what the robot \
             meets; pass --load LOAD.toml or the tuning request."
        );
        return Ok(());
    };
    let (angular, linear, tree) = read_loads(load_path)?;
    let certificate = config
        .track_compatibility(&angular, &linear)
        .map_err(|e| files::refusal(load_path, &tree, &e))?;
    print!(
        "{}",
        words::guarantee(&config, &angular, &linear, &certificate)
    );
    if certificate.compatible {
        Ok(())
    } else {
        Err(Failure::refused(format!(
            "{}: not certified with the load of {}",
            args.config.display(),
            load_path.display()
        )))
    }
}
