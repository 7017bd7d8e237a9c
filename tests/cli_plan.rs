//! `crrt plan`, `crrt gen-map` and `crrt run` run in-process: outputs, determinism,
//! exit codes, and the bad-input corpus (exit code 2, one line naming the problem, no
//! output file).

use std::path::PathBuf;

fn cli(args: &[&str]) -> (i32, String) {
    let (code, _, err) = crrt_suite::cli(args);
    (code, err)
}

fn maps() -> PathBuf {
    crrt_suite::shipped_map("")
}

fn map(name: &str) -> String {
    crrt_suite::shipped_map(name).display().to_string()
}

#[test]
fn plan_writes_json_and_png_and_is_byte_identical_across_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).display().to_string();
    let (code, err) = cli(&[
        "plan",
        "--map",
        &map("lab.png"),
        "--seed",
        "3",
        "--no-timings",
        "--out",
        &out("a.json"),
        "--png",
        &out("a.png"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _) = cli(&[
        "plan",
        "--map",
        &map("lab.png"),
        "--seed",
        "3",
        "--no-timings",
        "--out",
        &out("b.json"),
    ]);
    assert_eq!(code, 0);
    let a = std::fs::read_to_string(out("a.json")).unwrap();
    assert!(
        a == std::fs::read_to_string(out("b.json")).unwrap(),
        "plan.json differs between identical runs"
    );
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    for key in [
        "success",
        "algorithm",
        "start",
        "goal",
        "path",
        "raw_path",
        "stats",
        "params",
    ] {
        assert!(v.get(key).is_some(), "plan.json lacks {key}");
    }
    for key in [
        "iterations",
        "tree_nodes",
        "path_length_mm",
        "raw_path_length_mm",
        "max_turn_rad",
        "time_s",
    ] {
        assert!(v["stats"].get(key).is_some(), "stats lacks {key}");
    }
    assert_eq!(v["start"], serde_json::json!([70.0, 70.0]));
    let png = image::open(out("a.png")).unwrap();
    // The 1000 x 800 px map view, framed with a title, axes and a legend.
    assert!(
        png.width() > 1000 && png.height() > 800,
        "{} x {}",
        png.width(),
        png.height()
    );
    // No temporary files left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

#[test]
fn every_algorithm_and_turn_test_runs_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    for alg in ["rrt", "rrt-star", "continuum-rrt-star"] {
        for turn in ["angle", "curvature"] {
            let out = dir
                .path()
                .join(format!("{alg}-{turn}.json"))
                .display()
                .to_string();
            let (code, err) = cli(&[
                "plan",
                "--map",
                &map("paper.png"),
                "--algorithm",
                alg,
                "--turn-constraint",
                turn,
                "--out",
                &out,
            ]);
            assert_eq!(code, 0, "{alg} {turn}: {err}");
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
            assert_eq!(v["algorithm"], alg);
            assert_eq!(v["success"], true);
        }
    }
}

#[test]
fn preset_paper_plans_with_the_papers_algorithm_and_explicit_flags_override_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).display().to_string();
    let shipped = map("paper.png");
    let params = |args: &[&str], name: &str| {
        let path = out(name);
        let mut all = vec!["plan", "--map", shipped.as_str(), "--out", path.as_str()];
        all.extend_from_slice(args);
        let (code, err) = cli(&all);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        v["params"].clone()
    };
    let p = params(&["--preset", "paper"], "paper.json");
    assert_eq!(p["turn_constraint"], "angle");
    assert_eq!(p["node_scan"], "forward");
    assert_eq!(
        (p["goal_bias"].as_f64(), p["uniform_mix"].as_f64()),
        (Some(0.0), Some(0.0))
    );
    assert_eq!(
        (p["adaptive_mix"].as_bool(), p["optimize_margin"].as_f64()),
        (Some(false), Some(0.0))
    );
    let p = params(
        &["--preset", "paper", "--turn-constraint", "curvature"],
        "mixed.json",
    );
    assert_eq!(
        (&p["turn_constraint"], &p["node_scan"]),
        (&"curvature".into(), &"forward".into())
    );
    // Without a preset the defaults: no node_scan key (farthest is the default).
    let p = params(&[], "defaults.json");
    assert_eq!(p["turn_constraint"], "curvature");
    assert!(p.get("node_scan").is_none());
    let (code, err) = cli(&[
        "plan",
        "--map",
        &map("paper.png"),
        "--preset",
        "papers",
        "--out",
        &out("x.json"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("papers"), "{err}");
}

#[test]
fn unreachable_goal_exits_1_and_records_the_failure() {
    let dir = tempfile::tempdir().unwrap();
    // A 200 x 200 map with a closed box around the goal.
    let mut img = image::GrayImage::from_pixel(200, 200, image::Luma([255]));
    for i in 120..180 {
        for (x, y) in [(i, 120), (i, 179), (120, i), (179, i)] {
            img.put_pixel(x, y, image::Luma([0]));
        }
    }
    let m = dir.path().join("boxed.png");
    img.save(&m).unwrap();
    let out = dir.path().join("plan.json");
    let (code, err) = cli(&[
        "plan",
        "--map",
        m.to_str().unwrap(),
        "--start",
        "30,30",
        "--goal",
        "150,150",
        "--radius",
        "5",
        "--max-iterations",
        "2000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "goal (150, 150) is outside the box: {err}");
    let (code, err) = cli(&[
        "plan",
        "--map",
        m.to_str().unwrap(),
        "--start",
        "30,30",
        "--goal",
        "150,50",
        "--radius",
        "5",
        "--goal",
        "150,60",
        "--max-iterations",
        "2000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "repeated --goal is a usage error: {err}");
    let (code, err) = cli(&[
        "plan",
        "--map",
        m.to_str().unwrap(),
        "--start",
        "30,30",
        "--goal",
        "150,50",
        "--radius",
        "5",
        "--max-iterations",
        "2000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    // The radius check before sampling proves it (no iteration runs).
    assert!(err.contains("unreachable for body radius 5 mm"), "{err}");
    assert_eq!(err.trim().lines().count(), 1);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["success"], false);
    assert!(
        v["reason"]
            .as_str()
            .unwrap()
            .contains("unreachable for body radius 5 mm")
    );
    assert_eq!(v["stats"]["ended_by"], "radius-unreachable");
    assert_eq!(v["stats"]["iterations"], 0);
}

#[test]
fn gen_map_writes_a_solvable_map_and_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.png");
    let (code, err) = cli(&[
        "gen-map",
        "--seed",
        "5",
        "--width",
        "400",
        "--height",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("g.json")).unwrap()).unwrap();
    assert!(side["start"].is_array() && side["goal"].is_array());
    let plan_out = dir.path().join("p.json");
    let (code, err) = cli(&[
        "plan",
        "--map",
        out.to_str().unwrap(),
        "--out",
        plan_out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "the generated map is solvable: {err}");
    let first = std::fs::read(&out).unwrap();
    let (code, _) = cli(&[
        "gen-map",
        "--seed",
        "5",
        "--width",
        "400",
        "--height",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert_eq!(first, std::fs::read(&out).unwrap(), "same seed, same map");
}

#[test]
fn gen_map_with_a_turning_radius_writes_a_map_the_default_robot_can_turn_through() {
    // Seed 5's 300 x 300 map of 15 obstacles for a 10 mm body: drawn for the radius
    // alone, `crrt plan` finds no path with turns of R_min (143.2 mm) and says so;
    // drawn with `--min-turn-radius 143.24` it plans.
    let dir = tempfile::tempdir().unwrap();
    let plan_on = |extra: &[&str]| {
        let out = dir.path().join("g.png");
        let mut args = vec![
            "gen-map",
            "--seed",
            "5",
            "--width",
            "300",
            "--height",
            "300",
            "--obstacles",
            "15",
            "--radius",
            "10",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, err) = cli(&args);
        assert_eq!(code, 0, "{err}");
        let plan_out = dir.path().join("p.json");
        cli(&[
            "plan",
            "--map",
            out.to_str().unwrap(),
            "--out",
            plan_out.to_str().unwrap(),
        ])
    };
    let (code, err) = plan_on(&[]);
    assert_ne!(code, 0);
    assert!(
        err.contains("no path with turns of radius >= 143.24 mm"),
        "{err}"
    );
    let (code, err) = plan_on(&["--min-turn-radius", "143.24"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn run_plans_on_the_built_in_map() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = cli(&["run", "--out-dir", dir.path().to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    for f in ["plan.json", "plan.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
}

/// A corpus of bad inputs, each with a word the one-line message must contain.
#[test]
fn bad_input_corpus() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, bytes: &[u8]| {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    };
    let empty = write("empty.png", b"");
    let text = write("text.png", b"this is not an image\n");
    let full = std::fs::read(maps().join("narrow.png")).unwrap();
    let truncated = write("trunc.png", &full[..full.len() / 3]);
    let huge = write("huge.pgm", b"P5\n20000 20000\n255\n");
    let narrow_copy = write("narrow.png", &full);
    let yaml_no_image = write("noimg.yaml", b"resolution: 0.001\norigin: [0, 0, 0]\n");
    let yaml_missing = write(
        "missing.yaml",
        b"image: nowhere.png\nresolution: 0.001\norigin: [0, 0, 0]\n",
    );
    let yaml_yaw = write(
        "yaw.yaml",
        b"image: narrow.png\nresolution: 0.001\norigin: [0, 0, 0.5]\n",
    );
    let yaml_bad = write("bad.yaml", b"image: [unclosed\n");
    let lab = map("lab.png");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--map".into(), d.join("nope.png").display().to_string()],
            "No such file",
        ),
        (vec!["--map".into(), empty], "empty"),
        (vec!["--map".into(), text], "not a PNG"),
        (vec!["--map".into(), truncated], "decode"),
        (vec!["--map".into(), huge], "limit"),
        (vec!["--map".into(), yaml_no_image], "image"),
        (vec!["--map".into(), yaml_missing], "nowhere.png"),
        (vec!["--map".into(), yaml_yaw], "yaw"),
        (vec!["--map".into(), yaml_bad], "YAML"),
        (
            vec![
                "--map".into(),
                narrow_copy.clone(),
                "--start".into(),
                "-5,60".into(),
                "--goal".into(),
                "700,400".into(),
            ],
            "outside the map",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--start".into(),
                "500,450".into(),
            ],
            "inside an obstacle",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--start".into(),
                "20,450".into(),
            ],
            "body radius",
        ),
        (
            vec!["--map".into(), lab.clone(), "--goal".into(), "1,2,3".into()],
            "X,Y",
        ),
        (
            vec!["--map".into(), lab.clone(), "--goal".into(), "nan,3".into()],
            "finite",
        ),
        (
            vec!["--map".into(), lab.clone(), "--goal".into(), "abc".into()],
            "X,Y",
        ),
        (
            vec!["--map".into(), lab.clone(), "--step".into(), "0".into()],
            "step",
        ),
        (
            vec!["--map".into(), lab.clone(), "--step".into(), "-3".into()],
            "step",
        ),
        (
            vec!["--map".into(), lab.clone(), "--step".into(), "nan".into()],
            "step",
        ),
        (
            vec!["--map".into(), lab.clone(), "--radius".into(), "-1".into()],
            "radius",
        ),
        (
            vec!["--map".into(), lab.clone(), "--radius".into(), "NaN".into()],
            "radius",
        ),
        (
            vec!["--map".into(), lab.clone(), "--max-turn".into(), "0".into()],
            "max_turn",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--max-turn".into(),
                "3.5".into(),
            ],
            "max_turn",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--algorithm".into(),
                "dijkstra".into(),
            ],
            "algorithm",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--turn-constraint".into(),
                "wiggle".into(),
            ],
            "turn_constraint",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--goal-bias".into(),
                "1.5".into(),
            ],
            "goal_bias",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--resolution".into(),
                "0".into(),
            ],
            "resolution",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--png".into(),
                d.join("x.jpg").display().to_string(),
            ],
            ".png",
        ),
        (
            vec![
                "--map".into(),
                lab.clone(),
                "--out".into(),
                d.join("no/such/dir/p.json").display().to_string(),
            ],
            "does not exist",
        ),
        (vec![], "--map"),
    ];
    for (extra, needle) in cases {
        let out = d.join("out.json");
        let mut args: Vec<String> = vec!["plan".into()];
        args.extend(extra.iter().cloned());
        if !extra.iter().any(|a| a == "--out") {
            args.extend(["--out".into(), out.display().to_string()]);
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let target = if extra.iter().any(|a| a == "--out") {
            d.join("no/such/dir/p.json")
        } else {
            out.clone()
        };
        crrt_suite::assert_bad_input(&refs, needle, &target);
    }
}
