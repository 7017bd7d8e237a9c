//! Tests of the adaptive `m` search: the same answers as a plain reference search
//! (whole rebuilds, every span re-tested), with work that grows linearly in the path.

use super::adaptive::{Work, search_counted};
use super::bspline::{BSpline, power_span_local};
use super::check::span_free;
use super::control::{ControlPolygon, m_candidates};
use crate::collision::CollisionChecker;
use crate::geom::{Vec2, v2};
use crate::map::GridMap;
use crate::rng::Rng64;

/// What a search decided: `m` per corner, clear or not, the failing corner.
type Decision = (Vec<f64>, bool, Option<usize>, Vec<Vec2>);

/// The search as the module docs state it, without caching: every corner test
/// rebuilds the whole polygon and every verification re-tests every span.
fn reference(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    step: f64,
    degree: usize,
    cands: &[f64],
) -> Decision {
    let n = path.len();
    let corners = n.saturating_sub(2);
    let last = cands.len() - 1;
    let build = |idx: &[usize]| {
        let m: Vec<f64> = idx.iter().map(|&i| cands[i]).collect();
        ControlPolygon::build(path, &m, degree)
    };
    let knots = BSpline::clamped_uniform(build(&vec![0; corners]).points, degree)
        .knots()
        .to_vec();
    let free = |poly: &ControlPolygon, j: usize| {
        let win = &poly.points[j..=j + degree];
        let sp = power_span_local(degree, win, &knots[j..=j + 2 * degree + 1]);
        span_free(checker, &sp, radius, step)
    };
    let corner_ok = |idx: &[usize], k: usize| {
        let poly = build(idx);
        let c = poly.node_index[k];
        let spans = poly.points.len() - degree;
        (c.saturating_sub(degree)..=c.min(spans - 1)).all(|j| free(&poly, j))
    };
    let raise = |idx: &mut Vec<usize>, k: usize| {
        let (mut lo, mut hi) = (idx[k - 1], last);
        idx[k - 1] = hi;
        if !corner_ok(idx, k) {
            return;
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            idx[k - 1] = mid;
            if corner_ok(idx, k) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        idx[k - 1] = hi;
    };
    let mut idx = vec![0; corners];
    for k in 1..=corners {
        if !corner_ok(&idx, k) {
            raise(&mut idx, k);
        }
    }
    loop {
        let poly = build(&idx);
        let spans = poly.points.len() - degree;
        let bad: Vec<usize> = (0..spans).filter(|&j| !free(&poly, j)).collect();
        let m = idx.iter().map(|&i| cands[i]).collect();
        if bad.is_empty() {
            return (m, true, None, poly.points);
        }
        let mut owners: Vec<usize> = bad
            .iter()
            .flat_map(|&j| poly.corners_in(j, j + degree, n).collect::<Vec<_>>())
            .collect();
        owners.sort_unstable();
        owners.dedup();
        let mut progress = false;
        for &k in &owners {
            if idx[k - 1] < last {
                raise(&mut idx, k);
                progress = true;
            } else {
                for nb in [k - 1, k + 1] {
                    if nb >= 1 && nb <= corners && idx[nb - 1] < last {
                        idx[nb - 1] = last;
                        progress = true;
                    }
                }
            }
        }
        if !progress {
            return (m, false, owners.first().copied(), poly.points);
        }
    }
}

fn fast(
    path: &[Vec2],
    checker: &CollisionChecker,
    radius: f64,
    degree: usize,
    cands: &[f64],
) -> (Decision, Work) {
    let (out, work) = search_counted(path, checker, radius, 1.0, degree, cands);
    ((out.m, out.free, out.failing, out.polygon.points), work)
}

/// A zig-zag of `corners` corners 300 mm apart between y = 60 and y = 340 (turns of
/// 86°), with one obstacle cell 35 mm inside each corner on its bisector: the segments
/// stay 25 mm clear, but the spline at m = 2 passes 12 mm from it (so every corner
/// needs m > 2, but for the two next to the clamped ends).
fn comb(corners: usize) -> (CollisionChecker, Vec<Vec2>) {
    let res = 4.0;
    let width = 300.0 * (corners + 1) as f64 + 100.0;
    let (w, h) = ((width / res) as usize, (400.0 / res) as usize);
    let mut occ = vec![false; w * h];
    let path: Vec<Vec2> = (0..corners + 2)
        .map(|i| {
            v2(
                50.0 + 300.0 * i as f64,
                if i % 2 == 0 { 60.0 } else { 340.0 },
            )
        })
        .collect();
    for k in 1..=corners {
        let (a, b, c) = (path[k - 1], path[k], path[k + 1]);
        let bis = ((a - b).normalize() + (c - b).normalize()).normalize();
        let q = b + bis * 35.0;
        let (col, from_bottom) = ((q.x / res) as usize, (q.y / res) as usize);
        occ[(h - 1 - from_bottom) * w + col] = true;
    }
    let map = GridMap::new(w, h, res, [0.0, 0.0], occ).unwrap();
    (CollisionChecker::new(&map), path)
}

#[test]
fn comb_corners_all_need_raising_and_match_the_reference() {
    let (checker, path) = comb(12);
    let cands = m_candidates(2.0, 64.0);
    let (got, _) = fast(&path, &checker, 15.0, 3, &cands);
    assert!(got.1, "the comb clears");
    // (The two end corners have room: the clamped ends round them differently.)
    assert!(got.0[1..11].iter().all(|&m| m > 2.0), "m = {:?}", got.0);
    assert_eq!(got, reference(&path, &checker, 15.0, 1.0, 3, &cands));
}

#[test]
fn work_grows_linearly_with_the_path() {
    let cands = m_candidates(2.0, 64.0);
    let work = |corners: usize| {
        let (checker, path) = comb(corners);
        let ((m, free, _, _), work) = fast(&path, &checker, 15.0, 3, &cands);
        assert!(free && m[1..corners - 1].iter().all(|&m| m > 2.0));
        work
    };
    let (small, large) = (work(40), work(320));
    // Eight times the corners: at most about eight times the work (the reference
    // search writes ~n points per corner test, 64 times as many).
    assert!(
        large.span_tests <= 9 * small.span_tests,
        "{small:?} vs {large:?}"
    );
    assert!(
        large.points_written <= 9 * small.points_written,
        "{small:?} vs {large:?}"
    );
    // Per corner: the first build (3 points), then two points per move of a bisection
    // over 63 candidates (7 steps and the final setting).
    assert!(large.points_written <= 3 * 322 + 320 * 2 * 9, "{large:?}");
}

/// A 400×400 map with `blocks` random 8×8 mm blocks.
fn cluttered(rng: &mut Rng64, blocks: usize) -> CollisionChecker {
    let (w, h) = (400, 400);
    let mut occ = vec![false; w * h];
    for _ in 0..blocks {
        let (c0, r0) = (
            rng.range(20.0, 372.0) as usize,
            rng.range(20.0, 372.0) as usize,
        );
        for r in r0..r0 + 8 {
            for c in c0..c0 + 8 {
                occ[r * w + c] = true;
            }
        }
    }
    CollisionChecker::new(&GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap())
}

/// Random cluttered scenes, random valid paths, radii, degrees and ranges of `m`: the
/// fast search decides exactly as the reference, on scenes where corners are raised,
/// where neighbours are raised and where the search fails.
#[test]
fn same_decisions_as_the_reference() {
    let mut rng = Rng64::new(15);
    let (mut compared, mut raised, mut failed) = (0, 0, 0);
    for _ in 0..15_000 {
        if compared == 200 {
            break;
        }
        let checker = cluttered(&mut rng, 30);
        let corners = 1 + (rng.uniform() * 6.0) as usize;
        let path: Vec<Vec2> = (0..corners + 2)
            .map(|_| v2(rng.range(20.0, 380.0), rng.range(20.0, 380.0)))
            .collect();
        let radius = rng.range(2.0, 12.0);
        let degree = 2 + (rng.uniform() * 4.0) as usize;
        let m_max = [2.5, 4.0, 8.0, 64.0][(rng.uniform() * 4.0) as usize];
        // Only validated input reaches the search.
        if super::validate_path(&path, &checker, radius).is_err() {
            continue;
        }
        let cands = m_candidates(2.0, m_max);
        let (got, _) = fast(&path, &checker, radius, degree, &cands);
        assert_eq!(got, reference(&path, &checker, radius, 1.0, degree, &cands));
        compared += 1;
        raised += usize::from(got.0.iter().any(|&m| m > 2.0));
        failed += usize::from(!got.1);
    }
    assert_eq!(compared, 200);
    assert!(
        raised >= 20 && failed >= 8,
        "raised {raised}, failed {failed}"
    );
}
