//! `crrt track`: its options and its one `exec`.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use crrt_core::collision::{CollisionChecker, segment_box_dist2};
use crrt_core::geom::{Vec2, v2};
use crrt_core::kinematics::{Pose2, Robot};
use crrt_core::map::GridMap;
use crrt_core::pipeline::{RobotOptions, TrackOptions};
use crrt_core::safety::endpoint_note_of_smooth;
use crrt_core::smooth::SmoothResult;
use crrt_core::track::{
    CONTACT_TOLERANCE_MM, TrackParams, TrackResult, TrackStep, Trajectory, checked_part,
    feeder_part, track,
};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, Rgb};

use crate::args::MapArgs;
use crate::font::{draw_text, text_width};
use crate::output::{Output, check_outputs, write_files};
use crate::render::{Canvas, Inset, Picture, Swatch, colour, length_text};
use crate::{Failure, common, interrupt, smooth};

/// `crrt track`.
#[derive(Debug, Args)]
pub struct TrackCmd {
    #[command(flatten)]
    /// Map.
    pub map: MapArgs,
    /// The smooth.json written by `crrt smooth`.
    #[arg(long, value_name = "FILE")]
    pub smooth: PathBuf,
    /// Body radius in mm (default: the radius recorded in smooth.json).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub radius: Option<f64>,
    #[command(flatten)]
    /// Robot.
    pub robot: RobotOptions,
    #[command(flatten)]
    /// Tracking.
    pub track: TrackOptions,
    /// Random seed of the swarm.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output JSON.
    #[arg(long, default_value = "track.json", value_name = "FILE")]
    pub out: PathBuf,
    /// Also write a picture with a few postures over the map and curve.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Also write an animation of the robot feeding along the path.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Also write a plot of the tendon lengths and the errors over s.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write 0 for every time field.
    #[arg(long)]
    pub no_timings: bool,
    /// Exit 0 even when the body touches obstacles or leaves the map (the track is
    /// written either way; without this flag such a track exits 1).
    #[arg(long)]
    pub allow_contact: bool,
    /// Accepted for compatibility: the body points are left out unless `--body`.
    #[arg(long = "no-body", hide = true, conflicts_with = "body")]
    pub no_body_compat: bool,
}

/// Tracks the trajectory and writes track.json (and the pictures).
pub fn exec(c: &TrackCmd, out: &mut dyn Write) -> Result<(), Failure> {
    check_outputs(&[
        Output::json(&c.out, "--out"),
        Output::png(c.png.as_deref(), "--png"),
        Output::gif(c.gif.as_deref(), "--gif"),
        Output::png(c.plot.as_deref(), "--plot"),
    ])?;
    let text = std::fs::read_to_string(&c.smooth).map_err(|e| {
        Failure::input(format!(
            "cannot read trajectory {}: {e}",
            c.smooth.display()
        ))
    })?;
    let smoothed = SmoothResult::from_json(&text)?;
    let (map, _) = common::load(
        &c.map,
        false,
        &common::outputs(&c.out, &[&c.png, &c.gif, &c.plot]),
        &[&c.smooth],
    )?;
    let robot = c.robot.resolve(c.radius.unwrap_or(smoothed.radius))?;
    let params = TrackOptions {
        seed: Some(c.seed),
        no_timings: c.no_timings,
        preset: c.track.preset.or(c.robot.preset),
        ..c.track.clone()
    }
    .resolve()?;
    let checker = CollisionChecker::new(&map);
    let mut result = run_tracking(&smoothed, &checker, &robot, &params)?;
    result.map = map.source.clone();
    // Everything is rendered first, then written together.
    let mut files = vec![(c.out.clone(), result.to_json().into_bytes())];
    if let Some(p) = &c.png {
        let pic = track_picture(&map, &checker, &smoothed, &result);
        files.push((p.clone(), pic.png_bytes()?));
    }
    if let Some(p) = &c.gif {
        files.push((p.clone(), track_gif(&map, &checker, &smoothed, &result)?));
    }
    if let Some(p) = &c.plot {
        files.push((p.clone(), crate::plot::track_plot(&result)?));
    }
    write_files(&files)?;
    if let Some(w) = feeder_warning(&checker, &smoothed, &result) {
        let _ = writeln!(out, "warning: {w}");
    }
    if let Some(n) = endpoint_note_of_smooth(&checker, &smoothed, &result) {
        let _ = writeln!(out, "note: {n}");
    }
    summary(&result, &c.out.display().to_string(), out);
    verdict(&result, c.allow_contact, out)
}

/// The exit rule of whole-body safety (SPEC §6): a track that is not safe fails with
/// exit code 1 and its safety message, unless contact is allowed (then the message is
/// a note). The files are written before.
pub fn verdict(r: &TrackResult, allow_contact: bool, out: &mut dyn Write) -> Result<(), Failure> {
    match r.safety_message() {
        None => Ok(()),
        Some(m) if allow_contact => {
            let _ = writeln!(out, "note: {m} (allowed by --allow-contact)");
            Ok(())
        }
        Some(m) => Err(Failure::no_solution(format!(
            "{m}; the track is written with safe: false (--allow-contact accepts it)"
        ))),
    }
}

/// The feeder line: the straight run of the robot's length behind the trajectory's
/// start, along its start heading, where the body is fed in (from the base end to the
/// start).
pub fn feeder_line(smoothed: &SmoothResult, robot: &Robot) -> Option<(Vec2, Vec2)> {
    let s0 = smoothed.samples.first()?;
    let start = v2(s0[1], s0[2]);
    let back = v2(s0[3].cos(), s0[3].sin()) * robot.length();
    Some((start - back, start))
}

/// What the feeder line (with the body radius) crosses inside the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeederCrossing {
    /// No obstacle (leaving the map is not counted: the robot is fed in from outside).
    Nothing,
    /// Only walls that reach the map's border: taken as the port the robot is fed in
    /// through, not checked unless `--check-feeder`.
    Wall,
    /// An island (an obstacle that does not reach the border): the tracker counts the
    /// body there as touching.
    Island,
}

/// What the body on the feeder line would cross: [`FeederCrossing`].
pub fn feeder_crossing(
    checker: &CollisionChecker,
    smoothed: &SmoothResult,
    robot: &Robot,
) -> FeederCrossing {
    let Some((a, b)) = feeder_line(smoothed, robot) else {
        return FeederCrossing::Nothing;
    };
    let r = robot.body_radius;
    if checker.island_clearance(a, b, r) < r {
        return FeederCrossing::Island;
    }
    let r2 = r * r;
    if checker
        .rectangles()
        .any(|(lo, hi)| segment_box_dist2(a, b, lo, hi) < r2)
    {
        FeederCrossing::Wall
    } else {
        FeederCrossing::Nothing
    }
}

/// A warning when the feeder line crosses an obstacle: an island (which counts), or a
/// wall reaching the map's border while the tracker was told to take it as the entry
/// port (no `--check-feeder`).
pub fn feeder_warning(
    checker: &CollisionChecker,
    smoothed: &SmoothResult,
    r: &TrackResult,
) -> Option<String> {
    let what = match feeder_crossing(checker, smoothed, &r.robot) {
        FeederCrossing::Nothing => return None,
        _ if r.params.check_feeder => {
            "crosses an obstacle; its steps count as colliding (--check-feeder)"
        }
        FeederCrossing::Island => {
            "crosses an obstacle inside the map that does not reach the map's border; the \
             body there counts as touching (a robot fed in through the start cannot lie \
             across it: move the start, or turn the curve's first direction with \
             --start-heading)"
        }
        FeederCrossing::Wall => {
            "crosses a wall that reaches the map's border; it is taken as the port the \
             robot is fed in through and not checked (use --check-feeder to check it)"
        }
    };
    Some(format!(
        "the feeder line (the {:.0} mm straight behind the start, where the body is fed in) \
         {what}",
        r.robot.length(),
    ))
}

/// Tracks the samples of a smoothing result, with a progress bar and Ctrl-C handling.
pub fn run_tracking(
    smoothed: &SmoothResult,
    checker: &CollisionChecker,
    robot: &Robot,
    params: &TrackParams,
) -> Result<TrackResult, Failure> {
    let traj = Trajectory::from_smooth_result(smoothed)?;
    let result = interrupt::with_track_progress(|progress, _| {
        track(&traj, checker, robot, params, progress)
    });
    Ok(result?)
}

/// One summary line.
pub fn summary(r: &TrackResult, path: &str, out: &mut dyn Write) {
    let s = &r.summary;
    let _ = writeln!(
        out,
        "track: {} steps, max path error {:.2} mm ({:.2} % of {:.0} mm), max tip error {:.2} mm ({:.2} %), {}, {:.2} s -> {path}",
        s.steps,
        s.max_e_path_mm,
        s.max_e_path_pct,
        s.robot_length_mm,
        s.max_e_tip_mm,
        s.max_e_tip_pct,
        r.verdict(),
        s.time_s
    );
    if s.swarm_improved_steps == Some(0) {
        let _ = writeln!(
            out,
            "track: the swarm never improved on the warm start (the heading guess, descended) \
             in any of the {} steps, so --seed, --particles, --pso-iterations and --patience \
             do not change the postures",
            s.steps
        );
    }
}

/// The body points of `step`: those stored in track.json, or (without `--body`)
/// recomputed from its base pose and bends with the recorded robot.
pub fn body_points(robot: &Robot, step: &crrt_core::track::TrackStep) -> Vec<Vec2> {
    if let Some(body) = &step.body {
        return body.iter().map(|p| v2(p[0], p[1])).collect();
    }
    let base = Pose2::new(step.base[0], step.base[1], step.base[2]);
    robot
        .body_layout()
        .and_then(|layout| layout.planar(base, &step.bend))
        .unwrap_or_default()
}

/// Where the collision check of `r`'s steps starts along the curve: the trajectory's
/// start, or None where the feeder line is checked too (`check_feeder`).
fn checked_from(smoothed: &SmoothResult, r: &TrackResult) -> Option<f64> {
    r.params
        .checked_from(smoothed.samples.first().map_or(0.0, |s| s[0]))
}

fn posture_colour(t: f64) -> Rgb<u8> {
    Rgb([
        (40.0 + 60.0 * t) as u8,
        (90.0 + 40.0 * t) as u8,
        (200.0 - 120.0 * t) as u8,
    ])
}

/// Draws one posture as its body (width = body diameter) in colour `c`, with the
/// pieces that touch an obstacle or leave the map in red: those whose part the
/// collision check tests touches ([`checked_part`]; `start` is the trajectory's start,
/// None where the feeder line is checked too).
fn draw_posture(
    canvas: &mut Canvas,
    checker: &CollisionChecker,
    step: &crrt_core::track::TrackStep,
    robot: &Robot,
    start: Option<f64>,
    c: Rgb<u8>,
) {
    let radius = robot.body_radius;
    let pts = body_points(robot, step);
    let width = (2.0 * radius * canvas.scale()).max(2.0);
    let d = robot
        .body_layout()
        .map(|l| l.d().to_vec())
        .unwrap_or_default();
    let base_s = step.s - robot.length();
    for (k, w) in pts.windows(2).enumerate() {
        // Red where the body reaches into its clearance beyond the contact tolerance
        // (a step touching only within it is safe and drawn as such).
        // On the feeder line, where only islands count (`feeder_part`).
        let (part, feeder) = match (d.get(k), d.get(k + 1)) {
            (Some(&d0), Some(&d1)) => {
                let (s0, s1) = (base_s + d0, base_s + d1);
                (
                    checked_part(w[0], w[1], s0, s1, start),
                    feeder_part(w[0], w[1], s0, s1, start),
                )
            }
            _ => (Some((w[0], w[1], true)), None),
        };
        let drawn_radius = radius - CONTACT_TOLERANCE_MM;
        let hit = step.touches()
            && (part.is_some_and(|(a, b, _)| !checker.segment_free(a, b, drawn_radius))
                || feeder.is_some_and(|(a, b, _)| {
                    checker.island_clearance(a, b, drawn_radius) < drawn_radius
                }));
        canvas.line(w[0], w[1], width, if hit { COLLIDING } else { c });
    }
    canvas.polyline(&pts, 1.0, Rgb([255, 255, 255]));
    if let Some(tip) = pts.last() {
        canvas.disc_px(*tip, 3.0, Rgb([0, 0, 0]));
    }
}

/// Map, curve, the feeder line and eight postures spread over the run (and the deepest
/// touching one, if none of those), a ring around each touching step's deepest point,
/// framed with the run's verdict in the title, axes, a legend and, when the robot is
/// small on the picture, a zoomed inset of one posture (the first colliding one, else
/// the one with the largest path error).
pub fn track_picture(
    map: &GridMap,
    checker: &CollisionChecker,
    smoothed: &SmoothResult,
    r: &TrackResult,
) -> Picture {
    let mut canvas = Canvas::new(map);
    let curve: Vec<Vec2> = smoothed.samples.iter().map(|s| v2(s[1], s[2])).collect();
    let start = checked_from(smoothed, r);
    let feeder = feeder_line(smoothed, &r.robot);
    let crossing = feeder_crossing(checker, smoothed, &r.robot);
    let feeder_colour = if crossing == FeederCrossing::Nothing {
        FEEDER
    } else {
        colour::WARN
    };
    let draw_base = |canvas: &mut Canvas| {
        smooth::draw_curve(canvas, &curve, smoothed);
        if let Some((a, b)) = feeder {
            canvas.dashed(a, b, 2.0, 6.0, feeder_colour);
        }
    };
    draw_base(&mut canvas);
    let n = r.steps.len();
    let shown = 8.min(n);
    let mut drawn = Vec::with_capacity(shown + 1);
    for k in 0..shown {
        let i = if shown > 1 {
            k * (n - 1) / (shown - 1)
        } else {
            0
        };
        drawn.push(i);
        draw_posture(
            &mut canvas,
            checker,
            &r.steps[i],
            &r.robot,
            start,
            posture_colour(k as f64 / 7.0),
        );
    }
    // The eight postures may all miss the steps that touch: the deepest one is drawn
    // too, and every touching step's deepest point is ringed (1.5 body radii, dark red).
    let deepest = r.deepest_step().filter(|&i| r.steps[i].touches());
    if let Some(i) = deepest.filter(|i| !drawn.contains(i)) {
        let at = i as f64 / (n - 1).max(1) as f64;
        draw_posture(
            &mut canvas,
            checker,
            &r.steps[i],
            &r.robot,
            start,
            posture_colour(at),
        );
        drawn.push(i);
    }
    let contacts: Vec<Vec2> = r
        .steps
        .iter()
        .filter(|s| s.touches())
        .filter_map(|s| s.contact.map(|c| v2(c.point[0], c.point[1])))
        .collect();
    for &p in &contacts {
        canvas.ring(p, 1.5 * r.robot.body_radius, CONTACT_RING);
    }
    let zoom = (r.robot.length() * canvas.scale() < INSET_BELOW_PX)
        .then(|| inset_step(r))
        .flatten();
    let inset = zoom.map(|i| {
        let step = &r.steps[i];
        let pts = body_points(&r.robot, step);
        let (lo, hi) = bbox(&pts);
        let pad = 3.0 * r.robot.body_radius + 0.1 * (hi - lo).norm();
        let c = (lo + hi) * 0.5;
        let half = 0.5 * (hi.x - lo.x).max(hi.y - lo.y) + pad;
        let (zlo, zhi) = (c - v2(half, half), c + v2(half, half));
        let mut zc = Canvas::view(map, zlo, zhi, INSET_SIDE_PX);
        draw_base(&mut zc);
        draw_posture(&mut zc, checker, step, &r.robot, start, posture_colour(0.3));
        canvas.rect(zlo, zhi, 2.0, Rgb([0, 0, 0]));
        Inset {
            canvas: zc,
            caption: format!(
                "zoom (black box): step {i} of {n}, s = {:.0} mm{}",
                step.s,
                if step.touches() { ", touching" } else { "" }
            ),
        }
    });
    if let (Some(first), Some(last)) = (curve.first(), curve.last()) {
        canvas.start_goal(*first, *last);
    }
    let mut pic = Picture::new(canvas, map, "");
    let s = &r.summary;
    pic.title = format!(
        "track: {}, max path error {} ({:.2} %), max tip error {}",
        r.verdict(),
        length_text(s.max_e_path_mm, false),
        s.max_e_path_pct,
        length_text(s.max_e_tip_mm, false),
    );
    let warning = match crossing {
        FeederCrossing::Nothing => None,
        _ if r.params.check_feeder => {
            Some("the feeder line crosses an obstacle (checked: --check-feeder)")
        }
        FeederCrossing::Island => {
            Some("the feeder line crosses an obstacle inside the map: the body there touches")
        }
        FeederCrossing::Wall => Some(
            "the feeder line crosses a wall at the map's edge, taken as the entry port and \
             NOT checked (use --check-feeder)",
        ),
    };
    pic.warnings.extend(warning.map(str::to_string));
    smooth::curve_legend(&mut pic, smoothed);
    pic.legend.extend([
        (
            Swatch::Line(feeder_colour),
            "feeder line (dashed)".to_string(),
        ),
        (
            Swatch::Line(posture_colour(0.0)),
            format!("{} postures, first (blue)", drawn.len()),
        ),
        (
            Swatch::Line(posture_colour(1.0)),
            "... to last (olive)".to_string(),
        ),
        (
            Swatch::Line(COLLIDING),
            "body touching an obstacle".to_string(),
        ),
    ]);
    if !contacts.is_empty() {
        pic.legend.push((
            Swatch::Dot(CONTACT_RING),
            "deepest point of each touching step".to_string(),
        ));
    }
    pic.legend.extend([
        (Swatch::Dot(Rgb([0, 0, 0])), "tip".to_string()),
        (Swatch::Dot(colour::START), "start".to_string()),
        (Swatch::Dot(colour::GOAL), "goal".to_string()),
    ]);
    pic.inset = inset;
    pic
}

/// Colour of the feeder line when it is clear.
const FEEDER: Rgb<u8> = Rgb([110, 110, 120]);
/// Colour of body pieces that touch an obstacle.
const COLLIDING: Rgb<u8> = Rgb([230, 20, 20]);
/// Colour of the rings around the touching steps' deepest points.
const CONTACT_RING: Rgb<u8> = Rgb([140, 0, 0]);
/// A zoomed inset is added when the robot is shorter than this on the picture.
const INSET_BELOW_PX: f64 = 120.0;
/// Side of the zoomed inset, px.
const INSET_SIDE_PX: f64 = 260.0;

/// The step shown in the inset: the first colliding one, else the largest path error.
fn inset_step(r: &TrackResult) -> Option<usize> {
    r.steps.iter().position(TrackStep::touches).or_else(|| {
        (0..r.steps.len()).max_by(|&a, &b| r.steps[a].e_path.total_cmp(&r.steps[b].e_path))
    })
}

fn bbox(pts: &[Vec2]) -> (Vec2, Vec2) {
    let mut lo = v2(f64::INFINITY, f64::INFINITY);
    let mut hi = v2(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in pts {
        lo = v2(lo.x.min(p.x), lo.y.min(p.y));
        hi = v2(hi.x.max(p.x), hi.y.max(p.y));
    }
    if pts.is_empty() {
        return (v2(0.0, 0.0), v2(1.0, 1.0));
    }
    (lo, hi)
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
    let start = checked_from(smoothed, r);
    smooth::draw_curve(&mut base, &curve, smoothed);
    let n = r.steps.len();
    let frames = 60.min(n);
    let mut bytes = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut bytes, 20);
        enc.set_repeat(Repeat::Infinite)
            .map_err(|e| Failure::input(format!("cannot encode GIF: {e}")))?;
        let shown: Vec<usize> = (0..frames)
            .map(|k| {
                if frames > 1 {
                    k * (n - 1) / (frames - 1)
                } else {
                    0
                }
            })
            .collect();
        let captions: Vec<(String, String)> = shown.iter().map(|&i| gif_caption(r, i)).collect();
        let width = gif_width(&base.img, &captions);
        for (&i, caption) in shown.iter().zip(&captions) {
            let step = &r.steps[i];
            let mut canvas = base.clone();
            draw_posture(
                &mut canvas,
                checker,
                step,
                &r.robot,
                start,
                posture_colour(0.3),
            );
            let img = gif_frame(&canvas.img, width, caption, r.summary.safe, step.touches());
            let rgba = image::DynamicImage::ImageRgb8(img).into_rgba8();
            let frame = Frame::from_parts(rgba, 0, 0, Delay::from_numer_denom_ms(80, 1));
            enc.encode_frame(frame)
                .map_err(|e| Failure::input(format!("cannot encode GIF: {e}")))?;
        }
    }
    Ok(bytes)
}

/// Height (px) of the caption strip above each GIF frame: two lines of the 5 × 7 font.
const GIF_CAPTION_PX: u32 = 34;

/// The caption lines of GIF frame `i`: the run's verdict (as the track picture's title
/// gives it) and the step shown.
fn gif_caption(r: &TrackResult, i: usize) -> (String, String) {
    let at = format!(
        "step {} of {}, tip at s = {}",
        i + 1,
        r.steps.len(),
        length_text(r.steps[i].s, false)
    );
    (format!("track: {}", r.verdict()), at)
}

/// Width (px) of the GIF's frames: the view's, or the widest caption's where the view
/// is narrower (a tall, thin map), so that every frame has the same size.
fn gif_width(view: &image::RgbImage, captions: &[(String, String)]) -> u32 {
    let widest = captions
        .iter()
        .map(|(verdict, at)| text_width(verdict, 1).max(text_width(&format!("{at} touching"), 1)))
        .max()
        .unwrap_or(0);
    view.width().max(widest + 12)
}

/// A GIF frame `width` px wide: the drawn map view under its caption ([`gif_caption`]),
/// the verdict red when the track is not safe, "touching" in red where the step touches.
fn gif_frame(
    view: &image::RgbImage,
    width: u32,
    (verdict, at): &(String, String),
    safe: bool,
    touches: bool,
) -> image::RgbImage {
    let mut img = image::RgbImage::from_pixel(width, view.height() + GIF_CAPTION_PX, colour::PAPER);
    image::imageops::replace(&mut img, view, 0, GIF_CAPTION_PX as i64);
    let ink = if safe { colour::INK } else { colour::WARN };
    draw_text(&mut img, 6, 5, verdict, 1, ink);
    draw_text(&mut img, 6, 19, at, 1, colour::INK);
    if touches {
        let x = 6 + text_width(at, 1) as i64 + 6;
        draw_text(&mut img, x, 19, "touching", 1, colour::WARN);
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Red pixels of `canvas` in the world box `lo`..`hi`.
    fn red_in(canvas: &Canvas, lo: Vec2, hi: Vec2) -> usize {
        let ((vlo, vhi), s) = (canvas.bounds(), canvas.scale());
        let h = (vhi.y - vlo.y) * s;
        let (x0, x1) = ((lo.x - vlo.x) * s, (hi.x - vlo.x) * s);
        let (y0, y1) = (h - (hi.y - vlo.y) * s, h - (lo.y - vlo.y) * s);
        canvas
            .img
            .enumerate_pixels()
            .filter(|&(x, y, p)| {
                let (x, y) = (x as f64 + 0.5, y as f64 + 0.5);
                *p == COLLIDING && x >= x0 && x <= x1 && y >= y0 && y <= y1
            })
            .count()
    }

    #[test]
    fn the_body_on_the_feeder_line_is_drawn_red_only_when_the_feeder_is_checked() {
        // A straight curve from 12 mm off two walls, a 10 mm body, and a small block on
        // the curve 300 mm along: the steps from there on touch, while the body's last
        // piece before the start passes within the radius of the left wall.
        let (w, h) = (500, 400);
        let mut cells = vec![false; w * h];
        for y in 198..204 {
            for x in 242..248 {
                cells[(h - 1 - y) * w + x] = true;
            }
        }
        let map = GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap();
        let robot = Robot {
            body_radius: 10.0,
            ..Robot::default()
        };
        let traj = Trajectory::from_polyline(&[v2(12.0, 12.0), v2(480.0, 380.0)]).unwrap();
        let checker = CollisionChecker::new(&map);
        let params = TrackParams {
            repair: false,
            ..TrackParams::default()
        };
        let r = track(&traj, &checker, &robot, &params, &|_, _| true).unwrap();
        let step = r
            .steps
            .iter()
            .find(|s| s.touches() && s.s < robot.length())
            .expect("a touching step while the body is fed in");
        let corner = (v2(0.0, 0.0), v2(25.0, 25.0));
        let block = (v2(230.0, 185.0), v2(260.0, 215.0));
        let drawn = |start: Option<f64>| {
            let mut canvas = Canvas::new(&map);
            draw_posture(&mut canvas, &checker, step, &robot, start, Rgb([0, 0, 255]));
            canvas
        };
        let unchecked = drawn(Some(traj.start()));
        assert!(red_in(&unchecked, block.0, block.1) > 0);
        assert_eq!(red_in(&unchecked, corner.0, corner.1), 0);
        let checked = drawn(None);
        assert!(red_in(&checked, corner.0, corner.1) > 0);
    }
}
