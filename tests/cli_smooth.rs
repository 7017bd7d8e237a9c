//! `crrt smooth` and `crrt run`: outputs checked independently of the smoother, and
//! the bad-input cases of the smoothing issue.

use crrt_core::geom::v2;
use crrt_core::map::load_map;
use crrt_suite::{assert_bad_input, cli, path_clear, shipped_map};

fn plan_to(dir: &std::path::Path, map: &str, extra: &[&str]) -> String {
    let out = dir.join("plan.json").display().to_string();
    let m = shipped_map(map).display().to_string();
    let mut args = vec!["plan", "--map", &m, "--out", &out];
    args.extend_from_slice(extra);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    out
}

/// `crrt smooth --map map --plan plan --method method --out out`.
fn smooth_args<'a>(map: &'a str, plan: &'a str, method: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "smooth", "--map", map, "--plan", plan, "--method", method, "--out", out,
    ]
}

#[test]
fn smooth_output_is_clear_and_consistent() {
    let dir = tempfile::tempdir().unwrap();
    for (name, method, turn) in [
        ("lab.png", "bspline", "angle"),
        ("paper.png", "bspline", "angle"),
        ("lab.png", "fillet", "curvature"),
        ("paper.png", "auto", "curvature"),
    ] {
        let plan = plan_to(
            dir.path(),
            name,
            &["--turn-constraint", turn, "--seed", "2"],
        );
        let out = dir.path().join("smooth.json");
        let png = dir.path().join("smooth.png");
        let m = shipped_map(name).display().to_string();
        let mut args = smooth_args(&m, &plan, method, out.to_str().unwrap());
        args.extend(["--png", png.to_str().unwrap()]);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 0, "{name} {method}: {err}");
        assert!(png.is_file());
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        for key in [
            "samples",
            "control_points",
            "max_curvature",
            "curvature_limit",
            "collision_free",
        ] {
            assert!(v.get(key).is_some(), "smooth.json lacks {key}");
        }
        assert_eq!(v["collision_free"], true);
        let samples: Vec<[f64; 5]> = serde_json::from_value(v["samples"].clone()).unwrap();
        let pts: Vec<_> = samples.iter().map(|s| v2(s[1], s[2])).collect();
        // Independent check: the sampled curve keeps the recorded body radius clear.
        let map = load_map(&shipped_map(name), None).unwrap();
        let radius = v["radius"].as_f64().unwrap();
        assert!(
            path_clear(&map, &pts, radius),
            "{name} {method}: sampled curve collides"
        );
        // Arc length monotone, chord sum within 0.5 %.
        assert!(samples.windows(2).all(|w| w[1][0] > w[0][0]));
        let chord: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let s_end = samples.last().unwrap()[0];
        assert!((chord - s_end).abs() <= 0.005 * s_end, "{chord} vs {s_end}");
        // max_curvature is the exact curve's, so at least the samples' (up to rounding).
        let sampled = samples.iter().map(|s| s[4].abs()).fold(0.0, f64::max);
        let max = v["max_curvature"].as_f64().unwrap();
        assert!(max >= sampled * (1.0 - 1e-12) - 1e-12, "{max} < {sampled}");
        assert!(
            (v["curvature_limit"].as_f64().unwrap() - 2.0 * std::f64::consts::PI / 3.0 / 300.0)
                .abs()
                < 1e-12
        );
        // auto names the curve it built, and keeps within the limit.
        if method == "auto" {
            let limit = v["curvature_limit"].as_f64().unwrap();
            assert!(
                v["method"] == "bspline" || v["method"] == "fillet",
                "{}",
                v["method"]
            );
            assert!(max <= limit * (1.0 + 1e-9), "{max} > {limit}");
        } else {
            assert_eq!(v["method"], method);
        }
    }
}

#[test]
fn run_writes_plan_and_smooth() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = cli(&[
        "run",
        "--map",
        shipped_map("lab.png").to_str().unwrap(),
        "--out-dir",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("smooth:"));
    for f in ["plan.json", "plan.png", "smooth.json", "smooth.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

#[test]
fn fillet_of_an_angle_plan_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_to(dir.path(), "bugtrap.png", &["--turn-constraint", "angle"]);
    let out = dir.path().join("s.json");
    let m = shipped_map("bugtrap.png").display().to_string();
    assert_bad_input(
        &smooth_args(&m, &plan, "fillet", out.to_str().unwrap()),
        "curvature",
        &out,
    );
}

#[test]
fn bad_plan_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = std::fs::read_to_string(plan_to(d, "lab.png", &[])).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let truncated = write("trunc.json", &good[..good.len() / 2]);
    let malformed = write("bad.json", "{ this is not json");
    let empty = write("empty.json", "");
    v["success"] = serde_json::json!(false);
    let failed = write("failed.json", &v.to_string());
    v["success"] = serde_json::json!(true);
    v["path"] = serde_json::json!([[70.0, 70.0]]);
    let one = write("one.json", &v.to_string());
    v["path"] = serde_json::json!([[70.0, 70.0], [70.0, 70.0], [500.0, 300.0]]);
    let dup = write("dup.json", &v.to_string());
    v["path"] = serde_json::json!([[70.0, 70.0], [2000.0, 300.0]]);
    let outside = write("outside.json", &v.to_string());
    v["path"] = serde_json::json!([[70.0, 70.0], [1020.0, 800.0]]);
    let through = write("through.json", &v.to_string());
    let nan = write("nan.json", &good.replacen("70.0", "NaN", 1));
    let m = shipped_map("lab.png").display().to_string();
    let out = d.join("smooth.json");
    let o = out.to_str().unwrap();
    for (plan, needle) in [
        (truncated.as_str(), "malformed"),
        (malformed.as_str(), "malformed"),
        (empty.as_str(), "malformed"),
        (nan.as_str(), "malformed"),
        (failed.as_str(), "failed"),
        (one.as_str(), "two points"),
        (dup.as_str(), "duplicate"),
        (outside.as_str(), "map"),
        (through.as_str(), "path"),
        ("/no/such/plan.json", "cannot read"),
    ] {
        assert_bad_input(
            &["smooth", "--map", &m, "--plan", plan, "--out", o],
            needle,
            &out,
        );
    }
    let plan = plan_to(d, "lab.png", &[]);
    for (flag, val, needle) in [
        ("--method", "spline", "method"),
        ("--m", "1", "m"),
        ("--degree", "0", "degree"),
        ("--ds", "0", "ds"),
        ("--radius", "-2", "radius"),
        ("--radius", "nan", "radius"),
    ] {
        assert_bad_input(
            &[
                "smooth", "--map", &m, "--plan", &plan, flag, val, "--out", o,
            ],
            needle,
            &out,
        );
    }
}

#[test]
fn fillet_arcs_of_exactly_r_min_are_drawn_at_the_limit_not_beyond_it() {
    // A fillet's arcs of R_min have |κ| = 1/R_min, which can round one step above
    // θmax/L: the smoother does not count that as exceeding the limit, and the
    // picture must not colour it magenta ("beyond the limit") either.
    use crrt_core::planner::PlanResult;
    use crrt_core::smooth::{SmoothResult, exceeds_curvature_limit};
    let dir = tempfile::tempdir().unwrap();
    let plan = plan_to(
        dir.path(),
        "lab.png",
        &["--turn-constraint", "curvature", "--seed", "2"],
    );
    let out = dir.path().join("smooth.json");
    let m = shipped_map("lab.png").display().to_string();
    let (code, _, err) = cli(&smooth_args(&m, &plan, "fillet", out.to_str().unwrap()));
    assert_eq!(code, 0, "{err}");
    let read = |p: &std::path::Path| std::fs::read_to_string(p).unwrap();
    let smoothed = SmoothResult::from_json(&read(&out)).unwrap();
    let limit = smoothed.curvature_limit;
    assert!(smoothed.exceeds_limit.is_empty());
    let at_limit = smoothed
        .samples
        .iter()
        .filter(|s| s[4].abs() >= limit * (1.0 - 1e-12))
        .count();
    assert!(at_limit > 0, "the fillet has arcs of R_min");
    assert!(
        smoothed
            .samples
            .iter()
            .all(|s| !exceeds_curvature_limit(s[4], limit))
    );
    let map = load_map(&shipped_map("lab.png"), None).unwrap();
    let plan = PlanResult::from_json(&read(std::path::Path::new(&plan))).unwrap();
    let pic = crrt_cli::smooth::smooth_picture(&map, &plan.path, &smoothed);
    let count = |rgb: [u8; 3]| pic.canvas.img.pixels().filter(|p| p.0 == rgb).count();
    assert_eq!(count([200, 0, 200]), 0, "no magenta along the curve");
    assert!(count([220, 0, 30]) > 0, "the arcs at the limit are red");
    // Beyond the limit stays magenta.
    let beyond = crrt_cli::smooth::curvature_colour(1.01 * limit, limit);
    assert_eq!(beyond.0, [200, 0, 200]);
}
