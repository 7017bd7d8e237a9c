//! The `crrt` command-line tool as a library: [`run_cli`] parses arguments, runs a
//! subcommand and returns the exit code, writing messages to the given stream (so the
//! integration tests can run it in-process).

pub mod args;
mod bench;
mod common;
pub mod export;
mod font;
pub mod gen_map;
mod interrupt;
pub mod output;
pub mod plan;
pub mod plot;
pub mod render;
pub mod run;
pub mod smooth;
pub mod track;

use std::ffi::OsString;
use std::io::Write;

use clap::Parser;
use crrt_core::CrrtError;

/// Exit codes (SPEC §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitStatus {
    /// Success.
    Ok = 0,
    /// No solution (e.g. no path found); outputs describing the failure are written.
    NoSolution = 1,
    /// Usage or input error; nothing is written.
    BadInput = 2,
    /// Interrupted by Ctrl-C; nothing half-done is written.
    Interrupted = 130,
}

/// A failure of a subcommand: its exit status and a one-line message.
#[derive(Debug)]
pub struct Failure {
    /// Exit status.
    pub status: ExitStatus,
    /// One-line message.
    pub message: String,
}

impl Failure {
    /// A bad-input failure (exit code 2).
    pub fn input(message: impl Into<String>) -> Self {
        Failure {
            status: ExitStatus::BadInput,
            message: message.into(),
        }
    }
    /// Interrupted by Ctrl-C (exit code 130).
    pub fn interrupted() -> Self {
        Failure {
            status: ExitStatus::Interrupted,
            message: "interrupted".into(),
        }
    }
    /// A no-solution outcome (exit code 1).
    pub fn no_solution(message: impl Into<String>) -> Self {
        Failure {
            status: ExitStatus::NoSolution,
            message: message.into(),
        }
    }
}

impl From<CrrtError> for Failure {
    fn from(e: CrrtError) -> Self {
        let status = if matches!(e, CrrtError::Interrupted) {
            ExitStatus::Interrupted
        } else if e.is_input_error() {
            ExitStatus::BadInput
        } else {
            ExitStatus::NoSolution
        };
        Failure {
            status,
            message: e.to_string(),
        }
    }
}

/// Runs the CLI with `args` (including the program name); summaries go to `out`,
/// errors to `err`. Returns the process exit code. Never panics on bad input.
pub fn run_cli<I, T>(args: I, out: &mut dyn Write, err: &mut dyn Write) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match args::Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = write!(out, "{e}");
                return 0;
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                let _ = write!(err, "{e}");
                return ExitStatus::BadInput as i32;
            }
            let _ = writeln!(err, "{}", one_line_clap(&e.render().to_string()));
            return ExitStatus::BadInput as i32;
        }
    };
    let result = match cli.command {
        args::Command::Plan(c) => plan::exec(&c, out),
        args::Command::Smooth(c) => smooth::exec(&c, out),
        args::Command::Track(c) => track::exec(&c, out),
        args::Command::Run(c) => run::exec(&c, out),
        args::Command::GenMap(c) => gen_map::exec(&c, out),
        args::Command::Bench(c) => bench::run(&c, out),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            let msg = f.message.replace('\n', " ");
            let _ = writeln!(err, "error: {msg}");
            f.status as i32
        }
    }
}

/// Condenses clap's multi-line error into one line (message plus possible values).
fn one_line_clap(text: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.is_empty() || line.starts_with("Usage:") || line.starts_with("For more information")
        {
            continue;
        }
        parts.push(line);
    }
    let mut s = parts.join(" ");
    if !s.starts_with("error:") {
        s = format!("error: {s}");
    }
    s.push_str(" (see --help)");
    s
}
