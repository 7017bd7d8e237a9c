//! `crrt smooth`: its options and its one `exec`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;
use crrt_core::pipeline::{RobotOptions, SmoothOptions};
use crrt_core::planner::PlanResult;
use crrt_core::smooth::{SmoothResult, exceeds_curvature_limit, smooth_path};
use image::Rgb;

use crate::args::MapArgs;
use crate::output::{Output, check_outputs, write_files};
use crate::render::{Canvas, ColourBar, Picture, Swatch, colour, length_text};
use crate::{Failure, common, export};

/// `crrt smooth`.
#[derive(Debug, Args)]
pub struct SmoothCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    /// The plan.json written by `crrt plan`.
    #[arg(long, value_name = "FILE")]
    pub plan: PathBuf,
    /// Body radius in mm (default: the radius recorded in plan.json).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Arc radius of the fillet in mm (default: the plan's --min-turn-radius).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub min_turn_radius: Option<f64>,
    #[command(flatten)]
    /// Smoother.
    pub smooth: SmoothOptions,
    #[command(flatten)]
    /// Robot (its bending limit is the curvature limit).
    pub robot: RobotOptions,
    /// Output JSON.
    #[arg(long, default_value = "smooth.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture: polyline, control points, curve coloured by |curvature|.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Also write the trajectory as CSV (s, x, y, heading, curvature per sample; lengths
    /// in --units).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Also write the trajectory as a nav_msgs/Path-like YAML (metres, quaternions,
    /// frame map).
    #[arg(long, value_name = "FILE")]
    pub path_yaml: Option<PathBuf>,
}

/// Smooths the plan's path and writes smooth.json (and the picture).
pub fn exec(c: &SmoothCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_outputs(&[
        Output::json(&c.out, "--out"),
        Output::png(c.png.as_deref(), "--png"),
        Output::file(c.csv.as_deref(), "--csv"),
        Output::file(c.path_yaml.as_deref(), "--path-yaml"),
    ])?;
    let text = std::fs::read_to_string(&c.plan)
        .map_err(|e| Failure::input(format!("cannot read plan {}: {e}", c.plan.display())))?;
    let plan = PlanResult::from_json(&text)?;
    let path = plan.usable_path()?;
    let (map, _) = common::load(
        &c.map,
        false,
        &common::outputs(&c.out, &[&c.png, &c.csv, &c.path_yaml]),
        &[&c.plan],
    )?;
    let options = SmoothOptions {
        radius: c.radius,
        min_turn_radius: c.min_turn_radius,
        preset: c.smooth.preset.or(c.robot.preset),
        ..c.smooth.clone()
    };
    let robot = c.robot.resolve(plan.params.radius)?;
    let params = options.resolve(&robot, Some(&plan.params), map.radius)?;
    let checker = CollisionChecker::new(&map);
    let (_, mut result) = smooth_path(&path, &checker, &params)?;
    result.map = map.source.clone();
    // Everything is rendered first, then written together.
    let mut files = vec![(c.out.clone(), result.to_json().into_bytes())];
    if let Some(p) = &c.png {
        files.push((p.clone(), smooth_picture(&map, &path, &result).png_bytes()?));
    }
    if let Some(p) = &c.csv {
        files.push((
            p.clone(),
            export::trajectory_csv(&result, c.map.units).into_bytes(),
        ));
    }
    if let Some(p) = &c.path_yaml {
        let poses = export::trajectory_poses(&result);
        files.push((p.clone(), export::path_yaml(&poses).into_bytes()));
    }
    write_files(&files)?;
    summary(&result, &c.out.display().to_string(), out);
    Ok(())
}

/// One summary line.
pub fn summary(r: &SmoothResult, path: &str, out: &mut dyn Write) {
    let _ = writeln!(
        out,
        "smooth: {} of {:.1} mm, max curvature {:.5} /mm (limit {:.5}), {} sample(s), collision-free: {}{} -> {path}",
        r.method.name(),
        r.length,
        r.max_curvature,
        r.curvature_limit,
        r.samples.len(),
        r.collision_free,
        if r.exceeds_limit.is_empty() {
            String::new()
        } else {
            format!(
                ", exceeds the limit on {} interval(s)",
                r.exceeds_limit.len()
            )
        },
    );
}

/// Colour for |κ| relative to the limit: green (straight) through yellow to red at the
/// limit, magenta beyond it (by the smoother's own test, so an arc of exactly `R_min`,
/// whose |κ| may round one step above the limit, is red).
pub fn curvature_colour(k: f64, limit: f64) -> Rgb<u8> {
    if exceeds_curvature_limit(k, limit) {
        return Rgb([200, 0, 200]);
    }
    let t = (k.abs() / limit).clamp(0.0, 1.0);
    let (r, g) = if t < 0.5 {
        (2.0 * t, 1.0)
    } else {
        (1.0, 2.0 - 2.0 * t)
    };
    Rgb([(r * 220.0) as u8, (g * 180.0) as u8, 30])
}

/// Map, polyline, control points and the curve coloured by curvature, framed with a
/// title (method, length, peak curvature against the limit), a curvature colour bar,
/// axes and a legend.
pub fn smooth_picture(map: &GridMap, path: &[Vec2], r: &SmoothResult) -> Picture {
    let mut canvas = Canvas::new(map);
    draw_curve(&mut canvas, path, r);
    canvas.start_goal(path[0], path[path.len() - 1]);
    let mut pic = Picture::new(canvas, map, "");
    pic.title = format!(
        "smooth: {}, {}, max curvature {:.5} /mm (limit {:.5}), collision-free: {}",
        r.method.name(),
        length_text(r.length, pic.in_metres()),
        r.max_curvature,
        r.curvature_limit,
        if r.collision_free { "yes" } else { "NO" }
    );
    if !r.exceeds_limit.is_empty() {
        pic.warnings.push(format!(
            "the curvature exceeds the limit on {} interval(s) (magenta)",
            r.exceeds_limit.len()
        ));
    }
    curve_legend(&mut pic, r);
    pic.legend.extend([
        (Swatch::Dot(colour::START), "start".to_string()),
        (Swatch::Dot(colour::GOAL), "goal".to_string()),
    ]);
    pic
}

/// The legend entries and the curvature colour bar of [`draw_curve`].
pub fn curve_legend(pic: &mut Picture, r: &SmoothResult) {
    pic.legend.extend([
        (Swatch::Line(POLYLINE), "planned path".to_string()),
        (Swatch::Dot(colour::TREE), "control points".to_string()),
        (
            Swatch::Line(curvature_colour(0.5, 1.0)),
            "curve, coloured by |curvature|".to_string(),
        ),
    ]);
    pic.colour_bar = Some(ColourBar {
        title: "|curvature| (1/mm)".into(),
        colour: |t| curvature_colour(1.5 * t, 1.0),
        ticks: vec![
            (0.0, "0".into()),
            (1.0 / 3.0, format!("{:.5}", 0.5 * r.curvature_limit)),
            (2.0 / 3.0, format!("{:.5} limit", r.curvature_limit)),
            (1.0, format!("{:.5}", 1.5 * r.curvature_limit)),
        ],
    });
}

/// Colour of the planned polyline under the curve.
const POLYLINE: Rgb<u8> = Rgb([150, 150, 160]);

/// Draws the polyline (thin grey), control points and the curve coloured by curvature.
pub fn draw_curve(canvas: &mut Canvas, path: &[Vec2], r: &SmoothResult) {
    canvas.polyline(path, 1.5, POLYLINE);
    for p in &r.control_points {
        canvas.disc_px(v2(p[0], p[1]), 2.5, colour::TREE);
    }
    for w in r.samples.windows(2) {
        let c = curvature_colour(0.5 * (w[0][4] + w[1][4]), r.curvature_limit);
        canvas.line(v2(w[0][1], w[0][2]), v2(w[1][1], w[1][2]), 3.0, c);
    }
}
