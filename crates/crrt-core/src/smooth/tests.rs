//! Tests of the whole smoother on planned paths, against independent oracles.

use super::*;
use crate::geom::{polyline_length, v2};
use crate::map::{GridMap, MapGenParams, generate_map};
use crate::planner::{DEFAULT_MIN_TURN_RADIUS, PlannerParams, plan};

/// Brute force: distance from `p` to the nearest occupied cell rectangle or the map
/// border (looking at cells within `reach` only; returns `reach` if none is closer).
fn clearance_brute(map: &GridMap, p: Vec2, reach: f64) -> f64 {
    let (lo, hi) = map.bounds();
    let mut best = reach
        .min(p.x - lo.x)
        .min(hi.x - p.x)
        .min(p.y - lo.y)
        .min(hi.y - p.y);
    let res = map.resolution();
    let c0 = (((p.x - reach - lo.x) / res).floor().max(0.0)) as usize;
    let c1 = (((p.x + reach - lo.x) / res).ceil() as usize).min(map.width());
    let b0 = (((p.y - reach - lo.y) / res).floor().max(0.0)) as usize;
    let b1 = (((p.y + reach - lo.y) / res).ceil() as usize).min(map.height());
    for from_bottom in b0..b1 {
        let row = map.height() - 1 - from_bottom;
        for col in c0..c1 {
            if map.is_occupied(col, row) {
                let (mn, mx) = map.cell_rect(col, row);
                let dx = (mn.x - p.x).max(0.0).max(p.x - mx.x);
                let dy = (mn.y - p.y).max(0.0).max(p.y - mx.y);
                best = best.min((dx * dx + dy * dy).sqrt());
            }
        }
    }
    best
}

/// Checks the invariants every result must satisfy; returns the densely-checked
/// minimum clearance.
fn check_result(map: &GridMap, curve: &SmoothCurve, res: &SmoothResult) -> f64 {
    let s: Vec<f64> = res.samples.iter().map(|q| q[0]).collect();
    assert!(s.windows(2).all(|w| w[1] > w[0]), "arc length not monotone");
    assert_eq!(s[0], 0.0);
    assert_eq!(*s.last().unwrap(), res.length);
    assert_eq!(res.length, curve.length());
    let pts: Vec<Vec2> = res.samples.iter().map(|q| v2(q[1], q[2])).collect();
    let chords = polyline_length(&pts);
    assert!(chords <= res.length * (1.0 + 1e-12));
    // The sampled polyline matches the arc length within 0.5 % unless the curve bends
    // sharply between samples (random test paths with near-reversals).
    if res.peak_curvature * res.ds < 0.5 {
        assert!(
            (chords - res.length).abs() <= 0.005 * res.length,
            "sample polyline {chords} vs arc length {}",
            res.length
        );
    }
    // Arc length itself is accurate: an independent integral of |r'(u)| (composite
    // Simpson on de Boor's hodograph) agrees to 1e-6.
    if let SmoothCurve::Bspline(b) = curve {
        let d1 = b.spline().derivative();
        let (u0, u1) = b.spline().domain();
        let spans = (u1 - u0).round() as usize;
        let per = 2000;
        let h = (u1 - u0) / (spans * per) as f64;
        let f = |u: f64| d1.eval(u).norm();
        let mut total = 0.0;
        for i in 0..spans * per {
            let a = u0 + i as f64 * h;
            total += h / 6.0 * (f(a) + 4.0 * f(a + 0.5 * h) + f(a + h));
        }
        assert!(
            (total - res.length).abs() <= 1e-6 * res.length,
            "Simpson {total} vs arc length {}",
            res.length
        );
    }
    let sampled = res.samples.iter().map(|q| q[4].abs()).fold(0.0, f64::max);
    // Up to rounding (straight curves sample |κ| ~ 1e-18 of noise).
    assert!(res.max_curvature >= sampled * (1.0 - 1e-12) - 1e-12);
    assert_eq!(res.peak_curvature, res.max_curvature);
    check_exact_curvature(curve, res);
    // Independent clearance check every 0.5 mm (and at every sample).
    let reach = res.radius + 5.0;
    let mut min_clear = f64::INFINITY;
    let n = (curve.length() / 0.5).ceil() as usize;
    for k in 0..=n {
        let p = curve.eval(curve.length() * k as f64 / n as f64).pos;
        min_clear = min_clear.min(clearance_brute(map, p, reach));
    }
    for p in &pts {
        min_clear = min_clear.min(clearance_brute(map, *p, reach));
    }
    if res.collision_free {
        assert!(
            min_clear > res.radius,
            "clearance {min_clear} < radius {}",
            res.radius
        );
    }
    min_clear
}

/// `max_curvature` and `exceeds_limit` against an independent dense evaluation: for
/// splines, |κ| by de Boor on the hodographs at 400 parameters per span, the best one
/// refined by ternary search; for every curve, |κ| every 0.25 mm of arc length lies
/// inside an interval exactly where it exceeds the limit.
pub(super) fn check_exact_curvature(curve: &SmoothCurve, res: &SmoothResult) {
    let kappa_u = |b: &BSpline, u: f64| {
        let (_, d1, d2) = b.eval_derivs(u);
        curvature(d1, d2).abs()
    };
    match curve {
        SmoothCurve::Bspline(c) => {
            let b = c.spline();
            let (u0, u1) = b.domain();
            let per = 400;
            let n = (u1 - u0).round() as usize * per;
            let h = (u1 - u0) / n as f64;
            let (mut best, mut at) = (0.0, u0);
            for i in 0..=n {
                let u = u0 + i as f64 * h;
                let k = kappa_u(b, u);
                if k > best {
                    (best, at) = (k, u);
                }
            }
            assert!(
                res.max_curvature >= best * (1.0 - 1e-12) - 1e-12,
                "{} < dense {best}",
                res.max_curvature
            );
            // Ternary search near the best sample (|κ| is unimodal there).
            let (mut lo, mut hi) = ((at - h).max(u0), (at + h).min(u1));
            for _ in 0..200 {
                let (a, z) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
                if kappa_u(b, a) < kappa_u(b, z) {
                    lo = a;
                } else {
                    hi = z;
                }
            }
            let refined = kappa_u(b, 0.5 * (lo + hi)).max(best);
            assert!(
                (res.max_curvature - refined).abs() <= 1e-7 * refined + 1e-12,
                "exact {} vs refined dense {refined}",
                res.max_curvature
            );
        }
        SmoothCurve::Fillet(f) => {
            let arcs = f
                .pieces()
                .iter()
                .any(|p| matches!(p, FilletPiece::Arc { .. }));
            let expect = if arcs { 1.0 / f.radius() } else { 0.0 };
            assert_eq!(res.max_curvature, expect);
        }
    }
    let limit = res.curvature_limit * (1.0 + 1e-9);
    let iv = &res.exceeds_limit;
    assert!(
        iv.windows(2).all(|w| w[0][1] < w[1][0]),
        "intervals overlap: {iv:?}"
    );
    assert!(
        iv.iter()
            .all(|i| 0.0 <= i[0] && i[0] <= i[1] && i[1] <= res.length)
    );
    let n = (curve.length() / 0.25).ceil() as usize;
    for k in 0..=n {
        let s = curve.length() * k as f64 / n as f64;
        let over = curve.eval(s).curvature.abs() > limit;
        let inside = iv.iter().any(|i| i[0] <= s && s <= i[1]);
        let near = iv
            .iter()
            .any(|i| (s - i[0]).abs() < 1e-6 || (s - i[1]).abs() < 1e-6);
        assert!(
            over == inside || near,
            "s = {s}: over {over}, intervals {iv:?}"
        );
    }
    assert_eq!(iv.is_empty(), res.max_curvature <= limit);
}

/// A seeded 400×400 map and its optimised continuum-RRT* path.
fn planned(seed: u64, planner: &PlannerParams) -> Option<(GridMap, Vec<Vec2>)> {
    let g = generate_map(&MapGenParams {
        width: 400,
        height: 400,
        seed,
        ..MapGenParams::default()
    })
    .ok()?;
    let map = g.map;
    let (start, goal) = (map.start?, map.goal?);
    let res = plan(
        &map,
        start,
        goal,
        &PlannerParams {
            seed,
            ..planner.clone()
        },
    )
    .ok()?;
    res.success.then_some((map, res.path))
}

#[test]
fn planned_paths_smooth_clear_with_consistent_samples() {
    let mut smoothed = 0;
    for seed in 0..8 {
        let Some((map, path)) = planned(seed, &PlannerParams::default()) else {
            continue;
        };
        let checker = CollisionChecker::new(&map);
        let adaptive = smooth_path(&path, &checker, &SmoothParams::default());
        let fixed = smooth_path(
            &path,
            &checker,
            &SmoothParams {
                m: Some(17.0),
                require_collision_free: false,
                ..SmoothParams::default()
            },
        )
        .unwrap();
        check_result(&map, &fixed.0, &fixed.1);
        match adaptive {
            Ok((curve, res)) => {
                assert!(res.collision_free);
                assert_eq!(res.m.len(), path.len() - 2);
                assert!(res.m.iter().all(|&m| (2.0..=64.0).contains(&m)));
                check_result(&map, &curve, &res);
                smoothed += 1;
            }
            Err(e) => {
                assert!(matches!(e, CrrtError::Infeasible(_)), "{e}");
                // Never fails where the paper's fixed m = 17 is clear.
                assert!(!fixed.1.collision_free, "seed {seed}: {e}");
            }
        }
    }
    assert!(smoothed >= 5, "only {smoothed} paths smoothed");
}

fn free_map(w: usize, h: usize) -> GridMap {
    GridMap::new(w, h, 1.0, [0.0, 0.0], vec![false; w * h]).unwrap()
}

#[test]
fn adaptive_m_rounds_more_than_fixed_17_in_open_space() {
    let map = free_map(600, 400);
    let checker = CollisionChecker::new(&map);
    let path: Vec<Vec2> = (0..6)
        .map(|i| {
            v2(
                40.0 + 100.0 * i as f64,
                if i % 2 == 0 { 60.0 } else { 340.0 },
            )
        })
        .collect();
    let (ca, ra) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
    let fixed = SmoothParams {
        m: Some(17.0),
        ..SmoothParams::default()
    };
    let (cf, rf) = smooth_path(&path, &checker, &fixed).unwrap();
    assert!(ra.m.iter().all(|&m| m == 2.0));
    assert!(rf.m.iter().all(|&m| m == 17.0));
    assert!(
        ra.max_curvature < 0.5 * rf.max_curvature,
        "{} vs {}",
        ra.max_curvature,
        rf.max_curvature
    );
    check_result(&map, &ca, &ra);
    check_result(&map, &cf, &rf);
}

/// A map with a 100×100 block whose top-right corner is at (200, 200).
fn block_map() -> GridMap {
    let (w, h) = (400, 400);
    let mut occ = vec![false; w * h];
    for from_bottom in 100..200 {
        for col in 100..200 {
            occ[(h - 1 - from_bottom) * w + col] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
}

/// A 500×500 map with a 100×100 block in the middle.
fn centre_block_map() -> GridMap {
    let (w, h) = (500, 500);
    let mut occ = vec![false; w * h];
    for from_bottom in 200..300 {
        for col in 200..300 {
            occ[(h - 1 - from_bottom) * w + col] = true;
        }
    }
    GridMap::new(w, h, 1.0, [0.0, 0.0], occ).unwrap()
}

#[test]
fn tight_corner_raises_m_only_where_needed() {
    let map = block_map();
    let checker = CollisionChecker::new(&map);
    // Around the block's top-right corner with 17 mm clearance, then an open corner.
    let path = [
        v2(30.0, 217.0),
        v2(217.0, 217.0),
        v2(217.0, 30.0),
        v2(370.0, 30.0),
    ];
    let (curve, res) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
    assert!(res.m[0] >= 5.0, "tight corner got m = {}", res.m[0]);
    assert!(res.m[1] <= 3.0, "open corner got m = {}", res.m[1]);
    let clear = check_result(&map, &curve, &res);
    assert!(clear > 15.0);
    // The smallest clear value: one less at the tight corner collides.
    let below = SmoothParams {
        m: Some(res.m[0] - 1.0),
        require_collision_free: false,
        ..SmoothParams::default()
    };
    assert!(
        !smooth_path(&path, &checker, &below)
            .unwrap()
            .1
            .collision_free
    );
    // The same corner with m capped low cannot be cleared.
    let capped = SmoothParams {
        m_max: 3.0,
        ..SmoothParams::default()
    };
    let err = smooth_path(&path, &checker, &capped).unwrap_err();
    assert!(
        matches!(&err, CrrtError::Infeasible(m) if m.contains("node 1")),
        "{err}"
    );
    // Unless a colliding curve is acceptable, flagged as such.
    let lax = SmoothParams {
        require_collision_free: false,
        ..capped
    };
    let (curve, res) = smooth_path(&path, &checker, &lax).unwrap();
    assert!(!res.collision_free);
    assert!(check_result(&map, &curve, &res) < 15.0);
}

#[test]
fn fillet_follows_curvature_feasible_plans() {
    let planner = PlannerParams {
        turn_constraint: crate::planner::TurnConstraint::Curvature,
        ..PlannerParams::default()
    };
    let params = SmoothParams {
        method: SmoothMethod::Fillet,
        ..SmoothParams::default()
    };
    let mut done = 0;
    for seed in 0..6 {
        let Some((map, path)) = planned(seed, &planner) else {
            continue;
        };
        let checker = CollisionChecker::new(&map);
        let (curve, res) = match smooth_path(&path, &checker, &params) {
            Ok(x) => x,
            Err(CrrtError::Infeasible(_)) => continue,
            Err(e) => panic!("seed {seed}: {e}"),
        };
        done += 1;
        assert!(res.collision_free);
        check_result(&map, &curve, &res);
        assert!(res.arc_radii.iter().all(|&r| r >= DEFAULT_MIN_TURN_RADIUS));
        let SmoothCurve::Fillet(fc) = &curve else {
            panic!("fillet expected")
        };
        assert_fillet_joints(fc);
        assert!(res.max_curvature <= 1.0 / DEFAULT_MIN_TURN_RADIUS + 1e-15);
        assert!(res.exceeds_limit.is_empty());
    }
    assert!(done >= 3, "only {done} fillets");
}

/// Positions and headings agree at every joint.
fn assert_fillet_joints(fc: &FilletCurve) {
    let mut s = 0.0;
    for w in fc.pieces().windows(2) {
        s += w[0].length();
        let (a, b) = (fc.eval(s - 1e-7), fc.eval(s + 1e-7));
        assert!((a.pos - b.pos).norm() < 1e-6);
        let dh = (b.heading - a.heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        assert!(dh.abs() < 1e-6, "heading jump {dh} at s = {s}");
    }
}

#[test]
fn fillet_rounds_a_square_corner_exactly() {
    let map = free_map(500, 500);
    let checker = CollisionChecker::new(&map);
    let params = SmoothParams {
        method: SmoothMethod::Fillet,
        ..SmoothParams::default()
    };
    let path = [v2(30.0, 30.0), v2(300.0, 30.0), v2(300.0, 400.0)];
    let (curve, res) = smooth_path(&path, &checker, &params).unwrap();
    assert_eq!(SmoothCurve::from_result(&res).unwrap(), curve);
    let r = DEFAULT_MIN_TURN_RADIUS;
    // Lines of 270 − r and 370 − r plus a quarter circle.
    let expect = (270.0 - r) + (370.0 - r) + r * std::f64::consts::FRAC_PI_2;
    assert!((curve.length() - expect).abs() < 1e-9);
    assert_eq!(res.arc_radii, vec![r]);
    let mid = curve.eval(270.0 - r + r * std::f64::consts::FRAC_PI_4);
    let centre = v2(300.0 - r, 30.0 + r);
    assert!(((mid.pos - centre).norm() - r).abs() < 1e-9);
    assert!((mid.curvature - 1.0 / r).abs() < 1e-15);
    assert!((mid.heading - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    // A corner too tight for R_min is an input error.
    let tight = [v2(30.0, 30.0), v2(100.0, 30.0), v2(100.0, 400.0)];
    let err = smooth_path(&tight, &checker, &params).unwrap_err();
    assert!(
        matches!(&err, CrrtError::InvalidInput { what, .. } if what == "path"),
        "{err}"
    );
    assert!(err.to_string().contains("segment 0–1"), "{err}");
}

#[test]
fn bad_paths_are_input_errors() {
    let map = block_map();
    let checker = CollisionChecker::new(&map);
    let p = SmoothParams::default();
    let cases: Vec<(Vec<Vec2>, &str)> = vec![
        (vec![], "at least 2"),
        (vec![v2(30.0, 30.0)], "at least 2"),
        (vec![v2(30.0, 30.0), v2(f64::NAN, 50.0)], "not finite"),
        (vec![v2(30.0, 30.0), v2(f64::INFINITY, 50.0)], "not finite"),
        (
            vec![v2(30.0, 30.0), v2(30.0, 30.0), v2(60.0, 30.0)],
            "coincide",
        ),
        (vec![v2(30.0, 30.0), v2(450.0, 30.0)], "outside the map"),
        (vec![v2(30.0, 30.0), v2(150.0, 150.0)], "obstacle"),
        (vec![v2(30.0, 30.0), v2(380.0, 380.0)], "segment 0–1"),
        (
            vec![v2(30.0, 30.0), v2(80.0, 30.0), v2(50.0, 30.0)],
            "reverses",
        ),
    ];
    for (path, what) in cases {
        let err = smooth_path(&path, &checker, &p).unwrap_err();
        assert!(err.is_input_error());
        assert!(
            matches!(&err, CrrtError::InvalidInput { what, .. } if what == "path"),
            "{err}"
        );
        assert!(
            err.to_string().contains(what),
            "`{err}` should mention `{what}`"
        );
    }
    // Too many points: refused before any work.
    let long: Vec<Vec2> = (0..=MAX_PATH_POINTS)
        .map(|i| v2(30.0 + (i % 2) as f64, 30.0 + i as f64 * 1e-4))
        .collect();
    let err = smooth_path(&long, &checker, &p).unwrap_err();
    assert!(
        err.to_string().contains("above the limit of 250000"),
        "{err}"
    );
    let bad = SmoothParams {
        ds: -1.0,
        ..SmoothParams::default()
    };
    let err = smooth_path(&[v2(30.0, 30.0), v2(60.0, 30.0)], &checker, &bad).unwrap_err();
    assert!(matches!(err, CrrtError::InvalidParameter { name, .. } if name == "ds"));
}

#[test]
fn straight_paths_and_other_degrees() {
    let map = free_map(300, 300);
    let checker = CollisionChecker::new(&map);
    let (curve, res) = smooth_path(
        &[v2(20.0, 20.0), v2(280.0, 200.0)],
        &checker,
        &SmoothParams::default(),
    )
    .unwrap();
    assert!((curve.length() - (v2(260.0, 180.0)).norm()).abs() < 1e-9);
    assert!(res.max_curvature < 1e-12);
    let path = [v2(20.0, 20.0), v2(150.0, 280.0), v2(280.0, 20.0)];
    for degree in 2..=MAX_DEGREE {
        let params = SmoothParams {
            degree,
            ..SmoothParams::default()
        };
        let (curve, res) = smooth_path(&path, &checker, &params).unwrap();
        check_result(&map, &curve, &res);
        assert_eq!(res.degree, degree);
        assert!((curve.eval(curve.length()).pos - path[2]).norm() < 1e-9);
    }
}

#[test]
fn results_serialise_with_the_spec_keys() {
    let map = free_map(300, 300);
    let checker = CollisionChecker::new(&map);
    let path = [v2(20.0, 20.0), v2(150.0, 280.0), v2(280.0, 20.0)];
    let (_, res) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
    let json = serde_json::to_value(&res).unwrap();
    for key in [
        "samples",
        "control_points",
        "max_curvature",
        "curvature_limit",
        "collision_free",
        "exceeds_limit",
        "radius",
        "method",
        "m",
        "length",
    ] {
        assert!(json.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(json["method"], "bspline");
    assert_eq!(json["samples"][0].as_array().unwrap().len(), 5);
    let back: SmoothResult = serde_json::from_value(json).unwrap();
    assert_eq!(back, res);
    // The document rebuilds the exact curve.
    let again = SmoothCurve::from_result(&back).unwrap();
    for q in &res.samples {
        let p = again.eval(q[0]);
        assert!((p.pos - v2(q[1], q[2])).norm() < 1e-9);
        assert!((p.curvature - q[4]).abs() < 1e-12);
    }
    let mut broken = back.clone();
    broken.length += 1.0;
    assert!(SmoothCurve::from_result(&broken).is_err());
    broken.degree = 9;
    assert!(SmoothCurve::from_result(&broken).is_err());
    // This sharp corner at m = 2 bends harder than the robot can.
    assert!(!res.exceeds_limit.is_empty());
    for iv in &res.exceeds_limit {
        assert!(iv[0] <= iv[1] && iv[0] >= 0.0 && iv[1] <= res.length);
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 24,
        failure_persistence: None,
        ..Default::default()
    })]

    /// Random paths winding around a central block (so most are valid input):
    /// whatever the outcome, a curve marked collision-free is clear by brute force,
    /// and the samples are consistent.
    #[test]
    fn random_paths_are_clear_or_refused(
        a0 in 0.0f64..std::f64::consts::TAU,
        steps in proptest::collection::vec((0.3f64..1.0, 88.0f64..170.0), 2..7),
        m in proptest::option::weighted(0.3, 2.0f64..40.0),
    ) {
        let map = centre_block_map();
        let checker = CollisionChecker::new(&map);
        let mut a = a0;
        let path: Vec<Vec2> = steps
            .iter()
            .map(|&(da, rho)| {
                a += da;
                v2(250.0 + rho * a.cos(), 250.0 + rho * a.sin())
            })
            .collect();
        let params = SmoothParams { m, ..SmoothParams::default() };
        match smooth_path(&path, &checker, &params) {
            Ok((curve, res)) => {
                proptest::prop_assert!(res.collision_free);
                check_result(&map, &curve, &res);
            }
            Err(e) => proptest::prop_assert!(
                matches!(e, CrrtError::InvalidInput { .. } | CrrtError::Infeasible(_)),
                "{}", e
            ),
        }
    }
}
