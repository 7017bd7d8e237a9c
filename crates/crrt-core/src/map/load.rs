//! Map decoding: PNG/PGM images, ROS `map_server` YAML and sidecar JSON (SPEC §1).

use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::{ImageReader, Limits};
use serde::Deserialize;

use super::read::{header_size, read_image, read_text, strip_bom};
use super::{GridMap, MapSource, check_size};
use crate::error::{CrrtError, Result};
use crate::geom::{Vec2, v2};

/// The sidecar `NAME.json` beside `NAME.png`: default start/goal (world mm) and resolution.
/// Other keys are ignored (and reported by [`load_map_file`] and [`apply_sidecar`]).
#[derive(Debug, Clone, Default, Deserialize, serde::Serialize, PartialEq)]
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

/// The keys a sidecar may carry.
const SIDECAR_KEYS: [&str; 4] = ["start", "goal", "resolution", "radius"];
/// The keys of a ROS map_server YAML that crrt reads (plus `start` and `goal` in mm).
const YAML_KEYS: [&str; 9] = [
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
    "start",
    "goal",
];
/// Deepest nesting of `[` and `{` accepted in a YAML file (checked before parsing: the
/// parser's time grows steeply with the depth).
pub const MAX_YAML_DEPTH: usize = 64;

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

/// A map loaded from a file, with what else the loading found.
#[derive(Debug, Clone)]
pub struct LoadedMap {
    /// The map.
    pub map: GridMap,
    /// Every file read: the map file, then its sidecar or the YAML's image.
    pub files: Vec<PathBuf>,
    /// Keys of the sidecar or YAML that crrt does not know and ignored, as
    /// `file: key` for a one-line warning each.
    pub ignored_keys: Vec<String>,
}

impl LoadedMap {
    /// The warning for the ignored keys (`None` if there are none).
    pub fn warning(&self) -> Option<String> {
        (!self.ignored_keys.is_empty())
            .then(|| format!("ignored unknown map keys: {}", self.ignored_keys.join(", ")))
    }
}

fn load_err(path: &Path, reason: impl Into<String>) -> CrrtError {
    CrrtError::MapLoad {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Loads a map from a PNG/PGM image (with optional sidecar JSON) or a ROS YAML file.
///
/// `resolution` overrides the sidecar's or YAML's resolution (mm per cell). Unknown
/// sidecar or YAML keys are ignored; [`load_map_file`] also returns their names.
pub fn load_map(path: &Path, resolution: Option<f64>) -> Result<GridMap> {
    load_map_file(path, resolution).map(|l| l.map)
}

/// [`load_map`], also returning the files read and the ignored keys.
///
/// Only regular files are read; an image's header is read and its size checked before
/// the rest of the file, so a device, a FIFO or an enormous file is refused quickly.
pub fn load_map_file(path: &Path, resolution: Option<f64>) -> Result<LoadedMap> {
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
    let bytes = read_image(path)?;
    let mut files = vec![path.to_path_buf()];
    let mut ignored_keys = Vec::new();
    let sidecar = read_sidecar(path)?;
    if let Some((_, side, keys)) = &sidecar {
        files.push(side.clone());
        ignored_keys.extend(keys.iter().map(|k| format!("{}: {k}", side.display())));
    }
    let sidecar = sidecar.map(|(s, _, _)| s);
    let res = resolution
        .or(sidecar.as_ref().and_then(|s| s.resolution))
        .unwrap_or(1.0);
    crate::error::check_positive("resolution", res)?;
    let luma = decode_luma(&bytes, path)?;
    let (w, h) = (luma.width() as usize, luma.height() as usize);
    let occupied = luma.as_raw().iter().map(|&v| v < 128).collect();
    let mut map = GridMap::new(w, h, res, [0.0, 0.0], occupied)?;
    map.source = Some(MapSource {
        file: path.display().to_string(),
        image: None,
        resolution_mm: res,
        origin_mm: [0.0, 0.0],
        resolution_m: None,
        origin_m: None,
        cells: [w, h],
        unknown_cells: 0,
    });
    if let Some(s) = sidecar {
        map.start = s.start.map(|p| v2(p[0], p[1]));
        map.goal = s.goal.map(|p| v2(p[0], p[1]));
        map.radius = s.radius;
    }
    Ok(LoadedMap {
        map,
        files,
        ignored_keys,
    })
}

/// Parses a sidecar JSON document and applies it to `map` (start, goal, radius).
/// Returns the keys it ignored (beyond `start`, `goal`, `resolution`, `radius`).
pub fn apply_sidecar(map: &mut GridMap, json: &str) -> Result<Vec<String>> {
    let (s, ignored) = parse_sidecar(json, Path::new("<sidecar>"))?;
    map.start = s.start.map(|p| v2(p[0], p[1]));
    map.goal = s.goal.map(|p| v2(p[0], p[1]));
    map.radius = s.radius;
    Ok(ignored)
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
    let (w, h) = header_size(bytes, path)?;
    check_size(w, h, &path.display().to_string())?;
    let mut reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| load_err(path, e.to_string()))?;
    if reader.format().is_none() {
        return Err(load_err(
            path,
            "not a PNG or PGM image (unrecognised format)",
        ));
    }
    let mut limits = Limits::default();
    // 4 bytes per pixel at most for the formats we accept, plus slack.
    limits.max_alloc = Some(crate::map::MAX_CELLS * 8);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| load_err(path, format!("cannot decode image: {e}")))?;
    Ok(img.into_luma8())
}

/// A point `[x, y]` of two finite numbers, or a message saying what `name` must be.
fn json_point(name: &str, v: &serde_json::Value) -> std::result::Result<Option<[f64; 2]>, String> {
    if v.is_null() {
        return Ok(None);
    }
    let pair = v.as_array().filter(|a| a.len() == 2).and_then(|a| {
        Some([a[0].as_f64()?, a[1].as_f64()?]).filter(|p| p.iter().all(|c| c.is_finite()))
    });
    pair.map(Some)
        .ok_or_else(|| format!("`{name}` must be [x, y] (two finite numbers in mm), got {v}"))
}

/// A number, or a message saying what `name` must be.
fn json_number(name: &str, v: &serde_json::Value) -> std::result::Result<Option<f64>, String> {
    if v.is_null() {
        return Ok(None);
    }
    v.as_f64()
        .map(Some)
        .ok_or_else(|| format!("`{name}` must be a number, got {v}"))
}

/// Parses sidecar JSON (a leading byte-order mark is allowed): known keys are checked
/// (a wrong type is an error), other keys returned by name.
fn parse_sidecar(text: &str, path: &Path) -> Result<(MapSidecar, Vec<String>)> {
    let malformed = |m: String| load_err(path, format!("malformed sidecar JSON: {m}"));
    let value: serde_json::Value =
        serde_json::from_str(strip_bom(text)).map_err(|e| malformed(e.to_string()))?;
    let obj = value.as_object().ok_or_else(|| {
        malformed(format!(
            "expected an object with keys {}, got {value}",
            SIDECAR_KEYS.join(", ")
        ))
    })?;
    let mut s = MapSidecar::default();
    let mut ignored = Vec::new();
    for (k, v) in obj {
        match k.as_str() {
            "start" => s.start = json_point(k, v).map_err(malformed)?,
            "goal" => s.goal = json_point(k, v).map_err(malformed)?,
            "resolution" => s.resolution = json_number(k, v).map_err(malformed)?,
            "radius" => s.radius = json_number(k, v).map_err(malformed)?,
            _ => ignored.push(k.clone()),
        }
    }
    if let Some(r) = s.radius
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(load_err(
            path,
            format!("radius must be a finite number >= 0, got {r}"),
        ));
    }
    if let Some(r) = s.resolution
        && !(r.is_finite() && r > 0.0)
    {
        return Err(load_err(
            path,
            format!("resolution must be a finite number > 0, got {r}"),
        ));
    }
    Ok((s, ignored))
}

/// The sidecar beside `image_path`, if there is one: its contents, path and ignored keys.
fn read_sidecar(image_path: &Path) -> Result<Option<(MapSidecar, PathBuf, Vec<String>)>> {
    let side = image_path.with_extension("json");
    if side == image_path || !side.exists() {
        return Ok(None);
    }
    let text = read_text(&side)?;
    let (s, ignored) = parse_sidecar(&text, &side)?;
    Ok(Some((s, side, ignored)))
}

/// Deepest nesting of flow collections (`[`, `{`) in YAML text, outside quoted scalars
/// and comments.
fn yaml_flow_depth(text: &str) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    let mut quote: Option<char> = None;
    let mut comment = false;
    let mut prev = '\n';
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if comment {
            comment = c != '\n';
        } else if let Some(q) = quote {
            if q == '"' && c == '\\' {
                chars.next();
            } else if c == q {
                quote = None;
            }
        } else {
            match c {
                '#' if prev.is_whitespace() => comment = true,
                // A quoted scalar starts a token; a quote inside a plain scalar is text.
                '"' | '\'' if prev.is_whitespace() || ":,[{".contains(prev) => quote = Some(c),
                '[' | '{' => {
                    depth += 1;
                    max = max.max(depth);
                }
                ']' | '}' => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
        prev = c;
    }
    max
}

/// A `start`/`goal` YAML value that is not `[x, y]`, as a message.
fn yaml_point_error(name: &str, v: &serde_yaml::Value) -> Option<String> {
    let ok = match v {
        serde_yaml::Value::Null => true,
        serde_yaml::Value::Sequence(s) => s.len() == 2 && s.iter().all(|c| c.as_f64().is_some()),
        _ => false,
    };
    (!ok).then(|| {
        let shown = serde_yaml::to_string(v).unwrap_or_default();
        format!(
            "`{name}` must be [x, y] (two numbers in mm), got {}",
            shown.trim().replace('\n', " ")
        )
    })
}

fn load_ros_yaml(path: &Path, resolution: Option<f64>) -> Result<LoadedMap> {
    let text = read_text(path)?;
    let depth = yaml_flow_depth(&text);
    if depth > MAX_YAML_DEPTH {
        return Err(load_err(
            path,
            format!(
                "malformed YAML: nested {depth} levels deep, above the limit of {MAX_YAML_DEPTH}"
            ),
        ));
    }
    let malformed = |m: String| load_err(path, format!("malformed YAML: {m}"));
    let value: serde_yaml::Value =
        serde_yaml::from_str(&text).map_err(|e| malformed(e.to_string()))?;
    let mut ignored_keys = Vec::new();
    if let serde_yaml::Value::Mapping(m) = &value {
        for (k, v) in m {
            let name = match k {
                serde_yaml::Value::String(s) => s.clone(),
                other => serde_yaml::to_string(other)
                    .unwrap_or_default()
                    .trim()
                    .to_string(),
            };
            if !YAML_KEYS.contains(&name.as_str()) {
                ignored_keys.push(format!("{}: {name}", path.display()));
            } else if let ("start" | "goal", Some(msg)) =
                (name.as_str(), yaml_point_error(&name, v))
            {
                return Err(malformed(msg));
            }
        }
    }
    let y: RosYaml = serde_yaml::from_value(value).map_err(|e| malformed(e.to_string()))?;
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
    let bytes = read_image(&img_path).map_err(|e| match e {
        CrrtError::MapLoad { reason, .. } => load_err(
            path,
            format!("image `{}` cannot be read: {reason}", img_path.display()),
        ),
        other => other,
    })?;
    let luma = decode_luma(&bytes, &img_path)?;
    // Each cell: (occupied, unknown). Unknown cells (neither free nor occupied) are
    // obstacles too, and remembered so pictures can draw them apart from walls.
    let cells: Vec<(bool, bool)> = luma
        .as_raw()
        .iter()
        .map(|&v| {
            let p = if raw {
                if v > 100 {
                    return (false, true);
                }
                v as f64 / 100.0
            } else if negate {
                v as f64 / 255.0
            } else {
                (255.0 - v as f64) / 255.0
            };
            (p > occ_t, p <= occ_t && p >= free_t)
        })
        .collect();
    let occupied = cells.iter().map(|&(o, _)| o).collect();
    let unknown = cells.iter().map(|&(_, u)| u).collect();
    let res = resolution.unwrap_or(res_m * 1000.0);
    let mut map = GridMap::new(
        luma.width() as usize,
        luma.height() as usize,
        res,
        [origin[0] * 1000.0, origin[1] * 1000.0],
        occupied,
    )?;
    map.set_unknown(unknown)?;
    map.source = Some(MapSource {
        file: path.display().to_string(),
        image: Some(img_path.display().to_string()),
        resolution_mm: res,
        origin_mm: [origin[0] * 1000.0, origin[1] * 1000.0],
        resolution_m: Some(res_m),
        origin_m: Some([origin[0], origin[1], origin[2]]),
        cells: [map.width(), map.height()],
        unknown_cells: map.unknown_count(),
    });
    let pt = |p: [f64; 2]| -> Result<Vec2> {
        if p[0].is_finite() && p[1].is_finite() {
            Ok(v2(p[0], p[1]))
        } else {
            Err(load_err(path, "start/goal must be finite numbers"))
        }
    };
    map.start = y.start.map(pt).transpose()?;
    map.goal = y.goal.map(pt).transpose()?;
    Ok(LoadedMap {
        map,
        files: vec![path.to_path_buf(), img_path],
        ignored_keys,
    })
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
    fn sidecars_return_ignored_keys_and_refuse_wrong_types() {
        let mut m = load_map_bytes(&png_bytes(4, 4, |_, _| 255), 1.0).unwrap();
        let ignored = apply_sidecar(
            &mut m,
            "\u{feff}{\"start\": [1, 1], \"made_by\": \"gen\", \"seed\": 3, \"radius\": null}",
        )
        .unwrap();
        assert_eq!(ignored, ["made_by", "seed"]);
        assert_eq!(m.start, Some(v2(1.0, 1.0)));
        assert_eq!(m.radius, None);
        for (bad, needle) in [
            ("{\"start\": [30, 30, 0]}", "`start` must be [x, y]"),
            ("{\"goal\": {\"x\": 1}}", "`goal` must be [x, y]"),
            ("{\"resolution\": \"1\"}", "`resolution` must be a number"),
            ("[1, 2]", "expected an object"),
        ] {
            let e = apply_sidecar(&mut m, bad).unwrap_err().to_string();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn yaml_flow_depth_ignores_quotes_and_comments() {
        assert_eq!(yaml_flow_depth("a: [[1], {b: [2]}]"), 3);
        assert_eq!(yaml_flow_depth("a: '[[[' # [[[[\nb: \"[\\\"[\""), 0);
        assert_eq!(yaml_flow_depth("a: it's [1]"), 1);
        assert_eq!(yaml_flow_depth(&"[".repeat(100)), 100);
    }

    #[test]
    fn refuses_huge_header_before_allocating() {
        // A PGM header declaring 60000 x 60000 pixels with no data.
        let err = load_map_bytes(b"P5\n60000 60000\n255\n", 1.0).unwrap_err();
        assert!(matches!(err, CrrtError::MapTooLarge { .. }), "{err}");
    }
}
