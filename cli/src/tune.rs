//! `adrc tune`: a tuning request in, a certified configuration out.

use std::path::PathBuf;

use adrc::{Load, TuningRequest, VelocityConfig, VelocityController};

use crate::{files, words, Failure};

/// Tune a robot: a request in, a certified configuration out.
///
/// REQUEST.toml (or .json) in, the certified configuration as TOML on
/// stdout, what its certificate guarantees in words on stderr.
///
/// The request is a `TuningRequest`: `period`, `discretization`, `mixer`,
/// `conditioning`, `noise_share`, `goal` and, per channel (`angular`,
/// `linear`), the inertia range (`adrc identify --toml` writes one) and the
/// load it must withstand.
#[derive(clap::Args)]
#[command(after_help = crate::EXIT_CODES)]
pub struct Args {
    /// The tuning request (TOML, or JSON by its extension)
    request: PathBuf,
}

/// The loads the certificate of a tuning is computed with: each channel's
/// load over the request's inertia range.
pub fn loads(request: &TuningRequest<f64>) -> (Load<f64>, Load<f64>) {
    let with = |c: &adrc::ChannelRequest<f64>| Load {
        inertia: Some(c.inertia),
        ..c.load
    };
    (with(&request.angular), with(&request.linear))
}

pub fn run(args: &Args) -> Result<(), Failure> {
    let parsed = files::parse::<TuningRequest<f64>>(&args.request)?;
    let request = parsed.value;
    let tuning = request
        .tune()
        .map_err(|e| files::refusal(&args.request, &parsed.tree, &e))?;
    let text = toml::to_string(&tuning.config)
        .map_err(|e| Failure::refused(format!("cannot write the configuration as TOML: {e}")))?;
    // what is printed is what a controller loads: a round trip that failed
    // would hand the user a file `check` refuses
    let back: VelocityConfig<f64> = toml::from_str(&text)
        .map_err(|e| Failure::refused(format!("the configuration does not read back: {e}")))?;
    VelocityController::new(&back)
        .map_err(|e| Failure::refused(format!("the configuration does not build: {e}")))?;
    println!(
        "# certified by `adrc tune {}`; `adrc check` it with `--load {}`",
        args.request.display(),
        args.request.display()
    );
    println!("{text}");
    let (angular, linear) = loads(&request);
    eprint!(
        "{}",
        words::guarantee(&tuning.config, &angular, &linear, &tuning.certificate)
    );
    eprintln!(
        "Bandwidths: angular ω_c = {:.3} rad/s, ω_o = {:.3} rad/s; linear ω_c = {:.3} rad/s, ω_o = {:.3} rad/s.",
        tuning.angular.omega_c, tuning.angular.omega_o, tuning.linear.omega_c, tuning.linear.omega_o
    );
    eprintln!(
        "The worst case takes {:.1} % of the motors, noise {:.1} %; the tightest constraint: {:?}.",
        100.0 * tuning.motor_share,
        100.0 * tuning.noise_share,
        tuning.binding
    );
    Ok(())
}
