//! The `aml` command: parses arguments, runs the chosen subcommand, and maps its outcome to
//! the exit status of PRODUCT.md (0 success, 1 `ABORT`, 2 syntax error, 3 runtime error,
//! 4 time limit, 130 interrupted).

mod repl;
mod session;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// A robot programming shell in the tradition of IBM's AML.
#[derive(Parser, Debug)]
#[command(name = "aml", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run an AML program.
    Run {
        /// The program file.
        file: PathBuf,
        /// Stop the program after this many seconds of wall time (exit status 4).
        #[arg(long, value_name = "SECONDS")]
        max_time: Option<f64>,
    },
    /// Parse and check a program without running it: syntax, unknown names, arity.
    Check {
        /// The program file.
        file: PathBuf,
        /// Check against this robot's names (a URDF or a companion .toml) instead of the RS-1.
        #[arg(long, value_name = "FILE")]
        robot: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let status = match cli.command {
        Some(Command::Run { file, max_time }) => session::run_file(&file, max_time),
        Some(Command::Check { file, robot }) => session::check_file(&file, robot.as_deref()),
        None => repl::run(),
    };
    ExitCode::from(status.code())
}
