//! Map decoding: PNG/PGM images, ROS `map_server` YAML and sidecar JSON (SPEC §1).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::{ImageReader, Limits};
use serde::Deserialize;

use super::{GridMap, check_size};
use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};

/// The sidecar `NAME.json` beside `NAME.png`: default start/goal (world mm) and resolution.
#[derive(Debug, Clone, Default, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MapSidecar {
    /// Default start [x, y] in mm.
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// Default goal [x, y] in mm.
    #[serde(default)]
    pub goal: Option<[f64; 2]>,
    /// mm per cell (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<f64>,
    /// Suggested body radius (mm) for this map, used when none is given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
}

/// ROS map_server YAML keys (metres), plus optional `start`/`goal` in mm.
#[derive(Debug, Deserialize)]
struct RosYaml {
    image: Option<String>,
    resolution: Option<f64>,
    origin: Option<Vec<f64>>,
    #[serde(default)]
    negate: serde_yaml::Value,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
    start: Option<[f64; 2]>,
    goal: Option<[f64; 2]>,
}

fn load_err(path: &Path, reason: impl Into<String>) -> CrrtError {
    CrrtError::MapLoad {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Loads a map from a PNG/PGM image (with optional sidecar JSON) or a ROS YAML file.
///
/// `resolution` overrides the sidecar's or YAML's resolution (mm per cell).
pub fn load_map(path: &Path, resolution: Option<f64>) -> Result<GridMap> {
    if let Some(r) = resolution {
        crate::error::check_positive("resolution", r)?;
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if ext == "yaml" || ext == "yml" {
        return load_ros_yaml(path, resolution);
    }
    let bytes = std::fs::read(path).map_err(|e| load_err(path, e.to_string()))?;
    let sidecar = read_sidecar(path)?;
    let res = resolution
        .or(sidecar.as_ref().and_then(|s| s.resolution))
        .unwrap_or(1.0);
    crate::error::check_positive("resolution", res)?;
    let luma = decode_luma(&bytes, path)?;
    let (w, h) = (luma.width() as usize, luma.height() as usize);
    let occupied = luma.as_raw().iter().map(|&v| v < 128).collect();
    let mut map = GridMap::new(w, h, res, [0.0, 0.0], occupied)?;
    if let Some(s) = sidecar {
        map.start = s.start.map(|p| v2(p[0], p[1]));
        map.goal = s.goal.map(|p| v2(p[0], p[1]));
        map.radius = s.radius;
    }
    Ok(map)
}

/// Parses a sidecar JSON document and applies it to `map` (start, goal, radius).
pub fn apply_sidecar(map: &mut GridMap, json: &str) -> Result<()> {
    let s: MapSidecar = serde_json::from_str(json).map_err(|e| {
        load_err(
            Path::new("<sidecar>"),
            format!("malformed sidecar JSON: {e}"),
        )
    })?;
    map.start = s.start.map(|p| v2(p[0], p[1]));
    map.goal = s.goal.map(|p| v2(p[0], p[1]));
    map.radius = s.radius;
    Ok(())
}

/// Decodes an in-memory PNG/PGM image as a bare map (luma < 128 = obstacle).
pub fn load_map_bytes(bytes: &[u8], resolution: f64) -> Result<GridMap> {
    let path = Path::new("<memory>");
    let luma = decode_luma(bytes, path)?;
    let (w, h) = (luma.width() as usize, luma.height() as usize);
    let occupied = luma.as_raw().iter().map(|&v| v < 128).collect();
    GridMap::new(w, h, resolution, [0.0, 0.0], occupied)
}

/// Decodes an image to 8-bit luma, refusing oversize headers before allocating.
fn decode_luma(bytes: &[u8], path: &Path) -> Result<image::GrayImage> {
    if bytes.is_empty() {
        return Err(load_err(path, "file is empty"));
    }
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| load_err(path, e.to_string()))?;
    if reader.format().is_none() {
        return Err(load_err(
            path,
            "not a PNG or PGM image (unrecognised format)",
        ));
    }
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| load_err(path, format!("bad image header: {e}")))?;
    check_size(w as u64, h as u64, &path.display().to_string())?;
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| load_err(path, e.to_string()))?;
    let mut limits = Limits::default();
    // 4 bytes per pixel at most for the formats we accept, plus slack.
    limits.max_alloc = Some(crate::map::MAX_CELLS * 8);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| load_err(path, format!("cannot decode image: {e}")))?;
    Ok(img.into_luma8())
}

fn read_sidecar(image_path: &Path) -> Result<Option<MapSidecar>> {
    let side = image_path.with_extension("json");
    if side == image_path || !side.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&side).map_err(|e| load_err(&side, e.to_string()))?;
    let s: MapSidecar = serde_json::from_str(&text)
        .map_err(|e| load_err(&side, format!("malformed sidecar JSON: {e}")))?;
    for p in [s.start, s.goal].into_iter().flatten() {
        if !p[0].is_finite() || !p[1].is_finite() {
            return Err(load_err(&side, "start/goal must be finite numbers"));
        }
    }
    if let Some(r) = s.radius
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(load_err(
            &side,
            format!("radius must be a finite number >= 0, got {r}"),
        ));
    }
    if let Some(r) = s.resolution
        && !(r.is_finite() && r > 0.0)
    {
        return Err(load_err(
            &side,
            format!("resolution must be a finite number > 0, got {r}"),
        ));
    }
    Ok(Some(s))
}

fn load_ros_yaml(path: &Path, resolution: Option<f64>) -> Result<GridMap> {
    let text = std::fs::read_to_string(path).map_err(|e| load_err(path, e.to_string()))?;
    let y: RosYaml =
        serde_yaml::from_str(&text).map_err(|e| load_err(path, format!("malformed YAML: {e}")))?;
    let image = y
        .image
        .ok_or_else(|| load_err(path, "YAML has no `image` key"))?;
    let res_m = y
        .resolution
        .ok_or_else(|| load_err(path, "YAML has no `resolution` key"))?;
    if !(res_m.is_finite() && res_m > 0.0) {
        return Err(load_err(
            path,
            format!("`resolution` must be > 0, got {res_m}"),
        ));
    }
    let origin = y.origin.unwrap_or_else(|| vec![0.0, 0.0, 0.0]);
    if origin.len() != 3 || origin.iter().any(|v| !v.is_finite()) {
        return Err(load_err(
            path,
            "`origin` must be three finite numbers [x, y, yaw]",
        ));
    }
    if origin[2] != 0.0 {
        return Err(load_err(
            path,
            format!("non-zero origin yaw {} is not supported", origin[2]),
        ));
    }
    let negate = match &y.negate {
        serde_yaml::Value::Null => false,
        serde_yaml::Value::Bool(b) => *b,
        serde_yaml::Value::Number(n) => n.as_f64() != Some(0.0),
        _ => return Err(load_err(path, "`negate` must be 0 or 1")),
    };
    let occ_t = y.occupied_thresh.unwrap_or(0.65);
    let free_t = y.free_thresh.unwrap_or(0.196);
    if !(0.0..=1.0).contains(&occ_t) || !(0.0..=1.0).contains(&free_t) || free_t > occ_t {
        return Err(load_err(
            path,
            "thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1",
        ));
    }
    let raw = match y.mode.as_deref() {
        None | Some("trinary") | Some("scale") => false,
        Some("raw") => true,
        Some(m) => return Err(load_err(path, format!("unknown mode `{m}`"))),
    };
    let img_path: PathBuf = {
        let p = Path::new(&image);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    let bytes = std::fs::read(&img_path).map_err(|e| {
        load_err(
            path,
            format!("image `{}` cannot be read: {e}", img_path.display()),
        )
    })?;
    let luma = decode_luma(&bytes, &img_path)?;
    let occupied = luma
        .as_raw()
        .iter()
        .map(|&v| {
            let p = if raw {
                if v > 100 {
                    return true; // unknown
                }
                v as f64 / 100.0
            } else if negate {
                v as f64 / 255.0
            } else {
                (255.0 - v as f64) / 255.0
            };
            // occupied, or unknown (neither free nor occupied): both are obstacles.
            p > occ_t || p >= free_t
        })
        .collect();
    let res = resolution.unwrap_or(res_m * 1000.0);
    let mut map = GridMap::new(
        luma.width() as usize,
        luma.height() as usize,
        res,
        [origin[0] * 1000.0, origin[1] * 1000.0],
        occupied,
    )?;
    let pt = |p: [f64; 2]| -> Result<Vec2> {
        if p[0].is_finite() && p[1].is_finite() {
            Ok(v2(p[0], p[1]))
        } else {
            Err(load_err(path, "start/goal must be finite numbers"))
        }
    };
    map.start = y.start.map(pt).transpose()?;
    map.goal = y.goal.map(pt).transpose()?;
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png_bytes(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Vec<u8> {
        let img = image::GrayImage::from_fn(w, h, |x, y| image::Luma([f(x, y)]));
        let mut out = Vec::new();
        img.write_to(&mut Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    #[test]
    fn png_threshold_and_orientation() {
        let bytes = png_bytes(3, 2, |x, y| {
            if x == 0 && y == 0 {
                0
            } else if x == 1 {
                127
            } else {
                200
            }
        });
        let m = load_map_bytes(&bytes, 2.0).unwrap();
        assert_eq!((m.width(), m.height()), (3, 2));
        assert!(m.is_occupied(0, 0));
        assert!(m.is_occupied(1, 0) && m.is_occupied(1, 1));
        assert!(!m.is_occupied(2, 1) && !m.is_occupied(0, 1));
        assert_eq!(m.size_mm(), (6.0, 4.0));
    }

    #[test]
    fn rejects_non_images_and_empty() {
        assert!(load_map_bytes(b"", 1.0).is_err());
        assert!(load_map_bytes(b"hello world, not an image", 1.0).is_err());
        let mut bytes = png_bytes(4, 4, |_, _| 255);
        bytes.truncate(bytes.len() / 2);
        assert!(load_map_bytes(&bytes, 1.0).is_err());
    }

    #[test]
    fn refuses_huge_header_before_allocating() {
        // A PGM header declaring 60000 x 60000 pixels with no data.
        let err = load_map_bytes(b"P5\n60000 60000\n255\n", 1.0).unwrap_err();
        assert!(matches!(err, CrrtError::MapTooLarge { .. }), "{err}");
    }
}
