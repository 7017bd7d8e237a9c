//! `crrt track`.

use std::io::Write;

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::kinematics::Robot;
use crrt_core::map::GridMap;
use crrt_core::pso::PsoConfig;
use crrt_core::smooth::SmoothResult;
use crrt_core::track::{TrackParams, TrackResult, Trajectory, track};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, Rgb};

use crate::args::{TrackArgs, TrackCmd};
use crate::output::{check_writable, write_atomic};
use crate::render::Canvas;
use crate::{Failure, common, interrupt, smooth};

pub fn run(c: &TrackCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_writable(&c.out)?;
    for (p, ext, flag) in [(&c.png, "png", "--png"), (&c.gif, "gif", "--gif")] {
        if let Some(p) = p {
            common::check_ext(p, ext, flag)?;
            check_writable(p)?;
        }
    }
    let text = std::fs::read_to_string(&c.smooth).map_err(|e| {
        Failure::input(format!(
            "cannot read trajectory {}: {e}",
            c.smooth.display()
        ))
    })?;
    let smoothed: SmoothResult = serde_json::from_str(text.trim_start_matches('\u{feff}'))
        .map_err(|e| Failure::input(format!("invalid trajectory: malformed smooth JSON: {e}")))?;
    let (map, _) = common::load(
        &c.map,
        false,
        &common::outputs(&c.out, &[&c.png, &c.gif]),
        &[&c.smooth],
    )?;
    let robot = robot(&c.track, c.radius.unwrap_or(smoothed.radius))?;
    let params = track_params(&c.track, c.seed, !c.no_timings)?;
    let checker = CollisionChecker::new(&map);
    let result = run_tracking(&smoothed, &checker, &robot, &params)?;
    write_atomic(&c.out, json(&result).as_bytes())?;
    if let Some(p) = &c.png {
        write_atomic(
            p,
            &track_picture(&map, &checker, &smoothed, &result).png_bytes()?,
        )?;
    }
    if let Some(p) = &c.gif {
        write_atomic(p, &track_gif(&map, &checker, &smoothed, &result)?)?;
    }
    summary(&result, &c.out.display().to_string(), out);
    Ok(())
}

/// The robot from the options (SPEC defaults) with body radius `radius`.
pub fn robot(a: &TrackArgs, radius: f64) -> Result<Robot, Failure> {
    let d = Robot::default();
    let r = Robot {
        sections: a.sections.unwrap_or(d.sections),
        arc_length: a.arc_length.unwrap_or(d.arc_length),
        connector_length: a.connector_length.unwrap_or(d.connector_length),
        max_bend: a.max_bend.unwrap_or(d.max_bend),
        tendon_radius: a.tendon_radius.unwrap_or(d.tendon_radius),
        body_radius: radius,
        spacing: a.spacing.unwrap_or(d.spacing),
    };
    r.validate()?;
    Ok(r)
}

/// Tracking parameters from the options.
pub fn track_params(a: &TrackArgs, seed: u64, timings: bool) -> Result<TrackParams, Failure> {
    let d = TrackParams::default();
    let p = TrackParams {
        feed_step: a.feed_step.unwrap_or(d.feed_step),
        lambda: a.lambda.unwrap_or(d.lambda),
        pso: PsoConfig {
            particles: a.particles.unwrap_or(d.pso.particles),
            iterations: a.pso_iterations.unwrap_or(d.pso.iterations),
            patience: a.patience.map_or(d.pso.patience, |n| (n > 0).then_some(n)),
            ..d.pso.clone()
        },
        seed,
        include_body: !a.no_body,
        repair: !a.no_repair,
        timings,
        ..d
    };
    p.validate()?;
    Ok(p)
}

/// Tracks the samples of a smoothing result, with a progress bar and Ctrl-C handling.
pub fn run_tracking(
    smoothed: &SmoothResult,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
) -> Result<TrackResult, Failure> {
    let traj = Trajectory::from_smooth_result(smoothed)?;
    interrupt::install();
    let bar = interrupt::bar(0, "track");
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        !interrupt::interrupted()
    };
    let result = track(&traj, checker, robot, params, &progress);
    bar.finish_and_clear();
    Ok(result?)
}

/// `track.json` text.
pub fn json(r: &TrackResult) -> String {
    serde_json::to_string_pretty(r).unwrap_or_default() + "\n"
}

/// One summary line.
pub fn summary(r: &TrackResult, path: &str, out: &mut dyn Write) {
    let s = &r.summary;
    let _ = writeln!(
        out,
        "track: {} steps, max path error {:.2} mm ({:.2} % of {:.0} mm), max tip error {:.2} mm ({:.2} %), {} colliding step(s), {:.2} s -> {path}",
        s.steps,
        s.max_e_path_mm,
        s.max_e_path_pct,
        s.robot_length_mm,
        s.max_e_tip_mm,
        s.max_e_tip_pct,
        s.colliding_steps,
        s.time_s
    );
}

fn body_points(step: &crrt_core::track::TrackStep) -> Vec<Vec2> {
    step.body
        .as_deref()
        .unwrap_or(&[])
        .iter()
        .map(|p| v2(p[0], p[1]))
        .collect()
}

fn posture_colour(t: f64) -> Rgb<u8> {
    Rgb([
        (40.0 + 60.0 * t) as u8,
        (90.0 + 40.0 * t) as u8,
        (200.0 - 120.0 * t) as u8,
    ])
}

/// Draws one posture as its body (width = body diameter) in colour `c`, with the
/// pieces that touch an obstacle or leave the map in red.
fn draw_posture(
    canvas: &mut Canvas,
    checker: &CollisionChecker,
    step: &crrt_core::track::TrackStep,
    radius: f64,
    c: Rgb<u8>,
) {
    let pts = body_points(step);
    let width = (2.0 * radius * canvas.scale()).max(2.0);
    for w in pts.windows(2) {
        let hit = step.collision && !checker.segment_free(w[0], w[1], radius);
        canvas.line(w[0], w[1], width, if hit { Rgb([230, 20, 20]) } else { c });
    }
    canvas.polyline(&pts, 1.0, Rgb([255, 255, 255]));
    if let Some(tip) = pts.last() {
        canvas.disc_px(*tip, 3.0, Rgb([0, 0, 0]));
    }
}

/// Map, curve and eight postures spread over the run.
pub fn track_picture(
    map: &GridMap,
    checker: &CollisionChecker,
    smoothed: &SmoothResult,
    r: &TrackResult,
) -> Canvas {
    let mut canvas = Canvas::new(map);
    let curve: Vec<Vec2> = smoothed.samples.iter().map(|s| v2(s[1], s[2])).collect();
    smooth::draw_curve(&mut canvas, &curve, smoothed);
    let n = r.steps.len();
    let shown = 8.min(n);
    for k in 0..shown {
        let i = if shown > 1 {
            k * (n - 1) / (shown - 1)
        } else {
            0
        };
        let step = &r.steps[i];
        draw_posture(
            &mut canvas,
            checker,
            step,
            r.robot.body_radius,
            posture_colour(k as f64 / 7.0),
        );
    }
    canvas
}

/// An animation (at most 60 frames, 500 px) of the robot feeding along the curve.
pub fn track_gif(
    map: &GridMap,
    checker: &CollisionChecker,
    smoothed: &SmoothResult,
    r: &TrackResult,
) -> Result<Vec<u8>, Failure> {
    let mut base = Canvas::with_side(map, 500.0);
    let curve: Vec<Vec2> = smoothed.samples.iter().map(|s| v2(s[1], s[2])).collect();
    smooth::draw_curve(&mut base, &curve, smoothed);
    let n = r.steps.len();
    let frames = 60.min(n);
    let mut bytes = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut bytes, 20);
        enc.set_repeat(Repeat::Infinite)
            .map_err(|e| Failure::input(format!("cannot encode GIF: {e}")))?;
        for k in 0..frames {
            let i = if frames > 1 {
                k * (n - 1) / (frames - 1)
            } else {
                0
            };
            let step = &r.steps[i];
            let mut canvas = base.clone();
            draw_posture(
                &mut canvas,
                checker,
                step,
                r.robot.body_radius,
                posture_colour(0.3),
            );
            let rgba = image::DynamicImage::ImageRgb8(canvas.img).into_rgba8();
            let frame = Frame::from_parts(rgba, 0, 0, Delay::from_numer_denom_ms(80, 1));
            enc.encode_frame(frame)
                .map_err(|e| Failure::input(format!("cannot encode GIF: {e}")))?;
        }
    }
    Ok(bytes)
}
