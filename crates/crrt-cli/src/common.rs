//! Pieces shared by the subcommands: map loading, planner parameters, summaries.

use std::path::{Path, PathBuf};

use crrt_core::geom::{Vec2, v2};
use crrt_core::map::{GridMap, apply_sidecar, load_map_bytes, load_map_file};
use crrt_core::planner::{PlannerParams, TurnConstraint};

use crate::Failure;
use crate::args::{MapArgs, PlannerArgs};
use crate::output::check_not_inputs;

/// The paper-like 1000 x 1000 map built into the binary (maps/paper.png), used by
/// `crrt run` when no `--map` is given.
const BUILTIN_PNG: &[u8] = include_bytes!("../../../maps/paper.png");
/// Its sidecar (start (40, 40), goal (960, 960), body radius 15 mm).
const BUILTIN_JSON: &str = include_str!("../../../maps/paper.json");

/// Loads the map named by `args`, or the built-in map when `allow_builtin` and no file
/// is given, refusing an output that is one of the command's inputs: the map file, its
/// sidecar or YAML image, or one of `inputs` (e.g. the plan file), compared as files
/// (device and inode), not as spellings.
pub fn load(
    args: &MapArgs,
    allow_builtin: bool,
    outputs: &[&Path],
    inputs: &[&Path],
) -> Result<(GridMap, String), Failure> {
    let mut files: Vec<PathBuf> = inputs.iter().map(|p| p.to_path_buf()).collect();
    let result = match &args.map {
        Some(path) => {
            let loaded = load_map_file(path, args.resolution)?;
            if let Some(w) = loaded.warning() {
                eprintln!("warning: {w}");
            }
            files.extend(loaded.files);
            Ok((loaded.map, path.display().to_string()))
        }
        None if allow_builtin => {
            let mut map = load_map_bytes(BUILTIN_PNG, args.resolution.unwrap_or(1.0))?;
            apply_sidecar(&mut map, BUILTIN_JSON)?;
            Ok((map, "built-in paper-like map (maps/paper.png)".to_string()))
        }
        None => Err(Failure::input("--map FILE is required")),
    }?;
    check_not_inputs(outputs, &files)?;
    Ok(result)
}

/// The output paths of a command: `first` and those of `more` that are given.
pub fn outputs<'a>(first: &'a Path, more: &[&'a Option<PathBuf>]) -> Vec<&'a Path> {
    std::iter::once(first)
        .chain(more.iter().filter_map(|p| p.as_deref()))
        .collect()
}

/// The files `crrt run` may write in `dir`.
pub fn run_outputs(dir: &Path) -> Vec<PathBuf> {
    [
        "plan.json",
        "plan.png",
        "smooth.json",
        "smooth.png",
        "track.json",
        "track.png",
        "track.gif",
    ]
    .map(|f| dir.join(f))
    .into()
}

/// Planner parameters, start and goal from the arguments and the map's defaults.
pub fn planner_setup(
    a: &PlannerArgs,
    map: &GridMap,
) -> Result<(PlannerParams, Vec2, Vec2), Failure> {
    let start = a
        .start
        .map(|p| v2(p[0], p[1]))
        .or(map.start)
        .ok_or_else(|| {
            Failure::input("no start: pass --start X,Y (the map has no sidecar start)")
        })?;
    let goal =
        a.goal.map(|p| v2(p[0], p[1])).or(map.goal).ok_or_else(|| {
            Failure::input("no goal: pass --goal X,Y (the map has no sidecar goal)")
        })?;
    let d = PlannerParams::default();
    let params = PlannerParams {
        algorithm: a.algorithm.parse()?,
        seed: a.seed,
        step: a.step.unwrap_or(d.step),
        radius: a.radius.or(map.radius).unwrap_or(d.radius),
        max_iterations: a.max_iterations.unwrap_or(d.max_iterations),
        goal_tolerance: a.goal_tolerance,
        rewire_radius: a.rewire_radius,
        rewire_gamma: a.rewire_gamma,
        goal_bias: a.goal_bias.unwrap_or(d.goal_bias),
        bias_sigma: a.bias_sigma,
        uniform_mix: a.uniform_mix.unwrap_or(d.uniform_mix),
        adaptive_mix: !a.fixed_mix,
        max_turn: a.max_turn.unwrap_or(d.max_turn),
        turn_constraint: a.turn_constraint.parse::<TurnConstraint>()?,
        min_turn_radius: a.min_turn_radius.unwrap_or(d.min_turn_radius),
        start_heading: a.start_heading,
        optimize: a.optimize,
        refine_iterations: a.refine_iterations,
        refine_time_s: a.refine_seconds,
        optimize_margin: a.optimize_margin.unwrap_or(d.optimize_margin),
        record_tree: false,
    };
    params.validate()?;
    Ok((params, start, goal))
}

/// `--png` must end in .png; `--gif` in .gif.
pub fn check_ext(path: &Path, ext: &str, flag: &str) -> Result<(), Failure> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if ok {
        Ok(())
    } else {
        Err(Failure::input(format!(
            "{flag} `{}` must end in .{ext}",
            path.display()
        )))
    }
}
