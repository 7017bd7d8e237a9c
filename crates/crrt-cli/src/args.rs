//! Command-line arguments (clap derive; doc comments are the help text).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use crrt_core::pipeline::parse_point;

/// crrt: planning and follow-the-leader tracking for multi-section continuum robots.
///
/// Units are millimetres and radians. Exit codes: 0 success, 1 no path found
/// (or another "no solution" outcome), 2 bad input.
#[derive(Debug, Parser)]
#[command(name = "crrt", version, about, long_about = None, max_term_width = 100)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan a path on a map and write plan.json (and optionally a picture).
    Plan(Box<crate::plan::PlanCmd>),
    /// Smooth a planned path into a trajectory (B-spline or lines and arcs): smooth.json.
    Smooth(Box<crate::smooth::SmoothCmd>),
    /// Follow-the-leader tracking of a smoothed trajectory: postures and tendon lengths.
    Track(Box<crate::track::TrackCmd>),
    /// Plan, smooth and track on a map in one go (the main job).
    Run(Box<crate::run::RunCmd>),
    /// Write a seeded random confined multi-obstacle map and its sidecar JSON.
    GenMap(Box<GenMapCmd>),
    /// Reproduce the paper's experiments (Table II, Table III, the bias trade-off).
    Bench(Box<crate::bench::BenchCmd>),
}

/// Where the map comes from (shared by every subcommand that reads a map).
#[derive(Debug, Args, Clone)]
pub struct MapArgs {
    /// Map file: PNG/PGM image (with optional NAME.json sidecar) or ROS map_server YAML.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Map resolution in mm per cell (overrides the sidecar or YAML).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub resolution: Option<f64>,
}

/// `crrt gen-map`.
#[derive(Debug, Args)]
pub struct GenMapCmd {
    /// Random seed.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Width in cells.
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true)]
    pub width: usize,
    /// Height in cells.
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true)]
    pub height: usize,
    /// mm per cell.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub resolution: f64,
    /// Number of obstacles (default: 15 per square metre).
    #[arg(long, allow_hyphen_values = true)]
    pub obstacles: Option<usize>,
    /// Body radius the map must be solvable for, mm.
    #[arg(long, default_value_t = 15.0, allow_hyphen_values = true)]
    pub radius: f64,
    /// Start X,Y in mm (default 30 mm in from the lower-left corner).
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub start: Option<[f64; 2]>,
    /// Goal X,Y in mm (default 30 mm in from the upper-right corner).
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub goal: Option<[f64; 2]>,
    /// Output PNG; the sidecar is written beside it with the extension .json.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}
