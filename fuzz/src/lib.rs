//! The fuzz harnesses of crrt, one function per target. Each takes arbitrary bytes,
//! feeds them to a crrt-core entry point that reads untrusted input, and checks what
//! comes back: an error is fine, a panic or a wrong result is a finding.
//!
//! The same file is compiled into the root test `tests/bad_inputs.rs` (as a module, by
//! `#[path]`), which replays every input kept under `fuzz/regressions/<target>/`
//! through exactly these functions. So this file uses only `crrt_core`, `serde_json`
//! and `tempfile`, the dependencies both builds have.

use std::path::Path;

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::{GridMap, MAX_CELLS, load_map, load_map_bytes};
use crrt_core::planner::PlanResult;
use crrt_core::planner::{Algorithm, PlannerParams, TurnConstraint, plan};
use crrt_core::smooth::{SmoothCurve, SmoothResult};

/// Every target, by name (the folder names under `fuzz/regressions/`).
pub const TARGETS: [&str; 6] = [
    "map_bytes",
    "map_yaml",
    "map_sidecar",
    "plan_json",
    "smooth_json",
    "planner",
];

/// Runs target `name` on `data` (panics on an unknown name).
pub fn run(name: &str, data: &[u8]) {
    match name {
        "map_bytes" => map_bytes(data),
        "map_yaml" => map_yaml(data),
        "map_sidecar" => map_sidecar(data),
        "plan_json" => plan_json(data),
        "smooth_json" => smooth_json(data),
        "planner" => planner(data),
        other => panic!("unknown fuzz target `{other}`"),
    }
}

/// Invariants of any successfully loaded map.
fn check_map(m: &GridMap) {
    assert!(m.width() >= 1 && m.height() >= 1, "empty map accepted");
    assert!((m.width() * m.height()) as u64 <= MAX_CELLS, "oversize map");
    assert_eq!(m.occupancy().len(), m.width() * m.height());
    assert!(m.resolution().is_finite() && m.resolution() > 0.0);
    assert!(m.origin().x.is_finite() && m.origin().y.is_finite());
    for p in [m.start, m.goal].into_iter().flatten() {
        assert!(
            p.x.is_finite() && p.y.is_finite(),
            "non-finite default point"
        );
    }
    if let Some(r) = m.radius {
        assert!(r.is_finite() && r >= 0.0, "bad default radius {r}");
    }
    // Index small maps too: merging cells and building the BVH must cope with any grid.
    if m.width() * m.height() <= 1 << 16 {
        let c = CollisionChecker::new(m);
        let (lo, hi) = m.bounds();
        let _ = c.segment_free(lo, hi, 0.0);
        if m.occupied_count() == 0 {
            assert_eq!(c.obstacle_count(), 0);
        }
    }
}

/// `map_bytes`: `load_map_bytes` on arbitrary bytes (PNG/PGM decoding, size limits).
pub fn map_bytes(data: &[u8]) {
    if let Ok(m) = load_map_bytes(data, 1.0) {
        check_map(&m);
    }
}

/// A 4 x 3 grey image (one black pixel) as PNG bytes, the picture the YAML and sidecar
/// targets point at.
fn tiny_png() -> Vec<u8> {
    grey_png(
        4,
        3,
        &[0, 255, 255, 255, 255, 128, 127, 255, 255, 255, 255, 1],
    )
}

/// An 8-bit greyscale PNG of `w` x `h` declared pixels holding `pixels` (row-major; may
/// be shorter than `w * h`, e.g. empty to craft a header declaring a huge image).
/// Hand-made (stored zlib block, CRCs) so that the harness needs no image encoder.
pub fn grey_png(w: u32, h: u32, pixels: &[u8]) -> Vec<u8> {
    let mut raw = Vec::new();
    if w > 0 {
        for row in pixels.chunks(w as usize) {
            raw.push(0); // filter type None
            raw.extend_from_slice(row);
        }
    }
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = if raw.is_empty() {
        vec![&[]]
    } else {
        raw.chunks(65535).collect()
    };
    for (i, block) in blocks.iter().enumerate() {
        z.push(u8::from(i + 1 == blocks.len()));
        let n = block.len() as u16;
        z.extend_from_slice(&n.to_le_bytes());
        z.extend_from_slice(&(!n).to_le_bytes());
        z.extend_from_slice(block);
    }
    z.extend_from_slice(&adler32(&raw).to_be_bytes());
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    for (kind, body) in [(b"IHDR", ihdr), (b"IDAT", z), (b"IEND", Vec::new())] {
        png.extend_from_slice(&(body.len() as u32).to_be_bytes());
        let mut chunk = kind.to_vec();
        chunk.extend_from_slice(&body);
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    png
}

fn adler32(d: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in d {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

fn crc32(d: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &x in d {
        c ^= x as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A temporary folder holding `map.png` (the tiny image) and `map.pgm` (the same 4 x 3
/// picture as a binary PGM).
fn map_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("map.png"), tiny_png()).expect("write png");
    let mut pgm = b"P5\n4 3\n255\n".to_vec();
    pgm.extend_from_slice(&[0, 255, 255, 255, 255, 128, 127, 255, 255, 255, 255, 1]);
    std::fs::write(dir.path().join("map.pgm"), pgm).expect("write pgm");
    dir
}

fn load_and_check(path: &Path) {
    match load_map(path, None) {
        Ok(m) => check_map(&m),
        Err(e) => assert!(e.is_input_error(), "load error is not an input error: {e}"),
    }
}

/// `map_yaml`: the input as a ROS `map_server` YAML file beside a tiny PNG and PGM,
/// loaded with `load_map`.
pub fn map_yaml(data: &[u8]) {
    let dir = map_folder();
    let path = dir.path().join("input.yaml");
    std::fs::write(&path, data).expect("write yaml");
    load_and_check(&path);
}

/// `map_sidecar`: the input as the sidecar `map.json` beside `map.png`, loaded with
/// `load_map` (default start, goal, radius and resolution).
pub fn map_sidecar(data: &[u8]) {
    let dir = map_folder();
    std::fs::write(dir.path().join("map.json"), data).expect("write sidecar");
    load_and_check(&dir.path().join("map.png"));
}

/// `plan_json`: `PlanResult::from_json` and `usable_path` on arbitrary text; an accepted
/// path has at least two finite points without consecutive duplicates, and the
/// document writes back as JSON that parses again.
pub fn plan_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(file) = PlanResult::from_json(text) else {
        return;
    };
    if let Ok(path) = file.usable_path() {
        assert!(file.success);
        assert!(path.len() >= 2);
        assert!(path.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
        assert!(path.windows(2).all(|w| w[0] != w[1]));
    }
    let back = file.to_json(true, true);
    assert!(
        PlanResult::from_json(&back).is_ok(),
        "plan.json written from a parsed document does not parse: {back}"
    );
}

/// `smooth_json`: `smooth.json` text into `SmoothResult`, then `SmoothCurve::from_result`;
/// an accepted curve has a finite length matching the document and evaluates to finite
/// points, the ends at the first and last control points.
pub fn smooth_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(res) = serde_json::from_str::<SmoothResult>(text) else {
        return;
    };
    let Ok(curve) = SmoothCurve::from_result(&res) else {
        return;
    };
    let len = curve.length();
    assert!(
        len.is_finite() && len >= 0.0,
        "accepted a curve of length {len}"
    );
    assert!((len - res.length).abs() <= 1e-6 * (1.0 + len));
    for s in [0.0, 0.25 * len, 0.5 * len, len, -1.0, len + 1.0, f64::NAN] {
        let p = curve.eval(s);
        assert!(
            p.pos.x.is_finite() && p.pos.y.is_finite() && p.heading.is_finite(),
            "eval({s}) of an accepted curve is not finite: {p:?}"
        );
    }
    let (first, last) = (
        res.control_points[0],
        res.control_points[res.control_points.len() - 1],
    );
    let scale = 1e-6 * (1.0 + len + first[0].abs().max(first[1].abs()));
    assert!((curve.eval(0.0).pos - v2(first[0], first[1])).norm() <= scale);
    assert!((curve.eval(len).pos - v2(last[0], last[1])).norm() <= scale);
}

/// Bytes consumed in order, zeros once the input runs out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    fn pick<T: Copy>(&mut self, options: &[T]) -> T {
        options[self.u8() as usize % options.len()]
    }
    fn unit(&mut self) -> f64 {
        f64::from(u16::from_le_bytes([self.u8(), self.u8()])) / 65535.0
    }
}

/// The planner inputs decoded from fuzz bytes.
#[derive(Debug)]
pub struct PlannerCase {
    /// The grid (at most 64 x 64 cells).
    pub map: GridMap,
    /// Start (world mm; may be anywhere, including outside the map).
    pub start: Vec2,
    /// Goal (world mm).
    pub goal: Vec2,
    /// Planner parameters (small `max_iterations`).
    pub params: PlannerParams,
}

/// Decodes bytes into a small grid, start, goal and planner parameters.
pub fn planner_case(data: &[u8]) -> PlannerCase {
    let mut b = Bytes(data);
    let w = 2 + b.u8() as usize % 63;
    let h = 2 + b.u8() as usize % 63;
    let res = b.pick(&[1.0, 2.0, 0.5, 5.0, 0.25, 10.0]);
    let algorithm = b.pick(&Algorithm::ALL);
    let flags = b.u8();
    let turn_constraint = if flags & 1 == 0 {
        TurnConstraint::Angle
    } else {
        TurnConstraint::Curvature
    };
    let radius = res * b.pick(&[0.0, 0.5, 1.0, 2.0, 3.5, 0.0, 1e-9]);
    let step = res * b.pick(&[3.0, 1.0, 2.0, 5.0, 10.0, 25.0, 0.3]);
    let max_turn = b.pick(&[
        2.0 * std::f64::consts::FRAC_PI_3,
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::PI,
        0.3,
    ]);
    let min_turn_radius = res * b.pick(&[1.0, 0.25, 3.0, 8.0]);
    let start_heading = (flags & 2 != 0).then(|| b.unit() * std::f64::consts::TAU - 3.2);
    let optimize = [None, Some(true), Some(false)][(flags >> 2) as usize % 3];
    let max_iterations = 20 + b.u8() as usize * 2;
    let refine_iterations = b.pick(&[0, 0, 10, 40]);
    let rewire_gamma = (flags & 16 != 0).then_some(res * 20.0);
    let goal_bias = b.pick(&[0.05, 0.0, 0.5, 1.0]);
    let uniform_mix = b.pick(&[0.1, 0.0, 1.0, 0.5]);
    let bias_sigma = b.pick(&[None, Some(res), Some(1e-6), Some(1e6)]);
    let goal_tolerance = b.pick(&[None, Some(res * 0.5), Some(res * 40.0)]);
    let seed = u64::from(b.u8()) | (u64::from(b.u8()) << 8);
    let (wmm, hmm) = (w as f64 * res, h as f64 * res);
    // Points mostly inside, sometimes just outside the map; sometimes on cell corners.
    let point = |b: &mut Bytes| {
        let (x, y) = (b.unit() * 1.1 - 0.05, b.unit() * 1.1 - 0.05);
        let p = v2(x * wmm, y * hmm);
        if b.u8() & 3 == 0 {
            p.map(|c| (c / res).round() * res)
        } else {
            p
        }
    };
    let start = point(&mut b);
    let goal = point(&mut b);
    let mut occupied = Vec::with_capacity(w * h);
    let mut byte = 0u8;
    for i in 0..w * h {
        if i % 8 == 0 {
            byte = b.u8();
        }
        occupied.push(byte >> (i % 8) & 1 == 1);
    }
    let map = GridMap::new(w, h, res, [0.0, 0.0], occupied).expect("valid fuzz grid");
    let params = PlannerParams {
        algorithm,
        seed,
        step,
        radius,
        max_iterations,
        goal_tolerance,
        rewire_gamma,
        goal_bias,
        bias_sigma,
        uniform_mix,
        adaptive_mix: flags & 32 != 0,
        max_turn,
        turn_constraint,
        min_turn_radius,
        start_heading,
        optimize,
        refine_iterations,
        record_tree: flags & 64 != 0,
        ..PlannerParams::default()
    };
    PlannerCase {
        map,
        start,
        goal,
        params,
    }
}

/// Closed capsule of radius `r` around `ab` against the closed rectangle `[lo, hi]`.
fn capsule_hits_rect(a: Vec2, b: Vec2, r: f64, lo: Vec2, hi: Vec2) -> bool {
    let inside = |p: Vec2| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
    if inside(a) || inside(b) {
        return true;
    }
    let seg_dist2 = |p: Vec2, s0: Vec2, s1: Vec2| {
        let v = s1 - s0;
        let l2 = v.norm_squared();
        let t = if l2 > 0.0 {
            ((p - s0).dot(&v) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (s0 + v * t - p).norm_squared()
    };
    let orient = |p: Vec2, q: Vec2, s: Vec2| (q.x - p.x) * (s.y - p.y) - (q.y - p.y) * (s.x - p.x);
    let corners = [lo, v2(hi.x, lo.y), hi, v2(lo.x, hi.y)];
    (0..4).any(|i| {
        let (c, d) = (corners[i], corners[(i + 1) % 4]);
        let crossing =
            orient(a, b, c) * orient(a, b, d) < 0.0 && orient(c, d, a) * orient(c, d, b) < 0.0;
        crossing
            || seg_dist2(a, c, d)
                .min(seg_dist2(b, c, d))
                .min(seg_dist2(c, a, b))
                .min(seg_dist2(d, a, b))
                <= r * r
    })
}

/// Brute force over every cell: the capsule stays in the map and misses every obstacle.
/// `slack` (mm) shrinks the capsule to forgive rounding at exact contact.
fn brute_clear(map: &GridMap, a: Vec2, b: Vec2, r: f64, slack: f64) -> bool {
    let (lo, hi) = map.bounds();
    let rr = (r - slack).max(0.0);
    for p in [a, b] {
        if p.x - rr < lo.x - slack
            || p.x + rr > hi.x + slack
            || p.y - rr < lo.y - slack
            || p.y + rr > hi.y + slack
        {
            return false;
        }
    }
    for row in 0..map.height() {
        for col in 0..map.width() {
            if map.is_occupied(col, row) {
                let (clo, chi) = map.cell_rect(col, row);
                let s = v2(slack, slack);
                if capsule_hits_rect(a, b, rr, clo + s, chi - s) {
                    return false;
                }
            }
        }
    }
    true
}

/// Unsigned turn between directions `u` and `v` by the law of cosines.
fn turn(u: Vec2, v: Vec2) -> f64 {
    (u.dot(&v) / (u.norm() * v.norm())).clamp(-1.0, 1.0).acos()
}

/// Independent turn check of a continuum-RRT* path: every corner (and the start heading,
/// if any) within `max_turn`, or, for `curvature`, every segment holding the fillet
/// tangents `R·tan(α/2)` of both its corners.
fn turns_ok(path: &[Vec2], p: &PlannerParams) -> bool {
    let n = path.len();
    let heading = p.start_heading.map(|h| v2(h.cos(), h.sin()));
    // angle[i]: turn at node i (0 at the goal; at the start only with a heading).
    let mut angle = vec![0.0; n];
    if let Some(d) = heading {
        angle[0] = turn(d, path[1] - path[0]);
    }
    for i in 1..n - 1 {
        angle[i] = turn(path[i] - path[i - 1], path[i + 1] - path[i]);
    }
    let tol = 1e-7;
    match p.turn_constraint {
        TurnConstraint::Angle => angle.iter().all(|&a| a <= p.max_turn + tol),
        TurnConstraint::Curvature => {
            if angle.iter().any(|&a| a >= std::f64::consts::PI - 1e-6) {
                return false;
            }
            let tan: Vec<f64> = angle
                .iter()
                .map(|&a| p.min_turn_radius * (a / 2.0).tan())
                .collect();
            (0..n - 1).all(|i| {
                let len = (path[i + 1] - path[i]).norm();
                tan[i] + tan[i + 1] <= len * (1.0 + tol) + tol
            })
        }
    }
}

fn length(path: &[Vec2]) -> f64 {
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// `planner`: `crrt_core::planner::plan` on a fuzzed small grid, start, goal and
/// parameters. An error must be an input error; a failure must have used every
/// iteration; a success must start and end exactly at start and goal, keep every
/// segment (raw and optimised) clear by a brute-force check over all cells, never be
/// longer than the raw path, and (continuum-RRT*) pass the turn test.
pub fn planner(data: &[u8]) {
    let case = planner_case(data);
    check_plan(&case);
}

/// The checks of [`planner`] on one decoded case.
pub fn check_plan(case: &PlannerCase) {
    let PlannerCase {
        map,
        start,
        goal,
        params,
    } = case;
    let (start, goal) = (*start, *goal);
    let res = match plan(map, start, goal, params) {
        Ok(r) => r,
        Err(e) => {
            assert!(
                e.is_input_error(),
                "planner error is not an input error: {e}"
            );
            return;
        }
    };
    let s = &res.stats;
    if !res.success {
        assert!(res.reason.is_some());
        assert!(res.path.is_empty() && res.raw_path.is_empty());
        assert_eq!(s.iterations, params.max_iterations, "gave up early");
        return;
    }
    assert!(s.iterations <= params.max_iterations + params.refine_iterations);
    for (what, path) in [("raw", &res.raw_path), ("optimised", &res.path)] {
        assert!(path.len() >= 2, "{what} path has {} points", path.len());
        assert_eq!(path[0], start, "{what} path does not start at the start");
        assert_eq!(
            path[path.len() - 1],
            goal,
            "{what} path does not end at the goal"
        );
        let slack = 1e-7 * (1.0 + map.resolution());
        for (i, w) in path.windows(2).enumerate() {
            assert!(
                brute_clear(map, w[0], w[1], params.radius, slack),
                "{what} segment {i} {:?} -> {:?} collides (radius {})",
                w[0],
                w[1],
                params.radius
            );
        }
        if params.algorithm == Algorithm::ContinuumRrtStar {
            assert!(
                turns_ok(path, params),
                "{what} path breaks the turn test: {path:?}"
            );
        }
    }
    assert_eq!(s.path_nodes, res.path.len());
    let (l, raw) = (length(&res.path), length(&res.raw_path));
    assert!((s.path_length_mm - l).abs() <= 1e-9 * (1.0 + l));
    assert!(
        l <= raw * (1.0 + 1e-12) + 1e-9,
        "optimised {l} longer than raw {raw}"
    );
}
