//! `crrt plan`.

use std::io::Write;

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::Vec2;
use crrt_core::map::GridMap;
use crrt_core::planner::{PlanResult, plan_with_checker};
use crrt_core::report::PlanFile;

use crate::args::PlanCmd;
use crate::output::{check_writable, write_atomic};
use crate::render::{Canvas, colour};
use crate::{Failure, common};

pub fn run(c: &PlanCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_writable(&c.out)?;
    if let Some(p) = &c.png {
        common::check_ext(p, "png", "--png")?;
        check_writable(p)?;
    }
    let (map, _name) = common::load(&c.map, false, &common::outputs(&c.out, &[&c.png]), &[])?;
    let (mut params, start, goal) = common::planner_setup(&c.planner, &map)?;
    params.record_tree = c.tree || c.png.is_some();
    let checker = CollisionChecker::new(&map);
    let result = plan_with_checker(&map, &checker, start, goal, &params)?;
    let mut file = PlanFile::new(&result, start, goal, &params, !c.no_timings);
    if !c.tree {
        file.tree.clear();
    }
    write_atomic(&c.out, file.to_json().as_bytes())?;
    if let Some(p) = &c.png {
        write_atomic(
            p,
            &plan_picture(&map, &result, start, goal, params.radius).png_bytes()?,
        )?;
    }
    report(&result, &c.out.display().to_string(), out)
}

/// One summary line on stdout; a failed plan becomes exit code 1.
pub fn report(result: &PlanResult, path: &str, out: &mut dyn Write) -> Result<(), Failure> {
    let s = &result.stats;
    if result.success {
        let _ = writeln!(
            out,
            "plan: {} nodes, {:.1} mm (raw {:.1} mm), max turn {:.3} rad, {} iterations, {} tree nodes, {:.2} ms -> {path}",
            s.path_nodes,
            s.path_length_mm,
            s.raw_path_length_mm,
            s.max_turn_rad,
            s.iterations,
            s.tree_nodes,
            s.time_s * 1e3
        );
        Ok(())
    } else {
        Err(Failure::no_solution(format!(
            "{} (wrote {path})",
            result.reason.as_deref().unwrap_or("no path found")
        )))
    }
}

/// Map, tree, raw path, optimised path, start and goal with the body radius.
pub fn plan_picture(
    map: &GridMap,
    result: &PlanResult,
    start: Vec2,
    goal: Vec2,
    radius: f64,
) -> Canvas {
    let mut canvas = Canvas::new(map);
    for (a, b) in &result.tree_edges {
        canvas.line(*a, *b, 1.0, colour::TREE);
    }
    canvas.polyline(&result.raw_path, 2.0, colour::RAW);
    canvas.polyline(&result.path, 3.0, colour::PATH);
    for p in &result.path {
        canvas.disc_px(*p, 3.5, colour::PATH);
    }
    canvas.start_goal(start, goal);
    if radius > 0.0 {
        canvas.ring(start, radius, colour::START);
        canvas.ring(goal, radius, colour::GOAL);
    }
    canvas
}
