//! Pictures: a canvas showing the map (cropped to its known area; unknown space drawn
//! apart from walls), onto which paths, trees, curves and robot postures are drawn in
//! world millimetres, and a [`Picture`] that frames it with a title, axes (mm, or m on
//! metre-scale maps), a scale bar, a legend and optionally a colour bar and a zoomed
//! inset. Line and text drawing are hand-written (a few lines of stepping along the
//! segment, a 5 × 7 bitmap font) to avoid a drawing dependency.

use std::io::Cursor;

use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;
use image::{ImageFormat, Rgb, RgbImage};

use crate::Failure;
use crate::font::{DEPTH, HEIGHT, draw_text, text_width};

/// Colours used across pictures.
pub mod colour {
    use image::Rgb;
    /// Obstacles.
    pub const OBSTACLE: Rgb<u8> = Rgb([60, 60, 70]);
    /// Cells that were unknown in the source map (planned as obstacles).
    pub const UNKNOWN: Rgb<u8> = Rgb([196, 202, 214]);
    /// Free space.
    pub const FREE: Rgb<u8> = Rgb([250, 250, 247]);
    /// Tree edges.
    pub const TREE: Rgb<u8> = Rgb([170, 200, 230]);
    /// Raw tree path.
    pub const RAW: Rgb<u8> = Rgb([245, 160, 50]);
    /// Optimised path.
    pub const PATH: Rgb<u8> = Rgb([210, 30, 40]);
    /// Start marker.
    pub const START: Rgb<u8> = Rgb([30, 160, 60]);
    /// Goal marker.
    pub const GOAL: Rgb<u8> = Rgb([40, 80, 220]);
    /// Text, ticks and frames.
    pub const INK: Rgb<u8> = Rgb([20, 20, 25]);
    /// Warnings.
    pub const WARN: Rgb<u8> = Rgb([200, 20, 20]);
    /// Figure background.
    pub const PAPER: Rgb<u8> = Rgb([255, 255, 255]);
}

/// Longer side of every map view in pixels, whatever the map size.
const TARGET_SIDE_PX: f64 = 1000.0;
/// Views at least this wide or tall (mm) are labelled in metres.
const METRE_SCALE_MM: f64 = 5000.0;

/// An image of part of a map with a world-to-pixel transform.
#[derive(Clone)]
pub struct Canvas {
    /// The picture.
    pub img: RgbImage,
    lo: Vec2,
    hi: Vec2,
    px_per_mm: f64,
    height_px: f64,
}

impl Canvas {
    /// Draws `map` (obstacles dark, unknown space grey-blue, free space light), cropped
    /// to its known area, scaled so the longer side is 1000 px.
    pub fn new(map: &GridMap) -> Self {
        Self::with_side(map, TARGET_SIDE_PX)
    }

    /// Like [`Canvas::new`] with the longer side `side_px` pixels.
    pub fn with_side(map: &GridMap, side_px: f64) -> Self {
        let (lo, hi) = known_view(map);
        Self::view(map, lo, hi, side_px)
    }

    /// The world rectangle `lo`..`hi` of `map` with its longer side `side_px` pixels
    /// (outside the map drawn as unknown).
    pub fn view(map: &GridMap, lo: Vec2, hi: Vec2, side_px: f64) -> Self {
        let (wmm, hmm) = ((hi.x - lo.x).max(1e-9), (hi.y - lo.y).max(1e-9));
        let px_per_mm = side_px / wmm.max(hmm);
        let (w, h) = (
            (wmm * px_per_mm).round().max(1.0) as u32,
            (hmm * px_per_mm).round().max(1.0) as u32,
        );
        let img = background(map, lo, hi, px_per_mm, w, h);
        Canvas {
            img,
            lo,
            hi,
            px_per_mm,
            height_px: h as f64,
        }
    }

    /// The world rectangle shown, `(lower-left, upper-right)` in mm.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        (self.lo, self.hi)
    }

    fn to_px(&self, p: Vec2) -> (f64, f64) {
        (
            (p.x - self.lo.x) * self.px_per_mm,
            self.height_px - (p.y - self.lo.y) * self.px_per_mm,
        )
    }

    /// Pixels per millimetre.
    pub fn scale(&self) -> f64 {
        self.px_per_mm
    }

    /// A filled disc of radius `r_px` pixels centred on world point `p`.
    pub fn disc_px(&mut self, p: Vec2, r_px: f64, c: Rgb<u8>) {
        let (x, y) = self.to_px(p);
        self.disc_at(x, y, r_px, c);
    }

    fn disc_at(&mut self, x: f64, y: f64, r: f64, c: Rgb<u8>) {
        disc(&mut self.img, x, y, r, c);
    }

    /// A world-space circle outline of radius `r_mm` (e.g. the body radius).
    pub fn ring(&mut self, p: Vec2, r_mm: f64, c: Rgb<u8>) {
        let n = ((r_mm * self.px_per_mm) * 6.0).clamp(16.0, 720.0) as usize;
        for k in 0..n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            let q = p + Vec2::new(a.cos(), a.sin()) * r_mm;
            let (x, y) = self.to_px(q);
            self.disc_at(x, y, 0.6, c);
        }
    }

    /// A line of `width_px` pixels from world `a` to world `b`.
    pub fn line(&mut self, a: Vec2, b: Vec2, width_px: f64, c: Rgb<u8>) {
        let (ax, ay) = self.to_px(a);
        let (bx, by) = self.to_px(b);
        line_px(&mut self.img, (ax, ay), (bx, by), width_px, c);
    }

    /// A dashed line (dashes and gaps of `dash_px` pixels).
    pub fn dashed(&mut self, a: Vec2, b: Vec2, width_px: f64, dash_px: f64, c: Rgb<u8>) {
        let len_px = (b - a).norm() * self.px_per_mm;
        let n = (len_px / dash_px).ceil().max(1.0) as usize;
        for k in (0..n).step_by(2) {
            let (t0, t1) = (k as f64 / n as f64, ((k + 1) as f64 / n as f64).min(1.0));
            self.line(a + (b - a) * t0, a + (b - a) * t1, width_px, c);
        }
    }

    /// A polyline.
    pub fn polyline(&mut self, pts: &[Vec2], width_px: f64, c: Rgb<u8>) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], width_px, c);
        }
    }

    /// The outline of the world rectangle `lo`..`hi`.
    pub fn rect(&mut self, lo: Vec2, hi: Vec2, width_px: f64, c: Rgb<u8>) {
        let corners = [lo, v2(hi.x, lo.y), hi, v2(lo.x, hi.y), lo];
        self.polyline(&corners, width_px, c);
    }

    /// `text` beside world point `p` (offset by `(dx, dy)` pixels), on a white box.
    pub fn label(&mut self, p: Vec2, dx: f64, dy: f64, text: &str, c: Rgb<u8>) {
        let (x, y) = self.to_px(p);
        let (w, h) = (text_width(text, 2) as i64, (2 * (HEIGHT + DEPTH)) as i64);
        // Keep the label inside the picture.
        let x = ((x + dx) as i64).clamp(2, (self.img.width() as i64 - w - 2).max(2));
        let y = ((y + dy) as i64).clamp(2, (self.img.height() as i64 - h - 2).max(2));
        fill(&mut self.img, x - 2, y - 2, w + 4, h + 4, colour::PAPER);
        draw_text(&mut self.img, x, y, text, 2, c);
    }

    /// Start (green) and goal (blue) markers, labelled.
    pub fn start_goal(&mut self, start: Vec2, goal: Vec2) {
        self.disc_px(start, 6.0, colour::START);
        self.disc_px(goal, 6.0, colour::GOAL);
        self.label(start, 9.0, 4.0, "start", colour::START);
        self.label(goal, 9.0, -18.0, "goal", colour::GOAL);
    }

    /// Encodes as PNG.
    pub fn png_bytes(&self) -> Result<Vec<u8>, Failure> {
        encode(&self.img)
    }
}

/// The known area of `map` with a margin of 3 % (at least two cells), within the map.
fn known_view(map: &GridMap) -> (Vec2, Vec2) {
    let (mlo, mhi) = map.bounds();
    let Some((lo, hi)) = map.known_bounds() else {
        return (mlo, mhi);
    };
    let pad = ((hi - lo).norm() * 0.03).max(2.0 * map.resolution());
    (
        v2((lo.x - pad).max(mlo.x), (lo.y - pad).max(mlo.y)),
        v2((hi.x + pad).min(mhi.x), (hi.y + pad).min(mhi.y)),
    )
}

/// The map drawn over `w` × `h` pixels from the top-left corner (`lo.x`, `hi.y`) at
/// `px_per_mm`: each pixel takes the colour of the cell holding its centre (unknown
/// outside the map). A cell's column depends only on a point's x and its row only on
/// its y ([`GridMap::cell_of`] maps each coordinate on its own), so each pixel column's
/// and row's cell are found once.
fn background(map: &GridMap, lo: Vec2, hi: Vec2, px_per_mm: f64, w: u32, h: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(w, h, colour::FREE);
    // A point inside the map's first column and last row (the bottom one) pairs with
    // each coordinate in turn.
    let (inside, _) = map.cell_rect(0, map.height() - 1);
    let half = 0.5 * map.resolution();
    let cols: Vec<Option<usize>> = (0..w)
        .map(|px| {
            let x = lo.x + (px as f64 + 0.5) / px_per_mm;
            map.cell_of(v2(x, inside.y + half)).map(|(col, _)| col)
        })
        .collect();
    for py in 0..h {
        let y = hi.y - (py as f64 + 0.5) / px_per_mm;
        let Some((_, row)) = map.cell_of(v2(inside.x + half, y)) else {
            for px in 0..w {
                img.put_pixel(px, py, colour::UNKNOWN);
            }
            continue;
        };
        for (px, col) in (0..w).zip(&cols) {
            let c = match *col {
                None => colour::UNKNOWN,
                Some(col) if map.is_unknown(col, row) => colour::UNKNOWN,
                Some(col) if map.is_occupied(col, row) => colour::OBSTACLE,
                Some(_) => continue,
            };
            img.put_pixel(px, py, c);
        }
    }
    img
}

fn disc(img: &mut RgbImage, x: f64, y: f64, r: f64, c: Rgb<u8>) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let r = r.max(0.5);
    let (x0, x1) = ((x - r).floor() as i64, (x + r).ceil() as i64);
    let (y0, y1) = ((y - r).floor() as i64, (y + r).ceil() as i64);
    for py in y0.max(0)..=y1.min(h - 1) {
        for px in x0.max(0)..=x1.min(w - 1) {
            let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
            if dx * dx + dy * dy <= r * r {
                img.put_pixel(px as u32, py as u32, c);
            }
        }
    }
}

/// Smallest disc radius (px) from which [`line_px`] finds a line's pixels row by row
/// rather than by stamping each of its discs (the same pixels either way; a test checks
/// it): a thick line's discs overlap many times over (each pixel tested by up to
/// 4·radius discs), a thin line's hardly.
const SCAN_RADIUS_PX: f64 = 3.0;

/// A line of `width_px` pixels from `a` to `b` (pixel coordinates): the union of the
/// discs of radius `width_px / 2` (at least half a pixel) centred at `n + 1` evenly
/// spaced points from `a` to `b`, n = ⌈2 · length⌉ (at least 1): half a pixel apart or
/// less.
pub(crate) fn line_px(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), width_px: f64, c: Rgb<u8>) {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    if !len.is_finite() || len > 1e6 {
        return;
    }
    let n = (len * 2.0).ceil().max(1.0) as usize;
    let centre = |k: usize| {
        let t = k as f64 / n as f64;
        (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
    };
    let r = (width_px * 0.5).max(0.5);
    if r >= SCAN_RADIUS_PX && n >= 8 {
        scan_discs(img, a, b, n, &centre, r, c);
    } else {
        for k in 0..=n {
            let (x, y) = centre(k);
            disc(img, x, y, r, c);
        }
    }
}

/// The pixels of `img` that [`disc`] of radius `r` at any of `centre(0..=n)` would
/// colour, found row by row: the centres lie in order along the segment `a`–`b` (at
/// least a quarter pixel apart, as `n >= 2` gives), so a pixel is covered if and only
/// if one of the few centres nearest its projection covers it (any other lies at
/// least 0.1 px² further in squared distance, far beyond rounding), each tested with
/// `disc`'s own arithmetic.
fn scan_discs(
    img: &mut RgbImage,
    a: (f64, f64),
    b: (f64, f64),
    n: usize,
    centre: &dyn Fn(usize) -> (f64, f64),
    r: f64,
    c: Rgb<u8>,
) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (d0, d1) = (b.0 - a.0, b.1 - a.1);
    let len2 = d0 * d0 + d1 * d1;
    let (first, last) = (centre(0), centre(n));
    // The centres' coordinates are monotone in k (a + d·t rounds monotonically).
    let (y_lo, y_hi) = (first.1.min(last.1), first.1.max(last.1));
    let row0 = ((y_lo - r).floor() as i64).max(0);
    let row1 = ((y_hi + r).ceil() as i64).min(h - 1);
    let covers = |k: usize, px: i64, py: i64| {
        let (x, y) = centre(k);
        let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
        dx * dx + dy * dy <= r * r
    };
    let k_of = |t: f64| (t * n as f64).clamp(0.0, n as f64);
    for py in row0..=row1 {
        let yc = py as f64 + 0.5;
        // The centres within r of this row's centre line, and one more on each side.
        let (k_lo, k_hi) = if d1 == 0.0 {
            (0, n)
        } else {
            let (t0, t1) = ((yc - r - a.1) / d1, (yc + r - a.1) / d1);
            let (lo, hi) = (k_of(t0.min(t1)), k_of(t0.max(t1)));
            (
                (lo.floor() as usize).saturating_sub(1),
                (hi.ceil() as usize + 1).min(n),
            )
        };
        let (xa, xb) = (centre(k_lo).0, centre(k_hi).0);
        let col0 = ((xa.min(xb) - r).floor() as i64).max(0);
        let col1 = ((xa.max(xb) + r).ceil() as i64).min(w - 1);
        for px in col0..=col1 {
            let t = ((px as f64 + 0.5 - a.0) * d0 + (yc - a.1) * d1) / len2;
            let k = k_of(t).round() as usize;
            if (k.saturating_sub(2)..=(k + 2).min(n)).any(|k| covers(k, px, py)) {
                img.put_pixel(px as u32, py as u32, c);
            }
        }
    }
}

pub(crate) fn fill(img: &mut RgbImage, x: i64, y: i64, w: i64, h: i64, c: Rgb<u8>) {
    for py in y.max(0)..(y + h).min(img.height() as i64) {
        for px in x.max(0)..(x + w).min(img.width() as i64) {
            img.put_pixel(px as u32, py as u32, c);
        }
    }
}

pub(crate) fn encode(img: &RgbImage) -> Result<Vec<u8>, Failure> {
    let mut out = Vec::new();
    img.write_to(&mut Cursor::new(&mut out), ImageFormat::Png)
        .map_err(|e| Failure::input(format!("cannot encode picture: {e}")))?;
    Ok(out)
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy)]
pub enum Swatch {
    /// A line of the colour.
    Line(Rgb<u8>),
    /// A dot of the colour.
    Dot(Rgb<u8>),
    /// A filled square of the colour (map cells).
    Fill(Rgb<u8>),
}

/// A vertical colour bar: `colour(t)` for t from 0 (bottom) to 1 (top), with labels at
/// positions t.
pub struct ColourBar {
    /// What the colours mean.
    pub title: String,
    /// The colour at t ∈ [0, 1].
    pub colour: fn(f64) -> Rgb<u8>,
    /// Labels at positions t.
    pub ticks: Vec<(f64, String)>,
}

/// A zoomed view shown beside the map, and where it is on the map.
pub struct Inset {
    /// The zoomed canvas.
    pub canvas: Canvas,
    /// Its caption.
    pub caption: String,
}

/// A canvas framed with a title, axes, a scale bar and a legend.
pub struct Picture {
    /// The map view with everything drawn on it.
    pub canvas: Canvas,
    /// One line at the top.
    pub title: String,
    /// Lines under the title, in red (e.g. "the feeder line crosses a wall").
    pub warnings: Vec<String>,
    /// Legend entries.
    pub legend: Vec<(Swatch, String)>,
    /// A colour bar under the legend.
    pub colour_bar: Option<ColourBar>,
    /// A zoomed inset under the legend.
    pub inset: Option<Inset>,
}

/// Left margin (y tick labels), right panel width, bottom margin (x labels).
const LEFT: u32 = 90;
const PANEL: u32 = 290;
const BOTTOM: u32 = 56;
/// Height of the scale bar (label and bar) at the panel's foot.
const SCALE_BAR_H: u32 = 30;

impl Picture {
    /// A picture of `canvas` titled `title` with the map's legend entries (obstacle, and
    /// unknown when the map has unknown cells).
    pub fn new(canvas: Canvas, map: &GridMap, title: impl Into<String>) -> Self {
        let mut legend = vec![(Swatch::Fill(colour::OBSTACLE), "obstacle".to_string())];
        if map.unknown_count() > 0 {
            legend.push((
                Swatch::Fill(colour::UNKNOWN),
                "unknown (planned as obstacle)".to_string(),
            ));
        }
        Picture {
            canvas,
            title: title.into(),
            warnings: Vec::new(),
            legend,
            colour_bar: None,
            inset: None,
        }
    }

    /// Whether the axes are labelled in metres (views of 5 m or more).
    pub fn in_metres(&self) -> bool {
        let (lo, hi) = self.canvas.bounds();
        (hi.x - lo.x).max(hi.y - lo.y) >= METRE_SCALE_MM
    }

    /// The framed image.
    pub fn render(&self) -> RgbImage {
        let plot = &self.canvas.img;
        let top = 62 + 22 * self.warnings.len() as u32;
        let (pw, ph) = (plot.width(), plot.height());
        let panel_h = self.panel_height();
        let width = LEFT + pw + self.panel_width();
        let height = (top + ph + BOTTOM).max(top + panel_h + 10);
        let mut img = RgbImage::from_pixel(width, height, colour::PAPER);
        image::imageops::replace(&mut img, plot, LEFT as i64, top as i64);
        self.frame_and_axes(&mut img, top);
        let scale = if text_width(&self.title, 2) + 20 <= width {
            2
        } else {
            1
        };
        draw_text(&mut img, 10, 12, &self.title, scale, colour::INK);
        for (k, w) in self.warnings.iter().enumerate() {
            let s = if text_width(w, 2) + 20 <= width { 2 } else { 1 };
            draw_text(&mut img, 10, 36 + 22 * k as i64, w, s, colour::WARN);
        }
        self.panel(&mut img, (LEFT + pw + 20) as i64, top as i64);
        img
    }

    /// Encodes the framed image as PNG.
    pub fn png_bytes(&self) -> Result<Vec<u8>, Failure> {
        encode(&self.render())
    }

    fn panel_width(&self) -> u32 {
        let legend = self.legend.iter().map(|(_, l)| text_width(l, 2) + 34);
        let bar = self.colour_bar.iter().flat_map(|b| {
            let ticks = b.ticks.iter().map(|(_, l)| text_width(l, 2) + 36);
            ticks.chain([text_width(&b.title, 2)])
        });
        let inset = self
            .inset
            .iter()
            .map(|i| i.canvas.img.width().max(text_width(&i.caption, 1)));
        legend
            .chain(bar)
            .chain(inset)
            .max()
            .unwrap_or(0)
            .max(PANEL - 40)
            + 40
    }

    fn panel_height(&self) -> u32 {
        let mut h = 24 * self.legend.len() as u32 + 20;
        if self.colour_bar.is_some() {
            h += 210;
        }
        if let Some(i) = &self.inset {
            h += i.canvas.img.height() + 40;
        }
        h + SCALE_BAR_H
    }

    fn frame_and_axes(&self, img: &mut RgbImage, top: u32) {
        let c = &self.canvas;
        let (pw, ph) = (c.img.width() as i64, c.img.height() as i64);
        let (l, t) = (LEFT as i64, top as i64);
        let ink = colour::INK;
        fill(img, l - 1, t - 1, pw + 2, 1, ink);
        fill(img, l - 1, t + ph, pw + 2, 1, ink);
        fill(img, l - 1, t - 1, 1, ph + 2, ink);
        fill(img, l + pw, t - 1, 1, ph + 2, ink);
        let (unit, per) = if self.in_metres() {
            ("m", 1000.0)
        } else {
            ("mm", 1.0)
        };
        let (lo, hi) = c.bounds();
        let step_x = nice_step((hi.x - lo.x) / (pw as f64 / 140.0).max(1.0));
        for (v, label) in ticks(lo.x, hi.x, step_x, per) {
            let x = l + ((v - lo.x) * c.px_per_mm).round() as i64;
            fill(img, x, t + ph, 1, 6, ink);
            let w = text_width(&label, 2) as i64;
            draw_text(img, x - w / 2, t + ph + 10, &label, 2, ink);
        }
        let step_y = nice_step((hi.y - lo.y) / (ph as f64 / 90.0).max(1.0));
        for (v, label) in ticks(lo.y, hi.y, step_y, per) {
            let y = t + ph - ((v - lo.y) * c.px_per_mm).round() as i64;
            fill(img, l - 6, y, 6, 1, ink);
            let w = text_width(&label, 2) as i64;
            draw_text(img, l - 10 - w, y - 7, &label, 2, ink);
        }
        let xl = format!("x ({unit})");
        let w = text_width(&xl, 2) as i64;
        draw_text(img, l + pw / 2 - w / 2, t + ph + 34, &xl, 2, ink);
        // Above the frame's left edge, clear of the top tick's label.
        draw_text(img, l, t - 24, &format!("y ({unit})"), 2, ink);
    }

    /// The scale bar at `(x, y)` in the panel beside the map (inside the frame it hid
    /// the map's corner, where the robot enters on most maps): a nice length of about
    /// a fifth of the view, short enough for the panel.
    fn scale_bar(&self, img: &mut RgbImage, x: i64, y: i64) {
        let c = &self.canvas;
        let (lo, hi) = c.bounds();
        let fits = f64::from(PANEL - 60) / c.px_per_mm;
        let len_mm = nice_floor(((hi.x - lo.x) / 5.0).min(fits));
        let len_px = (len_mm * c.px_per_mm).round().max(2.0) as i64;
        let label = if self.in_metres() {
            format!("{} m", trim_num(len_mm / 1000.0))
        } else {
            format!("{} mm", trim_num(len_mm))
        };
        let x = x + 4;
        fill(img, x, y + 22, len_px, 5, colour::INK);
        fill(img, x, y + 18, 2, 9, colour::INK);
        fill(img, x + len_px - 2, y + 18, 2, 9, colour::INK);
        draw_text(img, x, y, &label, 2, colour::INK);
    }

    fn panel(&self, img: &mut RgbImage, x: i64, mut y: i64) {
        for (swatch, label) in &self.legend {
            match *swatch {
                Swatch::Line(c) => fill(img, x, y + 5, 26, 4, c),
                Swatch::Dot(c) => disc(img, x as f64 + 13.0, y as f64 + 7.0, 5.0, c),
                Swatch::Fill(c) => {
                    fill(img, x + 4, y, 16, 15, colour::INK);
                    fill(img, x + 5, y + 1, 14, 13, c);
                }
            }
            draw_text(img, x + 34, y, label, 2, colour::INK);
            y += 24;
        }
        y += 16;
        if let Some(bar) = &self.colour_bar {
            draw_text(img, x, y, &bar.title, 2, colour::INK);
            y += 24;
            let h = 160i64;
            for k in 0..h {
                let t = 1.0 - k as f64 / (h - 1) as f64;
                fill(img, x + 4, y + k, 22, 1, (bar.colour)(t));
            }
            for (t, label) in &bar.ticks {
                let ty = y + ((1.0 - t) * (h - 1) as f64).round() as i64;
                fill(img, x + 26, ty, 6, 1, colour::INK);
                draw_text(img, x + 36, ty - 7, label, 2, colour::INK);
            }
            y += h + 26;
        }
        if let Some(inset) = &self.inset {
            let (w, h) = (
                inset.canvas.img.width() as i64,
                inset.canvas.img.height() as i64,
            );
            image::imageops::replace(img, &inset.canvas.img, x, y);
            fill(img, x - 1, y - 1, w + 2, 1, colour::INK);
            fill(img, x - 1, y + h, w + 2, 1, colour::INK);
            fill(img, x - 1, y - 1, 1, h + 2, colour::INK);
            fill(img, x + w, y - 1, 1, h + 2, colour::INK);
            draw_text(img, x, y + h + 8, &inset.caption, 1, colour::INK);
            y += h + 40;
        }
        self.scale_bar(img, x, y);
    }
}

/// A step of 1, 2 or 5 × 10^k at least `raw`.
pub fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * p)
}

/// The largest 1, 2 or 5 × 10^k at most `raw` (1 for a `raw` that is not positive).
pub fn nice_floor(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s <= raw * (1.0 + 1e-9))
        .unwrap_or(p)
}

/// Tick positions (mm) that are multiples of `step` in `lo..=hi`, labelled in units
/// of `per` mm with as many decimals as the step needs.
pub(crate) fn ticks(lo: f64, hi: f64, step: f64, per: f64) -> Vec<(f64, String)> {
    let decimals = (-(step / per).log10()).ceil().max(0.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .take(200)
        .map(|k| {
            let v = k as f64 * step;
            let shown = v / per;
            let shown = if shown.abs() < 1e-12 { 0.0 } else { shown };
            (v, format!("{shown:.decimals$}"))
        })
        .collect()
}

/// A length for a title: metres with 2 decimals when `metres`, else mm with 1.
pub fn length_text(mm: f64, metres: bool) -> String {
    if metres {
        format!("{:.2} m", mm / 1000.0)
    } else {
        format!("{mm:.1} mm")
    }
}

/// A number without trailing zeros (at most 3 decimals).
pub fn trim_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_and_ticks() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(130.0), 200.0);
        assert_eq!(nice_step(4000.0), 5000.0);
        assert_eq!(nice_step(2000.0), 2000.0);
        assert_eq!(nice_floor(130.0), 100.0);
        assert_eq!(nice_floor(460.0), 200.0);
        assert_eq!(nice_floor(2000.0), 2000.0);
        assert_eq!(nice_floor(0.7), 0.5);
        let t = ticks(-1200.0, 2100.0, 1000.0, 1000.0);
        let labels: Vec<&str> = t.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["-1", "0", "1", "2"]);
        let t = ticks(0.0, 1.0, 0.5, 1.0);
        assert_eq!(t[1].1, "0.5");
        assert_eq!(trim_num(2.5), "2.5");
        assert_eq!(trim_num(200.0), "200");
    }

    /// Each pixel coloured by the cell of its centre, looked up on its own.
    fn background_pixel_by_pixel(map: &GridMap, lo: Vec2, hi: Vec2, side_px: f64) -> RgbImage {
        let (wmm, hmm) = ((hi.x - lo.x).max(1e-9), (hi.y - lo.y).max(1e-9));
        let px_per_mm = side_px / wmm.max(hmm);
        let (w, h) = (
            (wmm * px_per_mm).round().max(1.0) as u32,
            (hmm * px_per_mm).round().max(1.0) as u32,
        );
        RgbImage::from_fn(w, h, |px, py| {
            let p = v2(
                lo.x + (px as f64 + 0.5) / px_per_mm,
                hi.y - (py as f64 + 0.5) / px_per_mm,
            );
            match map.cell_of(p) {
                None => colour::UNKNOWN,
                Some((col, row)) if map.is_unknown(col, row) => colour::UNKNOWN,
                Some((col, row)) if map.is_occupied(col, row) => colour::OBSTACLE,
                Some(_) => colour::FREE,
            }
        })
    }

    /// Every disc of a line stamped in turn (what [`line_px`] draws).
    fn stamped(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), width: f64, c: Rgb<u8>) {
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if !len.is_finite() || len > 1e6 {
            return;
        }
        let n = (len * 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            disc(
                img,
                a.0 + (b.0 - a.0) * t,
                a.1 + (b.1 - a.1) * t,
                width * 0.5,
                c,
            );
        }
    }

    #[test]
    fn lines_cover_the_pixels_of_every_one_of_their_discs() {
        // Random lines on a 70 x 45 image (ends inside, on and beyond its edges, of
        // every length from none to a few hundred pixels, widths from 0 to 40 px; NaN
        // and infinite ones too) against stamping each disc.
        let mut rng = crrt_core::rng::Rng64::new(7);
        let background = RgbImage::from_fn(70, 45, |x, y| Rgb([(x * 3) as u8, (y * 5) as u8, 9]));
        let red = Rgb([255, 0, 0]);
        let mut cases = Vec::new();
        for case in 0..3000 {
            let a = (rng.range(-30.0, 100.0), rng.range(-30.0, 75.0));
            let b = match case % 5 {
                0 => a,
                1 => (a.0 + rng.range(-2.0, 2.0), a.1 + rng.range(-2.0, 2.0)),
                2 => (a.0 + rng.range(-300.0, 300.0), a.1),
                3 => (a.0, a.1 + rng.range(-300.0, 300.0)),
                _ => (rng.range(-30.0, 100.0), rng.range(-30.0, 75.0)),
            };
            let width = match case % 7 {
                0 => rng.range(0.0, 2.0),
                1 => rng.range(5.9, 6.1),
                _ => rng.range(0.0, 40.0),
            };
            cases.push((a, b, width));
        }
        cases.extend([
            ((0.0, 0.0), (f64::NAN, 3.0), 8.0),
            ((0.0, 0.0), (f64::INFINITY, 3.0), 8.0),
            ((5.0, 5.0), (40.0, 30.0), f64::NAN),
            ((5.0, 5.0), (40.0, 30.0), f64::INFINITY),
        ]);
        for (a, b, width) in cases {
            let (mut got, mut want) = (background.clone(), background.clone());
            line_px(&mut got, a, b, width, red);
            stamped(&mut want, a, b, width, red);
            assert!(got == want, "line {a:?} -> {b:?}, width {width}");
        }
    }

    #[test]
    fn the_background_equals_a_pixel_by_pixel_lookup() {
        // A 7 x 5 map of 2.5 mm cells at an odd origin, with obstacles and unknown cells
        // on its edges, drawn at scales above and below one pixel per cell and through
        // views that reach beyond the map on every side.
        let (w, h) = (7, 5);
        let occupied: Vec<bool> = (0..w * h).map(|i| i % 3 == 0 || i == w * h - 1).collect();
        let mut map = GridMap::new(w, h, 2.5, [-3.3, 11.7], occupied).unwrap();
        map.set_unknown((0..w * h).map(|i| i % 5 == 1 || i == 0).collect())
            .unwrap();
        let (mlo, mhi) = map.bounds();
        let views = [
            (mlo, mhi),
            (mlo - v2(4.0, 1.5), mhi + v2(2.0, 6.0)),
            (mlo + v2(3.1, 2.2), mhi - v2(1.7, 0.4)),
            (mhi + v2(1.0, 1.0), mhi + v2(9.0, 3.0)),
        ];
        for (lo, hi) in views {
            for side in [3.0, 17.0, 64.0, 331.0] {
                let canvas = Canvas::view(&map, lo, hi, side);
                let want = background_pixel_by_pixel(&map, lo, hi, side);
                assert!(
                    canvas.img == want,
                    "view {lo:?}..{hi:?} at {side} px differs"
                );
            }
        }
    }

    #[test]
    fn the_frame_shows_the_whole_map_and_the_scale_bar_stands_beside_it() {
        // A 1000 x 1000 mm map with one obstacle: inside the frame the picture is the
        // canvas, pixel for pixel (the scale bar once covered its lower-left corner,
        // where most runs enter the map), and the scale bar's ink lies in the panel.
        let occupied: Vec<bool> = (0..100 * 100)
            .map(|i| i % 100 > 70 && i / 100 < 20)
            .collect();
        let map = GridMap::new(100, 100, 10.0, [0.0, 0.0], occupied).unwrap();
        let canvas = Canvas::new(&map);
        let want = canvas.img.clone();
        let img = Picture::new(canvas, &map, "t").render();
        let top = 62;
        let inside = image::imageops::crop_imm(&img, LEFT, top, want.width(), want.height());
        assert!(inside.to_image() == want, "the map's frame is drawn over");
        let panel_x = LEFT + want.width() + 20;
        let bar_rows = (top..img.height()).filter(|&y| {
            (panel_x..img.width())
                .filter(|&x| *img.get_pixel(x, y) == colour::INK)
                .count()
                > 150
        });
        assert!(bar_rows.count() >= 5, "no scale bar in the panel");
    }
}
