//! `crrt plan`: its options and its one `exec`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use crrt_core::geom::Vec2;
use crrt_core::kinematics::Robot;
use crrt_core::map::GridMap;
use crrt_core::pipeline::{PlanOptions, RobotOptions};
use crrt_core::planner::{PlanResult, plan_with_checker};

use crate::args::MapArgs;
use crate::output::{Output, check_outputs, write_files};
use crate::render::{Canvas, Picture, Swatch, colour, length_text};
use crate::{Failure, common, export};

/// `crrt plan`.
#[derive(Debug, Args)]
pub struct PlanCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    #[command(flatten)]
    /// Planner.
    pub plan: PlanOptions,
    #[command(flatten)]
    /// Robot (its bending limit sets the planner's turn limits).
    pub robot: RobotOptions,
    /// Output JSON.
    #[arg(long, default_value = "plan.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture of the map, tree, raw and optimised paths.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Also write the path as CSV (x, y, heading per node; coordinates in --units).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Also write the path as a nav_msgs/Path-like YAML (metres, quaternions, frame map).
    #[arg(long, value_name = "FILE")]
    pub path_yaml: Option<PathBuf>,
    /// Include the tree's edges in the JSON.
    #[arg(long)]
    pub tree: bool,
    /// Write 0 for every time field, so identical runs give byte-identical files.
    #[arg(long)]
    pub no_timings: bool,
}

/// Plans and writes plan.json (and the picture).
pub fn exec(c: &PlanCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_outputs(&[
        Output::json(&c.out, "--out"),
        Output::png(c.png.as_deref(), "--png"),
        Output::file(c.csv.as_deref(), "--csv"),
        Output::file(c.path_yaml.as_deref(), "--path-yaml"),
    ])?;
    let outputs = common::outputs(&c.out, &[&c.png, &c.csv, &c.path_yaml]);
    let (map, _) = common::load(&c.map, false, &outputs, &[])?;
    let robot = c.robot.resolve(Robot::default().body_radius)?;
    let options = PlanOptions {
        start: c.map.units.point_to_mm(c.plan.start),
        goal: c.map.units.point_to_mm(c.plan.goal),
        ..c.plan.clone()
    };
    let mut setup = options.or_preset(c.robot.preset).resolve(&map, &robot)?;
    common::warn_units(&map, setup.start, setup.goal);
    setup.params.record_tree = c.tree || c.png.is_some();
    let checker = crrt_core::collision::CollisionChecker::new(&map);
    let result = plan_with_checker(&map, &checker, setup.start, setup.goal, &setup.params)?;
    // Everything is rendered first, then written together.
    let mut files = vec![(
        c.out.clone(),
        result.to_json(!c.no_timings, c.tree).into_bytes(),
    )];
    if let Some(p) = &c.png {
        files.push((p.clone(), plan_picture(&map, &result).png_bytes()?));
    }
    if let Some(p) = &c.csv {
        files.push((
            p.clone(),
            export::path_csv(&result.path, c.map.units).into_bytes(),
        ));
    }
    if let Some(p) = &c.path_yaml {
        let poses = export::path_poses(&result.path);
        files.push((p.clone(), export::path_yaml(&poses).into_bytes()));
    }
    write_files(&files)?;
    report(&result, &c.out.display().to_string(), out)
}

/// One summary line on stdout; a failed plan becomes exit code 1.
pub fn report(result: &PlanResult, path: &str, out: &mut dyn Write) -> Result<(), Failure> {
    let s = &result.stats;
    if result.success && s.solver == "open-lattice" {
        let _ = writeln!(
            out,
            "plan: {} nodes, {:.1} mm, max turn {:.3} rad, open lattice: {} expansions, {:.2} ms -> {path}",
            s.path_nodes,
            s.path_length_mm,
            s.max_turn_rad,
            s.iterations,
            s.time_s * 1e3
        );
        Ok(())
    } else if result.success {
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

/// Map, tree, raw path, optimised path, start and goal with the body radius, framed
/// with a title (length, nodes, max turn, or why it failed), axes and a legend.
pub fn plan_picture(map: &GridMap, result: &PlanResult) -> Picture {
    plan_picture_of(map, result, false)
}

/// [`plan_picture`] of a plan whose path `crrt run` may have `pushed` into free space
/// after planning (the legend then says so).
pub fn plan_picture_of(map: &GridMap, result: &PlanResult, pushed: bool) -> Picture {
    let (start, goal, radius): (Vec2, Vec2, f64) =
        (result.start, result.goal, result.params.radius);
    let mut canvas = Canvas::new(map);
    for (a, b) in &result.tree_edges {
        canvas.line(*a, *b, 1.0, colour::TREE);
    }
    canvas.polyline(&result.raw_path, 2.0, colour::RAW);
    canvas.polyline(&result.path, 3.0, colour::PATH);
    for p in &result.path {
        canvas.disc_px(*p, 3.5, colour::PATH);
    }
    if radius > 0.0 {
        canvas.ring(start, radius, colour::START);
        canvas.ring(goal, radius, colour::GOAL);
    }
    canvas.start_goal(start, goal);
    let mut pic = Picture::new(canvas, map, "");
    let s = &result.stats;
    let m = pic.in_metres();
    // The heading lattices' paths are no tree paths; the open lattice counts expansions
    // and its path is not node-optimised (only pushed into free space by `crrt run`).
    let (raw, counted) = match s.solver.as_str() {
        "lattice" => ("raw lattice path", "iterations"),
        "open-lattice" => ("open-lattice path", "lattice expansions"),
        _ => ("raw tree path", "iterations"),
    };
    let returned = match (s.solver.as_str(), result.path == result.raw_path, pushed) {
        ("open-lattice", true, _) => "returned path",
        ("open-lattice", false, _) => "pushed path",
        (_, _, true) => "optimised path, pushed into free space",
        _ => "optimised path",
    };
    pic.title = if result.success {
        format!(
            "plan: path {} (raw {}), {} nodes, max turn {:.3} rad, {} {counted}",
            length_text(s.path_length_mm, m),
            length_text(s.raw_path_length_mm, m),
            s.path_nodes,
            s.max_turn_rad,
            s.iterations
        )
    } else {
        format!(
            "plan: NO PATH - {}",
            result.reason.as_deref().unwrap_or("no path found")
        )
    };
    if !result.tree_edges.is_empty() {
        pic.legend
            .push((Swatch::Line(colour::TREE), "tree edges".into()));
    }
    pic.legend.extend([
        (Swatch::Line(colour::RAW), raw.to_string()),
        (Swatch::Line(colour::PATH), returned.to_string()),
        (Swatch::Dot(colour::START), "start".to_string()),
        (Swatch::Dot(colour::GOAL), "goal".to_string()),
    ]);
    if radius > 0.0 {
        pic.legend.push((
            Swatch::Line(colour::START),
            format!(
                "radius kept clear: {} mm (rings)",
                crate::render::trim_num(radius)
            ),
        ));
    }
    pic
}

#[cfg(test)]
mod tests {
    use super::*;
    use crrt_core::geom::v2;
    use crrt_core::planner::{PlannerParams, plan};

    fn legend(pic: &Picture) -> Vec<&str> {
        pic.legend.iter().map(|(_, s)| s.as_str()).collect()
    }

    #[test]
    fn the_legend_says_when_crrt_run_pushed_the_tree_path() {
        let map = GridMap::new(300, 200, 1.0, [0.0, 0.0], vec![false; 300 * 200]).unwrap();
        let params = PlannerParams {
            radius: 5.0,
            seed: 3,
            ..PlannerParams::default()
        };
        let res = plan(&map, v2(20.0, 20.0), v2(280.0, 180.0), &params).unwrap();
        assert!(res.success);
        assert!(legend(&plan_picture(&map, &res)).contains(&"optimised path"));
        let pushed = plan_picture_of(&map, &res, true);
        assert!(
            legend(&pushed).contains(&"optimised path, pushed into free space"),
            "{:?}",
            legend(&pushed)
        );
        assert!(!legend(&pushed).contains(&"optimised path"));
    }
}
