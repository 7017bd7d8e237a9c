//! `crrt bench tracking`: the paper's Table III on random scenes (placeholder).

use std::io::Write;

use clap::Args;

use crate::Failure;

/// `crrt bench tracking`.
#[derive(Debug, Args)]
pub struct TrackingCmd {
    /// Number of random scenes.
    #[arg(long, default_value_t = 6)]
    pub scenes: usize,
    /// Worker threads (default: RAYON_NUM_THREADS or one per core); outputs do not
    /// depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `crrt bench tracking`.
pub fn run(_c: &TrackingCmd, _out: &mut dyn Write) -> Result<(), Failure> {
    Err(Failure::input("crrt bench tracking is not implemented yet"))
}
