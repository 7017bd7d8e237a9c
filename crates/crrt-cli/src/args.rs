//! Command-line arguments (clap derive; doc comments are the help text).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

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
    GenMap(Box<crate::gen_map::GenMapCmd>),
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
    /// Units of --start/--goal and of the exports (--csv): `m` takes and writes
    /// coordinates in the map's frame in metres (a ROS map's frame). The JSON documents
    /// stay in mm and record the map (file, resolution, origin) under `map`.
    #[arg(long, value_enum, default_value = "mm")]
    pub units: Units,
}

/// Units of coordinates given on the command line and written to exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// Millimetres (the documents' unit).
    Mm,
    /// Metres in the map's frame.
    M,
}

impl Units {
    /// Millimetres per unit.
    pub fn mm_per_unit(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::M => 1000.0,
        }
    }
    /// A point given in these units, in mm.
    pub fn point_to_mm(self, p: Option<[f64; 2]>) -> Option<[f64; 2]> {
        p.map(|[x, y]| [x * self.mm_per_unit(), y * self.mm_per_unit()])
    }
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::Mm => "mm",
            Units::M => "m",
        }
    }
}
