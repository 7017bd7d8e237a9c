//! `crrt gen-map`: its options and its one `exec`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use crrt_core::geom::v2;
use crrt_core::map::{MapGenParams, MapSidecar, generate_map};
use crrt_core::pipeline::parse_point;

use crate::Failure;
use crate::output::{check_not_inputs, check_writable, write_all_atomic};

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
    /// Also require a path with turns of at least this radius (mm; e.g. the default
    /// robot's L/θmax = 143.2): a layout is kept only where the planner's heading
    /// lattice finds one, so a robot of that bending limit can get through (default:
    /// the radius alone).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub min_turn_radius: Option<f64>,
    /// Output PNG; the sidecar is written beside it with the extension .json.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}

/// Writes the map and its sidecar.
pub fn exec(c: &GenMapCmd, out: &mut dyn Write) -> Result<(), Failure> {
    crate::output::check_ext(&c.out, "png", "--out")?;
    check_writable(&c.out)?;
    check_writable(&c.out.with_extension("json"))?;
    check_not_inputs(&[&c.out, &c.out.with_extension("json")], &[])?;
    let params = MapGenParams {
        width: c.width,
        height: c.height,
        resolution: c.resolution,
        obstacles: c.obstacles,
        start: c.start.map(|p| v2(p[0], p[1])),
        goal: c.goal.map(|p| v2(p[0], p[1])),
        radius: c.radius,
        min_turn_radius: c.min_turn_radius,
        seed: c.seed,
    };
    let g = generate_map(&params)?;
    let map = &g.map;
    let img = image::GrayImage::from_fn(map.width() as u32, map.height() as u32, |x, y| {
        image::Luma([if map.is_occupied(x as usize, y as usize) {
            0
        } else {
            255
        }])
    });
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| Failure::input(format!("cannot encode map: {e}")))?;
    let side = MapSidecar {
        start: map.start.map(|p| [p.x, p.y]),
        goal: map.goal.map(|p| [p.x, p.y]),
        resolution: (c.resolution != 1.0).then_some(c.resolution),
        radius: Some(c.radius),
    };
    let side_path = c.out.with_extension("json");
    let text =
        serde_json::to_string_pretty(&side).map_err(|e| Failure::input(e.to_string()))? + "\n";
    write_all_atomic(&[(&c.out, &png), (&side_path, text.as_bytes())])?;
    let _ = writeln!(
        out,
        "gen-map: {}x{} cells, {} obstacle cells, solvable for radius {} mm{} after {} draw(s) -> {} (+ {})",
        map.width(),
        map.height(),
        map.occupied_count(),
        c.radius,
        c.min_turn_radius.map_or(String::new(), |r| format!(
            " with turns of radius >= {r} mm"
        )),
        g.attempts,
        c.out.display(),
        side_path.display()
    );
    Ok(())
}
