//! Occupancy grid maps (SPEC §1): construction, world/cell conversion, loading.
//!
//! Cell `(col, row)` with row 0 at the *top* of the image covers
//! x ∈ [origin.x + col·res, origin.x + (col+1)·res) and
//! y ∈ [origin.y + (H−1−row)·res, origin.y + (H−row)·res).

mod generate;
mod load;
mod read;

pub use generate::{GeneratedMap, MapGenParams, generate_map};
pub use load::{
    LoadedMap, MAX_YAML_DEPTH, MapSidecar, apply_sidecar, load_map, load_map_bytes, load_map_file,
};

use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};

/// Largest number of cells a map may have (10 000 × 10 000). Larger images are
/// refused from their header, before any pixel buffer is allocated.
pub const MAX_CELLS: u64 = 100_000_000;
/// Largest extent of a map and of its origin's coordinates, mm (1000 km): keeps every
/// derived length finite.
pub const MAX_EXTENT_MM: f64 = 1e9;
/// Largest width or height of a map, in cells.
pub const MAX_SIDE: u64 = 50_000;

/// An occupancy grid with optional default start and goal.
///
/// Maps compare equal when their grids and defaults are: where a map came from
/// (`source`) and which of its obstacle cells were unknown (kept for pictures) do not
/// count, so a map rebuilt from its occupancy equals the one it came from.
#[derive(Debug, Clone)]
pub struct GridMap {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Vec2,
    /// Row-major, row 0 = top of the image; `true` = obstacle.
    occupied: Vec<bool>,
    /// Default start from a sidecar or YAML, world mm.
    pub start: Option<Vec2>,
    /// Default goal from a sidecar or YAML, world mm.
    pub goal: Option<Vec2>,
    /// Suggested body radius (mm) from a sidecar, used when none is given.
    pub radius: Option<f64>,
    /// Row-major like `occupied`: the cells that were unknown in the source (a ROS
    /// map's neither-free-nor-occupied cells). They are obstacles for planning; kept so
    /// pictures can draw them apart from walls. Empty when the source had none.
    unknown: Vec<bool>,
    /// Where the map came from: file, resolution and origin as given (for the outputs'
    /// `map` record). `None` for maps built in memory.
    pub source: Option<MapSource>,
}

impl PartialEq for GridMap {
    fn eq(&self, o: &Self) -> bool {
        (self.width, self.height, self.resolution, self.origin)
            == (o.width, o.height, o.resolution, o.origin)
            && (self.start, self.goal, self.radius) == (o.start, o.goal, o.radius)
            && self.occupied == o.occupied
    }
}

/// Where a map came from, as recorded in the JSON outputs' `map` key.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapSource {
    /// The file the map was read from (the YAML for a ROS map), as given.
    pub file: String,
    /// The image file, when the map file was a ROS YAML.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// Cell size in mm.
    pub resolution_mm: f64,
    /// World position of the lower-left corner, mm.
    pub origin_mm: [f64; 2],
    /// Cell size in metres as the ROS YAML gives it (`None` for images with sidecars).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution_m: Option<f64>,
    /// The ROS YAML's `origin` [x, y, yaw] in metres and radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin_m: Option<[f64; 3]>,
    /// Width and height in cells.
    pub cells: [usize; 2],
    /// Number of cells that were unknown in the source (drawn apart, planned as walls).
    pub unknown_cells: usize,
}

impl GridMap {
    /// Builds a map from row-major occupancy (`true` = obstacle, row 0 = top).
    ///
    /// ```
    /// use crrt_core::map::GridMap;
    /// let m = GridMap::new(3, 2, 1.0, [0.0, 0.0], vec![false; 6]).unwrap();
    /// assert_eq!(m.size_mm(), (3.0, 2.0));
    /// ```
    pub fn new(
        width: usize,
        height: usize,
        resolution: f64,
        origin: [f64; 2],
        occupied: Vec<bool>,
    ) -> Result<Self> {
        crate::error::check_positive("resolution", resolution)?;
        if !origin[0].is_finite() || !origin[1].is_finite() {
            return Err(CrrtError::param("origin", "must be finite"));
        }
        if width == 0 || height == 0 {
            return Err(CrrtError::param(
                "occupancy",
                format!("map must not be empty, got {width}x{height}"),
            ));
        }
        check_size(width as u64, height as u64, "<memory>")?;
        let extent = (width.max(height) as f64) * resolution;
        let within = |v: f64| v.is_finite() && v.abs() <= MAX_EXTENT_MM;
        if !(within(extent) && within(origin[0]) && within(origin[1])) {
            return Err(CrrtError::param(
                "resolution",
                format!(
                    "the map would span {extent} mm (origin {origin:?}); at most {MAX_EXTENT_MM} mm is supported"
                ),
            ));
        }
        if occupied.len() != width * height {
            return Err(CrrtError::param(
                "occupancy",
                format!(
                    "expected {} cells for {width}x{height}, got {}",
                    width * height,
                    occupied.len()
                ),
            ));
        }
        Ok(GridMap {
            width,
            height,
            resolution,
            origin: v2(origin[0], origin[1]),
            occupied,
            start: None,
            goal: None,
            radius: None,
            unknown: Vec::new(),
            source: None,
        })
    }

    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }
    /// Cell size in mm.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }
    /// World position of the lower-left corner, mm.
    pub fn origin(&self) -> Vec2 {
        self.origin
    }
    /// Width and height in mm.
    pub fn size_mm(&self) -> (f64, f64) {
        (
            self.width as f64 * self.resolution,
            self.height as f64 * self.resolution,
        )
    }
    /// Lower-left and upper-right corners of the map rectangle, world mm.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let (w, h) = self.size_mm();
        (self.origin, self.origin + v2(w, h))
    }
    /// Row-major occupancy, row 0 = top.
    pub fn occupancy(&self) -> &[bool] {
        &self.occupied
    }
    /// Whether the cell in image column `col`, image row `row` is an obstacle.
    #[inline]
    pub fn is_occupied(&self, col: usize, row: usize) -> bool {
        self.occupied[row * self.width + col]
    }
    /// Number of obstacle cells.
    pub fn occupied_count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }
    /// The cell containing world point `p`, or `None` outside the map.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.resolution;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return None;
        }
        // Both are at least 0 here, so the (saturating) cast is the floor.
        let col = q.x as usize;
        let from_bottom = q.y as usize;
        if col >= self.width || from_bottom >= self.height {
            return None;
        }
        Some((col, self.height - 1 - from_bottom))
    }
    /// World rectangle `(min, max)` of cell `(col, row)`.
    pub fn cell_rect(&self, col: usize, row: usize) -> (Vec2, Vec2) {
        let r = self.resolution;
        let min = self.origin + v2(col as f64 * r, (self.height - 1 - row) as f64 * r);
        (min, min + v2(r, r))
    }
    /// Whether `p` lies inside the map rectangle.
    pub fn contains(&self, p: Vec2) -> bool {
        let (lo, hi) = self.bounds();
        p.x >= lo.x && p.y >= lo.y && p.x <= hi.x && p.y <= hi.y
    }
    /// Whether cell `(col, row)` was unknown in the source (it is also an obstacle).
    #[inline]
    pub fn is_unknown(&self, col: usize, row: usize) -> bool {
        !self.unknown.is_empty() && self.unknown[row * self.width + col]
    }
    /// Number of cells that were unknown in the source.
    pub fn unknown_count(&self) -> usize {
        self.unknown.iter().filter(|&&u| u).count()
    }
    /// Marks cells as unknown (row-major, row 0 = top); unknown cells become obstacles.
    pub fn set_unknown(&mut self, unknown: Vec<bool>) -> Result<()> {
        if unknown.len() != self.occupied.len() {
            return Err(CrrtError::param(
                "unknown",
                format!(
                    "expected {} cells, got {}",
                    self.occupied.len(),
                    unknown.len()
                ),
            ));
        }
        for (o, &u) in self.occupied.iter_mut().zip(&unknown) {
            *o |= u;
        }
        self.unknown = if unknown.iter().any(|&u| u) {
            unknown
        } else {
            Vec::new()
        };
        Ok(())
    }
    /// The world rectangle `(min, max)` of the cells that are not unknown (the whole map
    /// when none is unknown, `None` when every cell is).
    pub fn known_bounds(&self) -> Option<(Vec2, Vec2)> {
        if self.unknown.is_empty() {
            return Some(self.bounds());
        }
        let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
        for (i, _) in self.unknown.iter().enumerate().filter(|(_, u)| !**u) {
            let (c, r) = (i % self.width, i / self.width);
            (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
        }
        if c0 == usize::MAX {
            return None;
        }
        let (lo, _) = self.cell_rect(c0, r1);
        let (_, hi) = self.cell_rect(c1, r0);
        Some((lo, hi))
    }
    /// Sets the obstacle flag of one cell.
    pub fn set_occupied(&mut self, col: usize, row: usize, value: bool) {
        self.occupied[row * self.width + col] = value;
    }
}

/// Refuses map sizes above [`MAX_CELLS`] / [`MAX_SIDE`].
pub(crate) fn check_size(width: u64, height: u64, path: &str) -> Result<()> {
    if width > MAX_SIDE || height > MAX_SIDE || width.saturating_mul(height) > MAX_CELLS {
        return Err(CrrtError::MapTooLarge {
            path: path.into(),
            width,
            height,
            limit: format!("{MAX_CELLS} cells (10000x10000) and {MAX_SIDE} per side"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_convention_row0_is_top() {
        // 2x2 map, obstacle in the top-left image pixel.
        let m = GridMap::new(2, 2, 10.0, [0.0, 0.0], vec![true, false, false, false]).unwrap();
        assert_eq!(m.cell_of(v2(5.0, 15.0)), Some((0, 0)));
        assert_eq!(m.cell_of(v2(5.0, 5.0)), Some((0, 1)));
        assert_eq!(m.cell_of(v2(20.0, 5.0)), None);
        assert_eq!(m.cell_rect(0, 0), (v2(0.0, 10.0), v2(10.0, 20.0)));
        assert!(m.is_occupied(0, 0));
    }

    #[test]
    fn unknown_cells_are_obstacles_and_bound_the_known_area() {
        // 4x3 map: only the middle 2x1 cells of row 1 are known.
        let mut m = GridMap::new(4, 3, 10.0, [100.0, 0.0], vec![false; 12]).unwrap();
        assert_eq!(m.known_bounds(), Some(m.bounds()));
        let unknown: Vec<bool> = (0..12).map(|i| !(i == 5 || i == 6)).collect();
        m.set_unknown(unknown).unwrap();
        assert_eq!(m.unknown_count(), 10);
        assert!(m.is_occupied(0, 0) && m.is_unknown(0, 0));
        assert!(!m.is_occupied(1, 1) && !m.is_unknown(1, 1));
        assert_eq!(m.known_bounds(), Some((v2(110.0, 10.0), v2(130.0, 20.0))));
        let rebuilt = GridMap::new(4, 3, 10.0, [100.0, 0.0], m.occupancy().to_vec()).unwrap();
        assert_eq!(rebuilt, m, "provenance does not count in equality");
        m.set_unknown(vec![true; 12]).unwrap();
        assert_eq!(m.known_bounds(), None);
        assert!(m.set_unknown(vec![true; 3]).is_err());
    }

    #[test]
    fn rejects_bad_construction() {
        assert!(GridMap::new(2, 2, 0.0, [0.0, 0.0], vec![false; 4]).is_err());
        assert!(GridMap::new(2, 2, f64::NAN, [0.0, 0.0], vec![false; 4]).is_err());
        assert!(GridMap::new(2, 2, 1.0, [0.0, 0.0], vec![false; 3]).is_err());
        assert!(GridMap::new(0, 2, 1.0, [0.0, 0.0], vec![]).is_err());
        assert!(GridMap::new(2, 2, 1.0, [f64::INFINITY, 0.0], vec![false; 4]).is_err());
    }
}
