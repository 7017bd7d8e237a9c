//! `crrt run`: the main job — plan, smooth (and track, as it lands) on a map.

use std::io::Write;

use crrt_core::collision::CollisionChecker;
use crrt_core::planner::plan_with_checker;
use crrt_core::report::PlanFile;
use crrt_core::smooth::smooth_path;

use crate::args::RunCmd;
use crate::output::write_atomic;
use crate::plan::{plan_picture, report};
use crate::{Failure, common, smooth};

pub fn run(c: &RunCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let (map, name) = common::load(&c.map, true)?;
    let (mut params, start, goal) = common::planner_setup(&c.planner, &map)?;
    let smooth_params = smooth::smooth_params(&c.smooth, params.radius)?;
    params.record_tree = true;
    std::fs::create_dir_all(&c.out_dir).map_err(|e| {
        Failure::input(format!(
            "cannot create output folder {}: {e}",
            c.out_dir.display()
        ))
    })?;
    let _ = writeln!(out, "map: {name}, {}x{} cells", map.width(), map.height());
    let checker = CollisionChecker::new(&map);

    let result = plan_with_checker(&map, &checker, start, goal, &params)?;
    let mut file = PlanFile::new(&result, start, goal, &params, !c.no_timings);
    file.tree.clear();
    let plan_json = c.out_dir.join("plan.json");
    write_atomic(&plan_json, file.to_json().as_bytes())?;
    write_atomic(
        &c.out_dir.join("plan.png"),
        &plan_picture(&map, &result, start, goal, params.radius).png_bytes()?,
    )?;
    report(&result, &plan_json.display().to_string(), out)?;

    let (_, smoothed) = smooth_path(&result.path, &checker, &smooth_params)?;
    let smooth_json = c.out_dir.join("smooth.json");
    write_atomic(&smooth_json, smooth::json(&smoothed).as_bytes())?;
    write_atomic(
        &c.out_dir.join("smooth.png"),
        &smooth::smooth_picture(&map, &result.path, &smoothed).png_bytes()?,
    )?;
    smooth::summary(&smoothed, &smooth_json.display().to_string(), out);
    Ok(())
}
