//! What a robotics user needs from the CLI's outputs (issue 15, items 22–25): compact
//! track.json (bodies only with `--body`), `--check-feeder`, pictures, metres, exports.

use crrt_suite::{cli, shipped_map};

/// Plans and smooths on `map`, returning the smooth.json path.
fn smoothed(dir: &std::path::Path, map: &str) -> String {
    let m = shipped_map(map).display().to_string();
    let plan = dir.join("plan.json").display().to_string();
    let smooth = dir.join("smooth.json").display().to_string();
    let (code, _, err) = cli(&["plan", "--map", &m, "--out", &plan]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["smooth", "--map", &m, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    smooth
}

const FAST: [&str; 7] = [
    "--feed-step",
    "40",
    "--particles",
    "12",
    "--pso-iterations",
    "25",
    "--no-timings",
];

/// Tracks `smooth` on lab.png with `extra` flags, returning track.json parsed.
fn track(dir: &std::path::Path, smooth: &str, name: &str, extra: &[&str]) -> serde_json::Value {
    let m = shipped_map("lab.png").display().to_string();
    let out = dir.join(name).display().to_string();
    let mut args = vec!["track", "--map", &m, "--smooth", smooth, "--out", &out];
    args.extend(FAST);
    // These tests are about the documents, not safety: a touching lab track is fine.
    args.push("--allow-contact");
    args.extend(extra);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

#[test]
fn track_json_leaves_bodies_out_unless_asked_and_they_can_be_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let lean = track(dir.path(), &smooth, "lean.json", &[]);
    let full = track(dir.path(), &smooth, "full.json", &["--body"]);
    let compat = track(dir.path(), &smooth, "compat.json", &["--no-body"]);
    assert_eq!(lean, compat, "--no-body is the default");
    assert!(lean["steps"][0].get("body").is_none());
    let mut stripped = full.clone();
    for st in stripped["steps"].as_array_mut().unwrap() {
        assert!(st.as_object_mut().unwrap().remove("body").is_some());
    }
    assert_eq!(lean["params"]["include_body"], false);
    assert_eq!(stripped["params"]["include_body"], true);
    stripped["params"]["include_body"] = false.into();
    assert_eq!(lean, stripped, "the bodies are the only difference");
    // The pictures' recomputed bodies equal the stored ones.
    let full: crrt_core::track::TrackResult = serde_json::from_value(full).unwrap();
    let mut lean_steps = full.steps.clone();
    for st in &mut lean_steps {
        st.body = None;
    }
    for (with, without) in full.steps.iter().zip(&lean_steps) {
        let a = crrt_cli::track::body_points(&full.robot, with);
        let b = crrt_cli::track::body_points(&full.robot, without);
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert!((*p - *q).norm() < 1e-9, "{p:?} vs {q:?}");
        }
    }
    let (code, _, err) = cli(&[
        "track",
        "--map",
        "x.png",
        "--smooth",
        &smooth,
        "--body",
        "--no-body",
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn check_feeder_flag_reaches_the_tracker() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let off = track(dir.path(), &smooth, "off.json", &[]);
    let on = track(dir.path(), &smooth, "on.json", &["--check-feeder"]);
    let explicit = track(
        dir.path(),
        &smooth,
        "explicit.json",
        &["--check-feeder", "false"],
    );
    assert_eq!(off["params"]["check_feeder"], false);
    assert_eq!(on["params"]["check_feeder"], true);
    assert_eq!(explicit, off);
}

fn ros_map(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("maps/ros")
        .join(name)
}

#[test]
fn ros_unknown_cells_are_kept_apart_and_pictures_crop_to_the_known_area() {
    use crrt_cli::render::{Canvas, colour};
    let map = crrt_core::map::load_map(&ros_map("tb3_sandbox.yaml"), None).unwrap();
    let cells = map.width() * map.height();
    assert!(
        map.unknown_count() * 10 > cells * 9,
        "tb3 is mostly unknown"
    );
    // Every unknown cell is an obstacle for planning.
    for row in 0..map.height() {
        for col in 0..map.width() {
            assert!(!map.is_unknown(col, row) || map.is_occupied(col, row));
        }
    }
    let canvas = Canvas::new(&map);
    let ((lo, hi), (klo, khi)) = (canvas.bounds(), map.known_bounds().unwrap());
    assert!(lo.x <= klo.x && lo.y <= klo.y && hi.x >= khi.x && hi.y >= khi.y);
    let (wmm, _) = map.size_mm();
    assert!(hi.x - lo.x < 0.5 * wmm, "cropped: {lo:?}..{hi:?}");
    let px = canvas.img.pixels();
    let unknown_px = px.clone().filter(|p| **p == colour::UNKNOWN).count();
    let wall_px = canvas
        .img
        .pixels()
        .filter(|p| **p == colour::OBSTACLE)
        .count();
    let n = (canvas.img.width() * canvas.img.height()) as usize;
    assert!(unknown_px > 0 && wall_px > 0);
    assert!(unknown_px * 2 < n, "{unknown_px} of {n} pixels unknown");
    // depot's free_thresh 0.25 makes its grey 205 free, as map_server reads it.
    let depot = crrt_core::map::load_map(&ros_map("depot.yaml"), None).unwrap();
    assert_eq!(depot.unknown_count(), 0);
    assert_eq!(depot.known_bounds(), Some(depot.bounds()));
}

/// `crrt run` on tb3_sandbox from inside the arena with the feeder line behind the start
/// crossing the arena wall.
fn tb3_run(dir: &std::path::Path, extra: &[&str]) -> (i32, String, String) {
    let m = ros_map("tb3_sandbox.yaml").display().to_string();
    let d = dir.display().to_string();
    let mut args = vec![
        "run",
        "--map",
        &m,
        "--start",
        "-1500,-500",
        "--goal",
        "1500,500",
        "--out-dir",
        &d,
    ];
    args.extend(FAST);
    args.extend(extra);
    cli(&args)
}

#[test]
fn feeder_line_through_a_wall_is_warned_about_and_checked_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = tb3_run(dir.path(), &[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("warning: the feeder line") && out.contains("--check-feeder"),
        "{out}"
    );
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("track.json")).unwrap())
            .unwrap();
    assert_eq!(t["summary"]["colliding_steps"], 0);
    let checked = tempfile::tempdir().unwrap();
    // The body on the feeder line crosses the arena wall: an unsafe track (exit 1).
    let (code, out, err) = tb3_run(checked.path(), &["--check-feeder"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("unsafe"), "{err}");
    assert!(out.contains("count as colliding"), "{out}");
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(checked.path().join("track.json")).unwrap())
            .unwrap();
    assert!(t["summary"]["colliding_steps"].as_u64().unwrap() > 0);
}

/// The bug trap's start (550, 400) lies inside a U (walls x in [400, 700], y in [200,
/// 600], open at x = 400) too small for the default robot to turn around in, so the line
/// behind the start, where the body is fed in, runs back through one of the U's walls,
/// an island. That is a failed track, not a safe one (a wall reaching the border, as on
/// tb3_sandbox above, is the entry port).
#[test]
fn a_feeder_line_through_an_island_is_an_unsafe_track_that_names_the_feeder() {
    let dir = tempfile::tempdir().unwrap();
    let m = shipped_map("bugtrap.png").display().to_string();
    let d = dir.path().display().to_string();
    let mut args = vec!["run", "--map", &m, "--out-dir", &d];
    args.extend(FAST);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("unsafe"), "{err}");
    assert!(
        out.contains("does not reach the map's border")
            && out.contains("deepest contact is on the feeder line"),
        "{out}"
    );
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("track.json")).unwrap())
            .unwrap();
    assert_eq!(t["summary"]["safe"], false);
    // The deepest contact is by one of the U's walls (maps/make_maps.py), within the
    // 15 mm body radius of them.
    let deepest = t["steps"]
        .as_array()
        .unwrap()
        .iter()
        .max_by(|a, b| {
            let p = |s: &serde_json::Value| s["penetration_mm"].as_f64().unwrap();
            p(a).total_cmp(&p(b))
        })
        .unwrap();
    let p = &deepest["contact"]["point"];
    let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    let by_the_u = (385.0..=715.0).contains(&x) && (185.0..=615.0).contains(&y);
    let inside = (415.0..=655.0).contains(&x) && (245.0..=555.0).contains(&y);
    assert!(by_the_u && !inside, "{deepest}");
}

#[test]
fn pictures_carry_titles_verdicts_units_legends_and_an_inset_when_the_robot_is_small() {
    use crrt_core::collision::CollisionChecker;
    use crrt_core::smooth::SmoothResult;
    use crrt_core::track::TrackResult;
    let dir = tempfile::tempdir().unwrap();
    let m = ros_map("depot.yaml").display().to_string();
    let d = dir.path().display().to_string();
    let mut args = vec![
        "run",
        "--map",
        &m,
        "--start",
        "2000,2000",
        "--goal",
        "28000,13000",
        "--out-dir",
        &d,
    ];
    args.extend(FAST);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        !out.contains("feeder"),
        "depot's feeder line is clear: {out}"
    );
    let map = crrt_core::map::load_map(&ros_map("depot.yaml"), None).unwrap();
    let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
    let plan = crrt_core::planner::PlanResult::from_json(&read("plan.json")).unwrap();
    let smoothed = SmoothResult::from_json(&read("smooth.json")).unwrap();
    let tracked = TrackResult::from_json(&read("track.json")).unwrap();
    let checker = CollisionChecker::new(&map);
    let p = crrt_cli::plan::plan_picture(&map, &plan);
    assert!(p.in_metres(), "a 30 m map is labelled in metres");
    assert!(
        p.title.starts_with("plan: path ") && p.title.contains(" m (raw "),
        "{}",
        p.title
    );
    let labels = |pic: &crrt_cli::render::Picture| -> Vec<String> {
        pic.legend.iter().map(|(_, l)| l.clone()).collect()
    };
    assert!(labels(&p).iter().any(|l| l == "optimised path"));
    let s = crrt_cli::smooth::smooth_picture(&map, &plan.path, &smoothed);
    let bar = s.colour_bar.as_ref().expect("a curvature colour bar");
    assert!(bar.ticks.iter().any(|(_, l)| l.contains("limit")));
    let t = crrt_cli::track::track_picture(&map, &checker, &smoothed, &tracked);
    let verdict = if tracked.summary.safe {
        "track: safe".to_string()
    } else {
        format!("track: NOT SAFE: {} of", tracked.touching_steps())
    };
    assert!(t.title.starts_with(&verdict), "{}", t.title);
    let inset = t
        .inset
        .as_ref()
        .expect("the 1.26 m robot is small on a 30 m map");
    assert!(inset.canvas.scale() > 5.0 * t.canvas.scale());
    // The framed image is larger than the map view and decodes as PNG.
    let img = image::load_from_memory(&t.png_bytes().unwrap()).unwrap();
    assert!(img.width() > t.canvas.img.width() && img.height() > t.canvas.img.height());
    // lab.png is labelled in mm and needs no inset.
    let lab = crrt_core::map::load_map(&shipped_map("lab.png"), None).unwrap();
    let pic = crrt_cli::render::Picture::new(crrt_cli::render::Canvas::new(&lab), &lab, "x");
    assert!(!pic.in_metres());
}

#[test]
fn units_m_takes_metres_in_the_ros_frame_and_documents_record_the_map() {
    let (mm, m) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (code, _, err) = tb3_run(mm.path(), &[]);
    assert_eq!(code, 0, "{err}");
    let yaml = ros_map("tb3_sandbox.yaml").display().to_string();
    let d = m.path().display().to_string();
    let mut args = vec![
        "run",
        "--map",
        &yaml,
        "--units",
        "m",
        "--start",
        "-1.5,-0.5",
        "--goal",
        "1.5,0.5",
        "--out-dir",
        &d,
    ];
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    for f in ["plan.json", "smooth.json", "track.json"] {
        let a = std::fs::read_to_string(mm.path().join(f)).unwrap();
        let b = std::fs::read_to_string(m.path().join(f)).unwrap();
        assert_eq!(a, b, "{f}: metres on the command line, the same run");
        let v: serde_json::Value = serde_json::from_str(&b).unwrap();
        let map = &v["map"];
        assert_eq!(map["file"], yaml.as_str(), "{f}");
        assert_eq!(map["resolution_mm"], 50.0);
        assert_eq!(map["resolution_m"], 0.05);
        assert_eq!(map["origin_m"], serde_json::json!([-10.0, -10.0, 0.0]));
        assert_eq!(map["origin_mm"], serde_json::json!([-10000.0, -10000.0]));
        assert_eq!(map["cells"], serde_json::json!([384, 384]));
        assert!(map["unknown_cells"].as_u64().unwrap() > 100_000);
    }
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(m.path().join("plan.json")).unwrap())
            .unwrap();
    assert_eq!(plan["start"], serde_json::json!([-1500.0, -500.0]));
    assert_eq!(plan["goal"], serde_json::json!([1500.0, 500.0]));
    // The documents read back with the extra key.
    let smooth = m.path().join("smooth.json").display().to_string();
    let out = m.path().join("again.json").display().to_string();
    let mut args = vec!["track", "--map", &yaml, "--smooth", &smooth, "--out", &out];
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["plan", "--map", &yaml, "--units", "km"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn plan_and_smooth_export_csv_and_path_yaml_in_the_requested_units() {
    let dir = tempfile::tempdir().unwrap();
    let p = |f: &str| dir.path().join(f).display().to_string();
    let yaml = ros_map("depot.yaml").display().to_string();
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &yaml,
        "--units",
        "m",
        "--start",
        "2,2",
        "--goal",
        "28,13",
        "--out",
        &p("plan.json"),
        "--csv",
        &p("plan.csv"),
        "--path-yaml",
        &p("plan.yaml"),
    ]);
    assert_eq!(code, 0, "{err}");
    let plan = crrt_core::planner::PlanResult::from_json(
        &std::fs::read_to_string(p("plan.json")).unwrap(),
    )
    .unwrap();
    let csv = std::fs::read_to_string(p("plan.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x_m,y_m,heading_rad"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), plan.path.len());
    for (row, q) in rows.iter().zip(&plan.path) {
        assert!((row[0] * 1000.0 - q.x).abs() < 1e-9 && (row[1] * 1000.0 - q.y).abs() < 1e-9);
    }
    assert_eq!(rows[0][..2], [2.0, 2.0]);
    let d = plan.path[1] - plan.path[0];
    assert!((rows[0][2] - d.y.atan2(d.x)).abs() < 1e-12);
    let y = std::fs::read_to_string(p("plan.yaml")).unwrap();
    assert!(y.starts_with("header:\n  frame_id: map\nposes:\n"), "{y}");
    assert_eq!(
        y.matches("    pose:\n      position: {x: ").count(),
        plan.path.len()
    );
    assert!(y.contains("position: {x: 2, y: 2, z: 0.0}"), "{y}");
    let h = rows[0][2];
    assert!(y.contains(&format!("z: {}, w: {}", (0.5 * h).sin(), (0.5 * h).cos())));
    // smooth: the trajectory, lengths and curvature in mm by default.
    let (code, _, err) = cli(&[
        "smooth",
        "--map",
        &yaml,
        "--plan",
        &p("plan.json"),
        "--out",
        &p("smooth.json"),
        "--csv",
        &p("smooth.csv"),
        "--path-yaml",
        &p("smooth.yaml"),
    ]);
    assert_eq!(code, 0, "{err}");
    let sm = crrt_core::smooth::SmoothResult::from_json(
        &std::fs::read_to_string(p("smooth.json")).unwrap(),
    )
    .unwrap();
    let csv = std::fs::read_to_string(p("smooth.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("s_mm,x_mm,y_mm,heading_rad,curvature_per_mm")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), sm.samples.len());
    for (row, s) in rows.iter().zip(&sm.samples) {
        assert_eq!(row.as_slice(), s.as_slice());
    }
    let y = std::fs::read_to_string(p("smooth.yaml")).unwrap();
    assert_eq!(y.matches("orientation: {").count(), sm.samples.len());
    // An export may not overwrite an input.
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &yaml,
        "--units",
        "m",
        "--start",
        "2,2",
        "--goal",
        "28,13",
        "--out",
        &p("x.json"),
        "--csv",
        &yaml,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!dir.path().join("x.json").exists());
}

#[test]
fn track_plot_draws_tendon_lengths_and_errors_over_s() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let plot = dir.path().join("plot.png");
    let v = track(
        dir.path(),
        &smooth,
        "t.json",
        &["--plot", plot.to_str().unwrap()],
    );
    let img = image::open(&plot).unwrap().into_rgb8();
    assert!(img.width() >= 1000 && img.height() >= 600);
    // The section colours of the tendon plot appear (section 1 blue, E_tip red).
    assert!(img.pixels().any(|p| p.0 == [31, 119, 180]));
    assert!(img.pixels().any(|p| p.0 == [214, 39, 40]));
    let r: crrt_core::track::TrackResult = serde_json::from_value(v).unwrap();
    // The title leads with the verdict, drawn red when the track is not safe.
    let (title, scale) = crrt_cli::plot::track_plot_title(&r);
    assert_eq!(scale, 2, "{title}");
    assert!(
        title.starts_with(&format!("track: {}; ", r.verdict())),
        "{title}"
    );
    let red = |y: u32| (0..img.width()).any(|x| img.get_pixel(x, y).0 == [200, 20, 20]);
    assert_eq!((0..40).any(red), !r.summary.safe, "{title}");
    let panels = crrt_cli::plot::track_panels(&r);
    assert_eq!(panels[0].series.len(), 3 * r.robot.sections);
    for (j, step) in r.steps.iter().enumerate() {
        assert_eq!(
            panels[0].series[0].points[j],
            (step.s, step.tendon_lengths[0][0])
        );
        assert_eq!(panels[1].series[0].points[j], (step.s, step.e_path));
        assert_eq!(panels[1].series[1].points[j], (step.s, step.e_tip));
    }
    let m = shipped_map("lab.png").display().to_string();
    let bad = dir.path().join("plot.gif").display().to_string();
    let (code, _, err) = cli(&["track", "--map", &m, "--smooth", &smooth, "--plot", &bad]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--plot"), "{err}");
}
