//! Pictures: a canvas showing the map, onto which paths, trees, curves and robot
//! postures are drawn in world millimetres. Line drawing is hand-written (a few lines
//! of stepping along the segment) to avoid a drawing dependency.

use std::io::Cursor;

use crrt_core::geom::Vec2;
use crrt_core::map::GridMap;
use image::{ImageFormat, Rgb, RgbImage};

use crate::Failure;

/// Colours used across pictures.
pub mod colour {
    use image::Rgb;
    /// Obstacles.
    pub const OBSTACLE: Rgb<u8> = Rgb([60, 60, 70]);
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
}

/// Longer side of every picture in pixels, whatever the map size.
const TARGET_SIDE_PX: f64 = 1000.0;

/// An image of a map with a world-to-pixel transform.
#[derive(Clone)]
pub struct Canvas {
    /// The picture.
    pub img: RgbImage,
    lo: Vec2,
    px_per_mm: f64,
    height_px: f64,
}

impl Canvas {
    /// Draws `map` (obstacles dark, free space light), scaled so the longer side is
    /// 1000 px.
    pub fn new(map: &GridMap) -> Self {
        Self::with_side(map, TARGET_SIDE_PX)
    }

    /// Like [`Canvas::new`] with the longer side `side_px` pixels.
    pub fn with_side(map: &GridMap, side_px: f64) -> Self {
        let (wmm, hmm) = map.size_mm();
        let px_per_mm = side_px / wmm.max(hmm);
        let (w, h) = (
            (wmm * px_per_mm).round().max(1.0) as u32,
            (hmm * px_per_mm).round().max(1.0) as u32,
        );
        let (lo, _) = map.bounds();
        let mut img = RgbImage::from_pixel(w, h, colour::FREE);
        let cells_per_px = 1.0 / (px_per_mm * map.resolution());
        for py in 0..h {
            for px in 0..w {
                let col = ((px as f64 + 0.5) * cells_per_px) as usize;
                let row = ((py as f64 + 0.5) * cells_per_px) as usize;
                if col < map.width() && row < map.height() && map.is_occupied(col, row) {
                    img.put_pixel(px, py, colour::OBSTACLE);
                }
            }
        }
        Canvas {
            img,
            lo,
            px_per_mm,
            height_px: h as f64,
        }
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
        let (w, h) = (self.img.width() as i64, self.img.height() as i64);
        let r = r.max(0.5);
        let (x0, x1) = ((x - r).floor() as i64, (x + r).ceil() as i64);
        let (y0, y1) = ((y - r).floor() as i64, (y + r).ceil() as i64);
        for py in y0.max(0)..=y1.min(h - 1) {
            for px in x0.max(0)..=x1.min(w - 1) {
                let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
                if dx * dx + dy * dy <= r * r {
                    self.img.put_pixel(px as u32, py as u32, c);
                }
            }
        }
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
        let len = ((bx - ax).powi(2) + (by - ay).powi(2)).sqrt();
        let n = (len * 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            self.disc_at(ax + (bx - ax) * t, ay + (by - ay) * t, width_px * 0.5, c);
        }
    }

    /// A polyline.
    pub fn polyline(&mut self, pts: &[Vec2], width_px: f64, c: Rgb<u8>) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], width_px, c);
        }
    }

    /// Start (green) and goal (blue) markers.
    pub fn start_goal(&mut self, start: Vec2, goal: Vec2) {
        self.disc_px(start, 6.0, colour::START);
        self.disc_px(goal, 6.0, colour::GOAL);
    }

    /// Encodes as PNG.
    pub fn png_bytes(&self) -> Result<Vec<u8>, Failure> {
        let mut out = Vec::new();
        self.img
            .write_to(&mut Cursor::new(&mut out), ImageFormat::Png)
            .map_err(|e| Failure::input(format!("cannot encode picture: {e}")))?;
        Ok(out)
    }
}
