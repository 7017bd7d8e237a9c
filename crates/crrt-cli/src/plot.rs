//! `crrt track --plot`: tendon lengths and tracking errors over the tip's arc length s,
//! as stacked line plots in a PNG (the CLI's counterpart of Python's `crrt.plot`).

use crrt_core::track::TrackResult;
use image::{Rgb, RgbImage};

use crate::Failure;
use crate::font::{draw_text, text_width};
use crate::render::{colour, encode, fill, line_px, nice_step, ticks};

/// One series: a legend label, a colour and its points (s, value).
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Line colour.
    pub colour: Rgb<u8>,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title (with the y unit) and its series.
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// The series.
    pub series: Vec<Series>,
}

const SECTION_COLOURS: [Rgb<u8>; 6] = [
    Rgb([31, 119, 180]),
    Rgb([255, 127, 14]),
    Rgb([44, 160, 44]),
    Rgb([214, 39, 40]),
    Rgb([148, 103, 189]),
    Rgb([140, 86, 75]),
];

/// The panels of a track: every tendon's length (one colour per section, its three
/// tendons solid, lighter and lightest) and E_path, E_tip, all over s.
pub fn track_panels(r: &TrackResult) -> Vec<Panel> {
    let n = r.robot.sections;
    let mut tendons = Vec::new();
    for j in 0..n {
        let base = SECTION_COLOURS[j % SECTION_COLOURS.len()];
        for i in 0..3 {
            let t = i as f64 * 0.3;
            let c = Rgb(base.0.map(|v| (v as f64 + (255.0 - v as f64) * t) as u8));
            tendons.push(Series {
                label: format!("section {} tendon {}", j + 1, i + 1),
                colour: c,
                points: r
                    .steps
                    .iter()
                    .filter_map(|s| Some((s.s, s.tendon_lengths.get(j)?[i])))
                    .collect(),
            });
        }
    }
    let errors = vec![
        Series {
            label: "E_path (RMS)".into(),
            colour: Rgb([31, 119, 180]),
            points: r.steps.iter().map(|s| (s.s, s.e_path)).collect(),
        },
        Series {
            label: "E_tip".into(),
            colour: Rgb([214, 39, 40]),
            points: r.steps.iter().map(|s| (s.s, s.e_tip)).collect(),
        },
    ];
    vec![
        Panel {
            title: "tendon lengths L (mm)".into(),
            series: tendons,
        },
        Panel {
            title: format!(
                "tracking errors (mm); {} of {} steps touching (red ticks)",
                r.touching_steps(),
                r.summary.steps
            ),
            series: errors,
        },
    ]
}

const W: u32 = 1100;
const PANEL_H: u32 = 300;
/// Vertical pitch of the panels: a panel, its axis labels and the next one's title.
const PANEL_PITCH: u32 = PANEL_H + 86;
const LEFT: i64 = 90;
const RIGHT: i64 = 260;

/// The plot's title and its font scale: the run's verdict first (as the track
/// picture's title gives it; drawn red when the track is not safe), then the largest
/// errors as far as they fit the width in the large font.
pub fn track_plot_title(r: &TrackResult) -> (String, u32) {
    let verdict = format!("track: {}", r.verdict());
    let s = &r.summary;
    let titles = [
        format!(
            "{verdict}; max path error {:.2} mm, max tip error {:.2} mm",
            s.max_e_path_mm, s.max_e_tip_mm
        ),
        format!("{verdict}; max path error {:.2} mm", s.max_e_path_mm),
        verdict.clone(),
    ];
    titles
        .into_iter()
        .find(|t| text_width(t, 2) + 20 <= W)
        .map_or((verdict, 1), |t| (t, 2))
}

/// The plot of a track as PNG bytes.
pub fn track_plot(r: &TrackResult) -> Result<Vec<u8>, Failure> {
    let panels = track_panels(r);
    let colliding: Vec<f64> = r
        .steps
        .iter()
        .filter(|s| s.touches())
        .map(|s| s.s)
        .collect();
    let height = 60 + panels.len() as u32 * PANEL_PITCH - 26;
    let mut img = RgbImage::from_pixel(W, height, colour::PAPER);
    let (title, scale) = track_plot_title(r);
    let ink = if r.summary.safe {
        colour::INK
    } else {
        colour::WARN
    };
    draw_text(&mut img, 10, 12, &title, scale, ink);
    let (x0, x1) = r
        .steps
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.s), b.max(s.s))
        });
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else if x0.is_finite() {
        (x0 - 1.0, x0 + 1.0)
    } else {
        (0.0, 1.0)
    };
    for (k, panel) in panels.iter().enumerate() {
        let top = 60 + (k as u32 * PANEL_PITCH) as i64;
        draw_panel(&mut img, panel, top, (x0, x1), &colliding);
    }
    encode(&img)
}

fn draw_panel(img: &mut RgbImage, p: &Panel, top: i64, (x0, x1): (f64, f64), marks: &[f64]) {
    let (w, h) = (W as i64 - LEFT - RIGHT, PANEL_H as i64);
    let ys = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1));
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater) {
        let mid = if y0.is_finite() { y0 } else { 0.0 };
        (y0, y1) = (mid - 1.0, mid + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let to_px = |x: f64, y: f64| {
        (
            LEFT as f64 + (x - x0) / (x1 - x0) * w as f64,
            (top + h) as f64 - (y - y0) / (y1 - y0) * h as f64,
        )
    };
    draw_text(img, LEFT, top - 22, &p.title, 2, colour::INK);
    let ink = colour::INK;
    fill(img, LEFT, top, w, 1, ink);
    fill(img, LEFT, top + h, w, 1, ink);
    fill(img, LEFT, top, 1, h, ink);
    fill(img, LEFT + w, top, 1, h + 1, ink);
    for (v, label) in ticks(x0, x1, nice_step((x1 - x0) / 8.0), 1.0) {
        let (x, _) = to_px(v, y0);
        fill(img, x as i64, top + h, 1, 6, ink);
        let tw = text_width(&label, 2) as i64;
        draw_text(img, x as i64 - tw / 2, top + h + 10, &label, 2, ink);
    }
    draw_text(img, LEFT + w / 2 - 40, top + h + 32, "s (mm)", 2, ink);
    for (v, label) in ticks(y0, y1, nice_step((y1 - y0) / 5.0), 1.0) {
        let (_, y) = to_px(x0, v);
        fill(img, LEFT - 6, y as i64, 6, 1, ink);
        let tw = text_width(&label, 2) as i64;
        draw_text(img, LEFT - 10 - tw, y as i64 - 7, &label, 2, ink);
    }
    for &s in marks {
        let (x, _) = to_px(s, y0);
        fill(img, x as i64, top + h - 8, 1, 8, colour::WARN);
    }
    for s in &p.series {
        for q in s.points.windows(2) {
            line_px(
                img,
                to_px(q[0].0, q[0].1),
                to_px(q[1].0, q[1].1),
                2.0,
                s.colour,
            );
        }
    }
    // Legend: one entry per series (tendon panels: one per section, its first tendon).
    let mut y = top;
    let entries: Vec<&Series> = if p.series.len() > 6 {
        p.series.iter().step_by(3).collect()
    } else {
        p.series.iter().collect()
    };
    for s in entries {
        fill(img, LEFT + w + 14, y + 5, 24, 4, s.colour);
        let label = if p.series.len() > 6 {
            s.label
                .split(" tendon")
                .next()
                .unwrap_or(&s.label)
                .to_string()
        } else {
            s.label.clone()
        };
        draw_text(img, LEFT + w + 44, y, &label, 2, ink);
        y += 22;
    }
    if p.series.len() > 6 {
        draw_text(
            img,
            LEFT + w + 14,
            y + 4,
            "tendons 1-3: dark to light",
            1,
            ink,
        );
    }
}
