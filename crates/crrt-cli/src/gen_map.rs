//! `crrt gen-map`.

use std::io::Write;

use crrt_core::geom::v2;
use crrt_core::map::{MapGenParams, MapSidecar, generate_map};

use crate::Failure;
use crate::args::GenMapCmd;
use crate::output::{check_not_inputs, check_writable, write_all_atomic};

pub fn run(c: &GenMapCmd, out: &mut dyn Write) -> Result<(), Failure> {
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
        "gen-map: {}x{} cells, {} obstacle cells, solvable for radius {} mm after {} draw(s) -> {} (+ {})",
        map.width(),
        map.height(),
        map.occupied_count(),
        c.radius,
        g.attempts,
        c.out.display(),
        side_path.display()
    );
    Ok(())
}
