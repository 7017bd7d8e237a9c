//! Independent oracles for the integration tests, written apart from crrt-core's own
//! code paths: brute-force collision over every occupied cell, turn and fillet checks.

use std::path::{Path, PathBuf};

use crrt_core::geom::{Vec2, v2};
use crrt_core::map::GridMap;

/// A map of 1 mm cells, `w` × `h`, origin (0, 0), with rectangular obstacles
/// `[x0, x1) × [y0, y1)` (mm).
pub fn rect_map(w: usize, h: usize, rects: &[[usize; 4]]) -> GridMap {
    let mut cells = vec![false; w * h];
    for &[x0, x1, y0, y1] in rects {
        for y in y0..y1 {
            for x in x0..x1 {
                cells[(h - 1 - y) * w + x] = true;
            }
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], cells).unwrap()
}

/// Squared distance between segments `ab` and `cd` (brute force over the four
/// endpoint-to-segment distances, plus a proper-crossing test).
pub fn seg_seg_dist2(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> f64 {
    let orient = |p: Vec2, q: Vec2, r: Vec2| (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return 0.0;
    }
    let ps = |p: Vec2, s0: Vec2, s1: Vec2| {
        let v = s1 - s0;
        let l2 = v.norm_squared();
        let t = if l2 > 0.0 {
            ((p - s0).dot(&v) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (s0 + v * t - p).norm_squared()
    };
    ps(a, c, d)
        .min(ps(b, c, d))
        .min(ps(c, a, b))
        .min(ps(d, a, b))
}

/// Whether the closed capsule of radius `r` around segment `ab` touches the closed
/// rectangle `[lo, hi]`: inside test of the endpoints plus distance to the four edges.
pub fn capsule_hits_rect(a: Vec2, b: Vec2, r: f64, lo: Vec2, hi: Vec2) -> bool {
    let inside = |p: Vec2| p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y;
    if inside(a) || inside(b) {
        return true;
    }
    let corners = [lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)];
    (0..4).any(|i| seg_seg_dist2(a, b, corners[i], corners[(i + 1) % 4]) <= r * r)
}

/// Brute force: the capsule stays inside the map and misses every occupied cell.
pub fn capsule_clear(map: &GridMap, a: Vec2, b: Vec2, r: f64) -> bool {
    let (lo, hi) = map.bounds();
    for p in [a, b] {
        if p.x - r < lo.x || p.x + r > hi.x || p.y - r < lo.y || p.y + r > hi.y {
            return false;
        }
    }
    for row in 0..map.height() {
        for col in 0..map.width() {
            if map.is_occupied(col, row) {
                let (clo, chi) = map.cell_rect(col, row);
                if capsule_hits_rect(a, b, r, clo, chi) {
                    return false;
                }
            }
        }
    }
    true
}

/// Brute force over a path's segments, skipping cells far from the path for speed.
pub fn path_clear(map: &GridMap, path: &[Vec2], r: f64) -> bool {
    path.windows(2)
        .all(|w| capsule_clear_local(map, w[0], w[1], r))
}

/// [`capsule_clear`] restricted to cells in the capsule's bounding box (same answer).
pub fn capsule_clear_local(map: &GridMap, a: Vec2, b: Vec2, r: f64) -> bool {
    let (lo, hi) = map.bounds();
    for p in [a, b] {
        if p.x - r < lo.x || p.x + r > hi.x || p.y - r < lo.y || p.y + r > hi.y {
            return false;
        }
    }
    let res = map.resolution();
    let c0 = (((a.x.min(b.x) - r - lo.x) / res).floor() - 1.0).max(0.0) as usize;
    let c1 = ((((a.x.max(b.x) + r - lo.x) / res).ceil() + 1.0) as usize).min(map.width());
    let y0 = (((a.y.min(b.y) - r - lo.y) / res).floor() - 1.0).max(0.0) as usize;
    let y1 = ((((a.y.max(b.y) + r - lo.y) / res).ceil() + 1.0) as usize).min(map.height());
    for yb in y0..y1 {
        let row = map.height() - 1 - yb;
        for col in c0..c1 {
            if map.is_occupied(col, row) {
                let (clo, chi) = map.cell_rect(col, row);
                if capsule_hits_rect(a, b, r, clo, chi) {
                    return false;
                }
            }
        }
    }
    true
}

/// The first capsule of `t`'s stored bodies that does not clear the cells and the border
/// with radius `r`, as (step's `s`, capsule index): the body on the feeder line is left
/// out, capsules whose far end targets a point before the trajectory's start (body arc
/// position `s − ℓ + d_k < 0`) entirely, one straddling the start from the start on (the
/// point at the start's fraction of its span; the feeder line before it is the
/// insertion channel). None if every checked capsule clears.
pub fn first_touching_capsule(
    map: &GridMap,
    t: &crrt_core::track::TrackResult,
    r: f64,
) -> Option<(f64, usize)> {
    let layout = t.robot.body_layout().unwrap();
    let d = layout.d();
    let length = t.robot.length();
    for step in &t.steps {
        let body: Vec<Vec2> = step
            .body
            .as_ref()
            .expect("body points")
            .iter()
            .map(|p| v2(p[0], p[1]))
            .collect();
        for k in 0..body.len() - 1 {
            let (s0, s1) = (step.s - length + d[k], step.s - length + d[k + 1]);
            if s1 < -1e-9 {
                continue;
            }
            let (a, b) = (body[k], body[k + 1]);
            let a = if s0 < -1e-9 {
                a + (b - a) * (-s0 / (s1 - s0)).min(1.0)
            } else {
                a
            };
            if !capsule_clear_local(map, a, b, r) {
                return Some((step.s, k));
            }
        }
    }
    None
}

/// Unsigned turn (rad) at each interior vertex, by the law of cosines (not atan2).
pub fn turns(path: &[Vec2]) -> Vec<f64> {
    path.windows(3)
        .map(|w| {
            let (u, v) = (w[1] - w[0], w[2] - w[1]);
            (u.dot(&v) / (u.norm() * v.norm())).clamp(-1.0, 1.0).acos()
        })
        .collect()
}

/// Fillet check: every segment holds R·tan(α/2) of both its corners.
pub fn fillets_fit(path: &[Vec2], r_min: f64) -> bool {
    let t = turns(path);
    let tan = |i: usize| -> f64 {
        if i == 0 || i + 1 >= path.len() {
            0.0
        } else {
            r_min * (t[i - 1] / 2.0).tan()
        }
    };
    (0..path.len() - 1)
        .all(|i| tan(i) + tan(i + 1) <= (path[i + 1] - path[i]).norm() * (1.0 + 1e-9))
}

/// Fillet-arc check by brute force: at every corner, the circular arc of radius `r_min`
/// tangent to both segments at `r_min·tan(α/2)` from the corner, walked in chords of at
/// most 2 mm of arc (sagitta below 0.004 mm for r_min ≥ 140 mm), keeps radius `r` clear
/// of every cell ([`capsule_clear_local`]) and of the border.
pub fn fillet_arcs_clear(map: &GridMap, path: &[Vec2], r_min: f64, r: f64) -> bool {
    path.windows(3).all(|w| {
        let (u, v) = ((w[1] - w[0]).normalize(), (w[2] - w[1]).normalize());
        let alpha = u.dot(&v).clamp(-1.0, 1.0).acos();
        if alpha < 1e-9 {
            return true;
        }
        let t = r_min * (alpha / 2.0).tan();
        let (t1, t2) = (w[1] - u * t, w[1] + v * t);
        // The centre is r_min from both tangent points, on the inner side.
        let left = u.x * v.y - u.y * v.x > 0.0;
        let normal = if left { v2(-u.y, u.x) } else { v2(u.y, -u.x) };
        let centre = t1 + normal * r_min;
        assert!(((t2 - centre).norm() - r_min).abs() < 1e-6 * r_min);
        let n = ((alpha * r_min / 2.0).ceil() as usize).max(1);
        let (a0, sign) = (
            (t1 - centre).y.atan2((t1 - centre).x),
            if left { 1.0 } else { -1.0 },
        );
        let at = |i: usize| {
            let a = a0 + sign * alpha * i as f64 / n as f64;
            centre + v2(a.cos(), a.sin()) * r_min
        };
        (0..n).all(|i| capsule_clear_local(map, at(i), at(i + 1), r))
    })
}

/// A map from an ASCII picture: `#` obstacle, anything else free; row 0 is the top.
pub fn ascii_map(rows: &[&str], resolution: f64) -> GridMap {
    let h = rows.len();
    let w = rows[0].len();
    let occ = rows
        .iter()
        .flat_map(|r| r.bytes().map(|c| c == b'#'))
        .collect();
    GridMap::new(w, h, resolution, [0.0, 0.0], occ).expect("valid ascii map")
}

/// Runs the `crrt` CLI in-process; returns (exit code, stdout, stderr).
pub fn cli(args: &[&str]) -> (i32, String, String) {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let mut full = vec!["crrt"];
    full.extend_from_slice(args);
    let code = crrt_cli::run_cli(full, &mut out, &mut err);
    (
        code,
        String::from_utf8_lossy(&out).into_owned(),
        String::from_utf8_lossy(&err).into_owned(),
    )
}

/// Path of a shipped example map.
pub fn shipped_map(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name)
}

/// Asserts a bad-input outcome: exit code 2, one line on stderr containing `needle`,
/// and no file at `out`.
pub fn assert_bad_input(args: &[&str], needle: &str, out: &Path) {
    let (code, _, err) = cli(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(
        err.contains(needle),
        "{args:?}: message `{}` lacks `{needle}`",
        err.trim()
    );
    assert!(!err.contains("panicked"), "{args:?}: panic: {err}");
    assert!(!out.exists(), "{args:?}: wrote an output file");
}

/// Cells (row-major, row 0 on top) whose centre keeps more than `r` from every occupied
/// cell and from the map border: brute force, stamping a disc around every occupied cell
/// that touches free space (the nearest obstacle point of a free point lies on one).
pub fn free_cells(map: &GridMap, r: f64) -> Vec<bool> {
    let (w, h, res) = (map.width(), map.height(), map.resolution());
    let (lo, hi) = map.bounds();
    let centre = |col: usize, row: usize| {
        let (min, max) = map.cell_rect(col, row);
        (min + max) * 0.5
    };
    let mut free: Vec<bool> = (0..w * h)
        .map(|i| {
            let c = centre(i % w, i / w);
            !map.is_occupied(i % w, i / w)
                && c.x - lo.x > r
                && hi.x - c.x > r
                && c.y - lo.y > r
                && hi.y - c.y > r
        })
        .collect();
    let k = (r / res).ceil() as i64 + 1;
    for row in 0..h {
        for col in 0..w {
            if !map.is_occupied(col, row) {
                continue;
            }
            let touches_free = [(0i64, 1i64), (0, -1), (1, 0), (-1, 0)]
                .iter()
                .any(|&(dc, dr)| {
                    let (cc, rr) = (col as i64 + dc, row as i64 + dr);
                    cc >= 0
                        && rr >= 0
                        && cc < w as i64
                        && rr < h as i64
                        && !map.is_occupied(cc as usize, rr as usize)
                });
            if !touches_free {
                continue;
            }
            let (omin, omax) = map.cell_rect(col, row);
            for dr in -k..=k {
                for dc in -k..=k {
                    let (rr, cc) = (row as i64 + dr, col as i64 + dc);
                    if rr < 0 || cc < 0 || rr >= h as i64 || cc >= w as i64 {
                        continue;
                    }
                    let c = centre(cc as usize, rr as usize);
                    let q = v2(c.x.clamp(omin.x, omax.x), c.y.clamp(omin.y, omax.y));
                    if (q - c).norm() <= r {
                        free[rr as usize * w + cc as usize] = false;
                    }
                }
            }
        }
    }
    free
}

/// An independent lattice oracle for curvature-bounded paths (not the core's lattice):
/// breadth-first search over (10 mm, 5°) bins of states moved along true circular arcs
/// of radius `1.02·r_min` (left, right) or straight, 16 mm per motion, sampled every
/// 0.5 mm against [`free_cells`] for `r + 3` mm (so a path it finds keeps more than
/// `r + 3 − res·√2/2` from obstacles: room for the planner's own margins). Succeeds
/// when a state comes within 12 mm of `goal` and the straight line there keeps `r`
/// clear ([`capsule_clear_local`]). The start may leave at any heading.
pub fn lattice_oracle(map: &GridMap, start: Vec2, goal: Vec2, r_min: f64, r: f64) -> bool {
    let free = free_cells(map, r + 3.0);
    let (w, res) = (map.width(), map.resolution());
    let clear = |p: Vec2| map.cell_of(p).is_some_and(|(c, row)| free[row * w + c]);
    let (lo, hi) = map.bounds();
    let (nx, ny, nh) = (
        ((hi.x - lo.x) / 10.0).ceil() as usize,
        ((hi.y - lo.y) / 10.0).ceil() as usize,
        72usize,
    );
    let bin = |p: Vec2, th: f64| {
        let k = ((th.rem_euclid(std::f64::consts::TAU)) / std::f64::consts::TAU * nh as f64).round()
            as usize
            % nh;
        let (ix, iy) = (
            ((p.x - lo.x) / 10.0) as usize,
            ((p.y - lo.y) / 10.0) as usize,
        );
        (iy.min(ny - 1) * nx + ix.min(nx - 1)) * nh + k
    };
    let rad = 1.02 * r_min;
    let len = 16.0;
    let step = 0.5f64.min(res);
    let mut seen = vec![false; nx * ny * nh];
    let mut queue = std::collections::VecDeque::new();
    for k in 0..nh {
        let th = k as f64 * std::f64::consts::TAU / nh as f64;
        seen[bin(start, th)] = true;
        queue.push_back((start, th));
    }
    while let Some((p, th)) = queue.pop_front() {
        if (goal - p).norm() <= 12.0 && capsule_clear_local(map, p, goal, r) {
            return true;
        }
        for turn in [0.0, 1.0, -1.0] {
            let at = |s: f64| -> (Vec2, f64) {
                if turn == 0.0 {
                    (p + v2(th.cos(), th.sin()) * s, th)
                } else {
                    let centre = p + v2(-th.sin(), th.cos()) * (turn * rad);
                    let th2 = th + turn * s / rad;
                    (centre + v2(th2.sin(), -th2.cos()) * (turn * rad), th2)
                }
            };
            let n = (len / step).ceil() as usize;
            if !(1..=n).all(|i| clear(at(len * i as f64 / n as f64).0)) {
                continue;
            }
            let (q, th2) = at(len);
            let b = bin(q, th2);
            if !seen[b] {
                seen[b] = true;
                queue.push_back((q, th2));
            }
        }
    }
    false
}

/// What [`hybrid_astar_oracle`] found: the length of the shortest path on its lattice
/// (straight motions and arcs of radius exactly `r_min`, so the path's curvature never
/// exceeds 1/`r_min` except for the last, straight leg into the goal, which may bend
/// away from the lattice heading by at most one heading bin) and the lattice's states
/// along it.
#[derive(Debug, Clone)]
pub struct OraclePath {
    /// Curve length (mm).
    pub length: f64,
    /// The states' positions, start to goal.
    pub points: Vec<Vec2>,
}

/// An independent hybrid A* for curvature-bounded paths, written apart from
/// crrt-core's lattice: (x, y, heading) bins of `cell` mm × 360°/`headings`, one state
/// kept per bin (the cheapest to arrive), motions along true arcs of radius `r_min`
/// (left, right) or straight, each `max(1.5·√2·cell, r_min·2π/headings)` long, sampled
/// every 0.5 mm against [`free_cells`] for `r + 1` mm (a sample's cell centre keeps more
/// than `r + 1`, so the sample itself keeps more than `r + 1 − res·√2/2 ≥ r` on 1 mm
/// maps). A state within 20 mm of `goal` whose straight line there keeps `r` clear
/// ([`capsule_clear_local`]) and bends from the state's heading by at most one bin
/// joins the goal; A* with the Euclidean heuristic returns the shortest such path. The
/// start may leave at any heading bin.
pub fn hybrid_astar_oracle(
    map: &GridMap,
    start: Vec2,
    goal: Vec2,
    r_min: f64,
    r: f64,
    cell: f64,
    headings: usize,
) -> Option<OraclePath> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    use std::f64::consts::TAU;
    let free = free_cells(map, r + 1.0);
    let w = map.width();
    let clear = |p: Vec2| map.cell_of(p).is_some_and(|(c, row)| free[row * w + c]);
    let (lo, hi) = map.bounds();
    let nx = ((hi.x - lo.x) / cell).ceil() as usize;
    let ny = ((hi.y - lo.y) / cell).ceil() as usize;
    let dth = TAU / headings as f64;
    let bin = |p: Vec2, th: f64| -> usize {
        let k = (th.rem_euclid(TAU) / dth).round() as usize % headings;
        let ix = (((p.x - lo.x) / cell) as usize).min(nx - 1);
        let iy = (((p.y - lo.y) / cell) as usize).min(ny - 1);
        (iy * nx + ix) * headings + k
    };
    let len = (1.5 * std::f64::consts::SQRT_2 * cell).max(r_min * dth);
    let samples = (len / 0.5).ceil() as usize;
    // Nodes: position, heading, cost, parent; u32::MAX marks the goal node's parent slot.
    let mut nodes: Vec<(Vec2, f64, f64, u32)> = Vec::new();
    let mut best = vec![f32::INFINITY; nx * ny * headings];
    let mut closed = vec![false; nx * ny * headings];
    let mut heap: BinaryHeap<Reverse<(u64, u32, bool)>> = BinaryHeap::new();
    let h = |p: Vec2| (goal - p).norm();
    for k in 0..headings {
        let th = k as f64 * dth;
        nodes.push((start, th, 0.0, u32::MAX));
        heap.push(Reverse((
            h(start).to_bits(),
            (nodes.len() - 1) as u32,
            false,
        )));
    }
    let trace = |nodes: &[(Vec2, f64, f64, u32)], mut id: u32| {
        let mut pts = vec![goal];
        while id != u32::MAX {
            pts.push(nodes[id as usize].0);
            id = nodes[id as usize].3;
        }
        pts.reverse();
        pts
    };
    while let Some(Reverse((f, id, at_goal))) = heap.pop() {
        let (p, th, g, _) = nodes[id as usize];
        if at_goal {
            return Some(OraclePath {
                length: f64::from_bits(f),
                points: trace(&nodes, id),
            });
        }
        let b = bin(p, th);
        if closed[b] {
            continue;
        }
        closed[b] = true;
        let d = goal - p;
        let dn = d.norm();
        if dn <= 20.0 {
            let bend = (d.y.atan2(d.x) - th + TAU / 2.0).rem_euclid(TAU) - TAU / 2.0;
            if bend.abs() <= dth && capsule_clear_local(map, p, goal, r) {
                heap.push(Reverse(((g + dn).to_bits(), id, true)));
            }
        }
        for turn in [0.0, 1.0, -1.0] {
            let at = |s: f64| -> (Vec2, f64) {
                if turn == 0.0 {
                    (p + v2(th.cos(), th.sin()) * s, th)
                } else {
                    let centre = p + v2(-th.sin(), th.cos()) * (turn * r_min);
                    let th2 = th + turn * s / r_min;
                    (centre + v2(th2.sin(), -th2.cos()) * (turn * r_min), th2)
                }
            };
            if !(1..=samples).all(|i| clear(at(len * i as f64 / samples as f64).0)) {
                continue;
            }
            let (q, th2) = at(len);
            let b2 = bin(q, th2);
            let g2 = g + len;
            if closed[b2] || g2 as f32 >= best[b2] {
                continue;
            }
            best[b2] = g2 as f32;
            nodes.push((q, th2, g2, id));
            heap.push(Reverse((
                (g2 + h(q)).to_bits(),
                (nodes.len() - 1) as u32,
                false,
            )));
        }
    }
    None
}
