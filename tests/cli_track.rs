//! `crrt track` and the full `crrt run`: track.json contents checked against the
//! kinematics (tendon sums, θ/φ from β, tip = last body point), pictures, determinism and
//! bad inputs (exit code 2, one line, no output file).

use crrt_suite::{assert_bad_input, cli, shipped_map};

/// Plans and smooths on `map`, returning the smooth.json path.
fn smoothed(dir: &std::path::Path, map: &str) -> String {
    let m = shipped_map(map).display().to_string();
    let plan = dir.join("plan.json").display().to_string();
    let smooth = dir.join("smooth.json").display().to_string();
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &m,
        "--out",
        &plan,
        "--turn-constraint",
        "curvature",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["smooth", "--map", &m, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    smooth
}

/// Fast tracking settings. These tests are not about whole-body safety (tests/safety.rs
/// is), so they accept tracks that touch (`--allow-contact`: exit 0 either way).
const FAST: [&str; 7] = [
    "--feed-step",
    "40",
    "--particles",
    "12",
    "--pso-iterations",
    "25",
    "--allow-contact",
];

#[test]
fn track_json_is_consistent_with_the_kinematics() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let m = shipped_map("lab.png").display().to_string();
    let out = dir.path().join("track.json");
    let (png, gif) = (dir.path().join("t.png"), dir.path().join("t.gif"));
    let mut args = vec![
        "track",
        "--map",
        &m,
        "--smooth",
        &smooth,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend([
        "--png",
        png.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
        "--no-timings",
        "--body",
    ]);
    args.extend(FAST);
    let (code, stdout, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("track:"));
    let text = std::fs::read_to_string(&out).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let robot = &v["robot"];
    for key in [
        "sections",
        "arc_length",
        "connector_length",
        "max_bend",
        "tendon_radius",
        "body_radius",
        "spacing",
    ] {
        assert!(robot.get(key).is_some(), "robot lacks {key}");
    }
    let l = robot["arc_length"].as_f64().unwrap();
    let n = robot["sections"].as_u64().unwrap() as usize;
    let smooth_v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&smooth).unwrap()).unwrap();
    let length = smooth_v["length"].as_f64().unwrap();
    let steps = v["steps"].as_array().unwrap();
    assert!(steps.len() >= 2);
    let mut last_s = -1.0;
    for st in steps {
        for key in [
            "s",
            "base",
            "bend",
            "theta",
            "phi",
            "tendon_lengths",
            "tip",
            "e_path",
            "e_tip",
            "collision",
            "body",
        ] {
            assert!(st.get(key).is_some(), "step lacks {key}");
        }
        let s = st["s"].as_f64().unwrap();
        assert!(s > last_s);
        last_s = s;
        let bend: Vec<f64> = serde_json::from_value(st["bend"].clone()).unwrap();
        let theta: Vec<f64> = serde_json::from_value(st["theta"].clone()).unwrap();
        let phi: Vec<f64> = serde_json::from_value(st["phi"].clone()).unwrap();
        let tendons: Vec<[f64; 3]> = serde_json::from_value(st["tendon_lengths"].clone()).unwrap();
        assert_eq!(
            (bend.len(), theta.len(), phi.len(), tendons.len()),
            (n, n, n, n)
        );
        for j in 0..n {
            assert!((theta[j] - bend[j].abs()).abs() < 1e-12);
            assert!(bend[j].abs() <= robot["max_bend"].as_f64().unwrap() + 1e-12);
            let want_phi = if bend[j] >= 0.0 {
                0.0
            } else {
                std::f64::consts::PI
            };
            assert!((phi[j] - want_phi).abs() < 1e-12 || theta[j] == 0.0);
            // The three tendon changes sum to zero.
            assert!((tendons[j].iter().sum::<f64>() - 3.0 * l).abs() < 1e-9);
        }
        let body: Vec<[f64; 2]> = serde_json::from_value(st["body"].clone()).unwrap();
        let tip: [f64; 2] = serde_json::from_value(st["tip"].clone()).unwrap();
        let end = body.last().unwrap();
        assert!((end[0] - tip[0]).abs() < 1e-9 && (end[1] - tip[1]).abs() < 1e-9);
    }
    assert!(
        (last_s - length).abs() < 1e-9,
        "the last step reaches the end of the trajectory"
    );
    let summary = &v["summary"];
    for key in [
        "max_e_path_mm",
        "max_e_tip_mm",
        "max_e_path_pct",
        "max_e_tip_pct",
        "colliding_steps",
        "time_s",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["time_s"], 0.0);
    assert!(image::open(&png).is_ok());
    let frames = {
        use image::AnimationDecoder;
        let f = std::fs::File::open(&gif).unwrap();
        image::codecs::gif::GifDecoder::new(std::io::BufReader::new(f))
            .unwrap()
            .into_frames()
            .count()
    };
    assert!(frames >= 2, "{frames} GIF frames");
    // Same inputs, same seed: byte-identical output.
    let out2 = dir.path().join("track2.json");
    let mut args2 = vec![
        "track",
        "--map",
        &m,
        "--smooth",
        &smooth,
        "--out",
        out2.to_str().unwrap(),
        "--no-timings",
        "--body",
    ];
    args2.extend(FAST);
    assert_eq!(cli(&args2).0, 0);
    assert!(
        text == std::fs::read_to_string(&out2).unwrap(),
        "track.json differs between identical runs"
    );
}

#[test]
fn run_writes_all_three_stages() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let narrow = shipped_map("narrow.png").display().to_string();
    let mut args = vec!["run", "--map", &narrow, "--out-dir", d];
    args.extend(FAST);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("plan:") && out.contains("smooth:") && out.contains("track:"),
        "{out}"
    );
    for f in [
        "plan.json",
        "plan.png",
        "smooth.json",
        "smooth.png",
        "track.json",
        "track.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

#[test]
fn bad_track_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let smooth = smoothed(d, "lab.png");
    let good = std::fs::read_to_string(&smooth).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let empty = write("empty.json", "");
    let malformed = write("bad.json", "[1, 2");
    let truncated = write("trunc.json", &good[..good.len() / 2]);
    v["samples"] = serde_json::json!([[0.0, 70.0, 70.0, 0.5, 0.0]]);
    let one = write("one.json", &v.to_string());
    v["samples"] = serde_json::json!([]);
    let none = write("none.json", &v.to_string());
    let m = shipped_map("lab.png").display().to_string();
    let out = d.join("track.json");
    let o = out.to_str().unwrap();
    for (file, needle) in [
        (empty.as_str(), "malformed"),
        (malformed.as_str(), "malformed"),
        (truncated.as_str(), "malformed"),
        (one.as_str(), "trajectory"),
        (none.as_str(), "trajectory"),
        ("/no/such/smooth.json", "cannot read"),
    ] {
        assert_bad_input(
            &["track", "--map", &m, "--smooth", file, "--out", o],
            needle,
            &out,
        );
    }
    for (flag, val, needle) in [
        ("--sections", "0", "sections"),
        ("--arc-length", "-1", "arc_length"),
        ("--arc-length", "nan", "arc_length"),
        ("--connector-length", "-1", "connector_length"),
        ("--max-bend", "4", "max_bend"),
        ("--max-bend", "0", "max_bend"),
        ("--tendon-radius", "-1", "tendon_radius"),
        ("--radius", "-1", "body_radius"),
        ("--lambda", "-1", "lambda"),
        ("--feed-step", "0", "feed_step"),
        ("--particles", "0", "particles"),
    ] {
        assert_bad_input(
            &[
                "track", "--map", &m, "--smooth", &smooth, flag, val, "--out", o,
            ],
            needle,
            &out,
        );
    }
    assert_bad_input(
        &[
            "track",
            "--map",
            &m,
            "--smooth",
            &smooth,
            "--gif",
            d.join("x.png").to_str().unwrap(),
            "--out",
            o,
        ],
        ".gif",
        &out,
    );
}

#[test]
fn patience_defaults_to_20_and_0_runs_every_iteration() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let m = shipped_map("lab.png").display().to_string();
    let run = |extra: &[&str]| {
        let out = dir.path().join("t.json");
        let mut args = vec!["track", "--map", &m, "--smooth", &smooth, "--no-body"];
        args.push("--allow-contact");
        args.extend(["--out", out.to_str().unwrap(), "--feed-step", "80"]);
        args.extend(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let evaluations = v["summary"]["evaluations"].as_u64().unwrap();
        let steps = v["summary"]["steps"].as_u64().unwrap();
        (v["params"]["pso"]["patience"].clone(), evaluations, steps)
    };
    let (patience, early, steps) = run(&[]);
    assert_eq!(patience, 20);
    let (patience, full, _) = run(&["--patience", "0"]);
    assert!(patience.is_null());
    // Without patience every step's swarm makes its 40 × 101 evaluations.
    assert!(full >= steps * 40 * 101 && early < steps * 40 * 101);
    let impatient = run(&["--patience", "5"]).1;
    assert!(impatient < early, "{impatient} vs {early}");
}

/// Runs `crrt run` on the built-in map into a fresh folder; returns (stdout, plan.json,
/// smooth.json, track.json).
fn run_builtin(
    extra: &[&str],
) -> (
    String,
    serde_json::Value,
    serde_json::Value,
    serde_json::Value,
) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let mut args = vec!["run", "--out-dir", d, "--no-body", "--no-timings"];
    args.extend(FAST);
    args.extend(extra);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(f)).unwrap()).unwrap()
    };
    (
        out,
        read("plan.json"),
        read("smooth.json"),
        read("track.json"),
    )
}

#[test]
fn run_plans_with_the_tracking_margin_and_tracks_with_the_body_radius() {
    // The built-in map suggests a 15 mm body; the default margin is 10 mm, kept by
    // planning and smoothing with the body radius on obstacles grown by the margin
    // (crrt_core::safety), so the plan and the curve record the body radius.
    let (out, plan, smooth, track) = run_builtin(&[]);
    // The only note: the path was pushed into free space (crrt_core::safety).
    let notes: Vec<&str> = out.lines().filter(|l| l.starts_with("note:")).collect();
    assert_eq!(notes.len(), 1, "{out}");
    assert!(notes[0].contains("path nodes pushed"), "{out}");
    assert_eq!(plan["params"]["radius"], 15.0);
    assert_eq!(smooth["radius"], 15.0);
    assert_eq!(track["summary"]["safe"], true);
    assert_eq!(track["robot"]["body_radius"], 15.0);
    assert_eq!(track["params"]["repair"], true);
    // Method auto: a curve within the bending limit.
    assert!(smooth["exceeds_limit"].as_array().unwrap().is_empty());
    assert_eq!(track["summary"]["colliding_steps"], 0);
    // A margin no path keeps: planned with the body radius alone, and said so.
    let (out, plan, _, track) = run_builtin(&["--margin", "400"]);
    assert!(
        out.contains("note: no path keeps the 400 mm tracking margin"),
        "{out}"
    );
    assert_eq!(plan["params"]["radius"], 15.0);
    assert_eq!(track["robot"]["body_radius"], 15.0);
    // --margin 0 and --no-repair: planned and smoothed with the bare body radius, no repair.
    let (_, plan, smooth, track) = run_builtin(&["--margin", "0", "--no-repair"]);
    assert_eq!(
        (&plan["params"]["radius"], &smooth["radius"]),
        (&15.0.into(), &15.0.into())
    );
    assert_eq!(track["params"]["repair"], false);
}

#[test]
fn bad_margins_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for m in ["-1", "nan", "inf"] {
        assert_bad_input(
            &["run", "--out-dir", out.to_str().unwrap(), "--margin", m],
            "--margin",
            &out,
        );
    }
}

#[test]
fn run_tracks_curves_far_tighter_than_their_sample_spacing() {
    // The maze's angle-constrained path gives a B-spline bending at radii near 8 mm,
    // far over the limit: its 5 mm samples alone are too sparse to rebuild the curve
    // (`Trajectory::from_samples` refuses them), so tracking follows the exact curve.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let maze = shipped_map("maze.png").display().to_string();
    let mut args = vec!["run", "--map", &maze, "--out-dir", d, "--no-body"];
    args.extend(["--turn-constraint", "angle", "--method", "bspline"]);
    args.extend(FAST);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("exceeds the limit"), "{out}");
    let smooth: crrt_core::smooth::SmoothResult =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("smooth.json")).unwrap())
            .unwrap();
    assert!(crrt_core::track::Trajectory::from_samples(&smooth.samples).is_err());
    let track: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("track.json")).unwrap())
            .unwrap();
    let last = track["steps"].as_array().unwrap().last().unwrap()["s"]
        .as_f64()
        .unwrap();
    assert!((last - smooth.length).abs() < 1e-9);
}

#[test]
fn track_on_runs_own_trajectory_reproduces_runs_track() {
    // plan.json and smooth.json of `crrt run` keep `radius` = the body radius and record
    // the clearance planned with beyond it apart (`planning_clearance`), so `crrt track`
    // on run's own smooth.json tracks the same body: the same track.json, byte for byte
    // (the same postures and verdict).
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("run");
    let lab = shipped_map("lab.png").display().to_string();
    let mut args = vec!["run", "--map", &lab, "--out-dir", d.to_str().unwrap()];
    args.push("--no-timings");
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let read = |f: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    let (plan, smooth) = (read(&d.join("plan.json")), read(&d.join("smooth.json")));
    assert_eq!(plan["params"]["radius"], 15.0);
    assert_eq!(smooth["radius"], 15.0);
    for doc in [&plan, &smooth] {
        let c = &doc["planning_clearance"];
        assert_eq!(c["margin_mm"], 10.0, "{c}");
        assert!(c["max_extra_mm"].as_f64().unwrap() >= 10.0, "{c}");
    }
    assert_eq!(plan["planning_clearance"], smooth["planning_clearance"]);
    let again = dir.path().join("track.json");
    let smooth_path = d.join("smooth.json").display().to_string();
    let mut args = vec!["track", "--map", &lab, "--smooth", &smooth_path];
    args.extend(["--out", again.to_str().unwrap(), "--no-timings"]);
    args.extend(FAST);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let (ran, tracked) = (
        std::fs::read_to_string(d.join("track.json")).unwrap(),
        std::fs::read_to_string(&again).unwrap(),
    );
    assert_eq!(read(&d.join("track.json"))["summary"]["safe"], true);
    assert!(ran == tracked, "crrt track differs from crrt run's track");
    // `crrt plan` and `crrt smooth` plan with the radius alone: no such key.
    let (code, _, err) = cli(&["plan", "--map", &lab, "--out", again.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(read(&again).get("planning_clearance").is_none());
}

#[test]
fn gif_frames_of_a_thin_map_are_widened_to_their_caption_and_all_one_size() {
    // A map 60 mm wide and 900 mm tall: its 500 px view is 33 px wide, far narrower
    // than the verdict's caption; every frame is widened to the widest caption.
    use crrt_core::collision::CollisionChecker;
    use crrt_core::geom::v2;
    use crrt_core::kinematics::Robot;
    use crrt_core::smooth::{SmoothParams, smooth_path};
    use crrt_core::track::{TrackParams, Trajectory, track};
    use image::AnimationDecoder;
    let map = crrt_suite::rect_map(60, 900, &[]);
    let checker = CollisionChecker::new(&map);
    let path = [v2(30.0, 20.0), v2(30.0, 880.0)];
    let params = SmoothParams {
        radius: 5.0,
        ..SmoothParams::default()
    };
    let (_, smoothed) = smooth_path(&path, &checker, &params).unwrap();
    let robot = Robot {
        body_radius: 5.0,
        ..Robot::default()
    };
    let traj = Trajectory::from_smooth_result(&smoothed).unwrap();
    let tracked = track(&traj, &checker, &robot, &TrackParams::default(), &|_, _| {
        true
    })
    .unwrap();
    let gif = crrt_cli::track::track_gif(&map, &checker, &smoothed, &tracked).unwrap();
    let frames = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(gif))
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert!(frames.len() >= 2);
    let (w, h) = frames[0].buffer().dimensions();
    assert!(
        frames.iter().all(|f| f.buffer().dimensions() == (w, h)),
        "frames of one size"
    );
    let caption = format!("track: {}", tracked.verdict());
    assert!(w as usize >= 6 * caption.len(), "{w} px for {caption:?}");
    assert!(h > 500, "the 500 px view under the caption: {h}");
}
