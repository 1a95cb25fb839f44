//! `adrc`: identify a robot from a logged run, tune it, check a
//! configuration and simulate it, from files, without writing Rust.

mod check;
mod files;
mod identify;
mod simulate;
mod tune;
mod words;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// What `--help` says about exit codes: scripts branch on them, so they are
/// part of the interface and stated once for every subcommand.
const EXIT_CODES: &str = "Exit codes:
  0  done: the log identifies the channel, the tuning is certified, the
     configuration is valid and its certificate holds, the run is written
  1  refused: a file that reads but is invalid (a misspelled or out-of-range
     field, a log that does not identify the channel), an infeasible tuning,
     or a configuration whose certificate fails (`check`)
  2  usage or I/O: bad arguments, a file that cannot be read or written";

#[derive(Parser)]
#[command(
    name = "adrc",
    version,
    about = "Identify, tune, check and simulate the ADRC velocity loops of a tracked robot",
    long_about = "Identify, tune, check and simulate the ADRC velocity loops of a tracked robot.\n\n\
                  The workflow: `adrc identify` a logged run per channel, paste its `--toml` \
                  into a tuning request, `adrc tune` it into a configuration, `adrc check` \
                  the configuration (with the loads it must withstand), `adrc simulate` it.",
    after_help = EXIT_CODES
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Identify(identify::Args),
    Tune(tune::Args),
    Check(check::Args),
    Simulate(simulate::Args),
}

/// Why a command stopped, with the exit code that tells a script which
/// kind of failure it was.
#[derive(Debug)]
pub struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    /// The input was read and is refused (exit 1).
    pub fn refused(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }

    /// A file could not be read or written, or the arguments do not make a
    /// command (exit 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }
}

fn main() -> ExitCode {
    // clap exits with 2 on a usage error and 0 on --help, as documented
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Identify(args) => identify::run(&args),
        Command::Tune(args) => tune::run(&args),
        Command::Check(args) => check::run(&args),
        Command::Simulate(args) => simulate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("adrc: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
