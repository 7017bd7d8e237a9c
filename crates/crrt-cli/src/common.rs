//! Map loading, shared by the subcommands.

use crrt_core::map::{GridMap, apply_sidecar, load_map, load_map_bytes};

use crate::Failure;
use crate::args::MapArgs;

/// The paper-like 1000 x 1000 map built into the binary (maps/paper.png), used by
/// `crrt run` when no `--map` is given.
const BUILTIN_PNG: &[u8] = include_bytes!("../../../maps/paper.png");
/// Its sidecar (start (40, 40), goal (960, 960), body radius 15 mm).
const BUILTIN_JSON: &str = include_str!("../../../maps/paper.json");

/// Loads the map named by `args`, or the built-in map when `allow_builtin` and no file is given.
pub fn load(args: &MapArgs, allow_builtin: bool) -> Result<(GridMap, String), Failure> {
    match &args.map {
        Some(path) => Ok((load_map(path, args.resolution)?, path.display().to_string())),
        None if allow_builtin => {
            let mut map = load_map_bytes(BUILTIN_PNG, args.resolution.unwrap_or(1.0))?;
            apply_sidecar(&mut map, BUILTIN_JSON)?;
            Ok((map, "built-in paper-like map (maps/paper.png)".to_string()))
        }
        None => Err(Failure::input("--map FILE is required")),
    }
}
