//! `crrt run`: the main job — plan, smooth and track on a map, writing plan.json,
//! smooth.json, track.json and their pictures.

use std::io::Write;

use crrt_core::collision::CollisionChecker;
use crrt_core::planner::plan_with_checker;
use crrt_core::report::PlanFile;
use crrt_core::smooth::smooth_path;

use crate::args::RunCmd;
use crate::output::write_atomic;
use crate::plan::{plan_picture, report};
use crate::{Failure, common, smooth, track};

pub fn run(c: &RunCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let (map, name) = common::load(&c.map, true)?;
    let (mut params, start, goal) = common::planner_setup(&c.planner, &map)?;
    let smooth_params = smooth::smooth_params(&c.smooth, params.radius)?;
    let robot = track::robot(&c.track, params.radius)?;
    let track_params = track::track_params(&c.track, c.planner.seed, !c.no_timings)?;
    params.record_tree = true;
    let _ = writeln!(out, "map: {name}, {}x{} cells", map.width(), map.height());
    let checker = CollisionChecker::new(&map);
    let dir = |f: &str| c.out_dir.join(f);

    // Plan before creating the output folder, so bad input leaves nothing behind.
    let result = plan_with_checker(&map, &checker, start, goal, &params)?;
    std::fs::create_dir_all(&c.out_dir).map_err(|e| {
        Failure::input(format!(
            "cannot create output folder {}: {e}",
            c.out_dir.display()
        ))
    })?;
    let mut file = PlanFile::new(&result, start, goal, &params, !c.no_timings);
    file.tree.clear();
    write_atomic(&dir("plan.json"), file.to_json().as_bytes())?;
    write_atomic(
        &dir("plan.png"),
        &plan_picture(&map, &result, start, goal, params.radius).png_bytes()?,
    )?;
    report(&result, &dir("plan.json").display().to_string(), out)?;

    let (_, smoothed) = smooth_path(&result.path, &checker, &smooth_params)?;
    write_atomic(&dir("smooth.json"), smooth::json(&smoothed).as_bytes())?;
    write_atomic(
        &dir("smooth.png"),
        &smooth::smooth_picture(&map, &result.path, &smoothed).png_bytes()?,
    )?;
    smooth::summary(&smoothed, &dir("smooth.json").display().to_string(), out);

    let tracked = track::run_tracking(&smoothed, &checker, &robot, &track_params)?;
    write_atomic(&dir("track.json"), track::json(&tracked).as_bytes())?;
    write_atomic(
        &dir("track.png"),
        &track::track_picture(&map, &checker, &smoothed, &tracked).png_bytes()?,
    )?;
    if c.gif {
        write_atomic(
            &dir("track.gif"),
            &track::track_gif(&map, &checker, &smoothed, &tracked)?,
        )?;
    }
    track::summary(&tracked, &dir("track.json").display().to_string(), out);
    Ok(())
}
