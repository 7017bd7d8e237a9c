//! `crrt smooth`.

use std::io::Write;

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;
use crrt_core::report::PlanFile;
use crrt_core::smooth::{SmoothMethod, SmoothParams, SmoothResult, smooth_path};
use image::Rgb;

use crate::args::{SmoothArgs, SmoothCmd};
use crate::output::{check_writable, write_atomic};
use crate::render::{Canvas, colour};
use crate::{Failure, common};

pub fn run(c: &SmoothCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_writable(&c.out)?;
    if let Some(p) = &c.png {
        common::check_ext(p, "png", "--png")?;
        check_writable(p)?;
    }
    let text = std::fs::read_to_string(&c.plan)
        .map_err(|e| Failure::input(format!("cannot read plan {}: {e}", c.plan.display())))?;
    let plan = PlanFile::from_json(&text)?;
    let path = plan.usable_path()?;
    let (map, _) = common::load(
        &c.map,
        false,
        &common::outputs(&c.out, &[&c.png]),
        &[&c.plan],
    )?;
    let params = smooth_params(
        &c.smooth,
        c.radius.unwrap_or(plan.params.radius),
        SmoothMethod::Bspline,
    )?;
    let checker = CollisionChecker::new(&map);
    let (_, result) = smooth_path(&path, &checker, &params)?;
    write_atomic(&c.out, json(&result).as_bytes())?;
    if let Some(p) = &c.png {
        write_atomic(p, &smooth_picture(&map, &path, &result).png_bytes()?)?;
    }
    summary(&result, &c.out.display().to_string(), out);
    Ok(())
}

/// Smoothing parameters from the options, a body radius and the command's default
/// method.
pub fn smooth_params(
    a: &SmoothArgs,
    radius: f64,
    method: SmoothMethod,
) -> Result<SmoothParams, Failure> {
    let d = SmoothParams::default();
    let p = SmoothParams {
        method: match &a.method {
            Some(m) => m.parse()?,
            None => method,
        },
        degree: a.degree.unwrap_or(d.degree),
        ds: a.ds.unwrap_or(d.ds),
        m_min: a.m_min.unwrap_or(d.m_min),
        m_max: a.m_max.unwrap_or(d.m_max),
        m: a.m,
        radius,
        curvature_limit: a.curvature_limit.unwrap_or(d.curvature_limit),
        ..d
    };
    p.validate()?;
    Ok(p)
}

/// `smooth.json` text.
pub fn json(r: &SmoothResult) -> String {
    serde_json::to_string_pretty(r).unwrap_or_default() + "\n"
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
/// limit, magenta beyond.
pub fn curvature_colour(k: f64, limit: f64) -> Rgb<u8> {
    let t = (k.abs() / limit).clamp(0.0, 1.5);
    if t > 1.0 {
        return Rgb([200, 0, 200]);
    }
    let (r, g) = if t < 0.5 {
        (2.0 * t, 1.0)
    } else {
        (1.0, 2.0 - 2.0 * t)
    };
    Rgb([(r * 220.0) as u8, (g * 180.0) as u8, 30])
}

/// Map, polyline, control points and the curve coloured by curvature.
pub fn smooth_picture(map: &GridMap, path: &[Vec2], r: &SmoothResult) -> Canvas {
    let mut canvas = Canvas::new(map);
    draw_curve(&mut canvas, path, r);
    canvas.start_goal(path[0], path[path.len() - 1]);
    canvas
}

/// Draws the polyline (thin grey), control points and the curve coloured by curvature.
pub fn draw_curve(canvas: &mut Canvas, path: &[Vec2], r: &SmoothResult) {
    canvas.polyline(path, 1.5, Rgb([150, 150, 160]));
    for p in &r.control_points {
        canvas.disc_px(v2(p[0], p[1]), 2.5, colour::TREE);
    }
    for w in r.samples.windows(2) {
        let c = curvature_colour(0.5 * (w[0][4] + w[1][4]), r.curvature_limit);
        canvas.line(v2(w[0][1], w[0][2]), v2(w[1][1], w[1][2]), 3.0, c);
    }
}
