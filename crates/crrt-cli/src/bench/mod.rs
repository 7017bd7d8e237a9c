//! `crrt bench`: the paper's experiments, reproducible with one command each.

use std::io::Write;

use clap::{Args, Subcommand};

use crate::Failure;

/// `crrt bench`.
#[derive(Debug, Args)]
pub struct BenchCmd {
    /// Which experiment.
    #[command(subcommand)]
    pub which: BenchWhich,
}

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum BenchWhich {}

/// Runs an experiment.
pub fn run(c: &BenchCmd, _out: &mut dyn Write) -> Result<(), Failure> {
    match c.which {}
}
