//! `crrt run`: the main job — plan, smooth and track on a map, writing plan.json,
//! smooth.json, track.json and their pictures.

use std::io::Write;
use std::path::{Path, PathBuf};

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::Vec2;
use crrt_core::map::GridMap;
use crrt_core::planner::{PlanResult, PlannerParams, plan_with_checker};
use crrt_core::report::PlanFile;
use crrt_core::smooth::{SmoothMethod, smooth_path};

use crate::args::RunCmd;
use crate::output::write_atomic;
use crate::plan::{plan_picture, report};
use crate::{Failure, common, smooth, track};

pub fn run(c: &RunCmd, out: &mut dyn Write) -> Result<(), Failure> {
    let outs = common::run_outputs(&c.out_dir);
    let outs: Vec<&Path> = outs.iter().map(PathBuf::as_path).collect();
    let (map, name) = common::load(&c.map, true, &outs, &[])?;
    let (mut params, start, goal) = common::planner_setup(&c.planner, &map)?;
    if !(c.margin.is_finite() && c.margin >= 0.0) {
        return Err(Failure::input(format!(
            "invalid --margin {}: must be a finite number of mm, at least 0",
            c.margin
        )));
    }
    // Validated with the body radius; the planner may use it plus the margin.
    smooth::smooth_params(&c.smooth, params.radius, SmoothMethod::Auto)?;
    let robot = track::robot(&c.track, params.radius)?;
    let track_params = track::track_params(&c.track, c.planner.seed, !c.no_timings)?;
    params.record_tree = true;
    let _ = writeln!(out, "map: {name}, {}x{} cells", map.width(), map.height());
    let checker = CollisionChecker::new(&map);
    let dir = |f: &str| c.out_dir.join(f);

    // Plan before creating the output folder, so bad input leaves nothing behind.
    let (result, params) = plan_with_margin(&map, &checker, start, goal, params, c.margin, out)?;
    let smooth_params = smooth::smooth_params(&c.smooth, params.radius, SmoothMethod::Auto)?;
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

/// Plans with the clearance `params.radius + margin`; if that finds no path (or the
/// start or goal lacks the room), plans with `params.radius` alone and says so. Returns
/// the result and the parameters it was planned with.
fn plan_with_margin(
    map: &GridMap,
    checker: &CollisionChecker,
    start: Vec2,
    goal: Vec2,
    params: PlannerParams,
    margin: f64,
    out: &mut dyn Write,
) -> Result<(PlanResult, PlannerParams), Failure> {
    if margin > 0.0 {
        let wide = PlannerParams {
            radius: params.radius + margin,
            ..params.clone()
        };
        match plan_with_checker(map, checker, start, goal, &wide) {
            Ok(result) if result.success => return Ok((result, wide)),
            _ => {
                let _ = writeln!(
                    out,
                    "note: no path keeps the {margin} mm tracking margin around the {} mm \
                     body; planning with the body radius alone (the body may touch obstacles)",
                    params.radius
                );
            }
        }
    }
    let result = plan_with_checker(map, checker, start, goal, &params)?;
    Ok((result, params))
}
