//! Map loading and the outputs-are-not-inputs check, shared by the subcommands.

use std::path::{Path, PathBuf};

use crrt_core::geom::Vec2;
use crrt_core::map::{GridMap, MapSource, apply_sidecar, load_map_bytes, load_map_file};

use crate::Failure;
use crate::args::MapArgs;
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
            let name = "built-in paper-like map (maps/paper.png)".to_string();
            map.source = Some(MapSource {
                file: name.clone(),
                image: None,
                resolution_mm: map.resolution(),
                origin_mm: [map.origin().x, map.origin().y],
                resolution_m: None,
                origin_m: None,
                cells: [map.width(), map.height()],
                unknown_cells: 0,
            });
            Ok((map, name))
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

/// Prints [`units_hint`]'s warning on stderr, if any.
pub fn warn_units(map: &GridMap, start: Vec2, goal: Vec2) {
    if let Some(hint) = units_hint(map, start, goal) {
        eprintln!("warning: {hint}");
    }
}

/// A hint when start and goal look like metres on a metre-scale map (cells of 10 mm or
/// more): they are far closer together than the map is large, and read as metres both
/// would lie inside the map.
pub fn units_hint(map: &GridMap, start: Vec2, goal: Vec2) -> Option<String> {
    let (w, h) = map.size_mm();
    let diag = w.hypot(h);
    let apart = (goal - start).norm();
    let as_m = |p: Vec2| p * 1000.0;
    let suspicious = map.resolution() >= 10.0
        && apart < diag / 100.0
        && map.contains(as_m(start))
        && map.contains(as_m(goal));
    // Metres to mm, rounded to a micrometre so that -16.8 prints as -16800.
    let mm = |v: f64| (v * 1e6).round() / 1e3;
    suspicious.then(|| {
        format!(
            "start and goal are {apart:.1} mm apart on a {:.1} x {:.1} m map: coordinates \
             are in mm (if you meant metres, pass --start {},{} --goal {},{}, or --units m)",
            w / 1000.0,
            h / 1000.0,
            mm(start.x),
            mm(start.y),
            mm(goal.x),
            mm(goal.y)
        )
    })
}
