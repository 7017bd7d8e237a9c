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
    Plan(Box<PlanCmd>),
    /// Smooth a planned path into a clamped B-spline (or fillet) trajectory: smooth.json.
    Smooth(Box<SmoothCmd>),
    /// Follow-the-leader tracking of a smoothed trajectory: postures and tendon lengths.
    Track(Box<TrackCmd>),
    /// Plan, smooth and track on a map in one go (the main job).
    Run(Box<RunCmd>),
    /// Write a seeded random confined multi-obstacle map and its sidecar JSON.
    GenMap(Box<GenMapCmd>),
    /// Reproduce the paper's experiments (Table II, Table III, the bias trade-off).
    Bench(Box<crate::bench::BenchCmd>),
}

/// Where the map comes from.
#[derive(Debug, Args, Clone)]
pub struct MapArgs {
    /// Map file: PNG/PGM image (with optional NAME.json sidecar) or ROS map_server YAML.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Map resolution in mm per cell (overrides the sidecar or YAML).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub resolution: Option<f64>,
}

/// Planner options shared by `plan` and `run`.
#[derive(Debug, Args, Clone)]
pub struct PlannerArgs {
    /// Start X,Y in mm (default: the map's sidecar start).
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub start: Option<[f64; 2]>,
    /// Goal X,Y in mm (default: the map's sidecar goal).
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub goal: Option<[f64; 2]>,
    /// Planner: continuum-rrt-star, rrt-star or rrt.
    #[arg(long, default_value = "continuum-rrt-star")]
    pub algorithm: String,
    /// Random seed.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Steering step in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub step: Option<f64>,
    /// Body radius in mm kept clear of obstacles (default: the map's suggestion, else 15).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Samples drawn before giving up.
    #[arg(long, allow_hyphen_values = true)]
    pub max_iterations: Option<usize>,
    /// Distance from the goal at which a node may connect to it (mm; default = step).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub goal_tolerance: Option<f64>,
    /// Neighbour radius for parent choice and rewiring (mm; default 3 x step).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub rewire_radius: Option<f64>,
    /// Use the RRT* rule gamma*(ln n / n)^(1/2) for the neighbour radius.
    #[arg(long, allow_hyphen_values = true)]
    pub rewire_gamma: Option<f64>,
    /// Probability of sampling the goal itself (all planners).
    #[arg(long, allow_hyphen_values = true)]
    pub goal_bias: Option<f64>,
    /// Bias coefficient epsilon of continuum-RRT*'s Gaussian (mm; default a quarter of the start-goal distance).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub bias_sigma: Option<f64>,
    /// Share of uniform samples mixed into continuum-RRT*'s sampling.
    #[arg(long, allow_hyphen_values = true)]
    pub uniform_mix: Option<f64>,
    /// Keep the uniform share fixed (by default it rises while the Gaussian stops growing the tree).
    #[arg(long)]
    pub fixed_mix: bool,
    /// Largest turn at a node in rad, in (0, pi] (default 2*pi/3).
    #[arg(long, value_name = "RAD", allow_hyphen_values = true)]
    pub max_turn: Option<f64>,
    /// Turn test of continuum-RRT*: curvature (exact fillet test, the default: it tracks
    /// best) or angle (the paper's).
    #[arg(long, default_value = "curvature")]
    pub turn_constraint: String,
    /// Smallest fillet radius of the curvature test in mm (default L/thetamax = 143.2).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub min_turn_radius: Option<f64>,
    /// Heading at the start in rad (counter-clockwise from +x) that the first edge must respect.
    #[arg(long, value_name = "RAD", allow_hyphen_values = true)]
    pub start_heading: Option<f64>,
    /// Node optimisation: on or off (default: on for continuum-rrt-star only).
    #[arg(long)]
    pub optimize: Option<bool>,
    /// Extra clearance in mm that node-optimisation shortcuts keep beyond the body radius
    /// (room for the smoother to round corners; default 2).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub optimize_margin: Option<f64>,
    /// Extra iterations spent improving the first solution (rrt-star, continuum-rrt-star).
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub refine_iterations: usize,
    /// Time budget in seconds for improving the first solution (not reproducible).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub refine_seconds: Option<f64>,
}

/// `crrt plan`.
#[derive(Debug, Args)]
pub struct PlanCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    #[command(flatten)]
    /// Planner.
    pub planner: PlannerArgs,
    /// Output JSON.
    #[arg(long, default_value = "plan.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture of the map, tree, raw and optimised paths.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Include the tree's edges in the JSON.
    #[arg(long)]
    pub tree: bool,
    /// Write 0 for every time field, so identical runs give byte-identical files.
    #[arg(long)]
    pub no_timings: bool,
}

/// Smoothing options shared by `smooth` and `run`.
#[derive(Debug, Args, Clone)]
pub struct SmoothArgs {
    /// Smoother: bspline (adaptive local nodes), fillet (lines + arcs of radius R_min;
    /// needs a path planned with --turn-constraint curvature) or auto (the B-spline if it
    /// keeps within the curvature limit, else the fillet if that is collision-free)
    /// [default: bspline for smooth, auto for run].
    #[arg(long)]
    pub method: Option<String>,
    /// A fixed m for every corner instead of the adaptive search (the paper used 17).
    #[arg(long, allow_hyphen_values = true)]
    pub m: Option<f64>,
    /// Smallest adaptive m.
    #[arg(long, allow_hyphen_values = true)]
    pub m_min: Option<f64>,
    /// Largest adaptive m.
    #[arg(long, allow_hyphen_values = true)]
    pub m_max: Option<f64>,
    /// B-spline degree.
    #[arg(long, allow_hyphen_values = true)]
    pub degree: Option<usize>,
    /// Sample spacing by arc length in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub ds: Option<f64>,
    /// Curvature limit in 1/mm reported against (default thetamax/L = 0.00698).
    #[arg(long, allow_hyphen_values = true)]
    pub curvature_limit: Option<f64>,
}

/// `crrt smooth`.
#[derive(Debug, Args)]
pub struct SmoothCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    /// The plan.json written by `crrt plan`.
    #[arg(long, value_name = "FILE")]
    pub plan: PathBuf,
    /// Body radius in mm (default: the radius recorded in plan.json).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    #[command(flatten)]
    /// Smoother.
    pub smooth: SmoothArgs,
    /// Output JSON.
    #[arg(long, default_value = "smooth.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture: polyline, control points, curve coloured by |curvature|.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
}

/// Robot and tracking options shared by `track` and `run`.
#[derive(Debug, Args, Clone)]
pub struct TrackArgs {
    /// Number of sections.
    #[arg(long, allow_hyphen_values = true)]
    pub sections: Option<usize>,
    /// Arc length L of one section in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub arc_length: Option<f64>,
    /// Length of the rigid connector before each section in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub connector_length: Option<f64>,
    /// Largest bend of one section in rad, in (0, pi].
    #[arg(long, value_name = "RAD", allow_hyphen_values = true)]
    pub max_bend: Option<f64>,
    /// Distance of the tendons from the backbone in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub tendon_radius: Option<f64>,
    /// Spacing of the discretised body points in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub spacing: Option<f64>,
    /// Tip advance per step in mm.
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub feed_step: Option<f64>,
    /// Weight of the tip error in the cost F = E_path + lambda * E_tip.
    #[arg(long, allow_hyphen_values = true)]
    pub lambda: Option<f64>,
    /// Particles of the swarm.
    #[arg(long, allow_hyphen_values = true)]
    pub particles: Option<usize>,
    /// Iterations of the swarm per step (at most; see --patience).
    #[arg(long, allow_hyphen_values = true)]
    pub pso_iterations: Option<usize>,
    /// Stop a step's swarm after this many iterations without improvement [default: 20;
    /// 0 runs every iteration, the paper's swarm].
    #[arg(long, allow_hyphen_values = true)]
    pub patience: Option<usize>,
    /// Leave the body points out of track.json.
    #[arg(long)]
    pub no_body: bool,
    /// Report the best-fit posture of every step even where it touches an obstacle
    /// (by default such a step is re-solved with a penalty on the body's penetration and
    /// replaced when that is collision-free).
    #[arg(long)]
    pub no_repair: bool,
}

/// `crrt track`.
#[derive(Debug, Args)]
pub struct TrackCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    /// The smooth.json written by `crrt smooth`.
    #[arg(long, value_name = "FILE")]
    pub smooth: PathBuf,
    /// Body radius in mm (default: the radius recorded in smooth.json).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    #[command(flatten)]
    /// Robot and tracking.
    pub track: TrackArgs,
    /// Random seed of the swarm.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output JSON.
    #[arg(long, default_value = "track.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture with a few postures over the map and curve.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Also write an animation of the robot feeding along the path.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Write 0 for every time field.
    #[arg(long)]
    pub no_timings: bool,
}

/// `crrt run`.
#[derive(Debug, Args)]
pub struct RunCmd {
    #[command(flatten)]
    /// Map (default: the paper-like map built into the binary).
    pub map: MapArgs,
    #[command(flatten)]
    /// Planner.
    pub planner: PlannerArgs,
    #[command(flatten)]
    /// Smoother.
    pub smooth: SmoothArgs,
    #[command(flatten)]
    /// Robot and tracking.
    pub track: TrackArgs,
    /// Clearance in mm kept by the planner and the smoother on top of the body radius:
    /// room for the tracking error (the body itself is checked with its radius). If no
    /// path keeps it, the body radius alone is used (and a note printed).
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 10.0,
        allow_hyphen_values = true
    )]
    pub margin: f64,
    /// Also write out-dir/track.gif, an animation of the robot feeding along the path.
    #[arg(long)]
    pub gif: bool,
    /// Directory for the JSON files and pictures.
    #[arg(long, default_value = "out", value_name = "DIR")]
    pub out_dir: PathBuf,
    /// Write 0 for every time field.
    #[arg(long)]
    pub no_timings: bool,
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

/// Parses `X,Y` into two finite numbers.
pub fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!("expected X,Y in mm, got `{s}`"));
    }
    let num = |t: &str| -> Result<f64, String> {
        let v: f64 = t
            .parse()
            .map_err(|_| format!("`{t}` is not a number (expected X,Y in mm)"))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{t}` is not a finite number"))
        }
    };
    Ok([num(parts[0])?, num(parts[1])?])
}
