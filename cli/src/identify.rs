//! `adrc identify`: one channel's inertia and disturbance from a logged run.

use std::path::{Path, PathBuf};

use adrc::{DisturbanceModel, ErrorKind, Identified, Identifier};
use clap::ValueEnum;

use crate::{words, Failure};

/// The k of the printed interval: 98 % to 99 % coverage for the
/// jackknife's 7 to 15 degrees of freedom (`Identified::inertia_interval`).
const SIGMAS: f64 = 3.0;
/// Samples below which the identifier cannot run its jackknife.
const MIN_SAMPLES: usize = 64;
/// A time step this far from the period is jitter worth reporting ...
const JITTER: f64 = 0.01;
/// ... and one this many periods long is a gap: samples were lost, and the
/// summed model would integrate the input over time it did not act.
const GAP: f64 = 1.5;

#[derive(Clone, Copy, ValueEnum)]
pub enum Model {
    /// d = −d0
    Constant,
    /// d = −(d0 + c·y)
    Viscous,
    /// d = −(d0 + c·y + f·sgn y); the velocity must change sign
    Coulomb,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ChannelName {
    /// force (N) in, speed (m/s) out; the inertia is the mass
    Linear,
    /// torque (N·m) in, yaw rate (rad/s) out; the inertia is the yaw inertia
    Angular,
}

/// Identify one channel's inertia and disturbance from a logged run (CSV).
///
/// The log: a CSV with a header row, one row per control period, the input that acted (the force or torque the
/// tracks delivered, `ControllerOutput`'s `applied`) and the velocity
/// measured at that sample, before the input acted.
///
/// Prints the inertia with its 3-sigma interval, the disturbance
/// `d = −(d0 + c·y + f·sgn y)` fitted and the residual. Empty or `nan`
/// output cells are sensor dropouts, skipped and counted.
#[derive(clap::Args)]
#[command(after_help = crate::EXIT_CODES)]
pub struct Args {
    /// The log (CSV with a header row)
    log: PathBuf,
    /// Sample period (s); without it, a column named `time` (s) gives it
    #[arg(long, value_name = "T")]
    period: Option<f64>,
    /// The column of the input that acted (N or N·m)
    #[arg(long, value_name = "COLUMN")]
    input: String,
    /// The column of the measured velocity (m/s or rad/s)
    #[arg(long, value_name = "COLUMN")]
    output: String,
    /// Which disturbance terms are fitted
    #[arg(long, value_enum, default_value = "viscous")]
    model: Model,
    /// Which channel the log is of (units, and the table `--toml` writes)
    #[arg(long, value_enum, default_value = "linear")]
    channel: ChannelName,
    /// Write the channel's part of a tuning request (`[linear]` or
    /// `[angular]`) to stdout as TOML, the report going to stderr
    #[arg(long)]
    toml: bool,
}

/// One numeric column of the log, with the line of each row.
struct Log {
    input: Vec<f64>,
    output: Vec<f64>,
    time: Option<Vec<f64>>,
    lines: Vec<u64>,
}

fn read_log(path: &Path, input: &str, output: &str) -> Result<Log, Failure> {
    let bad = |m: String| Failure::refused(format!("{}: {m}", path.display()));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .map_err(|e| Failure::usage(format!("cannot read {}: {e}", path.display())))?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("no header row: {e}")))?
        .clone();
    let column = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            // a column that is not there is a wrong argument, not a bad log
            Failure::usage(format!(
                "{}: no column `{name}`; the header has {}",
                path.display(),
                headers
                    .iter()
                    .map(|h| format!("`{h}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    };
    let (ci, co) = (column(input)?, column(output)?);
    let ct = headers.iter().position(|h| h == "time");
    let mut log = Log {
        input: Vec::new(),
        output: Vec::new(),
        time: ct.map(|_| Vec::new()),
        lines: Vec::new(),
    };
    for record in reader.records() {
        let record = record.map_err(|e| bad(format!("{e}")))?;
        let line = record.position().map_or(0, |p| p.line());
        let cell = |c: usize, name: &str, dropout: bool| -> Result<f64, Failure> {
            let text = record.get(c).unwrap_or("");
            if dropout && (text.is_empty() || text.eq_ignore_ascii_case("nan")) {
                return Ok(f64::NAN);
            }
            match text.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(bad(format!(
                    "line {line}, column `{name}`: `{text}` is not a finite number"
                ))),
            }
        };
        log.input.push(cell(ci, input, false)?);
        log.output.push(cell(co, output, true)?);
        if let (Some(c), Some(t)) = (ct, log.time.as_mut()) {
            t.push(cell(c, "time", false)?);
        }
        log.lines.push(line);
    }
    Ok(log)
}

/// The period from `--period` or the `time` column, checked against the
/// time column when there is one: a gap or a step backwards is refused
/// (naming its line), jitter is reported.
fn period(args: &Args, log: &Log) -> Result<(f64, String), Failure> {
    let bad = |m: String| Failure::refused(format!("{}: {m}", args.log.display()));
    let Some(time) = &log.time else {
        return match args.period {
            Some(t) => Ok((t, format!("period {t} s (given)"))),
            None => Err(Failure::usage(format!(
                "{}: no `time` column: give the sample period with --period T",
                args.log.display()
            ))),
        };
    };
    if time.len() < 2 {
        return Err(bad(format!(
            "{} samples: at least {MIN_SAMPLES} are needed",
            time.len()
        )));
    }
    let steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    // the mean step (jitter averages out; a gap is refused below), freed of
    // the rounding of the logged times (a time column of 0.00, 0.02, ...
    // has steps of 0.0199999999999996)
    let mean = (time[time.len() - 1] - time[0]) / (time.len() - 1) as f64;
    let t = args.period.unwrap_or_else(|| significant(mean, 6));
    if !(t.is_finite() && t > 0.0) {
        return Err(bad(format!(
            "the `time` column does not increase (mean step {mean} s)"
        )));
    }
    if let Some(given) = args.period {
        if (mean - given).abs() > JITTER * given {
            return Err(Failure::usage(format!(
                "{}: --period {given} s disagrees with the `time` column (mean step {} s)",
                args.log.display(),
                significant(mean, 6)
            )));
        }
    }
    let mut worst = (0.0_f64, 0usize);
    for (i, &dt) in steps.iter().enumerate() {
        let line = log.lines[i + 1];
        if dt <= 0.0 {
            return Err(bad(format!(
                "line {line}: time {} s does not follow {} s: the log is not in time order",
                time[i + 1],
                time[i]
            )));
        }
        if dt > GAP * t {
            return Err(bad(format!(
                "line {line}: a gap in time, {dt:.6} s after the row before ({:.1} periods of {t} s): \
                 samples were lost; identify each unbroken stretch on its own",
                dt / t
            )));
        }
        let deviation = (dt - t).abs() / t;
        if deviation > worst.0 {
            worst = (deviation, i + 1);
        }
    }
    let source = if args.period.is_some() {
        "given, checked against the `time` column"
    } else {
        "from the `time` column"
    };
    let note = if worst.0 > JITTER {
        format!(
            "period {t} s ({source}); NOT uniform: steps differ from it by up to {:.1} % \
             (line {}), which the fit, made for a fixed period, books as disturbance",
            100.0 * worst.0,
            log.lines[worst.1]
        )
    } else {
        format!(
            "period {t} s ({source}; uniform: every step within {:.2} % of it)",
            100.0 * worst.0
        )
    };
    Ok((t, note))
}

pub fn run(args: &Args) -> Result<(), Failure> {
    let log = read_log(&args.log, &args.input, &args.output)?;
    let bad = |m: String| Failure::refused(format!("{}: {m}", args.log.display()));
    if log.input.len() < MIN_SAMPLES {
        return Err(bad(format!(
            "{} samples: too short, at least {MIN_SAMPLES} are needed",
            log.input.len()
        )));
    }
    let (t, period_note) = period(args, &log)?;
    let model = match args.model {
        Model::Constant => DisturbanceModel::Constant,
        Model::Viscous => DisturbanceModel::Viscous,
        Model::Coulomb => DisturbanceModel::Coulomb,
    };
    let mut id = Identifier::new(t, model).map_err(|e| bad(format!("--period: {e}")))?;
    for (&u, &y) in log.input.iter().zip(&log.output) {
        // the cells were checked finite: the identifier refuses nothing here
        id.push(u, y).map_err(|e| bad(e.to_string()))?;
    }
    let fit = id.estimate().map_err(|e| bad(not_identified(&e, args)))?;
    let units = match args.channel {
        ChannelName::Linear => &words::LINEAR,
        ChannelName::Angular => &words::ANGULAR,
    };
    let interval = fit
        .inertia_interval(SIGMAS)
        .map_err(|e| bad(not_identified(&e, args)))?;
    let report = report(args, &fit, interval, units, &period_note);
    if args.toml {
        eprint!("{report}");
        print!("{}", request_part(&fit, interval, units, &log));
    } else {
        print!("{report}");
    }
    Ok(())
}

/// The identifier's refusal with the log's own column names for what it
/// calls `applied` and `measured`.
fn not_identified(e: &adrc::Error, args: &Args) -> String {
    let what = match e.parameter {
        "applied" => format!("the input column `{}`", args.input),
        "measured" => format!("the output column `{}`", args.output),
        p => format!("`{p}`"),
    };
    match e.kind {
        ErrorKind::NotExcited { reason } => {
            format!("the log does not identify the channel ({what}): {reason}")
        }
        _ => format!("{what}: {e}"),
    }
}

fn report(
    args: &Args,
    fit: &Identified<f64>,
    (lo, hi): (f64, f64),
    u: &words::Units,
    period_note: &str,
) -> String {
    let what = match args.channel {
        ChannelName::Linear => "mass m",
        ChannelName::Angular => "yaw inertia J",
    };
    let mut s = format!(
        "{}: {} samples ({} skipped), {period_note}\n",
        args.log.display(),
        fit.samples,
        fit.skipped
    );
    s += &format!(
        "{what} = {:.4} {}, 3-sigma interval [{lo:.4}, {hi:.4}] \
         (relative error {:.3} %, {:.3} % for white residuals)\n",
        fit.inertia,
        u.inertia,
        100.0 * fit.inertia_relative_error,
        100.0 * fit.inertia_relative_error_white
    );
    s += &format!(
        "disturbance d = −(d0 + c·y + f·sgn y): d0 = {:.4} ± {:.4} {}",
        fit.constant, fit.constant_error, u.input
    );
    if !matches!(args.model, Model::Constant) {
        s += &format!(
            ", c = {:.4} ± {:.4} {}·s/{}",
            fit.viscous,
            fit.viscous_error,
            u.input,
            u.velocity.trim_end_matches("/s")
        );
    }
    if matches!(args.model, Model::Coulomb) {
        s += &format!(
            ", f = {:.4} ± {:.4} {}",
            fit.coulomb, fit.coulomb_error, u.input
        );
    }
    s += "\n";
    s += &format!(
        "residual {:.6} {} RMS (with the right model and white noise, the noise's σ); {} jackknife blocks\n",
        fit.residual_rms, u.velocity, fit.blocks
    );
    s
}

/// The channel's part of a tuning request: the inertia range from the
/// interval, and a load whose figures come from the log where it can give
/// them (the disturbance bound over the speeds logged, the noise from the
/// residual) and are marked to edit where it cannot.
fn request_part(
    fit: &Identified<f64>,
    (lo, hi): (f64, f64),
    u: &words::Units,
    log: &Log,
) -> String {
    let top = log
        .output
        .iter()
        .filter(|y| y.is_finite())
        .fold(0.0_f64, |a, y| a.max(y.abs()));
    let bound = fit.constant.abs() + fit.viscous.abs() * top + fit.coulomb.abs();
    let noise = 4.0 * fit.residual_rms;
    let pieces = adrc::InertiaRange::frozen(lo, hi).pieces;
    let g = |x: f64| format!("{}", round4(x, f64::round));
    let name = u.name;
    let text = format!(
        "# {name} channel, identified from {} samples: paste into a tuning request\n\
         [{name}.inertia]\n\
         min = {}  # {}, the identification's 3-sigma interval\n\
         max = {}\n\
         pieces = {pieces}  # of at most 4 % each, the inertia constant during a run; widen min and max for a load it carries\n\
         \n\
         [{name}.load]\n\
         # the fitted disturbance over the logged speeds (|d0| + |c|·{} + |f|); add what the log did not meet\n\
         disturbance_bound = {}\n\
         # four times the residual's RMS\n\
         measurement_noise = {}\n\
         # EDIT: the largest reference step the robot takes ({})\n\
         initial_error = {}\n\
         initial_estimation_error = [0.0, 0.0]\n\
         \n\
         [{name}.load.class.rate_and_jumps]\n\
         # EDIT: how the disturbance changes ({}/s, {}, s)\n\
         rate = {}\n\
         jump = {}\n\
         dwell = 0.5\n",
        fit.samples,
        round4(lo, f64::floor),
        u.inertia,
        round4(hi, f64::ceil),
        g(top),
        g(bound),
        g(noise),
        u.velocity,
        g(0.5 * top),
        u.input,
        u.input,
        g(0.5 * bound),
        g(0.5 * bound),
    );
    text
}

/// `x` to `digits` significant digits.
fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// Four significant digits, the digits a person reads and edits, rounded
/// by `how`: the range's ends outwards, so that the written range still
/// contains the whole interval.
fn round4(x: f64, how: fn(f64) -> f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(3 - x.abs().log10().floor() as i32);
    how(x * scale) / scale
}
