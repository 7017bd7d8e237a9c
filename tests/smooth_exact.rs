//! Curvature from the exact curve, not from the samples (issue 15, item 6): a dense
//! plan reported "max curvature 0.00000 /mm" while the curve bent at 7.8 /mm between
//! the 5 mm samples, and `crrt run --ds 1300` let `auto` keep a B-spline 3× over the
//! limit. Checked against an independent dense evaluation of the spline (de Boor on
//! its hodographs, rebuilt from `control_points`).

use crrt_core::collision::CollisionChecker;
use crrt_core::geom::{Vec2, v2};
use crrt_core::map::load_map;
use crrt_core::planner::PlanResult;
use crrt_core::smooth::{BSpline, SmoothParams, SmoothResult, curvature, smooth_path};
use crrt_suite::{cli, shipped_map};

fn plan_lab(dir: &std::path::Path) -> Vec<Vec2> {
    let out = dir.join("plan.json");
    let map = shipped_map("lab.png");
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-timings",
    ]);
    assert_eq!(code, 0, "{err}");
    PlanResult::from_json(&std::fs::read_to_string(out).unwrap())
        .unwrap()
        .usable_path()
        .unwrap()
}

/// Each segment cut into equal pieces, about `points` points in all.
fn densify(path: &[Vec2], points: usize) -> Vec<Vec2> {
    let per = points.div_ceil(path.len() - 1).max(1);
    let mut out = vec![path[0]];
    for w in path.windows(2) {
        for i in 1..=per {
            out.push(w[0] + (w[1] - w[0]) * (i as f64 / per as f64));
        }
    }
    out
}

/// The largest |κ| of the spline a result describes, by de Boor on its hodographs at
/// `per` parameters per span, the best one refined by ternary search.
fn dense_spline_peak(res: &SmoothResult, per: usize) -> f64 {
    let ctrl: Vec<Vec2> = res.control_points.iter().map(|p| v2(p[0], p[1])).collect();
    let spline = BSpline::clamped_uniform(ctrl, res.degree);
    let (d1, d2) = (spline.derivative(), spline.derivative().derivative());
    let kappa = |u: f64| curvature(d1.eval(u), d2.eval(u)).abs();
    let (u0, u1) = spline.domain();
    let n = (u1 - u0).round() as usize * per;
    let h = (u1 - u0) / n as f64;
    let (mut best, mut at) = (0.0, u0);
    for i in 0..=n {
        let u = u0 + i as f64 * h;
        let k = kappa(u);
        if k > best {
            (best, at) = (k, u);
        }
    }
    let (mut lo, mut hi) = ((at - h).max(u0), (at + h).min(u1));
    for _ in 0..200 {
        let (a, z) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if kappa(a) < kappa(z) {
            lo = a;
        } else {
            hi = z;
        }
    }
    best.max(kappa(0.5 * (lo + hi)))
}

fn sampled_peak(res: &SmoothResult) -> f64 {
    res.samples.iter().map(|q| q[4].abs()).fold(0.0, f64::max)
}

#[test]
fn a_dense_plan_reports_the_sharp_bends_between_its_samples() {
    let dir = tempfile::tempdir().unwrap();
    let path = densify(&plan_lab(dir.path()), 10_000);
    assert!(path.len() >= 10_000);
    let map = load_map(&shipped_map("lab.png"), None).unwrap();
    let checker = CollisionChecker::new(&map);
    let (_, res) = smooth_path(&path, &checker, &SmoothParams::default()).unwrap();
    // The corners' local nodes sit within 1/m of a ~0.1 mm segment: nearly sharp
    // bends, which the 5 mm samples step over.
    let dense = dense_spline_peak(&res, 64);
    assert!(
        dense > 100.0 * res.curvature_limit,
        "dense peak {dense} /mm"
    );
    assert!(sampled_peak(&res) < dense / 10.0);
    assert!(
        (res.max_curvature - dense).abs() <= 1e-6 * dense,
        "max_curvature {} vs dense {dense}",
        res.max_curvature
    );
    assert_eq!(res.peak_curvature, res.max_curvature);
    assert!(!res.exceeds_limit.is_empty());
    // Every interval really exceeds the limit in its middle, and none is missed: the
    // exceeding intervals are the same whatever the sample spacing.
    let curve = crrt_core::smooth::SmoothCurve::from_result(&res).unwrap();
    for iv in &res.exceeds_limit {
        let mid = curve.eval(0.5 * (iv[0] + iv[1]));
        assert!(mid.curvature.abs() > res.curvature_limit, "{iv:?}");
    }
    let coarse = SmoothParams {
        ds: 1300.0,
        ..SmoothParams::default()
    };
    let (_, again) = smooth_path(&path, &checker, &coarse).unwrap();
    assert_eq!(again.max_curvature, res.max_curvature);
    assert_eq!(again.exceeds_limit, res.exceeds_limit);
}

#[test]
fn coarse_samples_do_not_let_auto_keep_a_spline_over_the_limit() {
    // Separate plan and smooth (the main job pushes its path into free space, which
    // straightens this plan's spline below the limit): `auto` with 1300 mm samples.
    let dir = tempfile::tempdir().unwrap();
    let map = shipped_map("lab.png");
    let out = dir.path().to_path_buf();
    let (plan_json, smooth_json) = (out.join("plan.json"), out.join("smooth.json"));
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--out",
        plan_json.to_str().unwrap(),
        "--no-timings",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&[
        "smooth",
        "--map",
        map.to_str().unwrap(),
        "--plan",
        plan_json.to_str().unwrap(),
        "--ds",
        "1300",
        "--out",
        smooth_json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let res = SmoothResult::from_json(&std::fs::read_to_string(out.join("smooth.json")).unwrap())
        .unwrap();
    let limit = res.curvature_limit * (1.0 + 1e-9);
    assert!(res.exceeds_limit.is_empty(), "{:?}", res.exceeds_limit);
    assert!(res.max_curvature <= limit);
    // Independently of the smoother's own numbers: the curve it wrote is within the
    // limit everywhere.
    match res.method.name() {
        "bspline" => {
            let dense = dense_spline_peak(&res, 400);
            assert!(dense <= limit, "written B-spline bends at {dense} /mm");
        }
        "fillet" => assert!(res.arc_radii.iter().all(|&r| 1.0 / r <= limit)),
        other => panic!("method {other}"),
    }
    // The same plan smoothed as a B-spline is over the limit, which the 1300 mm
    // samples alone would hide.
    let plan =
        PlanResult::from_json(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let path = plan.usable_path().unwrap();
    let map = load_map(&shipped_map("lab.png"), None).unwrap();
    let checker = CollisionChecker::new(&map);
    let params = SmoothParams {
        ds: 1300.0,
        radius: plan.params.radius,
        require_collision_free: false,
        ..SmoothParams::default()
    };
    let (_, spline) = smooth_path(&path, &checker, &params).unwrap();
    let dense = dense_spline_peak(&spline, 400);
    assert!(dense > res.curvature_limit, "{dense}");
    assert!((spline.max_curvature - dense).abs() <= 1e-6 * dense);
    assert!(!spline.exceeds_limit.is_empty());
    assert!(
        sampled_peak(&spline) <= limit,
        "the samples alone would show it"
    );
}
